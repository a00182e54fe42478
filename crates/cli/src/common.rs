//! Options and helpers every command shares.

use anyhow::{Context, Result};
use hoverlab_flight::estimators::any::FilterParams;
use hoverlab_model::Vehicle;
use hoverlab_replay::evaluate::{Init, Selection, load_filter_params};
use hoverlab_replay::io::{Format, Frame, LoadOptions, mcap::Topics};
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

/// A name read from a file (a scenario's `name`) made safe as one file name inside `--out`:
/// every character but ASCII letters, digits, `-`, `_` and `.` becomes `_`, and leading dots
/// become `_`, so no separator, `..`, absolute path or hidden name survives; an empty name
/// becomes `unnamed`.
pub fn safe_file_stem(name: &str) -> String {
    let mut s: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.') {
                c
            } else {
                '_'
            }
        })
        .collect();
    let dots = s.len() - s.trim_start_matches('.').len();
    s.replace_range(..dots, &"_".repeat(dots));
    if s.is_empty() { "unnamed".into() } else { s }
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

/// How to read the inputs: `--format`, `--frame` and the MCAP topics, shared by estimate, evaluate
/// and tune.
#[derive(clap::Args, Clone, Debug, Default)]
pub struct ReadArgs {
    /// Format of the input (default: from the extension and the first bytes).
    #[arg(long, value_enum)]
    pub format: Option<Format>,
    /// Frames of a CSV or HDF5 input (default: ENU for BROAD files and HDF5, else NED).
    #[arg(long, value_enum)]
    pub frame: Option<Frame>,
    /// MCAP: the sensor_msgs/msg/Imu topic (default: the bag's only one).
    #[arg(long, value_name = "TOPIC")]
    pub topic_imu: Option<String>,
    /// MCAP: the sensor_msgs/msg/MagneticField topic (default: the bag's only one, if any).
    #[arg(long, value_name = "TOPIC")]
    pub topic_mag: Option<String>,
    /// MCAP: the reference topic, geometry_msgs/msg/PoseStamped or nav_msgs/msg/Odometry (default: the bag's only one, if any).
    #[arg(long, value_name = "TOPIC")]
    pub topic_ref: Option<String>,
}

impl ReadArgs {
    /// The options of [`hoverlab_replay::io::load`].
    pub fn options(&self) -> LoadOptions {
        LoadOptions {
            format: self.format,
            frame: self.frame,
            topics: Topics {
                imu: self.topic_imu.clone(),
                mag: self.topic_mag.clone(),
                reference: self.topic_ref.clone(),
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::safe_file_stem;

    #[test]
    fn names_from_files_cannot_leave_the_output_folder() {
        for (name, safe) in [
            ("hover-1m", "hover-1m"),
            ("../../evil", "___.._evil"),
            ("..", "__"),
            ("/etc/passwd", "_etc_passwd"),
            ("a/b\\c:d", "a_b_c_d"),
            (".hidden", "_hidden"),
            ("", "unnamed"),
            ("vol é", "vol__"),
        ] {
            assert_eq!(safe_file_stem(name), safe, "{name}");
            let p = std::path::Path::new("out").join(format!("{}_trial0.csv", safe_file_stem(name)));
            assert_eq!(p.parent(), Some(std::path::Path::new("out")), "{name}");
            assert_eq!(p.components().count(), 2, "{name}");
        }
    }
}
