//! The paper's experiments as named built-in scenarios, and the numbers of its
//! tables computed from their runs.
//!
//! | experiment | paper | what runs |
//! | --- | --- | --- |
//! | `fig7` | Fig. 7, 8, 9, 12, Table III | 12-state LQR (eq. 14) on ideal states following X, Y, Z and ψ references (ψ to 120°, translations while rotated); every estimator alongside on the flight's noisy sensor data |
//! | `table4`–`table6` | Tables IV–VI | the vehicle held still with motors on (sensor noise of section II-C) level, at φ = 10°, θ = 10°, and at headings 0, 10, 90, 180°; the EKF's mean estimate and error std |
//! | `table7-ekf`, `table7-mekf` | Fig. 14, Table VII | 8-state DLQR (eq. 25) with EKF (eq. 26 tuning) or MEKF feedback, hover at 1 m |
//! | `fig15-real`, `fig15-ideal` | Fig. 15 | the same, from 0.2 rad on every angle and 2 m height, with the real range finder (it saturates above ≈1.5 m) and with the paper's idealized one |

use crate::closed_loop::{RunError, RunOptions, RunOutput, build_filter, calibrate, filter_params, run, sample_held};
use crate::design::Designed;
use crate::metrics::{ErrorStats, settling_time, wrap_pi};
use crate::scenario::{
    AccelerometerModel, ActuatorConfig, ControllerConfig, ControllerKind, Estimators, Initial, LimitsConfig, Noise,
    RangeFinderChoice, Rates, Scenario, Setpoint,
};
use hoverlab_flight::ImuSample;
use hoverlab_flight::estimators::{AttitudeEstimator, FilterKind};
use hoverlab_model::{Plant, PlantState, SensorConfig, SensorSuite, Vehicle};

/// The paper's noise reading: per-sample variance = the PSD number (module docs of
/// `hoverlab_model::sensors`, `SensorSuite::with_noise_bandwidth_hz`).
pub const PAPER_NOISE_BANDWIDTH_HZ: f64 = 1.0;

/// Set-point helper: only the named fields.
fn sp(t_s: f64, f: impl FnOnce(&mut Setpoint)) -> Setpoint {
    let mut s = Setpoint {
        t_s,
        ..Default::default()
    };
    f(&mut s);
    s
}

/// Fig. 7: the 12-state LQR on ideal states; references excite X, Y, Z and ψ,
/// with translations while rotated; every estimator runs alongside on the noisy sensors.
pub fn fig7() -> Scenario {
    Scenario {
        name: "fig7".into(),
        duration_s: 45.0,
        seed: 1,
        calibration_s: 2.0,
        vehicle: None,
        // The 12-state LQR is a continuous design (its fastest closed-loop poles
        // are at −182 rad/s): it runs at the physics rate, as in the paper's
        // continuous Simulink loop. At 50 Hz the zero-order hold destabilizes it.
        rates: Rates {
            control_hz: 1000.0,
            ..Rates::default()
        },
        noise: Noise {
            enabled: true,
            bandwidth_hz: Some(PAPER_NOISE_BANDWIDTH_HZ),
        },
        accelerometer: AccelerometerModel::QuasiStatic,
        controller: ControllerConfig {
            kind: ControllerKind::Lqr12,
            feedback: "ekf".into(),
            range_finder: RangeFinderChoice::Vehicle,
            file: None,
        },
        estimators: Estimators {
            alongside: vec!["all".into()],
            ..Estimators::default()
        },
        initial: Initial::default(),
        actuators: ActuatorConfig::default(),
        limits: LimitsConfig::default(),
        disturbance: Default::default(),
        uncertainty: Default::default(),
        reference: vec![
            sp(0.0, |s| s.z_m = Some(-1.0)),
            sp(3.0, |s| s.x_m = Some(2.0)),
            sp(8.0, |s| s.y_m = Some(2.0)),
            sp(13.0, |s| s.z_m = Some(-2.0)),
            sp(16.0, |s| s.yaw_deg = Some(90.0)),
            sp(21.0, |s| s.x_m = Some(0.0)),
            sp(26.0, |s| s.y_m = Some(0.0)),
            sp(31.0, |s| s.yaw_deg = Some(120.0)),
            sp(36.0, |s| s.z_m = Some(-1.0)),
            sp(40.0, |s| s.yaw_deg = Some(0.0)),
        ],
        integral: None,
        barometer: None,
        position: None,
    }
}

/// Fig. 14 / Table VII: the 8-state DLQR with `feedback` in the loop, hover at 1 m
/// (X_ref of section IV-B with Z = −1, as docs/paper-gaps.md reads it).
pub fn table7(feedback: FilterKind) -> Scenario {
    Scenario {
        name: format!("table7-{}", feedback.name()),
        duration_s: 30.0,
        seed: 1,
        calibration_s: 2.0,
        vehicle: None,
        rates: Rates::default(),
        noise: Noise {
            enabled: true,
            bandwidth_hz: Some(PAPER_NOISE_BANDWIDTH_HZ),
        },
        accelerometer: AccelerometerModel::QuasiStatic,
        controller: ControllerConfig {
            kind: ControllerKind::Dlqr8,
            feedback: feedback.name().into(),
            range_finder: RangeFinderChoice::Vehicle,
            file: None,
        },
        estimators: Estimators::default(),
        initial: Initial::default(),
        actuators: ActuatorConfig::default(),
        limits: LimitsConfig::default(),
        disturbance: Default::default(),
        uncertainty: Default::default(),
        reference: vec![sp(0.0, |s| s.z_m = Some(-1.0))],
        integral: None,
        barometer: None,
        position: None,
    }
}

/// Fig. 15: Table VII's loop with EKF feedback, from 0.2 rad on every angle and 2 m
/// height, the same reference; with the real range finder or the idealized one.
pub fn fig15(ideal_range_finder: bool) -> Scenario {
    let a = 0.2f64.to_degrees();
    let mut sc = table7(FilterKind::Ekf);
    sc.name = if ideal_range_finder {
        "fig15-ideal"
    } else {
        "fig15-real"
    }
    .into();
    sc.controller.range_finder = if ideal_range_finder {
        RangeFinderChoice::Ideal
    } else {
        RangeFinderChoice::Real
    };
    sc.initial = Initial {
        pos_ned_m: [0.0, 0.0, -2.0],
        euler_deg: [a, a, a],
        ..Initial::default()
    };
    sc
}

/// The same scenario with DESIGN's noise reading instead of the paper's: each
/// white-noise sample has variance `PSD · fs` at the 100 Hz sensor rate (10× the
/// paper's noise std), the physically sampled reading of the identified PSDs.
pub fn with_design_noise(mut sc: Scenario) -> Scenario {
    sc.noise.bandwidth_hz = None;
    sc.name.push_str("-design-noise");
    sc
}

/// Error statistics (deg) of one estimator for roll, pitch, yaw; `None` ("no data") when the
/// estimator did not run or an axis has no finite error sample (a run that ended at once: a
/// statistic over zero samples is never reported as 0).
pub fn euler_error_stats_deg(run: &RunOutput, kind: FilterKind) -> Option<[ErrorStats; 3]> {
    let f = run.filter(kind)?;
    let s = [0, 1, 2].map(|k| ErrorStats::of(f.error[k].iter().copied()).scaled(1f64.to_degrees()));
    s.iter().all(|a| a.n > 0).then_some(s)
}

/// Height band of the Fig. 15 settling time (m): ±10 % of the 1 m height step.
pub const FIG15_HEIGHT_BAND_M: f64 = 0.1;
/// Attitude band of the Fig. 15 settling time (deg): the loop with EKF feedback
/// keeps a noise floor of about ±1.5° (Table VII's std), so a tighter band measures
/// the noise, not the settling.
pub const FIG15_ANGLE_BAND_DEG: f64 = 2.0;

/// Settling time of Fig. 15 (s): from then to the end of the run the true height
/// stays within [`FIG15_HEIGHT_BAND_M`] of 1 m and every angle within
/// [`FIG15_ANGLE_BAND_DEG`] of 0.
pub fn fig15_settling_time_s(run: &RunOutput) -> Option<f64> {
    let n = run.t.len();
    let ok: Vec<f64> = (0..n)
        .map(|i| {
            let h_ok = (run.truth_pos[2][i] + 1.0).abs() <= FIG15_HEIGHT_BAND_M;
            let a_ok = (0..3).all(|k| wrap_pi(run.truth_euler[k][i]).abs() <= FIG15_ANGLE_BAND_DEG.to_radians());
            if h_ok && a_ok { 0.0 } else { 1.0 }
        })
        .collect();
    settling_time(&run.t, &ok, 0.0, 0.5)
}

/// One held-still test of Tables IV–VI: the vehicle at a fixed attitude with
/// motors on, `seconds` of sensor data, the EKF (eq. 23 tuning) after the
/// start-up calibration. Returns the mean estimate and the error std (deg) for roll, pitch, yaw.
pub fn held_still(
    vehicle: &Vehicle,
    euler_deg: [f64; 3],
    seconds: f64,
    kind: FilterKind,
    seed: u64,
    trial: u64,
) -> Result<HeldResult, RunError> {
    let rates = Rates::default();
    let dt = 1.0 / rates.sensor_hz;
    let mut state = PlantState::hover(vehicle);
    state.q_body_to_world = hoverlab_flight::attitude::quaternion_from_euler(&hoverlab_flight::Euler {
        roll: euler_deg[0].to_radians(),
        pitch: euler_deg[1].to_radians(),
        yaw: euler_deg[2].to_radians(),
    });
    let plant = Plant::new(vehicle.clone(), state);
    let mut sensors = SensorSuite::new(
        vehicle,
        SensorConfig {
            noise: true,
            rate_hz: rates.sensor_hz,
        },
        seed,
        trial,
    )
    .with_noise_bandwidth_hz(PAPER_NOISE_BANDWIDTH_HZ);
    let (q0, bias0) = calibrate(&mut sensors, &plant, (2.0 * rates.sensor_hz) as usize, dt)?;
    let mut f = build_filter(kind, &filter_params(false));
    f.initialize(q0, bias0);
    let truth = [
        euler_deg[0].to_radians(),
        euler_deg[1].to_radians(),
        euler_deg[2].to_radians(),
    ];
    let mut err: [Vec<f64>; 3] = Default::default();
    let n = (seconds * rates.sensor_hz) as usize;
    for _ in 0..n {
        let s = sample_held(&mut sensors, &plant);
        let e = f.update(&ImuSample::new(dt, s.gyr_body, s.acc_body).with_mag(s.mag));
        let eu = e.euler();
        let est = [eu.roll, eu.pitch, eu.yaw];
        for k in 0..3 {
            err[k].push(wrap_pi(est[k] - truth[k]));
        }
    }
    let stats = [0, 1, 2].map(|k| ErrorStats::of(err[k].iter().copied()).scaled(1f64.to_degrees()));
    Ok(HeldResult {
        true_deg: euler_deg,
        mean_estimate_deg: [0, 1, 2].map(|k| euler_deg[k] + stats[k].mean),
        error: stats,
    })
}

/// Result of one held-still test.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct HeldResult {
    /// the attitude it was held at (deg)
    pub true_deg: [f64; 3],
    /// mean estimate (deg), the paper's φ̂, θ̂, ψ̂
    pub mean_estimate_deg: [f64; 3],
    /// error statistics (deg)
    pub error: [ErrorStats; 3],
}

/// Most trials [`run_trials`] or [`for_each_trial`] runs at once (`simulate --seeds`). Memory
/// does not grow with it ([`for_each_trial`] keeps one run per thread and a chunk of
/// [`TRIAL_CHUNK`] reduced results), so the limit bounds the time only: about 3 ms of CPU per
/// trial of a 0.1 s scenario (its 2 s start-up calibration included), 1 000 000 trials ≈ 25 min
/// on two cores.
pub const MAX_TRIALS: u64 = 1_000_000;

/// Trials run in parallel before their reduced results are handed on in trial order.
pub const TRIAL_CHUNK: u64 = 256;

fn check_trial_limit(trials: u64) -> Result<(), RunError> {
    if trials > MAX_TRIALS {
        return Err(RunError::Limit(format!(
            "{trials} trials asked; the limit is {MAX_TRIALS} (seeds) per run"
        )));
    }
    Ok(())
}

/// Run a scenario over `trials` (0..n) in parallel; results in trial order, so
/// they do not depend on the thread count. More than [`MAX_TRIALS`] is an error, and a failing
/// trial's error names it ([`RunError::Trial`]). Every run is held: for many trials use
/// [`for_each_trial`], which reduces each run as it ends.
pub fn run_trials(
    sc: &Scenario,
    vehicle: &Vehicle,
    designed: &Designed,
    trials: u64,
    opts: RunOptions,
    progress: &(dyn Fn() + Sync),
) -> Result<Vec<RunOutput>, RunError> {
    crate::monte_carlo::map_trials(sc, vehicle, designed, trials, opts, progress, &|r| r)
}

/// Run a scenario over `trials` (0..n), streamed: each run is reduced by `reduce` on the
/// thread that made it (so at most one [`RunOutput`] per thread is alive), and the reduced
/// results reach `sink` in trial order, [`TRIAL_CHUNK`] trials at a time, whatever the thread
/// count. A trial that fails reaches `sink` as its [`RunError::Trial`] (naming it) and the
/// others go on. More than [`MAX_TRIALS`] is refused before any run.
#[allow(clippy::too_many_arguments)]
pub fn for_each_trial<T: Send>(
    sc: &Scenario,
    vehicle: &Vehicle,
    designed: &Designed,
    trials: u64,
    opts: RunOptions,
    progress: &(dyn Fn() + Sync),
    reduce: &(dyn Fn(RunOutput) -> T + Sync),
    sink: &mut dyn FnMut(Result<T, RunError>),
) -> Result<(), RunError> {
    use rayon::prelude::*;
    check_trial_limit(trials)?;
    let mut start = 0;
    while start < trials {
        let end = trials.min(start + TRIAL_CHUNK);
        let chunk: Vec<Result<T, RunError>> = (start..end)
            .into_par_iter()
            .map(|t| {
                let r = run(sc, vehicle, designed, t, opts)
                    .map(reduce)
                    .map_err(|e| RunError::Trial {
                        trial: t,
                        source: Box::new(e),
                    });
                progress();
                r
            })
            .collect();
        chunk.into_iter().for_each(&mut *sink);
        start = end;
    }
    Ok(())
}
