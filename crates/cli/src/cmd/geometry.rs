//! `gearlab geometry [CONFIG]`: the derived geometry of a gear pair (radii, angles, contact
//! ratios, slices). Without CONFIG, the embedded default (the paper's helical rig).

use std::path::PathBuf;

use gear_geom::{GearPair, Wheel};
use serde_json::json;

use crate::cmd::Ctx;
use crate::output::Report;
use crate::plot::{Panel, Series, draw};

/// Arguments of `gearlab geometry`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Model config (TOML with a `[gear]` section); the embedded paper rig when omitted.
    pub config: Option<PathBuf>,
    /// Number of slices along the face width (default: the config's `stiffness.slices`).
    #[arg(long)]
    pub slices: Option<usize>,
    /// Draw the tooth profiles (involute + trochoid fillet, with the base, root, pitch and tip
    /// circles) into this folder as `tooth-profiles.<format>`.
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// Plot format: png (default), svg, or both.
    #[arg(long, default_value = "png")]
    pub format: String,
}

/// The `[stiffness]` section of `config` (or the embedded default): the slice count and the
/// mask grid the other commands use, so `geometry` and `faults` show the same grid.
pub fn config_stiffness(
    config: Option<&std::path::Path>,
) -> anyhow::Result<mesh_stiffness::StiffnessParams> {
    let (origin, text) = match config {
        Some(p) => (
            p.display().to_string(),
            gear_experiment::config::read_text(p)?,
        ),
        None => (
            gear_experiment::config::DEFAULT_MODEL.0.to_string(),
            gear_experiment::config::DEFAULT_MODEL.1.to_string(),
        ),
    };
    let cfg: gear_experiment::config::ModelConfig = gear_experiment::config::parse(&origin, &text)?;
    Ok(cfg.stiffness)
}

/// Loads the `[gear]` section of `config` (or the embedded default) and checks it.
/// Errors name the file and the offending keys with their lines.
pub fn load_pair(config: Option<&std::path::Path>) -> anyhow::Result<(GearPair, String)> {
    Ok(gear_experiment::config::load_pair(config)?)
}

fn wheel_json(w: &Wheel) -> serde_json::Value {
    json!({
        "teeth": w.teeth,
        "profile_shift": w.profile_shift,
        "pitch_radius_mm": w.pitch_radius_m * 1e3,
        "base_radius_mm": w.base_radius_m * 1e3,
        "tip_radius_mm": w.tip_radius_m * 1e3,
        "root_radius_mm": w.root_radius_m * 1e3,
        "form_radius_mm": w.form_radius_m * 1e3,
        "bore_radius_mm": w.bore_radius_m * 1e3,
        "root_fillet_radius_mm": w.root_fillet_radius_m * 1e3,
        "tooth_height_mm": w.tooth_height_m() * 1e3,
        "tip_thickness_mm": w.tip_thickness_m() * 1e3,
    })
}

/// The derived geometry as JSON (also used by other subcommands' run logs).
pub fn geometry_json(pair: &GearPair, n_slices: usize) -> anyhow::Result<serde_json::Value> {
    let eps = pair.contact_ratio();
    let s = pair.slices(n_slices)?;
    let (a, e) = pair.path_of_contact_m();
    Ok(json!({
        "contact_ratio": {
            "transverse": eps.transverse,
            "overlap": eps.overlap,
            "total": eps.total,
        },
        "normal_module_mm": pair.normal_module_m() * 1e3,
        "transverse_module_mm": pair.transverse_module_m() * 1e3,
        "normal_pressure_angle_deg": pair.normal_pressure_angle_rad().to_degrees(),
        "transverse_pressure_angle_deg": pair.transverse_pressure_angle_rad().to_degrees(),
        "working_pressure_angle_deg": pair.working_pressure_angle_rad().to_degrees(),
        "helix_angle_deg": pair.helix_angle_rad().to_degrees(),
        "base_helix_angle_deg": pair.base_helix_angle_rad().to_degrees(),
        "centre_distance_mm": pair.centre_distance_m() * 1e3,
        "reference_centre_distance_mm": pair.reference_centre_distance_m() * 1e3,
        "face_width_mm": pair.face_width_m() * 1e3,
        "transverse_base_pitch_mm": pair.transverse_base_pitch_m() * 1e3,
        "length_of_action_mm": pair.length_of_action_m() * 1e3,
        "line_of_action_mm": pair.line_of_action_m() * 1e3,
        "path_of_contact_mm": { "start": a * 1e3, "end": e * 1e3 },
        "ratio": pair.ratio(),
        "din_quality": pair.params().din_quality,
        "pinion": wheel_json(pair.pinion()),
        "gear": wheel_json(pair.gear()),
        "slices": {
            "count": s.len(),
            "width_mm": s.width_m * 1e3,
            "lag_step_cycles": s.lag_step_cycles,
            "total_lag_cycles": s.total_lag_cycles(),
            "z_mm": s.z_m.iter().map(|z| z * 1e3).collect::<Vec<_>>(),
            "lag_cycles": s.lag_cycles,
        },
    }))
}

/// One panel per wheel: the tooth outline and its circles over one angular pitch, in mm.
fn profile_panels(pair: &GearPair) -> Vec<Panel> {
    [("pinion", pair.pinion()), ("gear", pair.gear())]
        .into_iter()
        .map(|(name, w)| {
            let o = w.tooth_outline(60);
            let mut series = vec![Series::line(
                "tooth (trochoid fillet + involute)",
                o.iter().map(|p| p.0 * 1e3).collect(),
                o.iter().map(|p| p.1 * 1e3).collect(),
            )];
            let half = std::f64::consts::PI / f64::from(w.teeth);
            for (label, r) in [
                ("root circle", w.root_radius_m),
                ("base circle", w.base_radius_m),
                ("pitch circle", w.pitch_radius_m),
                ("tip circle", w.tip_radius_m),
            ] {
                let t: Vec<f64> = (0..=60)
                    .map(|i| -half + 2.0 * half * f64::from(i) / 60.0)
                    .collect();
                series.push(Series::line(
                    label,
                    t.iter().map(|a| r * a.sin() * 1e3).collect(),
                    t.iter().map(|a| r * a.cos() * 1e3).collect(),
                ));
            }
            Panel {
                title: format!("{name}: {} teeth, x = {}", w.teeth, w.profile_shift),
                x_label: "transverse x (mm)".into(),
                y_label: "y (mm)".into(),
                series,
                ..Panel::default()
            }
        })
        .collect()
}

/// Runs the subcommand.
pub fn run(args: Args, ctx: &Ctx) -> anyhow::Result<Report> {
    // The same bound as the stiffness model's `slices` (mesh-stiffness), checked before the
    // slice table is allocated.
    if let Some(n) = args.slices
        && !(1..=10_000).contains(&n)
    {
        anyhow::bail!("--slices {n}: must be in 1..=10000");
    }
    let (pair, origin) = load_pair(args.config.as_deref())?;
    let slices = match args.slices {
        Some(n) => n,
        None => config_stiffness(args.config.as_deref())?.slices,
    };
    let mut j = geometry_json(&pair, slices)?;
    if let Some(m) = j.as_object_mut() {
        m.insert("config".into(), json!(origin));
    }
    let warnings = gear_experiment::config::pair_warnings(&pair);
    if let Some(dir) = &args.plot {
        let ext = args.format.to_ascii_lowercase();
        crate::plot::check_format(&ext)?;
        let dir = gear_experiment::OutDir::create(dir)?;
        let path = crate::output::plot_in(&dir, &format!("tooth-profiles.{ext}"))?;
        draw(&path, &profile_panels(&pair), 800, 600)?;
        if !ctx.json {
            eprintln!("wrote {}", path.display());
        }
        if let Some(m) = j.as_object_mut() {
            m.insert("plots".into(), json!([path.display().to_string()]));
        }
    }
    let eps = pair.contact_ratio();
    let mut t = String::new();
    let mut row = |k: &str, v: String| t.push_str(&format!("{k:36} {v}\n"));
    row("config", origin.clone());
    row(
        "normal module",
        format!("{:.4} mm", pair.normal_module_m() * 1e3),
    );
    row(
        "transverse module",
        format!("{:.4} mm", pair.transverse_module_m() * 1e3),
    );
    row(
        "pressure angle normal/transverse",
        format!(
            "{:.4} / {:.4} deg",
            pair.normal_pressure_angle_rad().to_degrees(),
            pair.transverse_pressure_angle_rad().to_degrees()
        ),
    );
    row(
        "working pressure angle",
        format!("{:.4} deg", pair.working_pressure_angle_rad().to_degrees()),
    );
    row(
        "helix angle / base helix angle",
        format!(
            "{:.4} / {:.4} deg",
            pair.helix_angle_rad().to_degrees(),
            pair.base_helix_angle_rad().to_degrees()
        ),
    );
    row(
        "centre distance",
        format!("{:.4} mm", pair.centre_distance_m() * 1e3),
    );
    row("face width", format!("{:.3} mm", pair.face_width_m() * 1e3));
    row(
        "transverse base pitch",
        format!("{:.4} mm", pair.transverse_base_pitch_m() * 1e3),
    );
    row(
        "length of action",
        format!("{:.4} mm", pair.length_of_action_m() * 1e3),
    );
    row(
        "contact ratio eps_a / eps_b / eps_g",
        format!(
            "{:.4} / {:.4} / {:.4}",
            eps.transverse, eps.overlap, eps.total
        ),
    );
    let s = pair.slices(slices)?;
    row(
        "slices",
        format!(
            "{} of {:.3} mm, lag {:.5} cycles each, {:.4} over the face",
            s.len(),
            s.width_m * 1e3,
            s.lag_step_cycles,
            s.total_lag_cycles()
        ),
    );
    t.push_str(&format!(
        "\n{:8} {:>6} {:>7} {:>9} {:>9} {:>9} {:>9} {:>9} {:>9}\n",
        "wheel", "teeth", "x", "r mm", "r_b mm", "r_a mm", "r_f mm", "r_form mm", "s_a mm"
    ));
    for (name, w) in [("pinion", pair.pinion()), ("gear", pair.gear())] {
        t.push_str(&format!(
            "{name:8} {:>6} {:>7.3} {:>9.3} {:>9.3} {:>9.3} {:>9.3} {:>9.3} {:>9.3}\n",
            w.teeth,
            w.profile_shift,
            w.pitch_radius_m * 1e3,
            w.base_radius_m * 1e3,
            w.tip_radius_m * 1e3,
            w.root_radius_m * 1e3,
            w.form_radius_m * 1e3,
            w.tip_thickness_m() * 1e3
        ));
    }
    Ok(Report::new(j, t).with_warnings(warnings))
}
