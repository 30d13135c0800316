//! Fitted models: JSON round trip, refusal of corrupt / foreign / wrong-gear models, bad input.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod common;

use common::*;
use health_indicator::{
    CalibrationMethod, Error, FeatureParams, Features, GearRef, HealthIndicator, Model, ModelSet,
    SensitiveHi, TraditionalHi,
};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

#[test]
fn model_round_trips_through_json_with_its_metadata() {
    let train = healthy_set(10, 10);
    let m = SensitiveHi::default().fit(&train).unwrap();
    let text = m.to_json().unwrap();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(v["gear"]["teeth"], 35);
    assert_eq!(v["gear"]["rig"], "synthetic");
    assert_eq!(v["gear"]["shaft"], "output");
    assert_eq!(v["crate_version"], health_indicator::VERSION);
    assert_eq!(v["hi"]["kind"], "sensitive");
    assert_eq!(v["calibration"]["method"], "leave_one_out");
    let back = Model::from_json(&text, None).unwrap();
    assert_eq!(back, m);
    let rec = &healthy_set(11, 1)[0];
    assert_eq!(back.sigma(rec).unwrap(), m.sigma(rec).unwrap());
}

#[test]
fn corrupt_and_foreign_models_are_refused() {
    let train = healthy_set(12, 6);
    let m = TraditionalHi.fit(&train).unwrap();
    let text = m.to_json().unwrap();
    // Not JSON at all / truncated.
    assert!(matches!(
        Model::from_json(&text[..text.len() / 2], Some("m.json")),
        Err(Error::CorruptModel {
            origin: Some(_),
            ..
        })
    ));
    // Another format version.
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v["format_version"] = 99.into();
    assert!(matches!(
        Model::from_json(&v.to_string(), None),
        Err(Error::ModelVersion {
            found: 99,
            expected: health_indicator::MODEL_FORMAT_VERSION
        })
    ));
    // Inconsistent content: a negative spread, a missing mean.
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v["std"][0] = (-1.0).into();
    assert!(matches!(
        Model::from_json(&v.to_string(), None),
        Err(Error::CorruptModel { .. })
    ));
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v["mean"].as_array_mut().unwrap().pop();
    assert!(matches!(
        Model::from_json(&v.to_string(), None),
        Err(Error::CorruptModel { .. })
    ));
    // An unknown field.
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v["surprise"] = 1.into();
    assert!(matches!(
        Model::from_json(&v.to_string(), None),
        Err(Error::CorruptModel { .. })
    ));
    // The same for sets.
    let set = ModelSet::fit(&[&TraditionalHi], &[train], CalibrationMethod::LeaveOneOut).unwrap();
    let st = set.to_json().unwrap();
    assert!(ModelSet::from_json(&st, None).is_ok());
    assert!(matches!(
        ModelSet::from_json("{\"format_version\": 1", None),
        Err(Error::CorruptModel { .. })
    ));
    let mut v: serde_json::Value = serde_json::from_str(&st).unwrap();
    v["format_version"] = 0.into();
    assert!(matches!(
        ModelSet::from_json(&v.to_string(), None),
        Err(Error::ModelVersion { found: 0, .. })
    ));
}

#[test]
fn scoring_another_gear_is_refused() {
    let train = healthy_set(13, 6);
    let m = SensitiveHi::default().fit(&train).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let sa = healthy_sa(&mut rng);
    let other = GearRef::new("synthetic", "output", "z35", 34);
    let f = Features::compute(&sa, &other, &[34], &FeatureParams::default()).unwrap();
    assert!(matches!(
        m.sigma(&f),
        Err(Error::WrongGear { expected, found }) if expected.teeth == 35 && found.teeth == 34
    ));
    // Same gear, other extraction parameters.
    let p = FeatureParams {
        sidebands_removed: 1,
        ..FeatureParams::default()
    };
    let f = Features::compute(&sa, &gear(), &[Z], &p).unwrap();
    assert!(matches!(m.sigma(&f), Err(Error::ParamsMismatch { .. })));
    // Through a set: same names, other teeth.
    let set = ModelSet::fit(
        &[&SensitiveHi::default()],
        &[train],
        CalibrationMethod::LeaveOneOut,
    )
    .unwrap();
    let g = GearRef::new("synthetic", "output", "z35", 36);
    let f = Features::compute(&sa, &g, &[36], &FeatureParams::default()).unwrap();
    assert!(matches!(set.score(&f), Err(Error::WrongGear { .. })));
    let g = GearRef::new("synthetic", "input", "z18", 18);
    let f = Features::compute(&sa, &g, &[18], &FeatureParams::default()).unwrap();
    assert!(matches!(set.score(&f), Err(Error::NoModel(_))));
}

#[test]
fn bad_training_sets_are_clear_errors() {
    let train = healthy_set(14, 6);
    let hi = SensitiveHi::default();
    // Fewer than 2 records (in-sample) / 3 (leave-one-out).
    assert!(matches!(
        hi.fit_with(&train[..1], CalibrationMethod::InSample),
        Err(Error::TooFewRecords { n: 1, min: 2, .. })
    ));
    assert!(matches!(
        hi.fit(&train[..2]),
        Err(Error::TooFewRecords { n: 2, min: 3, .. })
    ));
    assert!(matches!(
        hi.fit(&[]),
        Err(Error::TooFewRecords { n: 0, .. })
    ));
    // Zero variance: the same record three times.
    let same = vec![train[0].clone(), train[0].clone(), train[0].clone()];
    assert!(matches!(
        TraditionalHi.fit(&same),
        Err(Error::ZeroVariance { .. })
    ));
    // A NaN feature, in training and when scoring.
    let mut bad = train.clone();
    bad[3].values[2] = f64::NAN;
    match hi.fit(&bad) {
        Err(Error::NonFiniteFeature { record, .. }) => assert_eq!(record, 3),
        other => panic!("expected NonFiniteFeature, got {other:?}"),
    }
    let m = hi.fit(&train).unwrap();
    let mut rec = train[0].clone();
    let j = rec.names.iter().position(|n| n == "seg002.rms").unwrap();
    rec.values[j] = f64::INFINITY;
    assert!(matches!(
        m.sigma(&rec),
        Err(Error::NonFiniteFeature { feature, .. }) if feature == "seg002.rms"
    ));
    // Mixed gears in one training set.
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    let sa = healthy_sa(&mut rng);
    let other = Features::compute(
        &sa,
        &GearRef::new("synthetic", "output", "z35b", 35),
        &[Z],
        &FeatureParams::default(),
    )
    .unwrap();
    let mut mixed = train.clone();
    mixed.push(other);
    assert!(matches!(hi.fit(&mixed), Err(Error::WrongGear { .. })));
    // NaN in the signal itself.
    let mut sa = sa;
    sa[5] = f64::NAN;
    assert!(Features::compute(&sa, &gear(), &[Z], &FeatureParams::default()).is_err());
}

#[test]
fn invalid_parameters_report_every_problem() {
    let p = FeatureParams {
        sidebands_removed: 20,
        segment_width_orders: Some(80),
        ..FeatureParams::default()
    };
    let sa = vec![0.5; 1000];
    match Features::compute(&sa, &gear(), &[18], &p) {
        Err(Error::InvalidParams(list)) => {
            let fields: Vec<&str> = list.iter().map(|p| p.field).collect();
            // width 80 < 2·20 + 2 is false, but 80 > 2·35 − 1; n = 1000 is no power of two;
            // the shaft's teeth do not include the gear's.
            assert!(fields.contains(&"segment_width_orders"), "{fields:?}");
            assert!(fields.contains(&"sa"), "{fields:?}");
            assert!(fields.contains(&"shaft_teeth"), "{fields:?}");
        }
        other => panic!("expected InvalidParams, got {other:?}"),
    }
}

/// A version-1 model file (no condition, no file calibration) is still read and scores with its
/// block calibration; an unknown version names the versions this build reads.
#[test]
fn version_one_models_are_read_and_unknown_versions_named() {
    let train = healthy_set(21, 8);
    let m = SensitiveHi::default().fit(&train).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&m.to_json().unwrap()).unwrap();
    let obj = v.as_object_mut().unwrap();
    obj.remove("condition");
    obj.remove("file_calibration");
    obj.insert("format_version".into(), 1.into());
    let old = Model::from_json(&v.to_string(), Some("old.json")).unwrap();
    assert_eq!(old.format_version, 1);
    assert!(old.condition.is_none() && old.file_calibration.is_none());
    let rec = &healthy_set(22, 1)[0];
    assert_eq!(old.sigma(rec).unwrap(), m.sigma(rec).unwrap());
    // File σ of a version-1 model: the block σ of the median raw HI.
    let raw = old.raw(rec).unwrap();
    let block = (raw - old.calibration.mean) / old.calibration.std;
    assert!((old.file_sigma(&[raw]) - block).abs() < 1e-12);
    v["format_version"] = 3.into();
    let e = Model::from_json(&v.to_string(), None)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("version 3") && e.contains("1..=2") && e.contains("refit"),
        "{e}"
    );
}

/// `Layout::index_in`, the name alignment every fit and score goes through: each layout name is
/// found at its own place in the record (checked against the names themselves), and a record
/// that lacks one is refused naming it. Reference: the record's own name list.
#[test]
fn layout_index_in_finds_each_name_and_names_a_missing_one() {
    let f = features(&healthy_sa(&mut ChaCha8Rng::seed_from_u64(3)));
    let layout = SensitiveHi::default().layout(&f).unwrap();
    let index = layout.index_in(&f).unwrap();
    assert_eq!(index.len(), layout.names.len());
    for (k, &i) in index.iter().enumerate() {
        assert_eq!(f.names[i], layout.names[k]);
    }
    assert!(index.windows(2).all(|w| w[0] < w[1]));

    let gone = layout.names[layout.names.len() / 2].clone();
    let mut short = f.clone();
    let at = short.names.iter().position(|n| *n == gone).unwrap();
    short.names.remove(at);
    short.values.remove(at);
    match layout.index_in(&short) {
        Err(Error::FeatureMismatch { expected, .. }) => assert_eq!(expected, gone),
        other => panic!("expected FeatureMismatch for {gone}, got {other:?}"),
    }
}
