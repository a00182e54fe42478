//! The start-up calibration on a vehicle that hovers rather than rests
//! (`hover_vibration_100hz.csv`: the prototype's vibration, a constant gyro bias
//! of (−0.8, 1.2, 0.6) °/s, roll/pitch within ±4°, yaw swinging ±60°), against the
//! fixture's truth, and the cases where it must refuse.

mod common;

use common::{MagMode, Noise, Row, Sim, error_deg, load, sample};
use hoverlab_flight::calibration::{Calibration, CalibrationError, CalibrationParams, StartupCalibration};
use nalgebra::Vector3;

/// The fixture's gyro bias (rad/s), from its README.
fn fixture_bias() -> Vector3<f64> {
    Vector3::new(-0.8, 1.2, 0.6).map(f64::to_radians)
}

/// The prototype's vibration at 100 Hz, per sample (the fixture README's σ's).
const VIBRATION: Noise = Noise {
    gyr: 0.087, // ≈ 5 °/s
    acc: 3.0,
    mag: 0.02,
};

fn calibrate_rows(rows: &[Row], seconds: f64, mag: MagMode) -> Result<Calibration<f64>, CalibrationError> {
    let mut cal = StartupCalibration::new(CalibrationParams::<f64>::default());
    for r in rows.iter().take((seconds / common::DT).round() as usize) {
        cal.push(&sample::<f64>(r, mag));
    }
    cal.finish()
}

fn deg(v: &Vector3<f64>) -> [f64; 3] {
    let d = v.map(f64::to_degrees);
    [d.x, d.y, d.z]
}

/// Hover in the simulator at the vibration noise, turning about the vertical at `yaw_rate`
/// (rad/s), with the gyro bias `bias`; the calibration over `seconds`.
fn calibrate_turning_hover(
    seed: u64,
    noise: Noise,
    mag: MagMode,
    bias: Vector3<f64>,
    yaw_rate: f64,
    seconds: f64,
) -> Result<Calibration<f64>, CalibrationError> {
    let mut sim = Sim::new(seed, noise, mag);
    sim.bias = bias;
    let mut cal = StartupCalibration::new(CalibrationParams::<f64>::default());
    for k in 0..(seconds / sim.dt).round() as usize {
        // a hover wobble of ±3° at 0.7 Hz on roll, and the steady turn
        let w = 2.0 * std::f64::consts::PI * 0.7;
        let roll_rate = 3f64.to_radians() * w * (w * k as f64 * sim.dt).cos();
        cal.push(&sim.step(Vector3::new(roll_rate, 0.0, yaw_rate)));
    }
    cal.finish()
}

#[test]
fn hover_fixture_first_2_s_give_the_bias_and_attitude_within_their_errors() {
    // GIVEN the hover fixture's first 2 s, in which the yaw turns by ≈ 13°
    let rows = load("hover_vibration_100hz.csv");
    for mag in [MagMode::Mag3, MagMode::Compass2] {
        // WHEN calibrating over them
        let c = calibrate_rows(&rows, 2.0, mag).unwrap_or_else(|e| panic!("{mag:?}: {e}"));
        let err = c.gyro_bias - fixture_bias();
        let att_err = error_deg(&c.q_body_to_world, &rows[0].q_true);
        println!(
            "{mag:?}: bias {:.2?} °/s ± {:.2?} (truth {:.2?}), error {:.2?} °/s; turn {:.2?} °/s; attitude error {att_err:.2}°",
            deg(&c.gyro_bias),
            deg(&c.gyro_bias_std),
            deg(&fixture_bias()),
            deg(&err),
            deg(&c.turn_rate_body)
        );
        // THEN the turn was seen and subtracted, and each bias component lies within 3 of its
        // reported standard errors (the mean gyro is 6.5 °/s off on z)
        assert!(c.turning, "{mag:?}: the yaw turn was not seen");
        for i in 0..3 {
            assert!(
                err[i].abs() < 3.0 * c.gyro_bias_std[i],
                "{mag:?}: axis {i} error {:.2} °/s, std {:.2} °/s",
                err[i].to_degrees(),
                c.gyro_bias_std[i].to_degrees()
            );
        }
        // the vertical component, the one the turn corrupts, to 1 °/s (σ ≈ 0.46 °/s)
        assert!(
            err.z.abs() < 1f64.to_radians(),
            "{mag:?}: z error {:.2} °/s",
            err.z.to_degrees()
        );
        // the attitude at the first sample: the mean of 2 s of σ = 3 m/s² has a tilt error
        // ≈ 0.3 / √200 rad ≈ 1.2° per axis, plus the turn-back
        assert!(att_err < 3.0, "{mag:?}: attitude error {att_err:.2}°");
    }
}

#[test]
fn hover_fixture_refuses_windows_that_turn_too_far_or_swing() {
    let rows = load("hover_vibration_100hz.csv");
    // 5 s: the yaw goes to 26°, beyond what a straight-line trend measures
    assert_eq!(
        calibrate_rows(&rows, 5.0, MagMode::Mag3).map(|c| c.gyro_bias),
        Err(CalibrationError::TurnedTooFar)
    );
    // 30 s: the yaw swings back and forth (to 58°): no steady turn, the heading is not steady
    assert_eq!(
        calibrate_rows(&rows, 30.0, MagMode::Mag3).map(|c| c.gyro_bias),
        Err(CalibrationError::MagNotSteady)
    );
}

#[test]
fn a_hovering_turn_seen_by_the_compass_is_not_taken_for_a_bias() {
    // GIVEN a hover at the prototype's vibration with a true bias of 1 °/s per axis, turning
    // at 3.8 °/s (the mean gyro on z reads 4.8 °/s: what the paper's rule took for the bias)
    let bias = Vector3::repeat(1f64.to_radians());
    for seed in 1..=5 {
        let c = calibrate_turning_hover(seed, VIBRATION, MagMode::Mag3, bias, 3.8f64.to_radians(), 3.0)
            .unwrap_or_else(|e| panic!("seed {seed}: {e}"));
        let err = c.gyro_bias - bias;
        println!(
            "seed {seed}: bias {:.2?} °/s ± {:.2?}, turn {:.2?} °/s",
            deg(&c.gyro_bias),
            deg(&c.gyro_bias_std),
            deg(&c.turn_rate_body)
        );
        // THEN the turn is subtracted: z within 3 σ (≈ 0.3 °/s each), not 3.8 °/s off
        assert!(c.turning, "seed {seed}");
        assert!(
            err.z.abs() < 3.0 * c.gyro_bias_std.z,
            "seed {seed}: z error {:.2} °/s, std {:.2} °/s",
            err.z.to_degrees(),
            c.gyro_bias_std.z.to_degrees()
        );
        assert!((c.turn_rate_body.z.to_degrees() - 3.8).abs() < 1.0, "seed {seed}");
    }
}

#[test]
fn a_turn_the_compass_measures_too_poorly_is_refused() {
    // a compass with σ = 0.3 of the field sees a 9.5 °/s turn over 2 s (≈ 4.5 σ), but measures it
    // to ≈ 2 °/s, worse than the 1 °/s a bias must be known to
    let noisy_compass = Noise { mag: 0.3, ..VIBRATION };
    let r = calibrate_turning_hover(
        7,
        noisy_compass,
        MagMode::Mag3,
        Vector3::zeros(),
        9.5f64.to_radians(),
        2.0,
    );
    assert_eq!(r.map(|c| c.gyro_bias), Err(CalibrationError::Turning));
}

#[test]
fn without_a_compass_a_turn_beyond_any_bias_is_refused() {
    // no compass: a 7 °/s turn is indistinguishable from a bias, and larger than any plausible one
    let r = calibrate_turning_hover(3, VIBRATION, MagMode::None, Vector3::zeros(), 7f64.to_radians(), 2.0);
    assert_eq!(r.map(|c| c.gyro_bias), Err(CalibrationError::GyroBiasTooLarge));
}

#[test]
fn the_f32_calibration_agrees_with_the_f64_one_on_the_fixture() {
    let rows = load("hover_vibration_100hz.csv");
    let c64 = calibrate_rows(&rows, 2.0, MagMode::Mag3).unwrap();
    let mut cal = StartupCalibration::new(CalibrationParams::<f32>::default());
    for r in rows.iter().take(200) {
        cal.push(&sample::<f32>(r, MagMode::Mag3));
    }
    let c32 = cal.finish().unwrap();
    let gap = (c32.gyro_bias.map(f64::from) - c64.gyro_bias).amax();
    // f32 sums of 200 samples: relative 1e-6 of rates up to 0.3 rad/s
    assert!(gap < 1e-5, "f32 vs f64 bias gap {gap:e} rad/s");
    assert_eq!(c32.turning, c64.turning);
}
