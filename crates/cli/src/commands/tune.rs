//! `hoverlab tune`: search one estimator's parameters that minimise the mean total RMSE (BROAD's
//! metric) over the given recordings, and print them as the TOML `--filter-config` reads.
//!
//! The search is [`hoverlab_replay::tune`]'s Nelder–Mead over the logarithms of the filter's
//! positive floating-point parameters (all of them, or those named by `--param`); deterministic
//! and bounded by `--max-evals`.

use crate::common::{InputsArg, NoVehicleArg, ReadArgs, warn_unused_read_options};
use anyhow::{Context, Result, bail};
use hoverlab_flight::estimators::FilterKind;
use hoverlab_flight::estimators::any::FilterParams;
use hoverlab_replay::evaluate::{Init, Start, load_all, load_filter_params, start_for};
use hoverlab_replay::io::{self, Recording};
use hoverlab_replay::tune::{Space, nelder_mead, objective};
use serde::Serialize;
use serde_json::Value;
use std::path::PathBuf;

/// Arguments of `hoverlab tune`.
#[derive(clap::Args)]
#[command(after_help = "Examples:
  hoverlab tune crates/replay/tests/data/broad --filter madgwick --max-evals 20
  hoverlab tune my_recordings/ --filter mekf --param acc_noise_density > mekf.toml")]
pub struct Args {
    /// Recordings (or directories of them) to tune on.
    #[command(flatten)]
    pub input: InputsArg,
    /// The estimator to tune.
    #[arg(long, value_name = "NAME")]
    pub filter: String,
    /// Start from these parameters (TOML, as printed) instead of the defaults.
    #[arg(long, value_name = "FILE")]
    pub filter_config: Option<PathBuf>,
    /// Tune only these parameters (field names of the filter's section; default: every positive float).
    #[arg(long = "param", value_name = "NAME")]
    pub params: Vec<String>,
    /// Most objective evaluations (each runs the filter on every recording).
    #[arg(long, default_value_t = 200)]
    pub max_evals: usize,
    /// Without a movement column, score the samples from this many seconds after the start.
    #[arg(long, value_name = "S", default_value_t = 0.0)]
    pub skip_s: f64,
    /// How the estimator starts.
    #[arg(long, value_enum, default_value_t = Init::Calibration)]
    pub init: Init,
    #[command(flatten)]
    pub read: ReadArgs,
    /// Print the result as JSON (the TOML is in its `toml` field).
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub no_vehicle: NoVehicleArg,
}

#[derive(Serialize)]
struct TuneJson {
    filter: &'static str,
    recordings: Vec<String>,
    parameters_tuned: Vec<String>,
    initial_mean_total_rmse_deg: f64,
    best_mean_total_rmse_deg: f64,
    evaluations: usize,
    params: Value,
    toml: String,
}

/// Run `hoverlab tune`.
pub fn run(args: Args) -> Result<()> {
    args.no_vehicle.refuse("tune")?;
    let kind = FilterKind::from_name(&args.filter).with_context(|| format!("unknown filter {:?}", args.filter))?;
    let start = match &args.filter_config {
        Some(p) => load_filter_params(p)?,
        None => FilterParams::default(),
    };
    if args.max_evals == 0 {
        bail!("--max-evals must be at least 1");
    }
    let paths = io::expand_inputs(&args.input.paths("tune FILES_OR_DIRS... --filter NAME [OPTIONS]")?)?.files;
    let mut recs = load_all(&paths, &args.read.options())?;
    for rec in &mut recs {
        args.read.apply_to_reference(rec)?;
    }
    for rec in &recs {
        warn_unused_read_options(rec, args.skip_s, &args.read);
        if kind.needs_pwm() && !rec.has_pwm {
            bail!(
                "{} needs pwm_1..pwm_4 columns, which {} lacks",
                kind.name(),
                rec.source.display()
            );
        }
        if rec.reference.iter().all(Option::is_none) {
            bail!("{} has no reference attitude to tune against", rec.source.display());
        }
    }
    let space = Space::new(kind, &start, &args.params)?;
    let recs: Vec<(Recording, Start)> = recs
        .into_iter()
        .map(|r| {
            let s = start_for(&r, args.init).0;
            (r, s)
        })
        .collect();
    // Silence panic messages of rejected parameter sets (counted as +∞).
    let hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(|_| {}));
    let f = |x: &[f64]| match space.params_at(x) {
        Some(p) => objective(&recs, kind, &p, args.skip_s),
        None => f64::INFINITY,
    };
    let x0 = space.x0();
    let initial = f(&x0);
    let best = nelder_mead(
        f,
        &x0,
        std::f64::consts::LN_2,
        args.max_evals.saturating_sub(1).max(1),
        1e-4,
        1e-3,
    );
    std::panic::set_hook(hook);
    let (x, fbest) = if best.f <= initial {
        (best.x, best.f)
    } else {
        (x0, initial)
    };
    let toml = format!(
        "# hoverlab tune --filter {}: mean total RMSE {:.4}° (start {:.4}°) over {} recording(s), {} evaluations\n{}",
        kind.name(),
        fbest,
        initial,
        recs.len(),
        best.evaluations + 1,
        space.toml_at(&x)?
    );
    if args.json {
        let v = space.value_at(&x);
        let out = TuneJson {
            filter: kind.name(),
            recordings: paths.iter().map(|p| p.display().to_string()).collect(),
            parameters_tuned: space.names(),
            initial_mean_total_rmse_deg: initial,
            best_mean_total_rmse_deg: fbest,
            evaluations: best.evaluations + 1,
            params: v.get(kind.name()).cloned().unwrap_or(Value::Null),
            toml,
        };
        outln!("{}", serde_json::to_string_pretty(&out)?);
    } else {
        out!("{toml}");
    }
    Ok(())
}
