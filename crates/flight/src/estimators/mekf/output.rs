//! The filter's output: the quaternion's renormalization. Its ZYX Euler angles (the paper's
//! eq. (6) convention) are not computed by the update; [`AttitudeEstimate::euler`] computes them
//! from the quaternion when asked ([`crate::attitude::euler_zyx`]).

use super::*;

/// `1/√n` for the squared norm `n` of a quaternion that is unit but for rounding (a
/// product of unit quaternions: `n = 1 + ε`, `|ε|` a few ulps). There it is one Newton
/// step from 1, `(3 − n)/2 = 1/√n − 3ε²/8 + O(ε³)`, exact to rounding for
/// `|ε| ≤ √ε_mach` and without the square root and division of `1/√n`, which sit on the
/// filter's loop-carried chain; otherwise `1/√n` itself.
#[inline]
pub(super) fn inv_norm_near_one<T: Float>(n: T) -> T {
    if (n - T::one()).abs() <= T::default_epsilon().sqrt() {
        (c::<T>(3.0) - n) * c::<T>(0.5)
    } else {
        T::one() / n.sqrt()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `inv_norm_near_one(n)` is `1/√n`: to rounding near 1 (the Newton step, `|n − 1| ≤ √ε`),
    /// and exactly the library's beyond it (including at `√ε` plus one step, and far off).
    #[test]
    fn the_renormalization_factor_is_one_over_the_root() {
        let e = f64::EPSILON.sqrt();
        for n in [1.0, 1.0 + 4.0 * f64::EPSILON, 1.0 - 3e-9, 1.0 + 0.9 * e, 1.0 - 0.9 * e] {
            let (got, want) = (inv_norm_near_one(n), 1.0 / n.sqrt());
            assert!((got - want).abs() <= 2.0 * f64::EPSILON, "n = {n}: {got} vs {want}");
        }
        for n in [1.0 + 1.1 * e, 1.0 - 1.1 * e, 0.25, 4.0, 1.5] {
            assert_eq!(inv_norm_near_one(n), 1.0 / n.sqrt(), "n = {n}");
        }
    }
}
