//! `gearlab score --model MODEL.json (FILE… | --manifest FILE.csv) [--json]`: scores new
//! measurements with fitted models. Each file is scored against the healthy reference of its
//! condition label (manifest `condition` column) and nearest trained speed; one row per file,
//! block and gear (block σ), one `indicators` entry per file, shaft and gear (file σ, with the
//! training files behind it), and one `localisation` entry per file: alarm, kind (`healthy`,
//! `gear`, `other`) and the named gear (rule in `docs/detector.md`).

use std::path::PathBuf;

use anyhow::bail;
use serde_json::json;

use crate::cmd::Ctx;
use crate::cmd::fit::{Input, load_rig};
use crate::output::Report;

// The glue lives in gear-experiment (shared with the Python bindings).
use gear_experiment::health::{
    Provenance, check_model_labels, check_same_gearbox, load_model, recording_verdicts,
    rig_warnings, score_channels, score_inputs,
};
use gear_experiment::health::{recording_json, score_file, score_report};

/// Arguments of `gearlab score`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Fitted models (from `gearlab fit`). Repeatable, one model file per channel (each
    /// fitted on its own `--channel`): every file is then scored with each, and `localisation`
    /// holds one verdict per file from all the channels (`docs/detector.md` §10), with each
    /// channel's own report under `channels`.
    #[arg(long, required = true)]
    pub model: Vec<PathBuf>,
    /// Measurements to score (condition label: the model's only label, or `default`).
    #[arg(required_unless_present = "manifest")]
    pub files: Vec<PathBuf>,
    /// CSV manifest: header `path,condition` (paths relative to the manifest).
    #[arg(long, conflicts_with = "files")]
    pub manifest: Option<PathBuf>,
    /// Rig to read the files with (default: the rig recorded in the model).
    #[arg(long)]
    pub rig: Option<PathBuf>,
    /// Include every feature (also each segment's spectral energies) in the output.
    #[arg(long)]
    pub all_features: bool,
}

/// Runs the subcommand.
pub fn run(args: Args, ctx: &Ctx) -> anyhow::Result<Report> {
    match args.model.as_slice() {
        [one] => run_one(&args, one, ctx),
        _ => run_channels(&args, ctx),
    }
}

/// The inputs of `score`: the manifest's, or the plain files with the model's only label.
fn inputs_of(args: &Args, set: &health_indicator::ModelSet) -> anyhow::Result<Vec<Input>> {
    if args.manifest.is_none() {
        gear_experiment::health::check_exist(&args.files, "FILE")
            .map_err(crate::cmd::fit::flag_error)?;
    }
    Ok(score_inputs(set, &args.files, args.manifest.as_deref())?)
}

/// Several models, one per channel: each channel scored on its own, one verdict per file.
fn run_channels(args: &Args, ctx: &Ctx) -> anyhow::Result<Report> {
    let mut loaded = Vec::with_capacity(args.model.len());
    for path in &args.model {
        let (set, prov) = load_model(path)?;
        if loaded
            .iter()
            .any(|(_, p): &(_, Provenance)| p.channel == prov.channel)
        {
            bail!(
                "--model {}: a second model of channel {} (give one model per channel)",
                path.display(),
                prov.channel
            );
        }
        loaded.push((set, prov));
    }
    let rig = match &args.rig {
        Some(p) => Some((load_rig(p)?, p.display().to_string())),
        None => None,
    };
    let inputs = inputs_of(args, &loaded[0].0)?;
    let models: Vec<_> = loaded.iter().map(|(s, p)| (s, p)).collect();
    let per = score_channels(
        &models,
        rig.as_ref().map(|(r, o)| (r, o.as_str())),
        &inputs,
        |i, channel| {
            if !ctx.json {
                eprintln!("score: {} ({}, {channel})", i.path.display(), i.label);
            }
        },
    )?;
    let mut warnings = Vec::new();
    let mut reports = Vec::with_capacity(per.len());
    for c in &per {
        warnings.extend(c.rig_warnings.iter().cloned());
        let (mut value, _) = score_report(&c.scored, &c.provenance, args.all_features);
        if let Some(w) = value.as_object_mut().and_then(|o| o.remove("warnings")) {
            warnings.extend(
                w.as_array()
                    .into_iter()
                    .flatten()
                    .filter_map(|w| w.as_str().map(|w| format!("{}: {w}", c.channel))),
            );
        }
        reports.push((c.channel.clone(), value));
    }
    let mut localisation = Vec::new();
    let mut text = String::new();
    for (rec, input) in recording_verdicts(&per, &inputs)?.iter().zip(&inputs) {
        let file = input.path.display().to_string();
        let mut j = recording_json(rec, &input.label);
        j["file"] = json!(file);
        localisation.push(j);
        let l = &rec.verdict;
        let named = match (&l.shaft, l.teeth) {
            (Some(sh), Some(z)) => format!(" {sh}/{z}"),
            _ => String::new(),
        };
        text.push_str(&format!(
            "{file}: alarm {} kind {}{named} (largest {:.2}σ over {} channels, threshold {:.2}σ; decided by {})\n",
            l.alarm,
            l.kind.name(),
            l.sigma,
            rec.channels.len(),
            l.threshold,
            rec.channel.as_deref().unwrap_or("-"),
        ));
    }
    let mut channels = serde_json::Map::new();
    for (c, v) in reports {
        channels.insert(c, v);
    }
    Ok(Report::new(
        json!({
            "localisation": localisation, "channels": channels,
            "coexisting_weight": health_indicator::RECORDING_COEXISTING_WEIGHT,
            "false_alarm_rate": health_indicator::FALSE_ALARM_RATE,
        }),
        text,
    )
    .with_warnings(warnings))
}

/// One model: the per-file report.
fn run_one(args: &Args, model: &std::path::Path, ctx: &Ctx) -> anyhow::Result<Report> {
    let (set, prov) = load_model(model)?;
    let (rig, rig_origin) = match &args.rig {
        Some(p) => (load_rig(p)?, p.display().to_string()),
        None => (
            prov.rig.clone(),
            format!("{} (recorded in the model)", prov.rig_path),
        ),
    };
    let mut warnings = rig_warnings(&rig, &rig_origin);
    let inputs = inputs_of(args, &set)?;
    check_model_labels(&inputs, &set).map_err(|e| match e {
        gear_experiment::Error::Input { message, .. } => match &args.manifest {
            Some(m) => anyhow::anyhow!("manifest {}: {message}", m.display()),
            None => anyhow::anyhow!("{}: {message}", model.display()),
        },
        other => other.into(),
    })?;
    if args.rig.is_some() {
        let shafts: Vec<String> = prov.shafts.keys().cloned().collect();
        check_same_gearbox(&prov.rig, &rig, &shafts, &rig_origin)?;
    }
    let mut scored = Vec::with_capacity(inputs.len());
    for i in &inputs {
        if !ctx.json {
            eprintln!("score: {} ({})", i.path.display(), i.label);
        }
        scored.push(score_file(&set, &prov, &rig, i, None)?);
    }
    let (mut value, text) = score_report(&scored, &prov, args.all_features);
    // the per-file warnings join the rig's in the report's list (stderr and `warnings`)
    if let Some(w) = value.as_object_mut().and_then(|o| o.remove("warnings")) {
        warnings.extend(
            w.as_array()
                .into_iter()
                .flatten()
                .filter_map(|w| w.as_str().map(String::from)),
        );
    }
    Ok(Report::new(value, text).with_warnings(warnings))
}
