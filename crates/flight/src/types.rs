//! The types every estimator shares: one IMU sample in, one attitude estimate out.

use nalgebra::{Matrix3, RealField, UnitQuaternion, Vector3};

/// The float type of the flight code: `f32` on a board, `f64` in simulation.
pub trait Float: RealField + Copy {}
impl<T: RealField + Copy> Float for T {}

/// Convert an `f64` literal into the float type `T` (exact for f64, rounded for f32).
#[inline]
pub fn c<T: Float>(x: f64) -> T {
    nalgebra::convert::<f64, T>(x)
}

/// The magnetic reading of one sample, if any.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum MagReading<T> {
    /// No magnetic sensor in this sample (heading is then gyro-only).
    None,
    /// A 2-axis compass (paper eq. 10, Honeywell HMC6352): the horizontal
    /// body-frame components `x`, `y` of the north direction; level, heading ψ
    /// reads `(cos ψ, −sin ψ)`. Any unit.
    Compass2 {
        /// body x component (forward)
        x: T,
        /// body y component (right)
        y: T,
    },
    /// A 3-axis magnetometer, body frame (FRD), any unit.
    Mag3(Vector3<T>),
}

/// One sample of the sensors, as every estimator takes it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImuSample<T> {
    /// Time since the previous sample (s). The sample at `t_k` drives the step `t_{k−1} → t_k`.
    pub dt: T,
    /// Gyroscope, body frame (rad/s).
    pub gyr_body: Vector3<T>,
    /// Accelerometer **specific force**, body frame (m/s²): `(0, 0, −g)` level at rest.
    pub acc_body: Vector3<T>,
    /// Magnetometer or compass, if the sample has one.
    pub mag: MagReading<T>,
    /// The four PWM commands (µs) in force over this sample (only the linear KF uses them).
    pub pwm_us: Option<[T; 4]>,
}

impl<T: Float> ImuSample<T> {
    /// A sample with gyro and accelerometer only.
    pub fn new(dt: T, gyr_body: Vector3<T>, acc_body: Vector3<T>) -> Self {
        Self {
            dt,
            gyr_body,
            acc_body,
            mag: MagReading::None,
            pwm_us: None,
        }
    }
    /// The same sample with a magnetic reading.
    pub fn with_mag(mut self, mag: MagReading<T>) -> Self {
        self.mag = mag;
        self
    }
    /// The same sample with the PWM commands (µs).
    pub fn with_pwm_us(mut self, pwm_us: [T; 4]) -> Self {
        self.pwm_us = Some(pwm_us);
        self
    }
}

/// ZYX Euler angles (rad): `R = Rz(ψ) Ry(θ) Rx(φ)`.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Euler<T> {
    /// roll φ (rad)
    pub roll: T,
    /// pitch θ (rad)
    pub pitch: T,
    /// yaw ψ (rad)
    pub yaw: T,
}

/// What happened in the last update, sensor by sensor.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct EstimateFlags {
    /// The accelerometer was not used this step (invalid, or gated out).
    pub acc_rejected: bool,
    /// The magnetometer / compass was not used this step (absent, invalid, or gated out).
    pub mag_rejected: bool,
    /// The gyro sample was invalid: the state was held.
    pub gyr_rejected: bool,
    /// An Euler filter was near θ = ±90° and clamped cos θ (paper eq. 6 is singular there).
    pub gimbal_clamped: bool,
    /// A rest detector says the vehicle is still (filters that have one).
    pub at_rest: bool,
    /// A hard-iron offset was taken off the magnetometer reading (`mekf`'s online estimate, once
    /// established).
    pub mag_hard_iron: bool,
    /// A gyro axis read at the end of its range since the last update that fused (`mekf`:
    /// the sensor's full scale, given or learned from a flat top): the attitude the gyro
    /// integrates falls behind the true one, and the reported covariance holds that.
    pub gyr_clipped: bool,
}

/// Counts of what the estimator had to skip since its last reset.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct Health {
    /// samples whose gyro was NaN/inf (state held)
    pub skipped_gyr: u32,
    /// samples whose accelerometer was NaN/inf/zero-norm (not fused)
    pub skipped_acc: u32,
    /// samples whose magnetometer was NaN/inf/zero-norm (not fused)
    pub skipped_mag: u32,
    /// accelerometer samples gated out by a consistency test (valid but not fused)
    pub gated_acc: u32,
    /// magnetometer samples gated out by a consistency test
    pub gated_mag: u32,
    /// steps where an Euler filter clamped cos θ near gimbal lock
    pub gimbal_clamps: u32,
    /// times the magnetic reference was given up and learned again (the field changed for good)
    pub mag_readoptions: u32,
}

impl Health {
    /// Samples with at least one invalid (NaN/inf/zero-norm) reading, counted per sensor.
    pub fn skipped_total(&self) -> u32 {
        self.skipped_gyr + self.skipped_acc + self.skipped_mag
    }
}

/// The attitude estimate after an update.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AttitudeEstimate<T: Float> {
    /// Attitude, body-to-world (NED ← FRD).
    pub q_body_to_world: UnitQuaternion<T>,
    /// The ZYX Euler angles (rad) of the filters that carry them (`ekf`, `ekf-bias`,
    /// `linear-kf`: their states; `dcm`: read off its matrix), exactly as the filter holds them;
    /// `None` for the quaternion filters, whose angles [`AttitudeEstimate::euler`] computes from the
    /// quaternion when asked, so that an update does not pay for angles nobody reads.
    pub euler_states: Option<Euler<T>>,
    /// Estimated gyro bias (rad/s, body), for filters that estimate it.
    pub gyro_bias: Option<Vector3<T>>,
    /// 1-σ of the attitude error (rad) from the filter's covariance, for Kalman
    /// filters: roll/pitch/yaw for the Euler filters, the body-frame rotation
    /// vector for the multiplicative filter.
    pub attitude_std: Option<Vector3<T>>,
    /// Body rates the filter estimates (rad/s), for filters that have them as states (linear KF).
    pub rates_body: Option<Vector3<T>>,
    /// False when heading has no absolute reference (no magnetometer): it is gyro-only.
    pub heading_observable: bool,
    /// What happened in this update.
    pub flags: EstimateFlags,
}

impl<T: Float> AttitudeEstimate<T> {
    /// The attitude as ZYX Euler angles (rad, the paper's eq. (6) convention): the filter's own
    /// ([`AttitudeEstimate::euler_states`]) when it carries them, else from the quaternion
    /// ([`crate::attitude::euler_zyx`], within an ulp of the exact angles).
    pub fn euler(&self) -> Euler<T> {
        self.euler_states
            .unwrap_or_else(|| crate::attitude::euler_zyx(&self.q_body_to_world))
    }
}

/// The covariance of an estimator's attitude error (rad²), in the parametrization of the error
/// the filter carries: what a consistency test (NEES) must compare the true error with.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum AttitudeCovariance<T: Float> {
    /// The error `δθ` of `q_true = q_est ⊗ Exp(δθ)`: a body-frame rotation vector (the
    /// multiplicative filter's error state).
    BodyRotation(Matrix3<T>),
    /// The error of the ZYX Euler angles `(φ, θ, ψ)_true − (φ, θ, ψ)_est`, the yaw difference
    /// wrapped to (−π, π] (the paper's Euler-angle filters, eq. 20–23).
    EulerZyx(Matrix3<T>),
}

impl<T: Float> AttitudeCovariance<T> {
    /// The 3×3 covariance, whatever its parametrization.
    pub fn matrix(&self) -> &Matrix3<T> {
        match self {
            AttitudeCovariance::BodyRotation(p) | AttitudeCovariance::EulerZyx(p) => p,
        }
    }
}

/// The gyro part of a sample is usable when every rate is finite (zero is a valid rate) and
/// `dt` is finite and positive; otherwise the estimators hold their state (crate docs).
pub fn usable_gyro_step<T: Float>(sample: &ImuSample<T>) -> bool {
    sample.gyr_body.iter().all(|x| x.is_finite()) && sample.dt.is_finite() && sample.dt > T::zero()
}

/// A reading is usable when every component is finite and it is not (near) zero.
pub fn usable_vector<T: Float>(v: &Vector3<T>) -> bool {
    v.iter().all(|x| x.is_finite()) && v.norm_squared() > c::<T>(1e-20)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::attitude::euler_from_quaternion;

    fn estimate(q: UnitQuaternion<f64>, euler_states: Option<Euler<f64>>) -> AttitudeEstimate<f64> {
        AttitudeEstimate {
            q_body_to_world: q,
            euler_states,
            gyro_bias: None,
            attitude_std: None,
            rates_body: None,
            heading_observable: true,
            flags: EstimateFlags::default(),
        }
    }

    /// A quaternion filter's angles come from its quaternion (nalgebra's exact conversion as the
    /// witness, at attitudes across the range, both signs of pitch near ±90°); an Euler filter's
    /// are its own, unchanged, even where they differ from the quaternion's (a yaw beyond π).
    #[test]
    fn euler_is_the_quaternion_s_or_the_filter_s_own() {
        for (r, p, y) in [(0.1, -0.2, 3.0), (-2.9, 1.5, -0.7), (3.1, -1.55, 1.0), (0.0, 0.0, 0.0)] {
            let q = UnitQuaternion::from_euler_angles(r, p, y);
            let (want, got) = (euler_from_quaternion(&q), estimate(q, None).euler());
            for (a, b) in [(got.roll, want.roll), (got.pitch, want.pitch), (got.yaw, want.yaw)] {
                assert!((a - b).abs() < 1e-12, "({r}, {p}, {y}): {got:?} vs {want:?}");
            }
        }
        let own = Euler {
            roll: 0.1,
            pitch: 0.2,
            yaw: 4.0,
        };
        let q = UnitQuaternion::from_euler_angles(own.roll, own.pitch, own.yaw);
        assert_eq!(estimate(q, Some(own)).euler(), own);
    }
}
