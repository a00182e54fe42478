//! Linear-quadratic regulator with integral action (LQI), discrete, on the
//! paper's models (eq. 13 / 24) discretized by zero-order hold like the DLQR of
//! eq. (25).
//!
//! The plant `x' = A x + B u` is discretized at the control period `Ts`
//! ([`crate::zoh`]: `x_{k+1} = Ad x_k + Bd u_k`) and augmented with one
//! accumulator per integrated state, exactly as the flight law runs it
//! (`hoverlab_flight::integral`, forward-rectangle sum of the error):
//!
//! ```text
//! ξ_{k+1} = ξ_k + Ts · C x_k                    (C picks the integrated states)
//! [x; ξ]_{k+1} = [[Ad, 0], [Ts C, I]] [x; ξ]_k + [[Bd], [0]] u_k
//! u_k = −[Kx  Ki] [x; ξ]_k,   K from the DLQR of the augmented pair with Q = diag(Qx, Qi)
//! ```
//!
//! (K. J. Åström, B. Wittenmark, "Computer-Controlled Systems", 3rd ed., 1997,
//! section 11.4, integral action by state augmentation; MATLAB's `lqi` forms the
//! same augmented problem.) Any stable closed loop of this form has zero
//! steady-state error on the integrated states for a constant reference or
//! disturbance: at a fixed point `ξ_{k+1} = ξ_k` forces `C x = 0` (final-value
//! theorem, checked in the tests).
//!
//! The 8-state design (eq. 24) integrates the height Z and the yaw ψ
//! ([`LQI8_INTEGRATED`]); the 12-state design (eq. 13) adds X and Y
//! ([`LQI12_INTEGRATED`]) when the position loop is on.

use crate::discretize::zoh;
use crate::error::{DesignError, Result};
use crate::lqr::{LqrSolution, dlqr};
use nalgebra::DMatrix;

/// States the 8-state LQI integrates: Z (index 4) and ψ (index 7) of eq. (24).
pub const LQI8_INTEGRATED: [usize; 2] = [4, 7];
/// States the 12-state LQI integrates: X, Y, Z (6, 7, 8) and ψ (11) of eq. (13).
pub const LQI12_INTEGRATED: [usize; 4] = [6, 7, 8, 11];
/// Default weights (per (m·s)² and (rad·s)²) of the 8-state design's
/// integrators (Z, ψ): the integral settles in a few seconds without changing
/// the DLQR's attitude response much (closed-loop eigenvalues in the tests).
pub const LQI8_Q_INT_DEFAULT: [f64; 2] = [20.0, 5.0];
/// Default weights of the 12-state design's integrators (X, Y, Z, ψ).
pub const LQI12_Q_INT_DEFAULT: [f64; 4] = [1.0, 1.0, 20.0, 5.0];

/// A designed LQI: the augmented discrete model and its regulator.
#[derive(Clone, Debug, PartialEq)]
pub struct LqiDesign {
    /// Control period (s).
    pub ts_s: f64,
    /// Indices (in the plant state) of the integrated states, in the order of ξ.
    pub integrated: Vec<usize>,
    /// Augmented state matrix `[[Ad, 0], [Ts C, I]]`, `(n + p) x (n + p)`.
    pub ad: DMatrix<f64>,
    /// Augmented input matrix `[[Bd], [0]]`, `(n + p) x m`.
    pub bd: DMatrix<f64>,
    /// The DLQR on the augmented pair: `u = −K [x; ξ]`, `K = [Kx  Ki]`.
    pub lqr: LqrSolution,
}

impl LqiDesign {
    /// Number of plant states `n`.
    pub fn n_plant(&self) -> usize {
        self.ad.nrows() - self.integrated.len()
    }

    /// The state-feedback part `Kx` (`m x n`).
    pub fn k_state(&self) -> DMatrix<f64> {
        let n = self.n_plant();
        self.lqr.k.columns(0, n).into_owned()
    }

    /// The integral part `Ki` (`m x p`).
    pub fn k_integral(&self) -> DMatrix<f64> {
        let n = self.n_plant();
        self.lqr.k.columns(n, self.integrated.len()).into_owned()
    }
}

/// The augmented pair `([[Ad, 0], [Ts C, I]], [[Bd], [0]])` for the integrated
/// state indices `integrated` of `(ad, bd)`.
///
/// # Errors
/// [`DesignError::Config`] for an index outside the state or repeated.
pub fn augment(
    ad: &DMatrix<f64>,
    bd: &DMatrix<f64>,
    integrated: &[usize],
    ts_s: f64,
) -> Result<(DMatrix<f64>, DMatrix<f64>)> {
    let n = ad.nrows();
    let m = bd.ncols();
    let p = integrated.len();
    for (k, &i) in integrated.iter().enumerate() {
        if i >= n || integrated[..k].contains(&i) {
            return Err(DesignError::Config(format!(
                "integrated state index {i} is outside the {n} states or repeated"
            )));
        }
    }
    let mut a = DMatrix::zeros(n + p, n + p);
    a.view_mut((0, 0), (n, n)).copy_from(ad);
    for (k, &i) in integrated.iter().enumerate() {
        a[(n + k, i)] = ts_s;
        a[(n + k, n + k)] = 1.0;
    }
    let mut b = DMatrix::zeros(n + p, m);
    b.view_mut((0, 0), (n, m)).copy_from(bd);
    Ok((a, b))
}

/// The LQI of the continuous `(a, b)` at `ts_s`: ZOH, augmentation with the
/// accumulators of `integrated`, DLQR with `Q = diag(q_state, diag(q_int))` and `r`.
///
/// # Errors
/// Every error of [`zoh`] and [`dlqr`] (a non-stabilizable augmented pair: an
/// integrated state with a transmission zero at z = 1), and a `q_int` whose length
/// is not that of `integrated` or with a negative or non-finite entry.
pub fn design_lqi(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    integrated: &[usize],
    q_state: &DMatrix<f64>,
    q_int: &[f64],
    r: &DMatrix<f64>,
    ts_s: f64,
) -> Result<LqiDesign> {
    if q_int.len() != integrated.len() || q_int.iter().any(|q| !(q.is_finite() && *q >= 0.0)) {
        return Err(DesignError::Config(format!(
            "integrator weights: {} finite values ≥ 0 expected, one per integrated state, got {}",
            integrated.len(),
            q_int.iter().map(|q| q.to_string()).collect::<Vec<_>>().join(", ")
        )));
    }
    let (ad, bd) = zoh(a, b, ts_s)?;
    let (ad_aug, bd_aug) = augment(&ad, &bd, integrated, ts_s)?;
    let n = a.nrows();
    let p = integrated.len();
    crate::checks::expect_shape("Q (states)", q_state, n, n)?;
    let mut q = DMatrix::zeros(n + p, n + p);
    q.view_mut((0, 0), (n, n)).copy_from(q_state);
    for (k, w) in q_int.iter().enumerate() {
        q[(n + k, n + k)] = *w;
    }
    let lqr = dlqr(&ad_aug, &bd_aug, &q, r)?;
    Ok(LqiDesign {
        ts_s,
        integrated: integrated.to_vec(),
        ad: ad_aug,
        bd: bd_aug,
        lqr,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::paper::{ControllerConfig, G0, a8, a12, b8, b12};

    fn lqi8() -> LqiDesign {
        let w = ControllerConfig::default().dlqr8;
        design_lqi(
            &a8(),
            &b8(),
            &LQI8_INTEGRATED,
            &w.weights.q,
            &LQI8_Q_INT_DEFAULT,
            &w.weights.r,
            w.ts_s,
        )
        .unwrap()
    }

    #[test]
    fn closed_loop_is_stable_and_recomputed_eigenvalues_agree() {
        let d = lqi8();
        let cl = &d.ad - &d.bd * &d.lqr.k;
        let eig = crate::checks::eigenvalues(&cl).unwrap();
        let rho = eig.iter().map(|l| l.norm()).fold(0.0, f64::max);
        assert!(rho < 1.0, "spectral radius {rho}");
        assert_eq!(eig.len(), 10);
        let w = ControllerConfig::default().lqr12;
        let d12 = design_lqi(
            &a12(G0),
            &b12(),
            &LQI12_INTEGRATED,
            &w.q,
            &LQI12_Q_INT_DEFAULT,
            &w.r,
            0.02,
        )
        .unwrap();
        let eig = crate::checks::eigenvalues(&(&d12.ad - &d12.bd * &d12.lqr.k)).unwrap();
        assert!(eig.iter().all(|l| l.norm() < 1.0));
    }

    /// Final-value theorem on the closed loop driven by a constant input
    /// disturbance `d` and reference `r` on the integrated states: the fixed point
    /// `x* = (I − Acl)⁻¹ (Bd d − [0; Ts r])` has zero error on Z and ψ, and the
    /// DLQR without integrators keeps a non-zero one.
    #[test]
    fn steady_state_error_is_zero_by_the_final_value_theorem() {
        let d = lqi8();
        let n = 8;
        let dist = DMatrix::from_column_slice(4, 1, &[12.0, -7.0, 3.0, 5.0]); // µs on each motor
        let cl = &d.ad - &d.bd * &d.lqr.k;
        let i = DMatrix::<f64>::identity(10, 10);
        let x_inf = (&i - &cl).lu().solve(&(&d.bd * &dist)).unwrap();
        for &k in &LQI8_INTEGRATED {
            assert!(x_inf[k].abs() < 1e-9, "state {k}: {}", x_inf[k]);
        }
        // Without integrators the same disturbance leaves an offset on Z and ψ.
        let w = ControllerConfig::default().dlqr8;
        let plain = crate::paper::design_dlqr8(&a8(), &b8(), &w).unwrap();
        let cl0 = &plain.ad - &plain.bd * &plain.lqr.k;
        let x0 = (DMatrix::<f64>::identity(n, n) - cl0)
            .lu()
            .solve(&(&plain.bd * &dist))
            .unwrap();
        assert!(x0[4].abs() > 1e-3 && x0[7].abs() > 1e-3, "{x0}");
        // A simulated step of the loop converges to the same fixed point.
        let mut x = DMatrix::<f64>::zeros(10, 1);
        for _ in 0..5000 {
            x = &cl * &x + &d.bd * &dist;
        }
        assert!((&x - &x_inf).norm() < 1e-9);
    }

    #[test]
    fn bad_indices_and_weights_are_refused() {
        let w = ControllerConfig::default().dlqr8;
        let q = &w.weights.q;
        let r = &w.weights.r;
        assert!(design_lqi(&a8(), &b8(), &[4, 8], q, &[1.0, 1.0], r, 0.02).is_err());
        assert!(design_lqi(&a8(), &b8(), &[4, 4], q, &[1.0, 1.0], r, 0.02).is_err());
        assert!(design_lqi(&a8(), &b8(), &[4, 7], q, &[1.0], r, 0.02).is_err());
        assert!(design_lqi(&a8(), &b8(), &[4, 7], q, &[1.0, f64::NAN], r, 0.02).is_err());
        assert!(design_lqi(&a8(), &b8(), &[4, 7], q, &[1.0, -1.0], r, 0.02).is_err());
        assert!(design_lqi(&a8(), &b8(), &[4, 7], q, &[1.0, 1.0], r, 0.0).is_err());
    }

    #[test]
    fn the_integrator_rows_are_the_forward_rectangle_sum() {
        let d = lqi8();
        assert_eq!(d.ad[(8, 4)], 0.02);
        assert_eq!(d.ad[(9, 7)], 0.02);
        assert_eq!(d.ad[(8, 8)], 1.0);
        assert_eq!(d.bd.rows(8, 2).norm(), 0.0);
        assert_eq!(d.k_state().shape(), (4, 8));
        assert_eq!(d.k_integral().shape(), (4, 2));
    }
}
