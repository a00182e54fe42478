//! Each fit recovers the parameters of data simulated by the model's own
//! actuator and sensor code (crates/model, via `hoverlab_identify::synth`),
//! with noise from seeded ChaCha20 streams. Tolerances from the brief of issue
//! #7; every test prints the recovered value and its error.

use hoverlab_identify::motor_static::{MotorStaticOptions, fit_motor_static};
use hoverlab_identify::motor_step::fit_motor_step;
use hoverlab_identify::noise::{NoiseOptions, analyze_noise};
use hoverlab_identify::range_finder::fit_range_finder;
use hoverlab_identify::synth;
use hoverlab_model::Vehicle;
use nalgebra::Vector3;

fn rel(x: f64, truth: f64) -> f64 {
    (x - truth).abs() / truth.abs()
}

/// A vehicle that is not the paper's, so nothing can pass by returning the paper's numbers.
fn other_vehicle() -> Vehicle {
    let mut v = Vehicle::default();
    v.range_finder.a_cm = 16100.0;
    v.range_finder.b_counts = 72.5;
    v.range_finder.c_cm = -4.1;
    v.motors.dead_zone_us = [1171.0, 1193.0, 1186.0, 1244.0];
    v.motors.pwm0_us = [1262.4, 1271.9, 1258.3, 1318.0];
    v.motors.gain_rad_s_per_us = [2.31, 2.74, 3.12, 2.60];
    v.motors.tau_s = 0.118;
    v.gyro.noise_psd_deg2_s2_hz = [0.18, 0.34, 0.09];
    v.accelerometer.noise_psd_m2_s4_hz = [0.071, 0.102, 0.024];
    v.compass.heading_noise_psd_deg2_hz = 0.2;
    v.validate().unwrap();
    v
}

#[test]
fn range_finder_curve_is_recovered_within_one_percent() {
    for v in [Vehicle::default(), other_vehicle()] {
        let rf = &v.range_finder;
        let distances: Vec<f64> = (0..=28).map(|k| 10.0 + 5.0 * k as f64).collect();
        let data = synth::range_finder_sweep(&v, &distances, 5, 42);
        assert!(data.len() > 100, "{} points", data.len());
        let fit = fit_range_finder(&data).unwrap();
        println!(
            "truth a={} b={} c={} | fit a={:.1}±{:.1} ({:.3} %) b={:.2}±{:.2} ({:.3} %) c={:.3}±{:.3} | rms {:.3} cm",
            rf.a_cm,
            rf.b_counts,
            rf.c_cm,
            fit.a,
            fit.a_std,
            100.0 * rel(fit.a, rf.a_cm),
            fit.b,
            fit.b_std,
            100.0 * rel(fit.b, rf.b_counts),
            fit.c,
            fit.c_std,
            fit.rms_residual_cm
        );
        // The curve itself, over the ADC range of the sweep, within 1 %.
        let lo = data.adc.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = data.adc.iter().copied().fold(0.0, f64::max);
        let mut worst = 0.0f64;
        for k in 0..=100 {
            let adc = lo + (hi - lo) * k as f64 / 100.0;
            let truth = rf.a_cm / (adc + rf.b_counts) + rf.c_cm;
            worst = worst.max(rel(fit.distance_cm(adc), truth));
        }
        println!("worst curve error {:.4} %", 100.0 * worst);
        assert!(worst < 0.01, "curve error {worst}");
        // The constants are strongly correlated (|r| ≈ 0.9–0.98): each is pinned down only to
        // its standard error (≈ 0.5 % for a and b here); they lie within 3 of them.
        assert!((fit.a - rf.a_cm).abs() < 3.0 * fit.a_std, "a off by more than 3 sigma");
        assert!(
            (fit.b - rf.b_counts).abs() < 3.0 * fit.b_std,
            "b off by more than 3 sigma"
        );
        assert!((fit.c - rf.c_cm).abs() < 3.0 * fit.c_std, "c off by more than 3 sigma");
    }
}

#[test]
fn the_papers_fig3_points_give_back_the_papers_constants() {
    // Points on the paper's curve at the distances of a bench sweep, rounded to integer counts.
    let points: Vec<(f64, f64)> = (0..=28)
        .map(|k| 10.0 + 5.0 * k as f64)
        .map(|z| (z, (14882.0 / (z + 6.7) - 91.8).round()))
        .collect();
    let fit = fit_range_finder(&hoverlab_identify::range_finder::RangeFinderData::from_points(&points)).unwrap();
    println!(
        "paper: a={:.1}±{:.1} b={:.3}±{:.3} c={:.3}±{:.3} rms {:.3} cm",
        fit.a, fit.a_std, fit.b, fit.b_std, fit.c, fit.c_std, fit.rms_residual_cm
    );
    assert!(rel(fit.a, 14882.0) < 0.005, "a = {}", fit.a);
    assert!(rel(fit.b, 91.8) < 0.005, "b = {}", fit.b);
    assert!((fit.c + 6.7).abs() < 0.1, "c = {}", fit.c);
    // Rounding to counts is the only error: each residual stays within half a count's
    // worth of distance, |dz/dadc| / 2 = a / (adc + b)² / 2 (1.6 cm per count at 1.5 m).
    for ((z, adc), r) in points.iter().zip(&fit.residuals_cm) {
        let half_count_cm = 0.5 * 14882.0 / (adc + 91.8).powi(2);
        assert!(
            r.abs() <= half_count_cm + 0.05,
            "{z} cm, {adc} counts: residual {r} > {half_count_cm}"
        );
    }
}

#[test]
fn motor_dead_zone_gain_and_operating_point_are_recovered() {
    for v in [Vehicle::default(), other_vehicle()] {
        // The paper's procedure: raise the PWM 1 µs at a time through the dead zone,
        // then sweep the curve in 10 µs steps up to saturation.
        let mut pwm: Vec<f64> = (1100..1300).map(f64::from).collect();
        pwm.extend((1300..=1900).step_by(10).map(f64::from));
        let data = synth::motor_sweep(&v, &pwm, 3.0, 7);
        let fit = fit_motor_static(&data, &v, &MotorStaticOptions::default()).unwrap();
        assert_eq!(fit.motors.len(), 4);
        for m in &fit.motors {
            let i = m.motor as usize - 1;
            let (d, p0, k) = (
                v.motors.dead_zone_us[i],
                v.motors.pwm0_us[i],
                v.motors.gain_rad_s_per_us[i],
            );
            println!(
                "M{}: dead zone {} (truth {d}, bracket {:?}), PWM_0 {:.2}±{:.2} (truth {p0}), k {:.4}±{:.4} (truth {k}, {:.3} %), \
                 vertex {:.1} rad/s",
                m.motor,
                m.dead_zone_us,
                m.dead_zone_bracket_us,
                m.pwm0_us,
                m.pwm0_std_us,
                m.gain_rad_s_per_us,
                m.gain_std_rad_s_per_us,
                100.0 * rel(m.gain_rad_s_per_us, k),
                m.vertex_omega_rad_s
            );
            assert!(
                (m.dead_zone_us - d).abs() <= 2.0,
                "M{} dead zone {}",
                m.motor,
                m.dead_zone_us
            );
            assert!(
                rel(m.gain_rad_s_per_us, k) < 0.02,
                "M{} gain {}",
                m.motor,
                m.gain_rad_s_per_us
            );
            assert!((m.pwm0_us - p0).abs() < 2.0, "M{} PWM_0 {}", m.motor, m.pwm0_us);
        }
        let w = fit.omega_max_rad_s().expect("the sweep reaches saturation");
        assert!(rel(w, v.motors.omega_max_rad_s) < 0.02, "omega_max {w}");
    }
}

#[test]
fn motor_time_constant_is_recovered_within_three_percent() {
    for (v, seed) in [(Vehicle::default(), 3), (other_vehicle(), 4)] {
        for motor in 1..=4 {
            let data = synth::motor_step_response(&v, motor, 1250.0, 1350.0, 0.5, 2.0, 200.0, 4.0, seed + motor as u64);
            let fit = fit_motor_step(&data).unwrap();
            println!(
                "M{motor}: tau {:.4}±{:.4} s (truth {}, {:.2} %), delay {:.4} s, gain {:.3}",
                fit.tau_s,
                fit.tau_std_s,
                v.motors.tau_s,
                100.0 * rel(fit.tau_s, v.motors.tau_s),
                fit.delay_s,
                fit.gain_rad_s_per_us
            );
            assert!(rel(fit.tau_s, v.motors.tau_s) < 0.03, "tau {}", fit.tau_s);
            assert!(fit.settled);
        }
    }
}

#[test]
fn a_step_from_standstill_gives_the_same_time_constant() {
    // Fig. 6 may start with the motor stopped (PWM in the dead zone): ω_ss jumps from 0.
    let v = Vehicle::default();
    let data = synth::motor_step_response(&v, 3, 1000.0, 1300.0, 0.4, 1.6, 200.0, 4.0, 8);
    let fit = fit_motor_step(&data).unwrap();
    println!(
        "from standstill: tau {:.4} ± {:.4} s (truth {})",
        fit.tau_s, fit.tau_std_s, v.motors.tau_s
    );
    assert!(fit.omega_initial_rad_s.abs() < 1.0, "{fit:?}");
    assert!(rel(fit.tau_s, v.motors.tau_s) < 0.03, "tau {}", fit.tau_s);
}

#[test]
fn noise_psd_and_allan_white_noise_are_recovered_within_ten_percent() {
    for (v, seed) in [(Vehicle::default(), 11), (other_vehicle(), 12)] {
        // 10 minutes at 100 Hz, at rest
        let data = synth::imu_at_rest(&v, 100.0, 600.0, seed, 0);
        let r = analyze_noise(&data, &NoiseOptions::default()).unwrap();
        let truth: Vec<(&str, f64)> = vec![
            ("gyr_x", v.gyro.noise_psd_deg2_s2_hz[0]),
            ("gyr_y", v.gyro.noise_psd_deg2_s2_hz[1]),
            ("gyr_z", v.gyro.noise_psd_deg2_s2_hz[2]),
            ("acc_x", v.accelerometer.noise_psd_m2_s4_hz[0]),
            ("acc_y", v.accelerometer.noise_psd_m2_s4_hz[1]),
            ("acc_z", v.accelerometer.noise_psd_m2_s4_hz[2]),
            ("heading", v.compass.heading_noise_psd_deg2_hz),
        ];
        for (name, n) in truth {
            let psd = r.psd[name];
            let white = r.allan[name].white_noise.unwrap();
            println!(
                "{name}: PSD {psd:.5} (truth {n}, {:.2} %), Allan white {white:.5} (truth {:.5}, {:.2} %)",
                100.0 * rel(psd, n),
                n.sqrt(),
                100.0 * rel(white, n.sqrt())
            );
            assert!(rel(psd, n) < 0.10, "{name} PSD {psd} vs {n}");
            assert!(
                rel(white, n.sqrt()) < 0.10,
                "{name} Allan white noise {white} vs {}",
                n.sqrt()
            );
        }
    }
}

#[test]
fn a_gyro_bias_is_flagged_and_the_accelerometer_has_none() {
    let v = Vehicle::default();
    let bias = Vector3::new(0.5f64, -0.3, 0.0).map(f64::to_radians);
    let data = synth::imu_at_rest_with(&v, 100.0, 300.0, 5, 0, |s| s.gyro.set_bias_rad_s(bias));
    let r = analyze_noise(&data, &NoiseOptions::default()).unwrap();
    for (name, b) in [("gyr_x", 0.5), ("gyr_y", -0.3)] {
        let c = &r.bias[name];
        println!("{name}: mean {:.4} ± {:.4} deg/s (set {b})", c.mean, c.std_error);
        assert!(c.significant && (c.mean - b).abs() < 5.0 * c.std_error + 0.05, "{c:?}");
    }
    for name in ["acc_x", "acc_y", "acc_z"] {
        let c = &r.bias[name];
        println!(
            "{name}: mean {:.5} ± {:.5} (expected {:?})",
            c.mean, c.std_error, c.expected
        );
        assert!(!c.significant, "{name}: {c:?}");
    }
}

#[test]
fn rate_random_walk_shows_on_the_rising_allan_slope() {
    let mut v = Vehicle::default();
    v.gyro.bias_random_walk_deg_s_sqrt_s = 0.2; // crossover with white noise near 4 s
    let data = synth::imu_at_rest(&v, 100.0, 1200.0, 21, 0);
    let r = analyze_noise(&data, &NoiseOptions::default()).unwrap();
    for name in ["gyr_x", "gyr_y", "gyr_z"] {
        let a = &r.allan[name];
        let k = a.random_walk.expect("a +1/2 slope");
        println!(
            "{name}: random walk {k:.4} (truth 0.2), bias instability {:?} at {:?} s",
            a.bias_instability, a.bias_instability_tau_s
        );
        assert!(rel(k, 0.2) < 0.3, "{name}: K = {k}");
    }
    let merged = r.gyro_random_walk().unwrap();
    assert!(rel(merged, 0.2) < 0.2, "mean K {merged}");
}
