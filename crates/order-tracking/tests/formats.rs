//! The same PHM09 slice in every format gearlab reads gives the same samples and the same
//! synchronous average.
//!
//! Reference: the first 12 000 rows of `fixtures/phm09/helical1_30hz_High_1_clip.zip` (the
//! original PHM09 text rows), read by the text reader. The other files in `fixtures/formats/`
//! were written from those rows by the formats' own tools (numpy, scipy.io.savemat, nptdms,
//! pyuff; `fixtures/formats/make_formats.py`), so they are independent of gearlab's readers.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // tests may unwrap

use std::path::{Path, PathBuf};

use order_tracking::io::Measurement;
use order_tracking::{AnalysisOptions, Error, Rig, analyze, read_measurement};

const ROWS: usize = 12_000;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn fx(name: &str) -> PathBuf {
    root().join("fixtures/formats").join(name)
}

fn rig_text(extra: &str) -> Rig {
    let base = std::fs::read_to_string(root().join("configs/phm09-helical.toml")).unwrap();
    Rig::from_toml_str(Path::new("phm09-helical.toml"), &format!("{extra}\n{base}")).unwrap()
}

fn rig() -> Rig {
    rig_text("")
}

/// The reference: the text clip cut to the slice's rows.
fn reference(rig: &Rig) -> Measurement {
    let mut m = read_measurement(
        root().join("fixtures/phm09/helical1_30hz_High_1_clip.zip"),
        rig,
    )
    .unwrap();
    for c in &mut m.channels {
        c.data.truncate(ROWS);
    }
    m
}

fn same_samples(a: &Measurement, b: &Measurement, what: &str) {
    for name in ["input_side", "output_side", "tach"] {
        assert_eq!(
            a.channel(name).unwrap(),
            b.channel(name).unwrap(),
            "{what}: channel {name}"
        );
    }
    assert_eq!(a.fs_hz, b.fs_hz, "{what}: rate");
}

#[test]
fn every_format_gives_the_text_samples_and_sa() {
    let rig = rig();
    let r = reference(&rig);
    let opts = AnalysisOptions::default();
    let sa_ref = analyze(&r, &rig, &opts).unwrap().overall.sa;
    for f in [
        "phm09_slice.npy",
        "phm09_slice_f.npy",
        "phm09_slice_t.npy",
        "phm09_slice.mat",
        "phm09_slice_vars.mat",
        "phm09_slice.tdms",
        "phm09_slice.uff",
        "phm09_slice_b.uff",
    ] {
        let m = read_measurement(fx(f), &rig).unwrap_or_else(|e| panic!("{f}: {e}"));
        same_samples(&r, &m, f);
        let sa = analyze(&m, &rig, &opts).unwrap().overall.sa;
        assert_eq!(sa, sa_ref, "{f}: SA");
        // a (3, N) array is read channel-major, and says so
        let noted = m.notes.iter().any(|n| n.contains("channel-major"));
        assert_eq!(noted, f == "phm09_slice_t.npy", "{f}: notes {:?}", m.notes);
    }
}

#[test]
fn channels_can_be_named_by_the_files_own_names() {
    // the rig's column map replaced by the names the files carry
    let base = std::fs::read_to_string(root().join("configs/phm09-helical.toml")).unwrap();
    let start = base.find("[channels]").unwrap();
    let end = base.find("[tach]").unwrap();
    for (f, names) in [
        (
            "phm09_slice.tdms",
            ["phm09/input_side", "output_side", "tach"],
        ),
        ("phm09_slice.uff", ["input_side", "output_side", "tach"]),
        (
            "phm09_slice_vars.mat",
            ["input_side", "output_side", "tach"],
        ),
        ("phm09_slice.mat", ["data(:,1)", "data(:,2)", "data(:,3)"]),
    ] {
        let map = format!(
            "[channel_names]\ninput_side = \"{}\"\noutput_side = \"{}\"\ntach = \"{}\"\n",
            names[0], names[1], names[2]
        );
        let text = format!("{}{map}{}", &base[..start], &base[end..]);
        let rig = Rig::from_toml_str(Path::new("named.toml"), &text).unwrap();
        assert!(rig.channels.is_empty());
        let m = read_measurement(fx(f), &rig).unwrap_or_else(|e| panic!("{f}: {e}"));
        same_samples(&reference(&self::rig()), &m, f);
    }
    // a name the file does not have: the error lists what it has
    let text = format!(
        "{}[channel_names]\ninput_side = \"acc\"\ntach = \"tach\"\n{}",
        &base[..start],
        &base[end..]
    );
    let rig = Rig::from_toml_str(Path::new("named.toml"), &text).unwrap();
    let e = read_measurement(fx("phm09_slice.tdms"), &rig).unwrap_err();
    let msg = e.to_string();
    assert!(matches!(e, Error::UnknownFileChannel { .. }), "{msg}");
    assert!(
        msg.contains("'acc'") && msg.contains("phm09/output_side"),
        "{msg}"
    );
}

#[test]
fn a_file_rate_that_disagrees_with_the_rig_is_an_error_unless_told_which_wins() {
    // the UFF file says 1/1.5e-5 Hz (agrees with 66666.67 to 5e-8); a rig saying 50 kHz does not
    let rig = rig_text("").clone();
    let mut wrong = rig.clone();
    wrong.sample_rate_hz = Some(50_000.0);
    let e = read_measurement(fx("phm09_slice.uff"), &wrong).unwrap_err();
    assert!(matches!(e, Error::RateConflict { .. }), "{e}");
    let msg = e.to_string();
    assert!(
        msg.contains("66666.6") && msg.contains("50000") && msg.contains("sample_rate_from"),
        "{msg}"
    );
    wrong.sample_rate_from = Some(order_tracking::rig::RateSource::File);
    let m = read_measurement(fx("phm09_slice.uff"), &wrong).unwrap();
    assert!((m.fs_hz - 1.0 / 1.5e-5).abs() < 1e-6);
    wrong.sample_rate_from = Some(order_tracking::rig::RateSource::Rig);
    assert_eq!(
        read_measurement(fx("phm09_slice.uff"), &wrong)
            .unwrap()
            .fs_hz,
        50_000.0
    );
    // no rate in the rig: the file's
    let mut none = rig.clone();
    none.sample_rate_hz = None;
    let m = read_measurement(fx("phm09_slice.tdms"), &none).unwrap();
    assert!((m.fs_hz - 66666.67).abs() < 1e-6, "{}", m.fs_hz);
}

/// The small files in `fuzz/seeds/` (written by scipy, nptdms and pyuff) exercise the other
/// numeric types and the skipped kinds: they read as written.
#[test]
fn other_types_and_skipped_kinds_from_the_fuzz_seeds() {
    let seeds = root().join("fuzz/seeds");
    let x = |i: usize| (i as f64 * 0.3).sin();
    // a f64 column, b f32 column, i int16 column; c (char) and s (struct) skipped with notes
    let b = std::fs::read(seeds.join("mat/small_vars.mat")).unwrap();
    let (vars, notes) = order_tracking::io::mat::parse(&b, 1 << 20).unwrap();
    let t = order_tracking::io::mat::to_table(vars, notes).unwrap();
    assert_eq!(t.names, ["a", "b", "i"]);
    assert_eq!(t.columns[0][3], x(3));
    assert_eq!(t.columns[1][3], ((3.0f64 * 0.3).cos() as f32) as f64);
    assert_eq!(t.columns[2], (0..40).map(f64::from).collect::<Vec<_>>());
    assert!(
        t.notes
            .iter()
            .any(|n| n.contains("'c'") && n.contains("char")),
        "{:?}",
        t.notes
    );
    assert!(
        t.notes
            .iter()
            .any(|n| n.contains("'s'") && n.contains("struct")),
        "{:?}",
        t.notes
    );
    // compressed, with the rate variable
    let b = std::fs::read(seeds.join("mat/small_compressed.mat")).unwrap();
    let (vars, notes) = order_tracking::io::mat::parse(&b, 1 << 20).unwrap();
    let t = order_tracking::io::mat::to_table(vars, notes).unwrap();
    assert_eq!(t.fs_hz, Some(1000.0));
    assert_eq!(t.columns.len(), 3);
    // TDMS integer and float32 channels
    let b = std::fs::read(seeds.join("tdms/int_types.tdms")).unwrap();
    let c = order_tracking::io::tdms::parse(&b).unwrap();
    let names: Vec<&str> = c.iter().map(|c| c.0.as_str()).collect();
    assert_eq!(names, ["g/i16", "g/u32", "g/f32"]);
    for ch in &c {
        assert_eq!(ch.1, (0..10).map(f64::from).collect::<Vec<_>>(), "{}", ch.0);
    }
    // two segments of three channels
    let b = std::fs::read(seeds.join("tdms/two_segments.tdms")).unwrap();
    let c = order_tracking::io::tdms::parse(&b).unwrap();
    assert_eq!(c.len(), 3);
    assert_eq!(c[0].1.len(), 40);
    assert_eq!(c[0].1[25], x(25));
    // UFF ASCII (12 significant digits, %20.11e) and binary (exact) agree to 1e-11
    let a = order_tracking::io::uff::parse(&std::fs::read(seeds.join("uff/ascii.uff")).unwrap())
        .unwrap()
        .0;
    let bb = order_tracking::io::uff::parse(&std::fs::read(seeds.join("uff/binary.uff")).unwrap())
        .unwrap()
        .0;
    assert_eq!(a.len(), 2);
    assert_eq!(bb[0].data[7], x(7));
    for (fa, fb) in a.iter().zip(&bb) {
        assert_eq!(
            (fa.name.as_str(), fa.increment),
            (fb.name.as_str(), fb.increment)
        );
        for (u, v) in fa.data.iter().zip(&fb.data) {
            assert!((u - v).abs() <= 1e-11 * v.abs().max(1e-3), "{u} {v}");
        }
    }
}
