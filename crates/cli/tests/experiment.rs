//! The campaign through the real binary: a reduced campaign, shards + merge, resume after a
//! kill, and bad configs that must fail before any work starts.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // tests may unwrap

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_gearlab"))
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("gearlab-exp-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A campaign small enough for a test: two speeds would double the time, so one speed; the
/// states healthy, CT4, BT3 and MT; short records with a shorter transient and fewer slices.
const REDUCED: &str = r#"
[campaign]
name = "reduced test campaign"
speeds_rps = [45.0]
states = ["healthy", "CT4", "BT3", "MT"]
records_per_state = 2
healthy_records = 8
seconds_per_record = 0.35
revs_per_block = 2
seed = 7
train_fraction = 0.75

[overrides]
"simulation.transient_s" = 0.1
"simulation.snr_db" = 20.0
"simulation.speed_fluctuation_percent" = 0.3
"stiffness.slices" = 30
"#;

fn write_cfg(dir: &Path, text: &str) -> PathBuf {
    let p = dir.join("campaign.toml");
    std::fs::write(&p, text).unwrap();
    p
}

fn run_json(args: &[&str]) -> serde_json::Value {
    let out = bin().args(args).arg("--json").output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "gearlab {args:?} failed: {}\n{stdout}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_str(&stdout).unwrap_or_else(|e| panic!("not one JSON object ({e}): {stdout}"))
}

fn rows(v: &serde_json::Value) -> Vec<serde_json::Value> {
    v["table"].as_array().cloned().unwrap_or_default()
}

#[test]
fn reduced_campaign_table_shards_and_resume() {
    let dir = tmp("reduced");
    let cfg = write_cfg(&dir, REDUCED);
    let cfg_s = cfg.to_str().unwrap();

    // One run.
    let single = dir.join("single");
    let v = run_json(&["experiment", cfg_s, "--out", single.to_str().unwrap()]);
    let table = rows(&v);
    assert_eq!(v["complete"], true);
    let states: Vec<&str> = table.iter().filter_map(|r| r["state"].as_str()).collect();
    for s in ["healthy", "CT4", "BT3", "MT"] {
        assert!(states.contains(&s), "state {s} missing from {states:?}");
    }
    for r in &table {
        for hi in ["traditional", "sensitive"] {
            assert!(
                r[hi]["median_sigma"].as_f64().is_some(),
                "{hi} missing in {r}"
            );
        }
    }
    let row = |state: &str| table.iter().find(|r| r["state"] == state).unwrap().clone();
    // Healthy test records sit near 0σ (leave-one-out calibration: a new healthy record is
    // not a fault).
    for hi in ["traditional", "sensitive"] {
        let h = row("healthy")[hi]["median_sigma"].as_f64().unwrap();
        assert!(h.abs() < 3.0, "healthy test median {h}σ for the {hi} HI");
    }
    // A missing tooth is detected by both HIs.
    for hi in ["traditional", "sensitive"] {
        let mt = &row("MT")[hi];
        assert!(
            mt["median_sigma"].as_f64().unwrap() > 3.0 && mt["auc"].as_f64().unwrap() > 0.9,
            "MT not detected by the {hi} HI: {mt}"
        );
    }
    for f in [
        "summary.md",
        "evaluation.csv",
        "evaluation.json",
        "features.csv",
        "run-log.json",
        "claims.json",
    ] {
        assert!(single.join(f).exists(), "{f} missing");
    }
    let figs: Vec<String> = std::fs::read_dir(single.join("figures"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    for f in [
        "fig06_gms_sa",
        "fig07_spectrum_map",
        "fig08_trends",
        "fig10_segments",
        "fig11_hi",
    ] {
        assert!(
            figs.iter().any(|n| n.starts_with(f)),
            "figure {f} missing: {figs:?}"
        );
    }
    let summary = std::fs::read_to_string(single.join("summary.md")).unwrap();
    assert!(
        summary.contains("## Paper vs this run"),
        "no claims section"
    );
    let claims: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(single.join("claims.json")).unwrap())
            .unwrap();
    // The three mesh claims are always measurable (they need only the healthy mesh).
    let mesh = claims
        .as_array()
        .unwrap()
        .iter()
        .filter(|c| {
            c["id"]
                .as_str()
                .is_some_and(|i| i.starts_with("single_pair") || i.starts_with("gms_"))
        })
        .filter(|c| c["value"].is_number())
        .count();
    assert_eq!(mesh, 3, "{claims}");
    let total = v["computed"].as_u64().unwrap();
    assert_eq!(total, 8 + 3 * 2);

    // Rerun: nothing recomputed.
    let again = run_json(&["experiment", cfg_s, "--out", single.to_str().unwrap()]);
    assert_eq!(again["computed"], 0);
    assert_eq!(again["reused"].as_u64().unwrap(), total);

    // Three shards, then merge: the same table.
    let mut shard_dirs = Vec::new();
    for i in 1..=3 {
        let d = dir.join(format!("shard{i}"));
        let s = run_json(&[
            "experiment",
            cfg_s,
            "--out",
            d.to_str().unwrap(),
            "--shard",
            &format!("{i}/3"),
        ]);
        assert_eq!(
            s["complete"], false,
            "a shard alone is not the whole campaign"
        );
        shard_dirs.push(d);
    }
    let merged = dir.join("merged");
    let mut args: Vec<String> = vec!["merge".into()];
    args.extend(shard_dirs.iter().map(|d| d.display().to_string()));
    args.extend(["--out".to_string(), merged.display().to_string()]);
    let args_ref: Vec<&str> = args.iter().map(String::as_str).collect();
    let m = run_json(&args_ref);
    assert_eq!(rows(&m), table, "merged shards differ from the single run");

    // Resume after a kill: start a fresh run, kill it once some cases are saved, rerun.
    let killed = dir.join("killed");
    let mut child = bin()
        .args([
            "experiment",
            cfg_s,
            "--out",
            killed.to_str().unwrap(),
            "--json",
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    let done_files = |d: &Path| -> usize {
        let mut n = 0;
        let mut stack = vec![d.join("cases")];
        while let Some(p) = stack.pop() {
            if let Ok(rd) = std::fs::read_dir(&p) {
                for e in rd.flatten() {
                    let path = e.path();
                    if path.is_dir() {
                        stack.push(path);
                    } else if path.extension().is_some_and(|x| x == "json")
                        && !e.file_name().to_string_lossy().starts_with('.')
                    {
                        n += 1;
                    }
                }
            }
        }
        n
    };
    while done_files(&killed) < 3 && t0.elapsed() < Duration::from_secs(300) {
        if child.try_wait().unwrap().is_some() {
            break;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let _ = child.kill();
    let _ = child.wait();
    let saved = done_files(&killed) as u64;
    assert!(saved >= 1, "no case was saved before the kill");
    let resumed = run_json(&["experiment", cfg_s, "--out", killed.to_str().unwrap()]);
    assert_eq!(resumed["complete"], true);
    let computed = resumed["computed"].as_u64().unwrap();
    let reused = resumed["reused"].as_u64().unwrap();
    assert_eq!(computed + reused, total);
    assert_eq!(
        reused, saved,
        "every case saved before the kill is reused, no other"
    );
    assert_eq!(rows(&resumed), table, "a resumed run gives the same table");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_campaigns_fail_before_any_work_with_every_problem() {
    let dir = tmp("bad");
    let cfg = write_cfg(
        &dir,
        r#"
[campaign]
name = "bad"
speeds_rps = []
states = ["healthy", "CT9"]
records_per_state = 0
healthy_records = 10
seconds_per_record = 0.5
seed = 1

[overrides]
"gear.no_such_key" = 1.0

[sweep]
"simulation.no_such_key" = [1.0]
"#,
    );
    let out_dir = dir.join("out");
    let out = bin()
        .args([
            "experiment",
            cfg.to_str().unwrap(),
            "--out",
            out_dir.to_str().unwrap(),
            "--json",
        ])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let msg = v["error"].as_str().unwrap();
    for needle in [
        "campaign.speeds_rps",
        "CT9",
        "campaign.records_per_state",
        "sweep.simulation.no_such_key",
    ] {
        assert!(msg.contains(needle), "{needle:?} not reported in: {msg}");
    }
    assert!(!out_dir.exists(), "work started despite a bad config");

    // Unknown keys are named.
    let cfg = write_cfg(&dir, "[campaign]\nname = \"x\"\nspeed_rps = [45.0]\n");
    let out = bin()
        .args(["experiment", cfg.to_str().unwrap(), "--json"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(v["error"].as_str().unwrap().contains("speed_rps"), "{v}");
    let _ = std::fs::remove_dir_all(&dir);
}
