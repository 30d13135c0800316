//! `cargo xtask phm09 --data DIR [--out DIR] [--gearlab EXE]`: the PHM09 study
//! (docs/phm09-study.md). `--gearlab` runs a given `gearlab` executable (e.g. a release build)
//! instead of building the test build's.
//!
//! File-level splits: train on the healthy build's run 1 (its four files: 30 and 50 Hz, High
//! and Low load), test its run 2 and both runs of every other build; then the reverse. One
//! model per split mixes both speeds and loads (condition label = load, speed groups from the
//! tachometer). Both accelerometers: each split is one `gearlab evaluate --manifest --channel
//! input_side --channel output_side`, which evaluates each channel on its own and adds one
//! verdict per recording from both. Writes the manifests, each evaluation
//! (`train-runN/CHANNEL/` per channel, `train-runN/evaluation.json` with both and the
//! per-recording verdicts), and `study.md` (the table case × speed × load, per channel and per
//! recording, and the acceptance figures) under `--out` (default `target/phm09`).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde_json::Value;

use crate::{gearlab, root};

/// The builds of the subset: case number, state label, expected diagnosis.
const CASES: [(u32, &str, &str); 6] = [
    (1, "healthy", "healthy"),
    (2, "chipped_24T", "idler/24"),
    (3, "broken_24T_bearing_bent", "idler/24"),
    (4, "bearing_imbalance", "other"),
    (5, "broken_24T_bearing", "idler/24"),
    (6, "bent_input_shaft", "other"),
];
const SPEEDS: [u32; 2] = [30, 50];
const LOADS: [&str; 2] = ["High", "Low"];
const CHANNELS: [&str; 2] = ["input_side", "output_side"];
/// The channel column of the per-recording rows.
const RECORDING: &str = "both";

/// Options of the study.
pub struct Options {
    /// Folder of the 48 zips.
    pub data: PathBuf,
    /// Output folder.
    pub out: PathBuf,
    /// A `gearlab` executable to run instead of building one.
    pub gearlab: Option<PathBuf>,
}

/// Parses `--data DIR` (or `PHM09_DATA`) and `--out DIR`.
pub fn parse(rest: &[String]) -> Result<Options, String> {
    let mut data = std::env::var_os("PHM09_DATA").map(PathBuf::from);
    let mut out = root().join("target/phm09");
    let mut gearlab = None;
    let mut it = rest.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--gearlab" => {
                gearlab = Some(PathBuf::from(
                    it.next().ok_or("--gearlab needs an executable")?,
                ));
            }
            "--data" => data = Some(PathBuf::from(it.next().ok_or("--data needs a folder")?)),
            "--out" => out = PathBuf::from(it.next().ok_or("--out needs a folder")?),
            other => return Err(format!("unknown argument {other:?}")),
        }
    }
    let data = data.ok_or(
        "give --data DIR (the folder of the PHM09 helical zips, helical{1..6}_{30,50}hz_*) or \
         set PHM09_DATA",
    )?;
    Ok(Options { data, out, gearlab })
}

fn file_name(c: u32, s: u32, l: &str, r: u32) -> String {
    format!("helical{c}_{s}hz_{l}_{r}.zip")
}

/// The manifest of the split that trains on run `train`.
fn manifest(data: &Path, train: u32) -> String {
    let mut m = String::from("path,condition,state,split,expect\n");
    for (c, state, expect) in CASES {
        for s in SPEEDS {
            for l in LOADS {
                for r in [1, 2] {
                    let split = if c == 1 && r == train {
                        "train"
                    } else {
                        "test"
                    };
                    m.push_str(&format!(
                        "{},{l},{state},{split},{expect}\n",
                        data.join(file_name(c, s, l, r)).display()
                    ));
                }
            }
        }
    }
    m
}

/// One test file's outcome, as read from an evaluation.
#[derive(Debug, Clone)]
struct Outcome {
    case: u32,
    speed: u32,
    load: String,
    alarm: bool,
    kind: String,
    gear: String,
    file_sigma: f64,
    expect_ok: bool,
    /// Other anomalies listed beside the verdict (`other_anomalies`).
    n_other_anomalies: usize,
}

fn parse_name(file: &str) -> Option<(u32, u32, String)> {
    let name = Path::new(file).file_name()?.to_str()?;
    let rest = name.strip_prefix("helical")?;
    let mut parts = rest.trim_end_matches(".zip").split('_');
    let c = parts.next()?.parse().ok()?;
    let s = parts.next()?.trim_end_matches("hz").parse().ok()?;
    let l = parts.next()?.to_string();
    Some((c, s, l))
}

fn outcomes(ev: &Value) -> Vec<Outcome> {
    let mut v = Vec::new();
    for f in ev["files"].as_array().into_iter().flatten() {
        let Some((case, speed, load)) = f["file"].as_str().and_then(parse_name) else {
            continue;
        };
        let gear = match (f["shaft"].as_str(), f["teeth"].as_u64()) {
            (Some(s), Some(z)) => format!("{s}/{z}"),
            _ => "-".into(),
        };
        v.push(Outcome {
            case,
            speed,
            load,
            alarm: f["alarm"].as_bool().unwrap_or(false),
            kind: f["kind"].as_str().unwrap_or("?").to_string(),
            gear,
            file_sigma: f["file_sigma"].as_f64().unwrap_or(f64::NAN),
            expect_ok: f["expect_ok"].as_bool().unwrap_or(false),
            n_other_anomalies: f["other_anomalies"].as_array().map_or(0, Vec::len),
        });
    }
    v
}

/// Cell AUC (vs held-out healthy blocks of the same load and speed) per (case, speed, load).
fn cell_aucs(ev: &Value) -> BTreeMap<(u32, u32, String), f64> {
    let mut m = BTreeMap::new();
    for c in ev["cells"].as_array().into_iter().flatten() {
        let Some(auc) = c["auc"].as_f64() else {
            continue;
        };
        let Some(first) = c["files"]
            .as_array()
            .and_then(|a| a.first())
            .and_then(Value::as_str)
        else {
            continue;
        };
        if let Some(k) = parse_name(first) {
            m.insert(k, auc);
        }
    }
    m
}

fn median(mut v: Vec<f64>) -> f64 {
    v.retain(|x| x.is_finite());
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

fn frac(n: usize, d: usize) -> String {
    if d == 0 {
        "-".into()
    } else {
        format!("{n}/{d} ({:.0} %)", 100.0 * n as f64 / d as f64)
    }
}

/// Runs the study.
pub fn run(opts: &Options) -> Result<(), String> {
    if !opts.data.join(file_name(1, 30, "High", 1)).is_file() {
        return Err(format!(
            "{} does not hold the PHM09 helical zips ({} missing)",
            opts.data.display(),
            file_name(1, 30, "High", 1)
        ));
    }
    std::fs::create_dir_all(&opts.out)
        .map_err(|e| format!("cannot create {}: {e}", opts.out.display()))?;
    let exe = match &opts.gearlab {
        Some(p) if p.is_file() => p.clone(),
        Some(p) => return Err(format!("--gearlab {}: no such file", p.display())),
        None => gearlab::build()?,
    };
    let rig = root().join("configs/phm09-helical.toml");
    // (train run, channel) -> evaluation summary; train run -> per-recording summary.
    let mut evs: BTreeMap<(u32, &str), Value> = BTreeMap::new();
    let mut recs: BTreeMap<u32, Value> = BTreeMap::new();
    for train in [1u32, 2] {
        let mpath = opts.out.join(format!("manifest-train-run{train}.csv"));
        std::fs::write(&mpath, manifest(&opts.data, train))
            .map_err(|e| format!("cannot write {}: {e}", mpath.display()))?;
        let out = opts.out.join(format!("train-run{train}"));
        let mut args: Vec<String> = vec![
            "evaluate".into(),
            "--rig".into(),
            rig.display().to_string(),
            "--manifest".into(),
            mpath.display().to_string(),
            "--shaft".into(),
            "idler".into(),
            "--gear".into(),
            "24".into(),
            "--out".into(),
            out.display().to_string(),
        ];
        for ch in CHANNELS {
            args.push("--channel".into());
            args.push(ch.into());
        }
        let v = gearlab::run_json(&exe, &args)?;
        for ch in CHANNELS {
            evs.insert((train, ch), v["summary"]["channels"][ch].clone());
        }
        recs.insert(train, v["summary"]["recording"].clone());
    }
    let md = table(&evs, &recs);
    let path = opts.out.join("study.md");
    std::fs::write(&path, &md).map_err(|e| format!("cannot write {}: {e}", path.display()))?;
    println!("{md}");
    eprintln!("wrote {}", path.display());
    Ok(())
}

/// The acceptance figures of one set of outcomes: (healthy quiet, healthy median σ, gear
/// named, other, named with a coexisting anomaly listed) as `n/d (p %)` strings.
fn figures(all: &[&Outcome]) -> [String; 5] {
    let is_gear_case = |c: u32| matches!(c, 2 | 3 | 5);
    let healthy: Vec<&&Outcome> = all.iter().filter(|o| o.case == 1).collect();
    let gear: Vec<&&Outcome> = all.iter().filter(|o| is_gear_case(o.case)).collect();
    let other: Vec<&&Outcome> = all.iter().filter(|o| matches!(o.case, 4 | 6)).collect();
    let named: Vec<&&&Outcome> = gear.iter().filter(|o| o.expect_ok).collect();
    [
        frac(healthy.iter().filter(|o| !o.alarm).count(), healthy.len()),
        format!(
            "{:.2}",
            median(healthy.iter().map(|o| o.file_sigma).collect())
        ),
        frac(gear.iter().filter(|o| o.expect_ok).count(), gear.len()),
        frac(
            other
                .iter()
                .filter(|o| o.alarm && o.kind == "other")
                .count(),
            other.len(),
        ),
        frac(
            named.iter().filter(|o| o.n_other_anomalies > 0).count(),
            named.len(),
        ),
    ]
}

fn table(evs: &BTreeMap<(u32, &str), Value>, recs: &BTreeMap<u32, Value>) -> String {
    let mut md = String::from(
        "| case | speed | load | split (train run) | channel | AUC | median σ | alarm | kind | gear |\n\
         | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n",
    );
    // Per channel, then per recording (channel `both`).
    let mut rows: BTreeMap<(u32, &str), &Value> = BTreeMap::new();
    for ((train, ch), ev) in evs {
        rows.insert((*train, ch), ev);
    }
    for (train, ev) in recs {
        rows.insert((*train, RECORDING), ev);
    }
    let mut all: Vec<(u32, &str, Outcome)> = Vec::new();
    for ((train, ch), ev) in &rows {
        for o in outcomes(ev) {
            all.push((*train, ch, o));
        }
    }
    for (c, _, _) in CASES {
        for s in SPEEDS {
            for l in LOADS {
                for ((train, ch), ev) in &rows {
                    let aucs = cell_aucs(ev);
                    let mine: Vec<&Outcome> = all
                        .iter()
                        .filter(|(t, h, o)| {
                            t == train && h == ch && o.case == c && o.speed == s && o.load == l
                        })
                        .map(|(_, _, o)| o)
                        .collect();
                    if mine.is_empty() {
                        continue;
                    }
                    let auc = aucs
                        .get(&(c, s, l.to_string()))
                        .map_or("-".into(), |a| format!("{a:.3}"));
                    let med = median(mine.iter().map(|o| o.file_sigma).collect());
                    let alarms = mine.iter().filter(|o| o.alarm).count();
                    let kinds: Vec<&str> = mine.iter().map(|o| o.kind.as_str()).collect();
                    let gears: Vec<&str> = mine.iter().map(|o| o.gear.as_str()).collect();
                    md.push_str(&format!(
                        "| {c} | {s} Hz | {l} | {train} | {ch} | {auc} | {med:.2} | {alarms}/{} | {} | {} |\n",
                        mine.len(),
                        kinds.join(", "),
                        gears.join(", ")
                    ));
                }
            }
        }
    }
    // Acceptance figures.
    let is_gear_case = |c: u32| matches!(c, 2 | 3 | 5);
    let mut min_auc = f64::INFINITY;
    let mut n_auc = 0;
    let mut n_auc_ok = 0;
    for ev in evs.values() {
        for ((c, _, _), a) in cell_aucs(ev) {
            if is_gear_case(c) {
                min_auc = min_auc.min(a);
                n_auc += 1;
                n_auc_ok += usize::from(a >= 0.99);
            }
        }
    }
    let per_channel: Vec<&Outcome> = all
        .iter()
        .filter(|x| x.1 != RECORDING)
        .map(|x| &x.2)
        .collect();
    let per_recording: Vec<&Outcome> = all
        .iter()
        .filter(|x| x.1 == RECORDING)
        .map(|x| &x.2)
        .collect();
    let fc = figures(&per_channel);
    let fr = figures(&per_recording);
    md.push_str(
        "\n| acceptance figure | target | per channel (each sensor judged alone) | per recording (one verdict from both sensors) |\n| --- | --- | --- | --- |\n",
    );
    md.push_str(&format!(
        "| sensitive-HI AUC, cases 2, 3, 5 vs held-out healthy (per case × speed × load × split × channel) | ≥ 0.99 everywhere | min {min_auc:.3}; {} cells ≥ 0.99 | - |\n",
        frac(n_auc_ok, n_auc)
    ));
    let labels = [
        ("held-out healthy files with alarm = false", "≥ 90 %"),
        (
            "held-out healthy median σ (idler/24 sensitive, file σ; per recording the larger of the channels)",
            "< 3",
        ),
        (
            "gear-fault files (2, 3, 5): alarm, kind = gear, idler/24",
            "≥ 90 %",
        ),
        (
            "no-gear-fault files (4, 6): alarm and kind = other",
            "≥ 80 %",
        ),
        (
            "gear-fault files named idler/24 with a coexisting anomaly listed",
            "(information)",
        ),
    ];
    for (i, (what, target)) in labels.iter().enumerate() {
        md.push_str(&format!("| {what} | {target} | {} | {} |\n", fc[i], fr[i]));
    }
    let auc_of = |ev: &Value| {
        ev["gear_evidence_auc"]
            .as_f64()
            .map_or("-".into(), |a| format!("{a:.3}"))
    };
    for train in [1u32, 2] {
        let chans: Vec<String> = CHANNELS
            .iter()
            .map(|ch| format!("{ch} {}", evs.get(&(train, *ch)).map_or("-".into(), auc_of)))
            .collect();
        md.push_str(&format!(
            "| gear-evidence AUC (evidence ratio) 2, 3, 5 vs 4, 6 (train run {train}) | ≥ 0.9 | {} | {} |\n",
            chans.join(", "),
            recs.get(&train).map_or("-".into(), auc_of)
        ));
    }
    // An evaluation's alarm thresholds, "7.17, 7.17" (∞ where none).
    let listed = |ev: &Value| -> String {
        ev["alarm_thresholds"]
            .as_array()
            .into_iter()
            .flatten()
            .map(|t| t.as_f64().map_or("∞".into(), |t| format!("{t:.2}")))
            .collect::<Vec<String>>()
            .join(", ")
    };
    let thresholds: Vec<String> = evs
        .iter()
        .map(|((train, ch), ev)| format!("train run {train}, {ch}: {}", listed(ev)))
        .chain(
            recs.iter()
                .map(|(train, ev)| format!("train run {train}, per recording: {}", listed(ev))),
        )
        .collect();
    md.push_str(&format!(
        "\nAlarm thresholds (file σ; Student-t bound, false-alarm rate {} per file): {}.\n",
        evs.values()
            .next()
            .and_then(|e| e["false_alarm_rate"].as_f64())
            .map_or("-".into(), |a| a.to_string()),
        thresholds.join("; ")
    ));
    md
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn figures_count_each_group_against_its_own_target() {
        let o = |case: u32, alarm: bool, kind: &str, ok: bool, sigma: f64| Outcome {
            case,
            speed: 30,
            load: "High".into(),
            alarm,
            kind: kind.into(),
            gear: "-".into(),
            file_sigma: sigma,
            expect_ok: ok,
            n_other_anomalies: usize::from(ok),
        };
        let all = [
            o(1, false, "healthy", true, 0.5),
            o(1, true, "other", false, 9.0),
            o(2, true, "gear", true, 20.0),
            o(5, true, "other", false, 30.0),
            o(4, true, "other", false, 40.0),
            o(6, true, "gear", false, 50.0),
            o(6, false, "healthy", false, 1.0),
        ];
        let refs: Vec<&Outcome> = all.iter().collect();
        let f = figures(&refs);
        assert_eq!(f[0], "1/2 (50 %)");
        assert_eq!(f[1], "4.75");
        assert_eq!(f[2], "1/2 (50 %)");
        // `other` needs the alarm: the quiet build-6 file does not count.
        assert_eq!(f[3], "1/3 (33 %)");
        assert_eq!(f[4], "1/1 (100 %)");
    }

    #[test]
    fn manifests_split_by_run_and_names_parse_back() {
        let m = manifest(Path::new("/d"), 1);
        // 6 cases × 2 speeds × 2 loads × 2 runs, plus the header.
        assert_eq!(m.lines().count(), 49);
        assert_eq!(
            m.lines().filter(|l| l.ends_with(",train,healthy")).count(),
            4
        );
        assert!(m.contains("/d/helical1_30hz_High_1.zip,High,healthy,train,healthy"));
        assert!(m.contains("/d/helical1_30hz_High_2.zip,High,healthy,test,healthy"));
        assert!(m.contains("/d/helical4_50hz_Low_1.zip,Low,bearing_imbalance,test,other"));
        assert_eq!(
            parse_name("/d/helical5_50hz_Low_2.zip"),
            Some((5, 50, "Low".to_string()))
        );
    }
}
