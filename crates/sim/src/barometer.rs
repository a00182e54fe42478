//! A barometer (MS5611-class) for the vertical channel the paper's conclusion
//! proposes in place of the infrared range finder (issue 13 item 6).
//!
//! The sensor reads the static pressure of the International Standard Atmosphere
//! (ICAO Doc 7488, troposphere: `p = p₀ (1 − 2.25577·10⁻⁵ h)^5.25588`, h in m above
//! the p₀ level) plus a white noise, a bias that drifts as a random walk, and
//! quantizes it to its output step:
//!
//! ```text
//! p_k = q · round((p(h_k) + b_k + σ n_k) / q),   b_{k+1} = b_k + σ_b √Δt ν_k,   n, ν ~ N(0, 1)
//! ```
//!
//! and reports the height of that pressure (the inverse formula) relative to the
//! level of its first reading, as a board zeroes it on the ground.
//!
//! Defaults (every value **assumed**; the paper has no barometer), MEAS MS5611-01BA03
//! datasheet (DA5611-01BA03_011, 2017): pressure resolution RMS 0.012 mbar = 1.2 Pa at
//! OSR 4096 (0.065 mbar at OSR 256), i.e. ≈ 10 cm of height; output in 0.01 mbar =
//! 1 Pa steps; conversion 8.22 ms typical at OSR 4096 for each of pressure and
//! temperature, so ≈ 50 Hz for both; long-term stability −1 mbar/year. The datasheet
//! gives no short-term drift: 0.1 Pa/√s (≈ 0.8 cm/√s, 6.5 cm of height over 60 s) is
//! our assumption for the temperature-driven drift of a board in flight.
//!
//! Random stream: [`BAROMETER_STREAM`] of the trial (`crate::disturbance::trial_rng`).

use rand_chacha::ChaCha20Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

/// The trial's random stream for the barometer (streams 0–4 are the sensors' of
/// `hoverlab_model::sensors::noise`, 8 and 9 the turbulence and the uncertainty draws).
pub const BAROMETER_STREAM: u64 = 12;

/// ISA sea-level pressure (Pa).
pub const ISA_P0_PA: f64 = 101_325.0;
/// ISA troposphere: `p = p₀ (1 − ISA_K h)^ISA_EXP`.
const ISA_K: f64 = 2.255_77e-5;
const ISA_EXP: f64 = 5.255_88;

/// ISA pressure (Pa) at height `h_m` above the `p0_pa` level.
pub fn isa_pressure_pa(h_m: f64, p0_pa: f64) -> f64 {
    p0_pa * (1.0 - ISA_K * h_m).powf(ISA_EXP)
}

/// ISA height (m) of pressure `p_pa` above the `p0_pa` level (the inverse of [`isa_pressure_pa`]).
pub fn isa_height_m(p_pa: f64, p0_pa: f64) -> f64 {
    (1.0 - (p_pa / p0_pa).powf(1.0 / ISA_EXP)) / ISA_K
}

/// Scenario `[barometer]`: the sensor's parameters (module docs: all assumed, MS5611 at OSR 4096).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BarometerParams {
    /// sample rate (Hz); must divide the sensor rate into whole ticks
    pub rate_hz: f64,
    /// white pressure noise, std per sample (Pa)
    pub noise_std_pa: f64,
    /// output step (Pa)
    pub quantization_pa: f64,
    /// bias random walk density (Pa/√s)
    pub bias_random_walk_pa_sqrt_s: f64,
    /// bias at the start (Pa): the pressure offset the zeroing on the ground removes
    pub initial_bias_pa: f64,
    /// ISA pressure at the ground plane z = 0 (Pa)
    pub ground_pressure_pa: f64,
}

impl Default for BarometerParams {
    fn default() -> Self {
        BarometerParams {
            rate_hz: 50.0,
            noise_std_pa: 1.2,
            quantization_pa: 1.0,
            bias_random_walk_pa_sqrt_s: 0.1,
            initial_bias_pa: 0.0,
            ground_pressure_pa: ISA_P0_PA,
        }
    }
}

/// Height (m) per Pa near the ground: `−dh/dp` of the ISA at h = 0 (≈ 0.083 m/Pa).
pub fn metres_per_pa(p0_pa: f64) -> f64 {
    1.0 / (p0_pa * ISA_EXP * ISA_K)
}

/// The barometer with its random stream and drifting bias.
#[derive(Clone, Debug)]
pub struct Barometer {
    /// its parameters
    pub params: BarometerParams,
    noise: bool,
    bias_pa: f64,
    zero_pa: Option<f64>,
    rng: ChaCha20Rng,
}

impl Barometer {
    /// A barometer for trial `trial` of seed `seed`; `noise = false` keeps only the quantization.
    pub fn new(params: BarometerParams, noise: bool, seed: u64, trial: u64) -> Self {
        let rng = crate::disturbance::trial_rng(seed, trial, BAROMETER_STREAM);
        Barometer {
            params,
            noise,
            bias_pa: if noise { params.initial_bias_pa } else { 0.0 },
            zero_pa: None,
            rng,
        }
    }

    /// The quantized pressure (Pa) at true height `height_m` above the ground; the
    /// bias then advances by one period `1 / rate_hz`.
    pub fn pressure_pa(&mut self, height_m: f64) -> f64 {
        let p = &self.params;
        let mut x = isa_pressure_pa(height_m, p.ground_pressure_pa) + self.bias_pa;
        if self.noise {
            let n: f64 = StandardNormal.sample(&mut self.rng);
            x += p.noise_std_pa * n;
            let nu: f64 = StandardNormal.sample(&mut self.rng);
            self.bias_pa += p.bias_random_walk_pa_sqrt_s * (1.0 / p.rate_hz).sqrt() * nu;
        }
        if p.quantization_pa > 0.0 {
            (x / p.quantization_pa).round() * p.quantization_pa
        } else {
            x
        }
    }

    /// The height reading (m): the height of the measured pressure above the level
    /// of the first reading, plus `first_height_m` (the height the board was zeroed at,
    /// known on the ground or from the range finder).
    pub fn height_m(&mut self, height_m: f64, first_height_m: f64) -> f64 {
        let p = self.pressure_pa(height_m);
        let zero = *self.zero_pa.get_or_insert(p);
        isa_height_m(p, zero) + first_height_m
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn isa_round_trips_and_matches_the_standard_table() {
        // ICAO standard atmosphere: 1000 m → 89 874.6 Pa
        assert!((isa_pressure_pa(1000.0, ISA_P0_PA) - 89_874.6).abs() < 1.0);
        for h in [-10.0, 0.0, 1.0, 250.0, 3000.0] {
            assert!((isa_height_m(isa_pressure_pa(h, ISA_P0_PA), ISA_P0_PA) - h).abs() < 1e-6);
        }
        // ≈ 8.3 cm per Pa at sea level (1 / (ρ g) with ρ = 1.225 kg/m³)
        assert!((metres_per_pa(ISA_P0_PA) - 1.0 / (1.225 * 9.80665)).abs() < 1e-3);
    }

    #[test]
    fn without_noise_only_the_quantization_is_left() {
        let mut b = Barometer::new(BarometerParams::default(), false, 1, 0);
        let h0 = b.height_m(1.0, 1.0);
        assert_eq!(h0, 1.0);
        // 2 m up is 23.5 Pa: 24 steps of 1 Pa → within half a step (4 cm)
        let h = b.height_m(3.0, 1.0);
        assert!((h - 3.0).abs() <= 0.5 * metres_per_pa(ISA_P0_PA) + 1e-3, "{h}");
    }
}
