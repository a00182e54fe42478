//! The controllers a run needs, designed once per vehicle and rates: the
//! 12-state LQR of eq. (14) and the 8-state DLQR of eq. (24)–(25) at the control rate.

use hoverlab_design::paper::{ControllerConfig, design_dlqr8, design_lqr12};
use hoverlab_flight::control::{LqrLaw, PwmLimits, error8, error12, select8};
use hoverlab_model::{PlantState, Vehicle};
use nalgebra::{SMatrix, SVector};

/// Gains and operating point for the loop.
#[derive(Clone, Debug)]
pub struct Designed {
    /// PWM_0 per motor (µs)
    pub pwm0_us: [f64; 4],
    /// the 12-state law of eq. (14), u = PWM_0 − K (x − x_ref)
    pub law12: LqrLaw<f64, 12>,
    /// the 8-state law of eq. (25) at the control period
    pub law8: LqrLaw<f64, 8>,
    /// closed-loop eigenvalues of the 12-state design (re, im)
    pub eig12: Vec<(f64, f64)>,
    /// closed-loop eigenvalues of the 8-state discrete design (re, im)
    pub eig8: Vec<(f64, f64)>,
}

/// Why the controllers could not be designed.
#[derive(Debug, thiserror::Error)]
#[error("control design: {0}")]
pub struct DesignError(pub String);

impl Designed {
    /// Design both controllers for `vehicle` with the paper's weights; the DLQR at `1 / control_hz`.
    pub fn paper(vehicle: &Vehicle, control_hz: f64) -> Result<Designed, DesignError> {
        Self::with_config(vehicle, &ControllerConfig::default(), control_hz)
    }

    /// Design both controllers for `vehicle` with `config`'s weights; the DLQR at `1 / control_hz`
    /// (the control period of the loop overrides the file's `ts_s`).
    pub fn with_config(vehicle: &Vehicle, config: &ControllerConfig, control_hz: f64) -> Result<Designed, DesignError> {
        let err = |e: hoverlab_design::DesignError| DesignError(e.to_string());
        let model = hoverlab_model::try_linearize(vehicle).map_err(|e| DesignError(e.to_string()))?;
        let (a8, b8) = hoverlab_model::reduce_to_8(&model);
        let lqr12 = design_lqr12(&model.a, &model.b, &config.lqr12).map_err(err)?;
        let mut w8 = config.dlqr8.clone();
        w8.ts_s = 1.0 / control_hz;
        let dlqr8 = design_dlqr8(&a8, &b8, &w8).map_err(err)?;
        let limits = PwmLimits {
            pwm_min_us: vehicle.motors.pwm_min_us,
            pwm_max_us: vehicle.motors.pwm_max_us,
        };
        let k12 = SMatrix::<f64, 4, 12>::from_fn(|i, j| lqr12.k[(i, j)]);
        let k8 = SMatrix::<f64, 4, 8>::from_fn(|i, j| dlqr8.lqr.k[(i, j)]);
        let pwm0 = model.pwm0_us;
        Ok(Designed {
            pwm0_us: pwm0,
            law12: LqrLaw::new(k12, pwm0, limits).map_err(|e| DesignError(format!("{e}")))?,
            law8: LqrLaw::new(k8, pwm0, limits).map_err(|e| DesignError(format!("{e}")))?,
            eig12: lqr12.closed_loop_eigenvalues.iter().map(|c| (c.re, c.im)).collect(),
            eig8: dlqr8.lqr.closed_loop_eigenvalues.iter().map(|c| (c.re, c.im)).collect(),
        })
    }

    /// `lqr12` on the true state (position error in the yaw-aligned frame, ψ error wrapped: `control::error12`).
    pub fn lqr12_command(&self, s: &PlantState, x_ref: &[f64; 12]) -> [f64; 4] {
        let e = s.euler();
        let x = SVector::<f64, 12>::from([
            s.vel_body.x,
            s.vel_body.y,
            s.vel_body.z,
            s.omega_body.x,
            s.omega_body.y,
            s.omega_body.z,
            s.pos_ned.x,
            s.pos_ned.y,
            s.pos_ned.z,
            e.roll,
            e.pitch,
            e.yaw,
        ]);
        self.law12
            .command_from_error(&error12(&x, &SVector::from(*x_ref)))
            .pwm_us
    }

    /// `dlqr8` on estimated `x8 = [W, P, Q, R, Z, φ, θ, ψ]`; the reference in the 12-state order.
    pub fn dlqr8_command(&self, x8: &[f64; 8], x_ref: &[f64; 12]) -> [f64; 4] {
        let r8 = select8(&SVector::from(*x_ref));
        self.law8.command_from_error(&error8(&SVector::from(*x8), &r8)).pwm_us
    }
}
