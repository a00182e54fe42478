//! Evaluate estimators over files and directories, each trial once, with the consistency of the
//! Kalman filters:
//!
//! ```text
//! cargo run --release -p hoverlab-replay --example evaluate_many -- FILES_OR_DIRS...
//! ```
//! (default: the committed test data, where the BROAD excerpt's HDF5 twin is skipped.)

use hoverlab_flight::estimators::FilterKind;
use hoverlab_flight::estimators::any::FilterParams;
use hoverlab_replay::evaluate::{Init, evaluate_recording, load_all, mean_over};
use hoverlab_replay::io::expand_inputs;
use rayon::prelude::*;
use std::path::PathBuf;

fn main() -> anyhow::Result<()> {
    let mut inputs: Vec<PathBuf> = std::env::args().skip(1).map(PathBuf::from).collect();
    if inputs.is_empty() {
        let data = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data");
        inputs = vec![data.join("broad"), data.join("px4/sample_excerpt.ulg")];
    }
    let found = expand_inputs(&inputs)?;
    for s in &found.skipped {
        println!("skipped {}: {}", s.file, s.reason);
    }
    let recs = load_all(&found.files, &Default::default())?;
    let kinds = [FilterKind::Mekf, FilterKind::Ekf, FilterKind::Mahony];
    let reports = recs
        .par_iter()
        .map(|r| Ok(evaluate_recording(r, &kinds, &FilterParams::default(), 0.0, Init::Calibration, vec![])?.report))
        .collect::<anyhow::Result<Vec<_>>>()?;
    for r in &reports {
        println!("{} ({} samples)", r.input, r.samples);
        for f in &r.filters {
            let total = f.rmse_deg.map_or(f64::NAN, |x| x.total);
            match f.consistency {
                Some(c) => println!(
                    "  {:<8} total {total:6.2}°  NEES {:8.2}  within 1σ/2σ/3σ {:.3}/{:.3}/{:.3}",
                    f.name, c.mean_nees, c.within_1sigma, c.within_2sigma, c.within_3sigma
                ),
                None => println!("  {:<8} total {total:6.2}°  (no covariance)", f.name),
            }
        }
    }
    for (name, m) in mean_over(&reports) {
        println!("mean {name:<8} total {:.2}° over {} recordings", m.total, m.recordings);
    }
    Ok(())
}
