//! `gearlab score --model MODEL.json (FILE… | --manifest FILE.csv) [--json]`: scores new
//! measurements with fitted models. Each file is scored against the healthy reference of its
//! condition label (manifest `condition` column) and nearest trained speed; one row per file,
//! block and gear (block σ), one `indicators` entry per file, shaft and gear (file σ, with the
//! training files behind it), and one `localisation` entry per file: alarm, kind (`healthy`,
//! `gear`, `other`) and the named gear (rule in `docs/detector.md`).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use health_indicator::condition::DEFAULT_CONDITION;
use health_indicator::{
    Features, FileDiagnosis, FileRecords, Localisation, ManifestNeeds, ModelSet, diagnose,
};
use order_tracking::Rig;
use serde_json::json;

use crate::cmd::Ctx;
use crate::cmd::fit::{
    Input, Provenance, ShaftBlocks, analyse_file, file_records, load_rig, manifest_inputs,
    plain_inputs,
};
use crate::output::Report;

/// Arguments of `gearlab score`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Fitted models (from `gearlab fit`).
    #[arg(long)]
    pub model: PathBuf,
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

fn shown(f: &Features, all: bool) -> BTreeMap<String, f64> {
    f.names
        .iter()
        .zip(&f.values)
        .filter(|(n, _)| all || !n.starts_with("seg") || n.ends_with(".rms"))
        .map(|(n, v)| (n.clone(), *v))
        .collect()
}

/// Relative margin around the training speeds of a version-1 model (no conditions) within
/// which a file's speed raises no warning.
pub const SPEED_MARGIN: f64 = health_indicator::condition::SPEED_MARGIN;

/// A warning when the file's shaft speed lies outside the training speeds (± [`SPEED_MARGIN`])
/// of a model without operating conditions.
fn speed_warning(sb: &ShaftBlocks, shaft: &str, training: Option<[f64; 2]>) -> Option<String> {
    let [lo, hi] = training?;
    let v = sb.speed_hz;
    (v < lo * (1.0 - SPEED_MARGIN) || v > hi * (1.0 + SPEED_MARGIN)).then(|| {
        format!(
            "{}: shaft {shaft} runs at {v:.3} Hz, outside the training speeds {lo:.3}..{hi:.3} Hz \
             (± {:.0} %); its σ values compare against a calibration made at another speed",
            sb.file,
            SPEED_MARGIN * 100.0
        )
    })
}

/// The label of files named on the command line: the model's only label, else `default`.
fn plain_label(set: &ModelSet) -> anyhow::Result<String> {
    let labels = set.labels();
    match labels.len() {
        0 => Ok(DEFAULT_CONDITION.to_string()),
        1 => Ok(labels[0].clone()),
        _ => bail!(
            "the model holds references for conditions {}: give the files' conditions with \
             --manifest",
            labels.join(", ")
        ),
    }
}

/// One analysed and diagnosed file.
pub struct Scored {
    /// The input.
    pub input: Input,
    /// Its records.
    pub records: FileRecords,
    /// Its diagnosis.
    pub diagnosis: FileDiagnosis,
}

/// Analyses and diagnoses one file with a fitted set.
pub fn score_file(
    set: &ModelSet,
    prov: &Provenance,
    rig: &Rig,
    input: &Input,
    analysed: Option<&[(String, ShaftBlocks)]>,
) -> anyhow::Result<Scored> {
    let shafts: Vec<String> = prov.shafts.keys().cloned().collect();
    let owned;
    let analysed = match analysed {
        Some(a) => a,
        None => {
            let mut spr = prov
                .shafts
                .iter()
                .map(|(k, s)| (k.clone(), s.samples_per_rev))
                .collect();
            owned = analyse_file(
                &input.path,
                rig,
                &shafts,
                &prov.channel,
                prov.revs_per_block,
                &mut spr,
            )?;
            &owned
        }
    };
    let bw = prov
        .shafts
        .iter()
        .map(|(k, s)| (k.clone(), s.bandwidth_orders))
        .collect();
    let records = file_records(&input.label, analysed, rig, &bw)?;
    let mut diagnosis =
        diagnose(set, &records).with_context(|| format!("scoring {}", input.path.display()))?;
    if set.labels().is_empty() {
        for (shaft, sb) in analysed {
            let setup = prov.shafts.get(shaft).and_then(|s| s.training_speed_hz);
            if let Some(w) = speed_warning(sb, shaft, setup) {
                diagnosis.warnings.push(w);
            }
        }
    }
    Ok(Scored {
        input: input.clone(),
        records,
        diagnosis,
    })
}

/// The JSON of one localisation.
pub fn localisation_json(l: &Localisation, condition: &str) -> serde_json::Value {
    json!({
        "file": l.file, "alarm": l.alarm, "kind": l.kind.name(), "shaft": l.shaft,
        "teeth": l.teeth, "sigma": l.sigma, "gear_sigma": l.gear_sigma,
        "other_sigma": l.other_sigma,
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
        for sr in &s.records.shafts {
            for (z, recs) in &sr.gears {
                let find = |hi: &str| {
                    d.indicators.iter().find(|i| {
                        i.indicator.shaft == sr.shaft
                            && i.indicator.teeth == Some(*z)
                            && i.indicator.hi == hi
                    })
                };
                let (trad, sens, own) = (find("traditional"), find("sensitive"), find("own"));
                let images = find("images");
                let gear = recs
                    .first()
                    .map(|r| r.gear.gear.clone())
                    .unwrap_or_default();
                let baseline = prov.baselines.get(&format!("{}/{gear}", sr.shaft));
                for (b, f) in recs.iter().enumerate() {
                    let at = |i: Option<&health_indicator::FileIndicator>| {
                        i.and_then(|i| i.block_sigmas.get(b).copied())
                    };
                    let mut feats = shown(f, all_features);
                    if let Some(base) = baseline {
                        if let Ok(v) = base.na4(f) {
                            feats.insert("res.na4".into(), v);
                        }
                        if let Ok(v) = base.nb4(f) {
                            feats.insert("nb.nb4".into(), v);
                        }
                    }
                    rows.push(json!({
                        "file": file, "block": b, "shaft": sr.shaft, "gear": gear, "teeth": z,
                        "traditional_hi_sigma": at(trad), "sensitive_hi_sigma": at(sens),
                        "own_hi_sigma": at(own),
                        "calibration": trad.or(sens).map(|i| i.block_calibration.clone()),
                        "features": feats,
                    }));
                    text.push_str(&format!(
                        "{:30} {:5} {:8} {:5} {:8.2}  {:8.2}\n",
                        s.records.file,
                        b,
                        sr.shaft,
                        gear,
                        at(trad).unwrap_or(f64::NAN),
                        at(sens).unwrap_or(f64::NAN)
                    ));
                }
                let mut entry = json!({"file": file, "shaft": sr.shaft, "gear": gear, "teeth": z});
                for i in [trad, sens, own, images].into_iter().flatten() {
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
        text.push_str(&format!(
            "{}: alarm {} kind {}{named} (largest {:.2}σ; gear evidence {}; other {:.2}σ)\n",
            s.records.file,
            l.alarm,
            l.kind.name(),
            l.sigma,
            l.gear_sigma.map_or("-".into(), |g| format!("{g:.2}σ")),
            l.other_sigma
        ));
        warnings.extend(d.warnings.iter().cloned());
    }
    (
        json!({
            "results": rows, "indicators": indicators, "localisation": localisation,
            "warnings": warnings, "alarm_sigma": health_indicator::ALARM_SIGMA,
        }),
        text,
    )
}

/// Loads a model set and its provenance.
pub fn load_model(path: &Path) -> anyhow::Result<(ModelSet, Provenance)> {
    let set = ModelSet::load(path)?;
    let prov: Provenance = serde_json::from_value(set.provenance.clone()).with_context(|| {
        format!(
            "{}: no fit provenance (rig, channel, shafts); was it written by `gearlab fit`?",
            path.display()
        )
    })?;
    Ok((set, prov))
}

/// Runs the subcommand.
pub fn run(args: Args, ctx: &Ctx) -> anyhow::Result<Report> {
    let (set, prov) = load_model(&args.model)?;
    let rig = match &args.rig {
        Some(p) => load_rig(p)?,
        None => prov.rig.clone(),
    };
    let inputs = match &args.manifest {
        Some(m) => manifest_inputs(m, ManifestNeeds::default())?,
        None => {
            let label = plain_label(&set)?;
            let mut v = plain_inputs(&args.files);
            v.iter_mut().for_each(|i| i.label.clone_from(&label));
            v
        }
    };
    let mut scored = Vec::with_capacity(inputs.len());
    for i in &inputs {
        if !ctx.json {
            eprintln!("score: {} ({})", i.path.display(), i.label);
        }
        scored.push(score_file(&set, &prov, &rig, i, None)?);
    }
    let (value, text) = report(&scored, &prov, args.all_features);
    if !ctx.json {
        for w in value["warnings"].as_array().into_iter().flatten() {
            eprintln!("score: warning: {}", w.as_str().unwrap_or_default());
        }
    }
    Ok(Report::new(value, text))
}
