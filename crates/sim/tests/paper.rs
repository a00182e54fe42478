//! The paper job against the paper's printed numbers (Table III, VII; the linear
//! KF's 57° bound) and its independence of the thread count.

use hoverlab_model::Vehicle;
use hoverlab_sim::paper::{EulerTable, HeldRow, Summary, run_paper};
use hoverlab_sim::paper_numbers::{LINEAR_KF_YAW_BOUND_DEG, TABLE3_EKF, TABLE7_EKF};
use std::collections::BTreeMap;

// Error std (deg) per estimator and angle (φ, θ, ψ) measured on this code with 2 seeds (the
// test's own run; README "Results at a glance" has the 5-seed figures). Each is held to within
// a factor 1.3 either way: the EKF's accelerometer-x variance ×100 moves Table III θ from 1.77°
// to 1.09° and Table VII θ from 1.86° to 2.77°, inside the paper's "factor of 2" but not this.
const TABLE3_MEASURED: &[(&str, [f64; 3])] = &[
    ("dcm-complementary", [0.418, 0.216, 0.821]),
    ("ekf", [1.70, 1.77, 0.893]),
    ("ekf-bias", [0.222, 0.218, 0.851]),
    ("linear-kf", [2.05, 2.60, 25.8]),
    ("madgwick", [0.270, 0.263, 0.837]),
    ("mahony", [0.134, 0.129, 0.876]),
    ("mekf", [0.152, 0.113, 0.843]),
    ("passive-complementary", [0.115, 0.0945, 0.773]),
    ("passive-complementary-bias", [0.306, 0.247, 0.891]),
];
const TABLE7_MEASURED: &[(&str, [f64; 3])] = &[("ekf", [1.70, 1.84, 0.326]), ("mekf", [0.171, 0.130, 0.079])];
const TABLE3_DESIGN_NOISE_MEASURED: &[(&str, [f64; 3])] = &[
    ("dcm-complementary", [3.38, 2.07, 1.17]),
    ("ekf", [14.9, 15.1, 4.12]),
    ("ekf-bias", [2.22, 2.22, 1.11]),
    ("linear-kf", [12.0, 12.4, 25.9]),
    ("madgwick", [1.50, 1.25, 0.956]),
    ("mahony", [1.22, 1.22, 0.918]),
    ("mekf", [1.07, 0.836, 0.869]),
    ("passive-complementary", [0.956, 0.837, 0.740]),
    ("passive-complementary-bias", [2.91, 2.33, 1.09]),
];
const TABLE7_DESIGN_NOISE_MEASURED: &[(&str, [f64; 3])] =
    &[("ekf", [23.6, 20.8, 12.3]), ("mekf", [1.19, 0.806, 0.440])];
/// Fig. 15's settling times measured (s): real range finder, idealized one.
const FIG15_SETTLING_MEASURED_S: [f64; 2] = [12.975, 2.055];

fn check_measured(
    what: &str,
    table: &BTreeMap<String, EulerTable>,
    measured: &[(&str, [f64; 3])],
    failures: &mut Vec<String>,
) {
    assert_eq!(
        table.len(),
        measured.len(),
        "{what}: {:?}",
        table.keys().collect::<Vec<_>>()
    );
    for (name, want) in measured {
        let t = &table[*name];
        for (k, got) in [t.roll.std_deg, t.pitch.std_deg, t.yaw.std_deg].into_iter().enumerate() {
            let ratio = got / want[k];
            if !(1.0 / 1.3..=1.3).contains(&ratio) {
                failures.push(format!(
                    "{what} {name} axis {k}: std {got:.3}° vs measured {}°",
                    want[k]
                ));
            }
        }
    }
}

/// The heading (deg) the 2-axis compass of eq. (10) reads held level at `psi_deg` with the
/// hard-iron bias `b` on the unit north field: `atan2(sin ψ − b_y, cos ψ + b_x)`.
fn compass_heading_deg(psi_deg: f64, b: [f64; 3]) -> f64 {
    let psi = psi_deg.to_radians();
    (psi.sin() - b[1]).atan2(psi.cos() + b[0]).to_degrees()
}

/// Tables IV–VI: every row's mean estimate is the attitude its name says it was held at.
fn check_held(s: &Summary, failures: &mut Vec<String>) {
    let b = Vehicle::default().compass.hard_iron_bias;
    let rows: [(&BTreeMap<String, HeldRow>, &str, [f64; 3]); 7] = [
        (&s.table4, "level", [0.0, 0.0, 0.0]),
        (&s.table5, "roll_10", [10.0, 0.0, 0.0]),
        (&s.table5, "pitch_10", [0.0, 10.0, 0.0]),
        (&s.table6, "yaw_0", [0.0, 0.0, 0.0]),
        (&s.table6, "yaw_10", [0.0, 0.0, 10.0]),
        (&s.table6, "yaw_90", [0.0, 0.0, 90.0]),
        (&s.table6, "yaw_180", [0.0, 0.0, 180.0]),
    ];
    for (table, key, held) in rows {
        let r = &table[key];
        let want = [held[0], held[1], compass_heading_deg(held[2], b)];
        for (k, (got, want)) in r.mean_estimate_deg.iter().zip(want).enumerate() {
            let off = (got - want + 180.0).rem_euclid(360.0) - 180.0;
            if off.abs() > 0.3 {
                failures.push(format!("{key}: axis {k} mean estimate {got:.3}° vs held {want:.3}°"));
            }
        }
        // std at the accelerometer's noise level √PSD/g (1.74°, 1.78°), the compass's 0.35°
        for (k, lo, hi) in [(0, 1.45, 1.85), (1, 1.5, 1.9), (2, 0.25, 0.46)] {
            if !(lo..=hi).contains(&r.std_deg[k]) {
                failures.push(format!("{key}: axis {k} std {:.3}° outside [{lo}, {hi}]", r.std_deg[k]));
            }
        }
    }
}

fn paper(seeds: u64, threads: usize) -> Summary {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    pool.install(|| run_paper(&Vehicle::default(), seeds, &|| {}).unwrap().0)
}

fn within_factor_2(ours: f64, paper: f64) -> bool {
    ours >= paper / 2.0 && ours <= paper * 2.0
}

#[test]
fn tables_iii_and_vii_match_the_paper_within_a_factor_of_2() {
    let s = paper(2, 2);
    // every closed-loop trial of every experiment ends `ok` (no ground contact, no tilt
    // beyond 60°, no NaN), and every trial is listed
    let not_ok: Vec<_> = s.outcomes.iter().filter(|o| !o.outcome.is_ok()).collect();
    assert!(s.all_ok && not_ok.is_empty(), "{not_ok:?}");
    assert_eq!(
        s.outcomes.len(),
        2 * 5,
        "fig7, table7 ekf/mekf, fig15 real/ideal × 2 seeds"
    );
    let ekf = &s.table3["ekf"];
    let lkf = &s.table3["linear-kf"];
    // Table III, EKF: φ 2.02°, θ 1.78° (std)
    assert!(
        within_factor_2(ekf.roll.std_deg, TABLE3_EKF[0].std_deg),
        "EKF φ std {}",
        ekf.roll.std_deg
    );
    assert!(
        within_factor_2(ekf.pitch.std_deg, TABLE3_EKF[1].std_deg),
        "EKF θ std {}",
        ekf.pitch.std_deg
    );
    // ordered as in the paper: the linear KF is worse on every angle
    assert!(
        lkf.roll.std_deg > ekf.roll.std_deg,
        "{} vs {}",
        lkf.roll.std_deg,
        ekf.roll.std_deg
    );
    assert!(
        lkf.pitch.std_deg > ekf.pitch.std_deg,
        "{} vs {}",
        lkf.pitch.std_deg,
        ekf.pitch.std_deg
    );
    assert!(
        lkf.yaw.std_deg > ekf.yaw.std_deg,
        "{} vs {}",
        lkf.yaw.std_deg,
        ekf.yaw.std_deg
    );
    // the linear KF cannot pass ~57° (sin ψ ≈ ψ) while the truth goes beyond
    assert!(
        (s.linear_kf_max_abs_yaw_deg - LINEAR_KF_YAW_BOUND_DEG).abs() < 3.0,
        "linear KF max |ψ| {}",
        s.linear_kf_max_abs_yaw_deg
    );
    assert!(s.true_max_abs_yaw_deg > 90.0, "true max |ψ| {}", s.true_max_abs_yaw_deg);
    // Table VII: 2.26, 1.75, 0.70 (std)
    let t7 = &s.table7["ekf"];
    assert!(
        within_factor_2(t7.roll.std_deg, TABLE7_EKF[0].std_deg),
        "Table VII φ std {}",
        t7.roll.std_deg
    );
    assert!(
        within_factor_2(t7.pitch.std_deg, TABLE7_EKF[1].std_deg),
        "Table VII θ std {}",
        t7.pitch.std_deg
    );
    // ψ: ours is 0.33°, a factor 2.1 below the paper's 0.70° — the eq. (26) EKF
    // follows the compass (R = 0.01 rad², Q = 0.1 per step), so its error is the
    // compass noise, 0.35° under the paper's noise reading; the paper's larger figure
    // is not explained by anything it states. Held to "no worse than the paper".
    assert!(
        t7.yaw.std_deg <= TABLE7_EKF[2].std_deg * 2.0 && t7.yaw.std_deg > 0.1,
        "Table VII ψ std {}",
        t7.yaw.std_deg
    );
    // mekf beside them, no worse than the EKF in the same loop
    let m7 = &s.table7["mekf"];
    assert!(m7.roll.std_deg <= t7.roll.std_deg && m7.pitch.std_deg <= t7.pitch.std_deg);
    assert!(s.table3.contains_key("mekf"));
    // Fig. 7: the 12-state closed loop is stable and tracks
    assert!(s.fig7.closed_loop_stable);
    assert!(
        s.fig7.final_position_error_m.iter().all(|e| *e < 0.05),
        "{:?}",
        s.fig7.final_position_error_m
    );
    // Fig. 15: the real range finder cannot see 2 m; the ideal one can; both settle, in
    // the measured times (within 1.3×)
    assert!(s.fig15.range_finder_saturated && !s.fig15_ideal.range_finder_saturated);
    for (f, want) in [
        (&s.fig15, FIG15_SETTLING_MEASURED_S[0]),
        (&s.fig15_ideal, FIG15_SETTLING_MEASURED_S[1]),
    ] {
        let t = f.settling_time_s.expect("Fig. 15 settles");
        assert!(f.settled_seeds == 2, "{f:?}");
        assert!(
            t <= 1.3 * want && t >= want / 1.3,
            "Fig. 15 settling time {t} s vs measured {want} s"
        );
    }
    // the real sensor's settling waits for the height to come into its range: several times longer
    assert!(s.fig15.settling_time_s.unwrap() > 3.0 * s.fig15_ideal.settling_time_s.unwrap());
    let mut failures = Vec::new();
    check_measured("Table III", &s.table3, TABLE3_MEASURED, &mut failures);
    check_measured("Table VII", &s.table7, TABLE7_MEASURED, &mut failures);
    check_measured(
        "Table III (design noise)",
        &s.table3_design_noise,
        TABLE3_DESIGN_NOISE_MEASURED,
        &mut failures,
    );
    check_measured(
        "Table VII (design noise)",
        &s.table7_design_noise,
        TABLE7_DESIGN_NOISE_MEASURED,
        &mut failures,
    );
    check_held(&s, &mut failures);
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    // DESIGN's reading is ten times the paper's noise std: the EKF, which follows the
    // accelerometer's direction, errs 7–11× more in tilt (its nonlinearity takes some)
    for k in 0..2 {
        let p = [ekf.roll.std_deg, ekf.pitch.std_deg][k];
        let d = [
            s.table3_design_noise["ekf"].roll.std_deg,
            s.table3_design_noise["ekf"].pitch.std_deg,
        ][k];
        assert!(
            (7.0..=11.0).contains(&(d / p)),
            "axis {k}: design-noise EKF std {d} vs {p}"
        );
    }
    assert!(
        s.table7_design_noise_diverged.is_empty(),
        "{:?}",
        s.table7_design_noise_diverged
    );
}

#[test]
fn summary_is_identical_for_1_and_2_threads() {
    // elapsed_s is wall-clock time, the one field that differs between any two runs
    let strip = |mut s: Summary| {
        s.elapsed_s = 0.0;
        serde_json::to_string(&s).unwrap()
    };
    assert_eq!(strip(paper(2, 1)), strip(paper(2, 2)));
}
