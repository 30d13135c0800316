//! The paper's helical rig with the real multi-slice mesh of `mesh-stiffness`.
#![allow(clippy::needless_range_loop, clippy::unwrap_used)]

use gear_dynamics::{DynamicsParams, Model, PairGeometry, RunInfo, SimulationParams, simulate};
use gear_geom::{FaultCatalogue, GearPairParams};
use mesh_stiffness::{StiffnessParams, TabulatedMesh};

/// Amplitude of the Fourier component at `f` (single-bin DFT).
fn amplitude(x: &[f64], fs: f64, f: f64) -> f64 {
    let (mut re, mut im) = (0.0, 0.0);
    for (i, v) in x.iter().enumerate() {
        let p = std::f64::consts::TAU * f * i as f64 / fs;
        re += v * p.cos();
        im -= v * p.sin();
    }
    2.0 * (re * re + im * im).sqrt() / x.len() as f64
}

#[test]
fn bt3_adds_gear_order_sidebands_to_the_gm_dominated_healthy_spectrum() {
    // Reference: the paper's fig. 7 and the classical localized-fault signature (McFadden
    // 1986): the healthy helical mesh (profile errors off, so it repeats every mesh cycle)
    // excites only the gearmesh harmonics, order 35 of the gear shaft and its multiples; the
    // broken tooth (BT3, once per gear revolution) adds sidebands at ±1, ±2 gear orders.
    let pair = GearPairParams::paper_rig().check().unwrap();
    let geom = PairGeometry::from_pair(&pair).unwrap();
    let cat = FaultCatalogue::embedded().unwrap();
    let stiffness = StiffnessParams {
        profile_errors: false,
        pitch_errors: false,
        slices: 30,
        ..StiffnessParams::default()
    };
    let healthy = TabulatedMesh::new(&pair, &stiffness, cat.get("healthy").unwrap()).unwrap();
    let bt3 = TabulatedMesh::new(&pair, &stiffness, cat.get("BT3").unwrap()).unwrap();
    let model = Model::new(&DynamicsParams::default(), geom, &healthy).unwrap();
    let fg = 45.0 * 18.0 / 35.0;
    let fs = 2160.0 * fg; // an integer number of samples per gear revolution
    let sim = SimulationParams {
        duration_s: 1.0 / fg,
        transient_s: 0.12,
        sample_rate_hz: fs,
        ..SimulationParams::default()
    };
    let h = simulate(&model, &healthy, &sim, &RunInfo::default()).unwrap();
    let f = simulate(&model, &bt3, &sim, &RunInfo::default()).unwrap();
    let amp = |x: &[f64], order: f64| amplitude(x, fs, order * fg);
    let (mut gm, mut sb_h, mut sb_f) = (0.0_f64, 0.0_f64, 0.0_f64);
    for k in 1..=10 {
        let c = 35.0 * k as f64;
        gm = gm.max(amp(&h.vertical_g, c));
        for d in [-2.0, -1.0, 1.0, 2.0] {
            sb_h = sb_h.max(amp(&h.vertical_g, c + d));
            sb_f = sb_f.max(amp(&f.vertical_g, c + d));
        }
    }
    println!(
        "largest GM harmonic {gm:.3e} g; largest sideband healthy {sb_h:.3e} g, BT3 {sb_f:.3e} g"
    );
    assert!(
        gm > 30.0 * sb_h,
        "healthy spectrum not GM dominated: {gm:e} vs {sb_h:e}"
    );
    assert!(
        sb_f > 10.0 * sb_h,
        "BT3 sidebands {sb_f:e} vs healthy {sb_h:e}"
    );
}
