//! Linearization about hover, paper eq. (13) and its 8-state reduction eq. (24),
//! by central differences of the nonlinear model.
//!
//! ```text
//! Ẋ = A X + B U,   Y = C X + D U                                        (13)
//! X = [U, V, W, P, Q, R, X, Y, Z, φ, θ, ψ]      (deviations from hover)
//! U = [PWM1, PWM2, PWM3, PWM4] (µs, deviations from PWM_0)
//! Y = [ā_x, ā_y, ḡ_x, ḡ_y, ḡ_z, N̄_y]
//! ```
//!
//! The model differentiated is: the rigid body of eq. (1)–(6)
//! ([`crate::dynamics::derivative_x12`]); the actuators by their static curves
//! ω_i = ω_ss(PWM_i) (the paper's 12-state model neglects the lag τ, so B carries the
//! static gains k_i); and the noise- and bias-free sensor models: gyro Ω (eq. 7),
//! compass eq. (10), and the accelerometer in the paper's near-hover form
//! ([`crate::sensors::accelerometer::paper_quasi_static_reading`]).
//!
//! **Accelerometer rows and signs.** Y's ā is the paper's quantity, `ā = −f`
//! (f the specific force of docs/conventions.md), so C's rows ā_x = −g0 θ, ā_y = g0 φ equal
//! eq. (13c). The lever-arm term then enters with a minus sign,
//! `ā = S g − Ω̇ × r − Ω × (Ω × r)`, the physical one for `ā = −f`; the paper's eq. (8)
//! writes `+Ω̇ × r`, so **our D = −D(13d)**: equal in magnitude, opposite in sign.
//! [`LinearModel::with_specific_force_outputs`] gives the rows for `f` instead
//! (C rows negated, D then equal to (13d) including sign).
//!
//! The paper prints C (13c) with 11 columns per row (a typo); ours is 6 × 12.

use crate::actuators::Actuators;
use crate::dynamics::derivative_x12;
use crate::error::ModelError;
use crate::params::Vehicle;
use crate::sensors::accelerometer::paper_quasi_static_reading;
use crate::sensors::compass::compass2_model;
use crate::state::{x8, x12, y6};
use hoverlab_flight::Euler;
use hoverlab_flight::attitude::quaternion_from_euler;
use nalgebra::{DMatrix, SVector, Vector3};

/// Central-difference step for the states (rad, m, m/s, rad/s). Truncation error of
/// the g0 sin θ terms is g0 h²/6 ≈ 2e-10, rounding ≈ ε g0 / h ≈ 2e-10.
pub const STATE_STEP: f64 = 1e-5;
/// Central-difference step for the PWM inputs (µs). The static curve is quadratic and
/// thrust quartic in PWM: truncation ≈ 1e-12, rounding ≈ 1e-12.
pub const INPUT_STEP_US: f64 = 1e-3;

/// A linear state-space model about hover, in the paper's order (eq. 13).
#[derive(Clone, Debug, PartialEq)]
pub struct LinearModel {
    /// State names, `[U, V, W, P, Q, R, X, Y, Z, phi, theta, psi]`.
    pub states: Vec<&'static str>,
    /// Input names, `[PWM1, PWM2, PWM3, PWM4]` (µs).
    pub inputs: Vec<&'static str>,
    /// Output names, `[a_x, a_y, g_x, g_y, g_z, N_y]`.
    pub outputs: Vec<&'static str>,
    /// A (12 × 12).
    pub a: DMatrix<f64>,
    /// B (12 × 4), per µs.
    pub b: DMatrix<f64>,
    /// C (6 × 12).
    pub c: DMatrix<f64>,
    /// D (6 × 4), per µs.
    pub d: DMatrix<f64>,
    /// Hover rotor speed ω0 (rad/s).
    pub omega0_rad_s: f64,
    /// Trim PWM_0 of each motor (µs): the input the deviations U are taken from.
    pub pwm0_us: [f64; 4],
}

/// Input names.
pub const INPUT_NAMES: [&str; 4] = ["PWM1", "PWM2", "PWM3", "PWM4"];

/// Paper eq. (13) for a vehicle: A, B, C, D about hover at ψ = 0 (position origin),
/// by central differences (steps [`STATE_STEP`], [`INPUT_STEP_US`]).
///
/// Does not validate; an invalid vehicle (see [`Vehicle::validate`]) gives NaN or
/// meaningless entries. [`try_linearize`] validates first.
///
/// # Example
/// ```
/// use hoverlab_model::{Vehicle, linearize};
/// let m = linearize(&Vehicle::default());
/// assert!((m.a[(0, 10)] + 9.81).abs() < 1e-6); // U̇ = −g0 θ
/// assert!((m.b[(3, 1)] - 1.0851).abs() < 0.015 * 1.0851); // Ṗ per µs of PWM2
/// ```
pub fn linearize(v: &Vehicle) -> LinearModel {
    let act = Actuators::new(v);
    let u0 = v.motors.pwm0_us;
    let x0 = SVector::<f64, 12>::zeros();
    let f = |x: &SVector<f64, 12>, u: &[f64; 4]| derivative_x12(v, x, &static_speeds(&act, u));
    let y = |x: &SVector<f64, 12>, u: &[f64; 4]| outputs(v, &act, x, u);

    let mut a = DMatrix::zeros(x12::LEN, x12::LEN);
    let mut c = DMatrix::zeros(y6::LEN, x12::LEN);
    for j in 0..x12::LEN {
        let mut xp = x0;
        let mut xm = x0;
        xp[j] += STATE_STEP;
        xm[j] -= STATE_STEP;
        a.set_column(j, &((f(&xp, &u0) - f(&xm, &u0)) / (2.0 * STATE_STEP)));
        c.set_column(j, &((y(&xp, &u0) - y(&xm, &u0)) / (2.0 * STATE_STEP)));
    }
    let mut b = DMatrix::zeros(x12::LEN, 4);
    let mut d = DMatrix::zeros(y6::LEN, 4);
    for j in 0..4 {
        let mut up = u0;
        let mut um = u0;
        up[j] += INPUT_STEP_US;
        um[j] -= INPUT_STEP_US;
        b.set_column(j, &((f(&x0, &up) - f(&x0, &um)) / (2.0 * INPUT_STEP_US)));
        d.set_column(j, &((y(&x0, &up) - y(&x0, &um)) / (2.0 * INPUT_STEP_US)));
    }
    LinearModel {
        states: x12::NAMES.to_vec(),
        inputs: INPUT_NAMES.to_vec(),
        outputs: y6::NAMES.to_vec(),
        a,
        b,
        c,
        d,
        omega0_rad_s: v.hover_omega_rad_s(),
        pwm0_us: u0,
    }
}

/// State names of [`linearize_with_motor_lag`]: the 12 of eq. (13), then the rotor speeds.
pub const STATE_NAMES_WITH_LAG: [&str; 16] = [
    "U", "V", "W", "P", "Q", "R", "X", "Y", "Z", "phi", "theta", "psi", "omega1", "omega2", "omega3", "omega4",
];

/// Eq. (13) extended with the motor lag of eq. (12): 16 states, the 12 of the paper
/// then the rotor-speed deviations ω1..ω4 (rad/s), same inputs and outputs.
///
/// ```text
/// ẋ12 = A x12 + (∂f/∂ω) δω,    δω̇ = (K δPWM − δω) / τ,   K = diag(k_i)
/// ```
/// The paper's 12-state model neglects τ = 0.162 s; this one lets a design check
/// what the lag does to a gain. D is zero (Ω̇ is now a function of the rotor states).
/// `omega0_rad_s` and `pwm0_us` are the trim as in [`linearize`].
pub fn linearize_with_motor_lag(v: &Vehicle) -> LinearModel {
    const N: usize = x12::LEN + 4;
    let act = Actuators::new(v);
    let u0 = v.motors.pwm0_us;
    let w0 = v.hover_omega_rad_s();
    let split = |x: &SVector<f64, N>| {
        let x12v: SVector<f64, 12> = x.fixed_rows::<12>(0).into_owned();
        let w = [0, 1, 2, 3].map(|i| w0 + x[x12::LEN + i]);
        (x12v, w)
    };
    let f = |x: &SVector<f64, N>, u: &[f64; 4]| {
        let (x12v, w) = split(x);
        let mut dx = SVector::<f64, N>::zeros();
        dx.fixed_rows_mut::<12>(0).copy_from(&derivative_x12(v, &x12v, &w));
        let w_ss = static_speeds(&act, u);
        for i in 0..4 {
            dx[x12::LEN + i] = act.omega_dot(w_ss[i], w[i]);
        }
        dx
    };
    let y = |x: &SVector<f64, N>| {
        let (x12v, w) = split(x);
        outputs_at_speeds(v, &x12v, &w)
    };
    let x0 = SVector::<f64, N>::zeros();
    let mut a = DMatrix::zeros(N, N);
    let mut c = DMatrix::zeros(y6::LEN, N);
    for j in 0..N {
        // rotor-speed states are O(100) rad/s: a larger step keeps rounding down
        let h = if j < x12::LEN { STATE_STEP } else { 1e3 * STATE_STEP };
        let (mut xp, mut xm) = (x0, x0);
        xp[j] += h;
        xm[j] -= h;
        a.set_column(j, &((f(&xp, &u0) - f(&xm, &u0)) / (2.0 * h)));
        c.set_column(j, &((y(&xp) - y(&xm)) / (2.0 * h)));
    }
    let mut b = DMatrix::zeros(N, 4);
    for j in 0..4 {
        let (mut up, mut um) = (u0, u0);
        up[j] += INPUT_STEP_US;
        um[j] -= INPUT_STEP_US;
        b.set_column(j, &((f(&x0, &up) - f(&x0, &um)) / (2.0 * INPUT_STEP_US)));
    }
    LinearModel {
        states: STATE_NAMES_WITH_LAG.to_vec(),
        inputs: INPUT_NAMES.to_vec(),
        outputs: y6::NAMES.to_vec(),
        a,
        b,
        c,
        d: DMatrix::zeros(y6::LEN, 4),
        omega0_rad_s: w0,
        pwm0_us: u0,
    }
}

/// [`linearize`] after [`Vehicle::validate`].
///
/// # Errors
/// The vehicle's first broken rule.
pub fn try_linearize(v: &Vehicle) -> Result<LinearModel, ModelError> {
    v.validate()?;
    Ok(linearize(v))
}

/// The 8-state model of paper eq. (24), `X = [W, P, Q, R, Z, φ, θ, ψ]`: the rows and
/// columns of A, and the rows of B, of those states. Returns `(A8, B8)`.
///
/// A model whose matrices are not 12 × 12 and 12 × 4 gives empty matrices.
pub fn reduce_to_8(m: &LinearModel) -> (DMatrix<f64>, DMatrix<f64>) {
    if m.a.shape() != (x12::LEN, x12::LEN) || m.b.nrows() != x12::LEN {
        return (DMatrix::zeros(0, 0), DMatrix::zeros(0, 0));
    }
    let a8 = DMatrix::from_fn(x8::LEN, x8::LEN, |i, j| m.a[(x8::IN_12[i], x8::IN_12[j])]);
    let b8 = DMatrix::from_fn(x8::LEN, m.b.ncols(), |i, j| m.b[(x8::IN_12[i], j)]);
    (a8, b8)
}

/// The 8-state model of eq. (24) with the motor lag: `X = [W, P, Q, R, Z, φ, θ, ψ,
/// δω1..δω4]`, the rows and columns of those states of [`linearize_with_motor_lag`]'s
/// 16-state model. Returns `(A, B)` (12 × 12, 12 × 4).
///
/// A model that is not 16-state gives empty matrices.
pub fn reduce_lagged_to_12(m: &LinearModel) -> (DMatrix<f64>, DMatrix<f64>) {
    if m.a.shape() != (x12::LEN + 4, x12::LEN + 4) || m.b.nrows() != x12::LEN + 4 {
        return (DMatrix::zeros(0, 0), DMatrix::zeros(0, 0));
    }
    let idx: Vec<usize> = x8::IN_12.iter().copied().chain(x12::LEN..x12::LEN + 4).collect();
    let a = DMatrix::from_fn(idx.len(), idx.len(), |i, j| m.a[(idx[i], idx[j])]);
    let b = DMatrix::from_fn(idx.len(), m.b.ncols(), |i, j| m.b[(idx[i], j)]);
    (a, b)
}

impl LinearModel {
    /// The same model with the accelerometer outputs as specific force `f = −ā`
    /// (the convention of docs/conventions.md): C and D rows ā_x, ā_y negated, renamed `f_x`, `f_y`.
    /// Its D equals the paper's (13d) including sign.
    pub fn with_specific_force_outputs(&self) -> LinearModel {
        let mut m = self.clone();
        for r in [y6::A_X, y6::A_Y] {
            m.c.row_mut(r).neg_mut();
            m.d.row_mut(r).neg_mut();
        }
        m.outputs[y6::A_X] = "f_x";
        m.outputs[y6::A_Y] = "f_y";
        m
    }
}

/// ω_i = ω_ss(PWM_i), unquantized (the static part of eq. 12).
fn static_speeds(act: &Actuators, u: &[f64; 4]) -> [f64; 4] {
    [0, 1, 2, 3].map(|i| act.curves[i].omega_ss(u[i]))
}

/// The noise-free outputs Y of eq. (13) at a 12-state and PWM input.
fn outputs(v: &Vehicle, act: &Actuators, x: &SVector<f64, 12>, u: &[f64; 4]) -> SVector<f64, 6> {
    outputs_at_speeds(v, x, &static_speeds(act, u))
}

/// The noise-free outputs Y of eq. (13) at a 12-state and rotor speeds (rad/s).
fn outputs_at_speeds(v: &Vehicle, x: &SVector<f64, 12>, motor_omega_rad_s: &[f64; 4]) -> SVector<f64, 6> {
    let euler = Euler {
        roll: x[x12::PHI],
        pitch: x[x12::THETA],
        yaw: x[x12::PSI],
    };
    let s_world_to_body = quaternion_from_euler(&euler)
        .to_rotation_matrix()
        .into_inner()
        .transpose();
    let omega_body = Vector3::new(x[x12::P], x[x12::Q], x[x12::R]);
    let dx = derivative_x12(v, x, motor_omega_rad_s);
    let omega_dot_body = Vector3::new(dx[x12::P], dx[x12::Q], dx[x12::R]);
    let r = Vector3::from(v.accelerometer.position_m);
    let a_bar = paper_quasi_static_reading(&s_world_to_body, v.rigid_body.g0_m_s2, &omega_body, &omega_dot_body, &r);
    let (_, n_y) = compass2_model(euler.yaw, &v.compass.field_ned);
    let mut y = SVector::<f64, 6>::zeros();
    y[y6::A_X] = a_bar.x;
    y[y6::A_Y] = a_bar.y;
    y[y6::G_X] = omega_body.x;
    y[y6::G_Y] = omega_body.y;
    y[y6::G_Z] = omega_body.z;
    y[y6::N_Y] = n_y;
    y
}
