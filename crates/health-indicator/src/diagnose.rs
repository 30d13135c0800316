//! From the feature records of whole files to a fitted [`ModelSet`] with one healthy reference
//! per condition label and speed group, and from a new file's records to its per-file
//! indicators and [`Localisation`].
//!
//! The caller (the `gearlab` binary) reads and order-tracks the files; this module sees only
//! feature records, grouped by file and shaft, with each file's label and shaft speeds.

use crate::calibrate::{ReferenceData, fit_references};
use crate::condition::{Condition, speed_groups};
use crate::error::{Error, Result};
use crate::features::Features;
use crate::hi::{
    CalibrationMethod, HealthIndicator, OwnOrdersHi, SensitiveHi, ShaftOrdersHi, TraditionalHi,
};
use crate::localise::{
    ALARM_SIGMA, Indicator, Localisation, RecordingLocalisation, alarm_threshold, localise_at,
    localise_recording,
};
use crate::models::ModelSet;

/// The records of one file on one shaft.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShaftRecords {
    /// Shaft name.
    pub shaft: String,
    /// Mean shaft speed over the file, rev/s.
    pub speed_hz: f64,
    /// Per gear on the shaft: its teeth and one feature record per block.
    pub gears: Vec<(u32, Vec<Features>)>,
    /// One shaft-order record per block ([`crate::localise::shaft_order_features`]).
    pub orders: Vec<Features>,
    /// Image periods of the shaft ([`crate::hi::image_periods`]) for the own-orders HI.
    pub image_periods: Vec<u32>,
}

/// The records of one file.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FileRecords {
    /// File name (unique within a fit).
    pub file: String,
    /// Condition label.
    pub label: String,
    /// One entry per analysed shaft.
    pub shafts: Vec<ShaftRecords>,
}

/// The HIs fitted per gear: traditional, sensitive, own orders and their images (when the
/// gear has any).
fn gear_his(image_periods: &[u32]) -> Vec<Box<dyn HealthIndicator>> {
    let own = |images| OwnOrdersHi {
        aggregation: crate::hi::Aggregation::Rms,
        image_periods: image_periods.to_vec(),
        images,
    };
    vec![
        Box::new(TraditionalHi),
        Box::new(SensitiveHi::default()),
        Box::new(own(false)),
        Box::new(own(true)),
    ]
}

/// One reference's training records for one gear (or the shaft orders).
struct RefRecords {
    condition: Condition,
    records: Vec<Features>,
    files: Vec<String>,
}

/// Fits the set: files grouped by label, each label's files by speed ([`speed_groups`] on
/// each shaft's speed); per group and gear the traditional, sensitive and own-orders HIs, per
/// group and shaft the shaft-order HI, block calibration `block`; the file calibration pooled
/// over the groups ([`fit_references`]). A gear without own orders gets no own-orders model;
/// the own-orders, image and shaft-order HIs are left out where the training data leave them
/// undefined (a feature without spread, too few blocks), the traditional and sensitive HIs
/// never.
pub fn fit_set(files: &[FileRecords], block: CalibrationMethod) -> Result<ModelSet> {
    let first = files.first().ok_or(Error::TooFewRecords {
        what: "fitting (files)",
        n: 0,
        min: 1,
    })?;
    let mut labels: Vec<&str> = files.iter().map(|f| f.label.as_str()).collect();
    labels.sort_unstable();
    labels.dedup();
    let mut models = Vec::new();
    for (si, sr0) in first.shafts.iter().enumerate() {
        // Per label, per speed group: the files.
        let mut groups: Vec<Vec<&FileRecords>> = Vec::new();
        for label in &labels {
            let mine: Vec<&FileRecords> = files.iter().filter(|f| f.label == *label).collect();
            let speeds = mine
                .iter()
                .map(|f| shaft_of(f, si, &sr0.shaft).map(|s| s.speed_hz))
                .collect::<Result<Vec<f64>>>()?;
            let g = speed_groups(&speeds);
            let ng = g.iter().copied().max().map_or(0, |m| m + 1);
            for k in 0..ng {
                groups.push(
                    mine.iter()
                        .zip(&g)
                        .filter(|(_, gk)| **gk == k)
                        .map(|(f, _)| *f)
                        .collect(),
                );
            }
        }
        let condition_of = |grp: &[&FileRecords]| -> Result<Condition> {
            let v = grp
                .iter()
                .map(|f| shaft_of(f, si, &sr0.shaft).map(|s| s.speed_hz))
                .collect::<Result<Vec<f64>>>()?;
            Ok(Condition {
                label: grp.first().map(|f| f.label.clone()).unwrap_or_default(),
                speed_hz: v.iter().sum::<f64>() / v.len().max(1) as f64,
                speed_range_hz: [
                    v.iter().copied().fold(f64::INFINITY, f64::min),
                    v.iter().copied().fold(0.0, f64::max),
                ],
                n_files: grp.len(),
            })
        };
        // Gears of the shaft.
        for (gi, (teeth, _)) in sr0.gears.iter().enumerate() {
            let mut refs = Vec::new();
            for grp in &groups {
                let mut rr = RefRecords {
                    condition: condition_of(grp)?,
                    records: Vec::new(),
                    files: Vec::new(),
                };
                for f in grp {
                    let s = shaft_of(f, si, &sr0.shaft)?;
                    let (z, recs) = s.gears.get(gi).ok_or_else(|| {
                        Error::NoModel(format!("{}: gear {teeth} on {}", f.file, sr0.shaft))
                    })?;
                    if z != teeth {
                        return Err(Error::NoModel(format!(
                            "{}: gear {teeth} on {} (found {z})",
                            f.file, sr0.shaft
                        )));
                    }
                    rr.records.extend(recs.iter().cloned());
                    rr.files
                        .extend(std::iter::repeat_n(f.file.clone(), recs.len()));
                }
                refs.push(rr);
            }
            let his = gear_his(&sr0.image_periods);
            // The own-orders HI and its images only for a gear that owns some orders.
            let owns = refs
                .first()
                .and_then(|r| r.records.first())
                .is_some_and(|r| his[2].layout(r).is_ok());
            for hi in his {
                if (hi.name() == "own" || hi.name() == "images") && !owns {
                    continue;
                }
                if hi.name() == "images" {
                    if let Some(r) = refs.first().and_then(|r| r.records.first()) {
                        if hi.layout(r).is_err() {
                            continue;
                        }
                    }
                }
                let fitted = fit_refs(hi.as_ref(), &refs, block);
                match (hi.name(), fitted) {
                    (_, Ok(m)) => models.extend(m),
                    // The auxiliary HIs are skipped where the data leave them undefined.
                    (
                        "own" | "images",
                        Err(Error::ZeroVariance { .. } | Error::TooFewRecords { .. }),
                    ) => {}
                    (_, Err(e)) => {
                        return Err(Error::Fitting {
                            context: format!(
                                "shaft {}, gear {teeth}, {} HI, {}",
                                sr0.shaft,
                                hi.name(),
                                describe_refs(&refs)
                            ),
                            source: Box::new(e),
                        });
                    }
                }
            }
        }
        // Shaft orders.
        let mut refs = Vec::new();
        for grp in &groups {
            let mut rr = RefRecords {
                condition: condition_of(grp)?,
                records: Vec::new(),
                files: Vec::new(),
            };
            for f in grp {
                let s = shaft_of(f, si, &sr0.shaft)?;
                rr.records.extend(s.orders.iter().cloned());
                rr.files
                    .extend(std::iter::repeat_n(f.file.clone(), s.orders.len()));
            }
            refs.push(rr);
        }
        // Auxiliary: skipped where a shaft order has no spread (e.g. a constructed signal).
        match fit_refs(&ShaftOrdersHi, &refs, block) {
            Ok(m) => models.extend(m),
            Err(Error::ZeroVariance { .. } | Error::TooFewRecords { .. }) => {}
            Err(e) => return Err(e),
        }
    }
    Ok(ModelSet::from_models(models))
}

/// Each reference of a failed fit: its label and speed, and how many blocks each of its files
/// gave (`reference `High` at 30.00 rev/s: 1 block (a.zip: 1)`).
fn describe_refs(refs: &[RefRecords]) -> String {
    refs.iter()
        .map(|r| {
            let mut per_file: Vec<(&str, usize)> = Vec::new();
            for f in &r.files {
                match per_file.iter_mut().find(|(n, _)| *n == f.as_str()) {
                    Some((_, k)) => *k += 1,
                    None => per_file.push((f.as_str(), 1)),
                }
            }
            let files = per_file
                .iter()
                .map(|(n, k)| format!("{n}: {k}"))
                .collect::<Vec<_>>()
                .join(", ");
            format!(
                "reference `{}` at {:.2} rev/s: {} block(s) ({files})",
                r.condition.label,
                r.condition.speed_hz,
                r.records.len()
            )
        })
        .collect::<Vec<_>>()
        .join("; ")
}

fn fit_refs(
    hi: &dyn HealthIndicator,
    refs: &[RefRecords],
    block: CalibrationMethod,
) -> Result<Vec<crate::hi::Model>> {
    let data: Vec<ReferenceData<'_>> = refs
        .iter()
        .map(|r| ReferenceData {
            condition: &r.condition,
            records: &r.records,
            files: &r.files,
        })
        .collect();
    fit_references(hi, &data, block)
}

fn shaft_of<'a>(f: &'a FileRecords, index: usize, name: &str) -> Result<&'a ShaftRecords> {
    f.shafts
        .get(index)
        .filter(|s| s.shaft == name)
        .or_else(|| f.shafts.iter().find(|s| s.shaft == name))
        .ok_or_else(|| Error::NoModel(format!("{}: shaft {name} not analysed", f.file)))
}

/// Per-file indicator with where its σ came from.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FileIndicator {
    /// The indicator.
    #[serde(flatten)]
    pub indicator: Indicator,
    /// Block σ of every block of the file under the same reference.
    pub block_sigmas: Vec<f64>,
    /// File calibration method (`leave_one_file_out`, `leave_one_part_out`, `mixed`, or
    /// `block` for a version-1 model).
    pub calibration: String,
    /// Training files behind the σ (every reference pooled by the file calibration).
    pub n_training_files: usize,
    /// Block calibration method of the reference (for the block σ).
    pub block_calibration: String,
    /// Reference speed the file was scored against, rev/s (`None`: version-1 model).
    pub reference_speed_hz: Option<f64>,
}

/// The diagnosis of one file.
#[derive(Debug, Clone, PartialEq)]
pub struct FileDiagnosis {
    /// Every per-file indicator.
    pub indicators: Vec<FileIndicator>,
    /// Alarm and localisation.
    pub localisation: Localisation,
    /// Speed warnings.
    pub warnings: Vec<String>,
    /// The analysed shafts with the teeth of their gears (what the localisation knew).
    pub shafts: Vec<(String, Vec<u32>)>,
}

impl FileDiagnosis {
    /// The indicator `hi` (`traditional`, `sensitive`, `own`, `images`) of the gear with
    /// `teeth` on `shaft`, if the model has one.
    pub fn gear_indicator(&self, shaft: &str, teeth: u32, hi: &str) -> Option<&FileIndicator> {
        self.indicators.iter().find(|i| {
            i.indicator.shaft == shaft && i.indicator.teeth == Some(teeth) && i.indicator.hi == hi
        })
    }
}

/// The alarm threshold of a file ([`alarm_threshold`]): over its alarm indicators (every HI
/// but `images`), `F` = the fewest training recordings behind one of their file calibrations
/// and `K` = their number; [`ALARM_SIGMA`] when one of them has no file calibration (a
/// version-1 model).
pub fn file_threshold(indicators: &[FileIndicator]) -> f64 {
    match alarm_recordings(indicators) {
        Some((f, k)) => alarm_threshold(f, k),
        None => ALARM_SIGMA,
    }
}

/// `(F, K)` of a file's alarm indicators (every HI but `images`): the fewest training
/// recordings behind one of their file calibrations, and their number; `None` without file
/// calibrations (a version-1 model) or alarm indicators.
fn alarm_recordings(indicators: &[FileIndicator]) -> Option<(usize, usize)> {
    let alarm: Vec<&FileIndicator> = indicators
        .iter()
        .filter(|i| i.indicator.hi != "images")
        .collect();
    if alarm.is_empty() || alarm.iter().any(|i| i.calibration == "block") {
        return None;
    }
    let f = alarm.iter().map(|i| i.n_training_files).min().unwrap_or(0);
    Some((f, alarm.len()))
}

/// Fewest training recordings behind a file calibration below which a file's alarm threshold
/// is called out: for 13 indicators the bound is 7.2σ with 4 recordings, 13σ with 3, 101σ
/// with 2, and none exists with 1 ([`alarm_threshold`]).
const FEW_RECORDINGS: usize = 4;

/// A warning when the file's alarm threshold rests on fewer than [`FEW_RECORDINGS`] healthy
/// training recordings: the threshold is then so high (or infinite) that a clear fault may not
/// alarm, and a user reading `alarm = false` must know why.
fn threshold_warning(file: &str, indicators: &[FileIndicator], threshold: f64) -> Option<String> {
    let (f, k) = alarm_recordings(indicators)?;
    if f >= FEW_RECORDINGS {
        return None;
    }
    let with_more = alarm_threshold(FEW_RECORDINGS, k);
    Some(if threshold.is_finite() {
        format!(
            "{file}: the alarm threshold is {threshold:.1}σ because only {f} healthy training \
             recording(s) stand behind σ (with {FEW_RECORDINGS} it would be {with_more:.1}σ): \
             fit on more healthy recordings per condition"
        )
    } else {
        format!(
            "{file}: this file cannot alarm: only {f} healthy training recording(s) stand behind \
             σ and nothing bounds a new recording from fewer than 2 (with {FEW_RECORDINGS} the \
             threshold would be {with_more:.1}σ): fit on more healthy recordings per condition"
        )
    })
}

/// Scores one file against its label's nearest-speed references and localises it. HIs that
/// the set lacks for a gear (a version-1 set has no own-orders or shaft-order models) are
/// skipped.
pub fn diagnose(set: &ModelSet, f: &FileRecords) -> Result<FileDiagnosis> {
    let mut indicators = Vec::new();
    let mut warnings: Vec<String> = Vec::new();
    let mut shafts = Vec::new();
    let mut push = |shaft: &str,
                    teeth: Option<u32>,
                    gear: &str,
                    hi: &str,
                    speed: f64,
                    recs: &[Features],
                    warnings: &mut Vec<String>|
     -> Result<()> {
        let (m, w) = match set.select(shaft, gear, hi, &f.label, speed) {
            Ok(x) => x,
            Err(Error::NoModel(_)) => return Ok(()),
            Err(e) => return Err(e),
        };
        if let Some(w) = w {
            let w = format!("{}: shaft {shaft} {w}", f.file);
            if !warnings.contains(&w) {
                warnings.push(w);
            }
        }
        let raws = recs
            .iter()
            .map(|r| m.raw(r))
            .collect::<Result<Vec<f64>>>()?;
        if raws.is_empty() {
            return Ok(());
        }
        let block_sigmas = raws
            .iter()
            .map(|r| (r - m.calibration.mean) / m.calibration.std)
            .collect();
        indicators.push(FileIndicator {
            indicator: Indicator {
                shaft: shaft.to_string(),
                teeth,
                hi: hi.to_string(),
                sigma: m.file_sigma(&raws),
            },
            block_sigmas,
            calibration: m
                .file_calibration
                .as_ref()
                .map_or("block", |c| c.method())
                .to_string(),
            n_training_files: m
                .file_calibration
                .as_ref()
                .map_or(0, |c| c.n_training_files),
            reference_speed_hz: m.condition.as_ref().map(|c| c.speed_hz),
            block_calibration: m.calibration.method.name().to_string(),
        });
        Ok(())
    };
    for s in &f.shafts {
        shafts.push((s.shaft.clone(), s.gears.iter().map(|g| g.0).collect()));
        for (z, recs) in &s.gears {
            let Some(r0) = recs.first() else { continue };
            for hi in ["traditional", "sensitive", "own", "images"] {
                push(
                    &s.shaft,
                    Some(*z),
                    &r0.gear.gear,
                    hi,
                    s.speed_hz,
                    recs,
                    &mut warnings,
                )?;
            }
        }
        if !s.orders.is_empty() {
            push(
                &s.shaft,
                None,
                crate::localise::SHAFT_ORDERS_GEAR,
                "shaft_orders",
                s.speed_hz,
                &s.orders,
                &mut warnings,
            )?;
        }
    }
    if indicators.is_empty() {
        return Err(Error::NoModel(format!("{}: nothing to score", f.file)));
    }
    let ind: Vec<Indicator> = indicators.iter().map(|i| i.indicator.clone()).collect();
    let threshold = file_threshold(&indicators);
    if let Some(w) = threshold_warning(&f.file, &indicators, threshold) {
        warnings.push(w);
    }
    let localisation = localise_at(&f.file, &ind, &shafts, threshold);
    Ok(FileDiagnosis {
        indicators,
        localisation,
        warnings,
        shafts,
    })
}

/// The alarm threshold of a recording diagnosed on several channels: [`alarm_threshold`] with
/// `F` the fewest training recordings behind any channel's alarm indicator and `K` the most
/// alarm indicators of one channel. The recording alarms only where an indicator exceeds it
/// on *every* channel ([`crate::localise::localise_recording`]), which a healthy recording
/// does with at most the probability that it does on one channel: no Bonferroni over the
/// channels is needed. [`ALARM_SIGMA`] when a channel has no file calibration (a version-1
/// model).
pub fn recording_threshold(channels: &[&[FileIndicator]]) -> f64 {
    let mut f = usize::MAX;
    let mut k = 0;
    for ind in channels {
        match alarm_recordings(ind) {
            Some((fi, ki)) => {
                f = f.min(fi);
                k = k.max(ki);
            }
            None => return ALARM_SIGMA,
        }
    }
    if k == 0 {
        return ALARM_SIGMA;
    }
    alarm_threshold(f, k)
}

/// One verdict for a recording from its diagnoses on several channels (name and diagnosis,
/// each from the model set of that channel): [`localise_recording`] at
/// [`recording_threshold`]. The channels must have been analysed on the same shafts and
/// gears; a recording without channels is an error.
pub fn diagnose_recording(
    file: &str,
    channels: &[(String, &FileDiagnosis)],
) -> Result<RecordingLocalisation> {
    let first = channels
        .first()
        .ok_or_else(|| Error::NoModel(format!("{file}: no channel to localise")))?;
    if let Some((c, _)) = channels.iter().find(|(_, d)| d.shafts != first.1.shafts) {
        return Err(Error::NoModel(format!(
            "{file}: channel {c} was analysed on other shafts or gears than channel {}",
            first.0
        )));
    }
    let threshold = recording_threshold(
        &channels
            .iter()
            .map(|(_, d)| d.indicators.as_slice())
            .collect::<Vec<_>>(),
    );
    let ind: Vec<(String, Vec<Indicator>)> = channels
        .iter()
        .map(|(c, d)| {
            (
                c.clone(),
                d.indicators.iter().map(|i| i.indicator.clone()).collect(),
            )
        })
        .collect();
    Ok(localise_recording(file, &ind, &first.1.shafts, threshold))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fi(hi: &str, f: usize, calibration: &str) -> FileIndicator {
        FileIndicator {
            indicator: Indicator {
                shaft: "idler".into(),
                teeth: Some(24),
                hi: hi.into(),
                sigma: 1.0,
            },
            block_sigmas: vec![1.0],
            calibration: calibration.into(),
            n_training_files: f,
            block_calibration: "leave_one_out".into(),
            reference_speed_hz: Some(10.0),
        }
    }

    /// The recording's threshold: one channel's bound (the most alarm indicators of one
    /// channel, the fewest training recordings of any), not a Bonferroni over the channels.
    #[test]
    fn the_recording_threshold_is_one_channels_bound_at_the_fewest_recordings() {
        let mut a: Vec<FileIndicator> = (0..13)
            .map(|_| fi("sensitive", 4, "leave_one_part_out"))
            .collect();
        a.push(fi("images", 1, "leave_one_part_out"));
        let b: Vec<FileIndicator> = (0..12)
            .map(|_| fi("own", 3, "leave_one_file_out"))
            .collect();
        let t = recording_threshold(&[&a, &b]);
        assert_eq!(t, alarm_threshold(3, 13));
        assert!(t < alarm_threshold(3, 25));
        // One channel alone: its own file threshold.
        assert_eq!(recording_threshold(&[&a]), file_threshold(&a));
        // A version-1 channel (block calibration): the fixed threshold.
        let v1 = vec![fi("sensitive", 0, "block")];
        assert_eq!(recording_threshold(&[&a, &v1]), ALARM_SIGMA);
    }
}
