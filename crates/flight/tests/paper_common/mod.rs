//! Shared by the `paper_*` tests: the fixture reader (a tiny CSV parser), a
//! runner generic over the float type and the estimator, and the error metric.
#![allow(dead_code)]

use hoverlab_flight::calibration::attitude_from_acc_mag;
use hoverlab_flight::types::Float;
use hoverlab_flight::{AttitudeEstimator, ImuSample, MagReading};
use nalgebra::{Quaternion, UnitQuaternion, Vector3};

// The fixture reader is the one the other fixture tests use.
#[path = "../common/mod.rs"]
mod common;
pub use common::{DT, Row, clean, noisy};

/// How the magnetometer columns are given to the filter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Mag {
    /// 3-axis magnetometer
    Mag3,
    /// the paper's 2-axis compass: body x, y only
    Compass2,
    /// no magnetic sensor
    None,
}

pub fn v3<T: Float>(v: &Vector3<f64>) -> Vector3<T> {
    v.map(|x| nalgebra::convert::<f64, T>(x))
}

pub fn sample<T: Float>(r: &Row, mag: Mag) -> ImuSample<T> {
    let s = ImuSample::new(nalgebra::convert::<f64, T>(DT), v3(&r.gyr), v3(&r.acc));
    match mag {
        Mag::Mag3 => s.with_mag(MagReading::Mag3(v3(&r.mag))),
        Mag::Compass2 => s.with_mag(MagReading::Compass2 {
            x: nalgebra::convert(r.mag.x),
            y: nalgebra::convert(r.mag.y),
        }),
        Mag::None => s,
    }
}

pub fn to_f64<T: Float>(q: &UnitQuaternion<T>) -> UnitQuaternion<f64> {
    let c = q.coords;
    let f = |x: T| -> f64 { nalgebra::try_convert::<T, f64>(x).unwrap() };
    UnitQuaternion::new_normalize(Quaternion::new(f(c.w), f(c.x), f(c.y), f(c.z)))
}

/// Initialize from the first row's accelerometer and magnetometer (TRIAD, no
/// truth used; the attitude at t_0), zero bias, then update with rows 1.. (row k's
/// gyro drives t_{k−1} → t_k). The estimates for every row (row 0: the initial one), as f64.
pub fn run<T: Float, E: AttitudeEstimator<T> + ?Sized>(
    est: &mut E,
    rows: &[Row],
    mag: Mag,
) -> Vec<UnitQuaternion<f64>> {
    run_with_bias(est, rows, mag, Vector3::zeros())
}

/// [`run`], with the filter initialized with this gyro bias (rad/s), as a start-up calibration would.
pub fn run_with_bias<T: Float, E: AttitudeEstimator<T> + ?Sized>(
    est: &mut E,
    rows: &[Row],
    mag: Mag,
    gyro_bias: Vector3<f64>,
) -> Vec<UnitQuaternion<f64>> {
    let first = sample::<T>(&rows[0], mag);
    let (q0, _) = attitude_from_acc_mag(&first.acc_body, &first.mag).expect("first row usable");
    est.initialize(q0, v3(&gyro_bias));
    let mut out = vec![to_f64(&est.estimate().q_body_to_world)];
    out.extend(
        rows[1..]
            .iter()
            .map(|r| to_f64(&est.update(&sample::<T>(r, mag)).q_body_to_world)),
    );
    out
}

/// Total error angle (deg) = 2 acos |w| of q_est ⊗ q_ref⁻¹.
pub fn error_deg(q_est: &UnitQuaternion<f64>, q_ref: &UnitQuaternion<f64>) -> f64 {
    let d = q_est * q_ref.inverse();
    2.0 * d.w.abs().min(1.0).acos().to_degrees()
}

/// RMSE (deg) of the total error angle over rows with t ≥ skip_s.
pub fn rmse_deg(est: &[UnitQuaternion<f64>], rows: &[Row], skip_s: f64) -> f64 {
    let errs: Vec<f64> = est
        .iter()
        .zip(rows)
        .filter(|(_, r)| r.t >= skip_s - 1e-9)
        .map(|(q, r)| error_deg(q, &r.q_true))
        .collect();
    assert!(!errs.is_empty());
    (errs.iter().map(|e| e * e).sum::<f64>() / errs.len() as f64).sqrt()
}

/// Largest difference (deg) between two runs.
pub fn max_diff_deg(a: &[UnitQuaternion<f64>], b: &[UnitQuaternion<f64>]) -> f64 {
    a.iter().zip(b).map(|(x, y)| error_deg(x, y)).fold(0.0, f64::max)
}
