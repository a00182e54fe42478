//! The rest detector and the zero-rate pseudo-measurement it enables (parent module docs, "Rest").

use super::*;

/// Rest detector: first-order low-pass mean and variance (time constant
/// `rest_window`) of the gyro and the accelerometer; at rest when, for
/// `rest_min_time`, the gyro variance is below `rest_gyr_std² + 2·3 σ_g²/dt`,
/// the accelerometer variance below `rest_acc_std² + 2·3 σ_a²/dt` (allowance
/// plus twice the white noise's expected variance, 3 axes), and the
/// bias-corrected mean rate below `rest_rate_max`.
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
        }
    }

    /// How long the rest conditions have held (s).
    pub fn still_time(&self) -> T {
        self.still_time
    }

    /// Feed one sample (valid gyro and accelerometer); returns whether at rest.
    /// `dtc` holds the smoothing factor and the thresholds for this `dt`.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn update(
        &mut self,
        p: &Params<T>,
        k: &Coefficients<T>,
        dtc: &DtCache<T>,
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
        let (gyr_th, acc_th) = (dtc.rest_gyr_th, dtc.rest_acc_th);
        let still =
            self.gyr_var < gyr_th && self.acc_var < acc_th && (self.gyr_mean - bias).norm_squared() < k.rest_rate_max2;
        if still {
            self.still_time += dt;
        } else {
            self.still_time = T::zero();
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
    /// Zero-rate pseudo-measurement at rest: `ω_m = b + n` (`H = [0, I]`).
    pub(super) fn fuse_zero_rate(&mut self, gyr: &Vector3<T>, dx: &mut Vector6<T>) {
        let r = self.state.dtc.zero_rate_r;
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

    /// Feeds `n` samples `(gyr(i), acc(i))` with gyro bias `bias`; returns the detector and the
    /// first sample index (0-based) at which it reported rest.
    fn run(
        n: usize,
        bias: Vector3<f64>,
        gyr: impl Fn(usize) -> Vector3<f64>,
        acc: impl Fn(usize) -> Vector3<f64>,
    ) -> (RestDetector<f64>, Option<usize>) {
        let (p, k, d) = setup();
        let mut r = RestDetector::new();
        let mut first = None;
        for i in 0..n {
            if r.update(&p, &k, &d, &gyr(i), &acc(i), &bias) && first.is_none() {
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
        assert!(!r.update(&p, &k, &d, &g1, &a1, &zero));
        assert_eq!((r.gyr_mean, r.acc_mean, r.still_time()), (g1, a1, 0.0));
        r.update(&p, &k, &d, &g2, &a2, &zero);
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
        r.update(&p, &k, &d, &g3, &a3, &zero);
        let mean3 = mean + (g3 - mean) * a;
        assert!((r.gyr_var - (v2 + ((g3 - mean3).norm_squared() - v2) * a)).abs() < 1e-18);
        let acc_mean3 = acc_mean + (a3 - acc_mean) * a;
        assert!((r.acc_var - (av2 + ((a3 - acc_mean3).norm_squared() - av2) * a)).abs() < 1e-15);
        // each condition alone, alternating ±x about zero on one axis: variance ≈ x²
        let alt = |i: usize, x: f64| if i.is_multiple_of(2) { x } else { -x };
        for (scale, at_rest) in [(2.0, false), (0.5, true)] {
            let xg = (scale * d.rest_gyr_th).sqrt();
            let (_, first) = run(400, zero, |i| Vector3::new(alt(i, xg), 0.0, 0.0), |_| g);
            assert_eq!(first.is_some(), at_rest, "gyro variance at {scale} × its threshold");
            let xa = (scale * d.rest_acc_th).sqrt();
            let (_, first) = run(400, zero, |_| zero, |i| g + Vector3::new(0.0, alt(i, xa), 0.0));
            assert_eq!(
                first.is_some(),
                at_rest,
                "accelerometer variance at {scale} × its threshold"
            );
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

    /// The zero-rate pseudo-measurement `ω_m = b + n` (`H = [0, I]`, noise `σ_g²/dt +
    /// rest_rate_std²`): with a diagonal bias covariance `p` and no cross-covariance it moves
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
        f.fuse_zero_rate(&gyr, &mut dx);
        let p = &f.params;
        let r = p.gyr_noise_density * p.gyr_noise_density / DT + p.rest_rate_std * p.rest_rate_std;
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
