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
    register_font();
    let dir = stem.parent().unwrap_or(Path::new("."));
    let name = stem.file_name().and_then(|n| n.to_str()).context("figure name")?;
    // drawn under a fresh temporary name and renamed into place, so a symlink at the
    // destination is replaced, never written through
    let png = detumble::files::temp_path(dir, &format!("{name}.png"));
    let svg = detumble::files::temp_path(dir, &format!("{name}.svg"));
    let drawn = draw(BitMapBackend::new(&png, (900, 600)).into_drawing_area(), chart)
        .with_context(|| format!("drawing {}.png", stem.display()))
        .and_then(|_| {
            draw(SVGBackend::new(&svg, (900, 600)).into_drawing_area(), chart)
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
