//! # hoverlab-design
//!
//! Control design for hoverlab: continuous and discrete algebraic Riccati
//! equations ([`riccati`], structure-preserving doubling), zero-order-hold
//! discretization ([`discretize`]), stabilizability / detectability checks and
//! capped eigenvalue computations ([`checks`]), LQR and DLQR ([`lqr`](mod@lqr)), LQI with integral action ([`lqi`]), and the
//! paper's two controllers with their controller file ([`paper`]).
//!
//! Everything works on `nalgebra::DMatrix<f64>` of any size; [`fixed`] wraps it
//! for fixed sizes (the gains go straight into `hoverlab_flight::control`).
//!
//! ```
//! let lqr12 = hoverlab_design::paper::lqr12_default().unwrap();
//! assert_eq!(lqr12.k.shape(), (4, 12));
//! assert!(lqr12.closed_loop_eigenvalues.iter().all(|l| l.re < 0.0));
//! ```
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod analysis;
pub mod checks;
pub mod discretize;
pub mod error;
pub mod fixed;
pub mod lqi;
pub mod lqr;
pub mod paper;
pub mod riccati;

pub use discretize::zoh;
pub use error::{DesignError, Result};
pub use lqr::{LqrSolution, dlqr, dlqr_with, lqr, lqr_with, sampled_closed_loop_eigenvalues, spectral_radius};
pub use riccati::{RiccatiOptions, RiccatiSolution, care, dare};
