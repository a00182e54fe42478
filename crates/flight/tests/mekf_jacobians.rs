//! Every hand-written Jacobian of the MEKF against central finite differences of
//! its model function, over random states (finite differences, docs/architecture.md).
//!
//! Step `H = 1e-6` (rad or rad/s): the central difference's truncation error is
//! O(H²·f''') ≈ 1e-12 and its rounding error O(ε/H) ≈ 1e-10, so agreement to
//! 1e-7 is a tight test of the derivation, not of the arithmetic.

use hoverlab_flight::attitude::{euler_from_quaternion, euler_zyx, quaternion_from_euler};
use hoverlab_flight::estimators::mekf::{
    acc_jacobian, acc_model, atan2_near_zero, compass_angle, compass_jacobian, error_transition, exp_rotation,
    mag_heading, mag_heading_jacobian, specific_force_direction, tangent_basis,
};
use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use proptest::prelude::*;
use proptest::test_runner::RngSeed;

const H: f64 = 1e-6;
const TOL: f64 = 1e-7;

fn quat() -> impl Strategy<Value = UnitQuaternion<f64>> {
    prop::array::uniform4(-1.0..1.0f64)
        .prop_filter("non-degenerate", |a| a.iter().map(|x| x * x).sum::<f64>() > 0.01)
        .prop_map(|a| UnitQuaternion::from_quaternion(Quaternion::new(a[0], a[1], a[2], a[3])))
}

fn vec3(r: f64) -> impl Strategy<Value = Vector3<f64>> {
    prop::array::uniform3(-r..r).prop_map(|a| Vector3::new(a[0], a[1], a[2]))
}

fn unit(j: usize) -> Vector3<f64> {
    let mut e = Vector3::zeros();
    e[j] = 1.0;
    e
}

/// The exact error after one gyro step, `(δθ⁺, δb⁺)`, from a nominal `(q, b)` and an
/// error `(δθ, δb)`, both propagated with the same gyro reading.
fn propagated_error(
    q: &UnitQuaternion<f64>,
    b: &Vector3<f64>,
    gyr: &Vector3<f64>,
    dt: f64,
    dtheta: &Vector3<f64>,
    dbias: &Vector3<f64>,
) -> (Vector3<f64>, Vector3<f64>) {
    let q_true = q * UnitQuaternion::from_scaled_axis(*dtheta);
    let b_true = b + dbias;
    let q_next = q * UnitQuaternion::from_scaled_axis((gyr - b) * dt);
    let q_true_next = q_true * UnitQuaternion::from_scaled_axis((gyr - b_true) * dt);
    ((q_next.inverse() * q_true_next).scaled_axis(), b_true - b)
}

proptest! {
    // a fixed seed: the same cases on every run (the project's streams are all seeded)
    #![proptest_config(ProptestConfig {
        cases: 256,
        rng_seed: RngSeed::Fixed(20240607),
        ..ProptestConfig::default()
    })]

    /// Φ = [[R(φ)ᵀ, −J_r(φ) dt], [0, I]] is the derivative of the exact one-step error map.
    #[test]
    fn error_transition_matches_finite_differences(
        q in quat(), b in vec3(0.1), gyr in vec3(8.0), dt in 0.001..0.02f64,
    ) {
        let (a, bm, dq) = error_transition(&(gyr - b), dt);
        // the nominal step is the one the filter takes
        let expected_dq = UnitQuaternion::from_scaled_axis((gyr - b) * dt);
        prop_assert!(dq.angle_to(&expected_dq) < 1e-14);
        for j in 0..3 {
            let e = unit(j) * H;
            let z = Vector3::zeros();
            let (tp, bp) = propagated_error(&q, &b, &gyr, dt, &e, &z);
            let (tm, bmm) = propagated_error(&q, &b, &gyr, dt, &-e, &z);
            let col_tt = (tp - tm) / (2.0 * H);
            let col_bt = (bp - bmm) / (2.0 * H);
            prop_assert!((col_tt - a.column(j)).amax() < TOL, "∂δθ⁺/∂δθ col {}: fd {:?} vs {:?}", j, col_tt, a.column(j));
            prop_assert!(col_bt.amax() < TOL);
            let (tp, bp) = propagated_error(&q, &b, &gyr, dt, &z, &e);
            let (tm, bmm) = propagated_error(&q, &b, &gyr, dt, &z, &-e);
            let col_tb = (tp - tm) / (2.0 * H);
            let col_bb = (bp - bmm) / (2.0 * H);
            prop_assert!((col_tb - bm.column(j)).amax() < TOL, "∂δθ⁺/∂δb col {}: fd {:?} vs {:?}", j, col_tb, bm.column(j));
            prop_assert!((col_bb - unit(j)).amax() < TOL);
        }
    }

    /// The accelerometer's tangent-plane model `(e₁·h, e₂·h)`, `h = −R(q ⊗ Exp(δθ))ᵀ e_D`.
    #[test]
    fn accelerometer_jacobian_matches_finite_differences(q in quat()) {
        let h = specific_force_direction(&q);
        let (e1, e2) = tangent_basis(&h);
        prop_assert!(e1.dot(&h).abs() < 1e-12 && e2.dot(&h).abs() < 1e-12 && e1.dot(&e2).abs() < 1e-12);
        prop_assert!((e1.norm() - 1.0).abs() < 1e-12 && (e2.norm() - 1.0).abs() < 1e-12);
        let jac = acc_jacobian(&e1, &e2);
        for j in 0..3 {
            let e = unit(j) * H;
            let fp = acc_model(&(q * UnitQuaternion::from_scaled_axis(e)), &e1, &e2);
            let fm = acc_model(&(q * UnitQuaternion::from_scaled_axis(-e)), &e1, &e2);
            let col = (fp - fm) / (2.0 * H);
            prop_assert!((col - jac.column(j)).amax() < TOL, "col {}: fd {:?} vs {:?}", j, col, jac.column(j));
        }
    }

    /// The magnetometer's horizontal angle `α(R(q ⊗ Exp(δθ)) m)`.
    #[test]
    fn magnetometer_heading_jacobian_matches_finite_differences(q in quat(), m in vec3(1.0)) {
        let w = q * m;
        prop_assume!(w.x * w.x + w.y * w.y > 0.05 * w.norm_squared());
        let jac = mag_heading_jacobian(&q, &m);
        for j in 0..3 {
            let e = unit(j) * H;
            let fp = mag_heading(&(q * UnitQuaternion::from_scaled_axis(e)), &m);
            let fm = mag_heading(&(q * UnitQuaternion::from_scaled_axis(-e)), &m);
            let d = hoverlab_flight::attitude::wrap_pi(fp - fm) / (2.0 * H);
            prop_assert!((d - jac[j]).abs() < TOL * 10.0, "component {}: fd {} vs {}", j, d, jac[j]);
        }
        // the component the filter fuses: a rotation about world down turns α one for one
        let down = q.inverse_transform_vector(&Vector3::z());
        prop_assert!((jac.dot(&down) - 1.0).abs() < 1e-9);
    }

    /// The 2-axis compass's angle `atan2(n_y, n_x)`, `n = R(q ⊗ Exp(δθ))ᵀ e_N`.
    #[test]
    fn compass_jacobian_matches_finite_differences(q in quat()) {
        let n = q.inverse_transform_vector(&Vector3::x());
        prop_assume!(n.x * n.x + n.y * n.y > 0.05);
        let jac = compass_jacobian(&q);
        for j in 0..3 {
            let e = unit(j) * H;
            let fp = compass_angle(&(q * UnitQuaternion::from_scaled_axis(e)));
            let fm = compass_angle(&(q * UnitQuaternion::from_scaled_axis(-e)));
            let d = hoverlab_flight::attitude::wrap_pi(fp - fm) / (2.0 * H);
            prop_assert!((d - jac[j]).abs() < TOL * 10.0, "component {}: fd {} vs {}", j, d, jac[j]);
        }
    }

    /// The fast Euler angles of the filters' output are the crate's ZYX angles, and
    /// give back the attitude.
    #[test]
    fn fast_euler_angles_match_the_crate_s(q in quat()) {
        let a = euler_zyx(&q);
        let b = euler_from_quaternion(&q);
        let back = quaternion_from_euler(&a);
        prop_assert!(back.angle_to(&q) < 1e-7, "euler {:?} gives back a different attitude", a);
        if b.pitch.abs() < 1.5 {
            prop_assert!((a.roll - b.roll).abs() < 1e-12 && (a.pitch - b.pitch).abs() < 1e-12
                && (a.yaw - b.yaw).abs() < 1e-12, "{:?} vs {:?}", a, b);
        }
    }

    /// The series paths of `Exp` and `atan2` equal the library functions to f64 rounding.
    #[test]
    fn series_exp_and_atan2_match_the_library(phi in vec3(0.05), y in -0.1..0.1f64, x in 0.5..2.0f64) {
        let q = exp_rotation(&phi);
        prop_assert!(q.angle_to(&UnitQuaternion::from_scaled_axis(phi)) < 1e-15);
        prop_assert!((q.norm() - 1.0).abs() < 1e-15);
        prop_assert!((atan2_near_zero(y, x) - y.atan2(x)).abs() < 1e-15);
        prop_assert!((atan2_near_zero(y, -x) - y.atan2(-x)).abs() < 1e-15);
    }

    /// `Exp` on either side of the series' threshold (half angles up to 0.4 rad, ten times it)
    /// equals the library's quaternion component by component to f64 rounding (a series used
    /// beyond its threshold is off by its first dropped term, `x⁸/40320`: 4e-11 at 0.19 rad).
    #[test]
    fn exp_matches_the_library_component_by_component(phi in vec3(0.45)) {
        let q = exp_rotation(&phi);
        let want = UnitQuaternion::from_scaled_axis(phi);
        prop_assert!((q.coords - want.coords).amax() < 1e-15, "Exp({}) = {:?}, library {:?}", phi, q, want);
    }
}
