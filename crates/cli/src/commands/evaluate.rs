//! `hoverlab evaluate`: every chosen estimator on many recordings, in parallel, a table per
//! recording and the mean over recordings of BROAD's RMSE (the per-dataset score of the BROAD
//! paper: the mean of the per-trial RMSEs).
//!
//! Each trial counts once ([`hoverlab_replay::io::expand_inputs`]): directories are expanded to
//! the recordings in them (`*_std.csv`, `TStick_*.csv`, `*.ulg`, `*.hdf5`, `*.h5`, `*.mcap`, `*.bin`); a trial held
//! as both `X.hdf5` and `X_std.csv` is read from the CSV, one as `X.ulg` and `X_std.csv` from the
//! log, and a file named twice is read once. The files left out are listed with the reason. A
//! BROAD `_std.csv` is read as ENU ([`hoverlab_replay::io::detect_frame`]).

use crate::common::{FilterArgs, InputsArg, NoVehicleArg, ReadArgs, warn_unused_read_options};
use crate::tables::table;
use anyhow::{Result, bail};
use hoverlab_replay::evaluate::{
    EvaluateReport, MeanRmse, RecordingReport, evaluate_recording, filters_for, mean_over,
};
use hoverlab_replay::io;
use rayon::prelude::*;
use serde::Serialize;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;
use std::path::PathBuf;

/// Arguments of `hoverlab evaluate`.
#[derive(clap::Args)]
#[command(
    after_help = "Each trial counts once: X_std.csv is read rather than its twin X.hdf5, X.ulg rather than
X_std.csv, a file named twice once; the files left out are listed.

Examples:
  hoverlab evaluate crates/replay/tests/data/broad crates/replay/tests/data/px4 --filter mekf madgwick
  hoverlab evaluate my_recordings/ --json"
)]
pub struct Args {
    #[command(flatten)]
    pub inputs: InputsArg,
    #[command(flatten)]
    pub filters: FilterArgs,
    #[command(flatten)]
    pub read: ReadArgs,
    /// Without a movement column, score the samples from this many seconds after the start.
    #[arg(long, value_name = "S", default_value_t = 0.0)]
    pub skip_s: f64,
    /// Write an interactive HTML report: DIR/index.html (per-trial bar charts, sortable tables) and one page per
    /// recording in DIR/recordings/.
    #[arg(long, value_name = "DIR")]
    pub report: Option<PathBuf>,
    /// Print the report as JSON.
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub no_vehicle: NoVehicleArg,
}

/// Run `hoverlab evaluate`.
pub fn run(args: Args) -> Result<()> {
    args.no_vehicle.refuse("evaluate")?;
    if args.skip_s.is_nan() || args.skip_s < 0.0 {
        bail!("--skip-s must be ≥ 0");
    }
    let selection = args.filters.selection()?;
    let params = args.filters.params()?;
    let inputs = io::expand_inputs(&args.inputs.paths("evaluate FILES_OR_DIRS... [OPTIONS]")?)?;
    let pages = report_pages(&inputs.files);
    // Streamed (issue 16): each recording is read, evaluated and dropped on its thread, so memory
    // does not grow with the number of recordings. One whose usable fraction is below
    // io::checks::MIN_USABLE_FRACTION is left out of the mean and listed with the reason.
    let results: Vec<Result<(RecordingReport, String), io::SkippedFile>> = inputs
        .files
        .par_iter()
        .zip(&pages)
        .map(|(path, page)| -> Result<_> {
            let rec = args.read.load(path)?;
            warn_unused_read_options(&rec, args.skip_s, &args.read);
            let usable = io::checks::usable_fraction(&rec);
            if usable < io::checks::MIN_USABLE_FRACTION {
                return Ok(Err(io::SkippedFile {
                    file: path.display().to_string(),
                    reason: format!(
                        "only {:.1} % of its samples have a finite gyro and accelerometer (threshold {} %)",
                        100.0 * usable,
                        100.0 * io::checks::MIN_USABLE_FRACTION
                    ),
                }));
            }
            let mut notes = Vec::new();
            let kinds = filters_for(&selection, &rec, &mut notes)?;
            let ev = evaluate_recording(&rec, &kinds, &params, args.skip_s, args.filters.init, notes)?;
            if let Some(dir) = &args.report {
                crate::report::recording::write_recording_page(dir, page, &rec, &ev)?;
            }
            Ok(Ok((ev.report, page.clone())))
        })
        .collect::<Result<_>>()?;
    let mut reports = Vec::new();
    let mut kept_pages = Vec::new();
    let mut skipped = inputs.skipped;
    for r in results {
        match r {
            Ok((rep, page)) => {
                reports.push(rep);
                kept_pages.push(page);
            }
            Err(s) => skipped.push(s),
        }
    }
    let by_dataset = group_means(&reports);
    let mean = mean_over(&reports);
    let out = Output {
        report: EvaluateReport {
            recordings: reports,
            mean,
            skipped_files: skipped,
        },
        by_dataset,
    };
    if let Some(dir) = &args.report {
        crate::report::recording::write_evaluate_index(dir, &out.report, &kept_pages)?;
    }
    if args.json {
        outln!("{}", serde_json::to_string_pretty(&out)?);
        return Ok(());
    }
    let (out, groups) = (&out.report, &out.by_dataset);
    let mut s = String::new();
    for r in &out.recordings {
        s.push_str(&table(r));
        s.push('\n');
    }
    for g in groups {
        let _ = writeln!(s, "{}:", g.label);
        write_means(&mut s, &g.mean);
    }
    if groups.len() > 1 {
        let _ = writeln!(
            s,
            "mean over all {} recordings of every dataset above (BROAD's metric, deg):",
            out.recordings.len()
        );
        write_means(&mut s, &out.mean);
    }
    if !out.skipped_files.is_empty() {
        let _ = writeln!(s, "files not read:");
        for f in &out.skipped_files {
            let _ = writeln!(s, "  {}: {}", f.file, f.reason);
        }
    }
    out!("{s}");
    Ok(())
}

/// The JSON of `evaluate`: the report, and the means per dataset (`by_dataset`).
#[derive(Serialize)]
struct Output {
    #[serde(flatten)]
    report: EvaluateReport,
    by_dataset: Vec<DatasetMean>,
}

/// The mean over the recordings of one dataset, labelled with what it averages.
#[derive(Serialize)]
struct DatasetMean {
    dataset: &'static str,
    label: String,
    recordings: Vec<String>,
    mean: BTreeMap<String, MeanRmse>,
}

/// The data set a recording belongs to: BROAD (its file names or `trials.json` beside it, CSV or
/// HDF5), RepoIMU (its own CSV), PX4 (a ULog), or other; means are never taken across them.
fn dataset_of(r: &RecordingReport) -> &'static str {
    let path = Path::new(&r.input);
    match r.format {
        "repoimu" => "RepoIMU",
        "ulog" => "PX4",
        "csv" | "hdf5" if io::detect_frame(path) == io::Frame::Enu => "BROAD",
        _ => "other",
    }
}

fn group_means(reports: &[RecordingReport]) -> Vec<DatasetMean> {
    ["BROAD", "RepoIMU", "PX4", "other"]
        .into_iter()
        .filter_map(|dataset| {
            let members: Vec<RecordingReport> = reports.iter().filter(|r| dataset_of(r) == dataset).cloned().collect();
            let what = match dataset {
                "BROAD" => "BROAD trials, BROAD's per-dataset score",
                "RepoIMU" => "RepoIMU trials (reference: the IMU's start pose)",
                "PX4" => "PX4 logs (reference: PX4's own estimate, agreement not accuracy)",
                _ => "other recordings",
            };
            (!members.is_empty()).then(|| DatasetMean {
                dataset,
                label: format!("mean over {} {what}, RMSE (deg)", members.len()),
                recordings: members.iter().map(|r| r.input.clone()).collect(),
                mean: mean_over(&members),
            })
        })
        .collect()
}

fn write_means(s: &mut String, mean: &BTreeMap<String, MeanRmse>) {
    let _ = writeln!(
        s,
        "  {:<27} {:>7} {:>7} {:>7} {:>11}",
        "filter", "total", "incl.", "head.", "recordings"
    );
    for (name, m) in mean {
        let _ = writeln!(
            s,
            "  {:<27} {:>7.2} {:>7.2} {:>7.2} {:>11}",
            name, m.total, m.inclination, m.heading, m.recordings
        );
    }
}

/// The page name of each recording in `--report DIR/recordings/` (distinct, inside the directory).
fn report_pages(files: &[std::path::PathBuf]) -> Vec<String> {
    let inputs: Vec<String> = files.iter().map(|p| p.display().to_string()).collect();
    crate::report::recording::page_names(&inputs)
}
