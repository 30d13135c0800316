//! `gearlab faults`: the tooth-fault catalogue with each state's removed volume fraction, and
//! (`--plot DIR`) a picture of each state's damage mask.

use std::path::PathBuf;

use anyhow::Context;
use gear_geom::{DamageMask, FaultCatalogue, ToothDamage, ToothGrid};
use plotters::style::RGBColor;
use serde_json::json;

use crate::cmd::Ctx;
use crate::cmd::geometry::load_pair;
use crate::output::Report;
use crate::plot::{Panel, Series, draw};

/// Arguments of `gearlab faults`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Fault catalogue (TOML); the embedded `configs/faults.toml` when omitted.
    #[arg(long)]
    pub catalogue: Option<PathBuf>,
    /// Model config whose `[gear]` section gives the tooth (embedded paper rig when omitted).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Draw each state's damage mask into this folder (`mask-<state>.<format>` and an overview
    /// `masks.<format>`).
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// Plot format: png (default), svg, or both.
    #[arg(long, default_value = "png")]
    pub format: String,
    /// Slices along the face width of the mask grid (default: the config's `stiffness.slices`).
    #[arg(long)]
    pub slices: Option<usize>,
    /// Height cells (root → tip) of the mask grid (default: the config's
    /// `stiffness.mask_height_cells`).
    #[arg(long)]
    pub heights: Option<usize>,
}

/// Most cells of the mask grid (`--slices × --heights`).
const MAX_GRID_CELLS: usize = 10_000_000;

const PRESENT: RGBColor = RGBColor(0, 114, 178);
const REMOVED: RGBColor = RGBColor(213, 94, 0);

/// A panel of the mask: cell centres, blue where material is present, orange where removed.
fn mask_panel(title: String, grid: &ToothGrid, mask: &DamageMask) -> Panel {
    let (mut px, mut py, mut rx, mut ry) = (vec![], vec![], vec![], vec![]);
    for j in 0..mask.n_slices() {
        for i in 0..mask.n_heights() {
            let (z, x) = (grid.slice_axial_fraction(j), grid.cell_height_fraction(i));
            if mask.present(j, i) {
                px.push(z);
                py.push(x);
            } else {
                rx.push(z);
                ry.push(x);
            }
        }
    }
    let mut series = vec![];
    if !px.is_empty() {
        series.push(Series::points("material", px, py).color(PRESENT));
    }
    if !rx.is_empty() {
        series.push(Series::points("removed", rx, ry).color(REMOVED));
    }
    Panel {
        title,
        x_label: "z'/W (axial, from the damaged end face)".into(),
        y_label: "x/H (height above the root circle)".into(),
        series,
        ..Panel::default()
    }
}

/// Runs the subcommand.
pub fn run(args: Args, ctx: &Ctx) -> anyhow::Result<Report> {
    let cat = match &args.catalogue {
        Some(p) => FaultCatalogue::load(p)?,
        None => FaultCatalogue::embedded()?,
    };
    let (pair, config_origin) = load_pair(args.config.as_deref())?;
    let st = super::geometry::config_stiffness(args.config.as_deref())?;
    let slices = args.slices.unwrap_or(st.slices);
    let heights = args.heights.unwrap_or(st.mask_height_cells);
    // Bounds of the mask grid, checked before it is allocated: each side as the stiffness
    // model's `slices` (1..=10000), and at most 10^7 cells.
    for (flag, n) in [("--slices", slices), ("--heights", heights)] {
        if !(1..=10_000).contains(&n) {
            anyhow::bail!("{flag} {n}: must be in 1..=10000");
        }
    }
    if slices * heights > MAX_GRID_CELLS {
        anyhow::bail!(
            "--slices {slices} × --heights {heights} = {} cells: at most {MAX_GRID_CELLS}",
            slices * heights
        );
    }
    cat.check_pair(&pair)?;
    let mut states = Vec::new();
    let mut text = format!(
        "catalogue {} (tooth grid {} slices x {} heights, config {config_origin})\n\n{:10} {:7} {:>5} {:10} {:>9}  description\n",
        cat.origin(),
        slices,
        heights,
        "state",
        "member",
        "tooth",
        "shape",
        "removed"
    );
    let mut panels = Vec::new();
    let mut plots = Vec::new();
    let ext = args.format.to_ascii_lowercase();
    if args.plot.is_some() {
        crate::plot::check_format(&ext)?;
    }
    let plot_dir = match &args.plot {
        Some(d) => Some(gear_experiment::OutDir::create(d)?),
        None => None,
    };
    let mut used: Vec<String> = Vec::new();
    for s in cat.states() {
        let grid = pair.tooth_grid(s.member, slices, heights)?;
        let mask = s.mask(&grid);
        let frac = mask.removed_fraction(&grid, pair.wheel(s.member));
        let kind = s.damage().map_or("none", |d| d.name());
        states.push(json!({
            "name": s.name,
            "member": s.member,
            "tooth": s.tooth,
            "kind": kind,
            "damage": s.damage(),
            "description": s.description,
            "removed_fraction": frac,
            "removed_cells": mask.removed_cells(),
        }));
        text.push_str(&format!(
            "{:10} {:7} {:>5} {:10} {:>9.4}  {}\n",
            s.name, s.member, s.tooth, kind, frac, s.description
        ));
        if let Some(dir) = &plot_dir {
            let panel = mask_panel(
                format!(
                    "{}: {} (removed volume {:.1} %)",
                    s.name,
                    kind,
                    100.0 * frac
                ),
                &grid,
                &mask,
            );
            // State names come from the catalogue: made safe file names, and distinct.
            let mut name = gear_experiment::write::safe_name(&s.name);
            while used.iter().any(|u| u.eq_ignore_ascii_case(&name)) {
                name.push('_');
            }
            used.push(name.clone());
            let path = crate::output::plot_in(dir, &format!("mask-{name}.{ext}"))?;
            draw(&path, std::slice::from_ref(&panel), 700, 420)
                .with_context(|| format!("drawing {}", path.display()))?;
            if !ctx.json {
                eprintln!("wrote {}", path.display());
            }
            plots.push(path.display().to_string());
            panels.push(panel);
        }
    }
    if let Some(dir) = &plot_dir {
        let path = crate::output::plot_in(dir, &format!("masks.{ext}"))?;
        draw(&path, &panels, 700, 300).with_context(|| format!("drawing {}", path.display()))?;
        plots.push(path.display().to_string());
        text.push_str(&format!("\nplots in {}\n", dir.root().display()));
    }
    let j = json!({
        "catalogue": cat.origin(),
        "config": config_origin,
        "grid": { "slices": slices, "heights": heights },
        "states": states,
        "plots": plots,
    });
    Ok(Report::new(j, text))
}
