//! The designed gains through the flight crate's control law (quantized to
//! integer µs, clamped to 1000–2000 µs), on the discrete 8-state model and the
//! 12-state continuous model: the paper's initial conditions settle.

use hoverlab_design::paper;
use hoverlab_flight::control::{LqrLaw, PwmLimits, error8, error12, state8, state12};
use nalgebra::{SMatrix, SVector};

const PWM0: [f64; 4] = [1254.2, 1250.0, 1265.9, 1322.9];

#[test]
fn dlqr8_with_the_quantized_law_settles_from_the_fig15_start() {
    // Paper Fig. 15: angles 0.2 rad, height 2 m, reference hover at 1 m (Z_ref = −1).
    let d = paper::dlqr8_default().unwrap();
    let k: SMatrix<f64, 4, 8> = d.lqr.k_fixed().unwrap();
    let ad: SMatrix<f64, 8, 8> = hoverlab_design::fixed::to_fixed("Ad", &d.ad).unwrap();
    let bd: SMatrix<f64, 8, 4> = hoverlab_design::fixed::to_fixed("Bd", &d.bd).unwrap();
    let law = LqrLaw::new(k, PWM0, PwmLimits::paper()).unwrap();
    let mut x_ref = SVector::<f64, 8>::zeros();
    x_ref[state8::Z] = -1.0;
    let mut x = SVector::<f64, 8>::zeros();
    x[state8::Z] = -2.0;
    for i in [state8::PHI, state8::THETA, state8::PSI] {
        x[i] = 0.2;
    }
    let pwm0 = SVector::from(PWM0);
    let steps = (30.0 / d.ts_s) as usize;
    for _ in 0..steps {
        let cmd = law.command_from_error(&error8(&x, &x_ref));
        assert!(!cmd.invalid);
        let u = SVector::from(cmd.pwm_us) - pwm0;
        x = ad * x + bd * u;
    }
    let e = error8(&x, &x_ref);
    // The quantizer has a ±0.5 µs dead band per motor (and PWM0 is not an integer),
    // so the state settles where K e is within about a microsecond of the rounding,
    // not at zero: with K_θ ≈ 13 µs/rad that is up to ~2° of pitch.
    let ke = k * e;
    assert!(ke.amax() <= 1.0, "|K e| = {} µs after 30 s (e = {e})", ke.amax());
    assert!(e[state8::Z].abs() < 0.02, "Z error {} m after 30 s", e[state8::Z]);
    assert!(e[state8::W].abs() < 1e-3 && e[state8::P].abs() < 1e-2 && e[state8::Q].abs() < 1e-2);
}

#[test]
fn dlqr8_without_the_quantizer_converges_to_the_reference() {
    let d = paper::dlqr8_default().unwrap();
    let k: SMatrix<f64, 4, 8> = d.lqr.k_fixed().unwrap();
    let ad: SMatrix<f64, 8, 8> = hoverlab_design::fixed::to_fixed("Ad", &d.ad).unwrap();
    let bd: SMatrix<f64, 8, 4> = hoverlab_design::fixed::to_fixed("Bd", &d.bd).unwrap();
    let law = LqrLaw::new(k, PWM0, PwmLimits::paper()).unwrap();
    let mut x = SVector::<f64, 8>::from_fn(|i, _| if i >= 4 { 0.2 } else { 0.0 });
    let pwm0 = SVector::from(PWM0);
    for _ in 0..(60.0 / d.ts_s) as usize {
        x = ad * x + bd * (law.continuous_command(&x) - pwm0);
    }
    // Slowest closed-loop eigenvalue 0.9748 per step: 0.9748^3000 ≈ 1e-33.
    assert!(x.amax() < 1e-9, "state after 60 s: {x}");
}

#[test]
fn lqr12_with_the_quantized_law_flies_a_rotated_translation() {
    // Integrate the 12-state linear model (eq. 13) at 1 kHz with the command held
    // over each 10 ms frame (100 Hz: at 50 Hz this continuous design is unstable,
    // see the next test); go 1 m north while yawed 45° (error in the yaw-aligned frame).
    let s = paper::lqr12_default().unwrap();
    let k: SMatrix<f64, 4, 12> = s.k_fixed().unwrap();
    let a: SMatrix<f64, 12, 12> = hoverlab_design::fixed::to_fixed("A", &paper::a12(paper::G0)).unwrap();
    let b: SMatrix<f64, 12, 4> = hoverlab_design::fixed::to_fixed("B", &paper::b12()).unwrap();
    let law = LqrLaw::new(k, PWM0, PwmLimits::paper()).unwrap();
    let mut x = SVector::<f64, 12>::zeros();
    let mut x_ref = SVector::<f64, 12>::zeros();
    x_ref[state12::X] = 1.0;
    x_ref[state12::PSI] = 45f64.to_radians();
    let pwm0 = SVector::from(PWM0);
    let dt = 0.001;
    for frame in 0..(20.0 / 0.01) as usize {
        let cmd = law.command_from_error(&error12(&x, &x_ref));
        let u = SVector::from(cmd.pwm_us) - pwm0;
        for _ in 0..10 {
            // The linear model is about ψ = 0; rotate the body velocity into NED for X, Y
            // so the yaw-aligned error is exercised (x' = A x + B u otherwise).
            let mut dx = a * x + b * u;
            let (sn, cs) = x[state12::PSI].sin_cos();
            dx[state12::X] = cs * x[state12::U] - sn * x[state12::V];
            dx[state12::Y] = sn * x[state12::U] + cs * x[state12::V];
            x += dx * dt;
        }
        assert!(x.iter().all(|v| v.is_finite()), "diverged at frame {frame}");
    }
    let e = error12(&x, &x_ref);
    assert!(
        e[state12::X].abs() < 0.02 && e[state12::Y].abs() < 0.02,
        "position error {} {}",
        e[state12::X],
        e[state12::Y]
    );
    assert!(
        e[state12::PSI].abs() < 0.5f64.to_radians(),
        "yaw error {}",
        e[state12::PSI]
    );
}

#[test]
fn lqr12_sampled_at_50_hz_is_unstable_and_at_100_hz_stable() {
    let s = paper::lqr12_default().unwrap();
    let (a, b) = (paper::a12(paper::G0), paper::b12());
    let rho = |ts| {
        hoverlab_design::spectral_radius(&hoverlab_design::sampled_closed_loop_eigenvalues(&a, &b, &s.k, ts).unwrap())
    };
    let (r100, r50) = (rho(0.01), rho(0.02));
    assert!(r100 < 1.0, "spectral radius at 100 Hz: {r100}");
    assert!(r50 > 1.0, "spectral radius at 50 Hz: {r50}");
}
