//! Figs. 8, 9, 12 and Table III (every estimator on Fig. 7's flight) and Tables IV–VI (the EKF
//! held still with the motors on), the paper's numbers beside ours.

use super::series::{error_line, estimate_line, line};
use crate::report::doc::Block;
use crate::report::format::{f2, f3, pm};
use crate::report::{Figures, header, time_plot};
use anyhow::Result;
use hoverlab_sim::closed_loop::RunOutput;
use hoverlab_sim::paper::{EulerTable, HeldRow, Summary};
use hoverlab_sim::paper_numbers::{self as paper, HeldFigure, StdMean};

/// One of our rows of an Euler-error table (std and mean per angle).
pub fn euler_row(name: &str, t: &EulerTable, seeds: u64) -> Vec<String> {
    let mut r = vec![format!("`{name}` (ours)")];
    for a in [&t.roll, &t.pitch, &t.yaw] {
        r.push(pm(a.std_deg, a.seed_std.std_deg, seeds));
        r.push(pm(a.mean_deg, a.seed_std.mean_deg, seeds));
    }
    r
}

/// The paper's row of an Euler-error table.
pub fn paper_row(name: &str, v: &[StdMean; 3]) -> Vec<String> {
    let mut r = vec![format!("{name} (paper)")];
    for a in v {
        r.push(f2(a.std_deg));
        r.push(f2(a.mean_deg));
    }
    r
}

/// The header of an Euler-error table.
pub fn euler_header() -> Vec<String> {
    header(&[
        "estimator",
        "φ std (deg)",
        "φ mean (deg)",
        "θ std (deg)",
        "θ mean (deg)",
        "ψ std (deg)",
        "ψ mean (deg)",
    ])
}

/// Figs. 8, 9, 12 and Table III.
pub fn table3(figs: &mut Figures, s: &Summary, r7: &RunOutput) -> Result<()> {
    figs.push(Block::Heading(
        2,
        "Fig. 8, 9, 12 and Table III — every estimator on Fig. 7's flight".into(),
    ));
    figs.add(
        "fig8_complementary_yaw.svg",
        time_plot(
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
        time_plot(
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
        time_plot(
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
        time_plot(
            "Roll error of every estimator",
            "φ error (deg)",
            s.table3.keys().map(|k| error_line(r7, k, 0)).collect(),
        ),
        "Roll error of every estimator on Fig. 7's flight (deg); click a name in the legend to hide the noisy ones.",
    )?;
    let mut rows = vec![
        paper_row("linear KF", &paper::TABLE3_LINEAR_KF),
        paper_row("EKF", &paper::TABLE3_EKF),
    ];
    rows.extend(s.table3.iter().map(|(k, t)| euler_row(k, t, s.seeds)));
    figs.push(Block::Table(euler_header(), rows));
    figs.push(Block::Paragraph(format!(
        "The linear KF's largest |ψ̂| is {:.1}° while the true |ψ| reaches {:.1}°: it linearizes sin ψ ≈ ψ and cannot pass about {:.0}° (1 rad), as the paper finds. \
         Differences from the paper: our flight is ours (the paper's references are not given numerically), so the error levels depend on how hard it accelerates; \
         the accelerometer senses those accelerations and the lever arm r, which is what the EKF's φ, θ errors mostly are.",
        s.linear_kf_max_abs_yaw_deg,
        s.true_max_abs_yaw_deg,
        paper::LINEAR_KF_YAW_BOUND_DEG
    )));
    figs.push(Block::Paragraph(
        "The same flight with DESIGN's noise reading instead of the paper's: each white-noise sample with variance PSD · fs at 100 Hz, ten times the paper's per-sample std (3 m/s² on the accelerometer). Filters tuned as the paper's (R_k = the PSD numbers) then trust the accelerometer far too much; the complementary filters, whose gains are bandwidths, hold up.".into(),
    ));
    let rows = s
        .table3_design_noise
        .iter()
        .map(|(k, t)| euler_row(k, t, s.seeds))
        .collect();
    figs.push(Block::Table(euler_header(), rows));
    Ok(())
}

fn held_rows(rows: &[(&str, &HeldRow)], seeds: u64, axes: &[usize]) -> Vec<Vec<String>> {
    let names = ["φ", "θ", "ψ"];
    rows.iter()
        .map(|(label, r)| {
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
            row
        })
        .collect()
}

/// The paper's row of Tables IV–VI.
fn paper_held_row(figures: &[(&str, &HeldFigure)]) -> Vec<String> {
    let mut row = vec!["paper".to_string()];
    for (name, f) in figures {
        row.push(format!("{name} = {}", f.held_deg));
        row.push(f3(f.mean_estimate_deg));
        row.push(f3(f.std_deg));
    }
    row
}

/// Tables IV–VI.
pub fn tables4_to_6(figs: &mut Figures, s: &Summary) {
    let seeds = s.seeds;
    figs.push(Block::Heading(
        2,
        "Tables IV–VI — the EKF held still with motors on (simulated)".into(),
    ));
    let h2 = header(&["test", "φ", "φ̂ (deg)", "φ std (deg)", "θ", "θ̂ (deg)", "θ std (deg)"]);
    let t4: Vec<(&str, &HeldRow)> = s.table4.iter().map(|(k, v)| (k.as_str(), v)).collect();
    let mut rows = vec![paper_held_row(&[("φ", &paper::TABLE4[0]), ("θ", &paper::TABLE4[1])])];
    rows.extend(held_rows(&t4, seeds, &[0, 1]));
    figs.push(Block::Paragraph("Table IV, held level:".into()));
    figs.push(Block::Table(h2.clone(), rows));
    let mut rows: Vec<Vec<String>> = paper::TABLE5
        .iter()
        .map(|[r, p]| paper_held_row(&[("φ", r), ("θ", p)]))
        .collect();
    let t5: Vec<(&str, &HeldRow)> = s
        .table4
        .iter()
        .chain(s.table5.iter())
        .map(|(k, v)| (k.as_str(), v))
        .collect();
    rows.extend(held_rows(&t5, seeds, &[0, 1]));
    figs.push(Block::Paragraph("Table V, held at different references:".into()));
    figs.push(Block::Table(h2, rows));
    let mut rows: Vec<Vec<String>> = paper::TABLE6.iter().map(|f| paper_held_row(&[("ψ", f)])).collect();
    let mut t6: Vec<(&str, &HeldRow)> = s.table6.iter().map(|(k, v)| (k.as_str(), v)).collect();
    t6.sort_by(|a, b| a.1.true_deg[2].total_cmp(&b.1.true_deg[2]));
    rows.extend(held_rows(&t6, seeds, &[2]));
    figs.push(Block::Paragraph("Table VI, heading:".into()));
    figs.push(Block::Table(header(&["test", "ψ", "ψ̂ (deg)", "ψ std (deg)"]), rows));
    figs.push(Block::Paragraph(
        "The paper's means carry its hand alignment (a few degrees of heading, section IV-A); ours start from the calibration routine at the true attitude, so our means sit at the truth plus the filter's residual bias. Its std's are from the real sensors; ours from the identified noise PSDs.".into(),
    ));
}
