//! The NEES and σ coverage `evaluate_recording` reports, recomputed independently (rotation
//! matrices, the matrix logarithm, an explicit inverse) on the synthetic fixture of the flight crate.

use hoverlab_flight::AttitudeCovariance;
use hoverlab_flight::estimators::FilterKind;
use hoverlab_flight::estimators::any::FilterParams;
use hoverlab_replay::evaluate::{Init, evaluate_recording};
use hoverlab_replay::io::{LoadOptions, load};
use hoverlab_replay::metrics::scoring_window;
use nalgebra::{Matrix3, Rotation3, Vector3};
use std::path::Path;

fn fixture() -> hoverlab_replay::Recording {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../flight/tests/data/synthetic_imu_100hz.csv");
    load(&p, LoadOptions::default()).unwrap()
}

/// ZYX Euler angles from a rotation matrix (body to world), by the textbook formulas.
fn euler_zyx(r: &Matrix3<f64>) -> Vector3<f64> {
    Vector3::new(
        r[(2, 1)].atan2(r[(2, 2)]),
        (-r[(2, 0)]).asin(),
        r[(1, 0)].atan2(r[(0, 0)]),
    )
}

fn wrap(a: f64) -> f64 {
    let mut a = a % std::f64::consts::TAU;
    if a > std::f64::consts::PI {
        a -= std::f64::consts::TAU;
    } else if a <= -std::f64::consts::PI {
        a += std::f64::consts::TAU;
    }
    a
}

#[test]
fn nees_and_coverage_equal_an_independent_computation_on_the_synthetic_fixture() {
    let rec = fixture();
    let kinds = [
        FilterKind::Mekf,
        FilterKind::Ekf,
        FilterKind::EkfBias,
        FilterKind::Mahony,
    ];
    let ev = evaluate_recording(&rec, &kinds, &FilterParams::default(), 5.0, Init::Calibration, vec![]).unwrap();
    let window = scoring_window(&rec, 5.0);
    for (run, report) in ev.runs.iter().zip(&ev.report.filters) {
        let Some(cov) = &run.trace.covariance else {
            assert_eq!(run.kind, FilterKind::Mahony);
            assert!(report.consistency.is_none());
            continue;
        };
        let mut hand = Vec::new();
        for (k, ((q, p), r)) in run.estimates.iter().zip(cov).zip(&rec.reference).enumerate() {
            if !window[k] {
                continue;
            }
            let r = r.unwrap();
            let re = q.to_rotation_matrix().into_inner();
            let rr = r.to_rotation_matrix().into_inner();
            let (delta, m) = match p {
                AttitudeCovariance::BodyRotation(m) => {
                    (Rotation3::from_matrix_unchecked(re.transpose() * rr).scaled_axis(), m)
                }
                AttitudeCovariance::EulerZyx(m) => {
                    let (a, b) = (euler_zyx(&re), euler_zyx(&rr));
                    (Vector3::new(wrap(b.x - a.x), wrap(b.y - a.y), wrap(b.z - a.z)), m)
                }
            };
            let inv = m.try_inverse().expect("a Kalman filter's P is invertible here");
            hand.push((delta.transpose() * inv * delta)[0]);
        }
        let c = report.consistency.expect("a filter with a covariance");
        assert_eq!(c.samples, hand.len(), "{}", report.name);
        assert_eq!(c.unusable_covariance_samples, 0);
        let mean = hand.iter().sum::<f64>() / hand.len() as f64;
        assert!(
            (c.mean_nees - mean).abs() <= 1e-6 * mean,
            "{}: {} vs {mean}",
            report.name,
            c.mean_nees
        );
        for (frac, q) in [
            (c.within_1sigma, 3.5267),
            (c.within_2sigma, 8.0249),
            (c.within_3sigma, 14.1564),
        ] {
            let f = hand.iter().filter(|&&e| e <= q).count() as f64 / hand.len() as f64;
            // Only a sample within rounding of the threshold may fall on the other side.
            assert!(
                (frac - f).abs() <= 2.0 / hand.len() as f64,
                "{}: {frac} vs {f}",
                report.name
            );
        }
        assert!(c.mean_nees.is_finite() && c.mean_nees > 0.0);
    }
}

#[test]
fn diagnostics_count_the_rejected_magnetometer_and_the_final_bias() {
    let mut rec = fixture();
    for s in &mut rec.samples {
        s.mag = hoverlab_flight::MagReading::None;
    }
    rec.has_mag = false;
    let ev = evaluate_recording(
        &rec,
        &[FilterKind::Mekf, FilterKind::Madgwick],
        &FilterParams::default(),
        0.0,
        Init::Sensors,
        vec![],
    )
    .unwrap();
    let mekf = &ev.report.filters[0];
    // No magnetometer at all: every sample's magnetometer is "not used".
    assert_eq!(mekf.diagnostics.mag_rejected_fraction, 1.0);
    let b = mekf.diagnostics.final_gyro_bias_dps.expect("mekf estimates a bias");
    let last = ev.runs[0].trace.gyro_bias.last().unwrap().unwrap();
    assert_eq!(b, [last.x.to_degrees(), last.y.to_degrees(), last.z.to_degrees()]);
    assert!(ev.report.filters[1].diagnostics.final_gyro_bias_dps.is_none());
    let rest: f64 = rec
        .samples
        .iter()
        .zip(&ev.runs[0].trace.flags)
        .filter(|(_, f)| f.at_rest)
        .map(|(s, _)| s.dt)
        .sum::<f64>()
        + 0.0;
    assert!((mekf.diagnostics.at_rest_s - rest).abs() < 1e-9);
    assert!(mekf.diagnostics.at_rest_s >= 0.0 && mekf.diagnostics.at_rest_s.is_sign_positive());
}
