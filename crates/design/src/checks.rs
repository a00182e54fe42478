//! Input checks of the Riccati solvers: shapes, finiteness, symmetry and
//! definiteness of the weights, stabilizability and detectability (PBH test),
//! and eigenvalues through a capped real Schur decomposition.
//!
//! Every check returns the [`DesignError`] variant that names the matrix.

use crate::error::{DesignError, Result};
use nalgebra::{Complex, DMatrix, SVD, Schur, SymmetricEigen};

/// Relative symmetry tolerance: `max |M − Mᵀ| ≤ SYMMETRY_TOL · max(1, max |M|)`.
pub const SYMMETRY_TOL: f64 = 1e-10;
/// Relative definiteness tolerance: an eigenvalue counts as negative (Q) or
/// non-positive (R) below `−DEFINITENESS_TOL · max(1, ‖M‖₂)` (resp. at or below `+…`).
pub const DEFINITENESS_TOL: f64 = 1e-12;
/// PBH rank tolerance: the mode is lost when
/// `σ_min([A − λI, B]) ≤ PBH_RANK_TOL · max(1, σ_max)`.
pub const PBH_RANK_TOL: f64 = 1e-10;
/// Eigenvalues within `EIG_CLUSTER_TOL · max(1, |λ|)` are treated as one (a
/// defective eigenvalue of multiplicity k is computed with an error ~ ε^(1/k)).
pub const EIG_CLUSTER_TOL: f64 = 1e-3;
/// A continuous mode counts as "not stable" when `Re λ ≥ −STABILITY_MARGIN · max(1, ‖A‖)`;
/// a discrete one when `|λ| ≥ 1 − STABILITY_MARGIN`.
pub const STABILITY_MARGIN: f64 = 1e-9;
/// Iteration cap of every Schur / symmetric-eigenvalue / SVD call.
pub const EIG_MAX_ITER: usize = 10_000;

/// Check that `m` is `rows x cols`.
pub fn expect_shape(matrix: &'static str, m: &DMatrix<f64>, rows: usize, cols: usize) -> Result<()> {
    if m.nrows() != rows || m.ncols() != cols {
        return Err(DesignError::DimensionMismatch {
            matrix,
            expected_rows: rows,
            expected_cols: cols,
            found_rows: m.nrows(),
            found_cols: m.ncols(),
        });
    }
    Ok(())
}

/// Check that every entry of `m` is finite.
pub fn expect_finite(matrix: &'static str, m: &DMatrix<f64>) -> Result<()> {
    for j in 0..m.ncols() {
        for i in 0..m.nrows() {
            if !m[(i, j)].is_finite() {
                return Err(DesignError::NonFinite { matrix, row: i, col: j });
            }
        }
    }
    Ok(())
}

/// Check a system `(A, B)`: A square, B with A's rows, both finite; returns `(n, m)`.
pub fn check_system(a: &DMatrix<f64>, b: &DMatrix<f64>) -> Result<(usize, usize)> {
    let n = a.nrows();
    expect_shape("A", a, n, n)?;
    let m = b.ncols();
    expect_shape("B", b, n, m)?;
    expect_finite("A", a)?;
    expect_finite("B", b)?;
    Ok((n, m))
}

fn max_abs(m: &DMatrix<f64>) -> f64 {
    m.iter().fold(0.0_f64, |a, x| a.max(x.abs()))
}

fn expect_symmetric(matrix: &'static str, m: &DMatrix<f64>) -> Result<()> {
    let n = m.nrows();
    let mut asym = 0.0_f64;
    for i in 0..n {
        for j in (i + 1)..n {
            asym = asym.max((m[(i, j)] - m[(j, i)]).abs());
        }
    }
    let scale = max_abs(m).max(1.0);
    if asym > SYMMETRY_TOL * scale {
        return Err(DesignError::NotSymmetric {
            matrix,
            asymmetry: asym,
            relative: asym / max_abs(m).max(f64::MIN_POSITIVE),
        });
    }
    Ok(())
}

/// The eigenvalues of the symmetric part of `m`, ascending.
fn symmetric_eigenvalues(m: &DMatrix<f64>) -> Result<Vec<f64>> {
    let sym = (m + m.transpose()) * 0.5;
    let eig = SymmetricEigen::try_new(sym, f64::EPSILON, EIG_MAX_ITER).ok_or(DesignError::NoConvergence {
        algorithm: "symmetric eigenvalues",
        iterations: EIG_MAX_ITER,
        last_change: f64::NAN,
    })?;
    let mut v: Vec<f64> = eig.eigenvalues.iter().copied().collect();
    v.sort_by(f64::total_cmp);
    Ok(v)
}

/// Check that the state weight `q` is square `n x n`, finite, symmetric and positive semidefinite.
pub fn check_state_weight(matrix: &'static str, q: &DMatrix<f64>, n: usize) -> Result<()> {
    expect_shape(matrix, q, n, n)?;
    expect_finite(matrix, q)?;
    expect_symmetric(matrix, q)?;
    let eig = symmetric_eigenvalues(q)?;
    let scale = eig.iter().fold(1.0_f64, |a, x| a.max(x.abs()));
    if let Some(&min) = eig.first()
        && min < -DEFINITENESS_TOL * scale
    {
        return Err(DesignError::NotPositiveSemidefinite {
            matrix,
            min_eigenvalue: min,
        });
    }
    Ok(())
}

/// Check that the input weight `r` is square `m x m`, finite, symmetric and positive definite.
pub fn check_input_weight(matrix: &'static str, r: &DMatrix<f64>, m: usize) -> Result<()> {
    expect_shape(matrix, r, m, m)?;
    expect_finite(matrix, r)?;
    expect_symmetric(matrix, r)?;
    let eig = symmetric_eigenvalues(r)?;
    let scale = eig.iter().fold(f64::MIN_POSITIVE, |a, x| a.max(x.abs()));
    if let Some(&min) = eig.first()
        && min <= DEFINITENESS_TOL * scale
    {
        return Err(DesignError::NotPositiveDefinite {
            matrix,
            min_eigenvalue: min,
        });
    }
    Ok(())
}

/// The eigenvalues of a general real square matrix, from `Schur::try_new`
/// with an iteration cap, sorted by (re, im) as scipy's fixtures are.
///
/// nalgebra's QR iteration can fail to converge on matrices with exact block
/// structure and repeated eigenvalues (a closed loop with a state estimator,
/// whose error modes repeat the motor lag −1/τ four times). It then retries with
/// the deflation threshold [`EIG_RELAXED_EPS`] (eigenvalue errors of order
/// 1e-12 ‖M‖), and then on `H M H` for up to [`EIG_RETRIES`] fixed Householder
/// reflectors H (orthogonal similarities: the spectrum is unchanged, the exact
/// structure that stalls the shifts is not).
pub fn eigenvalues(m: &DMatrix<f64>) -> Result<Vec<Complex<f64>>> {
    if m.nrows() == 0 {
        return Ok(Vec::new());
    }
    let n = m.nrows();
    let attempt = |x: &DMatrix<f64>| {
        Schur::try_new(x.clone(), f64::EPSILON, EIG_MAX_ITER)
            .or_else(|| Schur::try_new(x.clone(), EIG_RELAXED_EPS, EIG_MAX_ITER))
    };
    let mut schur = attempt(m);
    for k in 0..EIG_RETRIES {
        if schur.is_some() {
            break;
        }
        // v_i = 1 + frac((i + 1)(k + 1) φ): fixed directions with no structure
        let phi = (5f64.sqrt() - 1.0) / 2.0;
        let v = nalgebra::DVector::from_fn(n, |i, _| 1.0 + (((i + 1) * (k + 1)) as f64 * phi).fract());
        let h = DMatrix::<f64>::identity(n, n) - (&v * v.transpose()) * (2.0 / v.norm_squared());
        schur = attempt(&(&h * m * &h));
    }
    let schur = schur.ok_or(DesignError::NoConvergence {
        algorithm: "Schur",
        iterations: EIG_MAX_ITER,
        last_change: f64::NAN,
    })?;
    let mut v: Vec<Complex<f64>> = schur.complex_eigenvalues().iter().copied().collect();
    v.sort_by(|a, b| a.re.total_cmp(&b.re).then(a.im.total_cmp(&b.im)));
    Ok(v)
}

/// Deflation threshold of [`eigenvalues`]'s second attempt.
pub const EIG_RELAXED_EPS: f64 = 1e-12;
/// Orthogonal similarities [`eigenvalues`] tries after a failed QR iteration.
pub const EIG_RETRIES: usize = 3;

/// Continuous (Re λ < 0) or discrete (|λ| < 1) time.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Time {
    /// stable means Re λ < 0
    Continuous,
    /// stable means |λ| < 1
    Discrete,
}

impl Time {
    /// `None` if λ is safely stable, else the word for it.
    fn unstable_word(self, l: Complex<f64>, a_norm: f64) -> Option<&'static str> {
        match self {
            Time::Continuous => {
                let margin = STABILITY_MARGIN * a_norm.max(1.0);
                if l.re > margin {
                    Some("unstable")
                } else if l.re >= -margin {
                    Some("on the stability boundary")
                } else {
                    None
                }
            }
            Time::Discrete => {
                let r = l.norm();
                if r > 1.0 + STABILITY_MARGIN {
                    Some("unstable")
                } else if r >= 1.0 - STABILITY_MARGIN {
                    Some("on the stability boundary")
                } else {
                    None
                }
            }
        }
    }
}

/// One eigenvalue per cluster of (near-)equal eigenvalues: the cluster's mean.
/// The eigenvalues of a defective eigenvalue of multiplicity k scatter by
/// ~ε^(1/k) around it, but their mean is accurate to ~ε (it is a trace), so
/// the PBH test at the mean sees the rank drop the scattered ones would miss.
fn distinct(eigs: &[Complex<f64>]) -> Vec<Complex<f64>> {
    let mut clusters: Vec<(Complex<f64>, Complex<f64>, f64)> = Vec::new(); // (first, sum, count)
    for &l in eigs {
        match clusters
            .iter_mut()
            .find(|(first, _, _)| (first - l).norm() <= EIG_CLUSTER_TOL * first.norm().max(1.0))
        {
            Some((_, sum, count)) => {
                *sum += l;
                *count += 1.0;
            }
            None => clusters.push((l, l, 1.0)),
        }
    }
    clusters.into_iter().map(|(_, sum, count)| sum / count).collect()
}

/// Smallest and largest singular value of `[A − λI, X]` (`beside = true`) or
/// `[A − λI; X]` (`beside = false`), for a complex λ.
fn pbh_sigma(a: &DMatrix<f64>, x: &DMatrix<f64>, l: Complex<f64>, beside: bool) -> Result<(f64, f64)> {
    let n = a.nrows();
    let fail = DesignError::NoConvergence {
        algorithm: "SVD (PBH test)",
        iterations: EIG_MAX_ITER,
        last_change: f64::NAN,
    };
    let sv: Vec<f64> = if l.im == 0.0 {
        let mut shifted = a.clone();
        for i in 0..n {
            shifted[(i, i)] -= l.re;
        }
        let m = if beside {
            let mut m = DMatrix::zeros(n, n + x.ncols());
            m.view_mut((0, 0), (n, n)).copy_from(&shifted);
            m.view_mut((0, n), (n, x.ncols())).copy_from(x);
            m
        } else {
            let mut m = DMatrix::zeros(n + x.nrows(), n);
            m.view_mut((0, 0), (n, n)).copy_from(&shifted);
            m.view_mut((n, 0), (x.nrows(), n)).copy_from(x);
            m
        };
        SVD::try_new(m, false, false, f64::EPSILON, EIG_MAX_ITER)
            .ok_or(fail)?
            .singular_values
            .iter()
            .copied()
            .collect()
    } else {
        let ac: DMatrix<Complex<f64>> = a.map(|v| Complex::new(v, 0.0)) - DMatrix::<Complex<f64>>::identity(n, n) * l;
        let xc: DMatrix<Complex<f64>> = x.map(|v| Complex::new(v, 0.0));
        let m = if beside {
            let mut m = DMatrix::zeros(n, n + x.ncols());
            m.view_mut((0, 0), (n, n)).copy_from(&ac);
            m.view_mut((0, n), (n, x.ncols())).copy_from(&xc);
            m
        } else {
            let mut m = DMatrix::zeros(n + x.nrows(), n);
            m.view_mut((0, 0), (n, n)).copy_from(&ac);
            m.view_mut((n, 0), (x.nrows(), n)).copy_from(&xc);
            m
        };
        SVD::try_new(m, false, false, f64::EPSILON, EIG_MAX_ITER)
            .ok_or(fail)?
            .singular_values
            .iter()
            .copied()
            .collect()
    };
    // A wide [A − λI, B] (n x (n+m)) has n singular values, a tall one n too:
    // rank n means all n are non-zero.
    let max = sv.iter().fold(0.0_f64, |a, &s| a.max(s));
    let min = sv.iter().take(n).fold(f64::INFINITY, |a, &s| a.min(s));
    Ok((min, max))
}

/// The first not-stable eigenvalue λ of `a` at which `[A − λI, b]` (or its
/// dual) loses rank, with its word and σ_min.
fn pbh_failure(
    a: &DMatrix<f64>,
    eig_a: &[Complex<f64>],
    x: &DMatrix<f64>,
    time: Time,
    beside: bool,
) -> Result<Option<(Complex<f64>, &'static str, f64)>> {
    let a_norm = a.norm();
    for l in distinct(eig_a) {
        if let Some(word) = time.unstable_word(l, a_norm) {
            let (min, max) = pbh_sigma(a, x, l, beside)?;
            if min <= PBH_RANK_TOL * max.max(1.0) {
                return Ok(Some((l, word, min)));
            }
        }
    }
    Ok(None)
}

/// PBH test of stabilizability: every not-stable eigenvalue λ of A has
/// `rank [A − λI, B] = n` (Hautus 1969).
pub fn check_stabilizable(a: &DMatrix<f64>, b: &DMatrix<f64>, time: Time) -> Result<()> {
    check_stabilizable_with(a, &eigenvalues(a)?, b, time)
}

/// [`check_stabilizable`] with the eigenvalues of A already computed.
pub fn check_stabilizable_with(a: &DMatrix<f64>, eig_a: &[Complex<f64>], b: &DMatrix<f64>, time: Time) -> Result<()> {
    match pbh_failure(a, eig_a, b, time, true)? {
        None => Ok(()),
        Some((l, which, sigma_min)) => Err(DesignError::NotStabilizable {
            re: l.re,
            im: l.im,
            which,
            sigma_min,
        }),
    }
}

/// PBH test of detectability of (A, Q^½): every not-stable eigenvalue λ of A
/// has `rank [A − λI; Q] = n`. The kernel of Q^½ is the kernel of Q for a
/// positive semidefinite Q, so Q is used directly, without its square root.
pub fn check_detectable(a: &DMatrix<f64>, q: &DMatrix<f64>, time: Time) -> Result<()> {
    check_detectable_with(a, &eigenvalues(a)?, q, time)
}

/// [`check_detectable`] with the eigenvalues of A already computed.
pub fn check_detectable_with(a: &DMatrix<f64>, eig_a: &[Complex<f64>], q: &DMatrix<f64>, time: Time) -> Result<()> {
    match pbh_failure(a, eig_a, q, time, false)? {
        None => Ok(()),
        Some((l, which, sigma_min)) => Err(DesignError::NotDetectable {
            re: l.re,
            im: l.im,
            which,
            sigma_min,
        }),
    }
}

/// Rank of the controllability matrix `[B, AB, …, A^(n−1) B]` (singular
/// values above `PBH_RANK_TOL · σ_max`). For reports; the solvers use the PBH test.
pub fn controllability_rank(a: &DMatrix<f64>, b: &DMatrix<f64>) -> Result<usize> {
    let n = a.nrows();
    let m = b.ncols();
    let mut c = DMatrix::zeros(n, n * m);
    let mut blk = b.clone();
    for k in 0..n {
        c.view_mut((0, k * m), (n, m)).copy_from(&blk);
        blk = a * blk;
    }
    let svd = SVD::try_new(c, false, false, f64::EPSILON, EIG_MAX_ITER).ok_or(DesignError::NoConvergence {
        algorithm: "SVD (controllability)",
        iterations: EIG_MAX_ITER,
        last_change: f64::NAN,
    })?;
    let max = svd.singular_values.iter().fold(0.0_f64, |a, &s| a.max(s));
    Ok(svd.singular_values.iter().filter(|&&s| s > PBH_RANK_TOL * max).count())
}
