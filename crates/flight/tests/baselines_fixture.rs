//! The baselines (Madgwick, Mahony) on the synthetic fixtures: accuracy with and
//! without magnetometer, f32/f64 parity, snapshot/continue.

mod common;

use common::{MagMode, clean, max_gap_deg, noisy, rmse_deg, run};
use hoverlab_flight::estimators::{madgwick, mahony};
use hoverlab_flight::{AttitudeEstimate, AttitudeEstimator};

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
