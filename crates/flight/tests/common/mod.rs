//! Shared by the `mekf_*`, `baselines_*` and `change_indication` tests: the
//! fixture reader, the error metric, a runner generic over the float type, and a
//! small trajectory / IMU simulator for the scenario tests.
#![allow(dead_code)]

use hoverlab_flight::types::{Float, c};
use hoverlab_flight::{AttitudeCovariance, AttitudeEstimate, AttitudeEstimator, ImuSample, MagReading};
use nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};

/// Sample time of the fixtures (s).
pub const DT: f64 = 0.01;
/// Gravity of the fixtures and of the simulator (m/s²).
pub const G: f64 = 9.81;

/// One row of `tests/data/synthetic_imu_100hz*.csv`.
#[derive(Clone, Copy, Debug)]
pub struct Row {
    pub t: f64,
    pub gyr: Vector3<f64>,
    pub acc: Vector3<f64>,
    pub mag: Vector3<f64>,
    pub q_true: UnitQuaternion<f64>,
}

/// Read a fixture (header + rows of 14 numbers).
pub fn load(name: &str) -> Vec<Row> {
    let path = format!("{}/tests/data/{}", env!("CARGO_MANIFEST_DIR"), name);
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    let mut lines = text.lines();
    let header = lines.next().expect("header");
    assert!(header.starts_with("t_s,gyr_x"), "unexpected header {header}");
    lines
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|x| x.trim().parse().expect("number")).collect();
            assert_eq!(v.len(), 14, "row {l}");
            Row {
                t: v[0],
                gyr: Vector3::new(v[1], v[2], v[3]),
                acc: Vector3::new(v[4], v[5], v[6]),
                mag: Vector3::new(v[7], v[8], v[9]),
                q_true: UnitQuaternion::from_quaternion(Quaternion::new(v[10], v[11], v[12], v[13])),
            }
        })
        .collect()
}

/// The clean fixture (no noise, no bias).
pub fn clean() -> Vec<Row> {
    load("synthetic_imu_100hz_clean.csv")
}

/// The noisy fixture (gyro σ 0.05 rad/s + bias 0.02 rad/s, accel σ 0.3 m/s², mag σ 0.02).
pub fn noisy() -> Vec<Row> {
    load("synthetic_imu_100hz.csv")
}

/// How the magnetometer columns are given to the filter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum MagMode {
    /// 3-axis magnetometer
    Mag3,
    /// 2-axis compass: body x, y only
    Compass2,
    /// no magnetic sensor
    None,
}

fn v3<T: Float>(v: &Vector3<f64>) -> Vector3<T> {
    Vector3::new(c(v.x), c(v.y), c(v.z))
}

/// The fixture row as a sample in the float type `T`.
pub fn sample<T: Float>(r: &Row, mag: MagMode) -> ImuSample<T> {
    let s = ImuSample::new(c(DT), v3(&r.gyr), v3(&r.acc));
    match mag {
        MagMode::Mag3 => s.with_mag(MagReading::Mag3(v3(&r.mag))),
        MagMode::Compass2 => s.with_mag(MagReading::Compass2 {
            x: c(r.mag.x),
            y: c(r.mag.y),
        }),
        MagMode::None => s,
    }
}

/// Total attitude error (deg): `2 acos |w|` of `q_est ⊗ q_ref⁻¹`.
pub fn error_deg(q_est: &UnitQuaternion<f64>, q_ref: &UnitQuaternion<f64>) -> f64 {
    let d = q_est * q_ref.inverse();
    2.0 * d.w.abs().min(1.0).acos().to_degrees()
}

/// The estimate's quaternion in f64.
pub fn q64<T: Float>(e: &AttitudeEstimate<T>) -> UnitQuaternion<f64> {
    let q = e.q_body_to_world.quaternion();
    let f = |x: T| -> f64 { nalgebra::try_convert::<T, f64>(x).unwrap() };
    UnitQuaternion::from_quaternion(Quaternion::new(f(q.w), f(q.i), f(q.j), f(q.k)))
}

/// The attitude covariance a filter reports, which must be a body rotation's (as `mekf`'s).
pub fn body_rotation_covariance<E: AttitudeEstimator<f64>>(f: &E) -> Matrix3<f64> {
    match f.attitude_covariance() {
        Some(AttitudeCovariance::BodyRotation(s)) => s,
        other => panic!("{} reports a body-rotation covariance, not {other:?}", f.name()),
    }
}

/// Run a filter over the rows and return every estimate.
pub fn run<T: Float, E: AttitudeEstimator<T>>(f: &mut E, rows: &[Row], mag: MagMode) -> Vec<AttitudeEstimate<T>> {
    rows.iter().map(|r| f.update(&sample::<T>(r, mag))).collect()
}

/// RMS of the total error (deg) over the rows with `t >= skip_s`.
pub fn rmse_deg<T: Float>(est: &[AttitudeEstimate<T>], rows: &[Row], skip_s: f64) -> f64 {
    let mut sum = 0.0;
    let mut n = 0usize;
    for (e, r) in est.iter().zip(rows) {
        if r.t >= skip_s - 1e-9 {
            let err = error_deg(&q64(e), &r.q_true);
            sum += err * err;
            n += 1;
        }
    }
    (sum / n as f64).sqrt()
}

/// Largest angle (deg) between two runs' attitudes, sample by sample.
pub fn max_gap_deg<A: Float, B: Float>(a: &[AttitudeEstimate<A>], b: &[AttitudeEstimate<B>]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| error_deg(&q64(x), &q64(y)))
        .fold(0.0, f64::max)
}

// ---------------------------------------------------------------- simulator

/// A seeded Gaussian generator (SplitMix64 + Box–Muller): tests must not depend on `rand`'s algorithms.
#[derive(Clone, Debug)]
pub struct Gauss {
    state: u64,
    spare: Option<f64>,
}

impl Gauss {
    pub fn new(seed: u64) -> Self {
        Self {
            state: seed,
            spare: None,
        }
    }
    fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn uniform(&mut self) -> f64 {
        ((self.next_u64() >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    /// One N(0, 1) draw.
    pub fn normal(&mut self) -> f64 {
        if let Some(s) = self.spare.take() {
            return s;
        }
        let (u1, u2) = (self.uniform(), self.uniform());
        let r = (-2.0 * u1.ln()).sqrt();
        let (s, c) = (2.0 * std::f64::consts::PI * u2).sin_cos();
        self.spare = Some(r * s);
        r * c
    }
    /// A vector of N(0, σ²) draws.
    pub fn vec(&mut self, sigma: f64) -> Vector3<f64> {
        Vector3::new(self.normal() * sigma, self.normal() * sigma, self.normal() * sigma)
    }
}

/// Sensor noise of the simulator, per sample.
#[derive(Clone, Copy, Debug)]
pub struct Noise {
    /// gyro std per sample (rad/s)
    pub gyr: f64,
    /// accelerometer std per sample (m/s²)
    pub acc: f64,
    /// magnetometer std per sample (relative to the field)
    pub mag: f64,
}

impl Noise {
    /// The fixture's noise at 100 Hz.
    pub const FIXTURE: Noise = Noise {
        gyr: 0.05,
        acc: 0.3,
        mag: 0.02,
    };
    /// No noise.
    pub const NONE: Noise = Noise {
        gyr: 0.0,
        acc: 0.0,
        mag: 0.0,
    };
}

/// Truth sub-steps per sensor sample in [`Sim::step_continuous`].
pub const TRUTH_SUBSTEPS: usize = 20;

/// A rigid body driven by body rates, with an IMU: every `step` moves the truth by
/// `Exp(ω dt)` and returns the sample at the end of the step (the fixture's convention).
#[derive(Clone, Debug)]
pub struct Sim {
    pub dt: f64,
    pub t: f64,
    /// truth, body-to-world
    pub q: UnitQuaternion<f64>,
    /// gyro bias (rad/s)
    pub bias: Vector3<f64>,
    pub noise: Noise,
    /// world magnetic field (NED, any unit)
    pub field_ned: Vector3<f64>,
    pub mag_mode: MagMode,
    pub rng: Gauss,
    /// the magnetometer reads the field of this many steps ago (0: of now)
    pub mag_delay_steps: usize,
    /// a field fixed in the body (hard iron: a magnet carried by the body), added to the reading
    pub hard_iron: Vector3<f64>,
    /// the last `mag_delay_steps` field readings, oldest first
    mag_history: std::collections::VecDeque<Vector3<f64>>,
}

impl Sim {
    /// At rest, level, heading north, no bias, a horizontal unit field.
    pub fn new(seed: u64, noise: Noise, mag_mode: MagMode) -> Self {
        Self {
            dt: DT,
            t: 0.0,
            q: UnitQuaternion::identity(),
            bias: Vector3::zeros(),
            noise,
            field_ned: Vector3::new(1.0, 0.0, 0.0),
            mag_mode,
            rng: Gauss::new(seed),
            mag_delay_steps: 0,
            hard_iron: Vector3::zeros(),
            mag_history: std::collections::VecDeque::new(),
        }
    }

    /// Move by the body rate `omega` (rad/s) over one step with the world linear
    /// acceleration `acc_ned` (m/s²) and return the sample at the end of the step.
    pub fn step_with(&mut self, omega: Vector3<f64>, acc_ned: Vector3<f64>) -> ImuSample<f64> {
        self.q *= UnitQuaternion::from_scaled_axis(omega * self.dt);
        self.t += self.dt;
        self.read(omega, acc_ned)
    }

    /// Move along the continuous body rate `omega(t)` (absolute time) over one step, with the
    /// world linear acceleration `acc_ned`, and return the sample at the end of the step. The
    /// truth integrates `q̇ = ½ q ⊗ ω(t)` by [`TRUTH_SUBSTEPS`] midpoint sub-steps, a finer step
    /// than the filter's one `Exp(ω dt)` per sample (the truth's error is 1/400 of a single
    /// step's), so a time-varying rate gives the filter a propagation error of its own (coning,
    /// the rate's change within the step) instead of none by construction. The gyro reads the mean
    /// rate over the step, as an integrating MEMS gyro does.
    pub fn step_continuous(
        &mut self,
        mut omega: impl FnMut(f64) -> Vector3<f64>,
        acc_ned: Vector3<f64>,
    ) -> ImuSample<f64> {
        let h = self.dt / TRUTH_SUBSTEPS as f64;
        let mut mean = Vector3::zeros();
        for i in 0..TRUTH_SUBSTEPS {
            let w = omega(self.t + (i as f64 + 0.5) * h);
            self.q *= UnitQuaternion::from_scaled_axis(w * h);
            mean += w / TRUTH_SUBSTEPS as f64;
        }
        self.t += self.dt;
        self.read(mean, acc_ned)
    }

    /// The sample of the current truth for a true body rate `omega` and world acceleration `acc_ned`.
    fn read(&mut self, omega: Vector3<f64>, acc_ned: Vector3<f64>) -> ImuSample<f64> {
        let gyr = omega + self.bias + self.rng.vec(self.noise.gyr);
        let f_ned = acc_ned - Vector3::new(0.0, 0.0, G);
        let acc = self.q.inverse_transform_vector(&f_ned) + self.rng.vec(self.noise.acc);
        let m_now = self.q.inverse_transform_vector(&self.field_ned)
            + self.hard_iron
            + self.rng.vec(self.noise.mag * self.field_ned.norm());
        self.mag_history.push_back(m_now);
        let m = if self.mag_history.len() > self.mag_delay_steps {
            self.mag_history.pop_front().expect("not empty")
        } else {
            *self.mag_history.front().expect("not empty")
        };
        let s = ImuSample::new(self.dt, gyr, acc);
        match self.mag_mode {
            MagMode::Mag3 => s.with_mag(MagReading::Mag3(m)),
            MagMode::Compass2 => s.with_mag(MagReading::Compass2 { x: m.x, y: m.y }),
            MagMode::None => s,
        }
    }

    /// One step with no linear acceleration.
    pub fn step(&mut self, omega: Vector3<f64>) -> ImuSample<f64> {
        self.step_with(omega, Vector3::zeros())
    }

    /// The sample of the current truth without moving (t₀ of a run).
    pub fn sample_now(&mut self) -> ImuSample<f64> {
        let saved = self.dt;
        self.dt = 0.0;
        let mut s = self.step(Vector3::zeros());
        self.dt = saved;
        s.dt = saved;
        s
    }
}

/// Drive `f` for `seconds` at the body rate `omega(t)` ([`Sim::step_continuous`]); returns the last estimate
/// and the largest error (deg) over the last `tail_s` seconds.
pub fn drive<E: AttitudeEstimator<f64>>(
    f: &mut E,
    sim: &mut Sim,
    seconds: f64,
    tail_s: f64,
    mut omega: impl FnMut(f64) -> Vector3<f64>,
) -> (AttitudeEstimate<f64>, f64) {
    let steps = (seconds / sim.dt).round() as usize;
    let mut worst: f64 = 0.0;
    let mut last = f.estimate();
    for k in 0..steps {
        // the truth follows ω(t) within the step too (finer than the filter's propagation)
        let s = sim.step_continuous(&mut omega, Vector3::zeros());
        last = f.update(&s);
        if (steps - k) as f64 * sim.dt <= tail_s + 1e-9 {
            worst = worst.max(error_deg(&last.q_body_to_world, &sim.q));
        }
    }
    (last, worst)
}
