//! `simulate`: one second of the paper's helical rig (18/35, β = 21.5°, 60 slices, PEM mesh with
//! DIN 7 profile errors), 45 rps, healthy and BT3, single thread, with the default integrator
//! (the modal exponential integrator, `modal_step_s` = 3 µs, order 2: the step at which the
//! first 30 GM harmonics have converged to < 1 %, see tests/convergence.rs). The realtime
//! factor is simulated seconds (1 s recorded + 0.25 s transient) per wall second:
//! 1.25 / median.

#![allow(clippy::expect_used)]

use criterion::{Criterion, criterion_group, criterion_main};
use gear_dynamics::{DynamicsParams, Model, PairGeometry, RunInfo, SimulationParams, simulate};
use gear_geom::{FaultCatalogue, GearPairParams};
use mesh_stiffness::{StiffnessParams, TabulatedMesh};

fn bench(c: &mut Criterion) {
    let pair = GearPairParams::paper_rig().check().expect("paper rig");
    let geom = PairGeometry::from_pair(&pair).expect("geometry");
    let cat = FaultCatalogue::embedded().expect("catalogue");
    let stiffness = StiffnessParams::default();
    let healthy =
        TabulatedMesh::new(&pair, &stiffness, cat.get("healthy").expect("healthy")).expect("mesh");
    let model = Model::new(&DynamicsParams::default(), geom, &healthy).expect("model");
    let sim = SimulationParams {
        duration_s: 1.0,
        speed_rps: 45.0,
        ..SimulationParams::default()
    };
    let mut g = c.benchmark_group("simulate");
    g.sample_size(10);
    g.warm_up_time(std::time::Duration::from_millis(500));
    g.measurement_time(std::time::Duration::from_secs(20));
    for state in ["healthy", "BT3"] {
        let mesh =
            TabulatedMesh::new(&pair, &stiffness, cat.get(state).expect("state")).expect("mesh");
        g.bench_function(format!("paper_helical_1s_45rps_{state}"), |b| {
            b.iter(|| simulate(&model, &mesh, &sim, &RunInfo::default()).expect("simulate"))
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
