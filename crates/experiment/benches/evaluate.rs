//! `evaluate`: the campaign evaluation (features, fit, calibration, scoring, `features.csv`
//! and `manifest.csv`) of N stored synthetic cases (`tests/common/synthetic.rs`: the paper
//! rig's 12 states at one speed, 4 SA blocks of 256 samples per case), N ≈ 1,000 and 10,000.
//! Linear work gives a ratio of about 10 between the two; the in-memory leave-one-out
//! calibration this replaced refitted the standardiser once per healthy training block,
//! O(n²) in them. The stores are written once into the temp folder and reused.

#![allow(clippy::expect_used)]

#[path = "../tests/common/synthetic.rs"]
mod synthetic;

use criterion::{Criterion, criterion_group, criterion_main};
use gear_experiment::OutDir;
use gear_experiment::campaign::evaluate;

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("evaluate");
    g.sample_size(10);
    // (healthy, faulty) records per state: 85 + 11 × 83 = 998 cases, 850 + 11 × 832 = 10,002.
    for (healthy, faulty) in [(85, 83), (850, 832)] {
        let r = synthetic::campaign(healthy, faulty);
        let n = synthetic::cases(&r);
        let dir = std::env::temp_dir().join(format!("gearlab-evaluate-bench-{n}"));
        synthetic::write_store(&r, &dir);
        let out = OutDir::create(dir.join("report")).expect("report folder");
        g.bench_function(format!("cases_{n}"), |b| {
            b.iter(|| evaluate::evaluate(&r, &dir, &out).expect("evaluation"))
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
