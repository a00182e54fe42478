//! The typed table of the paper's numbers (`hoverlab_sim::paper_numbers`) against the built-in
//! prototype (`hoverlab_model::Vehicle::default()`): two transcriptions of the paper's section II
//! (eq. 5, 11, 12, Tables I–II, section II-C), so a typo in either shows here.

use hoverlab_model::Vehicle;
use hoverlab_sim::paper_numbers as paper;

#[test]
fn the_prototype_carries_the_papers_section_ii_numbers() {
    let v = Vehicle::default();
    assert_eq!(v.rigid_body.mass_kg, paper::MASS_KG);
    assert_eq!(v.propeller.thrust_coeff, paper::THRUST_COEFF);
    assert_eq!(v.propeller.yaw_moment_coeff_m, paper::YAW_MOMENT_COEFF_M);
    assert_eq!(v.motors.dead_zone_us, paper::TABLE1_DEAD_ZONE_US);
    assert_eq!(v.motors.pwm0_us, paper::TABLE2.map(|m| m.pwm0_us));
    assert_eq!(v.motors.gain_rad_s_per_us, paper::TABLE2.map(|m| m.gain_rad_s_per_us));
    assert_eq!(v.motors.tau_s, paper::FIG6_MOTOR_TAU_S);
    assert_eq!(v.gyro.noise_psd_deg2_s2_hz, paper::SECTION2C_NOISE.gyro_deg2_s2_hz);
    assert_eq!(
        v.accelerometer.noise_psd_m2_s4_hz,
        paper::SECTION2C_NOISE.accelerometer_m2_s4_hz
    );
    assert_eq!(
        v.compass.heading_noise_psd_deg2_hz,
        paper::SECTION2C_NOISE.compass_heading_deg2_hz
    );
    let rf = &v.range_finder;
    assert_eq!(
        (rf.a_cm, rf.b_counts, rf.c_cm),
        (
            paper::FIG3_RANGE_FINDER.a_cm,
            paper::FIG3_RANGE_FINDER.b_counts,
            paper::FIG3_RANGE_FINDER.c_cm
        )
    );
}

#[test]
fn the_linear_kf_bound_is_one_radian() {
    assert!((paper::LINEAR_KF_YAW_BOUND_DEG - 1f64.to_degrees()).abs() < 1e-3);
}
