//! The vertical channel of a run with `[barometer]`: the barometer sampled at its
//! own rate, and the vertical Kalman filter ([`crate::vertical_filter`]) stepped at
//! every sensor tick with the accelerometer, the range finder and (on its ticks)
//! the barometer. The accelerometer's specific force is turned into the NED
//! vertical acceleration with the feedback estimator's attitude:
//! `a_z = (R(q̂) f)_z + g₀` (specific force `f = a − g`, DESIGN.md).

use crate::barometer::Barometer;
use crate::scenario::BarometerConfig;
use crate::vertical_filter::VerticalFilter;
use hoverlab_model::SensorReadings;
use nalgebra::UnitQuaternion;

/// Initial std of the filter's height (m): the start is known to the range finder's accuracy.
const INITIAL_HEIGHT_STD_M: f64 = 0.05;
/// Initial std of the filter's vertical speed (m/s): the vehicle starts near rest.
const INITIAL_SPEED_STD_M_S: f64 = 0.1;

/// Barometer + vertical filter, with their schedule.
#[derive(Clone, Debug)]
pub struct VerticalChannel {
    /// the sensor
    pub barometer: Barometer,
    /// the filter
    pub filter: VerticalFilter,
    /// dlqr8 takes the filter's height and vertical speed
    pub feeds_controller: bool,
    every: usize,
    tick: usize,
    zero_height_m: f64,
}

impl VerticalChannel {
    /// The channel of `cfg` for trial `trial` of seed `seed`, starting at height
    /// `height_m` (where the barometer is zeroed), sensors at `sensor_hz`.
    pub fn new(cfg: &BarometerConfig, noise: bool, seed: u64, trial: u64, height_m: f64, sensor_hz: f64) -> Self {
        VerticalChannel {
            barometer: Barometer::new(cfg.sensor, noise, seed, trial),
            filter: VerticalFilter::new(cfg.filter, height_m, INITIAL_HEIGHT_STD_M, INITIAL_SPEED_STD_M_S),
            feeds_controller: cfg.feed_controller,
            every: (sensor_hz / cfg.sensor.rate_hz).round().max(1.0) as usize,
            tick: 0,
            zero_height_m: height_m,
        }
    }

    /// One sensor tick of `dt_s`: predict with the accelerometer seen through the
    /// attitude estimate `q_est`, correct with the range finder, and with the barometer
    /// (at the true height `true_height_m`) on its ticks.
    pub fn step(&mut self, s: &SensorReadings, q_est: &UnitQuaternion<f64>, g0: f64, true_height_m: f64, dt_s: f64) {
        let a_z = (q_est * s.acc_body).z + g0;
        self.filter.predict(a_z, dt_s);
        self.filter.update_range_finder(s.range.height_m, s.range.saturated);
        if self.tick.is_multiple_of(self.every) {
            let h = self.barometer.height_m(true_height_m, self.zero_height_m);
            self.filter.update_barometer(h);
        }
        self.tick += 1;
    }
}
