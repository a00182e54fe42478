//! `hoverlab simulate FILE`: run a closed-loop scenario file over seeds, write
//! the series as CSV and print the metrics.

use crate::common::{load_vehicle, safe_file_stem, write_atomic};
use anyhow::{Context, Result};
use hoverlab_sim::experiments::{euler_error_stats_deg, run_trials};
use hoverlab_sim::{Designed, RunOptions, Scenario};
use serde_json::json;
use std::path::PathBuf;

/// Arguments of `hoverlab simulate`.
#[derive(clap::Args)]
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
    /// `plant = "lag"` for the lag-aware design); default: the paper's.
    #[arg(long, value_name = "FILE")]
    controller: Option<PathBuf>,
}

/// What a statistic over zero samples prints instead of a number.
const NO_DATA: &str = "no data: no sensor sample was scored (the run ended before its first one)";

/// Run the scenario.
pub fn run(args: Args) -> Result<()> {
    let text =
        std::fs::read_to_string(&args.file).with_context(|| format!("cannot read scenario {}", args.file.display()))?;
    let sc = Scenario::from_toml(&text).with_context(|| format!("in scenario file {}", args.file.display()))?;
    anyhow::ensure!(args.seeds >= 1, "--seeds must be at least 1");
    let vehicle = match &sc.vehicle {
        None => hoverlab_model::Vehicle::default(),
        Some(p) => {
            let p = if p.is_relative() {
                args.file.parent().unwrap_or(std::path::Path::new(".")).join(p)
            } else {
                p.clone()
            };
            load_vehicle(&p)?
        }
    };
    let config = match &args.controller {
        None => hoverlab_design::paper::ControllerConfig::default(),
        Some(p) => {
            let text =
                std::fs::read_to_string(p).with_context(|| format!("cannot read controller file {}", p.display()))?;
            hoverlab_design::paper::ControllerConfig::from_toml(&text)
                .with_context(|| format!("in controller file {}", p.display()))?
        }
    };
    let designed = Designed::with_config(&vehicle, &config, sc.rates.control_hz)?;
    let runs = run_trials(
        &sc,
        &vehicle,
        &designed,
        args.seeds,
        RunOptions {
            record: args.out.is_some(),
        },
        &|| {},
    )?;
    let mut trials = Vec::new();
    for r in &runs {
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
        trials.push(json!({
            "trial": r.trial,
            "outcome": r.outcome.outcome.name(),
            "outcome_t_s": r.outcome.t_s,
            "outcome_reason": r.outcome.reason,
            "diverged": r.diverged,
            "range_saturated_samples": r.range_saturated_samples,
            "final_position_ned_m": [r.truth_pos[0].get(last), r.truth_pos[1].get(last), r.truth_pos[2].get(last)],
            "filters": filters,
        }));
    }
    let metrics = json!({"scenario": sc.name, "seeds": args.seeds, "trials": trials});
    if let Some(dir) = &args.out {
        let stem = safe_file_stem(&sc.name);
        for r in &runs {
            write_atomic(
                &dir.join(format!("{stem}_trial{}.csv", r.trial)),
                r.series.to_csv().as_bytes(),
            )?;
        }
        write_atomic(
            &dir.join("metrics.json"),
            serde_json::to_string_pretty(&metrics)?.as_bytes(),
        )?;
    }
    if args.json {
        outln!("{}", serde_json::to_string_pretty(&metrics)?);
    } else {
        for (r, t) in runs.iter().zip(&trials) {
            outln!(
                "{} trial {}: {}; range finder saturated {} samples",
                sc.name,
                r.trial,
                r.outcome,
                r.range_saturated_samples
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
        }
    }
    Ok(())
}
