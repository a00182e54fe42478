//! `hoverlab design`: linearize the vehicle about hover (paper eq. 13), reduce it
//! to the 8-state model (eq. 24), and design the paper's two controllers — the
//! 12-state continuous LQR (eq. 14 weights) and the 8-state discrete LQR
//! (eq. 25 weights, zero-order hold at Ts, default 0.02 s) — with the weights of
//! `--controller FILE` (TOML; `--print-controller` shows the paper's).
//!
//! Output: readable tables, or with `--json` one object
//! `{operating_point, linear_model, model8, lqr12, dlqr8}` whose matrices are
//! row-major nested lists. Control law `u = PWM₀ − K (x − x_ref)`.

use crate::common::VehicleArg;
use anyhow::{Context, Result};
use hoverlab_design::LqrSolution;
use hoverlab_design::analysis::PlantAsFlown;
use hoverlab_design::paper::{self, ControllerConfig, ControllerFile, DiscreteDesign};
use hoverlab_model::{LinearModel, reduce_to_8, try_linearize};
use hoverlab_sim::analysis::{self, PlantAnalysis};
use nalgebra::DMatrix;
use serde::Serialize;
use std::fmt::Write as _;
use std::path::PathBuf;

/// Arguments of `hoverlab design`.
#[derive(clap::Args)]
#[command(after_help = "Examples:
  hoverlab design
  hoverlab design --vehicle my_vehicle.toml --latency-s 0.005 --plots out/design")]
pub struct Args {
    #[command(flatten)]
    vehicle: VehicleArg,
    /// Controller file (TOML: `[lqr12]` q_diag/q, r_diag/r; `[dlqr8]` q_diag/q, r_diag/r, ts_s);
    /// default: the paper's weights, eq. (14) and (25), Ts = 0.02 s.
    #[arg(long, value_name = "FILE")]
    controller: Option<PathBuf>,
    /// Print the result as JSON instead of tables.
    #[arg(long)]
    json: bool,
    /// Print the paper's controller file (TOML) and exit.
    #[arg(long)]
    print_controller: bool,
    /// Input latency of the plant as flown (s): compute + ESC delay of every command.
    #[arg(long, value_name = "S", default_value_t = 0.0)]
    latency_s: f64,
    /// Configured control rate (Hz) of the plant-as-flown analysis; default 1 / `[dlqr8] ts_s`.
    #[arg(long, value_name = "HZ")]
    control_hz: Option<f64>,
    /// Write Bode, Nyquist, pole-map and step-response SVGs into DIR.
    #[arg(long, value_name = "DIR")]
    plots: Option<PathBuf>,
}

/// Everything `hoverlab design` computes.
struct Design {
    model: LinearModel,
    a8: DMatrix<f64>,
    b8: DMatrix<f64>,
    lqr12: LqrSolution,
    dlqr8: DiscreteDesign,
    as_flown: PlantAnalysis,
    plant16: PlantAsFlown,
    /// the lag-aware gains (controller file `plant = "lag"`)
    lag: Option<hoverlab_sim::design::LagLaws>,
}

fn load_controller(path: &Option<PathBuf>) -> Result<ControllerConfig> {
    match path {
        None => Ok(ControllerConfig::default()),
        Some(p) => {
            let text =
                std::fs::read_to_string(p).with_context(|| format!("cannot read controller file {}", p.display()))?;
            ControllerConfig::from_toml(&text).with_context(|| format!("in controller file {}", p.display()))
        }
    }
}

fn design(args: &Args) -> Result<Design> {
    let vehicle = args.vehicle.load()?;
    let config = load_controller(&args.controller)?;
    let model = try_linearize(&vehicle).context("cannot linearize the vehicle about hover")?;
    let (a8, b8) = reduce_to_8(&model);
    let lqr12 = paper::design_lqr12(&model.a, &model.b, &config.lqr12)
        .context("12-state LQR (weights of [lqr12]) on the vehicle's linear model")?;
    let dlqr8 = paper::design_dlqr8(&a8, &b8, &config.dlqr8)
        .context("8-state discrete LQR (weights of [dlqr8]) on the vehicle's 8-state model")?;
    anyhow::ensure!(
        args.latency_s.is_finite() && args.latency_s >= 0.0,
        "--latency-s = {}: the input latency must be a finite number of seconds ≥ 0",
        args.latency_s
    );
    let control_hz = args.control_hz.unwrap_or(1.0 / config.dlqr8.ts_s);
    anyhow::ensure!(
        control_hz.is_finite() && control_hz > 0.0,
        "--control-hz = {control_hz}: must be a positive rate"
    );
    let as_flown = analysis::analyze(&vehicle, &config, args.latency_s, control_hz)
        .context("analysis on the plant as flown (motor lag, zero-order hold, latency)")?;
    let (plant16, _) = analysis::plants_as_flown(&vehicle, args.latency_s);
    let lag = hoverlab_sim::Designed::with_config(&vehicle, &config, 1.0 / config.dlqr8.ts_s)
        .context("lag-aware design (plant = \"lag\")")?
        .lag;
    Ok(Design {
        model,
        a8,
        b8,
        lqr12,
        dlqr8,
        as_flown,
        plant16,
        lag,
    })
}

/// Run `hoverlab design`.
pub fn run(args: Args) -> Result<()> {
    if args.print_controller {
        return crate::common::write_stdout(&ControllerFile::paper().to_toml());
    }
    let d = design(&args)?;
    if let Some(dir) = &args.plots {
        let o = crate::output::OutputDir::create(dir)?;
        crate::report::analysis_plots::write_all(o.path(), &d.as_flown, "")
            .with_context(|| format!("cannot write the plots into {}", dir.display()))?;
        o.commit()?;
    }
    let text = if args.json {
        serde_json::to_string_pretty(&to_json(&d))? + "\n"
    } else {
        to_tables(&d)
    };
    crate::common::write_stdout(&text)
}

/// Row-major nested lists: `M[i][j]` = row i, column j.
fn rows(m: &DMatrix<f64>) -> Vec<Vec<f64>> {
    (0..m.nrows())
        .map(|i| (0..m.ncols()).map(|j| m[(i, j)]).collect())
        .collect()
}

fn rows_fixed<const N: usize>(m: &nalgebra::SMatrix<f64, 4, N>) -> Vec<Vec<f64>> {
    (0..4).map(|i| (0..N).map(|j| m[(i, j)]).collect()).collect()
}

#[derive(Serialize)]
struct EigenvalueJson {
    re: f64,
    im: f64,
}

fn eigenvalues_json(s: &LqrSolution) -> Vec<EigenvalueJson> {
    s.closed_loop_eigenvalues
        .iter()
        .map(|l| EigenvalueJson { re: l.re, im: l.im })
        .collect()
}

/// The JSON document, fields in the order they are written.
#[derive(Serialize)]
struct DesignJson<'a> {
    operating_point: OperatingPointJson,
    linear_model: LinearModelJson,
    model8: Model8Json,
    lqr12: Lqr12Json,
    dlqr8: Dlqr8Json,
    plant_as_flown: AsFlownJson<'a>,
    /// present for `plant = "lag"`
    #[serde(skip_serializing_if = "Option::is_none")]
    lag_design: Option<LagJson>,
}

#[derive(Serialize)]
#[allow(non_snake_case)]
struct LagJson {
    /// states of lqr12.K: the 12 of eq. (13), then the estimated rotor-speed deviations
    lqr12_states: [&'static str; 16],
    lqr12_K: Vec<Vec<f64>>,
    /// states of dlqr8.K: the 8 of eq. (24), then the estimated rotor-speed deviations
    dlqr8_states: Vec<&'static str>,
    dlqr8_K: Vec<Vec<f64>>,
    /// the controller's motor model over one DLQR period: δω⁺ = a δω + (1 − a) k_i δPWM
    motor_a: f64,
    motor_gain_rad_s_per_us: [f64; 4],
}

#[derive(Serialize)]
#[allow(non_snake_case)]
struct AsFlownJson<'a> {
    /// the 16-state model (eq. 13 + eq. 12's lag), row-major
    states: [&'static str; 16],
    A: Vec<Vec<f64>>,
    B: Vec<Vec<f64>>,
    #[serde(flatten)]
    analysis: &'a PlantAnalysis,
}

#[derive(Serialize)]
struct OperatingPointJson {
    omega0_rad_s: f64,
    pwm0_us: [f64; 4],
}

#[derive(Serialize)]
#[allow(non_snake_case)]
struct LinearModelJson {
    states: Vec<&'static str>,
    inputs: Vec<&'static str>,
    outputs: Vec<&'static str>,
    A: Vec<Vec<f64>>,
    B: Vec<Vec<f64>>,
    C: Vec<Vec<f64>>,
    D: Vec<Vec<f64>>,
}

#[derive(Serialize)]
#[allow(non_snake_case)]
struct Model8Json {
    states: [&'static str; 8],
    A: Vec<Vec<f64>>,
    B: Vec<Vec<f64>>,
}

#[derive(Serialize)]
#[allow(non_snake_case)]
struct Lqr12Json {
    K: Vec<Vec<f64>>,
    P: Vec<Vec<f64>>,
    closed_loop_eigenvalues: Vec<EigenvalueJson>,
    riccati_residual: f64,
}

#[derive(Serialize)]
#[allow(non_snake_case)]
struct Dlqr8Json {
    ts_s: f64,
    Ad: Vec<Vec<f64>>,
    Bd: Vec<Vec<f64>>,
    K: Vec<Vec<f64>>,
    P: Vec<Vec<f64>>,
    closed_loop_eigenvalues: Vec<EigenvalueJson>,
    riccati_residual: f64,
}

fn to_json(d: &Design) -> DesignJson<'_> {
    let m = &d.model;
    DesignJson {
        operating_point: OperatingPointJson {
            omega0_rad_s: m.omega0_rad_s,
            pwm0_us: m.pwm0_us,
        },
        linear_model: LinearModelJson {
            states: m.states.clone(),
            inputs: m.inputs.clone(),
            outputs: m.outputs.clone(),
            A: rows(&m.a),
            B: rows(&m.b),
            C: rows(&m.c),
            D: rows(&m.d),
        },
        model8: Model8Json {
            states: paper::STATES8,
            A: rows(&d.a8),
            B: rows(&d.b8),
        },
        lqr12: Lqr12Json {
            K: rows(&d.lqr12.k),
            P: rows(&d.lqr12.p),
            closed_loop_eigenvalues: eigenvalues_json(&d.lqr12),
            riccati_residual: d.lqr12.riccati_residual,
        },
        dlqr8: Dlqr8Json {
            ts_s: d.dlqr8.ts_s,
            Ad: rows(&d.dlqr8.ad),
            Bd: rows(&d.dlqr8.bd),
            K: rows(&d.dlqr8.lqr.k),
            P: rows(&d.dlqr8.lqr.p),
            closed_loop_eigenvalues: eigenvalues_json(&d.dlqr8.lqr),
            riccati_residual: d.dlqr8.lqr.riccati_residual,
        },
        lag_design: d.lag.as_ref().map(|l| LagJson {
            lqr12_states: hoverlab_model::linearize::STATE_NAMES_WITH_LAG,
            lqr12_K: rows_fixed(l.law16.gain()),
            dlqr8_states: paper::STATES8
                .iter()
                .copied()
                .chain(["omega1", "omega2", "omega3", "omega4"])
                .collect(),
            dlqr8_K: rows_fixed(l.law8.gain()),
            motor_a: l.motor.a,
            motor_gain_rad_s_per_us: l.motor.gain_rad_s_per_us,
        }),
        plant_as_flown: AsFlownJson {
            states: hoverlab_model::linearize::STATE_NAMES_WITH_LAG,
            A: rows(&d.plant16.a),
            B: rows(&d.plant16.b),
            analysis: &d.as_flown,
        },
    }
}

/// A matrix as a table with row and column names; exact zeros print as `0`.
fn table(out: &mut String, title: &str, m: &DMatrix<f64>, row_names: &[&str], col_names: &[&str]) {
    let _ = writeln!(out, "{title} ({}x{})", m.nrows(), m.ncols());
    let cell = |v: f64| {
        let a = v.abs();
        if v == 0.0 {
            "0".to_string()
        } else if (1e-3..1e5).contains(&a) {
            // six significant digits, fixed point
            let decimals = (5 - a.log10().floor() as i32).max(0) as usize;
            format!("{v:.decimals$}")
        } else {
            format!("{v:.4e}")
        }
    };
    let width = 12;
    let _ = write!(out, "{:>7}", "");
    for c in col_names.iter().take(m.ncols()) {
        let _ = write!(out, " {c:>width$}");
    }
    let _ = writeln!(out);
    for i in 0..m.nrows() {
        let _ = write!(out, "{:>7}", row_names.get(i).copied().unwrap_or(""));
        for j in 0..m.ncols() {
            let _ = write!(out, " {:>width$}", cell(m[(i, j)]));
        }
        let _ = writeln!(out);
    }
    let _ = writeln!(out);
}

fn eigen_lines(out: &mut String, s: &LqrSolution, discrete: bool) {
    let _ = writeln!(out, "closed-loop eigenvalues:");
    for l in &s.closed_loop_eigenvalues {
        let extra = if discrete {
            format!("   |λ| = {:.6}", l.norm())
        } else {
            String::new()
        };
        let _ = writeln!(out, "  {:>14.6} {:+.6}i{extra}", l.re, l.im);
    }
    let _ = writeln!(
        out,
        "Riccati residual ‖·‖_F = {:.3e}   ({} doubling iterations)\n",
        s.riccati_residual, s.iterations
    );
}

fn to_tables(d: &Design) -> String {
    let m = &d.model;
    let mut o = String::new();
    let _ = writeln!(o, "== operating point (hover) ==");
    let _ = writeln!(o, "omega0 = {:.4} rad/s", m.omega0_rad_s);
    let _ = writeln!(o, "PWM0   = [{}] us\n", m.pwm0_us.map(|p| format!("{p:.1}")).join(", "));
    let _ = writeln!(o, "== linear model, paper eq. (13): x' = A x + B u, y = C x + D u ==");
    let _ = writeln!(o, "u = PWM - PWM0 (us); x = deviation from hover\n");
    table(&mut o, "A", &m.a, &m.states, &m.states);
    table(&mut o, "B (per us)", &m.b, &m.states, &m.inputs);
    table(&mut o, "C", &m.c, &m.outputs, &m.states);
    table(&mut o, "D (per us)", &m.d, &m.outputs, &m.inputs);
    let _ = writeln!(o, "== 8-state model, paper eq. (24) ==\n");
    table(&mut o, "A8", &d.a8, &paper::STATES8, &paper::STATES8);
    table(&mut o, "B8 (per us)", &d.b8, &paper::STATES8, &m.inputs);
    let _ = writeln!(o, "== 12-state LQR (continuous), u = PWM0 - K (x - x_ref) ==\n");
    table(&mut o, "K (us per state unit)", &d.lqr12.k, &m.inputs, &m.states);
    table(&mut o, "P", &d.lqr12.p, &m.states, &m.states);
    eigen_lines(&mut o, &d.lqr12, false);
    let _ = writeln!(
        o,
        "== 8-state DLQR (discrete, zero-order hold, Ts = {} s), u = PWM0 - K (x - x_ref) ==\n",
        d.dlqr8.ts_s
    );
    table(&mut o, "Ad", &d.dlqr8.ad, &paper::STATES8, &paper::STATES8);
    table(&mut o, "Bd (per us)", &d.dlqr8.bd, &paper::STATES8, &m.inputs);
    table(
        &mut o,
        "K (us per state unit)",
        &d.dlqr8.lqr.k,
        &m.inputs,
        &paper::STATES8,
    );
    table(&mut o, "P", &d.dlqr8.lqr.p, &paper::STATES8, &paper::STATES8);
    eigen_lines(&mut o, &d.dlqr8.lqr, true);
    if let Some(l) = &d.lag {
        let _ = writeln!(
            o,
            "== lag-aware design (plant = \"lag\"): u = PWM0 - K [x - x_ref; estimated rotor-speed deviations] ==\n"
        );
        let k16 = DMatrix::from_fn(4, 16, |i, j| l.law16.gain()[(i, j)]);
        table(
            &mut o,
            "12-state LQR K",
            &k16,
            &m.inputs,
            &hoverlab_model::linearize::STATE_NAMES_WITH_LAG,
        );
        let names8: Vec<&str> = paper::STATES8
            .iter()
            .copied()
            .chain(["omega1", "omega2", "omega3", "omega4"])
            .collect();
        let k12 = DMatrix::from_fn(4, 12, |i, j| l.law8.gain()[(i, j)]);
        table(&mut o, "8-state DLQR K", &k12, &m.inputs, &names8);
        let _ = writeln!(
            o,
            "motor model per DLQR period: dw+ = {:.6} dw + (1 - {:.6}) k_i dPWM, k_i = {:?}\n",
            l.motor.a, l.motor.a, l.motor.gain_rad_s_per_us
        );
    }
    as_flown_text(&mut o, &d.as_flown);
    o
}

fn opt(x: Option<f64>, digits: usize) -> String {
    x.map_or("none".into(), |v| format!("{v:.digits$}"))
}

fn margins_text(o: &mut String, m: &hoverlab_design::analysis::LoopMargins) {
    let _ = writeln!(
        o,
        "  {:>8} {:>9} {:>9} {:>9} {:>10} {:>8} {:>17} {:>8}",
        "loop", "GM upper", "GM lower", "PM (deg)", "DM (ms)", "disk α", "disk gain range", "disk PM"
    );
    let names = ["PWM1", "PWM2", "PWM3", "PWM4", "all four"];
    for (name, x) in names
        .iter()
        .zip(m.per_input.iter().chain(std::iter::once(&m.all_inputs)))
    {
        let _ = writeln!(
            o,
            "  {:>8} {:>9} {:>9} {:>9} {:>10} {:>8.4} {:>8.3}–{:<8.3} {:>7.2}°",
            name,
            opt(x.gain_margin_upper, 3),
            opt(x.gain_margin_lower, 3),
            opt(x.phase_margin_deg, 2),
            opt(x.delay_margin_s.map(|d| d * 1e3), 2),
            x.disk_margin,
            x.disk_gain_range[0],
            x.disk_gain_range[1],
            x.disk_phase_margin_deg
        );
    }
    if let Some(a) = m.all_inputs.multiloop_disk_margin {
        let _ = writeln!(
            o,
            "  multiloop disk margin (as MATLAB diskmargin: independent disk perturbations on all four at once): α = {a:.4}, gains {:.3}–{:.3}, phase ±{:.2}°",
            (2.0 - a) / (2.0 + a),
            if a < 2.0 { (2.0 + a) / (2.0 - a) } else { f64::INFINITY },
            (2.0 * (a / 2.0).atan()).to_degrees()
        );
    }
}

fn as_flown_text(o: &mut String, a: &PlantAnalysis) {
    let _ = writeln!(
        o,
        "== on the plant as flown: rigid body + motor lag (tau = {} s, 16 states), zero-order hold, latency {} s ==\n",
        a.motor_tau_s, a.latency_s
    );
    let verdict = |stable: bool| if stable { "stable" } else { "UNSTABLE" };
    for (name, c) in [("12-state LQR", &a.lqr12), ("8-state DLQR", &a.dlqr8)] {
        let _ = writeln!(o, "{name} (designed on the {:?} plant):", c.design_plant);
        if let Some(cl) = &c.continuous {
            let _ = writeln!(
                o,
                "  continuous loop: max Re = {:.4} ({}), least damping {:.3} at {:.2} Hz",
                cl.stability_measure,
                verdict(cl.stable),
                cl.min_damping,
                cl.min_damping_frequency_hz
            );
            let _ = writeln!(o, "  closed-loop eigenvalues:");
            for e in &cl.eigenvalues {
                let _ = writeln!(o, "    {:>14.6} {:+.6}i", e[0], e[1]);
            }
        }
        for r in &c.sampled {
            let cl = &r.closed_loop;
            let _ = writeln!(
                o,
                "  sampled at {:>6.1} Hz: spectral radius {:.4} ({}), least damping {:.3} at {:.2} Hz",
                r.rate_hz,
                cl.stability_measure,
                verdict(cl.stable),
                cl.min_damping,
                cl.min_damping_frequency_hz
            );
        }
        match c.margins_ts_s {
            None => {
                let _ = writeln!(
                    o,
                    "  margins of the continuous loop (loop broken at each PWM input, then all four):"
                );
            }
            Some(ts) => {
                let _ = writeln!(
                    o,
                    "  margins of the loop sampled at Ts = {ts} s (loop broken at each PWM input, then all four):"
                );
            }
        }
        margins_text(o, &c.margins);
        let _ = writeln!(o);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::Value;

    fn args(controller: Option<PathBuf>) -> Args {
        Args {
            vehicle: VehicleArg::default(),
            controller,
            json: true,
            print_controller: false,
            latency_s: 0.0,
            control_hz: None,
            plots: None,
        }
    }

    fn shape(v: &Value) -> (usize, usize) {
        let rows = v.as_array().unwrap();
        (rows.len(), rows[0].as_array().unwrap().len())
    }

    #[test]
    fn json_has_every_section_with_the_right_shapes() {
        let d = design(&args(None)).unwrap();
        let j = serde_json::to_value(to_json(&d)).unwrap();
        assert_eq!(j["operating_point"]["pwm0_us"].as_array().unwrap().len(), 4);
        assert!(j["operating_point"]["omega0_rad_s"].as_f64().unwrap() > 400.0);
        assert_eq!(shape(&j["linear_model"]["A"]), (12, 12));
        assert_eq!(shape(&j["linear_model"]["B"]), (12, 4));
        assert_eq!(shape(&j["linear_model"]["C"]), (6, 12));
        assert_eq!(shape(&j["linear_model"]["D"]), (6, 4));
        assert_eq!(shape(&j["model8"]["A"]), (8, 8));
        assert_eq!(shape(&j["lqr12"]["K"]), (4, 12));
        assert_eq!(shape(&j["lqr12"]["P"]), (12, 12));
        assert_eq!(j["lqr12"]["closed_loop_eigenvalues"].as_array().unwrap().len(), 12);
        assert_eq!(shape(&j["dlqr8"]["Ad"]), (8, 8));
        assert_eq!(shape(&j["dlqr8"]["Bd"]), (8, 4));
        assert_eq!(shape(&j["dlqr8"]["K"]), (4, 8));
        assert_eq!(j["dlqr8"]["ts_s"].as_f64(), Some(0.02));
        // Row-major: K[i][j] is row i (motor), column j (state).
        assert_eq!(j["lqr12"]["K"][1][3].as_f64(), Some(d.lqr12.k[(1, 3)]));
        for e in j["lqr12"]["closed_loop_eigenvalues"].as_array().unwrap() {
            assert!(e["re"].as_f64().unwrap() < 0.0);
        }
        for e in j["dlqr8"]["closed_loop_eigenvalues"].as_array().unwrap() {
            assert!(e["re"].as_f64().unwrap().hypot(e["im"].as_f64().unwrap()) < 1.0);
        }
        // The vehicle's model is the paper's to ~1 % (B), so the gains are near the paper's design.
        let paper_k = paper::lqr12_default().unwrap().k;
        let rel = (&d.lqr12.k - &paper_k).amax() / paper_k.amax();
        assert!(rel < 0.05, "K differs from the paper-matrix design by {rel}");
        let text = to_tables(&d);
        assert!(text.contains("12-state LQR") && text.contains("8-state DLQR") && text.contains("Riccati residual"));
    }

    #[test]
    fn the_paper_12_state_lqr_is_unstable_at_100_and_50_hz_on_the_plant_as_flown() {
        let d = design(&args(None)).unwrap();
        let text = to_tables(&d);
        let section = &text[text.find("== on the plant as flown").unwrap()..];
        let lqr12 = &section[..section.find("8-state DLQR").unwrap()];
        for (hz, word) in [
            ("1000.0", "stable"),
            ("250.0", "stable"),
            ("100.0", "UNSTABLE"),
            ("50.0", "UNSTABLE"),
        ] {
            let line = lqr12
                .lines()
                .find(|l| l.contains(&format!("sampled at {hz:>6} Hz")))
                .unwrap_or_else(|| panic!("no {hz} Hz line in\n{lqr12}"));
            assert!(line.contains(&format!("({word})")), "{line}");
        }
        let j = serde_json::to_value(to_json(&d)).unwrap();
        let a = &j["plant_as_flown"];
        assert_eq!(shape(&a["A"]), (16, 16));
        let sampled = a["lqr12"]["sampled"].as_array().unwrap();
        let at = |hz: f64| sampled.iter().find(|s| s["rate_hz"].as_f64() == Some(hz)).unwrap();
        assert_eq!(at(100.0)["closed_loop"]["stable"], Value::Bool(false));
        assert_eq!(at(250.0)["closed_loop"]["stable"], Value::Bool(true));
        assert_eq!(a["dlqr8"]["margins"]["per_input"].as_array().unwrap().len(), 4);
        assert!(a["dlqr8"]["margins"]["all_inputs"]["delay_margin_s"].as_f64().unwrap() > 0.0);
    }

    #[test]
    fn a_bad_latency_is_an_error_naming_the_flag() {
        for bad in [-0.001, f64::NAN] {
            let mut a = args(None);
            a.latency_s = bad;
            let msg = format!("{:#}", design(&a).err().expect("must fail"));
            assert!(msg.contains("--latency-s"), "{msg}");
        }
    }

    #[test]
    fn a_bad_controller_file_is_an_error_naming_the_file_and_the_reason() {
        let dir = std::env::temp_dir().join(format!("hoverlab-design-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("bad.toml");
        std::fs::write(&path, "[dlqr8]\nr_diag = [0.01, 0.01, 0, 0.01]\n").unwrap();
        let err = design(&args(Some(path.clone()))).err().expect("must fail");
        let msg = format!("{err:#}");
        assert!(msg.contains("R is not positive definite"), "{msg}");
        std::fs::write(&path, "[dlqr8]\nts_s = -1\n").unwrap();
        let msg = format!("{:#}", design(&args(Some(path.clone()))).err().expect("must fail"));
        assert!(msg.contains("bad.toml") && msg.contains("sample time"), "{msg}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
