//! # hoverlab-model
//!
//! The vehicle of the paper (section II): parameters ([`params`]), rigid-body
//! dynamics (eq. 1–5), actuators (section II-D, eq. 12), sensors (section II-C,
//! eq. 7–11) and the linearization about hover (eq. 13, 24).
#![forbid(unsafe_code)]

pub mod params;

pub use params::{Vehicle, VehicleError};
