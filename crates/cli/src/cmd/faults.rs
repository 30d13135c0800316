//! `gearlab faults`: the tooth-fault catalogue, every damaged tooth of each state (wheel, tooth,
//! shape, removed volume fraction of that tooth: one row each), and
//! (`--plot DIR`) a picture of each state's damage mask.

use std::path::PathBuf;

use anyhow::Context;
use gear_geom::{DamageMask, FaultCatalogue, Member, ToothDamage, ToothGrid};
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
        // Every damaged tooth of the state (the first one first), each with its own wheel's
        // grid and removed fraction of that tooth; a healthy state has none and is listed
        // with the intact mask of its (unused) member.
        let mut teeth = Vec::new();
        let mut rows: Vec<(Member, u32, &str, f64)> = Vec::new();
        let mut state_panels = Vec::new();
        for t in s.damaged_teeth() {
            let grid = pair.tooth_grid(t.member, slices, heights)?;
            let mask = t.mask(&grid);
            let frac = mask.removed_fraction(&grid, pair.wheel(t.member));
            teeth.push(json!({
                "member": t.member,
                "tooth": t.tooth,
                "kind": t.damage.kind(),
                "damage": t.damage,
                "removed_fraction": frac,
                "removed_cells": mask.removed_cells(),
            }));
            rows.push((t.member, t.tooth, t.damage.kind(), frac));
            if plot_dir.is_some() {
                state_panels.push((
                    format!(
                        "{}: {} on {} tooth {} (removed volume {:.1} %)",
                        s.name,
                        t.damage.name(),
                        t.member,
                        t.tooth,
                        100.0 * frac
                    ),
                    grid,
                    mask,
                ));
            }
        }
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
            "damaged_teeth": teeth,
        }));
        // One row per damaged tooth (the state's name on each, the description on the first).
        if rows.is_empty() {
            rows.push((s.member, s.tooth, kind, frac));
        }
        for (i, (member, tooth, kind, frac)) in rows.into_iter().enumerate() {
            let description = if i == 0 { s.description.as_str() } else { "" };
            text.push_str(&format!(
                "{:10} {:7} {:>5} {:10} {:>9.4}  {}\n",
                s.name,
                member.as_str(),
                tooth,
                kind,
                frac,
                description
            ));
        }
        if let Some(dir) = &plot_dir {
            if state_panels.is_empty() {
                state_panels.push((
                    format!("{}: {kind} (removed volume {:.1} %)", s.name, 100.0 * frac),
                    grid,
                    mask,
                ));
            }
            let state_panels: Vec<Panel> = state_panels
                .into_iter()
                .map(|(title, grid, mask)| mask_panel(title, &grid, &mask))
                .collect();
            // State names come from the catalogue: made safe file names, and distinct.
            let mut name = gear_experiment::write::safe_name(&s.name);
            while used.iter().any(|u| u.eq_ignore_ascii_case(&name)) {
                name.push('_');
            }
            used.push(name.clone());
            let path = crate::output::plot_in(dir, &format!("mask-{name}.{ext}"))?;
            let height = 420 * u32::try_from(state_panels.len()).unwrap_or(1).clamp(1, 16);
            draw(&path, &state_panels, 700, height)
                .with_context(|| format!("drawing {}", path.display()))?;
            if !ctx.json {
                eprintln!("wrote {}", path.display());
            }
            plots.push(path.display().to_string());
            panels.extend(state_panels);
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
