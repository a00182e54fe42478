//! The multi-rate closed loop: physics (RK4) at `physics_hz`, sensors and
//! estimators at `sensor_hz`, controller and PWM frame at `control_hz`, the
//! commands held between controller ticks (zero-order hold, as the 50 Hz PWM
//! frame of section II-D does).
//!
//! Controllers:
//! - `lqr12` (section III-A, eq. 14) on the true 12 states. The gain is designed
//!   at ψ = 0, so the position error is applied in the yaw-aligned frame (world
//!   error rotated by −ψ; U, V, W are already body-frame), as DESIGN.md decides;
//!   without it the position loop loses stability as ψ grows.
//! - `dlqr8` (section IV-B, eq. 24–25) on estimates: the feedback estimator's
//!   attitude, the gyro rates minus its bias estimate (or the start-up
//!   calibration's bias when it has none), the height from the range finder and
//!   the vertical speed from the high-pass filter of section IV-B (τ = 0.005 s).

use crate::design::Designed;
use crate::scenario::{AccelerometerModel, ControllerKind, RangeFinderChoice, Scenario};
use crate::series::Series;
use hoverlab_flight::attitude::{euler_from_quaternion, quaternion_from_euler, wrap_pi};
use hoverlab_flight::calibration::StartupCalibration;
use hoverlab_flight::estimators::any::{AnyEstimator, FilterParams};
use hoverlab_flight::estimators::{AttitudeEstimator, FilterKind};
use hoverlab_flight::filters::FirstOrderFilter;
use hoverlab_flight::{Euler, ImuSample};
use hoverlab_model::params::RangeFinderMode;
use hoverlab_model::sensors::accelerometer::AccelModel;
use hoverlab_model::{Kinematics, Plant, PlantState, SensorConfig, SensorReadings, SensorSuite, Vehicle};
use nalgebra::{UnitQuaternion, Vector3};

/// What to keep from a run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RunOptions {
    /// record the time series (off for benchmarks)
    pub record: bool,
}

impl Default for RunOptions {
    fn default() -> Self {
        RunOptions { record: true }
    }
}

/// One estimator's errors over a run (estimate − truth, rad, wrapped).
#[derive(Clone, Debug, PartialEq)]
pub struct FilterTrace {
    /// the estimator
    pub kind: FilterKind,
    /// true when it fed the controller
    pub in_loop: bool,
    /// roll, pitch, yaw errors per sensor sample (rad)
    pub error: [Vec<f64>; 3],
    /// estimated Euler angles per sensor sample (rad)
    pub estimate: [Vec<f64>; 3],
    /// samples whose readings it had to skip
    pub skipped: u32,
}

/// Everything a run produces.
#[derive(Clone, Debug)]
pub struct RunOutput {
    /// scenario name
    pub name: String,
    /// trial number (selects the random streams)
    pub trial: u64,
    /// sensor-rate time (s) from the end of calibration
    pub t: Vec<f64>,
    /// true Euler angles per sensor sample (rad)
    pub truth_euler: [Vec<f64>; 3],
    /// true NED position per sensor sample (m)
    pub truth_pos: [Vec<f64>; 3],
    /// every estimator run (in-loop first)
    pub filters: Vec<FilterTrace>,
    /// range-finder samples flagged saturated
    pub range_saturated_samples: usize,
    /// the run ended early because the state left any sensible bound
    pub diverged: bool,
    /// all recorded columns (empty unless `RunOptions::record`)
    pub series: Series,
}

impl RunOutput {
    /// The trace of one estimator.
    pub fn filter(&self, kind: FilterKind) -> Option<&FilterTrace> {
        self.filters.iter().find(|f| f.kind == kind)
    }
}

/// Why a run could not be made.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// the start-up calibration did not succeed
    #[error("start-up calibration failed: {0}")]
    Calibration(String),
}

/// The sensors of a vehicle held still by hand or on the bench (the start-up
/// calibration, Tables IV–VI): no rotation, and the accelerometer sees the support
/// force, specific force `−S g^I` (level: `(0, 0, −g)`), whatever the motors do.
pub fn sample_held(sensors: &mut SensorSuite, plant: &Plant) -> SensorReadings {
    let s = &plant.state;
    let g0 = plant.vehicle.rigid_body.g0_m_s2;
    let kin = Kinematics {
        specific_force_body: -s.q_body_to_world.inverse_transform_vector(&Vector3::new(0.0, 0.0, g0)),
        omega_dot_body: Vector3::zeros(),
        accel_ned: Vector3::zeros(),
        g0_m_s2: g0,
    };
    let still = Vector3::zeros();
    let (gyr_body, gyro_bias_true) = sensors.gyro.measure(&still);
    SensorReadings {
        gyr_body,
        acc_body: sensors.accelerometer.measure(&kin, &still, &s.q_body_to_world),
        mag: sensors.compass.measure(&s.q_body_to_world),
        range: sensors.range_finder.measure(s.height_m()),
        gyro_bias_true,
    }
}

/// The estimator parameters of a run: the paper's tuning, and for the EKF that
/// feeds the DLQR its re-tuning of eq. (26).
pub fn filter_params(in_loop: bool) -> FilterParams<f64> {
    let mut p = FilterParams::default();
    if in_loop {
        p.ekf = hoverlab_flight::estimators::ekf::Params::paper_feedback();
        p.ekf_bias = hoverlab_flight::estimators::ekf::Params::paper_feedback();
    }
    p
}

/// Build an estimator by kind (every kind is built in).
pub fn build_filter(kind: FilterKind, params: &FilterParams<f64>) -> AnyEstimator<f64> {
    AnyEstimator::new(kind, params).unwrap_or_else(|| panic!("estimator {} is not built in", kind.name()))
}

/// The paper's initialization routine over `n` held samples: gyro bias and attitude.
pub fn calibrate(
    sensors: &mut SensorSuite,
    plant: &Plant,
    n: usize,
    dt: f64,
) -> Result<(UnitQuaternion<f64>, Vector3<f64>), RunError> {
    let mut cal = StartupCalibration::<f64>::new(Default::default());
    for _ in 0..n {
        let s = sample_held(sensors, plant);
        cal.push(&ImuSample::new(dt, s.gyr_body, s.acc_body).with_mag(s.mag));
    }
    let c = cal.finish().map_err(|e| RunError::Calibration(format!("{e}")))?;
    Ok((c.q_body_to_world, c.gyro_bias))
}

/// Run one trial of a scenario.
pub fn run(
    sc: &Scenario,
    vehicle: &Vehicle,
    designed: &Designed,
    trial: u64,
    opts: RunOptions,
) -> Result<RunOutput, RunError> {
    let mut vehicle = vehicle.clone();
    match sc.controller.range_finder {
        RangeFinderChoice::Vehicle => {}
        RangeFinderChoice::Real => vehicle.range_finder.mode = RangeFinderMode::Real,
        RangeFinderChoice::Ideal => vehicle.range_finder.mode = RangeFinderMode::Ideal,
    }
    let r = sc.rates;
    let dt = 1.0 / r.physics_hz;
    let dt_sensor = 1.0 / r.sensor_hz;
    let n_sensor = (r.physics_hz / r.sensor_hz).round() as usize;
    let n_control = (r.physics_hz / r.control_hz).round() as usize;
    let n_steps = (sc.duration_s * r.physics_hz).round() as usize;

    let init = &sc.initial;
    let e0 = Euler {
        roll: init.euler_deg[0].to_radians(),
        pitch: init.euler_deg[1].to_radians(),
        yaw: init.euler_deg[2].to_radians(),
    };
    let mut state = PlantState::hover(&vehicle);
    state.pos_ned = Vector3::from(init.pos_ned_m);
    state.vel_body = Vector3::from(init.vel_body_m_s);
    state.q_body_to_world = quaternion_from_euler(&e0);
    state.omega_body = Vector3::from(init.omega_body_deg_s.map(f64::to_radians));
    let mut plant = Plant::new(vehicle.clone(), state);
    let mut sensors = SensorSuite::new(
        &vehicle,
        SensorConfig {
            noise: sc.noise.enabled,
            rate_hz: r.sensor_hz,
        },
        sc.seed,
        trial,
    )
    .with_noise_bandwidth_hz(sc.noise.bandwidth_hz.unwrap_or(r.sensor_hz))
    .with_accel_model(match sc.accelerometer {
        AccelerometerModel::Physical => AccelModel::Physical,
        AccelerometerModel::QuasiStatic => AccelModel::QuasiStatic,
    });

    // The paper's initialization routine: the vehicle held still, motors on.
    let (q0, bias0) = if sc.calibration_s > 0.0 {
        calibrate(
            &mut sensors,
            &plant,
            (sc.calibration_s * r.sensor_hz).round() as usize,
            dt_sensor,
        )?
    } else {
        (plant.state.q_body_to_world, Vector3::zeros())
    };

    // Estimators: the feedback one first.
    let mut kinds: Vec<(FilterKind, bool)> = Vec::new();
    let feedback = match sc.controller.kind {
        ControllerKind::Dlqr8 => FilterKind::from_name(&sc.controller.feedback),
        ControllerKind::Lqr12 => None,
    };
    if let Some(k) = feedback {
        kinds.push((k, true));
    }
    for k in sc.alongside() {
        kinds.push((k, false));
    }
    let mut filters: Vec<AnyEstimator<f64>> = kinds
        .iter()
        .map(|(k, in_loop)| {
            let mut f = build_filter(*k, &filter_params(*in_loop));
            f.initialize(q0, bias0);
            f
        })
        .collect();
    let mut traces: Vec<FilterTrace> = kinds
        .iter()
        .map(|(k, in_loop)| FilterTrace {
            kind: *k,
            in_loop: *in_loop,
            error: Default::default(),
            estimate: Default::default(),
            skipped: 0,
        })
        .collect();

    let mut vertical_speed = FirstOrderFilter::<f64>::vertical_speed();
    let initial_ref = {
        let mut x = [0.0; 12];
        x[6..9].copy_from_slice(&init.pos_ned_m);
        x
    };

    let mut series = Series::new(if opts.record { column_names(&kinds) } else { Vec::new() });
    let mut out_t = Vec::new();
    let mut truth_euler: [Vec<f64>; 3] = Default::default();
    let mut truth_pos: [Vec<f64>; 3] = Default::default();
    let mut range_saturated_samples = 0;
    let mut diverged = false;

    let pwm0 = designed.pwm0_us;
    let mut pwm = pwm0;
    // what dlqr8 sees: the latest estimate
    let mut last_reading: Option<SensorReadings> = None;
    let mut est_height = -init.pos_ned_m[2];
    let mut est_w = 0.0;
    let mut row = Vec::new();

    for i in 0..n_steps {
        let t = i as f64 * dt;
        if i % n_control == 0 {
            let x_ref = sc.reference_at(t, &initial_ref);
            pwm = match sc.controller.kind {
                ControllerKind::Lqr12 => designed.lqr12_command(&plant.state, &x_ref),
                ControllerKind::Dlqr8 => {
                    let est = filters[0].estimate();
                    let bias = est.gyro_bias.unwrap_or(bias0);
                    let rates = last_reading.as_ref().map_or(Vector3::zeros(), |s| s.gyr_body - bias);
                    let x8 = [
                        est_w,
                        rates.x,
                        rates.y,
                        rates.z,
                        -est_height,
                        est.euler.roll,
                        est.euler.pitch,
                        est.euler.yaw,
                    ];
                    designed.dlqr8_command(&x8, &x_ref)
                }
            };
        }
        plant.step(&pwm, dt);
        if (i + 1) % n_sensor != 0 {
            continue;
        }
        let ts = (i + 1) as f64 * dt;
        let s = sensors.sample(&plant);
        if s.range.saturated {
            range_saturated_samples += 1;
        }
        if s.range.height_m.is_finite() {
            est_height = s.range.height_m;
        }
        est_w = -vertical_speed.update(est_height, dt_sensor); // W ≈ Ż = −ḣ near hover
        let sample = ImuSample::new(dt_sensor, s.gyr_body, s.acc_body)
            .with_mag(s.mag)
            .with_pwm_us(pwm);
        let truth = plant.state.euler();
        if !plant
            .state
            .pos_ned
            .iter()
            .chain(plant.state.vel_body.iter())
            .all(|x| x.is_finite() && x.abs() < 1e4)
        {
            diverged = true;
            break;
        }
        out_t.push(ts);
        truth_euler[0].push(truth.roll);
        truth_euler[1].push(truth.pitch);
        truth_euler[2].push(truth.yaw);
        for (column, x) in truth_pos.iter_mut().zip(plant.state.pos_ned.iter()) {
            column.push(*x);
        }
        if opts.record {
            row.clear();
            row.push(ts);
            row.extend(plant.state.pos_ned.iter());
            row.extend(plant.state.vel_body.iter());
            row.extend([truth.roll, truth.pitch, truth.yaw].map(f64::to_degrees));
            row.extend(plant.state.omega_body.iter().map(|w| w.to_degrees()));
            row.extend(plant.state.motor_omega_rad_s);
            row.extend(pwm);
            row.extend(s.gyr_body.iter());
            row.extend(s.acc_body.iter());
            row.extend(mag_columns(&s.mag));
            row.push(s.range.height_m);
            row.push(if s.range.saturated { 1.0 } else { 0.0 });
            let x_ref = sc.reference_at(ts, &initial_ref);
            row.extend([x_ref[6], x_ref[7], x_ref[8], x_ref[11].to_degrees()]);
        }
        for (f, tr) in filters.iter_mut().zip(traces.iter_mut()) {
            let e = f.update(&sample);
            let est = [e.euler.roll, e.euler.pitch, e.euler.yaw];
            let tru = [truth.roll, truth.pitch, truth.yaw];
            for k in 0..3 {
                tr.error[k].push(wrap_pi(est[k] - tru[k]));
                tr.estimate[k].push(est[k]);
            }
            if opts.record {
                row.extend(est.map(f64::to_degrees));
            }
        }
        if opts.record {
            series.push(&row);
        }
        last_reading = Some(s);
    }
    for (f, tr) in filters.iter().zip(traces.iter_mut()) {
        tr.skipped = f.health().skipped_total();
    }
    Ok(RunOutput {
        name: sc.name.clone(),
        trial,
        t: out_t,
        truth_euler,
        truth_pos,
        filters: traces,
        range_saturated_samples,
        diverged,
        series,
    })
}

fn mag_columns(m: &hoverlab_flight::MagReading<f64>) -> [f64; 3] {
    match m {
        hoverlab_flight::MagReading::None => [f64::NAN; 3],
        hoverlab_flight::MagReading::Compass2 { x, y } => [*x, *y, f64::NAN],
        hoverlab_flight::MagReading::Mag3(v) => [v.x, v.y, v.z],
    }
}

fn column_names(kinds: &[(FilterKind, bool)]) -> Vec<String> {
    let mut n: Vec<String> = [
        "t_s",
        "x_m",
        "y_m",
        "z_m",
        "u_m_s",
        "v_m_s",
        "w_m_s",
        "roll_deg",
        "pitch_deg",
        "yaw_deg",
        "p_deg_s",
        "q_deg_s",
        "r_deg_s",
        "omega1_rad_s",
        "omega2_rad_s",
        "omega3_rad_s",
        "omega4_rad_s",
        "pwm_1",
        "pwm_2",
        "pwm_3",
        "pwm_4",
        "gyr_x",
        "gyr_y",
        "gyr_z",
        "acc_x",
        "acc_y",
        "acc_z",
        "mag_x",
        "mag_y",
        "mag_z",
        "range_height_m",
        "range_saturated",
        "ref_x_m",
        "ref_y_m",
        "ref_z_m",
        "ref_yaw_deg",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    for (k, _) in kinds {
        for a in ["roll_deg", "pitch_deg", "yaw_deg"] {
            n.push(format!("{}_{a}", k.name()));
        }
    }
    n
}

/// The attitude of a quaternion as ZYX Euler angles (rad).
pub fn euler_of(q: &UnitQuaternion<f64>) -> Euler<f64> {
    euler_from_quaternion(q)
}
