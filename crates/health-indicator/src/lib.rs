//! # health-indicator
//!
//! Condition indicators and health indicators computed from synchronous averages.
//!
//! This crate owns: the classic gear CIs ([`ci`]: RMS, kurtosis, skewness, crest factor,
//! peak-to-peak, FM0, FM4, M6A, M8A, NA4, NB4, energy ratio, sideband level), the named
//! [`Features`] of one SA ([`features`]), the [`HealthIndicator`] trait with the traditional HI
//! and the paper's sensitive segment-energy HI ([`hi`]), fitted [`Model`]s and their
//! calibration (leave-one-out by default), model sets over several gears and localisation
//! ([`models`]), and evaluation: splits, detection rates, ROC AUC ([`eval`]). Operating
//! conditions as data — manifests, speed groups, the reference a file is scored against —
//! are in [`condition`]; the file-level calibration from held-out files in [`calibrate`]; alarms
//! and the naming of the damaged gear in [`localise`](mod@localise). It knows nothing
//! about the physics model, and nothing about files: its input is a synchronous average
//! (`&[f64]`, one revolution, `2^k` samples), the gear's teeth and a bandwidth.
//!
//! ## Which detectors exist
//!
//! The set of fitted-model kinds is closed ([`HiKind`], so a saved model always reloads):
//! the traditional HI, the sensitive HI, and [`FeatureSetHi`], the RMS of the z-scores of any
//! named features. A detector of your own is a [`FeatureSetHi`] over your choice of features
//! (one name turns a classic condition indicator such as `diff.fm4` into a detector scored in
//! σ), or any type implementing [`HealthIndicator`] whose `kind()` returns
//! `HiKind::Features { names }` and whose `name()` is `"features"`, with its own `layout()`
//! grouping the z-scores. Campaigns name them with `detectors = ["diff.fm4", …]`.
//!
//! ```
//! use health_indicator::{FeatureParams, Features, GearRef, HealthIndicator, SensitiveHi};
//! # fn main() -> health_indicator::Result<()> {
//! let gear = GearRef::new("demo", "output", "z35", 35);
//! let records: Vec<Features> = (0..8)
//!     .map(|r| {
//!         let sa: Vec<f64> = (0..1024)
//!             .map(|i| ((i * (7 + r) * 7919) % 1013) as f64 / 1013.0 - 0.5)
//!             .collect();
//!         Features::compute(&sa, &gear, &[35], &FeatureParams::default())
//!     })
//!     .collect::<Result<_, _>>()?;
//! let model = SensitiveHi::default().fit(&records[..6])?;
//! let sigma = SensitiveHi::default().score(&model, &records[7])?;
//! assert!(sigma.is_finite());
//! # Ok(()) }
//! ```

pub mod calibrate;
pub mod ci;
pub mod condition;
pub mod diagnose;
pub mod error;
pub mod eval;
pub mod features;
pub mod hi;
pub mod localise;
pub mod models;
pub mod stats;

pub use calibrate::{FileCalibration, ReferenceData, fit_references};
pub use condition::{
    Condition, Expect, ManifestNeeds, ManifestRow, Role, parse_manifest, speed_groups,
};
pub use diagnose::{
    FileDiagnosis, FileIndicator, FileRecords, ShaftRecords, diagnose, diagnose_recording,
    file_threshold, fit_set, recording_threshold,
};
pub use error::{Error, ParamProblem, Result};
pub use eval::{EvalConfig, Evaluation, Split, StateSummary, auc, evaluate};
pub use features::{EnsembleBaseline, FeatureParams, Features, GearRef, Segment, segment_signal};
pub use hi::{
    Aggregation, Calibration, CalibrationMethod, FeatureSetHi, HealthIndicator, HiKind,
    MODEL_FORMAT_OLDEST, MODEL_FORMAT_VERSION, Model, OwnOrdersHi, SensitiveHi, ShaftOrdersHi,
    TraditionalHi, image_periods, indicator_for, own_harmonic,
};
pub use localise::{
    ALARM_SIGMA, COEXISTING_WEIGHT, ChannelLocalisation, FALSE_ALARM_RATE, Indicator, Kind,
    Localisation, RECORDING_COEXISTING_WEIGHT, RecordingLocalisation, alarm_threshold,
    evidence_ratio, evidence_ratio_with, localise, localise_at, localise_recording, localise_with,
    recording_alarm_statistic,
};
pub use models::{GearScore, ModelSet};

/// Version of this crate (recorded in run logs and fitted models).
pub const VERSION: &str = env!("CARGO_PKG_VERSION");
