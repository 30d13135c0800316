//! Inputs found by the fuzz targets in `fuzz/` (`cargo xtask fuzz`), kept as regression tests.
//! Each must give a typed error naming the file, never a panic or an abort.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::path::{Path, PathBuf};

use order_tracking::{Rig, read_measurement};

const RIG: &str = r#"
sample_rate_hz = 8000.0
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

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("ot-fuzzreg-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

/// A PCM WAV header (mono, 8-bit, 8 kHz) whose `data` chunk claims `claimed` bytes, followed
/// by only `actual` bytes of samples.
fn wav_claiming(claimed: u32, actual: usize) -> Vec<u8> {
    let mut b = Vec::new();
    b.extend_from_slice(b"RIFF");
    b.extend_from_slice(&36u32.wrapping_add(claimed).to_le_bytes());
    b.extend_from_slice(b"WAVEfmt ");
    b.extend_from_slice(&16u32.to_le_bytes());
    b.extend_from_slice(&1u16.to_le_bytes()); // PCM
    b.extend_from_slice(&1u16.to_le_bytes()); // mono
    b.extend_from_slice(&8000u32.to_le_bytes());
    b.extend_from_slice(&8000u32.to_le_bytes()); // byte rate
    b.extend_from_slice(&1u16.to_le_bytes()); // block align
    b.extend_from_slice(&8u16.to_le_bytes()); // bits
    b.extend_from_slice(b"data");
    b.extend_from_slice(&claimed.to_le_bytes());
    b.extend((0..actual).map(|i| (i % 251) as u8));
    b
}

/// fuzz target `file_readers`, artifact `oom-60c0c757…` (kept in
/// `fuzz/regressions/file_readers/`): a 1.2 kB WAV whose data chunk claims about 4 GB.
/// `io::read_wav` pre-allocates `Vec::with_capacity(reader.len() / channels)` from the header,
/// so a tiny file asks for tens of GB and the process aborts ("memory allocation … failed")
/// instead of returning `Error::Wav`. Fix: cap the capacity by what the file can hold
/// (its size / bytes per sample).
#[test]
fn wav_header_claiming_huge_data_is_a_typed_error() {
    let rig = Rig::from_toml_str(Path::new("rig.toml"), RIG).unwrap();
    let p = tmp("claims-4gb.wav");
    std::fs::write(&p, wav_claiming(0xFFFF_FFF0, 1000)).unwrap();
    let e = read_measurement(&p, &rig).unwrap_err();
    assert!(e.to_string().contains("claims-4gb.wav"), "{e}");

    // The fuzzer's own input (first byte = the target's format selector).
    let art = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../fuzz/regressions/file_readers/oom-60c0c7576ae21f6cb7633746b18d9181c3a40246");
    if let Ok(bytes) = std::fs::read(&art) {
        let p = tmp("fuzz-oom.wav");
        std::fs::write(&p, &bytes[1..]).unwrap();
        let r = read_measurement(&p, &rig);
        assert!(r.is_err(), "the fuzz input is not a valid recording");
    }
}

/// fuzz target `file_readers`, artifact `timeout-0a7e7836…` (kept in
/// `fuzz/regressions/file_readers/`): a 241-byte `.npy` whose `descr` opens about 200 nested
/// brackets; the header's literal parser backtracked for more than 10 s on it. Reference: the
/// `.npy` format (NumPy NEP 1) — a plain numeric array's header nests two levels (the dict and
/// the shape tuple), so the reader refuses deeper nesting before parsing and names it.
#[test]
fn deeply_nested_npy_header_is_refused_before_parsing() {
    let rig = Rig::from_toml_str(Path::new("rig.toml"), RIG).unwrap();
    let art = Path::new(env!("CARGO_MANIFEST_DIR")).join(
        "../../fuzz/regressions/file_readers/timeout-0a7e78365c38a3ffc64d47e85bd8cb33ca526904",
    );
    let bytes = std::fs::read(&art).expect("the fuzz artifact is part of the repository");
    let p = tmp("fuzz-nested.npy");
    std::fs::write(&p, &bytes[1..]).unwrap();
    let e = read_measurement(&p, &rig).unwrap_err().to_string();
    assert!(e.contains("fuzz-nested.npy") && e.contains("nested"), "{e}");

    // A constructed header of the same kind, with a valid shape: still refused by depth.
    let mut dict = String::from("{'descr': ");
    dict.push_str(&"[".repeat(60));
    dict.push_str("'<f8'");
    dict.push_str(&"]".repeat(60));
    dict.push_str(", 'fortran_order': False, 'shape': (2,), }");
    while (10 + dict.len() + 1) % 64 != 0 {
        dict.push(' ');
    }
    dict.push('\n');
    let mut npy = b"\x93NUMPY\x01\x00".to_vec();
    npy.extend_from_slice(&u16::try_from(dict.len()).unwrap().to_le_bytes());
    npy.extend_from_slice(dict.as_bytes());
    npy.extend_from_slice(&[0u8; 16]);
    let p = tmp("nested-60.npy");
    std::fs::write(&p, &npy).unwrap();
    let e = read_measurement(&p, &rig).unwrap_err().to_string();
    assert!(e.contains("nested 61 levels"), "{e}");
}

/// The same header claim, but small enough to allocate: still a typed error (truncated data).
#[test]
fn truncated_wav_is_a_typed_error() {
    let rig = Rig::from_toml_str(Path::new("rig.toml"), RIG).unwrap();
    let p = tmp("truncated.wav");
    std::fs::write(&p, wav_claiming(100_000, 1000)).unwrap();
    match read_measurement(&p, &rig) {
        Err(e) => assert!(e.to_string().contains("truncated.wav"), "{e}"),
        Ok(m) => panic!("truncated WAV accepted with {} samples", m.len()),
    }
}

/// fuzz target `tdms`, artifact `crash-0e5f15a6…` (kept in `fuzz/regressions/tdms/`): an
/// interleaved segment whose channels announce different value counts. `tdms::read_raw` walked
/// the rows with the first channel's count and indexed past the segment ("range end index 102
/// out of range for slice of length 100") before its equal-count check ran. Fix: check first.
#[test]
fn tdms_fuzz_crash_0e5f15a6_is_not_a_panic() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fuzz/regressions/tdms");
    for e in std::fs::read_dir(&dir).unwrap() {
        let b = std::fs::read(e.unwrap().path()).unwrap();
        let _ = order_tracking::io::tdms::parse(&b);
    }
}
