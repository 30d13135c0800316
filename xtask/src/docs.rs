//! `cargo xtask docs`: runs every command of the `sh` blocks of `README.md` and
//! `docs/tutorial.md` against the built `gearlab` in a temporary folder (holding a copy of
//! `configs/`), and checks what the text promises of their output.
//!
//! Skipped, each with a printed line: `cargo …` commands (the build and the CI gate themselves),
//! and commands reading the PHM09 recordings under `phm09/` (not in the repository).
//! The default campaign (`… experiment` without a CONFIG) runs with a reduced campaign of the
//! same states and speeds — 4 healthy and 1 faulty record of 0.5 s per state and speed instead
//! of 40 + 8 of 1 s — so the check takes seconds, not minutes.

use std::path::{Path, PathBuf};
use std::process::Command;

use crate::{gearlab, root};

/// The reduced default campaign (same states and speeds as `configs/paper-campaign.toml`).
const REDUCED: &str = r#"[campaign]
name = "docs check: reduced default campaign"
speeds_rps = [45.0, 30.0]
records_per_state = 1
healthy_records = 4
seconds_per_record = 0.5
revs_per_block = 2
seed = 2026
train_fraction = 0.75
channel = "vertical"

[overrides]
"simulation.snr_db" = 20.0
"simulation.speed_fluctuation_percent" = 0.3
"#;

/// The commands of the `sh` blocks of `text`: continuation lines joined, comments dropped.
pub fn commands(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut in_block = false;
    let mut cur = String::new();
    let mut heredoc: Option<String> = None;
    for line in text.lines() {
        let t = line.trim();
        // A here-document's body is data, not commands; the command that opens it is kept.
        if let Some(end) = &heredoc {
            if t == end {
                heredoc = None;
            }
            continue;
        }
        if in_block && let Some(i) = t.find("<<") {
            heredoc = Some(t[i + 2..].trim().trim_matches(['\'', '"']).to_string());
        }
        if t.starts_with("```") {
            in_block = !in_block && t == "```sh";
            continue;
        }
        if !in_block {
            continue;
        }
        let code = match t.find(" #") {
            Some(i) => t[..i].trim_end(),
            None if t.starts_with('#') => "",
            None => t,
        };
        if let Some(head) = code.strip_suffix('\\') {
            cur.push_str(head.trim_end());
            cur.push(' ');
            continue;
        }
        cur.push_str(code);
        let c = cur.trim().to_string();
        if !c.is_empty() {
            out.push(c);
        }
        cur.clear();
    }
    out
}

fn copy_dir(from: &Path, to: &Path) -> Result<(), String> {
    std::fs::create_dir_all(to).map_err(|e| format!("creating {}: {e}", to.display()))?;
    let rd = std::fs::read_dir(from).map_err(|e| format!("reading {}: {e}", from.display()))?;
    for entry in rd.flatten() {
        let p = entry.path();
        if p.is_file() {
            std::fs::copy(&p, to.join(entry.file_name()))
                .map_err(|e| format!("copying {}: {e}", p.display()))?;
        }
    }
    Ok(())
}

/// What the docs promise of one command's output, checked in `dir` (the temp folder).
fn check_promises(args: &[String], dir: &Path, stdout: &str) -> Result<(), String> {
    let out_of = |flag: &str| -> Option<PathBuf> {
        let i = args.iter().position(|a| a == flag)?;
        args.get(i + 1).map(|p| dir.join(p))
    };
    let need = |p: PathBuf| -> Result<(), String> {
        if p.exists() {
            Ok(())
        } else {
            Err(format!("{} promised but missing", p.display()))
        }
    };
    match args.first().map(String::as_str) {
        Some("experiment") if !args.iter().any(|a| a == "--dry-run") => {
            let out = out_of("--out").ok_or("experiment without --out")?;
            let summary = std::fs::read_to_string(out.join("summary.md"))
                .map_err(|e| format!("summary.md: {e}"))?;
            for section in ["## Evaluation", "## Paper vs this run", "## Figures"] {
                if !summary.contains(section) {
                    return Err(format!("summary.md lacks {section:?}"));
                }
            }
            for fig in ["fig06", "fig07", "fig08", "fig10", "fig11"] {
                for speed in ["45rps", "30rps"] {
                    let name = format!(
                        "{fig}_{}_v0_{speed}.png",
                        match fig {
                            "fig06" => "gms_sa",
                            "fig07" => "spectrum_map",
                            "fig08" => "trends",
                            "fig10" => "segments",
                            _ => "hi",
                        }
                    );
                    need(out.join("figures").join(name))?;
                }
            }
            let claims = std::fs::read_to_string(out.join("claims.json"))
                .map_err(|e| format!("claims.json: {e}"))?;
            let v: serde_json::Value =
                serde_json::from_str(&claims).map_err(|e| format!("claims.json: {e}"))?;
            let n = v.as_array().map_or(0, Vec::len);
            if n < 10 {
                return Err(format!(
                    "claims.json has {n} claims, the docs list at least 10"
                ));
            }
        }
        Some("faults") => {
            if let Some(d) = out_of("--plot") {
                need(d.join("masks.png"))?;
            }
            for s in ["healthy", "CT1", "BT6", "MT"] {
                if !stdout.contains(s) {
                    return Err(format!("faults does not list {s}"));
                }
            }
        }
        // The docs: contact ratios and the slice count of the config (60 in the paper rig).
        Some("geometry") if !stdout.contains("contact ratio") || !stdout.contains("60 of") => {
            return Err("geometry does not print the contact ratios and 60 slices".into());
        }
        Some("stiffness") => {
            let out = out_of("--out").ok_or("stiffness without --out")?;
            need(out.join("gms-revolution.png"))?;
            need(out.join("single-pair.png"))?;
        }
        Some("simulate") => {
            let out = out_of("--out").ok_or("simulate without --out")?;
            let n = std::fs::read_dir(&out)
                .map(|rd| {
                    rd.flatten()
                        .filter(|e| e.file_name().to_string_lossy().ends_with(".png"))
                        .count()
                })
                .unwrap_or(0);
            if n == 0 {
                return Err("simulate wrote no plot".into());
            }
        }
        _ => {}
    }
    Ok(())
}

/// Runs the documented commands; fails on the first one that fails or breaks a promise.
pub fn run() -> Result<(), String> {
    let exe = gearlab::build()?;
    let tmp = std::env::temp_dir().join(format!("gearlab-docs-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&tmp);
    copy_dir(&root().join("configs"), &tmp.join("configs"))?;
    let reduced = tmp.join("reduced-campaign.toml");
    std::fs::write(&reduced, REDUCED).map_err(|e| format!("{}: {e}", reduced.display()))?;
    let (mut ran, mut skipped) = (0usize, 0usize);
    for doc in ["README.md", "docs/tutorial.md"] {
        let text = std::fs::read_to_string(root().join(doc)).map_err(|e| format!("{doc}: {e}"))?;
        for cmd in commands(&text) {
            let words: Vec<String> = cmd.split_whitespace().map(str::to_string).collect();
            let phm09 = words.iter().any(|w| {
                w.split(['=', ','])
                    .any(|p| p.starts_with("phm09/") || p.starts_with("../shared"))
            });
            // A manifest lists PHM09 recordings too (the tutorial's `train.csv`/`test.csv`).
            let phm09 = phm09
                || words.iter().any(|w| w == "--manifest")
                || (words.first().map(String::as_str) == Some("cat") && cmd.contains(".csv"));
            if phm09 {
                println!("docs: skip (needs the PHM09 recordings in phm09/): {cmd}");
                skipped += 1;
                continue;
            }
            let args: Vec<String> = match words.first().map(String::as_str) {
                Some("gearlab") => words[1..].to_vec(),
                Some("cargo") => match words.iter().position(|w| w == "--") {
                    Some(i) if words.get(1).map(String::as_str) == Some("run") => {
                        words[i + 1..].to_vec()
                    }
                    _ => {
                        println!("docs: skip (a cargo build/CI command): {cmd}");
                        skipped += 1;
                        continue;
                    }
                },
                Some("cp") if words.len() == 3 => {
                    std::fs::copy(tmp.join(&words[1]), tmp.join(&words[2]))
                        .map_err(|e| format!("{doc}: {cmd}: {e}"))?;
                    ran += 1;
                    continue;
                }
                _ => {
                    println!("docs: skip (not a gearlab command): {cmd}");
                    skipped += 1;
                    continue;
                }
            };
            let mut args = args;
            // The default campaign runs reduced (see the module comment).
            if args.first().map(String::as_str) == Some("experiment")
                && args.get(1).is_none_or(|a| a.starts_with('-'))
            {
                args.insert(1, reduced.display().to_string());
                if !args.iter().any(|a| a == "--out") {
                    args.extend(["--out".to_string(), "out/campaign".to_string()]);
                }
            }
            println!("docs: {doc}: gearlab {}", args.join(" "));
            let out = Command::new(&exe)
                .args(&args)
                .current_dir(&tmp)
                .output()
                .map_err(|e| format!("cannot start {}: {e}", exe.display()))?;
            if !out.status.success() {
                return Err(format!(
                    "{doc}: `{cmd}` failed ({}):\n{}",
                    out.status,
                    String::from_utf8_lossy(&out.stderr)
                ));
            }
            let stdout = String::from_utf8_lossy(&out.stdout);
            check_promises(&args, &tmp, &stdout).map_err(|e| format!("{doc}: `{cmd}`: {e}"))?;
            ran += 1;
        }
    }
    let _ = std::fs::remove_dir_all(&tmp);
    println!("docs: {ran} command(s) run and checked, {skipped} skipped (listed above)");
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn commands_join_continuations_and_drop_comments() {
        // Reference: a hand-written block and the commands a reader would type.
        let t = "x\n```sh\ngearlab a --b \\\n    c   # note\n# only a comment\ncp x y\ncat > m.csv <<CSV\npath\nf.zip\nCSV\n```\n```toml\nk = 1\n```\n";
        assert_eq!(
            commands(t),
            vec!["gearlab a --b c", "cp x y", "cat > m.csv <<CSV"]
        );
    }
}
