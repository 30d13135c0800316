//! Issue #12's campaign defects through the real binary: each one fails before any work with a
//! message naming the key, or gives the right table; a second campaign into the same folder is
//! refused; a corrupt case is caught on resume and on merge.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // tests may unwrap

use std::path::{Path, PathBuf};
use std::process::Command;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_gearlab"))
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("gearlab-guard-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A tiny campaign: 3 states at one speed, short records.
fn tiny(extra_campaign: &str, extra: &str) -> String {
    format!(
        r#"
[campaign]
name = "tiny"
speeds_rps = [45.0]
states = ["healthy", "BT3", "MT"]
records_per_state = 1
healthy_records = 4
seconds_per_record = 0.2
revs_per_block = 2
seed = 3
train_fraction = 0.75
{extra_campaign}

[overrides]
"simulation.transient_s" = 0.05
"stiffness.slices" = 20
{extra}
"#
    )
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// Runs `gearlab ARGS --json`; returns (success, JSON).
fn run(args: &[&str]) -> (bool, serde_json::Value) {
    let out = bin().args(args).arg("--json").output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    let v = serde_json::from_str(&stdout)
        .unwrap_or_else(|e| panic!("not one JSON object ({e}): {stdout}"));
    (out.status.success(), v)
}

fn fails_naming(cfg: &Path, out: &Path, needles: &[&str]) {
    let (ok, v) = run(&[
        "experiment",
        cfg.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(!ok, "accepted: {v}");
    let msg = v["error"].as_str().unwrap();
    for n in needles {
        assert!(msg.contains(n), "{n:?} not named in: {msg}");
    }
    assert!(
        !out.exists(),
        "work started (output folder created) despite: {msg}"
    );
    // The dry run refuses it too.
    let (ok, _) = run(&["experiment", cfg.to_str().unwrap(), "--dry-run"]);
    assert!(!ok, "--dry-run accepted what the run refuses");
}

#[test]
fn bad_plans_fail_before_work_naming_the_key() {
    let dir = tmp("plans");
    let out = dir.join("out");
    let cases: Vec<(&str, String, Vec<&str>)> = vec![
        (
            "dup-speed",
            tiny("", "").replace("[45.0]", "[45.0, 45.0]"),
            vec!["campaign.speeds_rps[1]", "45rps"],
        ),
        (
            "dup-speed-rounded",
            tiny("", "").replace("[45.0]", "[45.0, 45.0000001]"),
            vec!["campaign.speeds_rps[1]"],
        ),
        (
            "dup-state",
            tiny("", "").replace("\"BT3\", \"MT\"]", "\"MT\", \"MT\"]"),
            vec!["campaign.states[2]", "twice"],
        ),
        (
            "sweep-speed",
            tiny("", "\n[sweep]\n\"simulation.speed_rps\" = [10.0, 20.0]\n"),
            vec!["sweep.simulation.speed_rps", "campaign.speeds_rps"],
        ),
        (
            "huge-record",
            tiny("", "").replace("seconds_per_record = 0.2", "seconds_per_record = 1e9"),
            vec!["campaign.seconds_per_record", "samples"],
        ),
        (
            "huge-block",
            tiny("", "").replace("revs_per_block = 2", "revs_per_block = 1000000000"),
            vec!["campaign.speeds_rps[0]", "revs_per_block"],
        ),
        (
            "slow",
            tiny("", "").replace("[45.0]", "[1e-6]"),
            vec!["campaign.speeds_rps[0]", "gear revolutions"],
        ),
        (
            "short",
            tiny("", "").replace("seconds_per_record = 0.2", "seconds_per_record = 0.001"),
            vec!["campaign.speeds_rps[0]", "gear revolutions"],
        ),
        (
            "long-transient",
            tiny("", "").replace(
                "\"simulation.transient_s\" = 0.05",
                "\"simulation.transient_s\" = 1e9",
            ),
            vec!["samples"],
        ),
        (
            "aliased",
            tiny("", "").replace("[45.0]", "[5000.0]"),
            vec!["campaign.speeds_rps[0]", "alias"],
        ),
        // Issue 12: a catalogue state named `../x` made every case of it fail at the write;
        // now refused when the plan is made (catalogue `evil.toml`, written below).
        (
            "unsafe-state-name",
            tiny("catalogue = \"evil.toml\"", "").replace("\"BT3\", \"MT\"]", "\"../x\"]"),
            vec![
                "campaign.states[1]",
                "\"../x\"",
                "cannot name a case folder",
            ],
        ),
    ];
    write(
        &dir,
        "evil.toml",
        "[[state]]\nname = \"healthy\"\n\n[[state]]\nname = \"../x\"\ndamage = { kind = \"missing\" }\n",
    );
    for (name, text, needles) in cases {
        let cfg = write(&dir, &format!("{name}.toml"), &text);
        fails_naming(&cfg, &out, &needles);
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn dry_run_counts_ten_million_cases_arithmetically() {
    let dir = tmp("dry");
    let text = tiny("", "").replace("healthy_records = 4", "healthy_records = 9999998");
    let cfg = write(&dir, "big.toml", &text);
    let (ok, v) = run(&[
        "experiment",
        cfg.to_str().unwrap(),
        "--dry-run",
        "--shard",
        "3/4",
    ]);
    assert!(ok, "{v}");
    // 9 999 998 healthy + 1 BT3 + 1 MT = 10^7 cases; shard 3 of 4 owns every 4th from index 2.
    assert_eq!(v["cases"], 10_000_000);
    assert_eq!(v["shard_cases"], 2_500_000);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn store_refuses_other_campaigns_and_catches_corruption() {
    let dir = tmp("store");
    let cfg = write(&dir, "a.toml", &tiny("", ""));
    let out = dir.join("out");
    let (ok, first) = run(&[
        "experiment",
        cfg.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(ok, "{first}");
    assert_eq!(first["complete"], true);
    let table = first["table"].clone();

    // Another campaign into the same folder is refused, naming the one already there.
    let other = write(
        &dir,
        "b.toml",
        &tiny("", "").replace("seed = 3", "seed = 4"),
    );
    let (ok, v) = run(&[
        "experiment",
        other.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(!ok, "{v}");
    let msg = v["error"].as_str().unwrap();
    assert!(
        msg.contains("another campaign") && msg.contains("tiny"),
        "{msg}"
    );

    // A held lock (a live process: this test's own pid) makes a second run fail clearly.
    let lock = out.join(".gearlab.lock");
    let host = std::fs::read_to_string("/proc/sys/kernel/hostname").unwrap_or_default();
    std::fs::write(&lock, format!("{} {}\n", std::process::id(), host.trim())).unwrap();
    let (ok, v) = run(&[
        "experiment",
        cfg.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(!ok, "{v}");
    assert!(
        v["error"]
            .as_str()
            .unwrap()
            .contains("another gearlab campaign is running"),
        "{v}"
    );
    // A lock left by a dead process (pid far above pid_max) is taken over.
    std::fs::write(&lock, format!("4294967 {}\n", host.trim())).unwrap();

    // One flipped bit in a cached SA: resume recomputes exactly that case, same table.
    let npy = out.join("cases/v0/45rps/BT3/r000.sa.npy");
    let mut bytes = std::fs::read(&npy).unwrap();
    let last = bytes.len() - 3;
    bytes[last] ^= 0x10;
    std::fs::write(&npy, &bytes).unwrap();
    // A stale temp file of a killed run is removed.
    std::fs::write(
        out.join("cases/.r009.json.0123456789abcdef.gearlab-tmp"),
        b"x",
    )
    .unwrap();
    let (ok, v) = run(&[
        "experiment",
        cfg.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(ok, "{v}");
    assert_eq!(v["computed"], 1, "{v}");
    let bad = v["recomputed_corrupt"].as_array().unwrap();
    assert_eq!(bad.len(), 1, "{v}");
    assert!(bad[0].as_str().unwrap().contains("BT3/r000"), "{v}");
    assert_eq!(v["table"], table, "recomputed case changed the table");
    assert!(
        !out.join("cases/.r009.json.0123456789abcdef.gearlab-tmp")
            .exists()
    );
    assert!(!lock.exists(), "lock left behind");

    // Merge names a damaged case file instead of calling it missing.
    std::fs::write(&npy, &bytes).unwrap();
    let (ok, v) = run(&[
        "merge",
        out.to_str().unwrap(),
        "--out",
        dir.join("m").to_str().unwrap(),
    ]);
    assert!(!ok, "{v}");
    let msg = v["error"].as_str().unwrap();
    assert!(
        msg.contains("r000.sa.npy") && msg.contains("checksum"),
        "{msg}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn user_catalogue_state_runs_through_stiffness_simulate_and_experiment() {
    let dir = tmp("catalogue");
    let cat = write(
        &dir,
        "faults.toml",
        r#"
[[state]]
name = "healthy"
member = "gear"
tooth = 0

[[state]]
name = "TIP20"
member = "gear"
tooth = 0
description = "a user's tip loss of 20 % over the whole face"
damage = { kind = "tip_loss", height_fraction = 0.2 }
"#,
    );
    let c = cat.to_str().unwrap();
    let (ok, v) = run(&["stiffness", "--catalogue", c, "--fault", "TIP20"]);
    assert!(ok, "{v}");
    let s = v.to_string();
    assert!(s.contains("TIP20"), "{s}");
    let out = dir.join("sim");
    let (ok, v) = run(&[
        "simulate",
        "--catalogue",
        c,
        "--fault",
        "TIP20",
        "--seconds",
        "0.05",
        "--transient-s",
        "0.02",
        "--plot",
        "none",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(ok, "{v}");
    assert_eq!(v["state"], "TIP20");
    // Unknown in the shipped catalogue: the error lists the catalogue used.
    let (ok, v) = run(&[
        "simulate",
        "--fault",
        "TIP20",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(!ok);
    assert!(v["error"].as_str().unwrap().contains("TIP20"), "{v}");

    let text = tiny("catalogue = \"faults.toml\"", "").replace("\"BT3\", \"MT\"", "\"TIP20\"");
    let cfg = write(&dir, "c.toml", &text);
    let eo = dir.join("exp");
    let (ok, v) = run(&[
        "experiment",
        cfg.to_str().unwrap(),
        "--out",
        eo.to_str().unwrap(),
    ]);
    assert!(ok, "{v}");
    let states: Vec<String> = v["table"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["state"].as_str().unwrap().to_string())
        .collect();
    assert_eq!(states, ["healthy", "TIP20"]);
    // Editing the catalogue changes every case's hash: nothing stale is reused.
    let edited = std::fs::read_to_string(&cat)
        .unwrap()
        .replace("height_fraction = 0.2", "height_fraction = 0.3");
    std::fs::write(&cat, edited).unwrap();
    let eo2 = dir.join("exp2");
    let (ok, v2) = run(&[
        "experiment",
        cfg.to_str().unwrap(),
        "--out",
        eo2.to_str().unwrap(),
    ]);
    assert!(ok, "{v2}");
    let gms = |v: &serde_json::Value| v["table"][1]["gms_mean_n_per_m"].as_f64().unwrap();
    assert!(
        gms(&v2) < gms(&v),
        "a larger tip loss must lower the mean GMS"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn ml_dataset_mode_keeps_records_and_writes_a_manifest_and_quoted_tables() {
    let dir = tmp("ml");
    let text = tiny(
        "keep_records = true\ndetectors = [\"diff.fm4\", \"sa.fm0\"]",
        "\n[sweep]\n\"simulation.snr_db\" = [20.0, 30.0]\n\"simulation.load_nm\" = [15.0, 20.0]\n",
    );
    // Two speeds: their feature sets differ (segments up to each speed's bandwidth).
    let text = text.replace("speeds_rps = [45.0]", "speeds_rps = [45.0, 30.0]");
    let cfg = write(&dir, "ml.toml", &text);
    let out = dir.join("out");
    let (ok, v) = run(&[
        "experiment",
        cfg.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(ok, "{v}");
    // 4 variants × 2 speeds × (4 healthy + 2 faulty) records.
    let n_records = 4 * 2 * 6;
    // features.csv: one header, every row as long as it (the csv reader is strict).
    let mut fr = csv::Reader::from_path(out.join("features.csv")).unwrap();
    let fh = fr.headers().unwrap().len();
    let frows: Vec<csv::StringRecord> = fr.records().map(|r| r.unwrap()).collect();
    assert!(frows.len() >= n_records && frows.iter().all(|r| r.len() == fh));
    let mut rd = csv::Reader::from_path(out.join("manifest.csv")).unwrap();
    let header = rd.headers().unwrap().clone();
    for col in [
        "case",
        "variant",
        "state",
        "seed",
        "sa_npy",
        "vertical_npy",
        "tach_npy",
        "diff.fm4",
    ] {
        assert!(
            header.iter().any(|h| h == col),
            "manifest lacks {col}: {header:?}"
        );
    }
    let rows: Vec<csv::StringRecord> = rd.records().map(|r| r.unwrap()).collect();
    assert_eq!(rows.len(), n_records);
    let vi = header.iter().position(|h| h == "vertical_npy").unwrap();
    let li = header.iter().position(|h| h == "variant").unwrap();
    for r in &rows {
        assert!(out.join(&r[vi]).is_file(), "kept record {} missing", &r[vi]);
        assert_eq!(r.len(), header.len());
    }
    // A two-key variant label holds a comma and stays one field.
    assert!(
        rows.iter().any(|r| r[li].contains(',')),
        "labels: {:?}",
        rows.iter().map(|r| r[li].to_string()).collect::<Vec<_>>()
    );
    let mut ev = csv::Reader::from_path(out.join("evaluation.csv")).unwrap();
    let eh = ev.headers().unwrap().clone();
    for col in [
        "trad_median_sigma",
        "sens_auc",
        "diff.fm4_median_sigma",
        "sa.fm0_auc",
    ] {
        assert!(
            eh.iter().any(|h| h == col),
            "evaluation.csv lacks {col}: {eh:?}"
        );
    }
    let erows: Vec<csv::StringRecord> = ev.records().map(|r| r.unwrap()).collect();
    assert_eq!(
        erows.len(),
        4 * 2 * 3,
        "4 variants × 2 speeds × (healthy test + 2 states)"
    );
    for r in &erows {
        assert_eq!(r.len(), eh.len(), "a row split by an unquoted comma: {r:?}");
    }
    // The JSON table carries the extra detectors per row.
    let t = v["table"].as_array().unwrap();
    assert!(
        t.iter().all(|r| r["diff.fm4"]["median_sigma"].is_number()),
        "{}",
        t[0]
    );
    // An unknown detector is refused before work.
    let bad = write(&dir, "bad.toml", &tiny("detectors = [\"nonsense\"]", ""));
    fails_naming(
        &bad,
        &dir.join("bad-out"),
        &["campaign.detectors[0]", "nonsense"],
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// A user's campaign without `[overrides]` of noise or speed fluctuation (the embedded model has
/// neither) simulated every healthy record identically (the records differ only by a seed
/// that changes nothing), so the "test" records repeated the training records: an in-sample
/// evaluation, reported without a word. The run and the dry run now warn, naming the keys
/// that give records their own randomness; with either set, no warning.
#[test]
fn a_campaign_whose_records_are_all_identical_is_warned_about() {
    let dir = tmp("identical");
    let cfg = write(&dir, "quiet.toml", &tiny("", ""));
    let (ok, v) = run(&["experiment", cfg.to_str().unwrap(), "--dry-run"]);
    assert!(ok, "{v}");
    let w = v["warnings"].as_array().unwrap();
    assert_eq!(w.len(), 1, "{v}");
    let w = w[0].as_str().unwrap();
    for want in [
        "variant base: every record of a state and speed is the same",
        "simulation.snr_db",
        "simulation.speed_fluctuation_percent",
        "in-sample",
    ] {
        assert!(w.contains(want), "{want:?} not in {w}");
    }
    // what the warning says is so: the healthy records' features are identical
    let out = dir.join("out");
    let (ok, v) = run(&[
        "experiment",
        cfg.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(ok, "{v}");
    assert_eq!(v["warnings"].as_array().unwrap().len(), 1, "{v}");
    let manifest = std::fs::read_to_string(out.join("manifest.csv")).unwrap();
    let healthy: Vec<&str> = manifest
        .lines()
        .filter(|l| l.contains(",healthy,"))
        .map(|l| l.splitn(9, ',').nth(8).unwrap()) // past case..sa_npy: the features
        .collect();
    assert_eq!(healthy.len(), 4);
    assert!(healthy.windows(2).all(|p| p[0] == p[1]), "{healthy:?}");
    // noise, or a speed fluctuation: each record its own, no warning
    for extra in [
        "\"simulation.snr_db\" = 20.0",
        "\"simulation.speed_fluctuation_percent\" = 0.3",
    ] {
        let cfg = write(&dir, "noisy.toml", &tiny("", extra));
        let (ok, v) = run(&["experiment", cfg.to_str().unwrap(), "--dry-run"]);
        assert!(ok, "{v}");
        assert_eq!(v["warnings"].as_array().unwrap().len(), 0, "{extra}: {v}");
    }
}
