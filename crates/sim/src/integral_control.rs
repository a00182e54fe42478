//! The LQI laws a run flies with scenario `[integral]` (issue 13 item 4): the
//! 8-state DLQR of eq. (24)–(25) with accumulators on Z and ψ, or the 12-state
//! model of eq. (13) discretized at the control rate with accumulators on X, Y, Z
//! and ψ (the position loop, `[position] kind = "lqi12"`), designed by
//! `hoverlab_design::lqi` on the vehicle's own linear model and flown by
//! `hoverlab_flight::integral::LqiLaw`, desaturated by the thrust-priority mixer
//! (`hoverlab_flight::mixer`) unless `mixer = "clamp"`.

use crate::design::DesignError;
use crate::scenario::{AntiWindupChoice, IntegralConfig, MixerChoice};
use hoverlab_design::fixed::to_fixed;
use hoverlab_design::lqi::{
    LQI8_INTEGRATED, LQI8_Q_INT_DEFAULT, LQI12_INTEGRATED, LQI12_Q_INT_DEFAULT, LqiDesign, design_lqi,
};
use hoverlab_design::paper::ControllerConfig;
use hoverlab_flight::control::PwmLimits;
use hoverlab_flight::integral::{AntiWindup, LqiLaw};
use hoverlab_flight::mixer::ThrustPriorityMixer;
use hoverlab_model::Vehicle;
use nalgebra::{DMatrix, SMatrix};

/// The 8-state LQI law (accumulators on Z, ψ).
pub type Lqi8 = LqiLaw<f64, 8, 2>;
/// The 12-state LQI law (accumulators on X, Y, Z, ψ).
pub type Lqi12 = LqiLaw<f64, 12, 4>;

fn err(e: impl std::fmt::Display) -> DesignError {
    DesignError(format!("LQI: {e}"))
}

/// The mixer's axis matrix: rows W', P', Q', R' of the vehicle's input matrix (eq. 13b).
pub fn mixer_axes(b12: &DMatrix<f64>) -> SMatrix<f64, 4, 4> {
    SMatrix::<f64, 4, 4>::from_fn(|i, j| b12[(2 + i, j)])
}

struct Parts {
    a: DMatrix<f64>,
    b: DMatrix<f64>,
    b12: DMatrix<f64>,
    pwm0: [f64; 4],
    limits: PwmLimits<f64>,
}

fn parts(vehicle: &Vehicle, eight: bool) -> Result<Parts, DesignError> {
    let model = hoverlab_model::try_linearize(vehicle).map_err(err)?;
    let (a, b) = if eight {
        hoverlab_model::reduce_to_8(&model)
    } else {
        (model.a.clone(), model.b.clone())
    };
    Ok(Parts {
        a,
        b,
        b12: model.b.clone(),
        pwm0: model.pwm0_us,
        limits: PwmLimits {
            pwm_min_us: vehicle.motors.pwm_min_us,
            pwm_max_us: vehicle.motors.pwm_max_us,
        },
    })
}

fn finish<const N: usize, const P: usize>(
    d: &LqiDesign,
    p: &Parts,
    integrated: [usize; P],
    cfg: &IntegralConfig,
) -> Result<LqiLaw<f64, N, P>, DesignError> {
    let kx = to_fixed::<4, N>("Kx", &d.k_state()).map_err(err)?;
    let ki = to_fixed::<4, P>("Ki", &d.k_integral()).map_err(err)?;
    let mut law = LqiLaw::new(kx, ki, integrated, d.ts_s, p.pwm0, p.limits)
        .map_err(err)?
        .with_anti_windup(match cfg.anti_windup {
            AntiWindupChoice::Conditional => AntiWindup::Conditional,
            AntiWindupChoice::None => AntiWindup::None,
        });
    if cfg.mixer == MixerChoice::ThrustPriority {
        law = law.with_mixer(ThrustPriorityMixer::new(mixer_axes(&p.b12), p.limits).map_err(err)?);
    }
    Ok(law)
}

/// The 8-state LQI for `vehicle` at `1 / control_hz`, the DLQR weights of `weights`
/// (eq. 25 by default) and the accumulator weights of `cfg`.
///
/// # Errors
/// The vehicle's linearization or the design failed.
pub fn design_lqi8(
    vehicle: &Vehicle,
    weights: &ControllerConfig,
    cfg: &IntegralConfig,
    control_hz: f64,
) -> Result<(Lqi8, LqiDesign), DesignError> {
    let p = parts(vehicle, true)?;
    let q_int = cfg.q_int.clone().unwrap_or(LQI8_Q_INT_DEFAULT.to_vec());
    let w = &weights.dlqr8.weights;
    let d = design_lqi(&p.a, &p.b, &LQI8_INTEGRATED, &w.q, &q_int, &w.r, 1.0 / control_hz).map_err(err)?;
    Ok((finish(&d, &p, LQI8_INTEGRATED, cfg)?, d))
}

/// The 12-state LQI for `vehicle` at `1 / control_hz` (eq. 14's weights by default,
/// the model of eq. 13 discretized by ZOH) and the accumulator weights of `cfg`.
///
/// # Errors
/// The vehicle's linearization or the design failed.
pub fn design_lqi12(
    vehicle: &Vehicle,
    weights: &ControllerConfig,
    cfg: &IntegralConfig,
    control_hz: f64,
) -> Result<(Lqi12, LqiDesign), DesignError> {
    let p = parts(vehicle, false)?;
    let q_int = cfg.q_int.clone().unwrap_or(LQI12_Q_INT_DEFAULT.to_vec());
    let w = &weights.lqr12;
    let d = design_lqi(&p.a, &p.b, &LQI12_INTEGRATED, &w.q, &q_int, &w.r, 1.0 / control_hz).map_err(err)?;
    Ok((finish(&d, &p, LQI12_INTEGRATED, cfg)?, d))
}
