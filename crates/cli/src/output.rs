//! Printing results: one JSON object under `--json`, readable text otherwise; atomic writes.

use std::io::Write;
use std::path::Path;

use anyhow::Context;
use gear_experiment::OutDir;

/// What a subcommand returns: the JSON object, the text shown without `--json`, and the
/// warnings (questionable but legal input).
#[derive(Debug)]
pub struct Report {
    /// The machine-readable result (always a JSON object).
    pub json: serde_json::Value,
    /// The human-readable result.
    pub text: String,
    /// Warnings: printed on stderr (`warning: …`) and, under `--json`, the object's
    /// `warnings` array (always present, empty when there are none).
    pub warnings: Vec<String>,
}

impl Report {
    /// A report from a JSON value and its readable form.
    pub fn new(json: serde_json::Value, text: impl Into<String>) -> Self {
        Self {
            json,
            text: text.into(),
            warnings: Vec::new(),
        }
    }

    /// The report with `warnings` added.
    pub fn with_warnings(mut self, warnings: impl IntoIterator<Item = String>) -> Self {
        self.warnings.extend(warnings);
        self
    }
}

/// Prints a successful result: the warnings on stderr, then the JSON object (with its
/// `warnings` array) or the text on stdout.
pub fn emit(json: bool, report: &Report) {
    for w in &report.warnings {
        eprintln!("warning: {w}");
    }
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    let res = if json {
        let mut value = report.json.clone();
        if let Some(obj) = value.as_object_mut() {
            // A command that already lists warnings of its own keeps them, ours follow.
            let entry = obj
                .entry("warnings")
                .or_insert_with(|| serde_json::Value::Array(Vec::new()));
            if let Some(list) = entry.as_array_mut() {
                list.extend(report.warnings.iter().map(|w| serde_json::json!(w)));
            }
        }
        writeln!(out, "{value}")
    } else {
        writeln!(out, "{}", report.text.trim_end())
    };
    if res.is_err() {
        // stdout closed (e.g. piped into `head`): nothing sensible left to do.
        std::process::exit(1);
    }
}

/// Prints a usage error under `--json`: the message on stderr, `{"error": …}` on stdout.
pub fn emit_usage_error(msg: &str) {
    eprintln!("error: {msg}");
    let _ = writeln!(
        std::io::stdout().lock(),
        "{}",
        serde_json::json!({ "error": msg })
    );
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

/// Writes a JSON value atomically, pretty-printed.
pub fn write_json(path: &Path, value: &serde_json::Value) -> anyhow::Result<()> {
    let s = serde_json::to_string_pretty(value)?;
    write_atomic(path, s.as_bytes())
}

/// Writes a CSV table to `rel` below `out` (confined and atomic): a header line and rows of
/// numbers. Returns the final path.
pub fn csv_in(
    out: &OutDir,
    rel: &str,
    header: &[&str],
    rows: impl IntoIterator<Item = Vec<f64>>,
) -> anyhow::Result<std::path::PathBuf> {
    let file = out.stream(rel)?;
    let path = out.path(rel)?;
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
    Ok(file.commit()?)
}

/// Writes a JSON value to `rel` below `out`, pretty-printed (confined and atomic).
pub fn json_in(
    out: &OutDir,
    rel: &str,
    value: &serde_json::Value,
) -> anyhow::Result<std::path::PathBuf> {
    Ok(out.write_json(rel, value)?)
}

/// The path of a plot `rel` below `out` (the name checked to stay inside it; the folder
/// exists).
pub fn plot_in(out: &OutDir, rel: &str) -> anyhow::Result<std::path::PathBuf> {
    Ok(out.path(rel)?)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]

    /// Issue 13: a failed PNG write said only the encoder's error. A non-empty folder at the
    /// plot's own path makes the final rename fail: the message must name the plot's path, and
    /// the exclusive temporary file must not be left behind.
    #[test]
    fn a_failed_png_write_names_the_path() {
        let dir = std::env::temp_dir().join(format!("gearlab-png-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let path = dir.join("fig.png");
        std::fs::create_dir_all(path.join("occupied")).unwrap();
        let panel = crate::plot::Panel {
            title: "t".into(),
            x_label: "x".into(),
            y_label: "y".into(),
            series: vec![crate::plot::Series::line(
                "s",
                vec![0.0, 1.0],
                vec![1.0, 2.0],
            )],
            ..crate::plot::Panel::default()
        };
        let err = crate::plot::draw(&path, &[panel], 300, 200).unwrap_err();
        let msg = super::message(&err);
        assert!(msg.contains(&path.display().to_string()), "{msg}");
        let left: Vec<String> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .filter(|n| n.contains("gearlab-tmp"))
            .collect();
        assert!(left.is_empty(), "temporary files left: {left:?}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
