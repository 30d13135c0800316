//! A campaign store of synthetic cases, for tests and benches of the evaluation: the plan of
//! a small campaign (the paper rig, every state of the shipped catalogue, one speed) whose
//! cases are written with constructed SAs instead of simulated ones, so thousands of cases cost
//! seconds. Each SA block is the gear's first three gearmesh harmonics plus pseudo-random
//! noise (a fixed linear congruential generator seeded by the case), and a faulty state adds a
//! once-per-revolution impulse whose height grows with the state's index: enough structure for
//! every feature to have a spread and for the detectors to separate the states.

#![allow(dead_code, clippy::expect_used)]

use std::path::Path;

use gear_experiment::OutDir;
use gear_experiment::campaign::config::{CampaignConfig, Resolved};
use gear_experiment::campaign::plan::Plan;
use gear_experiment::campaign::store::{self, CASE_FORMAT, CASE_VERSION, CaseResult};

/// Samples per gear revolution of the synthetic SAs.
pub const SAMPLES_PER_REV: usize = 256;
/// SA blocks per synthetic case.
pub const BLOCKS_PER_CASE: usize = 4;

/// The resolved campaign: `healthy` healthy and `faulty` faulty records per state, 45 rps.
pub fn campaign(healthy: usize, faulty: usize) -> Resolved {
    let text = format!(
        r#"[campaign]
name = "synthetic {healthy}/{faulty}"
speeds_rps = [45.0]
records_per_state = {faulty}
healthy_records = {healthy}
seconds_per_record = 0.2
revs_per_block = 2
seed = 7
train_fraction = 0.9
channel = "vertical"
"#
    );
    let config: CampaignConfig = toml::from_str(&text).expect("synthetic campaign parses");
    config
        .resolve_with("synthetic campaign", None)
        .expect("synthetic campaign resolves")
}

/// Cases of the campaign's plan.
pub fn cases(r: &Resolved) -> usize {
    Plan::new(r).len()
}

struct Lcg(u64);

impl Lcg {
    /// Uniform in [-1, 1) (Knuth's MMIX constants).
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }
}

/// Writes every case of `r`'s plan into `dir` (a campaign folder), unless `dir` already holds
/// them (a marker file names the campaign).
pub fn write_store(r: &Resolved, dir: &Path) {
    let marker = dir.join("synthetic-complete");
    let tag = format!("{} cases v{}", cases(r), CASE_VERSION);
    if std::fs::read_to_string(&marker).is_ok_and(|t| t == tag) {
        return;
    }
    let out = OutDir::create(dir).expect("store folder");
    let n = SAMPLES_PER_REV;
    let zg = 35.0;
    for case in Plan::new(r).iter() {
        let state_i = r.states.iter().position(|s| *s == case.state).unwrap_or(0);
        let faulty = !case.state.eq_ignore_ascii_case("healthy");
        let mut rng = Lcg(case.seed ^ (case.index as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15));
        let sa: Vec<Vec<f64>> = (0..BLOCKS_PER_CASE)
            .map(|_| {
                (0..n)
                    .map(|i| {
                        let t = i as f64 / n as f64;
                        let mesh: f64 = (1..=3)
                            .map(|h| (std::f64::consts::TAU * zg * h as f64 * t).sin() / h as f64)
                            .sum();
                        let impulse = if faulty && i == 3 {
                            0.5 * (1 + state_i) as f64
                        } else {
                            0.0
                        };
                        mesh + 0.2 * rng.next() + impulse
                    })
                    .collect()
            })
            .collect();
        let gms_sa = if case.record == 0 {
            (0..n)
                .map(|i| 4.4e8 + 1e7 * (std::f64::consts::TAU * zg * i as f64 / n as f64).cos())
                .collect()
        } else {
            Vec::new()
        };
        let result = CaseResult {
            format: CASE_FORMAT.into(),
            version: CASE_VERSION,
            key: case.key(),
            hash: case.hash.clone(),
            variant: case.variant,
            speed_rps: case.speed_rps,
            state: case.state.clone(),
            record: case.record,
            seed: case.seed,
            gms_mean_n_per_m: 4.4e8,
            gear_speed_hz: case.speed_rps * 18.0 / 35.0,
            revolutions: vec![2; BLOCKS_PER_CASE],
            samples_per_rev: n,
            pulse_problems: Vec::new(),
            simulate_wall_s: 0.0,
            realtime_factor: 1.0,
            sa_checksum: String::new(),
            record_files: Vec::new(),
            gms_sa_n_per_m: gms_sa,
            sa,
        };
        store::write(&out, &result).expect("synthetic case written");
    }
    std::fs::write(&marker, tag).expect("marker written");
}
