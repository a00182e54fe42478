//! The solvers against scipy and python-control (`tests/data/lqr_reference.json`).
//!
//! Tolerances (see `tests/data/README.md`): K and P to 1e-9 relative
//! (max |Δ| / max |reference|; the two reference libraries agree to ~3e-11),
//! Ad and Bd to 1e-15 absolute, closed-loop eigenvalues to 1e-6 relative
//! (two near-repeated pairs are ill-conditioned), residual ≤ scipy's.

use hoverlab_design::{LqrSolution, dlqr, lqr, paper, zoh};
use nalgebra::{Complex, DMatrix};
use serde_json::Value;

fn fixture() -> Value {
    let text = include_str!("data/lqr_reference.json");
    serde_json::from_str(text).expect("fixture parses")
}

fn mat(v: &Value) -> DMatrix<f64> {
    let rows = v.as_array().expect("matrix is a list of rows");
    let nr = rows.len();
    let nc = rows[0].as_array().expect("row").len();
    DMatrix::from_fn(nr, nc, |i, j| rows[i][j].as_f64().expect("number"))
}

fn eigs(v: &Value) -> Vec<Complex<f64>> {
    let re = v["re"].as_array().unwrap();
    let im = v["im"].as_array().unwrap();
    re.iter()
        .zip(im)
        .map(|(r, i)| Complex::new(r.as_f64().unwrap(), i.as_f64().unwrap()))
        .collect()
}

/// max |a − b| / max |b|
fn rel(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
    assert_eq!(a.shape(), b.shape());
    let scale = b.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
    (a - b).iter().fold(0.0_f64, |m, x| m.max(x.abs())) / scale
}

fn max_abs_diff(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
    assert_eq!(a.shape(), b.shape());
    (a - b).iter().fold(0.0_f64, |m, x| m.max(x.abs()))
}

/// Each reference eigenvalue has one of ours within `tol · |λ|` (matched one to one, greedily).
fn check_eigs(ours: &[Complex<f64>], reference: &[Complex<f64>], tol: f64) -> f64 {
    assert_eq!(ours.len(), reference.len());
    let mut used = vec![false; ours.len()];
    let mut worst = 0.0_f64;
    for r in reference {
        let (i, d) = ours
            .iter()
            .enumerate()
            .filter(|(i, _)| !used[*i])
            .map(|(i, o)| (i, (o - r).norm() / r.norm()))
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .unwrap();
        used[i] = true;
        worst = worst.max(d);
    }
    assert!(
        worst <= tol,
        "closed-loop eigenvalues differ by {worst:e} relative (tolerance {tol:e})"
    );
    worst
}

/// `s` against the fixture case `c`: K and P to 1e-9 relative of scipy's and python-control's,
/// the closed-loop eigenvalues to 1e-6, and a Riccati residual no larger than scipy's.
fn check_against_references(case: &str, s: &LqrSolution, c: &Value) {
    for (who, r) in [("scipy", c), ("python-control", &c["python_control"])] {
        let dk = rel(&s.k, &mat(&r["K"]));
        let dp = rel(&s.p, &mat(&r["P"]));
        println!("{case} vs {who}: K {dk:e}, P {dp:e} relative");
        assert!(dk <= 1e-9, "K differs from {who} by {dk:e} relative");
        assert!(dp <= 1e-9, "P differs from {who} by {dp:e} relative");
        let de = check_eigs(&s.closed_loop_eigenvalues, &eigs(&r["closed_loop_eigenvalues"]), 1e-6);
        println!("{case} vs {who}: eigenvalues {de:e} relative");
    }
    let scipy_res = c["riccati_residual_fro"].as_f64().unwrap();
    println!(
        "{case} residual: ours {:e}, scipy {scipy_res:e} ({} iterations)",
        s.riccati_residual, s.iterations
    );
    assert!(
        s.riccati_residual <= scipy_res,
        "residual {:e} > scipy's {scipy_res:e}",
        s.riccati_residual
    );
}

#[test]
fn lqr12_matches_scipy_and_python_control() {
    let f = fixture();
    let c = &f["lqr12_continuous"];
    let s = lqr(&mat(&c["A"]), &mat(&c["B"]), &mat(&c["Q"]), &mat(&c["R"])).unwrap();
    check_against_references("lqr12", &s, c);
}

#[test]
fn the_sign_function_solver_also_matches_scipy_on_lqr12() {
    let f = fixture();
    let c = &f["lqr12_continuous"];
    let opts = hoverlab_design::RiccatiOptions::default();
    let s =
        hoverlab_design::riccati::care_sign(&mat(&c["A"]), &mat(&c["B"]), &mat(&c["Q"]), &mat(&c["R"]), &opts).unwrap();
    let dp = rel(&s.x, &mat(&c["P"]));
    println!(
        "sign function: P {dp:e} relative, residual {:e}, {} iterations",
        s.residual, s.iterations
    );
    assert!(dp <= 1e-9, "P differs from scipy by {dp:e} relative");
}

#[test]
fn paper_matrices_are_the_fixture_inputs() {
    let f = fixture();
    let c = &f["lqr12_continuous"];
    assert_eq!(paper::a12(paper::G0), mat(&c["A"]));
    assert_eq!(paper::b12(), mat(&c["B"]));
    assert_eq!(paper::a8(), mat(&f["model8"]["A"]));
    assert_eq!(paper::b8(), mat(&f["model8"]["B"]));
    let d = paper::ControllerConfig::default();
    assert_eq!(d.lqr12.q, mat(&c["Q"]));
    assert_eq!(d.lqr12.r, mat(&c["R"]));
    assert_eq!(d.dlqr8.weights.q, mat(&f["model8"]["Q"]));
    assert_eq!(d.dlqr8.weights.r, mat(&f["model8"]["R"]));
    let k = paper::lqr12_default().unwrap().k;
    assert!(rel(&k, &mat(&c["K"])) <= 1e-9);
    let d8 = paper::dlqr8_default().unwrap();
    assert!(rel(&d8.lqr.k, &mat(&f["dlqr8_Ts020ms"]["K"])) <= 1e-9);
}

fn check_dlqr8(case: &str) {
    let f = fixture();
    let m8 = &f["model8"];
    let c = &f[case];
    let ts = c["Ts"].as_f64().unwrap();
    let (ad, bd) = zoh(&mat(&m8["A"]), &mat(&m8["B"]), ts).unwrap();
    let dad = max_abs_diff(&ad, &mat(&c["Ad"]));
    let dbd = max_abs_diff(&bd, &mat(&c["Bd"]));
    println!("{case}: Ad {dad:e}, Bd {dbd:e} absolute");
    assert!(dad <= 1e-15, "Ad differs by {dad:e}");
    assert!(dbd <= 1e-15, "Bd differs by {dbd:e}");
    let s = dlqr(&ad, &bd, &mat(&c["Q"]), &mat(&c["R"])).unwrap();
    check_against_references(case, &s, c);
}

#[test]
fn dlqr8_at_10_ms_matches_scipy_and_python_control() {
    check_dlqr8("dlqr8_Ts010ms");
}

#[test]
fn dlqr8_at_20_ms_matches_scipy_and_python_control() {
    check_dlqr8("dlqr8_Ts020ms");
}

#[test]
fn controllability_rank_matches_the_fixture() {
    let f = fixture();
    let c = &f["lqr12_continuous"];
    let rank = hoverlab_design::checks::controllability_rank(&mat(&c["A"]), &mat(&c["B"])).unwrap();
    assert_eq!(rank as u64, c["controllability_rank"].as_u64().unwrap());
    let m8 = &f["model8"];
    let rank8 = hoverlab_design::checks::controllability_rank(&mat(&m8["A"]), &mat(&m8["B"])).unwrap();
    assert_eq!(rank8 as u64, m8["controllability_rank"].as_u64().unwrap());
}
