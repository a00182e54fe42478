//! The rest detector and the zero-rate pseudo-measurement it enables (parent module docs, "Rest").

use super::*;

/// Length of the blocks whose means give the gyro's long-run noise at rest (s): longer than
/// the correlation of a gyro's own filtering (a few ms) and of a slow magnetometer-like output
/// (a 10 Hz sensor's 0.1 s), a sixth of a 1.5-s rest.
pub const REST_BLOCK_TIME: f64 = 0.25;

/// Blocks a still stretch must have closed before its long-run noise is used (1 s at
/// [`REST_BLOCK_TIME`]): 3 × 3 degrees of freedom, the variance to ±50 %.
pub const REST_BLOCKS_MIN: u32 = 4;

/// The variance of a still stretch's block means: the gyro's long-run noise at rest.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct BlockVariance<T: Float> {
    /// the open block: the gyro's sum, its samples and its time (s)
    sum: Vector3<T>,
    n: u32,
    t: T,
    /// closed blocks: their count, the Welford mean of their means and the sum of squared
    /// deviations over the 3 axes, and their mean length (s)
    blocks: u32,
    mean: Vector3<T>,
    m2: T,
    len: T,
}

impl<T: Float> BlockVariance<T> {
    pub(super) fn new() -> Self {
        Self {
            sum: Vector3::zeros(),
            n: 0,
            t: T::zero(),
            blocks: 0,
            mean: Vector3::zeros(),
            m2: T::zero(),
            len: T::zero(),
        }
    }

    /// Add one gyro sample of length `dt` (s).
    pub(super) fn push(&mut self, gyr: &Vector3<T>, dt: T) {
        self.sum += *gyr;
        self.n += 1;
        self.t += dt;
        if self.t >= c::<T>(REST_BLOCK_TIME) {
            let m = self.sum * (T::one() / c::<T>(f64::from(self.n)));
            self.blocks += 1;
            let inv_nb = T::one() / c::<T>(f64::from(self.blocks));
            let d = m - self.mean;
            self.mean += d * inv_nb;
            self.m2 += d.dot(&(m - self.mean));
            self.len += (self.t - self.len) * inv_nb;
            (self.sum, self.n, self.t) = (Vector3::zeros(), 0, T::zero());
        }
    }

    /// The long-run noise density per axis ((rad/s)²/Hz): the block means' variance times the
    /// block length, `L · s_b²` in time units (for a white noise of PSD `N` a block of length
    /// `T` has a mean of variance `N/T`); `None` before [`REST_BLOCKS_MIN`] blocks.
    pub(super) fn psd(&self) -> Option<T> {
        (self.blocks >= REST_BLOCKS_MIN).then(|| {
            let n = c::<T>(f64::from(self.blocks));
            self.m2 / (n - T::one()) * c::<T>(1.0 / 3.0) * self.len
        })
    }
}

/// Rest detector: first-order low-pass mean and variance (time constant
/// `rest_window`) of the gyro and the accelerometer; at rest when, for
/// `rest_min_time`, the gyro variance is below `rest_gyr_std² + 2·3 σ_g²/dt`,
/// the accelerometer variance below `rest_acc_std² + 2·3 σ_a²/dt` (allowance
/// plus twice the white noise's expected variance, 3 axes), and the
/// bias-corrected mean rate below `rest_rate_max`. `σ_g` and `σ_a` are the white-noise
/// densities the filter uses, measured where the sensors show more or less than the
/// parameters (parent module docs, "Vibration", "Gyro noise learned at rest"): a threshold
/// from the parameters alone would call a vibrating vehicle never still, and a quiet
/// sensor still while it turns slowly.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RestDetector<T: Float> {
    pub(super) gyr_mean: Vector3<T>,
    pub(super) acc_mean: Vector3<T>,
    pub(super) gyr_var: T,
    pub(super) acc_var: T,
    /// time the rest conditions have held (s)
    pub(super) still_time: T,
    /// samples seen, saturating at 2 (the first sets the means, the second the variances)
    pub(super) primed: u8,
    /// the block means of the current still stretch (restarted when it ends)
    pub(super) long_run: BlockVariance<T>,
}

impl<T: Float> RestDetector<T> {
    /// A detector with no history.
    pub fn new() -> Self {
        Self {
            gyr_mean: Vector3::zeros(),
            acc_mean: Vector3::zeros(),
            gyr_var: T::zero(),
            acc_var: T::zero(),
            still_time: T::zero(),
            primed: 0,
            long_run: BlockVariance::new(),
        }
    }

    /// The gyro's long-run noise density at rest, per axis ((rad/s)²/Hz), from the current
    /// still stretch's block means; `None` before it has closed [`REST_BLOCKS_MIN`] blocks. For a
    /// white noise it is its PSD; a noise correlated over more than a sample (a band-limited
    /// gyro, a body's slow sway) shows here and not in the sample variance.
    pub fn long_run_psd(&self) -> Option<T> {
        self.long_run.psd()
    }

    /// How long the rest conditions have held (s).
    pub fn still_time(&self) -> T {
        self.still_time
    }

    /// Feed one sample (valid gyro and accelerometer); returns whether at rest.
    /// `dtc` holds the smoothing factor for this `dt`; `white` the gyro's and the
    /// accelerometer's per-axis white-noise variances of this sample, `σ_g²/dt` and `σ_a²/dt`.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn update(
        &mut self,
        p: &Params<T>,
        k: &Coefficients<T>,
        dtc: &DtCache<T>,
        white: (T, T),
        gyr: &Vector3<T>,
        acc: &Vector3<T>,
        bias: &Vector3<T>,
    ) -> bool {
        let dt = dtc.dt;
        if self.primed == 0 {
            self.gyr_mean = *gyr;
            self.acc_mean = *acc;
            self.primed = 1;
            return false;
        }
        let alpha = dtc.rest_alpha;
        self.gyr_mean += (*gyr - self.gyr_mean) * alpha;
        self.acc_mean += (*acc - self.acc_mean) * alpha;
        let dg = (*gyr - self.gyr_mean).norm_squared();
        let da = (*acc - self.acc_mean).norm_squared();
        if self.primed == 1 {
            self.gyr_var = dg;
            self.acc_var = da;
            self.primed = 2;
        } else {
            self.gyr_var += (dg - self.gyr_var) * alpha;
            self.acc_var += (da - self.acc_var) * alpha;
        }
        let six = c::<T>(6.0);
        let (gyr_th, acc_th) = (k.rest_gyr_var + six * white.0, k.rest_acc_var + six * white.1);
        let still =
            self.gyr_var < gyr_th && self.acc_var < acc_th && (self.gyr_mean - bias).norm_squared() < k.rest_rate_max2;
        if still {
            self.still_time += dt;
            self.long_run.push(gyr, dt);
        } else {
            self.still_time = T::zero();
            self.long_run = BlockVariance::new();
        }
        self.still_time >= p.rest_min_time
    }
}

impl<T: Float> Default for RestDetector<T> {
    fn default() -> Self {
        Self::new()
    }
}

impl<T: Float> Mekf<T> {
    /// Zero-rate pseudo-measurement at rest: `ω_m = b + n` (`H = [0, I]`), noise
    /// `σ_g²/dt + rest_rate_std²` with `gyr_white = σ_g²/dt` the gyro white noise in use.
    pub(super) fn fuse_zero_rate(&mut self, gyr: &Vector3<T>, gyr_white: T, dx: &mut Vector6<T>) {
        let r = gyr_white + self.coef.rest_rate_var;
        let y = gyr - self.state.bias;
        let h = [Vector3::x(), Vector3::y(), Vector3::z()];
        fuse_batch::<T, BIAS, 3>(&mut self.state.p, dx, &h, &[y.x, y.y, y.z], &[r, r, r]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const DT: f64 = 0.01;

    fn setup() -> (Params<f64>, Coefficients<f64>, DtCache<f64>) {
        let p = Params::<f64>::default();
        let k = Coefficients::new(&p);
        let mut d = DtCache::new();
        d.refresh(&p, &k, DT);
        (p, k, d)
    }

    /// The white-noise variances of the parameters' densities at `DT`, `(σ_g²/dt, σ_a²/dt)`.
    fn white(p: &Params<f64>) -> (f64, f64) {
        (
            p.gyr_noise_density * p.gyr_noise_density / DT,
            p.acc_noise_density * p.acc_noise_density / DT,
        )
    }

    /// Feeds `n` samples `(gyr(i), acc(i))` with gyro bias `bias`; returns the detector and the
    /// first sample index (0-based) at which it reported rest.
    fn run(
        n: usize,
        bias: Vector3<f64>,
        gyr: impl Fn(usize) -> Vector3<f64>,
        acc: impl Fn(usize) -> Vector3<f64>,
    ) -> (RestDetector<f64>, Option<usize>) {
        let (p, _, _) = setup();
        run_with(n, white(&p), bias, gyr, acc)
    }

    /// [`run`] with the given white-noise variances `(σ_g²/dt, σ_a²/dt)`.
    fn run_with(
        n: usize,
        noise: (f64, f64),
        bias: Vector3<f64>,
        gyr: impl Fn(usize) -> Vector3<f64>,
        acc: impl Fn(usize) -> Vector3<f64>,
    ) -> (RestDetector<f64>, Option<usize>) {
        let (p, k, d) = setup();
        let mut r = RestDetector::new();
        let mut first = None;
        for i in 0..n {
            if r.update(&p, &k, &d, noise, &gyr(i), &acc(i), &bias) && first.is_none() {
                first = Some(i);
            }
        }
        (r, first)
    }

    /// The rest detector (its doc): the first sample sets the means, the second the variances
    /// (`|x − x̄|²` about the updated mean), then first-order low-passes with `α = dt/(window +
    /// dt)`; at rest once the three conditions have held for `rest_min_time` (1.5 s: the
    /// 151st sample of a still body, the first only sets the means). Each condition alone keeps
    /// it from rest: a gyro variance or an accelerometer variance at twice its threshold
    /// (`allowance² + 6 σ²/dt`), a bias-corrected mean rate of 3 °/s (limit 2 °/s); at half the
    /// threshold, or a 3 °/s rate that is the bias, it is at rest. A turn restarts the time.
    #[test]
    fn rest_is_declared_after_its_time_with_every_condition_met() {
        let (p, k, d) = setup();
        let g = Vector3::new(0.0, 0.0, -p.gravity);
        let zero = Vector3::zeros();
        // a still body: at rest from the sample at which 150 steps of dt reach 1.5 s
        let (r, first) = run(400, zero, |_| zero, |_| g);
        let want = (p.rest_min_time / DT).round() as usize;
        assert!(
            first.is_some_and(|i| i.abs_diff(want) <= 1),
            "at rest from {first:?}, want {want}"
        );
        assert!((r.still_time() - 399.0 * DT).abs() < 1e-9, "still {}", r.still_time());
        // the second sample's variance about the updated mean, then the low-pass
        let (g1, g2) = (Vector3::new(0.01, 0.0, 0.0), Vector3::new(0.0, 0.02, 0.0));
        let (a1, a2, a3) = (
            g + Vector3::new(0.1, 0.0, 0.0),
            g + Vector3::new(0.0, 0.2, 0.0),
            g - Vector3::z() * 0.1,
        );
        let mut r = RestDetector::new();
        assert!(!r.update(&p, &k, &d, white(&p), &g1, &a1, &zero));
        assert_eq!((r.gyr_mean, r.acc_mean, r.still_time()), (g1, a1, 0.0));
        r.update(&p, &k, &d, white(&p), &g2, &a2, &zero);
        let a = DT / (p.rest_window + DT);
        let mean = g1 + (g2 - g1) * a;
        assert!((r.gyr_mean - mean).norm() < 1e-15);
        assert!(
            (r.gyr_var - (g2 - mean).norm_squared()).abs() < 1e-18,
            "var {}",
            r.gyr_var
        );
        let acc_mean = a1 + (a2 - a1) * a;
        assert!((r.acc_mean - acc_mean).norm() < 1e-14);
        assert!((r.acc_var - (a2 - acc_mean).norm_squared()).abs() < 1e-15);
        let (v2, av2) = (r.gyr_var, r.acc_var);
        let g3 = Vector3::new(0.0, 0.0, -0.01);
        r.update(&p, &k, &d, white(&p), &g3, &a3, &zero);
        let mean3 = mean + (g3 - mean) * a;
        assert!((r.gyr_var - (v2 + ((g3 - mean3).norm_squared() - v2) * a)).abs() < 1e-18);
        let acc_mean3 = acc_mean + (a3 - acc_mean) * a;
        assert!((r.acc_var - (av2 + ((a3 - acc_mean3).norm_squared() - av2) * a)).abs() < 1e-15);
        // each condition alone, alternating ±x about zero on one axis: variance ≈ x²
        let alt = |i: usize, x: f64| if i.is_multiple_of(2) { x } else { -x };
        let (wg, wa) = white(&p);
        let (gyr_th, acc_th) = (k.rest_gyr_var + 6.0 * wg, k.rest_acc_var + 6.0 * wa);
        for (scale, at_rest) in [(2.0, false), (0.5, true)] {
            let xg = (scale * gyr_th).sqrt();
            let (_, first) = run(400, zero, |i| Vector3::new(alt(i, xg), 0.0, 0.0), |_| g);
            assert_eq!(first.is_some(), at_rest, "gyro variance at {scale} × its threshold");
            let xa = (scale * acc_th).sqrt();
            let (_, first) = run(400, zero, |_| zero, |i| g + Vector3::new(0.0, alt(i, xa), 0.0));
            assert_eq!(
                first.is_some(),
                at_rest,
                "accelerometer variance at {scale} × its threshold"
            );
        }
        // the thresholds follow the white noise in use, not the parameters: with 4 times the
        // parameters' white variance (a vibrating vehicle, measured) twice the parameters'
        // threshold is below the new one; with none (a quiet sensor) half of it is above
        for (noise, scale, at_rest) in [((4.0 * wg, 4.0 * wa), 2.0, true), ((0.0, 0.0), 0.5, false)] {
            let xg = (scale * gyr_th).sqrt();
            let (_, first) = run_with(400, noise, zero, |i| Vector3::new(alt(i, xg), 0.0, 0.0), |_| g);
            assert_eq!(first.is_some(), at_rest, "gyro at {scale} × threshold, white {noise:?}");
            let xa = (scale * acc_th).sqrt();
            let (_, first) = run_with(400, noise, zero, |_| zero, |i| g + Vector3::new(0.0, alt(i, xa), 0.0));
            assert_eq!(first.is_some(), at_rest, "acc at {scale} × threshold, white {noise:?}");
        }
        let turning = Vector3::new(0.0, 0.0, 3f64.to_radians());
        assert!(
            run(400, zero, |_| turning, |_| g).1.is_none(),
            "a 3 °/s turn is not rest"
        );
        assert!(
            run(400, turning, |_| turning, |_| g).1.is_some(),
            "a 3 °/s bias is rest"
        );
        // half a second of turning at 1 rad/s ends the rest, and the time starts again from 0
        let burst = |i: usize| {
            if (200..250).contains(&i) {
                Vector3::new(1.0, 0.0, 0.0)
            } else {
                zero
            }
        };
        let (r, first) = run(300, zero, burst, |_| g);
        assert!(
            first.is_some() && r.still_time() < 0.5,
            "still_time {} after the turn",
            r.still_time()
        );
    }

    /// The block means' variance ([`BlockVariance`]) is the long-run density: for a white noise
    /// of per-sample variance `σ²` its PSD `σ² dt` (within 10 % over 1600 blocks, 4800 degrees of
    /// freedom: ±3 %); for a noise held 10 samples (a 10 Hz sensor read at 100 Hz) the closed form
    /// of the 25-sample blocks' mean, `σ² T (10² + 10² + 5²)/25²` (within 25 %), 9 times the
    /// PSD a white-noise formula gives it. None before 4 blocks.
    #[test]
    fn the_block_variance_is_the_long_run_noise_density() {
        let mut rng = crate::estimators::mekf::test_numbers::Numbers(7);
        let amp = 0.01;
        let var = amp * amp / 3.0; // per axis, uniform on (−amp, amp)
        let mut white = BlockVariance::<f64>::new();
        let mut held = BlockVariance::<f64>::new();
        let mut h = Vector3::zeros();
        for i in 0..40_000 {
            white.push(&(rng.vec3() * amp), DT);
            if i % 10 == 0 {
                h = rng.vec3() * amp;
            }
            held.push(&h, DT);
            if i < 99 {
                assert!(white.psd().is_none(), "a psd after {} samples", i + 1);
            }
        }
        let w = white.psd().expect("1600 blocks");
        assert!((w / (var * DT) - 1.0).abs() < 0.1, "white: {w:e} vs {:e}", var * DT);
        let want = var * 0.25 * (100.0 + 100.0 + 25.0) / 625.0;
        let got = held.psd().expect("1600 blocks");
        assert!((got / want - 1.0).abs() < 0.25, "held: {got:e} vs {want:e}");
        assert!(
            got > 5.0 * var * DT,
            "held: {got:e} vs the white formula's {:e}",
            var * DT
        );
    }

    /// The long-run noise belongs to the still stretch: none until it has closed 4 blocks, and
    /// none again after a turn ends it.
    #[test]
    fn the_long_run_noise_restarts_with_each_still_stretch() {
        let (p, k, d) = setup();
        let g = Vector3::new(0.0, 0.0, -p.gravity);
        let mut r = RestDetector::new();
        let mut rng = crate::estimators::mekf::test_numbers::Numbers(3);
        for _ in 0..99 {
            r.update(&p, &k, &d, white(&p), &(rng.vec3() * 1e-3), &g, &Vector3::zeros());
        }
        assert!(r.long_run_psd().is_none(), "before 4 blocks of stillness");
        for _ in 0..200 {
            r.update(&p, &k, &d, white(&p), &(rng.vec3() * 1e-3), &g, &Vector3::zeros());
        }
        assert!(r.long_run_psd().is_some_and(|x| x > 0.0), "after 3 s still");
        r.update(
            &p,
            &k,
            &d,
            white(&p),
            &Vector3::new(1.0, 0.0, 0.0),
            &g,
            &Vector3::zeros(),
        );
        assert!(r.long_run_psd().is_none(), "a turn ends the stretch");
    }

    /// The zero-rate pseudo-measurement `ω_m = b + n` (`H = [0, I]`, noise `σ_g²/dt +
    /// rest_rate_std²`, `σ_g²/dt` the white noise in use, as given): with a diagonal bias covariance `p` and no cross-covariance it moves
    /// the bias by the scalar gain `p/(p + r)` times `ω_m − b̂` per axis, and not the attitude.
    #[test]
    fn the_zero_rate_update_moves_the_bias_by_the_scalar_gain() {
        let mut f = Mekf::new(Params::<f64>::default());
        f.state.dtc.refresh(&f.params, &f.coef, DT);
        let pb = 1e-4;
        f.state.p = nalgebra::Matrix6::identity() * 1e-3;
        for i in 0..3 {
            f.state.p[(BIAS + i, BIAS + i)] = pb;
        }
        f.state.bias = Vector3::new(0.01, -0.02, 0.005);
        let gyr = Vector3::new(0.013, -0.018, 0.001);
        let mut dx = nalgebra::Vector6::zeros();
        // a gyro white noise in use unlike the parameter's (measured): 0.004 rad/s per sample
        let white = 0.004 * 0.004;
        f.fuse_zero_rate(&gyr, white, &mut dx);
        let p = &f.params;
        let r = white + p.rest_rate_std * p.rest_rate_std;
        for i in 0..3 {
            let want = pb / (pb + r) * (gyr[i] - f.state.bias[i]);
            assert!(
                (dx[BIAS + i] - want).abs() < 1e-15,
                "axis {i}: {} vs {want}",
                dx[BIAS + i]
            );
            assert_eq!(dx[ATT + i], 0.0);
        }
    }
}
