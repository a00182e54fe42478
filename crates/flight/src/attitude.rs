//! Attitude representations at the edges: ZYX Euler angles (paper eq. 4, 6, 16)
//! and the unit quaternion body-to-world used inside.

use crate::types::{Euler, Float, c};
use nalgebra::{Matrix3, UnitQuaternion};

/// `q_body_to_world` from ZYX Euler angles: `R = Rz(ψ) Ry(θ) Rx(φ)`.
pub fn quaternion_from_euler<T: Float>(e: &Euler<T>) -> UnitQuaternion<T> {
    UnitQuaternion::from_euler_angles(e.roll, e.pitch, e.yaw)
}

/// ZYX Euler angles of `q_body_to_world` (paper eq. 16 on `R = Sᵀ`); ψ in (−π, π].
pub fn euler_from_quaternion<T: Float>(q: &UnitQuaternion<T>) -> Euler<T> {
    let (roll, pitch, yaw) = q.euler_angles();
    Euler { roll, pitch, yaw }
}

/// Below this |cos θ| the Euler kinematics T(Φ) (paper eq. 6) are clamped.
pub const GIMBAL_COS_MIN: f64 = 1e-3;

/// The Euler kinematics matrix T(Φ) of paper eq. (6): `Φ̇ = T(Φ) Ω`.
///
/// Near θ = ±90° it is singular; `cos θ` is clamped to ±[`GIMBAL_COS_MIN`] and the
/// second value is `true` when that happened.
#[rustfmt::skip]
pub fn euler_kinematics<T: Float>(roll: T, pitch: T) -> (Matrix3<T>, bool) {
    let (sf, cf) = roll.sin_cos();
    let mut ct = pitch.cos();
    let st = pitch.sin();
    let min = c::<T>(GIMBAL_COS_MIN);
    let clamped = ct.abs() < min;
    if clamped {
        ct = if ct >= T::zero() { min } else { -min };
    }
    let tt = st / ct;
    (Matrix3::new(
        T::one(), tt * sf,   tt * cf,
        T::zero(), cf,       -sf,
        T::zero(), sf / ct,  cf / ct,
    ), clamped)
}

/// Wrap an angle into (−π, π].
pub fn wrap_pi<T: Float>(a: T) -> T {
    let two_pi = T::two_pi();
    let mut x = a % two_pi;
    if x > T::pi() {
        x -= two_pi;
    } else if x <= -T::pi() {
        x += two_pi;
    }
    x
}
