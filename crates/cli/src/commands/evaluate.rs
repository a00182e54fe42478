//! `hoverlab evaluate`: every chosen estimator on many recordings, in parallel, a table per
//! recording and the mean over recordings of BROAD's RMSE (the per-dataset score of the BROAD
//! paper: the mean of the per-trial RMSEs).
//!
//! Each trial counts once ([`hoverlab_replay::io::expand_inputs`]): directories are expanded to
//! the recordings in them (`*_std.csv`, `TStick_*.csv`, `*.ulg`, `*.hdf5`, `*.h5`, `*.mcap`, `*.bin`); a trial held
//! as both `X.hdf5` and `X_std.csv` is read from the CSV, one as `X.ulg` and `X_std.csv` from the
//! log, and a file named twice is read once. The files left out are listed with the reason. A
//! BROAD `_std.csv` is read as ENU ([`hoverlab_replay::io::detect_frame`]).

use crate::common::{FilterArgs, ReadArgs};
use crate::tables::table;
use anyhow::{Result, bail};
use hoverlab_replay::evaluate::{
    EvaluateReport, RecordingReport, evaluate_recording, filters_for, load_all, mean_over,
};
use hoverlab_replay::io;
use rayon::prelude::*;
use std::fmt::Write as _;
use std::path::PathBuf;

/// Arguments of `hoverlab evaluate`.
#[derive(clap::Args)]
pub struct Args {
    /// Recordings (any format `estimate` reads), or directories holding them (`*_std.csv`, `TStick_*.csv`, `*.ulg`,
    /// `*.hdf5`, `*.h5`, `*.mcap`, `*.bin`). Each trial counts once: `X_std.csv` is read rather than its twin `X.hdf5`, `X.ulg` rather
    /// than `X_std.csv`, a file named twice once; the files left out are listed.
    #[arg(required = true, value_name = "FILES_OR_DIRS")]
    pub inputs: Vec<PathBuf>,
    #[command(flatten)]
    pub filters: FilterArgs,
    #[command(flatten)]
    pub read: ReadArgs,
    /// Without a movement column, score the samples from this many seconds after the start.
    #[arg(long, value_name = "S", default_value_t = 0.0)]
    pub skip_s: f64,
    /// Print the report as JSON.
    #[arg(long)]
    pub json: bool,
}

/// Run `hoverlab evaluate`.
pub fn run(args: Args) -> Result<()> {
    if args.skip_s.is_nan() || args.skip_s < 0.0 {
        bail!("--skip-s must be ≥ 0");
    }
    let selection = args.filters.selection()?;
    let params = args.filters.params()?;
    let inputs = io::expand_inputs(&args.inputs)?;
    let recs = load_all(&inputs.files, &args.read.options())?;
    let reports: Vec<RecordingReport> = recs
        .par_iter()
        .map(|rec| {
            let mut notes = Vec::new();
            let kinds = filters_for(&selection, rec, &mut notes)?;
            Ok(evaluate_recording(rec, &kinds, &params, args.skip_s, args.filters.init, notes)?.report)
        })
        .collect::<Result<_>>()?;
    let mean = mean_over(&reports);
    let out = EvaluateReport {
        recordings: reports,
        mean,
        skipped_files: inputs.skipped,
    };
    if args.json {
        outln!("{}", serde_json::to_string_pretty(&out)?);
        return Ok(());
    }
    let mut s = String::new();
    for r in &out.recordings {
        s.push_str(&table(r));
        s.push('\n');
    }
    let _ = writeln!(s, "mean over recordings, BROAD RMSE (deg):");
    let _ = writeln!(
        s,
        "  {:<27} {:>7} {:>7} {:>7} {:>11}",
        "filter", "total", "incl.", "head.", "recordings"
    );
    for (name, m) in &out.mean {
        let _ = writeln!(
            s,
            "  {:<27} {:>7.2} {:>7.2} {:>7.2} {:>11}",
            name, m.total, m.inclination, m.heading, m.recordings
        );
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
