//! Project chores in the matklad `xtask` style: `cargo xtask <task>`.
//!
//! - `ci`: the whole gate, in order: `cargo fmt --check`, `cargo clippy --workspace
//!   --all-targets -- -D warnings`, `cargo doc --no-deps --workspace` with rustdoc warnings
//!   as errors (broken intra-doc links), `cargo test --workspace`, the Python package (see
//!   [`python`]: virtualenv, `maturin develop`, clippy on the bindings, pytest), then the
//!   regression suite (`regress`) once `fixtures/golden/` holds golden files. This is what
//!   `.ci/run` runs and what the README names as the test command.
//! - `regress [--bless]`: runs the `gearlab` binary on the fixtures (`fixtures/sim`,
//!   `fixtures/phm09`), collects the metrics it prints under `--json`, and compares them with
//!   `fixtures/golden/*.json` (each metric with its own tolerance). `--bless` rewrites them.
//! - `fixtures [--check]`: regenerates the simulated fixture records from fixed seeds with
//!   `gearlab simulate`; `--check` regenerates into a temporary folder and compares.
//! - `fuzz [--seconds N]`: runs every cargo-fuzz target in `fuzz/` for N seconds (default 60).
//!   Not part of `ci`.
//! - `phm09 --data DIR [--out DIR] [--gearlab EXE]`: the PHM09 study of `docs/phm09-study.md` (file-level
//!   splits run 1 / run 2, both channels, one model mixing speeds and loads) on the PHM09
//!   helical zips in DIR; writes `study.md` and each evaluation under `target/phm09`. Not
//!   part of `ci`.
//! - `python`: the Python package step of `ci` on its own.
//! - `tidy`: no `.unwrap()`/`.expect(`/`panic!(` in the library crates' non-test code (also a
//!   `#[test]`, so `cargo test` runs it).

mod docs;
mod fixtures;
mod fuzz;
mod gearlab;
mod phm09;
mod python;
mod regress;
mod tidy;

use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};

const HELP: &str = "cargo xtask <task>

tasks:
  ci                   fmt --check, clippy -D warnings, rustdoc -D warnings, tests, Python package, regress (the CI gate)
  regress [--bless]    compare fixture metrics with fixtures/golden (--bless rewrites them)
  fixtures [--check]   regenerate fixtures/sim from fixed seeds (--check: compare only)
  fuzz [--seconds N]   run each cargo-fuzz target for N s (default 60); not part of ci
  phm09 --data DIR [--gearlab EXE]  the PHM09 study (docs/phm09-study.md) on the helical zips in DIR
  tidy                 no unwrap/expect/panic! in library crates' non-test code
  python               the Python package step of ci alone (venv, maturin develop, pytest)
  docs                 run every command block of README.md and docs/tutorial.md (part of ci)";

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let task = args.first().map(String::as_str).unwrap_or("help");
    let rest = args.get(1..).unwrap_or(&[]);
    let result = match task {
        "ci" => ci(),
        "regress" => flags(rest, &["--bless"]).and_then(|f| regress::run(f.contains(&"--bless"))),
        "fixtures" => flags(rest, &["--check"]).and_then(|f| fixtures::run(f.contains(&"--check"))),
        "fuzz" => fuzz_args(rest).and_then(fuzz::run),
        "tidy" => tidy_task(),
        "docs" => docs::run(),
        "phm09" => phm09::parse(rest).and_then(|o| phm09::run(&o)),
        "python" => flags(rest, &[]).and_then(|_| python::run_step()),
        "help" | "--help" | "-h" => {
            println!("{HELP}");
            Ok(())
        }
        other => Err(format!("unknown task {other:?}; try `cargo xtask help`")),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("xtask: {e}");
            ExitCode::FAILURE
        }
    }
}

/// Accepts only the given flags.
fn flags<'a>(rest: &'a [String], allowed: &[&str]) -> Result<Vec<&'a str>, String> {
    rest.iter()
        .map(|a| {
            if allowed.contains(&a.as_str()) {
                Ok(a.as_str())
            } else {
                Err(format!("unknown argument {a:?} (allowed: {allowed:?})"))
            }
        })
        .collect()
}

fn fuzz_args(rest: &[String]) -> Result<fuzz::Options, String> {
    let mut opts = fuzz::Options {
        seconds: 60,
        targets: Vec::new(),
    };
    let mut it = rest.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--seconds" => {
                let v = it.next().ok_or("--seconds needs a value")?;
                opts.seconds = v
                    .parse()
                    .map_err(|e| format!("--seconds {v:?}: not a whole number of seconds: {e}"))?;
            }
            t if !t.starts_with('-') => opts.targets.push(t.to_string()),
            other => return Err(format!("unknown argument {other:?}")),
        }
    }
    Ok(opts)
}

/// The workspace root (the parent of `xtask/`).
pub fn root() -> PathBuf {
    let here = Path::new(env!("CARGO_MANIFEST_DIR"));
    here.parent().unwrap_or(here).to_path_buf()
}

/// `cargo`, as the one that started us.
pub fn cargo() -> Command {
    let mut c = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".to_string()));
    c.current_dir(root());
    c
}

/// Runs a step, announcing it on stderr.
pub fn run(step: &str, cmd: &mut Command) -> Result<(), String> {
    eprintln!("\n== xtask: {step} ==");
    let status = cmd
        .status()
        .map_err(|e| format!("{step}: cannot start: {e}"))?;
    if status.success() {
        Ok(())
    } else {
        Err(format!("{step} failed ({status})"))
    }
}

fn tidy_task() -> Result<(), String> {
    let v = tidy::check_workspace(&root())?;
    for x in &v {
        println!("{x}");
    }
    if v.is_empty() {
        println!("tidy: no unwrap/expect/panic! in library crates' non-test code");
        Ok(())
    } else {
        Err(format!("tidy: {} forbidden call(s)", v.len()))
    }
}

/// The real-data tests that read the PHM09 recordings (not in the repository) return early
/// when the folder is absent; cargo hides their skip lines, so the count is printed here.
fn phm09_skips() {
    let data = root().join("../shared/data/phm09");
    if data.is_dir() {
        println!("phm09: recordings found, the real-data tests ran");
        return;
    }
    let files = [
        "crates/order-tracking/tests/phm09.rs",
        "crates/health-indicator/tests/phm09.rs",
        "crates/cli/tests/analyze.rs",
    ];
    let mut n = 0;
    for f in files {
        let text = std::fs::read_to_string(root().join(f)).unwrap_or_default();
        // Every test of the phm09 files, and the one `real_phm09_*` test of the cli.
        n += if f.ends_with("phm09.rs") {
            text.matches("#[test]").count()
        } else {
            text.matches("fn real_phm09").count()
        };
    }
    println!(
        "phm09: SKIPPED {n} real-data test(s): {} not found (they pass without checking anything)",
        data.display()
    );
}

fn ci() -> Result<(), String> {
    run(
        "cargo fmt --check",
        cargo().args(["fmt", "--all", "--check"]),
    )?;
    run(
        "cargo clippy",
        cargo().args([
            "clippy",
            "--workspace",
            "--all-targets",
            "--",
            "-D",
            "warnings",
        ]),
    )?;
    run(
        "cargo doc (rustdoc warnings are errors)",
        cargo()
            .args(["doc", "--no-deps", "--workspace"])
            .env("RUSTDOCFLAGS", "-D warnings"),
    )?;
    run("cargo test", cargo().args(["test", "--workspace"]))?;
    phm09_skips();
    python::run_step()?;
    eprintln!("\n== xtask: docs ==");
    docs::run()?;
    if regress::has_goldens() {
        eprintln!("\n== xtask: regress ==");
        regress::run(false)?;
    } else {
        println!("regress: no golden files yet, skipped");
    }
    Ok(())
}
