//! The position loop of a run with `[position]`: the sensor and the filter stepped
//! at every sensor tick (after the estimators, whose attitude turns the
//! accelerometer into a north-east acceleration: `a = (R(q̂) f)_{N,E}`), and the
//! controller, cascaded ([`super::outer`]) or the 12-state LQI.

use super::filter::PositionFilter;
use super::outer::OuterLoop;
use super::sensor::PositionSensor;
use crate::integral_control::Lqi12;
use crate::scenario::PositionConfig;
use hoverlab_model::SensorReadings;
use nalgebra::UnitQuaternion;

/// Initial std of the filter's position (m) and speed (m/s): the start is known to
/// the position sensor's accuracy, the vehicle near rest.
const INITIAL_POSITION_STD_M: f64 = 0.05;
const INITIAL_SPEED_STD_M_S: f64 = 0.1;

/// Which controller uses the estimate.
#[derive(Clone, Debug)]
pub enum PositionController {
    /// the outer loop of the cascade
    Cascaded(OuterLoop),
    /// the 12-state LQI (boxed: it is large)
    Lqi12(Box<Lqi12>),
}

/// Sensor, filter and controller.
#[derive(Clone, Debug)]
pub struct PositionChannel {
    /// the sensor
    pub sensor: PositionSensor,
    /// the filter
    pub filter: PositionFilter,
    /// the controller
    pub controller: PositionController,
}

impl PositionChannel {
    /// The channel of `cfg` starting at north, east `ne_m`, sensors at `sensor_hz`.
    pub fn new(
        cfg: &PositionConfig,
        noise: bool,
        seed: u64,
        trial: u64,
        ne_m: [f64; 2],
        sensor_hz: f64,
        controller: PositionController,
    ) -> Self {
        PositionChannel {
            sensor: PositionSensor::new(cfg.sensor, noise, seed, trial, sensor_hz),
            filter: PositionFilter::new(
                &cfg.filter,
                cfg.sensor.noise_std_m,
                ne_m,
                INITIAL_POSITION_STD_M,
                INITIAL_SPEED_STD_M_S,
            ),
            controller,
        }
    }

    /// One sensor tick of `dt_s` at the true north, east position `true_ne_m`.
    pub fn step(&mut self, s: &SensorReadings, q_est: &UnitQuaternion<f64>, true_ne_m: [f64; 2], dt_s: f64) {
        let a = q_est * s.acc_body;
        self.filter.predict([a.x, a.y], dt_s);
        if let Some(r) = self.sensor.tick(true_ne_m) {
            self.filter.update(r.ne_m, r.delay_ticks);
        }
    }
}
