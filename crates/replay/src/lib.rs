//! hoverlab's replay pipeline as a library: recorded IMU files into one [`Recording`], BROAD's
//! one or many recordings, and the estimator tuner.
//!
//! | module | what |
//! | --- | --- |
//! | [`io`] | readers: `_std.csv` layout (the `csv` crate: UTF-8 BOM, quoted headers, CRLF, `-` for stdin), RepoIMU, PX4 ULog (truncated logs read up to their last whole record), BROAD's HDF5, ROS 2 bags in MCAP, ArduPilot DataFlash; frame conversions |
//! | [`recording`] | [`Recording`]: time, gyro, accelerometer, magnetometer, reference, movement, PWM, frame, notes |
//! | [`metrics`] | BROAD's total / inclination / heading error and RMSE |
//! | [`reference_timing`] | the time offset between a reference and its IMU (from the accelerometer), the reference at shifted times |
//! | [`consistency`] | attitude NEES and σ coverage from [`hoverlab_flight::AttitudeCovariance`] |
//! | [`evaluate`] | run estimators over recordings (rayon), the per-recording report, the mean over recordings |
//! | [`tune`] | Nelder–Mead over an estimator's positive parameters |
//!
//! Every recording is in the project's convention once read: body FRD, world NED, quaternions
//! body-to-world, accelerometer as specific force (`(0, 0, −g)` level at rest).
//!
//! # Example
//! ```
//! use hoverlab_replay::io::{LoadOptions, load};
//! # let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
//! #     .join("tests/data/broad/07_undisturbed_fast_rotation_B_excerpt_std.csv");
//! let rec = load(&path, LoadOptions::default())?;
//! assert_eq!(rec.len(), 6286);
//! assert!(rec.has_mag && rec.movement.is_some());
//! # Ok::<(), anyhow::Error>(())
//! ```
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod consistency;
pub mod evaluate;
pub mod filter_config;
pub mod io;
pub mod metrics;
pub mod recording;
pub mod reference_timing;
pub mod tune;

pub use recording::{Format, Frame, Recording, ReferenceKind};
