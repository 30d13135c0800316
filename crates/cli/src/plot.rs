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

/// Qualitative palette of 12 distinct colours (Tableau 10 plus black and dark gold), one per
/// health state of the default catalogue, cycled beyond that.
pub const PALETTE: [RGBColor; 12] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
    RGBColor(0, 0, 0),
    RGBColor(184, 134, 11),
];

/// Colours of threshold lines (3σ, 6σ, …), distinct from each other.
const THRESHOLDS: [RGBColor; 3] = [
    RGBColor(230, 120, 0),
    RGBColor(170, 0, 0),
    RGBColor(90, 0, 120),
];

/// Colour of the marker lines (gearmesh harmonics, the damaged tooth).
const MARK: RGBColor = RGBColor(200, 0, 0);

/// Width of the legend column to the right of a panel, px.
const LEGEND_W: u32 = 200;

/// The plot formats to write for a `--format` value: `png` (the default everywhere), `svg`,
/// or `both`.
pub fn formats(s: &str) -> anyhow::Result<Vec<&'static str>> {
    match s {
        "png" => Ok(vec!["png"]),
        "svg" => Ok(vec!["svg"]),
        "both" => Ok(vec!["png", "svg"]),
        other => Err(anyhow!("--format must be png, svg or both, got {other:?}")),
    }
}

/// A path ending in `.both` stands for the same figure as `.png` and `.svg`.
fn is_both(path: &Path) -> bool {
    path.extension().and_then(|e| e.to_str()) == Some("both")
}

/// Checks a `--format` value (`png`, `svg` or `both`); the plot file names end in it.
pub fn check_format(s: &str) -> anyhow::Result<()> {
    formats(s).map(|_| ())
}

/// A tick label: at most 4 significant digits, no float noise (`1e-4`, not `9.99999999e-5`),
/// exponent notation only for very large or small magnitudes.
pub fn tick(v: f64) -> String {
    if !v.is_finite() {
        return String::new();
    }
    let a = v.abs();
    if a < 1e-12 {
        return "0".into();
    }
    let e = a.log10().floor();
    if !(-3.0..5.0).contains(&e) {
        let mut m = ((v / 10f64.powf(e)) * 100.0).round() / 100.0;
        let mut e = e;
        if m.abs() >= 10.0 {
            m /= 10.0;
            e += 1.0;
        }
        let ms = trim(format!("{m:.2}"));
        return if ms == "1" {
            format!("1e{e:.0}")
        } else if ms == "-1" {
            format!("-1e{e:.0}")
        } else {
            format!("{ms}e{e:.0}")
        };
    }
    let decimals = (3.0 - e).clamp(0.0, 6.0) as usize;
    trim(format!("{v:.decimals$}"))
}

/// `v` rounded to 2 significant digits.
fn sig2(v: f64) -> f64 {
    if v == 0.0 || !v.is_finite() {
        return v;
    }
    let e = v.abs().log10().floor() - 1.0;
    (v / 10f64.powf(e)).round() * 10f64.powf(e)
}

fn trim(s: String) -> String {
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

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
    /// Marker radius (points) or line width, px.
    pub size: u32,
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
            size: 1,
        }
    }

    /// A marker series.
    pub fn points(label: impl Into<String>, x: Vec<f64>, y: Vec<f64>) -> Self {
        Self {
            points: true,
            size: 3,
            ..Self::line(label, x, y)
        }
    }

    /// With an explicit colour.
    pub fn color(mut self, c: RGBColor) -> Self {
        self.color = Some(c);
        self
    }

    /// With a marker radius or line width, px.
    pub fn size(mut self, px: u32) -> Self {
        self.size = px;
        self
    }
}

/// One panel: axes, curves, vertical and horizontal marker lines.
#[derive(Debug, Clone, Default)]
pub struct Panel {
    /// Title above the panel.
    pub title: String,
    /// x-axis label (with its unit).
    pub x_label: String,
    /// y-axis label (with its unit).
    pub y_label: String,
    /// Curves.
    pub series: Vec<Series>,
    /// Vertical marker lines at these x (e.g. gearmesh harmonics), drawn above the curves.
    pub vlines: Vec<f64>,
    /// Legend text of the vertical lines (empty: none).
    pub vline_label: String,
    /// Horizontal dashed lines (e.g. thresholds) with labels, each in its own colour.
    pub hlines: Vec<(f64, String)>,
    /// Logarithmic y axis (non-positive values are dropped, or put on `y_floor`).
    pub log_y: bool,
    /// Logarithmic x axis.
    pub log_x: bool,
    /// Categorical x axis: x = 0, 1, … are these names (a state per position).
    pub x_categories: Vec<String>,
    /// The lowest y shown: values below it are drawn on it as open markers and the floor is
    /// drawn as a dotted line with a legend entry, so they do not look like data.
    pub y_floor: Option<f64>,
    /// Fixed x range (otherwise from the data).
    pub x_range: Option<(f64, f64)>,
}

/// Renders into `path` by its extension through a temporary sibling, then renames; `$f` is
/// called with the drawing area of whichever backend the extension names.
macro_rules! render {
    ($path:expr, $size:expr, $f:ident ( $($arg:expr),* )) => {{
        let path: &Path = $path;
        if let Some(dir) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        }
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .unwrap_or("")
            .to_ascii_lowercase();
        if ext != "svg" && ext != "png" {
            return Err(anyhow!(
                "plot {}: unknown format {ext:?} (use .svg or .png)",
                path.display()
            ));
        }
        let tmp = gear_experiment::write::reserve_temp(path, &ext)?;
        let drawn = (|| -> anyhow::Result<()> {
            if ext == "svg" {
                let root = SVGBackend::new(&tmp, $size).into_drawing_area();
                $f(&root, $($arg),*)?;
                root.present().map_err(|e| anyhow!("writing {}: {e}", path.display()))?;
            } else {
                let root = BitMapBackend::new(&tmp, $size).into_drawing_area();
                $f(&root, $($arg),*)?;
                root.present().map_err(|e| anyhow!("writing {}: {e}", path.display()))?;
            }
            Ok(())
        })();
        if let Err(e) = drawn {
            let _ = std::fs::remove_file(&tmp);
            return Err(e);
        }
        if let Err(e) = std::fs::rename(&tmp, path) {
            let _ = std::fs::remove_file(&tmp);
            return Err(e).with_context(|| format!("renaming {} to {}", tmp.display(), path.display()));
        }
        Ok(())
    }};
}

/// Draws panels stacked vertically into `path` (`.svg` or `.png`), written atomically.
pub fn draw(
    path: &Path,
    panels: &[Panel],
    width: u32,
    height_per_panel: u32,
) -> anyhow::Result<()> {
    draw_grid(path, panels, 1, width, height_per_panel)
}

/// Draws panels on a grid of `cols` columns (row by row) into `path`, each `cell_w` × `cell_h`
/// px, written atomically.
pub fn draw_grid(
    path: &Path,
    panels: &[Panel],
    cols: usize,
    cell_w: u32,
    cell_h: u32,
) -> anyhow::Result<()> {
    register_font();
    if panels.is_empty() {
        return Err(anyhow!("nothing to plot for {}", path.display()));
    }
    if is_both(path) {
        for ext in ["png", "svg"] {
            draw_grid(&path.with_extension(ext), panels, cols, cell_w, cell_h)?;
        }
        return Ok(());
    }
    let cols = cols.max(1);
    let rows = panels.len().div_ceil(cols);
    let size = (cell_w * cols as u32, cell_h * rows as u32);
    render!(path, size, grid_on(panels, rows, cols))
}

fn grid_on<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    panels: &[Panel],
    rows: usize,
    cols: usize,
) -> anyhow::Result<()> {
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| anyhow!("{e}");
    root.fill(&WHITE).map_err(e)?;
    let areas = root.split_evenly((rows, cols));
    for (area, p) in areas.iter().zip(panels) {
        // A panel with neither title nor curves is a blank cell of the grid.
        if !(p.series.is_empty() && p.title.is_empty()) {
            draw_panel(area, p)?;
        }
    }
    Ok(())
}

/// A temporary sibling of `path` that keeps its extension (the PNG encoder picks the format
/// from it): `dir/.name.tmp.png`.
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

/// One legend entry: colour, kind, text.
enum Key {
    Line(RGBColor),
    Dashed(RGBColor),
    Dot(RGBColor, bool),
}

fn draw_panel<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, p: &Panel) -> anyhow::Result<()> {
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| anyhow!("{e}");
    // Legend entries, drawn in their own column right of the axes.
    let colour_of = |i: usize, s: &Series| s.color.unwrap_or(PALETTE[i % PALETTE.len()]);
    let mut keys: Vec<(Key, String)> = Vec::new();
    for (i, s) in p.series.iter().enumerate() {
        if !s.label.is_empty() {
            let c = colour_of(i, s);
            keys.push((
                if s.points {
                    Key::Dot(c, true)
                } else {
                    Key::Line(c)
                },
                s.label.clone(),
            ));
        }
    }
    for (j, (_, label)) in p.hlines.iter().enumerate() {
        if !label.is_empty() {
            keys.push((Key::Dashed(THRESHOLDS[j % THRESHOLDS.len()]), label.clone()));
        }
    }
    if !p.vlines.is_empty() && !p.vline_label.is_empty() {
        keys.push((Key::Dashed(MARK), p.vline_label.clone()));
    }
    let floor = p.y_floor.filter(|_| p.log_y);
    let below_floor = floor.is_some_and(|f| {
        p.series
            .iter()
            .any(|s| s.y.iter().any(|y| y.is_finite() && *y < f))
    });
    if let Some(f) = floor.filter(|_| below_floor) {
        keys.push((
            Key::Dashed(RGBColor(120, 120, 120)),
            format!("floor {}:", tick(f)),
        ));
        keys.push((
            Key::Dot(RGBColor(120, 120, 120), false),
            "values below it".into(),
        ));
    }
    let (w, _) = area.dim_in_pixel();
    let (plot, legend) = if keys.is_empty() {
        (area.clone(), None)
    } else {
        let (a, b) = area.split_horizontally(w.saturating_sub(LEGEND_W));
        (a, Some(b))
    };

    let (mut x0, mut x1) = finite_range(p.series.iter().flat_map(|s| s.x.iter().copied()), p.log_x);
    if !p.x_categories.is_empty() {
        x0 = -0.5;
        x1 = p.x_categories.len() as f64 - 0.5;
    }
    if let Some((a, b)) = p.x_range {
        (x0, x1) = (a, b);
    }
    let (mut y0, mut y1) = finite_range(
        p.series
            .iter()
            .flat_map(|s| s.y.iter().copied())
            .chain(p.hlines.iter().map(|h| h.0)),
        p.log_y,
    );
    if let Some(f) = floor {
        y0 = f / 2.0;
        y1 = y1.max(f * 10.0);
    }
    let cats = p.x_categories.clone();
    let x_fmt = move |v: &f64| -> String {
        if cats.is_empty() {
            return tick(*v);
        }
        let i = v.round();
        if (v - i).abs() < 1e-6 && i >= 0.0 && (i as usize) < cats.len() {
            cats[i as usize].clone()
        } else {
            String::new()
        }
    };
    let n_x_labels = if p.x_categories.is_empty() {
        10
    } else {
        p.x_categories.len() + 1
    };
    let mut b = ChartBuilder::on(&plot);
    b.caption(&p.title, ("sans-serif", 17))
        .margin(8)
        .margin_right(16)
        .x_label_area_size(44)
        .y_label_area_size(78);
    macro_rules! body {
        ($chart:expr) => {{
            let mut chart = $chart;
            chart
                .configure_mesh()
                .x_desc(p.x_label.as_str())
                .y_desc(p.y_label.as_str())
                .x_labels(n_x_labels)
                .x_label_formatter(&x_fmt)
                .y_label_formatter(&|v: &f64| tick(*v))
                .label_style(("sans-serif", 13))
                .axis_desc_style(("sans-serif", 14))
                .light_line_style(TRANSPARENT)
                .bold_line_style(RGBColor(215, 215, 215))
                .draw()
                .map_err(e)?;
            for (j, (v, _)) in p.hlines.iter().enumerate() {
                let style = THRESHOLDS[j % THRESHOLDS.len()].stroke_width(2);
                chart
                    .draw_series(DashedLineSeries::new([(x0, *v), (x1, *v)], 8, 5, style))
                    .map_err(e)?;
            }
            if let Some(f) = floor.filter(|_| below_floor) {
                chart
                    .draw_series(DashedLineSeries::new(
                        [(x0, f), (x1, f)],
                        2,
                        4,
                        RGBColor(120, 120, 120).stroke_width(1),
                    ))
                    .map_err(e)?;
            }
            for (i, s) in p.series.iter().enumerate() {
                let c = colour_of(i, s);
                let ok =
                    |x: &f64, y: &f64| x.is_finite() && y.is_finite() && (!p.log_x || *x > 0.0);
                if s.points {
                    let r = s.size;
                    let (above, under): (Vec<(f64, f64)>, Vec<(f64, f64)>) =
                        s.x.iter()
                            .zip(&s.y)
                            .filter(|(x, y)| ok(x, y))
                            .map(|(x, y)| (*x, *y))
                            .partition(|(_, y)| floor.map_or(!p.log_y || *y > 0.0, |f| *y >= f));
                    chart
                        .draw_series(above.into_iter().map(|xy| Circle::new(xy, r, c.filled())))
                        .map_err(e)?;
                    if let Some(f) = floor {
                        chart
                            .draw_series(
                                under
                                    .into_iter()
                                    .map(|(x, _)| Circle::new((x, f), r + 1, c.stroke_width(1))),
                            )
                            .map_err(e)?;
                    }
                } else {
                    let pts =
                        s.x.iter()
                            .zip(&s.y)
                            .filter(|(x, y)| ok(x, y) && (!p.log_y || **y > 0.0))
                            .map(|(x, y)| (*x, *y));
                    chart
                        .draw_series(LineSeries::new(pts, c.stroke_width(s.size)))
                        .map_err(e)?;
                }
            }
            // Marker lines last, so they stay visible above a dense spectrum.
            for &v in &p.vlines {
                chart
                    .draw_series(DashedLineSeries::new(
                        [(v, y0), (v, y1)],
                        5,
                        3,
                        MARK.mix(0.8).stroke_width(1),
                    ))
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
    if let Some(l) = legend {
        let font = ("sans-serif", 13).into_font().color(&BLACK);
        for (i, (k, text)) in keys.iter().enumerate() {
            let y = 40 + 19 * i as i32;
            match k {
                Key::Line(c) => l
                    .draw(&PathElement::new([(6, y), (28, y)], c.stroke_width(2)))
                    .map_err(e)?,
                Key::Dashed(c) => {
                    for x in [6, 16] {
                        l.draw(&PathElement::new([(x, y), (x + 7, y)], c.stroke_width(2)))
                            .map_err(e)?;
                    }
                }
                Key::Dot(c, filled) => {
                    let style = if *filled {
                        c.filled()
                    } else {
                        c.stroke_width(1)
                    };
                    l.draw(&Circle::new((17, y), 4, style)).map_err(e)?;
                }
            }
            l.draw(&Text::new(text.clone(), (34, y - 7), font.clone()))
                .map_err(e)?;
        }
    }
    Ok(())
}

/// A colour map (rows × columns of values, drawn as cells) into `path`, written atomically,
/// with a colour bar: for example the SA spectrum over health states (rows) and orders
/// (columns). Values are shown in log10 when `log10` is set; `bar_label` names the colour
/// bar's quantity. `row_labels` name the rows.
#[allow(clippy::too_many_arguments)]
pub fn heatmap(
    path: &Path,
    title: &str,
    x_label: &str,
    x_range: (f64, f64),
    rows: &[Vec<f64>],
    row_labels: &[String],
    log10: bool,
    bar_label: &str,
) -> anyhow::Result<()> {
    register_font();
    if is_both(path) {
        for ext in ["png", "svg"] {
            heatmap(
                &path.with_extension(ext),
                title,
                x_label,
                x_range,
                rows,
                row_labels,
                log10,
                bar_label,
            )?;
        }
        return Ok(());
    }
    let size = (1300, 140 + 30 * rows.len().max(1) as u32);
    render!(
        path,
        size,
        heat_on(title, x_label, x_range, rows, row_labels, log10, bar_label)
    )
}

#[allow(clippy::too_many_arguments)]
fn heat_on<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    x_label: &str,
    (xa, xb): (f64, f64),
    rows: &[Vec<f64>],
    row_labels: &[String],
    log10: bool,
    bar_label: &str,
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
    let (lo, hi) = if lo.is_finite() && hi > lo {
        (lo, hi)
    } else {
        (0.0, 1.0)
    };
    let span = hi - lo;
    let n_rows = rows.len().max(1);
    let labels = row_labels.to_vec();
    let (w, _) = root.dim_in_pixel();
    let (map_area, bar_area) = root.split_horizontally(w - 150);
    let mut chart = ChartBuilder::on(&map_area)
        .caption(title, ("sans-serif", 17))
        .margin(10)
        .x_label_area_size(44)
        .y_label_area_size(80)
        .build_cartesian_2d(xa..xb, (0..n_rows as i32 - 1).into_segmented())
        .map_err(e)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(x_label)
        .y_desc("health state")
        .x_label_formatter(&|v: &f64| tick(*v))
        .y_labels(n_rows)
        .y_label_formatter(&|y| match y {
            SegmentValue::CenterOf(i) => labels.get(*i as usize).cloned().unwrap_or_default(),
            _ => String::new(),
        })
        .label_style(("sans-serif", 13))
        .axis_desc_style(("sans-serif", 14))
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
    // The colour bar: the same map against the value it encodes.
    let mut bar = ChartBuilder::on(&bar_area)
        .margin_top(40)
        .margin_bottom(54)
        .margin_right(10)
        .y_label_area_size(0)
        .right_y_label_area_size(70)
        .build_cartesian_2d(0.0..1.0, lo..hi)
        .map_err(e)?;
    let bar_fmt = |v: &f64| {
        if log10 {
            tick(sig2(10f64.powf(*v)))
        } else {
            tick(sig2(*v))
        }
    };
    bar.configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_desc(bar_label)
        .y_label_formatter(&bar_fmt)
        .label_style(("sans-serif", 12))
        .axis_desc_style(("sans-serif", 13))
        .draw()
        .map_err(e)?;
    let steps = 100;
    bar.draw_series((0..steps).map(|i| {
        let a = lo + span * i as f64 / steps as f64;
        let b = lo + span * (i + 1) as f64 / steps as f64;
        Rectangle::new(
            [(0.0, a), (1.0, b)],
            ViridisRGB::get_color((i as f64 + 0.5) / steps as f64).filled(),
        )
    }))
    .map_err(e)?;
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
            y_floor: Some(1.5),
            ..Panel::default()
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
            "ratio",
        )
        .unwrap();
        assert!(std::fs::metadata(&h).unwrap().len() > 1000);
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn tick_labels_have_no_float_noise() {
        // Reference: the decimal values the labels must show.
        assert_eq!(tick(9.99999999e-5), "1e-4");
        assert_eq!(tick(0.01), "0.01");
        assert_eq!(tick(4.5), "4.5");
        assert_eq!(tick(450_000_000.0), "4.5e8");
        assert_eq!(tick(0.0), "0");
        assert_eq!(tick(-2.0), "-2");
        assert_eq!(formats("both").map(|f| f.len()).unwrap_or(0), 2);
        assert!(formats("jpg").is_err());
    }
}
