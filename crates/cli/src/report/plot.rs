//! SVG line plots (plotters, SVG backend: no system fonts or libraries needed).

use anyhow::{Result, anyhow};
use plotters::prelude::*;

/// One line of a plot.
pub struct Line<'a> {
    /// legend label
    pub label: String,
    /// x values
    pub x: std::borrow::Cow<'a, [f64]>,
    /// y values (NaN breaks are skipped)
    pub y: Vec<f64>,
}

/// A plot: title, axis labels with units, lines.
pub struct Plot<'a> {
    /// title above the plot
    pub title: String,
    /// x axis label with unit
    pub x_label: String,
    /// y axis label with unit
    pub y_label: String,
    /// the lines
    pub lines: Vec<Line<'a>>,
    /// point sets drawn as markers (pole maps, crossover marks)
    pub points: Vec<Line<'a>>,
}

const PALETTE: [RGBColor; 10] = [
    RGBColor(0, 0, 0),
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(23, 190, 207),
];

fn range_of<'a>(it: impl Iterator<Item = &'a f64>) -> Option<(f64, f64)> {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in it.filter(|v| v.is_finite()) {
        lo = lo.min(*v);
        hi = hi.max(*v);
    }
    if lo > hi {
        return None;
    }
    if hi - lo < 1e-9 {
        return Some((lo - 1.0, hi + 1.0));
    }
    let pad = 0.05 * (hi - lo);
    Some((lo - pad, hi + pad))
}

/// The (x, y) pairs of a line where both are finite.
fn finite_points(l: &Line) -> Vec<(f64, f64)> {
    finite_runs(l).concat()
}

/// The runs of consecutive finite (x, y) pairs of a line: a NaN ends a run.
fn finite_runs(l: &Line) -> Vec<Vec<(f64, f64)>> {
    let mut runs = vec![Vec::new()];
    for (x, y) in l.x.iter().copied().zip(l.y.iter().copied()) {
        if x.is_finite() && y.is_finite() {
            runs.last_mut().expect("never empty").push((x, y));
        } else if runs.last().is_some_and(|r| !r.is_empty()) {
            runs.push(Vec::new());
        }
    }
    runs.retain(|r| !r.is_empty());
    runs
}

/// Render the plot as an SVG document (900 × 420 px).
pub fn render_svg(p: &Plot) -> Result<String> {
    let mut out = String::new();
    {
        let root = SVGBackend::with_string(&mut out, (900, 420)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| anyhow!("plot {}: {e}", p.title))?;
        let all = || p.lines.iter().chain(p.points.iter());
        let (x0, x1) = range_of(all().flat_map(|l| l.x.iter())).unwrap_or((0.0, 1.0));
        let (y0, y1) = range_of(all().flat_map(|l| l.y.iter())).unwrap_or((-1.0, 1.0));
        let mut chart = ChartBuilder::on(&root)
            .caption(&p.title, ("sans-serif", 18))
            .margin(10)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(|e| anyhow!("plot {}: {e}", p.title))?;
        chart
            .configure_mesh()
            .x_desc(p.x_label.as_str())
            .y_desc(p.y_label.as_str())
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(|e| anyhow!("plot {}: {e}", p.title))?;
        for (i, l) in p.lines.iter().enumerate() {
            let color = PALETTE[i % PALETTE.len()];
            // a non-finite value breaks the line: one series per finite run, labelled once
            let mut first = true;
            for run in finite_runs(l) {
                let series = chart
                    .draw_series(LineSeries::new(run, color.stroke_width(1)))
                    .map_err(|e| anyhow!("plot {}: {e}", p.title))?;
                if first {
                    series
                        .label(l.label.as_str())
                        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], color.stroke_width(2)));
                    first = false;
                }
            }
        }
        for (i, l) in p.points.iter().enumerate() {
            let color = PALETTE[(i + 1) % PALETTE.len()];
            let pts = finite_points(l);
            chart
                .draw_series(pts.into_iter().map(move |xy| Cross::new(xy, 4, color.stroke_width(2))))
                .map_err(|e| anyhow!("plot {}: {e}", p.title))?
                .label(l.label.as_str())
                .legend(move |(x, y)| Cross::new((x + 9, y), 4, color.stroke_width(2)));
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .position(SeriesLabelPosition::UpperRight)
            .draw()
            .map_err(|e| anyhow!("plot {}: {e}", p.title))?;
        root.present().map_err(|e| anyhow!("plot {}: {e}", p.title))?;
    }
    Ok(out)
}
