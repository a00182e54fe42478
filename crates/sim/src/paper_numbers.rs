//! The paper's printed numbers, typed, in one place: the report of `hoverlab paper`, its console
//! output and the tests read them from here. Section II (the identification: eq. 11's range-finder
//! curve of Fig. 3, Tables I–II, eq. 12's τ of Fig. 6, the noise PSDs of section II-C) and the
//! result tables III–VII. Degrees where the paper prints degrees.

/// The error std and mean of one angle (deg), as Tables III and VII print them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StdMean {
    /// standard deviation of the error (deg)
    pub std_deg: f64,
    /// mean of the error (deg)
    pub mean_deg: f64,
}

const fn sm(std_deg: f64, mean_deg: f64) -> StdMean {
    StdMean { std_deg, mean_deg }
}

/// One row of Tables IV–VI: the attitude held, the mean estimate and the error std (deg).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HeldFigure {
    /// the angle the prototype was held at (deg)
    pub held_deg: f64,
    /// the mean estimate, the paper's φ̂ / θ̂ / ψ̂ (deg)
    pub mean_estimate_deg: f64,
    /// the error std (deg)
    pub std_deg: f64,
}

const fn held(held_deg: f64, mean_estimate_deg: f64, std_deg: f64) -> HeldFigure {
    HeldFigure {
        held_deg,
        mean_estimate_deg,
        std_deg,
    }
}

/// Fig. 3 / eq. (11)'s identified range-finder curve `z = a / (adc + b) + c` (cm).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RangeFinderCurve {
    /// a (cm · counts)
    pub a_cm: f64,
    /// b (counts)
    pub b_counts: f64,
    /// c (cm)
    pub c_cm: f64,
}

/// Table II: one motor's linearization point and static gain (eq. 12's k_i).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MotorLinearization {
    /// PWM_i⁰ (µs)
    pub pwm0_us: f64,
    /// k_i ((rad/s)/µs)
    pub gain_rad_s_per_us: f64,
}

/// Section II-C's sensor noise: spectral power with the motors on.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NoisePsd {
    /// gyroscopes x, y, z ((°/s)²/Hz)
    pub gyro_deg2_s2_hz: [f64; 3],
    /// accelerometer x, y, z ((m/s²)²/Hz)
    pub accelerometer_m2_s4_hz: [f64; 3],
    /// compass heading (deg²/Hz)
    pub compass_heading_deg2_hz: f64,
}

/// Section II-B / II-D: the prototype's mass (kg).
pub const MASS_KG: f64 = 0.987;
/// Section II-D: thrust coefficient K_T (kg·m·rad⁻²).
pub const THRUST_COEFF: f64 = 1.46e-5;
/// Section II-D: yaw-moment coefficient K = K_M (m).
pub const YAW_MOMENT_COEFF_M: f64 = 0.026;
/// Fig. 3: the range finder's identified curve (eq. 11).
pub const FIG3_RANGE_FINDER: RangeFinderCurve = RangeFinderCurve {
    a_cm: 14882.0,
    b_counts: 91.8,
    c_cm: -6.7,
};
/// Table I: the dead zone PWM_i^d of motors M1..M4 (µs).
pub const TABLE1_DEAD_ZONE_US: [f64; 4] = [1179.0, 1184.0, 1190.0, 1260.0];
/// Table II: linearization point and static gain of motors M1..M4.
pub const TABLE2: [MotorLinearization; 4] = [
    MotorLinearization {
        pwm0_us: 1254.2,
        gain_rad_s_per_us: 2.53,
    },
    MotorLinearization {
        pwm0_us: 1250.0,
        gain_rad_s_per_us: 2.56,
    },
    MotorLinearization {
        pwm0_us: 1265.9,
        gain_rad_s_per_us: 3.47,
    },
    MotorLinearization {
        pwm0_us: 1322.9,
        gain_rad_s_per_us: 2.53,
    },
];
/// Fig. 6: the motors' common time constant τ of eq. (12) (s).
pub const FIG6_MOTOR_TAU_S: f64 = 0.162;
/// Section II-C: the noise spectral power of each sensor, motors on.
pub const SECTION2C_NOISE: NoisePsd = NoisePsd {
    gyro_deg2_s2_hz: [0.245, 0.301, 0.196],
    accelerometer_m2_s4_hz: [0.0932, 0.0885, 0.0302],
    compass_heading_deg2_hz: 0.125,
};

/// Table III, linear KF: φ, θ, ψ.
pub const TABLE3_LINEAR_KF: [StdMean; 3] = [sm(4.80, 2.62), sm(3.09, 0.40), sm(7.38, 7.06)];
/// Table III, EKF: φ, θ, ψ.
pub const TABLE3_EKF: [StdMean; 3] = [sm(2.02, 0.33), sm(1.78, 0.12), sm(1.02, 0.13)];
/// Table VII, DLQR with EKF feedback: φ, θ, ψ.
pub const TABLE7_EKF: [StdMean; 3] = [sm(2.26, 0.25), sm(1.75, 0.10), sm(0.70, 0.11)];
/// Table IV, held level: φ, θ.
pub const TABLE4: [HeldFigure; 2] = [held(0.0, -0.452, 0.547), held(0.0, 0.099, 0.715)];
/// Table V, held at three references: each row φ, θ.
pub const TABLE5: [[HeldFigure; 2]; 3] = [
    [held(0.0, 0.249, 0.482), held(0.0, -0.103, 0.649)],
    [held(10.0, 10.32, 0.514), held(0.0, -0.063, 0.729)],
    [held(0.0, 0.322, 0.524), held(10.0, 9.973, 0.682)],
];
/// Table VI, heading: ψ held at 0, 10, 90, 180°, the mean estimate and the std.
pub const TABLE6: [HeldFigure; 4] = [
    held(0.0, 1.629, 0.297),
    held(10.0, 10.550, 0.278),
    held(90.0, 92.572, 0.287),
    held(180.0, 186.302, 0.331),
];
/// Section III-C: the linear KF linearizes sin ψ ≈ ψ and cannot pass 1 rad (deg).
pub const LINEAR_KF_YAW_BOUND_DEG: f64 = 57.2958;

/// Table III / VII as one line for the console: `std/mean` per angle.
pub fn std_mean_words(t: &[StdMean; 3]) -> String {
    t.iter()
        .map(|a| format!("{:.2}/{:.2}", a.std_deg, a.mean_deg))
        .collect::<Vec<_>>()
        .join(" ")
}
