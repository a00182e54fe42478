//! `hoverlab simulate FILE`: run a closed-loop scenario file over seeds, write
//! the series as CSV and print the metrics.

use crate::common::{VehicleArg, load_vehicle, safe_file_stem};
use crate::output::OutputDir;
use anyhow::{Context, Result};
use hoverlab_flight::estimators::any::FilterParams;
use hoverlab_replay::evaluate::load_filter_params;
use hoverlab_sim::experiments::{euler_error_stats_deg, for_each_trial};
use hoverlab_sim::monte_carlo::{McSummary, TrialStats, summarize, trial_stats};
use hoverlab_sim::{Designed, RunOptions, RunOutput, Scenario};
use serde_json::json;
use std::path::{Path, PathBuf};

/// Arguments of `hoverlab simulate`.
#[derive(clap::Args)]
#[command(after_help = "Examples:
  hoverlab simulate crates/sim/tests/data/hover_turn.toml --seeds 4 --out out/hover
  hoverlab simulate scenario.toml --vehicle my_vehicle.toml --json")]
pub struct Args {
    /// Scenario file (TOML; see the sim crate's `scenario` docs or the README).
    file: PathBuf,
    /// Trials (seed streams 0..N), run in parallel.
    #[arg(long, default_value_t = 1)]
    seeds: u64,
    /// Directory for one CSV per trial (`NAME_trialK.csv`, NAME the scenario's name with every
    /// character but letters, digits, `-`, `_`, `.` and leading dots made `_`, so nothing is
    /// written outside it) and metrics.json.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Print the metrics as JSON.
    #[arg(long)]
    json: bool,
    /// Controller file (TOML, as `hoverlab design --controller`: weights, and
    /// `plant = "lag"` for the lag-aware design); default: the scenario's `[controller] file`,
    /// else the paper's.
    #[arg(long, value_name = "FILE")]
    controller: Option<PathBuf>,
    /// Vehicle file, in place of the scenario's `vehicle` (default: the scenario's, else the paper's prototype).
    #[command(flatten)]
    vehicle: VehicleArg,
}

/// What a statistic over zero samples prints instead of a number.
const NO_DATA: &str = "no data: no sensor sample was scored (the run ended before its first one)";

/// A scenario file with everything it names loaded: the vehicle, the controller file
/// (`[controller] file`) and the feedback estimator's parameters (`[estimators] feedback_config`),
/// their paths relative to the scenario file. Errors name the file and the field.
pub(crate) struct LoadedScenario {
    /// the scenario, `estimators.feedback_params` filled in
    pub sc: Scenario,
    /// its vehicle (default: the paper's prototype)
    pub vehicle: hoverlab_model::Vehicle,
    /// its controller file's configuration, when it names one
    pub controller: Option<hoverlab_design::paper::ControllerConfig>,
}

fn relative_to(file: &Path, p: &Path) -> PathBuf {
    if p.is_relative() {
        file.parent().unwrap_or(Path::new(".")).join(p)
    } else {
        p.to_path_buf()
    }
}

/// Read a controller file (`design --controller` format); the error names the file.
pub(crate) fn load_controller(p: &Path) -> Result<hoverlab_design::paper::ControllerConfig> {
    let text = std::fs::read_to_string(p).with_context(|| format!("cannot read controller file {}", p.display()))?;
    hoverlab_design::paper::ControllerConfig::from_toml(&text)
        .with_context(|| format!("in controller file {}", p.display()))
}

/// The feedback estimator's parameters: the loop's tuning (eq. 26 for the EKF) with every field
/// the file gives replaced, then validated as `--filter-config` is.
fn load_feedback_params(p: &Path) -> Result<FilterParams<f64>> {
    // the file alone first: unknown sections or fields and wrong types are named with its line
    load_filter_params(p)?;
    let text = std::fs::read_to_string(p).with_context(|| format!("cannot read filter config {}", p.display()))?;
    let file: toml::Table = toml::from_str(&text).with_context(|| format!("in filter config {}", p.display()))?;
    let toml::Value::Table(mut base) = toml::Value::try_from(hoverlab_sim::closed_loop::filter_params(true))? else {
        anyhow::bail!("the loop's filter parameters are not a table");
    };
    for (section, fields) in file {
        match (base.get_mut(&section), fields) {
            (Some(toml::Value::Table(b)), toml::Value::Table(f)) => b.extend(f),
            (_, f) => {
                base.insert(section, f);
            }
        }
    }
    let params: FilterParams<f64> = toml::Value::Table(base)
        .try_into()
        .with_context(|| format!("in filter config {}", p.display()))?;
    hoverlab_replay::filter_config::validate(&params).with_context(|| format!("in filter config {}", p.display()))?;
    Ok(params)
}

/// Read and validate a scenario file and the files it names.
pub(crate) fn load_scenario(file: &Path, vehicle_override: Option<hoverlab_model::Vehicle>) -> Result<LoadedScenario> {
    let text = std::fs::read_to_string(file).with_context(|| format!("cannot read scenario {}", file.display()))?;
    let mut sc = Scenario::from_toml(&text).with_context(|| format!("in scenario file {}", file.display()))?;
    let vehicle = match (vehicle_override, &sc.vehicle) {
        (Some(v), _) => v,
        (None, None) => hoverlab_model::Vehicle::default(),
        (None, Some(p)) => load_vehicle(&relative_to(file, p)).with_context(|| {
            format!(
                "scenario file {} field `vehicle` = {:?} (a path relative to the scenario's folder)",
                file.display(),
                p.display().to_string()
            )
        })?,
    };
    let controller = match &sc.controller.file {
        None => None,
        Some(p) => Some(
            load_controller(&relative_to(file, p))
                .with_context(|| format!("scenario file {} field `controller.file`", file.display()))?,
        ),
    };
    if let Some(p) = &sc.estimators.feedback_config {
        let params = load_feedback_params(&relative_to(file, p))
            .with_context(|| format!("scenario file {} field `estimators.feedback_config`", file.display()))?;
        sc.estimators.feedback_params = Some(params);
    }
    sc.disturbance
        .check_vehicle(&vehicle)
        .map_err(|e| anyhow::anyhow!("in scenario file {}: {e}", file.display()))?;
    Ok(LoadedScenario {
        sc,
        vehicle,
        controller,
    })
}

/// Run the scenario.
pub fn run(args: Args) -> Result<()> {
    let LoadedScenario {
        sc,
        vehicle,
        controller,
    } = load_scenario(
        &args.file,
        args.vehicle
            .vehicle
            .is_some()
            .then(|| args.vehicle.load())
            .transpose()?,
    )?;
    anyhow::ensure!(args.seeds >= 1, "--seeds must be at least 1");
    let config = match (&args.controller, controller) {
        (Some(p), _) => load_controller(p)?,
        (None, Some(c)) => c,
        (None, None) => hoverlab_design::paper::ControllerConfig::default(),
    };
    let designed = Designed::with_config(&vehicle, &config, sc.rates.control_hz)?;
    // Streamed (issue 16): each trial is reduced to its metrics (and its CSV written) on the
    // thread that ran it, the metrics printed in trial order; a failing trial is reported, named,
    // and the others go on. `--out` is written whole or not at all (crate::output).
    let out = args.out.as_deref().map(OutputDir::create).transpose()?;
    let stem = safe_file_stem(&sc.name);
    let out_path = out.as_ref().map(|o| o.path().to_path_buf());
    let reduce = |r: RunOutput| -> Result<(serde_json::Value, String, TrialStats), String> {
        if let Some(dir) = &out_path {
            let name = format!("{stem}_trial{}.csv", r.trial);
            std::fs::write(dir.join(&name), r.series.to_csv())
                .map_err(|e| format!("cannot write {name} into the output folder: {e}"))?;
        }
        let stats = trial_stats(&sc, &r);
        Ok((trial_metrics(&r, &stats), r.outcome.to_string(), stats))
    };
    let mut stream = MetricsStream::new(&sc.name, args.seeds, args.json, out.as_ref())?;
    for_each_trial(
        &sc,
        &vehicle,
        &designed,
        args.seeds,
        RunOptions { record: true },
        &|| {},
        &reduce,
        &mut |r| stream.push(r),
    )?;
    let failed = stream.finish()?;
    if let Some(o) = out {
        o.commit()?;
    }
    if let Some((n, first)) = failed {
        anyhow::bail!(
            "{n} of {} trials failed (each is listed with its error; the others' results are complete); the first: {first}",
            args.seeds
        );
    }
    Ok(())
}

/// One trial's entry of `metrics.json`.
fn trial_metrics(r: &RunOutput, stats: &TrialStats) -> serde_json::Value {
    let filters: Vec<_> = r
        .filters
        .iter()
        .map(|f| {
            // No finite error sample (the run ended before its first sensor sample):
            // `euler_error_deg` is null and `note` says "no data", never a row of zeros.
            let Some(s) = euler_error_stats_deg(r, f.kind) else {
                return json!({"name": f.kind.name(), "in_loop": f.in_loop, "skipped_samples": f.skipped,
                              "euler_error_deg": null, "note": NO_DATA});
            };
            let axis = |k: usize| json!({"mean_deg": s[k].mean, "std_deg": s[k].std, "mae_deg": s[k].mae});
            json!({"name": f.kind.name(), "in_loop": f.in_loop, "skipped_samples": f.skipped,
                   "euler_error_deg": {"roll": axis(0), "pitch": axis(1), "yaw": axis(2)}})
        })
        .collect();
    let last = r.t.len().saturating_sub(1);
    json!({
        "trial": r.trial,
        "outcome": r.outcome.outcome.name(),
        "outcome_t_s": r.outcome.t_s,
        "outcome_reason": r.outcome.reason,
        "diverged": r.diverged,
        "range_saturated_samples": r.range_saturated_samples,
        "final_position_ned_m": [r.truth_pos[0].get(last), r.truth_pos[1].get(last), r.truth_pos[2].get(last)],
        "position_error_rms_m": stats.position_error_rms_m,
        "height_error_rms_m": stats.height_error_rms_m,
        "attitude_error_rms_deg": stats.attitude_error_rms_deg,
        "peak_pwm_us": stats.peak_pwm_us,
        "filters": filters,
    })
}

/// `metrics.json` (into `--out`) and the printed metrics, written one trial at a time in trial
/// order: `{"scenario", "seeds", "trials": [...], "failed_trials"}`; a failed trial's entry is
/// `{"trial", "outcome": "failed", "error"}`.
struct MetricsStream {
    name: String,
    json: bool,
    file: Option<std::io::BufWriter<std::fs::File>>,
    count: u64,
    failed: Option<(u64, String)>,
    error: Option<anyhow::Error>,
    /// each finished trial's figures, for the summary (a few numbers a trial)
    stats: Vec<TrialStats>,
}

impl MetricsStream {
    fn new(name: &str, seeds: u64, json: bool, out: Option<&OutputDir>) -> Result<Self> {
        let file = match out {
            None => None,
            Some(o) => Some(std::io::BufWriter::new(
                std::fs::File::create(o.path().join("metrics.json")).context("cannot create metrics.json")?,
            )),
        };
        let mut s = MetricsStream {
            name: name.to_string(),
            json,
            file,
            count: 0,
            failed: None,
            error: None,
            stats: Vec::new(),
        };
        s.emit_json(&format!(
            "{{\n  \"scenario\": {},\n  \"seeds\": {seeds},\n  \"trials\": [",
            json!(name)
        ))?;
        Ok(s)
    }

    /// Text to metrics.json and, with `--json`, to stdout.
    fn emit_json(&mut self, text: &str) -> Result<()> {
        use std::io::Write as _;
        if let Some(f) = &mut self.file {
            f.write_all(text.as_bytes()).context("cannot write metrics.json")?;
        }
        if self.json {
            out!("{text}");
        }
        Ok(())
    }

    fn push(
        &mut self,
        r: Result<Result<(serde_json::Value, String, TrialStats), String>, hoverlab_sim::closed_loop::RunError>,
    ) {
        if self.error.is_none()
            && let Err(e) = self.push_inner(r)
        {
            self.error = Some(e);
        }
    }

    fn push_inner(
        &mut self,
        r: Result<Result<(serde_json::Value, String, TrialStats), String>, hoverlab_sim::closed_loop::RunError>,
    ) -> Result<()> {
        let trial = self.count;
        let (entry, outcome) = match r {
            Ok(Ok((entry, outcome, stats))) => {
                self.stats.push(stats);
                (entry, outcome)
            }
            Ok(Err(write_error)) => anyhow::bail!("trial {trial}: {write_error}"),
            Err(e) => {
                let msg = match e {
                    hoverlab_sim::closed_loop::RunError::Trial { source, .. } => source.to_string(),
                    e => e.to_string(),
                };
                let n = self.failed.as_ref().map_or(0, |f| f.0) + 1;
                let first = self.failed.take().map_or(format!("trial {trial}: {msg}"), |f| f.1);
                self.failed = Some((n, first));
                eprintln!("{} trial {trial} failed: {msg}", self.name);
                (
                    json!({"trial": trial, "outcome": "failed", "error": msg}),
                    String::new(),
                )
            }
        };
        let sep = if self.count == 0 { "" } else { "," };
        let pretty = serde_json::to_string_pretty(&entry)?.replace('\n', "\n    ");
        self.emit_json(&format!("{sep}\n    {pretty}"))?;
        if !self.json {
            self.print_text(trial, &entry, &outcome)?;
        }
        self.count += 1;
        Ok(())
    }

    fn print_text(&self, trial: u64, t: &serde_json::Value, outcome: &str) -> Result<()> {
        if let Some(e) = t["error"].as_str() {
            outln!("{} trial {trial}: failed: {e}", self.name);
            return Ok(());
        }
        outln!(
            "{} trial {trial}: {}; range finder saturated {} samples",
            self.name,
            outcome,
            t["range_saturated_samples"]
        );
        for f in t["filters"].as_array().into_iter().flatten() {
            let e = &f["euler_error_deg"];
            if e.is_null() {
                outln!("  {:28} {NO_DATA}", f["name"].as_str().unwrap_or(""));
                continue;
            }
            outln!(
                "  {:28} std φ {:.3} θ {:.3} ψ {:.3} deg; mean φ {:.3} θ {:.3} ψ {:.3} deg",
                f["name"].as_str().unwrap_or(""),
                e["roll"]["std_deg"].as_f64().unwrap_or(f64::NAN),
                e["pitch"]["std_deg"].as_f64().unwrap_or(f64::NAN),
                e["yaw"]["std_deg"].as_f64().unwrap_or(f64::NAN),
                e["roll"]["mean_deg"].as_f64().unwrap_or(f64::NAN),
                e["pitch"]["mean_deg"].as_f64().unwrap_or(f64::NAN),
                e["yaw"]["mean_deg"].as_f64().unwrap_or(f64::NAN),
            );
        }
        Ok(())
    }

    /// Close the document; the number of failed trials and the first one's error, if any.
    fn finish(mut self) -> Result<Option<(u64, String)>> {
        use std::io::Write as _;
        if let Some(e) = self.error.take() {
            return Err(e);
        }
        let n = self.failed.as_ref().map_or(0, |f| f.0);
        // a failed trial counts as not ok in the success rate
        let mut summary = summarize(&self.stats);
        summary.trials += n as usize;
        summary.success_rate = if summary.trials == 0 {
            0.0
        } else {
            summary.ok as f64 / summary.trials as f64
        };
        let pretty = serde_json::to_string_pretty(&summary)?.replace('\n', "\n  ");
        self.emit_json(&format!(
            "\n  ],\n  \"failed_trials\": {n},\n  \"summary\": {pretty}\n}}\n"
        ))?;
        if !self.json {
            print_summary(&summary)?;
        }
        if let Some(f) = &mut self.file {
            f.flush().context("cannot write metrics.json")?;
        }
        Ok(self.failed)
    }
}

/// The distribution over the trials, one line per figure.
pub(crate) fn print_summary(m: &McSummary) -> Result<()> {
    outln!(
        "success: {} of {} trials ok ({:.1} %)",
        m.ok,
        m.trials,
        100.0 * m.success_rate
    );
    for (name, s) in [
        ("position error RMS (m)", &m.position_error_rms_m),
        ("height error RMS (m)", &m.height_error_rms_m),
        ("attitude error RMS (deg)", &m.attitude_error_rms_deg),
        ("peak PWM (µs)", &m.peak_pwm_us),
    ] {
        match s {
            Some(s) => outln!("  {name:26} mean {:.4}  p95 {:.4}  worst {:.4}", s.mean, s.p95, s.worst),
            None => outln!("  {name:26} {NO_DATA}"),
        }
    }
    Ok(())
}
