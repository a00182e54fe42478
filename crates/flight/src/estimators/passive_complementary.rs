//! `passive-complementary` and `passive-complementary-bias`: the paper's
//! eq. (19), Mahony's complementary filter on SO(3) (paper refs. \[2\], \[4\], \[6\]).
//!
//! # The paper's eq. (19) and its typo
//! The paper prints
//! `Ṙ̂ = R̂ (Ω̄ + ω_corr)× − ω_bias)×`, with unbalanced parentheses and the bias
//! subtracted outside the skew operator. Mahony et al. (IEEE TAC 2008, eq. 13/32)
//! write the filter, which this module implements, as
//!
//! ```text
//! Ṙ̂ = R̂ (Ω̄ − b̂ + ω_corr)×
//! ω_corr = λ1 (N̄ × R̂ᵀ N^I) + λ2 (ā × R̂ᵀ g^I/g0)         (vectors normalized)
//! ḃ̂ = −λi ω_corr                                         (bias variant only)
//! ```
//!
//! with `R̂ = Sᵀ` body-to-world. Every vector in `ω_corr` is a **unit** vector
//! (Mahony's convention): the measured down `ā/|ā| = −acc/|acc|` (the paper's
//! sign, flipped from the specific force at entry) against the predicted
//! `R̂ᵀ e_D`, and the measured north against `R̂ᵀ N^I`, `N^I = [1, 0, 0]`.
//! Taken literally (ā in m/s², g^I/g0 unit), λ2 would be multiplied by g0;
//! the paper's λ2 = 0.6 next to λ1 = 0.5 reads as unit vectors.
//!
//! The north reading is the horizontal part of the compass/magnetometer
//! relative to the **estimated** down (a 2-axis compass is completed under the
//! horizontal-field assumption, see [`crate::calibration`]); as both north
//! vectors are then normal to the estimated down, the compass corrects only
//! the heading and never roll and pitch (Mahony's recommendation; a real field's
//! dip does not leak into the tilt).
//!
//! # Discretization
//! The sample at `t_k` drives the step `t_{k−1} → t_k`, and its accelerometer and
//! compass are taken at `t_k`. So the gyro step is made first (exactly, for a rate
//! held constant over the sample), `q⁻ = q ⊗ exp(½ (Ω̄ − b̂) dt)`; `ω_corr` is
//! computed from `q⁻` and the new vectors; then `q ← q⁻ ⊗ exp(½ ω_corr dt)`,
//! renormalized (a first-order split of `Ṙ̂ = R̂ (Ω̄ − b̂ + ω_corr)×`; comparing the
//! new vectors with the old attitude would lag by one gyro step);
//! the bias by forward Euler, clamped to ±[`Params::bias_max`] per axis
//! (anti-windup). Gains λ are per second (rad/s of correction per unit of
//! cross product), so the filter's behaviour does not depend on the sample rate.
//!
//! The paper's gains give a lightly damped bias loop (`s² + λ2 s + λi`: ω_n ≈ 2.2
//! rad/s, ζ ≈ 0.13); the paper itself notes that the bias term increases the
//! noise on φ and θ.
//!
//! # Example
//! ```
//! use hoverlab_flight::estimators::passive_complementary::{Params, PassiveComplementary, PassiveComplementaryBias};
//! use hoverlab_flight::{AttitudeEstimator, ImuSample, MagReading};
//! use nalgebra::Vector3;
//!
//! let mut f = PassiveComplementary::new(Params::<f64>::default());   // λ1 = 0.5, λ2 = 0.6
//! assert_eq!(f.name(), "passive-complementary");
//! assert_eq!(PassiveComplementaryBias::<f64>::paper().name(), "passive-complementary-bias");
//! let s = ImuSample::new(0.01, Vector3::zeros(), Vector3::new(0.0, 0.0, -9.81))
//!     .with_mag(MagReading::Mag3(Vector3::new(1.0, 0.0, 0.0)));
//! for _ in 0..100 { f.update(&s); }
//! assert!(f.estimate().q_body_to_world.angle() < 1e-9);
//! ```

use crate::calibration::{MagUnusable, down_from_acc, horizontal_north_body};
use crate::estimators::{AttitudeEstimator, FilterKind};
use crate::types::{AttitudeEstimate, EstimateFlags, Float, Health, ImuSample, c, usable_gyro_step};
use nalgebra::{UnitQuaternion, Vector3};

/// User tuning of [`PassiveComplementary`] and [`PassiveComplementaryBias`]. `Default` = the
/// paper's (`k_bias` and `bias_max` are used by [`PassiveComplementaryBias`] only).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
#[cfg_attr(feature = "serde", serde(bound(deserialize = "T: Float + serde::Deserialize<'de>")))]
pub struct Params<T> {
    /// λ1, compass gain (1/s). Default 0.5 (paper).
    pub k_mag: T,
    /// λ2, accelerometer gain (1/s). Default 0.6 (paper).
    pub k_acc: T,
    /// λi, bias integral gain (1/s). Default 5 (paper).
    pub k_bias: T,
    /// Largest bias estimate per axis (rad/s), anti-windup. Default 0.35 (≈ 20 °/s).
    pub bias_max: T,
}

impl<T: Float> Default for Params<T> {
    fn default() -> Self {
        Self {
            k_mag: c(0.5),
            k_acc: c(0.6),
            k_bias: c(5.0),
            bias_max: c(0.35),
        }
    }
}

/// Everything that evolves.
#[derive(Clone, Copy, Debug, PartialEq)]
struct State<T: Float> {
    q_body_to_world: UnitQuaternion<T>,
    /// bias estimate (rad/s); fixed (from `initialize`) without the bias term
    gyro_bias: Vector3<T>,
    /// time since the last fused compass reading (s)
    since_mag: T,
    flags: EstimateFlags,
    health: Health,
}

/// The passive complementary filter, eq. (19) (see the module docs); `BIAS` adds the
/// bias term. Use the aliases [`PassiveComplementary`] and [`PassiveComplementaryBias`].
#[derive(Clone, Debug, PartialEq)]
pub struct PassiveComplementaryFilter<T: Float, const BIAS: bool> {
    params: Params<T>,
    state: State<T>,
}

/// `passive-complementary`: eq. (19) without the bias term (a bias given to `initialize`
/// is a fixed correction).
pub type PassiveComplementary<T> = PassiveComplementaryFilter<T, false>;
/// `passive-complementary-bias`: eq. (19) with the bias term `ḃ̂ = −λi ω_corr`.
pub type PassiveComplementaryBias<T> = PassiveComplementaryFilter<T, true>;

impl<T: Float, const BIAS: bool> PassiveComplementaryFilter<T, BIAS> {
    /// A filter with these parameters, at the identity attitude.
    pub fn new(params: Params<T>) -> Self {
        Self {
            params,
            state: Self::initial_state(),
        }
    }
    /// With the paper's gains (λ1 = 0.5, λ2 = 0.6, λi = 5).
    pub fn paper() -> Self {
        Self::new(Params::default())
    }
    /// The parameters.
    pub fn params(&self) -> &Params<T> {
        &self.params
    }
    /// Which of the two filters this is.
    pub fn kind(&self) -> FilterKind {
        if BIAS {
            FilterKind::PassiveComplementaryBias
        } else {
            FilterKind::PassiveComplementary
        }
    }

    fn initial_state() -> State<T> {
        State {
            q_body_to_world: UnitQuaternion::identity(),
            gyro_bias: Vector3::zeros(),
            since_mag: T::max_value().unwrap_or_else(|| c(1e30)),
            flags: EstimateFlags::default(),
            health: Health::default(),
        }
    }
}

impl<T: Float, const BIAS: bool> AttitudeEstimator<T> for PassiveComplementaryFilter<T, BIAS> {
    fn name(&self) -> &'static str {
        self.kind().name()
    }

    fn update(&mut self, sample: &ImuSample<T>) -> AttitudeEstimate<T> {
        let st = &mut self.state;
        st.flags = EstimateFlags::default();
        let dt = sample.dt;
        if !usable_gyro_step(sample) {
            st.flags.gyr_rejected = true;
            st.flags.acc_rejected = true;
            st.flags.mag_rejected = true;
            st.health.skipped_gyr += 1;
            return self.estimate();
        }
        let p = &self.params;
        // gyro step t_{k−1} → t_k first: the accelerometer and compass of this
        // sample are taken at t_k, so they are compared with the attitude at t_k
        let q_pred = st.q_body_to_world * UnitQuaternion::from_scaled_axis((sample.gyr_body - st.gyro_bias) * dt);
        let r_t = q_pred.inverse();
        // predicted down and north in the body frame, R̂ᵀ e_D and R̂ᵀ N^I
        let down_est = r_t * Vector3::z();
        let north_est = r_t * Vector3::x();
        let mut corr = Vector3::zeros();
        match down_from_acc(&sample.acc_body) {
            Some(down_meas) => corr += down_meas.cross(&down_est) * p.k_acc,
            None => {
                st.flags.acc_rejected = true;
                st.health.skipped_acc += 1;
            }
        }
        match horizontal_north_body(&sample.mag, &down_est) {
            Ok(north_meas) => {
                corr += north_meas.cross(&north_est) * p.k_mag;
                st.since_mag = T::zero();
            }
            Err(why) => {
                st.flags.mag_rejected = true;
                match why {
                    MagUnusable::Absent => {}
                    MagUnusable::Invalid => st.health.skipped_mag += 1,
                    MagUnusable::Degenerate => st.health.gated_mag += 1,
                }
                st.since_mag += dt;
            }
        }
        // the correction over the same step: q ← q ⊗ exp(½ (Ω̄ − b̂) dt) ⊗ exp(½ ω_corr dt)
        let q = q_pred * UnitQuaternion::from_scaled_axis(corr * dt);
        st.q_body_to_world = UnitQuaternion::new_normalize(q.into_inner());
        if BIAS {
            let b = st.gyro_bias - corr * (p.k_bias * dt);
            st.gyro_bias = b.map(|v| v.max(-p.bias_max).min(p.bias_max));
        }
        self.estimate()
    }

    fn estimate(&self) -> AttitudeEstimate<T> {
        let st = &self.state;
        AttitudeEstimate {
            q_body_to_world: st.q_body_to_world,
            euler_states: None,
            gyro_bias: if BIAS { Some(st.gyro_bias) } else { None },
            attitude_std: None,
            rates_body: None,
            heading_observable: st.since_mag <= c(super::common::HEADING_OBSERVABLE_TIMEOUT),
            flags: st.flags,
        }
    }

    /// Sets the attitude and the bias (the estimate's start for the bias
    /// variant, a fixed correction otherwise: the paper's initialization routine).
    fn initialize(&mut self, q_body_to_world: UnitQuaternion<T>, gyro_bias: Vector3<T>) {
        self.state.q_body_to_world = q_body_to_world;
        self.state.gyro_bias = gyro_bias;
    }

    fn reset(&mut self) {
        self.state = Self::initial_state();
    }

    fn health(&self) -> Health {
        self.state.health
    }
}
