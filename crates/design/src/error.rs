//! The errors of control design: one variant per way an input can be wrong,
//! each naming the matrix and saying why.

use thiserror::Error;

/// Why a design step refused its input or failed.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum DesignError {
    /// A matrix has the wrong shape for the others.
    #[error("matrix {matrix} is {found_rows}x{found_cols}, expected {expected_rows}x{expected_cols}")]
    DimensionMismatch {
        /// which matrix (`"A"`, `"B"`, `"Q"`, `"R"`, …)
        matrix: &'static str,
        /// rows it should have
        expected_rows: usize,
        /// columns it should have
        expected_cols: usize,
        /// rows it has
        found_rows: usize,
        /// columns it has
        found_cols: usize,
    },
    /// A matrix holds NaN or an infinity.
    #[error("matrix {matrix} has a non-finite entry at ({row}, {col})")]
    NonFinite {
        /// which matrix
        matrix: &'static str,
        /// row of the first bad entry
        row: usize,
        /// column of the first bad entry
        col: usize,
    },
    /// A weight matrix must be symmetric and is not.
    #[error("matrix {matrix} is not symmetric: max |M - Mᵀ| = {asymmetry:e} (relative to max |M|: {relative:e})")]
    NotSymmetric {
        /// which matrix (`"Q"` or `"R"`)
        matrix: &'static str,
        /// largest |M_ij − M_ji|
        asymmetry: f64,
        /// the same, divided by the largest |M_ij|
        relative: f64,
    },
    /// The state weight must be positive semidefinite and is not.
    #[error("matrix {matrix} is not positive semidefinite: its smallest eigenvalue is {min_eigenvalue:e}")]
    NotPositiveSemidefinite {
        /// which matrix (`"Q"`)
        matrix: &'static str,
        /// its smallest eigenvalue
        min_eigenvalue: f64,
    },
    /// The input weight must be positive definite and is not.
    #[error("matrix {matrix} is not positive definite: its smallest eigenvalue is {min_eigenvalue:e}")]
    NotPositiveDefinite {
        /// which matrix (`"R"`)
        matrix: &'static str,
        /// its smallest eigenvalue
        min_eigenvalue: f64,
    },
    /// (A, B) has an unstable mode that B cannot reach (PBH test).
    #[error(
        "(A, B) is not stabilizable: the mode at eigenvalue {re:.6} {sign} {im_abs:.6}i of A is {which} and B does not reach it \
         (PBH: smallest singular value of [A − λI, B] is {sigma_min:e})",
        sign = if *im < 0.0 { "-" } else { "+" }, im_abs = im.abs()
    )]
    NotStabilizable {
        /// real part of the uncontrollable eigenvalue of A
        re: f64,
        /// imaginary part of the uncontrollable eigenvalue of A
        im: f64,
        /// `"unstable"` or `"on the stability boundary"`
        which: &'static str,
        /// the PBH singular value that vanished
        sigma_min: f64,
    },
    /// (A, Q^½) has an unstable mode that Q does not see (PBH test).
    #[error(
        "(A, Q^1/2) is not detectable: the mode at eigenvalue {re:.6} {sign} {im_abs:.6}i of A is {which} and Q does not weight it \
         (PBH: smallest singular value of [A − λI; Q] is {sigma_min:e})",
        sign = if *im < 0.0 { "-" } else { "+" }, im_abs = im.abs()
    )]
    NotDetectable {
        /// real part of the undetectable eigenvalue of A
        re: f64,
        /// imaginary part of the undetectable eigenvalue of A
        im: f64,
        /// `"unstable"` or `"on the stability boundary"`
        which: &'static str,
        /// the PBH singular value that vanished
        sigma_min: f64,
    },
    /// An iterative algorithm did not meet its tolerance within its iteration cap.
    #[error("{algorithm} did not converge within {iterations} iterations (last change {last_change:e})")]
    NoConvergence {
        /// which algorithm (`"SDA (CARE)"`, `"SDA (DARE)"`, `"Schur"`, …)
        algorithm: &'static str,
        /// iterations performed (the cap)
        iterations: usize,
        /// relative size of the last update when it stopped (NaN if not applicable)
        last_change: f64,
    },
    /// A matrix the algorithm must invert is singular (to working precision).
    #[error("{what} is singular")]
    Singular {
        /// which matrix, in the algorithm's words
        what: &'static str,
    },
    /// The Riccati solution does not stabilize the closed loop (a symptom of
    /// a near-unstabilizable or near-undetectable problem).
    #[error("the Riccati solution does not stabilize the closed loop: {detail}")]
    NotStabilizing {
        /// the closed-loop eigenvalue that is not stable
        detail: String,
    },
    /// The sample time must be finite and positive.
    #[error("sample time Ts = {ts_s} s is invalid: it must be finite and > 0")]
    InvalidSampleTime {
        /// the rejected sample time (s)
        ts_s: f64,
    },
    /// A controller file could not be used.
    #[error("{0}")]
    Config(String),
}

/// Result of every fallible design function.
pub type Result<T> = core::result::Result<T, DesignError>;
