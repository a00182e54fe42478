//! # hoverlab-flight
//!
//! Everything that runs on the vehicle, `#![no_std]` and without an allocator:
//! the attitude estimators of the paper (section III) and better ones, the
//! start-up calibration, the LQR control law `u = u0 − K (x − x_ref)`
//! (paper section III-A and IV-B), PWM limits, the range-finder conversion
//! (paper Fig. 3) and the high-pass filter for the vertical speed (section IV-B).
//!
//! Generic over the float type `T: RealField + Copy` ([`Float`]): `f32` on a
//! board, `f64` in simulation.
//!
//! ## Conventions (DESIGN.md)
//! - World frame NED, body frame FRD; quaternions are body-to-world
//!   (`v_ned = q ⊗ v_body ⊗ q*`), Hamilton, scalar first in [`nalgebra::Quaternion::new`].
//! - The accelerometer input is the **specific force** in the body frame: level
//!   and at rest it reads `(0, 0, −g)`. The paper writes `ā = S g` (reading `+g`);
//!   the paper's filters flip the sign at their entry, never the data.
//! - Gyro in rad/s (body), magnetometer in any unit (only its direction counts).
//! - SI units inside; the unit is in the name where it is not SI (`pwm_us`).
//!
//! ## Robustness rules (every estimator follows them)
//! - A NaN, infinite or zero-norm reading makes that sensor's part of the update
//!   skipped (gyro-only propagation; a bad gyro holds the state); the skip is
//!   counted in [`Health`] and never reaches the state.
//! - The Euler-angle filters near θ = ±90°, where T(Φ) (paper eq. 6) is
//!   singular, clamp cos θ and raise [`EstimateFlags::gimbal_clamped`] instead
//!   of producing inf.
//! - Covariance updates use the Joseph form and are re-symmetrized;
//!   quaternions and rotation matrices are renormalized every step.
#![no_std]
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod attitude;
pub mod calibration;
pub mod control;
pub mod estimators;
pub mod filters;
pub mod range_finder;
pub mod types;

pub use estimators::AttitudeEstimator;
pub use types::{AttitudeEstimate, EstimateFlags, Euler, Float, Health, ImuSample, MagReading};
