//! `gearlab evaluate --rig RIG --healthy FILE… --state NAME=FILE[,FILE…]… [--out DIR]`: the
//! paper's evaluation protocol on a labelled set, for both HIs.
//!
//! Healthy blocks are split between training and test — by file (`--split files`, the
//! default: blocks of one recording never sit on both sides), by block (`--split records`, the
//! paper's 90/10), or leave-one-file-out with the test scores pooled over the folds
//! (`--split file-folds`). Test records are standardised with the training statistics; the HI
//! is given in σ of the calibration (leave-one-out by default). Per state: n, mean, spread and
//! median of the HI in σ, detection rates at 3σ and 6σ, ROC AUC against the healthy test set.
//! Writes `evaluation.csv`, `evaluation.json` and a plot like the paper's fig. 11.
//!
//! With `--manifest FILE.csv` (header `path,condition,state` and optionally `split` =
//! `train`/`test` and `expect` = `healthy`/`other`/`gear`/`SHAFT/TEETH`) the evaluation is
//! file-level and condition-aware: one model set is fitted on the healthy training files (one
//! reference per condition label and speed group, as `fit --manifest`), every test file is
//! scored and localised as `score --manifest` does, and per state the table gives the AUC of
//! the evaluated gear's HI against the held-out healthy blocks (flagged when below 0.5), the
//! median file σ, the alarm rate (on held-out healthy files: the false-alarm rate) and the
//! localisation accuracy against `expect`; per state, condition and speed a cell table; and
//! the gear-evidence AUC of the files expected to be gear faults against those expected
//! `other`. Writes `evaluation.json` and `files.csv`.

use std::path::{Path, PathBuf};

use anyhow::{Context, anyhow, bail};
use health_indicator::eval::{
    FileOutcome, SplitIndices, evaluate_split, group_folds, split_groups, split_records, summarise,
};
use health_indicator::{
    FeatureParams, Features, HealthIndicator, SensitiveHi, StateSummary, TraditionalHi,
};
use serde_json::json;

use crate::cmd::Ctx;
use crate::cmd::fit::{
    Calibration, ShaftBlocks, block_features, file_name, gear_ref, load_rig, shaft_blocks,
};
use crate::output::{Report, plot_in};
use crate::plot::{Panel, Series, draw};
use gear_experiment::OutDir;
use gear_experiment::file_eval::{
    ChannelEvaluation, ManifestEvalOptions, ManifestPlan, evaluate_channel, evaluate_recordings,
    plan_manifest,
};

/// How healthy blocks are split.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum SplitArg {
    /// Whole files to test (a seeded draw of `--test-fraction` of the files, at least one).
    Files,
    /// Individual blocks (the paper's 90/10; blocks of one file on both sides).
    Records,
    /// Leave one file out in turn; test scores pooled over the folds.
    FileFolds,
}

/// Arguments of `gearlab evaluate`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Rig description (TOML).
    #[arg(long)]
    pub rig: PathBuf,
    /// Vibration channel (default: the rig's default channel). Repeatable with `--manifest`:
    /// each channel is evaluated on its own, and a per-recording verdict from all of them
    /// (one localisation per file, `docs/detector.md` §10) is added.
    #[arg(long)]
    pub channel: Vec<String>,
    /// Shaft whose gears are evaluated (default: the rig's default shaft).
    #[arg(long)]
    pub shaft: Option<String>,
    /// Teeth of the gear to evaluate (repeatable; default: every gear on the shaft).
    #[arg(long)]
    pub gear: Vec<u32>,
    /// Healthy measurements.
    #[arg(long, num_args = 1.., required_unless_present = "manifest")]
    pub healthy: Vec<PathBuf>,
    /// A labelled state: `NAME=FILE[,FILE…]` (repeatable).
    #[arg(long = "state", required_unless_present = "manifest")]
    pub states: Vec<String>,
    /// CSV manifest `path,condition,state[,split][,expect]` (paths relative to it): the
    /// file-level, condition-aware evaluation.
    #[arg(long, conflicts_with_all = ["healthy", "states"])]
    pub manifest: Option<PathBuf>,
    /// HI evaluated per state in the manifest evaluation (`sensitive`, `own`, `traditional`).
    #[arg(long, default_value = "sensitive")]
    pub hi: String,
    /// Split of the healthy blocks.
    #[arg(long, value_enum, default_value = "files")]
    pub split: SplitArg,
    /// Fraction of healthy files (or blocks) held out for testing.
    #[arg(long, default_value_t = 0.1)]
    pub test_fraction: f64,
    /// Seed of the split.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Calibration of the σ scale.
    #[arg(long, value_enum, default_value = "leave-one-out")]
    pub calibration: Calibration,
    /// Revolutions per synchronous average.
    #[arg(long, default_value_t = 4)]
    pub revs_per_block: usize,
    /// Highest order used by the sensitive HI (default: the measured content's top).
    #[arg(long)]
    pub bandwidth_orders: Option<u32>,
    /// Output folder.
    #[arg(long, default_value = "evaluation")]
    pub out: PathBuf,
    /// Plot format: png (default), svg, or both.
    #[arg(long, default_value = "png")]
    pub format: String,
}

fn parse_state(s: &str) -> anyhow::Result<(String, Vec<PathBuf>)> {
    let (name, files) = s
        .split_once('=')
        .ok_or_else(|| anyhow!("--state {s:?}: expected NAME=FILE[,FILE…]"))?;
    let files: Vec<PathBuf> = files
        .split(',')
        .filter(|f| !f.is_empty())
        .map(PathBuf::from)
        .collect();
    if name.is_empty() || files.is_empty() || name == "healthy" {
        bail!("--state {s:?}: needs a name other than `healthy` and at least one file");
    }
    Ok((name.to_string(), files))
}

struct GearResult {
    teeth: u32,
    hi: String,
    rows: Vec<StateSummary>,
    sigmas: Vec<Vec<f64>>,
    n_train: usize,
}

fn run_hi(
    hi: &dyn HealthIndicator,
    healthy: &[Features],
    groups: &[String],
    states: &[(String, Vec<Features>)],
    args: &Args,
) -> anyhow::Result<(Vec<StateSummary>, Vec<Vec<f64>>, usize)> {
    let cal = args.calibration.into();
    let splits: Vec<SplitIndices> = match args.split {
        SplitArg::Files => vec![split_groups(groups, args.test_fraction, args.seed)?],
        SplitArg::Records => vec![split_records(healthy.len(), args.test_fraction, args.seed)?],
        SplitArg::FileFolds => group_folds(groups),
    };
    let mut pooled: Vec<Vec<f64>> = vec![Vec::new(); states.len() + 1];
    let mut n_train = 0;
    for split in &splits {
        let (ev, _) = evaluate_split(hi, healthy, Some(groups), split, states, cal)?;
        n_train = n_train.max(ev.n_train);
        for (p, s) in pooled.iter_mut().zip(ev.sigmas) {
            p.extend(s);
        }
    }
    let mut rows = vec![summarise("healthy", &pooled[0], None)?];
    for (i, (name, _)) in states.iter().enumerate() {
        rows.push(summarise(name, &pooled[i + 1], Some(&pooled[0]))?);
    }
    Ok((rows, pooled, n_train))
}

/// Runs the subcommand.
pub fn run(args: Args, ctx: &Ctx) -> anyhow::Result<Report> {
    if let Some(m) = args.manifest.clone() {
        return run_manifest(&args, &m, ctx);
    }
    let rig = load_rig(&args.rig)?;
    let (shaft, teeth_on_shaft) = shaft_and_teeth(&args, &rig)?;
    let gears: Vec<u32> = if args.gear.is_empty() {
        teeth_on_shaft.clone()
    } else {
        for g in &args.gear {
            if !teeth_on_shaft.contains(g) {
                bail!("shaft {shaft} carries gears {teeth_on_shaft:?}, not {g} teeth");
            }
        }
        args.gear.clone()
    };
    if args.channel.len() > 1 {
        bail!("several --channel need --manifest (the file-level evaluation)");
    }
    let channel =
        gear_experiment::health::channel_of(&rig, args.channel.first().map(String::as_str))
            .map_err(crate::cmd::fit::flag_error)?;
    let states_in: Vec<(String, Vec<PathBuf>)> = args
        .states
        .iter()
        .map(|s| parse_state(s))
        .collect::<anyhow::Result<_>>()?;
    // a file twice, a state twice, a file in two roles: refused before any analysis
    let state_files: Vec<PathBuf> = states_in.iter().flat_map(|(_, f)| f.clone()).collect();
    gear_experiment::health::check_distinct(&args.healthy, "healthy")
        .and_then(|()| gear_experiment::health::check_states(&args.healthy, &states_in))
        .and_then(|()| gear_experiment::health::check_exist(&args.healthy, "healthy"))
        .and_then(|()| gear_experiment::health::check_exist(&state_files, "state"))
        .map_err(crate::cmd::fit::flag_error)?;
    if !(args.test_fraction > 0.0 && args.test_fraction < 1.0) {
        bail!(
            "--test-fraction must lie in (0, 1), got {}",
            args.test_fraction
        );
    }
    // the arguments hold; the output folder must not mix this run with another kind
    crate::plot::check_format(&args.format)?;
    let mut written: Vec<PathBuf> = ["evaluation.csv", "evaluation.json"]
        .iter()
        .map(|n| args.out.join(n))
        .collect();
    for ext in crate::plot::formats(&args.format)? {
        written.push(args.out.join(format!("hi-per-state.{ext}")));
    }
    refuse_stale_outputs(&args.out, &written)?;
    let say = |m: String| {
        if !ctx.json {
            eprintln!("{m}");
        }
    };
    // Analyse every file once (same samples per revolution for all).
    let mut spr = None;
    let mut load = |f: &Path| -> anyhow::Result<ShaftBlocks> {
        say(format!("evaluate: {} on shaft {shaft}", f.display()));
        let sb = shaft_blocks(
            f,
            &rig,
            &shaft,
            Some(channel.as_str()),
            args.revs_per_block,
            spr,
        )?;
        spr = Some(sb.samples_per_rev);
        Ok(sb)
    };
    let healthy_sb: Vec<ShaftBlocks> = args
        .healthy
        .iter()
        .map(|f| load(f))
        .collect::<anyhow::Result<_>>()?;
    let mut state_sb = Vec::new();
    for (name, files) in &states_in {
        let v: Vec<ShaftBlocks> = files
            .iter()
            .map(|f| load(f))
            .collect::<anyhow::Result<_>>()?;
        state_sb.push((name.clone(), v));
    }
    // one pooled reference: every healthy file at one speed (a manifest separates speeds)
    gear_experiment::health::check_one_speed(&healthy_sb, &shaft)
        .map_err(crate::cmd::fit::flag_error)?;
    let warnings = gear_experiment::health::state_speed_warnings(&healthy_sb, &state_sb, &shaft);
    let top = healthy_sb
        .iter()
        .chain(state_sb.iter().flat_map(|(_, v)| v))
        .map(|s| s.top_order)
        .min()
        .unwrap_or(0);
    let bw = args.bandwidth_orders.unwrap_or(top);
    let params = FeatureParams {
        bandwidth_orders: Some(bw),
        ..FeatureParams::default()
    };
    let mut results = Vec::new();
    for &z in &gears {
        let gear = gear_ref(&rig, &shaft, z);
        let mut healthy = Vec::new();
        let mut groups = Vec::new();
        for sb in &healthy_sb {
            let recs = block_features(sb, &gear, &teeth_on_shaft, &params)?;
            groups.extend(std::iter::repeat_n(sb.file.clone(), recs.len()));
            healthy.extend(recs);
        }
        let mut states = Vec::new();
        for (name, v) in &state_sb {
            let mut recs = Vec::new();
            for sb in v {
                recs.extend(block_features(sb, &gear, &teeth_on_shaft, &params)?);
            }
            states.push((name.clone(), recs));
        }
        let his: [&dyn HealthIndicator; 2] = [&TraditionalHi, &SensitiveHi::default()];
        for hi in his {
            let (rows, sigmas, n_train) = run_hi(hi, &healthy, &groups, &states, &args)
                .with_context(|| format!("{} HI of gear {gear}", hi.name()))?;
            results.push(GearResult {
                teeth: z,
                hi: hi.name().to_string(),
                rows,
                sigmas,
                n_train,
            });
        }
    }
    let split_name = match args.split {
        SplitArg::Files => "files",
        SplitArg::Records => "records",
        SplitArg::FileFolds => "file_folds",
    };
    let cal_name = health_indicator::CalibrationMethod::from(args.calibration).name();
    // Table: CSV and JSON.
    let mut csv = String::from(
        "shaft,teeth,hi,state,n,mean_sigma,std_sigma,median_sigma,detect_3sigma,detect_6sigma,auc,n_train,split,calibration\n",
    );
    let mut table = Vec::new();
    for r in &results {
        for row in &r.rows {
            csv.push_str(&format!(
                "{shaft},{},{},{},{},{},{},{},{},{},{},{},{split_name},{cal_name}\n",
                r.teeth,
                r.hi,
                row.state,
                row.n,
                row.mean_sigma,
                row.std_sigma,
                row.median_sigma,
                row.detect_3sigma,
                row.detect_6sigma,
                row.auc.map(|a| a.to_string()).unwrap_or_default(),
                r.n_train
            ));
            table.push(json!({
                "shaft": shaft, "teeth": r.teeth, "hi": r.hi, "state": row.state, "n": row.n,
                "mean_sigma": row.mean_sigma, "std_sigma": row.std_sigma,
                "median_sigma": row.median_sigma, "detect_3sigma": row.detect_3sigma,
                "detect_6sigma": row.detect_6sigma, "auc": row.auc, "n_train": r.n_train,
                "split": split_name, "calibration": cal_name,
            }));
        }
    }
    let out = OutDir::create(&args.out)?;
    let csv_path = out.write("evaluation.csv", csv.as_bytes())?;
    let summary = json!({
        "rig": rig.name, "shaft": shaft, "split": split_name, "seed": args.seed,
        "test_fraction": args.test_fraction, "calibration": cal_name,
        "revs_per_block": args.revs_per_block, "bandwidth_orders": bw,
        "healthy_files": args.healthy.iter().map(|p| p.display().to_string()).collect::<Vec<_>>(),
        "rows": table,
    });
    let json_path = out.write_json("evaluation.json", &summary)?;
    // Plot like fig. 11: HI per state, both HIs, log y, 3σ and 6σ lines.
    let floor = 0.1;
    let mut panels = Vec::new();
    for &z in &gears {
        let mut series = Vec::new();
        for (k, r) in results.iter().filter(|r| r.teeth == z).enumerate() {
            let off = if k == 0 { -0.12 } else { 0.12 };
            let (mut xs, mut ys) = (Vec::new(), Vec::new());
            let (mut mx, mut my) = (Vec::new(), Vec::new());
            for (i, s) in r.sigmas.iter().enumerate() {
                for v in s {
                    xs.push(i as f64 + off);
                    ys.push(v.max(floor));
                }
                mx.push(i as f64 + off);
                my.push(r.rows[i].median_sigma.max(floor));
            }
            let c = crate::plot::PALETTE[k % crate::plot::PALETTE.len()];
            series.push(Series::points(format!("{} HI", r.hi), xs, ys).color(c));
            series.push(Series::line(format!("{} median", r.hi), mx, my).color(c));
        }
        let names: Vec<String> = results
            .iter()
            .find(|r| r.teeth == z)
            .map(|r| r.rows.iter().map(|s| s.state.clone()).collect())
            .unwrap_or_default();
        panels.push(Panel {
            title: format!(
                "{} {shaft} z{z}: HI per state (x: {}), split {split_name}",
                rig.name,
                names
                    .iter()
                    .enumerate()
                    .map(|(i, n)| format!("{i}={n}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
            x_label: "health state".into(),
            y_label: format!("HI [σ, {cal_name}; ≤{floor} drawn at {floor}]"),
            series,
            hlines: vec![(3.0, "3σ".into()), (6.0, "6σ".into())],
            log_y: true,
            x_categories: names.clone(),
            ..Panel::default()
        });
    }
    let plot_path = plot_in(&out, &format!("hi-per-state.{}", args.format))?;
    draw(&plot_path, &panels, 900, 420)?;
    let mut text = format!(
        "{} shaft {shaft}, split {split_name}, calibration {cal_name}, bandwidth {bw} orders\n\
         teeth HI           state            n   mean σ  median σ  det3σ det6σ   AUC\n",
        rig.name
    );
    for r in &results {
        for row in &r.rows {
            text.push_str(&format!(
                "{:5} {:12} {:14} {:4} {:8.2} {:9.2} {:5.2} {:5.2} {}\n",
                r.teeth,
                r.hi,
                row.state,
                row.n,
                row.mean_sigma,
                row.median_sigma,
                row.detect_3sigma,
                row.detect_6sigma,
                row.auc
                    .map(|a| format!("{a:.3}"))
                    .unwrap_or_else(|| "-".into())
            ));
        }
    }
    text.push_str(&format!(
        "wrote {}, {}, {}\n",
        csv_path.display(),
        json_path.display(),
        plot_path.display()
    ));
    Ok(Report::new(
        json!({
            "csv": csv_path.display().to_string(),
            "json": json_path.display().to_string(),
            "plot": plot_path.display().to_string(),
            "summary": summary,
        }),
        text,
    )
    .with_warnings(warnings))
}

/// The evaluated shaft (`--shaft`, else the rig's default) and the tooth counts of its gears.
fn shaft_and_teeth(args: &Args, rig: &order_tracking::Rig) -> anyhow::Result<(String, Vec<u32>)> {
    gear_experiment::file_eval::shaft_and_teeth(rig, args.shaft.as_deref()).map_err(with_options)
}

/// The file-level, condition-aware evaluation from a manifest (`gear_experiment::file_eval`):
/// each `--channel` on its own (written to `--out` with one channel, to `--out/CHANNEL/` with
/// several) and, with several, one verdict per recording from all of them
/// (`--out/evaluation.json`, `recording`).
fn run_manifest(args: &Args, manifest: &Path, ctx: &Ctx) -> anyhow::Result<Report> {
    crate::plot::check_format(&args.format)?;
    let rig = load_rig(&args.rig)?;
    let gear = match args.gear.as_slice() {
        [] => None,
        [z] => Some(*z),
        _ => bail!("the manifest evaluation takes one --gear"),
    };
    let o = ManifestEvalOptions {
        shaft: args.shaft.clone(),
        gear,
        channels: args.channel.clone(),
        hi: args.hi.clone(),
        revs_per_block: args.revs_per_block,
        bandwidth_orders: args.bandwidth_orders,
        calibration: args.calibration.into(),
        test_fraction: args.test_fraction,
        seed: args.seed,
    };
    let plan = plan_manifest(&rig, manifest, &o).map_err(with_options)?;
    // what this run writes: per channel (below --out/CHANNEL/ with several), and per recording
    let several = plan.channels.len() > 1;
    let dirs: Vec<PathBuf> = if several {
        plan.channels.iter().map(|c| args.out.join(c)).collect()
    } else {
        vec![args.out.clone()]
    };
    let exts = crate::plot::formats(&args.format)?;
    let mut written = Vec::new();
    for d in &dirs {
        written.extend([d.join("files.csv"), d.join("evaluation.json")]);
        written.extend(exts.iter().map(|e| d.join(format!("diagnosis.{e}"))));
    }
    if several {
        written.extend([
            args.out.join("recordings.csv"),
            args.out.join("evaluation.json"),
        ]);
        written.extend(exts.iter().map(|e| args.out.join(format!("diagnosis.{e}"))));
    }
    refuse_stale_outputs(&args.out, &written)?;
    let out = OutDir::create(&args.out)?;
    let mut runs = Vec::new();
    let mut text = String::new();
    let mut paths = Vec::new();
    for c in &plan.channels {
        let run = evaluate_channel(&rig, &args.rig, manifest, &plan, c, &o, |i| {
            if !ctx.json {
                eprintln!("evaluate: {} ({})", i.path.display(), i.label);
            }
        })?;
        let dir = if plan.channels.len() == 1 {
            out.clone()
        } else {
            out.sub(c)?
        };
        let csv_path = dir.write("files.csv", run.files_csv.as_bytes())?;
        let json_path = dir.write_json("evaluation.json", &run.summary)?;
        let plot_path = plot_in(&dir, &format!("diagnosis.{}", args.format))?;
        diagnosis_plot(
            &plot_path,
            &format!("{}/{}, {c}", plan.shaft, plan.gear),
            (plan.shaft.as_str(), plan.gear),
            &run.outcomes,
            &run.thresholds,
        )?;
        for w in &run.warnings {
            if !ctx.json {
                eprintln!("evaluate: warning: {w}");
            }
        }
        text.push_str(&channel_text(&rig, &plan, &o, &run));
        text.push_str(&format!(
            "wrote {}, {}, {}\n",
            csv_path.display(),
            json_path.display(),
            plot_path.display()
        ));
        paths = vec![csv_path, json_path];
        runs.push(run);
    }
    if let [run] = runs.as_slice() {
        return Ok(Report::new(
            json!({
                "csv": paths[0].display().to_string(),
                "json": paths[1].display().to_string(),
                "summary": run.summary,
            }),
            text,
        ));
    }
    let rec = evaluate_recordings(&rig, manifest, &plan, &o, &runs)?;
    let csv_path = out.write("recordings.csv", rec.csv.as_bytes())?;
    let json_path = out.write_json("evaluation.json", &rec.summary)?;
    let plot_path = plot_in(&out, &format!("diagnosis.{}", args.format))?;
    diagnosis_plot(
        &plot_path,
        &format!(
            "{}/{}, per recording ({})",
            plan.shaft,
            plan.gear,
            plan.channels.join(" + ")
        ),
        (plan.shaft.as_str(), plan.gear),
        &rec.outcomes,
        &rec.thresholds,
    )?;
    text.push_str(&format!(
        "per recording ({} channels, one verdict per file; gear named where one sensor sees its own orders dominate, β = {})\n\
         state            files    AUC  median σ  alarms  localisation\n",
        runs.len(),
        health_indicator::RECORDING_COEXISTING_WEIGHT
    ));
    for s in &rec.evaluation.states {
        text.push_str(&format!(
            "{:16} {:5} {:>6} {:9.2} {:7.2} {:>13}\n",
            s.state,
            s.n_files,
            s.auc.map_or("-".into(), |a| format!("{a:.3}")),
            s.median_sigma,
            s.alarm_rate,
            s.localisation_accuracy
                .map_or("-".into(), |a| format!("{a:.2}")),
        ));
    }
    if let Some(a) = rec.evaluation.gear_evidence_auc {
        text.push_str(&format!(
            "gear evidence AUC per recording (expect gear vs expect other): {a:.3}\n"
        ));
    }
    text.push_str(&format!(
        "recording alarm threshold {} σ (one channel's bound; an indicator must exceed it on every channel)\nwrote {}, {}, {}\n",
        fmt_thresholds(&rec.thresholds),
        csv_path.display(),
        json_path.display(),
        plot_path.display()
    ));
    Ok(Report::new(
        json!({
            "csv": csv_path.display().to_string(),
            "json": json_path.display().to_string(),
            "summary": rec.summary,
        }),
        text,
    ))
}

/// Every file name an `evaluate` writes, in any mode, channel layout or `--format`.
const OUTPUT_NAMES: [&str; 8] = [
    "evaluation.csv",
    "evaluation.json",
    "files.csv",
    "recordings.csv",
    "hi-per-state.png",
    "hi-per-state.svg",
    "diagnosis.png",
    "diagnosis.svg",
];

/// Refuses, before any work, an `--out` that holds outputs of an earlier evaluation of
/// another kind (without a manifest, other channels or another `--format`) in it or its
/// sub-folders which this run, writing `written`, would leave beside its own results: the
/// folder would mix two runs. A rerun of the same evaluation overwrites its own files.
fn refuse_stale_outputs(out: &Path, written: &[PathBuf]) -> anyhow::Result<()> {
    let mut dirs = vec![out.to_path_buf()];
    if let Ok(entries) = std::fs::read_dir(out) {
        dirs.extend(entries.flatten().map(|e| e.path()).filter(|p| p.is_dir()));
    }
    let stale: Vec<String> = dirs
        .iter()
        .flat_map(|d| OUTPUT_NAMES.iter().map(move |n| d.join(n)))
        .filter(|p| p.is_file() && !written.contains(p))
        .map(|p| p.display().to_string())
        .collect();
    if stale.is_empty() {
        return Ok(());
    }
    bail!(
        "--out {}: holds {} from an earlier evaluation of another kind (without a manifest, \
         other channels or another --format) that this run would leave beside its own \
         results: give an empty --out, or remove them",
        out.display(),
        stale.join(", ")
    )
}

/// The library's keys as the command's options (`channel` → `--channel`, …).
fn with_options(e: gear_experiment::Error) -> anyhow::Error {
    match e {
        gear_experiment::Error::Input { key, message }
            if ["shaft", "gear", "channel", "revs_per_block"].contains(&key.as_str()) =>
        {
            anyhow!("--{}: {message}", key.replace('_', "-"))
        }
        other => other.into(),
    }
}

/// One channel's table, as text.
fn channel_text(
    rig: &order_tracking::Rig,
    plan: &ManifestPlan,
    o: &ManifestEvalOptions,
    run: &ChannelEvaluation,
) -> String {
    let mut text = format!(
        "{} {}/{} {} HI, channel {}; trained on {} files; held-out healthy: {}\n\
         state            files    AUC  median σ  alarms  localisation\n",
        rig.name,
        plan.shaft,
        plan.gear,
        o.hi,
        run.channel,
        plan.train.len(),
        run.held_out_healthy
            .iter()
            .map(|p| file_name(Path::new(p)))
            .collect::<Vec<_>>()
            .join(", ")
    );
    for s in &run.evaluation.states {
        text.push_str(&format!(
            "{:16} {:5} {:>6} {:9.2} {:7.2} {:>13}{}\n",
            s.state,
            s.n_files,
            s.auc.map_or("-".into(), |a| format!("{a:.3}")),
            s.median_sigma,
            s.alarm_rate,
            s.localisation_accuracy
                .map_or("-".into(), |a| format!("{a:.2}")),
            if s.auc_below_half {
                "  AUC < 0.5: this HI ranks the state BELOW healthy"
            } else {
                ""
            }
        ));
    }
    if let Some(a) = run.evaluation.gear_evidence_auc {
        text.push_str(&format!(
            "gear evidence AUC (evidence ratio, expect gear vs expect other): {a:.3}\n"
        ));
    }
    text.push_str(&format!(
        "alarm threshold {} σ (Student-t bound over the training recordings, false-alarm rate {} per file)\n",
        fmt_thresholds(&run.thresholds),
        health_indicator::FALSE_ALARM_RATE
    ));
    text
}

/// The diagnosis plot of a file-level evaluation (`diagnosis.png`): per test file, at its
/// state on x (one column of points per verdict kind), the alarm statistic against the alarm
/// threshold (log σ) and the gear evidence ratio against 0 (the gear is named above it).
fn diagnosis_plot(
    path: &Path,
    title: &str,
    (shaft, teeth): (&str, u32),
    outcomes: &[FileOutcome],
    thresholds: &[f64],
) -> anyhow::Result<()> {
    const FLOOR: f64 = 0.1;
    const E_LIMIT: f64 = 6.0;
    let mut states: Vec<String> = Vec::new();
    for o in outcomes {
        if !states.contains(&o.state) {
            states.push(o.state.clone());
        }
    }
    // the verdicts: healthy, the evaluated gear named, another gear named, other
    let kinds = [
        "healthy".to_string(),
        format!("gear, {shaft}/{teeth} named"),
        "gear, another gear named".to_string(),
        "other".to_string(),
    ];
    let class = |l: &health_indicator::Localisation| match l.kind.name() {
        "healthy" => 0,
        "gear" if l.shaft.as_deref() == Some(shaft) && l.teeth == Some(teeth) => 1,
        "gear" => 2,
        _ => 3,
    };
    let (mut alarm, mut evidence) = (Vec::new(), Vec::new());
    for (k, kind) in kinds.iter().enumerate() {
        let (mut xs, mut ys, mut es) = (Vec::new(), Vec::new(), Vec::new());
        for (i, o) in outcomes
            .iter()
            .filter(|o| class(&o.localisation) == k)
            .enumerate()
        {
            let col = states.iter().position(|s| *s == o.state).unwrap_or(0) as f64;
            // one column per verdict, the files of a column spread a little apart
            xs.push(col + (k as f64 - 1.5) * 0.18 + ((i % 5) as f64 - 2.0) * 0.02);
            let sigma = o.localisation.sigma;
            // below the floor (σ ≤ 0.1, negative or not finite): an open marker on the floor
            ys.push(if sigma.is_finite() { sigma } else { 0.0 });
            let e = o.localisation.evidence_ratio;
            es.push(if e.is_nan() {
                -E_LIMIT
            } else {
                e.clamp(-E_LIMIT, E_LIMIT)
            });
        }
        let c = crate::plot::PALETTE[k % crate::plot::PALETTE.len()];
        let label = format!("{kind} ({})", xs.len());
        alarm.push(Series::points(label.clone(), xs.clone(), ys).color(c));
        evidence.push(Series::points(label, xs, es).color(c));
    }
    let panels = [
        Panel {
            title: format!("{title}: alarm statistic per test file"),
            x_label: "health state".into(),
            y_label: "alarm statistic, file σ".into(),
            series: alarm,
            y_floor: Some(FLOOR),
            hlines: thresholds
                .iter()
                .filter(|t| t.is_finite())
                .map(|t| (*t, format!("alarm threshold {t:.2}σ")))
                .collect(),
            log_y: true,
            x_categories: states.clone(),
            ..Panel::default()
        },
        Panel {
            title: format!("{title}: gear evidence ratio e (named where e > 0)"),
            x_label: "health state".into(),
            y_label: format!("e (clipped to ±{E_LIMIT}; no candidate at −{E_LIMIT})"),
            series: evidence,
            hlines: vec![(0.0, "e = 0".into())],
            x_categories: states,
            ..Panel::default()
        },
    ];
    draw(path, &panels, 1300, 380)
}

/// Alarm thresholds as "7.17, 7.17".
fn fmt_thresholds(t: &[f64]) -> String {
    t.iter()
        .map(|t| format!("{t:.2}"))
        .collect::<Vec<_>>()
        .join(", ")
}
