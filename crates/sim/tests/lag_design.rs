//! The lag-aware design (controller file `plant = "lag"`): the 12-state LQR and
//! 8-state DLQR designed on the plant with the motor lag of eq. (12), the rotor
//! speeds estimated from the commands sent. On the plant as flown its oscillatory
//! poles are damped (ζ ≥ 0.3, the paper's design has 0.045 at 5.35 Hz), the 5 Hz
//! ringing of Fig. 7 is gone from the simulated pitch rate after an X step, and the
//! 12-state loop flies at 100 Hz where the paper's does not.

use hoverlab_design::paper::{ControllerConfig, DesignPlant};
use hoverlab_model::Vehicle;
use hoverlab_sim::RunOutput;
use hoverlab_sim::analysis::analyze;

mod common;
use common::x_step;

fn lag_config() -> ControllerConfig {
    ControllerConfig::from_toml("plant = \"lag\"\n").unwrap()
}

/// |DFT| of the pitch rate q (deg/s, mean removed) from 1 s to 7 s after the step, at `f_hz`.
fn q_amplitude(r: &RunOutput, f_hz: f64) -> f64 {
    let rows: Vec<_> = r.series.rows.iter().filter(|x| x.t_s > 1.0 && x.t_s <= 7.0).collect();
    let n = rows.len() as f64;
    let mean = rows.iter().map(|x| x.omega_body_deg_s[1]).sum::<f64>() / n;
    let (mut re, mut im) = (0.0, 0.0);
    for x in &rows {
        let ph = 2.0 * std::f64::consts::PI * f_hz * x.t_s;
        re += (x.omega_body_deg_s[1] - mean) * ph.cos();
        im -= (x.omega_body_deg_s[1] - mean) * ph.sin();
    }
    2.0 * re.hypot(im) / n
}

/// The largest amplitude of q in 4–6 Hz over its amplitude at 3 Hz: above 1 the
/// spectrum rises again towards 5 Hz (a resonant peak); below 1 it falls off from
/// the step's own band (0.2–2 Hz), as a well-damped loop's does.
fn peak_ratio(r: &RunOutput) -> f64 {
    let band = (0..=40)
        .map(|i| 4.0 + 2.0 * i as f64 / 40.0)
        .map(|f| q_amplitude(r, f))
        .fold(0.0, f64::max);
    band / q_amplitude(r, 3.0)
}

#[test]
fn the_lag_aware_12_state_lqr_damps_every_oscillatory_pole_to_0_3() {
    let a = analyze(&Vehicle::default(), &lag_config(), 0.0, 100.0).unwrap();
    assert_eq!(a.lqr12.design_plant, DesignPlant::Lag);
    let cl = a.lqr12.continuous.as_ref().unwrap();
    assert!(
        cl.min_damping >= 0.3,
        "least damping {} at {} Hz",
        cl.min_damping,
        cl.min_damping_frequency_hz
    );
    for s in &a.lqr12.sampled {
        assert!(
            s.closed_loop.stable,
            "{} Hz: spectral radius {}",
            s.rate_hz, s.closed_loop.stability_measure
        );
    }
    // the paper's design on the same plant: the 5 Hz pair at ζ ≈ 0.05
    let p = analyze(&Vehicle::default(), &ControllerConfig::default(), 0.0, 100.0).unwrap();
    let pc = p.lqr12.continuous.as_ref().unwrap();
    assert!(pc.min_damping < 0.1 && (pc.min_damping_frequency_hz - 5.0).abs() < 0.6);
}

#[test]
fn fig7_ringing_is_gone_with_the_lag_aware_design_and_it_flies_at_100_hz() {
    let rigid = x_step(&ControllerConfig::default(), 1000.0, 15.0);
    let lag = x_step(&lag_config(), 1000.0, 15.0);
    let (r_rigid, r_lag) = (peak_ratio(&rigid), peak_ratio(&lag));
    println!("q amplitude, max over 4–6 Hz / at 3 Hz: paper design {r_rigid:.3}, lag-aware {r_lag:.3}");
    // the paper's design rings at 5 Hz (so the check can fail: 5.0 today) ...
    assert!(r_rigid > 2.0, "the paper design's 5 Hz peak ratio {r_rigid}");
    // ... the lag-aware one has no 5 Hz peak: its spectrum falls from 3 Hz on (0.69 today)
    assert!(r_lag < 1.0, "lag-aware 5 Hz peak ratio {r_lag}");
    // and at 100 Hz it settles (the paper's design limit-cycles there)
    let r100 = x_step(&lag_config(), 100.0, 15.0);
    assert!(r100.outcome.is_ok(), "{}", r100.outcome);
    let tail = &r100.series.rows[r100.series.rows.len() - 500..];
    let q_max = tail.iter().map(|x| x.omega_body_deg_s[1].abs()).fold(0.0, f64::max);
    let x_err = (tail.last().unwrap().pos_ned_m[0] - 1.0).abs();
    assert!(
        q_max < 1.0 && x_err < 0.05,
        "100 Hz tail: |q| {q_max} °/s, X error {x_err} m"
    );
}
