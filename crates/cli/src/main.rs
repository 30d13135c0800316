//! # gearlab
//!
//! The command line of gearlab: it reads TOML configs, calls the library crates and writes
//! tables, signals and plots. Every subcommand takes `--json` and then prints exactly one JSON
//! object on stdout (on failure `{"error": "…"}`, with the exit code 1).

mod cmd;
mod output;
mod plot;
mod report;

use clap::{Parser, Subcommand};

/// gearlab: simulate helical gear pairs with tooth breakage, and detect it in vibration.
#[derive(Debug, Parser)]
#[command(name = "gearlab", version, about, long_about = None)]
struct Cli {
    /// Print one JSON object on stdout instead of a readable report.
    #[arg(long, global = true)]
    json: bool,
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    // Each subcommand lives in `cmd/<name>.rs` with its `Args` and `run`.
    /// Versions of gearlab and of each of its crates.
    Version,
    /// Run a controlled-degradation campaign (the paper's study) from one TOML file.
    Experiment(cmd::experiment::Args),
    /// Combine the outputs of campaign shards into one table, figures and summary.
    Merge(cmd::merge::Args),
    /// Natural frequencies of the cycle-averaged 13-DOF system.
    Modes(cmd::modes::Args),
    /// Simulate one record (vibration + tachometer) with the 13-DOF model.
    Simulate(cmd::simulate::Args),
    /// Order tracking of measured or simulated vibration: tachometer, angular resampling,
    /// synchronous average, difference signal, order spectrum.
    Analyze(cmd::analyze::Args),
    /// Derived geometry of a gear pair: radii, angles, contact ratios, slices.
    Geometry(cmd::geometry::Args),
    /// The tooth-fault catalogue with removed volumes; `--plot DIR` draws the damage masks.
    Faults(cmd::faults::Args),
    /// Time-varying gear mesh stiffness per health state over one gear revolution.
    Stiffness(cmd::stiffness::Args),
    /// Fit the traditional and sensitive HIs of every gear on healthy measurements.
    Fit(cmd::fit::Args),
    /// Score measurements with fitted HIs (one row per file, block and gear).
    Score(cmd::score::Args),
    /// Evaluate both HIs on a labelled set (split, σ, detection rates, AUC, plot).
    Evaluate(cmd::evaluate::Args),
}

fn main() {
    let cli = Cli::parse();
    let json = cli.json;
    let result = run(cli);
    match result {
        Ok(value) => output::emit(json, &value),
        Err(err) => {
            output::emit_error(json, &err);
            std::process::exit(1);
        }
    }
}

fn run(cli: Cli) -> anyhow::Result<output::Report> {
    let ctx = cmd::Ctx { json: cli.json };
    match cli.command {
        Command::Version => cmd::version::run(&ctx),
        Command::Experiment(args) => cmd::experiment::run(args, &ctx),
        Command::Merge(args) => cmd::merge::run(args, &ctx),
        Command::Modes(args) => cmd::modes::run(args, &ctx),
        Command::Simulate(args) => cmd::simulate::run(args, &ctx),
        Command::Analyze(args) => cmd::analyze::run(args, &ctx),
        Command::Geometry(args) => cmd::geometry::run(args, &ctx),
        Command::Faults(args) => cmd::faults::run(args, &ctx),
        Command::Stiffness(args) => cmd::stiffness::run(args, &ctx),
        Command::Fit(args) => cmd::fit::run(args, &ctx),
        Command::Score(args) => cmd::score::run(args, &ctx),
        Command::Evaluate(args) => cmd::evaluate::run(args, &ctx),
    }
}
