//! `gearlab score --model MODEL.json (FILE… | --manifest FILE.csv) [--json]`: scores new
//! measurements with fitted models. Each file is scored against the healthy reference of its
//! condition label (manifest `condition` column) and nearest trained speed; one row per file,
//! block and gear (block σ), one `indicators` entry per file, shaft and gear (file σ, with the
//! training files behind it), and one `localisation` entry per file: alarm, kind (`healthy`,
//! `gear`, `other`) and the named gear (rule in `docs/detector.md`).

use std::path::PathBuf;

use anyhow::bail;
use health_indicator::{Localisation, ManifestNeeds, RecordingLocalisation, diagnose_recording};
use serde_json::json;

use crate::cmd::Ctx;
use crate::cmd::fit::{Input, load_rig, manifest_inputs, plain_inputs};
use crate::output::Report;

// The glue lives in gear-experiment (shared with the Python bindings).
use gear_experiment::health::{Provenance, load_model, plain_label, rig_warnings, score_rows};
pub use gear_experiment::health::{Scored, score_file};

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

/// The JSON of one localisation.
pub fn localisation_json(l: &Localisation, condition: &str) -> serde_json::Value {
    json!({
        "file": l.file, "alarm": l.alarm, "kind": l.kind.name(), "shaft": l.shaft,
        "teeth": l.teeth, "sigma": l.sigma, "threshold": l.threshold,
        "gear_sigma": l.gear_sigma, "other_sigma": l.other_sigma,
        "evidence_ratio": l.evidence_ratio,
        "other_anomalies": l.other_anomalies.iter().map(|i| json!({
            "shaft": i.shaft, "teeth": i.teeth, "hi": i.hi, "sigma": i.sigma,
        })).collect::<Vec<_>>(),
        "candidate_shaft": l.candidate.as_ref().map(|c| c.0.clone()),
        "candidate_teeth": l.candidate.as_ref().map(|c| c.1),
        "condition": condition,
    })
}

/// Rows, indicators and localisation of scored files, as JSON and text.
pub fn report(
    scored: &[Scored],
    prov: &Provenance,
    all_features: bool,
) -> (serde_json::Value, String) {
    let mut rows = Vec::new();
    let mut indicators = Vec::new();
    let mut localisation = Vec::new();
    let mut warnings = Vec::new();
    let mut text =
        String::from("file                           block shaft    gear   trad σ    sens σ\n");
    for s in scored {
        let d = &s.diagnosis;
        let file = s.input.path.display().to_string();
        for r in score_rows(s, prov, all_features) {
            rows.push(json!({
                "file": r.file, "block": r.block, "shaft": r.shaft, "gear": r.gear,
                "teeth": r.teeth, "traditional_hi_sigma": r.traditional_hi_sigma,
                "sensitive_hi_sigma": r.sensitive_hi_sigma, "own_hi_sigma": r.own_hi_sigma,
                "calibration": r.calibration, "features": r.features,
            }));
            text.push_str(&format!(
                "{:30} {:5} {:8} {:5} {:8.2}  {:8.2}\n",
                s.records.file,
                r.block,
                r.shaft,
                r.gear,
                r.traditional_hi_sigma.unwrap_or(f64::NAN),
                r.sensitive_hi_sigma.unwrap_or(f64::NAN)
            ));
        }
        for sr in &s.records.shafts {
            for (z, recs) in &sr.gears {
                let find = |hi: &str| d.gear_indicator(&sr.shaft, *z, hi);
                let gear = recs
                    .first()
                    .map(|r| r.gear.gear.clone())
                    .unwrap_or_default();
                let mut entry = json!({"file": file, "shaft": sr.shaft, "gear": gear, "teeth": z});
                for i in ["traditional", "sensitive", "own", "images"]
                    .into_iter()
                    .filter_map(find)
                {
                    entry[i.indicator.hi.as_str()] = json!({
                        "sigma": i.indicator.sigma, "calibration": i.calibration,
                        "n_training_files": i.n_training_files,
                        "reference_speed_hz": i.reference_speed_hz,
                    });
                }
                indicators.push(entry);
            }
            if let Some(i) = d
                .indicators
                .iter()
                .find(|i| i.indicator.shaft == sr.shaft && i.indicator.hi == "shaft_orders")
            {
                indicators.push(json!({
                    "file": file, "shaft": sr.shaft, "gear": "shaft_orders",
                    "shaft_orders": {
                        "sigma": i.indicator.sigma, "calibration": i.calibration,
                        "n_training_files": i.n_training_files,
                        "reference_speed_hz": i.reference_speed_hz,
                    }
                }));
            }
        }
        let l = &d.localisation;
        let mut lj = localisation_json(l, &s.input.label);
        lj["file"] = json!(file);
        localisation.push(lj);
        let named = match (&l.shaft, l.teeth) {
            (Some(sh), Some(z)) => format!(" {sh}/{z}"),
            _ => String::new(),
        };
        let also = if l.other_anomalies.is_empty() {
            String::new()
        } else {
            let list: Vec<String> = l
                .other_anomalies
                .iter()
                .map(|i| match i.teeth {
                    Some(z) => format!("{}/{z} {} {:.1}σ", i.shaft, i.hi, i.sigma),
                    None => format!("{} {} {:.1}σ", i.shaft, i.hi, i.sigma),
                })
                .collect();
            format!("; other anomalies: {}", list.join(", "))
        };
        text.push_str(&format!(
            "{}: alarm {} kind {}{named} (largest {:.2}σ; gear evidence {}; other {:.2}σ{also})\n",
            s.records.file,
            l.alarm,
            l.kind.name(),
            l.sigma,
            l.gear_sigma.map_or("-".into(), |g| format!("{g:.2}σ")),
            l.other_sigma
        ));
        warnings.extend(s.warnings());
    }
    (
        json!({
            "results": rows, "indicators": indicators, "localisation": localisation,
            "warnings": warnings, "false_alarm_rate": health_indicator::FALSE_ALARM_RATE,
        }),
        text,
    )
}

/// The JSON of one per-recording verdict: the verdict's localisation, the deciding channel
/// and every channel's localisation under the recording's threshold.
pub fn recording_json(r: &RecordingLocalisation, condition: &str) -> serde_json::Value {
    let mut j = localisation_json(&r.verdict, condition);
    j["deciding_channel"] = json!(r.channel);
    j["channels"] = json!(
        r.channels
            .iter()
            .map(|c| {
                let mut cj = localisation_json(&c.localisation, condition);
                cj["channel"] = json!(c.channel);
                cj
            })
            .collect::<Vec<_>>()
    );
    j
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
    Ok(match &args.manifest {
        Some(m) => {
            let inputs = manifest_inputs(m, ManifestNeeds::default())?;
            gear_experiment::health::check_model_labels(&inputs, set).map_err(|e| match e {
                gear_experiment::Error::Input { message, .. } => {
                    anyhow::anyhow!("manifest {}: {message}", m.display())
                }
                other => other.into(),
            })?;
            inputs
        }
        None => {
            gear_experiment::health::check_exist(&args.files, "FILE")
                .map_err(crate::cmd::fit::flag_error)?;
            let label = plain_label(set)?;
            let mut v = plain_inputs(&args.files);
            v.iter_mut().for_each(|i| i.label.clone_from(&label));
            v
        }
    })
}

/// Several models, one per channel: each channel scored on its own, one verdict per file.
fn run_channels(args: &Args, ctx: &Ctx) -> anyhow::Result<Report> {
    let mut per: Vec<(String, Vec<Scored>, serde_json::Value)> = Vec::new();
    let mut warnings = Vec::new();
    let mut inputs: Option<Vec<Input>> = None;
    for path in &args.model {
        let (set, prov) = load_model(path)?;
        if per.iter().any(|(c, _, _)| *c == prov.channel) {
            bail!(
                "--model {}: a second model of channel {} (give one model per channel)",
                path.display(),
                prov.channel
            );
        }
        let (rig, rig_origin) = match &args.rig {
            Some(p) => (load_rig(p)?, p.display().to_string()),
            None => (
                prov.rig.clone(),
                format!("{} (recorded in the model)", prov.rig_path),
            ),
        };
        warnings.extend(rig_warnings(&rig, &rig_origin));
        let ins = match &inputs {
            Some(v) => v.clone(),
            None => inputs_of(args, &set)?,
        };
        let mut scored = Vec::with_capacity(ins.len());
        for i in &ins {
            if !ctx.json {
                eprintln!(
                    "score: {} ({}, {})",
                    i.path.display(),
                    i.label,
                    prov.channel
                );
            }
            scored.push(score_file(&set, &prov, &rig, i, None)?);
        }
        let (mut value, _) = report(&scored, &prov, args.all_features);
        if let Some(w) = value.as_object_mut().and_then(|o| o.remove("warnings")) {
            warnings.extend(
                w.as_array()
                    .into_iter()
                    .flatten()
                    .filter_map(|w| w.as_str().map(|w| format!("{}: {w}", prov.channel))),
            );
        }
        inputs = Some(ins);
        per.push((prov.channel.clone(), scored, value));
    }
    let inputs = inputs.unwrap_or_default();
    let mut localisation = Vec::new();
    let mut text = String::new();
    for (k, input) in inputs.iter().enumerate() {
        let file = input.path.display().to_string();
        let diag: Vec<(String, &health_indicator::FileDiagnosis)> = per
            .iter()
            .filter_map(|(c, sc, _)| sc.get(k).map(|s| (c.clone(), &s.diagnosis)))
            .collect();
        let rec = diagnose_recording(&file, &diag)?;
        let mut j = recording_json(&rec, &input.label);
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
    for (c, _, v) in per {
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
    let mut scored = Vec::with_capacity(inputs.len());
    for i in &inputs {
        if !ctx.json {
            eprintln!("score: {} ({})", i.path.display(), i.label);
        }
        scored.push(score_file(&set, &prov, &rig, i, None)?);
    }
    let (mut value, text) = report(&scored, &prov, args.all_features);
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
