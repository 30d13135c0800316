//! `gearlab modes` and `gearlab simulate`: run the real binary (short runs only).

#![allow(clippy::unwrap_used, clippy::panic)]

use std::path::{Path, PathBuf};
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

fn repo(p: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").join(p)
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("gearlab-dyn-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn modes_of_the_spur_rig_match_the_spec_list() {
    // Reference: docs/model.md, reference values, the nine lowest natural frequencies of the source group's spur
    // model (104 … 8747 Hz), here with the potential-energy mean mesh stiffness.
    let cfg = repo("configs/spur-18-35.toml");
    let (ok, v) = gearlab(&["modes", cfg.to_str().unwrap(), "--json"]);
    assert!(ok, "{v}");
    let f: Vec<f64> = v["frequencies_hz"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    assert_eq!(f.len(), 13);
    let reference = [
        104.0, 418.0, 1471.0, 1537.0, 1537.0, 2540.0, 2989.0, 2989.0, 8747.0,
    ];
    for (i, r) in reference.iter().enumerate() {
        assert!(((f[i] - r) / r).abs() < 0.05, "mode {i}: {} vs {r}", f[i]);
    }
}

#[test]
fn simulate_writes_the_record_format_and_reports_timing() {
    let out = tmp("sim");
    let (ok, v) = gearlab(&[
        "simulate",
        "--fault",
        "BT3",
        "--seconds",
        "0.03",
        "--transient-s",
        "0.004",
        "--out",
        out.to_str().unwrap(),
        "--stem",
        "r",
        "--csv",
        "--json",
    ]);
    assert!(ok, "{v}");
    for k in ["record", "fs_hz", "duration_s", "wall_s", "realtime_factor"] {
        assert!(v.get(k).is_some(), "missing {k} in {v}");
    }
    assert_eq!(v["fs_hz"].as_f64().unwrap(), 50_000.0);
    assert!((v["duration_s"].as_f64().unwrap() - 0.03).abs() < 1e-9);
    let side: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("r.json")).unwrap()).unwrap();
    assert_eq!(side["format"], "gearlab-record");
    assert_eq!(side["meta"]["state"], "BT3");
    assert_eq!(side["gears"]["output"][0], 35);
    for ch in ["vertical", "horizontal", "axial", "tach"] {
        let file = side["channels"][ch].as_str().unwrap();
        let x = order_tracking::io::npy::read_f64(out.join(file)).unwrap();
        assert_eq!(x.len(), 1500, "{ch}");
        assert!(x.iter().all(|v| v.is_finite()));
    }
    let vert = order_tracking::io::npy::read_f64(out.join("r.vertical.npy")).unwrap();
    assert!(
        vert.iter().any(|v| v.abs() > 1e-6),
        "vertical signal is silent"
    );
    let pulses = order_tracking::io::npy::read_f64(
        out.join(side["tach"]["pulse_times_file"].as_str().unwrap()),
    )
    .unwrap();
    assert!(!pulses.is_empty());
    assert!(out.join("r.csv").exists());
    assert!(out.join("r.png").exists());
}

#[test]
fn bad_dynamics_and_simulation_values_are_errors_naming_the_keys() {
    let text = std::fs::read_to_string(repo("configs/spur-18-35.toml")).unwrap();
    let text = text
        .replace(
            "brake_inertia_kg_m2 = 4.5e-3",
            "brake_inertia_kg_m2 = -4.5e-3",
        )
        .replace("relative_tolerance = 1e-5", "relative_tolerance = 0.0");
    let dir = tmp("bad");
    let cfg = dir.join("bad.toml");
    std::fs::write(&cfg, text).unwrap();
    let (ok, v) = gearlab(&["modes", cfg.to_str().unwrap(), "--json"]);
    assert!(!ok);
    let msg = v["error"].as_str().unwrap();
    assert!(msg.contains("dynamics.brake_inertia_kg_m2"), "{msg}");
    let text = std::fs::read_to_string(repo("configs/spur-18-35.toml"))
        .unwrap()
        .replace("relative_tolerance = 1e-5", "relative_tolerance = 0.0");
    std::fs::write(&cfg, text).unwrap();
    let (ok, v) = gearlab(&[
        "simulate",
        cfg.to_str().unwrap(),
        "--out",
        dir.to_str().unwrap(),
        "--json",
    ]);
    assert!(!ok);
    let msg = v["error"].as_str().unwrap();
    assert!(msg.contains("simulation.relative_tolerance"), "{msg}");
}

/// A record shorter than one revolution of the gear shaft simulates, but nothing can be
/// order-tracked on the gear from it: a warning names `simulation.duration_s` and the
/// shortest duration that holds one revolution (gear speed = input × z_p / z_g, from the
/// default rig's teeth). A record of several revolutions has no such warning.
#[test]
fn a_record_shorter_than_one_gear_revolution_warns() {
    let out = tmp("short");
    let run = |speed: &str, seconds: &str| {
        gearlab(&[
            "simulate",
            "--speed-rps",
            speed,
            "--seconds",
            seconds,
            "--out",
            out.to_str().unwrap(),
            "--stem",
            &format!("r{speed}"),
            "--json",
        ])
    };
    let (ok, v) = run("0.5", "0.5");
    assert!(ok, "{v}");
    let w: Vec<&str> = v["warnings"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(Value::as_str)
        .collect();
    assert_eq!(w.len(), 1, "{w:?}");
    assert!(
        w[0].starts_with(
            "simulation.duration_s: 0.5 s at 0.5 rps holds 0.129 revolutions of the gear shaft"
        ),
        "{}",
        w[0]
    );
    let (ok, v) = run("45", "0.1");
    assert!(ok, "{v}");
    assert!(v["warnings"].as_array().unwrap().is_empty(), "{v}");
}
