//! The barometer model and the vertical Kalman filter against closed forms:
//! - the barometer's Allan deviation against its parameters: white noise (with the
//!   quantization's q²/12) `σ²(τ) = s² / (τ f_s)` and the bias random walk
//!   `σ²(τ) = N² τ / 3` (IEEE Std 952-1997, annex C), measured with
//!   `hoverlab_identify::noise::allan_deviation`;
//! - the filter's steady-state gains with the range finder alone against Kalata's
//!   closed form of the α-β tracker for the discrete white-noise acceleration model
//!   (P. R. Kalata, "The tracking index", IEEE Trans. AES 20(2):174–182, 1984), and
//!   its steady-state covariance against the DARE solved by `hoverlab_design::dare`.

use hoverlab_sim::barometer::{Barometer, BarometerParams, ISA_P0_PA, isa_pressure_pa};
use hoverlab_sim::vertical_filter::{VerticalFilter, VerticalFilterParams};
use nalgebra::DMatrix;

#[test]
fn barometer_allan_deviation_follows_its_white_noise_and_random_walk() {
    let p = BarometerParams::default();
    let mut b = Barometer::new(p, true, 3, 0);
    let n = (4000.0 * p.rate_hz) as usize;
    let h = 1.0;
    let x: Vec<f64> = (0..n)
        .map(|_| b.pressure_pa(h) - isa_pressure_pa(h, ISA_P0_PA))
        .collect();
    let curve = hoverlab_identify::noise::allan_deviation(&x, p.rate_hz, 5);
    let white = p.noise_std_pa.powi(2) + p.quantization_pa.powi(2) / 12.0;
    let walk = p.bias_random_walk_pa_sqrt_s.powi(2);
    let mut checked = 0;
    for (k, (&tau, &adev)) in curve.tau_s.iter().zip(&curve.adev).enumerate() {
        let model = (white / (tau * p.rate_hz) + walk * tau / 3.0).sqrt();
        // the estimate's relative error ≈ 1 / sqrt(2 (clusters − 1)); 4 of them allowed
        let tol = 4.0 / (2.0 * (curve.clusters[k] - 1.0)).sqrt() + 0.02;
        if tau <= 0.1 || (20.0..=200.0).contains(&tau) {
            assert!(
                (adev / model - 1.0).abs() < tol,
                "τ = {tau} s: {adev} against {model} (tol {tol})"
            );
            checked += 1;
        }
    }
    assert!(checked >= 6, "{checked} points checked");
}

/// Kalata's α, β for tracking index λ.
fn kalata(lambda: f64) -> (f64, f64) {
    let r = (lambda * lambda + 8.0 * lambda).sqrt();
    let alpha = -(lambda * lambda + 8.0 * lambda - (lambda + 4.0) * r) / 8.0;
    let beta = (lambda * lambda + 4.0 * lambda - lambda * r) / 4.0;
    (alpha, beta)
}

#[test]
fn range_finder_only_gains_are_kalatas_alpha_beta() {
    let t = 0.01;
    for (sa, sr) in [(2.0, 0.01), (0.5, 0.01), (2.0, 0.05)] {
        let params = VerticalFilterParams {
            accel_std_m_s2: sa,
            range_std_m: sr,
            baro_bias_rw_m_sqrt_s: 0.0,
            ..Default::default()
        };
        let mut f = VerticalFilter::new(params, 1.0, 0.1, 0.5);
        for _ in 0..20000 {
            f.predict(0.0, t);
            assert!(f.update_range_finder(1.0, false));
        }
        let p = f.covariance();
        let r = sr * sr;
        // optimal gain K = P⁺ Hᵀ / R with H = [−1, 0, 0] (height = −Z): α = P⁺_zz / R, β = T P⁺_zż / R
        let (alpha, beta) = (p[(0, 0)] / r, t * p[(0, 1)] / r);
        let (ka, kb) = kalata(sa * t * t / sr);
        assert!((alpha / ka - 1.0).abs() < 1e-6, "α {alpha} against Kalata {ka}");
        assert!((beta / kb - 1.0).abs() < 1e-6, "β {beta} against Kalata {kb}");

        // the prior covariance solves the filter DARE P = F P Fᵀ − F P Hᵀ (H P Hᵀ + R)⁻¹ H P Fᵀ + Q,
        // i.e. the control DARE of (Fᵀ, Hᵀ)
        let fm = DMatrix::from_row_slice(2, 2, &[1.0, t, 0.0, 1.0]);
        let g = DMatrix::from_column_slice(2, 1, &[0.5 * t * t, t]);
        let q = &g * g.transpose() * (sa * sa);
        let h = DMatrix::from_row_slice(1, 2, &[-1.0, 0.0]);
        let dare = hoverlab_design::dare(
            &fm.transpose(),
            &h.transpose(),
            &q,
            &DMatrix::from_element(1, 1, r),
            &Default::default(),
        )
        .unwrap();
        f.predict(0.0, t);
        let prior = f.covariance();
        for i in 0..2 {
            for j in 0..2 {
                let (a, b) = (prior[(i, j)], dare.x[(i, j)]);
                assert!(
                    (a - b).abs() <= 1e-6 * b.abs().max(1e-12),
                    "P[{i}{j}] {a} against DARE {b}"
                );
            }
        }
    }
}

#[test]
fn a_saturated_or_too_high_range_reading_is_not_used() {
    let mut f = VerticalFilter::new(VerticalFilterParams::default(), 1.0, 0.1, 0.1);
    assert!(!f.update_range_finder(1.0, true));
    assert!(!f.update_range_finder(1.45, false));
    assert!(!f.update_range_finder(f64::NAN, false));
    assert!(f.update_range_finder(1.2, false));
    f.update_barometer(f64::INFINITY);
    assert!(f.z_m().is_finite() && f.z_dot_m_s().is_finite());
}
