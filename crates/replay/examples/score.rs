//! Score estimators on a recording with BROAD's metric:
//!
//! ```text
//! cargo run --release -p hoverlab-replay --example score -- FILE [FILTER...]
//! ```
//! (default file: the committed BROAD excerpt; default filters: all the recording can feed.)

use hoverlab_flight::estimators::any::FilterParams;
use hoverlab_replay::evaluate::{Init, Selection, evaluate_recording, filters_for};
use hoverlab_replay::io::{LoadOptions, load};
use std::path::PathBuf;

fn main() -> anyhow::Result<()> {
    let mut args = std::env::args().skip(1);
    let path = args.next().map(PathBuf::from).unwrap_or_else(|| {
        PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join("tests/data/broad/07_undisturbed_fast_rotation_B_excerpt_std.csv")
    });
    let names: Vec<String> = args.collect();
    let rec = load(&path, LoadOptions::default())?;
    let mut notes = Vec::new();
    let kinds = filters_for(&Selection::from_names(&names)?, &rec, &mut notes)?;
    let ev = evaluate_recording(&rec, &kinds, &FilterParams::default(), 0.0, Init::Calibration, notes)?;
    println!("{} ({} samples)", path.display(), rec.len());
    for f in &ev.report.filters {
        match f.rmse_deg {
            Some(r) => println!(
                "  {:<27} total {:6.2}°  inclination {:6.2}°  heading {:6.2}°",
                f.name, r.total, r.inclination, r.heading
            ),
            None => println!("  {:<27} not scored (no reference)", f.name),
        }
    }
    Ok(())
}
