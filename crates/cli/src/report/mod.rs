//! The report of `hoverlab paper`: `report.md`, `report.html` (same content,
//! plots inline), one SVG per figure, `summary.json` with every table number and
//! the CSV of every series. Every file is written atomically.

pub mod analysis_plots;
pub mod doc;
pub mod plot;

use crate::common::write_atomic;
use anyhow::Result;
use doc::{Block, Doc};
use hoverlab_model::Vehicle;
use hoverlab_sim::closed_loop::RunOutput;
use hoverlab_sim::paper::{EulerTable, FigureRuns, HeldRow, Summary};
use hoverlab_sim::series::Row;
use plot::{Line, Plot};
use std::path::Path;

/// The paper's printed numbers, side by side with ours.
mod paper_numbers {
    /// Table III (std, mean) in deg for φ, θ, ψ.
    pub const TABLE3_LINEAR_KF: [(f64, f64); 3] = [(4.80, 2.62), (3.09, 0.40), (7.38, 7.06)];
    /// Table III EKF.
    pub const TABLE3_EKF: [(f64, f64); 3] = [(2.02, 0.33), (1.78, 0.12), (1.02, 0.13)];
    /// Table VII (std, mean) in deg for φ, θ, ψ.
    pub const TABLE7: [(f64, f64); 3] = [(2.26, 0.25), (1.75, 0.10), (0.70, 0.11)];
    /// Table IV: (φ̂, std φ), (θ̂, std θ).
    pub const TABLE4: [(f64, f64); 2] = [(-0.452, 0.547), (0.099, 0.715)];
    /// Table V rows: held (φ, θ) → (φ̂, std φ, θ̂, std θ).
    pub const TABLE5: [((f64, f64), [f64; 4]); 3] = [
        ((0.0, 0.0), [0.249, 0.482, -0.103, 0.649]),
        ((10.0, 0.0), [10.32, 0.514, -0.063, 0.729]),
        ((0.0, 10.0), [0.322, 0.524, 9.973, 0.682]),
    ];
    /// Table VI rows: ψ → (ψ̂, std).
    pub const TABLE6: [(f64, f64, f64); 4] = [
        (0.0, 1.629, 0.297),
        (10.0, 10.550, 0.278),
        (90.0, 92.572, 0.287),
        (180.0, 186.302, 0.331),
    ];
}

fn f2(x: f64) -> String {
    format!("{x:.2}")
}
fn f3(x: f64) -> String {
    format!("{x:.3}")
}
fn pm(x: f64, s: f64, seeds: u64) -> String {
    if seeds > 1 {
        format!("{x:.2} ± {s:.2}")
    } else {
        format!("{x:.2}")
    }
}

fn euler_row(name: &str, t: &EulerTable, seeds: u64) -> Vec<String> {
    let mut r = vec![format!("`{name}` (ours)")];
    for a in [&t.roll, &t.pitch, &t.yaw] {
        r.push(pm(a.std_deg, a.seed_std.std_deg, seeds));
        r.push(pm(a.mean_deg, a.seed_std.mean_deg, seeds));
    }
    r
}

fn paper_row(name: &str, v: &[(f64, f64); 3]) -> Vec<String> {
    let mut r = vec![format!("{name} (paper)")];
    for (s, m) in v {
        r.push(f2(*s));
        r.push(f2(*m));
    }
    r
}

fn euler_header() -> Vec<String> {
    [
        "estimator",
        "φ std (deg)",
        "φ mean (deg)",
        "θ std (deg)",
        "θ mean (deg)",
        "ψ std (deg)",
        "ψ mean (deg)",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect()
}

/// One recorded field of trial 0 over time (typed: `Row`'s fields, no column names).
fn field(run: &RunOutput, f: impl Fn(&Row) -> f64) -> Vec<f64> {
    run.series.map(f)
}

fn line<'a>(run: &RunOutput, label: &str, f: impl Fn(&Row) -> f64) -> Line<'a> {
    Line {
        label: label.to_string(),
        x: run.series.t_s().into(),
        y: field(run, f),
    }
}

fn neg_line<'a>(run: &RunOutput, label: &str, f: impl Fn(&Row) -> f64) -> Line<'a> {
    line(run, label, move |r| -f(r))
}

/// One estimator's angle (deg; axis 0 roll, 1 pitch, 2 yaw); empty if it did not run.
fn estimate_line<'a>(run: &RunOutput, label: &str, filter: &str, axis: usize) -> Line<'a> {
    Line {
        label: label.to_string(),
        x: run.series.t_s().into(),
        y: run.series.estimate_deg(filter, axis).unwrap_or_default(),
    }
}

fn error_line<'a>(run: &RunOutput, filter: &str, axis: usize) -> Line<'a> {
    let est = run.series.estimate_deg(filter, axis).unwrap_or_default();
    let tru = field(run, |r| r.euler_deg[axis]);
    let y = est
        .iter()
        .zip(tru)
        .map(|(e, t)| (e - t + 540.0).rem_euclid(360.0) - 180.0)
        .collect();
    Line {
        label: filter.to_string(),
        x: run.series.t_s().into(),
        y,
    }
}

struct Figures<'a> {
    dir: &'a Path,
    doc: &'a mut Doc,
}

impl Figures<'_> {
    fn add(&mut self, file: &str, p: Plot, caption: &str) -> Result<()> {
        let svg = plot::render_svg(&p)?;
        write_atomic(&self.dir.join(file), svg.as_bytes())?;
        self.doc.push(Block::Figure {
            file: file.to_string(),
            svg,
            caption: caption.to_string(),
        });
        Ok(())
    }
}

fn plot<'a>(title: &str, y_label: &str, lines: Vec<Line<'a>>) -> Plot<'a> {
    Plot {
        title: title.to_string(),
        x_label: "time (s)".to_string(),
        y_label: y_label.to_string(),
        lines,
        points: Vec::new(),
    }
}

fn held_rows(rows: &[(&str, &HeldRow)], seeds: u64, axes: &[usize]) -> Vec<Vec<String>> {
    let names = ["φ", "θ", "ψ"];
    let mut out = Vec::new();
    for (label, r) in rows {
        let mut row = vec![label.to_string()];
        for &k in axes {
            row.push(format!("{} = {:.1}", names[k], r.true_deg[k]));
            row.push(f3(r.mean_estimate_deg[k]));
            row.push(if seeds > 1 {
                format!("{:.3} ± {:.3}", r.std_deg[k], r.std_deg_seed_std[k])
            } else {
                f3(r.std_deg[k])
            });
        }
        out.push(row);
    }
    out
}

/// Write the whole report into `dir`.
pub fn write_report(dir: &Path, s: &Summary, runs: &FigureRuns, vehicle: &Vehicle) -> Result<()> {
    std::fs::create_dir_all(dir)?;
    let mut doc = Doc::default();
    let seeds = s.seeds;
    doc.push(Block::Heading(
        1,
        "hoverlab — the paper's experiments, reproduced".into(),
    ));
    doc.push(Block::Paragraph(format!(
        "B. S. M. Henriques, *Estimation and Control of a Quadrotor Attitude*: every simulation and table, \
         run by `hoverlab paper` over {seeds} seed(s) in {:.1} s. Where our number has ± it is the mean ± std over seeds. \
         Each table puts the paper's number beside ours.",
        s.elapsed_s
    )));
    doc.push(Block::Heading(2, "Assumptions".into()));
    doc.push(Block::List(vec![
        "Rates (the paper gives none): physics 1 kHz (RK4), sensors and estimators 100 Hz, controller and PWM 50 Hz; the DLQR is designed at Ts = 0.02 s.".into(),
        format!(
            "Vehicle: the paper's prototype (mass, K_T, K, dead zones, PWM_0, gains, τ, noise PSDs). Assumed: inertia {:?} kg·m² and arm {} m (from eq. 13b's ratios), static-curve vertex {} rad/s, gyro bias N(0, {} °/s) plus a random walk of {} °/s/√s, compass hard-iron bias {:?}, range-finder ADC noise {} counts and valid range {:?} cm.",
            vehicle.rigid_body.inertia_kg_m2.map(|x| (x * 1e6).round() / 1e6),
            vehicle.rigid_body.arm_m,
            vehicle.motors.omega_max_rad_s,
            vehicle.gyro.bias_initial_std_deg_s,
            vehicle.gyro.bias_random_walk_deg_s_sqrt_s,
            vehicle.compass.hard_iron_bias,
            vehicle.range_finder.noise_std_counts,
            vehicle.range_finder.valid_range_cm
        ),
        "Hover speed ω0 = sqrt(m g0 / (4 K_T)) ≈ 407 rad/s (the paper omits the square root).".into(),
        "Every run starts with the paper's initialization routine: 2 s with the vehicle held still and the motors on, giving the gyro bias and the initial attitude to every estimator.".into(),
        "The 12-state LQR is designed at ψ = 0; its position error is applied in the yaw-aligned frame (world error rotated by −ψ), so translations while rotated stay stable.".into(),
        "The accelerometer is specific force (reads (0, 0, −g) level at rest); the paper's D matrix has the opposite sign on its accelerometer rows; we follow the physics.".into(),
        "EKF measurement vector and the mapping of eq. (23)'s six R entries: see the crate docs of `hoverlab_flight::estimators::ekf`.".into(),
        "The held-still tables (IV–VI) are simulated: the vehicle fixed at the attitude with motors on (the sensor noise of section II-C), 20 s after the calibration; the paper's numbers are from the real prototype, ours from its model.".into(),
    ]));

    let mut figs = Figures { dir, doc: &mut doc };
    let r7 = &runs.fig7;

    outcome_section(figs.doc, s);
    figs.doc
        .push(Block::Heading(2, "Fig. 7 — 12-state LQR with ideal sensors".into()));
    figs.doc.push(Block::Paragraph(format!(
        "Closed-loop eigenvalues of A − B K on the paper's rigid model (eq. 13): all in the left half-plane: **{}** (largest real part {:.4}). On the plant as flown — the same gain with the motor lag of eq. (12), τ = {} s — the loop is still stable but its least-damped pair has ζ = {:.3} at {:.2} Hz: the ringing after every step in the figures below (see the control analysis section). Final position error of trial 0: {:.3}, {:.3}, {:.3} m. The references excite X, Y, Z and ψ (to 120°), with translations while rotated. The loop runs at 1 kHz (sampled there, spectral radius {:.4}).",
        s.fig7.closed_loop_stable,
        s.fig7.max_real_eigenvalue,
        s.as_flown.motor_tau_s,
        s.fig7.min_damping_as_flown,
        s.fig7.min_damping_frequency_hz_as_flown,
        s.fig7.final_position_error_m[0],
        s.fig7.final_position_error_m[1],
        s.fig7.final_position_error_m[2],
        s.as_flown
            .lqr12
            .sampled
            .iter()
            .find(|r| r.rate_hz == 1000.0)
            .map_or(f64::NAN, |r| r.closed_loop.stability_measure)
    )));
    let poles: Vec<Vec<String>> = s
        .fig7
        .closed_loop_eigenvalues_as_flown
        .iter()
        .filter(|e| e[1] >= 0.0)
        .map(|e| {
            let zeta = -e[0] / e[0].hypot(e[1]);
            vec![
                format!("{:.4}", e[0]),
                format!("{:.4}", e[1]),
                format!("{:.3}", zeta),
                format!("{:.2}", e[1] / std::f64::consts::TAU),
            ]
        })
        .collect();
    figs.doc.push(Block::Table(
        vec![
            "Re (1/s)".into(),
            "Im (rad/s), ≥ 0".into(),
            "damping ζ".into(),
            "frequency (Hz)".into(),
        ],
        poles,
    ));
    figs.add(
        "fig7_position.svg",
        plot(
            "Fig. 7: position and references",
            "position (m), height = −Z",
            vec![
                line(r7, "X", |r| r.pos_ned_m[0]),
                line(r7, "X ref", |r| r.ref_pos_ned_m[0]),
                line(r7, "Y", |r| r.pos_ned_m[1]),
                line(r7, "Y ref", |r| r.ref_pos_ned_m[1]),
                neg_line(r7, "height", |r| r.pos_ned_m[2]),
                neg_line(r7, "height ref", |r| r.ref_pos_ned_m[2]),
            ],
        ),
        "Fig. 7: X, Y and height following their references (m).",
    )?;
    figs.add(
        "fig7_attitude.svg",
        plot(
            "Fig. 7: attitude",
            "angle (deg)",
            vec![
                line(r7, "φ", |r| r.euler_deg[0]),
                line(r7, "θ", |r| r.euler_deg[1]),
                line(r7, "ψ", |r| r.euler_deg[2]),
                line(r7, "ψ ref", |r| r.ref_yaw_deg),
            ],
        ),
        "Fig. 7: roll, pitch and yaw (deg) with the yaw reference.",
    )?;
    figs.add(
        "fig7_commands.svg",
        plot(
            "Fig. 7: PWM commands",
            "PWM (µs)",
            (1..=4)
                .map(|i| line(r7, &format!("PWM {i}"), move |r| r.pwm_us[i - 1]))
                .collect(),
        ),
        "Fig. 7: the four PWM commands (µs), quantized to integer µs.",
    )?;

    figs.doc.push(Block::Heading(
        2,
        "Fig. 8, 9, 12 and Table III — every estimator on Fig. 7's flight".into(),
    ));
    figs.add(
        "fig8_complementary_yaw.svg",
        plot(
            "Fig. 8: complementary filters, yaw",
            "ψ (deg)",
            vec![
                line(r7, "truth", |r| r.euler_deg[2]),
                estimate_line(r7, "dcm-complementary", "dcm-complementary", 2),
                estimate_line(r7, "passive-complementary", "passive-complementary", 2),
            ],
        ),
        "Fig. 8: ψ of the two complementary filters without bias compensation against the truth (deg).",
    )?;
    figs.add(
        "fig9_passive_bias_errors.svg",
        plot(
            "Fig. 9: passive complementary filter with bias compensation, errors",
            "error (deg)",
            ["roll", "pitch", "yaw"]
                .iter()
                .enumerate()
                .map(|(k, a)| {
                    let mut l = error_line(r7, "passive-complementary-bias", k);
                    l.label = format!("{a} error");
                    l
                })
                .collect(),
        ),
        "Fig. 9: roll, pitch and yaw errors of the passive complementary filter with bias compensation (deg).",
    )?;
    figs.add(
        "fig12_kalman_yaw.svg",
        plot(
            "Fig. 12: Kalman filters, yaw",
            "ψ (deg)",
            vec![
                line(r7, "truth", |r| r.euler_deg[2]),
                estimate_line(r7, "linear-kf", "linear-kf", 2),
                estimate_line(r7, "ekf", "ekf", 2),
                estimate_line(r7, "mekf", "mekf", 2),
            ],
        ),
        "Fig. 12: ψ of the linear KF (bounded near 57°), the EKF and the MEKF against the truth (deg).",
    )?;
    figs.add(
        "fig12_roll_errors.svg",
        plot(
            "Roll error of every estimator",
            "φ error (deg)",
            s.table3.keys().map(|k| error_line(r7, k, 0)).collect(),
        ),
        "Roll error of every estimator on Fig. 7's flight (deg).",
    )?;
    let mut rows = vec![
        paper_row("linear KF", &paper_numbers::TABLE3_LINEAR_KF),
        paper_row("EKF", &paper_numbers::TABLE3_EKF),
    ];
    for (k, t) in &s.table3 {
        rows.push(euler_row(k, t, seeds));
    }
    figs.doc.push(Block::Table(euler_header(), rows));
    figs.doc.push(Block::Paragraph(format!(
        "The linear KF's largest |ψ̂| is {:.1}° while the true |ψ| reaches {:.1}°: it linearizes sin ψ ≈ ψ and cannot pass about 57° (1 rad), as the paper finds. \
         Differences from the paper: our flight is ours (the paper's references are not given numerically), so the error levels depend on how hard it accelerates; \
         the accelerometer senses those accelerations and the lever arm r, which is what the EKF's φ, θ errors mostly are.",
        s.linear_kf_max_abs_yaw_deg, s.true_max_abs_yaw_deg
    )));

    figs.doc.push(Block::Paragraph(
        "The same flight with DESIGN's noise reading instead of the paper's: each white-noise sample with variance PSD · fs at 100 Hz, ten times the paper's per-sample std (3 m/s² on the accelerometer). Filters tuned as the paper's (R_k = the PSD numbers) then trust the accelerometer far too much; the complementary filters, whose gains are bandwidths, hold up.".into(),
    ));
    let rows: Vec<Vec<String>> = s
        .table3_design_noise
        .iter()
        .map(|(k, t)| euler_row(k, t, seeds))
        .collect();
    figs.doc.push(Block::Table(euler_header(), rows));
    figs.doc.push(Block::Heading(
        2,
        "Tables IV–VI — the EKF held still with motors on (simulated)".into(),
    ));
    let t4: Vec<(&str, &HeldRow)> = s.table4.iter().map(|(k, v)| (k.as_str(), v)).collect();
    let mut rows = vec![vec![
        "paper".into(),
        "φ = 0".into(),
        f3(paper_numbers::TABLE4[0].0),
        f3(paper_numbers::TABLE4[0].1),
        "θ = 0".into(),
        f3(paper_numbers::TABLE4[1].0),
        f3(paper_numbers::TABLE4[1].1),
    ]];
    rows.extend(held_rows(&t4, seeds, &[0, 1]));
    let h2: Vec<String> = ["test", "φ", "φ̂ (deg)", "φ std (deg)", "θ", "θ̂ (deg)", "θ std (deg)"]
        .iter()
        .map(|x| x.to_string())
        .collect();
    figs.doc.push(Block::Paragraph("Table IV, held level:".into()));
    figs.doc.push(Block::Table(h2.clone(), rows));
    let mut rows: Vec<Vec<String>> = paper_numbers::TABLE5
        .iter()
        .map(|((r, p), v)| {
            vec![
                "paper".into(),
                format!("φ = {r}"),
                f3(v[0]),
                f3(v[1]),
                format!("θ = {p}"),
                f3(v[2]),
                f3(v[3]),
            ]
        })
        .collect();
    let t5: Vec<(&str, &HeldRow)> = s
        .table4
        .iter()
        .chain(s.table5.iter())
        .map(|(k, v)| (k.as_str(), v))
        .collect();
    rows.extend(held_rows(&t5, seeds, &[0, 1]));
    figs.doc
        .push(Block::Paragraph("Table V, held at different references:".into()));
    figs.doc.push(Block::Table(h2, rows));
    let mut rows: Vec<Vec<String>> = paper_numbers::TABLE6
        .iter()
        .map(|(p, m, sd)| vec!["paper".into(), format!("ψ = {p}"), f3(*m), f3(*sd)])
        .collect();
    let mut t6: Vec<(&str, &HeldRow)> = s.table6.iter().map(|(k, v)| (k.as_str(), v)).collect();
    t6.sort_by(|a, b| a.1.true_deg[2].total_cmp(&b.1.true_deg[2]));
    rows.extend(held_rows(&t6, seeds, &[2]));
    figs.doc.push(Block::Paragraph("Table VI, heading:".into()));
    figs.doc.push(Block::Table(
        ["test", "ψ", "ψ̂ (deg)", "ψ std (deg)"]
            .iter()
            .map(|x| x.to_string())
            .collect(),
        rows,
    ));
    figs.doc.push(Block::Paragraph(
        "The paper's means carry its hand alignment (a few degrees of heading, section IV-A); ours start from the calibration routine at the true attitude, so our means sit at the truth plus the filter's residual bias. Its std's are from the real sensors; ours from the identified noise PSDs.".into(),
    ));

    figs.doc.push(Block::Heading(
        2,
        "Fig. 14 and Table VII — 8-state DLQR with estimator feedback, hover at 1 m".into(),
    ));
    let mut rows = vec![paper_row("EKF feedback", &paper_numbers::TABLE7)];
    for (k, t) in &s.table7 {
        rows.push(euler_row(&format!("{k} feedback"), t, seeds));
    }
    figs.doc.push(Block::Table(euler_header(), rows));
    figs.doc.push(Block::Paragraph(format!(
        "With DESIGN's noise reading (variance = PSD · fs at 100 Hz) the same loop gives:{}",
        if s.table7_design_noise_diverged.is_empty() {
            String::new()
        } else {
            format!(
                " (diverged with {} feedback in some seed)",
                s.table7_design_noise_diverged.join(", ")
            )
        }
    )));
    let rows: Vec<Vec<String>> = s
        .table7_design_noise
        .iter()
        .map(|(k, t)| euler_row(&format!("{k} feedback"), t, seeds))
        .collect();
    figs.doc.push(Block::Table(euler_header(), rows));
    figs.doc.push(Block::Paragraph(
        "Differences from the paper: our heading error in this loop is the compass noise the eq. (26) EKF follows (R = 0.01 rad², Q = 0.1 per step), 0.35° under the paper's noise reading; the paper's 0.70° is about twice that, which nothing it states explains. Our φ, θ errors come from the accelerometer noise the EKF passes, as the paper's do.".into(),
    ));
    for r in &runs.table7 {
        let fb = r.filters.first().map(|f| f.kind.name()).unwrap_or("?");
        figs.add(
            &format!("fig14_{fb}.svg"),
            plot(
                &format!("Fig. 14: hover at 1 m with {fb} feedback"),
                "angle (deg), height (m × 10)",
                vec![
                    line(r, "φ", |r| r.euler_deg[0]),
                    estimate_line(r, &format!("φ̂ {fb}"), fb, 0),
                    line(r, "θ", |r| r.euler_deg[1]),
                    estimate_line(r, &format!("θ̂ {fb}"), fb, 1),
                    line(r, "ψ", |r| r.euler_deg[2]),
                    Line {
                        label: "height × 10".into(),
                        x: r.series.t_s().into(),
                        y: field(r, |row| -10.0 * row.pos_ned_m[2]),
                    },
                ],
            ),
            &format!(
                "Fig. 14: attitude (deg), its {fb} estimate and the height (m × 10) in hover with estimator feedback."
            ),
        )?;
    }

    figs.doc.push(Block::Heading(
        2,
        "Fig. 15 — from 0.2 rad on every angle and 2 m height".into(),
    ));
    let st = |x: Option<f64>| x.map_or("did not settle".to_string(), |t| format!("{t:.2} s"));
    figs.doc.push(Block::Table(
        ["range finder", "settling time", "seeds settled", "saturated"]
            .iter()
            .map(|x| x.to_string())
            .collect(),
        vec![
            vec![
                "real (Fig. 3 curve)".into(),
                st(s.fig15.settling_time_s),
                format!("{}/{seeds}", s.fig15.settled_seeds),
                format!(
                    "{} ({} samples in trial 0)",
                    s.fig15.range_finder_saturated, s.fig15.saturated_samples_trial0
                ),
            ],
            vec![
                "idealized (paper)".into(),
                st(s.fig15_ideal.settling_time_s),
                format!("{}/{seeds}", s.fig15_ideal.settled_seeds),
                format!("{}", s.fig15_ideal.range_finder_saturated),
            ],
        ],
    ));
    figs.doc.push(Block::Paragraph(
        "Settling: the true height within 10 cm (10 % of the step) of 1 m and every angle within 2° (the loop's noise floor with EKF feedback is about ±1.5°), to the end of the run. The real IR sensor's curve reaches ADC 0 at about 1.55 m, so it cannot see the 2 m start: it reads saturated until the vehicle descends into its range, which the paper's idealized sensor does not show.".into(),
    ));
    for r in &runs.fig15 {
        figs.add(
            &format!("{}.svg", r.name.replace('-', "_")),
            plot(
                &format!("Fig. 15 ({})", r.name),
                "angle (deg), height (m × 10)",
                vec![
                    line(r, "φ", |r| r.euler_deg[0]),
                    line(r, "θ", |r| r.euler_deg[1]),
                    line(r, "ψ", |r| r.euler_deg[2]),
                    Line {
                        label: "height × 10".into(),
                        x: r.series.t_s().into(),
                        y: field(r, |row| -10.0 * row.pos_ned_m[2]),
                    },
                    Line {
                        label: "range finder × 10".into(),
                        x: r.series.t_s().into(),
                        y: field(r, |row| 10.0 * row.range_height_m),
                    },
                ],
            ),
            &format!(
                "Fig. 15 ({}): attitude (deg), true height and the range finder's height (m × 10).",
                r.name
            ),
        )?;
    }
    analysis_section(&mut figs, s)?;
    figs.doc.push(Block::Heading(2, "Files".into()));
    figs.doc.push(Block::Paragraph(
        "`summary.json` holds every table number; `fig7.csv`, `table7-*.csv` and `fig15-*.csv` hold every series of trial 0 (truth, estimates, sensor readings, commands, motor speeds).".into(),
    ));

    write_atomic(&dir.join("fig7.csv"), runs.fig7.series.to_csv().as_bytes())?;
    for r in runs.table7.iter().chain(runs.fig15.iter()) {
        write_atomic(&dir.join(format!("{}.csv", r.name)), r.series.to_csv().as_bytes())?;
    }
    write_atomic(&dir.join("summary.json"), serde_json::to_string_pretty(s)?.as_bytes())?;
    write_atomic(&dir.join("report.md"), doc.to_markdown().as_bytes())?;
    write_atomic(
        &dir.join("report.html"),
        doc.to_html("hoverlab paper report").as_bytes(),
    )?;
    Ok(())
}

fn outcome_section(doc: &mut Doc, s: &Summary) {
    doc.push(Block::Heading(2, "Outcomes".into()));
    let not_ok: Vec<&hoverlab_sim::paper::TrialOutcome> = s.outcomes.iter().filter(|o| !o.outcome.is_ok()).collect();
    doc.push(Block::Paragraph(format!(
        "Every closed-loop trial is checked after each physics step for ground contact (crashed), tilt beyond 60° (lost control), NaN or a state bound (diverged). Paper experiments: {} of {} trials `ok`{}. Design-noise variants: {} of {} `ok`.",
        s.outcomes.len() - not_ok.len(),
        s.outcomes.len(),
        if not_ok.is_empty() {
            String::new()
        } else {
            format!(
                " — not ok: {}",
                not_ok
                    .iter()
                    .map(|o| format!("{} trial {} {}", o.experiment, o.trial, o.outcome))
                    .collect::<Vec<_>>()
                    .join("; ")
            )
        },
        s.design_noise_outcomes.iter().filter(|o| o.outcome.is_ok()).count(),
        s.design_noise_outcomes.len()
    )));
}

fn rate_row(design: &str, name: &str, c: &hoverlab_sim::analysis::ControllerAnalysis) -> Vec<String> {
    let mut row = vec![design.to_string(), name.to_string()];
    row.push(c.continuous.as_ref().map_or("—".into(), |cl| {
        format!(
            "{:.3} ({:.3} at {:.1} Hz)",
            cl.stability_measure, cl.min_damping, cl.min_damping_frequency_hz
        )
    }));
    for hz in [1000.0, 250.0, 100.0, 50.0] {
        row.push(c.sampled.iter().find(|r| r.rate_hz == hz).map_or("—".into(), |r| {
            format!(
                "{:.4}{}",
                r.closed_loop.stability_measure,
                if r.closed_loop.stable { "" } else { " **unstable**" }
            )
        }));
    }
    row
}

fn margin_rows(design: &str, name: &str, m: &hoverlab_design::analysis::LoopMargins) -> Vec<Vec<String>> {
    let f = |x: Option<f64>, k: f64, d: usize| x.map_or("none".into(), |v| format!("{:.d$}", v * k));
    let names = ["PWM1", "PWM2", "PWM3", "PWM4", "all four"];
    names
        .iter()
        .zip(m.per_input.iter().chain(std::iter::once(&m.all_inputs)))
        .map(|(input, x)| {
            vec![
                design.to_string(),
                name.to_string(),
                input.to_string(),
                f(x.gain_margin_upper, 1.0, 3),
                f(x.gain_margin_lower, 1.0, 3),
                f(x.phase_margin_deg, 1.0, 2),
                f(x.delay_margin_s, 1e3, 2),
                match x.multiloop_disk_margin {
                    None => format!("{:.3}", x.disk_margin),
                    Some(a) => format!("{:.3} / {a:.3}", x.disk_margin),
                },
            ]
        })
        .collect()
}

fn analysis_section(figs: &mut Figures, s: &Summary) -> Result<()> {
    figs.doc
        .push(Block::Heading(2, "Control analysis on the plant as flown".into()));
    figs.doc.push(Block::Paragraph(format!(
        "The paper designs both controllers on its rigid model (eq. 13), in which the rotors follow the PWM at once. The vehicle it flies has the motor lag of eq. (12) (τ = {} s) and a zero-order hold at the control rate. Below, each controller on that plant (16 states: eq. 13 plus the four rotor speeds): the continuous loop's largest real part and least damping, the sampled loop's spectral radius at each rate (the 12-state gain as designed; the DLQR designed at each rate, on the 8-state loop), and the margins with the loop broken at each PWM input (the others closed) and at all four at once (the same gain, phase or delay on each). Latency {} s. The lag-aware design (controller file `plant = \"lag\"`) is designed on the lagged plant and estimates the rotor speeds from the commands it sends. Margins agree with python-control's to 1e-6 (`crates/design/tests/margins.rs`). The margin-vs-simulator and rate-vs-simulator tests are `crates/sim/tests/margins_predict.rs` and `sampling_predict.rs`.",
        s.as_flown.motor_tau_s, s.as_flown.latency_s
    )));
    let mut rows = Vec::new();
    for (design, a) in [("paper (rigid)", &s.as_flown), ("lag-aware", &s.as_flown_lag)] {
        rows.push(rate_row(design, "12-state LQR", &a.lqr12));
        rows.push(rate_row(design, "8-state DLQR", &a.dlqr8));
    }
    figs.doc.push(Block::Table(
        [
            "design",
            "controller",
            "continuous max Re (least ζ)",
            "ρ 1 kHz",
            "ρ 250 Hz",
            "ρ 100 Hz",
            "ρ 50 Hz",
        ]
        .iter()
        .map(|x| x.to_string())
        .collect(),
        rows,
    ));
    let mut rows = Vec::new();
    for (design, a) in [("paper (rigid)", &s.as_flown), ("lag-aware", &s.as_flown_lag)] {
        rows.extend(margin_rows(design, "12-state LQR (continuous)", &a.lqr12.margins));
        rows.extend(margin_rows(design, "8-state DLQR (50 Hz)", &a.dlqr8.margins));
    }
    figs.doc.push(Block::Table(
        [
            "design",
            "loop",
            "broken at",
            "GM upper",
            "GM lower",
            "PM (deg)",
            "delay margin (ms)",
            "disk α",
        ]
        .iter()
        .map(|x| x.to_string())
        .collect(),
        rows,
    ));
    for (prefix, a) in [("analysis_", &s.as_flown), ("analysis_lag_", &s.as_flown_lag)] {
        for w in analysis_plots::write_all(figs.dir, a, prefix)? {
            let caption = if prefix == "analysis_lag_" {
                format!("Lag-aware design — {}", w.caption)
            } else {
                format!("Paper design — {}", w.caption)
            };
            figs.doc.push(Block::Figure {
                file: w.file,
                svg: w.svg,
                caption,
            });
        }
    }
    Ok(())
}
