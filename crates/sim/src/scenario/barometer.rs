//! Scenario `[barometer]`: a barometer and the vertical Kalman filter that fuses it
//! with the accelerometer and the range finder (issue 13 item 6; `crate::barometer`,
//! `crate::vertical_filter`). Absent, the paper's height from the range finder and
//! the vertical speed from its high-pass filter (section IV-B) fly.
//!
//! ```toml
//! [barometer]
//! feed_controller = true        # dlqr8 takes the filter's height and vertical speed
//!                               # (false: the filter runs alongside, recorded only)
//! [barometer.sensor]            # MS5611 at OSR 4096, every value assumed (crate::barometer)
//! rate_hz = 50.0
//! noise_std_pa = 1.2
//! quantization_pa = 1.0
//! bias_random_walk_pa_sqrt_s = 0.1
//! initial_bias_pa = 0.0
//! ground_pressure_pa = 101325.0
//! [barometer.filter]            # crate::vertical_filter
//! accel_std_m_s2 = 2.0
//! baro_std_m = 0.1
//! baro_bias_rw_m_sqrt_s = 0.0083
//! range_std_m = 0.01
//! range_valid_below_m = 1.4
//! ```

use super::invalid;
use crate::barometer::BarometerParams;
use crate::scenario::ScenarioError;
use crate::vertical_filter::VerticalFilterParams;
use serde::{Deserialize, Serialize};

/// Scenario `[barometer]` (module docs).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BarometerConfig {
    /// dlqr8 takes the filter's height and vertical speed
    pub feed_controller: bool,
    /// the sensor
    pub sensor: BarometerParams,
    /// the filter
    pub filter: VerticalFilterParams,
}

/// `value` must be finite and ≥ 0 (`positive`: > 0).
pub(crate) fn check_non_negative(field: &str, value: f64, positive: bool) -> Result<(), ScenarioError> {
    let ok = value.is_finite() && if positive { value > 0.0 } else { value >= 0.0 };
    if ok {
        Ok(())
    } else {
        Err(invalid(
            field,
            format!(
                "must be a finite number {} 0 (got {value})",
                if positive { ">" } else { "≥" }
            ),
        ))
    }
}

/// A sensor rate `rate_hz` (> 0) that divides the sensor rate `sensor_hz` into whole ticks.
pub(crate) fn check_rate_divides(field: &str, rate_hz: f64, sensor_hz: f64) -> Result<(), ScenarioError> {
    check_non_negative(field, rate_hz, true)?;
    let ratio = sensor_hz / rate_hz;
    if (ratio - ratio.round()).abs() > 1e-9 || ratio.round() < 1.0 {
        return Err(invalid(
            field,
            format!("must divide rates.sensor_hz = {sensor_hz} into a whole number of samples"),
        ));
    }
    Ok(())
}

impl BarometerConfig {
    /// Every value finite and in range; the rate divides the sensor rate `sensor_hz`.
    pub fn validate(&self, sensor_hz: f64) -> Result<(), ScenarioError> {
        let s = &self.sensor;
        check_rate_divides("barometer.sensor.rate_hz", s.rate_hz, sensor_hz)?;
        check_non_negative("barometer.sensor.noise_std_pa", s.noise_std_pa, false)?;
        check_non_negative("barometer.sensor.quantization_pa", s.quantization_pa, false)?;
        check_non_negative(
            "barometer.sensor.bias_random_walk_pa_sqrt_s",
            s.bias_random_walk_pa_sqrt_s,
            false,
        )?;
        if !s.initial_bias_pa.is_finite() || s.initial_bias_pa.abs() > 1e4 {
            return Err(invalid(
                "barometer.sensor.initial_bias_pa",
                format!(
                    "must be a finite offset of at most 10000 Pa (got {})",
                    s.initial_bias_pa
                ),
            ));
        }
        if !(s.ground_pressure_pa.is_finite() && (1e4..=2e5).contains(&s.ground_pressure_pa)) {
            return Err(invalid(
                "barometer.sensor.ground_pressure_pa",
                format!("must lie in [10000, 200000] Pa (got {})", s.ground_pressure_pa),
            ));
        }
        let f = &self.filter;
        check_non_negative("barometer.filter.accel_std_m_s2", f.accel_std_m_s2, true)?;
        check_non_negative("barometer.filter.baro_std_m", f.baro_std_m, true)?;
        check_non_negative("barometer.filter.baro_bias_rw_m_sqrt_s", f.baro_bias_rw_m_sqrt_s, false)?;
        check_non_negative("barometer.filter.range_std_m", f.range_std_m, true)?;
        check_non_negative("barometer.filter.range_valid_below_m", f.range_valid_below_m, false)?;
        Ok(())
    }
}
