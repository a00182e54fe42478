//! TOML fragments for the vehicle file, and merging them into one.
//!
//! Every identification step prints a fragment that uses the field names of
//! `hoverlab_model::Vehicle` (e.g. `[range_finder] a_cm = …` for Fig. 3,
//! `[motors] dead_zone_us = […]` for Table I). [`merge`] lays a fragment over a
//! full vehicle file and validates the result with `Vehicle::from_toml`, so a
//! fragment that does not fit (an unknown key, a dead zone above PWM_0) is
//! refused with the vehicle's own message.

use crate::error::{IdentifyError, Result};
use hoverlab_model::Vehicle;

/// Significant digits written into fragments: more than any bench measurement
/// of paper section II supports, few enough to read.
pub const FRAGMENT_DIGITS: usize = 7;

/// `x` rounded to [`FRAGMENT_DIGITS`] significant digits, written as a TOML (vehicle fields of paper Fig. 3, Tables I–II, section II-C)
/// float (always with a `.` or an exponent, so it never reads back as an integer).
///
/// # Example
/// ```
/// assert_eq!(hoverlab_identify::fragment::toml_float(14882.0001234), "14882.0");
/// assert_eq!(hoverlab_identify::fragment::toml_float(-6.7), "-6.7");
/// ```
pub fn toml_float(x: f64) -> String {
    let rounded: f64 = format!("{:.*e}", FRAGMENT_DIGITS - 1, x).parse().unwrap_or(x);
    format!("{rounded:?}")
}

/// A TOML array of floats, each as [`toml_float`] (vehicle fields of paper Fig. 3, Tables I–II, section II-C).
pub fn toml_array(xs: &[f64]) -> String {
    let items: Vec<String> = xs.iter().map(|x| toml_float(*x)).collect();
    format!("[{}]", items.join(", "))
}

/// Lay the TOML `fragment` over the full vehicle file `vehicle_toml` (tables (vehicle fields of paper Fig. 3, Tables I–II, section II-C)
/// merged key by key, values replaced) and return the validated vehicle.
///
/// A key of the fragment that the vehicle file does not have is an error
/// naming it, as is a merged vehicle that `Vehicle::from_toml` refuses.
///
/// # Example
/// ```
/// let base = hoverlab_model::Vehicle::default().to_toml();
/// let v = hoverlab_identify::fragment::merge(&base, "[motors]\ntau_s = 0.15\n").unwrap();
/// assert_eq!(v.motors.tau_s, 0.15);
/// ```
pub fn merge(vehicle_toml: &str, fragment: &str) -> Result<Vehicle> {
    let mut base: toml::Table =
        toml::from_str(vehicle_toml).map_err(|e| IdentifyError::Merge(format!("vehicle file: {e}")))?;
    let frag: toml::Table = toml::from_str(fragment).map_err(|e| IdentifyError::Merge(format!("fragment: {e}")))?;
    merge_tables(&mut base, frag, "")?;
    let text = toml::to_string(&base).map_err(|e| IdentifyError::Merge(e.to_string()))?;
    Vehicle::from_toml(&text).map_err(|e| IdentifyError::Merge(e.to_string()))
}

fn merge_tables(base: &mut toml::Table, frag: toml::Table, prefix: &str) -> Result<()> {
    for (key, value) in frag {
        let path = if prefix.is_empty() {
            key.clone()
        } else {
            format!("{prefix}.{key}")
        };
        match (base.get_mut(&key), value) {
            (None, _) => {
                return Err(IdentifyError::Merge(format!(
                    "the fragment's key `{path}` is not a field of the vehicle file"
                )));
            }
            (Some(toml::Value::Table(b)), toml::Value::Table(f)) => merge_tables(b, f, &path)?,
            (Some(slot), value) => *slot = value,
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn floats_are_always_toml_floats() {
        assert_eq!(toml_float(1.0), "1.0");
        assert_eq!(toml_float(1.46e-5), "1.46e-5");
        let t: toml::Table = toml::from_str(&format!("x = {}", toml_array(&[1.0, 2.5e10, -3.0]))).unwrap();
        assert_eq!(t["x"].as_array().unwrap()[0].as_float(), Some(1.0));
    }

    #[test]
    fn unknown_keys_and_invalid_results_are_refused() {
        let base = Vehicle::default().to_toml();
        let e = merge(&base, "[motors]\ntau_ms = 1.0\n").unwrap_err().to_string();
        assert!(e.contains("motors.tau_ms"), "{e}");
        let e = merge(&base, "[motors]\ndead_zone_us = [1300.0, 1184.0, 1190.0, 1260.0]\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("dead_zone_us[0]"), "{e}");
        let v = merge(&base, "[range_finder]\na_cm = 15000.0\n").unwrap();
        assert_eq!(v.range_finder.a_cm, 15000.0);
        assert_eq!(v.range_finder.b_counts, 91.8);
    }
}
