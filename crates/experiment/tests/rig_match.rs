//! `check_same_gearbox`: a rig given to score files with must describe the gearbox the model
//! was fitted on (the same gear teeth and shaft speed ratios), whatever else differs. The
//! rigs are written here, so the expected answer is known by construction.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::path::Path;

use gear_experiment::health::check_same_gearbox;
use order_tracking::Rig;

/// The PHM09 rig (`configs/phm09-helical.toml`: 16/48, 24/40, tachometer on the input shaft).
fn phm09() -> Rig {
    Rig::load(Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs/phm09-helical.toml"))
        .unwrap()
}

/// The PHM09 gearbox with the tachometer on `tach` (every speed ratio relative to that
/// shaft), sampled at `fs`, `teeth24` teeth on the idler pinion and the idler turning at
/// `idler_to_input` times the input.
fn rig(tach: &str, fs: f64, teeth24: u32, idler_to_input: f64) -> Rig {
    let mut r = phm09();
    let input_to_tach = 1.0 / r.shafts[tach].ratio_to_tach;
    r.tach.shaft = tach.to_string();
    r.sample_rate_hz = Some(fs);
    let output_to_input = r.shafts["output"].ratio_to_tach / r.shafts["input"].ratio_to_tach;
    for (name, to_input) in [
        ("input", 1.0),
        ("idler", idler_to_input),
        ("output", output_to_input),
    ] {
        r.shafts.get_mut(name).unwrap().ratio_to_tach = to_input * input_to_tach;
    }
    r.shafts.get_mut("idler").unwrap().gear_teeth = vec![48, teeth24];
    r
}

fn shafts() -> Vec<String> {
    ["input", "idler", "output"].map(String::from).to_vec()
}

#[test]
fn the_same_gearbox_passes_whatever_the_layout_or_the_tachometer_shaft() {
    let model = rig("input", 66_666.7, 24, 1.0 / 3.0);
    check_same_gearbox(
        &model,
        &rig("input", 50_000.0, 24, 1.0 / 3.0),
        &shafts(),
        "r",
    )
    .unwrap();
    // The tachometer on the output shaft: every ratio relative to it, the same gearbox.
    check_same_gearbox(
        &model,
        &rig("output", 66_666.7, 24, 1.0 / 3.0),
        &shafts(),
        "r",
    )
    .unwrap();
}

#[test]
fn another_ratio_or_tooth_count_is_refused_naming_the_key() {
    let model = rig("input", 66_666.7, 24, 1.0 / 3.0);
    let msg = check_same_gearbox(
        &model,
        &rig("input", 66_666.7, 25, 0.25),
        &shafts(),
        "r.toml",
    )
    .unwrap_err()
    .to_string();
    assert!(msg.contains("r.toml"), "{msg}");
    assert!(msg.contains("shafts.idler.gear_teeth: [48, 25]"), "{msg}");
    assert!(msg.contains("shafts.idler.ratio_to_tach: 0.25"), "{msg}");
    // With the tachometer elsewhere, the idler's speed relative to the input shaft is compared.
    let msg = check_same_gearbox(
        &model,
        &rig("output", 66_666.7, 24, 0.25),
        &shafts(),
        "r.toml",
    )
    .unwrap_err()
    .to_string();
    assert!(msg.contains("shafts.idler.ratio_to_tach"), "{msg}");
    // A shaft the model was fitted on must exist.
    let mut two = rig("input", 66_666.7, 24, 1.0 / 3.0);
    two.shafts.remove("output");
    let msg = check_same_gearbox(&model, &two, &shafts(), "r.toml")
        .unwrap_err()
        .to_string();
    assert!(msg.contains("shafts.output: missing"), "{msg}");
}
