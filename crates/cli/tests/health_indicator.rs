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

/// `gearlab evaluate` of the idler's 24-tooth gear on a manifest, 2 revolutions per block, with
/// each of `channels` (none: the rig's default channel).
fn evaluate_manifest(
    rig: &Path,
    manifest: &Path,
    out: &Path,
    channels: &[&str],
) -> (bool, serde_json::Value) {
    let mut args = vec![
        "evaluate",
        "--rig",
        rig.to_str().unwrap(),
        "--manifest",
        manifest.to_str().unwrap(),
        "--shaft",
        "idler",
        "--gear",
        "24",
        "--revs-per-block",
        "2",
        "--out",
        out.to_str().unwrap(),
    ];
    for c in channels {
        args.extend(["--channel", c]);
    }
    gearlab(&args)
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
    // Every gear of the rig, traditional and sensitive HI: 16 (input), 48 + 24 (idler), 40
    // (output) = 8; the own-orders HI of the gears that own orders: the idler's 24 (odd
    // harmonics, orders not divisible by the image period 3) and the output's 40 (orders not
    // divisible by 5) and their image HIs = 4; the shaft-order HI of each of the 3 shafts = 3.
    assert_eq!(v["models"].as_array().unwrap().len(), 15);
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
    // Same speed as the training file: no speed warning. One recording behind σ: the
    // Student-t bound has no degrees of freedom (alarm_threshold(1, K) = ∞), so the file cannot
    // alarm, and the one warning says so rather than leaving `alarm = false` unexplained.
    let w = v["warnings"].as_array().unwrap();
    assert_eq!(w.len(), 1, "{w:?}");
    let w = w[0].as_str().unwrap();
    assert!(
        w.contains("helical2_30hz_High_1_clip.zip") && w.contains("cannot alarm"),
        "{w}"
    );
    assert_eq!(v["localisation"][0]["alarm"], false);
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
    // Three speed warnings and the one-recording threshold warning.
    assert_eq!(w.len(), 4, "{w:?}");
    assert!(
        w.iter()
            .any(|x| x.as_str().unwrap().contains("cannot alarm")),
        "{w:?}"
    );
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

/// The test manifest of the High-load clips: chipped 30 and 50 Hz, healthy 30 Hz.
fn high_load_test_manifest(dir: &Path, clips: &Path) -> PathBuf {
    write(
        dir,
        "test.csv",
        &format!(
            "path,condition\n{0}/helical2_30hz_High_1_clip.zip,High\n{0}/helical2_50hz_High_1_clip.zip,High\n{0}/helical1_30hz_High_1_clip.zip,High\n",
            clips.display()
        ),
    )
}

fn write(dir: &Path, name: &str, body: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, body).unwrap();
    p
}

/// Operating conditions on the clips: one model from a manifest mixing 30 and 50 Hz (two
/// speed groups of label `High`), scored per manifest. Independent reference: the clips'
/// README states (helical1 healthy, helical2 a chipped 24T idler gear) and the speeds the
/// tachometer gives (29.9 and 49.9 Hz input, two groups 65 % apart).
#[test]
fn manifest_fit_and_score_keep_conditions_apart_and_bound_alarms_by_the_training_recordings() {
    let dir = tmp("manifest");
    let clips = root().join("fixtures/phm09");
    let train = write(
        &clips_dir_manifest(&dir),
        "train.csv",
        &format!(
            "path,condition\n{0}/helical1_30hz_High_1_clip.zip,High\n{0}/helical1_50hz_High_1_clip.zip,High\n",
            clips.display()
        ),
    );
    let model = dir.join("model.json");
    let rig = root().join("configs/phm09-helical.toml");
    let (ok, v) = gearlab(&[
        "fit",
        "--rig",
        rig.to_str().unwrap(),
        "--manifest",
        train.to_str().unwrap(),
        "--revs-per-block",
        "2",
        "--out",
        model.to_str().unwrap(),
    ]);
    assert!(ok, "{v}");
    assert_eq!(v["labels"], serde_json::json!(["High"]));
    // Two speed groups: every (gear, HI) twice.
    let models = v["models"].as_array().unwrap();
    assert_eq!(models.len(), 30, "{}", models.len());
    for m in models {
        assert_eq!(m["condition"]["n_files"], 1);
        assert_eq!(m["file_calibration_method"], "leave_one_part_out");
        assert_eq!(m["n_training_files"], 2);
    }
    let test = high_load_test_manifest(&dir, &clips);
    let (ok, v) = gearlab(&[
        "score",
        "--model",
        model.to_str().unwrap(),
        "--manifest",
        test.to_str().unwrap(),
    ]);
    assert!(ok, "{v}");
    let loc = v["localisation"].as_array().unwrap();
    assert_eq!(loc.len(), 3);
    for l in loc {
        for key in [
            "file",
            "alarm",
            "kind",
            "shaft",
            "teeth",
            "sigma",
            "evidence_ratio",
        ] {
            assert!(l.get(key).is_some(), "missing {key} in {l}");
        }
        // Coexisting anomalies: a list, each entry naming where it sits and its σ above the
        // file's threshold.
        for a in l["other_anomalies"].as_array().unwrap() {
            assert!(a["shaft"].is_string() && a["hi"].is_string(), "{a}");
            assert!(
                a["sigma"].as_f64().unwrap() > l["threshold"].as_f64().unwrap(),
                "{a}"
            );
        }
        assert!(["healthy", "gear", "other"].contains(&l["kind"].as_str().unwrap()));
    }
    // Each file against its own speed group: no speed warning. One warning says that the third
    // file is a training file (in-sample σ); one per file says that two training recordings
    // put the alarm threshold at 101.4σ (checked against its closed form below).
    let w: Vec<&str> = v["warnings"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_str().unwrap())
        .collect();
    assert_eq!(w.len(), 4, "{w:?}");
    assert_eq!(
        w.iter()
            .filter(|x| x.contains("helical1_30hz_High_1_clip.zip") && x.contains("a training file"))
            .count(),
        1,
        "{w:?}"
    );
    assert_eq!(
        w.iter()
            .filter(|x| x.contains("the alarm threshold is 101.4σ") && x.contains("only 2"))
            .count(),
        3,
        "{w:?}"
    );
    // The regression guard of the PHM09 study on the clips. Two training recordings: the alarm
    // threshold is the Student-t bound with one degree of freedom (closed form, the Cauchy
    // quantile tan(π(p − ½)), checked in health-indicator), √1.5·t₁(1 − 0.05/13) = 101.4σ
    // for the 13 alarm indicators of this rig. The chipped clips' largest indicator stands
    // well clear of the healthy clip's (14σ and 28σ when this was written, against below 1σ),
    // yet two recordings cannot promise a 5 % false-alarm rate below 101σ: no alarm. (Twelve
    // idler revolutions, six blocks of two: too short for the own-orders evidence that names
    // the 24T gear on the full files, see docs/phm09-study.md; the kind is not pinned.)
    let threshold = health_indicator::alarm_threshold(2, 13);
    assert!(
        (threshold - 1.5f64.sqrt() * (std::f64::consts::PI * (0.5 - 0.05 / 13.0)).tan()).abs()
            < 1e-6 * threshold
    );
    let by = |name: &str| {
        loc.iter()
            .find(|l| l["file"].as_str().unwrap().contains(name))
            .unwrap()
    };
    let h = by("helical1_30hz");
    assert_eq!(
        (h["alarm"].as_bool(), h["kind"].as_str()),
        (Some(false), Some("healthy"))
    );
    let healthy_sigma = h["sigma"].as_f64().unwrap();
    assert!(healthy_sigma < 3.0, "{h}");
    for chipped in ["helical2_30hz", "helical2_50hz"] {
        let l = by(chipped);
        let s = l["sigma"].as_f64().unwrap();
        assert!(s > 10.0 && s > healthy_sigma + 10.0, "{l}");
        assert_eq!(l["alarm"].as_bool(), Some(s > threshold), "{l}");
        let reported = l["threshold"].as_f64().unwrap();
        assert!((reported - threshold).abs() < 1e-9 * threshold, "{l}");
        if s <= threshold {
            assert_eq!(l["kind"], "healthy", "{l}");
        }
    }
    // Every σ states the training files behind it.
    for i in v["indicators"].as_array().unwrap() {
        for hi in ["traditional", "sensitive", "own", "images", "shaft_orders"] {
            if let Some(x) = i.get(hi) {
                assert_eq!(x["n_training_files"], 2, "{i}");
            }
        }
    }
    // An unknown label is an error naming the known ones.
    let bad = write(
        &dir,
        "bad.csv",
        &format!(
            "path,condition\n{}/helical2_30hz_High_1_clip.zip,Medium\n",
            clips.display()
        ),
    );
    let (ok, v) = gearlab(&[
        "score",
        "--model",
        model.to_str().unwrap(),
        "--manifest",
        bad.to_str().unwrap(),
    ]);
    assert!(!ok);
    let e = v["error"].as_str().unwrap();
    assert!(e.contains("Medium") && e.contains("High"), "{e}");
}

fn clips_dir_manifest(dir: &Path) -> PathBuf {
    dir.to_path_buf()
}

/// Manifest errors name the row and the column; a file listed twice is refused.
#[test]
fn manifest_errors_name_row_and_column() {
    let dir = tmp("manifest-bad");
    let rig = root().join("configs/phm09-helical.toml");
    let clip1 = clip("helical1_30hz_High_1");
    let fit_with = |body: &str| {
        let m = write(&dir, "m.csv", body);
        gearlab(&[
            "fit",
            "--rig",
            rig.to_str().unwrap(),
            "--manifest",
            m.to_str().unwrap(),
            "--out",
            dir.join("x.json").to_str().unwrap(),
        ])
    };
    let (ok, v) = fit_with(&format!(
        "path,condition\n{0},High\n{0},Low\n",
        clip1.display()
    ));
    assert!(!ok);
    let e = v["error"].as_str().unwrap();
    assert!(e.contains("row 3") && e.contains("`path`"), "{e}");
    let (ok, v) = fit_with(&format!("path,condition\n{},\n", clip1.display()));
    assert!(!ok);
    let e = v["error"].as_str().unwrap();
    assert!(e.contains("row 2") && e.contains("`condition`"), "{e}");
    let (ok, v) = fit_with("file,condition\nx.zip,High\n");
    assert!(!ok);
    let e = v["error"].as_str().unwrap();
    assert!(e.contains("row 1") && e.contains("`file`"), "{e}");
}

/// One verdict per recording from both accelerometers: a model per channel (each fitted on the
/// two healthy clips, label `High`, two speed groups), every clip scored with both. Independent
/// references: the closed-form threshold (two training recordings, ν = 1: the Cauchy quantile
/// tan(π(p − ½)), Bonferroni over the 13 alarm indicators of one channel: the recording alarms
/// only where an indicator exceeds it on both) and the rule recomputed from the reported σ.
#[test]
fn score_with_a_model_per_channel_gives_one_verdict_per_recording() {
    let dir = tmp("recording");
    let clips = root().join("fixtures/phm09");
    let train = write(
        &dir,
        "train.csv",
        &format!(
            "path,condition\n{0}/helical1_30hz_High_1_clip.zip,High\n{0}/helical1_50hz_High_1_clip.zip,High\n",
            clips.display()
        ),
    );
    let rig = root().join("configs/phm09-helical.toml");
    let mut models = Vec::new();
    for ch in ["input_side", "output_side"] {
        let model = dir.join(format!("model-{ch}.json"));
        let (ok, v) = gearlab(&[
            "fit",
            "--rig",
            rig.to_str().unwrap(),
            "--channel",
            ch,
            "--manifest",
            train.to_str().unwrap(),
            "--revs-per-block",
            "2",
            "--out",
            model.to_str().unwrap(),
        ]);
        assert!(ok, "{v}");
        models.push(model);
    }
    let test = high_load_test_manifest(&dir, &clips);
    let (ok, v) = gearlab(&[
        "score",
        "--model",
        models[0].to_str().unwrap(),
        "--model",
        models[1].to_str().unwrap(),
        "--manifest",
        test.to_str().unwrap(),
    ]);
    assert!(ok, "{v}");
    let t13 = health_indicator::alarm_threshold(2, 13);
    let closed = 1.5f64.sqrt() * (std::f64::consts::PI * (0.5 - 0.05 / 13.0)).tan();
    assert!((t13 - closed).abs() < 1e-6 * closed);
    // Per channel: (file, shaft, teeth, hi) -> σ, from each channel's own report.
    let sigmas = |ch: &str| {
        let mut m = std::collections::BTreeMap::new();
        for i in v["channels"][ch]["indicators"].as_array().unwrap() {
            for hi in ["traditional", "sensitive", "own", "shaft_orders"] {
                if let Some(x) = i.get(hi) {
                    m.insert(
                        (
                            i["file"].as_str().unwrap().to_string(),
                            i["shaft"].as_str().unwrap().to_string(),
                            i["teeth"].to_string(),
                            hi,
                        ),
                        x["sigma"].as_f64().unwrap(),
                    );
                }
            }
        }
        m
    };
    let (s_in, s_out) = (sigmas("input_side"), sigmas("output_side"));
    assert!(s_in.len() > 3 * 10, "{}", s_in.len());
    let loc = v["localisation"].as_array().unwrap();
    assert_eq!(loc.len(), 3);
    for l in loc {
        let t = l["threshold"].as_f64().unwrap();
        assert!((t - t13).abs() < 1e-9 * t13, "{l}");
        // The alarm statistic: over the indicators, the largest of the smaller σ of the two.
        let stat = s_in
            .iter()
            .filter(|(k, _)| k.0 == l["file"].as_str().unwrap())
            .map(|(k, a)| a.min(s_out[k]))
            .fold(f64::NEG_INFINITY, f64::max);
        assert_eq!(l["sigma"].as_f64().unwrap(), stat, "{l}");
        let chans = l["channels"].as_array().unwrap();
        let names: Vec<&str> = chans
            .iter()
            .map(|c| c["channel"].as_str().unwrap())
            .collect();
        assert_eq!(names, ["input_side", "output_side"], "{l}");
        // Each sensor's largest σ equals its own per-channel report's (same indicators, same
        // threshold here), and bounds the recording's statistic.
        let sig = l["sigma"].as_f64().unwrap();
        for c in chans {
            let s = c["sigma"].as_f64().unwrap();
            assert!(sig <= s, "{l}");
            let own = v["channels"][c["channel"].as_str().unwrap()]["localisation"]
                .as_array()
                .unwrap()
                .iter()
                .find(|x| x["file"] == l["file"])
                .unwrap();
            assert!((own["sigma"].as_f64().unwrap() - s).abs() < 1e-12, "{c}");
            // β = 1 per sensor at the recording's threshold.
            let g = c["gear_sigma"].as_f64().unwrap();
            let o = c["other_sigma"].as_f64().unwrap();
            let e = (g.max(1.0) / t).ln() - (o.max(1.0) / t).ln().max(0.0);
            assert!(
                (c["evidence_ratio"].as_f64().unwrap() - e).abs() < 1e-9,
                "{c}"
            );
        }
        assert_eq!(l["alarm"].as_bool(), Some(sig > t), "{l}");
        // The deciding channel carries the largest evidence ratio, which is the verdict's.
        let e = l["evidence_ratio"].as_f64().unwrap();
        let best = chans
            .iter()
            .max_by(|a, b| {
                a["evidence_ratio"]
                    .as_f64()
                    .unwrap()
                    .total_cmp(&b["evidence_ratio"].as_f64().unwrap())
            })
            .unwrap();
        assert_eq!(l["deciding_channel"], best["channel"], "{l}");
        assert_eq!(e, best["evidence_ratio"].as_f64().unwrap(), "{l}");
        let kind = l["kind"].as_str().unwrap();
        match (sig > t, e > 0.0) {
            (false, _) => assert_eq!(kind, "healthy"),
            (true, true) => assert_eq!(kind, "gear"),
            (true, false) => assert_eq!(kind, "other"),
        }
    }
    // The chipped clips stand clear of the healthy one on both sensors, by less than on
    // either alone (4.6σ and 6.4σ against −0.3σ when this was written; 14σ and 28σ on the
    // input side): the two sensors' largest σ sit on different indicators here.
    let sigma_of = |name: &str| {
        loc.iter()
            .find(|l| l["file"].as_str().unwrap().contains(name))
            .unwrap()["sigma"]
            .as_f64()
            .unwrap()
    };
    let healthy = sigma_of("helical1_30hz");
    for chipped in ["helical2_30hz", "helical2_50hz"] {
        assert!(sigma_of(chipped) > healthy + 3.0, "{chipped}");
    }
    // Two models of one channel are refused.
    let (ok, v) = gearlab(&[
        "score",
        "--model",
        models[0].to_str().unwrap(),
        "--model",
        models[0].to_str().unwrap(),
        "--manifest",
        test.to_str().unwrap(),
    ]);
    assert!(!ok);
    assert!(v["error"].as_str().unwrap().contains("input_side"), "{v}");
}

/// `evaluate --manifest` with both channels: each channel's evaluation under `--out/CHANNEL/`
/// and one verdict per recording in `--out/evaluation.json`. The held-out healthy file is a
/// copy of a training clip (the clips hold one recording per condition), so its σ are
/// in-sample: this checks the plumbing, not detection.
#[test]
fn evaluate_with_two_channels_adds_one_verdict_per_recording() {
    let dir = tmp("ev-recording");
    let clips = root().join("fixtures/phm09");
    let copy = dir.join("healthy_copy.zip");
    std::fs::copy(clips.join("helical1_30hz_High_1_clip.zip"), &copy).unwrap();
    let m = write(
        &dir,
        "m.csv",
        &format!(
            "path,condition,state,split,expect\n\
             {0}/helical1_30hz_High_1_clip.zip,High,healthy,train,healthy\n\
             {0}/helical1_50hz_High_1_clip.zip,High,healthy,train,healthy\n\
             {0}/helical2_30hz_High_1_clip.zip,High,chipped,test,idler/24\n\
             {0}/helical2_50hz_High_1_clip.zip,High,chipped,test,idler/24\n\
             {1},High,healthy,test,healthy\n",
            clips.display(),
            copy.display()
        ),
    );
    let rig = root().join("configs/phm09-helical.toml");
    let out = dir.join("ev");
    let (ok, v) = evaluate_manifest(&rig, &m, &out, &["input_side", "output_side"]);
    assert!(ok, "{v}");
    let s = &v["summary"];
    let rec = &s["recording"];
    let t13 = health_indicator::alarm_threshold(2, 13);
    assert_eq!(rec["alarm_thresholds"].as_array().unwrap().len(), 1);
    assert!((rec["alarm_thresholds"][0].as_f64().unwrap() - t13).abs() < 1e-9 * t13);
    let files = rec["files"].as_array().unwrap();
    assert_eq!(files.len(), 3);
    for f in files {
        let per: Vec<&serde_json::Value> = ["input_side", "output_side"]
            .iter()
            .map(|ch| {
                assert!(out.join(ch).join("evaluation.json").is_file());
                s["channels"][ch]["files"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .find(|x| x["file"] == f["file"])
                    .unwrap()
            })
            .collect();
        // Largest over the alarm indicators of the smaller σ of the two channels.
        let stat = per[0]["indicators"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|i| i["hi"] != "images")
            .map(|i| {
                let other = per[1]["indicators"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .find(|j| {
                        j["shaft"] == i["shaft"] && j["teeth"] == i["teeth"] && j["hi"] == i["hi"]
                    })
                    .unwrap();
                i["sigma"]
                    .as_f64()
                    .unwrap()
                    .min(other["sigma"].as_f64().unwrap())
            })
            .fold(f64::NEG_INFINITY, f64::max);
        assert_eq!(f["sigma"].as_f64().unwrap(), stat, "{f}");
        assert!(f["deciding_channel"].is_string(), "{f}");
    }
    // Per state: the chipped state's blocks of both channels pooled against the healthy copy's.
    let chipped = rec["states"]
        .as_array()
        .unwrap()
        .iter()
        .find(|x| x["state"] == "chipped")
        .unwrap();
    assert_eq!(chipped["n_files"], 2, "{chipped}");
    assert!(out.join("recordings.csv").is_file());
    // The diagnosis plot per channel and per recording: a real PNG (its signature).
    for dir in [out.join("input_side"), out.join("output_side"), out.clone()] {
        let png = std::fs::read(dir.join("diagnosis.png")).unwrap();
        assert!(
            png.len() > 1000 && png.starts_with(b"\x89PNG\r\n\x1a\n"),
            "{}",
            dir.display()
        );
    }
    // Several channels need the manifest evaluation.
    let (ok, v) = gearlab(&[
        "evaluate",
        "--rig",
        rig.to_str().unwrap(),
        "--healthy",
        clip("helical1_30hz_High_1").to_str().unwrap(),
        "--state",
        &format!("chipped={}", clip("helical2_30hz_High_1").display()),
        "--channel",
        "input_side",
        "--channel",
        "output_side",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(!ok);
    assert!(v["error"].as_str().unwrap().contains("--manifest"), "{v}");
}

/// Every write of `evaluate` stays below `--out`: with several channels each gets the folder
/// `--out/CHANNEL/`, so a rig channel whose name is a path (`../escaped`) would have put its
/// evaluation outside `--out`. It is refused before any file is read, naming the channel.
/// With one training recording the alarm threshold is infinite: listed once, not once per file.
#[test]
fn evaluate_keeps_every_channel_folder_below_out() {
    let dir = tmp("confined");
    let rig_text = std::fs::read_to_string(root().join("configs/phm09-helical.toml"))
        .unwrap()
        .replace("input_side = 0", "\"../escaped\" = 0")
        .replace(
            "default_channel = \"input_side\"",
            "default_channel = \"output_side\"",
        );
    assert!(
        rig_text.contains("\"../escaped\" = 0"),
        "the rig names input_side = 0"
    );
    let rig = write(&dir, "rig.toml", &rig_text);
    let clips = root().join("fixtures/phm09");
    let manifest = write(
        &dir,
        "m.csv",
        &format!(
            "path,condition,state,split\n\
             {0}/helical1_30hz_High_1_clip.zip,High,healthy,train\n\
             {0}/helical1_50hz_High_1_clip.zip,High,healthy,test\n\
             {0}/helical2_30hz_High_1_clip.zip,High,chipped,test\n",
            clips.display()
        ),
    );
    let out = dir.join("a/out");
    let run = |channels: &[&str]| evaluate_manifest(&rig, &manifest, &out, channels);
    let (ok, v) = run(&["../escaped", "output_side"]);
    assert!(!ok, "{v}");
    let msg = v["error"].as_str().unwrap();
    assert!(
        msg.contains("--channel: \"../escaped\"") && msg.contains("rename the channel"),
        "{msg}"
    );
    assert!(!dir.join("a/escaped").exists() && !dir.join("escaped").exists());
    assert!(!out.exists(), "refused before any work: nothing written");
    // The same channel alone is written to --out itself, which is fine.
    let (ok, v) = run(&["../escaped"]);
    assert!(ok, "{v}");
    assert!(out.join("evaluation.json").is_file() && !dir.join("a/escaped").exists());
    assert_eq!(
        v["summary"]["alarm_thresholds"].as_array().unwrap().len(),
        1,
        "{v}"
    );
    // The fit's own warnings reach the evaluation: the output shaft turns 12 × 3/5 = 7.2 times
    // in the training clip, 3 blocks of 2 revolutions, below the 5 a stable σ scale needs.
    let warnings: Vec<&str> = v["summary"]["warnings"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(serde_json::Value::as_str)
        .collect();
    assert!(
        warnings
            .iter()
            .any(|w| w.starts_with("shaft output: reference `High`")
                && w.contains("3 training block(s)")),
        "{warnings:?}"
    );
    assert!(
        v["summary"]["alarm_thresholds"][0].is_null(),
        "an infinite threshold is null in JSON"
    );
}

/// One verdict per recording compares the channels indicator by indicator, so models of
/// different shafts cannot be combined: refused before any file is read, naming both
/// channels and what each covers.
#[test]
fn score_refuses_channel_models_of_different_shafts_before_reading() {
    let dir = tmp("mixed-shafts");
    let rig = root().join("configs/phm09-helical.toml");
    let mut models = Vec::new();
    for (ch, shaft) in [("input_side", "idler"), ("output_side", "output")] {
        let m = dir.join(format!("{ch}.json"));
        let (ok, v) = gearlab(&[
            "fit",
            "--rig",
            rig.to_str().unwrap(),
            "--channel",
            ch,
            "--shaft",
            shaft,
            "--revs-per-block",
            "2",
            "--healthy",
            clip("helical1_30hz_High_1").to_str().unwrap(),
            "--out",
            m.to_str().unwrap(),
        ]);
        assert!(ok, "{v}");
        models.push(m);
    }
    let (ok, v) = gearlab(&[
        "score",
        "--model",
        models[0].to_str().unwrap(),
        "--model",
        models[1].to_str().unwrap(),
        clip("helical2_30hz_High_1").to_str().unwrap(),
    ]);
    assert!(!ok, "{v}");
    let msg = v["error"].as_str().unwrap();
    assert!(
        msg.contains("channel output_side")
            && msg.contains("output/z40")
            && msg.contains("idler/z24"),
        "{msg}"
    );
}

/// `score --rig` reads the files with another rig; one of another gearbox (here the idler's
/// speed ratio changed) would resample every file at the wrong shaft speed and score garbage
/// (139σ on a 39σ file). It is refused before any file is read, naming the key and both
/// values.
#[test]
fn score_refuses_a_rig_of_another_gearbox() {
    let dir = tmp("other-gearbox");
    let model = fit(&dir);
    let text = std::fs::read_to_string(root().join("configs/phm09-helical.toml")).unwrap();
    let wrong = text.replace("ratio_to_tach = 0.3333333333333333", "ratio_to_tach = 0.25");
    assert_ne!(
        wrong, text,
        "the rig states the idler ratio as 0.3333333333333333"
    );
    let rig = write(&dir, "wrong.toml", &wrong);
    let (ok, v) = gearlab(&[
        "score",
        "--model",
        model.to_str().unwrap(),
        "--rig",
        rig.to_str().unwrap(),
        clip("helical2_30hz_High_1").to_str().unwrap(),
    ]);
    assert!(!ok, "{v}");
    let msg = v["error"].as_str().unwrap();
    assert!(
        msg.contains("wrong.toml")
            && msg.contains("shafts.idler.ratio_to_tach: 0.25, the model's rig has 0.333"),
        "{msg}"
    );
}

/// A second `evaluate` into the same `--out` overwrites its own files; one of another kind
/// (here one channel after two) would leave the first run's `recordings.csv` and channel
/// folders beside its own results, a folder mixing two runs. It is refused before any work,
/// naming them.
#[test]
fn evaluate_refuses_an_out_holding_another_kind_of_evaluation() {
    let dir = tmp("second-run");
    let clips = root().join("fixtures/phm09");
    let manifest = write(
        &dir,
        "m.csv",
        &format!(
            "path,condition,state,split\n\
             {0}/helical1_30hz_High_1_clip.zip,High,healthy,train\n\
             {0}/helical1_50hz_High_1_clip.zip,High,healthy,test\n\
             {0}/helical2_30hz_High_1_clip.zip,High,chipped,test\n",
            clips.display()
        ),
    );
    let rig = root().join("configs/phm09-helical.toml");
    let out = dir.join("out");
    let both = ["input_side", "output_side"];
    let (ok, v) = evaluate_manifest(&rig, &manifest, &out, &both);
    assert!(ok, "{v}");
    let (ok, v) = evaluate_manifest(&rig, &manifest, &out, &both);
    assert!(
        ok,
        "the same evaluation again overwrites its own files: {v}"
    );
    let (ok, v) = evaluate_manifest(&rig, &manifest, &out, &["input_side"]);
    assert!(!ok, "{v}");
    let msg = v["error"].as_str().unwrap();
    assert!(
        msg.contains("recordings.csv")
            && msg.contains("output_side")
            && msg.contains("another kind"),
        "{msg}"
    );
    // nothing of the refused run was written: the two-channel evaluation.json stands
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("evaluation.json")).unwrap())
            .unwrap();
    assert!(s["recording"].is_object(), "{s}");
}
