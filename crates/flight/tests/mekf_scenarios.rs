//! MEKF scenarios: a truth is set, simulated seconds are run through the
//! simulator of `common`, and the outcome is checked (GIVEN / WHEN / THEN).
//! Noise is the fixture's (gyro 0.05 rad/s, accelerometer 0.3 m/s², field 2 %
//! per sample at 100 Hz) unless a test says otherwise.

mod common;

use common::{MagMode, Noise, Sim, body_rotation_covariance, drive, error_deg};
use hoverlab_flight::estimators::mekf::{Mekf, Params};
use hoverlab_flight::{AttitudeEstimator, ImuSample, MagReading};
use nalgebra::{Matrix3, UnitQuaternion, Vector3};

const DEG: f64 = std::f64::consts::PI / 180.0;

fn mekf() -> Mekf<f64> {
    Mekf::new(Params::default())
}

/// Start `f` from the simulator's current truth sample (TRIAD).
fn start(f: &mut Mekf<f64>, sim: &mut Sim) {
    let s = sim.sample_now();
    f.update(&s);
}

/// Heading (deg) of the body x axis projected on the horizontal plane.
fn heading_deg(q: &UnitQuaternion<f64>) -> f64 {
    let x = q * Vector3::x();
    x.y.atan2(x.x) / DEG
}

fn tilt_error_deg(q_est: &UnitQuaternion<f64>, q_true: &UnitQuaternion<f64>) -> f64 {
    let z = Vector3::z();
    q_est
        .inverse_transform_vector(&z)
        .angle(&q_true.inverse_transform_vector(&z))
        / DEG
}

#[test]
fn a_1_deg_per_s_gyro_bias_is_learned_within_30_s_at_rest() {
    // GIVEN a level vehicle at rest, no magnetometer (so the heading-axis bias is only
    // observable through the rest detector), and a gyro bias of 1 °/s on every axis
    let mut sim = Sim::new(1, Noise::FIXTURE, MagMode::None);
    let bias = Vector3::new(1.0, -1.0, 1.0) * DEG;
    sim.bias = bias;
    let mut f = mekf();
    start(&mut f, &mut sim);
    // WHEN 30 s pass
    let (est, _) = drive(&mut f, &mut sim, 30.0, 0.0, |_| Vector3::zeros());
    // THEN the rest detector is on and the bias is known to 0.1 °/s on every axis
    let b = est.gyro_bias.unwrap();
    println!("bias after 30 s: {:?} °/s (true {:?})", b / DEG, bias / DEG);
    assert!(est.flags.at_rest, "rest not detected");
    for i in 0..3 {
        assert!(
            (b[i] - bias[i]).abs() < 0.1 * DEG,
            "bias[{i}] {:.4} °/s, true {:.4}",
            b[i] / DEG,
            bias[i] / DEG
        );
    }
    assert!(!est.heading_observable);
}

#[test]
fn a_90_deg_heading_turn_is_tracked() {
    // GIVEN a level vehicle with a 3-axis magnetometer, settled for 5 s
    let mut sim = Sim::new(2, Noise::FIXTURE, MagMode::Mag3);
    sim.field_ned = Vector3::new(0.5, 0.0, 0.866); // 60° dip, as in Europe
    let mut f = mekf();
    start(&mut f, &mut sim);
    drive(&mut f, &mut sim, 5.0, 0.0, |_| Vector3::zeros());
    // WHEN it turns 90° right about its (vertical) z axis in 3 s, then holds for 5 s
    let (_, worst_turn) = drive(&mut f, &mut sim, 3.0, 3.0, |_| Vector3::new(0.0, 0.0, 30.0 * DEG));
    let (est, worst_hold) = drive(&mut f, &mut sim, 5.0, 5.0, |_| Vector3::zeros());
    // THEN the heading follows: within 2° during the turn, within 1° at the end, at 90°
    let err = error_deg(&est.q_body_to_world, &sim.q);
    let heading = heading_deg(&est.q_body_to_world);
    println!("turn: worst {worst_turn:.3}°, hold worst {worst_hold:.3}°, final {err:.3}°, heading {heading:.2}°");
    assert!(worst_turn < 2.0, "error during the turn {worst_turn:.3}°");
    assert!(err < 1.0, "final error {err:.3}°");
    assert!((heading - 90.0).abs() < 1.0, "heading {heading:.3}°");
    assert!(est.heading_observable);
}

#[test]
fn a_level_two_axis_compass_gives_heading_within_1_deg() {
    // GIVEN a level vehicle at rest at heading 40° with a 2-axis compass, and a filter
    // told it is at heading 0 (initialize)
    let mut sim = Sim::new(3, Noise::FIXTURE, MagMode::Compass2);
    sim.q = UnitQuaternion::from_euler_angles(0.0, 0.0, 40.0 * DEG);
    let mut f = mekf();
    f.initialize(UnitQuaternion::identity(), Vector3::zeros());
    // WHEN 10 s pass
    let (est, worst_last_5s) = drive(&mut f, &mut sim, 10.0, 5.0, |_| Vector3::zeros());
    // THEN the heading is 40° within 1° over the last 5 s
    let heading = heading_deg(&est.q_body_to_world);
    println!("compass heading {heading:.3}° (true 40°), worst error over the last 5 s {worst_last_5s:.3}°");
    assert!((heading - 40.0).abs() < 1.0, "heading {heading:.3}°");
    assert!(worst_last_5s < 1.0, "worst error {worst_last_5s:.3}°");
    assert!(est.heading_observable);
}

#[test]
fn a_pitch_through_plus_minus_90_deg_and_a_full_roll_flip_do_not_break_the_mekf() {
    // GIVEN a settled filter with a 3-axis magnetometer (dip 60°)
    let mut sim = Sim::new(4, Noise::FIXTURE, MagMode::Mag3);
    sim.field_ned = Vector3::new(0.5, 0.0, 0.866);
    let mut f = mekf();
    start(&mut f, &mut sim);
    drive(&mut f, &mut sim, 5.0, 0.0, |_| Vector3::zeros());
    // WHEN it pitches up through +90° to +110°, down through −90° to −110°, back to level
    // (45 °/s), then rolls a full 360° (90 °/s) with a yaw rate of 20 °/s
    let q = 45.0 * DEG;
    let (_, w1) = drive(&mut f, &mut sim, 110.0 / 45.0, 1e9, |_| Vector3::new(0.0, q, 0.0));
    let (_, w2) = drive(&mut f, &mut sim, 220.0 / 45.0, 1e9, |_| Vector3::new(0.0, -q, 0.0));
    let (_, w3) = drive(&mut f, &mut sim, 110.0 / 45.0, 1e9, |_| Vector3::new(0.0, q, 0.0));
    let (_, w4) = drive(&mut f, &mut sim, 4.0, 1e9, |_| {
        Vector3::new(90.0 * DEG, 0.0, 20.0 * DEG)
    });
    let (est, _) = drive(&mut f, &mut sim, 5.0, 0.0, |_| Vector3::zeros());
    // THEN the error stays small throughout and is back under 1° after 5 s at rest
    let worst = w1.max(w2).max(w3).max(w4);
    let err = error_deg(&est.q_body_to_world, &sim.q);
    println!("pitch/roll: worst during manoeuvres {worst:.3}° ({w1:.3}, {w2:.3}, {w3:.3}, {w4:.3}), final {err:.3}°");
    assert!(est.q_body_to_world.coords.iter().all(|x| x.is_finite()));
    assert!(worst < 3.0, "worst error during the manoeuvres {worst:.3}°");
    assert!(err < 1.0, "final error {err:.3}°");
    let std = est.attitude_std.unwrap();
    assert!(
        std.iter().all(|s| s.is_finite() && *s > 0.0 && *s < 5.0 * DEG),
        "attitude std {std:?}"
    );
}

#[test]
fn nan_rows_do_not_reach_the_state() {
    // GIVEN a filter on a slowly turning vehicle
    let mut sim = Sim::new(5, Noise::FIXTURE, MagMode::Mag3);
    let mut f = mekf();
    start(&mut f, &mut sim);
    let (mut bad_gyr, mut bad_acc, mut bad_mag) = (0, 0, 0);
    let mut worst: f64 = 0.0;
    // WHEN every 7th gyro is NaN, every 5th accelerometer is inf, every 3rd magnetometer is NaN,
    // and every 11th sample has a zero accelerometer
    for k in 0..3000 {
        let w = Vector3::new(0.2 * (k as f64 * 0.01).sin(), 0.1, 0.05);
        let mut s: ImuSample<f64> = sim.step(w);
        if k % 7 == 0 {
            // the truth moved, the filter is told nothing: hold, and make the truth hold too
            sim.q *= UnitQuaternion::from_scaled_axis(-w * sim.dt);
            s.gyr_body.y = f64::NAN;
            bad_gyr += 1;
        } else {
            if k % 5 == 0 {
                s.acc_body.x = f64::INFINITY;
                bad_acc += 1;
            } else if k % 11 == 0 {
                s.acc_body = Vector3::zeros();
                bad_acc += 1;
            }
            if k % 3 == 0 {
                s.mag = MagReading::Mag3(Vector3::new(f64::NAN, 0.0, 0.0));
                bad_mag += 1;
            }
        }
        let est = f.update(&s);
        // THEN every output is finite and the error stays small
        assert!(
            est.q_body_to_world.coords.iter().all(|x| x.is_finite()),
            "non-finite q at {k}"
        );
        assert!(
            est.gyro_bias.unwrap().iter().all(|x| x.is_finite()),
            "non-finite bias at {k}"
        );
        assert!(
            est.attitude_std.unwrap().iter().all(|x| x.is_finite()),
            "non-finite std at {k}"
        );
        assert!(k % 7 != 0 || est.flags.gyr_rejected);
        if k >= 200 {
            // after the start-up transient of the single-sample TRIAD
            worst = worst.max(error_deg(&est.q_body_to_world, &sim.q));
        }
    }
    let h = f.health();
    println!("health {h:?}, worst error {worst:.3}°");
    // AND the skips are counted per sensor (rows with a bad gyro also skip their other sensors' counts
    // only if those were bad too; here they are not)
    assert_eq!(h.skipped_gyr, bad_gyr);
    assert_eq!(h.skipped_acc, bad_acc);
    assert_eq!(h.skipped_mag, bad_mag);
    assert!(worst < 2.0, "worst error {worst:.3}°");
}

#[test]
fn a_2_g_accelerometer_burst_is_gated() {
    // GIVEN a level vehicle at rest with a magnetometer, settled for 5 s, and the same
    // filter with its accelerometer gates opened and its noise adaptation off (to show
    // what the burst would do)
    let mut sim = Sim::new(6, Noise::FIXTURE, MagMode::Mag3);
    let mut f = mekf();
    let mut open = Mekf::new(Params {
        acc_norm_gate: f64::INFINITY,
        acc_innovation_gate: f64::INFINITY,
        acc_adapt_time: f64::INFINITY, // no noise adaptation either
        ..Params::default()
    });
    let s0 = sim.sample_now();
    f.update(&s0);
    open.update(&s0);
    for _ in 0..500 {
        let s = sim.step(Vector3::zeros());
        f.update(&s);
        open.update(&s);
    }
    // WHEN it is shaken by a 2 g north acceleration for 1 s
    let mut rejected = 0;
    let mut last = f.estimate();
    let mut last_open = open.estimate();
    for _ in 0..100 {
        let s = sim.step_with(Vector3::zeros(), Vector3::new(2.0 * common::G, 0.0, 0.0));
        last = f.update(&s);
        last_open = open.update(&s);
        rejected += last.flags.acc_rejected as u32;
    }
    // THEN every burst sample is rejected and the tilt is unaffected
    let tilt = tilt_error_deg(&last.q_body_to_world, &sim.q);
    let tilt_open = tilt_error_deg(&last_open.q_body_to_world, &sim.q);
    println!("2 g burst: {rejected}/100 rejected, tilt error {tilt:.3}° (gates open: {tilt_open:.3}°)");
    assert_eq!(rejected, 100);
    assert!(tilt < 0.5, "tilt error after the burst {tilt:.3}°");
    assert!(
        tilt_open > 2.0,
        "the ungated filter should have been pulled ({tilt_open:.3}°)"
    );
    assert!(f.health().gated_acc >= 100);
}

#[test]
fn a_magnetic_disturbance_is_rejected_then_readopted_after_the_max_rejection_time() {
    // GIVEN a level vehicle at rest with a magnetometer, settled for 10 s, and a good
    // MEMS gyro (0.005 rad/s per sample: the fixture's 0.05 rad/s alone random-walks the
    // heading by 0.005 rad/s/√Hz · √60 s = 2.2° (1σ) over the 60 s of rejection)
    let (mut f, mut sim) = settled_with_dip_60(7);
    let max_rejection = f.params().mag_max_rejection_time;
    let learn = f.params().mag_ref_learn_time;
    // WHEN a permanent disturbance makes the field 1.5× stronger and turns it 30° east
    sim.field_ned = UnitQuaternion::from_euler_angles(0.0, 0.0, 30.0 * DEG) * Vector3::new(0.5, 0.0, 0.866) * 1.5;
    let steps_rejected = ((max_rejection - 0.5) / sim.dt) as usize;
    let mut all_rejected = true;
    let mut worst: f64 = 0.0;
    // the gates judge the field low-passed over MAG_CURRENT_TIME (module docs): a step change is
    // seen within five time constants
    let transient = (5.0 * hoverlab_flight::estimators::mekf::MAG_CURRENT_TIME / sim.dt).ceil() as usize;
    for k in 0..steps_rejected {
        let est = f.update(&sim.step(Vector3::zeros()));
        all_rejected &= est.flags.mag_rejected || k < transient;
        worst = worst.max(error_deg(&est.q_body_to_world, &sim.q));
    }
    // THEN it is rejected for the whole max rejection time, and the heading holds
    println!("disturbed: all rejected {all_rejected}, worst error {worst:.3}°");
    assert!(all_rejected, "a disturbed sample was fused before {max_rejection} s");
    assert!(worst < 1.0, "worst error while rejecting {worst:.3}°");
    // AND after it, the new field is re-adopted (fused again) without a heading jump
    let (est, worst_after) = drive(&mut f, &mut sim, 1.0 + learn + 5.0, 5.0, |_| Vector3::zeros());
    println!(
        "re-adopted: mag rejected {}, worst error over the last 5 s {worst_after:.3}°",
        est.flags.mag_rejected
    );
    assert!(!est.flags.mag_rejected, "the new field was not re-adopted");
    assert!(worst_after < 1.0, "error after re-adoption {worst_after:.3}°");
}

#[test]
fn a_slower_magnetometers_disturbance_is_readopted_after_the_same_clock_time() {
    // GIVEN the settled vehicle of the test above, its magnetometer now read at 10 Hz (one sample
    // in ten has a reading), as cheap boards and flight logs have it: the gates' times are the
    // clock's, since each reading stands for the time since the last one (module docs, "Fusion
    // rate"); before, they counted 10 ms per reading and ran ten times slower than the clock
    let (mut f, mut sim) = settled_with_dip_60(7);
    let max_rejection = f.params().mag_max_rejection_time;
    let learn = f.params().mag_ref_learn_time;
    let every = 10;
    let step = |f: &mut Mekf<f64>, sim: &mut Sim, k: usize| {
        let mut s = sim.step(Vector3::zeros());
        let reading = k.is_multiple_of(every);
        if !reading {
            s.mag = MagReading::None;
        }
        (f.update(&s), reading)
    };
    // WHEN the field turns 30° east and grows 1.5 times for good
    sim.field_ned = UnitQuaternion::from_euler_angles(0.0, 0.0, 30.0 * DEG) * Vector3::new(0.5, 0.0, 0.866) * 1.5;
    let steps_rejected = ((max_rejection - 0.5) / sim.dt) as usize;
    let transient = (5.0 * hoverlab_flight::estimators::mekf::MAG_CURRENT_TIME / sim.dt).ceil() as usize;
    let (mut all_rejected, mut worst) = (true, 0.0f64);
    for k in 0..steps_rejected {
        let (est, reading) = step(&mut f, &mut sim, k);
        all_rejected &= !reading || est.flags.mag_rejected || k < transient;
        worst = worst.max(error_deg(&est.q_body_to_world, &sim.q));
    }
    // THEN its readings are refused for the max rejection time of the clock, and the heading holds
    println!("10 Hz magnetometer, disturbed: all rejected {all_rejected}, worst error {worst:.3}°");
    assert!(all_rejected, "a disturbed reading was fused before {max_rejection} s");
    assert!(worst < 1.0, "worst error while rejecting {worst:.3}°");
    // AND within the same clock time as at the full rate the new field is re-adopted
    let after = ((1.0 + learn + 5.0) / sim.dt) as usize;
    let (mut fused_at_end, mut worst_after) = (false, 0.0f64);
    for k in steps_rejected..steps_rejected + after {
        let (est, reading) = step(&mut f, &mut sim, k);
        if reading {
            fused_at_end = !est.flags.mag_rejected;
        }
        if k + (5.0 / sim.dt) as usize >= steps_rejected + after {
            worst_after = worst_after.max(error_deg(&est.q_body_to_world, &sim.q));
        }
    }
    println!(
        "10 Hz magnetometer, re-adopted: last reading fused {fused_at_end}, worst error over the last 5 s {worst_after:.3}°"
    );
    assert!(
        fused_at_end,
        "the new field was not re-adopted within the clock's max rejection time"
    );
    assert!(worst_after < 1.0, "error after re-adoption {worst_after:.3}°");
}

/// A BROAD-like IMU at 285 Hz (a good MEMS gyro: 0.01 rad/s per sample, accelerometer
/// 0.1 m/s², field 1 %) with a 3-axis magnetometer in a field of dip 60°.
fn broad_like_sim(seed: u64) -> Sim {
    let noise = Noise {
        gyr: 0.01,
        acc: 0.1,
        mag: 0.01,
    };
    let mut sim = Sim::new(seed, noise, MagMode::Mag3);
    sim.dt = 1.0 / 285.0;
    sim.field_ned = Vector3::new(0.5, 0.0, 0.866);
    sim
}

#[test]
fn fast_rotation_with_linear_acceleration_at_285_hz_is_tracked() {
    // GIVEN a BROAD-like IMU at 285 Hz (a good MEMS gyro: 0.01 rad/s per sample, accelerometer
    // 0.1 m/s²), a 3-axis magnetometer (dip 60°), the filter settled for 5 s
    let mut sim = broad_like_sim(8);
    sim.bias = Vector3::new(0.5, -0.3, 0.2) * DEG;
    let mut f = mekf();
    start(&mut f, &mut sim);
    drive(&mut f, &mut sim, 5.0, 0.0, |_| Vector3::zeros());
    // WHEN it is swung for 10 s at up to 6 rad/s while accelerating by up to 8 m/s²
    let steps = (10.0 / sim.dt) as usize;
    let mut worst: f64 = 0.0;
    let mut sum2 = 0.0;
    let t0 = sim.t;
    // the rate as a function of continuous time: the truth integrates it within each step
    let rate = |t: f64| {
        let t = t - t0;
        Vector3::new(
            4.0 * (2.1 * t).sin(),
            3.0 * (1.3 * t + 1.0).sin(),
            3.5 * (0.9 * t + 2.0).sin(),
        )
    };
    for k in 0..steps {
        let t = (k + 1) as f64 * sim.dt;
        let a = Vector3::new(
            8.0 * (3.0 * t).sin(),
            6.0 * (2.3 * t + 0.5).cos(),
            4.0 * (1.7 * t).sin(),
        );
        let est = f.update(&sim.step_continuous(rate, a));
        let e = error_deg(&est.q_body_to_world, &sim.q);
        worst = worst.max(e);
        sum2 += e * e;
    }
    let rmse = (sum2 / steps as f64).sqrt();
    // AND then rests for 10 s
    let (est, _) = drive(&mut f, &mut sim, 10.0, 0.0, |_| Vector3::zeros());
    let err = error_deg(&est.q_body_to_world, &sim.q);
    let h = f.health();
    println!(
        "swing: rmse {rmse:.3}°, worst {worst:.3}°, after rest {err:.3}°, gated acc {}",
        h.gated_acc
    );
    // THEN the error stays within 1.3× of the figures measured with the sub-stepped truth
    // (RMSE 1.46°, worst 1.79°, 0.18° after the rest) while swinging and recovers at rest
    assert!(rmse < 1.9, "rmse while swinging {rmse:.3}°");
    assert!(worst < 2.35, "worst error while swinging {worst:.3}°");
    assert!(err < 0.25, "error after 10 s at rest {err:.3}°");
}

#[test]
fn a_filter_started_40_deg_off_in_roll_converges() {
    // GIVEN a vehicle at rest, level, with a magnetometer, and a filter told it is rolled
    // 40° (a wrong start-up calibration; the heading it is given is taken as true, and the
    // field's direction is learned relative to it)
    let mut sim = Sim::new(9, Noise::FIXTURE, MagMode::Mag3);
    let mut f = mekf();
    f.initialize(
        UnitQuaternion::from_euler_angles(40.0 * DEG, 0.0, 0.0),
        Vector3::zeros(),
    );
    // WHEN 20 s pass
    let mut t_converged = None;
    let mut worst_total_after: f64 = 0.0;
    for k in 0..2000 {
        let est = f.update(&sim.step(Vector3::zeros()));
        let tilt = tilt_error_deg(&est.q_body_to_world, &sim.q);
        if tilt < 1.0 && t_converged.is_none() {
            t_converged = Some(k as f64 * sim.dt);
        } else if tilt >= 1.0 {
            t_converged = None;
        }
        if k >= 500 {
            worst_total_after = worst_total_after.max(error_deg(&est.q_body_to_world, &sim.q));
        }
    }
    println!(
        "started 40° off: tilt within 1° from t = {t_converged:?} s on, worst total error after 5 s {worst_total_after:.3}°"
    );
    // THEN the tilt is within 1° after at most 5 s and stays there, and the heading holds
    // (the gyro-only stretch of the first seconds leaves it within a few degrees)
    assert!(
        t_converged.is_some_and(|t| t <= 5.0),
        "tilt not within 1° after 5 s: {t_converged:?}"
    );
    assert!(worst_total_after < 4.0, "total error after 5 s {worst_total_after:.3}°");
}

/// Heading error (deg, signed) of `q_est` against `q_true`: the rotation about world down of `q_est ⊗ q_true⁻¹`.
fn heading_error_deg(q_est: &UnitQuaternion<f64>, q_true: &UnitQuaternion<f64>) -> f64 {
    let d = q_est * q_true.inverse();
    2.0 * (d.k / d.w).atan() / DEG
}

/// Swing in yaw (±170 °/s at 0.5 Hz) with some roll and pitch, at a dip of 60°, with
/// the magnetometer `delay_steps` samples (10 ms each) behind the gyro; returns the
/// filter and its heading RMSE (deg) over the last 30 of 60 s.
fn swing_with_delayed_magnetometer(delay_steps: usize, params: Params<f64>) -> (Mekf<f64>, f64) {
    let mut sim = Sim::new(11, Noise::FIXTURE, MagMode::Mag3);
    sim.field_ned = Vector3::new(0.5, 0.0, 0.866);
    sim.mag_delay_steps = delay_steps;
    let mut f = Mekf::new(params);
    start(&mut f, &mut sim);
    drive(&mut f, &mut sim, 5.0, 0.0, |_| Vector3::zeros());
    let swing = |t: f64| {
        let w = 2.0 * std::f64::consts::PI;
        Vector3::new(
            0.6 * (w * 0.3 * t).sin(),
            0.5 * (w * 0.23 * t).cos(),
            3.0 * (w * 0.5 * t).sin(),
        )
    };
    drive(&mut f, &mut sim, 30.0, 0.0, swing);
    let (mut sum, mut n) = (0.0, 0);
    for _ in 0..3000 {
        let est = f.update(&sim.step_continuous(swing, Vector3::zeros()));
        sum += heading_error_deg(&est.q_body_to_world, &sim.q).powi(2);
        n += 1;
    }
    (f, (sum / n as f64).sqrt())
}

#[test]
fn a_magnetometer_50_ms_behind_the_gyro_is_learned_and_compensated() {
    // GIVEN a vehicle swinging in yaw whose magnetometer reads the field of 50 ms ago
    // WHEN the MEKF runs with its delay estimate, and once with it off
    let (f, rmse) = swing_with_delayed_magnetometer(5, Params::default());
    let off = Params {
        mag_delay_std: 0.0,
        ..Params::default()
    };
    let (_, rmse_off) = swing_with_delayed_magnetometer(5, off);
    let (delay, std) = f.mag_delay();
    println!(
        "delay {:.2} ± {:.2} ms (true 50); heading RMSE {rmse:.3}° with the estimate, {rmse_off:.3}° without",
        delay * 1e3,
        std * 1e3
    );
    // THEN the delay is found within 2 ms, and the heading is better for it
    assert!((delay - 0.05).abs() < 0.002, "delay {delay:.4} s");
    assert!(
        rmse < 0.75 * rmse_off,
        "heading RMSE {rmse:.3}° vs {rmse_off:.3}° without"
    );
}

#[test]
fn a_magnetometer_on_time_gets_no_delay() {
    // GIVEN the same swing with a magnetometer sampled with the gyro
    let (f, _) = swing_with_delayed_magnetometer(0, Params::default());
    let (delay, _) = f.mag_delay();
    println!("delay {:.2} ms (true 0)", delay * 1e3);
    // THEN the estimate stays within 2 ms of zero
    assert!(delay.abs() < 0.002, "delay {delay:.4} s");
}

#[test]
fn zero_magnetometer_noise_parameters_at_rest_keep_the_state_finite() {
    // GIVEN a filter told its magnetometer is perfect and perfectly timed, at rest with
    // noiseless sensors (so the delay's sensitivity is zero and its innovation variance 0/0)
    let mut sim = Sim::new(12, Noise::NONE, MagMode::Mag3);
    let mut f = Mekf::new(Params {
        mag_noise_density: 0.0,
        mag_timing_std: 0.0,
        ..Params::default()
    });
    start(&mut f, &mut sim);
    // WHEN 5 s pass
    let (est, _) = drive(&mut f, &mut sim, 5.0, 0.0, |_| Vector3::zeros());
    // THEN everything stays finite, and the delay, which nothing showed, stays at its prior 0
    let (delay, std) = f.mag_delay();
    assert!(delay.is_finite() && std.is_finite(), "delay {delay} ± {std}");
    assert!(delay.abs() < 1e-6, "delay {delay}");
    assert!(est.q_body_to_world.coords.iter().all(|x| x.is_finite()), "{est:?}");
}

#[test]
fn a_filter_is_initialized_by_its_first_sample_and_a_compass_facing_south_is_read() {
    // GIVEN a level vehicle at rest facing 170° (nearly south: the compass reads x < 0) with a
    // 2-axis compass, and a filter that has seen no sample
    let mut sim = Sim::new(12, Noise::FIXTURE, MagMode::Compass2);
    sim.q = UnitQuaternion::from_euler_angles(0.0, 0.0, 170.0 * DEG);
    let mut f = mekf();
    assert!(!f.is_initialized(), "a new filter has no attitude yet");
    // WHEN its first sample arrives, and 10 s pass
    start(&mut f, &mut sim);
    assert!(f.is_initialized(), "the first sample (TRIAD) initializes the filter");
    let (est, worst_last_5s) = drive(&mut f, &mut sim, 10.0, 5.0, |_| Vector3::zeros());
    // THEN the heading is 170° within 1° (a reading pointing south is as usable as any)
    let heading = heading_deg(&est.q_body_to_world);
    println!("compass facing south: heading {heading:.3}° (true 170°), worst over the last 5 s {worst_last_5s:.3}°");
    assert!((heading - 170.0).abs() < 1.0, "heading {heading:.3}°");
    assert!(worst_last_5s < 1.0, "worst error {worst_last_5s:.3}°");
}

/// Inclination RMSE (deg) of a filter with `params` over 60 s of a hand-held translation at
/// 285 Hz: a slow turn while the body is shaken horizontally by ±4 m/s² at 1.5 Hz.
fn shaken_inclination_rmse(params: Params<f64>) -> f64 {
    let mut sim = broad_like_sim(21);
    let mut f = Mekf::new(params);
    start(&mut f, &mut sim);
    drive(&mut f, &mut sim, 5.0, 0.0, |_| Vector3::zeros());
    let t0 = sim.t;
    let rate = |t: f64| {
        let t = t - t0;
        Vector3::new(0.3 * (0.4 * t).sin(), 0.25 * (0.3 * t + 1.0).sin(), 0.3)
    };
    let steps = (60.0 / sim.dt) as usize;
    let mut sum2 = 0.0;
    for k in 0..steps {
        let t = (k + 1) as f64 * sim.dt;
        let w = 2.0 * std::f64::consts::PI * 1.5;
        let a = Vector3::new(4.0 * (w * t).sin(), 4.0 * (w * t + 1.0).cos(), 0.0);
        let est = f.update(&sim.step_continuous(rate, a));
        let e = tilt_error_deg(&est.q_body_to_world, &sim.q);
        sum2 += e * e;
    }
    (sum2 / steps as f64).sqrt()
}

#[test]
fn a_shaken_body_keeps_its_inclination_through_the_world_frame_low_pass() {
    // GIVEN a BROAD-like IMU shaken horizontally by ±4 m/s² (a fifth of the raw sample's tilt
    // would be 22°) while turning slowly
    // WHEN the default filter (low-pass of the specific force in the world frame) and one
    // fusing the raw sample (acc_lowpass_time = 0) run on the same motion
    let lowpassed = shaken_inclination_rmse(Params::default());
    let raw = shaken_inclination_rmse(Params {
        acc_lowpass_time: 0.0,
        ..Params::default()
    });
    println!("shaken: inclination RMSE {lowpassed:.3}° low-passed, {raw:.3}° raw");
    // THEN the low-pass keeps the inclination within 1.3× of its measured figure (0.171°; raw
    // 0.419°), and well below the raw sample's. (Over the first 20 s alone the two were 0.28° and
    // 0.34°: the bias learned at rest, at the gyro's own noise, holds the raw filter for a while.)
    assert!(lowpassed < 0.22, "low-passed {lowpassed:.3}°");
    assert!(lowpassed < 0.5 * raw, "low-passed {lowpassed:.3}° vs raw {raw:.3}°");
}

/// A filter settled for 10 s at rest, level, with a 3-axis magnetometer (field dip 60°) and a
/// good MEMS gyro (0.005 rad/s per sample), and its simulator (noise stream `seed`).
fn settled_with_dip_60(seed: u64) -> (Mekf<f64>, Sim) {
    settled_with_dip_60_using(seed, Params::default())
}

/// The attitude covariance `mekf` reports (body rotation) and its own `P`'s attitude block.
fn reported_and_p(f: &Mekf<f64>) -> (Matrix3<f64>, Matrix3<f64>) {
    (
        body_rotation_covariance(f),
        f.covariance().fixed_view::<3, 3>(0, 0).into_owned(),
    )
}

/// [`settled_with_dip_60`] with the given parameters.
fn settled_with_dip_60_using(seed: u64, params: Params<f64>) -> (Mekf<f64>, Sim) {
    let noise = Noise {
        gyr: 0.005,
        ..Noise::FIXTURE
    };
    let mut sim = Sim::new(seed, noise, MagMode::Mag3);
    sim.field_ned = Vector3::new(0.5, 0.0, 0.866);
    let mut f = Mekf::new(params);
    start(&mut f, &mut sim);
    drive(&mut f, &mut sim, 10.0, 0.0, |_| Vector3::zeros());
    (f, sim)
}

/// Run `seconds` at rest; returns (fraction of samples fused after the gates' transient of
/// five MAG_CURRENT_TIME, worst error in deg).
fn rest_and_count_fused(f: &mut Mekf<f64>, sim: &mut Sim, seconds: f64) -> (f64, f64) {
    let transient = (5.0 * hoverlab_flight::estimators::mekf::MAG_CURRENT_TIME / sim.dt).ceil() as usize;
    let steps = (seconds / sim.dt).round() as usize;
    let (mut fused, mut worst) = (0usize, 0.0f64);
    for k in 0..steps {
        let est = f.update(&sim.step(Vector3::zeros()));
        if k >= transient && !est.flags.mag_rejected {
            fused += 1;
        }
        worst = worst.max(error_deg(&est.q_body_to_world, &sim.q));
    }
    (fused as f64 / (steps - transient) as f64, worst)
}

#[test]
fn the_norm_gate_is_relative_to_the_horizontal_field() {
    // GIVEN a settled filter, field dip 60° (the horizontal field is half the norm, so the
    // norm gate of 20 % of the horizontal field is 10 % of the norm)
    for (scale, expect_fused) in [(1.15, false), (1.05, true)] {
        let (mut f, mut sim) = settled_with_dip_60(31);
        let gate = f.params().mag_norm_gate * 0.5;
        // WHEN the field's norm grows by `scale` (direction unchanged) for 5 s
        sim.field_ned *= scale;
        let gated_before = f.health().gated_mag;
        let (fused, worst) = rest_and_count_fused(&mut f, &mut sim, 5.0);
        let gated = f.health().gated_mag - gated_before;
        println!(
            "norm x{scale} (gate {:.0} % of the norm): {:.0} % fused, worst {worst:.3}°",
            gate * 100.0,
            fused * 100.0
        );
        // THEN a change beyond the gate is rejected throughout, one within it is fused
        if expect_fused {
            assert!(fused > 0.95, "norm x{scale}: only {:.1} % fused", fused * 100.0);
        } else {
            assert!(
                fused == 0.0,
                "norm x{scale}: {:.1} % fused beyond the gate",
                fused * 100.0
            );
            // AND the health counter counts every rejected sample (5 s at 100 Hz, less the transient)
            assert!((480..=500).contains(&gated), "gated_mag grew by {gated}");
        }
    }
}

#[test]
fn a_field_turned_about_the_vertical_is_held_off_by_the_innovation_gate() {
    // GIVEN a settled filter
    let (mut f, mut sim) = settled_with_dip_60(31);
    let gate_time = f.params().mag_innovation_gate_time;
    // WHEN a disturbance turns the field 60° about the vertical (norm and dip unchanged: the norm
    // and dip gates cannot see it) for 1.5 s, less than the innovation gate's time limit. (The
    // gate is 4σ of the innovation, whose noise is the magnetometer's white-equivalent density:
    // σ = 8° at this dip, so a turn of 30° passes it and pulls the heading by 10° in 1.5 s.)
    let earth = sim.field_ned;
    sim.field_ned = UnitQuaternion::from_euler_angles(0.0, 0.0, 60.0 * DEG) * earth;
    let (fused, worst) = rest_and_count_fused(&mut f, &mut sim, 0.75 * gate_time);
    sim.field_ned = earth;
    let (_, worst_after) = rest_and_count_fused(&mut f, &mut sim, 2.0);
    println!(
        "field turned 60°: {:.1} % fused, worst error {worst:.3}°, then {worst_after:.3}°",
        fused * 100.0
    );
    // THEN none of it is fused and the heading holds (1.3× the error measured, 0.33° / 0.42°)
    assert!(fused == 0.0, "{:.1} % of the turned field fused", fused * 100.0);
    assert!(
        worst < 0.55 && worst_after < 0.55,
        "worst error {worst:.3}° / {worst_after:.3}°"
    );
}

#[test]
fn a_new_field_is_adopted_while_the_body_turns_faster_than_20_deg_per_s_only() {
    // GIVEN a settled filter
    for (rate_deg_s, expect_adopted) in [(30.0, true), (10.0, false)] {
        let (mut f, mut sim) = settled_with_dip_60(31);
        let new_time = f.params().mag_new_time;
        // WHEN the body moves to a place whose field is 1.5× stronger and 30° east, and turns
        // about the vertical at `rate_deg_s` for mag_new_time + 5 s (far less than the 60 s
        // after which any consistent field is adopted)
        sim.field_ned = UnitQuaternion::from_euler_angles(0.0, 0.0, 30.0 * DEG) * sim.field_ned * 1.5;
        let w = Vector3::new(0.0, 0.0, rate_deg_s * DEG);
        let (est, _) = drive(&mut f, &mut sim, new_time + 5.0, 0.0, |_| w);
        let adopted = f.health().mag_readoptions;
        println!(
            "turning at {rate_deg_s} °/s: {adopted} re-adoptions, mag rejected at the end {}",
            est.flags.mag_rejected
        );
        // THEN turning faster than MAG_NEW_MIN_RATE (20 °/s) the field is adopted and fused
        // again; turning slower it is not (a field seen from one attitude may move with the body)
        if expect_adopted {
            assert!(
                adopted >= 1 && !est.flags.mag_rejected,
                "not adopted at {rate_deg_s} °/s"
            );
        } else {
            assert!(adopted == 0 && est.flags.mag_rejected, "adopted at {rate_deg_s} °/s");
        }
    }
}

#[test]
fn the_magnetic_reference_reports_norm_dip_and_disturbance() {
    // GIVEN a filter that has seen no field: no reference
    assert_eq!(mekf().mag_reference(), None);
    // WHEN it has settled 10 s in a field of norm 1 and dip 60°
    let (mut f, mut sim) = settled_with_dip_60(31);
    // THEN the reference is that field's, undisturbed
    let (norm, dip, disturbed) = f.mag_reference().expect("a reference after 10 s in a field");
    println!(
        "reference: norm {norm:.4}, dip {:.3}°, disturbed {disturbed}",
        dip / DEG
    );
    assert!((norm - 1.0).abs() < 0.02 && (dip / DEG - 60.0).abs() < 1.0 && !disturbed);
    // WHEN the norm grows 15 % (beyond the gate): the field counts as disturbed
    sim.field_ned *= 1.15;
    drive(&mut f, &mut sim, 1.0, 0.0, |_| Vector3::zeros());
    assert!(f.mag_reference().is_some_and(|r| r.2), "{:?}", f.mag_reference());
    // WHEN the body turns at 30 °/s in it until it is adopted: from the sample that adopts it the
    // field is the reference and not disturbed
    let w = Vector3::new(0.0, 0.0, 30.0 * DEG);
    let steps = ((f.params().mag_new_time + 5.0) / sim.dt).round() as usize;
    let adopted_at = (0..steps).find(|_| {
        f.update(&sim.step(w));
        f.health().mag_readoptions > 0
    });
    assert!(adopted_at.is_some(), "the field was not adopted");
    let (norm, _, disturbed) = f.mag_reference().unwrap();
    assert!(
        !disturbed && (norm - 1.15).abs() < 0.03,
        "after adoption: norm {norm}, disturbed {disturbed}"
    );
}

#[test]
fn the_heading_stays_observable_for_the_rejection_and_learning_times_after_the_last_field() {
    // GIVEN a filter whose heading window is mag_max_rejection_time + mag_ref_learn_time = 2 + 1 s,
    // settled 3 s at rest, level, with a field
    let mut f = Mekf::new(Params {
        mag_max_rejection_time: 2.0,
        mag_ref_learn_time: 1.0,
        ..Params::default()
    });
    let dt = 0.01;
    let level = Vector3::new(0.0, 0.0, -9.81);
    let with_mag = ImuSample::new(dt, Vector3::zeros(), level).with_mag(MagReading::Mag3(Vector3::new(0.4, 0.0, 0.8)));
    let without = ImuSample::new(dt, Vector3::zeros(), level);
    for _ in 0..300 {
        f.update(&with_mag);
    }
    assert!(f.estimate().heading_observable, "with a field");
    // WHEN the field is gone: THEN the heading is observable 2.5 s on, and not 3.5 s on
    for _ in 0..250 {
        f.update(&without);
    }
    assert!(f.estimate().heading_observable, "2.5 s after the last field");
    for _ in 0..100 {
        f.update(&without);
    }
    assert!(!f.estimate().heading_observable, "3.5 s after the last field");
}

#[test]
fn the_gyro_noise_density_is_measured_at_rest() {
    // GIVEN a filter tuned for a gyro density of 0.005 rad/s/√Hz (Params' default), WHEN it rests
    // 10 s on a gyro of white noise 0.005 rad/s per sample at 100 Hz
    let (f, sim) = settled_with_dip_60(31);
    // THEN it flies the density it measured, σ √dt = 5e-4 rad/s/√Hz (within the ±25 % that 10 s
    // of a variance estimate and the rest window's edges allow)
    let want = 0.005 * sim.dt.sqrt();
    let got = f.gyr_noise_density();
    println!("gyro noise density in use {got:.3e} rad/s/√Hz, true {want:.3e}");
    assert!((got / want - 1.0).abs() < 0.25, "{got:e} vs {want:e}");
}

/// A BROAD-like body (285 Hz, dip 60°, unit field) settled 5 s at rest, then carrying a magnet
/// whose field `offset` (body frame) adds to the earth's while it tumbles about all three axes
/// for `seconds` (up to 2 rad/s); returns the filter, its simulator and the heading RMSE (deg)
/// over the last half of the tumble.
fn tumble_with_hard_iron(offset: Vector3<f64>, params: Params<f64>, seconds: f64) -> (Mekf<f64>, Sim, f64) {
    let mut sim = broad_like_sim(21);
    sim.bias = Vector3::new(0.3, -0.2, 0.4) * DEG;
    let mut f = Mekf::new(params);
    start(&mut f, &mut sim);
    drive(&mut f, &mut sim, 5.0, 0.0, |_| Vector3::zeros());
    sim.hard_iron = offset;
    let rmse = tumble(&mut f, &mut sim, seconds);
    (f, sim, rmse)
}

/// Tumble `sim` for `seconds` (rates up to 2 rad/s about every axis); the heading RMSE (deg)
/// over the last half.
fn tumble(f: &mut Mekf<f64>, sim: &mut Sim, seconds: f64) -> f64 {
    let rate = |t: f64| {
        Vector3::new(
            1.5 * (0.7 * t).sin(),
            1.2 * (0.5 * t + 1.0).sin(),
            2.0 * (0.3 * t + 2.0).sin(),
        )
    };
    let steps = (seconds / sim.dt) as usize;
    let (mut sum, mut n) = (0.0, 0);
    for k in 0..steps {
        let est = f.update(&sim.step_continuous(rate, Vector3::zeros()));
        if k >= steps / 2 {
            sum += heading_error_deg(&est.q_body_to_world, &sim.q).powi(2);
            n += 1;
        }
    }
    (sum / n as f64).sqrt()
}

#[test]
fn a_magnet_carried_by_the_body_is_estimated_and_taken_off_the_reading() {
    // GIVEN a tumbling body that carries a magnet: a body-fixed field of 0.3 of the earth's,
    // which turns the horizontal field by up to 37° and moves the norm past the norm gate
    // (0.2 of the horizontal field) at most attitudes but not all
    let offset = Vector3::new(0.1, -0.12, 0.25);
    // WHEN the filter runs 60 s with the hard-iron estimate, and again without it
    let (f, _, with) = tumble_with_hard_iron(offset, Params::default(), 60.0);
    let without = Params {
        mag_hard_iron: false,
        ..Params::default()
    };
    let (g, _, no) = tumble_with_hard_iron(offset, without, 60.0);
    let (b, active, corrected_s, _) = f.hard_iron();
    println!(
        "hard iron: estimate {b:?} (true {offset:?}), corrected {corrected_s:.1} s; heading RMSE {with:.3}° (without: {no:.3}°)"
    );
    // THEN the estimate is the magnet's field within 3 % of the earth's, it is being taken off,
    // and the heading stays within 1° RMS over the last 30 s; without the estimate the fields
    // that slip through the gates pull the heading by more
    assert!(active, "offset not corrected");
    assert!(
        f.estimate().flags.mag_hard_iron,
        "the last reading's correction is not flagged"
    );
    assert!((b - offset).norm() < 0.03, "estimate {b:?}, true {offset:?}");
    assert!(corrected_s > 40.0, "corrected for {corrected_s:.1} s of 60");
    assert!(with < 1.0, "heading RMSE {with:.3}° with the hard-iron estimate");
    assert!(no > 2.0 * with, "heading RMSE {no:.3}° without, {with:.3}° with");
    assert_eq!(g.hard_iron().2, 0.0, "the disabled estimate corrected something");
}

#[test]
fn a_magnet_taken_off_stops_being_corrected() {
    // GIVEN the tumbling body of the previous test, its magnet's field corrected after 60 s
    let offset = Vector3::new(0.1, -0.12, 0.25);
    let (mut f, mut sim, _) = tumble_with_hard_iron(offset, Params::default(), 60.0);
    assert!(f.hard_iron().1);
    // WHEN the magnet is taken off and the body tumbles 60 s more
    sim.hard_iron = Vector3::zeros();
    let rmse = tumble(&mut f, &mut sim, 60.0);
    let (b, active, _, _) = f.hard_iron();
    println!("after the magnet is taken off: estimate {b:?}, corrected {active}, heading RMSE {rmse:.3}°");
    // THEN the offset is no longer corrected and the heading is back within 1° RMS
    assert!(!active, "a stale offset {b:?} is still taken off");
    assert!(!f.estimate().flags.mag_hard_iron, "a reading is flagged as corrected");
    assert!(rmse < 1.0, "heading RMSE {rmse:.3}° over the last 30 s");
}

#[test]
fn a_magnet_taken_off_slowly_at_rest_stops_being_corrected() {
    // GIVEN the tumbling body of the previous tests, its magnet's field corrected after 60 s,
    // then at rest for 2 s
    let offset = Vector3::new(0.1, -0.12, 0.25);
    let (mut f, mut sim, _) = tumble_with_hard_iron(offset, Params::default(), 60.0);
    drive(&mut f, &mut sim, 2.0, 0.0, |_| Vector3::zeros());
    assert!(f.hard_iron().1, "corrected before the magnet is taken off");
    // WHEN the magnet is taken off over 3 s with the body still (no window of the gyro's test
    // holds a turn: each sees only the offset's own change, 1/12 of it), then 5 s at rest
    let steps = (3.0 / sim.dt).round() as usize;
    for k in 1..=steps {
        sim.hard_iron = offset * (1.0 - k as f64 / steps as f64);
        let s = sim.step_continuous(|_| Vector3::zeros(), Vector3::zeros());
        f.update(&s);
    }
    let (last, _) = drive(&mut f, &mut sim, 5.0, 0.0, |_| Vector3::zeros());
    let (b, active, _, _) = f.hard_iron();
    println!("after the magnet is taken off at rest: estimate {b:?}, corrected {active}");
    // THEN the raw reading has the field's norm and the corrected one has not: the correction
    // ends, and the field is fused again
    assert!(!active, "a stale offset {b:?} is still taken off");
    assert!(!last.flags.mag_rejected, "the earth's field is refused");
    assert!(heading_error_deg(&last.q_body_to_world, &sim.q) < 1.0);
}

#[test]
fn a_body_without_a_magnet_gets_no_hard_iron_correction() {
    // GIVEN the tumbling body of the previous tests without a magnet
    // WHEN the filter runs 60 s
    let (f, _, rmse) = tumble_with_hard_iron(Vector3::zeros(), Params::default(), 60.0);
    let (b, _, corrected_s, _) = f.hard_iron();
    println!("no magnet: estimate {b:?}, corrected {corrected_s:.1} s, heading RMSE {rmse:.3}°");
    // THEN nothing is taken off the reading (the estimate is noise, below the norm gate's tolerance)
    assert_eq!(corrected_s, 0.0, "an offset {b:?} was corrected");
    assert!(b.norm() < 0.03, "estimate {b:?} of a zero offset");
}

/// Rest `seconds` while the field turns about the vertical from `from_deg` to `to_deg` (degrees
/// east, linearly over `ramp_s`, then held; norm and dip unchanged); returns the worst error (deg).
fn rest_in_turning_field(
    f: &mut Mekf<f64>,
    sim: &mut Sim,
    from_deg: f64,
    to_deg: f64,
    ramp_s: f64,
    seconds: f64,
) -> f64 {
    let earth = Vector3::new(0.5, 0.0, 0.866);
    let steps = (seconds / sim.dt).round() as usize;
    let mut worst: f64 = 0.0;
    for k in 0..steps {
        let x = (k as f64 * sim.dt / ramp_s).min(1.0);
        let turn = from_deg + (to_deg - from_deg) * x;
        sim.field_ned = UnitQuaternion::from_euler_angles(0.0, 0.0, turn * DEG) * earth;
        let est = f.update(&sim.step(Vector3::zeros()));
        worst = worst.max(error_deg(&est.q_body_to_world, &sim.q));
    }
    worst
}

#[test]
fn a_field_that_turns_slowly_about_the_vertical_is_held_off_by_the_mean_innovation_gate() {
    // GIVEN a settled filter, with the mean-innovation gate (default) and without it (its
    // low-pass so slow that the mean never moves)
    for (mean_time, gated) in [(Params::<f64>::default().mag_innovation_mean_time, true), (1e9, false)] {
        let (f0, mut sim) = settled_with_dip_60(31);
        let mut f = Mekf::new(Params {
            mag_innovation_mean_time: mean_time,
            ..Params::default()
        });
        f.initialize(f0.estimate().q_body_to_world, f0.estimate().gyro_bias.unwrap());
        let _ = rest_in_turning_field(&mut f, &mut sim, 0.0, 0.0, 1.0, 10.0);
        // WHEN a disturbance turns the field 30° east over 3 s (10 °/s; norm and dip unchanged, so
        // the norm and dip gates cannot see it; one reading's innovation σ is 8° at this dip, so
        // the reading gate passes every step of it) and holds it 20 s, then it goes back
        let worst = rest_in_turning_field(&mut f, &mut sim, 0.0, 30.0, 3.0, 23.0);
        let worst_after = rest_in_turning_field(&mut f, &mut sim, 30.0, 0.0, 3.0, 10.0);
        println!("mean time {mean_time} s: worst error {worst:.2}° in the turned field, {worst_after:.2}° after");
        if gated {
            // THEN the heading holds: the gyro saw no turn, and over a second the field's turn
            // stands out from its noise (the mean's σ is about 1°)
            assert!(
                worst < 3.0 && worst_after < 3.0,
                "worst error {worst:.2}° / {worst_after:.2}°"
            );
        } else {
            // (without it the heading follows the field: the scenario tests the gate)
            assert!(worst > 10.0, "without the mean gate the heading held ({worst:.2}°)");
        }
    }
}

#[test]
fn back_in_the_home_field_the_heading_returns_to_its_north() {
    // GIVEN a settled filter in the home field (norm 1, dip 60°)
    let (mut f, mut sim) = settled_with_dip_60(31);
    let home = sim.field_ned;
    let turn = Vector3::new(0.0, 0.0, 30.0 * DEG);
    // WHEN the body moves to a place whose field is 1.5× stronger and 60° east and turns there at
    // 30 °/s, with a gyro bias of 0.5 °/s about the vertical the filter has not learned, until
    // the new field is adopted: the heading drifted with the gyro while the field was refused,
    // and the new reference keeps that error (its heading is taken from the estimate)
    sim.field_ned = UnitQuaternion::from_euler_angles(0.0, 0.0, 60.0 * DEG) * home * 1.5;
    sim.bias = Vector3::new(0.0, 0.0, 0.5 * DEG);
    let new_time = f.params().mag_new_time;
    drive(&mut f, &mut sim, new_time + 5.0, 0.0, |_| turn);
    assert!(f.health().mag_readoptions >= 1, "the new field was not adopted");
    sim.bias = Vector3::zeros();
    let (_, locked) = drive(&mut f, &mut sim, 10.0, 1.0, |_| turn);
    // AND it comes back to the home field, still turning
    sim.field_ned = home;
    let wait = f.params().mag_max_rejection_time + 15.0;
    let (est, back) = drive(&mut f, &mut sim, wait, 1.0, |_| turn);
    println!(
        "error in the new field {locked:.2}°, back home {back:.2}° ({} re-adoptions)",
        f.health().mag_readoptions
    );
    // THEN the home field is re-adopted with the north it defined, and the heading error the new
    // reference had locked in is corrected (within the mean gate's time limit: the filter's own
    // variance does not explain the error, so it waits as for any disturbance)
    assert!(
        locked > 5.0,
        "the scenario should lock a heading error in ({locked:.2}°)"
    );
    assert!(!est.flags.mag_rejected && back < 1.5, "back home: error {back:.2}°");
}

/// Mean 3-dof NEES of the body-rotation error `Log(q̂⁻¹ q)` against the covariance `cov`.
fn nees(q_est: &UnitQuaternion<f64>, q_true: &UnitQuaternion<f64>, cov: &nalgebra::Matrix3<f64>) -> f64 {
    let e = (q_est.inverse() * q_true).scaled_axis();
    cov.cholesky().map_or(f64::INFINITY, |c| e.dot(&c.solve(&e)))
}

#[test]
fn a_field_whose_direction_wanders_widens_the_reported_heading_sigma() {
    // GIVEN a settled filter whose field turns about the vertical as a room's does along a path:
    // ±4° (2.8° RMS) over a 20-s cycle, norm and dip unchanged, slow enough to pass every gate
    let (mut f, mut sim) = settled_with_dip_60(41);
    let earth = sim.field_ned;
    let (mut reported, mut from_p, mut n) = (0.0, 0.0, 0usize);
    let mut widest = 0.0f64;
    // WHEN the body turns slowly (so that the heading is not frozen by rest) for 200 s
    for k in 0..20_000 {
        let t = k as f64 * sim.dt;
        let wander = 4.0 * DEG * (2.0 * std::f64::consts::PI * t / 20.0).sin();
        sim.field_ned = UnitQuaternion::from_euler_angles(0.0, 0.0, wander) * earth;
        let est = f.update(&sim.step(Vector3::new(0.0, 0.0, 0.1 * (0.3 * t).sin())));
        if t >= 100.0 {
            let (cov, p) = reported_and_p(&f);
            let std = est.attitude_std.unwrap_or_default();
            for i in 0..3 {
                assert!(
                    (std[i] * std[i] - cov[(i, i)]).abs() <= 1e-12 * cov[(i, i)],
                    "attitude_std² {} against the covariance's diagonal {}",
                    std[i] * std[i],
                    cov[(i, i)]
                );
            }
            reported += nees(&est.q_body_to_world, &sim.q, &cov);
            from_p += nees(&est.q_body_to_world, &sim.q, &p);
            n += 1;
            widest = widest.max(std.z / DEG);
        }
    }
    let (reported, from_p) = (reported / n as f64, from_p / n as f64);
    println!("wandering field: mean NEES {reported:.2} reported, {from_p:.2} from P alone; widest yaw σ {widest:.2}°");
    // THEN P alone is overconfident (a consistent filter's mean NEES is 3), the reported
    // covariance, which adds the innovations' excess about world down, is within a factor of two
    // (and `attitude_std` is the root of its diagonal, checked above at every sample)
    assert!(from_p > 6.0, "P alone: mean NEES {from_p:.2}");
    assert!((1.5..=6.0).contains(&reported), "reported: mean NEES {reported:.2}");
}

#[test]
fn a_uniform_field_adds_nothing_to_the_reported_covariance() {
    // the field error's floor off: this checks the innovations' excess alone (the floor: below)
    let params = Params {
        mag_field_error: 0.0,
        ..Params::default()
    };
    for seed in 43..63 {
        // GIVEN a settled filter in a uniform field, WHEN the body turns slowly for 100 s
        let (mut f, mut sim) = settled_with_dip_60_using(seed, params);
        let mut largest = 0.0f64;
        for k in 0..10_000 {
            let t = k as f64 * sim.dt;
            f.update(&sim.step(Vector3::new(0.0, 0.0, 0.1 * (0.3 * t).sin())));
            let (cov, p) = reported_and_p(&f);
            largest = largest.max((cov - p).abs().max());
        }
        // THEN the innovations are what the model expects: the reported covariance is P
        assert_eq!(
            largest, 0.0,
            "seed {seed}: the reported covariance differs from P by {largest:e}"
        );
    }
}

/// The reported heading variance has the field error's floor (crate docs, "Consistency"): a
/// field error of `ε` of the field across a horizontal field of `cos dip` of it turns the heading
/// by `ε / cos dip`, which the filter, following the field, sees in no innovation.
#[test]
fn the_reported_heading_variance_is_at_least_the_field_errors() {
    for seed in 43..48 {
        // GIVEN a settled filter in a uniform field that dips 60°, WHEN the body turns slowly
        let (mut f, mut sim) = settled_with_dip_60(seed);
        let eps = Params::<f64>::default().mag_field_error;
        let floor = (eps / 60f64.to_radians().cos()).powi(2);
        for k in 0..3000 {
            let t = k as f64 * sim.dt;
            let est = f.update(&sim.step(Vector3::new(0.0, 0.0, 0.1 * (0.3 * t).sin())));
            let (cov, p) = reported_and_p(&f);
            // world down in the body frame
            let u = est.q_body_to_world.inverse_transform_vector(&Vector3::z());
            let (reported, in_p) = ((cov * u).dot(&u), (p * u).dot(&u));
            // THEN P holds less than the floor about world down (a settled heading in a uniform
            // field), and the reported variance is the floor, to the learned dip's precision
            // (the reference's dip is learned from the readings: within a degree, 3 % of cos² dip)
            assert!(
                in_p < 0.5 * floor,
                "seed {seed}: P's heading variance {in_p:e} against {floor:e}"
            );
            assert!(
                (reported / floor - 1.0).abs() < 0.05,
                "seed {seed}, t {t:.2} s: reported heading variance {reported:e}, floor {floor:e}"
            );
            // and it adds about world down only: the tilt's variances are P's
            let (e1, e2) = (
                u.cross(&Vector3::x()).normalize(),
                u.cross(&u.cross(&Vector3::x())).normalize(),
            );
            for e in [e1, e2] {
                let (r, q) = ((cov * e).dot(&e), (p * e).dot(&e));
                assert!(
                    (r - q).abs() <= 1e-9 * q + 1e-4 * floor,
                    "seed {seed}: tilt variance {r:e} against P's {q:e}"
                );
            }
        }
    }
}
