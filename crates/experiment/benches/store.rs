//! `store`: what a run pays per case to count what the campaign still misses after it. Before
//! (#12 closing note), every case of every shard was read back in full (`store::find`: JSON,
//! the `.sa.npy` bytes, their FNV-1a checksum and the decoded SAs); now the completion marker
//! alone (`store::is_marked_current`: the JSON's format, version and hash). The case has the
//! shape of an `ml-dataset` case: 11 blocks of 4096 samples (360 kB of SAs).

#![allow(clippy::expect_used)]

use criterion::{Criterion, criterion_group, criterion_main};
use gear_experiment::OutDir;
use gear_experiment::campaign::plan::Case;
use gear_experiment::campaign::store::{self, CASE_FORMAT, CASE_VERSION, CaseResult, Found};

fn bench(c: &mut Criterion) {
    let dir = std::env::temp_dir().join(format!("gearlab-store-bench-{}", std::process::id()));
    let out = OutDir::create(&dir).expect("bench folder");
    let case = Case {
        index: 0,
        variant: 0,
        speed_rps: 45.0,
        state: "BT3".into(),
        record: 1,
        seed: 7,
        hash: "0123456789abcdef".into(),
    };
    let n = 4096;
    let result = CaseResult {
        format: CASE_FORMAT.into(),
        version: CASE_VERSION,
        key: case.key(),
        hash: case.hash.clone(),
        variant: 0,
        speed_rps: 45.0,
        state: "BT3".into(),
        record: 1,
        seed: 7,
        gms_mean_n_per_m: 4.4e8,
        gear_speed_hz: 23.14,
        revolutions: vec![2; 11],
        samples_per_rev: n,
        pulse_problems: Vec::new(),
        simulate_wall_s: 0.1,
        realtime_factor: 10.0,
        sa_checksum: String::new(),
        record_files: Vec::new(),
        gms_sa_n_per_m: Vec::new(),
        sa: (0..11)
            .map(|b| (0..n).map(|i| ((b * n + i) as f64 * 0.37).sin()).collect())
            .collect(),
    };
    store::write(&out, &result).expect("case written");
    assert!(matches!(store::find(&dir, &case), Found::Current(_)));
    assert!(store::is_marked_current(&dir, &case));
    let mut g = c.benchmark_group("store");
    g.bench_function("missing_count_full_read", |b| {
        b.iter(|| matches!(store::find(&dir, &case), Found::Current(_)))
    });
    g.bench_function("missing_count_marker", |b| {
        b.iter(|| store::is_marked_current(&dir, &case))
    });
    g.finish();
    let _ = std::fs::remove_dir_all(&dir);
}

criterion_group!(benches, bench);
criterion_main!(benches);
