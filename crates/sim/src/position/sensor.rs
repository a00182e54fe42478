//! A position sensor: motion capture or GPS-like, NED north and east (m), sampled
//! at `rate_hz`, with white noise of std `noise_std_m` per axis and a transport
//! delay `delay_s` (each reading is the position `delay_s` before it arrives).
//! Defaults (assumed): a modest motion-capture system, 50 Hz, 1 cm, 20 ms (Vicon and
//! OptiTrack systems give sub-millimetre noise at 100–400 Hz; a GPS receiver gives
//! about 1 m at 5–10 Hz with 0.1–0.2 s of delay: `noise_std_m = 1.0`, `rate_hz = 5`,
//! `delay_s = 0.2`). Random stream: [`POSITION_STREAM`] of the trial.

use rand_chacha::ChaCha20Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};
use std::collections::VecDeque;

/// The trial's random stream for the position sensor (after the barometer's 12).
pub const POSITION_STREAM: u64 = 13;

/// Scenario `[position.sensor]`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PositionSensorParams {
    /// sample rate (Hz); must divide the sensor rate into whole ticks
    pub rate_hz: f64,
    /// white noise std per axis (m)
    pub noise_std_m: f64,
    /// transport delay (s), rounded to whole sensor ticks
    pub delay_s: f64,
}

impl Default for PositionSensorParams {
    fn default() -> Self {
        PositionSensorParams {
            rate_hz: 50.0,
            noise_std_m: 0.01,
            delay_s: 0.02,
        }
    }
}

/// One reading: the noisy north and east position of `delay_ticks` sensor ticks ago.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PositionReading {
    /// north, east (m)
    pub ne_m: [f64; 2],
    /// how many sensor ticks old it is
    pub delay_ticks: usize,
}

/// The sensor with its delay line.
#[derive(Clone, Debug)]
pub struct PositionSensor {
    /// its parameters
    pub params: PositionSensorParams,
    noise: bool,
    every: usize,
    delay_ticks: usize,
    tick: usize,
    line: VecDeque<[f64; 2]>,
    rng: ChaCha20Rng,
}

impl PositionSensor {
    /// A sensor for trial `trial` of seed `seed`, ticked at `sensor_hz`.
    pub fn new(params: PositionSensorParams, noise: bool, seed: u64, trial: u64, sensor_hz: f64) -> Self {
        PositionSensor {
            params,
            noise,
            every: (sensor_hz / params.rate_hz).round().max(1.0) as usize,
            delay_ticks: (params.delay_s * sensor_hz).round() as usize,
            tick: 0,
            line: VecDeque::new(),
            rng: crate::disturbance::trial_rng(seed, trial, POSITION_STREAM),
        }
    }

    /// One sensor tick with the true north, east position: a reading on the sensor's
    /// ticks once the delay line is full.
    pub fn tick(&mut self, true_ne_m: [f64; 2]) -> Option<PositionReading> {
        self.line.push_back(true_ne_m);
        if self.line.len() > self.delay_ticks + 1 {
            self.line.pop_front();
        }
        let due = self.tick.is_multiple_of(self.every);
        self.tick += 1;
        if !due || self.line.len() <= self.delay_ticks {
            return None;
        }
        let old = self.line[0];
        let mut n = [0.0; 2];
        if self.noise {
            for v in &mut n {
                let z: f64 = StandardNormal.sample(&mut self.rng);
                *v = self.params.noise_std_m * z;
            }
        }
        Some(PositionReading {
            ne_m: [old[0] + n[0], old[1] + n[1]],
            delay_ticks: self.delay_ticks,
        })
    }
}
