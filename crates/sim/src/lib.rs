//! # hoverlab-sim
//!
//! The closed loop of the paper at separate physics / sensor / control rates
//! ([`closed_loop`]), scenario files ([`scenario`]), the paper's experiments
//! ([`experiments`], [`paper`]; the paper's printed numbers in [`paper_numbers`]), Monte Carlo over seeds in parallel
//! ([`experiments::run_trials`]), the error statistics of its tables ([`metrics`])
//! and how each run ended ([`outcome`]).
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod analysis;
pub mod barometer;
pub mod closed_loop;
pub mod design;
pub mod disturbance;
pub mod experiments;
pub mod integral_control;
pub mod metrics;
pub mod monte_carlo;
pub mod outcome;
pub mod paper;
pub mod paper_numbers;
pub mod position;
pub mod scenario;
pub mod series;
pub mod uncertainty;
pub mod vertical_channel;
pub mod vertical_filter;

pub use closed_loop::{RunOptions, RunOutput, run};
pub use design::Designed;
pub use outcome::{Outcome, OutcomeKind};
pub use scenario::Scenario;
