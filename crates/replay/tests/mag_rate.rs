//! `mekf` with a magnetometer slower than its gyro (its module docs, "Fusion rate"): a 10 Hz
//! magnetometer beside a 286 Hz IMU, as cheap boards and flight logs have it. The BROAD excerpt of
//! these tests (trial 07, 22 s) keeps every 29th magnetometer reading (9.9 Hz) and drops the rest,
//! as such a sensor would give them; the reference is BROAD's optical motion capture. A reading then
//! stands for the 0.1 s since the last one: its noise is the density over that span, and the
//! magnetometer's timers (the innovation mean, the gates' times) run on it, so the heading is
//! corrected as strongly per second as at the full rate. (This excerpt, 22 s of fast rotation,
//! engages no gate for long, so it held before that rule too, at 1.74°; the timers themselves are
//! checked by `a_slower_magnetometers_disturbance_is_readopted_after_the_same_clock_time` in the
//! flight crate's `mekf_scenarios.rs`, which failed before it.)

use hoverlab_flight::MagReading;
use hoverlab_flight::estimators::FilterKind;
use hoverlab_flight::estimators::any::FilterParams;
use hoverlab_replay::evaluate::{Init, evaluate_recording};
use hoverlab_replay::io::{LoadOptions, load};
use std::path::Path;

/// Every this many IMU samples one magnetometer reading (286 Hz / 29 = 9.9 Hz).
const MAG_EVERY: usize = 29;

fn excerpt() -> hoverlab_replay::Recording {
    let p =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/broad/07_undisturbed_fast_rotation_B_excerpt_std.csv");
    load(&p, LoadOptions::default()).unwrap()
}

/// The total and heading RMSE (deg) and the mean NEES.
fn run(rec: &hoverlab_replay::Recording) -> (f64, f64, f64) {
    let ev = evaluate_recording(
        rec,
        &[FilterKind::Mekf],
        &FilterParams::default(),
        0.0,
        Init::Calibration,
        vec![],
    )
    .unwrap();
    let f = &ev.report.filters[0];
    let e = f.rmse_deg.as_ref().unwrap();
    (e.total, e.heading, f.consistency.as_ref().unwrap().mean_nees)
}

#[test]
fn a_slower_magnetometer_corrects_the_heading_as_the_full_rate_one() {
    // GIVEN the excerpt at its full magnetometer rate, and the same with a 9.9 Hz magnetometer
    let mut rec = excerpt();
    let (full, full_heading, full_nees) = run(&rec);
    for (i, s) in rec.samples.iter_mut().enumerate() {
        if !i.is_multiple_of(MAG_EVERY) {
            s.mag = MagReading::None;
        }
    }
    // WHEN mekf runs on both with its defaults
    let (slow, slow_heading, slow_nees) = run(&rec);
    println!(
        "full rate {full:.2}° (heading {full_heading:.2}°, NEES {full_nees:.1}); \
         every {MAG_EVERY}th reading {slow:.2}° (heading {slow_heading:.2}°, NEES {slow_nees:.1})"
    );
    // THEN the heading is no more than 30 % worse: a tenth of the readings, each with a tenth of
    // the noise variance, carry the same information per second, and the field's correlated
    // errors, which set the floor, are sampled as well at 10 Hz as at 286 Hz; and the covariance
    // says as much (the NEES within a factor of 1.5 of the full rate's)
    assert!(slow_heading <= 1.3 * full_heading, "{slow_heading} vs {full_heading}");
    assert!(slow <= 1.3 * full, "{slow} vs {full}");
    assert!(slow_nees <= 1.5 * full_nees, "{slow_nees} vs {full_nees}");
}
