//! A thrust-priority mixer: when a motor command leaves the PWM range, the yaw
//! demand is given up first, then the collective thrust is shifted, and only then
//! are roll and pitch scaled down.
//!
//! The control law (`control`, `integral`) computes the four PWM deviations
//! `δu = u − PWM₀` directly. The mixer reads them in the vehicle's own axes with
//! the input matrix of the linear model (paper eq. 13b / 24b, rows Ẇ, Ṗ, Q̇, Ṙ):
//! `v = M δu` = (vertical, roll, pitch, yaw accelerations), so each axis's share of
//! `δu` is `M⁻¹ (v_a e_a)`. Desaturation, in order of what is given up (the
//! priorities of PX4's multirotor mixer, `MultirotorMixer::mix_airmode_disabled`,
//! where yaw is reduced first and thrust is shifted to keep the attitude torques):
//!
//! 1. yaw: `v_ψ` is scaled by the largest `α ∈ [0, 1]` that keeps every motor in
//!    range (closed form, per motor);
//! 2. thrust: if the roll-pitch-thrust command is still out of range, it is
//!    shifted along the pure-thrust direction `M⁻¹ e_W` (no torque) by the smallest
//!    amount that brings every motor in;
//! 3. roll and pitch: if no thrust fits the roll-pitch command, it is scaled by the
//!    largest factor that fits (then shifted as in 2).
//!
//! Each step records which axis it limited ([`MixOutput::limited`]) so that an
//! integrator can stop integrating into that axis (conditional integration,
//! `integral`).
//!
//! # Example
//! ```
//! use hoverlab_flight::mixer::ThrustPriorityMixer;
//! use hoverlab_flight::control::PwmLimits;
//! use nalgebra::SMatrix;
//! // eq. (13b)'s rows W', P', Q', R' (per µs)
//! let m = SMatrix::<f64, 4, 4>::from_row_slice(&[
//!     -0.0307, -0.0310, -0.0421, -0.0307,
//!     0.0, 1.0851, 0.0, -1.0743,
//!     1.0742, 0.0, -1.4713, 0.0,
//!     0.0483, -0.0488, 0.0661, -0.0483,
//! ]);
//! let mixer = ThrustPriorityMixer::new(m, PwmLimits::paper()).unwrap();
//! let pwm0 = [1254.2, 1250.0, 1265.9, 1322.9];
//! // in range: unchanged
//! let out = mixer.mix(&pwm0, &[10.0, -5.0, 3.0, 2.0]);
//! assert_eq!(out.limited, [false; 4]);
//! ```

use crate::control::PwmLimits;
use crate::types::Float;
use nalgebra::{SMatrix, SVector};

/// Axis indices of the mixer (`v = M δu`).
pub mod axis {
    /// vertical (collective thrust), Ẇ
    pub const THRUST: usize = 0;
    /// roll, Ṗ
    pub const ROLL: usize = 1;
    /// pitch, Q̇
    pub const PITCH: usize = 2;
    /// yaw, Ṙ
    pub const YAW: usize = 3;
}

/// Why a mixer could not be built.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MixerError {
    /// The axis matrix M is singular or not finite.
    SingularAxes,
    /// The PWM limits are not finite with `min < max`.
    InvalidLimits,
}

impl core::fmt::Display for MixerError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::SingularAxes => {
                f.write_str("the mixer's axis matrix (rows W', P', Q', R' of B) is singular or not finite")
            }
            Self::InvalidLimits => f.write_str("PWM limits must be finite with pwm_min_us < pwm_max_us"),
        }
    }
}

impl core::error::Error for MixerError {}

/// What the mixer did to one command.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MixOutput<T> {
    /// The PWM (µs) per motor, within the limits (not quantized).
    pub pwm_us: [T; 4],
    /// Per axis ([`axis`]): the axis's demand was reduced or shifted.
    pub limited: [bool; 4],
    /// Per axis: the demand in axis units (`v = M δu`) before desaturation.
    pub demand: [T; 4],
}

/// The mixer (module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ThrustPriorityMixer<T: Float> {
    m: SMatrix<T, 4, 4>,
    m_inv: SMatrix<T, 4, 4>,
    limits: PwmLimits<T>,
}

impl<T: Float> ThrustPriorityMixer<T> {
    /// A mixer from the axis matrix `M` (rows Ẇ, Ṗ, Q̇, Ṙ of the input matrix B,
    /// per µs) and the PWM limits.
    ///
    /// # Errors
    /// [`MixerError`] for a singular or non-finite `M`, or bad limits.
    pub fn new(m: SMatrix<T, 4, 4>, limits: PwmLimits<T>) -> Result<Self, MixerError> {
        if !limits.is_valid() {
            return Err(MixerError::InvalidLimits);
        }
        if !m.iter().all(|v| v.is_finite()) {
            return Err(MixerError::SingularAxes);
        }
        let m_inv = m.try_inverse().ok_or(MixerError::SingularAxes)?;
        if !m_inv.iter().all(|v| v.is_finite()) {
            return Err(MixerError::SingularAxes);
        }
        Ok(Self { m, m_inv, limits })
    }

    /// The axis matrix M.
    pub fn axes(&self) -> &SMatrix<T, 4, 4> {
        &self.m
    }

    /// The axis demand `v = M δu` of a PWM deviation.
    pub fn demand(&self, delta_pwm_us: &[T; 4]) -> [T; 4] {
        (self.m * SVector::from(*delta_pwm_us)).into()
    }

    /// Desaturate `PWM₀ + δu` (module docs). A non-finite `δu` is returned as it
    /// is for the caller's own check (the control law holds PWM₀ then).
    pub fn mix(&self, pwm0_us: &[T; 4], delta_pwm_us: &[T; 4]) -> MixOutput<T> {
        let lo = self.limits.pwm_min_us;
        let hi = self.limits.pwm_max_us;
        let du = SVector::from(*delta_pwm_us);
        let v = self.m * du;
        let mut out = MixOutput {
            pwm_us: core::array::from_fn(|i| pwm0_us[i] + du[i]),
            limited: [false; 4],
            demand: v.into(),
        };
        let in_range = |p: &[T; 4]| p.iter().all(|x| *x >= lo && *x <= hi);
        if !du.iter().all(|x| x.is_finite()) || in_range(&out.pwm_us) {
            return out;
        }
        let share = |a: usize| -> SVector<T, 4> { self.m_inv.column(a) * v[a] };
        let yaw = share(axis::YAW);
        let thrust = share(axis::THRUST);
        let attitude = share(axis::ROLL) + share(axis::PITCH);
        let base: [T; 4] = core::array::from_fn(|i| pwm0_us[i] + thrust[i] + attitude[i]);
        // 1. the largest α in [0, 1] with lo ≤ base + α yaw ≤ hi on every motor
        let mut alpha = T::one();
        for i in 0..4 {
            let y = yaw[i];
            if y > T::zero() && base[i] + y > hi {
                alpha = alpha.min(((hi - base[i]) / y).max(T::zero()));
            } else if y < T::zero() && base[i] + y < lo {
                alpha = alpha.min(((lo - base[i]) / y).max(T::zero()));
            }
        }
        out.limited[axis::YAW] = alpha < T::one();
        let p: [T; 4] = core::array::from_fn(|i| base[i] + alpha * yaw[i]);
        if in_range(&p) {
            out.pwm_us = p;
            return out;
        }
        // 2. shift along the pure-thrust direction t = M⁻¹ e_thrust (every motor
        //    the same sign): the smallest |s| with lo ≤ p + s t ≤ hi (yaw is 0 here)
        out.limited[axis::THRUST] = true;
        let t: SVector<T, 4> = self.m_inv.column(axis::THRUST).into_owned();
        if let Some(s) = shift_into_range(&p, &t, lo, hi) {
            out.pwm_us = core::array::from_fn(|i| p[i] + s * t[i]);
            return out;
        }
        // 3. the roll-pitch command does not fit at any thrust: the largest scale
        //    k ∈ [0, 1] of it that fits (bisection), thrust shifted as in 2.
        out.limited[axis::ROLL] = true;
        out.limited[axis::PITCH] = true;
        let at = |k: T| -> [T; 4] { core::array::from_fn(|i| pwm0_us[i] + thrust[i] + k * attitude[i]) };
        let (mut k_lo, mut k_hi) = (T::zero(), T::one());
        let half = T::one() / (T::one() + T::one());
        for _ in 0..40 {
            let k = (k_lo + k_hi) * half;
            if shift_into_range(&at(k), &t, lo, hi).is_some() {
                k_lo = k;
            } else {
                k_hi = k;
            }
        }
        let p = at(k_lo);
        let s = shift_into_range(&p, &t, lo, hi).unwrap_or(T::zero());
        out.pwm_us = core::array::from_fn(|i| (p[i] + s * t[i]).max(lo).min(hi));
        out
    }
}

/// The shift `s` of smallest magnitude with `lo ≤ p_i + s t_i ≤ hi` for every motor,
/// if one exists (`t_i ≠ 0`).
fn shift_into_range<T: Float>(p: &[T; 4], t: &SVector<T, 4>, lo: T, hi: T) -> Option<T> {
    let (mut s_min, mut s_max) = (T::min_value()?, T::max_value()?);
    for i in 0..4 {
        if t[i] == T::zero() {
            if p[i] < lo || p[i] > hi {
                return None;
            }
            continue;
        }
        let (a, b) = ((lo - p[i]) / t[i], (hi - p[i]) / t[i]);
        s_min = s_min.max(a.min(b));
        s_max = s_max.min(a.max(b));
    }
    if s_min > s_max {
        return None;
    }
    Some(if s_min > T::zero() {
        s_min
    } else if s_max < T::zero() {
        s_max
    } else {
        T::zero()
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const PWM0: [f64; 4] = [1254.2, 1250.0, 1265.9, 1322.9];

    fn m() -> SMatrix<f64, 4, 4> {
        SMatrix::<f64, 4, 4>::from_row_slice(&[
            -0.0307, -0.0310, -0.0421, -0.0307, 0.0, 1.0851, 0.0, -1.0743, 1.0742, 0.0, -1.4713, 0.0, 0.0483, -0.0488,
            0.0661, -0.0483,
        ])
    }

    fn mixer() -> ThrustPriorityMixer<f64> {
        ThrustPriorityMixer::new(m(), PwmLimits::paper()).unwrap()
    }

    /// The axis demand of a PWM command (relative to PWM₀).
    fn delivered(pwm: &[f64; 4]) -> [f64; 4] {
        mixer().demand(&core::array::from_fn(|i| pwm[i] - PWM0[i]))
    }

    #[test]
    fn yaw_is_given_up_before_thrust() {
        // Full climb (every motor +700 µs → near 2000) with a large yaw demand.
        let mx = mixer();
        let climb = m().try_inverse().unwrap() * SVector::from([-0.0307 * 4.0 * 700.0, 0.0, 0.0, 0.0]);
        let yaw = m().try_inverse().unwrap() * SVector::from([0.0, 0.0, 0.0, 30.0]);
        let du: [f64; 4] = (climb + yaw).into();
        let out = mx.mix(&PWM0, &du);
        assert!(out.limited[axis::YAW] && !out.limited[axis::THRUST], "{out:?}");
        let v = delivered(&out.pwm_us);
        let want = out.demand;
        // thrust kept exactly, roll and pitch untouched, yaw reduced but same sign
        assert!(
            (v[0] - want[0]).abs() < 1e-9 && v[1].abs() < 1e-9 && v[2].abs() < 1e-9,
            "{v:?}"
        );
        assert!(v[3] > 0.0 && v[3] < want[3], "{v:?} {want:?}");
        assert!(out.pwm_us.iter().all(|p| *p >= 1000.0 && *p <= 2000.0 + 1e-9));
        // some motor sits exactly at the limit (α is the largest that fits)
        assert!(out.pwm_us.iter().any(|p| (p - 2000.0).abs() < 1e-9));
    }

    #[test]
    fn thrust_is_shifted_when_yaw_alone_cannot_fix_it() {
        // A climb beyond the range with a roll demand: yaw is 0, thrust is shifted, roll kept.
        let mx = mixer();
        let inv = m().try_inverse().unwrap();
        let du: [f64; 4] = (inv * SVector::from([-0.0307 * 4.0 * 900.0, 40.0, 0.0, 0.0])).into();
        let out = mx.mix(&PWM0, &du);
        assert!(out.limited[axis::THRUST] && !out.limited[axis::ROLL]);
        let v = delivered(&out.pwm_us);
        assert!((v[1] - 40.0).abs() < 1e-9, "roll kept: {v:?}");
        assert!(v[0] > out.demand[0], "less climb than asked (W' is negative up): {v:?}");
        let max = out.pwm_us.iter().cloned().fold(f64::MIN, f64::max);
        assert!((max - 2000.0).abs() < 1e-9 && out.pwm_us.iter().all(|p| *p >= 1000.0));
    }

    #[test]
    fn an_impossible_attitude_demand_is_scaled_into_range() {
        let mx = mixer();
        let inv = m().try_inverse().unwrap();
        let du: [f64; 4] = (inv * SVector::from([0.0, 2000.0, 0.0, 0.0])).into();
        let out = mx.mix(&PWM0, &du);
        assert!(out.limited[axis::ROLL]);
        assert!(out.pwm_us.iter().all(|p| *p >= 1000.0 && *p <= 2000.0));
        let v = delivered(&out.pwm_us);
        assert!(v[1] > 0.0);
    }

    #[test]
    fn in_range_commands_pass_unchanged_and_bad_inputs_are_refused() {
        let out = mixer().mix(&PWM0, &[1.0, 2.0, 3.0, 4.0]);
        assert_eq!(out.pwm_us, [1255.2, 1252.0, 1268.9, 1326.9]);
        assert_eq!(out.limited, [false; 4]);
        assert_eq!(
            ThrustPriorityMixer::new(SMatrix::<f64, 4, 4>::zeros(), PwmLimits::paper()),
            Err(MixerError::SingularAxes)
        );
        let bad = PwmLimits {
            pwm_min_us: 1500.0,
            pwm_max_us: 1500.0,
        };
        assert_eq!(ThrustPriorityMixer::new(m(), bad), Err(MixerError::InvalidLimits));
    }
}
