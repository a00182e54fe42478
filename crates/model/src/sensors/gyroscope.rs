//! Gyroscope model, paper eq. (7): `Ω̄ = Ω + μ_g + b_g`.
//!
//! - `μ_g`: white noise, PSD per axis in (°/s)²/Hz (paper: 0.245, 0.301, 0.196,
//!   motors on), discrete std `sqrt(PSD · fs)` converted to rad/s.
//! - `b_g`: "slowly time-varying" bias: an initial offset N(0, σ_b0) per axis plus
//!   a random walk `b_{k+1} = b_k + σ_rw sqrt(1/fs) n_k` (sizes assumed, vehicle file).
//!
//! With noise off, both `μ_g` and `b_g` are zero.

use super::noise::{SensorStream, sensor_rng, standard_normal, white_noise_std};
use crate::params::Gyro;
use nalgebra::Vector3;
use rand_chacha::ChaCha20Rng;

/// Paper eq. (7): the reading for a true rate, noise and bias (rad/s, body).
pub fn gyro_reading(omega_body: &Vector3<f64>, noise: &Vector3<f64>, bias: &Vector3<f64>) -> Vector3<f64> {
    omega_body + noise + bias
}

/// A gyroscope with its own random streams.
#[derive(Clone, Debug)]
pub struct Gyroscope {
    /// Per-axis white-noise std per sample (rad/s).
    pub noise_std_rad_s: Vector3<f64>,
    /// Random-walk increment std per sample (rad/s).
    pub bias_step_std_rad_s: f64,
    bias_rad_s: Vector3<f64>,
    noise: bool,
    rng_noise: ChaCha20Rng,
    rng_bias: ChaCha20Rng,
}

impl Gyroscope {
    /// A gyroscope sampled at `rate_hz`; with `noise` the initial bias is drawn now.
    pub fn new(p: &Gyro, rate_hz: f64, noise: bool, seed: u64, trial: u64) -> Self {
        let deg = core::f64::consts::PI / 180.0;
        let mut rng_bias = sensor_rng(seed, trial, SensorStream::GyroBias);
        let bias_rad_s = if noise {
            Vector3::from_fn(|_, _| p.bias_initial_std_deg_s * deg * standard_normal(&mut rng_bias))
        } else {
            Vector3::zeros()
        };
        Gyroscope {
            noise_std_rad_s: Vector3::from(p.noise_psd_deg2_s2_hz.map(|psd| white_noise_std(psd, rate_hz) * deg)),
            bias_step_std_rad_s: p.bias_random_walk_deg_s_sqrt_s * deg / rate_hz.sqrt(),
            bias_rad_s,
            noise,
            rng_noise: sensor_rng(seed, trial, SensorStream::GyroNoise),
            rng_bias,
        }
    }

    /// The bias the next sample will carry (rad/s).
    pub fn bias_rad_s(&self) -> Vector3<f64> {
        self.bias_rad_s
    }

    /// Override the bias (e.g. a scenario with a known offset). It still random-walks if noise is on.
    pub fn set_bias_rad_s(&mut self, bias: Vector3<f64>) {
        self.bias_rad_s = bias;
    }

    /// One sample: the reading and the bias it carries (rad/s); then the bias walks one step.
    pub fn measure(&mut self, omega_body: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
        let bias = self.bias_rad_s;
        if !self.noise {
            return (gyro_reading(omega_body, &Vector3::zeros(), &bias), bias);
        }
        let std = self.noise_std_rad_s;
        let rng = &mut self.rng_noise;
        let mu = Vector3::from_fn(|i, _| std[i] * standard_normal(rng));
        let reading = gyro_reading(omega_body, &mu, &bias);
        let step = self.bias_step_std_rad_s;
        let rng = &mut self.rng_bias;
        self.bias_rad_s += Vector3::from_fn(|_, _| step * standard_normal(rng));
        (reading, bias)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::Vehicle;

    #[test]
    fn white_noise_variance_is_psd_times_rate() {
        let v = Vehicle::default();
        let fs = 100.0;
        let mut g = Gyroscope::new(&v.gyro, fs, true, 11, 0);
        let n = 100_000;
        let mut sum = Vector3::zeros();
        let mut sum2 = Vector3::zeros();
        for _ in 0..n {
            let (r, b) = g.measure(&Vector3::new(0.1, -0.2, 0.3));
            let e = r - Vector3::new(0.1, -0.2, 0.3) - b;
            sum += e;
            sum2 += e.component_mul(&e);
        }
        let deg = core::f64::consts::PI / 180.0;
        for i in 0..3 {
            let mean = sum[i] / n as f64;
            let var = sum2[i] / n as f64 - mean * mean;
            let expect = v.gyro.noise_psd_deg2_s2_hz[i] * fs * deg * deg;
            let rel = var / expect - 1.0;
            println!("gyro axis {i}: var {var:.4e} expected {expect:.4e} rel {rel:+.4}");
            assert!(rel.abs() < 0.05, "axis {i}: {var} vs {expect}");
        }
    }

    #[test]
    fn bias_random_walk_grows_like_sqrt_time() {
        // Over many independent trials the bias change after T has std σ_rw sqrt(T).
        let v = Vehicle::default();
        let fs = 100.0;
        let steps = 1000; // 10 s
        let trials = 400;
        let mut sum2 = 0.0;
        for trial in 0..trials {
            let mut g = Gyroscope::new(&v.gyro, fs, true, 5, trial);
            let b0 = g.bias_rad_s();
            for _ in 0..steps {
                g.measure(&Vector3::zeros());
            }
            sum2 += (g.bias_rad_s() - b0).norm_squared() / 3.0;
        }
        let deg = core::f64::consts::PI / 180.0;
        let expect = (v.gyro.bias_random_walk_deg_s_sqrt_s * deg).powi(2) * 10.0;
        let rel = sum2 / trials as f64 / expect - 1.0;
        assert!(rel.abs() < 0.15, "random walk variance off by {rel}");
    }

    #[test]
    fn noise_off_is_exact() {
        let v = Vehicle::default();
        let mut g = Gyroscope::new(&v.gyro, 100.0, false, 1, 0);
        let w = Vector3::new(0.5, 0.25, -1.0);
        assert_eq!(g.measure(&w), (w, Vector3::zeros()));
    }
}
