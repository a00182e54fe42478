//! The interactive figures of the HTML reports: a [`Chart`] is the data of one figure as the
//! page's script hands it to uPlot (zoom and pan on x, series toggled from the legend, values on
//! hover). Long series are decimated for display by min/max buckets, so every peak stays visible;
//! the CSVs beside the report keep the full resolution.

use super::plot::Plot;
use serde::Serialize;

/// Most points one x array of a chart keeps for display (the min/max buckets are sized so the
/// indices of every series together stay within it).
pub const DISPLAY_POINTS: usize = 2400;

/// How the series are drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Kind {
    /// lines (and point sets) over an increasing x: uPlot's aligned mode, values in the legend
    Lines,
    /// lines over an x that turns back (Nyquist, pole maps): uPlot's x-y mode, cursor read-out
    Xy,
    /// grouped bars over named categories (one group per category, one bar per series)
    Bars,
}

/// One series of a chart.
#[derive(Clone, Debug, Serialize)]
pub struct Series {
    /// legend label
    pub label: String,
    /// index into [`Chart::xs`]
    pub x: usize,
    /// y values; `None` where there is none (a NaN)
    pub y: Vec<Option<f64>>,
    /// drawn as markers, not joined
    pub points: bool,
    /// hidden at first (its legend entry shows it)
    pub hidden: bool,
}

/// The data of one interactive figure.
#[derive(Clone, Debug, Serialize)]
pub struct Chart {
    /// title above the plot
    pub title: String,
    /// x axis label with unit
    pub x_label: String,
    /// y axis label with unit
    pub y_label: String,
    /// how it is drawn
    pub kind: Kind,
    /// the distinct x arrays the series are over
    pub xs: Vec<Vec<f64>>,
    /// category names of a bar chart (x = 0, 1, …)
    pub categories: Vec<String>,
    /// the series
    pub series: Vec<Series>,
}

fn finite(v: f64) -> Option<f64> {
    v.is_finite().then_some(v)
}

/// Rounded to `digits` significant digits (what a screen shows; keeps the page small).
fn round_sig(v: f64, digits: usize) -> f64 {
    if v == 0.0 || !v.is_finite() {
        return v;
    }
    format!("{v:.*e}", digits.saturating_sub(1)).parse().unwrap_or(v)
}

/// The indices kept for display of a table of columns over one x: all of them when they fit in
/// `budget`, else the first and last and, per bucket of consecutive samples, the sample of each
/// column's minimum and maximum (so spikes survive decimation).
pub fn display_indices(n: usize, columns: &[&[f64]], budget: usize) -> Vec<usize> {
    if n <= budget {
        return (0..n).collect();
    }
    let per_bucket = 2 * columns.len().max(1);
    let buckets = (budget / per_bucket).max(1);
    let size = n.div_ceil(buckets);
    let mut keep = vec![0, n - 1];
    for start in (0..n).step_by(size) {
        let end = (start + size).min(n);
        keep.push(start);
        for c in columns {
            let (mut lo, mut hi) = (None::<usize>, None::<usize>);
            for i in start..end.min(c.len()) {
                let v = c[i];
                if !v.is_finite() {
                    continue;
                }
                if lo.is_none_or(|j| v < c[j]) {
                    lo = Some(i);
                }
                if hi.is_none_or(|j| v > c[j]) {
                    hi = Some(i);
                }
            }
            keep.extend(lo);
            keep.extend(hi);
        }
    }
    keep.sort_unstable();
    keep.dedup();
    keep
}

fn is_increasing(x: &[f64]) -> bool {
    x.windows(2)
        .all(|w| w[0].partial_cmp(&w[1]) != Some(std::cmp::Ordering::Greater))
}

impl Chart {
    /// The interactive version of an SVG plot: the same title, labels and lines (point sets as
    /// markers), each distinct x array decimated for display.
    pub fn from_plot(p: &Plot) -> Chart {
        // a point set's order means nothing: sorted by x it can share the aligned mode
        let sorted: Vec<super::plot::Line> = p
            .points
            .iter()
            .map(|l| {
                let mut xy: Vec<(f64, f64)> = l.x.iter().copied().zip(l.y.iter().copied()).collect();
                xy.sort_by(|a, b| a.0.total_cmp(&b.0));
                let (x, y): (Vec<f64>, Vec<f64>) = xy.into_iter().unzip();
                super::plot::Line {
                    label: l.label.clone(),
                    x: x.into(),
                    y,
                }
            })
            .collect();
        let all: Vec<(&super::plot::Line, bool)> = p
            .lines
            .iter()
            .map(|l| (l, false))
            .chain(sorted.iter().map(|l| (l, true)))
            .collect();
        let kind = if all.iter().all(|(l, _)| is_increasing(&l.x)) {
            Kind::Lines
        } else {
            Kind::Xy
        };
        // group the series by identical x arrays
        let mut groups: Vec<(&[f64], Vec<usize>)> = Vec::new();
        for (i, (l, _)) in all.iter().enumerate() {
            let x: &[f64] = &l.x;
            match groups.iter_mut().find(|(gx, _)| *gx == x) {
                Some((_, members)) => members.push(i),
                None => groups.push((x, vec![i])),
            }
        }
        let mut xs = Vec::new();
        let mut series: Vec<Option<Series>> = vec![None; all.len()];
        for (g, (x, members)) in groups.iter().enumerate() {
            let cols: Vec<&[f64]> = members.iter().map(|&i| all[i].0.y.as_slice()).collect();
            let keep = if kind == Kind::Lines {
                display_indices(x.len(), &cols, DISPLAY_POINTS)
            } else {
                // an x-y curve: even thinning (its order is its meaning)
                let step = x.len().div_ceil(DISPLAY_POINTS).max(1);
                (0..x.len()).step_by(step).collect()
            };
            xs.push(keep.iter().map(|&k| round_sig(x[k], 7)).collect());
            for &i in members {
                let (l, points) = all[i];
                series[i] = Some(Series {
                    label: l.label.clone(),
                    x: g,
                    y: keep
                        .iter()
                        .map(|&k| l.y.get(k).copied().and_then(finite).map(|v| round_sig(v, 5)))
                        .collect(),
                    points,
                    hidden: false,
                });
            }
        }
        Chart {
            title: p.title.clone(),
            x_label: p.x_label.clone(),
            y_label: p.y_label.clone(),
            kind,
            xs,
            categories: Vec::new(),
            series: series.into_iter().flatten().collect(),
        }
    }

    /// A grouped bar chart: one group per category, one bar per series (`values[s][c]`, `None`
    /// for a missing bar).
    pub fn bars(title: &str, y_label: &str, categories: Vec<String>, series: Vec<(String, Vec<Option<f64>>)>) -> Chart {
        let n = categories.len();
        Chart {
            title: title.to_string(),
            x_label: String::new(),
            y_label: y_label.to_string(),
            kind: Kind::Bars,
            xs: vec![(0..n).map(|i| i as f64).collect()],
            categories,
            series: series
                .into_iter()
                .map(|(label, y)| Series {
                    label,
                    x: 0,
                    y: y.into_iter()
                        .map(|v| v.and_then(finite).map(|v| round_sig(v, 4)))
                        .collect(),
                    points: false,
                    hidden: false,
                })
                .collect(),
        }
    }

    /// Hide, at first, the series whose label `hide` picks (the legend shows them again).
    pub fn hide_where(mut self, hide: impl Fn(&str) -> bool) -> Chart {
        for s in &mut self.series {
            s.hidden = hide(&s.label);
        }
        self
    }

    /// The chart as the JSON the page's script reads (`<` escaped so it cannot end the script).
    pub fn to_json(&self) -> String {
        serde_json::to_string(self)
            .unwrap_or_else(|_| "{}".into())
            .replace('<', "\\u003c")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decimation_keeps_every_spike_and_the_ends() {
        let n = 100_000;
        let mut y: Vec<f64> = (0..n).map(|i| (i as f64 * 1e-3).sin()).collect();
        y[31_337] = 50.0;
        y[77_777] = -50.0;
        let keep = display_indices(n, &[&y], 2000);
        assert!(keep.len() <= 2000 + 2 * 2000 / 2, "{}", keep.len());
        assert!(keep.contains(&31_337) && keep.contains(&77_777));
        assert_eq!((keep[0], *keep.last().unwrap()), (0, n - 1));
        assert!(keep.windows(2).all(|w| w[0] < w[1]));
    }

    #[test]
    fn short_series_are_kept_whole_and_nan_becomes_null() {
        let x: Vec<f64> = (0..10).map(f64::from).collect();
        let mut y: Vec<f64> = x.clone();
        y[3] = f64::NAN;
        let p = Plot {
            title: "t".into(),
            x_label: "x".into(),
            y_label: "y".into(),
            lines: vec![super::super::plot::Line {
                label: "a".into(),
                x: x.clone().into(),
                y,
            }],
            points: Vec::new(),
        };
        let c = Chart::from_plot(&p);
        assert_eq!(c.kind, Kind::Lines);
        assert_eq!(c.xs[0], x);
        assert_eq!(c.series[0].y[3], None);
        assert!(c.to_json().contains("null"));
    }

    #[test]
    fn a_curve_that_turns_back_is_an_xy_chart() {
        let p = Plot {
            title: "nyquist".into(),
            x_label: "Re".into(),
            y_label: "Im".into(),
            lines: vec![super::super::plot::Line {
                label: "L".into(),
                x: vec![0.0, 1.0, 0.5].into(),
                y: vec![0.0, 1.0, 2.0],
            }],
            points: Vec::new(),
        };
        assert_eq!(Chart::from_plot(&p).kind, Kind::Xy);
    }
}
