//! Time series recorded by a run: one typed [`Row`] per sensor sample, written
//! as CSV by the command line.

use std::fmt::Write as _;

/// One recorded sensor sample of a run: truth, commands, readings, reference and
/// every estimator's Euler angles. The CSV columns are derived from these fields
/// ([`Series::column_names`]), so a reader never looks a column up by a string it
/// could misspell.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Row {
    /// time from the end of calibration (s)
    pub t_s: f64,
    /// true position NED (m)
    pub pos_ned_m: [f64; 3],
    /// true velocity, body (m/s)
    pub vel_body_m_s: [f64; 3],
    /// true roll, pitch, yaw (deg)
    pub euler_deg: [f64; 3],
    /// true body rates (deg/s)
    pub omega_body_deg_s: [f64; 3],
    /// rotor speeds ω1..ω4 (rad/s)
    pub motor_omega_rad_s: [f64; 4],
    /// PWM reaching the motors (µs)
    pub pwm_us: [f64; 4],
    /// gyro reading (rad/s)
    pub gyr_body: [f64; 3],
    /// accelerometer reading, specific force (m/s²)
    pub acc_body: [f64; 3],
    /// magnetometer / compass reading (NaN where the sensor has no axis)
    pub mag: [f64; 3],
    /// range-finder height (m)
    pub range_height_m: f64,
    /// the range-finder sample was saturated
    pub range_saturated: bool,
    /// reference position NED (m)
    pub ref_pos_ned_m: [f64; 3],
    /// reference yaw (deg)
    pub ref_yaw_deg: f64,
    /// each estimator's roll, pitch, yaw (deg), in the order of [`Series::filters`]
    pub estimates_deg: Vec<[f64; 3]>,
}

/// A CSV column: its name and the field it reads.
type Column = (&'static str, fn(&Row) -> f64);

/// The fixed columns, in CSV order.
const FIXED: [Column; 36] = [
    ("t_s", |r| r.t_s),
    ("x_m", |r| r.pos_ned_m[0]),
    ("y_m", |r| r.pos_ned_m[1]),
    ("z_m", |r| r.pos_ned_m[2]),
    ("u_m_s", |r| r.vel_body_m_s[0]),
    ("v_m_s", |r| r.vel_body_m_s[1]),
    ("w_m_s", |r| r.vel_body_m_s[2]),
    ("roll_deg", |r| r.euler_deg[0]),
    ("pitch_deg", |r| r.euler_deg[1]),
    ("yaw_deg", |r| r.euler_deg[2]),
    ("p_deg_s", |r| r.omega_body_deg_s[0]),
    ("q_deg_s", |r| r.omega_body_deg_s[1]),
    ("r_deg_s", |r| r.omega_body_deg_s[2]),
    ("omega1_rad_s", |r| r.motor_omega_rad_s[0]),
    ("omega2_rad_s", |r| r.motor_omega_rad_s[1]),
    ("omega3_rad_s", |r| r.motor_omega_rad_s[2]),
    ("omega4_rad_s", |r| r.motor_omega_rad_s[3]),
    ("pwm_1", |r| r.pwm_us[0]),
    ("pwm_2", |r| r.pwm_us[1]),
    ("pwm_3", |r| r.pwm_us[2]),
    ("pwm_4", |r| r.pwm_us[3]),
    ("gyr_x", |r| r.gyr_body[0]),
    ("gyr_y", |r| r.gyr_body[1]),
    ("gyr_z", |r| r.gyr_body[2]),
    ("acc_x", |r| r.acc_body[0]),
    ("acc_y", |r| r.acc_body[1]),
    ("acc_z", |r| r.acc_body[2]),
    ("mag_x", |r| r.mag[0]),
    ("mag_y", |r| r.mag[1]),
    ("mag_z", |r| r.mag[2]),
    ("range_height_m", |r| r.range_height_m),
    ("range_saturated", |r| if r.range_saturated { 1.0 } else { 0.0 }),
    ("ref_x_m", |r| r.ref_pos_ned_m[0]),
    ("ref_y_m", |r| r.ref_pos_ned_m[1]),
    ("ref_z_m", |r| r.ref_pos_ned_m[2]),
    ("ref_yaw_deg", |r| r.ref_yaw_deg),
];

/// The rows of a run and the names of its estimators.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Series {
    /// estimator names, in the order of [`Row::estimates_deg`]
    pub filters: Vec<String>,
    /// one row per sensor sample
    pub rows: Vec<Row>,
}

impl Series {
    /// An empty series for these estimators.
    pub fn new(filters: Vec<String>) -> Series {
        Series {
            filters,
            rows: Vec::new(),
        }
    }

    /// One value per row.
    pub fn map(&self, f: impl Fn(&Row) -> f64) -> Vec<f64> {
        self.rows.iter().map(f).collect()
    }

    /// The times (s).
    pub fn t_s(&self) -> Vec<f64> {
        self.map(|r| r.t_s)
    }

    /// One estimator's angle (deg, axis 0 roll, 1 pitch, 2 yaw); `None` if it did not run.
    pub fn estimate_deg(&self, filter: &str, axis: usize) -> Option<Vec<f64>> {
        let i = self.filters.iter().position(|n| n == filter)?;
        Some(self.map(|r| r.estimates_deg[i][axis]))
    }

    /// The CSV column names.
    pub fn column_names(&self) -> Vec<String> {
        let mut n: Vec<String> = FIXED.iter().map(|(name, _)| name.to_string()).collect();
        for f in &self.filters {
            for a in ["roll_deg", "pitch_deg", "yaw_deg"] {
                n.push(format!("{f}_{a}"));
            }
        }
        n
    }

    /// One CSV column's values by its name (see [`Series::column_names`]); `None` for an unknown name.
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        if let Some((_, get)) = FIXED.iter().find(|(n, _)| *n == name) {
            return Some(self.map(get));
        }
        for (i, f) in self.filters.iter().enumerate() {
            for (axis, a) in ["roll_deg", "pitch_deg", "yaw_deg"].iter().enumerate() {
                if name.strip_prefix(f.as_str()).and_then(|r| r.strip_prefix('_')) == Some(a) {
                    return Some(self.map(|r| r.estimates_deg[i][axis]));
                }
            }
        }
        None
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        self.rows.len()
    }

    /// No rows.
    pub fn is_empty(&self) -> bool {
        self.rows.is_empty()
    }

    /// The whole series as CSV text (header, then rows; `%.9g`-like precision).
    pub fn to_csv(&self) -> String {
        let mut out = self.column_names().join(",");
        out.push('\n');
        for r in &self.rows {
            for (i, (_, get)) in FIXED.iter().enumerate() {
                if i > 0 {
                    out.push(',');
                }
                let _ = write!(out, "{}", fmt_g(get(r)));
            }
            for e in &r.estimates_deg {
                for v in e {
                    let _ = write!(out, ",{}", fmt_g(*v));
                }
            }
            out.push('\n');
        }
        out
    }
}

/// Print with 10 significant digits, exact for integers (PWM µs, ADC counts).
fn fmt_g(x: f64) -> String {
    if x.is_nan() {
        return "nan".into();
    }
    if x == x.trunc() && x.abs() < 1e15 {
        return format!("{}", x as i64);
    }
    let s = format!("{x:.9e}");
    // back to plain notation when it is short
    match s.parse::<f64>() {
        Ok(v) if (1e-4..1e9).contains(&v.abs()) => {
            let digits = 9 - v.abs().log10().floor() as i32;
            format!("{:.*}", digits.max(0) as usize, v)
                .trim_end_matches('0')
                .trim_end_matches('.')
                .to_string()
        }
        _ => s,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_round_trips_to_ten_digits() {
        let mut s = Series::new(vec!["ekf".into()]);
        s.rows.push(Row {
            t_s: 0.01,
            pwm_us: [1254.0; 4],
            estimates_deg: vec![[1.0 / 3.0, -2.5e-7, 0.0]],
            ..Default::default()
        });
        let text = s.to_csv();
        let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
        let row: Vec<f64> = text
            .lines()
            .nth(1)
            .unwrap()
            .split(',')
            .map(|v| v.parse().unwrap())
            .collect();
        assert_eq!(header.len(), row.len());
        let at = |name: &str| row[header.iter().position(|h| *h == name).unwrap()];
        assert_eq!((at("t_s"), at("pwm_3")), (0.01, 1254.0));
        assert!((at("ekf_roll_deg") - 1.0 / 3.0).abs() < 1e-10 && (at("ekf_pitch_deg") + 2.5e-7).abs() < 1e-16);
        assert_eq!(s.estimate_deg("ekf", 0).unwrap().len(), 1);
        assert!(s.estimate_deg("mekf", 0).is_none());
        // Every CSV column can be read back by its name, with the value the CSV holds.
        for (name, v) in header.iter().zip(&row) {
            let c = s.column(name).unwrap_or_else(|| panic!("no column {name}"));
            assert_eq!(c.len(), 1);
            assert!((c[0] - v).abs() <= 1e-9 * v.abs().max(1e-12), "{name}: {} vs {v}", c[0]);
        }
        assert!(s.column("nope").is_none() && s.column("ekf_roll").is_none());
    }
}
