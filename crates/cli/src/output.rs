//! Printing results: one JSON object under `--json`, readable text otherwise; atomic writes.

use std::io::Write;
use std::path::Path;

use anyhow::Context;

/// What a subcommand returns: the JSON object, and the text shown without `--json`.
#[derive(Debug)]
pub struct Report {
    /// The machine-readable result (always a JSON object).
    pub json: serde_json::Value,
    /// The human-readable result.
    pub text: String,
}

impl Report {
    /// A report from a JSON value and its readable form.
    pub fn new(json: serde_json::Value, text: impl Into<String>) -> Self {
        Self {
            json,
            text: text.into(),
        }
    }
}

/// Prints a successful result.
pub fn emit(json: bool, report: &Report) {
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    let res = if json {
        writeln!(out, "{}", report.json)
    } else {
        writeln!(out, "{}", report.text.trim_end())
    };
    if res.is_err() {
        // stdout closed (e.g. piped into `head`): nothing sensible left to do.
        std::process::exit(1);
    }
}

/// Prints an error: the full cause chain on stderr, and `{"error": …}` on stdout under `--json`.
pub fn emit_error(json: bool, err: &anyhow::Error) {
    let msg = message(err);
    eprintln!("error: {msg}");
    if json {
        // A closed stdout (piped into `head`) must not turn an error into a panic.
        let _ = writeln!(
            std::io::stdout().lock(),
            "{}",
            serde_json::json!({ "error": msg })
        );
    }
}

/// The error and its causes, joined by `: `, leaving out a cause whose text the message
/// already holds (library errors often include their source's text in their own).
pub fn message(err: &anyhow::Error) -> String {
    let mut msg = err.to_string();
    for cause in err.chain().skip(1) {
        let c = cause.to_string();
        if !msg.contains(&c) {
            msg.push_str(": ");
            msg.push_str(&c);
        }
    }
    msg
}

/// Writes `bytes` to `path` atomically (gear-experiment's one write module: an exclusive
/// random temporary file in the same folder, then a rename; the temporary file is removed on
/// error).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> anyhow::Result<()> {
    gear_experiment::write::write_atomic(path, bytes)?;
    Ok(())
}

/// Writes a CSV table atomically: a header line and rows of numbers.
pub fn write_csv(
    path: &Path,
    header: &[&str],
    rows: impl IntoIterator<Item = Vec<f64>>,
) -> anyhow::Result<()> {
    let file = gear_experiment::write::AtomicFile::create(path)?;
    let mut w = csv::Writer::from_writer(file);
    w.write_record(header)
        .with_context(|| format!("writing {}", path.display()))?;
    for row in rows {
        w.write_record(row.iter().map(|v| format!("{v:e}")))
            .with_context(|| format!("writing {}", path.display()))?;
    }
    let file = w
        .into_inner()
        .map_err(|e| anyhow::anyhow!("writing {}: {}", path.display(), e.error()))?;
    file.commit()?;
    Ok(())
}

/// Writes a JSON value atomically, pretty-printed.
pub fn write_json(path: &Path, value: &serde_json::Value) -> anyhow::Result<()> {
    let s = serde_json::to_string_pretty(value)?;
    write_atomic(path, s.as_bytes())
}
