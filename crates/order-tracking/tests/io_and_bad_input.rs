//! File input through `read_measurement` and the pipeline's answers to bad input: every error
//! is typed and names the file and the problem; nothing panics.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // tests may unwrap

use std::f64::consts::PI;
use std::path::{Path, PathBuf};

use order_tracking::io::{self, npy, record};
use order_tracking::{AnalysisOptions, Error, Rig, analyze, read_measurement};

const RIG: &str = r#"
sample_rate_hz = 2000.0
[channels]
acc = 0
tach = 1
[tach]
channel = "tach"
pulses_per_rev = 1
shaft = "in"
[shafts.in]
ratio_to_tach = 1.0
gear_teeth = [12]
"#;

fn rig() -> Rig {
    Rig::from_toml_str(Path::new("test-rig.toml"), RIG).unwrap()
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("ot-io-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

/// `revs` revolutions at 10 rev/s, fs 2 kHz: acc = cos(2π·12φ), tach = a 1-per-rev pulse
/// (raised for 10 samples from φ = k + 0.05, i.e. sample 200k + 10).
fn columns(revs: f64) -> (Vec<f64>, Vec<f64>) {
    let fs = 2000.0;
    let n = (revs / 10.0 * fs) as usize;
    let acc = (0..n)
        .map(|i| (2.0 * PI * 12.0 * 10.0 * i as f64 / fs).cos())
        .collect();
    let tach = (0..n)
        .map(|i| {
            if i >= 10 && (i - 10) % 200 < 10 {
                5.0
            } else {
                0.0
            }
        })
        .collect();
    (acc, tach)
}

fn write_text(path: &Path, acc: &[f64], tach: &[f64]) {
    let mut s = String::from("acc tach\r\n");
    for (a, t) in acc.iter().zip(tach) {
        s.push_str(&format!("{a:.7e} {t:.7e}\r\n"));
    }
    std::fs::write(path, s).unwrap();
}

#[test]
fn text_csv_npy_wav_and_record_give_the_same_analysis() {
    let (acc, tach) = columns(20.5);
    let rig = rig();
    let txt = tmp("m.txt");
    write_text(&txt, &acc, &tach);
    let a_txt = analyze(
        &read_measurement(&txt, &rig).unwrap(),
        &rig,
        &AnalysisOptions::default(),
    )
    .unwrap();
    assert_eq!(a_txt.revolutions, 20); // pulses at φ = 0.05 … 20.05
    assert!((a_txt.speed_hz - 10.0).abs() < 1e-6);
    assert!((a_txt.overall.spectrum.amplitude(12) - 1.0).abs() < 1e-3);

    let csv = tmp("m.csv");
    let mut s = String::new();
    for (a, t) in acc.iter().zip(&tach) {
        s.push_str(&format!("{a},{t}\n"));
    }
    std::fs::write(&csv, s).unwrap();
    let a_csv = analyze(
        &read_measurement(&csv, &rig).unwrap(),
        &rig,
        &AnalysisOptions::default(),
    )
    .unwrap();
    assert_eq!(a_csv.revolutions, 20);

    // WAV: float samples, rate from the header (the rig's rate wins when both exist)
    let wav = tmp("m.wav");
    io::write_wav(&wav, 2000, &[&acc, &tach]).unwrap();
    let mut rig_norate = rig.clone();
    rig_norate.sample_rate_hz = None;
    let m = read_measurement(&wav, &rig_norate).unwrap();
    assert_eq!(m.fs_hz, 2000.0);
    let a_wav = analyze(&m, &rig_norate, &AnalysisOptions::default()).unwrap();
    assert!(
        (a_wav.overall.spectrum.amplitude(12) - a_txt.overall.spectrum.amplitude(12)).abs() < 1e-5
    );

    // a text file without a rate in the rig is a clear error
    let e = read_measurement(&txt, &rig_norate).unwrap_err();
    assert!(matches!(e, Error::MissingSampleRate { .. }), "{e}");
    assert!(e.to_string().contains("m.txt"));

    // record with pulse times given
    let pulses: Vec<f64> = (0..20).map(|k| (k as f64 + 0.05) / 10.0).collect();
    let sidecar = record::Sidecar {
        format: String::new(),
        version: 0,
        fs_hz: 2000.0,
        channels: Default::default(),
        tach: Some(record::SidecarTach {
            channel: "tach".into(),
            shaft: "in".into(),
            pulses_per_rev: 1,
            pulse_times_file: None,
        }),
        shafts: [("in".to_string(), 1.0)].into_iter().collect(),
        gears: [("in".to_string(), vec![12])].into_iter().collect(),
        meta: serde_json::json!({"seed": 1}),
    };
    let dir = tmp("rec");
    let side = record::write(
        &dir,
        "r1",
        sidecar,
        &[("acc", &acc), ("tach", &tach)],
        Some(&pulses),
    )
    .unwrap();
    let rec = record::read(&side).unwrap();
    assert_eq!(rec.sidecar.meta["seed"], 1);
    let rrig = rec.rig().unwrap();
    let m = read_measurement(&side, &rrig).unwrap();
    assert_eq!(m.pulse_times_s.as_deref(), Some(pulses.as_slice()));
    let a_rec = analyze(
        &m,
        &rrig,
        &AnalysisOptions {
            channel: Some("acc".into()),
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(a_rec.revolutions, 19);
    assert!((a_rec.speed_hz - 10.0).abs() < 1e-9);

    // npy 2-D written by NumPy 2.4 (independent writer): int32 (3, 2) → columns
    let fx = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures");
    assert_eq!(
        npy::read_columns(fx.join("np_2d.npy")).unwrap(),
        vec![vec![0.0, 2.0, 4.0], vec![1.0, 3.0, 5.0]]
    );
    assert_eq!(
        npy::read_f64(fx.join("np_f8.npy")).unwrap(),
        vec![0.0, 1.5, 3.0, 4.5, 6.0]
    );
    assert_eq!(
        npy::read_f64(fx.join("np_f4.npy")).unwrap(),
        vec![0.5, -2.0]
    );
}

#[test]
fn phm09_style_zip_is_read() {
    use std::io::Write;
    let (acc, tach) = columns(5.0);
    let mut body = String::new();
    for (a, t) in acc.iter().zip(&tach) {
        body.push_str(&format!("   {a:.7e}   {t:.7e}\r\n"));
    }
    let p = tmp("h.zip");
    let mut z = zip::ZipWriter::new(std::fs::File::create(&p).unwrap());
    z.start_file(
        "helical 1_test.txt",
        zip::write::SimpleFileOptions::default(),
    )
    .unwrap();
    z.write_all(body.as_bytes()).unwrap();
    z.finish().unwrap();
    let m = read_measurement(&p, &rig()).unwrap();
    assert_eq!(m.len(), acc.len());
    assert!((m.channel("acc").unwrap()[3] - acc[3]).abs() < 1e-7);
}

fn err_of(path: &Path, rig: &Rig) -> Error {
    match read_measurement(path, rig) {
        Err(e) => e,
        Ok(m) => analyze(&m, rig, &AnalysisOptions::default()).unwrap_err(),
    }
}

#[test]
fn bad_input_is_a_clear_typed_error_naming_file_and_problem() {
    let rig = rig();
    // empty
    let p = tmp("empty.txt");
    std::fs::write(&p, "").unwrap();
    let e = err_of(&p, &rig);
    assert!(matches!(e, Error::Empty { .. }), "{e}");
    assert!(e.to_string().contains("empty.txt"), "{e}");

    // fewer than 2 revolutions
    let (acc, tach) = columns(1.9);
    let p = tmp("short.txt");
    write_text(&p, &acc, &tach);
    let e = err_of(&p, &rig);
    assert!(
        matches!(
            e.root(),
            Error::TooFewRevolutions {
                revolutions: 0 | 1,
                min: 2
            }
        ),
        "{e}"
    );
    assert!(e.to_string().contains("short.txt"), "{e}");

    // a finite sample whose square overflows (1e300): refused up front, naming it
    let (mut acc, tach) = columns(5.0);
    acc[123] = -1e300;
    let p = tmp("huge.txt");
    write_text(&p, &acc, &tach);
    let e = err_of(&p, &rig);
    assert!(
        matches!(e.root(), Error::SampleTooLarge { index: 123, .. }),
        "{e}"
    );
    assert!(e.to_string().contains("huge.txt"), "{e}");

    // non-finite sample
    let (mut acc, tach) = columns(5.0);
    acc[77] = f64::NAN;
    let p = tmp("nan.txt");
    write_text(&p, &acc, &tach);
    let e = err_of(&p, &rig);
    assert!(
        matches!(e.root(), Error::NonFiniteChannel { index: 77, .. }),
        "{e}"
    );
    let msg = e.to_string();
    assert!(
        msg.contains("nan.txt") && msg.contains("'acc'") && msg.contains("77"),
        "{msg}"
    );

    // tachometer with no pulses
    let (acc, _) = columns(5.0);
    let flat = vec![0.1; acc.len()];
    let p = tmp("notach.txt");
    write_text(&p, &acc, &flat);
    let e = err_of(&p, &rig);
    assert!(matches!(e.root(), Error::NoPulses { found: 0, .. }), "{e}");
    assert!(e.to_string().contains("notach.txt"), "{e}");

    // rig naming a missing column
    let (acc, tach) = columns(5.0);
    let p = tmp("ok.txt");
    write_text(&p, &acc, &tach);
    let bad_rig =
        Rig::from_toml_str(Path::new("r.toml"), &RIG.replace("acc = 0", "acc = 4")).unwrap();
    let e = err_of(&p, &bad_rig);
    assert!(
        matches!(
            e,
            Error::MissingColumn {
                column: 4,
                columns: 2,
                ..
            }
        ),
        "{e}"
    );
    assert!(
        e.to_string().contains("ok.txt") && e.to_string().contains("'acc'"),
        "{e}"
    );

    // an unknown channel or shaft asked for
    let m = read_measurement(&p, &rig).unwrap();
    let e = analyze(
        &m,
        &rig,
        &AnalysisOptions {
            channel: Some("vert".into()),
            ..Default::default()
        },
    )
    .unwrap_err();
    assert!(
        matches!(e.root(), Error::UnknownChannel { .. }) && e.to_string().contains("ok.txt"),
        "{e}"
    );
    let e = analyze(
        &m,
        &rig,
        &AnalysisOptions {
            shaft: Some("idler".into()),
            ..Default::default()
        },
    )
    .unwrap_err();
    assert!(matches!(e.root(), Error::UnknownShaft { .. }), "{e}");

    // garbage in a text file: file and line
    let p = tmp("garbage.txt");
    std::fs::write(&p, "1 2\n3 4\n5 oops\n").unwrap();
    let e = err_of(&p, &rig);
    assert_eq!(
        e.to_string(),
        format!("{}:3: 'oops' is not a number", p.display())
    );

    // unsupported type, missing file
    let p = tmp("x.h5");
    std::fs::write(&p, "x").unwrap();
    let e = err_of(&p, &rig);
    assert!(matches!(e, Error::UnsupportedFormat { .. }), "{e}");
    let e = err_of(Path::new("/nonexistent/a.txt"), &rig);
    assert!(
        matches!(e, Error::Io { .. }) && e.to_string().contains("/nonexistent/a.txt"),
        "{e}"
    );
}
