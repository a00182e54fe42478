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
