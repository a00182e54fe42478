//! Compass / magnetometer, paper eq. (9)–(10).
//!
//! - Two-axis compass (the paper's HMC6352, eq. 10): the horizontal field in the
//!   body's x, y axes ignoring tilt ("valid only near hover"):
//!   `N̄ = h (cos(ψ − δ), −sin(ψ − δ)) + b_m + μ_m`, with `h`, `δ` the horizontal
//!   magnitude and declination of `compass.field_ned` (h = 1, δ = 0 for the paper's
//!   N^I = (1, 0, 0), giving eq. 10 exactly). The noise is applied to the heading:
//!   `ψ + n`, `n ~ N(0, PSD · fs)` with the paper's 0.125 deg²/Hz.
//! - Three-axis magnetometer: `m = S f^I + b_m + μ_m` (eq. 9 for any field `f^I`,
//!   dip included), per-axis noise std `|f| σ_ψ` (the same angular noise).
//!
//! `b_m` is the constant hard-iron bias of the vehicle file; it is deterministic and
//! stays when noise is off. Soft iron is neglected, as in the paper.

use super::noise::{SensorStream, sensor_rng, standard_normal, white_noise_std};
use crate::params::{Compass, CompassMode};
use hoverlab_flight::MagReading;
use hoverlab_flight::attitude::euler_from_quaternion;
use nalgebra::{UnitQuaternion, Vector3};
use rand_chacha::ChaCha20Rng;

/// Paper eq. (10) without bias and noise, for heading `yaw_rad` and a world field:
/// `h (cos(ψ − δ), −sin(ψ − δ))`, `h = |f_xy|`, `δ = atan2(f_E, f_N)`.
///
/// # Example
/// ```
/// use hoverlab_model::sensors::compass::compass2_model;
/// let (x, y) = compass2_model(0.3, &[1.0, 0.0, 0.0]);
/// assert!((x - 0.3f64.cos()).abs() < 1e-15 && (y + 0.3f64.sin()).abs() < 1e-15);
/// ```
pub fn compass2_model(yaw_rad: f64, field_ned: &[f64; 3]) -> (f64, f64) {
    let h = field_ned[0].hypot(field_ned[1]);
    let decl = field_ned[1].atan2(field_ned[0]);
    let a = yaw_rad - decl;
    (h * a.cos(), -h * a.sin())
}

/// Paper eq. (9) for any world field: the field in the body frame, `S f^I`.
pub fn mag3_model(q_body_to_world: &UnitQuaternion<f64>, field_ned: &[f64; 3]) -> Vector3<f64> {
    q_body_to_world.inverse_transform_vector(&Vector3::from(*field_ned))
}

/// A compass or magnetometer with its own random stream.
#[derive(Clone, Debug)]
pub struct CompassSensor {
    /// Two-axis (paper) or three-axis.
    pub mode: CompassMode,
    /// World field (any unit).
    pub field_ned: [f64; 3],
    /// Hard-iron bias b_m, body (unit of the field).
    pub hard_iron_bias: Vector3<f64>,
    /// Heading noise std per sample (rad).
    pub heading_noise_std_rad: f64,
    noise: bool,
    rng: ChaCha20Rng,
}

impl CompassSensor {
    /// A compass sampled at `rate_hz`.
    pub fn new(p: &Compass, rate_hz: f64, noise: bool, seed: u64, trial: u64) -> Self {
        CompassSensor {
            mode: p.mode,
            field_ned: p.field_ned,
            hard_iron_bias: Vector3::from(p.hard_iron_bias),
            heading_noise_std_rad: white_noise_std(p.heading_noise_psd_deg2_hz, rate_hz).to_radians(),
            noise,
            rng: sensor_rng(seed, trial, SensorStream::Compass),
        }
    }

    /// One sample.
    pub fn measure(&mut self, q_body_to_world: &UnitQuaternion<f64>) -> MagReading<f64> {
        let std = if self.noise { self.heading_noise_std_rad } else { 0.0 };
        let b = self.hard_iron_bias;
        match self.mode {
            CompassMode::TwoAxis => {
                let n = if self.noise {
                    std * standard_normal(&mut self.rng)
                } else {
                    0.0
                };
                let yaw = euler_from_quaternion(q_body_to_world).yaw;
                let (x, y) = compass2_model(yaw + n, &self.field_ned);
                MagReading::Compass2 { x: x + b.x, y: y + b.y }
            }
            CompassMode::ThreeAxis => {
                let m = mag3_model(q_body_to_world, &self.field_ned);
                let s = std * Vector3::from(self.field_ned).norm();
                let rng = &mut self.rng;
                let mu = if self.noise {
                    Vector3::from_fn(|_, _| s * standard_normal(rng))
                } else {
                    Vector3::zeros()
                };
                MagReading::Mag3(m + b + mu)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::Vehicle;
    use hoverlab_flight::attitude::wrap_pi;

    #[test]
    fn heading_noise_variance_is_psd_times_rate() {
        let mut p = Vehicle::default().compass;
        p.hard_iron_bias = [0.0; 3];
        let fs = 100.0;
        let mut c = CompassSensor::new(&p, fs, true, 9, 4);
        let yaw = 1.0;
        let q = UnitQuaternion::from_euler_angles(0.0, 0.0, yaw);
        let n = 100_000;
        let (mut s, mut s2) = (0.0, 0.0);
        for _ in 0..n {
            let MagReading::Compass2 { x, y } = c.measure(&q) else {
                panic!("two-axis mode gives Compass2")
            };
            let e = wrap_pi((-y).atan2(x) - yaw).to_degrees();
            s += e;
            s2 += e * e;
        }
        let m = s / n as f64;
        let var = s2 / n as f64 - m * m;
        let expect = 0.125 * fs;
        println!("compass heading var {var:.4} deg² expected {expect}");
        assert!((var / expect - 1.0).abs() < 0.05, "{var} vs {expect}");
    }

    #[test]
    fn three_axis_noise_variance_is_field_norm_times_heading_std() {
        let mut p = Vehicle::default().compass;
        p.mode = CompassMode::ThreeAxis;
        p.field_ned = [0.34, 0.0, 0.94];
        p.hard_iron_bias = [0.0; 3];
        let fs = 50.0;
        let mut c = CompassSensor::new(&p, fs, true, 9, 5);
        let q = UnitQuaternion::from_euler_angles(0.2, 0.1, -0.7);
        let truth = mag3_model(&q, &p.field_ned);
        let n = 100_000;
        let mut s2 = Vector3::zeros();
        for _ in 0..n {
            let MagReading::Mag3(m) = c.measure(&q) else {
                panic!("three-axis mode gives Mag3")
            };
            let e = m - truth;
            s2 += e.component_mul(&e);
        }
        let expect = 0.125 * fs * 1f64.to_radians().powi(2) * (0.34f64.powi(2) + 0.94f64.powi(2));
        for i in 0..3 {
            let var = s2[i] / n as f64;
            assert!((var / expect - 1.0).abs() < 0.05, "axis {i}: {var} vs {expect}");
        }
    }

    #[test]
    fn level_compass_is_eq10_plus_hard_iron() {
        let p = Vehicle::default().compass;
        let mut c = CompassSensor::new(&p, 100.0, false, 0, 0);
        let q = UnitQuaternion::from_euler_angles(0.0, 0.0, -2.0);
        let MagReading::Compass2 { x, y } = c.measure(&q) else {
            panic!("two-axis")
        };
        assert!((x - ((-2f64).cos() + 0.02)).abs() < 1e-12);
        assert!((y - (-(-2f64).sin() - 0.01)).abs() < 1e-12);
    }

    #[test]
    fn three_axis_matches_eq9() {
        // eq. (9) printed in the paper, for N^I = (1, 0, 0)
        let (phi, theta, psi) = (0.3f64, -0.4f64, 1.1f64);
        let q = UnitQuaternion::from_euler_angles(phi, theta, psi);
        let m = mag3_model(&q, &[1.0, 0.0, 0.0]);
        let eq9 = Vector3::new(
            theta.cos() * psi.cos(),
            psi.cos() * phi.sin() * theta.sin() - phi.cos() * psi.sin(),
            psi.cos() * phi.cos() * theta.sin() + phi.sin() * psi.sin(),
        );
        assert!((m - eq9).norm() < 1e-14, "{m} vs {eq9}");
    }

    #[test]
    fn declination_shifts_the_heading() {
        let f = [10f64.to_radians().cos(), 10f64.to_radians().sin(), 0.5];
        let (x, y) = compass2_model(10f64.to_radians(), &f);
        assert!((x - 1.0).abs() < 1e-12 && y.abs() < 1e-12);
    }
}
