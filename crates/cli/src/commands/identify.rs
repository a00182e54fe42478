//! `hoverlab identify <step>`: vehicle parameters from bench measurements, the
//! identification of paper section II (crate `hoverlab-identify`).
//!
//! | step | paper | input columns |
//! | --- | --- | --- |
//! | `range-finder` | Fig. 3 | `distance_cm,adc` |
//! | `motor-static` | Table I, Fig. 5, Table II | `motor,pwm_us,omega_rad_s` |
//! | `motor-step` | Fig. 6, eq. (12) | `t_s,pwm_us,omega_rad_s` |
//! | `noise` | section II-C | `t_s,gyr_*,acc_*[,mag_*]` (rad/s, m/s²) |
//!
//! Each step prints the fitted parameters with their standard errors and a TOML
//! fragment for the vehicle file (`--json`: one JSON object on stdout instead),
//! writes an SVG plot of data against fit (beside the input unless `--plot`),
//! and with `--merge-into OUT.toml` writes the vehicle (`--vehicle` or the
//! built-in prototype) with the fragment merged in and validated.

use crate::common::{VehicleArg, write_atomic};
use anyhow::{Context, Result};
use hoverlab_identify::fragment;
use hoverlab_identify::motor_static::{MotorStaticData, MotorStaticFit, MotorStaticOptions, fit_motor_static};
use hoverlab_identify::motor_step::{MotorStepData, MotorStepFit, fit_motor_step};
use hoverlab_identify::noise::{NoiseData, NoiseOptions, NoiseReport, analyze_noise};
use hoverlab_identify::plot;
use hoverlab_identify::range_finder::{RangeFinderData, RangeFinderFit, fit_range_finder};
use hoverlab_model::Vehicle;
use hoverlab_sim::paper_numbers as paper;
use serde_json::{Value, json};
use std::path::{Path, PathBuf};

/// Arguments of `hoverlab identify`.
#[derive(clap::Args)]
#[command(after_help = "Example (simulated bench data, then every step into one vehicle file):
  cargo run -p hoverlab-identify --example bench_data -- bench/
  hoverlab identify range-finder bench/range_finder.csv --merge-into my_vehicle.toml")]
pub struct Args {
    #[command(subcommand)]
    step: Procedure,
}

#[derive(clap::Subcommand)]
enum Procedure {
    /// Range-finder curve z = a / (adc + b) + c (paper Fig. 3) from `distance_cm,adc` points.
    #[command(after_help = "Examples:
  hoverlab identify range-finder bench/range_finder.csv --merge-into my_vehicle.toml
  hoverlab identify range-finder bench/range_finder.csv --json --no-plot")]
    RangeFinder(Common),
    /// Dead zone (Table I), static polynomial (Fig. 5) and hover linearization PWM_0, k_i
    /// (Table II) from tachometer points `motor,pwm_us,omega_rad_s`.
    #[command(after_help = "Example:
  hoverlab identify motor-static bench/motor_static.csv --vehicle my_vehicle.toml --merge-into my_vehicle.toml")]
    MotorStatic {
        #[command(flatten)]
        common: Common,
        /// A tachometer reading above this counts as spinning (rad/s).
        #[arg(long, default_value_t = 10.0, value_name = "RAD_S")]
        spin_threshold: f64,
    },
    /// First-order time constant τ (paper Fig. 6, eq. 12) from a PWM step `t_s,pwm_us,omega_rad_s`.
    #[command(after_help = "Example:
  hoverlab identify motor-step bench/motor_step.csv --json")]
    MotorStep(Common),
    /// Noise PSD (Welch), Allan deviation and bias check (paper section II-C) from IMU samples at
    /// rest `t_s,gyr_x..z,acc_x..z[,mag_x..z]` (rad/s, m/s²).
    #[command(after_help = "Example:
  hoverlab identify noise bench/imu_motors_on.csv --motors-off bench/imu_motors_off.csv")]
    Noise {
        #[command(flatten)]
        common: Common,
        /// The same measurement with the motors off, for the paper's on/off comparison.
        #[arg(long, value_name = "FILE.csv")]
        motors_off: Option<PathBuf>,
        /// Welch segment length (samples, a power of two).
        #[arg(long, default_value_t = 256, value_name = "N")]
        segment: usize,
    },
}

/// Options every step takes.
#[derive(clap::Args)]
struct Common {
    /// Measurements (CSV with a header; columns found by name).
    #[arg(
        value_name = "FILE.csv",
        required_unless_present = "input_flag",
        conflicts_with = "input_flag"
    )]
    file: Option<PathBuf>,
    /// The same as FILE.csv (the older form, kept as an alias).
    #[arg(long = "input", id = "input_flag", value_name = "FILE.csv")]
    input_flag: Option<PathBuf>,
    /// The measurement file, whichever form named it (set by [`Common::resolve`]).
    #[arg(skip)]
    input: PathBuf,
    /// Print one JSON object on stdout instead of text.
    #[arg(long)]
    json: bool,
    /// Where to write the SVG plot (default: beside the input, `<input>.svg`).
    #[arg(long, value_name = "FILE.svg")]
    plot: Option<PathBuf>,
    /// Do not write a plot.
    #[arg(long, conflicts_with = "plot")]
    no_plot: bool,
    #[command(flatten)]
    vehicle: VehicleArg,
    /// Write the vehicle (`--vehicle` or the built-in prototype) with the fragment merged in.
    #[arg(long, value_name = "OUT.toml")]
    merge_into: Option<PathBuf>,
}

impl Common {
    /// The positional file or `--input` (clap makes one of them required).
    fn resolve(mut self) -> Self {
        self.input = self.file.take().or(self.input_flag.take()).unwrap_or_default();
        self
    }
}

/// Run `hoverlab identify`.
pub fn run(args: Args) -> Result<()> {
    match args.step {
        Procedure::RangeFinder(c) => range_finder(&c.resolve()),
        Procedure::MotorStatic { common, spin_threshold } => motor_static(&common.resolve(), spin_threshold),
        Procedure::MotorStep(c) => motor_step(&c.resolve()),
        Procedure::Noise {
            common,
            motors_off,
            segment,
        } => noise(&common.resolve(), motors_off.as_deref(), segment),
    }
}

fn read(path: &Path) -> Result<String> {
    std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))
}

/// The vehicle file's text (for merging) and the vehicle.
fn base_vehicle(c: &Common) -> Result<(String, Vehicle)> {
    let v = c.vehicle.load()?;
    let text = match &c.vehicle.vehicle {
        Some(p) => read(p)?,
        None => v.to_toml(),
    };
    Ok((text, v))
}

/// Everything a step hands to the common output stage.
struct Outcome {
    json: Value,
    text: String,
    fragment: String,
    svg: String,
}

fn finish(c: &Common, base_text: &str, out: Outcome) -> Result<()> {
    let mut plot_path = (!c.no_plot).then(|| c.plot.clone().unwrap_or_else(|| c.input.with_extension("svg")));
    // The fit is the result; a plot that cannot be written (a read-only folder) is a warning.
    if let Some(p) = &plot_path
        && let Err(e) = write_atomic(p, out.svg.as_bytes())
    {
        eprintln!("warning: the plot was not written ({e:#}); the fit follows");
        plot_path = None;
    }
    if let Some(p) = &c.merge_into {
        let merged =
            fragment::merge(base_text, &out.fragment).context("the identified fragment does not fit the vehicle")?;
        write_atomic(p, merged.to_toml().as_bytes())?;
    }
    if c.json {
        let mut j = out.json;
        if let Value::Object(m) = &mut j {
            m.insert("toml_fragment".into(), json!(out.fragment));
            m.insert(
                "plot".into(),
                json!(plot_path.as_ref().map(|p| p.display().to_string())),
            );
            m.insert(
                "merged_vehicle".into(),
                json!(c.merge_into.as_ref().map(|p| p.display().to_string())),
            );
        }
        outln!("{}", serde_json::to_string_pretty(&j)?);
    } else {
        out!("{}", out.text);
        outln!("\nTOML fragment for the vehicle file:\n\n{}", out.fragment);
        if let Some(p) = &plot_path {
            outln!("plot: {}", p.display());
        }
        if let Some(p) = &c.merge_into {
            outln!("vehicle with the fragment merged in: {}", p.display());
        }
    }
    Ok(())
}

/// `x ± s` with two significant digits of `s`.
fn pm(x: f64, s: f64) -> String {
    if !(s.is_finite() && s > 0.0) {
        return format!("{x}");
    }
    let d = (1 - s.log10().floor() as i32).clamp(0, 12) as usize;
    format!("{x:.d$} ± {s:.d$}")
}

/// `x` with four significant digits, in exponent form when very small or large.
fn sig(x: f64) -> String {
    let a = x.abs();
    if a == 0.0 || !a.is_finite() {
        return format!("{x}");
    }
    if (1e-3..1e5).contains(&a) {
        let d = (3 - a.log10().floor() as i32).max(0) as usize;
        format!("{x:.d$}")
    } else {
        format!("{x:.3e}")
    }
}

/// `a, b, c`: the paper's figures as it prints them (shortest round-trip form).
fn list(values: &[f64]) -> String {
    values.iter().map(|v| v.to_string()).collect::<Vec<_>>().join(", ")
}

fn in_file<T>(r: hoverlab_identify::Result<T>, path: &Path) -> Result<T> {
    r.with_context(|| format!("in {}", path.display()))
}

fn range_finder(c: &Common) -> Result<()> {
    let (base_text, _) = base_vehicle(c)?;
    let data = in_file(RangeFinderData::from_csv(&read(&c.input)?), &c.input)?;
    let fit: RangeFinderFit = in_file(fit_range_finder(&data), &c.input)?;
    let text = format!(
        "range finder, paper Fig. 3: z_cm = a / (adc + b) + c, {} points from {}\n\
         \x20 a = {} cm·count   (paper {})\n\
         \x20 b = {} counts     (paper {})\n\
         \x20 c = {} cm         (paper {})\n\
         \x20 correlation (a,b) {:.3}, (a,c) {:.3}, (b,c) {:.3}\n\
         \x20 residuals: rms {:.3} cm, max {:.3} cm\n\
         \x20 fit: hand-written Levenberg-Marquardt, {} iterations; ± is one standard error from the Jacobian\n",
        fit.n_points,
        c.input.display(),
        pm(fit.a, fit.a_std),
        paper::FIG3_RANGE_FINDER.a_cm,
        pm(fit.b, fit.b_std),
        paper::FIG3_RANGE_FINDER.b_counts,
        pm(fit.c, fit.c_std),
        paper::FIG3_RANGE_FINDER.c_cm,
        fit.correlation_ab_ac_bc[0],
        fit.correlation_ab_ac_bc[1],
        fit.correlation_ab_ac_bc[2],
        fit.rms_residual_cm,
        fit.max_abs_residual_cm,
        fit.iterations
    );
    let svg = plot::range_finder_svg(&data, &fit)?;
    let out = Outcome {
        json: serde_json::to_value(&fit)?,
        text,
        fragment: fit.toml_fragment(),
        svg,
    };
    finish(c, &base_text, out)
}

fn motor_static(c: &Common, spin_threshold: f64) -> Result<()> {
    let (base_text, vehicle) = base_vehicle(c)?;
    let data = in_file(MotorStaticData::from_csv(&read(&c.input)?), &c.input)?;
    let options = MotorStaticOptions {
        spin_threshold_rad_s: spin_threshold,
    };
    let fit: MotorStaticFit = in_file(fit_motor_static(&data, &vehicle, &options), &c.input)?;
    let mut text = format!(
        "motor static curves, paper Table I, Fig. 5, Table II ({}):\n\
         \x20 hover speed omega0 = sqrt(m g0 / (4 K_T)) = {:.2} rad/s (m = {} kg, K_T = {})\n\
         \x20 motor  PWM_d (us)  found by     in bracket (us)   PWM_0 (us)         k_i ((rad/s)/us)   rms (rad/s)\n",
        c.input.display(),
        fit.omega0_rad_s,
        vehicle.rigid_body.mass_kg,
        vehicle.propeller.thrust_coeff
    );
    for m in &fit.motors {
        let how = match m.dead_zone_method {
            hoverlab_identify::motor_static::DeadZoneMethod::FirstSpin => "first spin",
            hoverlab_identify::motor_static::DeadZoneMethod::CurveRoot => "curve root",
        };
        text.push_str(&format!(
            "  M{}     {:>10}  {:11}  {:>15}  {:>17}  {:>17}  {:>11}{}\n",
            m.motor,
            sig(m.dead_zone_us),
            how,
            format!("[{}, {}]", m.dead_zone_bracket_us[0], m.dead_zone_bracket_us[1]),
            pm(m.pwm0_us, m.pwm0_std_us),
            pm(m.gain_rad_s_per_us, m.gain_std_rad_s_per_us),
            format!("{:.2}", m.rms_residual_rad_s),
            if m.n_saturated > 0 {
                format!("  ({} saturated points left out)", m.n_saturated)
            } else {
                String::new()
            }
        ));
    }
    for m in &fit.motors {
        text.push_str(&format!(
            "  M{} curve (Fig. 5): omega = {:.6e} {:+.6e} PWM {:+.6e} PWM^2 rad/s, vertex {} rad/s at {} us{}\n",
            m.motor,
            m.poly[0],
            m.poly[1],
            m.poly[2],
            sig(m.vertex_omega_rad_s),
            sig(m.vertex_pwm_us),
            if m.vertex_in_data { "" } else { " (extrapolated)" }
        ));
    }
    for m in &fit.motors {
        let gap = m.dead_zone_bracket_us[1] - m.dead_zone_bracket_us[0];
        if gap > 2.0 {
            text.push_str(&format!(
                "  note: M{}'s sweep steps {gap} us across the dead zone: PWM_d is known to {gap} us only; step 1 us \
                 there (Table I's procedure)\n",
                m.motor
            ));
        }
    }
    text.push_str(&format!(
        "  paper: PWM_d {}; PWM_0 {}; k_i {}\n",
        list(&paper::TABLE1_DEAD_ZONE_US),
        list(&paper::TABLE2.map(|m| m.pwm0_us)),
        list(&paper::TABLE2.map(|m| m.gain_rad_s_per_us)),
    ));
    let svg = plot::motor_static_svg(&data, &fit)?;
    let out = Outcome {
        json: serde_json::to_value(&fit)?,
        text,
        fragment: fit.toml_fragment(&vehicle),
        svg,
    };
    finish(c, &base_text, out)
}

fn motor_step(c: &Common) -> Result<()> {
    let (base_text, _) = base_vehicle(c)?;
    let data = in_file(MotorStepData::from_csv(&read(&c.input)?), &c.input)?;
    let fit: MotorStepFit = in_file(fit_motor_step(&data), &c.input)?;
    let text = format!(
        "motor step response, paper Fig. 6 / eq. (12), {} samples from {}\n\
         \x20 step {} -> {} us at t = {} s\n\
         \x20 tau = {} s   (paper {})\n\
         \x20 omega {:.2} -> {:.2} rad/s, secant gain {:.4} (rad/s)/us\n\
         \x20 onset {} s (delay {:.4} s after the step sample)\n\
         \x20 rms residual {:.3} rad/s{}\n",
        fit.n_points,
        c.input.display(),
        fit.pwm_initial_us,
        fit.pwm_final_us,
        fit.step_time_s,
        pm(fit.tau_s, fit.tau_std_s),
        paper::FIG6_MOTOR_TAU_S,
        fit.omega_initial_rad_s,
        fit.omega_final_rad_s,
        fit.gain_rad_s_per_us,
        pm(fit.onset_s, fit.onset_std_s),
        fit.delay_s,
        fit.rms_residual_rad_s,
        if fit.settled {
            ""
        } else {
            "\n  warning: the record ends before 3 tau after the step: tau and the final speed are poorly separated"
        }
    );
    let svg = plot::motor_step_svg(&data, &fit)?;
    let out = Outcome {
        json: serde_json::to_value(&fit)?,
        text,
        fragment: fit.toml_fragment(),
        svg,
    };
    finish(c, &base_text, out)
}

fn noise_text(r: &NoiseReport, label: &str) -> String {
    let mut t = format!(
        "{label}: {} samples, {:.1} s at {:.2} Hz, Welch segments of {}\n\
         \x20 {:8} {:>11} {:>11} {:>11} {:>8} {:>11} {:>24}  {}\n",
        r.n_samples,
        r.duration_s,
        r.sample_rate_hz,
        r.segment_len,
        "channel",
        "PSD N",
        "Allan N_w",
        "bias inst.",
        "at tau",
        "rate RW",
        "mean ± std error",
        "constant bias?"
    );
    let order = [
        "gyr_x", "gyr_y", "gyr_z", "acc_x", "acc_y", "acc_z", "mag_x", "mag_y", "mag_z", "heading",
    ];
    let opt = |x: Option<f64>| x.map_or("-".to_string(), sig);
    for name in order.iter().filter(|n| r.psd.contains_key(**n)) {
        let a = &r.allan[*name];
        let b = &r.bias[*name];
        let bias = match b.expected {
            Some(e) if b.significant => format!("yes, {} from {e}", sig(b.mean - e)),
            Some(_) => "no".into(),
            None => "-".into(),
        };
        let bi = format!(
            "{}{}",
            if a.bias_instability_is_bound { "<" } else { "" },
            opt(a.bias_instability)
        );
        t.push_str(&format!(
            "  {:8} {:>11} {:>11} {:>11} {:>8} {:>11} {:>24}  {bias}\n",
            name,
            sig(r.psd[*name]),
            opt(a.white_noise),
            bi,
            a.bias_instability_tau_s.map_or("-".into(), |t| format!("{} s", sig(t))),
            opt(a.random_walk),
            pm(b.mean, b.std_error),
        ));
    }
    t.push_str(
        "  units: gyro PSD (deg/s)^2/Hz, N_w (deg/s)/sqrt(Hz), bias deg/s, rate RW (deg/s)/sqrt(s); the accelerometer\n\
         \x20 the same with m/s^2, the heading with deg, mag_* in the file's unit. N follows docs/conventions.md: white noise at fs\n\
         \x20 has variance N fs (scipy's one-sided welch gives 2N); N_w is the Allan -1/2 line at tau = 1 s (N_w^2 = N).\n\
         \x20 '<': an upper bound, the Allan curve still falls at the longest tau. Expected means: gyro 0, accelerometer\n\
         \x20 (0, 0, -g0) level; a bias is flagged beyond 3 standard errors (batch means).\n",
    );
    t
}

fn noise(c: &Common, motors_off: Option<&Path>, segment: usize) -> Result<()> {
    let (base_text, vehicle) = base_vehicle(c)?;
    let options = NoiseOptions {
        segment_len: segment,
        g0_m_s2: vehicle.rigid_body.g0_m_s2,
        ..NoiseOptions::default()
    };
    let data = in_file(NoiseData::from_csv(&read(&c.input)?), &c.input)?;
    let on = in_file(analyze_noise(&data, &options), &c.input)?;
    if on.segment_len != segment {
        crate::common::warn(&format!(
            "--segment {segment} became {}: Welch segments are powers of two, at most half the record",
            on.segment_len
        ));
    }
    let mut text = format!("sensor noise, paper section II-C ({})\n", c.input.display());
    text.push_str(&noise_text(&on, "motors on (or the only record)"));
    let psd = paper::SECTION2C_NOISE;
    text.push_str(&format!(
        "  paper, motors on: gyro {}; accelerometer {}; heading {}\n",
        list(&psd.gyro_deg2_s2_hz),
        list(&psd.accelerometer_m2_s4_hz),
        psd.compass_heading_deg2_hz,
    ));
    let mut json = serde_json::to_value(&on)?;
    if let Some(off_path) = motors_off {
        let off_data = in_file(NoiseData::from_csv(&read(off_path)?), off_path)?;
        let off = in_file(analyze_noise(&off_data, &options), off_path)?;
        text.push_str(&format!("\nmotors off ({}):\n", off_path.display()));
        text.push_str(&noise_text(&off, "motors off"));
        text.push_str("  PSD ratio motors on / off (the vibration the motors add):\n");
        let mut ratio = serde_json::Map::new();
        for (name, n_on) in &on.psd {
            if let Some(n_off) = off.psd.get(name) {
                let r = n_on / n_off;
                text.push_str(&format!("    {name}: {r:.2}\n"));
                ratio.insert(name.clone(), json!(r));
            }
        }
        if let Value::Object(m) = &mut json {
            m.insert("motors_off".into(), serde_json::to_value(&off)?);
            m.insert("psd_ratio_on_off".into(), Value::Object(ratio));
        }
    }
    let title = format!("Sensor noise (paper section II-C): {}", c.input.display());
    let svg = plot::noise_svg(&on, &title)?;
    let out = Outcome {
        json,
        text,
        fragment: on.toml_fragment(&vehicle),
        svg,
    };
    finish(c, &base_text, out)
}
