//! Down-sampling of a fast IMU to the fusion rate (parent module docs, "Fusion rate"): the
//! gyro steps of an interval are composed exactly (the paper's kinematics, eq. (3), one step
//! at a time), the accelerometer and magnetometer readings are averaged in the body frame at
//! the interval's start and handed to the fusion expressed in the frame at its end, as one
//! sample of the interval's length — the delta-angle down-sampling of PX4 EKF2's
//! `ImuDownSampler` and ArduPilot's EKF3.

use super::*;

/// The samples gathered since the last fusion.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Downsample<T: Float> {
    /// number of gyro steps gathered
    pub(super) n: u32,
    /// their total length (s)
    pub(super) t: T,
    /// the body's rotation over them, start frame → end frame (bias-corrected gyro)
    pub(super) dq: UnitQuaternion<T>,
    /// sum of the usable accelerometer readings, in the start frame (m/s²)
    acc: Vector3<T>,
    n_acc: u32,
    /// sum of the usable 3-axis magnetometer readings, in the start frame
    mag: Vector3<T>,
    n_mag: u32,
    /// the last usable 2-axis compass reading (it cannot be rotated between frames)
    compass: Option<(T, T)>,
    /// the one sample, kept whole for an interval of one step (which then fuses exactly as
    /// without down-sampling)
    first: Option<ImuSample<T>>,
}

impl<T: Float> Downsample<T> {
    pub(super) fn new() -> Self {
        Self {
            n: 0,
            t: T::zero(),
            dq: UnitQuaternion::identity(),
            acc: Vector3::zeros(),
            n_acc: 0,
            mag: Vector3::zeros(),
            n_mag: 0,
            compass: None,
            first: None,
        }
    }

    /// Add one sample whose gyro step is usable; `bias` is the filter's bias estimate
    /// (constant over the interval: only a fusion changes it).
    pub(super) fn push(&mut self, sample: &ImuSample<T>, bias: &Vector3<T>, acc_ok: bool, mag_ok: bool) {
        if self.n == 0 {
            self.first = Some(*sample);
        }
        self.n += 1;
        self.t += sample.dt;
        let dq = self.dq.into_inner() * exp_rotation(&((sample.gyr_body - bias) * sample.dt)).into_inner();
        self.dq = UnitQuaternion::new_unchecked(dq * inv_norm_near_one(dq.norm_squared()));
        let to_start = self.dq.to_rotation_matrix().into_inner();
        if acc_ok {
            self.acc += mul3v(&to_start, &sample.acc_body);
            self.n_acc += 1;
        }
        match sample.mag {
            MagReading::Mag3(m) if mag_ok => {
                self.mag += mul3v(&to_start, &m);
                self.n_mag += 1;
            }
            MagReading::Compass2 { x, y } if mag_ok => self.compass = Some((x, y)),
            _ => {}
        }
    }

    /// The interval as one sample (the raw sample when there was one step), and a fresh start.
    pub(super) fn take(&mut self, bias: &Vector3<T>) -> ImuSample<T> {
        let out = match (self.n, self.first) {
            (1, Some(first)) => first,
            _ => {
                let t = self.t;
                let to_end = self.dq.to_rotation_matrix().into_inner().transpose();
                let mean = |sum: &Vector3<T>, n: u32| mul3v(&to_end, &(sum * (T::one() / c::<T>(f64::from(n)))));
                // no usable accelerometer reading: a zero vector, which the fusion takes as unusable
                let acc = if self.n_acc > 0 {
                    mean(&self.acc, self.n_acc)
                } else {
                    Vector3::zeros()
                };
                let mag = if self.n_mag > 0 {
                    MagReading::Mag3(mean(&self.mag, self.n_mag))
                } else if let Some((x, y)) = self.compass {
                    MagReading::Compass2 { x, y }
                } else {
                    MagReading::None
                };
                ImuSample {
                    dt: t,
                    gyr_body: log_rotation(&self.dq) * (T::one() / t) + bias,
                    acc_body: acc,
                    mag,
                    // `Mekf` does not use the PWM commands
                    pwm_us: None,
                }
            }
        };
        *self = Self::new();
        out
    }
}
