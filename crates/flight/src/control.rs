//! The LQR control law of the vehicle (paper sections III-A and IV-B):
//!
//! ```text
//! u = PWM₀ − K (x − x_ref)        (µs), then quantized to integer µs and clamped to [pwm_min, pwm_max]
//! ```
//!
//! `K` is `4 x N` (`N = 12` for the full-state LQR, `N = 8` for the attitude
//! and height DLQR), designed on the linear model about hover by
//! `hoverlab_design` (`u = −K x` there, `x` the deviation from hover). The
//! quantizer is the paper's: its PWM driver takes integer microseconds
//! (section II-D). The same code runs in simulation (`f64`) and on a board (`f32`).
//!
//! Error conventions ([`error12`], [`error8`]):
//! * the yaw error `ψ − ψ_ref` is wrapped to (−π, π], so a reference at
//!   +179° seen from −179° is 2° away, not 358°;
//! * the 12-state gain is designed at ψ = 0, so the position error is
//!   expressed in the yaw-aligned frame: the NED error `(X − X_ref, Y − Y_ref)`
//!   rotated by −ψ (docs/paper-gaps.md). U, V, W are body-frame already.
//!
//! A non-finite state or reference gives a non-finite command: that motor is
//! then held at its quantized PWM₀ and [`PwmCommand::invalid`] is raised.
//!
//! # Example
//! ```
//! use hoverlab_flight::control::{LqrLaw, PwmLimits};
//! use nalgebra::{SMatrix, SVector};
//! // A gain of 10 µs per unit of the first state on every motor.
//! let k = SMatrix::<f64, 4, 2>::from_fn(|_, j| if j == 0 { 10.0 } else { 0.0 });
//! let law = LqrLaw::new(k, [1254.2, 1250.0, 1265.9, 1322.9], PwmLimits::paper()).unwrap();
//! let cmd = law.command(&SVector::from([0.5, 0.0]), &SVector::zeros());
//! assert_eq!(cmd.pwm_us, [1249.0, 1245.0, 1261.0, 1318.0]); // PWM₀ − 5, rounded
//! assert_eq!(cmd.to_u16(), [1249, 1245, 1261, 1318]);
//! ```

use crate::types::{Float, c};
use nalgebra::{SMatrix, SVector};

/// Indices of the 12-state vector `[U, V, W, P, Q, R, X, Y, Z, φ, θ, ψ]` (paper eq. 13).
pub mod state12 {
    /// body forward velocity U (m/s)
    pub const U: usize = 0;
    /// body right velocity V (m/s)
    pub const V: usize = 1;
    /// body down velocity W (m/s)
    pub const W: usize = 2;
    /// roll rate P (rad/s)
    pub const P: usize = 3;
    /// pitch rate Q (rad/s)
    pub const Q: usize = 4;
    /// yaw rate R (rad/s)
    pub const R: usize = 5;
    /// north position X (m)
    pub const X: usize = 6;
    /// east position Y (m)
    pub const Y: usize = 7;
    /// down position Z (m); height is −Z
    pub const Z: usize = 8;
    /// roll φ (rad)
    pub const PHI: usize = 9;
    /// pitch θ (rad)
    pub const THETA: usize = 10;
    /// yaw ψ (rad)
    pub const PSI: usize = 11;
    /// number of states
    pub const LEN: usize = 12;
    /// names, in order
    pub const NAMES: [&str; LEN] = ["U", "V", "W", "P", "Q", "R", "X", "Y", "Z", "phi", "theta", "psi"];
}

/// Indices of the 8-state vector `[W, P, Q, R, Z, φ, θ, ψ]` (paper eq. 24).
pub mod state8 {
    /// body down velocity W (m/s)
    pub const W: usize = 0;
    /// roll rate P (rad/s)
    pub const P: usize = 1;
    /// pitch rate Q (rad/s)
    pub const Q: usize = 2;
    /// yaw rate R (rad/s)
    pub const R: usize = 3;
    /// down position Z (m); height is −Z
    pub const Z: usize = 4;
    /// roll φ (rad)
    pub const PHI: usize = 5;
    /// pitch θ (rad)
    pub const THETA: usize = 6;
    /// yaw ψ (rad)
    pub const PSI: usize = 7;
    /// number of states
    pub const LEN: usize = 8;
    /// names, in order
    pub const NAMES: [&str; LEN] = ["W", "P", "Q", "R", "Z", "phi", "theta", "psi"];
    /// Where each of the 8 states sits in the 12-state vector.
    pub const IN_12: [usize; LEN] = [
        super::state12::W,
        super::state12::P,
        super::state12::Q,
        super::state12::R,
        super::state12::Z,
        super::state12::PHI,
        super::state12::THETA,
        super::state12::PSI,
    ];
}

/// The PWM pulse range (µs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PwmLimits<T> {
    /// Shortest pulse (µs). Paper: 1000.
    pub pwm_min_us: T,
    /// Longest pulse (µs). Paper: 2000.
    pub pwm_max_us: T,
}

impl<T: Float> PwmLimits<T> {
    /// The paper's 1000–2000 µs.
    pub fn paper() -> Self {
        Self {
            pwm_min_us: c(1000.0),
            pwm_max_us: c(2000.0),
        }
    }

    /// Finite, with `pwm_min_us < pwm_max_us`.
    pub fn is_valid(&self) -> bool {
        self.pwm_min_us.is_finite() && self.pwm_max_us.is_finite() && self.pwm_min_us < self.pwm_max_us
    }
}

/// Why a control law could not be built.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum ControlError {
    /// The PWM limits are not finite or `pwm_min_us ≥ pwm_max_us`.
    InvalidLimits,
    /// The gain K has a non-finite entry.
    NonFiniteGain,
    /// An operating point PWM₀ is not finite.
    NonFiniteOperatingPoint,
}

impl core::fmt::Display for ControlError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::InvalidLimits => f.write_str("PWM limits must be finite with pwm_min_us < pwm_max_us"),
            Self::NonFiniteGain => f.write_str("the LQR gain K has a non-finite entry"),
            Self::NonFiniteOperatingPoint => f.write_str("the operating point PWM0 has a non-finite entry"),
        }
    }
}

impl core::error::Error for ControlError {}

/// One command to the four motors.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PwmCommand<T> {
    /// Pulse widths (µs), integer-valued, within the limits. Motors M1 front,
    /// M2 left, M3 rear, M4 right.
    pub pwm_us: [T; 4],
    /// Per motor: the unquantized command was outside the limits and was clamped.
    pub saturated: [bool; 4],
    /// A motor's command was not finite (bad state or reference): it holds PWM₀.
    pub invalid: bool,
}

impl<T: Float> PwmCommand<T> {
    /// The pulse widths as integers (µs), as a PWM driver takes them.
    pub fn to_u16(&self) -> [u16; 4] {
        // The values are integer-valued and within the limits, so the cast is exact.
        self.pwm_us
            .map(|p| nalgebra::try_convert::<T, f64>(p).unwrap_or(0.0) as u16)
    }
}

/// `u = PWM₀ − K e`, quantized and clamped; `e = x − x_ref` (module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LqrLaw<T: Float, const N: usize> {
    gain: SMatrix<T, 4, N>,
    pwm0_us: SVector<T, 4>,
    limits: PwmLimits<T>,
}

impl<T: Float, const N: usize> LqrLaw<T, N> {
    /// A control law from its gain K (µs per state unit), the operating point
    /// PWM₀ (µs, per motor) and the PWM limits.
    ///
    /// # Errors
    /// [`ControlError`] for non-finite K or PWM₀, or limits not `min < max`.
    pub fn new(gain: SMatrix<T, 4, N>, pwm0_us: [T; 4], limits: PwmLimits<T>) -> Result<Self, ControlError> {
        if !limits.is_valid() {
            return Err(ControlError::InvalidLimits);
        }
        if !gain.iter().all(|k| k.is_finite()) {
            return Err(ControlError::NonFiniteGain);
        }
        if !pwm0_us.iter().all(|p| p.is_finite()) {
            return Err(ControlError::NonFiniteOperatingPoint);
        }
        Ok(Self {
            gain,
            pwm0_us: SVector::from(pwm0_us),
            limits,
        })
    }

    /// The gain K.
    pub fn gain(&self) -> &SMatrix<T, 4, N> {
        &self.gain
    }

    /// The operating point PWM₀ (µs).
    pub fn pwm0_us(&self) -> [T; 4] {
        self.pwm0_us.into()
    }

    /// The PWM limits.
    pub fn limits(&self) -> PwmLimits<T> {
        self.limits
    }

    /// The unquantized, unclamped command `PWM₀ − K e` (µs), for analysis.
    pub fn continuous_command(&self, error: &SVector<T, N>) -> SVector<T, 4> {
        self.pwm0_us - self.gain * error
    }

    /// The command for a state error `e = x − x_ref` already formed by the
    /// caller (for example by [`error12`] or [`error8`]).
    pub fn command_from_error(&self, error: &SVector<T, N>) -> PwmCommand<T> {
        let u = self.continuous_command(error);
        let mut cmd = PwmCommand {
            pwm_us: [T::zero(); 4],
            saturated: [false; 4],
            invalid: false,
        };
        for i in 0..4 {
            let (v, hold) = if u[i].is_finite() {
                (u[i], false)
            } else {
                (self.pwm0_us[i], true)
            };
            cmd.invalid |= hold;
            // Quantizer (integer µs), then the limits, which are applied to the
            // rounded value so the result stays integer only if the limits are.
            let q = v.round();
            let lo = self.limits.pwm_min_us.ceil();
            let hi = self.limits.pwm_max_us.floor();
            cmd.saturated[i] = !hold && (q < lo || q > hi);
            cmd.pwm_us[i] = if q < lo {
                lo
            } else if q > hi {
                hi
            } else {
                q
            };
        }
        cmd
    }

    /// The command for state `x` and reference `x_ref`, with `e = x − x_ref`
    /// taken component by component (no yaw wrapping; see [`error12`], [`error8`]).
    pub fn command(&self, x: &SVector<T, N>, x_ref: &SVector<T, N>) -> PwmCommand<T> {
        self.command_from_error(&(x - x_ref))
    }
}

/// An angle (rad) wrapped to (−π, π].
pub fn wrap_angle<T: Float>(a: T) -> T {
    let two_pi = T::two_pi();
    let mut w = a - two_pi * ((a + T::pi()) / two_pi).floor();
    // now in [−π, π); move −π to +π
    if w <= -T::pi() {
        w += two_pi;
    }
    w
}

/// The 12-state error for the LQR: `x − x_ref`, yaw error wrapped, the
/// position error rotated into the yaw-aligned frame of the current ψ (module docs):
/// ```text
/// [e_X; e_Y] = Rz(−ψ) [X − X_ref; Y − Y_ref] = [[cos ψ, sin ψ], [−sin ψ, cos ψ]] [ΔX; ΔY]
/// ```
pub fn error12<T: Float>(x: &SVector<T, 12>, x_ref: &SVector<T, 12>) -> SVector<T, 12> {
    use state12::*;
    let mut e = x - x_ref;
    let (s, co) = x[PSI].sin_cos();
    let (dx, dy) = (e[X], e[Y]);
    e[X] = co * dx + s * dy;
    e[Y] = -s * dx + co * dy;
    e[PSI] = wrap_angle(e[PSI]);
    e
}

/// The 8-state error for the DLQR: `x − x_ref` with the yaw error wrapped.
pub fn error8<T: Float>(x: &SVector<T, 8>, x_ref: &SVector<T, 8>) -> SVector<T, 8> {
    let mut e = x - x_ref;
    e[state8::PSI] = wrap_angle(e[state8::PSI]);
    e
}

/// The 8 states of a 12-state vector (paper section IV-B: W, P, Q, R, Z, φ, θ, ψ).
pub fn select8<T: Float>(x12: &SVector<T, 12>) -> SVector<T, 8> {
    SVector::<T, 8>::from_fn(|i, _| x12[state8::IN_12[i]])
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    const PWM0: [f64; 4] = [1254.2, 1250.0, 1265.9, 1322.9];

    fn law12(k: SMatrix<f64, 4, 12>) -> LqrLaw<f64, 12> {
        LqrLaw::new(k, PWM0, PwmLimits::paper()).unwrap()
    }

    #[test]
    fn at_the_reference_the_command_is_the_quantized_operating_point() {
        let k = SMatrix::<f64, 4, 12>::from_fn(|i, j| (i as f64 + 1.0) * (j as f64 - 5.5));
        let x = SVector::<f64, 12>::from_fn(|i, _| 0.1 * i as f64);
        let cmd = law12(k).command(&x, &x);
        assert_eq!(cmd.pwm_us, [1254.0, 1250.0, 1266.0, 1323.0]);
        assert_eq!(cmd.saturated, [false; 4]);
        assert!(!cmd.invalid);
    }

    #[test]
    fn command_is_pwm0_minus_k_times_error_rounded_to_integer_us() {
        let k = SMatrix::<f64, 4, 12>::from_fn(|i, j| 3.0 * (i as f64 - 1.5) + 0.7 * j as f64);
        let x = SVector::<f64, 12>::from_fn(|i, _| 0.01 * (i as f64 - 6.0));
        let x_ref = SVector::<f64, 12>::from_fn(|i, _| if i == 8 { -1.0 } else { 0.0 });
        let law = law12(k);
        let u = SVector::from(PWM0) - k * (x - x_ref);
        let cmd = law.command(&x, &x_ref);
        for i in 0..4 {
            assert_eq!(cmd.pwm_us[i], u[i].round(), "motor {i}");
            assert!((cmd.pwm_us[i] - u[i]).abs() <= 0.5);
        }
        assert_relative_eq!(law.continuous_command(&(x - x_ref)), u, epsilon = 1e-12);
    }

    #[test]
    fn commands_beyond_the_limits_are_clamped_and_flagged() {
        let mut k = SMatrix::<f64, 4, 8>::zeros();
        k[(0, state8::Z)] = 1000.0; // Z below ref (too high): motor 1 slows
        k[(1, state8::Z)] = -1000.0;
        let law = LqrLaw::new(k, PWM0, PwmLimits::paper()).unwrap();
        let mut x = SVector::<f64, 8>::zeros();
        x[state8::Z] = 1.0;
        let cmd = law.command(&x, &SVector::zeros());
        assert_eq!(cmd.pwm_us[0], 1000.0);
        assert_eq!(cmd.pwm_us[1], 2000.0);
        assert_eq!(cmd.saturated, [true, true, false, false]);
        assert_eq!(cmd.to_u16(), [1000, 2000, 1266, 1323]);
    }

    #[test]
    fn a_nan_state_holds_the_operating_point_and_is_flagged() {
        let k = SMatrix::<f64, 4, 8>::from_element(1.0);
        let law = LqrLaw::new(k, PWM0, PwmLimits::paper()).unwrap();
        let mut x = SVector::<f64, 8>::zeros();
        x[3] = f64::NAN;
        let cmd = law.command(&x, &SVector::zeros());
        assert!(cmd.invalid);
        assert_eq!(cmd.pwm_us, [1254.0, 1250.0, 1266.0, 1323.0]);
    }

    #[test]
    fn invalid_parameters_are_refused() {
        let k = SMatrix::<f64, 4, 8>::zeros();
        let bad = PwmLimits {
            pwm_min_us: 2000.0,
            pwm_max_us: 1000.0,
        };
        assert_eq!(LqrLaw::new(k, PWM0, bad), Err(ControlError::InvalidLimits));
        let mut kn = k;
        kn[(2, 2)] = f64::INFINITY;
        assert_eq!(
            LqrLaw::new(kn, PWM0, PwmLimits::paper()),
            Err(ControlError::NonFiniteGain)
        );
        assert_eq!(
            LqrLaw::new(k, [f64::NAN, 0.0, 0.0, 0.0], PwmLimits::paper()),
            Err(ControlError::NonFiniteOperatingPoint)
        );
    }

    #[test]
    fn f32_gives_the_same_command_as_f64() {
        let k = SMatrix::<f64, 4, 8>::from_fn(|i, j| 10.0 * (i as f64 - j as f64));
        let x = SVector::<f64, 8>::from_fn(|i, _| 0.03 * i as f64);
        let c64 = LqrLaw::new(k, PWM0, PwmLimits::paper())
            .unwrap()
            .command(&x, &SVector::zeros());
        let k32 = k.map(|v| v as f32);
        let pwm0_32 = PWM0.map(|v| v as f32);
        let x32 = x.map(|v| v as f32);
        let c32 = LqrLaw::new(k32, pwm0_32, PwmLimits::paper())
            .unwrap()
            .command(&x32, &SVector::zeros());
        assert_eq!(c64.to_u16(), c32.to_u16());
    }

    #[test]
    fn yaw_error_is_wrapped() {
        let mut x = SVector::<f64, 8>::zeros();
        let mut r = SVector::<f64, 8>::zeros();
        x[state8::PSI] = -179f64.to_radians();
        r[state8::PSI] = 179f64.to_radians();
        assert_relative_eq!(error8(&x, &r)[state8::PSI], 2f64.to_radians(), epsilon = 1e-12);
        for a in [
            -10.0,
            -3.2,
            -core::f64::consts::PI,
            0.0,
            1.0,
            core::f64::consts::PI,
            7.0,
        ] {
            let w = wrap_angle(a);
            assert!(w > -core::f64::consts::PI && w <= core::f64::consts::PI, "{a} -> {w}");
            assert_relative_eq!(w.sin(), a.sin(), epsilon = 1e-12);
            assert_relative_eq!(w.cos(), a.cos(), epsilon = 1e-12);
        }
    }

    #[test]
    fn position_error_is_in_the_yaw_aligned_frame() {
        // Heading east (ψ = 90°), the reference 1 m north: it is 1 m to the left
        // (body −y), so e = x − x_ref has e_Y = +1 (we are right of it), e_X = 0.
        let mut x = SVector::<f64, 12>::zeros();
        x[state12::PSI] = core::f64::consts::FRAC_PI_2;
        let mut r = SVector::<f64, 12>::zeros();
        r[state12::X] = 1.0;
        r[state12::PSI] = core::f64::consts::FRAC_PI_2;
        let e = error12(&x, &r);
        assert_relative_eq!(e[state12::X], 0.0, epsilon = 1e-12);
        assert_relative_eq!(e[state12::Y], 1.0, epsilon = 1e-12);
        // At ψ = 0 nothing is rotated.
        let mut x0 = SVector::<f64, 12>::from_fn(|i, _| 0.1 * i as f64);
        x0[state12::PSI] = 0.0;
        assert_relative_eq!(
            error12(&x0, &r),
            {
                let mut d = x0 - r;
                d[state12::PSI] = wrap_angle(d[state12::PSI]);
                d
            },
            epsilon = 1e-12
        );
    }

    #[test]
    fn select8_picks_w_p_q_r_z_and_the_angles() {
        let x = SVector::<f64, 12>::from_fn(|i, _| i as f64);
        let s = select8(&x);
        assert_eq!(s.as_slice(), &[2.0, 3.0, 4.0, 5.0, 8.0, 9.0, 10.0, 11.0]);
    }
}
