//! Fixed-step classical Runge–Kutta (RK4) integration, used at the physics rate.
//!
//! ```text
//! k1 = f(x),  k2 = f(x + h/2 k1),  k3 = f(x + h/2 k2),  k4 = f(x + h k3)
//! x⁺ = x + h/6 (k1 + 2 k2 + 2 k3 + k4)
//! ```
//! The input is held constant over the step (zero-order hold), as the flight
//! board holds its PWM between control updates.

use nalgebra::SVector;

/// One RK4 step of size `h` for `ẋ = f(x)`; local error O(h⁵).
///
/// # Example
/// ```
/// use hoverlab_model::integrator::rk4_step;
/// use nalgebra::SVector;
/// // ẋ = −x from 1 over 0.1 s in 10 steps is e^{-0.1} to 1e-9
/// let mut x = SVector::<f64, 1>::new(1.0);
/// for _ in 0..10 { x = rk4_step(&x, 0.01, |x| -x); }
/// assert!((x[0] - (-0.1f64).exp()).abs() < 1e-9);
/// ```
pub fn rk4_step<const N: usize>(
    x: &SVector<f64, N>,
    h: f64,
    f: impl Fn(&SVector<f64, N>) -> SVector<f64, N>,
) -> SVector<f64, N> {
    let k1 = f(x);
    let k2 = f(&(x + k1 * (0.5 * h)));
    let k3 = f(&(x + k2 * (0.5 * h)));
    let k4 = f(&(x + k3 * h));
    x + (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fourth_order_convergence_on_a_harmonic_oscillator() {
        // ẍ = −x, exact x = cos t. Halving h cuts the global error by about 16.
        let err = |n: usize| {
            let h = 1.0 / n as f64;
            let mut x = SVector::<f64, 2>::new(1.0, 0.0);
            for _ in 0..n {
                x = rk4_step(&x, h, |x| SVector::<f64, 2>::new(x[1], -x[0]));
            }
            (x[0] - 1f64.cos()).abs()
        };
        let ratio = err(20) / err(40);
        assert!((ratio - 16.0).abs() < 1.0, "ratio {ratio}");
    }
}
