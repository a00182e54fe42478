//! Soak test (issue 16): a long simulated hover, streamed (nothing stored), checking at every
//! sensor sample that every quaternion stays unit (|q| within 1e-9 of 1: the plant's and every
//! estimator's) and every covariance positive definite (Cholesky: the MEKF's full 6×6 P, the
//! attitude covariance of `ekf`, `ekf-bias`, `linear-kf`), and that memory stays flat (resident
//! set from `/proc/self/statm` each simulated hour).
//!
//! The loop is Table VII's (section IV-B, eq. 24–25): the 8-state DLQR at 50 Hz fed by the MEKF,
//! physics RK4 at 1 kHz, sensors at 100 Hz with the prototype's noise (eq. 7–11) in the paper's
//! reading and its quasi-static accelerometer (as `hoverlab paper` runs Table VII), hover at 1 m.
//!
//! ```sh
//! cargo run --release -p hoverlab-sim --example soak -- HOURS     # tools/soak; 24 for the full test
//! ```
//! Exit 1 (with the time and what failed) at the first violation.

use hoverlab_flight::ImuSample;
use hoverlab_flight::control::state12;
use hoverlab_flight::estimators::any::AnyEstimator;
use hoverlab_flight::estimators::mekf::Mekf;
use hoverlab_flight::estimators::{AttitudeEstimator, FilterKind};
use hoverlab_flight::filters::FirstOrderFilter;
use hoverlab_model::{Plant, PlantState, SensorConfig, SensorSuite, Vehicle};
use hoverlab_sim::Designed;
use hoverlab_sim::closed_loop::{calibrate, filter_params};
use hoverlab_sim::design::{ControllerState, state8_of};

/// Largest |‖q‖ − 1| allowed.
const NORM_TOL: f64 = 1e-9;

fn rss_mb() -> f64 {
    std::fs::read_to_string("/proc/self/statm")
        .ok()
        .and_then(|s| s.split_whitespace().nth(1).and_then(|p| p.parse::<f64>().ok()))
        .map_or(f64::NAN, |pages| pages * 4096.0 / 1e6)
}

fn positive_definite<const N: usize>(p: &nalgebra::SMatrix<f64, N, N>) -> bool {
    p.iter().all(|x| x.is_finite()) && nalgebra::Cholesky::new(p.symmetric_part()).is_some()
}

fn main() -> std::process::ExitCode {
    let hours: f64 = std::env::args().nth(1).and_then(|a| a.parse().ok()).unwrap_or(1.0);
    match soak(hours) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("soak: FAILED: {e}");
            std::process::ExitCode::FAILURE
        }
    }
}

fn soak(hours: f64) -> Result<(), String> {
    let started = std::time::Instant::now();
    let vehicle = Vehicle::default();
    let (physics_hz, sensor_hz, control_hz) = (1000.0, 100.0, 50.0);
    let designed = Designed::paper(&vehicle, control_hz).map_err(|e| e.to_string())?;
    let mut state = PlantState::hover(&vehicle);
    state.pos_ned.z = -1.0;
    let mut plant = Plant::new(vehicle.clone(), state);
    // Table VII's sensors: the paper's noise reading and accelerometer model (hoverlab_sim::paper).
    let mut sensors = SensorSuite::new(
        &vehicle,
        SensorConfig {
            noise: true,
            rate_hz: sensor_hz,
        },
        1,
        0,
    )
    .with_noise_bandwidth_hz(hoverlab_sim::experiments::PAPER_NOISE_BANDWIDTH_HZ)
    .with_accel_model(hoverlab_model::sensors::accelerometer::AccelModel::QuasiStatic);
    let dt_s = 1.0 / sensor_hz;
    let (q0, bias0) = calibrate(&mut sensors, &plant, 200, dt_s).map_err(|e| e.to_string())?;
    let mut mekf = Mekf::new(filter_params(true).mekf);
    mekf.initialize(q0, bias0);
    let mut alongside: Vec<AnyEstimator<f64>> = [FilterKind::Ekf, FilterKind::EkfBias, FilterKind::LinearKf]
        .into_iter()
        .map(|k| {
            let mut f = AnyEstimator::new(k, &filter_params(false)).expect("built in");
            f.initialize(q0, bias0);
            f
        })
        .collect();
    let mut x_ref = [0.0; 12];
    x_ref[state12::Z] = -1.0;
    let (n_sensor, n_control) = ((physics_hz / sensor_hz) as u64, (physics_hz / control_hz) as u64);
    let steps = (hours * 3600.0 * physics_hz).round() as u64;
    let dt = 1.0 / physics_hz;
    let mut mem = ControllerState::default();
    let mut pwm = designed.pwm0_us;
    let mut vz = FirstOrderFilter::<f64>::vertical_speed();
    let (mut height, mut w, mut gyr) = (1.0, 0.0, nalgebra::Vector3::zeros());
    let (mut worst_norm, mut checked) = (0.0f64, 0u64);
    let rss_start = rss_mb();
    let mut rss_max = rss_start;
    for i in 0..steps {
        let t = (i + 1) as f64 * dt;
        if i % n_control == 0 {
            let e = mekf.estimate();
            let rates = gyr - e.gyro_bias.unwrap_or(bias0);
            let eu = e.euler();
            let x8 = state8_of(w, [rates.x, rates.y, rates.z], -height, [eu.roll, eu.pitch, eu.yaw]);
            pwm = designed.dlqr8_command(&x8, &x_ref, &mut mem);
        }
        plant.step(&pwm, dt);
        if (i + 1) % n_sensor != 0 {
            continue;
        }
        let s = sensors.sample(&plant);
        if s.range.height_m.is_finite() {
            height = s.range.height_m;
        }
        w = -vz.update(height, dt_s);
        gyr = s.gyr_body;
        let sample = ImuSample::new(dt_s, s.gyr_body, s.acc_body)
            .with_mag(s.mag)
            .with_pwm_us(pwm);
        let mut norms = vec![("plant", plant.state.q_body_to_world.quaternion().norm())];
        norms.push(("mekf", mekf.update(&sample).q_body_to_world.quaternion().norm()));
        if !positive_definite(mekf.covariance()) {
            return Err(format!(
                "t = {t:.2} s: the MEKF's 6×6 covariance is not positive definite"
            ));
        }
        for f in &mut alongside {
            let e = f.update(&sample);
            norms.push((f.kind().name(), e.q_body_to_world.quaternion().norm()));
            if let Some(c) = f.attitude_covariance()
                && !positive_definite(c.matrix())
            {
                return Err(format!(
                    "t = {t:.2} s: {}'s covariance is not positive definite",
                    f.kind().name()
                ));
            }
        }
        for (name, n) in norms {
            let d = (n - 1.0).abs();
            if d.is_nan() || d > NORM_TOL {
                return Err(format!("t = {t:.2} s: |q| of {name} is {n} (tolerance {NORM_TOL})"));
            }
            worst_norm = worst_norm.max(d);
        }
        let tilt = plant.state.euler();
        let held = [tilt.roll.abs(), tilt.pitch.abs(), (plant.state.pos_ned.z + 1.0).abs()];
        if held.iter().any(|x| x.is_nan() || *x >= 0.5) {
            return Err(format!(
                "t = {t:.2} s: the hover was lost (roll {:.3}, pitch {:.3} rad, z {:.3} m)",
                tilt.roll, tilt.pitch, plant.state.pos_ned.z
            ));
        }
        checked += 1;
        if (i + 1) % (3_600_000) == 0 {
            let rss = rss_mb();
            rss_max = rss_max.max(rss);
            println!(
                "soak: {:.0} h simulated, {checked} samples checked, worst ||q|-1| {worst_norm:.2e}, RSS {rss:.1} MB",
                t / 3600.0
            );
        }
    }
    let rss_end = rss_mb();
    rss_max = rss_max.max(rss_end);
    println!(
        "soak: OK, {hours} h simulated in {:.1} s wall: {checked} samples, worst ||q|-1| {worst_norm:.2e} (tolerance {NORM_TOL}), every covariance positive definite, RSS {rss_start:.1} MB at the start, {rss_max:.1} MB at most",
        started.elapsed().as_secs_f64()
    );
    if rss_max > rss_start + 10.0 {
        return Err(format!("memory grew from {rss_start:.1} to {rss_max:.1} MB"));
    }
    Ok(())
}
