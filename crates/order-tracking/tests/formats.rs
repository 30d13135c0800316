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
