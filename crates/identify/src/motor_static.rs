//! The motors' static curve, paper section II-D: the dead zone PWM_d of
//! Table I, the second-order polynomial of Fig. 5 fitted to tachometer points
//! above it, and its linearization at hover (Table II):
//!
//! ```text
//! ω_ss(PWM) = 0                          PWM < PWM_d         (Table I)
//! ω_ss(PWM) = c0 + c1 PWM + c2 PWM²      above               (Fig. 5)
//! ω0 = sqrt(m g0 / (4 K_T))              hover speed (docs/paper-gaps.md: the paper omits the root)
//! ω_ss(PWM_0) = ω0,  k_i = dω_ss/dPWM at PWM_0              (Table II)
//! ```
//!
//! The dead zone follows the paper's procedure ("the PWM signal is increased
//! until the motor starts to spin"): the lowest PWM at which the motor spins.
//! When the fitted polynomial crosses zero between the last stopped and the
//! first spinning point (a curve that starts continuously), that crossing is
//! the dead zone instead. Points beyond the polynomial's vertex (where the
//! motor saturates, docs/paper-gaps.md) are left out of the fit.

use crate::error::{IdentifyError, Result, check_columns};
use crate::fragment::{toml_array, toml_float};
use crate::table::Table;
use hoverlab_model::Vehicle;
use nalgebra::{DMatrix, DVector, Matrix3, Vector3};
use serde::Serialize;

/// Fewest spinning points for the three polynomial coefficients plus one residual degree of freedom (paper Table I, Fig. 5, Table II).
pub const MIN_POLY_POINTS: usize = 4;
/// Fewest distinct spinning PWM values (a polynomial through fewer is not determined) (paper Table I, Fig. 5, Table II).
pub const MIN_DISTINCT_PWM: usize = 3;
/// Cap on the fit / drop-points-beyond-the-vertex rounds.
const MAX_TRIM_ROUNDS: usize = 10;

/// Tachometer points of paper Fig. 5: (motor, PWM, steady speed).
#[derive(Clone, Debug, Default)]
pub struct MotorStaticData {
    /// Motor number 1–4 (paper: M1 front, M2 left, M3 rear, M4 right).
    pub motor: Vec<u8>,
    /// PWM pulse width (µs).
    pub pwm_us: Vec<f64>,
    /// Steady angular speed read by the tachometer (rad/s); 0 when the motor does not spin.
    pub omega_rad_s: Vec<f64>,
    /// File line of each point.
    pub lines: Vec<usize>,
}

impl MotorStaticData {
    /// The columns read from a CSV file (paper Table I, Fig. 5, Table II).
    pub const COLUMNS: &'static str = "motor,pwm_us,omega_rad_s";

    /// Read `motor,pwm_us,omega_rad_s` (by name); `motor` is 1–4 or `M1`–`M4` (paper Table I, Fig. 5, Table II).
    pub fn from_csv(text: &str) -> Result<Self> {
        let table = Table::parse(text, Self::COLUMNS)?;
        let [pwm_us, omega_rad_s] = table.columns(["pwm_us", "omega_rad_s"])?;
        let labels = table.text_column("motor")?;
        let lines = table.lines();
        let motor = labels
            .iter()
            .zip(&lines)
            .map(|(s, line)| {
                let digits = s.trim_start_matches(['M', 'm']);
                let n: f64 = digits.parse().map_err(|_| IdentifyError::NotANumber {
                    line: *line,
                    column: "motor".into(),
                    text: s.clone(),
                })?;
                if n.fract() != 0.0 || !(1.0..=4.0).contains(&n) {
                    return Err(IdentifyError::BadData(format!(
                        "line {line}: motor `{s}`: the vehicle has motors 1 to 4 (M1 front, M2 left, M3 rear, M4 right)"
                    )));
                }
                Ok(n as u8)
            })
            .collect::<Result<Vec<u8>>>()?;
        Ok(MotorStaticData {
            motor,
            pwm_us,
            omega_rad_s,
            lines,
        })
    }

    /// Points `(motor, pwm_us, omega_rad_s)` not from a file (line numbers as if under a header) (paper Table I, Fig. 5, Table II).
    pub fn from_points(points: &[(u8, f64, f64)]) -> Self {
        MotorStaticData {
            motor: points.iter().map(|p| p.0).collect(),
            pwm_us: points.iter().map(|p| p.1).collect(),
            omega_rad_s: points.iter().map(|p| p.2).collect(),
            lines: (2..points.len() + 2).collect(),
        }
    }

    /// The points as CSV with the header `motor,pwm_us,omega_rad_s` (paper Table I, Fig. 5, Table II).
    pub fn to_csv(&self) -> String {
        let mut s = format!("{}\n", Self::COLUMNS);
        for i in 0..self.motor.len() {
            s.push_str(&format!(
                "{},{},{}\n",
                self.motor[i], self.pwm_us[i], self.omega_rad_s[i]
            ));
        }
        s
    }
}

/// Tuning of [`fit_motor_static`] (paper Table I, Fig. 5, Table II).
#[derive(Clone, Copy, Debug)]
pub struct MotorStaticOptions {
    /// A tachometer reading above this counts as spinning (rad/s). Default 10:
    /// well above a stopped propeller's reading, well below the ≈ 200 rad/s at
    /// which the prototype's motors start (Fig. 5).
    pub spin_threshold_rad_s: f64,
}

impl Default for MotorStaticOptions {
    fn default() -> Self {
        MotorStaticOptions {
            spin_threshold_rad_s: 10.0,
        }
    }
}

/// How the dead zone was located (paper Table I, Fig. 5, Table II).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum DeadZoneMethod {
    /// The lowest PWM at which the motor spins (the paper's procedure, Table I).
    FirstSpin,
    /// The fitted polynomial's zero crossing, between the last stopped and the first spinning point.
    CurveRoot,
}

/// One motor's identified static curve (Table I, Fig. 5, Table II).
#[derive(Clone, Debug, Serialize)]
pub struct MotorStatic {
    /// Motor number 1–4.
    pub motor: u8,
    /// Dead zone PWM_d (µs), paper Table I.
    pub dead_zone_us: f64,
    /// How [`Self::dead_zone_us`] was found.
    pub dead_zone_method: DeadZoneMethod,
    /// The highest PWM with the motor stopped and the lowest with it spinning
    /// (µs): the dead zone lies between; their gap is the resolution of the sweep.
    pub dead_zone_bracket_us: [f64; 2],
    /// Operating point PWM_0 (µs) where ω_ss = ω0, paper Table II.
    pub pwm0_us: f64,
    /// Standard error of PWM_0 (µs), from the polynomial's covariance.
    pub pwm0_std_us: f64,
    /// Static gain k_i = dω_ss/dPWM at PWM_0 ((rad/s)/µs), paper Table II.
    pub gain_rad_s_per_us: f64,
    /// Standard error of k_i ((rad/s)/µs).
    pub gain_std_rad_s_per_us: f64,
    /// Polynomial `ω = c0 + c1 PWM + c2 PWM²` (PWM in µs, ω in rad/s), paper Fig. 5.
    pub poly: [f64; 3],
    /// Standard errors of the polynomial coefficients.
    pub poly_std: [f64; 3],
    /// PWM of the polynomial's vertex (µs), where the curve saturates.
    pub vertex_pwm_us: f64,
    /// Speed at the vertex (rad/s): the model's `omega_max_rad_s`.
    pub vertex_omega_rad_s: f64,
    /// True when the vertex lies inside the measured PWM range (saturation seen, not extrapolated).
    pub vertex_in_data: bool,
    /// Root-mean-square speed residual of the polynomial (rad/s).
    pub rms_residual_rad_s: f64,
    /// Spinning points used in the polynomial fit.
    pub n_fit: usize,
    /// Points with the motor stopped.
    pub n_stopped: usize,
    /// Spinning points left out beyond the vertex (saturated).
    pub n_saturated: usize,
}

impl MotorStatic {
    /// ω_ss of the fitted curve (rad/s) at `pwm_us`: 0 below the dead zone, (paper Table I, Fig. 5, Table II)
    /// the polynomial up to its vertex, constant beyond.
    pub fn omega_ss(&self, pwm_us: f64) -> f64 {
        if pwm_us < self.dead_zone_us {
            return 0.0;
        }
        let p = if self.poly[2] < 0.0 {
            pwm_us.min(self.vertex_pwm_us)
        } else {
            pwm_us
        };
        (self.poly[0] + self.poly[1] * p + self.poly[2] * p * p).max(0.0)
    }
}

/// The static curves of the motors in the data, and the hover speed used (paper Table I, Fig. 5, Table II).
#[derive(Clone, Debug, Serialize)]
pub struct MotorStaticFit {
    /// Hover speed ω0 = sqrt(m g0 / (4 K_T)) from the vehicle (rad/s).
    pub omega0_rad_s: f64,
    /// The spin threshold used (rad/s).
    pub spin_threshold_rad_s: f64,
    /// One entry per motor present in the data, in motor order.
    pub motors: Vec<MotorStatic>,
}

impl MotorStaticFit {
    /// Write the identified motors into a vehicle (motors not in the data keep their values) (paper Table I, Fig. 5, Table II).
    pub fn apply(&self, vehicle: &mut Vehicle) {
        for m in &self.motors {
            let i = m.motor as usize - 1;
            vehicle.motors.dead_zone_us[i] = m.dead_zone_us;
            vehicle.motors.pwm0_us[i] = m.pwm0_us;
            vehicle.motors.gain_rad_s_per_us[i] = m.gain_rad_s_per_us;
        }
        if let Some(w) = self.omega_max_rad_s() {
            vehicle.motors.omega_max_rad_s = w;
        }
    }

    /// Mean vertex speed of the motors, when every motor's vertex was seen in (paper Table I, Fig. 5, Table II)
    /// the data (else `None`: an extrapolated vertex is not trusted).
    pub fn omega_max_rad_s(&self) -> Option<f64> {
        if self.motors.is_empty() || self.motors.iter().any(|m| !m.vertex_in_data) {
            return None;
        }
        Some(self.motors.iter().map(|m| m.vertex_omega_rad_s).sum::<f64>() / self.motors.len() as f64)
    }

    /// The `[motors]` fragment (Table I and II fields). The arrays hold four
    /// motors: those not in the data keep `base`'s values, as a comment says.
    pub fn toml_fragment(&self, base: &Vehicle) -> String {
        let mut v = base.clone();
        self.apply(&mut v);
        let missing: Vec<String> = (1..=4u8)
            .filter(|k| !self.motors.iter().any(|m| m.motor == *k))
            .map(|k| format!("M{k}"))
            .collect();
        let mut out = format!(
            "# motors, paper Table I (dead zone) and Table II (linearized at hover, omega0 = {} rad/s)\n",
            toml_float(self.omega0_rad_s)
        );
        if !missing.is_empty() {
            out.push_str(&format!(
                "# {} not in the data: values kept from the vehicle file\n",
                missing.join(", ")
            ));
        }
        out.push_str("[motors]\n");
        out.push_str(&format!("dead_zone_us = {}\n", toml_array(&v.motors.dead_zone_us)));
        out.push_str(&format!("pwm0_us = {}\n", toml_array(&v.motors.pwm0_us)));
        out.push_str(&format!(
            "gain_rad_s_per_us = {}\n",
            toml_array(&v.motors.gain_rad_s_per_us)
        ));
        match self.omega_max_rad_s() {
            Some(w) => out.push_str(&format!(
                "omega_max_rad_s = {}  # mean vertex of the fitted curves\n",
                toml_float(w)
            )),
            None => out.push_str("# omega_max_rad_s not set: the curves' vertices lie beyond the measured PWM range\n"),
        }
        out
    }
}

/// Identify each motor's dead zone, static polynomial and hover linearization
/// (paper Table I, Fig. 5, Table II); the hover speed comes from `vehicle`'s
/// mass, g0 and K_T.
///
/// Refuses, naming motor and line: a negative speed, a motor that stops again
/// above a PWM where it spun (non-monotonic), no stopped point (the dead zone
/// is not bracketed), fewer than [`MIN_POLY_POINTS`] spinning points or
/// [`MIN_DISTINCT_PWM`] PWM values, and a hover speed outside the measured speeds.
pub fn fit_motor_static(
    data: &MotorStaticData,
    vehicle: &Vehicle,
    options: &MotorStaticOptions,
) -> Result<MotorStaticFit> {
    let omega0 = vehicle.hover_omega_rad_s();
    check_columns(
        &[("pwm_us", &data.pwm_us), ("omega_rad_s", &data.omega_rad_s)],
        &data.lines,
    )?;
    if data.motor.len() != data.lines.len() {
        return Err(IdentifyError::BadData(format!(
            "column `motor` has {} values for {} lines",
            data.motor.len(),
            data.lines.len()
        )));
    }
    if let Some(i) = data.motor.iter().position(|m| !(1..=4).contains(m)) {
        return Err(IdentifyError::BadData(format!(
            "line {}: motor {}: the vehicle has motors 1 to 4 (M1 front, M2 left, M3 rear, M4 right)",
            data.lines[i], data.motor[i]
        )));
    }
    if !(omega0.is_finite() && omega0 > 0.0) {
        return Err(IdentifyError::BadData(format!(
            "the vehicle's hover speed sqrt(m g0 / (4 K_T)) = {omega0} rad/s is not a positive number"
        )));
    }
    if data.motor.is_empty() {
        return Err(IdentifyError::TooFewPoints {
            what: "motor static curve (paper Fig. 5)".into(),
            need: MIN_POLY_POINTS + 1,
            got: 0,
        });
    }
    let mut motors = Vec::new();
    for k in 1..=4u8 {
        let idx: Vec<usize> = (0..data.motor.len()).filter(|&i| data.motor[i] == k).collect();
        if idx.is_empty() {
            continue;
        }
        motors.push(fit_one(k, &idx, data, omega0, options)?);
    }
    Ok(MotorStaticFit {
        omega0_rad_s: omega0,
        spin_threshold_rad_s: options.spin_threshold_rad_s,
        motors,
    })
}

/// A polynomial `q0 + q1 x + q2 x²` in the scaled PWM `x = (PWM − mean) / scale`.
struct ScaledPoly {
    q: Vector3<f64>,
    cov: Matrix3<f64>,
    mean: f64,
    scale: f64,
    rms: f64,
}

impl ScaledPoly {
    fn pwm(&self, x: f64) -> f64 {
        self.mean + self.scale * x
    }
    fn eval(&self, x: f64) -> f64 {
        self.q[0] + self.q[1] * x + self.q[2] * x * x
    }
    fn slope(&self, x: f64) -> f64 {
        self.q[1] + 2.0 * self.q[2] * x
    }
    /// The x where the curve rises through `level` (positive slope), if any.
    fn rising_root(&self, level: f64) -> Option<f64> {
        let (a, b, c) = (self.q[2], self.q[1], self.q[0] - level);
        if a.abs() <= 1e-12 * b.abs() {
            return (b > 0.0).then(|| -c / b);
        }
        let disc = b * b - 4.0 * a * c;
        if disc < 0.0 {
            return None;
        }
        let s = disc.sqrt();
        [(-b - s) / (2.0 * a), (-b + s) / (2.0 * a)]
            .into_iter()
            .find(|x| self.slope(*x) > 0.0)
    }
    /// Coefficients in raw PWM (µs) and their covariance.
    fn raw(&self) -> (Vector3<f64>, Matrix3<f64>) {
        let (m, s) = (self.mean, self.scale);
        #[rustfmt::skip]
        let t = Matrix3::new(
            1.0, -m / s, m * m / (s * s),
            0.0, 1.0 / s, -2.0 * m / (s * s),
            0.0, 0.0, 1.0 / (s * s),
        );
        (t * self.q, t * self.cov * t.transpose())
    }
}

fn poly_fit(pwm: &[f64], omega: &[f64]) -> Option<ScaledPoly> {
    let n = pwm.len();
    let mean = pwm.iter().sum::<f64>() / n as f64;
    let scale = (pwm.iter().map(|p| (p - mean).powi(2)).sum::<f64>() / n as f64).sqrt();
    if scale <= 0.0 {
        return None;
    }
    let x = DMatrix::from_fn(n, 3, |i, k| ((pwm[i] - mean) / scale).powi(k as i32));
    let y = DVector::from_column_slice(omega);
    let xtx = x.transpose() * &x;
    let inv = xtx.cholesky()?.inverse();
    let q = &inv * (x.transpose() * &y);
    let r = &x * &q - y;
    let s2 = r.norm_squared() / (n as f64 - 3.0);
    Some(ScaledPoly {
        q: Vector3::new(q[0], q[1], q[2]),
        cov: Matrix3::from_fn(|i, j| inv[(i, j)] * s2),
        mean,
        scale,
        rms: (r.norm_squared() / n as f64).sqrt(),
    })
}

fn fit_one(
    motor: u8,
    idx: &[usize],
    data: &MotorStaticData,
    omega0: f64,
    options: &MotorStaticOptions,
) -> Result<MotorStatic> {
    let thr = options.spin_threshold_rad_s;
    let mut pts: Vec<(f64, f64, usize)> = idx
        .iter()
        .map(|&i| (data.pwm_us[i], data.omega_rad_s[i], data.lines[i]))
        .collect();
    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
    if let Some(p) = pts.iter().find(|p| p.1 < 0.0) {
        return Err(IdentifyError::BadData(format!(
            "line {}: motor {motor}: speed {} rad/s is negative; the tachometer reads |omega|",
            p.2, p.1
        )));
    }
    let Some(first_spin) = pts.iter().find(|p| p.1 > thr).copied() else {
        return Err(IdentifyError::BadData(format!(
            "motor {motor}: never spins in the data (every speed is at most {thr} rad/s, up to {} us): \
             raise the PWM past the dead zone",
            pts.last().map_or(0.0, |p| p.0)
        )));
    };
    if let Some(stop) = pts.iter().find(|p| p.1 <= thr && p.0 > first_spin.0) {
        return Err(IdentifyError::BadData(format!(
            "motor {motor}: spins at {} us (line {}) but reads {} rad/s at {} us (line {}): the static curve \
             must rise with the PWM above the dead zone (Fig. 5); check the motor column and the order of the sweep",
            first_spin.0, first_spin.2, stop.1, stop.0, stop.2
        )));
    }
    let stopped: Vec<&(f64, f64, usize)> = pts.iter().filter(|p| p.1 <= thr).collect();
    let Some(last_stop) = stopped
        .iter()
        .map(|p| p.0)
        .filter(|p| *p < first_spin.0)
        .reduce(f64::max)
    else {
        return Err(IdentifyError::BadData(format!(
            "motor {motor}: spins at every PWM in the data (lowest {} us, line {}): the dead zone (Table I) needs \
             a point below it where the motor stands still",
            first_spin.0, first_spin.2
        )));
    };
    let spinning: Vec<(f64, f64)> = pts.iter().filter(|p| p.1 > thr).map(|p| (p.0, p.1)).collect();
    let what = format!("motor {motor}: polynomial of Fig. 5 over the spinning points");
    // Fit; drop points beyond the vertex (saturated) and refit until stable.
    let mut used = spinning.clone();
    let mut poly;
    let mut rounds = 0;
    loop {
        rounds += 1;
        if used.len() < MIN_POLY_POINTS {
            return Err(IdentifyError::TooFewPoints {
                what: what.clone(),
                need: MIN_POLY_POINTS,
                got: used.len(),
            });
        }
        let mut distinct: Vec<f64> = used.iter().map(|p| p.0).collect();
        distinct.dedup();
        if distinct.len() < MIN_DISTINCT_PWM {
            return Err(IdentifyError::BadData(format!(
                "{what}: only {} distinct PWM value(s); a second-order polynomial needs at least {MIN_DISTINCT_PWM}",
                distinct.len()
            )));
        }
        let (p, w): (Vec<f64>, Vec<f64>) = used.iter().copied().unzip();
        poly =
            poly_fit(&p, &w).ok_or_else(|| IdentifyError::BadData(format!("{what}: the PWM values are all equal")))?;
        let vertex = poly.pwm(-poly.q[1] / (2.0 * poly.q[2]));
        let keep: Vec<(f64, f64)> = if poly.q[2] < 0.0 {
            spinning.iter().copied().filter(|p| p.0 <= vertex).collect()
        } else {
            spinning.clone()
        };
        if keep.len() == used.len() || rounds >= MAX_TRIM_ROUNDS {
            break;
        }
        used = keep;
    }
    let n_saturated = spinning.len() - used.len();
    let min_w = used.iter().map(|p| p.1).fold(f64::INFINITY, f64::min);
    let max_w = used.iter().map(|p| p.1).fold(f64::NEG_INFINITY, f64::max);
    if !(min_w..=max_w).contains(&omega0) {
        return Err(IdentifyError::BadData(format!(
            "motor {motor}: the hover speed omega0 = sqrt(m g0 / (4 K_T)) = {omega0:.1} rad/s lies outside the \
             measured speeds {min_w:.1} to {max_w:.1} rad/s; the linearization (Table II) would extrapolate: \
             measure around hover, or check the vehicle's mass and K_T"
        )));
    }
    let x0 = poly.rising_root(omega0).ok_or_else(|| {
        IdentifyError::BadData(format!(
            "motor {motor}: the fitted polynomial does not rise through omega0 = {omega0:.1} rad/s"
        ))
    })?;
    let slope = poly.slope(x0);
    // Delta method: dx0/dq = −[1, x0, x0²] / f'(x0); d f'(x0)/dq = [0, 1, 2 x0] + 2 q2 dx0/dq.
    let basis = Vector3::new(1.0, x0, x0 * x0);
    let dx0 = -basis / slope;
    let dslope = Vector3::new(0.0, 1.0, 2.0 * x0) + dx0 * (2.0 * poly.q[2]);
    let var_x0 = (dx0.transpose() * poly.cov * dx0)[0];
    let var_slope = (dslope.transpose() * poly.cov * dslope)[0];
    let (raw, raw_cov) = poly.raw();
    let vertex_x = -poly.q[1] / (2.0 * poly.q[2]);
    let (vertex_pwm, vertex_omega) = if poly.q[2] < 0.0 {
        (poly.pwm(vertex_x), poly.eval(vertex_x))
    } else {
        (f64::INFINITY, f64::INFINITY)
    };
    let max_pwm = spinning.last().map_or(first_spin.0, |p| p.0);
    // Dead zone: the curve's zero crossing if it falls inside the bracket, else the first spin.
    let (dead_zone_us, dead_zone_method) = match poly.rising_root(0.0).map(|x| poly.pwm(x)) {
        Some(root) if root > last_stop && root <= first_spin.0 => (root, DeadZoneMethod::CurveRoot),
        _ => (first_spin.0, DeadZoneMethod::FirstSpin),
    };
    Ok(MotorStatic {
        motor,
        dead_zone_us,
        dead_zone_method,
        dead_zone_bracket_us: [last_stop, first_spin.0],
        pwm0_us: poly.pwm(x0),
        pwm0_std_us: poly.scale * var_x0.max(0.0).sqrt(),
        gain_rad_s_per_us: slope / poly.scale,
        gain_std_rad_s_per_us: var_slope.max(0.0).sqrt() / poly.scale,
        poly: [raw[0], raw[1], raw[2]],
        poly_std: [0, 1, 2].map(|i| raw_cov[(i, i)].max(0.0).sqrt()),
        vertex_pwm_us: vertex_pwm,
        vertex_omega_rad_s: vertex_omega,
        vertex_in_data: vertex_pwm <= max_pwm,
        rms_residual_rad_s: poly.rms,
        n_fit: used.len(),
        n_stopped: stopped.len(),
        n_saturated,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A curve through (PWM_0, ω0) with slope k, vertex at ω_max (the form of docs/paper-gaps.md).
    fn curve(pwm_d: f64, pwm0: f64, k: f64, omega0: f64, w_max: f64) -> impl Fn(f64) -> f64 {
        let delta = 2.0 * (w_max - omega0) / k;
        let a = k / (2.0 * delta);
        let pv = pwm0 + delta;
        move |p: f64| {
            if p < pwm_d {
                0.0
            } else {
                w_max - a * (p.min(pv) - pv).powi(2)
            }
        }
    }

    #[test]
    fn exact_curve_gives_back_table_one_and_two() {
        let v = Vehicle::default();
        let w0 = v.hover_omega_rad_s();
        let f = curve(1179.0, 1254.2, 2.53, w0, 1000.0);
        let pts: Vec<(u8, f64, f64)> = (1100..2000).step_by(1).map(|p| (1, p as f64, f(p as f64))).collect();
        let fit = fit_motor_static(&MotorStaticData::from_points(&pts), &v, &Default::default()).unwrap();
        let m = &fit.motors[0];
        assert_eq!(m.dead_zone_us, 1179.0);
        assert!((m.pwm0_us - 1254.2).abs() < 1e-6, "{m:?}");
        assert!((m.gain_rad_s_per_us - 2.53).abs() < 1e-9, "{m:?}");
        assert!((m.vertex_omega_rad_s - 1000.0).abs() < 1e-6 && m.vertex_in_data && m.n_saturated > 0);
        assert!((m.omega_ss(1300.0) - f(1300.0)).abs() < 1e-6);
    }

    #[test]
    fn refuses_unbracketed_non_monotonic_and_sparse_motors() {
        let v = Vehicle::default();
        let o = MotorStaticOptions::default();
        let spin_only: Vec<(u8, f64, f64)> = (0..6)
            .map(|k| (2, 1200.0 + 20.0 * k as f64, 300.0 + 50.0 * k as f64))
            .collect();
        let e = fit_motor_static(&MotorStaticData::from_points(&spin_only), &v, &o)
            .unwrap_err()
            .to_string();
        assert!(e.contains("motor 2") && e.contains("spins at every PWM"), "{e}");
        let mut stops = spin_only.clone();
        stops.insert(0, (2, 1150.0, 0.0));
        stops.push((2, 1400.0, 0.0));
        let e = fit_motor_static(&MotorStaticData::from_points(&stops), &v, &o)
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 9") && e.contains("must rise"), "{e}");
        let sparse = [(3, 1150.0, 0.0), (3, 1200.0, 300.0), (3, 1300.0, 500.0)];
        let e = fit_motor_static(&MotorStaticData::from_points(&sparse), &v, &o).unwrap_err();
        assert!(matches!(e, IdentifyError::TooFewPoints { got: 2, .. }), "{e}");
        let low: Vec<(u8, f64, f64)> = (0..8)
            .map(|k| (1, 1150.0 + 10.0 * k as f64, if k == 0 { 0.0 } else { 100.0 + k as f64 }))
            .collect();
        let e = fit_motor_static(&MotorStaticData::from_points(&low), &v, &o)
            .unwrap_err()
            .to_string();
        assert!(e.contains("hover speed") && e.contains("outside"), "{e}");
    }

    #[test]
    fn motor_labels_are_checked() {
        let d = MotorStaticData::from_csv("motor,pwm_us,omega_rad_s\nM3,1200,0\n2,1300,100\n").unwrap();
        assert_eq!(d.motor, vec![3, 2]);
        let e = MotorStaticData::from_csv("motor,pwm_us,omega_rad_s\n5,1200,0\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 2") && e.contains("motors 1 to 4"), "{e}");
    }
}
