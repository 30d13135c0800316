//! Reader and rig hardening: inputs that aborted, were accepted silently or gave a misleading
//! message, each with the answer now expected (a typed error naming the file and the limit, a
//! warning, or the right reading). Every input is constructed here, so the expected answer is
//! known by construction.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // tests may unwrap

use std::io::Write;
use std::path::{Path, PathBuf};

use order_tracking::io::{self, ReadOptions, npy, read_measurement_with};
use order_tracking::resample::{ResampleOptions, ShaftAngle, resample};
use order_tracking::tacho::{Pulses, TachOptions, detect_pulses};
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
    let d = std::env::temp_dir().join(format!("ot-hard-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

/// `n` rows of "acc tach" text: a cosine and a 1-per-100-samples pulse.
fn rows(n: usize, eol: &str) -> String {
    let mut s = String::new();
    for i in 0..n {
        let tach = if i % 100 < 5 { 5.0 } else { 0.0 };
        s.push_str(&format!("{:.6} {tach}{eol}", (i as f64 * 0.3).cos()));
    }
    s
}

fn rig_err(extra_or_replace: (&str, &str)) -> String {
    let text = RIG.replace(extra_or_replace.0, extra_or_replace.1);
    Rig::from_toml_str(Path::new("r.toml"), &text)
        .unwrap_err()
        .to_string()
}

#[test]
fn a_zip_member_larger_than_the_cap_stops_at_the_cap_naming_file_and_limit() {
    let p = tmp("big.zip");
    let f = std::fs::File::create(&p).unwrap();
    let mut z = zip::ZipWriter::new(f);
    z.start_file(
        "big.txt",
        zip::write::SimpleFileOptions::default()
            .compression_method(zip::CompressionMethod::Deflated),
    )
    .unwrap();
    z.write_all(rows(20_000, "\n").as_bytes()).unwrap();
    z.finish().unwrap();
    let opts = ReadOptions {
        max_input_bytes: 50_000,
        ..ReadOptions::default()
    };
    let e = read_measurement_with(&p, &rig(), &opts).unwrap_err();
    let msg = e.to_string();
    assert!(matches!(e, Error::TooLarge { .. }), "{msg}");
    assert!(
        msg.contains("big.zip!big.txt")
            && msg.contains("50000")
            && msg.contains("GEARLAB_MAX_INPUT_BYTES"),
        "{msg}"
    );
    // under the cap it reads
    assert!(read_measurement(&p, &rig()).is_ok());
    // and the row cap
    let opts = ReadOptions {
        max_rows: 1000,
        ..ReadOptions::default()
    };
    let msg = read_measurement_with(&p, &rig(), &opts)
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("1000 rows") && msg.contains("GEARLAB_MAX_ROWS"),
        "{msg}"
    );
}

#[test]
fn a_wav_rate_that_disagrees_with_the_rig_is_an_error_unless_told_which_wins() {
    let p = tmp("8k.wav");
    let acc: Vec<f64> = (0..4000).map(|i| (i as f64 * 0.1).sin() * 0.5).collect();
    let tach: Vec<f64> = (0..4000)
        .map(|i| if i % 80 < 4 { 0.9 } else { 0.0 })
        .collect();
    io::write_wav(&p, 8000, &[&acc, &tach]).unwrap();
    let e = read_measurement(&p, &rig()).unwrap_err();
    let msg = e.to_string();
    assert!(matches!(e, Error::RateConflict { .. }), "{msg}");
    assert!(
        msg.contains("8000 Hz") && msg.contains("2000 Hz") && msg.contains("8k.wav"),
        "{msg}"
    );
    let mut r = rig();
    r.sample_rate_from = Some(order_tracking::rig::RateSource::File);
    assert_eq!(read_measurement(&p, &r).unwrap().fs_hz, 8000.0);
    let r = Rig::from_toml_str(
        Path::new("r.toml"),
        &format!("sample_rate_from = \"rig\"\n{RIG}"),
    )
    .unwrap();
    assert_eq!(read_measurement(&p, &r).unwrap().fs_hz, 2000.0);
}

#[test]
fn absurd_rig_numbers_are_refused_before_anything_is_allocated() {
    for (fs, shown) in [("1e300", "1e300"), ("1e-300", "1e-300")] {
        let msg = rig_err(("sample_rate_hz = 2000.0", &format!("sample_rate_hz = {fs}")));
        assert!(
            msg.contains("sample_rate_hz") && msg.contains(shown),
            "{msg}"
        );
    }
    let msg = rig_err((
        "gear_teeth = [12]",
        "gear_teeth = [12]\n[shafts.out]\nratio_to_tach = 1e12",
    ));
    assert!(
        msg.contains("shafts.out.ratio_to_tach") && msg.contains("1e12"),
        "{msg}"
    );
    let msg = rig_err(("pulses_per_rev = 1", "pulses_per_rev = 1000000000"));
    assert!(
        msg.contains("tach.pulses_per_rev") && msg.contains("100000"),
        "{msg}"
    );
    // hysteresis = 1e300: printed compactly, not as 301 digits
    let msg = rig_err(("shaft = \"in\"", "shaft = \"in\"\nhysteresis = 1e300"));
    assert!(msg.contains("1e300") && msg.len() < 200, "{msg}");
}

#[test]
fn huge_ratios_and_samples_per_rev_are_errors_not_aborts() {
    // 20 pulses at 10 rev/s of the tachometer shaft, a 2 kHz signal
    let x: Vec<f64> = (0..4000).map(|i| (i as f64 * 0.2).sin()).collect();
    let p = Pulses::new((0..20).map(|k| 0.05 + k as f64 * 0.1).collect(), 1).unwrap();
    // a shaft 1e12 times faster: 1.9e13 revolutions would be resampled
    let angle = ShaftAngle::from_pulses(&p, 1e12).unwrap();
    let e = resample(&x, 2000.0, &angle, &ResampleOptions::default()).unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.contains("samples_per_rev") && msg.contains("268435456"),
        "{msg}"
    );
    // 2^30 samples per revolution of 19 revolutions
    let angle = ShaftAngle::from_pulses(&p, 1.0).unwrap();
    let opts = ResampleOptions {
        samples_per_rev: Some(1 << 30),
        anti_alias: false,
    };
    let msg = resample(&x, 2000.0, &angle, &opts).unwrap_err().to_string();
    assert!(msg.contains("1073741824 × 19"), "{msg}");
    // an anti-alias band of 1e-4 Hz at 2 kHz would need ~1e8 taps
    let msg = order_tracking::resample::lowpass(&x, 2000.0, 1.0, 1.0001)
        .unwrap_err()
        .to_string();
    assert!(msg.contains("4194304 taps"), "{msg}");
}

#[test]
fn rig_warnings_for_questionable_but_legal_choices() {
    let text = RIG
        .replace("gear_teeth = [12]", "gear_teeth = [12, 12]\n[shafts.idle]\nratio_to_tach = 0.5\n[shafts.out]\nratio_to_tach = 0.7\ngear_teeth = [24]")
        .replace("sample_rate_hz = 2000.0", "sample_rate_hz = 2000.0\ndefault_channel = \"tach\"");
    let r = Rig::from_toml_str(Path::new("w.toml"), &text).unwrap();
    let w: Vec<String> = r.warnings().iter().map(|p| p.to_string()).collect();
    let has = |f: &str, m: &str| w.iter().any(|x| x.starts_with(f) && x.contains(m));
    assert!(
        has("shafts.in.gear_teeth", "two gears of 12 teeth"),
        "{w:?}"
    );
    assert!(has("shafts.idle.gear_teeth", "no gear"), "{w:?}");
    // 12 → 24 teeth means ratio 0.5, not 0.7
    assert!(has("shafts.out.ratio_to_tach", "not explained"), "{w:?}");
    assert!(has("default_channel", "tachometer"), "{w:?}");
    // the shipped PHM09 rig is consistent: no warning
    let phm =
        Rig::load(Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs/phm09-helical.toml"))
            .unwrap();
    assert!(phm.warnings().is_empty(), "{:?}", phm.warnings());
}

fn npy_with_header(dict: &str, data: &[u8]) -> Vec<u8> {
    let unpadded = 10 + dict.len() + 1;
    let pad = (64 - unpadded % 64) % 64;
    let mut out = b"\x93NUMPY\x01\x00".to_vec();
    out.extend_from_slice(&((dict.len() + pad + 1) as u16).to_le_bytes());
    out.extend_from_slice(dict.as_bytes());
    out.extend(std::iter::repeat_n(b' ', pad));
    out.push(b'\n');
    out.extend_from_slice(data);
    out
}

#[test]
fn malformed_npy_headers_and_trailing_bytes_are_refused() {
    let data: Vec<u8> = [1.0f64, 2.0].iter().flat_map(|v| v.to_le_bytes()).collect();
    let p = tmp("flase.npy");
    std::fs::write(
        &p,
        npy_with_header(
            "{'descr': '<f8', 'fortran_order': Flase, 'shape': (2,), }",
            &data,
        ),
    )
    .unwrap();
    let msg = npy::read_f64(&p).unwrap_err().to_string();
    assert!(msg.contains("flase.npy") && msg.contains("Flase"), "{msg}");
    let p = tmp("trailing.npy");
    let mut d = data.clone();
    d.extend_from_slice(b"junk");
    std::fs::write(
        &p,
        npy_with_header(
            "{'descr': '<f8', 'fortran_order': False, 'shape': (2,), }",
            &d,
        ),
    )
    .unwrap();
    let msg = npy::read_f64(&p).unwrap_err().to_string();
    assert!(
        msg.contains("trailing.npy") && msg.contains("4 trailing byte"),
        "{msg}"
    );
}

#[test]
fn a_channel_major_npy_is_read_as_channels_with_a_note() {
    // (2, 4000): row 0 the acc, row 1 the tach (as MATLAB or a DAQ would export)
    let n = 4000;
    let mut flat: Vec<f64> = (0..n).map(|i| (i as f64 * 0.3).cos()).collect();
    flat.extend((0..n).map(|i| if i % 100 < 5 { 5.0 } else { 0.0 }));
    let p = tmp("t.npy");
    npy::write_f64_2d(&p, 2, n, &flat).unwrap();
    let m = read_measurement(&p, &rig()).unwrap();
    assert_eq!(m.len(), n);
    assert_eq!(m.channel("tach").unwrap()[0], 5.0);
    assert!(
        m.notes.iter().any(|s| s.contains("2 rows × 4000 columns")),
        "{:?}",
        m.notes
    );
    let a = analyze(&m, &rig(), &AnalysisOptions::default()).unwrap();
    // pulses every 100 samples from sample 100 (the record starts high, so the first is not
    // armed): 39 pulses, 38 revolutions
    assert_eq!(a.revolutions, 38);
}

#[test]
fn decimal_commas_and_cr_only_line_ends_are_named_or_read() {
    let p = tmp("eu.csv");
    std::fs::write(&p, "0,5;0\n0,25;5\n").unwrap();
    let msg = read_measurement(&p, &rig()).unwrap_err().to_string();
    assert!(
        msg.contains("eu.csv:1:") && msg.contains("decimal commas"),
        "{msg}"
    );
    // classic Mac line ends: read as lines
    let p = tmp("mac.txt");
    std::fs::write(&p, rows(4000, "\r")).unwrap();
    let m = read_measurement(&p, &rig()).unwrap();
    assert_eq!(m.len(), 4000);
}

#[test]
fn a_tach_with_two_short_pulses_reports_them() {
    // 200 000 samples, two 3-sample pulses: fewer pulse samples than the 0.1 % level tail
    let mut x = vec![0.0; 200_000];
    for s in [50_000, 150_000] {
        x[s..s + 3].fill(5.0);
    }
    let t = detect_pulses(&x, 1000.0, &TachOptions::default()).unwrap();
    assert_eq!(t.len(), 2);
    assert!(
        (t[0] - 49.9995).abs() < 1e-3 && (t[1] - 149.9995).abs() < 1e-3,
        "{t:?}"
    );
    // one pulse: the count and the real range
    x[150_000..150_003].fill(0.0);
    let e = detect_pulses(&x, 1000.0, &TachOptions::default()).unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.contains("found 1 pulse") && msg.contains("range 0..5"),
        "{msg}"
    );
}

#[test]
fn directories_and_extensionless_files_get_a_clear_message() {
    let d = tmp("adir.txt");
    std::fs::create_dir_all(&d).unwrap();
    let msg = read_measurement(&d, &rig()).unwrap_err().to_string();
    assert!(msg.contains("is a directory"), "{msg}");
    let p = tmp("noext");
    std::fs::write(&p, "1 2\n").unwrap();
    let msg = read_measurement(&p, &rig()).unwrap_err().to_string();
    assert!(
        msg.contains("no file extension") && msg.contains("npy"),
        "{msg}"
    );
    assert!(!msg.contains("''"), "{msg}");
}

#[test]
fn binary_bytes_are_never_echoed_raw() {
    let p = tmp("bin.txt");
    let mut b = b"1 2\n3 4\n".to_vec();
    b.extend_from_slice(b"5 \x1b[31m\x00\x07\xff\n");
    std::fs::write(&p, &b).unwrap();
    let msg = read_measurement(&p, &rig()).unwrap_err().to_string();
    assert!(msg.contains("bin.txt:3:"), "{msg}");
    assert!(!msg.chars().any(|c| c.is_control()), "{msg:?}");
    // a binary header of an unknown format is escaped too
    let p = tmp("x.uff");
    std::fs::write(&p, b"\x1b]0;pwned\x07\n").unwrap();
    let msg = read_measurement(&p, &rig()).unwrap_err().to_string();
    assert!(!msg.chars().any(|c| c.is_control()), "{msg:?}");
}
