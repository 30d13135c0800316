//! ISO 6336-1:2019 method B estimate of the mesh stiffness (single-pair stiffness c' and mesh
//! stiffness c_γα), the independent check of the potential-energy model.

use crate::error::{Result, StiffnessError};

/// ISO 6336-1 method B coefficients C1..C9 of q' (ISO 6336-1:2019, eq. 9 and table 2).
pub const C: [f64; 9] = [
    0.04723, 0.15551, 0.25791, -0.00635, -0.11654, -0.00193, -0.24188, 0.00529, 0.00182,
];

/// What ISO 6336-1 method B needs about a pair.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IsoInput {
    /// Pinion teeth z1.
    pub teeth_pinion: u32,
    /// Gear teeth z2.
    pub teeth_gear: u32,
    /// Pinion profile shift x1.
    pub profile_shift_pinion: f64,
    /// Gear profile shift x2.
    pub profile_shift_gear: f64,
    /// Helix angle β, rad.
    pub helix_angle_rad: f64,
    /// Base helix angle β_b, rad.
    pub base_helix_angle_rad: f64,
    /// Normal pressure angle α_n, rad.
    pub normal_pressure_angle_rad: f64,
    /// Dedendum of the basic rack over the normal module, h_fP / m_n.
    pub dedendum_factor: f64,
    /// Transverse contact ratio ε_α.
    pub transverse_contact_ratio: f64,
    /// Face width b, m.
    pub face_width_m: f64,
}

/// The method-B results. Stiffnesses per width are in ISO's unit N/(mm·µm) = 1e9 N/m².
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IsoEstimate {
    /// Virtual teeth numbers z_n = z / (cos² β_b cos β).
    pub virtual_teeth: (f64, f64),
    /// q', mm·µm/N.
    pub q_prime: f64,
    /// Theoretical single stiffness c'_th = 1/q', N/(mm·µm).
    pub c_prime_th: f64,
    /// Basic rack factor C_B.
    pub c_b: f64,
    /// Single stiffness c' = c'_th C_M C_R C_B cos β, N/(mm·µm).
    pub c_prime: f64,
    /// Mesh stiffness c_γα = c' (0.75 ε_α + 0.25), N/(mm·µm).
    pub c_gamma_alpha: f64,
    /// Transverse contact ratio used.
    pub transverse_contact_ratio: f64,
    /// Mean mesh stiffness c_γα · b, N/m.
    pub mean_mesh_stiffness_n_per_m: f64,
}

impl IsoEstimate {
    /// c_γα in SI, N/m per m of face width.
    pub fn c_gamma_alpha_si(&self) -> f64 {
        self.c_gamma_alpha * 1e9
    }
}

/// ISO 6336-1 method B for solid blanks (C_R = 1) and C_M = 0.8.
pub fn method_b(i: &IsoInput) -> Result<IsoEstimate> {
    for (field, value) in [
        ("profile_shift_pinion", i.profile_shift_pinion),
        ("profile_shift_gear", i.profile_shift_gear),
        ("helix_angle", i.helix_angle_rad),
        ("base_helix_angle", i.base_helix_angle_rad),
        ("normal_pressure_angle", i.normal_pressure_angle_rad),
        ("dedendum_factor", i.dedendum_factor),
        ("transverse_contact_ratio", i.transverse_contact_ratio),
        ("face_width", i.face_width_m),
    ] {
        if !value.is_finite() {
            return Err(StiffnessError::NonFinite { field, value });
        }
    }
    if i.teeth_pinion == 0 || i.teeth_gear == 0 {
        return Err(StiffnessError::Geometry("zero teeth".into()));
    }
    let f = i.base_helix_angle_rad.cos().powi(2) * i.helix_angle_rad.cos();
    let zn1 = f64::from(i.teeth_pinion) / f;
    let zn2 = f64::from(i.teeth_gear) / f;
    let (x1, x2) = (i.profile_shift_pinion, i.profile_shift_gear);
    let q = C[0]
        + C[1] / zn1
        + C[2] / zn2
        + C[3] * x1
        + C[4] * x1 / zn1
        + C[5] * x2
        + C[6] * x2 / zn2
        + C[7] * x1 * x1
        + C[8] * x2 * x2;
    if q <= 0.0 {
        return Err(StiffnessError::Geometry(format!("ISO 6336 q' = {q} ≤ 0")));
    }
    let c_th = 1.0 / q;
    let alpha_n_deg = i.normal_pressure_angle_rad.to_degrees();
    let c_b = (1.0 + 0.5 * (1.2 - i.dedendum_factor)) * (1.0 - 0.02 * (20.0 - alpha_n_deg));
    let (c_m, c_r) = (0.8, 1.0);
    let c_prime = c_th * c_m * c_r * c_b * i.helix_angle_rad.cos();
    let c_ga = c_prime * (0.75 * i.transverse_contact_ratio + 0.25);
    Ok(IsoEstimate {
        virtual_teeth: (zn1, zn2),
        q_prime: q,
        c_prime_th: c_th,
        c_b,
        c_prime,
        c_gamma_alpha: c_ga,
        transverse_contact_ratio: i.transverse_contact_ratio,
        // N/(mm·µm) · mm = N/µm = 1e6 N/m.
        mean_mesh_stiffness_n_per_m: c_ga * i.face_width_m * 1e3 * 1e6,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spur_18_35_matches_spec_iso_value() {
        // docs/model.md, reference values: ISO gives 5.4e8 N/m for the spur 18/35, m 3, b 30 pair, ε_α = 1.61.
        let e = method_b(&IsoInput {
            teeth_pinion: 18,
            teeth_gear: 35,
            profile_shift_pinion: 0.0,
            profile_shift_gear: 0.0,
            helix_angle_rad: 0.0,
            base_helix_angle_rad: 0.0,
            normal_pressure_angle_rad: 20f64.to_radians(),
            dedendum_factor: 1.25,
            transverse_contact_ratio: 1.61,
            face_width_m: 0.030,
        })
        .unwrap();
        assert!(
            (e.mean_mesh_stiffness_n_per_m / 5.4e8 - 1.0).abs() < 0.01,
            "{e:?}"
        );
    }
}
