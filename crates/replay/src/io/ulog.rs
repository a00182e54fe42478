//! PX4 ULog logs, read with the `px4-ulog` crate. Fields differ between PX4 versions, so every
//! field is looked up by name, and the error names the topic or field that is missing.
//!
//! | what | topic and fields |
//! | --- | --- |
//! | gyro, accelerometer | `sensor_combined`: `timestamp` (µs), `gyro_rad[0..3]`, `accelerometer_m_s2[0..3]`, `gyro_integral_dt` if present |
//! | magnetometer | `vehicle_magnetometer.magnetometer_ga[0..3]`, else `sensor_mag.{x,y,z}`, else `sensor_combined.magnetometer_ga[0..3]` (old logs, timestamp + `magnetometer_timestamp_relative`) |
//! | reference | `vehicle_attitude.q[0..4]` (w, x, y, z): **PX4's own estimate, not ground truth** |
//!
//! PX4 uses the project's convention (FRD, NED, body-to-NED quaternion, specific force), so the
//! data are not rotated. One sample per `sensor_combined` message; `dt` is `gyro_integral_dt`
//! (the gyro's integration interval) when the log has it, else the timestamp step. The latest
//! magnetometer sample at or before each IMU time is held (no reading before the first one). The
//! reference is slerped onto the IMU times; outside its time span it is missing (NaN).
//!
//! **Truncated logs.** A log that ends inside a record (the logger stopped mid-write: about 1 %
//! of field logs) is read up to its last whole record, and the recording's notes say how much was
//! recovered (samples, time span) and where the log stops (byte offset of the last whole record,
//! file size). It is told from a corrupted log by walking the record headers ([`end_of_records`]):
//! the unfinished last record must declare a size no larger than the records of its type before
//! it; a record size that points past the end of the file from the middle of the log, a malformed
//! record, or a broken header or definitions section is still an error, never a partial result.

use super::frames::resample_reference;
use super::{Format, Frame, Recording, ReferenceKind, every_sample_has_mag, hold_latest, steps_from_times};
use anyhow::{Result, anyhow, bail};
use hoverlab_flight::{ImuSample, MagReading};
use nalgebra::{UnitQuaternion, Vector3};
use px4_ulog::full_parser::{Completeness, MultiId, ParsedData, SomeVec};
use std::collections::HashMap;
use std::path::Path;

type Topic = HashMap<String, SomeVec>;

/// One field of a topic as `f64`.
fn to_f64(v: &SomeVec) -> Vec<f64> {
    match v {
        SomeVec::Int8(v) => v.iter().map(|&x| x as f64).collect(),
        SomeVec::UInt8(v) => v.iter().map(|&x| x as f64).collect(),
        SomeVec::Int16(v) => v.iter().map(|&x| x as f64).collect(),
        SomeVec::UInt16(v) => v.iter().map(|&x| x as f64).collect(),
        SomeVec::Int32(v) => v.iter().map(|&x| x as f64).collect(),
        SomeVec::UInt32(v) => v.iter().map(|&x| x as f64).collect(),
        SomeVec::Int64(v) => v.iter().map(|&x| x as f64).collect(),
        SomeVec::UInt64(v) => v.iter().map(|&x| x as f64).collect(),
        SomeVec::Float(v) => v.iter().map(|&x| x as f64).collect(),
        SomeVec::Double(v) => v.clone(),
        SomeVec::Bool(v) => v.iter().map(|&x| x as u8 as f64).collect(),
        SomeVec::Char(v) => v.iter().map(|&x| x as u32 as f64).collect(),
    }
}

fn is_integer(v: &SomeVec) -> bool {
    !matches!(v, SomeVec::Float(_) | SomeVec::Double(_))
}

/// A topic's first instance, or an error naming it.
fn topic<'a>(data: &'a ParsedData, name: &str, why: &str) -> Result<&'a Topic> {
    data.messages
        .get(name)
        .and_then(|inst| inst.get(&MultiId::new(0)).or_else(|| inst.values().next()))
        .ok_or_else(|| {
            let mut topics: Vec<&str> = data.messages.keys().map(String::as_str).collect();
            topics.sort();
            anyhow!("ULog has no topic `{name}` ({why}); its topics: {}", topics.join(", "))
        })
}

fn field(t: &Topic, topic: &str, name: &str) -> Result<Vec<f64>> {
    t.get(name).map(to_f64).ok_or_else(|| {
        let mut fields: Vec<&str> = t.keys().map(String::as_str).collect();
        fields.sort();
        anyhow!(
            "ULog topic `{topic}` has no field `{name}`; its fields: {}",
            fields.join(", ")
        )
    })
}

fn vec3(t: &Topic, topic: &str, names: [&str; 3]) -> Result<Vec<Vector3<f64>>> {
    let (x, y, z) = (
        field(t, topic, names[0])?,
        field(t, topic, names[1])?,
        field(t, topic, names[2])?,
    );
    Ok(x.iter()
        .zip(&y)
        .zip(&z)
        .map(|((&x, &y), &z)| Vector3::new(x, y, z))
        .collect())
}

/// Where the records of a ULog end, by walking their headers (16-byte file header, then records
/// of `u16 size, u8 type, size bytes`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RecordsEnd {
    /// the last record ends at the end of the file
    Whole,
    /// the file ends inside a record (or its header) that starts at `last_whole_end`; the records
    /// before it are whole
    Truncated {
        /// byte offset where the last whole record ends
        last_whole_end: usize,
    },
    /// a record declares a size the log cannot hold (larger than every record of its type before
    /// it and past the end of the file): the log is corrupted there
    Corrupted {
        /// byte offset of the record
        at: usize,
        /// the size it declares
        size: usize,
    },
}

/// Walk the record headers of a ULog held in `bytes` (see [`RecordsEnd`]).
pub fn end_of_records(bytes: &[u8]) -> RecordsEnd {
    let mut pos = 16usize.min(bytes.len());
    let mut largest = [0usize; 256];
    while pos < bytes.len() {
        if pos + 3 > bytes.len() {
            return RecordsEnd::Truncated { last_whole_end: pos };
        }
        let size = usize::from(u16::from_le_bytes([bytes[pos], bytes[pos + 1]]));
        let kind = usize::from(bytes[pos + 2]);
        let end = pos + 3 + size;
        if end > bytes.len() {
            if size > largest[kind] {
                return RecordsEnd::Corrupted { at: pos, size };
            }
            return RecordsEnd::Truncated { last_whole_end: pos };
        }
        largest[kind] = largest[kind].max(size);
        pos = end;
    }
    RecordsEnd::Whole
}

/// Check the records px4-ulog 0.6 indexes without a length check (it panics on them, found by
/// fuzzing): an `A` (add logged message) record needs its multi id and message id (3 bytes), a
/// `P` (parameter) record its key length byte and the key it announces. The first such record
/// is an error naming its byte offset. Records past the end of the file are left to
/// [`end_of_records`].
pub fn check_records(bytes: &[u8]) -> Result<()> {
    let mut pos = 16usize;
    while pos + 3 <= bytes.len() {
        let size = usize::from(u16::from_le_bytes([bytes[pos], bytes[pos + 1]]));
        let kind = bytes[pos + 2];
        let Some(data) = bytes.get(pos + 3..pos + 3 + size) else {
            return Ok(());
        };
        match kind {
            b'A' if data.len() < 3 => bail!(
                "ULog is corrupted: the add-logged-message record at byte {pos} holds {} bytes, fewer than the 3 of its ids",
                data.len()
            ),
            b'P' if data.is_empty() || data.len() < 1 + usize::from(data[0]) => bail!(
                "ULog is corrupted: the parameter record at byte {pos} holds {} bytes, too few for the key it announces",
                data.len()
            ),
            _ => {}
        }
        pos += 3 + size;
    }
    Ok(())
}

thread_local! {
    /// Set while this thread runs the ULog parser: its panics are reported as an error, not printed.
    static IN_PARSER: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

/// Run px4-ulog's parser so that a panic inside it (which it aims never to do) becomes one clean
/// error: a process-wide panic hook, installed once, stays quiet for panics on a thread inside
/// the parser and hands every other panic to the hook that was there before.
fn read_quietly(path: String) -> Result<px4_ulog::full_parser::ParsedData> {
    static INSTALL: std::sync::Once = std::sync::Once::new();
    INSTALL.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            if !IN_PARSER.with(|f| f.get()) {
                previous(info);
            }
        }));
    });
    IN_PARSER.with(|f| f.set(true));
    let parsed = std::panic::catch_unwind(move || px4_ulog::full_parser::read_file(&path));
    IN_PARSER.with(|f| f.set(false));
    parsed
        .map_err(|_| anyhow!("the ULog parser failed on this file (corrupted?)"))?
        .map_err(|e| anyhow!("not a readable ULog: {}", parser_reason(&e.to_string())))
}

/// px4-ulog wraps its parse error in an `io::Error` with Rust debug text
/// (`err: UlogParseError { error_type: …, description: "…" }`): only the description reaches users.
fn parser_reason(text: &str) -> String {
    text.split_once("description: \"")
        .and_then(|(_, rest)| rest.rsplit_once('"'))
        .map_or_else(|| text.to_string(), |(d, _)| d.replace("\\\"", "\""))
}

/// Parse the log: a complete one, or a truncated one up to its last whole record (with a note
/// saying where it stops); a malformed file is an error.
fn parse_file(path: &Path) -> Result<(ParsedData, Option<String>)> {
    let p = path.to_str().ok_or_else(|| anyhow!("path is not UTF-8"))?.to_string();
    let bytes = std::fs::read(path).map_err(|e| anyhow!("cannot read {}: {e}", path.display()))?;
    check_records(&bytes)?;
    let parsed = read_quietly(p)?;
    match &parsed.completeness {
        Completeness::Complete => Ok((parsed, None)),
        Completeness::Truncated => match end_of_records(&bytes) {
            RecordsEnd::Truncated { last_whole_end } => Ok((
                parsed,
                Some(format!(
                    "ULog truncated: the file ends inside a record; read up to its last whole record, which ends at byte {last_whole_end} of {}",
                    bytes.len()
                )),
            )),
            RecordsEnd::Corrupted { at, size } => bail!(
                "ULog is corrupted: the record at byte {at} declares {size} bytes, more than the file holds ({} bytes) and than any record of its type before it",
                bytes.len()
            ),
            RecordsEnd::Whole => {
                bail!("ULog is corrupted: the parser stopped inside a record, yet the records end with the file")
            }
        },
        Completeness::MalformedRecord(m) => bail!("ULog is corrupted: malformed record ({m})"),
    }
}

/// Read a PX4 ULog (see the module documentation).
pub fn read(path: &Path) -> Result<Recording> {
    let (data, truncated) = parse_file(path)?;
    let sc = topic(&data, "sensor_combined", "needed for gyro and accelerometer")?;
    let att = topic(&data, "vehicle_attitude", "needed for the reference attitude")?;
    let imu_t_us = field(sc, "sensor_combined", "timestamp")?;
    let gyr = vec3(sc, "sensor_combined", ["gyro_rad[0]", "gyro_rad[1]", "gyro_rad[2]"])?;
    let acc = vec3(
        sc,
        "sensor_combined",
        [
            "accelerometer_m_s2[0]",
            "accelerometer_m_s2[1]",
            "accelerometer_m_s2[2]",
        ],
    )?;
    let mut notes = Vec::new();

    // Keep strictly increasing IMU timestamps (a log may repeat one at a reset).
    let mut keep = Vec::with_capacity(imu_t_us.len());
    let mut last = f64::NEG_INFINITY;
    for (i, &t) in imu_t_us.iter().enumerate() {
        if t > last && t.is_finite() {
            keep.push(i);
            last = t;
        }
    }
    if keep.len() < imu_t_us.len() {
        notes.push(format!(
            "{} sensor_combined messages with non-increasing timestamps dropped",
            imu_t_us.len() - keep.len()
        ));
    }
    let t_s: Vec<f64> = keep.iter().map(|&i| imu_t_us[i] * 1e-6).collect();
    let mut dt = steps_from_times(&t_s);
    if let Some(idt) = sc.get("gyro_integral_dt") {
        let unit = if is_integer(idt) { 1e-6 } else { 1.0 };
        let idt = to_f64(idt);
        let mut used = 0;
        for (k, &i) in keep.iter().enumerate() {
            let d = idt[i] * unit;
            // Trust the integration interval when it is plausible against the timestamp step.
            if d.is_finite() && d > 0.0 && d < 3.0 * dt[k].max(1e-4) {
                dt[k] = d;
                used += 1;
            }
        }
        notes.push(format!(
            "dt from sensor_combined.gyro_integral_dt ({used} of {} samples), else from timestamps",
            keep.len()
        ));
    }

    let (mag_t_us, mag, mag_source) = magnetometer(&data, sc)?;
    notes.push(match &mag_source {
        Some(s) => format!("magnetometer from {s}, latest sample held at each IMU time"),
        None => "no magnetometer in the log: heading is gyro-only".into(),
    });

    let att_t_us = field(att, "vehicle_attitude", "timestamp")?;
    let q = [0, 1, 2, 3].map(|i| field(att, "vehicle_attitude", &format!("q[{i}]")));
    let [qw, qx, qy, qz] = q;
    let (qw, qx, qy, qz) = (qw?, qx?, qy?, qz?);
    let att_q: Vec<Option<UnitQuaternion<f64>>> = (0..att_t_us.len())
        .map(|i| super::reference_quaternion(qw[i], qx[i], qy[i], qz[i]))
        .collect();
    let att_t_s: Vec<f64> = att_t_us.iter().map(|t| t * 1e-6).collect();
    let reference = resample_reference(&att_t_s, &att_q, &t_s);
    notes.push("reference = vehicle_attitude (PX4's on-board estimate), slerped onto the IMU times".into());

    let kept_t_us: Vec<f64> = keep.iter().map(|&i| imu_t_us[i]).collect();
    let held = hold_latest(&mag_t_us, &mag, &kept_t_us);
    let samples: Vec<ImuSample<f64>> = keep
        .iter()
        .zip(&held)
        .enumerate()
        .map(|(k, (&i, m))| {
            let s = ImuSample::new(dt[k], gyr[i], acc[i]);
            match m {
                Some(m) => s.with_mag(MagReading::Mag3(*m)),
                None => s,
            }
        })
        .collect();
    if let Some(note) = truncated {
        let span = match (t_s.first(), t_s.last()) {
            (Some(a), Some(b)) => format!("t = {a:.3} … {b:.3} s"),
            _ => "no time span".into(),
        };
        notes.insert(
            0,
            format!(
                "{note}: recovered {} IMU samples ({span}), the log stops at the last of them",
                t_s.len()
            ),
        );
    }
    let has_mag = every_sample_has_mag(&samples);
    Ok(Recording {
        source: path.to_path_buf(),
        format: Format::Ulog,
        frame: Frame::Ned,
        t_s,
        samples,
        reference,
        movement: None,
        has_mag,
        has_pwm: false,
        reference_kind: ReferenceKind::OnboardEstimate(
            "vehicle_attitude is PX4's own on-board estimate, not ground truth: the RMSE measures agreement with PX4"
                .into(),
        ),
        reference_std: 0.0,
        notes,
    })
}

/// The magnetometer samples (time µs, body vector) and where they came from; in time order,
/// de-duplicated (the held values of `sensor_combined` repeat).
type MagSeries = (Vec<f64>, Vec<Vector3<f64>>, Option<String>);
fn magnetometer(data: &ParsedData, sc: &Topic) -> Result<MagSeries> {
    let (t, m, source) = if let Ok(vm) = topic(data, "vehicle_magnetometer", "") {
        let t = field(vm, "vehicle_magnetometer", "timestamp")?;
        let m = vec3(
            vm,
            "vehicle_magnetometer",
            ["magnetometer_ga[0]", "magnetometer_ga[1]", "magnetometer_ga[2]"],
        )?;
        (t, m, "vehicle_magnetometer")
    } else if let Ok(sm) = topic(data, "sensor_mag", "") {
        (
            field(sm, "sensor_mag", "timestamp")?,
            vec3(sm, "sensor_mag", ["x", "y", "z"])?,
            "sensor_mag",
        )
    } else if sc.contains_key("magnetometer_ga[0]") {
        let t = field(sc, "sensor_combined", "timestamp")?;
        let rel = sc.get("magnetometer_timestamp_relative").map(to_f64);
        let m = vec3(
            sc,
            "sensor_combined",
            ["magnetometer_ga[0]", "magnetometer_ga[1]", "magnetometer_ga[2]"],
        )?;
        // PX4 marks "no new sample" with a relative timestamp of INT32_MAX (RELATIVE_TIMESTAMP_INVALID).
        let t: Vec<f64> = match rel {
            Some(rel) => t
                .iter()
                .zip(&rel)
                .map(|(&t, &r)| if r.abs() < 2.0e9 { t + r } else { f64::NAN })
                .collect(),
            None => t,
        };
        (t, m, "sensor_combined.magnetometer_ga")
    } else {
        return Ok((Vec::new(), Vec::new(), None));
    };
    let mut ts = Vec::new();
    let mut ms = Vec::new();
    for (t, m) in t.into_iter().zip(m) {
        if !t.is_finite() || !m.iter().all(|x| x.is_finite()) || m.norm_squared() == 0.0 {
            continue;
        }
        if ts.last().is_some_and(|&l| t <= l) {
            continue;
        }
        ts.push(t);
        ms.push(m);
    }
    Ok((ts, ms, Some(source.to_string())))
}
