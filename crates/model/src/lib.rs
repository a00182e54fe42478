//! # hoverlab-model
//!
//! The vehicle of the paper (section II): parameters ([`params`]), rigid-body
//! dynamics (eq. 1–5, [`dynamics`]), actuators (section II-D, eq. 12,
//! [`actuators`]), sensors (section II-C, eq. 7–11, [`sensors`]), the RK4 plant
//! ([`plant`], [`integrator`]) and the linearization about hover (eq. 13, 24,
//! [`linearize()`]).
//!
//! Conventions (docs/conventions.md): world NED, body FRD, quaternion body-to-world, SI
//! inside; the accelerometer reads the specific force, `(0, 0, −g)` level at rest.
//!
//! # Example: one second of hover
//! ```
//! use hoverlab_model::{Plant, PlantState, Vehicle};
//! let v = Vehicle::default();
//! let mut plant = Plant::new(v.clone(), PlantState::hover(&v).at_height(1.0));
//! plant.actuators.quantize = false; // PWM_0 = 1254.2 µs is not an integer
//! for _ in 0..1000 {
//!     plant.step(&v.motors.pwm0_us, 1e-3);
//! }
//! assert!(plant.state.vel_body.norm() < 1e-6);
//! ```
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod actuators;
pub mod dynamics;
pub mod error;
pub mod integrator;
pub mod linearize;
pub mod params;
pub mod plant;
pub mod sensors;
pub mod state;

pub use actuators::{Actuators, MotorCurve};
pub use error::ModelError;
pub use linearize::{
    LinearModel, linearize, linearize_with_motor_lag, reduce_lagged_to_12, reduce_to_8, try_linearize,
};
pub use params::{Vehicle, VehicleError};
pub use plant::{Kinematics, Plant};
pub use sensors::{RangeReading, SensorConfig, SensorReadings, SensorSuite};
pub use state::PlantState;
