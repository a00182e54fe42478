//! How a run ended: `ok`, `crashed` (ground contact), `lost_control` (tilt beyond
//! the limit) or `diverged` (NaN, or a state beyond any sensible bound), with the
//! time and the reason. Checked after every physics step; a run that is not `ok`
//! stops there.
//!
//! # The ground rule
//!
//! The ground is the plane `z = ground_z_m` (NED, default 0 m: height 0); the
//! vehicle is at or below it when `z ≥ ground_z_m`. The plant has no ground
//! reaction force, so a vehicle may legitimately *start* on the ground (a
//! take-off, or the paper's start-up routine with the vehicle held): then
//!
//! * a run that starts within [`GROUND_CLEARANCE_M`] of the plane (or below it) is
//!   **on the ground**: contact is not a crash until it lifts off, that is until
//!   `z < ground_z_m − GROUND_CLEARANCE_M` for the first time;
//! * while on the ground, sinking more than [`GROUND_SINK_TOLERANCE_M`] below the
//!   plane (thrust below weight, nothing to hold it) is a crash: the vehicle did
//!   not take off and would sit on the ground;
//! * once airborne (or from the start, for a run that starts in the air), any
//!   `z ≥ ground_z_m` is a crash.
//!
//! # Tilt
//!
//! The tilt is the angle between the body z axis and the world's down axis,
//! `acos(R₃₃)` with `R` body-to-world (0 level, 180° upside down). Beyond
//! `tilt_limit_deg` (in (0, 180]) the run has lost control.
//!
//! # Bounds
//!
//! Any non-finite state, or |position| > [`POSITION_BOUND_M`], |velocity| >
//! [`VELOCITY_BOUND_M_S`], |body rate| > [`RATE_BOUND_RAD_S`]: diverged.

use hoverlab_model::PlantState;
use serde::Serialize;

/// Height above the ground plane (m) that counts as lifted off for a run that starts on the ground.
pub const GROUND_CLEARANCE_M: f64 = 0.02;
/// How far (m) a vehicle that has not lifted off may sink below the plane before it counts as crashed.
pub const GROUND_SINK_TOLERANCE_M: f64 = 0.05;
/// Position bound (m, per axis).
pub const POSITION_BOUND_M: f64 = 1e4;
/// Velocity bound (m/s, per axis).
pub const VELOCITY_BOUND_M_S: f64 = 1e3;
/// Body-rate bound (rad/s, per axis): ≈ 57 000 °/s, far beyond any gyro.
pub const RATE_BOUND_RAD_S: f64 = 1e3;

/// The kind of ending.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum OutcomeKind {
    /// the run lasted its duration within every limit
    Ok,
    /// ground contact
    Crashed,
    /// tilt beyond the limit
    LostControl,
    /// NaN or a state beyond its bound
    Diverged,
}

impl OutcomeKind {
    /// `"ok"`, `"crashed"`, `"lost_control"`, `"diverged"`.
    pub fn name(self) -> &'static str {
        match self {
            OutcomeKind::Ok => "ok",
            OutcomeKind::Crashed => "crashed",
            OutcomeKind::LostControl => "lost_control",
            OutcomeKind::Diverged => "diverged",
        }
    }
}

/// How a run ended.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Outcome {
    /// the kind of ending
    pub outcome: OutcomeKind,
    /// when it happened (s from the end of calibration); the duration for `ok`
    pub t_s: f64,
    /// what happened, in words; empty for `ok`
    pub reason: String,
}

impl Outcome {
    /// A run that lasted `duration_s` within its limits.
    pub fn ok(duration_s: f64) -> Outcome {
        Outcome {
            outcome: OutcomeKind::Ok,
            t_s: duration_s,
            reason: String::new(),
        }
    }

    /// `true` for `ok`.
    pub fn is_ok(&self) -> bool {
        self.outcome == OutcomeKind::Ok
    }
}

impl std::fmt::Display for Outcome {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.is_ok() {
            write!(f, "ok")
        } else {
            write!(f, "{} at t = {:.3} s: {}", self.outcome.name(), self.t_s, self.reason)
        }
    }
}

/// The limits a run is held to (scenario `[limits]`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Limits {
    /// ground plane z (m, NED)
    pub ground_z_m: f64,
    /// tilt limit (rad), in (0, π]
    pub tilt_limit_rad: f64,
}

/// The outcome checker of one run: it remembers whether the vehicle has lifted off.
#[derive(Clone, Debug)]
pub struct OutcomeMonitor {
    limits: Limits,
    airborne: bool,
}

impl OutcomeMonitor {
    /// A monitor for a run that starts in `initial` (on the ground if within [`GROUND_CLEARANCE_M`] of the plane).
    pub fn new(limits: Limits, initial: &PlantState) -> OutcomeMonitor {
        OutcomeMonitor {
            limits,
            airborne: initial.pos_ned.z < limits.ground_z_m - GROUND_CLEARANCE_M,
        }
    }

    /// `None` while within every limit, else the outcome at time `t_s`.
    pub fn check(&mut self, s: &PlantState, t_s: f64) -> Option<Outcome> {
        let end = |outcome, reason: String| Some(Outcome { outcome, t_s, reason });
        let finite = s.pos_ned.iter().all(|x| x.is_finite())
            && s.vel_body.iter().all(|x| x.is_finite())
            && s.omega_body.iter().all(|x| x.is_finite())
            && s.q_body_to_world.coords.iter().all(|x| x.is_finite())
            && s.motor_omega_rad_s.iter().all(|x| x.is_finite());
        if !finite {
            return end(OutcomeKind::Diverged, "a state is NaN or infinite".into());
        }
        for (name, v, bound, unit) in [
            ("position", s.pos_ned.amax(), POSITION_BOUND_M, "m"),
            ("velocity", s.vel_body.amax(), VELOCITY_BOUND_M_S, "m/s"),
            ("body rate", s.omega_body.amax(), RATE_BOUND_RAD_S, "rad/s"),
        ] {
            if v > bound {
                return end(
                    OutcomeKind::Diverged,
                    format!("{name} {v:.3e} {unit} beyond the bound {bound:e} {unit}"),
                );
            }
        }
        let z = s.pos_ned.z;
        let ground = self.limits.ground_z_m;
        if self.airborne {
            if z >= ground {
                let w_down = s.q_body_to_world.transform_vector(&s.vel_body).z;
                return end(
                    OutcomeKind::Crashed,
                    format!("ground contact (z = {z:.3} m ≥ ground plane {ground} m), descending at {w_down:.2} m/s"),
                );
            }
        } else if z < ground - GROUND_CLEARANCE_M {
            self.airborne = true;
        } else if z > ground + GROUND_SINK_TOLERANCE_M {
            return end(
                OutcomeKind::Crashed,
                format!(
                    "never lifted off: sank {:.3} m below the ground plane {ground} m (thrust below weight)",
                    z - ground
                ),
            );
        }
        let r = s.q_body_to_world.to_rotation_matrix();
        let tilt = r[(2, 2)].clamp(-1.0, 1.0).acos();
        if tilt > self.limits.tilt_limit_rad {
            return end(
                OutcomeKind::LostControl,
                format!(
                    "tilt {:.1}° beyond the limit {:.1}°",
                    tilt.to_degrees(),
                    self.limits.tilt_limit_rad.to_degrees()
                ),
            );
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use hoverlab_model::Vehicle;
    use nalgebra::{UnitQuaternion, Vector3};

    fn limits() -> Limits {
        Limits {
            ground_z_m: 0.0,
            tilt_limit_rad: 60f64.to_radians(),
        }
    }

    fn at(z: f64) -> PlantState {
        let mut s = PlantState::hover(&Vehicle::default());
        s.pos_ned.z = z;
        s
    }

    #[test]
    fn a_vehicle_starting_on_the_ground_is_not_crashed_until_it_has_lifted_off() {
        let mut m = OutcomeMonitor::new(limits(), &at(0.0));
        assert_eq!(m.check(&at(0.0), 0.0), None);
        assert_eq!(m.check(&at(0.04), 0.1), None, "within the sink tolerance");
        assert_eq!(m.check(&at(-0.5), 1.0), None, "lifted off");
        let o = m.check(&at(0.0), 2.0).unwrap();
        assert_eq!((o.outcome, o.t_s), (OutcomeKind::Crashed, 2.0));
        let mut m = OutcomeMonitor::new(limits(), &at(0.0));
        assert_eq!(m.check(&at(0.06), 0.3).unwrap().outcome, OutcomeKind::Crashed);
    }

    #[test]
    fn a_vehicle_in_the_air_crashes_at_the_plane_and_the_plane_is_configurable() {
        let mut m = OutcomeMonitor::new(limits(), &at(-1.0));
        assert_eq!(m.check(&at(-0.001), 0.0), None);
        assert_eq!(m.check(&at(0.0), 0.5).unwrap().outcome, OutcomeKind::Crashed);
        let mut m = OutcomeMonitor::new(
            Limits {
                ground_z_m: 3.0,
                ..limits()
            },
            &at(0.5),
        );
        assert_eq!(m.check(&at(2.9), 0.0), None);
        assert!(m.check(&at(3.0), 0.0).unwrap().reason.contains("ground contact"));
    }

    #[test]
    fn tilt_nan_and_bounds_are_named() {
        let mut m = OutcomeMonitor::new(limits(), &at(-1.0));
        let mut s = at(-1.0);
        s.q_body_to_world = UnitQuaternion::from_euler_angles(0.0, 59f64.to_radians(), 0.0);
        assert_eq!(m.check(&s, 0.0), None);
        s.q_body_to_world =
            UnitQuaternion::from_euler_angles(1.0, 0.0, 0.0) * UnitQuaternion::from_euler_angles(0.0, 0.6, 0.0);
        // tilt of roll 1.0 then pitch 0.6: cos(tilt) = cos 1.0 cos 0.6 (63.5°)
        let o = m.check(&s, 1.0).unwrap();
        assert_eq!(o.outcome, OutcomeKind::LostControl);
        let expect = (1.0f64.cos() * 0.6f64.cos()).acos().to_degrees();
        assert!(o.reason.contains(&format!("{expect:.1}")), "{}", o.reason);
        let mut s = at(-1.0);
        s.vel_body = Vector3::new(f64::NAN, 0.0, 0.0);
        assert_eq!(m.check(&s, 0.0).unwrap().outcome, OutcomeKind::Diverged);
        let mut s = at(-1.0);
        s.omega_body.x = 2e3;
        assert!(m.check(&s, 0.0).unwrap().reason.contains("body rate"));
    }
}
