//! Madgwick's gradient-descent orientation filter (S. Madgwick, "An efficient
//! orientation filter for inertial and inertial/magnetic sensor arrays", 2010),
//! a baseline to compare the other estimators against.
//!
//! # Algorithm (Madgwick 2010, eq. 25–44)
//! Madgwick writes `q` for "the earth frame relative to the sensor", and maps an
//! earth vector into the sensor frame as `q* ⊗ d ⊗ q`; that is exactly our
//! body-to-world `q` (`v_body = q* ⊗ v_world ⊗ q`), so his formulas hold as
//! written. His gravity reference is `d = (0, 0, 1)` matched against the
//! normalized accelerometer reading; our world z points **down**, so the
//! matching body vector is the gravity direction, minus the specific force:
//! `s = −a/|a|` (the sign flip happens at the entry, never in the data).
//!
//! ```text
//! f_g(q) = Rᵀ(q) e_D − s                     (3)
//! f_b(q) = Rᵀ(q) (b_x, 0, b_z) − m/|m|       (3)   b: the field seen through q, flattened onto x–z
//! ∇ = J_gᵀ f_g + J_bᵀ f_b                    (4)
//! q̇ = ½ q ⊗ (0, ω) − β ∇/|∇|
//! q ← normalize(q + q̇ dt)
//! ```
//!
//! The two terms are applied one after the other: first the gyro over
//! `t_{k−1} → t_k`, then the gradient step evaluated at that prediction with the
//! directions measured at `t_k` (evaluating it at the previous estimate would lag
//! by one gyro step).
//!
//! `J_g`, `J_b` are Madgwick's eq. (26) and (32) (derivatives of `f` with respect
//! to the four quaternion components). With no magnetometer only `f_g` is used;
//! a 2-axis compass is turned into a 3-axis direction first (a horizontal north
//! at the estimated tilt and the compass's heading, [`crate::calibration::compass_north_body`]).
//! Madgwick's filter does not estimate the gyro bias.
//!
//! # Example
//! ```
//! use hoverlab_flight::estimators::madgwick::{Madgwick, Params};
//! use hoverlab_flight::{AttitudeEstimator, ImuSample, MagReading};
//! use nalgebra::Vector3;
//!
//! let mut f = Madgwick::new(Params::<f64>::default());
//! let s = ImuSample::new(0.01, Vector3::zeros(), Vector3::new(0.0, 0.0, -9.81))
//!     .with_mag(MagReading::Mag3(Vector3::new(0.5, 0.0, 0.8)));
//! let est = f.update(&s);
//! assert!(est.q_body_to_world.angle() < 1e-9);
//! ```

use super::AttitudeEstimator;
use super::common::{Screened, screen};
use crate::calibration::{attitude_from_acc_mag, compass_north_body};
use crate::types::{AttitudeEstimate, EstimateFlags, Float, Health, ImuSample, MagReading, c};
use nalgebra::{Matrix3x4, Quaternion, UnitQuaternion, Vector3, Vector4};

/// The tuning of [`Madgwick`].
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
#[cfg_attr(feature = "serde", serde(bound(deserialize = "T: Float + serde::Deserialize<'de>")))]
pub struct Params<T> {
    /// β (rad/s): the rate at which the gradient step turns the estimate; Madgwick
    /// sets it to `√(3/4) ω̃` for a gyro error `ω̃`. Default 0.1 (his own default; about 6.6 °/s).
    pub beta: T,
}

impl<T: Float> Default for Params<T> {
    fn default() -> Self {
        Self { beta: c(0.1) }
    }
}

/// Everything of [`Madgwick`] that evolves.
#[derive(Clone, Copy, Debug, PartialEq)]
struct State<T: Float> {
    q: UnitQuaternion<T>,
    initialized: bool,
    heading_observable: bool,
    flags: EstimateFlags,
    health: Health,
}

/// Madgwick's gradient-descent filter (see the module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct Madgwick<T: Float> {
    params: Params<T>,
    state: State<T>,
}

impl<T: Float> Madgwick<T> {
    /// A filter with the given tuning; it initializes itself (TRIAD) from its first sample.
    pub fn new(params: Params<T>) -> Self {
        Self {
            params,
            state: Self::initial_state(UnitQuaternion::identity(), false),
        }
    }

    /// The tuning.
    pub fn params(&self) -> &Params<T> {
        &self.params
    }

    fn initial_state(q: UnitQuaternion<T>, initialized: bool) -> State<T> {
        State {
            q,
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
            gyro_bias: None,
            attitude_std: None,
            rates_body: None,
            heading_observable: st.heading_observable,
            flags: st.flags,
        }
    }
}

/// Madgwick's gravity objective and its Jacobian (his eq. 25–26, `d = (0, 0, 1)` = our down),
/// for the unit body-frame gravity direction `s`.
#[rustfmt::skip]
pub fn gravity_objective<T: Float>(q: &Quaternion<T>, s: &Vector3<T>) -> (Vector3<T>, Matrix3x4<T>) {
    let (q0, q1, q2, q3) = (q.w, q.i, q.j, q.k);
    let two: T = c(2.0);
    let four: T = c(4.0);
    let half: T = c(0.5);
    let f = Vector3::new(
        two * (q1 * q3 - q0 * q2) - s.x,
        two * (q0 * q1 + q2 * q3) - s.y,
        two * (half - q1 * q1 - q2 * q2) - s.z,
    );
    let j = Matrix3x4::new(
        -two * q2,  two * q3, -two * q0, two * q1,
         two * q1,  two * q0,  two * q3, two * q2,
        T::zero(), -four * q1, -four * q2, T::zero(),
    );
    (f, j)
}

/// Madgwick's field objective and its Jacobian (his eq. 29–32) for the reference
/// `(b_x, 0, b_z)` and the unit body-frame field `m`.
#[rustfmt::skip]
pub fn field_objective<T: Float>(q: &Quaternion<T>, bx: T, bz: T, m: &Vector3<T>) -> (Vector3<T>, Matrix3x4<T>) {
    let (q0, q1, q2, q3) = (q.w, q.i, q.j, q.k);
    let two: T = c(2.0);
    let four: T = c(4.0);
    let half: T = c(0.5);
    let f = Vector3::new(
        two * bx * (half - q2 * q2 - q3 * q3) + two * bz * (q1 * q3 - q0 * q2) - m.x,
        two * bx * (q1 * q2 - q0 * q3) + two * bz * (q0 * q1 + q2 * q3) - m.y,
        two * bx * (q0 * q2 + q1 * q3) + two * bz * (half - q1 * q1 - q2 * q2) - m.z,
    );
    let j = Matrix3x4::new(
        -two * bz * q2,                  two * bz * q3,                  -four * bx * q2 - two * bz * q0, -four * bx * q3 + two * bz * q1,
        -two * bx * q3 + two * bz * q1,  two * bx * q2 + two * bz * q0,   two * bx * q1 + two * bz * q3,  -two * bx * q0 + two * bz * q2,
         two * bx * q2,                  two * bx * q3 - four * bz * q1,  two * bx * q0 - four * bz * q2,  two * bx * q1,
    );
    (f, j)
}

impl<T: Float> AttitudeEstimator<T> for Madgwick<T> {
    fn name(&self) -> &'static str {
        "madgwick"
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
                self.state = Self::initial_state(q, true);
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

        // predict with the gyro over t_{k−1} → t_k (q + ½ q ⊗ (0, ω) dt), then take the gradient
        // step at the prediction with the directions measured at t_k
        let q0 = self.state.q.into_inner();
        let q_pred = UnitQuaternion::new_normalize(q0 + q0 * Quaternion::from_imag(sample.gyr_body) * (dt * c(0.5)));
        let q = q_pred.into_inner();
        let mut q_new = q;
        flags.acc_rejected = !acc_ok;
        flags.mag_rejected = true;
        if acc_ok {
            let s = -sample.acc_body.normalize();
            let (fg, jg) = gravity_objective(&q, &s);
            let mut grad: Vector4<T> = jg.transpose() * fg;
            let m_body = match (sample.mag, mag_ok) {
                (MagReading::Mag3(m), Some(true)) => Some(m.normalize()),
                (MagReading::Compass2 { x, y }, Some(true)) => compass_north_body(&q_pred, x, y),
                _ => None,
            };
            if let Some(m) = m_body {
                // the field seen through q, flattened onto the x–z plane (his eq. 45–46)
                let h = q_pred * m;
                let bx = (h.x * h.x + h.y * h.y).sqrt();
                let (fb, jb) = field_objective(&q, bx, h.z, &m);
                grad += jb.transpose() * fb;
                flags.mag_rejected = false;
            }
            let n = grad.norm();
            if n > c::<T>(1e-12) {
                // grad is [w, x, y, z]
                q_new -= Quaternion::new(grad[0], grad[1], grad[2], grad[3]) * (self.params.beta * dt / n);
            }
        }
        self.state.q = UnitQuaternion::new_normalize(q_new);
        // the heading is observable exactly while this sample's field was fused (no field, an
        // invalid one, or no accelerometer to fuse it with: not observable)
        self.state.heading_observable = !flags.mag_rejected;
        self.state.flags = flags;
        self.output()
    }

    fn estimate(&self) -> AttitudeEstimate<T> {
        self.output()
    }

    /// Madgwick's filter has no bias state: `gyro_bias` is ignored.
    fn initialize(&mut self, q_body_to_world: UnitQuaternion<T>, _gyro_bias: Vector3<T>) {
        let health = self.state.health;
        self.state = Self::initial_state(q_body_to_world, true);
        self.state.health = health;
    }

    fn reset(&mut self) {
        self.state = Self::initial_state(UnitQuaternion::identity(), false);
    }

    fn health(&self) -> Health {
        self.state.health
    }
}
