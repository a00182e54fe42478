//! ROS 2 bags in MCAP (the default rosbag2 storage since ROS 2 Iron), read with Foxglove's
//! `mcap` crate; the CDR payloads are decoded with the `cdr-encoding` crate (RustDDS's CDR) into
//! the message layouts below.
//!
//! | what | message type | fields used |
//! | --- | --- | --- |
//! | gyro, accelerometer | `sensor_msgs/msg/Imu` | `header`, `angular_velocity` (rad/s), `linear_acceleration` (m/s², specific force), `orientation` + `orientation_covariance` |
//! | magnetometer | `sensor_msgs/msg/MagneticField` | `header`, `magnetic_field` (T, read as µT) |
//! | reference | `geometry_msgs/msg/PoseStamped` or `nav_msgs/msg/Odometry` | `header`, `pose(.pose).orientation` |
//!
//! **Topics.** `--topic-imu`, `--topic-mag`, `--topic-ref` name them; a topic not named is found
//! by its message type when the bag has exactly one of that type (several: the error lists them and
//! asks for the flag). A bag without an IMU topic is refused with the topics it has. Without a
//! magnetometer topic the heading is gyro-only; without a reference topic the IMU's own
//! `orientation` is the reference when the driver fills it (`orientation_covariance[0] ≠ −1`,
//! REP 145), else there is none.
//!
//! **Frames (REP 103).** ROS writes body frames FLU (x forward, y left, z up) and world frames ENU;
//! the attitude is body-to-world. They are converted as BROAD's z-up files are
//! ([`super::frames`]: `v_B = (x, −y, −z)`, `q_NB = q_NE ⊗ q_ES ⊗ q_SB`). A bag whose IMU
//! `frame_id` ends in `_frd` (REP 103's suffix for FRD/NED frames, as PX4's ROS 2 bridge writes)
//! is taken as FRD/NED already and left unrotated. The reference is taken to be the pose of the
//! IMU's own frame (a motion-capture body misaligned with the IMU shows up as a constant offset).
//! The notes say which conversion was made and the `frame_id`s seen.
//!
//! **Time.** Sample times are the message header stamps (not the bag's receive times), relative to
//! the first IMU stamp; `dt` from their steps. IMU messages whose stamp does not increase are
//! dropped (counted in the notes). The latest magnetometer sample at or before each IMU stamp is
//! held; the reference is slerped onto the IMU stamps (missing outside its span).
//!
//! **Bad input.** A truncated or corrupted bag (the mcap crate checks the structure and the chunk
//! CRCs), a message that does not decode as its type, or a non-finite stamp is an error naming the
//! topic, never a panic or a partial result.

use super::frames::{RawSample, resample_reference, to_project_convention};
use super::{
    Format, Frame, Recording, ReferenceKind, every_sample_has_mag, hold_latest, reference_quaternion, steps_from_times,
};
use anyhow::{Context, Result, anyhow, bail};
use mcap::sans_io::{LinearReaderOptions, MessageReadEvent, MessageReader};
use nalgebra::{UnitQuaternion, Vector3};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::Path;

/// The topics to read; `None`: found by message type.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Topics {
    /// `--topic-imu`: a `sensor_msgs/msg/Imu` topic
    pub imu: Option<String>,
    /// `--topic-mag`: a `sensor_msgs/msg/MagneticField` topic
    pub mag: Option<String>,
    /// `--topic-ref`: a `geometry_msgs/msg/PoseStamped` or `nav_msgs/msg/Odometry` topic
    pub reference: Option<String>,
}

const IMU: &str = "sensor_msgs/msg/Imu";
const MAG: &str = "sensor_msgs/msg/MagneticField";
const POSE: &str = "geometry_msgs/msg/PoseStamped";
const ODOM: &str = "nav_msgs/msg/Odometry";

// The CDR layouts of the messages read (their leading fields; trailing fields are not read).

#[derive(Deserialize)]
struct Time {
    sec: i32,
    nanosec: u32,
}

#[derive(Deserialize)]
struct Header {
    stamp: Time,
    frame_id: String,
}

#[derive(Deserialize, Clone, Copy)]
struct Vec3 {
    x: f64,
    y: f64,
    z: f64,
}

#[derive(Deserialize, Clone, Copy)]
struct Quat {
    x: f64,
    y: f64,
    z: f64,
    w: f64,
}

#[derive(Deserialize)]
struct ImuMsg {
    header: Header,
    orientation: Quat,
    orientation_covariance: [f64; 9],
    angular_velocity: Vec3,
    _angular_velocity_covariance: [f64; 9],
    linear_acceleration: Vec3,
    _linear_acceleration_covariance: [f64; 9],
}

#[derive(Deserialize)]
struct MagMsg {
    header: Header,
    magnetic_field: Vec3,
}

#[derive(Deserialize)]
struct Pose {
    _position: Vec3,
    orientation: Quat,
}

#[derive(Deserialize)]
struct PoseStampedMsg {
    header: Header,
    pose: Pose,
}

#[derive(Deserialize)]
struct OdometryMsg {
    header: Header,
    _child_frame_id: String,
    /// `pose.pose` of `PoseWithCovariance` (its covariance follows and is not read)
    pose: Pose,
}

impl Vec3 {
    fn v(self) -> Vector3<f64> {
        Vector3::new(self.x, self.y, self.z)
    }
}

impl Quat {
    fn q(self) -> Option<UnitQuaternion<f64>> {
        reference_quaternion(self.w, self.x, self.y, self.z)
    }
}

/// Decode one CDR payload: a 4-byte encapsulation header (`00 01`: little-endian, `00 00`:
/// big-endian), then the message.
fn decode<T: for<'de> Deserialize<'de>>(data: &[u8]) -> Result<T> {
    if data.len() < 4 {
        bail!("{} bytes, shorter than the CDR encapsulation header", data.len());
    }
    let body = &data[4..];
    let r = match (data[0], data[1]) {
        (0, 1) => cdr_encoding::from_bytes::<T, byteorder::LittleEndian>(body),
        (0, 0) => cdr_encoding::from_bytes::<T, byteorder::BigEndian>(body),
        (a, b) => bail!("CDR encapsulation {a:02x} {b:02x} is not plain CDR (00 00 / 00 01)"),
    };
    Ok(r.map_err(|e| anyhow!("{e}"))?.0)
}

/// A header stamp in ns since the epoch.
fn stamp_ns(h: &Header) -> i64 {
    i64::from(h.stamp.sec) * 1_000_000_000 + i64::from(h.stamp.nanosec)
}

/// One channel of the bag: its type and raw messages (in file order).
struct Channel {
    schema: String,
    encoding: String,
    messages: Vec<Vec<u8>>,
}

/// The largest record (or decompressed chunk) read: 64 times the file, at least 256 MiB. The mcap
/// crate's `MessageStream` sets no such limit, and a corrupted chunk size then asks for petabytes
/// (an abort, not an error); its sans-io `MessageReader` takes the limit.
fn record_length_limit(file_len: usize) -> usize {
    file_len.saturating_mul(64).max(256 << 20)
}

/// The summary section, read by the sans-io reader with the file's size and the record length
/// limit; `None` when the file has none or it is unreadable (the linear read then decides).
fn read_summary(bytes: &[u8]) -> Option<mcap::Summary> {
    use mcap::sans_io::{SummaryReadEvent, SummaryReader, SummaryReaderOptions};
    let options = SummaryReaderOptions::default()
        .with_file_size(bytes.len() as u64)
        .with_record_length_limit(record_length_limit(bytes.len()));
    let mut reader = SummaryReader::new_with_options(options);
    let mut pos: usize = 0;
    while let Some(event) = reader.next_event() {
        match event.ok()? {
            SummaryReadEvent::ReadRequest(n) => {
                let rest = bytes.get(pos..).unwrap_or(&[]);
                let k = n.min(rest.len());
                reader.insert(k).copy_from_slice(&rest[..k]);
                reader.notify_read(k);
                pos += k;
            }
            SummaryReadEvent::SeekRequest(to) => {
                pos = match to {
                    std::io::SeekFrom::Start(p) => usize::try_from(p).ok()?,
                    std::io::SeekFrom::End(d) => usize::try_from(bytes.len() as i64 + d).ok()?,
                    std::io::SeekFrom::Current(d) => usize::try_from(pos as i64 + d).ok()?,
                };
                if pos > bytes.len() {
                    // a footer pointing past the file's end: the reader would ask for the same
                    // seek for ever if told it landed elsewhere (found by the mcap fuzz target)
                    return None;
                }
                reader.notify_seeked(pos as u64);
            }
        }
    }
    reader.finish()
}

/// Every channel's messages by topic. The mcap crate walks the records (decompressing chunks and
/// checking their CRCs before use); a structural error stops the read.
fn read_channels(bytes: &[u8]) -> Result<BTreeMap<String, Channel>> {
    let mut channels: BTreeMap<String, Channel> = BTreeMap::new();
    // Channels declared in the summary but without messages still count as topics of the bag.
    // (read with the record length limit: `mcap::Summary::read` sets none, and a corrupted length
    // in the summary section then asks for gigabytes, an abort rather than an error)
    if let Some(summary) = read_summary(bytes) {
        for c in summary.channels.values() {
            channels.entry(c.topic.clone()).or_insert_with(|| Channel {
                schema: c.schema.as_ref().map(|s| s.name.clone()).unwrap_or_default(),
                encoding: c.message_encoding.clone(),
                messages: Vec::new(),
            });
        }
    }
    if !bytes.starts_with(b"\x89MCAP0\r\n") {
        bail!("not an MCAP file (no MCAP magic bytes at its start)");
    }
    let options = LinearReaderOptions::default()
        .with_validate_chunk_crcs(true)
        .with_prevalidate_chunk_crcs(true)
        .with_record_length_limit(record_length_limit(bytes.len()));
    let mut reader = MessageReader::new_with_options(options);
    let mut rest = bytes;
    while let Some(event) = reader.next_event() {
        let m = match event.map_err(|e| anyhow!("MCAP is truncated or corrupted: {e}"))? {
            MessageReadEvent::ReadRequest(need) => {
                let n = need.min(rest.len());
                reader.insert(n).copy_from_slice(&rest[..n]);
                reader.notify_read(n);
                rest = &rest[n..];
                continue;
            }
            MessageReadEvent::Message(m) => m,
        };
        let c = channels.entry(m.channel.topic.clone()).or_insert_with(|| Channel {
            schema: m.channel.schema.as_ref().map(|s| s.name.clone()).unwrap_or_default(),
            encoding: m.channel.message_encoding.clone(),
            messages: Vec::new(),
        });
        c.messages.push(m.data.into_owned());
    }
    Ok(channels)
}

/// `topic (type, N messages), …` for the errors.
fn list_topics(channels: &BTreeMap<String, Channel>) -> String {
    if channels.is_empty() {
        return "none".into();
    }
    channels
        .iter()
        .map(|(t, c)| {
            format!(
                "{t} ({}, {} messages)",
                if c.schema.is_empty() { "no schema" } else { &c.schema },
                c.messages.len()
            )
        })
        .collect::<Vec<_>>()
        .join(", ")
}

/// The topic for one role: the one named (which must exist and have one of `types`), else the
/// only one of those types; `None` when there is none.
fn choose<'a>(
    channels: &'a BTreeMap<String, Channel>,
    named: Option<&str>,
    types: &[&str],
    flag: &str,
) -> Result<Option<(&'a str, &'a Channel)>> {
    if let Some(t) = named {
        let (k, c) = channels.get_key_value(t).ok_or_else(|| {
            anyhow!(
                "{flag} {t}: the bag has no such topic; its topics: {}",
                list_topics(channels)
            )
        })?;
        if !types.contains(&c.schema.as_str()) {
            bail!("{flag} {t}: its type is {}, not {}", c.schema, types.join(" or "));
        }
        return Ok(Some((k.as_str(), c)));
    }
    let found: Vec<(&String, &Channel)> = channels
        .iter()
        .filter(|(_, c)| types.contains(&c.schema.as_str()))
        .collect();
    match found.len() {
        0 => Ok(None),
        1 => Ok(Some((found[0].0.as_str(), found[0].1))),
        _ => bail!(
            "the bag has several {} topics ({}): choose one with {flag}",
            types.join(" / "),
            found.iter().map(|(t, _)| t.as_str()).collect::<Vec<_>>().join(", ")
        ),
    }
}

fn check_cdr(topic: &str, c: &Channel) -> Result<()> {
    if c.encoding != "cdr" {
        bail!(
            "topic {topic}: message encoding `{}`, not `cdr` (a ROS 2 bag)",
            c.encoding
        );
    }
    Ok(())
}

/// Stamped samples of one topic, in stamp order, non-increasing stamps dropped.
struct Series<T> {
    t_ns: Vec<i64>,
    values: Vec<T>,
    frame_ids: Vec<String>,
    dropped: usize,
}

fn series<M: for<'de> Deserialize<'de>, T>(
    topic: &str,
    c: &Channel,
    header: impl Fn(&M) -> &Header,
    value: impl Fn(&M) -> T,
) -> Result<Series<T>> {
    check_cdr(topic, c)?;
    let mut s = Series {
        t_ns: Vec::with_capacity(c.messages.len()),
        values: Vec::with_capacity(c.messages.len()),
        frame_ids: Vec::new(),
        dropped: 0,
    };
    for (i, data) in c.messages.iter().enumerate() {
        let m: M =
            decode(data).with_context(|| format!("topic {topic}: message {i} does not decode as {}", c.schema))?;
        let h = header(&m);
        let t = stamp_ns(h);
        if !s.frame_ids.contains(&h.frame_id) {
            s.frame_ids.push(h.frame_id.clone());
        }
        if s.t_ns.last().is_some_and(|&l| t <= l) {
            s.dropped += 1;
            continue;
        }
        s.t_ns.push(t);
        s.values.push(value(&m));
    }
    Ok(s)
}

/// What the IMU message carries besides its vectors.
struct ImuValue {
    gyr: Vector3<f64>,
    acc: Vector3<f64>,
    orientation: Option<UnitQuaternion<f64>>,
}

/// Read a ROS 2 bag in MCAP (see the module documentation).
pub fn read(path: &Path, topics: &Topics) -> Result<Recording> {
    let bytes = std::fs::read(path).with_context(|| format!("cannot read {}", path.display()))?;
    read_bytes(&bytes, path, topics)
}

/// Read a ROS 2 bag held in memory (`name` names it in the result).
pub fn read_bytes(bytes: &[u8], name: &Path, topics: &Topics) -> Result<Recording> {
    let channels = read_channels(bytes)?;
    let (imu_topic, imu_c) = choose(&channels, topics.imu.as_deref(), &[IMU], "--topic-imu")?.ok_or_else(|| {
        anyhow!(
            "the bag has no {IMU} topic (needed for gyro and accelerometer); its topics: {}",
            list_topics(&channels)
        )
    })?;
    let mag = choose(&channels, topics.mag.as_deref(), &[MAG], "--topic-mag")?;
    let reference = choose(&channels, topics.reference.as_deref(), &[POSE, ODOM], "--topic-ref")?;
    let mut notes = Vec::new();

    let imu = series(
        imu_topic,
        imu_c,
        |m: &ImuMsg| &m.header,
        |m: &ImuMsg| ImuValue {
            gyr: m.angular_velocity.v(),
            acc: m.linear_acceleration.v(),
            // REP 145: orientation_covariance[0] = -1 says the orientation is not provided.
            orientation: if m.orientation_covariance[0] < 0.0 {
                None
            } else {
                m.orientation.q()
            },
        },
    )?;
    if imu.t_ns.len() < 2 {
        bail!("topic {imu_topic}: {} IMU messages, fewer than two", imu.t_ns.len());
    }
    if imu.dropped > 0 {
        notes.push(format!(
            "{} messages of {imu_topic} with a non-increasing header stamp dropped",
            imu.dropped
        ));
    }
    let t0 = imu.t_ns[0];
    let rel = |t: i64| (t - t0) as f64 * 1e-9;
    let t_s: Vec<f64> = imu.t_ns.iter().map(|&t| rel(t)).collect();
    notes.push(format!(
        "times from the header stamps of {imu_topic} ({IMU}), t = 0 at its first stamp ({}.{:09} s)",
        t0.div_euclid(1_000_000_000),
        t0.rem_euclid(1_000_000_000)
    ));

    // Magnetometer: latest sample at or before each IMU stamp.
    let mut mag_frames = Vec::new();
    let held = match mag {
        Some((topic, c)) => {
            let s = series(
                topic,
                c,
                |m: &MagMsg| &m.header,
                |m: &MagMsg| m.magnetic_field.v() * 1e6,
            )?;
            notes.push(format!(
                "magnetometer from {topic} ({MAG}, tesla read as µT), latest sample held at each IMU time"
            ));
            mag_frames = s.frame_ids.clone();
            let mt: Vec<f64> = s.t_ns.iter().map(|&t| rel(t)).collect();
            hold_latest(&mt, &s.values, &t_s)
        }
        None => {
            notes.push(format!("no {MAG} topic in the bag: heading is gyro-only"));
            vec![None; t_s.len()]
        }
    };

    // Reference: the pose topic slerped onto the IMU times, else the IMU's own orientation.
    let mut ref_frames = Vec::new();
    let (mut reference_q, kind) = match reference {
        Some((topic, c)) => {
            let s = if c.schema == POSE {
                series(
                    topic,
                    c,
                    |m: &PoseStampedMsg| &m.header,
                    |m: &PoseStampedMsg| m.pose.orientation.q(),
                )?
            } else {
                series(
                    topic,
                    c,
                    |m: &OdometryMsg| &m.header,
                    |m: &OdometryMsg| m.pose.orientation.q(),
                )?
            };
            ref_frames = s.frame_ids.clone();
            let rt: Vec<f64> = s.t_ns.iter().map(|&t| rel(t)).collect();
            notes.push(format!(
                "reference = {topic} ({}), slerped onto the IMU times",
                c.schema
            ));
            let kind = if c.schema == POSE {
                ReferenceKind::OnboardEstimate(format!(
                    "{topic} ({POSE}): an external pose (motion capture or a ground-truth topic) or another estimator's; the RMSE measures agreement with it"
                ))
            } else {
                ReferenceKind::OnboardEstimate(format!(
                    "{topic} ({ODOM}): usually another estimator's output, not ground truth: the RMSE measures agreement with it"
                ))
            };
            (resample_reference(&rt, &s.values, &t_s), kind)
        }
        None => {
            let q: Vec<Option<UnitQuaternion<f64>>> = imu.values.iter().map(|v| v.orientation).collect();
            if q.iter().any(Option::is_some) {
                notes.push(format!(
                    "no {POSE} / {ODOM} topic: reference = the orientation field of {imu_topic} (the IMU driver's estimate)"
                ));
                (
                    q,
                    ReferenceKind::OnboardEstimate(format!(
                        "{imu_topic}.orientation is the IMU driver's own estimate, not ground truth: the RMSE measures agreement with it"
                    )),
                )
            } else {
                notes.push(format!(
                    "no {POSE} / {ODOM} topic and {imu_topic} provides no orientation: no reference"
                ));
                (vec![None; t_s.len()], ReferenceKind::None)
            }
        }
    };

    // Frames: FLU/ENU unless the IMU frame says FRD.
    let frd = imu.frame_ids.iter().all(|f| f.ends_with("_frd")) && !imu.frame_ids.is_empty();
    let frame = if frd { Frame::Ned } else { Frame::Enu };
    let raw: Vec<RawSample> = imu
        .values
        .iter()
        .zip(&held)
        .map(|(v, m)| RawSample {
            gyr: v.gyr,
            acc: v.acc,
            mag: *m,
            pwm: None,
        })
        .collect();
    let dt = steps_from_times(&t_s);
    let (samples, note) = to_project_convention(frame, &raw, &dt, &mut reference_q);
    let frames_seen = format!(
        "frame_id: IMU {:?}{}{}",
        imu.frame_ids,
        if mag_frames.is_empty() {
            String::new()
        } else {
            format!(", magnetometer {mag_frames:?}")
        },
        if ref_frames.is_empty() {
            String::new()
        } else {
            format!(", reference {ref_frames:?}")
        },
    );
    notes.push(match note {
        Some(n) => format!("ROS REP 103 frames (body FLU, world ENU) {n}; {frames_seen}"),
        None => format!("IMU frame_id ends in _frd: read as FRD / NED, not rotated; {frames_seen}"),
    });
    let has_mag = every_sample_has_mag(&samples);
    Ok(Recording {
        source: name.to_path_buf(),
        format: Format::Mcap,
        frame,
        t_s,
        samples,
        reference: reference_q,
        movement: None,
        has_mag,
        has_pwm: false,
        reference_kind: kind,
        reference_std: 0.0,
        notes,
    })
}
