//! The MEKF on the synthetic fixtures: accuracy, f32/f64 parity, snapshot/continue.

mod common;

use common::{MagMode, clean, max_gap_deg, noisy, rmse_deg, run, sample};
use hoverlab_flight::AttitudeEstimator;
use hoverlab_flight::estimators::mekf::{Mekf, Params};

/// Target of issue #4 on the clean file: total RMSE ≤ 0.3° over all samples.
#[test]
fn mekf_on_the_clean_fixture_is_within_0_3_deg() {
    let rows = clean();
    let mut f = Mekf::new(Params::<f64>::default());
    let est = run(&mut f, &rows, MagMode::Mag3);
    let rmse = rmse_deg(&est, &rows, 0.0);
    println!("mekf clean rmse {rmse:.4}°");
    assert!(rmse <= 0.3, "mekf clean total RMSE {rmse:.4}° > 0.3°");
}

/// Target of issue #4 on the noisy file, first 5 s skipped: total RMSE ≤ 0.40°
/// (the best online peer, a Mahony, gets 0.43°; VQF 1.1°).
#[test]
fn mekf_on_the_noisy_fixture_beats_the_best_peer() {
    let rows = noisy();
    let mut f = Mekf::new(Params::<f64>::default());
    let est = run(&mut f, &rows, MagMode::Mag3);
    let rmse = rmse_deg(&est, &rows, 5.0);
    let bias = est.last().unwrap().gyro_bias.unwrap();
    println!("mekf noisy rmse {rmse:.4}° (skip 5 s), final bias {bias:?}");
    assert!(rmse <= 0.40, "mekf noisy total RMSE {rmse:.4}° > 0.40°");
    // the fixture's bias is 0.02 rad/s on each axis
    for i in 0..3 {
        assert!((bias[i] - 0.02).abs() < 0.003, "bias[{i}] = {} (true 0.02)", bias[i]);
    }
}

/// Without a magnetometer, heading is gyro-only: the tilt must still be good and the flag says so.
#[test]
fn mekf_without_magnetometer_reports_heading_unobservable() {
    let rows = noisy();
    let mut f = Mekf::new(Params::<f64>::default());
    let est = run(&mut f, &rows, MagMode::None);
    assert!(est.iter().all(|e| !e.heading_observable));
    // tilt error: angle between the true and the estimated down directions
    let mut worst: f64 = 0.0;
    for (e, r) in est.iter().zip(&rows).skip(500) {
        let d_est = e.q_body_to_world.inverse_transform_vector(&nalgebra::Vector3::z());
        let d_true = r.q_true.inverse_transform_vector(&nalgebra::Vector3::z());
        worst = worst.max(d_est.angle(&d_true).to_degrees());
    }
    println!("mekf no-mag worst tilt error {worst:.3}°");
    assert!(worst < 2.0, "worst tilt error without magnetometer {worst:.3}°");
}

/// The 2-axis compass on the (tilted, ±30°) fixture: the compass model is exact for a horizontal field.
#[test]
fn mekf_with_a_two_axis_compass_tracks_the_fixture() {
    let rows = noisy();
    let mut f = Mekf::new(Params::<f64>::default());
    let est = run(&mut f, &rows, MagMode::Compass2);
    let rmse = rmse_deg(&est, &rows, 5.0);
    println!("mekf compass2 noisy rmse {rmse:.4}°");
    assert!(rmse <= 1.0, "mekf compass2 noisy total RMSE {rmse:.4}°");
    assert!(est.last().unwrap().heading_observable);
}

/// f32 and f64 runs of the same data stay within 0.05° of each other.
#[test]
fn mekf_f32_and_f64_agree_within_0_05_deg() {
    let rows = noisy();
    for mode in [MagMode::Mag3, MagMode::Compass2, MagMode::None] {
        let e64 = run(&mut Mekf::new(Params::<f64>::default()), &rows, mode);
        let e32 = run(&mut Mekf::new(Params::<f32>::default()), &rows, mode);
        let gap = max_gap_deg(&e64, &e32);
        println!("mekf f32 vs f64 ({mode:?}): max gap {gap:.5}°");
        assert!(gap <= 0.05, "f32 vs f64 gap {gap:.5}° ({mode:?})");
    }
}

/// A clone is a snapshot: continuing from it equals the unbroken run, bit for bit;
/// `reset()` starts over exactly like a new filter.
#[test]
fn mekf_snapshot_then_continue_is_one_unbroken_run() {
    let rows = noisy();
    let mut whole = Mekf::new(Params::<f64>::default());
    let full = run(&mut whole, &rows, MagMode::Mag3);

    let mut first = Mekf::new(Params::<f64>::default());
    run(&mut first, &rows[..2500], MagMode::Mag3);
    let mut snapshot = first.clone();
    let rest = run(&mut snapshot, &rows[2500..], MagMode::Mag3);
    for (a, b) in full[2500..].iter().zip(&rest) {
        assert_eq!(a, b);
    }

    first.reset();
    let again = run(&mut first, &rows, MagMode::Mag3);
    assert_eq!(again.last(), full.last());
    let _ = sample::<f64>(&rows[0], MagMode::Mag3);
}
