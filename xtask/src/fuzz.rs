//! `cargo xtask fuzz [--seconds N] [TARGET…]`: runs each cargo-fuzz target in `fuzz/` for a
//! bounded time (libFuzzer `-max_total_time`), at low priority (`nice -n 10`), and prints the
//! executions and the outcome per target. Not part of `ci`.
//!
//! cargo-fuzz is installed from the registry when missing (`cargo install cargo-fuzz
//! --locked`; the error says how when that fails). The run sets `RUSTC_BOOTSTRAP=1` so cargo-fuzz's
//! nightly flags (`-Zsanitizer=address`) are accepted. Seeds come from `fuzz/seeds/<target>/`
//! (committed) and the working corpus grows in `fuzz/corpus/<target>/` (ignored). A crashing
//! input is copied to `fuzz/regressions/<target>/`, to be turned into a `#[test]` in the
//! owning crate.

use std::path::PathBuf;
use std::process::{Command, Stdio};

use crate::root;

/// The fuzz targets (binaries of `fuzz/Cargo.toml`).
pub const TARGETS: [&str; 8] = [
    "config_toml",
    "text_table",
    "file_readers",
    "tacho",
    "mat",
    "tdms",
    "uff",
    "loaders",
];

/// What to run.
#[derive(Debug, Clone)]
pub struct Options {
    /// Seconds per target.
    pub seconds: u64,
    /// Targets to run (all when empty).
    pub targets: Vec<String>,
}

/// One target's outcome.
struct Outcome {
    target: String,
    executions: Option<u64>,
    crashed: Vec<PathBuf>,
    ok: bool,
}

fn fuzz_target_dir() -> PathBuf {
    std::env::var_os("CARGO_TARGET_DIR")
        .map(|d| PathBuf::from(d).join("fuzz"))
        .unwrap_or_else(|| root().join("fuzz").join("target"))
}

/// Runs the targets.
pub fn run(opts: Options) -> Result<(), String> {
    let targets: Vec<String> = if opts.targets.is_empty() {
        TARGETS.iter().map(ToString::to_string).collect()
    } else {
        for t in &opts.targets {
            if !TARGETS.contains(&t.as_str()) {
                return Err(format!("unknown fuzz target {t:?} (known: {TARGETS:?})"));
            }
        }
        opts.targets.clone()
    };
    ensure_cargo_fuzz()?;
    let fuzz = root().join("fuzz");
    let mut outcomes = Vec::new();
    for t in &targets {
        let corpus = fuzz.join("corpus").join(t);
        let seeds = fuzz.join("seeds").join(t);
        let artifacts = fuzz.join("artifacts").join(t);
        for d in [&corpus, &artifacts] {
            std::fs::create_dir_all(d).map_err(|e| format!("{}: {e}", d.display()))?;
        }
        let before: Vec<PathBuf> = list(&artifacts);
        let mut cmd = Command::new("nice");
        cmd.args(["-n", "10", "cargo", "fuzz", "run", "-O", t])
            .arg(&corpus)
            .current_dir(&fuzz)
            .env("RUSTC_BOOTSTRAP", "1")
            .env("CARGO_TARGET_DIR", fuzz_target_dir())
            .stdout(Stdio::inherit())
            .stderr(Stdio::piped());
        if seeds.is_dir() {
            cmd.arg(&seeds);
        }
        cmd.arg("--").args([
            format!("-max_total_time={}", opts.seconds),
            "-print_final_stats=1".to_string(),
            "-timeout=10".to_string(),
            "-rss_limit_mb=2048".to_string(),
            "-max_len=65536".to_string(),
            format!("-artifact_prefix={}/", artifacts.display()),
        ]);
        eprintln!("\n== xtask fuzz: {t} for {} s ==", opts.seconds);
        let out = cmd.output().map_err(|e| {
            format!("cargo fuzz run {t}: cannot start: {e} (cargo install cargo-fuzz)")
        })?;
        let stderr = String::from_utf8_lossy(&out.stderr);
        let tail: Vec<&str> = stderr.lines().rev().take(25).collect();
        for l in tail.iter().rev() {
            eprintln!("   {l}");
        }
        let executions = stderr
            .lines()
            .filter_map(|l| l.strip_prefix("stat::number_of_executed_units:"))
            .filter_map(|v| v.trim().parse().ok())
            .next_back();
        let crashed: Vec<PathBuf> = list(&artifacts)
            .into_iter()
            .filter(|p| !before.contains(p))
            .collect();
        let keep = fuzz.join("regressions").join(t);
        for c in &crashed {
            std::fs::create_dir_all(&keep).map_err(|e| format!("{}: {e}", keep.display()))?;
            if let Some(name) = c.file_name() {
                std::fs::copy(c, keep.join(name)).map_err(|e| format!("{}: {e}", c.display()))?;
            }
        }
        outcomes.push(Outcome {
            target: t.clone(),
            executions,
            crashed,
            ok: out.status.success(),
        });
    }
    println!(
        "\n{:<14} {:>8} {:>14}  result",
        "target", "seconds", "executions"
    );
    let mut bad = 0;
    for o in &outcomes {
        let result = if o.ok && o.crashed.is_empty() {
            "no crash".to_string()
        } else {
            bad += 1;
            if o.crashed.is_empty() {
                "FAILED (see log)".to_string()
            } else {
                format!(
                    "CRASH: {} (copied to fuzz/regressions/{}/)",
                    o.crashed
                        .iter()
                        .filter_map(|p| p.file_name())
                        .map(|n| n.to_string_lossy().into_owned())
                        .collect::<Vec<_>>()
                        .join(", "),
                    o.target
                )
            }
        };
        println!(
            "{:<14} {:>8} {:>14}  {result}",
            o.target,
            opts.seconds,
            o.executions
                .map_or_else(|| "?".to_string(), |n| n.to_string())
        );
    }
    if bad == 0 {
        Ok(())
    } else {
        Err(format!("fuzz: {bad} target(s) crashed or failed"))
    }
}

/// cargo-fuzz present, or installed now from the registry (`cargo install cargo-fuzz
/// --locked`); when the install fails too, the error says how to do it by hand.
fn ensure_cargo_fuzz() -> Result<(), String> {
    let present = || {
        Command::new("cargo")
            .args(["fuzz", "--version"])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .status()
            .is_ok_and(|s| s.success())
    };
    if present() {
        return Ok(());
    }
    eprintln!(
        "xtask fuzz: cargo-fuzz is missing; installing it (cargo install cargo-fuzz --locked)"
    );
    let installed = Command::new("cargo")
        .args(["install", "cargo-fuzz", "--locked"])
        .status()
        .is_ok_and(|s| s.success());
    if installed && present() {
        Ok(())
    } else {
        Err(
            "cargo-fuzz is not installed and `cargo install cargo-fuzz --locked` failed: \
             install it by hand (it needs network access to crates.io), then rerun; the \
             targets build on stable with RUSTC_BOOTSTRAP=1 (set by this task) or on a nightly \
             toolchain (`cargo +nightly fuzz run TARGET`)"
                .to_string(),
        )
    }
}

fn list(dir: &std::path::Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .map(|it| it.flatten().map(|e| e.path()).collect())
        .unwrap_or_default();
    v.sort();
    v
}
