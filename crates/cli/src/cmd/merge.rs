//! `gearlab merge DIR… --out DIR`: combine the outputs of campaign shards into the same table,
//! figures and summary as a single run.

use std::path::PathBuf;

use gear_experiment::OutDir;
use gear_experiment::campaign::plan::Plan;
use gear_experiment::campaign::store::{self, Found};
use gear_experiment::campaign::{StoredCampaign, evaluate};

use crate::cmd::Ctx;
use crate::output::Report;

/// Arguments of `gearlab merge`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Shard output folders (each written by `gearlab experiment --shard I/N`).
    #[arg(required = true)]
    pub dirs: Vec<PathBuf>,
    /// Folder for the merged result (may be one of the shard folders).
    #[arg(long)]
    pub out: PathBuf,
}

/// Runs the subcommand.
pub fn run(args: Args, _ctx: &Ctx) -> anyhow::Result<Report> {
    let started = std::time::Instant::now();
    let first = StoredCampaign::read(&args.dirs[0])?;
    for d in &args.dirs[1..] {
        let other = StoredCampaign::read(d)?;
        if other.hash != first.hash {
            anyhow::bail!(
                "{} holds another campaign (hash {}) than {} (hash {}): refusing to mix them",
                d.display(),
                other.hash,
                args.dirs[0].display(),
                first.hash
            );
        }
    }
    let resolved = first.resolve()?;
    let plan = Plan::new(&resolved);
    let out = OutDir::create(&args.out)?;
    let _lock = store::Lock::acquire(out.root())?;
    let mut missing = Vec::new();
    let mut corrupt = Vec::new();
    let mut n = 0usize;
    first.write(&out)?;
    for c in plan.iter() {
        // The first intact copy; one already in the output folder is not written again.
        let mut found = None;
        for d in &args.dirs {
            match store::find(d, &c) {
                Found::Current(r) => {
                    found = Some((r, d.as_path() == out.root()));
                    break;
                }
                Found::Corrupt(e) => corrupt.push(format!("{}: {e}", c.key())),
                Found::Absent | Found::Stale => {}
            }
        }
        match found {
            Some((r, in_out)) => {
                if !in_out {
                    store::write(&out, &r)?;
                }
                n += 1;
            }
            None => missing.push(c.key()),
        }
    }
    if !missing.is_empty() || !corrupt.is_empty() {
        let nm = missing.len();
        missing.truncate(10);
        let mut msg = String::new();
        if nm > 0 {
            msg.push_str(&format!(
                "{nm} case(s) missing from the shard folders (first: {}); run the missing shards first",
                missing.join(", ")
            ));
        }
        if !corrupt.is_empty() {
            if !msg.is_empty() {
                msg.push_str("; ");
            }
            let nc = corrupt.len();
            corrupt.truncate(10);
            msg.push_str(&format!(
                "{nc} damaged case file(s): {}",
                corrupt.join("; ")
            ));
        }
        anyhow::bail!("{msg}");
    }
    let ev = evaluate::evaluate(&resolved, out.root(), &out)?;
    evaluate::write_tables(&out, &ev)?;
    crate::report::write(out.root(), &resolved, &ev)?;
    let rows = ev.rows();
    let json = serde_json::json!({
        "out": out.root().display().to_string(),
        "wall_s": started.elapsed().as_secs_f64(),
        "merged_from": args.dirs.iter().map(|d| d.display().to_string()).collect::<Vec<_>>(),
        "cases": n,
        "table": rows,
    });
    Ok(Report::new(
        json,
        format!(
            "{}\nmerged {n} case(s) into {}",
            crate::report::table_text(&rows),
            out.root().display()
        ),
    ))
}
