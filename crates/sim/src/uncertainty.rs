//! Parameter uncertainty of the true vehicle (scenario `[uncertainty]`), drawn per trial while
//! the controller keeps the nominal design, and battery sag. Every spread is the half-width of
//! a uniform draw: a relative spread `r` draws `x (1 + r u)`, an absolute spread `a` draws
//! `x + a u`, `u` uniform in [−1, 1), one draw per parameter (per axis, per motor), from the
//! trial's stream [`UNCERTAINTY_STREAM`] (the scenario's seed and the trial number: the same
//! draws at any thread count). All spreads are 0 by default.
//!
//! ```toml
//! [uncertainty]
//! mass_rel = 0.10          # m
//! inertia_rel = 0.10       # each of Ixx, Iyy, Izz (the largest then held to the sum of the other two)
//! motor_gain_rel = 0.10    # each motor's k_i, the slope of its static curve at PWM_0 (Table II)
//! motor_tau_rel = 0.20     # each motor's τ (eq. 12)
//! dead_zone_us = 5.0       # each motor's PWM_d (µs, absolute)
//! trim_us = 5.0            # each motor's PWM_0, the PWM that gives ω0 (µs, absolute)
//! compass_bias = 0.02      # each axis of the hard-iron bias (unit of the field, absolute)
//! range_bias_cm = 1.0      # the range finder's offset c (cm, absolute)
//! battery_sag = 0.05       # every motor's speed falls linearly to (1 − 0.05) of it over duration_s
//! ```
//!
//! Motor `i`'s true static curve passes through (PWM_0,i + δ_i, ω0) with slope f_i k_i, ω0 the
//! *nominal* vehicle's hover speed (the curve is the motor's, not the airframe's): a heavier
//! vehicle needs more PWM than the nominal trim, and the controller keeps the nominal PWM_0. The gyroscope's
//! bias is already drawn per trial (`gyro.bias_initial_std_deg_s` of the vehicle file); the
//! accelerometer model has no bias (paper section II-C-2), so there is none to draw.

use crate::disturbance::trial_rng;
use crate::scenario::{ScenarioError, invalid};
use hoverlab_model::actuators::MotorCurve;
use hoverlab_model::{Plant, PlantState, Vehicle};
use rand_chacha::ChaCha20Rng;
use rand_distr::{Distribution, StandardUniform};
use serde::{Deserialize, Serialize};

/// The trial's random stream for the uncertainty draws.
pub const UNCERTAINTY_STREAM: u64 = 9;

/// Scenario `[uncertainty]`: half-widths of uniform draws (0 = the nominal value).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct UncertaintyConfig {
    /// relative spread of the mass, in [0, 1)
    pub mass_rel: f64,
    /// relative spread of each principal moment of inertia, in [0, 1)
    pub inertia_rel: f64,
    /// relative spread of each motor's gain k_i, in [0, 1)
    pub motor_gain_rel: f64,
    /// relative spread of each motor's time constant τ, in [0, 1)
    pub motor_tau_rel: f64,
    /// absolute spread of each motor's dead zone PWM_d (µs), ≥ 0
    pub dead_zone_us: f64,
    /// absolute spread of each motor's trim PWM_0 (µs), ≥ 0
    pub trim_us: f64,
    /// absolute spread of each axis of the compass's hard-iron bias (unit of the field), ≥ 0
    pub compass_bias: f64,
    /// absolute spread of the range finder's offset c (cm), ≥ 0
    pub range_bias_cm: f64,
    /// fraction of motor speed lost at the end of the run (linear in time), in [0, 1)
    pub battery_sag: f64,
}

impl UncertaintyConfig {
    /// Is any parameter drawn?
    pub fn any_draw(&self) -> bool {
        [
            self.mass_rel,
            self.inertia_rel,
            self.motor_gain_rel,
            self.motor_tau_rel,
            self.dead_zone_us,
            self.trim_us,
            self.compass_bias,
            self.range_bias_cm,
        ]
        .iter()
        .any(|x| *x != 0.0)
    }

    /// Check every spread; the error names the field.
    pub fn validate(&self) -> Result<(), ScenarioError> {
        for (name, x) in [
            ("mass_rel", self.mass_rel),
            ("inertia_rel", self.inertia_rel),
            ("motor_gain_rel", self.motor_gain_rel),
            ("motor_tau_rel", self.motor_tau_rel),
            ("battery_sag", self.battery_sag),
        ] {
            if !(x.is_finite() && (0.0..1.0).contains(&x)) {
                return Err(invalid(
                    &format!("uncertainty.{name}"),
                    format!("a relative spread must lie in [0, 1), i.e. below 100 % (got {x})"),
                ));
            }
        }
        for (name, x) in [
            ("dead_zone_us", self.dead_zone_us),
            ("trim_us", self.trim_us),
            ("compass_bias", self.compass_bias),
            ("range_bias_cm", self.range_bias_cm),
        ] {
            if !(x.is_finite() && x >= 0.0) {
                return Err(invalid(
                    &format!("uncertainty.{name}"),
                    format!("an absolute spread must be a finite number ≥ 0 (got {x})"),
                ));
            }
        }
        Ok(())
    }

    /// The motor-speed factor of battery sag at `t_s` of a run of `duration_s`:
    /// `1 − battery_sag · t / duration`.
    pub fn sag_factor(&self, t_s: f64, duration_s: f64) -> f64 {
        1.0 - self.battery_sag * (t_s / duration_s).clamp(0.0, 1.0)
    }
}

/// One trial's draws (factors are 1 and offsets 0 at the nominal vehicle).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Draw {
    /// mass factor
    pub mass: f64,
    /// inertia factors (before the triangle inequality is enforced)
    pub inertia: [f64; 3],
    /// motor gain factors
    pub motor_gain: [f64; 4],
    /// motor time-constant factors
    pub motor_tau: [f64; 4],
    /// dead-zone offsets (µs)
    pub dead_zone_us: [f64; 4],
    /// trim offsets (µs)
    pub trim_us: [f64; 4],
    /// hard-iron bias offsets
    pub compass_bias: [f64; 3],
    /// range-finder offset (cm)
    pub range_bias_cm: f64,
}

fn u(rng: &mut ChaCha20Rng) -> f64 {
    let x: f64 = StandardUniform.sample(rng);
    2.0 * x - 1.0
}

impl Draw {
    /// The draws of trial `trial` (fixed order: mass, inertia ×3, gain ×4, τ ×4, dead zone ×4,
    /// compass ×3, range, trim ×4).
    pub fn of_trial(cfg: &UncertaintyConfig, seed: u64, trial: u64) -> Draw {
        let mut rng = trial_rng(seed, trial, UNCERTAINTY_STREAM);
        let r = &mut rng;
        let mass = 1.0 + cfg.mass_rel * u(r);
        let inertia = [(); 3].map(|_| 1.0 + cfg.inertia_rel * u(r));
        let motor_gain = [(); 4].map(|_| 1.0 + cfg.motor_gain_rel * u(r));
        let motor_tau = [(); 4].map(|_| 1.0 + cfg.motor_tau_rel * u(r));
        let dead_zone_us = [(); 4].map(|_| cfg.dead_zone_us * u(r));
        let compass_bias = [(); 3].map(|_| cfg.compass_bias * u(r));
        let range_bias_cm = cfg.range_bias_cm * u(r);
        let trim_us = [(); 4].map(|_| cfg.trim_us * u(r));
        Draw {
            trim_us,
            mass,
            inertia,
            motor_gain,
            motor_tau,
            dead_zone_us,
            compass_bias,
            range_bias_cm,
        }
    }

    /// The true vehicle of this draw (the vehicle file's curves are rebuilt in
    /// [`true_plant`]); its sensors' parameters are the ones [`hoverlab_model::SensorSuite`] reads.
    pub fn vehicle(&self, nominal: &Vehicle) -> Vehicle {
        let mut v = nominal.clone();
        v.rigid_body.mass_kg *= self.mass;
        let mut i = [0, 1, 2].map(|k| v.rigid_body.inertia_kg_m2[k] * self.inertia[k]);
        for k in 0..3 {
            i[k] = i[k].min(i[(k + 1) % 3] + i[(k + 2) % 3]);
        }
        v.rigid_body.inertia_kg_m2 = i;
        for k in 0..4 {
            v.motors.dead_zone_us[k] += self.dead_zone_us[k];
            v.motors.pwm0_us[k] += self.trim_us[k];
        }
        for k in 0..3 {
            v.compass.hard_iron_bias[k] += self.compass_bias[k];
        }
        v.range_finder.c_cm += self.range_bias_cm;
        v
    }
}

/// The trial's true plant in `state` and the vehicle its sensors see: `nominal` itself without
/// draws; else the drawn vehicle, with motor `i`'s curve through (PWM_0,i + δ_i, ω0) with slope
/// f_i k_i (`ω0` the nominal hover speed, `f_i` the gain factor) and its τ times the drawn factor.
///
/// # Errors
/// A draw that breaks the vehicle's rules (e.g. a dead zone pushed above PWM_0), named.
pub fn true_plant(
    cfg: &UncertaintyConfig,
    nominal: &Vehicle,
    state: PlantState,
    seed: u64,
    trial: u64,
) -> Result<(Plant, Vehicle), String> {
    if !cfg.any_draw() {
        return Ok((Plant::new(nominal.clone(), state), nominal.clone()));
    }
    let d = Draw::of_trial(cfg, seed, trial);
    let v = d.vehicle(nominal);
    v.validate()
        .map_err(|e| format!("trial {trial}'s [uncertainty] draw gives an invalid vehicle: {e}"))?;
    let mut plant = Plant::new(v.clone(), state);
    let w0 = nominal.hover_omega_rad_s();
    let m = &v.motors;
    for k in 0..4 {
        plant.actuators.curves[k] = MotorCurve::new(
            k + 1,
            m.dead_zone_us[k],
            m.pwm0_us[k],
            d.motor_gain[k] * m.gain_rad_s_per_us[k],
            w0,
            m.omega_max_rad_s,
        )
        .map_err(|e| format!("trial {trial}'s [uncertainty] draw: motor {}: {e}", k + 1))?;
        plant.actuators.tau_scale[k] = d.motor_tau[k];
    }
    Ok((plant, v))
}
