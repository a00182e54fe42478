//! `hoverlab estimate`: run attitude estimators on one recorded IMU file and score them against
//! its reference with BROAD's metric ([`hoverlab_replay::metrics`]). The reading, running and
//! scoring are [`hoverlab_replay`]'s; this command parses its arguments and prints.

use crate::common::{FilterArgs, InputArg, NoVehicleArg, ReadArgs, warn_unused_read_options};
use crate::tables::table;
use anyhow::{Result, bail};
use hoverlab_replay::evaluate::{FilterRun, evaluate_recording, filters_for};
use hoverlab_replay::io::Recording;
use hoverlab_replay::{consistency, metrics};
use std::fmt::Write as _;
use std::path::PathBuf;

/// The estimates of one run as CSV (body FRD to NED; errors against the reference, NaN without
/// one), with what the filter did at each sample: `acc_rejected`, `mag_rejected`, `at_rest` (0/1),
/// the attitude `nees` ([`hoverlab_replay::consistency`], allowing for the reference's own error
/// when `--reference-std-deg` states it; NaN for filters without a covariance,
/// without a reference, or with an unusable covariance), `mag_hard_iron` (0/1: a hard-iron
/// offset was taken off the magnetometer reading, `mekf`) and `gyr_clipped` (0/1: a gyro axis
/// was read at its range in the fusion interval, `mekf`).
pub fn estimates_csv(rec: &Recording, run: &FilterRun) -> String {
    let mut s = String::with_capacity(rec.len() * 140);
    s.push_str("t_s,quat_w,quat_x,quat_y,quat_z,roll_deg,pitch_deg,yaw_deg,err_total_deg,err_inclination_deg,err_heading_deg,acc_rejected,mag_rejected,at_rest,nees,mag_hard_iron,gyr_clipped\n");
    for (k, ((t, q), r)) in rec.t_s.iter().zip(&run.estimates).zip(&rec.reference).enumerate() {
        let (roll, pitch, yaw) = q.euler_angles();
        let e = r.map(|r| metrics::attitude_error(q, &r));
        let f = |x: Option<f64>| x.map_or("nan".to_string(), |v| format!("{:.6}", v.to_degrees()));
        let flags = run.trace.flags.get(k).copied().unwrap_or_default();
        let nees = match (r, run.trace.covariance.as_ref().and_then(|c| c.get(k))) {
            (Some(r), Some(p)) => consistency::nees_against(p, q, r, rec.reference_std),
            _ => None,
        };
        let _ = writeln!(
            s,
            "{t},{:.9},{:.9},{:.9},{:.9},{:.6},{:.6},{:.6},{},{},{},{},{},{},{},{},{}",
            q.w,
            q.i,
            q.j,
            q.k,
            roll.to_degrees(),
            pitch.to_degrees(),
            yaw.to_degrees(),
            f(e.map(|e| e.total)),
            f(e.map(|e| e.inclination)),
            f(e.map(|e| e.heading)),
            u8::from(flags.acc_rejected),
            u8::from(flags.mag_rejected),
            u8::from(flags.at_rest),
            nees.map_or("nan".to_string(), |v| format!("{v:.6}")),
            u8::from(flags.mag_hard_iron),
            u8::from(flags.gyr_clipped)
        );
    }
    s
}

/// Arguments of `hoverlab estimate`.
#[derive(clap::Args)]
#[command(after_help = "Examples:
  hoverlab estimate crates/flight/tests/data/synthetic_imu_100hz.csv --skip-s 5 --filter mekf madgwick
  hoverlab estimate crates/replay/tests/data/px4/sample_excerpt.ulg --json")]
pub struct Args {
    #[command(flatten)]
    pub input: InputArg,
    #[command(flatten)]
    pub read: ReadArgs,
    #[command(flatten)]
    pub filters: FilterArgs,
    /// Without a movement column, score the samples from this many seconds after the start.
    #[arg(long, value_name = "S", default_value_t = 0.0)]
    pub skip_s: f64,
    /// Write each filter's estimates to DIR/FILTER.csv and the report to DIR/report.json.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Write an interactive HTML report to DIR/report.html (attitude, errors over time, sensor inputs, flags).
    #[arg(long, value_name = "DIR")]
    pub report: Option<PathBuf>,
    /// Print the report as JSON.
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub no_vehicle: NoVehicleArg,
}

/// Run `hoverlab estimate`.
pub fn run(args: Args) -> Result<()> {
    args.no_vehicle.refuse("estimate")?;
    if args.skip_s.is_nan() || args.skip_s < 0.0 {
        bail!("--skip-s must be ≥ 0");
    }
    let selection = args.filters.selection()?;
    let params = args.filters.params()?;
    let rec = args.read.load(args.input.path("estimate")?)?;
    warn_unused_read_options(&rec, args.skip_s, &args.read);
    let mut notes = Vec::new();
    let kinds = filters_for(&selection, &rec, &mut notes)?;
    let ev = evaluate_recording(&rec, &kinds, &params, args.skip_s, args.filters.init, notes)?;
    let report = &ev.report;
    let json = serde_json::to_string_pretty(report)? + "\n";
    if let Some(dir) = &args.out {
        let o = crate::output::OutputDir::create(dir)?;
        for run in &ev.runs {
            o.write(&format!("{}.csv", run.kind.name()), estimates_csv(&rec, run).as_bytes())?;
        }
        o.write("report.json", json.as_bytes())?;
        o.commit()?;
    }
    if let Some(dir) = &args.report {
        crate::report::recording::write_estimate_report(dir, &rec, &ev)?;
    }
    if args.json {
        out!("{json}");
    } else {
        out!("{}", table(report));
    }
    Ok(())
}
