//! Health models on files, as `gearlab fit` and `gearlab score` run them: every file through
//! the order-tracking pipeline once per shaft, one feature record per block and gear, both HIs
//! fitted per gear, and the provenance the CLI writes (so a model file fitted here is scored by
//! the CLI and the other way round).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use health_indicator::{
    CalibrationMethod, EnsembleBaseline, FeatureParams, Features, GearRef, HealthIndicator,
    ModelSet, SensitiveHi, TraditionalHi,
};
use order_tracking::{AnalysisOptions, Rig, analyze, read_measurement};
use serde::{Deserialize, Serialize};

use crate::error::{Context, Error, Result};

/// How one shaft was analysed (the CLI's `ShaftSetup`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ShaftSetup {
    /// Samples per revolution of the SA.
    pub samples_per_rev: usize,
    /// Bandwidth of the sensitive HI in orders.
    pub bandwidth_orders: u32,
    /// Teeth of the gears on the shaft.
    pub gear_teeth: Vec<u32>,
    /// Lowest and highest mean shaft speed over the training files, rev/s.
    #[serde(default)]
    pub training_speed_hz: Option<[f64; 2]>,
}

/// What `gearlab fit` records besides the models (the CLI's `Provenance`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Provenance {
    /// The rig as loaded.
    pub rig: Rig,
    /// The rig file.
    pub rig_path: String,
    /// Vibration channel.
    pub channel: String,
    /// Revolutions per block.
    pub revs_per_block: usize,
    /// Per shaft: how it was analysed.
    pub shafts: BTreeMap<String, ShaftSetup>,
    /// The healthy training files.
    pub healthy_files: Vec<String>,
    /// NA4/NB4 ensemble baselines per gear (`shaft/gear`).
    pub baselines: BTreeMap<String, EnsembleBaseline>,
}

impl Provenance {
    /// The provenance of a model set, if it was written by `gearlab fit` (or [`fit_files`]).
    pub fn of(set: &ModelSet) -> Result<Self> {
        serde_json::from_value(set.provenance.clone()).map_err(|e| {
            Error::Invalid(format!(
                "the model has no fit provenance (rig, channel, shafts: {e}); \
                 was it written by `gearlab fit`?"
            ))
        })
    }
}

/// The SAs of one file on one shaft.
#[derive(Debug, Clone, PartialEq)]
pub struct ShaftBlocks {
    /// File name (for reports and group splits).
    pub file: String,
    /// Mean shaft speed, rev/s.
    pub speed_hz: f64,
    /// Highest order with measured content.
    pub top_order: u32,
    /// Samples per revolution.
    pub samples_per_rev: usize,
    /// One SA per block.
    pub blocks: Vec<Vec<f64>>,
}

/// Gear name used in models and reports: `z<teeth>`.
pub fn gear_name(teeth: u32) -> String {
    format!("z{teeth}")
}

/// The gear reference of a gear of `teeth` teeth on `shaft` of `rig`.
pub fn gear_ref(rig: &Rig, shaft: &str, teeth: u32) -> GearRef {
    GearRef::new(&rig.name, shaft, &gear_name(teeth), teeth)
}

/// The pipeline on one file for one shaft.
pub fn shaft_blocks(
    path: &Path,
    rig: &Rig,
    shaft: &str,
    channel: Option<&str>,
    revs_per_block: usize,
    samples_per_rev: Option<usize>,
) -> Result<ShaftBlocks> {
    let m = read_measurement(path, rig).context_with(|| format!("reading {}", path.display()))?;
    let opts = AnalysisOptions {
        shaft: Some(shaft.to_string()),
        channel: channel.map(String::from),
        revs_per_block: Some(revs_per_block),
        samples_per_rev,
        ..AnalysisOptions::default()
    };
    let a = analyze(&m, rig, &opts)
        .context_with(|| format!("analysing {} on shaft {shaft}", path.display()))?;
    let nyq = 0.5 * m.fs_hz;
    let top_hz = a.anti_alias_cutoff_hz.unwrap_or(nyq).min(nyq);
    Ok(ShaftBlocks {
        file: path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| path.display().to_string()),
        speed_hz: a.speed_hz,
        top_order: ((top_hz / a.speed_hz).floor() as u32).min((a.samples_per_rev / 2 - 1) as u32),
        samples_per_rev: a.samples_per_rev,
        blocks: a.blocks.into_iter().map(|b| b.sa).collect(),
    })
}

/// Feature records of every block of `sb` for one gear.
pub fn block_features(
    sb: &ShaftBlocks,
    gear: &GearRef,
    shaft_teeth: &[u32],
    params: &FeatureParams,
) -> Result<Vec<Features>> {
    sb.blocks
        .iter()
        .enumerate()
        .map(|(i, sa)| {
            Features::compute(sa, gear, shaft_teeth, params)
                .context_with(|| format!("{} block {i}, gear {gear}", sb.file))
        })
        .collect()
}

/// The calibration method named as on the CLI (`leave-one-out`, `in-sample`,
/// `leave-one-file-out`).
pub fn calibration(name: &str) -> Result<CalibrationMethod> {
    match name {
        "leave-one-out" => Ok(CalibrationMethod::LeaveOneOut),
        "in-sample" => Ok(CalibrationMethod::InSample),
        "leave-one-file-out" => Ok(CalibrationMethod::LeaveOneGroupOut),
        other => Err(Error::Invalid(format!(
            "calibration must be leave-one-out, in-sample or leave-one-file-out, got {other:?}"
        ))),
    }
}

/// What to fit (the options of `gearlab fit`).
#[derive(Debug, Clone, PartialEq)]
pub struct FitOptions {
    /// Vibration channel (`None`: the rig's default).
    pub channel: Option<String>,
    /// Shafts to fit (empty: every shaft of the rig).
    pub shafts: Vec<String>,
    /// Revolutions per synchronous average.
    pub revs_per_block: usize,
    /// Calibration of the σ scale.
    pub calibration: CalibrationMethod,
    /// Highest order of the sensitive HI (`None`: the measured content's top).
    pub bandwidth_orders: Option<u32>,
}

/// Fits the traditional and the sensitive HI of every gear of the chosen shafts on healthy
/// files, as `gearlab fit` does; `rig_path` is recorded in the provenance.
pub fn fit_files(
    rig: Rig,
    rig_path: &str,
    healthy: &[PathBuf],
    o: &FitOptions,
) -> Result<ModelSet> {
    if o.revs_per_block == 0 {
        return Err(Error::Invalid("revs_per_block must be at least 1".into()));
    }
    if healthy.is_empty() {
        return Err(Error::Invalid("no healthy files given".into()));
    }
    let shafts = if o.shafts.is_empty() {
        rig.shafts.keys().cloned().collect()
    } else {
        for s in &o.shafts {
            if !rig.shafts.contains_key(s) {
                return Err(Error::Invalid(format!(
                    "rig {} has no shaft {s:?} (shafts: {})",
                    rig.name,
                    rig.shafts.keys().cloned().collect::<Vec<_>>().join(", ")
                )));
            }
        }
        o.shafts.clone()
    };
    let channel = match &o.channel {
        Some(c) => c.clone(),
        None => rig
            .default_channel_name()
            .ok_or_else(|| {
                Error::Invalid(format!(
                    "rig {} has no default channel: give channel=",
                    rig.name
                ))
            })?
            .to_string(),
    };
    let mut by_gear: Vec<Vec<Features>> = Vec::new();
    let mut groups_by_gear: Vec<Vec<String>> = Vec::new();
    let mut setups = BTreeMap::new();
    let mut baselines = BTreeMap::new();
    for shaft in &shafts {
        let teeth = rig
            .shafts
            .get(shaft)
            .map(|s| s.gear_teeth.clone())
            .unwrap_or_default();
        let mut per_file = Vec::new();
        let mut spr = None;
        for f in healthy {
            let sb = shaft_blocks(f, &rig, shaft, Some(&channel), o.revs_per_block, spr)?;
            spr = Some(sb.samples_per_rev);
            per_file.push(sb);
        }
        let top = per_file.iter().map(|s| s.top_order).min().unwrap_or(0);
        let bw = o.bandwidth_orders.unwrap_or(top);
        for &z in &teeth {
            let gear = gear_ref(&rig, shaft, z);
            let params = FeatureParams {
                bandwidth_orders: Some(bw),
                ..FeatureParams::default()
            };
            let mut recs = Vec::new();
            let mut groups = Vec::new();
            for sb in &per_file {
                let r = block_features(sb, &gear, &teeth, &params)?;
                groups.extend(std::iter::repeat_n(sb.file.clone(), r.len()));
                recs.extend(r);
            }
            groups_by_gear.push(groups);
            baselines.insert(
                format!("{shaft}/{}", gear.gear),
                EnsembleBaseline::fit(&recs)?,
            );
            by_gear.push(recs);
        }
        setups.insert(
            shaft.clone(),
            ShaftSetup {
                samples_per_rev: spr.unwrap_or(0),
                bandwidth_orders: bw,
                gear_teeth: teeth,
                training_speed_hz: per_file.iter().map(|s| s.speed_hz).fold(None, |r, v| {
                    Some(r.map_or([v, v], |[lo, hi]: [f64; 2]| [lo.min(v), hi.max(v)]))
                }),
            },
        );
    }
    let his: [&dyn HealthIndicator; 2] = [&TraditionalHi, &SensitiveHi::default()];
    let mut models = Vec::new();
    for (recs, groups) in by_gear.iter().zip(&groups_by_gear) {
        for hi in his {
            models.push(
                hi.fit_grouped(recs, o.calibration, Some(groups))
                    .context_with(|| format!("fitting the {} HI", hi.name()))?,
            );
        }
    }
    let mut set = ModelSet::from_models(models);
    let prov = Provenance {
        rig,
        rig_path: rig_path.to_string(),
        channel,
        revs_per_block: o.revs_per_block,
        shafts: setups,
        healthy_files: healthy.iter().map(|p| p.display().to_string()).collect(),
        baselines,
    };
    set.provenance = serde_json::to_value(&prov)
        .map_err(|e| Error::Invalid(format!("cannot record the provenance: {e}")))?;
    Ok(set)
}

/// One scored block of one gear (a row of `gearlab score`).
#[derive(Debug, Clone, PartialEq)]
pub struct ScoreRow {
    /// The file, as given.
    pub file: String,
    /// Block index.
    pub block: usize,
    /// Shaft name.
    pub shaft: String,
    /// Gear name (`z<teeth>`).
    pub gear: String,
    /// Teeth of the gear.
    pub teeth: u32,
    /// Traditional HI, σ.
    pub traditional_hi_sigma: Option<f64>,
    /// Sensitive HI, σ.
    pub sensitive_hi_sigma: Option<f64>,
    /// Calibration of those σ.
    pub calibration: Option<&'static str>,
    /// The features shown by `gearlab score` (every feature with `all_features`).
    pub features: BTreeMap<String, f64>,
    /// Mean shaft speed of the file, rev/s.
    pub speed_hz: f64,
}

fn shown(f: &Features, all: bool) -> BTreeMap<String, f64> {
    f.names
        .iter()
        .zip(&f.values)
        .filter(|(n, _)| all || !n.starts_with("seg") || n.ends_with(".rms"))
        .map(|(n, v)| (n.clone(), *v))
        .collect()
}

/// Scores the features of one record with the model of its gear, adding NA4/NB4 against the
/// model's baseline to `feats`. Returns (traditional σ, sensitive σ, calibration).
pub fn score_features(
    set: &ModelSet,
    baseline: Option<&EnsembleBaseline>,
    f: &Features,
    feats: &mut BTreeMap<String, f64>,
) -> Result<(Option<f64>, Option<f64>, Option<&'static str>)> {
    let scores = set.score(f)?;
    let get = |hi: &str| scores.iter().find(|s| s.hi == hi);
    let trad = get("traditional");
    let sens = get("sensitive");
    if let Some(base) = baseline {
        if let Ok(v) = base.na4(f) {
            feats.insert("res.na4".into(), v);
        }
        if let Ok(v) = base.nb4(f) {
            feats.insert("nb.nb4".into(), v);
        }
    }
    Ok((
        trad.map(|s| s.sigma),
        sens.map(|s| s.sigma),
        trad.or(sens).map(|s| s.calibration.name()),
    ))
}

/// Scores files with a model set, as `gearlab score` does (`rig`: read the files with this rig
/// instead of the model's).
pub fn score_files(
    set: &ModelSet,
    files: &[PathBuf],
    rig: Option<&Rig>,
    all_features: bool,
) -> Result<Vec<ScoreRow>> {
    let prov = Provenance::of(set)?;
    let rig = rig.unwrap_or(&prov.rig);
    let mut rows = Vec::new();
    for file in files {
        for (shaft, setup) in &prov.shafts {
            let sb = shaft_blocks(
                file,
                rig,
                shaft,
                Some(&prov.channel),
                prov.revs_per_block,
                Some(setup.samples_per_rev),
            )?;
            let teeth = rig
                .shafts
                .get(shaft)
                .map(|s| s.gear_teeth.clone())
                .ok_or_else(|| Error::Invalid(format!("rig {} has no shaft {shaft}", rig.name)))?;
            for &z in &teeth {
                let gear = gear_ref(rig, shaft, z);
                let model = set
                    .models
                    .iter()
                    .find(|m| m.gear.shaft == *shaft && m.gear.gear == gear.gear)
                    .or_else(|| set.models.iter().find(|m| m.gear.shaft == *shaft))
                    .ok_or_else(|| Error::Invalid(format!("no model for shaft {shaft}")))?;
                let recs = block_features(&sb, &gear, &teeth, &model.params)?;
                let baseline = prov.baselines.get(&format!("{shaft}/{}", gear.gear));
                for (b, f) in recs.iter().enumerate() {
                    let mut feats = shown(f, all_features);
                    let (trad, sens, cal) = score_features(set, baseline, f, &mut feats)
                        .context_with(|| format!("{} block {b}", sb.file))?;
                    rows.push(ScoreRow {
                        file: file.display().to_string(),
                        block: b,
                        shaft: shaft.clone(),
                        gear: gear.gear.clone(),
                        teeth: z,
                        traditional_hi_sigma: trad,
                        sensitive_hi_sigma: sens,
                        calibration: cal,
                        features: feats,
                        speed_hz: sb.speed_hz,
                    });
                }
            }
        }
    }
    Ok(rows)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn calibration_names_are_the_cli_ones() {
        assert_eq!(
            calibration("leave-one-file-out").unwrap(),
            CalibrationMethod::LeaveOneGroupOut
        );
        assert!(calibration("loo").is_err());
        assert_eq!(gear_name(24), "z24");
    }
}
