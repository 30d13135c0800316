//! Building and running the `gearlab` binary, and reading what it prints under `--json`.

use std::path::{Path, PathBuf};
use std::process::Command;

use serde_json::Value;

use crate::{cargo, root};

/// The `gearlab` executable of the test build: `cargo test --workspace --no-run` resolves
/// features exactly as the `cargo test --workspace` step of `ci` does (dev-dependencies
/// included), so after that step nothing is compiled again; a plain `cargo build -p gearlab`
/// unifies features differently and rebuilt ~34 crates. Falls back to `cargo build -p gearlab`
/// when the test build does not report the binary.
pub fn build() -> Result<PathBuf, String> {
    eprintln!(
        "== xtask: cargo test --workspace --no-run (the gearlab binary of the test build) =="
    );
    let out = cargo()
        .args(["test", "--workspace", "--no-run", "--message-format=json"])
        .stderr(std::process::Stdio::inherit())
        .output()
        .map_err(|e| format!("cargo test --no-run: cannot start: {e}"))?;
    if out.status.success()
        && let Some(exe) = bin_artifact(&String::from_utf8_lossy(&out.stdout))
    {
        return Ok(exe);
    }
    eprintln!("== xtask: cargo build -p gearlab ==");
    let out = cargo()
        .args(["build", "-p", "gearlab", "--message-format=json"])
        .stderr(std::process::Stdio::inherit())
        .output()
        .map_err(|e| format!("cargo build -p gearlab: cannot start: {e}"))?;
    if !out.status.success() {
        return Err(format!("cargo build -p gearlab failed ({})", out.status));
    }
    if let Some(exe) = bin_artifact(&String::from_utf8_lossy(&out.stdout)) {
        return Ok(exe);
    }
    // Fall back to the usual place.
    let dir = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| root().join("target"));
    let exe = dir
        .join("debug")
        .join(format!("gearlab{}", std::env::consts::EXE_SUFFIX));
    if exe.is_file() {
        Ok(exe)
    } else {
        Err(format!(
            "cargo build -p gearlab did not report the executable, and {} does not exist",
            exe.display()
        ))
    }
}

/// The `gearlab` binary (not its unit-test harness) among cargo's JSON messages.
fn bin_artifact(stdout: &str) -> Option<PathBuf> {
    stdout.lines().find_map(|line| {
        let msg = serde_json::from_str::<Value>(line).ok()?;
        (msg["reason"] == "compiler-artifact"
            && msg["target"]["name"] == "gearlab"
            && msg["profile"]["test"] == false)
            .then(|| msg["executable"].as_str().map(PathBuf::from))
            .flatten()
    })
}

/// The subcommands this `gearlab` binary has (from `gearlab help`).
pub fn subcommands(exe: &Path) -> Result<Vec<String>, String> {
    let out = Command::new(exe)
        .arg("help")
        .output()
        .map_err(|e| format!("cannot start {}: {e}", exe.display()))?;
    let text = String::from_utf8_lossy(&out.stdout);
    Ok(text
        .lines()
        .skip_while(|l| !l.starts_with("Commands:"))
        .skip(1)
        .take_while(|l| l.starts_with("  "))
        .filter_map(|l| l.split_whitespace().next().map(str::to_string))
        .collect())
}

/// Runs `gearlab --json ARGS…` from the workspace root and parses the one JSON object it
/// prints. A failure (non-zero exit, or not JSON) is an error quoting the command and output.
pub fn run_json(exe: &Path, args: &[String]) -> Result<Value, String> {
    let shown = format!("gearlab --json {}", args.join(" "));
    eprintln!("   $ {shown}");
    let out = Command::new(exe)
        .arg("--json")
        .args(args)
        .current_dir(root())
        .output()
        .map_err(|e| format!("{shown}: cannot start {}: {e}", exe.display()))?;
    let stdout = String::from_utf8_lossy(&out.stdout);
    if !out.status.success() {
        return Err(format!(
            "{shown} failed ({}):\n{}{}",
            out.status,
            stdout.trim(),
            String::from_utf8_lossy(&out.stderr).trim()
        ));
    }
    serde_json::from_str(stdout.trim())
        .map_err(|e| format!("{shown}: stdout is not one JSON object ({e}):\n{stdout}"))
}

/// Fields that identify an element of an array of objects; used to key flattened metrics so
/// that they do not depend on the order of the array.
const ID_FIELDS: [&str; 8] = [
    "fault", "state", "name", "file", "block", "shaft", "gear", "order",
];

/// Flattens the numeric leaves of `v` into `(path, value)` pairs. Object keys are joined with
/// `.`; array elements are keyed `[field=value,…]` by their identity fields when they are
/// objects that have some, else by `[index]`. Strings, booleans and nulls are skipped, as are
/// identity fields themselves.
pub fn flatten(prefix: &str, v: &Value, out: &mut Vec<(String, f64)>) {
    match v {
        Value::Number(n) => {
            if let Some(x) = n.as_f64() {
                out.push((prefix.to_string(), x));
            }
        }
        Value::Object(map) => {
            for (k, x) in map {
                let p = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}.{k}")
                };
                flatten(&p, x, out);
            }
        }
        Value::Array(items) => {
            for (i, x) in items.iter().enumerate() {
                let key = match x {
                    Value::Object(map) => {
                        let ids: Vec<String> = ID_FIELDS
                            .iter()
                            .filter_map(|f| map.get(*f).map(|v| format!("{f}={}", id_text(v))))
                            .collect();
                        if ids.is_empty() {
                            format!("{prefix}[{i}]")
                        } else {
                            format!("{prefix}[{}]", ids.join(","))
                        }
                    }
                    _ => format!("{prefix}[{i}]"),
                };
                match x {
                    Value::Object(map) => {
                        for (k, y) in map {
                            if !ID_FIELDS.contains(&k.as_str()) {
                                flatten(&format!("{key}.{k}"), y, out);
                            }
                        }
                    }
                    _ => flatten(&key, x, out),
                }
            }
        }
        _ => {}
    }
}

/// The text of an identity value: file names lose their folders (so the temp folder a run
/// used does not matter); numbers print as they are.
fn id_text(v: &Value) -> String {
    match v {
        Value::String(s) => Path::new(s)
            .file_name()
            .map_or_else(|| s.clone(), |f| f.to_string_lossy().into_owned()),
        other => other.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flatten_keys_arrays_by_identity_fields_and_skips_strings() {
        let v: Value = serde_json::json!({
            "states": [
                {"fault": "healthy", "gms_n_per_m": {"mean": 4.0e8, "min": 3.0e8}},
                {"fault": "CT2", "gms_n_per_m": {"mean": 3.9e8}}
            ],
            "results": [{"file": "/tmp/x/a.json", "block": 1, "hi": 2.5}],
            "plain": [1.0, 2.0],
            "out": "/tmp/somewhere",
            "ok": true
        });
        let mut got = Vec::new();
        flatten("", &v, &mut got);
        let keys: Vec<&str> = got.iter().map(|(k, _)| k.as_str()).collect();
        assert_eq!(
            keys,
            vec![
                "plain[0]",
                "plain[1]",
                "results[file=a.json,block=1].hi",
                "states[fault=healthy].gms_n_per_m.mean",
                "states[fault=healthy].gms_n_per_m.min",
                "states[fault=CT2].gms_n_per_m.mean",
            ]
        );
        assert_eq!(got[2].1, 2.5);
    }
}
