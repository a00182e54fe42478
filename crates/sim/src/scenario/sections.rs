//! The scenario's sections of rates, noise, controller, estimators, initial condition,
//! actuator delay and limits (see [`super`] for the file format).

use hoverlab_flight::estimators::any::FilterParams;
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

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
    /// Controller file (TOML, the `hoverlab design --controller` format: weights, `plant`),
    /// relative to the scenario file; default: the paper's design. The command line's
    /// `--controller` takes precedence. Read by the caller (`hoverlab simulate`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub file: Option<PathBuf>,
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
    /// Parameters of the feedback estimator (TOML, the `hoverlab tune` / `--filter-config`
    /// format: `[ekf]`, `[mekf]`, … sections), relative to the scenario file; the fields it
    /// gives replace those of the loop's tuning (eq. 26 for `ekf`). Read by the caller, who puts
    /// the result in `feedback_params`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub feedback_config: Option<PathBuf>,
    /// The feedback estimator's parameters as loaded from `feedback_config` (not in the file).
    #[serde(skip)]
    pub feedback_params: Option<FilterParams<f64>>,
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
