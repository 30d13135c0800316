//! `gearlab score --model MODEL.json FILE… [--json]`: scores new measurements with fitted models,
//! one row per file, block and gear, both HIs in σ of the model's calibration. Every gear of the
//! model is scored (localisation: a tooth fault moves its own gear's indicator most).

use std::collections::BTreeMap;
use std::path::PathBuf;

use anyhow::{Context, anyhow};
use health_indicator::{Features, ModelSet};
use serde_json::json;

use crate::cmd::Ctx;
use crate::cmd::fit::{Provenance, ShaftBlocks, block_features, gear_ref, load_rig, shaft_blocks};
use crate::output::Report;

/// Arguments of `gearlab score`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Fitted models (from `gearlab fit`).
    #[arg(long)]
    pub model: PathBuf,
    /// Measurements to score.
    #[arg(required = true)]
    pub files: Vec<PathBuf>,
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

/// Relative margin around the training speeds within which a file's speed raises no warning.
pub const SPEED_MARGIN: f64 = 0.05;

/// A warning when the file's shaft speed lies outside the training speeds (± [`SPEED_MARGIN`]):
/// the features are in orders, but the spectral content and the noise floor of a gearbox change
/// with speed, so σ against a calibration made at another speed is not a health statement.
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

/// Runs the subcommand.
pub fn run(args: Args, ctx: &Ctx) -> anyhow::Result<Report> {
    let set = ModelSet::load(&args.model)?;
    let prov: Provenance = serde_json::from_value(set.provenance.clone()).with_context(|| {
        format!(
            "{}: no fit provenance (rig, channel, shafts); was it written by `gearlab fit`?",
            args.model.display()
        )
    })?;
    let rig = match &args.rig {
        Some(p) => load_rig(p)?,
        None => prov.rig.clone(),
    };
    let mut rows = Vec::new();
    let mut text =
        String::from("file                           block shaft    gear   trad σ    sens σ\n");
    let mut per_file_gear: BTreeMap<(String, String), Vec<f64>> = BTreeMap::new();
    let mut warnings = Vec::new();
    for file in &args.files {
        for (shaft, setup) in &prov.shafts {
            if !ctx.json {
                eprintln!("score: {} on shaft {shaft}", file.display());
            }
            let sb = shaft_blocks(
                file,
                &rig,
                shaft,
                Some(&prov.channel),
                prov.revs_per_block,
                Some(setup.samples_per_rev),
            )?;
            if let Some(w) = speed_warning(&sb, shaft, setup.training_speed_hz) {
                if !ctx.json {
                    eprintln!("score: warning: {w}");
                }
                warnings.push(w);
            }
            let teeth = rig
                .shafts
                .get(shaft)
                .map(|s| s.gear_teeth.clone())
                .ok_or_else(|| anyhow!("rig {} has no shaft {shaft}", rig.name))?;
            for &z in &teeth {
                let gear = gear_ref(&rig, shaft, z);
                // The model of this gear fixes the extraction parameters.
                let model = set
                    .models
                    .iter()
                    .find(|m| m.gear.shaft == *shaft && m.gear.gear == gear.gear)
                    .or_else(|| set.models.iter().find(|m| m.gear.shaft == *shaft))
                    .ok_or_else(|| {
                        anyhow!("{}: no model for shaft {shaft}", args.model.display())
                    })?;
                let params = model.params.clone();
                let recs = block_features(&sb, &gear, &teeth, &params)?;
                let baseline = prov.baselines.get(&format!("{shaft}/{}", gear.gear));
                for (b, f) in recs.iter().enumerate() {
                    let scores = set
                        .score(f)
                        .with_context(|| format!("{} block {b}", sb.file))?;
                    let get = |hi: &str| scores.iter().find(|s| s.hi == hi);
                    let trad = get("traditional");
                    let sens = get("sensitive");
                    let mut feats = shown(f, args.all_features);
                    if let Some(base) = baseline {
                        if let Ok(v) = base.na4(f) {
                            feats.insert("res.na4".into(), v);
                        }
                        if let Ok(v) = base.nb4(f) {
                            feats.insert("nb.nb4".into(), v);
                        }
                    }
                    rows.push(json!({
                        "file": file.display().to_string(),
                        "block": b,
                        "shaft": shaft,
                        "gear": gear.gear,
                        "teeth": z,
                        "traditional_hi_sigma": trad.map(|s| s.sigma),
                        "sensitive_hi_sigma": sens.map(|s| s.sigma),
                        "calibration": trad.or(sens).map(|s| s.calibration.name()),
                        "features": feats,
                    }));
                    text.push_str(&format!(
                        "{:30} {:5} {:8} {:5} {:8.2}  {:8.2}\n",
                        sb.file,
                        b,
                        shaft,
                        gear.gear,
                        trad.map_or(f64::NAN, |s| s.sigma),
                        sens.map_or(f64::NAN, |s| s.sigma)
                    ));
                    if let Some(s) = sens {
                        per_file_gear
                            .entry((sb.file.clone(), format!("{shaft}/{}", gear.gear)))
                            .or_default()
                            .push(s.sigma);
                    }
                }
            }
        }
    }
    // Localisation summary: per file, the gear with the highest median sensitive σ.
    let mut localisation = Vec::new();
    let mut files: Vec<&String> = per_file_gear.keys().map(|(f, _)| f).collect();
    files.dedup();
    for file in files {
        let mut best: Option<(String, f64)> = None;
        for ((f, g), s) in &per_file_gear {
            if f != file {
                continue;
            }
            let med = health_indicator::eval::median(s);
            if best.as_ref().is_none_or(|b| med > b.1) {
                best = Some((g.clone(), med));
            }
        }
        if let Some((g, med)) = best {
            text.push_str(&format!(
                "{file}: largest median sensitive HI on {g} ({med:.2}σ)\n"
            ));
            localisation.push(json!({"file": file, "gear": g, "median_sensitive_hi_sigma": med}));
        }
    }
    Ok(Report::new(
        json!({ "results": rows, "localisation": localisation, "warnings": warnings }),
        text,
    ))
}
