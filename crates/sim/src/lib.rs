//! # hoverlab-sim
//!
//! The closed loop of the paper at separate physics / sensor / control rates
//! ([`closed_loop`]), scenario files ([`scenario`]), the paper's experiments
//! ([`experiments`], [`paper`]), Monte Carlo over seeds in parallel
//! ([`experiments::run_trials`]), the error statistics of its tables ([`metrics`])
//! and how each run ended ([`outcome`]).
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod analysis;
pub mod closed_loop;
pub mod design;
pub mod experiments;
pub mod metrics;
pub mod outcome;
pub mod paper;
pub mod scenario;
pub mod series;

pub use closed_loop::{RunOptions, RunOutput, run};
pub use design::Designed;
pub use outcome::{Outcome, OutcomeKind};
pub use scenario::Scenario;
