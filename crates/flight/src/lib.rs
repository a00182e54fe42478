//! # hoverlab-flight
//!
//! Everything that runs on the vehicle, `#![no_std]` and without an allocator:
//! the attitude estimators of the paper (section III) and better ones, the
//! start-up calibration, the LQR control law `u = u0 − K (x − x_ref)`
//! (paper section III-A and IV-B), its LQI form with anti-windup ([`integral`]) and the
//! thrust-priority mixer ([`mixer`]), PWM limits, the range-finder conversion
//! (paper Fig. 3) and the high-pass filter for the vertical speed (section IV-B).
//!
//! Generic over the float type `T: RealField + Copy` ([`Float`]): `f32` on a
//! board, `f64` in simulation.
//!
//! # Example: the estimator and the 8-state control law on a board (f32)
//! ```
//! use hoverlab_flight::control::{error8, LqrLaw, PwmLimits};
//! use hoverlab_flight::estimators::{mekf::{Mekf, Params}, AttitudeEstimator};
//! use hoverlab_flight::{ImuSample, MagReading};
//! use nalgebra::{SMatrix, SVector, Vector3};
//!
//! let mut est = Mekf::<f32>::new(Params::default());
//! // the 4×8 gain `hoverlab design --json` prints as dlqr8.K (zero here)
//! let k8: SMatrix<f32, 4, 8> = SMatrix::zeros();
//! let law = LqrLaw::new(k8, [1254.2, 1250.0, 1265.9, 1322.9], PwmLimits::paper()).unwrap();
//! // every 10 ms: gyro (rad/s), specific force (m/s²), compass
//! let sample = ImuSample::new(0.01, Vector3::zeros(), Vector3::new(0.0, 0.0, -9.81))
//!     .with_mag(MagReading::Compass2 { x: 1.0, y: 0.0 });
//! let e = est.update(&sample);
//! // every 20 ms: x = [W, P, Q, R, Z, φ, θ, ψ] against hover at 1 m
//! let eu = e.euler(); // the angles, from the quaternion for a quaternion filter
//! let x = SVector::<f32, 8>::from([0.0, 0.0, 0.0, 0.0, -1.0, eu.roll, eu.pitch, eu.yaw]);
//! let x_ref = SVector::<f32, 8>::from([0.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0]);
//! let pwm_us: [u16; 4] = law.command_from_error(&error8(&x, &x_ref)).to_u16();
//! assert_eq!(pwm_us, [1254, 1250, 1266, 1323]); // PWM₀ rounded to integer µs
//! ```
//!
//! ## Conventions (docs/conventions.md)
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
pub mod integral;
pub mod mixer;
pub mod range_finder;
pub mod types;

pub use estimators::AttitudeEstimator;
pub use types::{AttitudeCovariance, AttitudeEstimate, EstimateFlags, Euler, Float, Health, ImuSample, MagReading};
