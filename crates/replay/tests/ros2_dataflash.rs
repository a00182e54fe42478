//! The ROS 2 (MCAP) and ArduPilot DataFlash readers on the committed files, which Foxglove's
//! Python `mcap-ros2-support` and pymavlink wrote from the BROAD 07 excerpt (independent
//! implementations of the formats): the values against the BROAD CSV, the frames checked on the
//! data (gravity at rest, the reference's heading rate against the gyro), and bad input.

use hoverlab_flight::MagReading;
use hoverlab_replay::io::{LoadOptions, load, load_bytes, mcap::Topics};
use hoverlab_replay::{Format, Frame, Recording, ReferenceKind};
use nalgebra::{UnitQuaternion, Vector3};
use rand::{RngExt, SeedableRng};
use std::path::{Path, PathBuf};

fn data(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data").join(rel)
}

const BAG: &str = "ros2/broad07_excerpt.mcap";
const ODOM_BAG: &str = "ros2/broad07_odometry_excerpt.mcap";
const BIN: &str = "ardupilot/broad07_excerpt.bin";
const CSV: &str = "broad/07_undisturbed_fast_rotation_B_excerpt_std.csv";

fn read(rel: &str) -> Recording {
    load(&data(rel), LoadOptions::default()).unwrap_or_else(|e| panic!("{rel}: {e:#}"))
}

/// The BROAD excerpt as its CSV reader converts it (ENU → NED).
fn broad_csv() -> Recording {
    read(CSV)
}

/// Mean of the specific force rotated into NED by the reference over the first `secs` (at rest).
fn gravity_at_rest(rec: &Recording, secs: f64) -> Vector3<f64> {
    let v: Vec<Vector3<f64>> = rec
        .t_s
        .iter()
        .zip(&rec.samples)
        .zip(&rec.reference)
        .filter(|((t, _), _)| **t - rec.t_s[0] < secs)
        .filter_map(|((_, s), q)| q.map(|q| q * s.acc_body))
        .collect();
    v.iter().sum::<Vector3<f64>>() / v.len() as f64
}

/// The heading change of the reference against the one the gyro integrates (world-frame z rate,
/// `(R ω_B)_z`), over windows of `window_s`: the least-squares slope of reference on gyro and the
/// correlation, over the windows that turn. A flipped axis or frame shows as a slope far from +1.
fn heading_rate_agreement(rec: &Recording, window_s: f64) -> (f64, f64) {
    let (mut a, mut b) = (Vec::new(), Vec::new());
    let mut start: Option<(usize, UnitQuaternion<f64>)> = None;
    let mut gyro_dpsi = 0.0;
    for k in 0..rec.len() {
        let Some(q) = rec.reference[k] else {
            start = None;
            continue;
        };
        match start {
            None => {
                start = Some((k, q));
                gyro_dpsi = 0.0;
            }
            Some((k0, q0)) => {
                gyro_dpsi += (q * rec.samples[k].gyr_body).z * rec.samples[k].dt;
                if rec.t_s[k] - rec.t_s[k0] >= window_s {
                    let d = (q * q0.inverse()).scaled_axis().z;
                    // Past ≈ 60° a window may wrap: left out.
                    if d.abs() < 1.0 && gyro_dpsi.abs() < 1.0 {
                        a.push(d);
                        b.push(gyro_dpsi);
                    }
                    start = Some((k, q));
                    gyro_dpsi = 0.0;
                }
            }
        }
    }
    let (sab, sbb, saa) = a.iter().zip(&b).fold((0.0, 0.0, 0.0), |(ab, bb, aa), (x, y)| {
        (ab + x * y, bb + y * y, aa + x * x)
    });
    (sab / sbb, sab / (saa * sbb).sqrt())
}

fn topics(imu: Option<&str>, mag: Option<&str>, reference: Option<&str>) -> LoadOptions {
    LoadOptions {
        topics: Topics {
            imu: imu.map(str::to_string),
            mag: mag.map(str::to_string),
            reference: reference.map(str::to_string),
        },
        ..Default::default()
    }
}

// ----- MCAP -----

#[test]
fn the_bag_is_read_from_its_header_stamps_in_ned_frd_and_agrees_with_the_broad_csv() {
    let bag = read(BAG);
    let csv = broad_csv();
    assert_eq!(
        (bag.format, bag.frame, bag.len()),
        (Format::Mcap, Frame::Enu, csv.len())
    );
    assert!(bag.has_mag);
    assert!(
        bag.notes
            .iter()
            .any(|n| n.contains("REP 103") && n.contains("imu_link")),
        "{:?}",
        bag.notes
    );
    // Header stamps, not the bag's log times (2 ms later): t = 0 at the first stamp, BROAD's steps.
    for k in [0, 1, 1000, 6285] {
        let want = csv.t_s[k] - csv.t_s[0];
        assert!(
            (bag.t_s[k] - want).abs() < 1e-6,
            "t[{k}] = {} against {want}",
            bag.t_s[k]
        );
    }
    let mut worst_ref_deg: f64 = 0.0;
    for k in 0..bag.len() {
        assert!((bag.samples[k].gyr_body - csv.samples[k].gyr_body).norm() < 1e-12);
        assert!((bag.samples[k].acc_body - csv.samples[k].acc_body).norm() < 1e-12);
        let (MagReading::Mag3(a), MagReading::Mag3(b)) = (bag.samples[k].mag, csv.samples[k].mag) else {
            panic!("sample {k} has no magnetometer");
        };
        assert!((a - b).norm() < 1e-9 * b.norm(), "mag {a} against {b}");
        if let (Some(a), Some(b)) = (bag.reference[k], csv.reference[k]) {
            worst_ref_deg = worst_ref_deg.max(a.angle_to(&b).to_degrees());
        }
    }
    // The ≈95 Hz pose slerped onto the 286 Hz IMU: within a fraction of a degree of the full-rate reference.
    println!("slerped PoseStamped against BROAD's full-rate reference: worst {worst_ref_deg:.3}°");
    assert!(worst_ref_deg < 1.0, "{worst_ref_deg}");
    assert!(bag.reference[..bag.len() - 3].iter().all(Option::is_some));
}

#[test]
fn gravity_reads_down_and_the_reference_turns_with_the_gyro_after_the_rep103_conversion() {
    for rel in [BAG, ODOM_BAG] {
        let rec = read(rel);
        let g = gravity_at_rest(&rec, 2.0);
        assert!((g - Vector3::new(0.0, 0.0, -9.82)).norm() < 0.15, "{rel}: R·acc = {g}");
    }
    // The odometry bag ends before the movement: the heading rate is checked on the main bag.
    {
        let rel = BAG;
        let rec = read(rel);
        let (slope, corr) = heading_rate_agreement(&rec, 0.1);
        println!("{rel}: heading change of the reference = {slope:.3} × the gyro's (correlation {corr:.3})");
        assert!(
            (slope - 1.0).abs() < 0.1 && corr > 0.95,
            "{rel}: slope {slope}, correlation {corr}"
        );
    }
}

#[test]
fn an_odometry_reference_is_found_by_type_and_without_a_magnetometer_the_notes_say_so() {
    let rec = read(ODOM_BAG);
    assert_eq!(rec.len(), 1800);
    assert!(!rec.has_mag);
    assert!(
        rec.notes.iter().any(|n| n.contains("heading is gyro-only")),
        "{:?}",
        rec.notes
    );
    let ReferenceKind::OnboardEstimate(s) = &rec.reference_kind else {
        panic!("{:?}", rec.reference_kind)
    };
    assert!(s.contains("/odom") && s.contains("agreement"), "{s}");
    // The same attitudes as the IMU's own orientation field, which this bag fills.
    let imu_orientation = load(&data(ODOM_BAG), topics(None, None, None)).unwrap();
    assert_eq!(imu_orientation.reference_nan(), rec.reference_nan());
}

#[test]
fn topics_chosen_by_flag_must_exist_and_have_the_right_type() {
    let e = load(&data(BAG), topics(Some("/nope"), None, None)).unwrap_err();
    let msg = format!("{e:#}");
    assert!(
        msg.contains("--topic-imu /nope") && msg.contains("/imu/data (sensor_msgs/msg/Imu"),
        "{msg}"
    );
    let e = load(&data(BAG), topics(Some("/imu/mag"), None, None)).unwrap_err();
    assert!(format!("{e:#}").contains("not sensor_msgs/msg/Imu"), "{e:#}");
    let ok = load(
        &data(BAG),
        topics(Some("/imu/data"), Some("/imu/mag"), Some("/mocap/pose")),
    )
    .unwrap();
    assert_eq!(ok.len(), 6286);
}

/// The bag again, through the Rust mcap writer, without the topics `drop` (and `/imu/data` once
/// more as `extra_imu` when given).
fn rewrite(drop: &[&str], extra_imu: Option<&str>) -> Vec<u8> {
    let bytes = std::fs::read(data(BAG)).unwrap();
    let mut w = mcap::Writer::new(std::io::Cursor::new(Vec::new())).unwrap();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        if drop.contains(&m.channel.topic.as_str()) {
            continue;
        }
        w.write(&m).unwrap();
        if let Some(t) = extra_imu
            && m.channel.topic == "/imu/data"
        {
            let mut c = (*m.channel).clone();
            c.topic = t.to_string();
            c.id += 100;
            let m2 = mcap::Message {
                channel: std::sync::Arc::new(c),
                ..m.clone()
            };
            w.write(&m2).unwrap();
        }
    }
    w.finish().unwrap();
    w.into_inner().into_inner()
}

#[test]
fn a_bag_without_an_imu_topic_names_the_topics_it_has() {
    let bytes = rewrite(&["/imu/data"], None);
    let e = load_bytes(bytes, Path::new("no_imu.mcap"), LoadOptions::default()).unwrap_err();
    let msg = format!("{e:#}");
    assert!(msg.contains("no sensor_msgs/msg/Imu topic"), "{msg}");
    assert!(
        msg.contains("/imu/mag (sensor_msgs/msg/MagneticField, 6286 messages)"),
        "{msg}"
    );
    assert!(
        msg.contains("/mocap/pose (geometry_msgs/msg/PoseStamped, 2096 messages)"),
        "{msg}"
    );
}

#[test]
fn two_imu_topics_need_the_flag() {
    let bytes = rewrite(&[], Some("/imu2/data"));
    let e = load_bytes(bytes.clone(), Path::new("two.mcap"), LoadOptions::default()).unwrap_err();
    assert!(
        format!("{e:#}")
            .contains("several sensor_msgs/msg/Imu topics (/imu/data, /imu2/data): choose one with --topic-imu"),
        "{e:#}"
    );
    let ok = load_bytes(bytes, Path::new("two.mcap"), topics(Some("/imu2/data"), None, None)).unwrap();
    assert_eq!(ok.len(), 6286);
}

#[test]
fn without_a_reference_topic_or_an_orientation_there_is_no_reference() {
    let bytes = rewrite(&["/mocap/pose"], None);
    let rec = load_bytes(bytes, Path::new("x.mcap"), LoadOptions::default()).unwrap();
    assert_eq!(rec.reference_kind, ReferenceKind::None);
    assert_eq!(rec.reference_nan(), rec.len());
}

/// Every result of a mutated file: an error, or a recording with finite times.
fn assert_error_or_finite(r: anyhow::Result<Recording>, what: &str) -> bool {
    match r {
        Err(e) => {
            assert!(!format!("{e:#}").is_empty());
            false
        }
        Ok(rec) => {
            assert!(rec.t_s.iter().all(|t| t.is_finite()), "{what}: non-finite time");
            assert!(rec.samples.iter().all(|s| s.dt.is_finite()), "{what}: non-finite dt");
            true
        }
    }
}

/// `n` seeded mutations of `bytes` (1–4 random bytes set to random values), each read.
fn mutations(bytes: &[u8], name: &str, n: usize, seed: u64) -> (usize, usize) {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut ok = 0;
    for i in 0..n {
        let mut b = bytes.to_vec();
        for _ in 0..rng.random_range(1..=4) {
            let at = rng.random_range(0..b.len());
            b[at] = rng.random();
        }
        if assert_error_or_finite(
            load_bytes(b, Path::new(name), LoadOptions::default()),
            &format!("mutation {i}"),
        ) {
            ok += 1;
        }
    }
    (ok, n - ok)
}

#[test]
fn truncated_and_byte_flipped_bags_are_errors_never_panics() {
    let bytes = std::fs::read(data(BAG)).unwrap();
    for cut in [
        0,
        7,
        8,
        100,
        bytes.len() / 3,
        bytes.len() / 2,
        bytes.len() - 30,
        bytes.len() - 1,
    ] {
        let e = load_bytes(bytes[..cut].to_vec(), Path::new("cut.mcap"), LoadOptions::default());
        assert!(e.is_err(), "cut at {cut} was read");
    }
    let (ok, err) = mutations(&bytes, "m.mcap", 300, 17);
    println!("300 mutated bags: {err} errors, {ok} read (flips in message payloads the CRC does not cover)");
    assert!(err > 150, "{err} errors");
}

// ----- DataFlash -----

#[test]
fn the_bin_is_read_in_frd_ned_unrotated_and_agrees_with_the_broad_csv() {
    let bin = read(BIN);
    let csv = broad_csv();
    assert_eq!(
        (bin.format, bin.frame, bin.len()),
        (Format::Dataflash, Frame::Ned, csv.len())
    );
    assert!(bin.has_mag);
    for k in 0..bin.len() {
        // Logged as f32.
        assert!((bin.samples[k].gyr_body - csv.samples[k].gyr_body).norm() < 1e-5);
        assert!((bin.samples[k].acc_body - csv.samples[k].acc_body).norm() < 1e-5);
        assert!((bin.t_s[k] - (csv.t_s[k] - csv.t_s[0])).abs() < 1e-6);
    }
    // MAG every third sample, mGauss (10 × µT, integer): held, it is the CSV's sample k − k mod 3.
    let MagReading::Mag3(m) = bin.samples[301].mag else {
        panic!()
    };
    let MagReading::Mag3(c) = csv.samples[300].mag else {
        panic!()
    };
    assert!((m - 10.0 * c).norm() < 1.0, "{m} against {c}");
    let ReferenceKind::OnboardEstimate(s) = &bin.reference_kind else {
        panic!()
    };
    assert!(s.contains("ATT") && s.contains("not ground truth"), "{s}");
    // ATT at ≈10 Hz, centidegrees: slerped, within a few degrees of the full-rate reference at rest.
    let at_rest = (0..500).filter_map(|k| Some(bin.reference[k]?.angle_to(&csv.reference[k]?).to_degrees()));
    let worst = at_rest.fold(0.0, f64::max);
    assert!(worst < 0.5, "{worst}");
}

#[test]
fn gravity_reads_down_and_atts_heading_turns_with_the_gyro() {
    let rec = read(BIN);
    let g = gravity_at_rest(&rec, 2.0);
    assert!((g - Vector3::new(0.0, 0.0, -9.82)).norm() < 0.15, "R·acc = {g}");
    let (slope, corr) = heading_rate_agreement(&rec, 0.1);
    println!("ATT: heading change = {slope:.3} × the gyro's (correlation {corr:.3})");
    assert!(
        (slope - 1.0).abs() < 0.15 && corr > 0.9,
        "slope {slope}, correlation {corr}"
    );
}

/// The messages of a DataFlash log: (start, end, type), walking FMT lengths (test helper).
fn dataflash_messages(b: &[u8]) -> Vec<(usize, usize, u8)> {
    let mut len = [0usize; 256];
    len[0x80] = 89;
    let mut out = Vec::new();
    let mut pos = 0;
    while pos + 3 <= b.len() {
        assert_eq!(&b[pos..pos + 2], &[0xA3, 0x95], "at {pos}");
        let t = b[pos + 2];
        if t == 0x80 {
            len[usize::from(b[pos + 3])] = usize::from(b[pos + 4]);
        }
        let end = pos + len[usize::from(t)];
        assert!(end > pos && end <= b.len());
        out.push((pos, end, t));
        pos = end;
    }
    out
}

/// The type code of message `name` (from its FMT record).
fn type_of(b: &[u8], name: &str) -> u8 {
    let msgs = dataflash_messages(b);
    let fmt = msgs
        .iter()
        .find(|&&(s, _, t)| t == 0x80 && b[s + 5..s + 9].starts_with(name.as_bytes()))
        .unwrap();
    b[fmt.0 + 3]
}

fn without(b: &[u8], name: &str) -> Vec<u8> {
    let t = type_of(b, name);
    dataflash_messages(b)
        .into_iter()
        .filter(|&(_, _, k)| k != t)
        .flat_map(|(s, e, _)| b[s..e].to_vec())
        .collect()
}

#[test]
fn without_att_the_reference_is_xkq_and_agrees_better_at_its_higher_rate() {
    let bytes = std::fs::read(data(BIN)).unwrap();
    let rec = load_bytes(without(&bytes, "ATT"), Path::new("x.bin"), LoadOptions::default()).unwrap();
    let ReferenceKind::OnboardEstimate(s) = &rec.reference_kind else {
        panic!()
    };
    assert!(s.contains("XKQ"), "{s}");
    let csv = broad_csv();
    let err = |r: &Recording| {
        (0..r.len())
            .filter_map(|k| Some(r.reference[k]?.angle_to(&csv.reference[k]?).to_degrees().powi(2)))
            .sum::<f64>()
            .sqrt()
    };
    let (xkq, att) = (err(&rec), err(&read(BIN)));
    println!("reference against BROAD's full rate (root sum of squares, deg): XKQ {xkq:.1}, ATT {att:.1}");
    assert!(xkq < att);
    let (slope, corr) = heading_rate_agreement(&rec, 0.1);
    println!("XKQ: heading change = {slope:.3} × the gyro's (correlation {corr:.3})");
    assert!(
        (slope - 1.0).abs() < 0.1 && corr > 0.95,
        "slope {slope}, correlation {corr}"
    );
}

#[test]
fn a_bin_without_imu_messages_says_so() {
    let bytes = std::fs::read(data(BIN)).unwrap();
    let e = load_bytes(without(&bytes, "IMU"), Path::new("x.bin"), LoadOptions::default()).unwrap_err();
    let msg = format!("{e:#}");
    assert!(
        msg.contains("no IMU messages") && msg.contains("ATT (217)") && msg.contains("MAG (2096)"),
        "{msg}"
    );
}

#[test]
fn a_truncated_bin_is_read_to_its_last_whole_message_and_says_so() {
    let bytes = std::fs::read(data(BIN)).unwrap();
    let msgs = dataflash_messages(&bytes);
    let imu = type_of(&bytes, "IMU");
    let (s, e, _) = msgs[msgs.len() / 2];
    let cut = s + (e - s) / 2;
    let rec = load_bytes(bytes[..cut].to_vec(), Path::new("x.bin"), LoadOptions::default()).unwrap();
    let whole = msgs.iter().filter(|m| m.1 <= cut && m.2 == imu).count();
    assert_eq!(rec.len(), whole);
    assert!(
        rec.notes[0].contains("truncated") && rec.notes[0].contains(&format!("byte {s} of {cut}")),
        "{}",
        rec.notes[0]
    );
}

#[test]
fn bytes_that_are_not_messages_in_the_middle_are_an_error_naming_the_offset() {
    let mut bytes = std::fs::read(data(BIN)).unwrap();
    let msgs = dataflash_messages(&bytes);
    let (s, _, _) = msgs[1000];
    bytes[s] ^= 0xFF;
    let e = load_bytes(bytes, Path::new("x.bin"), LoadOptions::default()).unwrap_err();
    assert!(format!("{e:#}").contains(&format!("corrupted at byte {s}")), "{e:#}");
}

#[test]
fn byte_flipped_bins_are_errors_or_finite_never_panics() {
    let bytes = std::fs::read(data(BIN)).unwrap();
    let (ok, err) = mutations(&bytes, "m.bin", 300, 23);
    println!("300 mutated logs: {err} errors, {ok} read (a flip inside a value field cannot be told)");
    assert!(err > 0);
}

#[test]
fn the_checks_catch_a_missing_flu_to_frd_conversion() {
    // The bag's vectors left in FLU (the conversion undone) against the converted reference:
    // gravity reads up and the heading turns against the gyro.
    let mut rec = read(BAG);
    for s in &mut rec.samples {
        s.acc_body = Vector3::new(s.acc_body.x, -s.acc_body.y, -s.acc_body.z);
        s.gyr_body = Vector3::new(s.gyr_body.x, -s.gyr_body.y, -s.gyr_body.z);
    }
    assert!(gravity_at_rest(&rec, 2.0).z > 9.0);
    let (slope, _) = heading_rate_agreement(&rec, 0.1);
    assert!(slope < 0.0, "slope {slope}");
}
