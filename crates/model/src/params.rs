//! The vehicle's parameters: one serde struct, read from TOML
//! (`hoverlab vehicle` prints the built-in default, the paper's prototype).
//!
//! Every value the paper does not give is marked *assumed* in its doc comment
//! and in the printed TOML, so a user with a real vehicle knows what to replace.
//!
//! # Rotor numbering and spin directions (eq. 5)
//!
//! hoverlab keeps the paper's eq. (5): M1 front, M3 rear, M2 left, M4 right,
//! `Mx = (F2 − F4) d`, `My = (F1 − F3) d`, `Mz = (F1 + F3 − F2 − F4) K`. The
//! paper also says M1 and M3 spin clockwise seen from above; a clockwise rotor's
//! reaction torque on the body points up, −z in NED, so with that spin eq. (5)'s
//! sign of Mz is the opposite of the physics. The reproduction keeps eq. (5) (it
//! is what the paper's B (13b) and its gains are built on). For a real vehicle,
//! number the rotors so that eq. (5) holds: **M1 and M3 are the pair whose
//! reaction torque yaws the nose right (+ψ, +z in NED), i.e. the pair that spins
//! counter-clockwise seen from above**; M1 is the front one of that pair, M2 the
//! left one of the other pair. If your front and rear rotors spin clockwise, take
//! the body x axis (forward) through the counter-clockwise pair instead (the flight
//! board turned 90° about z), so that the numbering above holds; there is no sign
//! switch (`propeller.yaw_moment_coeff_m` must be positive). Check on the bench: a
//! small PWM increase on M1 and M3 must yaw the nose right, as the sign of
//! `hoverlab design`'s B row R' says.

use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Everything hoverlab knows about one vehicle.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Vehicle {
    /// Mass, inertia, arm and gravity (paper section II-B).
    pub rigid_body: RigidBody,
    /// Propeller coefficients of paper eq. (5).
    pub propeller: Propeller,
    /// Motors and speed controllers (paper section II-D, Tables I–II, eq. 12).
    pub motors: Motors,
    /// Gyroscope (paper eq. 7).
    pub gyro: Gyro,
    /// Accelerometer (paper eq. 8).
    pub accelerometer: Accelerometer,
    /// Compass or magnetometer (paper eq. 9–10).
    pub compass: Compass,
    /// IR range finder (paper eq. 11, Fig. 3).
    pub range_finder: RangeFinder,
    /// Rotor / body drag, linear in airspeed. *Assumed*: the paper has none; default zero
    /// (the paper's drag-free model). Left out of a file, it is zero.
    #[serde(default)]
    pub drag: Drag,
}

/// Rotor and body drag linear in the airspeed (rotor drag, e.g. Faessler et al., "Differential
/// flatness of quadrotor dynamics subject to rotor drag", IEEE RA-L 2018, eq. 2):
/// `F_drag^B = −diag(c) (V^B − S W^I)`, `W^I` the wind (NED). Not in the paper: *assumed*.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Drag {
    /// Drag coefficients along body x, y, z (N·s/m), each ≥ 0. *Assumed*: 0 (the paper's
    /// model); a 1 kg quadrotor's rotor drag is of the order of 0.3–0.5 N·s/m in x and y.
    pub linear_n_s_m: [f64; 3],
}

/// Rigid-body parameters.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RigidBody {
    /// Mass m (kg). Paper: 0.987.
    pub mass_kg: f64,
    /// Gravity g0 (m/s²). Paper: 9.81.
    pub g0_m_s2: f64,
    /// Principal moments of inertia Ixx, Iyy, Izz (kg·m²). *Assumed*: the paper
    /// gives none; its B matrix (eq. 13b) fixes d/Ixx ≈ d/Iyy ≈ 35.68 and K/Izz ≈ 1.604.
    /// Each must be positive and at most the sum of the other two (the triangle
    /// inequality every rigid body's principal moments obey); a file that breaks it
    /// is refused.
    pub inertia_kg_m2: [f64; 3],
    /// Distance d_cm from the centre of mass to each rotor (m). *Assumed*: 0.30,
    /// the smallest round arm for which the paper's ratios d/Ixx = 35.68 and
    /// K/Izz = 1.604 (eq. 13b) give a rigid body (Izz ≤ Ixx + Iyy; docs/vehicle.md).
    pub arm_m: f64,
}

/// Propeller coefficients (paper eq. 5).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Propeller {
    /// Thrust coefficient K_T, F = K_T ω² (N/(rad/s)²). Paper: 1.46e-5.
    pub thrust_coeff: f64,
    /// Yaw-moment coefficient K = K_M, Mz = (F1 + F3 − F2 − F4) K (m). Paper: 0.026.
    pub yaw_moment_coeff_m: f64,
}

/// Motors, speed controllers and the PWM signal (paper section II-D).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Motors {
    /// Dead zone PWM_d per motor (µs): below it the motor does not spin. Paper Table I.
    pub dead_zone_us: [f64; 4],
    /// Operating point PWM_0 per motor (µs): hover. Paper Table II.
    pub pwm0_us: [f64; 4],
    /// Static gain k_i at PWM_0 ((rad/s)/µs). Paper Table II.
    pub gain_rad_s_per_us: [f64; 4],
    /// First-order time constant τ of every motor (s), paper eq. (12): 0.162.
    pub tau_s: f64,
    /// Vertex of the static curve ω_ss(PWM) (rad/s): the speed where the
    /// second-order polynomial saturates. *Assumed*: 1000.
    pub omega_max_rad_s: f64,
    /// Lowest PWM pulse (µs). Paper: 1000.
    pub pwm_min_us: f64,
    /// Highest PWM pulse (µs). Paper: 2000.
    pub pwm_max_us: f64,
}

/// Gyroscope model (paper eq. 7): Ω̄ = Ω + μ_g + b_g.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Gyro {
    /// White-noise PSD per axis ((°/s)²/Hz), motors on. Paper: 0.245, 0.301, 0.196.
    pub noise_psd_deg2_s2_hz: [f64; 3],
    /// Standard deviation of the initial bias per axis (°/s). *Assumed*: 1.
    pub bias_initial_std_deg_s: f64,
    /// Bias random walk density (°/s/√s). *Assumed*: 0.01.
    pub bias_random_walk_deg_s_sqrt_s: f64,
}

/// Accelerometer model (paper eq. 8), specific force at the sensor position.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Accelerometer {
    /// White-noise PSD per axis ((m/s²)²/Hz). Paper: 0.0932, 0.0885, 0.0302.
    pub noise_psd_m2_s4_hz: [f64; 3],
    /// Sensor position r from the centre of mass, body FRD (m). Paper: (0, 0, −0.052).
    pub position_m: [f64; 3],
}

/// Which magnetic sensor the vehicle carries.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum CompassMode {
    /// The paper's 2-axis compass (eq. 10): horizontal components only.
    TwoAxis,
    /// A 3-axis magnetometer measuring `field_ned` (with dip) in the body frame.
    ThreeAxis,
}

/// Compass / magnetometer (paper eq. 9–10).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Compass {
    /// `two-axis` (paper) or `three-axis`.
    pub mode: CompassMode,
    /// Heading noise PSD (deg²/Hz). Paper: 0.125. For the 3-axis mode it is
    /// applied as the same angular noise on each axis of the unit field.
    pub heading_noise_psd_deg2_hz: f64,
    /// Constant hard-iron bias b_m, body x, y, z (unit of the field). *Assumed*:
    /// (0.02, −0.01, 0); the 2-axis compass uses x and y.
    pub hard_iron_bias: [f64; 3],
    /// Earth field in NED (any unit; the paper's N^I = (1, 0, 0)). For the 3-axis
    /// mode set a dip, e.g. (0.34, 0, 0.94) for 70°.
    pub field_ned: [f64; 3],
}

/// Which range-finder model to simulate.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum RangeFinderMode {
    /// The real sensor: Fig. 3 curve, integer ADC counts, limited range, saturation flagged.
    Real,
    /// The paper's idealized sensor: z̄ = Z + μ_z (eq. 11), any height.
    Ideal,
}

/// IR range finder (paper eq. 11 and Fig. 3): `z_cm = a / (adc + b) + c`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RangeFinder {
    /// `real` (Fig. 3 curve, integer counts) or `ideal`.
    pub mode: RangeFinderMode,
    /// Curve constant a (cm·count). Paper Fig. 3: 14882.
    pub a_cm: f64,
    /// Curve constant b (counts). Paper Fig. 3: 91.8.
    pub b_counts: f64,
    /// Curve constant c (cm). Paper Fig. 3: −6.7.
    pub c_cm: f64,
    /// Highest ADC count (10-bit converter). *Assumed*: 1023.
    pub adc_max: u32,
    /// Valid range (cm): outside it the sample is flagged saturated.
    /// *Assumed*: 10 to 150 (the curve reaches ADC 0 at about 155 cm).
    pub valid_range_cm: [f64; 2],
    /// Noise std on the ADC count before rounding (counts). *Assumed*: 0.5 ("neglectable").
    pub noise_std_counts: f64,
    /// Noise std of the idealized sensor (m). *Assumed*: 0.002.
    pub ideal_noise_std_m: f64,
}

impl Default for Vehicle {
    /// The paper's prototype (the table of docs/vehicle.md).
    fn default() -> Self {
        let arm_m = 0.30;
        let d_over_i = 35.68;
        let k_over_izz = 1.604;
        let yaw_moment_coeff_m = 0.026;
        Vehicle {
            rigid_body: RigidBody {
                mass_kg: 0.987,
                g0_m_s2: 9.81,
                inertia_kg_m2: [arm_m / d_over_i, arm_m / d_over_i, yaw_moment_coeff_m / k_over_izz],
                arm_m,
            },
            propeller: Propeller {
                thrust_coeff: 1.46e-5,
                yaw_moment_coeff_m,
            },
            motors: Motors {
                dead_zone_us: [1179.0, 1184.0, 1190.0, 1260.0],
                pwm0_us: [1254.2, 1250.0, 1265.9, 1322.9],
                gain_rad_s_per_us: [2.53, 2.56, 3.47, 2.53],
                tau_s: 0.162,
                omega_max_rad_s: 1000.0,
                pwm_min_us: 1000.0,
                pwm_max_us: 2000.0,
            },
            gyro: Gyro {
                noise_psd_deg2_s2_hz: [0.245, 0.301, 0.196],
                bias_initial_std_deg_s: 1.0,
                bias_random_walk_deg_s_sqrt_s: 0.01,
            },
            accelerometer: Accelerometer {
                noise_psd_m2_s4_hz: [0.0932, 0.0885, 0.0302],
                position_m: [0.0, 0.0, -0.052],
            },
            compass: Compass {
                mode: CompassMode::TwoAxis,
                heading_noise_psd_deg2_hz: 0.125,
                hard_iron_bias: [0.02, -0.01, 0.0],
                field_ned: [1.0, 0.0, 0.0],
            },
            range_finder: RangeFinder {
                mode: RangeFinderMode::Real,
                a_cm: 14882.0,
                b_counts: 91.8,
                c_cm: -6.7,
                adc_max: 1023,
                valid_range_cm: [10.0, 150.0],
                noise_std_counts: 0.5,
                ideal_noise_std_m: 0.002,
            },
            drag: Drag::default(),
        }
    }
}

/// Why a vehicle file was refused.
#[derive(Debug, Error, PartialEq)]
pub enum VehicleError {
    /// The TOML did not parse or did not fit the struct (missing / unknown field, wrong type or array length).
    #[error("vehicle file: {0}")]
    Parse(String),
    /// A value broke a rule.
    #[error("vehicle field `{field}` = {value}: {rule}")]
    Invalid {
        /// dotted path of the field, e.g. `motors.dead_zone_us[2]`
        field: String,
        /// the offending value, printed
        value: String,
        /// the rule it breaks
        rule: &'static str,
    },
}

impl Vehicle {
    /// Parse and validate a vehicle TOML.
    pub fn from_toml(text: &str) -> Result<Vehicle, VehicleError> {
        let v: Vehicle = toml::from_str(text).map_err(|e| VehicleError::Parse(e.to_string()))?;
        v.validate()?;
        Ok(v)
    }

    /// The vehicle as TOML with a header that marks the assumed values; loads back unchanged.
    pub fn to_toml(&self) -> String {
        let body = toml::to_string(self).expect("a Vehicle always serializes");
        let mut out = String::from(
            "# hoverlab vehicle file. Defaults: the paper's prototype.\n\
             # Assumed (not in the paper, replace with your vehicle's): rigid_body.inertia_kg_m2,\n\
             # rigid_body.arm_m, motors.omega_max_rad_s, gyro.bias_initial_std_deg_s,\n\
             # gyro.bias_random_walk_deg_s_sqrt_s, compass.hard_iron_bias, range_finder.adc_max,\n\
             # range_finder.valid_range_cm, range_finder.noise_std_counts, range_finder.ideal_noise_std_m, drag.linear_n_s_m.\n\n",
        );
        for line in body.lines() {
            out.push_str(line);
            if let Some(note) = assumed_note(line) {
                out.push_str("  # assumed: ");
                out.push_str(note);
            }
            out.push('\n');
        }
        out
    }

    /// Check every rule a physical vehicle obeys.
    pub fn validate(&self) -> Result<(), VehicleError> {
        let rb = &self.rigid_body;
        positive("rigid_body.mass_kg", rb.mass_kg)?;
        positive("rigid_body.g0_m_s2", rb.g0_m_s2)?;
        for (i, x) in rb.inertia_kg_m2.iter().enumerate() {
            positive(&format!("rigid_body.inertia_kg_m2[{i}]"), *x)?;
        }
        let inertia = rb.inertia_kg_m2;
        for i in 0..3 {
            let others = inertia[(i + 1) % 3] + inertia[(i + 2) % 3];
            if inertia[i] > others * (1.0 + INERTIA_TRIANGLE_RTOL) {
                return invalid(
                    &format!("rigid_body.inertia_kg_m2[{i}]"),
                    inertia[i],
                    "non-physical inertia: each principal moment must be at most the sum of the other two \
                     (Ixx ≤ Iyy + Izz, Iyy ≤ Ixx + Izz, Izz ≤ Ixx + Iyy)",
                );
            }
        }
        positive("rigid_body.arm_m", rb.arm_m)?;
        positive("propeller.thrust_coeff", self.propeller.thrust_coeff)?;
        positive("propeller.yaw_moment_coeff_m", self.propeller.yaw_moment_coeff_m)?;
        let m = &self.motors;
        positive("motors.tau_s", m.tau_s)?;
        finite("motors.pwm_min_us", m.pwm_min_us)?;
        finite("motors.pwm_max_us", m.pwm_max_us)?;
        if m.pwm_max_us <= m.pwm_min_us {
            return invalid(
                "motors.pwm_max_us",
                m.pwm_max_us,
                "must be greater than motors.pwm_min_us",
            );
        }
        let omega0 = self.hover_omega_rad_s();
        if m.omega_max_rad_s.is_nan() || m.omega_max_rad_s <= omega0 {
            return invalid(
                "motors.omega_max_rad_s",
                m.omega_max_rad_s,
                "must exceed the hover speed sqrt(m g0 / (4 K_T))",
            );
        }
        for i in 0..4 {
            finite(&format!("motors.dead_zone_us[{i}]"), m.dead_zone_us[i])?;
            finite(&format!("motors.pwm0_us[{i}]"), m.pwm0_us[i])?;
            positive(&format!("motors.gain_rad_s_per_us[{i}]"), m.gain_rad_s_per_us[i])?;
            if m.dead_zone_us[i] >= m.pwm0_us[i] {
                return invalid(
                    &format!("motors.dead_zone_us[{i}]"),
                    m.dead_zone_us[i],
                    "PWM_d must be below PWM_0 (motors.pwm0_us)",
                );
            }
            if m.dead_zone_us[i] < m.pwm_min_us || m.pwm0_us[i] > m.pwm_max_us {
                return invalid(
                    &format!("motors.pwm0_us[{i}]"),
                    m.pwm0_us[i],
                    "PWM_d and PWM_0 must lie within [pwm_min_us, pwm_max_us]",
                );
            }
        }
        for (i, x) in self.gyro.noise_psd_deg2_s2_hz.iter().enumerate() {
            non_negative(&format!("gyro.noise_psd_deg2_s2_hz[{i}]"), *x)?;
        }
        non_negative("gyro.bias_initial_std_deg_s", self.gyro.bias_initial_std_deg_s)?;
        non_negative(
            "gyro.bias_random_walk_deg_s_sqrt_s",
            self.gyro.bias_random_walk_deg_s_sqrt_s,
        )?;
        for (i, x) in self.accelerometer.noise_psd_m2_s4_hz.iter().enumerate() {
            non_negative(&format!("accelerometer.noise_psd_m2_s4_hz[{i}]"), *x)?;
        }
        for (i, x) in self.accelerometer.position_m.iter().enumerate() {
            finite(&format!("accelerometer.position_m[{i}]"), *x)?;
        }
        let c = &self.compass;
        non_negative("compass.heading_noise_psd_deg2_hz", c.heading_noise_psd_deg2_hz)?;
        for (i, x) in c.hard_iron_bias.iter().enumerate() {
            finite(&format!("compass.hard_iron_bias[{i}]"), *x)?;
        }
        for (i, x) in c.field_ned.iter().enumerate() {
            finite(&format!("compass.field_ned[{i}]"), *x)?;
        }
        let f = c.field_ned;
        if f[0].hypot(f[1]) <= 0.0 {
            return invalid(
                "compass.field_ned",
                f[0].hypot(f[1]),
                "the field needs a horizontal component to give a heading",
            );
        }
        let r = &self.range_finder;
        positive("range_finder.a_cm", r.a_cm)?;
        positive("range_finder.b_counts", r.b_counts)?;
        finite("range_finder.c_cm", r.c_cm)?;
        if r.adc_max == 0 {
            return invalid("range_finder.adc_max", 0.0, "must be at least 1 count");
        }
        finite("range_finder.valid_range_cm[0]", r.valid_range_cm[0])?;
        finite("range_finder.valid_range_cm[1]", r.valid_range_cm[1])?;
        if r.valid_range_cm[0] >= r.valid_range_cm[1] {
            return invalid(
                "range_finder.valid_range_cm",
                r.valid_range_cm[0],
                "the lower bound must be below the upper bound",
            );
        }
        non_negative("range_finder.noise_std_counts", r.noise_std_counts)?;
        non_negative("range_finder.ideal_noise_std_m", r.ideal_noise_std_m)?;
        for (i, x) in self.drag.linear_n_s_m.iter().enumerate() {
            non_negative(&format!("drag.linear_n_s_m[{i}]"), *x)?;
        }
        Ok(())
    }

    /// Hover speed ω0 = sqrt(m g0 / (4 K_T)) (rad/s); DESIGN: the paper omits the square root.
    pub fn hover_omega_rad_s(&self) -> f64 {
        (self.rigid_body.mass_kg * self.rigid_body.g0_m_s2 / (4.0 * self.propeller.thrust_coeff)).sqrt()
    }
}

/// Relative slack of the inertia triangle inequality: a flat body (Izz = Ixx + Iyy
/// exactly) written with rounded decimals must still load.
pub const INERTIA_TRIANGLE_RTOL: f64 = 1e-9;

fn assumed_note(line: &str) -> Option<&'static str> {
    let key = line.split('=').next()?.trim();
    Some(match key {
        "inertia_kg_m2" => "the paper gives no inertia; Ixx = Iyy = d / 35.68, Izz = K / 1.604 from eq. (13b)",
        "arm_m" => "the paper gives no arm length; 0.30 m is the smallest round arm giving a physical inertia",
        "omega_max_rad_s" => "vertex of the static curve",
        "bias_initial_std_deg_s" | "bias_random_walk_deg_s_sqrt_s" => "the paper gives the bias's form, not its size",
        "hard_iron_bias" => "constant, size not in the paper",
        "linear_n_s_m" => "the paper has no drag; 0 keeps its drag-free model",
        "adc_max" | "valid_range_cm" | "noise_std_counts" | "ideal_noise_std_m" => "not in the paper",
        _ => return None,
    })
}

fn invalid(field: &str, value: f64, rule: &'static str) -> Result<(), VehicleError> {
    Err(VehicleError::Invalid {
        field: field.to_string(),
        value: value.to_string(),
        rule,
    })
}
fn finite(field: &str, x: f64) -> Result<(), VehicleError> {
    if x.is_finite() {
        Ok(())
    } else {
        invalid(field, x, "must be a finite number")
    }
}
fn positive(field: &str, x: f64) -> Result<(), VehicleError> {
    finite(field, x)?;
    if x > 0.0 {
        Ok(())
    } else {
        invalid(field, x, "must be positive")
    }
}
fn non_negative(field: &str, x: f64) -> Result<(), VehicleError> {
    finite(field, x)?;
    if x >= 0.0 {
        Ok(())
    } else {
        invalid(field, x, "must not be negative")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_round_trips_through_toml() {
        let v = Vehicle::default();
        let text = v.to_toml();
        assert_eq!(Vehicle::from_toml(&text).unwrap(), v);
    }

    #[test]
    fn prototype_follows_design_md() {
        // docs/vehicle.md: d = 0.30 m, Ixx = Iyy = d / 35.68, K / Izz = 1.604, and a rigid body.
        let rb = Vehicle::default().rigid_body;
        assert_eq!(rb.arm_m, 0.30);
        assert!((rb.arm_m / rb.inertia_kg_m2[0] - 35.68).abs() < 1e-12);
        assert!((0.026 / rb.inertia_kg_m2[2] - 1.604).abs() < 1e-12);
        assert!(rb.inertia_kg_m2[2] <= rb.inertia_kg_m2[0] + rb.inertia_kg_m2[1]);
    }

    #[test]
    fn hover_speed_is_the_square_root_form() {
        // sqrt(0.987 * 9.81 / (4 * 1.46e-5)) = 407.18 rad/s (docs/vehicle.md)
        assert!((Vehicle::default().hover_omega_rad_s() - 407.18).abs() < 0.01);
    }

    fn err_of(edit: impl Fn(&mut Vehicle)) -> VehicleError {
        let mut v = Vehicle::default();
        edit(&mut v);
        Vehicle::from_toml(&toml::to_string(&v).unwrap()).unwrap_err()
    }

    #[test]
    fn bad_values_name_their_field_and_rule() {
        let e = err_of(|v| v.rigid_body.mass_kg = -1.0).to_string();
        assert!(e.contains("rigid_body.mass_kg") && e.contains("positive"), "{e}");
        let e = err_of(|v| v.rigid_body.inertia_kg_m2[1] = 0.0).to_string();
        assert!(e.contains("inertia_kg_m2[1]"), "{e}");
        // The old assumed arm d = 0.23 m gave Izz = 0.0162 > Ixx + Iyy = 0.0129: no rigid body.
        let e = err_of(|v| v.rigid_body.inertia_kg_m2 = [0.23 / 35.68, 0.23 / 35.68, 0.026 / 1.604]).to_string();
        assert!(e.contains("inertia_kg_m2[2]") && e.contains("non-physical"), "{e}");
        let e = err_of(|v| v.rigid_body.inertia_kg_m2 = [0.05, 0.01, 0.01]).to_string();
        assert!(e.contains("inertia_kg_m2[0]") && e.contains("non-physical"), "{e}");
        let e = err_of(|v| v.motors.dead_zone_us[3] = 1400.0).to_string();
        assert!(e.contains("dead_zone_us[3]") && e.contains("below PWM_0"), "{e}");
    }

    #[test]
    fn nan_missing_unknown_and_wrong_length_are_refused() {
        let text = Vehicle::default().to_toml();
        let nan = text.replace("mass_kg = 0.987", "mass_kg = nan");
        assert!(Vehicle::from_toml(&nan).unwrap_err().to_string().contains("mass_kg"));
        let missing = text.replace("tau_s = 0.162\n", "");
        assert!(Vehicle::from_toml(&missing).unwrap_err().to_string().contains("tau_s"));
        let unknown = text.replace("tau_s = 0.162", "tau_s = 0.162\ntau_ms = 162");
        assert!(Vehicle::from_toml(&unknown).unwrap_err().to_string().contains("tau_ms"));
        let short = text.replace("position_m = [0.0, 0.0, -0.052]", "position_m = [0.0, -0.052]");
        assert!(
            Vehicle::from_toml(&short)
                .unwrap_err()
                .to_string()
                .contains("position_m")
        );
    }
}
