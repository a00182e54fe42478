//! ArduPilot DataFlash `.bin` logs (the on-board log), read with the `ardupilot-binlog` crate:
//! the format describes itself with FMT records, so every message and field is found by name.
//!
//! | what | message and fields |
//! | --- | --- |
//! | gyro, accelerometer | `IMU` instance 0 (`I` = 0, or the message without `I` of old logs): `TimeUS`, `GyrX..Z` (rad/s), `AccX..Z` (m/s², specific force) |
//! | magnetometer | `MAG` instance 0: `MagX..Z` (mGauss) |
//! | reference | `ATT`: `Roll`, `Pitch`, `Yaw` (degrees, ZYX), ArduPilot's canonical attitude (its active EKF), logged at ≈ 10 Hz; else `XKQ` core 0 (`C` = 0): `Q1..Q4` (w, x, y, z), EKF3's quaternion. **The autopilot's own estimate, not ground truth.** |
//!
//! ArduPilot's body frame is FRD and its world NED, the project's own: nothing is rotated (the
//! tests check it on data: gravity reads down at rest, and the reference's heading rate follows
//! the gyro). Times are `TimeUS` relative to the first IMU sample; IMU samples whose time does not
//! increase are dropped (counted in the notes). The latest `MAG` sample at or before each IMU time is
//! held; the reference is slerped onto the IMU times (missing outside its span).
//!
//! **Bad input.** The crate resynchronises silently after bytes that are not a message; here the
//! messages it returns are checked to lie back to back from the first byte (each starts with the
//! `A3 95` header and its type where the previous one ends), so bytes skipped in the middle are an
//! error naming the offset. A log that ends inside its last message (the logger stopped mid-write)
//! is read up to its last whole message, and the notes say so. A log without IMU messages is
//! refused saying so, listing the messages it has.
//!
//! Why the crate: it is maintained, pure Rust (only `thiserror`), builds with this toolchain, and
//! is fuzzed upstream. Its one fragile spot, an FMT record declaring a length below its 3-byte
//! header (`msg_len - 3` underflows: a panic, found by `fuzz/`), is refused before the crate sees
//! the file (`check_formats`, as the ULog reader checks its records), and any other panic inside
//! the crate is caught into an error.

use super::frames::resample_reference;
use super::{
    Format, Frame, Recording, ReferenceKind, every_sample_has_mag, hold_latest, reference_quaternion, steps_from_times,
};
use anyhow::{Context, Result, anyhow, bail};
use ardupilot_binlog::{Entry, Reader};
use hoverlab_flight::attitude::quaternion_from_euler;
use hoverlab_flight::{Euler, ImuSample, MagReading};
use nalgebra::{UnitQuaternion, Vector3};
use std::collections::BTreeMap;
use std::path::Path;

/// The DataFlash message header.
const HEADER: [u8; 2] = [0xA3, 0x95];

/// The messages of a log, checked to lie back to back; the byte where the last whole one ends.
struct Messages {
    entries: Vec<Entry>,
    whole_end: usize,
}

/// The FMT message's type byte and its length (header included), as every DataFlash log has it.
const FMT_TYPE: u8 = 128;
const FMT_LEN: u8 = 89;

/// Walk the messages from the first byte by their formats' lengths before the crate sees the
/// file, so that what would make it panic (an FMT record declaring a length below the 3-byte
/// header: its `msg_len - 3` underflows) is refused naming the byte, and no panic text is
/// printed. The messages must lie back to back (the rule `parse` checks again on the crate's
/// messages): bytes that are not a message, or a type without a format, are an error naming the
/// byte; the walk ends at a message the file ends inside (a truncated log).
fn check_formats(bytes: &[u8]) -> Result<()> {
    let mut lengths: BTreeMap<u8, u8> = BTreeMap::from([(FMT_TYPE, FMT_LEN)]);
    let mut pos = 0usize;
    while pos + 3 <= bytes.len() {
        if bytes[pos..pos + 2] != HEADER {
            bail!(
                "DataFlash log is corrupted at byte {pos}: no message header (A3 95) starts there (the bytes up to the next message header are not a message)"
            );
        }
        let t = bytes[pos + 2];
        let Some(&len) = lengths.get(&t) else {
            bail!("DataFlash log is corrupted at byte {pos}: message type {t} has no FMT record before it");
        };
        if t == FMT_TYPE {
            let (Some(&def_type), Some(&def_len)) = (bytes.get(pos + 3), bytes.get(pos + 4)) else {
                return Ok(());
            };
            if def_len < 3 {
                bail!(
                    "DataFlash log is corrupted at byte {pos}: its FMT record gives message type {def_type} a length of {def_len} bytes, less than the 3-byte header"
                );
            }
            lengths.insert(def_type, def_len);
        }
        pos += usize::from(len);
    }
    Ok(())
}

/// Parse every message, and check they cover the file from its first byte.
fn parse(bytes: &[u8]) -> Result<Messages> {
    check_formats(bytes)?;
    let owned = bytes.to_vec();
    let walk = std::panic::catch_unwind(move || -> Result<(Vec<Entry>, Vec<usize>)> {
        let mut reader = Reader::new(std::io::Cursor::new(owned));
        let mut entries = Vec::new();
        let mut lengths = Vec::new();
        while let Some(e) = reader.next() {
            let e = e.map_err(|e| anyhow!("{e}"))?;
            let len = reader
                .formats()
                .get(&e.msg_type)
                .map(|f| usize::from(f.msg_len))
                .ok_or_else(|| anyhow!("message type {} without a format", e.msg_type))?;
            lengths.push(len);
            entries.push(e);
        }
        Ok((entries, lengths))
    })
    .map_err(|_| anyhow!("the DataFlash parser failed on this file (a corrupted FMT record?)"))?;
    let (entries, lengths) = walk.map_err(|e| anyhow!("not a readable DataFlash log: {e}"))?;
    // The FMT record of FMT itself is not always written first: each message's length is its
    // format's, looked up when it was read (a later FMT may redefine a type).
    let mut pos = 0usize;
    for (e, &len) in entries.iter().zip(&lengths) {
        let ok = bytes.len() >= pos + 3 && bytes[pos..pos + 2] == HEADER && bytes[pos + 2] == e.msg_type;
        if !ok {
            bail!(
                "DataFlash log is corrupted at byte {pos}: no {} message starts there (the bytes up to the next message header are not a message)",
                e.name
            );
        }
        pos += len;
    }
    Ok(Messages {
        entries,
        whole_end: pos,
    })
}

fn field(e: &Entry, name: &str) -> Result<f64> {
    e.get_f64(name).ok_or_else(|| {
        anyhow!(
            "DataFlash message {} has no field `{name}`; its fields: {}",
            e.name,
            e.fields().map(|(l, _)| l.to_string()).collect::<Vec<_>>().join(", ")
        )
    })
}

fn vec3(e: &Entry, names: [&str; 3]) -> Result<Vector3<f64>> {
    Ok(Vector3::new(
        field(e, names[0])?,
        field(e, names[1])?,
        field(e, names[2])?,
    ))
}

/// Instance 0 of a multi-instance message: its instance field is 0, or it has none.
fn instance0(e: &Entry, instance_field: &str) -> bool {
    e.get_f64(instance_field).is_none_or(|i| i == 0.0)
}

/// A message's time (µs since boot), or an error naming it.
fn time_us(e: &Entry) -> Result<f64> {
    e.timestamp_usec
        .map(|t| t as f64)
        .ok_or_else(|| anyhow!("DataFlash message {} has no TimeUS / TimeMS", e.name))
}

/// Read an ArduPilot DataFlash log (see the module documentation).
pub fn read(path: &Path) -> Result<Recording> {
    let bytes = std::fs::read(path).with_context(|| format!("cannot read {}", path.display()))?;
    read_bytes(&bytes, path)
}

/// Read a DataFlash log held in memory (`name` names it in the result).
pub fn read_bytes(bytes: &[u8], name: &Path) -> Result<Recording> {
    let msgs = parse(bytes)?;
    let mut counts: BTreeMap<&str, usize> = BTreeMap::new();
    for e in &msgs.entries {
        *counts.entry(e.name.as_str()).or_default() += 1;
    }
    if !counts.contains_key("IMU") {
        let names: Vec<String> = counts.iter().map(|(n, c)| format!("{n} ({c})")).collect();
        bail!(
            "the DataFlash log has no IMU messages (needed for gyro and accelerometer); its messages: {}",
            if names.is_empty() {
                "none".to_string()
            } else {
                names.join(", ")
            }
        );
    }
    let mut notes = Vec::new();
    if msgs.whole_end < bytes.len() {
        notes.push(format!(
            "DataFlash log truncated: the file ends inside a message; read up to its last whole message, which ends at byte {} of {}",
            msgs.whole_end,
            bytes.len()
        ));
    }

    // IMU instance 0, strictly increasing times.
    let mut imu_t_us = Vec::new();
    let mut gyr = Vec::new();
    let mut acc = Vec::new();
    let mut dropped = 0usize;
    for e in msgs.entries.iter().filter(|e| e.name == "IMU" && instance0(e, "I")) {
        let t = time_us(e)?;
        let (g, a) = (vec3(e, ["GyrX", "GyrY", "GyrZ"])?, vec3(e, ["AccX", "AccY", "AccZ"])?);
        if imu_t_us.last().is_some_and(|&l| t <= l) {
            dropped += 1;
            continue;
        }
        imu_t_us.push(t);
        gyr.push(g);
        acc.push(a);
    }
    if imu_t_us.len() < 2 {
        bail!(
            "the DataFlash log has {} IMU samples of instance 0, fewer than two",
            imu_t_us.len()
        );
    }
    if dropped > 0 {
        notes.push(format!("{dropped} IMU messages with a non-increasing TimeUS dropped"));
    }
    let t0 = imu_t_us[0];
    let rel = |t: f64| (t - t0) * 1e-6;
    let t_s: Vec<f64> = imu_t_us.iter().map(|&t| rel(t)).collect();
    notes.push(format!(
        "times from IMU.TimeUS, t = 0 at the first IMU sample ({:.6} s since boot); FRD / NED as ArduPilot logs them, not rotated",
        t0 * 1e-6
    ));

    // Magnetometer instance 0, held.
    let mut mag_t = Vec::new();
    let mut mag = Vec::new();
    for e in msgs.entries.iter().filter(|e| e.name == "MAG" && instance0(e, "I")) {
        let (t, m) = (rel(time_us(e)?), vec3(e, ["MagX", "MagY", "MagZ"])?);
        if mag_t.last().is_some_and(|&l| t <= l) || !m.iter().all(|x| x.is_finite()) || m.norm_squared() == 0.0 {
            continue;
        }
        mag_t.push(t);
        mag.push(m);
    }
    let held = hold_latest(&mag_t, &mag, &t_s);
    notes.push(if mag.is_empty() {
        "no MAG messages in the log: heading is gyro-only".into()
    } else {
        "magnetometer from MAG instance 0 (mGauss), latest sample held at each IMU time".into()
    });

    // Reference: ATT, else XKQ core 0.
    let (ref_name, ref_t, ref_q) = reference(&msgs.entries, rel)?;
    let reference = resample_reference(&ref_t, &ref_q, &t_s);
    let reference_kind = match ref_name {
        Some(what) => {
            notes.push(format!("reference = {what}, slerped onto the IMU times"));
            ReferenceKind::OnboardEstimate(format!(
                "{what} is ArduPilot's own estimate, not ground truth: the RMSE measures agreement with ArduPilot"
            ))
        }
        None => {
            notes.push("no ATT or XKQ messages in the log: no reference".into());
            ReferenceKind::None
        }
    };

    let dt = steps_from_times(&t_s);
    let samples: Vec<ImuSample<f64>> = (0..t_s.len())
        .map(|k| {
            let s = ImuSample::new(dt[k], gyr[k], acc[k]);
            match held[k] {
                Some(m) => s.with_mag(MagReading::Mag3(m)),
                None => s,
            }
        })
        .collect();
    let has_mag = every_sample_has_mag(&samples);
    Ok(Recording {
        source: name.to_path_buf(),
        format: Format::Dataflash,
        frame: Frame::Ned,
        t_s,
        samples,
        reference,
        movement: None,
        has_mag,
        has_pwm: false,
        reference_kind,
        reference_std: 0.0,
        notes,
    })
}

/// What the reference is (`None`: the log has neither ATT nor XKQ), its times (s, relative) and
/// attitudes (body FRD to NED).
type Reference = (Option<String>, Vec<f64>, Vec<Option<UnitQuaternion<f64>>>);

fn reference(entries: &[Entry], rel: impl Fn(f64) -> f64) -> Result<Reference> {
    let push = |t: &mut Vec<f64>, q: &mut Vec<Option<UnitQuaternion<f64>>>, tt: f64, qq| {
        if t.last().is_none_or(|&l| tt > l) {
            t.push(tt);
            q.push(qq);
        }
    };
    let (mut t, mut q) = (Vec::new(), Vec::new());
    for e in entries.iter().filter(|e| e.name == "ATT") {
        let deg = [field(e, "Roll")?, field(e, "Pitch")?, field(e, "Yaw")?];
        let att = deg.iter().all(|a| a.is_finite()).then(|| {
            quaternion_from_euler(&Euler {
                roll: deg[0].to_radians(),
                pitch: deg[1].to_radians(),
                yaw: deg[2].to_radians(),
            })
        });
        push(&mut t, &mut q, rel(time_us(e)?), att);
    }
    if !t.is_empty() {
        return Ok((Some("ATT (Roll, Pitch, Yaw, ≈10 Hz)".into()), t, q));
    }
    for e in entries.iter().filter(|e| e.name == "XKQ" && instance0(e, "C")) {
        let c = [field(e, "Q1")?, field(e, "Q2")?, field(e, "Q3")?, field(e, "Q4")?];
        push(
            &mut t,
            &mut q,
            rel(time_us(e)?),
            reference_quaternion(c[0], c[1], c[2], c[3]),
        );
    }
    if !t.is_empty() {
        return Ok((Some("XKQ core 0 (EKF3's quaternion)".into()), t, q));
    }
    Ok((None, t, q))
}
