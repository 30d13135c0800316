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

use std::path::PathBuf;

use health_indicator::{CalibrationMethod, ManifestNeeds};
use serde_json::json;

use crate::cmd::Ctx;
use crate::output::{Report, write_json};

// The glue lives in gear-experiment (shared with the Python bindings); re-exported for the
// other subcommands.
use gear_experiment::health::{FitOptions, fit_inputs};
pub use gear_experiment::health::{
    Input, ShaftBlocks, block_features, file_name, gear_ref, load_rig, manifest_inputs,
    plain_inputs, shaft_blocks,
};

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

fn say(ctx: &Ctx, msg: &str) {
    if !ctx.json {
        eprintln!("{msg}");
    }
}

/// Runs the subcommand.
pub fn run(args: Args, ctx: &Ctx) -> anyhow::Result<Report> {
    let rig = load_rig(&args.rig)?;
    let inputs = match &args.manifest {
        Some(m) => manifest_inputs(m, ManifestNeeds::default())?,
        None => {
            // every file checked before any is read (the Python API keeps the reader's OSError)
            gear_experiment::health::check_distinct(&args.healthy, "healthy")
                .and_then(|()| gear_experiment::health::check_exist(&args.healthy, "healthy"))
                .map_err(flag_error)?;
            plain_inputs(&args.healthy)
        }
    };
    let opts = FitOptions {
        channel: args.channel.clone(),
        shafts: args.shaft.clone(),
        revs_per_block: args.revs_per_block,
        calibration: args.calibration.into(),
        bandwidth_orders: args.bandwidth_orders,
    };
    let fitted = fit_inputs(&rig, &args.rig, &inputs, &opts, |i| {
        say(ctx, &format!("fit: {} ({})", i.path.display(), i.label));
    })
    .map_err(flag_error)?;
    let set = fitted.set;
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
    )
    .with_warnings(fitted.warnings))
}

/// A library error with its input key spelled as the command-line option (`healthy` →
/// `--healthy`, `bandwidth_orders` → `--bandwidth-orders`).
pub fn flag_error(e: gear_experiment::Error) -> anyhow::Error {
    match e {
        gear_experiment::Error::Input { key, message }
            if key.chars().all(|c| c.is_ascii_lowercase() || c == '_') =>
        {
            anyhow::anyhow!("--{}: {message}", key.replace('_', "-"))
        }
        other => other.into(),
    }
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
