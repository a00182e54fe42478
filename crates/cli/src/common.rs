//! Options and helpers every command shares.

use anyhow::{Context, Result};
use hoverlab_flight::estimators::any::FilterParams;
use hoverlab_model::Vehicle;
use hoverlab_replay::evaluate::{Init, Selection, load_filter_params};
use hoverlab_replay::io::{Format, Frame, LoadOptions, Recording, ReferenceKind, mcap::Topics};
use hoverlab_replay::reference_timing::reference_at;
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

/// `--vehicle FILE` on a command that does not use the vehicle (`estimate`, `evaluate`, `tune`:
/// the estimators' parameters come from `--filter-config`): accepted by the parser so that the
/// refusal can say why, instead of clap's "unexpected argument".
#[derive(clap::Args, Clone, Debug, Default)]
pub struct NoVehicleArg {
    /// Not used here: the estimators take no vehicle (their parameters come from --filter-config).
    #[arg(long, value_name = "FILE", hide = true)]
    pub vehicle: Option<PathBuf>,
}

impl NoVehicleArg {
    /// Refuse `--vehicle`, naming what the command takes instead.
    pub fn refuse(&self, command: &str) -> Result<()> {
        match &self.vehicle {
            None => Ok(()),
            Some(p) => anyhow::bail!(
                "`hoverlab {command}` does not use a vehicle file ({} given): the estimators' parameters come from \
                 --filter-config FILE (see docs/architecture.md); --vehicle applies to paper, design, simulate, bench, \
                 identify and vehicle",
                p.display()
            ),
        }
    }
}

/// One recording: the positional `FILE`, or `--input FILE` (the older form, kept as an alias).
#[derive(clap::Args, Clone, Debug, Default)]
pub struct InputArg {
    /// Recording: `_std.csv`-layout CSV, RepoIMU CSV, PX4 ULog (`.ulg`), BROAD's HDF5 (`.hdf5`, `.h5`), a ROS 2
    /// bag (`.mcap`) or an ArduPilot DataFlash log (`.bin`); `-` reads standard input.
    #[arg(value_name = "FILE", conflicts_with = "input")]
    pub file: Option<PathBuf>,
    /// The same as FILE (the older form, kept as an alias).
    #[arg(long = "input", value_name = "FILE")]
    pub input: Option<PathBuf>,
}

impl InputArg {
    /// The recording's path, whichever form named it; none is an error that shows the form.
    pub fn path(&self, command: &str) -> Result<&Path> {
        self.file.as_deref().or(self.input.as_deref()).with_context(|| {
            format!("no recording given: hoverlab {command} FILE [OPTIONS] (or --input FILE; `-` reads stdin)")
        })
    }
}

/// Many recordings or directories: positional paths, and `--input PATH...` (the older form,
/// kept as an alias); both may be given, positional ones first.
#[derive(clap::Args, Clone, Debug, Default)]
pub struct InputsArg {
    /// Recordings (any format `estimate` reads), or directories holding them (`*_std.csv`, `TStick_*.csv`,
    /// `*.ulg`, `*.hdf5`, `*.h5`, `*.mcap`, `*.bin`).
    #[arg(value_name = "FILES_OR_DIRS")]
    pub files: Vec<PathBuf>,
    /// The same as FILES_OR_DIRS (the older form, kept as an alias).
    #[arg(long = "input", value_name = "FILES_OR_DIRS", num_args = 1..)]
    pub input: Vec<PathBuf>,
}

impl InputsArg {
    /// Every path named, positional ones first; none is an error that shows the form.
    pub fn paths(&self, usage: &str) -> Result<Vec<PathBuf>> {
        let paths: Vec<PathBuf> = self.files.iter().chain(&self.input).cloned().collect();
        anyhow::ensure!(
            !paths.is_empty(),
            "no recordings given: hoverlab {usage} (or --input FILES_OR_DIRS...)"
        );
        Ok(paths)
    }
}

/// An option that the input makes pointless is said on stderr, never silently ignored.
pub fn warn(text: &str) {
    eprintln!("warning: {text}");
}

/// `--skip-s S` is not used for a recording whose `movement` column chooses the scored samples,
/// and `--frame` applies to CSV and HDF5 only: both said, once per recording.
pub fn warn_unused_read_options(rec: &hoverlab_replay::io::Recording, skip_s: f64, read: &ReadArgs) {
    use hoverlab_replay::io::Format;
    if skip_s > 0.0 && rec.movement.is_some() {
        warn(&format!(
            "--skip-s {skip_s} is not used for {}: its movement column chooses the scored samples",
            rec.source.display()
        ));
    }
    if let Some(frame) = read.frame
        && !matches!(rec.format, Format::Csv | Format::Hdf5)
    {
        warn(&format!(
            "--frame {} is not used for {}: only CSV and HDF5 recordings take a frame (this format's frames are \
                 fixed by the format, see docs/conventions.md)",
            clap::ValueEnum::to_possible_value(&frame).map_or_else(String::new, |v| v.get_name().to_string()),
            rec.source.display()
        ));
    }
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

/// Write a file atomically: to a temporary file beside it, then renamed, so a failure never
/// leaves a half-written file (the temporary one is removed on any error). A path that names a
/// folder (an existing one, or ending in `/`) is refused.
pub fn write_atomic(path: &Path, contents: &[u8]) -> Result<()> {
    use std::io::Write as _;
    let shown = path.display();
    if path.is_dir() || path.as_os_str().to_string_lossy().ends_with(std::path::MAIN_SEPARATOR) {
        anyhow::bail!("{shown} is a folder: name a file");
    }
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create directory {}", dir.display()))?;
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("out");
    let mut tmp = tempfile::Builder::new()
        .prefix(&format!(".{name}."))
        .suffix(".tmp")
        .tempfile_in(dir)
        .with_context(|| format!("cannot write {shown}"))?;
    #[cfg(unix)]
    {
        // a plain file's usual mode (tempfile creates 0600)
        use std::os::unix::fs::PermissionsExt as _;
        let _ = tmp.as_file().set_permissions(std::fs::Permissions::from_mode(0o644));
    }
    tmp.write_all(contents)
        .and_then(|()| tmp.flush())
        .with_context(|| format!("cannot write {shown}"))?;
    tmp.persist(path).with_context(|| format!("cannot write {shown}"))?;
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
        if let Some(path) = self.filters.iter().find(|n| Path::new(n.as_str()).exists()) {
            anyhow::bail!(
                "`{path}` follows --filter, which takes every word after it as a filter name: put the recordings \
                 first (hoverlab estimate FILE --filter NAME...) or end the names with -- (--filter NAME -- FILE)"
            );
        }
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

/// The largest `--reference-shift-ms` (ms): a second is far beyond any clock offset a dataset leaves.
pub const MAX_REFERENCE_SHIFT_MS: f64 = 1000.0;

/// The largest `--reference-std-deg` (deg): a reference worse than that is no reference for an
/// attitude filter's consistency.
pub const MAX_REFERENCE_STD_DEG: f64 = 10.0;

/// How to read the inputs: `--format`, `--frame`, the MCAP topics and `--reference-shift-ms`, shared
/// by estimate, evaluate and tune.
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
    /// Score against the reference read this many ms later than each sample (interpolated), to
    /// take out a time offset between the reference's clock and the IMU's; the scores are then no
    /// longer the dataset's own (a note says so). Default 0: the reference as recorded.
    #[arg(long, value_name = "MS", default_value_t = 0.0, allow_negative_numbers = true)]
    pub reference_shift_ms: f64,
    /// The reference's own error (std of an isotropic rotation error, deg), which the attitude
    /// NEES and σ coverage then allow for (`P` plus the reference's covariance); the RMSE does not
    /// change. Default 0: the reference taken as exact.
    #[arg(long, value_name = "DEG", default_value_t = 0.0, allow_negative_numbers = true)]
    pub reference_std_deg: f64,
}

impl ReadArgs {
    /// Read one recording with these options, shift its reference by `--reference-shift-ms` and
    /// give it `--reference-std-deg` (each with a note).
    pub fn load(&self, path: &Path) -> Result<Recording> {
        let mut rec = hoverlab_replay::io::load(path, self.options())?;
        self.apply_to_reference(&mut rec)?;
        Ok(rec)
    }

    /// Apply `--reference-shift-ms` and `--reference-std-deg` to a recording read with
    /// [`ReadArgs::options`]; a value out of range is an error that names the option, and leaves
    /// the recording as it was.
    pub fn apply_to_reference(&self, rec: &mut Recording) -> Result<()> {
        let ms = self.reference_shift_ms;
        anyhow::ensure!(
            ms.is_finite() && ms.abs() <= MAX_REFERENCE_SHIFT_MS,
            "--reference-shift-ms must be a number of ms within ±{MAX_REFERENCE_SHIFT_MS}, got {ms}"
        );
        let std_deg = self.reference_std_deg;
        anyhow::ensure!(
            std_deg.is_finite() && (0.0..=MAX_REFERENCE_STD_DEG).contains(&std_deg),
            "--reference-std-deg must be a number of degrees from 0 to {MAX_REFERENCE_STD_DEG}, got {std_deg}"
        );
        if std_deg != 0.0 && rec.reference_kind != ReferenceKind::None {
            rec.reference_std = std_deg.to_radians();
            rec.notes.push(format!(
                "the NEES and σ coverage allow for a reference error of {std_deg}° (std of an isotropic rotation; --reference-std-deg): the filter's covariance plus the reference's"
            ));
        }
        if ms != 0.0 && rec.reference_kind != ReferenceKind::None {
            let before = rec.len() - rec.reference_nan();
            rec.reference = reference_at(rec, ms * 1e-3);
            let lost = before.saturating_sub(rec.len() - rec.reference_nan());
            let when = if ms < 0.0 { "earlier" } else { "later" };
            rec.notes.push(format!(
                "reference read {} ms {when} than each sample's time (--reference-shift-ms {ms}; interpolated, {lost} samples lost it at the ends or next to gaps): these are not the dataset's own scores",
                ms.abs()
            ));
        }
        Ok(())
    }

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
