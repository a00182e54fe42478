//! `dcm-complementary`: the paper's first complementary filter, eq. (15)–(18),
//! after Premerlani's DCM (paper ref. \[7\]).
//!
//! # The two attitudes
//! - **Sensor attitude** `X_acc`: the compass gives the first column of `S`
//!   (north in the body frame), the accelerometer the third (down; the paper's
//!   `ā = S g`, i.e. `−acc/|acc|` of the specific force), the second is their
//!   cross product, renormalized ([`crate::calibration::attitude_from_vectors`]:
//!   the accelerometer column is kept, the compass only sets the heading).
//!   Without a usable compass it gives φ and θ only.
//! - **Gyro attitude** `X_gyro/s`: eq. (17)–(18) integrate the gyro into a
//!   rotation matrix, renormalized every step (Premerlani: the orthogonality
//!   error of the first two columns is split between them, the third is their
//!   cross product, each column normalized). The paper prints eq. (18) as
//!   `S_t = (I + T Ω×) S_{t−T}`, which for `S` world-to-body has the wrong sign
//!   (`Ṡ = −Ω× S`); the correct DCM update, used here, is on `R = Sᵀ`
//!   body-to-world: `R_t = R_{t−T} (I + T Ω×)` (equivalently `S_t = (I − T Ω×) S_{t−T}`).
//!
//! Both are read as Euler angles by eq. (16).
//!
//! # The filters (eq. 15)
//! `X̂ = T(s) X_acc + S(s) X_gyro/s` with `T(s) = 1/(τs + 1)`, `S(s) = τs/(τs + 1)`,
//! `T + S = 1`, τ = 0.8 s (cut-off 1/0.8 rad/s). Applied per Euler angle. The
//! discrete low-pass is the exact (zero-order-hold) one,
//! `y ← y + α (u − y)`, `α = 1 − exp(−dt/τ)`, and the high-pass is `1 −` the same
//! low-pass, so `T(z) + S(z) = 1` holds exactly in discrete time too. By
//! linearity, `LP(X_acc) + (1 − LP)(X_gyro) = X_gyro + LP(X_acc − X_gyro)`,
//! which is the form computed: one low-pass state per angle on the
//! *difference* between the two attitudes.
//!
//! # Angle wrap (the paper's ψ atan discontinuity)
//! The paper observes that the atan of eq. (16) jumps at ψ = ±180° and spoils
//! this filter. Filtering the difference removes the problem: the low-pass
//! input is unwrapped relative to the low-pass state, `u = y + wrap(X_acc − X_gyro − y)`,
//! so a jump of 2π in either attitude never enters the filter, and only the
//! output is wrapped to (−π, π]. Neither attitude's angle grows without bound,
//! so f32 keeps its precision over any number of turns. (Near θ = ±90° the
//! Euler angles themselves are ill-defined, as for every Euler filter.)
//!
//! # Example
//! ```
//! use hoverlab_flight::estimators::dcm_complementary::{DcmComplementary, Params};
//! use hoverlab_flight::{AttitudeEstimator, ImuSample, MagReading};
//! use nalgebra::Vector3;
//!
//! let mut f = DcmComplementary::new(Params::<f64>::default());   // τ = 0.8 s
//! assert_eq!(f.name(), "dcm-complementary");
//! // level, heading 90° (east): the compass reads (cos ψ, −sin ψ) = (0, −1)
//! let s = ImuSample::new(0.01, Vector3::zeros(), Vector3::new(0.0, 0.0, -9.81))
//!     .with_mag(MagReading::Compass2 { x: 0.0, y: -1.0 });
//! for _ in 0..1000 { f.update(&s); }
//! assert!((f.estimate().euler().yaw.to_degrees() - 90.0).abs() < 0.01);
//! ```

use crate::attitude::{quaternion_from_euler, wrap_pi};
use crate::calibration::{
    MagUnusable, attitude_from_vectors, down_from_acc, horizontal_north_body, roll_pitch_from_down,
};
use crate::estimators::{AttitudeEstimator, FilterKind};
use crate::types::{AttitudeEstimate, EstimateFlags, Euler, Float, Health, ImuSample, c, usable_gyro_step};
use nalgebra::{Matrix3, UnitQuaternion, Vector3};

/// User tuning of [`DcmComplementary`]. `Default` = the paper's.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
#[cfg_attr(feature = "serde", serde(bound(deserialize = "T: Float + serde::Deserialize<'de>")))]
pub struct Params<T> {
    /// Time constant τ of the low-pass T(s) = 1/(τs + 1) and high-pass S(s) = τs/(τs + 1) (s);
    /// the cut-off is 1/τ rad/s. Default 0.8 (paper: 1/0.8 rad/s).
    pub time_constant: T,
}

impl<T: Float> Default for Params<T> {
    fn default() -> Self {
        Self { time_constant: c(0.8) }
    }
}

/// Derived from [`Params`] and the sample time (cached for the last dt).
#[derive(Clone, Copy, Debug, PartialEq)]
struct Coefficients<T: Float> {
    dt: T,
    /// low-pass gain α = 1 − exp(−dt/τ)
    alpha: T,
}

/// Everything that evolves.
#[derive(Clone, Copy, Debug, PartialEq)]
struct State<T: Float> {
    /// gyro attitude, body-to-world (`R = Sᵀ`), eq. (18)
    r_gyro: Matrix3<T>,
    /// low-pass of (sensor − gyro) Euler angles (rad): roll, pitch, yaw
    diff: Vector3<T>,
    /// fixed gyro bias from `initialize` (rad/s)
    gyro_bias: Vector3<T>,
    /// time since the last fused compass reading (s)
    since_mag: T,
    flags: EstimateFlags,
    health: Health,
    coef: Coefficients<T>,
}

/// The first complementary filter of the paper (see the module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct DcmComplementary<T: Float> {
    params: Params<T>,
    state: State<T>,
}

/// Euler angles of a body-to-world matrix `R` by paper eq. (16) on `S = Rᵀ`:
/// `φ = atan2(S₂₃, S₃₃)`, `θ = −asin(S₁₃)`, `ψ = atan2(S₁₂, S₁₁)`.
pub fn euler_from_dcm<T: Float>(r: &Matrix3<T>) -> Euler<T> {
    // S(i, j) = R(j, i)
    let s13 = r[(2, 0)].max(-T::one()).min(T::one());
    Euler {
        roll: r[(2, 1)].atan2(r[(2, 2)]),
        pitch: -s13.asin(),
        yaw: r[(1, 0)].atan2(r[(0, 0)]),
    }
}

/// Premerlani's renormalization of a nearly orthonormal matrix (by columns).
pub fn renormalize<T: Float>(r: &Matrix3<T>) -> Matrix3<T> {
    let x = r.column(0).into_owned();
    let y = r.column(1).into_owned();
    let err = x.dot(&y) * c::<T>(0.5);
    let x1 = x - y * err;
    let y1 = y - x * err;
    let z1 = x1.cross(&y1);
    Matrix3::from_columns(&[x1.normalize(), y1.normalize(), z1.normalize()])
}

impl<T: Float> DcmComplementary<T> {
    /// A filter with these parameters, at the identity attitude.
    pub fn new(params: Params<T>) -> Self {
        Self {
            params,
            state: Self::initial_state(),
        }
    }
    /// The parameters.
    pub fn params(&self) -> &Params<T> {
        &self.params
    }
    /// The gyro-only attitude of eq. (18), body-to-world.
    pub fn gyro_attitude(&self) -> UnitQuaternion<T> {
        UnitQuaternion::from_matrix(&self.state.r_gyro)
    }

    fn initial_state() -> State<T> {
        State {
            r_gyro: Matrix3::identity(),
            diff: Vector3::zeros(),
            gyro_bias: Vector3::zeros(),
            since_mag: T::max_value().unwrap_or_else(|| c(1e30)),
            flags: EstimateFlags::default(),
            health: Health::default(),
            coef: Coefficients {
                dt: T::zero(),
                alpha: T::zero(),
            },
        }
    }

    fn output_euler(&self) -> Euler<T> {
        let g = euler_from_dcm(&self.state.r_gyro);
        let d = &self.state.diff;
        Euler {
            roll: wrap_pi(g.roll + d.x),
            pitch: g.pitch + d.y,
            yaw: wrap_pi(g.yaw + d.z),
        }
    }
}

impl<T: Float> AttitudeEstimator<T> for DcmComplementary<T> {
    fn name(&self) -> &'static str {
        FilterKind::DcmComplementary.name()
    }

    fn update(&mut self, sample: &ImuSample<T>) -> AttitudeEstimate<T> {
        let tau = self.params.time_constant;
        let st = &mut self.state;
        st.flags = EstimateFlags::default();
        let dt = sample.dt;
        if !usable_gyro_step(sample) {
            st.flags.gyr_rejected = true;
            st.flags.acc_rejected = true;
            st.flags.mag_rejected = true;
            st.health.skipped_gyr += 1;
            return self.estimate();
        }
        if st.coef.dt != dt {
            st.coef = Coefficients {
                dt,
                alpha: T::one() - (-dt / tau).exp(),
            };
        }
        // eq. (17)–(18): R ← R (I + T Ω×), renormalized
        let w = (sample.gyr_body - st.gyro_bias) * dt;
        let step = Matrix3::identity() + w.cross_matrix();
        st.r_gyro = renormalize(&(st.r_gyro * step));
        let gyro = euler_from_dcm(&st.r_gyro);

        let Some(down) = down_from_acc(&sample.acc_body) else {
            st.flags.acc_rejected = true;
            st.flags.mag_rejected = true;
            st.health.skipped_acc += 1;
            st.since_mag += dt;
            return self.estimate();
        };
        let alpha = st.coef.alpha;
        let lowpass = |i: usize, sensor: T, gyro: T, diff: &mut Vector3<T>| {
            let y = diff[i];
            let u = y + wrap_pi(sensor - gyro - y);
            diff[i] = y + alpha * (u - y);
        };
        match horizontal_north_body(&sample.mag, &down) {
            Ok(north) => {
                let r_sensor = attitude_from_vectors(&down, &north).to_rotation_matrix().into_inner();
                let sensor = euler_from_dcm(&r_sensor);
                lowpass(0, sensor.roll, gyro.roll, &mut st.diff);
                lowpass(1, sensor.pitch, gyro.pitch, &mut st.diff);
                lowpass(2, sensor.yaw, gyro.yaw, &mut st.diff);
                st.since_mag = T::zero();
            }
            Err(why) => {
                // no heading from the sensors: ψ keeps its low-pass state (gyro-only)
                let (roll, pitch) = roll_pitch_from_down(&down);
                lowpass(0, roll, gyro.roll, &mut st.diff);
                lowpass(1, pitch, gyro.pitch, &mut st.diff);
                st.flags.mag_rejected = true;
                match why {
                    MagUnusable::Absent => {}
                    MagUnusable::Invalid => st.health.skipped_mag += 1,
                    MagUnusable::Degenerate => st.health.gated_mag += 1,
                }
                st.since_mag += dt;
            }
        }
        self.estimate()
    }

    fn estimate(&self) -> AttitudeEstimate<T> {
        let euler = self.output_euler();
        AttitudeEstimate {
            q_body_to_world: quaternion_from_euler(&euler),
            euler_states: Some(euler),
            gyro_bias: None,
            attitude_std: None,
            rates_body: None,
            heading_observable: self.state.since_mag <= c(super::common::HEADING_OBSERVABLE_TIMEOUT),
            flags: self.state.flags,
        }
    }

    /// Sets the gyro attitude to `q`, the low-pass states to zero (so the
    /// estimate is `q`), and the fixed gyro bias correction.
    fn initialize(&mut self, q_body_to_world: UnitQuaternion<T>, gyro_bias: Vector3<T>) {
        self.state.r_gyro = q_body_to_world.to_rotation_matrix().into_inner();
        self.state.diff = Vector3::zeros();
        self.state.gyro_bias = gyro_bias;
    }

    fn reset(&mut self) {
        self.state = Self::initial_state();
    }

    fn health(&self) -> Health {
        self.state.health
    }
}
