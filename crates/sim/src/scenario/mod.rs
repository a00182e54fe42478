//! Scenario files (TOML): what one closed-loop run simulates.
//!
//! ```toml
//! name = "hover-1m"
//! duration_s = 30.0
//! seed = 1
//! calibration_s = 2.0          # the paper's start-up routine, vehicle held still
//! [rates]
//! physics_hz = 1000.0          # RK4
//! sensor_hz = 100.0            # sensors and estimators
//! control_hz = 50.0            # controller and PWM frame
//! [noise]
//! enabled = true
//! [controller]
//! kind = "dlqr8"               # or "lqr12" (ideal states)
//! feedback = "ekf"             # the estimator that feeds dlqr8, or "truth" (the true states,
//!                              # as the linear analysis of `hoverlab design` assumes)
//! range_finder = "real"        # or "ideal" (the paper's idealized sensor)
//! [estimators]
//! alongside = ["mekf", "madgwick"]   # scored only
//! [initial]
//! pos_ned_m = [0.0, 0.0, -1.0]
//! euler_deg = [0.0, 0.0, 0.0]
//! [actuators]
//! latency_s = 0.0              # compute + ESC delay of every command (s); default 0, the paper's
//! [limits]
//! ground_z_m = 0.0             # ground plane (NED z, m): contact = crashed (see `outcome`)
//! tilt_limit_deg = 60.0        # tilt beyond it = lost_control; in (0, 180]
//! [[reference]]
//! t_s = 0.0
//! z_m = -1.0
//! ```

mod aids;
mod barometer;
mod error;
mod integral;
mod position;
mod sections;
mod setpoint;

pub use barometer::BarometerConfig;
pub use error::ScenarioError;
pub(crate) use error::invalid;
pub use integral::{AntiWindupChoice, IntegralConfig, MixerChoice};
pub use position::{MAX_POSITION_DELAY_S, PositionConfig, PositionKind};
pub use sections::*;
pub use setpoint::Setpoint;

use hoverlab_flight::estimators::FilterKind;
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// One closed-loop run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Name used in reports and file names.
    pub name: String,
    /// Simulated time after calibration (s).
    pub duration_s: f64,
    /// Seed of every random stream (the trial number selects the stream).
    #[serde(default = "default_seed")]
    pub seed: u64,
    /// Length of the start-up calibration with the vehicle held still (s); 0 starts
    /// every filter from the true initial attitude and zero bias instead.
    #[serde(default = "default_calibration_s")]
    pub calibration_s: f64,
    /// Vehicle file (TOML), relative to the scenario file; default: the paper's prototype.
    #[serde(default)]
    pub vehicle: Option<PathBuf>,
    /// Loop rates.
    #[serde(default)]
    pub rates: Rates,
    /// Sensor noise.
    #[serde(default)]
    pub noise: Noise,
    /// The accelerometer's centre-of-mass term: `physical` (the vehicle's own
    /// acceleration included; default) or `quasi-static` (gravity only, the
    /// paper's eq. 8 as it simulates it).
    #[serde(default)]
    pub accelerometer: AccelerometerModel,
    /// The controller in the loop.
    pub controller: ControllerConfig,
    /// Estimators run alongside the loop (scored, not fed back).
    #[serde(default)]
    pub estimators: Estimators,
    /// Initial condition.
    #[serde(default)]
    pub initial: Initial,
    /// Actuator delay.
    #[serde(default)]
    pub actuators: ActuatorConfig,
    /// The limits that decide the run's outcome (`crate::outcome`).
    #[serde(default)]
    pub limits: LimitsConfig,
    /// Wind, turbulence and gusts (`crate::disturbance`); none by default.
    #[serde(default)]
    pub disturbance: crate::disturbance::DisturbanceConfig,
    /// Parameter spreads of the true vehicle and battery sag (`crate::uncertainty`); none by default.
    #[serde(default)]
    pub uncertainty: crate::uncertainty::UncertaintyConfig,
    /// Timed set-points; each holds until the next, and a field left out keeps its previous value.
    #[serde(default)]
    pub reference: Vec<Setpoint>,
    /// The LQI in place of the DLQR (`[integral]`, [`IntegralConfig`]); off when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub integral: Option<IntegralConfig>,
    /// A barometer and the vertical Kalman filter (`[barometer]`, [`BarometerConfig`]); off when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub barometer: Option<BarometerConfig>,
    /// The position loop (`[position]`, [`PositionConfig`]); off when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub position: Option<PositionConfig>,
}

fn default_seed() -> u64 {
    1
}
fn default_calibration_s() -> f64 {
    2.0
}

impl Scenario {
    /// Parse and validate a scenario file's text.
    pub fn from_toml(text: &str) -> Result<Scenario, ScenarioError> {
        let s: Scenario = toml::from_str(text).map_err(|e| ScenarioError::Parse(e.to_string()))?;
        s.validate()?;
        Ok(s)
    }

    /// The scenario as TOML.
    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("a Scenario always serializes")
    }

    /// Check rates, durations, names and set-points, and the limits of bounded work
    /// ([`MAX_DURATION_S`], [`MAX_PHYSICS_HZ`]).
    pub fn validate(&self) -> Result<(), ScenarioError> {
        if !(self.duration_s.is_finite() && self.duration_s > 0.0) {
            return Err(invalid("duration_s", "must be a positive number of seconds"));
        }
        if self.duration_s > MAX_DURATION_S {
            return Err(invalid(
                "duration_s",
                format!("{} s is above the limit of {MAX_DURATION_S} s", self.duration_s),
            ));
        }
        if self.rates.physics_hz > MAX_PHYSICS_HZ {
            return Err(invalid(
                "rates.physics_hz",
                format!("{} Hz is above the limit of {MAX_PHYSICS_HZ} Hz", self.rates.physics_hz),
            ));
        }
        if !(self.calibration_s.is_finite() && self.calibration_s >= 0.0) {
            return Err(invalid("calibration_s", "must be zero or a positive number of seconds"));
        }
        let r = &self.rates;
        for (name, hz) in [
            ("rates.physics_hz", r.physics_hz),
            ("rates.sensor_hz", r.sensor_hz),
            ("rates.control_hz", r.control_hz),
        ] {
            if !(hz.is_finite() && hz > 0.0) {
                return Err(invalid(name, "must be a positive rate in Hz"));
            }
        }
        for (name, hz) in [("rates.sensor_hz", r.sensor_hz), ("rates.control_hz", r.control_hz)] {
            let ratio = r.physics_hz / hz;
            if (ratio - ratio.round()).abs() > 1e-9 || ratio.round() < 1.0 {
                return Err(invalid(
                    name,
                    format!(
                        "must divide rates.physics_hz = {} into a whole number of steps",
                        r.physics_hz
                    ),
                ));
            }
        }
        let known = |n: &str| n == "all" || FilterKind::from_name(n).is_some();
        for n in &self.estimators.alongside {
            if !known(n) {
                return Err(invalid(
                    "estimators.alongside",
                    format!("unknown estimator `{n}` (known: {})", filter_names()),
                ));
            }
        }
        if self.controller.kind == ControllerKind::Dlqr8 && self.controller.feedback != TRUTH_FEEDBACK {
            match FilterKind::from_name(&self.controller.feedback) {
                None => {
                    return Err(invalid(
                        "controller.feedback",
                        format!(
                            "unknown estimator `{}` (known: {}, or `{TRUTH_FEEDBACK}`)",
                            self.controller.feedback,
                            filter_names()
                        ),
                    ));
                }
                Some(FilterKind::LinearKf) => {
                    return Err(invalid(
                        "controller.feedback",
                        "linear-kf cannot feed dlqr8 (it needs the PWM of the step it is computing)",
                    ));
                }
                Some(_) => {}
            }
        }
        if let Some(bw) = self.noise.bandwidth_hz
            && !(bw.is_finite() && bw > 0.0)
        {
            return Err(invalid("noise.bandwidth_hz", "must be a positive number of Hz"));
        }
        let mut last = f64::NEG_INFINITY;
        for (i, sp) in self.reference.iter().enumerate() {
            if !sp.t_s.is_finite() || sp.t_s < last {
                return Err(invalid(
                    &format!("reference[{i}].t_s"),
                    "set-point times must be finite and non-decreasing",
                ));
            }
            last = sp.t_s;
            if sp.fields_si().iter().flatten().any(|x| !x.is_finite()) {
                return Err(invalid(&format!("reference[{i}]"), "set-point values must be finite"));
            }
        }
        let lat = self.actuators.latency_s;
        if !(lat.is_finite() && lat >= 0.0) {
            return Err(invalid(
                "actuators.latency_s",
                format!("must be a finite number of seconds ≥ 0 (got {lat})"),
            ));
        }
        let tilt = self.limits.tilt_limit_deg;
        if !(tilt.is_finite() && tilt > 0.0 && tilt <= 180.0) {
            return Err(invalid(
                "limits.tilt_limit_deg",
                format!("must lie in (0, 180] degrees (got {tilt})"),
            ));
        }
        if !self.limits.ground_z_m.is_finite() {
            return Err(invalid("limits.ground_z_m", "must be a finite NED z in metres"));
        }
        let i = &self.initial;
        if i.pos_ned_m
            .iter()
            .chain(&i.vel_body_m_s)
            .chain(&i.euler_deg)
            .chain(&i.omega_body_deg_s)
            .any(|x| !x.is_finite())
        {
            return Err(invalid("initial", "values must be finite"));
        }
        self.disturbance.validate()?;
        self.uncertainty.validate()?;
        self.validate_aids()
    }

    /// Estimators to run alongside, with `all` expanded (linear-kf included: in
    /// simulation the PWM is known).
    pub fn alongside(&self) -> Vec<FilterKind> {
        let mut out = Vec::new();
        for n in &self.estimators.alongside {
            if n == "all" {
                out.extend(FilterKind::ALL);
            } else if let Some(k) = FilterKind::from_name(n) {
                out.push(k);
            }
        }
        out.sort();
        out.dedup();
        out
    }

    /// The parameters of an estimator in the loop (`in_loop`: `estimators.feedback_params` when
    /// loaded, else the paper's feedback tuning, eq. 26) or alongside it (the paper's tuning).
    pub fn filter_params(&self, in_loop: bool) -> hoverlab_flight::estimators::any::FilterParams<f64> {
        match (&self.estimators.feedback_params, in_loop) {
            (Some(p), true) => p.clone(),
            _ => crate::closed_loop::filter_params(in_loop),
        }
    }

    /// The reference in the paper's state order (SI) at time `t`.
    pub fn reference_at(&self, t: f64, initial_ref: &[f64; 12]) -> [f64; 12] {
        let mut x = *initial_ref;
        for sp in self.reference.iter().take_while(|sp| sp.t_s <= t) {
            for (xi, f) in x.iter_mut().zip(sp.fields_si()) {
                if let Some(v) = f {
                    *xi = v;
                }
            }
        }
        x
    }
}

fn filter_names() -> String {
    let mut s: Vec<&str> = FilterKind::ALL.iter().map(|k| k.name()).collect();
    s.push("all");
    s.join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;

    const EXAMPLE: &str = r#"
name = "t"
duration_s = 5.0
[controller]
kind = "lqr12"
[[reference]]
t_s = 0.0
z_m = -1.0
[[reference]]
t_s = 2.0
x_m = 1.0
yaw_deg = 90.0
"#;

    #[test]
    fn example_parses_and_holds_set_points() {
        let s = Scenario::from_toml(EXAMPLE).unwrap();
        let r0 = [0.0; 12];
        let a = s.reference_at(1.0, &r0);
        assert_eq!(a[8], -1.0);
        assert_eq!(a[6], 0.0);
        let b = s.reference_at(3.0, &r0);
        assert_eq!((b[6], b[8]), (1.0, -1.0));
        assert!((b[11] - std::f64::consts::FRAC_PI_2).abs() < 1e-15);
        assert_eq!(Scenario::from_toml(&s.to_toml()).unwrap(), s);
    }

    #[test]
    fn bad_scenarios_name_the_field() {
        let e = Scenario::from_toml(&EXAMPLE.replace("duration_s = 5.0", "duration_s = -1.0")).unwrap_err();
        assert!(e.to_string().contains("duration_s"), "{e}");
        let e = Scenario::from_toml(&format!("{EXAMPLE}\n[rates]\nsensor_hz = 300.0\n")).unwrap_err();
        assert!(e.to_string().contains("rates.sensor_hz"), "{e}");
        let e = Scenario::from_toml(&format!("{EXAMPLE}\n[estimators]\nalongside = [\"kalman\"]\n")).unwrap_err();
        assert!(e.to_string().contains("kalman"), "{e}");
        let e = Scenario::from_toml(&EXAMPLE.replace("t_s = 2.0", "t_s = -2.0")).unwrap_err();
        assert!(e.to_string().contains("reference[1].t_s"), "{e}");
        for bad in ["-0.01", "nan"] {
            let e = Scenario::from_toml(&format!("{EXAMPLE}\n[actuators]\nlatency_s = {bad}\n")).unwrap_err();
            assert!(e.to_string().contains("actuators.latency_s"), "{e}");
        }
        for bad in ["0.0", "-5.0", "180.5", "nan"] {
            let e = Scenario::from_toml(&format!("{EXAMPLE}\n[limits]\ntilt_limit_deg = {bad}\n")).unwrap_err();
            assert!(e.to_string().contains("limits.tilt_limit_deg"), "{e}");
        }
        assert!(Scenario::from_toml(&format!("{EXAMPLE}\n[limits]\ntilt_limit_deg = 180.0\n")).is_ok());
        let e = Scenario::from_toml(&EXAMPLE.replace("kind = \"lqr12\"", "kind = \"pid\"")).unwrap_err();
        assert!(e.to_string().contains("pid"), "{e}");
    }
}
