//! `hoverlab robustness`: the paper's hover (Table VII's loop) and a waypoint flight (the 12-state
//! LQR of Fig. 7 around a 1 m square) under wind and parameter uncertainty, over seeds, for every
//! design available — the paper's, the lag-aware one (issue 12), the LQI (issue 13 item 4; hover
//! only: the 12-state loop has no integral counterpart) and the LQI with the cascaded position
//! loop (issue 13 item 5; both flights) — with the nominal design flying every drawn vehicle; a report (Markdown, HTML, SVG, JSON) of success rate (outcome `ok`)
//! and errors, with the assumptions listed.
//!
//! Default conditions (the issue's): Dryden turbulence (MIL-F-8785C, [`hoverlab_sim::disturbance`])
//! of 1 m/s intensity on every axis, passing at 2 m/s, low-altitude scale lengths at 10 ft;
//! ±10 % mass, ±10 % each motor's k_i, ±20 % each motor's τ (uniform, [`hoverlab_sim::uncertainty`]);
//! the vehicle's drag assumed 0.4, 0.4, 0.1 N·s/m (body x, y, z) when its file has none.
//! `--scenario FILE` replaces them with the file's `[disturbance]`, `[uncertainty]`, `vehicle`,
//! `seed` and `[noise]`.

use super::simulate::load_scenario;
use crate::common::write_atomic;
use crate::report::chart::Chart;
use crate::report::doc::{Block, Doc, Figure};
use crate::report::plot::{Line, Plot, render_svg};
use anyhow::{Context, Result};
use hoverlab_design::paper::{ControllerConfig, DesignPlant};
use hoverlab_flight::estimators::FilterKind;
use hoverlab_model::Vehicle;
use hoverlab_sim::disturbance::{DisturbanceConfig, Turbulence};
use hoverlab_sim::experiments;
use hoverlab_sim::monte_carlo::{McSummary, Spread, TrialStats, run_stats, summarize};
use hoverlab_sim::scenario::{PositionConfig, PositionKind, Setpoint};
use hoverlab_sim::uncertainty::UncertaintyConfig;
use hoverlab_sim::{Designed, Scenario};
use serde::Serialize;
use std::path::PathBuf;

/// Arguments of `hoverlab robustness`.
#[derive(clap::Args)]
pub struct Args {
    /// Scenario file whose `[disturbance]`, `[uncertainty]`, `vehicle`, `seed` and `[noise]` replace
    /// the defaults (Dryden 1 m/s, ±10 % mass, ±10 % k_i, ±20 % τ).
    #[arg(long, value_name = "FILE")]
    scenario: Option<PathBuf>,
    /// Trials per flight and design (seed streams 0..N), in parallel.
    #[arg(long, default_value_t = 100)]
    seeds: u64,
    /// Directory for robustness.md, robustness.html, the SVG plots and robustness.json.
    #[arg(long)]
    out: PathBuf,
}

/// The default drag of the study's vehicle (N·s/m, body x, y, z) when the vehicle file has none:
/// of the order of a 1 kg quadrotor's rotor drag (Faessler et al., IEEE RA-L 2018). Assumed.
pub const ASSUMED_DRAG_N_S_M: [f64; 3] = [0.4, 0.4, 0.1];

/// The conditions of the study.
#[derive(Clone, Debug, Serialize)]
struct Conditions {
    seed: u64,
    noise: hoverlab_sim::scenario::Noise,
    disturbance: DisturbanceConfig,
    uncertainty: UncertaintyConfig,
    drag_n_s_m: [f64; 3],
    drag_assumed: bool,
}

/// The default conditions.
fn default_disturbance() -> DisturbanceConfig {
    DisturbanceConfig {
        turbulence: Some(Turbulence {
            intensity_m_s: Some(1.0),
            speed_m_s: Some(2.0),
            ..Turbulence::default()
        }),
        ..DisturbanceConfig::default()
    }
}

fn default_uncertainty() -> UncertaintyConfig {
    UncertaintyConfig {
        mass_rel: 0.10,
        motor_gain_rel: 0.10,
        motor_tau_rel: 0.20,
        ..UncertaintyConfig::default()
    }
}

/// The two flights under the conditions: Table VII's hover (first) and the waypoint square.
fn flights(c: &Conditions) -> Vec<Scenario> {
    let mut hover = experiments::table7(FilterKind::Ekf);
    hover.name = "hover".into();
    let mut square = experiments::fig7();
    square.name = "waypoints".into();
    square.duration_s = 25.0;
    square.estimators.alongside.clear();
    let sp = |t_s: f64, x: f64, y: f64| Setpoint {
        t_s,
        x_m: Some(x),
        y_m: Some(y),
        z_m: Some(-1.0),
        ..Setpoint::default()
    };
    square.reference = vec![
        sp(0.0, 0.0, 0.0),
        sp(5.0, 1.0, 0.0),
        sp(10.0, 1.0, 1.0),
        sp(15.0, 0.0, 1.0),
        sp(20.0, 0.0, 0.0),
    ];
    let mut out = vec![hover, square];
    for sc in &mut out {
        sc.seed = c.seed;
        sc.noise = c.noise;
        sc.disturbance = c.disturbance.clone();
        sc.uncertainty = c.uncertainty;
    }
    out
}

/// How a design flies: the paper's DLQR (8-state hover, 12-state waypoints), the LQI of
/// `[integral]` in its place, or the LQI with the cascaded position loop of `[position]`.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Loop {
    /// the scenario's own controller (dlqr8 / lqr12) with the design's gains
    Dlqr,
    /// `[integral]` (issue 13 item 4: accumulators on Z and ψ, conditional anti-windup,
    /// thrust-priority mixer) in place of the 8-state DLQR; no 12-state counterpart
    Lqi,
    /// `[integral]` + `[position] kind = "cascaded"` (issue 13 item 5): the outer position LQI
    /// gives the roll and pitch set-points of the 8-state LQI, fed by the EKF and the position
    /// sensor's filter; on the waypoint flight it flies Table VII's 8-state loop along the square
    LqiPosition,
}

/// A design of the study: its name, controller configuration and loop.
fn designs() -> Vec<(&'static str, ControllerConfig, Loop)> {
    vec![
        ("paper", ControllerConfig::default(), Loop::Dlqr),
        (
            "lag-aware",
            ControllerConfig {
                plant: DesignPlant::Lag,
                ..ControllerConfig::default()
            },
            Loop::Dlqr,
        ),
        ("lqi", ControllerConfig::default(), Loop::Lqi),
        ("lqi+position", ControllerConfig::default(), Loop::LqiPosition),
    ]
}

/// The scenario design `lp` flies for flight `sc`, or `None` when it has no counterpart: the
/// LQI replaces the 8-state DLQR, so the 12-state waypoint loop has none; the position loop
/// drives the 8-state loop of the hover (`hover`) along the flight's reference.
fn flown(sc: &Scenario, hover: &Scenario, lp: Loop) -> Option<Scenario> {
    let dlqr8 = sc.controller.kind == hoverlab_sim::scenario::ControllerKind::Dlqr8;
    match lp {
        Loop::Dlqr => Some(sc.clone()),
        Loop::Lqi => dlqr8.then(|| Scenario {
            integral: Some(Default::default()),
            ..sc.clone()
        }),
        Loop::LqiPosition => Some(Scenario {
            name: sc.name.clone(),
            duration_s: sc.duration_s,
            reference: sc.reference.clone(),
            integral: Some(Default::default()),
            position: Some(PositionConfig {
                kind: PositionKind::Cascaded,
                ..PositionConfig::default()
            }),
            ..hover.clone()
        }),
    }
}

/// The result of one flight and design.
#[derive(Serialize)]
struct Cell {
    flight: String,
    design: String,
    summary: McSummary,
    trials: Vec<TrialStats>,
}

/// Run the study and write the report.
pub fn run(args: Args) -> Result<()> {
    anyhow::ensure!(args.seeds >= 1, "--seeds must be at least 1");
    let (mut vehicle, mut c) = match &args.scenario {
        None => (
            Vehicle::default(),
            Conditions {
                seed: 1,
                noise: experiments::table7(FilterKind::Ekf).noise,
                disturbance: default_disturbance(),
                uncertainty: default_uncertainty(),
                drag_n_s_m: [0.0; 3],
                drag_assumed: false,
            },
        ),
        Some(p) => {
            let l = load_scenario(p, None)?;
            (
                l.vehicle,
                Conditions {
                    seed: l.sc.seed,
                    noise: l.sc.noise,
                    disturbance: l.sc.disturbance,
                    uncertainty: l.sc.uncertainty,
                    drag_n_s_m: [0.0; 3],
                    drag_assumed: false,
                },
            )
        }
    };
    if vehicle.drag.linear_n_s_m.iter().all(|x| *x == 0.0) {
        vehicle.drag.linear_n_s_m = ASSUMED_DRAG_N_S_M;
        c.drag_assumed = true;
    }
    c.drag_n_s_m = vehicle.drag.linear_n_s_m;
    let started = std::time::Instant::now();
    let mut cells = Vec::new();
    let mut skipped = Vec::new();
    let all = flights(&c);
    for flight in &all {
        for (name, config, lp) in designs() {
            let Some(sc) = flown(flight, &all[0], lp) else {
                skipped.push(format!("{} / {name}", flight.name));
                continue;
            };
            let designed = Designed::with_config(&vehicle, &config, sc.rates.control_hz)
                .with_context(|| format!("design `{name}`"))?;
            let trials = run_stats(&sc, &vehicle, &designed, args.seeds, &|| {})
                .with_context(|| format!("flight `{}`, design `{name}`", sc.name))?;
            cells.push(Cell {
                flight: sc.name.clone(),
                design: name.into(),
                summary: summarize(&trials),
                trials,
            });
        }
    }
    let elapsed = started.elapsed().as_secs_f64();
    write_report(&args, &c, &cells, &skipped)?;
    for cell in &cells {
        outln!("{} / {}:", cell.flight, cell.design);
        super::simulate::print_summary(&cell.summary)?;
    }
    outln!(
        "{} trials in {elapsed:.1} s; report: {}",
        cells.len() as u64 * args.seeds,
        args.out.join("robustness.html").display()
    );
    Ok(())
}

/// `(a, b, c)` with each number as Rust's `Display` writes it.
fn triple(v: &[f64; 3]) -> String {
    format!("({}, {}, {})", v[0], v[1], v[2])
}

fn fmt_spread(s: &Option<Spread>, digits: usize) -> [String; 3] {
    match s {
        Some(s) => [s.mean, s.p95, s.worst].map(|x| format!("{x:.digits$}")),
        None => ["no data".into(), "—".into(), "—".into()],
    }
}

fn write_report(args: &Args, c: &Conditions, cells: &[Cell], skipped: &[String]) -> Result<()> {
    let mut doc = Doc::default();
    doc.push(Block::Heading(
        1,
        "hoverlab — robustness under wind and uncertainty".into(),
    ));
    doc.push(Block::Paragraph(format!(
        "`hoverlab robustness --seeds {}`: {} trials per flight and design. Each trial flies a vehicle \
         drawn from the spreads below with the controller designed for the nominal vehicle. Success = outcome `ok` \
         (no ground contact, tilt within 60°, no divergence). Errors are RMS over the flight against the reference \
         (position 3-D; attitude = norm of the true Euler angles minus the reference's), over all trials \
         (a failed trial scored up to its end).",
        args.seeds, args.seeds
    )));
    doc.push(Block::Heading(2, "Results".into()));
    let header = [
        "flight",
        "design",
        "ok",
        "position RMS mean / p95 / worst (m)",
        "height RMS mean / p95 / worst (m)",
        "attitude RMS mean / p95 / worst (°)",
        "peak PWM mean / worst (µs)",
    ]
    .map(String::from)
    .to_vec();
    let rows = cells
        .iter()
        .map(|cell| {
            let s = &cell.summary;
            let p = fmt_spread(&s.position_error_rms_m, 3);
            let h = fmt_spread(&s.height_error_rms_m, 3);
            let a = fmt_spread(&s.attitude_error_rms_deg, 2);
            let w = fmt_spread(&s.peak_pwm_us, 0);
            vec![
                cell.flight.clone(),
                cell.design.clone(),
                format!("{} / {} ({:.0} %)", s.ok, s.trials, 100.0 * s.success_rate),
                p.join(" / "),
                h.join(" / "),
                a.join(" / "),
                format!("{} / {}", w[0], w[2]),
            ]
        })
        .collect();
    doc.push(Block::Table(header, rows));
    if !skipped.is_empty() {
        doc.push(Block::Paragraph(format!(
            "Not flown: {} — the LQI replaces the 8-state DLQR; the waypoint flight's 12-state loop has no \
             integral counterpart (`lqi+position` flies the square with the 8-state LQI instead).",
            skipped.join(", ")
        )));
    }
    let mut flights: Vec<&str> = cells.iter().map(|c| c.flight.as_str()).collect();
    flights.dedup();
    let mut svgs: Vec<(String, String)> = Vec::new();
    for flight in flights {
        let lines = cells
            .iter()
            .filter(|c| c.flight == flight)
            .map(|c| {
                let mut e: Vec<f64> = c.trials.iter().filter_map(|t| t.position_error_rms_m).collect();
                e.sort_by(f64::total_cmp);
                let n = e.len().max(1) as f64;
                Line {
                    label: c.design.clone(),
                    y: (1..=e.len()).map(|k| k as f64 / n).collect(),
                    x: e.into(),
                }
            })
            .collect();
        let plot = Plot {
            title: format!("{flight}: position error RMS over the trials (empirical CDF)"),
            x_label: "position error RMS (m)".into(),
            y_label: "fraction of trials".into(),
            lines,
            points: Vec::new(),
        };
        let file = format!("robustness_{flight}_position_cdf.svg");
        svgs.push((file.clone(), render_svg(&plot)?));
        doc.push(Block::Figure(Figure {
            file: Some(file),
            chart: Chart::from_plot(&plot),
            caption: format!("{flight}: fraction of trials whose RMS position error is at most x, per design."),
        }));
    }
    doc.push(Block::Heading(2, "Assumptions".into()));
    let t = c.disturbance.turbulence;
    let u = &c.uncertainty;
    doc.push(Block::List(vec![
        "Flights: `hover` = Table VII's loop (8-state DLQR at 50 Hz, EKF feedback with eq. 26's tuning, real range finder, quasi-static accelerometer, the paper's noise reading), hover at 1 m for 30 s; without a position loop nothing controls X and Y, so the horizontal drift is part of its position error. `waypoints` = the 12-state LQR of Fig. 7 on the true states at 1 kHz, around a 1 m square at 1 m height (5 s per leg, 25 s); `lqi+position` flies the same square with the hover's 8-state loop (EKF feedback) and its position loop.".into(),
        "Designs: `paper` (the weights of eq. 14 / 25 on the rigid plant), `lag-aware` (the same weights on the plant with the motor lag of eq. 12, issue 12), `lqi` (scenario `[integral]` defaults: the 8-state LQI with accumulators on Z and ψ, conditional anti-windup, thrust-priority mixer; issue 13 item 4; hover only), `lqi+position` (the same LQI with scenario `[position] kind = \"cascaded\"` defaults: the outer position LQI per horizontal axis gives the inner loop's roll and pitch set-points, tilt limited to 15°; position from an assumed motion-capture sensor, 50 Hz, 1 cm, 20 ms delay, fused with the accelerometer; issue 13 item 5). All are designed for the nominal vehicle. The attitude error is against the reference's attitude (level), so it includes the tilt the position loop commands.".into(),
        format!(
            "Wind: steady {} m/s (NED); Dryden turbulence {}; gusts: {}.",
            triple(&c.disturbance.steady()),
            match t {
                Some(t) => format!(
                    "σ = {} m/s, scale lengths {} m (MIL-F-8785C low-altitude form at {} m unless given), passing at {} m/s (frozen turbulence), seeded per trial",
                    triple(&t.sigma()),
                    triple(&t.scale_lengths().map(|l| (l * 100.0).round() / 100.0)),
                    t.altitude_m.unwrap_or(hoverlab_sim::disturbance::wind::DEFAULT_TURBULENCE_ALTITUDE_M),
                    c.disturbance.turbulence_speed_m_s()
                ),
                None => "none".into(),
            },
            c.disturbance.gust.len()
        ),
        format!(
            "Drag linear in the airspeed, {} N·s/m (body x, y, z){}: the only way the wind acts on the vehicle.",
            triple(&c.drag_n_s_m),
            if c.drag_assumed { ", assumed (the vehicle file has none)" } else { ", from the vehicle file" }
        ),
        format!(
            "Uncertainty (uniform, half-widths): mass ±{:.0} %, inertia ±{:.0} %, each motor's k_i ±{:.0} % (the slope of its static curve at PWM_0; the curve keeps giving the nominal ω0 at PWM_0 + trim), each motor's τ ±{:.0} %, dead zones ±{} µs, trims PWM_0 ±{} µs, compass hard-iron bias ±{}, range-finder offset ±{} cm; battery sag {:.0} % over the flight. The gyro bias is drawn per trial from the vehicle file as always.",
            100.0 * u.mass_rel,
            100.0 * u.inertia_rel,
            100.0 * u.motor_gain_rel,
            100.0 * u.motor_tau_rel,
            u.dead_zone_us,
            u.trim_us,
            u.compass_bias,
            u.range_bias_cm,
            100.0 * u.battery_sag
        ),
        format!("Seed {} (trial k uses stream k of it: the same numbers at any thread count).", c.seed),
    ]));
    let json = serde_json::to_string_pretty(&serde_json::json!({
        "seeds": args.seeds,
        "not_flown": skipped,
        "conditions": c,
        "results": cells,
    }))?;
    std::fs::create_dir_all(&args.out).with_context(|| format!("cannot create {}", args.out.display()))?;
    for (file, svg) in &svgs {
        write_atomic(&args.out.join(file), svg.as_bytes())?;
    }
    write_atomic(&args.out.join("robustness.md"), doc.to_markdown().as_bytes())?;
    write_atomic(
        &args.out.join("robustness.html"),
        doc.to_html("hoverlab robustness").as_bytes(),
    )?;
    write_atomic(&args.out.join("robustness.json"), json.as_bytes())?;
    Ok(())
}
