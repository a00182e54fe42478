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

/// π/4 to 24 bits (exact in f32 and f64): `PIO4_HI + PIO4_LO` is π/4 to about 2⁻⁷⁷ in
/// f64 and 2⁻⁴⁸ in f32, which keeps the sums `base + atan(t)` of [`atan2_fast`] within an
/// ulp in either type (fdlibm splits at 53 bits, which is no use in f32).
const PIO4_HI: f64 = 7.853_981_256_484_985e-1;
/// π/4 − [`PIO4_HI`].
const PIO4_LO: f64 = 3.774_894_977_445_941e-8;
/// π/2 to 24 bits.
const PIO2_HI: f64 = 1.570_796_251_296_997;
/// π/2 − [`PIO2_HI`].
const PIO2_LO: f64 = 7.549_789_954_891_882e-8;
/// π to 24 bits.
const PI_HI: f64 = 3.141_592_502_593_994;
/// π − [`PI_HI`].
const PI_LO: f64 = 1.509_957_990_978_376_5e-7;
/// `tan(π/8) = √2 − 1`: the octant reduction of [`atan2_fast`] leaves `|t| ≤ tan(π/8)`.
const TAN_PI_8: f64 = 0.414_213_562_373_095_03;
/// fdlibm's (`s_atan.c`) minimax coefficients: `atan t = t − t (a₀ z + a₁ z² + … + a₁₀ z¹¹)`,
/// `z = t²`, within 2⁻⁵⁸ relative on `|t| ≤ 7/16`.
const ATAN_COEF: [f64; 11] = [
    0.3333333333333293,
    -0.19999999999876483,
    0.14285714272503466,
    -0.11111110405462356,
    0.09090887133436507,
    -0.0769187620504483,
    0.06661073137387531,
    -0.058335701337905735,
    0.049768779946159324,
    -0.036531572744216916,
    0.016285820115365782,
];

/// `atan2(y, x)` in (−π, π] (as libm's, signed zeros included), without libm: one
/// division and a polynomial, about a third of the time of glibc's `atan2`.
///
/// With `(a, b) = (|x|, |y|)` the angle `atan(b/a)` ∈ [0, π/2] is `base + atan(t)` with
/// `|t| ≤ tan(π/8)`:
///
/// ```text
/// b ≤ a tan(π/8):   base = 0,    t = b/a
/// a ≤ b tan(π/8):   base = π/2,  t = −a/b
/// otherwise:        base = π/4,  t = (b − a)/(b + a)      (atan t = atan(b/a) − π/4)
/// ```
///
/// and `atan(t)` is fdlibm's minimax polynomial (`ATAN_COEF`); `x < 0` maps the angle
/// to `π − angle`, `y < 0` to its negative. In f64 the result is within 1 ulp of glibc's
/// (correctly rounded) `atan2`, so within 4.5e-16 rad; in f32 within 2 ulp of f32
/// (`tests/fast_trig.rs` asserts 2 ulp in both). Both zero, or an infinite or NaN input,
/// is handed to libm.
#[inline]
pub fn atan2_fast<T: Float>(y: T, x: T) -> T {
    let (a, b) = (x.abs(), y.abs());
    let m = a + b;
    if !(m > T::zero() && m.is_finite()) {
        return atan2_libm(y, x);
    }
    let k: T = c(TAN_PI_8);
    let (t, hi, lo) = if b <= k * a {
        (b / a, T::zero(), T::zero())
    } else if a <= k * b {
        (-a / b, c::<T>(PIO2_HI), c::<T>(PIO2_LO))
    } else {
        ((b - a) / (b + a), c::<T>(PIO4_HI), c::<T>(PIO4_LO))
    };
    let z = t * t;
    let w = z * z;
    let ac = |i: usize| c::<T>(ATAN_COEF[i]);
    // odd and even coefficients as two polynomials in w = t⁴ (fdlibm's split), each by
    // Estrin's scheme in w, w² and w⁴ (three levels of products where Horner has five)
    let (w2, w4) = (w * w, w * w * (w * w));
    let s1 = z * ((ac(0) + w * ac(2)) + w2 * (ac(4) + w * ac(6)) + w4 * (ac(8) + w * ac(10)));
    let s2 = w * ((ac(1) + w * ac(3)) + w2 * (ac(5) + w * ac(7)) + w4 * ac(9));
    // base + atan t = hi − ((t (s1 + s2) − lo) − t)
    let mut angle = hi - ((t * (s1 + s2) - lo) - t);
    if x.is_sign_negative() {
        angle = c::<T>(PI_HI) - (angle - c::<T>(PI_LO));
    }
    if y.is_sign_negative() { -angle } else { angle }
}

/// libm's `atan2`, for the inputs [`atan2_fast`] does not take (off the hot path).
#[cold]
#[inline(never)]
fn atan2_libm<T: Float>(y: T, x: T) -> T {
    y.atan2(x)
}

/// `asin(s)` in [−π/2, π/2] as [`atan2_fast`]`(s, √(1 − s²))`, the cosine's square taken as
/// `(1 − s)(1 + s)` for `|s| ≥ ½` (where `1 − s` is exact, so it keeps its relative accuracy
/// up to `|s| = 1`) and as `1 − s·s` below (one rounding less than the product of two
/// rounded factors); within 2 ulp of libm's `asin` in f64 (3 in f32; `tests/fast_trig.rs`);
/// NaN for `|s| > 1`, as libm's.
#[inline]
pub fn asin_fast<T: Float>(s: T) -> T {
    let c2 = if s.abs() < c::<T>(0.5) {
        T::one() - s * s
    } else {
        (T::one() - s) * (T::one() + s)
    };
    atan2_fast(s, c2.sqrt())
}

/// ZYX Euler angles of `q` (`R = Rz(ψ) Ry(θ) Rx(φ)`, eq. (4)): the angles of
/// [`euler_from_quaternion`] (to rounding), from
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
fn euler_zyx_gimbal<T: Float>(q: &UnitQuaternion<T>, r20: T) -> Euler<T> {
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
