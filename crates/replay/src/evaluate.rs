//! Evaluation: run estimators over recordings and score them with BROAD's metric
//! ([`crate::metrics`]) — one recording ([`evaluate_recording`], the filters in parallel) or many
//! ([`load_all`], [`mean_over`]).
//!
//! # Example
//! ```
//! use hoverlab_replay::evaluate::{Init, Selection, evaluate_recording, filters_for};
//! use hoverlab_replay::io::{LoadOptions, load};
//! use hoverlab_flight::estimators::any::FilterParams;
//! # let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
//! #     .join("tests/data/broad/07_undisturbed_fast_rotation_B_excerpt_std.csv");
//! let rec = load(&path, LoadOptions::default())?;
//! let mut notes = Vec::new();
//! let kinds = filters_for(&Selection::from_names(&["mekf".into()])?, &rec, &mut notes)?;
//! let ev = evaluate_recording(&rec, &kinds, &FilterParams::default(), 0.0, Init::Calibration, notes)?;
//! let rmse = ev.report.filters[0].rmse_deg.expect("BROAD has a reference");
//! assert!(rmse.total < 5.0);
//! # Ok::<(), anyhow::Error>(())
//! ```

use crate::consistency::{self, Consistency};
use crate::io::{self, Format, LoadOptions, Recording, ReferenceKind};
use crate::metrics::{self, EulerError, Rmse};
use crate::reference_timing::{self, ReferenceTiming};
use anyhow::{Context, Result, bail};
use hoverlab_flight::calibration::{CalibrationParams, StartupCalibration};
use hoverlab_flight::estimators::FilterKind;
use hoverlab_flight::estimators::any::{AnyEstimator, FilterParams, is_available};
use hoverlab_flight::{AttitudeCovariance, AttitudeEstimator, EstimateFlags, Health, ImuSample, MagReading};
use nalgebra::{UnitQuaternion, Vector3};
use rayon::prelude::*;
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// How the estimators start.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum Init {
    /// the project's start-up calibration (`hoverlab_flight::calibration`) over the first
    /// seconds: TRIAD of the mean accelerometer and magnetometer, gyro bias = mean gyro (less
    /// the turn the compass saw, when the vehicle hovers and turns); when the recording starts
    /// neither at rest nor in a steady hover, falls back to `sensors` (and says so)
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
                        "filters start from the start-up calibration over the first {:.2} s (mean acc/mag TRIAD, gyro bias {:.2} °/s{})",
                        c.duration,
                        c.gyro_bias.norm().to_degrees(),
                        if c.turning {
                            format!(
                                ", less a turn of {:.2} °/s about the vertical that the compass saw",
                                c.turn_rate_body.norm().to_degrees()
                            )
                        } else {
                            String::new()
                        }
                    ),
                ),
                Err(e) => triad(&format!("start-up calibration failed ({e}); ")),
            }
        }
    }
}

/// The filters the user asked for, before looking at a recording.
#[derive(Clone, Debug, PartialEq)]
pub enum Selection {
    /// `all` (or nothing given): every estimator this build has that the recording can feed
    All,
    /// the named ones, in the order given
    Named(Vec<FilterKind>),
}

impl Selection {
    /// The selection of filter names as a command line gives them (`--filter mekf ekf`, `--filter
    /// mekf,ekf`, `--filter all`; nothing = all). An unknown name is an error listing the known ones.
    pub fn from_names(names: &[String]) -> Result<Selection> {
        if names.is_empty() || names.iter().any(|f| f == "all") {
            if names.len() > 1 {
                bail!("--filter all cannot be combined with filter names");
            }
            return Ok(Selection::All);
        }
        let mut kinds = Vec::new();
        for name in names.iter().flat_map(|f| f.split(',')) {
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
}

/// Read a filter-parameter TOML file (sections `[mekf]`, `[ekf]`, …), its values checked by
/// [`crate::filter_config::validate`].
pub fn load_filter_params(path: &Path) -> Result<FilterParams<f64>> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read filter config {}", path.display()))?;
    let params = toml::from_str(&text).with_context(|| format!("in filter config {}", path.display()))?;
    crate::filter_config::validate(&params).with_context(|| format!("in filter config {}", path.display()))?;
    Ok(params)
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

/// What an estimator said after each sample of a batch ([`run_samples`]).
#[derive(Clone, Debug, Default)]
pub struct Trace {
    /// the estimate after each sample (body-to-NED)
    pub estimates: Vec<UnitQuaternion<f64>>,
    /// what each update did (accelerometer / magnetometer rejected, at rest, …)
    pub flags: Vec<EstimateFlags>,
    /// the gyro-bias estimate after each sample (rad/s, body), for filters that estimate one
    pub gyro_bias: Vec<Option<Vector3<f64>>>,
    /// the reported 1σ of the attitude error after each sample (rad), for Kalman filters
    pub attitude_std: Vec<Option<Vector3<f64>>>,
    /// the attitude-error covariance after each sample, for filters that carry one
    pub covariance: Option<Vec<AttitudeCovariance<f64>>>,
    /// wall time of the batch (ns): the updates and the covariance reads
    pub elapsed_ns: f64,
}

/// Feed `samples` to `est` one by one and keep what it says after each; the covariance when
/// `keep_covariance` and the estimator has one.
pub fn run_samples(est: &mut AnyEstimator<f64>, samples: &[ImuSample<f64>], keep_covariance: bool) -> Trace {
    let n = samples.len();
    let mut t = Trace {
        estimates: Vec::with_capacity(n),
        flags: Vec::with_capacity(n),
        gyro_bias: Vec::with_capacity(n),
        attitude_std: Vec::with_capacity(n),
        covariance: est
            .attitude_covariance()
            .filter(|_| keep_covariance)
            .map(|_| Vec::with_capacity(n)),
        elapsed_ns: 0.0,
    };
    let start = Instant::now();
    for s in samples {
        let e = est.update(s);
        t.estimates.push(e.q_body_to_world);
        t.flags.push(e.flags);
        t.gyro_bias.push(e.gyro_bias);
        t.attitude_std.push(e.attitude_std);
        if let Some(c) = &mut t.covariance
            && let Some(p) = est.attitude_covariance()
        {
            c.push(p);
        }
    }
    t.elapsed_ns = start.elapsed().as_nanos() as f64;
    t
}

/// One estimator run over a whole recording.
pub struct FilterRun {
    /// which estimator
    pub kind: FilterKind,
    /// the estimate after each sample (body-to-NED)
    pub estimates: Vec<UnitQuaternion<f64>>,
    /// everything else the estimator said after each sample
    pub trace: Trace,
    /// wall time per sample (ns): the update (and, for Kalman filters, reading the covariance)
    pub ns_per_sample: f64,
    /// what the estimator skipped
    pub health: Health,
    /// `mekf` only: its final estimate of the magnetometer's delay behind the gyro
    pub mag_delay: Option<MagDelay>,
    /// `mekf` only: its hard-iron offset
    pub hard_iron: Option<HardIron>,
}

/// A hard-iron offset (`mekf`, [`hoverlab_flight::estimators::mekf::Mekf::hard_iron`]).
#[derive(Clone, Copy, Debug, Serialize)]
pub struct HardIron {
    /// the last estimate (body frame, the magnetometer's unit)
    pub offset: [f64; 3],
    /// it was being taken off the reading at the end
    pub corrected_at_end: bool,
    /// time it was taken off, in all (s)
    pub corrected_s: f64,
    /// the std per axis of its equation's residuals (the magnetometer's unit)
    pub residual_std: f64,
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
        let mag = mag.map_or(MagReading::None, |m| MagReading::Mag3(*m));
        hoverlab_flight::calibration::attitude_from_acc_mag(&s.acc_body, &mag).map(|(q, _)| q)
    })
}

/// Run `kind` over `rec`.
pub fn run_filter(rec: &Recording, kind: FilterKind, params: &FilterParams<f64>, start: Start) -> Result<FilterRun> {
    let mut est =
        AnyEstimator::new(kind, params).with_context(|| format!("{} is not in this build yet", kind.name()))?;
    if let Start::At(q0, bias) = start {
        est.initialize(q0, bias);
    }
    let mut trace = run_samples(&mut est, &rec.samples, true);
    let estimates = std::mem::take(&mut trace.estimates);
    // what only `mekf` with a magnetometer estimates: its delay and its hard-iron offset
    let (mag_delay, hard_iron) = match &est {
        AnyEstimator::Mekf(m) if rec.has_mag => {
            let (d, sd) = m.mag_delay();
            let (b, active, t, residual_std) = m.hard_iron();
            (
                Some(MagDelay {
                    ms: d * 1e3,
                    std_ms: sd * 1e3,
                }),
                Some(HardIron {
                    offset: [b.x, b.y, b.z],
                    corrected_at_end: active,
                    corrected_s: t,
                    residual_std,
                }),
            )
        }
        _ => (None, None),
    };
    Ok(FilterRun {
        kind,
        estimates,
        ns_per_sample: trace.elapsed_ns / rec.len().max(1) as f64,
        trace,
        health: est.health(),
        mag_delay,
        hard_iron,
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
    /// `mekf` with a magnetometer: its hard-iron offset (absent otherwise)
    #[serde(skip_serializing_if = "Option::is_none")]
    pub hard_iron: Option<HardIron>,
    /// what the filter did over the whole recording
    pub diagnostics: Diagnostics,
    /// attitude NEES and σ coverage over the scored samples ([`crate::consistency`]); null for
    /// filters without a covariance or when no scored sample has a usable one
    pub consistency: Option<Consistency>,
}

/// What a filter did over a whole recording (every sample, not only the scored ones).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Diagnostics {
    /// fraction of samples whose accelerometer was not fused (invalid or gated out)
    pub acc_rejected_fraction: f64,
    /// fraction of samples whose magnetometer was not fused (absent, invalid or gated out)
    pub mag_rejected_fraction: f64,
    /// time the filter's rest detector said the vehicle was still (s; 0 for filters without one)
    pub at_rest_s: f64,
    /// fraction of samples at rest
    pub at_rest_fraction: f64,
    /// times the magnetic reference was given up and learned again
    pub mag_readoptions: u32,
    /// fraction of samples whose gyro was read at its range (clipped; `mekf`, 0 for the others)
    pub gyr_clipped_fraction: f64,
    /// the final gyro-bias estimate (°/s, body x, y, z); null for filters without one
    pub final_gyro_bias_dps: Option<[f64; 3]>,
}

/// The [`Diagnostics`] of a run over `samples`.
pub fn diagnostics(samples: &[ImuSample<f64>], trace: &Trace, health: &Health) -> Diagnostics {
    let n = trace.flags.len().max(1) as f64;
    let count = |f: fn(&EstimateFlags) -> bool| trace.flags.iter().filter(|x| f(x)).count() as f64 / n;
    let at_rest_s = samples
        .iter()
        .zip(&trace.flags)
        .filter(|(s, f)| f.at_rest && s.dt.is_finite())
        .fold(0.0, |acc, (s, _)| acc + s.dt);
    let bias = trace
        .gyro_bias
        .last()
        .copied()
        .flatten()
        .filter(|b| b.iter().all(|x| x.is_finite()));
    Diagnostics {
        acc_rejected_fraction: count(|f| f.acc_rejected),
        mag_rejected_fraction: count(|f| f.mag_rejected),
        at_rest_s,
        at_rest_fraction: count(|f| f.at_rest),
        mag_readoptions: health.mag_readoptions,
        gyr_clipped_fraction: count(|f| f.gyr_clipped),
        final_gyro_bias_dps: bias.map(|b| [b.x.to_degrees(), b.y.to_degrees(), b.z.to_degrees()]),
    }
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
        hard_iron: run.hard_iron,
        diagnostics: diagnostics(&rec.samples, &run.trace, &run.health),
        consistency: run
            .trace
            .covariance
            .as_ref()
            .and_then(|c| consistency::consistency(&run.estimates, c, &rec.reference, window, rec.reference_std)),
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
    /// an external reference: its time offset from the IMU, as the gyro's turn rate shows it
    /// ([`crate::reference_timing`]); the scores do not correct for it
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reference_timing: Option<ReferenceTiming>,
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
        Format::Mcap => "mcap",
        Format::Dataflash => "dataflash",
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
        reference_timing: None,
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
    let window = metrics::scoring_window(rec, skip_s);
    let (start, note) = start_for(rec, init);
    notes.push(note);
    let runs: Vec<FilterRun> = kinds
        .par_iter()
        .map(|&k| run_filter(rec, k, params, start))
        .collect::<Result<Vec<_>>>()?;
    let mut report = recording_header(rec, skip_s, notes);
    report.filters = runs.iter().map(|r| report_run(rec, r, &window)).collect();
    report.reference_timing = reference_timing::measure(rec, &window);
    Ok(Evaluation { report, runs })
}

/// Mean RMSE (deg) of one filter over the recordings it could be scored on.
#[derive(Clone, Copy, Debug, Serialize, PartialEq)]
pub struct MeanRmse {
    /// mean total RMSE (deg)
    pub total: f64,
    /// mean inclination RMSE (deg)
    pub inclination: f64,
    /// mean heading RMSE (deg)
    pub heading: f64,
    /// recordings averaged
    pub recordings: usize,
}

/// The JSON of `hoverlab evaluate`.
#[derive(Serialize)]
pub struct EvaluateReport {
    /// one report per recording, in input order
    pub recordings: Vec<RecordingReport>,
    /// mean over recordings, per filter
    pub mean: BTreeMap<String, MeanRmse>,
    /// files named or found in a directory that were not read, and why
    pub skipped_files: Vec<io::SkippedFile>,
}

/// Read every recording (in parallel); the first failure stops the run.
pub fn load_all(paths: &[PathBuf], opts: &LoadOptions) -> Result<Vec<Recording>> {
    paths.par_iter().map(|p| io::load(p, opts.clone())).collect()
}

/// The mean over recordings of each filter's RMSE, in the order filters first appear.
pub fn mean_over(reports: &[RecordingReport]) -> BTreeMap<String, MeanRmse> {
    let mut acc: BTreeMap<String, (f64, f64, f64, usize)> = BTreeMap::new();
    for r in reports {
        for f in &r.filters {
            if let Some(x) = f.rmse_deg {
                let e = acc.entry(f.name.clone()).or_default();
                e.0 += x.total;
                e.1 += x.inclination;
                e.2 += x.heading;
                e.3 += 1;
            }
        }
    }
    acc.into_iter()
        .map(|(k, (t, i, h, n))| {
            let n_f = n as f64;
            (
                k,
                MeanRmse {
                    total: t / n_f,
                    inclination: i / n_f,
                    heading: h / n_f,
                    recordings: n,
                },
            )
        })
        .collect()
}
