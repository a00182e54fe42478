//! The filter's output: ZYX Euler angles from the quaternion (the paper's eq. (6) convention)
//! and the quaternion's renormalization.

use super::*;

/// ZYX Euler angles from the quaternion: the one implementation, in [`crate::attitude`].
pub use crate::attitude::euler_zyx;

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
