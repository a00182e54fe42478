//! Uncertainty and Monte Carlo (issue 13 item 3): the draws' empirical spread against the
//! stated uniform spread, the true plant they build, the nearest-rank statistics, validation
//! naming the field, and the same bytes at any thread count.

use hoverlab_model::{PlantState, Vehicle};
use hoverlab_sim::monte_carlo::{run_stats, spread, summarize};
use hoverlab_sim::uncertainty::{Draw, UncertaintyConfig, true_plant};
use hoverlab_sim::{Designed, Scenario};

#[test]
fn draws_are_uniform_within_the_stated_spread() {
    let cfg = UncertaintyConfig {
        mass_rel: 0.1,
        motor_tau_rel: 0.2,
        dead_zone_us: 5.0,
        ..UncertaintyConfig::default()
    };
    let n = 4000;
    let draws: Vec<Draw> = (0..n).map(|t| Draw::of_trial(&cfg, 3, t)).collect();
    let check = |name: &str, x: Vec<f64>, centre: f64, half: f64| {
        let m = x.iter().sum::<f64>() / n as f64;
        let sd = (x.iter().map(|v| (v - m).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt();
        // U[c − a, c + a]: std a / √3; the mean within 4 standard errors
        assert!(x.iter().all(|v| (v - centre).abs() <= half), "{name} outside ±{half}");
        assert!(
            (m - centre).abs() < 4.0 * half / 3f64.sqrt() / (n as f64).sqrt(),
            "{name} mean {m}"
        );
        assert!((sd / (half / 3f64.sqrt()) - 1.0).abs() < 0.05, "{name} std {sd}");
        let (lo, hi) = x
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(*v), b.max(*v)));
        assert!(hi - lo > 1.98 * half, "{name} range {lo}..{hi} does not fill ±{half}");
    };
    check("mass", draws.iter().map(|d| d.mass).collect(), 1.0, 0.1);
    check("tau[2]", draws.iter().map(|d| d.motor_tau[2]).collect(), 1.0, 0.2);
    check(
        "dead_zone[0]",
        draws.iter().map(|d| d.dead_zone_us[0]).collect(),
        0.0,
        5.0,
    );
    // spreads left at 0 draw the nominal value exactly
    assert!(draws.iter().all(|d| d.inertia == [1.0; 3] && d.motor_gain == [1.0; 4]));
    // each motor draws its own τ
    assert!(draws.iter().any(|d| d.motor_tau[0] != d.motor_tau[1]));
}

#[test]
fn the_true_plant_carries_the_draw_and_keeps_the_nominal_hover_speed_at_trim() {
    let v = Vehicle::default();
    let cfg = UncertaintyConfig {
        mass_rel: 0.1,
        motor_gain_rel: 0.1,
        motor_tau_rel: 0.2,
        ..UncertaintyConfig::default()
    };
    let d = Draw::of_trial(&cfg, 1, 5);
    let (p, tv) = true_plant(&cfg, &v, PlantState::hover(&v), 1, 5).unwrap();
    assert!((tv.rigid_body.mass_kg / v.rigid_body.mass_kg - d.mass).abs() < 1e-12);
    let w0 = v.hover_omega_rad_s();
    for k in 0..4 {
        let c = &p.actuators.curves[k];
        let p0 = v.motors.pwm0_us[k];
        assert!((c.omega_ss(p0) - w0).abs() < 1e-9, "motor {k} at PWM_0");
        let slope = (c.omega_ss(p0 + 1e-3) - c.omega_ss(p0 - 1e-3)) / 2e-3;
        assert!((slope / v.motors.gain_rad_s_per_us[k] - d.motor_gain[k]).abs() < 1e-6);
        assert_eq!(p.actuators.tau_scale[k], d.motor_tau[k]);
    }
    // no spread: the nominal plant itself
    let (p0, v0) = true_plant(&UncertaintyConfig::default(), &v, PlantState::hover(&v), 1, 5).unwrap();
    assert_eq!(v0, v);
    assert_eq!(p0.actuators, hoverlab_model::Actuators::new(&v));
}

#[test]
fn spread_is_mean_nearest_rank_p95_and_max() {
    let s = spread((1..=100).rev().map(f64::from)).unwrap();
    assert_eq!((s.mean, s.p95, s.worst, s.n), (50.5, 95.0, 100.0, 100));
    let s = spread([3.0, f64::NAN, 1.0]).unwrap();
    assert_eq!((s.p95, s.worst, s.n), (3.0, 3.0, 2));
    assert!(spread([f64::NAN]).is_none());
}

#[test]
fn bad_uncertainty_and_disturbance_values_name_the_field() {
    let base = "name = \"t\"\nduration_s = 1.0\n[controller]\nkind = \"lqr12\"\n";
    for (section, field) in [
        ("[uncertainty]\nmass_rel = 1.0", "uncertainty.mass_rel"),
        ("[uncertainty]\nmotor_gain_rel = 1.5", "uncertainty.motor_gain_rel"),
        ("[uncertainty]\nmotor_tau_rel = -0.1", "uncertainty.motor_tau_rel"),
        ("[uncertainty]\ninertia_rel = nan", "uncertainty.inertia_rel"),
        ("[uncertainty]\nbattery_sag = 1.0", "uncertainty.battery_sag"),
        ("[uncertainty]\ndead_zone_us = -1.0", "uncertainty.dead_zone_us"),
        ("[uncertainty]\nrange_bias_cm = inf", "uncertainty.range_bias_cm"),
        ("[uncertainty]\nmass = 0.1", "mass"),
        (
            "[disturbance.turbulence]\nintensity_m_s = -1.0\nspeed_m_s = 2.0",
            "disturbance.turbulence.intensity_m_s",
        ),
        (
            "[disturbance.turbulence]\nsigma_m_s = [1.0, nan, 1.0]\nspeed_m_s = 2.0",
            "disturbance.turbulence.sigma_m_s",
        ),
        (
            "[disturbance.turbulence]\nintensity_m_s = 1.0",
            "disturbance.turbulence.speed_m_s",
        ),
        (
            "[disturbance.turbulence]\nintensity_m_s = 1.0\nspeed_m_s = 2.0\nscale_lengths_m = [1.0, 0.0, 1.0]",
            "disturbance.turbulence.scale_lengths_m",
        ),
        (
            "[disturbance.turbulence]\nintensity_m_s = 1.0\nspeed_m_s = 2.0\ngain = 3.0",
            "gain",
        ),
        (
            "[disturbance.wind]\nvelocity_ned_m_s = [nan, 0.0, 0.0]",
            "disturbance.wind.velocity_ned_m_s",
        ),
        (
            "[[disturbance.gust]]\nstart_s = 1.0\nduration_s = 0.0\namplitude_ned_m_s = [1.0, 0.0, 0.0]",
            "disturbance.gust[0].duration_s",
        ),
        (
            "[[disturbance.gust]]\nstart_s = -1.0\nduration_s = 1.0\namplitude_ned_m_s = [1.0, 0.0, 0.0]",
            "disturbance.gust[0].start_s",
        ),
    ] {
        let e = Scenario::from_toml(&format!("{base}{section}\n"))
            .unwrap_err()
            .to_string();
        assert!(e.contains(field), "{section}: {e}");
    }
}

/// Table VII's hover, short, with turbulence, drag and every spread: the Monte Carlo's input.
fn mc_scenario() -> Scenario {
    Scenario::from_toml(
        r#"
name = "mc"
duration_s = 3.0
accelerometer = "quasi-static"
[noise]
bandwidth_hz = 1.0
[controller]
kind = "dlqr8"
[disturbance.turbulence]
intensity_m_s = 1.0
speed_m_s = 2.0
[uncertainty]
mass_rel = 0.1
motor_gain_rel = 0.1
motor_tau_rel = 0.2
dead_zone_us = 3.0
battery_sag = 0.05
[[reference]]
t_s = 0.0
z_m = -1.0
"#,
    )
    .unwrap()
}

#[test]
fn monte_carlo_gives_the_same_bytes_at_any_thread_count() {
    let sc = mc_scenario();
    let mut v = Vehicle::default();
    v.drag.linear_n_s_m = [0.4, 0.4, 0.1];
    let d = Designed::paper(&v, sc.rates.control_hz).unwrap();
    let go = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            let t = run_stats(&sc, &v, &d, 6, &|| {}).unwrap();
            serde_json::to_string(&(summarize(&t), &t)).unwrap()
        })
    };
    let one = go(1);
    assert_eq!(one, go(3));
    // the trials differ from one another (the draws and the turbulence are per trial)
    let t: serde_json::Value = serde_json::from_str(&one).unwrap();
    let e: Vec<f64> = t[1]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x["position_error_rms_m"].as_f64().unwrap())
        .collect();
    assert!(e.windows(2).all(|w| w[0] != w[1]), "{e:?}");
}
