//! `hoverlab identify <step>` end to end: simulated bench files (the model's
//! actuators and sensors via `hoverlab_identify::synth`) in, fitted parameters,
//! JSON, SVG plot and a merged vehicle file out; bad files give a clear error.

use hoverlab_identify::synth;
use hoverlab_model::Vehicle;
use serde_json::Value;
use std::path::Path;
use std::process::{Command, Output};

fn hoverlab(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_hoverlab"))
        .args(args)
        .output()
        .expect("the hoverlab binary runs")
}

fn ok(args: &[&str]) -> String {
    let out = hoverlab(args);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "hoverlab {args:?} failed:\n{stderr}");
    String::from_utf8(out.stdout).unwrap()
}

fn fail(args: &[&str]) -> String {
    let out = hoverlab(args);
    assert!(!out.status.success(), "hoverlab {args:?} should fail");
    String::from_utf8_lossy(&out.stderr).into_owned()
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn rel(x: f64, truth: f64) -> f64 {
    (x - truth).abs() / truth.abs()
}

#[test]
fn range_finder_json_plot_and_merge() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("rf.csv");
    let mut truth = Vehicle::default();
    truth.range_finder.a_cm = 15500.0;
    truth.range_finder.c_cm = -5.0;
    let distances: Vec<f64> = (0..=28).map(|k| 10.0 + 5.0 * k as f64).collect();
    std::fs::write(&input, synth::range_finder_sweep(&truth, &distances, 4, 9).to_csv()).unwrap();
    let merged = dir.path().join("vehicle.toml");
    let out = ok(&[
        "identify",
        "range-finder",
        "--input",
        s(&input),
        "--json",
        "--merge-into",
        s(&merged),
    ]);
    let j: Value = serde_json::from_str(&out).expect("stdout is one JSON object");
    let (a, b, c) = (
        j["a"].as_f64().unwrap(),
        j["b"].as_f64().unwrap(),
        j["c"].as_f64().unwrap(),
    );
    // the curve, not each strongly correlated constant, is what the data pins down to 1 %
    for adc in [5.0, 20.0, 50.0, 100.0, 200.0, 400.0, 600.0] {
        let truth = 15500.0 / (adc + 91.8) - 5.0;
        let fit = a / (adc + b) + c;
        assert!(
            rel(fit, truth) < 0.01,
            "adc {adc}: {fit} vs {truth} (a {a}, b {b}, c {c})"
        );
    }
    assert!(
        (a - 15500.0).abs() < 3.0 * j["a_std"].as_f64().unwrap(),
        "a = {a} beyond 3 standard errors"
    );
    for key in ["b", "c", "rms_residual_cm", "a_std", "b_std", "c_std"] {
        assert!(j[key].as_f64().is_some(), "missing {key} in {j}");
    }
    assert!(j["toml_fragment"].as_str().unwrap().contains("[range_finder]\na_cm = "));
    // default plot beside the input
    let svg = std::fs::read_to_string(dir.path().join("rf.svg")).unwrap();
    assert!(
        svg.starts_with("<svg") && svg.contains("Fig. 3"),
        "{}",
        &svg[..100.min(svg.len())]
    );
    let v = Vehicle::from_toml(&std::fs::read_to_string(&merged).unwrap()).unwrap();
    assert!(rel(v.range_finder.a_cm, a) < 1e-6, "{} vs {a}", v.range_finder.a_cm);
    assert_eq!(v.motors, Vehicle::default().motors);
    // the merged file is a vehicle file the other commands take
    let printed = ok(&["vehicle", "--vehicle", s(&merged)]);
    assert!(printed.contains("a_cm = "), "{printed}");
}

#[test]
fn motor_static_text_and_merge_into_a_given_vehicle() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("tach.csv");
    let mut pwm: Vec<f64> = (1150..1300).map(f64::from).collect();
    pwm.extend((1300..=1900).step_by(10).map(f64::from));
    std::fs::write(&input, synth::motor_sweep(&Vehicle::default(), &pwm, 3.0, 1).to_csv()).unwrap();
    // a user's vehicle file, with other values the merge must keep
    let mut mine = Vehicle::default();
    mine.motors.tau_s = 0.2;
    mine.range_finder.a_cm = 15000.0;
    let base = dir.path().join("mine.toml");
    std::fs::write(&base, mine.to_toml()).unwrap();
    let merged = dir.path().join("merged.toml");
    let plot = dir.path().join("plots/static.svg");
    let out = ok(&[
        "identify",
        "motor-static",
        "--input",
        s(&input),
        "--vehicle",
        s(&base),
        "--merge-into",
        s(&merged),
        "--plot",
        s(&plot),
    ]);
    assert!(
        out.contains("Table II") && out.contains("[motors]\ndead_zone_us = [1179.0, 1184.0, 1190.0, 1260.0]"),
        "{out}"
    );
    assert!(std::fs::read_to_string(&plot).unwrap().contains("Fig. 5"));
    let v = Vehicle::from_toml(&std::fs::read_to_string(&merged).unwrap()).unwrap();
    assert_eq!(v.motors.dead_zone_us, [1179.0, 1184.0, 1190.0, 1260.0]);
    for i in 0..4 {
        let k = Vehicle::default().motors.gain_rad_s_per_us[i];
        assert!(
            rel(v.motors.gain_rad_s_per_us[i], k) < 0.02,
            "k_{i} {}",
            v.motors.gain_rad_s_per_us[i]
        );
    }
    assert_eq!((v.motors.tau_s, v.range_finder.a_cm), (0.2, 15000.0));
    // `hoverlab design` takes the merged file: the identified k_i enter the B matrix (eq. 13b)
    let design = ok(&["design", "--vehicle", s(&merged), "--json"]);
    let d: Value = serde_json::from_str(&design).expect("design prints JSON");
    assert!(d.get("lqr12").is_some(), "{design}");

    let j: Value = serde_json::from_str(&ok(&[
        "identify",
        "motor-static",
        "--input",
        s(&input),
        "--json",
        "--no-plot",
    ]))
    .unwrap();
    let m = &j["motors"][2];
    assert_eq!(m["motor"], 3);
    assert_eq!(m["dead_zone_us"].as_f64(), Some(1190.0));
    assert_eq!(m["poly"].as_array().unwrap().len(), 3);
    assert!(rel(m["pwm0_us"].as_f64().unwrap(), 1265.9) < 0.001, "{m}");
}

#[test]
fn motor_step_and_noise_round_trip() {
    let dir = tempfile::tempdir().unwrap();
    let v = Vehicle::default();
    let step = dir.path().join("step.csv");
    std::fs::write(
        &step,
        synth::motor_step_response(&v, 2, 1250.0, 1350.0, 0.5, 2.0, 200.0, 4.0, 2).to_csv(),
    )
    .unwrap();
    let j: Value = serde_json::from_str(&ok(&["identify", "motor-step", "--input", s(&step), "--json"])).unwrap();
    let tau = j["tau_s"].as_f64().unwrap();
    assert!(rel(tau, 0.162) < 0.03, "tau {tau}");
    assert!(dir.path().join("step.svg").exists());

    let on = dir.path().join("on.csv");
    let off = dir.path().join("off.csv");
    std::fs::write(&on, synth::imu_at_rest(&v, 100.0, 120.0, 3, 0).to_csv()).unwrap();
    let mut quiet = v.clone();
    quiet.gyro.noise_psd_deg2_s2_hz = [0.05, 0.05, 0.05];
    std::fs::write(&off, synth::imu_at_rest(&quiet, 100.0, 120.0, 4, 0).to_csv()).unwrap();
    let merged = dir.path().join("v.toml");
    let out = ok(&[
        "identify",
        "noise",
        "--input",
        s(&on),
        "--motors-off",
        s(&off),
        "--json",
        "--merge-into",
        s(&merged),
    ]);
    let j: Value = serde_json::from_str(&out).unwrap();
    let psd = j["psd"]["gyr_y"].as_f64().unwrap();
    assert!(rel(psd, 0.301) < 0.1, "gyr_y PSD {psd}");
    let acc = j["psd"]["acc_x"].as_f64().unwrap();
    assert!(rel(acc, 0.0932) < 0.1, "acc_x PSD {acc}");
    let white = j["allan"]["gyr_x"]["white_noise"].as_f64().unwrap();
    assert!(rel(white, 0.245f64.sqrt()) < 0.1, "white {white}");
    assert!(j["allan"]["gyr_z"].get("bias_instability").is_some() && j["allan"]["gyr_z"].get("random_walk").is_some());
    let ratio = j["psd_ratio_on_off"]["gyr_x"].as_f64().unwrap();
    assert!(rel(ratio, 0.245 / 0.05) < 0.15, "on/off ratio {ratio}");
    let merged = Vehicle::from_toml(&std::fs::read_to_string(&merged).unwrap()).unwrap();
    assert!(rel(merged.gyro.noise_psd_deg2_s2_hz[1], 0.301) < 0.1);
    assert!(
        std::fs::read_to_string(dir.path().join("on.svg"))
            .unwrap()
            .contains("Allan")
    );
}

#[test]
fn bad_files_give_a_clear_error_naming_the_line() {
    let dir = tempfile::tempdir().unwrap();
    let rf = dir.path().join("rf.csv");
    std::fs::write(&rf, "distance_cm,adc\n10,600\n20,nan\n30,300\n40,200\n").unwrap();
    let e = fail(&["identify", "range-finder", "--input", s(&rf)]);
    assert!(e.contains("rf.csv") && e.contains("line 3") && e.contains("adc"), "{e}");
    assert!(!e.contains("panicked"), "{e}");
    std::fs::write(&rf, "distance_cm,adc\n10,600\n20,500\n").unwrap();
    let e = fail(&["identify", "range-finder", "--input", s(&rf)]);
    assert!(e.contains("at least 4"), "{e}");

    let step = dir.path().join("step.csv");
    let flat: String = (0..40).map(|k| format!("{},1300,450\n", k as f64 * 0.01)).collect();
    std::fs::write(&step, format!("t_s,pwm_us,omega_rad_s\n{flat}")).unwrap();
    let e = fail(&["identify", "motor-step", "--input", s(&step)]);
    assert!(e.contains("no PWM step"), "{e}");

    let tach = dir.path().join("tach.csv");
    std::fs::write(
        &tach,
        "motor,pwm_us,omega_rad_s\n1,1200,300\n1,1250,400\n1,1300,500\n1,1350,600\n1,1400,700\n",
    )
    .unwrap();
    let e = fail(&["identify", "motor-static", "--input", s(&tach)]);
    assert!(e.contains("motor 1") && e.contains("dead zone"), "{e}");

    let e = fail(&["identify", "noise", "--input", s(&dir.path().join("missing.csv"))]);
    assert!(e.contains("cannot read") && e.contains("missing.csv"), "{e}");
    // a fragment that breaks the vehicle's rules is refused with the rule, and nothing is written:
    // this vehicle's speed controllers start at 1190 us, the measured dead zones lie below
    let mut base = Vehicle::default();
    base.motors.pwm_min_us = 1190.0;
    base.motors.dead_zone_us = [1200.0; 4];
    let base_path = dir.path().join("base.toml");
    std::fs::write(&base_path, base.to_toml()).unwrap();
    let mut pwm: Vec<f64> = (1150..1300).map(f64::from).collect();
    pwm.extend((1300..=1900).step_by(10).map(f64::from));
    std::fs::write(&tach, synth::motor_sweep(&Vehicle::default(), &pwm, 2.0, 5).to_csv()).unwrap();
    let out = dir.path().join("out.toml");
    let e = fail(&[
        "identify",
        "motor-static",
        "--input",
        s(&tach),
        "--vehicle",
        s(&base_path),
        "--merge-into",
        s(&out),
    ]);
    assert!(
        e.contains("does not fit the vehicle") && e.contains("pwm_min_us"),
        "{e}"
    );
    assert!(!out.exists(), "nothing written on error");
}
