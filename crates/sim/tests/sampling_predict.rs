//! The sampled-data analysis on the plant as flown (motor lag, zero-order hold)
//! against the nonlinear simulator, both sides: the paper's 12-state LQR is stable
//! sampled at 1 kHz and 250 Hz and unstable at 100 and 50 Hz; flown on its true
//! states after a 1 m X step it settles at the first two rates, keeps a large
//! oscillation at 100 Hz (a limit cycle: the PWM saturation bounds it) and loses
//! the vehicle at 50 Hz, with the time.

use hoverlab_design::paper::ControllerConfig;
use hoverlab_model::Vehicle;
use hoverlab_sim::analysis::analyze;
use hoverlab_sim::{OutcomeKind, RunOutput};

mod common;

fn x_step(control_hz: f64) -> RunOutput {
    common::x_step(&ControllerConfig::default(), control_hz, 20.0)
}

/// Largest |q| (deg/s) over the last 5 s; infinite if the run ended early.
fn tail_pitch_rate_deg_s(r: &RunOutput) -> f64 {
    if !r.outcome.is_ok() {
        return f64::INFINITY;
    }
    let n = r.series.rows.len();
    r.series.rows[n - 500..]
        .iter()
        .map(|row| row.omega_body_deg_s[1].abs())
        .fold(0.0, f64::max)
}

#[test]
fn the_analysis_and_the_simulator_agree_on_which_rates_fly_the_12_state_lqr() {
    let a = analyze(&Vehicle::default(), &ControllerConfig::default(), 0.0, 50.0).unwrap();
    for hz in [1000.0, 250.0, 100.0, 50.0] {
        let at = a.lqr12.sampled.iter().find(|s| s.rate_hz == hz).unwrap();
        let r = x_step(hz);
        let q = tail_pitch_rate_deg_s(&r);
        // settled: |q| below 5 °/s in the last 5 s (1 kHz: 0.12 °/s; the 100 Hz limit cycle: ≈ 280 °/s)
        let settles = q < 5.0;
        println!(
            "{hz} Hz: spectral radius {:.4}, simulator {} (tail |q| {q:.2} °/s)",
            at.closed_loop.stability_measure, r.outcome
        );
        assert_eq!(
            at.closed_loop.stable, settles,
            "{hz} Hz: analysis says stable = {}, the simulator's tail |q| is {q:.2} °/s ({})",
            at.closed_loop.stable, r.outcome
        );
    }
    // the expected sides, so that agreement cannot come from both being wrong together
    let stable = |hz: f64| {
        a.lqr12
            .sampled
            .iter()
            .find(|s| s.rate_hz == hz)
            .unwrap()
            .closed_loop
            .stable
    };
    assert!(stable(1000.0) && stable(250.0) && !stable(100.0) && !stable(50.0));
}

#[test]
fn a_50_hz_run_of_the_paper_12_state_lqr_loses_the_vehicle_and_says_when() {
    let r = x_step(50.0);
    assert!(
        matches!(r.outcome.outcome, OutcomeKind::Crashed | OutcomeKind::LostControl),
        "{}",
        r.outcome
    );
    assert!(r.outcome.t_s > 1.0 && r.outcome.t_s < 20.0, "{}", r.outcome);
    assert!(!r.outcome.reason.is_empty());
    // the run stops there: no sample after the outcome
    assert!(r.t.last().copied().unwrap_or(0.0) <= r.outcome.t_s + 1e-9);
}
