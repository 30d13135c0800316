//! The Python package's CI step (`crates/python`): a virtualenv in `target/py-venv` with
//! maturin, pytest and NumPy from PyPI, the extension built into it by `maturin develop` (the
//! dev profile, so it reuses what `cargo test --workspace` compiled), clippy on the bindings
//! alone (their code is behind the `extension-module` feature, which the workspace clippy run
//! leaves off; `--no-deps`: the other crates were linted by that run), then pytest on
//! `crates/python/tests`, which compares every function with the `gearlab` binary built here.
//!
//! `PYTHON` names the interpreter that creates the virtualenv (default `python3`);
//! `GEARLAB_CI_SKIP_PYTHON=1` skips the step with a visible line.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use crate::{cargo, gearlab, root, run};

/// Tools installed into the virtualenv (pip leaves them alone once satisfied).
const TOOLS: [&str; 3] = ["maturin>=1.9.4,<2", "pytest", "numpy"];

fn venv_bin(venv: &Path, exe: &str) -> PathBuf {
    if cfg!(windows) {
        venv.join("Scripts").join(format!("{exe}.exe"))
    } else {
        venv.join("bin").join(exe)
    }
}

/// Runs the step.
pub fn run_step() -> Result<(), String> {
    if std::env::var_os("GEARLAB_CI_SKIP_PYTHON").is_some_and(|v| v == "1") {
        println!("python: skipped (GEARLAB_CI_SKIP_PYTHON=1)");
        return Ok(());
    }
    let started = Instant::now();
    let root = root();
    let venv = root.join("target").join("py-venv");
    let py = venv_bin(&venv, "python");
    if !py.is_file() {
        let base = std::env::var("PYTHON").unwrap_or_else(|_| "python3".to_string());
        run(
            &format!("{base} -m venv target/py-venv"),
            Command::new(&base).args(["-m", "venv"]).arg(&venv),
        )
        .map_err(|e| format!("{e} (a Python ≥ 3.9 is needed; set PYTHON=…)"))?;
    }
    run(
        "pip install maturin pytest numpy",
        Command::new(&py)
            .args(["-m", "pip", "install", "--disable-pip-version-check", "-q"])
            .args(TOOLS),
    )?;
    let exe = gearlab::build()?;
    let bin_dir = venv_bin(&venv, "python")
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_else(|| venv.clone());
    let path = std::env::join_paths(
        std::iter::once(bin_dir.clone()).chain(
            std::env::var_os("PATH")
                .map(|p| std::env::split_paths(&p).collect::<Vec<_>>())
                .unwrap_or_default(),
        ),
    )
    .map_err(|e| format!("PATH: {e}"))?;
    run(
        "maturin develop (crates/python)",
        Command::new(venv_bin(&venv, "maturin"))
            .args(["develop", "--manifest-path", "crates/python/Cargo.toml"])
            .env("VIRTUAL_ENV", &venv)
            .env("PATH", &path)
            .current_dir(&root),
    )?;
    // the same environment as maturin's build, so PyO3's build script sees the same
    // interpreter and is not rerun between the two
    run(
        "cargo clippy (Python bindings)",
        cargo()
            .env("VIRTUAL_ENV", &venv)
            .env("PATH", &path)
            .env("PYO3_PYTHON", &py)
            .env("PYO3_BUILD_EXTENSION_MODULE", "1")
            .args([
                "clippy",
                "-p",
                "gearlab-python",
                "--features",
                "extension-module",
                "--all-targets",
                "--no-deps",
                "--",
                "-D",
                "warnings",
            ]),
    )?;
    run(
        "pytest crates/python/tests",
        Command::new(&py)
            .args(["-m", "pytest", "-q", "crates/python/tests"])
            .env("GEARLAB_BIN", &exe)
            .current_dir(&root),
    )?;
    println!(
        "python: step done in {:.1} s",
        started.elapsed().as_secs_f64()
    );
    Ok(())
}
