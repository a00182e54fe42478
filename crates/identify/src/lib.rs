//! # hoverlab-identify
//!
//! From bench measurements to vehicle parameters: the identification of paper
//! section II, each step a fit with standard errors, a TOML fragment for the
//! vehicle file and an SVG plot of data against fit.
//!
//! | step | paper | module | fitted |
//! | --- | --- | --- | --- |
//! | range finder | Fig. 3 | [`range_finder`] | `z = a / (adc + b) + c` by Levenberg–Marquardt |
//! | motor static curve | Table I, Fig. 5, Table II | [`motor_static`] | dead zone, 2nd-order polynomial, PWM_0 and k_i at hover |
//! | motor step | Fig. 6, eq. (12) | [`motor_step`] | first-order time constant τ (and gain, delay) |
//! | sensor noise | section II-C | [`noise`] | Welch PSD per axis, Allan deviation, bias check |
//!
//! [`synth`] simulates each bench measurement with the model's own actuator and
//! sensor code (crates/model), for tests and for rehearsing a procedure.
//!
//! CSV input is read by column name ([`Table`]); a bad file is an
//! [`IdentifyError`] naming the line and what is wrong, never a panic.
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod error;
pub mod fft;
pub mod fragment;
pub mod lm;
pub mod motor_static;
pub mod motor_step;
pub mod noise;
pub mod plot;
pub mod range_finder;
pub mod synth;
pub mod table;

pub use error::{IdentifyError, Result};
pub use table::Table;
