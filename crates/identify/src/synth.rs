//! Bench measurements simulated by hoverlab's model (crates/model), for tests,
//! demonstrations and checking a procedure before running it on the bench:
//! each generator drives the model's own actuator or sensor code with a known
//! vehicle and returns the data an identification step reads.
//!
//! | generator | model code | paper |
//! | --- | --- | --- |
//! | [`range_finder_sweep`] | `RangeFinderSensor` (real mode: Fig. 3 curve, count noise, integer ADC) | Fig. 3 |
//! | [`motor_sweep`] | `Actuators::omega_command_rad_s` (quantizer, dead zone, static curve) + tachometer noise | Table I, Fig. 5 |
//! | [`motor_step_response`] | `Plant::step` (RK4, motor lag of eq. 12) at 1 kHz, 50 Hz PWM frames + tachometer noise | Fig. 6 |
//! | [`imu_at_rest`] | `SensorSuite::sample` (gyroscope, accelerometer, compass) at rest in hover, level | section II-C |
//!
//! Tachometer noise (not part of the model) comes from a seeded ChaCha20 stream.

use crate::motor_static::MotorStaticData;
use crate::motor_step::MotorStepData;
use crate::noise::NoiseData;
use crate::range_finder::RangeFinderData;
use hoverlab_flight::MagReading;
use hoverlab_model::sensors::noise::standard_normal;
use hoverlab_model::sensors::range_finder::RangeFinderSensor;
use hoverlab_model::{Actuators, Plant, PlantState, SensorConfig, SensorSuite, Vehicle};
use rand::SeedableRng;
use rand_chacha::ChaCha20Rng;

/// Physics step of the step-response simulation (s): the 1 kHz of docs/paper-gaps.md (paper Fig. 6).
pub const PHYSICS_DT_S: f64 = 1e-3;
/// PWM frame (s): the paper's 50 Hz square wave (paper section II-D).
pub const PWM_FRAME_S: f64 = 0.02;

fn tach_rng(seed: u64) -> ChaCha20Rng {
    ChaCha20Rng::seed_from_u64(seed)
}

/// The range finder of `vehicle` (forced to real mode) read `samples` times at (paper Fig. 3)
/// each distance (cm); saturated readings are dropped, as on the bench.
pub fn range_finder_sweep(vehicle: &Vehicle, distances_cm: &[f64], samples: usize, seed: u64) -> RangeFinderData {
    let mut p = vehicle.range_finder.clone();
    p.mode = hoverlab_model::params::RangeFinderMode::Real;
    let mut sensor = RangeFinderSensor::new(&p, true, seed, 0);
    let mut points = Vec::new();
    for &z in distances_cm {
        for _ in 0..samples {
            let r = sensor.measure(z / 100.0);
            if let (Some(adc), false) = (r.adc_counts, r.saturated) {
                points.push((z, adc as f64));
            }
        }
    }
    RangeFinderData::from_points(&points)
}

/// Steady speeds of every motor at each PWM (µs), through the model's PWM chain (paper Table I, Fig. 5)
/// (integer quantizer, dead zone, static curve), read by a tachometer with
/// Gaussian noise `tach_noise_rad_s` on a spinning rotor (a stopped one reads 0).
pub fn motor_sweep(vehicle: &Vehicle, pwm_us: &[f64], tach_noise_rad_s: f64, seed: u64) -> MotorStaticData {
    let act = Actuators::new(vehicle);
    let mut rng = tach_rng(seed);
    let mut points = Vec::new();
    for motor in 0..4 {
        for &p in pwm_us {
            let w = act.omega_command_rad_s(&[p; 4])[motor];
            let read = if w > 0.0 {
                (w + tach_noise_rad_s * standard_normal(&mut rng)).max(0.0)
            } else {
                0.0
            };
            points.push((motor as u8 + 1, p, read));
        }
    }
    MotorStaticData::from_points(&points)
}

/// A PWM step `pwm_from → pwm_to` (µs) on every motor at `t_step_s` (rounded to a (paper Fig. 6)
/// PWM frame), simulated by the model's plant at 1 kHz starting from the steady
/// speed at `pwm_from`; motor `motor` (1–4) is read by a tachometer at `rate_hz`
/// with Gaussian noise.
#[allow(clippy::too_many_arguments)]
pub fn motor_step_response(
    vehicle: &Vehicle,
    motor: usize,
    pwm_from: f64,
    pwm_to: f64,
    t_step_s: f64,
    duration_s: f64,
    rate_hz: f64,
    tach_noise_rad_s: f64,
    seed: u64,
) -> MotorStepData {
    let i = motor.clamp(1, 4) - 1;
    let mut plant = Plant::new(vehicle.clone(), PlantState::hover(vehicle));
    plant.state.motor_omega_rad_s = plant.actuators.omega_command_rad_s(&[pwm_from; 4]);
    let t_step = (t_step_s / PWM_FRAME_S).round() * PWM_FRAME_S;
    let steps_per_sample = ((1.0 / rate_hz) / PHYSICS_DT_S).round().max(1.0) as usize;
    let n_steps = (duration_s / PHYSICS_DT_S).round() as usize;
    let mut rng = tach_rng(seed);
    let mut samples = Vec::new();
    for k in 0..=n_steps {
        let t = k as f64 * PHYSICS_DT_S;
        // the PWM in force this frame
        let frame_start = (t / PWM_FRAME_S + 1e-9).floor() * PWM_FRAME_S;
        let pwm = if frame_start + 1e-9 >= t_step { pwm_to } else { pwm_from };
        if k % steps_per_sample == 0 {
            let w = plant.state.motor_omega_rad_s[i];
            samples.push((t, pwm, w + tach_noise_rad_s * standard_normal(&mut rng)));
        }
        plant.step(&[pwm; 4], PHYSICS_DT_S);
    }
    MotorStepData::from_samples(&samples)
}

/// `duration_s` of IMU samples at `rate_hz` from the model's sensor suite (paper section II-C)
/// (gyroscope, accelerometer, compass), the vehicle at rest in the hover state,
/// level with heading 0 (what the paper records to measure the noise). Columns:
/// `t_s`, `gyr_*` (rad/s), `acc_*` (m/s²), `mag_x`, `mag_y` (and `mag_z` for a
/// 3-axis magnetometer).
pub fn imu_at_rest(vehicle: &Vehicle, rate_hz: f64, duration_s: f64, seed: u64, trial: u64) -> NoiseData {
    imu_at_rest_with(vehicle, rate_hz, duration_s, seed, trial, |_| {})
}

/// [`imu_at_rest`] with the sensor suite adjusted by `configure` first (e.g. a known gyro bias) (paper section II-C).
pub fn imu_at_rest_with(
    vehicle: &Vehicle,
    rate_hz: f64,
    duration_s: f64,
    seed: u64,
    trial: u64,
    configure: impl FnOnce(&mut SensorSuite),
) -> NoiseData {
    let plant = Plant::new(vehicle.clone(), PlantState::hover(vehicle));
    let config = SensorConfig {
        rate_hz,
        ..SensorConfig::default()
    };
    let mut suite = SensorSuite::new(vehicle, config, seed, trial);
    configure(&mut suite);
    let n = (duration_s * rate_hz).round() as usize;
    let names = [
        "gyr_x", "gyr_y", "gyr_z", "acc_x", "acc_y", "acc_z", "mag_x", "mag_y", "mag_z",
    ];
    let mut cols: Vec<Vec<f64>> = vec![Vec::with_capacity(n); names.len()];
    let mut three_axis = false;
    for _ in 0..n {
        let r = suite.sample(&plant);
        let m = match r.mag {
            MagReading::Compass2 { x, y } => [x, y, 0.0],
            MagReading::Mag3(m) => {
                three_axis = true;
                [m.x, m.y, m.z]
            }
            _ => [f64::NAN; 3],
        };
        for (k, v) in r.gyr_body.iter().chain(r.acc_body.iter()).chain(m.iter()).enumerate() {
            cols[k].push(*v);
        }
    }
    let keep = if three_axis { 9 } else { 8 };
    NoiseData {
        t_s: (0..n).map(|k| k as f64 / rate_hz).collect(),
        channels: names[..keep]
            .iter()
            .zip(cols)
            .map(|(n, c)| (n.to_string(), c))
            .collect(),
        lines: (2..n + 2).collect(),
    }
}
