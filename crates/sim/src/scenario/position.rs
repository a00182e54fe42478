//! Scenario `[position]`: the position loop (issue 13 item 5; `crate::position`).
//! Absent, nothing controls X and Y (the paper's Table VII drifts).
//!
//! ```toml
//! [position]
//! kind = "cascaded"             # outer position LQI → roll/pitch set-points for dlqr8 (or
//!                               # the LQI of [integral]); or "lqi12": the 12-state LQI
//!                               # (accumulators on X, Y, Z, ψ) on the estimated state
//! [position.sensor]             # assumed: a modest motion-capture system
//! rate_hz = 50.0
//! noise_std_m = 0.01
//! delay_s = 0.02
//! [position.filter]
//! accel_std_m_s2 = 3.0
//! # position_std_m = 0.01       # default: the sensor's noise_std_m
//! [position.outer]              # kind = "cascaded" only
//! q_position = 10.0
//! q_speed = 4.0
//! q_int = 0.5
//! r_accel = 1.0
//! max_tilt_deg = 15.0
//! inner_tau_s = 0.25           # the inner loop's attitude response as the outer design models it
//! ```
//! The waypoints are the `[[reference]]` list's `x_m`, `y_m` (and `z_m`, `yaw_deg`).

use super::barometer::{check_non_negative, check_rate_divides};
use super::invalid;
use crate::position::filter::PositionFilterParams;
use crate::position::outer::OuterLoopParams;
use crate::position::sensor::PositionSensorParams;
use crate::scenario::ScenarioError;
use serde::{Deserialize, Serialize};

/// Which position controller.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PositionKind {
    /// outer position loop → attitude set-points of the 8-state inner loop
    #[default]
    Cascaded,
    /// the 12-state LQI on the estimated state
    Lqi12,
}

/// Scenario `[position]` (module docs).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PositionConfig {
    /// the controller
    pub kind: PositionKind,
    /// the position sensor
    pub sensor: PositionSensorParams,
    /// the filter
    pub filter: PositionFilterParams,
    /// the outer loop of `kind = "cascaded"`
    pub outer: OuterLoopParams,
}

/// Longest position-sensor delay (s): the filter keeps `position::filter::MAX_DELAY_TICKS`
/// sensor ticks of history.
pub const MAX_POSITION_DELAY_S: f64 = 2.0;

impl PositionConfig {
    /// Every value finite and in range; the rate divides the sensor rate `sensor_hz`.
    pub fn validate(&self, sensor_hz: f64) -> Result<(), ScenarioError> {
        let s = &self.sensor;
        check_rate_divides("position.sensor.rate_hz", s.rate_hz, sensor_hz)?;
        check_non_negative("position.sensor.noise_std_m", s.noise_std_m, false)?;
        check_non_negative("position.sensor.delay_s", s.delay_s, false)?;
        let max_ticks = crate::position::filter::MAX_DELAY_TICKS as f64;
        if s.delay_s > MAX_POSITION_DELAY_S || s.delay_s * sensor_hz > max_ticks {
            return Err(invalid(
                "position.sensor.delay_s",
                format!(
                    "{} s is above the limit of {MAX_POSITION_DELAY_S} s (and {max_ticks} sensor ticks)",
                    s.delay_s
                ),
            ));
        }
        check_non_negative("position.filter.accel_std_m_s2", self.filter.accel_std_m_s2, true)?;
        if let Some(p) = self.filter.position_std_m {
            check_non_negative("position.filter.position_std_m", p, true)?;
        }
        if self.filter.position_std_m.is_none() && s.noise_std_m == 0.0 {
            return Err(invalid(
                "position.filter.position_std_m",
                "must be given (> 0) when position.sensor.noise_std_m is 0",
            ));
        }
        let o = &self.outer;
        check_non_negative("position.outer.q_position", o.q_position, true)?;
        check_non_negative("position.outer.q_speed", o.q_speed, false)?;
        check_non_negative("position.outer.q_int", o.q_int, true)?;
        check_non_negative("position.outer.r_accel", o.r_accel, true)?;
        check_non_negative("position.outer.inner_tau_s", o.inner_tau_s, true)?;
        if !(o.max_tilt_deg.is_finite() && o.max_tilt_deg > 0.0 && o.max_tilt_deg <= 45.0) {
            return Err(invalid(
                "position.outer.max_tilt_deg",
                format!("must lie in (0, 45] degrees (got {})", o.max_tilt_deg),
            ));
        }
        Ok(())
    }
}
