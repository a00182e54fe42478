//! The motors' time constant, paper Fig. 6 and eq. (12): the tachometer
//! records the speed after a PWM step, and the first-order response
//!
//! ```text
//! ω(t) = ω_i                                        t < t0
//! ω(t) = ω_i + (ω_f − ω_i) (1 − exp(−(t − t0) / τ))  t ≥ t0        (eq. 12: ω/PWM = k/(τ s + 1))
//! ```
//!
//! is fitted by Levenberg–Marquardt in `(ω_i, ω_f, τ, t0)` (paper: τ = 0.162 s).
//! The onset `t0` is free, so the delay between the logged command and the
//! response (and the sampling phase of the step) does not bias τ.

use crate::error::{IdentifyError, Result, check_columns};
use crate::fragment::toml_float;
use crate::lm::{LmOptions, levenberg_marquardt};
use crate::range_finder::lm_error;
use crate::table::Table;
use hoverlab_model::Vehicle;
use nalgebra::{DMatrix, DVector};
use serde::Serialize;

/// Fewest samples before the step (they fix ω_i) (paper Fig. 6).
pub const MIN_BEFORE: usize = 2;
/// Fewest samples after the step (they fix τ and ω_f) (paper Fig. 6).
pub const MIN_AFTER: usize = 5;
/// A PWM change smaller than this (µs) is not a step: the speed controller
/// takes integer µs (paper section II-D).
pub const MIN_STEP_US: f64 = 0.5;
/// The speed change must exceed this many noise standard deviations (paper Fig. 6).
pub const MIN_CHANGE_SIGMAS: f64 = 5.0;

/// A recorded PWM step response (paper Fig. 6).
#[derive(Clone, Debug, Default)]
pub struct MotorStepData {
    /// Time (s).
    pub t_s: Vec<f64>,
    /// PWM command (µs).
    pub pwm_us: Vec<f64>,
    /// Tachometer speed (rad/s).
    pub omega_rad_s: Vec<f64>,
    /// File line of each sample.
    pub lines: Vec<usize>,
}

impl MotorStepData {
    /// The columns read from a CSV file (paper Fig. 6).
    pub const COLUMNS: &'static str = "t_s,pwm_us,omega_rad_s";

    /// Read `t_s,pwm_us,omega_rad_s` (by name) from CSV text (paper Fig. 6).
    pub fn from_csv(text: &str) -> Result<Self> {
        let table = Table::parse(text, Self::COLUMNS)?;
        let [t_s, pwm_us, omega_rad_s] = table.columns(["t_s", "pwm_us", "omega_rad_s"])?;
        Ok(MotorStepData {
            t_s,
            pwm_us,
            omega_rad_s,
            lines: table.lines(),
        })
    }

    /// Samples `(t_s, pwm_us, omega_rad_s)` not from a file (paper Fig. 6).
    pub fn from_samples(samples: &[(f64, f64, f64)]) -> Self {
        MotorStepData {
            t_s: samples.iter().map(|s| s.0).collect(),
            pwm_us: samples.iter().map(|s| s.1).collect(),
            omega_rad_s: samples.iter().map(|s| s.2).collect(),
            lines: (2..samples.len() + 2).collect(),
        }
    }

    /// The samples as CSV with the header `t_s,pwm_us,omega_rad_s` (paper Fig. 6).
    pub fn to_csv(&self) -> String {
        let mut s = format!("{}\n", Self::COLUMNS);
        for i in 0..self.t_s.len() {
            s.push_str(&format!("{},{},{}\n", self.t_s[i], self.pwm_us[i], self.omega_rad_s[i]));
        }
        s
    }
}

/// The fitted first-order step response (paper Fig. 6, eq. 12).
#[derive(Clone, Debug, Serialize)]
pub struct MotorStepFit {
    /// Time constant τ (s). Paper: 0.162.
    pub tau_s: f64,
    /// Standard error of τ (s), from the Jacobian at the optimum. It assumes white residuals:
    /// tachometer noise correlated over a few samples makes it optimistic (the true scatter was
    /// 2.8× it for noise with a 50 ms correlation time at 100 Hz, `tests/model_mismatch.rs`).
    pub tau_std_s: f64,
    /// Speed before the step ω_i (rad/s).
    pub omega_initial_rad_s: f64,
    /// Final speed ω_f (rad/s).
    pub omega_final_rad_s: f64,
    /// PWM before the step (µs).
    pub pwm_initial_us: f64,
    /// PWM after the step (µs).
    pub pwm_final_us: f64,
    /// Secant gain (ω_f − ω_i) / (PWM_f − PWM_i) ((rad/s)/µs); equals Table II's
    /// k_i only for a small step around PWM_0.
    pub gain_rad_s_per_us: f64,
    /// Time of the first sample at the new PWM (s).
    pub step_time_s: f64,
    /// Fitted onset t0 (s).
    pub onset_s: f64,
    /// Delay t0 − step time (s): negative within one sample when the log stamps the command late.
    pub delay_s: f64,
    /// Standard error of the onset (s).
    pub onset_std_s: f64,
    /// Root-mean-square speed residual (rad/s).
    pub rms_residual_rad_s: f64,
    /// Samples in the fitted window.
    pub n_points: usize,
    /// True when the record lasts at least 3 τ after the onset (else τ and ω_f are poorly separated).
    pub settled: bool,
    /// First and last sample (0-based rows) of the fitted window.
    pub window_rows: [usize; 2],
}

impl MotorStepFit {
    /// The fitted response ω(t) (rad/s) (paper Fig. 6).
    pub fn omega_at(&self, t_s: f64) -> f64 {
        step_model(
            &[
                self.omega_initial_rad_s,
                self.omega_final_rad_s,
                self.tau_s,
                self.onset_s,
            ],
            t_s,
        )
    }

    /// The `[motors]` fragment: `tau_s` (eq. 12, Fig. 6).
    pub fn toml_fragment(&self) -> String {
        format!(
            "# motor time constant, paper Fig. 6 / eq. (12): step {} -> {} us\n[motors]\ntau_s = {}\n",
            toml_float(self.pwm_initial_us),
            toml_float(self.pwm_final_us),
            toml_float(self.tau_s)
        )
    }

    /// Write τ into a vehicle (paper Fig. 6).
    pub fn apply(&self, vehicle: &mut Vehicle) {
        vehicle.motors.tau_s = self.tau_s;
    }
}

fn step_model(p: &[f64], t: f64) -> f64 {
    if t < p[3] {
        p[0]
    } else {
        p[0] + (p[1] - p[0]) * (1.0 - (-(t - p[3]) / p[2]).exp())
    }
}

/// Noise std from successive differences (robust to a slow trend): median |Δ| / (0.6745 √2).
fn noise_std(x: &[f64]) -> f64 {
    if x.len() < 3 {
        return 0.0;
    }
    let mut d: Vec<f64> = x.windows(2).map(|w| (w[1] - w[0]).abs()).collect();
    d.sort_by(f64::total_cmp);
    d[d.len() / 2] / (0.6745 * std::f64::consts::SQRT_2)
}

/// Fit the first-order time constant to the largest PWM step of the record
/// (paper Fig. 6). The window runs from the previous PWM change (or the start)
/// to the next one (or the end).
///
/// Refuses, naming the line: time that does not increase, a record with no
/// PWM step, a step with fewer than [`MIN_BEFORE`] samples before or
/// [`MIN_AFTER`] after it, and a speed that does not change (less than
/// [`MIN_CHANGE_SIGMAS`] noise standard deviations).
pub fn fit_motor_step(data: &MotorStepData) -> Result<MotorStepFit> {
    check_columns(
        &[
            ("t_s", &data.t_s),
            ("pwm_us", &data.pwm_us),
            ("omega_rad_s", &data.omega_rad_s),
        ],
        &data.lines,
    )?;
    let n = data.t_s.len();
    let need = MIN_BEFORE + MIN_AFTER;
    if n < need {
        return Err(IdentifyError::TooFewPoints {
            what: "motor step response (paper Fig. 6)".into(),
            need,
            got: n,
        });
    }
    for k in 1..n {
        if data.t_s[k] <= data.t_s[k - 1] {
            return Err(IdentifyError::BadData(format!(
                "line {}: time {} s does not increase (previous line {} s)",
                data.lines[k],
                data.t_s[k],
                data.t_s[k - 1]
            )));
        }
    }
    let jumps: Vec<f64> = data.pwm_us.windows(2).map(|w| w[1] - w[0]).collect();
    let (k_step, jump) = jumps
        .iter()
        .enumerate()
        .map(|(i, d)| (i + 1, *d))
        .max_by(|a, b| a.1.abs().total_cmp(&b.1.abs()))
        .unwrap_or((0, 0.0));
    if jump.abs() < MIN_STEP_US {
        return Err(IdentifyError::BadData(format!(
            "no PWM step: pwm_us stays at {} us on every line (a change of at least {MIN_STEP_US} us is needed)",
            data.pwm_us[0]
        )));
    }
    let start = (1..k_step)
        .rev()
        .find(|&i| (data.pwm_us[i] - data.pwm_us[i - 1]).abs() >= MIN_STEP_US)
        .unwrap_or(0);
    let end = (k_step + 1..n)
        .find(|&i| (data.pwm_us[i] - data.pwm_us[i - 1]).abs() >= MIN_STEP_US)
        .unwrap_or(n);
    let (before, after) = (k_step - start, end - k_step);
    if before < MIN_BEFORE || after < MIN_AFTER {
        return Err(IdentifyError::TooFewPoints {
            what: format!(
                "motor step at line {} ({} samples before it, {} after): a step needs {MIN_BEFORE} before and \
                 {MIN_AFTER} after",
                data.lines[k_step], before, after
            ),
            need: MIN_BEFORE + MIN_AFTER,
            got: before + after,
        });
    }
    let t = &data.t_s[start..end];
    let w = &data.omega_rad_s[start..end];
    let ks = k_step - start;
    let omega_i = w[..ks].iter().sum::<f64>() / ks as f64;
    let tail = &w[ks + (after * 4) / 5..];
    let omega_f = tail.iter().sum::<f64>() / tail.len() as f64;
    let sigma = noise_std(&w[..ks]).max(noise_std(tail));
    let change = omega_f - omega_i;
    if change.abs() <= MIN_CHANGE_SIGMAS * sigma || change.abs() <= 1e-9 * omega_f.abs().max(omega_i.abs()) {
        return Err(IdentifyError::BadData(format!(
            "the PWM steps {} -> {} us at line {} but the speed does not change ({omega_i:.2} -> {omega_f:.2} rad/s, \
             noise {sigma:.2} rad/s): no time constant to fit (is the motor in its dead zone, Table I?)",
            data.pwm_us[k_step - 1],
            data.pwm_us[k_step],
            data.lines[k_step]
        )));
    }
    let dt = (t[t.len() - 1] - t[0]) / (t.len() - 1) as f64;
    let target = omega_i + 0.632 * change;
    let t63 = (ks..t.len())
        .find(|&i| (w[i] - target) * change.signum() >= 0.0)
        .map_or(t[t.len() - 1], |i| t[i]);
    let tau0 = (t63 - t[ks]).max(dt);
    let p0 = DVector::from_vec(vec![omega_i, omega_f, tau0, t[ks] - 0.5 * dt]);
    let m = t.len();
    let residual = |p: &DVector<f64>| {
        if p[2] <= 0.0 {
            return DVector::from_element(m, f64::NAN);
        }
        DVector::from_iterator(m, t.iter().zip(w).map(|(t, w)| step_model(p.as_slice(), *t) - w))
    };
    let jacobian = |p: &DVector<f64>| {
        DMatrix::from_fn(m, 4, |i, k| {
            let ti = t[i];
            if ti < p[3] {
                return if k == 0 { 1.0 } else { 0.0 };
            }
            let e = (-(ti - p[3]) / p[2]).exp();
            let d = p[1] - p[0];
            match k {
                0 => e,
                1 => 1.0 - e,
                2 => -d * e * (ti - p[3]) / (p[2] * p[2]),
                _ => -d * e / p[2],
            }
        })
    };
    let fit = levenberg_marquardt(residual, jacobian, p0, &LmOptions::default())
        .map_err(|e| lm_error("first-order step fit (paper Fig. 6)", e))?;
    let p = &fit.params;
    let pwm_i = data.pwm_us[k_step - 1];
    let pwm_f = data.pwm_us[k_step];
    Ok(MotorStepFit {
        tau_s: p[2],
        tau_std_s: fit.std_error(2),
        omega_initial_rad_s: p[0],
        omega_final_rad_s: p[1],
        pwm_initial_us: pwm_i,
        pwm_final_us: pwm_f,
        gain_rad_s_per_us: (p[1] - p[0]) / (pwm_f - pwm_i),
        step_time_s: t[ks],
        onset_s: p[3],
        delay_s: p[3] - t[ks],
        onset_std_s: fit.std_error(3),
        rms_residual_rad_s: fit.rms(),
        n_points: m,
        settled: t[m - 1] - p[3] >= 3.0 * p[2],
        window_rows: [start, end - 1],
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn response(tau: f64, t0: f64, dt: f64, n: usize) -> Vec<(f64, f64, f64)> {
        (0..n)
            .map(|k| {
                let t = k as f64 * dt;
                let pwm = if t >= t0 { 1300.0 } else { 1250.0 };
                let w = if t < t0 {
                    400.0
                } else {
                    400.0 + 120.0 * (1.0 - (-(t - t0) / tau).exp())
                };
                (t, pwm, w)
            })
            .collect()
    }

    #[test]
    fn exact_response_gives_back_tau() {
        let fit = fit_motor_step(&MotorStepData::from_samples(&response(0.162, 0.5, 0.01, 200))).unwrap();
        assert!((fit.tau_s - 0.162).abs() < 1e-6, "{fit:?}");
        assert!((fit.gain_rad_s_per_us - 2.4).abs() < 1e-6 && fit.settled);
    }

    #[test]
    fn refuses_no_step_no_change_and_short_records() {
        let flat: Vec<(f64, f64, f64)> = (0..50).map(|k| (k as f64 * 0.01, 1300.0, 450.0)).collect();
        let e = fit_motor_step(&MotorStepData::from_samples(&flat))
            .unwrap_err()
            .to_string();
        assert!(e.contains("no PWM step"), "{e}");
        let dead: Vec<(f64, f64, f64)> = (0..50)
            .map(|k| (k as f64 * 0.01, if k < 20 { 1000.0 } else { 1100.0 }, 0.0))
            .collect();
        let e = fit_motor_step(&MotorStepData::from_samples(&dead))
            .unwrap_err()
            .to_string();
        assert!(e.contains("does not change") && e.contains("line 22"), "{e}");
        let mut r = response(0.162, 0.5, 0.01, 100);
        r[30].0 = r[29].0;
        let e = fit_motor_step(&MotorStepData::from_samples(&r))
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 32") && e.contains("does not increase"), "{e}");
        let late = response(0.162, 0.975, 0.01, 100);
        let e = fit_motor_step(&MotorStepData::from_samples(&late))
            .unwrap_err()
            .to_string();
        assert!(e.contains("after"), "{e}");
    }
}
