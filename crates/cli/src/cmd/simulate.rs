//! `gearlab simulate [CONFIG] [--fault NAME] [--speed-rps S] [--seconds T] --out DIR`:
//! simulates one record with the 13-DOF model and writes it in the agreed record format
//! (`.npy` arrays plus a JSON sidecar, CSV on request) with a plot of the vertical signal and
//! its spectrum, the gearmesh harmonics marked.

use std::path::{Path, PathBuf};
use std::time::Instant;

use gear_dynamics::{Record, Shaft};
use order_tracking::io::npy::encode_f64;
use serde_json::json;

use crate::cmd::Ctx;
use crate::output::{Report, csv_in, json_in, plot_in};
use crate::plot::{Panel, Series, draw};
use gear_experiment::OutDir;

/// Arguments of `gearlab simulate`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Model config (TOML); the embedded paper rig when omitted.
    pub config: Option<PathBuf>,
    /// Health state from the fault catalogue (healthy, CT1..CT4, BT1..BT6, MT).
    #[arg(long, default_value = "healthy")]
    pub fault: String,
    /// Input shaft speed, rev/s (overrides `simulation.speed_rps`).
    #[arg(long)]
    pub speed_rps: Option<f64>,
    /// Recorded duration, s (overrides `simulation.duration_s`).
    #[arg(long)]
    pub seconds: Option<f64>,
    /// Discarded start-up transient, s (overrides `simulation.transient_s`).
    #[arg(long)]
    pub transient_s: Option<f64>,
    /// Fault catalogue (TOML); overrides the config's `catalogue` key (default: the
    /// catalogue shipped with gearlab).
    #[arg(long)]
    pub catalogue: Option<PathBuf>,
    /// Seed (overrides `simulation.seed`).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Output folder.
    #[arg(long)]
    pub out: PathBuf,
    /// File stem of the record (default `<state>-<speed>rps`).
    #[arg(long)]
    pub stem: Option<String>,
    /// Also write the channels as CSV.
    #[arg(long)]
    pub csv: bool,
    /// Plot format: png (default), svg, both, or none.
    #[arg(long, default_value = "png")]
    pub plot: String,
}

/// Runs the subcommand.
pub fn run(args: Args, ctx: &Ctx) -> anyhow::Result<Report> {
    for (flag, v, zero_ok) in [
        ("--speed-rps", args.speed_rps, false),
        ("--seconds", args.seconds, false),
        ("--transient-s", args.transient_s, true),
    ] {
        if let Some(v) = v
            && !(v.is_finite() && (v > 0.0 || (zero_ok && v == 0.0)))
        {
            let what = if zero_ok {
                "must be finite and at least 0"
            } else {
                "must be positive"
            };
            anyhow::bail!("{flag} {v}: {} {what}", &flag[2..].replace('-', " "));
        }
    }
    if !matches!(args.plot.as_str(), "svg" | "png" | "none") {
        anyhow::bail!("--plot must be svg, png or none, got {:?}", args.plot);
    }
    if let Some(stem) = &args.stem
        && gear_experiment::write::safe_name(stem) != *stem
    {
        anyhow::bail!(
            "--stem {stem:?}: must be a plain file name (no path separators, no leading dot, no `..`), e.g. {:?}",
            gear_experiment::write::safe_name(stem)
        );
    }
    let sc = gear_experiment::Scenario::load(args.config.as_deref(), args.catalogue.as_deref())?;
    let origin = sc.origin().to_string();
    let sim = sc.simulation(&gear_experiment::RunSpec {
        speed_rps: args.speed_rps,
        duration_s: args.seconds,
        transient_s: args.transient_s,
        seed: args.seed,
    })?;
    let fault = sc.state(&args.fault)?.clone();
    let mut cfg = sc.loaded().config.clone();
    cfg.simulation = sim;
    let resolved = serde_json::to_string(&cfg)?;
    // The config names a measured FRF file; its values enter the hash too.
    let frf = gear_experiment::config::frf_hash(&cfg)
        .map(|h| format!("\nfrf={h}"))
        .unwrap_or_default();
    let config_hash = gear_experiment::hash::hash_hex(&format!(
        "{resolved}\ncatalogue={}{frf}",
        sc.loaded().catalogue_source.hash()
    ));
    if !ctx.json {
        eprintln!(
            "simulating {} s (+{} s transient) of {} at {} rps …",
            cfg.simulation.duration_s,
            cfg.simulation.transient_s,
            fault.name,
            cfg.simulation.speed_rps
        );
    }
    let started = Instant::now();
    let rec = sc.simulate(&fault.name, &cfg.simulation, &config_hash)?;
    let wall = started.elapsed().as_secs_f64();
    // The default stem is built from the catalogue's state name: made safe, not refused.
    let stem = match &args.stem {
        Some(s) => s.clone(),
        None => gear_experiment::write::safe_name(&format!(
            "{}-{}rps",
            fault.name, cfg.simulation.speed_rps
        )),
    };
    let out = OutDir::create(&args.out)?;
    let sidecar = write_record(&out, &stem, &rec, &origin, &config_hash)?;
    json_in(
        &out,
        &format!("{stem}.config.json"),
        &serde_json::from_str(&resolved)?,
    )?;
    if args.csv {
        let sensor = rec.sensor.as_ref();
        let rows = (0..rec.len()).map(|i| {
            let mut row = vec![
                i as f64 / rec.fs_hz,
                rec.vertical_g[i],
                rec.horizontal_g[i],
                rec.axial_g[i],
                rec.tach[i],
                rec.gms_n_per_m[i],
            ];
            if let Some(s) = sensor {
                row.push(s.acceleration_g[i]);
            }
            row
        });
        let mut header = vec![
            "time_s".to_string(),
            "vertical_g".into(),
            "horizontal_g".into(),
            "axial_g".into(),
            "tach".into(),
            "gms_n_per_m".into(),
        ];
        if let Some(s) = sensor {
            header.push(format!("{}_g", s.name));
        }
        let header: Vec<&str> = header.iter().map(String::as_str).collect();
        csv_in(&out, &format!("{stem}.csv"), &header, rows)?;
    }
    if args.plot != "none" {
        plot_record(&plot_in(&out, &format!("{stem}.{}", args.plot))?, &rec)?;
    }
    let total = cfg.simulation.duration_s + cfg.simulation.transient_s;
    let rtf = total / wall.max(1e-12);
    let report = json!({
        "record": sidecar.display().to_string(),
        "fs_hz": rec.fs_hz,
        "duration_s": rec.duration_s(),
        "wall_s": wall,
        "realtime_factor": rtf,
        "state": fault.name,
        "speed_rps": cfg.simulation.speed_rps,
        "config_hash": config_hash,
        "stats": rec.meta.stats,
    });
    let text = format!(
        "record {}\n{} samples at {} Hz ({:.3} s), wall {:.2} s, realtime factor {:.2} (transient included)",
        sidecar.display(),
        rec.len(),
        rec.fs_hz,
        rec.duration_s(),
        wall,
        rtf
    );
    Ok(Report::new(report, text).with_warnings(sc.simulation_warnings(&cfg.simulation)))
}

/// Writes the record as `<dir>/<stem>.json` plus `.npy` channels (format of
/// `notes/api-record.md`). Returns the sidecar path.
pub fn write_record(
    dir: &OutDir,
    stem: &str,
    rec: &Record,
    origin: &str,
    config_hash: &str,
) -> anyhow::Result<PathBuf> {
    let arrays: [(&str, &[f64]); 8] = [
        ("vertical", &rec.vertical_g),
        ("horizontal", &rec.horizontal_g),
        ("axial", &rec.axial_g),
        ("tach", &rec.tach),
        ("pulses", &rec.pulse_times_s),
        ("speed_input", &rec.speed_input_rps),
        ("speed_output", &rec.speed_output_rps),
        ("gms", &rec.gms_n_per_m),
    ];
    for (name, data) in arrays {
        dir.write(format!("{stem}.{name}.npy"), &encode_f64(data))?;
    }
    // The transmission path's sensor (`simulation.transmission`), under its own name.
    if let Some(s) = &rec.sensor {
        dir.write(
            format!("{stem}.{}.npy", s.name),
            &encode_f64(&s.acceleration_g),
        )?;
    }
    let (zp, zg) = rec.meta.teeth;
    let ratio = f64::from(zp) / f64::from(zg);
    let (shaft, input, output) = match rec.tach_shaft {
        Shaft::Input => ("input", 1.0, ratio),
        Shaft::Output => ("output", 1.0 / ratio, 1.0),
    };
    let f = |n: &str| format!("{stem}.{n}.npy");
    let mut channels = json!({
        "vertical": f("vertical"), "horizontal": f("horizontal"),
        "axial": f("axial"), "tach": f("tach"),
    });
    if let (Some(s), Some(map)) = (&rec.sensor, channels.as_object_mut()) {
        map.insert(s.name.clone(), json!(f(&s.name)));
    }
    let sidecar = json!({
        "format": "gearlab-record",
        "version": 1,
        "fs_hz": rec.fs_hz,
        "channels": channels,
        "tach": { "channel": "tach", "shaft": shaft, "pulses_per_rev": rec.tach_pulses_per_rev,
                  "pulse_times_file": f("pulses") },
        "shafts": { "input": input, "output": output },
        "gears": { "input": [zp], "output": [zg] },
        "extra": { "speed_input_rps": f("speed_input"), "speed_output_rps": f("speed_output"),
                   "gms_n_per_m": f("gms") },
        "meta": {
            "state": rec.meta.state, "speed_rps": rec.meta.speed_rps, "seed": rec.meta.seed,
            "config_hash": config_hash, "config": origin, "load_nm": rec.meta.load_nm,
            "mesh": rec.meta.mesh, "solver": rec.meta.solver, "transient_s": rec.meta.transient_s,
            "snr_db": rec.meta.snr_db, "speed_fluctuation_percent": rec.meta.speed_fluctuation_percent,
            "stats": rec.meta.stats, "gearlab": env!("CARGO_PKG_VERSION"),
            "gear-dynamics": gear_dynamics::VERSION,
        },
    });
    json_in(dir, &format!("{stem}.json"), &sidecar)
}

/// The vertical signal (first gear revolutions) and its amplitude spectrum in gear-shaft
/// orders, the gearmesh harmonics marked.
fn plot_record(path: &Path, rec: &Record) -> anyhow::Result<()> {
    let (zp, zg) = rec.meta.teeth;
    let f_gear = rec.meta.speed_rps * f64::from(zp) / f64::from(zg);
    let n_show = ((3.0 / f_gear) * rec.fs_hz).min(rec.len() as f64) as usize;
    let t: Vec<f64> = (0..n_show).map(|i| i as f64 / rec.fs_hz).collect();
    let sig = Panel {
        title: format!(
            "{} at {} rps: vertical acceleration",
            rec.meta.state, rec.meta.speed_rps
        ),
        x_label: "time (s)".into(),
        y_label: "acceleration (g)".into(),
        series: vec![Series::line(
            "vertical",
            t,
            rec.vertical_g[..n_show].to_vec(),
        )],
        ..Panel::default()
    };
    // The longest whole number of gear revolutions (even length), so GM harmonics fall on bins.
    let per_rev = rec.fs_hz / f_gear;
    let revs = (rec.len() as f64 / per_rev).floor().max(1.0);
    let n = (((revs * per_rev).floor() as usize).min(rec.len()) / 2) * 2;
    let spec = order_tracking::spectrum::OrderSpectrum::of(&rec.vertical_g[..n])?.amplitudes();
    let df = rec.fs_hz / n as f64;
    let orders: Vec<f64> = (0..spec.len()).map(|k| k as f64 * df / f_gear).collect();
    let max_order = (rec.fs_hz / 2.0 / f_gear).min(12.0 * f64::from(zg));
    let keep: Vec<usize> = (1..spec.len())
        .filter(|&k| orders[k] <= max_order)
        .collect();
    let sp = Panel {
        title: "amplitude spectrum (gear-shaft orders)".into(),
        x_label: "order (gear shaft)".into(),
        y_label: "amplitude (g)".into(),
        series: vec![Series::line(
            "vertical",
            keep.iter().map(|&k| orders[k]).collect(),
            keep.iter().map(|&k| spec[k]).collect(),
        )],
        vlines: (1..=12)
            .map(|h| f64::from(zg) * h as f64)
            .filter(|o| *o <= max_order)
            .collect(),
        vline_label: "gearmesh harmonics".into(),
        log_y: true,
        ..Panel::default()
    };
    draw(path, &[sig, sp], 1000, 350)
}
