//! The filter's output: ZYX Euler angles from the quaternion (the paper's eq. (6) convention)
//! and the quaternion's renormalization.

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

/// ZYX Euler angles of `q` (`R = Rz(ψ) Ry(θ) Rx(φ)`): the angles of
/// [`crate::attitude::euler_from_quaternion`] (to rounding), from
/// `φ = atan2(r₂₁, r₂₂)`, `θ = −asin(r₂₀)`, `ψ = atan2(r₁₀, r₀₀)` without the
/// `cos θ` and the four divisions by it that nalgebra's `euler_angles` spends
/// (`atan2` needs no common positive factor), and with the libm-free
/// [`atan2_fast`]/[`asin_fast`] (within 2 ulp of libm's: 4.5e-16 rad for `atan2`, and
/// `asin` near ±90° only as ill-conditioned as libm's own). At `|r₂₀| ≥ 1` (θ = ∓90°) it
/// takes nalgebra's branches: yaw 0 and the roll that keeps `R`.
#[inline]
pub fn euler_zyx<T: Float>(q: &UnitQuaternion<T>) -> Euler<T> {
    // the five entries of R the angles need, as nalgebra's `to_rotation_matrix` computes them
    let (w, i, j, k) = (q.w, q.i, q.j, q.k);
    let two: T = c(2.0);
    let (ww, ii, jj, kk) = (w * w, i * i, j * j, k * k);
    let r20 = i * k * two - w * j * two;
    if r20.abs() < T::one() {
        let r21 = w * i * two + j * k * two;
        let r22 = ww - ii - jj + kk;
        let r10 = w * k * two + i * j * two;
        let r00 = ww + ii - jj - kk;
        Euler {
            roll: atan2_fast(r21, r22),
            pitch: -asin_fast(r20),
            yaw: atan2_fast(r10, r00),
        }
    } else {
        euler_zyx_gimbal(q, r20)
    }
}

/// [`euler_zyx`] at `|r₂₀| ≥ 1` (θ = ∓90°), off the hot path.
#[cold]
#[inline(never)]
pub(super) fn euler_zyx_gimbal<T: Float>(q: &UnitQuaternion<T>, r20: T) -> Euler<T> {
    let r = q.to_rotation_matrix().into_inner();
    if r20 <= -T::one() {
        Euler {
            roll: r[(0, 1)].atan2(r[(0, 2)]),
            pitch: T::frac_pi_2(),
            yaw: T::zero(),
        }
    } else {
        Euler {
            roll: -(-r[(0, 1)]).atan2(-r[(0, 2)]),
            pitch: -T::frac_pi_2(),
            yaw: T::zero(),
        }
    }
}
