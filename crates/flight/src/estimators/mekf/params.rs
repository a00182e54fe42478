//! The tuning of [`Mekf`](super::Mekf) in physical units ([`Params`]), the quantities derived
//! from it once, and those derived per `dt` (the parent module's docs give the model).

use super::*;

/// The tuning of [`Mekf`], in physical units. `Default` fits the fixture's
/// inexpensive MEMS sensors (the class of the paper's) and stays robust on real
/// flights; noise is given as densities, so it scales with `dt`.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
#[cfg_attr(feature = "serde", serde(bound(deserialize = "T: Float + serde::Deserialize<'de>")))]
pub struct Params<T> {
    /// Gyro white-noise density σ_g (rad/s/√Hz). The per-sample std is `σ_g/√dt`.
    /// Default 0.005 (0.05 rad/s per sample at 100 Hz; 0.29 °/s/√Hz).
    pub gyr_noise_density: T,
    /// Gyro errors that grow with the rate — scale-factor and cross-axis errors, relative
    /// (module docs, "Propagation"). Default 0.001 (0.1 %, what is left of a MEMS gyro's
    /// scale-factor error after its factory calibration).
    pub gyr_scale_error: T,
    /// Gyro bias random walk σ_b (rad/s/√s). Default 1e-4.
    pub gyr_bias_random_walk: T,
    /// Initial gyro-bias std per axis (rad/s). Default 0.0175 (1 °/s, docs/vehicle.md).
    pub gyr_bias_init_std: T,
    /// Initial attitude std per axis after TRIAD or [`AttitudeEstimator::initialize`] (rad). Default 0.0873 (5°).
    pub attitude_init_std: T,
    /// Accelerometer white-noise density σ_a (m/s²/√Hz), including vibration.
    /// Per-sample std `σ_a/√dt`. Default 0.03 (0.3 m/s² per sample at 100 Hz).
    pub acc_noise_density: T,
    /// Gravity g (m/s²). Default 9.81.
    pub gravity: T,
    /// The accelerometer is not fused when `| |a| − g |` exceeds this (m/s²). Default 5.0:
    /// the low-pass in the world frame averages linear accelerations out, the gate only
    /// keeps shocks (a 2 g push reads `| |a| − g | ≈ 12`) away from it.
    pub acc_norm_gate: T,
    /// The accelerometer is not fused when its innovation's Mahalanobis distance
    /// exceeds this (standard deviations, 2 degrees of freedom). Default 4.0.
    pub acc_innovation_gate: T,
    /// Time constant of the innovation-consistency mean that inflates the
    /// accelerometer noise during motion (s). Default 1.0.
    pub acc_adapt_time: T,
    /// Longest time constant of the low-pass filter applied to the specific force in
    /// the (quasi-inertial) estimated world frame before it is fused (s); 0 fuses each raw
    /// sample. The time constant in use is `min(acc_lowpass_time, acc_lowpass_fraction · τ)`
    /// with `τ = (σ_a/g)/σ_g` the filter's own tilt time constant (module docs). Default 1.5.
    pub acc_lowpass_time: T,
    /// See [`Params::acc_lowpass_time`]. Default 0.5.
    pub acc_lowpass_fraction: T,
    /// Measure the gyro white noise at rest and use it when it is below
    /// [`Params::gyr_noise_density`] (the smallest seen so far). Default true.
    pub gyr_noise_from_rest: bool,
    /// Magnetometer white-noise density σ_m, relative to the field's norm (1/√Hz).
    /// It stands for the calibration residuals and local field gradients as well as the
    /// white noise: errors of about 1 % of the field correlated over ≈ 0.25 s, whose
    /// equivalent white density (first-order Gauss–Markov, `σ √(2τ)`) is ≈ 0.007. Default 0.007
    /// (7 % of the field per sample at 100 Hz, but correlated errors average out only slowly).
    pub mag_noise_density: T,
    /// Uncertainty of the magnetometer's sampling instant relative to the gyro's (s):
    /// the field turns by `|ω| · δt` in that time, which adds `(σ_t |ω|)²` to the
    /// field direction's variance. Default 0.02 (one period of a 50 Hz magnetometer
    /// sampled apart from the gyro).
    pub mag_timing_std: T,
    /// Prior std of the magnetometer's delay behind the gyro (s), estimated online
    /// (module docs, "Magnetometer delay"); 0 turns the estimate off (no compensation).
    /// Default 0.02 (a 50 Hz magnetometer's period).
    pub mag_delay_std: T,
    /// The reference field (norm, dip, horizontal direction) is learned over this
    /// time after initialization or re-adoption (s). Default 1.0.
    pub mag_ref_learn_time: T,
    /// The magnetometer is rejected when its norm departs from the reference's by more than this
    /// fraction of the reference's *horizontal* field, `|m_ref| cos dip`: a disturbance of norm δ
    /// can turn the horizontal field, and so the heading, by up to `δ/(|m_ref| cos dip)` rad.
    /// Default 0.2 (≈ 11° at most; at BROAD's dip of 69° the gate is 7 % of the field).
    pub mag_norm_gate: T,
    /// The magnetometer is rejected when its dip departs from the reference dip by more than this (rad).
    /// Default 0.1745 (10°).
    pub mag_dip_gate: T,
    /// After this long with the magnetometer rejected (s), a field consistent with itself for
    /// [`Params::mag_new_time`] becomes the reference even if the body did not turn. Default 60 (as VQF).
    pub mag_max_rejection_time: T,
    /// The field must have passed the norm and dip gates for this long without a break before
    /// it is fused again (s): a disturbance's field wanders through the gates now and then.
    /// Default 0.5 (as VQF).
    pub mag_min_undisturbed_time: T,
    /// A field that stays consistent with itself (norm and dip within the gates of a
    /// candidate reference) for this long while the body turns (s) replaces the reference's norm
    /// and dip (the environment changed; the reference heading stays, as in VQF). Default 20 (as VQF).
    pub mag_new_time: T,
    /// Time constant with which the reference norm and dip follow an undisturbed field (s):
    /// the field differs a few percent between places a body moves through. Default 20 (as VQF).
    pub mag_ref_time: T,
    /// A field whose heading innovation exceeds this many standard deviations is not fused
    /// (it passed the norm and dip gates but disagrees with the heading). Default 4.
    pub mag_innovation_gate: T,
    /// ... unless such fields keep coming for this long in all (s): then the heading is wrong
    /// and the field right. Default 2.
    pub mag_innovation_gate_time: T,
    /// Magnetic declination: the heading of the horizontal field in the world frame (rad,
    /// from world x towards world y; east of north in NED). The world frame's x is
    /// `mag_declination` west of the field's horizontal direction, from the start and after
    /// [`AttitudeEstimator::initialize`]; only after a re-adoption (the field changed for good)
    /// is the new field's heading learned from the estimate. Default 0 (world x = magnetic
    /// north, the paper's `N^I`).
    pub mag_declination: T,
    /// Estimate a hard-iron offset (a field fixed in the body: a magnet or magnetized part on
    /// the vehicle) from the gyro and take it off the 3-axis reading once it is established
    /// (module docs, "Hard-iron offset"). Default true.
    pub mag_hard_iron: bool,
    /// 2-axis compass heading white-noise density (rad/√Hz). Default 0.00617
    /// (the paper's 0.125 deg²/Hz).
    pub compass_noise_density: T,
    /// Rest detector: time constant of the low-pass mean and variance (s). Default 0.5.
    pub rest_window: T,
    /// Rest detector: the conditions must hold this long before rest is declared (s). Default 1.5.
    pub rest_min_time: T,
    /// Rest detector: allowed gyro std beyond its white noise (rad/s). Default 0.02 (1.1 °/s).
    pub rest_gyr_std: T,
    /// Rest detector: allowed accelerometer std beyond its white noise (m/s²). Default 0.2.
    pub rest_acc_std: T,
    /// Rest detector: largest bias-corrected mean rate at rest (rad/s). Default 0.035 (2 °/s).
    pub rest_rate_max: T,
    /// Std of the true rate allowed at rest, added to the gyro noise of the
    /// zero-rate pseudo-measurement (rad/s). Default 0.002.
    pub rest_rate_std: T,
    /// Shortest interval between two fusions (s): the samples of a faster IMU are down-sampled
    /// to it (module docs, "Fusion rate"); 0 fuses every sample. Default 0.01 (100 Hz, the
    /// paper's loop rate): the attitude error's own time constants (tilt, heading) are a second
    /// and more, so fusing a 10 ms average instead of each sample loses nothing the filter could
    /// use, while a 1 kHz IMU costs a tenth of the updates.
    pub fusion_period: T,
}

impl<T: Float> Default for Params<T> {
    fn default() -> Self {
        Self {
            gyr_noise_density: c(0.005),
            gyr_scale_error: c(0.001),
            gyr_bias_random_walk: c(1e-4),
            gyr_bias_init_std: c(1f64.to_radians()),
            attitude_init_std: c(5f64.to_radians()),
            acc_noise_density: c(0.03),
            gravity: c(9.81),
            acc_norm_gate: c(5.0),
            acc_innovation_gate: c(4.0),
            acc_adapt_time: c(1.0),
            acc_lowpass_time: c(1.5),
            acc_lowpass_fraction: c(0.5),
            gyr_noise_from_rest: true,
            mag_noise_density: c(0.007),
            mag_timing_std: c(0.02),
            mag_delay_std: c(0.02),
            mag_ref_learn_time: c(1.0),
            mag_norm_gate: c(0.2),
            mag_dip_gate: c(10f64.to_radians()),
            mag_max_rejection_time: c(60.0),
            mag_min_undisturbed_time: c(0.5),
            mag_new_time: c(20.0),
            mag_ref_time: c(20.0),
            mag_innovation_gate: c(4.0),
            mag_innovation_gate_time: c(2.0),
            mag_declination: T::zero(),
            mag_hard_iron: true,
            compass_noise_density: c::<T>(0.125).sqrt() * c::<T>(1f64.to_radians()),
            rest_window: c(0.5),
            rest_min_time: c(1.5),
            rest_gyr_std: c(0.02),
            rest_acc_std: c(0.2),
            rest_rate_max: c(2f64.to_radians()),
            rest_rate_std: c(0.002),
            fusion_period: c(0.01),
        }
    }
}

/// Quantities derived once from [`Params`] (squares, so the per-sample path has no powers).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Coefficients<T> {
    /// σ_g² ((rad/s)²/Hz)
    pub(super) gyr_psd: T,
    /// σ_b² ((rad/s)²/s)
    pub(super) bias_psd: T,
    /// s_g² · (1 s): the rate-proportional gyro error's PSD per (rad/s)² of rate (s)
    pub(super) gyr_scale_psd: T,
    /// σ_a²/g² (1/Hz): direction noise density squared of the normalized accelerometer
    pub(super) acc_dir_psd: T,
    /// acc_innovation_gate²
    pub(super) acc_gate2: T,
    /// 1/g² (s⁴/m²)
    pub(super) inv_g2: T,
    /// σ_a² ((m/s²)²/Hz)
    pub(super) acc_psd: T,
    /// σ_m² (1/Hz)
    pub(super) mag_psd: T,
    /// compass heading density² (rad²/Hz)
    pub(super) compass_psd: T,
    /// cos of the dip gate
    pub(super) cos_dip_gate: T,
    /// rest_gyr_std² ((rad/s)²)
    pub(super) rest_gyr_var: T,
    /// 6 σ_g² ((rad/s)²/Hz): twice the 3-axis white-noise variance, times dt
    pub(super) rest_gyr_noise: T,
    /// rest_acc_std² ((m/s²)²)
    pub(super) rest_acc_var: T,
    /// 6 σ_a² ((m/s²)²/Hz)
    pub(super) rest_acc_noise: T,
    /// rest_rate_max² ((rad/s)²)
    pub(super) rest_rate_max2: T,
    /// rest_rate_std² ((rad/s)²)
    pub(super) rest_rate_var: T,
}

impl<T: Float> Coefficients<T> {
    pub(super) fn new(p: &Params<T>) -> Self {
        Self {
            gyr_psd: p.gyr_noise_density * p.gyr_noise_density,
            bias_psd: p.gyr_bias_random_walk * p.gyr_bias_random_walk,
            gyr_scale_psd: p.gyr_scale_error * p.gyr_scale_error,
            acc_dir_psd: p.acc_noise_density * p.acc_noise_density / (p.gravity * p.gravity),
            acc_gate2: p.acc_innovation_gate * p.acc_innovation_gate,
            inv_g2: T::one() / (p.gravity * p.gravity),
            acc_psd: p.acc_noise_density * p.acc_noise_density,
            mag_psd: p.mag_noise_density * p.mag_noise_density,
            compass_psd: p.compass_noise_density * p.compass_noise_density,
            cos_dip_gate: p.mag_dip_gate.cos(),
            rest_gyr_noise: c::<T>(6.0) * p.gyr_noise_density * p.gyr_noise_density,
            rest_acc_noise: c::<T>(6.0) * p.acc_noise_density * p.acc_noise_density,
            rest_gyr_var: p.rest_gyr_std * p.rest_gyr_std,
            rest_acc_var: p.rest_acc_std * p.rest_acc_std,
            rest_rate_max2: p.rest_rate_max * p.rest_rate_max,
            rest_rate_var: p.rest_rate_std * p.rest_rate_std,
        }
    }
}

/// The per-sample quantities that depend on `dt` only (and on [`Params`]): computed again
/// only when `dt` changes ([`DtCache::refresh`]), so a constant sample rate pays no division
/// for them. Each is the very expression it replaces: bit-identical results.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct DtCache<T> {
    /// the `dt` the others were computed for (s; 0: none yet — a usable `dt` is positive)
    pub(super) dt: T,
    /// σ_b² dt³/3: the bias random walk's part of `Q_θθ`
    pub(super) q_tt_bias: T,
    /// −σ_b² dt²/2: `Q_θb`
    pub(super) q_tb: T,
    /// σ_b² dt: `Q_bb`
    pub(super) q_bb: T,
    /// accelerometer direction noise variance `r₀ = σ_a²/(g² dt)`
    pub(super) acc_r0: T,
    /// the innovation-consistency mean's smoothing factor `dt/(acc_adapt_time + dt)`
    pub(super) acc_nis_alpha: T,
    /// compass heading noise variance `compass_psd/dt`
    pub(super) compass_r: T,
    /// magnetometer direction white-noise variance `σ_m²/dt`
    pub(super) mag_r: T,
    /// the delay estimate's high-pass smoothing factor `dt/(MAG_DELAY_HIGHPASS_TIME + dt)`
    pub(super) mag_delay_alpha: T,
    /// the zero-rate pseudo-measurement's noise variance `σ_g²/dt + rest_rate_std²`
    pub(super) zero_rate_r: T,
    /// the rest detector's smoothing factor `min(1, dt/(rest_window + dt))`
    pub(super) rest_alpha: T,
    /// the rest detector's gyro variance threshold `rest_gyr_std² + 6 σ_g²/dt`
    pub(super) rest_gyr_th: T,
    /// the rest detector's accelerometer variance threshold `rest_acc_std² + 6 σ_a²/dt`
    pub(super) rest_acc_th: T,
}

impl<T: Float> DtCache<T> {
    /// An empty cache (filled by the first [`DtCache::refresh`]).
    pub(super) fn new() -> Self {
        Self {
            dt: T::zero(),
            q_tt_bias: T::zero(),
            q_tb: T::zero(),
            q_bb: T::zero(),
            acc_r0: T::zero(),
            acc_nis_alpha: T::zero(),
            compass_r: T::zero(),
            mag_r: T::zero(),
            mag_delay_alpha: T::zero(),
            zero_rate_r: T::zero(),
            rest_alpha: T::zero(),
            rest_gyr_th: T::zero(),
            rest_acc_th: T::zero(),
        }
    }

    /// Make the cache hold the quantities for `dt`: computed again only when `dt` differs
    /// from the last call's.
    #[inline]
    pub(super) fn refresh(&mut self, p: &Params<T>, k: &Coefficients<T>, dt: T) {
        if self.dt != dt {
            *self = Self {
                dt,
                q_tt_bias: k.bias_psd * dt * dt * dt / c::<T>(3.0),
                q_tb: -k.bias_psd * dt * dt / c::<T>(2.0),
                q_bb: k.bias_psd * dt,
                acc_r0: k.acc_dir_psd / dt,
                acc_nis_alpha: dt / (p.acc_adapt_time + dt),
                compass_r: k.compass_psd / dt,
                mag_r: k.mag_psd / dt,
                mag_delay_alpha: dt / (c::<T>(MAG_DELAY_HIGHPASS_TIME) + dt),
                zero_rate_r: k.gyr_psd / dt + k.rest_rate_var,
                rest_alpha: (dt / (p.rest_window + dt)).min(T::one()),
                rest_gyr_th: k.rest_gyr_var + k.rest_gyr_noise / dt,
                rest_acc_th: k.rest_acc_var + k.rest_acc_noise / dt,
            };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every derived quantity is the expression its doc gives, written here from the
    /// parameters (values chosen so that no square equals a double and no ratio a product),
    /// for one `dt` and again after `dt` changes.
    #[test]
    fn the_derived_quantities_are_their_documented_expressions() {
        let p = Params::<f64> {
            gyr_noise_density: 0.003,
            gyr_scale_error: 0.07,
            gyr_bias_random_walk: 3e-3,
            acc_noise_density: 0.07,
            gravity: 9.7,
            acc_innovation_gate: 3.3,
            acc_adapt_time: 0.7,
            mag_noise_density: 0.04,
            mag_dip_gate: 0.15,
            compass_noise_density: 0.02,
            rest_window: 0.4,
            rest_gyr_std: 0.03,
            rest_acc_std: 0.3,
            rest_rate_max: 0.05,
            rest_rate_std: 0.004,
            ..Params::default()
        };
        let k = Coefficients::new(&p);
        let close = |a: f64, b: f64, what: &str| assert!((a - b).abs() <= 1e-14 * b.abs(), "{what}: {a} vs {b}");
        let (sg, sb, sa, g) = (0.003, 3e-3, 0.07, 9.7);
        close(k.gyr_psd, sg * sg, "σ_g²");
        close(k.bias_psd, sb * sb, "σ_b²");
        close(k.gyr_scale_psd, 0.07 * 0.07, "s_g²");
        close(k.acc_dir_psd, sa * sa / (g * g), "σ_a²/g²");
        close(k.acc_gate2, 3.3 * 3.3, "gate²");
        close(k.inv_g2, 1.0 / (g * g), "1/g²");
        close(k.acc_psd, sa * sa, "σ_a²");
        close(k.mag_psd, 0.04 * 0.04, "σ_m²");
        close(k.compass_psd, 0.02 * 0.02, "compass density²");
        close(k.cos_dip_gate, 0.15f64.cos(), "cos dip gate");
        close(k.rest_gyr_var, 0.03 * 0.03, "rest_gyr_std²");
        close(k.rest_gyr_noise, 6.0 * sg * sg, "6 σ_g²");
        close(k.rest_acc_var, 0.3 * 0.3, "rest_acc_std²");
        close(k.rest_acc_noise, 6.0 * sa * sa, "6 σ_a²");
        close(k.rest_rate_max2, 0.05 * 0.05, "rest_rate_max²");
        close(k.rest_rate_var, 0.004 * 0.004, "rest_rate_std²");
        let mut d = DtCache::new();
        for dt in [0.013, 0.004] {
            d.refresh(&p, &k, dt);
            close(d.dt, dt, "dt");
            close(d.q_tt_bias, sb * sb * dt * dt * dt / 3.0, "σ_b² dt³/3");
            close(d.q_tb, -sb * sb * dt * dt / 2.0, "−σ_b² dt²/2");
            close(d.q_bb, sb * sb * dt, "σ_b² dt");
            close(d.acc_r0, sa * sa / (g * g * dt), "σ_a²/(g² dt)");
            close(d.acc_nis_alpha, dt / (0.7 + dt), "dt/(acc_adapt_time + dt)");
            close(d.compass_r, 0.02 * 0.02 / dt, "compass_psd/dt");
            close(d.mag_r, 0.04 * 0.04 / dt, "σ_m²/dt");
            close(
                d.mag_delay_alpha,
                dt / (MAG_DELAY_HIGHPASS_TIME + dt),
                "delay high-pass",
            );
            close(d.zero_rate_r, sg * sg / dt + 0.004 * 0.004, "σ_g²/dt + rest_rate_std²");
            close(d.rest_alpha, dt / (0.4 + dt), "dt/(rest_window + dt)");
            close(
                d.rest_gyr_th,
                0.03 * 0.03 + 6.0 * sg * sg / dt,
                "rest_gyr_std² + 6σ_g²/dt",
            );
            close(
                d.rest_acc_th,
                0.3 * 0.3 + 6.0 * sa * sa / dt,
                "rest_acc_std² + 6σ_a²/dt",
            );
        }
    }
}
