//! Actuators, paper section II-D: per motor
//!
//! ```text
//! PWM command ──► quantizer (integer µs) ──► clamp [pwm_min, pwm_max] ──► dead zone PWM_d
//!             ──► static curve ω_ss(PWM) ──► first-order lag ω̇ = (ω_ss − ω) / τ   (eq. 12)
//! ```
//!
//! The static curve is the paper's "second order polynomial" (Fig. 5) written in
//! vertex form, through the operating point (PWM_0, ω0) with slope k_i there
//! (Table II), saturating at its vertex ω_max:
//!
//! ```text
//! ω_ss(p) = 0                                  p < PWM_d
//!         = max(0, ω_max − α (p − p_v)²)       PWM_d ≤ p < p_v
//!         = ω_max                              p ≥ p_v
//! α = k² / (4 (ω_max − ω0)),   p_v = PWM_0 + k / (2α)
//! ```
//!
//! Linearized at PWM_0 this is eq. (12): `ω / PWM = k_i / (τ s + 1)`.
//!
//! **Quantizer switch.** PWM_0 is a real number (1254.2 µs) while the speed
//! controller only accepts integer µs, so the quantized trim is off by up to
//! 0.5 µs per motor and the vehicle drifts. [`Actuators::quantize`] turns the
//! quantizer off (for trim checks and the paper's linear analysis);
//! [`crate::Plant::step_omega_command`] bypasses the whole PWM chain.

use crate::error::ModelError;
use crate::params::Vehicle;

/// The static curve ω_ss(PWM) of one motor (paper Fig. 5, Tables I–II).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MotorCurve {
    /// Motor number 1..=4 (paper numbering), for error messages.
    pub motor: usize,
    /// Dead zone PWM_d (µs): below it ω_ss = 0 (Table I).
    pub dead_zone_us: f64,
    /// Operating point PWM_0 (µs) (Table II).
    pub pwm0_us: f64,
    /// Slope k_i at PWM_0 ((rad/s)/µs) (Table II).
    pub gain_rad_s_per_us: f64,
    /// Speed at PWM_0 (rad/s): the hover speed ω0.
    pub omega0_rad_s: f64,
    /// Vertex speed ω_max (rad/s): the curve saturates there.
    pub omega_max_rad_s: f64,
    /// Curvature α ((rad/s)/µs²).
    pub alpha: f64,
    /// PWM of the vertex p_v (µs).
    pub vertex_us: f64,
}

impl MotorCurve {
    /// The curve through (PWM_0, ω0) with slope k at PWM_0 and vertex ω_max.
    ///
    /// # Errors
    /// [`ModelError::InvalidArgument`] unless k > 0, ω_max > ω0 > 0 and PWM_d < PWM_0.
    pub fn new(
        motor: usize,
        dead_zone_us: f64,
        pwm0_us: f64,
        gain_rad_s_per_us: f64,
        omega0_rad_s: f64,
        omega_max_rad_s: f64,
    ) -> Result<Self, ModelError> {
        crate::error::positive_arg("gain_rad_s_per_us", gain_rad_s_per_us)?;
        crate::error::positive_arg("omega0_rad_s", omega0_rad_s)?;
        crate::error::positive_arg("omega_max_rad_s - omega0_rad_s", omega_max_rad_s - omega0_rad_s)?;
        crate::error::positive_arg("pwm0_us - dead_zone_us", pwm0_us - dead_zone_us)?;
        Ok(Self::unchecked(
            motor,
            dead_zone_us,
            pwm0_us,
            gain_rad_s_per_us,
            omega0_rad_s,
            omega_max_rad_s,
        ))
    }

    fn unchecked(motor: usize, dead_zone_us: f64, pwm0_us: f64, k: f64, omega0: f64, omega_max: f64) -> Self {
        let alpha = k * k / (4.0 * (omega_max - omega0));
        MotorCurve {
            motor,
            dead_zone_us,
            pwm0_us,
            gain_rad_s_per_us: k,
            omega0_rad_s: omega0,
            omega_max_rad_s: omega_max,
            alpha,
            vertex_us: pwm0_us + k / (2.0 * alpha),
        }
    }

    /// The curve of motor `i` (0-based index, motor `i + 1`) of a vehicle, with ω0 the hover speed.
    ///
    /// Does not validate: an invalid vehicle (see [`Vehicle::validate`]) gives a meaningless curve.
    pub fn from_vehicle(v: &Vehicle, i: usize) -> Self {
        let m = &v.motors;
        let i = i.min(3);
        Self::unchecked(
            i + 1,
            m.dead_zone_us[i],
            m.pwm0_us[i],
            m.gain_rad_s_per_us[i],
            v.hover_omega_rad_s(),
            m.omega_max_rad_s,
        )
    }

    /// Steady-state speed ω_ss(PWM) (rad/s) for a PWM already clamped (µs); 0 below the dead zone.
    ///
    /// # Example
    /// ```
    /// use hoverlab_model::{Vehicle, actuators::MotorCurve};
    /// let v = Vehicle::default();
    /// let c = MotorCurve::from_vehicle(&v, 0);
    /// assert!((c.omega_ss(1254.2) - v.hover_omega_rad_s()).abs() < 1e-9);
    /// assert_eq!(c.omega_ss(1178.9), 0.0);
    /// ```
    pub fn omega_ss(&self, pwm_us: f64) -> f64 {
        if pwm_us.is_nan() || pwm_us < self.dead_zone_us {
            return 0.0; // below the dead zone (or NaN): the motor does not spin
        }
        let p = pwm_us.min(self.vertex_us);
        (self.omega_max_rad_s - self.alpha * (p - self.vertex_us).powi(2)).max(0.0)
    }

    /// Slope dω_ss/dPWM ((rad/s)/µs) at `pwm_us`: k_i at PWM_0, 0 in the dead zone and past the vertex.
    pub fn slope(&self, pwm_us: f64) -> f64 {
        if pwm_us.is_nan() || pwm_us < self.dead_zone_us || pwm_us >= self.vertex_us || self.omega_ss(pwm_us) <= 0.0 {
            0.0
        } else {
            -2.0 * self.alpha * (pwm_us - self.vertex_us)
        }
    }

    /// Lowest speed the motor spins at: ω_ss(PWM_d) (rad/s). Speeds in (0, this) are not reachable.
    pub fn omega_min_spinning_rad_s(&self) -> f64 {
        self.omega_ss(self.dead_zone_us)
    }

    /// Inverse of the static curve: the PWM (µs, unquantized) that gives `omega_rad_s` in steady state.
    ///
    /// `0` maps to `PWM_d − 1` (any PWM below the dead zone stops the motor). On the
    /// rising branch `p = p_v − sqrt((ω_max − ω) / α)`; ω_max maps to the vertex p_v.
    ///
    /// # Errors
    /// [`ModelError::UnreachableSpeed`] for a speed that is negative, NaN, above ω_max,
    /// or in the gap (0, ω_ss(PWM_d)) the dead zone's jump leaves.
    pub fn pwm_for_omega_us(&self, omega_rad_s: f64) -> Result<f64, ModelError> {
        let min = self.omega_min_spinning_rad_s();
        if omega_rad_s == 0.0 {
            return Ok(self.dead_zone_us - 1.0);
        }
        if omega_rad_s.is_nan() || omega_rad_s < min || omega_rad_s > self.omega_max_rad_s {
            return Err(ModelError::UnreachableSpeed {
                motor: self.motor,
                omega_rad_s,
                min_rad_s: min,
                max_rad_s: self.omega_max_rad_s,
            });
        }
        let p = self.vertex_us - ((self.omega_max_rad_s - omega_rad_s) / self.alpha).sqrt();
        Ok(p.max(self.dead_zone_us))
    }
}

/// Round a PWM pulse to the integer µs the speed controller accepts (paper section
/// II-D: "the function used to set the PWM signal only accepts integer values").
/// Rounds to the nearest integer, halves away from zero.
pub fn quantize_us(pwm_us: f64) -> f64 {
    pwm_us.round()
}

/// The four motors' PWM chain and lag (paper section II-D).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Actuators {
    /// Static curves of M1..M4.
    pub curves: [MotorCurve; 4],
    /// Lowest PWM (µs).
    pub pwm_min_us: f64,
    /// Highest PWM (µs).
    pub pwm_max_us: f64,
    /// Time constant τ of eq. (12) (s).
    pub tau_s: f64,
    /// Apply the integer-µs quantizer (default `true`). Switch off to drive the
    /// plant with exact, real-valued PWM (e.g. the trim PWM_0 = 1254.2 µs).
    pub quantize: bool,
    /// Per-motor factor on τ (motor `i` lags with `tau_s · tau_scale[i]`); default 1 (a
    /// Monte Carlo trial draws them, `hoverlab_sim::uncertainty`).
    pub tau_scale: [f64; 4],
    /// Factor on every motor's steady-state speed ω_ss (battery sag: the supply voltage
    /// falls, and with it the speed each PWM gives); default 1.
    pub omega_scale: f64,
}

impl Actuators {
    /// The vehicle's actuators, quantizer on. Does not validate the vehicle.
    pub fn new(v: &Vehicle) -> Self {
        Actuators {
            curves: [0, 1, 2, 3].map(|i| MotorCurve::from_vehicle(v, i)),
            pwm_min_us: v.motors.pwm_min_us,
            pwm_max_us: v.motors.pwm_max_us,
            tau_s: v.motors.tau_s,
            quantize: true,
            tau_scale: [1.0; 4],
            omega_scale: 1.0,
        }
    }

    /// The pulse motor `i` (0-based) receives: quantized (if on) then clamped to
    /// [pwm_min_us, pwm_max_us]. A NaN/inf command gives `None` (no valid pulse).
    pub fn conditioned_pwm_us(&self, i: usize, pwm_us: f64) -> Option<f64> {
        if !pwm_us.is_finite() || i > 3 {
            return None;
        }
        let p = if self.quantize { quantize_us(pwm_us) } else { pwm_us };
        Some(p.clamp(self.pwm_min_us, self.pwm_max_us))
    }

    /// Steady-state speed command ω_ss (rad/s) of every motor for the PWM commands (µs):
    /// quantizer → clamp → dead zone → static curve. A NaN/inf command stops that motor
    /// (the speed controller sees no valid pulse).
    pub fn omega_command_rad_s(&self, pwm_us: &[f64; 4]) -> [f64; 4] {
        let w = [0, 1, 2, 3].map(|i| match self.conditioned_pwm_us(i, pwm_us[i]) {
            Some(p) => self.curves[i].omega_ss(p),
            None => 0.0,
        });
        if self.omega_scale == 1.0 {
            w
        } else {
            w.map(|x| x * self.omega_scale)
        }
    }

    /// Motor lag of eq. (12): `ω̇ = (ω_ss − ω) / τ` (rad/s²).
    pub fn omega_dot(&self, omega_cmd_rad_s: f64, omega_rad_s: f64) -> f64 {
        (omega_cmd_rad_s - omega_rad_s) / self.tau_s
    }

    /// Inverse static curves: the PWM (µs, unquantized) giving each steady-state speed.
    ///
    /// # Errors
    /// [`ModelError::UnreachableSpeed`] for the first motor whose speed the curve cannot give.
    ///
    /// # Example
    /// ```
    /// use hoverlab_model::{Actuators, Vehicle};
    /// let v = Vehicle::default();
    /// let a = Actuators::new(&v);
    /// let pwm = a.pwm_for_omega_us(&[v.hover_omega_rad_s(); 4]).unwrap();
    /// for i in 0..4 { assert!((pwm[i] - v.motors.pwm0_us[i]).abs() < 1e-9); }
    /// ```
    pub fn pwm_for_omega_us(&self, omega_rad_s: &[f64; 4]) -> Result<[f64; 4], ModelError> {
        let mut out = [0.0; 4];
        for (i, o) in out.iter_mut().enumerate() {
            *o = self.curves[i].pwm_for_omega_us(omega_rad_s[i])?;
        }
        Ok(out)
    }

    /// Static gains dω_ss/dPWM at PWM_0 ((rad/s)/µs): the k_i of Table II, by construction.
    pub fn static_gains_at_trim(&self) -> [f64; 4] {
        self.curves.map(|c| c.slope(c.pwm0_us))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_curves_ends_are_the_closed_forms_of_table_ii() {
        // α = k² / (4 (ω_max − ω0)), vertex p_v = PWM_0 + k / (2α): the lowest spinning speed is
        // ω_max − α (PWM_d − p_v)², reached at PWM_d; ω_max is reached at the vertex
        let v = Vehicle::default();
        let a = Actuators::new(&v);
        let (w0, wmax) = (v.hover_omega_rad_s(), v.motors.omega_max_rad_s);
        for i in 0..4 {
            let (k, p0, d) = (
                v.motors.gain_rad_s_per_us[i],
                v.motors.pwm0_us[i],
                v.motors.dead_zone_us[i],
            );
            let alpha = k * k / (4.0 * (wmax - w0));
            let pv = p0 + k / (2.0 * alpha);
            let c = &a.curves[i];
            let w_min = wmax - alpha * (d - pv).powi(2);
            assert!(w_min > 100.0, "{w_min}");
            assert!((c.omega_min_spinning_rad_s() - w_min).abs() < 1e-9 * wmax);
            assert!((c.pwm_for_omega_us(w_min).unwrap() - d).abs() < 1e-6);
            assert!((c.pwm_for_omega_us(wmax).unwrap() - pv).abs() < 1e-9);
            assert!(c.pwm_for_omega_us(wmax * (1.0 + 1e-12)).is_err());
        }
        // Table II's k_i, the slopes at trim
        assert_eq!(
            a.static_gains_at_trim().map(|g| (g * 1e9).round()),
            v.motors.gain_rad_s_per_us.map(|g| (g * 1e9).round())
        );
    }

    #[test]
    fn conditioning_refuses_a_fifth_motor_and_the_speed_scale_scales_every_command() {
        let v = Vehicle::default();
        let mut a = Actuators::new(&v);
        assert_eq!(a.conditioned_pwm_us(4, 1300.0), None);
        assert_eq!(a.conditioned_pwm_us(0, f64::NAN), None);
        let pwm = [1300.0, 1350.0, 1400.0, 1450.0];
        let full = a.omega_command_rad_s(&pwm);
        a.omega_scale = 0.9;
        let sagged = a.omega_command_rad_s(&pwm);
        for i in 0..4 {
            assert!(
                full[i] > 0.0 && (sagged[i] - 0.9 * full[i]).abs() < 1e-9 * full[i],
                "motor {}",
                i + 1
            );
        }
    }

    #[test]
    fn each_curve_is_labelled_with_its_motor_number() {
        let v = Vehicle::default();
        for i in 0..4 {
            assert_eq!(MotorCurve::from_vehicle(&v, i).motor, i + 1);
        }
    }

    #[test]
    fn slope_is_the_curves_derivative_from_the_dead_zone_edge_to_past_the_vertex() {
        // against one-sided finite differences of omega_ss (h = 1e-4 µs, error α h ≈ 1e-7)
        let v = Vehicle::default();
        let h = 1e-4;
        for i in 0..4 {
            let c = MotorCurve::from_vehicle(&v, i);
            let fd = |p: f64| (c.omega_ss(p + h) - c.omega_ss(p)) / h;
            let d = c.dead_zone_us;
            // at the dead zone's edge the motor spins: the rising branch's slope, > 0
            assert!(
                c.slope(d) > 0.0 && (c.slope(d) - fd(d)).abs() < 1e-5,
                "motor {}: {} vs {}",
                i + 1,
                c.slope(d),
                fd(d)
            );
            // inside the dead zone and past the vertex the curve is flat
            for p in [d - 10.0, c.vertex_us + 1.0, c.vertex_us + 300.0] {
                assert_eq!(fd(p), 0.0);
                assert_eq!(c.slope(p), 0.0, "motor {} at {p} us", i + 1);
            }
            for p in [d + 1.0, c.pwm0_us, 0.5 * (c.pwm0_us + c.vertex_us)] {
                assert!((c.slope(p) - fd(p)).abs() < 1e-5, "motor {} at {p} us", i + 1);
            }
            assert_eq!(c.slope(f64::NAN), 0.0);
        }
    }

    #[test]
    fn curve_passes_through_trim_with_table_ii_slope() {
        let v = Vehicle::default();
        let w0 = v.hover_omega_rad_s();
        for i in 0..4 {
            let c = MotorCurve::from_vehicle(&v, i);
            let p0 = v.motors.pwm0_us[i];
            assert!(
                (c.omega_ss(p0) - w0).abs() < 1e-9,
                "motor {}: {}",
                i + 1,
                c.omega_ss(p0)
            );
            // slope by central difference, an independent check of the vertex form
            let h = 1e-3;
            let fd = (c.omega_ss(p0 + h) - c.omega_ss(p0 - h)) / (2.0 * h);
            assert!(
                (fd - v.motors.gain_rad_s_per_us[i]).abs() < 1e-6,
                "motor {}: {fd}",
                i + 1
            );
            assert!((c.slope(p0) - v.motors.gain_rad_s_per_us[i]).abs() < 1e-12);
            // saturates at the vertex
            assert!((c.omega_ss(c.vertex_us) - v.motors.omega_max_rad_s).abs() < 1e-9);
            assert_eq!(c.omega_ss(c.vertex_us + 50.0), v.motors.omega_max_rad_s);
        }
    }

    #[test]
    fn dead_zone_gives_zero_speed() {
        let v = Vehicle::default();
        let a = Actuators::new(&v);
        for i in 0..4 {
            let c = &a.curves[i];
            assert_eq!(c.omega_ss(v.motors.dead_zone_us[i] - 0.5), 0.0);
            assert!(c.omega_ss(v.motors.dead_zone_us[i]) > 0.0);
        }
        assert_eq!(a.omega_command_rad_s(&[1000.0, f64::NAN, 1183.0, -5.0]), [0.0; 4]);
    }

    #[test]
    fn inverse_round_trips_and_refuses_unreachable_speeds() {
        let v = Vehicle::default();
        for i in 0..4 {
            let c = MotorCurve::from_vehicle(&v, i);
            for &p in &[c.dead_zone_us, c.dead_zone_us + 20.0, c.pwm0_us, 1400.0, 1600.0] {
                let w = c.omega_ss(p);
                let back = c.pwm_for_omega_us(w).unwrap();
                assert!((back - p).abs() < 1e-9, "motor {}: {p} -> {w} -> {back}", i + 1);
            }
            assert!((c.pwm_for_omega_us(v.hover_omega_rad_s()).unwrap() - c.pwm0_us).abs() < 1e-9);
            assert_eq!(c.omega_ss(c.pwm_for_omega_us(0.0).unwrap()), 0.0);
            assert!(c.pwm_for_omega_us(-1.0).is_err());
            assert!(c.pwm_for_omega_us(f64::NAN).is_err());
            assert!(c.pwm_for_omega_us(1000.1).is_err());
            assert!(c.pwm_for_omega_us(0.5 * c.omega_min_spinning_rad_s()).is_err());
        }
    }

    #[test]
    fn quantizer_rounds_and_can_be_switched_off() {
        let v = Vehicle::default();
        let mut a = Actuators::new(&v);
        assert_eq!(a.conditioned_pwm_us(0, 1254.2), Some(1254.0));
        assert_eq!(a.conditioned_pwm_us(0, 1254.5), Some(1255.0));
        assert_eq!(a.conditioned_pwm_us(0, 2400.0), Some(2000.0));
        assert_eq!(a.conditioned_pwm_us(0, 200.0), Some(1000.0));
        a.quantize = false;
        assert_eq!(a.conditioned_pwm_us(0, 1254.2), Some(1254.2));
    }

    #[test]
    fn bad_curve_parameters_are_refused() {
        assert!(MotorCurve::new(1, 1179.0, 1254.2, 2.53, 407.0, 400.0).is_err());
        assert!(MotorCurve::new(1, 1300.0, 1254.2, 2.53, 407.0, 1000.0).is_err());
        assert!(MotorCurve::new(1, 1179.0, 1254.2, -2.53, 407.0, 1000.0).is_err());
        assert!(MotorCurve::new(1, 1179.0, 1254.2, 2.53, 407.0, 1000.0).is_ok());
    }
}
