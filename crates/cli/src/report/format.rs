//! Numbers for people: the report's fixed decimals, mean ± std over seeds, and the console's
//! 2–3 significant digits (never a `Some(...)` or a 16-digit float).

/// `x` with two decimals.
pub fn f2(x: f64) -> String {
    format!("{x:.2}")
}

/// `x` with three decimals.
pub fn f3(x: f64) -> String {
    format!("{x:.3}")
}

/// `mean ± std` over seeds (just the mean for one seed).
pub fn pm(x: f64, s: f64, seeds: u64) -> String {
    if seeds > 1 {
        format!("{x:.2} ± {s:.2}")
    } else {
        format!("{x:.2}")
    }
}

/// `x` with `digits` significant digits, in plain notation (`6.21`, `0.0123`, `1250`).
pub fn sig(x: f64, digits: usize) -> String {
    if !x.is_finite() {
        return "—".into();
    }
    if x == 0.0 {
        return "0".into();
    }
    let magnitude = x.abs().log10().floor() as i64;
    let decimals = (digits as i64 - 1 - magnitude).max(0) as usize;
    format!("{x:.decimals$}")
}

/// A number of seconds that may be missing: `6.21 s` or `did not settle`.
pub fn seconds_or(x: Option<f64>, missing: &str) -> String {
    x.map_or(missing.to_string(), |t| format!("{} s", sig(t, 3)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn significant_digits_for_people() {
        assert_eq!(sig(6.212000000000001, 3), "6.21");
        assert_eq!(sig(0.012345, 2), "0.012");
        assert_eq!(sig(1254.2, 3), "1254");
        assert_eq!(sig(-0.452, 2), "-0.45");
        assert_eq!(seconds_or(Some(6.212000000000001), "never"), "6.21 s");
        assert_eq!(seconds_or(None, "did not settle"), "did not settle");
    }
}
