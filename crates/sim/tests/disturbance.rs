//! Disturbances (issue 13 item 2) against independent references: the Dryden spectra's
//! closed-form variance and correlation (MIL-F-8785C / MIL-HDBK-1797), the drag force
//! F = −c (v − w) computed by hand, and a hover without position control drifting with a
//! steady wind until its airspeed is zero (the drag's equilibrium).

mod common;

use hoverlab_model::{Plant, PlantState, Vehicle};
use hoverlab_sim::disturbance::dryden::low_altitude_scale_lengths_m;
use hoverlab_sim::disturbance::{Dryden, Gust, GustShape, trial_rng};
use hoverlab_sim::{Designed, RunOptions, Scenario, run};
use nalgebra::{UnitQuaternion, Vector3};

/// Sample autocorrelation at `lag` of a zero-mean series.
fn autocorr(x: &[f64], lag: usize) -> f64 {
    let n = x.len() - lag;
    x[..n].iter().zip(&x[lag..]).map(|(a, b)| a * b).sum::<f64>() / n as f64
}

#[test]
fn dryden_variance_and_correlation_match_the_handbook_closed_forms() {
    let (sigma, l, v, dt) = ([1.0, 0.7, 0.5], [6.0, 4.0, 2.0], 2.0, 0.01);
    let mut rng = trial_rng(42, 0, 8);
    let mut d = Dryden::new(sigma, l, v, dt, &mut rng);
    let n = 2_000_000; // 20 000 s: ≥ 6 600 correlation times on every axis
    let mut s: [Vec<f64>; 3] = Default::default();
    for _ in 0..n {
        let x = d.step(&mut rng);
        for k in 0..3 {
            s[k].push(x[k]);
        }
    }
    for k in 0..3 {
        let t = l[k] / v;
        for lag_t in [0.0, 0.5, 1.0, 2.0] {
            let lag = (lag_t * t / dt).round() as usize;
            let tau = lag as f64 * dt;
            let r = autocorr(&s[k], lag);
            // R_u = σ² e^{−Vτ/L}; R_v = R_w = σ² (1 − Vτ / (2L)) e^{−Vτ/L}
            let expect = sigma[k].powi(2)
                * if k == 0 {
                    (-tau / t).exp()
                } else {
                    (1.0 - tau / (2.0 * t)) * (-tau / t).exp()
                };
            assert!(
                (r - expect).abs() < 0.04 * sigma[k].powi(2),
                "axis {k} lag {tau:.2} s: R {r:.4} against {expect:.4}"
            );
        }
    }
}

#[test]
fn dryden_one_sided_psd_matches_the_handbook_spectrum() {
    // Φ_u(ω) = σ² 2L/(πV) / (1 + (Lω/V)²) (one-sided, ω in rad/s): the periodogram averaged
    // over segments at a few frequencies, against it.
    let (sigma, l, v, dt) = (1.0, 5.0, 2.5, 0.05);
    let mut rng = trial_rng(7, 3, 8);
    let mut d = Dryden::new([sigma; 3], [l; 3], v, dt, &mut rng);
    let seg = 1024usize;
    let segs = 400;
    let freqs = [2usize, 8, 32]; // bins: ω = 2π k / (seg dt)
    let mut acc = [[0.0f64; 2]; 3];
    for _ in 0..segs {
        let x: Vec<[f64; 3]> = (0..seg).map(|_| d.step(&mut rng)).collect();
        for (fi, &k) in freqs.iter().enumerate() {
            for (ai, axis) in [0usize, 1].iter().enumerate() {
                let (mut re, mut im) = (0.0, 0.0);
                for (i, xi) in x.iter().enumerate() {
                    let ph = 2.0 * std::f64::consts::PI * (k * i) as f64 / seg as f64;
                    re += xi[*axis] * ph.cos();
                    im -= xi[*axis] * ph.sin();
                }
                // one-sided PSD in (m/s)² per rad/s: 2 |X|² dt / (2π N)
                acc[fi][ai] += 2.0 * (re * re + im * im) * dt / (2.0 * std::f64::consts::PI * seg as f64);
            }
        }
    }
    for (fi, &k) in freqs.iter().enumerate() {
        let w = 2.0 * std::f64::consts::PI * k as f64 / (seg as f64 * dt);
        let x = l * w / v;
        let phi_u = sigma * sigma * 2.0 * l / (std::f64::consts::PI * v) / (1.0 + x * x);
        let phi_v = sigma * sigma * l / (std::f64::consts::PI * v) * (1.0 + 3.0 * x * x) / (1.0 + x * x).powi(2);
        for (ai, expect) in [phi_u, phi_v].iter().enumerate() {
            let got = acc[fi][ai] / segs as f64;
            // 400 averaged periodograms: ±5 % one sigma; the spectrum leaks a little at low k
            assert!(
                (got / expect - 1.0).abs() < 0.2,
                "axis {ai} ω {w:.3} rad/s: PSD {got:.4} against {expect:.4}"
            );
        }
    }
}

#[test]
fn low_altitude_scale_lengths_follow_mil_f_8785c() {
    // h = 100 ft: L_w = 100 ft, L_u = L_v = 100 / (0.177 + 0.0823)^1.2 ft = 505.3 ft
    let l = low_altitude_scale_lengths_m(100.0 * 0.3048);
    assert!((l[2] - 30.48).abs() < 1e-9);
    assert!((l[0] / 0.3048 - 505.3).abs() < 0.5, "{}", l[0] / 0.3048);
    assert_eq!(l[0], l[1]);
    // below 10 ft the form is held at 10 ft
    assert_eq!(low_altitude_scale_lengths_m(1.0), low_altitude_scale_lengths_m(3.048));
}

#[test]
fn gusts_have_their_shape() {
    let g = Gust {
        start_s: 2.0,
        duration_s: 4.0,
        amplitude_ned_m_s: [0.0, 3.0, -1.0],
        shape: GustShape::OneMinusCosine,
    };
    assert_eq!(g.at(1.9), [0.0; 3]);
    assert!((g.at(4.0)[1] - 3.0).abs() < 1e-12 && (g.at(4.0)[2] + 1.0).abs() < 1e-12);
    assert!((g.at(3.0)[1] - 1.5).abs() < 1e-12); // a quarter: A/2 (1 − cos(π/2))
    assert!(g.at(6.0)[1].abs() < 1e-12 && g.at(6.1) == [0.0; 3]);
    let s = Gust {
        shape: GustShape::Step,
        ..g
    };
    assert_eq!(s.at(2.0), [0.0, 3.0, -1.0]);
    assert_eq!(s.at(6.0), [0.0; 3]);
}

#[test]
fn drag_force_is_minus_c_times_the_airspeed() {
    let mut v = Vehicle::default();
    v.drag.linear_n_s_m = [0.4, 0.3, 0.1];
    let m = v.rigid_body.mass_kg;
    let mut s = PlantState::hover(&v).at_height(1.0);
    s.q_body_to_world = UnitQuaternion::from_euler_angles(0.0, 0.0, std::f64::consts::FRAC_PI_2); // nose east
    s.vel_body = Vector3::new(0.5, -1.0, 0.2);
    let mut p = Plant::new(v.clone(), s);
    p.wind_ned_m_s = Vector3::new(2.0, 0.0, 0.5); // north, and down
    // by hand: nose east, so body x = east, body y = south (−north), body z = down;
    // wind in body = (0, −2, 0.5); air = v − w = (0.5, 1.0, −0.3); F = −c ⊙ air
    let f = p.drag_force_body();
    let expect = [-0.4 * 0.5, -0.3 * 1.0, -0.1 * -0.3];
    for (k, e) in expect.iter().enumerate() {
        assert!((f[k] - e).abs() < 1e-12, "{k}: {} vs {e}", f[k]);
    }
    // the integrated plant feels it: Δv over a short step against the drag-free plant's
    let mut free = Plant::new(Vehicle::default(), s);
    let dt = 1e-5;
    let w0 = v.hover_omega_rad_s();
    p.step_omega_command(&[w0; 4], dt);
    free.step_omega_command(&[w0; 4], dt);
    for (k, e) in expect.iter().enumerate() {
        let a = (p.state.vel_body[k] - free.state.vel_body[k]) / dt;
        assert!((a - e / m).abs() < 1e-4, "{k}: {a} vs {}", e / m);
    }
}

#[test]
fn without_drag_or_wind_the_plant_is_unchanged_bit_for_bit() {
    let v = Vehicle::default();
    let mut s = PlantState::hover(&v).at_height(1.0);
    s.vel_body = Vector3::new(0.3, -0.2, 0.1);
    let mut a = Plant::new(v.clone(), s);
    let mut b = Plant::new(v, s);
    b.wind_ned_m_s = Vector3::new(5.0, -3.0, 1.0); // no drag: the wind cannot act
    for _ in 0..100 {
        a.step(&[1300.0, 1250.0, 1270.0, 1320.0], 1e-3);
        b.step(&[1300.0, 1250.0, 1270.0, 1320.0], 1e-3);
    }
    assert_eq!(format!("{:?}", a.state), format!("{:?}", b.state));
}

#[test]
fn a_hover_without_position_control_drifts_with_a_steady_wind() {
    // dlqr8 on the true states holds height and attitude, not X and Y: with drag, the vehicle
    // is carried until its airspeed is zero, i.e. it moves with the wind (east, 2 m/s).
    let mut v = Vehicle::default();
    v.drag.linear_n_s_m = [0.4, 0.4, 0.1];
    let sc = common::noise_free_truth_hover("drift", 20.0, "[disturbance.wind]\nvelocity_ned_m_s = [0.0, 2.0, 0.0]");
    let d = Designed::paper(&v, sc.rates.control_hz).unwrap();
    let r = run(&sc, &v, &d, 0, RunOptions { record: true }).unwrap();
    assert!(r.outcome.is_ok(), "{}", r.outcome);
    let n = r.t.len();
    let dt = r.t[1] - r.t[0];
    let k = (1.0 / dt) as usize;
    let east_speed = (r.truth_pos[1][n - 1] - r.truth_pos[1][n - 1 - k]) / (k as f64 * dt);
    // time constant m / c = 2.5 s: after 20 s the airspeed is below 1 % of the wind's
    assert!((east_speed - 2.0).abs() < 0.1, "east speed {east_speed} m/s");
    let north = r.truth_pos[0][n - 1].abs();
    assert!(
        north < 0.05 * r.truth_pos[1][n - 1],
        "north {north} m, east {} m",
        r.truth_pos[1][n - 1]
    );
}

#[test]
fn wind_on_a_drag_free_vehicle_is_refused_with_the_fields_named() {
    let sc = Scenario::from_toml(
        "name = \"w\"\nduration_s = 1.0\n[controller]\nkind = \"lqr12\"\n[disturbance.wind]\nvelocity_ned_m_s = [1.0, 0.0, 0.0]\n",
    )
    .unwrap();
    let v = Vehicle::default();
    let d = Designed::paper(&v, sc.rates.control_hz).unwrap();
    let e = run(&sc, &v, &d, 0, RunOptions::default()).unwrap_err().to_string();
    assert!(e.contains("drag.linear_n_s_m") && e.contains("[disturbance]"), "{e}");
}

/// A gust reaches the vehicle at its start time, not before: with drag and no position
/// control, a 3 m/s step gust from the east at 3 s leaves the flight bit for bit the flight
/// without it until then, and carries the vehicle west after (`3 (1 − e^(−c t / m))` m/s:
/// over a metre more in the 2 s of the gust).
#[test]
fn a_gust_reaches_the_vehicle_at_its_start_time() {
    let mut v = Vehicle::default();
    v.drag.linear_n_s_m = [0.4, 0.4, 0.1];
    let fly = |disturbance: &str| {
        let sc = common::noise_free_truth_hover("gust-timing", 5.0, disturbance);
        let d = Designed::paper(&v, sc.rates.control_hz).unwrap();
        let r = run(&sc, &v, &d, 0, RunOptions { record: true }).unwrap();
        assert!(r.outcome.is_ok(), "{}", r.outcome);
        r
    };
    let calm = fly("");
    let gust = fly(
        "[[disturbance.gust]]\nstart_s = 3.0\nduration_s = 2.0\namplitude_ned_m_s = [0.0, -3.0, 0.0]\nshape = \"step\"",
    );
    let k_start = gust.t.iter().position(|t| *t >= 2.999).unwrap();
    let before = (0..k_start)
        .map(|k| (gust.truth_pos[1][k] - calm.truth_pos[1][k]).abs())
        .fold(0.0, f64::max);
    let n = gust.t.len();
    let carried = calm.truth_pos[1][n - 1] - gust.truth_pos[1][n - 1];
    println!("before the gust the flights differ by {before:e} m; the gust carried the vehicle {carried:.3} m west");
    assert_eq!(before, 0.0, "the gust acted before its start");
    assert!(carried > 1.0, "carried {carried} m by the gust");
}
