//! The LQI control law: the LQR of `control` with integral action on chosen
//! states (height and yaw; X and Y too when the position loop is on), anti-windup,
//! and optionally the thrust-priority mixer of [`crate::mixer`].
//!
//! ```text
//! u_k   = PWM₀ − Kx e_k − Ki ξ_k                 e = x − x_ref (control::error8 / error12)
//! ξ_k+1 = ξ_k + Ts · C e_k                       (forward-rectangle accumulator)
//! ```
//!
//! `[Kx Ki]` is the DLQR of the zero-order-hold model augmented with exactly this
//! accumulator (`hoverlab_design::lqi`, after Åström & Wittenmark,
//! "Computer-Controlled Systems", 1997, section 11.4), so the design and the law
//! agree sample for sample.
//!
//! **Anti-windup: conditional integration** (also called clamping; K. J. Åström,
//! T. Hägglund, "Advanced PID Control", ISA 2006, section 3.5; Y. Peng, D. Vrančić,
//! R. Hanus, "Anti-windup, bumpless, and conditioned transfer techniques for PID
//! controllers", IEEE Control Systems Magazine 16(4):48–57, 1996). An accumulator
//! is frozen on a tick when the command is saturated and its increment would push
//! the command further into the saturation:
//! - with the mixer: accumulator `j` is frozen when, for an axis the mixer had to
//!   limit (thrust, roll, pitch or yaw; [`crate::mixer::MixOutput::limited`]), the
//!   increment's effect on that axis `M (−Ki[:, j] Ts e_j)` has the sign of the axis
//!   demand;
//! - without it (each motor clamped on its own): when a clamped motor's share of the
//!   increment points past its limit.
//!
//! [`AntiWindup::None`] keeps integrating whatever the actuators do (the windup
//! the tests measure).
//!
//! A non-finite error holds PWM₀ on every motor, raises [`LqiCommand::invalid`] and
//! leaves the accumulators unchanged.

use crate::control::PwmLimits;
use crate::mixer::{MixOutput, ThrustPriorityMixer};
use crate::types::Float;
use nalgebra::{SMatrix, SVector};

/// How the accumulators behave while the command is saturated (module docs).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum AntiWindup {
    /// conditional integration: an accumulator that would deepen a saturation is frozen
    #[default]
    Conditional,
    /// integrate always (no anti-windup; for comparison)
    None,
}

/// Why an LQI law could not be built.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LqiError {
    /// A gain, PWM₀ or the period is not finite (or the period is not > 0).
    NonFinite,
    /// An integrated index is outside the state.
    BadIndex,
    /// The PWM limits are not finite with `min < max`.
    InvalidLimits,
}

impl core::fmt::Display for LqiError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::NonFinite => f.write_str("LQI gains, PWM0 and the period must be finite (period > 0)"),
            Self::BadIndex => f.write_str("an integrated state index is outside the state vector"),
            Self::InvalidLimits => f.write_str("PWM limits must be finite with pwm_min_us < pwm_max_us"),
        }
    }
}

impl core::error::Error for LqiError {}

/// One LQI command.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LqiCommand<T> {
    /// Pulse widths (µs), integer-valued, within the limits (M1 front, M2 left, M3 rear, M4 right).
    pub pwm_us: [T; 4],
    /// Per motor: the unquantized, unmixed command was outside the limits.
    pub saturated: [bool; 4],
    /// Per accumulator: frozen this tick by the anti-windup.
    pub frozen: [bool; 4],
    /// The error was not finite: PWM₀ held, accumulators unchanged.
    pub invalid: bool,
}

/// The LQI law with its accumulators (module docs). `N` states, `P ≤ 4` integrators.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LqiLaw<T: Float, const N: usize, const P: usize> {
    kx: SMatrix<T, 4, N>,
    ki: SMatrix<T, 4, P>,
    integrated: [usize; P],
    ts_s: T,
    pwm0_us: [T; 4],
    limits: PwmLimits<T>,
    mixer: Option<ThrustPriorityMixer<T>>,
    anti_windup: AntiWindup,
    xi: SVector<T, P>,
}

impl<T: Float, const N: usize, const P: usize> LqiLaw<T, N, P> {
    /// A law from the gains `Kx` (4 × N) and `Ki` (4 × P) of `hoverlab_design::lqi`,
    /// the integrated state indices, the control period (s), PWM₀ (µs) and the limits.
    /// No mixer (each motor clamped on its own), conditional integration.
    ///
    /// # Errors
    /// [`LqiError`].
    pub fn new(
        kx: SMatrix<T, 4, N>,
        ki: SMatrix<T, 4, P>,
        integrated: [usize; P],
        ts_s: T,
        pwm0_us: [T; 4],
        limits: PwmLimits<T>,
    ) -> Result<Self, LqiError> {
        if !limits.is_valid() {
            return Err(LqiError::InvalidLimits);
        }
        let finite = kx.iter().chain(ki.iter()).chain(pwm0_us.iter()).all(|v| v.is_finite());
        if !(finite && ts_s.is_finite() && ts_s > T::zero()) {
            return Err(LqiError::NonFinite);
        }
        if P > 4 || integrated.iter().any(|&i| i >= N) {
            return Err(LqiError::BadIndex);
        }
        Ok(Self {
            kx,
            ki,
            integrated,
            ts_s,
            pwm0_us,
            limits,
            mixer: None,
            anti_windup: AntiWindup::Conditional,
            xi: SVector::zeros(),
        })
    }

    /// The same law desaturating through `mixer` (yaw given up first).
    pub fn with_mixer(mut self, mixer: ThrustPriorityMixer<T>) -> Self {
        self.mixer = Some(mixer);
        self
    }

    /// The same law with another anti-windup.
    pub fn with_anti_windup(mut self, aw: AntiWindup) -> Self {
        self.anti_windup = aw;
        self
    }

    /// The accumulators ξ (state unit · s).
    pub fn integrators(&self) -> [T; P] {
        self.xi.into()
    }

    /// Zero the accumulators (bumpless start from hover).
    pub fn reset(&mut self) {
        self.xi = SVector::zeros();
    }

    /// The command for the error `e = x − x_ref`; then the accumulators advance.
    pub fn command_from_error(&mut self, error: &SVector<T, N>) -> LqiCommand<T> {
        let lo = self.limits.pwm_min_us.ceil();
        let hi = self.limits.pwm_max_us.floor();
        let mut cmd = LqiCommand {
            pwm_us: self.pwm0_us.map(|p| p.round().max(lo).min(hi)),
            saturated: [false; 4],
            frozen: [false; 4],
            invalid: false,
        };
        let du = -(self.kx * error) - self.ki * self.xi;
        if !du.iter().all(|v| v.is_finite()) {
            cmd.invalid = true;
            return cmd;
        }
        let du: [T; 4] = du.into();
        let raw: [T; 4] = core::array::from_fn(|i| self.pwm0_us[i] + du[i]);
        cmd.saturated = raw.map(|u| u < self.limits.pwm_min_us || u > self.limits.pwm_max_us);
        let mixed: Option<MixOutput<T>> = self.mixer.as_ref().map(|m| m.mix(&self.pwm0_us, &du));
        let out = mixed.as_ref().map_or(raw, |m| m.pwm_us);
        cmd.pwm_us = out.map(|u| u.round().max(lo).min(hi));
        for j in 0..P {
            let inc = self.ts_s * error[self.integrated[j]];
            let frozen = self.anti_windup == AntiWindup::Conditional && self.deepens(j, inc, &raw, mixed.as_ref());
            cmd.frozen[j] = frozen;
            if !frozen {
                self.xi[j] += inc;
            }
        }
        cmd
    }

    /// Would the increment `inc` of accumulator `j` push the command further into saturation?
    fn deepens(&self, j: usize, inc: T, raw: &[T; 4], mixed: Option<&MixOutput<T>>) -> bool {
        let du_j: SVector<T, 4> = -(self.ki.column(j) * inc);
        match (mixed, &self.mixer) {
            (Some(mo), Some(m)) => {
                let dv = m.demand(&du_j.into());
                (0..4).any(|a| mo.limited[a] && dv[a] * mo.demand[a] > T::zero())
            }
            _ => (0..4).any(|i| {
                (raw[i] > self.limits.pwm_max_us && du_j[i] > T::zero())
                    || (raw[i] < self.limits.pwm_min_us && du_j[i] < T::zero())
            }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const PWM0: [f64; 4] = [1250.0, 1250.0, 1250.0, 1250.0];

    /// A scalar-like test law: one state, one accumulator, the same gain on every motor.
    fn law(aw: AntiWindup) -> LqiLaw<f64, 1, 1> {
        let kx = SMatrix::<f64, 4, 1>::from_element(100.0);
        let ki = SMatrix::<f64, 4, 1>::from_element(50.0);
        LqiLaw::new(kx, ki, [0], 0.02, PWM0, PwmLimits::paper())
            .unwrap()
            .with_anti_windup(aw)
    }

    #[test]
    fn command_is_pwm0_minus_kx_e_minus_ki_xi_then_the_accumulator_advances() {
        let mut l = law(AntiWindup::Conditional);
        let e = SVector::from([0.1]);
        let c1 = l.command_from_error(&e);
        assert_eq!(c1.pwm_us, [1240.0; 4]); // −100·0.1, ξ = 0
        assert!((l.integrators()[0] - 0.002).abs() < 1e-15);
        let c2 = l.command_from_error(&e);
        assert_eq!(c2.pwm_us, [1240.0; 4]); // −10 − 50·0.002 = −10.1 → rounds to 1240
        for _ in 0..98 {
            l.command_from_error(&e);
        }
        assert!((l.integrators()[0] - 0.2).abs() < 1e-12);
        assert_eq!(l.command_from_error(&e).pwm_us, [1230.0; 4]); // −10 − 10
    }

    #[test]
    fn conditional_integration_freezes_while_saturated_and_none_winds_up() {
        let e = SVector::from([-5.0]); // asks +500 µs: 1750, in range at first
        let mut with = law(AntiWindup::Conditional);
        let mut without = law(AntiWindup::None);
        for _ in 0..200 {
            with.command_from_error(&e);
            without.command_from_error(&e);
        }
        // without anti-windup ξ = 200 · 0.02 · (−5) = −20; with it ξ stops where u reaches 2000
        assert!((without.integrators()[0] + 20.0).abs() < 1e-9);
        let xi = with.integrators()[0];
        assert!(xi > -5.1 && xi < -4.9, "ξ = {xi}"); // 1250 + 500 − 50 ξ ≈ 2000 → ξ ≈ −5
        let c = with.command_from_error(&e);
        assert!(c.saturated.iter().all(|s| *s) && c.frozen[0]);
        // an error of the other sign unwinds at once
        let c = with.command_from_error(&SVector::from([1.0]));
        assert!(!c.frozen[0]);
    }

    #[test]
    fn nan_holds_pwm0_and_bad_laws_are_refused() {
        let mut l = law(AntiWindup::Conditional);
        let c = l.command_from_error(&SVector::from([f64::NAN]));
        assert!(c.invalid);
        assert_eq!(c.pwm_us, [1250.0; 4]);
        assert_eq!(l.integrators()[0], 0.0);
        let kx = SMatrix::<f64, 4, 1>::zeros();
        let ki = SMatrix::<f64, 4, 1>::zeros();
        assert_eq!(
            LqiLaw::new(kx, ki, [1], 0.02, PWM0, PwmLimits::paper()).unwrap_err(),
            LqiError::BadIndex
        );
        assert_eq!(
            LqiLaw::new(kx, ki, [0], 0.0, PWM0, PwmLimits::paper()).unwrap_err(),
            LqiError::NonFinite
        );
    }

    #[test]
    fn f32_and_f64_agree() {
        let mut a = law(AntiWindup::Conditional);
        let kx = SMatrix::<f32, 4, 1>::from_element(100.0);
        let ki = SMatrix::<f32, 4, 1>::from_element(50.0);
        let mut b = LqiLaw::new(kx, ki, [0], 0.02f32, [1250.0f32; 4], PwmLimits::paper()).unwrap();
        for k in 0..50 {
            let e = 0.3 * ((k as f64) * 0.2).sin();
            let ca = a.command_from_error(&SVector::from([e]));
            let cb = b.command_from_error(&SVector::from([e as f32]));
            assert_eq!(ca.pwm_us.map(|p| p as i32), cb.pwm_us.map(|p| p as i32));
        }
    }
}
