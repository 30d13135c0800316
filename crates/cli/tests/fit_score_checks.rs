//! Input checks of `gearlab fit`, `score` and `evaluate` (issue #13), through the real binary
//! on the PHM09 clips in `fixtures/phm09`: a model that cannot give finite HIs is refused at
//! load naming the field and the gear, an impossible bandwidth is refused naming the key, a
//! file given twice or in two roles is refused naming it, a training file scored again is
//! warned about, and rig warnings and reader notes reach stderr and the `warnings` array.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn clip(name: &str) -> String {
    root()
        .join("fixtures/phm09")
        .join(format!("{name}_clip.zip"))
        .display()
        .to_string()
}

fn rig() -> String {
    root()
        .join("configs/phm09-helical.toml")
        .display()
        .to_string()
}

/// Runs `gearlab --json ARGS`: (exit code, stdout JSON, stderr).
fn gearlab(args: &[&str]) -> (i32, serde_json::Value, String) {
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
    (
        out.status.code().unwrap_or(-1),
        v,
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("gearlab-fsc-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// `gearlab fit` of the idler shaft on the healthy 30 Hz clip.
fn fit_idler(dir: &Path) -> PathBuf {
    let model = dir.join("model.json");
    let (code, v, _) = gearlab(&[
        "fit",
        "--rig",
        &rig(),
        "--shaft",
        "idler",
        "--revs-per-block",
        "2",
        "--healthy",
        &clip("helical1_30hz_High_1"),
        "--out",
        model.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{v}");
    model
}

fn error_of(v: &serde_json::Value) -> String {
    v["error"].as_str().unwrap_or_default().to_string()
}

/// A model whose standardisation spread is 1e-300, or whose mean is 1e308, cannot give a finite
/// HI (the z-score of any measured value overflows when squared); `score` refuses it at load,
/// naming the field, the feature and the gear, instead of printing `inf`/`null` HIs with exit 0.
#[test]
fn a_model_that_cannot_give_finite_his_is_refused_at_load() {
    let dir = tmp("overflow");
    let model = fit_idler(&dir);
    let text = std::fs::read_to_string(&model).unwrap();
    let good: serde_json::Value = serde_json::from_str(&text).unwrap();
    // The sensitive HI of idler/z24: find it, then break one statistic.
    let k = good["models"]
        .as_array()
        .unwrap()
        .iter()
        .position(|m| m["gear"]["gear"] == "z24" && m["hi"]["kind"] == "sensitive")
        .unwrap();
    for (field, value) in [("std", 1e-300), ("mean", 1e308)] {
        let mut bad = good.clone();
        bad["models"][k][field][0] = serde_json::json!(value);
        let p = dir.join(format!("bad-{field}.json"));
        std::fs::write(&p, serde_json::to_string_pretty(&bad).unwrap()).unwrap();
        let (code, v, _) = gearlab(&[
            "score",
            "--model",
            p.to_str().unwrap(),
            &clip("helical2_30hz_High_1"),
        ]);
        assert_eq!(code, 1, "{field} = {value}: {v}");
        let e = error_of(&v);
        assert!(e.contains(field), "names the field {field}: {e}");
        assert!(e.contains("idler/z24"), "names the gear: {e}");
        assert!(v.get("results").is_none(), "no HIs printed: {v}");
    }
}

/// A bandwidth above the SA's highest order (half the samples per revolution) has no meaning;
/// `fit` refuses it naming `--bandwidth-orders` and the shaft (today's main fits with it).
#[test]
fn an_impossible_bandwidth_is_refused_naming_the_key() {
    let dir = tmp("bandwidth");
    let (code, v, _) = gearlab(&[
        "fit",
        "--rig",
        &rig(),
        "--shaft",
        "idler",
        "--revs-per-block",
        "2",
        "--healthy",
        &clip("helical1_30hz_High_1"),
        "--bandwidth-orders",
        "1000000000",
        "--out",
        dir.join("m.json").to_str().unwrap(),
    ]);
    assert_eq!(code, 1, "{v}");
    let e = error_of(&v);
    assert!(e.contains("--bandwidth-orders"), "{e}");
    assert!(e.contains("idler"), "{e}");
    assert!(!dir.join("m.json").exists());
}

/// The same file twice in `--healthy` is refused before any file is analysed, naming the file
/// (today's main analyses them first, so the error is about the missing third file).
#[test]
fn the_same_file_twice_in_healthy_is_refused_naming_it() {
    let dir = tmp("twice");
    let h = clip("helical1_30hz_High_1");
    let missing = dir.join("missing.zip");
    let (code, v, _) = gearlab(&[
        "fit",
        "--rig",
        &rig(),
        "--healthy",
        &h,
        &h,
        missing.to_str().unwrap(),
        "--out",
        dir.join("m.json").to_str().unwrap(),
    ]);
    assert_eq!(code, 1, "{v}");
    let e = error_of(&v);
    assert!(e.contains("--healthy"), "{e}");
    assert!(e.contains("helical1_30hz_High_1_clip.zip"), "{e}");
    assert!(e.contains("twice"), "{e}");
}

/// Two `--state` of one name are refused naming the state; a file given both as healthy and
/// as a fault state is refused naming the file (a record cannot be both).
#[test]
fn evaluate_refuses_a_state_twice_and_a_training_file_as_a_state() {
    let dir = tmp("states");
    let h = clip("helical1_30hz_High_1");
    let f = clip("helical2_30hz_High_1");
    let run = |states: &[String]| {
        let mut args = vec![
            "evaluate".to_string(),
            "--rig".into(),
            rig(),
            "--shaft".into(),
            "idler".into(),
            "--revs-per-block".into(),
            "2".into(),
            "--healthy".into(),
            h.clone(),
        ];
        for s in states {
            args.push("--state".into());
            args.push(s.clone());
        }
        args.push("--out".into());
        args.push(dir.join("ev").display().to_string());
        let a: Vec<&str> = args.iter().map(String::as_str).collect();
        gearlab(&a)
    };
    let (code, v, _) = run(&[format!("chipped={f}"), format!("chipped={f}")]);
    assert_eq!(code, 1, "{v}");
    let e = error_of(&v);
    assert!(e.contains("--state") && e.contains("chipped"), "{e}");
    let (code, v, _) = run(&[format!("chipped={h}")]);
    assert_eq!(code, 1, "{v}");
    let e = error_of(&v);
    assert!(e.contains("helical1_30hz_High_1_clip.zip"), "{e}");
    assert!(e.contains("--healthy"), "{e}");
}

/// Scoring a file the model was trained on gives in-sample σ (smaller than a new file's):
/// `score` says so loudly, on stderr and in the `warnings` array, and still scores it.
#[test]
fn scoring_a_training_file_warns_loudly() {
    let dir = tmp("reuse");
    let model = fit_idler(&dir);
    let (code, v, _) = gearlab(&[
        "score",
        "--model",
        model.to_str().unwrap(),
        &clip("helical1_30hz_High_1"),
    ]);
    assert_eq!(code, 0, "{v}");
    let w = v["warnings"].as_array().unwrap();
    assert!(
        w.iter().any(|w| {
            let w = w.as_str().unwrap();
            w.contains("helical1_30hz_High_1_clip.zip") && w.contains("training")
        }),
        "{w:?}"
    );
    let out = Command::new(env!("CARGO_BIN_EXE_gearlab"))
        .args(["score", "--model", model.to_str().unwrap()])
        .arg(clip("helical1_30hz_High_1"))
        .output()
        .unwrap();
    assert!(out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("warning:") && err.contains("training"),
        "{err}"
    );
}

/// The rig's warnings (here: a shaft that carries no gear) are printed by `fit` and
/// `score`, on stderr in text mode and in the `warnings` array under `--json`.
#[test]
fn rig_warnings_reach_fit_and_score() {
    let dir = tmp("rigwarn");
    let text = std::fs::read_to_string(rig()).unwrap();
    // A shaft without gears: legal (it can be averaged), but it has no mesh orders.
    let odd = format!("{text}\n[shafts.spare]\nratio_to_tach = 0.5\ngear_teeth = []\n");
    let odd_rig = dir.join("odd.toml");
    std::fs::write(&odd_rig, odd).unwrap();
    let model = dir.join("m.json");
    let (code, v, _) = gearlab(&[
        "fit",
        "--rig",
        odd_rig.to_str().unwrap(),
        "--shaft",
        "idler",
        "--revs-per-block",
        "2",
        "--healthy",
        &clip("helical1_30hz_High_1"),
        "--out",
        model.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{v}");
    let has = |v: &serde_json::Value| {
        v["warnings"]
            .as_array()
            .unwrap()
            .iter()
            .any(|w| w.as_str().unwrap().contains("shafts.spare.gear_teeth"))
    };
    assert!(has(&v), "{v}");
    let (code, v, _) = gearlab(&[
        "score",
        "--model",
        model.to_str().unwrap(),
        "--rig",
        odd_rig.to_str().unwrap(),
        &clip("helical2_30hz_High_1"),
    ]);
    assert_eq!(code, 0, "{v}");
    assert!(has(&v), "{v}");
}

/// A healthy clip too short for the output shaft (36 input revolutions are 7.2 output
/// revolutions: one block of 4) failed with `fitting the healthy references: fitting: 1
/// records, need at least 3`, naming no shaft, gear, reference, file or option. The error now
/// names each, with the option that gives more blocks; and the option does.
#[test]
fn too_few_blocks_to_fit_names_shaft_gear_reference_file_and_option() {
    let dir = tmp("few-blocks");
    let model = dir.join("m.json");
    let model_s = model.display().to_string();
    let healthy = clip("helical1_30hz_High_1");
    let (code, v, _) = gearlab(&[
        "fit",
        "--rig",
        &rig(),
        "--channel",
        "input_side",
        "--healthy",
        &healthy,
        "--out",
        &model_s,
    ]);
    assert_eq!(code, 1, "{v}");
    let err = v["error"].as_str().unwrap();
    for want in [
        "--revs-per-block",
        "shaft output",
        "gear 40",
        "traditional HI",
        "reference `default`",
        "1 block(s) (helical1_30hz_High_1_clip.zip: 1)",
        "need at least 3",
        "one block per 4 revolutions",
    ] {
        assert!(err.contains(want), "{want:?} not in {err}");
    }
    assert!(!model.exists());
    // what the message suggests works: one revolution per block gives 7 blocks
    let (code, v, _) = gearlab(&[
        "fit",
        "--rig",
        &rig(),
        "--channel",
        "input_side",
        "--healthy",
        &healthy,
        "--revs-per-block",
        "1",
        "--out",
        &model_s,
    ]);
    assert_eq!(code, 0, "{v}");
    assert!(model.exists());
}

/// `evaluate` without a manifest pools every healthy file into one reference. Healthy files
/// at 30 and 50 Hz ran to the end, exit 0 and no warning: the split trained on one file and
/// tested the other, so the healthy test file stood at 15σ on the traditional HI (every block
/// a false alarm) and the chipped gear at −0.6σ on the sensitive HI. Mixed speeds are now
/// refused naming `--healthy`, each file and its speed; a labelled file at another speed than
/// the healthy ones is warned about (stderr and `warnings`).
#[test]
fn evaluate_refuses_healthy_files_of_mixed_speeds_and_warns_of_state_speeds() {
    let dir = tmp("mixed-speeds");
    let out = dir.join("ev").display().to_string();
    let state = format!(
        "chipped={},{}",
        clip("helical2_30hz_High_1"),
        clip("helical2_50hz_High_1")
    );
    let (code, v, _) = gearlab(&[
        "evaluate",
        "--rig",
        &rig(),
        "--shaft",
        "idler",
        "--gear",
        "24",
        "--channel",
        "input_side",
        "--healthy",
        &clip("helical1_30hz_High_1"),
        &clip("helical1_50hz_High_1"),
        "--state",
        &state,
        "--out",
        &out,
    ]);
    assert_eq!(code, 1, "{v}");
    let err = v["error"].as_str().unwrap();
    for want in [
        "--healthy: the healthy files run at 2 speeds of shaft idler",
        "helical1_30hz_High_1_clip.zip (9.9",
        "helical1_50hz_High_1_clip.zip (16.6",
        "manifest",
    ] {
        assert!(err.contains(want), "{want:?} not in {err}");
    }
    // one healthy speed: runs, and the 50 Hz chipped file is warned about (not the 30 Hz one)
    let (code, v, stderr) = gearlab(&[
        "evaluate",
        "--rig",
        &rig(),
        "--shaft",
        "idler",
        "--gear",
        "24",
        "--channel",
        "input_side",
        "--healthy",
        &clip("helical1_30hz_High_1"),
        "--state",
        &state,
        "--split",
        "records",
        "--revs-per-block",
        "1",
        "--out",
        &out,
    ]);
    assert_eq!(code, 0, "{v}");
    let warnings: Vec<&str> = v["warnings"]
        .as_array()
        .unwrap()
        .iter()
        .map(|w| w.as_str().unwrap())
        .collect();
    assert_eq!(warnings.len(), 1, "{warnings:?}");
    assert!(
        warnings[0]
            .starts_with("state chipped: helical2_50hz_High_1_clip.zip: shaft idler runs at 16.6"),
        "{warnings:?}"
    );
    assert!(
        stderr.contains("warning: state chipped: helical2_50hz"),
        "{stderr}"
    );
}

/// `fit --channel tach` fitted a health model on the tachometer's pulse train (exit 0), which
/// then scored files as if it described a gear; `evaluate --channel tach` likewise. Both now
/// refuse the tachometer channel naming `--channel` and the rig's vibration channels; a rig
/// whose `default_channel` is the tachometer is refused the same way.
#[test]
fn the_tachometer_channel_is_refused_as_the_vibration_channel() {
    let dir = tmp("tach-channel");
    let model = dir.join("m.json");
    let (code, v, _) = gearlab(&[
        "fit",
        "--rig",
        &rig(),
        "--channel",
        "tach",
        "--revs-per-block",
        "1",
        "--healthy",
        &clip("helical1_30hz_High_1"),
        "--out",
        model.to_str().unwrap(),
    ]);
    assert_eq!(code, 1, "{v}");
    let want = "--channel: 'tach' is the tachometer channel of rig PHM09 helical gearbox: the \
                health indicators need a vibration channel (input_side, output_side)";
    assert_eq!(v["error"], want, "{v}");
    assert!(!model.exists());
    let state = format!("c={}", clip("helical2_30hz_High_1"));
    let out = dir.join("ev");
    let (code, v, _) = gearlab(&[
        "evaluate",
        "--rig",
        &rig(),
        "--channel",
        "tach",
        "--healthy",
        &clip("helical1_30hz_High_1"),
        "--state",
        &state,
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 1, "{v}");
    assert_eq!(v["error"], want, "{v}");
    // the rig's default channel set to the tachometer (a rig warning elsewhere)
    let text = std::fs::read_to_string(rig()).unwrap().replace(
        "default_channel = \"input_side\"",
        "default_channel = \"tach\"",
    );
    let odd = dir.join("tach-default.toml");
    std::fs::write(&odd, text).unwrap();
    let (code, v, _) = gearlab(&[
        "fit",
        "--rig",
        odd.to_str().unwrap(),
        "--revs-per-block",
        "1",
        "--healthy",
        &clip("helical1_30hz_High_1"),
        "--out",
        model.to_str().unwrap(),
    ]);
    assert_eq!(code, 1, "{v}");
    assert!(
        v["error"]
            .as_str()
            .unwrap()
            .contains("(its default_channel)"),
        "{v}"
    );
}

/// A manifest evaluation whose split leaves no healthy test file analysed every file and then
/// failed with `a file-level evaluation (held-out healthy files): 0 records, need at least 1`,
/// naming neither the manifest nor the column. It is refused before any file is read, naming
/// both; a manifest with one healthy file and no split column names the manifest too.
#[test]
fn a_manifest_without_a_held_out_healthy_file_is_refused_before_work() {
    let dir = tmp("no-held-out");
    let fx = root().join("fixtures/phm09");
    let m = dir.join("ev.csv");
    // a file that cannot be read: analysed first, it would fail the run with its own error
    let bad = dir.join("not-a-zip.zip");
    std::fs::write(&bad, "not a zip").unwrap();
    std::fs::write(
        &m,
        format!(
            "path,condition,state,split\n{0}/helical1_30hz_High_1_clip.zip,High,healthy,train\n\
             {0}/helical1_50hz_High_1_clip.zip,High,healthy,train\n\
             {1},High,chipped,test\n",
            fx.display(),
            bad.display()
        ),
    )
    .unwrap();
    let out = dir.join("ev");
    let (code, v, stderr) = gearlab(&[
        "evaluate",
        "--rig",
        &rig(),
        "--channel",
        "input_side",
        "--revs-per-block",
        "1",
        "--manifest",
        m.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 1, "{v}");
    let e = v["error"].as_str().unwrap();
    assert!(
        e.contains("ev.csv: no held-out healthy file: 2 of 2 healthy row(s) train the model (split = train): mark at least one healthy row split = test"),
        "{e}"
    );
    assert!(
        !stderr.contains("evaluate: "),
        "files were analysed first: {stderr}"
    );
    std::fs::write(
        &m,
        format!(
            "path,condition,state\n{0}/helical1_30hz_High_1_clip.zip,High,healthy\n\
             {0}/helical2_30hz_High_1_clip.zip,High,chipped\n",
            fx.display()
        ),
    )
    .unwrap();
    let (code, v, _) = gearlab(&[
        "evaluate",
        "--rig",
        &rig(),
        "--channel",
        "input_side",
        "--manifest",
        m.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 1, "{v}");
    let e = v["error"].as_str().unwrap();
    assert!(
        e.contains("ev.csv: splitting its 1 healthy file(s)") && e.contains("split column"),
        "{e}"
    );
}

/// A missing file in `fit`, `score` or `evaluate` was reported as `reading X: X: No such file
/// or directory`, the path twice, and only when its turn came (the files before it analysed
/// first; a manifest's row 50 after 49 files). Every listed file is now checked before any is
/// read, the path named once, a manifest's row and folder named.
#[test]
fn a_missing_file_is_named_once_before_any_work() {
    let dir = tmp("missing");
    let missing = dir.join("gone.zip").display().to_string();
    let model = dir.join("m.json").display().to_string();
    let good = clip("helical1_30hz_High_1");
    let (code, v, _) = gearlab(&[
        "fit",
        "--rig",
        &rig(),
        "--channel",
        "input_side",
        "--healthy",
        &good,
        &missing,
        "--out",
        &model,
    ]);
    assert_eq!(code, 1, "{v}");
    let e = v["error"].as_str().unwrap();
    assert_eq!(
        e,
        format!("--healthy: 1 of 2 file(s) do not exist, first {missing}")
    );
    let state = format!("c={missing}");
    let out = dir.join("ev").display().to_string();
    let (code, v, _) = gearlab(&[
        "evaluate",
        "--rig",
        &rig(),
        "--healthy",
        &good,
        "--state",
        &state,
        "--out",
        &out,
    ]);
    assert_eq!(code, 1, "{v}");
    assert_eq!(
        v["error"].as_str().unwrap(),
        format!("--state: 1 of 1 file(s) do not exist, first {missing}")
    );
    // analyze: before the first file's outputs are written
    let an = dir.join("an");
    let (code, v, _) = gearlab(&[
        "analyze",
        "--rig",
        &rig(),
        &good,
        &missing,
        "--out",
        an.to_str().unwrap(),
    ]);
    assert_eq!(code, 1, "{v}");
    assert_eq!(
        v["error"].as_str().unwrap(),
        format!("FILE: 1 of 2 file(s) do not exist, first {missing}")
    );
    assert!(!an.exists(), "the first file was analysed before the check");
    // a manifest: the row, the resolved path and the folder it is relative to
    let m = dir.join("train.csv");
    std::fs::write(&m, format!("path,condition\n{good},High\ngone.zip,High\n")).unwrap();
    let (code, v, _) = gearlab(&[
        "fit",
        "--rig",
        &rig(),
        "--channel",
        "input_side",
        "--manifest",
        m.to_str().unwrap(),
        "--out",
        &model,
    ]);
    assert_eq!(code, 1, "{v}");
    let e = v["error"].as_str().unwrap();
    assert!(
        e.contains("train.csv: 1 listed file(s) do not exist, first on line 3: ")
            && e.contains("relative to the manifest's folder"),
        "{e}"
    );
    assert_eq!(e.matches("gone.zip").count(), 1, "{e}");
}

/// `fit --calibration leave-one-file-out` on one healthy file fell back to leave-one-out
/// without a word (exit 0, no warning; only each model's `calibration` field said so). The
/// substitution is now a warning per reference; the default calibration raises none.
#[test]
fn a_calibration_that_cannot_be_honoured_is_warned_about() {
    let dir = tmp("lofo");
    let model = dir.join("m.json").display().to_string();
    let h = clip("helical1_30hz_High_1");
    let (code, v, stderr) = gearlab(&[
        "fit",
        "--rig",
        &rig(),
        "--channel",
        "input_side",
        "--revs-per-block",
        "1",
        "--calibration",
        "leave-one-file-out",
        "--healthy",
        &h,
        "--out",
        &model,
    ]);
    assert_eq!(code, 0, "{v}");
    let w: Vec<&str> = v["warnings"]
        .as_array()
        .unwrap()
        .iter()
        .map(|w| w.as_str().unwrap())
        .collect();
    assert_eq!(w.len(), 3, "{w:?}"); // one per shaft of the rig
    assert!(
        w.iter().all(|w| w.contains("(1 training file(s)): calibrated leave_one_out instead of the requested leave_one_group_out")),
        "{w:?}"
    );
    assert!(
        stderr.contains("warning: shaft idler: reference `default`"),
        "{stderr}"
    );
    let (code, v, _) = gearlab(&[
        "fit",
        "--rig",
        &rig(),
        "--channel",
        "input_side",
        "--revs-per-block",
        "1",
        "--healthy",
        &h,
        "--out",
        &model,
    ]);
    assert_eq!(code, 0, "{v}");
    assert_eq!(v["warnings"].as_array().unwrap().len(), 0, "{v}");
}

/// A fit on 3 blocks (the least it can compute) ran without a word, though its σ scale rests
/// on spreads of 2 blocks (a PHM09 clip's idler shaft in blocks of 4 revolutions: on such a fit
/// `evaluate` put every healthy block at −0.50 ± 0.05σ and the chipped gear at −0.6σ). It is
/// warned about below 5 blocks, with the reason; 12 blocks raise no warning.
#[test]
fn a_fit_on_too_few_blocks_for_a_stable_sigma_is_warned_about() {
    let dir = tmp("few-stable");
    let model = dir.join("m.json").display().to_string();
    let h = clip("helical1_30hz_High_1");
    let (code, v, _) = gearlab(&[
        "fit",
        "--rig",
        &rig(),
        "--channel",
        "input_side",
        "--shaft",
        "idler",
        "--healthy",
        &h,
        "--out",
        &model,
    ]);
    assert_eq!(code, 0, "{v}");
    let w = v["warnings"].as_array().unwrap();
    assert_eq!(w.len(), 1, "{v}");
    let w = w[0].as_str().unwrap();
    assert!(
        w.starts_with("shaft idler: reference `default` at 9.9")
            && w.contains("3 training block(s)")
            && w.contains("unreliable below 5 blocks"),
        "{w}"
    );
    let (code, v, _) = gearlab(&[
        "fit",
        "--rig",
        &rig(),
        "--channel",
        "input_side",
        "--shaft",
        "idler",
        "--revs-per-block",
        "1",
        "--healthy",
        &h,
        "--out",
        &model,
    ]);
    assert_eq!(code, 0, "{v}");
    assert_eq!(v["warnings"].as_array().unwrap().len(), 0, "{v}");
}

/// A manifest test file whose condition no training file has failed only when its turn came,
/// after every other file was analysed (`scoring …: condition `Low` has no healthy reference
/// in the model`). It is refused before any file is read, naming the file and the labels.
#[test]
fn a_test_condition_without_training_files_is_refused_before_work() {
    let dir = tmp("orphan-label");
    let fx = root().join("fixtures/phm09");
    let bad = dir.join("not-a-zip.zip"); // analysed first, it would fail with its own error
    std::fs::write(&bad, "not a zip").unwrap();
    let m = dir.join("ev.csv");
    std::fs::write(
        &m,
        format!(
            "path,condition,state,split\n{0}/helical1_30hz_High_1_clip.zip,High,healthy,train\n\
             {0}/helical1_50hz_High_1_clip.zip,High,healthy,test\n{1},High,chipped,test\n\
             {0}/helical2_50hz_High_1_clip.zip,Low,chipped,test\n",
            fx.display(),
            bad.display()
        ),
    )
    .unwrap();
    let out = dir.join("ev");
    let (code, v, _) = gearlab(&[
        "evaluate",
        "--rig",
        &rig(),
        "--channel",
        "input_side",
        "--manifest",
        m.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 1, "{v}");
    let e = v["error"].as_str().unwrap();
    assert!(
        e.contains("ev.csv: 1 test file(s) have a condition no training file has, first ")
            && e.contains(
                "helical2_50hz_High_1_clip.zip (condition `Low`; the training files have `High`)"
            ),
        "{e}"
    );
}

/// `score --manifest` with a row whose condition the model does not know failed when its turn
/// came, after the rows before it were analysed; it is refused before any file is read.
#[test]
fn score_refuses_an_unknown_condition_before_work() {
    let dir = tmp("score-label");
    let fx = root().join("fixtures/phm09");
    let train = dir.join("train.csv");
    std::fs::write(
        &train,
        format!(
            "path,condition\n{}/helical1_30hz_High_1_clip.zip,High\n",
            fx.display()
        ),
    )
    .unwrap();
    let model = dir.join("m.json");
    let (code, v, _) = gearlab(&[
        "fit",
        "--rig",
        &rig(),
        "--channel",
        "input_side",
        "--revs-per-block",
        "1",
        "--manifest",
        train.to_str().unwrap(),
        "--out",
        model.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{v}");
    let bad = dir.join("not-a-zip.zip"); // read first, it would fail with its own error
    std::fs::write(&bad, "not a zip").unwrap();
    let test = dir.join("test.csv");
    std::fs::write(
        &test,
        format!(
            "path,condition\n{},High\n{}/helical2_30hz_High_1_clip.zip,Low\n",
            bad.display(),
            fx.display()
        ),
    )
    .unwrap();
    let (code, v, _) = gearlab(&[
        "score",
        "--model",
        model.to_str().unwrap(),
        "--manifest",
        test.to_str().unwrap(),
    ]);
    assert_eq!(code, 1, "{v}");
    let e = v["error"].as_str().unwrap();
    assert!(
        e.contains("test.csv: 1 file(s) have a condition the model has no healthy reference for")
            && e.contains("(condition `Low`; the model has `High`)"),
        "{e}"
    );
}
