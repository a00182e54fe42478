//! Bad input never panics: each case is an error that says what is wrong with
//! the data, and where (the file's line).

use hoverlab_identify::motor_static::{MotorStaticData, MotorStaticOptions, fit_motor_static};
use hoverlab_identify::motor_step::{MotorStepData, fit_motor_step};
use hoverlab_identify::noise::{NoiseData, NoiseOptions, analyze_noise};
use hoverlab_identify::range_finder::{RangeFinderData, fit_range_finder};
use hoverlab_model::Vehicle;

fn rf(csv: &str) -> String {
    RangeFinderData::from_csv(csv)
        .and_then(|d| fit_range_finder(&d))
        .unwrap_err()
        .to_string()
}
fn ms(csv: &str) -> String {
    MotorStaticData::from_csv(csv)
        .and_then(|d| fit_motor_static(&d, &Vehicle::default(), &MotorStaticOptions::default()))
        .unwrap_err()
        .to_string()
}
fn st(csv: &str) -> String {
    MotorStepData::from_csv(csv)
        .and_then(|d| fit_motor_step(&d))
        .unwrap_err()
        .to_string()
}
fn nz(csv: &str) -> String {
    NoiseData::from_csv(csv)
        .and_then(|d| analyze_noise(&d, &NoiseOptions::default()))
        .unwrap_err()
        .to_string()
}

#[test]
fn range_finder_bad_input() {
    let e = rf("distance_cm,adc\n10,900\n20,500\n");
    assert!(e.contains("2 usable points") && e.contains("at least 4"), "{e}");
    let e = rf("distance_cm,adc\n10,900\n20,nan\n30,300\n40,200\n");
    assert!(e.contains("line 3") && e.contains("`adc`") && e.contains("NaN"), "{e}");
    let e = rf("distance_cm,adc\n10,300\n20,300\n30,300\n40,300\n");
    assert!(e.contains("`adc` has only 1 distinct"), "{e}");
    let e = rf("distance_cm,adc\n10,100\n20,300\n30,200\n40,500\n50,400\n");
    assert!(e.contains("does not fall") && e.contains("line"), "{e}");
    let e = rf("adc,height\n1,2\n");
    assert!(
        e.contains("missing column `distance_cm`") && e.contains("adc,height"),
        "{e}"
    );
    let e = rf("");
    assert!(e.contains("empty") && e.contains("distance_cm,adc"), "{e}");
    let e = rf("distance_cm,adc\n10,900\n20\n");
    assert!(e.contains("line 3") && e.contains("1 fields"), "{e}");
}

#[test]
fn motor_static_bad_input() {
    let e = ms("motor,pwm_us,omega_rad_s\n1,1100,0\n1,1200,300\n1,1300,inf\n");
    assert!(e.contains("line 4") && e.contains("omega_rad_s"), "{e}");
    let e = ms("motor,pwm_us,omega_rad_s\n1,1100,0\n1,1200,0\n1,1300,0\n");
    assert!(e.contains("motor 1") && e.contains("never spins"), "{e}");
    let e = ms("motor,pwm_us,omega_rad_s\n2,1100,0\n2,1200,300\n2,1250,400\n2,1300,0\n2,1350,500\n2,1400,600\n");
    assert!(
        e.contains("motor 2") && e.contains("line 5") && e.contains("must rise"),
        "{e}"
    );
    let e = ms("motor,pwm_us,omega_rad_s\n4,1100,0\n4,1200,300\n4,1300,500\n");
    assert!(e.contains("motor 4") && e.contains("at least 4"), "{e}");
    let e = ms("motor,pwm_us,omega_rad_s\n3,1100,0\n3,1200,300\n3,1200,301\n3,1200,299\n3,1200,300\n");
    assert!(e.contains("motor 3") && e.contains("distinct PWM"), "{e}");
    let e = ms("motor,pwm_us,omega_rad_s\n1,1100,-5\n");
    assert!(e.contains("line 2") && e.contains("negative"), "{e}");
    let e = ms("motor,pwm_us,omega_rad_s\nfront,1100,0\n");
    assert!(e.contains("line 2") && e.contains("`front`"), "{e}");
}

#[test]
fn motor_step_bad_input() {
    let flat: String = (0..30).map(|k| format!("{},1300,450\n", k as f64 * 0.01)).collect();
    let e = st(&format!("t_s,pwm_us,omega_rad_s\n{flat}"));
    assert!(e.contains("no PWM step"), "{e}");
    let dead: String = (0..30)
        .map(|k| format!("{},{},0\n", k as f64 * 0.01, if k < 10 { 1000 } else { 1150 }))
        .collect();
    let e = st(&format!("t_s,pwm_us,omega_rad_s\n{dead}"));
    assert!(
        e.contains("does not change") && e.contains("line 12") && e.contains("dead zone"),
        "{e}"
    );
    let e = st("t_s,pwm_us,omega_rad_s\n0,1200,300\n0.01,1300,300\n");
    assert!(e.contains("at least 7"), "{e}");
    let mut rows: Vec<String> = (0..30)
        .map(|k| format!("{},{},400", k as f64 * 0.01, if k < 10 { 1250 } else { 1300 }))
        .collect();
    rows[20] = "0.2,1300,NaN".into();
    let e = st(&format!("t_s,pwm_us,omega_rad_s\n{}\n", rows.join("\n")));
    assert!(e.contains("line 22") && e.contains("NaN"), "{e}");
}

#[test]
fn noise_bad_input() {
    let e = nz("t_s,gyr_x\n0,0.1\n0.01,0.2\n");
    assert!(e.contains("2 usable points") && e.contains("at least 64"), "{e}");
    let e = nz("t_s,temperature\n0,20\n");
    assert!(e.contains("missing column `gyr_x"), "{e}");
    let rows: String = (0..100).map(|k| format!("{},0.01\n", k as f64 * 0.01)).collect();
    let e = nz(&format!("t_s,gyr_x\n{rows}"));
    assert!(e.contains("`gyr_x` is constant"), "{e}");
    let rows: String = (0..100)
        .map(|k| format!("{},{}\n", if k == 50 { 0.3 } else { k as f64 * 0.01 }, (k % 7) as f64))
        .collect();
    let e = nz(&format!("t_s,gyr_x\n{rows}"));
    assert!(e.contains("line 52") && e.contains("does not increase"), "{e}");
}
