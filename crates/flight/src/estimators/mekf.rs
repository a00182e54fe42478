//! Multiplicative (error-state) quaternion Kalman filter with gyro bias — valid
//! at every attitude (no Euler angles inside), for f32 on a board and f64 in
//! simulation.
//!
//! # State
//! The nominal state is the attitude `q` (body-to-world, NED ← FRD) and the gyro
//! bias `b` (rad/s, body). The filter's 6 error states ([`ATT`], [`BIAS`]) are
//!
//! ```text
//! q_true = q ⊗ Exp(δθ)      δθ: body-frame rotation vector (rad), right-multiplicative
//! b_true = b + δb           δb: rad/s
//! ```
//!
//! with covariance `P` (6×6). After each step the error estimate is folded into
//! `q` and `b` and reset to zero (the reset Jacobian `I − ½[δθ]×` is taken as `I`:
//! `|δθ|` per step is a fraction of a degree).
//!
//! # Propagation (gyro)
//! Gyro model `ω_m = ω + b + n_g`, bias random walk `ḃ = n_b`. With `ω = ω_m − b`
//! held over the step and `φ = ω dt`:
//!
//! ```text
//! q⁺ = q ⊗ Exp(φ)
//! δθ⁺ = Log( Exp(−φ) Exp(δθ) Exp(φ − δb dt) ) ≈ R(φ)ᵀ δθ − J_r(φ) dt δb − J_r(φ) dt n_g
//! δb⁺ = δb + n_b dt
//! ```
//!
//! so `Φ = [[A, B], [0, I]]` with `A = R(φ)ᵀ = Exp(−[φ]×)` and `B = −J_r(φ) dt`, the right Jacobian of SO(3)
//!
//! ```text
//! J_r(φ) = I − (1 − cos|φ|)/|φ|² [φ]× + (|φ| − sin|φ|)/|φ|³ [φ]×²
//! ```
//!
//! and, with the white-noise densities `σ_g` (rad/s/√Hz) and `σ_b` (rad/s/√s),
//! `Q = [[σ_g² dt + σ_b² dt³/3, −σ_b² dt²/2], [−σ_b² dt²/2, σ_b² dt]] ⊗ I₃` (the
//! `J_r` factor on the noise is dropped: it is a rotation to first order and
//! `σ_g² I` is isotropic). `P⁺ = Φ P Φᵀ + Q` is computed by 3×3 blocks
//! (`Mekf::propagate`).
//!
//! A gyro's errors are not all white: its scale-factor and cross-axis errors grow with the rate.
//! They enter `Q_θθ` as a white rate noise of density `s_g |ω| · √(1 s)`
//! ([`Params::gyr_scale_error`] `= s_g`): `σ_g² dt` becomes `(σ_g² + s_g² |ω|² · 1 s) dt`. Without
//! it the filter learns the gyro's white noise at rest (tiny on a good MEMS gyro), is certain of
//! its attitude during a fast turn, and stops listening to the magnetometer: on BROAD's slow and
//! fast rotations the heading drifted 4–8° with the reported 1σ at 0.1° (mean NEES in the hundreds).
//!
//! # Measurements
//! The accelerometer's two rows and the magnetometer's (or compass's) row are
//! fused together in one update, and the rest detector's three rows after them,
//! in the Joseph form `P ← (I − K H) P (I − K H)ᵀ + K R Kᵀ` with `S` factored by
//! Cholesky (`fuse_batch`); after all updates `P` is re-symmetrized and its
//! variances clamped ([`ATT_VAR_MIN`], [`ATT_VAR_MAX`], [`BIAS_VAR_MIN`],
//! [`BIAS_VAR_MAX`]).
//!
//! * **Accelerometer** — the direction of gravity. Predicted unit specific force
//!   `ĥ = −R̂ᵀ e_D` ([`specific_force_direction`]); with `R = R̂ Exp(δθ)`,
//!   `h(δθ) = Exp(−[δθ]×) ĥ ≈ ĥ + ĥ × δθ`. Projected on an orthonormal basis
//!   `(e₁, e₂)` of the plane normal to `ĥ` (`e₂ = ĥ × e₁`), the
//!   measurement `z = a/|a|` gives `y = (e₁·z, e₂·z)` and
//!   `H_θ = [−e₂ᵀ; e₁ᵀ]` (because `e₁ × ĥ = −e₂`, `e₂ × ĥ = e₁`),
//!   ([`acc_jacobian`]). The filter takes the world's horizontal axes seen in the body,
//!   `e₁ = R̂ᵀ e_N` and `e₂ = −R̂ᵀ e_E` (the first two rows of `R̂`: orthonormal at every
//!   attitude and free to compute), so `y = ((R̂ z)_N, −(R̂ z)_E)`; the noise being
//!   isotropic, any other basis ([`tangent_basis`] builds one from body axes) rotates `y`
//!   and `H_θ` alike and gives the same update. Noise `r = λ σ_a²/(dt g²)` per axis, `σ_a` the larger of
//!   [`Params::acc_noise_density`] and the density measured from successive samples ("Vibration"). Linear
//!   acceleration is not white noise, so `λ ≥ 1` adapts it:
//!   `λ = max(1, ν̄/`[`ACC_NIS_NOMINAL`]`)²` with `ν̄` the low-pass mean (time constant [`Params::acc_adapt_time`]) of the
//!   normalized innovation squared per degree of freedom `d²/2` computed with
//!   `λ = 1` (each sample's clamped at [`ACC_NIS_SAMPLE_MAX`]). A consistent filter
//!   has `ν̄ ≈ 1` (`λ = 1`, the optimal filter of the white-noise model); during
//!   motion the accelerometer is trusted less. Gated when `| |a| − g |` exceeds
//!   [`Params::acc_norm_gate`] and when the Mahalanobis distance of `y` (with the
//!   inflated noise) exceeds [`Params::acc_innovation_gate`]. A diverged filter
//!   needs no special recovery: its large innovations raise `λ` until they pass
//!   the gate, and it converges at the inflated gain — at full gain and without
//!   the innovation gate once the rest detector says the vehicle is still (`ν̄` is
//!   reset to 1 there: at rest an inconsistent accelerometer means a wrong tilt,
//!   not linear acceleration).
//!
//!   *Low-pass in the quasi-inertial frame* (as VQF): every sample's specific force
//!   is rotated into the estimated world frame, `R̂ a`, and low-passed there by a
//!   second-order Butterworth filter of time constant
//!   `τ = min(`[`Params::acc_lowpass_time`]`, `[`Params::acc_lowpass_fraction`]` · (σ_a/g)/σ_g)`
//!   (a fraction of the filter's own tilt time constant: short for a noisy gyro,
//!   long for a good one). The filter's states turn with every correction (`v ← v + φ × v`,
//!   `φ = R̂ δθ`), so they hold the past specific force as seen in the current
//!   estimate: linear accelerations average out and only the gyro drift within `τ`
//!   lags. The measurement `z` above is then the low-passed direction `R̂ᵀ lp/|lp|` —
//!   except at rest (no linear acceleration to average) and during the first `τ`
//!   after start-up, when it is the raw sample — and while the specific force shows no more
//!   variance about its low-pass than [`ACC_MOTION_RATIO`] times the measured white noise (mean over
//!   [`ACC_MOTION_TIME`]): without linear acceleration to average out the raw sample is the better
//!   measurement, white noise being what the Kalman update is optimal for (a hovering vehicle's
//!   vibration, the synthetic sequences). The consistency `ν̄` is then judged
//!   against `r₀ √(dt/(2τ))` instead of `r₀`: the geometric mean of the white noise's
//!   variance `r₀` and its variance after the low-pass, `r₀ dt/(2τ)` (the low-passed
//!   noise is smaller but correlated over `τ`). The norm gate stays on the raw sample.
//! * **Vibration** — the accelerometer's white noise is measured from successive samples: for white
//!   noise of per-axis variance `σ²`, `E|a_k − a_{k−1}|² = 6σ²`, while a smooth motion moves the
//!   reading little from one sample to the next (on BROAD's hand-held motions at 286 Hz the measured
//!   density stays at 0.003–0.06 m/s²/√Hz; a hovering vehicle's vibration reads 0.27). The low-pass
//!   mean (time constant [`NOISE_METER_TIME`]) gives `σ_a,meas² = mean · dt`, and the update uses the
//!   larger of it and [`Params::acc_noise_density`]: a vibrating vehicle's accelerometer is trusted
//!   as little as it deserves, a quiet one as much as the parameter allows.
//! * **Gyro noise learned at rest** — with [`Params::gyr_noise_from_rest`], the gyro's
//!   per-sample variance measured by the rest detector gives its white-noise density,
//!   `σ_g² = var · dt / 3`; the smallest value seen is used, never above
//!   [`Params::gyr_noise_density`] (which is the prior for a sensor never seen at rest).
//! * **3-axis magnetometer** — heading only (it must never tilt the estimate:
//!   magnetic disturbances are common, gravity is not). The reference field's
//!   norm and dip are learned over the first [`Params::mag_ref_learn_time`] after
//!   initialization, from samples whose accelerometer agrees with the tilt
//!   ([`MAG_LEARN_NIS_MAX`]); its horizontal direction in the world frame is
//!   [`Params::mag_declination`] (world x = magnetic north by default), and is learned
//!   from the estimate only after a re-adoption or when the filter started without a
//!   magnetic reading. (Learning it after every start would lock the start's heading
//!   error in for good: on BROAD that was a 1–4° heading offset.) With
//!   `w = R̂ m` the horizontal angle `α(w) = atan2(w_y, w_x)` and
//!   `y = wrap(α_ref − α(w))`; with `φ = R̂ δθ` (world) and `dw = φ × w`,
//!   `∂α/∂φ = (−w_z w_x/n, −w_z w_y/n, 1)`, `n = w_x² + w_y²`
//!   ([`mag_heading_jacobian`]): `H_θ = (∂α/∂φ) R̂`, tilt part included, so the
//!   innovation variance `s = H P Hᵀ + r` knows how much of `y` the tilt uncertainty
//!   explains (`|w_z|/√n = tan(dip)`: 2.6 at a dip of 69°), and the gain uses the
//!   tilt–heading covariance. The correction is heading only: the gain's attitude and
//!   bias parts are projected on the rotation about world down, `K ← u uᵀ K` with
//!   `u = R̂ᵀ e_D` (`fuse_heading`; the Joseph form holds for any gain).
//!   Noise `r = (σ_m²/dt + σ_t² |ω|²)/(n/|w|²)`: white noise plus the turn of the field
//!   during the magnetometer's timing uncertainty `σ_t` ([`Params::mag_timing_std`]).
//!   *Magnetic disturbances* (after VQF, Laidig & Seel 2023, section 2.4): the norm and dip of the
//!   current field, low-passed over [`MAG_CURRENT_TIME`], are compared with the reference's;
//!   outside [`Params::mag_norm_gate`] (relative) or [`Params::mag_dip_gate`] the field is
//!   disturbed, and it is fused again only after it has passed both for
//!   [`Params::mag_min_undisturbed_time`] without a break (a disturbance's field wanders through the
//!   gates now and then). While undisturbed the reference norm and dip follow the field with time
//!   constant [`Params::mag_ref_time`] (the field differs a few percent between the places a body
//!   moves through). A field consistent with itself for [`Params::mag_new_time`] while the body
//!   turns faster than [`MAG_NEW_MIN_RATE`] gives the reference its norm and dip (the environment
//!   changed; the reference heading is kept, as in VQF, unless the new field points further from
//!   it than a gated disturbance can turn it, `mag_norm_gate` rad: then it is a new place's field
//!   and its heading is taken from the estimate, without a jump), and so does one consistent for as long
//!   after [`Params::mag_max_rejection_time`] of rejection, turning or not. (An earlier version
//!   re-learned the whole reference, heading included, after 60 s of rejection: on BROAD's trial 33
//!   the attached magnet's field became the reference, and the heading error reached 9°.) The norm
//!   gate is relative to the horizontal field, `|m| cos dip` (a disturbance of norm δ turns the
//!   heading by up to δ/(|m| cos dip)). A field
//!   that passes these tests but whose heading innovation exceeds [`Params::mag_innovation_gate`]
//!   standard deviations is not fused — a magnet attached to the body gives such fields at some
//!   attitudes — unless such fields add up to [`Params::mag_innovation_gate_time`] (then the
//!   heading, not the field, is wrong). Meanwhile the heading is the gyro's, with its bias.
//! * **Magnetometer delay** — a magnetometer is often a separate chip, sampled and
//!   filtered apart from the gyro, so its reading lags: on BROAD's IMU by 13 ms, which at
//!   600 °/s is a 8° heading error. The filter estimates the delay `δ` online and reads the
//!   field of now from the delayed sample, `m(t) ≈ m(t − δ̂) − δ̂ ω × m` (the body-frame field
//!   turns by `−ω × m`). The heading innovation `y` then depends on the delay's error as
//!   `y ≈ s (δ − δ̂)` with `s = ∂α/∂δ̂ = (w_y d_x − w_x d_y)/n`, `d = R̂ (ω × m)`: a scalar
//!   Kalman filter with prior std [`Params::mag_delay_std`] updates `δ̂` from each fused
//!   reading (noise `r` as above), clamped to ±[`MAG_DELAY_MAX`], its variance kept above
//!   [`MAG_DELAY_VAR_MIN`]. Both `y` and `s` are high-passed first (time constant
//!   [`MAG_DELAY_HIGHPASS_TIME`]): a slow heading error during a steady turn (constant `s`)
//!   looks like a delay, and only the rate's changes tell them apart. [`Mekf::mag_delay`]
//!   reports the estimate. It is learned only from fields undisturbed for [`MAG_DELAY_TRUST_TIME`]:
//!   the delay is the sensor's and constant, and a disturbed field's innovations (BROAD's trial 35,
//!   a magnet attached to the IMU) had pulled the estimate to −45 ms. The attitude's own update does not know the delay's error
//!   (the two are fused apart, the heading innovation feeds both).
//! * **2-axis compass** (paper eq. 10: a body-fixed sensor reading the body
//!   x, y components of a horizontal north `N^I = e_N`). Predicted reading
//!   `n̂ = R̂ᵀ e_N` ([`compass_angle`]), measured `z = atan2(y, x)`,
//!   `h = atan2(n̂_y, n̂_x)`. With `dn = n̂ × δθ`,
//!   `∂h/∂δθ = (n_x n_z, n_y n_z, −(n_x² + n_y²)) / (n_x² + n_y²)`
//!   ([`compass_jacobian`]); level, this is `−ψ` of eq. (10). As for the
//!   magnetometer only the heading component is fused. Rejected when
//!   `n_x² + n_y² <` [`COMPASS_HORIZONTAL_MIN`] (the body is tilted so far that the
//!   2 axes see little of the field).
//! * **Rest** — a rest detector ([`RestDetector`]: low-pass mean and variance of
//!   gyro and accelerometer over [`Params::rest_window`], held for
//!   [`Params::rest_min_time`]) adds the zero-rate pseudo-measurement
//!   `ω_m = b + n_g` (`H = [0, I]`), which learns the bias on all three axes,
//!   heading included, even without a magnetometer.
//!
//! # Start-up
//! On the first sample with a usable accelerometer the attitude is set by TRIAD
//! (accelerometer + magnetometer/compass, [`crate::calibration::attitude_from_acc_mag`])
//! and that sample's gyro is not integrated (it drives the step before t₀) —
//! unless [`AttitudeEstimator::initialize`] was called first.
//!
//! # Example
//! ```
//! use hoverlab_flight::estimators::mekf::{Mekf, Params};
//! use hoverlab_flight::{AttitudeEstimator, ImuSample, MagReading};
//! use nalgebra::Vector3;
//!
//! let mut f = Mekf::new(Params::<f64>::default());
//! let s = ImuSample::new(0.01, Vector3::zeros(), Vector3::new(0.0, 0.0, -9.81))
//!     .with_mag(MagReading::Mag3(Vector3::new(0.5, 0.0, 0.8)));
//! let mut est = f.update(&s);
//! for _ in 0..100 {
//!     est = f.update(&s);
//! }
//! assert!(est.q_body_to_world.angle() < 1e-6);
//! assert!(est.heading_observable);
//! ```

use super::AttitudeEstimator;
use crate::attitude::{asin_fast, atan2_fast};
use crate::calibration::attitude_from_acc_mag;
use crate::types::{
    AttitudeCovariance, AttitudeEstimate, EstimateFlags, Euler, Float, Health, ImuSample, MagReading, c,
    usable_gyro_step, usable_vector,
};
use nalgebra::{Matrix3, Matrix6, Quaternion, UnitQuaternion, Vector2, Vector3, Vector6};

/// First index of the attitude error δθ (body rotation vector, rad) in the error state.
pub const ATT: usize = 0;
/// First index of the gyro-bias error δb (rad/s) in the error state.
pub const BIAS: usize = 3;

/// Smallest attitude error variance kept in `P` (rad²): (0.0006°)².
pub const ATT_VAR_MIN: f64 = 1e-10;
/// Largest attitude error variance kept in `P` (rad²): a heading never seen is
/// about uniform on (−π, π] (variance π²/3); beyond this the linearization means nothing.
pub const ATT_VAR_MAX: f64 = 4.0;
/// Smallest gyro-bias variance kept in `P` ((rad/s)²): (0.0006 °/s)².
pub const BIAS_VAR_MIN: f64 = 1e-10;
/// Largest gyro-bias variance kept in `P` ((rad/s)²): (5.7 °/s)².
pub const BIAS_VAR_MAX: f64 = 1e-2;
/// The magnetic reference is learned only from samples whose accelerometer agrees
/// with the tilt: normalized innovation squared per degree of freedom at most this
/// (`d² ≤ 9`, 99 % of consistent samples) and no noise inflation.
pub const MAG_LEARN_NIS_MAX: f64 = 4.5;
/// The accelerometer noise is inflated when the mean normalized innovation squared
/// per degree of freedom exceeds this (a consistent filter has 1; a 1-s mean of
/// 100 samples stays below 1.5 but for a 4σ fluctuation).
pub const ACC_NIS_NOMINAL: f64 = 1.5;
/// Largest normalized innovation squared per degree of freedom one accelerometer
/// sample adds to the mean (an outlier must not blind the filter for seconds).
pub const ACC_NIS_SAMPLE_MAX: f64 = 100.0;
/// Below this `|φ|` (rad) `J_r(φ)` is evaluated by its Taylor series (exact to f64 rounding there).
pub const SERIES_ANGLE: f64 = 0.1;
/// A compass (2 axes) is rejected when the horizontal field fraction it sees,
/// `n_x² + n_y²`, is below this (tilt beyond 60°).
pub const COMPASS_HORIZONTAL_MIN: f64 = 0.25;
/// Largest magnetometer delay the filter estimates (s), either sign.
pub const MAG_DELAY_MAX: f64 = 0.1;
/// Time constant of the high-pass applied to the heading innovation and its delay
/// sensitivity before they update the delay (s).
pub const MAG_DELAY_HIGHPASS_TIME: f64 = 1.0;
/// The magnetometer delay is learned only from fields undisturbed for this long (s).
pub const MAG_DELAY_TRUST_TIME: f64 = 5.0;
/// Smallest variance of the delay estimate (s²): (0.1 ms)², so it keeps following slowly.
pub const MAG_DELAY_VAR_MIN: f64 = 1e-8;
/// Time constant of the low-pass of the current field's norm and dip that the gates judge (s), as VQF.
pub const MAG_CURRENT_TIME: f64 = 0.05;
/// The candidate reference counts time only while the body turns faster than this (rad/s, 20 °/s
/// as VQF): a new field seen from one attitude only may be a disturbance that moves with the body.
pub const MAG_NEW_MIN_RATE: f64 = 0.349;
/// A magnetometer is rejected when the horizontal fraction of the field, `n/|w|²`,
/// is below this (field within ~6° of vertical: no heading).
pub const MAG_HORIZONTAL_MIN: f64 = 0.01;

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
    /// Initial gyro-bias std per axis (rad/s). Default 0.0175 (1 °/s, DESIGN.md).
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
            compass_noise_density: c::<T>(0.125).sqrt() * c::<T>(1f64.to_radians()),
            rest_window: c(0.5),
            rest_min_time: c(1.5),
            rest_gyr_std: c(0.02),
            rest_acc_std: c(0.2),
            rest_rate_max: c(2f64.to_radians()),
            rest_rate_std: c(0.002),
        }
    }
}

/// Quantities derived once from [`Params`] (squares, so the per-sample path has no powers).
#[derive(Clone, Copy, Debug, PartialEq)]
struct Coefficients<T> {
    /// σ_g² ((rad/s)²/Hz)
    gyr_psd: T,
    /// σ_b² ((rad/s)²/s)
    bias_psd: T,
    /// s_g² · (1 s): the rate-proportional gyro error's PSD per (rad/s)² of rate (s)
    gyr_scale_psd: T,
    /// σ_a²/g² (1/Hz): direction noise density squared of the normalized accelerometer
    acc_dir_psd: T,
    /// acc_innovation_gate²
    acc_gate2: T,
    /// 1/g² (s⁴/m²)
    inv_g2: T,
    /// σ_a² ((m/s²)²/Hz)
    acc_psd: T,
    /// σ_m² (1/Hz)
    mag_psd: T,
    /// compass heading density² (rad²/Hz)
    compass_psd: T,
    /// cos of the dip gate
    cos_dip_gate: T,
    /// rest_gyr_std² ((rad/s)²)
    rest_gyr_var: T,
    /// 6 σ_g² ((rad/s)²/Hz): twice the 3-axis white-noise variance, times dt
    rest_gyr_noise: T,
    /// rest_acc_std² ((m/s²)²)
    rest_acc_var: T,
    /// 6 σ_a² ((m/s²)²/Hz)
    rest_acc_noise: T,
    /// rest_rate_max² ((rad/s)²)
    rest_rate_max2: T,
    /// rest_rate_std² ((rad/s)²)
    rest_rate_var: T,
}

impl<T: Float> Coefficients<T> {
    fn new(p: &Params<T>) -> Self {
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
struct DtCache<T> {
    /// the `dt` the others were computed for (s; 0: none yet — a usable `dt` is positive)
    dt: T,
    /// σ_b² dt³/3: the bias random walk's part of `Q_θθ`
    q_tt_bias: T,
    /// −σ_b² dt²/2: `Q_θb`
    q_tb: T,
    /// σ_b² dt: `Q_bb`
    q_bb: T,
    /// accelerometer direction noise variance `r₀ = σ_a²/(g² dt)`
    acc_r0: T,
    /// the innovation-consistency mean's smoothing factor `dt/(acc_adapt_time + dt)`
    acc_nis_alpha: T,
    /// compass heading noise variance `compass_psd/dt`
    compass_r: T,
    /// magnetometer direction white-noise variance `σ_m²/dt`
    mag_r: T,
    /// the delay estimate's high-pass smoothing factor `dt/(MAG_DELAY_HIGHPASS_TIME + dt)`
    mag_delay_alpha: T,
    /// the zero-rate pseudo-measurement's noise variance `σ_g²/dt + rest_rate_std²`
    zero_rate_r: T,
    /// the rest detector's smoothing factor `min(1, dt/(rest_window + dt))`
    rest_alpha: T,
    /// the rest detector's gyro variance threshold `rest_gyr_std² + 6 σ_g²/dt`
    rest_gyr_th: T,
    /// the rest detector's accelerometer variance threshold `rest_acc_std² + 6 σ_a²/dt`
    rest_acc_th: T,
}

impl<T: Float> DtCache<T> {
    /// An empty cache (filled by the first [`DtCache::refresh`]).
    fn new() -> Self {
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
    fn refresh(&mut self, p: &Params<T>, k: &Coefficients<T>, dt: T) {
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

/// Rest detector: first-order low-pass mean and variance (time constant
/// `rest_window`) of the gyro and the accelerometer; at rest when, for
/// `rest_min_time`, the gyro variance is below `rest_gyr_std² + 2·3 σ_g²/dt`,
/// the accelerometer variance below `rest_acc_std² + 2·3 σ_a²/dt` (allowance
/// plus twice the white noise's expected variance, 3 axes), and the
/// bias-corrected mean rate below `rest_rate_max`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RestDetector<T: Float> {
    gyr_mean: Vector3<T>,
    acc_mean: Vector3<T>,
    gyr_var: T,
    acc_var: T,
    /// time the rest conditions have held (s)
    still_time: T,
    /// samples seen, saturating at 2 (the first sets the means, the second the variances)
    primed: u8,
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
    fn update(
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

/// The learned magnetic reference and its gating state.
#[derive(Clone, Copy, Debug, PartialEq)]
struct MagReference<T: Float> {
    /// running sum of unit field directions in the world frame
    dir_sum_world: Vector3<T>,
    /// running sum of field norms
    norm_sum: T,
    /// number of samples in the sums
    count: T,
    /// time spent learning (s)
    learn_time: T,
    /// mean norm (any unit)
    norm: T,
    /// sin of the dip (positive: field points down)
    sin_dip: T,
    /// cos of the dip
    cos_dip: T,
    /// cos and sin of the heading of the horizontal field in the world frame
    heading_cos: T,
    heading_sin: T,
    /// continuous time the magnetometer has been gated out (s)
    rejected_time: T,
    /// time the heading innovation gate has rejected fields that passed the other gates (s)
    inn_rejected_time: T,
    /// low-pass norm and dip (rad) of the current field ([`MAG_CURRENT_TIME`])
    norm_lp: T,
    dip_lp: T,
    /// the reference dip (rad)
    dip: T,
    /// time the field has passed the gates without a break (s)
    undisturbed_time: T,
    /// the candidate has agreed with the field this long, turning or not (s)
    cand_still_time: T,
    /// the candidate's mean horizontal direction (world x, y of `w/|w|`)
    dir_lp: Vector2<T>,
    /// candidate reference: norm, dip (rad), and the time the field has agreed with it while turning (s)
    cand_norm: T,
    cand_dip: T,
    cand_time: T,
    /// time since the last fused magnetic reading (s)
    since_fused: T,
    /// a magnetic reading was fused since the reset
    ever_fused: bool,
    /// the reference heading is learned too (after a re-adoption, or when the filter started
    /// without a magnetic reading); otherwise it is [`Params::mag_declination`]
    learn_heading: bool,
}

impl<T: Float> MagReference<T> {
    fn new(declination: T) -> Self {
        let (heading_sin, heading_cos) = declination.sin_cos();
        Self {
            dir_sum_world: Vector3::zeros(),
            norm_sum: T::zero(),
            count: T::zero(),
            learn_time: T::zero(),
            norm: T::zero(),
            sin_dip: T::zero(),
            cos_dip: T::one(),
            heading_cos,
            heading_sin,
            rejected_time: T::zero(),
            inn_rejected_time: T::zero(),
            norm_lp: T::zero(),
            dip_lp: T::zero(),
            dip: T::zero(),
            undisturbed_time: T::zero(),
            cand_still_time: T::zero(),
            dir_lp: Vector2::zeros(),
            cand_norm: T::zero(),
            cand_dip: T::zero(),
            cand_time: T::zero(),
            since_fused: T::zero(),
            ever_fused: false,
            learn_heading: false,
        }
    }

    fn learning(&self, p: &Params<T>) -> bool {
        self.learn_time < p.mag_ref_learn_time
    }

    /// Add one field sample (`w` = field in the world frame by the current estimate).
    fn learn(&mut self, w: &Vector3<T>, dt: T) {
        let nrm = w.norm();
        self.dir_sum_world += w / nrm;
        self.norm_sum += nrm;
        self.count += T::one();
        self.learn_time += dt;
        let d = self.dir_sum_world / self.count;
        self.norm = self.norm_sum / self.count;
        let dn = d.norm();
        self.sin_dip = d.z / dn;
        self.cos_dip = (d.x * d.x + d.y * d.y).sqrt() / dn;
        self.dip = asin_fast(self.sin_dip);
        self.norm_lp = self.norm;
        self.dip_lp = self.dip;
        self.undisturbed_time = T::zero();
        if self.learn_heading {
            let dh = (d.x * d.x + d.y * d.y).sqrt();
            if dh > T::zero() {
                self.heading_cos = d.x / dh;
                self.heading_sin = d.y / dh;
            }
        }
    }
}

/// The magnetometer-delay estimate (module docs, "Magnetometer delay"): a scalar Kalman filter
/// on `δ` fed by the high-passed heading innovation and its sensitivity to `δ`.
#[derive(Clone, Copy, Debug, PartialEq)]
struct MagDelay<T: Float> {
    /// the estimate δ̂ (s)
    delay: T,
    /// its variance (s²)
    var: T,
    /// low-pass mean of the heading innovation (rad)
    y_mean: T,
    /// low-pass mean of its sensitivity to the delay (rad/s)
    s_mean: T,
}

impl<T: Float> MagDelay<T> {
    /// No delay, with prior std `std` (s).
    fn new(std: T) -> Self {
        Self {
            delay: T::zero(),
            var: std * std,
            y_mean: T::zero(),
            s_mean: T::zero(),
        }
    }

    /// One fused reading: heading innovation `y ≈ s (δ − δ̂)` of noise variance `r`, both
    /// high-passed with smoothing factor `alpha` so that a slow heading error (a steady turn
    /// has a constant `s`) is not taken for a delay.
    fn update(&mut self, y: T, s: T, r: T, alpha: T) {
        self.y_mean += (y - self.y_mean) * alpha;
        self.s_mean += (s - self.s_mean) * alpha;
        let (yh, sh) = (y - self.y_mean, s - self.s_mean);
        let v = self.var;
        let den = sh * sh * v + r;
        // written so that a zero or NaN innovation variance leaves the delay as it is
        if den > T::zero() {
            let gain = v * sh / den;
            let limit: T = c(MAG_DELAY_MAX);
            self.delay = (self.delay + gain * yh).max(-limit).min(limit);
            self.var = (v - gain * sh * v).max(c(MAG_DELAY_VAR_MIN));
        }
    }
}

/// The white-noise level of a 3-axis sensor measured from successive samples (module docs,
/// "Vibration"): for white noise of per-axis variance `σ²`, `E|a_k − a_{k−1}|² = 6 σ²`, while a
/// smooth motion changes the reading little from one sample to the next. The mean is a low-pass of
/// time constant [`NOISE_METER_TIME`]; the density is `σ² dt`.
#[derive(Clone, Copy, Debug, PartialEq)]
struct NoiseMeter<T: Float> {
    prev: Vector3<T>,
    /// low-pass mean of `|Δa|²/6 · dt` (unit²/Hz)
    psd: T,
    /// samples seen, saturating at 2
    primed: u8,
}

impl<T: Float> NoiseMeter<T> {
    fn new() -> Self {
        Self {
            prev: Vector3::zeros(),
            psd: T::zero(),
            primed: 0,
        }
    }

    /// Feed one valid reading.
    fn push(&mut self, v: &Vector3<T>, dt: T) {
        if self.primed > 0 {
            let x = (v - self.prev).norm_squared() * dt * c::<T>(1.0 / 6.0);
            if self.primed == 1 {
                self.psd = x;
                self.primed = 2;
            } else {
                self.psd += (x - self.psd) * (dt / (c::<T>(NOISE_METER_TIME) + dt));
            }
        } else {
            self.primed = 1;
        }
        self.prev = *v;
    }

    /// The measured noise PSD (unit²/Hz; 0 before two samples).
    fn psd(&self) -> T {
        if self.primed == 2 { self.psd } else { T::zero() }
    }
}

/// The low-passed specific force is fused (instead of the raw sample) while the variance about
/// the low-pass exceeds this many times the white noise's: there is linear acceleration to average.
pub const ACC_MOTION_RATIO: f64 = 1.5;
/// Time constant of that variance's mean (s).
pub const ACC_MOTION_TIME: f64 = 1.0;
/// Time constant of the accelerometer's measured white-noise level (s).
pub const NOISE_METER_TIME: f64 = 10.0;

/// Everything of [`Mekf`] that evolves.
#[derive(Clone, Copy, Debug, PartialEq)]
struct State<T: Float> {
    q: UnitQuaternion<T>,
    bias: Vector3<T>,
    p: Matrix6<T>,
    initialized: bool,
    /// low-pass mean of the accelerometer's normalized innovation squared per dof (–)
    acc_nis: T,
    /// low-pass mean of the per-axis variance of the specific force about its low-pass ((m/s²)²)
    acc_motion_var: T,
    /// this step's accelerometer agreed with the tilt (see [`MAG_LEARN_NIS_MAX`])
    tilt_consistent: bool,
    /// the two state vectors (transposed direct form II) of the low-pass filter of the
    /// specific force in the estimated world frame (m/s²); its output is computed, and
    /// used, in the same step
    acc_lp_s: [Vector3<T>; 2],
    /// the low-pass filter has been started
    acc_lp_primed: bool,
    /// the low-pass coefficients `(τ, dt, b₀, a₁, a₂)` they were computed for
    acc_lp_coef: [T; 5],
    /// `√(dt/(2τ))` for the `(τ, dt)` of `acc_lp_coef`
    acc_lp_kappa: T,
    /// time since the low-pass filter was started (s)
    acc_lp_age: T,
    /// the gyro PSD `acc_tau` was computed for (−1: none yet)
    acc_tau_psd: T,
    /// the low-pass time constant in use for `acc_tau_psd` (s)
    acc_tau: T,
    /// gyro white-noise PSD in use: the parameter's, or less as measured at rest ((rad/s)²/Hz)
    gyr_psd: T,
    /// the magnetometer's delay behind the gyro, as estimated
    mag_delay: MagDelay<T>,
    /// the accelerometer's white noise, measured from successive samples
    acc_noise: NoiseMeter<T>,
    /// the quantities that depend on `dt` only, for the last `dt`
    dtc: DtCache<T>,
    mag: MagReference<T>,
    rest: RestDetector<T>,
    flags: EstimateFlags,
    health: Health,
}

/// The multiplicative quaternion Kalman filter (see the module docs for the model).
#[derive(Clone, Debug, PartialEq)]
pub struct Mekf<T: Float> {
    params: Params<T>,
    coef: Coefficients<T>,
    state: State<T>,
}

impl<T: Float> Mekf<T> {
    /// A filter with the given tuning; it initializes itself from its first sample.
    pub fn new(params: Params<T>) -> Self {
        let coef = Coefficients::new(&params);
        let state = Self::initial_state(&params, UnitQuaternion::identity(), Vector3::zeros(), false);
        Self { params, coef, state }
    }

    /// The tuning.
    pub fn params(&self) -> &Params<T> {
        &self.params
    }

    /// The error covariance `P` (6×6, indices [`ATT`], [`BIAS`]).
    pub fn covariance(&self) -> &Matrix6<T> {
        &self.state.p
    }

    /// The gyro white-noise density in use (rad/s/√Hz): [`Params::gyr_noise_density`], or
    /// less once measured at rest.
    pub fn gyr_noise_density(&self) -> T {
        self.state.gyr_psd.sqrt()
    }

    /// The estimated delay of the magnetometer behind the gyro (s) and its std (module docs,
    /// "Magnetometer delay").
    pub fn mag_delay(&self) -> (T, T) {
        (self.state.mag_delay.delay, self.state.mag_delay.var.sqrt())
    }

    /// The magnetic reference in use: norm (the magnetometer's unit) and dip (rad, positive
    /// down), and whether the current field counts as disturbed; `None` before one was learned.
    pub fn mag_reference(&self) -> Option<(T, T, bool)> {
        let m = &self.state.mag;
        (m.count > T::zero()).then_some((m.norm, m.dip, m.undisturbed_time < self.params.mag_min_undisturbed_time))
    }

    /// Whether the filter has an attitude yet (from TRIAD or [`AttitudeEstimator::initialize`]).
    pub fn is_initialized(&self) -> bool {
        self.state.initialized
    }

    fn initial_state(p: &Params<T>, q: UnitQuaternion<T>, bias: Vector3<T>, initialized: bool) -> State<T> {
        let mut cov = Matrix6::zeros();
        let att_var = p.attitude_init_std * p.attitude_init_std;
        let bias_var = p.gyr_bias_init_std * p.gyr_bias_init_std;
        for i in 0..3 {
            cov[(ATT + i, ATT + i)] = att_var;
            cov[(BIAS + i, BIAS + i)] = bias_var;
        }
        State {
            q,
            bias,
            p: cov,
            initialized,
            tilt_consistent: false,
            acc_nis: T::one(),
            acc_motion_var: T::zero(),
            acc_lp_s: [Vector3::zeros(); 2],
            acc_lp_primed: false,
            acc_lp_coef: [T::zero(); 5],
            acc_lp_kappa: T::zero(),
            acc_lp_age: T::zero(),
            acc_tau_psd: -T::one(),
            acc_tau: T::zero(),
            gyr_psd: p.gyr_noise_density * p.gyr_noise_density,
            mag_delay: MagDelay::new(p.mag_delay_std),
            acc_noise: NoiseMeter::new(),
            dtc: DtCache::new(),
            mag: MagReference::new(p.mag_declination),
            rest: RestDetector::new(),
            flags: EstimateFlags::default(),
            health: Health::default(),
        }
    }

    /// `P ← Φ P Φᵀ + Q` by 3×3 blocks (module docs, "Propagation"), and `q ← q ⊗ Exp(ω dt)`.
    fn propagate(&mut self, omega: &Vector3<T>, dt: T) {
        let (a, b, dq) = error_transition(omega, dt);
        let p = &mut self.state.p;
        let ptt = p.fixed_view::<3, 3>(ATT, ATT).into_owned();
        let ptb = p.fixed_view::<3, 3>(ATT, BIAS).into_owned();
        let pbb = p.fixed_view::<3, 3>(BIAS, BIAS).into_owned();
        // Pθb⁺ = A Pθb + B Pbb ;  Pθθ⁺ = (A Pθθ + B Pbθ) Aᵀ + Pθb⁺ Bᵀ  (Pbθ = Pθbᵀ)
        let x = mul3(&a, &ptb) + mul3(&b, &pbb);
        let y = mul3(&a, &ptt) + mul3_bt(&b, &ptb);
        // Pθθ⁺ is symmetric: its upper triangle, mirrored
        let mut ptt_new = Matrix3::zeros();
        for i in 0..3 {
            for j in i..3 {
                let v = y[(i, 0)] * a[(j, 0)]
                    + y[(i, 1)] * a[(j, 1)]
                    + y[(i, 2)] * a[(j, 2)]
                    + x[(i, 0)] * b[(j, 0)]
                    + x[(i, 1)] * b[(j, 1)]
                    + x[(i, 2)] * b[(j, 2)];
                ptt_new[(i, j)] = v;
                ptt_new[(j, i)] = v;
            }
        }
        let mut ptb_new = x;
        let mut pbb_new = pbb;
        let dtc = &self.state.dtc;
        let q_tt = (self.state.gyr_psd + self.coef.gyr_scale_psd * omega.norm_squared()) * dt + dtc.q_tt_bias;
        let (q_tb, q_bb) = (dtc.q_tb, dtc.q_bb);
        for i in 0..3 {
            ptt_new[(i, i)] += q_tt;
            ptb_new[(i, i)] += q_tb;
            pbb_new[(i, i)] += q_bb;
        }
        p.fixed_view_mut::<3, 3>(ATT, ATT).copy_from(&ptt_new);
        p.fixed_view_mut::<3, 3>(ATT, BIAS).copy_from(&ptb_new);
        p.fixed_view_mut::<3, 3>(BIAS, ATT).copy_from(&ptb_new.transpose());
        p.fixed_view_mut::<3, 3>(BIAS, BIAS).copy_from(&pbb_new);
        self.state.q *= dq;
    }

    /// The accelerometer update (module docs); returns whether it was fused.
    fn fuse_acc(&mut self, acc: &Vector3<T>, r_bw: &Matrix3<T>, dt: T, rows: &mut Rows<T>) -> bool {
        self.state.tilt_consistent = false;
        let nrm2 = acc.norm_squared();
        let nrm = nrm2.sqrt();
        // τ changes only with the gyro PSD (learned at rest): computed again only then
        if self.state.acc_tau_psd != self.state.gyr_psd {
            self.state.acc_tau_psd = self.state.gyr_psd;
            self.state.acc_tau = self
                .params
                .acc_lowpass_time
                .min(self.params.acc_lowpass_fraction * (self.coef.acc_dir_psd / self.state.gyr_psd).sqrt());
        }
        let tau = self.state.acc_tau;
        // the low-pass output is used once it has seen a time constant of samples, and not at rest
        let mut lowpassed = tau > T::zero() && !self.state.flags.at_rest && self.state.acc_lp_age >= tau;
        // the specific force in the estimated world frame, R̂ a
        let w = mul3v(r_bw, acc);
        // the measured direction in the world frame is R̂ z = v/|v|, v = R̂ a or its low-pass;
        // y = (e₁·z, e₂·z) with e₁ = R̂ᵀ e_N, e₂ = −R̂ᵀ e_E (module docs) is the north and minus
        // the east component of v/|v|. Kept as v_h = (v_N, −v_E) and 1/|v|² (y = v_h/|v|):
        // the innovation consistency below needs no square root
        let (v_h, inv_v2) = if tau > T::zero() {
            let st = &mut self.state;
            if st.acc_lp_coef[0] != tau || st.acc_lp_coef[1] != dt {
                st.acc_lp_coef = butterworth2(tau, dt);
                st.acc_lp_kappa = (dt / (tau + tau)).sqrt();
            }
            let [_, _, b0, a1, a2] = st.acc_lp_coef;
            st.acc_lp_age += dt;
            let lp = if st.acc_lp_primed {
                let out = w * b0 + st.acc_lp_s[0];
                st.acc_lp_s[0] = w * (b0 + b0) - out * a1 + st.acc_lp_s[1];
                st.acc_lp_s[1] = w * b0 - out * a2;
                out
            } else {
                st.acc_lp_s = [w * (T::one() - b0), w * (b0 - a2)];
                st.acc_lp_primed = true;
                w
            };
            // linear acceleration shows as more variance about the low-pass than the white noise
            // measured from successive samples has; without it the raw sample is the better
            // measurement (white noise is what the Kalman update is optimal for)
            let hp = (w - lp).norm_squared() * c::<T>(1.0 / 3.0);
            st.acc_motion_var += (hp - st.acc_motion_var) * (dt / (c::<T>(ACC_MOTION_TIME) + dt));
            let noise_var = st.acc_noise.psd().max(self.coef.acc_psd) / dt;
            lowpassed = lowpassed && st.acc_motion_var > c::<T>(ACC_MOTION_RATIO) * noise_var;
            if !lowpassed {
                // no linear acceleration to average out (at rest, or only white noise): the raw sample, without lag
                (Vector2::new(w.x, -w.y), T::one() / nrm2)
            } else {
                (Vector2::new(lp.x, -lp.y), T::one() / lp.norm_squared())
            }
        } else {
            (Vector2::new(w.x, -w.y), T::one() / nrm2)
        };
        if (nrm - self.params.gravity).abs() > self.params.acc_norm_gate {
            self.state.health.gated_acc += 1;
            return false;
        }
        // the tangent basis of ĥ = −R̂ᵀ e_D in the world's horizontal axes: e₁ = R̂ᵀ e_N and
        // −e₂ = R̂ᵀ e_E are the first two rows of R̂ (orthonormal at every attitude); H_θ = [−e₂ᵀ; e₁ᵀ]
        let e1 = r_bw.row(0).transpose();
        let e2 = -r_bw.row(1).transpose();
        // the accelerometer's white noise: the parameter's, or more as measured (vibration)
        let r0 = self
            .state
            .dtc
            .acc_r0
            .max(self.state.acc_noise.psd() * self.coef.inv_g2 / dt);
        // H Pθθ Hᵀ (2×2)
        let p = &self.state.p;
        let pe = |e: &Vector3<T>| -> Vector3<T> {
            Vector3::from_fn(|i, _| p[(ATT + i, ATT)] * e.x + p[(ATT + i, ATT + 1)] * e.y + p[(ATT + i, ATT + 2)] * e.z)
        };
        let (pe1, pe2) = (pe(&e1), pe(&e2));
        let (c00, c01, c11) = (e2.dot(&pe2), -e2.dot(&pe1), e1.dot(&pe1));
        // yᵀ S⁻¹ y for S = H Pθθ Hᵀ + r I, as the numerator v_hᵀ adj(S) v_h (y = v_h/|v|) and
        // the denominator det S
        let mahalanobis2 = |r: T| -> (T, T) {
            let (s00, s11) = (c00 + r, c11 + r);
            (
                s11 * v_h.x * v_h.x - (c01 + c01) * v_h.x * v_h.y + s00 * v_h.y * v_h.y,
                s00 * s11 - c01 * c01,
            )
        };
        // innovation consistency with the white-noise model → noise inflation λ
        // of the low-passed innovation: white noise of variance r₀ comes out of the
        // low-pass with variance r₀·dt/(2τ) but correlated over τ; its consistency is
        // judged against the geometric mean of the two, r₀·√(dt/(2τ))
        let kappa = if lowpassed { self.state.acc_lp_kappa } else { T::one() };
        let (num, det) = mahalanobis2(r0 * kappa);
        let nis = (num * inv_v2 * (c::<T>(0.5) / det)).min(c(ACC_NIS_SAMPLE_MAX));
        if self.state.flags.at_rest {
            // at rest there is no linear acceleration: an inconsistent innovation is the
            // filter's own error, which the accelerometer must correct at full gain
            self.state.acc_nis = T::one();
        } else if nis.is_finite() {
            let alpha = self.state.dtc.acc_nis_alpha;
            self.state.acc_nis += (nis - self.state.acc_nis) * alpha;
        }
        // λ = max(1, ν̄/ACC_NIS_NOMINAL)², by a branch: the usual λ = 1 then waits for nothing
        let inflated = self.state.acc_nis > c::<T>(ACC_NIS_NOMINAL);
        let lambda = if inflated {
            let excess = (self.state.acc_nis * c::<T>(1.0 / ACC_NIS_NOMINAL)).max(T::one());
            excess * excess
        } else {
            T::one()
        };
        self.state.tilt_consistent = nis <= c::<T>(MAG_LEARN_NIS_MAX) && lambda <= T::one();
        let r = r0 * lambda;
        // d² ≤ gate² as num/|v|² ≤ gate² det (det S > 0), without a division; written so that
        // a NaN (or a det S ≤ 0, impossible for r > 0) fails the gate
        let (num, det) = mahalanobis2(r);
        let passes = (num * inv_v2 <= self.coef.acc_gate2 * det && det > T::zero()) || self.state.flags.at_rest;
        if !passes {
            self.state.health.gated_acc += 1;
            return false;
        }
        let y = v_h * inv_v2.sqrt();
        rows.push(-e2, y.x, r);
        rows.push(e1, y.y, r);
        true
    }

    /// The 3-axis magnetometer update (module docs); returns whether it was fused.
    fn fuse_mag3(&mut self, m: &Vector3<T>, omega: &Vector3<T>, r_bw: &Matrix3<T>, dt: T, mag: &mut Rows<T>) -> bool {
        // the field now, from the delayed reading: m(t) ≈ m(t − δ) − δ ω × m (module docs)
        let wxm = omega.cross(m);
        let w = r_bw * (m - wxm * self.state.mag_delay.delay);
        let w2 = w.norm_squared();
        let n = w.x * w.x + w.y * w.y;
        if self.state.mag.learning(&self.params) {
            if !self.state.tilt_consistent {
                // the field seen through a wrong tilt would be learned wrong: wait
                self.state.health.gated_mag += 1;
                return false;
            }
            self.state.mag.learn(&w, dt);
        } else if !self.gate_mag(&w, w2, dt) {
            return false;
        }
        let st = &mut self.state;
        let horizontal_enough = n > c::<T>(MAG_HORIZONTAL_MIN) * w2;
        if !horizontal_enough {
            st.health.gated_mag += 1;
            return false;
        }
        // y = α_ref − α(w), wrapped: the signed angle from w's horizontal direction to the reference's
        let (rc, rs) = (st.mag.heading_cos, st.mag.heading_sin);
        let y = atan2_near_zero(w.x * rs - w.y * rc, w.x * rc + w.y * rs);
        // full Jacobian H_θ = (∂α/∂φ) R̂ (module docs): the innovation's tilt part enters S
        let inv_n = T::one() / n;
        let g_world = Vector3::new(-w.z * w.x * inv_n, -w.z * w.y * inv_n, T::one());
        let h = r_bw.transpose() * g_world;
        let ts = self.params.mag_timing_std;
        let r = (st.dtc.mag_r + ts * ts * omega.norm_squared()) * w2 * inv_n;
        // innovation gate: a field that passes the norm and dip tests but disagrees with the
        // heading by more than the gate is a disturbance that mimics the earth's field — unless
        // the disagreement lasts (then the heading is wrong, not the field)
        let pt = st.p.fixed_view::<3, 3>(ATT, ATT);
        let s_inn = (pt * h).dot(&h) + r;
        let g = self.params.mag_innovation_gate;
        if y * y > g * g * s_inn && st.mag.inn_rejected_time < self.params.mag_innovation_gate_time {
            st.mag.inn_rejected_time += dt;
            st.health.gated_mag += 1;
            return false;
        }
        st.mag.inn_rejected_time = T::zero();
        mag.push(h, y, r);
        // s = ∂α/∂δ̂ with d = R̂ (ω × m) (module docs)
        let d = mul3v(r_bw, &wxm);
        let sens = (w.y * d.x - w.x * d.y) * inv_n;
        // the delay is the sensor's, constant: it is learned only from a field undisturbed for a while
        if st.mag.undisturbed_time >= c(MAG_DELAY_TRUST_TIME) {
            st.mag_delay.update(y, sens, r, st.dtc.mag_delay_alpha);
        }
        true
    }

    /// The magnetic disturbance test (module docs): whether the field `w` (world frame by the
    /// estimate, `w2 = |w|²`) may be fused; updates the reference, the candidate and the timers.
    fn gate_mag(&mut self, w: &Vector3<T>, w2: T, dt: T) -> bool {
        let p = &self.params;
        let st = &mut self.state;
        let nrm = w2.sqrt();
        let dip = asin_fast((w.z / nrm).max(-T::one()).min(T::one()));
        let mr = &mut st.mag;
        let a = dt / (c::<T>(MAG_CURRENT_TIME) + dt);
        mr.norm_lp += (nrm - mr.norm_lp) * a;
        mr.dip_lp += (dip - mr.dip_lp) * a;
        // the norm gate is relative to the horizontal field (`|m| cos dip`): a disturbance of norm δ
        // turns the horizontal field by up to δ/(|m| cos dip), the heading error it can cause
        let consistent = |n: T, d: T| {
            (mr.norm_lp - n).abs() <= p.mag_norm_gate * n * d.cos() && (mr.dip_lp - d).abs() <= p.mag_dip_gate
        };
        let undisturbed_now = consistent(mr.norm, mr.dip);
        // a candidate for a new reference: the field consistent with itself while the body turns
        if consistent(mr.cand_norm, mr.cand_dip) {
            let rate = st.rest.gyr_mean - st.bias;
            if rate.norm_squared() >= c::<T>(MAG_NEW_MIN_RATE * MAG_NEW_MIN_RATE) {
                mr.cand_time += dt;
            }
            mr.cand_still_time += dt;
            // the candidate's mean horizontal direction (the mean over its whole life, at most
            // the last mag_ref_time)
            let kd = dt / (mr.cand_still_time.min(p.mag_ref_time) + dt);
            mr.dir_lp += (Vector2::new(w.x, w.y) / nrm - mr.dir_lp) * kd;
            let k = dt / (p.mag_ref_time + dt);
            mr.cand_norm += (mr.norm_lp - mr.cand_norm) * k;
            mr.cand_dip += (mr.dip_lp - mr.cand_dip) * k;
        } else {
            mr.cand_time = T::zero();
            mr.cand_still_time = T::zero();
            mr.dir_lp = Vector2::new(w.x, w.y) / nrm;
            mr.cand_norm = mr.norm_lp;
            mr.cand_dip = mr.dip_lp;
        }
        if undisturbed_now {
            mr.undisturbed_time += dt;
        } else {
            mr.undisturbed_time = T::zero();
            // the environment changed: a field consistent with itself for mag_new_time while the
            // body turned, or for as long after mag_max_rejection_time of rejection, gives the
            // reference its norm and dip; the reference heading stays (module docs)
            let long_rejected = mr.rejected_time >= p.mag_max_rejection_time && mr.cand_still_time >= p.mag_new_time;
            if mr.cand_time >= p.mag_new_time || long_rejected {
                mr.norm = mr.cand_norm;
                mr.dip = mr.cand_dip;
                let (sd, cd) = mr.dip.sin_cos();
                mr.sin_dip = sd;
                mr.cos_dip = cd;
                mr.undisturbed_time = p.mag_min_undisturbed_time;
                mr.rejected_time = T::zero();
                mr.cand_time = T::zero();
                mr.cand_still_time = T::zero();
                // a new field that points further from the reference heading than a gated
                // disturbance can turn it is a new place's field: its heading is taken from the
                // estimate (no jump); closer, north stays where it was
                let (dx, dy) = (mr.dir_lp.x, mr.dir_lp.y);
                let dn = (dx * dx + dy * dy).sqrt();
                if dn > T::zero() {
                    let cos_off = (dx * mr.heading_cos + dy * mr.heading_sin) / dn;
                    if cos_off < p.mag_norm_gate.cos() {
                        mr.heading_cos = dx / dn;
                        mr.heading_sin = dy / dn;
                    }
                }
                st.health.mag_readoptions += 1;
            }
        }
        if mr.undisturbed_time >= p.mag_min_undisturbed_time && consistent(mr.norm, mr.dip) {
            // the reference follows the undisturbed field slowly
            let k = dt / (p.mag_ref_time + dt);
            mr.norm += (mr.norm_lp - mr.norm) * k;
            mr.dip += (mr.dip_lp - mr.dip) * k;
            let (sd, cd) = mr.dip.sin_cos();
            mr.sin_dip = sd;
            mr.cos_dip = cd;
            mr.rejected_time = (mr.rejected_time - dt - dt).max(T::zero());
            return true;
        }
        st.health.gated_mag += 1;
        mr.rejected_time += dt;
        false
    }

    /// The 2-axis compass update (module docs); returns whether it was fused.
    fn fuse_compass(&mut self, x: T, y: T, r_bw: &Matrix3<T>, rows: &mut Rows<T>) -> bool {
        let st = &mut self.state;
        let nb = r_bw.row(0).transpose();
        let n2 = nb.x * nb.x + nb.y * nb.y;
        let horizontal_enough = n2 >= c::<T>(COMPASS_HORIZONTAL_MIN);
        if !horizontal_enough {
            st.health.gated_mag += 1;
            return false;
        }
        // wrap(atan2(y, x) − atan2(n_y, n_x)): the signed angle from the predicted to the measured reading
        let innovation = atan2_near_zero(nb.x * y - nb.y * x, nb.x * x + nb.y * y);
        let hj = compass_jacobian_of_north(&nb);
        // heading-only: project on the rotation about world down (u = R̂ᵀ e_D)
        let u = r_bw.row(2).transpose();
        let h = u * hj.dot(&u);
        let r = st.dtc.compass_r;
        rows.push(h, innovation, r);
        true
    }

    /// Zero-rate pseudo-measurement at rest: `ω_m = b + n` (`H = [0, I]`).
    fn fuse_zero_rate(&mut self, gyr: &Vector3<T>, dx: &mut Vector6<T>) {
        let r = self.state.dtc.zero_rate_r;
        let y = gyr - self.state.bias;
        let h = [Vector3::x(), Vector3::y(), Vector3::z()];
        fuse_batch::<T, BIAS, 3>(&mut self.state.p, dx, &h, &[y.x, y.y, y.z], &[r, r, r]);
    }

    /// Fold the error estimate into `q`, `b`; re-symmetrize and clamp `P`.
    /// `r_bw` is `R(q)` of the attitude before the correction.
    fn apply_correction(&mut self, dx: &Vector6<T>, r_bw: &Matrix3<T>) {
        let st = &mut self.state;
        let dtheta = dx.fixed_rows::<3>(ATT).into_owned();
        // the low-pass state lives in the estimated world frame: it turns with the correction
        let phi = mul3v(r_bw, &dtheta);
        for v in st.acc_lp_s.iter_mut() {
            *v += phi.cross(v);
        }
        let q = st.q.into_inner() * exp_rotation(&dtheta).into_inner();
        st.q = UnitQuaternion::new_unchecked(q * inv_norm_near_one(q.norm_squared()));
        st.bias += dx.fixed_rows::<3>(BIAS);
        condition_covariance(&mut st.p);
    }

    fn start(&mut self, sample: &ImuSample<T>) -> bool {
        if !usable_vector(&sample.acc_body) {
            return false;
        }
        let Some((q, heading_from_mag)) = attitude_from_acc_mag(&sample.acc_body, &sample.mag) else {
            return false;
        };
        // TRIAD's x is the field's horizontal direction; the world's x is `mag_declination` west of it
        let q = if heading_from_mag {
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), self.params.mag_declination) * q
        } else {
            q
        };
        let health = self.state.health;
        self.state = Self::initial_state(&self.params, q, Vector3::zeros(), true);
        self.state.health = health;
        // without a magnetic reading the heading is arbitrary: the first field seen defines it
        self.state.mag.learn_heading = !heading_from_mag;
        true
    }

    /// The output, from the state.
    fn output(&self) -> AttitudeEstimate<T> {
        let st = &self.state;
        let p = &st.p;
        let heading_observable = st.mag.ever_fused
            && st.mag.since_fused <= self.params.mag_max_rejection_time + self.params.mag_ref_learn_time;
        AttitudeEstimate {
            q_body_to_world: st.q,
            euler: euler_zyx(&st.q),
            gyro_bias: Some(st.bias),
            attitude_std: Some(Vector3::new(
                p[(ATT, ATT)].sqrt(),
                p[(ATT + 1, ATT + 1)].sqrt(),
                p[(ATT + 2, ATT + 2)].sqrt(),
            )),
            rates_body: None,
            heading_observable,
            flags: st.flags,
        }
    }
}

impl<T: Float> AttitudeEstimator<T> for Mekf<T> {
    fn name(&self) -> &'static str {
        "mekf"
    }

    fn update(&mut self, sample: &ImuSample<T>) -> AttitudeEstimate<T> {
        let mut flags = EstimateFlags::default();
        let dt = sample.dt;
        let gyr_ok = usable_gyro_step(sample);
        let acc_ok = usable_vector(&sample.acc_body);
        let mag_valid = match sample.mag {
            MagReading::None => None,
            MagReading::Compass2 { x, y } => Some(x.is_finite() && y.is_finite() && x * x + y * y > c(1e-20)),
            MagReading::Mag3(m) => Some(usable_vector(&m)),
        };
        if !acc_ok {
            self.state.health.skipped_acc += 1;
        }
        if mag_valid == Some(false) {
            self.state.health.skipped_mag += 1;
        }
        if !gyr_ok {
            // a bad gyro (or dt) holds the state
            self.state.health.skipped_gyr += 1;
            flags.gyr_rejected = true;
            flags.acc_rejected = true;
            flags.mag_rejected = true;
            self.state.flags = flags;
            return self.output();
        }
        if !self.state.initialized {
            let started = self.start(sample);
            flags.acc_rejected = !started;
            flags.mag_rejected = true;
            self.state.flags = flags;
            return self.output();
        }

        self.state.dtc.refresh(&self.params, &self.coef, dt);
        let omega = sample.gyr_body - self.state.bias;
        self.propagate(&omega, dt);

        let mut dx = Vector6::zeros();
        let mut rows = Rows::new();
        let r_bw = self.state.q.to_rotation_matrix().into_inner();
        if acc_ok {
            self.state.acc_noise.push(&sample.acc_body, dt);
        }
        let acc_fused = acc_ok && self.fuse_acc(&sample.acc_body, &r_bw, dt, &mut rows);
        flags.acc_rejected = !acc_fused;

        let mut mag_rows = Rows::new();
        let mag_fused = match (sample.mag, mag_valid) {
            (MagReading::Mag3(m), Some(true)) => self.fuse_mag3(&m, &omega, &r_bw, dt, &mut mag_rows),
            (MagReading::Compass2 { x, y }, Some(true)) => self.fuse_compass(x, y, &r_bw, &mut rows),
            _ => false,
        };
        // accelerometer and magnetometer rows in one Joseph update
        fuse_rows::<T, ATT>(&mut self.state.p, &mut dx, &rows);
        if mag_rows.n == 1 {
            let down_body = r_bw.row(2).transpose();
            fuse_heading(
                &mut self.state.p,
                &mut dx,
                &mag_rows.h[0],
                mag_rows.y[0],
                mag_rows.r[0],
                &down_body,
            );
        }
        flags.mag_rejected = !mag_fused;
        if mag_fused {
            self.state.mag.ever_fused = true;
            self.state.mag.since_fused = T::zero();
        } else {
            self.state.mag.since_fused += dt;
        }

        if acc_ok {
            let bias = self.state.bias;
            let (p, k, dtc) = (&self.params, &self.coef, &self.state.dtc);
            flags.at_rest = self
                .state
                .rest
                .update(p, k, dtc, &sample.gyr_body, &sample.acc_body, &bias);
            if flags.at_rest {
                if self.params.gyr_noise_from_rest {
                    let measured = self.state.rest.gyr_var * dt / c::<T>(3.0);
                    self.state.gyr_psd = measured.min(self.state.gyr_psd);
                }
                self.fuse_zero_rate(&sample.gyr_body, &mut dx);
            }
        }
        self.apply_correction(&dx, &r_bw);
        self.state.flags = flags;
        self.output()
    }

    fn estimate(&self) -> AttitudeEstimate<T> {
        self.output()
    }

    fn initialize(&mut self, q_body_to_world: UnitQuaternion<T>, gyro_bias: Vector3<T>) {
        let health = self.state.health;
        self.state = Self::initial_state(&self.params, q_body_to_world, gyro_bias, true);
        self.state.health = health;
    }

    fn reset(&mut self) {
        self.state = Self::initial_state(&self.params, UnitQuaternion::identity(), Vector3::zeros(), false);
    }

    fn attitude_covariance(&self) -> Option<AttitudeCovariance<T>> {
        Some(AttitudeCovariance::BodyRotation(
            self.state.p.fixed_view::<3, 3>(ATT, ATT).into_owned(),
        ))
    }
    fn health(&self) -> Health {
        self.state.health
    }
}

/// `1/√n` for the squared norm `n` of a quaternion that is unit but for rounding (a
/// product of unit quaternions: `n = 1 + ε`, `|ε|` a few ulps). There it is one Newton
/// step from 1, `(3 − n)/2 = 1/√n − 3ε²/8 + O(ε³)`, exact to rounding for
/// `|ε| ≤ √ε_mach` and without the square root and division of `1/√n`, which sit on the
/// filter's loop-carried chain; otherwise `1/√n` itself.
#[inline]
fn inv_norm_near_one<T: Float>(n: T) -> T {
    if (n - T::one()).abs() <= T::default_epsilon().sqrt() {
        (c::<T>(3.0) - n) * c::<T>(0.5)
    } else {
        T::one() / n.sqrt()
    }
}

/// Coefficients `(τ, dt, b₀, a₁, a₂)` of the second-order Butterworth low-pass filter of
/// time constant `τ` at step `dt` (bilinear transform, cut-off `√2/(2π τ)`, as VQF's);
/// `b₁ = 2 b₀`, `b₂ = b₀`.
fn butterworth2<T: Float>(tau: T, dt: T) -> [T; 5] {
    let sqrt2 = c::<T>(core::f64::consts::SQRT_2);
    let fc = sqrt2 / (c::<T>(2.0) * T::pi() * tau);
    let cc = (T::pi() * fc * dt).tan();
    let d = cc * cc + sqrt2 * cc + T::one();
    let b0 = cc * cc / d;
    let a1 = c::<T>(2.0) * (cc * cc - T::one()) / d;
    let a2 = (T::one() - sqrt2 * cc + cc * cc) / d;
    [tau, dt, b0, a1, a2]
}

/// The error-state transition of one gyro step with the bias-corrected rate `omega` (rad/s):
/// `(A, B, Exp(ω dt))` with `A = R(φ)ᵀ`, `B = −J_r(φ) dt`, `φ = ω dt` (module docs).
pub fn error_transition<T: Float>(omega: &Vector3<T>, dt: T) -> (Matrix3<T>, Matrix3<T>, UnitQuaternion<T>) {
    let phi = omega * dt;
    let angle2 = phi.norm_squared();
    let dq = exp_rotation(&phi);
    let a = dq.to_rotation_matrix().into_inner().transpose();
    // J_r(φ) = I − c1 [φ]× + c2 [φ]×²
    let series: T = c(SERIES_ANGLE);
    let (c1, c2) = if angle2 < series * series {
        let a4 = angle2 * angle2;
        (
            c::<T>(0.5) - angle2 * c::<T>(1.0 / 24.0) + a4 * c::<T>(1.0 / 720.0),
            c::<T>(1.0 / 6.0) - angle2 * c::<T>(1.0 / 120.0) + a4 * c::<T>(1.0 / 5040.0),
        )
    } else {
        let angle = angle2.sqrt();
        let (s, co) = angle.sin_cos();
        ((T::one() - co) / angle2, (angle - s) / (angle2 * angle))
    };
    // [φ]×² = φφᵀ − |φ|² I, so J_r = (1 − c2 |φ|²) I − c1 [φ]× + c2 φφᵀ
    let k = phi.cross_matrix();
    let jr = Matrix3::identity() * (T::one() - c2 * angle2) - k * c1 + phi * phi.transpose() * c2;
    (a, -jr * dt, dq)
}

/// ZYX Euler angles of `q` (`R = Rz(ψ) Ry(θ) Rx(φ)`): the angles of
/// [`crate::attitude::euler_from_quaternion`] (to rounding), from
/// `φ = atan2(r₂₁, r₂₂)`, `θ = −asin(r₂₀)`, `ψ = atan2(r₁₀, r₀₀)` without the
/// `cos θ` and the four divisions by it that nalgebra's `euler_angles` spends
/// (`atan2` needs no common positive factor), and with the libm-free
/// [`atan2_fast`]/[`asin_fast`] (within 2 ulp of libm's: 4.5e-16 rad for `atan2`, and
/// `asin` near ±90° only as ill-conditioned as libm's own). At `|r₂₀| ≥ 1` (θ = ∓90°) it
/// takes nalgebra's branches: yaw 0 and the roll that keeps `R`.
#[inline]
pub fn euler_zyx<T: Float>(q: &UnitQuaternion<T>) -> Euler<T> {
    // the five entries of R the angles need, as nalgebra's `to_rotation_matrix` computes them
    let (w, i, j, k) = (q.w, q.i, q.j, q.k);
    let two: T = c(2.0);
    let (ww, ii, jj, kk) = (w * w, i * i, j * j, k * k);
    let r20 = i * k * two - w * j * two;
    if r20.abs() < T::one() {
        let r21 = w * i * two + j * k * two;
        let r22 = ww - ii - jj + kk;
        let r10 = w * k * two + i * j * two;
        let r00 = ww + ii - jj - kk;
        Euler {
            roll: atan2_fast(r21, r22),
            pitch: -asin_fast(r20),
            yaw: atan2_fast(r10, r00),
        }
    } else {
        euler_zyx_gimbal(q, r20)
    }
}

/// [`euler_zyx`] at `|r₂₀| ≥ 1` (θ = ∓90°), off the hot path.
#[cold]
#[inline(never)]
fn euler_zyx_gimbal<T: Float>(q: &UnitQuaternion<T>, r20: T) -> Euler<T> {
    let r = q.to_rotation_matrix().into_inner();
    if r20 <= -T::one() {
        Euler {
            roll: r[(0, 1)].atan2(r[(0, 2)]),
            pitch: T::frac_pi_2(),
            yaw: T::zero(),
        }
    } else {
        Euler {
            roll: -(-r[(0, 1)]).atan2(-r[(0, 2)]),
            pitch: -T::frac_pi_2(),
            yaw: T::zero(),
        }
    }
}

/// `a b` for 3×3 matrices, written out (nalgebra's generic product loops are slower at this size).
#[inline(always)]
fn mul3<T: Float>(a: &Matrix3<T>, b: &Matrix3<T>) -> Matrix3<T> {
    Matrix3::from_fn(|i, j| a[(i, 0)] * b[(0, j)] + a[(i, 1)] * b[(1, j)] + a[(i, 2)] * b[(2, j)])
}

/// `a v` for a 3×3 matrix and a vector, written out.
#[inline(always)]
fn mul3v<T: Float>(a: &Matrix3<T>, v: &Vector3<T>) -> Vector3<T> {
    Vector3::new(
        a[(0, 0)] * v.x + a[(0, 1)] * v.y + a[(0, 2)] * v.z,
        a[(1, 0)] * v.x + a[(1, 1)] * v.y + a[(1, 2)] * v.z,
        a[(2, 0)] * v.x + a[(2, 1)] * v.y + a[(2, 2)] * v.z,
    )
}

/// `a bᵀ` for 3×3 matrices, written out.
#[inline(always)]
fn mul3_bt<T: Float>(a: &Matrix3<T>, b: &Matrix3<T>) -> Matrix3<T> {
    Matrix3::from_fn(|i, j| a[(i, 0)] * b[(j, 0)] + a[(i, 1)] * b[(j, 1)] + a[(i, 2)] * b[(j, 2)])
}

/// Below this half angle (rad) [`exp_rotation`] uses its Taylor series: the first
/// dropped terms, `x⁷/5040` and `x⁸/40320`, are below 3e-16 there (f64 rounding).
pub const EXP_SERIES_HALF_ANGLE: f64 = 0.02;

/// `Exp(φ)`: the unit quaternion of the rotation vector `φ` (rad),
/// `(cos(|φ|/2), sin(|φ|/2) φ/|φ|)`; by its Taylor series for small angles (every
/// gyro step and correction of a filter at ≥ 100 Hz below 4 rad/s), which avoids
/// `sin`/`cos` with no loss of accuracy.
pub fn exp_rotation<T: Float>(phi: &Vector3<T>) -> UnitQuaternion<T> {
    let half: T = c(0.5);
    let x2 = phi.norm_squared() * half * half;
    let lim: T = c(EXP_SERIES_HALF_ANGLE);
    if x2 < lim * lim {
        // cos x = 1 − x²/2 + x⁴/24 − x⁶/720;  sin(x)/x = 1 − x²/6 + x⁴/120 − x⁶/5040
        let cos = T::one() - x2 * (c::<T>(0.5) - x2 * (c::<T>(1.0 / 24.0) - x2 * c::<T>(1.0 / 720.0)));
        let sinc = T::one() - x2 * (c::<T>(1.0 / 6.0) - x2 * (c::<T>(1.0 / 120.0) - x2 * c::<T>(1.0 / 5040.0)));
        let v = phi * (half * sinc);
        UnitQuaternion::new_unchecked(Quaternion::new(cos, v.x, v.y, v.z))
    } else {
        UnitQuaternion::from_scaled_axis(*phi)
    }
}

/// Below this `|y/x|` [`atan2_near_zero`] uses its series (first dropped term `t¹¹/11 < 5e-16`).
pub const ATAN_SERIES_MAX: f64 = 0.05;

/// `atan2(y, x)`, by the series of `atan(y/x)` when the angle is small (`x > 0`,
/// `|y| ≤ 0.05 x`: the usual case of an innovation), else by `atan2`.
pub fn atan2_near_zero<T: Float>(y: T, x: T) -> T {
    if x > T::zero() && y.abs() <= c::<T>(ATAN_SERIES_MAX) * x {
        let t = y / x;
        let t2 = t * t;
        // atan t = t (1 − t²/3 + t⁴/5 − t⁶/7 + t⁸/9)
        t * (T::one()
            - t2 * (c::<T>(1.0 / 3.0) - t2 * (c::<T>(1.0 / 5.0) - t2 * (c::<T>(1.0 / 7.0) - t2 * c::<T>(1.0 / 9.0)))))
    } else {
        y.atan2(x)
    }
}

/// The predicted unit specific force in the body frame, `−R(q)ᵀ e_D` (level: `(0, 0, −1)`).
pub fn specific_force_direction<T: Float>(q: &UnitQuaternion<T>) -> Vector3<T> {
    -q.inverse_transform_vector(&Vector3::z())
}

/// An orthonormal basis `(e₁, e₂)` of the plane normal to the unit vector `h`, `e₂ = h × e₁`.
/// `e₁` is built from the body axis least aligned with `h`, so it is well conditioned at every attitude.
pub fn tangent_basis<T: Float>(h: &Vector3<T>) -> (Vector3<T>, Vector3<T>) {
    let (ax, ay, az) = (h.x.abs(), h.y.abs(), h.z.abs());
    let axis = if ax <= ay && ax <= az {
        Vector3::x()
    } else if ay <= az {
        Vector3::y()
    } else {
        Vector3::z()
    };
    let c = h.cross(&axis);
    let e1 = c * (T::one() / c.norm());
    let e2 = h.cross(&e1);
    (e1, e2)
}

/// The accelerometer's measurement Jacobian on δθ, `H_θ = [−e₂ᵀ; e₁ᵀ]` (module docs).
pub fn acc_jacobian<T: Float>(e1: &Vector3<T>, e2: &Vector3<T>) -> nalgebra::Matrix2x3<T> {
    nalgebra::Matrix2x3::from_rows(&[(-e2).transpose(), e1.transpose()])
}

/// The accelerometer model projected on the tangent basis: `(e₁·h, e₂·h)` with `h = −R(q)ᵀ e_D`.
pub fn acc_model<T: Float>(q: &UnitQuaternion<T>, e1: &Vector3<T>, e2: &Vector3<T>) -> Vector2<T> {
    let h = specific_force_direction(q);
    Vector2::new(e1.dot(&h), e2.dot(&h))
}

/// The horizontal angle (rad) of the body-frame field `m_body` seen in the world
/// frame through `q`: `α = atan2(w_y, w_x)`, `w = R(q) m`.
pub fn mag_heading<T: Float>(q: &UnitQuaternion<T>, m_body: &Vector3<T>) -> T {
    let w = q * m_body;
    w.y.atan2(w.x)
}

/// `∂α/∂δθ` of [`mag_heading`] for `q ⊗ Exp(δθ)` (body-frame δθ): `(∂α/∂φ) R(q)` with
/// `∂α/∂φ = (−w_z w_x/n, −w_z w_y/n, 1)`, `n = w_x² + w_y²` (module docs).
pub fn mag_heading_jacobian<T: Float>(q: &UnitQuaternion<T>, m_body: &Vector3<T>) -> Vector3<T> {
    let w = q * m_body;
    let n = w.x * w.x + w.y * w.y;
    let g_world = Vector3::new(-w.z * w.x / n, -w.z * w.y / n, T::one());
    // row vector g_worldᵀ R  ⇔  column Rᵀ g_world
    q.inverse_transform_vector(&g_world)
}

/// The 2-axis compass model: the angle of the predicted reading `atan2(n_y, n_x)`, `n = R(q)ᵀ e_N`.
pub fn compass_angle<T: Float>(q: &UnitQuaternion<T>) -> T {
    let n = q.inverse_transform_vector(&Vector3::x());
    n.y.atan2(n.x)
}

/// `∂h/∂δθ` of [`compass_angle`]: `(n_x n_z, n_y n_z, −(n_x² + n_y²)) / (n_x² + n_y²)` (module docs).
pub fn compass_jacobian<T: Float>(q: &UnitQuaternion<T>) -> Vector3<T> {
    compass_jacobian_of_north(&q.inverse_transform_vector(&Vector3::x()))
}

/// [`compass_jacobian`] from the predicted body-frame north `n = R(q)ᵀ e_N`.
fn compass_jacobian_of_north<T: Float>(n: &Vector3<T>) -> Vector3<T> {
    let h2 = n.x * n.x + n.y * n.y;
    Vector3::new(n.x * n.z / h2, n.y * n.z / h2, -T::one())
}

/// Up to three scalar measurement rows `yₐ = hₐᵀ δx_block + vₐ`, `vₐ ~ N(0, rₐ)`, independent.
#[derive(Clone, Copy, Debug)]
struct Rows<T: Float> {
    h: [Vector3<T>; 3],
    y: [T; 3],
    r: [T; 3],
    n: usize,
}

impl<T: Float> Rows<T> {
    fn new() -> Self {
        Self {
            h: [Vector3::zeros(); 3],
            y: [T::zero(); 3],
            r: [T::zero(); 3],
            n: 0,
        }
    }
    fn push(&mut self, h: Vector3<T>, y: T, r: T) {
        debug_assert!(self.n < 3, "more than 3 measurement rows");
        if self.n < 3 {
            self.h[self.n] = h;
            self.y[self.n] = y;
            self.r[self.n] = r;
            self.n += 1;
        }
    }
}

/// Fuse the collected rows (on the 3 error states from `BLOCK`) in one update.
fn fuse_rows<T: Float, const BLOCK: usize>(p: &mut Matrix6<T>, dx: &mut Vector6<T>, rows: &Rows<T>) {
    let (h, y, r) = (&rows.h, &rows.y, &rows.r);
    match rows.n {
        1 => fuse_batch::<T, BLOCK, 1>(p, dx, &[h[0]], &[y[0]], &[r[0]]),
        2 => fuse_batch::<T, BLOCK, 2>(p, dx, &[h[0], h[1]], &[y[0], y[1]], &[r[0], r[1]]),
        3 => fuse_batch::<T, BLOCK, 3>(p, dx, h, y, r),
        _ => true,
    };
}

/// The Kalman update for `N` independent rows `yₐ = hₐᵀ δx_block + vₐ` acting on the 3
/// error states from `BLOCK` ([`ATT`] or [`BIAS`]): updates the accumulated error
/// estimate `dx` (the innovation is taken about it, `ν = y − H dx`) and `P` in the
/// Joseph form `P ← (I − K H) P (I − K H)ᵀ + K R Kᵀ`, computed as
///
/// ```text
/// U = P Hᵀ                 (6×N)
/// S = H U + R = L Lᵀ       (N×N, Cholesky)
/// K = U S⁻¹                (6×N, two triangular solves per row)
/// P = (I − K H) P (I − K H)ᵀ + K R Kᵀ = P − K Uᵀ − U Kᵀ + K S Kᵀ      (HP = Uᵀ, P symmetric)
///   = P − K Uᵀ + D Kᵀ,  D = K S − U      (6×N; the identity holds for any K)
/// ```
///
/// The upper triangle of the last line is computed and mirrored, so `P` comes out
/// exactly symmetric. When `S` is not positive definite (impossible with `R > 0`
/// and `P` positive semi-definite; a NaN would do it) nothing is changed and
/// `false` is returned.
// index loops read like the formulas above
#[allow(clippy::needless_range_loop)]
#[inline]
fn fuse_batch<T: Float, const BLOCK: usize, const N: usize>(
    p: &mut Matrix6<T>,
    dx: &mut Vector6<T>,
    h: &[Vector3<T>; N],
    y: &[T; N],
    r: &[T; N],
) -> bool {
    let (b0, b1, b2) = (BLOCK, BLOCK + 1, BLOCK + 2);
    // U = P Hᵀ
    let mut u = [[T::zero(); N]; 6];
    for (i, ui) in u.iter_mut().enumerate() {
        let (p0, p1, p2) = (p[(i, b0)], p[(i, b1)], p[(i, b2)]);
        for (a, uia) in ui.iter_mut().enumerate() {
            *uia = p0 * h[a].x + p1 * h[a].y + p2 * h[a].z;
        }
    }
    // S = H U + R (lower triangle), then its Cholesky factor L in place
    let mut l = [[T::zero(); N]; N];
    for a in 0..N {
        for b in 0..=a {
            l[a][b] = h[a].x * u[b0][b] + h[a].y * u[b1][b] + h[a].z * u[b2][b];
        }
        l[a][a] += r[a];
    }
    // S in full (symmetric), kept for the covariance update
    let mut s = [[T::zero(); N]; N];
    for a in 0..N {
        for b in 0..=a {
            s[a][b] = l[a][b];
            s[b][a] = l[a][b];
        }
    }
    let mut inv_diag = [T::zero(); N];
    for j in 0..N {
        let mut d = l[j][j];
        for c in 0..j {
            d -= l[j][c] * l[j][c];
        }
        let positive = d > T::zero();
        if !positive {
            return false;
        }
        let dj = d.sqrt();
        l[j][j] = dj;
        inv_diag[j] = T::one() / dj;
        for i in (j + 1)..N {
            let mut v = l[i][j];
            for c in 0..j {
                v -= l[i][c] * l[j][c];
            }
            l[i][j] = v * inv_diag[j];
        }
    }
    // K = U S⁻¹: row i solves S kᵢ = uᵢ (L z = uᵢ, then Lᵀ kᵢ = z)
    let mut k = [[T::zero(); N]; 6];
    for (ki, ui) in k.iter_mut().zip(&u) {
        let mut z = *ui;
        for a in 0..N {
            for c in 0..a {
                z[a] -= l[a][c] * z[c];
            }
            z[a] *= inv_diag[a];
        }
        for a in (0..N).rev() {
            for c in (a + 1)..N {
                z[a] -= l[c][a] * z[c];
            }
            z[a] *= inv_diag[a];
        }
        *ki = z;
    }
    // innovation about the error estimate so far, and the new error estimate
    let mut nu = [T::zero(); N];
    for a in 0..N {
        nu[a] = y[a] - (h[a].x * dx[b0] + h[a].y * dx[b1] + h[a].z * dx[b2]);
    }
    for (i, ki) in k.iter().enumerate() {
        for a in 0..N {
            dx[i] += ki[a] * nu[a];
        }
    }
    // Joseph, expanded: P − K Uᵀ − U Kᵀ + K S Kᵀ = P − K Uᵀ + D Kᵀ with D = K S − U
    // (identical to (I − K H) P (I − K H)ᵀ + K R Kᵀ for any K), upper triangle, mirrored
    let mut d = [[T::zero(); N]; 6];
    for i in 0..6 {
        for a in 0..N {
            let mut v = -u[i][a];
            for b in 0..N {
                v += k[i][b] * s[b][a];
            }
            d[i][a] = v;
        }
    }
    for i in 0..6 {
        for j in i..6 {
            let mut v = p[(i, j)];
            for a in 0..N {
                v += d[i][a] * k[j][a] - k[i][a] * u[j][a];
            }
            p[(i, j)] = v;
            p[(j, i)] = v;
        }
    }
    true
}

/// A scalar heading update (the magnetometer's) `y = hᵀ δθ + v`, `v ~ N(0, r)`, whose full Jacobian `h` (tilt
/// part included, so the innovation variance `s = hᵀ P h + r` knows how much of `y` the
/// tilt uncertainty explains) is used for the gain, but whose attitude correction is
/// projected on the rotation about world down `u` (body frame): `K_θ ← u uᵀ K_θ`. The
/// Joseph form holds for any gain: `P ← P − K Uᵀ − U Kᵀ + s K Kᵀ` with `U = P h`.
// index loops read like the formulas above
#[allow(clippy::needless_range_loop)]
#[inline]
fn fuse_heading<T: Float>(p: &mut Matrix6<T>, dx: &mut Vector6<T>, h: &Vector3<T>, y: T, r: T, u: &Vector3<T>) {
    let mut uu = [T::zero(); 6];
    for (i, ui) in uu.iter_mut().enumerate() {
        *ui = p[(i, ATT)] * h.x + p[(i, ATT + 1)] * h.y + p[(i, ATT + 2)] * h.z;
    }
    let s = h.x * uu[ATT] + h.y * uu[ATT + 1] + h.z * uu[ATT + 2] + r;
    // written so that a NaN fails too
    let positive = s > T::zero();
    if !positive {
        return;
    }
    // K = u uᵀ (U/s) per block, projected before the division (which then runs alongside)
    let inv = T::one() / s;
    let ut = u * u.dot(&Vector3::new(uu[ATT], uu[ATT + 1], uu[ATT + 2]));
    let ub = u * u.dot(&Vector3::new(uu[BIAS], uu[BIAS + 1], uu[BIAS + 2]));
    let mut k = [T::zero(); 6];
    for i in 0..3 {
        k[ATT + i] = ut[i] * inv;
        k[BIAS + i] = ub[i] * inv;
    }
    let nu = y - (h.x * dx[ATT] + h.y * dx[ATT + 1] + h.z * dx[ATT + 2]);
    for i in 0..6 {
        dx[i] += k[i] * nu;
    }
    // P − k uuᵀ − uu kᵀ + s k kᵀ = P − k uuᵀ + d kᵀ with d = s k − uu
    let mut d = [T::zero(); 6];
    for i in 0..6 {
        d[i] = s * k[i] - uu[i];
    }
    for i in 0..6 {
        for j in i..6 {
            let v = p[(i, j)] + d[i] * k[j] - k[i] * uu[j];
            p[(i, j)] = v;
            p[(j, i)] = v;
        }
    }
}

/// Re-symmetrize `P` and keep its variances in `[min, max]`: a variance above its
/// maximum scales its row and column (`P ← D P D`, which keeps `P` positive
/// semi-definite); one below its minimum is raised.
#[inline]
fn condition_covariance<T: Float>(p: &mut Matrix6<T>) {
    // every step writes `P` exactly symmetric (upper triangles mirrored, `Pbθ = Pθbᵀ`), so
    // the re-symmetrization `(P + Pᵀ)/2` would change nothing: only the clamps are applied
    for i in 0..6 {
        let (lo, hi) = if i < BIAS {
            (c::<T>(ATT_VAR_MIN), c::<T>(ATT_VAR_MAX))
        } else {
            (c::<T>(BIAS_VAR_MIN), c::<T>(BIAS_VAR_MAX))
        };
        let v = p[(i, i)];
        if v > hi {
            let s = (hi / v).sqrt();
            for j in 0..6 {
                p[(i, j)] *= s;
                p[(j, i)] *= s;
            }
        } else if v < lo || !v.is_finite() {
            p[(i, i)] = lo;
        }
    }
}
