//! `hoverlab evaluate`: every chosen estimator on many recordings, in parallel, a table per
//! recording and the mean over recordings of BROAD's RMSE (the per-dataset score of the BROAD
//! paper: the mean of the per-trial RMSEs).
//!
//! Directories are expanded to the recordings in them ([`crate::io::expand_inputs`]): `*_std.csv`,
//! `TStick_*.csv` and `*.ulg`; HDF5 files only when named, so that a BROAD folder holding both
//! forms of a trial counts it once. A BROAD `_std.csv` is read as ENU ([`crate::io::detect_frame`]).

use super::estimate::{self, FilterArgs, RecordingReport};
use crate::io::{self, LoadOptions, Recording};
use anyhow::{Result, bail};
use rayon::prelude::*;
use serde::Serialize;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::PathBuf;

/// Arguments of `hoverlab evaluate`.
#[derive(clap::Args)]
pub struct Args {
    /// Recordings (any format `estimate` reads), or directories holding them: a directory contributes its
    /// `*_std.csv`, `TStick_*.csv` and `*.ulg`; BROAD's `.hdf5`/`.h5` files are read only when named (a BROAD
    /// folder holds each trial as both `X.hdf5` and `X_std.csv`, which would count it twice).
    #[arg(required = true, value_name = "FILES_OR_DIRS")]
    pub inputs: Vec<PathBuf>,
    #[command(flatten)]
    pub filters: FilterArgs,
    /// Without a movement column, score the samples from this many seconds after the start.
    #[arg(long, value_name = "S", default_value_t = 0.0)]
    pub skip_s: f64,
    /// Print the report as JSON.
    #[arg(long)]
    pub json: bool,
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
}

/// Read every recording (in parallel); the first failure stops the run.
pub fn load_all(paths: &[PathBuf]) -> Result<Vec<Recording>> {
    paths.par_iter().map(|p| io::load(p, LoadOptions::default())).collect()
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

/// Run `hoverlab evaluate`.
pub fn run(args: Args) -> Result<()> {
    if args.skip_s.is_nan() || args.skip_s < 0.0 {
        bail!("--skip-s must be ≥ 0");
    }
    let selection = args.filters.selection()?;
    let params = args.filters.params()?;
    let paths = io::expand_inputs(&args.inputs)?;
    let recs = load_all(&paths)?;
    let reports: Vec<RecordingReport> = recs
        .par_iter()
        .map(|rec| {
            let mut notes = Vec::new();
            let kinds = estimate::filters_for(&selection, rec, &mut notes)?;
            Ok(estimate::evaluate_recording(rec, &kinds, &params, args.skip_s, args.filters.init, notes)?.report)
        })
        .collect::<Result<_>>()?;
    let mean = mean_over(&reports);
    let out = EvaluateReport {
        recordings: reports,
        mean,
    };
    if args.json {
        println!("{}", serde_json::to_string_pretty(&out)?);
        return Ok(());
    }
    let mut s = String::new();
    for r in &out.recordings {
        s.push_str(&estimate::table(r));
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
    print!("{s}");
    Ok(())
}
