//! The campaign's figures and `summary.md`, drawn from gear-experiment's streamed
//! [`Evaluation`] (the numbers are the library's; this module only draws and writes text).

use std::fmt::Write as _;
use std::path::Path;

use gear_experiment::campaign::claims::{Claim, claims};
use gear_experiment::campaign::config::Resolved;
use gear_experiment::campaign::evaluate::{Evaluation, Group, Row, StateData};
use gear_experiment::campaign::plan::fmt_speed;
use health_indicator::segment_signal;
use order_tracking::MeshFilter;

use crate::output::write_atomic;
use crate::plot::{PALETTE, Panel, Series, draw, draw_grid, heatmap};
use plotters::style::RGBColor;

/// A markdown table of the rows.
pub fn table_text(rows: &[Row]) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "| variant | speed rps | state | blocks | GMS mean N/m | diff RMS g | diff kurt | trad median σ | trad AUC | trad ≥3σ | sens median σ | sens AUC | sens ≥3σ |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    let auc = |a: Option<f64>| a.map_or("–".to_string(), |v| format!("{v:.2}"));
    for r in rows {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {:.4e} | {:.3e} | {:.2} | {:.2} | {} | {:.0}% | {:.2} | {} | {:.0}% |",
            r.variant,
            fmt_speed(r.speed_rps),
            r.state,
            r.blocks,
            r.gms_mean_n_per_m,
            r.diff_rms,
            r.diff_kurtosis,
            r.traditional.median_sigma,
            auc(r.traditional.auc),
            100.0 * r.traditional.detect_3sigma,
            r.sensitive.median_sigma,
            auc(r.sensitive.auc),
            100.0 * r.sensitive.detect_3sigma,
        );
    }
    s
}

/// Draws every figure and writes `summary.md`; returns the figures (title, relative path).
pub fn write(out: &Path, r: &Resolved, ev: &Evaluation) -> anyhow::Result<Vec<(String, String)>> {
    let mut figures = Vec::new();
    for g in &ev.groups {
        figures.extend(group_figures(out, g)?);
    }
    let cl = claims(r, ev)?;
    write_atomic(
        &out.join("claims.json"),
        serde_json::to_string_pretty(&cl)?.as_bytes(),
    )?;
    write_summary(out, r, ev, &figures, &cl)?;
    Ok(figures)
}

fn rel(out: &Path, p: &Path) -> String {
    p.strip_prefix(out).unwrap_or(p).display().to_string()
}

fn mean_sd(v: &[f64], norm: f64) -> (f64, f64) {
    let v: Vec<f64> = v.iter().map(|x| x / norm).collect();
    let n = v.len().max(1) as f64;
    let mu = v.iter().sum::<f64>() / n;
    let sd = (v.iter().map(|x| (x - mu) * (x - mu)).sum::<f64>() / n).sqrt();
    (mu, sd)
}

/// Degrees of the gear relative to the damaged tooth's engagement, wrapped into [-180, 180),
/// for sample `i` of `n` of an SA whose damaged tooth enters at `shift` (fraction of a rev).
fn deg_from_tooth(i: usize, n: usize, shift: f64) -> f64 {
    let f = (i as f64 / n as f64 - shift).rem_euclid(1.0);
    if f >= 0.5 {
        360.0 * (f - 1.0)
    } else {
        360.0 * f
    }
}

/// `(x, y)` of one revolution of `y` on the damaged-tooth angle axis, sorted by x.
fn on_tooth_axis(y: &[f64], shift: f64, scale: f64) -> (Vec<f64>, Vec<f64>) {
    let n = y.len();
    let mut v: Vec<(f64, f64)> = y
        .iter()
        .enumerate()
        .map(|(i, v)| (deg_from_tooth(i, n, shift), v * scale))
        .collect();
    v.sort_by(|a, b| a.0.total_cmp(&b.0));
    v.into_iter().unzip()
}

/// The state's damaged-tooth position in its SA frame, falling back to the healthy state's
/// (then 0) when the stored cases predate it.
fn shift_of(g: &Group, s: &StateData) -> (f64, bool) {
    match s.damaged_tooth_rev {
        Some(x) => (x, true),
        None => (
            g.states
                .iter()
                .find_map(|t| t.damaged_tooth_rev)
                .unwrap_or(0.0),
            false,
        ),
    }
}

fn group_figures(out: &Path, g: &Group) -> anyhow::Result<Vec<(String, String)>> {
    let (zg, _zp) = g.teeth;
    let suffix = format!("v{}_{}rps", g.variant, fmt_speed(g.speed_rps));
    let fig = |name: &str| out.join("figures").join(format!("{name}_{suffix}.png"));
    let mut figs = Vec::new();
    let speed = fmt_speed(g.speed_rps);
    let names: Vec<String> = g.states.iter().map(|s| s.state.clone()).collect();

    // Fig. 6: per state, the GMS and the SA of the same record on one angle axis, the damaged
    // tooth's engagement at 0°.
    let cols = 4usize;
    let mut panels = Vec::new();
    let mut aligned_all = true;
    for chunk in g.states.chunks(cols) {
        let mut gms_row = Vec::new();
        let mut sa_row = Vec::new();
        for s in chunk {
            let (shift, aligned) = shift_of(g, s);
            aligned_all &= aligned;
            let (gx, gy) = match &s.first_gms_sa {
                Some(k) => on_tooth_axis(k, shift, 1e-8),
                None => on_tooth_axis(&s.gms_curve, 0.0, 1e-8),
            };
            gms_row.push(Panel {
                title: format!("{}: GMS", s.state),
                x_label: "gear angle from damaged tooth, deg".into(),
                y_label: "GMS, ×10⁸ N/m".into(),
                series: vec![Series::line("", gx, gy).color(PALETTE[0])],
                vlines: vec![0.0],
                x_range: Some((-180.0, 180.0)),
                ..Panel::default()
            });
            let (sx, sy) = s
                .first_sa
                .as_ref()
                .map(|sa| on_tooth_axis(sa, shift, 1.0))
                .unwrap_or_default();
            sa_row.push(Panel {
                title: format!("{}: SA", s.state),
                x_label: "gear angle from damaged tooth, deg".into(),
                y_label: "SA, g".into(),
                series: vec![Series::line("", sx, sy).color(PALETTE[3])],
                vlines: vec![0.0],
                x_range: Some((-180.0, 180.0)),
                ..Panel::default()
            });
        }
        while gms_row.len() < cols {
            gms_row.push(Panel::default());
            sa_row.push(Panel::default());
        }
        panels.extend(gms_row);
        panels.extend(sa_row);
    }
    let p = fig("fig06_gms_sa");
    draw_grid(&p, &panels, cols, 420, 230)?;
    figs.push((
        format!(
            "GMS and SA per state on one angle axis, damaged tooth at 0° (fig. 6){}",
            if aligned_all {
                ""
            } else {
                " — some states' cases predate the stored GMS; their origin is a guess"
            }
        ),
        rel(out, &p),
    ));

    // Fig. 7: SA spectrum per state normalised by the healthy mean spectrum.
    if g.max_order > 1
        && let Some(healthy) = g.states.first()
    {
        let mut map = Vec::new();
        for s in &g.states {
            map.push(
                s.mean_spectrum
                    .iter()
                    .zip(&healthy.mean_spectrum)
                    .skip(1)
                    .map(|(a, h)| if *h > 0.0 { a / h } else { 1.0 })
                    .collect(),
            );
        }
        let p = fig("fig07_spectrum_map");
        heatmap(
            &p,
            &format!("SA amplitude spectrum / healthy mean, {speed} rps"),
            "gear shaft order",
            (1.0, g.max_order as f64),
            &map,
            &names,
            true,
            "amplitude / healthy (log)",
        )?;
        figs.push((
            "SA spectrum map over states, normalised by the healthy mean (fig. 7)".into(),
            rel(out, &p),
        ));
    }

    // Fig. 8: difference-signal RMS (normalised by healthy) and kurtosis per state.
    let h_rms = g.rows.first().map(|x| x.diff_rms).unwrap_or(1.0);
    let trend = |f: &dyn Fn(&StateData) -> &[f64], norm: f64| -> Vec<Series> {
        let mut out = Vec::new();
        for (i, s) in g.states.iter().enumerate() {
            let (mu, sd) = mean_sd(f(s), norm);
            let c = PALETTE[i % PALETTE.len()];
            let x = i as f64;
            out.push(
                Series::line("", vec![x, x], vec![mu - sd, mu + sd])
                    .color(c)
                    .size(2),
            );
            out.push(Series::points("", vec![x], vec![mu]).color(c).size(5));
        }
        out
    };
    let p = fig("fig08_trends");
    draw(
        &p,
        &[
            Panel {
                title: format!(
                    "difference-signal RMS / healthy mean, {speed} rps (dot: mean, bar: ±1 s.d. over blocks)"
                ),
                x_label: "health state".into(),
                y_label: "RMS / healthy RMS".into(),
                series: trend(&|s| &s.diff_rms, h_rms),
                x_categories: names.clone(),
                ..Panel::default()
            },
            Panel {
                title: format!("difference-signal kurtosis, {speed} rps (dot: mean, bar: ±1 s.d.)"),
                x_label: "health state".into(),
                y_label: "kurtosis".into(),
                series: trend(&|s| &s.diff_kurtosis, 1.0),
                hlines: vec![(3.0, "3: Gaussian".into())],
                x_categories: names.clone(),
                ..Panel::default()
            },
        ],
        1100,
        380,
    )?;
    figs.push((
        "RMS and kurtosis trends of the difference signal (fig. 8)".into(),
        rel(out, &p),
    ));

    // Fig. 10: difference signal and the segment signals per GM harmonic, for a few states,
    // each in its own scaled panel (rows: signals, columns: states).
    let shown: Vec<&StateData> = ["healthy", "CT2", "BT3", "MT"]
        .iter()
        .filter_map(|w| g.states.iter().find(|s| s.state.eq_ignore_ascii_case(w)))
        .filter(|s| s.first_sa.is_some())
        .collect();
    if let Some(first) = shown.first().and_then(|s| s.first_sa.as_ref()) {
        let n = first.len();
        let params =
            gear_experiment::signal::feature_params(g.fs_hz, g.nominal_gear_hz, n).resolved(zg, n);
        let segs = params.segments(zg, &[zg], n)?;
        let segs: Vec<_> = segs.iter().take(8).collect();
        let mut rows: Vec<Vec<Panel>> = vec![Vec::new(); segs.len() + 1];
        for s in &shown {
            let Some(sa) = &s.first_sa else { continue };
            if sa.len() != n {
                continue;
            }
            let (shift, _) = shift_of(g, s);
            let diff = order_tracking::signals::difference(sa, &MeshFilter::new(&[zg]))?;
            let (x, y) = on_tooth_axis(&diff, shift, 1.0);
            rows[0].push(Panel {
                title: format!("{}: difference signal", s.state),
                x_label: "deg from damaged tooth".into(),
                y_label: "g".into(),
                series: vec![Series::line("", x, y).color(PALETTE[10])],
                x_range: Some((-180.0, 180.0)),
                ..Panel::default()
            });
            for (j, seg) in segs.iter().enumerate() {
                let sig = segment_signal(sa, seg)?;
                let (x, y) = on_tooth_axis(&sig, shift, 1.0);
                rows[j + 1].push(Panel {
                    title: format!("{}: GM{} segment", s.state, seg.harmonic),
                    x_label: "deg from damaged tooth".into(),
                    y_label: "g".into(),
                    series: vec![Series::line("", x, y).color(PALETTE[j % PALETTE.len()])],
                    x_range: Some((-180.0, 180.0)),
                    ..Panel::default()
                });
            }
        }
        let cols = rows[0].len();
        let panels: Vec<Panel> = rows.into_iter().flatten().collect();
        if cols > 0 {
            let p = fig("fig10_segments");
            draw_grid(&p, &panels, cols, 380, 170)?;
            figs.push((
                "Difference signal and segment signals per GM harmonic, each on its own scale (fig. 10)"
                    .into(),
                rel(out, &p),
            ));
        }
    }

    // Fig. 11: both HIs per state, log scale, thresholds, the floor shown as a floor.
    let xs: Vec<f64> = (0..g.states.len()).map(|i| i as f64).collect();
    let med = |f: &dyn Fn(&Row) -> f64| -> Vec<f64> { g.rows.iter().map(f).collect() };
    let mut series = Vec::new();
    for (label, off, light, dark) in [
        ("traditional", -0.15, RGBColor(158, 202, 225), PALETTE[0]),
        ("sensitive", 0.15, RGBColor(253, 190, 133), PALETTE[1]),
    ] {
        let (mut px, mut py) = (Vec::new(), Vec::new());
        for (i, s) in g.states.iter().enumerate() {
            let v = if label == "traditional" {
                &s.traditional_sigma
            } else {
                &s.sensitive_sigma
            };
            for x in v {
                px.push(i as f64 + off);
                py.push(*x);
            }
        }
        series.push(
            Series::points(format!("{label}, each block"), px, py)
                .color(light)
                .size(2),
        );
        let m = if label == "traditional" {
            med(&|r| r.traditional.median_sigma)
        } else {
            med(&|r| r.sensitive.median_sigma)
        };
        series.push(
            Series::points(
                format!("{label}, median"),
                xs.iter().map(|x| x + off).collect(),
                m,
            )
            .color(dark)
            .size(5),
        );
    }
    let p = fig("fig11_hi");
    draw(
        &p,
        &[Panel {
            title: format!("standardised HI per state, {speed} rps"),
            x_label: "health state".into(),
            y_label: "HI, σ (log scale)".into(),
            series,
            hlines: vec![(3.0, "3σ".into()), (6.0, "6σ".into())],
            log_y: true,
            y_floor: Some(1e-2),
            x_categories: names.clone(),
            ..Panel::default()
        }],
        1200,
        540,
    )?;
    figs.push(("Sensitive vs traditional HI (fig. 11)".into(), rel(out, &p)));
    Ok(figs)
}

/// A markdown table of the claims.
pub fn claims_text(cl: &[Claim]) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "| claim | paper | this run | criterion | reproduced |");
    let _ = writeln!(s, "|---|---|---|---|---|");
    for c in cl {
        let verdict = match c.reproduced {
            Some(true) => "reproduced",
            Some(false) => "**not reproduced**",
            None => "not checkable",
        };
        let _ = writeln!(
            s,
            "| `{}` | {} | {} | {} | {verdict} |",
            c.id,
            c.paper.replace('|', "/"),
            c.measured.replace('|', "/"),
            c.criterion.replace('|', "/")
        );
    }
    s
}

fn write_summary(
    out: &Path,
    r: &Resolved,
    ev: &Evaluation,
    figures: &[(String, String)],
    cl: &[Claim],
) -> anyhow::Result<()> {
    let c = &r.config.campaign;
    let mut s = String::new();
    let _ = writeln!(s, "# {}\n", c.name);
    let _ = writeln!(
        s,
        "Config: `{}` · catalogue `{}` · speeds {:?} rps · {} state(s) · {} healthy + {} faulty record(s) per state · {} s per record · {} variant(s) · seed {}\n",
        r.origin,
        r.catalogue.origin,
        c.speeds_rps,
        r.states.len(),
        c.healthy_records,
        c.records_per_state,
        c.seconds_per_record,
        r.variants.len(),
        c.seed
    );
    let _ = writeln!(
        s,
        "Both HIs are fitted on the healthy training records ({:.0} %, record-level split so blocks of one record never sit on both sides) and standardised with {} calibration; the `healthy` row is the held-out healthy test set. σ values are medians over blocks; AUC is against the healthy test blocks.\n",
        100.0 * c.train_fraction,
        ev.calibration
    );
    for v in &r.variants {
        if !v.assignments.is_empty() {
            let _ = writeln!(s, "- variant {}: `{}`", v.index, v.label());
        }
    }
    let _ = writeln!(s, "\n## Evaluation\n\n{}", table_text(&ev.rows()));
    let _ = writeln!(s, "## Paper vs this run\n");
    let _ = writeln!(
        s,
        "Each checkable claim of the source paper (O. Matania et al., localized tooth breakage in helical gears: multi-slice fault modelling and a sensitive health indicator, Structural Health Monitoring, SAGE, 2025, doi:10.1177/14759217251369337), the value this run measured (computed from this run's data by `gear_experiment::campaign::claims`), and the criterion for \"reproduced\". Also in [claims.json](claims.json).\n"
    );
    let _ = writeln!(
        s,
        "Conditions of the HI claims: {}. The σ values scale with the SA block length and the healthy spread (see docs/detector.md, \"Block length and error grade of the default campaign\").\n",
        gear_experiment::campaign::claims::conditions(r)
    );
    let _ = writeln!(s, "{}", claims_text(cl));
    let _ = writeln!(
        s,
        "Tables: [evaluation.csv](evaluation.csv), [evaluation.json](evaluation.json), per-block features [features.csv](features.csv).\n"
    );
    let _ = writeln!(s, "## Figures\n");
    for (title, path) in figures {
        let _ = writeln!(s, "### {title}\n\n![{title}]({path})\n");
    }
    write_atomic(&out.join("summary.md"), s.as_bytes())
}
