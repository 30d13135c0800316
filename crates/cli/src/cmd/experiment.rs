//! `gearlab experiment [CONFIG] --out DIR [--shard I/N]`: run a controlled-degradation
//! campaign (gear-experiment's [`gear_experiment::campaign`]); this file parses arguments,
//! draws the progress bar and the figures, and prints.

use std::path::{Path, PathBuf};

use gear_experiment::OutDir;
use gear_experiment::campaign::config::CampaignConfig;
use gear_experiment::campaign::plan::{Plan, Shard};
use gear_experiment::campaign::run::{self, Progress, RunOptions, RunOutcome};
use gear_experiment::campaign::{StoredCampaign, evaluate};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use crate::cmd::Ctx;
use crate::output::Report;

/// Arguments of `gearlab experiment`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Campaign config (TOML). Absent: the embedded `configs/paper-campaign.toml`.
    pub config: Option<PathBuf>,
    /// Output folder (created; rerunning into it resumes).
    #[arg(long, default_value = "out/campaign")]
    pub out: PathBuf,
    /// Run only shard I of N (1-based), e.g. `--shard 2/3`. Without it, the Slurm job-array
    /// variables SLURM_ARRAY_TASK_ID / SLURM_ARRAY_TASK_COUNT are used when set.
    #[arg(long)]
    pub shard: Option<String>,
    /// Check the config and print the case plan, without computing anything.
    #[arg(long)]
    pub dry_run: bool,
}

struct Bar(ProgressBar);

impl Progress for Bar {
    fn start(&self, todo: usize) {
        self.0.set_length(todo as u64);
    }
    fn case_done(&self, key: &str) {
        self.0.set_message(key.to_string());
        self.0.inc(1);
    }
    fn finish(&self) {
        self.0.finish_and_clear();
    }
}

fn bar(ctx: &Ctx) -> Bar {
    let target = if ctx.json {
        ProgressDrawTarget::hidden()
    } else {
        ProgressDrawTarget::stderr()
    };
    let b = ProgressBar::with_draw_target(Some(0), target);
    b.set_style(
        ProgressStyle::with_template(
            "{spinner} [{elapsed_precise}] {wide_bar} {pos}/{len} cases, ETA {eta} {msg}",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    Bar(b)
}

/// Runs the subcommand.
pub fn run(args: Args, ctx: &Ctx) -> anyhow::Result<Report> {
    let resolved = CampaignConfig::resolve(args.config.as_deref())?;
    let shard = match &args.shard {
        Some(s) => Shard::parse(s)?,
        None => Shard::from_slurm()?.unwrap_or(Shard::ALL),
    };
    let plan = Plan::new(&resolved);
    let shard_label = shard.label();
    let warnings = resolved.warnings();
    if args.dry_run {
        let json = serde_json::json!({
            "config": resolved.origin,
            "catalogue": resolved.catalogue.origin,
            "variants": resolved.variants.iter().map(|v| v.label()).collect::<Vec<_>>(),
            "states": resolved.states,
            "cases": plan.len(),
            "shard": shard_label,
            "shard_cases": plan.shard_len(shard),
        });
        let text = format!(
            "{}: {} variant(s), {} state(s), {} case(s); shard {shard_label} owns {}",
            resolved.origin,
            resolved.variants.len(),
            resolved.states.len(),
            plan.len(),
            plan.shard_len(shard)
        );
        return Ok(Report::new(json, text).with_warnings(warnings));
    }
    let out = OutDir::create(&args.out)?;
    // said before the run as well (a campaign can take hours); the report repeats them
    if !ctx.json {
        for w in &warnings {
            eprintln!("warning: {w}");
        }
    }
    let progress = bar(ctx);
    let outcome = run::run(&resolved, &out, &RunOptions { shard }, &progress)?;
    if !ctx.json {
        if outcome.reused > 0 {
            eprintln!(
                "resumed: {} of {} case(s) were already done in {}",
                outcome.reused,
                outcome.shard_cases,
                out.root().display()
            );
        }
        for c in &outcome.recomputed_corrupt {
            eprintln!("warning: recomputed a damaged case: {c}");
        }
    }
    let stored = StoredCampaign::of(&resolved)?;
    append_log(&out, &stored, &shard_label, &outcome)?;
    if !outcome.failures.is_empty() {
        let n = outcome.failures.len();
        let shown: Vec<String> = outcome.failures.iter().take(10).cloned().collect();
        anyhow::bail!(
            "{n} case(s) failed (the others are saved; rerun to retry):\n  {}",
            shown.join("\n  ")
        );
    }
    if outcome.missing > 0 {
        let json = serde_json::json!({
            "out": out.root().display().to_string(),
            "wall_s": outcome.wall_s,
            "shard": shard_label,
            "computed": outcome.computed,
            "reused": outcome.reused,
            "recomputed_corrupt": outcome.recomputed_corrupt,
            "complete": false,
            "missing_cases": outcome.missing,
        });
        let text = format!(
            "shard {shard_label}: computed {}, reused {}; {} case(s) of other shards missing — combine with `gearlab merge`",
            outcome.computed, outcome.reused, outcome.missing
        );
        // A shard's partial result is a success when the missing cases belong to other shards.
        if shard.count > 1 {
            return Ok(Report::new(json, text).with_warnings(warnings));
        }
        anyhow::bail!("{text}");
    }
    let ev = evaluate::evaluate(&resolved, out.root(), &out)?;
    evaluate::write_tables(&out, &ev)?;
    crate::report::write(out.root(), &resolved, &ev)?;
    let rows = ev.rows();
    let json = serde_json::json!({
        "out": out.root().display().to_string(),
        "wall_s": outcome.wall_s,
        "shard": shard_label,
        "computed": outcome.computed,
        "reused": outcome.reused,
        "recomputed_corrupt": outcome.recomputed_corrupt,
        "complete": true,
        "table": rows,
    });
    let text = format!(
        "{}\ncomputed {}, reused {} case(s) in {:.1} s; results in {}/summary.md",
        crate::report::table_text(&rows),
        outcome.computed,
        outcome.reused,
        outcome.wall_s,
        out.root().display()
    );
    Ok(Report::new(json, text).with_warnings(warnings))
}

fn append_log(
    out: &OutDir,
    stored: &StoredCampaign,
    shard: &str,
    o: &RunOutcome,
) -> anyhow::Result<()> {
    let path: &Path = &out.root().join("run-log.json");
    let mut log: Vec<serde_json::Value> = std::fs::read_to_string(path)
        .ok()
        .and_then(|t| serde_json::from_str(&t).ok())
        .unwrap_or_default();
    let unix_s = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs())
        .unwrap_or(0);
    log.push(serde_json::json!({
        "finished_unix_s": unix_s,
        "campaign_hash": stored.hash,
        "seed": stored.config.campaign.seed,
        "shard": shard,
        "threads": o.threads,
        "computed": o.computed,
        "reused": o.reused,
        "recomputed_corrupt": o.recomputed_corrupt.len(),
        "stale_temps_removed": o.stale_temps_removed,
        "failed": o.failures.len(),
        "wall_s": o.wall_s,
        "versions": crate::cmd::version::versions(),
    }));
    out.write_json("run-log.json", &serde_json::Value::Array(log))?;
    Ok(())
}
