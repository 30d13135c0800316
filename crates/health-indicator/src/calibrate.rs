//! File-level calibration: a new healthy *recording* must not alarm.
//!
//! Blocks of one recording are correlated (same assembly, same temperature, same sensor
//! mounting), so the spread of block HIs within the training files underestimates how far a
//! new healthy file lands. The per-file HI is the median of its blocks' HIs (in σ of the block
//! calibration); its own calibration comes from held-out data:
//!
//! - a reference with at least [`MIN_FILES_HELD_OUT`] training files: each file is scored by
//!   the model fitted without it (leave-one-file-out), one value per file;
//! - a reference with fewer files: each file is cut into [`PARTS_PER_FILE`] consecutive parts
//!   and each part scored by the model fitted without it (leave-one-part-out), one value per
//!   part. This captures drift within a recording, not re-assembly: it is the weaker estimate,
//!   and the output says which was used and how many training files stand behind it.
//!
//! The held-out values of every reference of one gear and HI (every condition label and speed
//! group) are pooled: each is expressed in σ of its own reference's block calibration, so the
//! pool compares like with like, and the mean and spread of the pool give the file σ scale.

use std::collections::BTreeSet;

use serde::{Deserialize, Serialize};

use crate::condition::Condition;
use crate::error::{Error, Result};
use crate::eval::median;
use crate::features::Features;
use crate::hi::{CalibrationMethod, HealthIndicator, Model};

/// Training files a reference needs for leave-one-file-out values.
pub const MIN_FILES_HELD_OUT: usize = 3;

/// Parts a file is cut into when its reference has too few files.
pub const PARTS_PER_FILE: usize = 3;

/// Calibration of the per-file HI.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FileCalibration {
    /// Mean of the held-out values (block σ of a held-out file's or part's median).
    pub mean: f64,
    /// Their sample standard deviation.
    pub std: f64,
    /// Values from whole held-out files.
    pub n_held_out_files: usize,
    /// Values from held-out parts of files.
    pub n_held_out_parts: usize,
    /// Training files behind the pooled values (every reference of the gear and HI).
    pub n_training_files: usize,
    /// References pooled.
    pub n_references: usize,
}

impl FileCalibration {
    /// `leave_one_file_out`, `leave_one_part_out` or `mixed`.
    pub fn method(&self) -> &'static str {
        match (self.n_held_out_files, self.n_held_out_parts) {
            (_, 0) => "leave_one_file_out",
            (0, _) => "leave_one_part_out",
            _ => "mixed",
        }
    }
}

/// The healthy training data of one reference (one condition label and speed group).
#[derive(Debug, Clone, Copy)]
pub struct ReferenceData<'a> {
    /// Its condition.
    pub condition: &'a Condition,
    /// Feature records of one gear (every block of every training file).
    pub records: &'a [Features],
    /// The file of each record.
    pub files: &'a [String],
}

fn distinct(files: &[String]) -> Vec<&String> {
    let set: BTreeSet<&String> = files.iter().collect();
    set.into_iter().collect()
}

/// Raw HIs of `test` records under a model fitted on the `train` records.
fn held_out_raw(
    hi: &dyn HealthIndicator,
    records: &[Features],
    train: &[usize],
    test: &[usize],
) -> Result<Vec<f64>> {
    let tr: Vec<Features> = train.iter().map(|&i| records[i].clone()).collect();
    let m = crate::hi::fit_uncalibrated(hi, &tr)?;
    test.iter().map(|&i| m.raw(&records[i])).collect()
}

/// Fits one model per reference with block calibration `block` (leave-one-group-out falls
/// back to leave-one-out for a reference of one file) and attaches the pooled file calibration
/// and each reference's condition.
pub fn fit_references(
    hi: &dyn HealthIndicator,
    refs: &[ReferenceData<'_>],
    block: CalibrationMethod,
) -> Result<Vec<Model>> {
    let mut models = Vec::with_capacity(refs.len());
    let mut values = Vec::new();
    let (mut n_files_vals, mut n_part_vals, mut n_files_total) = (0, 0, 0);
    for r in refs {
        if r.files.len() != r.records.len() {
            return Err(Error::InvalidParams(vec![crate::error::ParamProblem {
                field: "files",
                message: format!("{} labels for {} records", r.files.len(), r.records.len()),
            }]));
        }
        let names = distinct(r.files);
        n_files_total += names.len();
        let cal = match block {
            CalibrationMethod::LeaveOneGroupOut if names.len() < 2 => {
                CalibrationMethod::LeaveOneOut
            }
            c => c,
        };
        let mut model = hi.fit_grouped(r.records, cal, Some(r.files))?;
        let to_sigma = |raw: f64| (raw - model.calibration.mean) / model.calibration.std;
        if names.len() >= MIN_FILES_HELD_OUT {
            for name in &names {
                let (test, train): (Vec<usize>, Vec<usize>) =
                    (0..r.records.len()).partition(|&i| &r.files[i] == *name);
                let raws = held_out_raw(hi, r.records, &train, &test)?;
                values.push(to_sigma(median(&raws)));
                n_files_vals += 1;
            }
        } else {
            for name in &names {
                let mine: Vec<usize> = (0..r.records.len())
                    .filter(|&i| &r.files[i] == *name)
                    .collect();
                let parts = PARTS_PER_FILE.min(mine.len());
                for p in 0..parts {
                    let (a, b) = (p * mine.len() / parts, (p + 1) * mine.len() / parts);
                    let test = &mine[a..b];
                    let train: Vec<usize> =
                        (0..r.records.len()).filter(|i| !test.contains(i)).collect();
                    if train.len() < 2 || test.is_empty() {
                        continue;
                    }
                    let raws = held_out_raw(hi, r.records, &train, test)?;
                    values.push(to_sigma(median(&raws)));
                    n_part_vals += 1;
                }
            }
        }
        model.condition = Some(r.condition.clone());
        models.push(model);
    }
    if values.len() < 2 {
        return Err(Error::TooFewRecords {
            what: "file calibration (held-out files or parts)",
            n: values.len(),
            min: 2,
        });
    }
    let n = values.len() as f64;
    let mean = values.iter().sum::<f64>() / n;
    let std = (values.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / (n - 1.0)).sqrt();
    if !(std.is_finite() && std > 0.0) {
        return Err(Error::ZeroVariance {
            feature: "file calibration".into(),
            value: mean,
        });
    }
    let fc = FileCalibration {
        mean,
        std,
        n_held_out_files: n_files_vals,
        n_held_out_parts: n_part_vals,
        n_training_files: n_files_total,
        n_references: refs.len(),
    };
    for m in &mut models {
        m.file_calibration = Some(fc.clone());
    }
    Ok(models)
}
