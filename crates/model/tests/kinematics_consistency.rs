//! Property tests: the quaternion kinematics the plant integrates agree with the
//! paper's Euler kinematics eq. (4), (6) wherever the latter is defined, and the
//! plant's body accelerations satisfy eq. (2)–(3) for random states.

use hoverlab_flight::Euler;
use hoverlab_flight::attitude::{euler_kinematics, wrap_pi};
use hoverlab_model::dynamics::derivative_x12;
use hoverlab_model::state::x12;
use hoverlab_model::{Plant, PlantState, Vehicle};
use nalgebra::{SVector, Vector3};
use proptest::prelude::*;
use proptest::test_runner::RngSeed;

proptest! {
    // a fixed seed: the same cases on every run (the project's streams are all seeded)
    #![proptest_config(ProptestConfig {
        cases: 64,
        rng_seed: RngSeed::Fixed(20240607),
        ..ProptestConfig::default()
    })]

    /// d/dt of the Euler angles of the integrated quaternion = T(Φ) Ω (eq. 4), by a
    /// central difference over ±1e-5 s (|θ| ≤ 80°, away from the singularity of eq. 6).
    #[test]
    fn quaternion_attitude_rate_equals_eq4(
        roll in -3.0f64..3.0, pitch in -1.4f64..1.4, yaw in -3.0f64..3.0,
        p in -3.0f64..3.0, q in -3.0f64..3.0, r in -3.0f64..3.0,
    ) {
        let v = Vehicle::default();
        let e = Euler { roll, pitch, yaw };
        let mut s = PlantState::hover(&v).with_euler(&e);
        s.omega_body = Vector3::new(p, q, r);
        s.motor_omega_rad_s = [0.0; 4];
        let h = 1e-5;
        let mut fwd = Plant::new(v.clone(), s);
        fwd.step_omega_command(&[0.0; 4], h);
        // backwards in time: start from the state with Ω and integrate the negated rates
        let mut bwd_state = s;
        bwd_state.omega_body = -s.omega_body;
        let mut bwd = Plant::new(v.clone(), bwd_state);
        bwd.step_omega_command(&[0.0; 4], h);
        let (ef, eb) = (fwd.state.euler(), bwd.state.euler());
        let rate = Vector3::new(
            wrap_pi(ef.roll - eb.roll),
            ef.pitch - eb.pitch,
            wrap_pi(ef.yaw - eb.yaw),
        ) / (2.0 * h);
        let (t, _) = euler_kinematics(roll, pitch);
        let expect = t * s.omega_body;
        prop_assert!((rate - expect).norm() < 1e-5 * (1.0 + expect.norm()), "{} vs {}", rate, expect);
    }

    /// The quaternion plant and the Euler 12-state model give the same V̇ and Ω̇ (eq. 2–3).
    #[test]
    fn plant_and_euler_model_agree_on_accelerations(
        roll in -1.0f64..1.0, pitch in -1.0f64..1.0, yaw in -3.0f64..3.0,
        u in -2.0f64..2.0, vv in -2.0f64..2.0, w in -2.0f64..2.0,
        p in -2.0f64..2.0, q in -2.0f64..2.0, r in -2.0f64..2.0,
        w1 in 0.0f64..900.0, w2 in 0.0f64..900.0, w3 in 0.0f64..900.0, w4 in 0.0f64..900.0,
    ) {
        let v = Vehicle::default();
        let mut s = PlantState::hover(&v).with_euler(&Euler { roll, pitch, yaw });
        s.vel_body = Vector3::new(u, vv, w);
        s.omega_body = Vector3::new(p, q, r);
        s.motor_omega_rad_s = [w1, w2, w3, w4];
        let acc = Plant::new(v.clone(), s).body_accelerations();
        let mut x = SVector::<f64, 12>::zeros();
        x[x12::U] = u; x[x12::V] = vv; x[x12::W] = w;
        x[x12::P] = p; x[x12::Q] = q; x[x12::R] = r;
        x[x12::PHI] = roll; x[x12::THETA] = pitch; x[x12::PSI] = yaw;
        let dx = derivative_x12(&v, &x, &[w1, w2, w3, w4]);
        let vel_dot = Vector3::new(dx[x12::U], dx[x12::V], dx[x12::W]);
        let omega_dot = Vector3::new(dx[x12::P], dx[x12::Q], dx[x12::R]);
        prop_assert!((vel_dot - acc.vel_dot_body).norm() < 1e-10);
        prop_assert!((omega_dot - acc.omega_dot_body).norm() < 1e-9);
        // eq. (1): Ṗ = Sᵀ V
        let pos_dot = Vector3::new(dx[x12::X], dx[x12::Y], dx[x12::Z]);
        prop_assert!((pos_dot - s.q_body_to_world * s.vel_body).norm() < 1e-12);
    }
}

/// With drag and wind, the accelerations the sensors are given (`body_accelerations`, eq. 2
/// with the drag of `params::Drag`) are the ones the integrator flies: `V̇` against a forward
/// difference of the integrated body velocity over 1 µs (the motors held at their speeds).
#[test]
fn the_sensors_accelerations_include_the_drag_the_integrator_flies() {
    let mut v = Vehicle::default();
    v.drag.linear_n_s_m = [0.4, 0.3, 0.15];
    let mut s = PlantState::hover(&v).with_euler(&Euler {
        roll: 0.3,
        pitch: -0.2,
        yaw: 1.1,
    });
    s.vel_body = Vector3::new(4.0, -2.5, 1.0);
    s.omega_body = Vector3::new(0.2, -0.1, 0.3);
    let wind = Vector3::new(-3.0, 2.0, 0.5);
    let mut p = Plant::new(v.clone(), s);
    p.wind_ned_m_s = wind;
    let acc = p.body_accelerations();
    let drag = p.drag_force_body();
    let h = 1e-6;
    let mut stepped = p.clone();
    stepped.step_omega_command(&s.motor_omega_rad_s, h);
    let fd = (stepped.state.vel_body - s.vel_body) / h;
    println!(
        "V̇ {acc:?}\nforward difference {fd}\ndrag {drag}",
        acc = acc.vel_dot_body
    );
    assert!(drag.norm() > 1.0, "{drag}");
    assert!(
        (fd - acc.vel_dot_body).norm() < 1e-4,
        "{fd} against {}",
        acc.vel_dot_body
    );
}
