//! Readers of recorded IMU data with an attitude reference, all into one
//! [`Recording`] in the project's convention (body FRD, world NED, quaternions
//! body-to-world, accelerometer as specific force reading `(0, 0, −g)` level at rest).
//!
//! | format | recognised by | reader |
//! | --- | --- | --- |
//! | hoverlab / `_std.csv` layout | extension `.csv` and a header with `t_s` | [`csv_std`] |
//! | RepoIMU original (`;`, two header lines) | first line starts with `Time (s);` | [`repoimu`] |
//! | PX4 ULog | extension `.ulg` or the `ULog` magic bytes | [`ulog`] |
//! | BROAD's original HDF5 | extension `.hdf5`/`.h5` or the HDF5 magic bytes | [`hdf5`] |
//!
//! The frame of a `_std.csv` file (`--frame`) defaults to NED, except for BROAD
//! files, which are ENU: a file named like a BROAD trial (`NN_undisturbed_…_std.csv`,
//! `NN_disturbed_…_std.csv`) or lying beside BROAD's `trials.json` ([`detect_frame`]).
//! An HDF5 file is BROAD's, so ENU unless `--frame` says otherwise.

pub mod csv_std;
pub mod frames;
pub mod hdf5;
pub mod repoimu;
pub mod ulog;

pub use crate::recording::{Format, Frame, Recording, ReferenceKind};
use anyhow::{Context, Result, bail};
use nalgebra::UnitQuaternion;
use std::path::{Path, PathBuf};

/// How to read one input: `--format` and `--frame` if given, else detected.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LoadOptions {
    /// `--format`; detected when `None`
    pub format: Option<Format>,
    /// `--frame` (CSV and HDF5); detected when `None` (HDF5: ENU)
    pub frame: Option<Frame>,
}

/// The format of `path`: from its extension and first bytes.
pub fn detect_format(path: &Path) -> Result<Format> {
    let mut head = [0u8; 64];
    let n = {
        use std::io::Read;
        let mut f = std::fs::File::open(path).with_context(|| format!("cannot open {}", path.display()))?;
        f.read(&mut head)
            .with_context(|| format!("cannot read {}", path.display()))?
    };
    let head = &head[..n];
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    if head.starts_with(b"ULog\x01\x12\x35") || ext == "ulg" {
        return Ok(Format::Ulog);
    }
    if head.starts_with(b"\x89HDF\r\n\x1a\n") || ext == "hdf5" || ext == "h5" {
        return Ok(Format::Hdf5);
    }
    if head.starts_with(b"Time (s);") {
        return Ok(Format::Repoimu);
    }
    if ext == "csv" || head.starts_with(b"t_s") {
        return Ok(Format::Csv);
    }
    bail!(
        "cannot tell the format of {} (not .csv/.ulg/.hdf5/.h5, no known header); give --format",
        path.display()
    )
}

/// The frame of a `_std.csv` file: ENU for BROAD (named like a BROAD trial, or beside BROAD's
/// `trials.json`), NED otherwise.
pub fn detect_frame(path: &Path) -> Frame {
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("");
    let broad_name = name.len() > 3
        && name.as_bytes()[..2].iter().all(u8::is_ascii_digit)
        && (name[2..].starts_with("_undisturbed_") || name[2..].starts_with("_disturbed_"));
    let beside_trials = path
        .parent()
        .map(|d| if d.as_os_str().is_empty() { Path::new(".") } else { d })
        .is_some_and(|d| d.join("trials.json").is_file());
    if broad_name || beside_trials {
        Frame::Enu
    } else {
        Frame::Ned
    }
}

/// Read one recording.
pub fn load(path: &Path, opts: LoadOptions) -> Result<Recording> {
    let format = match opts.format {
        Some(f) => f,
        None => detect_format(path)?,
    };
    let rec = match format {
        Format::Csv => {
            let frame = opts.frame.unwrap_or_else(|| detect_frame(path));
            csv_std::read(path, frame)
        }
        Format::Repoimu => repoimu::read(path),
        Format::Ulog => ulog::read(path),
        Format::Hdf5 => hdf5::read(path, opts.frame.unwrap_or(Frame::Enu)),
    }
    .with_context(|| format!("in {}", path.display()))?;
    if rec.samples.len() < 2 {
        bail!("{}: fewer than two samples", path.display());
    }
    Ok(rec)
}

/// The recordings named on the command line: files as given, directories expanded to the files
/// in them that a reader recognises (`*_std.csv`, `TStick_*.csv`, `*.ulg`, sorted by name). In a
/// directory, `X_std.csv` is left out when `X.ulg` is beside it (it is the same data). HDF5 files
/// are read only when named: a BROAD folder holds each trial as `X.hdf5` and `X_std.csv`, which
/// must not count twice.
pub fn expand_inputs(inputs: &[PathBuf]) -> Result<Vec<PathBuf>> {
    let mut out = Vec::new();
    for input in inputs {
        if input.is_dir() {
            let mut found: Vec<PathBuf> = std::fs::read_dir(input)
                .with_context(|| format!("cannot list {}", input.display()))?
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.is_file())
                .filter(|p| {
                    let n = p.file_name().and_then(|n| n.to_str()).unwrap_or("");
                    n.ends_with("_std.csv") || (n.starts_with("TStick_") && n.ends_with(".csv")) || n.ends_with(".ulg")
                })
                .collect();
            found.sort();
            let ulogs: Vec<PathBuf> = found
                .iter()
                .filter(|p| p.extension().is_some_and(|e| e == "ulg"))
                .cloned()
                .collect();
            found.retain(|p| {
                let n = p.file_name().and_then(|n| n.to_str()).unwrap_or("");
                match n.strip_suffix("_std.csv") {
                    Some(stem) => !ulogs.iter().any(|u| u.file_stem().is_some_and(|s| s == stem)),
                    None => true,
                }
            });
            if found.is_empty() {
                bail!(
                    "no recognisable recordings (*_std.csv, TStick_*.csv, *.ulg) in {} (HDF5 files are read only when named)",
                    input.display()
                );
            }
            out.extend(found);
        } else if input.is_file() {
            out.push(input.clone());
        } else {
            bail!("no such file or directory: {}", input.display());
        }
    }
    Ok(out)
}

/// `dt` of every sample from the timestamps: the step from the previous sample; the first sample
/// takes the second's step.
pub fn steps_from_times(t_s: &[f64]) -> Vec<f64> {
    let mut dt: Vec<f64> = t_s.windows(2).map(|w| w[1] - w[0]).collect();
    let first = dt.first().copied().unwrap_or(0.0);
    dt.insert(0, first);
    dt
}

/// A reference quaternion from four numbers (w, x, y, z): `None` when any is NaN/inf or the norm
/// is far from 1 (RepoIMU's all-zero rows), else normalized.
pub fn reference_quaternion(w: f64, x: f64, y: f64, z: f64) -> Option<UnitQuaternion<f64>> {
    let q = nalgebra::Quaternion::new(w, x, y, z);
    if !q.coords.iter().all(|v| v.is_finite()) {
        return None;
    }
    let n = q.norm();
    if !(0.5..=1.5).contains(&n) {
        return None;
    }
    Some(UnitQuaternion::from_quaternion(q))
}

#[cfg(test)]
mod tests {
    use super::*;
    use hoverlab_flight::{ImuSample, MagReading};
    use nalgebra::Vector3;

    fn data(rel: &str) -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data").join(rel)
    }

    /// Mean of `R·v` over the first `n` samples with a reference.
    fn mean_world(rec: &Recording, n: usize, f: impl Fn(&ImuSample<f64>) -> Vector3<f64>) -> Vector3<f64> {
        let v: Vec<Vector3<f64>> = rec
            .samples
            .iter()
            .zip(&rec.reference)
            .filter_map(|(s, q)| q.map(|q| q * f(s)))
            .take(n)
            .collect();
        v.iter().sum::<Vector3<f64>>() / v.len() as f64
    }

    #[test]
    fn broad_excerpt_is_detected_as_enu_and_gravity_reads_down_after_conversion() {
        let path = data("broad/07_undisturbed_fast_rotation_B_excerpt_std.csv");
        assert_eq!(detect_format(&path).unwrap(), Format::Csv);
        assert_eq!(detect_frame(&path), Frame::Enu);
        let rec = load(&path, LoadOptions::default()).unwrap();
        assert!(rec.has_mag && rec.movement.is_some());
        // At rest (the first 2 s): R_NB·acc_B ≈ (0, 0, −9.82), the field points north and down.
        let f = mean_world(&rec, 500, |s| s.acc_body);
        assert!((f - Vector3::new(0.0, 0.0, -9.82)).norm() < 0.1, "R·acc = {f}");
        let m = mean_world(&rec, 500, |s| match s.mag {
            MagReading::Mag3(m) => m,
            _ => Vector3::zeros(),
        });
        assert!(m.y.abs() < 0.05 * m.norm() && m.x > 10.0 && m.z > 35.0, "R·mag = {m}");
        // Read as NED instead, gravity would point up: the conversion matters.
        let wrong = load(
            &path,
            LoadOptions {
                format: None,
                frame: Some(Frame::Ned),
            },
        )
        .unwrap();
        assert!(mean_world(&wrong, 500, |s| s.acc_body).z > 9.0);
    }

    #[test]
    fn px4_excerpt_needs_no_conversion() {
        let path = data("px4/sample_excerpt.ulg");
        let rec = load(&path, LoadOptions::default()).unwrap();
        assert_eq!(rec.format, Format::Ulog);
        assert!(rec.len() > 2000 && rec.has_mag);
        let f = mean_world(&rec, 300, |s| s.acc_body);
        assert!((f - Vector3::new(0.0, 0.0, -9.70)).norm() < 0.15, "R·acc = {f}");
        assert!(matches!(rec.reference_kind, ReferenceKind::OnboardEstimate(_)));
        let dt = rec.samples[100].dt;
        assert!((0.002..0.006).contains(&dt), "dt = {dt}");
    }

    #[test]
    fn expanding_a_directory_finds_recordings_and_prefers_ulog_over_its_std_csv() {
        let dir = tempfile::tempdir().unwrap();
        for n in ["a.ulg", "a_std.csv", "b_std.csv", "TStick_X.csv", "notes.txt", "x.hdf5"] {
            std::fs::write(dir.path().join(n), "").unwrap();
        }
        let found = expand_inputs(&[dir.path().to_path_buf()]).unwrap();
        let names: Vec<&str> = found.iter().map(|p| p.file_name().unwrap().to_str().unwrap()).collect();
        assert_eq!(names, ["TStick_X.csv", "a.ulg", "b_std.csv"]);
    }
}
