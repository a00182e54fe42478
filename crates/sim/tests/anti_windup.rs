//! Issue 13 item 4, anti-windup: the motors saturate for about 2 s during a climb
//! the vehicle cannot make at full speed (PWM range cut to 1000–1400 µs, a weak
//! battery's headroom) and the LQI without anti-windup overshoots the new height by
//! more than twice the LQI with conditional integration.
//!
//! Reference: the set-point (the overshoot is measured against it) and the
//! saturation read from the commands themselves.

mod common;

use hoverlab_model::Vehicle;
use hoverlab_sim::{Designed, OutcomeKind, RunOptions, Scenario, run};

const PWM_MAX: f64 = 1340.0;
const Z_TOP: f64 = -3.0;

fn scenario(anti_windup: &str, mixer: &str) -> Scenario {
    let z = Z_TOP;
    common::noise_free_truth_hover(
        "climb-saturated",
        25.0,
        &format!(
            "[integral]\nanti_windup = \"{anti_windup}\"\nmixer = \"{mixer}\"\n[[reference]]\nt_s = 5.0\nz_m = {z}"
        ),
    )
}

/// The run of a 2 m climb with the PWM range cut to [`PWM_MAX`].
fn climb_run(anti_windup: &str, mixer: &str) -> hoverlab_sim::RunOutput {
    let mut v = Vehicle::default();
    v.motors.pwm_max_us = PWM_MAX;
    let sc = scenario(anti_windup, mixer);
    let d = Designed::paper(&v, sc.rates.control_hz).unwrap();
    run(&sc, &v, &d, 0, RunOptions::default()).unwrap()
}

/// (overshoot above the set-point (m), seconds with a motor at the PWM limit).
fn climb(anti_windup: &str, mixer: &str) -> (f64, f64) {
    let out = climb_run(anti_windup, mixer);
    assert_eq!(out.outcome.outcome, OutcomeKind::Ok, "{:?}", out.outcome);
    let rows = &out.series.rows;
    let peak = rows.iter().map(|r| -r.pos_ned_m[2]).fold(f64::MIN, f64::max);
    let dt = rows[1].t_s - rows[0].t_s;
    let saturated = rows.iter().filter(|r| r.pwm_us.iter().any(|p| *p >= PWM_MAX)).count() as f64 * dt;
    (peak + Z_TOP, saturated)
}

/// The full loop (nonlinear plant, motor lag): a 2 m climb with 17 µs of headroom on
/// M4 saturates the motors for about 0.9 s.
#[test]
fn without_anti_windup_the_climb_overshoots_more_than_twice() {
    let (with, sat_with) = climb("conditional", "thrust-priority");
    let (without, sat_without) = climb("none", "thrust-priority");
    eprintln!(
        "climb: overshoot with anti-windup {with:.3} m (saturated {sat_with:.2} s), without {without:.3} m ({sat_without:.2} s)"
    );
    assert!(sat_with >= 0.5, "the motors must saturate: {sat_with} s");
    assert!(
        without > 2.0 * with.max(0.0) && without > 0.05,
        "{without} against {with}"
    );
}

/// The same climb with every motor clamped on its own (no mixer): the attitude
/// torques are lost with the thrust and the vehicle tips over; the thrust-priority
/// mixer keeps it (the test above).
#[test]
fn clamping_each_motor_alone_loses_the_vehicle_in_the_same_climb() {
    let out = climb_run("conditional", "clamp");
    assert_eq!(out.outcome.outcome, OutcomeKind::LostControl, "{:?}", out.outcome);
}
