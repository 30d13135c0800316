//! The campaign's figures and `summary.md`, drawn from gear-experiment's streamed
//! [`Evaluation`] (the numbers are the library's; this module only draws and writes text).

use std::fmt::Write as _;
use std::path::Path;

use gear_experiment::campaign::config::Resolved;
use gear_experiment::campaign::evaluate::{Evaluation, Group, Row};
use gear_experiment::campaign::plan::fmt_speed;
use health_indicator::segment_signal;
use order_tracking::MeshFilter;

use crate::output::write_atomic;
use crate::plot::{Panel, Series, draw, heatmap};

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
    write_summary(out, r, ev, &figures)?;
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

fn group_figures(out: &Path, g: &Group) -> anyhow::Result<Vec<(String, String)>> {
    let (zg, _zp) = g.teeth;
    let suffix = format!("v{}_{}rps", g.variant, fmt_speed(g.speed_rps));
    let fig = |name: &str| out.join("figures").join(format!("{name}_{suffix}.png"));
    let mut figs = Vec::new();

    // Fig. 6: GMS over one gear revolution.
    let gms_series: Vec<Series> = g
        .states
        .iter()
        .map(|s| {
            let n = s.gms_curve.len().max(1);
            let x: Vec<f64> = (0..n).map(|i| 360.0 * i as f64 / n as f64).collect();
            Series::line(s.state.clone(), x, s.gms_curve.clone())
        })
        .collect();
    let p = fig("fig06_gms");
    draw(
        &p,
        &[Panel {
            title: format!(
                "GMS over one gear revolution, {} rps ({})",
                fmt_speed(g.speed_rps),
                g.label
            ),
            x_label: "gear rotation, deg".into(),
            y_label: "GMS, N/m".into(),
            series: gms_series,
            ..Panel::default()
        }],
        1100,
        500,
    )?;
    figs.push(("GMS per state (fig. 6)".into(), rel(out, &p)));

    // SA per state: first block of the first record.
    let panels: Vec<Panel> = g
        .states
        .iter()
        .filter_map(|s| {
            let sa = s.first_sa.as_ref()?;
            let n = sa.len();
            let x: Vec<f64> = (0..n).map(|i| i as f64 / n as f64).collect();
            Some(Panel {
                title: format!("SA, {}", s.state),
                x_label: "gear revolution".into(),
                y_label: "g".into(),
                series: vec![Series::line("", x, sa.clone())],
                ..Panel::default()
            })
        })
        .collect();
    if !panels.is_empty() {
        let p = fig("sa_per_state");
        draw(&p, &panels, 1000, 160)?;
        figs.push(("SA per state".into(), rel(out, &p)));
    }

    // Fig. 7: SA spectrum per state normalised by the healthy mean spectrum.
    if g.max_order > 1
        && let Some(healthy) = g.states.first()
    {
        let mut map = Vec::new();
        let mut labels = Vec::new();
        for s in &g.states {
            map.push(
                s.mean_spectrum
                    .iter()
                    .zip(&healthy.mean_spectrum)
                    .skip(1)
                    .map(|(a, h)| if *h > 0.0 { a / h } else { 1.0 })
                    .collect(),
            );
            labels.push(s.state.clone());
        }
        let p = fig("fig07_spectrum_map");
        heatmap(
            &p,
            &format!("SA spectrum / healthy mean, {} rps", fmt_speed(g.speed_rps)),
            "gear shaft order",
            (1.0, g.max_order as f64),
            &map,
            &labels,
            true,
        )?;
        figs.push((
            "SA spectrum map over states, normalised by the healthy mean (fig. 7)".into(),
            rel(out, &p),
        ));
    }

    // Fig. 8: difference-signal RMS (normalised by healthy) and kurtosis per state.
    let xs: Vec<f64> = (0..g.states.len()).map(|i| i as f64).collect();
    let h_rms = g.rows.first().map(|x| x.diff_rms).unwrap_or(1.0);
    let stats = |f: &dyn Fn(&gear_experiment::campaign::evaluate::StateData) -> &[f64],
                 norm: f64| {
        let mut m = Vec::new();
        let mut lo = Vec::new();
        let mut hi = Vec::new();
        for s in &g.states {
            let (mu, sd) = mean_sd(f(s), norm);
            m.push(mu);
            lo.push(mu - sd);
            hi.push(mu + sd);
        }
        (m, lo, hi)
    };
    let (rm, rl, rh) = stats(&|s| &s.diff_rms, h_rms);
    let (km, kl, kh) = stats(&|s| &s.diff_kurtosis, 1.0);
    let names: Vec<String> = g.states.iter().map(|s| s.state.clone()).collect();
    let p = fig("fig08_trends");
    draw(
        &p,
        &[
            Panel {
                title: format!(
                    "difference-signal RMS / healthy mean, {} rps — states: {}",
                    fmt_speed(g.speed_rps),
                    names.join(" ")
                ),
                x_label: "health state (index)".into(),
                y_label: "normalised RMS".into(),
                series: vec![
                    Series::points("mean", xs.clone(), rm),
                    Series::points("−1σ", xs.clone(), rl),
                    Series::points("+1σ", xs.clone(), rh),
                ],
                ..Panel::default()
            },
            Panel {
                title: "difference-signal kurtosis".into(),
                x_label: "health state (index)".into(),
                y_label: "kurtosis".into(),
                series: vec![
                    Series::points("mean", xs.clone(), km),
                    Series::points("−1σ", xs.clone(), kl),
                    Series::points("+1σ", xs.clone(), kh),
                ],
                ..Panel::default()
            },
        ],
        1000,
        360,
    )?;
    figs.push((
        "RMS and kurtosis trends of the difference signal (fig. 8)".into(),
        rel(out, &p),
    ));

    // Fig. 10: difference signal and the segment signals per GM harmonic, for a few states.
    let mut panels = Vec::new();
    for want in ["healthy", "CT2", "BT3", "MT"] {
        let Some(s) = g.states.iter().find(|s| s.state.eq_ignore_ascii_case(want)) else {
            continue;
        };
        let Some(sa) = &s.first_sa else { continue };
        let n = sa.len();
        let x: Vec<f64> = (0..n).map(|i| i as f64 / n as f64).collect();
        let diff = order_tracking::signals::difference(sa, &MeshFilter::new(&[zg]))?;
        let mut series = vec![Series::line("difference", x.clone(), diff.clone())];
        let params =
            gear_experiment::signal::feature_params(g.fs_hz, g.nominal_gear_hz, n).resolved(zg, n);
        let segs = params.segments(zg, &[zg], n)?;
        let span = diff.iter().fold(0.0f64, |m, v| m.max(v.abs())).max(1e-12) * 2.5;
        for (j, seg) in segs.iter().take(8).enumerate() {
            let sig = segment_signal(sa, seg)?;
            let off = -span * (j + 1) as f64;
            series.push(Series::line(
                format!("GM{}", seg.harmonic),
                x.clone(),
                sig.iter().map(|v| v + off).collect(),
            ));
        }
        panels.push(Panel {
            title: format!(
                "{}: difference signal and segment signals (GM1…GM8, offset), {} rps",
                s.state,
                fmt_speed(g.speed_rps)
            ),
            x_label: "gear revolution".into(),
            y_label: "g (offset per segment)".into(),
            series,
            ..Panel::default()
        });
    }
    if !panels.is_empty() {
        let p = fig("fig10_segments");
        draw(&p, &panels, 1100, 420)?;
        figs.push((
            "Difference signal and segment signals per GM harmonic (fig. 10)".into(),
            rel(out, &p),
        ));
    }

    // Fig. 11: both HIs per state, log scale, thresholds.
    let med =
        |f: &dyn Fn(&Row) -> f64| -> Vec<f64> { g.rows.iter().map(|x| f(x).max(1e-2)).collect() };
    let mut series = vec![
        Series::points(
            "traditional HI (median σ)",
            xs.clone(),
            med(&|r| r.traditional.median_sigma),
        ),
        Series::points(
            "sensitive HI (median σ)",
            xs.clone(),
            med(&|r| r.sensitive.median_sigma),
        ),
    ];
    for label in ["traditional", "sensitive"] {
        let (mut px, mut py) = (Vec::new(), Vec::new());
        for (i, s) in g.states.iter().enumerate() {
            let v = if label == "traditional" {
                &s.traditional_sigma
            } else {
                &s.sensitive_sigma
            };
            for x in v {
                px.push(i as f64 + if label == "traditional" { -0.12 } else { 0.12 });
                py.push(x.max(1e-2));
            }
        }
        series.push(Series::points(format!("{label}, every block"), px, py));
    }
    let p = fig("fig11_hi");
    draw(
        &p,
        &[Panel {
            title: format!(
                "standardised HI per state, {} rps — states: {}",
                fmt_speed(g.speed_rps),
                names.join(" ")
            ),
            x_label: "health state (index)".into(),
            y_label: "HI, σ (log)".into(),
            series,
            hlines: vec![(3.0, "3σ".into()), (6.0, "6σ".into())],
            log_y: true,
            ..Panel::default()
        }],
        1100,
        520,
    )?;
    figs.push(("Sensitive vs traditional HI (fig. 11)".into(), rel(out, &p)));
    Ok(figs)
}

fn write_summary(
    out: &Path,
    r: &Resolved,
    ev: &Evaluation,
    figures: &[(String, String)],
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
