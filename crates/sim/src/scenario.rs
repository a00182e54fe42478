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

use hoverlab_flight::estimators::FilterKind;
use serde::{Deserialize, Serialize};
use std::path::PathBuf;
use thiserror::Error;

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
    /// Timed set-points; each holds until the next, and a field left out keeps its previous value.
    #[serde(default)]
    pub reference: Vec<Setpoint>,
}

fn default_seed() -> u64 {
    1
}
fn default_calibration_s() -> f64 {
    2.0
}

/// Loop rates (DESIGN: physics 1 kHz, sensors 100 Hz, control 50 Hz).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Rates {
    /// physics (RK4) rate (Hz)
    pub physics_hz: f64,
    /// sensor and estimator rate (Hz)
    pub sensor_hz: f64,
    /// controller and PWM rate (Hz)
    pub control_hz: f64,
}

impl Default for Rates {
    fn default() -> Self {
        Rates {
            physics_hz: 1000.0,
            sensor_hz: 100.0,
            control_hz: 50.0,
        }
    }
}

/// Sensor noise.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Noise {
    /// noise and bias on every sensor
    pub enabled: bool,
    /// Equivalent noise bandwidth (Hz): each white-noise sample has variance
    /// `PSD · bandwidth_hz`. Left out, it is the sensor rate (DESIGN: a PSD sampled at
    /// fs has variance `PSD · fs`). The paper's simulation implies 1 Hz (variance =
    /// the PSD number; see `SensorSuite::with_noise_bandwidth_hz`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub bandwidth_hz: Option<f64>,
}

impl Default for Noise {
    fn default() -> Self {
        Noise {
            enabled: true,
            bandwidth_hz: None,
        }
    }
}

/// The accelerometer's centre-of-mass term (see `hoverlab_model::sensors::accelerometer::AccelModel`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum AccelerometerModel {
    /// specific force of the vehicle's motion: a drag-free quadrotor reads ≈ (0, 0, −T/m) at any tilt
    #[default]
    Physical,
    /// gravity only, `−S g` (paper eq. 8 near hover, as the paper simulates it)
    QuasiStatic,
}

/// Actuator delay (scenario `[actuators]`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ActuatorConfig {
    /// Input latency (s): each command reaches the motors this long after the
    /// controller computed it (compute + ESC). Applied at the physics step, so it is
    /// rounded to a whole number of physics periods. Default 0 (the paper's).
    pub latency_s: f64,
}

/// The limits of a run (scenario `[limits]`; see `crate::outcome`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LimitsConfig {
    /// Ground plane (NED z, m); default 0 (height 0).
    pub ground_z_m: f64,
    /// Tilt limit (deg), in (0, 180]; default 60.
    pub tilt_limit_deg: f64,
}

/// Longest scenario (s): a run records its series in memory, about 16 KB per simulated second,
/// so an hour is about 60 MB per trial.
pub const MAX_DURATION_S: f64 = 3600.0;

/// Highest physics rate (Hz): 100 kHz resolves motor time constants down to 10 µs (the
/// paper's is 0.162 s); above it a run is only slower (1e9 Hz would run for days).
pub const MAX_PHYSICS_HZ: f64 = 100_000.0;

/// Default tilt limit (deg): beyond 60° a quadrotor's vertical thrust is below half
/// its thrust and the near-hover controllers of the paper have no model of it.
pub const TILT_LIMIT_DEFAULT_DEG: f64 = 60.0;

impl Default for LimitsConfig {
    fn default() -> Self {
        LimitsConfig {
            ground_z_m: 0.0,
            tilt_limit_deg: TILT_LIMIT_DEFAULT_DEG,
        }
    }
}

/// Which controller closes the loop.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ControllerKind {
    /// The 12-state continuous LQR of eq. (14) on the true (ideal) states.
    Lqr12,
    /// The 8-state discrete LQR of eq. (25) on estimates.
    Dlqr8,
}

/// Which range-finder model feeds the height.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum RangeFinderChoice {
    /// the vehicle file's model (the real sensor by default)
    Vehicle,
    /// the real sensor: Fig. 3 curve, integer counts, limited range
    Real,
    /// the paper's idealized sensor
    Ideal,
}

/// The controller in the loop.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerConfig {
    /// `lqr12` or `dlqr8`
    pub kind: ControllerKind,
    /// Estimator feeding `dlqr8` (attitude and bias-corrected rates). Default: `ekf`
    /// with the paper's feedback tuning, eq. (26). [`TRUTH_FEEDBACK`] feeds the true
    /// states instead (no estimator in the loop).
    #[serde(default = "default_feedback")]
    pub feedback: String,
    /// Range finder feeding the height for `dlqr8`.
    #[serde(default = "default_range_finder")]
    pub range_finder: RangeFinderChoice,
}

/// `controller.feedback` value that feeds `dlqr8` the true 8 states.
pub const TRUTH_FEEDBACK: &str = "truth";

fn default_feedback() -> String {
    "ekf".into()
}
fn default_range_finder() -> RangeFinderChoice {
    RangeFinderChoice::Vehicle
}

/// Estimators run alongside the loop.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Estimators {
    /// names (`ekf`, `mekf`, …) or `["all"]`
    #[serde(default)]
    pub alongside: Vec<String>,
}

/// Initial condition.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Initial {
    /// position NED (m); height is −z
    pub pos_ned_m: [f64; 3],
    /// body velocity (m/s)
    pub vel_body_m_s: [f64; 3],
    /// roll, pitch, yaw (deg)
    pub euler_deg: [f64; 3],
    /// body rates (deg/s)
    pub omega_body_deg_s: [f64; 3],
}

impl Default for Initial {
    fn default() -> Self {
        Initial {
            pos_ned_m: [0.0, 0.0, -1.0],
            vel_body_m_s: [0.0; 3],
            euler_deg: [0.0; 3],
            omega_body_deg_s: [0.0; 3],
        }
    }
}

/// A set-point from `t_s` on; any subset of the 12 states of eq. (13).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Setpoint {
    /// time from which it holds (s)
    pub t_s: f64,
    /// body velocity U (m/s)
    pub u_m_s: Option<f64>,
    /// body velocity V (m/s)
    pub v_m_s: Option<f64>,
    /// body velocity W (m/s)
    pub w_m_s: Option<f64>,
    /// roll rate P (deg/s)
    pub p_deg_s: Option<f64>,
    /// pitch rate Q (deg/s)
    pub q_deg_s: Option<f64>,
    /// yaw rate R (deg/s)
    pub r_deg_s: Option<f64>,
    /// north X (m)
    pub x_m: Option<f64>,
    /// east Y (m)
    pub y_m: Option<f64>,
    /// down Z (m); hover at 1 m is −1
    pub z_m: Option<f64>,
    /// roll φ (deg)
    pub roll_deg: Option<f64>,
    /// pitch θ (deg)
    pub pitch_deg: Option<f64>,
    /// yaw ψ (deg)
    pub yaw_deg: Option<f64>,
}

impl Setpoint {
    /// The fields in the paper's state order (eq. 13), SI units (rad, rad/s).
    pub fn fields_si(&self) -> [Option<f64>; 12] {
        let d = |x: Option<f64>| x.map(f64::to_radians);
        [
            self.u_m_s,
            self.v_m_s,
            self.w_m_s,
            d(self.p_deg_s),
            d(self.q_deg_s),
            d(self.r_deg_s),
            self.x_m,
            self.y_m,
            self.z_m,
            d(self.roll_deg),
            d(self.pitch_deg),
            d(self.yaw_deg),
        ]
    }
}

/// Why a scenario was refused.
#[derive(Debug, Error, PartialEq)]
pub enum ScenarioError {
    /// TOML syntax, unknown or missing field, wrong type.
    #[error("scenario: {0}")]
    Parse(String),
    /// A value breaks a rule.
    #[error("scenario field `{field}`: {rule}")]
    Invalid {
        /// the field
        field: String,
        /// what is wrong
        rule: String,
    },
}

fn invalid(field: &str, rule: impl Into<String>) -> ScenarioError {
    ScenarioError::Invalid {
        field: field.into(),
        rule: rule.into(),
    }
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
        Ok(())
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
