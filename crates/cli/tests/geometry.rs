//! `gearlab geometry` and `gearlab faults`: run the real binary and check its JSON.

#![allow(clippy::unwrap_used, clippy::panic)]

use std::path::{Path, PathBuf};
use std::process::Command;

use serde_json::Value;

fn gearlab(args: &[&str]) -> (bool, Value, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_gearlab"))
        .args(args)
        .output()
        .unwrap();
    let stdout = String::from_utf8(out.stdout).unwrap();
    let v = if args.contains(&"--json") {
        serde_json::from_str(stdout.trim()).unwrap_or_else(|e| panic!("{e}: {stdout}"))
    } else {
        Value::Null
    };
    (out.status.success(), v, stdout)
}

fn repo(p: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").join(p)
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("gearlab-geom-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn geometry_default_is_the_paper_rig() {
    let (ok, v, _) = gearlab(&["geometry", "--json"]);
    assert!(ok);
    // ISO 21771 by hand for 18/35, m_n 3, α_n 20°, β 21.5°, b 30 (mm):
    let beta = 21.5f64.to_radians();
    let mt = 3.0 / beta.cos();
    let at = (20f64.to_radians().tan() / beta.cos()).atan();
    let (r1, r2) = (9.0 * mt, 17.5 * mt);
    let (rb1, rb2) = (r1 * at.cos(), r2 * at.cos());
    let g = ((r1 + 3.0).powi(2) - rb1 * rb1).sqrt() + ((r2 + 3.0).powi(2) - rb2 * rb2).sqrt()
        - (r1 + r2) * at.sin();
    let ea = g / (std::f64::consts::PI * mt * at.cos());
    let eb = 30.0 * beta.sin() / (std::f64::consts::PI * 3.0);
    let c = &v["contact_ratio"];
    assert!((c["transverse"].as_f64().unwrap() - ea).abs() < 1e-9);
    assert!((c["overlap"].as_f64().unwrap() - eb).abs() < 1e-9);
    assert!((c["total"].as_f64().unwrap() - 2.63).abs() < 0.0263);
    let bb = (beta.tan() * at.cos()).atan().to_degrees();
    assert!((v["base_helix_angle_deg"].as_f64().unwrap() - bb).abs() < 1e-9);
    assert!((v["centre_distance_mm"].as_f64().unwrap() - (r1 + r2)).abs() < 1e-9);
    let s = &v["slices"];
    // Reference: `stiffness.slices = 60` in configs/paper-helical.toml (the embedded rig).
    assert_eq!(s["count"], 60);
    assert_eq!(s["z_mm"].as_array().unwrap().len(), 60);
    assert!((s["total_lag_cycles"].as_f64().unwrap() - eb).abs() < 1e-9);
    assert!((v["pinion"]["tip_radius_mm"].as_f64().unwrap() - (r1 + 3.0)).abs() < 1e-9);
    assert!(v["config"].as_str().unwrap().contains("paper-helical"));
}

#[test]
fn geometry_of_a_config_file_and_readable_table() {
    let spur = repo("configs/spur-18-35.toml");
    let (ok, v, _) = gearlab(&[
        "geometry",
        spur.to_str().unwrap(),
        "--json",
        "--slices",
        "10",
    ]);
    assert!(ok);
    assert_eq!(v["contact_ratio"]["overlap"], 0.0);
    assert_eq!(v["slices"]["count"], 10);
    assert_eq!(v["base_helix_angle_deg"], 0.0);
    let d = tmp("profiles");
    let (ok, v, _) = gearlab(&[
        "geometry",
        "--json",
        "--format",
        "svg",
        "--plot",
        d.to_str().unwrap(),
    ]);
    assert!(ok);
    assert_eq!(v["plots"].as_array().unwrap().len(), 1);
    let svg = std::fs::read_to_string(d.join("tooth-profiles.svg")).unwrap();
    assert!(svg.contains("base circle") && svg.contains("pinion"));
    let (ok, _, text) = gearlab(&["geometry"]);
    assert!(ok);
    assert!(text.contains("contact ratio") && text.contains("pinion") && text.contains("2.628"));
}

#[test]
fn geometry_errors_name_file_and_key() {
    let d = tmp("bad");
    let text = std::fs::read_to_string(repo("configs/paper-helical.toml")).unwrap();
    let bad = d.join("bad-key.toml");
    std::fs::write(&bad, text.replace("face_width_mm", "face_wdith_mm")).unwrap();
    let (ok, v, _) = gearlab(&["geometry", bad.to_str().unwrap(), "--json"]);
    assert!(!ok);
    let e = v["error"].as_str().unwrap();
    assert!(
        e.contains("bad-key.toml") && e.contains("face_wdith_mm") && e.contains("line"),
        "{e}"
    );
    let bad = d.join("bad-values.toml");
    std::fs::write(
        &bad,
        text.replace("teeth_pinion = 18", "teeth_pinion = 3")
            .replace("helix_angle_deg = 21.5", "helix_angle_deg = 50.0"),
    )
    .unwrap();
    let (ok, v, _) = gearlab(&["geometry", bad.to_str().unwrap(), "--json"]);
    assert!(!ok);
    let e = v["error"].as_str().unwrap();
    assert!(
        e.contains("bad-values.toml")
            && e.contains("teeth_pinion (line 6)")
            && e.contains("helix_angle_deg (line 9)"),
        "{e}"
    );
}

#[test]
fn faults_lists_the_catalogue_and_plots_masks() {
    let (ok, v, _) = gearlab(&["faults", "--json"]);
    assert!(ok);
    let states = v["states"].as_array().unwrap();
    let names: Vec<&str> = states.iter().map(|s| s["name"].as_str().unwrap()).collect();
    assert_eq!(
        names,
        [
            "healthy", "CT1", "CT2", "CT3", "CT4", "BT1", "BT2", "BT3", "BT4", "BT5", "BT6", "MT"
        ]
    );
    let f: Vec<f64> = states
        .iter()
        .map(|s| s["removed_fraction"].as_f64().unwrap())
        .collect();
    assert_eq!(f[0], 0.0);
    assert_eq!(f[11], 1.0);
    assert!(f.windows(2).all(|w| w[1] > w[0]), "{f:?}");

    let d = tmp("plots");
    let (ok, v, _) = gearlab(&[
        "faults",
        "--json",
        "--plot",
        d.to_str().unwrap(),
        "--format",
        "png",
    ]);
    assert!(ok);
    assert_eq!(v["plots"].as_array().unwrap().len(), 13);
    for n in names {
        let p = d.join(format!("mask-{n}.png"));
        assert!(
            std::fs::metadata(&p).unwrap().len() > 1000,
            "{}",
            p.display()
        );
    }

    let bad = d.join("faults.toml");
    std::fs::write(&bad, "[[state]]\nname = \"x\"\nshape = 1\n").unwrap();
    let (ok, v, _) = gearlab(&["faults", "--json", "--catalogue", bad.to_str().unwrap()]);
    assert!(!ok);
    let e = v["error"].as_str().unwrap();
    assert!(
        e.contains("faults.toml") && e.contains("shape") && e.contains("line 3"),
        "{e}"
    );
}
