//! The linearization about hover against the paper's printed eq. (13) and (24),
//! typed in from the paper (an independent reference: our model is built from
//! Table II, inertia and coefficients, never from these numbers).
//!
//! Tolerances: A and C are exact in the paper (0, ±1, ±g0) → 1e-6 absolute.
//! B is rounded to 3–4 digits in the paper and our ω0 and inertia are derived
//! (docs/vehicle.md) → 1.5 % relative on non-zero entries, zeros to 1e-9.
//! D is B's Ω̇ rows times the 5.2 cm lever arm → same 1.5 %, magnitudes only
//! (the paper's sign of the lever-arm term is not the physical one: see `linearize`).

use hoverlab_model::state::{x8, x12, y6};
use hoverlab_model::{LinearModel, Vehicle, linearize, reduce_to_8};
use nalgebra::DMatrix;

const G0: f64 = 9.81;

#[rustfmt::skip]
fn paper_a() -> DMatrix<f64> {
    // eq. (13a)
    DMatrix::from_row_slice(12, 12, &[
        0.,0.,0.,0.,0.,0.,0.,0.,0.,0.,-G0,0.,
        0.,0.,0.,0.,0.,0.,0.,0.,0.,G0,0.,0.,
        0.,0.,0.,0.,0.,0.,0.,0.,0.,0.,0.,0.,
        0.,0.,0.,0.,0.,0.,0.,0.,0.,0.,0.,0.,
        0.,0.,0.,0.,0.,0.,0.,0.,0.,0.,0.,0.,
        0.,0.,0.,0.,0.,0.,0.,0.,0.,0.,0.,0.,
        1.,0.,0.,0.,0.,0.,0.,0.,0.,0.,0.,0.,
        0.,1.,0.,0.,0.,0.,0.,0.,0.,0.,0.,0.,
        0.,0.,1.,0.,0.,0.,0.,0.,0.,0.,0.,0.,
        0.,0.,0.,1.,0.,0.,0.,0.,0.,0.,0.,0.,
        0.,0.,0.,0.,1.,0.,0.,0.,0.,0.,0.,0.,
        0.,0.,0.,0.,0.,1.,0.,0.,0.,0.,0.,0.,
    ])
}

#[rustfmt::skip]
fn paper_b() -> DMatrix<f64> {
    // eq. (13b)
    DMatrix::from_row_slice(12, 4, &[
         0.,      0.,      0.,      0.,
         0.,      0.,      0.,      0.,
        -0.0307, -0.0310, -0.0421, -0.0307,
         0.,      1.0851,  0.,     -1.0743,
         1.0742,  0.,     -1.4713,  0.,
         0.0483, -0.0488,  0.0661, -0.0483,
         0.,      0.,      0.,      0.,
         0.,      0.,      0.,      0.,
         0.,      0.,      0.,      0.,
         0.,      0.,      0.,      0.,
         0.,      0.,      0.,      0.,
         0.,      0.,      0.,      0.,
    ])
}

#[rustfmt::skip]
fn paper_c() -> DMatrix<f64> {
    // eq. (13c). The paper prints 11 columns per row; the 12-column reading:
    // ā_x = −g0 θ, ā_y = g0 φ (ā = S g), gyro = (P, Q, R), N̄_y = −ψ (eq. 10).
    DMatrix::from_row_slice(6, 12, &[
        0.,0.,0.,0.,0.,0.,0.,0.,0.,0.,-G0,0.,
        0.,0.,0.,0.,0.,0.,0.,0.,0.,G0,0.,0.,
        0.,0.,0.,1.,0.,0.,0.,0.,0.,0.,0.,0.,
        0.,0.,0.,0.,1.,0.,0.,0.,0.,0.,0.,0.,
        0.,0.,0.,0.,0.,1.,0.,0.,0.,0.,0.,0.,
        0.,0.,0.,0.,0.,0.,0.,0.,0.,0.,0.,-1.,
    ])
}

#[rustfmt::skip]
fn paper_d() -> DMatrix<f64> {
    // eq. (13d)
    DMatrix::from_row_slice(6, 4, &[
        -0.0559,  0.,      0.0765,  0.,
         0.,      0.0564,  0.,     -0.0559,
         0.,      0.,      0.,      0.,
         0.,      0.,      0.,      0.,
         0.,      0.,      0.,      0.,
         0.,      0.,      0.,      0.,
    ])
}

fn model() -> LinearModel {
    linearize(&Vehicle::default())
}

fn assert_abs(name: &str, ours: &DMatrix<f64>, paper: &DMatrix<f64>, tol: f64) {
    assert_eq!(ours.shape(), paper.shape(), "{name} shape");
    for i in 0..ours.nrows() {
        for j in 0..ours.ncols() {
            let e = (ours[(i, j)] - paper[(i, j)]).abs();
            assert!(
                e <= tol,
                "{name}[{i},{j}] = {} vs paper {} (|err| {e:e} > {tol:e})",
                ours[(i, j)],
                paper[(i, j)]
            );
        }
    }
}

/// Relative check on the paper's non-zero entries, `zero_tol` absolute on its zeros;
/// `sign` = −1 compares magnitudes with flipped sign. Returns the worst relative error.
fn assert_rel(name: &str, ours: &DMatrix<f64>, paper: &DMatrix<f64>, sign: f64, rel: f64, zero_tol: f64) -> f64 {
    assert_eq!(ours.shape(), paper.shape(), "{name} shape");
    let mut worst: f64 = 0.0;
    for i in 0..ours.nrows() {
        for j in 0..ours.ncols() {
            let (o, p) = (ours[(i, j)], sign * paper[(i, j)]);
            if p == 0.0 {
                assert!(o.abs() <= zero_tol, "{name}[{i},{j}] = {o:e}, paper 0");
            } else {
                let e = (o - p).abs() / p.abs();
                worst = worst.max(e);
                assert!(e <= rel, "{name}[{i},{j}] = {o} vs paper {p} ({:.2} %)", 100.0 * e);
            }
        }
    }
    worst
}

#[test]
fn a_matrix_equals_eq13a() {
    assert_abs("A", &model().a, &paper_a(), 1e-6);
}

#[test]
fn c_matrix_equals_eq13c() {
    assert_abs("C", &model().c, &paper_c(), 1e-6);
}

#[test]
fn b_matrix_is_within_1_5_percent_of_eq13b() {
    let worst = assert_rel("B", &model().b, &paper_b(), 1.0, 0.015, 1e-9);
    println!("B: worst relative error vs paper {:.3} %", 100.0 * worst);
}

#[test]
fn d_matrix_equals_eq13d_in_magnitude_with_the_physical_sign() {
    let m = model();
    let worst = assert_rel("D", &m.d, &paper_d(), -1.0, 0.015, 1e-9);
    println!("D: worst relative error vs −paper {:.3} %", 100.0 * worst);
    // in the specific-force convention D equals the paper's including sign, C's ā rows flip
    let f = m.with_specific_force_outputs();
    assert_rel("D_f", &f.d, &paper_d(), 1.0, 0.015, 1e-9);
    assert!((f.c[(y6::A_X, x12::THETA)] - G0).abs() < 1e-6);
    assert!((f.c[(y6::A_Y, x12::PHI)] + G0).abs() < 1e-6);
}

#[test]
fn d_is_the_lever_arm_times_b() {
    // independent closed form: ā = −Ω̇ × r, r = (0, 0, r_z) ⇒ ā_x = −r_z Q̇, ā_y = r_z Ṗ
    let m = model();
    let rz = Vehicle::default().accelerometer.position_m[2];
    for j in 0..4 {
        assert!((m.d[(y6::A_X, j)] + rz * m.b[(x12::Q, j)]).abs() < 1e-9);
        assert!((m.d[(y6::A_Y, j)] - rz * m.b[(x12::P, j)]).abs() < 1e-9);
    }
}

#[test]
fn b_matches_the_closed_form_static_gains() {
    // ∂Ẇ/∂PWM_i = −2 K_T ω0 k_i / m, ∂Ṗ/∂PWM_2 = 2 K_T ω0 k_2 d / Ixx, ... (eq. 5, 12)
    let v = Vehicle::default();
    let m = model();
    let w0 = v.hover_omega_rad_s();
    let kt = v.propeller.thrust_coeff;
    let k = v.motors.gain_rad_s_per_us;
    let [ixx, iyy, izz] = v.rigid_body.inertia_kg_m2;
    let (d, km, mass) = (v.rigid_body.arm_m, v.propeller.yaw_moment_coeff_m, v.rigid_body.mass_kg);
    let df = |i: usize| 2.0 * kt * w0 * k[i];
    let yaw_sign = [1.0, -1.0, 1.0, -1.0];
    for (i, sign) in yaw_sign.iter().enumerate() {
        let tol = 1e-9 * df(i).max(1.0) * 100.0;
        assert!((m.b[(x12::W, i)] + df(i) / mass).abs() < tol);
        assert!((m.b[(x12::R, i)] - sign * df(i) * km / izz).abs() < tol);
    }
    assert!((m.b[(x12::P, 1)] - df(1) * d / ixx).abs() < 1e-7);
    assert!((m.b[(x12::P, 3)] + df(3) * d / ixx).abs() < 1e-7);
    assert!((m.b[(x12::Q, 0)] - df(0) * d / iyy).abs() < 1e-7);
    assert!((m.b[(x12::Q, 2)] + df(2) * d / iyy).abs() < 1e-7);
}

#[rustfmt::skip]
#[test]
fn reduction_equals_eq24() {
    let (a8, b8) = reduce_to_8(&model());
    let paper_a8 = DMatrix::from_row_slice(8, 8, &[
        0.,0.,0.,0.,0.,0.,0.,0.,
        0.,0.,0.,0.,0.,0.,0.,0.,
        0.,0.,0.,0.,0.,0.,0.,0.,
        0.,0.,0.,0.,0.,0.,0.,0.,
        1.,0.,0.,0.,0.,0.,0.,0.,
        0.,1.,0.,0.,0.,0.,0.,0.,
        0.,0.,1.,0.,0.,0.,0.,0.,
        0.,0.,0.,1.,0.,0.,0.,0.,
    ]);
    let paper_b8 = DMatrix::from_row_slice(8, 4, &[
        -0.0307, -0.0310, -0.0421, -0.0307,
         0.,      1.0851,  0.,     -1.0743,
         1.0742,  0.,     -1.4713,  0.,
         0.0483, -0.0488,  0.0661, -0.0483,
         0.,      0.,      0.,      0.,
         0.,      0.,      0.,      0.,
         0.,      0.,      0.,      0.,
         0.,      0.,      0.,      0.,
    ]);
    assert_abs("A8", &a8, &paper_a8, 1e-6);
    assert_rel("B8", &b8, &paper_b8, 1.0, 0.015, 1e-9);
    assert_eq!(x8::NAMES, ["W", "P", "Q", "R", "Z", "phi", "theta", "psi"]);
}

#[test]
fn names_and_trim_are_reported() {
    let m = model();
    assert_eq!(m.states, x12::NAMES.to_vec());
    assert_eq!(m.inputs, vec!["PWM1", "PWM2", "PWM3", "PWM4"]);
    assert_eq!(m.outputs, vec!["a_x", "a_y", "g_x", "g_y", "g_z", "N_y"]);
    assert!((m.omega0_rad_s - 407.18).abs() < 0.01);
    assert_eq!(m.pwm0_us, [1254.2, 1250.0, 1265.9, 1322.9]);
}

#[test]
fn linearization_predicts_a_small_nonlinear_step() {
    // A second, independent check of B: the nonlinear model's response to a small
    // PWM step over 10 ms, against x(t) ≈ A x t + B u t (+ A B u t²/2).
    use hoverlab_model::{Plant, PlantState};
    let v = Vehicle::default();
    let m = model();
    let mut plant = Plant::new(v.clone(), PlantState::hover(&v));
    plant.actuators.quantize = false;
    let du = [0.05, -0.03, 0.02, 0.01]; // small: the second-order terms are ~ Δω / 2ω0 ≈ 1e-4
    let pwm: [f64; 4] = [0, 1, 2, 3].map(|i| v.motors.pwm0_us[i] + du[i]);
    let omega_cmd = plant.actuators.omega_command_rad_s(&pwm);
    // drive the rotors at ω_ss directly (the 12-state model has no lag)
    plant.state.motor_omega_rad_s = omega_cmd;
    let t = 0.01;
    for _ in 0..10 {
        plant.step_omega_command(&omega_cmd, t / 10.0);
    }
    let u = nalgebra::DVector::from_column_slice(&du);
    let xdot = &m.b * &u;
    let pq = plant.state.omega_body;
    for (k, idx) in [x12::P, x12::Q, x12::R].into_iter().enumerate() {
        let lin = xdot[idx] * t;
        assert!(
            (pq[k] - lin).abs() < 1e-3 * lin.abs().max(1e-6),
            "{k}: {} vs {lin}",
            pq[k]
        );
    }
    let w_lin = xdot[x12::W] * t;
    assert!(
        (plant.state.vel_body.z - w_lin).abs() < 1e-2 * w_lin.abs(),
        "{} vs {w_lin}",
        plant.state.vel_body.z
    );
}

#[test]
fn motor_lag_model_reduces_to_eq13_in_steady_state() {
    // With the lag, the rotor block is −I/τ with input K/τ; in steady state
    // δω = K δPWM, so (∂f/∂ω) K must give back the static B of eq. (13).
    use hoverlab_model::linearize_with_motor_lag;
    let v = Vehicle::default();
    let m12 = model();
    let m16 = linearize_with_motor_lag(&v);
    assert_eq!(m16.a.shape(), (16, 16));
    assert_abs("A16[:12,:12]", &m16.a.view((0, 0), (12, 12)).into_owned(), &m12.a, 1e-6);
    let tau = v.motors.tau_s;
    let k = v.motors.gain_rad_s_per_us;
    for (i, k_i) in k.iter().enumerate() {
        for j in 0..4 {
            let expect_a = if i == j { -1.0 / tau } else { 0.0 };
            let expect_b = if i == j { k_i / tau } else { 0.0 };
            assert!(
                (m16.a[(12 + i, 12 + j)] - expect_a).abs() < 1e-6,
                "A16[{},{}]",
                12 + i,
                12 + j
            );
            assert!((m16.b[(12 + i, j)] - expect_b).abs() < 1e-6, "B16[{},{j}]", 12 + i);
        }
    }
    assert!(
        m16.b.view((0, 0), (12, 4)).amax() < 1e-9,
        "PWM acts only through the rotors"
    );
    let k_diag = DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(&k));
    let b_static = m16.a.view((0, 12), (12, 4)) * &k_diag;
    let e = (&b_static - &m12.b).amax();
    assert!(e < 1e-6 * m12.b.amax(), "steady-state B differs by {e:e}");
    let d_static = m16.c.view((0, 12), (6, 4)) * &k_diag;
    assert!((&d_static - &m12.d).amax() < 1e-8, "steady-state D");
    assert!((m16.c.view((0, 0), (6, 12)).into_owned() - &m12.c).amax() < 1e-6);
}

#[test]
fn the_lagged_12_state_model_is_eq_24_with_the_motors_of_eq_12() {
    // eq. (12): τ δω̇ᵢ = kᵢ δPWMᵢ − δωᵢ. The reduced lagged model has the 8 states of eq. (24)
    // and the 4 motor speeds: the input reaches the body only through the motors (B's first 8
    // rows zero), the motor block is −I/τ with input kᵢ/τ, and the 8 body states evolve as in
    // eq. (24) (its A, the rotors' effect moved to the A columns of the motor speeds)
    let v = Vehicle::default();
    let (a, b) = hoverlab_model::reduce_lagged_to_12(&hoverlab_model::linearize_with_motor_lag(&v));
    assert_eq!(
        (a.shape(), b.shape()),
        ((12, 12), (12, 4)),
        "shapes of the reduced lagged model"
    );
    let (a8, _) = reduce_to_8(&model());
    let tau = v.motors.tau_s;
    for i in 0..8 {
        for j in 0..8 {
            assert!(
                (a[(i, j)] - a8[(i, j)]).abs() < 1e-9,
                "A[{i},{j}] {} vs eq. (24) {}",
                a[(i, j)],
                a8[(i, j)]
            );
        }
        for j in 0..4 {
            assert!(
                b[(i, j)].abs() < 1e-12,
                "B[{i},{j}] = {}: the input acts through the motors",
                b[(i, j)]
            );
        }
    }
    for m in 0..4 {
        for n in 0..4 {
            let want = if m == n { -1.0 / tau } else { 0.0 };
            assert!(
                (a[(8 + m, 8 + n)] - want).abs() < 1e-9,
                "motor block [{m},{n}] {}",
                a[(8 + m, 8 + n)]
            );
            let want_b = if m == n {
                v.motors.gain_rad_s_per_us[m] / tau
            } else {
                0.0
            };
            assert!(
                (b[(8 + m, n)] - want_b).abs() < 1e-9,
                "motor input [{m},{n}] {} vs {want_b}",
                b[(8 + m, n)]
            );
        }
    }
}

/// A model of the wrong size reduces to empty matrices, whichever of A and B is wrong (the
/// documented rule: no panic, no silent slice of the wrong states).
#[test]
fn a_model_of_the_wrong_size_reduces_to_nothing() {
    let full = model();
    let lagged = hoverlab_model::linearize_with_motor_lag(&Vehicle::default());
    let empty = (DMatrix::zeros(0, 0), DMatrix::zeros(0, 0));
    for (what, m) in [("12-state", full.clone()), ("16-state", lagged.clone())] {
        let n = m.a.nrows();
        let mut wrong_a = m.clone();
        wrong_a.a = DMatrix::zeros(n - 1, n - 1);
        let mut wrong_b = m.clone();
        wrong_b.b = DMatrix::zeros(n - 1, 4);
        for (case, bad) in [("A", &wrong_a), ("B", &wrong_b)] {
            let reduced = if what == "12-state" {
                reduce_to_8(bad)
            } else {
                hoverlab_model::reduce_lagged_to_12(bad)
            };
            assert_eq!(reduced, empty, "{what} model with {case} one row short");
        }
    }
    // and each reduction refuses the other's model
    assert_eq!(reduce_to_8(&lagged), empty);
    assert_eq!(hoverlab_model::reduce_lagged_to_12(&full), empty);
}
