//! Options and helpers every command shares.

use anyhow::{Context, Result};
use hoverlab_flight::estimators::any::FilterParams;
use hoverlab_model::Vehicle;
use hoverlab_replay::evaluate::{Init, Selection, load_filter_params};
use std::path::{Path, PathBuf};

/// `--vehicle FILE`: every command that uses the vehicle takes it.
#[derive(clap::Args, Clone, Debug, Default)]
pub struct VehicleArg {
    /// Vehicle file (TOML, as `hoverlab vehicle` prints); default: the paper's prototype.
    #[arg(long, value_name = "FILE")]
    pub vehicle: Option<PathBuf>,
}

impl VehicleArg {
    /// The vehicle of `--vehicle`, or the built-in prototype.
    pub fn load(&self) -> Result<Vehicle> {
        match &self.vehicle {
            None => Ok(Vehicle::default()),
            Some(path) => load_vehicle(path),
        }
    }
}

/// Read and validate a vehicle file; the error names the file.
pub fn load_vehicle(path: &Path) -> Result<Vehicle> {
    let text = std::fs::read_to_string(path).with_context(|| format!("cannot read vehicle file {}", path.display()))?;
    Vehicle::from_toml(&text).with_context(|| format!("in vehicle file {}", path.display()))
}

/// Write to stdout; a closed pipe (`hoverlab design | head`) is not an error (the reader has
/// what it wanted), any other failure (`> /dev/full`) is, with its cause.
pub fn write_stdout(text: &str) -> Result<()> {
    use std::io::Write as _;
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => Err(e).context("cannot write to stdout"),
        _ => Ok(()),
    }
}

/// Write a file atomically: to a temporary name beside it, then renamed, so a
/// failure never leaves a half-written file.
pub fn write_atomic(path: &Path, contents: &[u8]) -> Result<()> {
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create directory {}", dir.display()))?;
    let tmp = dir.join(format!(
        ".{}.tmp",
        path.file_name().and_then(|n| n.to_str()).unwrap_or("out")
    ));
    std::fs::write(&tmp, contents).with_context(|| format!("cannot write {}", tmp.display()))?;
    std::fs::rename(&tmp, path).with_context(|| format!("cannot move {} to {}", tmp.display(), path.display()))?;
    Ok(())
}

/// `--filter NAME ...|all` and `--filter-config FILE`, shared by estimate, evaluate and tune.
#[derive(clap::Args, Clone, Debug, Default)]
pub struct FilterArgs {
    /// Estimators to run, by name, or `all` (default). `linear-kf` needs pwm columns; `all` skips it without them.
    #[arg(long = "filter", value_name = "NAME", num_args = 1..)]
    pub filters: Vec<String>,
    /// TOML file with estimator parameters, one section per filter (`[mekf]`, `[ekf]`, …), as `hoverlab tune` prints.
    #[arg(long, value_name = "FILE")]
    pub filter_config: Option<PathBuf>,
    /// How the estimators start.
    #[arg(long, value_enum, default_value_t = Init::Calibration)]
    pub init: Init,
}

impl FilterArgs {
    /// Parse the names of `--filter`.
    pub fn selection(&self) -> Result<Selection> {
        Selection::from_names(&self.filters)
    }

    /// The parameters of `--filter-config`, or the defaults.
    pub fn params(&self) -> Result<FilterParams<f64>> {
        match &self.filter_config {
            None => Ok(FilterParams::default()),
            Some(path) => load_filter_params(path),
        }
    }
}
