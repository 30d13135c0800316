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

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::{Context, anyhow, bail};
use health_indicator::eval::{
    FileOutcome, SplitIndices, evaluate_split, group_folds, split_groups, split_records, summarise,
    summarise_files,
};
use health_indicator::{
    Expect, FeatureParams, Features, HealthIndicator, ManifestNeeds, Role, SensitiveHi,
    StateSummary, TraditionalHi,
};
use serde_json::json;

use crate::cmd::Ctx;
use crate::cmd::fit::{
    Calibration, Input, ShaftBlocks, analyse_file, block_features, channel_of, file_name,
    fit_analysed, gear_ref, load_rig, manifest_inputs, shaft_blocks,
};
use crate::cmd::score::{localisation_json, recording_json, report, score_file};
use crate::output::{Report, write_atomic, write_json};
use crate::plot::{Panel, Series, draw};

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
    let csv_path = args.out.join("evaluation.csv");
    let json_path = args.out.join("evaluation.json");
    write_atomic(&csv_path, csv.as_bytes())?;
    let summary = json!({
        "rig": rig.name, "shaft": shaft, "split": split_name, "seed": args.seed,
        "test_fraction": args.test_fraction, "calibration": cal_name,
        "revs_per_block": args.revs_per_block, "bandwidth_orders": bw,
        "healthy_files": args.healthy.iter().map(|p| p.display().to_string()).collect::<Vec<_>>(),
        "rows": table,
    });
    write_json(&json_path, &summary)?;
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
    let plot_path = args.out.join(format!("hi-per-state.{}", args.format));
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
    let shaft = args
        .shaft
        .clone()
        .unwrap_or_else(|| rig.default_shaft_name().to_string());
    let teeth = rig
        .shafts
        .get(&shaft)
        .map(|s| s.gear_teeth.clone())
        .ok_or_else(|| anyhow!("rig {} has no shaft {shaft:?}", rig.name))?;
    Ok((shaft, teeth))
}

/// One channel's file-level evaluation.
struct ChannelRun {
    channel: String,
    /// The summary (`evaluation.json`).
    summary: serde_json::Value,
    text: String,
    outcomes: Vec<FileOutcome>,
    scored: Vec<crate::cmd::score::Scored>,
    csv_path: PathBuf,
    json_path: PathBuf,
}

/// The file-level, condition-aware evaluation from a manifest: each `--channel` on its own
/// (written to `--out` with one channel, to `--out/CHANNEL/` with several) and, with several,
/// one verdict per recording from all of them (`--out/evaluation.json`, `recording`).
fn run_manifest(args: &Args, manifest: &Path, ctx: &Ctx) -> anyhow::Result<Report> {
    let rig = load_rig(&args.rig)?;
    let (shaft, teeth_on_shaft) = shaft_and_teeth(args, &rig)?;
    let gear = match args.gear.as_slice() {
        [] => teeth_on_shaft.first().copied().unwrap_or(0),
        [z] if teeth_on_shaft.contains(z) => *z,
        [z] => bail!("shaft {shaft} carries gears {teeth_on_shaft:?}, not {z} teeth"),
        _ => bail!("the manifest evaluation takes one --gear"),
    };
    if args.revs_per_block == 0 {
        bail!("--revs-per-block must be at least 1");
    }
    let channels: Vec<String> = if args.channel.is_empty() {
        vec![channel_of(&rig, None)?]
    } else {
        let mut v: Vec<String> = Vec::new();
        for c in &args.channel {
            if v.contains(c) {
                bail!("--channel {c} given twice");
            }
            v.push(channel_of(&rig, Some(c))?);
        }
        v
    };
    let inputs = manifest_inputs(manifest, ManifestNeeds { state: true })?;
    if channels.len() == 1 {
        let run = run_channel(
            args,
            &rig,
            manifest,
            &inputs,
            &channels[0],
            &args.out,
            gear,
            ctx,
        )?;
        return Ok(Report::new(
            json!({
                "csv": run.csv_path.display().to_string(),
                "json": run.json_path.display().to_string(),
                "summary": run.summary,
            }),
            run.text,
        ));
    }
    let mut runs = Vec::new();
    for c in &channels {
        runs.push(run_channel(
            args,
            &rig,
            manifest,
            &inputs,
            c,
            &args.out.join(c),
            gear,
            ctx,
        )?);
    }
    recording_report(args, &rig, manifest, &shaft, gear, &runs)
}

/// The per-recording verdicts of several channels' runs (the same test files in the same
/// order): `diagnose_recording` per file, summarised like a channel (the evaluated HI's
/// blocks of every channel pooled for the AUC, the largest file σ over the channels for the
/// median σ).
fn recording_report(
    args: &Args,
    rig: &order_tracking::Rig,
    manifest: &Path,
    shaft: &str,
    gear: u32,
    runs: &[ChannelRun],
) -> anyhow::Result<Report> {
    let first = runs
        .first()
        .ok_or_else(|| anyhow!("no channel evaluated"))?;
    let mut outcomes = Vec::new();
    let mut files_json = Vec::new();
    let mut csv = String::from(
        "file,state,condition,file_sigma,alarm,threshold,kind,shaft,teeth,largest_sigma,deciding_channel,evidence_ratio,expect,expect_ok\n",
    );
    let mut thresholds: Vec<f64> = Vec::new();
    for (k, o0) in first.outcomes.iter().enumerate() {
        let mut per = Vec::new();
        for r in runs {
            let o = r
                .outcomes
                .get(k)
                .filter(|o| o.file == o0.file)
                .ok_or_else(|| anyhow!("channel {}: test files differ", r.channel))?;
            let sc = r
                .scored
                .get(k)
                .ok_or_else(|| anyhow!("channel {}: test files differ", r.channel))?;
            per.push((r.channel.clone(), o, &sc.diagnosis));
        }
        let diag: Vec<(String, &health_indicator::FileDiagnosis)> =
            per.iter().map(|(c, _, d)| (c.clone(), *d)).collect();
        let rec = health_indicator::diagnose_recording(&o0.file, &diag)?;
        let t = rec.verdict.threshold;
        if !thresholds.iter().any(|x| (x - t).abs() <= 1e-12 * t.abs()) {
            thresholds.push(t);
        }
        let outcome = FileOutcome {
            file: o0.file.clone(),
            state: o0.state.clone(),
            condition: o0.condition.clone(),
            reference_speed_hz: o0.reference_speed_hz,
            block_sigmas: per
                .iter()
                .flat_map(|(_, o, _)| o.block_sigmas.iter().copied())
                .collect(),
            file_sigma: per
                .iter()
                .map(|(_, o, _)| o.file_sigma)
                .fold(f64::NEG_INFINITY, f64::max),
            localisation: rec.verdict.clone(),
            expect: o0.expect.clone(),
        };
        let l = &rec.verdict;
        let ok = outcome.expect.as_ref().map(|e| e.matches(l));
        csv.push_str(&format!(
            "{},{},{},{},{},{},{},{},{}\n",
            outcome.file,
            outcome.state,
            outcome.condition,
            outcome.file_sigma,
            verdict_cells(l),
            rec.channel.clone().unwrap_or_default(),
            l.evidence_ratio,
            outcome
                .expect
                .as_ref()
                .map(Expect::text)
                .unwrap_or_default(),
            ok.map(|b| b.to_string()).unwrap_or_default()
        ));
        let mut j = recording_json(&rec, &outcome.condition);
        j["file"] = json!(outcome.file);
        j["state"] = json!(outcome.state);
        j["file_sigma"] = json!(outcome.file_sigma);
        j["expect"] = json!(outcome.expect.as_ref().map(Expect::text));
        j["expect_ok"] = json!(ok);
        files_json.push(j);
        outcomes.push(outcome);
    }
    let ev = summarise_files(&outcomes)?;
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    let csv_path = args.out.join("recordings.csv");
    let json_path = args.out.join("evaluation.json");
    write_atomic(&csv_path, csv.as_bytes())?;
    let recording = json!({
        "channels": runs.iter().map(|r| r.channel.clone()).collect::<Vec<_>>(),
        "coexisting_weight": health_indicator::RECORDING_COEXISTING_WEIGHT,
        "alarm_thresholds": thresholds,
        "states": ev.states, "cells": ev.cells, "gear_evidence_auc": ev.gear_evidence_auc,
        "files": files_json,
    });
    let mut per_channel = serde_json::Map::new();
    for r in runs {
        per_channel.insert(r.channel.clone(), r.summary.clone());
    }
    let summary = json!({
        "rig": rig.name, "shaft": shaft, "teeth": gear, "hi": args.hi,
        "manifest": manifest.display().to_string(), "revs_per_block": args.revs_per_block,
        "false_alarm_rate": health_indicator::FALSE_ALARM_RATE,
        "channels": per_channel, "recording": recording,
    });
    write_json(&json_path, &summary)?;
    let mut text = String::new();
    for r in runs {
        text.push_str(&r.text);
    }
    text.push_str(&format!(
        "per recording ({} channels, one verdict per file; gear named where one sensor sees its own orders dominate, β = {})\n\
         state            files    AUC  median σ  alarms  localisation\n",
        runs.len(),
        health_indicator::RECORDING_COEXISTING_WEIGHT
    ));
    for s in &ev.states {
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
    if let Some(a) = ev.gear_evidence_auc {
        text.push_str(&format!(
            "gear evidence AUC per recording (expect gear vs expect other): {a:.3}\n"
        ));
    }
    text.push_str(&format!(
        "recording alarm threshold {} σ (one channel's bound; an indicator must exceed it on every channel)\nwrote {}, {}\n",
        fmt_thresholds(&thresholds),
        csv_path.display(),
        json_path.display()
    ));
    Ok(Report::new(
        json!({
            "csv": csv_path.display().to_string(),
            "json": json_path.display().to_string(),
            "summary": summary,
        }),
        text,
    ))
}

/// One channel's file-level evaluation, written to `out`.
#[allow(clippy::too_many_arguments)]
fn run_channel(
    args: &Args,
    rig: &order_tracking::Rig,
    manifest: &Path,
    inputs: &[Input],
    channel: &str,
    out: &Path,
    gear: u32,
    ctx: &Ctx,
) -> anyhow::Result<ChannelRun> {
    let shafts: Vec<String> = rig.shafts.keys().cloned().collect();
    let (shaft, _) = shaft_and_teeth(args, rig)?;
    let channel = channel.to_string();
    let state_of = |i: &Input| i.state.clone().unwrap_or_default();
    // Training files: `split = train`, else a seeded draw of the healthy files.
    let has_roles = inputs.iter().any(|i| i.role.is_some());
    let train_idx: Vec<usize> = if has_roles {
        (0..inputs.len())
            .filter(|&k| inputs[k].role == Some(Role::Train))
            .collect()
    } else {
        let healthy: Vec<usize> = (0..inputs.len())
            .filter(|&k| state_of(&inputs[k]) == "healthy")
            .collect();
        let names: Vec<String> = healthy
            .iter()
            .map(|k| file_name(&inputs[*k].path))
            .collect();
        let split = split_groups(&names, args.test_fraction, args.seed).map_err(|e| {
            anyhow!(
                "manifest {}: splitting its {} healthy file(s) into training and test files: \
                 {e}; give at least 2 healthy files, or a split column",
                manifest.display(),
                healthy.len()
            )
        })?;
        split.train.iter().map(|&j| healthy[j]).collect()
    };
    if train_idx.is_empty() {
        bail!("manifest {}: no training files", manifest.display());
    }
    gear_experiment::health::check_held_out_healthy(inputs, &train_idx)
        .and_then(|()| gear_experiment::health::check_test_labels(inputs, &train_idx))
        .map_err(|e| anyhow!("manifest {}: {}", manifest.display(), strip_key(e)))?;
    let say = |m: String| {
        if !ctx.json {
            eprintln!("{m}");
        }
    };
    // Analyse every file once; training files first so they fix the samples per revolution.
    let mut spr = BTreeMap::new();
    let mut analysed: Vec<Option<Vec<(String, ShaftBlocks)>>> = vec![None; inputs.len()];
    let order: Vec<usize> = train_idx
        .iter()
        .copied()
        .chain((0..inputs.len()).filter(|k| !train_idx.contains(k)))
        .collect();
    for &k in &order {
        say(format!(
            "evaluate: {} ({})",
            inputs[k].path.display(),
            inputs[k].label
        ));
        analysed[k] = Some(analyse_file(
            &inputs[k].path,
            rig,
            &shafts,
            &channel,
            args.revs_per_block,
            &mut spr,
        )?);
    }
    let train_inputs: Vec<Input> = train_idx.iter().map(|&k| inputs[k].clone()).collect();
    let train_analysed: Vec<Vec<(String, ShaftBlocks)>> = train_idx
        .iter()
        .filter_map(|&k| analysed[k].clone())
        .collect();
    let (set, prov) = fit_analysed(
        rig,
        &args.rig,
        &channel,
        args.revs_per_block,
        &train_inputs,
        &train_analysed,
        args.bandwidth_orders,
        args.calibration.into(),
    )?;
    let mut scored = Vec::new();
    let mut outcomes = Vec::new();
    for k in (0..inputs.len()).filter(|k| !train_idx.contains(k)) {
        let input = &inputs[k];
        let sc = score_file(&set, &prov, rig, input, analysed[k].as_deref())?;
        let ind = sc
            .diagnosis
            .indicators
            .iter()
            .find(|i| {
                i.indicator.shaft == shaft
                    && i.indicator.teeth == Some(gear)
                    && i.indicator.hi == args.hi
            })
            .ok_or_else(|| anyhow!("no {} HI for {shaft}/{gear}", args.hi))?;
        outcomes.push(FileOutcome {
            file: input.path.display().to_string(),
            state: state_of(input),
            condition: input.label.clone(),
            reference_speed_hz: ind.reference_speed_hz.unwrap_or(0.0),
            block_sigmas: ind.block_sigmas.clone(),
            file_sigma: ind.indicator.sigma,
            localisation: sc.diagnosis.localisation.clone(),
            expect: input
                .expect
                .clone()
                .or_else(|| (state_of(input) == "healthy").then_some(Expect::Healthy)),
        });
        scored.push(sc);
    }
    let ev = summarise_files(&outcomes)?;
    let (score_json, _) = report(&scored, &prov, false);
    let held_out: Vec<String> = outcomes
        .iter()
        .filter(|o| o.state == "healthy")
        .map(|o| o.file.clone())
        .collect();
    let mut csv = String::from(
        "file,state,condition,reference_speed_hz,file_sigma,alarm,threshold,kind,shaft,teeth,largest_sigma,gear_sigma,other_sigma,evidence_ratio,expect,expect_ok\n",
    );
    let mut files_json = Vec::new();
    let mut thresholds: Vec<f64> = Vec::new();
    for (o, sc) in outcomes.iter().zip(&scored) {
        let t = o.localisation.threshold;
        if !thresholds.iter().any(|x| (x - t).abs() <= 1e-12 * t.abs()) {
            thresholds.push(t);
        }
        let l = &o.localisation;
        let ok = o.expect.as_ref().map(|e| e.matches(l));
        csv.push_str(&format!(
            "{},{},{},{},{},{},{},{},{},{},{}\n",
            o.file,
            o.state,
            o.condition,
            o.reference_speed_hz,
            o.file_sigma,
            verdict_cells(l),
            l.gear_sigma.map(|g| g.to_string()).unwrap_or_default(),
            l.other_sigma,
            o.gear_margin(),
            o.expect.as_ref().map(Expect::text).unwrap_or_default(),
            ok.map(|b| b.to_string()).unwrap_or_default()
        ));
        let mut j = localisation_json(l, &o.condition);
        j["file"] = json!(o.file);
        j["state"] = json!(o.state);
        j["reference_speed_hz"] = json!(o.reference_speed_hz);
        j["file_sigma"] = json!(o.file_sigma);
        j["indicators"] = json!(
            sc.diagnosis
                .indicators
                .iter()
                .map(
                    |i| json!({"shaft": i.indicator.shaft, "teeth": i.indicator.teeth,
                    "hi": i.indicator.hi, "sigma": i.indicator.sigma})
                )
                .collect::<Vec<_>>()
        );
        j["expect"] = json!(o.expect.as_ref().map(Expect::text));
        j["expect_ok"] = json!(ok);
        files_json.push(j);
    }
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let csv_path = out.join("files.csv");
    let json_path = out.join("evaluation.json");
    write_atomic(&csv_path, csv.as_bytes())?;
    let summary = json!({
        "rig": rig.name, "shaft": shaft, "teeth": gear, "hi": args.hi, "channel": channel,
        "manifest": manifest.display().to_string(), "revs_per_block": args.revs_per_block,
        "false_alarm_rate": health_indicator::FALSE_ALARM_RATE,
        "alarm_thresholds": thresholds,
        "training_files": train_inputs.iter().map(|i| i.path.display().to_string()).collect::<Vec<_>>(),
        "held_out_healthy_files": held_out,
        "states": ev.states, "cells": ev.cells, "gear_evidence_auc": ev.gear_evidence_auc,
        "files": files_json, "indicators": score_json["indicators"],
        "warnings": score_json["warnings"],
    });
    write_json(&json_path, &summary)?;
    let mut text = format!(
        "{} {shaft}/{gear} {} HI, channel {channel}; trained on {} files; held-out healthy: {}\n\
         state            files    AUC  median σ  alarms  localisation\n",
        rig.name,
        args.hi,
        train_inputs.len(),
        summary["held_out_healthy_files"]
            .as_array()
            .map(|a| a
                .iter()
                .filter_map(|v| v.as_str())
                .map(|p| file_name(Path::new(p)))
                .collect::<Vec<_>>()
                .join(", "))
            .unwrap_or_default()
    );
    for s in &ev.states {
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
    if let Some(a) = ev.gear_evidence_auc {
        text.push_str(&format!(
            "gear evidence AUC (evidence ratio, expect gear vs expect other): {a:.3}\n"
        ));
    }
    text.push_str(&format!(
        "alarm threshold {} σ (Student-t bound over the training recordings, false-alarm rate {} per file)\n",
        fmt_thresholds(&thresholds),
        health_indicator::FALSE_ALARM_RATE
    ));
    for w in score_json["warnings"].as_array().into_iter().flatten() {
        say(format!(
            "evaluate: warning: {}",
            w.as_str().unwrap_or_default()
        ));
    }
    text.push_str(&format!(
        "wrote {}, {}\n",
        csv_path.display(),
        json_path.display()
    ));
    Ok(ChannelRun {
        channel,
        summary,
        text,
        outcomes,
        scored,
        csv_path,
        json_path,
    })
}

/// The verdict's six cells shared by `files.csv` and `recordings.csv`: alarm, threshold, kind,
/// shaft, teeth, sigma.
fn verdict_cells(l: &health_indicator::Localisation) -> String {
    format!(
        "{},{},{},{},{},{}",
        l.alarm,
        l.threshold,
        l.kind.name(),
        l.shaft.clone().unwrap_or_default(),
        l.teeth.map(|z| z.to_string()).unwrap_or_default(),
        l.sigma
    )
}

/// Alarm thresholds as "7.17, 7.17".
fn fmt_thresholds(t: &[f64]) -> String {
    t.iter()
        .map(|t| format!("{t:.2}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The message of an input error without its key (the caller names the file instead).
fn strip_key(e: gear_experiment::Error) -> String {
    match e {
        gear_experiment::Error::Input { message, .. } => message,
        other => other.to_string(),
    }
}
