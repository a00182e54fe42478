//! Accelerometer model, paper eq. (8), in the specific-force convention of docs/conventions.md.
//!
//! The sensor sits at `r` from the centre of mass (paper: (0, 0, −5.2 cm), body).
//! It reads the specific force of its own point, body frame:
//!
//! ```text
//! f = S (P̈^I − g^I)  +  Ω̇ × r  +  Ω × (Ω × r)  +  μ_a
//!     └ centre of mass = F^B/m ┘  └ tangential ┘  └ centripetal ┘
//! ```
//!
//! Level and at rest `f = (0, 0, −g0)`. The paper writes the reading with the
//! opposite sign, `ā = S g^I − a^B` ("reading +g at rest"), and its eq. (8) then
//! keeps `+Ω̇ × r + Ω × (Ω × r)`, which mixes the two conventions; with
//! `ā = −f` the lever-arm terms carry a minus sign (see [`paper_quasi_static_reading`]).
//! `μ_a`: white noise of PSD (m/s²)²/Hz per axis (paper: 0.0932, 0.0885, 0.0302),
//! no bias (paper section II-C-2).

use super::noise::{SensorStream, sensor_rng, standard_normal, white_noise_std};
use crate::params::Accelerometer;
use crate::plant::Kinematics;
use nalgebra::{Matrix3, UnitQuaternion, Vector3};
use rand_chacha::ChaCha20Rng;

/// Specific force at the point `r_body` (m) of the body, paper eq. (8) without noise,
/// specific-force sign: `f_cm + Ω̇ × r + Ω × (Ω × r)` (m/s², body).
pub fn specific_force_at(
    specific_force_cm_body: &Vector3<f64>,
    omega_body: &Vector3<f64>,
    omega_dot_body: &Vector3<f64>,
    r_body: &Vector3<f64>,
) -> Vector3<f64> {
    specific_force_cm_body + omega_dot_body.cross(r_body) + omega_body.cross(&omega_body.cross(r_body))
}

/// The paper's near-hover accelerometer model in the paper's sign (`ā = −f`, reads
/// `+g0` on z level at rest): `ā = S g^I − Ω̇ × r − Ω × (Ω × r)`.
///
/// "Quasi-static": the centre of mass's own acceleration is neglected, as the paper
/// does ("valid only for near hover situations, where the acceleration of the quadrotor
/// due to its movement is not significant"). The full physics, [`specific_force_at`],
/// includes it; with it the tilt terms cancel at first order (a quadrotor without drag
/// cannot sense tilt with its accelerometer alone), which is why the paper's C (13c)
/// only arises from this approximation. Used by [`crate::linearize()`].
pub fn paper_quasi_static_reading(
    s_world_to_body: &Matrix3<f64>,
    g0_m_s2: f64,
    omega_body: &Vector3<f64>,
    omega_dot_body: &Vector3<f64>,
    r_body: &Vector3<f64>,
) -> Vector3<f64> {
    s_world_to_body * Vector3::new(0.0, 0.0, g0_m_s2)
        - omega_dot_body.cross(r_body)
        - omega_body.cross(&omega_body.cross(r_body))
}

/// Which centre-of-mass term the simulated accelerometer uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum AccelModel {
    /// The physics (default): `f_cm = S (P̈^I − g^I) = F^B / m`, the vehicle's own
    /// translational acceleration included. A drag-free quadrotor's accelerometer then
    /// reads about `(0, 0, −T/m)` at any tilt: tilt is only seen through transients.
    #[default]
    Physical,
    /// The paper's near-hover model, eq. (8) as the paper simulates it: gravity only,
    /// `f_cm = −S g^I` (in the specific-force sign), the translational acceleration
    /// neglected. Use it to reproduce the paper's estimator tables.
    QuasiStatic,
}

/// An accelerometer with its own random stream.
#[derive(Clone, Debug)]
pub struct AccelerometerSensor {
    /// Centre-of-mass term (default [`AccelModel::Physical`]).
    pub model: AccelModel,
    /// Position r of the sensor from the centre of mass, body (m).
    pub position_body_m: Vector3<f64>,
    /// Per-axis white-noise std per sample (m/s²).
    pub noise_std_m_s2: Vector3<f64>,
    noise: bool,
    rng: ChaCha20Rng,
}

impl AccelerometerSensor {
    /// An accelerometer sampled at `rate_hz`.
    pub fn new(p: &Accelerometer, rate_hz: f64, noise: bool, seed: u64, trial: u64) -> Self {
        AccelerometerSensor {
            model: AccelModel::Physical,
            position_body_m: Vector3::from(p.position_m),
            noise_std_m_s2: Vector3::from(p.noise_psd_m2_s4_hz.map(|psd| white_noise_std(psd, rate_hz))),
            noise,
            rng: sensor_rng(seed, trial, SensorStream::Accelerometer),
        }
    }

    /// One sample (m/s², body, specific force) at attitude `q_body_to_world`.
    pub fn measure(
        &mut self,
        kin: &Kinematics,
        omega_body: &Vector3<f64>,
        q_body_to_world: &UnitQuaternion<f64>,
    ) -> Vector3<f64> {
        let f_cm = match self.model {
            AccelModel::Physical => kin.specific_force_body,
            AccelModel::QuasiStatic => -q_body_to_world.inverse_transform_vector(&Vector3::new(0.0, 0.0, kin.g0_m_s2)),
        };
        let f = specific_force_at(&f_cm, omega_body, &kin.omega_dot_body, &self.position_body_m);
        if !self.noise {
            return f;
        }
        let std = self.noise_std_m_s2;
        let rng = &mut self.rng;
        f + Vector3::from_fn(|i, _| std[i] * standard_normal(rng))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::Vehicle;

    fn kin(f: Vector3<f64>, wd: Vector3<f64>) -> Kinematics {
        Kinematics {
            specific_force_body: f,
            omega_dot_body: wd,
            accel_ned: Vector3::zeros(),
            g0_m_s2: 9.81,
        }
    }

    #[test]
    fn noise_variance_is_psd_times_rate() {
        let v = Vehicle::default();
        let fs = 100.0;
        let mut a = AccelerometerSensor::new(&v.accelerometer, fs, true, 3, 2);
        let truth = Vector3::new(0.0, 0.0, -9.81);
        let k = kin(truth, Vector3::zeros());
        let n = 100_000;
        let (mut s, mut s2) = (Vector3::zeros(), Vector3::zeros());
        for _ in 0..n {
            let e = a.measure(&k, &Vector3::zeros(), &UnitQuaternion::identity()) - truth;
            s += e;
            s2 += e.component_mul(&e);
        }
        for i in 0..3 {
            let m = s[i] / n as f64;
            let var = s2[i] / n as f64 - m * m;
            let expect = v.accelerometer.noise_psd_m2_s4_hz[i] * fs;
            println!("acc axis {i}: var {var:.5} expected {expect:.5}");
            assert!((var / expect - 1.0).abs() < 0.05, "axis {i}: {var} vs {expect}");
            // no bias: the mean is within 5 standard errors of 0
            assert!(m.abs() < 5.0 * (expect / n as f64).sqrt(), "axis {i} mean {m}");
        }
    }

    #[test]
    fn lever_arm_terms_by_hand() {
        // r = (0, 0, −0.052): Ω̇ × r = (Q̇ r_z, −Ṗ r_z, 0); Ω = (0, 0, R): Ω × (Ω × r) = 0 on z-axis r
        let r = Vector3::new(0.0, 0.0, -0.052);
        let f = specific_force_at(
            &Vector3::zeros(),
            &Vector3::new(0.0, 0.0, 2.0),
            &Vector3::new(1.0, 3.0, 0.0),
            &r,
        );
        assert!((f - Vector3::new(3.0 * -0.052, 0.052, 0.0)).norm() < 1e-15, "{f}");
        // spin about x with r along z: centripetal points from the axis to... −r ω²
        let f = specific_force_at(&Vector3::zeros(), &Vector3::new(2.0, 0.0, 0.0), &Vector3::zeros(), &r);
        assert!((f - Vector3::new(0.0, 0.0, 0.052 * 4.0)).norm() < 1e-15, "{f}");
    }

    #[test]
    fn quasi_static_model_sees_tilt_and_physical_does_not() {
        // tilted 10° in roll, thrust = m g (the drag-free vehicle accelerates sideways)
        let v = Vehicle::default();
        let mut a = AccelerometerSensor::new(&v.accelerometer, 100.0, false, 0, 0);
        let q = UnitQuaternion::from_euler_angles(10f64.to_radians(), 0.0, 0.0);
        let k = kin(Vector3::new(0.0, 0.0, -9.81), Vector3::zeros());
        let f = a.measure(&k, &Vector3::zeros(), &q);
        assert!((f - Vector3::new(0.0, 0.0, -9.81)).norm() < 1e-12);
        a.model = AccelModel::QuasiStatic;
        let f = a.measure(&k, &Vector3::zeros(), &q);
        // −S g: f_y = −g cos θ sin φ (reads "up" tilted toward −y body)
        assert!((f.y + 9.81 * 10f64.to_radians().sin()).abs() < 1e-12, "{f}");
    }

    #[test]
    fn paper_reading_is_minus_the_specific_force_at_rest() {
        let r = Vector3::new(0.01, -0.02, -0.052);
        let w = Vector3::new(0.3, 0.2, -0.1);
        let wd = Vector3::new(1.0, -2.0, 0.5);
        let s = nalgebra::Rotation3::from_euler_angles(0.1, -0.2, 0.3).into_inner();
        // quasi-static: f_cm = −S g
        let f_cm = -(s * Vector3::new(0.0, 0.0, 9.81));
        let f = specific_force_at(&f_cm, &w, &wd, &r);
        let a = paper_quasi_static_reading(&s, 9.81, &w, &wd, &r);
        assert!((a + f).norm() < 1e-14);
    }
}
