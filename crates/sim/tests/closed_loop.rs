//! Closed-loop scenario tests (issue: lqr12 tracks a step, dlqr8 holds hover,
//! results independent of the thread count).

use hoverlab_design::paper::ControllerConfig;
use hoverlab_model::Vehicle;
use hoverlab_sim::{Designed, RunOptions, run};

mod common;

#[test]
fn lqr12_tracks_a_1_m_x_step_within_5_percent() {
    // GIVEN the 12-state LQR on ideal states, hovering at 1 m, run as the
    // continuous controller it is designed as (at the physics rate; at 50 Hz the
    // zero-order hold destabilizes its fastest closed-loop poles, −182 rad/s)
    let sc = common::x_step_scenario(1000.0, 20.0);
    let v = Vehicle::default();
    let d = Designed::paper(&v, sc.rates.control_hz).unwrap();
    // WHEN X steps by 1 m
    let out = run(&sc, &v, &d, 0, RunOptions { record: false }).unwrap();
    // THEN the last 5 s stay within 5 % of the step
    let n = out.t.len();
    let tail = &out.truth_pos[0][n - 500..];
    let worst = tail.iter().map(|x| (x - 1.0).abs()).fold(0.0, f64::max);
    assert!(!out.diverged);
    assert!(worst < 0.05, "steady-state X error {worst} m (> 5 % of the 1 m step)");
}

#[test]
fn dlqr8_with_ekf_feedback_holds_hover_for_60_s() {
    // GIVEN the 8-state DLQR at 50 Hz fed by the EKF (eq. 26 tuning), the real
    // range finder and the vertical-speed filter, hovering at 1 m with noise
    let mut sc = hoverlab_sim::experiments::table7(hoverlab_flight::estimators::FilterKind::Ekf);
    sc.duration_s = 60.0;
    let v = Vehicle::default();
    let d = Designed::paper(&v, sc.rates.control_hz).unwrap();
    // WHEN it flies for 60 s
    let out = run(&sc, &v, &d, 3, RunOptions { record: false }).unwrap();
    // THEN it never leaves hover: height within 0.2 m of 1 m and tilt within 10° throughout
    assert!(!out.diverged);
    assert_eq!(out.t.len(), 6000);
    let worst_h = out.truth_pos[2].iter().map(|z| (z + 1.0).abs()).fold(0.0, f64::max);
    let worst_tilt = out.truth_euler[0]
        .iter()
        .chain(&out.truth_euler[1])
        .map(|a| a.abs().to_degrees())
        .fold(0.0, f64::max);
    assert!(worst_h < 0.2, "height left 1 m by {worst_h} m");
    assert!(worst_tilt < 10.0, "tilt reached {worst_tilt}°");
}

#[test]
fn the_same_seed_gives_the_same_run_and_another_trial_differs() {
    let sc = hoverlab_sim::experiments::table7(hoverlab_flight::estimators::FilterKind::Ekf);
    let v = Vehicle::default();
    let d = Designed::paper(&v, sc.rates.control_hz).unwrap();
    let a = run(&sc, &v, &d, 0, RunOptions::default()).unwrap();
    let b = run(&sc, &v, &d, 0, RunOptions::default()).unwrap();
    let c = run(&sc, &v, &d, 1, RunOptions::default()).unwrap();
    assert_eq!(a.series.to_csv(), b.series.to_csv());
    assert_ne!(a.series.to_csv(), c.series.to_csv());
}

/// A physics step longer than the motor time constant is refused before anything runs (RK4 on
/// the lag `ω̇ = (ω_ss − ω)/τ` is unstable beyond 2.785 τ and inaccurate well before), with the
/// rule and the rate to use; a step equal to τ is allowed (the rule is `1/physics_hz ≤ τ`).
#[test]
fn a_physics_step_longer_than_the_motor_lag_is_refused_by_rule() {
    use hoverlab_sim::closed_loop::{RunError, check_step_resolves_motors};
    let mut v = Vehicle::default();
    for tau in [0.001, 0.02] {
        v.motors.tau_s = tau;
        assert!(check_step_resolves_motors(1000.0, &v).is_ok(), "τ = {tau} s at 1 kHz");
    }
    v.motors.tau_s = 0.0004;
    let e = check_step_resolves_motors(1000.0, &v).unwrap_err();
    assert!(matches!(e, RunError::Unresolved(_)), "{e}");
    let text = e.to_string();
    for part in [
        "motors.tau_s = 0.0004 s",
        "1 / rates.physics_hz = 0.001 s",
        "at least 2500 Hz",
    ] {
        assert!(text.contains(part), "{text} lacks '{part}'");
    }
    // and `run` applies it
    let sc = common::x_step_scenario(1000.0, 1.0);
    let d = Designed::paper(&Vehicle::default(), sc.rates.control_hz).unwrap();
    let e = run(&sc, &v, &d, 0, RunOptions { record: false }).unwrap_err();
    assert!(matches!(e, RunError::Unresolved(_)), "{e}");
}

/// The recorded time axis is the sensor instants after each physics step: the k-th record
/// (from 0) at `(k + 1) / sensor_hz`, the physics steps being `1 / physics_hz`.
#[test]
fn records_are_stamped_at_the_sensor_instants() {
    let sc = common::x_step_scenario(1000.0, 2.0);
    let out = common::x_step(&ControllerConfig::default(), 1000.0, 2.0);
    let expected_n = (sc.duration_s * sc.rates.sensor_hz).round() as usize;
    assert_eq!(out.t.len(), expected_n);
    for (k, t) in out.t.iter().enumerate() {
        let want = (k + 1) as f64 / sc.rates.sensor_hz;
        assert!((t - want).abs() < 1e-9, "record {k} at {t} s, expected {want} s");
    }
}
