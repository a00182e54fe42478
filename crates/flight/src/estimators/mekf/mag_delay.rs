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
        if self.var <= T::zero() {
            // a prior std of 0 (`Params::mag_delay_std`): the estimate is off and stays at 0
            // (the variance's floor below would otherwise let it learn)
            return;
        }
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

#[cfg(test)]
mod tests {
    use super::*;

    /// One update is the scalar Kalman update of `δ` on the high-passed innovation and
    /// sensitivity, `ŷ = y − ȳ`, `ŝ = s − s̄` with `ȳ += α (y − ȳ)`: gain `K = v ŝ / (ŝ² v + r)`,
    /// `δ̂ += K ŷ`, `v −= K ŝ v` (written out by hand); a zero innovation variance (`ŝ = 0`,
    /// `r = 0`) and a NaN one leave the delay and its variance as they were; the estimate is
    /// clamped at ±[`MAG_DELAY_MAX`].
    #[test]
    fn the_delay_update_is_a_scalar_kalman_update_that_refuses_a_zero_variance() {
        let mut d = MagDelay::<f64>::new(0.02);
        let (y, s, r, alpha) = (0.01, 2.0, 1e-4, 0.25);
        d.update(y, s, r, alpha);
        let (yh, sh, v) = (y * (1.0 - alpha), s * (1.0 - alpha), 0.02 * 0.02);
        let k = v * sh / (sh * sh * v + r);
        assert!((d.delay - k * yh).abs() < 1e-15, "δ̂ {} vs {}", d.delay, k * yh);
        assert!(
            (d.var - (v - k * sh * v)).abs() < 1e-18,
            "v {} vs {}",
            d.var,
            v - k * sh * v
        );
        assert!((d.y_mean - alpha * y).abs() < 1e-15 && (d.s_mean - alpha * s).abs() < 1e-15);
        for r in [0.0, f64::NAN] {
            let mut z = MagDelay::<f64>::new(0.02);
            z.update(0.1, 0.0, r, 0.5);
            assert_eq!((z.delay, z.var), (0.0, v), "r = {r}");
        }
        // a large innovation at a small variance's expense is clamped at the largest delay
        let mut big = MagDelay::<f64>::new(1.0);
        big.update(10.0, 1.0, 1e-6, 0.0);
        assert_eq!(big.delay, MAG_DELAY_MAX);
    }

    /// A prior std of 0 turns the estimate off (`Params::mag_delay_std`'s docs): readings that
    /// would pull a live estimate to its largest delay leave it at 0, with variance 0.
    #[test]
    fn a_zero_prior_std_keeps_the_delay_off() {
        let (mut off, mut on) = (MagDelay::<f64>::new(0.0), MagDelay::<f64>::new(1e-4));
        for k in 0..1000 {
            let s = if k % 2 == 0 { 3.0 } else { -3.0 };
            off.update(0.05 * s, s, 1e-6, 0.1);
            on.update(0.05 * s, s, 1e-6, 0.1);
        }
        assert_eq!((off.delay, off.var), (0.0, 0.0));
        assert!(on.delay > 0.04, "the live estimate learns: {}", on.delay);
    }
}
