//! The paper's filters on the shared synthetic fixtures (tests/data/README.md):
//! accuracy on the clean file, on the noisy one, and f32-vs-f64 parity.

mod paper_common;

use hoverlab_flight::AttitudeEstimator;
use hoverlab_flight::estimators::dcm_complementary::{self, DcmComplementary};
use hoverlab_flight::estimators::ekf::{self, Ekf, EkfBias};
use hoverlab_flight::estimators::linear_kf::{self, LinearKf};
use hoverlab_flight::estimators::passive_complementary::{self, PassiveComplementary, PassiveComplementaryBias};
use hoverlab_flight::types::{Float, c};
use nalgebra::{UnitQuaternion, Vector3};
use paper_common::{Mag, Row, max_diff_deg, rmse_deg, run, run_with_bias};

/// Every filter of this suite, by name, with its default (paper) tuning.
const PAPER_FILTERS: [&str; 6] = [
    "dcm-complementary",
    "passive-complementary",
    "passive-complementary-bias",
    "ekf",
    "ekf-bias",
    "linear-kf",
];

fn run_named<T: Float>(name: &str, rows: &[Row], mag: Mag) -> Vec<UnitQuaternion<f64>> {
    run_named_with_bias::<T>(name, rows, mag, Vector3::zeros())
}

/// Build a filter by name at its default (paper) tuning.
fn build<T: Float>(name: &str) -> Box<dyn AttitudeEstimator<T>> {
    match name {
        "dcm-complementary" => Box::new(DcmComplementary::new(dcm_complementary::Params::default())),
        "passive-complementary" => Box::new(PassiveComplementary::new(passive_complementary::Params::default())),
        "passive-complementary-bias" => Box::new(PassiveComplementaryBias::paper()),
        "ekf" => Box::new(Ekf::paper()),
        "ekf-bias" => Box::new(EkfBias::paper()),
        "linear-kf" => Box::new(LinearKf::new(linear_kf::Params::default())),
        _ => unreachable!("{name}"),
    }
}

/// `run_named`, initialized with a gyro bias (as the start-up calibration would give it).
fn run_named_with_bias<T: Float>(name: &str, rows: &[Row], mag: Mag, b: Vector3<f64>) -> Vec<UnitQuaternion<f64>> {
    let mut f = build::<T>(name);
    run_with_bias::<T, _>(f.as_mut(), rows, mag, b)
}

/// The EKF tuned from the fixture's documented noise (gyro σ 0.05 rad/s, accelerometer
/// σ 0.3 m/s², magnetometer σ 0.02 of a unit field → heading σ ≈ 0.02 rad), not the paper's.
fn sensor_tuning<T: Float>() -> ekf::Params<T> {
    ekf::Params::from_sensor_noise(c(0.01), c(0.05), c(0.3), c(0.02), c(2e-5), c(1e-4))
}

#[test]
fn every_paper_filter_but_the_linear_kf_follows_the_clean_truth_within_0_3_deg() {
    let rows = paper_common::clean();
    let mut failures = Vec::new();
    for mag in [Mag::Mag3, Mag::Compass2] {
        for name in PAPER_FILTERS.iter().filter(|n| **n != "linear-kf") {
            let rmse = rmse_deg(&run_named::<f64>(name, &rows, mag), &rows, 0.0);
            println!("clean, {mag:?}: {name:<28} total RMSE {rmse:.4}°");
            if rmse.is_nan() || rmse > 0.3 {
                failures.push(format!("{name} ({mag:?}): {rmse:.4}°"));
            }
        }
    }
    assert!(
        failures.is_empty(),
        "RMSE above 0.3° on the clean fixture: {failures:?}"
    );
}

#[test]
fn ekf_bias_stays_within_1_deg_on_the_noisy_fixture_after_5_s() {
    let rows = paper_common::noisy();
    for (label, params) in [
        ("default tuning", ekf::Params::<f64>::paper()),
        ("sensor-noise tuning", sensor_tuning()),
    ] {
        let rmse = rmse_deg(&run::<f64, _>(&mut EkfBias::new(params), &rows, Mag::Mag3), &rows, 5.0);
        println!("noisy, skip 5 s: ekf-bias ({label}) total RMSE {rmse:.4}°");
        assert!(rmse <= 1.0, "ekf-bias ({label}) total RMSE {rmse:.4}° > 1.0°");
    }
}

#[test]
fn ekf_bias_default_angle_noise_is_the_prototype_gyro_psd_over_one_step() {
    // S · dt with S = 0.245, 0.301, 0.196 (°/s)²/Hz (paper section II-C), dt = 0.01 s:
    // 0.245 · (π/180)² · 0.01 = 7.4631e-7 rad², and so on (worked by hand)
    let q = ekf::Params::<f64>::paper().bias_filter_q_k;
    for (got, want) in q.iter().zip([7.4631e-7, 9.1689e-7, 5.9705e-7]) {
        assert!((got - want).abs() < 1e-10, "{got:e} vs {want:e}");
    }
}

/// Total RMSE (deg, skip 5 s, 3-axis magnetometer) measured on this code for every paper
/// filter at its paper tuning: `(name, no bias given, bias given at start)`. Held to 1.3× (the
/// linear KF to ±3° of its 57° heading bound, where 1.3× would say nothing).
const NOISY_MEASURED: [(&str, f64, f64); 6] = [
    ("dcm-complementary", 4.061, 0.556),
    ("passive-complementary", 3.524, 0.463),
    ("passive-complementary-bias", 0.710, 0.702),
    ("ekf", 2.584, 2.584),
    ("ekf-bias", 0.811, 0.714),
    ("linear-kf", 57.372, 57.372),
];

#[test]
fn figures_on_the_noisy_fixture_for_every_paper_filter() {
    // The report's table: every filter at its paper tuning (and the EKFs also at the
    // sensor-noise tuning), each against the figure measured now (NOISY_MEASURED).
    let rows = paper_common::noisy();
    assert_eq!(PAPER_FILTERS.len(), NOISY_MEASURED.len());
    let mut failures = Vec::new();
    for (name, want, want_cal) in NOISY_MEASURED {
        assert!(PAPER_FILTERS.contains(&name), "{name}");
        let rmse = rmse_deg(&run_named::<f64>(name, &rows, Mag::Mag3), &rows, 5.0);
        // the fixture's bias (0.02 rad/s) given at initialization, as a start-up calibration would
        let calibrated = run_named_with_bias::<f64>(name, &rows, Mag::Mag3, Vector3::repeat(0.02));
        let rmse_cal = rmse_deg(&calibrated, &rows, 5.0);
        println!("noisy, skip 5 s, Mag3: {name:<28} total RMSE {rmse:.4}° (bias given at start: {rmse_cal:.4}°)");
        let ok = |r: f64, w: f64| {
            if name == "linear-kf" {
                (r - w).abs() < 3.0
            } else {
                r.is_finite() && r <= 1.3 * w
            }
        };
        if !ok(rmse, want) || !ok(rmse_cal, want_cal) {
            failures.push(format!(
                "{name}: {rmse:.3}° (measured {want}°), bias given {rmse_cal:.3}° (measured {want_cal}°)"
            ));
        }
    }
    // the linear KF's tilt alone (angle between estimated and true down), which the heading bound spares
    let est = run_named::<f64>("linear-kf", &rows, Mag::Mag3);
    let tilt: Vec<f64> = est
        .iter()
        .zip(&rows)
        .filter(|(_, r)| r.t >= 5.0)
        .map(|(q, r)| {
            (q.inverse() * Vector3::z())
                .angle(&(r.q_true.inverse() * Vector3::z()))
                .to_degrees()
        })
        .collect();
    let tilt_rmse = (tilt.iter().map(|e| e * e).sum::<f64>() / tilt.len() as f64).sqrt();
    println!("noisy, skip 5 s, Mag3: linear-kf tilt-only RMSE {tilt_rmse:.4}°");
    if tilt_rmse.is_nan() || tilt_rmse > 1.3 * 1.944 {
        failures.push(format!("linear-kf tilt RMSE {tilt_rmse:.3}° (measured 1.944°)"));
    }
    // the EKFs at the sensor-noise tuning: measured 1.204° (no bias states) and 0.334° (bias states)
    for (bias, want) in [(false, 1.204), (true, 0.334)] {
        let rmse = rmse_deg(
            &if bias {
                run::<f64, _>(&mut EkfBias::new(sensor_tuning()), &rows, Mag::Mag3)
            } else {
                run::<f64, _>(&mut Ekf::new(sensor_tuning()), &rows, Mag::Mag3)
            },
            &rows,
            5.0,
        );
        println!("noisy, skip 5 s, Mag3: ekf (bias {bias}, sensor-noise tuning) total RMSE {rmse:.4}°");
        if rmse.is_nan() || rmse > 1.3 * want {
            failures.push(format!(
                "ekf (bias {bias}, sensor-noise tuning): {rmse:.3}° (measured {want}°)"
            ));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn f32_and_f64_agree_within_0_05_deg_on_the_noisy_fixture() {
    let rows = paper_common::noisy();
    let mut failures = Vec::new();
    for name in PAPER_FILTERS {
        let a = run_named::<f64>(name, &rows, Mag::Mag3);
        let b = run_named::<f32>(name, &rows, Mag::Mag3);
        let d = max_diff_deg(&a, &b);
        println!("{name:<28} max |f32 − f64| {d:.5}°");
        if d.is_nan() || d > 0.05 {
            failures.push(format!("{name}: {d:.5}°"));
        }
    }
    let d = max_diff_deg(
        &run::<f64, _>(&mut EkfBias::new(sensor_tuning()), &rows, Mag::Mag3),
        &run::<f32, _>(&mut EkfBias::new(sensor_tuning()), &rows, Mag::Mag3),
    );
    println!("ekf-bias (sensor tuning)      max |f32 − f64| {d:.5}°");
    if d.is_nan() || d > 0.05 {
        failures.push(format!("ekf-bias sensor tuning: {d:.5}°"));
    }
    assert!(
        failures.is_empty(),
        "f32 and f64 differ by more than 0.05°: {failures:?}"
    );
}

#[test]
fn names_are_the_filter_kinds() {
    let names = [
        DcmComplementary::<f64>::new(Default::default()).name(),
        PassiveComplementary::<f64>::new(Default::default()).name(),
        PassiveComplementaryBias::<f64>::paper().name(),
        LinearKf::<f64>::new(Default::default()).name(),
        Ekf::<f64>::paper().name(),
        EkfBias::<f64>::paper().name(),
    ];
    assert_eq!(names, PAPER_FILTERS_IN_KIND_ORDER);
}

const PAPER_FILTERS_IN_KIND_ORDER: [&str; 6] = [
    "dcm-complementary",
    "passive-complementary",
    "passive-complementary-bias",
    "linear-kf",
    "ekf",
    "ekf-bias",
];
