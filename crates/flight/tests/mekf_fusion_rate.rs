//! The MEKF's fusion rate ([`Params::fusion_period`], module docs "Fusion rate"): a fast IMU's
//! samples are down-sampled to 100 Hz before the Kalman updates. Checked against a closed-form
//! trajectory (between fusions the output follows the gyro exactly), against the same filter
//! fusing every sample (as accurate on a 1 kHz IMU), and at 100 Hz (nothing changes).

mod common;

use common::{MagMode, Noise, Sim, drive, error_deg, noisy, run};
use hoverlab_flight::estimators::mekf::{Mekf, Params};
use hoverlab_flight::{AttitudeEstimator, ImuSample, MagReading};
use nalgebra::{UnitQuaternion, Vector3};

const G: f64 = 9.81;

fn with_period(fusion_period: f64) -> Mekf<f64> {
    Mekf::new(Params {
        fusion_period,
        ..Params::default()
    })
}

#[test]
fn between_fusions_the_output_follows_the_gyro_to_the_closed_form_rotation() {
    // GIVEN a noise-free 1 kHz IMU turning at a constant rate about a fixed axis, whose attitude
    // is the closed form q(t) = Exp(ω t) (no step-by-step integration in the truth)
    let omega = Vector3::new(0.4, -0.3, 1.2);
    let dt = 1e-3;
    let field = Vector3::new(0.5, 0.0, 0.866);
    let truth = |t: f64| UnitQuaternion::from_scaled_axis(omega * t);
    let mut f = with_period(0.01);
    f.initialize(truth(0.0), Vector3::zeros());
    // WHEN it runs for 3 s (300 fusions, 9 samples between each)
    let mut worst: f64 = 0.0;
    for k in 1..=3000 {
        let t = k as f64 * dt;
        let q = truth(t);
        let acc = q.inverse_transform_vector(&Vector3::new(0.0, 0.0, -G));
        let mag = q.inverse_transform_vector(&field);
        let s = ImuSample::new(dt, omega, acc).with_mag(MagReading::Mag3(mag));
        let est = f.update(&s);
        worst = worst.max(error_deg(&est.q_body_to_world, &q));
    }
    // THEN every output, at a fusion or between two, is the closed-form attitude (to 1e-5°: the
    // filter's own corrections on noise-free data, 3e-6°, are the same fusing every sample)
    assert!(worst < 1e-5, "largest error {worst:e}°");
}

/// RMSE (deg) of `f` over a 20 s swing with linear acceleration on a 1 kHz IMU (seeded).
fn swing_1khz_rmse(mut f: Mekf<f64>) -> f64 {
    // the fixture's noise densities, per sample at 1 kHz (√10 × the 100 Hz figures)
    let k = 10f64.sqrt();
    let noise = Noise {
        gyr: Noise::FIXTURE.gyr * k,
        acc: Noise::FIXTURE.acc * k,
        mag: Noise::FIXTURE.mag * k,
    };
    let mut sim = Sim::new(21, noise, MagMode::Mag3);
    sim.dt = 1e-3;
    sim.field_ned = Vector3::new(0.5, 0.0, 0.866);
    sim.bias = Vector3::new(0.5, -0.3, 0.2).map(f64::to_radians);
    // started from the truth (a single noisy 1 kHz sample's TRIAD is tens of degrees off)
    f.initialize(sim.q, Vector3::zeros());
    // 5 s at rest first (the magnetic reference and the bias settle), as a vehicle before take-off
    drive(&mut f, &mut sim, 5.0, 0.0, |_| Vector3::zeros());
    let steps = (20.0 / sim.dt) as usize;
    let (mut sum2, mut n) = (0.0, 0usize);
    for i in 0..steps {
        let t = i as f64 * sim.dt;
        // the swing of `mekf_scenarios`' 285 Hz test: up to 6 rad/s, up to 8 m/s²
        let w = Vector3::new(
            4.0 * (2.1 * t).sin(),
            3.0 * (1.3 * t + 1.0).sin(),
            3.5 * (0.9 * t + 2.0).sin(),
        );
        let a = Vector3::new(
            8.0 * (3.0 * t).sin(),
            6.0 * (2.3 * t + 0.5).cos(),
            4.0 * (1.7 * t).sin(),
        );
        let est = f.update(&sim.step_with(w, a));
        {
            let e = error_deg(&est.q_body_to_world, &sim.q);
            sum2 += e * e;
            n += 1;
        }
    }
    (sum2 / n as f64).sqrt()
}

#[test]
fn a_1_khz_imu_fused_at_100_hz_is_as_accurate_as_fused_every_sample() {
    // GIVEN the same seeded 1 kHz swing, the filter fusing every sample and at 100 Hz
    let every = swing_1khz_rmse(with_period(0.0));
    let down = swing_1khz_rmse(with_period(0.01));
    println!("1 kHz swing RMSE: every sample {every:.3}°, fused at 100 Hz {down:.3}°");
    // THEN the down-sampled filter is as accurate (measured: 2.33° against 3.45° fusing every
    // sample, whose per-sample timing and consistency terms count 10× as often) and tracks the
    // truth (bound 1.3× the measured figure)
    assert!(
        down <= 1.15 * every + 0.05,
        "fused at 100 Hz {down:.3}° vs every sample {every:.3}°"
    );
    assert!(down < 3.0, "fused at 100 Hz {down:.3}°");
}

#[test]
fn at_100_hz_the_fusion_period_changes_nothing() {
    // GIVEN the noisy 100 Hz fixture, WHEN it runs with and without down-sampling
    let rows = noisy();
    let mut a = with_period(0.0);
    let mut b = with_period(0.01);
    let ea = run(&mut a, &rows, MagMode::Mag3);
    let eb = run(&mut b, &rows, MagMode::Mag3);
    // THEN every sample fuses, and the outputs are the same to the bit
    for (i, (x, y)) in ea.iter().zip(&eb).enumerate() {
        assert_eq!(x.q_body_to_world, y.q_body_to_world, "sample {i}");
        assert_eq!(x.attitude_std, y.attitude_std, "sample {i}");
    }
}

#[test]
fn every_fusion_of_a_fast_imu_takes_its_intervals_usable_field() {
    // GIVEN a noise-free 1 kHz IMU, level, turning about the vertical at 0.5 rad/s, fused at
    // 100 Hz, with a 3-axis magnetometer or the paper's 2-axis compass, whose every tenth reading
    // is NaN or none is
    let dt = 1e-3;
    let field = Vector3::new(0.5, 0.0, 0.866);
    let omega = Vector3::new(0.0, 0.0, 0.5);
    let mut fails = Vec::new();
    for (compass, nan_every) in [(false, 10), (false, 100000), (true, 10), (true, 100000)] {
        let mut f = with_period(0.01);
        let truth = |t: f64| UnitQuaternion::from_scaled_axis(omega * t);
        f.initialize(truth(0.0), Vector3::zeros());
        let (mut fusions, mut fused_mag, mut worst) = (0, 0, 0.0f64);
        for k in 1..=5000 {
            let q = truth(k as f64 * dt);
            let acc = q.inverse_transform_vector(&Vector3::new(0.0, 0.0, -G));
            let m = q.inverse_transform_vector(&field);
            let mag = match (compass, k % nan_every) {
                (true, 0) => MagReading::Compass2 { x: f64::NAN, y: 0.0 },
                (true, _) => MagReading::Compass2 { x: m.x, y: m.y },
                (false, 0) => MagReading::Mag3(Vector3::new(f64::NAN, 0.0, 0.0)),
                (false, _) => MagReading::Mag3(m),
            };
            let est = f.update(&ImuSample::new(dt, omega, acc).with_mag(mag));
            // WHEN it has run 2.5 s (the reference field learned): the flags are the last fusion's
            if k > 2500 && k % 10 == 0 {
                fusions += 1;
                fused_mag += usize::from(!est.flags.mag_rejected);
            }
            worst = worst.max(error_deg(&est.q_body_to_world, &q));
        }
        // THEN every fusion fuses the interval's field (the mean of its usable readings, or the
        // last usable compass reading), and the attitude stays the closed form's
        println!(
            "compass {compass} nan {nan_every}: {fused_mag} of {fusions} fusions took the field, worst {worst:.2e}°"
        );
        fails.push((compass, nan_every, fused_mag, fusions, worst));
        if !compass {
            // the reference is the field's own norm (the interval's mean, not its sum)
            let norm = f.mag_reference().expect("a reference").0;
            assert!(
                (norm - 1.0).abs() < 0.01,
                "NaN every {nan_every}: reference norm {norm}"
            );
        }
    }
    for (compass, nan_every, fused_mag, fusions, worst) in fails {
        // (a compass reading is not rotated between frames: after a NaN the interval's last
        // usable one is a sample old, 0.03° of turn at 0.5 rad/s, fused with a gain below 1)
        assert!(
            fused_mag == fusions && worst < 0.01,
            "compass {compass}, NaN every {nan_every}: {fused_mag} of {fusions}, {worst:e}°"
        );
    }
}
