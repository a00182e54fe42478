//! Estimator feedback: Fig. 14 and Table VII (the 8-state DLQR of eq. 25 with EKF feedback,
//! eq. 26 tuning, hover at 1 m) and Fig. 15 (from 0.2 rad on every angle and 2 m height, the
//! real and the idealized range finder).

use super::estimators::{euler_header, euler_row, paper_row};
use super::series::{estimate_line, field, line};
use crate::report::doc::Block;
use crate::report::format::seconds_or;
use crate::report::plot::Line;
use crate::report::{Figures, header, time_plot};
use anyhow::Result;
use hoverlab_sim::closed_loop::RunOutput;
use hoverlab_sim::paper::Summary;
use hoverlab_sim::paper_numbers as paper;

/// Table VII and a Fig. 14 per feedback estimator.
pub fn table7(figs: &mut Figures, s: &Summary, runs: &[RunOutput]) -> Result<()> {
    figs.push(Block::Heading(
        2,
        "Fig. 14 and Table VII — 8-state DLQR with estimator feedback, hover at 1 m".into(),
    ));
    let mut rows = vec![paper_row("EKF feedback", &paper::TABLE7_EKF)];
    rows.extend(
        s.table7
            .iter()
            .map(|(k, t)| euler_row(&format!("{k} feedback"), t, s.seeds)),
    );
    figs.push(Block::Table(euler_header(), rows));
    figs.push(Block::Paragraph(format!(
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
    let rows = s
        .table7_design_noise
        .iter()
        .map(|(k, t)| euler_row(&format!("{k} feedback"), t, s.seeds))
        .collect();
    figs.push(Block::Table(euler_header(), rows));
    figs.push(Block::Paragraph(format!(
        "Differences from the paper: our heading error in this loop is the compass noise the eq. (26) EKF follows (R = 0.01 rad², Q = 0.1 per step), 0.35° under the paper's noise reading; the paper's {:.2}° is about twice that, which nothing it states explains. Our φ, θ errors come from the accelerometer noise the EKF passes, as the paper's do.",
        paper::TABLE7_EKF[2].std_deg
    )));
    for r in runs {
        let fb = r.filters.first().map(|f| f.kind.name()).unwrap_or("?");
        figs.add(
            &format!("fig14_{fb}.svg"),
            time_plot(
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
    Ok(())
}

/// Fig. 15 with the real and the idealized range finder, and the settling times.
pub fn fig15(figs: &mut Figures, s: &Summary, runs: &[RunOutput]) -> Result<()> {
    let seeds = s.seeds;
    figs.push(Block::Heading(
        2,
        "Fig. 15 — from 0.2 rad on every angle and 2 m height".into(),
    ));
    let st = |x: Option<f64>| seconds_or(x, "did not settle");
    figs.push(Block::Table(
        header(&["range finder", "settling time", "seeds settled", "saturated"]),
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
    figs.push(Block::Paragraph(
        "Settling: the true height within 10 cm (10 % of the step) of 1 m and every angle within 2° (the loop's noise floor with EKF feedback is about ±1.5°), to the end of the run. The real IR sensor's curve reaches ADC 0 at about 1.55 m, so it cannot see the 2 m start: it reads saturated until the vehicle descends into its range, which the paper's idealized sensor does not show.".into(),
    ));
    for r in runs {
        figs.add(
            &format!("{}.svg", r.name.replace('-', "_")),
            time_plot(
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
    Ok(())
}
