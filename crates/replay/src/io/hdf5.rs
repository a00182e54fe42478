//! BROAD's original HDF5 files (`data_hdf5/` of the BROAD repository), read with the pure-Rust
//! [`hdf5_reader`] crate (no libhdf5):
//!
//! | dataset / attribute | shape | content |
//! | --- | --- | --- |
//! | `imu_gyr` | N×3 | gyro, rad/s |
//! | `imu_acc` | N×3 | accelerometer (specific force), m/s² |
//! | `imu_mag` | N×3 | magnetometer, µT |
//! | `opt_quat` | N×4 | reference sensor-to-world, w, x, y, z; NaN where the optical system lost the body |
//! | `movement` | N | bool (h5py's enum) or integers: the samples BROAD scores |
//! | attribute `sampling_rate` | scalar | Hz; the file has no timestamps: `t_i = i / sampling_rate` |
//!
//! Floating-point datasets may be 64- or 32-bit, any byte order, contiguous or chunked and
//! compressed. `opt_pos` and `info` are not read. The file is in the frames of BROAD (z-up sensor,
//! ENU world) unless `--frame` says otherwise, and goes through the same conversion as a BROAD
//! `_std.csv` ([`super::frames::to_project_convention`]).

use super::frames::{RawSample, to_project_convention};
use super::{Format, Frame, Recording, ReferenceKind, reference_quaternion, steps_from_times};
use anyhow::{Context, Result, anyhow, bail};
use hdf5_reader::{Dataset, Datatype, Hdf5File, group::Group};
use nalgebra::Vector3;
use std::path::Path;

/// The datasets read, with the number of columns of each (0: one value per sample, shape N).
const DATASETS: [(&str, usize, &str); 5] = [
    ("imu_gyr", 3, "x, y, z"),
    ("imu_acc", 3, "x, y, z"),
    ("imu_mag", 3, "x, y, z"),
    ("opt_quat", 4, "w, x, y, z"),
    ("movement", 0, "one flag per sample"),
];

/// Read a BROAD HDF5 file written in `frame` (BROAD's own files: [`Frame::Enu`]).
pub fn read(path: &Path, frame: Frame) -> Result<Recording> {
    let bytes = std::fs::read(path).with_context(|| format!("cannot read {}", path.display()))?;
    read_bytes(bytes, path, frame)
}

/// Read a BROAD HDF5 file held in memory (`path` only names it in the result).
pub fn read_bytes(bytes: Vec<u8>, path: &Path, frame: Frame) -> Result<Recording> {
    let len = bytes.len() as u64;
    let file = Hdf5File::from_vec(bytes).map_err(|e| anyhow!("not a readable HDF5 file: {e}"))?;
    // A file cut short may still parse up to its datasets; its superblock knows its length.
    let sb = file.superblock();
    let end = sb.base_address.saturating_add(sb.eof_address);
    if len < end {
        bail!("truncated or corrupt: the file has {len} bytes, its HDF5 superblock says {end}");
    }
    let root = file
        .root_group()
        .map_err(|e| anyhow!("cannot read the root group: {e}"))?;
    let (_, names) = root
        .member_names()
        .map_err(|e| anyhow!("cannot list the datasets: {e}"))?;
    let mut columns: Vec<Vec<f64>> = Vec::new();
    let mut rows: Option<(&str, u64)> = None;
    let mut movement = Vec::new();
    for (name, width, what) in DATASETS {
        if !names.iter().any(|n| n == name) {
            bail!(
                "no dataset {name} (a BROAD HDF5 file has {}; this one has: {})",
                DATASETS.map(|d| d.0).join(", "),
                names.join(", ")
            );
        }
        let ds = root.dataset(name).map_err(|e| dataset_error(name, &e))?;
        let shape = ds.shape();
        let n = match (shape, width) {
            ([n], 0) => *n,
            ([n, w], w_expected) if w_expected > 0 && *w == w_expected as u64 => *n,
            _ => {
                let dims: Vec<String> = shape.iter().map(u64::to_string).collect();
                let expected = if width == 0 {
                    "N".to_string()
                } else {
                    format!("N×{width}")
                };
                bail!(
                    "dataset {name} has shape {}, expected {expected} ({what})",
                    if dims.is_empty() {
                        "scalar".into()
                    } else {
                        dims.join("×")
                    }
                );
            }
        };
        match rows {
            Some((first, m)) if m != n => {
                bail!("dataset {name} has {n} rows, {first} {m}: every dataset needs one row per sample")
            }
            _ => rows = Some((name, n)),
        }
        if width == 0 {
            movement = read_flags(&ds)?;
        } else {
            columns.push(read_floats(&ds)?);
        }
    }
    let rate = sampling_rate(&root)?;

    let [gyr, acc, mag, quat] = &columns[..] else {
        unreachable!("four floating-point datasets")
    };
    let n = movement.len();
    let v3 = |c: &[f64], i: usize| Vector3::new(c[3 * i], c[3 * i + 1], c[3 * i + 2]);
    let raw: Vec<RawSample> = (0..n)
        .map(|i| RawSample {
            gyr: v3(gyr, i),
            acc: v3(acc, i),
            mag: Some(v3(mag, i)),
            pwm: None,
        })
        .collect();
    let mut reference: Vec<_> = quat
        .chunks_exact(4)
        .map(|q| reference_quaternion(q[0], q[1], q[2], q[3]))
        .collect();
    let t_s: Vec<f64> = (0..n).map(|i| i as f64 / rate).collect();
    let dt = steps_from_times(&t_s);
    let (samples, note) = to_project_convention(frame, &raw, &dt, &mut reference);
    Ok(Recording {
        source: path.to_path_buf(),
        format: Format::Hdf5,
        frame,
        t_s,
        samples,
        reference,
        movement: Some(movement),
        has_mag: true,
        has_pwm: false,
        reference_kind: ReferenceKind::GroundTruth,
        reference_std: 0.0,
        notes: note.into_iter().collect(),
    })
}

/// An error of the HDF5 reader about dataset `name`, as one message that names it once.
fn dataset_error(name: &str, e: &hdf5_reader::error::Error) -> anyhow::Error {
    // The reader's own context ("imu_acc: …") would otherwise name the dataset twice, and its
    // source chain repeat the message.
    let msg = e.to_string();
    let msg = msg
        .strip_prefix(&format!("{name}: "))
        .or_else(|| msg.strip_prefix(&format!("/{name}: ")))
        .unwrap_or(&msg);
    anyhow!("dataset {name}: {msg}")
}

/// All values of a floating-point dataset, row by row.
fn read_floats(ds: &Dataset) -> Result<Vec<f64>> {
    let err = |e| dataset_error(ds.name(), &e);
    match ds.dtype() {
        Datatype::FloatingPoint { size: 8, .. } => Ok(ds.read_array::<f64>().map_err(err)?.iter().copied().collect()),
        Datatype::FloatingPoint { size: 4, .. } => {
            Ok(ds.read_array::<f32>().map_err(err)?.iter().map(|&x| x as f64).collect())
        }
        other => bail!(
            "dataset {}: expected 32- or 64-bit floating-point numbers, found {other:?}",
            ds.name()
        ),
    }
}

/// A flag per element of a bool (h5py writes an enum of a 1-byte integer) or integer dataset:
/// non-zero is true.
fn read_flags(ds: &Dataset) -> Result<Vec<bool>> {
    let size = match ds.dtype() {
        Datatype::FixedPoint { size, .. } => *size,
        Datatype::Enum { base, .. } => match base.as_ref() {
            Datatype::FixedPoint { size, .. } => *size,
            other => bail!(
                "dataset {}: expected bool or integers, found an enum of {other:?}",
                ds.name()
            ),
        },
        other => bail!("dataset {}: expected bool or integers, found {other:?}", ds.name()),
    };
    let bytes = ds.read_raw_bytes().map_err(|e| dataset_error(ds.name(), &e))?;
    Ok(bytes
        .chunks_exact(usize::from(size.max(1)))
        .map(|b| b.iter().any(|&x| x != 0))
        .collect())
}

/// The `sampling_rate` attribute of the root group (Hz).
fn sampling_rate(root: &Group) -> Result<f64> {
    let attrs = root
        .attributes()
        .map_err(|e| anyhow!("cannot read the file's attributes: {e}"))?;
    let Some(attr) = attrs.iter().find(|a| a.name == "sampling_rate") else {
        bail!("no attribute sampling_rate (Hz; the samples have no timestamps, t = i / sampling_rate)");
    };
    let rate = attr
        .read_as_f64()
        .map_err(|e| anyhow!("attribute sampling_rate: {e}"))?;
    if !(rate.is_finite() && rate > 0.0) {
        bail!("attribute sampling_rate is {rate}, expected a rate > 0 (Hz)");
    }
    Ok(rate)
}

#[cfg(test)]
mod tests {
    use super::super::{LoadOptions, load};
    use super::*;
    use std::path::PathBuf;

    fn data(rel: &str) -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data").join(rel)
    }

    #[test]
    fn the_excerpt_equals_its_std_csv_to_the_csvs_seven_digits() {
        let h5 = load(
            &data("broad/07_undisturbed_fast_rotation_B_excerpt.hdf5"),
            LoadOptions::default(),
        )
        .unwrap();
        let csv = load(
            &data("broad/07_undisturbed_fast_rotation_B_excerpt_std.csv"),
            LoadOptions::default(),
        )
        .unwrap();
        assert_eq!(h5.format, Format::Hdf5);
        assert_eq!((h5.len(), h5.reference_nan()), (csv.len(), csv.reference_nan()));
        assert_eq!(h5.movement, csv.movement);
        assert_eq!(h5.notes, csv.notes);
        assert_eq!(h5.reference_kind, ReferenceKind::GroundTruth);
        // 7 significant digits: relative error ≤ 5e-7 of the largest component (plus a floor
        // for the values near zero, printed as e.g. -3.913601e-19).
        let close = |a: &Vector3<f64>, b: &Vector3<f64>| (a - b).amax() <= 5.1e-7 * a.amax() + 1e-12;
        for (i, (a, b)) in h5.samples.iter().zip(&csv.samples).enumerate() {
            assert!(
                close(&a.gyr_body, &b.gyr_body),
                "{i}: gyr {} vs {}",
                a.gyr_body,
                b.gyr_body
            );
            assert!(
                close(&a.acc_body, &b.acc_body),
                "{i}: acc {} vs {}",
                a.acc_body,
                b.acc_body
            );
            let (hoverlab_flight::MagReading::Mag3(ma), hoverlab_flight::MagReading::Mag3(mb)) = (a.mag, b.mag) else {
                panic!("{i}: no magnetometer")
            };
            assert!(close(&ma, &mb), "{i}: mag {ma} vs {mb}");
            assert!((a.dt - 0.0035).abs() < 1e-12 && (b.dt - 0.0035).abs() < 1e-9, "{i}: dt");
        }
        for (i, (a, b)) in h5.reference.iter().zip(&csv.reference).enumerate() {
            let (a, b) = (a.unwrap(), b.unwrap());
            assert!(a.angle_to(&b) < 2e-6, "{i}: reference {} rad apart", a.angle_to(&b));
        }
        // The excerpt's times start at 0 (the file has none); the CSV keeps the trial's.
        assert!((h5.t_s[1] - 0.0035).abs() < 1e-15 && (csv.t_s[0] - 18.0005).abs() < 1e-9);
    }
}
