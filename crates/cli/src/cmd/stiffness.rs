//! `gearlab stiffness [CONFIG] [--fault NAME | --all] [--points N] [--out DIR]`: the
//! time-varying gear mesh stiffness (multi-slice potential-energy method with the damage-mask
//! fault layer) over one gear revolution, per health state, with the ISO 6336-1 estimate beside
//! it. Without CONFIG, the embedded default (the paper's helical rig).
//!
//! Files in `--out DIR`: `gms-<state>.csv` (θ_gear, mesh cycles, GMS, pairs in contact, contact
//! length, load centre, profile-error excitation), `single-pair-<state>.csv` (the faulty pair
//! from engagement to separation), `summary.json`, `run.json` (versions, config, seed), and the
//! plots `gms-revolution.<fmt>` (all states overlaid, the paper's fig. 6 left column) and
//! `single-pair.<fmt>` (healthy vs faulty pair, the paper's fig. 5a/5b).

use std::path::PathBuf;

use anyhow::{Context, anyhow, bail};
use gear_experiment::ModelConfig;
use gear_geom::FaultState;
use mesh_stiffness::TabulatedMesh;
use serde_json::json;

use crate::cmd::Ctx;
use crate::output::{Report, csv_in, json_in, plot_in};
use crate::plot::{Panel, Series, draw};
use gear_experiment::OutDir;

/// Arguments of `gearlab stiffness`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Model config (TOML with `[gear]` and optionally `[stiffness]`); the embedded paper rig
    /// when omitted.
    pub config: Option<PathBuf>,
    /// One catalogue state (e.g. BT3); the healthy state is always computed beside it.
    #[arg(long, conflicts_with = "all")]
    pub fault: Option<String>,
    /// Every state of the fault catalogue.
    #[arg(long)]
    pub all: bool,
    /// Fault catalogue (TOML); overrides the config's `catalogue` key (default: the
    /// catalogue shipped with gearlab).
    #[arg(long)]
    pub catalogue: Option<PathBuf>,
    /// Samples over one gear revolution.
    #[arg(long, default_value_t = 4096)]
    pub points: usize,
    /// Output folder for tables and plots (nothing is written without it).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Plot format: png (default), svg, or both.
    #[arg(long, default_value = "png")]
    pub format: String,
}

/// One state's results.
struct StateResult {
    name: String,
    mesh: TabulatedMesh,
    s: Vec<f64>,
    k: Vec<f64>,
    rows: Vec<Vec<f64>>,
}

/// Runs the subcommand.
pub fn run(args: Args, ctx: &Ctx) -> anyhow::Result<Report> {
    if !(8..=10_000_000).contains(&args.points) {
        bail!("--points must be in 8..=10000000, got {}", args.points);
    }
    crate::plot::check_format(&args.format)?;
    let loaded =
        gear_experiment::LoadedModel::load(args.config.as_deref(), args.catalogue.as_deref())?;
    let cfg = loaded.config.clone();
    let origin = loaded.origin.clone();
    let pair = loaded.pair()?;
    let params = cfg.stiffness.clone();
    let catalogue = loaded.catalogue.clone();
    let healthy = catalogue
        .states()
        .iter()
        .find(|s| s.is_healthy())
        .cloned()
        .unwrap_or_else(|| FaultState::new("healthy", gear_geom::Member::Gear, 0, None));
    let states: Vec<FaultState> = if args.all {
        catalogue.states().to_vec()
    } else if let Some(name) = &args.fault {
        let st = catalogue.get(name).ok_or_else(|| {
            let names: Vec<&str> = catalogue.states().iter().map(|s| s.name.as_str()).collect();
            anyhow!(
                "unknown fault {name:?}; the catalogue has {}",
                names.join(", ")
            )
        })?;
        if st.is_healthy() {
            vec![st.clone()]
        } else {
            vec![healthy.clone(), st.clone()]
        }
    } else {
        vec![healthy.clone()]
    };

    let iso = mesh_stiffness::iso_estimate(&pair)?;
    let cr = pair.contact_ratio();
    let z_gear = f64::from(pair.gear().teeth);
    let mut results = Vec::with_capacity(states.len());
    for st in &states {
        if !ctx.json {
            eprintln!("stiffness: {}", st.name);
        }
        let mesh = TabulatedMesh::new(&pair, &params, st)
            .with_context(|| format!("{origin}: state {}", st.name))?;
        let mut s_v = Vec::with_capacity(args.points);
        let mut k_v = Vec::with_capacity(args.points);
        let mut rows = Vec::with_capacity(args.points);
        for i in 0..args.points {
            // One gear revolution = z_gear mesh cycles.
            let s = z_gear * i as f64 / args.points as f64;
            let e = mesh.eval(s);
            let theta = std::f64::consts::TAU * s / z_gear;
            rows.push(vec![
                theta,
                s,
                e.stiffness_n_per_m,
                e.pairs_in_contact as f64,
                e.contact_length_m,
                e.load_centre_m,
                e.excitation_m,
            ]);
            s_v.push(s);
            k_v.push(e.stiffness_n_per_m);
        }
        results.push(StateResult {
            name: st.name.clone(),
            mesh,
            s: s_v,
            k: k_v,
            rows,
        });
    }

    let mut json_states = Vec::new();
    let mut text = format!(
        "{origin}: ε_α {:.3}, ε_β {:.3}, ε_γ {:.3}; ISO 6336-1 c_γα·b = {:.4e} N/m; model {}, \
         {} slices\n",
        cr.transverse,
        cr.overlap,
        cr.total,
        iso.mean_mesh_stiffness_n_per_m,
        results
            .first()
            .map(|r| r.mesh.model_name().to_string())
            .unwrap_or_default(),
        params.slices
    );
    text.push_str("state      mean GMS     min          max          (N/m)\n");
    for r in &results {
        let mean = r.k.iter().sum::<f64>() / r.k.len() as f64;
        let min = r.k.iter().copied().fold(f64::INFINITY, f64::min);
        let max = r.k.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        text.push_str(&format!("{:10} {mean:.5e}  {min:.5e}  {max:.5e}\n", r.name));
        json_states.push(json!({
            "fault": r.name,
            "gms_n_per_m": { "min": min, "max": max, "mean": mean },
            "iso6336_mean_n_per_m": iso.mean_mesh_stiffness_n_per_m,
            "contact_ratio_total": cr.total,
        }));
    }
    let summary = json!({
        "config": origin,
        "model": params.model,
        "slices": params.slices,
        "points": args.points,
        "states": json_states,
    });

    let warnings = match results.iter().find(|r| r.name == healthy.name) {
        Some(h) => gear_experiment::config::model_warnings(&loaded, &pair, &h.mesh),
        None => gear_experiment::config::pair_warnings(&pair),
    };
    if let Some(dir) = &args.out {
        let dir = OutDir::create(dir)?;
        write_outputs(&dir, &args, &results, &summary, &cfg, &origin)?;
        text.push_str(&format!("wrote {}\n", dir.root().display()));
    }
    Ok(Report::new(summary, text).with_warnings(warnings))
}

fn write_outputs(
    dir: &OutDir,
    args: &Args,
    results: &[StateResult],
    summary: &serde_json::Value,
    cfg: &ModelConfig,
    origin: &str,
) -> anyhow::Result<()> {
    let header = [
        "theta_gear_rad",
        "mesh_cycles",
        "gms_n_per_m",
        "pairs_in_contact",
        "contact_length_m",
        "load_centre_m",
        "excitation_m",
    ];
    let mut single = Vec::new();
    let mut used: Vec<String> = Vec::new();
    for r in results {
        // State names come from the catalogue: made safe file names, and distinct.
        let mut name = gear_experiment::write::safe_name(&r.name);
        while used.iter().any(|u| u.eq_ignore_ascii_case(&name)) {
            name.push('_');
        }
        used.push(name.clone());
        csv_in(
            dir,
            &format!("gms-{name}.csv"),
            &header,
            r.rows.iter().cloned(),
        )?;
        // The pair carrying the damaged tooth (pair 0 when healthy) from engagement to
        // separation: ε_γ mesh cycles.
        let n = r.mesh.faulty_pair().unwrap_or(0);
        let span = r.mesh.total_contact_ratio();
        let m = 1000usize;
        let pts: Vec<(f64, f64)> = (0..=m)
            .map(|i| {
                let d = span * i as f64 / m as f64;
                (d, r.mesh.pair_stiffness(n, n as f64 + d))
            })
            .collect();
        csv_in(
            dir,
            &format!("single-pair-{name}.csv"),
            &["cycles_from_engagement", "pair_stiffness_n_per_m"],
            pts.iter().map(|&(d, k)| vec![d, k]),
        )?;
        single.push((r.name.clone(), pts));
    }
    json_in(dir, "summary.json", summary)?;
    json_in(
        dir,
        "run.json",
        &json!({
            "command": "stiffness",
            "config": origin,
            "versions": crate::cmd::version::versions(),
            "stiffness": serde_json::to_value(&cfg.stiffness)?,
            "seed": cfg.stiffness.seed,
            "points": args.points,
            "states": results.iter().map(|r| r.name.clone()).collect::<Vec<_>>(),
        }),
    )?;
    let z_gear = results
        .first()
        .map(|r| f64::from(r.mesh.teeth().1))
        .unwrap_or(1.0);
    let span = results
        .first()
        .map(|r| r.mesh.total_contact_ratio())
        .unwrap_or(3.0);
    let curves = |zoom: bool| -> Vec<Series> {
        results
            .iter()
            .map(|r| {
                let (x, y): (Vec<f64>, Vec<f64>) =
                    r.s.iter()
                        .zip(&r.k)
                        .filter(|(s, _)| !zoom || **s <= span + 2.0)
                        .map(|(s, k)| (360.0 * s / z_gear, k / 1e8))
                        .unzip();
                Series::line(r.name.clone(), x, y)
            })
            .collect()
    };
    let gms = [
        Panel {
            title: "Gear mesh stiffness over one gear revolution".into(),
            x_label: "gear rotation, deg".into(),
            y_label: "GMS, ×10⁸ N/m".into(),
            series: curves(false),
            ..Panel::default()
        },
        Panel {
            title: "The damaged tooth's passage (tooth 0 enters at 0°)".into(),
            x_label: "gear rotation, deg".into(),
            y_label: "GMS, ×10⁸ N/m".into(),
            series: curves(true),
            ..Panel::default()
        },
    ];
    draw(
        &plot_in(dir, &format!("gms-revolution.{}", args.format))?,
        &gms,
        1200,
        450,
    )?;
    let pair_panel = Panel {
        title: "Single tooth pair from engagement to separation".into(),
        x_label: "mesh cycles from engagement".into(),
        y_label: "pair stiffness, ×10⁸ N/m".into(),
        series: single
            .into_iter()
            .map(|(name, pts)| {
                Series::line(
                    name,
                    pts.iter().map(|p| p.0).collect(),
                    pts.iter().map(|p| p.1 / 1e8).collect(),
                )
            })
            .collect(),
        ..Panel::default()
    };
    draw(
        &plot_in(dir, &format!("single-pair.{}", args.format))?,
        &[pair_panel],
        1000,
        500,
    )?;
    Ok(())
}
