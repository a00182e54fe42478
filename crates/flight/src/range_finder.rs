//! The IR range finder (Sharp GP2D12) of paper section II-C.4 and Fig. 3:
//!
//! ```text
//! z_cm = a_cm / (adc + b_counts) + c_cm          (paper: 14882 / (adc + 91.8) − 6.7)
//! adc  = a_cm / (z_cm − c_cm) − b_counts          (the inverse, for a sensor model)
//! ```
//!
//! `adc` is the raw ADC count, `z_cm` the distance from the centre of mass to
//! the floor along the body z axis (paper eq. 11), valid near level. The curve
//! reaches `adc = 0` at `a/b + c ≈ 155.4 cm`: farther the sensor cannot see
//! (docs/paper-gaps.md), so a reading outside `[adc_min_counts, adc_max_counts]` (by
//! default the two rails of the 10-bit ADC, 0 and 1023, are excluded) is
//! flagged invalid instead of trusted.
//!
//! # Example
//! ```
//! use hoverlab_flight::range_finder::RangeFinderParams;
//! let rf = RangeFinderParams::<f64>::paper();
//! let r = rf.height(200.0);
//! assert!(r.valid && (r.height_m - (14882.0 / 291.8 - 6.7) / 100.0).abs() < 1e-12);
//! assert!(!rf.height(0.0).valid); // on the rail: beyond ≈ 1.55 m
//! assert!((rf.adc_counts(r.height_m) - 200.0).abs() < 1e-9);
//! ```

use crate::types::{Float, c};

/// The identified curve and the valid reading range.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct RangeFinderParams<T> {
    /// Numerator a of the curve (cm·counts). Paper Fig. 3: 14882.
    pub a_cm: T,
    /// Offset b of the ADC count (counts). Paper Fig. 3: 91.8.
    pub b_counts: T,
    /// Offset c of the distance (cm). Paper Fig. 3: −6.7.
    pub c_cm: T,
    /// Smallest ADC count that is a valid reading (counts). Default 1 (0 is the
    /// rail: the floor is beyond the sensor's reach).
    pub adc_min_counts: T,
    /// Largest ADC count that is a valid reading (counts). Default 1022 (1023
    /// is the upper rail of a 10-bit ADC).
    pub adc_max_counts: T,
}

/// One converted reading.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RangeReading<T> {
    /// Distance to the floor (m), from the curve (also when not valid, if finite).
    pub height_m: T,
    /// The ADC count was finite, inside `[adc_min_counts, adc_max_counts]`, and
    /// on the curve's branch (`adc + b > 0`, height above `c`).
    pub valid: bool,
}

impl<T: Float> RangeFinderParams<T> {
    /// The paper's curve (Fig. 3) with the 10-bit rails excluded.
    pub fn paper() -> Self {
        Self {
            a_cm: c(14882.0),
            b_counts: c(91.8),
            c_cm: c(-6.7),
            adc_min_counts: c(1.0),
            adc_max_counts: c(1022.0),
        }
    }

    /// The curve itself: distance (cm) for an ADC count, no validity check.
    pub fn curve_cm(&self, adc_counts: T) -> T {
        self.a_cm / (adc_counts + self.b_counts) + self.c_cm
    }

    /// The inverse curve: the (real-valued) ADC count for a distance (cm).
    pub fn inverse_curve_counts(&self, z_cm: T) -> T {
        self.a_cm / (z_cm - self.c_cm) - self.b_counts
    }

    /// Distance to the floor (m) for an ADC count, with its validity.
    pub fn height(&self, adc_counts: T) -> RangeReading<T> {
        let z_m = self.curve_cm(adc_counts) / c::<T>(100.0);
        let valid = adc_counts.is_finite()
            && adc_counts >= self.adc_min_counts
            && adc_counts <= self.adc_max_counts
            && adc_counts + self.b_counts > T::zero()
            && z_m.is_finite();
        RangeReading { height_m: z_m, valid }
    }

    /// The real-valued ADC count the curve gives for a distance (m); a sensor
    /// model rounds and clamps it with [`Self::adc_reading`].
    pub fn adc_counts(&self, height_m: T) -> T {
        self.inverse_curve_counts(height_m * c::<T>(100.0))
    }

    /// What the ADC reads at a distance (m): the inverse curve rounded to
    /// an integer count and clamped to `[0, adc_max_counts + 1]` (the rails), and
    /// whether that reading is valid. A distance beyond the curve's reach
    /// (≥ `a/b + c`, ≈ 1.55 m) or below `c` reads the lower rail, 0.
    pub fn adc_reading(&self, height_m: T) -> (T, bool) {
        let z_cm = height_m * c::<T>(100.0);
        let rail_hi = self.adc_max_counts + T::one();
        let counts = if !z_cm.is_finite() || z_cm <= self.c_cm {
            T::zero()
        } else {
            let raw = self.inverse_curve_counts(z_cm).round();
            if raw < T::zero() {
                T::zero()
            } else if raw > rail_hi {
                rail_hi
            } else {
                raw
            }
        };
        let valid = counts >= self.adc_min_counts && counts <= self.adc_max_counts;
        (counts, valid)
    }

    /// The distances (m) a valid reading can give: `(lowest, highest)`.
    pub fn valid_height_range_m(&self) -> (T, T) {
        let h = c::<T>(100.0);
        (
            self.curve_cm(self.adc_max_counts) / h,
            self.curve_cm(self.adc_min_counts) / h,
        )
    }
}

impl Default for RangeFinderParams<f64> {
    fn default() -> Self {
        Self::paper()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn curve_is_the_papers_fig3_formula() {
        let rf = RangeFinderParams::<f64>::paper();
        for adc in [1.0, 37.0, 200.0, 512.0, 1000.0] {
            assert_relative_eq!(rf.curve_cm(adc), 14882.0 / (adc + 91.8) - 6.7, epsilon = 1e-12);
        }
        // Reaches ADC 0 at about 1.55 m.
        assert_relative_eq!(rf.curve_cm(0.0), 155.41, epsilon = 0.01);
    }

    #[test]
    fn inverse_undoes_the_curve() {
        let rf = RangeFinderParams::<f64>::paper();
        for adc in (1..1023).step_by(17) {
            let a = adc as f64;
            let z = rf.height(a).height_m;
            assert_relative_eq!(rf.adc_counts(z), a, epsilon = 1e-9);
            let (counts, valid) = rf.adc_reading(z);
            assert_eq!(counts, a);
            assert!(valid);
        }
    }

    #[test]
    fn beyond_reach_and_on_the_rails_readings_are_invalid() {
        let rf = RangeFinderParams::<f64>::paper();
        assert!(!rf.height(0.0).valid);
        assert!(!rf.height(1023.0).valid);
        assert!(!rf.height(-100.0).valid);
        assert!(!rf.height(f64::NAN).valid);
        assert!(rf.height(1.0).valid && rf.height(1022.0).valid);
        // 2 m (the start of the paper's Fig. 15) reads the lower rail.
        assert_eq!(rf.adc_reading(2.0), (0.0, false));
        // Touching the floor (below c) also reads the rail, not garbage.
        assert_eq!(rf.adc_reading(-0.1), (0.0, false));
        assert_eq!(rf.adc_reading(f64::NAN), (0.0, false));
        let (lo, hi) = rf.valid_height_range_m();
        assert!(lo < 0.07 && hi > 1.53 && hi < 1.56, "{lo} {hi}");
    }

    #[test]
    fn works_in_f32() {
        let rf = RangeFinderParams::<f32>::paper();
        let r = rf.height(300.0);
        assert!(r.valid);
        assert!((r.height_m - (14882.0f32 / 391.8 - 6.7) / 100.0).abs() < 1e-6);
    }
}
