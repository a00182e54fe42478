//! Every bad input is its own error variant, and its message names the matrix.

use hoverlab_design::paper::{self, ControllerConfig, DiscreteWeights, Weights};
use hoverlab_design::riccati::{RiccatiOptions, care, dare};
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
