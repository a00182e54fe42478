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

/// Tuning of the start-up calibration and its rest test.
///
/// The rest test passes when, over the accumulated samples:
/// 1. each gyro axis has a standard deviation ≤ `gyro_std_max` (vibration allowed, no motion),
/// 2. each accelerometer axis has a standard deviation ≤ `acc_std_max`,
/// 3. the norm of the **mean** specific force is within `acc_norm_tol` of `gravity`
///    (any rotation during the window shortens the mean vector, any acceleration changes it),
/// 4. the mean gyro (the bias estimate) has norm ≤ `gyro_bias_max` (a constant turn is not a bias).
///
/// The defaults admit the paper's motors-on noise at 100 Hz (gyro PSD 0.3 (°/s)²/Hz → σ ≈ 5.5 °/s,
/// accelerometer PSD 0.093 (m/s²)²/Hz → σ ≈ 3 m/s²).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
#[cfg_attr(feature = "serde", serde(bound(deserialize = "T: Float + serde::Deserialize<'de>")))]
pub struct CalibrationParams<T> {
    /// Shortest accumulated time (s). Default 2.
    pub min_duration: T,
    /// Fewest accumulated samples with valid gyro and accelerometer. Default 50.
    pub min_samples: u32,
    /// Largest standard deviation of each gyro axis at rest (rad/s). Default 0.15.
    pub gyro_std_max: T,
    /// Largest standard deviation of each accelerometer axis at rest (m/s²). Default 4.
    pub acc_std_max: T,
    /// Largest `| |mean acc| − gravity |` (m/s²). Default 0.5.
    pub acc_norm_tol: T,
    /// Largest gyro bias accepted, norm of the mean gyro (rad/s). Default 0.1 (≈ 5.7 °/s).
    pub gyro_bias_max: T,
    /// Gravity g0 (m/s²). Default 9.81 (paper).
    pub gravity: T,
}

impl<T: Float> Default for CalibrationParams<T> {
    fn default() -> Self {
        Self {
            min_duration: c(2.0),
            min_samples: 50,
            gyro_std_max: c(0.15),
            acc_std_max: c(4.0),
            acc_norm_tol: c(0.5),
            gyro_bias_max: c(0.1),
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
    /// A gyro axis varied more than `gyro_std_max`: the vehicle moved.
    GyroNotAtRest,
    /// An accelerometer axis varied more than `acc_std_max`: the vehicle moved.
    AccNotAtRest,
    /// The mean specific force is not gravity (rotation or acceleration during the window).
    AccNormNotGravity,
    /// The mean gyro exceeds `gyro_bias_max`: the vehicle was turning.
    GyroBiasTooLarge,
}

impl fmt::Display for CalibrationError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            CalibrationError::TooFewSamples => "start-up calibration: too few valid samples",
            CalibrationError::TooShort => "start-up calibration: window shorter than the minimum duration",
            CalibrationError::GyroNotAtRest => "start-up calibration: gyro varies too much, not at rest",
            CalibrationError::AccNotAtRest => "start-up calibration: accelerometer varies too much, not at rest",
            CalibrationError::AccNormNotGravity => "start-up calibration: mean specific force is not gravity",
            CalibrationError::GyroBiasTooLarge => "start-up calibration: mean gyro too large for a bias, turning",
        })
    }
}

impl core::error::Error for CalibrationError {}

/// The start-up calibration's output.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Calibration<T: Float> {
    /// Initial attitude, body-to-world (TRIAD of the mean accelerometer and magnetic reading).
    pub q_body_to_world: UnitQuaternion<T>,
    /// Gyro bias (rad/s, body): the mean gyro reading at rest.
    pub gyro_bias: Vector3<T>,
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

/// Running mean and sum of squared deviations (Welford), per axis.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Welford3<T: Float> {
    mean: Vector3<T>,
    m2: Vector3<T>,
}

impl<T: Float> Welford3<T> {
    fn new() -> Self {
        Self {
            mean: Vector3::zeros(),
            m2: Vector3::zeros(),
        }
    }
    fn push(&mut self, n: u32, x: &Vector3<T>) {
        let nt: T = nalgebra::convert(n as f64);
        let delta = x - self.mean;
        self.mean += delta / nt;
        self.m2 += delta.component_mul(&(x - self.mean));
    }
    fn std(&self, n: u32) -> Vector3<T> {
        let d: T = nalgebra::convert((n.max(2) - 1) as f64);
        (self.m2 / d).map(|v| v.max(T::zero()).sqrt())
    }
}

/// Accumulates the first seconds at rest (see [`CalibrationParams`] for the rest test).
///
/// Samples with a NaN/inf gyro or accelerometer are ignored (not counted);
/// magnetic readings are averaged separately (3-axis preferred over 2-axis when both occur).
#[derive(Clone, Debug, PartialEq)]
pub struct StartupCalibration<T: Float> {
    params: CalibrationParams<T>,
    samples: u32,
    duration: T,
    gyr: Welford3<T>,
    acc: Welford3<T>,
    mag3_sum: Vector3<T>,
    mag3_n: u32,
    compass2_sum: (T, T),
    compass2_n: u32,
}

impl<T: Float> StartupCalibration<T> {
    /// An empty accumulator.
    pub fn new(params: CalibrationParams<T>) -> Self {
        Self {
            params,
            samples: 0,
            duration: T::zero(),
            gyr: Welford3::new(),
            acc: Welford3::new(),
            mag3_sum: Vector3::zeros(),
            mag3_n: 0,
            compass2_sum: (T::zero(), T::zero()),
            compass2_n: 0,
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
        }
        self.gyr.push(self.samples, &sample.gyr_body);
        self.acc.push(self.samples, &sample.acc_body);
        match sample.mag {
            MagReading::Mag3(m) if usable_vector(&m) => {
                self.mag3_sum += m;
                self.mag3_n += 1;
            }
            MagReading::Compass2 { x, y } if x.is_finite() && y.is_finite() => {
                self.compass2_sum.0 += x;
                self.compass2_sum.1 += y;
                self.compass2_n += 1;
            }
            _ => {}
        }
    }

    /// The calibration, if the window is long enough and passed the rest test.
    pub fn finish(&self) -> Result<Calibration<T>, CalibrationError> {
        let p = &self.params;
        if self.samples < p.min_samples.max(2) {
            return Err(CalibrationError::TooFewSamples);
        }
        if self.duration < p.min_duration {
            return Err(CalibrationError::TooShort);
        }
        if self
            .gyr
            .std(self.samples)
            .iter()
            .any(|&s| !s.is_finite() || s > p.gyro_std_max)
        {
            return Err(CalibrationError::GyroNotAtRest);
        }
        if self
            .acc
            .std(self.samples)
            .iter()
            .any(|&s| !s.is_finite() || s > p.acc_std_max)
        {
            return Err(CalibrationError::AccNotAtRest);
        }
        let norm_error = (self.acc.mean.norm() - p.gravity).abs();
        if !norm_error.is_finite() || norm_error > p.acc_norm_tol {
            return Err(CalibrationError::AccNormNotGravity);
        }
        let bias_norm = self.gyr.mean.norm();
        if !bias_norm.is_finite() || bias_norm > p.gyro_bias_max {
            return Err(CalibrationError::GyroBiasTooLarge);
        }
        let mag = if self.mag3_n > 0 {
            MagReading::Mag3(self.mag3_sum / nalgebra::convert::<f64, T>(self.mag3_n as f64))
        } else if self.compass2_n > 0 {
            let n: T = nalgebra::convert(self.compass2_n as f64);
            MagReading::Compass2 {
                x: self.compass2_sum.0 / n,
                y: self.compass2_sum.1 / n,
            }
        } else {
            MagReading::None
        };
        let (q, heading_observable) =
            attitude_from_acc_mag(&self.acc.mean, &mag).ok_or(CalibrationError::AccNormNotGravity)?;
        Ok(Calibration {
            q_body_to_world: q,
            gyro_bias: self.gyr.mean,
            heading_observable,
            samples: self.samples,
            duration: self.duration,
        })
    }
}
