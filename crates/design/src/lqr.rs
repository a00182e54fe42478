//! Linear-quadratic regulators, continuous ([`lqr`]) and discrete ([`dlqr`]).
//!
//! ```text
//! continuous:  min ∫ xᵀQx + uᵀRu dt,   u = −K x,  K = R⁻¹ Bᵀ P,                 P from the CARE
//! discrete:    min Σ xᵀQx + uᵀRu,      u = −K x,  K = (R + Bdᵀ P Bd)⁻¹ Bdᵀ P Ad,  P from the DARE
//! ```
//! (scipy / python-control conventions; the fixtures use them.)

use crate::checks::{self, Time};
use crate::error::{DesignError, Result};
use crate::riccati::{self, RiccatiOptions};
use nalgebra::{Complex, DMatrix};

/// A designed regulator.
#[derive(Clone, Debug, PartialEq)]
pub struct LqrSolution {
    /// The gain, `m x n`: `u = −K x`.
    pub k: DMatrix<f64>,
    /// The Riccati solution, `n x n`, symmetric positive semidefinite.
    pub p: DMatrix<f64>,
    /// Eigenvalues of `A − B K` (continuous) or `Ad − Bd K` (discrete), sorted by (re, im).
    pub closed_loop_eigenvalues: Vec<Complex<f64>>,
    /// Frobenius norm of the Riccati residual at `p` (formulas in [`crate::riccati`]).
    pub riccati_residual: f64,
    /// Doubling iterations the solver used.
    pub iterations: usize,
}

fn closed_loop(a: &DMatrix<f64>, b: &DMatrix<f64>, k: &DMatrix<f64>, time: Time) -> Result<Vec<Complex<f64>>> {
    let eig = checks::eigenvalues(&(a - b * k))?;
    let bad = eig.iter().find(|l| match time {
        Time::Continuous => l.re >= 0.0,
        Time::Discrete => l.norm() >= 1.0,
    });
    if let Some(l) = bad {
        return Err(DesignError::NotStabilizing {
            detail: format!("eigenvalue {} {:+}i", l.re, l.im),
        });
    }
    Ok(eig)
}

/// Continuous LQR: `K = R⁻¹ Bᵀ P`, `P` the stabilizing CARE solution, for `u = −K x`.
///
/// # Errors
/// Every input error of [`riccati::care`], and [`DesignError::NotStabilizing`]
/// if the closed loop is not stable (never for a valid problem).
///
/// # Example
/// ```
/// use nalgebra::dmatrix;
/// // x' = u, q = 4, r = 1: P = 2, K = 2, closed loop −2.
/// let s = hoverlab_design::lqr(&dmatrix![0.0], &dmatrix![1.0], &dmatrix![4.0], &dmatrix![1.0]).unwrap();
/// assert!((s.k[(0, 0)] - 2.0).abs() < 1e-12 && (s.closed_loop_eigenvalues[0].re + 2.0).abs() < 1e-12);
/// ```
pub fn lqr(a: &DMatrix<f64>, b: &DMatrix<f64>, q: &DMatrix<f64>, r: &DMatrix<f64>) -> Result<LqrSolution> {
    lqr_with(a, b, q, r, &RiccatiOptions::default())
}

/// [`lqr`] with explicit solver options.
pub fn lqr_with(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    opts: &RiccatiOptions,
) -> Result<LqrSolution> {
    let sol = riccati::care(a, b, q, r, opts)?;
    let k = r
        .clone()
        .cholesky()
        .ok_or(DesignError::NotPositiveDefinite {
            matrix: "R",
            min_eigenvalue: f64::NAN,
        })?
        .solve(&(b.transpose() * &sol.x));
    let closed_loop_eigenvalues = closed_loop(a, b, &k, Time::Continuous)?;
    Ok(LqrSolution {
        k,
        p: sol.x,
        closed_loop_eigenvalues,
        riccati_residual: sol.residual,
        iterations: sol.iterations,
    })
}

/// Discrete LQR: `K = (R + Bdᵀ P Bd)⁻¹ Bdᵀ P Ad`, `P` the stabilizing DARE solution, for `u = −K x`.
///
/// # Errors
/// Every input error of [`riccati::dare`], and [`DesignError::NotStabilizing`].
///
/// # Example
/// ```
/// use nalgebra::dmatrix;
/// // x+ = x + u, q = 1, r = 1: P = (1 + √5)/2, K = P/(1 + P).
/// let s = hoverlab_design::dlqr(&dmatrix![1.0], &dmatrix![1.0], &dmatrix![1.0], &dmatrix![1.0]).unwrap();
/// let p = (1.0 + 5f64.sqrt()) / 2.0;
/// assert!((s.p[(0, 0)] - p).abs() < 1e-12 && (s.k[(0, 0)] - p / (1.0 + p)).abs() < 1e-12);
/// ```
pub fn dlqr(ad: &DMatrix<f64>, bd: &DMatrix<f64>, q: &DMatrix<f64>, r: &DMatrix<f64>) -> Result<LqrSolution> {
    dlqr_with(ad, bd, q, r, &RiccatiOptions::default())
}

/// [`dlqr`] with explicit solver options.
pub fn dlqr_with(
    ad: &DMatrix<f64>,
    bd: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    opts: &RiccatiOptions,
) -> Result<LqrSolution> {
    let sol = riccati::dare(ad, bd, q, r, opts)?;
    let s = r + bd.transpose() * &sol.x * bd;
    let k = s
        .cholesky()
        .ok_or(DesignError::Singular { what: "R + Bdᵀ P Bd" })?
        .solve(&(bd.transpose() * &sol.x * ad));
    let closed_loop_eigenvalues = closed_loop(ad, bd, &k, Time::Discrete)?;
    Ok(LqrSolution {
        k,
        p: sol.x,
        closed_loop_eigenvalues,
        riccati_residual: sol.residual,
        iterations: sol.iterations,
    })
}

/// The eigenvalues of the loop closed by a **continuous** gain `K` applied through a
/// zero-order hold at `ts_s` (sampled-data control): those of `Ad − Bd K`, with
/// `(Ad, Bd)` the ZOH discretization of `(A, B)`. A continuous design whose
/// closed-loop eigenvalues are fast compared with `1/ts_s` becomes unstable when
/// sampled: the paper's 12-state LQR (eigenvalues down to −182 rad/s) is stable
/// sampled at 100 Hz and unstable at 50 Hz.
///
/// # Errors
/// Those of [`crate::zoh`], a `K` that is not `m x n`, and eigenvalue non-convergence.
pub fn sampled_closed_loop_eigenvalues(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    k: &DMatrix<f64>,
    ts_s: f64,
) -> Result<Vec<Complex<f64>>> {
    let (ad, bd) = crate::discretize::zoh(a, b, ts_s)?;
    checks::expect_shape("K", k, b.ncols(), a.nrows())?;
    checks::eigenvalues(&(ad - bd * k))
}

/// The largest modulus of a set of eigenvalues (< 1: a stable discrete loop).
pub fn spectral_radius(eigenvalues: &[Complex<f64>]) -> f64 {
    eigenvalues.iter().map(|l| l.norm()).fold(0.0, f64::max)
}
