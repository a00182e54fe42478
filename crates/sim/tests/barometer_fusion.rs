//! Issue 13 item 6: the vertical-speed estimate of Table VII's hover
//! (`experiments::table7`, EKF feedback), true − estimated, with the paper's
//! high-pass filter of the range finder (section IV-B) and with the barometer +
//! range finder + accelerometer Kalman filter of `[barometer]` feeding dlqr8.
//!
//! Reference: the true vertical speed of the plant in the same runs.

use hoverlab_flight::estimators::FilterKind;
use hoverlab_model::Vehicle;
use hoverlab_sim::experiments::table7;
use hoverlab_sim::scenario::BarometerConfig;
use hoverlab_sim::{Designed, OutcomeKind, RunOptions, Scenario, run};

const TRIALS: u64 = 5;
/// The first second (the filters' start) is left out.
const SKIP_S: f64 = 1.0;

fn std(x: &[f64]) -> f64 {
    let m = x.iter().sum::<f64>() / x.len() as f64;
    (x.iter().map(|v| (v - m).powi(2)).sum::<f64>() / x.len() as f64).sqrt()
}

/// Mean over trials of (std of true − controller's vertical speed, std of the true
/// speed, std of true − filter's speed or NaN).
fn speed_errors(sc: &Scenario) -> (f64, f64, f64) {
    let v = Vehicle::default();
    let d = Designed::paper(&v, sc.rates.control_hz).unwrap();
    let (mut ctrl, mut truth, mut filt) = (0.0, 0.0, 0.0);
    for trial in 0..TRIALS {
        let out = run(sc, &v, &d, trial, RunOptions { record: false }).unwrap();
        assert_eq!(out.outcome.outcome, OutcomeKind::Ok, "{:?}", out.outcome);
        let tr = &out.vertical;
        let idx: Vec<usize> = (0..out.t.len()).filter(|&i| out.t[i] >= SKIP_S).collect();
        let err = |est: &[f64]| std(&idx.iter().map(|&i| tr.true_z_dot_m_s[i] - est[i]).collect::<Vec<_>>());
        ctrl += err(&tr.controller_w_m_s) / TRIALS as f64;
        truth += std(&idx.iter().map(|&i| tr.true_z_dot_m_s[i]).collect::<Vec<_>>()) / TRIALS as f64;
        filt += if tr.filter_z_dot_m_s.is_empty() {
            f64::NAN
        } else {
            err(&tr.filter_z_dot_m_s) / TRIALS as f64
        };
    }
    (ctrl, truth, filt)
}

#[test]
fn the_barometer_fusion_brings_the_vertical_speed_error_below_a_tenth_of_a_metre_per_second() {
    let (hp, hp_true, _) = speed_errors(&table7(FilterKind::Ekf));
    eprintln!("table7, high-pass filter: error std {hp:.3} m/s (true speed std {hp_true:.3})");
    assert!(hp > 0.3, "the paper's estimate: {hp}");

    let mut sc = table7(FilterKind::Ekf);
    sc.barometer = Some(BarometerConfig {
        feed_controller: true,
        ..Default::default()
    });
    let (kf_ctrl, kf_true, kf) = speed_errors(&sc);
    eprintln!("table7, vertical filter feeding dlqr8: error std {kf:.3} m/s (true speed std {kf_true:.3})");
    assert!((kf - kf_ctrl).abs() < 1e-12, "the controller takes the filter's speed");
    assert!(kf <= 0.1, "{kf}");

    let mut alongside = sc.clone();
    alongside.barometer.as_mut().unwrap().feed_controller = false;
    let (_, _, kf_along) = speed_errors(&alongside);
    eprintln!("table7, vertical filter alongside the paper's loop: error std {kf_along:.3} m/s");
    assert!(kf_along <= 0.1, "{kf_along}");
}
