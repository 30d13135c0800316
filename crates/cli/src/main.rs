//! # gearlab
//!
//! The command line of gearlab: it reads TOML configs, calls the library crates and writes
//! tables, signals and plots. Every subcommand takes `--json` and then prints exactly one JSON
//! object on stdout (on failure `{"error": "…"}`, with the exit code 1, or 2 for a usage
//! error: an unknown subcommand or option, a missing or malformed value).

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

/// Exit code of a failed command.
const EXIT_FAILED: i32 = 1;
/// Exit code of a usage error (unknown subcommand or option, missing or malformed value).
const EXIT_USAGE: i32 = 2;

fn main() {
    let args: Vec<std::ffi::OsString> = std::env::args_os().collect();
    // `--json` is looked for before parsing, so that a usage error can honour it too.
    let json = args
        .iter()
        .skip(1)
        .take_while(|a| a.as_os_str() != "--")
        .any(|a| a.as_os_str() == "--json");
    let cli = match parse(&args) {
        Ok(cli) => cli,
        Err(e) => usage_error(json, &e),
    };
    let result = run(cli);
    match result {
        Ok(value) => output::emit(json, &value),
        Err(err) => {
            output::emit_error(json, &err);
            std::process::exit(EXIT_FAILED);
        }
    }
}

/// The command line, with negative numbers accepted as option values in every subcommand
/// (`--seconds -1` reaches the check that says "must be positive").
fn parse(args: &[std::ffi::OsString]) -> Result<Cli, clap::Error> {
    use clap::{CommandFactory, FromArgMatches};
    let cmd = Cli::command()
        .allow_negative_numbers(true)
        .mut_subcommands(|s| s.allow_negative_numbers(true));
    let matches = cmd.try_get_matches_from(args)?;
    Cli::from_arg_matches(&matches)
}

/// Help and version go to stdout with exit 0; every other parse error is a usage error: exit
/// 2, the message on stderr and, under `--json`, `{"error": …}` on stdout.
fn usage_error(json: bool, e: &clap::Error) -> ! {
    use clap::error::ErrorKind;
    if matches!(e.kind(), ErrorKind::DisplayHelp | ErrorKind::DisplayVersion) {
        let _ = e.print();
        std::process::exit(0);
    }
    if json {
        let text = e.render().to_string();
        let msg = text.trim().trim_start_matches("error: ").to_string();
        output::emit_usage_error(&msg);
    } else {
        let _ = e.print();
    }
    std::process::exit(EXIT_USAGE);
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
