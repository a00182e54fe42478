//! Margins on the plant as flown (paper eq. 13 with eq. 12's motor lag) against
//! python-control (`tests/data/margins_reference.json`, written by
//! `tools/margins_fixture.py`, which builds the loops itself from the plant and the
//! gains): per input, every phase crossover (ω, gain margin) and gain crossover
//! (ω, phase margin) of `control.stability_margins(returnall=True)`, the stability
//! margin, the delay margin PM/ω_c and the symmetric disk margin; for all four
//! inputs at once, the numpy/scipy uniform-perturbation margins and MATLAB
//! `diskmargin`'s multiloop disk margin with μ from SLICOT AB13MD (slycot).
//!
//! Tolerance: 1e-6 relative (absolute 1e-9 below 1e-3). Both sides refine every
//! crossover to machine precision (python-control from polynomial roots, ours by
//! bisection of the frequency response); the disk and stability margins are maxima
//! of smooth functions, refined by golden section here and `minimize_scalar` there.

use hoverlab_design::analysis::{Feedback, LoopMargins, Margins, PlantAsFlown, loop_margins};
use nalgebra::DMatrix;
use serde_json::Value;

const RTOL: f64 = 1e-6;

fn fixture() -> Value {
    serde_json::from_str(include_str!("data/margins_reference.json")).expect("fixture parses")
}

fn mat(v: &Value) -> DMatrix<f64> {
    let rows = v.as_array().expect("matrix is a list of rows");
    let nc = rows[0].as_array().expect("row").len();
    DMatrix::from_fn(rows.len(), nc, |i, j| rows[i][j].as_f64().expect("number"))
}

fn close(what: &str, ours: f64, reference: f64) {
    let tol = RTOL * reference.abs().max(1e-3);
    assert!(
        (ours - reference).abs() <= tol,
        "{what}: ours {ours:.12e}, python-control {reference:.12e} (|Δ| {:.3e} > {tol:.1e})",
        (ours - reference).abs()
    );
}

fn close_opt(what: &str, ours: Option<f64>, reference: &Value) {
    match (ours, reference.as_f64()) {
        (None, None) => {}
        (Some(o), Some(r)) => close(what, o, r),
        (o, r) => panic!("{what}: ours {o:?}, python-control {r:?}"),
    }
}

fn pairs(what: &str, ours: &[[f64; 2]], reference: &Value) {
    let r = reference.as_array().expect("list");
    assert_eq!(ours.len(), r.len(), "{what}: ours {ours:?}, python-control {r:?}");
    for (k, (o, r)) in ours.iter().zip(r).enumerate() {
        close(&format!("{what}[{k}].omega"), o[0], r[0].as_f64().unwrap());
        close(&format!("{what}[{k}].value"), o[1], r[1].as_f64().unwrap());
    }
}

fn check(name: &str, ours: &Margins, r: &Value, per_input: bool) {
    close_opt(
        &format!("{name} gain margin upper"),
        ours.gain_margin_upper,
        &r["gain_margin_upper"],
    );
    close_opt(
        &format!("{name} gain margin lower"),
        ours.gain_margin_lower,
        &r["gain_margin_lower"],
    );
    close_opt(
        &format!("{name} phase margin"),
        ours.phase_margin_deg,
        &r["phase_margin_deg"],
    );
    close_opt(
        &format!("{name} delay margin"),
        ours.delay_margin_s,
        &r["delay_margin_s"],
    );
    close(
        &format!("{name} disk margin"),
        ours.disk_margin,
        r["disk_margin"].as_f64().unwrap(),
    );
    let mut gc = ours.gain_crossovers.clone();
    gc.sort_by(|a, b| a[0].total_cmp(&b[0]));
    pairs(&format!("{name} gain crossovers"), &gc, &r["gain_crossovers"]);
    if per_input {
        let mut pc = ours.phase_crossovers.clone();
        pc.sort_by(|a, b| a[0].total_cmp(&b[0]));
        pairs(&format!("{name} phase crossovers"), &pc, &r["phase_crossovers"]);
        close_opt(
            &format!("{name} stability margin"),
            Some(ours.stability_margin),
            &r["stability_margin"],
        );
    }
}

fn ours_for(f: &Value, entry: &Value) -> LoopMargins {
    let a16 = mat(&f["plant16"]["A"]);
    let b16 = mat(&f["plant16"]["B"]);
    let inputs = &entry["inputs"];
    let latency_s = inputs["latency_s"].as_f64().unwrap();
    match inputs["gain"].as_str().unwrap() {
        "lqr12" => {
            let plant = PlantAsFlown {
                a: a16,
                b: b16,
                latency_s,
            };
            let fb = Feedback {
                k: mat(&f["K_lqr12"]),
                select: (0..12).collect(),
                motor: None,
            };
            loop_margins(&plant.continuous_loop(&fb).unwrap()).unwrap()
        }
        "dlqr8" => {
            let idx: Vec<usize> = f["lagged12_indices"]
                .as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_u64().unwrap() as usize)
                .collect();
            let plant = PlantAsFlown {
                a: DMatrix::from_fn(12, 12, |i, j| a16[(idx[i], idx[j])]),
                b: DMatrix::from_fn(12, 4, |i, j| b16[(idx[i], j)]),
                latency_s,
            };
            let fb = Feedback {
                k: mat(&f["K_dlqr8"]),
                select: (0..8).collect(),
                motor: None,
            };
            let ts = inputs["ts_s"].as_f64().unwrap();
            loop_margins(&plant.sampled_loop(&fb, ts).unwrap()).unwrap()
        }
        other => panic!("unknown gain {other}"),
    }
}

#[test]
fn margins_equal_python_control_on_every_fixture_loop() {
    let f = fixture();
    let loops = f["loops"].as_array().unwrap();
    assert_eq!(
        loops.len(),
        4,
        "the continuous 12-state loop and the sampled 8-state loop at three latencies"
    );
    for entry in loops {
        let name = entry["name"].as_str().unwrap();
        let ours = ours_for(&f, entry);
        for (j, (o, r)) in ours
            .per_input
            .iter()
            .zip(entry["per_input"].as_array().unwrap())
            .enumerate()
        {
            check(&format!("{name} PWM{}", j + 1), o, r, true);
        }
        check(
            &format!("{name} all four"),
            &ours.all_inputs,
            &entry["all_inputs"],
            false,
        );
    }
}

#[test]
fn the_prototype_dlqr_delay_margin_is_under_one_50_hz_frame() {
    // the figure: the 8-state DLQR with the lag tolerates ≈ 17–18 ms (all four inputs)
    let f = fixture();
    let entry = &f["loops"][1];
    assert_eq!(entry["inputs"]["latency_s"].as_f64(), Some(0.0));
    let ours = ours_for(&f, entry);
    let dm = ours.all_inputs.delay_margin_s.unwrap();
    assert!((0.017..0.019).contains(&dm) && dm < 0.02, "{dm}");
    let gm = ours.all_inputs.gain_margin_upper.unwrap();
    assert!((2.7..2.9).contains(&gm), "{gm}");
}
