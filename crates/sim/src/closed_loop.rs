//! The multi-rate closed loop: physics (RK4) at `physics_hz`, sensors and
//! estimators at `sensor_hz`, controller and PWM frame at `control_hz`, the
//! commands held between controller ticks (zero-order hold, as the 50 Hz PWM
//! frame of section II-D does).
//!
//! A command reaches the motors `[actuators] latency_s` after the controller
//! computed it (rounded to whole physics steps; default 0). The run's outcome is
//! checked after every physics step ([`crate::outcome`]).
//!
//! Controllers:
//! - `lqr12` (section III-A, eq. 14) on the true 12 states. The gain is designed
//!   at ψ = 0, so the position error is applied in the yaw-aligned frame (world
//!   error rotated by −ψ; U, V, W are already body-frame), as docs/paper-gaps.md decides;
//!   without it the position loop loses stability as ψ grows.
//! - `dlqr8` (section IV-B, eq. 24–25) on estimates: the feedback estimator's
//!   attitude, the gyro rates minus its bias estimate (or the start-up
//!   calibration's bias when it has none), the height from the range finder and
//!   the vertical speed from the high-pass filter of section IV-B (τ = 0.005 s).

use crate::design::{ControllerState, Designed, state8_of};
use crate::outcome::{Limits, Outcome, OutcomeKind, OutcomeMonitor};
use crate::scenario::{AccelerometerModel, ControllerKind, RangeFinderChoice, Scenario, TRUTH_FEEDBACK};
use crate::series::{Row, Series};
use hoverlab_flight::attitude::{euler_from_quaternion, quaternion_from_euler, wrap_pi};
use hoverlab_flight::calibration::StartupCalibration;
use hoverlab_flight::control::{error8, error12, select8, state8, state12};
use hoverlab_flight::estimators::any::{AnyEstimator, FilterParams};
use hoverlab_flight::estimators::{AttitudeEstimator, FilterKind};
use hoverlab_flight::filters::FirstOrderFilter;
use hoverlab_flight::{Euler, ImuSample};
use hoverlab_model::params::RangeFinderMode;
use hoverlab_model::sensors::accelerometer::AccelModel;
use hoverlab_model::{Kinematics, Plant, PlantState, SensorConfig, SensorReadings, SensorSuite, Vehicle};
use nalgebra::{SVector, UnitQuaternion, Vector3};
use std::collections::VecDeque;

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
    /// the outcome was `diverged` (NaN or a state bound); kept for readers of `metrics.json`
    pub diverged: bool,
    /// how the run ended (`ok`, `crashed`, `lost_control`, `diverged`), when and why
    pub outcome: Outcome,
    /// the recorded rows (empty unless `RunOptions::record`)
    pub series: Series,
    /// the vertical channel per sensor sample
    pub vertical: VerticalTrace,
    /// the position filter's north, east position (m) and speed (m/s) per sensor
    /// sample (`[position]`; empty without it)
    pub position_estimate: Vec<[f64; 4]>,
}

/// The vertical channel per sensor sample: the truth, what the controller used,
/// and the vertical filter's estimate (`[barometer]`; empty without it).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct VerticalTrace {
    /// true NED vertical speed Ż (m/s)
    pub true_z_dot_m_s: Vec<f64>,
    /// the vertical speed dlqr8 was given (W ≈ Ż near hover; m/s): the high-pass
    /// filter of the range finder (section IV-B) or the vertical filter's
    pub controller_w_m_s: Vec<f64>,
    /// the vertical filter's Ż (m/s)
    pub filter_z_dot_m_s: Vec<f64>,
    /// the vertical filter's Z (m)
    pub filter_z_m: Vec<f64>,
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
    /// the physics step does not resolve the vehicle's fastest dynamics
    #[error("{0}")]
    Unresolved(String),
    /// more work asked than the documented limits allow
    #[error("{0}")]
    Limit(String),
    /// a controller the scenario asks for (the LQI of `[integral]`) could not be designed
    #[error("{0}")]
    Design(String),
    /// one trial of many failed (the others' results are not returned)
    #[error("trial {trial}: {source}")]
    Trial {
        /// the trial (seed stream) that failed
        trial: u64,
        /// why
        source: Box<RunError>,
    },
}

/// The physics step must be no longer than the motor time constant
/// (`1 / rates.physics_hz ≤ motors.tau_s`). RK4 on the motor lag `ω̇ = (ω_ss − ω) / τ`
/// is stable only for `dt < 2.785 τ`, and loses accuracy well before: a vehicle
/// with a faster motor than the step diverges at the first step, so it is refused.
pub fn check_step_resolves_motors(physics_hz: f64, vehicle: &Vehicle) -> Result<(), RunError> {
    let tau = vehicle.motors.tau_s;
    let dt = 1.0 / physics_hz;
    if dt > tau {
        return Err(RunError::Unresolved(format!(
            "motors.tau_s = {tau} s is shorter than the physics step 1 / rates.physics_hz = {dt} s \
             (rule: motors.tau_s ≥ 1 / rates.physics_hz); raise rates.physics_hz to at least {} Hz \
             or check the vehicle file",
            (1.0 / tau).ceil()
        )));
    }
    Ok(())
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

/// The controller of `[position]`, designed on the nominal vehicle at the control rate:
/// the cascade's outer loop, or the 12-state LQI (with `[integral]`'s anti-windup and mixer).
fn position_controller(
    p: &crate::scenario::PositionConfig,
    sc: &Scenario,
    vehicle: &Vehicle,
) -> Result<crate::position::channel::PositionController, RunError> {
    use crate::position::channel::PositionController;
    let design = |e: &dyn std::fmt::Display| RunError::Design(e.to_string());
    Ok(match p.kind {
        crate::scenario::PositionKind::Cascaded => PositionController::Cascaded(
            crate::position::outer::OuterLoop::new(&p.outer, 1.0 / sc.rates.control_hz, vehicle.rigid_body.g0_m_s2)
                .map_err(|e| design(&e))?,
        ),
        crate::scenario::PositionKind::Lqi12 => {
            let cfg = sc.integral.clone().unwrap_or_default();
            let (law, _) =
                crate::integral_control::design_lqi12(vehicle, &Default::default(), &cfg, sc.rates.control_hz)
                    .map_err(|e| design(&e))?;
            PositionController::Lqi12(Box::new(law))
        }
    })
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

/// Run one trial of a scenario: after the start-up calibration, every physics
/// step is `control` (on a controller tick), `actuate` (the command that has
/// served its latency reaches the motors, RK4 step), the outcome check, and on a
/// sensor tick `sense`, `estimate` and `record`. The run stops at the first
/// outcome that is not `ok` (see [`crate::outcome`]).
pub fn run(
    sc: &Scenario,
    vehicle: &Vehicle,
    designed: &Designed,
    trial: u64,
    opts: RunOptions,
) -> Result<RunOutput, RunError> {
    let mut lp = Loop::new(sc, vehicle, designed, trial, opts)?;
    let r = sc.rates;
    let n_sensor = (r.physics_hz / r.sensor_hz).round() as usize;
    let n_control = (r.physics_hz / r.control_hz).round() as usize;
    let n_steps = (sc.duration_s * r.physics_hz).round() as usize;
    let mut outcome = Outcome::ok(sc.duration_s);
    for i in 0..n_steps {
        if i % n_control == 0 {
            lp.control(i);
        }
        lp.actuate(i);
        let t_after = (i + 1) as f64 * lp.dt;
        if let Some(o) = lp.monitor.check(&lp.plant.state, t_after) {
            outcome = o;
            break;
        }
        if (i + 1) % n_sensor == 0 {
            let reading = lp.sense();
            let estimates = lp.estimate(&reading, t_after);
            lp.vertical_step(&reading);
            lp.record(t_after, &reading, estimates);
            lp.last_reading = Some(reading);
        }
    }
    Ok(lp.finish(outcome))
}

/// Everything a run carries from one step to the next.
struct Loop<'a> {
    sc: &'a Scenario,
    designed: &'a Designed,
    trial: u64,
    opts: RunOptions,
    dt: f64,
    dt_sensor: f64,
    plant: Plant,
    sensors: SensorSuite,
    monitor: OutcomeMonitor,
    /// feedback estimator first, then the ones alongside
    filters: Vec<AnyEstimator<f64>>,
    traces: Vec<FilterTrace>,
    /// gyro bias from the start-up calibration
    bias0: Vector3<f64>,
    initial_ref: [f64; 12],
    // what dlqr8 sees
    last_reading: Option<SensorReadings>,
    vertical_speed: FirstOrderFilter<f64>,
    est_height: f64,
    est_w: f64,
    controller: ControllerState,
    /// the LQI of `[integral]` with its accumulators, in place of the DLQR
    lqi8: Option<crate::integral_control::Lqi8>,
    /// barometer and vertical filter (`[barometer]`)
    vertical_channel: Option<crate::vertical_channel::VerticalChannel>,
    /// position sensor, filter and controller (`[position]`)
    position: Option<crate::position::channel::PositionChannel>,
    vertical: VerticalTrace,
    position_estimate: Vec<[f64; 4]>,
    /// commands on their way to the motors: (physics step at which they arrive, PWM)
    in_flight: VecDeque<(usize, [f64; 4])>,
    latency_steps: usize,
    /// the air's velocity (`[disturbance]`)
    wind: crate::disturbance::WindField,
    /// PWM the motors receive (µs)
    pwm_applied: [f64; 4],
    // outputs
    t: Vec<f64>,
    truth_euler: [Vec<f64>; 3],
    truth_pos: [Vec<f64>; 3],
    range_saturated_samples: usize,
    series: Series,
}

impl<'a> Loop<'a> {
    fn new(
        sc: &'a Scenario,
        vehicle: &Vehicle,
        designed: &'a Designed,
        trial: u64,
        opts: RunOptions,
    ) -> Result<Self, RunError> {
        // The LQI is designed on the nominal vehicle, as the DLQR (`designed`) is.
        let lqi8 = match &sc.integral {
            Some(cfg) => Some(
                crate::integral_control::design_lqi8(vehicle, &Default::default(), cfg, sc.rates.control_hz)
                    .map_err(|e| RunError::Design(e.to_string()))?
                    .0,
            ),
            None => None,
        };
        let position_controller = match &sc.position {
            Some(p) => Some(position_controller(p, sc, vehicle)?),
            None => None,
        };
        let mut vehicle = vehicle.clone();
        match sc.controller.range_finder {
            RangeFinderChoice::Vehicle => {}
            RangeFinderChoice::Real => vehicle.range_finder.mode = RangeFinderMode::Real,
            RangeFinderChoice::Ideal => vehicle.range_finder.mode = RangeFinderMode::Ideal,
        }
        let r = sc.rates;
        check_step_resolves_motors(r.physics_hz, &vehicle)?;
        let dt_sensor = 1.0 / r.sensor_hz;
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
        let monitor = OutcomeMonitor::new(
            Limits {
                ground_z_m: sc.limits.ground_z_m,
                tilt_limit_rad: sc.limits.tilt_limit_deg.to_radians(),
            },
            &state,
        );
        sc.disturbance.check_vehicle(&vehicle).map_err(RunError::Unresolved)?;
        let (plant, vehicle) = crate::uncertainty::true_plant(&sc.uncertainty, &vehicle, state, sc.seed, trial)
            .map_err(RunError::Unresolved)?;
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
        let filters = kinds
            .iter()
            .map(|(k, in_loop)| {
                let mut f = build_filter(*k, &sc.filter_params(*in_loop));
                f.initialize(q0, bias0);
                f
            })
            .collect();
        let traces = kinds
            .iter()
            .map(|(k, in_loop)| FilterTrace {
                kind: *k,
                in_loop: *in_loop,
                error: Default::default(),
                estimate: Default::default(),
                skipped: 0,
            })
            .collect();
        let mut initial_ref = [0.0; 12];
        initial_ref[state12::X..=state12::Z].copy_from_slice(&init.pos_ned_m);
        Ok(Loop {
            sc,
            designed,
            trial,
            opts,
            dt: 1.0 / r.physics_hz,
            dt_sensor,
            plant,
            sensors,
            monitor,
            filters,
            traces,
            bias0,
            initial_ref,
            last_reading: None,
            vertical_speed: FirstOrderFilter::<f64>::vertical_speed(),
            est_height: -init.pos_ned_m[2],
            est_w: 0.0,
            controller: ControllerState::default(),
            lqi8,
            vertical_channel: sc.barometer.as_ref().map(|cfg| {
                crate::vertical_channel::VerticalChannel::new(
                    cfg,
                    sc.noise.enabled,
                    sc.seed,
                    trial,
                    -init.pos_ned_m[2],
                    r.sensor_hz,
                )
            }),
            vertical: VerticalTrace::default(),
            position_estimate: Vec::new(),
            position: sc.position.as_ref().zip(position_controller).map(|(cfg, ctrl)| {
                crate::position::channel::PositionChannel::new(
                    cfg,
                    sc.noise.enabled,
                    sc.seed,
                    trial,
                    [init.pos_ned_m[0], init.pos_ned_m[1]],
                    r.sensor_hz,
                    ctrl,
                )
            }),
            in_flight: VecDeque::new(),
            latency_steps: (sc.actuators.latency_s * r.physics_hz).round() as usize,
            pwm_applied: designed.pwm0_us,
            wind: crate::disturbance::WindField::new(&sc.disturbance, sc.seed, trial, 1.0 / r.physics_hz),
            t: Vec::new(),
            truth_euler: Default::default(),
            truth_pos: Default::default(),
            range_saturated_samples: 0,
            series: Series::new(if opts.record {
                kinds.iter().map(|(k, _)| k.name().to_string()).collect()
            } else {
                Vec::new()
            }),
        })
    }

    /// Controller tick at physics step `i`: the command from the true state
    /// (`lqr12`) or from the latest estimates (`dlqr8`), sent on its way to the motors.
    fn control(&mut self, i: usize) {
        let t = i as f64 * self.dt;
        let x_ref = self.sc.reference_at(t, &self.initial_ref);
        let pwm = match self.sc.controller.kind {
            ControllerKind::Lqr12 => self
                .designed
                .lqr12_command(&self.plant.state, &x_ref, &mut self.controller),
            ControllerKind::Dlqr8 => {
                let x8 = self.state8();
                let mut x_ref = x_ref;
                let lqi12 = self.position_command(&x8, &mut x_ref);
                match (lqi12, &mut self.lqi8) {
                    (Some(pwm), _) => pwm,
                    (None, Some(lqi)) => {
                        lqi.command_from_error(&error8(&x8, &select8(&SVector::from(x_ref))))
                            .pwm_us
                    }
                    (None, None) => self.designed.dlqr8_command(&x8, &x_ref, &mut self.controller),
                }
            }
        };
        self.in_flight.push_back((i + self.latency_steps, pwm));
    }

    /// The position loop's part of a controller tick: the cascade writes its roll and
    /// pitch set-points into `x_ref`; the 12-state LQI returns the whole command.
    fn position_command(&mut self, x8: &SVector<f64, 8>, x_ref: &mut [f64; 12]) -> Option<[f64; 4]> {
        use crate::position::channel::PositionController;
        let ch = self.position.as_mut()?;
        let p = ch.filter.position_m();
        let v = ch.filter.velocity_m_s();
        let yaw = x8[state8::PSI];
        match &mut ch.controller {
            PositionController::Cascaded(outer) => {
                let e = [p[0] - x_ref[state12::X], p[1] - x_ref[state12::Y]];
                let (roll, pitch) = outer.attitude_setpoints(e, v, x8[state8::PHI], x8[state8::THETA], yaw);
                x_ref[state12::PHI] = roll;
                x_ref[state12::THETA] = pitch;
                None
            }
            PositionController::Lqi12(lqi) => {
                // body velocities from the estimated NED ones: v_body = R(q̂)ᵀ v_ned
                let q = quaternion_from_euler(&Euler {
                    roll: x8[state8::PHI],
                    pitch: x8[state8::THETA],
                    yaw,
                });
                let vb = q.inverse_transform_vector(&Vector3::new(v[0], v[1], x8[state8::W]));
                let mut x12 = SVector::<f64, 12>::zeros();
                for (i, &j) in state8::IN_12.iter().enumerate() {
                    x12[j] = x8[i];
                }
                x12[state12::U] = vb.x;
                x12[state12::V] = vb.y;
                x12[state12::X] = p[0];
                x12[state12::Y] = p[1];
                Some(lqi.command_from_error(&error12(&x12, &SVector::from(*x_ref))).pwm_us)
            }
        }
    }

    /// The 8 states dlqr8 sees: the true ones (`feedback = "truth"`), or the feedback
    /// estimator's attitude, the gyro rates minus its bias estimate, the height and
    /// the vertical speed.
    fn state8(&self) -> SVector<f64, 8> {
        if self.sc.controller.feedback == TRUTH_FEEDBACK {
            return select8(&Designed::state12(&self.plant.state));
        }
        let est = self.filters[0].estimate();
        let bias = est.gyro_bias.unwrap_or(self.bias0);
        let rates = self
            .last_reading
            .as_ref()
            .map_or(Vector3::zeros(), |s| s.gyr_body - bias);
        let eu = est.euler();
        state8_of(
            self.est_w,
            [rates.x, rates.y, rates.z],
            -self.est_height,
            [eu.roll, eu.pitch, eu.yaw],
        )
    }

    /// Physics step `i`: the commands whose latency has run out reach the motors; RK4 step.
    fn actuate(&mut self, i: usize) {
        while let Some(&(arrives, pwm)) = self.in_flight.front() {
            if arrives > i {
                break;
            }
            self.pwm_applied = pwm;
            self.in_flight.pop_front();
        }
        let t = i as f64 * self.dt;
        if self.sc.disturbance.any() {
            self.plant.wind_ned_m_s = self.wind.next(t);
        }
        self.plant.actuators.omega_scale = self.sc.uncertainty.sag_factor(t, self.sc.duration_s);
        self.plant.step(&self.pwm_applied, self.dt);
    }

    /// Sensor tick: the readings, and the height and vertical speed dlqr8 uses.
    fn sense(&mut self) -> SensorReadings {
        let s = self.sensors.sample(&self.plant);
        if s.range.saturated {
            self.range_saturated_samples += 1;
        }
        if s.range.height_m.is_finite() {
            self.est_height = s.range.height_m;
        }
        self.est_w = -self.vertical_speed.update(self.est_height, self.dt_sensor); // W ≈ Ż = −ḣ near hover
        s
    }

    /// The vertical filter's tick (`[barometer]`), after the estimators (their attitude
    /// turns the accelerometer into a vertical acceleration; the truth without one);
    /// it replaces the height and vertical speed dlqr8 takes when it feeds the controller.
    fn vertical_step(&mut self, s: &SensorReadings) {
        let st = &self.plant.state;
        self.vertical.true_z_dot_m_s.push(st.vel_ned().z);
        if let Some(ch) = &mut self.vertical_channel {
            let q = self
                .filters
                .first()
                .map_or(st.q_body_to_world, |f| f.estimate().q_body_to_world);
            let g0 = self.plant.vehicle.rigid_body.g0_m_s2;
            ch.step(s, &q, g0, st.height_m(), self.dt_sensor);
            self.vertical.filter_z_dot_m_s.push(ch.filter.z_dot_m_s());
            self.vertical.filter_z_m.push(ch.filter.z_m());
            if ch.feeds_controller {
                self.est_height = -ch.filter.z_m();
                self.est_w = ch.filter.z_dot_m_s();
            }
        }
        self.vertical.controller_w_m_s.push(self.est_w);
        if let Some(ch) = &mut self.position {
            let q = self
                .filters
                .first()
                .map_or(st.q_body_to_world, |f| f.estimate().q_body_to_world);
            ch.step(s, &q, [st.pos_ned.x, st.pos_ned.y], self.dt_sensor);
            let (p, v) = (ch.filter.position_m(), ch.filter.velocity_m_s());
            self.position_estimate.push([p[0], p[1], v[0], v[1]]);
        }
    }

    /// Every estimator's update on the readings; their errors against the truth.
    /// Returns their Euler angles (rad), in order.
    fn estimate(&mut self, s: &SensorReadings, t: f64) -> Vec<[f64; 3]> {
        let sample = ImuSample::new(self.dt_sensor, s.gyr_body, s.acc_body)
            .with_mag(s.mag)
            .with_pwm_us(self.pwm_applied);
        let truth = self.plant.state.euler();
        let tru = [truth.roll, truth.pitch, truth.yaw];
        self.t.push(t);
        for ((column, pos), (angle, x)) in self
            .truth_euler
            .iter_mut()
            .zip(self.truth_pos.iter_mut())
            .zip(tru.iter().zip(self.plant.state.pos_ned.iter()))
        {
            column.push(*angle);
            pos.push(*x);
        }
        let mut out = Vec::with_capacity(self.filters.len());
        for (f, tr) in self.filters.iter_mut().zip(self.traces.iter_mut()) {
            let e = f.update(&sample);
            let eu = e.euler();
            let est = [eu.roll, eu.pitch, eu.yaw];
            for k in 0..3 {
                tr.error[k].push(wrap_pi(est[k] - tru[k]));
                tr.estimate[k].push(est[k]);
            }
            out.push(est);
        }
        out
    }

    /// One row of the series (when recording).
    fn record(&mut self, t: f64, s: &SensorReadings, estimates: Vec<[f64; 3]>) {
        if !self.opts.record {
            return;
        }
        let st = &self.plant.state;
        let e = st.euler();
        let x_ref = self.sc.reference_at(t, &self.initial_ref);
        self.series.rows.push(Row {
            t_s: t,
            pos_ned_m: st.pos_ned.into(),
            vel_body_m_s: st.vel_body.into(),
            euler_deg: [e.roll, e.pitch, e.yaw].map(f64::to_degrees),
            omega_body_deg_s: st.omega_body.map(f64::to_degrees).into(),
            motor_omega_rad_s: st.motor_omega_rad_s,
            pwm_us: self.pwm_applied,
            gyr_body: s.gyr_body.into(),
            acc_body: s.acc_body.into(),
            mag: mag_columns(&s.mag),
            range_height_m: s.range.height_m,
            range_saturated: s.range.saturated,
            ref_pos_ned_m: [x_ref[state12::X], x_ref[state12::Y], x_ref[state12::Z]],
            ref_yaw_deg: x_ref[state12::PSI].to_degrees(),
            estimates_deg: estimates.into_iter().map(|a| a.map(f64::to_degrees)).collect(),
        });
    }

    fn finish(mut self, outcome: Outcome) -> RunOutput {
        for (f, tr) in self.filters.iter().zip(self.traces.iter_mut()) {
            tr.skipped = f.health().skipped_total();
        }
        RunOutput {
            name: self.sc.name.clone(),
            trial: self.trial,
            t: self.t,
            truth_euler: self.truth_euler,
            truth_pos: self.truth_pos,
            filters: self.traces,
            range_saturated_samples: self.range_saturated_samples,
            diverged: outcome.outcome == OutcomeKind::Diverged,
            outcome,
            series: self.series,
            vertical: self.vertical,
            position_estimate: self.position_estimate,
        }
    }
}

fn mag_columns(m: &hoverlab_flight::MagReading<f64>) -> [f64; 3] {
    match m {
        hoverlab_flight::MagReading::None => [f64::NAN; 3],
        hoverlab_flight::MagReading::Compass2 { x, y } => [*x, *y, f64::NAN],
        hoverlab_flight::MagReading::Mag3(v) => [v.x, v.y, v.z],
    }
}

/// The attitude of a quaternion as ZYX Euler angles (rad).
pub fn euler_of(q: &UnitQuaternion<f64>) -> Euler<f64> {
    euler_from_quaternion(q)
}
