//! `gearlab stiffness`: run the real binary and check its JSON and files.

#![allow(clippy::unwrap_used, clippy::panic)]

use std::path::PathBuf;
use std::process::Command;

use serde_json::Value;

fn gearlab(args: &[&str]) -> (bool, Value) {
    let out = Command::new(env!("CARGO_BIN_EXE_gearlab"))
        .args(args)
        .output()
        .unwrap();
    let stdout = String::from_utf8(out.stdout).unwrap();
    let v = serde_json::from_str(stdout.trim()).unwrap_or_else(|e| panic!("{e}: {stdout}"));
    (out.status.success(), v)
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("gearlab-stiff-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn config(name: &str) -> String {
    format!("{}/../../configs/{name}", env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn all_states_of_the_default_rig_with_files() {
    let out = tmp("all");
    let (ok, v) = gearlab(&[
        "stiffness",
        "--all",
        "--points",
        "1400",
        "--out",
        out.to_str().unwrap(),
        "--json",
    ]);
    assert!(ok, "{v}");
    let states = v["states"].as_array().unwrap();
    let names: Vec<&str> = states
        .iter()
        .map(|s| s["fault"].as_str().unwrap())
        .collect();
    assert_eq!(
        names,
        [
            "healthy", "CT1", "CT2", "CT3", "CT4", "BT1", "BT2", "BT3", "BT4", "BT5", "BT6", "MT"
        ]
    );
    // The paper's observation: the mean GMS falls strictly with the damage.
    let means: Vec<f64> = states
        .iter()
        .map(|s| s["gms_n_per_m"]["mean"].as_f64().unwrap())
        .collect();
    assert!(means.windows(2).all(|w| w[1] < w[0]), "{means:?}");
    // Healthy within 25 % of ISO 6336-1 (SPEC §3), contact ratio ε_γ ≈ 2.63 (SPEC §4).
    let iso = states[0]["iso6336_mean_n_per_m"].as_f64().unwrap();
    assert!((means[0] / iso - 1.0).abs() < 0.25);
    let eg = states[0]["contact_ratio_total"].as_f64().unwrap();
    assert!((eg - 2.63).abs() < 0.01, "{eg}");
    for s in states {
        let g = &s["gms_n_per_m"];
        assert!(g["min"].as_f64().unwrap() <= g["mean"].as_f64().unwrap());
        assert!(g["mean"].as_f64().unwrap() <= g["max"].as_f64().unwrap());
    }
    for f in [
        "gms-healthy.csv",
        "gms-MT.csv",
        "single-pair-BT3.csv",
        "summary.json",
        "run.json",
        "gms-revolution.png",
        "single-pair.png",
    ] {
        assert!(out.join(f).is_file(), "missing {f}");
    }
    let csv = std::fs::read_to_string(out.join("gms-BT6.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next().unwrap(),
        "theta_gear_rad,mesh_cycles,gms_n_per_m,pairs_in_contact,contact_length_m,load_centre_m,excitation_m"
    );
    assert_eq!(lines.count(), 1400);
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn one_fault_on_the_spur_rig_comes_with_healthy() {
    let (ok, v) = gearlab(&[
        "stiffness",
        &config("spur-18-35.toml"),
        "--fault",
        "bt3",
        "--points",
        "700",
        "--json",
    ]);
    assert!(ok, "{v}");
    let states = v["states"].as_array().unwrap();
    assert_eq!(states.len(), 2);
    assert_eq!(states[0]["fault"], "healthy");
    assert_eq!(states[1]["fault"], "BT3");
    // Published potential-energy range for this pair: 4.4e8–4.8e8 N/m (SPEC §3).
    let mean = states[0]["gms_n_per_m"]["mean"].as_f64().unwrap();
    assert!((4.4e8..=4.8e8).contains(&mean), "{mean}");
}

#[test]
fn bad_input_is_a_json_error() {
    let (ok, v) = gearlab(&["stiffness", "--fault", "XX9", "--json"]);
    assert!(!ok);
    assert!(v["error"].as_str().unwrap().contains("XX9"));
    let dir = tmp("badcfg");
    std::fs::create_dir_all(&dir).unwrap();
    let cfg = dir.join("bad.toml");
    let text = std::fs::read_to_string(config("paper-helical.toml"))
        .unwrap()
        .replace("slices = 60 ", "slices = 0 ")
        .replace("poisson_ratio = 0.3", "poisson_ratio = 0.7");
    std::fs::write(&cfg, text).unwrap();
    let (ok, v) = gearlab(&["stiffness", cfg.to_str().unwrap(), "--json"]);
    assert!(!ok);
    let msg = v["error"].as_str().unwrap();
    assert!(
        msg.contains("slices") && msg.contains("poisson_ratio"),
        "{msg}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
