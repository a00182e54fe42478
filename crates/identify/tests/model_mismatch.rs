//! Identification on data the fitted model does not describe: a motor with a second, faster lag
//! (the ESC and the winding's electrical time constant behind the rotor's mechanical one) read
//! by a tachometer whose noise is coloured (first-order Gauss–Markov, as a speed sensor's own
//! filter makes it), not the first-order motor and white noise that `fit_motor_step` assumes
//! (paper eq. 12, Fig. 6). The data are written here in closed form, not by the model's code.
//!
//! The reference is the closed form's own asymptote. The two-lag step response
//!
//! ```text
//! y(t) = 1 − τ1/(τ1−τ2) e^(−t/τ1) + τ2/(τ1−τ2) e^(−t/τ2)
//! ```
//!
//! is, once the fast lag has died out (t ≫ τ2), exactly the first-order response
//! `1 − e^(−(t−d)/τ1)` delayed by `d = τ1 ln(τ1/(τ1−τ2))` (≈ τ2). A first-order fit with a free
//! onset must therefore return the dominant lag τ1 and put the onset d late; what the fast lag
//! changes in the first τ2 after the step is the fit's bias, stated and bounded here.

use hoverlab_identify::motor_step::{MotorStepData, fit_motor_step};
use hoverlab_model::sensors::noise::standard_normal;
use rand::SeedableRng;
use rand_chacha::ChaCha20Rng;

const TAU1: f64 = 0.162; // the paper's τ (Fig. 6)
const TAU2: f64 = 0.020; // an assumed electrical / ESC lag, 8× faster
const RATE_HZ: f64 = 100.0;
const T_STEP: f64 = 0.5;
const OMEGA_I: f64 = 400.0;
const OMEGA_F: f64 = 520.0;

/// The delay of the slow lag's asymptote (closed form, module docs).
fn asymptotic_delay() -> f64 {
    TAU1 * (TAU1 / (TAU1 - TAU2)).ln()
}

/// A 3 s record: PWM 1250 → 1300 µs at `T_STEP`, the two-lag response, and tachometer noise of
/// stationary std `sigma` and correlation time `corr_s` (0: white).
fn record(sigma: f64, corr_s: f64, seed: u64) -> MotorStepData {
    let dt = 1.0 / RATE_HZ;
    let phi = if corr_s > 0.0 { (-dt / corr_s).exp() } else { 0.0 };
    let mut rng = ChaCha20Rng::seed_from_u64(seed);
    let mut noise = sigma * standard_normal(&mut rng);
    let samples: Vec<(f64, f64, f64)> = (0..300)
        .map(|k| {
            let t = k as f64 * dt;
            let s = t - T_STEP;
            let y = if s < 0.0 {
                0.0
            } else {
                1.0 - TAU1 / (TAU1 - TAU2) * (-s / TAU1).exp() + TAU2 / (TAU1 - TAU2) * (-s / TAU2).exp()
            };
            noise = phi * noise + sigma * (1.0 - phi * phi).sqrt() * standard_normal(&mut rng);
            let pwm = if s < 0.0 { 1250.0 } else { 1300.0 };
            (t, pwm, OMEGA_I + (OMEGA_F - OMEGA_I) * y + noise)
        })
        .collect();
    MotorStepData::from_samples(&samples)
}

#[test]
fn a_second_order_motor_gives_its_dominant_lag_and_a_late_onset() {
    let fit = fit_motor_step(&record(0.0, 0.0, 0)).unwrap();
    let d = asymptotic_delay();
    println!(
        "noise-free: tau {:.4} s (tau1 {TAU1}, bias {:+.2} %), delay {:.4} s (closed-form asymptote {d:.4} s), rms {:.3} rad/s",
        fit.tau_s,
        100.0 * (fit.tau_s / TAU1 - 1.0),
        fit.delay_s,
        fit.rms_residual_rad_s
    );
    // The fit lies between the dominant lag and the sum of the lags (the first-order model with
    // the same mean delay, τ1 + τ2, is what an onset pinned at the step would need).
    assert!(
        fit.tau_s > TAU1 - 0.01 * TAU1 && fit.tau_s < TAU1 + TAU2,
        "tau {}",
        fit.tau_s
    );
    // Its bias on τ1 is small: the fast lag shapes only the first τ2 of a 3 τ1 rise.
    assert!(
        (fit.tau_s / TAU1 - 1.0).abs() < 0.03,
        "tau bias {}",
        fit.tau_s / TAU1 - 1.0
    );
    // The onset absorbs the fast lag: late by about the asymptote's delay d.
    assert!(
        fit.delay_s > 0.5 * d && fit.delay_s < 1.5 * d,
        "delay {} against {d}",
        fit.delay_s
    );
    // The gain is the static one: the mismatch changes the shape, not the end points.
    assert!((fit.gain_rad_s_per_us - (OMEGA_F - OMEGA_I) / 50.0).abs() < 0.01 * 2.4);
}

#[test]
fn coloured_tachometer_noise_does_not_bias_tau_but_makes_its_sigma_optimistic() {
    // 2 rad/s std, 50 ms correlation time: each sample's noise lives for five samples.
    let (sigma, corr) = (2.0, 0.05);
    let fits: Vec<_> = (0..40)
        .map(|seed| fit_motor_step(&record(sigma, corr, 100 + seed)).unwrap())
        .collect();
    let taus: Vec<f64> = fits.iter().map(|f| f.tau_s).collect();
    let n = taus.len() as f64;
    let mean = taus.iter().sum::<f64>() / n;
    let spread = (taus.iter().map(|t| (t - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
    let reported = fits.iter().map(|f| f.tau_std_s).sum::<f64>() / n;
    let noise_free = fit_motor_step(&record(0.0, 0.0, 0)).unwrap().tau_s;
    println!(
        "40 seeds: tau mean {mean:.4} s (noise-free fit {noise_free:.4}, tau1 {TAU1}), spread {spread:.4} s, \
         reported std {reported:.4} s (ratio {:.2})",
        spread / reported
    );
    // No bias from the noise beyond what 40 draws can tell (4 standard errors of the mean).
    assert!(
        (mean - noise_free).abs() < 4.0 * spread / n.sqrt(),
        "noise bias {}",
        mean - noise_free
    );
    // τ is still pinned down to a few percent per record.
    assert!(spread < 0.05 * TAU1, "spread {spread}");
    // The reported σ assumes white residuals: with noise correlated over ~5 samples the true
    // scatter is larger (√((1+φ)/(1−φ)) ≈ 3.2 for φ = e^(−0.01/0.05)); the test holds that the
    // fit does not claim more than it knows by more than that factor, and that it does claim
    // too much (so the warning on `MotorStepFit::tau_std_s` stays true).
    let ratio = spread / reported;
    assert!(ratio > 1.3 && ratio < 4.5, "spread / reported sigma {ratio}");
}
