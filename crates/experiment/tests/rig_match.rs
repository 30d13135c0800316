//! `check_same_gearbox`: a rig given to score files with must describe the gearbox the model
//! was fitted on (the same gear teeth and shaft speed ratios), whatever else differs. The
//! rigs are written here, so the expected answer is known by construction.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::path::Path;

use gear_experiment::health::check_same_gearbox;
use order_tracking::Rig;

/// The PHM09 gearbox (16/48, 24/40) with the tachometer on `tach` (its speed ratios relative
/// to that shaft), sampled at `fs`, `teeth24` teeth on the idler pinion.
fn rig(tach: &str, fs: f64, teeth24: u32, idler_to_input: f64) -> Rig {
    let input = match tach {
        "input" => 1.0,
        "output" => 5.0,
        _ => unreachable!(),
    };
    let text = format!(
        r#"
sample_rate_hz = {fs}
[channels]
acc = 0
tach = 1
[tach]
channel = "tach"
pulses_per_rev = 1
shaft = "{tach}"
[shafts.input]
ratio_to_tach = {input}
gear_teeth = [16]
[shafts.idler]
ratio_to_tach = {}
gear_teeth = [48, {teeth24}]
[shafts.output]
ratio_to_tach = {}
gear_teeth = [40]
"#,
        input * idler_to_input,
        input / 5.0
    );
    Rig::from_toml_str(Path::new("rig.toml"), &text).unwrap()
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
