//! Contact off the path of contact in the dynamics: the modal integrator's active-set handling
//! of the tip-corner candidates against diffsol's tsit45, which evaluates every contact at every
//! stage (an independent, error-controlled method).
#![allow(clippy::unwrap_used)]

use gear_dynamics::{
    DynamicsParams, Model, PairGeometry, RunInfo, SimulationParams, SolverKind, simulate,
};
use gear_geom::{FaultCatalogue, GearPairParams};
use mesh_stiffness::{StiffnessParams, TabulatedMesh};

fn rms(x: &[f64]) -> f64 {
    (x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64).sqrt()
}

#[test]
fn modal_integrator_agrees_with_tsit45_when_tip_corners_carry_load() {
    // Reference: tsit45 at rtol 1e-7 on the same rig, missing tooth, 30 rps, over one gear
    // revolution after a transient (the missing tooth passes once). The modal integrator solves
    // the off-path candidates by its own active-set iteration; the two vertical accelerations
    // agree within 2 % RMS. The record's GMS counts closed candidates only, so with off-path
    // contact it exceeds the on-path GMS at some samples (the early engagement after the gap).
    let pair = GearPairParams::paper_rig().check().unwrap();
    let geom = PairGeometry::from_pair(&pair).unwrap();
    let cat = FaultCatalogue::embedded().unwrap();
    let sp = StiffnessParams {
        off_path_contact: true,
        ..StiffnessParams::default()
    };
    let healthy = TabulatedMesh::new(&pair, &sp, cat.get("healthy").unwrap()).unwrap();
    let model = Model::new(&DynamicsParams::default(), geom, &healthy).unwrap();
    let mt = TabulatedMesh::new(&pair, &sp, cat.get("MT").unwrap()).unwrap();
    let mt_path_only = TabulatedMesh::new(
        &pair,
        &StiffnessParams {
            off_path_contact: false,
            ..sp.clone()
        },
        cat.get("MT").unwrap(),
    )
    .unwrap();
    let fg = 30.0 * 18.0 / 35.0;
    let sim = SimulationParams {
        duration_s: 1.0 / fg,
        transient_s: 0.1,
        speed_rps: 30.0,
        sample_rate_hz: 51_840.0,
        ..SimulationParams::default()
    };
    let a = simulate(&model, &mt, &sim, &RunInfo::default()).unwrap();
    let tsit = SimulationParams {
        solver: SolverKind::Tsit45,
        relative_tolerance: 1e-7,
        absolute_tolerance: 1e-13,
        ..sim.clone()
    };
    let b = simulate(&model, &mt, &tsit, &RunInfo::default()).unwrap();
    let diff: Vec<f64> = a
        .vertical_g
        .iter()
        .zip(&b.vertical_g)
        .map(|(x, y)| x - y)
        .collect();
    let rel = rms(&diff) / rms(&b.vertical_g);
    println!(
        "MT 30 rps: modal vs tsit45 {:.3} % RMS; steps {} vs {}",
        rel * 100.0,
        a.meta.stats.steps,
        b.meta.stats.steps
    );
    assert!(rel < 0.02, "{rel}");
    let c = simulate(&model, &mt_path_only, &sim, &RunInfo::default()).unwrap();
    let extra = a
        .gms_n_per_m
        .iter()
        .zip(&c.gms_n_per_m)
        .map(|(x, y)| x - y)
        .fold(f64::NEG_INFINITY, f64::max);
    assert!(
        extra > 1e6,
        "no off-path stiffness in the record: {extra} N/m"
    );
}
