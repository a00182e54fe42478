//! The outer loop of the cascade: per horizontal axis of the yaw-aligned frame, a
//! discrete LQI (`hoverlab_design::lqi`, the same ZOH-and-accumulator design as the
//! inner loop's) on the double integrator `p̈ = a` whose acceleration follows the
//! command through the inner attitude loop, modelled as a first-order lag
//! `ȧ = (a_cmd − a) / τ` (`inner_tau_s`). The acceleration is measured by the
//! attitude estimate (eq. 13a: `U̇ = −g θ`, `V̇ = g φ`), so the law is full-state:
//! `a_cmd = −kp e − kd ė − ka a − ki ξ`, and the attitude set-points that produce it:
//!
//! ```text
//! θ_ref = atan(−a_fwd / g),   φ_ref = atan(a_right / g),   |φ_ref|, |θ_ref| ≤ max_tilt_deg
//! ```
//!
//! The errors are rotated into the yaw-aligned frame (`Rz(−ψ)`, as `control::error12`).
//! While a set-point is clamped at the tilt limit its accumulator does not integrate
//! further into it (conditional integration, as `hoverlab_flight::integral`).

use hoverlab_design::lqi::design_lqi;
use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

/// Scenario `[position.outer]`: the outer loop's LQI weights and tilt limit.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OuterLoopParams {
    /// weight of the position error (per m²)
    pub q_position: f64,
    /// weight of the speed error (per (m/s)²)
    pub q_speed: f64,
    /// weight of the position accumulator (per (m·s)²)
    pub q_int: f64,
    /// weight of the acceleration command (per (m/s²)²)
    pub r_accel: f64,
    /// largest roll / pitch set-point (deg)
    pub max_tilt_deg: f64,
    /// time constant of the inner loop's attitude response as the outer design models it (s)
    pub inner_tau_s: f64,
}

impl Default for OuterLoopParams {
    fn default() -> Self {
        OuterLoopParams {
            q_position: 10.0,
            q_speed: 4.0,
            q_int: 0.5,
            r_accel: 1.0,
            max_tilt_deg: 15.0,
            inner_tau_s: 0.25,
        }
    }
}

/// The outer loop with its two accumulators.
#[derive(Clone, Debug, PartialEq)]
pub struct OuterLoop {
    /// `[kp, kd, ka, ki]` of the LQI (per s², per s, 1, per s³)
    pub gains: [f64; 4],
    ts_s: f64,
    max_tilt_rad: f64,
    g0: f64,
    xi: [f64; 2],
}

impl OuterLoop {
    /// The loop for control period `ts_s` and gravity `g0`.
    ///
    /// # Errors
    /// The design's (weights that do not give a stabilizing LQI).
    pub fn new(p: &OuterLoopParams, ts_s: f64, g0: f64) -> Result<Self, hoverlab_design::DesignError> {
        let lag = 1.0 / p.inner_tau_s;
        let a = DMatrix::from_row_slice(3, 3, &[0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, -lag]);
        let b = DMatrix::from_column_slice(3, 1, &[0.0, 0.0, lag]);
        let q = DMatrix::from_diagonal(&nalgebra::DVector::from_vec(vec![p.q_position, p.q_speed, 0.0]));
        let r = DMatrix::from_element(1, 1, p.r_accel);
        let d = design_lqi(&a, &b, &[0], &q, &[p.q_int], &r, ts_s)?;
        let k = &d.lqr.k;
        Ok(OuterLoop {
            gains: [k[(0, 0)], k[(0, 1)], k[(0, 2)], k[(0, 3)]],
            ts_s,
            max_tilt_rad: p.max_tilt_deg.to_radians(),
            g0,
            xi: [0.0; 2],
        })
    }

    /// Roll and pitch set-points (rad) for the position error `e_ne = p̂ − p_ref`
    /// and the speed `v_ne` (north, east; m, m/s) at the estimated attitude `roll`,
    /// `pitch`, `yaw` (rad); then the accumulators advance.
    pub fn attitude_setpoints(
        &mut self,
        e_ne: [f64; 2],
        v_ne: [f64; 2],
        roll: f64,
        pitch: f64,
        yaw: f64,
    ) -> (f64, f64) {
        let (s, c) = yaw.sin_cos();
        let rot = |v: [f64; 2]| [c * v[0] + s * v[1], -s * v[0] + c * v[1]];
        let (e, v) = (rot(e_ne), rot(v_ne));
        let [kp, kd, ka, ki] = self.gains;
        let acc = [-self.g0 * pitch.tan(), self.g0 * roll.tan()];
        let mut angle = [0.0; 2];
        for k in 0..2 {
            let a = -kp * e[k] - kd * v[k] - ka * acc[k] - ki * self.xi[k];
            // forward: θ = atan(−a / g); right: φ = atan(a / g)
            let raw = if k == 0 {
                (-a / self.g0).atan()
            } else {
                (a / self.g0).atan()
            };
            let clamped = raw.clamp(-self.max_tilt_rad, self.max_tilt_rad);
            // the accumulator's increment moves a by −ki Ts e: toward the clamp or away?
            let da = -ki * self.ts_s * e[k];
            let toward = if k == 0 { -da * raw } else { da * raw };
            if clamped == raw || toward <= 0.0 {
                self.xi[k] += self.ts_s * e[k];
            }
            angle[k] = clamped;
        }
        (angle[1], angle[0])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gains_stabilize_the_double_integrator_and_setpoints_have_the_right_signs() {
        let o = OuterLoop::new(&OuterLoopParams::default(), 0.02, 9.81).unwrap();
        assert!(o.gains.iter().all(|k| *k > 0.0), "{:?}", o.gains);
        // a tilt already producing the acceleration asked for needs less set-point
        let (_, p_tilted) = o.clone().attitude_setpoints([0.1, 0.0], [0.0, 0.0], 0.0, 0.02, 0.0);
        let (_, p_level) = o.clone().attitude_setpoints([0.1, 0.0], [0.0, 0.0], 0.0, 0.0, 0.0);
        assert!(p_tilted < p_level);
        let mut o2 = o.clone();
        // 1 m north of the reference at ψ = 0: a positive pitch tilts the thrust back
        // (U̇ = −g θ), the vehicle accelerates south, toward the reference
        let (roll, pitch) = o2.attitude_setpoints([1.0, 0.0], [0.0, 0.0], 0.0, 0.0, 0.0);
        assert!(pitch > 0.0 && roll.abs() < 1e-12);
        // 1 m east: roll left (φ < 0), V̇ = g φ < 0
        let (roll, _) = o.clone().attitude_setpoints([0.0, 1.0], [0.0, 0.0], 0.0, 0.0, 0.0);
        assert!(roll < 0.0);
        // heading east (ψ = 90°), 1 m north of the reference: the vehicle is 1 m left of
        // it (north is on its left), so it rolls right
        let (roll, pitch) = o
            .clone()
            .attitude_setpoints([1.0, 0.0], [0.0, 0.0], 0.0, 0.0, std::f64::consts::FRAC_PI_2);
        assert!(roll > 0.0 && pitch.abs() < 1e-9);
        // far away: clamped at the tilt limit
        let (_, pitch) = o.clone().attitude_setpoints([100.0, 0.0], [0.0, 0.0], 0.0, 0.0, 0.0);
        assert!((pitch - 15f64.to_radians()).abs() < 1e-12);
    }
}
