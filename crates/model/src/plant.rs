//! The nonlinear plant: rigid body (paper eq. 1–5) with quaternion attitude, plus
//! the actuators (section II-D, eq. 12) whose rotor speeds are integrated states;
//! one fixed-step RK4 step per call at the physics rate.
//!
//! Integrated vector (17 numbers, see [`flat`]):
//! ```text
//! ṗ_ned = R(q) v_body                                (1)
//! v̇_body = F/m + R(q)ᵀ g − Ω × v_body                (3)
//! q̇ = ½ q ⊗ (0, Ω)                                   (replaces 4: no gimbal lock)
//! I Ω̇ = −Ω × I Ω + M                                 (2), M and F from (5)
//! ω̇_i = (ω_ss,i − ω_i) / τ                           (12)
//! ```
//! The quaternion is renormalized after every step.

use crate::actuators::Actuators;
use crate::dynamics::{BodyAccelerations, body_accelerations, rotor_wrench};
use crate::error::{ModelError, positive_arg};
use crate::params::Vehicle;
use crate::state::PlantState;
use nalgebra::{Quaternion, SVector, UnitQuaternion, Vector3};

/// Indices of the integrated 17-vector.
pub mod flat {
    /// position NED x, y, z (m)
    pub const POS_NED: usize = 0;
    /// velocity body u, v, w (m/s)
    pub const VEL_BODY: usize = 3;
    /// quaternion body-to-world w, x, y, z (scalar first)
    pub const QUAT_WXYZ: usize = 6;
    /// body rates p, q, r (rad/s)
    pub const OMEGA_BODY: usize = 10;
    /// rotor speeds ω1..ω4 (rad/s)
    pub const MOTOR_OMEGA: usize = 13;
    /// length
    pub const LEN: usize = 17;
}

/// The flat integration vector.
pub type FlatState = SVector<f64, { flat::LEN }>;

/// What the accelerometer needs at the current state (see [`Plant::kinematics`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Kinematics {
    /// Specific force at the centre of mass (m/s²), body: `S (P̈^I − g^I) = F^B / m`.
    /// Level and at rest in hover it is `(0, 0, −g0)`.
    pub specific_force_body: Vector3<f64>,
    /// Angular acceleration Ω̇ (rad/s²), body (paper eq. 2).
    pub omega_dot_body: Vector3<f64>,
    /// Acceleration of the centre of mass, world NED (m/s²): `P̈^I`.
    pub accel_ned: Vector3<f64>,
    /// Gravity g0 (m/s²), for models that need `g^I` (the quasi-static accelerometer).
    pub g0_m_s2: f64,
}

/// The simulated vehicle: parameters, state and actuators.
#[derive(Clone, Debug)]
pub struct Plant {
    /// The vehicle's parameters.
    pub vehicle: Vehicle,
    /// The current state.
    pub state: PlantState,
    /// The PWM chain and motor lag; `actuators.quantize = false` drives the plant with
    /// real-valued PWM (the trim PWM_0 is not an integer).
    pub actuators: Actuators,
    /// Steady-state speed commands ω_ss (rad/s) of the last step (ω0 on every motor before any).
    omega_cmd_rad_s: [f64; 4],
    /// Wind (velocity of the air, NED, m/s) held through each step; it acts on the body
    /// through the vehicle's drag only (`Vehicle::drag`), `F^B = −diag(c) (V^B − S W^I)`.
    /// Default zero.
    pub wind_ned_m_s: Vector3<f64>,
}

impl Plant {
    /// A plant in `state`, quantizer on. Does not validate the vehicle (an invalid one
    /// gives meaningless physics); see [`Plant::try_new`].
    pub fn new(vehicle: Vehicle, state: PlantState) -> Self {
        let actuators = Actuators::new(&vehicle);
        let w0 = vehicle.hover_omega_rad_s();
        Plant {
            vehicle,
            state,
            actuators,
            omega_cmd_rad_s: [w0; 4],
            wind_ned_m_s: Vector3::zeros(),
        }
    }

    /// [`Plant::new`] after [`Vehicle::validate`].
    ///
    /// # Errors
    /// The vehicle's first broken rule.
    pub fn try_new(vehicle: Vehicle, state: PlantState) -> Result<Self, ModelError> {
        vehicle.validate()?;
        Ok(Self::new(vehicle, state))
    }

    /// One RK4 step of `dt` (s) with the PWM commands (µs) as the speed controllers
    /// receive them: quantized (unless `actuators.quantize` is off), clamped to
    /// [pwm_min_us, pwm_max_us], dead zone, static curve, then the motor lag
    /// integrated with the body. A NaN/inf command stops that motor.
    ///
    /// A `dt` that is not finite and positive leaves the state unchanged (see
    /// [`Plant::try_step`] for an error instead).
    pub fn step(&mut self, pwm_us: &[f64; 4], dt: f64) {
        let cmd = self.actuators.omega_command_rad_s(pwm_us);
        self.step_omega_command(&cmd, dt);
    }

    /// [`Plant::step`], returning an error for a bad `dt`.
    ///
    /// # Errors
    /// [`ModelError::InvalidArgument`] when `dt` is not finite and positive.
    pub fn try_step(&mut self, pwm_us: &[f64; 4], dt: f64) -> Result<(), ModelError> {
        positive_arg("dt", dt)?;
        self.step(pwm_us, dt);
        Ok(())
    }

    /// One RK4 step of `dt` (s) with steady-state rotor speed commands ω_ss (rad/s)
    /// given directly, bypassing quantizer, dead zone and static curve (the lag of
    /// eq. 12 still applies). Negative or NaN commands are taken as 0.
    /// A `dt` that is not finite and positive leaves the state unchanged.
    pub fn step_omega_command(&mut self, omega_cmd_rad_s: &[f64; 4], dt: f64) {
        if !(dt.is_finite() && dt > 0.0) {
            return;
        }
        let cmd = omega_cmd_rad_s.map(|w| if w > 0.0 { w } else { 0.0 });
        self.omega_cmd_rad_s = cmd;
        let x = to_flat(&self.state).data.0[0];
        let coef = Coefficients::new(&self.vehicle, &self.actuators).with_wind(&self.wind_ned_m_s);
        // The classical RK4 of `integrator::rk4_step`, on plain arrays (the hot loop).
        let f = |x: &[f64; flat::LEN]| derivative_with(&coef, &cmd, x);
        let stage = |k: &[f64; flat::LEN], h: f64| core::array::from_fn(|i| x[i] + h * k[i]);
        let k1 = f(&x);
        let k2 = f(&stage(&k1, 0.5 * dt));
        let k3 = f(&stage(&k2, 0.5 * dt));
        let k4 = f(&stage(&k3, dt));
        let x_next: [f64; flat::LEN] =
            core::array::from_fn(|i| x[i] + (dt / 6.0) * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]));
        self.state = from_flat(&FlatState::from(x_next));
    }

    /// The steady-state speed commands ω_ss (rad/s) in force since the last step.
    pub fn omega_command_rad_s(&self) -> [f64; 4] {
        self.omega_cmd_rad_s
    }

    /// Specific force at the centre of mass and angular acceleration at the current
    /// state (what the accelerometer model, paper eq. 8, needs). With the motor lag
    /// the rotor forces are functions of the state (the rotor speeds), so the last
    /// command does not enter.
    pub fn kinematics(&self) -> Kinematics {
        let acc = self.body_accelerations();
        let r = self.state.q_body_to_world;
        Kinematics {
            specific_force_body: acc.specific_force_body,
            omega_dot_body: acc.omega_dot_body,
            accel_ned: r * acc.specific_force_body + Vector3::new(0.0, 0.0, self.vehicle.rigid_body.g0_m_s2),
            g0_m_s2: self.vehicle.rigid_body.g0_m_s2,
        }
    }

    /// Paper eq. (2)–(3) at the current state.
    pub fn body_accelerations(&self) -> BodyAccelerations {
        let s = &self.state;
        let r = s.q_body_to_world.to_rotation_matrix().into_inner();
        let mut wrench = rotor_wrench(&self.vehicle, &s.motor_omega_rad_s);
        wrench.force_body += self.drag_force_body();
        body_accelerations(&self.vehicle, &r, &s.vel_body, &s.omega_body, &wrench)
    }

    /// The drag force at the current state and wind (N, body): `−diag(c) (V^B − S W^I)`
    /// (see [`crate::params::Drag`]); zero for a drag-free vehicle.
    pub fn drag_force_body(&self) -> Vector3<f64> {
        let s = &self.state;
        let air = s.vel_body - s.q_body_to_world.inverse_transform_vector(&self.wind_ned_m_s);
        -Vector3::from(self.vehicle.drag.linear_n_s_m).component_mul(&air)
    }
}

/// Pack a state into the integration vector.
pub fn to_flat(s: &PlantState) -> FlatState {
    let mut x = FlatState::zeros();
    x.fixed_rows_mut::<3>(flat::POS_NED).copy_from(&s.pos_ned);
    x.fixed_rows_mut::<3>(flat::VEL_BODY).copy_from(&s.vel_body);
    let q = s.q_body_to_world.quaternion();
    x[flat::QUAT_WXYZ] = q.w;
    x[flat::QUAT_WXYZ + 1] = q.i;
    x[flat::QUAT_WXYZ + 2] = q.j;
    x[flat::QUAT_WXYZ + 3] = q.k;
    x.fixed_rows_mut::<3>(flat::OMEGA_BODY).copy_from(&s.omega_body);
    for i in 0..4 {
        x[flat::MOTOR_OMEGA + i] = s.motor_omega_rad_s[i];
    }
    x
}

/// Unpack the integration vector; the quaternion is renormalized here.
pub fn from_flat(x: &FlatState) -> PlantState {
    PlantState {
        pos_ned: x.fixed_rows::<3>(flat::POS_NED).into_owned(),
        vel_body: x.fixed_rows::<3>(flat::VEL_BODY).into_owned(),
        q_body_to_world: UnitQuaternion::new_normalize(flat_quaternion(x)),
        omega_body: x.fixed_rows::<3>(flat::OMEGA_BODY).into_owned(),
        motor_omega_rad_s: [0, 1, 2, 3].map(|i| x[flat::MOTOR_OMEGA + i]),
    }
}

fn flat_quaternion(x: &FlatState) -> Quaternion<f64> {
    Quaternion::new(
        x[flat::QUAT_WXYZ],
        x[flat::QUAT_WXYZ + 1],
        x[flat::QUAT_WXYZ + 2],
        x[flat::QUAT_WXYZ + 3],
    )
}

/// The constants of [`derivative`], derived once from the vehicle so the RK4
/// stages do no divisions and read no parameter structs (paper eq. 1–5, 12).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Coefficients {
    /// thrust coefficient K_T (N/(rad/s)²)
    k_t: f64,
    /// arm d (m)
    arm: f64,
    /// yaw-moment coefficient K (m)
    k_m: f64,
    /// 1 / m (1/kg)
    inv_mass: f64,
    /// Ixx, Iyy, Izz (kg·m²)
    inertia: [f64; 3],
    /// 1 / Ixx, 1 / Iyy, 1 / Izz
    inv_inertia: [f64; 3],
    /// g0 (m/s²)
    g0: f64,
    /// 1 / τ_i (1/s) per motor
    inv_tau: [f64; 4],
    /// drag coefficients / m, body x, y, z (1/s)
    drag_per_mass: [f64; 3],
    /// any drag at all (the drag-free plant skips the terms: its numbers stay bit for bit)
    has_drag: bool,
    /// wind, NED (m/s)
    wind_ned: [f64; 3],
}

impl Coefficients {
    /// The constants of `v` and its actuators' time constant.
    pub fn new(v: &Vehicle, act: &Actuators) -> Self {
        let i = v.rigid_body.inertia_kg_m2;
        Coefficients {
            k_t: v.propeller.thrust_coeff,
            arm: v.rigid_body.arm_m,
            k_m: v.propeller.yaw_moment_coeff_m,
            inv_mass: 1.0 / v.rigid_body.mass_kg,
            inertia: i,
            inv_inertia: i.map(|x| 1.0 / x),
            g0: v.rigid_body.g0_m_s2,
            inv_tau: act.tau_scale.map(|k| 1.0 / (act.tau_s * k)),
            drag_per_mass: v.drag.linear_n_s_m.map(|c| c / v.rigid_body.mass_kg),
            has_drag: v.drag.linear_n_s_m.iter().any(|c| *c != 0.0),
            wind_ned: [0.0; 3],
        }
    }

    /// The same constants with the wind `w` (NED, m/s) the drag acts against.
    pub fn with_wind(mut self, w: &Vector3<f64>) -> Self {
        self.wind_ned = [w.x, w.y, w.z];
        self
    }
}

/// Time derivative of the integration vector (the block comment at the top of this file).
pub fn derivative(v: &Vehicle, act: &Actuators, omega_cmd_rad_s: &[f64; 4], x: &FlatState) -> FlatState {
    FlatState::from(derivative_with(
        &Coefficients::new(v, act),
        omega_cmd_rad_s,
        &x.data.0[0],
    ))
}

/// [`derivative`] with the constants derived once, written out component by component
/// (the physics loop's hot path; the same equations as [`body_accelerations`] and
/// [`rotor_wrench`], which the tests compare it with).
#[inline(always)]
pub fn derivative_with(c: &Coefficients, omega_cmd_rad_s: &[f64; 4], x: &[f64; flat::LEN]) -> [f64; flat::LEN] {
    let (qw, qx, qy, qz) = (
        x[flat::QUAT_WXYZ],
        x[flat::QUAT_WXYZ + 1],
        x[flat::QUAT_WXYZ + 2],
        x[flat::QUAT_WXYZ + 3],
    );
    // R(q / |q|), body to world: inside an RK4 stage q drifts off the unit sphere by O(h⁵).
    let s = 2.0 / (qw * qw + qx * qx + qy * qy + qz * qz);
    let (r00, r01, r02) = (
        1.0 - s * (qy * qy + qz * qz),
        s * (qx * qy - qw * qz),
        s * (qx * qz + qw * qy),
    );
    let (r10, r11, r12) = (
        s * (qx * qy + qw * qz),
        1.0 - s * (qx * qx + qz * qz),
        s * (qy * qz - qw * qx),
    );
    let (r20, r21, r22) = (
        s * (qx * qz - qw * qy),
        s * (qy * qz + qw * qx),
        1.0 - s * (qx * qx + qy * qy),
    );
    let (u, v, w) = (x[flat::VEL_BODY], x[flat::VEL_BODY + 1], x[flat::VEL_BODY + 2]);
    let (p, q, r) = (x[flat::OMEGA_BODY], x[flat::OMEGA_BODY + 1], x[flat::OMEGA_BODY + 2]);
    let motor = [0, 1, 2, 3].map(|i| x[flat::MOTOR_OMEGA + i]);
    // (5): F_i = K_T ω|ω|; M1 front, M2 left, M3 rear, M4 right
    let f = motor.map(|wi| c.k_t * wi * wi.abs());
    let thrust = f[0] + f[1] + f[2] + f[3];
    let (mx, my, mz) = (
        (f[1] - f[3]) * c.arm,
        (f[0] - f[2]) * c.arm,
        (f[0] + f[2] - f[1] - f[3]) * c.k_m,
    );
    let mut dx = [0.0; flat::LEN];
    // (1): ṗ = R v
    dx[flat::POS_NED] = r00 * u + r01 * v + r02 * w;
    dx[flat::POS_NED + 1] = r10 * u + r11 * v + r12 * w;
    dx[flat::POS_NED + 2] = r20 * u + r21 * v + r22 * w;
    // (3): v̇ = F/m + Rᵀ g − Ω × v, F = (0, 0, −Σ F_i)
    dx[flat::VEL_BODY] = c.g0 * r20 - (q * w - r * v);
    dx[flat::VEL_BODY + 1] = c.g0 * r21 - (r * u - p * w);
    dx[flat::VEL_BODY + 2] = -thrust * c.inv_mass + c.g0 * r22 - (p * v - q * u);
    if c.has_drag {
        // drag: F/m = −(c/m) (V − S W), S W = Rᵀ W (Faessler et al. 2018, eq. 2)
        let [wn, we, wd] = c.wind_ned;
        let air = [
            u - (r00 * wn + r10 * we + r20 * wd),
            v - (r01 * wn + r11 * we + r21 * wd),
            w - (r02 * wn + r12 * we + r22 * wd),
        ];
        for k in 0..3 {
            dx[flat::VEL_BODY + k] -= c.drag_per_mass[k] * air[k];
        }
    }
    // q̇ = ½ q ⊗ (0, Ω)
    dx[flat::QUAT_WXYZ] = -0.5 * (qx * p + qy * q + qz * r);
    dx[flat::QUAT_WXYZ + 1] = 0.5 * (qw * p + qy * r - qz * q);
    dx[flat::QUAT_WXYZ + 2] = 0.5 * (qw * q + qz * p - qx * r);
    dx[flat::QUAT_WXYZ + 3] = 0.5 * (qw * r + qx * q - qy * p);
    // (2): I Ω̇ = −Ω × I Ω + M, I diagonal
    let [ixx, iyy, izz] = c.inertia;
    dx[flat::OMEGA_BODY] = (mx - (q * izz * r - r * iyy * q)) * c.inv_inertia[0];
    dx[flat::OMEGA_BODY + 1] = (my - (r * ixx * p - p * izz * r)) * c.inv_inertia[1];
    dx[flat::OMEGA_BODY + 2] = (mz - (p * iyy * q - q * ixx * p)) * c.inv_inertia[2];
    // (12): ω̇ = (ω_ss − ω) / τ
    for i in 0..4 {
        dx[flat::MOTOR_OMEGA + i] = (omega_cmd_rad_s[i] - motor[i]) * c.inv_tau[i];
    }
    dx
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::integrator::rk4_step;

    #[test]
    fn the_written_out_derivative_matches_the_equation_functions() {
        // body_accelerations (eq. 2–3) and rotor_wrench (eq. 5) against derivative_with
        let v = Vehicle::default();
        let act = Actuators::new(&v);
        let mut s = PlantState::hover(&v).at_height(1.0);
        s.vel_body = Vector3::new(0.7, -0.4, 0.3);
        s.omega_body = Vector3::new(0.5, -0.9, 0.6);
        s.q_body_to_world = UnitQuaternion::from_euler_angles(0.3, -0.5, 2.0);
        s.motor_omega_rad_s = [430.0, 380.0, 400.0, 415.0];
        let mut x = to_flat(&s);
        for i in 0..4 {
            x[flat::QUAT_WXYZ + i] *= 1.001; // an RK4 stage's slightly non-unit q
        }
        let dx = derivative(&v, &act, &[500.0, 300.0, 410.0, 0.0], &x);
        let r = s.q_body_to_world.to_rotation_matrix().into_inner();
        let acc = body_accelerations(
            &v,
            &r,
            &s.vel_body,
            &s.omega_body,
            &rotor_wrench(&v, &s.motor_omega_rad_s),
        );
        let close = |a: Vector3<f64>, b: Vector3<f64>| (a - b).norm() < 1e-12 * (1.0 + b.norm());
        assert!(close(dx.fixed_rows::<3>(flat::VEL_BODY).into_owned(), acc.vel_dot_body));
        assert!(close(
            dx.fixed_rows::<3>(flat::OMEGA_BODY).into_owned(),
            acc.omega_dot_body
        ));
        assert!(close(dx.fixed_rows::<3>(flat::POS_NED).into_owned(), r * s.vel_body));
        let qd = flat_quaternion(&x) * Quaternion::from_imag(s.omega_body) * 0.5;
        assert!((dx[flat::QUAT_WXYZ] - qd.w).abs() < 1e-12 && (dx[flat::QUAT_WXYZ + 3] - qd.k).abs() < 1e-12);
        assert!((dx[flat::MOTOR_OMEGA + 3] - act.omega_dot(0.0, 415.0)).abs() < 1e-9);
    }

    #[test]
    fn the_written_out_drag_is_minus_c_times_the_airspeed_in_the_body_frame() {
        // F/m = −diag(c) (V − Rᵀ W)/m (Faessler et al. 2018, eq. 2), computed here with nalgebra's
        // rotation, against derivative_with's written-out terms: a tilted, yawed body in a wind
        // with all three components, different coefficients per axis
        let mut v = Vehicle::default();
        v.drag.linear_n_s_m = [0.3, 0.45, 0.6];
        let act = Actuators::new(&v);
        let mut s = PlantState::hover(&v).at_height(1.0);
        s.vel_body = Vector3::new(0.7, -0.4, 0.3);
        s.omega_body = Vector3::new(0.5, -0.9, 0.6);
        s.q_body_to_world = UnitQuaternion::from_euler_angles(0.3, -0.5, 2.0);
        let wind = Vector3::new(2.0, -1.5, 0.5);
        let x = to_flat(&s);
        let cmd = [500.0, 300.0, 410.0, 0.0];
        let free = Coefficients::new(&Vehicle::default(), &act);
        let with = Coefficients::new(&v, &act).with_wind(&wind);
        let (d0, d1) = (
            derivative_with(&free, &cmd, &x.data.0[0]),
            derivative_with(&with, &cmd, &x.data.0[0]),
        );
        let air = s.vel_body - s.q_body_to_world.inverse_transform_vector(&wind);
        let want = -Vector3::from(v.drag.linear_n_s_m).component_mul(&air) / v.rigid_body.mass_kg;
        for k in 0..3 {
            let got = d1[flat::VEL_BODY + k] - d0[flat::VEL_BODY + k];
            assert!((got - want[k]).abs() < 1e-12, "axis {k}: drag/m {got} vs {}", want[k]);
        }
    }

    #[test]
    fn flat_round_trip() {
        let v = Vehicle::default();
        let mut s = PlantState::hover(&v).at_height(1.0);
        s.vel_body = Vector3::new(0.1, -0.2, 0.3);
        s.omega_body = Vector3::new(0.4, 0.5, -0.6);
        s.q_body_to_world = UnitQuaternion::from_euler_angles(0.1, 0.2, 0.3);
        s.motor_omega_rad_s = [1.0, 2.0, 3.0, 4.0];
        let back = from_flat(&to_flat(&s));
        assert!((back.q_body_to_world.angle_to(&s.q_body_to_world)) < 1e-15);
        assert_eq!(back.pos_ned, s.pos_ned);
        assert_eq!(back.motor_omega_rad_s, s.motor_omega_rad_s);
    }

    #[test]
    fn bad_dt_is_refused_and_leaves_the_state() {
        let v = Vehicle::default();
        let mut p = Plant::new(v.clone(), PlantState::hover(&v));
        let before = p.state;
        assert!(p.try_step(&[1300.0; 4], f64::NAN).is_err());
        assert!(p.try_step(&[1300.0; 4], -1e-3).is_err());
        p.step(&[1300.0; 4], 0.0);
        assert_eq!(p.state, before);
    }

    #[test]
    fn kinematics_specific_force_is_s_times_accel_minus_g() {
        // accel_ned from a finite difference of the world velocity, vs S (P̈ − g) = F/m
        let v = Vehicle::default();
        let mut s = PlantState::hover(&v).with_euler(&hoverlab_flight::Euler {
            roll: 0.2,
            pitch: -0.1,
            yaw: 0.5,
        });
        s.vel_body = Vector3::new(1.0, 0.5, -0.2);
        s.omega_body = Vector3::new(0.3, -0.2, 0.1);
        s.motor_omega_rad_s = [420.0, 400.0, 410.0, 390.0];
        let mut p = Plant::new(v.clone(), s);
        p.actuators.quantize = false;
        let k = p.kinematics();
        let h = 1e-4;
        let cmd = p.state.motor_omega_rad_s;
        let mut fwd = p.clone();
        fwd.step_omega_command(&cmd, h);
        let mut back = p.clone();
        back.vel_body_reverse_step(&cmd, h);
        let a_fd = (fwd.state.vel_ned() - back.state.vel_ned()) / (2.0 * h);
        assert!((a_fd - k.accel_ned).norm() < 1e-6, "{a_fd} vs {}", k.accel_ned);
        let f = p.state.q_body_to_world.inverse() * (a_fd - Vector3::new(0.0, 0.0, 9.81));
        assert!(
            (f - k.specific_force_body).norm() < 1e-6,
            "{f} vs {}",
            k.specific_force_body
        );
    }

    impl Plant {
        /// Test helper: a step backwards in time.
        fn vel_body_reverse_step(&mut self, cmd: &[f64; 4], h: f64) {
            let x = to_flat(&self.state);
            let x_prev = rk4_step(&x, -h, |x| derivative(&self.vehicle, &self.actuators, cmd, x));
            self.state = from_flat(&x_prev);
        }
    }
}
