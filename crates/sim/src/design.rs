//! The controllers a run needs, designed once per vehicle and rates: the
//! 12-state LQR of eq. (14) and the 8-state DLQR of eq. (24)–(25) at the control
//! rate, on the paper's rigid plant or (controller file `plant = "lag"`) on the
//! plant with the motor lag of eq. (12), the rotor speeds then estimated from the
//! commands sent ([`MotorLagModel`]).

use hoverlab_design::fixed::FixedLqr;
use hoverlab_design::paper::{
    ControllerConfig, DesignPlant, MotorLagModel, design_dlqr8, design_dlqr8_lag, design_lqr12, design_lqr12_lag,
};
use hoverlab_flight::control::{LqrLaw, PwmLimits, error8, error12, select8, state8, state12};
use hoverlab_model::{PlantState, Vehicle};
use nalgebra::SVector;

/// Gains and operating point for the loop.
#[derive(Clone, Debug)]
pub struct Designed {
    /// PWM_0 per motor (µs)
    pub pwm0_us: [f64; 4],
    /// the plant the gains were designed on
    pub plant: DesignPlant,
    /// the 12-state law of eq. (14), u = PWM_0 − K (x − x_ref) (rigid design)
    pub law12: LqrLaw<f64, 12>,
    /// the 8-state law of eq. (25) at the control period (rigid design)
    pub law8: LqrLaw<f64, 8>,
    /// the lag-aware laws, when `plant` is [`DesignPlant::Lag`]
    pub lag: Option<LagLaws>,
    /// closed-loop eigenvalues of the 12-state design, on its design plant (re, im)
    pub eig12: Vec<(f64, f64)>,
    /// closed-loop eigenvalues of the 8-state discrete design, on its design plant (re, im)
    pub eig8: Vec<(f64, f64)>,
}

/// The laws of a lag-aware design: the state is extended by the rotor-speed
/// deviations δω1..δω4, which the controller estimates from its own commands.
#[derive(Clone, Debug)]
pub struct LagLaws {
    /// `u = PWM_0 − K [x12 − x_ref; δω̂]` (4 × 16)
    pub law16: LqrLaw<f64, 16>,
    /// `u = PWM_0 − K [x8 − x_ref; δω̂]` (4 × 12) at the control period
    pub law8: LqrLaw<f64, 12>,
    /// the motor model the controller runs over one control period
    pub motor: MotorLagModel,
}

/// The controller's memory between ticks: its estimate of the rotor-speed deviations.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ControllerState {
    /// δω̂ (rad/s): estimated rotor speeds minus ω0 (zero for a rigid design)
    pub delta_omega_rad_s: [f64; 4],
}

/// Why the controllers could not be designed.
#[derive(Debug, thiserror::Error)]
#[error("control design: {0}")]
pub struct DesignError(pub String);

fn law<const N: usize>(
    s: &hoverlab_design::LqrSolution,
    pwm0: [f64; 4],
    limits: PwmLimits<f64>,
) -> Result<LqrLaw<f64, N>, DesignError> {
    let fixed = FixedLqr::<N, 4>::try_from(s).map_err(|e| DesignError(e.to_string()))?;
    LqrLaw::new(fixed.k, pwm0, limits).map_err(|e| DesignError(format!("{e}")))
}

impl Designed {
    /// Design both controllers for `vehicle` with the paper's weights; the DLQR at `1 / control_hz`.
    pub fn paper(vehicle: &Vehicle, control_hz: f64) -> Result<Designed, DesignError> {
        Self::with_config(vehicle, &ControllerConfig::default(), control_hz)
    }

    /// Design both controllers for `vehicle` with `config`'s weights and plant; the
    /// DLQR at `1 / control_hz` (the control period of the loop overrides the file's `ts_s`).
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
        let pwm0 = model.pwm0_us;
        let eig = |s: &hoverlab_design::LqrSolution| s.closed_loop_eigenvalues.iter().map(|c| (c.re, c.im)).collect();
        let (lag, eig12, eig8) = match config.plant {
            DesignPlant::Rigid => (None, eig(&lqr12), eig(&dlqr8.lqr)),
            DesignPlant::Lag => {
                let m16 = hoverlab_model::linearize_with_motor_lag(vehicle);
                let (a12l, b12l) = hoverlab_model::reduce_lagged_to_12(&m16);
                let l16 = design_lqr12_lag(&m16.a, &m16.b, &config.lqr12, config.motor_q).map_err(err)?;
                let l8 = design_dlqr8_lag(&a12l, &b12l, &w8, config.motor_q).map_err(err)?;
                let motor =
                    MotorLagModel::new(vehicle.motors.tau_s, vehicle.motors.gain_rad_s_per_us, w8.ts_s).map_err(err)?;
                let laws = LagLaws {
                    law16: law(&l16, pwm0, limits)?,
                    law8: law(&l8.lqr, pwm0, limits)?,
                    motor,
                };
                (Some(laws), eig(&l16), eig(&l8.lqr))
            }
        };
        Ok(Designed {
            pwm0_us: pwm0,
            plant: config.plant,
            law12: law(&lqr12, pwm0, limits)?,
            law8: law(&dlqr8.lqr, pwm0, limits)?,
            lag,
            eig12,
            eig8,
        })
    }

    /// The 12-state vector of eq. (13) of the true plant state.
    pub fn state12(s: &PlantState) -> SVector<f64, 12> {
        let e = s.euler();
        let mut x = SVector::<f64, 12>::zeros();
        x[state12::U] = s.vel_body.x;
        x[state12::V] = s.vel_body.y;
        x[state12::W] = s.vel_body.z;
        x[state12::P] = s.omega_body.x;
        x[state12::Q] = s.omega_body.y;
        x[state12::R] = s.omega_body.z;
        x[state12::X] = s.pos_ned.x;
        x[state12::Y] = s.pos_ned.y;
        x[state12::Z] = s.pos_ned.z;
        x[state12::PHI] = e.roll;
        x[state12::THETA] = e.pitch;
        x[state12::PSI] = e.yaw;
        x
    }

    /// `lqr12` on the true state (position error in the yaw-aligned frame, ψ error
    /// wrapped: `control::error12`); a lag-aware design adds its rotor-speed estimate
    /// and advances it by the command sent.
    pub fn lqr12_command(&self, s: &PlantState, x_ref: &[f64; 12], mem: &mut ControllerState) -> [f64; 4] {
        let e12 = error12(&Self::state12(s), &SVector::from(*x_ref));
        match &self.lag {
            None => self.law12.command_from_error(&e12).pwm_us,
            Some(lag) => self.lag_command::<12, 16>(&lag.law16, lag, &e12, mem),
        }
    }

    /// `dlqr8` on estimated `x8 = [W, P, Q, R, Z, φ, θ, ψ]`; the reference in the 12-state order.
    pub fn dlqr8_command(&self, x8: &SVector<f64, 8>, x_ref: &[f64; 12], mem: &mut ControllerState) -> [f64; 4] {
        let e8 = error8(x8, &select8(&SVector::from(*x_ref)));
        match &self.lag {
            None => self.law8.command_from_error(&e8).pwm_us,
            Some(lag) => self.lag_command::<8, 12>(&lag.law8, lag, &e8, mem),
        }
    }

    /// A lag-aware law on `[error; δω̂]`, then the estimate advanced by the command sent.
    fn lag_command<const N: usize, const M: usize>(
        &self,
        law: &LqrLaw<f64, M>,
        lag: &LagLaws,
        error: &SVector<f64, N>,
        mem: &mut ControllerState,
    ) -> [f64; 4] {
        let pwm = law
            .command_from_error(&stack::<N, M>(error, &mem.delta_omega_rad_s))
            .pwm_us;
        let du = [0, 1, 2, 3].map(|i| pwm[i] - self.pwm0_us[i]);
        lag.motor.step(&mut mem.delta_omega_rad_s, &du);
        pwm
    }
}

/// `[x; δω]` of length `M = N + 4`.
fn stack<const N: usize, const M: usize>(x: &SVector<f64, N>, dw: &[f64; 4]) -> SVector<f64, M> {
    SVector::<f64, M>::from_fn(|i, _| if i < N { x[i] } else { dw[i - N] })
}

/// The 8-state vector of eq. (24) from its parts (named indices of `control::state8`).
pub fn state8_of(w: f64, rates: [f64; 3], z: f64, euler: [f64; 3]) -> SVector<f64, 8> {
    let mut x = SVector::<f64, 8>::zeros();
    x[state8::W] = w;
    x[state8::P] = rates[0];
    x[state8::Q] = rates[1];
    x[state8::R] = rates[2];
    x[state8::Z] = z;
    x[state8::PHI] = euler[0];
    x[state8::THETA] = euler[1];
    x[state8::PSI] = euler[2];
    x
}
