//! The tuning of [`Mekf`](super::Mekf) in physical units ([`Params`]), the quantities derived
//! from it once, and those derived per `dt` (the parent module's docs give the model).

use super::*;

/// The tuning of [`Mekf`], in physical units; noise is given as densities, so it scales with
/// `dt`. Each default says where it comes from: a sensor's physics or datasheet class (an
/// inexpensive MEMS IMU, the class of the paper's), VQF's (Laidig & Seel 2023) where the
/// mechanism is VQF's, or a gate's false-alarm rate. It then gives what the whole development
/// set (BROAD's 14 trials, the synthetic sequence and the prototype's vibration hover) shows at
/// half and twice the default, as `tools/mekf-defaults` measures it, one parameter at a time.
/// No parameter, so varied or with its gate off, takes BROAD's mean below 1.66° (the defaults:
/// 1.70°) or its mean inclination below 0.761° (0.766°). The defaults were not fitted to a
/// trial, and a change that gains on BROAD but has no physical argument, or loses elsewhere,
/// is not taken.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
#[cfg_attr(feature = "serde", serde(bound(deserialize = "T: Float + serde::Deserialize<'de>")))]
pub struct Params<T> {
    /// Gyro white-noise density σ_g (rad/s/√Hz). The per-sample std is `σ_g/√dt`.
    /// Default 0.005 (0.05 rad/s per sample at 100 Hz; 0.29 °/s/√Hz): the prior for a gyro not
    /// yet seen at rest. The propagation uses the larger of it and the noise measured from
    /// successive samples (module docs, "Vibration"), and, once the body has rested, the value
    /// measured there instead of it ("Gyro noise learned at rest"); the zero-rate update uses it
    /// until the still stretch has measured the gyro's long-run noise ("Rest"). It lies between
    /// a consumer MEMS gyro's datasheet density (0.005–0.015 °/s/√Hz, which the filter learns at rest) and
    /// the paper's vibrating prototype (0.50 °/s/√Hz from its 0.25 (°/s)²/Hz, which the
    /// successive samples measure in flight): a gyro of unknown noise is trusted as a vehicle's,
    /// not as a bench part's. It is also the synthetic sequence's noise, whose gyro never rests.
    /// On the development set (`tools/mekf-defaults`) BROAD does not move from half to twice it
    /// (its gyro is measured at rest within seconds); the synthetic sequence goes from 0.35° to
    /// 0.38° at twice it.
    pub gyr_noise_density: T,
    /// Gyro errors that grow with the rate — scale-factor and cross-axis errors, relative
    /// (module docs, "Propagation"). Default 0.001 (0.1 %, what is left of a MEMS gyro's
    /// scale-factor error after its factory calibration).
    pub gyr_scale_error: T,
    /// Gyro bias random walk σ_b (rad/s/√s). Default 1e-4 (0.0057 °/s/√s: 0.34 °/s of drift
    /// in an hour, 0.06 °/s in 100 s). A MEMS gyro's bias moves mostly with its temperature, and
    /// a vehicle's electronics and motors warm it; the Allan rate random walk of a gyro at a
    /// constant temperature is one to two orders smaller and would make the filter deaf to that
    /// drift. VQF (Laidig & Seel 2023) lets its bias uncertainty grow by 0.1 °/s in 100 s during
    /// motion (`biasSigmaMotion`, `biasForgettingTime`), a random walk of 1.7e-4: the same
    /// order. On the development set half of it gives a BROAD mean of 1.66° (inclination 0.768°
    /// against 0.766°; 16 0.67° against 0.69°), twice it 1.74°. BROAD's trials last minutes, in a
    /// lab, with no motors to warm the IMU; the default stays the vehicle's. (No other parameter
    /// at half or twice moves the mean as much.)
    pub gyr_bias_random_walk: T,
    /// Initial gyro-bias std per axis (rad/s). Default 0.0175 (1 °/s, docs/vehicle.md: a consumer
    /// MEMS gyro's turn-on bias after its factory trim is of that order; VQF assumes 0.5 °/s). It
    /// sets how fast the first updates move the bias, which the start-up calibration has
    /// usually measured already: on the development set half and twice it move nothing by more
    /// than 0.02°.
    pub gyr_bias_init_std: T,
    /// Initial attitude std per axis after TRIAD or [`AttitudeEstimator::initialize`] (rad).
    /// Default 0.0873 (5°: TRIAD from the start-up calibration's mean readings is within a
    /// degree or two in tilt, and its heading is as good as the local field, a few degrees
    /// indoors). The first updates take it down within a second; half and twice it move nothing
    /// by more than 0.001°.
    pub attitude_init_std: T,
    /// Accelerometer white-noise density σ_a (m/s²/√Hz), including vibration.
    /// Per-sample std `σ_a/√dt`. Default 0.03 (0.3 m/s² per sample at 100 Hz): the least noise
    /// the accelerometer update assumes; the noise measured from successive samples replaces it
    /// when larger (module docs, "Vibration"). It is ten times a consumer MEMS accelerometer's
    /// datasheet density (100–300 µg/√Hz, 0.001–0.003): a calibrated accelerometer's offset and
    /// scale residuals (a few mg, correlated over minutes) and a hand's or a frame's small
    /// accelerations do not average out like its white noise. At rest, with a gyro of 0.01
    /// °/s/√Hz, a floor at the datasheet figure would let the filter believe its tilt to about
    /// 0.01° (`√(σ_g σ_a/g)`), while a few mg of offset tilt it by 0.1–0.3°; the default
    /// gives 0.04°, still confident, less so. It is
    /// also the synthetic sequence's noise. On the development set half of it gives a BROAD mean
    /// of 1.701° (inclination 0.767°, the default 0.766°), twice it 1.718° (0.779°) and the
    /// synthetic 0.38°.
    pub acc_noise_density: T,
    /// Gravity g (m/s²). Default 9.81 (standard gravity 9.80665; the local value differs by at
    /// most 0.3 %, which the norm gate and the direction-only update do not notice).
    pub gravity: T,
    /// The accelerometer is not fused when `| |a| − g |` exceeds this (m/s²). Default 5.0:
    /// the low-pass in the world frame averages linear accelerations out, the gate only
    /// keeps shocks (a 2 g push reads `| |a| − g | ≈ 12`) away from it.
    pub acc_norm_gate: T,
    /// The accelerometer is not fused when its innovation's Mahalanobis distance
    /// exceeds this (standard deviations, 2 degrees of freedom). Default 4.0: a consistent
    /// filter's innovation passes with probability `1 − e^(−8)` (a χ² of 2 degrees of freedom
    /// beyond 16: one sample in 3000), so the gate drops shocks, not data. With the noise
    /// inflation below it rarely acts: on the development set 8 or no gate changes nothing by
    /// more than 0.002°; 2 takes the vibration hover from 1.44° to 1.76°.
    pub acc_innovation_gate: T,
    /// Time constant of the innovation-consistency mean that inflates the
    /// accelerometer noise during motion (s). Default 1.0: a hand's or a vehicle's
    /// manoeuvres accelerate it for seconds, and the mean must follow their start within one;
    /// over 1 s at 100 Hz the mean of a consistent filter's `d²/2` (std 1 per sample) has a std
    /// of 0.07, so λ does not chatter. On the development set 0.5 gives a BROAD mean of 1.715°, 2 gives 1.701° (the
    /// default 1.703°).
    pub acc_adapt_time: T,
    /// Longest time constant of the low-pass filter applied to the specific force in
    /// the (quasi-inertial) estimated world frame before it is fused (s); 0 fuses each raw
    /// sample. The time constant in use is `min(acc_lowpass_time, acc_lowpass_fraction · τ)`
    /// with `τ = (σ_a/g)/σ_g` the filter's own tilt time constant (module docs). Default 1.5
    /// (VQF's `tauAcc` is 3 s for the same world-frame low-pass, in a filter that corrects the
    /// tilt at that time constant; here the Kalman gain corrects it and the low-pass need only
    /// span the hand-held or flown accelerations, a second or two, while the gyro's drift within
    /// τ grows with it). On the development set 0.75 s and 3 s give BROAD means of 1.76° and
    /// 1.85° (inclination 0.82° and 0.83°): the whole set's optimum lies between them.
    pub acc_lowpass_time: T,
    /// See [`Params::acc_lowpass_time`]. Default 0.5: half the filter's own tilt time constant,
    /// so that the low-pass's lag stays a fraction of the time over which the filter corrects
    /// the tilt. It binds only for a noisy gyro (on the development set 0.25 and 1 change
    /// nothing: BROAD's quiet gyro makes `τ` longer than `acc_lowpass_time`).
    pub acc_lowpass_fraction: T,
    /// Measure the gyro white noise at rest and use it when it is below
    /// [`Params::gyr_noise_density`] (the smallest seen so far). Default true: a gyro's own noise
    /// is best seen when nothing turns it. Without it BROAD's mean is 2.63° (16: 5.47°).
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
    /// time after initialization or re-adoption (s). Default 1.0: the mean of 100 readings at
    /// 100 Hz, whose field errors (about 1 % correlated over 0.25 s, see
    /// [`Params::mag_noise_density`]) then average to 0.5 %; longer delays the heading's first
    /// correction. Half and twice it move nothing by more than 0.002°.
    pub mag_ref_learn_time: T,
    /// The magnetometer is rejected when its norm departs from the reference's by more than this
    /// fraction of the reference's *horizontal* field, `|m_ref| cos dip`: a disturbance of norm δ
    /// can turn the horizontal field, and so the heading, by up to `δ/(|m_ref| cos dip)` rad.
    /// Default 0.2 (≈ 11° at most; at BROAD's dip of 69° the gate is 7 % of the field).
    pub mag_norm_gate: T,
    /// The magnetometer is rejected when its dip departs from the reference dip by more than this (rad).
    /// Default 0.1745 (10°, as VQF's `magDipTh`): the dip of a clean field changes by a few
    /// degrees across a room (BROAD's lab: 71° on the table, 69° in the motion volume), while a
    /// disturbance that passes the norm gate turns it by more. On the development set 5° gives a
    /// BROAD mean of 1.72°, 20° 1.70° (the default 1.70°).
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
    /// (it passed the norm and dip gates but disagrees with the heading). Default 4: a
    /// Gaussian innovation lies beyond it once in 16 000 readings, so a consistent filter loses
    /// nothing. On the development set a gate of 2 gives a BROAD mean of 1.699° against 1.703°,
    /// but it would reject one reading in 22 of a consistent filter and leave a heading that
    /// has drifted more than 2σ uncorrected: not taken.
    pub mag_innovation_gate: T,
    /// ... unless such fields keep coming for this long in all (s): then the heading is wrong
    /// and the field right. Default 2: a disturbance that slips through the norm and dip gates
    /// does so at some attitudes, briefly; a heading off by more than 4σ gives such fields at
    /// every attitude.
    /// Half and twice it change nothing on the development set.
    pub mag_innovation_gate_time: T,
    /// Time constant (s) of the heading innovation's low-pass that the mean-innovation gate
    /// judges (module docs, "3-axis magnetometer"). One reading's noise `r` (8–11° at BROAD's
    /// dip) hides a field that turns slowly; over `τ` the low-pass leaves `r dt/(2τ)` of it (`r`
    /// is a white-equivalent density, so its mean averages), about 1° over a second, and a turn
    /// of the field the gyro did not see stands out. Default 1.0: the gyro's heading drift over a
    /// second is a small fraction of a degree, and the magnetometer's correlated errors (about a
    /// quarter of a second, see [`Params::mag_noise_density`]) are averaged by it. On the
    /// development set half and twice it give a BROAD mean of 1.698° and 1.691° (the default 1.703°).
    pub mag_innovation_mean_time: T,
    /// The mean heading innovation (low-passed over [`Params::mag_innovation_mean_time`]) is
    /// refused beyond this many standard deviations of itself, `√(H P Hᵀ + r dt/(2τ))`, for at
    /// most [`Params::mag_max_rejection_time`]; then the field is taken as right. Default 5, not the
    /// reading gate's 4: the noise model has white reading errors only, while a room's field
    /// turns by a few degrees from place to place (BROAD's lab: heading errors of 1–3° on its
    /// translation trials); 5σ, about 5°, lies above that. On the development set 2.5σ gives
    /// a BROAD mean of 1.91° (worst trial 3.11°), 3σ 1.73°, 4σ 1.695°, 10σ 1.708°, off 1.711°
    /// (the default 1.703°). Under 49 magnetic disturbances added to seven BROAD trials
    /// (`tools/mekf-disturbances`: a uniform field of 11–28 µT for 20–50 % of the trial, 3-s
    /// ramps) the mean total RMSE is 3.07° at 4σ, 3.18° at 5σ (worst 14.7°) and 3.45° at 6σ,
    /// against 6.15° (worst 20.4°) before this gate and the home field (commit b922558) and
    /// VQF's 22.6° (worst 92°).
    pub mag_innovation_mean_gate: T,
    /// Relative error of the field that the reference is learned from and that no reading shows:
    /// the magnetometer's calibration residual, which turns with the body, and the field's change
    /// from place to place (a room's, a few degrees; BROAD's lab: 2–3.5° between the table and
    /// the motion volume). The filter follows such a field, so its innovations cannot show the
    /// error. Default 0.01, the same 1 % of the field as [`Params::mag_noise_density`]'s
    /// correlated errors. The heading it leaves is at least `mag_field_error / cos dip` rad for a
    /// 3-axis magnetometer (at BROAD's dip of 69°, 1.6°; at 45°, 0.8°), and at least
    /// `mag_field_error` rad for a 2-axis compass, which reads the horizontal field itself. It
    /// is a floor of the *reported* heading variance only (module docs, "Consistency"): `P`, so
    /// the gains and the estimates, do not include it. 0 turns it off. (A field error across the
    /// horizontal field turns the heading by its ratio to it, as compass makers state it: 1 µT on
    /// a horizontal field of 30 µT is 1.9° of azimuth, Aichi Micro Intelligent's note on azimuth
    /// precision.) On BROAD's 14 trials the mean NEES at a reference std of 0.5° is 2.98 with it,
    /// 5.57 without; on the synthetic fixture 1.68 and 1.87.
    pub mag_field_error: T,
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
    /// Rest detector: time constant of the low-pass mean and variance (s). Default 0.5 (VQF's
    /// `restFilterTau`): long enough to average a gyro's white noise to a few hundredths of a
    /// °/s, short enough to see a hand pick the body up. On the development set 0.25 s gives a
    /// BROAD mean of 1.71°, 1 s 1.71° (the default 1.70°).
    pub rest_window: T,
    /// Rest detector: the conditions must hold this long before rest is declared (s). Default
    /// 1.5 (VQF's `restMinT`): three of its windows, so that the pause between two strokes of a
    /// hand-held motion is not rest. Half and twice it change nothing on the development set.
    pub rest_min_time: T,
    /// Rest detector: allowed gyro std beyond its white noise (rad/s). Default 0.02 (1.1 °/s;
    /// VQF allows a 2 °/s deviation from its low-pass): a body on a table or on the ground with
    /// its motors off turns by less; a hand holding it still turns by more. On the development
    /// set half of it gives a BROAD mean of 1.69° (inclination 0.763°), twice it 1.73° (0.774°):
    /// the stricter detector gains a little by declaring rest less often, but a body must still be
    /// found at rest on a table whose gyro reads 1 °/s of vibration.
    pub rest_gyr_std: T,
    /// Rest detector: allowed accelerometer std beyond its white noise (m/s²). Default 0.2 (VQF:
    /// 0.5 m/s² from its low-pass): a body set down is still within that; a hand's tremor is
    /// not. Half and twice it change nothing on the development set.
    pub rest_acc_std: T,
    /// Rest detector: largest bias-corrected mean rate at rest (rad/s). Default 0.035 (2 °/s,
    /// twice [`Params::gyr_bias_init_std`]: a bias not yet learned must not keep the body from
    /// rest, a slow turn must). Half and twice it change nothing on the development set.
    pub rest_rate_max: T,
    /// Std of the true rate allowed at rest, added to the gyro noise of the
    /// zero-rate pseudo-measurement (rad/s). Default 0.002 (0.11 °/s: a building's or a
    /// table's sway is far less; the margin is for the rate a body turns at below the
    /// detector's thresholds). For a good gyro at rest it is most of the pseudo-measurement's
    /// noise (BROAD's white noise is 0.1 °/s per sample at 286 Hz, 0.06 °/s per fused sample).
    /// On the development set half of it gives a BROAD mean of 1.71°, twice it 1.70° (the
    /// default 1.70°; 16 0.69° in all three).
    pub rest_rate_std: T,
    /// Shortest interval between two fusions (s): the samples of a faster IMU are down-sampled
    /// to it (module docs, "Fusion rate"); 0 fuses every sample. Default 0.01 (100 Hz, the
    /// paper's loop rate): the attitude error's own time constants (tilt, heading) are a second
    /// and more, so fusing a 10 ms average instead of each sample loses nothing the filter could
    /// use, while a 1 kHz IMU costs a tenth of the updates.
    pub fusion_period: T,
    /// The gyro's full-scale range (rad/s, per axis): a reading at it is clipped, the true rate
    /// beyond it unknown (module docs, "Gyro clipping"). Default 0: learned from the data, at each
    /// end of each axis apart, as the largest magnitude that end has read and keeps for
    /// [`GYR_CLIP_REPEATS`](super::GYR_CLIP_REPEATS) samples in a row (a flat top) and at least
    /// 125 °/s, and forgotten when a larger one comes. Give the sensor's range when it is known (a
    /// gyro whose output is corrected for axis misalignment mixes its axes, so a clipped axis is
    /// not flat); a range above any rate (1e6) for none. A given range holds at every end.
    pub gyr_range: T,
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
            mag_innovation_mean_time: c(1.0),
            mag_innovation_mean_gate: c(5.0),
            mag_field_error: c(0.01),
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
            gyr_range: T::zero(),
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
    /// mag_field_error²
    pub(super) mag_field_var: T,
    /// cos of the dip gate
    pub(super) cos_dip_gate: T,
    /// rest_gyr_std² ((rad/s)²)
    pub(super) rest_gyr_var: T,
    /// rest_acc_std² ((m/s²)²)
    pub(super) rest_acc_var: T,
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
            mag_field_var: p.mag_field_error * p.mag_field_error,
            cos_dip_gate: p.mag_dip_gate.cos(),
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
    /// the rest detector's smoothing factor `min(1, dt/(rest_window + dt))`
    pub(super) rest_alpha: T,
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
            rest_alpha: T::zero(),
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
                rest_alpha: (dt / (p.rest_window + dt)).min(T::one()),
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
        close(k.rest_acc_var, 0.3 * 0.3, "rest_acc_std²");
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
            close(d.rest_alpha, dt / (0.4 + dt), "dt/(rest_window + dt)");
        }
    }
}
