//! Robustness of the `gearlab` binary against bad input: every bad file or value must end in
//! exit code 1 and one JSON object `{"error": …}` that names the file and the offending field
//! (or line / sample), never a panic, a hang or a silent NaN. The table in
//! `docs/robustness.md` points at these tests.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::path::{Path, PathBuf};
use std::process::Command;

use serde_json::Value;

/// Runs `gearlab --json ARGS` and returns (exit success, JSON, stderr).
fn gearlab(args: &[&str]) -> (bool, Value, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_gearlab"))
        .arg("--json")
        .args(args)
        .current_dir(repo(""))
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(
        !stderr.contains("panicked"),
        "gearlab {args:?} panicked:\n{stderr}"
    );
    let v: Value = serde_json::from_str(stdout.trim()).unwrap_or_else(|e| {
        panic!("gearlab {args:?}: stdout is not one JSON object ({e}): {stdout}")
    });
    (out.status.success(), v, stderr)
}

/// Runs a command that must fail and returns its error message.
fn error_of(args: &[&str]) -> String {
    let (ok, v, _) = gearlab(args);
    assert!(!ok, "gearlab {args:?} should fail, printed {v}");
    assert_eq!(
        v.as_object().map(|o| o.len()),
        Some(1),
        "error output must be exactly {{\"error\": …}}: {v}"
    );
    v["error"]
        .as_str()
        .unwrap_or_else(|| panic!("no error string: {v}"))
        .to_string()
}

fn repo(p: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").join(p)
}

/// A fresh path `name` in its own folder (tests run in parallel: nothing is shared).
fn tmp(name: &str) -> PathBuf {
    static NEXT: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let k = NEXT.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
    let d = std::env::temp_dir().join(format!("gearlab-robust-{}-{k}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

/// The paper rig's config with one line replaced, written to a temp file.
fn model_with(name: &str, from: &str, to: &str) -> PathBuf {
    let text = std::fs::read_to_string(repo("configs/paper-helical.toml")).unwrap();
    assert!(text.contains(from), "{from:?} not in paper-helical.toml");
    let p = tmp(name);
    std::fs::write(&p, text.replacen(from, to, 1)).unwrap();
    p
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn malformed_toml_names_file_line_and_column() {
    let p = model_with("malformed.toml", "teeth_gear = 35", "teeth_gear = ");
    let e = error_of(&["geometry", s(&p)]);
    assert!(e.contains("malformed.toml"), "{e}");
    assert!(e.contains("line 7") && e.contains("column"), "{e}");
}

#[test]
fn impossible_gear_lists_every_problem_with_field_and_line() {
    let text = std::fs::read_to_string(repo("configs/paper-helical.toml"))
        .unwrap()
        .replace("teeth_pinion = 18", "teeth_pinion = 3")
        .replace("helix_angle_deg = 21.5", "helix_angle_deg = 95.0")
        .replace("face_width_mm = 30.0", "face_width_mm = -1.0");
    let p = tmp("impossible.toml");
    std::fs::write(&p, text).unwrap();
    let e = error_of(&["geometry", s(&p)]);
    assert!(e.contains("impossible.toml"), "{e}");
    for field in ["teeth_pinion", "helix_angle_deg", "face_width_mm"] {
        assert!(e.contains(field), "{field} missing from: {e}");
    }
    assert!(
        e.contains("got 3") && e.contains("got 95") && e.contains("got -1"),
        "{e}"
    );
}

#[test]
fn non_finite_config_value_is_named() {
    for (v, shown) in [("nan", "NaN"), ("inf", "inf")] {
        let p = model_with(
            &format!("nonfinite-{v}.toml"),
            "face_width_mm = 30.0",
            &format!("face_width_mm = {v}"),
        );
        let e = error_of(&["geometry", s(&p)]);
        assert!(e.contains("face_width_mm") && e.contains("finite"), "{e}");
        assert!(e.contains(shown), "{e}");
    }
}

#[test]
fn misspelt_key_is_rejected_with_its_name() {
    let p = model_with("typo.toml", "face_width_mm = 30.0", "face_wdth_mm = 30.0");
    let e = error_of(&["geometry", s(&p)]);
    assert!(
        e.contains("typo.toml") && e.contains("unknown field `face_wdth_mm`"),
        "{e}"
    );
}

#[test]
fn wrong_kind_of_file_as_model_is_rejected() {
    // The fault catalogue and a rig description are valid TOML but not model configs.
    for (f, section) in [
        ("configs/faults.toml", "`state`"),
        ("configs/phm09-helical.toml", "`channels`"),
    ] {
        let e = error_of(&["geometry", f]);
        assert!(e.contains(f) && e.contains(section), "{e}");
    }
    // Not TOML at all: a zipped signal.
    let e = error_of(&["geometry", "fixtures/phm09/helical1_30hz_High_1_clip.zip"]);
    assert!(e.contains("helical1_30hz_High_1_clip.zip"), "{e}");
}

#[test]
fn missing_config_file_is_named() {
    let e = error_of(&["geometry", "/nonexistent/model.toml"]);
    assert!(e.contains("/nonexistent/model.toml"), "{e}");
}

#[test]
fn empty_config_names_the_missing_section() {
    let p = tmp("empty.toml");
    std::fs::write(&p, "").unwrap();
    let e = error_of(&["geometry", s(&p)]);
    assert!(e.contains("empty.toml") && e.contains("gear"), "{e}");
}

/// Huge but finite values should be rejected as physically impossible, not propagated.
/// Found while writing docs/robustness.md: `face_width_mm = 1e308` passes `check()` and
/// `gearlab geometry` prints an overlap ratio of 3.9e306.
#[test]
fn huge_face_width_is_rejected() {
    let p = model_with("huge.toml", "face_width_mm = 30.0", "face_width_mm = 1e308");
    let e = error_of(&["geometry", s(&p)]);
    assert!(e.contains("face_width_mm"), "{e}");
}

// ---------------------------------------------------------------------------------------
// Signal files through `gearlab analyze` / `fit` / `score`.

/// A small rig: 2 kHz, acceleration in column 0, a 1-per-rev tachometer in column 1.
const RIG: &str = r#"
name = "robustness rig"
sample_rate_hz = 2000.0
default_channel = "acc"
[channels]
acc = 0
tach = 1
[tach]
channel = "tach"
pulses_per_rev = 1
shaft = "in"
[shafts.in]
ratio_to_tach = 1.0
gear_teeth = [12]
"#;

fn rig_file() -> PathBuf {
    let p = tmp("rig.toml");
    std::fs::write(&p, RIG).unwrap();
    p
}

/// `revs` revolutions at 10 rev/s: a 12-order tone plus a little of order 3; tachometer
/// raised for 10 samples at the start of each revolution.
fn columns(revs: usize) -> (Vec<f64>, Vec<f64>) {
    let n = revs * 200;
    let acc = (0..n)
        .map(|i| {
            let phi = i as f64 / 200.0;
            (2.0 * std::f64::consts::PI * 12.0 * phi).cos()
                + 0.1 * (2.0 * std::f64::consts::PI * 3.0 * phi).sin()
        })
        .collect();
    let tach = (0..n)
        .map(|i| {
            if i >= 10 && (i - 10) % 200 < 10 {
                5.0
            } else {
                0.0
            }
        })
        .collect();
    (acc, tach)
}

fn write_text(name: &str, acc: &[f64], tach: &[f64]) -> PathBuf {
    let mut s = String::new();
    for (a, t) in acc.iter().zip(tach) {
        s.push_str(&format!("{a:.7e} {t:.7e}\r\n"));
    }
    let p = tmp(name);
    std::fs::write(&p, s).unwrap();
    p
}

fn analyze_error(file: &Path) -> String {
    let rig = rig_file();
    let out = tmp("out");
    error_of(&["analyze", "--rig", s(&rig), s(file), "--out", s(&out)])
}

/// `analyze` reports tachometer problems per file (exit 0, the file not averaged).
fn analyze_file_entry(file: &Path) -> Value {
    let rig = rig_file();
    let out = tmp("out");
    let (ok, v, _) = gearlab(&["analyze", "--rig", s(&rig), s(file), "--out", s(&out)]);
    assert!(ok, "{v}");
    v["files"][0].clone()
}

#[test]
fn clean_signal_is_analysed() {
    let (acc, tach) = columns(8);
    let p = write_text("clean.txt", &acc, &tach);
    let f = analyze_file_entry(&p);
    assert_eq!(f["revolutions"], 7, "{f}");
    assert_eq!(f["top_orders"][0]["order"], 12, "{f}");
}

#[test]
fn truncated_zip_names_the_file() {
    let bytes = std::fs::read(repo("fixtures/phm09/helical1_50hz_High_1_clip.zip")).unwrap();
    let p = tmp("truncated.zip");
    std::fs::write(&p, &bytes[..bytes.len() / 2]).unwrap();
    let e = error_of(&[
        "analyze",
        "--rig",
        "configs/phm09-helical.toml",
        s(&p),
        "--out",
        s(&tmp("out")),
    ]);
    assert!(e.contains("truncated.zip") && e.contains("zip"), "{e}");
}

#[test]
fn truncated_text_row_names_file_and_line() {
    let (acc, tach) = columns(6);
    let p = write_text("cut.txt", &acc, &tach);
    let mut text = std::fs::read_to_string(&p).unwrap();
    text.push_str("1.0000000e-001\r\n"); // a last row with one column of two
    std::fs::write(&p, text).unwrap();
    let e = analyze_error(&p);
    assert!(e.contains("cut.txt") && e.contains(":1201"), "{e}");
}

#[test]
fn nan_and_inf_samples_name_channel_and_index() {
    for (bad, shown) in [(f64::NAN, "NaN"), (f64::INFINITY, "inf")] {
        let (mut acc, tach) = columns(6);
        acc[333] = bad;
        let p = write_text(&format!("bad-{shown}.txt"), &acc, &tach);
        let e = analyze_error(&p);
        assert!(
            e.contains(&format!("bad-{shown}.txt")) && e.contains("'acc'") && e.contains("333"),
            "{e}"
        );
    }
}

#[test]
fn tachometer_dropout_is_reported_as_missing_pulse() {
    let (acc, mut tach) = columns(10);
    for v in tach.iter_mut().skip(4 * 200).take(200) {
        *v = 0.0;
    }
    let p = write_text("dropout.txt", &acc, &tach);
    let f = analyze_file_entry(&p);
    assert_eq!(f["averaged"], false, "{f}");
    assert_eq!(f["pulse_problems"][0]["kind"], "missing", "{f}");
    assert!(f["error"].as_str().unwrap().contains("dropout.txt"), "{f}");
}

#[test]
fn tachometer_glitch_is_reported_as_extra_pulse() {
    let (acc, mut tach) = columns(10);
    for v in tach.iter_mut().skip(5 * 200 + 100).take(3) {
        *v = 5.0;
    }
    let p = write_text("glitch.txt", &acc, &tach);
    let f = analyze_file_entry(&p);
    assert_eq!(f["averaged"], false, "{f}");
    assert_eq!(f["pulse_problems"][0]["kind"], "extra", "{f}");
}

#[test]
fn flat_tachometer_says_no_pulses() {
    let (acc, _) = columns(6);
    let p = write_text("flat-tach.txt", &acc, &vec![0.2; acc.len()]);
    let e = analyze_error(&p);
    assert!(
        e.contains("flat-tach.txt") && e.contains("found 0 pulse"),
        "{e}"
    );
}

#[test]
fn empty_one_sample_and_too_short_signals_are_errors() {
    let p = tmp("empty.txt");
    std::fs::write(&p, "").unwrap();
    let e = analyze_error(&p);
    assert!(e.contains("empty.txt") && e.contains("no samples"), "{e}");

    let p = write_text("one.txt", &[0.5], &[5.0]);
    let e = analyze_error(&p);
    assert!(e.contains("one.txt"), "{e}");

    let (acc, tach) = columns(1);
    let p = write_text("short.txt", &acc, &tach);
    let e = analyze_error(&p);
    assert!(e.contains("short.txt"), "{e}");
}

#[test]
fn huge_samples_are_refused_naming_file_and_index() {
    let (mut acc, tach) = columns(8);
    acc[500] = 1e300;
    let p = write_text("huge.txt", &acc, &tach);
    let rig = rig_file();
    let out = tmp("out-huge");
    let (ok, v, _) = gearlab(&["analyze", "--rig", s(&rig), s(&p), "--out", s(&out)]);
    // Refused up front (its fourth power overflows the kurtosis), naming file, channel, index.
    assert!(!ok, "{v}");
    let e = v["error"].as_str().unwrap();
    assert!(
        e.contains("huge.txt") && e.contains("index 500") && e.contains("magnitude limit"),
        "{e}"
    );
}

#[test]
fn wrong_files_as_rig_or_model_are_rejected() {
    let (acc, tach) = columns(8);
    let p = write_text("ok.txt", &acc, &tach);
    // A model config given as the rig.
    let e = error_of(&[
        "analyze",
        "--rig",
        "configs/paper-helical.toml",
        s(&p),
        "--out",
        s(&tmp("out")),
    ]);
    assert!(
        e.contains("configs/paper-helical.toml") && e.contains("unknown field"),
        "{e}"
    );
    // A signal without a rig.
    let e = error_of(&["analyze", s(&p), "--out", s(&tmp("out"))]);
    assert!(e.contains("ok.txt") && e.contains("--rig"), "{e}");
    // A model config, and a truncated model, given to score.
    let e = error_of(&["score", "--model", "configs/paper-helical.toml", s(&p)]);
    assert!(e.contains("configs/paper-helical.toml"), "{e}");
    let rig = rig_file();
    let model = tmp("model.json");
    let (ok, v, _) = gearlab(&[
        "fit",
        "--rig",
        s(&rig),
        "--revs-per-block",
        "1",
        "--healthy",
        s(&p),
        "--out",
        s(&model),
    ]);
    assert!(ok, "{v}");
    let text = std::fs::read_to_string(&model).unwrap();
    let cut = tmp("model-cut.json");
    std::fs::write(&cut, &text[..text.len() / 2]).unwrap();
    let e = error_of(&["score", "--model", s(&cut), s(&p)]);
    assert!(e.contains("model-cut.json"), "{e}");
    // A missing signal file.
    let e = error_of(&["score", "--model", s(&model), "/nonexistent/x.txt"]);
    assert!(e.contains("/nonexistent/x.txt"), "{e}");
}
