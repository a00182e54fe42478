//! Property tests of the Riccati solvers: random stabilizable, detectable
//! systems (n ≤ 12, m ≤ 4) give a small residual and a stable closed loop;
//! scalar systems match their closed forms.

use hoverlab_design::riccati::{RiccatiOptions, care, care_residual, care_shift, care_sign, dare, dare_residual};
use hoverlab_design::{dlqr, lqr};
use nalgebra::{DMatrix, dmatrix};
use proptest::prelude::*;
use proptest::test_runner::RngSeed;

/// A random problem: A with entries in [−2, 2]/√n (spectral radius ≲ 2), B in
/// [−1, 1], Q = MᵀM + 0.01 I, R = NᵀN + 0.1 I (positive definite, so with a
/// generic B, (A, B) is controllable and (A, Q^½) observable).
///
/// (Unscaled entries in [−2, 2] with one input and 12 states make discrete
/// problems with ‖P‖ ~ 1e12 and beyond, where the doubling loses digits: those
/// are out of this test's scope.)
fn problem() -> impl Strategy<Value = (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>, DMatrix<f64>)> {
    (1usize..=12, 1usize..=4).prop_flat_map(|(n, m)| {
        (
            proptest::collection::vec(-2.0f64..2.0, n * n),
            proptest::collection::vec(-1.0f64..1.0, n * m),
            proptest::collection::vec(-1.0f64..1.0, n * n),
            proptest::collection::vec(-1.0f64..1.0, m * m),
        )
            .prop_map(move |(a, b, qm, rm)| {
                let a = DMatrix::from_vec(n, n, a) / (n as f64).sqrt();
                let b = DMatrix::from_vec(n, m, b);
                let qm = DMatrix::from_vec(n, n, qm);
                let rm = DMatrix::from_vec(m, m, rm);
                let q = qm.transpose() * &qm + DMatrix::identity(n, n) * 0.01;
                let r = rm.transpose() * &rm + DMatrix::identity(m, m) * 0.1;
                (a, b, q, r)
            })
    })
}

/// ‖G‖ bound, G = B R⁻¹ Bᵀ.
fn g_norm(b: &DMatrix<f64>, r: &DMatrix<f64>) -> f64 {
    b.norm().powi(2) / r.symmetric_eigenvalues().min()
}

/// The residual is a sum of terms much larger than ‖Q‖ when ‖P‖ is large; its
/// rounding floor is ε times the largest. CARE terms: Q, AᵀP + PA, PGP.
/// (Seen over 2000 random cases: ≤ 3e-16 of this; the bound is 1e-13.)
fn care_tolerance(a: &DMatrix<f64>, b: &DMatrix<f64>, q: &DMatrix<f64>, r: &DMatrix<f64>, p: &DMatrix<f64>) -> f64 {
    1e-13 * (q.norm() + 2.0 * a.norm() * p.norm() + p.norm().powi(2) * g_norm(b, r))
}

/// DARE terms: Q, P, AᵀPA and AᵀPB(R + BᵀPB)⁻¹BᵀPA (≤ ‖A‖²‖P‖).
/// (Seen over 2000 random cases: ≤ 3e-14 of this; the bound is 1e-12.)
fn dare_tolerance(a: &DMatrix<f64>, q: &DMatrix<f64>, p: &DMatrix<f64>) -> f64 {
    1e-12 * (q.norm() + p.norm() * (1.0 + 2.0 * a.norm().powi(2)))
}

proptest! {
    // a fixed seed: the same cases on every run (the project's streams are all seeded)
    #![proptest_config(ProptestConfig {
        cases: 300,
        rng_seed: RngSeed::Fixed(20240607),
        ..ProptestConfig::default()
    })]

    #[test]
    fn random_care_has_small_residual_and_stable_closed_loop((a, b, q, r) in problem()) {
        let s = lqr(&a, &b, &q, &r).unwrap();
        let tol = care_tolerance(&a, &b, &q, &r, &s.p);
        prop_assert!(s.riccati_residual <= tol,
            "residual {:e} > {:e} (‖Q‖ = {:e}, ‖P‖ = {:e})", s.riccati_residual, tol, q.norm(), s.p.norm());
        prop_assert!(s.closed_loop_eigenvalues.iter().all(|l| l.re < 0.0));
        // P exactly symmetric (the solver symmetrizes its result), positive semidefinite.
        prop_assert!(s.p == s.p.transpose(), "P not exactly symmetric: {:e}", (&s.p - s.p.transpose()).amax());
        prop_assert!(s.p.symmetric_eigenvalues().min() >= -1e-9 * s.p.norm());
    }

    #[test]
    fn random_dare_has_small_residual_and_stable_closed_loop((a, b, q, r) in problem()) {
        let s = dlqr(&a, &b, &q, &r).unwrap();
        let tol = dare_tolerance(&a, &q, &s.p);
        prop_assert!(s.riccati_residual <= tol,
            "residual {:e} > {:e} (‖Q‖ = {:e}, ‖P‖ = {:e})", s.riccati_residual, tol, q.norm(), s.p.norm());
        prop_assert!(s.closed_loop_eigenvalues.iter().all(|l| l.norm() < 1.0));
        prop_assert!(s.p == s.p.transpose(), "P not exactly symmetric: {:e}", (&s.p - s.p.transpose()).amax());
        prop_assert!(s.p.symmetric_eigenvalues().min() >= -1e-9 * s.p.norm());
    }

    #[test]
    fn doubling_and_sign_function_agree_on_random_cares((a, b, q, r) in problem()) {
        // Two independent algorithms. A residual E moves X by about
        // E / (2 min |Re λ(A − BK)|) (the inverse of the closed loop's Lyapunov
        // operator; exact for a normal closed loop). E is at least the rounding
        // floor of the residual (`care_tolerance`) and at most the residuals seen,
        // so ten times that bounds their difference; a non-normal closed loop can
        // amplify more, so 1e-7 ‖P‖ is allowed too.
        let sda = lqr(&a, &b, &q, &r).unwrap();
        let sign = care_sign(&a, &b, &q, &r, &RiccatiOptions::default()).unwrap();
        prop_assert!(sign.x == sign.x.transpose(), "sign-function X not exactly symmetric");
        let min_re = sda.closed_loop_eigenvalues.iter().map(|l| l.re.abs()).fold(f64::INFINITY, f64::min);
        let e = (sda.riccati_residual + sign.residual).max(care_tolerance(&a, &b, &q, &r, &sda.p));
        let bound = (10.0 * e / (2.0 * min_re)).max(1e-7 * sda.p.amax());
        let d = (&sda.p - &sign.x).amax();
        prop_assert!(d <= bound, "SDA and sign function differ by {d:e} > {bound:e} (residuals {:e}, {:e}, max P {:e})",
            sda.riccati_residual, sign.residual, sda.p.amax());
    }

    #[test]
    fn scalar_care_matches_its_closed_form(
        a in -20.0f64..20.0, b in prop_oneof![-5.0f64..-0.1, 0.1f64..5.0],
        q in 0.01f64..10.0, r in 0.01f64..10.0,
    ) {
        // (b²/r) x² − 2 a x − q = 0, stabilizing root x = r (a + s) / b² = q / (s − a),
        // s = √(a² + b² q / r); the first form for a ≥ 0, the second for a < 0 (no cancellation).
        let s = (a * a + b * b * q / r).sqrt();
        let x = if a >= 0.0 { r * (a + s) / (b * b) } else { q / (s - a) };
        let s = care(&dmatrix![a], &dmatrix![b], &dmatrix![q], &dmatrix![r], &RiccatiOptions::default()).unwrap();
        prop_assert!((s.x[(0, 0)] - x).abs() <= 1e-11 * x, "{} vs {x}", s.x[(0, 0)]);
    }

    #[test]
    fn scalar_dare_matches_its_closed_form(
        a in -5.0f64..5.0, b in prop_oneof![-5.0f64..-0.1, 0.1f64..5.0],
        q in 0.01f64..10.0, r in 0.01f64..10.0,
    ) {
        // b² x² + β x − q r = 0 with β = r (1 − a²) − q b²; positive root, written without cancellation.
        let beta = r * (1.0 - a * a) - q * b * b;
        let disc = (beta * beta + 4.0 * b * b * q * r).sqrt();
        let x = if beta >= 0.0 { 2.0 * q * r / (beta + disc) } else { (disc - beta) / (2.0 * b * b) };
        let s = dare(&dmatrix![a], &dmatrix![b], &dmatrix![q], &dmatrix![r], &RiccatiOptions::default()).unwrap();
        prop_assert!((s.x[(0, 0)] - x).abs() <= 1e-11 * x, "{} vs {x}", s.x[(0, 0)]);
    }
}

/// The residual functions against the scalar equations written out: the CARE's
/// `2aX − X²b²/r + q`, zero at `X = r(a + √(a² + b²q/r))/b²`, and the DARE's
/// `a²X − X − a²X²b²/(r + b²X) + q`, zero at `X = 2 + √5` for `a = 2, b = q = r = 1`.
#[test]
fn the_residuals_are_the_scalar_equations() {
    let (a, b, q, r) = (-0.7, 1.3, 2.0, 0.5);
    let m = |v: f64| dmatrix![v];
    for x in [0.0, 0.4, 3.0] {
        let written = 2.0 * a * x - x * x * b * b / r + q;
        let got = care_residual(&m(a), &m(b), &m(q), &m(r), &m(x));
        assert!(
            (got - written.abs()).abs() < 1e-14,
            "CARE at X = {x}: {got} against |{written}|"
        );
    }
    let x_star = r * (a + (a * a + b * b * q / r).sqrt()) / (b * b);
    assert!(care_residual(&m(a), &m(b), &m(q), &m(r), &m(x_star)) < 1e-14);
    for x in [0.0, 1.0, 5.0] {
        let written = 4.0 * x - x - 4.0 * x * x / (1.0 + x) + 1.0;
        let got = dare_residual(&m(2.0), &m(1.0), &m(1.0), &m(1.0), &m(x));
        assert!(
            (got - f64::abs(written)).abs() < 1e-13,
            "DARE at X = {x}: {got} against |{written}|"
        );
    }
    assert!(dare_residual(&m(2.0), &m(1.0), &m(1.0), &m(1.0), &m(2.0 + 5f64.sqrt())) < 1e-13);
}

/// The Cayley shift is the documented `(‖A‖_F + √(‖G‖_F ‖Q‖_F))/10`, and 1 for a zero or
/// non-finite problem; a shift given in the options is used when it is finite and positive
/// (one far from the Hamiltonian's eigenvalues `±2` of this problem costs iterations, since an
/// eigenvalue λ converges like `|(λ + γ)/(λ − γ)|^(2^k)`) and replaced by the default otherwise.
#[test]
fn the_cayley_shift_is_the_documented_one_and_a_given_shift_is_used_when_valid() {
    // A = 3, G = 4, Q = 1: (3 + √4)/10
    assert!((care_shift(&dmatrix![3.0], &dmatrix![4.0], &dmatrix![1.0]) - 0.5).abs() < 1e-15);
    let zero = dmatrix![0.0];
    assert_eq!(care_shift(&zero, &zero, &zero), 1.0);
    assert_eq!(care_shift(&dmatrix![f64::INFINITY], &zero, &zero), 1.0);
    // the scalar CARE a = 0, b = 1, q = 4, r = 1: X = 2, Hamiltonian eigenvalues ±2
    let (a, b, q, r) = (dmatrix![0.0], dmatrix![1.0], dmatrix![4.0], dmatrix![1.0]);
    let with = |shift: Option<f64>| {
        care(
            &a,
            &b,
            &q,
            &r,
            &RiccatiOptions {
                cayley_shift: shift,
                refine_steps: 0,
                ..RiccatiOptions::default()
            },
        )
    };
    let default = with(None).unwrap();
    assert!((default.x[(0, 0)] - 2.0).abs() < 1e-12);
    let far = with(Some(2000.0)).unwrap();
    assert!((far.x[(0, 0)] - 2.0).abs() < 1e-9, "{}", far.x);
    assert!(
        far.iterations > default.iterations + 2,
        "a shift of 2000 took {} iterations, the default {}",
        far.iterations,
        default.iterations
    );
    for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let s = with(Some(bad)).unwrap();
        assert_eq!(
            (s.x.clone(), s.iterations),
            (default.x.clone(), default.iterations),
            "shift {bad}"
        );
    }
}

#[test]
fn double_integrator_with_position_weight_only_is_detectable_and_solved() {
    // Q = diag(1, 0) weights position only; velocity is seen through A: detectable.
    let a = dmatrix![0.0, 1.0; 0.0, 0.0];
    let b = dmatrix![0.0; 1.0];
    let s = lqr(&a, &b, &dmatrix![1.0, 0.0; 0.0, 0.0], &dmatrix![1.0]).unwrap();
    // Closed form: P = [[√2, 1], [1, √2]], K = [1, √2].
    let s2 = 2f64.sqrt();
    assert!((&s.p - dmatrix![s2, 1.0; 1.0, s2]).norm() < 1e-12, "{}", s.p);
    assert!((&s.k - dmatrix![1.0, s2]).norm() < 1e-12);
}

#[test]
fn an_uncontrollable_stable_mode_is_fine() {
    // Stabilizable, not controllable: the −1 mode is untouched by B.
    let a = dmatrix![-1.0, 0.0; 0.0, 1.0];
    let b = dmatrix![0.0; 1.0];
    let s = lqr(&a, &b, &DMatrix::identity(2, 2), &dmatrix![1.0]).unwrap();
    assert!(s.closed_loop_eigenvalues.iter().all(|l| l.re < 0.0));
    // Closed forms: P11 from −2 p11 + 1 = 0, P22 = 1 + √2.
    assert!((s.p[(0, 0)] - 0.5).abs() < 1e-12 && (s.p[(1, 1)] - (1.0 + 2f64.sqrt())).abs() < 1e-12);
    let sd = dlqr(
        &dmatrix![0.5, 0.0; 0.0, 2.0],
        &b,
        &DMatrix::identity(2, 2),
        &dmatrix![1.0],
    )
    .unwrap();
    assert!(sd.closed_loop_eigenvalues.iter().all(|l| l.norm() < 1.0));
    // p11 = 0.25 p11 + 1.
    assert!((sd.p[(0, 0)] - 4.0 / 3.0).abs() < 1e-12);
}

#[test]
fn refinement_is_not_needed_for_the_papers_problems_but_never_hurts() {
    let a = hoverlab_design::paper::a12(9.81);
    let b = hoverlab_design::paper::b12();
    let w = hoverlab_design::paper::ControllerConfig::default().lqr12;
    let plain = RiccatiOptions {
        refine_steps: 0,
        ..Default::default()
    };
    let s0 = care(&a, &b, &w.q, &w.r, &plain).unwrap();
    let s1 = care(&a, &b, &w.q, &w.r, &RiccatiOptions::default()).unwrap();
    assert!(s1.residual <= s0.residual);
    assert!((&s0.x - &s1.x).amax() <= 1e-11 * s1.x.amax());
}

/// Newton refinement (Kleinman for the CARE, Hewer for the DARE, each step a Stein equation)
/// repairs a doubling stopped early: with the doubling's tolerance at 0.3 its solution is
/// crude; eight refinement steps bring the residual to the rounding floor of the equation
/// (the DARE's Hewer steps converge quadratically and reach it: 1e-16 to 7e-12 against floors
/// of 2e-11 to 8e-11; a step with a wrong closed loop converges only linearly, to 1e-8), the
/// CARE's to the floor or a millionth of the unrefined residual, and the steps kept are counted.
#[test]
fn newton_refinement_repairs_a_doubling_stopped_early() {
    let mut seed = 20261222u64;
    let mut next = || {
        seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    };
    for case in 0..6 {
        let (n, m) = (3 + case, 1 + case % 3);
        let a = DMatrix::from_fn(n, n, |_, _| next()) / (n as f64).sqrt();
        let b = DMatrix::from_fn(n, m, |_, _| next());
        let qm = DMatrix::from_fn(n, n, |_, _| next());
        let q = qm.transpose() * &qm + DMatrix::identity(n, n) * 0.01;
        let r = DMatrix::identity(m, m);
        let crude = RiccatiOptions {
            tol: 0.3,
            refine_steps: 0,
            ..RiccatiOptions::default()
        };
        let refined = RiccatiOptions {
            refine_steps: 8,
            ..crude
        };
        // the discrete problem on the same data (A scaled by 0.9)
        let ad = &a * 0.9;
        for (kind, raw, fixed) in [
            (
                "care",
                care(&a, &b, &q, &r, &crude).unwrap(),
                care(&a, &b, &q, &r, &refined).unwrap(),
            ),
            (
                "dare",
                dare(&ad, &b, &q, &r, &crude).unwrap(),
                dare(&ad, &b, &q, &r, &refined).unwrap(),
            ),
        ] {
            let p = &fixed.x;
            let tol = if kind == "care" {
                care_tolerance(&a, &b, &q, &r, p)
            } else {
                dare_tolerance(&ad, &q, p)
            };
            println!(
                "case {case} {kind}: residual {:.2e} unrefined, {:.2e} after {} of 8 steps (floor {tol:.1e})",
                raw.residual, fixed.residual, fixed.refinements
            );
            assert!(
                (1..=8).contains(&fixed.refinements),
                "case {case} {kind}: {} refinements kept of 8",
                fixed.refinements
            );
            let bound = if kind == "dare" {
                tol
            } else {
                tol.max(1e-6 * raw.residual)
            };
            assert!(
                fixed.residual <= bound,
                "case {case} {kind}: refined residual {:e} (unrefined {:e}, floor {tol:e})",
                fixed.residual,
                raw.residual
            );
            assert!(
                raw.residual > 10.0 * fixed.residual,
                "case {case} {kind}: the crude solution was not crude"
            );
        }
    }
}
