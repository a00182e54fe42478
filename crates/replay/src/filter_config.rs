//! Validation of estimator parameters (`--filter-config`, a tuner's start), in one place for
//! every estimator, so that a value no estimator can run with is an error naming its field
//! instead of an all-NaN or silently wrong estimate.
//!
//! The rule, applied to every number of [`FilterParams`] (an array's entries are named
//! `section.field[i]`, `section.field[i][j]`):
//!
//! - it is finite (no NaN, no ±inf);
//! - its magnitude is at most [`MAX_MAGNITUDE`] (a gain of 1e308 is finite but overflows the
//!   first update);
//! - it is ≥ 0 — gains, variances, standard deviations, gates, times and limits cannot be
//!   negative — except the linear KF's model matrices `a`, `b`, `c`, `d` and the MEKF's
//!   `mag_declination`, which may take either sign;
//! - it is > 0 where zero divides or removes the model: every `*_noise_density`, `gravity`,
//!   `reference_dt`, `time_constant`, `acc_z_var` and the measurement variances `r_k`.

use anyhow::{Result, bail};
use hoverlab_flight::estimators::any::FilterParams;

/// Largest magnitude a parameter may have (see the module documentation).
pub const MAX_MAGNITUDE: f64 = 1e6;

/// Fields that may be negative.
const SIGNED: &[&str] = &[
    "linear-kf.a",
    "linear-kf.b",
    "linear-kf.c",
    "linear-kf.d",
    "mekf.mag_declination",
];

/// Does the field (`section.name`) have to be strictly positive?
fn strictly_positive(field: &str) -> bool {
    let name = field.rsplit('.').next().unwrap_or(field);
    name.ends_with("_noise_density")
        || matches!(name, "gravity" | "reference_dt" | "time_constant" | "acc_z_var" | "r_k")
}

/// Check every number of `params` by the rule of the module documentation; the error names the
/// first field that breaks it, its value and the rule.
pub fn validate(params: &FilterParams<f64>) -> Result<()> {
    let value = toml::Value::try_from(params)?;
    let toml::Value::Table(sections) = value else {
        bail!("filter parameters are not a table");
    };
    for (section, fields) in &sections {
        let toml::Value::Table(fields) = fields else { continue };
        for (name, v) in fields {
            let field = format!("{section}.{name}");
            check(&field, &field, v)?;
        }
    }
    Ok(())
}

fn check(field: &str, path: &str, v: &toml::Value) -> Result<()> {
    match v {
        toml::Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                check(field, &format!("{path}[{i}]"), x)?;
            }
        }
        toml::Value::Float(_) | toml::Value::Integer(_) => {
            let x = match v {
                toml::Value::Float(x) => *x,
                toml::Value::Integer(i) => *i as f64,
                _ => unreachable!(),
            };
            if !x.is_finite() {
                bail!("{path} = {x:?}: must be a finite number");
            }
            if x.abs() > MAX_MAGNITUDE {
                bail!("{path} = {x:?}: magnitude above the limit of {MAX_MAGNITUDE:e}");
            }
            if !SIGNED.contains(&field) {
                if strictly_positive(field) && x <= 0.0 {
                    bail!("{path} = {x:?}: must be > 0");
                }
                if x < 0.0 {
                    bail!("{path} = {x:?}: must be ≥ 0");
                }
            }
        }
        _ => {}
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn err(edit: impl Fn(&mut FilterParams<f64>)) -> String {
        let mut p = FilterParams::<f64>::default();
        edit(&mut p);
        validate(&p).unwrap_err().to_string()
    }

    #[test]
    fn the_defaults_pass() {
        validate(&FilterParams::<f64>::default()).unwrap();
    }

    #[test]
    fn each_bad_value_is_refused_naming_its_field() {
        assert_eq!(
            err(|p| p.madgwick.beta = f64::NAN),
            "madgwick.beta = NaN: must be a finite number"
        );
        assert_eq!(
            err(|p| p.madgwick.beta = 1e308),
            "madgwick.beta = 1e308: magnitude above the limit of 1e6"
        );
        assert_eq!(err(|p| p.madgwick.beta = -1.0), "madgwick.beta = -1.0: must be ≥ 0");
        assert_eq!(
            err(|p| p.mahony.kp = f64::INFINITY),
            "mahony.kp = inf: must be a finite number"
        );
        assert_eq!(
            err(|p| p.mekf.gyr_noise_density = -1.0),
            "mekf.gyr_noise_density = -1.0: must be > 0"
        );
        assert_eq!(
            err(|p| p.mekf.acc_noise_density = 0.0),
            "mekf.acc_noise_density = 0.0: must be > 0"
        );
        assert_eq!(err(|p| p.ekf.r_k[3] = 0.0), "ekf.r_k[3] = 0.0: must be > 0");
    }

    #[test]
    fn signed_fields_may_be_negative_but_not_nan() {
        let mut p = FilterParams::<f64>::default();
        p.mekf.mag_declination = -0.2;
        validate(&p).unwrap();
        let e = err(|p| p.mekf.mag_declination = f64::NAN);
        assert!(e.starts_with("mekf.mag_declination"), "{e}");
    }
}
