//! The tuner: search one estimator's parameters that minimise the mean total RMSE (BROAD's
//! metric) over recordings.
//!
//! The search is Nelder–Mead ([`nelder_mead`]) over the logarithms of the filter's positive
//! floating-point parameters (all of them, or those named), so every parameter stays positive
//! and moves by factors. The parameters are found generically through serde: the filter's
//! section of [`FilterParams`] is turned into a JSON value and its positive float leaves are the
//! search variables ([`Space`]), except the physical constants and units of
//! [`NOT_TUNED_BY_DEFAULT`] (tuned only when named). It is deterministic (a fixed start simplex,
//! sequential reductions) and bounded by its evaluation budget.
//!
//! # Example
//! ```
//! use hoverlab_replay::tune::nelder_mead;
//! let m = nelder_mead(|x: &[f64]| (x[0] - 2.0).powi(2) + (x[1] + 1.0).powi(2), &[0.0, 0.0], 0.5, 500, 1e-12, 1e-9);
//! assert!((m.x[0] - 2.0).abs() < 1e-4 && (m.x[1] + 1.0).abs() < 1e-4);
//! ```

use crate::evaluate::{Start, run_filter};
use crate::io::Recording;
use crate::metrics;
use anyhow::{Context, Result, bail};
use hoverlab_flight::estimators::FilterKind;
use hoverlab_flight::estimators::any::FilterParams;
use rayon::prelude::*;
use serde_json::Value;

/// The result of a Nelder–Mead search.
#[derive(Clone, Debug, PartialEq)]
pub struct Minimum {
    /// best point
    pub x: Vec<f64>,
    /// objective there
    pub f: f64,
    /// objective evaluations spent
    pub evaluations: usize,
}

/// Minimise `f` by Nelder–Mead from `x0` with initial steps `step` along each axis
/// (reflection 1, expansion 2, contraction ½, shrink ½). Stops after `max_evals` evaluations
/// or when the simplex's values spread less than `f_tol` and its size is below `x_tol`.
/// Non-finite values count as +∞. Deterministic.
pub fn nelder_mead(
    mut f: impl FnMut(&[f64]) -> f64,
    x0: &[f64],
    step: f64,
    max_evals: usize,
    f_tol: f64,
    x_tol: f64,
) -> Minimum {
    let n = x0.len();
    let mut evals = 0;
    let mut eval = |x: &[f64], evals: &mut usize| {
        *evals += 1;
        let v = f(x);
        if v.is_finite() { v } else { f64::INFINITY }
    };
    let mut simplex: Vec<(Vec<f64>, f64)> = Vec::with_capacity(n + 1);
    let f0 = eval(x0, &mut evals);
    simplex.push((x0.to_vec(), f0));
    for i in 0..n {
        if evals >= max_evals {
            break;
        }
        let mut x = x0.to_vec();
        x[i] += step;
        let v = eval(&x, &mut evals);
        simplex.push((x, v));
    }
    if simplex.len() < n + 1 || n == 0 {
        simplex.sort_by(|a, b| a.1.total_cmp(&b.1));
        let (x, f) = simplex.swap_remove(0);
        return Minimum {
            x,
            f,
            evaluations: evals,
        };
    }
    let lerp = |a: &[f64], b: &[f64], t: f64| -> Vec<f64> { a.iter().zip(b).map(|(a, b)| a + t * (b - a)).collect() };
    while evals < max_evals {
        simplex.sort_by(|a, b| a.1.total_cmp(&b.1));
        let spread = simplex[n].1 - simplex[0].1;
        let size = simplex[1..]
            .iter()
            .map(|(x, _)| {
                x.iter()
                    .zip(&simplex[0].0)
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0, f64::max)
            })
            .fold(0.0, f64::max);
        if spread.abs() < f_tol && size < x_tol {
            break;
        }
        let centroid: Vec<f64> = (0..n)
            .map(|j| simplex[..n].iter().map(|(x, _)| x[j]).sum::<f64>() / n as f64)
            .collect();
        let worst = simplex[n].clone();
        // reflection: c + (c − w)
        let xr = lerp(&centroid, &worst.0, -1.0);
        let fr = eval(&xr, &mut evals);
        if fr < simplex[0].1 {
            // expansion: c + 2 (c − w)
            let xe = lerp(&centroid, &worst.0, -2.0);
            let fe = if evals < max_evals {
                eval(&xe, &mut evals)
            } else {
                f64::INFINITY
            };
            simplex[n] = if fe < fr { (xe, fe) } else { (xr, fr) };
        } else if fr < simplex[n - 1].1 {
            simplex[n] = (xr, fr);
        } else {
            // contraction: outside (c + ½ (r − c)) or inside (c + ½ (w − c))
            let (xc, target) = if fr < worst.1 {
                (lerp(&centroid, &xr, 0.5), fr)
            } else {
                (lerp(&centroid, &worst.0, 0.5), worst.1)
            };
            if evals >= max_evals {
                break;
            }
            let fc = eval(&xc, &mut evals);
            if fc < target {
                simplex[n] = (xc, fc);
            } else {
                // shrink towards the best
                let best = simplex[0].0.clone();
                for vertex in simplex.iter_mut().skip(1) {
                    if evals >= max_evals {
                        break;
                    }
                    let x = lerp(&best, &vertex.0, 0.5);
                    let v = eval(&x, &mut evals);
                    *vertex = (x, v);
                }
            }
        }
    }
    simplex.sort_by(|a, b| a.1.total_cmp(&b.1));
    let (x, f) = simplex.swap_remove(0);
    Minimum {
        x,
        f,
        evaluations: evals,
    }
}

/// A path to a numeric leaf inside a JSON value: object keys and array indices.
#[derive(Clone, Debug, PartialEq)]
enum Step {
    Key(String),
    Index(usize),
}

fn path_name(path: &[Step]) -> String {
    let mut s = String::new();
    for st in path {
        match st {
            Step::Key(k) => {
                if !s.is_empty() {
                    s.push('.');
                }
                s.push_str(k);
            }
            Step::Index(i) => s.push_str(&format!("[{i}]")),
        }
    }
    s
}

/// Parameters that are physical constants or units, not tuning: left out of the default search
/// (gravity; the sample time `ekf`'s per-step `q_k` refer to, which only rescales them).
pub const NOT_TUNED_BY_DEFAULT: [&str; 2] = ["gravity", "reference_dt"];

/// Every positive float leaf of `v`.
fn positive_leaves(v: &Value, path: &mut Vec<Step>, out: &mut Vec<(Vec<Step>, f64)>) {
    match v {
        Value::Number(n) if n.is_f64() => {
            if let Some(x) = n.as_f64()
                && x > 0.0
                && x.is_finite()
            {
                out.push((path.clone(), x));
            }
        }
        Value::Object(m) => {
            for (k, v) in m {
                path.push(Step::Key(k.clone()));
                positive_leaves(v, path, out);
                path.pop();
            }
        }
        Value::Array(a) => {
            for (i, v) in a.iter().enumerate() {
                path.push(Step::Index(i));
                positive_leaves(v, path, out);
                path.pop();
            }
        }
        _ => {}
    }
}

fn leaf_mut<'a>(v: &'a mut Value, path: &[Step]) -> Option<&'a mut Value> {
    let mut cur = v;
    for st in path {
        cur = match st {
            Step::Key(k) => cur.get_mut(k.as_str())?,
            Step::Index(i) => cur.get_mut(*i)?,
        };
    }
    Some(cur)
}

/// The search space of one filter: its section of the parameter file and the leaves tuned.
pub struct Space {
    kind: FilterKind,
    base: Value,
    leaves: Vec<(Vec<Step>, f64)>,
}

impl Space {
    /// The positive float parameters of `kind` in `params` (only `only` when not empty).
    pub fn new(kind: FilterKind, params: &FilterParams<f64>, only: &[String]) -> Result<Space> {
        let base = serde_json::to_value(params)?;
        let section = base
            .get(kind.name())
            .with_context(|| format!("the filter parameters have no section [{}]", kind.name()))?;
        let mut leaves = Vec::new();
        positive_leaves(section, &mut vec![Step::Key(kind.name().to_string())], &mut leaves);
        if !only.is_empty() {
            for name in only {
                if !leaves.iter().any(|(p, _)| param_matches(p, name)) {
                    let names: Vec<String> = leaves.iter().map(|(p, _)| path_name(&p[1..])).collect();
                    bail!(
                        "[{}] has no positive float parameter {name:?}; it has: {}",
                        kind.name(),
                        names.join(", ")
                    );
                }
            }
            leaves.retain(|(p, _)| only.iter().any(|n| param_matches(p, n)));
        } else {
            leaves.retain(|(p, _)| !NOT_TUNED_BY_DEFAULT.iter().any(|n| param_matches(p, n)));
        }
        if leaves.is_empty() {
            bail!("[{}] has no positive float parameter to tune", kind.name());
        }
        Ok(Space { kind, base, leaves })
    }

    /// The tuned parameters' names (within the section).
    pub fn names(&self) -> Vec<String> {
        self.leaves.iter().map(|(p, _)| path_name(&p[1..])).collect()
    }

    /// The start point: log of the current values.
    pub fn x0(&self) -> Vec<f64> {
        self.leaves.iter().map(|(_, v)| v.ln()).collect()
    }

    /// The full parameter set at log-point `x`, as JSON.
    pub fn value_at(&self, x: &[f64]) -> Value {
        let mut v = self.base.clone();
        for ((path, _), &xi) in self.leaves.iter().zip(x) {
            if let Some(leaf) = leaf_mut(&mut v, path) {
                *leaf = serde_json::Number::from_f64(xi.exp()).map_or(Value::Null, Value::Number);
            }
        }
        v
    }

    /// The parameters at log-point `x`; `None` when the filter's parameters reject them.
    pub fn params_at(&self, x: &[f64]) -> Option<FilterParams<f64>> {
        serde_json::from_value(self.value_at(x)).ok()
    }

    /// The filter's section at `x` as TOML, `[name]` header included.
    pub fn toml_at(&self, x: &[f64]) -> Result<String> {
        let v = self.value_at(x);
        let section = v.get(self.kind.name()).cloned().unwrap_or(Value::Null);
        let mut table = serde_json::Map::new();
        table.insert(self.kind.name().to_string(), section);
        toml::to_string(&Value::Object(table)).context("cannot write the parameters as TOML")
    }
}

fn param_matches(path: &[Step], name: &str) -> bool {
    let full = path_name(&path[1..]);
    full == name || full.starts_with(&format!("{name}.")) || full.starts_with(&format!("{name}["))
}

/// Mean total RMSE (deg) of `kind` with `params` over `recs`; +∞ when a recording cannot be scored.
pub fn objective(recs: &[(Recording, Start)], kind: FilterKind, params: &FilterParams<f64>, skip_s: f64) -> f64 {
    let per: Vec<f64> = recs
        .par_iter()
        .map(|(rec, start)| {
            let run = std::panic::catch_unwind(|| run_filter(rec, kind, params, *start));
            match run {
                Ok(Ok(run)) => {
                    let w = metrics::scoring_window(rec, skip_s);
                    metrics::score(&run.estimates, &rec.reference, &w)
                        .rmse_deg
                        .map_or(f64::INFINITY, |r| r.total)
                }
                _ => f64::INFINITY,
            }
        })
        .collect();
    let mean = per.iter().sum::<f64>() / per.len().max(1) as f64;
    if mean.is_finite() { mean } else { f64::INFINITY }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nelder_mead_finds_the_minimum_of_a_rosenbrock_valley() {
        let rosen = |x: &[f64]| (1.0 - x[0]).powi(2) + 100.0 * (x[1] - x[0] * x[0]).powi(2);
        let m = nelder_mead(rosen, &[-1.2, 1.0], 0.5, 2000, 1e-14, 1e-10);
        assert!((m.x[0] - 1.0).abs() < 1e-4 && (m.x[1] - 1.0).abs() < 1e-4, "{m:?}");
        assert!(m.evaluations <= 2000);
    }

    #[test]
    fn nelder_mead_respects_its_budget_and_is_deterministic() {
        let mut calls = 0;
        let f = |x: &[f64]| {
            calls += 1;
            x.iter().map(|v| (v - 3.0).powi(2)).sum::<f64>()
        };
        let a = nelder_mead(f, &[0.0, 0.0, 0.0], 1.0, 25, 0.0, 0.0);
        assert_eq!(calls, a.evaluations);
        assert!(a.evaluations <= 25);
        let b = nelder_mead(
            |x: &[f64]| x.iter().map(|v| (v - 3.0).powi(2)).sum::<f64>(),
            &[0.0; 3],
            1.0,
            25,
            0.0,
            0.0,
        );
        assert_eq!(a, b);
    }

    #[test]
    fn physical_constants_are_tuned_only_when_named() {
        let params = FilterParams::<f64>::default();
        let all = Space::new(FilterKind::Mekf, &params, &[]).unwrap().names();
        assert!(all.contains(&"acc_noise_density".to_string()), "{all:?}");
        assert!(!all.iter().any(|n| n == "gravity"), "{all:?}");
        let ekf = Space::new(FilterKind::Ekf, &params, &[]).unwrap().names();
        assert!(!ekf.iter().any(|n| n == "gravity" || n == "reference_dt"), "{ekf:?}");
        let named = Space::new(FilterKind::Mekf, &params, &["gravity".to_string()])
            .unwrap()
            .names();
        assert_eq!(named, vec!["gravity".to_string()]);
    }

    #[test]
    fn non_finite_values_are_avoided() {
        // NaN for x < 0: the search must stay where the function is defined.
        let f = |x: &[f64]| if x[0] < 0.0 { f64::NAN } else { (x[0] - 0.5).powi(2) };
        let m = nelder_mead(f, &[2.0], 1.0, 200, 1e-12, 1e-9);
        assert!((m.x[0] - 0.5).abs() < 1e-3, "{m:?}");
    }
}
