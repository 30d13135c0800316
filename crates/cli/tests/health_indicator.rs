//! `gearlab fit`, `score` and `evaluate` on the PHM09 clips in `fixtures/phm09` (healthy and
//! chipped 24-tooth idler gear, 12 idler revolutions each), through the real binary.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn clip(name: &str) -> PathBuf {
    root()
        .join("fixtures/phm09")
        .join(format!("{name}_clip.zip"))
}

fn gearlab(args: &[&str]) -> (bool, serde_json::Value) {
    let out = Command::new(env!("CARGO_BIN_EXE_gearlab"))
        .arg("--json")
        .args(args)
        .output()
        .unwrap();
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap_or_else(|e| {
        panic!(
            "stdout not JSON ({e}): {}",
            String::from_utf8_lossy(&out.stdout)
        )
    });
    (out.status.success(), v)
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("gearlab-hi-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn fit(dir: &Path) -> PathBuf {
    let model = dir.join("model.json");
    let rig = root().join("configs/phm09-helical.toml");
    let (ok, v) = gearlab(&[
        "fit",
        "--rig",
        rig.to_str().unwrap(),
        "--healthy",
        clip("helical1_30hz_High_1").to_str().unwrap(),
        "--revs-per-block",
        "2",
        "--out",
        model.to_str().unwrap(),
    ]);
    assert!(ok, "{v}");
    // Every gear of the rig, both HIs: 16 (input), 48 + 24 (idler), 40 (output).
    assert_eq!(v["models"].as_array().unwrap().len(), 8);
    model
}

fn score(model: &Path, file: &Path) -> (bool, serde_json::Value) {
    gearlab(&[
        "score",
        "--model",
        model.to_str().unwrap(),
        file.to_str().unwrap(),
    ])
}

#[test]
fn fit_then_score_gives_one_row_per_file_block_and_gear() {
    let dir = tmp("score");
    let model = fit(&dir);
    let file = clip("helical2_30hz_High_1");
    let (ok, v) = score(&model, &file);
    assert!(ok, "{v}");
    let rows = v["results"].as_array().unwrap();
    let mut gears = std::collections::BTreeSet::new();
    for r in rows {
        for key in ["file", "block", "gear", "teeth", "features"] {
            assert!(!r[key].is_null(), "missing {key} in {r}");
        }
        assert!(r["traditional_hi_sigma"].as_f64().unwrap().is_finite());
        assert!(r["sensitive_hi_sigma"].as_f64().unwrap().is_finite());
        assert_eq!(r["calibration"], "leave_one_out");
        assert!(r["features"]["diff.kurtosis"].as_f64().is_some());
        gears.insert(r["teeth"].as_u64().unwrap());
    }
    assert_eq!(gears.into_iter().collect::<Vec<_>>(), vec![16, 24, 40, 48]);
    // Idler: 12 revolutions in blocks of 2 → 6 blocks for each of its two gears.
    let idler24 = rows.iter().filter(|r| r["teeth"] == 24).count();
    assert_eq!(idler24, 6);
    assert_eq!(v["localisation"].as_array().unwrap().len(), 1);
    // Same speed as the training file: no warning.
    assert_eq!(
        v["warnings"].as_array().unwrap().len(),
        0,
        "{}",
        v["warnings"]
    );
}

#[test]
fn scoring_at_another_speed_than_the_training_warns_per_shaft() {
    // Trained at 30 Hz input, scored at 50 Hz: every analysed shaft is outside the ± 5 % band.
    let dir = tmp("speed");
    let model = fit(&dir);
    let file = clip("helical1_50hz_High_1");
    let (ok, v) = score(&model, &file);
    assert!(ok, "{v}");
    let w = v["warnings"].as_array().unwrap();
    assert_eq!(w.len(), 3, "{w:?}");
    for shaft in ["input", "idler", "output"] {
        assert!(
            w.iter().any(|x| x
                .as_str()
                .unwrap()
                .contains(&format!("shaft {shaft} runs at"))),
            "{shaft}: {w:?}"
        );
    }
}

#[test]
fn corrupt_foreign_and_wrong_gear_models_are_refused() {
    let dir = tmp("bad");
    let model = fit(&dir);
    let text = std::fs::read_to_string(&model).unwrap();
    let file = clip("helical2_30hz_High_1");
    let try_model = |name: &str, body: &str| {
        let p = dir.join(name);
        std::fs::write(&p, body).unwrap();
        let (ok, v) = gearlab(&[
            "score",
            "--model",
            p.to_str().unwrap(),
            file.to_str().unwrap(),
        ]);
        assert!(!ok, "{name} accepted");
        v["error"].as_str().unwrap().to_string()
    };
    let e = try_model("truncated.json", &text[..text.len() / 3]);
    assert!(e.contains("corrupt model"), "{e}");
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v["format_version"] = 7.into();
    let e = try_model("v7.json", &v.to_string());
    assert!(e.contains("format version 7"), "{e}");
    // A model claiming the idler's 24-tooth gear has 25 teeth.
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    for m in v["models"].as_array_mut().unwrap() {
        if m["gear"]["teeth"] == 24 {
            m["gear"]["teeth"] = 25.into();
        }
    }
    let e = try_model("z25.json", &v.to_string());
    assert!(e.contains("wrong gear"), "{e}");
}

#[test]
fn evaluate_writes_table_and_plot() {
    let dir = tmp("eval");
    let out = dir.join("ev");
    let rig = root().join("configs/phm09-helical.toml");
    let state = format!("chipped={}", clip("helical2_30hz_High_1").display());
    let (ok, v) = gearlab(&[
        "evaluate",
        "--rig",
        rig.to_str().unwrap(),
        "--shaft",
        "idler",
        "--gear",
        "24",
        "--healthy",
        clip("helical1_30hz_High_1").to_str().unwrap(),
        "--state",
        &state,
        "--split",
        "records",
        "--test-fraction",
        "0.2",
        "--revs-per-block",
        "1",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(ok, "{v}");
    let rows = v["summary"]["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 4); // 2 HIs × (healthy, chipped)
    for r in rows {
        if r["state"] == "chipped" {
            let auc = r["auc"].as_f64().unwrap();
            assert!((0.0..=1.0).contains(&auc));
        } else {
            assert!(r["auc"].is_null());
        }
    }
    for f in ["evaluation.csv", "evaluation.json", "hi-per-state.png"] {
        assert!(out.join(f).exists(), "{f} missing");
    }
    let csv = std::fs::read_to_string(out.join("evaluation.csv")).unwrap();
    assert_eq!(csv.lines().count(), 5);
    // A group split needs two healthy files: a clear error, not a silent fallback.
    let (ok, v) = gearlab(&[
        "evaluate",
        "--rig",
        rig.to_str().unwrap(),
        "--shaft",
        "idler",
        "--healthy",
        clip("helical1_30hz_High_1").to_str().unwrap(),
        "--state",
        &state,
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(!ok);
    assert!(v["error"].as_str().unwrap().contains("group"), "{v}");
}
