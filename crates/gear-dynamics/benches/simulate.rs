//! `simulate`: one second of the paper's helical rig (18/35, β = 21.5°, 60 slices, PEM mesh with
//! DIN 7 profile errors), 45 rps, healthy and BT3, single thread, with the default integrator
//! (the modal exponential integrator, `modal_step_s` = 3 µs, order 2: the step at which the
//! first 30 GM harmonics have converged to < 1 %, see tests/convergence.rs). The realtime
//! factor is simulated seconds (1 s recorded + 0.25 s transient) per wall second:
//! 1.25 / median. `..._all` has every model addition on: pitch deviations (default), tip relief
//! and crowning on both wheels, and the transmission path to a casing sensor with two modes,
//! shaft and bearing tones and broadband noise. `..._MT_path_only` / `..._MT_off_path`: the missing
//! tooth at 30 rps without and with the tip-corner contact off the path of contact.

#![allow(clippy::expect_used)]

use criterion::{Criterion, criterion_group, criterion_main};
use gear_dynamics::{
    DynamicsParams, Model, PairGeometry, PathMode, RunInfo, Shaft, ShaftTone, SimulationParams,
    TransmissionParams, simulate,
};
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
    // Everything on.
    let mut modified = GearPairParams::paper_rig();
    for (m, start_deg) in [
        (&mut modified.pinion_modification, 30.0),
        (&mut modified.gear_modification, 25.0),
    ] {
        m.tip_relief_um = 10.0;
        m.tip_relief_start_roll_deg = Some(start_deg);
        m.crowning_um = 5.0;
    }
    let modified = modified.check().expect("modified rig");
    let mesh =
        TabulatedMesh::new(&modified, &stiffness, cat.get("BT3").expect("BT3")).expect("mesh");
    let mode = |f: f64, gv: f64, gh: f64| PathMode {
        frequency_hz: f,
        damping_ratio: 0.04,
        gain_vertical: gv,
        gain_horizontal: gh,
        gain_axial: 0.1,
    };
    let tone = |order: f64, a: f64| ShaftTone {
        shaft: Shaft::Input,
        order,
        amplitude_g: a,
        phase_deg: 0.0,
    };
    let all = SimulationParams {
        transmission: TransmissionParams {
            enabled: true,
            direct_vertical: 1.0,
            modes: vec![mode(3200.0, 0.8, 0.2), mode(6500.0, 0.3, 0.5)],
            shaft_tones: vec![tone(1.0, 0.05), tone(2.0, 0.02)],
            bearing_tones: vec![tone(3.57, 0.02)],
            noise_rms_g: 0.05,
            ..TransmissionParams::default()
        },
        ..sim.clone()
    };
    g.bench_function("paper_helical_1s_45rps_BT3_all", |b| {
        b.iter(|| simulate(&model, &mesh, &all, &RunInfo::default()).expect("simulate"))
    });
    // Contact off the path of contact (tip corners) on and off, MT at 30 rps (where the next
    // tooth after the gap engages early).
    for off_path in [false, true] {
        let sp = StiffnessParams {
            off_path_contact: off_path,
            ..stiffness.clone()
        };
        let mesh = TabulatedMesh::new(&pair, &sp, cat.get("MT").expect("MT")).expect("mesh");
        let at30 = SimulationParams {
            speed_rps: 30.0,
            ..sim.clone()
        };
        let tag = if off_path { "off_path" } else { "path_only" };
        g.bench_function(format!("paper_helical_1s_30rps_MT_{tag}"), |b| {
            b.iter(|| simulate(&model, &mesh, &at30, &RunInfo::default()).expect("simulate"))
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
