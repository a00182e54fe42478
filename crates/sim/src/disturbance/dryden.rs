//! Dryden turbulence (MIL-F-8785C section 3.7.2.3 and MIL-HDBK-1797 Appendix A, "Dryden form"):
//! each velocity component is white noise through a shaping filter whose spectrum is, with `Ω`
//! the spatial frequency ω / V, V the speed at which the frozen turbulence passes the vehicle
//! (Taylor's hypothesis) and L the scale length,
//!
//! ```text
//! Φ_u(ω) = σ_u² (2 L_u / (π V)) · 1 / (1 + (L_u ω / V)²)
//! Φ_v(ω) = σ_v² (L_v / (π V)) · (1 + 3 (L_v ω / V)²) / (1 + (L_v ω / V)²)²      (w likewise)
//! H_u(s) = σ_u sqrt(2 L_u / (π V)) / (1 + (L_u / V) s)
//! H_v(s) = σ_v sqrt(L_v / (π V)) (1 + √3 (L_v / V) s) / (1 + (L_v / V) s)²
//! ```
//!
//! (one-sided in ω ∈ [0, ∞), each integrating to σ²), whose correlation functions are
//! `R_u(τ) = σ_u² e^{−Vτ/L_u}` and `R_v(τ) = σ_v² (1 − Vτ / (2 L_v)) e^{−Vτ/L_v}`.
//!
//! The filters are discretized exactly (not by Euler or Tustin): with `T = L / V` and
//! `h = Δt / T`, the u-filter is the first-order Gauss–Markov recursion
//! `x ← e^{−h} x + sqrt(1 − e^{−2h}) n`, and the v/w-filter the two-state chain
//! `x1' = (n − x1) / T`, `x2' = (x1 − x2) / T`, `y = √3 x1 + (1 − √3) x2` whose transition
//! `e^{AΔt} = e^{−h} [[1, 0], [h, 1]]` and noise covariance (closed-form integrals, white-noise
//! intensity T so the output has unit variance)
//! `Q = [[(1 − e^{−2h}) / 2, (1 − e^{−2h}(1 + 2h)) / 4], [·, (1 − e^{−2h}(1 + 2h + 2h²)) / 4]]`
//! give samples with exactly the continuous process's statistics at any step. Each filter
//! starts from its stationary distribution (`P = [[1/2, 1/4], [1/4, 1/4]]`), so there is no
//! transient.
//!
//! Low-altitude form (MIL-F-8785C, 10 ft ≤ h ≤ 1000 ft, h in feet): `L_w = h`,
//! `L_u = L_v = h / (0.177 + 0.000823 h)^1.2` ([`low_altitude_scale_lengths_m`]).

use hoverlab_model::sensors::noise::standard_normal;
use rand_chacha::ChaCha20Rng;

/// Metres per foot.
const FT_M: f64 = 0.3048;

/// The MIL-F-8785C low-altitude scale lengths `[L_u, L_v, L_w]` (m) at `altitude_m`, the
/// altitude clamped to the form's range of 10 to 1000 ft (3.05 to 304.8 m).
pub fn low_altitude_scale_lengths_m(altitude_m: f64) -> [f64; 3] {
    let h_ft = (altitude_m / FT_M).clamp(10.0, 1000.0);
    let l_uv_ft = h_ft / (0.177 + 0.000823 * h_ft).powf(1.2);
    [l_uv_ft * FT_M, l_uv_ft * FT_M, h_ft * FT_M]
}

/// The u-component's shaping filter: first order, exactly discretized, unit variance.
#[derive(Clone, Debug)]
struct FirstOrder {
    a: f64,
    b: f64,
    x: f64,
}

impl FirstOrder {
    fn new(t_s: f64, dt: f64, rng: &mut ChaCha20Rng) -> Self {
        let a = (-dt / t_s).exp();
        FirstOrder {
            a,
            b: (1.0 - a * a).max(0.0).sqrt(),
            x: standard_normal(rng),
        }
    }
    fn step(&mut self, rng: &mut ChaCha20Rng) -> f64 {
        self.x = self.a * self.x + self.b * standard_normal(rng);
        self.x
    }
}

/// The v- and w-components' shaping filter `(1 + √3 T s) / (1 + T s)²`, exactly discretized,
/// unit output variance.
#[derive(Clone, Debug)]
struct SecondOrder {
    e: f64,
    h: f64,
    /// Cholesky factor of Q: l11, l21, l22
    l: [f64; 3],
    x: [f64; 2],
}

impl SecondOrder {
    fn new(t_s: f64, dt: f64, rng: &mut ChaCha20Rng) -> Self {
        let h = dt / t_s;
        let e2 = (-2.0 * h).exp();
        let q11 = 0.5 * (1.0 - e2);
        let q12 = 0.25 * (1.0 - e2 * (1.0 + 2.0 * h));
        let q22 = 0.25 * (1.0 - e2 * (1.0 + 2.0 * h + 2.0 * h * h));
        let l11 = q11.max(0.0).sqrt();
        let l21 = if l11 > 0.0 { q12 / l11 } else { 0.0 };
        let l22 = (q22 - l21 * l21).max(0.0).sqrt();
        // stationary start: P = [[1/2, 1/4], [1/4, 1/4]]
        let (n1, n2) = (standard_normal(rng), standard_normal(rng));
        let x1 = std::f64::consts::FRAC_1_SQRT_2 * n1;
        let x2 = 0.25 * std::f64::consts::SQRT_2 * n1 + 0.5 * std::f64::consts::FRAC_1_SQRT_2 * n2;
        SecondOrder {
            e: (-h).exp(),
            h,
            l: [l11, l21, l22],
            x: [x1, x2],
        }
    }
    fn step(&mut self, rng: &mut ChaCha20Rng) -> f64 {
        let (n1, n2) = (standard_normal(rng), standard_normal(rng));
        let [x1, x2] = self.x;
        self.x = [
            self.e * x1 + self.l[0] * n1,
            self.e * (self.h * x1 + x2) + self.l[1] * n1 + self.l[2] * n2,
        ];
        3f64.sqrt() * self.x[0] + (1.0 - 3f64.sqrt()) * self.x[1]
    }
}

/// Dryden turbulence in the turbulence axes (u along the mean wind, v across it, w down).
#[derive(Clone, Debug)]
pub struct Dryden {
    sigma: [f64; 3],
    u: FirstOrder,
    v: SecondOrder,
    w: SecondOrder,
}

impl Dryden {
    /// Filters for intensities `sigma_m_s` (σ_u, σ_v, σ_w), scale lengths (m), the speed at
    /// which the turbulence passes (m/s, > 0) and the step `dt` (s); the initial state is drawn
    /// from `rng` (stationary).
    pub fn new(sigma_m_s: [f64; 3], scale_lengths_m: [f64; 3], speed_m_s: f64, dt: f64, rng: &mut ChaCha20Rng) -> Self {
        let t = scale_lengths_m.map(|l| l / speed_m_s);
        Dryden {
            sigma: sigma_m_s,
            u: FirstOrder::new(t[0], dt, rng),
            v: SecondOrder::new(t[1], dt, rng),
            w: SecondOrder::new(t[2], dt, rng),
        }
    }

    /// The next sample (u, v, w) (m/s), one step `dt` after the last.
    pub fn step(&mut self, rng: &mut ChaCha20Rng) -> [f64; 3] {
        let u = self.u.step(rng);
        let v = self.v.step(rng);
        let w = self.w.step(rng);
        [self.sigma[0] * u, self.sigma[1] * v, self.sigma[2] * w]
    }
}
