//! Property tests of the signal path (order-tracking → health-indicator), through the public
//! library APIs the `gearlab` binary uses: any finite signal of sufficient length gives finite
//! results (synchronous average, residual, difference, envelope, spectrum, every feature, both
//! HIs) or a typed error — never a panic, never a silent NaN or infinity.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::path::{Path, PathBuf};

use health_indicator::{
    FeatureParams, Features, GearRef, HealthIndicator, SensitiveHi, TraditionalHi,
};
use order_tracking::io::{Channel, Measurement};
use order_tracking::{AnalysisOptions, Rig, analyze};
use proptest::prelude::*;

/// A 1-pulse-per-rev tachometer on the input shaft carrying a 12-tooth gear, sampled at 2 kHz.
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

const FS: f64 = 2000.0;
/// Samples per revolution at 10 rev/s.
const PER_REV: usize = 200;

fn rig() -> Rig {
    Rig::from_toml_str(Path::new("prop-rig.toml"), RIG).unwrap()
}

/// A clean tachometer: 10 samples high at the start of every revolution.
fn tach(n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| {
            if i >= 10 && (i - 10) % PER_REV < 10 {
                5.0
            } else {
                0.0
            }
        })
        .collect()
}

fn measurement(acc: Vec<f64>, tach: Vec<f64>) -> Measurement {
    Measurement {
        source: PathBuf::from("prop.txt"),
        fs_hz: FS,
        channels: vec![
            Channel {
                name: "acc".into(),
                data: acc,
            },
            Channel {
                name: "tach".into(),
                data: tach,
            },
        ],
        pulse_times_s: None,
        notes: Vec::new(),
    }
}

fn all_finite(x: &[f64]) -> bool {
    x.iter().all(|v| v.is_finite())
}

/// Finite samples spanning tiny to huge magnitudes, plus exact zeros and constants.
fn sample() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => -1.0f64..1.0,
        1 => -1e6f64..1e6,
        1 => (-1.0f64..1.0).prop_map(|x| x * 1e150),
        1 => (-1.0f64..1.0).prop_map(|x| x * 1e-150),
        1 => Just(0.0),
    ]
}

/// Runs the path on one measurement; returns a description of any non-finite output.
/// Errors are fine (they are typed by construction); panics fail the property.
fn check_path(m: &Measurement, rig: &Rig) -> Result<(), String> {
    let Ok(a) = analyze(m, rig, &AnalysisOptions::default()) else {
        return Ok(());
    };
    let b = &a.overall;
    for (name, x) in [
        ("sa", &b.sa),
        ("residual", &b.residual),
        ("difference", &b.difference),
        ("envelope", &b.envelope),
    ] {
        if !all_finite(x) {
            return Err(format!("{name} has non-finite samples"));
        }
    }
    if !all_finite(&b.spectrum.amplitudes()) {
        return Err("spectrum has non-finite amplitudes".into());
    }
    if !a.speed_hz.is_finite() {
        return Err(format!("speed {}", a.speed_hz));
    }
    let gear = GearRef::new("prop", "in", "z12", 12);
    let Ok(f) = Features::compute(&b.sa, &gear, &[12], &FeatureParams::default()) else {
        return Ok(());
    };
    for (n, v) in f.names.iter().zip(&f.values) {
        if !v.is_finite() {
            return Err(format!("feature {n} = {v}"));
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    /// Any finite vibration signal of at least 3 revolutions with a clean tachometer.
    #[test]
    fn finite_vibration_gives_finite_results_or_typed_error(
        acc in prop::collection::vec(sample(), 3 * PER_REV..8 * PER_REV)
    ) {
        let n = acc.len();
        let m = measurement(acc, tach(n));
        if let Err(e) = check_path(&m, &rig()) {
            prop_assert!(false, "{e}");
        }
    }

    /// Any finite tachometer signal too (dropouts, glitches, noise, constants).
    #[test]
    fn finite_tachometer_gives_finite_results_or_typed_error(
        t in prop::collection::vec(sample(), 3 * PER_REV..6 * PER_REV),
        tone in 0.0f64..1.0,
    ) {
        let n = t.len();
        let acc: Vec<f64> = (0..n).map(|i| (0.3 * i as f64 + tone).sin()).collect();
        let m = measurement(acc, t);
        if let Err(e) = check_path(&m, &rig()) {
            prop_assert!(false, "{e}");
        }
    }

    /// A clean tachometer with random dropouts and extra pulses: typed error or finite output.
    #[test]
    fn tachometer_dropouts_and_glitches(
        revs in 4usize..10,
        drop in prop::collection::vec(any::<bool>(), 10),
        glitch in prop::collection::vec(0usize..2000, 0..4),
    ) {
        let n = revs * PER_REV;
        let mut t = tach(n);
        for (r, d) in drop.iter().enumerate() {
            if *d && r % 3 == 1 {
                for v in t.iter_mut().skip(r * PER_REV).take(PER_REV) {
                    *v = 0.0;
                }
            }
        }
        for g in glitch {
            if g + 2 < n {
                t[g] = 5.0;
                t[g + 1] = 5.0;
            }
        }
        let acc: Vec<f64> = (0..n).map(|i| (0.7 * i as f64).cos()).collect();
        let m = measurement(acc, t);
        if let Err(e) = check_path(&m, &rig()) {
            prop_assert!(false, "{e}");
        }
    }

    /// Features of any finite SA (power-of-two length), and both HIs fitted on a few of them:
    /// finite or a typed error.
    #[test]
    fn finite_sa_gives_finite_features_and_his_or_typed_error(
        sas in prop::collection::vec(prop::collection::vec(sample(), 256), 4..7)
    ) {
        let gear = GearRef::new("prop", "in", "z12", 12);
        let feats: Vec<Features> = sas
            .iter()
            .filter_map(|sa| Features::compute(sa, &gear, &[12], &FeatureParams::default()).ok())
            .collect();
        for f in &feats {
            for (n, v) in f.names.iter().zip(&f.values) {
                prop_assert!(v.is_finite(), "feature {n} = {v}");
            }
        }
        if feats.len() >= 3 {
            let (train, test) = feats.split_at(feats.len() - 1);
            if let Ok(model) = SensitiveHi::default().fit(train)
                && let Ok(s) = SensitiveHi::default().score(&model, &test[0])
            {
                prop_assert!(s.is_finite(), "sensitive HI {s}");
            }
            if let Ok(model) = TraditionalHi.fit(train)
                && let Ok(s) = TraditionalHi.score(&model, &test[0])
            {
                prop_assert!(s.is_finite(), "traditional HI {s}");
            }
        }
    }
}

/// Too short signals (none, one sample, under two revolutions) are typed errors.
#[test]
fn zero_one_and_short_signals_are_typed_errors() {
    let rig = rig();
    for n in [0usize, 1, 2, PER_REV + 20] {
        let m = measurement(vec![0.1; n], tach(n));
        let r = analyze(&m, &rig, &AnalysisOptions::default());
        assert!(r.is_err(), "{n} samples: expected an error");
        let e = r.err().map(|e| e.to_string()).unwrap_or_default();
        assert!(
            e.contains("prop.txt"),
            "{n} samples: error must name the file: {e}"
        );
    }
    let gear = GearRef::new("prop", "in", "z12", 12);
    for n in [0usize, 1] {
        assert!(Features::compute(&vec![0.5; n], &gear, &[12], &FeatureParams::default()).is_err());
    }
}

/// Non-finite samples are an error naming the channel and the sample, not a NaN feature.
#[test]
fn nan_and_inf_samples_are_named() {
    let rig = rig();
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let n = 5 * PER_REV;
        let mut acc: Vec<f64> = (0..n).map(|i| (0.3 * i as f64).sin()).collect();
        acc[321] = bad;
        let e = analyze(
            &measurement(acc, tach(n)),
            &rig,
            &AnalysisOptions::default(),
        )
        .err()
        .map(|e| e.to_string())
        .unwrap_or_default();
        assert!(e.contains("acc") && e.contains("321"), "{bad}: {e}");
    }
}

/// The path is reachable: a clean tone with a clean tachometer gives an analysis and finite
/// features (so the properties above are not vacuous).
#[test]
fn clean_signal_passes_the_whole_path() {
    let n = 6 * PER_REV;
    let acc: Vec<f64> = (0..n)
        .map(|i| (2.0 * std::f64::consts::PI * 12.0 * i as f64 / PER_REV as f64).sin())
        .collect();
    let m = measurement(acc, tach(n));
    let a = analyze(&m, &rig(), &AnalysisOptions::default()).unwrap();
    assert_eq!(a.revolutions, 5);
    let gear = GearRef::new("prop", "in", "z12", 12);
    let f = Features::compute(&a.overall.sa, &gear, &[12], &FeatureParams::default()).unwrap();
    assert!(f.values.iter().all(|v| v.is_finite()));
    assert!(check_path(&m, &rig()).is_ok());
}

/// Huge but finite samples (1e150: their fourth powers overflow) give finite features or a
/// typed error, not an infinite kurtosis.
#[test]
fn huge_samples_give_finite_features_or_typed_error() {
    let n = 6 * PER_REV;
    let acc: Vec<f64> = (0..n).map(|i| 1e150 * (0.37 * i as f64).sin()).collect();
    let m = measurement(acc, tach(n));
    match analyze(&m, &rig(), &AnalysisOptions::default()) {
        Err(e) => eprintln!("analyze: typed error: {e}"),
        Ok(a) => {
            let gear = GearRef::new("prop", "in", "z12", 12);
            match Features::compute(&a.overall.sa, &gear, &[12], &FeatureParams::default()) {
                Err(e) => eprintln!("features: typed error: {e}"),
                Ok(f) => {
                    for (n, v) in f.names.iter().zip(&f.values) {
                        assert!(v.is_finite(), "feature {n} = {v}");
                    }
                    eprintln!("features finite: {} values", f.values.len());
                }
            }
        }
    }
}
