//! The comma-separated layout every `_std.csv` file uses, columns found by header name:
//!
//! ```text
//! t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z[,mag_x,mag_y,mag_z][,quat_w,quat_x,quat_y,quat_z][,movement][,pwm_1..pwm_4]
//! ```
//!
//! `t_s` s (strictly increasing), gyro rad/s, accelerometer m/s² (specific force), magnetometer any
//! unit, quaternion body-to-world scalar first (`nan` = no reference), movement 0/1, PWM µs.
//! Columns may come in any order; unknown columns are ignored. In [`Frame::Enu`] the vectors and
//! the reference are converted as in [`super::frames`].

use super::frames::{RawSample, to_project_convention};
use super::{Format, Frame, Recording, ReferenceKind, reference_quaternion, steps_from_times};
use anyhow::{Context, Result, bail};
use nalgebra::Vector3;
use std::path::Path;

const REQUIRED: [&str; 7] = ["t_s", "gyr_x", "gyr_y", "gyr_z", "acc_x", "acc_y", "acc_z"];
const MAG: [&str; 3] = ["mag_x", "mag_y", "mag_z"];
const QUAT: [&str; 4] = ["quat_w", "quat_x", "quat_y", "quat_z"];
const PWM: [&str; 4] = ["pwm_1", "pwm_2", "pwm_3", "pwm_4"];

/// Where a group of columns is in the header: all of them, or none.
fn group<const N: usize>(header: &[&str], names: [&str; N], required: bool) -> Result<Option<[usize; N]>> {
    let found: Vec<Option<usize>> = names.iter().map(|n| header.iter().position(|h| h == n)).collect();
    if found.iter().all(Option::is_some) {
        let mut idx = [0; N];
        for (i, f) in found.iter().enumerate() {
            idx[i] = f.unwrap_or_default();
        }
        return Ok(Some(idx));
    }
    let missing: Vec<&str> = names
        .iter()
        .zip(&found)
        .filter(|(_, f)| f.is_none())
        .map(|(n, _)| *n)
        .collect();
    if required || found.iter().any(Option::is_some) {
        bail!(
            "line 1: header lacks column(s) {} (it has: {})",
            missing.join(", "),
            header.join(",")
        );
    }
    Ok(None)
}

/// Read a `_std.csv` file written in `frame`.
pub fn read(path: &Path, frame: Frame) -> Result<Recording> {
    let bytes = std::fs::read(path).with_context(|| format!("cannot read {}", path.display()))?;
    let text = String::from_utf8(bytes).map_err(|e| {
        let line = 1 + e.as_bytes()[..e.utf8_error().valid_up_to()]
            .iter()
            .filter(|&&b| b == b'\n')
            .count();
        anyhow::anyhow!("line {line}: not UTF-8 text")
    })?;
    parse(&text, frame, path)
}

/// Parse the text of a `_std.csv` file (`path` only names it in the result).
pub fn parse(text: &str, frame: Frame, path: &Path) -> Result<Recording> {
    let mut lines = text.lines().enumerate();
    let Some((_, header_line)) = lines.next() else {
        bail!("line 1: empty file, expected a header starting with t_s");
    };
    let header: Vec<&str> = header_line.trim_end_matches('\r').split(',').map(str::trim).collect();
    let base = group(&header, REQUIRED, true)?.unwrap_or_default();
    let mag = group(&header, MAG, false)?;
    let quat = group(&header, QUAT, false)?;
    let pwm = group(&header, PWM, false)?;
    let movement = header.iter().position(|h| *h == "movement");
    let width = header.len();

    let mut t_s = Vec::new();
    let mut raw = Vec::new();
    let mut reference = Vec::new();
    let mut moving = Vec::new();
    let mut fields: Vec<&str> = Vec::with_capacity(width);
    for (i, line) in lines {
        let line_no = i + 1;
        let line = line.trim_end_matches('\r');
        if line.trim().is_empty() {
            continue;
        }
        fields.clear();
        fields.extend(line.split(','));
        if fields.len() != width {
            let col = fields.len().min(width) + 1;
            if fields.len() < width {
                bail!(
                    "line {line_no}, column {col} ({}): missing field (header has {width} columns, the line {})",
                    header[col - 1],
                    fields.len()
                );
            }
            bail!(
                "line {line_no}, column {col}: extra field (header has {width} columns, the line {})",
                fields.len()
            );
        }
        let num = |j: usize| -> Result<f64> {
            let s = fields[j].trim();
            s.parse::<f64>()
                .map_err(|_| anyhow::anyhow!("line {line_no}, column {} ({}): not a number: {s:?}", j + 1, header[j]))
        };
        let t = num(base[0])?;
        if !t.is_finite() {
            bail!("line {line_no}, column {} (t_s): time is not finite", base[0] + 1);
        }
        if let Some(&prev) = t_s.last()
            && t <= prev
        {
            bail!(
                "line {line_no}, column {} (t_s): time {t} does not increase (previous {prev})",
                base[0] + 1
            );
        }
        t_s.push(t);
        let v3 = |idx: &[usize]| -> Result<Vector3<f64>> { Ok(Vector3::new(num(idx[0])?, num(idx[1])?, num(idx[2])?)) };
        let gyr = v3(&base[1..4])?;
        let acc = v3(&base[4..7])?;
        let m = mag.map(|idx| v3(&idx)).transpose()?;
        let p = pwm
            .map(|idx| -> Result<[f64; 4]> { Ok([num(idx[0])?, num(idx[1])?, num(idx[2])?, num(idx[3])?]) })
            .transpose()?;
        raw.push(RawSample {
            gyr,
            acc,
            mag: m,
            pwm: p,
        });
        if let Some(q) = quat {
            reference.push(reference_quaternion(num(q[0])?, num(q[1])?, num(q[2])?, num(q[3])?));
        } else {
            reference.push(None);
        }
        if let Some(j) = movement {
            moving.push(num(j)? > 0.5);
        }
    }
    if t_s.is_empty() {
        bail!("line 2: no data rows after the header");
    }
    let dt = steps_from_times(&t_s);
    let (samples, note) = to_project_convention(frame, &raw, &dt, &mut reference);
    let notes = note.into_iter().collect();
    let beside_ulog = path
        .with_extension("")
        .to_str()
        .and_then(|s| s.strip_suffix("_std"))
        .is_some_and(|stem| Path::new(&format!("{stem}.ulg")).is_file());
    let reference_kind = if quat.is_none() {
        ReferenceKind::None
    } else if beside_ulog {
        ReferenceKind::OnboardEstimate(
            "the reference is the on-board estimate of the ULog beside the file, not ground truth".into(),
        )
    } else {
        ReferenceKind::GroundTruth
    };
    Ok(Recording {
        source: path.to_path_buf(),
        format: Format::Csv,
        frame,
        t_s,
        samples,
        reference,
        movement: movement.map(|_| moving),
        has_mag: mag.is_some(),
        has_pwm: pwm.is_some(),
        reference_kind,
        notes,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use hoverlab_flight::MagReading;

    fn parse_str(s: &str) -> Result<Recording> {
        parse(s, Frame::Ned, Path::new("test.csv"))
    }

    #[test]
    fn columns_are_found_by_name_in_any_order() {
        let r =
            parse_str("acc_x,acc_y,acc_z,t_s,gyr_x,gyr_y,gyr_z,extra\n0,0,-9.8,0.0,1,2,3,x\n0,0,-9.8,0.01,1,2,3,y\n")
                .unwrap();
        assert_eq!(r.len(), 2);
        assert_eq!(r.samples[1].gyr_body, Vector3::new(1.0, 2.0, 3.0));
        assert!((r.samples[0].dt - 0.01).abs() < 1e-12);
        assert!(!r.has_mag && r.movement.is_none() && r.reference.iter().all(Option::is_none));
    }

    #[test]
    fn errors_name_line_and_column() {
        let head = "t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z\n";
        let e = parse_str(&format!("{head}0,0,0,0,0,0,-9.8\n0.01,0,0,abc,0,0,-9.8\n"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 3, column 4 (gyr_z)"), "{e}");
        let e = parse_str(&format!("{head}0,0,0,0,0,0\n")).unwrap_err().to_string();
        assert!(e.contains("line 2, column 7 (acc_z)"), "{e}");
        let e = parse_str(&format!("{head}0,0,0,0,0,0,1\n0,0,0,0,0,0,1\n"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 3, column 1 (t_s)"), "{e}");
        let e = parse_str("t_s,gyr_x,gyr_y,acc_x,acc_y,acc_z\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("gyr_z"), "{e}");
        let e = parse_str("t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z,quat_w\n0,0,0,0,0,0,1,1\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("quat_x"), "{e}");
    }

    #[test]
    fn enu_input_is_converted_and_nan_references_kept_as_none() {
        let text = "t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z,mag_x,mag_y,mag_z,quat_w,quat_x,quat_y,quat_z,movement\n\
                    0,0.1,0.2,0.3,0,0,9.8,0,15,-40,nan,nan,nan,nan,0\n\
                    0.0035,0.1,0.2,0.3,0,0,9.8,0,15,-40,1,0,0,0,1\n";
        let r = parse(text, Frame::Enu, Path::new("b.csv")).unwrap();
        assert_eq!(r.samples[0].gyr_body, Vector3::new(0.1, -0.2, -0.3));
        assert_eq!(r.samples[0].acc_body, Vector3::new(0.0, 0.0, -9.8));
        assert_eq!(r.reference[0], None);
        let q = r.reference[1].unwrap();
        // Level sensor facing east (sensor y = north = magnetic field direction).
        let f_ned = q * r.samples[1].acc_body;
        assert!((f_ned - Vector3::new(0.0, 0.0, -9.8)).norm() < 1e-9);
        let MagReading::Mag3(m) = r.samples[1].mag else {
            panic!()
        };
        let m_ned = q * m;
        assert!(m_ned.x > 14.9 && m_ned.y.abs() < 1e-9 && m_ned.z > 39.9, "{m_ned}");
        assert_eq!(r.movement, Some(vec![false, true]));
    }
}
