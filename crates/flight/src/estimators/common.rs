//! What the estimators share that is not Kalman filtering (that is in
//! [`super::kalman`]): how a sample is screened and counted in [`Health`], and
//! how long a heading counts as observable after the last compass reading.
//!
//! No estimator imports another: what two of them need lives here, in
//! [`crate::attitude`] (Euler angles) or in [`crate::calibration`] (the vector
//! observations of paper eq. (8)–(10) and TRIAD).

use crate::types::{Float, Health, ImuSample, MagReading, c, usable_gyro_step, usable_vector};

/// The heading counts as observable while a compass reading was fused within this time (s).
pub const HEADING_OBSERVABLE_TIMEOUT: f64 = 1.0;

/// Whether a magnetic reading is usable: `None` when absent, `Some(false)` when NaN/inf/zero.
pub fn mag_valid<T: Float>(mag: &MagReading<T>) -> Option<bool> {
    match *mag {
        MagReading::None => None,
        MagReading::Compass2 { x, y } => Some(x.is_finite() && y.is_finite() && x * x + y * y > c(1e-20)),
        MagReading::Mag3(m) => Some(usable_vector(&m)),
    }
}

/// Which readings of a sample the baselines can use.
pub(crate) struct Screened {
    /// gyro and dt finite (else the state is held)
    pub gyr_ok: bool,
    /// accelerometer finite and not zero
    pub acc_ok: bool,
    /// magnetic reading usable (`None`: the sample has none)
    pub mag_ok: Option<bool>,
}

/// Screen a sample by the crate's robustness rules, counting every unusable reading in `health`.
pub(crate) fn screen<T: Float>(sample: &ImuSample<T>, health: &mut Health) -> Screened {
    let gyr_ok = usable_gyro_step(sample);
    let acc_ok = usable_vector(&sample.acc_body);
    let mag_ok = mag_valid(&sample.mag);
    health.skipped_acc += u32::from(!acc_ok);
    health.skipped_mag += u32::from(mag_ok == Some(false));
    health.skipped_gyr += u32::from(!gyr_ok);
    Screened { gyr_ok, acc_ok, mag_ok }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    /// A compass reading is usable when finite with a squared norm above 1e-20, whichever
    /// direction it points (due north and due east have one zero component); a 3-axis reading
    /// when finite and not zero; an absent one is `None`.
    #[test]
    fn a_magnetic_reading_is_valid_when_finite_and_not_zero_in_any_direction() {
        let compass = |x: f64, y: f64| mag_valid(&MagReading::Compass2 { x, y });
        for (x, y) in [
            (1.0, 0.0),
            (0.0, 1.0),
            (-1.0, 0.0),
            (0.0, -0.2),
            (-0.3, 0.4),
            (1e-9, 0.0),
            (0.0, 1e-9),
        ] {
            assert_eq!(compass(x, y), Some(true), "({x}, {y})");
        }
        for (x, y) in [(0.0, 0.0), (1e-11, 1e-11), (f64::NAN, 1.0), (1.0, f64::INFINITY)] {
            assert_eq!(compass(x, y), Some(false), "({x}, {y})");
        }
        assert_eq!(mag_valid(&MagReading::Mag3(Vector3::new(0.0, 0.0, 0.4))), Some(true));
        assert_eq!(mag_valid(&MagReading::Mag3(Vector3::<f64>::zeros())), Some(false));
        assert_eq!(mag_valid::<f64>(&MagReading::None), None);
    }
}
