//! Running statistics of one vector signal over the calibration window: mean,
//! spread, per-sample noise and linear trend in time, all accumulated sample by
//! sample (no buffer), so that the start-up calibration runs on a board.
//!
//! - Mean and spread: Welford's update, `m2 = Σ (x − x̄)²`.
//! - Trend: the least-squares line `x(t) ≈ x̄ + s (t − t̄)`, with
//!   `s = Σ (t − t̄)(x − x̄) / Σ (t − t̄)²`; both sums are updated by Welford's
//!   co-moment rule, which stays accurate in f32 over minutes of samples.
//! - Noise: the per-sample variance of a white noise from successive
//!   differences, `σ² = Σ (x_k − x_{k−1})² / (2 (n − 1))`. A motion sampled at
//!   100 Hz changes little between two samples, so this measures the sensor's
//!   noise (vibration included) even while the vehicle moves, where the plain
//!   variance measures noise plus motion.
//!
//! Variance of the fitted slope of a white noise of variance σ²: `σ² / Σ (t − t̄)²`.

use super::STEADINESS_TEST_SIGMAS;
use crate::types::{Float, c};
use nalgebra::Vector3;

/// Mean, spread, noise and trend of a 3-vector signal sampled at times `t`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Window3<T: Float> {
    /// Samples pushed.
    pub n: u32,
    /// Time of the first sample (s).
    pub t_first: T,
    /// Time of the last sample (s).
    pub t_last: T,
    /// Mean time (s).
    pub t_mean: T,
    /// `Σ (t − t̄)²` (s²).
    pub t_m2: T,
    /// Mean of the signal.
    pub mean: Vector3<T>,
    /// `Σ (x − x̄)²` per axis.
    m2: Vector3<T>,
    /// `Σ (t − t̄)(x − x̄)` per axis.
    c_tx: Vector3<T>,
    /// The previous sample (for the successive differences).
    last: Vector3<T>,
    /// `Σ (x_k − x_{k−1})²` per axis.
    diff2: Vector3<T>,
}

impl<T: Float> Window3<T> {
    pub fn new() -> Self {
        Self {
            n: 0,
            t_first: T::zero(),
            t_last: T::zero(),
            t_mean: T::zero(),
            t_m2: T::zero(),
            mean: Vector3::zeros(),
            m2: Vector3::zeros(),
            c_tx: Vector3::zeros(),
            last: Vector3::zeros(),
            diff2: Vector3::zeros(),
        }
    }

    /// Add the sample `x` taken at time `t` (s).
    pub fn push(&mut self, t: T, x: &Vector3<T>) {
        self.n += 1;
        if self.n == 1 {
            self.t_first = t;
        } else {
            let d = x - self.last;
            self.diff2 += d.component_mul(&d);
        }
        self.last = *x;
        self.t_last = t;
        let nt: T = nalgebra::convert(self.n as f64);
        let dt = t - self.t_mean;
        self.t_mean += dt / nt;
        let dx = x - self.mean;
        self.mean += dx / nt;
        self.m2 += dx.component_mul(&(x - self.mean));
        self.c_tx += dx * (t - self.t_mean);
        self.t_m2 += dt * (t - self.t_mean);
    }

    /// The sample variance per axis (noise and motion).
    #[cfg(test)]
    pub fn var(&self) -> Vector3<T> {
        let d: T = nalgebra::convert((self.n.max(2) - 1) as f64);
        (self.m2 / d).map(|v| v.max(T::zero()))
    }

    /// The per-sample noise variance per axis, from successive differences.
    pub fn noise_var(&self) -> Vector3<T> {
        let d: T = nalgebra::convert((2 * (self.n.max(2) - 1)) as f64);
        self.diff2 / d
    }

    /// The slope of the least-squares line through the samples (unit of x per s);
    /// zero while all samples share one time.
    pub fn slope(&self) -> Vector3<T> {
        if self.t_m2 > T::zero() {
            self.c_tx / self.t_m2
        } else {
            Vector3::zeros()
        }
    }

    /// The variance per axis left about the least-squares line, `(m2 − c²/Σ(t − t̄)²) / (n − 2)`:
    /// noise plus the part of the motion that is not a steady drift.
    pub fn residual_var(&self) -> Vector3<T> {
        let d: T = nalgebra::convert((self.n.max(3) - 2) as f64);
        let explained = if self.t_m2 > T::zero() {
            self.c_tx.component_mul(&self.c_tx) / self.t_m2
        } else {
            Vector3::zeros()
        };
        ((self.m2 - explained) / d).map(|v| v.max(T::zero()))
    }

    /// The motion's variance per axis beyond the steady drift and the noise:
    /// `max(0, residual variance − noise variance)`.
    pub fn unsteady_var(&self) -> Vector3<T> {
        (self.residual_var() - self.noise_var()).map(|v| v.max(T::zero()))
    }

    /// Whether some axis's unsteady variance exceeds `limit_var` by more than
    /// [`STEADINESS_TEST_SIGMAS`] of its standard errors `σ²/√N` (NaN or inf counts as unsteady).
    pub fn unsteady(&self, limit_var: T) -> bool {
        let root_n = nalgebra::convert::<f64, T>(self.n as f64).sqrt();
        let margin = self.noise_var() * (c::<T>(STEADINESS_TEST_SIGMAS) / root_n);
        let u = self.unsteady_var();
        (0..3).any(|i| !u[i].is_finite() || u[i] > limit_var + margin[i])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A deterministic pseudo-noise in [−1, 1] (variance 1/3).
    fn noise(k: usize) -> f64 {
        let x = (k as f64 * 12.9898).sin() * 43758.5453;
        2.0 * (x - x.floor()) - 1.0
    }

    #[test]
    fn a_line_plus_noise_gives_its_slope_mean_and_noise() {
        let mut w = Window3::<f64>::new();
        for k in 0..2000 {
            let t = 0.01 * (k + 1) as f64;
            let x = Vector3::new(1.0 + 0.5 * t, -2.0, 0.3 * t) + Vector3::new(noise(3 * k), noise(3 * k + 1), 0.0);
            w.push(t, &x);
        }
        let s = w.slope();
        // slope standard error: sqrt((1/3) / Σ(t − t̄)²) ≈ 0.0018 per s
        assert!(
            (s.x - 0.5).abs() < 0.01 && s.y.abs() < 0.01 && (s.z - 0.3).abs() < 1e-12,
            "{s:?}"
        );
        let nv = w.noise_var();
        // noise variance 1/3 on x and y, to a few percent with 2000 samples; z has only the
        // line's own step, (0.3 · 0.01)² / 2
        assert!(
            (nv.x - 1.0 / 3.0).abs() < 0.03 && (nv.y - 1.0 / 3.0).abs() < 0.03,
            "{nv:?}"
        );
        assert!((nv.z - 4.5e-6).abs() < 1e-12, "{nv:?}");
        // the steady drift is no unsteadiness: what is left is noise
        assert!(w.unsteady_var().amax() < 0.03, "{:?}", w.unsteady_var());
        // while the plain variance of x holds the drift: (0.5 · 20 s)² / 12 ≈ 8.3
        assert!(w.var().x > 8.0);
        assert!((w.t_first - 0.01).abs() < 1e-15 && (w.t_last - 20.0).abs() < 1e-12);
    }

    #[test]
    fn a_slow_swing_is_unsteady_and_not_noise() {
        let mut w = Window3::<f64>::new();
        for k in 0..300 {
            let t = 0.01 * k as f64;
            // ±1 at 1 Hz: one full period per second, no net drift
            let x = Vector3::new((2.0 * core::f64::consts::PI * t).sin(), 0.0, 0.0);
            w.push(t, &x);
        }
        assert!(w.noise_var().x < 0.01, "{:?}", w.noise_var());
        assert!((w.unsteady_var().x - 0.5).abs() < 0.05, "{:?}", w.unsteady_var());
    }
}
