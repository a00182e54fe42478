//! Timed set-points (`[[reference]]`) of a scenario: any subset of the 12 states of eq. (13).

use serde::{Deserialize, Serialize};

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
