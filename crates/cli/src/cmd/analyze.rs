//! `gearlab analyze --rig RIG FILE… [--shaft NAME] [--channel NAME] [--revs-per-block K]
//! --out DIR`: order tracking of measured or simulated vibration. Per file: tachometer pulses
//! and their check, angular resampling of the chosen shaft, synchronous average(s), residual,
//! difference signal and its envelope, order spectrum.
//!
//! Files in `DIR/<file stem>/` (the stem made a safe folder name, `-2`, `-3`, … added when
//! two files share one; every write stays below DIR): `sa.csv` (angle in revolutions, SA, residual, difference,
//! envelope of the difference), `sa.npy`, `residual.npy`, `difference.npy`, `envelope.npy`,
//! `spectrum.csv` / `spectrum.npy` (SA order amplitudes), `blocks.csv` (one SA per block of K
//! revolutions, when `--revs-per-block` is given), `summary.json`, and the plots `sa.<fmt>` (SA
//! and difference signal) and `spectrum.<fmt>` (order spectrum with gearmesh harmonics as
//! vertical lines and their ±1, ±2 sidebands as markers). A file whose tachometer shows
//! missing or extra pulses is reported with the problems and not averaged.
//!
//! Text, zipped text, `.npy` and WAV files need `--rig`; a gearlab record (`.json` sidecar)
//! describes its own rig when `--rig` is omitted.

use std::path::{Path, PathBuf};

use anyhow::bail;
use order_tracking::io::{npy, record};
use order_tracking::{Analysis, AnalysisOptions, Rig, analyze, pipeline, read_measurement};
use serde_json::json;

use crate::cmd::Ctx;
use crate::output::{Report, csv_in, json_in, plot_in};
use crate::plot::{Panel, Series, draw};
use gear_experiment::OutDir;

/// Arguments of `gearlab analyze`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Measurement files: .txt/.csv/.dat (columns), .zip (one text table), .wav, .npy, or a
    /// gearlab record sidecar (.json).
    #[arg(required = true)]
    pub files: Vec<PathBuf>,
    /// Rig description (TOML: sample rate, channels, tachometer, shafts, gears).
    #[arg(long)]
    pub rig: Option<PathBuf>,
    /// Shaft to average on (default: the rig's default shaft, else the tachometer shaft).
    #[arg(long)]
    pub shaft: Option<String>,
    /// Vibration channel (default: the rig's default channel, else the first non-tach one).
    #[arg(long)]
    pub channel: Option<String>,
    /// One synchronous average per block of K consecutive revolutions.
    #[arg(long)]
    pub revs_per_block: Option<usize>,
    /// Samples per revolution (power of two; default: automatic).
    #[arg(long)]
    pub samples_per_rev: Option<usize>,
    /// Output folder.
    #[arg(long)]
    pub out: PathBuf,
    /// Plot format: png (default), svg, or both.
    #[arg(long, default_value = "png")]
    pub format: String,
}

/// Ten largest SA spectrum lines (DC excluded), largest first.
fn top_orders(a: &Analysis, n: usize) -> Vec<(usize, f64)> {
    let amp = a.overall.spectrum.amplitudes();
    let mut k: Vec<usize> = (1..amp.len()).collect();
    k.sort_by(|&i, &j| amp[j].total_cmp(&amp[i]));
    k.into_iter().take(n).map(|o| (o, amp[o])).collect()
}

/// Most samples per revolution `--samples-per-rev` may ask for (2²⁰; the automatic choice is
/// the power of two above the samples per revolution at the slowest speed, 2¹¹ for a 30 Hz
/// shaft at 50 kHz).
pub const MAX_SAMPLES_PER_REV: usize = 1 << 20;

/// The output folder of `file` below `--out`: its stem made a safe single name
/// ([`gear_experiment::write::safe_name`]: `..`, `.`, separators and leading dots rewritten),
/// distinct from every folder used before (compared without case, for case-insensitive file
/// systems): `name`, `name-2`, `name-3`, ….
fn out_stem(file: &Path, used: &mut Vec<String>) -> String {
    let raw = file
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "file".to_string());
    let base = gear_experiment::write::safe_name(&raw);
    let taken = |s: &str, used: &[String]| used.iter().any(|u| u.eq_ignore_ascii_case(s));
    let mut stem = base.clone();
    let mut i = 2;
    while taken(&stem, used) {
        stem = format!("{base}-{i}");
        i += 1;
    }
    used.push(stem.clone());
    stem
}

fn rig_for(file: &Path, rig: Option<&Rig>) -> anyhow::Result<Rig> {
    if let Some(r) = rig {
        return Ok(r.clone());
    }
    let is_record = file
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("json"));
    if !is_record {
        bail!(
            "{}: --rig is needed (only gearlab records describe their own rig)",
            file.display()
        );
    }
    Ok(record::read(file)?.rig()?)
}

fn write_outputs(a: &Analysis, dir: &OutDir, format: &str) -> anyhow::Result<serde_json::Value> {
    let b = &a.overall;
    let n = b.sa.len();
    let angle: Vec<f64> = (0..n).map(|i| i as f64 / n as f64).collect();
    let sa_csv = csv_in(
        dir,
        "sa.csv",
        &["angle_rev", "sa", "residual", "difference", "envelope"],
        (0..n).map(|i| {
            vec![
                angle[i],
                b.sa[i],
                b.residual[i],
                b.difference[i],
                b.envelope[i],
            ]
        }),
    )?;
    let npy_out = |name: &str, data: &[f64]| -> anyhow::Result<PathBuf> {
        Ok(dir.write(name, &npy::encode_f64(data))?)
    };
    let sa_npy = npy_out("sa.npy", &b.sa)?;
    npy_out("residual.npy", &b.residual)?;
    let difference_npy = npy_out("difference.npy", &b.difference)?;
    npy_out("envelope.npy", &b.envelope)?;
    let amp = b.spectrum.amplitudes();
    let spectrum_csv = csv_in(
        dir,
        "spectrum.csv",
        &["order", "amplitude"],
        amp.iter().enumerate().map(|(k, v)| vec![k as f64, *v]),
    )?;
    let spectrum_npy = npy_out("spectrum.npy", &amp)?;
    if a.blocks.len() > 1
        || a.blocks
            .first()
            .is_some_and(|x| x.revolutions != b.revolutions)
    {
        let mut header = vec!["angle_rev".to_string()];
        header.extend((0..a.blocks.len()).map(|i| format!("block_{i}")));
        let h: Vec<&str> = header.iter().map(String::as_str).collect();
        csv_in(
            dir,
            "blocks.csv",
            &h,
            (0..n).map(|i| {
                let mut row = vec![angle[i]];
                row.extend(a.blocks.iter().map(|blk| blk.sa[i]));
                row
            }),
        )?;
    }

    // plots
    let sa_plot = plot_in(dir, &format!("sa.{format}"))?;
    draw(
        &sa_plot,
        &[
            Panel {
                title: format!(
                    "Synchronous average, {} shaft ({} revolutions, {:.3} Hz)",
                    a.shaft, a.revolutions, a.speed_hz
                ),
                x_label: "shaft angle (rev)".into(),
                y_label: format!("{}, channel unit (g, V…)", a.channel),
                series: vec![Series::line("SA", angle.clone(), b.sa.clone())],
                ..Panel::default()
            },
            Panel {
                title: "Difference signal (gearmesh ±2 sidebands and shaft orders 1–7 removed)"
                    .into(),
                x_label: "shaft angle (rev)".into(),
                y_label: format!("{}, channel unit (g, V…)", a.channel),
                series: vec![
                    Series::line("difference", angle.clone(), b.difference.clone()),
                    Series::line("envelope", angle, b.envelope.clone()),
                ],
                ..Panel::default()
            },
        ],
        1000,
        320,
    )?;
    let zmax = a.filter.gear_teeth.iter().copied().max().unwrap_or(1) as usize;
    let kmax = (3 * zmax + 10).max(50).min(amp.len() - 1);
    let orders: Vec<f64> = (1..=kmax).map(|k| k as f64).collect();
    let mut gm = Vec::new();
    let (mut sbx, mut sby) = (Vec::new(), Vec::new());
    for (k, &v) in amp.iter().enumerate().take(kmax + 1).skip(1) {
        if a.filter.is_gearmesh(k) {
            gm.push(k as f64);
        } else if a.filter.is_mesh_or_sideband(k) {
            sbx.push(k as f64);
            sby.push(v);
        }
    }
    let spec_plot = plot_in(dir, &format!("spectrum.{format}"))?;
    draw(
        &spec_plot,
        &[Panel {
            title: format!(
                "Order spectrum of the SA, {} shaft (gears {:?})",
                a.shaft, a.filter.gear_teeth
            ),
            x_label: "shaft order".into(),
            y_label: "amplitude, channel unit (g, V…)".into(),
            series: vec![
                Series::line("SA spectrum", orders, amp[1..=kmax].to_vec()),
                Series::points("±1, ±2 sidebands", sbx, sby),
            ],
            vlines: gm,
            vline_label: "gearmesh harmonics".into(),
            log_y: true,
            ..Panel::default()
        }],
        1000,
        420,
    )?;
    Ok(json!({
        "sa_csv": sa_csv,
        "spectrum_csv": spectrum_csv,
        "sa_npy": sa_npy,
        "difference_npy": difference_npy,
        "spectrum_npy": spectrum_npy,
        "sa_plot": sa_plot,
        "spectrum_plot": spec_plot,
    }))
}

/// Runs the subcommand.
pub fn run(args: Args, ctx: &Ctx) -> anyhow::Result<Report> {
    crate::plot::check_format(&args.format)?;
    // every file checked before the first is analysed (its outputs written)
    gear_experiment::health::check_exist(&args.files, "FILE")
        .map_err(crate::cmd::fit::flag_error)?;
    if args.revs_per_block == Some(0) {
        bail!("--revs-per-block must be at least 1");
    }
    let rig = match &args.rig {
        Some(p) => Some(Rig::load(p)?),
        None => None,
    };
    if let Some(n) = args.samples_per_rev
        && !(4..=MAX_SAMPLES_PER_REV).contains(&n)
    {
        bail!(
            "--samples-per-rev {n}: must be a power of two in 4..={MAX_SAMPLES_PER_REV} (2^20); without it the rate is chosen from the shaft speed"
        );
    }
    let out = OutDir::create(&args.out)?;
    let opts = AnalysisOptions {
        shaft: args.shaft.clone(),
        channel: args.channel.clone(),
        revs_per_block: args.revs_per_block,
        samples_per_rev: args.samples_per_rev,
        ..AnalysisOptions::default()
    };
    let mut files = Vec::new();
    let mut text = String::new();
    let mut used = Vec::new();
    // Questionable but legal input (issue 13): the rig's warnings (each rig once: `--rig`, or
    // each record's own) and the readers' notes on how a file was read. On stderr in text
    // mode, in the `warnings` array under `--json`, and per file in its `notes`.
    let mut warnings: Vec<String> = Vec::new();
    let warn_rig = |origin: &str, rig: &Rig, warnings: &mut Vec<String>| {
        for w in rig.warnings() {
            let w = format!("{origin}: {w}");
            if !warnings.contains(&w) {
                warnings.push(w);
            }
        }
    };
    if let (Some(r), Some(p)) = (&rig, &args.rig) {
        warn_rig(&p.display().to_string(), r, &mut warnings);
    }
    for file in &args.files {
        if !ctx.json {
            eprintln!("analyzing {}", file.display());
        }
        let rig = rig_for(file, rig.as_ref())?;
        if args.rig.is_none() {
            warn_rig(&file.display().to_string(), &rig, &mut warnings);
        }
        let m = read_measurement(file, &rig)?;
        warnings.extend(m.notes.iter().map(|n| format!("{}: {n}", file.display())));
        let shaft = opts
            .shaft
            .clone()
            .unwrap_or_else(|| rig.default_shaft_name().to_string());
        match analyze(&m, &rig, &opts) {
            Ok(a) => {
                let dir = out.sub(out_stem(file, &mut used))?;
                let outputs = write_outputs(&a, &dir, &args.format)?;
                let top = top_orders(&a, 10);
                let entry = json!({
                    "file": file,
                    "shaft": a.shaft,
                    "channel": a.channel,
                    "speed_hz": a.speed_hz,
                    "speed_min_hz": a.speed_min_hz,
                    "speed_max_hz": a.speed_max_hz,
                    "revolutions": a.revolutions,
                    "blocks": a.blocks.len(),
                    "revs_per_block": a.blocks.first().map(|b| b.revolutions),
                    "samples_per_rev": a.samples_per_rev,
                    "anti_alias_cutoff_hz": a.anti_alias_cutoff_hz,
                    "averaged": true,
                    "pulse_problems": a.pulse_problems,
                    "notes": m.notes,
                    "top_orders": top.iter().map(|(o, v)| json!({"order": o, "amplitude": v})).collect::<Vec<_>>(),
                    "outputs": outputs,
                });
                json_in(&dir, "summary.json", &entry)?;
                text.push_str(&format!(
                    "{}: channel {}, {} shaft {:.4} Hz, {} revolutions ({} block(s)), {} samples/rev; top orders {}\n",
                    file.display(),
                    a.channel,
                    a.shaft,
                    a.speed_hz,
                    a.revolutions,
                    a.blocks.len(),
                    a.samples_per_rev,
                    top.iter()
                        .take(5)
                        .map(|(o, v)| format!("{o} ({v:.3e})"))
                        .collect::<Vec<_>>()
                        .join(", ")
                ));
                files.push(entry);
            }
            Err(e) if e.pulse_problems().is_some() => {
                let problems = e.pulse_problems().map(|p| p.to_vec()).unwrap_or_default();
                let ratio = rig.shaft(&shaft).map(|s| s.ratio_to_tach).unwrap_or(1.0);
                let speed = pipeline::tach_pulses(&m, &rig)
                    .map(|p| p.mean_speed_hz() * ratio)
                    .ok();
                text.push_str(&format!(
                    "{}: NOT AVERAGED, {} pulse problem(s): {}\n",
                    file.display(),
                    problems.len(),
                    problems
                        .iter()
                        .map(|p| p.to_string())
                        .collect::<Vec<_>>()
                        .join("; ")
                ));
                files.push(json!({
                    "file": file,
                    "shaft": shaft,
                    "speed_hz": speed,
                    "revolutions": 0,
                    "blocks": 0,
                    "averaged": false,
                    "pulse_problems": problems,
                    "top_orders": [],
                    "notes": m.notes,
                    "error": e.to_string(),
                }));
            }
            Err(e) => return Err(anyhow::Error::new(e)),
        }
    }
    let value = json!({ "files": files, "out": args.out });
    json_in(&out, "analyze.json", &value)?;
    Ok(Report::new(value, text).with_warnings(warnings))
}
