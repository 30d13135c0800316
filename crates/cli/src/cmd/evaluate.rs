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

use std::path::{Path, PathBuf};

use anyhow::{Context, anyhow, bail};
use health_indicator::eval::{
    SplitIndices, evaluate_split, group_folds, split_groups, split_records, summarise,
};
use health_indicator::{
    FeatureParams, Features, HealthIndicator, SensitiveHi, StateSummary, TraditionalHi,
};
use serde_json::json;

use crate::cmd::Ctx;
use crate::cmd::fit::{Calibration, ShaftBlocks, block_features, gear_ref, load_rig, shaft_blocks};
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
    /// Vibration channel (default: the rig's default channel).
    #[arg(long)]
    pub channel: Option<String>,
    /// Shaft whose gears are evaluated (default: the rig's default shaft).
    #[arg(long)]
    pub shaft: Option<String>,
    /// Teeth of the gear to evaluate (repeatable; default: every gear on the shaft).
    #[arg(long)]
    pub gear: Vec<u32>,
    /// Healthy measurements.
    #[arg(long, num_args = 1.., required = true)]
    pub healthy: Vec<PathBuf>,
    /// A labelled state: `NAME=FILE[,FILE…]` (repeatable).
    #[arg(long = "state", required = true)]
    pub states: Vec<String>,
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
    let rig = load_rig(&args.rig)?;
    let shaft = args
        .shaft
        .clone()
        .unwrap_or_else(|| rig.default_shaft_name().to_string());
    let teeth_on_shaft = rig
        .shafts
        .get(&shaft)
        .map(|s| s.gear_teeth.clone())
        .ok_or_else(|| anyhow!("rig {} has no shaft {shaft:?}", rig.name))?;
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
    let states_in: Vec<(String, Vec<PathBuf>)> = args
        .states
        .iter()
        .map(|s| parse_state(s))
        .collect::<anyhow::Result<_>>()?;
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
            args.channel.as_deref(),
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
    ))
}
