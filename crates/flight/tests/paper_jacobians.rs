//! The hand-written Jacobians of `ekf` and `ekf-bias` against central finite
//! differences of the model functions, over random states (proptest).
//!
//! Tolerance: central differences with step h = 1e-6 have a truncation error
//! ~h² |f'''| ≈ 1e-12 and a rounding error ~ε/h ≈ 1e-10 (f64); 1e-6 absolute on
//! entries of size ≲ 10 (g0 on the accelerometer rows) leaves a wide margin while
//! any wrong sign or missing term (≥ 1e-3 here) fails.

use hoverlab_flight::calibration::{down_from_roll_pitch, heading_from_north, horizontal_north_body};
use hoverlab_flight::estimators::ekf::{acc_jacobian, acc_model, predict_state, prediction_jacobian};
use hoverlab_flight::{Euler, MagReading, attitude::quaternion_from_euler};
use nalgebra::{Matrix3x6, Matrix6, Vector3, Vector6};
use proptest::prelude::*;
use proptest::test_runner::RngSeed;

const H: f64 = 1e-6;
const TOL: f64 = 1e-6;

fn fd_prediction(x: &Vector6<f64>, w: &Vector3<f64>, dt: f64) -> Matrix6<f64> {
    let mut j = Matrix6::zeros();
    for k in 0..6 {
        let mut xp = *x;
        let mut xm = *x;
        xp[k] += H;
        xm[k] -= H;
        let d = (predict_state(&xp, w, dt).0 - predict_state(&xm, w, dt).0) / (2.0 * H);
        j.set_column(k, &d);
    }
    j
}

fn fd_acc(x: &Vector6<f64>, g: f64) -> Matrix3x6<f64> {
    let mut j = Matrix3x6::zeros();
    for k in 0..6 {
        let mut xp = *x;
        let mut xm = *x;
        xp[k] += H;
        xm[k] -= H;
        j.set_column(k, &((acc_model(&xp, g) - acc_model(&xm, g)) / (2.0 * H)));
    }
    j
}

fn angle() -> impl Strategy<Value = f64> {
    -3.1f64..3.1
}
/// |θ| ≤ 75°: away from the clamp at cos θ = 1e-3, where T(Φ) is not differentiable.
fn pitch() -> impl Strategy<Value = f64> {
    -1.3f64..1.3
}
fn rate() -> impl Strategy<Value = f64> {
    -3.0f64..3.0
}
fn bias() -> impl Strategy<Value = f64> {
    -0.2f64..0.2
}

proptest! {
    // a fixed seed: the same cases on every run (the project's streams are all seeded)
    #![proptest_config(ProptestConfig {
        cases: 512,
        rng_seed: RngSeed::Fixed(20240607),
        ..ProptestConfig::default()
    })]

    /// `ekf-bias`: the full 6×6 prediction Jacobian (angles and biases).
    #[test]
    fn ekf_bias_prediction_jacobian_matches_central_differences(
        phi in angle(), theta in pitch(), psi in angle(),
        bx in bias(), by in bias(), bz in bias(),
        wx in rate(), wy in rate(), wz in rate(), dt in 0.001f64..0.05,
    ) {
        let x = Vector6::new(phi, theta, psi, bx, by, bz);
        let w = Vector3::new(wx, wy, wz);
        let analytic = prediction_jacobian(&x, &w, dt);
        let numeric = fd_prediction(&x, &w, dt);
        let err = (analytic - numeric).abs().max();
        prop_assert!(err < TOL, "max |F − F_fd| = {err:e}\nF = {analytic}\nF_fd = {numeric}");
    }

    /// `ekf`: the 3×3 angle block (the bias is a fixed correction there).
    #[test]
    fn ekf_prediction_jacobian_matches_central_differences(
        phi in angle(), theta in pitch(), psi in angle(),
        wx in rate(), wy in rate(), wz in rate(), dt in 0.001f64..0.05,
    ) {
        let x = Vector6::new(phi, theta, psi, 0.0, 0.0, 0.0);
        let w = Vector3::new(wx, wy, wz);
        let analytic = prediction_jacobian(&x, &w, dt).fixed_view::<3, 3>(0, 0).into_owned();
        let numeric = fd_prediction(&x, &w, dt).fixed_view::<3, 3>(0, 0).into_owned();
        let err = (analytic - numeric).abs().max();
        prop_assert!(err < TOL, "max |F − F_fd| = {err:e}");
    }

    /// The accelerometer measurement Jacobian (both filters share it; zero bias columns).
    #[test]
    fn accelerometer_jacobian_matches_central_differences(
        phi in angle(), theta in pitch(), psi in angle(), bx in bias(),
    ) {
        let x = Vector6::new(phi, theta, psi, bx, 0.0, 0.0);
        let analytic = acc_jacobian(&x, 9.81);
        let numeric = fd_acc(&x, 9.81);
        let err = (analytic - numeric).abs().max();
        prop_assert!(err < TOL, "max |H − H_fd| = {err:e}\nH = {analytic}\nH_fd = {numeric}");
    }

    /// The accelerometer model is the rotated gravity: g0 Rᵀ e_D.
    #[test]
    fn accelerometer_model_is_rotated_gravity(phi in angle(), theta in pitch(), psi in angle()) {
        let q = quaternion_from_euler(&Euler { roll: phi, pitch: theta, yaw: psi });
        let expected = q.inverse() * Vector3::new(0.0, 0.0, 9.81);
        let h = acc_model(&Vector6::new(phi, theta, psi, 0.0, 0.0, 0.0), 9.81);
        prop_assert!((h - expected).norm() < 1e-12, "{h} vs {expected}");
    }

    /// The heading measurement (model h = ψ, Jacobian e_ψ) is exact: the
    /// tilt-compensated compass of any attitude gives back its ψ, for a 3-axis
    /// magnetometer with dip and for the 2-axis compass of a horizontal field.
    #[test]
    fn heading_measurement_returns_the_yaw(
        phi in -1.2f64..1.2, theta in -1.2f64..1.2, psi in angle(), dip in -1.2f64..1.2,
    ) {
        let q = quaternion_from_euler(&Euler { roll: phi, pitch: theta, yaw: psi });
        let down = down_from_roll_pitch(phi, theta);
        let mag3 = q.inverse() * Vector3::new(dip.cos(), 0.0, dip.sin());
        let n3 = horizontal_north_body(&MagReading::Mag3(mag3), &down).unwrap();
        let e3 = (heading_from_north(&n3, phi, theta) - psi + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI;
        prop_assert!(e3.abs() < 1e-9, "Mag3 heading error {e3:e}");
        let north = q.inverse() * Vector3::x();
        if phi.cos() * theta.cos() > 0.1 {
            let n2 = horizontal_north_body(&MagReading::Compass2 { x: north.x, y: north.y }, &down).unwrap();
            prop_assert!((n2 - north).norm() < 1e-9, "Compass2 completed north {n2} vs {north}");
        }
    }
}

/// Inside the gimbal clamp (|cos θ| < `GIMBAL_COS_MIN`) the model flies the clamped cosine
/// ±1e-3 with the sign of cos θ; the Jacobian's roll and bias columns must be the derivatives of
/// that clamped model, on both sides of θ = +90° and of θ = −90°. (The pitch column is not: the
/// clamped model is not differentiable in θ there.)
#[test]
fn in_the_gimbal_clamp_the_jacobian_is_that_of_the_clamped_model() {
    let w = Vector3::new(0.4, -0.7, 1.1);
    let dt = 0.01;
    let eps = 1e-4; // cos θ ≈ ±1e-4, inside the clamp
    let half_pi = std::f64::consts::FRAC_PI_2;
    for theta in [half_pi - eps, half_pi + eps, -half_pi + eps, -half_pi - eps] {
        assert!(theta.cos().abs() < hoverlab_flight::attitude::GIMBAL_COS_MIN);
        let x = Vector6::new(0.3, theta, -0.5, 0.02, -0.01, 0.03);
        let (_, clamped) = predict_state(&x, &w, dt);
        assert!(clamped, "θ = {theta} must be inside the clamp");
        let analytic = prediction_jacobian(&x, &w, dt);
        let numeric = fd_prediction(&x, &w, dt);
        for col in [0, 3, 4, 5] {
            for row in 0..6 {
                let (a, n) = (analytic[(row, col)], numeric[(row, col)]);
                assert!(
                    (a - n).abs() <= 1e-6 * n.abs().max(1.0),
                    "θ = {theta}: F[{row},{col}] = {a}, finite difference {n}"
                );
            }
        }
    }
}
