//! The paper's two controllers analysed on the plant as flown
//! (`hoverlab_design::analysis`): the rigid body of eq. (13) with the motor lag of
//! eq. (12), the zero-order hold of the control rate and the input latency.
//!
//! * 12-state LQR (eq. 14): its continuous loop on the 16-state lagged plant (Fig. 7's
//!   poles, lag included), that loop sampled at the configured rate and at
//!   1 kHz / 250 / 100 / 50 Hz (the gain as designed, applied through a zero-order
//!   hold), and the margins of the continuous loop.
//! * 8-state DLQR (eq. 25): designed at each rate as the simulator does (Ts = 1/rate)
//!   and run on the 8-state lagged plant (`[W, P, Q, R, Z, φ, θ, ψ, δω1..δω4]`:
//!   the 8-state loop does not control X, Y, U, V), and the margins of the sampled
//!   loop at the configured rate.
//!
//! The controllers see the true states (as `lqr12` does in the simulator; `dlqr8`
//! flies on estimates, whose dynamics are not in this analysis).

use crate::design::{DesignError, Designed};
use hoverlab_design::analysis::{
    ClosedLoop, Feedback, LoopMargins, LoopSystem, MotorEstimator, PlantAsFlown, loop_margins,
};
use hoverlab_design::paper::{ControllerConfig, DesignPlant};
use hoverlab_flight::control::state8;
use hoverlab_model::Vehicle;
use nalgebra::DMatrix;
use serde::Serialize;

/// The rates every analysis reports besides the configured one (Hz).
pub const ANALYSIS_RATES_HZ: [f64; 4] = [1000.0, 250.0, 100.0, 50.0];

/// The sampled loop at one rate.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct AtRate {
    /// control rate (Hz)
    pub rate_hz: f64,
    /// closed-loop facts (z-plane eigenvalues, spectral radius)
    pub closed_loop: ClosedLoop,
}

/// One controller on the plant as flown.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ControllerAnalysis {
    /// the plant the gain was designed on
    pub design_plant: DesignPlant,
    /// the continuous loop (12-state LQR only)
    pub continuous: Option<ClosedLoop>,
    /// the sampled loop at each rate (configured rate first)
    pub sampled: Vec<AtRate>,
    /// margins: of the continuous loop (12-state) or the sampled loop at the configured rate (8-state)
    pub margins: LoopMargins,
    /// sample time of the margins' loop (s), `None` for continuous
    pub margins_ts_s: Option<f64>,
    #[serde(skip)]
    /// the loop the margins are computed on (for plots)
    pub margin_loop: LoopSystem,
}

/// Both controllers on the plant as flown.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PlantAnalysis {
    /// input latency (s)
    pub latency_s: f64,
    /// configured control rate (Hz)
    pub control_hz: f64,
    /// motor time constant τ (s)
    pub motor_tau_s: f64,
    /// the 12-state LQR
    pub lqr12: ControllerAnalysis,
    /// the 8-state DLQR
    pub dlqr8: ControllerAnalysis,
}

fn rates(control_hz: f64) -> Vec<f64> {
    let mut r = vec![control_hz];
    for x in ANALYSIS_RATES_HZ {
        if (x - control_hz).abs() > 1e-9 * x {
            r.push(x);
        }
    }
    r
}

fn err(e: hoverlab_design::DesignError) -> DesignError {
    DesignError(e.to_string())
}

/// The plant as flown for the 12-state loop (16 states) and for the 8-state loop
/// (12 states: eq. 24's with the rotor speeds).
pub fn plants_as_flown(vehicle: &Vehicle, latency_s: f64) -> (PlantAsFlown, PlantAsFlown) {
    let m16 = hoverlab_model::linearize_with_motor_lag(vehicle);
    let (a12l, b12l) = hoverlab_model::reduce_lagged_to_12(&m16);
    (
        PlantAsFlown {
            a: m16.a,
            b: m16.b,
            latency_s,
        },
        PlantAsFlown {
            a: a12l,
            b: b12l,
            latency_s,
        },
    )
}

/// The feedback of a designed law as the analysis takes it: K on the selected plant
/// states, and the rotor-speed estimator for a lag-aware law.
pub fn feedback_of<const N: usize>(
    k: &nalgebra::SMatrix<f64, 4, N>,
    n_states: usize,
    motor: Option<MotorEstimator>,
) -> Feedback {
    Feedback {
        k: DMatrix::from_fn(4, N, |i, j| k[(i, j)]),
        select: (0..n_states).collect(),
        motor,
    }
}

/// Analyse both controllers (weights and plant of `config`) on the vehicle as flown,
/// with an input latency (s) and a configured control rate (Hz).
///
/// # Errors
/// A design that fails, a bad latency or rate.
pub fn analyze(
    vehicle: &Vehicle,
    config: &ControllerConfig,
    latency_s: f64,
    control_hz: f64,
) -> Result<PlantAnalysis, DesignError> {
    if !(control_hz.is_finite() && control_hz > 0.0) {
        return Err(DesignError(format!("control rate {control_hz} Hz must be > 0")));
    }
    let (p16, p12) = plants_as_flown(vehicle, latency_s);
    let motor = MotorEstimator {
        tau_s: vehicle.motors.tau_s,
        gain_rad_s_per_us: vehicle.motors.gain_rad_s_per_us,
    };
    let fb12 = |d: &Designed| match &d.lag {
        None => feedback_of(d.law12.gain(), 12, None),
        Some(l) => feedback_of(l.law16.gain(), 12, Some(motor)),
    };
    let fb8 = |d: &Designed| match &d.lag {
        None => feedback_of(d.law8.gain(), state8::LEN, None),
        Some(l) => feedback_of(l.law8.gain(), state8::LEN, Some(motor)),
    };
    let d0 = Designed::with_config(vehicle, config, control_hz)?;
    // 12-state LQR: one continuous gain, sampled at every rate
    let f12 = fb12(&d0);
    let cont = p16.continuous_loop(&f12).map_err(err)?;
    let mut sampled12 = Vec::new();
    for hz in rates(control_hz) {
        let l = p16.sampled_loop(&f12, 1.0 / hz).map_err(err)?;
        sampled12.push(AtRate {
            rate_hz: hz,
            closed_loop: l.closed_loop().map_err(err)?,
        });
    }
    let lqr12 = ControllerAnalysis {
        design_plant: config.plant,
        continuous: Some(cont.closed_loop().map_err(err)?),
        sampled: sampled12,
        margins: loop_margins(&cont).map_err(err)?,
        margins_ts_s: None,
        margin_loop: cont,
    };
    // 8-state DLQR: designed at each rate
    let mut sampled8 = Vec::new();
    let mut margin_loop = None;
    for hz in rates(control_hz) {
        let d = if hz == control_hz {
            d0.clone()
        } else {
            Designed::with_config(vehicle, config, hz)?
        };
        let l = p12.sampled_loop(&fb8(&d), 1.0 / hz).map_err(err)?;
        sampled8.push(AtRate {
            rate_hz: hz,
            closed_loop: l.closed_loop().map_err(err)?,
        });
        if margin_loop.is_none() {
            margin_loop = Some(l);
        }
    }
    let margin_loop = margin_loop.expect("the configured rate is analysed first");
    let dlqr8 = ControllerAnalysis {
        design_plant: config.plant,
        continuous: None,
        sampled: sampled8,
        margins: loop_margins(&margin_loop).map_err(err)?,
        margins_ts_s: Some(1.0 / control_hz),
        margin_loop,
    };
    Ok(PlantAnalysis {
        latency_s,
        control_hz,
        motor_tau_s: vehicle.motors.tau_s,
        lqr12,
        dlqr8,
    })
}
