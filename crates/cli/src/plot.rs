//! Plots (SVG or PNG, chosen by the file extension) with an embedded font, so they render on a
//! fresh machine without fontconfig. DejaVu Sans is bundled (see `assets/DejaVuSans-LICENSE.txt`).

use std::path::Path;
use std::sync::Once;

use anyhow::{Context, anyhow};
use plotters::coord::Shift;
use plotters::prelude::*;

static FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");
static REGISTER: Once = Once::new();

fn register_font() {
    REGISTER.call_once(|| {
        // The bundled font is a valid TrueType file; a failure here would only lose text.
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    });
}

/// Default palette (colour-blind friendly, Okabe–Ito), cycled over series.
pub const PALETTE: [RGBColor; 8] = [
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(230, 159, 0),
    RGBColor(86, 180, 233),
    RGBColor(0, 0, 0),
    RGBColor(240, 228, 66),
];

/// One curve.
#[derive(Debug, Clone)]
pub struct Series {
    /// Legend text (empty: no legend entry).
    pub label: String,
    /// Abscissae.
    pub x: Vec<f64>,
    /// Ordinates (same length as `x`).
    pub y: Vec<f64>,
    /// Colour; `None` picks from [`PALETTE`] by position.
    pub color: Option<RGBColor>,
    /// Draw markers instead of a line.
    pub points: bool,
}

impl Series {
    /// A line series.
    pub fn line(label: impl Into<String>, x: Vec<f64>, y: Vec<f64>) -> Self {
        Self {
            label: label.into(),
            x,
            y,
            color: None,
            points: false,
        }
    }

    /// A marker series.
    pub fn points(label: impl Into<String>, x: Vec<f64>, y: Vec<f64>) -> Self {
        Self {
            points: true,
            ..Self::line(label, x, y)
        }
    }

    /// With an explicit colour.
    pub fn color(mut self, c: RGBColor) -> Self {
        self.color = Some(c);
        self
    }
}

/// One panel: axes, curves, vertical and horizontal marker lines.
#[derive(Debug, Clone, Default)]
pub struct Panel {
    /// Title above the panel.
    pub title: String,
    /// x-axis label.
    pub x_label: String,
    /// y-axis label.
    pub y_label: String,
    /// Curves.
    pub series: Vec<Series>,
    /// Vertical marker lines at these x (e.g. gearmesh harmonics).
    pub vlines: Vec<f64>,
    /// Horizontal dashed lines (e.g. thresholds) with labels.
    pub hlines: Vec<(f64, String)>,
    /// Logarithmic y axis (non-positive values are dropped).
    pub log_y: bool,
    /// Logarithmic x axis.
    pub log_x: bool,
}

/// Draws panels stacked vertically into `path` (`.svg` or `.png`), written atomically.
pub fn draw(
    path: &Path,
    panels: &[Panel],
    width: u32,
    height_per_panel: u32,
) -> anyhow::Result<()> {
    register_font();
    if panels.is_empty() {
        return Err(anyhow!("nothing to plot for {}", path.display()));
    }
    if let Some(dir) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    let tmp = tmp_path(path, &ext);
    let size = (width, height_per_panel * panels.len() as u32);
    match ext.as_str() {
        "svg" => {
            let root = SVGBackend::new(&tmp, size).into_drawing_area();
            draw_on(&root, panels)?;
            root.present()
                .map_err(|e| anyhow!("writing {}: {e}", path.display()))?;
        }
        "png" => {
            let root = BitMapBackend::new(&tmp, size).into_drawing_area();
            draw_on(&root, panels)?;
            root.present()
                .map_err(|e| anyhow!("writing {}: {e}", path.display()))?;
        }
        other => {
            return Err(anyhow!(
                "plot {}: unknown format {other:?} (use .svg or .png)",
                path.display()
            ));
        }
    }
    std::fs::rename(&tmp, path).with_context(|| format!("renaming {}", tmp.display()))?;
    Ok(())
}

/// A temporary sibling of `path` that keeps its extension (the PNG encoder picks the format
/// from it): `dir/.name.tmp.png`.
fn tmp_path(path: &Path, ext: &str) -> std::path::PathBuf {
    let stem = path.file_stem().and_then(|s| s.to_str()).unwrap_or("plot");
    path.with_file_name(format!(".{stem}.{}.tmp.{ext}", std::process::id()))
}

fn finite_range(vals: impl Iterator<Item = f64>, log: bool) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in vals.filter(|v| v.is_finite() && (!log || *v > 0.0)) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return if log { (1e-3, 1.0) } else { (0.0, 1.0) };
    }
    if log {
        (lo / 1.5, hi * 1.5)
    } else if hi - lo < 1e-300 {
        (lo - 0.5 * lo.abs().max(1.0), hi + 0.5 * hi.abs().max(1.0))
    } else {
        let pad = 0.05 * (hi - lo);
        (lo - pad, hi + pad)
    }
}

fn draw_on<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    panels: &[Panel],
) -> anyhow::Result<()> {
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| anyhow!("{e}");
    root.fill(&WHITE).map_err(e)?;
    let areas = root.split_evenly((panels.len(), 1));
    for (area, p) in areas.iter().zip(panels) {
        let (x0, x1) = finite_range(p.series.iter().flat_map(|s| s.x.iter().copied()), p.log_x);
        let (y0, y1) = finite_range(
            p.series
                .iter()
                .flat_map(|s| s.y.iter().copied())
                .chain(p.hlines.iter().map(|h| h.0)),
            p.log_y,
        );
        let mut b = ChartBuilder::on(area);
        b.caption(&p.title, ("sans-serif", 18))
            .margin(10)
            .x_label_area_size(40)
            .y_label_area_size(70);
        macro_rules! body {
            ($chart:expr) => {{
                let mut chart = $chart;
                chart
                    .configure_mesh()
                    .x_desc(p.x_label.as_str())
                    .y_desc(p.y_label.as_str())
                    .label_style(("sans-serif", 12))
                    .draw()
                    .map_err(e)?;
                for &v in &p.vlines {
                    chart
                        .draw_series(LineSeries::new(
                            [(v, y0), (v, y1)],
                            RGBColor(180, 180, 180).stroke_width(1),
                        ))
                        .map_err(e)?;
                }
                for (v, label) in &p.hlines {
                    let style = RGBColor(200, 0, 0).stroke_width(1);
                    let s = chart
                        .draw_series(DashedLineSeries::new([(x0, *v), (x1, *v)], 6, 4, style))
                        .map_err(e)?;
                    if !label.is_empty() {
                        s.label(label.as_str()).legend(move |(x, y)| {
                            PathElement::new([(x, y), (x + 18, y)], RGBColor(200, 0, 0))
                        });
                    }
                }
                let mut any_label = !p.hlines.is_empty();
                for (i, s) in p.series.iter().enumerate() {
                    let c = s.color.unwrap_or(PALETTE[i % PALETTE.len()]);
                    let pts =
                        s.x.iter()
                            .zip(&s.y)
                            .filter(|(x, y)| {
                                x.is_finite()
                                    && y.is_finite()
                                    && (!p.log_y || **y > 0.0)
                                    && (!p.log_x || **x > 0.0)
                            })
                            .map(|(x, y)| (*x, *y));
                    let drawn = if s.points {
                        chart
                            .draw_series(pts.map(|xy| Circle::new(xy, 3, c.filled())))
                            .map_err(e)?
                    } else {
                        chart
                            .draw_series(LineSeries::new(pts, c.stroke_width(1)))
                            .map_err(e)?
                    };
                    if !s.label.is_empty() {
                        any_label = true;
                        drawn.label(s.label.as_str()).legend(move |(x, y)| {
                            PathElement::new([(x, y), (x + 18, y)], c.stroke_width(2))
                        });
                    }
                }
                if any_label {
                    chart
                        .configure_series_labels()
                        .background_style(WHITE.mix(0.8))
                        .border_style(BLACK)
                        .label_font(("sans-serif", 12))
                        .draw()
                        .map_err(e)?;
                }
            }};
        }
        match (p.log_x, p.log_y) {
            (false, false) => body!(b.build_cartesian_2d(x0..x1, y0..y1).map_err(e)?),
            (false, true) => body!(
                b.build_cartesian_2d(x0..x1, (y0..y1).log_scale())
                    .map_err(e)?
            ),
            (true, false) => body!(
                b.build_cartesian_2d((x0..x1).log_scale(), y0..y1)
                    .map_err(e)?
            ),
            (true, true) => body!(
                b.build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())
                    .map_err(e)?
            ),
        }
    }
    Ok(())
}

/// A colour map (rows × columns of values, drawn as cells) into `path`, written atomically:
/// for example the SA spectrum over health states (rows) and orders (columns). Values are
/// shown in log10 when `log10` is set. `row_labels` name the rows.
pub fn heatmap(
    path: &Path,
    title: &str,
    x_label: &str,
    x_range: (f64, f64),
    rows: &[Vec<f64>],
    row_labels: &[String],
    log10: bool,
) -> anyhow::Result<()> {
    register_font();
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    let tmp = tmp_path(path, &ext);
    if let Some(dir) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    let size = (1200, 120 + 30 * rows.len().max(1) as u32);
    match ext.as_str() {
        "svg" => {
            let root = SVGBackend::new(&tmp, size).into_drawing_area();
            heat_on(&root, title, x_label, x_range, rows, row_labels, log10)?;
            root.present()
                .map_err(|e| anyhow!("writing {}: {e}", path.display()))?;
        }
        "png" => {
            let root = BitMapBackend::new(&tmp, size).into_drawing_area();
            heat_on(&root, title, x_label, x_range, rows, row_labels, log10)?;
            root.present()
                .map_err(|e| anyhow!("writing {}: {e}", path.display()))?;
        }
        other => return Err(anyhow!("plot {}: unknown format {other:?}", path.display())),
    }
    std::fs::rename(&tmp, path).with_context(|| format!("renaming {}", tmp.display()))?;
    Ok(())
}

fn heat_on<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    x_label: &str,
    (xa, xb): (f64, f64),
    rows: &[Vec<f64>],
    row_labels: &[String],
    log10: bool,
) -> anyhow::Result<()> {
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| anyhow!("{e}");
    root.fill(&WHITE).map_err(e)?;
    let tr = |v: f64| if log10 { v.max(1e-300).log10() } else { v };
    let vals: Vec<f64> = rows
        .iter()
        .flatten()
        .map(|v| tr(*v))
        .filter(|v| v.is_finite())
        .collect();
    let lo = vals.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = vals.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let span = if hi > lo { hi - lo } else { 1.0 };
    let n_rows = rows.len().max(1);
    let labels = row_labels.to_vec();
    let legend = if log10 {
        format!("{title}  (colour: log10, {lo:.2} dark … {hi:.2} yellow)")
    } else {
        format!("{title}  (colour: {lo:.3e} dark … {hi:.3e} yellow)")
    };
    let mut chart = ChartBuilder::on(root)
        .caption(legend, ("sans-serif", 16))
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(80)
        .build_cartesian_2d(xa..xb, (0..n_rows as i32 - 1).into_segmented())
        .map_err(e)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(x_label)
        .y_labels(n_rows)
        .y_label_formatter(&|y| match y {
            SegmentValue::CenterOf(i) => labels.get(*i as usize).cloned().unwrap_or_default(),
            _ => String::new(),
        })
        .label_style(("sans-serif", 12))
        .draw()
        .map_err(e)?;
    for (r, row) in rows.iter().enumerate() {
        let n = row.len().max(1);
        let dx = (xb - xa) / n as f64;
        let r = r as i32;
        chart
            .draw_series(row.iter().enumerate().map(|(c, v)| {
                let t = ((tr(*v) - lo) / span).clamp(0.0, 1.0);
                let col = ViridisRGB::get_color(t);
                let x = xa + c as f64 * dx;
                Rectangle::new(
                    [
                        (x, SegmentValue::Exact(r)),
                        (x + dx, SegmentValue::Exact(r + 1)),
                    ],
                    col.filled(),
                )
            }))
            .map_err(e)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn renders_svg_and_png_with_embedded_font() {
        let dir = std::env::temp_dir().join(format!("gearlab-plot-{}", std::process::id()));
        let x: Vec<f64> = (0..100).map(|i| i as f64).collect();
        let y: Vec<f64> = x.iter().map(|v| (v / 10.0).sin() + 2.0).collect();
        let panel = Panel {
            title: "test".into(),
            x_label: "x".into(),
            y_label: "y".into(),
            series: vec![Series::line("sin", x.clone(), y.clone())],
            vlines: vec![35.0],
            hlines: vec![(2.5, "limit".into())],
            log_y: true,
            log_x: false,
        };
        for ext in ["svg", "png"] {
            let p = dir.join(format!("t.{ext}"));
            draw(&p, &[panel.clone(), panel.clone()], 600, 300).unwrap();
            let bytes = std::fs::read(&p).unwrap();
            assert!(bytes.len() > 1000, "{ext} too small");
        }
        let svg = std::fs::read_to_string(dir.join("t.svg")).unwrap();
        assert!(svg.contains("limit") && svg.contains("sin"));
        let h = dir.join("h.png");
        heatmap(
            &h,
            "map",
            "order",
            (0.0, 10.0),
            &[vec![1.0, 2.0], vec![3.0, 4.0]],
            &["a".into(), "b".into()],
            true,
        )
        .unwrap();
        assert!(std::fs::metadata(&h).unwrap().len() > 1000);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
