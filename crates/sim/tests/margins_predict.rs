//! The margins of `hoverlab design` (the linear analysis on the plant as flown)
//! predict the nonlinear simulator: the 8-state DLQR at 50 Hz on the true states
//! (`feedback = "truth"`, what the analysis assumes), noise off, from a 5° tilt.
//!
//! * every loop gain scaled by a factor just below the uniform gain margin (all four
//!   inputs at once) stays `ok`, just above it does not;
//! * an input latency just below the uniform delay margin stays `ok`, just above it
//!   does not.
//!
//! Tolerance: ±10 % of the margin. Beyond the linear analysis the simulator has the
//! integer-µs PWM quantizer, dead zones, the PWM limits, the quadratic static curve and
//! rigid-body nonlinearity, and it applies a latency in whole 1 ms physics steps. At
//! ±5 % the linear prediction still shows (the oscillation decays below the margin and
//! grows above it) but above it the growth is slow and the amplitude-dependent gain
//! of the static curve turns it into a bounded beat that never reaches the 60° tilt
//! limit or the ground; at +10 % the run ends `crashed` / `lost_control` within 35 s.

mod common;

use hoverlab_design::paper::ControllerConfig;
use hoverlab_flight::control::{LqrLaw, PwmLimits};
use hoverlab_model::Vehicle;
use hoverlab_sim::analysis::analyze;
use hoverlab_sim::{Designed, OutcomeKind, RunOptions, Scenario, run};

const TOLERANCE: f64 = 0.10;

fn scenario(latency_s: f64) -> Scenario {
    common::noise_free_truth_hover(
        "margin-check",
        60.0,
        &format!(
            "[actuators]\nlatency_s = {latency_s}\n[initial]\npos_ned_m = [0.0, 0.0, -1.0]\neuler_deg = [5.0, 5.0, 5.0]"
        ),
    )
}

fn outcome(gain_scale: f64, latency_s: f64) -> hoverlab_sim::Outcome {
    let v = Vehicle::default();
    let sc = scenario(latency_s);
    let mut d = Designed::paper(&v, sc.rates.control_hz).unwrap();
    let limits = PwmLimits {
        pwm_min_us: v.motors.pwm_min_us,
        pwm_max_us: v.motors.pwm_max_us,
    };
    d.law8 = LqrLaw::new(*d.law8.gain() * gain_scale, d.pwm0_us, limits).unwrap();
    run(&sc, &v, &d, 0, RunOptions { record: false }).unwrap().outcome
}

fn margins() -> (f64, f64) {
    let a = analyze(&Vehicle::default(), &ControllerConfig::default(), 0.0, 50.0).unwrap();
    let m = &a.dlqr8.margins.all_inputs;
    (m.gain_margin_upper.unwrap(), m.delay_margin_s.unwrap())
}

#[test]
fn a_gain_just_below_the_gain_margin_stays_ok_and_just_above_does_not() {
    let (gm, _) = margins();
    let below = outcome(gm * (1.0 - TOLERANCE), 0.0);
    let above = outcome(gm * (1.0 + TOLERANCE), 0.0);
    println!("gain margin ×{gm:.3}: below {below}, above {above}");
    assert_eq!(below.outcome, OutcomeKind::Ok, "{below}");
    assert_ne!(above.outcome, OutcomeKind::Ok, "{above}");
}

#[test]
fn a_latency_just_below_the_delay_margin_stays_ok_and_just_above_does_not() {
    let (_, dm) = margins();
    let below = outcome(1.0, dm * (1.0 - TOLERANCE));
    let above = outcome(1.0, dm * (1.0 + TOLERANCE));
    println!("delay margin {:.2} ms: below {below}, above {above}", dm * 1e3);
    assert_eq!(below.outcome, OutcomeKind::Ok, "{below}");
    assert_ne!(above.outcome, OutcomeKind::Ok, "{above}");
}
