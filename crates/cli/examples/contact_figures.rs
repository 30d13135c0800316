//! The figures of docs/model.md's "contact off the path of contact" section, PNG:
//!
//! - `off_path_lte.png`: the quasi-static loaded transmission error of the paper rig (ideal
//!   profiles, 15 N·m) over the damaged tooth's passage, healthy / BT6 / MT, with and without
//!   off-path contact;
//! - `off_path_sa.png`: the synchronous average (record 0, first block) of MT and BT6 at 30 rps
//!   from two campaign folders, before (`off_path_contact = false`) and after;
//! - `off_path_kurtosis.png`: the difference-signal kurtosis per state and speed from the two
//!   campaigns' `--json` reports.
//!
//! `cargo run -p gearlab --example contact_figures -- BEFORE_DIR AFTER_DIR BEFORE_JSON AFTER_JSON OUT_DIR`
//! (the campaign folders and `gearlab experiment --json` outputs; without arguments only the
//! transmission-error figure is drawn, into `docs/figures`).

#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs, dead_code)]

#[path = "../src/plot.rs"]
mod plot;

use std::path::{Path, PathBuf};

use gear_geom::{FaultCatalogue, GearPairParams};
use mesh_stiffness::{StiffnessParams, TabulatedMesh};
use plot::{Panel, Series};

fn lte_figure(out: &Path) -> anyhow::Result<()> {
    let pair = GearPairParams::paper_rig().check()?;
    let cat = FaultCatalogue::embedded()?;
    let w = 15.0 / pair.gear().base_radius_m;
    let mut series = Vec::new();
    for (i, state) in ["healthy", "BT6", "MT"].iter().enumerate() {
        for off in [false, true] {
            let params = StiffnessParams {
                profile_errors: false,
                pitch_errors: false,
                off_path_contact: off,
                ..StiffnessParams::default()
            };
            let mesh = TabulatedMesh::new(&pair, &params, cat.get(state).expect("state"))?;
            let (x, y): (Vec<f64>, Vec<f64>) = (0..1200)
                .map(|k| {
                    let s = -2.0 + 6.0 * k as f64 / 1200.0;
                    (s, mesh.loaded_transmission_error_m(s, w) * 1e6)
                })
                .filter(|(_, y)| y.is_finite())
                .unzip();
            let mx = y.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let mn = y.iter().copied().fold(f64::INFINITY, f64::min);
            println!("LTE {state:8} off_path {off:5}: {mn:.3} … {mx:.3} µm");
            let label = format!(
                "{state}, {}",
                if off { "off-path contact" } else { "path only" }
            );
            series.push(
                Series::line(label, x, y)
                    .color(plot::PALETTE[2 * i + usize::from(off)])
                    .size(if off { 2 } else { 1 }),
            );
        }
    }
    plot::draw(
        &out.join("off_path_lte.png"),
        &[Panel {
            title:
                "Loaded static transmission error, paper rig, ideal profiles, 15 N·m brake torque"
                    .into(),
            x_label: "mesh position s (cycles; the damaged gear tooth is pair 0)".into(),
            y_label: "mesh deflection δ (µm)".into(),
            series,
            ..Panel::default()
        }],
        1100,
        480,
    )
}

fn read_case(dir: &Path, speed: &str, state: &str) -> anyhow::Result<Vec<f64>> {
    let json = dir.join(format!("cases/v0/{speed}/{state}/r000.json"));
    let r = gear_experiment::campaign::store::read_file(&json)?;
    r.sa.first()
        .cloned()
        .ok_or_else(|| anyhow::anyhow!("{}: no SA", json.display()))
}

fn sa_figure(before: &Path, after: &Path, out: &Path) -> anyhow::Result<()> {
    let mut panels = Vec::new();
    for state in ["MT", "BT6"] {
        let mut series = Vec::new();
        for (i, (label, dir)) in [("before", before), ("after", after)].iter().enumerate() {
            let sa = read_case(dir, "30rps", state)?;
            let n = sa.len() as f64;
            let x = (0..sa.len()).map(|k| 360.0 * k as f64 / n).collect();
            series.push(Series::line(*label, x, sa).color(plot::PALETTE[3 * i]));
        }
        panels.push(Panel {
            title: format!("{state}, 30 rps: synchronous average (record 0, first block)"),
            x_label: "gear angle (deg)".into(),
            y_label: "acceleration (g)".into(),
            series,
            ..Panel::default()
        });
    }
    plot::draw(&out.join("off_path_sa.png"), &panels, 1100, 380)
}

/// (state, speed, kurtosis) rows of a campaign `--json` report.
fn kurtosis_rows(json: &Path) -> anyhow::Result<Vec<(String, f64, f64)>> {
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(json)?)?;
    let mut rows = Vec::new();
    let mut walk = vec![&v];
    while let Some(x) = walk.pop() {
        match x {
            serde_json::Value::Object(m) => {
                if let (Some(st), Some(sp), Some(k)) = (
                    m.get("state").and_then(|s| s.as_str()),
                    m.get("speed_rps").and_then(|s| s.as_f64()),
                    m.get("diff_kurtosis").and_then(|s| s.as_f64()),
                ) {
                    rows.push((st.to_string(), sp, k));
                }
                walk.extend(m.values());
            }
            serde_json::Value::Array(a) => walk.extend(a.iter()),
            _ => {}
        }
    }
    Ok(rows)
}

fn kurtosis_figure(before: &Path, after: &Path, out: &Path) -> anyhow::Result<()> {
    let states = ["healthy", "CT4", "BT3", "BT6", "MT"];
    let mut panels = Vec::new();
    for speed in [45.0, 30.0] {
        let mut series = Vec::new();
        for (i, (label, json)) in [("before", before), ("after", after)].iter().enumerate() {
            let rows = kurtosis_rows(json)?;
            let (x, y): (Vec<f64>, Vec<f64>) = states
                .iter()
                .enumerate()
                .filter_map(|(k, st)| {
                    rows.iter()
                        .find(|r| r.0 == *st && (r.1 - speed).abs() < 1e-6)
                        .map(|r| (k as f64, r.2))
                })
                .unzip();
            series.push(
                Series::points(*label, x, y)
                    .color(plot::PALETTE[3 * i])
                    .size(5),
            );
        }
        panels.push(Panel {
            title: format!("{speed} rps: difference-signal kurtosis (mean over blocks)"),
            x_label: "health state".into(),
            y_label: "kurtosis".into(),
            series,
            x_categories: states.iter().map(|s| s.to_string()).collect(),
            hlines: vec![(3.0, "Gaussian (3)".into())],
            ..Panel::default()
        });
    }
    plot::draw(&out.join("off_path_kurtosis.png"), &panels, 900, 360)
}

fn main() -> anyhow::Result<()> {
    let args: Vec<PathBuf> = std::env::args_os().skip(1).map(PathBuf::from).collect();
    let out = args
        .get(4)
        .cloned()
        .unwrap_or_else(|| PathBuf::from("docs/figures"));
    lte_figure(&out)?;
    if let [before, after, bj, aj, ..] = args.as_slice() {
        sa_figure(before, after, &out)?;
        kurtosis_figure(bj, aj, &out)?;
    }
    println!("figures in {}", out.display());
    Ok(())
}
