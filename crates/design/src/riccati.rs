//! Algebraic Riccati equations, continuous (CARE) and discrete (DARE), of any
//! size, by the structure-preserving doubling algorithm (SDA).
//!
//! ```text
//! CARE:  Aᵀ X + X A − X B R⁻¹ Bᵀ X + Q = 0
//! DARE:  Aᵀ X A − X − Aᵀ X B (R + Bᵀ X B)⁻¹ Bᵀ X A + Q = 0
//! ```
//!
//! Both solvers return the stabilizing solution `X = Xᵀ ≥ 0` with the
//! Frobenius norm of the residual of the equation above, evaluated at the
//! returned `X` (the same formulas as the scipy fixtures).
//!
//! # Algorithms
//!
//! * **DARE** — SDA of E. K.-W. Chu, H.-Y. Fan, W.-W. Lin and C.-S. Wang,
//!   "Structure-preserving algorithms for periodic discrete-time algebraic
//!   Riccati equations", *Int. J. Control* 77(8):767–788, 2004. With
//!   `G = B R⁻¹ Bᵀ`, start from `A₀ = A, G₀ = G, H₀ = Q` and iterate
//!   ```text
//!   W     = I + G_k H_k
//!   A_k+1 = A_k W⁻¹ A_k
//!   G_k+1 = G_k + A_k W⁻¹ G_k A_kᵀ
//!   H_k+1 = H_k + A_kᵀ H_k W⁻¹ A_k
//!   ```
//!   `H_k → X` quadratically, the error shrinking like `ρ(A − B K)^(2^k)`.
//!   `G_k, H_k` stay symmetric positive semidefinite, so `W` is never singular.
//! * **CARE** — SDA of E. K.-W. Chu, H.-Y. Fan and W.-W. Lin, "A
//!   structure-preserving doubling algorithm for continuous-time algebraic
//!   Riccati equations", *Linear Algebra Appl.* 396:55–80, 2005. A Cayley
//!   transform with a shift γ > 0 maps the Hamiltonian's stable eigenvalues λ to
//!   `(λ + γ)/(λ − γ)`, inside the unit disk, and brings the CARE to the form above:
//!   ```text
//!   A_γ = A − γI,  W_γ = A_γᵀ + Q A_γ⁻¹ G
//!   A₀ = I + 2γ W_γ⁻ᵀ,  G₀ = 2γ A_γ⁻¹ G W_γ⁻¹,  H₀ = 2γ W_γ⁻¹ Q A_γ⁻¹
//!   ```
//!   (`A₀ = I + 2γ V_γ⁻¹` with `V_γ = A_γ + G A_γ⁻ᵀ Q = W_γᵀ`), then the same doubling.
//!   See also T.-M. Huang, R.-C. Li and W.-W. Lin, *Structure-Preserving
//!   Doubling Algorithms for Nonlinear Matrix Equations*, SIAM 2018.
//!
//! A second, independent CARE solver, [`care_sign`], uses the **matrix sign
//! function** of the Hamiltonian (Newton iteration with determinant scaling:
//! R. Byers, "Solving the algebraic Riccati equation with the matrix sign
//! function", *Linear Algebra Appl.* 85:267–279, 1987; J. D. Gardiner and A. J.
//! Laub, "A generalization of the matrix-sign-function solution for algebraic
//! Riccati equations", *Int. J. Control* 44(3):823–832, 1986). It works on
//! 2n x 2n matrices, so it is slower; the tests use it to cross-check the doubling.
//!
//! An optional **Newton refinement** step follows (Kleinman 1968 for the CARE,
//! Hewer 1971 for the DARE): the correction `ΔX` solves the Lyapunov (Stein)
//! equation of the closed loop with the residual as right-hand side, itself by
//! doubling (squared Smith iteration, after a Cayley transform for the
//! Lyapunov case). It is kept only when it lowers the residual.
//!
//! The solvers check their input first (shapes, finiteness, symmetric
//! positive semidefinite Q, symmetric positive definite R, stabilizability of
//! (A, B) and detectability of (A, Q^½) by the PBH test): each failure is its
//! own [`DesignError`] variant.

use crate::checks::{self, Time};
use crate::error::{DesignError, Result};
use nalgebra::allocator::Allocator;
use nalgebra::{Const, DMatrix, DefaultAllocator, Dim, DimMin, Dyn, OMatrix};

/// Knobs of the Riccati solvers.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RiccatiOptions {
    /// Stop the doubling when `‖H_k+1 − H_k‖₁ ≤ tol · ‖H_k+1‖₁`. Default 1e-14.
    pub tol: f64,
    /// Iteration cap of the doubling (and of each refinement's inner doubling);
    /// reaching it is [`DesignError::NoConvergence`]. Default 100 (SDA converges
    /// quadratically: 10–20 iterations are typical).
    pub max_iter: usize,
    /// Newton refinement steps after the doubling (each kept only if it lowers
    /// the residual). Default 1.
    pub refine_steps: usize,
    /// Cayley shift γ > 0 of the CARE solver; `None` picks it from the data
    /// (see [`care_shift`]).
    pub cayley_shift: Option<f64>,
}

impl Default for RiccatiOptions {
    fn default() -> Self {
        Self {
            tol: 1e-14,
            max_iter: 100,
            refine_steps: 1,
            cayley_shift: None,
        }
    }
}

/// The stabilizing solution of a Riccati equation.
#[derive(Clone, Debug, PartialEq)]
pub struct RiccatiSolution {
    /// The solution `X = Xᵀ ≥ 0`, exactly symmetric (symmetrized after the last step).
    pub x: DMatrix<f64>,
    /// Frobenius norm of the residual of the equation at `x`.
    pub residual: f64,
    /// Doubling iterations used.
    pub iterations: usize,
    /// Newton refinement steps kept.
    pub refinements: usize,
}

/// Check the shapes and the weights of a Riccati problem; returns (n, m).
fn check_problem(a: &DMatrix<f64>, b: &DMatrix<f64>, q: &DMatrix<f64>, r: &DMatrix<f64>) -> Result<(usize, usize)> {
    let (n, m) = checks::check_system(a, b)?;
    checks::check_state_weight("Q", q, n)?;
    checks::check_input_weight("R", r, m)?;
    Ok((n, m))
}

/// `B R⁻¹ Bᵀ`, symmetric positive semidefinite by construction (`R = L Lᵀ`,
/// `G = (B L⁻ᵀ)(B L⁻ᵀ)ᵀ`).
/// The input checks every solver makes (shapes, symmetry and definiteness, stabilizability of
/// `(A, B)`, detectability of `(Q, A)` for `time`), then `G = B R⁻¹ Bᵀ`.
fn checked_gain(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    time: Time,
) -> Result<DMatrix<f64>> {
    check_problem(a, b, q, r)?;
    let eig_a = checks::eigenvalues(a)?;
    checks::check_stabilizable_with(a, &eig_a, b, time)?;
    checks::check_detectable_with(a, &eig_a, q, time)?;
    gain_matrix(b, r)
}

/// Up to `steps` Newton refinements of a Riccati solution `x` with residual matrix `res`: each
/// `step(x, res)` proposes a correction ΔX, `residual(x)` gives the residual matrix of a
/// candidate (`None`: not defined there); a correction is kept only while it lowers `‖Res‖`.
/// Returns the refined solution, its residual norm and the number of corrections kept.
fn refine(
    mut x: DMatrix<f64>,
    mut res: DMatrix<f64>,
    steps: usize,
    step: impl Fn(&DMatrix<f64>, &DMatrix<f64>) -> Option<DMatrix<f64>>,
    residual: impl Fn(&DMatrix<f64>) -> Option<DMatrix<f64>>,
) -> (DMatrix<f64>, f64, usize) {
    let mut norm = res.norm();
    let mut kept = 0;
    for _ in 0..steps {
        let Some(dx) = step(&x, &res) else { break };
        let x_new = &x + dx;
        let Some(res_new) = residual(&x_new) else { break };
        let n_new = res_new.norm();
        if n_new < norm {
            x = x_new;
            res = res_new;
            norm = n_new;
            kept += 1;
        } else {
            break;
        }
    }
    (x, norm, kept)
}

fn gain_matrix(b: &DMatrix<f64>, r: &DMatrix<f64>) -> Result<DMatrix<f64>> {
    let l = r.clone().cholesky().ok_or(DesignError::NotPositiveDefinite {
        matrix: "R",
        min_eigenvalue: f64::NAN,
    })?;
    // Solve L Y = Bᵀ: Y = L⁻¹ Bᵀ, then G = Yᵀ Y.
    let y = l
        .l_dirty()
        .solve_lower_triangular(&b.transpose())
        .ok_or(DesignError::Singular {
            what: "the Cholesky factor of R",
        })?;
    Ok(y.tr_mul(&y))
}

fn one_norm_g<D: Dim>(m: &OMatrix<f64, D, D>) -> f64
where
    DefaultAllocator: Allocator<D, D>,
{
    (0..m.ncols())
        .map(|j| m.column(j).iter().map(|x| x.abs()).sum::<f64>())
        .fold(0.0, f64::max)
}

/// `M ← (M + Mᵀ)/2`, so that `M` is exactly symmetric (any size: `DMatrix` is `OMatrix<_, Dyn, Dyn>`).
fn symmetrize<D: Dim>(m: &mut OMatrix<f64, D, D>)
where
    DefaultAllocator: Allocator<D, D>,
{
    let n = m.nrows();
    for i in 0..n {
        for j in (i + 1)..n {
            let v = 0.5 * (m[(i, j)] + m[(j, i)]);
            m[(i, j)] = v;
            m[(j, i)] = v;
        }
    }
}

fn to_dim<D: Dim>(m: &DMatrix<f64>) -> OMatrix<f64, D, D>
where
    DefaultAllocator: Allocator<D, D>,
{
    let d = D::from_usize(m.nrows());
    OMatrix::<f64, D, D>::from_fn_generic(d, d, |i, j| m[(i, j)])
}

fn to_dyn<D: Dim>(m: &OMatrix<f64, D, D>) -> DMatrix<f64>
where
    DefaultAllocator: Allocator<D, D>,
{
    DMatrix::from_fn(m.nrows(), m.ncols(), |i, j| m[(i, j)])
}

/// Run `$f::<D>(args)` with `D = Const<n>` for n ≤ 12 (stack matrices, about
/// twice as fast at these sizes) and `D = Dyn` beyond.
macro_rules! by_size {
    ($n:expr, $f:ident($($arg:expr),*)) => {
        match $n {
            1 => $f::<Const<1>>($($arg),*),
            2 => $f::<Const<2>>($($arg),*),
            3 => $f::<Const<3>>($($arg),*),
            4 => $f::<Const<4>>($($arg),*),
            5 => $f::<Const<5>>($($arg),*),
            6 => $f::<Const<6>>($($arg),*),
            7 => $f::<Const<7>>($($arg),*),
            8 => $f::<Const<8>>($($arg),*),
            9 => $f::<Const<9>>($($arg),*),
            10 => $f::<Const<10>>($($arg),*),
            11 => $f::<Const<11>>($($arg),*),
            12 => $f::<Const<12>>($($arg),*),
            _ => $f::<Dyn>($($arg),*),
        }
    };
}

/// The doubling iteration shared by both equations (module docs).
fn doubling(
    a0: &DMatrix<f64>,
    g0: &DMatrix<f64>,
    h0: &DMatrix<f64>,
    opts: &RiccatiOptions,
    algorithm: &'static str,
) -> Result<(DMatrix<f64>, usize)> {
    by_size!(a0.nrows(), doubling_sized(a0, g0, h0, opts, algorithm))
}

fn doubling_sized<D>(
    a0: &DMatrix<f64>,
    g0: &DMatrix<f64>,
    h0: &DMatrix<f64>,
    opts: &RiccatiOptions,
    algorithm: &'static str,
) -> Result<(DMatrix<f64>, usize)>
where
    D: DimMin<D, Output = D>,
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    let mut ak: OMatrix<f64, D, D> = to_dim(a0);
    let mut gk: OMatrix<f64, D, D> = to_dim(g0);
    let mut hk: OMatrix<f64, D, D> = to_dim(h0);
    let d = D::from_usize(a0.nrows());
    let id = OMatrix::<f64, D, D>::identity_generic(d, d);
    let mut last_change = f64::NAN;
    for k in 1..=opts.max_iter {
        let w = &id + &gk * &hk;
        let lu = w.lu();
        let singular = DesignError::Singular {
            what: "I + G_k H_k of the doubling",
        };
        let winv_a = lu.solve(&ak).ok_or(singular.clone())?;
        let winv_g = lu.solve(&gk).ok_or(singular)?;
        let a_next = &ak * &winv_a;
        let mut g_next = &gk + &ak * winv_g * ak.transpose();
        let mut h_next = &hk + ak.transpose() * (&hk * &winv_a);
        symmetrize(&mut g_next);
        symmetrize(&mut h_next);
        if !h_next.iter().all(|v| v.is_finite()) {
            return Err(DesignError::NoConvergence {
                algorithm,
                iterations: k,
                last_change: f64::NAN,
            });
        }
        let change = one_norm_g(&(&h_next - &hk));
        let size = one_norm_g(&h_next);
        last_change = change / size.max(f64::MIN_POSITIVE);
        ak = a_next;
        gk = g_next;
        hk = h_next;
        if change <= opts.tol * size {
            return Ok((to_dyn(&hk), k));
        }
    }
    Err(DesignError::NoConvergence {
        algorithm,
        iterations: opts.max_iter,
        last_change,
    })
}

/// Solve the Stein equation `X = Mᵀ X M + S` for a Schur-stable `M` by
/// squared Smith doubling: `X = Σ (Mᵀ)^k S M^k`.
fn stein(m: &DMatrix<f64>, s: &DMatrix<f64>, opts: &RiccatiOptions) -> Option<DMatrix<f64>> {
    by_size!(m.nrows(), stein_sized(m, s, opts))
}

fn stein_sized<D>(m0: &DMatrix<f64>, s0: &DMatrix<f64>, opts: &RiccatiOptions) -> Option<DMatrix<f64>>
where
    D: Dim,
    DefaultAllocator: Allocator<D, D>,
{
    let mut m: OMatrix<f64, D, D> = to_dim(m0);
    let mut s: OMatrix<f64, D, D> = to_dim(s0);
    for _ in 0..opts.max_iter {
        let inc = m.transpose() * &s * &m;
        let change = one_norm_g(&inc);
        s += inc;
        if change <= opts.tol * one_norm_g(&s).max(f64::MIN_POSITIVE) {
            symmetrize(&mut s);
            return Some(to_dyn(&s));
        }
        m = &m * &m;
        if !m.iter().all(|v| v.is_finite()) {
            return None;
        }
    }
    None
}

/// CARE residual `Aᵀ X + X A − X G X + Q` with `G = B R⁻¹ Bᵀ`.
fn care_residual_matrix(a: &DMatrix<f64>, g: &DMatrix<f64>, q: &DMatrix<f64>, x: &DMatrix<f64>) -> DMatrix<f64> {
    let xa = x * a;
    let mut res = xa.transpose() + xa - x * g * x + q;
    symmetrize(&mut res);
    res
}

/// Frobenius norm of the CARE residual `Aᵀ X + X A − X B R⁻¹ Bᵀ X + Q` (any X).
pub fn care_residual(a: &DMatrix<f64>, b: &DMatrix<f64>, q: &DMatrix<f64>, r: &DMatrix<f64>, x: &DMatrix<f64>) -> f64 {
    match gain_matrix(b, r) {
        Ok(g) => care_residual_matrix(a, &g, q, x).norm(),
        Err(_) => f64::NAN,
    }
}

/// DARE residual `Aᵀ X A − X − Aᵀ X B (R + Bᵀ X B)⁻¹ Bᵀ X A + Q`.
fn dare_residual_matrix(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    x: &DMatrix<f64>,
) -> Option<DMatrix<f64>> {
    let xa = x * a;
    let bxa = b.transpose() * &xa;
    let s = r + b.transpose() * x * b;
    let k = s.cholesky()?.solve(&bxa);
    let mut res = a.transpose() * &xa - x - bxa.transpose() * k + q;
    symmetrize(&mut res);
    Some(res)
}

/// Frobenius norm of the DARE residual `Aᵀ X A − X − Aᵀ X B (R + Bᵀ X B)⁻¹ Bᵀ X A + Q` (any X).
pub fn dare_residual(a: &DMatrix<f64>, b: &DMatrix<f64>, q: &DMatrix<f64>, r: &DMatrix<f64>, x: &DMatrix<f64>) -> f64 {
    dare_residual_matrix(a, b, q, r, x).map_or(f64::NAN, |m| m.norm())
}

/// The Cayley shift γ of the CARE solver when none is given: a tenth of
/// `‖A‖_F + √(‖G‖_F ‖Q‖_F)`, a bound on the moduli of the Hamiltonian's
/// eigenvalues (the doubling's rate depends on γ only logarithmically:
/// eigenvalue λ converges like |(λ + γ)/(λ − γ)|^(2^k)); 1 for a zero problem.
pub fn care_shift(a: &DMatrix<f64>, g: &DMatrix<f64>, q: &DMatrix<f64>) -> f64 {
    let upper = a.norm() + (g.norm() * q.norm()).sqrt();
    if upper > 0.0 && upper.is_finite() {
        upper / 10.0
    } else {
        1.0
    }
}

/// Solve the CARE `Aᵀ X + X A − X B R⁻¹ Bᵀ X + Q = 0` for its stabilizing solution
/// (SDA after a Cayley transform; module docs).
///
/// # Errors
/// Shapes ([`DesignError::DimensionMismatch`]), NaN/inf, Q not symmetric PSD,
/// R not symmetric PD, (A, B) not stabilizable, (A, Q^½) not detectable, no
/// convergence within `opts.max_iter`: each its own variant.
///
/// # Example
/// ```
/// use nalgebra::dmatrix;
/// use hoverlab_design::riccati::{care, RiccatiOptions};
/// // Double integrator, Q = I, R = 1: X = [[√3, 1], [1, √3]].
/// let a = dmatrix![0.0, 1.0; 0.0, 0.0];
/// let b = dmatrix![0.0; 1.0];
/// let sol = care(&a, &b, &nalgebra::DMatrix::identity(2, 2), &dmatrix![1.0], &RiccatiOptions::default()).unwrap();
/// let s3 = 3f64.sqrt();
/// assert!((sol.x[(0, 0)] - s3).abs() < 1e-12 && (sol.x[(0, 1)] - 1.0).abs() < 1e-12);
/// assert!(sol.residual < 1e-12);
/// ```
pub fn care(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    opts: &RiccatiOptions,
) -> Result<RiccatiSolution> {
    let g = checked_gain(a, b, q, r, Time::Continuous)?;
    care_with_gain(a, &g, q, opts)
}

/// The CARE solver on `G = B R⁻¹ Bᵀ` directly, without the input checks.
pub(crate) fn care_with_gain(
    a: &DMatrix<f64>,
    g: &DMatrix<f64>,
    q: &DMatrix<f64>,
    opts: &RiccatiOptions,
) -> Result<RiccatiSolution> {
    let n = a.nrows();
    let id = DMatrix::<f64>::identity(n, n);
    let gamma = match opts.cayley_shift {
        Some(s) if s.is_finite() && s > 0.0 => s,
        _ => care_shift(a, g, q),
    };
    // Cayley transform (Chu, Fan, Lin 2005).
    let a_gamma = a - &id * gamma;
    let a_gamma_lu = a_gamma.clone().lu();
    let ag_inv_g = a_gamma_lu.solve(g).ok_or(DesignError::Singular {
        what: "A − γI of the Cayley transform",
    })?;
    let w_gamma = a_gamma.transpose() + q * &ag_inv_g;
    let w_lu = w_gamma.clone().lu();
    // A₀ = I + 2γ W_γ⁻ᵀ; G₀ = 2γ A_γ⁻¹ G W_γ⁻¹; H₀ = 2γ W_γ⁻¹ Q A_γ⁻¹.
    let w_inv = w_lu.try_inverse().ok_or(DesignError::Singular {
        what: "W_γ = A_γᵀ + Q A_γ⁻¹ G of the Cayley transform",
    })?;
    let a_gamma_inv = a_gamma_lu.try_inverse().ok_or(DesignError::Singular {
        what: "A − γI of the Cayley transform",
    })?;
    let a0 = &id + w_inv.transpose() * (2.0 * gamma);
    let mut g0 = ag_inv_g * &w_inv * (2.0 * gamma);
    let mut h0 = &w_inv * q * &a_gamma_inv * (2.0 * gamma);
    symmetrize(&mut g0);
    symmetrize(&mut h0);
    let (x, iterations) = doubling(&a0, &g0, &h0, opts, "SDA (CARE)")?;
    let res = care_residual_matrix(a, g, q, &x);
    // Kleinman: (A − G X)ᵀ ΔX + ΔX (A − G X) = −Res(X). Cayley with γ:
    // ΔX = Mᵀ ΔX M + 2γ Uᵀ Res U, M = (A_c − γI)⁻¹(A_c + γI), U = (A_c − γI)⁻¹.
    let kleinman = |x: &DMatrix<f64>, res: &DMatrix<f64>| {
        let ac = a - g * x;
        let u = (&ac - &id * gamma).try_inverse()?;
        let m = &u * (&ac + &id * gamma);
        stein(&m, &(u.transpose() * res * &u * (2.0 * gamma)), opts)
    };
    let (x, residual, refinements) = refine(x, res, opts.refine_steps, kleinman, |x| {
        Some(care_residual_matrix(a, g, q, x))
    });
    Ok(RiccatiSolution {
        x,
        residual,
        iterations,
        refinements,
    })
}

/// Solve the DARE `Aᵀ X A − X − Aᵀ X B (R + Bᵀ X B)⁻¹ Bᵀ X A + Q = 0` for its
/// stabilizing solution (SDA; module docs).
///
/// # Errors
/// As [`care`], with stability meaning |λ| < 1.
///
/// # Example
/// ```
/// use nalgebra::dmatrix;
/// use hoverlab_design::riccati::{dare, RiccatiOptions};
/// // Scalar a = 2, b = 1, q = 1, r = 1: x² − 4x − 1 = 0, x = 2 + √5.
/// let sol = dare(&dmatrix![2.0], &dmatrix![1.0], &dmatrix![1.0], &dmatrix![1.0], &RiccatiOptions::default()).unwrap();
/// assert!((sol.x[(0, 0)] - (2.0 + 5f64.sqrt())).abs() < 1e-12);
/// ```
pub fn dare(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    opts: &RiccatiOptions,
) -> Result<RiccatiSolution> {
    let g = checked_gain(a, b, q, r, Time::Discrete)?;
    dare_with_gain(a, b, r, &g, q, opts)
}

/// The DARE solver without the input checks.
pub(crate) fn dare_with_gain(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    r: &DMatrix<f64>,
    g: &DMatrix<f64>,
    q: &DMatrix<f64>,
    opts: &RiccatiOptions,
) -> Result<RiccatiSolution> {
    let (x, iterations) = doubling(a, g, q, opts, "SDA (DARE)")?;
    let res = dare_residual_matrix(a, b, q, r, &x).ok_or(DesignError::Singular {
        what: "R + Bᵀ X B at the DARE solution",
    })?;
    // Hewer: ΔX = A_cᵀ ΔX A_c + Res(X), A_c = A − B (R + Bᵀ X B)⁻¹ Bᵀ X A.
    let hewer = |x: &DMatrix<f64>, res: &DMatrix<f64>| {
        let chol = (r + b.transpose() * x * b).cholesky()?;
        let ac = a - b * chol.solve(&(b.transpose() * x * a));
        stein(&ac, res, opts)
    };
    let (x, residual, refinements) = refine(x, res, opts.refine_steps, hewer, |x| {
        dare_residual_matrix(a, b, q, r, x)
    });
    Ok(RiccatiSolution {
        x,
        residual,
        iterations,
        refinements,
    })
}

/// Solve the CARE by the matrix sign function of the Hamiltonian
/// `H = [[A, −G], [−Q, −Aᵀ]]` (module docs), without refinement:
/// ```text
/// Z₀ = H,  Z_k+1 = (Z_k / c_k + c_k Z_k⁻¹) / 2,  c_k = |det Z_k|^(1/2n)   → W = sign(H)
/// [W₁₂; W₂₂ + I] X = −[W₁₁ + I; W₂₁]                                      (least squares, QR)
/// ```
/// Stops when `‖Z_k+1 − Z_k‖₁ ≤ √tol · ‖Z_k+1‖₁` (the iteration converges
/// quadratically, so the next step would be at `tol`) and takes one more step.
///
/// # Errors
/// As [`care`].
pub fn care_sign(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    opts: &RiccatiOptions,
) -> Result<RiccatiSolution> {
    let g = checked_gain(a, b, q, r, Time::Continuous)?;
    let n = a.nrows();
    let nn = 2 * n;
    let mut z = DMatrix::<f64>::zeros(nn, nn);
    z.view_mut((0, 0), (n, n)).copy_from(a);
    z.view_mut((0, n), (n, n)).copy_from(&(-&g));
    z.view_mut((n, 0), (n, n)).copy_from(&(-q));
    z.view_mut((n, n), (n, n)).copy_from(&(-a.transpose()));
    let mut iterations = 0;
    let mut converged = false;
    let mut last_change = f64::NAN;
    while iterations < opts.max_iter {
        iterations += 1;
        let lu = z.clone().lu();
        // log |det Z| from the LU diagonal, to scale without overflow.
        let u = lu.u();
        let log_det: f64 = (0..nn).map(|i| u[(i, i)].abs().ln()).sum();
        let Some(z_inv) = lu.try_inverse() else {
            return Err(DesignError::Singular {
                what: "an iterate of the sign function (the Hamiltonian has an eigenvalue on the imaginary axis)",
            });
        };
        let c = (log_det / nn as f64).exp();
        let z_next = (&z / c + z_inv * c) * 0.5;
        let change = one_norm_g(&(&z_next - &z));
        let size = one_norm_g(&z_next);
        last_change = change / size.max(f64::MIN_POSITIVE);
        z = z_next;
        if !z.iter().all(|v| v.is_finite()) {
            break;
        }
        if converged {
            break;
        }
        if change <= opts.tol.sqrt() * size {
            converged = true; // one more (unscaled-quality) step
        }
    }
    if !converged {
        return Err(DesignError::NoConvergence {
            algorithm: "matrix sign function (CARE)",
            iterations,
            last_change,
        });
    }
    let id = DMatrix::<f64>::identity(n, n);
    let mut lhs = DMatrix::<f64>::zeros(nn, n);
    lhs.view_mut((0, 0), (n, n)).copy_from(&z.view((0, n), (n, n)));
    lhs.view_mut((n, 0), (n, n)).copy_from(&(z.view((n, n), (n, n)) + &id));
    let mut rhs = DMatrix::<f64>::zeros(nn, n);
    rhs.view_mut((0, 0), (n, n))
        .copy_from(&(-(z.view((0, 0), (n, n)) + &id)));
    rhs.view_mut((n, 0), (n, n)).copy_from(&(-z.view((n, 0), (n, n))));
    let qr = lhs.qr();
    let mut x = qr
        .r()
        .solve_upper_triangular(&(qr.q().transpose() * rhs))
        .ok_or(DesignError::Singular {
            what: "[W12; W22 + I] of the sign-function solution",
        })?;
    symmetrize(&mut x);
    let residual = care_residual_matrix(a, &g, q, &x).norm();
    Ok(RiccatiSolution {
        x,
        residual,
        iterations,
        refinements: 0,
    })
}
