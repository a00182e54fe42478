//! The zero-order hold against references that do not go through [`zoh`] itself:
//! closed forms of non-nilpotent systems (where `exp(A Ts)` differs from `I + A Ts`
//! at every order, so a wrong factor in the exponent shows), and the DLQR loop run on
//! the *continuous* plant, integrated by a fine RK4 with the input held over each
//! sample, against the discrete model's prediction (Van Loan 1978, the ZOH definition
//! `x(k+1) = e^{A Ts} x(k) + ∫₀^Ts e^{A s} ds B u(k)`).

use hoverlab_design::{dlqr, paper, zoh};
use nalgebra::{DMatrix, DVector, dmatrix};

/// First order `x' = −a x + b u`: `Ad = e^{−a T}`, `Bd = b (1 − e^{−a T}) / a`.
#[test]
fn first_order_lag_matches_its_closed_form() {
    for (a, b, ts) in [(6.17, 2.0, 0.02), (0.5, 1.0, 0.1), (50.0, 3.0, 0.001)] {
        let (ad, bd) = zoh(&dmatrix![-a], &dmatrix![b], ts).unwrap();
        let e = (-a * ts).exp();
        assert!(
            (ad[(0, 0)] - e).abs() < 1e-14,
            "a {a} Ts {ts}: Ad {} vs {e}",
            ad[(0, 0)]
        );
        let bd_exact = b * (1.0 - e) / a;
        assert!(
            (bd[(0, 0)] - bd_exact).abs() < 1e-14 * bd_exact.abs().max(1.0),
            "a {a} Ts {ts}: Bd {} vs {bd_exact}",
            bd[(0, 0)]
        );
    }
}

/// Undamped oscillator `x'' = −ω² x + u`: `Ad = [[cos ωT, sin ωT / ω], [−ω sin ωT, cos ωT]]`,
/// `Bd = [(1 − cos ωT)/ω², sin ωT / ω]`.
#[test]
fn harmonic_oscillator_matches_its_closed_form() {
    for (w, ts) in [(2.0, 0.02), (10.0, 0.1), (31.4, 0.05)] {
        let a = dmatrix![0.0, 1.0; -w * w, 0.0];
        let b = dmatrix![0.0; 1.0];
        let (ad, bd) = zoh(&a, &b, ts).unwrap();
        let (s, c) = (w * ts).sin_cos();
        let ad_exact = dmatrix![c, s / w; -w * s, c];
        let bd_exact = dmatrix![(1.0 - c) / (w * w); s / w];
        assert!((&ad - &ad_exact).amax() < 1e-12, "ω {w} Ts {ts}: Ad {ad} vs {ad_exact}");
        assert!((&bd - &bd_exact).amax() < 1e-12, "ω {w} Ts {ts}: Bd {bd} vs {bd_exact}");
    }
}

/// Two real poles `−p₁ ≠ −p₂` (diagonalizable, not nilpotent): the modal closed form
/// `Ad = V diag(e^{−pᵢT}) V⁻¹`, `Bd = V diag((1 − e^{−pᵢT})/pᵢ) V⁻¹ B`.
#[test]
fn two_pole_system_matches_the_modal_closed_form() {
    let (p1, p2, ts) = (1.5, 8.0, 0.05);
    // V with columns the eigenvectors, A = V diag(−p) V⁻¹
    let v = dmatrix![1.0, 1.0; -p1, -p2];
    let vinv = v.clone().try_inverse().unwrap();
    let a = &v * DMatrix::from_diagonal(&DVector::from_vec(vec![-p1, -p2])) * &vinv;
    let b = dmatrix![0.3, 0.0; 1.0, -2.0];
    let (ad, bd) = zoh(&a, &b, ts).unwrap();
    let ead = DMatrix::from_diagonal(&DVector::from_vec(vec![(-p1 * ts).exp(), (-p2 * ts).exp()]));
    let ebd = DMatrix::from_diagonal(&DVector::from_vec(vec![
        (1.0 - (-p1 * ts).exp()) / p1,
        (1.0 - (-p2 * ts).exp()) / p2,
    ]));
    let ad_exact = &v * ead * &vinv;
    let bd_exact = &v * ebd * &vinv * &b;
    assert!((&ad - &ad_exact).amax() < 1e-13, "Ad {ad} vs {ad_exact}");
    assert!((&bd - &bd_exact).amax() < 1e-13, "Bd {bd} vs {bd_exact}");
}

/// One RK4 step of `x' = A x + B u` (u held).
fn rk4(a: &DMatrix<f64>, b: &DMatrix<f64>, x: &DVector<f64>, u: &DVector<f64>, h: f64) -> DVector<f64> {
    let f = |x: &DVector<f64>| a * x + b * u;
    let k1 = f(x);
    let k2 = f(&(x + &k1 * (h / 2.0)));
    let k3 = f(&(x + &k2 * (h / 2.0)));
    let k4 = f(&(x + &k3 * h));
    x + (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0)
}

/// Run `u = −K x` (computed once per sample, held) on the continuous plant integrated by
/// RK4 at `substeps` steps per sample; at every sample the state must equal the discrete
/// model's one-step prediction `Ad x + Bd u`, and the loop must settle.
fn dlqr_on_the_continuous_plant(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    ts: f64,
    x0: DVector<f64>,
) {
    let (ad, bd) = zoh(a, b, ts).unwrap();
    let sol = dlqr(&ad, &bd, q, r).unwrap();
    let substeps = 200;
    let h = ts / substeps as f64;
    let mut x = x0.clone();
    let mut worst_rel = 0.0f64;
    for _ in 0..(10.0 / ts) as usize {
        let u = -(&sol.k * &x);
        let predicted = &ad * &x + &bd * &u;
        for _ in 0..substeps {
            x = rk4(a, b, &x, &u, h);
        }
        // RK4's error at h = Ts/200 is far below 1e-9 of the state's scale
        let scale = x0.amax().max(predicted.amax());
        worst_rel = worst_rel.max((&x - &predicted).amax() / scale);
    }
    assert!(
        worst_rel < 1e-9,
        "continuous plant departs from Ad x + Bd u by {worst_rel:e} (relative)"
    );
    assert!(
        x.amax() < 1e-3 * x0.amax(),
        "the DLQR loop on the continuous plant did not settle: {x}"
    );
}

#[test]
fn dlqr_loop_on_the_continuous_8_state_plant_follows_the_discrete_model() {
    // the paper's eq. (24) plant and eq. (25) weights, from Fig. 15's start
    let w = &paper::ControllerConfig::default().dlqr8;
    let x0 = DVector::from_vec(vec![0.0, 0.0, 0.0, 0.0, -1.0, 0.2, 0.2, 0.2]);
    dlqr_on_the_continuous_plant(&paper::a8(), &paper::b8(), &w.weights.q, &w.weights.r, w.ts_s, x0);
}

#[test]
fn dlqr_loop_on_a_continuous_unstable_oscillator_follows_the_discrete_model() {
    // non-nilpotent and open-loop unstable: x'' = 4 x − 0.3 x' + u₁ + 0.5 u₂, plus a lag state
    let a = dmatrix![0.0, 1.0, 0.0; 4.0, -0.3, 1.0; 0.0, 0.0, -5.0];
    let b = dmatrix![0.0, 0.0; 1.0, 0.5; 0.0, 5.0];
    let q = DMatrix::<f64>::identity(3, 3) * 10.0;
    let r = DMatrix::<f64>::identity(2, 2);
    dlqr_on_the_continuous_plant(&a, &b, &q, &r, 0.05, DVector::from_vec(vec![0.5, -0.2, 0.1]));
}
