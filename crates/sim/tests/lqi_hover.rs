//! Issue 13 item 4: Table VII's hover (8-state DLQR + EKF, `experiments::table7`) with
//! the LQI of `[integral]`: the steady height offset and the yaw offset gone.
//!
//! References: the set-point itself (1 m, ψ = 0) and the DLQR's own offsets in the
//! same runs (a test that cannot tell them apart fails).

use hoverlab_flight::estimators::FilterKind;
use hoverlab_model::Vehicle;
use hoverlab_sim::experiments::table7;
use hoverlab_sim::scenario::IntegralConfig;
use hoverlab_sim::{Designed, OutcomeKind, RunOptions, Scenario, run};

const TRIALS: u64 = 5;
/// The integrators converge in a few seconds; the figures are over the last 20 s.
const SKIP_S: f64 = 10.0;

struct Figures {
    /// mean true height error (m)
    height_mean: f64,
    /// mean true yaw (deg)
    yaw_mean: f64,
    /// mean yaw the controller sees (deg): the feedback estimator's, or the truth
    yaw_seen_mean: f64,
}

/// Means over `TRIALS` trials of the per-trial means after `SKIP_S`.
fn figures(sc: &Scenario, v: &Vehicle) -> Figures {
    let d = Designed::paper(v, sc.rates.control_hz).unwrap();
    let mut f = Figures {
        height_mean: 0.0,
        yaw_mean: 0.0,
        yaw_seen_mean: 0.0,
    };
    for trial in 0..TRIALS {
        let out = run(sc, v, &d, trial, RunOptions { record: false }).unwrap();
        assert_eq!(out.outcome.outcome, OutcomeKind::Ok, "{:?}", out.outcome);
        let idx: Vec<usize> = (0..out.t.len()).filter(|&i| out.t[i] >= SKIP_S).collect();
        let mean = |g: &dyn Fn(usize) -> f64| idx.iter().map(|&i| g(i)).sum::<f64>() / idx.len() as f64;
        let yaw = mean(&|i| out.truth_euler[2][i].to_degrees());
        f.height_mean += mean(&|i| -out.truth_pos[2][i] - 1.0) / TRIALS as f64;
        f.yaw_mean += yaw / TRIALS as f64;
        f.yaw_seen_mean += match out.filters.first() {
            Some(tr) => mean(&|i| tr.estimate[2][i].to_degrees()),
            None => yaw,
        } / TRIALS as f64;
    }
    f
}

fn with_lqi(mut sc: Scenario) -> Scenario {
    sc.integral = Some(IntegralConfig::default());
    sc
}

#[test]
fn table7_hover_with_lqi_has_no_height_offset() {
    let v = Vehicle::default();
    let base = figures(&table7(FilterKind::Ekf), &v);
    let lqi = figures(&with_lqi(table7(FilterKind::Ekf)), &v);
    eprintln!(
        "table7 ekf: height mean dlqr8 {:.2} mm, lqi {:.2} mm",
        base.height_mean * 1e3,
        lqi.height_mean * 1e3
    );
    assert!(
        base.height_mean.abs() > 5e-3,
        "the DLQR's offset: {} m",
        base.height_mean
    );
    assert!(lqi.height_mean.abs() < 2e-3, "LQI: {} m", lqi.height_mean);
}

/// The yaw the controller holds: the DLQR keeps an offset (the motors' yaw torques do
/// not cancel at the quantized PWM₀), the LQI none, with the true states and with the EKF.
/// The true yaw of the EKF loop keeps the compass's hard-iron bias of the prototype
/// (`compass.hard_iron_bias = [0.02, −0.01, 0]`, assumed: atan(0.01) = 0.57° of heading),
/// which no integrator on the estimate can see; with a calibrated compass it goes too.
#[test]
fn table7_hover_with_lqi_has_no_yaw_offset() {
    let v = Vehicle::default();
    let mut truth = table7(FilterKind::Ekf);
    truth.controller.feedback = "truth".into();
    let base = figures(&truth, &v);
    let lqi = figures(&with_lqi(truth), &v);
    eprintln!(
        "truth feedback: yaw mean dlqr8 {:.3} deg, lqi {:.3} deg",
        base.yaw_mean, lqi.yaw_mean
    );
    assert!(base.yaw_mean.abs() > 0.05 && lqi.yaw_mean.abs() < 0.01);

    let ekf = figures(&with_lqi(table7(FilterKind::Ekf)), &v);
    let ekf0 = figures(&table7(FilterKind::Ekf), &v);
    eprintln!(
        "ekf feedback: estimated yaw mean dlqr8 {:.3} deg, lqi {:.3} deg; true yaw lqi {:.3} deg",
        ekf0.yaw_seen_mean, ekf.yaw_seen_mean, ekf.yaw_mean
    );
    assert!(ekf.yaw_seen_mean.abs() < 0.02);
    let bias = (0.01f64).atan().to_degrees();
    assert!(
        (ekf.yaw_mean + bias).abs() < 0.1,
        "true yaw {} against −{bias}",
        ekf.yaw_mean
    );

    let mut calibrated = v.clone();
    calibrated.compass.hard_iron_bias = [0.0; 3];
    let cal = figures(&with_lqi(table7(FilterKind::Ekf)), &calibrated);
    let cal0 = figures(&table7(FilterKind::Ekf), &calibrated);
    eprintln!(
        "calibrated compass, ekf feedback: true yaw mean dlqr8 {:.3} deg, lqi {:.3} deg",
        cal0.yaw_mean, cal.yaw_mean
    );
    assert!(cal.yaw_mean.abs() < 0.05, "{}", cal.yaw_mean);
}
