//! Sensor models of paper section II-C, one module each: [`gyroscope`] (eq. 7),
//! [`accelerometer`] (eq. 8), [`compass`] (eq. 9–10), [`range_finder`] (eq. 11,
//! Fig. 3); [`noise`] holds the seeded streams. [`SensorSuite`] samples all four.
//!
//! Every random draw comes from a ChaCha20 stream of its own per sensor per trial,
//! so a `(seed, trial)` pair reproduces a run bit for bit. `SensorConfig::noise =
//! false` removes every stochastic term (white noise, gyro bias, count noise); the
//! deterministic parts stay (hard-iron bias from the vehicle file, integer ADC
//! counts and saturation of the real range finder).

pub mod accelerometer;
pub mod compass;
pub mod gyroscope;
pub mod noise;
pub mod range_finder;

use crate::error::{ModelError, positive_arg};
use crate::params::Vehicle;
use crate::plant::Plant;
use accelerometer::AccelerometerSensor;
use compass::CompassSensor;
use gyroscope::Gyroscope;
use hoverlab_flight::MagReading;
use nalgebra::Vector3;
use range_finder::RangeFinderSensor;
pub use range_finder::RangeReading;

/// How the sensors are sampled.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SensorConfig {
    /// Add the stochastic terms (white noise, gyro bias, ADC noise).
    pub noise: bool,
    /// Sample rate fs (Hz): sets the discrete noise variance PSD · fs and the bias
    /// random-walk step. The caller samples at this rate. DESIGN default: 100 Hz.
    pub rate_hz: f64,
}

impl Default for SensorConfig {
    /// Noise on, 100 Hz (docs/paper-gaps.md).
    fn default() -> Self {
        SensorConfig {
            noise: true,
            rate_hz: 100.0,
        }
    }
}

/// One sample of every sensor.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SensorReadings {
    /// Gyroscope (rad/s, body), paper eq. (7).
    pub gyr_body: Vector3<f64>,
    /// Accelerometer, specific force (m/s², body): `(0, 0, −g)` level at rest; paper eq. (8).
    pub acc_body: Vector3<f64>,
    /// Compass (eq. 10) or 3-axis magnetometer (eq. 9), per the vehicle's `compass.mode`.
    pub mag: MagReading<f64>,
    /// Range finder (eq. 11, Fig. 3).
    pub range: RangeReading,
    /// The gyro bias this sample carries (rad/s, body): the truth, for evaluation.
    pub gyro_bias_true: Vector3<f64>,
}

/// All sensors of the vehicle, each with its own random stream.
#[derive(Clone, Debug)]
pub struct SensorSuite {
    /// The sampling configuration.
    pub config: SensorConfig,
    /// Gyroscope.
    pub gyro: Gyroscope,
    /// Accelerometer.
    pub accelerometer: AccelerometerSensor,
    /// Compass / magnetometer.
    pub compass: CompassSensor,
    /// Range finder.
    pub range_finder: RangeFinderSensor,
}

impl SensorSuite {
    /// The vehicle's sensors for trial `trial` of seed `seed` (streams:
    /// [`noise::sensor_rng`]). Does not validate; a `rate_hz` that is not finite and
    /// positive makes the noise NaN when noise is on; see [`SensorSuite::try_new`].
    pub fn new(v: &Vehicle, config: SensorConfig, seed: u64, trial: u64) -> Self {
        let fs = config.rate_hz;
        let n = config.noise;
        SensorSuite {
            config,
            gyro: Gyroscope::new(&v.gyro, fs, n, seed, trial),
            accelerometer: AccelerometerSensor::new(&v.accelerometer, fs, n, seed, trial),
            compass: CompassSensor::new(&v.compass, fs, n, seed, trial),
            range_finder: RangeFinderSensor::new(&v.range_finder, n, seed, trial),
        }
    }

    /// [`SensorSuite::new`] after checking the vehicle and the rate.
    ///
    /// # Errors
    /// The vehicle's first broken rule, or a `rate_hz` that is not finite and positive.
    pub fn try_new(v: &Vehicle, config: SensorConfig, seed: u64, trial: u64) -> Result<Self, ModelError> {
        v.validate()?;
        positive_arg("rate_hz", config.rate_hz)?;
        Ok(Self::new(v, config, seed, trial))
    }

    /// The same suite with the accelerometer's centre-of-mass term set (default
    /// [`accelerometer::AccelModel::Physical`]; `QuasiStatic` is the paper's eq. 8 as simulated).
    pub fn with_accel_model(mut self, model: accelerometer::AccelModel) -> Self {
        self.accelerometer.model = model;
        self
    }

    /// The same suite with every white-noise term drawn with variance `PSD · bandwidth_hz`
    /// per sample instead of `PSD · rate_hz` (DESIGN's reading of a PSD sampled at fs).
    ///
    /// The paper's simulation reads its noise figures as per-sample variances: its
    /// Kalman R_k (eq. 21, 23) are the PSD numbers themselves, and its Table III EKF
    /// errors (2.02°, 1.78°) are the accelerometer's `sqrt(PSD) / g0` in angle. That
    /// is an equivalent noise bandwidth of 1 Hz: `with_noise_bandwidth_hz(1.0)`
    /// reproduces it. The gyro bias random walk keeps its real-time density.
    /// A `bandwidth_hz` that is not finite and positive leaves the suite unchanged.
    pub fn with_noise_bandwidth_hz(mut self, bandwidth_hz: f64) -> Self {
        if !(bandwidth_hz.is_finite() && bandwidth_hz > 0.0) {
            return self;
        }
        let k = (bandwidth_hz / self.config.rate_hz).sqrt();
        self.gyro.noise_std_rad_s *= k;
        self.accelerometer.noise_std_m_s2 *= k;
        self.compass.heading_noise_std_rad *= k;
        self
    }

    /// Sample every sensor at the plant's current state (call at `config.rate_hz`).
    pub fn sample(&mut self, plant: &Plant) -> SensorReadings {
        let s = &plant.state;
        let (gyr_body, gyro_bias_true) = self.gyro.measure(&s.omega_body);
        let acc_body = self
            .accelerometer
            .measure(&plant.kinematics(), &s.omega_body, &s.q_body_to_world);
        SensorReadings {
            gyr_body,
            acc_body,
            mag: self.compass.measure(&s.q_body_to_world),
            range: self.range_finder.measure(s.height_m()),
            gyro_bias_true,
        }
    }
}
