//! The report of `hoverlab paper`, one function per section of the paper: the identification
//! (section II, [`identification`]), Fig. 7 ([`flight`]), the estimators of Figs. 8, 9, 12 and
//! Tables III–VI ([`estimators`]), estimator feedback (Fig. 14, Table VII, Fig. 15,
//! [`feedback`]) and the control analysis on the plant as flown ([`analysis`]). The paper's
//! numbers beside ours come from [`hoverlab_sim::paper_numbers`].

pub mod analysis;
pub mod estimators;
pub mod feedback;
pub mod flight;
pub mod identification;
pub mod series;

use super::Figures;
use super::doc::{Block, Doc};
use crate::common::write_atomic;
use anyhow::Result;
use hoverlab_model::Vehicle;
use hoverlab_sim::paper::{FigureRuns, Summary};
use hoverlab_sim::scenario::Rates;
use std::path::Path;

/// Write the whole report into `dir`: `report.md` and `report.html` (the same content), one SVG
/// per figure, `summary.json` and the CSV of every series of trial 0.
pub fn write_report(dir: &Path, s: &Summary, runs: &FigureRuns, vehicle: &Vehicle) -> Result<()> {
    std::fs::create_dir_all(dir)?;
    let mut doc = Doc::default();
    let mut figs = Figures { dir, doc: &mut doc };
    introduction(&mut figs, s);
    assumptions(&mut figs, vehicle);
    outcomes(&mut figs, s);
    identification::section(&mut figs, vehicle)?;
    flight::fig7(&mut figs, s, &runs.fig7)?;
    estimators::table3(&mut figs, s, &runs.fig7)?;
    estimators::tables4_to_6(&mut figs, s);
    feedback::table7(&mut figs, s, &runs.table7)?;
    feedback::fig15(&mut figs, s, &runs.fig15)?;
    analysis::section(&mut figs, s)?;
    files(&mut figs);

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

fn introduction(figs: &mut Figures, s: &Summary) {
    figs.push(Block::Heading(
        1,
        "hoverlab — the paper's experiments, reproduced".into(),
    ));
    figs.push(Block::Paragraph(format!(
        "B. S. M. Henriques, *Estimation and Control of a Quadrotor Attitude*: every simulation and table, \
         run by `hoverlab paper` over {} seed(s) in {:.1} s. Where our number has ± it is the mean ± std over seeds. \
         Each table puts the paper's number beside ours. In the HTML report every figure is interactive: \
         drag to zoom the x axis, the mouse wheel to zoom, shift-drag to pan, double-click to reset, \
         click a legend entry to hide or show its series; the SVG files beside it are the same figures for print.",
        s.seeds, s.elapsed_s
    )));
}

/// What the paper does not say and we chose, built from the code's own values.
fn assumptions(figs: &mut Figures, vehicle: &Vehicle) {
    let rates = Rates::default();
    let g = &vehicle.rigid_body;
    let omega0 = (g.mass_kg * g.g0_m_s2 / (4.0 * vehicle.propeller.thrust_coeff)).sqrt();
    let inertia = g.inertia_kg_m2.map(|x| format!("{x:.5}")).join(", ");
    let hard_iron = vehicle.compass.hard_iron_bias.map(|x| format!("{x}")).join(", ");
    let [lo, hi] = vehicle.range_finder.valid_range_cm;
    figs.push(Block::Heading(2, "Assumptions".into()));
    figs.push(Block::List(vec![
        format!(
            "Rates (the paper gives none): physics {} Hz (RK4), sensors and estimators {} Hz, controller and PWM {} Hz; the DLQR is designed at Ts = {} s.",
            rates.physics_hz,
            rates.sensor_hz,
            rates.control_hz,
            1.0 / rates.control_hz
        ),
        format!(
            "Vehicle: the paper's prototype (mass {} kg, K_T {:e}, K {} m, dead zones, PWM_0, gains, τ {} s, noise PSDs). Assumed: inertia ({inertia}) kg·m² and arm {} m (from eq. 13b's ratios), static-curve vertex {} rad/s, gyro bias N(0, {} °/s) plus a random walk of {} °/s/√s, compass hard-iron bias ({hard_iron}), range-finder ADC noise {} counts and valid range {lo}–{hi} cm.",
            g.mass_kg,
            vehicle.propeller.thrust_coeff,
            vehicle.propeller.yaw_moment_coeff_m,
            vehicle.motors.tau_s,
            g.arm_m,
            vehicle.motors.omega_max_rad_s,
            vehicle.gyro.bias_initial_std_deg_s,
            vehicle.gyro.bias_random_walk_deg_s_sqrt_s,
            vehicle.range_finder.noise_std_counts,
        ),
        format!(
            "Hover speed ω0 = sqrt(m g0 / (4 K_T)) = {omega0:.1} rad/s (the paper omits the square root)."
        ),
        format!(
            "Every run starts with the paper's initialization routine: {} s with the vehicle held still and the motors on, giving the gyro bias and the initial attitude to every estimator.",
            hoverlab_sim::experiments::fig7().calibration_s
        ),
        "The 12-state LQR is designed at ψ = 0; its position error is applied in the yaw-aligned frame (world error rotated by −ψ), so translations while rotated stay stable.".into(),
        "The accelerometer is specific force (reads (0, 0, −g) level at rest); the paper's D matrix has the opposite sign on its accelerometer rows; we follow the physics.".into(),
        "EKF measurement vector and the mapping of eq. (23)'s six R entries: see the crate docs of `hoverlab_flight::estimators::ekf`.".into(),
        "The held-still tables (IV–VI) are simulated: the vehicle fixed at the attitude with motors on (the sensor noise of section II-C), 20 s after the calibration; the paper's numbers are from the real prototype, ours from its model.".into(),
        "Section II's bench data are simulated from the prototype's model (the paper's data are not published) and fitted by `hoverlab identify`'s code.".into(),
    ]));
}

fn outcomes(figs: &mut Figures, s: &Summary) {
    figs.push(Block::Heading(2, "Outcomes".into()));
    let not_ok: Vec<&hoverlab_sim::paper::TrialOutcome> = s.outcomes.iter().filter(|o| !o.outcome.is_ok()).collect();
    figs.push(Block::Paragraph(format!(
        "Every closed-loop trial is checked after each physics step for ground contact (crashed), tilt beyond {}° (lost control), NaN or a state bound (diverged). Paper experiments: {} of {} trials `ok`{}. Design-noise variants: {} of {} `ok`.",
        hoverlab_sim::scenario::TILT_LIMIT_DEFAULT_DEG,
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

fn files(figs: &mut Figures) {
    figs.push(Block::Heading(2, "Files".into()));
    figs.push(Block::Paragraph(
        "`summary.json` holds every table number; `fig7.csv`, `table7-*.csv` and `fig15-*.csv` hold every series of trial 0 at full resolution (truth, estimates, sensor readings, commands, motor speeds); the interactive figures show them decimated for display (per bucket of samples the minimum and maximum of every line, so no peak is lost).".into(),
    ));
}
