//! Fixed-size wrappers: the same solvers on `SMatrix`, for callers that know
//! their sizes (the simulator, and the flight control law, which takes
//! `SMatrix<T, 4, N>` gains).

use crate::error::{DesignError, Result};
use crate::lqr::{self, LqrSolution};
use nalgebra::{Complex, DMatrix, SMatrix};

/// Copy a dynamic matrix into a fixed-size one, or say which shape was expected.
pub fn to_fixed<const R: usize, const C: usize>(matrix: &'static str, m: &DMatrix<f64>) -> Result<SMatrix<f64, R, C>> {
    if m.shape() != (R, C) {
        return Err(DesignError::DimensionMismatch {
            matrix,
            expected_rows: R,
            expected_cols: C,
            found_rows: m.nrows(),
            found_cols: m.ncols(),
        });
    }
    Ok(SMatrix::<f64, R, C>::from_fn(|i, j| m[(i, j)]))
}

fn to_dynamic<const R: usize, const C: usize>(m: &SMatrix<f64, R, C>) -> DMatrix<f64> {
    DMatrix::from_fn(R, C, |i, j| m[(i, j)])
}

/// A regulator of fixed size: `N` states, `M` inputs.
#[derive(Clone, Debug, PartialEq)]
pub struct FixedLqr<const N: usize, const M: usize> {
    /// Gain, `u = −K x`.
    pub k: SMatrix<f64, M, N>,
    /// Riccati solution.
    pub p: SMatrix<f64, N, N>,
    /// Closed-loop eigenvalues, sorted by (re, im).
    pub closed_loop_eigenvalues: [Complex<f64>; N],
    /// Frobenius norm of the Riccati residual.
    pub riccati_residual: f64,
}

impl<const N: usize, const M: usize> TryFrom<&LqrSolution> for FixedLqr<N, M> {
    type Error = DesignError;
    fn try_from(s: &LqrSolution) -> Result<Self> {
        let eig = s.closed_loop_eigenvalues.as_slice();
        if eig.len() != N {
            return Err(DesignError::DimensionMismatch {
                matrix: "closed-loop eigenvalues",
                expected_rows: N,
                expected_cols: 1,
                found_rows: eig.len(),
                found_cols: 1,
            });
        }
        Ok(Self {
            k: to_fixed("K", &s.k)?,
            p: to_fixed("P", &s.p)?,
            closed_loop_eigenvalues: core::array::from_fn(|i| eig[i]),
            riccati_residual: s.riccati_residual,
        })
    }
}

/// [`lqr::lqr`] on fixed-size matrices.
pub fn lqr_fixed<const N: usize, const M: usize>(
    a: &SMatrix<f64, N, N>,
    b: &SMatrix<f64, N, M>,
    q: &SMatrix<f64, N, N>,
    r: &SMatrix<f64, M, M>,
) -> Result<FixedLqr<N, M>> {
    let s = lqr::lqr(&to_dynamic(a), &to_dynamic(b), &to_dynamic(q), &to_dynamic(r))?;
    FixedLqr::try_from(&s)
}

/// [`lqr::dlqr`] on fixed-size matrices.
pub fn dlqr_fixed<const N: usize, const M: usize>(
    ad: &SMatrix<f64, N, N>,
    bd: &SMatrix<f64, N, M>,
    q: &SMatrix<f64, N, N>,
    r: &SMatrix<f64, M, M>,
) -> Result<FixedLqr<N, M>> {
    let s = lqr::dlqr(&to_dynamic(ad), &to_dynamic(bd), &to_dynamic(q), &to_dynamic(r))?;
    FixedLqr::try_from(&s)
}

impl LqrSolution {
    /// The gain as a fixed-size `M x N` matrix (`SMatrix<f64, 4, 12>` for the
    /// 12-state LQR), ready for `hoverlab_flight::control::LqrLaw`.
    pub fn k_fixed<const M: usize, const N: usize>(&self) -> Result<SMatrix<f64, M, N>> {
        to_fixed("K", &self.k)
    }
}
