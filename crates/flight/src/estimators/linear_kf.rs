//! `linear-kf`: the paper's linear Kalman filter, eq. (20)–(21), on the
//! linearized hover model of eq. (13) with the PWM signals as input.
//!
//! # Model
//! States `x = [P, Q, R, φ, θ, ψ]` ([`idx`]), input `u = PWM − PWM_0` (µs, four
//! motors), outputs `y = [ā_x, ā_y, ḡ_x, ḡ_y, ḡ_z, N̄_y]` ([`out`]). The
//! continuous model is eq. (13) restricted to those rows and columns:
//!
//! ```text
//! ẋ = A x + B u        (Ṗ, Q̇, Ṙ = rows 4–6 of B (13b);  φ̇ = P, θ̇ = Q, ψ̇ = R)
//! y = C x + D u        (ā_x = g0 θ + D₁u,  ā_y = −g0 φ + D₂u,  ḡ = (P, Q, R),  N̄_y = −ψ)
//! ```
//!
//! Sign convention of the accelerometer rows: this crate's **specific force**
//! (level at rest `(0, 0, −g)`), so nose-up θ gives `+g0 θ` on x and right-wing-down
//! φ gives `−g0 φ` on y; the lever-arm term `Ω̇ × r`, `r = (0, 0, −0.052)` m,
//! gives D's rows as the paper prints them (`−0.0559 u1 + 0.0765 u3`,
//! `0.0564 u2 − 0.0559 u4`). (The paper's C uses its `ā = S g` sign, opposite to
//! its own D: docs/paper-gaps.md, "follow the physics".) The compass output is
//! `N̄_y = −sin ψ ≈ −ψ` (eq. 10): measured as `y/√(x² + y²)` of the compass
//! (2-axis) or of the magnetometer's body x, y (3-axis).
//!
//! # Discretization
//! At each sample's dt: `Ad = I + A dt + A² dt²/2`, `Bd = (I dt + A dt²/2 + A² dt³/6) B`.
//! The paper's A is nilpotent (`A² = 0`), so this is exactly
//! `Ad = I + A dt`, `Bd = B dt + A B dt²/2` (zero-order hold); for a user A with
//! `A³ ≠ 0` it is the series truncated after the second power.
//!
//! # The 57° heading bound
//! The model linearizes `N̄_y = −sin ψ` as `−ψ`: since `|sin ψ| ≤ 1`, the
//! compass can never pull ψ̂ beyond 1 rad ≈ 57°; with the paper's tuning
//! (Q_ψ = 10, the compass dominates) ψ̂ ≈ sin ψ. This is the paper's finding
//! (section III-C-3), reproduced on purpose.
//!
//! # Without PWM
//! A sample without `pwm_us` (or with a non-finite one) is propagated with
//! `u = 0`, i.e. every motor at PWM_0 (hover), and counted:
//! [`LinearKf::samples_without_pwm`], [`LinearKf::last_pwm_missing`]. The rate
//! states then follow the gyro as a random walk.
//!
//! # Noise covariances
//! `q_k` are per-step variances at [`Params::reference_dt`] (0.01 s; docs/paper-gaps.md's
//! 100 Hz, as the paper gives no rate) and scale as `q_k dt/reference_dt`; `r_k`
//! are per-measurement variances. Measurements are fused as scalar updates in
//! Joseph form (exactly the batch update: the model is linear and R diagonal),
//! each skipped when its sensor is invalid (the gyro too: here it is a
//! measurement, so a bad gyro only skips its three rows).
//!
//! # Example
//! ```
//! use hoverlab_flight::estimators::linear_kf::{LinearKf, Params};
//! use hoverlab_flight::{AttitudeEstimator, ImuSample, MagReading};
//! use nalgebra::Vector3;
//!
//! let p = Params::<f64>::default();
//! let mut kf = LinearKf::new(p);
//! let s = ImuSample::new(0.01, Vector3::zeros(), Vector3::new(0.0, 0.0, -9.81))
//!     .with_mag(MagReading::Compass2 { x: 1.0, y: 0.0 })
//!     .with_pwm_us(p.pwm0_us);
//! for _ in 0..100 { kf.update(&s); }
//! assert!(kf.estimate().q_body_to_world.angle() < 1e-9);
//! assert_eq!(kf.samples_without_pwm(), 0);
//! ```

use super::common::HEADING_OBSERVABLE_TIMEOUT;
use super::kalman::{predict_covariance, scalar_update, symmetrize};
use crate::attitude::{euler_from_quaternion, quaternion_from_euler, wrap_pi};
use crate::estimators::{AttitudeEstimator, FilterKind};
use crate::types::{
    AttitudeCovariance, AttitudeEstimate, EstimateFlags, Euler, Float, Health, ImuSample, MagReading, c, usable_vector,
};
use nalgebra::{Matrix6, Matrix6x4, RowVector6, UnitQuaternion, Vector3, Vector4, Vector6};

/// Index of each state.
pub mod idx {
    /// body roll rate P (rad/s)
    pub const P: usize = 0;
    /// body pitch rate Q (rad/s)
    pub const Q: usize = 1;
    /// body yaw rate R (rad/s)
    pub const R: usize = 2;
    /// roll φ (rad)
    pub const ROLL: usize = 3;
    /// pitch θ (rad)
    pub const PITCH: usize = 4;
    /// yaw ψ (rad, not wrapped: a linear state)
    pub const YAW: usize = 5;
}

/// Index of each output (row of C, D; entry of R_k): the paper's measurement vector, eq. (21).
pub use super::kalman::paper_output as out;

/// User tuning of [`LinearKf`]. `Default` = the paper's eq. (13) and (21).
/// Matrices are row-major (`a[i][j]` = row i, column j), laid out like the paper.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
#[cfg_attr(feature = "serde", serde(bound(deserialize = "T: Float + serde::Deserialize<'de>")))]
pub struct Params<T> {
    /// Continuous state matrix A (1/s), states `[P, Q, R, φ, θ, ψ]`.
    pub a: [[T; 6]; 6],
    /// Continuous input matrix B ((rad/s²)/µs), inputs PWM − PWM_0 of motors 1–4. Paper (13b) rows 4–6.
    pub b: [[T; 4]; 6],
    /// Output matrix C, outputs `[ā_x (m/s²), ā_y (m/s²), ḡ_x, ḡ_y, ḡ_z (rad/s), N̄_y (–)]`.
    pub c: [[T; 6]; 6],
    /// Feed-through D ((m/s²)/µs on the accelerometer rows). Paper (13d).
    pub d: [[T; 4]; 6],
    /// Operating point PWM_0 of motors 1–4 (µs). Paper Table II: 1254.2, 1250.0, 1265.9, 1322.9.
    pub pwm0_us: [T; 4],
    /// Q_k of eq. (21): per-step process variance at `reference_dt` of `[P, Q, R]` ((rad/s)²) and
    /// `[φ, θ, ψ]` (rad²). Default `[.001, .001, 1, .001, .001, 10]`.
    pub q_k: [T; 6],
    /// R_k of eq. (21): variance of each output (units of the output, squared).
    /// Default `[0.09325, 0.08853, 0.245, 0.3012, 0.1961, 0.295]`.
    pub r_k: [T; 6],
    /// P0 of eq. (21), diagonal (state units squared). Default ones (`eye(6)`).
    pub p0: [T; 6],
    /// The sample time `q_k` refer to (s). Default 0.01.
    pub reference_dt: T,
}

impl<T: Float> Default for Params<T> {
    #[rustfmt::skip]
    fn default() -> Self {
        let g0 = 9.81;
        let a = [
            // P    Q    R    φ    θ    ψ
            [0.0, 0.0, 0.0, 0.0, 0.0, 0.0], // Ṗ
            [0.0, 0.0, 0.0, 0.0, 0.0, 0.0], // Q̇
            [0.0, 0.0, 0.0, 0.0, 0.0, 0.0], // Ṙ
            [1.0, 0.0, 0.0, 0.0, 0.0, 0.0], // φ̇
            [0.0, 1.0, 0.0, 0.0, 0.0, 0.0], // θ̇
            [0.0, 0.0, 1.0, 0.0, 0.0, 0.0], // ψ̇
        ];
        let b = [
            // M1       M2       M3       M4
            [0.0,     1.0851,  0.0,    -1.0743], // Ṗ
            [1.0742,  0.0,    -1.4713,  0.0   ], // Q̇
            [0.0483, -0.0488,  0.0661, -0.0483], // Ṙ
            [0.0,     0.0,     0.0,     0.0   ],
            [0.0,     0.0,     0.0,     0.0   ],
            [0.0,     0.0,     0.0,     0.0   ],
        ];
        let cm = [
            // P    Q    R    φ    θ    ψ
            [0.0, 0.0, 0.0, 0.0, g0,  0.0], // ā_x = g0 θ   (specific force)
            [0.0, 0.0, 0.0, -g0, 0.0, 0.0], // ā_y = −g0 φ
            [1.0, 0.0, 0.0, 0.0, 0.0, 0.0], // ḡ_x = P
            [0.0, 1.0, 0.0, 0.0, 0.0, 0.0], // ḡ_y = Q
            [0.0, 0.0, 1.0, 0.0, 0.0, 0.0], // ḡ_z = R
            [0.0, 0.0, 0.0, 0.0, 0.0, -1.0], // N̄_y = −ψ
        ];
        let d = [
            [-0.0559, 0.0,    0.0765,  0.0   ],
            [0.0,     0.0564, 0.0,    -0.0559],
            [0.0,     0.0,    0.0,     0.0   ],
            [0.0,     0.0,    0.0,     0.0   ],
            [0.0,     0.0,    0.0,     0.0   ],
            [0.0,     0.0,    0.0,     0.0   ],
        ];
        Self {
            a: a.map(|r| r.map(c)),
            b: b.map(|r| r.map(c)),
            c: cm.map(|r| r.map(c)),
            d: d.map(|r| r.map(c)),
            pwm0_us: [1254.2, 1250.0, 1265.9, 1322.9].map(c),
            q_k: [0.001, 0.001, 1.0, 0.001, 0.001, 10.0].map(c),
            r_k: [0.09325, 0.08853, 0.245, 0.3012, 0.1961, 0.295].map(c),
            p0: [T::one(); 6],
            reference_dt: c(0.01),
        }
    }
}

/// Derived once from [`Params`] (and re-derived when dt changes).
#[derive(Clone, Copy, Debug, PartialEq)]
struct Coefficients<T: Float> {
    a: Matrix6<T>,
    b: Matrix6x4<T>,
    c: Matrix6<T>,
    d: Matrix6x4<T>,
    pwm0: Vector4<T>,
    /// process variance per second
    q_rate: Vector6<T>,
    r: Vector6<T>,
    p0: Matrix6<T>,
    /// the dt of `ad`, `bd`
    dt: T,
    ad: Matrix6<T>,
    bd: Matrix6x4<T>,
}

fn mat6<T: Float>(m: &[[T; 6]; 6]) -> Matrix6<T> {
    Matrix6::from_fn(|i, j| m[i][j])
}
fn mat64<T: Float>(m: &[[T; 4]; 6]) -> Matrix6x4<T> {
    Matrix6x4::from_fn(|i, j| m[i][j])
}

impl<T: Float> Coefficients<T> {
    fn new(p: &Params<T>) -> Self {
        let inv = T::one() / p.reference_dt;
        Self {
            a: mat6(&p.a),
            b: mat64(&p.b),
            c: mat6(&p.c),
            d: mat64(&p.d),
            pwm0: Vector4::from(p.pwm0_us),
            q_rate: Vector6::from(p.q_k) * inv,
            r: Vector6::from(p.r_k),
            p0: Matrix6::from_diagonal(&Vector6::from(p.p0)),
            dt: T::zero(),
            ad: Matrix6::identity(),
            bd: Matrix6x4::zeros(),
        }
    }

    fn discretize(&mut self, dt: T) {
        if self.dt == dt {
            return;
        }
        let a2 = self.a * self.a;
        let half = c::<T>(0.5);
        self.ad = Matrix6::identity() + self.a * dt + a2 * (dt * dt * half);
        let s = Matrix6::identity() * dt + self.a * (dt * dt * half) + a2 * (dt * dt * dt / c::<T>(6.0));
        self.bd = s * self.b;
        self.dt = dt;
    }
}

/// Everything that evolves.
#[derive(Clone, Copy, Debug, PartialEq)]
struct State<T: Float> {
    x: Vector6<T>,
    p: Matrix6<T>,
    /// fixed gyro bias from `initialize`, subtracted from the gyro outputs (rad/s)
    gyro_bias: Vector3<T>,
    since_mag: T,
    without_pwm: u32,
    last_pwm_missing: bool,
    flags: EstimateFlags,
    health: Health,
}

/// The paper's linear Kalman filter (see the module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct LinearKf<T: Float> {
    params: Params<T>,
    coef: Coefficients<T>,
    state: State<T>,
}

impl<T: Float> LinearKf<T> {
    /// A filter with these parameters, at rest at the identity attitude.
    pub fn new(params: Params<T>) -> Self {
        let coef = Coefficients::new(&params);
        Self {
            params,
            state: Self::initial_state(&coef),
            coef,
        }
    }
    /// The parameters.
    pub fn params(&self) -> &Params<T> {
        &self.params
    }
    /// The state `[P, Q, R, φ, θ, ψ]` (see [`idx`]).
    pub fn state_vector(&self) -> Vector6<T> {
        self.state.x
    }
    /// The covariance P.
    pub fn covariance(&self) -> Matrix6<T> {
        self.state.p
    }
    /// Samples since the last reset that had no (finite) PWM and were propagated at PWM_0.
    pub fn samples_without_pwm(&self) -> u32 {
        self.state.without_pwm
    }
    /// Whether the last sample had no (finite) PWM.
    pub fn last_pwm_missing(&self) -> bool {
        self.state.last_pwm_missing
    }
    /// The discrete `(Ad, Bd)` at sample time `dt` (s).
    pub fn discrete_model(&self, dt: T) -> (Matrix6<T>, Matrix6x4<T>) {
        let mut coef = self.coef;
        coef.discretize(dt);
        (coef.ad, coef.bd)
    }

    fn initial_state(coef: &Coefficients<T>) -> State<T> {
        State {
            x: Vector6::zeros(),
            p: coef.p0,
            gyro_bias: Vector3::zeros(),
            since_mag: T::max_value().unwrap_or_else(|| c(1e30)),
            without_pwm: 0,
            last_pwm_missing: false,
            flags: EstimateFlags::default(),
            health: Health::default(),
        }
    }

    fn fuse(&mut self, row: usize, z: T, u: &Vector4<T>) {
        let h: RowVector6<T> = self.coef.c.row(row).into_owned();
        let predicted = (h * self.state.x)[0] + (self.coef.d.row(row) * u)[0];
        scalar_update(
            &mut self.state.x,
            &mut self.state.p,
            &h,
            z - predicted,
            self.coef.r[row],
        );
    }
}

/// The compass output `N̄_y` (unit field) of a magnetic reading, if usable.
fn compass_y<T: Float>(mag: &MagReading<T>) -> Result<T, bool> {
    let (x, y) = match *mag {
        MagReading::None => return Err(false),
        MagReading::Compass2 { x, y } => (x, y),
        MagReading::Mag3(m) => {
            if !usable_vector(&m) {
                return Err(true);
            }
            (m.x, m.y)
        }
    };
    let n = (x * x + y * y).sqrt();
    if x.is_finite() && y.is_finite() && n > c::<T>(1e-10) {
        Ok(y / n)
    } else {
        Err(true)
    }
}

impl<T: Float> AttitudeEstimator<T> for LinearKf<T> {
    fn name(&self) -> &'static str {
        FilterKind::LinearKf.name()
    }

    fn update(&mut self, sample: &ImuSample<T>) -> AttitudeEstimate<T> {
        self.state.flags = EstimateFlags::default();
        let dt = sample.dt;
        if !(dt.is_finite() && dt > T::zero()) {
            // no time base: hold the state (counted with the gyro, which shares the sample clock)
            self.state.flags.gyr_rejected = true;
            self.state.flags.acc_rejected = true;
            self.state.flags.mag_rejected = true;
            self.state.health.skipped_gyr += 1;
            return self.estimate();
        }
        let u = match sample.pwm_us {
            Some(pwm) if pwm.iter().all(|v| v.is_finite()) => {
                self.state.last_pwm_missing = false;
                Vector4::from(pwm) - self.coef.pwm0
            }
            _ => {
                self.state.last_pwm_missing = true;
                self.state.without_pwm += 1;
                Vector4::zeros()
            }
        };
        // time update, eq. (20)
        self.coef.discretize(dt);
        let (ad, bd) = (self.coef.ad, self.coef.bd);
        let st = &mut self.state;
        st.x = ad * st.x + bd * u;
        let p = predict_covariance(&ad, &st.p, &(self.coef.q_rate * dt));
        st.p = symmetrize(&p);

        // measurement update
        if usable_vector(&sample.acc_body) {
            self.fuse(out::ACC_X, sample.acc_body.x, &u);
            self.fuse(out::ACC_Y, sample.acc_body.y, &u);
        } else {
            self.state.flags.acc_rejected = true;
            self.state.health.skipped_acc += 1;
        }
        if sample.gyr_body.iter().all(|v| v.is_finite()) {
            let g = sample.gyr_body - self.state.gyro_bias;
            self.fuse(out::GYR_X, g.x, &u);
            self.fuse(out::GYR_Y, g.y, &u);
            self.fuse(out::GYR_Z, g.z, &u);
        } else {
            self.state.flags.gyr_rejected = true;
            self.state.health.skipped_gyr += 1;
        }
        match compass_y(&sample.mag) {
            Ok(ny) => {
                self.fuse(out::COMPASS_Y, ny, &u);
                self.state.since_mag = T::zero();
            }
            Err(invalid) => {
                self.state.flags.mag_rejected = true;
                if invalid {
                    self.state.health.skipped_mag += 1;
                }
                self.state.since_mag += dt;
            }
        }
        self.estimate()
    }

    fn estimate(&self) -> AttitudeEstimate<T> {
        let x = &self.state.x;
        let euler = Euler {
            roll: x[idx::ROLL],
            pitch: x[idx::PITCH],
            yaw: wrap_pi(x[idx::YAW]),
        };
        let p = &self.state.p;
        let std = Vector3::new(p[(3, 3)], p[(4, 4)], p[(5, 5)]).map(|v| v.max(T::zero()).sqrt());
        AttitudeEstimate {
            q_body_to_world: quaternion_from_euler(&euler),
            euler_states: Some(euler),
            gyro_bias: None,
            attitude_std: Some(std),
            rates_body: Some(Vector3::new(x[idx::P], x[idx::Q], x[idx::R])),
            heading_observable: self.state.since_mag <= c(HEADING_OBSERVABLE_TIMEOUT),
            flags: self.state.flags,
        }
    }

    /// Sets φ, θ, ψ from `q`, the rates to zero, P to P0, and a fixed gyro
    /// bias subtracted from the gyro outputs.
    fn initialize(&mut self, q_body_to_world: UnitQuaternion<T>, gyro_bias: Vector3<T>) {
        let e = euler_from_quaternion(&q_body_to_world);
        self.state.x = Vector6::new(T::zero(), T::zero(), T::zero(), e.roll, e.pitch, e.yaw);
        self.state.p = self.coef.p0;
        self.state.gyro_bias = gyro_bias;
    }

    fn reset(&mut self) {
        self.coef = Coefficients::new(&self.params);
        self.state = Self::initial_state(&self.coef);
    }

    fn attitude_covariance(&self) -> Option<AttitudeCovariance<T>> {
        Some(AttitudeCovariance::EulerZyx(
            self.state.p.fixed_view::<3, 3>(idx::ROLL, idx::ROLL).into_owned(),
        ))
    }
    fn health(&self) -> Health {
        self.state.health
    }
}
