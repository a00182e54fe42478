//! Disturbances of a run (scenario `[disturbance]`), all off by default: a steady wind, Dryden
//! turbulence (MIL-F-8785C / MIL-HDBK-1797, [`dryden`]) and discrete gusts ([`gust`]). Their sum
//! is the air's velocity `W^I` (NED), held through each physics step; it acts on the vehicle
//! through its drag, linear in the airspeed, `F^B = −diag(c) (V^B − S W^I)`
//! (`hoverlab_model::params::Drag`, the plant's `wind_ned_m_s`). A vehicle without drag does
//! not feel the wind, so a scenario with wind and such a vehicle is refused.
//!
//! ```toml
//! [disturbance.wind]
//! velocity_ned_m_s = [2.0, 0.0, 0.0]     # steady, towards the north
//! [disturbance.turbulence]
//! intensity_m_s = 1.0                    # σ_u = σ_v = σ_w (or sigma_m_s = [σu, σv, σw])
//! # scale_lengths_m = [40.0, 40.0, 3.0]  # default: MIL-F-8785C low altitude at altitude_m (10 ft)
//! # speed_m_s = 2.0                      # default: the steady wind's speed
//! [[disturbance.gust]]
//! start_s = 10.0
//! duration_s = 2.0
//! amplitude_ned_m_s = [0.0, 3.0, 0.0]
//! shape = "one-minus-cosine"             # or "step"
//! ```
//!
//! The turbulence is seeded: stream [`TURBULENCE_STREAM`] of the trial (the scenario's seed,
//! the trial number), so a trial's wind does not depend on the thread count or on the sensors.

pub mod dryden;
pub mod gust;
pub mod wind;

pub use dryden::Dryden;
pub use gust::{Gust, GustShape};
pub use wind::{SteadyWind, Turbulence};

use crate::scenario::{ScenarioError, invalid};
use hoverlab_model::Vehicle;
use nalgebra::Vector3;
use rand::SeedableRng;
use rand_chacha::ChaCha20Rng;
use serde::{Deserialize, Serialize};

/// The trial's random stream for the turbulence (after the sensors' streams 0–4 of
/// `hoverlab_model::sensors::noise`; 16 per trial).
pub const TURBULENCE_STREAM: u64 = 8;

/// The random stream `stream` of trial `trial` (ChaCha20, the sensors' scheme: stream
/// `trial · 16 + stream`).
pub fn trial_rng(seed: u64, trial: u64, stream: u64) -> ChaCha20Rng {
    let mut rng = ChaCha20Rng::seed_from_u64(seed);
    rng.set_stream(
        trial
            .wrapping_mul(hoverlab_model::sensors::noise::STREAMS_PER_TRIAL)
            .wrapping_add(stream),
    );
    rng
}

/// Scenario `[disturbance]`: nothing by default.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DisturbanceConfig {
    /// steady wind
    #[serde(skip_serializing_if = "Option::is_none")]
    pub wind: Option<SteadyWind>,
    /// Dryden turbulence
    #[serde(skip_serializing_if = "Option::is_none")]
    pub turbulence: Option<Turbulence>,
    /// discrete gusts
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub gust: Vec<Gust>,
}

fn finite3(field: &str, v: &[f64; 3]) -> Result<(), ScenarioError> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(invalid(field, "values must be finite (m/s)"))
    }
}

impl DisturbanceConfig {
    /// Is there any disturbance at all?
    pub fn any(&self) -> bool {
        self.wind.is_some() || self.turbulence.is_some() || !self.gust.is_empty()
    }

    /// The steady wind (NED, m/s; zero without one).
    pub fn steady(&self) -> [f64; 3] {
        self.wind.map_or([0.0; 3], |w| w.velocity_ned_m_s)
    }

    /// Check every value; the error names the field.
    pub fn validate(&self) -> Result<(), ScenarioError> {
        if let Some(w) = &self.wind {
            finite3("disturbance.wind.velocity_ned_m_s", &w.velocity_ned_m_s)?;
        }
        if let Some(t) = &self.turbulence {
            let f = "disturbance.turbulence";
            match (t.intensity_m_s, t.sigma_m_s) {
                (Some(_), Some(_)) => {
                    return Err(invalid(f, "give intensity_m_s or sigma_m_s, not both"));
                }
                (None, None) => return Err(invalid(f, "needs intensity_m_s or sigma_m_s")),
                (Some(i), None) if !(i.is_finite() && i >= 0.0) => {
                    return Err(invalid(
                        &format!("{f}.intensity_m_s"),
                        format!("must be a finite number of m/s ≥ 0 (got {i})"),
                    ));
                }
                (None, Some(s)) if !s.iter().all(|x| x.is_finite() && *x >= 0.0) => {
                    return Err(invalid(
                        &format!("{f}.sigma_m_s"),
                        "each σ must be a finite number of m/s ≥ 0",
                    ));
                }
                _ => {}
            }
            if let Some(l) = t.scale_lengths_m
                && !l.iter().all(|x| x.is_finite() && *x > 0.0)
            {
                return Err(invalid(
                    &format!("{f}.scale_lengths_m"),
                    "each scale length must be a positive number of metres",
                ));
            }
            if let Some(h) = t.altitude_m
                && !(h.is_finite() && h > 0.0)
            {
                return Err(invalid(
                    &format!("{f}.altitude_m"),
                    "must be a positive number of metres",
                ));
            }
            let speed = self.turbulence_speed_m_s();
            if !(speed.is_finite() && speed > 0.0) {
                return Err(invalid(
                    &format!("{f}.speed_m_s"),
                    format!(
                        "must be a positive speed in m/s (got {speed}; without it, the steady wind's speed is used, \
                         and there is none): the Dryden filters pass the frozen turbulence at this speed"
                    ),
                ));
            }
        }
        for (i, g) in self.gust.iter().enumerate() {
            let f = format!("disturbance.gust[{i}]");
            if !(g.start_s.is_finite() && g.start_s >= 0.0) {
                return Err(invalid(
                    &format!("{f}.start_s"),
                    "must be a finite number of seconds ≥ 0",
                ));
            }
            if !(g.duration_s.is_finite() && g.duration_s > 0.0) {
                return Err(invalid(
                    &format!("{f}.duration_s"),
                    "must be a positive number of seconds",
                ));
            }
            finite3(&format!("{f}.amplitude_ned_m_s"), &g.amplitude_ned_m_s)?;
        }
        Ok(())
    }

    /// The speed the turbulence passes at (m/s): `speed_m_s`, else the steady wind's speed.
    pub fn turbulence_speed_m_s(&self) -> f64 {
        let steady = Vector3::from(self.steady()).norm();
        self.turbulence.and_then(|t| t.speed_m_s).unwrap_or(steady)
    }

    /// A disturbance needs a vehicle with drag to act on (the message names both fields).
    pub fn check_vehicle(&self, vehicle: &Vehicle) -> Result<(), String> {
        if self.any() && vehicle.drag.linear_n_s_m.iter().all(|c| *c == 0.0) {
            return Err(
                "scenario section [disturbance] has wind, but the vehicle's drag.linear_n_s_m is [0, 0, 0]: \
                        the wind acts through the drag only; give the vehicle file a [drag] section"
                    .into(),
            );
        }
        Ok(())
    }
}

/// The air's velocity over a run: steady + turbulence + gusts, advanced one physics step at a time.
#[derive(Clone, Debug)]
pub struct WindField {
    steady: [f64; 3],
    /// turbulence filters, the rotation turbulence axes → NED (cos χ, sin χ), and its stream
    turbulence: Option<(Dryden, [f64; 2], ChaCha20Rng)>,
    gusts: Vec<Gust>,
}

impl WindField {
    /// The field of `cfg` for trial `trial`, stepped every `dt` (s).
    pub fn new(cfg: &DisturbanceConfig, seed: u64, trial: u64, dt: f64) -> Self {
        let steady = cfg.steady();
        let turbulence = cfg.turbulence.map(|t| {
            let mut rng = trial_rng(seed, trial, TURBULENCE_STREAM);
            let d = Dryden::new(t.sigma(), t.scale_lengths(), cfg.turbulence_speed_m_s(), dt, &mut rng);
            let chi = if steady[0] == 0.0 && steady[1] == 0.0 {
                0.0
            } else {
                steady[1].atan2(steady[0])
            };
            (d, [chi.cos(), chi.sin()], rng)
        });
        WindField {
            steady,
            turbulence,
            gusts: cfg.gust.clone(),
        }
    }

    /// The wind (NED, m/s) over the step that starts at `t_s`; advances the turbulence by one step.
    pub fn next(&mut self, t_s: f64) -> Vector3<f64> {
        let mut w = Vector3::from(self.steady);
        if let Some((d, [c, s], rng)) = &mut self.turbulence {
            let [u, v, wd] = d.step(rng);
            w += Vector3::new(u * *c - v * *s, u * *s + v * *c, wd);
        }
        for g in &self.gusts {
            w += Vector3::from(g.at(t_s));
        }
        w
    }
}
