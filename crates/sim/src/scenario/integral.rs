//! Scenario `[integral]`: the LQI in place of the DLQR (issue 13 item 4;
//! `crate::integral_control`). Absent, the paper's DLQR of eq. (25) flies.
//!
//! ```toml
//! [integral]
//! anti_windup = "conditional"   # or "none" (integrate whatever the motors do)
//! mixer = "thrust-priority"     # or "clamp" (each motor clamped on its own)
//! q_int = [20.0, 5.0]           # weights of the accumulators of Z and ψ (then X, Y, Z, ψ
//!                               # with [position] kind = "lqi12"); default LQI8_Q_INT_DEFAULT
//! ```

use super::invalid;
use crate::scenario::ScenarioError;
use serde::{Deserialize, Serialize};

/// What an accumulator does while the motors saturate.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum AntiWindupChoice {
    /// conditional integration (`hoverlab_flight::integral::AntiWindup::Conditional`)
    #[default]
    Conditional,
    /// none: the accumulators wind up
    None,
}

/// How a command outside the PWM range is brought back.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum MixerChoice {
    /// yaw given up first, then thrust shifted, then roll and pitch scaled (`hoverlab_flight::mixer`)
    #[default]
    ThrustPriority,
    /// each motor clamped to the PWM range on its own (the paper's)
    Clamp,
}

/// Scenario `[integral]` (module docs).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct IntegralConfig {
    /// anti-windup of the accumulators
    pub anti_windup: AntiWindupChoice,
    /// desaturation of the command
    pub mixer: MixerChoice,
    /// accumulator weights (per (m·s)², (rad·s)²), one per integrated state; default
    /// `hoverlab_design::lqi::LQI8_Q_INT_DEFAULT` (or `LQI12_Q_INT_DEFAULT`)
    #[serde(skip_serializing_if = "Option::is_none")]
    pub q_int: Option<Vec<f64>>,
}

impl IntegralConfig {
    /// Finite weights ≥ 0, as many as the design integrates (`expected`).
    pub fn validate(&self, expected: usize) -> Result<(), ScenarioError> {
        if let Some(q) = &self.q_int {
            if q.len() != expected {
                return Err(invalid(
                    "integral.q_int",
                    format!(
                        "{expected} weights expected (one per integrated state), got {}",
                        q.len()
                    ),
                ));
            }
            if let Some((i, v)) = q.iter().enumerate().find(|(_, v)| !(v.is_finite() && **v >= 0.0)) {
                return Err(invalid(
                    &format!("integral.q_int[{i}]"),
                    format!("must be a finite weight ≥ 0 (got {v})"),
                ));
            }
        }
        Ok(())
    }
}
