//! `hoverlab paper`: every experiment of the paper on the vehicle (default: the
//! built-in prototype), the report written to `--out`.

use crate::common::VehicleArg;
use anyhow::{Context, Result};
use indicatif::{ProgressBar, ProgressStyle};
use std::path::PathBuf;

/// Arguments of `hoverlab paper`.
#[derive(clap::Args)]
#[command(after_help = "Examples:
  hoverlab paper
  hoverlab paper --seeds 20 --out out/paper20 --vehicle my_vehicle.toml")]
pub struct Args {
    #[command(flatten)]
    vehicle: VehicleArg,
    /// Directory for report.md, report.html, the SVG plots, summary.json and the CSV series.
    #[arg(long, default_value = "out/paper")]
    out: PathBuf,
    /// Trials per experiment (Monte Carlo over seeds, in parallel).
    #[arg(long, default_value_t = 5)]
    seeds: u64,
    /// Print summary.json to standard output.
    #[arg(long)]
    json: bool,
    /// Controller file (TOML, as `hoverlab design --controller`); default: the paper's design.
    #[arg(long, value_name = "FILE")]
    controller: Option<PathBuf>,
}

/// Run the paper's experiments and write the report.
pub fn run(args: Args) -> Result<()> {
    let vehicle = args.vehicle.load()?;
    let config = match &args.controller {
        None => hoverlab_design::paper::ControllerConfig::default(),
        Some(p) => crate::commands::simulate::load_controller(p)?,
    };
    anyhow::ensure!(args.seeds >= 1, "--seeds must be at least 1");
    let total = hoverlab_sim::paper::run_count(args.seeds);
    let bar = ProgressBar::new(total).with_style(
        ProgressStyle::with_template("{prefix} [{bar:30}] {pos}/{len} runs, {elapsed}")
            .unwrap_or(ProgressStyle::default_bar()),
    );
    bar.set_prefix("paper");
    // shown only when the job outlasts a second
    bar.set_draw_target(indicatif::ProgressDrawTarget::hidden());
    let started = std::time::Instant::now();
    let shown = std::sync::atomic::AtomicBool::new(false);
    let tick = || {
        if !shown.load(std::sync::atomic::Ordering::Relaxed) && started.elapsed().as_secs_f64() > 1.0 {
            shown.store(true, std::sync::atomic::Ordering::Relaxed);
            bar.set_draw_target(indicatif::ProgressDrawTarget::stderr());
        }
        bar.inc(1);
    };
    let (summary, figures) =
        hoverlab_sim::paper::run_paper_with(&vehicle, &config, args.seeds, &tick).context("paper experiments")?;
    bar.finish_and_clear();
    for f in &summary.failed_trials {
        eprintln!(
            "warning: {} trial {} failed ({}); the tables are over the other trials",
            f.experiment, f.trial, f.error
        );
    }
    let o = crate::output::OutputDir::create(&args.out)?;
    crate::report::write_report(o.path(), &summary, &figures, &vehicle)
        .with_context(|| format!("writing the report into {}", args.out.display()))?;
    o.commit()?;
    if args.json {
        outln!("{}", serde_json::to_string_pretty(&summary)?);
    } else {
        outln!("report: {}", args.out.join("report.html").display());
        print_tables(&summary)?;
    }
    Ok(())
}

fn print_euler_table(
    title: &str,
    table: &std::collections::BTreeMap<String, hoverlab_sim::paper::EulerTable>,
) -> Result<()> {
    outln!("{title}");
    for (k, t) in table {
        outln!(
            "  {k:28} φ {:6.2}/{:6.2}  θ {:6.2}/{:6.2}  ψ {:6.2}/{:6.2}",
            t.roll.std_deg,
            t.roll.mean_deg,
            t.pitch.std_deg,
            t.pitch.mean_deg,
            t.yaw.std_deg,
            t.yaw.mean_deg
        );
    }
    Ok(())
}

fn print_tables(s: &hoverlab_sim::paper::Summary) -> Result<()> {
    use crate::report::format::{seconds_or, sig};
    use hoverlab_sim::paper_numbers::{self as paper, std_mean_words};
    print_euler_table(
        &format!(
            "Table III (std / mean, deg; paper EKF {}, linear KF {}):",
            std_mean_words(&paper::TABLE3_EKF),
            std_mean_words(&paper::TABLE3_LINEAR_KF)
        ),
        &s.table3,
    )?;
    outln!(
        "  linear KF max |ψ̂| {}° (true max {}°)",
        sig(s.linear_kf_max_abs_yaw_deg, 3),
        sig(s.true_max_abs_yaw_deg, 3)
    );
    print_euler_table(
        &format!("Table VII (paper {}):", std_mean_words(&paper::TABLE7_EKF)),
        &s.table7,
    )?;
    outln!(
        "Fig. 15: settling {} (real range finder, {}), {} (idealized)",
        seconds_or(s.fig15.settling_time_s, "never"),
        if s.fig15.range_finder_saturated {
            "saturated at the start"
        } else {
            "never saturated"
        },
        seconds_or(s.fig15_ideal.settling_time_s, "never")
    );
    let ok = s.outcomes.iter().filter(|o| o.outcome.is_ok()).count();
    outln!("outcomes: {ok} of {} closed-loop trials ok", s.outcomes.len());
    for o in s.outcomes.iter().filter(|o| !o.outcome.is_ok()) {
        outln!("  {} trial {}: {}", o.experiment, o.trial, o.outcome);
    }
    let c = s.as_flown.lqr12.continuous.as_ref();
    let ms = |x: Option<f64>| x.map_or("none".to_string(), |v| format!("{} ms", sig(v * 1e3, 3)));
    outln!(
        "on the plant as flown (motor lag): Fig. 7's least damping {} at {} Hz; DLQR delay margin {} (lag-aware design: {})",
        c.map_or("—".into(), |c| sig(c.min_damping, 2)),
        c.map_or("—".into(), |c| sig(c.min_damping_frequency_hz, 3)),
        ms(s.as_flown.dlqr8.margins.all_inputs.delay_margin_s),
        ms(s.as_flown_lag.dlqr8.margins.all_inputs.delay_margin_s)
    );
    for f in &s.failed_trials {
        outln!(
            "  {} trial {}: failed, left out of the tables: {}",
            f.experiment,
            f.trial,
            f.error
        );
    }
    outln!("{} seed(s), {:.1} s", s.seeds, s.elapsed_s);
    Ok(())
}
