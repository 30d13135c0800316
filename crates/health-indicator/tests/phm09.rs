//! The real-data check on the PHM09 helical subset (not in the repository): fit on helical1
//! (healthy), score helical2 (chipped 24-tooth gear on the idler shaft), per speed and channel,
//! with a file-level split. Prints both HIs' AUC and median σ. Skips when the data are absent.
//!
//! Run: `cargo test -p health-indicator --release --test phm09 -- --ignored --nocapture`.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::path::{Path, PathBuf};

use health_indicator::eval::{evaluate_split, group_folds, split_groups, split_records};
use health_indicator::{
    CalibrationMethod, FeatureParams, Features, GearRef, HealthIndicator, SensitiveHi,
    TraditionalHi, auc,
};
use order_tracking::{AnalysisOptions, Rig, analyze, read_measurement};

/// Idler revolutions per synchronous average (a 4 s file holds ~39 at 30 Hz, ~65 at 50 Hz).
const REVS_PER_BLOCK: usize = 4;

/// `PHM_CALIBRATION=group` selects the leave-one-file-out calibration.
fn calibration() -> CalibrationMethod {
    match std::env::var("PHM_CALIBRATION").as_deref() {
        Ok("group") => CalibrationMethod::LeaveOneGroupOut,
        _ => CalibrationMethod::LeaveOneOut,
    }
}

fn data_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data/phm09")
}

fn rig() -> Rig {
    Rig::load(Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs/phm09-helical.toml"))
        .unwrap()
}

struct FileBlocks {
    file: String,
    blocks: Vec<Vec<f64>>,
    bandwidth: u32,
}

fn blocks(path: &Path, rig: &Rig, channel: &str) -> FileBlocks {
    let m = read_measurement(path, rig).unwrap();
    let opts = AnalysisOptions {
        shaft: Some("idler".into()),
        channel: Some(channel.into()),
        revs_per_block: Some(REVS_PER_BLOCK),
        ..AnalysisOptions::default()
    };
    let a = analyze(&m, rig, &opts).unwrap();
    // Content ends at the anti-alias cut-off (or the original Nyquist frequency).
    let top_hz = a
        .anti_alias_cutoff_hz
        .unwrap_or(0.5 * m.fs_hz)
        .min(0.5 * m.fs_hz);
    FileBlocks {
        file: path.file_name().unwrap().to_string_lossy().into_owned(),
        blocks: a.blocks.into_iter().map(|b| b.sa).collect(),
        bandwidth: (top_hz / a.speed_hz).floor() as u32,
    }
}

#[test]
#[ignore = "reads 16 PHM09 files (~1 min in release); run with --ignored"]
fn phm09_helical_fit_on_healthy_score_chipped() {
    let dir = data_dir();
    if !dir.join("helical1_30hz_High_1.zip").exists() {
        eprintln!("skipped: PHM09 data not found at {}", dir.display());
        return;
    }
    let rig = rig();
    let gear = GearRef::new("phm09-helical", "idler", "z24", 24);
    let shaft_teeth = [48, 24];
    println!(
        "speed channel      HI           split         n_tr n_h n_f  AUC    median σ (healthy / chipped)"
    );
    for speed in [30, 50] {
        for channel in ["input_side", "output_side"] {
            let mut healthy = Vec::new();
            let mut faulty = Vec::new();
            for load in ["High", "Low"] {
                for run in [1, 2] {
                    let h = dir.join(format!("helical1_{speed}hz_{load}_{run}.zip"));
                    let f = dir.join(format!("helical2_{speed}hz_{load}_{run}.zip"));
                    healthy.push(blocks(&h, &rig, channel));
                    faulty.push(blocks(&f, &rig, channel));
                }
            }
            let bw = healthy
                .iter()
                .chain(&faulty)
                .map(|f| f.bandwidth)
                .min()
                .unwrap();
            let params = FeatureParams {
                bandwidth_orders: Some(bw),
                ..FeatureParams::default()
            };
            let feats = |fb: &[FileBlocks]| -> (Vec<Features>, Vec<String>) {
                let mut out = Vec::new();
                let mut groups = Vec::new();
                for f in fb {
                    for sa in &f.blocks {
                        out.push(Features::compute(sa, &gear, &shaft_teeth, &params).unwrap());
                        groups.push(f.file.clone());
                    }
                }
                (out, groups)
            };
            let (h, groups) = feats(&healthy);
            let (f_high, _) = feats(&faulty[..2]);
            let (f_low, _) = feats(&faulty[2..]);
            let (f, _) = feats(&faulty);
            let states = vec![
                ("chipped".to_string(), f),
                ("chipped High".to_string(), f_high),
                ("chipped Low".to_string(), f_low),
            ];
            let his: [&dyn HealthIndicator; 2] = [&TraditionalHi, &SensitiveHi::default()];
            for hi in his {
                let mut splits = vec![
                    (
                        "files seed0".to_string(),
                        split_groups(&groups, 0.1, 0).unwrap(),
                    ),
                    (
                        "records 90/10".to_string(),
                        split_records(h.len(), 0.1, 0).unwrap(),
                    ),
                ];
                for (i, s) in group_folds(&groups).into_iter().enumerate() {
                    splits.push((format!("file-out {i}"), s));
                }
                let mut pooled_h = Vec::new();
                let mut pooled_f = Vec::new();
                let mut pooled_fh = Vec::new();
                let mut pooled_fl = Vec::new();
                for (name, split) in &splits {
                    let (ev, _) =
                        evaluate_split(hi, &h, Some(&groups), split, &states, calibration())
                            .unwrap();
                    let a = ev.rows[1].auc.unwrap();
                    assert!((0.0..=1.0).contains(&a));
                    if name.starts_with("file-out") {
                        pooled_h.extend(ev.sigmas[0].iter().copied());
                        pooled_f.extend(ev.sigmas[1].iter().copied());
                        pooled_fh.extend(ev.sigmas[2].iter().copied());
                        pooled_fl.extend(ev.sigmas[3].iter().copied());
                        continue;
                    }
                    let test_file = &groups[split.test[0]];
                    println!(
                        "{speed:>3} Hz {channel:12} {:12} {name:13} {:4} {:3} {:3}  {a:.3}  {:8.2} / {:8.2}   AUC High {:.3} Low {:.3}  (test: {})",
                        hi.name(),
                        ev.n_train,
                        ev.rows[0].n,
                        ev.rows[1].n,
                        ev.rows[0].median_sigma,
                        ev.rows[1].median_sigma,
                        ev.rows[2].auc.unwrap(),
                        ev.rows[3].auc.unwrap(),
                        if name.starts_with("files") {
                            test_file.as_str()
                        } else {
                            "blocks"
                        },
                    );
                }
                let a = auc(&pooled_h, &pooled_f).unwrap();
                println!(
                    "{speed:>3} Hz {channel:12} {:12} {:13} {:>4} {:3} {:3}  {a:.3}  {:8.2} / {:8.2}   AUC High {:.3} Low {:.3}",
                    hi.name(),
                    "file-out pool",
                    "-",
                    pooled_h.len(),
                    pooled_f.len() / 4,
                    health_indicator::eval::median(&pooled_h),
                    health_indicator::eval::median(&pooled_f),
                    auc(&pooled_h, &pooled_fh).unwrap(),
                    auc(&pooled_h, &pooled_fl).unwrap(),
                );
            }
            println!("    (bandwidth {bw} orders, {REVS_PER_BLOCK} revolutions per block)");
        }
    }
}
