//! Figures as PNG and SVG with plotters and an embedded font (no system fonts needed).

use anyhow::{Context, Result};
use plotters::prelude::*;
use std::path::Path;

static FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

fn register_font() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        // the embedded DejaVu Sans serves every family name plotters asks for
        for family in ["sans-serif", "serif", "monospace"] {
            let _ = plotters::style::register_font(family, FontStyle::Normal, FONT);
        }
    });
}

/// How a series is drawn.
#[derive(Clone, Copy, Debug)]
pub enum Style {
    /// A polyline.
    Line,
    /// Dots.
    Points,
}

/// One named series of (x, y) points.
pub struct Series {
    /// Legend label.
    pub label: String,
    /// Points.
    pub points: Vec<(f64, f64)>,
    /// Drawing style.
    pub style: Style,
}

/// A 2-D chart: title, axis labels (with units) and series.
pub struct Chart {
    /// Title.
    pub title: String,
    /// X-axis label with unit.
    pub x_label: String,
    /// Y-axis label with unit.
    pub y_label: String,
    /// Series to draw.
    pub series: Vec<Series>,
    /// Use equal scales on both axes (for geometric projections).
    pub equal_aspect: bool,
}

const COLORS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
];

fn bounds(chart: &Chart) -> ((f64, f64), (f64, f64)) {
    let (mut x0, mut x1, mut y0, mut y1) = (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
    for s in &chart.series {
        for &(x, y) in &s.points {
            if x.is_finite() && y.is_finite() {
                x0 = x0.min(x);
                x1 = x1.max(x);
                y0 = y0.min(y);
                y1 = y1.max(y);
            }
        }
    }
    if !x0.is_finite() {
        return ((0.0, 1.0), (0.0, 1.0));
    }
    let pad = |a: f64, b: f64| {
        let d = if b > a { 0.05 * (b - a) } else { 0.5 * a.abs().max(1e-9) };
        (a - d, b + d)
    };
    let (mut xr, mut yr) = (pad(x0, x1), pad(y0, y1));
    if chart.equal_aspect {
        let (wx, wy) = (xr.1 - xr.0, (yr.1 - yr.0) * 4.0 / 3.0);
        if wx > wy {
            let c = 0.5 * (yr.0 + yr.1);
            let h = 0.5 * wx * 0.75;
            yr = (c - h, c + h);
        } else {
            let c = 0.5 * (xr.0 + xr.1);
            let h = 0.5 * wy;
            xr = (c - h, c + h);
        }
    }
    (xr, yr)
}

fn draw<DB: DrawingBackend>(root: DrawingArea<DB, plotters::coord::Shift>, chart: &Chart) -> Result<()>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).map_err(|e| anyhow::anyhow!("{e:?}"))?;
    let ((x0, x1), (y0, y1)) = bounds(chart);
    let mut c = ChartBuilder::on(&root)
        .caption(&chart.title, ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(|e| anyhow::anyhow!("{e:?}"))?;
    c.configure_mesh()
        .x_desc(&chart.x_label)
        .y_desc(&chart.y_label)
        .label_style(("sans-serif", 14))
        .draw()
        .map_err(|e| anyhow::anyhow!("{e:?}"))?;
    for (k, s) in chart.series.iter().enumerate() {
        let color = COLORS[k % COLORS.len()];
        let pts: Vec<(f64, f64)> = s.points.iter().copied().filter(|(x, y)| x.is_finite() && y.is_finite()).collect();
        let anno = match s.style {
            Style::Line => c.draw_series(LineSeries::new(pts, color.stroke_width(2))),
            Style::Points => c.draw_series(pts.into_iter().map(|p| Circle::new(p, 2, color.filled()))),
        }
        .map_err(|e| anyhow::anyhow!("{e:?}"))?;
        if !s.label.is_empty() {
            anno.label(s.label.clone())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2)));
        }
    }
    if chart.series.iter().any(|s| !s.label.is_empty()) {
        c.configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(("sans-serif", 14))
            .draw()
            .map_err(|e| anyhow::anyhow!("{e:?}"))?;
    }
    root.present().map_err(|e| anyhow::anyhow!("{e:?}"))?;
    Ok(())
}

/// Writes `stem.png` and `stem.svg` (900 x 600 px).
pub fn save(chart: &Chart, stem: &Path) -> Result<()> {
    save_both(stem, |root| draw(root, chart), |root| draw(root, chart))
}

/// Draws a figure with `png` and `svg` under fresh temporary names and renames them into place
/// as `stem.png` and `stem.svg`, so a symlink at the destination is replaced, never written
/// through; on error nothing is left behind.
fn save_both(
    stem: &Path,
    png_draw: impl FnOnce(DrawingArea<BitMapBackend, plotters::coord::Shift>) -> Result<()>,
    svg_draw: impl FnOnce(DrawingArea<SVGBackend, plotters::coord::Shift>) -> Result<()>,
) -> Result<()> {
    register_font();
    let dir = stem.parent().unwrap_or(Path::new("."));
    let name = stem.file_name().and_then(|n| n.to_str()).context("figure name")?;
    let png = detumble::files::temp_path(dir, &format!("{name}.png"));
    let svg = detumble::files::temp_path(dir, &format!("{name}.svg"));
    let drawn = png_draw(BitMapBackend::new(&png, (900, 600)).into_drawing_area())
        .with_context(|| format!("drawing {}.png", stem.display()))
        .and_then(|_| {
            svg_draw(SVGBackend::new(&svg, (900, 600)).into_drawing_area())
                .with_context(|| format!("drawing {}.svg", stem.display()))
        });
    if let Err(e) = drawn {
        let _ = std::fs::remove_file(&png);
        let _ = std::fs::remove_file(&svg);
        return Err(e);
    }
    detumble::files::rename_into_place(&png, dir, &format!("{name}.png"))?;
    detumble::files::rename_into_place(&svg, dir, &format!("{name}.svg"))?;
    Ok(())
}

/// A map: a value coloured over two coordinates (a sweep metric over two axes).
pub struct MapChart {
    /// Title.
    pub title: String,
    /// X-axis label with unit.
    pub x_label: String,
    /// Y-axis label with unit.
    pub y_label: String,
    /// What the colour shows, with unit.
    pub value_label: String,
    /// Points `(x, y, value)`; a NaN value is drawn grey.
    pub points: Vec<(f64, f64, f64)>,
    /// Draw a grid's cells (x and y on a grid) rather than dots (scattered samples).
    pub cells: bool,
}

/// Viridis, by linear interpolation of five of its colours, at `s` in [0, 1].
fn viridis(s: f64) -> RGBColor {
    const C: [(f64, f64, f64); 5] =
        [(68.0, 1.0, 84.0), (59.0, 82.0, 139.0), (33.0, 145.0, 140.0), (94.0, 201.0, 98.0), (253.0, 231.0, 37.0)];
    let x = s.clamp(0.0, 1.0) * 4.0;
    let k = (x.floor() as usize).min(3);
    let f = x - k as f64;
    let l = |a: f64, b: f64| (a + (b - a) * f).round() as u8;
    RGBColor(l(C[k].0, C[k + 1].0), l(C[k].1, C[k + 1].1), l(C[k].2, C[k + 1].2))
}

/// Sorted distinct finite values.
fn distinct(v: impl Iterator<Item = f64>) -> Vec<f64> {
    let mut v: Vec<f64> = v.filter(|x| x.is_finite()).collect();
    v.sort_by(f64::total_cmp);
    v.dedup();
    v
}

fn draw_map<DB: DrawingBackend>(root: DrawingArea<DB, plotters::coord::Shift>, chart: &MapChart) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let err = |e: &dyn std::fmt::Debug| anyhow::anyhow!("{e:?}");
    root.fill(&WHITE).map_err(|e| err(&e))?;
    let (main, bar) = root.split_horizontally(780);
    let xs = distinct(chart.points.iter().map(|p| p.0));
    let ys = distinct(chart.points.iter().map(|p| p.1));
    let vs = distinct(chart.points.iter().map(|p| p.2));
    let (v0, v1) = match (vs.first(), vs.last()) {
        (Some(&a), Some(&b)) if b > a => (a, b),
        (Some(&a), _) => (a - 0.5, a + 0.5),
        _ => (0.0, 1.0),
    };
    // half the spacing of a grid axis, for its cells
    let half = |v: &[f64]| if v.len() > 1 { 0.5 * (v[v.len() - 1] - v[0]) / (v.len() - 1) as f64 } else { 0.5 };
    let (hx, hy) = (half(&xs), half(&ys));
    let span = |v: &[f64], h: f64| match (v.first(), v.last()) {
        (Some(&a), Some(&b)) => (a - h, b + h),
        _ => (0.0, 1.0),
    };
    let (xr, yr) = (span(&xs, hx), span(&ys, hy));
    let mut c = ChartBuilder::on(&main)
        .caption(&chart.title, ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)
        .map_err(|e| err(&e))?;
    c.configure_mesh()
        .x_desc(&chart.x_label)
        .y_desc(&chart.y_label)
        .label_style(("sans-serif", 14))
        .disable_mesh()
        .draw()
        .map_err(|e| err(&e))?;
    let color = |v: f64| if v.is_finite() { viridis((v - v0) / (v1 - v0)) } else { RGBColor(200, 200, 200) };
    let pts: Vec<(f64, f64, f64)> =
        chart.points.iter().copied().filter(|p| p.0.is_finite() && p.1.is_finite()).collect();
    if chart.cells {
        c.draw_series(
            pts.iter().map(|&(x, y, v)| Rectangle::new([(x - hx, y - hy), (x + hx, y + hy)], color(v).filled())),
        )
        .map_err(|e| err(&e))?;
    } else {
        c.draw_series(pts.iter().map(|&(x, y, v)| Circle::new((x, y), 4, color(v).filled()))).map_err(|e| err(&e))?;
    }
    // colour bar
    let mut b = ChartBuilder::on(&bar)
        .margin_top(46)
        .margin_bottom(57)
        .margin_right(12)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..1.0, v0..v1)
        .map_err(|e| err(&e))?;
    b.configure_mesh()
        .disable_x_axis()
        .disable_mesh()
        .y_desc(&chart.value_label)
        .label_style(("sans-serif", 12))
        .draw()
        .map_err(|e| err(&e))?;
    let n = 64;
    b.draw_series((0..n).map(|k| {
        let (a, z) = (v0 + (v1 - v0) * k as f64 / n as f64, v0 + (v1 - v0) * (k + 1) as f64 / n as f64);
        Rectangle::new([(0.0, a), (1.0, z)], viridis((k as f64 + 0.5) / n as f64).filled())
    }))
    .map_err(|e| err(&e))?;
    root.present().map_err(|e| err(&e))?;
    Ok(())
}

/// Writes `stem.png` and `stem.svg` of a map (900 x 600 px).
pub fn save_map(chart: &MapChart, stem: &Path) -> Result<()> {
    save_both(stem, |root| draw_map(root, chart), |root| draw_map(root, chart))
}
