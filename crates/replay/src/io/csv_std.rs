//! The comma-separated layout every `_std.csv` file uses, columns found by header name:
//!
//! ```text
//! t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z[,mag_x,mag_y,mag_z][,quat_w,quat_x,quat_y,quat_z][,movement][,pwm_1..pwm_4]
//! ```
//!
//! `t_s` s (strictly increasing), gyro rad/s, accelerometer m/s² (specific force), magnetometer any
//! unit, quaternion body-to-world scalar first (`nan` = no reference), movement 0/1, PWM µs.
//! Columns may come in any order; unknown columns are ignored. Read with the `csv` crate: a UTF-8
//! byte-order mark, quoted headers and fields, and CRLF line ends are read as the plain file. In [`Frame::Enu`] the vectors and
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
fn group<const N: usize>(header: &[String], names: [&str; N], required: bool) -> Result<Option<[usize; N]>> {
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
    parse_bytes(&bytes, frame, path)
}

/// Parse the text of a `_std.csv` file (`path` only names it in the result).
pub fn parse(text: &str, frame: Frame, path: &Path) -> Result<Recording> {
    parse_bytes(text.as_bytes(), frame, path)
}

/// The line a `csv` error is on, and what it says.
fn csv_error(e: &csv::Error, bytes: &[u8]) -> anyhow::Error {
    let mut offset = e.position().map_or(0, |p| p.byte() as usize).min(bytes.len());
    while offset < bytes.len() && matches!(bytes[offset], b'\r' | b'\n') {
        offset += 1;
    }
    let line = 1 + bytes[..offset].iter().filter(|&&b| b == b'\n').count();
    match e.kind() {
        csv::ErrorKind::Utf8 { .. } => anyhow::anyhow!("line {line}: not UTF-8 text"),
        _ => anyhow::anyhow!("line {line}: {e}"),
    }
}

/// Parse the bytes of a `_std.csv` file, through the `csv` crate: a UTF-8 byte-order mark, quoted
/// fields and headers (R's `write.csv`, Python's `QUOTE_ALL`), and CRLF or LF line ends are all
/// read as the plain file; blank lines are skipped. (`path` only names it in the result.)
pub fn parse_bytes(bytes: &[u8], frame: Frame, path: &Path) -> Result<Recording> {
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .trim(csv::Trim::All)
        .from_reader(bytes);
    let mut record = csv::StringRecord::new();
    let header: Vec<String> = loop {
        match reader.read_record(&mut record) {
            Ok(false) => bail!("line 1: empty file, expected a header starting with t_s"),
            Ok(true) if record.iter().all(str::is_empty) => continue,
            Ok(true) => break record.iter().map(str::to_string).collect(),
            Err(e) => return Err(csv_error(&e, bytes)),
        }
    };
    let base = group(&header, REQUIRED, true)?.unwrap_or_default();
    let mag = group(&header, MAG, false)?;
    let quat = group(&header, QUAT, false)?;
    let pwm = group(&header, PWM, false)?;
    let movement = header.iter().position(|h| h == "movement");
    let width = header.len();
    // A column named twice: the first is read, and a warning names both.
    let mut duplicates = Vec::new();
    for (j, h) in header.iter().enumerate() {
        if let Some(first) = header[..j].iter().position(|x| x == h && !h.is_empty()) {
            duplicates.push(format!(
                "warning: line 1: column {} ({h}) repeats column {}: column {} is read, column {} ignored",
                j + 1,
                first + 1,
                first + 1,
                j + 1
            ));
        }
    }

    let mut t_s = Vec::new();
    let mut raw = Vec::new();
    let mut reference = Vec::new();
    let mut moving = Vec::new();
    let (mut line_no, mut counted) = (1usize, 0usize);
    loop {
        match reader.read_record(&mut record) {
            Ok(false) => break,
            Ok(true) => {}
            Err(e) => return Err(csv_error(&e, bytes)),
        }
        // The line the record starts on, counted from its byte offset.
        let mut offset = record.position().map_or(0, |p| p.byte() as usize).min(bytes.len());
        // (After a CRLF the reported start can be the LF: a record never starts with one.)
        while offset < bytes.len() && matches!(bytes[offset], b'\r' | b'\n') {
            offset += 1;
        }
        line_no += bytes[counted..offset].iter().filter(|&&b| b == b'\n').count();
        counted = offset;
        if record.iter().all(str::is_empty) {
            continue;
        }
        let fields = &record;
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
            let s = &fields[j];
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
    let notes = note.into_iter().chain(duplicates).collect();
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
        reference_std: 0.0,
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

    /// The committed BROAD excerpt, as written.
    fn excerpt() -> String {
        let p = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("tests/data/broad/07_undisturbed_fast_rotation_B_excerpt_std.csv");
        std::fs::read_to_string(p).unwrap()
    }

    fn same(a: &Recording, b: &Recording) {
        assert_eq!(a.t_s, b.t_s);
        assert_eq!(a.samples, b.samples);
        assert_eq!(a.reference, b.reference);
        assert_eq!(a.movement, b.movement);
        assert_eq!((a.has_mag, a.has_pwm, &a.notes), (b.has_mag, b.has_pwm, &b.notes));
    }

    #[test]
    fn bom_quoted_header_quoted_fields_and_crlf_read_as_the_plain_file() {
        let plain_text = excerpt();
        assert!(!plain_text.contains('\r') && !plain_text.contains('"'));
        let plain = parse(&plain_text, Frame::Enu, Path::new("a.csv")).unwrap();
        assert_eq!(plain.len(), 6286);
        let mut lines: Vec<String> = plain_text.lines().map(str::to_string).collect();
        let quote = |l: &str| l.split(',').map(|f| format!("\"{f}\"")).collect::<Vec<_>>().join(",");
        // A UTF-8 byte-order mark (Excel, PowerShell).
        let bom = format!("\u{feff}{plain_text}");
        // A quoted header (R's write.csv quotes the names).
        let mut q = lines.clone();
        q[0] = quote(&q[0]);
        let quoted_header = q.join("\n") + "\n";
        // Every field quoted (Python's csv.QUOTE_ALL), with CRLF line ends (Python's default).
        let quote_all: String = lines.iter().map(|l| quote(l) + "\r\n").collect();
        // CRLF only.
        let crlf: String = lines.iter().map(|l| format!("{l}\r\n")).collect();
        // All at once, and a blank line at the end.
        lines[0] = quote(&lines[0]);
        let all = format!("\u{feff}{}\r\n\r\n", lines.join("\r\n"));
        for (what, text) in [
            ("BOM", bom),
            ("quoted header", quoted_header),
            ("QUOTE_ALL + CRLF", quote_all),
            ("CRLF", crlf),
            ("all", all),
        ] {
            let r = parse(&text, Frame::Enu, Path::new("a.csv")).unwrap_or_else(|e| panic!("{what}: {e:#}"));
            same(&plain, &r);
        }
    }

    #[test]
    fn the_format_is_detected_through_a_bom_and_quotes() {
        for head in ["\u{feff}t_s,gyr_x", "\"t_s\",\"gyr_x\"", "t_s,gyr_x"] {
            assert_eq!(
                super::super::format_of(head.as_bytes(), ""),
                Some(Format::Csv),
                "{head}"
            );
        }
        assert_eq!(
            super::super::format_of(b"\xEF\xBB\xBFTime (s);Vicon", ""),
            Some(Format::Repoimu)
        );
        assert_eq!(super::super::format_of(b"hello", ""), None);
    }

    #[test]
    fn a_bad_field_in_a_quoted_crlf_file_names_its_line() {
        let text = "\"t_s\",\"gyr_x\",\"gyr_y\",\"gyr_z\",\"acc_x\",\"acc_y\",\"acc_z\"\r\n0,0,0,0,0,0,1\r\n\"0.01\",0,\"x\",0,0,0,1\r\n";
        let e = parse_str(text).unwrap_err().to_string();
        assert!(e.contains("line 3, column 3 (gyr_y): not a number"), "{e}");
        let e = parse_str("t_s,gyr_x\n\u{fffd}").unwrap_err().to_string();
        assert!(e.contains("line 1"), "{e}");
        let bad_utf8 = b"t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z\n0,0,0,0,0,0,1\n0.01,\xff,0,0,0,0,1\n";
        let e = parse_bytes(bad_utf8, Frame::Ned, Path::new("b.csv"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 3") && e.contains("UTF-8"), "{e}");
    }
}
