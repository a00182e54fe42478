//! Levenberg–Marquardt nonlinear least squares, hand-written (≈ 100 lines):
//! the fits of paper Fig. 3 (range-finder curve) and Fig. 6 (motor time
//! constant) are 3–4 parameter problems, too small to justify a dependency.
//!
//! Minimises `S(p) = Σ r_i(p)²`. Each iteration solves the damped normal
//! equations with Marquardt's scaling
//!
//! ```text
//! (JᵀJ + λ diag(JᵀJ)) δ = −Jᵀ r,      p ← p + δ if S decreases (λ ← λ/10), else λ ← 10 λ
//! ```
//!
//! At the optimum the parameter covariance is `s² (JᵀJ)⁻¹` with
//! `s² = S / (n − p)`: the standard errors reported with every fit.

use nalgebra::{DMatrix, DVector};

/// Tuning of [`levenberg_marquardt`]; the defaults suit the fits of paper section II.
#[derive(Clone, Copy, Debug)]
pub struct LmOptions {
    /// Iteration cap: past it the fit returns [`LmError::NotConverged`], never hangs.
    pub max_iterations: usize,
    /// Initial damping λ (relative to diag(JᵀJ)).
    pub initial_lambda: f64,
    /// Converged when a step changes every parameter by less than this, relative to its size.
    pub step_tol: f64,
    /// Converged when an accepted step lowers the cost by less than this fraction.
    pub cost_tol: f64,
}

impl Default for LmOptions {
    fn default() -> Self {
        LmOptions {
            max_iterations: 500,
            initial_lambda: 1e-3,
            step_tol: 1e-12,
            cost_tol: 1e-15,
        }
    }
}

/// Largest damping before the iteration gives up (the cost cannot be lowered
/// along any direction: a converged point, or a flat / broken model).
const LAMBDA_MAX: f64 = 1e16;

/// A converged least-squares fit (paper Fig. 3 and Fig. 6 fits).
#[derive(Clone, Debug)]
pub struct LmFit {
    /// Parameters at the optimum.
    pub params: DVector<f64>,
    /// Residuals r(p) at the optimum.
    pub residuals: DVector<f64>,
    /// Parameter covariance `s² (JᵀJ)⁻¹`, `s² = Σ r² / (n − p)`.
    pub covariance: DMatrix<f64>,
    /// Iterations used.
    pub iterations: usize,
}

impl LmFit {
    /// Standard error of parameter `i`: sqrt of the covariance diagonal (paper Fig. 3 and Fig. 6 fits).
    pub fn std_error(&self, i: usize) -> f64 {
        self.covariance[(i, i)].max(0.0).sqrt()
    }

    /// Root-mean-square residual (paper Fig. 3 and Fig. 6 fits).
    pub fn rms(&self) -> f64 {
        (self.residuals.norm_squared() / self.residuals.len() as f64).sqrt()
    }
}

/// Why [`levenberg_marquardt`] failed (paper Fig. 3 and Fig. 6 fits).
#[derive(Clone, Debug, PartialEq)]
pub enum LmError {
    /// The residuals are not finite at the starting point.
    BadStart,
    /// The iteration cap was reached; the last accepted cost.
    NotConverged {
        /// iterations used
        iterations: usize,
        /// Σ r² at the last accepted point
        cost: f64,
    },
    /// JᵀJ is singular at the optimum: some parameter is not determined by the data.
    Singular,
    /// No more residuals than parameters.
    Underdetermined,
}

/// Minimise `Σ residual(p)²` from `p0`, with the analytic Jacobian
/// `jacobian(p)` (rows: residuals, columns: parameters).
///
/// A residual vector with a non-finite entry marks `p` as outside the model's
/// domain (for Fig. 3, `adc + b ≤ 0`): the step is refused and λ raised.
///
/// # Example
/// ```
/// use hoverlab_identify::lm::{levenberg_marquardt, LmOptions};
/// use nalgebra::{DMatrix, DVector};
/// // y = 2 exp(-0.5 x), fit (A, k)
/// let x: Vec<f64> = (0..20).map(|i| i as f64 * 0.3).collect();
/// let y: Vec<f64> = x.iter().map(|x| 2.0 * (-0.5 * x).exp()).collect();
/// let r = |p: &DVector<f64>| DVector::from_iterator(x.len(), x.iter().zip(&y).map(|(x, y)| p[0] * (-p[1] * x).exp() - y));
/// let j = |p: &DVector<f64>| DMatrix::from_fn(x.len(), 2, |i, c| {
///     let e = (-p[1] * x[i]).exp();
///     if c == 0 { e } else { -p[0] * x[i] * e }
/// });
/// let fit = levenberg_marquardt(r, j, DVector::from_vec(vec![1.0, 1.0]), &LmOptions::default()).unwrap();
/// assert!((fit.params[0] - 2.0).abs() < 1e-9 && (fit.params[1] - 0.5).abs() < 1e-9);
/// ```
pub fn levenberg_marquardt(
    residual: impl Fn(&DVector<f64>) -> DVector<f64>,
    jacobian: impl Fn(&DVector<f64>) -> DMatrix<f64>,
    p0: DVector<f64>,
    options: &LmOptions,
) -> Result<LmFit, LmError> {
    let n_params = p0.len();
    let mut p = p0;
    let mut r = residual(&p);
    if r.len() <= n_params {
        return Err(LmError::Underdetermined);
    }
    if r.iter().any(|x| !x.is_finite()) {
        return Err(LmError::BadStart);
    }
    let mut cost = r.norm_squared();
    let mut lambda = options.initial_lambda;
    let mut converged = false;
    let mut iterations = 0;
    while iterations < options.max_iterations {
        iterations += 1;
        let j = jacobian(&p);
        let jtj = j.transpose() * &j;
        let g = j.transpose() * &r;
        if g.amax() == 0.0 {
            converged = true;
            break;
        }
        let mut accepted = false;
        while lambda <= LAMBDA_MAX {
            let mut a = jtj.clone();
            for i in 0..n_params {
                // Marquardt scaling; a zero diagonal (parameter with no effect) gets a floor.
                a[(i, i)] += lambda * jtj[(i, i)].max(f64::MIN_POSITIVE.sqrt());
            }
            let Some(chol) = a.cholesky() else {
                lambda *= 10.0;
                continue;
            };
            let delta = chol.solve(&(-&g));
            let p_new = &p + &delta;
            let r_new = residual(&p_new);
            let cost_new = r_new.norm_squared();
            if cost_new.is_finite() && cost_new <= cost {
                let small_step = delta
                    .iter()
                    .zip(p.iter())
                    .all(|(d, x)| d.abs() <= options.step_tol * (x.abs() + options.step_tol));
                let small_gain = cost - cost_new <= options.cost_tol * cost;
                p = p_new;
                r = r_new;
                cost = cost_new;
                lambda = (lambda / 10.0).max(1e-12);
                accepted = true;
                converged = small_step || small_gain;
                break;
            }
            lambda *= 10.0;
        }
        if !accepted {
            // No direction lowers the cost: p is a minimum to machine precision.
            converged = true;
        }
        if converged {
            break;
        }
    }
    if !converged {
        return Err(LmError::NotConverged { iterations, cost });
    }
    let j = jacobian(&p);
    let jtj = j.transpose() * &j;
    let dof = (r.len() - n_params) as f64;
    let s2 = cost / dof;
    let inv = jtj.clone().cholesky().ok_or(LmError::Singular)?.inverse();
    if inv.iter().any(|x| !x.is_finite()) {
        return Err(LmError::Singular);
    }
    Ok(LmFit {
        params: p,
        residuals: r,
        covariance: inv * s2,
        iterations,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Rosenbrock as least squares: r = (10 (y − x²), 1 − x, 0) → (1, 1).
    #[test]
    fn finds_the_rosenbrock_minimum() {
        let r = |p: &DVector<f64>| DVector::from_vec(vec![10.0 * (p[1] - p[0] * p[0]), 1.0 - p[0], 0.0]);
        let j = |p: &DVector<f64>| DMatrix::from_row_slice(3, 2, &[-20.0 * p[0], 10.0, -1.0, 0.0, 0.0, 0.0]);
        let fit = levenberg_marquardt(r, j, DVector::from_vec(vec![-1.2, 1.0]), &LmOptions::default()).unwrap();
        assert!(
            (fit.params[0] - 1.0).abs() < 1e-8 && (fit.params[1] - 1.0).abs() < 1e-8,
            "{}",
            fit.params
        );
    }

    /// A straight line: the LM covariance equals the closed-form OLS covariance.
    #[test]
    fn covariance_matches_ordinary_least_squares() {
        let x: Vec<f64> = (0..10).map(|i| i as f64).collect();
        let y: Vec<f64> = x
            .iter()
            .enumerate()
            .map(|(i, x)| 1.0 + 2.0 * x + [0.3, -0.2][i % 2])
            .collect();
        let r = |p: &DVector<f64>| DVector::from_iterator(10, x.iter().zip(&y).map(|(x, y)| p[0] + p[1] * x - y));
        let j = |_: &DVector<f64>| DMatrix::from_fn(10, 2, |i, c| if c == 0 { 1.0 } else { x[i] });
        let fit = levenberg_marquardt(r, j, DVector::from_vec(vec![0.0, 0.0]), &LmOptions::default()).unwrap();
        let n = 10.0;
        let sx: f64 = x.iter().sum();
        let sxx: f64 = x.iter().map(|x| x * x).sum();
        let s2 = fit.residuals.norm_squared() / (n - 2.0);
        let var_slope = s2 * n / (n * sxx - sx * sx);
        assert!((fit.covariance[(1, 1)] - var_slope).abs() < 1e-12 * var_slope.max(1.0));
    }

    #[test]
    fn too_few_residuals_and_the_iteration_cap_are_errors() {
        let r = |p: &DVector<f64>| DVector::from_vec(vec![p[0] - 1.0]);
        let j = |_: &DVector<f64>| DMatrix::from_element(1, 1, 1.0);
        let e = levenberg_marquardt(r, j, DVector::from_vec(vec![0.0]), &LmOptions::default());
        assert_eq!(e.unwrap_err(), LmError::Underdetermined);
        let r = |p: &DVector<f64>| DVector::from_vec(vec![10.0 * (p[1] - p[0] * p[0]), 1.0 - p[0], 0.0]);
        let j = |p: &DVector<f64>| DMatrix::from_row_slice(3, 2, &[-20.0 * p[0], 10.0, -1.0, 0.0, 0.0, 0.0]);
        let options = LmOptions {
            max_iterations: 2,
            ..LmOptions::default()
        };
        let e = levenberg_marquardt(r, j, DVector::from_vec(vec![-1.2, 1.0]), &options);
        assert!(matches!(e, Err(LmError::NotConverged { iterations: 2, .. })), "{e:?}");
    }
}
