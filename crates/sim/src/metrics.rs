//! Error statistics of the paper's tables: mean, standard deviation and mean
//! absolute value of an angle error (Tables III–VII), and the settling time of
//! a step (Fig. 15).

use serde::Serialize;

/// Mean, standard deviation and mean absolute value of one error signal.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct ErrorStats {
    /// arithmetic mean
    pub mean: f64,
    /// population standard deviation (divides by N, as MATLAB's `std(x, 1)`)
    pub std: f64,
    /// mean of |x|
    pub mae: f64,
    /// samples used (non-finite ones are left out)
    pub n: usize,
}

impl ErrorStats {
    /// Statistics of the finite values of `x`; all zero (n = 0) when there are none.
    pub fn of(x: impl IntoIterator<Item = f64>) -> ErrorStats {
        let (mut n, mut sum, mut sum_abs) = (0usize, 0.0, 0.0);
        let vals: Vec<f64> = x.into_iter().filter(|v| v.is_finite()).collect();
        for v in &vals {
            n += 1;
            sum += v;
            sum_abs += v.abs();
        }
        if n == 0 {
            return ErrorStats::default();
        }
        let mean = sum / n as f64;
        let var = vals.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n as f64;
        ErrorStats {
            mean,
            std: var.sqrt(),
            mae: sum_abs / n as f64,
            n,
        }
    }

    /// The same statistics scaled (e.g. rad → deg).
    pub fn scaled(self, k: f64) -> ErrorStats {
        ErrorStats {
            mean: self.mean * k,
            std: self.std * k.abs(),
            mae: self.mae * k.abs(),
            n: self.n,
        }
    }
}

/// Mean and standard deviation over seeds of one table number.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct OverSeeds {
    /// mean over seeds
    pub mean: f64,
    /// sample standard deviation over seeds (0 for one seed)
    pub std: f64,
}

impl OverSeeds {
    /// Mean and sample standard deviation (N − 1) of `x`.
    pub fn of(x: &[f64]) -> OverSeeds {
        if x.is_empty() {
            return OverSeeds::default();
        }
        let n = x.len() as f64;
        let mean = x.iter().sum::<f64>() / n;
        let std = if x.len() > 1 {
            (x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt()
        } else {
            0.0
        };
        OverSeeds { mean, std }
    }
}

/// Wrap an angle difference into (−π, π].
pub fn wrap_pi(a: f64) -> f64 {
    hoverlab_flight::attitude::wrap_pi(a)
}

/// The first time after which `|x(t) − target| ≤ band` holds to the end of the
/// record; `None` if it never settles (or the last sample is outside the band).
pub fn settling_time(t: &[f64], x: &[f64], target: f64, band: f64) -> Option<f64> {
    let mut settled_from = None;
    for (ti, xi) in t.iter().zip(x) {
        let inside = (xi - target).abs() <= band;
        match (inside, settled_from) {
            (true, None) => settled_from = Some(*ti),
            (false, Some(_)) => settled_from = None,
            _ => {}
        }
    }
    settled_from
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stats_match_closed_forms() {
        // {1, 2, 3, 4}: mean 2.5, population variance 1.25, mean |x| 2.5
        let s = ErrorStats::of([1.0, 2.0, 3.0, 4.0, f64::NAN]);
        assert_eq!(s.n, 4);
        assert!((s.mean - 2.5).abs() < 1e-15 && (s.std - 1.25f64.sqrt()).abs() < 1e-15 && (s.mae - 2.5).abs() < 1e-15);
        let o = OverSeeds::of(&[1.0, 3.0]);
        assert!((o.mean - 2.0).abs() < 1e-15 && (o.std - 2f64.sqrt()).abs() < 1e-15);
    }

    #[test]
    fn settling_time_of_a_first_order_step_is_tau_ln_50() {
        // x = 1 − exp(−t/τ) enters the 2 % band at t = τ ln 50
        let tau = 0.5;
        let t: Vec<f64> = (0..20000).map(|i| i as f64 * 1e-3).collect();
        let x: Vec<f64> = t.iter().map(|t| 1.0 - (-t / tau).exp()).collect();
        let ts = settling_time(&t, &x, 1.0, 0.02).unwrap();
        assert!((ts - tau * 50f64.ln()).abs() < 2e-3, "{ts}");
        assert_eq!(settling_time(&t, &x, 5.0, 0.02), None);
    }
}
