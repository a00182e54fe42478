//! The loops the paper's tables do not fly: the physical accelerometer (the default of a
//! user's scenario, a drag-free quadrotor's specific force `≈ (0, 0, −T/m)` at any tilt, not
//! the quasi-static gravity of the EKF's own model) with EKF and MEKF feedback;
//! `range_finder = "vehicle"`; [`Designed::with_config`] with weights and a sample time of
//! its own.

use hoverlab_design::paper::ControllerConfig;
use hoverlab_design::{dlqr, lqr, zoh};
use hoverlab_flight::estimators::FilterKind;
use hoverlab_model::Vehicle;
use hoverlab_model::params::RangeFinderMode;
use hoverlab_sim::scenario::RangeFinderChoice;
use hoverlab_sim::{Designed, RunOptions, RunOutput, Scenario, run};
use nalgebra::DMatrix;

fn hover(feedback: &str, euler: [f64; 3]) -> Scenario {
    Scenario::from_toml(&format!(
        r#"
name = "hover-{feedback}"
duration_s = 20.0
calibration_s = 2.0
accelerometer = "physical"
[noise]
enabled = true
bandwidth_hz = 1.0
[controller]
kind = "dlqr8"
feedback = "{feedback}"
range_finder = "ideal"
[initial]
pos_ned_m = [0.0, 0.0, -1.0]
euler_deg = {euler:?}
[[reference]]
t_s = 0.0
z_m = -1.0
"#
    ))
    .unwrap()
}

fn fly(sc: &Scenario, v: &Vehicle) -> RunOutput {
    let d = Designed::paper(v, sc.rates.control_hz).unwrap();
    run(sc, v, &d, 0, RunOptions { record: false }).unwrap()
}

/// RMS of `x` over the samples from `t0`.
fn rms_from(t: &[f64], x: &[f64], t0: f64) -> f64 {
    let v: Vec<f64> = t.iter().zip(x).filter(|(t, _)| **t >= t0).map(|(_, x)| x * x).collect();
    (v.iter().sum::<f64>() / v.len() as f64).sqrt()
}

fn error_rms_deg(r: &RunOutput, kind: FilterKind, t0: f64) -> [f64; 3] {
    let f = r.filter(kind).unwrap();
    // the filter's error series is per sensor sample; its first `n` times are the run's
    let n = f.error[0].len();
    let t = &r.t[r.t.len() - n..];
    [0, 1, 2].map(|k| rms_from(t, &f.error[k], t0).to_degrees())
}

/// `(feedback, its name, start attitude (deg), height RMS (m), true tilt RMS (deg), error RMS (deg))`.
type Measured = (FilterKind, &'static str, [f64; 3], f64, f64, [f64; 3]);

/// Bounds at about 1.3× the figures measured on this code (seed 1, trial 0, from 5 s on):
/// `(feedback, start attitude, height RMS m, true tilt RMS deg, estimator error RMS deg φ θ ψ)`.
/// The EKF holds the hover about as in Table VII (its error 2.0° against 1.7° with the
/// quasi-static accelerometer). The MEKF does not: from a level start the true tilt wanders to
/// 11.6° RMS (error 9.1° / 7.2°) — its world-frame low-pass takes the thrust-aligned specific force
/// of a tilted, accelerating vehicle for gravity. The bound records that figure (reported in
/// docs/testing.md as a finding), so a change that makes it worse fails.
const PHYSICAL: [Measured; 4] = [
    (
        FilterKind::Ekf,
        "ekf",
        [0.0, 0.0, 10.0],
        0.0148,
        1.68,
        [2.05, 2.06, 0.65],
    ),
    (
        FilterKind::Ekf,
        "ekf",
        [3.0, -3.0, 10.0],
        0.0171,
        5.32,
        [4.49, 3.74, 0.65],
    ),
    (
        FilterKind::Mekf,
        "mekf",
        [0.0, 0.0, 10.0],
        0.0430,
        11.61,
        [9.05, 7.19, 0.53],
    ),
    (
        FilterKind::Mekf,
        "mekf",
        [3.0, -3.0, 10.0],
        0.0221,
        7.10,
        [1.39, 6.91, 0.61],
    ),
];

#[test]
fn physical_accelerometer_hover_with_ekf_and_mekf_feedback() {
    let v = Vehicle::default();
    let mut failures = Vec::new();
    for (kind, name, euler, z_max, tilt_max, err_max) in PHYSICAL {
        let r = fly(&hover(name, euler), &v);
        assert!(r.outcome.is_ok(), "{name}: {:?}", r.outcome);
        let z: Vec<f64> = r.truth_pos[2].iter().map(|z| z + 1.0).collect();
        let z_rms = rms_from(&r.t, &z, 5.0);
        let tilt: Vec<f64> = r.truth_euler[0]
            .iter()
            .zip(&r.truth_euler[1])
            .map(|(a, b)| a.hypot(*b))
            .collect();
        let tilt_rms = rms_from(&r.t, &tilt, 5.0).to_degrees();
        let e = error_rms_deg(&r, kind, 5.0);
        println!("{name} {euler:?}: z rms {z_rms:.4} m, tilt rms {tilt_rms:.3}°, error rms {e:?}");
        if z_rms > 1.3 * z_max || tilt_rms > 1.3 * tilt_max {
            failures.push(format!(
                "{name} {euler:?}: height RMS {z_rms:.4} m (≤ {z_max}×1.3), tilt RMS {tilt_rms:.2}° (≤ {tilt_max}×1.3)"
            ));
        }
        for k in 0..3 {
            if e[k] > 1.3 * err_max[k] {
                failures.push(format!(
                    "{name} {euler:?}: axis {k} error RMS {:.2}° (≤ {}×1.3)",
                    e[k], err_max[k]
                ));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// The recorded magnetometer columns are the sensor's reading: with noise off, the paper's
/// two-axis compass records eq. (10) at the true heading plus the hard-iron bias (and NaN
/// for the missing z), a three-axis magnetometer `S f^I + b_m` (eq. 9).
#[test]
fn the_recorded_magnetometer_columns_are_the_sensors_reading() {
    use hoverlab_model::params::CompassMode;
    use hoverlab_model::sensors::compass::{compass2_model, mag3_model};
    let mut sc = hover("truth", [4.0, -3.0, 30.0]);
    sc.noise.enabled = false;
    sc.duration_s = 2.0;
    for mode in [CompassMode::TwoAxis, CompassMode::ThreeAxis] {
        let mut v = Vehicle::default();
        v.compass.mode = mode;
        v.compass.hard_iron_bias = [0.02, -0.03, 0.01];
        v.compass.field_ned = [0.4, 0.1, 0.8];
        let d = Designed::paper(&v, sc.rates.control_hz).unwrap();
        let out = run(&sc, &v, &d, 0, RunOptions { record: true }).unwrap();
        let b = v.compass.hard_iron_bias;
        for row in out.series.rows.iter().step_by(37) {
            let [roll, pitch, yaw] = row.euler_deg.map(f64::to_radians);
            let want = match mode {
                CompassMode::TwoAxis => {
                    let (x, y) = compass2_model(yaw, &v.compass.field_ned);
                    [x + b[0], y + b[1], f64::NAN]
                }
                CompassMode::ThreeAxis => {
                    let q = nalgebra::UnitQuaternion::from_euler_angles(roll, pitch, yaw);
                    let m = mag3_model(&q, &v.compass.field_ned);
                    [m.x + b[0], m.y + b[1], m.z + b[2]]
                }
            };
            for (k, (&got, &w)) in row.mag.iter().zip(&want).enumerate() {
                assert!(
                    (got.is_nan() && w.is_nan()) || (got - w).abs() < 1e-9,
                    "{mode:?} at {} s, axis {k}: recorded {got}, sensor model {w}",
                    row.t_s
                );
            }
        }
    }
}

/// The run's count of saturated range readings is the number of recorded samples whose
/// reading was flagged saturated: a hover at 2 m over the real sensor (its valid range ends
/// below) saturates, the ideal one does not.
#[test]
fn the_saturated_range_count_is_the_flagged_samples() {
    let mut sc = hover("truth", [0.0, 0.0, 0.0]);
    sc.initial.pos_ned_m = [0.0, 0.0, -2.0];
    sc.duration_s = 4.0;
    for (choice, saturates) in [(RangeFinderChoice::Real, true), (RangeFinderChoice::Ideal, false)] {
        sc.controller.range_finder = choice;
        let v = Vehicle::default();
        let d = Designed::paper(&v, sc.rates.control_hz).unwrap();
        let out = run(&sc, &v, &d, 0, RunOptions { record: true }).unwrap();
        let flagged = out.series.rows.iter().filter(|r| r.range_saturated).count();
        println!(
            "{choice:?}: {} saturated of {} samples",
            out.range_saturated_samples,
            out.series.rows.len()
        );
        assert_eq!(out.range_saturated_samples, flagged, "{choice:?}");
        assert_eq!(flagged > 0, saturates, "{choice:?}: {flagged} flagged");
    }
}

#[test]
fn range_finder_vehicle_is_the_vehicle_file_s_sensor() {
    let mut sc = hover("truth", [0.0, 0.0, 0.0]);
    sc.initial.pos_ned_m = [0.0, 0.0, -2.0];
    sc.duration_s = 8.0;
    sc.controller.range_finder = RangeFinderChoice::Vehicle;
    for mode in [RangeFinderMode::Real, RangeFinderMode::Ideal] {
        let mut v = Vehicle::default();
        v.range_finder.mode = mode;
        let by_vehicle = fly(&sc, &v);
        let mut explicit = sc.clone();
        explicit.controller.range_finder = match mode {
            RangeFinderMode::Real => RangeFinderChoice::Real,
            RangeFinderMode::Ideal => RangeFinderChoice::Ideal,
        };
        let other = fly(&explicit, &Vehicle::default());
        println!(
            "{mode:?}: saturated {} vs {}",
            by_vehicle.range_saturated_samples, other.range_saturated_samples
        );
        assert_eq!(by_vehicle.truth_pos, other.truth_pos, "{mode:?}");
        assert_eq!(by_vehicle.range_saturated_samples, other.range_saturated_samples);
    }
}

/// The gain of a law as a `DMatrix` (4 × N).
fn gain<const N: usize>(l: &hoverlab_flight::control::LqrLaw<f64, N>) -> DMatrix<f64> {
    DMatrix::from_fn(4, N, |i, j| l.gain()[(i, j)])
}

#[test]
fn designed_with_config_uses_its_weights_and_the_loop_s_rate() {
    let v = Vehicle::default();
    let model = hoverlab_model::try_linearize(&v).unwrap();
    let (a8, b8) = hoverlab_model::reduce_to_8(&model);
    // a file's ts_s of 0.01 s: the loop's 50 Hz wins
    let mut cfg = ControllerConfig::default();
    cfg.dlqr8.ts_s = 0.01;
    cfg.lqr12.q[(11, 11)] *= 10.0;
    cfg.dlqr8.weights.q[(7, 7)] *= 10.0;
    let d = Designed::with_config(&v, &cfg, 50.0).unwrap();
    // the DLQR on the ZOH of the vehicle's own 8-state model at 1/50 s, with the file's weights
    let (ad, bd) = zoh(&a8, &b8, 0.02).unwrap();
    let k8 = dlqr(&ad, &bd, &cfg.dlqr8.weights.q, &cfg.dlqr8.weights.r).unwrap().k;
    assert!(
        (gain(&d.law8) - &k8).amax() < 1e-9 * k8.amax(),
        "law8 {} vs {k8}",
        gain(&d.law8)
    );
    let k12 = lqr(&model.a, &model.b, &cfg.lqr12.q, &cfg.lqr12.r).unwrap().k;
    assert!((gain(&d.law12) - &k12).amax() < 1e-9 * k12.amax());
    // the weights matter: ten times the heading weight gives a larger heading gain
    let p = Designed::paper(&v, 50.0).unwrap();
    let psi_gain = |k: &DMatrix<f64>, j: usize| k.column(j).amax();
    assert!(psi_gain(&gain(&d.law12), 11) > 1.5 * psi_gain(&gain(&p.law12), 11));
    assert!(psi_gain(&gain(&d.law8), 7) > 1.5 * psi_gain(&gain(&p.law8), 7));
    // the operating point is the vehicle's hover PWM, the eigenvalues those of Ad − Bd K
    assert_eq!(d.pwm0_us, model.pwm0_us);
    let cl = &ad - &bd * &k8;
    let mut want: Vec<f64> = cl.complex_eigenvalues().iter().map(|c| c.norm()).collect();
    let mut got: Vec<f64> = d.eig8.iter().map(|(re, im)| re.hypot(*im)).collect();
    want.sort_by(f64::total_cmp);
    got.sort_by(f64::total_cmp);
    assert_eq!(want.len(), got.len());
    for (a, b) in want.iter().zip(&got) {
        assert!((a - b).abs() < 1e-9, "|λ| {a} vs {b}");
    }
    // at 100 Hz the gain differs (the rate is not ignored)
    let d100 = Designed::with_config(&v, &cfg, 100.0).unwrap();
    assert!((gain(&d100.law8) - gain(&d.law8)).amax() > 1e-3 * k8.amax());
}
