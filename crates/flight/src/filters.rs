//! First-order filters: low-pass, high-pass, and the high-pass that gives the
//! vertical speed from the height (paper section IV-B).
//!
//! ```text
//! low-pass     H(s) = 1 / (τ s + 1)
//! high-pass    H(s) = τ s / (τ s + 1)          (= 1 − low-pass)
//! derivative   H(s) = s / (τ s + 1)            ("high-pass filter used to obtain the vertical
//!                                                velocity", cut-off 1/τ = 1/0.005 rad/s)
//! ```
//! All three are `H(s) = (b₁ s + b₀) / (τ s + 1)`, discretized at the sample
//! period `T = dt` of each update by one of two rules ([`Discretization`]):
//!
//! ```text
//! backward Euler, s ≈ (1 − z⁻¹)/T:
//!   y_k = [τ y_k−1 + b₁ (u_k − u_k−1) + b₀ T u_k] / (τ + T)
//! Tustin, s ≈ (2/T)(1 − z⁻¹)/(1 + z⁻¹):
//!   y_k = [(2τ − T) y_k−1 + 2 b₁ (u_k − u_k−1) + b₀ T (u_k + u_k−1)] / (2τ + T)
//! ```
//!
//! The default is **backward Euler**: its pole `τ/(τ + T)` stays in (0, 1) for
//! every T. Tustin matches the frequency response better when `T ≪ τ`, but its
//! pole `(2τ − T)/(2τ + T)` turns negative for `T > 2τ` — with the paper's
//! τ = 0.005 s that is any rate below 100 Hz, and at the 50 Hz control rate
//! it is −1/3, an output that alternates in sign from step to step.
//!
//! The first update initializes the state to the steady state of its input
//! (low-pass output = input, high-pass and derivative outputs = 0), so a filter
//! started at 1 m does not report a jump. An update with a non-finite input or
//! a `dt` that is not finite and > 0 is skipped (the output is held, the state
//! is unchanged) and counted in [`FirstOrderFilter::skipped`].
//!
//! # Example
//! ```
//! use hoverlab_flight::filters::FirstOrderFilter;
//! // Vertical speed from a height climbing at 0.5 m/s, sampled at 50 Hz.
//! let mut f = FirstOrderFilter::vertical_speed();
//! let mut v = 0.0;
//! for k in 0..50 {
//!     v = f.update(0.5 * 0.02 * k as f64, 0.02);
//! }
//! assert!((v - 0.5).abs() < 1e-9);
//! ```

use crate::types::{Float, c};

/// Time constant of the paper's vertical-speed filter (s): cut-off 1/0.005 rad/s.
pub const VERTICAL_SPEED_TAU_S: f64 = 0.005;

/// How a continuous first-order filter becomes a difference equation (module docs).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Discretization {
    /// `s ≈ (1 − z⁻¹)/T`: always a positive pole, never rings (default).
    #[default]
    BackwardEuler,
    /// `s ≈ (2/T)(1 − z⁻¹)/(1 + z⁻¹)` (bilinear): better phase for `T ≪ τ`, rings for `T > 2τ`.
    Tustin,
}

/// Which first-order filter.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum FilterKind {
    /// `1 / (τ s + 1)`: unit DC gain.
    LowPass,
    /// `τ s / (τ s + 1)`: unit gain at high frequency, zero at DC.
    HighPass,
    /// `s / (τ s + 1)`: the derivative below the cut-off 1/τ (vertical speed from height).
    Derivative,
}

/// The tuning of a first-order filter.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct FirstOrderParams<T> {
    /// Which filter.
    pub kind: FilterKind,
    /// Time constant τ (s) > 0; the cut-off is 1/τ rad/s.
    pub tau_s: T,
    /// Discretization rule.
    pub discretization: Discretization,
}

/// A first-order filter: parameters and state (module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FirstOrderFilter<T> {
    params: FirstOrderParams<T>,
    /// previous input u_k−1 and output y_k−1, once initialized
    last: Option<(T, T)>,
    skipped: u32,
}

impl<T: Float> FirstOrderFilter<T> {
    /// A filter with the given tuning. A `tau_s` that is not finite and ≥ 0 is
    /// replaced by 0: the filter then passes its input straight through (low-pass),
    /// gives 0 (high-pass) or the finite difference (derivative, backward Euler).
    pub fn new(mut params: FirstOrderParams<T>) -> Self {
        if !(params.tau_s.is_finite() && params.tau_s >= T::zero()) {
            params.tau_s = T::zero();
        }
        Self {
            params,
            last: None,
            skipped: 0,
        }
    }

    /// Low-pass `1/(τ s + 1)`, backward Euler.
    pub fn low_pass(tau_s: T) -> Self {
        Self::new(FirstOrderParams {
            kind: FilterKind::LowPass,
            tau_s,
            discretization: Discretization::BackwardEuler,
        })
    }

    /// High-pass `τ s/(τ s + 1)`, backward Euler.
    pub fn high_pass(tau_s: T) -> Self {
        Self::new(FirstOrderParams {
            kind: FilterKind::HighPass,
            tau_s,
            discretization: Discretization::BackwardEuler,
        })
    }

    /// Derivative `s/(τ s + 1)`, backward Euler.
    pub fn derivative(tau_s: T) -> Self {
        Self::new(FirstOrderParams {
            kind: FilterKind::Derivative,
            tau_s,
            discretization: Discretization::BackwardEuler,
        })
    }

    /// The paper's vertical-speed filter (section IV-B): derivative with τ = 0.005 s,
    /// backward Euler. Feed it Z (m, down) to get Ż ≈ W (m/s) near level, or the
    /// height to get the climb rate.
    pub fn vertical_speed() -> Self {
        Self::derivative(c(VERTICAL_SPEED_TAU_S))
    }

    /// The same filter with another discretization.
    pub fn with_discretization(mut self, d: Discretization) -> Self {
        self.params.discretization = d;
        self
    }

    /// The tuning.
    pub fn params(&self) -> &FirstOrderParams<T> {
        &self.params
    }

    /// The last output (0 before the first update).
    pub fn output(&self) -> T {
        self.last.map_or(T::zero(), |(_, y)| y)
    }

    /// Updates skipped for a bad input or `dt` since the last reset.
    pub fn skipped(&self) -> u32 {
        self.skipped
    }

    /// Forget the state: the next update initializes it again.
    pub fn reset(&mut self) {
        self.last = None;
        self.skipped = 0;
    }

    /// `(b₁, b₀)` of `H(s) = (b₁ s + b₀)/(τ s + 1)`.
    fn numerator(&self) -> (T, T) {
        match self.params.kind {
            FilterKind::LowPass => (T::zero(), T::one()),
            FilterKind::HighPass => (self.params.tau_s, T::zero()),
            FilterKind::Derivative => (T::one(), T::zero()),
        }
    }

    /// Take input `u` sampled `dt` (s) after the previous one; return the output.
    pub fn update(&mut self, u: T, dt: T) -> T {
        if !u.is_finite() || !dt.is_finite() || dt <= T::zero() {
            self.skipped = self.skipped.saturating_add(1);
            return self.output();
        }
        let Some((u_prev, y_prev)) = self.last else {
            let y0 = match self.params.kind {
                FilterKind::LowPass => u,
                FilterKind::HighPass | FilterKind::Derivative => T::zero(),
            };
            self.last = Some((u, y0));
            return y0;
        };
        let tau = self.params.tau_s;
        let (b1, b0) = self.numerator();
        let y = match self.params.discretization {
            Discretization::BackwardEuler => (tau * y_prev + b1 * (u - u_prev) + b0 * dt * u) / (tau + dt),
            Discretization::Tustin => {
                let two = c::<T>(2.0);
                ((two * tau - dt) * y_prev + two * b1 * (u - u_prev) + b0 * dt * (u + u_prev)) / (two * tau + dt)
            }
        };
        if y.is_finite() {
            self.last = Some((u, y));
            y
        } else {
            self.skipped = self.skipped.saturating_add(1);
            self.output()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    /// Drive with u = 0 once (initialization), then a unit step; return y_1 … y_n.
    fn step(mut f: FirstOrderFilter<f64>, dt: f64, n: usize) -> [f64; 64] {
        let mut out = [0.0; 64];
        f.update(0.0, dt);
        for y in out.iter_mut().take(n) {
            *y = f.update(1.0, dt);
        }
        out
    }

    #[test]
    fn backward_euler_low_pass_step_is_the_geometric_closed_form() {
        let (tau, dt) = (0.1, 0.02);
        let y = step(FirstOrderFilter::low_pass(tau), dt, 64);
        let p: f64 = tau / (tau + dt);
        for (k, yk) in y.iter().enumerate() {
            assert_relative_eq!(*yk, 1.0 - p.powi(k as i32 + 1), epsilon = 1e-14);
        }
    }

    #[test]
    fn tustin_low_pass_step_is_its_closed_form() {
        let (tau, dt) = (0.1, 0.02);
        let y = step(
            FirstOrderFilter::low_pass(tau).with_discretization(Discretization::Tustin),
            dt,
            64,
        );
        let p: f64 = (2.0 * tau - dt) / (2.0 * tau + dt);
        // y_1 = (1 − p)/2, then y_k − 1 = p (y_k−1 − 1).
        for (k, yk) in y.iter().enumerate() {
            assert_relative_eq!(*yk, 1.0 - 0.5 * (1.0 + p) * p.powi(k as i32), epsilon = 1e-14);
        }
    }

    #[test]
    fn low_pass_tends_to_the_continuous_step_response_as_dt_shrinks() {
        let tau = 0.2;
        for d in [Discretization::BackwardEuler, Discretization::Tustin] {
            let dt = 1e-4;
            let mut f = FirstOrderFilter::low_pass(tau).with_discretization(d);
            f.update(0.0, dt);
            let mut y = 0.0;
            let n = (0.3 / dt) as usize;
            for _ in 0..n {
                y = f.update(1.0, dt);
            }
            let exact = 1.0 - (-(n as f64) * dt / tau).exp();
            assert!((y - exact).abs() < 1e-3, "{d:?}: {y} vs {exact}");
        }
    }

    #[test]
    fn high_pass_plus_low_pass_is_the_input() {
        for d in [Discretization::BackwardEuler, Discretization::Tustin] {
            let mut lp = FirstOrderFilter::low_pass(0.3).with_discretization(d);
            let mut hp = FirstOrderFilter::high_pass(0.3).with_discretization(d);
            for k in 0..200 {
                let t = k as f64 * 0.01;
                let u = (3.0 * t).sin() + 0.2 * (17.0 * t).cos() + 1.5;
                let s = lp.update(u, 0.01) + hp.update(u, 0.01);
                assert_relative_eq!(s, u, epsilon = 1e-12);
            }
        }
    }

    #[test]
    fn vertical_speed_of_a_ramp_is_its_slope_with_the_closed_form_transient() {
        let (v, dt) = (-0.8, 0.02);
        let mut f = FirstOrderFilter::vertical_speed();
        f.update(1.0, dt);
        let p: f64 = VERTICAL_SPEED_TAU_S / (VERTICAL_SPEED_TAU_S + dt);
        for k in 1..=20 {
            let y = f.update(1.0 + v * dt * k as f64, dt);
            assert_relative_eq!(y, v * (1.0 - p.powi(k)), epsilon = 1e-12);
        }
    }

    #[test]
    fn derivative_of_a_slow_sine_matches_the_frequency_response() {
        // |H(jω)| = ω / √(1 + ω²τ²), phase π/2 − atan(ωτ); at 1 kHz the
        // discretization error is O(ω dt).
        let (tau, dt, w) = (0.005, 0.001, 2.0);
        for d in [Discretization::BackwardEuler, Discretization::Tustin] {
            let mut f = FirstOrderFilter::derivative(tau).with_discretization(d);
            let mut max_err = 0.0_f64;
            for k in 0..5000 {
                let t = k as f64 * dt;
                let y = f.update((w * t).sin(), dt);
                if t > 1.0 {
                    let g = w / (1.0 + (w * tau).powi(2)).sqrt();
                    let ph = core::f64::consts::FRAC_PI_2 - (w * tau).atan();
                    max_err = max_err.max((y - g * (w * t + ph).sin()).abs());
                }
            }
            assert!(max_err < 3e-3, "{d:?}: max error {max_err}");
        }
    }

    #[test]
    fn tustin_rings_when_the_sample_period_exceeds_twice_tau_and_backward_euler_does_not() {
        let (tau, dt) = (VERTICAL_SPEED_TAU_S, 0.02);
        let y_t = step(
            FirstOrderFilter::high_pass(tau).with_discretization(Discretization::Tustin),
            dt,
            6,
        );
        let y_b = step(FirstOrderFilter::high_pass(tau), dt, 6);
        assert!(y_t[0] > 0.0 && y_t[1] < 0.0, "Tustin should alternate: {:?}", &y_t[..6]);
        assert!(
            y_b[..6].iter().all(|&y| y >= 0.0),
            "backward Euler should not: {:?}",
            &y_b[..6]
        );
    }

    #[test]
    fn first_update_starts_at_steady_state_and_bad_samples_are_skipped() {
        let mut f = FirstOrderFilter::vertical_speed();
        assert_eq!(f.update(-1.0, 0.02), 0.0);
        let y1 = f.update(-1.01, 0.02);
        assert_eq!(f.update(f64::NAN, 0.02), y1);
        assert_eq!(f.update(-1.02, 0.0), y1);
        assert_eq!(f.update(-1.02, f64::NAN), y1);
        assert_eq!(f.skipped(), 3);
        let mut lp = FirstOrderFilter::low_pass(0.5);
        assert_eq!(lp.update(3.0, 0.01), 3.0);
        lp.reset();
        assert_eq!(lp.output(), 0.0);
        assert_eq!(lp.update(-2.0, 0.01), -2.0);
    }

    #[test]
    fn works_in_f32() {
        let mut f = FirstOrderFilter::<f32>::vertical_speed();
        let mut y = 0.0;
        for k in 0..100 {
            y = f.update(0.3 * 0.02 * k as f32, 0.02);
        }
        assert!((y - 0.3).abs() < 1e-4);
    }
}
