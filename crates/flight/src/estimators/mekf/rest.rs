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
