//! The transmission path's sensor through the real binary: a measured FRF file read by
//! `simulate` (and refused, naming file and line, when malformed), the `Record.sensor` channel
//! written under its own name, and a campaign analysing that channel.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // tests may unwrap

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn gearlab(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_gearlab"))
        .args(args)
        .output()
        .unwrap()
}

fn repo(p: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").join(p)
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("gearlab-sensor-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The paper rig with the transmission path on: a sensor "casing" behind the FRF file `frf`
/// (relative to the config), nothing else on the path, no measurement noise.
fn model_with_frf(dir: &Path, frf: &str, frf_text: &str) -> PathBuf {
    let base = std::fs::read_to_string(repo("configs/paper-helical.toml")).unwrap();
    let text = format!(
        "{base}\n[simulation.transmission]\nenabled = true\nsensor = \"casing\"\nfrf_file = \"{frf}\"\n"
    );
    std::fs::write(dir.join(frf), frf_text).unwrap();
    let p = dir.join("model.toml");
    std::fs::write(&p, text).unwrap();
    p
}

/// H ≡ 1 from the vertical direction over 0 … 25 kHz (the rig samples at 50 kHz).
const UNIT_FRF: &str = "# flat unit FRF\nfrequency_hz,re_vertical,im_vertical\n0,1,0\n25000,1,0\n";

#[test]
fn simulate_writes_the_sensor_channel_through_a_measured_frf() {
    // Independent truth: a flat unit FRF from the vertical direction is the identity, so the
    // sensor channel equals the vertical channel sample for sample (no noise configured).
    let dir = tmp("sim");
    let cfg = model_with_frf(&dir, "unit.csv", UNIT_FRF);
    let out = dir.join("out");
    let o = gearlab(&[
        "simulate",
        cfg.to_str().unwrap(),
        "--fault",
        "BT3",
        "--seconds",
        "0.1",
        "--transient-s",
        "0.004",
        "--out",
        out.to_str().unwrap(),
        "--stem",
        "r",
        "--csv",
        "--plot",
        "none",
        "--json",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let side: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("r.json")).unwrap()).unwrap();
    assert_eq!(side["channels"]["casing"], "r.casing.npy");
    let s = order_tracking::io::npy::read_f64(out.join("r.casing.npy")).unwrap();
    let v = order_tracking::io::npy::read_f64(out.join("r.vertical.npy")).unwrap();
    assert_eq!(s.len(), 5000);
    assert_eq!(s.len(), v.len());
    let peak = v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    assert!(peak > 1e-3, "vertical is silent");
    for (i, (a, b)) in s.iter().zip(&v).enumerate() {
        assert!(
            (a - b).abs() < 1e-9 * peak,
            "sample {i}: casing {a} vs vertical {b}"
        );
    }
    let csv = std::fs::read_to_string(out.join("r.csv")).unwrap();
    assert!(
        csv.lines().next().unwrap().ends_with(",casing_g"),
        "CSV header: {}",
        csv.lines().next().unwrap()
    );
    // The record reads back with the sensor as a named channel.
    let o = gearlab(&[
        "analyze",
        out.join("r.json").to_str().unwrap(),
        "--channel",
        "casing",
        "--out",
        dir.join("analysis").to_str().unwrap(),
        "--json",
    ]);
    assert!(
        o.status.success(),
        "analyze --channel casing: {}",
        String::from_utf8_lossy(&o.stderr)
    );
}

#[test]
fn bad_frf_files_stop_simulate_naming_file_and_line() {
    let dir = tmp("bad");
    for (name, text, want) in [
        (
            "nan.csv",
            "frequency_hz,re_vertical,im_vertical\n0,1,0\n100,NaN,0\n25000,1,0\n",
            "nan.csv, line 3: re_vertical: \"NaN\" is not a finite number",
        ),
        (
            "order.csv",
            "frequency_hz,re_vertical,im_vertical\n0,1,0\n200,1,0\n100,1,0\n25000,1,0\n",
            "order.csv, line 4: frequency_hz 100 is not above the previous row's 200",
        ),
        (
            "short.csv",
            "frequency_hz,re_vertical,im_vertical\n0,1,0\n",
            "short.csv: 1 frequency row(s): at least 2 are needed",
        ),
        (
            "band.csv",
            "frequency_hz,re_vertical,im_vertical\n0,1,0\n# up to 10 kHz only\n10000,1,0\n",
            "band.csv, line 4: the last row is at 10000 Hz: the file must reach 22500 Hz",
        ),
    ] {
        let cfg = model_with_frf(&dir, name, text);
        let out = dir.join("out");
        let o = gearlab(&[
            "simulate",
            cfg.to_str().unwrap(),
            "--seconds",
            "0.01",
            "--out",
            out.to_str().unwrap(),
        ]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{name} accepted");
        assert!(err.contains(want), "{name}: {err}");
    }
}

/// A tiny campaign analysing `channel`: no measurement noise (so a unit FRF's sensor equals
/// the vertical channel exactly); the records differ by their speed fluctuation.
fn campaign(dir: &Path, name: &str, channel: &str, transmission: &str) -> PathBuf {
    let text = format!(
        r#"
[campaign]
name = "sensor channel {name}"
speeds_rps = [45.0]
states = ["healthy", "MT"]
records_per_state = 1
healthy_records = 4
seconds_per_record = 0.15
seed = 3
train_fraction = 0.75
channel = "{channel}"

[overrides]
"simulation.transient_s" = 0.05
"simulation.speed_fluctuation_percent" = 0.3
"stiffness.slices" = 30
{transmission}
"#
    );
    let p = dir.join(format!("{name}.toml"));
    std::fs::write(&p, text).unwrap();
    p
}

fn table(out: &Output) -> Vec<serde_json::Value> {
    let v: serde_json::Value = serde_json::from_slice(&out.stdout)
        .unwrap_or_else(|e| panic!("{e}: {}", String::from_utf8_lossy(&out.stderr)));
    v["table"].as_array().cloned().unwrap_or_default()
}

#[test]
fn a_campaign_analyses_the_sensor_channel() {
    // Independent truth: with a flat unit FRF the sensor signal is the vertical acceleration,
    // so the campaign on channel "casing" gives the same HI values as on "vertical".
    let dir = tmp("campaign");
    std::fs::write(dir.join("unit.csv"), UNIT_FRF).unwrap();
    let path = "\"simulation.transmission.enabled\" = true\n\"simulation.transmission.frf_file\" = \"unit.csv\"";
    let on_sensor = campaign(&dir, "casing", "casing", path);
    // Keep the records of the sensor run: the casing channel is kept next to the five
    // wheel-centre arrays.
    let text = std::fs::read_to_string(&on_sensor).unwrap();
    std::fs::write(
        &on_sensor,
        text.replace(
            "channel = \"casing\"",
            "channel = \"casing\"\nkeep_records = true",
        ),
    )
    .unwrap();
    let on_vertical = campaign(&dir, "vertical", "vertical", path);
    let a = gearlab(&[
        "experiment",
        on_sensor.to_str().unwrap(),
        "--out",
        dir.join("a").to_str().unwrap(),
        "--json",
    ]);
    assert!(a.status.success(), "{}", String::from_utf8_lossy(&a.stderr));
    let b = gearlab(&[
        "experiment",
        on_vertical.to_str().unwrap(),
        "--out",
        dir.join("b").to_str().unwrap(),
        "--json",
    ]);
    assert!(b.status.success(), "{}", String::from_utf8_lossy(&b.stderr));
    let records = dir.join("a/records");
    let mut kept = Vec::new();
    for e in walk(&records) {
        let name = e.file_name().unwrap().to_string_lossy().to_string();
        if let Some(stem) = name.strip_suffix(".casing.npy") {
            kept.push(e.with_file_name(format!("{stem}.vertical.npy")));
            let casing = order_tracking::io::npy::read_f64(&e).unwrap();
            let vertical =
                order_tracking::io::npy::read_f64(e.with_file_name(format!("{stem}.vertical.npy")))
                    .unwrap();
            let peak = vertical.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            assert_eq!(casing.len(), vertical.len());
            assert!(
                casing
                    .iter()
                    .zip(&vertical)
                    .all(|(c, v)| (c - v).abs() <= 1e-9 * peak),
                "{name}: the unit FRF's sensor channel differs from the vertical one"
            );
        }
    }
    // 4 healthy + 1 MT records, each with its casing channel.
    assert_eq!(kept.len(), 5, "{kept:?}");
    let (ta, tb) = (table(&a), table(&b));
    assert_eq!(ta.len(), 2, "{ta:?}");
    for (ra, rb) in ta.iter().zip(&tb) {
        assert_eq!(ra["state"], rb["state"]);
        for hi in ["traditional", "sensitive"] {
            let (x, y) = (
                ra[hi]["median_sigma"].as_f64().unwrap(),
                rb[hi]["median_sigma"].as_f64().unwrap(),
            );
            assert!(
                (x - y).abs() <= 1e-6 * (1.0 + y.abs()),
                "{} {hi}: casing {x} vs vertical {y}",
                ra["state"]
            );
        }
    }
    // The channel key is checked before any work: a sensor channel needs the path on.
    let off = campaign(&dir, "off", "casing", "");
    let o = gearlab(&["experiment", off.to_str().unwrap(), "--dry-run"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(
        err.contains("campaign.channel") && err.contains("simulation.transmission.enabled"),
        "{err}"
    );
    let wrong = campaign(&dir, "wrong", "cabinet", path);
    let o = gearlab(&["experiment", wrong.to_str().unwrap(), "--dry-run"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(
        err.contains("campaign.channel") && err.contains("the model's sensor \"casing\""),
        "{err}"
    );
}

/// Every file below `dir`.
fn walk(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut todo = vec![dir.to_path_buf()];
    while let Some(d) = todo.pop() {
        for e in std::fs::read_dir(&d).unwrap().flatten() {
            let p = e.path();
            if p.is_dir() {
                todo.push(p);
            } else {
                out.push(p);
            }
        }
    }
    out
}
