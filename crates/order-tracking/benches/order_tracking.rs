//! A 60 s record at 50 kHz (3 M samples) from the raw tachometer to the synchronous average,
//! the difference signal and its envelope, single-threaded: `order_tracking::analyze`.
//! Target (issue 5): under 150 ms.

#![allow(clippy::unwrap_used, missing_docs)] // bench harness

use std::f64::consts::PI;
use std::hint::black_box;
use std::path::PathBuf;

use criterion::{Criterion, criterion_group, criterion_main};
use order_tracking::io::{Channel, Measurement};
use order_tracking::{AnalysisOptions, Rig, analyze};

const RIG: &str = r#"
sample_rate_hz = 50000.0
[channels]
acc = 0
tach = 1
[tach]
channel = "tach"
pulses_per_rev = 1
shaft = "input"
[shafts.input]
ratio_to_tach = 1.0
gear_teeth = [35]
"#;

fn record() -> Measurement {
    let fs = 50_000.0;
    let n = 3_000_000;
    // 30 rev/s with a slow ±4 % speed wobble: φ(t) = 30 t − (1.2 / 2π·0.1) cos(2π·0.1 t)
    let phi = |t: f64| 30.0 * t + 1.2 / (2.0 * PI * 0.1) * (1.0 - (2.0 * PI * 0.1 * t).cos());
    let mut acc = Vec::with_capacity(n);
    let mut tach = Vec::with_capacity(n);
    let mut state = 0x1234_5678_u64;
    for i in 0..n {
        let t = i as f64 / fs;
        let p = phi(t);
        state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1);
        let noise = ((state >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 0.2;
        acc.push(
            (2.0 * PI * 35.0 * p).cos()
                + 0.3 * (2.0 * PI * 70.0 * p).cos()
                + 0.05 * (2.0 * PI * 20.0 * p).cos()
                + noise,
        );
        // a pick-up pulse shape: high for the first 10 % of each revolution
        tach.push(if p.fract() < 0.1 { 5.0 } else { 0.0 });
    }
    Measurement {
        source: PathBuf::from("bench"),
        fs_hz: fs,
        channels: vec![
            Channel {
                name: "acc".into(),
                data: acc,
            },
            Channel {
                name: "tach".into(),
                data: tach,
            },
        ],
        pulse_times_s: None,
        notes: Vec::new(),
    }
}

fn bench(c: &mut Criterion) {
    let rig = Rig::from_toml_str(std::path::Path::new("bench-rig.toml"), RIG).unwrap();
    let m = record();
    let opts = AnalysisOptions::default();
    let a = analyze(&m, &rig, &opts).unwrap();
    eprintln!(
        "bench record: {} revolutions at {:.2} Hz, {} samples/rev",
        a.revolutions, a.speed_hz, a.samples_per_rev
    );
    let mut g = c.benchmark_group("order_tracking");
    g.sample_size(20);
    g.bench_function("60s_50kHz_raw_tach_to_sa_difference_envelope", |b| {
        b.iter(|| {
            let a = analyze(black_box(&m), &rig, &opts).unwrap();
            black_box(a.overall.envelope.len())
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
