//! `hoverlab estimate`: run attitude estimators on one recorded IMU file and score them against
//! its reference with BROAD's metric ([`crate::metrics`]).
//!
//! The pieces [`evaluate`](super::evaluate) and [`tune`](super::tune) share live here: the filter
//! selection, the filter-parameter file, running one filter over a recording, and the report of
//! one recording.

use crate::common::write_atomic;
use crate::io::{self, Format, Frame, LoadOptions, Recording, ReferenceKind, frames::attitude_from_acc_mag};
use crate::metrics::{self, EulerError, Rmse};
use anyhow::{Context, Result, bail};
use hoverlab_flight::calibration::{CalibrationParams, StartupCalibration};
use hoverlab_flight::estimators::FilterKind;
use hoverlab_flight::estimators::any::{AnyEstimator, FilterParams, is_available};
use hoverlab_flight::{AttitudeEstimator, Health, MagReading};
use nalgebra::{UnitQuaternion, Vector3};
use serde::Serialize;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// How the estimators start.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum, Default)]
pub enum Init {
    /// the project's start-up calibration (`hoverlab_flight::calibration`) over the first
    /// seconds: TRIAD of the mean accelerometer and magnetometer, gyro bias = mean gyro; when
    /// the recording does not start at rest, falls back to `sensors` (and says so)
    #[default]
    Calibration,
    /// from the first sample's accelerometer and magnetometer (TRIAD; heading 0 without a
    /// magnetometer), zero gyro bias — as BROAD's benchmark does
    Sensors,
    /// the estimator's own start (no `initialize` call)
    Filter,
}

/// The state every filter of one recording starts from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Start {
    /// the filter starts itself
    Own,
    /// `initialize(q, bias)` before the first sample
    At(UnitQuaternion<f64>, Vector3<f64>),
}

/// The start of [`Init`] on `rec`, and a note saying what it was.
pub fn start_for(rec: &Recording, init: Init) -> (Start, String) {
    let triad = |why: &str| match initial_attitude(rec) {
        Some(q) => (
            Start::At(q, Vector3::zeros()),
            format!("{why}filters start from TRIAD of the first sample, zero gyro bias"),
        ),
        None => (
            Start::Own,
            format!("{why}no usable accelerometer sample: filters start themselves"),
        ),
    };
    match init {
        Init::Filter => (Start::Own, "filters start themselves (--init filter)".into()),
        Init::Sensors => triad(""),
        Init::Calibration => {
            let mut cal = StartupCalibration::new(CalibrationParams::<f64>::default());
            let need = cal.params().min_duration;
            for s in &rec.samples {
                if cal.duration() >= need {
                    break;
                }
                cal.push(s);
            }
            match cal.finish() {
                Ok(c) => (
                    Start::At(c.q_body_to_world, c.gyro_bias),
                    format!(
                        "filters start from the start-up calibration over the first {:.2} s (mean acc/mag TRIAD, gyro bias {:.2} °/s)",
                        c.duration,
                        c.gyro_bias.norm().to_degrees()
                    ),
                ),
                Err(e) => triad(&format!("start-up calibration failed ({e}); ")),
            }
        }
    }
}

/// `--filter NAME ...|all` and `--filter-config FILE`, shared by estimate, evaluate and tune.
#[derive(clap::Args, Clone, Debug, Default)]
pub struct FilterArgs {
    /// Estimators to run, by name, or `all` (default). `linear-kf` needs pwm columns; `all` skips it without them.
    #[arg(long = "filter", value_name = "NAME", num_args = 1..)]
    pub filters: Vec<String>,
    /// TOML file with estimator parameters, one section per filter (`[mekf]`, `[ekf]`, …), as `hoverlab tune` prints.
    #[arg(long, value_name = "FILE")]
    pub filter_config: Option<PathBuf>,
    /// How the estimators start.
    #[arg(long, value_enum, default_value_t = Init::Calibration)]
    pub init: Init,
}

/// The filters the user asked for, before looking at a recording.
#[derive(Clone, Debug, PartialEq)]
pub enum Selection {
    /// `all` (or nothing given): every estimator this build has that the recording can feed
    All,
    /// the named ones, in the order given
    Named(Vec<FilterKind>),
}

impl FilterArgs {
    /// Parse the names of `--filter`.
    pub fn selection(&self) -> Result<Selection> {
        if self.filters.is_empty() || self.filters.iter().any(|f| f == "all") {
            if self.filters.len() > 1 {
                bail!("--filter all cannot be combined with filter names");
            }
            return Ok(Selection::All);
        }
        let mut kinds = Vec::new();
        for name in self.filters.iter().flat_map(|f| f.split(',')) {
            let kind = FilterKind::from_name(name.trim()).with_context(|| {
                let names: Vec<&str> = FilterKind::ALL.iter().map(|k| k.name()).collect();
                format!("unknown filter {name:?}; known: {}, all", names.join(", "))
            })?;
            if !kinds.contains(&kind) {
                kinds.push(kind);
            }
        }
        Ok(Selection::Named(kinds))
    }

    /// The parameters of `--filter-config`, or the defaults.
    pub fn params(&self) -> Result<FilterParams<f64>> {
        match &self.filter_config {
            None => Ok(FilterParams::default()),
            Some(path) => load_filter_params(path),
        }
    }
}

/// Read a filter-parameter TOML file (sections `[mekf]`, `[ekf]`, …).
pub fn load_filter_params(path: &Path) -> Result<FilterParams<f64>> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read filter config {}", path.display()))?;
    toml::from_str(&text).with_context(|| format!("in filter config {}", path.display()))
}

/// The estimators to run on `rec`: `all` leaves out those the recording cannot feed (and says
/// so in `notes`); a named one it cannot feed is an error.
pub fn filters_for(selection: &Selection, rec: &Recording, notes: &mut Vec<String>) -> Result<Vec<FilterKind>> {
    let available = is_available;
    match selection {
        Selection::All => {
            let mut kinds = Vec::new();
            for k in FilterKind::ALL {
                if k.needs_pwm() && !rec.has_pwm {
                    notes.push(format!("{} skipped: the input has no pwm_1..pwm_4 columns", k.name()));
                } else if !available(k) {
                    notes.push(format!("{} skipped: not in this build yet", k.name()));
                } else {
                    kinds.push(k);
                }
            }
            Ok(kinds)
        }
        Selection::Named(kinds) => {
            for &k in kinds {
                if k.needs_pwm() && !rec.has_pwm {
                    bail!(
                        "{} needs the PWM commands (columns pwm_1..pwm_4), which {} lacks",
                        k.name(),
                        rec.source.display()
                    );
                }
                if !available(k) {
                    bail!("{} is not in this build yet", k.name());
                }
            }
            Ok(kinds.clone())
        }
    }
}

/// One estimator run over a whole recording.
pub struct FilterRun {
    /// which estimator
    pub kind: FilterKind,
    /// the estimate after each sample (body-to-NED)
    pub estimates: Vec<UnitQuaternion<f64>>,
    /// wall time per sample (ns), the update only
    pub ns_per_sample: f64,
    /// what the estimator skipped
    pub health: Health,
    /// `mekf` only: its final estimate of the magnetometer's delay behind the gyro
    pub mag_delay: Option<MagDelay>,
}

/// An estimated magnetometer delay (`mekf`, [`hoverlab_flight::estimators::mekf::Mekf::mag_delay`]).
#[derive(Clone, Copy, Debug, Serialize)]
pub struct MagDelay {
    /// the estimate (ms; positive: the magnetometer lags the gyro)
    pub ms: f64,
    /// its standard deviation (ms)
    pub std_ms: f64,
}

/// The start attitude of [`Init::Sensors`]: TRIAD of the first sample with a usable accelerometer.
pub fn initial_attitude(rec: &Recording) -> Option<UnitQuaternion<f64>> {
    rec.samples.iter().find_map(|s| {
        let mag = match &s.mag {
            MagReading::Mag3(m) if m.iter().all(|x| x.is_finite()) => Some(m),
            _ => None,
        };
        if rec.has_mag && mag.is_none() {
            return None;
        }
        attitude_from_acc_mag(&s.acc_body, mag)
    })
}

/// Run `kind` over `rec`.
pub fn run_filter(rec: &Recording, kind: FilterKind, params: &FilterParams<f64>, start: Start) -> Result<FilterRun> {
    let mut est =
        AnyEstimator::new(kind, params).with_context(|| format!("{} is not in this build yet", kind.name()))?;
    if let Start::At(q0, bias) = start {
        est.initialize(q0, bias);
    }
    let mut estimates = Vec::with_capacity(rec.len());
    let start = Instant::now();
    for s in &rec.samples {
        estimates.push(est.update(s).q_body_to_world);
    }
    let elapsed = start.elapsed();
    let mag_delay = match &est {
        AnyEstimator::Mekf(m) if rec.has_mag => {
            let (d, sd) = m.mag_delay();
            Some(MagDelay {
                ms: d * 1e3,
                std_ms: sd * 1e3,
            })
        }
        _ => None,
    };
    Ok(FilterRun {
        kind,
        estimates,
        ns_per_sample: elapsed.as_nanos() as f64 / rec.len().max(1) as f64,
        health: est.health(),
        mag_delay,
    })
}

/// The score of one filter on one recording (an entry of the JSON `filters` list).
#[derive(Clone, Debug, Serialize)]
pub struct FilterReport {
    /// filter name
    pub name: String,
    /// BROAD's RMSE (deg); null when no sample could be scored
    pub rmse_deg: Option<Rmse>,
    /// ZYX Euler-angle error statistics (deg); null when no sample could be scored
    pub euler_error_deg: Option<EulerError>,
    /// wall time of one update (ns)
    pub ns_per_sample: f64,
    /// samples inside the scoring window left out: reference NaN (or estimate non-finite)
    pub skipped_samples: usize,
    /// samples scored
    pub scored_samples: usize,
    /// sensor readings the estimator itself skipped as invalid (NaN/inf/zero), summed over sensors
    pub sensor_skips: u32,
    /// `mekf` with a magnetometer: the magnetometer delay it estimated (absent otherwise)
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mag_delay: Option<MagDelay>,
}

/// Score a run.
pub fn report_run(rec: &Recording, run: &FilterRun, window: &[bool]) -> FilterReport {
    let s = metrics::score(&run.estimates, &rec.reference, window);
    FilterReport {
        name: run.kind.name().to_string(),
        rmse_deg: s.rmse_deg,
        euler_error_deg: s.euler_error_deg,
        ns_per_sample: run.ns_per_sample,
        skipped_samples: s.skipped_samples,
        scored_samples: s.scored_samples,
        sensor_skips: run.health.skipped_total(),
        mag_delay: run.mag_delay,
    }
}

/// The report of one recording.
#[derive(Clone, Debug, Serialize)]
pub struct RecordingReport {
    /// the input file
    pub input: String,
    /// the format it was read as
    pub format: &'static str,
    /// number of samples
    pub samples: usize,
    /// duration (s)
    pub duration_s: f64,
    /// what the reference is
    pub reference: String,
    /// samples without a reference (NaN), in the whole file
    pub reference_nan_samples: usize,
    /// which samples the RMSE is over
    pub scored_over: String,
    /// what the reader and the filter selection did (conversions, alignments, skipped filters)
    pub notes: Vec<String>,
    /// one entry per filter
    pub filters: Vec<FilterReport>,
}

/// Everything of one recording: the report and the runs (for `--out`).
pub struct Evaluation {
    /// the scores
    pub report: RecordingReport,
    /// the estimates
    pub runs: Vec<FilterRun>,
}

/// A name for the format.
pub fn format_name(f: Format) -> &'static str {
    match f {
        Format::Csv => "csv",
        Format::Repoimu => "repoimu",
        Format::Ulog => "ulog",
        Format::Hdf5 => "hdf5",
    }
}

/// The report skeleton of a recording (no filters yet).
pub fn recording_header(rec: &Recording, skip_s: f64, notes: Vec<String>) -> RecordingReport {
    let reference = match &rec.reference_kind {
        ReferenceKind::GroundTruth => "external reference (motion capture)".to_string(),
        ReferenceKind::OnboardEstimate(s) => s.clone(),
        ReferenceKind::None => "none: no RMSE".to_string(),
    };
    let scored_over = if rec.movement.is_some() {
        "samples with movement = 1 (BROAD)".to_string()
    } else {
        format!("samples from {skip_s} s after the start")
    };
    let mut all_notes = rec.notes.clone();
    all_notes.extend(notes);
    RecordingReport {
        input: rec.source.display().to_string(),
        format: format_name(rec.format),
        samples: rec.len(),
        duration_s: rec.t_s.last().unwrap_or(&0.0) - rec.t_s.first().unwrap_or(&0.0),
        reference,
        reference_nan_samples: rec.reference_nan(),
        scored_over,
        notes: all_notes,
        filters: Vec::new(),
    }
}

/// Run `kinds` on `rec` (in parallel) and score them.
pub fn evaluate_recording(
    rec: &Recording,
    kinds: &[FilterKind],
    params: &FilterParams<f64>,
    skip_s: f64,
    init: Init,
    mut notes: Vec<String>,
) -> Result<Evaluation> {
    use rayon::prelude::*;
    let window = metrics::scoring_window(rec, skip_s);
    let (start, note) = start_for(rec, init);
    notes.push(note);
    let runs: Vec<FilterRun> = kinds
        .par_iter()
        .map(|&k| run_filter(rec, k, params, start))
        .collect::<Result<Vec<_>>>()?;
    let mut report = recording_header(rec, skip_s, notes);
    report.filters = runs.iter().map(|r| report_run(rec, r, &window)).collect();
    Ok(Evaluation { report, runs })
}

fn fmt_opt(x: Option<f64>, width: usize, prec: usize) -> String {
    match x {
        Some(v) if v.is_finite() => format!("{v:>width$.prec$}"),
        _ => format!("{:>width$}", "—"),
    }
}

/// The readable table of one recording.
pub fn table(report: &RecordingReport) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{} ({}, {} samples, {:.1} s)\n  reference: {}\n  scored over: {}; {} samples have no reference",
        report.input,
        report.format,
        report.samples,
        report.duration_s,
        report.reference,
        report.scored_over,
        report.reference_nan_samples
    );
    for n in &report.notes {
        let _ = writeln!(s, "  note: {n}");
    }
    let _ = writeln!(
        s,
        "  {:<27} {:>7} {:>7} {:>7} | {:>13} {:>13} {:>13} | {:>9} {:>7}",
        "RMSE (deg)", "total", "incl.", "head.", "roll mean/sd", "pitch mean/sd", "yaw mean/sd", "ns/sample", "skipped"
    );
    for f in &report.filters {
        let r = f.rmse_deg;
        let e = f.euler_error_deg;
        let ms = |m: Option<metrics::MeanStd>| match m {
            Some(m) => format!("{:>6.2}/{:<6.2}", m.mean, m.std),
            None => format!("{:>13}", "—"),
        };
        let _ = writeln!(
            s,
            "  {:<27} {} {} {} | {} {} {} | {:>9.0} {:>7}",
            f.name,
            fmt_opt(r.map(|r| r.total), 7, 2),
            fmt_opt(r.map(|r| r.inclination), 7, 2),
            fmt_opt(r.map(|r| r.heading), 7, 2),
            ms(e.map(|e| e.roll)),
            ms(e.map(|e| e.pitch)),
            ms(e.map(|e| e.yaw)),
            f.ns_per_sample,
            f.skipped_samples
        );
    }
    for f in &report.filters {
        if let Some(d) = f.mag_delay {
            let _ = writeln!(
                s,
                "  {}: magnetometer {:.1} ± {:.1} ms behind the gyro (estimated, compensated)",
                f.name, d.ms, d.std_ms
            );
        }
    }
    s
}

/// The estimates of one run as CSV (body FRD to NED; errors against the reference, NaN without one).
pub fn estimates_csv(rec: &Recording, run: &FilterRun) -> String {
    let mut s = String::with_capacity(rec.len() * 120);
    s.push_str("t_s,quat_w,quat_x,quat_y,quat_z,roll_deg,pitch_deg,yaw_deg,err_total_deg,err_inclination_deg,err_heading_deg\n");
    for ((t, q), r) in rec.t_s.iter().zip(&run.estimates).zip(&rec.reference) {
        let (roll, pitch, yaw) = q.euler_angles();
        let e = r.map(|r| metrics::attitude_error(q, &r));
        let f = |x: Option<f64>| x.map_or("nan".to_string(), |v| format!("{:.6}", v.to_degrees()));
        let _ = writeln!(
            s,
            "{t},{:.9},{:.9},{:.9},{:.9},{:.6},{:.6},{:.6},{},{},{}",
            q.w,
            q.i,
            q.j,
            q.k,
            roll.to_degrees(),
            pitch.to_degrees(),
            yaw.to_degrees(),
            f(e.map(|e| e.total)),
            f(e.map(|e| e.inclination)),
            f(e.map(|e| e.heading))
        );
    }
    s
}

/// Arguments of `hoverlab estimate`.
#[derive(clap::Args)]
pub struct Args {
    /// Recording: `_std.csv`-layout CSV, RepoIMU CSV, PX4 ULog (`.ulg`) or BROAD's HDF5 (`.hdf5`, `.h5`).
    #[arg(long, value_name = "FILE")]
    pub input: PathBuf,
    /// Frames of a CSV or HDF5 input (default: ENU for BROAD files and HDF5, else NED).
    #[arg(long, value_enum)]
    pub frame: Option<Frame>,
    /// Format of the input (default: from the extension and header).
    #[arg(long, value_enum)]
    pub format: Option<Format>,
    #[command(flatten)]
    pub filters: FilterArgs,
    /// Without a movement column, score the samples from this many seconds after the start.
    #[arg(long, value_name = "S", default_value_t = 0.0)]
    pub skip_s: f64,
    /// Write each filter's estimates to DIR/FILTER.csv and the report to DIR/report.json.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Print the report as JSON.
    #[arg(long)]
    pub json: bool,
}

/// Run `hoverlab estimate`.
pub fn run(args: Args) -> Result<()> {
    if args.skip_s.is_nan() || args.skip_s < 0.0 {
        bail!("--skip-s must be ≥ 0");
    }
    let selection = args.filters.selection()?;
    let params = args.filters.params()?;
    let rec = io::load(
        &args.input,
        LoadOptions {
            format: args.format,
            frame: args.frame,
        },
    )?;
    let mut notes = Vec::new();
    let kinds = filters_for(&selection, &rec, &mut notes)?;
    let ev = evaluate_recording(&rec, &kinds, &params, args.skip_s, args.filters.init, notes)?;
    let report = &ev.report;
    let json = serde_json::to_string_pretty(report)? + "\n";
    if let Some(dir) = &args.out {
        for run in &ev.runs {
            write_atomic(
                &dir.join(format!("{}.csv", run.kind.name())),
                estimates_csv(&rec, run).as_bytes(),
            )?;
        }
        write_atomic(&dir.join("report.json"), json.as_bytes())?;
    }
    if args.json {
        print!("{json}");
    } else {
        print!("{}", table(report));
    }
    Ok(())
}
