//! The paper's two controllers and the controller file that tunes them.
//!
//! * **12-state continuous LQR** (paper section III-A): states
//!   `[U, V, W, P, Q, R, X, Y, Z, φ, θ, ψ]`, inputs the four PWM signals (µs,
//!   deviation from PWM₀), weights of eq. (14).
//! * **8-state discrete LQR** (paper section IV-B): states
//!   `[W, P, Q, R, Z, φ, θ, ψ]` (eq. 24), discretized by zero-order hold at
//!   the control rate (default Ts = 0.02 s, 50 Hz, as the PWM frame), weights of eq. (25).
//!
//! The `*_default` functions design both on the matrices the paper prints
//! (eq. 13, 24): they are what the fixtures check and what `hoverlab bench`
//! times. For a vehicle file, linearize it (`hoverlab_model::linearize`) and
//! call [`design_lqr12`] / [`design_dlqr8`] with the weights of a
//! [`ControllerConfig`].
//!
//! # Controller file (TOML)
//! ```toml
//! [lqr12]
//! q_diag = [5, 5, 2, 100, 100, 50, 4, 4, 10, 150, 150, 60]   # or q = [[...], ...] (12x12)
//! r_diag = [0.01, 0.01, 0.01, 0.01]                          # or r = [[...], ...] (4x4)
//! [dlqr8]
//! q_diag = [60, 5, 5, 20, 100, 10, 10, 30]                   # or q = [[...]] (8x8)
//! r_diag = [0.01, 0.01, 0.01, 0.01]                          # or r = [[...]]
//! ts_s = 0.02
//! ```
//! Every section and key is optional; a missing one takes the paper's value.
//!
//! A top-level `plant = "lag"` (default `"rigid"`, the paper's) designs both
//! regulators on the plant with the motor lag of eq. (12) ([`design_lqr12_lag`],
//! [`design_dlqr8_lag`]): the state grows by the four rotor-speed deviations,
//! weighted by `motor_q` (default [`MOTOR_Q_DEFAULT`]) in Q, and the controller
//! estimates them from the commands it sent ([`MotorLagModel`]).

use crate::discretize::{check_sample_time, zoh};
use crate::error::{DesignError, Result};
use crate::lqr::{LqrSolution, dlqr, lqr};
use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

/// State names of the 12-state model, in order.
pub const STATES12: [&str; 12] = ["U", "V", "W", "P", "Q", "R", "X", "Y", "Z", "phi", "theta", "psi"];
/// State names of the 8-state model, in order.
pub const STATES8: [&str; 8] = ["W", "P", "Q", "R", "Z", "phi", "theta", "psi"];
/// Indices of the 8 states in the 12-state vector.
pub const STATES8_IN_12: [usize; 8] = [2, 3, 4, 5, 8, 9, 10, 11];

/// Paper eq. (14): diagonal of Q for the 12-state LQR.
pub const Q12_DIAG: [f64; 12] = [5.0, 5.0, 2.0, 100.0, 100.0, 50.0, 4.0, 4.0, 10.0, 150.0, 150.0, 60.0];
/// Paper eq. (14): diagonal of R for the 12-state LQR (per µs²).
pub const R12_DIAG: [f64; 4] = [0.01, 0.01, 0.01, 0.01];
/// Paper eq. (25): diagonal of Q for the 8-state DLQR.
pub const Q8_DIAG: [f64; 8] = [60.0, 5.0, 5.0, 20.0, 100.0, 10.0, 10.0, 30.0];
/// Paper eq. (25): diagonal of R for the 8-state DLQR.
pub const R8_DIAG: [f64; 4] = [0.01, 0.01, 0.01, 0.01];
/// Default control period (s): the 50 Hz PWM frame (the paper does not give it).
pub const TS_DEFAULT_S: f64 = 0.02;
/// Gravity of the paper (m/s²).
pub const G0: f64 = 9.81;

/// Paper eq. (13b) / (24b): the input matrix rows of W, P, Q, R (per µs).
#[rustfmt::skip]
const B_ROWS_WPQR: [[f64; 4]; 4] = [
    [-0.0307, -0.0310, -0.0421, -0.0307], // W'
    [ 0.0,     1.0851,  0.0,    -1.0743], // P'
    [ 1.0742,  0.0,    -1.4713,  0.0   ], // Q'
    [ 0.0483, -0.0488,  0.0661, -0.0483], // R'
];

/// Paper eq. (13a): the 12-state A at hover, with gravity `g0` (m/s²).
pub fn a12(g0: f64) -> DMatrix<f64> {
    let mut a = DMatrix::zeros(12, 12);
    a[(0, 10)] = -g0; // U' = −g0 θ
    a[(1, 9)] = g0; // V' = g0 φ
    for i in 0..6 {
        a[(6 + i, i)] = 1.0; // X' = U, …, ψ' = R
    }
    a
}

/// Paper eq. (13b): the 12-state B (per µs).
pub fn b12() -> DMatrix<f64> {
    let mut b = DMatrix::zeros(12, 4);
    for (i, row) in B_ROWS_WPQR.iter().enumerate() {
        for (j, v) in row.iter().enumerate() {
            b[(2 + i, j)] = *v;
        }
    }
    b
}

/// Paper eq. (24a): the 8-state A.
pub fn a8() -> DMatrix<f64> {
    let mut a = DMatrix::zeros(8, 8);
    for i in 0..4 {
        a[(4 + i, i)] = 1.0; // Z' = W, φ' = P, θ' = Q, ψ' = R
    }
    a
}

/// Paper eq. (24b): the 8-state B.
pub fn b8() -> DMatrix<f64> {
    let mut b = DMatrix::zeros(8, 4);
    for (i, row) in B_ROWS_WPQR.iter().enumerate() {
        for (j, v) in row.iter().enumerate() {
            b[(i, j)] = *v;
        }
    }
    b
}

/// The plant a design is made on (controller file `plant`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum DesignPlant {
    /// the paper's rigid-body model, eq. (13): the rotor speeds follow the PWM at once
    #[default]
    Rigid,
    /// the rigid body with the first-order motor lag of eq. (12) (16 / 12 states)
    Lag,
}

/// Default weight on each rotor-speed deviation (per (rad/s)²) of a lag-aware design.
/// Small next to the attitude weights: it only keeps the motor states observable in
/// the cost, it does not shape the response.
pub const MOTOR_Q_DEFAULT: f64 = 1e-4;

/// Weights of a regulator.
#[derive(Clone, Debug, PartialEq)]
pub struct Weights {
    /// State weight Q (n x n, symmetric PSD).
    pub q: DMatrix<f64>,
    /// Input weight R (m x m, symmetric PD).
    pub r: DMatrix<f64>,
}

/// Weights and sample time of the discrete regulator.
#[derive(Clone, Debug, PartialEq)]
pub struct DiscreteWeights {
    /// State weight Q and input weight R.
    pub weights: Weights,
    /// Control period Ts (s), > 0.
    pub ts_s: f64,
}

/// The resolved controller settings (from a file, or the paper's).
#[derive(Clone, Debug, PartialEq)]
pub struct ControllerConfig {
    /// 12-state LQR weights.
    pub lqr12: Weights,
    /// 8-state DLQR weights and sample time.
    pub dlqr8: DiscreteWeights,
    /// the plant both are designed on
    pub plant: DesignPlant,
    /// weight on each rotor-speed deviation when `plant` is [`DesignPlant::Lag`]
    pub motor_q: f64,
}

impl Default for ControllerConfig {
    /// The paper's: eq. (14), eq. (25), Ts = 0.02 s.
    fn default() -> Self {
        Self {
            lqr12: Weights {
                q: DMatrix::from_diagonal(&DVector::from_row_slice(&Q12_DIAG)),
                r: DMatrix::from_diagonal(&DVector::from_row_slice(&R12_DIAG)),
            },
            dlqr8: DiscreteWeights {
                weights: Weights {
                    q: DMatrix::from_diagonal(&DVector::from_row_slice(&Q8_DIAG)),
                    r: DMatrix::from_diagonal(&DVector::from_row_slice(&R8_DIAG)),
                },
                ts_s: TS_DEFAULT_S,
            },
            plant: DesignPlant::Rigid,
            motor_q: MOTOR_Q_DEFAULT,
        }
    }
}

/// One `[lqr12]` or `[dlqr8]` section of the controller file, as written.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WeightsSection {
    /// Diagonal of Q.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub q_diag: Option<Vec<f64>>,
    /// Full Q, row-major.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub q: Option<Vec<Vec<f64>>>,
    /// Diagonal of R.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub r_diag: Option<Vec<f64>>,
    /// Full R, row-major.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub r: Option<Vec<Vec<f64>>>,
    /// Control period (s); `[dlqr8]` only.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ts_s: Option<f64>,
}

/// The controller file, as written.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerFile {
    /// `plant = "rigid"` (default, the paper's) or `"lag"` (design with the motor lag)
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub plant: Option<DesignPlant>,
    /// weight on each rotor-speed deviation for `plant = "lag"` (per (rad/s)²)
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub motor_q: Option<f64>,
    /// `[lqr12]`
    #[serde(default)]
    pub lqr12: WeightsSection,
    /// `[dlqr8]`
    #[serde(default)]
    pub dlqr8: WeightsSection,
}

impl ControllerFile {
    /// The paper's settings, written out in full.
    pub fn paper() -> Self {
        Self {
            plant: Some(DesignPlant::Rigid),
            motor_q: None,
            lqr12: WeightsSection {
                q_diag: Some(Q12_DIAG.to_vec()),
                r_diag: Some(R12_DIAG.to_vec()),
                ..Default::default()
            },
            dlqr8: WeightsSection {
                q_diag: Some(Q8_DIAG.to_vec()),
                r_diag: Some(R8_DIAG.to_vec()),
                ts_s: Some(TS_DEFAULT_S),
                ..Default::default()
            },
        }
    }

    /// As TOML that [`ControllerConfig::from_toml`] reads back.
    pub fn to_toml(&self) -> String {
        toml::to_string(self).unwrap_or_default()
    }
}

/// One weight matrix from `<name>_diag` or `<name>`, or the default.
fn weight(
    section: &'static str,
    key: &'static str,
    diag: &Option<Vec<f64>>,
    full: &Option<Vec<Vec<f64>>>,
    default: &DMatrix<f64>,
) -> Result<DMatrix<f64>> {
    let n = default.nrows();
    match (diag, full) {
        (Some(_), Some(_)) => Err(DesignError::Config(format!(
            "[{section}] gives both {key}_diag and {key}: give one"
        ))),
        (None, None) => Ok(default.clone()),
        (Some(d), None) => {
            if d.len() != n {
                return Err(DesignError::Config(format!(
                    "[{section}] {key}_diag has {} entries, expected {n}",
                    d.len()
                )));
            }
            Ok(DMatrix::from_diagonal(&DVector::from_row_slice(d)))
        }
        (None, Some(rows)) => {
            if rows.len() != n || rows.iter().any(|r| r.len() != n) {
                let shape: Vec<usize> = rows.iter().map(Vec::len).collect();
                return Err(DesignError::Config(format!(
                    "[{section}] {key} must be {n}x{n}; it has {} rows of lengths {shape:?}",
                    rows.len()
                )));
            }
            Ok(DMatrix::from_fn(n, n, |i, j| rows[i][j]))
        }
    }
}

impl ControllerConfig {
    /// Resolve a controller file: missing entries take the paper's values.
    ///
    /// # Errors
    /// [`DesignError::Config`] for wrong lengths, both `q` and `q_diag`,
    /// `ts_s` in `[lqr12]`, or an invalid `ts_s`.
    pub fn from_file(file: &ControllerFile) -> Result<Self> {
        let d = Self::default();
        if file.lqr12.ts_s.is_some() {
            return Err(DesignError::Config(
                "[lqr12] is continuous and takes no ts_s (it belongs to [dlqr8])".into(),
            ));
        }
        let lqr12 = Weights {
            q: weight("lqr12", "q", &file.lqr12.q_diag, &file.lqr12.q, &d.lqr12.q)?,
            r: weight("lqr12", "r", &file.lqr12.r_diag, &file.lqr12.r, &d.lqr12.r)?,
        };
        let ts_s = file.dlqr8.ts_s.unwrap_or(d.dlqr8.ts_s);
        check_sample_time(ts_s)?;
        let dlqr8 = DiscreteWeights {
            weights: Weights {
                q: weight("dlqr8", "q", &file.dlqr8.q_diag, &file.dlqr8.q, &d.dlqr8.weights.q)?,
                r: weight("dlqr8", "r", &file.dlqr8.r_diag, &file.dlqr8.r, &d.dlqr8.weights.r)?,
            },
            ts_s,
        };
        let motor_q = file.motor_q.unwrap_or(MOTOR_Q_DEFAULT);
        if !(motor_q.is_finite() && motor_q >= 0.0) {
            return Err(DesignError::Config(format!(
                "motor_q = {motor_q}: must be a finite weight ≥ 0"
            )));
        }
        Ok(Self {
            lqr12,
            dlqr8,
            plant: file.plant.unwrap_or_default(),
            motor_q,
        })
    }

    /// Parse and resolve a controller file's TOML text.
    ///
    /// # Errors
    /// [`DesignError::Config`] with the TOML parser's message (unknown keys are errors), or as [`Self::from_file`].
    pub fn from_toml(text: &str) -> Result<Self> {
        let file: ControllerFile = toml::from_str(text).map_err(|e| DesignError::Config(e.to_string()))?;
        Self::from_file(&file)
    }
}

/// The 12-state continuous LQR on `(a, b)` (12x12, 12x4) with `weights`.
///
/// # Errors
/// Every error of [`lqr`].
pub fn design_lqr12(a: &DMatrix<f64>, b: &DMatrix<f64>, weights: &Weights) -> Result<LqrSolution> {
    crate::checks::expect_shape("A (12-state)", a, 12, 12)?;
    crate::checks::expect_shape("B (12-state)", b, 12, 4)?;
    lqr(a, b, &weights.q, &weights.r)
}

/// A discrete design: the discretized model and the regulator on it.
#[derive(Clone, Debug, PartialEq)]
pub struct DiscreteDesign {
    /// Sample time (s).
    pub ts_s: f64,
    /// Zero-order-hold state matrix.
    pub ad: DMatrix<f64>,
    /// Zero-order-hold input matrix.
    pub bd: DMatrix<f64>,
    /// The regulator on `(ad, bd)`.
    pub lqr: LqrSolution,
}

/// Discretize `(a, b)` (any size) by zero-order hold at `ts_s` and design the DLQR on it.
///
/// # Errors
/// Every error of [`zoh`] and [`dlqr`].
pub fn design_discrete(a: &DMatrix<f64>, b: &DMatrix<f64>, weights: &DiscreteWeights) -> Result<DiscreteDesign> {
    let (ad, bd) = zoh(a, b, weights.ts_s)?;
    let lqr = dlqr(&ad, &bd, &weights.weights.q, &weights.weights.r)?;
    Ok(DiscreteDesign {
        ts_s: weights.ts_s,
        ad,
        bd,
        lqr,
    })
}

/// The 8-state discrete LQR on the continuous `(a8, b8)` (8x8, 8x4) with `weights`.
///
/// # Errors
/// Every error of [`zoh`] and [`dlqr`].
pub fn design_dlqr8(a8: &DMatrix<f64>, b8: &DMatrix<f64>, weights: &DiscreteWeights) -> Result<DiscreteDesign> {
    crate::checks::expect_shape("A (8-state)", a8, 8, 8)?;
    crate::checks::expect_shape("B (8-state)", b8, 8, 4)?;
    design_discrete(a8, b8, weights)
}

/// The paper's 12-state LQR: eq. (13) model, eq. (14) weights.
///
/// # Errors
/// None for the paper's data; the `Result` is that of [`lqr`].
pub fn lqr12_default() -> Result<LqrSolution> {
    design_lqr12(&a12(G0), &b12(), &ControllerConfig::default().lqr12)
}

/// The paper's 8-state DLQR: eq. (24) model, eq. (25) weights, Ts = 0.02 s.
///
/// # Errors
/// None for the paper's data; the `Result` is that of [`design_dlqr8`].
pub fn dlqr8_default() -> Result<DiscreteDesign> {
    design_dlqr8(&a8(), &b8(), &ControllerConfig::default().dlqr8)
}

/// The first-order motor lag of eq. (12) as the controller knows it, linearized
/// at hover: `δω̇_i = (k_i δPWM_i − δω_i) / τ`. Discretized exactly over one control
/// period Ts (the command is held): `δω_{k+1} = a δω_k + (1 − a) k_i δPWM_k`,
/// `a = exp(−Ts / τ)`. A lag-aware controller runs it on the commands it sent to
/// estimate the rotor speeds it cannot measure.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MotorLagModel {
    /// `exp(−Ts / τ)`
    pub a: f64,
    /// static gains k_i ((rad/s)/µs)
    pub gain_rad_s_per_us: [f64; 4],
}

impl MotorLagModel {
    /// The model for time constant `tau_s`, static gains and control period `ts_s`.
    ///
    /// # Errors
    /// [`DesignError::InvalidSampleTime`] for a bad `ts_s`, [`DesignError::Config`] for a bad `tau_s`.
    pub fn new(tau_s: f64, gain_rad_s_per_us: [f64; 4], ts_s: f64) -> Result<Self> {
        check_sample_time(ts_s)?;
        if !(tau_s.is_finite() && tau_s > 0.0) {
            return Err(DesignError::Config(format!(
                "motor time constant τ = {tau_s} s must be > 0"
            )));
        }
        Ok(Self {
            a: (-ts_s / tau_s).exp(),
            gain_rad_s_per_us,
        })
    }

    /// One control period: the estimate after holding `delta_pwm_us` (deviation from PWM₀).
    pub fn step(&self, delta_omega: &mut [f64; 4], delta_pwm_us: &[f64; 4]) {
        for i in 0..4 {
            delta_omega[i] = self.a * delta_omega[i] + (1.0 - self.a) * self.gain_rad_s_per_us[i] * delta_pwm_us[i];
        }
    }
}

/// Q of a lag-aware design: `diag(Q, motor_q I₄)`.
fn with_motor_weights(w: &Weights, motor_q: f64) -> Weights {
    let n = w.q.nrows();
    let mut q = DMatrix::zeros(n + 4, n + 4);
    q.view_mut((0, 0), (n, n)).copy_from(&w.q);
    for i in 0..4 {
        q[(n + i, n + i)] = motor_q;
    }
    Weights { q, r: w.r.clone() }
}

/// The 12-state LQR designed on the 16-state lagged plant (eq. 13 with eq. 12's
/// lag: states `[x12, δω1..δω4]`): gain 4 × 16, `u = −K [x12; δω̂]`.
///
/// # Errors
/// Every error of [`lqr`].
pub fn design_lqr12_lag(
    a16: &DMatrix<f64>,
    b16: &DMatrix<f64>,
    weights: &Weights,
    motor_q: f64,
) -> Result<LqrSolution> {
    crate::checks::expect_shape("A (16-state, lagged)", a16, 16, 16)?;
    crate::checks::expect_shape("B (16-state, lagged)", b16, 16, 4)?;
    let w = with_motor_weights(weights, motor_q);
    lqr(a16, b16, &w.q, &w.r)
}

/// The 8-state DLQR designed on the 12-state lagged reduction (`[x8, δω1..δω4]`,
/// the rows and columns of eq. 24's states and the rotor speeds of the 16-state
/// model), discretized by zero-order hold at Ts: gain 4 × 12.
///
/// # Errors
/// Every error of [`zoh`] and [`dlqr`].
pub fn design_dlqr8_lag(
    a12l: &DMatrix<f64>,
    b12l: &DMatrix<f64>,
    weights: &DiscreteWeights,
    motor_q: f64,
) -> Result<DiscreteDesign> {
    crate::checks::expect_shape("A (8-state + motors)", a12l, 12, 12)?;
    crate::checks::expect_shape("B (8-state + motors)", b12l, 12, 4)?;
    let w = DiscreteWeights {
        weights: with_motor_weights(&weights.weights, motor_q),
        ts_s: weights.ts_s,
    };
    design_discrete(a12l, b12l, &w)
}
