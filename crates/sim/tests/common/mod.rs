//! Shared by the closed-loop tests: the 12-state LQR X-step scenario, the noise-free dlqr8 hover.

use hoverlab_design::paper::ControllerConfig;
use hoverlab_model::Vehicle;
use hoverlab_sim::{Designed, RunOptions, RunOutput, Scenario, run};

/// The 12-state LQR on ideal states hovering at 1 m, noise off, X stepping to 1 m at
/// t = 1 s, controller at `control_hz`.
pub fn x_step_scenario(control_hz: f64, duration_s: f64) -> Scenario {
    Scenario::from_toml(&format!(
        r#"
name = "x-step-{control_hz}"
duration_s = {duration_s:.1}
calibration_s = 0.0
[rates]
control_hz = {control_hz:.1}
[noise]
enabled = false
[controller]
kind = "lqr12"
[[reference]]
t_s = 0.0
z_m = -1.0
[[reference]]
t_s = 1.0
x_m = 1.0
"#
    ))
    .expect("the X-step scenario parses")
}

#[allow(dead_code)] // not every test file flies it
/// [`x_step_scenario`] flown on the prototype with `config`'s design, recorded.
pub fn x_step(config: &ControllerConfig, control_hz: f64, duration_s: f64) -> RunOutput {
    let sc = x_step_scenario(control_hz, duration_s);
    let v = Vehicle::default();
    let d = Designed::with_config(&v, config, control_hz).expect("the design succeeds");
    run(&sc, &v, &d, 0, RunOptions { record: true }).expect("the run starts")
}

#[allow(dead_code)] // not every test file flies it
/// A noise-free hover at 1 m from t = 0, dlqr8 on the true states, for `duration_s`, with the
/// scenario tables `tables` (TOML, after the hover's reference: more `[[reference]]`s follow it).
pub fn noise_free_truth_hover(name: &str, duration_s: f64, tables: &str) -> Scenario {
    Scenario::from_toml(&format!(
        r#"
name = "{name}"
duration_s = {duration_s:.1}
calibration_s = 0.0
[noise]
enabled = false
[controller]
kind = "dlqr8"
feedback = "truth"
[[reference]]
t_s = 0.0
z_m = -1.0
{tables}
"#
    ))
    .expect("the hover scenario parses")
}
