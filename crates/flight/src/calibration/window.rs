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
//! - The trend's variance. For a white noise of variance σ² the fitted slope has
//!   `σ² / Σ (t − t̄)²`. A sensor whose noise is correlated from sample to sample
//!   has more: a magnetometer that samples slower than the IMU and is repeated or
//!   interpolated up to its rate (BROAD's: the lag-2 differences are 2.7 times the
//!   lag-1, where a white noise gives 1 and no first-order low-pass more than 2)
//!   has successive differences far smaller than its noise, and the white-noise
//!   formula puts the slope's standard error 3–5 times too low on BROAD's first
//!   2 s at rest. The same line is therefore also fitted to the means of blocks of
//!   [`BLOCK_TIME`]: block means further apart than the noise's correlation are
//!   independent, so the residual variance of the block means about their line,
//!   times the samples per block, is the noise's variance per sample over times
//!   longer than its correlation (the long-run variance), whatever the correlation
//!   within a block; over `Σ (t − t̄)²` it gives the slope's variance
//!   ([`Window3::trend_var`] takes the larger of that and the white noise's).

use super::STEADINESS_TEST_SIGMAS;
use crate::types::{Float, c};
use nalgebra::Vector3;

/// Length of the blocks whose means measure the trend's variance (s): longer than the output
/// period of the slow magnetometers a vehicle carries (8–15 Hz: AK8963's 8 Hz, HMC5883L's
/// 15 Hz), so that their repeated or interpolated samples fall within one block, and short
/// enough that the 2-s window closes 7 of them (5 degrees of freedom for the residual variance;
/// a block closes at the first sample a block's length after its start).
pub const BLOCK_TIME: f64 = 0.25;

/// The least-squares line through points `(t, x)`, accumulated point by point (Welford).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Line3<T: Float> {
    /// Points pushed.
    pub n: u32,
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
}

impl<T: Float> Line3<T> {
    fn new() -> Self {
        Self {
            n: 0,
            t_mean: T::zero(),
            t_m2: T::zero(),
            mean: Vector3::zeros(),
            m2: Vector3::zeros(),
            c_tx: Vector3::zeros(),
        }
    }

    fn push(&mut self, t: T, x: &Vector3<T>) {
        self.n += 1;
        let nt: T = nalgebra::convert(self.n as f64);
        let dt = t - self.t_mean;
        self.t_mean += dt / nt;
        let dx = x - self.mean;
        self.mean += dx / nt;
        self.m2 += dx.component_mul(&(x - self.mean));
        self.c_tx += dx * (t - self.t_mean);
        self.t_m2 += dt * (t - self.t_mean);
    }

    /// The slope (unit of x per s); zero while all points share one time.
    fn slope(&self) -> Vector3<T> {
        if self.t_m2 > T::zero() {
            self.c_tx / self.t_m2
        } else {
            Vector3::zeros()
        }
    }

    /// The variance per axis left about the line, `(m2 − c²/Σ(t − t̄)²) / (n − 2)`.
    fn residual_var(&self) -> Vector3<T> {
        let d: T = nalgebra::convert((self.n.max(3) - 2) as f64);
        let explained = if self.t_m2 > T::zero() {
            self.c_tx.component_mul(&self.c_tx) / self.t_m2
        } else {
            Vector3::zeros()
        };
        ((self.m2 - explained) / d).map(|v| v.max(T::zero()))
    }
}

/// Mean, spread, noise and trend of a 3-vector signal sampled at times `t`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Window3<T: Float> {
    /// Samples pushed.
    pub n: u32,
    /// Time of the first sample (s).
    pub t_first: T,
    /// Time of the last sample (s).
    pub t_last: T,
    /// The samples' line.
    line: Line3<T>,
    /// The previous sample (for the successive differences).
    last: Vector3<T>,
    /// `Σ (x_k − x_{k−1})²` per axis.
    diff2: Vector3<T>,
    /// The open block: its first time, and the sums of its samples' times and values.
    block_t0: T,
    block_n: u32,
    block_t: T,
    block_x: Vector3<T>,
    /// The line through the closed blocks' means, and the samples in those blocks.
    blocks: Line3<T>,
    blocks_samples: u32,
}

impl<T: Float> Window3<T> {
    pub fn new() -> Self {
        Self {
            n: 0,
            t_first: T::zero(),
            t_last: T::zero(),
            line: Line3::new(),
            last: Vector3::zeros(),
            diff2: Vector3::zeros(),
            block_t0: T::zero(),
            block_n: 0,
            block_t: T::zero(),
            block_x: Vector3::zeros(),
            blocks: Line3::new(),
            blocks_samples: 0,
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
        self.line.push(t, x);
        // a block closes at its first sample at least BLOCK_TIME after the block's first
        if self.block_n > 0 && t - self.block_t0 >= c::<T>(BLOCK_TIME) {
            let k: T = nalgebra::convert(self.block_n as f64);
            self.blocks.push(self.block_t / k, &(self.block_x / k));
            self.blocks_samples += self.block_n;
            self.block_n = 0;
        }
        if self.block_n == 0 {
            self.block_t0 = t;
            self.block_t = T::zero();
            self.block_x = Vector3::zeros();
        }
        self.block_n += 1;
        self.block_t += t;
        self.block_x += x;
    }

    /// Mean of the signal.
    pub fn mean(&self) -> Vector3<T> {
        self.line.mean
    }

    /// Mean time (s).
    pub fn t_mean(&self) -> T {
        self.line.t_mean
    }

    /// `Σ (t − t̄)²` (s²).
    pub fn t_m2(&self) -> T {
        self.line.t_m2
    }

    /// The sample variance per axis (noise and motion).
    #[cfg(test)]
    pub fn var(&self) -> Vector3<T> {
        let d: T = nalgebra::convert((self.n.max(2) - 1) as f64);
        (self.line.m2 / d).map(|v| v.max(T::zero()))
    }

    /// The per-sample noise variance per axis, from successive differences.
    pub fn noise_var(&self) -> Vector3<T> {
        let d: T = nalgebra::convert((2 * (self.n.max(2) - 1)) as f64);
        self.diff2 / d
    }

    /// The slope of the least-squares line through the samples (unit of x per s);
    /// zero while all samples share one time.
    pub fn slope(&self) -> Vector3<T> {
        self.line.slope()
    }

    /// The variance per axis left about the least-squares line, `(m2 − c²/Σ(t − t̄)²) / (n − 2)`:
    /// noise plus the part of the motion that is not a steady drift.
    pub fn residual_var(&self) -> Vector3<T> {
        self.line.residual_var()
    }

    /// The variance per axis of [`Window3::slope`] (module docs): the larger of the white
    /// noise's, `σ² / Σ (t − t̄)²`, and the one the block means give, `L s_b² / Σ (t − t̄)²`,
    /// with `s_b²` their residual variance about their line and `L` the samples per block
    /// (`L s_b²` is the noise's variance per sample over times longer than its correlation);
    /// from 4 closed blocks on, before that the white noise's alone.
    pub fn trend_var(&self) -> Vector3<T> {
        let white = self.noise_var() / self.line.t_m2;
        if self.blocks.n < 4 {
            return white;
        }
        let per_block: T = nalgebra::convert(self.blocks_samples as f64 / self.blocks.n as f64);
        let blocks = self.blocks.residual_var() * per_block / self.line.t_m2;
        white.zip_map(&blocks, |w, b| if b > w { b } else { w })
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
    extern crate std;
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

    /// A window of `samples` at 100 Hz from time `t0` of the line `slope · t` plus `x(k)`, for
    /// one realization `seed`.
    fn window_of(seed: usize, samples: usize, t0: f64, slope: f64, x: &impl Fn(usize) -> f64) -> Window3<f64> {
        let mut w = Window3::<f64>::new();
        for k in 0..samples {
            // from a late start, the loop's period jitters by ±20 % (blocks of 24 to 26 samples)
            let jitter = if t0 > 0.0 { 0.002 * noise(7 * k + 5) } else { 0.0 };
            let t = t0 + 0.01 * (k + 1) as f64 + jitter;
            w.push(t, &Vector3::new(slope * t + x(seed * 1_000 + k), 0.0, 0.0));
        }
        w
    }

    /// Over 400 realizations: the mean of `trend_var` over the empirical variance of the slope
    /// (the independent reference), and the same for the white-noise formula.
    fn trend_var_ratios(samples: usize, t0: f64, slope: f64, x: impl Fn(usize) -> f64) -> (f64, f64) {
        let (mut slopes, mut trend, mut white) = (std::vec::Vec::new(), 0.0, 0.0);
        for seed in 0..400 {
            let w = window_of(seed, samples, t0, slope, &x);
            slopes.push(w.slope().x);
            trend += w.trend_var().x;
            white += w.noise_var().x / w.t_m2();
        }
        let n = slopes.len() as f64;
        let mean = slopes.iter().sum::<f64>() / n;
        let var = slopes.iter().map(|s| (s - mean) * (s - mean)).sum::<f64>() / (n - 1.0);
        (trend / n / var, white / n / var)
    }

    #[test]
    fn the_trend_variance_holds_for_a_sensor_read_slower_than_the_window_is_sampled() {
        // a magnetometer at 20 Hz read by a 100 Hz loop: each value repeated 5 times; 2 s that
        // start at 0 and at 100 s (with a jittered loop), on a flat line and on a steep one (a
        // turn), and 1.1 s, whose 4 closed blocks are the fewest the block estimate is used with
        let held = |k: usize| noise(3 * (k / 5) + 7);
        for (samples, t0, slope) in [(200, 0.0, 0.0), (200, 100.0, 5.0), (110, 0.0, -3.0)] {
            let (trend, white) = trend_var_ratios(samples, t0, slope, held);
            let case = std::format!("{samples} samples from {t0} s, slope {slope}");
            std::println!("held, {case}: trend_var {trend:.3}, white {white:.3} of the slope variance");
            // the white-noise formula sees only the steps between values, one in five: its noise
            // is σ²/5 where the slope's variance is that of a noise of 5 σ² per sample, 25 times more
            assert!(
                white < 0.1,
                "{case}: white-noise formula {white:.2} of the slope's variance"
            );
            // the block means see the whole of it (the empirical variance of 400 slopes is good
            // to ±7 %, the block residual's few degrees of freedom average out over 400 windows)
            assert!(
                (0.8..1.25).contains(&trend),
                "{case}: trend_var {trend:.2} of the slope's variance"
            );
        }
        // and a white noise keeps its own formula, raised a little by taking the larger
        let (trend_w, white_w) = trend_var_ratios(200, 0.0, 0.0, |k| noise(3 * k + 7));
        std::println!("white: trend_var {trend_w:.3}, white {white_w:.3}");
        assert!((0.85..1.15).contains(&white_w), "white {white_w:.2}");
        assert!((0.9..1.6).contains(&trend_w), "trend_var {trend_w:.2} on a white noise");
    }

    #[test]
    fn samples_at_one_time_have_no_trend_and_keep_their_spread() {
        let mut w = Window3::<f64>::new();
        w.push(3.0, &Vector3::new(1.0, 2.0, 3.0));
        assert_eq!(w.slope(), Vector3::zeros());
        assert_eq!(w.residual_var(), Vector3::zeros());
        // (a sample whose dt was unusable adds no time)
        w.push(3.0, &Vector3::new(3.0, 2.0, 3.0));
        w.push(3.0, &Vector3::new(5.0, 2.0, 3.0));
        assert_eq!(w.slope(), Vector3::zeros());
        // Σ (x − x̄)² = 8 over n − 2 = 1
        assert_eq!(w.residual_var(), Vector3::new(8.0, 0.0, 0.0));
    }

    #[test]
    fn a_swing_just_beyond_the_limit_is_unsteady_by_the_margin_of_its_standard_error() {
        // white noise of variance 1/3 over 2000 samples: the margin is 3 σ²/√N ≈ 0.022; a swing
        // of variance 0.15 is 0.1 beyond a limit of 0.05 (and 0.1 short of one of 0.25)
        let mut w = Window3::<f64>::new();
        for k in 0..2000 {
            let t = 0.01 * k as f64;
            let swing = 0.15f64.sqrt() * core::f64::consts::SQRT_2 * (2.0 * core::f64::consts::PI * 0.5 * t).sin();
            w.push(
                t,
                &Vector3::new(swing + noise(3 * k), noise(3 * k + 1), noise(3 * k + 2)),
            );
        }
        assert!((w.unsteady_var().x - 0.15).abs() < 0.03, "{:?}", w.unsteady_var());
        assert!(w.unsteady(0.05));
        assert!(!w.unsteady(0.25));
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
