//! Validation of issue 13's flight aids together: `[integral]` (LQI), `[barometer]`, `[position]`,
//! and the rules that tie them to the controller.

use super::{ControllerKind, Scenario, ScenarioError, invalid};
use hoverlab_design::lqi::LQI8_INTEGRATED;

impl Scenario {
    /// `[integral]` needs the 8-state controller on estimates or the truth
    /// (`kind = "dlqr8"`), and its own values checked.
    pub(crate) fn validate_aids(&self) -> Result<(), ScenarioError> {
        if let Some(i) = &self.integral {
            if self.controller.kind != ControllerKind::Dlqr8 {
                return Err(invalid(
                    "integral",
                    "the LQI replaces the 8-state DLQR: it needs controller.kind = \"dlqr8\"",
                ));
            }
            i.validate(LQI8_INTEGRATED.len())?;
        }
        if let Some(b) = &self.barometer {
            b.validate(self.rates.sensor_hz)?;
        }
        if let Some(p) = &self.position {
            if self.controller.kind != ControllerKind::Dlqr8 {
                return Err(invalid(
                    "position",
                    "the position loop flies on estimates around the 8-state design: it needs controller.kind = \"dlqr8\"",
                ));
            }
            p.validate(self.rates.sensor_hz)?;
        }
        Ok(())
    }
}
