//! Health indicators: the [`HealthIndicator`] trait, the traditional HI and the paper's
//! sensitive segment-energy HI, their fitted [`Model`] and its calibration.
//!
//! Both HIs follow the same construction (the paper's eq. (2) and (3)): the selected features
//! of a record are z-scored with the mean and standard deviation of the healthy training set,
//! `ẑ_j = (x_j − μ_j) / σ_j`; groups of z-scores may be aggregated into one feature; the HI is
//! the RMS of the resulting features, `HI = √((1/F) Σ_f ẑ_f²)`. The HI is finally reported
//! standardised by the calibration HIs of the training set, in σ: `(HI − μ_HI) / σ_HI`.

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::features::{FeatureParams, Features, GearRef};

/// Format version of a fitted model file; bumped on incompatible changes. Version 2 added the
/// operating condition of each model ([`crate::condition::Condition`]) and the file-level
/// calibration ([`crate::calibrate::FileCalibration`]); version-1 files are still read (they
/// have neither, and score as one reference for every file).
pub const MODEL_FORMAT_VERSION: u64 = 2;

/// Oldest model format version this build reads.
pub const MODEL_FORMAT_OLDEST: u64 = 1;

/// How the standardised spectral energies of one segment are aggregated into one feature.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Aggregation {
    /// `√((1/K) Σ ẑ_k²)` (the default).
    #[default]
    Rms,
    /// `(1/K) Σ ẑ_k`.
    Mean,
    /// `max_k |ẑ_k|`.
    MaxAbs,
}

impl Aggregation {
    fn apply(self, z: &[f64]) -> f64 {
        if z.is_empty() {
            return 0.0;
        }
        let k = z.len() as f64;
        match self {
            Self::Rms => (z.iter().map(|v| v * v).sum::<f64>() / k).sqrt(),
            Self::Mean => z.iter().sum::<f64>() / k,
            Self::MaxAbs => z.iter().fold(0.0_f64, |a, v| a.max(v.abs())),
        }
    }
}

/// Which HI a model implements.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum HiKind {
    /// RMS of the z-scores of RMS(diff), kurtosis(diff), RMS(env), skewness(env).
    Traditional,
    /// The paper's sensitive segment-energy HI.
    Sensitive {
        /// Aggregation of each segment's standardised spectral energies.
        aggregation: Aggregation,
    },
    /// The sensitive HI on the segments of the gear's own gearmesh harmonics only (those that
    /// are no harmonic of another gear on the shaft), see [`OwnOrdersHi`].
    Own {
        /// Aggregation of each segment's standardised spectral energies.
        aggregation: Aggregation,
        /// Orders that are multiples of one of these are images of other shafts and dropped
        /// (empty: nothing dropped).
        #[serde(default)]
        image_periods: Vec<u32>,
        /// Keep the image orders instead (the complement within the own segments: where
        /// another shaft's synchronous content lands).
        #[serde(default)]
        images: bool,
    },
    /// RMS of the z-scored low shaft orders of the SA, see [`ShaftOrdersHi`].
    ShaftOrders,
    /// RMS of the z-scores of named features ([`FeatureSetHi`]); one name makes a classic
    /// condition indicator (FM4, NA4, kurtosis, …) a detector of its own.
    Features {
        /// Feature names (canonical names of [`crate::Features`], e.g. `diff.fm4`).
        names: Vec<String>,
    },
}

impl HiKind {
    /// Short name (`traditional`, `sensitive`).
    pub fn name(&self) -> &'static str {
        match self {
            Self::Traditional => "traditional",
            Self::Sensitive { .. } => "sensitive",
            Self::Own { images: false, .. } => "own",
            Self::Own { images: true, .. } => "images",
            Self::ShaftOrders => "shaft_orders",
            Self::Features { .. } => "features",
        }
    }
}

/// One feature of the HI before the final RMS: a single z-score, or an aggregate of several.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Group {
    /// First selected feature of the group.
    pub start: usize,
    /// Number of selected features in the group (1: a single z-score).
    pub len: usize,
    /// Aggregation when `len > 1` (ignored for a single z-score).
    pub aggregation: Option<Aggregation>,
}

/// The features an HI uses, and how their z-scores are grouped.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Layout {
    /// Selected feature names, in the records' canonical order.
    pub names: Vec<String>,
    /// Groups over `names`; the HI is the RMS over groups.
    pub groups: Vec<Group>,
}

impl Layout {
    /// Where each of the layout's features sits in `f` (indices into `f.names` and
    /// `f.values`, in layout order). Both lists are in canonical order, so one forward scan
    /// finds each name; a name `f` lacks is [`Error::FeatureMismatch`], naming it and what
    /// stood in its place.
    pub fn index_in(&self, f: &Features) -> Result<Vec<usize>> {
        let mut index = Vec::with_capacity(self.names.len());
        let mut cursor = 0;
        for want in &self.names {
            match f.names[cursor..].iter().position(|n| n == want) {
                Some(p) => {
                    cursor += p;
                    index.push(cursor);
                    cursor += 1;
                }
                None => {
                    return Err(Error::FeatureMismatch {
                        expected: want.clone(),
                        found: f
                            .names
                            .get(cursor)
                            .cloned()
                            .unwrap_or_else(|| "<missing>".into()),
                    });
                }
            }
        }
        Ok(index)
    }
}

/// How the σ of the calibration HIs was obtained.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CalibrationMethod {
    /// Each training record is scored by a model fitted without it (the default: its spread is
    /// that of a new healthy record).
    #[default]
    LeaveOneOut,
    /// Training records scored by the model fitted on all of them. An RMS of many z-scores has
    /// a tiny in-sample spread, so σ is too small and new healthy records look faulty.
    InSample,
    /// Each group (recording) of training records scored by a model fitted without that group:
    /// blocks of one file are correlated, so this also captures file-to-file variation. Needs
    /// group labels ([`HealthIndicator::fit_grouped`]) and at least 2 groups.
    LeaveOneGroupOut,
}

impl CalibrationMethod {
    /// Short name (`leave_one_out`, `in_sample`).
    pub fn name(self) -> &'static str {
        match self {
            Self::LeaveOneOut => "leave_one_out",
            Self::InSample => "in_sample",
            Self::LeaveOneGroupOut => "leave_one_group_out",
        }
    }
}

/// Mean and spread of the healthy HI, used to express an HI in σ.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Calibration {
    /// How the calibration HIs were computed.
    pub method: CalibrationMethod,
    /// Mean of the calibration HIs.
    pub mean: f64,
    /// Sample standard deviation of the calibration HIs.
    pub std: f64,
    /// Number of calibration HIs.
    pub n: usize,
}

/// A fitted health indicator for one gear.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Model {
    /// [`MODEL_FORMAT_VERSION`] of the writer.
    pub format_version: u64,
    /// Version of the health-indicator crate that fitted it.
    pub crate_version: String,
    /// Which HI.
    pub hi: HiKind,
    /// The gear it was fitted for.
    pub gear: GearRef,
    /// Teeth of every gear on the shaft.
    pub shaft_teeth: Vec<u32>,
    /// The resolved feature parameters of the training records.
    pub params: FeatureParams,
    /// Features used and their grouping.
    pub layout: Layout,
    /// Training mean of each selected feature.
    pub mean: Vec<f64>,
    /// Training sample standard deviation of each selected feature.
    pub std: Vec<f64>,
    /// Number of training records.
    pub n_train: usize,
    /// Calibration of the HI (σ units).
    pub calibration: Calibration,
    /// The operating condition (label and speed) of the healthy reference (absent in version-1
    /// models: one reference for every file).
    #[serde(default)]
    pub condition: Option<crate::condition::Condition>,
    /// Calibration of the per-file HI (median over a file's blocks) from held-out files or
    /// parts of files (absent in version-1 models).
    #[serde(default)]
    pub file_calibration: Option<crate::calibrate::FileCalibration>,
}

/// Standardisation statistics of the selected features over a training set.
fn standardiser(
    layout: &Layout,
    rows: &[Vec<f64>],
    skip: &dyn Fn(usize) -> bool,
) -> Result<(Vec<f64>, Vec<f64>)> {
    let n = (0..rows.len()).filter(|&r| !skip(r)).count();
    if n < 2 {
        return Err(Error::TooFewRecords {
            what: "standardisation",
            n,
            min: 2,
        });
    }
    let k = layout.names.len();
    let mut mean = vec![0.0; k];
    for (r, row) in rows.iter().enumerate() {
        if skip(r) {
            continue;
        }
        for (m, v) in mean.iter_mut().zip(row) {
            *m += v;
        }
    }
    mean.iter_mut().for_each(|m| *m /= n as f64);
    let mut var = vec![0.0; k];
    for (r, row) in rows.iter().enumerate() {
        if skip(r) {
            continue;
        }
        for ((s, v), m) in var.iter_mut().zip(row).zip(&mean) {
            *s += (v - m) * (v - m);
        }
    }
    let mut std = Vec::with_capacity(k);
    for (j, s) in var.iter().enumerate() {
        let sd = (s / (n as f64 - 1.0)).sqrt();
        // A spread below 1e-12 of the mean's magnitude is numerical noise around a constant.
        if sd.is_nan() || sd <= 1e-12 * mean[j].abs().max(f64::MIN_POSITIVE) {
            return Err(Error::ZeroVariance {
                feature: layout.names[j].clone(),
                value: mean[j],
            });
        }
        std.push(sd);
    }
    Ok((mean, std))
}

fn raw_hi(layout: &Layout, mean: &[f64], std: &[f64], row: &[f64], z: &mut Vec<f64>) -> f64 {
    z.clear();
    z.extend(row.iter().zip(mean).zip(std).map(|((x, m), s)| (x - m) / s));
    let mut acc = 0.0;
    for g in &layout.groups {
        let part = &z[g.start..g.start + g.len];
        let f = if g.len == 1 {
            part[0]
        } else {
            g.aggregation.unwrap_or_default().apply(part)
        };
        acc += f * f;
    }
    (acc / layout.groups.len().max(1) as f64).sqrt()
}

/// Extracts the layout's features from a record, in layout order, checking names.
fn select(layout: &Layout, f: &Features) -> Result<Vec<f64>> {
    Ok(layout
        .index_in(f)?
        .into_iter()
        .map(|i| f.values[i])
        .collect())
}

fn check_same_gear(model_gear: &GearRef, f: &Features) -> Result<()> {
    if &f.gear != model_gear {
        return Err(Error::WrongGear {
            expected: Box::new(model_gear.clone()),
            found: Box::new(f.gear.clone()),
        });
    }
    Ok(())
}

fn check_same_params(expected: &FeatureParams, f: &Features) -> Result<()> {
    if &f.params != expected {
        return Err(Error::ParamsMismatch {
            expected: serde_json::to_string(expected).unwrap_or_default(),
            found: serde_json::to_string(&f.params).unwrap_or_default(),
        });
    }
    Ok(())
}

/// The standardisation of `hi` on `records` without a calibration (mean 0, spread 1): the raw
/// HI of held-out records under it. Needs 2 records.
pub(crate) fn fit_uncalibrated(hi: &dyn HealthIndicator, records: &[Features]) -> Result<Model> {
    let first = records.first().ok_or(Error::TooFewRecords {
        what: "standardisation",
        n: 0,
        min: 2,
    })?;
    for (i, f) in records.iter().enumerate() {
        f.check_finite(i)?;
        check_same_gear(&first.gear, f)?;
        check_same_params(&first.params, f)?;
    }
    let layout = hi.layout(first)?;
    let rows = records
        .iter()
        .map(|f| select(&layout, f))
        .collect::<Result<Vec<_>>>()?;
    let (mean, std) = standardiser(&layout, &rows, &|_| false)?;
    Ok(Model {
        format_version: MODEL_FORMAT_VERSION,
        crate_version: crate::VERSION.to_string(),
        hi: hi.kind(),
        gear: first.gear.clone(),
        shaft_teeth: first.shaft_teeth.clone(),
        params: first.params.clone(),
        layout,
        mean,
        std,
        n_train: records.len(),
        calibration: Calibration {
            method: CalibrationMethod::InSample,
            mean: 0.0,
            std: 1.0,
            n: 0,
        },
        condition: None,
        file_calibration: None,
    })
}

/// A health indicator: which features it uses, fitted on healthy records, scored in σ.
///
/// Implementors give a name, a kind and a [`Layout`]; fitting (standardisation and
/// calibration) and scoring are shared. The trait is object-safe.
pub trait HealthIndicator: Send + Sync {
    /// Short name (`traditional`, `sensitive`).
    fn name(&self) -> &'static str;

    /// The kind recorded in the model.
    fn kind(&self) -> HiKind;

    /// The features this HI takes from records shaped like `f`, and their grouping.
    fn layout(&self, f: &Features) -> Result<Layout>;

    /// Fits on healthy records with leave-one-out calibration.
    fn fit(&self, healthy: &[Features]) -> Result<Model> {
        self.fit_with(healthy, CalibrationMethod::LeaveOneOut)
    }

    /// Fits on healthy records with the given calibration (not the group calibration).
    fn fit_with(&self, healthy: &[Features], calibration: CalibrationMethod) -> Result<Model> {
        self.fit_grouped(healthy, calibration, None)
    }

    /// Fits on healthy records; `groups` (one label per record, e.g. the file) is needed by
    /// [`CalibrationMethod::LeaveOneGroupOut`] and ignored otherwise.
    fn fit_grouped(
        &self,
        healthy: &[Features],
        calibration: CalibrationMethod,
        groups: Option<&[String]>,
    ) -> Result<Model> {
        let min = match calibration {
            CalibrationMethod::LeaveOneOut => 3,
            CalibrationMethod::InSample | CalibrationMethod::LeaveOneGroupOut => 2,
        };
        let first = healthy.first().ok_or(Error::TooFewRecords {
            what: "fitting",
            n: 0,
            min,
        })?;
        for (i, f) in healthy.iter().enumerate() {
            f.check_finite(i)?;
            check_same_gear(&first.gear, f)?;
            check_same_params(&first.params, f)?;
        }
        if healthy.len() < min {
            return Err(Error::TooFewRecords {
                what: "fitting",
                n: healthy.len(),
                min,
            });
        }
        let layout = self.layout(first)?;
        let rows = healthy
            .iter()
            .map(|f| select(&layout, f))
            .collect::<Result<Vec<_>>>()?;
        let (mean, std) = standardiser(&layout, &rows, &|_| false)?;
        let mut z = Vec::new();
        let his: Vec<f64> = match calibration {
            CalibrationMethod::InSample => rows
                .iter()
                .map(|r| raw_hi(&layout, &mean, &std, r, &mut z))
                .collect(),
            CalibrationMethod::LeaveOneOut => {
                let mut his = Vec::with_capacity(rows.len());
                for (j, r) in rows.iter().enumerate() {
                    let (m, s) = standardiser(&layout, &rows, &|i| i == j)?;
                    his.push(raw_hi(&layout, &m, &s, r, &mut z));
                }
                his
            }
            CalibrationMethod::LeaveOneGroupOut => {
                let g = groups.ok_or_else(|| {
                    Error::InvalidParams(vec![crate::error::ParamProblem {
                        field: "groups",
                        message: "leave-one-group-out calibration needs group labels".into(),
                    }])
                })?;
                if g.len() != rows.len() {
                    return Err(Error::InvalidParams(vec![crate::error::ParamProblem {
                        field: "groups",
                        message: format!("{} labels for {} records", g.len(), rows.len()),
                    }]));
                }
                let mut names: Vec<&String> = g.iter().collect();
                names.sort();
                names.dedup();
                if names.len() < 2 {
                    return Err(Error::TooFewRecords {
                        what: "leave-one-group-out calibration (groups)",
                        n: names.len(),
                        min: 2,
                    });
                }
                let mut his = vec![0.0; rows.len()];
                for name in names {
                    let (m, s) = standardiser(&layout, &rows, &|i| &g[i] == name)?;
                    for (j, r) in rows.iter().enumerate() {
                        if &g[j] == name {
                            his[j] = raw_hi(&layout, &m, &s, r, &mut z);
                        }
                    }
                }
                his
            }
        };
        let n = his.len() as f64;
        let mu = his.iter().sum::<f64>() / n;
        let sd = (his.iter().map(|h| (h - mu) * (h - mu)).sum::<f64>() / (n - 1.0)).sqrt();
        if !(sd.is_finite() && sd > 0.0) {
            return Err(Error::ZeroVariance {
                feature: "calibration HI".into(),
                value: mu,
            });
        }
        Ok(Model {
            format_version: MODEL_FORMAT_VERSION,
            crate_version: crate::VERSION.to_string(),
            hi: self.kind(),
            gear: first.gear.clone(),
            shaft_teeth: first.shaft_teeth.clone(),
            params: first.params.clone(),
            layout,
            mean,
            std,
            n_train: healthy.len(),
            calibration: Calibration {
                method: calibration,
                mean: mu,
                std: sd,
                n: his.len(),
            },
            condition: None,
            file_calibration: None,
        })
    }

    /// The raw (unstandardised) HI of a record: RMS of its grouped z-scores.
    fn raw(&self, model: &Model, f: &Features) -> Result<f64> {
        if model.hi.name() != self.name() {
            return Err(Error::NoModel(format!(
                "{} HI given a {} model",
                self.name(),
                model.hi.name()
            )));
        }
        model.raw(f)
    }

    /// The HI of a record in σ of the model's calibration: `(HI − μ_HI) / σ_HI`.
    fn score(&self, model: &Model, f: &Features) -> Result<f64> {
        let raw = self.raw(model, f)?;
        Ok((raw - model.calibration.mean) / model.calibration.std)
    }
}

impl Model {
    /// Raw HI of a record under this model (checks gear, parameters, names, finiteness).
    pub fn raw(&self, f: &Features) -> Result<f64> {
        check_same_gear(&self.gear, f)?;
        check_same_params(&self.params, f)?;
        f.check_finite(0)?;
        let row = select(&self.layout, f)?;
        let mut z = Vec::with_capacity(row.len());
        Ok(raw_hi(&self.layout, &self.mean, &self.std, &row, &mut z))
    }

    /// HI of a record in σ of this model's calibration.
    pub fn sigma(&self, f: &Features) -> Result<f64> {
        Ok((self.raw(f)? - self.calibration.mean) / self.calibration.std)
    }

    /// The per-file HI in σ from the raw HIs of a file's blocks: the median, in σ of the block
    /// calibration, standardised again by the file calibration (a version-1 model has none: the
    /// block σ of the median).
    pub fn file_sigma(&self, raws: &[f64]) -> f64 {
        let block = (crate::eval::median(raws) - self.calibration.mean) / self.calibration.std;
        match &self.file_calibration {
            Some(c) => (block - c.mean) / c.std,
            None => block,
        }
    }

    /// Checks internal consistency (lengths, finite positive spreads, version).
    pub fn validate(&self) -> Result<()> {
        if !(MODEL_FORMAT_OLDEST..=MODEL_FORMAT_VERSION).contains(&self.format_version) {
            return Err(Error::ModelVersion {
                found: self.format_version,
                expected: MODEL_FORMAT_VERSION,
            });
        }
        let k = self.layout.names.len();
        let bad = |reason: String| Error::CorruptModel {
            origin: None,
            reason,
        };
        if self.mean.len() != k || self.std.len() != k {
            return Err(bad(format!(
                "{k} features but {} means and {} spreads",
                self.mean.len(),
                self.std.len()
            )));
        }
        if let Some(j) = self.mean.iter().position(|v| !v.is_finite()) {
            return Err(bad(format!(
                "mean of `{}` is not finite",
                self.layout.names[j]
            )));
        }
        if let Some(j) = self.std.iter().position(|v| !(v.is_finite() && *v > 0.0)) {
            return Err(bad(format!(
                "spread of `{}` is {}",
                self.layout.names[j], self.std[j]
            )));
        }
        let mut next = 0;
        for g in &self.layout.groups {
            if g.start != next || g.len == 0 {
                return Err(bad("feature groups do not tile the features".into()));
            }
            next += g.len;
        }
        if next != k || self.layout.groups.is_empty() {
            return Err(bad("feature groups do not tile the features".into()));
        }
        let c = &self.calibration;
        if !(c.mean.is_finite() && c.std.is_finite() && c.std > 0.0) {
            return Err(bad(format!(
                "calibration mean {} / spread {} invalid",
                c.mean, c.std
            )));
        }
        if let Some(fc) = &self.file_calibration {
            if !(fc.mean.is_finite() && fc.std.is_finite() && fc.std > 0.0) {
                return Err(bad(format!(
                    "file calibration mean {} / spread {} invalid",
                    fc.mean, fc.std
                )));
            }
        }
        if let Some(c) = &self.condition {
            if !(c.speed_hz.is_finite() && c.speed_hz > 0.0) {
                return Err(bad(format!("reference speed {} Hz invalid", c.speed_hz)));
            }
        }
        Ok(())
    }

    /// The model as pretty JSON.
    pub fn to_json(&self) -> Result<String> {
        serde_json::to_string_pretty(self).map_err(|e| Error::CorruptModel {
            origin: None,
            reason: e.to_string(),
        })
    }

    /// Parses and validates a model; `origin` names the source in errors.
    pub fn from_json(text: &str, origin: Option<&str>) -> Result<Self> {
        let value = parse_versioned(text, origin)?;
        let m: Self = serde_json::from_value(value).map_err(|e| Error::CorruptModel {
            origin: origin.map(String::from),
            reason: e.to_string(),
        })?;
        m.validate().map_err(|e| with_origin(e, origin))?;
        Ok(m)
    }
}

/// Parses JSON and checks `format_version` before the full structure, so a file of another
/// version gets a version error rather than a field error.
pub(crate) fn parse_versioned(text: &str, origin: Option<&str>) -> Result<serde_json::Value> {
    let value: serde_json::Value = serde_json::from_str(text).map_err(|e| Error::CorruptModel {
        origin: origin.map(String::from),
        reason: e.to_string(),
    })?;
    match value
        .get("format_version")
        .and_then(serde_json::Value::as_u64)
    {
        Some(v) if (MODEL_FORMAT_OLDEST..=MODEL_FORMAT_VERSION).contains(&v) => Ok(value),
        Some(found) => Err(Error::ModelVersion {
            found,
            expected: MODEL_FORMAT_VERSION,
        }),
        None => Err(Error::CorruptModel {
            origin: origin.map(String::from),
            reason: "no `format_version`".into(),
        }),
    }
}

fn with_origin(e: Error, origin: Option<&str>) -> Error {
    match e {
        Error::CorruptModel { reason, .. } => Error::CorruptModel {
            origin: origin.map(String::from),
            reason,
        },
        other => other,
    }
}

/// The traditional HI (the paper, after refs. 3, 32–36): z-scores of RMS and kurtosis of the
/// difference signal and RMS and skewness of its envelope; HI = RMS of the four.
#[derive(Debug, Clone, Copy, Default)]
pub struct TraditionalHi;

/// The four features of the traditional HI.
pub const TRADITIONAL_FEATURES: [&str; 4] =
    ["diff.rms", "diff.kurtosis", "env.rms", "env.skewness"];

impl HealthIndicator for TraditionalHi {
    fn name(&self) -> &'static str {
        "traditional"
    }

    fn kind(&self) -> HiKind {
        HiKind::Traditional
    }

    fn layout(&self, f: &Features) -> Result<Layout> {
        // Keep the records' canonical order so that `select` scans forward.
        let names: Vec<String> = f
            .names
            .iter()
            .filter(|n| TRADITIONAL_FEATURES.contains(&n.as_str()))
            .cloned()
            .collect();
        if names.len() != TRADITIONAL_FEATURES.len() {
            return Err(Error::FeatureMismatch {
                expected: TRADITIONAL_FEATURES.join(", "),
                found: names.join(", "),
            });
        }
        let groups = (0..names.len())
            .map(|start| Group {
                start,
                len: 1,
                aggregation: None,
            })
            .collect();
        Ok(Layout { names, groups })
    }
}

/// The paper's sensitive HI: per gearmesh-harmonic segment, the z-scored RMS of the filtered
/// segment signal and the aggregate of the z-scored spectral energies of its orders; HI = RMS
/// of the 2N features.
#[derive(Debug, Clone, Copy, Default)]
pub struct SensitiveHi {
    /// Aggregation of each segment's standardised spectral energies.
    pub aggregation: Aggregation,
}

impl HealthIndicator for SensitiveHi {
    fn name(&self) -> &'static str {
        "sensitive"
    }

    fn kind(&self) -> HiKind {
        HiKind::Sensitive {
            aggregation: self.aggregation,
        }
    }

    fn layout(&self, f: &Features) -> Result<Layout> {
        let mut names = Vec::new();
        let mut groups: Vec<Group> = Vec::new();
        let mut current: Option<&str> = None;
        for n in &f.names {
            let Some(rest) = n.strip_prefix("seg") else {
                continue;
            };
            let Some((seg, metric)) = rest.split_once('.') else {
                continue;
            };
            if metric == "rms" {
                groups.push(Group {
                    start: names.len(),
                    len: 1,
                    aggregation: None,
                });
                groups.push(Group {
                    start: names.len() + 1,
                    len: 0,
                    aggregation: Some(self.aggregation),
                });
                current = Some(seg);
            } else if current == Some(seg) {
                if let Some(g) = groups.last_mut() {
                    g.len += 1;
                }
            } else {
                return Err(Error::FeatureMismatch {
                    expected: format!("seg{seg}.rms before its energies"),
                    found: n.clone(),
                });
            }
            names.push(n.clone());
        }
        if groups.is_empty() {
            return Err(Error::FeatureMismatch {
                expected: "sensitive-HI segment features (segIII.*)".into(),
                found: "none".into(),
            });
        }
        if groups.iter().any(|g| g.len == 0) {
            return Err(Error::FeatureMismatch {
                expected: "at least one spectral energy per segment".into(),
                found: "an empty segment".into(),
            });
        }
        Ok(Layout { names, groups })
    }
}

/// Harmonic index of a segment feature name `segIII.*`.
fn segment_harmonic(name: &str) -> Option<usize> {
    let rest = name.strip_prefix("seg")?;
    let (seg, _) = rest.split_once('.')?;
    seg.parse().ok()
}

/// Whether gearmesh harmonic `i` of a gear of `teeth` teeth belongs to it alone: `i·teeth` is no
/// multiple of the tooth count of another gear on the shaft (a shaft's gears turn together, so
/// a common multiple is a harmonic of both meshes in the shaft's orders).
pub fn own_harmonic(i: usize, teeth: u32, shaft_teeth: &[u32]) -> bool {
    let order = i as u64 * u64::from(teeth);
    shaft_teeth
        .iter()
        .filter(|&&z| z != teeth && z > 0)
        .all(|&z| order % u64::from(z) != 0)
}

/// The sensitive HI restricted to the orders only this gear owns: the segments of its own
/// gearmesh harmonics ([`own_harmonic`]), and in them only the spectral energies at orders
/// that are no multiple of an *image period* of the shaft ([`image_periods`]: where another
/// shaft's synchronous content lands in this shaft's SA). One feature per segment: the
/// aggregate of its kept, standardised energies (with image periods the segment RMS, which
/// mixes all orders, is left out). On the PHM09 idler (48 and 24 teeth; image period 3 from
/// the input shaft and the output shaft) it keeps, for the 24-tooth gear, the segments about
/// the odd multiples of 24 and in them the orders not divisible by 3; the 48-tooth gear has no
/// segment at all (every multiple of 48 is one of 24), the input pinion none either (every
/// input order is an idler image): their layout is an error and no model is fitted.
#[derive(Debug, Clone, Default)]
pub struct OwnOrdersHi {
    /// Aggregation of each segment's standardised spectral energies.
    pub aggregation: Aggregation,
    /// Image periods of the gear's shaft.
    pub image_periods: Vec<u32>,
    /// Keep the image orders instead of the own ones (the `images` HI).
    pub images: bool,
}

/// Image periods of a shaft turning at `ratio` (relative to any common reference) among
/// shafts turning at `others`: for each other shaft whose speed ratio to this one is a
/// fraction `p/q` (reduced, `q ≤ 64`, within 1e-6), content synchronous with that shaft
/// survives this shaft's synchronous average only at orders that are multiples of `q`. Sorted,
/// without duplicates; an incommensurate shaft adds none.
pub fn image_periods(ratio: f64, others: &[f64]) -> Vec<u32> {
    let mut out = Vec::new();
    for &o in others {
        if !(o.is_finite() && o > 0.0 && ratio.is_finite() && ratio > 0.0) {
            continue;
        }
        let r = ratio / o; // this shaft's orders per other shaft order: k·r must be whole
        if let Some(q) = (1..=64u32).find(|&q| {
            let p = r * f64::from(q);
            (p - p.round()).abs() < 1e-6 * p.max(1.0)
        }) {
            out.push(q);
        }
    }
    out.sort_unstable();
    out.dedup();
    out
}

fn energy_order(name: &str) -> Option<u64> {
    let (_, metric) = name.strip_prefix("seg")?.split_once('.')?;
    metric.strip_prefix('e')?.parse().ok()
}

impl HealthIndicator for OwnOrdersHi {
    fn name(&self) -> &'static str {
        if self.images { "images" } else { "own" }
    }

    fn kind(&self) -> HiKind {
        HiKind::Own {
            aggregation: self.aggregation,
            image_periods: self.image_periods.clone(),
            images: self.images,
        }
    }

    fn layout(&self, f: &Features) -> Result<Layout> {
        let full = SensitiveHi {
            aggregation: self.aggregation,
        }
        .layout(f)?;
        let mut names = Vec::new();
        let mut groups = Vec::new();
        let image = |k: u64| {
            self.image_periods
                .iter()
                .any(|&q| k % u64::from(q.max(1)) == 0)
        };
        for g in &full.groups {
            let first = &full.names[g.start];
            let own = segment_harmonic(first)
                .is_some_and(|i| own_harmonic(i, f.gear.teeth, &f.shaft_teeth));
            if !own {
                continue;
            }
            let part = &full.names[g.start..g.start + g.len];
            if self.image_periods.is_empty() {
                if self.images {
                    continue;
                }
                groups.push(Group {
                    start: names.len(),
                    len: g.len,
                    aggregation: g.aggregation,
                });
                names.extend_from_slice(part);
                continue;
            }
            if g.len == 1 && energy_order(first).is_none() {
                continue; // the segment RMS mixes every order
            }
            let kept: Vec<String> = part
                .iter()
                .filter(|n| energy_order(n).is_some_and(|k| image(k) == self.images))
                .cloned()
                .collect();
            if kept.is_empty() {
                continue;
            }
            groups.push(Group {
                start: names.len(),
                len: kept.len(),
                aggregation: Some(self.aggregation),
            });
            names.extend(kept);
        }
        if groups.is_empty() {
            return Err(Error::FeatureMismatch {
                expected: format!(
                    "a gearmesh harmonic of the {}-tooth gear that no other gear on the shaft \
                     ({:?}) shares",
                    f.gear.teeth, f.shaft_teeth
                ),
                found: "none".into(),
            });
        }
        Ok(Layout { names, groups })
    }
}

/// RMS of the z-scored amplitudes of the SA's low shaft orders (`ord.*` features of
/// [`crate::localise::shaft_order_features`]): unbalance, a bent shaft or misalignment put their
/// energy there, where no tooth fault concentrates it.
#[derive(Debug, Clone, Copy, Default)]
pub struct ShaftOrdersHi;

impl HealthIndicator for ShaftOrdersHi {
    fn name(&self) -> &'static str {
        "shaft_orders"
    }

    fn kind(&self) -> HiKind {
        HiKind::ShaftOrders
    }

    fn layout(&self, f: &Features) -> Result<Layout> {
        let names: Vec<String> = f
            .names
            .iter()
            .filter(|n| n.starts_with("ord."))
            .cloned()
            .collect();
        if names.is_empty() {
            return Err(Error::FeatureMismatch {
                expected: "shaft-order features (ord.*)".into(),
                found: "none".into(),
            });
        }
        let groups = (0..names.len())
            .map(|start| Group {
                start,
                len: 1,
                aggregation: None,
            })
            .collect();
        Ok(Layout { names, groups })
    }
}

/// An HI over any set of named features: HI = RMS of their z-scores against the healthy
/// training records (the traditional HI is this set with its four features). With one name it
/// turns a single condition indicator into a detector, scored in σ like the others.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FeatureSetHi {
    /// Feature names (canonical names of [`crate::Features`]).
    pub names: Vec<String>,
}

impl HealthIndicator for FeatureSetHi {
    fn name(&self) -> &'static str {
        "features"
    }

    fn kind(&self) -> HiKind {
        HiKind::Features {
            names: self.names.clone(),
        }
    }

    fn layout(&self, f: &Features) -> Result<Layout> {
        let names: Vec<String> = f
            .names
            .iter()
            .filter(|n| self.names.contains(n))
            .cloned()
            .collect();
        if names.len() != self.names.len() || names.is_empty() {
            let mut missing: Vec<&str> = self
                .names
                .iter()
                .filter(|n| !f.names.contains(n))
                .map(String::as_str)
                .collect();
            if self.names.is_empty() {
                missing.push("(no feature named)");
            }
            return Err(Error::FeatureMismatch {
                expected: self.names.join(", "),
                found: format!("no feature {}", missing.join(", ")),
            });
        }
        let groups = (0..names.len())
            .map(|start| Group {
                start,
                len: 1,
                aggregation: None,
            })
            .collect();
        Ok(Layout { names, groups })
    }
}

/// The HI implementation for a model's kind.
pub fn indicator_for(kind: &HiKind) -> Box<dyn HealthIndicator> {
    match kind {
        HiKind::Features { names } => Box::new(FeatureSetHi {
            names: names.clone(),
        }),
        HiKind::Traditional => Box::new(TraditionalHi),
        HiKind::Sensitive { aggregation } => Box::new(SensitiveHi {
            aggregation: *aggregation,
        }),
        HiKind::Own {
            aggregation,
            image_periods,
            images,
        } => Box::new(OwnOrdersHi {
            aggregation: *aggregation,
            image_periods: image_periods.clone(),
            images: *images,
        }),
        HiKind::ShaftOrders => Box::new(ShaftOrdersHi),
    }
}
