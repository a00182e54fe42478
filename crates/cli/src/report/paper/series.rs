//! Lines of the paper's figures from a run's recorded series (trial 0): a field of the truth,
//! an estimator's angle, an estimator's error (wrapped to ±180°).

use crate::report::plot::Line;
use hoverlab_sim::closed_loop::RunOutput;
use hoverlab_sim::series::Row;

/// One recorded field of trial 0 over time (typed: `Row`'s fields, no column names).
pub fn field(run: &RunOutput, f: impl Fn(&Row) -> f64) -> Vec<f64> {
    run.series.map(f)
}

/// A field as a line.
pub fn line<'a>(run: &RunOutput, label: &str, f: impl Fn(&Row) -> f64) -> Line<'a> {
    Line {
        label: label.to_string(),
        x: run.series.t_s().into(),
        y: field(run, f),
    }
}

/// A field, negated, as a line (height = −Z).
pub fn neg_line<'a>(run: &RunOutput, label: &str, f: impl Fn(&Row) -> f64) -> Line<'a> {
    line(run, label, move |r| -f(r))
}

/// One estimator's angle (deg; axis 0 roll, 1 pitch, 2 yaw); empty if it did not run.
pub fn estimate_line<'a>(run: &RunOutput, label: &str, filter: &str, axis: usize) -> Line<'a> {
    Line {
        label: label.to_string(),
        x: run.series.t_s().into(),
        y: run.series.estimate_deg(filter, axis).unwrap_or_default(),
    }
}

/// One estimator's error on one angle (deg), wrapped to ±180°.
pub fn error_line<'a>(run: &RunOutput, filter: &str, axis: usize) -> Line<'a> {
    let est = run.series.estimate_deg(filter, axis).unwrap_or_default();
    let tru = field(run, |r| r.euler_deg[axis]);
    let y = est
        .iter()
        .zip(tru)
        .map(|(e, t)| (e - t + 540.0).rem_euclid(360.0) - 180.0)
        .collect();
    Line {
        label: filter.to_string(),
        x: run.series.t_s().into(),
        y,
    }
}
