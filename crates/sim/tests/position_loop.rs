//! Issue 13 item 5: the position loop on Table VII's hover (`experiments::table7`:
//! 8-state inner loop, EKF feedback, the paper's noise) with the LQI of `[integral]`,
//! the noisy, delayed position sensor of `[position]` (50 Hz, 1 cm, 20 ms) fused with
//! the accelerometer, for 60 s; waypoints from `[[reference]]`.
//!
//! References: the set-points; the paper's loop without position control (it drifts).

use hoverlab_flight::estimators::FilterKind;
use hoverlab_model::Vehicle;
use hoverlab_sim::experiments::table7;
use hoverlab_sim::position::filter::{PositionFilter, PositionFilterParams};
use hoverlab_sim::scenario::{IntegralConfig, PositionConfig, PositionKind, Setpoint};
use hoverlab_sim::{Designed, OutcomeKind, RunOptions, RunOutput, Scenario, run};

fn hover60(feedback: FilterKind, kind: Option<PositionKind>) -> Scenario {
    let mut sc = table7(feedback);
    sc.duration_s = 60.0;
    sc.integral = Some(IntegralConfig::default());
    sc.position = kind.map(|kind| PositionConfig {
        kind,
        ..Default::default()
    });
    sc
}

fn fly(sc: &Scenario, trial: u64) -> RunOutput {
    let v = Vehicle::default();
    let d = Designed::paper(&v, sc.rates.control_hz).unwrap();
    let out = run(sc, &v, &d, trial, RunOptions::default()).unwrap();
    assert_eq!(out.outcome.outcome, OutcomeKind::Ok, "{}: {:?}", sc.name, out.outcome);
    out
}

/// Horizontal RMS error (m) against the reference of each recorded row, from `from_s`.
fn horizontal_rms(out: &RunOutput, from_s: f64) -> f64 {
    let rows: Vec<_> = out.series.rows.iter().filter(|r| r.t_s >= from_s).collect();
    let ms = rows
        .iter()
        .map(|r| (r.pos_ned_m[0] - r.ref_pos_ned_m[0]).powi(2) + (r.pos_ned_m[1] - r.ref_pos_ned_m[1]).powi(2))
        .sum::<f64>()
        / rows.len() as f64;
    ms.sqrt()
}

#[test]
fn cascaded_hover_holds_within_5_cm_rms_over_60_s() {
    let drift = horizontal_rms(&fly(&hover60(FilterKind::Ekf, None), 0), 0.0);
    eprintln!("no position loop: horizontal RMS {drift:.2} m");
    assert!(drift > 0.5);
    for trial in 0..3 {
        let rms = horizontal_rms(
            &fly(&hover60(FilterKind::Ekf, Some(PositionKind::Cascaded)), trial),
            0.0,
        );
        eprintln!(
            "cascaded, EKF feedback, trial {trial}: horizontal RMS {:.1} mm",
            rms * 1e3
        );
        assert!(rms < 0.05, "trial {trial}: {rms} m");
    }
}

/// The 12-state LQI on the estimated state (MEKF attitude; with the EKF's attitude
/// its high attitude gains lose the vehicle, README).
#[test]
fn lqi12_hover_holds_within_5_cm_rms_with_mekf_feedback() {
    let rms = horizontal_rms(&fly(&hover60(FilterKind::Mekf, Some(PositionKind::Lqi12)), 0), 0.0);
    eprintln!("lqi12, MEKF feedback: horizontal RMS {:.1} mm", rms * 1e3);
    assert!(rms < 0.05, "{rms} m");
}

#[test]
fn cascaded_loop_flies_the_waypoints_of_the_reference_list() {
    let mut sc = hover60(FilterKind::Ekf, Some(PositionKind::Cascaded));
    sc.duration_s = 45.0;
    let wp = |t_s: f64, x: f64, y: f64| Setpoint {
        t_s,
        x_m: Some(x),
        y_m: Some(y),
        ..Default::default()
    };
    sc.reference
        .extend([wp(5.0, 1.0, 0.0), wp(20.0, 1.0, -1.0), wp(35.0, 0.0, 0.0)]);
    let out = fly(&sc, 0);
    for end in [20.0, 35.0, 45.0] {
        let r = out.series.rows.iter().rev().find(|r| r.t_s < end - 0.01).unwrap();
        let e = ((r.pos_ned_m[0] - r.ref_pos_ned_m[0]).powi(2) + (r.pos_ned_m[1] - r.ref_pos_ned_m[1]).powi(2)).sqrt();
        eprintln!(
            "waypoint {:?} reached to {:.1} mm at {end} s",
            &r.ref_pos_ned_m[..2],
            e * 1e3
        );
        assert!(e < 0.1, "at {end} s: {e} m");
    }
}

/// A reading 0.1 s old on a target at 1 m/s: fused against the filter's own past
/// position the estimate has no lag; fused as if it were new, it lags by ≈ 10 cm.
#[test]
fn delayed_readings_are_fused_without_lag() {
    let run = |declared_delay: usize| {
        let mut f = PositionFilter::new(&PositionFilterParams::default(), 0.01, [0.0, 0.0], 0.01, 0.01);
        let dt = 0.01;
        for k in 1..=3000 {
            f.predict([0.0, 0.0], dt);
            let t = k as f64 * dt;
            if k % 2 == 0 && t > 0.1 {
                f.update([t - 0.1, 0.0], declared_delay);
            }
        }
        f.position_m()[0] - 30.0
    };
    let (with, without) = (run(10), run(0));
    eprintln!("lag with the delay {with:.4} m, without {without:.4} m");
    assert!(with.abs() < 0.005 && without < -0.05);
}
