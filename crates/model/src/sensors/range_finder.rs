//! IR range finder (Sharp GP2D12), paper eq. (11) and Fig. 3.
//!
//! - Real mode: the identified curve `z_cm = a / (adc + b) + c` (Fig. 3: a = 14882,
//!   b = 91.8, c = −6.7) inverted to give the ADC count for the true height −Z,
//!   plus Gaussian count noise ("neglectable", small), rounded to an integer count and
//!   clamped to [0, adc_max]; the board converts the count back with the curve.
//!   A clamped count or a converted height outside `valid_range_cm` sets `saturated`
//!   (the curve reaches ADC 0 at about 1.55 m: a 2 m start cannot be measured).
//! - Ideal mode: the paper's eq. (11), `z̄ = Z + μ_z` (no bias, b_z = 0 in the paper),
//!   reported as the height `−z̄`.
//!
//! Height is taken along world z (−Z): the paper's approximation for small tilt.

use super::noise::{SensorStream, sensor_rng, standard_normal};
use crate::params::{RangeFinder, RangeFinderMode};
use rand_chacha::ChaCha20Rng;

/// One range-finder sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RangeReading {
    /// Measured height above the floor (m), after the Fig. 3 curve (real mode) or eq. (11) (ideal).
    pub height_m: f64,
    /// The integer ADC count (real mode); `None` in ideal mode.
    pub adc_counts: Option<u32>,
    /// The reading is outside the sensor's valid range (or the count was clamped): do not trust it.
    pub saturated: bool,
}

/// Fig. 3 curve: height (cm) for an ADC count, `a / (adc + b) + c`.
///
/// # Example
/// ```
/// use hoverlab_model::{Vehicle, sensors::range_finder::{height_cm_from_adc, adc_from_height_cm}};
/// let rf = Vehicle::default().range_finder;
/// let adc = adc_from_height_cm(&rf, 80.0);
/// assert!((height_cm_from_adc(&rf, adc) - 80.0).abs() < 1e-9);
/// ```
pub fn height_cm_from_adc(rf: &RangeFinder, adc: f64) -> f64 {
    rf.a_cm / (adc + rf.b_counts) + rf.c_cm
}

/// Inverse of the Fig. 3 curve: the (real-valued) ADC count for a height (cm),
/// `a / (z − c) − b`; `+∞` at or below `z = c` (closer than the curve's pole).
pub fn adc_from_height_cm(rf: &RangeFinder, height_cm: f64) -> f64 {
    let den = height_cm - rf.c_cm;
    if den > 0.0 {
        rf.a_cm / den - rf.b_counts
    } else {
        f64::INFINITY
    }
}

/// A range finder with its own random stream.
#[derive(Clone, Debug)]
pub struct RangeFinderSensor {
    /// The sensor's parameters.
    pub params: RangeFinder,
    noise: bool,
    rng: ChaCha20Rng,
}

impl RangeFinderSensor {
    /// A range finder (its noise is per sample, independent of the rate).
    pub fn new(p: &RangeFinder, noise: bool, seed: u64, trial: u64) -> Self {
        RangeFinderSensor {
            params: p.clone(),
            noise,
            rng: sensor_rng(seed, trial, SensorStream::RangeFinder),
        }
    }

    /// One sample at the true height `height_m` (= −Z).
    pub fn measure(&mut self, height_m: f64) -> RangeReading {
        let p = &self.params;
        match p.mode {
            RangeFinderMode::Ideal => {
                let n = if self.noise {
                    p.ideal_noise_std_m * standard_normal(&mut self.rng)
                } else {
                    0.0
                };
                RangeReading {
                    height_m: height_m + n,
                    adc_counts: None,
                    saturated: !height_m.is_finite(),
                }
            }
            RangeFinderMode::Real => {
                if height_m.is_nan() {
                    return RangeReading {
                        height_m: f64::NAN,
                        adc_counts: None,
                        saturated: true,
                    };
                }
                let mut adc = adc_from_height_cm(p, height_m * 100.0);
                if self.noise {
                    adc += p.noise_std_counts * standard_normal(&mut self.rng);
                }
                let max = f64::from(p.adc_max);
                let rounded = adc.round();
                let clamped = rounded < 0.0 || rounded > max;
                let count = rounded.clamp(0.0, max);
                let h_cm = height_cm_from_adc(p, count);
                RangeReading {
                    height_m: h_cm / 100.0,
                    // `count` is an integer in [0, adc_max] ⊂ u32
                    adc_counts: Some(count as u32),
                    saturated: clamped || h_cm < p.valid_range_cm[0] || h_cm > p.valid_range_cm[1],
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::Vehicle;

    #[test]
    fn inverse_curve_round_trips_over_the_valid_range() {
        let rf = Vehicle::default().range_finder;
        for k in 0..=140 {
            let h = 10.0 + k as f64;
            let back = height_cm_from_adc(&rf, adc_from_height_cm(&rf, h));
            assert!((back - h).abs() < 1e-10, "{h} -> {back}");
        }
        for adc in [0.0, 1.0, 100.0, 500.0, 1023.0] {
            let back = adc_from_height_cm(&rf, height_cm_from_adc(&rf, adc));
            assert!((back - adc).abs() < 1e-9, "{adc} -> {back}");
        }
    }

    #[test]
    fn fig3_curve_points() {
        // independent: the printed formula at two counts
        let rf = Vehicle::default().range_finder;
        assert!((height_cm_from_adc(&rf, 0.0) - (14882.0 / 91.8 - 6.7)).abs() < 1e-12);
        assert!((height_cm_from_adc(&rf, 400.0) - (14882.0 / 491.8 - 6.7)).abs() < 1e-12);
    }

    #[test]
    fn counts_are_integers_and_the_reading_is_within_one_count() {
        let rf = Vehicle::default().range_finder;
        let mut s = RangeFinderSensor::new(&rf, false, 0, 0);
        let r = s.measure(1.0);
        let adc = r.adc_counts.unwrap();
        let exact = adc_from_height_cm(&rf, 100.0);
        assert!((f64::from(adc) - exact).abs() <= 0.5);
        assert!(!r.saturated);
        // one count at 1 m is about 0.7 cm
        assert!((r.height_m - 1.0).abs() < 0.01, "{}", r.height_m);
    }

    #[test]
    fn out_of_range_heights_are_flagged() {
        let rf = Vehicle::default().range_finder;
        let mut s = RangeFinderSensor::new(&rf, false, 0, 0);
        let far = s.measure(2.0);
        assert!(far.saturated && far.adc_counts == Some(0), "{far:?}");
        assert!((far.height_m - (14882.0 / 91.8 - 6.7) / 100.0).abs() < 1e-12);
        let near = s.measure(0.02);
        assert!(near.saturated && near.adc_counts == Some(1023), "{near:?}");
        let below_pole = s.measure(-0.5);
        assert!(below_pole.saturated && below_pole.adc_counts == Some(1023));
        assert!(s.measure(f64::NAN).saturated);
    }

    #[test]
    fn count_noise_has_the_configured_std() {
        let mut rf = Vehicle::default().range_finder;
        rf.noise_std_counts = 3.0;
        let mut s = RangeFinderSensor::new(&rf, true, 4, 1);
        let exact = adc_from_height_cm(&rf, 60.0);
        let n = 100_000;
        let (mut m, mut m2) = (0.0, 0.0);
        for _ in 0..n {
            let e = f64::from(s.measure(0.6).adc_counts.unwrap()) - exact;
            m += e;
            m2 += e * e;
        }
        let mean = m / n as f64;
        // rounding adds 1/12 count² of variance
        let var = m2 / n as f64 - mean * mean;
        let expect = 9.0 + 1.0 / 12.0;
        assert!((var / expect - 1.0).abs() < 0.05, "{var} vs {expect}");
    }

    #[test]
    fn ideal_mode_is_eq11() {
        let mut rf = Vehicle::default().range_finder;
        rf.mode = RangeFinderMode::Ideal;
        let mut s = RangeFinderSensor::new(&rf, false, 0, 0);
        let r = s.measure(2.0);
        assert_eq!(
            r,
            RangeReading {
                height_m: 2.0,
                adc_counts: None,
                saturated: false
            }
        );
    }
}
