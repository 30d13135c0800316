//! Checks on the real PHM Society 2009 gearbox recordings (not in the repository; the data
//! folder is looked up beside the checkout). Skipped, with a printed reason, when absent.
//!
//! Reference values: docs/model.md, reference values (29.9 Hz measured for the nominal 30 Hz
//! input speed; input pinion 16 teeth, idler gears 48 and 24 teeth, 10 pulses per revolution).

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // tests may unwrap

use std::path::{Path, PathBuf};

use order_tracking::io::Measurement;
use order_tracking::tacho::PulseProblemKind;
use order_tracking::{AnalysisOptions, Error, Rig, analyze, read_measurement};

fn data_dir() -> Option<PathBuf> {
    let d = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data/phm09");
    if d.join("helical1_30hz_High_1.zip").exists() {
        Some(d)
    } else {
        eprintln!("skipped: PHM09 data not found at {}", d.display());
        None
    }
}

fn rig() -> Rig {
    Rig::load(Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs/phm09-helical.toml"))
        .unwrap()
}

fn opts(shaft: &str) -> AnalysisOptions {
    AnalysisOptions {
        shaft: Some(shaft.into()),
        ..AnalysisOptions::default()
    }
}

/// `amp[k]` over the median amplitude of orders 1..400 (the broadband background), and over the
/// largest of its neighbours `k±1`, `k±2`.
fn prominence(amp: &[f64], k: usize) -> (f64, f64) {
    let mut bg = amp[1..400].to_vec();
    bg.sort_by(f64::total_cmp);
    let med = bg[bg.len() / 2];
    let nbr = [amp[k - 2], amp[k - 1], amp[k + 1], amp[k + 2]]
        .into_iter()
        .fold(0.0, f64::max);
    (amp[k] / med, amp[k] / nbr)
}

/// The largest SA lines are not all mesh lines on these recordings: on both 30 Hz high-load
/// files, input-side channel, orders 12 and 6 are larger than order 16, which is third
/// (9.1e-4, 9.0e-4, 7.7e-4 V on `helical1_30hz_High_1`). Not a rig or processing error: the
/// tachometer's gap pattern repeats every 10 pulses (10 pulses per revolution), the mesh lines
/// fall on exact integer orders 16 and 8, and the idler SA's order 48 reads the input SA's
/// order 16. Orders 6 and 12 there coincide with a fixed-frequency line family (59.9 Hz and
/// its harmonics 119.7, 179.6, 359.2, 538.8 Hz: mains, 60 Hz nominal) that the 50 Hz
/// high-load files show at the same frequencies, where it falls on the non-integer orders 1.2,
/// 2.4, 3.6, 7.2, 10.8 and averages out; at 29.93 Hz the input shaft turns at half that
/// frequency (within the 0.25 Hz resolution of a 4 s record), so the family lands on even
/// orders and averaging cannot remove it. At low load (29.4 Hz) order 6 nearly vanishes
/// (6.5e-5 V in the plain spectrum) while order 12 stays, at 12.00 × the speed (353.2 Hz): a genuine shaft order of
/// unknown source (no gear, bearing — ER-10K orders 3.05, 4.95, 1.99, 0.38 — or tachometer
/// line of the README). So "peaks at order 16" is checked as: order 16 stands far above the
/// background and above its neighbours, on both 30 Hz recordings at high load; likewise orders
/// 24 and 48 on the idler shaft. The same physical component seen on two shafts (input order
/// 16 = idler order 48) must read the same amplitude.
#[test]
fn thirty_hz_file_speed_and_mesh_orders() {
    let Some(d) = data_dir() else { return };
    let rig = rig();
    for f in ["helical1_30hz_High_1.zip", "helical1_30hz_High_2.zip"] {
        let m = read_measurement(d.join(f), &rig).unwrap();
        assert_eq!(m.channels.len(), 3);
        assert!(m.len() > 260_000);

        let a = analyze(&m, &rig, &opts("input")).unwrap();
        let amp = a.overall.spectrum.amplitudes();
        let (bg16, nb16) = prominence(&amp, 16);
        eprintln!(
            "{f} input: {:.4} Hz ({:.4}..{:.4}), {} revs, {} samples/rev; order 16: {bg16:.1}x \
             background, {nb16:.2}x neighbours",
            a.speed_hz, a.speed_min_hz, a.speed_max_hz, a.revolutions, a.samples_per_rev
        );
        assert!(
            (a.speed_hz - 29.9).abs() < 0.1,
            "input speed {}",
            a.speed_hz
        );
        assert!(a.pulse_problems.is_empty());
        assert!(
            bg16 > 20.0 && nb16 > 2.0,
            "order 16 is no peak: {bg16} {nb16}"
        );

        let b = analyze(&m, &rig, &opts("idler")).unwrap();
        let bmp = b.overall.spectrum.amplitudes();
        let (bg24, nb24) = prominence(&bmp, 24);
        let (bg48, nb48) = prominence(&bmp, 48);
        eprintln!(
            "{f} idler: {:.4} Hz, {} revs; order 24: {bg24:.1}x / {nb24:.2}x, order 48: \
             {bg48:.1}x / {nb48:.2}x; input o16 {:.3e} vs idler o48 {:.3e}",
            b.speed_hz, b.revolutions, amp[16], bmp[48]
        );
        assert!((b.speed_hz - a.speed_hz / 3.0).abs() < 1e-9);
        assert!(
            bg24 > 4.0 && nb24 > 1.2,
            "order 24 is no peak: {bg24} {nb24}"
        );
        assert!(
            bg48 > 4.0 && nb48 > 1.2,
            "order 48 is no peak: {bg48} {nb48}"
        );
        assert!((bmp[48] / amp[16] - 1.0).abs() < 0.1);
    }
}

/// Each accelerometer sees the mesh nearest to it more strongly (README: channel 1 on the
/// input-shaft side, channel 2 on the output-shaft side; mesh 1 = input pinion / idler gear,
/// order 16; mesh 2 = idler pinion / output gear, order 8 of the input shaft): on the 30 Hz
/// high-load files the output-side channel's input-shaft SA peaks at order 8, order 16 is
/// stronger on the input side and order 8 on the output side. A check of the rig's channel
/// assignment and of the two meshes' orders.
#[test]
fn each_channel_sees_its_nearer_mesh() {
    let Some(d) = data_dir() else { return };
    let rig = rig();
    for f in ["helical1_30hz_High_1.zip", "helical1_30hz_High_2.zip"] {
        let m = read_measurement(d.join(f), &rig).unwrap();
        let amp = |channel: &str| {
            let o = AnalysisOptions {
                channel: Some(channel.into()),
                ..opts("input")
            };
            analyze(&m, &rig, &o).unwrap().overall.spectrum.amplitudes()
        };
        let (a_in, a_out) = (amp("input_side"), amp("output_side"));
        let top_out = (1..=400)
            .max_by(|&i, &j| a_out[i].total_cmp(&a_out[j]))
            .unwrap();
        eprintln!(
            "{f}: order 16 input/output side {:.2e}/{:.2e}, order 8 {:.2e}/{:.2e}, output-side \
             top order {top_out}",
            a_in[16], a_out[16], a_in[8], a_out[8]
        );
        assert_eq!(top_out, 8, "{f}: output-side SA peaks at order {top_out}");
        assert!(
            a_in[16] > 1.5 * a_out[16],
            "{f}: mesh 1 not nearer the input side"
        );
        assert!(
            a_out[8] > 1.5 * a_in[8],
            "{f}: mesh 2 not nearer the output side"
        );
    }
}

#[test]
fn clean_files_have_no_pulse_problems() {
    let Some(d) = data_dir() else { return };
    let rig = rig();
    let mut files: Vec<PathBuf> = std::fs::read_dir(&d)
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "zip"))
        .collect();
    files.sort();
    assert!(!files.is_empty());
    for f in files {
        let m = read_measurement(&f, &rig).unwrap();
        let p = order_tracking::pipeline::tach_pulses(&m, &rig).unwrap();
        let problems = p.problems();
        let nominal: f64 = if f.to_string_lossy().contains("50hz") {
            50.0
        } else {
            30.0
        };
        eprintln!(
            "{}: {:.3} Hz, {} pulses, {} problems",
            f.display(),
            p.mean_speed_hz(),
            p.times_s().len(),
            problems.len()
        );
        assert!(problems.is_empty(), "{}: {problems:?}", f.display());
        assert!((p.mean_speed_hz() / nominal - 1.0).abs() < 0.03);
    }
}

fn tach_mut(m: &mut Measurement) -> &mut Vec<f64> {
    &mut m
        .channels
        .iter_mut()
        .find(|c| c.name == "tach")
        .unwrap()
        .data
}

#[test]
fn deleted_and_doubled_pulses_are_reported_not_averaged() {
    let Some(d) = data_dir() else { return };
    let rig = rig();
    let clean = read_measurement(d.join("helical1_30hz_Low_1.zip"), &rig).unwrap();
    let fs = clean.fs_hz;
    let pulses = order_tracking::pipeline::tach_pulses(&clean, &rig).unwrap();
    let t = pulses.times_s().to_vec();
    let low = 0.05;

    // delete pulse 100: hold the tachometer low from half a gap before to half a gap after
    let mut m = clean.clone();
    let (a, b) = (0.5 * (t[99] + t[100]), 0.5 * (t[100] + t[101]));
    for v in &mut tach_mut(&mut m)[(a * fs) as usize..(b * fs) as usize] {
        *v = low;
    }
    let e = analyze(&m, &rig, &opts("input")).unwrap_err();
    let p = e.pulse_problems().expect("pulse problems");
    assert_eq!(p.len(), 1, "{p:?}");
    assert_eq!(p[0].kind, PulseProblemKind::Missing);
    assert!((p[0].time_s - t[99]).abs() < 1e-4);
    assert!(e.to_string().contains("helical1_30hz_Low_1.zip"), "{e}");
    assert!(matches!(e, Error::InFile { .. }));

    // double pulse 200: a second, short pulse in the low phase after it
    let mut m = clean.clone();
    let extra_t = t[200] + 0.7 * (t[201] - t[200]);
    let i0 = (extra_t * fs) as usize;
    for v in &mut tach_mut(&mut m)[i0..i0 + 10] {
        *v = 4.9;
    }
    let e = analyze(&m, &rig, &opts("idler")).unwrap_err();
    let p = e.pulse_problems().expect("pulse problems");
    assert!(
        p.iter()
            .any(|q| q.kind == PulseProblemKind::Extra && (q.time_s - extra_t).abs() < 1e-3),
        "{p:?}"
    );
}
