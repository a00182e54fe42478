//! Discrete gusts: the "1-cosine" shape of MIL-F-8785C section 3.7.2.4 (there a ramp to the
//! full amplitude; here, as in CS-25.341(a), up and back down over the duration) or a step.
//!
//! ```text
//! one-minus-cosine: v(t) = A / 2 · (1 − cos(2π (t − t0) / d))   for t0 ≤ t ≤ t0 + d, else 0
//! step:             v(t) = A                                    for t0 ≤ t < t0 + d, else 0
//! ```

use serde::{Deserialize, Serialize};

/// The gust's time history.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum GustShape {
    /// `A/2 (1 − cos(2π t'/d))`: rises to A at half the duration and falls back to 0
    #[default]
    OneMinusCosine,
    /// A for the whole duration
    Step,
}

/// One gust (scenario `[[disturbance.gust]]`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Gust {
    /// start (s, from the end of calibration), ≥ 0
    pub start_s: f64,
    /// duration (s), > 0
    pub duration_s: f64,
    /// amplitude A, NED (m/s): the air's velocity at the gust's peak
    pub amplitude_ned_m_s: [f64; 3],
    /// `one-minus-cosine` (default) or `step`
    #[serde(default)]
    pub shape: GustShape,
}

impl Gust {
    /// The gust's wind at `t_s` (NED, m/s).
    pub fn at(&self, t_s: f64) -> [f64; 3] {
        let tau = t_s - self.start_s;
        let f = match self.shape {
            GustShape::OneMinusCosine if (0.0..=self.duration_s).contains(&tau) => {
                0.5 * (1.0 - (2.0 * std::f64::consts::PI * tau / self.duration_s).cos())
            }
            GustShape::Step if tau >= 0.0 && tau < self.duration_s => 1.0,
            _ => 0.0,
        };
        self.amplitude_ned_m_s.map(|a| a * f)
    }
}
