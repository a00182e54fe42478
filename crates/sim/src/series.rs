//! Time series recorded by a run: named columns of equal length, one row per
//! sensor sample, written as CSV by the command line.

use std::fmt::Write as _;

/// Named columns of `f64`, in the order they were declared.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Series {
    names: Vec<String>,
    columns: Vec<Vec<f64>>,
}

impl Series {
    /// An empty series with these column names.
    pub fn new(names: Vec<String>) -> Series {
        let columns = names.iter().map(|_| Vec::new()).collect();
        Series { names, columns }
    }

    /// Append one row; it must have one value per column.
    pub fn push(&mut self, row: &[f64]) {
        assert_eq!(row.len(), self.names.len(), "a row needs one value per column");
        for (c, v) in self.columns.iter_mut().zip(row) {
            c.push(*v);
        }
    }

    /// Column names.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// A column by name.
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        self.names
            .iter()
            .position(|n| n == name)
            .map(|i| self.columns[i].as_slice())
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        self.columns.first().map_or(0, Vec::len)
    }

    /// No rows.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The whole series as CSV text (header, then rows; `%.9g`-like precision).
    pub fn to_csv(&self) -> String {
        let mut out = self.names.join(",");
        out.push('\n');
        for r in 0..self.len() {
            for (i, c) in self.columns.iter().enumerate() {
                if i > 0 {
                    out.push(',');
                }
                let _ = write!(out, "{}", fmt_g(c[r]));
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
        let mut s = Series::new(vec!["t".into(), "x".into()]);
        s.push(&[0.01, 1254.0]);
        s.push(&[1.0 / 3.0, -2.5e-7]);
        let text = s.to_csv();
        let rows: Vec<Vec<f64>> = text
            .lines()
            .skip(1)
            .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
            .collect();
        assert_eq!(rows[0], vec![0.01, 1254.0]);
        assert!((rows[1][0] - 1.0 / 3.0).abs() < 1e-10 && (rows[1][1] + 2.5e-7).abs() < 1e-16);
        assert_eq!(s.column("x").unwrap().len(), 2);
    }
}
