//! [`Recording`]: one recorded IMU file in the project's convention, whatever format it came in.

use hoverlab_flight::{ImuSample, MagReading};
use nalgebra::{UnitQuaternion, Vector3};
use std::path::PathBuf;

/// The world/body frames a CSV file is written in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum Frame {
    /// world NED, body FRD: the project's own convention, used as is
    Ned,
    /// world ENU, body z-up (FLU-like, as BROAD and RepoIMU): converted on load
    Enu,
}

/// The file formats the readers know.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum Format {
    /// comma-separated, columns by header name (`t_s,gyr_x,…`; BROAD's and pyulog's `_std.csv`)
    Csv,
    /// RepoIMU's original semicolon CSV with two header lines
    Repoimu,
    /// PX4 ULog
    Ulog,
    /// BROAD's original HDF5 (imu_gyr, imu_acc, imu_mag, opt_quat, movement, attribute sampling_rate), ENU
    Hdf5,
    /// ROS 2 bag in MCAP (sensor_msgs/Imu, MagneticField, PoseStamped / Odometry; REP 103 frames)
    Mcap,
    /// ArduPilot DataFlash `.bin` log (IMU, MAG, ATT / XKQ; FRD / NED)
    Dataflash,
}

/// What the reference attitude of a recording is.
#[derive(Clone, Debug, PartialEq)]
pub enum ReferenceKind {
    /// an external measurement (motion capture)
    GroundTruth,
    /// another estimator's output (PX4's on-board attitude): agreement, not accuracy
    OnboardEstimate(String),
    /// the file has no reference attitude
    None,
}

/// One recording, converted to the project's convention.
#[derive(Clone, Debug)]
pub struct Recording {
    /// where it was read from
    pub source: PathBuf,
    /// the format it was read as
    pub format: Format,
    /// the frames the file was written in; the data below are converted to NED / FRD whatever it was
    pub frame: Frame,
    /// sample times (s), strictly increasing
    pub t_s: Vec<f64>,
    /// the sensor samples, `dt` from the timestamps (the first one takes the second's)
    pub samples: Vec<ImuSample<f64>>,
    /// reference attitude body(FRD)-to-NED per sample, `None` where the file has none (NaN)
    pub reference: Vec<Option<UnitQuaternion<f64>>>,
    /// BROAD's movement flag, when the file has it
    pub movement: Option<Vec<bool>>,
    /// every sample carries a magnetometer reading
    pub has_mag: bool,
    /// every sample carries the four PWM commands
    pub has_pwm: bool,
    /// what the reference is
    pub reference_kind: ReferenceKind,
    /// the reference's own error, as its user states it (`--reference-std-deg`): the std (rad) of
    /// an isotropic body-frame rotation error of each reference attitude, independent of the
    /// estimate's. [`crate::consistency`] adds its covariance to the filter's; 0 (every reader's
    /// default) takes the reference as exact. It does not change the RMSE.
    pub reference_std: f64,
    /// what the reader did to the data beyond unit-free relabelling (alignments, holds, …)
    pub notes: Vec<String>,
}

impl Recording {
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.samples.len()
    }
    /// Samples with no reference attitude.
    pub fn reference_nan(&self) -> usize {
        self.reference.iter().filter(|r| r.is_none()).count()
    }
    /// True when the recording has no samples.
    pub fn is_empty(&self) -> bool {
        self.samples.is_empty()
    }
    /// The gyro (rad/s, body FRD) of every sample.
    pub fn gyr(&self) -> Vec<Vector3<f64>> {
        self.samples.iter().map(|s| s.gyr_body).collect()
    }
    /// The accelerometer (specific force, m/s², body FRD) of every sample.
    pub fn acc(&self) -> Vec<Vector3<f64>> {
        self.samples.iter().map(|s| s.acc_body).collect()
    }
    /// The magnetometer (body FRD, the file's unit) of every sample; `None` where a sample has none.
    pub fn mag(&self) -> Vec<Option<Vector3<f64>>> {
        self.samples
            .iter()
            .map(|s| match s.mag {
                MagReading::Mag3(m) => Some(m),
                _ => None,
            })
            .collect()
    }
    /// The four PWM commands (µs) of every sample; `None` where a sample has none.
    pub fn pwm_us(&self) -> Vec<Option<[f64; 4]>> {
        self.samples.iter().map(|s| s.pwm_us).collect()
    }

    /// The plausibility rule, applied by [`crate::io::load`] to every recording: a gyro reading
    /// with an axis beyond ±[`MAX_GYRO_RAD_S`] or an accelerometer reading with an axis beyond
    /// ±[`MAX_ACC_M_S2`] (finite, but no IMU measures it: a corrupted cell) becomes NaN, so every
    /// estimator skips it and counts it as it does a NaN cell, and a note says how many and the
    /// first time. A recording with no finite accelerometer reading left is an error (no filter
    /// can start). Returns the number of readings made NaN.
    pub fn screen_implausible(&mut self) -> anyhow::Result<usize> {
        let mut count = [0usize; 2];
        let mut first = [None; 2];
        for (i, s) in self.samples.iter_mut().enumerate() {
            for (k, (v, max)) in [(&mut s.gyr_body, MAX_GYRO_RAD_S), (&mut s.acc_body, MAX_ACC_M_S2)]
                .into_iter()
                .enumerate()
            {
                if v.iter().any(|x| x.is_finite() && x.abs() > max) {
                    *v = Vector3::repeat(f64::NAN);
                    count[k] += 1;
                    first[k].get_or_insert(i);
                }
            }
        }
        for (k, (what, limit)) in [
            ("gyro", format!("±{MAX_GYRO_RAD_S} rad/s")),
            ("accelerometer", format!("±{MAX_ACC_M_S2} m/s²")),
        ]
        .into_iter()
        .enumerate()
        {
            if let Some(i) = first[k] {
                self.notes.push(format!(
                    "{} implausible {what} reading(s) (an axis beyond {limit}) skipped like NaN, the first at t = {} s (sample {i})",
                    count[k],
                    self.t_s.get(i).copied().unwrap_or(f64::NAN)
                ));
            }
        }
        if !self.samples.iter().any(|s| s.acc_body.iter().all(|x| x.is_finite())) {
            anyhow::bail!(
                "no finite accelerometer reading in {} samples: no estimator can start",
                self.samples.len()
            );
        }
        Ok(count[0] + count[1])
    }
}

/// Largest gyro axis a reading may have (rad/s): 100 rad/s ≈ 5730 °/s, above the ±4000 °/s of
/// the widest-range MEMS gyros.
pub const MAX_GYRO_RAD_S: f64 = 100.0;

/// Largest accelerometer axis a reading may have (m/s²): 2000 m/s² ≈ 204 g, above the ±200 g of
/// high-g IMUs.
pub const MAX_ACC_M_S2: f64 = 2000.0;
