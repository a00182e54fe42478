//! Steady wind and the turbulence settings of a scenario (`[disturbance.wind]`,
//! `[disturbance.turbulence]`); the turbulence itself is [`super::dryden`].

use serde::{Deserialize, Serialize};

/// A steady wind (scenario `[disturbance.wind]`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SteadyWind {
    /// the air's velocity, NED (m/s): `[3, 0, 0]` blows towards the north
    pub velocity_ned_m_s: [f64; 3],
}

/// Dryden turbulence settings (scenario `[disturbance.turbulence]`; MIL-F-8785C).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Turbulence {
    /// σ_u = σ_v = σ_w (m/s), ≥ 0; or give `sigma_m_s`
    #[serde(skip_serializing_if = "Option::is_none")]
    pub intensity_m_s: Option<f64>,
    /// σ_u, σ_v, σ_w (m/s), each ≥ 0 (u along the mean wind, v across it, w down)
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sigma_m_s: Option<[f64; 3]>,
    /// L_u, L_v, L_w (m), each > 0; default: the low-altitude form at `altitude_m`
    #[serde(skip_serializing_if = "Option::is_none")]
    pub scale_lengths_m: Option<[f64; 3]>,
    /// altitude (m) of the low-altitude scale lengths, > 0; default 3.048 (10 ft, the form's floor;
    /// below 10 ft the form is held at 10 ft)
    #[serde(skip_serializing_if = "Option::is_none")]
    pub altitude_m: Option<f64>,
    /// speed (m/s, > 0) at which the frozen turbulence passes the vehicle (Taylor's hypothesis);
    /// default the steady wind's speed (a hovering vehicle's airspeed)
    #[serde(skip_serializing_if = "Option::is_none")]
    pub speed_m_s: Option<f64>,
}

/// Default altitude of the low-altitude scale lengths (m): 10 ft.
pub const DEFAULT_TURBULENCE_ALTITUDE_M: f64 = 3.048;

impl Turbulence {
    /// σ_u, σ_v, σ_w (m/s).
    pub fn sigma(&self) -> [f64; 3] {
        self.sigma_m_s.unwrap_or([self.intensity_m_s.unwrap_or(0.0); 3])
    }

    /// L_u, L_v, L_w (m).
    pub fn scale_lengths(&self) -> [f64; 3] {
        self.scale_lengths_m.unwrap_or_else(|| {
            super::dryden::low_altitude_scale_lengths_m(self.altitude_m.unwrap_or(DEFAULT_TURBULENCE_ALTITUDE_M))
        })
    }
}
