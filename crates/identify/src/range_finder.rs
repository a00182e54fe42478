//! The IR range finder's curve, paper Fig. 3: the prototype is set at known
//! distances from the floor and the ADC count read, then
//!
//! ```text
//! z_cm = a / (adc + b) + c          (paper: a = 14882, b = 91.8, c = −6.7)
//! ```
//!
//! is fitted by nonlinear least squares on the distance residuals
//! (Levenberg–Marquardt, [`crate::lm`]), started from a variable-projection
//! scan: for a fixed `b` the model is linear in `(a, c)`, so a grid over `b`
//! with a 2×2 linear solve each gives a start inside the basin of the optimum.

use crate::error::{IdentifyError, Result, check_columns};
use crate::fragment::toml_float;
use crate::lm::{LmError, LmOptions, levenberg_marquardt};
use crate::table::Table;
use hoverlab_model::Vehicle;
use nalgebra::{DMatrix, DVector};
use serde::Serialize;

/// Fewest points for three parameters and one residual degree of freedom (paper Fig. 3).
pub const MIN_POINTS: usize = 4;
/// Fewest distinct distances that can pin down a three-parameter curve (paper Fig. 3).
pub const MIN_DISTINCT: usize = 3;
/// Kendall's τ between distance and ADC above which the data is refused as
/// non-monotonic: a Fig. 3 curve has τ = −1; noise at long range may swap a few
/// neighbouring counts, but not a fifth of all pairs.
pub const MAX_KENDALL_TAU: f64 = -0.6;
/// Points per decade of the variable-projection scan over `b`.
const SCAN_PER_DECADE: usize = 40;

/// Range-finder calibration points (distance set on the bench, ADC read), paper Fig. 3.
#[derive(Clone, Debug, Default)]
pub struct RangeFinderData {
    /// Distance from the sensor to the floor (cm).
    pub distance_cm: Vec<f64>,
    /// ADC count read at that distance.
    pub adc: Vec<f64>,
    /// File line of each point (for messages).
    pub lines: Vec<usize>,
}

impl RangeFinderData {
    /// The columns read from a CSV file (paper Fig. 3).
    pub const COLUMNS: &'static str = "distance_cm,adc";

    /// Read `distance_cm,adc` (by name) from CSV text (paper Fig. 3).
    pub fn from_csv(text: &str) -> Result<Self> {
        let table = Table::parse(text, Self::COLUMNS)?;
        let [distance_cm, adc] = table.columns(["distance_cm", "adc"])?;
        Ok(RangeFinderData {
            distance_cm,
            adc,
            lines: table.lines(),
        })
    }

    /// Points `(distance_cm, adc)` not from a file (line numbers as if under a header) (paper Fig. 3).
    pub fn from_points(points: &[(f64, f64)]) -> Self {
        RangeFinderData {
            distance_cm: points.iter().map(|p| p.0).collect(),
            adc: points.iter().map(|p| p.1).collect(),
            lines: (2..points.len() + 2).collect(),
        }
    }

    /// Number of points (paper Fig. 3).
    pub fn len(&self) -> usize {
        self.adc.len()
    }

    /// True when there is no point (paper Fig. 3).
    pub fn is_empty(&self) -> bool {
        self.adc.is_empty()
    }

    /// The points as CSV with the header `distance_cm,adc` (paper Fig. 3).
    pub fn to_csv(&self) -> String {
        let mut s = format!("{}\n", Self::COLUMNS);
        for (z, a) in self.distance_cm.iter().zip(&self.adc) {
            s.push_str(&format!("{z},{a}\n"));
        }
        s
    }
}

/// The fitted Fig. 3 curve `z_cm = a / (adc + b) + c`, with standard errors.
#[derive(Clone, Debug, Serialize)]
pub struct RangeFinderFit {
    /// Curve constant a (cm·count). Paper Fig. 3: 14882.
    pub a: f64,
    /// Curve constant b (counts). Paper Fig. 3: 91.8.
    pub b: f64,
    /// Curve constant c (cm). Paper Fig. 3: −6.7.
    pub c: f64,
    /// Standard error of a (cm·count), from the Jacobian at the optimum.
    pub a_std: f64,
    /// Standard error of b (counts).
    pub b_std: f64,
    /// Standard error of c (cm).
    pub c_std: f64,
    /// Correlation coefficients of the estimates, (a,b), (a,c), (b,c): the
    /// three constants trade off strongly along the curve.
    pub correlation_ab_ac_bc: [f64; 3],
    /// Root-mean-square distance residual (cm).
    pub rms_residual_cm: f64,
    /// Largest absolute distance residual (cm).
    pub max_abs_residual_cm: f64,
    /// Residual of each point, fitted minus measured distance (cm), in input order.
    pub residuals_cm: Vec<f64>,
    /// Points used.
    pub n_points: usize,
    /// Levenberg–Marquardt iterations.
    pub iterations: usize,
}

impl RangeFinderFit {
    /// Distance (cm) the fitted curve gives for an ADC count (paper Fig. 3).
    pub fn distance_cm(&self, adc: f64) -> f64 {
        self.a / (adc + self.b) + self.c
    }

    /// The `[range_finder]` fragment of the vehicle file (fields of Fig. 3).
    pub fn toml_fragment(&self) -> String {
        format!(
            "# range finder, paper Fig. 3: z_cm = a / (adc + b) + c, rms residual {} cm over {} points\n\
             [range_finder]\na_cm = {}\nb_counts = {}\nc_cm = {}\n",
            toml_float(self.rms_residual_cm),
            self.n_points,
            toml_float(self.a),
            toml_float(self.b),
            toml_float(self.c)
        )
    }

    /// Write the fitted constants into a vehicle (paper Fig. 3).
    pub fn apply(&self, vehicle: &mut Vehicle) {
        vehicle.range_finder.a_cm = self.a;
        vehicle.range_finder.b_counts = self.b;
        vehicle.range_finder.c_cm = self.c;
    }
}

/// Fit the paper's Fig. 3 curve `z = a / (adc + b) + c` to calibration points.
///
/// Refuses, with a message naming the problem: fewer than [`MIN_POINTS`]
/// points, fewer than [`MIN_DISTINCT`] distinct distances or ADC counts
/// (constant data), a negative count, and data whose ADC does not fall as the
/// distance grows (Kendall τ above [`MAX_KENDALL_TAU`]).
///
/// # Example
/// ```
/// use hoverlab_identify::range_finder::{RangeFinderData, fit_range_finder};
/// // exact points of the paper's curve
/// let pts: Vec<(f64, f64)> = [50.0, 100.0, 200.0, 400.0, 800.0]
///     .iter().map(|&adc| (14882.0 / (adc + 91.8) - 6.7, adc)).collect();
/// let fit = fit_range_finder(&RangeFinderData::from_points(&pts)).unwrap();
/// assert!((fit.a - 14882.0).abs() < 1e-3 && (fit.b - 91.8).abs() < 1e-5 && (fit.c + 6.7).abs() < 1e-6);
/// ```
pub fn fit_range_finder(data: &RangeFinderData) -> Result<RangeFinderFit> {
    check(data)?;
    let z = &data.distance_cm;
    let adc = &data.adc;
    let n = data.len();
    let (a0, b0, c0) = scan_start(z, adc);
    let residual = |p: &DVector<f64>| {
        DVector::from_iterator(
            n,
            adc.iter().zip(z).map(|(x, z)| {
                let d = x + p[1];
                if d <= 0.0 { f64::NAN } else { p[0] / d + p[2] - z }
            }),
        )
    };
    let jacobian = |p: &DVector<f64>| {
        DMatrix::from_fn(n, 3, |i, k| {
            let d = adc[i] + p[1];
            match k {
                0 => 1.0 / d,
                1 => -p[0] / (d * d),
                _ => 1.0,
            }
        })
    };
    let fit = levenberg_marquardt(
        residual,
        jacobian,
        DVector::from_vec(vec![a0, b0, c0]),
        &LmOptions::default(),
    )
    .map_err(|e| lm_error("range-finder fit of z = a / (adc + b) + c", e))?;
    let cov = &fit.covariance;
    let corr = |i: usize, j: usize| cov[(i, j)] / (cov[(i, i)] * cov[(j, j)]).sqrt();
    Ok(RangeFinderFit {
        a: fit.params[0],
        b: fit.params[1],
        c: fit.params[2],
        a_std: fit.std_error(0),
        b_std: fit.std_error(1),
        c_std: fit.std_error(2),
        correlation_ab_ac_bc: [corr(0, 1), corr(0, 2), corr(1, 2)],
        rms_residual_cm: fit.rms(),
        max_abs_residual_cm: fit.residuals.amax(),
        residuals_cm: fit.residuals.iter().copied().collect(),
        n_points: n,
        iterations: fit.iterations,
    })
}

/// Turn an LM failure into a message about the data.
pub(crate) fn lm_error(what: &str, e: LmError) -> IdentifyError {
    match e {
        LmError::NotConverged { iterations, cost } => IdentifyError::NotConverged {
            what: what.to_string(),
            iterations,
            cost,
        },
        LmError::Singular => IdentifyError::BadData(format!(
            "{what}: the data does not determine every parameter (singular Jacobian); measure over a wider range"
        )),
        LmError::BadStart => IdentifyError::BadData(format!("{what}: the model is not defined at the starting point")),
        LmError::Underdetermined => IdentifyError::BadData(format!("{what}: no more points than parameters")),
    }
}

fn check(data: &RangeFinderData) -> Result<()> {
    check_columns(&[("distance_cm", &data.distance_cm), ("adc", &data.adc)], &data.lines)?;
    let n = data.len();
    if n < MIN_POINTS {
        return Err(IdentifyError::TooFewPoints {
            what: "range-finder fit of z = a / (adc + b) + c (paper Fig. 3)".into(),
            need: MIN_POINTS,
            got: n,
        });
    }
    for ((z, x), line) in data.distance_cm.iter().zip(&data.adc).zip(&data.lines) {
        if *x < 0.0 {
            return Err(IdentifyError::BadData(format!(
                "line {line}: ADC count {x} is negative; counts start at 0"
            )));
        }
        if *z <= 0.0 {
            return Err(IdentifyError::BadData(format!(
                "line {line}: distance {z} cm is not positive"
            )));
        }
    }
    let distinct = |v: &[f64]| {
        let mut s = v.to_vec();
        s.sort_by(f64::total_cmp);
        s.dedup();
        s.len()
    };
    let (nd, na) = (distinct(&data.distance_cm), distinct(&data.adc));
    if nd < MIN_DISTINCT || na < MIN_DISTINCT {
        let (col, k) = if nd < MIN_DISTINCT {
            ("distance_cm", nd)
        } else {
            ("adc", na)
        };
        return Err(IdentifyError::BadData(format!(
            "column `{col}` has only {k} distinct value(s): the curve z = a / (adc + b) + c needs at least \
             {MIN_DISTINCT} different distances with different readings"
        )));
    }
    // Kendall's τ between distance and ADC over pairs of distinct distances.
    let (mut concordant, mut discordant) = (0usize, 0usize);
    let mut worst: Option<(usize, usize, f64)> = None;
    for i in 0..n {
        for j in 0..n {
            let dz = data.distance_cm[j] - data.distance_cm[i];
            if dz <= 0.0 {
                continue;
            }
            let da = data.adc[j] - data.adc[i];
            if da > 0.0 {
                discordant += 1;
                if worst.is_none_or(|w| da > w.2) {
                    worst = Some((i, j, da));
                }
            } else if da < 0.0 {
                concordant += 1;
            }
        }
    }
    let pairs = concordant + discordant;
    let tau = if pairs == 0 {
        0.0
    } else {
        (discordant as f64 - concordant as f64) / pairs as f64
    };
    if tau > MAX_KENDALL_TAU {
        let example = worst
            .map(|(i, j, _)| {
                format!(
                    "; e.g. line {} ({} cm, {} counts) and line {} ({} cm, {} counts)",
                    data.lines[i], data.distance_cm[i], data.adc[i], data.lines[j], data.distance_cm[j], data.adc[j]
                )
            })
            .unwrap_or_default();
        return Err(IdentifyError::BadData(format!(
            "the ADC count does not fall as the distance grows (Kendall tau = {tau:.2}; the monotonic Fig. 3 curve \
             has -1){example}. Check the columns distance_cm and adc"
        )));
    }
    Ok(())
}

/// Variable projection: for `b` on a log grid above `−min(adc)`, solve the
/// linear least squares in `(a, c)`; keep the best.
fn scan_start(z: &[f64], adc: &[f64]) -> (f64, f64, f64) {
    let min_adc = adc.iter().copied().fold(f64::INFINITY, f64::min);
    let max_adc = adc.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let scale = max_adc - min_adc + 1.0;
    let mut best = (f64::INFINITY, 1.0, 1.0, 0.0);
    // offsets from 1e-3 to 1e3 of the ADC span
    for k in 0..=(6 * SCAN_PER_DECADE) {
        let b = -min_adc + scale * 10f64.powf(-3.0 + k as f64 / SCAN_PER_DECADE as f64);
        let u: Vec<f64> = adc.iter().map(|x| 1.0 / (x + b)).collect();
        let n = u.len() as f64;
        let (su, sz) = (u.iter().sum::<f64>(), z.iter().sum::<f64>());
        let suu: f64 = u.iter().map(|u| u * u).sum();
        let suz: f64 = u.iter().zip(z).map(|(u, z)| u * z).sum();
        let det = n * suu - su * su;
        if det.abs() <= f64::EPSILON * n * suu {
            continue;
        }
        let a = (n * suz - su * sz) / det;
        let c = (sz - a * su) / n;
        let ssr: f64 = u.iter().zip(z).map(|(u, z)| (a * u + c - z).powi(2)).sum();
        if ssr < best.0 {
            best = (ssr, a, b, c);
        }
    }
    (best.1, best.2, best.3)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn paper(adc: f64) -> f64 {
        14882.0 / (adc + 91.8) - 6.7
    }

    #[test]
    fn exact_points_give_back_the_curve_with_zero_residual() {
        let pts: Vec<(f64, f64)> = (0..12).map(|k| 40.0 + 70.0 * k as f64).map(|a| (paper(a), a)).collect();
        let fit = fit_range_finder(&RangeFinderData::from_points(&pts)).unwrap();
        assert!((fit.a / 14882.0 - 1.0).abs() < 1e-9, "{fit:?}");
        assert!(fit.rms_residual_cm < 1e-9);
    }

    #[test]
    fn refuses_too_few_constant_and_increasing_data() {
        let e = fit_range_finder(&RangeFinderData::from_points(&[
            (10.0, 900.0),
            (20.0, 500.0),
            (30.0, 400.0),
        ]));
        assert!(
            matches!(e, Err(IdentifyError::TooFewPoints { got: 3, need: 4, .. })),
            "{e:?}"
        );
        let e = fit_range_finder(&RangeFinderData::from_points(&[(20.0, 500.0); 6])).unwrap_err();
        assert!(e.to_string().contains("distinct"), "{e}");
        let pts: Vec<(f64, f64)> = (1..8).map(|k| (10.0 * k as f64, 100.0 * k as f64)).collect();
        let e = fit_range_finder(&RangeFinderData::from_points(&pts))
            .unwrap_err()
            .to_string();
        assert!(e.contains("does not fall") && e.contains("line 2"), "{e}");
        let e = fit_range_finder(&RangeFinderData::from_points(&[
            (10.0, 900.0),
            (20.0, 500.0),
            (30.0, -4.0),
            (40.0, 1.0),
        ]))
        .unwrap_err()
        .to_string();
        assert!(e.contains("line 4") && e.contains("negative"), "{e}");
    }
}
