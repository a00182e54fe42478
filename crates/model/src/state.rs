//! The plant's state (paper section II-A): position NED, velocity body, attitude
//! body-to-world, body rates, motor speeds; and the named indices of the paper's
//! 12-state vector (eq. 13) and of its 8-state reduction (eq. 24).

use crate::params::Vehicle;
use hoverlab_flight::Euler;
use hoverlab_flight::attitude::{euler_from_quaternion, quaternion_from_euler};
use nalgebra::{UnitQuaternion, Vector3};

/// The full nonlinear state the simulator integrates.
///
/// Attitude is a unit quaternion (no singularity at θ = ±90°); the paper's Euler
/// angles are available through [`PlantState::euler`]. Motor speeds are states
/// because of the first-order lag of paper eq. (12).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlantState {
    /// Position of the centre of mass, world NED (m): `P = [X, Y, Z]`, height = −Z.
    pub pos_ned: Vector3<f64>,
    /// Velocity of the centre of mass, body FRD (m/s): `V = [U, V, W]`.
    pub vel_body: Vector3<f64>,
    /// Attitude, body-to-world (NED ← FRD); its matrix is the paper's `Sᵀ`.
    pub q_body_to_world: UnitQuaternion<f64>,
    /// Angular velocity, body FRD (rad/s): `Ω = [P, Q, R]`.
    pub omega_body: Vector3<f64>,
    /// Rotor speeds ω1..ω4 (rad/s), motors M1 front, M2 left, M3 rear, M4 right.
    pub motor_omega_rad_s: [f64; 4],
}

impl PlantState {
    /// Hover at the NED origin (Z = 0), level, ψ = 0, at rest, every rotor at
    /// ω0 = sqrt(m g0 / (4 K_T)) (paper section II-D, with the square root).
    ///
    /// There is no ground model: Z = 0 is just a point in free air. Use
    /// [`PlantState::at_height`] to start at another height.
    ///
    /// # Example
    /// ```
    /// use hoverlab_model::{PlantState, Vehicle};
    /// let s = PlantState::hover(&Vehicle::default());
    /// assert!((s.motor_omega_rad_s[0] - 407.18).abs() < 0.01);
    /// assert_eq!(s.height_m(), 0.0);
    /// ```
    pub fn hover(v: &Vehicle) -> Self {
        let w0 = v.hover_omega_rad_s();
        PlantState {
            pos_ned: Vector3::zeros(),
            vel_body: Vector3::zeros(),
            q_body_to_world: UnitQuaternion::identity(),
            omega_body: Vector3::zeros(),
            motor_omega_rad_s: [w0; 4],
        }
    }

    /// The same state at height `height_m` above Z = 0 (Z = −height).
    pub fn at_height(mut self, height_m: f64) -> Self {
        self.pos_ned.z = -height_m;
        self
    }

    /// The same state with the attitude set from ZYX Euler angles (rad).
    pub fn with_euler(mut self, e: &Euler<f64>) -> Self {
        self.q_body_to_world = quaternion_from_euler(e);
        self
    }

    /// ZYX Euler angles (φ, θ, ψ) of the attitude (rad), ψ in (−π, π].
    pub fn euler(&self) -> Euler<f64> {
        euler_from_quaternion(&self.q_body_to_world)
    }

    /// Height above Z = 0 (m): −Z.
    pub fn height_m(&self) -> f64 {
        -self.pos_ned.z
    }

    /// Velocity in the world frame NED (m/s): `Ṗ = Sᵀ V` (paper eq. 1).
    pub fn vel_ned(&self) -> Vector3<f64> {
        self.q_body_to_world * self.vel_body
    }

    /// Angular momentum about the centre of mass, world NED (kg·m²/s): `Sᵀ I Ω`.
    pub fn angular_momentum_ned(&self, v: &Vehicle) -> Vector3<f64> {
        let i = Vector3::from(v.rigid_body.inertia_kg_m2);
        self.q_body_to_world * i.component_mul(&self.omega_body)
    }
}

/// Indices of the paper's 12-state vector (eq. 13), `X = [U, V, W, P, Q, R, X, Y, Z, φ, θ, ψ]`,
/// and of its 8-state reduction (eq. 24), `[W, P, Q, R, Z, φ, θ, ψ]`: the flight
/// crate's, so the model, the design and the control law share one definition.
pub use hoverlab_flight::control::{state8 as x8, state12 as x12};

/// Indices of the paper's output vector (eq. 13): `Y = [ā_x, ā_y, ḡ_x, ḡ_y, ḡ_z, N̄_y]`.
pub mod y6 {
    /// accelerometer x, paper sign (ā = −specific force)
    pub const A_X: usize = 0;
    /// accelerometer y, paper sign
    pub const A_Y: usize = 1;
    /// gyro x (rad/s)
    pub const G_X: usize = 2;
    /// gyro y (rad/s)
    pub const G_Y: usize = 3;
    /// gyro z (rad/s)
    pub const G_Z: usize = 4;
    /// compass y
    pub const N_Y: usize = 5;
    /// number of outputs
    pub const LEN: usize = 6;
    /// names, in order
    pub const NAMES: [&str; LEN] = ["a_x", "a_y", "g_x", "g_y", "g_z", "N_y"];
}
