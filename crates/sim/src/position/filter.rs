//! The horizontal position filter: per axis (north, east) a Kalman filter on
//! `[p, ṗ]` driven by the accelerometer's horizontal acceleration
//! `a = (R(q̂) f)_{N,E}` (the discrete white-noise acceleration model of
//! Bar-Shalom, Li, Kirubarajan 2001, section 6.3.2, as `crate::vertical_filter`),
//! corrected by the position sensor.
//!
//! A reading `delay` ticks old is fused against the filter's own position of that
//! time, kept in a short history: the innovation `y − p̂_{k−d}` corrects today's
//! state with today's gain (the simple form of T. D. Larsen, N. A. Andersen,
//! O. Ravn, N. K. Poulsen, "Incorporation of time delayed measurements in a
//! discrete-time Kalman filter", IEEE CDC 1998, neglecting the cross-covariance
//! term; exact when the delay is zero).

use nalgebra::{Matrix2, RowVector2, Vector2};
use serde::{Deserialize, Serialize};
use std::collections::VecDeque;

/// Scenario `[position.filter]`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PositionFilterParams {
    /// process acceleration std σ_a (m/s²): the accelerometer noise and what it does not show
    pub accel_std_m_s2: f64,
    /// position-sensor noise std the filter assumes (m); default: the sensor's
    pub position_std_m: Option<f64>,
}

impl Default for PositionFilterParams {
    fn default() -> Self {
        PositionFilterParams {
            accel_std_m_s2: 3.0,
            position_std_m: None,
        }
    }
}

/// One axis.
#[derive(Clone, Debug, PartialEq)]
struct Axis {
    x: Vector2<f64>,
    p: Matrix2<f64>,
}

/// The two-axis filter with its position history.
#[derive(Clone, Debug, PartialEq)]
pub struct PositionFilter {
    accel_std: f64,
    position_var: f64,
    axes: [Axis; 2],
    history: VecDeque<[f64; 2]>,
}

/// Longest delay kept in the history (sensor ticks).
pub const MAX_DELAY_TICKS: usize = 1000;

impl PositionFilter {
    /// Start at north, east `ne_m`, at rest, with std `std_m` and `speed_std_m_s`;
    /// `position_std_m` is the sensor noise the filter assumes.
    pub fn new(
        params: &PositionFilterParams,
        position_std_m: f64,
        ne_m: [f64; 2],
        std_m: f64,
        speed_std_m_s: f64,
    ) -> Self {
        let axis = |p0: f64| Axis {
            x: Vector2::new(p0, 0.0),
            p: Matrix2::from_diagonal(&Vector2::new(std_m * std_m, speed_std_m_s * speed_std_m_s)),
        };
        let sd = params.position_std_m.unwrap_or(position_std_m);
        PositionFilter {
            accel_std: params.accel_std_m_s2,
            position_var: sd * sd,
            axes: [axis(ne_m[0]), axis(ne_m[1])],
            history: VecDeque::new(),
        }
    }

    /// North, east position (m).
    pub fn position_m(&self) -> [f64; 2] {
        [self.axes[0].x[0], self.axes[1].x[0]]
    }

    /// North, east speed (m/s).
    pub fn velocity_m_s(&self) -> [f64; 2] {
        [self.axes[0].x[1], self.axes[1].x[1]]
    }

    /// The covariance of `[p, ṗ]` of axis `k` (0 north, 1 east).
    pub fn covariance(&self, k: usize) -> Matrix2<f64> {
        self.axes[k].p
    }

    /// Propagate over `dt_s` with the north, east accelerations (m/s²; non-finite ones as 0).
    pub fn predict(&mut self, a_ne_m_s2: [f64; 2], dt_s: f64) {
        let f = Matrix2::new(1.0, dt_s, 0.0, 1.0);
        let g = Vector2::new(0.5 * dt_s * dt_s, dt_s);
        let q = g * g.transpose() * self.accel_std.powi(2);
        for (ax, a) in self.axes.iter_mut().zip(a_ne_m_s2) {
            let a = if a.is_finite() { a } else { 0.0 };
            ax.x = f * ax.x + g * a;
            ax.p = f * ax.p * f.transpose() + q;
        }
        self.history.push_front(self.position_m());
        self.history.truncate(MAX_DELAY_TICKS + 1);
    }

    /// Fuse a reading of north, east `ne_m` taken `delay_ticks` predictions ago
    /// (0: now); a non-finite one or one older than the history is skipped.
    pub fn update(&mut self, ne_m: [f64; 2], delay_ticks: usize) {
        let Some(then) = self
            .history
            .get(delay_ticks)
            .copied()
            .or_else(|| (delay_ticks == 0).then(|| self.position_m()))
        else {
            return;
        };
        let before = self.position_m();
        let h = RowVector2::new(1.0, 0.0);
        for (k, ax) in self.axes.iter_mut().enumerate() {
            if !ne_m[k].is_finite() {
                continue;
            }
            let s = (h * ax.p * h.transpose())[0] + self.position_var;
            let gain = ax.p * h.transpose() / s;
            let innovation = ne_m[k] - then[k];
            ax.x += gain * innovation;
            let ikh = Matrix2::identity() - gain * h;
            ax.p = ikh * ax.p * ikh.transpose() + gain * self.position_var * gain.transpose();
            ax.p = 0.5 * (ax.p + ax.p.transpose());
        }
        // the history moves with the correction, so that the next delayed reading is
        // not compared with positions from before it (the same innovation twice)
        let now = self.position_m();
        for past in self.history.iter_mut() {
            past[0] += now[0] - before[0];
            past[1] += now[1] - before[1];
        }
    }
}
