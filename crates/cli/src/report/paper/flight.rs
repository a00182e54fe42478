//! Fig. 7: the 12-state LQR (eq. 14) on ideal states following X, Y, Z and ψ steps.

use super::series::{line, neg_line};
use crate::report::doc::Block;
use crate::report::{Figures, header, time_plot};
use anyhow::Result;
use hoverlab_sim::closed_loop::RunOutput;
use hoverlab_sim::paper::Summary;

/// The Fig. 7 section: closed-loop poles, position, attitude and PWM figures.
pub fn fig7(figs: &mut Figures, s: &Summary, r7: &RunOutput) -> Result<()> {
    figs.push(Block::Heading(2, "Fig. 7 — 12-state LQR with ideal sensors".into()));
    figs.push(Block::Paragraph(format!(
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
    figs.push(Block::Table(
        header(&["Re (1/s)", "Im (rad/s), ≥ 0", "damping ζ", "frequency (Hz)"]),
        poles,
    ));
    figs.add(
        "fig7_position.svg",
        time_plot(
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
        time_plot(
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
        time_plot(
            "Fig. 7: PWM commands",
            "PWM (µs)",
            (1..=4)
                .map(|i| line(r7, &format!("PWM {i}"), move |r| r.pwm_us[i - 1]))
                .collect(),
        ),
        "Fig. 7: the four PWM commands (µs), quantized to integer µs.",
    )
}
