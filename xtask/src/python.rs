//! The Python package's CI step (`crates/python`): a virtualenv in `target/py-venv` with
//! maturin, pytest and NumPy from PyPI, the extension built into it by `maturin develop` (the
//! dev profile, so it reuses what `cargo test --workspace` compiled), clippy on the bindings
//! alone (their code is behind the `extension-module` feature, which the workspace clippy run
//! leaves off; `--no-deps`: the other crates were linted by that run), then pytest on
//! `crates/python/tests`, which compares every function with the `gearlab` binary built here.
//!
//! `PYTHON` names the interpreter that creates the virtualenv (default `python3`);
//! `GEARLAB_CI_SKIP_PYTHON=1` skips the step with a visible line.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Instant;

use serde_json::Value;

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
    report_unshared_units();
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

/// One compilation unit as cargo's unit graph describes it, minus the profile's name (`test`
/// and `dev` share artifacts): package, target, mode, features and the profile's settings.
type UnitKey = (String, String, String);

fn unit_graph(args: &[&str]) -> Option<BTreeMap<UnitKey, BTreeSet<String>>> {
    let out = cargo()
        .args(args)
        .args(["--unit-graph", "-Z", "unstable-options"])
        .env("RUSTC_BOOTSTRAP", "1")
        .stderr(Stdio::null())
        .output()
        .ok()?;
    if !out.status.success() {
        return None;
    }
    let graph: Value = serde_json::from_slice(&out.stdout).ok()?;
    let mut units: BTreeMap<UnitKey, BTreeSet<String>> = BTreeMap::new();
    for u in graph["units"].as_array()? {
        let mut profile = u["profile"].clone();
        if let Some(p) = profile.as_object_mut() {
            p.remove("name");
        }
        let key = (
            u["pkg_id"].as_str()?.to_string(),
            u["target"]["name"].as_str()?.to_string(),
            u["mode"].as_str()?.to_string(),
        );
        units
            .entry(key)
            .or_default()
            .insert(format!("{} {profile}", u["features"]));
    }
    Some(units)
}

/// The bindings are built by maturin as a package of their own, so cargo resolves features
/// over their graph only; every dependency they share with the workspace but with other
/// features (or profile settings) is compiled a second time, and with it everything above it
/// (a syn feature rebuilt serde_derive, serde and so nearly every crate: 2 min of a cold run).
/// `crates/python/Cargo.toml` lists the features that keep the two equal; this compares the
/// two unit graphs (`cargo --unit-graph`, an unstable flag, hence `RUSTC_BOOTSTRAP`) and names
/// each shared unit that differs, so a dependency update that breaks the parity is seen. A
/// cargo that cannot print the graph gets a visible skip line.
fn report_unshared_units() {
    let workspace = unit_graph(&["test", "--workspace", "--no-run"]);
    let bindings = unit_graph(&[
        "build",
        "-p",
        "gearlab-python",
        "--features",
        "extension-module",
        "--lib",
    ]);
    let (Some(workspace), Some(bindings)) = (workspace, bindings) else {
        println!("python: unit-graph parity not checked (this cargo cannot print --unit-graph)");
        return;
    };
    let shared_pkgs: BTreeSet<&str> = workspace.keys().map(|k| k.0.as_str()).collect();
    let mut differ = Vec::new();
    for (key, variants) in &bindings {
        if key.0.contains("gearlab-python") || !shared_pkgs.contains(key.0.as_str()) {
            continue; // the bindings themselves, or a package only they use (PyO3, numpy)
        }
        let theirs = workspace.get(key);
        if variants
            .iter()
            .any(|v| theirs.is_none_or(|t| !t.contains(v)))
        {
            let name = key.0.rsplit(['/', '#']).next().unwrap_or(&key.0);
            differ.push(format!("{name} ({}, {})", key.1, key.2));
        }
    }
    if differ.is_empty() {
        println!(
            "python: the bindings' build shares every common unit with the test build \
             (nothing compiled twice)"
        );
    } else {
        println!(
            "python: WARNING: {} unit(s) the bindings share with the workspace are built with \
             other features, so they and everything above them are compiled again: {}; add the \
             features the workspace uses to crates/python/Cargo.toml (compare `cargo tree -e \
             features -i CRATE` for both builds)",
            differ.len(),
            differ.join(", ")
        );
    }
}
