//! Seeded noise for the sensor models: one ChaCha20 stream per sensor per trial,
//! and the white-noise discretization `σ² = PSD · fs`.
//!
//! A continuous white noise of (two-sided, as the paper measures it) power
//! spectral density `N` sampled at `fs` has discrete variance `N · fs`
//! (docs/conventions.md). Streams: `ChaCha20Rng::seed_from_u64(seed)` then
//! `set_stream(trial · 16 + sensor)`, so the same `(seed, trial)` gives the same
//! bytes on every platform and rand version that keeps ChaCha20.

use rand::SeedableRng;
use rand_chacha::ChaCha20Rng;
use rand_distr::{Distribution, StandardNormal};

/// Which sensor a random stream belongs to (its index within a trial's 16 streams).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u64)]
pub enum SensorStream {
    /// gyroscope white noise
    GyroNoise = 0,
    /// gyroscope bias: initial offset and random walk
    GyroBias = 1,
    /// accelerometer white noise
    Accelerometer = 2,
    /// compass / magnetometer noise
    Compass = 3,
    /// range-finder noise
    RangeFinder = 4,
}

/// Streams reserved per trial (room for more sensors).
pub const STREAMS_PER_TRIAL: u64 = 16;

/// The random stream of `sensor` in trial `trial` of seed `seed`.
///
/// # Example
/// ```
/// use hoverlab_model::sensors::noise::{SensorStream, sensor_rng};
/// use rand::Rng;
/// let mut a = sensor_rng(7, 3, SensorStream::Compass);
/// let mut b = sensor_rng(7, 3, SensorStream::Compass);
/// assert_eq!(a.next_u64(), b.next_u64());
/// ```
pub fn sensor_rng(seed: u64, trial: u64, sensor: SensorStream) -> ChaCha20Rng {
    let mut rng = ChaCha20Rng::seed_from_u64(seed);
    rng.set_stream(trial.wrapping_mul(STREAMS_PER_TRIAL).wrapping_add(sensor as u64));
    rng
}

/// Standard deviation of a discrete white-noise sample from a PSD (unit²/Hz) at `rate_hz`:
/// `sqrt(PSD · fs)`. Not finite for a negative or non-finite product.
pub fn white_noise_std(psd: f64, rate_hz: f64) -> f64 {
    (psd * rate_hz).sqrt()
}

/// One N(0, 1) draw.
pub fn standard_normal(rng: &mut ChaCha20Rng) -> f64 {
    StandardNormal.sample(rng)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::Rng;

    #[test]
    fn streams_differ_between_sensors_and_trials() {
        let first = |seed, trial, s| sensor_rng(seed, trial, s).next_u64();
        let a = first(1, 0, SensorStream::GyroNoise);
        assert_eq!(a, first(1, 0, SensorStream::GyroNoise));
        assert_ne!(a, first(1, 0, SensorStream::GyroBias));
        assert_ne!(a, first(1, 1, SensorStream::GyroNoise));
        assert_ne!(a, first(2, 0, SensorStream::GyroNoise));
    }

    #[test]
    fn white_noise_std_is_sqrt_psd_fs() {
        assert!((white_noise_std(0.25, 100.0) - 5.0).abs() < 1e-12);
    }
}
