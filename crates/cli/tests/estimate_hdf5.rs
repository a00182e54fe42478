//! `hoverlab estimate` / `evaluate` on BROAD's original HDF5 layout: the committed excerpt of
//! trial 07 against its `_std.csv` excerpt, copies of it rewritten with defects (by the pure-Rust
//! `hdf5-writer`), truncated and with flipped bytes.

#[path = "data/helpers.rs"]
mod helpers;
use hdf5_writer::{
    AttributeBuilder, ByteOrder, DatasetBuilder, Datatype, EnumMember, FILTER_DEFLATE, FilterDescription, Hdf5Builder,
    WriteOptions,
};
use helpers::*;
use serde_json::Value;
use std::path::Path;

fn estimate(path: &Path, extra: &[&str]) -> Run {
    let mut args = vec!["estimate", "--input", path.to_str().unwrap(), "--json"];
    args.extend_from_slice(extra);
    hoverlab(&args)
}

fn rmse(f: &Value, key: &str) -> f64 {
    f["rmse_deg"][key].as_f64().unwrap_or(f64::NAN)
}

/// The largest difference (deg) of any RMSE of any filter between two reports of the same
/// recording, after checking that they score the same samples with the same filters.
fn rmse_difference(a: &Value, b: &Value) -> f64 {
    for key in ["samples", "reference_nan_samples", "scored_over", "notes", "reference"] {
        assert_eq!(a[key], b[key], "{key}");
    }
    let (fa, fb) = (a["filters"].as_array().unwrap(), b["filters"].as_array().unwrap());
    assert_eq!(fa.len(), fb.len());
    let mut worst: f64 = 0.0;
    for (x, y) in fa.iter().zip(fb) {
        assert_eq!(x["name"], y["name"]);
        assert_eq!(x["scored_samples"], y["scored_samples"], "{}", x["name"]);
        assert_eq!(x["skipped_samples"], y["skipped_samples"], "{}", x["name"]);
        for key in ["total", "inclination", "heading"] {
            let d = (rmse(x, key) - rmse(y, key)).abs();
            assert!(
                d.is_finite(),
                "{} {key}: {} vs {}",
                x["name"],
                rmse(x, key),
                rmse(y, key)
            );
            worst = worst.max(d);
        }
    }
    worst
}

#[test]
fn the_hdf5_excerpt_scores_as_its_std_csv_excerpt() {
    let h5 = estimate(&data(BROAD_HDF5_EXCERPT), &["--filter", "all"]);
    assert!(h5.ok(), "{}", h5.stderr);
    let csv = estimate(&data(BROAD_EXCERPT), &["--filter", "all"]);
    assert!(csv.ok(), "{}", csv.stderr);
    let (h5, csv) = (h5.json(), csv.json());
    assert_eq!(h5["format"], "hdf5");
    assert_eq!(h5["samples"], 6286);
    assert_eq!(h5["reference_nan_samples"], 0);
    assert_eq!(filter(&h5, "mekf")["scored_samples"], 3856);
    assert!((h5["duration_s"].as_f64().unwrap() - csv["duration_s"].as_f64().unwrap()).abs() < 1e-9);
    // The CSV rounds to 7 significant digits; the HDF5 file has the full doubles.
    let d = rmse_difference(&h5, &csv);
    println!("BROAD 07 excerpt, HDF5 vs _std.csv: largest RMSE difference over all filters {d:.2e} deg");
    assert!(d < 1e-4, "{d}");
    // Written at full precision, the CSV is the same recording: the same scores to the bit.
    let dir = tempfile::tempdir().unwrap();
    let full = dir.path().join("07_undisturbed_excerpt_full_std.csv");
    Broad::excerpt().write_std_csv(&full);
    let full = estimate(&full, &["--filter", "all"]);
    assert!(full.ok(), "{}", full.stderr);
    let full = full.json();
    assert_eq!(rmse_difference(&h5, &full), 0.0);
    for (a, b) in h5["filters"]
        .as_array()
        .unwrap()
        .iter()
        .zip(full["filters"].as_array().unwrap())
    {
        assert_eq!(a["euler_error_deg"], b["euler_error_deg"], "{}", a["name"]);
    }
}

#[test]
fn hdf5_is_detected_by_extension_or_magic_and_forced_with_format() {
    let dir = tempfile::tempdir().unwrap();
    let reference = estimate(&data(BROAD_HDF5_EXCERPT), &["--filter", "mekf"]).json();
    for name in ["trial.h5", "trial.HDF5", "trial.bin"] {
        let p = dir.path().join(name);
        std::fs::copy(data(BROAD_HDF5_EXCERPT), &p).unwrap();
        for extra in [&["--filter", "mekf"][..], &["--filter", "mekf", "--format", "hdf5"]] {
            let r = estimate(&p, extra);
            assert!(r.ok(), "{name}: {}", r.stderr);
            let j = r.json();
            assert_eq!(j["format"], "hdf5", "{name}");
            assert_eq!(filter(&j, "mekf")["rmse_deg"], filter(&reference, "mekf")["rmse_deg"]);
        }
    }
    // --frame applies to HDF5 too: read as NED, gravity points up and the inclination breaks.
    let ned = estimate(&data(BROAD_HDF5_EXCERPT), &["--filter", "mekf", "--frame", "ned"]).json();
    let inc = |j: &Value| rmse(filter(j, "mekf"), "inclination");
    assert!(
        inc(&ned) > 10.0 * inc(&reference).max(1.0),
        "{} {}",
        inc(&ned),
        inc(&reference)
    );
    assert!(
        ned["notes"]
            .as_array()
            .unwrap()
            .iter()
            .all(|n| !n.as_str().unwrap().contains("ENU"))
    );
    // The --help texts name the format and say how directories treat it.
    let help = hoverlab(&["estimate", "--help"]).stdout;
    assert!(help.contains("hdf5") && help.contains(".h5"), "{help}");
    let help = hoverlab(&["evaluate", "--help"]).stdout;
    assert!(help.contains("X.hdf5") && help.contains("X_std.csv"), "{help}");
}

impl Broad {
    fn excerpt() -> Self {
        Broad::read(&data(BROAD_HDF5_EXCERPT))
    }

    /// Write as h5py does BROAD's: one deflated chunk a dataset, movement an enum of an int8.
    fn write(&self, path: &Path) {
        let deflate = || FilterDescription {
            id: FILTER_DEFLATE,
            name: None,
            client_data: vec![6],
        };
        let mut b = Hdf5Builder::new();
        for (name, shape, v) in &self.floats {
            let ds = DatasetBuilder::typed_data(name.as_str(), shape.clone(), v).unwrap();
            b = b.dataset(ds.chunked(shape.clone()).filter(deflate()));
        }
        if let Some(m) = &self.movement {
            let flag = Datatype::Enum {
                base: Box::new(Datatype::FixedPoint {
                    size: 1,
                    signed: true,
                    byte_order: ByteOrder::LittleEndian,
                }),
                members: vec![
                    EnumMember {
                        name: "FALSE".into(),
                        value: vec![0],
                    },
                    EnumMember {
                        name: "TRUE".into(),
                        value: vec![1],
                    },
                ],
            };
            let n = m.len() as u64;
            b = b.dataset(
                DatasetBuilder::new("movement", flag, vec![n])
                    .raw_data(m.clone())
                    .chunked(vec![n]),
            );
        }
        if let Some(r) = self.rate {
            b = b.attribute(AttributeBuilder::scalar("sampling_rate", r).unwrap());
        }
        let bytes = b.into_plan().unwrap().encode(WriteOptions::default()).unwrap();
        std::fs::write(path, bytes).unwrap();
    }
}

#[test]
fn a_file_of_another_writer_reads_the_same_and_nan_references_are_excluded_and_counted() {
    let dir = tempfile::tempdir().unwrap();
    let reference = estimate(&data(BROAD_HDF5_EXCERPT), &["--filter", "mekf"]).json();
    // hdf5-writer writes superblock v2 and link messages where h5py wrote v0 and a symbol table.
    let mut b = Broad::excerpt();
    let same = dir.path().join("same.hdf5");
    b.write(&same);
    let r = estimate(&same, &["--filter", "mekf"]);
    assert!(r.ok(), "{}", r.stderr);
    assert_eq!(
        filter(&r.json(), "mekf")["rmse_deg"],
        filter(&reference, "mekf")["rmse_deg"]
    );
    // NaN in the first 250 references of the movement phase: left out of the score, counted.
    let moving: Vec<usize> = (0..6286)
        .filter(|&i| b.movement.as_ref().unwrap()[i] == 1)
        .take(250)
        .collect();
    let quat = &mut b.float("opt_quat").2;
    for &i in &moving {
        quat[4 * i..4 * i + 4].fill(f64::NAN);
    }
    let nan = dir.path().join("nan.hdf5");
    b.write(&nan);
    let r = estimate(&nan, &["--filter", "mekf"]);
    assert!(r.ok(), "{}", r.stderr);
    let j = r.json();
    let m = filter(&j, "mekf");
    assert_eq!(
        (m["skipped_samples"].as_u64(), m["scored_samples"].as_u64()),
        (Some(250), Some(3856 - 250))
    );
    assert_eq!(j["reference_nan_samples"], 250);
    assert!(rmse(m, "total").is_finite());
}

#[test]
fn a_missing_dataset_or_attribute_is_named() {
    let dir = tempfile::tempdir().unwrap();
    for name in ["imu_mag", "opt_quat"] {
        let mut b = Broad::excerpt();
        b.floats.retain(|d| d.0 != name);
        let p = dir.path().join(format!("no_{name}.hdf5"));
        b.write(&p);
        assert_estimate_rejects(&p, &[&format!("no dataset {name}")]);
    }
    let mut b = Broad::excerpt();
    b.movement = None;
    let p = dir.path().join("no_movement.hdf5");
    b.write(&p);
    assert_estimate_rejects(&p, &["no dataset movement"]);
    let mut b = Broad::excerpt();
    b.rate = None;
    let p = dir.path().join("no_rate.hdf5");
    b.write(&p);
    assert_estimate_rejects(&p, &["no attribute sampling_rate"]);
    // opt_pos is not read: a file without it is fine.
    let mut b = Broad::excerpt();
    b.floats.retain(|d| d.0 != "opt_pos");
    let p = dir.path().join("no_opt_pos.hdf5");
    b.write(&p);
    assert!(estimate(&p, &["--filter", "mekf"]).ok());
}

#[test]
fn a_wrong_shape_names_the_dataset_and_the_shape_expected() {
    let dir = tempfile::tempdir().unwrap();
    // opt_quat with three columns.
    let mut b = Broad::excerpt();
    let q = b.float("opt_quat");
    q.2 = q.2.chunks_exact(4).flat_map(|r| r[..3].to_vec()).collect();
    q.1 = vec![6286, 3];
    let p = dir.path().join("quat3.hdf5");
    b.write(&p);
    assert_estimate_rejects(&p, &["dataset opt_quat has shape 6286×3, expected N×4"]);
    // imu_gyr flattened to one dimension.
    let mut b = Broad::excerpt();
    b.float("imu_gyr").1 = vec![3 * 6286];
    let p = dir.path().join("gyr1d.hdf5");
    b.write(&p);
    assert_estimate_rejects(&p, &["dataset imu_gyr has shape 18858, expected N×3"]);
    // movement as N×1.
    let mut b = Broad::excerpt();
    let m = b.movement.take().unwrap();
    b.floats
        .push(("movement".into(), vec![6286, 1], m.iter().map(|&x| x as f64).collect()));
    let p = dir.path().join("movement2d.hdf5");
    b.write(&p);
    assert_estimate_rejects(&p, &["dataset movement has shape 6286×1, expected N"]);
    // imu_acc one row short.
    let mut b = Broad::excerpt();
    let a = b.float("imu_acc");
    a.2.truncate(3 * 6285);
    a.1 = vec![6285, 3];
    let p = dir.path().join("short.hdf5");
    b.write(&p);
    assert_estimate_rejects(&p, &["dataset imu_acc has 6285 rows, imu_gyr 6286"]);
}

#[test]
fn a_truncated_or_corrupt_file_is_an_error_not_a_panic() {
    let dir = tempfile::tempdir().unwrap();
    let bytes = std::fs::read(data(BROAD_HDF5_EXCERPT)).unwrap();
    let n = bytes.len();
    for keep in [0, 7, 100, 2000, n / 2, n - 1000, n - 1] {
        let p = dir.path().join(format!("cut_{keep}.hdf5"));
        std::fs::write(&p, &bytes[..keep]).unwrap();
        let e = assert_estimate_rejects(&p, &[]);
        if keep > 1000 {
            // past the superblock: the superblock's length says so, even where the datasets parse
            assert!(e.contains("truncated"), "{e}");
        }
    }
    // Flipped bytes: in the superblock and object headers at the start, in the compressed data
    // (imu_acc's chunk starts at 4016, imu_mag's near n/3, opt_pos's, which is not read, near n/2).
    let good = estimate(&data(BROAD_HDF5_EXCERPT), &["--filter", "mekf"]).json();
    for (k, at) in [40, 800, 1500, 20_000, n / 3, n / 2].into_iter().enumerate() {
        let mut c = bytes.clone();
        for b in &mut c[at..at + 16] {
            *b ^= 0x5a;
        }
        let p = dir.path().join(format!("flip_{k}.hdf5"));
        std::fs::write(&p, &c).unwrap();
        let r = estimate(&p, &["--filter", "mekf"]);
        println!(
            "flip at {at}: {}",
            if r.ok() {
                "read".into()
            } else {
                r.stderr.trim().to_string()
            }
        );
        // An error, or (a flip in padding or in data not read) the same result: never a panic,
        // never other numbers.
        assert!(!r.stderr.contains("panicked"), "{}", r.stderr);
        if r.ok() {
            assert_eq!(
                filter(&r.json(), "mekf")["rmse_deg"],
                filter(&good, "mekf")["rmse_deg"],
                "flip at {at}"
            );
        } else {
            assert_eq!(r.code, Some(1), "{}", r.stderr);
            assert!(r.stderr.contains(p.to_str().unwrap()), "{}", r.stderr);
        }
    }
}

#[test]
fn evaluate_reads_a_directorys_hdf5_unless_its_std_csv_twin_is_beside_it() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::copy(
        data(BROAD_EXCERPT),
        dir.path().join("07_undisturbed_fast_rotation_B_excerpt_std.csv"),
    )
    .unwrap();
    let h5 = dir.path().join("07_undisturbed_fast_rotation_B_excerpt.hdf5");
    std::fs::copy(data(BROAD_HDF5_EXCERPT), &h5).unwrap();
    let d = dir.path().to_str().unwrap();
    let r = hoverlab(&["evaluate", d, "--filter", "mekf", "--json"]);
    assert!(r.ok(), "{}", r.stderr);
    let recs = r.json()["recordings"].as_array().unwrap().clone();
    assert_eq!(recs.len(), 1, "the directory's HDF5 twin is not counted");
    assert_eq!(recs[0]["format"], "csv");
    let r = hoverlab(&["evaluate", d, h5.to_str().unwrap(), "--filter", "mekf", "--json"]);
    assert!(r.ok(), "{}", r.stderr);
    let j = r.json();
    let recs = j["recordings"].as_array().unwrap();
    // Named by hand, the HDF5 twin is read as well (in the directory's order).
    let mut formats: Vec<&str> = recs.iter().map(|r| r["format"].as_str().unwrap()).collect();
    formats.sort();
    assert_eq!(formats, ["csv", "hdf5"]);
    assert_eq!(j["mean"]["mekf"]["recordings"], 2);
    // A directory holding only HDF5 files reads them.
    let only = tempfile::tempdir().unwrap();
    std::fs::copy(data(BROAD_HDF5_EXCERPT), only.path().join("07.hdf5")).unwrap();
    let r = hoverlab(&["evaluate", only.path().to_str().unwrap(), "--filter", "mekf", "--json"]);
    assert!(r.ok(), "{}", r.stderr);
    let recs = r.json()["recordings"].as_array().unwrap().clone();
    assert_eq!((recs.len(), recs[0]["format"].as_str()), (1, Some("hdf5")));
}
