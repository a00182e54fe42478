//! Issue 13 item 4, anti-windup on the discretized model itself: the 8-state LQI
//! (`hoverlab_design::lqi`, eq. 24 model, eq. 25 weights) flown by the flight law
//! (`hoverlab_flight::integral`) on `x⁺ = Ad x + Bd (u − PWM₀ + d)`, with the
//! commands clamped to 1000–1400 µs. A thrust loss of 90 µs on average, without
//! torque, for 2 s (more than the headroom) holds a motor at the limit for the 2 s; when it ends, the height overshoots the set-point. Without anti-windup the
//! overshoot is more than twice that with conditional integration.
//!
//! Reference: the set-point and the limit, both fixed by the test.

use hoverlab_design::lqi::{LQI8_INTEGRATED, LQI8_Q_INT_DEFAULT, design_lqi};
use hoverlab_design::paper::{ControllerConfig, a8, b8};
use hoverlab_flight::control::PwmLimits;
use hoverlab_flight::integral::{AntiWindup, LqiLaw};
use hoverlab_flight::mixer::ThrustPriorityMixer;
use nalgebra::{DMatrix, SMatrix, SVector};

const PWM0: [f64; 4] = [1254.2, 1250.0, 1265.9, 1322.9];
const LIMITS: PwmLimits<f64> = PwmLimits {
    pwm_min_us: 1000.0,
    pwm_max_us: 1400.0,
};

/// (overshoot above the set-point after the thrust loss (m), ticks with every motor at the limit).
fn overshoot(aw: AntiWindup, mixer: bool) -> (f64, usize) {
    let w = ControllerConfig::default().dlqr8;
    let d = design_lqi(
        &a8(),
        &b8(),
        &LQI8_INTEGRATED,
        &w.weights.q,
        &LQI8_Q_INT_DEFAULT,
        &w.weights.r,
        w.ts_s,
    )
    .unwrap();
    let kx = SMatrix::<f64, 4, 8>::from_fn(|i, j| d.k_state()[(i, j)]);
    let ki = SMatrix::<f64, 4, 2>::from_fn(|i, j| d.k_integral()[(i, j)]);
    let mut law = LqiLaw::new(kx, ki, LQI8_INTEGRATED, w.ts_s, PWM0, LIMITS)
        .unwrap()
        .with_anti_windup(aw);
    if mixer {
        let m = SMatrix::<f64, 4, 4>::from_fn(|i, j| b8()[(i, j)]);
        law = law.with_mixer(ThrustPriorityMixer::new(m, LIMITS).unwrap());
    }
    let ad = d.ad.view((0, 0), (8, 8)).into_owned();
    let bd = d.bd.view((0, 0), (8, 4)).into_owned();
    // a pure thrust loss (no torque): M⁻¹ [1, 0, 0, 0], M the rows W', P', Q', R' of B,
    // scaled to −90 µs on average
    let m = SMatrix::<f64, 4, 4>::from_fn(|i, j| b8()[(i, j)]);
    let dir = m.try_inverse().unwrap().column(0).into_owned();
    let loss_us = dir * (-90.0 / dir.mean());
    let mut x = DMatrix::<f64>::zeros(8, 1);
    let (mut saturated, mut peak) = (0, 0.0f64);
    for k in 0..1000 {
        let t = k as f64 * w.ts_s;
        let cmd = law.command_from_error(&SVector::<f64, 8>::from_fn(|i, _| x[i]));
        let on = if (1.0..3.0).contains(&t) { 1.0 } else { 0.0 };
        if cmd.pwm_us.iter().any(|p| *p >= LIMITS.pwm_max_us) {
            saturated += 1;
        }
        let u = DMatrix::from_fn(4, 1, |i, _| cmd.pwm_us[i] - PWM0[i] + on * loss_us[i]);
        x = &ad * &x + &bd * u;
        if t > 3.0 {
            peak = peak.max(-x[4]); // above the set-point: Z < 0
        }
    }
    (peak, saturated)
}

#[test]
fn a_two_second_saturation_winds_up_the_integrator_without_anti_windup() {
    for mixer in [false, true] {
        let (with, n_with) = overshoot(AntiWindup::Conditional, mixer);
        let (without, n_without) = overshoot(AntiWindup::None, mixer);
        eprintln!(
            "mixer {mixer}: overshoot with anti-windup {:.1} mm ({n_with} ticks saturated), without {:.1} mm ({n_without})",
            with * 1e3,
            without * 1e3
        );
        // a motor at the limit for the whole 2 s (100 ticks at 50 Hz)
        assert!(n_with >= 100 && n_without >= 100);
        assert!(without > 2.0 * with && without > 0.05, "{without} against {with}");
    }
}
