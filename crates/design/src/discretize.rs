//! Zero-order-hold discretization.
//!
//! With the input held constant over each sample, `x(k+1) = Ad x(k) + Bd u(k)`,
//! ```text
//! exp([[A, B], [0, 0]] · Ts) = [[Ad, Bd], [0, I]]
//! ```
//! (C. F. Van Loan, "Computing integrals involving the matrix exponential",
//! IEEE Trans. Automat. Control 23(3):395–404, 1978), which is what
//! `scipy.signal.cont2discrete(method="zoh")` computes. nalgebra's
//! `Matrix::exp` (Padé with scaling and squaring) does the exponential.

use crate::checks;
use crate::error::{DesignError, Result};
use nalgebra::DMatrix;

/// Check a sample time: finite and > 0.
pub fn check_sample_time(ts_s: f64) -> Result<()> {
    if ts_s.is_finite() && ts_s > 0.0 {
        Ok(())
    } else {
        Err(DesignError::InvalidSampleTime { ts_s })
    }
}

/// `(Ad, Bd)`: the zero-order-hold discretization of `x' = A x + B u` at sample time `ts_s` (s).
///
/// # Errors
/// [`DesignError::InvalidSampleTime`] for `ts_s ≤ 0` or NaN; shape and NaN errors for A, B.
///
/// # Example
/// ```
/// use nalgebra::dmatrix;
/// // Double integrator: Ad = [[1, T], [0, 1]], Bd = [T²/2, T].
/// let (ad, bd) = hoverlab_design::zoh(&dmatrix![0.0, 1.0; 0.0, 0.0], &dmatrix![0.0; 1.0], 0.1).unwrap();
/// assert!((ad[(0, 1)] - 0.1).abs() < 1e-15 && (bd[(0, 0)] - 0.005).abs() < 1e-15);
/// ```
pub fn zoh(a: &DMatrix<f64>, b: &DMatrix<f64>, ts_s: f64) -> Result<(DMatrix<f64>, DMatrix<f64>)> {
    check_sample_time(ts_s)?;
    let (n, m) = checks::check_system(a, b)?;
    let mut big = DMatrix::<f64>::zeros(n + m, n + m);
    big.view_mut((0, 0), (n, n)).copy_from(&(a * ts_s));
    big.view_mut((0, n), (n, m)).copy_from(&(b * ts_s));
    let e = big.exp();
    if !e.iter().all(|v| v.is_finite()) {
        return Err(DesignError::NonFinite {
            matrix: "exp([[A, B], [0, 0]] Ts)",
            row: 0,
            col: 0,
        });
    }
    Ok((e.view((0, 0), (n, n)).into_owned(), e.view((0, n), (n, m)).into_owned()))
}
