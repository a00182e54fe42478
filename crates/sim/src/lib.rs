//! # hoverlab-sim
//!
//! The closed loop of the paper at separate physics / sensor / control rates
//! ([`closed_loop`]), scenario files ([`scenario`]), the paper's experiments
//! ([`experiments`], [`paper`]), Monte Carlo over seeds in parallel
//! ([`experiments::run_trials`]) and the error statistics of its tables ([`metrics`]).
#![forbid(unsafe_code)]

pub mod closed_loop;
pub mod design;
pub mod experiments;
pub mod metrics;
pub mod paper;
pub mod scenario;
pub mod series;

pub use closed_loop::{RunOptions, RunOutput, run};
pub use design::Designed;
pub use scenario::Scenario;
