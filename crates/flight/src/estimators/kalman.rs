//! The Kalman-filter pieces the estimators share: the covariance time update,
//! the sequential scalar measurement update in Joseph form, the
//! re-symmetrization of a covariance, and the indices of the paper's
//! measurement vector.
//!
//! Generic over the state size `N` (const generic), so the paper's 6-state
//! filters (`linear-kf`, eq. (21); `ekf-bias`, eq. (22)–(23)), the 3-state `ekf`
//! embedded in them, and a 6-state error-state filter (`mekf`: attitude and
//! gyro-bias errors) call the same code.
//!
//! # Sequential scalar updates
//! With a diagonal R, a vector measurement is the same as its components fused
//! one after another (each with its row `h` of H, taken at the prior for an
//! EKF): for each, `S = h P hᵀ + r`, `K = P hᵀ / S`, `x ← x + K y` and the
//! Joseph form `P ← (I − K h) P (I − K h)ᵀ + K r Kᵀ` ([`scalar_update`]). The
//! Joseph form keeps P positive semi-definite for any gain, also when rounding
//! makes `K` slightly off the optimal one; written out for a scalar it costs
//! O(N²) instead of three N×N products.
//!
//! # Example
//! ```
//! use hoverlab_flight::estimators::kalman::scalar_update;
//! use nalgebra::{SMatrix, SVector};
//!
//! // a 2-state filter: x = [position, velocity], measure the position (r = 1)
//! let mut x = SVector::<f64, 2>::zeros();
//! let mut p = SMatrix::<f64, 2, 2>::identity() * 4.0;
//! let h = SMatrix::<f64, 1, 2>::new(1.0, 0.0);
//! assert!(scalar_update(&mut x, &mut p, &h, 2.0, 1.0));
//! // K = 4/5: the estimate moves 4/5 of the innovation, the variance is 4·1/(4+1)
//! assert!((x[0] - 1.6).abs() < 1e-12 && (p[(0, 0)] - 0.8).abs() < 1e-12);
//! assert_eq!(p, p.transpose());
//! ```

use crate::types::{Float, c};
use nalgebra::{SMatrix, SVector};

/// A scalar update is skipped when its innovation variance is below this (guards a zero P and R).
pub const MIN_INNOVATION_VAR: f64 = 1e-12;

/// Index of each entry of the paper's measurement (output) vector, eq. (21):
/// `[ā_x, ā_y, ḡ_x, ḡ_y, ḡ_z, N̄_y]` — the rows of C and D of eq. (13) and the
/// entries of R_k of eq. (21) and (23).
pub mod paper_output {
    /// accelerometer x, specific force (m/s²)
    pub const ACC_X: usize = 0;
    /// accelerometer y, specific force (m/s²)
    pub const ACC_Y: usize = 1;
    /// gyro x (rad/s)
    pub const GYR_X: usize = 2;
    /// gyro y (rad/s)
    pub const GYR_Y: usize = 3;
    /// gyro z (rad/s)
    pub const GYR_Z: usize = 4;
    /// compass N̄_y (unit field)
    pub const COMPASS_Y: usize = 5;
}

/// The covariance time update `F P Fᵀ + diag(q)` (eq. (20) for the linear filter, the EKF's
/// with its Jacobian F): `q` is the process noise of this step, per state. Not re-symmetrized
/// (a filter that transforms P further does that once, after).
pub fn predict_covariance<T: Float, const N: usize>(
    f: &SMatrix<T, N, N>,
    p: &SMatrix<T, N, N>,
    q: &SVector<T, N>,
) -> SMatrix<T, N, N> {
    f * p * f.transpose() + SMatrix::<T, N, N>::from_diagonal(q)
}

/// `(P + Pᵀ)/2`.
pub fn symmetrize<T: Float, const N: usize>(p: &SMatrix<T, N, N>) -> SMatrix<T, N, N> {
    (p + p.transpose()) * c::<T>(0.5)
}

/// One scalar measurement update with innovation `y` (measured − predicted), row `h` of H and
/// variance `r`, in Joseph form, `P = (I − K h) P (I − K h)ᵀ + K r Kᵀ`, re-symmetrized.
/// Skipped (returning `false`, x and P unchanged) when the innovation variance is not finite or
/// not above [`MIN_INNOVATION_VAR`], or `y` is not finite.
pub fn scalar_update<T: Float, const N: usize>(
    x: &mut SVector<T, N>,
    p: &mut SMatrix<T, N, N>,
    h: &SMatrix<T, 1, N>,
    y: T,
    r: T,
) -> bool {
    let pht = *p * h.transpose();
    let s = (h * pht)[0] + r;
    if !(s.is_finite() && s > c::<T>(MIN_INNOVATION_VAR) && y.is_finite()) {
        return false;
    }
    let k = pht / s;
    *x += k * y;
    // Joseph form (I − K H) P (I − K H)ᵀ + K R Kᵀ, expanded for a scalar measurement
    // (P symmetric, so H P = (P Hᵀ)ᵀ): P − K (P Hᵀ)ᵀ − (P Hᵀ) Kᵀ + K (H P Hᵀ + R) Kᵀ.
    // The same matrix for any gain K, in O(n²) instead of three n×n products.
    *p = symmetrize(&(*p - k * pht.transpose() - pht * k.transpose() + k * k.transpose() * s));
    true
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Matrix6, RowVector6, Vector6};

    /// The expanded Joseph form equals the textbook one, `(I − K h) P (I − K h)ᵀ + K r Kᵀ`,
    /// and the optimal-gain short form `(I − K h) P`, for a 6-state filter.
    #[test]
    fn expanded_joseph_form_matches_the_textbook_forms() {
        let a = Matrix6::<f64>::from_fn(|i, j| ((i * 7 + j * 3) % 5) as f64 * 0.1 + if i == j { 1.0 } else { 0.0 });
        let p0 = a * a.transpose();
        let h = RowVector6::new(0.3, -1.0, 0.0, 0.5, 0.2, 0.0);
        let r = 0.7;
        let mut x = Vector6::zeros();
        let mut p = p0;
        assert!(scalar_update(&mut x, &mut p, &h, 0.4, r));
        let k = p0 * h.transpose() / ((h * p0 * h.transpose())[0] + r);
        let ikh = Matrix6::identity() - k * h;
        let textbook = ikh * p0 * ikh.transpose() + k * k.transpose() * r;
        assert!((p - textbook).amax() < 1e-12, "{:e}", (p - textbook).amax());
        assert!((p - ikh * p0).amax() < 1e-12);
        assert!((x - k * 0.4).amax() < 1e-15);
        assert_eq!(p, p.transpose());
    }

    #[test]
    fn a_degenerate_update_is_skipped() {
        let mut x = Vector6::<f64>::zeros();
        let mut p = Matrix6::zeros();
        let h = RowVector6::new(1.0, 0.0, 0.0, 0.0, 0.0, 0.0);
        assert!(!scalar_update(&mut x, &mut p, &h, 1.0, 0.0));
        // an innovation variance of exactly the floor is skipped; just above it is fused
        assert!(!scalar_update(&mut x, &mut p, &h, 1.0, MIN_INNOVATION_VAR));
        assert_eq!(x, Vector6::zeros());
        assert!(scalar_update(&mut x, &mut p, &h, 1.0, MIN_INNOVATION_VAR * 1.5));
        let mut x = Vector6::<f64>::zeros();
        let mut p = Matrix6::identity();
        assert!(!scalar_update(&mut x, &mut p, &h, f64::NAN, 1.0));
        assert_eq!((x, p), (Vector6::zeros(), Matrix6::identity()));
    }
}
