//! Issue 13's scenario sections `[integral]` and `[barometer]`: every value checked,
//! the field named; unknown keys refused; the sections round-trip through TOML; the
//! same seed gives the same run.

use hoverlab_model::Vehicle;
use hoverlab_sim::{Designed, RunOptions, Scenario, run};

const BASE: &str = r#"
name = "aids"
duration_s = 3.0
[controller]
kind = "dlqr8"
"#;

fn err(extra: &str) -> String {
    Scenario::from_toml(&format!("{BASE}{extra}")).unwrap_err().to_string()
}

#[test]
fn integral_values_are_checked_with_the_field_named() {
    assert!(err("[integral]\nq_int = [1.0, -2.0]\n").contains("integral.q_int[1]"));
    assert!(err("[integral]\nq_int = [1.0, nan]\n").contains("integral.q_int[1]"));
    assert!(err("[integral]\nq_int = [1.0]\n").contains("integral.q_int"));
    assert!(err("[integral]\nwindup = \"none\"\n").contains("windup"));
    assert!(err("[integral]\nanti_windup = \"back\"\n").contains("back"));
    let lqr12 = BASE.replace("dlqr8", "lqr12");
    let e = Scenario::from_toml(&format!("{lqr12}[integral]\n"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("integral") && e.contains("dlqr8"), "{e}");
}

#[test]
fn barometer_values_are_checked_with_the_field_named() {
    for (key, bad) in [
        ("sensor.rate_hz", "-50.0"),
        ("sensor.rate_hz", "30.0"),
        ("sensor.noise_std_pa", "-1.0"),
        ("sensor.noise_std_pa", "nan"),
        ("sensor.quantization_pa", "-1.0"),
        ("sensor.bias_random_walk_pa_sqrt_s", "-0.1"),
        ("sensor.initial_bias_pa", "inf"),
        ("sensor.ground_pressure_pa", "0.0"),
        ("filter.accel_std_m_s2", "0.0"),
        ("filter.baro_std_m", "-0.1"),
        ("filter.baro_bias_rw_m_sqrt_s", "nan"),
        ("filter.range_std_m", "0.0"),
        ("filter.range_valid_below_m", "-1.0"),
    ] {
        let (section, field) = key.split_once('.').unwrap();
        let e = err(&format!("[barometer.{section}]\n{field} = {bad}\n"));
        assert!(e.contains(&format!("barometer.{key}")), "{key} = {bad}: {e}");
    }
    assert!(err("[barometer]\nfeed = true\n").contains("feed"));
    assert!(err("[barometer.sensor]\nrate = 50.0\n").contains("rate"));
}

#[test]
fn sections_round_trip_and_the_same_seed_gives_the_same_run() {
    let text = format!(
        "{BASE}[integral]\nanti_windup = \"none\"\nq_int = [10.0, 2.0]\n[barometer]\nfeed_controller = true\n[barometer.sensor]\nrate_hz = 25.0\n"
    );
    let sc = Scenario::from_toml(&text).unwrap();
    assert_eq!(Scenario::from_toml(&sc.to_toml()).unwrap(), sc);
    let v = Vehicle::default();
    let d = Designed::paper(&v, 50.0).unwrap();
    let a = run(&sc, &v, &d, 2, RunOptions::default()).unwrap();
    let b = run(&sc, &v, &d, 2, RunOptions::default()).unwrap();
    assert_eq!(a.vertical, b.vertical);
    assert_eq!(a.truth_pos, b.truth_pos);
    let c = run(&sc, &v, &d, 3, RunOptions::default()).unwrap();
    assert_ne!(a.vertical.filter_z_m, c.vertical.filter_z_m);
}

#[test]
fn position_values_are_checked_with_the_field_named() {
    for (key, bad) in [
        ("sensor.rate_hz", "0.0"),
        ("sensor.rate_hz", "33.0"),
        ("sensor.noise_std_m", "-0.01"),
        ("sensor.noise_std_m", "nan"),
        ("sensor.delay_s", "-0.1"),
        ("sensor.delay_s", "5.0"),
        ("filter.accel_std_m_s2", "0.0"),
        ("filter.position_std_m", "-1.0"),
        ("outer.q_position", "0.0"),
        ("outer.q_speed", "-1.0"),
        ("outer.q_int", "0.0"),
        ("outer.r_accel", "nan"),
        ("outer.max_tilt_deg", "60.0"),
        ("outer.inner_tau_s", "0.0"),
    ] {
        let (section, field) = key.split_once('.').unwrap();
        let e = err(&format!("[position.{section}]\n{field} = {bad}\n"));
        assert!(e.contains(&format!("position.{key}")), "{key} = {bad}: {e}");
    }
    assert!(err("[position]\nkind = \"pid\"\n").contains("pid"));
    assert!(err("[position.sensor]\nnoise = 0.1\n").contains("noise"));
    let e = err("[position.sensor]\nnoise_std_m = 0.0\n");
    assert!(e.contains("position.filter.position_std_m"), "{e}");
    let lqr12 = BASE.replace("dlqr8", "lqr12");
    let e = Scenario::from_toml(&format!("{lqr12}[position]\n"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("position") && e.contains("dlqr8"), "{e}");
    let ok = format!("{BASE}[position]\nkind = \"lqi12\"\n[position.sensor]\nrate_hz = 10.0\ndelay_s = 0.2\n");
    let sc = Scenario::from_toml(&ok).unwrap();
    assert_eq!(Scenario::from_toml(&sc.to_toml()).unwrap(), sc);
}
