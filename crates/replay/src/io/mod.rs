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
//! | ROS 2 bag in MCAP | extension `.mcap` or the MCAP magic bytes `\x89MCAP0\r\n` | [`mcap`] |
//! | ArduPilot DataFlash | extension `.bin` or a first FMT record (`A3 95 80`) | [`dataflash`] |
//!
//! The frame of a `_std.csv` file (`--frame`) defaults to NED, except for BROAD
//! files, which are ENU: a file named like a BROAD trial (`NN_undisturbed_…_std.csv`,
//! `NN_disturbed_…_std.csv`) or lying beside BROAD's `trials.json` ([`detect_frame`]).
//! An HDF5 file is BROAD's, so ENU unless `--frame` says otherwise.

pub mod checks;
pub mod csv_std;
pub mod dataflash;
pub mod frames;
pub mod hdf5;
pub mod mcap;
pub mod repoimu;
pub mod ulog;

pub use crate::recording::{Format, Frame, Recording, ReferenceKind};
use anyhow::{Context, Result, bail};
use nalgebra::{UnitQuaternion, Vector3};
use std::path::{Path, PathBuf};

/// How to read one input: `--format` and `--frame` if given, else detected.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct LoadOptions {
    /// `--format`; detected when `None`
    pub format: Option<Format>,
    /// `--frame` (CSV and HDF5); detected when `None` (HDF5: ENU)
    pub frame: Option<Frame>,
    /// `--topic-imu`, `--topic-mag`, `--topic-ref` (MCAP); found by message type when `None`
    pub topics: mcap::Topics,
}

/// The format of a file from its extension (`""` when none) and first bytes.
fn format_of(head: &[u8], ext: &str) -> Option<Format> {
    if head.starts_with(b"ULog\x01\x12\x35") || ext == "ulg" {
        return Some(Format::Ulog);
    }
    if head.starts_with(b"\x89HDF\r\n\x1a\n") || ext == "hdf5" || ext == "h5" {
        return Some(Format::Hdf5);
    }
    if head.starts_with(b"\x89MCAP0\r\n") || ext == "mcap" {
        return Some(Format::Mcap);
    }
    if head.starts_with(&[0xA3, 0x95, 0x80]) || ext == "bin" {
        return Some(Format::Dataflash);
    }
    let text = head.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(head);
    if text.starts_with(b"Time (s);") {
        return Some(Format::Repoimu);
    }
    if ext == "csv" || text.starts_with(b"t_s") || text.starts_with(b"\"t_s\"") {
        return Some(Format::Csv);
    }
    None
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
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    format_of(&head[..n], &ext).with_context(|| {
        format!(
            "cannot tell the format of {} (not .csv/.ulg/.hdf5/.h5/.mcap/.bin, no known header); give --format",
            path.display()
        )
    })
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

/// Read one recording. The path `-` reads standard input (the format from `opts` or the first
/// bytes; a CSV's frame from `opts`, else NED).
pub fn load(path: &Path, opts: LoadOptions) -> Result<Recording> {
    if path == Path::new("-") {
        let mut bytes = Vec::new();
        std::io::Read::read_to_end(&mut std::io::stdin().lock(), &mut bytes).context("cannot read standard input")?;
        return load_bytes(bytes, path, opts).context("in standard input");
    }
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
        Format::Mcap => mcap::read(path, &opts.topics),
        Format::Dataflash => dataflash::read(path),
    }
    .with_context(|| format!("in {}", path.display()))?;
    if rec.samples.len() < 2 {
        bail!("{}: fewer than two samples", path.display());
    }
    let mut rec = rec;
    rec.screen_implausible()
        .with_context(|| format!("in {}", path.display()))?;
    let guessed = opts.frame.is_none() && matches!(format, Format::Csv | Format::Hdf5);
    checks::check(&mut rec, guessed).with_context(|| format!("in {}", path.display()))?;
    Ok(rec)
}

/// Read one recording held in memory (`name` names it in the result and the errors): the
/// format from `opts` or the first bytes, a CSV's frame from `opts` or `name` ([`detect_frame`]).
pub fn load_bytes(bytes: Vec<u8>, name: &Path, opts: LoadOptions) -> Result<Recording> {
    let ext = name
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    let format = match opts.format {
        Some(f) => f,
        None => format_of(&bytes[..bytes.len().min(64)], &ext)
            .context("cannot tell the format (no known header or magic bytes); give --format")?,
    };
    let rec = match format {
        Format::Csv => csv_std::parse_bytes(&bytes, opts.frame.unwrap_or_else(|| detect_frame(name)), name)?,
        Format::Repoimu => repoimu::parse(&String::from_utf8_lossy(&bytes), name)?,
        Format::Hdf5 => hdf5::read_bytes(bytes, name, opts.frame.unwrap_or(Frame::Enu))?,
        Format::Mcap => mcap::read_bytes(&bytes, name, &opts.topics)?,
        Format::Dataflash => dataflash::read_bytes(&bytes, name)?,
        Format::Ulog => {
            // px4-ulog reads files: go through a temporary one, removed afterwards.
            static COUNTER: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
            let k = COUNTER.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            let tmp = std::env::temp_dir().join(format!("hoverlab-replay-{}-{k}.ulg", std::process::id()));
            std::fs::write(&tmp, &bytes).with_context(|| format!("cannot write {}", tmp.display()))?;
            let r = ulog::read(&tmp);
            let _ = std::fs::remove_file(&tmp);
            let mut rec = r?;
            rec.source = name.to_path_buf();
            rec
        }
    };
    if rec.samples.len() < 2 {
        bail!("{}: fewer than two samples", name.display());
    }
    let mut rec = rec;
    rec.screen_implausible()
        .with_context(|| format!("in {}", name.display()))?;
    let guessed = opts.frame.is_none() && matches!(format, Format::Csv | Format::Hdf5);
    checks::check(&mut rec, guessed).with_context(|| format!("in {}", name.display()))?;
    Ok(rec)
}

/// A file [`expand_inputs`] does not read, and why.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize)]
pub struct SkippedFile {
    /// the file
    pub file: String,
    /// why it is not read
    pub reason: String,
}

/// The recordings to read, and the files left out.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Inputs {
    /// the files to read, in order: each trial once
    pub files: Vec<PathBuf>,
    /// the files not read, with the reason
    pub skipped: Vec<SkippedFile>,
}

/// What a file in a directory is, by its name.
fn recording_kind(name: &str) -> Option<&'static str> {
    let lower = name.to_ascii_lowercase();
    if name.ends_with("_std.csv") || (name.starts_with("TStick_") && name.ends_with(".csv")) {
        Some("csv")
    } else if lower.ends_with(".ulg") {
        Some("ulg")
    } else if lower.ends_with(".hdf5") || lower.ends_with(".h5") {
        Some("hdf5")
    } else if lower.ends_with(".mcap") {
        Some("mcap")
    } else if lower.ends_with(".bin") {
        Some("bin")
    } else {
        None
    }
}

/// The trial a file holds, by name: `X` for `X_std.csv`, `X.ulg`, `X.hdf5`, `X.h5` (same directory).
fn trial_of(path: &Path) -> Option<PathBuf> {
    let name = path.file_name()?.to_str()?;
    let stem = name
        .strip_suffix("_std.csv")
        .or_else(|| name.strip_suffix(".ulg"))
        .or_else(|| name.strip_suffix(".hdf5"))
        .or_else(|| name.strip_suffix(".h5"))?;
    Some(path.with_file_name(stem))
}

/// The recordings named on the command line, each trial once.
///
/// - A file is read as given; a directory contributes the files in it a reader recognises by
///   name (`*_std.csv`, `TStick_*.csv`, `*.ulg`, `*.hdf5`, `*.h5`, `*.mcap`, `*.bin`, sorted by name); the other
///   files in it are listed as skipped.
/// - The same file named twice (or reached through a directory and by name) is read once.
/// - A trial a directory holds in two forms is read once: `X_std.csv` rather than `X.hdf5`
///   (BROAD ships both; the HDF5 is read when it has no CSV twin), and `X.ulg` rather than
///   `X_std.csv` (the CSV is pyulog's conversion of the log). The form left out is listed as
///   skipped. Files named one by one are all read (a comparison of the two forms names both).
pub fn expand_inputs(inputs: &[PathBuf]) -> Result<Inputs> {
    let mut out = Inputs::default();
    let mut candidates = Vec::new();
    for input in inputs {
        if input.is_dir() {
            let mut found: Vec<PathBuf> = std::fs::read_dir(input)
                .with_context(|| format!("cannot list {}", input.display()))?
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.is_file())
                .collect();
            found.sort();
            let before = candidates.len();
            for p in found {
                let n = p.file_name().and_then(|n| n.to_str()).unwrap_or("");
                if recording_kind(n).is_some() {
                    candidates.push((p, true));
                } else {
                    out.skipped.push(SkippedFile {
                        file: p.display().to_string(),
                        reason:
                            "not a recording (a directory contributes *_std.csv, TStick_*.csv, *.ulg, *.hdf5, *.h5, *.mcap, *.bin)"
                                .into(),
                    });
                }
            }
            if candidates.len() == before {
                bail!(
                    "no recognisable recordings (*_std.csv, TStick_*.csv, *.ulg, *.hdf5, *.h5, *.mcap, *.bin) in {}",
                    input.display()
                );
            }
        } else if input.is_file() || input == Path::new("-") {
            candidates.push((input.clone(), false));
        } else {
            bail!("no such file or directory: {}", input.display());
        }
    }
    // The same file twice: by its canonical path.
    let canon = |p: &Path| std::fs::canonicalize(p).unwrap_or_else(|_| p.to_path_buf());
    let mut seen = std::collections::HashSet::new();
    let mut unique = Vec::new();
    let mut first_of = std::collections::HashMap::new();
    for (p, from_dir) in candidates {
        let c = canon(&p);
        if seen.insert(c.clone()) {
            first_of.insert(c, unique.len());
            unique.push((p, from_dir));
        } else {
            // Named by hand as well as found in a directory: it counts as named.
            if !from_dir && let Some(&i) = first_of.get(&c) {
                unique[i].1 = false;
            }
            out.skipped.push(SkippedFile {
                file: p.display().to_string(),
                reason: "named more than once: read once".into(),
            });
        }
    }
    // One trial in two forms.
    let kinds: Vec<(PathBuf, Option<PathBuf>, &str)> = unique
        .iter()
        .map(|(p, _)| {
            let c = canon(p);
            let name = c.file_name().and_then(|n| n.to_str()).unwrap_or("").to_string();
            let kind = if name.ends_with("_std.csv") {
                "std-csv"
            } else {
                match recording_kind(&name) {
                    Some("ulg") => "ulg",
                    Some("hdf5") => "hdf5",
                    _ => "other",
                }
            };
            (c.clone(), trial_of(&c), kind)
        })
        .collect();
    let twin = |trial: &Option<PathBuf>, kind: &str| -> Option<usize> {
        let t = trial.as_ref()?;
        kinds.iter().position(|(_, tr, k)| *k == kind && tr.as_ref() == Some(t))
    };
    for (i, (p, from_dir)) in unique.iter().enumerate() {
        let (_, trial, kind) = &kinds[i];
        let preferred = match *kind {
            _ if !from_dir => None,
            "hdf5" => twin(trial, "std-csv"),
            "std-csv" => twin(trial, "ulg"),
            _ => None,
        };
        match preferred {
            Some(j) => out.skipped.push(SkippedFile {
                file: p.display().to_string(),
                reason: format!("the same trial as {}, which is read instead", unique[j].0.display()),
            }),
            None => out.files.push(p.clone()),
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

/// The latest of `values` (at increasing times `at`) at or before each of the times `t`; `None`
/// before the first one. Readers hold a slower sensor (the magnetometer) this way.
pub fn hold_latest(at: &[f64], values: &[Vector3<f64>], t: &[f64]) -> Vec<Option<Vector3<f64>>> {
    let mut k = 0usize;
    t.iter()
        .map(|&t| {
            while k < at.len() && at[k] <= t {
                k += 1;
            }
            (k > 0).then(|| values[k - 1])
        })
        .collect()
}

/// True when there are samples and every one carries a 3-axis magnetometer reading.
pub fn every_sample_has_mag(samples: &[hoverlab_flight::ImuSample<f64>]) -> bool {
    !samples.is_empty()
        && samples
            .iter()
            .all(|s| matches!(s.mag, hoverlab_flight::MagReading::Mag3(_)))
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
                frame: Some(Frame::Ned),
                ..Default::default()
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
    fn expanding_a_directory_reads_each_trial_once_and_lists_what_it_skips() {
        let dir = tempfile::tempdir().unwrap();
        let names = [
            "a.ulg",
            "a_std.csv",
            "b_std.csv",
            "TStick_X.csv",
            "notes.txt",
            "x.hdf5",
            "b.hdf5",
            "c.h5",
            "c_std.csv",
        ];
        for n in names {
            std::fs::write(dir.path().join(n), "").unwrap();
        }
        let d = dir.path().to_path_buf();
        // The directory, then one of its files again by name.
        let inputs = expand_inputs(&[d.clone(), d.join("x.hdf5")]).unwrap();
        // Named one by one, both forms of a trial are read.
        let named = expand_inputs(&[d.join("b.hdf5"), d.join("b_std.csv")]).unwrap();
        assert_eq!((named.files.len(), named.skipped.len()), (2, 0));
        let file_names = |v: Vec<String>| -> Vec<String> {
            v.iter()
                .map(|p| Path::new(p).file_name().unwrap().to_str().unwrap().to_string())
                .collect()
        };
        let read = file_names(inputs.files.iter().map(|p| p.display().to_string()).collect());
        assert_eq!(read, ["TStick_X.csv", "a.ulg", "b_std.csv", "c_std.csv", "x.hdf5"]);
        let skipped: Vec<(String, String)> = inputs
            .skipped
            .iter()
            .map(|s| (file_names(vec![s.file.clone()])[0].clone(), s.reason.clone()))
            .collect();
        let reason = |n: &str| {
            skipped
                .iter()
                .find(|(f, _)| f == n)
                .map(|(_, r)| r.clone())
                .unwrap_or_default()
        };
        assert_eq!(skipped.len(), 5, "{skipped:?}");
        assert!(reason("notes.txt").contains("not a recording"));
        assert!(reason("x.hdf5").contains("more than once"));
        assert!(reason("b.hdf5").contains("b_std.csv"));
        assert!(reason("c.h5").contains("c_std.csv"));
        assert!(reason("a_std.csv").contains("a.ulg"));
    }
}
