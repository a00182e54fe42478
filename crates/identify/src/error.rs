//! Why an identification refused its data: every variant says what is wrong
//! with the data and, where there is one, the line of the input file.

use thiserror::Error;

/// An identification step could not use its input (paper section II bench data).
///
/// The message names the column, the line (1-based, the header is line 1) or
/// the property of the data that is missing, so the user can fix the
/// measurement rather than the code.
#[derive(Clone, Debug, Error, PartialEq)]
#[non_exhaustive]
pub enum IdentifyError {
    /// The file has no header line.
    #[error("the input is empty: the first line must be a header naming the columns ({expected})")]
    Empty {
        /// the columns the step reads
        expected: String,
    },
    /// A column the step needs is not in the header.
    #[error("missing column `{column}` (the header has: {header})")]
    MissingColumn {
        /// the column that was looked for
        column: String,
        /// the header as read
        header: String,
    },
    /// A data line has a different number of fields than the header.
    #[error("line {line}: {found} fields, but the header has {expected}")]
    FieldCount {
        /// 1-based line number in the file
        line: usize,
        /// fields found on the line
        found: usize,
        /// fields in the header
        expected: usize,
    },
    /// A field is not a number.
    #[error("line {line}, column `{column}`: `{text}` is not a number")]
    NotANumber {
        /// 1-based line number in the file
        line: usize,
        /// column name
        column: String,
        /// the field as written
        text: String,
    },
    /// A field is NaN or infinite.
    #[error("line {line}, column `{column}`: the value is {value}; every measurement must be a finite number")]
    NonFinite {
        /// 1-based line number in the file
        line: usize,
        /// column name
        column: String,
        /// the value read
        value: f64,
    },
    /// A finite value no bench instrument measures (a corrupted cell, e.g. `1e308`): the
    /// plausibility rule of [`plausible_limit`].
    #[error(
        "line {line}, column `{column}`: the value {value:e} is beyond ±{limit:e}, the plausible range of `{column}` (a corrupted cell?)"
    )]
    Implausible {
        /// 1-based line number in the file
        line: usize,
        /// column name
        column: String,
        /// the value read
        value: f64,
        /// the largest magnitude accepted
        limit: f64,
    },
    /// Not enough points for the fit.
    #[error("{what}: {got} usable points, at least {need} are needed")]
    TooFewPoints {
        /// the fit or curve concerned
        what: String,
        /// the minimum
        need: usize,
        /// how many there are
        got: usize,
    },
    /// The data cannot determine the parameters: constant, non-monotonic, no
    /// step, out of range. The message says which and where.
    #[error("{0}")]
    BadData(String),
    /// The nonlinear least-squares iteration did not settle within its cap.
    #[error("{what}: Levenberg-Marquardt did not converge in {iterations} iterations (last cost {cost:e})")]
    NotConverged {
        /// the fit concerned
        what: String,
        /// the iteration cap reached
        iterations: usize,
        /// the sum of squared residuals at the last accepted point
        cost: f64,
    },
    /// The SVG plot could not be drawn.
    #[error("plot: {0}")]
    Plot(String),
    /// A TOML fragment could not be merged into the vehicle file, or the merged
    /// vehicle broke a rule of `Vehicle::validate`.
    #[error("merging into the vehicle file: {0}")]
    Merge(String),
}

/// Result of an identification step (paper section II bench data).
pub type Result<T> = std::result::Result<T, IdentifyError>;

/// The plausibility rule of bench data (issue 16): the largest magnitude a value of column
/// `name` may have. A larger finite value is refused like a NaN (one `1e308` cell would
/// otherwise pull a least-squares fit, or make a residual or PSD infinite): distances 1e5 cm,
/// ADC counts 1e7, PWM 1e5 µs, rotor speeds 1e5 rad/s, times 1e9 s, gyro 100 rad/s and
/// accelerometer 2000 m/s² (the replay readers' rule, `hoverlab_replay`'s `MAX_GYRO_RAD_S` /
/// `MAX_ACC_M_S2`), magnetometer 1e6 (any unit: the Earth's field is ≈ 5e4 nT); other columns
/// 1e12.
pub fn plausible_limit(name: &str) -> f64 {
    match name {
        "distance_cm" => 1e5,
        "adc" => 1e7,
        "pwm_us" => 1e5,
        "omega_rad_s" => 1e5,
        "t_s" => 1e9,
        n if n.starts_with("gyr_") => 100.0,
        n if n.starts_with("acc_") => 2000.0,
        n if n.starts_with("mag_") => 1e6,
        _ => 1e12,
    }
}

/// Check that `columns` (name, values) all have `lines.len()` finite values within
/// [`plausible_limit`]: data built in code (not read by [`crate::Table`]) gets the same
/// messages as a file.
pub(crate) fn check_columns(columns: &[(&str, &[f64])], lines: &[usize]) -> Result<()> {
    for (name, values) in columns {
        if values.len() != lines.len() {
            return Err(IdentifyError::BadData(format!(
                "column `{name}` has {} values for {} lines",
                values.len(),
                lines.len()
            )));
        }
        if let Some((i, v)) = values.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(IdentifyError::NonFinite {
                line: lines[i],
                column: name.to_string(),
                value: *v,
            });
        }
        let limit = plausible_limit(name);
        if let Some((i, v)) = values.iter().enumerate().find(|(_, v)| v.abs() > limit) {
            return Err(IdentifyError::Implausible {
                line: lines[i],
                column: name.to_string(),
                value: *v,
                limit,
            });
        }
    }
    Ok(())
}
