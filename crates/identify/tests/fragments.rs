//! The identified TOML fragments merge into a full vehicle file that
//! `Vehicle::from_toml` accepts, carrying the fitted values.

use hoverlab_identify::fragment::merge;
use hoverlab_identify::motor_static::{MotorStaticData, MotorStaticOptions, fit_motor_static};
use hoverlab_identify::motor_step::fit_motor_step;
use hoverlab_identify::noise::{NoiseOptions, analyze_noise};
use hoverlab_identify::range_finder::fit_range_finder;
use hoverlab_identify::synth;
use hoverlab_model::Vehicle;

fn truth() -> Vehicle {
    let mut v = Vehicle::default();
    v.range_finder.a_cm = 15300.0;
    v.motors.tau_s = 0.14;
    v.motors.dead_zone_us = [1175.0, 1188.0, 1192.0, 1250.0];
    v.gyro.noise_psd_deg2_s2_hz = [0.2, 0.25, 0.15];
    v
}

#[test]
fn every_fragment_merges_into_the_default_vehicle_file() {
    let t = truth();
    let base = Vehicle::default();
    let base_toml = base.to_toml();

    let rf = fit_range_finder(&synth::range_finder_sweep(
        &t,
        &[12.0, 20.0, 30.0, 45.0, 60.0, 80.0, 100.0, 130.0],
        4,
        1,
    ))
    .unwrap();
    let v = merge(&base_toml, &rf.toml_fragment()).unwrap();
    assert!(
        (v.range_finder.a_cm / 15300.0 - 1.0).abs() < 0.01,
        "{}",
        v.range_finder.a_cm
    );
    assert_eq!(v.rigid_body, base.rigid_body);

    let mut pwm: Vec<f64> = (1150..1270).map(f64::from).collect();
    pwm.extend((1270..=1800).step_by(10).map(f64::from));
    let ms = fit_motor_static(
        &synth::motor_sweep(&t, &pwm, 2.0, 2),
        &base,
        &MotorStaticOptions::default(),
    )
    .unwrap();
    let frag = ms.toml_fragment(&base);
    let v = merge(&base_toml, &frag).unwrap();
    assert_eq!(v.motors.dead_zone_us, [1175.0, 1188.0, 1192.0, 1250.0], "{frag}");
    assert!(frag.contains("omega_max_rad_s = "), "{frag}");

    let st = fit_motor_step(&synth::motor_step_response(
        &t, 2, 1240.0, 1330.0, 0.3, 1.5, 250.0, 3.0, 3,
    ))
    .unwrap();
    let v = merge(&base_toml, &st.toml_fragment()).unwrap();
    assert!((v.motors.tau_s / 0.14 - 1.0).abs() < 0.03, "{}", v.motors.tau_s);

    let nr = analyze_noise(&synth::imu_at_rest(&t, 100.0, 120.0, 4, 0), &NoiseOptions::default()).unwrap();
    let frag = nr.toml_fragment(&base);
    let v = merge(&base_toml, &frag).unwrap();
    for i in 0..3 {
        let (got, want) = (v.gyro.noise_psd_deg2_s2_hz[i], t.gyro.noise_psd_deg2_s2_hz[i]);
        assert!((got / want - 1.0).abs() < 0.1, "axis {i}: {got} vs {want}\n{frag}");
    }
    assert!(
        frag.contains("[accelerometer]") && frag.contains("heading_noise_psd_deg2_hz"),
        "{frag}"
    );

    // All four fragments one after the other: still a valid vehicle.
    let mut text = base_toml.clone();
    for f in [
        rf.toml_fragment(),
        ms.toml_fragment(&base),
        st.toml_fragment(),
        nr.toml_fragment(&base),
    ] {
        text = merge(&text, &f).unwrap().to_toml();
    }
    let all = Vehicle::from_toml(&text).unwrap();
    assert_eq!(all.motors.dead_zone_us, [1175.0, 1188.0, 1192.0, 1250.0]);
    assert!((all.motors.tau_s / 0.14 - 1.0).abs() < 0.03);
}

#[test]
fn motors_missing_from_the_data_keep_the_vehicle_values() {
    let t = truth();
    let base = Vehicle::default();
    let all = synth::motor_sweep(&t, &(1150..1500).map(f64::from).collect::<Vec<_>>(), 2.0, 5);
    let keep: Vec<(u8, f64, f64)> = (0..all.motor.len())
        .filter(|&i| all.motor[i] == 3)
        .map(|i| (all.motor[i], all.pwm_us[i], all.omega_rad_s[i]))
        .collect();
    let fit = fit_motor_static(
        &MotorStaticData::from_points(&keep),
        &base,
        &MotorStaticOptions::default(),
    )
    .unwrap();
    let frag = fit.toml_fragment(&base);
    assert!(frag.contains("M1, M2, M4 not in the data"), "{frag}");
    let v = merge(&base.to_toml(), &frag).unwrap();
    assert_eq!(v.motors.dead_zone_us, [1179.0, 1184.0, 1192.0, 1260.0]);
    assert_eq!(v.motors.pwm0_us[0], base.motors.pwm0_us[0]);
    // the sweep stops below the vertex: omega_max is not touched
    assert!(frag.contains("# omega_max_rad_s not set"), "{frag}");
    assert_eq!(v.motors.omega_max_rad_s, base.motors.omega_max_rad_s);
}
