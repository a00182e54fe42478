//! Scenario tests of the nonlinear plant (paper eq. 1–5, 12): trim, conservation
//! laws, the signs of eq. (5), the motor lag, and the quaternion's health.
//! Each sets a truth, runs simulated seconds and prints the value it measured.

use hoverlab_flight::Euler;
use hoverlab_model::{Plant, PlantState, Vehicle};
use nalgebra::{UnitQuaternion, Vector3};

const DT: f64 = 1e-3; // physics rate 1 kHz (docs/paper-gaps.md)

fn hover_plant() -> (Vehicle, Plant) {
    let v = Vehicle::default();
    let p = Plant::new(v.clone(), PlantState::hover(&v).at_height(1.0));
    (v, p)
}

#[test]
fn one_second_open_loop_at_pwm0_stays_in_hover() {
    // GIVEN hover, quantizer off (PWM_0 = 1254.2 µs is not an integer)
    let (v, mut p) = hover_plant();
    p.actuators.quantize = false;
    // WHEN PWM_0 is held for 1 s
    let mut worst: f64 = 0.0;
    for _ in 0..1000 {
        p.step(&v.motors.pwm0_us, DT);
        worst = worst.max(p.state.vel_body.norm());
    }
    println!("max |velocity| over 1 s at PWM_0: {worst:e} m/s");
    // THEN the velocity stays below 1e-6 m/s
    assert!(worst < 1e-6, "{worst}");
    assert!(p.state.omega_body.norm() < 1e-9, "{}", p.state.omega_body);
}

/// A time step that is not finite and positive leaves the plant as it was: its state and
/// the command in force (as documented), and `try_step` says so.
#[test]
fn a_bad_time_step_leaves_the_plant_as_it_was() {
    let (_, mut p) = hover_plant();
    let (state, cmd) = (p.state, p.omega_command_rad_s());
    for dt in [0.0, -1e-3, f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        p.step(&[1800.0; 4], dt);
        p.step_omega_command(&[2000.0, 0.0, 1000.0, 500.0], dt);
        assert_eq!(p.state, state, "dt = {dt}");
        assert_eq!(p.omega_command_rad_s(), cmd, "dt = {dt}");
        assert!(p.try_step(&[1800.0; 4], dt).is_err(), "dt = {dt}");
    }
    // and a good one takes the command
    p.step_omega_command(&[2000.0, -5.0, f64::NAN, 500.0], 1e-3);
    assert_eq!(p.omega_command_rad_s(), [2000.0, 0.0, 0.0, 500.0]);
}

#[test]
fn the_quantizer_makes_pwm0_drift() {
    // With the integer-µs quantizer PWM_0 rounds to (1254, 1250, 1266, 1323): the
    // imbalance is visible within 1 s — why the switch exists.
    let (v, mut p) = hover_plant();
    for _ in 0..1000 {
        p.step(&v.motors.pwm0_us, DT);
    }
    let drift = p.state.vel_body.norm() + p.state.omega_body.norm();
    println!("quantized PWM_0 after 1 s: |v| + |Ω| = {drift:e}");
    assert!(drift > 1e-4, "{drift}");
}

#[test]
fn torque_free_spin_conserves_angular_momentum_over_10_s() {
    // An asymmetric body (all three inertias differ), rotors stopped: gravity acts at
    // the centre of mass, so the world-frame angular momentum is constant.
    let mut v = Vehicle::default();
    v.rigid_body.inertia_kg_m2 = [0.0064, 0.0081, 0.0140]; // physical: 0.0140 ≤ 0.0064 + 0.0081
    let mut s = PlantState::hover(&v);
    s.motor_omega_rad_s = [0.0; 4];
    s.omega_body = Vector3::new(0.8, -0.5, 2.0);
    let mut p = Plant::new(v.clone(), s);
    let h0 = p.state.angular_momentum_ned(&v);
    let i = Vector3::from(v.rigid_body.inertia_kg_m2);
    let energy = |w: &Vector3<f64>| 0.5 * w.dot(&i.component_mul(w));
    let e0 = energy(&p.state.omega_body);
    let mut worst: f64 = 0.0;
    for _ in 0..10_000 {
        p.step_omega_command(&[0.0; 4], DT);
        worst = worst.max((p.state.angular_momentum_ned(&v) - h0).norm() / h0.norm());
    }
    let de = (energy(&p.state.omega_body) - e0).abs() / e0;
    println!("torque-free spin, 10 s: max relative |ΔH| = {worst:e}, relative ΔE = {de:e}");
    assert!(worst < 1e-9, "{worst}");
    assert!(de < 1e-9, "{de}");
}

#[test]
fn constant_pitch_rate_passes_theta_90_deg_without_singularity() {
    // Ixx = Iyy: a spin about body y alone is an exact solution of eq. (2); the
    // attitude is R_y(q t), through θ = 90° at t = π/(4 q) for q = 2 rad/s.
    let v = Vehicle::default();
    let mut s = PlantState::hover(&v);
    s.motor_omega_rad_s = [0.0; 4];
    s.omega_body = Vector3::new(0.0, 2.0, 0.0);
    let mut p = Plant::new(v, s);
    let mut worst: f64 = 0.0;
    for k in 1..=2000 {
        p.step_omega_command(&[0.0; 4], DT);
        let exact = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), 2.0 * k as f64 * DT);
        worst = worst.max(p.state.q_body_to_world.angle_to(&exact));
    }
    println!("pitch rotation through 90°: max attitude error {worst:e} rad");
    assert!(worst < 1e-9, "{worst}");
    assert!(p.state.omega_body.iter().all(|x| x.is_finite()));
}

#[test]
fn f2_above_f4_rolls_positive_and_f1_above_f3_pitches_positive() {
    let v = Vehicle::default();
    let w0 = v.hover_omega_rad_s();
    let (d, [ixx, iyy, _]) = (v.rigid_body.arm_m, v.rigid_body.inertia_kg_m2);
    let kt = v.propeller.thrust_coeff;
    // roll: ω2 > ω4
    let mut s = PlantState::hover(&v);
    s.motor_omega_rad_s = [w0, w0 + 20.0, w0, w0 - 20.0];
    let k = Plant::new(v.clone(), s).kinematics();
    let expect = kt * ((w0 + 20.0).powi(2) - (w0 - 20.0).powi(2)) * d / ixx; // (F2 − F4) d / Ixx
    println!("roll acceleration {} rad/s² (closed form {expect})", k.omega_dot_body.x);
    assert!(k.omega_dot_body.x > 0.0 && (k.omega_dot_body.x - expect).abs() < 1e-9 * expect);
    assert!(k.omega_dot_body.y.abs() < 1e-12);
    // pitch: ω1 > ω3
    s.motor_omega_rad_s = [w0 + 20.0, w0, w0 - 20.0, w0];
    let k = Plant::new(v.clone(), s).kinematics();
    let expect = kt * ((w0 + 20.0).powi(2) - (w0 - 20.0).powi(2)) * d / iyy;
    assert!(k.omega_dot_body.y > 0.0 && (k.omega_dot_body.y - expect).abs() < 1e-9 * expect);
    assert!(k.omega_dot_body.x.abs() < 1e-12);
    // and through the full chain: PWM2 up, PWM4 down rolls the vehicle right-wing-down (φ > 0)
    let mut p = Plant::new(v.clone(), PlantState::hover(&v));
    p.actuators.quantize = false;
    let mut pwm = v.motors.pwm0_us;
    pwm[1] += 10.0;
    pwm[3] -= 10.0;
    for _ in 0..200 {
        p.step(&pwm, DT);
    }
    assert!(p.state.euler().roll > 0.0, "{:?}", p.state.euler());
}

#[test]
fn pwm_below_dead_zone_spins_the_motors_down_to_zero() {
    let (v, mut p) = hover_plant();
    let below = v.motors.dead_zone_us.map(|d| d - 5.0);
    let mut prev = p.state.motor_omega_rad_s;
    for _ in 0..5000 {
        p.step(&below, DT);
        for (i, (&w, &w_prev)) in p.state.motor_omega_rad_s.iter().zip(&prev).enumerate() {
            assert!(w >= 0.0 && w <= w_prev, "motor {} not spinning down: {w}", i + 1);
        }
        prev = p.state.motor_omega_rad_s;
    }
    println!("after 5 s below PWM_d: ω = {:?} rad/s", p.state.motor_omega_rad_s);
    assert_eq!(p.omega_command_rad_s(), [0.0; 4]);
    assert!(p.state.motor_omega_rad_s.iter().all(|w| *w < 1e-6));
}

#[test]
fn a_pwm_step_reaches_63_percent_after_tau() {
    let (v, mut p) = hover_plant();
    let (lo, hi) = ([1300.0; 4], [1450.0; 4]);
    let w_lo = p.actuators.omega_command_rad_s(&lo);
    let w_hi = p.actuators.omega_command_rad_s(&hi);
    p.state.motor_omega_rad_s = w_lo;
    let n = (v.motors.tau_s / DT).round() as usize; // τ = 0.162 s = 162 steps
    for _ in 0..n {
        p.step(&hi, DT);
    }
    for i in 0..4 {
        let frac = (p.state.motor_omega_rad_s[i] - w_lo[i]) / (w_hi[i] - w_lo[i]);
        println!(
            "motor {}: {:.6} of the step after τ (1 − e⁻¹ = {:.6})",
            i + 1,
            frac,
            1.0 - (-1f64).exp()
        );
        assert!((frac - (1.0 - (-1f64).exp())).abs() < 1e-6, "motor {}: {frac}", i + 1);
    }
}

#[test]
fn quaternion_norm_stays_one_over_a_million_steps() {
    let v = Vehicle::default();
    let mut s = PlantState::hover(&v);
    s.omega_body = Vector3::new(1.3, -0.7, 2.1);
    s.motor_omega_rad_s = [0.0; 4];
    let mut p = Plant::new(v, s);
    let mut worst: f64 = 0.0;
    for _ in 0..1_000_000 {
        p.step_omega_command(&[0.0; 4], DT);
        worst = worst.max((p.state.q_body_to_world.quaternion().norm() - 1.0).abs());
    }
    println!("1e6 steps: max | |q| − 1 | = {worst:e}");
    assert!(worst < 1e-12, "{worst}");
}

#[test]
fn yaw_follows_eq5_sign() {
    // F1 + F3 > F2 + F4 yaws positive (eq. 5), and a level vehicle's ψ increases.
    let (v, mut p) = hover_plant();
    p.actuators.quantize = false;
    let mut pwm = v.motors.pwm0_us;
    pwm[0] += 5.0;
    pwm[2] += 5.0;
    pwm[1] -= 5.0;
    pwm[3] -= 5.0;
    for _ in 0..300 {
        p.step(&pwm, DT);
    }
    let e: Euler<f64> = p.state.euler();
    assert!(e.yaw > 0.0 && p.state.omega_body.z > 0.0, "{e:?}");
}
