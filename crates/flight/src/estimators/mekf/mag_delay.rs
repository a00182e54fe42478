//! The magnetometer's delay behind the gyro, estimated online (parent module docs,
//! "Magnetometer delay").

use super::*;

/// Largest magnetometer delay the filter estimates (s), either sign.
pub const MAG_DELAY_MAX: f64 = 0.1;

/// Time constant of the high-pass applied to the heading innovation and its delay
/// sensitivity before they update the delay (s).
pub const MAG_DELAY_HIGHPASS_TIME: f64 = 1.0;

/// The magnetometer delay is learned only from fields undisturbed for this long (s).
pub const MAG_DELAY_TRUST_TIME: f64 = 5.0;

/// Smallest variance of the delay estimate (s²): (0.1 ms)², so it keeps following slowly.
pub const MAG_DELAY_VAR_MIN: f64 = 1e-8;

/// The magnetometer-delay estimate (module docs, "Magnetometer delay"): a scalar Kalman filter
/// on `δ` fed by the high-passed heading innovation and its sensitivity to `δ`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct MagDelay<T: Float> {
    /// the estimate δ̂ (s)
    pub(super) delay: T,
    /// its variance (s²)
    pub(super) var: T,
    /// low-pass mean of the heading innovation (rad)
    pub(super) y_mean: T,
    /// low-pass mean of its sensitivity to the delay (rad/s)
    pub(super) s_mean: T,
}

impl<T: Float> MagDelay<T> {
    /// No delay, with prior std `std` (s).
    pub(super) fn new(std: T) -> Self {
        Self {
            delay: T::zero(),
            var: std * std,
            y_mean: T::zero(),
            s_mean: T::zero(),
        }
    }

    /// One fused reading: heading innovation `y ≈ s (δ − δ̂)` of noise variance `r`, both
    /// high-passed with smoothing factor `alpha` so that a slow heading error (a steady turn
    /// has a constant `s`) is not taken for a delay.
    pub(super) fn update(&mut self, y: T, s: T, r: T, alpha: T) {
        self.y_mean += (y - self.y_mean) * alpha;
        self.s_mean += (s - self.s_mean) * alpha;
        let (yh, sh) = (y - self.y_mean, s - self.s_mean);
        let v = self.var;
        let den = sh * sh * v + r;
        // written so that a zero or NaN innovation variance leaves the delay as it is
        if den > T::zero() {
            let gain = v * sh / den;
            let limit: T = c(MAG_DELAY_MAX);
            self.delay = (self.delay + gain * yh).max(-limit).min(limit);
            self.var = (v - gain * sh * v).max(c(MAG_DELAY_VAR_MIN));
        }
    }
}
