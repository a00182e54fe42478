//! Issue 11: `mekf` knows its own error. On the synthetic sequences (true attitude known, white
//! noise of known level) the attitude NEES — the true error `δθ` of `q_true = q_est ⊗ Exp(δθ)`
//! weighed by the covariance the filter reports, `δθᵀ P⁻¹ δθ` — has mean 3 for a consistent
//! filter (3 degrees of freedom). The error is computed here from the fixture's truth, not by the
//! filter, and the covariance is the one `attitude_covariance()` reports.

mod common;

use common::{MagMode, body_rotation_covariance, load, noisy, rmse_deg, run, sample};
use hoverlab_flight::AttitudeEstimator;
use hoverlab_flight::estimators::mekf::{Mekf, Params};

/// Mean NEES over the samples after `skip_s`, and the fraction within the χ²(3) quantiles of
/// 68.3 / 95.4 / 99.7 % (3.53, 8.02, 14.16: the "1σ, 2σ, 3σ" of a 3-dof error).
fn nees(rows: &[common::Row], skip_s: f64) -> (f64, [f64; 3]) {
    let mut f = Mekf::new(Params::<f64>::default());
    let (mut sum, mut n, mut within) = (0.0, 0usize, [0usize; 3]);
    for r in rows {
        let e = f.update(&sample::<f64>(r, MagMode::Mag3));
        if r.t < skip_s {
            continue;
        }
        let p = body_rotation_covariance(&f);
        let d = (e.q_body_to_world.inverse() * r.q_true).scaled_axis();
        let x = (d.transpose() * p.try_inverse().expect("P is positive definite") * d)[0];
        sum += x;
        n += 1;
        for (k, q) in [3.53, 8.02, 14.16].iter().enumerate() {
            within[k] += (x <= *q) as usize;
        }
    }
    (sum / n as f64, within.map(|w| w as f64 / n as f64))
}

#[test]
fn mekf_is_consistent_on_the_noisy_fixture() {
    let (mean, within) = nees(&noisy(), 5.0);
    println!("synthetic_imu_100hz: mean NEES {mean:.2}, within 1/2/3σ {within:?}");
    assert!((1.5..=6.0).contains(&mean), "mean NEES {mean:.2} outside [1.5, 6]");
    assert!(
        within[2] > 0.9,
        "only {:.3} of the samples within the 3σ region",
        within[2]
    );
}

#[test]
fn mekf_is_consistent_and_keeps_the_heading_at_hover_with_the_prototypes_vibration() {
    // hover_vibration_100hz.csv: the paper's noise PSDs read as per-sample variance PSD·fs
    // (≈ 3 m/s² accelerometer, ≈ 5 °/s gyro per sample), a constant gyro bias
    let rows = load("hover_vibration_100hz.csv");
    let (mean, within) = nees(&rows, 5.0);
    let mut f = Mekf::new(Params::<f64>::default());
    let est = run(&mut f, &rows, MagMode::Mag3);
    let rmse = rmse_deg(&est, &rows, 5.0);
    println!("hover_vibration_100hz: total RMSE {rmse:.3}°, mean NEES {mean:.2}, within 1/2/3σ {within:?}");
    // the heading was lost (100.5°) before the vibration was measured and the disturbance
    // logic rebuilt; a linear Kalman analysis of these noise levels puts the optimum near 1.3°
    assert!(rmse < 2.0, "total RMSE {rmse:.3}° at hover");
    assert!((1.5..=6.0).contains(&mean), "mean NEES {mean:.2} outside [1.5, 6]");
}
