//! Errors of the model crate: a bad vehicle, a bad argument, or a motor speed the
//! static curve cannot reach.

use crate::params::VehicleError;
use thiserror::Error;

/// Why a model function refused its input.
#[derive(Debug, Error, PartialEq)]
#[non_exhaustive]
pub enum ModelError {
    /// The vehicle broke one of its rules (see [`crate::Vehicle::validate`]).
    #[error(transparent)]
    Vehicle(#[from] VehicleError),
    /// An argument was out of its domain (NaN, negative time step, ...).
    #[error("`{name}` = {value}: {rule}")]
    InvalidArgument {
        /// the argument's name
        name: &'static str,
        /// the offending value
        value: f64,
        /// the rule it breaks
        rule: &'static str,
    },
    /// A motor speed outside what the static curve ω_ss(PWM) can give (paper section II-D).
    #[error("motor {motor}: ω = {omega_rad_s} rad/s is not reachable (0, or within [{min_rad_s}, {max_rad_s}] rad/s)")]
    UnreachableSpeed {
        /// motor number, 1..=4 as in the paper
        motor: usize,
        /// the requested speed (rad/s)
        omega_rad_s: f64,
        /// the lowest spinning speed ω_ss(PWM_d) (rad/s)
        min_rad_s: f64,
        /// the vertex of the curve ω_max (rad/s)
        max_rad_s: f64,
    },
}

/// `Ok(x)` when `x` is finite and positive, else [`ModelError::InvalidArgument`].
pub(crate) fn positive_arg(name: &'static str, x: f64) -> Result<f64, ModelError> {
    if x.is_finite() && x > 0.0 {
        Ok(x)
    } else {
        Err(ModelError::InvalidArgument {
            name,
            value: x,
            rule: "must be a finite positive number",
        })
    }
}
