//! Issue 11: the synthetic figures are not one noise draw's luck. The two fixtures' trajectories
//! (their true attitude) are re-noised with other seeds at the fixtures' documented noise levels,
//! and `mekf` with its defaults is scored on each draw against three independent references:
//!
//! - the **steady-state Kalman bound** on the inclination, in closed form: each tilt axis is a
//!   random walk driven by the gyro's noise, `q = σ_g² dt²` per step, measured by the
//!   accelerometer with `r = (σ_a/g)²`; the scalar Riccati equation's fixed point
//!   `P⁻ = (q + √(q² + 4qr))/2`, `P⁺ = P⁻ r/(P⁻ + r)`, and the inclination RMSE of the two axes
//!   `√(P⁺_roll + P⁺_pitch)`. No causal filter beats it on average (the bias here is unknown to
//!   the filter, known to the bound);
//! - Mahony with its defaults on the same draw (a peer in the same run);
//! - a consistent filter's mean NEES, 3 (3 degrees of freedom).
//!
//! The clean signals are rebuilt from each fixture's true quaternion by the fixtures' own
//! generator's rules (`../shared/fixtures/README.md`): gyro row k `Log(R_{k−1}ᵀ R_k)/dt`,
//! specific force `−Rᵀ g e_D`, field `Rᵀ (1, 0, 0)`. The test checks that rule against
//! `synthetic_imu_100hz_clean.csv` (the hover's clean twin, 5 MB, is not in the repository; the
//! same rule reproduces it to 1.3e-12 rad/s, checked by hand with numpy).

mod common;

use common::{DT, G, Gauss, MagMode, Row, load, sample};
use hoverlab_flight::estimators::mahony;
use hoverlab_flight::estimators::mekf::{Mekf, Params};
use hoverlab_flight::{AttitudeCovariance, AttitudeEstimator};
use nalgebra::{UnitQuaternion, Vector3};

/// Seeds of the re-noised draws (the fixtures' own are 20240607 and 20261216).
const SEEDS: std::ops::RangeInclusive<u64> = 1..=8;

/// Scored from this time on, as the README's figures (s).
const SKIP_S: f64 = 5.0;

/// A fixture's noise: per-sample std per axis, the constant gyro bias.
struct Noise {
    gyr: Vector3<f64>,
    acc: Vector3<f64>,
    mag: f64,
    bias: Vector3<f64>,
}

/// `synthetic_imu_100hz.csv` (fixtures README, "Noise").
fn synthetic_noise() -> Noise {
    Noise {
        gyr: Vector3::repeat(0.05),
        acc: Vector3::repeat(0.3),
        mag: 0.02,
        bias: Vector3::repeat(0.02),
    }
}

/// `hover_vibration_100hz.csv`: the paper's noise PSDs (DESIGN, prototype parameters: gyro
/// 0.245, 0.301, 0.196 (°/s)²/Hz, accelerometer 0.0932, 0.0885, 0.0302 (m/s²)²/Hz) read as
/// per-sample variance `PSD · fs` at 100 Hz, the bias (−0.8, 1.2, 0.6) °/s, field noise 0.02.
fn hover_noise() -> Noise {
    let fs = 1.0 / DT;
    Noise {
        gyr: Vector3::new(0.245f64, 0.301, 0.196).map(|n| (n * fs).sqrt().to_radians()),
        acc: Vector3::new(0.0932f64, 0.0885, 0.0302).map(|n| (n * fs).sqrt()),
        mag: 0.02,
        bias: Vector3::new(-0.8f64, 1.2, 0.6).map(f64::to_radians),
    }
}

/// The fixtures' field: unit, horizontal, north.
const NORTH: Vector3<f64> = Vector3::new(1.0, 0.0, 0.0);

/// The noise-free rows of a fixture's trajectory from its true attitude (from row 1 on: row 0's
/// gyro needs the truth before the file's start), in the world field `field` (NED).
fn clean_from_truth(rows: &[Row], field: &Vector3<f64>) -> Vec<Row> {
    rows.windows(2)
        .map(|w| {
            let q = w[1].q_true;
            Row {
                t: w[1].t,
                gyr: (w[0].q_true.inverse() * q).scaled_axis() / DT,
                acc: -(q.inverse() * Vector3::new(0.0, 0.0, G)),
                mag: q.inverse() * field,
                q_true: q,
            }
        })
        .collect()
}

/// The clean rows with a seeded draw of `noise`.
fn noisy_draw(clean: &[Row], noise: &Noise, seed: u64) -> Vec<Row> {
    let mut g = Gauss::new(seed);
    clean
        .iter()
        .map(|r| {
            let mut r = *r;
            r.gyr += noise.bias + g.vec(1.0).component_mul(&noise.gyr);
            r.acc += g.vec(1.0).component_mul(&noise.acc);
            r.mag += g.vec(noise.mag);
            r
        })
        .collect()
}

/// The closed-form steady-state inclination RMSE (deg); roll is driven by the gyro's x axis and
/// seen by the accelerometer's y axis, pitch by y and x.
fn kalman_inclination_bound_deg(noise: &Noise) -> f64 {
    let posterior = |sigma_gyr: f64, sigma_acc: f64| {
        let q = (sigma_gyr * DT).powi(2);
        let r = (sigma_acc / G).powi(2);
        let prior = (q + (q * q + 4.0 * q * r).sqrt()) / 2.0;
        prior * r / (prior + r)
    };
    (posterior(noise.gyr.x, noise.acc.y) + posterior(noise.gyr.y, noise.acc.x))
        .sqrt()
        .to_degrees()
}

/// Angle (deg) between the estimated and true vertical: the tilt part of the world-frame error
/// `q_est ⊗ q_true⁻¹`, `2 acos √(w² + z²)` (BROAD's inclination error).
fn inclination_deg(q_est: &UnitQuaternion<f64>, q_true: &UnitQuaternion<f64>) -> f64 {
    let d = q_est * q_true.inverse();
    2.0 * (d.w * d.w + d.k * d.k).sqrt().min(1.0).acos().to_degrees()
}

/// Rotation (deg) about the vertical of the same error: `2 atan2(|z|, |w|)` (BROAD's heading error).
fn heading_deg(q_est: &UnitQuaternion<f64>, q_true: &UnitQuaternion<f64>) -> f64 {
    let d = q_est * q_true.inverse();
    2.0 * d.k.abs().atan2(d.w.abs()).to_degrees()
}

/// One filter's figures on one draw, from `SKIP_S` on.
struct Score {
    total: f64,
    inclination: f64,
    heading: f64,
    mean_nees: f64,
}

fn score<E: AttitudeEstimator<f64>>(f: &mut E, rows: &[Row]) -> Score {
    let (mut total, mut inc, mut head, mut nees) = (0.0, 0.0, 0.0, 0.0);
    let (mut n, mut n_nees) = (0usize, 0usize);
    for r in rows {
        let e = f.update(&sample::<f64>(r, MagMode::Mag3));
        if r.t < SKIP_S - 1e-9 {
            continue;
        }
        total += common::error_deg(&e.q_body_to_world, &r.q_true).powi(2);
        inc += inclination_deg(&e.q_body_to_world, &r.q_true).powi(2);
        head += heading_deg(&e.q_body_to_world, &r.q_true).powi(2);
        n += 1;
        if let Some(AttitudeCovariance::BodyRotation(p)) = f.attitude_covariance() {
            let d = (e.q_body_to_world.inverse() * r.q_true).scaled_axis();
            nees += (d.transpose() * p.try_inverse().expect("P is positive definite") * d)[0];
            n_nees += 1;
        }
    }
    Score {
        total: (total / n as f64).sqrt(),
        inclination: (inc / n as f64).sqrt(),
        heading: (head / n as f64).sqrt(),
        mean_nees: if n_nees > 0 { nees / n_nees as f64 } else { f64::NAN },
    }
}

/// Every draw: `mekf` is consistent (mean NEES 1.5–6) and its total is below `total_max`. Over
/// the draws: its mean total is below Mahony's, and its mean inclination RMSE within −10 % / +15 %
/// of the Kalman bound. (Draw by draw, Mahony is the better on one synthetic draw of eight, seed 1:
/// 0.469° against 0.481°. mekf's heading there is 0.34°: its magnetometer noise floor,
/// `mag_noise_density` 0.007, is argued for a real sensor's correlated field errors, 3.5 times
/// the synthetic field's white 0.002.)
fn check(fixture: &str, field: &Vector3<f64>, noise: &Noise, total_max: f64) {
    let clean = clean_from_truth(&load(fixture), field);
    let bound = kalman_inclination_bound_deg(noise);
    let (mut inc_sum, mut total_sum, mut peer_sum, mut failed) = (0.0, 0.0, 0.0, Vec::new());
    for seed in SEEDS {
        let rows = noisy_draw(&clean, noise, seed);
        let m = score(&mut Mekf::new(Params::<f64>::default()), &rows);
        let b = score(&mut mahony::Mahony::new(mahony::Params::<f64>::default()), &rows);
        println!(
            "{fixture} seed {seed}: mekf {:.3}° (incl. {:.3}°, head. {:.3}°, NEES {:.2}), Mahony {:.3}° ({:.3}°, {:.3}°)",
            m.total, m.inclination, m.heading, m.mean_nees, b.total, b.inclination, b.heading
        );
        if m.total >= total_max {
            failed.push(format!("seed {seed}: total {:.3}° over {total_max}°", m.total));
        }
        if !(1.5..=6.0).contains(&m.mean_nees) {
            failed.push(format!("seed {seed}: mean NEES {:.2} outside [1.5, 6]", m.mean_nees));
        }
        inc_sum += m.inclination;
        total_sum += m.total;
        peer_sum += b.total;
    }
    let draws = SEEDS.count() as f64;
    let (inc, total, peer) = (inc_sum / draws, total_sum / draws, peer_sum / draws);
    println!(
        "{fixture}: over the draws mekf {total:.3}° (incl. {inc:.3}°, Kalman bound {bound:.3}°), Mahony {peer:.3}°"
    );
    assert!(failed.is_empty(), "{fixture}: {failed:?}");
    assert!(
        total < peer,
        "mekf {total:.3}° against Mahony {peer:.3}° over the draws"
    );
    assert!(
        (0.9 * bound..=1.15 * bound).contains(&inc),
        "mean inclination {inc:.3}° against the bound {bound:.3}°"
    );
}

/// The rule that rebuilds the clean signals is the generator's: it reproduces the synthetic
/// fixture's clean twin (gyro to 1e-11 rad/s, the rest to 1e-13).
#[test]
fn the_clean_signals_are_the_fixtures_generator() {
    let rebuilt = clean_from_truth(&load("synthetic_imu_100hz.csv"), &NORTH);
    let twin = common::clean();
    assert_eq!(rebuilt.len() + 1, twin.len());
    for (a, b) in rebuilt.iter().zip(&twin[1..]) {
        assert!((a.t - b.t).abs() < 1e-12);
        assert!((a.gyr - b.gyr).abs().max() < 1e-11, "gyro at {}", a.t);
        assert!((a.acc - b.acc).abs().max() < 1e-13, "acc at {}", a.t);
        assert!((a.mag - b.mag).abs().max() < 1e-13, "mag at {}", a.t);
    }
}

/// The bound at the synthetic fixture's levels, by hand: q = 2.5e-7, r = 9.352e-4,
/// P⁻ = 1.5416e-5, P⁺ = 1.5166e-5, √(2 P⁺) = 0.3156°.
#[test]
fn the_kalman_bound_is_the_riccati_fixed_point() {
    let b = kalman_inclination_bound_deg(&synthetic_noise());
    assert!((b - 0.3156).abs() < 5e-4, "{b}");
}

#[test]
fn mekf_holds_on_other_draws_of_the_synthetic_noise() {
    check("synthetic_imu_100hz.csv", &NORTH, &synthetic_noise(), 0.5);
}

/// The fixtures' field is horizontal; a real one dips (BROAD's lab 69°, most of Europe 60–70°).
/// At 65° the horizontal part, which alone gives the heading, is 0.42 of the field, so the
/// heading's noise is 1/cos 65° = 2.4 times the level field's; the tilt must not take the
/// vertical part's noise (the inclination stays within the bound's band), and a draw's total may
/// not be worse than the level field's limit (0.5°, of which the heading is at most 0.35°) with
/// its heading part scaled by that factor, `√(0.35² + (2.4 · 0.35)²) = 0.9°`
/// (`tools/mekf-synthetic` dip65, numpy draws: 0.520°, Mahony 3.11°).
#[test]
fn mekf_holds_on_a_field_that_dips() {
    let dip = 65f64.to_radians();
    check(
        "synthetic_imu_100hz.csv",
        &Vector3::new(dip.cos(), 0.0, dip.sin()),
        &synthetic_noise(),
        0.9,
    );
}

#[test]
fn mekf_holds_on_other_draws_of_the_hover_vibration() {
    // the issue's ≤ 1.5° is for the fixture's draw; the optimum itself is 1.36° here
    check("hover_vibration_100hz.csv", &NORTH, &hover_noise(), 1.75);
}
