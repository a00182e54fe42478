//! `hoverlab paper`: every experiment of the paper on the vehicle (default: the
//! built-in prototype), the report written to `--out`.

use crate::common::VehicleArg;
use anyhow::{Context, Result};
use indicatif::{ProgressBar, ProgressStyle};
use std::path::PathBuf;

/// Arguments of `hoverlab paper`.
#[derive(clap::Args)]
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
}

/// Run the paper's experiments and write the report.
pub fn run(args: Args) -> Result<()> {
    let vehicle = args.vehicle.load()?;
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
        hoverlab_sim::paper::run_paper(&vehicle, args.seeds, &tick).context("paper experiments")?;
    bar.finish_and_clear();
    crate::report::write_report(&args.out, &summary, &figures, &vehicle)
        .with_context(|| format!("writing the report into {}", args.out.display()))?;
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
    print_euler_table(
        "Table III (std / mean, deg; paper EKF 2.02/0.33 1.78/0.12 1.02/0.13, linear KF 4.80/2.62 3.09/0.40 7.38/7.06):",
        &s.table3,
    )?;
    outln!(
        "  linear KF max |ψ̂| {:.1}° (true max {:.1}°)",
        s.linear_kf_max_abs_yaw_deg,
        s.true_max_abs_yaw_deg
    );
    print_euler_table("Table VII (paper 2.26/0.25 1.75/0.10 0.70/0.11):", &s.table7)?;
    outln!(
        "Fig. 15: settling {:?} s (real range finder, saturated: {}), {:?} s (idealized)",
        s.fig15.settling_time_s,
        s.fig15.range_finder_saturated,
        s.fig15_ideal.settling_time_s
    );
    let ok = s.outcomes.iter().filter(|o| o.outcome.is_ok()).count();
    outln!("outcomes: {ok} of {} closed-loop trials ok", s.outcomes.len());
    for o in s.outcomes.iter().filter(|o| !o.outcome.is_ok()) {
        outln!("  {} trial {}: {}", o.experiment, o.trial, o.outcome);
    }
    let c = s.as_flown.lqr12.continuous.as_ref();
    outln!(
        "on the plant as flown (motor lag): Fig. 7's least damping {:.3} at {:.2} Hz; DLQR delay margin {:.1} ms (lag-aware design: {:.1} ms)",
        c.map_or(f64::NAN, |c| c.min_damping),
        c.map_or(f64::NAN, |c| c.min_damping_frequency_hz),
        s.as_flown.dlqr8.margins.all_inputs.delay_margin_s.unwrap_or(f64::NAN) * 1e3,
        s.as_flown_lag
            .dlqr8
            .margins
            .all_inputs
            .delay_margin_s
            .unwrap_or(f64::NAN)
            * 1e3
    );
    outln!("{} seed(s), {:.1} s", s.seeds, s.elapsed_s);
    Ok(())
}
