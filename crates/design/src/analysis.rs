//! Control analysis on the plant as flown: the rigid body of eq. (13) with the
//! motor lag of eq. (12) (16 states), the zero-order hold of the control rate and
//! an input latency; closed-loop eigenvalues, sampled-data spectral radius, and
//! the margins of each loop broken at the actuator inputs.
//!
//! # The loop
//!
//! The controller is a state feedback `u_c = −K_x S x − K_ξ ξ` on selected plant
//! states `S x` and, for a lag-aware design, on its own estimate ξ of the rotor-speed
//! deviations, driven by the commands it sends (eq. 12's lag as the controller
//! knows it: `ξ̇ = (diag(k_i) u_c − ξ) / τ`, or its exact discretization
//! `ξ⁺ = a ξ + (1 − a) diag(k_i) u_c`, `a = e^{−Ts/τ}`).
//!
//! Broken at the plant input `u_p` (the command entering the latency and the
//! motors), the loop is the linear system [`LoopSystem`] from `u_p` to `−u_c`:
//! `u_c = −L u_p`; closing `u_p = u_c` gives the closed loop, unstable where
//! `det(I + L) = 0`. Continuous: `L(s) = C (sI − A)⁻¹ B`; sampled: `L(z)` with
//! `z = e^{jωTs}`.
//!
//! # Sampling and latency
//!
//! With the command held over each period Ts and a latency `τ_d = d Ts + l`
//! (`0 ≤ l < Ts`), the command `u_k` computed at `k Ts` reaches the motors at
//! `k Ts + τ_d`, so over `[k Ts, (k+1) Ts)` the plant sees `u_{k−d−1}` for a time
//! `l` then `u_{k−d}`:
//! ```text
//! x_{k+1} = Φ x_k + Γ0 u_{k−d} + Γ1 u_{k−d−1},
//! Φ = e^{A Ts},  Γ0 = ∫_0^{Ts−l} e^{Aσ} dσ B,  Γ1 = e^{A (Ts−l)} ∫_0^{l} e^{Aσ} dσ B
//! ```
//! (Franklin, Powell & Workman, *Digital Control of Dynamic Systems*, §4.3.4), with
//! the past commands as extra states.
//!
//! # Margins
//!
//! For each input j with the other three loops closed, the SISO `L_j`; and for all
//! four at once, the same perturbation on every channel (see [`uniform_margins`]).
//! Gain margins are the factors k (upper > 1, lower < 1) at which `1 + k L` has a
//! root on the imaginary axis (unit circle), at the phase crossovers (`L` real and
//! negative); phase margin `180° + ∠L` at the gain crossovers (`|L| = 1`); the delay
//! margin `PM / ω_c` (rad over rad/s), the least over crossovers; the symmetric disk
//! margin (MATLAB `diskmargin`, skew 0) `α = 1 / max_ω |S − 1/2|`, `S = 1/(1 + L)`,
//! which guarantees gains in `[(2 − α)/(2 + α), (2 + α)/(2 − α)]` and phases within
//! `± 2 atan(α/2)`; and the stability margin `min_ω |1 + L|` (python-control's `sm`).

use crate::checks;
use crate::discretize::zoh;
use crate::error::{DesignError, Result};
use nalgebra::{Complex, DMatrix, DVector, Schur};
use serde::Serialize;

/// Frequency points per decade of the sweeps that bracket the crossovers.
pub const POINTS_PER_DECADE: usize = 400;
/// Lowest frequency of a sweep (rad/s).
pub const OMEGA_MIN_RAD_S: f64 = 1e-3;
/// Highest frequency of a continuous sweep (rad/s): far above every pole of the
/// prototype's loops (the fastest is ≈ 180 rad/s).
pub const OMEGA_MAX_CONTINUOUS_RAD_S: f64 = 1e5;
/// Iterations of the bisection / golden-section refinements (each halves or
/// shrinks by 0.618 the bracket: 200 reach the floating-point spacing).
pub const REFINE_ITER: usize = 200;

/// The controller's model of the motor lag (eq. 12), for a lag-aware design.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MotorEstimator {
    /// time constant τ (s)
    pub tau_s: f64,
    /// static gains k_i ((rad/s)/µs)
    pub gain_rad_s_per_us: [f64; 4],
}

/// A state-feedback controller on the plant as flown.
#[derive(Clone, Debug, PartialEq)]
pub struct Feedback {
    /// the gain, 4 × (`select.len()` + 4 if `motor` is set)
    pub k: DMatrix<f64>,
    /// the plant states (indices into the 16-state vector) of K's first columns
    pub select: Vec<usize>,
    /// the rotor-speed estimator feeding K's last four columns (lag-aware design)
    pub motor: Option<MotorEstimator>,
}

/// The plant as flown: 16-state rigid body + motor lag and an input latency.
#[derive(Clone, Debug, PartialEq)]
pub struct PlantAsFlown {
    /// A (16 × 16): eq. (13) with the lag of eq. (12) (`hoverlab_model::linearize_with_motor_lag`)
    pub a: DMatrix<f64>,
    /// B (16 × 4), per µs
    pub b: DMatrix<f64>,
    /// input latency (s), ≥ 0: compute + ESC
    pub latency_s: f64,
}

/// The loop broken at the plant inputs: `u_c = −L u_p`, `L = C (sI − A)⁻¹ B`
/// (continuous, `ts_s = None`) or `C (zI − A)⁻¹ B` (sampled at `ts_s`).
#[derive(Clone, Debug, PartialEq)]
pub struct LoopSystem {
    /// state matrix
    pub a: DMatrix<f64>,
    /// input matrix (one column per broken input)
    pub b: DMatrix<f64>,
    /// output matrix (one row per broken input)
    pub c: DMatrix<f64>,
    /// sample time (s), `None` for continuous time
    pub ts_s: Option<f64>,
}

fn check_latency(latency_s: f64) -> Result<()> {
    if latency_s.is_finite() && latency_s >= 0.0 {
        Ok(())
    } else {
        Err(DesignError::Config(format!(
            "latency_s = {latency_s}: the input latency must be a finite number of seconds ≥ 0"
        )))
    }
}

impl Feedback {
    fn parts(&self, n: usize) -> Result<(DMatrix<f64>, DMatrix<f64>)> {
        let ns = self.select.len();
        let nxi = if self.motor.is_some() { 4 } else { 0 };
        checks::expect_shape("K", &self.k, 4, ns + nxi)?;
        checks::expect_finite("K", &self.k)?;
        if let Some(&bad) = self.select.iter().find(|&&i| i >= n) {
            return Err(DesignError::Config(format!(
                "feedback selects state {bad} of a {n}-state plant"
            )));
        }
        // K_x S: the gain on the plant state
        let mut kx = DMatrix::zeros(4, n);
        for (c, &i) in self.select.iter().enumerate() {
            for r in 0..4 {
                kx[(r, i)] += self.k[(r, c)];
            }
        }
        let kxi = self.k.columns(ns, nxi).into_owned();
        Ok((kx, kxi))
    }
}

impl PlantAsFlown {
    fn check(&self) -> Result<usize> {
        let (n, m) = checks::check_system(&self.a, &self.b)?;
        if m != 4 {
            return Err(DesignError::DimensionMismatch {
                matrix: "B (plant as flown)",
                expected_rows: n,
                expected_cols: 4,
                found_rows: n,
                found_cols: m,
            });
        }
        check_latency(self.latency_s)?;
        Ok(n)
    }

    /// The continuous loop (latency ignored: its effect is the delay margin).
    ///
    /// # Errors
    /// Shapes, NaN, a bad latency.
    pub fn continuous_loop(&self, fb: &Feedback) -> Result<LoopSystem> {
        let n = self.check()?;
        let (kx, kxi) = fb.parts(n)?;
        let nxi = kxi.ncols();
        let nz = n + nxi;
        let mut a = DMatrix::zeros(nz, nz);
        a.view_mut((0, 0), (n, n)).copy_from(&self.a);
        let mut b = DMatrix::zeros(nz, 4);
        b.view_mut((0, 0), (n, 4)).copy_from(&self.b);
        let mut c = DMatrix::zeros(4, nz);
        c.view_mut((0, 0), (4, n)).copy_from(&kx);
        if let Some(me) = &fb.motor {
            // ξ̇ = (G u_c − ξ)/τ, u_c = −K_x x − K_ξ ξ
            let g = DMatrix::from_diagonal(&DVector::from_row_slice(&me.gain_rad_s_per_us)) / me.tau_s;
            a.view_mut((n, 0), (4, n)).copy_from(&(-&g * &kx));
            let axi = DMatrix::<f64>::identity(4, 4) * (-1.0 / me.tau_s) - &g * &kxi;
            a.view_mut((n, n), (4, 4)).copy_from(&axi);
            c.view_mut((0, n), (4, 4)).copy_from(&kxi);
        }
        Ok(LoopSystem { a, b, c, ts_s: None })
    }

    /// The loop sampled at `ts_s` with zero-order hold and the plant's latency.
    ///
    /// # Errors
    /// Those of [`zoh`], shapes, NaN, a bad latency.
    pub fn sampled_loop(&self, fb: &Feedback, ts_s: f64) -> Result<LoopSystem> {
        let n = self.check()?;
        crate::discretize::check_sample_time(ts_s)?;
        let (kx, kxi) = fb.parts(n)?;
        let nxi = kxi.ncols();
        // τ_d = d Ts + l
        let ratio = self.latency_s / ts_s;
        let mut d = ratio.floor();
        let mut l = self.latency_s - d * ts_s;
        if l > ts_s * (1.0 - 1e-12) {
            d += 1.0;
            l = 0.0;
        }
        if l < ts_s * 1e-12 {
            l = 0.0;
        }
        let d = d as usize;
        let (phi, gamma0, gamma1) = if l == 0.0 {
            let (phi, g0) = zoh(&self.a, &self.b, ts_s)?;
            (phi, g0, DMatrix::zeros(n, 4))
        } else {
            let (phi, _) = zoh(&self.a, &self.b, ts_s)?;
            let (e_rest, g0) = zoh(&self.a, &self.b, ts_s - l)?;
            let (_, g_l) = zoh(&self.a, &self.b, l)?;
            (phi, g0, e_rest * g_l)
        };
        // slots of past commands u_{k-1-j}, j = 0..nslot
        let nslot = d + usize::from(l > 0.0);
        let nz = n + nxi + 4 * nslot;
        let slot = |j: usize| n + nxi + 4 * j;
        let mut a = DMatrix::zeros(nz, nz);
        let mut b = DMatrix::zeros(nz, 4);
        a.view_mut((0, 0), (n, n)).copy_from(&phi);
        // u_{k-d}
        if d == 0 {
            b.view_mut((0, 0), (n, 4)).copy_from(&gamma0);
        } else {
            a.view_mut((0, slot(d - 1)), (n, 4)).copy_from(&gamma0);
        }
        // u_{k-d-1}
        if l > 0.0 {
            a.view_mut((0, slot(d)), (n, 4)).copy_from(&gamma1);
        }
        if nslot > 0 {
            b.view_mut((slot(0), 0), (4, 4))
                .copy_from(&DMatrix::<f64>::identity(4, 4));
            for j in 1..nslot {
                a.view_mut((slot(j), slot(j - 1)), (4, 4))
                    .copy_from(&DMatrix::<f64>::identity(4, 4));
            }
        }
        let mut c = DMatrix::zeros(4, nz);
        c.view_mut((0, 0), (4, n)).copy_from(&kx);
        if let Some(me) = &fb.motor {
            let e = (-ts_s / me.tau_s).exp();
            let g = DMatrix::from_diagonal(&DVector::from_row_slice(&me.gain_rad_s_per_us)) * (1.0 - e);
            a.view_mut((n, 0), (4, n)).copy_from(&(-&g * &kx));
            let axi = DMatrix::<f64>::identity(4, 4) * e - &g * &kxi;
            a.view_mut((n, n), (4, 4)).copy_from(&axi);
            c.view_mut((0, n), (4, 4)).copy_from(&kxi);
        }
        Ok(LoopSystem {
            a,
            b,
            c,
            ts_s: Some(ts_s),
        })
    }
}

/// Closed-loop facts of one loop.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ClosedLoop {
    /// sample time (s), `None` for the continuous loop
    pub ts_s: Option<f64>,
    /// eigenvalues of the closed loop (continuous: s; sampled: z), sorted by (re, im)
    pub eigenvalues: Vec<[f64; 2]>,
    /// continuous: the largest real part; sampled: the spectral radius
    pub stability_measure: f64,
    /// continuous: max Re < 0; sampled: spectral radius < 1
    pub stable: bool,
    /// the least damping ratio of the oscillatory poles (sampled: of `ln z / Ts`)
    pub min_damping: f64,
    /// the frequency (Hz) of that least-damped pole
    pub min_damping_frequency_hz: f64,
}

impl LoopSystem {
    /// The closed loop `A − k B C` (every loop gain scaled by `k`).
    pub fn closed_loop_matrix(&self, k: f64) -> DMatrix<f64> {
        &self.a - (&self.b * &self.c) * k
    }

    /// Eigenvalues, stability and damping of the closed loop.
    ///
    /// # Errors
    /// Eigenvalue non-convergence.
    pub fn closed_loop(&self) -> Result<ClosedLoop> {
        let eig = checks::eigenvalues(&self.closed_loop_matrix(1.0))?;
        let (measure, stable) = match self.ts_s {
            None => {
                let m = eig.iter().map(|l| l.re).fold(f64::NEG_INFINITY, f64::max);
                (m, m < 0.0)
            }
            Some(_) => {
                let m = crate::lqr::spectral_radius(&eig);
                (m, m < 1.0)
            }
        };
        let mut min_damping = 1.0;
        let mut min_f = 0.0;
        for l in &eig {
            let s = match self.ts_s {
                None => *l,
                Some(ts) => {
                    if l.norm() == 0.0 {
                        continue;
                    }
                    l.ln() / ts
                }
            };
            if s.im.abs() > 1e-9 {
                let zeta = -s.re / s.norm();
                if zeta < min_damping {
                    min_damping = zeta;
                    min_f = s.im.abs() / (2.0 * std::f64::consts::PI);
                }
            }
        }
        Ok(ClosedLoop {
            ts_s: self.ts_s,
            eigenvalues: eig.iter().map(|l| [l.re, l.im]).collect(),
            stability_measure: measure,
            stable,
            min_damping,
            min_damping_frequency_hz: min_f,
        })
    }

    /// The SISO loop broken at input `j` with the other loops closed:
    /// `A_j = A − Σ_{i≠j} b_i c_i`, `L_j = c_j (sI − A_j)⁻¹ b_j`.
    pub fn siso(&self, j: usize) -> LoopSystem {
        let mut a = self.a.clone();
        for i in 0..self.b.ncols() {
            if i != j {
                a -= self.b.column(i) * self.c.row(i);
            }
        }
        LoopSystem {
            a,
            b: self.b.columns(j, 1).into_owned(),
            c: self.c.rows(j, 1).into_owned(),
            ts_s: self.ts_s,
        }
    }

    /// The variable of the transfer function at frequency ω (rad/s): jω or e^{jωTs}.
    fn point(&self, w: f64) -> Complex<f64> {
        match self.ts_s {
            None => Complex::new(0.0, w),
            Some(ts) => Complex::new(0.0, w * ts).exp(),
        }
    }

    /// The frequency response `L` at ω (rad/s), `m × m`.
    pub fn response(&self, w: f64) -> DMatrix<Complex<f64>> {
        let n = self.a.nrows();
        let p = self.point(w);
        let mut m: DMatrix<Complex<f64>> = self.a.map(|v| Complex::new(-v, 0.0));
        for i in 0..n {
            m[(i, i)] += p;
        }
        let bc = self.b.map(|v| Complex::new(v, 0.0));
        let x = m
            .lu()
            .solve(&bc)
            .unwrap_or_else(|| DMatrix::from_element(n, self.b.ncols(), Complex::new(f64::INFINITY, 0.0)));
        self.c.map(|v| Complex::new(v, 0.0)) * x
    }

    /// The SISO response (first entry), for a one-input loop.
    pub fn response_siso(&self, w: f64) -> Complex<f64> {
        self.response(w)[(0, 0)]
    }

    /// The highest frequency of a sweep: Nyquist π/Ts, or [`OMEGA_MAX_CONTINUOUS_RAD_S`].
    pub fn omega_max(&self) -> f64 {
        match self.ts_s {
            None => OMEGA_MAX_CONTINUOUS_RAD_S,
            Some(ts) => std::f64::consts::PI / ts,
        }
    }

    /// The log-spaced sweep from [`OMEGA_MIN_RAD_S`] to [`Self::omega_max`] (included).
    pub fn sweep(&self) -> Vec<f64> {
        let (lo, hi) = (OMEGA_MIN_RAD_S.log10(), self.omega_max().log10());
        let n = ((hi - lo) * POINTS_PER_DECADE as f64).ceil() as usize;
        (0..=n)
            .map(|i| 10f64.powf(lo + (hi - lo) * i as f64 / n as f64))
            .collect()
    }
}

/// The margins of one loop.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Margins {
    /// the least gain factor > 1 that destabilizes (`None`: no phase crossover above 1)
    pub gain_margin_upper: Option<f64>,
    /// the largest gain factor < 1 that destabilizes (`None`: none below 1)
    pub gain_margin_lower: Option<f64>,
    /// the phase margin of least magnitude (deg) over the gain crossovers
    pub phase_margin_deg: Option<f64>,
    /// the least delay margin over the gain crossovers with positive phase margin (s)
    pub delay_margin_s: Option<f64>,
    /// symmetric disk margin α (skew 0)
    pub disk_margin: f64,
    /// the gain range the disk margin guarantees `[(2 − α)/(2 + α), (2 + α)/(2 − α)]`
    /// (upper infinite for α ≥ 2)
    pub disk_gain_range: [f64; 2],
    /// the phase the disk margin guarantees, `2 atan(α/2)` (deg)
    pub disk_phase_margin_deg: f64,
    /// min over ω of |1 + L| (python-control's `sm`); for the uniform MIMO
    /// perturbation, min over ω and eigenvalues λ of L of |1 + λ|
    pub stability_margin: f64,
    /// every phase crossover: (ω rad/s, gain margin)
    pub phase_crossovers: Vec<[f64; 2]>,
    /// every gain crossover: (ω rad/s, phase margin deg)
    pub gain_crossovers: Vec<[f64; 2]>,
    /// frequency of the stability margin (rad/s)
    pub stability_margin_omega_rad_s: f64,
    /// all four inputs only: MATLAB `diskmargin`'s multiloop disk margin (skew 0),
    /// independent disk perturbations on every channel at once:
    /// `α = 1 / max_ω μ(S(jω) − I/2)`, μ's upper bound over diagonal scalings
    /// ([`mu_upper_bound`], as SLICOT AB13MD gives it for scalar complex blocks)
    pub multiloop_disk_margin: Option<f64>,
}

/// Bisection of a sign change of `f` on `[a, b]` (f(a) f(b) ≤ 0).
fn bisect(f: &dyn Fn(f64) -> f64, mut a: f64, mut b: f64) -> f64 {
    let mut fa = f(a);
    for _ in 0..REFINE_ITER {
        let m = 0.5 * (a + b);
        if m <= a || m >= b {
            break;
        }
        let fm = f(m);
        if fm == 0.0 {
            return m;
        }
        if (fm < 0.0) == (fa < 0.0) {
            a = m;
            fa = fm;
        } else {
            b = m;
        }
    }
    0.5 * (a + b)
}

/// Golden-section search for the maximum of a unimodal `f` on `[a, b]` (in log ω).
fn golden_max(f: &dyn Fn(f64) -> f64, mut a: f64, mut b: f64) -> (f64, f64) {
    let g = (5f64.sqrt() - 1.0) / 2.0;
    let mut c = b - g * (b - a);
    let mut d = a + g * (b - a);
    let (mut fc, mut fd) = (f(c), f(d));
    for _ in 0..REFINE_ITER {
        if (b - a).abs() <= 1e-15 * (a.abs() + b.abs()).max(1e-300) {
            break;
        }
        if fc > fd {
            b = d;
            d = c;
            fd = fc;
            c = b - g * (b - a);
            fc = f(c);
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + g * (b - a);
            fd = f(d);
        }
    }
    let x = 0.5 * (a + b);
    (x, f(x))
}

/// The maximum of `f(ω)` over the sweep, refined around the best grid point (in log ω).
fn sweep_max(sweep: &[f64], f: &dyn Fn(f64) -> f64) -> (f64, f64) {
    let vals: Vec<f64> = sweep.iter().map(|&w| f(w)).collect();
    let mut best = 0;
    for (i, v) in vals.iter().enumerate() {
        if *v > vals[best] || vals[best].is_nan() {
            best = i;
        }
    }
    let lo = sweep[best.saturating_sub(1)].ln();
    let hi = sweep[(best + 1).min(sweep.len() - 1)].ln();
    let (x, v) = golden_max(&|x| f(x.exp()), lo, hi);
    if v >= vals[best] {
        (x.exp(), v)
    } else {
        (sweep[best], vals[best])
    }
}

/// `180° + ∠L` wrapped into (−180°, 180°].
fn phase_margin_of(l: Complex<f64>) -> f64 {
    let pm = l.arg().to_degrees() + 180.0;
    let w = (pm + 180.0).rem_euclid(360.0) - 180.0;
    if w == -180.0 { 180.0 } else { w }
}

/// Fill the disk-margin fields from α.
fn with_disk(mut m: Margins, alpha: f64) -> Margins {
    m.disk_margin = alpha;
    m.disk_gain_range = [
        ((2.0 - alpha) / (2.0 + alpha)).max(0.0),
        if alpha < 2.0 {
            (2.0 + alpha) / (2.0 - alpha)
        } else {
            f64::INFINITY
        },
    ];
    m.disk_phase_margin_deg = (2.0 * (alpha / 2.0).atan()).to_degrees();
    m
}

fn summarize(mut m: Margins) -> Margins {
    m.gain_margin_upper = m
        .phase_crossovers
        .iter()
        .map(|p| p[1])
        .filter(|g| *g > 1.0)
        .fold(None, |a: Option<f64>, g| Some(a.map_or(g, |a| a.min(g))));
    m.gain_margin_lower = m
        .phase_crossovers
        .iter()
        .map(|p| p[1])
        .filter(|g| *g < 1.0)
        .fold(None, |a: Option<f64>, g| Some(a.map_or(g, |a| a.max(g))));
    m.phase_margin_deg = m.gain_crossovers.iter().map(|p| p[1]).fold(None, |a: Option<f64>, p| {
        Some(a.map_or(p, |a: f64| if p.abs() < a.abs() { p } else { a }))
    });
    m.delay_margin_s = m
        .gain_crossovers
        .iter()
        .filter(|p| p[1] > 0.0)
        .map(|p| p[1].to_radians() / p[0])
        .fold(None, |a: Option<f64>, d| Some(a.map_or(d, |a| a.min(d))));
    m
}

/// The margins of a SISO loop (see the module docs).
pub fn siso_margins(l: &LoopSystem) -> Margins {
    let sweep = l.sweep();
    let f = |w: f64| l.response_siso(w);
    let vals: Vec<Complex<f64>> = sweep.iter().map(|&w| f(w)).collect();
    let mut m = Margins::default();
    for i in 0..sweep.len() - 1 {
        let (a, b) = (vals[i], vals[i + 1]);
        // phase crossover: Im L changes sign where Re L < 0
        if (a.im <= 0.0) != (b.im <= 0.0) && a.im.is_finite() && b.im.is_finite() {
            let w = bisect(&|w| f(w).im, sweep[i], sweep[i + 1]);
            let v = f(w);
            if v.re < 0.0 {
                m.phase_crossovers.push([w, -1.0 / v.re]);
            }
        }
        // gain crossover: |L| − 1 changes sign
        if (a.norm() < 1.0) != (b.norm() < 1.0) && a.norm().is_finite() && b.norm().is_finite() {
            let w = bisect(&|w| f(w).norm() - 1.0, sweep[i], sweep[i + 1]);
            m.gain_crossovers.push([w, phase_margin_of(f(w))]);
        }
    }
    // at the Nyquist frequency a sampled L is real
    if l.ts_s.is_some() {
        let w = l.omega_max();
        let v = f(w);
        if v.re < 0.0 && !m.phase_crossovers.iter().any(|p| (p[0] - w).abs() <= 1e-9 * w) {
            m.phase_crossovers.push([w, -1.0 / v.re]);
        }
    }
    let (ws, neg_sm) = sweep_max(&sweep, &|w| -(Complex::new(1.0, 0.0) + f(w)).norm());
    m.stability_margin = -neg_sm;
    m.stability_margin_omega_rad_s = ws;
    let (_, peak) = sweep_max(&sweep, &|w| {
        (Complex::new(1.0, 0.0) / (Complex::new(1.0, 0.0) + f(w)) - 0.5).norm()
    });
    with_disk(summarize(m), 1.0 / peak)
}

/// Eigenvalues of a small complex matrix (capped Schur).
fn complex_eigenvalues(m: DMatrix<Complex<f64>>) -> Vec<Complex<f64>> {
    Schur::try_new(m.clone(), f64::EPSILON, checks::EIG_MAX_ITER)
        .or_else(|| Schur::try_new(m, checks::EIG_RELAXED_EPS, checks::EIG_MAX_ITER))
        .and_then(|s| s.eigenvalues())
        .map(|v| v.iter().copied().collect())
        .unwrap_or_default()
}

/// From k = 1 (stable), step k by `factor` (> 1 up, < 1 down) until `limit`; at the
/// first k that is not stable, bisect between it and the last stable one. `None`
/// when the loop stays stable to the limit.
fn first_unstable_gain(stable: &dyn Fn(f64) -> Result<bool>, factor: f64, limit: f64) -> Result<Option<f64>> {
    let (mut k_prev, mut k) = (1.0, factor);
    while (factor > 1.0 && k < limit) || (factor < 1.0 && k > limit) {
        if !stable(k)? {
            // `good` is stable, `bad` is not
            let (mut good, mut bad) = (k_prev, k);
            for _ in 0..60 {
                let mid = 0.5 * (good + bad);
                if stable(mid)? {
                    good = mid;
                } else {
                    bad = mid;
                }
            }
            return Ok(Some(0.5 * (good + bad)));
        }
        k_prev = k;
        k *= factor;
    }
    Ok(None)
}

/// The margins of the four loops broken at once, for the same perturbation on every
/// channel (a uniform gain `k`, phase `e^{−jφ}`, delay, or disk perturbation `f`):
/// the closed loop fails where `det(I + f L(jω)) = 0`, i.e. where `−1/f` is an
/// eigenvalue of `L(jω)` (the characteristic loci).
///
/// * gain margins: the least `k > 1` and largest `k < 1` at which `A − k B C` is not
///   stable (by bisection on its eigenvalues; exact);
/// * phase and delay margins: where the `k`-th largest |λ(L(jω))| (continuous in ω)
///   crosses 1, `PM = 180° + ∠λ`, `DM = PM / ω` — the uniform delay on every input
///   that the simulator's `latency_s` applies;
/// * disk margin: `α = 1 / max_{ω, λ} |1/(1 + λ) − 1/2|`.
///
/// This is the margin against a common perturbation; MATLAB's multiloop disk margin
/// (independent perturbations per channel, a μ computation) is
/// [`multiloop_disk_margin`], which [`loop_margins`] adds.
pub fn uniform_margins(l: &LoopSystem) -> Result<Margins> {
    let stable = |k: f64| -> Result<bool> {
        let eig = checks::eigenvalues(&l.closed_loop_matrix(k))?;
        Ok(match l.ts_s {
            None => eig.iter().all(|e| e.re < 0.0),
            Some(_) => crate::lqr::spectral_radius(&eig) < 1.0,
        })
    };
    let mut m = Margins::default();
    if stable(1.0)? {
        m.gain_margin_upper = first_unstable_gain(&stable, 1.01, 1e3)?;
        m.gain_margin_lower = first_unstable_gain(&stable, 1.0 / 1.01, 1e-3)?;
    }
    let sweep = l.sweep();
    let moduli = |w: f64| -> Vec<Complex<f64>> {
        let mut e = complex_eigenvalues(l.response(w));
        e.sort_by(|a, b| b.norm().total_cmp(&a.norm()));
        e
    };
    let vals: Vec<Vec<Complex<f64>>> = sweep.iter().map(|&w| moduli(w)).collect();
    let nk = vals.first().map_or(0, Vec::len);
    for k in 0..nk {
        for i in 0..sweep.len() - 1 {
            let (Some(a), Some(b)) = (vals[i].get(k), vals[i + 1].get(k)) else {
                continue;
            };
            if (a.norm() < 1.0) != (b.norm() < 1.0) {
                let g = |w: f64| moduli(w).get(k).map_or(f64::NAN, |e| e.norm() - 1.0);
                let w = bisect(&g, sweep[i], sweep[i + 1]);
                if let Some(e) = moduli(w).get(k) {
                    m.gain_crossovers.push([w, phase_margin_of(*e)]);
                }
            }
        }
    }
    m.gain_crossovers.sort_by(|a, b| a[0].total_cmp(&b[0]));
    let one = Complex::new(1.0, 0.0);
    let (ws, neg_sm) = sweep_max(&sweep, &|w| {
        -moduli(w).iter().map(|e| (one + e).norm()).fold(f64::INFINITY, f64::min)
    });
    m.stability_margin = -neg_sm;
    m.stability_margin_omega_rad_s = ws;
    let (_, peak) = sweep_max(&sweep, &|w| {
        moduli(w)
            .iter()
            .map(|e| (one / (one + e) - 0.5).norm())
            .fold(0.0, f64::max)
    });
    let gm = (m.gain_margin_upper, m.gain_margin_lower);
    let mut m = summarize(m);
    (m.gain_margin_upper, m.gain_margin_lower) = gm;
    Ok(with_disk(m, 1.0 / peak))
}

/// Iterations of the scaling descent of [`mu_upper_bound`].
pub const MU_MAX_ITER: usize = 400;
/// [`mu_upper_bound`] stops when σ̄(D M D⁻¹) is within this of the lower bound ρ(M),
/// or a step improves it by less than this (relative).
pub const MU_GAP_RTOL: f64 = 1e-12;
/// [`multiloop_disk_margin`] brackets its peak on every this-many-th point of the sweep.
pub const MU_SWEEP_STRIDE: usize = 10;

/// σ̄(D M D⁻¹) at `D = diag(e^x)` and its gradient `σ (|u_i|² − |v_i|²)`
/// (u, v the leading singular vectors), where σ̄ is simple.
fn scaled_sigma(m: &DMatrix<Complex<f64>>, x: &[f64]) -> Option<(f64, Vec<f64>)> {
    let n = m.nrows();
    let a = DMatrix::from_fn(n, n, |i, j| m[(i, j)] * (x[i] - x[j]).exp());
    let svd = nalgebra::SVD::try_new(a, true, true, f64::EPSILON, checks::EIG_MAX_ITER)?;
    let (k, &sigma) = svd
        .singular_values
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.total_cmp(b.1))?;
    let u = svd.u.as_ref()?.column(k).into_owned();
    let v_t = svd.v_t.as_ref()?.row(k).into_owned();
    let grad = (0..n).map(|i| sigma * (u[i].norm_sqr() - v_t[i].norm_sqr())).collect();
    Some((sigma, grad))
}

/// The upper bound of the structured singular value μ of `m` for n scalar complex
/// uncertainty blocks: `inf_{D > 0 diagonal} σ̄(D M D⁻¹)`. `log σ̄(e^X M e^{−X})` is
/// convex in the diagonal X (Sezginer & Overton 1990), so the descent (gradient
/// `σ (|u_i|² − |v_i|²)`, Armijo backtracking, at most [`MU_MAX_ITER`] steps) finds the
/// infimum; it is what MATLAB's `mussv` and SLICOT's AB13MD (python-control's
/// `disk_margins` for MIMO loops) compute for this structure.
pub fn mu_upper_bound(m: &DMatrix<Complex<f64>>) -> f64 {
    let n = m.nrows();
    let mut x = vec![0.0; n];
    let Some((mut f, mut g)) = scaled_sigma(m, &x) else {
        return f64::NAN;
    };
    // μ ≥ ρ(M) (the structure holds δ I): when σ̄ meets ρ the bound is exact already
    let rho = complex_eigenvalues(m.clone())
        .iter()
        .map(|e| e.norm())
        .fold(0.0, f64::max);
    for _ in 0..MU_MAX_ITER {
        if f <= rho * (1.0 + MU_GAP_RTOL) {
            break;
        }
        let g2: f64 = g.iter().map(|v| v * v).sum();
        if g2.sqrt() <= 1e-14 * f.max(f64::MIN_POSITIVE) {
            break;
        }
        let mut t = 1.0 / f.max(f64::MIN_POSITIVE);
        let mut improved = false;
        while t > 1e-18 {
            let xt: Vec<f64> = x.iter().zip(&g).map(|(xi, gi)| xi - t * gi).collect();
            if let Some((ft, gt)) = scaled_sigma(m, &xt)
                && ft <= f - 1e-4 * t * g2
            {
                improved = f - ft > MU_GAP_RTOL * f;
                (x, f, g) = (xt, ft, gt);
                break;
            }
            t *= 0.5;
        }
        if !improved {
            break;
        }
    }
    f
}

/// The multiloop disk margin of a loop (see [`Margins::multiloop_disk_margin`]).
pub fn multiloop_disk_margin(l: &LoopSystem) -> f64 {
    let sweep: Vec<f64> = l.sweep().into_iter().step_by(MU_SWEEP_STRIDE).collect();
    let m = l.b.ncols();
    let (_, peak) = sweep_max(&sweep, &|w| {
        let lw = l.response(w);
        let i_plus_l = DMatrix::<Complex<f64>>::identity(m, m) + lw;
        match i_plus_l.try_inverse() {
            Some(s) => mu_upper_bound(&(s - DMatrix::<Complex<f64>>::identity(m, m) * Complex::new(0.5, 0.0))),
            None => f64::INFINITY,
        }
    });
    1.0 / peak
}

/// The margins at each input (1..4 in order) and all four at once.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LoopMargins {
    /// loop broken at PWM1..PWM4, the others closed
    pub per_input: Vec<Margins>,
    /// all four broken at once, the same perturbation on each ([`uniform_margins`])
    pub all_inputs: Margins,
}

/// [`siso_margins`] at each input and [`uniform_margins`] for all four.
///
/// # Errors
/// Eigenvalue non-convergence.
pub fn loop_margins(l: &LoopSystem) -> Result<LoopMargins> {
    let mut all_inputs = uniform_margins(l)?;
    all_inputs.multiloop_disk_margin = Some(multiloop_disk_margin(l));
    Ok(LoopMargins {
        per_input: (0..l.b.ncols()).map(|j| siso_margins(&l.siso(j))).collect(),
        all_inputs,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::dmatrix;

    /// L(s) = k / (s (s + 1)) ... as a one-input loop: x1' = x2, x2' = −x2 + u, y = k x1.
    fn integrator_lag(k: f64) -> LoopSystem {
        LoopSystem {
            a: dmatrix![0.0, 1.0; 0.0, -1.0],
            b: dmatrix![0.0; 1.0],
            c: dmatrix![k, 0.0],
            ts_s: None,
        }
    }

    #[test]
    fn phase_margin_of_k_over_s_s_plus_1_is_the_closed_form() {
        // |L(jω)| = 1 at ω_c² = (√(1 + 4k²) − 1)/2; PM = 90° − atan(ω_c); no phase crossover.
        let k = 2.0;
        let m = siso_margins(&integrator_lag(k));
        let wc = ((1.0 + 4.0 * k * k).sqrt() - 1.0) / 2.0;
        let wc = wc.sqrt();
        let pm = 90.0 - wc.atan().to_degrees();
        assert_eq!(m.gain_crossovers.len(), 1);
        assert!(
            (m.gain_crossovers[0][0] - wc).abs() < 1e-10 * wc,
            "{:?}",
            m.gain_crossovers
        );
        assert!((m.phase_margin_deg.unwrap() - pm).abs() < 1e-9);
        assert!((m.delay_margin_s.unwrap() - pm.to_radians() / wc).abs() < 1e-10);
        assert_eq!(m.gain_margin_upper, None);
    }

    #[test]
    fn gain_margin_of_three_lags_is_the_closed_form() {
        // L = k/(s+1)³: phase −180° at ω = √3, |L| = k/8 there: GM = 8/k.
        let k = 2.0;
        let l = LoopSystem {
            a: dmatrix![-1.0, 1.0, 0.0; 0.0, -1.0, 1.0; 0.0, 0.0, -1.0],
            b: dmatrix![0.0; 0.0; 1.0],
            c: dmatrix![k, 0.0, 0.0],
            ts_s: None,
        };
        let m = siso_margins(&l);
        assert!(
            (m.gain_margin_upper.unwrap() - 4.0).abs() < 1e-9,
            "{:?}",
            m.phase_crossovers
        );
        assert!((m.phase_crossovers[0][0] - 3f64.sqrt()).abs() < 1e-9);
        // the uniform margin of a one-input loop is the same number, by eigenvalues
        let u = uniform_margins(&l).unwrap();
        assert!((u.gain_margin_upper.unwrap() - 4.0).abs() < 1e-9);
        assert!((u.phase_margin_deg.unwrap() - m.phase_margin_deg.unwrap()).abs() < 1e-7);
        assert!((u.disk_margin - m.disk_margin).abs() < 1e-7);
    }

    #[test]
    fn a_delay_of_the_margin_destabilizes_a_sampled_loop() {
        // x' = u with u = −x sampled at 0.1 s: L(z) = Ts/(z − 1), closed-loop pole 1 − Ts.
        let l = LoopSystem {
            a: dmatrix![1.0],
            b: dmatrix![0.1],
            c: dmatrix![1.0],
            ts_s: Some(0.1),
        };
        let m = siso_margins(&l);
        // 1 + k L = 0 at z = −1: k Ts = 2 → GM = 20
        assert!(
            (m.gain_margin_upper.unwrap() - 20.0).abs() < 1e-8,
            "{:?}",
            m.phase_crossovers
        );
        let cl = l.closed_loop().unwrap();
        assert!((cl.stability_measure - 0.9).abs() < 1e-12);
    }

    #[test]
    fn mu_of_diagonal_and_rank_one_matrices_is_the_closed_form() {
        // diagonal: μ = max |m_ii|; rank one a bᴴ with scalar complex blocks: μ = Σ |a_i| |b_i|
        let c = |re: f64, im: f64| Complex::new(re, im);
        let d = DMatrix::from_diagonal(&nalgebra::DVector::from_vec(vec![
            c(0.3, 0.4),
            c(-1.2, 0.1),
            c(0.0, 0.7),
        ]));
        assert!((mu_upper_bound(&d) - c(-1.2, 0.1).norm()).abs() < 1e-12);
        let a = nalgebra::DVector::from_vec(vec![c(1.0, 0.5), c(-0.3, 2.0), c(0.2, -0.1), c(0.8, 0.0)]);
        let b = nalgebra::DVector::from_vec(vec![c(0.4, 0.0), c(1.0, -1.0), c(-2.0, 0.3), c(0.1, 0.2)]);
        let m = &a * b.adjoint();
        let expect: f64 = a.iter().zip(b.iter()).map(|(x, y)| x.norm() * y.norm()).sum();
        let mu = mu_upper_bound(&m);
        assert!((mu - expect).abs() < 1e-9 * expect, "μ {mu}, closed form {expect}");
        // and it is below σ̄ (the unstructured bound)
        let sv = m.clone().singular_values().max();
        assert!(mu < sv);
    }

    #[test]
    fn sampled_latency_gives_the_closed_form_characteristic_polynomial() {
        // x' = Σ 0.25 u_i, u_i = −x: x' = −x(t − τ_d). Sampled at Ts with τ_d = d Ts + l:
        // d = 0: x⁺ = x − (Ts − l) x_k − l x_{k−1}: z² − (1 − Ts + l) z + l = 0;
        // d = 1, l = 0: x⁺ = x − Ts x_{k−1}: z² − z + Ts = 0.
        let ts = 0.1;
        let fb = Feedback {
            k: DMatrix::from_element(4, 1, 1.0),
            select: vec![0],
            motor: None,
        };
        for (latency, c1, c0) in [(0.03, -(1.0 - ts + 0.03), 0.03), (0.1, -1.0, ts)] {
            let plant = PlantAsFlown {
                a: DMatrix::zeros(1, 1),
                b: DMatrix::from_element(1, 4, 0.25),
                latency_s: latency,
            };
            let l = plant.sampled_loop(&fb, ts).unwrap();
            let eig = checks::eigenvalues(&l.closed_loop_matrix(1.0)).unwrap();
            // roots of z² + c1 z + c0 (plus zeros of the unused command slots)
            let disc = Complex::new(c1 * c1 - 4.0 * c0, 0.0).sqrt();
            for r in [(-c1 + disc) / 2.0, (-c1 - disc) / 2.0] {
                assert!(
                    eig.iter().any(|e| (e - r).norm() < 1e-12),
                    "{latency}: {r} not in {eig:?}"
                );
            }
        }
        let bad = PlantAsFlown {
            a: DMatrix::zeros(1, 1),
            b: DMatrix::from_element(1, 4, 0.25),
            latency_s: f64::NAN,
        };
        let e = bad.sampled_loop(&fb, ts).unwrap_err().to_string();
        assert!(e.contains("latency_s"), "{e}");
    }
}
