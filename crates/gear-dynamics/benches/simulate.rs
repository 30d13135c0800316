//! `simulate`: one second of the paper's helical rig (18/35, β = 21.5°, 60 slices, PEM mesh with
//! DIN 7 profile errors), 45 rps, healthy and BT3, single thread, with the default integrator
//! (the modal exponential integrator, `modal_step_s` = 3 µs, order 2: the step at which the
//! first 30 GM harmonics have converged to < 1 %, see tests/convergence.rs). The realtime
//! factor is simulated seconds (1 s recorded + 0.25 s transient) per wall second:
//! 1.25 / median. `..._all` has every model addition on: off-path (tip-corner) contact, pitch
//! deviations (default), tip relief and crowning on both wheels, and the transmission path to a
//! casing sensor with two modes, shaft and bearing tones and broadband noise. `..._MT_path_only` / `..._MT_off_path`: the missing
//! tooth at 30 rps without and with the tip-corner contact off the path of contact.
//! `..._ml_dataset` has the settings of `configs/ml-dataset.toml` (0.3 % speed fluctuation, 20 dB SNR).

#![allow(clippy::expect_used)]

use criterion::measurement::{Measurement, ValueFormatter};
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use gear_dynamics::{
    DynamicsParams, Model, PairGeometry, PathMode, RunInfo, Shaft, ShaftTone, SimulationParams,
    TransmissionParams, simulate,
};
use gear_geom::{FaultCatalogue, GearPairParams};
use mesh_stiffness::{StiffnessParams, TabulatedMesh};

/// The records both groups time: (name, mesh, settings), with the model they run on.
struct Cases {
    model: Model,
    cases: Vec<(String, TabulatedMesh, SimulationParams)>,
}

fn cases() -> Cases {
    let pair = GearPairParams::paper_rig().check().expect("paper rig");
    let geom = PairGeometry::from_pair(&pair).expect("geometry");
    let cat = FaultCatalogue::embedded().expect("catalogue");
    let stiffness = StiffnessParams::default();
    let mesh_of = |sp: &StiffnessParams, state: &str| {
        TabulatedMesh::new(&pair, sp, cat.get(state).expect("state")).expect("mesh")
    };
    let healthy = mesh_of(&stiffness, "healthy");
    let model = Model::new(&DynamicsParams::default(), geom, &healthy).expect("model");
    let sim = SimulationParams {
        duration_s: 1.0,
        speed_rps: 45.0,
        ..SimulationParams::default()
    };
    let mut cases = vec![
        (
            "paper_helical_1s_45rps_healthy".to_string(),
            healthy,
            sim.clone(),
        ),
        (
            "paper_helical_1s_45rps_BT3".into(),
            mesh_of(&stiffness, "BT3"),
            sim.clone(),
        ),
        // The ml-dataset campaign's settings (configs/ml-dataset.toml): 0.3 % speed
        // fluctuation (the motor profile evaluated at every step) and 20 dB SNR.
        (
            "paper_helical_1s_45rps_BT3_ml_dataset".into(),
            mesh_of(&stiffness, "BT3"),
            SimulationParams {
                speed_fluctuation_percent: 0.3,
                snr_db: Some(20.0),
                ..sim.clone()
            },
        ),
    ];
    let (mesh, all) = everything_on(&stiffness, &cat, &sim);
    cases.push(("paper_helical_1s_45rps_BT3_all".into(), mesh, all));
    // Contact off the path of contact (tip corners) off and on, MT at 30 rps (where the next
    // tooth after the gap engages early).
    for (off_path, tag) in [(false, "path_only"), (true, "off_path")] {
        let sp = StiffnessParams {
            off_path_contact: off_path,
            ..stiffness.clone()
        };
        cases.push((
            format!("paper_helical_1s_30rps_MT_{tag}"),
            mesh_of(&sp, "MT"),
            SimulationParams {
                speed_rps: 30.0,
                ..sim.clone()
            },
        ));
    }
    Cases { model, cases }
}

/// Times every case in group `name` of `c` (10 samples of at least 20 s).
fn run<M: Measurement>(c: &mut Criterion<M>, name: &str) {
    let Cases { model, cases } = cases();
    let mut g = c.benchmark_group(name);
    g.sample_size(10);
    g.warm_up_time(std::time::Duration::from_millis(500));
    g.measurement_time(std::time::Duration::from_secs(20));
    for (case, mesh, sim) in &cases {
        g.bench_function(case.as_str(), |b| {
            b.iter(|| simulate(&model, mesh, sim, &RunInfo::default()).expect("simulate"))
        });
    }
    g.finish();
}

/// `simulate`: every case in wall time.
fn bench(c: &mut Criterion) {
    run(c, "simulate");
}

/// The BT3 mesh and simulation settings with every model addition on: off-path (tip-corner)
/// contact, pitch deviations (default), tip relief and crowning on both wheels, and the
/// transmission path to a casing sensor with two modes, shaft and bearing tones and broadband
/// noise.
fn everything_on(
    stiffness: &StiffnessParams,
    cat: &FaultCatalogue,
    sim: &SimulationParams,
) -> (TabulatedMesh, SimulationParams) {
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
    let sp = StiffnessParams {
        off_path_contact: true,
        ..stiffness.clone()
    };
    let mesh = TabulatedMesh::new(&modified, &sp, cat.get("BT3").expect("BT3")).expect("mesh");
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
    (mesh, all)
}

/// CPU time of the benchmark thread (Linux `/proc/thread-self/stat`, utime + stime, in clock
/// ticks of 10 ms): on a machine shared with other jobs the wall time measures the load as
/// much as the code, the thread's CPU time does not. Reported in ms; each sample runs ≥ 2 s,
/// so the tick is ≤ 0.5 % of a sample.
struct ThreadCpu;

fn thread_cpu_ns() -> u64 {
    let stat = std::fs::read_to_string("/proc/thread-self/stat").unwrap_or_default();
    let rest = stat.rsplit_once(") ").map_or("", |(_, r)| r);
    let f: Vec<u64> = rest
        .split_whitespace()
        .map(|x| x.parse().unwrap_or(0))
        .collect();
    // Fields 14 and 15 of proc(5) (utime, stime); `rest` starts at field 3.
    let ticks = f.get(11).copied().unwrap_or(0) + f.get(12).copied().unwrap_or(0);
    ticks * 10_000_000
}

struct MsFormatter;

impl ValueFormatter for MsFormatter {
    fn scale_values(&self, _typical: f64, values: &mut [f64]) -> &'static str {
        for v in values.iter_mut() {
            *v /= 1e6;
        }
        "ms CPU"
    }
    fn scale_throughputs(
        &self,
        _typical: f64,
        _throughput: &Throughput,
        values: &mut [f64],
    ) -> &'static str {
        for v in values.iter_mut() {
            *v /= 1e6;
        }
        "ms CPU"
    }
    fn scale_for_machines(&self, _values: &mut [f64]) -> &'static str {
        "ns"
    }
}

impl Measurement for ThreadCpu {
    type Intermediate = u64;
    type Value = u64;
    fn start(&self) -> u64 {
        thread_cpu_ns()
    }
    fn end(&self, i: u64) -> u64 {
        thread_cpu_ns().saturating_sub(i)
    }
    fn add(&self, a: &u64, b: &u64) -> u64 {
        a + b
    }
    fn zero(&self) -> u64 {
        0
    }
    fn to_f64(&self, v: &u64) -> f64 {
        *v as f64
    }
    fn formatter(&self) -> &dyn ValueFormatter {
        &MsFormatter
    }
}

/// `simulate_cpu`: the same cases in thread CPU time (on a machine shared with other jobs the
/// wall time measures the load as much as the code).
fn bench_cpu(c: &mut Criterion<ThreadCpu>) {
    run(c, "simulate_cpu");
}

criterion_group!(benches, bench);
criterion_group! {
    name = cpu;
    config = Criterion::default().with_measurement(ThreadCpu);
    targets = bench_cpu
}
criterion_main!(benches, cpu);
