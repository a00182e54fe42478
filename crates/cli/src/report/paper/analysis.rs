//! The control analysis on the plant as flown (the motor lag of eq. 12 and a zero-order hold):
//! spectral radius per rate, margins per input and at all four, and the analysis figures, for
//! the paper's design and the lag-aware one.

use crate::report::Figures;
use crate::report::analysis_plots;
use crate::report::doc::{Block, Figure};
use anyhow::Result;
use hoverlab_sim::paper::Summary;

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

/// The control-analysis section.
pub fn section(figs: &mut Figures, s: &Summary) -> Result<()> {
    figs.push(Block::Heading(2, "Control analysis on the plant as flown".into()));
    figs.push(Block::Paragraph(format!(
        "The paper designs both controllers on its rigid model (eq. 13), in which the rotors follow the PWM at once. The vehicle it flies has the motor lag of eq. (12) (τ = {} s) and a zero-order hold at the control rate. Below, each controller on that plant (16 states: eq. 13 plus the four rotor speeds): the continuous loop's largest real part and least damping, the sampled loop's spectral radius at each rate (the 12-state gain as designed; the DLQR designed at each rate, on the 8-state loop), and the margins with the loop broken at each PWM input (the others closed) and at all four at once (the same gain, phase or delay on each). Latency {} s. The lag-aware design (controller file `plant = \"lag\"`) is designed on the lagged plant and estimates the rotor speeds from the commands it sends. Margins agree with python-control's to 1e-6 (`crates/design/tests/margins.rs`). The margin-vs-simulator and rate-vs-simulator tests are `crates/sim/tests/margins_predict.rs` and `sampling_predict.rs`.",
        s.as_flown.motor_tau_s, s.as_flown.latency_s
    )));
    let mut rows = Vec::new();
    for (design, a) in [("paper (rigid)", &s.as_flown), ("lag-aware", &s.as_flown_lag)] {
        rows.push(rate_row(design, "12-state LQR", &a.lqr12));
        rows.push(rate_row(design, "8-state DLQR", &a.dlqr8));
    }
    figs.push(Block::Table(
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
    figs.push(Block::Table(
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
            figs.push(Block::Figure(Figure {
                file: Some(w.file),
                chart: w.chart,
                caption,
            }));
        }
    }
    Ok(())
}
