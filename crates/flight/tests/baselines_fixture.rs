//! The baselines (Madgwick, Mahony) on the synthetic fixtures: accuracy with and
//! without magnetometer, f32/f64 parity, snapshot/continue; their first sample and one
//! Mahony step in closed form.

mod common;

use common::{MagMode, clean, max_gap_deg, noisy, rmse_deg, run};
use hoverlab_flight::estimators::{madgwick, mahony, mekf};
use hoverlab_flight::{AttitudeEstimate, AttitudeEstimator, ImuSample, MagReading};
use nalgebra::{UnitQuaternion, Vector3};

fn madgwick64() -> madgwick::Madgwick<f64> {
    madgwick::Madgwick::new(madgwick::Params::default())
}
fn mahony64() -> mahony::Mahony<f64> {
    mahony::Mahony::new(mahony::Params::default())
}

/// Target of issue #4 on the clean file: total RMSE ≤ 0.5° over all samples.
#[test]
fn madgwick_and_mahony_on_the_clean_fixture_are_within_0_5_deg() {
    let rows = clean();
    let m = rmse_deg(&run(&mut madgwick64(), &rows, MagMode::Mag3), &rows, 0.0);
    let h = rmse_deg(&run(&mut mahony64(), &rows, MagMode::Mag3), &rows, 0.0);
    println!("clean rmse: madgwick {m:.4}°, mahony {h:.4}°");
    assert!(m <= 0.5, "madgwick clean total RMSE {m:.4}°");
    assert!(h <= 0.5, "mahony clean total RMSE {h:.4}°");
}

/// Tilt error (deg) of each estimate: the angle between the true and estimated down directions.
fn tilt_errors(est: &[AttitudeEstimate<f64>], rows: &[common::Row]) -> Vec<f64> {
    est.iter()
        .zip(rows)
        .map(|(e, r)| {
            let z = nalgebra::Vector3::z();
            e.q_body_to_world
                .inverse_transform_vector(&z)
                .angle(&r.q_true.inverse_transform_vector(&z))
                .to_degrees()
        })
        .collect()
}

/// Without a magnetometer the clean file's tilt is still tracked (heading is gyro-only: exact on clean data).
#[test]
fn baselines_without_magnetometer_track_the_clean_tilt() {
    let rows = clean();
    for (name, est) in [
        ("madgwick", run(&mut madgwick64(), &rows, MagMode::None)),
        ("mahony", run(&mut mahony64(), &rows, MagMode::None)),
    ] {
        let worst = tilt_errors(&est, &rows).into_iter().fold(0.0, f64::max);
        let total = rmse_deg(&est, &rows, 0.0);
        println!("{name} clean, no mag: worst tilt {worst:.4}°, total rmse {total:.4}°");
        assert!(worst < 0.5, "{name} worst tilt error {worst:.4}° without magnetometer");
        assert!(
            est.iter().all(|e| !e.heading_observable),
            "{name} claims an observable heading"
        );
    }
}

/// On the noisy file the baselines are usable (not a target: reported to compare with the MEKF).
#[test]
fn baselines_on_the_noisy_fixture_stay_within_2_deg() {
    let rows = noisy();
    for mode in [MagMode::Mag3, MagMode::Compass2] {
        let m = rmse_deg(&run(&mut madgwick64(), &rows, mode), &rows, 5.0);
        let h = rmse_deg(&run(&mut mahony64(), &rows, mode), &rows, 5.0);
        println!("noisy rmse ({mode:?}, skip 5 s): madgwick {m:.4}°, mahony {h:.4}°");
        assert!(m <= 2.0, "madgwick noisy total RMSE {m:.4}° ({mode:?})");
        assert!(h <= 2.0, "mahony noisy total RMSE {h:.4}° ({mode:?})");
    }
}

/// f32 and f64 runs of the same data stay within 0.05° of each other.
#[test]
fn baselines_f32_and_f64_agree_within_0_05_deg() {
    let rows = noisy();
    for mode in [MagMode::Mag3, MagMode::Compass2, MagMode::None] {
        let a = run(&mut madgwick64(), &rows, mode);
        let b = run(
            &mut madgwick::Madgwick::new(madgwick::Params::<f32>::default()),
            &rows,
            mode,
        );
        let gap_m = max_gap_deg(&a, &b);
        let a = run(&mut mahony64(), &rows, mode);
        let b = run(&mut mahony::Mahony::new(mahony::Params::<f32>::default()), &rows, mode);
        let gap_h = max_gap_deg(&a, &b);
        println!("f32 vs f64 ({mode:?}): madgwick {gap_m:.5}°, mahony {gap_h:.5}°");
        assert!(gap_m <= 0.05, "madgwick f32 vs f64 gap {gap_m:.5}° ({mode:?})");
        assert!(gap_h <= 0.05, "mahony f32 vs f64 gap {gap_h:.5}° ({mode:?})");
    }
}

fn snapshot_continues<E: AttitudeEstimator<f64> + Clone>(mut f: E) {
    let rows = noisy();
    let full = run(&mut f.clone(), &rows, MagMode::Mag3);
    run(&mut f, &rows[..3000], MagMode::Mag3);
    let mut snap = f.clone();
    let rest = run(&mut snap, &rows[3000..], MagMode::Mag3);
    assert_eq!(
        &full[3000..],
        &rest[..],
        "{}: snapshot diverged from the unbroken run",
        f.name()
    );
    f.reset();
    assert_eq!(
        run(&mut f, &rows, MagMode::Mag3).last(),
        full.last(),
        "{}: reset differs from new",
        f.name()
    );
}

/// A clone is a snapshot: continuing from it equals the unbroken run; `reset()` equals a new filter.
#[test]
fn baselines_snapshot_then_continue_is_one_unbroken_run() {
    snapshot_continues(madgwick64());
    snapshot_continues(mahony64());
}

/// The first usable sample starts Madgwick, Mahony and the MEKF from the accelerometer and compass: it
/// flags the accelerometer as used and the magnetometer as not fused (its field set the heading;
/// nothing was fused against a prior). A first sample without a usable accelerometer starts
/// nothing and flags the accelerometer as rejected.
#[test]
fn the_first_usable_sample_starts_the_self_starting_filters_and_says_what_it_used() {
    let q = UnitQuaternion::from_euler_angles(0.2, -0.1, 0.7);
    let acc = q.inverse() * Vector3::new(0.0, 0.0, -9.81);
    let mag = MagReading::Mag3(q.inverse() * Vector3::new(0.4, 0.0, 0.3));
    let filters: Vec<Box<dyn AttitudeEstimator<f64>>> = vec![
        Box::new(madgwick64()),
        Box::new(mahony64()),
        Box::new(mekf::Mekf::new(mekf::Params::default())),
    ];
    for mut f in filters {
        let name = f.name();
        let e = f.update(&ImuSample::new(0.01, Vector3::zeros(), Vector3::zeros()).with_mag(mag));
        assert!(
            e.flags.acc_rejected && e.flags.mag_rejected,
            "{name}, no accelerometer: {:?}",
            e.flags
        );
        let e = f.update(&ImuSample::new(0.01, Vector3::zeros(), acc).with_mag(mag));
        assert!(
            !e.flags.acc_rejected && e.flags.mag_rejected,
            "{name}, first usable sample: {:?}",
            e.flags
        );
        let err = e.q_body_to_world.angle_to(&q).to_degrees();
        assert!(err < 1e-6, "{name}: started {err}° from the attitude the sensors give");
    }
}

/// One Mahony step from the identity with the gyro at zero and gravity seen tilted by `a` about
/// body y (Mahony et al. 2008, eq. 32 with their notation): `ω_mes = k_a (v × v̂)`,
/// `v = −acc/|acc| = (sin a, 0, cos a)`, `v̂ = e_z`, so `ω_mes = −k_a sin a e_y`; then
/// `b̂ ← b̂ − K_i ω_mes dt` and `q ← q ⊗ exp(K_p ω_mes dt)`. Gains away from 1 so that each
/// one's place in the formula shows.
#[test]
fn one_mahony_step_is_its_closed_form() {
    let p = mahony::Params {
        kp: 1.5,
        ki: 0.3,
        acc_weight: 2.0,
        ..mahony::Params::default()
    };
    let mut f = mahony::Mahony::new(p);
    f.initialize(UnitQuaternion::identity(), Vector3::zeros());
    let (a, dt) = (0.1f64, 0.01);
    let acc = -9.81 * Vector3::new(a.sin(), 0.0, a.cos());
    let e = f.update(&ImuSample::new(dt, Vector3::zeros(), acc));
    let w_mes = Vector3::new(0.0, -2.0 * a.sin(), 0.0);
    let want_q = UnitQuaternion::from_scaled_axis(w_mes * (1.5 * dt));
    let want_b = -w_mes * (0.3 * dt);
    assert!(
        e.q_body_to_world.angle_to(&want_q) < 1e-12,
        "{:?} vs {want_q:?}",
        e.q_body_to_world
    );
    let b = e.gyro_bias.expect("Mahony estimates a bias");
    assert!((b - want_b).norm() < 1e-15, "{b:?} vs {want_b:?}");

    // the field alone (no accelerometer), seen turned by `c` about the vertical: with
    // m = (cos c, sin c, 0) and the reference it builds, m̂ = e_x, ω_mes = k_m (m × m̂) = −k_m sin c e_z
    let p = mahony::Params { mag_weight: 3.0, ..p };
    let mut f = mahony::Mahony::new(p);
    f.initialize(UnitQuaternion::identity(), Vector3::zeros());
    let c = 0.2f64;
    let mag = MagReading::Mag3(0.5 * Vector3::new(c.cos(), c.sin(), 0.0));
    let e = f.update(&ImuSample::new(dt, Vector3::zeros(), Vector3::zeros()).with_mag(mag));
    let w_mes = Vector3::new(0.0, 0.0, -3.0 * c.sin());
    let want_q = UnitQuaternion::from_scaled_axis(w_mes * (1.5 * dt));
    assert!(
        e.q_body_to_world.angle_to(&want_q) < 1e-12,
        "{:?} vs {want_q:?}",
        e.q_body_to_world
    );
    let b = e.gyro_bias.expect("Mahony estimates a bias");
    assert!((b + w_mes * (0.3 * dt)).norm() < 1e-15, "{b:?}");
}
