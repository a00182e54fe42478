//! `mekf` on a gyro that clips (its module docs, "Gyro clipping"): the BROAD excerpt of these
//! tests (trial 07, fast rotation, 22 s, rates up to 25 rad/s) with every gyro axis clipped at
//! ±1000 °/s, a common MEMS range, as such a sensor would read it. The reference is BROAD's
//! optical motion capture, independent of the filter; the clipped samples are counted from the
//! data.

use hoverlab_flight::estimators::FilterKind;
use hoverlab_flight::estimators::any::FilterParams;
use hoverlab_replay::evaluate::{Init, evaluate_recording};
use hoverlab_replay::io::{LoadOptions, load};
use std::path::Path;

const RANGE: f64 = 1000.0 * std::f64::consts::PI / 180.0;

fn excerpt() -> hoverlab_replay::Recording {
    let p =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/broad/07_undisturbed_fast_rotation_B_excerpt_std.csv");
    load(&p, LoadOptions::default()).unwrap()
}

/// The total RMSE (deg), the mean NEES, and the fraction of samples flagged clipped.
fn run(rec: &hoverlab_replay::Recording, gyr_range: f64) -> (f64, f64, f64) {
    let mut params = FilterParams::default();
    params.mekf.gyr_range = gyr_range;
    let ev = evaluate_recording(rec, &[FilterKind::Mekf], &params, 0.0, Init::Calibration, vec![]).unwrap();
    let f = &ev.report.filters[0];
    let total = f.rmse_deg.as_ref().unwrap().total;
    let nees = f.consistency.as_ref().unwrap().mean_nees;
    (total, nees, f.diagnostics.gyr_clipped_fraction)
}

#[test]
fn a_clipped_gyro_is_recognized_and_its_error_is_held_in_the_covariance() {
    // GIVEN the excerpt with its gyro clipped at ±1000 °/s
    let mut rec = excerpt();
    let (clean_total, _, clean_flagged) = run(&rec, 0.0);
    let mut clipped = 0usize;
    for s in &mut rec.samples {
        let g = s.gyr_body;
        s.gyr_body = g.map(|x| x.clamp(-RANGE, RANGE));
        clipped += usize::from(g.abs().max() > RANGE);
    }
    let fraction = clipped as f64 / rec.samples.len() as f64;
    // WHEN mekf runs with its range learned (the default), given, and none (the rate taken as read)
    let (learned, nees_learned, flagged) = run(&rec, 0.0);
    let (given, nees_given, flagged_given) = run(&rec, RANGE);
    let (none, nees_none, flagged_none) = run(&rec, 1e6);
    println!(
        "clipped samples {:.1} %: learned {learned:.2}° (NEES {nees_learned:.1}, flagged {:.1} %), given \
         {given:.2}° (NEES {nees_given:.1}, {:.1} %), none {none:.2}° (NEES {nees_none:.1}); unclipped {clean_total:.2}°",
        100.0 * fraction,
        100.0 * flagged,
        100.0 * flagged_given
    );
    // THEN the unclipped data show no range, the clipped ones show it from their flat tops: every
    // fusion interval (three samples) with a clipped sample is flagged, none without one beyond
    assert_eq!(clean_flagged, 0.0, "a range was seen in the unclipped data");
    assert_eq!(flagged_none, 0.0);
    assert!(fraction > 0.02, "the test clips too little: {fraction}");
    assert!(
        flagged_given >= fraction && flagged_given <= 3.0 * fraction,
        "{flagged_given} vs {fraction}"
    );
    assert!(
        flagged >= 0.8 * flagged_given && flagged <= flagged_given,
        "{flagged} vs {flagged_given}"
    );
    // AND the attitude's variance holds the error: the NEES is lower, and the error too, than
    // with the clipped rate taken as true
    assert!(
        nees_learned < 0.6 * nees_none && nees_given < 0.6 * nees_none,
        "{nees_learned} {nees_given} {nees_none}"
    );
    assert!(learned < 0.75 * none && given < 0.75 * none, "{learned} {given} {none}");
}
