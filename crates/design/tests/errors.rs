//! Every bad input is its own error variant, and its message names the matrix.

use hoverlab_design::paper::{self, ControllerConfig, DiscreteWeights, Weights};
use hoverlab_design::riccati::{RiccatiOptions, care, care_sign, dare};
use hoverlab_design::{DesignError, dlqr, lqr, zoh};
use nalgebra::{DMatrix, dmatrix};

fn id(n: usize) -> DMatrix<f64> {
    DMatrix::identity(n, n)
}

#[test]
fn mismatched_dimensions_name_the_matrix() {
    let a = id(3);
    let e = lqr(&a, &DMatrix::zeros(2, 1), &id(3), &id(1)).unwrap_err();
    assert!(matches!(e, DesignError::DimensionMismatch { matrix: "B", .. }), "{e}");
    let e = lqr(&a, &DMatrix::from_element(3, 1, 1.0), &id(2), &id(1)).unwrap_err();
    assert!(matches!(e, DesignError::DimensionMismatch { matrix: "Q", .. }), "{e}");
    assert!(e.to_string().contains("matrix Q is 2x2, expected 3x3"), "{e}");
    let e = dlqr(&a, &DMatrix::from_element(3, 1, 1.0), &id(3), &id(2)).unwrap_err();
    assert!(matches!(e, DesignError::DimensionMismatch { matrix: "R", .. }), "{e}");
    let e = lqr(&DMatrix::zeros(3, 2), &DMatrix::zeros(3, 1), &id(3), &id(1)).unwrap_err();
    assert!(matches!(e, DesignError::DimensionMismatch { matrix: "A", .. }), "{e}");
    let e = paper::design_lqr12(&id(8), &DMatrix::zeros(8, 4), &ControllerConfig::default().lqr12).unwrap_err();
    assert!(matches!(e, DesignError::DimensionMismatch { .. }), "{e}");
}

#[test]
fn q_must_be_symmetric_positive_semidefinite() {
    let a = dmatrix![0.0, 1.0; 0.0, 0.0];
    let b = dmatrix![0.0; 1.0];
    let e = lqr(&a, &b, &dmatrix![1.0, 0.5; 0.0, 1.0], &dmatrix![1.0]).unwrap_err();
    assert!(matches!(e, DesignError::NotSymmetric { matrix: "Q", .. }), "{e}");
    assert!(e.to_string().starts_with("matrix Q is not symmetric"), "{e}");
    let e = lqr(&a, &b, &dmatrix![1.0, 0.0; 0.0, -1e-3], &dmatrix![1.0]).unwrap_err();
    match &e {
        DesignError::NotPositiveSemidefinite {
            matrix: "Q",
            min_eigenvalue,
        } => {
            assert!((min_eigenvalue + 1e-3).abs() < 1e-12)
        }
        other => panic!("{other}"),
    }
    assert!(e.to_string().contains("Q is not positive semidefinite"), "{e}");
}

#[test]
fn r_must_be_symmetric_positive_definite() {
    let a = dmatrix![0.0, 1.0; 0.0, 0.0];
    let b = dmatrix![0.0, 0.0; 1.0, 1.0];
    let e = lqr(&a, &b, &id(2), &dmatrix![1.0, 0.0; 0.0, 0.0]).unwrap_err();
    assert!(matches!(e, DesignError::NotPositiveDefinite { matrix: "R", .. }), "{e}");
    assert!(e.to_string().contains("R is not positive definite"), "{e}");
    let e = dlqr(&a, &b, &id(2), &dmatrix![1.0, 0.2; 0.1, 1.0]).unwrap_err();
    assert!(matches!(e, DesignError::NotSymmetric { matrix: "R", .. }), "{e}");
    let e = dlqr(&a, &b, &id(2), &dmatrix![-1.0, 0.0; 0.0, 1.0]).unwrap_err();
    assert!(matches!(e, DesignError::NotPositiveDefinite { matrix: "R", .. }), "{e}");
}

#[test]
fn an_unreachable_unstable_mode_is_not_stabilizable() {
    // Continuous: eigenvalue +1 with B = 0 on it.
    let a = dmatrix![1.0, 0.0; 0.0, -1.0];
    let b = dmatrix![0.0; 1.0];
    let e = lqr(&a, &b, &id(2), &dmatrix![1.0]).unwrap_err();
    match &e {
        DesignError::NotStabilizable { re, which, .. } => {
            assert!((re - 1.0).abs() < 1e-12);
            assert_eq!(*which, "unstable");
        }
        other => panic!("{other}"),
    }
    assert!(e.to_string().contains("(A, B) is not stabilizable"), "{e}");
    // The paper's model with the yaw column of B removed: ψ (an integrator) cannot be reached.
    let mut b12 = paper::b12();
    b12.row_mut(5).fill(0.0);
    let e = lqr(
        &paper::a12(9.81),
        &b12,
        &ControllerConfig::default().lqr12.q,
        &(id(4) * 0.01),
    )
    .unwrap_err();
    assert!(
        matches!(
            e,
            DesignError::NotStabilizable {
                which: "on the stability boundary",
                ..
            }
        ),
        "{e}"
    );
    // Discrete: an oscillator on the unit circle, not reached.
    let ad = dmatrix![0.0, -1.0, 0.0; 1.0, 0.0, 0.0; 0.0, 0.0, 0.5];
    let bd = dmatrix![0.0; 0.0; 1.0];
    let e = dlqr(&ad, &bd, &id(3), &dmatrix![1.0]).unwrap_err();
    match &e {
        DesignError::NotStabilizable { im, .. } => assert!((im.abs() - 1.0).abs() < 1e-12),
        other => panic!("{other}"),
    }
}

#[test]
fn an_unweighted_unstable_mode_is_not_detectable() {
    // x' = x + u, q = 0: the unstable mode is not seen by Q.
    let e = care(
        &dmatrix![1.0],
        &dmatrix![1.0],
        &dmatrix![0.0],
        &dmatrix![1.0],
        &RiccatiOptions::default(),
    )
    .unwrap_err();
    assert!(matches!(e, DesignError::NotDetectable { .. }), "{e}");
    assert!(e.to_string().contains("(A, Q^1/2) is not detectable"), "{e}");
    // Discrete, double integrator with velocity weight only: position (|λ| = 1) unseen.
    let ad = dmatrix![1.0, 0.1; 0.0, 1.0];
    let bd = dmatrix![0.005; 0.1];
    let e = dlqr(&ad, &bd, &dmatrix![0.0, 0.0; 0.0, 1.0], &dmatrix![1.0]).unwrap_err();
    assert!(matches!(e, DesignError::NotDetectable { .. }), "{e}");
    // q = 0 with a stable a is detectable: P = 0.
    let s = dare(
        &dmatrix![0.5],
        &dmatrix![1.0],
        &dmatrix![0.0],
        &dmatrix![1.0],
        &RiccatiOptions::default(),
    )
    .unwrap();
    assert_eq!(s.x[(0, 0)], 0.0);
}

#[test]
fn the_iteration_cap_is_an_error_not_a_hang() {
    let opts = RiccatiOptions {
        max_iter: 2,
        ..Default::default()
    };
    let w = ControllerConfig::default().lqr12;
    let e = care(&paper::a12(9.81), &paper::b12(), &w.q, &w.r, &opts).unwrap_err();
    match &e {
        DesignError::NoConvergence { iterations, .. } => assert_eq!(*iterations, 2),
        other => panic!("{other}"),
    }
    assert!(e.to_string().contains("did not converge within 2 iterations"), "{e}");
    let d = ControllerConfig::default().dlqr8;
    let (ad, bd) = zoh(&paper::a8(), &paper::b8(), d.ts_s).unwrap();
    let e = dare(&ad, &bd, &d.weights.q, &d.weights.r, &opts).unwrap_err();
    assert!(matches!(e, DesignError::NoConvergence { .. }), "{e}");
}

/// The cap's error reports the doubling's last relative change `‖H_k − H_k−1‖₁ / ‖H_k‖₁`, by hand
/// on the scalar DARE `a = 2, b = q = r = 1` (A₀ = 2, G₀ = H₀ = 1): one step gives
/// `H₁ = H₀ + A₀ H₀ A₀ / (1 + G₀H₀) = 3` (change 2/3) and `A₁ = 2, G₁ = 3`; the second
/// `H₂ = 3 + 2·3·2/(1 + 9) = 4.2` (change 1.2/4.2 = 2/7), on the way to `2 + √5`.
#[test]
fn the_iteration_cap_reports_the_doublings_last_relative_change() {
    for (max_iter, expected) in [(1, 2.0 / 3.0), (2, 2.0 / 7.0)] {
        let opts = RiccatiOptions {
            max_iter,
            ..Default::default()
        };
        let e = dare(&dmatrix![2.0], &dmatrix![1.0], &dmatrix![1.0], &dmatrix![1.0], &opts).unwrap_err();
        match e {
            DesignError::NoConvergence {
                iterations,
                last_change,
                ..
            } => {
                assert_eq!(iterations, max_iter);
                assert!(
                    (last_change - expected).abs() < 1e-15,
                    "{last_change} against {expected}"
                );
            }
            other => panic!("{other}"),
        }
    }
}

/// The sign function's cap, by hand on the scalar CARE `a = 0, b = 1, q = 4, r = 1` (X = 2):
/// `Z₀ = H = [[0, −1], [−4, 0]]`, `c₀ = |det Z₀|^½ = 2` and `Z₁ = (Z₀/2 + 2 Z₀⁻¹)/2 =
/// [[0, −½], [−2, 0]] = sign(H)` (relative change ‖Z₁ − Z₀‖₁/‖Z₁‖₁ = 2/2 = 1); the second step
/// changes nothing (`Z₁² = I`) and the third is the one more step after convergence.
/// (A relative change of 1 is also what the cap's error reports.)
#[test]
fn the_sign_function_stops_at_its_iteration_cap() {
    let (a, b, q, r) = (dmatrix![0.0], dmatrix![1.0], dmatrix![4.0], dmatrix![1.0]);
    let capped = RiccatiOptions {
        max_iter: 1,
        ..Default::default()
    };
    match care_sign(&a, &b, &q, &r, &capped).unwrap_err() {
        DesignError::NoConvergence {
            iterations,
            last_change,
            ..
        } => {
            assert_eq!(iterations, 1);
            assert!((last_change - 1.0).abs() < 1e-15, "{last_change}");
        }
        other => panic!("{other}"),
    }
    let s = care_sign(&a, &b, &q, &r, &RiccatiOptions::default()).unwrap();
    assert_eq!(s.iterations, 3);
    assert!((s.x[(0, 0)] - 2.0).abs() < 1e-14, "{}", s.x);
    // the stopping rule is relative, `change ≤ √tol · size`: with tol = 1 the first step
    // (change 2, size 2) already meets it, and one more step follows
    let loose = RiccatiOptions {
        tol: 1.0,
        ..Default::default()
    };
    let s = care_sign(&a, &b, &q, &r, &loose).unwrap();
    assert_eq!(s.iterations, 2);
    assert!((s.x[(0, 0)] - 2.0).abs() < 1e-14, "{}", s.x);
}

#[test]
fn sample_time_must_be_finite_and_positive() {
    for ts in [0.0, -0.02, f64::NAN, f64::INFINITY] {
        let e = zoh(&paper::a8(), &paper::b8(), ts).unwrap_err();
        assert!(matches!(e, DesignError::InvalidSampleTime { .. }), "{e}");
        let w = DiscreteWeights {
            ts_s: ts,
            ..ControllerConfig::default().dlqr8
        };
        let e = paper::design_dlqr8(&paper::a8(), &paper::b8(), &w).unwrap_err();
        assert!(e.to_string().contains("sample time"), "{e}");
    }
}

#[test]
fn non_finite_entries_are_refused() {
    let mut a = paper::a8();
    a[(2, 3)] = f64::NAN;
    let e = lqr(&a, &paper::b8(), &id(8), &id(4)).unwrap_err();
    assert_eq!(
        e,
        DesignError::NonFinite {
            matrix: "A",
            row: 2,
            col: 3
        }
    );
    let mut q = id(8);
    q[(0, 0)] = f64::INFINITY;
    let e = lqr(&paper::a8(), &paper::b8(), &q, &id(4)).unwrap_err();
    assert!(matches!(e, DesignError::NonFinite { matrix: "Q", .. }), "{e}");
    let e = zoh(&a, &paper::b8(), 0.02).unwrap_err();
    assert!(matches!(e, DesignError::NonFinite { matrix: "A", .. }), "{e}");
    let w = Weights {
        q: id(12),
        r: dmatrix![f64::NAN, 0.0, 0.0, 0.0; 0.0, 1.0, 0.0, 0.0; 0.0, 0.0, 1.0, 0.0; 0.0, 0.0, 0.0, 1.0],
    };
    let e = paper::design_lqr12(&paper::a12(9.81), &paper::b12(), &w).unwrap_err();
    assert!(matches!(e, DesignError::NonFinite { matrix: "R", .. }), "{e}");
}
