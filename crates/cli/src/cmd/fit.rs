//! `gearlab fit --rig RIG [--channel NAME] (--healthy FILE… | --manifest FILE.csv) --out
//! MODEL.json`: fits the HIs of every gear of the rig on healthy measurements, one healthy
//! reference per operating-condition label and speed group (the manifest's `condition` column;
//! files named with `--healthy` share the label `default`).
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
use health_indicator::condition::DEFAULT_CONDITION;
use health_indicator::localise::shaft_order_features;
use health_indicator::{
    CalibrationMethod, EnsembleBaseline, Expect, FeatureParams, Features, FileRecords, GearRef,
    ManifestNeeds, Role, ShaftRecords, fit_set, image_periods, parse_manifest,
};
use order_tracking::{AnalysisOptions, Rig, analyze, read_measurement};
use serde::{Deserialize, Serialize};
use serde_json::json;

use crate::cmd::Ctx;
use crate::output::{Report, write_json};
use health_indicator::ModelSet;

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
    /// Healthy measurements (text, zip, WAV, gearlab records), label `default`.
    #[arg(long, num_args = 1.., required_unless_present = "manifest")]
    pub healthy: Vec<PathBuf>,
    /// CSV manifest of healthy files: header `path,condition` (paths relative to the manifest).
    #[arg(long, conflicts_with = "healthy")]
    pub manifest: Option<PathBuf>,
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
    /// The condition label of each training file (same order; absent in older models).
    #[serde(default)]
    pub conditions: Vec<String>,
    /// NA4/NB4 ensemble baselines per gear (`shaft/gear`).
    pub baselines: BTreeMap<String, EnsembleBaseline>,
}

/// The SAs of one file on one shaft.
#[derive(Debug, Clone)]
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

/// A file to analyse, with its manifest labels.
#[derive(Debug, Clone)]
pub struct Input {
    /// The file (resolved against the manifest's folder).
    pub path: PathBuf,
    /// Condition label.
    pub label: String,
    /// Health state (manifests with a `state` column).
    pub state: Option<String>,
    /// Training or test (manifests with a `split` column).
    pub role: Option<Role>,
    /// Expected diagnosis (manifests with an `expect` column).
    pub expect: Option<Expect>,
}

/// Files given on the command line: label [`DEFAULT_CONDITION`].
pub fn plain_inputs(files: &[PathBuf]) -> Vec<Input> {
    files
        .iter()
        .map(|p| Input {
            path: p.clone(),
            label: DEFAULT_CONDITION.to_string(),
            state: None,
            role: None,
            expect: None,
        })
        .collect()
}

/// Reads a manifest; paths are resolved against its folder; a file listed twice is refused.
pub fn manifest_inputs(path: &Path, needs: ManifestNeeds) -> anyhow::Result<Vec<Input>> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("reading manifest {}", path.display()))?;
    let rows =
        parse_manifest(&text, needs).with_context(|| format!("manifest {}", path.display()))?;
    let base = path.parent().unwrap_or(Path::new("."));
    let mut out: Vec<Input> = Vec::with_capacity(rows.len());
    for r in rows {
        let p = base.join(&r.path);
        if out.iter().any(|i| i.path == p) {
            bail!(
                "manifest {} row {}, column `path`: {} is listed twice",
                path.display(),
                r.line,
                p.display()
            );
        }
        out.push(Input {
            path: p,
            label: r.condition,
            state: r.state,
            role: r.role,
            expect: r.expect,
        });
    }
    Ok(out)
}

/// File name used in reports and as the file's identity in a fit.
pub fn file_name(path: &Path) -> String {
    path.file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| path.display().to_string())
}

/// Every shaft of one file, analysed once; `spr` fixes (or, when absent, records) the samples
/// per revolution of each shaft.
pub fn analyse_file(
    path: &Path,
    rig: &Rig,
    shafts: &[String],
    channel: &str,
    revs_per_block: usize,
    spr: &mut BTreeMap<String, usize>,
) -> anyhow::Result<Vec<(String, ShaftBlocks)>> {
    let mut out = Vec::with_capacity(shafts.len());
    for shaft in shafts {
        let sb = shaft_blocks(
            path,
            rig,
            shaft,
            Some(channel),
            revs_per_block,
            spr.get(shaft).copied(),
        )?;
        spr.entry(shaft.clone()).or_insert(sb.samples_per_rev);
        out.push((shaft.clone(), sb));
    }
    Ok(out)
}

/// The feature records of one analysed file: per shaft, every gear's block features and the
/// shaft-order features, with the bandwidth `bw[shaft]`.
pub fn file_records(
    label: &str,
    analysed: &[(String, ShaftBlocks)],
    rig: &Rig,
    bw: &BTreeMap<String, u32>,
) -> anyhow::Result<FileRecords> {
    let mut shafts = Vec::with_capacity(analysed.len());
    let mut file = String::new();
    for (shaft, sb) in analysed {
        file.clone_from(&sb.file);
        let teeth = rig
            .shafts
            .get(shaft)
            .map(|s| s.gear_teeth.clone())
            .ok_or_else(|| anyhow!("rig {} has no shaft {shaft}", rig.name))?;
        let params = FeatureParams {
            bandwidth_orders: bw.get(shaft).copied(),
            ..FeatureParams::default()
        };
        let mut gears = Vec::with_capacity(teeth.len());
        for &z in &teeth {
            let gear = gear_ref(rig, shaft, z);
            gears.push((z, block_features(sb, &gear, &teeth, &params)?));
        }
        let orders = sb
            .blocks
            .iter()
            .map(|sa| shaft_order_features(sa, &rig.name, shaft))
            .collect::<Result<Vec<_>, _>>()
            .with_context(|| format!("{}: shaft orders on {shaft}", sb.file))?;
        let ratio = rig.shafts[shaft].ratio_to_tach;
        let others: Vec<f64> = rig
            .shafts
            .iter()
            .filter(|(k, _)| *k != shaft)
            .map(|(_, s)| s.ratio_to_tach)
            .collect();
        shafts.push(ShaftRecords {
            shaft: shaft.clone(),
            speed_hz: sb.speed_hz,
            gears,
            orders,
            image_periods: image_periods(ratio, &others),
        });
    }
    Ok(FileRecords {
        file,
        label: label.to_string(),
        shafts,
    })
}

/// Lowest top order per shaft over analysed files (the default bandwidth).
pub fn top_orders<'a>(
    analysed: impl IntoIterator<Item = &'a Vec<(String, ShaftBlocks)>>,
) -> BTreeMap<String, u32> {
    let mut bw: BTreeMap<String, u32> = BTreeMap::new();
    for a in analysed {
        for (shaft, sb) in a {
            let e = bw.entry(shaft.clone()).or_insert(sb.top_order);
            *e = (*e).min(sb.top_order);
        }
    }
    bw
}

/// The channel to use: `wanted` or the rig's default.
pub fn channel_of(rig: &Rig, wanted: Option<&str>) -> anyhow::Result<String> {
    match wanted {
        Some(c) => Ok(c.to_string()),
        None => Ok(rig
            .default_channel_name()
            .ok_or_else(|| anyhow!("rig {} has no default channel: give --channel", rig.name))?
            .to_string()),
    }
}

/// Fits the model set on analysed healthy files (label per file) and builds its provenance.
#[allow(clippy::too_many_arguments)]
pub fn fit_analysed(
    rig: &Rig,
    rig_path: &Path,
    channel: &str,
    revs_per_block: usize,
    inputs: &[Input],
    analysed: &[Vec<(String, ShaftBlocks)>],
    bandwidth_orders: Option<u32>,
    calibration: CalibrationMethod,
) -> anyhow::Result<(ModelSet, Provenance)> {
    let mut bw = top_orders(analysed);
    if let Some(b) = bandwidth_orders {
        bw.values_mut().for_each(|v| *v = b);
    }
    let files = inputs
        .iter()
        .zip(analysed)
        .map(|(i, a)| file_records(&i.label, a, rig, &bw))
        .collect::<anyhow::Result<Vec<_>>>()?;
    let mut names: Vec<&String> = files.iter().map(|f| &f.file).collect();
    names.sort();
    if let Some(w) = names.windows(2).find(|w| w[0] == w[1]) {
        bail!(
            "two training files are named {} (file names identify files in the model)",
            w[0]
        );
    }
    let mut set = fit_set(&files, calibration).context("fitting the healthy references")?;
    let mut setups = BTreeMap::new();
    let mut baselines = BTreeMap::new();
    for (si, (shaft, sb0)) in analysed
        .first()
        .map(Vec::as_slice)
        .unwrap_or(&[])
        .iter()
        .enumerate()
    {
        let teeth = rig.shafts[shaft].gear_teeth.clone();
        for (gi, &z) in teeth.iter().enumerate() {
            let recs: Vec<Features> = files
                .iter()
                .filter_map(|f| f.shafts.get(si))
                .filter_map(|s| s.gears.get(gi))
                .flat_map(|g| g.1.iter().cloned())
                .collect();
            baselines.insert(
                format!("{shaft}/{}", gear_name(z)),
                EnsembleBaseline::fit(&recs)?,
            );
        }
        let speeds = analysed
            .iter()
            .filter_map(|a| a.get(si))
            .map(|(_, s)| s.speed_hz);
        setups.insert(
            shaft.clone(),
            ShaftSetup {
                samples_per_rev: sb0.samples_per_rev,
                bandwidth_orders: bw.get(shaft).copied().unwrap_or(0),
                gear_teeth: teeth,
                training_speed_hz: speeds.fold(None, |r, v| {
                    Some(r.map_or([v, v], |[lo, hi]: [f64; 2]| [lo.min(v), hi.max(v)]))
                }),
            },
        );
    }
    let prov = Provenance {
        rig: rig.clone(),
        rig_path: rig_path.display().to_string(),
        channel: channel.to_string(),
        revs_per_block,
        shafts: setups,
        healthy_files: inputs
            .iter()
            .map(|i| i.path.display().to_string())
            .collect(),
        conditions: inputs.iter().map(|i| i.label.clone()).collect(),
        baselines,
    };
    set.provenance = serde_json::to_value(&prov)?;
    Ok((set, prov))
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
    let channel = channel_of(&rig, args.channel.as_deref())?;
    let inputs = match &args.manifest {
        Some(m) => manifest_inputs(m, ManifestNeeds::default())?,
        None => plain_inputs(&args.healthy),
    };
    let mut spr = BTreeMap::new();
    let mut analysed = Vec::with_capacity(inputs.len());
    for i in &inputs {
        say(ctx, &format!("fit: {} ({})", i.path.display(), i.label));
        analysed.push(analyse_file(
            &i.path,
            &rig,
            &shafts,
            &channel,
            args.revs_per_block,
            &mut spr,
        )?);
    }
    let (set, _) = fit_analysed(
        &rig,
        &args.rig,
        &channel,
        args.revs_per_block,
        &inputs,
        &analysed,
        args.bandwidth_orders,
        args.calibration.into(),
    )?;
    let value: serde_json::Value = serde_json::from_str(&set.to_json()?)?;
    write_json(&args.out, &value)?;
    let models: Vec<serde_json::Value> = set.models.iter().map(model_summary).collect();
    let mut text = format!(
        "fitted {} models on {} healthy files -> {}\n",
        set.models.len(),
        inputs.len(),
        args.out.display()
    );
    for m in &set.models {
        let cond = m
            .condition
            .as_ref()
            .map(|c| format!("{} @ {:.2} Hz ({} files)", c.label, c.speed_hz, c.n_files))
            .unwrap_or_default();
        let fc = m
            .file_calibration
            .as_ref()
            .map(|c| {
                format!(
                    "file σ {:.3} ({}, {} files)",
                    c.std,
                    c.method(),
                    c.n_training_files
                )
            })
            .unwrap_or_default();
        text.push_str(&format!(
            "  {:8} {:12} {:12} {:28} {:4} records, {} σ = {:.4}; {}\n",
            m.gear.shaft,
            m.gear.gear,
            m.hi.name(),
            cond,
            m.n_train,
            m.calibration.method.name(),
            m.calibration.std,
            fc
        ));
    }
    Ok(Report::new(
        json!({ "out": args.out.display().to_string(), "labels": set.labels(), "models": models }),
        text,
    ))
}

/// One model's summary for reports.
pub fn model_summary(m: &health_indicator::Model) -> serde_json::Value {
    json!({
        "shaft": m.gear.shaft, "gear": m.gear.gear, "teeth": m.gear.teeth,
        "hi": m.hi.name(), "n_train": m.n_train, "features": m.layout.names.len(),
        "hi_features": m.layout.groups.len(),
        "condition": m.condition,
        "calibration": m.calibration.method.name(),
        "calibration_mean": m.calibration.mean, "calibration_std": m.calibration.std,
        "file_calibration": m.file_calibration,
        "file_calibration_method": m.file_calibration.as_ref().map(|c| c.method()),
        "n_training_files": m.file_calibration.as_ref().map(|c| c.n_training_files),
    })
}
