//! Random, malformed tables through every step: each returns a result, never panics.

use hoverlab_identify::motor_static::{MotorStaticData, MotorStaticOptions, fit_motor_static};
use hoverlab_identify::motor_step::{MotorStepData, fit_motor_step};
use hoverlab_identify::noise::{NoiseData, NoiseOptions, analyze_noise};
use hoverlab_identify::range_finder::{RangeFinderData, fit_range_finder};
use hoverlab_model::Vehicle;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha20Rng;

fn field(rng: &mut ChaCha20Rng) -> String {
    match rng.next_u32() % 12 {
        0 => "nan".into(),
        1 => "-inf".into(),
        2 => String::new(),
        3 => "x".into(),
        4 => "0".into(),
        5 => format!("{}", -((rng.next_u32() % 1000) as f64)),
        6 => format!("{}", rng.next_u32() % 5),
        _ => format!(
            "{}",
            (rng.next_u32() % 2000) as f64 + (rng.next_u32() % 100) as f64 / 100.0
        ),
    }
}

fn table(rng: &mut ChaCha20Rng, header: &str, rows: usize) -> String {
    let cols = header.split(',').count();
    let mut s = format!("{header}\n");
    for _ in 0..rows {
        let k = if rng.next_u32().is_multiple_of(20) {
            cols + 1
        } else {
            cols
        };
        let f: Vec<String> = (0..k).map(|_| field(rng)).collect();
        s.push_str(&f.join(","));
        s.push('\n');
    }
    s
}

/// Rows of valid numbers with random structure (ties, constants, steps, reversals).
fn numeric(rng: &mut ChaCha20Rng, header: &str, rows: usize) -> String {
    let cols = header.split(',').count();
    let mut s = format!("{header}\n");
    let mut t = 0.0;
    for _ in 0..rows {
        t += 0.01;
        let f: Vec<String> = (0..cols)
            .map(|c| match (c, rng.next_u32() % 4) {
                (0, _) => format!("{t}"),
                (_, 0) => "1".into(),
                (_, 1) => format!("{}", 1 + rng.next_u32() % 4),
                _ => format!("{}", (rng.next_u32() % 1500) as f64 / 3.0),
            })
            .collect();
        s.push_str(&f.join(","));
        s.push('\n');
    }
    s
}

#[test]
fn random_tables_never_panic() {
    let mut rng = ChaCha20Rng::seed_from_u64(2024);
    let v = Vehicle::default();
    for round in 0..300 {
        let rows = (rng.next_u32() % 150) as usize;
        let gen_table = if round % 2 == 0 { table } else { numeric };
        let _ =
            RangeFinderData::from_csv(&gen_table(&mut rng, "distance_cm,adc", rows)).and_then(|d| fit_range_finder(&d));
        let _ = MotorStaticData::from_csv(&gen_table(&mut rng, "motor,pwm_us,omega_rad_s", rows))
            .and_then(|d| fit_motor_static(&d, &v, &MotorStaticOptions::default()));
        let _ = MotorStepData::from_csv(&gen_table(&mut rng, "t_s,pwm_us,omega_rad_s", rows))
            .and_then(|d| fit_motor_step(&d));
        let _ = NoiseData::from_csv(&gen_table(&mut rng, "t_s,gyr_x,acc_z,mag_x,mag_y", rows))
            .and_then(|d| analyze_noise(&d, &NoiseOptions::default()));
    }
    // mismatched lengths built in code
    let d = RangeFinderData {
        distance_cm: vec![1.0, 2.0],
        adc: vec![1.0],
        lines: vec![2, 3],
    };
    assert!(
        fit_range_finder(&d)
            .unwrap_err()
            .to_string()
            .contains("`adc` has 1 values")
    );
    let d = MotorStaticData::from_points(&[(9, 1200.0, 0.0)]);
    assert!(
        fit_motor_static(&d, &v, &MotorStaticOptions::default())
            .unwrap_err()
            .to_string()
            .contains("motor 9")
    );
    let mut bad = v.clone();
    bad.propeller.thrust_coeff = 0.0;
    let d = MotorStaticData::from_points(&[(1, 1200.0, 0.0)]);
    assert!(fit_motor_static(&d, &bad, &MotorStaticOptions::default()).is_err());
}
