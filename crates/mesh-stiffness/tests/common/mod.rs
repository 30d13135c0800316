//! Shared helpers of the integration tests.
#![allow(dead_code, clippy::unwrap_used)]

use gear_geom::{GearPair, GearPairParams};
use mesh_stiffness::{MeshModel, StiffnessParams};

/// The `[gear]` section of a repository config file (`configs/<name>`).
pub fn config_pair(name: &str) -> GearPair {
    let path = format!("{}/../../configs/{name}", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap();
    let table: toml::Table = toml::from_str(&text).unwrap();
    let gear = table.get("gear").unwrap().clone();
    gear.try_into::<GearPairParams>().unwrap().check().unwrap()
}

/// Params without profile errors.
pub fn ideal() -> StiffnessParams {
    StiffnessParams {
        profile_errors: false,
        pitch_errors: false,
        ..StiffnessParams::default()
    }
}

/// K sampled at `per_cycle` points per cycle over `cycles` cycles (cell centres).
pub fn sample(m: &dyn MeshModel, cycles: usize, per_cycle: usize) -> Vec<f64> {
    (0..cycles * per_cycle)
        .map(|i| m.stiffness((i as f64 + 0.5) / per_cycle as f64))
        .collect()
}

/// (min, max, mean).
pub fn stats(v: &[f64]) -> (f64, f64, f64) {
    let mn = v.iter().copied().fold(f64::INFINITY, f64::min);
    let mx = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    (mn, mx, v.iter().sum::<f64>() / v.len() as f64)
}

/// ISO 6336-1 method B mean mesh stiffness c_γα · b, N/m, computed here from docs/model.md's (reference values)
/// formulas independently of the crate (C_M = 0.8, C_R = 1, h_fP/m_n = 1.25, α_n = 20°).
pub fn iso_reference(pair: &GearPair) -> f64 {
    let c = [
        0.04723, 0.15551, 0.25791, -0.00635, -0.11654, -0.00193, -0.24188, 0.00529, 0.00182,
    ];
    let beta = pair.helix_angle_rad();
    let beta_b = (beta.tan() * pair.transverse_pressure_angle_rad().cos()).atan();
    let f = beta_b.cos().powi(2) * beta.cos();
    let zn1 = f64::from(pair.pinion().teeth) / f;
    let zn2 = f64::from(pair.gear().teeth) / f;
    let q = c[0] + c[1] / zn1 + c[2] / zn2; // x1 = x2 = 0
    let c_b = 1.0 + 0.5 * (1.2 - 1.25);
    let c_prime = (1.0 / q) * 0.8 * 1.0 * c_b * beta.cos(); // N/(mm µm)
    // ε_α from the tip radii (SPEC §2), computed here too.
    let mt = pair.normal_module_m() / beta.cos();
    let at = (20f64.to_radians().tan() / beta.cos()).atan();
    let (z1, z2) = (f64::from(pair.pinion().teeth), f64::from(pair.gear().teeth));
    let (r1, r2) = (z1 * mt / 2.0, z2 * mt / 2.0);
    let (rb1, rb2) = (r1 * at.cos(), r2 * at.cos());
    let m_n = pair.normal_module_m();
    let (ra1, ra2) = (r1 + m_n, r2 + m_n);
    let g = (ra1 * ra1 - rb1 * rb1).sqrt() + (ra2 * ra2 - rb2 * rb2).sqrt() - (r1 + r2) * at.sin();
    let eps_a = g / (std::f64::consts::PI * mt * at.cos());
    let c_ga = c_prime * (0.75 * eps_a + 0.25);
    c_ga * pair.face_width_m() * 1e3 * 1e6
}
