//! Rigid-body dynamics of the quadrotor, paper eq. (1)–(5):
//!
//! ```text
//! Ṗ^I = Sᵀ V^B                          (1)  position, world NED
//! I Ω̇ = −Ω × I Ω + M^B                  (2)  Euler's equation, body FRD
//! V̇^B = F^B / m + S g^I − Ω × V^B        (3)  Newton in the rotating body frame
//! Φ̇  = T(Φ) Ω                           (4)  Euler kinematics, T of eq. (6)
//! F_i = K_T ω_i²,  F^B = (0, 0, −ΣF_i)   (5)  thrust along −z body
//! M_x = (F2 − F4) d,  M_y = (F1 − F3) d,  M_z = (F1 + F3 − F2 − F4) K
//! ```
//!
//! `S` is the world-to-body rotation, `g^I = (0, 0, g0)`. The simulator replaces
//! eq. (4) with the quaternion kinematics `q̇ = ½ q ⊗ (0, Ω)` (no singularity at
//! θ = ±90°); eq. (4) is kept in [`derivative_x12`] for the linearization.

use crate::params::Vehicle;
use crate::state::x12;
use hoverlab_flight::Euler;
use hoverlab_flight::attitude::{euler_kinematics, quaternion_from_euler};
use nalgebra::{Matrix3, SVector, Vector3};

/// Force and moment of the four rotors on the body, body FRD.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Wrench {
    /// Total rotor force (N), body frame: `(0, 0, −Σ K_T ω_i²)`.
    pub force_body: Vector3<f64>,
    /// Moment about the centre of mass (N·m), body frame.
    pub moment_body: Vector3<f64>,
}

/// Thrust of one rotor `F = K_T ω |ω|` (N), paper eq. (5) (`ω |ω|` keeps the sign
/// physical should a speed ever be negative).
pub fn rotor_thrust_n(v: &Vehicle, omega_rad_s: f64) -> f64 {
    v.propeller.thrust_coeff * omega_rad_s * omega_rad_s.abs()
}

/// Rotor force and moment, paper eq. (5): M1 front, M2 left, M3 rear, M4 right;
/// thrust along −z body.
///
/// # Example
/// ```
/// use hoverlab_model::{Vehicle, dynamics::rotor_wrench};
/// let v = Vehicle::default();
/// let w0 = v.hover_omega_rad_s();
/// let w = rotor_wrench(&v, &[w0; 4]);
/// assert!((w.force_body.z + v.rigid_body.mass_kg * v.rigid_body.g0_m_s2).abs() < 1e-12);
/// assert!(w.moment_body.norm() < 1e-12);
/// ```
pub fn rotor_wrench(v: &Vehicle, motor_omega_rad_s: &[f64; 4]) -> Wrench {
    let f = motor_omega_rad_s.map(|w| rotor_thrust_n(v, w));
    let d = v.rigid_body.arm_m;
    let k = v.propeller.yaw_moment_coeff_m;
    Wrench {
        force_body: Vector3::new(0.0, 0.0, -(f[0] + f[1] + f[2] + f[3])),
        moment_body: Vector3::new(
            (f[1] - f[3]) * d,               // M_x = (F2 − F4) d
            (f[0] - f[2]) * d,               // M_y = (F1 − F3) d
            (f[0] + f[2] - f[1] - f[3]) * k, // M_z = (F1 + F3 − F2 − F4) K
        ),
    }
}

/// Accelerations of the body, paper eq. (2) and (3).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BodyAccelerations {
    /// `V̇^B` (m/s²), body frame: the derivative of the body-frame velocity components.
    pub vel_dot_body: Vector3<f64>,
    /// `Ω̇^B` (rad/s²), body frame.
    pub omega_dot_body: Vector3<f64>,
    /// Specific force at the centre of mass `F^B / m` (m/s²), body frame:
    /// `S (P̈^I − g^I)`, what an accelerometer at the centre of mass reads.
    pub specific_force_body: Vector3<f64>,
}

/// Paper eq. (2) and (3) for the body-to-world rotation `r_body_to_world` (= Sᵀ).
pub fn body_accelerations(
    v: &Vehicle,
    r_body_to_world: &Matrix3<f64>,
    vel_body: &Vector3<f64>,
    omega_body: &Vector3<f64>,
    wrench: &Wrench,
) -> BodyAccelerations {
    let rb = &v.rigid_body;
    let inertia = Vector3::from(rb.inertia_kg_m2);
    let g_world = Vector3::new(0.0, 0.0, rb.g0_m_s2);
    let specific_force_body = wrench.force_body / rb.mass_kg;
    // (3): V̇ = F/m + S g − Ω × V
    let vel_dot_body = specific_force_body + r_body_to_world.transpose() * g_world - omega_body.cross(vel_body);
    // (2): I Ω̇ = −Ω × I Ω + M, I diagonal
    let i_omega = inertia.component_mul(omega_body);
    let omega_dot_body = (wrench.moment_body - omega_body.cross(&i_omega)).component_div(&inertia);
    BodyAccelerations {
        vel_dot_body,
        omega_dot_body,
        specific_force_body,
    }
}

/// The paper's 12-state model `Ẋ = f(X, ω)`, eq. (1)–(6), with the rotor speeds
/// given (the linearization passes the static curve's ω_ss(PWM)).
///
/// State order of eq. (13): see [`crate::state::x12`]. Near θ = ±90° eq. (6) is
/// singular; `euler_kinematics` clamps cos θ there (this function is for the
/// linearization about hover, not for simulation).
pub fn derivative_x12(v: &Vehicle, x: &SVector<f64, 12>, motor_omega_rad_s: &[f64; 4]) -> SVector<f64, 12> {
    let vel_body = Vector3::new(x[x12::U], x[x12::V], x[x12::W]);
    let omega_body = Vector3::new(x[x12::P], x[x12::Q], x[x12::R]);
    let euler = Euler {
        roll: x[x12::PHI],
        pitch: x[x12::THETA],
        yaw: x[x12::PSI],
    };
    let r = quaternion_from_euler(&euler).to_rotation_matrix().into_inner();
    let acc = body_accelerations(v, &r, &vel_body, &omega_body, &rotor_wrench(v, motor_omega_rad_s));
    let pos_dot_ned = r * vel_body; // (1)
    let (t, _) = euler_kinematics(euler.roll, euler.pitch);
    let euler_dot = t * omega_body; // (4)
    let mut dx = SVector::<f64, 12>::zeros();
    dx.fixed_rows_mut::<3>(x12::U).copy_from(&acc.vel_dot_body);
    dx.fixed_rows_mut::<3>(x12::P).copy_from(&acc.omega_dot_body);
    dx.fixed_rows_mut::<3>(x12::X).copy_from(&pos_dot_ned);
    dx.fixed_rows_mut::<3>(x12::PHI).copy_from(&euler_dot);
    dx
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::UnitQuaternion;

    #[test]
    fn hover_wrench_balances_gravity() {
        let v = Vehicle::default();
        let w0 = v.hover_omega_rad_s();
        let wr = rotor_wrench(&v, &[w0; 4]);
        let acc = body_accelerations(&v, &Matrix3::identity(), &Vector3::zeros(), &Vector3::zeros(), &wr);
        assert!(acc.vel_dot_body.norm() < 1e-12, "{}", acc.vel_dot_body);
        assert!(acc.omega_dot_body.norm() < 1e-12);
        // level at rest the specific force is (0, 0, −g)
        assert!((acc.specific_force_body - Vector3::new(0.0, 0.0, -9.81)).norm() < 1e-12);
    }

    #[test]
    fn moments_follow_eq5_signs() {
        let v = Vehicle::default();
        let w0 = v.hover_omega_rad_s();
        // speeds whose thrusts are w0² ± δ: F up and down by the same amount
        let up = (w0 * w0 + 5000.0).sqrt();
        let down = (w0 * w0 - 5000.0).sqrt();
        // F2 > F4: positive roll moment; F1 > F3: positive pitch; F1 + F3 > F2 + F4: positive yaw
        let m = rotor_wrench(&v, &[w0, up, w0, down]).moment_body;
        assert!(m.x > 0.0 && m.y.abs() < 1e-12 && m.z.abs() < 1e-12, "{m}");
        let m = rotor_wrench(&v, &[up, w0, down, w0]).moment_body;
        assert!(m.y > 0.0 && m.x.abs() < 1e-12 && m.z.abs() < 1e-12, "{m}");
        let m = rotor_wrench(&v, &[w0 + 10.0, w0, w0 + 10.0, w0]).moment_body;
        assert!(m.z > 0.0 && m.x.abs() < 1e-12 && m.y.abs() < 1e-12, "{m}");
    }

    #[test]
    fn left_rotor_moment_is_r_cross_f() {
        // Independent check of eq. (5): M2 sits at (0, −d, 0) (left, FRD), pushes −z.
        let v = Vehicle::default();
        let d = v.rigid_body.arm_m;
        let f2 = rotor_thrust_n(&v, 300.0);
        let m_cross = Vector3::new(0.0, -d, 0.0).cross(&Vector3::new(0.0, 0.0, -f2));
        let m = rotor_wrench(&v, &[0.0, 300.0, 0.0, 0.0]).moment_body;
        assert!((m.xy() - m_cross.xy()).norm() < 1e-12, "{m} vs {m_cross}");
        // M1 at (d, 0, 0)
        let f1 = rotor_thrust_n(&v, 300.0);
        let m_cross = Vector3::new(d, 0.0, 0.0).cross(&Vector3::new(0.0, 0.0, -f1));
        let m = rotor_wrench(&v, &[300.0, 0.0, 0.0, 0.0]).moment_body;
        assert!((m.xy() - m_cross.xy()).norm() < 1e-12, "{m} vs {m_cross}");
    }

    #[test]
    fn gravity_in_body_frame_matches_paper_linear_terms() {
        // U̇ = −g0 θ and V̇ = g0 φ for small angles (paper eq. 13a), motors off
        let v = Vehicle::default();
        let q = UnitQuaternion::from_euler_angles(0.01, -0.02, 0.3);
        let r = q.to_rotation_matrix().into_inner();
        let acc = body_accelerations(
            &v,
            &r,
            &Vector3::zeros(),
            &Vector3::zeros(),
            &rotor_wrench(&v, &[0.0; 4]),
        );
        assert!((acc.vel_dot_body.x - (-9.81 * (-0.02f64).sin())).abs() < 1e-12);
        assert!((acc.vel_dot_body.y - 9.81 * (-0.02f64).cos() * 0.01f64.sin()).abs() < 1e-12);
    }
}
