//! Health models on files, as `gearlab fit` and `gearlab score` run them. The glue is
//! gear-experiment's [`gear_experiment::health`] (the CLI calls the same functions), so a model
//! fitted here equals the CLI's and either side scores the other's files; this module adds only
//! the array entry points (`fit_sa`, scoring SAs given as arrays).

use std::path::PathBuf;

use health_indicator::condition::DEFAULT_CONDITION;
use health_indicator::localise::shaft_order_features;
use health_indicator::{
    CalibrationMethod, EnsembleBaseline, FeatureParams, Features, FileRecords, GearRef, ModelSet,
    ShaftRecords, fit_set,
};
use order_tracking::Rig;

pub use gear_experiment::health::{
    FitOptions, Input, Provenance, ScoreRow, calibration, check_model, fit_inputs, gear_name,
    manifest_inputs, plain_inputs, recording_json, recording_verdicts, score_channels,
    score_inputs, score_paths, score_report, score_rows, shown_features,
};

use crate::error::{Context, Result};

/// Scores files with a model set, as `gearlab score FILE…` does (`rig`: read the files with
/// this rig instead of the model's): one row per file, shaft, gear and block.
pub fn score_files(
    set: &ModelSet,
    files: &[PathBuf],
    rig: Option<&Rig>,
    all_features: bool,
) -> Result<Vec<ScoreRow>> {
    let prov = Provenance::of(set, "the model")?;
    let scored = score_paths(set, &prov, files, rig)?;
    Ok(scored
        .iter()
        .flat_map(|s| score_rows(s, &prov, all_features))
        .collect())
}

/// How `fit_sa` labels its SAs: the shaft they belong to and, for a fit equal to `gearlab
/// fit`, the shaft speed and the image periods of its own orders.
#[derive(Debug, Clone, PartialEq)]
pub struct SaSource<'a> {
    /// Rig name recorded in the gear references.
    pub rig: &'a str,
    /// Shaft name.
    pub shaft: &'a str,
    /// Mean shaft speed, rev/s (`None`: a block-level fit without operating condition).
    pub speed_hz: Option<f64>,
    /// Condition label (with `speed_hz`).
    pub condition: &'a str,
    /// Image periods of the shaft (`health_indicator::image_periods`; with `speed_hz`).
    pub image_periods: Vec<u32>,
}

impl Default for SaSource<'_> {
    fn default() -> Self {
        Self {
            rig: "arrays",
            shaft: "shaft",
            speed_hz: None,
            condition: DEFAULT_CONDITION,
            image_periods: Vec::new(),
        }
    }
}

/// Fits the models of one gear on healthy SAs (one per block; `groups[k]`: the file of block
/// `k`, needed by leave-one-file-out calibration). With a speed, the set is what `gearlab fit`
/// fits for that gear from the same blocks (every HI, one reference of label `condition`,
/// file calibration, the shaft-order HI of the shaft); without one, the traditional and the
/// sensitive HI with block calibration only.
pub fn fit_sa(
    blocks: &[Vec<f64>],
    teeth: u32,
    shaft_teeth: &[u32],
    bandwidth_orders: Option<u32>,
    cal: CalibrationMethod,
    groups: Option<&[String]>,
    src: &SaSource<'_>,
) -> Result<ModelSet> {
    let gear = GearRef::new(src.rig, src.shaft, &gear_name(teeth), teeth);
    let params = FeatureParams {
        bandwidth_orders,
        ..FeatureParams::default()
    };
    let recs = blocks
        .iter()
        .enumerate()
        .map(|(i, b)| {
            Features::compute(b, &gear, shaft_teeth, &params).context_with(|| format!("block {i}"))
        })
        .collect::<Result<Vec<_>>>()?;
    let mut set = match src.speed_hz {
        None => {
            use health_indicator::{HealthIndicator, SensitiveHi, TraditionalHi};
            let his: [&dyn HealthIndicator; 2] = [&TraditionalHi, &SensitiveHi::default()];
            let mut models = Vec::new();
            for hi in his {
                models.push(hi.fit_grouped(&recs, cal, groups)?);
            }
            ModelSet::from_models(models)
        }
        Some(speed_hz) => {
            // One file per group, in order of first appearance (one file without groups).
            let mut names: Vec<String> = Vec::new();
            let group_of = |k: usize| {
                groups
                    .and_then(|g| g.get(k))
                    .cloned()
                    .unwrap_or_else(|| "sa".into())
            };
            for k in 0..blocks.len() {
                let g = group_of(k);
                if !names.contains(&g) {
                    names.push(g);
                }
            }
            let mut files = Vec::with_capacity(names.len());
            for name in &names {
                let mine: Vec<usize> = (0..blocks.len())
                    .filter(|&k| group_of(k) == *name)
                    .collect();
                let orders = mine
                    .iter()
                    .map(|&k| shaft_order_features(&blocks[k], src.rig, src.shaft))
                    .collect::<health_indicator::Result<Vec<_>>>()?;
                files.push(FileRecords {
                    file: name.clone(),
                    label: src.condition.to_string(),
                    shafts: vec![ShaftRecords {
                        shaft: src.shaft.to_string(),
                        speed_hz,
                        gears: vec![(teeth, mine.iter().map(|&k| recs[k].clone()).collect())],
                        orders,
                        image_periods: src.image_periods.clone(),
                    }],
                });
            }
            fit_set(&files, cal)?
        }
    };
    let base = EnsembleBaseline::fit(&recs)?;
    set.provenance = serde_json::json!({
        "baselines": { format!("{}/{}", src.shaft, gear.gear): base },
    });
    Ok(set)
}

/// (traditional σ, sensitive σ, own-orders σ, block calibration) of one record.
pub type BlockSigmas = (Option<f64>, Option<f64>, Option<f64>, Option<String>);

/// Scores the features of one record with the models of its gear, adding NA4/NB4 against the
/// model's baseline to `feats`. Returns (traditional σ, sensitive σ, own-orders σ, block
/// calibration).
pub fn score_features(set: &ModelSet, f: &Features) -> Result<BlockSigmas> {
    let scores = set.score(f)?;
    let get = |hi: &str| scores.iter().find(|s| s.hi == hi);
    let (trad, sens, own) = (get("traditional"), get("sensitive"), get("own"));
    Ok((
        trad.map(|s| s.sigma),
        sens.map(|s| s.sigma),
        own.map(|s| s.sigma),
        trad.or(sens).map(|s| s.calibration.name().to_string()),
    ))
}
