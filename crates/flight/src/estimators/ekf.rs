//! `ekf` and `ekf-bias`: the paper's extended Kalman filter on Euler angles,
//! eq. (22)–(23), with the gyro as input (after its reference \[9\]).
//!
//! # Model
//! State `x = [φ, θ, ψ]` (`ekf`) or `[φ, θ, ψ, b_x, b_y, b_z]` (`ekf-bias`,
//! gyro biases as random-walk states). Input: the gyro `ω` (rad/s). The paper
//! writes eq. (22) as `Ẋ = 0·X + I·U`; the input matrix is really the Euler
//! kinematics T(Φ) of eq. (6), so the continuous model is
//!
//! ```text
//! Φ̇ = T(Φ) (ω − b),   ḃ = 0 (+ noise)
//! ```
//!
//! discretized by one Euler step, `Φ⁺ = Φ + T(Φ)(ω − b) dt` ([`predict_state`]),
//! Jacobian `F = ∂Φ⁺/∂(Φ, b)` ([`prediction_jacobian`]). Near θ = ±90°, where
//! T(Φ) is singular, cos θ is clamped ([`euler_kinematics`]) and
//! [`EstimateFlags::gimbal_clamped`] is raised; should θ step beyond ±90° the
//! state is mapped to the equivalent Euler triple `(φ+π, ±π−θ, ψ+π)` (and the
//! covariance by `J P Jᵀ`, `J = diag(1, −1, 1, …)`), so θ stays in [−90°, 90°].
//!
//! # Measurement vector (and how eq. (23)'s six R_k entries map onto it)
//! The paper's R_k has six entries, in the order of the linear KF's outputs
//! (eq. 21: `ā_x, ā_y, ḡ_x, ḡ_y, ḡ_z, N̄_y`): they are (close to) the sensor
//! noise PSDs of section II-C (0.0932, 0.0885 (m/s²)²/Hz; 0.245, 0.301, 0.196
//! (°/s)²/Hz). This filter measures:
//!
//! 1. the accelerometer, as gravity in the paper's sign scaled to g0:
//!    `z_acc = −g0 acc/|acc|`, model `h_acc(Φ) = g0 S e_D = g0 (−sin θ, sin φ cos θ, cos φ cos θ)`
//!    ([`acc_model`], Jacobian [`acc_jacobian`]). Variances `R[0]` (ā_x),
//!    `R[1]` (ā_y) in (m/s²)², and [`Params::acc_z_var`] for ā_z, which the
//!    paper's R lacks (default 0.0302, the paper's z-axis PSD, by the same rule
//!    as the other two). Normalizing to g0 keeps the paper's unit while making
//!    the update insensitive to the magnitude of the specific force.
//! 2. the compass, as a heading `z_ψ = ψ_m` (tilt-compensated with the prior
//!    φ, θ, see [`crate::calibration::horizontal_north_body`]; works for the
//!    2-axis compass of the paper and a 3-axis magnetometer alike), model
//!    `h_ψ = ψ`, innovation wrapped to (−π, π]. Variance `R[5]` in rad²: the
//!    paper's compass output is `N̄_y = −sin ψ`, whose variance near ψ = 0 is
//!    that of ψ, so `R[5]` is the heading variance there; the heading form keeps
//!    it at every ψ (no information lost at ψ = ±90°, where sin ψ is flat).
//!
//! The three gyro entries `R[2..5]` are **not used**: the gyro is this filter's
//! input, not a measurement; its noise is part of the process noise Q_k. They
//! are kept so that `r_k` reads as the paper prints it.
//!
//! The accelerometer's three components are fused as three scalar updates with
//! the innovation and Jacobian taken once at the prior (exactly the batch EKF
//! update, since R is diagonal), then the heading as one scalar update. Every
//! scalar update is in Joseph form, and P is re-symmetrized
//! ([`super::kalman::scalar_update`], shared with `linear-kf`).
//!
//! # Units of Q_k and R_k, and the sample time
//! The paper's values are per step at its (unstated) sample rate; docs/paper-gaps.md
//! fixes 100 Hz, so `q_k` is the per-step process variance at
//! [`Params::reference_dt`] = 0.01 s (rad² for the angles, (rad/s)² for the
//! biases), and a step of `dt` adds `q_k · dt / reference_dt` (a random walk:
//! variance grows linearly in time). `r_k` is the variance of one measurement
//! and does not depend on dt.
//!
//! # Magnetometer variants
//! [`MagReading::Compass2`](crate::MagReading::Compass2) (the paper's) and [`MagReading::Mag3`](crate::MagReading::Mag3) give the
//! heading measurement above; with [`MagReading::None`](crate::MagReading::None) the heading is
//! gyro-only and the estimate says `heading_observable = false` (no compass
//! fused for [`HEADING_OBSERVABLE_TIMEOUT`] seconds).
//!
//! # Example
//! ```
//! use hoverlab_flight::estimators::ekf::{Ekf, EkfBias, Params};
//! use hoverlab_flight::{AttitudeEstimator, ImuSample, MagReading};
//! use nalgebra::Vector3;
//!
//! let mut ekf = Ekf::new(Params::<f64>::paper());           // eq. (23); `Params::paper_feedback()` = eq. (26)
//! assert_eq!(ekf.name(), "ekf");
//! assert_eq!(EkfBias::<f64>::paper().name(), "ekf-bias");
//! let s = ImuSample::new(0.01, Vector3::zeros(), Vector3::new(0.0, 0.0, -9.81))
//!     .with_mag(MagReading::Compass2 { x: 1.0, y: 0.0 });
//! for _ in 0..100 { ekf.update(&s); }
//! let e = ekf.estimate();
//! assert!(e.euler().roll.abs() < 1e-9 && e.euler().pitch.abs() < 1e-9 && e.euler().yaw.abs() < 1e-9);
//! assert!(e.heading_observable);
//! ```

use crate::attitude::{euler_from_quaternion, euler_kinematics, quaternion_from_euler, wrap_pi};
use crate::calibration::{MagUnusable, down_from_acc, down_from_roll_pitch, heading_from_north, horizontal_north_body};
use crate::estimators::{AttitudeEstimator, FilterKind};
use crate::types::{
    AttitudeCovariance, AttitudeEstimate, EstimateFlags, Euler, Float, Health, ImuSample, c, usable_gyro_step,
};
use nalgebra::{Matrix6, RowVector6, UnitQuaternion, Vector3, Vector6};

pub use super::common::HEADING_OBSERVABLE_TIMEOUT;
pub use super::kalman::MIN_INNOVATION_VAR;
use super::kalman::{predict_covariance, scalar_update, symmetrize};

/// Index of each state in `x` (and of each row/column of P).
pub mod idx {
    /// roll φ (rad)
    pub const ROLL: usize = 0;
    /// pitch θ (rad)
    pub const PITCH: usize = 1;
    /// yaw ψ (rad)
    pub const YAW: usize = 2;
    /// gyro bias, body x (rad/s) — `ekf-bias` only
    pub const BIAS_X: usize = 3;
    /// gyro bias, body y (rad/s) — `ekf-bias` only
    pub const BIAS_Y: usize = 4;
    /// gyro bias, body z (rad/s) — `ekf-bias` only
    pub const BIAS_Z: usize = 5;
}

/// The prototype's gyro white-noise PSD per axis, motors on ((°/s)²/Hz; paper section II-C).
pub const PROTOTYPE_GYRO_PSD_DEG2_S2_HZ: [f64; 3] = [0.245, 0.301, 0.196];
/// (π/180)²: deg² → rad².
const DEG2_TO_RAD2: f64 = (core::f64::consts::PI / 180.0) * (core::f64::consts::PI / 180.0);

/// Index of each entry of the paper's six-entry R_k (eq. 21, 23): the linear KF's output
/// vector `[ā_x, ā_y, ḡ_x, ḡ_y, ḡ_z, N̄_y]`. This filter uses `ACC_X`, `ACC_Y` and `COMPASS_Y`
/// (as the heading variance); the gyro entries are not used (the gyro is its input).
pub use super::kalman::paper_output as r_idx;

/// User tuning of [`Ekf`] and [`EkfBias`]. `Default` = the paper's eq. (23); the bias fields
/// and [`Params::bias_filter_q_k`] are used by [`EkfBias`] only (the paper gives no tuning for
/// it: its angle Q follows from the prototype's gyro noise, its R and P0 are eq. (23)'s).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
#[cfg_attr(feature = "serde", serde(bound(deserialize = "T: Float + serde::Deserialize<'de>")))]
pub struct Params<T> {
    /// Q_k of eq. (23): per-step process variance of φ, θ, ψ at `reference_dt` (rad²), `ekf`.
    /// Default `[0.02, 0.02, 2]`.
    pub q_k: [T; 3],
    /// Per-step process variance of φ, θ, ψ at `reference_dt` (rad²) in `ekf-bias`. The paper
    /// tunes only the 3-state EKF (eq. 23); for the EKF with bias estimation it gives none, so
    /// the default follows from the prototype's gyro noise as the paper does for eq. (21)
    /// ("taken using the noise characteristics of the sensors"): the angle random walk of a
    /// white rate noise of PSD S over one step, `S · reference_dt`, with section II-C's
    /// S = 0.245, 0.301, 0.196 (°/s)²/Hz. Default `[7.46e-7, 9.17e-7, 5.97e-7]`.
    pub bias_filter_q_k: [T; 3],
    /// Per-step random-walk variance of each gyro bias at `reference_dt` ((rad/s)²), `ekf-bias`
    /// only (the paper gives none). Default 1e-8 (1e-4 rad/s per step).
    pub bias_q_k: T,
    /// R_k of eq. (23), the paper's six entries `[ā_x, ā_y, ḡ_x, ḡ_y, ḡ_z, N̄_y]`; see the module docs
    /// for the mapping: `[0]`, `[1]` in (m/s²)², `[5]` heading in rad², `[2..5]` unused.
    /// Default `[0.09325, 0.08853, 0.245, 0.3012, 0.1961, 0.295]`.
    pub r_k: [T; 6],
    /// Variance of ā_z ((m/s²)²), not in the paper. Default 0.0302 (the paper's z PSD, section II-C).
    pub acc_z_var: T,
    /// P0 of eq. (23): initial variance of φ, θ, ψ (rad²). Default 0 (`zeros(3)`).
    pub p0: [T; 3],
    /// Initial variance of each gyro bias ((rad/s)²), `ekf-bias` only. Default (1 °/s)² ≈ 3.05e-4.
    pub bias_p0: T,
    /// The sample time the per-step `q_k` refer to (s). Default 0.01 (docs/paper-gaps.md: 100 Hz).
    pub reference_dt: T,
    /// Gravity g0 (m/s²) that scales the accelerometer measurement. Default 9.81.
    pub gravity: T,
}

impl<T: Float> Default for Params<T> {
    fn default() -> Self {
        Self {
            q_k: [c(0.02), c(0.02), c(2.0)],
            bias_filter_q_k: PROTOTYPE_GYRO_PSD_DEG2_S2_HZ.map(|s| c(s * DEG2_TO_RAD2 * 0.01)),
            bias_q_k: c(1e-8),
            r_k: [c(0.09325), c(0.08853), c(0.245), c(0.3012), c(0.1961), c(0.295)],
            acc_z_var: c(0.0302),
            p0: [T::zero(); 3],
            bias_p0: c((1.0f64.to_radians()) * (1.0f64.to_radians())),
            reference_dt: c(0.01),
            gravity: c(9.81),
        }
    }
}

impl<T: Float> Params<T> {
    /// The paper's eq. (23) tuning (= `Default`).
    pub fn paper() -> Self {
        Self::default()
    }
    /// The paper's re-tuning for estimation feedback, eq. (26):
    /// `Q_k = diag(.05, .05, .1)`, `R_k = diag(.2, .2, .05, .05, .1, .01)` (for both filters).
    pub fn paper_feedback() -> Self {
        Self {
            q_k: [c(0.05), c(0.05), c(0.1)],
            bias_filter_q_k: [c(0.05), c(0.05), c(0.1)],
            r_k: [c(0.2), c(0.2), c(0.05), c(0.05), c(0.1), c(0.01)],
            ..Self::default()
        }
    }
    /// A tuning from the sensors' white-noise levels at sample time `dt` (s) (not the paper's):
    /// gyro noise σ (rad/s per sample) → angle process variance `(σ_g dt)²` per step;
    /// accelerometer σ (m/s² per axis) → `R[0]`, `R[1]`, ā_z; heading σ (rad) → `R[5]`;
    /// bias random walk σ (rad/s per step); P0 of the angles (rad²).
    pub fn from_sensor_noise(
        dt: T,
        gyro_noise_std: T,
        acc_noise_std: T,
        heading_noise_std: T,
        bias_walk_std: T,
        angle_p0: T,
    ) -> Self {
        let qa = (gyro_noise_std * dt) * (gyro_noise_std * dt);
        let ra = acc_noise_std * acc_noise_std;
        let d = Self::default();
        Self {
            q_k: [qa; 3],
            bias_filter_q_k: [qa; 3],
            bias_q_k: bias_walk_std * bias_walk_std,
            r_k: [
                ra,
                ra,
                d.r_k[2],
                d.r_k[3],
                d.r_k[4],
                heading_noise_std * heading_noise_std,
            ],
            acc_z_var: ra,
            p0: [angle_p0; 3],
            reference_dt: dt,
            ..d
        }
    }
}

/// One Euler step of `Φ̇ = T(Φ)(ω − b)` (paper eq. 6, 22); the bias is unchanged.
/// Returns the new state (not wrapped) and whether T(Φ) was clamped.
pub fn predict_state<T: Float>(x: &Vector6<T>, gyr_body: &Vector3<T>, dt: T) -> (Vector6<T>, bool) {
    let (t, clamped) = euler_kinematics(x[idx::ROLL], x[idx::PITCH]);
    let rate = gyr_body - x.fixed_rows::<3>(idx::BIAS_X);
    let d = t * rate * dt;
    let mut out = *x;
    out[idx::ROLL] += d.x;
    out[idx::PITCH] += d.y;
    out[idx::YAW] += d.z;
    (out, clamped)
}

/// Jacobian of [`predict_state`] with respect to `[φ, θ, ψ, b]`, written by hand:
///
/// ```text
/// with u = ω − b, s = sin φ u_y + cos φ u_z, k = cos φ u_y − sin φ u_z:
/// ∂Φ̇/∂φ = (tan θ k,  −s,  k / cos θ)
/// ∂Φ̇/∂θ = (s / cos²θ,  0,  s sin θ / cos²θ)
/// ∂Φ̇/∂ψ = 0,          ∂Φ̇/∂b = −T(Φ)
/// F = I + dt ∂Φ̇/∂(Φ, b)   (bias rows: identity)
/// ```
/// With the same clamped cos θ as [`euler_kinematics`].
pub fn prediction_jacobian<T: Float>(x: &Vector6<T>, gyr_body: &Vector3<T>, dt: T) -> Matrix6<T> {
    let (sf, cf) = x[idx::ROLL].sin_cos();
    let (t, _) = euler_kinematics(x[idx::ROLL], x[idx::PITCH]);
    let st = x[idx::PITCH].sin();
    // T(Φ)[2][2] = cos φ / cos θ carries the clamped cos θ
    let ct = clamped_cos(x[idx::PITCH]);
    let u = gyr_body - x.fixed_rows::<3>(idx::BIAS_X);
    let s = sf * u.y + cf * u.z;
    let k = cf * u.y - sf * u.z;
    let tt = st / ct;
    let ct2 = ct * ct;
    let mut f = Matrix6::identity();
    f[(idx::ROLL, idx::ROLL)] += dt * tt * k;
    f[(idx::PITCH, idx::ROLL)] += dt * (-s);
    f[(idx::YAW, idx::ROLL)] += dt * k / ct;
    f[(idx::ROLL, idx::PITCH)] += dt * s / ct2;
    f[(idx::YAW, idx::PITCH)] += dt * s * st / ct2;
    f.fixed_view_mut::<3, 3>(0, idx::BIAS_X).copy_from(&(-t * dt));
    f
}

fn clamped_cos<T: Float>(pitch: T) -> T {
    let ct = pitch.cos();
    let min = c::<T>(crate::attitude::GIMBAL_COS_MIN);
    if ct.abs() < min {
        if ct >= T::zero() { min } else { -min }
    } else {
        ct
    }
}

/// The accelerometer model in the paper's sign, scaled to `gravity`:
/// `h(Φ) = g0 (−sin θ, sin φ cos θ, cos φ cos θ)` (paper eq. 8 without motion, `ā = S g`).
pub fn acc_model<T: Float>(x: &Vector6<T>, gravity: T) -> Vector3<T> {
    down_from_roll_pitch(x[idx::ROLL], x[idx::PITCH]) * gravity
}

/// Jacobian of [`acc_model`] with respect to `[φ, θ, ψ, b]`, written by hand:
///
/// ```text
/// ∂h/∂φ = g0 (0, cos φ cos θ, −sin φ cos θ)
/// ∂h/∂θ = g0 (−cos θ, −sin φ sin θ, −cos φ sin θ)
/// ∂h/∂ψ = ∂h/∂b = 0
/// ```
#[rustfmt::skip]
pub fn acc_jacobian<T: Float>(x: &Vector6<T>, gravity: T) -> nalgebra::Matrix3x6<T> {
    let (sf, cf) = x[idx::ROLL].sin_cos();
    let (st, ct) = x[idx::PITCH].sin_cos();
    let g = gravity;
    let z = T::zero();
    nalgebra::Matrix3x6::new(
        z,           -g * ct,       z, z, z, z,
        g * cf * ct, -g * sf * st,  z, z, z, z,
        -g * sf * ct, -g * cf * st, z, z, z, z,
    )
}

/// Derived once from [`Params`].
#[derive(Clone, Copy, Debug, PartialEq)]
struct Coefficients<T: Float> {
    /// process variance per second (rad²/s, (rad/s)²/s)
    q_rate: Vector6<T>,
    /// accelerometer variances ((m/s²)²)
    r_acc: Vector3<T>,
    /// heading variance (rad²)
    r_heading: T,
    p0: Matrix6<T>,
}

impl<T: Float> Coefficients<T> {
    fn new(p: &Params<T>, bias: bool) -> Self {
        let inv = T::one() / p.reference_dt;
        let (qb, pb) = if bias {
            (p.bias_q_k * inv, p.bias_p0)
        } else {
            (T::zero(), T::zero())
        };
        let q = if bias { p.bias_filter_q_k } else { p.q_k };
        let q_rate = Vector6::new(q[0] * inv, q[1] * inv, q[2] * inv, qb, qb, qb);
        let p0 = Matrix6::from_diagonal(&Vector6::new(p.p0[0], p.p0[1], p.p0[2], pb, pb, pb));
        Self {
            q_rate,
            r_acc: Vector3::new(p.r_k[r_idx::ACC_X], p.r_k[r_idx::ACC_Y], p.acc_z_var),
            r_heading: p.r_k[r_idx::COMPASS_Y],
            p0,
        }
    }
}

/// Everything that evolves.
#[derive(Clone, Copy, Debug, PartialEq)]
struct State<T: Float> {
    /// `[φ, θ, ψ, b_x, b_y, b_z]`; for `ekf` the bias is the fixed one from `initialize`.
    x: Vector6<T>,
    p: Matrix6<T>,
    /// time since the last fused compass reading (s); infinite before the first
    since_mag: T,
    flags: EstimateFlags,
    health: Health,
}

/// The paper's EKF, eq. (22)–(23); `BIAS` adds the gyro biases as states.
/// Use the aliases [`Ekf`] (`ekf`) and [`EkfBias`] (`ekf-bias`).
#[derive(Clone, Debug, PartialEq)]
pub struct EkfFilter<T: Float, const BIAS: bool> {
    params: Params<T>,
    coef: Coefficients<T>,
    state: State<T>,
}

/// `ekf`: states φ, θ, ψ; a gyro bias given to `initialize` is a fixed correction.
pub type Ekf<T> = EkfFilter<T, false>;
/// `ekf-bias`: states φ, θ, ψ and the three gyro biases.
pub type EkfBias<T> = EkfFilter<T, true>;

impl<T: Float, const BIAS: bool> EkfFilter<T, BIAS> {
    /// A filter with these parameters, at the identity attitude.
    pub fn new(params: Params<T>) -> Self {
        let coef = Coefficients::new(&params, BIAS);
        Self {
            params,
            coef,
            state: Self::initial_state(&coef),
        }
    }
    /// With the paper's eq. (23) tuning.
    pub fn paper() -> Self {
        Self::new(Params::paper())
    }
    /// With the paper's eq. (26) tuning (estimation feedback).
    pub fn paper_feedback() -> Self {
        Self::new(Params::paper_feedback())
    }
    /// The parameters.
    pub fn params(&self) -> &Params<T> {
        &self.params
    }
    /// Which of the two filters this is.
    pub fn kind(&self) -> FilterKind {
        if BIAS { FilterKind::EkfBias } else { FilterKind::Ekf }
    }
    /// The state `[φ, θ, ψ, b]` (see [`idx`]).
    pub fn state_vector(&self) -> Vector6<T> {
        self.state.x
    }
    /// The covariance P (6×6; the bias block is 0 for `ekf`).
    pub fn covariance(&self) -> Matrix6<T> {
        self.state.p
    }

    fn initial_state(coef: &Coefficients<T>) -> State<T> {
        State {
            x: Vector6::zeros(),
            p: coef.p0,
            since_mag: T::max_value().unwrap_or_else(|| c(1e30)),
            flags: EstimateFlags::default(),
            health: Health::default(),
        }
    }

    fn propagate(&mut self, gyr: &Vector3<T>, dt: T) {
        let st = &mut self.state;
        let f = prediction_jacobian(&st.x, gyr, dt);
        let (mut x, clamped) = predict_state(&st.x, gyr, dt);
        if clamped {
            st.flags.gimbal_clamped = true;
            st.health.gimbal_clamps += 1;
        }
        let mut p = predict_covariance(&f, &st.p, &(self.coef.q_rate * dt));
        // keep θ in [−π/2, π/2]: (φ, θ, ψ) ≡ (φ + π, ±π − θ, ψ + π)
        let half_pi = T::frac_pi_2();
        if x[idx::PITCH].abs() > half_pi {
            let pi = T::pi();
            x[idx::PITCH] = if x[idx::PITCH] > T::zero() {
                pi - x[idx::PITCH]
            } else {
                -pi - x[idx::PITCH]
            };
            x[idx::ROLL] += pi;
            x[idx::YAW] += pi;
            let mut j = Matrix6::identity();
            j[(idx::PITCH, idx::PITCH)] = -T::one();
            p = j * p * j;
        }
        x[idx::ROLL] = wrap_pi(x[idx::ROLL]);
        x[idx::YAW] = wrap_pi(x[idx::YAW]);
        st.x = x;
        st.p = symmetrize(&p);
    }

    fn fuse_acc(&mut self, acc: &Vector3<T>) {
        let Some(down) = down_from_acc(acc) else {
            self.state.flags.acc_rejected = true;
            self.state.health.skipped_acc += 1;
            return;
        };
        let g = self.params.gravity;
        let x_prior = self.state.x;
        let z = down * g;
        let innovation = z - acc_model(&x_prior, g);
        let h = acc_jacobian(&x_prior, g);
        for i in 0..3 {
            let row = h.row(i).into_owned();
            let dx = self.state.x - x_prior;
            let y = innovation[i] - (row * dx)[0];
            scalar_update(&mut self.state.x, &mut self.state.p, &row, y, self.coef.r_acc[i]);
        }
        self.state.x[idx::ROLL] = wrap_pi(self.state.x[idx::ROLL]);
        self.state.x[idx::YAW] = wrap_pi(self.state.x[idx::YAW]);
    }

    fn fuse_heading(&mut self, sample: &ImuSample<T>, dt: T) {
        let (roll, pitch) = (self.state.x[idx::ROLL], self.state.x[idx::PITCH]);
        let down = down_from_roll_pitch(roll, pitch);
        match horizontal_north_body(&sample.mag, &down) {
            Ok(north) => {
                let psi_m = heading_from_north(&north, roll, pitch);
                let y = wrap_pi(psi_m - self.state.x[idx::YAW]);
                let mut row = RowVector6::zeros();
                row[idx::YAW] = T::one();
                scalar_update(&mut self.state.x, &mut self.state.p, &row, y, self.coef.r_heading);
                self.state.x[idx::ROLL] = wrap_pi(self.state.x[idx::ROLL]);
                self.state.x[idx::YAW] = wrap_pi(self.state.x[idx::YAW]);
                self.state.since_mag = T::zero();
            }
            Err(why) => {
                self.state.flags.mag_rejected = true;
                match why {
                    MagUnusable::Absent => {}
                    MagUnusable::Invalid => self.state.health.skipped_mag += 1,
                    MagUnusable::Degenerate => self.state.health.gated_mag += 1,
                }
                self.state.since_mag += dt;
            }
        }
    }
}

impl<T: Float, const BIAS: bool> AttitudeEstimator<T> for EkfFilter<T, BIAS> {
    fn name(&self) -> &'static str {
        self.kind().name()
    }

    fn update(&mut self, sample: &ImuSample<T>) -> AttitudeEstimate<T> {
        self.state.flags = EstimateFlags::default();
        let dt = sample.dt;
        let gyr_ok = usable_gyro_step(sample);
        if !gyr_ok {
            // a bad gyro (or dt) holds the state: no propagation and no fusion this step
            self.state.flags.gyr_rejected = true;
            self.state.flags.acc_rejected = true;
            self.state.flags.mag_rejected = true;
            self.state.health.skipped_gyr += 1;
            return self.estimate();
        }
        self.propagate(&sample.gyr_body, dt);
        self.fuse_acc(&sample.acc_body);
        self.fuse_heading(sample, dt);
        self.estimate()
    }

    fn estimate(&self) -> AttitudeEstimate<T> {
        let x = &self.state.x;
        let euler = Euler {
            roll: x[idx::ROLL],
            pitch: x[idx::PITCH],
            yaw: x[idx::YAW],
        };
        let p = &self.state.p;
        let std = Vector3::new(p[(0, 0)], p[(1, 1)], p[(2, 2)]).map(|v| v.max(T::zero()).sqrt());
        AttitudeEstimate {
            q_body_to_world: quaternion_from_euler(&euler),
            euler_states: Some(euler),
            gyro_bias: if BIAS {
                Some(x.fixed_rows::<3>(idx::BIAS_X).into_owned())
            } else {
                None
            },
            attitude_std: Some(std),
            rates_body: None,
            heading_observable: self.state.since_mag <= c(HEADING_OBSERVABLE_TIMEOUT),
            flags: self.state.flags,
        }
    }

    /// Sets φ, θ, ψ from `q` and the bias (the state for `ekf-bias`, a fixed
    /// correction for `ekf`, the paper's initialization routine); P back to P0.
    fn initialize(&mut self, q_body_to_world: UnitQuaternion<T>, gyro_bias: Vector3<T>) {
        let e = euler_from_quaternion(&q_body_to_world);
        let x = &mut self.state.x;
        x[idx::ROLL] = e.roll;
        x[idx::PITCH] = e.pitch;
        x[idx::YAW] = e.yaw;
        x.fixed_rows_mut::<3>(idx::BIAS_X).copy_from(&gyro_bias);
        self.state.p = self.coef.p0;
    }

    fn reset(&mut self) {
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
