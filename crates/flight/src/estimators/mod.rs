//! The attitude estimators, one module each, behind one interface.
//!
//! Each estimator is split as docs/architecture.md describes: `Params` (user tuning in physical
//! units, `Default` = the paper's tuning), coefficients derived once, and the
//! evolving state; `reset()` returns to the state after construction, and the
//! estimator is `Clone`, so a clone is a snapshot that continues the run exactly.

use crate::types::{AttitudeCovariance, AttitudeEstimate, Float, Health, ImuSample};
use nalgebra::{UnitQuaternion, Vector3};

pub mod any;
pub mod common;
pub mod dcm_complementary;
pub mod ekf;
pub mod kalman;
pub mod linear_kf;
pub mod madgwick;
pub mod mahony;
pub mod mekf;
pub mod passive_complementary;

/// One attitude estimator: fed one [`ImuSample`] at a time.
pub trait AttitudeEstimator<T: Float> {
    /// The estimator's name on the command line (`ekf`, `mekf`, …).
    fn name(&self) -> &'static str;
    /// Fuse one sample and return the new estimate.
    fn update(&mut self, sample: &ImuSample<T>) -> AttitudeEstimate<T>;
    /// The current estimate, without a new sample.
    fn estimate(&self) -> AttitudeEstimate<T>;
    /// Start from a known attitude and gyro bias (the start-up calibration's output).
    fn initialize(&mut self, q_body_to_world: UnitQuaternion<T>, gyro_bias: Vector3<T>);
    /// Back to the state right after construction (parameters kept).
    fn reset(&mut self);
    /// What was skipped since the last reset.
    fn health(&self) -> Health;
    /// The covariance of the current attitude error, for filters that carry one (Kalman
    /// filters); `None` for the others. Read when needed (a consistency test), not per update.
    fn attitude_covariance(&self) -> Option<AttitudeCovariance<T>> {
        None
    }
}

/// The estimators by name.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum FilterKind {
    /// paper eq. (15)–(18), after Premerlani
    DcmComplementary,
    /// paper eq. (19) without the bias term
    PassiveComplementary,
    /// paper eq. (19) with the bias term
    PassiveComplementaryBias,
    /// paper eq. (20)–(21)
    LinearKf,
    /// paper eq. (22)–(23)
    Ekf,
    /// paper eq. (22)–(23) with the gyro biases as states
    EkfBias,
    /// multiplicative (error-state) quaternion Kalman filter with gyro bias
    Mekf,
    /// Madgwick's gradient-descent filter
    Madgwick,
    /// Mahony's explicit complementary filter
    Mahony,
}

impl FilterKind {
    /// Every estimator, in the order reports list them.
    pub const ALL: [FilterKind; 9] = [
        FilterKind::DcmComplementary,
        FilterKind::PassiveComplementary,
        FilterKind::PassiveComplementaryBias,
        FilterKind::LinearKf,
        FilterKind::Ekf,
        FilterKind::EkfBias,
        FilterKind::Mekf,
        FilterKind::Madgwick,
        FilterKind::Mahony,
    ];

    /// The command-line name.
    pub fn name(self) -> &'static str {
        match self {
            FilterKind::DcmComplementary => "dcm-complementary",
            FilterKind::PassiveComplementary => "passive-complementary",
            FilterKind::PassiveComplementaryBias => "passive-complementary-bias",
            FilterKind::LinearKf => "linear-kf",
            FilterKind::Ekf => "ekf",
            FilterKind::EkfBias => "ekf-bias",
            FilterKind::Mekf => "mekf",
            FilterKind::Madgwick => "madgwick",
            FilterKind::Mahony => "mahony",
        }
    }

    /// Parse a command-line name.
    pub fn from_name(name: &str) -> Option<FilterKind> {
        FilterKind::ALL.into_iter().find(|k| k.name() == name)
    }

    /// Whether the estimator needs the PWM commands (only the linear KF).
    pub fn needs_pwm(self) -> bool {
        matches!(self, FilterKind::LinearKf)
    }
}
