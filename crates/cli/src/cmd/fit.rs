//! `gearlab fit --rig RIG [--channel NAME] --healthy FILE… --out MODEL.json`: fits the
//! traditional and the sensitive HI of every gear of the rig on healthy measurements.
//!
//! Each file goes through the order-tracking pipeline once per shaft (tachometer → angular
//! resampling → synchronous averages of `--revs-per-block` revolutions); every block of every
//! shaft gives one feature record per gear on that shaft. The model file holds, per gear, both
//! fitted HIs (with their calibration) and the provenance needed to score new files the same way:
//! the rig, the channel, the block length, and per shaft the samples per revolution and the
//! bandwidth in orders.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::{Context, anyhow, bail};
use health_indicator::{
    CalibrationMethod, EnsembleBaseline, FeatureParams, Features, GearRef, HealthIndicator,
    ModelSet, SensitiveHi, TraditionalHi,
};
use order_tracking::{AnalysisOptions, Rig, analyze, read_measurement};
use serde::{Deserialize, Serialize};
use serde_json::json;

use crate::cmd::Ctx;
use crate::output::{Report, write_json};

/// Calibration of the σ scale.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Calibration {
    /// Each training record scored by a model fitted without it (honest σ; the default).
    LeaveOneOut,
    /// Training records scored by the model fitted on all of them (σ too small).
    InSample,
    /// Each training file scored by a model fitted without it (also file-to-file variation).
    LeaveOneFileOut,
}

impl From<Calibration> for CalibrationMethod {
    fn from(c: Calibration) -> Self {
        match c {
            Calibration::LeaveOneOut => CalibrationMethod::LeaveOneOut,
            Calibration::InSample => CalibrationMethod::InSample,
            Calibration::LeaveOneFileOut => CalibrationMethod::LeaveOneGroupOut,
        }
    }
}

/// Arguments of `gearlab fit`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Rig description (TOML, e.g. configs/phm09-helical.toml).
    #[arg(long)]
    pub rig: PathBuf,
    /// Vibration channel (default: the rig's default channel).
    #[arg(long)]
    pub channel: Option<String>,
    /// Healthy measurements (text, zip, WAV, gearlab records).
    #[arg(long, num_args = 1.., required = true)]
    pub healthy: Vec<PathBuf>,
    /// Where to write the fitted models (JSON).
    #[arg(long)]
    pub out: PathBuf,
    /// Shafts to fit (repeatable; default: every shaft of the rig).
    #[arg(long)]
    pub shaft: Vec<String>,
    /// Revolutions per synchronous average (one feature record per block).
    #[arg(long, default_value_t = 4)]
    pub revs_per_block: usize,
    /// Calibration of the σ scale.
    #[arg(long, value_enum, default_value = "leave-one-out")]
    pub calibration: Calibration,
    /// Highest order used by the sensitive HI (default: the measured content's top, i.e. the
    /// anti-alias cut-off or the Nyquist frequency over the shaft speed, lowest over the files).
    #[arg(long)]
    pub bandwidth_orders: Option<u32>,
}

/// How one shaft was analysed, so that new files are analysed the same way.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ShaftSetup {
    /// Samples per revolution of the SA.
    pub samples_per_rev: usize,
    /// Bandwidth of the sensitive HI in orders.
    pub bandwidth_orders: u32,
    /// Teeth of the gears on the shaft.
    pub gear_teeth: Vec<u32>,
    /// Lowest and highest mean speed of the shaft over the healthy training files, rev/s
    /// (absent in models written before it was recorded).
    #[serde(default)]
    pub training_speed_hz: Option<[f64; 2]>,
}

/// What `fit` records in the model file besides the models.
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

/// The SAs of one file on one shaft.
pub struct ShaftBlocks {
    /// File name (for reports and group splits).
    pub file: String,
    /// Mean shaft speed (rev/s).
    pub speed_hz: f64,
    /// Highest order with measured content (anti-alias cut-off or Nyquist over speed).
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

/// Runs the pipeline on one file for one shaft.
pub fn shaft_blocks(
    path: &Path,
    rig: &Rig,
    shaft: &str,
    channel: Option<&str>,
    revs_per_block: usize,
    samples_per_rev: Option<usize>,
) -> anyhow::Result<ShaftBlocks> {
    let m = read_measurement(path, rig).with_context(|| format!("reading {}", path.display()))?;
    let opts = AnalysisOptions {
        shaft: Some(shaft.to_string()),
        channel: channel.map(String::from),
        revs_per_block: Some(revs_per_block),
        samples_per_rev,
        ..AnalysisOptions::default()
    };
    let a = analyze(&m, rig, &opts)
        .with_context(|| format!("analysing {} on shaft {shaft}", path.display()))?;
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
) -> anyhow::Result<Vec<Features>> {
    sb.blocks
        .iter()
        .enumerate()
        .map(|(i, sa)| {
            Features::compute(sa, gear, shaft_teeth, params)
                .with_context(|| format!("{} block {i}, gear {gear}", sb.file))
        })
        .collect()
}

/// Loads a rig, with the file name in errors.
pub fn load_rig(path: &Path) -> anyhow::Result<Rig> {
    Rig::load(path).with_context(|| format!("loading rig {}", path.display()))
}

/// The shafts to use: `wanted` (checked against the rig) or every shaft.
pub fn shafts_of(rig: &Rig, wanted: &[String]) -> anyhow::Result<Vec<String>> {
    if wanted.is_empty() {
        return Ok(rig.shafts.keys().cloned().collect());
    }
    for s in wanted {
        if !rig.shafts.contains_key(s) {
            bail!(
                "rig {} has no shaft {s:?} (shafts: {})",
                rig.name,
                rig.shafts.keys().cloned().collect::<Vec<_>>().join(", ")
            );
        }
    }
    Ok(wanted.to_vec())
}

fn say(ctx: &Ctx, msg: &str) {
    if !ctx.json {
        eprintln!("{msg}");
    }
}

/// Runs the subcommand.
pub fn run(args: Args, ctx: &Ctx) -> anyhow::Result<Report> {
    let rig = load_rig(&args.rig)?;
    let shafts = shafts_of(&rig, &args.shaft)?;
    if args.revs_per_block == 0 {
        bail!("--revs-per-block must be at least 1");
    }
    let channel = match &args.channel {
        Some(c) => c.clone(),
        None => rig
            .default_channel_name()
            .ok_or_else(|| anyhow!("rig {} has no default channel: give --channel", rig.name))?
            .to_string(),
    };
    let mut by_gear: Vec<Vec<Features>> = Vec::new();
    let mut groups_by_gear: Vec<Vec<String>> = Vec::new();
    let mut setups = BTreeMap::new();
    let mut baselines = BTreeMap::new();
    let mut summary = Vec::new();
    for shaft in &shafts {
        let teeth = rig.shafts[shaft].gear_teeth.clone();
        let mut per_file = Vec::new();
        let mut spr = None;
        for f in &args.healthy {
            say(ctx, &format!("fit: {} on shaft {shaft}", f.display()));
            let sb = shaft_blocks(f, &rig, shaft, Some(&channel), args.revs_per_block, spr)?;
            spr = Some(sb.samples_per_rev);
            per_file.push(sb);
        }
        let top = per_file.iter().map(|s| s.top_order).min().unwrap_or(0);
        let bw = args.bandwidth_orders.unwrap_or(top);
        let samples_per_rev = spr.unwrap_or(0);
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
            let speeds: Vec<f64> = per_file.iter().map(|s| s.speed_hz).collect();
            summary.push(json!({
                "shaft": shaft, "gear": gear.gear, "teeth": z, "records": recs.len(),
                "speed_hz": speeds,
                "bandwidth_orders": bw, "samples_per_rev": samples_per_rev,
            }));
            by_gear.push(recs);
        }
        setups.insert(
            shaft.clone(),
            ShaftSetup {
                samples_per_rev,
                bandwidth_orders: bw,
                gear_teeth: teeth,
                training_speed_hz: per_file.iter().map(|s| s.speed_hz).fold(None, |r, v| {
                    Some(r.map_or([v, v], |[lo, hi]: [f64; 2]| [lo.min(v), hi.max(v)]))
                }),
            },
        );
    }
    let his: [&dyn HealthIndicator; 2] = [&TraditionalHi, &SensitiveHi::default()];
    let cal: CalibrationMethod = args.calibration.into();
    let mut models = Vec::new();
    for (recs, groups) in by_gear.iter().zip(&groups_by_gear) {
        for hi in his {
            let m = hi
                .fit_grouped(recs, cal, Some(groups))
                .with_context(|| format!("fitting the {} HI", hi.name()))?;
            models.push(m);
        }
    }
    let mut set = ModelSet::from_models(models);
    let prov = Provenance {
        rig,
        rig_path: args.rig.display().to_string(),
        channel,
        revs_per_block: args.revs_per_block,
        shafts: setups,
        healthy_files: args
            .healthy
            .iter()
            .map(|p| p.display().to_string())
            .collect(),
        baselines,
    };
    set.provenance = serde_json::to_value(&prov)?;
    let value: serde_json::Value = serde_json::from_str(&set.to_json()?)?;
    write_json(&args.out, &value)?;
    let models: Vec<serde_json::Value> = set
        .models
        .iter()
        .map(|m| {
            json!({
                "shaft": m.gear.shaft, "gear": m.gear.gear, "teeth": m.gear.teeth,
                "hi": m.hi.name(), "n_train": m.n_train, "features": m.layout.names.len(),
                "hi_features": m.layout.groups.len(),
                "calibration": m.calibration.method.name(),
                "calibration_mean": m.calibration.mean, "calibration_std": m.calibration.std,
            })
        })
        .collect();
    let mut text = format!(
        "fitted {} models on {} healthy files -> {}\n",
        set.models.len(),
        args.healthy.len(),
        args.out.display()
    );
    for m in &set.models {
        text.push_str(&format!(
            "  {:8} {:5} {:12} {:4} records, {:3} HI features, {} σ = {:.4} (mean {:.4})\n",
            m.gear.shaft,
            m.gear.gear,
            m.hi.name(),
            m.n_train,
            m.layout.groups.len(),
            m.calibration.method.name(),
            m.calibration.std,
            m.calibration.mean
        ));
    }
    Ok(Report::new(
        json!({ "out": args.out.display().to_string(), "gears": summary, "models": models }),
        text,
    ))
}
