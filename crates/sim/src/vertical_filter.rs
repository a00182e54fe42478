//! The vertical-channel Kalman filter the paper's conclusion proposes: the
//! accelerometer drives a constant-velocity model, the barometer and — below its
//! saturation — the range finder correct it (issue 13 item 6).
//!
//! State `x = [Z, Ż, b]` (NED down position and speed, m and m/s; barometer bias, m).
//! Input: the vertical acceleration `a_z = (R(q̂) f)_z + g` from the specific force
//! `f` and the attitude estimate `q̂`. Over one sensor period T (the discrete white
//! noise acceleration model, Y. Bar-Shalom, X. R. Li, T. Kirubarajan, "Estimation
//! with Applications to Tracking and Navigation", 2001, section 6.3.2):
//!
//! ```text
//! x⁺ = F x + G a_z,   F = [[1, T, 0], [0, 1, 0], [0, 0, 1]],   G = [T²/2, T, 0]
//! Q  = G Gᵀ σ_a² + diag(0, 0, σ_b² T)
//! barometer:     y = −Z + b + v,  R = σ_baro²
//! range finder:  y = −Z + v,      R = σ_rf²   (only when not saturated and below `range_valid_below_m`)
//! ```
//!
//! `σ_a` covers the accelerometer noise and what the model leaves out (with the
//! paper's quasi-static accelerometer, eq. 8 as it simulates it, `a_z` carries no
//! motion at all and `σ_a` is the whole vertical acceleration). Updates are in the
//! Joseph form. With the range finder alone, the `[Z, Ż]` block is the classic α-β
//! tracker whose steady-state gains Kalata's closed form gives (tests).

use nalgebra::{Matrix3, RowVector3, Vector3};
use serde::{Deserialize, Serialize};

/// Scenario `[barometer.filter]`: the filter's noise figures (defaults assumed, module docs).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct VerticalFilterParams {
    /// process acceleration std σ_a (m/s²). Default 2 (assumed): it must cover the
    /// vertical accelerations the accelerometer does not show; with the paper's
    /// quasi-static accelerometer, Table VII's hover with 0.5 lags so much that dlqr8,
    /// fed its speed, crashes (0.5 is enough with the physical accelerometer)
    pub accel_std_m_s2: f64,
    /// barometer height noise std (m); default: the barometer's 1.2 Pa with its 1 Pa step, in metres
    pub baro_std_m: f64,
    /// barometer bias random walk σ_b (m/√s)
    pub baro_bias_rw_m_sqrt_s: f64,
    /// range-finder height noise std (m)
    pub range_std_m: f64,
    /// the range finder is used below this height (m): the real sensor saturates at ≈ 1.5 m
    pub range_valid_below_m: f64,
}

impl Default for VerticalFilterParams {
    fn default() -> Self {
        let m_per_pa = crate::barometer::metres_per_pa(crate::barometer::ISA_P0_PA);
        VerticalFilterParams {
            accel_std_m_s2: 2.0,
            baro_std_m: (1.2f64.powi(2) + 1.0 / 12.0).sqrt() * m_per_pa,
            baro_bias_rw_m_sqrt_s: 0.1 * m_per_pa,
            range_std_m: 0.01,
            range_valid_below_m: 1.4,
        }
    }
}

/// The filter (module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct VerticalFilter {
    /// its noise figures
    pub params: VerticalFilterParams,
    x: Vector3<f64>,
    p: Matrix3<f64>,
}

impl VerticalFilter {
    /// Start at height `height_m` (Z = −height), at rest, the barometer bias zero
    /// (the barometer is zeroed at that height), with std `height_std_m`, `speed_std_m_s`.
    pub fn new(params: VerticalFilterParams, height_m: f64, height_std_m: f64, speed_std_m_s: f64) -> Self {
        VerticalFilter {
            params,
            x: Vector3::new(-height_m, 0.0, 0.0),
            p: Matrix3::from_diagonal(&Vector3::new(height_std_m.powi(2), speed_std_m_s.powi(2), 0.0)),
        }
    }

    /// NED down position Z (m).
    pub fn z_m(&self) -> f64 {
        self.x[0]
    }
    /// NED down speed Ż (m/s).
    pub fn z_dot_m_s(&self) -> f64 {
        self.x[1]
    }
    /// Barometer bias (m).
    pub fn baro_bias_m(&self) -> f64 {
        self.x[2]
    }
    /// The covariance of `[Z, Ż, b]`.
    pub fn covariance(&self) -> &Matrix3<f64> {
        &self.p
    }

    /// Propagate over `dt_s` with the vertical acceleration `a_z_m_s2` (NED, down positive).
    pub fn predict(&mut self, a_z_m_s2: f64, dt_s: f64) {
        let f = Matrix3::new(1.0, dt_s, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0);
        let g = Vector3::new(0.5 * dt_s * dt_s, dt_s, 0.0);
        let a = if a_z_m_s2.is_finite() { a_z_m_s2 } else { 0.0 };
        self.x = f * self.x + g * a;
        let mut q = g * g.transpose() * self.params.accel_std_m_s2.powi(2);
        q[(2, 2)] += self.params.baro_bias_rw_m_sqrt_s.powi(2) * dt_s;
        self.p = f * self.p * f.transpose() + q;
    }

    /// A barometer height reading (m); a non-finite one is skipped.
    pub fn update_barometer(&mut self, height_m: f64) {
        self.update(
            RowVector3::new(-1.0, 0.0, 1.0),
            height_m,
            self.params.baro_std_m.powi(2),
        );
    }

    /// A range-finder height reading (m), used when it is not `saturated`, finite and
    /// below `range_valid_below_m`. Returns whether it was used.
    pub fn update_range_finder(&mut self, height_m: f64, saturated: bool) -> bool {
        if saturated || !height_m.is_finite() || height_m >= self.params.range_valid_below_m {
            return false;
        }
        self.update(
            RowVector3::new(-1.0, 0.0, 0.0),
            height_m,
            self.params.range_std_m.powi(2),
        );
        true
    }

    /// Scalar update in the Joseph form, `P⁺ = (I − K H) P (I − K H)ᵀ + K R Kᵀ`.
    fn update(&mut self, h: RowVector3<f64>, y: f64, r: f64) {
        if !y.is_finite() {
            return;
        }
        let s = (h * self.p * h.transpose())[0] + r;
        let k = self.p * h.transpose() / s;
        self.x += k * (y - (h * self.x)[0]);
        let ikh = Matrix3::identity() - k * h;
        self.p = ikh * self.p * ikh.transpose() + k * r * k.transpose();
        self.p = 0.5 * (self.p + self.p.transpose());
    }
}
