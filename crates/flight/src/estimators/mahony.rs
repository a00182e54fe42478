//! Mahony's explicit complementary filter (R. Mahony, T. Hamel, J.-M. Pflimlin,
//! "Nonlinear complementary filters on the special orthogonal group", IEEE TAC
//! 2008, eq. 32 "explicit complementary filter with bias correction"), a baseline
//! to compare the other estimators against.
//!
//! # Algorithm
//! With `v̂ᵢ = R̂ᵀ vᵢ⁰` the reference directions predicted in the body frame and
//! `vᵢ` the measured ones (unit):
//!
//! ```text
//! ω_mes = Σ kᵢ vᵢ × v̂ᵢ                         measured × predicted
//! ḃ̂     = −K_i ω_mes
//! q̇     = ½ q ⊗ (0, ω_m − b̂ + K_p ω_mes)
//! ```
//!
//! Gravity: `v = −a/|a|` (the accelerometer reads the specific force; gravity
//! points along world down `e_D`, so `v̂ = R̂ᵀ e_D`). Field: `v = m/|m|`, and the
//! reference is the field seen through the estimate, flattened onto the
//! north–down plane, `b = (√(h_x² + h_y²), 0, h_z)`, `h = R̂ m` (as Mahony's and
//! Madgwick's reference code), so the field's dip needs no calibration. A 2-axis
//! compass is turned into a 3-axis direction first ([`compass_north_body`]).
//! Each step first integrates the gyro exactly over `t_{k−1} → t_k`,
//! `q ← q ⊗ Exp((ω_m − b̂) dt)`, then compares that prediction with the directions
//! measured at `t_k` and applies `q ← q ⊗ Exp(K_p ω_mes dt)` (a predictor–corrector
//! split of the same differential equation: correcting the previous step's
//! estimate with this step's measurement would lag by one gyro step).
//!
//! # Example
//! ```
//! use hoverlab_flight::estimators::mahony::{Mahony, Params};
//! use hoverlab_flight::{AttitudeEstimator, ImuSample, MagReading};
//! use nalgebra::Vector3;
//!
//! let mut f = Mahony::new(Params::<f64>::default());
//! let s = ImuSample::new(0.01, Vector3::zeros(), Vector3::new(0.0, 0.0, -9.81))
//!     .with_mag(MagReading::Mag3(Vector3::new(0.5, 0.0, 0.8)));
//! let est = f.update(&s);
//! assert!(est.q_body_to_world.angle() < 1e-9);
//! ```

use super::AttitudeEstimator;
pub use super::common::mag_valid;
use super::common::{Screened, screen};
use crate::calibration::attitude_from_acc_mag;
pub use crate::calibration::compass_north_body;
use crate::types::{AttitudeEstimate, EstimateFlags, Float, Health, ImuSample, MagReading, c};
use nalgebra::{UnitQuaternion, Vector3};

/// The tuning of [`Mahony`].
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
#[cfg_attr(feature = "serde", serde(bound(deserialize = "T: Float + serde::Deserialize<'de>")))]
pub struct Params<T> {
    /// Proportional gain K_p (rad/s per unit of direction error, i.e. 1/s): the
    /// complementary cut-off. Default 1.0.
    pub kp: T,
    /// Integral (bias) gain K_i (1/s²). Default 0.2; 0 disables bias estimation.
    pub ki: T,
    /// Weight of the accelerometer direction error (–). Default 1.
    pub acc_weight: T,
    /// Weight of the magnetometer direction error (–). Default 1.
    pub mag_weight: T,
    /// The bias estimate is clamped to ± this per axis (rad/s). Default 0.1 (5.7 °/s).
    pub bias_max: T,
}

impl<T: Float> Default for Params<T> {
    fn default() -> Self {
        Self {
            kp: c(1.0),
            ki: c(0.2),
            acc_weight: c(1.0),
            mag_weight: c(1.0),
            bias_max: c(0.1),
        }
    }
}

/// Everything of [`Mahony`] that evolves.
#[derive(Clone, Copy, Debug, PartialEq)]
struct State<T: Float> {
    q: UnitQuaternion<T>,
    bias: Vector3<T>,
    initialized: bool,
    heading_observable: bool,
    flags: EstimateFlags,
    health: Health,
}

/// Mahony's explicit complementary filter with bias (see the module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct Mahony<T: Float> {
    params: Params<T>,
    state: State<T>,
}

impl<T: Float> Mahony<T> {
    /// A filter with the given tuning; it initializes itself (TRIAD) from its first sample.
    pub fn new(params: Params<T>) -> Self {
        Self {
            params,
            state: Self::initial_state(UnitQuaternion::identity(), Vector3::zeros(), false),
        }
    }

    /// The tuning.
    pub fn params(&self) -> &Params<T> {
        &self.params
    }

    fn initial_state(q: UnitQuaternion<T>, bias: Vector3<T>, initialized: bool) -> State<T> {
        State {
            q,
            bias,
            initialized,
            heading_observable: false,
            flags: EstimateFlags::default(),
            health: Health::default(),
        }
    }

    fn output(&self) -> AttitudeEstimate<T> {
        let st = &self.state;
        AttitudeEstimate {
            q_body_to_world: st.q,
            euler_states: None,
            gyro_bias: Some(st.bias),
            attitude_std: None,
            rates_body: None,
            heading_observable: st.heading_observable,
            flags: st.flags,
        }
    }
}

impl<T: Float> AttitudeEstimator<T> for Mahony<T> {
    fn name(&self) -> &'static str {
        "mahony"
    }

    fn update(&mut self, sample: &ImuSample<T>) -> AttitudeEstimate<T> {
        let mut flags = EstimateFlags::default();
        let dt = sample.dt;
        let Screened { gyr_ok, acc_ok, mag_ok } = screen(sample, &mut self.state.health);
        if !gyr_ok {
            self.state.flags = EstimateFlags {
                gyr_rejected: true,
                acc_rejected: true,
                mag_rejected: true,
                ..flags
            };
            return self.output();
        }
        if !self.state.initialized {
            let mut started = false;
            if acc_ok && let Some((q, heading)) = attitude_from_acc_mag(&sample.acc_body, &sample.mag) {
                let health = self.state.health;
                self.state = Self::initial_state(q, Vector3::zeros(), true);
                self.state.health = health;
                self.state.heading_observable = heading;
                started = true;
            }
            self.state.flags = EstimateFlags {
                acc_rejected: !started,
                mag_rejected: true,
                ..flags
            };
            return self.output();
        }

        let p = &self.params;
        let st = &mut self.state;
        // predict with the gyro over t_{k−1} → t_k, then correct with the directions measured at t_k
        st.q *= UnitQuaternion::from_scaled_axis((sample.gyr_body - st.bias) * dt);
        let mut w_mes = Vector3::zeros();
        flags.acc_rejected = !acc_ok;
        flags.mag_rejected = true;
        if acc_ok {
            let v = -sample.acc_body.normalize();
            let v_hat = st.q.inverse_transform_vector(&Vector3::z());
            w_mes += v.cross(&v_hat) * p.acc_weight;
        }
        let m_body = match (sample.mag, mag_ok) {
            (MagReading::Mag3(m), Some(true)) => Some(m.normalize()),
            (MagReading::Compass2 { x, y }, Some(true)) => compass_north_body(&st.q, x, y),
            _ => None,
        };
        if let Some(m) = m_body {
            let h = st.q * m;
            let b = Vector3::new((h.x * h.x + h.y * h.y).sqrt(), T::zero(), h.z);
            let m_hat = st.q.inverse_transform_vector(&b);
            w_mes += m.cross(&m_hat) * p.mag_weight;
            flags.mag_rejected = false;
            st.heading_observable = true;
        } else if mag_ok.is_none() {
            st.heading_observable = false;
        }
        // ḃ̂ = −K_i ω_mes, clamped
        st.bias -= w_mes * (p.ki * dt);
        for i in 0..3 {
            st.bias[i] = st.bias[i].max(-p.bias_max).min(p.bias_max);
        }
        st.q *= UnitQuaternion::from_scaled_axis(w_mes * (p.kp * dt));
        st.q = UnitQuaternion::new_normalize(st.q.into_inner());
        st.flags = flags;
        self.output()
    }

    fn estimate(&self) -> AttitudeEstimate<T> {
        self.output()
    }

    fn initialize(&mut self, q_body_to_world: UnitQuaternion<T>, gyro_bias: Vector3<T>) {
        let health = self.state.health;
        self.state = Self::initial_state(q_body_to_world, gyro_bias, true);
        self.state.health = health;
    }

    fn reset(&mut self) {
        self.state = Self::initial_state(UnitQuaternion::identity(), Vector3::zeros(), false);
    }

    fn health(&self) -> Health {
        self.state.health
    }
}
