//! Frame conversions and attitude helpers of the readers. (TRIAD, the attitude from one
//! accelerometer and magnetometer reading, is the flight crate's
//! [`hoverlab_flight::calibration::attitude_from_acc_mag`].)
//!
//! BROAD and RepoIMU write their vectors in a z-up sensor frame S and their reference as
//! sensor-to-world with a z-up world E (ENU for BROAD). Into the project's convention (both data
//! READMEs): a 180° turn about the sensor x axis relabels S as a z-down body frame B,
//!
//! ```text
//! v_B  = (x, −y, −z)                    for every IMU vector
//! q_NB = q_NE ⊗ q_ES ⊗ q_SB,   q_NE = (0, 1/√2, 1/√2, 0)  (ENU → NED: swap x/y, flip z)
//!                               q_SB = (0, 1, 0, 0)        (180° about x)
//! ```

use super::Frame;
use hoverlab_flight::{ImuSample, MagReading};
use nalgebra::{Quaternion, UnitQuaternion, Vector3};

/// The note of a recording converted from ENU.
const ENU_NOTE: &str = "converted from ENU / z-up sensor frame to NED / FRD (v_B = (x, -y, -z), q_NB = q_NE q_ES q_SB)";

/// One IMU sample as a file writes it, before any frame conversion.
#[derive(Clone, Copy, Debug)]
pub struct RawSample {
    /// gyro (rad/s)
    pub gyr: Vector3<f64>,
    /// accelerometer, specific force (m/s²)
    pub acc: Vector3<f64>,
    /// magnetometer (any unit), when the file has one
    pub mag: Option<Vector3<f64>>,
    /// the four PWM commands (µs), when the file has them
    pub pwm: Option<[f64; 4]>,
}

/// The samples of a recording written in `frame`, in the project's convention, each with its
/// step from `dt`; the reference (sensor-to-world of the file) is converted in place. In
/// [`Frame::Enu`] every vector goes through [`sensor_to_body`] and every attitude through
/// [`enu_sensor_to_ned_body`]; the note saying so is returned (none for [`Frame::Ned`]).
pub fn to_project_convention(
    frame: Frame,
    raw: &[RawSample],
    dt: &[f64],
    reference: &mut [Option<UnitQuaternion<f64>>],
) -> (Vec<ImuSample<f64>>, Option<String>) {
    let enu = frame == Frame::Enu;
    let convert = |v: Vector3<f64>| if enu { sensor_to_body(v) } else { v };
    let samples = raw
        .iter()
        .zip(dt)
        .map(|(r, &dt)| {
            let mut s = ImuSample::new(dt, convert(r.gyr), convert(r.acc));
            if let Some(m) = r.mag {
                s = s.with_mag(MagReading::Mag3(convert(m)));
            }
            if let Some(p) = r.pwm {
                s = s.with_pwm_us(p);
            }
            s
        })
        .collect();
    if !enu {
        return (samples, None);
    }
    for q in reference.iter_mut().flatten() {
        *q = enu_sensor_to_ned_body(q);
    }
    (samples, Some(ENU_NOTE.to_string()))
}

/// A z-up sensor-frame vector as a z-down body-frame vector: `(x, −y, −z)`.
pub fn sensor_to_body(v: Vector3<f64>) -> Vector3<f64> {
    Vector3::new(v.x, -v.y, -v.z)
}

/// `q_NE`: ENU to NED.
pub fn q_ned_from_enu() -> UnitQuaternion<f64> {
    let h = std::f64::consts::FRAC_1_SQRT_2;
    UnitQuaternion::new_unchecked(Quaternion::new(0.0, h, h, 0.0))
}

/// `q_SB`: body (z down) to sensor (z up), 180° about x.
pub fn q_sensor_from_body() -> UnitQuaternion<f64> {
    UnitQuaternion::new_unchecked(Quaternion::new(0.0, 1.0, 0.0, 0.0))
}

/// A sensor-to-ENU (z-up world) attitude as body(FRD)-to-NED: `q_NE ⊗ q_ES ⊗ q_SB`.
pub fn enu_sensor_to_ned_body(q_es: &UnitQuaternion<f64>) -> UnitQuaternion<f64> {
    q_ned_from_enu() * q_es * q_sensor_from_body()
}

/// The inverse of [`enu_sensor_to_ned_body`]: a body(FRD)-to-NED attitude as z-up-sensor-to-ENU,
/// `q_ES = q_NE⁻¹ ⊗ q_NB ⊗ q_SB⁻¹` (what vqf and BROAD write).
pub fn ned_body_to_enu_sensor(q_nb: &UnitQuaternion<f64>) -> UnitQuaternion<f64> {
    q_ned_from_enu().inverse() * q_nb * q_sensor_from_body().inverse()
}

/// Spherical interpolation between two attitudes along the shorter arc, `s ∈ [0, 1]`.
pub fn slerp_short(a: &UnitQuaternion<f64>, b: &UnitQuaternion<f64>, s: f64) -> UnitQuaternion<f64> {
    let b = if a.coords.dot(&b.coords) < 0.0 {
        UnitQuaternion::new_unchecked(-b.into_inner())
    } else {
        *b
    };
    a.try_slerp(&b, s, 1e-12).unwrap_or(*a)
}

/// The reference at each of the times `t` (same unit as `ref_t`, both increasing): slerp between
/// the reference samples around it; `None` outside their span or next to a missing one.
pub fn resample_reference(
    ref_t: &[f64],
    ref_q: &[Option<UnitQuaternion<f64>>],
    t: &[f64],
) -> Vec<Option<UnitQuaternion<f64>>> {
    let mut out = Vec::with_capacity(t.len());
    let mut j = 0usize;
    for &t in t {
        while j + 1 < ref_t.len() && ref_t[j + 1] <= t {
            j += 1;
        }
        let q = if j + 1 < ref_t.len() && ref_t[j] <= t {
            match (ref_q[j], ref_q[j + 1]) {
                (Some(a), Some(b)) if ref_t[j + 1] > ref_t[j] => {
                    let s = (t - ref_t[j]) / (ref_t[j + 1] - ref_t[j]);
                    Some(slerp_short(&a, &b, s))
                }
                _ => None,
            }
        } else if ref_t.last() == Some(&t) {
            ref_q[j]
        } else {
            None
        };
        out.push(q);
    }
    out
}

/// The mean of attitudes that are close together (chordal mean: the normalized sum after
/// bringing every quaternion into the first one's hemisphere).
pub fn mean_attitude(qs: &[UnitQuaternion<f64>]) -> Option<UnitQuaternion<f64>> {
    let first = qs.first()?;
    let mut sum = Quaternion::new(0.0, 0.0, 0.0, 0.0);
    for q in qs {
        let c = if q.coords.dot(&first.coords) < 0.0 {
            -q.into_inner()
        } else {
            q.into_inner()
        };
        sum += c;
    }
    UnitQuaternion::try_new(sum, 1e-12)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn level_z_up_sensor_maps_to_level_body_and_gravity_points_down() {
        // A level, north-facing sensor in ENU (sensor x = east, y = north) reads +g on z.
        let acc_s = Vector3::new(0.0, 0.0, 9.81);
        let q_es = UnitQuaternion::identity();
        let q_nb = enu_sensor_to_ned_body(&q_es);
        let acc_b = sensor_to_body(acc_s);
        assert_relative_eq!(acc_b, Vector3::new(0.0, 0.0, -9.81));
        // Specific force rotated to NED reads (0, 0, −g).
        assert_relative_eq!(q_nb * acc_b, Vector3::new(0.0, 0.0, -9.81), epsilon = 1e-12);
        // Sensor x (east) is body x: it must point east in NED.
        assert_relative_eq!(q_nb * Vector3::x(), Vector3::new(0.0, 1.0, 0.0), epsilon = 1e-12);
    }

    #[test]
    fn conversion_agrees_for_any_vector_and_attitude() {
        // v_N = q_NB v_B must equal the ENU→NED relabelling of v_E = q_ES v_S.
        let q_es = UnitQuaternion::from_euler_angles(0.4, -0.7, 2.1);
        let v_s = Vector3::new(0.3, -1.2, 0.8);
        let v_e = q_es * v_s;
        let v_n_expected = Vector3::new(v_e.y, v_e.x, -v_e.z);
        let v_n = enu_sensor_to_ned_body(&q_es) * sensor_to_body(v_s);
        assert_relative_eq!(v_n, v_n_expected, epsilon = 1e-12);
    }

    #[test]
    fn enu_to_ned_and_back_is_the_identity() {
        let q_es = UnitQuaternion::from_euler_angles(0.4, -0.7, 2.1);
        let back = ned_body_to_enu_sensor(&enu_sensor_to_ned_body(&q_es));
        assert!(back.angle_to(&q_es) < 1e-12);
    }

    #[test]
    fn slerp_takes_the_short_way_and_the_mean_ignores_sign() {
        let a = UnitQuaternion::from_euler_angles(0.0, 0.0, 0.1);
        let b = UnitQuaternion::from_euler_angles(0.0, 0.0, 0.3);
        let neg_b = UnitQuaternion::new_unchecked(-b.into_inner());
        let m = slerp_short(&a, &neg_b, 0.5);
        assert_relative_eq!(m.euler_angles().2, 0.2, epsilon = 1e-12);
        let mean = mean_attitude(&[a, neg_b]).unwrap();
        assert_relative_eq!(mean.euler_angles().2, 0.2, epsilon = 1e-12);
    }
}
