//! Start-up calibration (the paper's initialization routine, section IV-A) and
//! the vector observations it shares with the paper's filters.
//!
//! The paper notes that "the initialization routine … compensates for any
//! constant bias": with the vehicle at rest for the first seconds, the mean
//! gyro reading is the gyro bias, and the mean accelerometer and compass give
//! the initial attitude. [`StartupCalibration`] accumulates those seconds and
//! [`StartupCalibration::finish`] returns a [`Calibration`] (or a
//! [`CalibrationError`] saying which test failed); every estimator takes it
//! through [`AttitudeEstimator::initialize`]
//! ([`Calibration::apply`]).
//!
//! # At rest and in hover: the rule
//! The paper's vehicle starts with its motors on, so "at rest" means heavy
//! vibration (gyro σ ≈ 5 °/s, accelerometer σ ≈ 3 m/s² per sample at 100 Hz,
//! the PSDs of section II-C read as `σ² = PSD · fs`), and a hovering vehicle
//! also wobbles and turns. Over a window of length T the mean gyro is
//!
//! `ḡ = b + Δθ/T + n̄`,  `n̄ ~ N(0, σ²/N)` per axis,
//!
//! with Δθ the net rotation over the window. Roll and pitch of a hovering
//! vehicle are bounded, so their `Δθ/T` is small; yaw is not: a vehicle that
//! yaws 12° in 2 s has a mean gyro of 6 °/s whatever its bias, which a bound on
//! `|ḡ|` cannot tell from a bias. The rule therefore uses three measured
//! quantities, not fixed spreads:
//!
//! 1. **Noise, measured.** Each sensor's per-sample noise variance comes from
//!    successive differences, `σ² = Σ (x_k − x_{k−1})² / 2(N − 1)`, which a
//!    motion at a few hertz hardly touches. The mean rate's standard error is
//!    `σ/√N`. The tests on spreads are on the motion beyond that noise (the
//!    variance about the trend, less σ²): [`CalibrationParams::acc_motion_std_max`]
//!    refuses a shaking or accelerating vehicle, and
//!    [`CalibrationParams::mag_motion_std_max`] a swinging heading or a
//!    disturbed field, whatever the vibration (with a margin of
//!    [`STEADINESS_TEST_SIGMAS`] standard errors of that difference, `σ²/√N`).
//! 2. **Tilt: bounded.** A world-fixed direction `u` moves in the body frame as
//!    `u̇ = −ω × u`, so the least-squares trend of its body-frame reading
//!    measures the mean rate normal to it. Down (from the accelerometer) gives
//!    the tilt rates: a vehicle at rest or hovering does not keep tilting, so a
//!    trend beyond its noise (`|s_⊥|² / var(s) >` [`TILT_TEST_CHI2`], the trend's
//!    variance `σ² / Σ (t − t̄)²` from the measured noise) is refused as motion
//!    ([`CalibrationError::AccNotAtRest`]). The net tilt the trend cannot
//!    exclude enters the horizontal components of the bias's standard error.
//! 3. **Heading: observed.** A hovering vehicle does turn about the vertical,
//!    and only the compass sees it: with the field `m` turning about down `d`,
//!    `ṁ · (d × m) = −ω_v |m_h|²`, so the field's trend gives the mean heading
//!    rate ω_v and, from the measured magnetic noise, its variance: the larger of
//!    the white noise's and the one the means of 0.25-s blocks show, so that a
//!    magnetometer slower than the loop, whose repeated or interpolated samples
//!    hide most of its noise from successive differences, is not taken for a
//!    turning one (`window` module; on BROAD's first 2 s at rest, 6 of 14 trials
//!    saw turns of 0.3–0.55 °/s at 3.2–6 white-noise σ, with the optical reference
//!    still, and took them off the bias). The window
//!    is *still* when `|ω_v| ≤` [`TURN_TEST_SIGMAS`] `σ(ω_v)`: then the bias is
//!    the mean gyro (standard error `σ/√N`) and the attitude is the TRIAD of the
//!    mean readings, as in the paper. When it demonstrably **turns**, the bias's
//!    vertical component is the gyro rate averaged with the trend's own weights
//!    (the slope of the integrated gyro, so the turn cancels whatever its time
//!    course) less ω_v; its variance adds the turn's. It is refused
//!    ([`CalibrationError::Turning`]) when that standard error exceeds
//!    [`CalibrationParams::turn_bias_std_max`], and
//!    ([`CalibrationError::TurnedTooFar`]) when the turn over the window exceeds
//!    [`MAX_WINDOW_ROTATION_RAD`], where a straight-line trend no longer
//!    measures it; a heading that swings back and forth within the window is
//!    refused by the magnetic steadiness test of step 1. The attitude is turned
//!    back from the mean time to the window's first sample by ω_v.
//!
//! On `hover_vibration_100hz.csv` over the first 2 s (the yaw turns at ≈ 6 °/s)
//! this gives the bias (−0.41, 1.20, 0.17) °/s against the truth
//! (−0.8, 1.2, 0.6) °/s, the vertical component within 0.9 of its standard
//! error of 0.46 °/s (0.36 °/s by the white-noise formula alone: the block means
//! also carry the part of the yaw's course that is not a straight line, so the
//! error is on the safe side here), and the attitude at the first sample to 2.1°; the mean
//! gyro is off by 5.9 °/s there, and the paper's rule refused it ("mean gyro
//! too large for a bias"). The horizontal components' reported error, ≈ 1.9 °/s,
//! is the net tilt that 2 s of accelerometer at σ ≈ 3 m/s² cannot exclude.
//!
//! Finally the bias must be plausible (`|b| ≤ gyro_bias_max`): a mean gyro
//! beyond it with no turn seen is a turn the vector observations could not see
//! (no compass) or a fault, and is refused rather than taken for a bias.
//! Without a compass, a turn about the vertical is not observable at all: the
//! routine then returns the mean gyro as the paper does, and cannot do better.
//! A 2-axis compass is taken as level for the turn (rate about body z only).
//!
//! # Vector observations
//! - Gravity: the accelerometer reads the specific force, so the **down**
//!   direction in the body frame is `−acc/|acc|` ([`down_from_acc`]); in the
//!   paper's notation that is the third column of `S` (`ā = S g`).
//! - North: the paper's field is horizontal, `N^I = [1, 0, 0]` (eq. 9). A
//!   3-axis magnetometer's reading is projected on the plane normal to a down
//!   direction (this discards the field's dip, so a real inclined field works
//!   too); a 2-axis compass (eq. 10) lacks the body-z component, which the
//!   horizontal-field assumption fixes: `n · down = 0`, so
//!   `n_z = −(n_x d_x + n_y d_y)/d_z` ([`horizontal_north_body`]). Level, this is
//!   exactly eq. (10); tilted, it is the tilt-compensated compass. When
//!   `|d_z| <` [`COMPASS2_MIN_DOWN_Z`] (tilt beyond ~84°) the 2-axis compass
//!   gives no heading.
//! - TRIAD: down is kept exactly, north is the horizontal part of the magnetic
//!   reading, east = down × north ([`attitude_from_vectors`]). This is the
//!   "compass gives the first column of S, accelerometer the third, the
//!   second by cross product, renormalized" construction of paper section
//!   III-B-1, with the renormalization done so that the accelerometer column is
//!   kept and the compass only sets the heading.
//!
//! # Example
//! ```
//! use hoverlab_flight::calibration::{CalibrationParams, StartupCalibration};
//! use hoverlab_flight::{ImuSample, MagReading};
//! use nalgebra::Vector3;
//!
//! let mut cal = StartupCalibration::new(CalibrationParams::<f64>::default());
//! let bias = Vector3::new(0.01, -0.02, 0.005);
//! for _ in 0..300 {
//!     // level, heading 30°: the compass reads (cos ψ, −sin ψ)
//!     let s = ImuSample::new(0.01, bias, Vector3::new(0.0, 0.0, -9.81))
//!         .with_mag(MagReading::Compass2 { x: 30f64.to_radians().cos(), y: -30f64.to_radians().sin() });
//!     cal.push(&s);
//! }
//! let result = cal.finish().unwrap();
//! assert!((result.gyro_bias - bias).norm() < 1e-12);
//! assert!((result.euler().yaw.to_degrees() - 30.0).abs() < 1e-9);
//! assert!(result.heading_observable);
//! ```

use crate::attitude::{euler_from_quaternion, quaternion_from_euler};
use crate::estimators::AttitudeEstimator;
use crate::types::{Euler, Float, ImuSample, MagReading, c, usable_vector};
use core::fmt;
use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};

mod window;
use window::Window3;

/// Below this `|d_z|` (body-z component of the unit down vector, = cos φ cos θ)
/// a 2-axis compass cannot be tilt-compensated (tilt beyond ~84°).
pub const COMPASS2_MIN_DOWN_Z: f64 = 0.1;

/// The horizontal part of a magnetic reading is degenerate (field along
/// gravity) when its squared norm is below this fraction of the reading's.
pub const MAG_HORIZONTAL_MIN_FRACTION: f64 = 1e-6;

/// Why a magnetic reading gave no north direction.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MagUnusable {
    /// The sample has no magnetic reading ([`MagReading::None`]).
    Absent,
    /// NaN, infinite or zero-norm reading (counted in `Health::skipped_mag`).
    Invalid,
    /// Valid, but no heading follows from it: a 2-axis compass tilted beyond
    /// [`COMPASS2_MIN_DOWN_Z`], or a field (nearly) along gravity
    /// (counted in `Health::gated_mag`).
    Degenerate,
}

/// The unit down direction in the body frame from a specific-force reading
/// (`−acc/|acc|`), or `None` if the reading is NaN/inf/zero.
pub fn down_from_acc<T: Float>(acc_body: &Vector3<T>) -> Option<Vector3<T>> {
    if usable_vector(acc_body) {
        Some(-acc_body.normalize())
    } else {
        None
    }
}

/// The unit down direction in the body frame of the attitude with roll φ and pitch θ:
/// `Sᵀ e_D = (−sin θ, sin φ cos θ, cos φ cos θ)` (paper `ā/g0`, eq. 8 without motion).
pub fn down_from_roll_pitch<T: Float>(roll: T, pitch: T) -> Vector3<T> {
    let (sf, cf) = roll.sin_cos();
    let (st, ct) = pitch.sin_cos();
    Vector3::new(-st, sf * ct, cf * ct)
}

/// The unit north direction in the body frame, normal to `down_body` (unit),
/// from a magnetic reading (see the module docs for the 2-axis compass).
pub fn horizontal_north_body<T: Float>(mag: &MagReading<T>, down_body: &Vector3<T>) -> Result<Vector3<T>, MagUnusable> {
    let n = match *mag {
        MagReading::None => return Err(MagUnusable::Absent),
        MagReading::Compass2 { x, y } => {
            if !(x.is_finite() && y.is_finite()) || x * x + y * y <= c::<T>(1e-20) {
                return Err(MagUnusable::Invalid);
            }
            if down_body.z.abs() < c::<T>(COMPASS2_MIN_DOWN_Z) {
                return Err(MagUnusable::Degenerate);
            }
            // horizontal field: n · down = 0 fixes the missing body-z component
            Vector3::new(x, y, -(x * down_body.x + y * down_body.y) / down_body.z)
        }
        MagReading::Mag3(m) => {
            if !usable_vector(&m) {
                return Err(MagUnusable::Invalid);
            }
            m
        }
    };
    let horizontal = n - down_body * n.dot(down_body);
    let h2 = horizontal.norm_squared();
    if !h2.is_finite() || h2 <= c::<T>(MAG_HORIZONTAL_MIN_FRACTION) * n.norm_squared() {
        return Err(MagUnusable::Degenerate);
    }
    Ok(horizontal / h2.sqrt())
}

/// A 2-axis compass reading `(x, y)` as a unit body-frame north direction, at the
/// tilt of `q`: the horizontal-field model of [`horizontal_north_body`] (paper
/// eq. 10 when level). `None` when the tilt is too large for a 2-axis compass.
pub fn compass_north_body<T: Float>(q: &UnitQuaternion<T>, x: T, y: T) -> Option<Vector3<T>> {
    let down = q.inverse_transform_vector(&Vector3::z());
    horizontal_north_body(&MagReading::Compass2 { x, y }, &down).ok()
}

/// The heading ψ (rad, (−π, π]) of a body-frame north direction seen at roll φ
/// and pitch θ: `Ry(θ) Rx(φ) n = (cos ψ, −sin ψ, ·)` (paper eq. 9).
pub fn heading_from_north<T: Float>(north_body: &Vector3<T>, roll: T, pitch: T) -> T {
    let (sf, cf) = roll.sin_cos();
    let (st, ct) = pitch.sin_cos();
    let n = north_body;
    // Rx(φ) n
    let y1 = cf * n.y - sf * n.z;
    let z1 = sf * n.y + cf * n.z;
    // Ry(θ) (…)
    let x2 = ct * n.x + st * z1;
    (-y1).atan2(x2)
}

/// TRIAD: the attitude whose down is `down_body` (unit) and whose north is
/// `north_body` (unit, normal to down). Body-to-world: the rows of `R` are the
/// body-frame north, east and down, i.e. the columns of the paper's `S = Rᵀ`.
pub fn attitude_from_vectors<T: Float>(down_body: &Vector3<T>, north_body: &Vector3<T>) -> UnitQuaternion<T> {
    let east = down_body.cross(north_body).normalize();
    let north = east.cross(down_body);
    let r = Matrix3::from_rows(&[north.transpose(), east.transpose(), down_body.transpose()]);
    UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r))
}

/// Roll φ and pitch θ (rad) of a unit down direction (inverse of [`down_from_roll_pitch`]).
pub fn roll_pitch_from_down<T: Float>(down_body: &Vector3<T>) -> (T, T) {
    let sx = (-down_body.x).max(-T::one()).min(T::one());
    (down_body.y.atan2(down_body.z), sx.asin())
}

/// The attitude from one accelerometer and magnetic reading (TRIAD). Heading 0
/// when the magnetic reading is absent or unusable; the flag says whether the
/// heading came from it. `None` if the accelerometer reading is unusable.
pub fn attitude_from_acc_mag<T: Float>(
    acc_body: &Vector3<T>,
    mag: &MagReading<T>,
) -> Option<(UnitQuaternion<T>, bool)> {
    let down = down_from_acc(acc_body)?;
    match horizontal_north_body(mag, &down) {
        Ok(north) => Some((attitude_from_vectors(&down, &north), true)),
        Err(_) => {
            let (roll, pitch) = roll_pitch_from_down(&down);
            let yaw = T::zero();
            Some((quaternion_from_euler(&Euler { roll, pitch, yaw }), false))
        }
    }
}

/// The tilt test's threshold: the 99.73 % point of χ² with 2 degrees of freedom
/// (the "3 σ" of the 2-vector of tilt rates). A steadier tilting than this, seen
/// by the accelerometer's trend, is neither rest nor hover.
pub const TILT_TEST_CHI2: f64 = 11.83;

/// The turn test's threshold on `|ω_v| / σ(ω_v)` (the "3 σ" of one rate): a
/// window whose compass shows a larger heading rate demonstrably turned.
pub const TURN_TEST_SIGMAS: f64 = 3.0;

/// Largest rotation (rad) over the window that a straight-line trend of the
/// body-frame field still measures: the mean of a direction turning by α is
/// shortened by `sin(α/2)/(α/2)` (2 % at 0.35 rad ≈ 20°), and the body-frame
/// gyro bias itself turns by α in the world.
pub const MAX_WINDOW_ROTATION_RAD: f64 = 0.35;

/// The steadiness tests' margin, in standard errors of the unsteady variance.
/// That variance (the variance about the trend less the noise variance) is,
/// for a white noise of variance σ², the lag-1 autocovariance, whose standard
/// error is `σ²/√N`; a window is unsteady when it exceeds the limit by more
/// than this many of them.
pub const STEADINESS_TEST_SIGMAS: f64 = 3.0;

/// Relative slack of the `min_duration` test: the accumulated `dt` of f32
/// samples falls short of the nominal by ~1e-6 relative (200 × 0.01 f32 < 2).
const DURATION_REL_TOL: f64 = 1e-4;

/// The variance of a rate averaged with the least-squares slope's weights
/// (parabolic in time) over that of the plain mean: `6/5` for many samples.
const SLOPE_WEIGHTED_MEAN_VAR_RATIO: f64 = 1.2;

/// Tuning of the start-up calibration and its tests.
///
/// Every threshold on a spread is on the motion **beyond the measured noise**
/// (see the module docs), so the same defaults admit a vehicle at rest and one
/// hovering with the prototype's vibration (gyro σ ≈ 5 °/s, accelerometer
/// σ ≈ 3 m/s² per sample at 100 Hz).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
#[cfg_attr(feature = "serde", serde(bound(deserialize = "T: Float + serde::Deserialize<'de>")))]
pub struct CalibrationParams<T> {
    /// Shortest accumulated time (s). Default 2.
    pub min_duration: T,
    /// Fewest accumulated samples with valid gyro and accelerometer. Default 50.
    pub min_samples: u32,
    /// Largest standard deviation of each accelerometer axis about its trend, beyond its noise
    /// (m/s²): shaking, swinging, accelerating. Default 1.5 (≈ 9° rms of tilt wobble at g).
    pub acc_motion_std_max: T,
    /// Largest standard deviation of each axis of the magnetic direction (unit vector) about its
    /// trend, beyond its noise: a swinging heading or a disturbed field. Default 0.1 (≈ 6°).
    pub mag_motion_std_max: T,
    /// Largest `| |mean acc| − gravity |` (m/s²). Default 0.5.
    pub acc_norm_tol: T,
    /// Largest gyro bias accepted, norm (rad/s). Default 0.1 (≈ 5.7 °/s).
    pub gyro_bias_max: T,
    /// Largest standard error of the vertical bias component when it is corrected for a turn
    /// the compass saw (rad/s). Default 0.0175 (1 °/s, the spread of the bias the project
    /// assumes): a turn measured less precisely than that is refused rather than subtracted.
    pub turn_bias_std_max: T,
    /// Gravity g0 (m/s²). Default 9.81 (paper).
    pub gravity: T,
}

impl<T: Float> Default for CalibrationParams<T> {
    fn default() -> Self {
        Self {
            min_duration: c(2.0),
            min_samples: 50,
            acc_motion_std_max: c(1.5),
            mag_motion_std_max: c(0.1),
            acc_norm_tol: c(0.5),
            gyro_bias_max: c(0.1),
            turn_bias_std_max: c(1f64.to_radians()),
            gravity: c(9.81),
        }
    }
}

/// Why the start-up calibration gave no result.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum CalibrationError {
    /// Fewer valid samples than `min_samples`.
    TooFewSamples,
    /// Less accumulated time than `min_duration`.
    TooShort,
    /// An accelerometer axis varied about its trend by more than its noise and
    /// `acc_motion_std_max` (the vehicle shook, swung or accelerated), or its trend shows a
    /// steady tilting ([`TILT_TEST_CHI2`]).
    AccNotAtRest,
    /// The mean specific force is not gravity (rotation or acceleration during the window).
    AccNormNotGravity,
    /// The magnetic direction varied about its trend by more than its noise and
    /// `mag_motion_std_max`: the heading swung or the field was disturbed.
    MagNotSteady,
    /// The compass shows a turn that cannot be told from the gyro bias precisely enough
    /// (`turn_bias_std_max`).
    Turning,
    /// The vehicle turned more than [`MAX_WINDOW_ROTATION_RAD`] during the window.
    TurnedTooFar,
    /// The bias (the mean gyro, less any observed turn) exceeds `gyro_bias_max`: an unobserved
    /// turn, or a sensor fault.
    GyroBiasTooLarge,
}

impl fmt::Display for CalibrationError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            CalibrationError::TooFewSamples => "start-up calibration: too few valid samples",
            CalibrationError::TooShort => "start-up calibration: window shorter than the minimum duration",
            CalibrationError::AccNotAtRest => {
                "start-up calibration: accelerometer varies beyond its noise or tilts steadily, the vehicle moved"
            }
            CalibrationError::AccNormNotGravity => "start-up calibration: mean specific force is not gravity",
            CalibrationError::MagNotSteady => {
                "start-up calibration: magnetic direction varies beyond its noise, heading swung or field disturbed"
            }
            CalibrationError::Turning => {
                "start-up calibration: the compass shows a turn too imprecise to separate from the gyro bias"
            }
            CalibrationError::TurnedTooFar => "start-up calibration: the vehicle turned too far during the window",
            CalibrationError::GyroBiasTooLarge => {
                "start-up calibration: mean gyro too large for a bias (a turn the compass did not see, or a fault)"
            }
        })
    }
}

impl core::error::Error for CalibrationError {}

/// The start-up calibration's output.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Calibration<T: Float> {
    /// Attitude at the window's first sample, body-to-world (TRIAD of the mean accelerometer and
    /// magnetic reading, turned back to the first sample by the observed turn).
    pub q_body_to_world: UnitQuaternion<T>,
    /// Gyro bias (rad/s, body): the mean gyro, less the observed turn when there was one.
    pub gyro_bias: Vector3<T>,
    /// Standard error of `gyro_bias` per axis (rad/s), from the measured noise: the gyro's, the
    /// compass trend's when a turn was subtracted, and the accelerometer trend's for the net tilt
    /// it cannot exclude (on the horizontal components).
    pub gyro_bias_std: Vector3<T>,
    /// The mean rate about the vertical the compass saw over the window, as a body vector
    /// (rad/s; zero without a compass).
    pub turn_rate_body: Vector3<T>,
    /// Whether that rate was demonstrably not zero ([`TURN_TEST_SIGMAS`]), so subtracted.
    pub turning: bool,
    /// Whether the heading came from a magnetic reading (else it is 0).
    pub heading_observable: bool,
    /// Valid samples used.
    pub samples: u32,
    /// Accumulated time (s).
    pub duration: T,
}

impl<T: Float> Calibration<T> {
    /// The initial attitude as ZYX Euler angles.
    pub fn euler(&self) -> Euler<T> {
        euler_from_quaternion(&self.q_body_to_world)
    }
    /// Start an estimator from this calibration (`initialize(q, bias)`).
    pub fn apply<E: AttitudeEstimator<T> + ?Sized>(&self, estimator: &mut E) {
        estimator.initialize(self.q_body_to_world, self.gyro_bias);
    }
}

/// Accumulates the first seconds at rest or in hover (see the module docs for the rule).
///
/// Samples with a NaN/inf gyro or accelerometer are ignored (not counted);
/// magnetic readings are accumulated separately (3-axis preferred over 2-axis when both occur).
/// A sample's time is the accumulated `dt` up to and including it (its gyro drives the step
/// that ends at it, as in the estimators).
#[derive(Clone, Debug, PartialEq)]
pub struct StartupCalibration<T: Float> {
    params: CalibrationParams<T>,
    samples: u32,
    duration: T,
    /// gyro readings (rad/s)
    gyr: Window3<T>,
    /// gyro readings integrated over time (rad), for the slope-weighted mean rate
    gyr_angle: Window3<T>,
    gyr_angle_now: Vector3<T>,
    /// accelerometer readings (m/s²)
    acc: Window3<T>,
    /// 3-axis magnetic readings
    mag3: Window3<T>,
    /// 2-axis compass readings as (x, y, 0)
    compass2: Window3<T>,
}

impl<T: Float> StartupCalibration<T> {
    /// An empty accumulator.
    pub fn new(params: CalibrationParams<T>) -> Self {
        Self {
            params,
            samples: 0,
            duration: T::zero(),
            gyr: Window3::new(),
            gyr_angle: Window3::new(),
            gyr_angle_now: Vector3::zeros(),
            acc: Window3::new(),
            mag3: Window3::new(),
            compass2: Window3::new(),
        }
    }

    /// The parameters.
    pub fn params(&self) -> &CalibrationParams<T> {
        &self.params
    }

    /// Valid samples accumulated so far.
    pub fn samples(&self) -> u32 {
        self.samples
    }

    /// Time accumulated so far (s).
    pub fn duration(&self) -> T {
        self.duration
    }

    /// Add one sample.
    pub fn push(&mut self, sample: &ImuSample<T>) {
        let gyr_ok = sample.gyr_body.iter().all(|x| x.is_finite());
        if !(gyr_ok && usable_vector(&sample.acc_body)) {
            return;
        }
        self.samples += 1;
        if sample.dt.is_finite() && sample.dt > T::zero() {
            self.duration += sample.dt;
            self.gyr_angle_now += sample.gyr_body * sample.dt;
        }
        let t = self.duration;
        self.gyr.push(t, &sample.gyr_body);
        self.gyr_angle.push(t, &self.gyr_angle_now);
        self.acc.push(t, &sample.acc_body);
        match sample.mag {
            MagReading::Mag3(m) if usable_vector(&m) => self.mag3.push(t, &m),
            MagReading::Compass2 { x, y } if x.is_finite() && y.is_finite() => {
                self.compass2.push(t, &Vector3::new(x, y, T::zero()))
            }
            _ => {}
        }
    }

    /// The calibration, if the window is long enough and passed the tests (module docs).
    pub fn finish(&self) -> Result<Calibration<T>, CalibrationError> {
        let p = &self.params;
        if self.samples < p.min_samples.max(3) {
            return Err(CalibrationError::TooFewSamples);
        }
        if self.duration < p.min_duration * c::<T>(1.0 - DURATION_REL_TOL) {
            return Err(CalibrationError::TooShort);
        }
        // 1. steadiness: what the accelerometer and compass show beyond a steady turn and noise
        if self.acc.unsteady(p.acc_motion_std_max * p.acc_motion_std_max) {
            return Err(CalibrationError::AccNotAtRest);
        }
        let acc_norm = self.acc.mean().norm();
        let norm_error = (acc_norm - p.gravity).abs();
        if !norm_error.is_finite() || norm_error > p.acc_norm_tol {
            return Err(CalibrationError::AccNormNotGravity);
        }
        let mag = self.mag_window();
        if let Some(m) = mag {
            let norm2 = m.mean().norm_squared();
            if m.unsteady(p.mag_motion_std_max * p.mag_motion_std_max * norm2) {
                return Err(CalibrationError::MagNotSteady);
            }
        }
        // 2. tilt: a hovering vehicle's tilt is bounded, so its accelerometer shows no steady trend
        let down = -self.acc.mean() / acc_norm;
        let acc_slope_var = self.acc.noise_var().sum() / c::<T>(3.0) / self.acc.t_m2();
        let down_trend = self.acc.slope() - down * down.dot(&self.acc.slope());
        // (as a product, so that noise-free data with no trend passes and with one is refused)
        if down_trend.norm_squared() > c::<T>(TILT_TEST_CHI2) * acc_slope_var {
            return Err(CalibrationError::AccNotAtRest);
        }
        // 3. heading: the rate about down that the field's trend shows, and whether it is not 0
        let (turn_rate, turn_var) = mag
            .and_then(|w| self.heading_rate(w, &down))
            .unwrap_or((T::zero(), T::zero()));
        let turning = turn_rate * turn_rate > c::<T>(TURN_TEST_SIGMAS * TURN_TEST_SIGMAS) * turn_var;
        // 4. the bias: the mean gyro; turning, its component along down is the slope-weighted
        //    mean gyro (whose weights are the trend's) less the turn rate
        let n: T = nalgebra::convert(self.samples as f64);
        let mean_var = self.gyr.noise_var() / n;
        // the net tilt over the window that the accelerometer's trend cannot exclude adds
        // its rate variance to the horizontal components
        let tilt_rate_var = acc_slope_var / (acc_norm * acc_norm);
        let horizontal_var =
            |v: Vector3<T>| v + (Vector3::repeat(T::one()) - down.component_mul(&down)) * tilt_rate_var;
        let (gyro_bias, bias_var) = if turning {
            let span = self.gyr.t_last - self.gyr.t_first;
            let rotation = turn_rate.abs() * span;
            if !rotation.is_finite() || rotation > c::<T>(MAX_WINDOW_ROTATION_RAD) {
                return Err(CalibrationError::TurnedTooFar);
            }
            let d2 = down.component_mul(&down);
            let vertical_var = mean_var.dot(&d2) * c::<T>(SLOPE_WEIGHTED_MEAN_VAR_RATIO) + turn_var;
            if !vertical_var.is_finite() || vertical_var > p.turn_bias_std_max * p.turn_bias_std_max {
                return Err(CalibrationError::Turning);
            }
            let vertical = self.gyr_angle.slope().dot(&down) - turn_rate;
            let bias = self.gyr.mean() + down * (vertical - self.gyr.mean().dot(&down));
            let var = mean_var.component_mul(&d2.map(|x| T::one() - x)) + d2 * vertical_var;
            (bias, horizontal_var(var))
        } else {
            (self.gyr.mean(), horizontal_var(mean_var))
        };
        let bias_norm = gyro_bias.norm();
        if !bias_norm.is_finite() || bias_norm > p.gyro_bias_max {
            return Err(CalibrationError::GyroBiasTooLarge);
        }
        // 5. the attitude: TRIAD of the means (at the mean time), turned back to the first sample
        let mag_mean = if self.mag3.n > 0 {
            MagReading::Mag3(self.mag3.mean())
        } else if self.compass2.n > 0 {
            MagReading::Compass2 {
                x: self.compass2.mean().x,
                y: self.compass2.mean().y,
            }
        } else {
            MagReading::None
        };
        let (q_mean, heading_observable) =
            attitude_from_acc_mag(&self.acc.mean(), &mag_mean).ok_or(CalibrationError::AccNormNotGravity)?;
        let q_body_to_world = if turning {
            // body rates: R(t) = R(t̄) Exp(ω (t − t̄)), so R(t_first) = R(t̄) Exp(−ω (t̄ − t_first))
            q_mean * UnitQuaternion::from_scaled_axis(down * (-turn_rate * (self.acc.t_mean() - self.acc.t_first)))
        } else {
            q_mean
        };
        Ok(Calibration {
            q_body_to_world,
            gyro_bias,
            gyro_bias_std: bias_var.map(|v| v.sqrt()),
            turn_rate_body: down * turn_rate,
            turning,
            heading_observable,
            samples: self.samples,
            duration: self.duration,
        })
    }

    /// The magnetic window in use: 3-axis if any, else 2-axis, if it has enough samples for a trend.
    fn mag_window(&self) -> Option<&Window3<T>> {
        let w = if self.mag3.n > 0 { &self.mag3 } else { &self.compass2 };
        (w.n >= 3 && w.t_m2() > T::zero() && w.mean().norm_squared() > c::<T>(1e-20)).then_some(w)
    }

    /// The mean rate about down ω_v (rad/s) that the trend of the magnetic window shows, and its
    /// variance: with the field m turning about down d in the body frame, `ṁ = m × ω_v d`, so
    /// `ṁ · (d × m) = −ω_v |m_h|²` (`m_h` the field's horizontal part). A 2-axis compass is taken
    /// as level (d = body z). `None` if the field has no horizontal part.
    fn heading_rate(&self, w: &Window3<T>, down: &Vector3<T>) -> Option<(T, T)> {
        let d = if self.mag3.n == 0 { Vector3::z() } else { *down };
        let east = d.cross(&w.mean());
        let h2 = east.norm_squared();
        if !h2.is_finite() || h2 <= c::<T>(MAG_HORIZONTAL_MIN_FRACTION) * w.mean().norm_squared() {
            return None;
        }
        let axes = if self.mag3.n == 0 { 2.0 } else { 3.0 };
        let slope_var = w.trend_var().sum() / c::<T>(axes);
        let rate = -w.slope().dot(&east) / h2;
        let var = slope_var / h2;
        (rate.is_finite() && var.is_finite()).then_some((rate, var))
    }
}
