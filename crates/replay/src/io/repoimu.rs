//! RepoIMU's original T-stick CSV (Szczęsna et al., ICCVG 2016).
//!
//! Separator `;`, two header lines (`Time (s);Vicon Orientation;;;;IMU Acceleration;…` and
//! `;W;X;Y;Z;X;Y;Z;…`), then rows of 15 fields (the last one empty):
//! `t ; q_w q_x q_y q_z ; acc_xyz ; gyr_xyz ; mag_xyz`. Numbers may carry 3-digit exponents
//! (`1.6232e-035`). The sensor frame is z-up and converted like BROAD's ([`super::frames`]).
//!
//! The reference starts at identity while the sensor is tilted ≈ 1.6° at the start, and the
//! Vicon x axis is not north. The reader aligns the reference to the NED frame the sensors
//! see, with `q_NS = q_NW ⊗ q_ref ⊗ q_BS`: over the rest at the start (the longest prefix of the
//! first [`REST_MAX_S`] with `|gyr| <` [`REST_GYR_MAX`]) it takes the TRIAD attitude `q_NS` of
//! the mean accelerometer and magnetometer and the mean reference; the heading part of
//! `q_NS ⊗ q_ref⁻¹` is the world rotation `q_NW` (Vicon x is arbitrary, its z vertical), and the
//! remaining constant tilt `q_BS` is the sensor's misalignment against the Vicon body frame
//! (which Vicon set equal to the world at the start). Both go into the recording's notes.
//!
//! Why the tilt goes on the body side: the rest alone cannot tell a tilted world from a tilted
//! sensor, but during the motion they differ, and with the tilt on the body side every
//! estimator's inclination RMSE on Test04_Trial1 halves (mekf 4.09° → 2.17°, all eight alike)
//! while Test08_Trial1 is unchanged (0.90°); with it on the world side (a Vicon world tilted
//! 1.6°), Test04 shows a constant +2.7° roll error in every estimator.

use super::frames::{enu_sensor_to_ned_body, mean_attitude, sensor_to_body};
use super::{Format, Frame, Recording, ReferenceKind, reference_quaternion, steps_from_times};
use anyhow::{Context, Result, bail};
use hoverlab_flight::{ImuSample, MagReading};
use nalgebra::{UnitQuaternion, Vector3};
use std::path::Path;

/// Longest rest phase looked at for the alignment (s).
pub const REST_MAX_S: f64 = 3.0;
/// Shortest rest phase accepted for the alignment (s).
pub const REST_MIN_S: f64 = 0.5;
/// A sample belongs to the rest while its gyro norm stays below this (rad/s).
pub const REST_GYR_MAX: f64 = 0.1;

/// Read a RepoIMU T-stick file and align its reference (see the module documentation).
pub fn read(path: &Path) -> Result<Recording> {
    let bytes = std::fs::read(path).with_context(|| format!("cannot read {}", path.display()))?;
    let text = String::from_utf8_lossy(&bytes);
    parse(&text, path)
}

/// Parse the text of a RepoIMU file (`path` only names it in the result).
pub fn parse(text: &str, path: &Path) -> Result<Recording> {
    let mut lines = text.lines().enumerate();
    match lines.next() {
        Some((_, l)) if l.starts_with("Time (s);") => {}
        _ => bail!("line 1: expected RepoIMU's header `Time (s);Vicon Orientation;…`"),
    }
    match lines.next() {
        Some((_, l)) if l.trim_end_matches('\r').trim_end_matches(';').split(';').count() >= 13 => {}
        _ => bail!("line 2: expected RepoIMU's second header line `;W;X;Y;Z;X;Y;Z;…`"),
    }
    let mut t_s = Vec::new();
    let mut raw = Vec::new();
    let mut reference = Vec::new();
    for (i, line) in lines {
        let line_no = i + 1;
        let line = line.trim_end_matches('\r');
        if line.trim().is_empty() {
            continue;
        }
        let fields: Vec<&str> = line.split(';').collect();
        let n = if fields.last() == Some(&"") {
            fields.len() - 1
        } else {
            fields.len()
        };
        if n != 14 {
            bail!(
                "line {line_no}, column {}: expected 14 fields, found {n}",
                n.min(14) + 1
            );
        }
        let mut v = [0.0; 14];
        for (j, f) in fields[..14].iter().enumerate() {
            v[j] = f
                .trim()
                .parse::<f64>()
                .map_err(|_| anyhow::anyhow!("line {line_no}, column {}: not a number: {f:?}", j + 1))?;
        }
        if !v[0].is_finite() || t_s.last().is_some_and(|&p| v[0] <= p) {
            bail!("line {line_no}, column 1: time {} is not finite and increasing", v[0]);
        }
        t_s.push(v[0]);
        reference.push(reference_quaternion(v[1], v[2], v[3], v[4]).map(|q| enu_sensor_to_ned_body(&q)));
        let acc = sensor_to_body(Vector3::new(v[5], v[6], v[7]));
        let gyr = sensor_to_body(Vector3::new(v[8], v[9], v[10]));
        let mag = sensor_to_body(Vector3::new(v[11], v[12], v[13]));
        raw.push((gyr, acc, mag));
    }
    if t_s.len() < 2 {
        bail!("no data rows");
    }
    let dt = steps_from_times(&t_s);
    let samples: Vec<ImuSample<f64>> = raw
        .iter()
        .zip(&dt)
        .map(|(&(g, a, m), &dt)| ImuSample::new(dt, g, a).with_mag(MagReading::Mag3(m)))
        .collect();
    let mut notes =
        vec!["converted from the z-up sensor frame to FRD (v_B = (x, -y, -z)); Vicon world z up → down".into()];
    let note = align_reference(&t_s, &samples, &mut reference)?;
    notes.push(note);
    Ok(Recording {
        source: path.to_path_buf(),
        format: Format::Repoimu,
        frame: Frame::Enu,
        t_s,
        samples,
        reference,
        movement: None,
        has_mag: true,
        has_pwm: false,
        reference_kind: ReferenceKind::GroundTruth,
        reference_std: 0.0,
        notes,
    })
}

/// Rotate the reference (body-to-Vicon world) into the NED frame of the sensors, from the rest
/// at the start. Returns a note saying what was done.
fn align_reference(
    t_s: &[f64],
    samples: &[ImuSample<f64>],
    reference: &mut [Option<UnitQuaternion<f64>>],
) -> Result<String> {
    // The rest starts at the first sample whose gyro, accelerometer and magnetometer are all
    // usable (finite and within the plausibility rule): NaN or corrupted first rows must not
    // make the offsets NaN. Within the rest, only usable samples enter the means.
    let usable = |s: &ImuSample<f64>| {
        let ok = |v: &Vector3<f64>, max: f64| v.iter().all(|x| x.is_finite() && x.abs() <= max);
        let mag_ok = matches!(s.mag, MagReading::Mag3(m) if m.iter().all(|x| x.is_finite()));
        ok(&s.gyr_body, crate::recording::MAX_GYRO_RAD_S) && ok(&s.acc_body, crate::recording::MAX_ACC_M_S2) && mag_ok
    };
    let start = samples.iter().position(usable).ok_or_else(|| {
        anyhow::anyhow!("cannot align the reference: no sample has a finite gyro, accelerometer and magnetometer")
    })?;
    let t0 = t_s[start];
    let rest_end = start
        + t_s[start..]
            .iter()
            .zip(&samples[start..])
            .position(|(&t, s)| t - t0 > REST_MAX_S || s.gyr_body.norm() >= REST_GYR_MAX)
            .unwrap_or(t_s.len() - start);
    let rest: Vec<&ImuSample<f64>> = samples[start..rest_end].iter().filter(|s| usable(s)).collect();
    let rest_s = if rest_end == start { 0.0 } else { t_s[rest_end - 1] - t0 };
    if rest_s < REST_MIN_S || rest.len() < 2 {
        bail!(
            "cannot align the reference: the {rest_s:.2} s from t = {t0} s (the first usable sample) are at rest (|gyr| < {REST_GYR_MAX} rad/s), need {REST_MIN_S} s"
        );
    }
    let n = rest.len() as f64;
    let acc = rest.iter().map(|s| s.acc_body).sum::<Vector3<f64>>() / n;
    let mag = rest
        .iter()
        .map(|s| match s.mag {
            MagReading::Mag3(m) => m,
            _ => Vector3::zeros(),
        })
        .sum::<Vector3<f64>>()
        / n;
    let q_sensors = hoverlab_flight::calibration::attitude_from_acc_mag(&acc, &MagReading::Mag3(mag))
        .map(|(q, _)| q)
        .filter(|q| q.coords.iter().all(|c| c.is_finite()))
        .ok_or_else(|| anyhow::anyhow!("cannot align the reference: no usable accelerometer in the rest phase"))?;
    let refs: Vec<UnitQuaternion<f64>> = reference[start..rest_end].iter().flatten().copied().collect();
    let q_ref = mean_attitude(&refs)
        .ok_or_else(|| anyhow::anyhow!("cannot align the reference: no reference in the rest phase"))?;
    // q_NS = q_NW ⊗ q_WB ⊗ q_BS with q_WB ≈ q_ref at rest: split the constant offset into a heading
    // about the vertical on the world side and the rest (the tilt) on the body side.
    let q_nw_full = q_sensors * q_ref.inverse();
    let q_nw = heading_part(&q_nw_full);
    let q_bs = q_ref.inverse() * q_nw.inverse() * q_sensors;
    for q in reference.iter_mut().flatten() {
        *q = q_nw * *q * q_bs;
    }
    let tilt = q_bs.angle();
    if !tilt.is_finite() || !q_nw.coords.iter().all(|c| c.is_finite()) {
        bail!("cannot align the reference: the offsets over the rest are not finite");
    }
    Ok(format!(
        "reference aligned to magnetic NED over the rest {:.2}–{:.2} s: heading offset {:.1}° (world), tilt offset {:.2}° (sensor vs Vicon body) removed",
        t0,
        t_s[rest_end - 1],
        heading_signed_deg(&q_nw),
        tilt.to_degrees()
    ))
}

/// The rotation about the vertical in `q` (its `w`, `z` components, normalized): BROAD's heading part.
fn heading_part(q: &UnitQuaternion<f64>) -> UnitQuaternion<f64> {
    UnitQuaternion::try_new(nalgebra::Quaternion::new(q.w, 0.0, 0.0, q.k), 1e-12)
        .unwrap_or_else(UnitQuaternion::identity)
}

/// The signed heading part (deg) of a world-frame rotation: `2·atan(z / w)`.
fn heading_signed_deg(q: &UnitQuaternion<f64>) -> f64 {
    let (w, z) = if q.w < 0.0 { (-q.w, -q.k) } else { (q.w, q.k) };
    (2.0 * z.atan2(w)).to_degrees()
}

#[cfg(test)]
mod tests {
    use super::*;

    const HEAD: &str = "Time (s);Vicon Orientation;;;;IMU Acceleration;;;IMU Gyroscope;;;IMU Magnetometer;;;\n;W;X;Y;Z;X;Y;Z;X;Y;Z;X;Y;Z;\n";

    /// A sensor at rest, level in the Vicon world, whose Vicon world is turned `yaw` from
    /// north-east-up, for 1 s.
    fn rest_file(vicon_yaw_deg: f64) -> String {
        // In ENU, a level sensor with its x axis at azimuth a sees the (north, dip) field.
        let a = vicon_yaw_deg.to_radians();
        let m_enu = Vector3::new(0.0, 0.4, -0.9);
        let q_es = UnitQuaternion::from_euler_angles(0.0, 0.0, a);
        let m_s = q_es.inverse() * m_enu;
        let mut s = HEAD.to_string();
        for k in 0..100 {
            s.push_str(&format!(
                "{};1;0;0;0;0;0;9.8e+000;0;0;0;{};{};{};\n",
                1.0 + k as f64 * 0.01,
                m_s.x,
                m_s.y,
                m_s.z
            ));
        }
        s
    }

    #[test]
    fn reads_three_digit_exponents_and_aligns_the_heading() {
        let r = parse(&rest_file(30.0), Path::new("TStick.csv")).unwrap();
        assert_eq!(r.len(), 100);
        // After the alignment the reference agrees with the sensors: gravity down, field north.
        let q = r.reference[50].unwrap();
        let f = q * r.samples[50].acc_body;
        assert!((f - Vector3::new(0.0, 0.0, -9.8)).norm() < 1e-9, "{f}");
        let MagReading::Mag3(m) = r.samples[50].mag else {
            panic!()
        };
        let m_ned = q * m;
        assert!(m_ned.y.abs() < 1e-9 && m_ned.x > 0.0, "{m_ned}");
        assert!(r.notes[1].contains("heading offset"), "{:?}", r.notes);
    }

    #[test]
    fn nan_first_rows_leave_the_offsets_finite() {
        // The first 30 rows' sensors NaN: the rest starts at the first usable row.
        let mut s = String::from(HEAD);
        for (k, line) in rest_file(30.0).lines().skip(2).enumerate() {
            let mut f: Vec<String> = line.split(';').map(String::from).collect();
            if k < 30 {
                for c in f.iter_mut().take(14).skip(5) {
                    *c = "NaN".into();
                }
            }
            s.push_str(&f.join(";"));
            s.push('\n');
        }
        let r = parse(&s, Path::new("TStick.csv")).unwrap();
        assert!(!r.notes[1].contains("NaN"), "{:?}", r.notes);
        let q = r.reference[50].unwrap();
        let f = q * r.samples[50].acc_body;
        assert!((f - Vector3::new(0.0, 0.0, -9.8)).norm() < 1e-9, "{f}");
        // All rows NaN: an error, not NaN offsets.
        let nan: String = s.lines().take(2).map(|l| format!("{l}\n")).collect::<String>()
            + &s.lines().skip(2).take(30).map(|l| format!("{l}\n")).collect::<String>();
        let e = parse(&nan, Path::new("TStick.csv")).unwrap_err().to_string();
        assert!(e.contains("cannot align the reference"), "{e}");
    }

    #[test]
    fn a_bad_number_names_line_and_column() {
        let mut s = rest_file(0.0);
        s.push_str("2.5;1;0;0;0;0;0;9.8;0;0;x;0;0;1;\n");
        let e = parse(&s, Path::new("t.csv")).unwrap_err().to_string();
        assert!(e.contains("line 103, column 11"), "{e}");
    }
}
