//! The position loop of issue 13 item 5: a motion-capture / GPS-like position
//! sensor ([`sensor`]), a per-axis Kalman filter fusing it with the accelerometer
//! ([`filter`]), and the outer loop of the cascade ([`outer`]) that turns the
//! position error into roll and pitch set-points for the 8-state inner loop
//! (or, `kind = "lqi12"`, the 12-state LQI on the estimated state,
//! `crate::integral_control::design_lqi12`).

pub mod channel;
pub mod filter;
pub mod outer;
pub mod sensor;
