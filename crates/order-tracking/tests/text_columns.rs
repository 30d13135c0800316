//! Text tables as spreadsheets and DAQ software export them: a header row naming the columns,
//! empty fields between separators, trailing separators. Found by trying the tool off its
//! default path; every input is constructed here, so the expected reading is known.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // tests may unwrap

use std::path::{Path, PathBuf};

use order_tracking::io::text::{parse_table, parse_table_named};
use order_tracking::{Rig, read_measurement};

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("ot-text-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

/// A CSV whose second column is empty in every row (`1,,3`) was read as two columns: column 2
/// (the tachometer) became column 1, so a rig mapping `tach = 2` failed and `acc = 1` read the
/// tachometer as the vibration, silently. An empty field between separators is now an error
/// naming the line and the field; trailing separators (`1;2;3;`) are still read.
#[test]
fn an_empty_field_between_separators_is_an_error_not_a_column_shift() {
    for (text, line, field) in [
        ("1,,3\n4,,6\n", 1, 2),
        ("a,b,c\n1,2,3\n4,,6\n", 3, 2),
        (",2,3\n", 1, 1),
        ("1;;3\n", 1, 2),
        ("1, ,3\n", 1, 2),
    ] {
        let e = parse_table(Path::new("gap.csv"), text)
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with(&format!("gap.csv:{line}: field {field} is empty")),
            "{text:?}: {e}"
        );
    }
    // trailing separators, comma-and-space, whitespace columns: read as before
    let c = parse_table(Path::new("t.csv"), "1;2;3;\n4;5;6;\n").unwrap();
    assert_eq!(c, vec![vec![1.0, 4.0], vec![2.0, 5.0], vec![3.0, 6.0]]);
    let c = parse_table(Path::new("t.csv"), "1, 2, 3,,\n4, 5, 6\n").unwrap();
    assert_eq!(c, vec![vec![1.0, 4.0], vec![2.0, 5.0], vec![3.0, 6.0]]);
    let c = parse_table(Path::new("t.txt"), "  1   2  3\n4 5 6\n").unwrap();
    assert_eq!(c, vec![vec![1.0, 4.0], vec![2.0, 5.0], vec![3.0, 6.0]]);
}

/// A header row is kept as the columns' names (one name per column; spaces and units inside a
/// delimited name kept), so a rig's `[channel_names]` can name text columns as it names TDMS
/// or `.mat` channels. Before, the header was dropped and the reader said "the file has no
/// channel names" about a file whose first line names them.
#[test]
fn a_header_row_names_the_columns() {
    let (names, cols) =
        parse_table_named(Path::new("h.csv"), "acc in [g],tach [V]\n0.5,0\n-0.5,5\n").unwrap();
    assert_eq!(names, vec!["acc in [g]", "tach [V]"]);
    assert_eq!(cols, vec![vec![0.5, -0.5], vec![0.0, 5.0]]);
    let (names, _) = parse_table_named(Path::new("h.txt"), "# x\ntime acc\n0 1\n").unwrap();
    assert_eq!(names, vec!["time", "acc"]);
    // no header, or a header that does not give one name per column: no names
    for text in ["1,2\n3,4\n", "a b c\n1 2\n", "a,,c\n1,2,3\n"] {
        let (names, _) = parse_table_named(Path::new("n.csv"), text).unwrap();
        assert!(names.is_empty(), "{text:?}: {names:?}");
    }

    // through the rig: a CSV with a header read by [channel_names], swapped column order
    let fs = 2000.0;
    let n = 4000;
    let mut text = String::from("tach [V],acc [g]\n");
    for i in 0..n {
        let t = i as f64 / fs;
        let tach = if i % 100 < 5 { 5.0 } else { 0.0 };
        text.push_str(&format!(
            "{tach},{}\n",
            (2.0 * std::f64::consts::PI * 12.0 * 20.0 * t).cos()
        ));
    }
    let p = tmp("named.csv");
    std::fs::write(&p, &text).unwrap();
    let rig = Rig::from_toml_str(
        Path::new("named.toml"),
        r#"
sample_rate_hz = 2000.0
[channel_names]
acc = "acc [g]"
tach = "tach [V]"
[tach]
channel = "tach"
pulses_per_rev = 1
shaft = "in"
[shafts.in]
ratio_to_tach = 1.0
gear_teeth = [12]
"#,
    )
    .unwrap();
    let m = read_measurement(&p, &rig).unwrap();
    let acc = &m.channels.iter().find(|c| c.name == "acc").unwrap().data;
    let tach = &m.channels.iter().find(|c| c.name == "tach").unwrap().data;
    assert_eq!(acc[0], 1.0);
    assert_eq!(tach[0], 5.0);
    assert_eq!(tach[10], 0.0);
    // a name the header lacks lists the header's names
    let bad_text = "sample_rate_hz = 2000.0\n[channel_names]\nacc = \"acc\"\n\
                    tach = \"tach [V]\"\n[tach]\nchannel = \"tach\"\npulses_per_rev = 1\n\
                    shaft = \"in\"\n[shafts.in]\nratio_to_tach = 1.0\ngear_teeth = [12]\n";
    let bad = Rig::from_toml_str(Path::new("bad.toml"), bad_text).unwrap();
    let e = read_measurement(&p, &bad).unwrap_err().to_string();
    assert!(e.contains("acc [g]") && e.contains("tach [V]"), "{e}");
    // a file without a header says how text files name their columns
    let p2 = tmp("plain.csv");
    std::fs::write(&p2, "1,2\n3,4\n").unwrap();
    let e = read_measurement(&p2, &rig).unwrap_err().to_string();
    assert!(
        e.contains("no channel names") && e.contains("header line"),
        "{e}"
    );
}

/// A vibration channel that is constant (a disconnected sensor: every sample 0) was analysed
/// to an SA and spectrum of zeros with no word; the measurement's notes (printed as warnings
/// by `analyze`, `fit`, `score`) now say so. A constant tachometer is its own error; a live
/// channel gives no note.
#[test]
fn a_constant_vibration_channel_is_noted() {
    let mut text = String::new();
    for i in 0..4000 {
        let tach = if i % 100 < 5 { 5.0 } else { 0.0 };
        text.push_str(&format!("0 {} {tach}\n", (i as f64 * 0.3).sin()));
    }
    let p = tmp("dead.txt");
    std::fs::write(&p, &text).unwrap();
    let rig = Rig::from_toml_str(
        Path::new("r.toml"),
        "sample_rate_hz = 2000.0\n[channels]\ndead = 0\nlive = 1\ntach = 2\n[tach]\n\
         channel = \"tach\"\npulses_per_rev = 1\nshaft = \"in\"\n[shafts.in]\n\
         ratio_to_tach = 1.0\ngear_teeth = [12]\n",
    )
    .unwrap();
    let m = read_measurement(&p, &rig).unwrap();
    assert_eq!(m.notes.len(), 1, "{:?}", m.notes);
    assert!(
        m.notes[0].starts_with("channel 'dead' is constant (all 4000 samples are 0)"),
        "{:?}",
        m.notes
    );
}

/// A byte-order mark before the first row made its first field unparseable: a first data row
/// was taken for a header and dropped, and a header's first name became `\u{feff}time`, which
/// no rig name matches. The mark is skipped.
#[test]
fn a_byte_order_mark_is_skipped() {
    let c = parse_table(Path::new("bom.csv"), "\u{feff}0.1,0.2\n0.3,0.4\n").unwrap();
    assert_eq!(c, vec![vec![0.1, 0.3], vec![0.2, 0.4]]);
    let (names, _) =
        parse_table_named(Path::new("bomh.csv"), "\u{feff}time,acc\n0,1\n1,2\n").unwrap();
    assert_eq!(names, vec!["time", "acc"]);
}

/// A gearlab record's rig analysed the first channel by name by default: `axial` of a
/// simulated record (channels `axial`, `horizontal`, `vertical`), while campaigns and the
/// fixtures' rig use `vertical`, and `analyze`'s text did not say which channel it took. A
/// record with a `vertical` channel now defaults to it; one without keeps the first by name.
#[test]
fn a_record_defaults_to_its_vertical_channel() {
    use order_tracking::io::record::{self, Sidecar, SidecarTach};
    let dir = tmp("rec");
    let x: Vec<f64> = (0..2000).map(|i| (i as f64 * 0.01).sin()).collect();
    let pulses: Vec<f64> = (0..10).map(|k| k as f64 * 0.1).collect();
    let sidecar = |shafts: &[(&str, f64)]| Sidecar {
        format: String::new(),
        version: 0,
        fs_hz: 1000.0,
        channels: Default::default(),
        tach: Some(SidecarTach {
            channel: "tach".into(),
            shaft: "input".into(),
            pulses_per_rev: 1,
            pulse_times_file: None,
        }),
        shafts: shafts.iter().map(|(n, r)| (n.to_string(), *r)).collect(),
        gears: [("input".to_string(), vec![18])].into_iter().collect(),
        meta: serde_json::Value::Null,
    };
    let chans: [(&str, &[f64]); 3] = [("axial", &x), ("horizontal", &x), ("vertical", &x)];
    let p = record::write(
        &dir,
        "three",
        sidecar(&[("input", 1.0)]),
        &chans,
        Some(&pulses),
    )
    .unwrap();
    let rig = record::read(&p).unwrap().rig().unwrap();
    assert_eq!(rig.default_channel_name(), Some("vertical"));
    let chans: [(&str, &[f64]); 2] = [("b", &x), ("a", &x)];
    let p = record::write(
        &dir,
        "two",
        sidecar(&[("input", 1.0)]),
        &chans,
        Some(&pulses),
    )
    .unwrap();
    let rig = record::read(&p).unwrap().rig().unwrap();
    assert_eq!(rig.default_channel_name(), Some("a"));
}

/// Pulse times given directly (a gearlab record of under one revolution) that are too few
/// were reported as `(signal range NaN..NaN)`; the message now says the times were given.
#[test]
fn too_few_given_pulse_times_do_not_report_a_nan_range() {
    let e = order_tracking::tacho::Pulses::new(vec![0.1], 1)
        .unwrap_err()
        .to_string();
    assert!(!e.contains("NaN"), "{e}");
    assert!(
        e.contains("found 1 pulse(s), need at least 2 (pulse times given"),
        "{e}"
    );
}
