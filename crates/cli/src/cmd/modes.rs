//! `gearlab modes [CONFIG]`: natural frequencies of the cycle-averaged 13-DOF system (healthy
//! mesh at its mean stiffness, or `dynamics.mean_mesh_stiffness_n_per_m`).

use std::path::PathBuf;

use mesh_stiffness::MeshModel;
use serde_json::json;

use crate::cmd::Ctx;
use crate::output::Report;

/// Arguments of `gearlab modes`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Model config (TOML); the embedded paper rig when omitted.
    pub config: Option<PathBuf>,
}

/// Runs the subcommand.
pub fn run(args: Args, _ctx: &Ctx) -> anyhow::Result<Report> {
    let sc = gear_experiment::Scenario::load(args.config.as_deref(), None)?;
    let origin = sc.origin().to_string();
    let mesh = sc.healthy_mesh();
    let model = sc.model();
    let m = &model.modes;
    let modes: Vec<serde_json::Value> = m
        .frequencies_hz
        .iter()
        .zip(&m.dominant_dof)
        .enumerate()
        .map(|(i, (f, d))| json!({ "index": i, "frequency_hz": f, "dominant_dof": d }))
        .collect();
    let mut text = format!(
        "{origin}\nmesh {} (mean GMS {:.4e} N/m), damping ratio {}\n  #   frequency (Hz)  dominant DOF\n",
        mesh.name(),
        model.mesh_average.k0,
        model.damping_ratio
    );
    for (i, (f, d)) in m.frequencies_hz.iter().zip(&m.dominant_dof).enumerate() {
        text.push_str(&format!("{i:3} {f:16.2}  {d}\n"));
    }
    Ok(Report::new(
        json!({
            "config": origin,
            "mesh": mesh.name(),
            "mean_mesh_stiffness_n_per_m": model.mesh_average.k0,
            "damping_ratio": model.damping_ratio,
            "frequencies_hz": m.frequencies_hz,
            "modes": modes,
            "bodies": model.bodies,
        }),
        text,
    ))
}
