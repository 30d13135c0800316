//! `gearlab analyze` end to end: the real binary on synthetic files with known content, a file
//! with a doubled tachometer pulse, bad input, and (when present) a real PHM09 recording.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // tests may unwrap

use std::f64::consts::PI;
use std::path::{Path, PathBuf};
use std::process::Command;

const RIG: &str = r#"
sample_rate_hz = 5000.0
[channels]
acc = 0
tach = 1
[tach]
channel = "tach"
pulses_per_rev = 2
shaft = "input"
[shafts.input]
ratio_to_tach = 1.0
gear_teeth = [20]
[shafts.output]
ratio_to_tach = 0.5
gear_teeth = [40]
"#;

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("gearlab-analyze-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// 4 s at 5 kHz, input shaft at 12.5 rev/s: acc = 1.0 cos(2π·20φ) + 0.2 cos(2π·9φ) (input
/// orders) + 0.3 cos(2π·0.5·7φ) (order 7 of the output shaft at half speed); tach: a smooth
/// 2-per-rev sine whose upward zero crossings are at φ = k/2. `extra` inserts a spike.
fn write_file(dir: &Path, extra: Option<usize>) -> PathBuf {
    let fs = 5000.0;
    let mut s = String::from("acc tach\n");
    for i in 0..20_000 {
        let phi = 12.5 * i as f64 / fs;
        let acc = (2.0 * PI * 20.0 * phi).cos()
            + 0.2 * (2.0 * PI * 9.0 * phi).cos()
            + 0.3 * (2.0 * PI * 3.5 * phi).cos();
        let mut tach = (2.0 * PI * 2.0 * phi).sin();
        if let Some(j) = extra
            && (j..j + 3).contains(&i)
        {
            tach = if i == j { -1.0 } else { 1.0 };
        }
        s.push_str(&format!("{acc:.9e} {tach:.9e}\n"));
    }
    let p = dir.join("synthetic.txt");
    std::fs::write(&p, s).unwrap();
    p
}

fn gearlab(args: &[&str]) -> (bool, serde_json::Value) {
    let out = Command::new(env!("CARGO_BIN_EXE_gearlab"))
        .arg("--json")
        .args(args)
        .output()
        .unwrap();
    let stdout = String::from_utf8(out.stdout).unwrap();
    let v: serde_json::Value = serde_json::from_str(stdout.trim())
        .unwrap_or_else(|e| panic!("not one JSON object ({e}): {stdout}"));
    (out.status.success(), v)
}

#[test]
fn synthetic_orders_and_outputs() {
    let d = tmp("ok");
    let rig = d.join("rig.toml");
    std::fs::write(&rig, RIG).unwrap();
    let file = write_file(&d, None);
    let out = d.join("out");
    let (ok, v) = gearlab(&[
        "analyze",
        "--rig",
        rig.to_str().unwrap(),
        file.to_str().unwrap(),
        "--revs-per-block",
        "10",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(ok, "{v}");
    let f = &v["files"][0];
    assert_eq!(f["shaft"], "input");
    assert!((f["speed_hz"].as_f64().unwrap() - 12.5).abs() < 1e-6, "{f}");
    let revs = f["revolutions"].as_u64().unwrap();
    assert_eq!(revs, 49); // pulses at φ = 0.5 … 49.5 (the crossing at φ = 0 is not armed)
    assert_eq!(f["blocks"], 4);
    assert_eq!(f["pulse_problems"].as_array().unwrap().len(), 0);
    let top = f["top_orders"].as_array().unwrap();
    assert_eq!(top.len(), 10);
    assert_eq!(top[0]["order"], 20);
    assert!((top[0]["amplitude"].as_f64().unwrap() - 1.0).abs() < 0.005);
    assert_eq!(top[1]["order"], 9);
    assert!((top[1]["amplitude"].as_f64().unwrap() - 0.2).abs() < 0.002);
    // the output shaft's order 7 is not synchronous with the input shaft: averaged down
    assert!(top[2]["amplitude"].as_f64().unwrap() < 0.05);
    let dir = out.join("synthetic");
    for name in [
        "sa.csv",
        "sa.npy",
        "residual.npy",
        "difference.npy",
        "envelope.npy",
        "spectrum.csv",
        "spectrum.npy",
        "blocks.csv",
        "summary.json",
        "sa.png",
        "spectrum.png",
    ] {
        assert!(dir.join(name).exists(), "{name} missing");
    }
    let sa = order_tracking::io::npy::read_f64(dir.join("sa.npy")).unwrap();
    assert_eq!(sa.len(), f["samples_per_rev"].as_u64().unwrap() as usize);
    let spec = order_tracking::io::npy::read_f64(dir.join("spectrum.npy")).unwrap();
    assert!((spec[20] - 1.0).abs() < 0.005);
    // the difference signal has the mesh (20) and shaft orders ≤ 7 removed: order 9 is left
    let diff = order_tracking::io::npy::read_f64(dir.join("difference.npy")).unwrap();
    let rms = (diff.iter().map(|x| x * x).sum::<f64>() / diff.len() as f64).sqrt();
    assert!(
        (rms - 0.2 / 2f64.sqrt()).abs() < 0.005,
        "difference rms {rms}"
    );
    let csv = std::fs::read_to_string(dir.join("sa.csv")).unwrap();
    assert!(csv.starts_with("angle_rev,sa,residual,difference,envelope\n"));

    // on the output shaft (ratio 0.5) its order 7 is synchronous and comes out at 0.3
    let (ok, v) = gearlab(&[
        "analyze",
        "--rig",
        rig.to_str().unwrap(),
        file.to_str().unwrap(),
        "--shaft",
        "output",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(ok, "{v}");
    let f = &v["files"][0];
    assert!((f["speed_hz"].as_f64().unwrap() - 6.25).abs() < 1e-6);
    let top = f["top_orders"].as_array().unwrap();
    assert_eq!(top[0]["order"], 40);
    assert!(
        top.iter()
            .any(|t| t["order"] == 7 && (t["amplitude"].as_f64().unwrap() - 0.3).abs() < 0.003),
        "{f}"
    );
}

#[test]
fn doubled_pulse_is_reported_not_averaged() {
    let d = tmp("doubled");
    let rig = d.join("rig.toml");
    std::fs::write(&rig, RIG).unwrap();
    let file = write_file(&d, Some(10_100));
    let out = d.join("out");
    let (ok, v) = gearlab(&[
        "analyze",
        "--rig",
        rig.to_str().unwrap(),
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(ok, "{v}");
    let f = &v["files"][0];
    assert_eq!(f["averaged"], false);
    let p = f["pulse_problems"].as_array().unwrap();
    assert!(!p.is_empty());
    assert_eq!(p[0]["kind"], "extra");
    assert!(
        (p[0]["time_s"].as_f64().unwrap() - 10_100.0 / 5000.0).abs() < 1e-3,
        "{p:?}"
    );
    assert!(!out.join("synthetic").join("sa.npy").exists());
}

#[test]
fn bad_input_is_a_json_error_naming_the_file() {
    let d = tmp("bad");
    let rig = d.join("rig.toml");
    std::fs::write(&rig, RIG.replace("acc = 0", "acc = 5")).unwrap();
    let file = write_file(&d, None);
    let (ok, v) = gearlab(&[
        "analyze",
        "--rig",
        rig.to_str().unwrap(),
        file.to_str().unwrap(),
        "--out",
        d.join("o").to_str().unwrap(),
    ]);
    assert!(!ok);
    let e = v["error"].as_str().unwrap();
    assert!(
        e.contains("synthetic.txt") && e.contains("'acc'") && e.contains("column 5"),
        "{e}"
    );

    let empty = d.join("empty.csv");
    std::fs::write(&empty, "").unwrap();
    std::fs::write(&rig, RIG).unwrap();
    let (ok, v) = gearlab(&[
        "analyze",
        "--rig",
        rig.to_str().unwrap(),
        empty.to_str().unwrap(),
        "--out",
        d.join("o").to_str().unwrap(),
    ]);
    assert!(!ok);
    assert!(v["error"].as_str().unwrap().contains("empty.csv"), "{v}");

    // a text file needs a rig
    let (ok, v) = gearlab(&[
        "analyze",
        file.to_str().unwrap(),
        "--out",
        d.join("o").to_str().unwrap(),
    ]);
    assert!(!ok);
    assert!(v["error"].as_str().unwrap().contains("--rig"), "{v}");
}

#[test]
fn real_phm09_file_when_present() {
    let data = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../../shared/data/phm09/helical1_30hz_High_1.zip");
    if !data.exists() {
        eprintln!("skipped: {} not found", data.display());
        return;
    }
    let rig = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs/phm09-helical.toml");
    let d = tmp("phm09");
    let (ok, v) = gearlab(&[
        "analyze",
        "--rig",
        rig.to_str().unwrap(),
        data.to_str().unwrap(),
        "--shaft",
        "input",
        "--out",
        d.to_str().unwrap(),
    ]);
    assert!(ok, "{v}");
    let f = &v["files"][0];
    assert!((f["speed_hz"].as_f64().unwrap() - 29.9).abs() < 0.1, "{f}");
    assert_eq!(f["pulse_problems"].as_array().unwrap().len(), 0);
    let top: Vec<u64> = f["top_orders"]
        .as_array()
        .unwrap()
        .iter()
        .map(|t| t["order"].as_u64().unwrap())
        .collect();
    assert!(top[..3].contains(&16), "{top:?}");
}
