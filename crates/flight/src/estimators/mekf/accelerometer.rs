//! The accelerometer update: gravity's direction, low-passed in the estimated world frame,
//! with its consistency, gates and measured vibration (parent module docs, "Accelerometer",
//! "Vibration").

use super::*;

/// The accelerometer noise is inflated when the mean normalized innovation squared
/// per degree of freedom exceeds this (a consistent filter has 1; a 1-s mean of
/// 100 samples stays below 1.5 but for a 4σ fluctuation).
pub const ACC_NIS_NOMINAL: f64 = 1.5;

/// Largest normalized innovation squared per degree of freedom one accelerometer
/// sample adds to the mean (an outlier must not blind the filter for seconds).
pub const ACC_NIS_SAMPLE_MAX: f64 = 100.0;

/// The white-noise level of a 3-axis sensor measured from successive samples (parent module
/// docs, "Vibration"): for white noise of per-axis variance `σ²` the second difference has
/// `E|v_k − 2v_{k−1} + v_{k−2}|² = 18 σ²`, while a motion with smooth rate changes contributes only
/// its jerk · dt² (a first difference would carry the acceleration · dt: on BROAD's fast rotations
/// that read the gyro's noise 5× too high). The density is `σ² dt`, averaged over all samples until
/// [`NOISE_METER_TIME`] has passed (an early estimate is not one sample's luck), then low-passed
/// with that time constant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct NoiseMeter<T: Float> {
    /// the last two readings
    pub(super) prev: [Vector3<T>; 2],
    /// the mean of `|Δ²v|²/18 · dt` (unit²/Hz)
    pub(super) psd: T,
    /// readings seen (saturating)
    pub(super) count: u32,
    /// time over which `psd` is a plain mean (s)
    pub(super) age: T,
}

impl<T: Float> NoiseMeter<T> {
    pub(super) fn new() -> Self {
        Self {
            prev: [Vector3::zeros(); 2],
            psd: T::zero(),
            count: 0,
            age: T::zero(),
        }
    }

    /// Feed one valid reading taken `dt` after the previous one.
    pub(super) fn push(&mut self, v: &Vector3<T>, dt: T) {
        if self.count >= 2 {
            let d = v - self.prev[0] * c::<T>(2.0) + self.prev[1];
            let x = d.norm_squared() * dt * c::<T>(1.0 / 18.0);
            // a plain mean over the first NOISE_METER_TIME, then a low-pass of that time constant
            self.age += dt;
            let tau = self.age.min(c(NOISE_METER_TIME));
            self.psd += (x - self.psd) * (dt / tau);
        }
        self.count = self.count.saturating_add(1);
        self.prev[1] = self.prev[0];
        self.prev[0] = *v;
    }

    /// The measured noise PSD (unit²/Hz; 0 before three readings).
    pub(super) fn psd(&self) -> T {
        self.psd
    }
}

/// The accelerometer is fused once its noise has been measured over this many samples (the
/// mean of 8 second differences: ±50 %).
pub const NOISE_METER_MIN_SAMPLES: u32 = 10;

/// The low-passed specific force is fused (instead of the raw sample) while the variance about
/// the low-pass exceeds this many times the white noise's: there is linear acceleration to average.
pub const ACC_MOTION_RATIO: f64 = 1.5;

/// Time constant of that variance's mean (s).
pub const ACC_MOTION_TIME: f64 = 1.0;

/// Time constant of the accelerometer's measured white-noise level (s).
pub const NOISE_METER_TIME: f64 = 10.0;

/// Coefficients `(τ, dt, b₀, a₁, a₂)` of the second-order Butterworth low-pass filter of
/// time constant `τ` at step `dt` (bilinear transform, cut-off `√2/(2π τ)`, as VQF's);
/// `b₁ = 2 b₀`, `b₂ = b₀`.
pub(super) fn butterworth2<T: Float>(tau: T, dt: T) -> [T; 5] {
    let sqrt2 = c::<T>(core::f64::consts::SQRT_2);
    let fc = sqrt2 / (c::<T>(2.0) * T::pi() * tau);
    let cc = (T::pi() * fc * dt).tan();
    let d = cc * cc + sqrt2 * cc + T::one();
    let b0 = cc * cc / d;
    let a1 = c::<T>(2.0) * (cc * cc - T::one()) / d;
    let a2 = (T::one() - sqrt2 * cc + cc * cc) / d;
    [tau, dt, b0, a1, a2]
}

/// The predicted unit specific force in the body frame, `−R(q)ᵀ e_D` (level: `(0, 0, −1)`).
pub fn specific_force_direction<T: Float>(q: &UnitQuaternion<T>) -> Vector3<T> {
    -q.inverse_transform_vector(&Vector3::z())
}

/// An orthonormal basis `(e₁, e₂)` of the plane normal to the unit vector `h`, `e₂ = h × e₁`.
/// `e₁` is built from the body axis least aligned with `h`, so it is well conditioned at every attitude.
pub fn tangent_basis<T: Float>(h: &Vector3<T>) -> (Vector3<T>, Vector3<T>) {
    let (ax, ay, az) = (h.x.abs(), h.y.abs(), h.z.abs());
    let axis = if ax <= ay && ax <= az {
        Vector3::x()
    } else if ay <= az {
        Vector3::y()
    } else {
        Vector3::z()
    };
    let c = h.cross(&axis);
    let e1 = c * (T::one() / c.norm());
    let e2 = h.cross(&e1);
    (e1, e2)
}

/// The accelerometer's measurement Jacobian on δθ, `H_θ = [−e₂ᵀ; e₁ᵀ]` (module docs).
pub fn acc_jacobian<T: Float>(e1: &Vector3<T>, e2: &Vector3<T>) -> nalgebra::Matrix2x3<T> {
    nalgebra::Matrix2x3::from_rows(&[(-e2).transpose(), e1.transpose()])
}

/// The accelerometer model projected on the tangent basis: `(e₁·h, e₂·h)` with `h = −R(q)ᵀ e_D`.
pub fn acc_model<T: Float>(q: &UnitQuaternion<T>, e1: &Vector3<T>, e2: &Vector3<T>) -> Vector2<T> {
    let h = specific_force_direction(q);
    Vector2::new(e1.dot(&h), e2.dot(&h))
}

/// The tangent basis `(e₁, e₂)` of the predicted specific force `ĥ = −R̂ᵀ e_D` that
/// [`Mekf::fuse_acc`] projects on: `e₁ = R̂ᵀ e_N`, `e₂ = −R̂ᵀ e_E`, the first two rows of
/// `R̂ = r_bw` (body to world; orthonormal at every attitude, `e₂ = ĥ × e₁`). Its rows
/// `H_θ` are [`acc_jacobian`] of this basis.
pub(super) fn acc_basis<T: Float>(r_bw: &Matrix3<T>) -> (Vector3<T>, Vector3<T>) {
    (r_bw.row(0).transpose(), -r_bw.row(1).transpose())
}

impl<T: Float> Mekf<T> {
    /// The accelerometer update (module docs); returns whether it was fused.
    pub(super) fn fuse_acc(&mut self, acc: &Vector3<T>, r_bw: &Matrix3<T>, dt: T, rows: &mut Rows<T>) -> bool {
        self.state.tilt_consistent = false;
        if self.state.acc_noise.count < NOISE_METER_MIN_SAMPLES {
            // the accelerometer's noise is not known yet: one sample of a vibrating vehicle (3 m/s²
            // of noise, 17° of direction) fused at the parameter's noise would throw the tilt off
            return false;
        }
        let nrm2 = acc.norm_squared();
        let nrm = nrm2.sqrt();
        // τ changes only with the gyro PSD (learned at rest): computed again only then
        if self.state.acc_tau_psd != self.state.gyr_psd {
            self.state.acc_tau_psd = self.state.gyr_psd;
            self.state.acc_tau = self
                .params
                .acc_lowpass_time
                .min(self.params.acc_lowpass_fraction * (self.coef.acc_dir_psd / self.state.gyr_psd).sqrt());
        }
        let tau = self.state.acc_tau;
        // the low-pass output is used once it has seen a time constant of samples, and not at rest
        let mut lowpassed = tau > T::zero() && !self.state.flags.at_rest && self.state.acc_lp_age >= tau;
        // the specific force in the estimated world frame, R̂ a
        let w = mul3v(r_bw, acc);
        // the measured direction in the world frame is R̂ z = v/|v|, v = R̂ a or its low-pass;
        // y = (e₁·z, e₂·z) with e₁ = R̂ᵀ e_N, e₂ = −R̂ᵀ e_E (module docs) is the north and minus
        // the east component of v/|v|. Kept as v_h = (v_N, −v_E) and 1/|v|² (y = v_h/|v|):
        // the innovation consistency below needs no square root
        let (v_h, inv_v2) = if tau > T::zero() {
            let st = &mut self.state;
            if st.acc_lp_coef[0] != tau || st.acc_lp_coef[1] != dt {
                st.acc_lp_coef = butterworth2(tau, dt);
                st.acc_lp_kappa = (dt / (tau + tau)).sqrt();
            }
            let [_, _, b0, a1, a2] = st.acc_lp_coef;
            st.acc_lp_age += dt;
            let lp = if st.acc_lp_primed {
                let out = w * b0 + st.acc_lp_s[0];
                st.acc_lp_s[0] = w * (b0 + b0) - out * a1 + st.acc_lp_s[1];
                st.acc_lp_s[1] = w * b0 - out * a2;
                out
            } else {
                st.acc_lp_s = [w * (T::one() - b0), w * (b0 - a2)];
                st.acc_lp_primed = true;
                w
            };
            // linear acceleration shows as more variance about the low-pass than the white noise
            // measured from successive samples has; without it the raw sample is the better
            // measurement (white noise is what the Kalman update is optimal for)
            let hp = (w - lp).norm_squared() * c::<T>(1.0 / 3.0);
            st.acc_motion_var += (hp - st.acc_motion_var) * (dt / (c::<T>(ACC_MOTION_TIME) + dt));
            let noise_var = st.acc_noise.psd().max(self.coef.acc_psd) / dt;
            // with hysteresis (on above ACC_MOTION_RATIO, off below its square root), so that the
            // choice does not chatter on the threshold
            let ratio = if st.acc_moving {
                c::<T>(ACC_MOTION_RATIO).sqrt()
            } else {
                c::<T>(ACC_MOTION_RATIO)
            };
            st.acc_moving = st.acc_motion_var > ratio * noise_var;
            lowpassed = lowpassed && st.acc_moving;
            if !lowpassed {
                // no linear acceleration to average out (at rest, or only white noise): the raw sample, without lag
                (Vector2::new(w.x, -w.y), T::one() / nrm2)
            } else {
                (Vector2::new(lp.x, -lp.y), T::one() / lp.norm_squared())
            }
        } else {
            (Vector2::new(w.x, -w.y), T::one() / nrm2)
        };
        if (nrm - self.params.gravity).abs() > self.params.acc_norm_gate {
            self.state.health.gated_acc += 1;
            return false;
        }
        // the tangent basis of ĥ = −R̂ᵀ e_D in the world's horizontal axes: e₁ = R̂ᵀ e_N and
        // −e₂ = R̂ᵀ e_E are the first two rows of R̂ (orthonormal at every attitude); H_θ = [−e₂ᵀ; e₁ᵀ]
        let (e1, e2) = acc_basis(r_bw);
        // the accelerometer's white noise: the parameter's, or more as measured (vibration)
        let r0 = self
            .state
            .dtc
            .acc_r0
            .max(self.state.acc_noise.psd() * self.coef.inv_g2 / dt);
        // H Pθθ Hᵀ (2×2)
        let p = &self.state.p;
        let pe = |e: &Vector3<T>| -> Vector3<T> {
            Vector3::from_fn(|i, _| p[(ATT + i, ATT)] * e.x + p[(ATT + i, ATT + 1)] * e.y + p[(ATT + i, ATT + 2)] * e.z)
        };
        let (pe1, pe2) = (pe(&e1), pe(&e2));
        let (c00, c01, c11) = (e2.dot(&pe2), -e2.dot(&pe1), e1.dot(&pe1));
        // yᵀ S⁻¹ y for S = H Pθθ Hᵀ + r I, as the numerator v_hᵀ adj(S) v_h (y = v_h/|v|) and
        // the denominator det S
        let mahalanobis2 = |r: T| -> (T, T) {
            let (s00, s11) = (c00 + r, c11 + r);
            (
                s11 * v_h.x * v_h.x - (c01 + c01) * v_h.x * v_h.y + s00 * v_h.y * v_h.y,
                s00 * s11 - c01 * c01,
            )
        };
        // innovation consistency with the white-noise model → noise inflation λ
        // of the low-passed innovation: white noise of variance r₀ comes out of the
        // low-pass with variance r₀·dt/(2τ) but correlated over τ; its consistency is
        // judged against the geometric mean of the two, r₀·√(dt/(2τ))
        let kappa = if lowpassed { self.state.acc_lp_kappa } else { T::one() };
        let (num, det) = mahalanobis2(r0 * kappa);
        let nis = (num * inv_v2 * (c::<T>(0.5) / det)).min(c(ACC_NIS_SAMPLE_MAX));
        if self.state.flags.at_rest {
            // at rest there is no linear acceleration: an inconsistent innovation is the
            // filter's own error, which the accelerometer must correct at full gain
            self.state.acc_nis = T::one();
        } else if nis.is_finite() {
            let alpha = self.state.dtc.acc_nis_alpha;
            self.state.acc_nis += (nis - self.state.acc_nis) * alpha;
        }
        // λ = max(1, ν̄/ACC_NIS_NOMINAL)², by a branch: the usual λ = 1 then waits for nothing
        let inflated = self.state.acc_nis > c::<T>(ACC_NIS_NOMINAL);
        let lambda = if inflated {
            let excess = (self.state.acc_nis * c::<T>(1.0 / ACC_NIS_NOMINAL)).max(T::one());
            excess * excess
        } else {
            T::one()
        };
        self.state.tilt_consistent = nis <= c::<T>(MAG_LEARN_NIS_MAX) && lambda <= T::one();
        let r = r0 * lambda;
        // d² ≤ gate² as num/|v|² ≤ gate² det (det S > 0), without a division; written so that
        // a NaN (or a det S ≤ 0, impossible for r > 0) fails the gate
        let (num, det) = mahalanobis2(r);
        let passes = (num * inv_v2 <= self.coef.acc_gate2 * det && det > T::zero()) || self.state.flags.at_rest;
        if !passes {
            self.state.health.gated_acc += 1;
            return false;
        }
        let y = v_h * inv_v2.sqrt();
        let h = acc_jacobian(&e1, &e2);
        rows.push(h.row(0).transpose(), y.x, r);
        rows.push(h.row(1).transpose(), y.y, r);
        true
    }
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;
    use nalgebra::UnitQuaternion;
    use std::vec::Vec;

    /// Attitudes over the whole sphere, inverted ones included.
    fn attitudes() -> impl Iterator<Item = UnitQuaternion<f64>> {
        (0..7).flat_map(|i| {
            (0..7).flat_map(move |j| {
                (0..5).map(move |k| {
                    UnitQuaternion::from_euler_angles(
                        -3.0 + 0.9 * i as f64,
                        -1.5 + 0.47 * j as f64,
                        -3.1 + 1.4 * k as f64,
                    )
                })
            })
        })
    }

    /// The rows `fuse_acc` fuses (the basis it builds and [`acc_jacobian`] of it) are the
    /// derivative of the model it predicts, `(e₁·h, e₂·h)` with `h = −R(q ⊗ Exp(δθ))ᵀ e_D`,
    /// by central finite differences (step 1e-6: truncation ≈ 1e-12, rounding ≈ 1e-10); and
    /// the basis spans the plane normal to `ĥ` with `e₂ = ĥ × e₁`.
    #[test]
    fn fused_accelerometer_rows_match_finite_differences() {
        const H: f64 = 1e-6;
        for q in attitudes() {
            let r_bw = q.to_rotation_matrix().into_inner();
            let (e1, e2) = acc_basis(&r_bw);
            let h = specific_force_direction(&q);
            assert!(e1.dot(&h).abs() < 1e-12 && e2.dot(&h).abs() < 1e-12 && e1.dot(&e2).abs() < 1e-12);
            assert!((h.cross(&e1) - e2).amax() < 1e-12, "e₂ = ĥ × e₁ at {q:?}");
            let jac = acc_jacobian(&e1, &e2);
            for j in 0..3 {
                let mut d = Vector3::zeros();
                d[j] = H;
                let fp = acc_model(&(q * UnitQuaternion::from_scaled_axis(d)), &e1, &e2);
                let fm = acc_model(&(q * UnitQuaternion::from_scaled_axis(-d)), &e1, &e2);
                let col = (fp - fm) / (2.0 * H);
                assert!(
                    (col - jac.column(j)).amax() < 1e-7,
                    "column {j} at {q:?}: fd {col} vs {}",
                    jac.column(j)
                );
            }
        }
    }
    /// The low-pass is a second-order Butterworth of cut-off `f_c = √2/(2π τ)` (VQF's): unit gain
    /// at DC and `1/√2` at `f_c` (the bilinear transform with `tan` prewarps the cut-off exactly),
    /// and a maximally flat magnitude, `|H|² = 1/(1 + (Ω/Ω_c)⁴)` with `Ω = tan(π f dt)` (to 1e-9:
    /// the coefficients of a long τ cancel in `1 + a₁ + a₂`).
    #[test]
    fn the_low_pass_is_a_butterworth_of_the_documented_cut_off() {
        for (tau, dt) in [(0.5, 0.01), (1.5, 0.005), (0.05, 0.01)] {
            let [t, d, b0, a1, a2] = butterworth2::<f64>(tau, dt);
            assert_eq!((t, d), (tau, dt));
            let gain = |f: f64| {
                let z = nalgebra::Complex::from_polar(1.0, -2.0 * core::f64::consts::PI * f * dt);
                let num = (nalgebra::Complex::new(1.0, 0.0) + z * 2.0 + z * z) * b0;
                let den = nalgebra::Complex::new(1.0, 0.0) + z * a1 + z * z * a2;
                (num / den).norm()
            };
            let fc = core::f64::consts::SQRT_2 / (2.0 * core::f64::consts::PI * tau);
            assert!((gain(0.0) - 1.0).abs() < 1e-9, "DC gain {}", gain(0.0));
            assert!(
                (gain(fc) - core::f64::consts::FRAC_1_SQRT_2).abs() < 1e-9,
                "gain at f_c {}",
                gain(fc)
            );
            let w = |f: f64| (core::f64::consts::PI * f * dt).tan();
            for f in [0.3 * fc, 2.0 * fc, 0.4 / dt] {
                let want = (1.0 / (1.0 + (w(f) / w(fc)).powi(4))).sqrt();
                assert!((gain(f) - want).abs() < 1e-9, "gain at {f} Hz: {} vs {want}", gain(f));
            }
        }
    }

    /// `tangent_basis` builds `e₁` from the body axis least aligned with `h`, so `e₁` is normal
    /// to that axis (and `|h × axis| ≥ √(2/3)`: well conditioned at every direction).
    #[test]
    fn the_tangent_basis_is_built_from_the_least_aligned_axis() {
        for q in attitudes() {
            let h = specific_force_direction(&q);
            let (e1, e2) = tangent_basis(&h);
            let least = (0..3).min_by(|&i, &j| h[i].abs().total_cmp(&h[j].abs())).unwrap();
            assert!(
                e1[least].abs() < 1e-12,
                "e₁ = {e1:?} not normal to axis {least} for h = {h:?}"
            );
            assert!((e1.norm() - 1.0).abs() < 1e-12 && (h.cross(&e1) - e2).amax() < 1e-12);
        }
        // on the axes and the diagonals themselves
        for h in [
            Vector3::<f64>::x(),
            Vector3::y(),
            Vector3::z(),
            Vector3::new(1.0, 1.0, 0.0).normalize(),
            Vector3::new(1.0, 1.0, 1.0).normalize(),
        ] {
            let (e1, e2) = tangent_basis(&h);
            assert!(
                e1.iter().chain(e2.iter()).all(|v| v.is_finite()) && (e1.norm() - 1.0).abs() < 1e-12,
                "{h:?}"
            );
            assert!(e1.dot(&h).abs() < 1e-12 && e2.dot(&h).abs() < 1e-12);
        }
    }
    /// The low-pass time constant of the module docs, `τ = min(acc_lowpass_time,
    /// acc_lowpass_fraction · (σ_a/g)/σ_g)`, from the parameters.
    fn documented_tau(p: &Params<f64>) -> f64 {
        p.acc_lowpass_time
            .min(p.acc_lowpass_fraction * (p.acc_noise_density / p.gravity) / p.gyr_noise_density)
    }

    /// A ±1 m/s² horizontal shake at 1.5 Hz under gravity `g`, sample `k` of step `dt`: about
    /// 0.3 (m/s²)² of variance about the low-pass, between the motion threshold (1.5 × 0.09) and
    /// ten times it.
    fn shake(k: usize, dt: f64, g: f64) -> Vector3<f64> {
        let t = k as f64 * dt;
        let w = 2.0 * core::f64::consts::PI * 1.5;
        Vector3::new((w * t).sin(), (w * t + 1.0).cos(), -g)
    }

    /// A filter ready for `fuse_acc` alone: initialized, its noise meter past its minimum, the
    /// attitude covariance `p_tt`, the step's constants for `dt`.
    fn ready_to_fuse(params: Params<f64>, p_tt: &Matrix3<f64>, dt: f64) -> Mekf<f64> {
        let mut f = Mekf::new(params);
        f.state.initialized = true;
        f.state.acc_noise.count = NOISE_METER_MIN_SAMPLES;
        f.state.p.fixed_view_mut::<3, 3>(ATT, ATT).copy_from(p_tt);
        f.state.dtc.refresh(&f.params, &f.coef, dt);
        f
    }

    /// An attitude covariance with cross-covariances (rad²).
    fn correlated_attitude_covariance() -> Matrix3<f64> {
        let a = Matrix3::new(0.02, 0.004, -0.003, 0.001, 0.015, 0.002, -0.002, 0.003, 0.01);
        a * a.transpose() + Matrix3::identity() * 1e-5
    }

    /// Drives `fuse_acc` alone (level, identity attitude, the noise meter already past its
    /// minimum) with specific forces `acc(k)` and returns the measured direction it fused per
    /// sample, `(y₁, y₂)`, or `None` when it fused nothing.
    fn fused_directions(
        params: Params<f64>,
        steps: usize,
        acc: impl Fn(usize) -> Vector3<f64>,
    ) -> (Mekf<f64>, Vec<Option<(f64, f64)>>) {
        let dt = 0.01;
        // no innovation is gated
        let mut f = ready_to_fuse(params, &(Matrix3::identity() * 0.1), dt);
        let out = (0..steps)
            .map(|k| {
                let mut rows = Rows::new();
                let fused = f.fuse_acc(&acc(k), &Matrix3::identity(), dt, &mut rows);
                (fused && rows.n == 2).then(|| (rows.y[0], rows.y[1]))
            })
            .collect();
        (f, out)
    }

    /// While the body moves, `fuse_acc` fuses the direction of the specific force low-passed by
    /// the Butterworth filter of time constant `τ = min(acc_lowpass_time, acc_lowpass_fraction ·
    /// (σ_a/g)/σ_g)` (module docs), started at the first sample's steady state; before the filter
    /// has seen τ, and without motion, it fuses the raw sample. The reference here is the filter's
    /// direct form I, `y_k = b₀(x_k + 2x_{k−1} + x_{k−2}) − a₁y_{k−1} − a₂y_{k−2}`. With
    /// `acc_lowpass_time = 0` it fuses the raw sample throughout; a specific force beyond the norm
    /// gate is counted as gated.
    #[test]
    fn the_accelerometer_fuses_the_low_passed_direction_while_moving() {
        let p = Params::<f64>::default();
        let (g, dt, tau) = (p.gravity, 0.01, documented_tau(&p));
        let shake = |k: usize| shake(k, dt, g);
        let steps = 600;
        let (_, got) = fused_directions(p, steps, shake);
        let [_, _, b0, a1, a2] = butterworth2(tau, dt);
        let (mut x1, mut x2, mut y1, mut y2) = (shake(0), shake(0), shake(0), shake(0));
        let dir = |v: &Vector3<f64>| (v.x / v.norm(), -v.y / v.norm());
        let settle = ((tau + 3.0) / dt) as usize; // τ, and three of the motion mean's 1-s constant
        for (k, got) in got.iter().enumerate() {
            let x = shake(k);
            let lp = (x + x1 * 2.0 + x2) * b0 - y1 * a1 - y2 * a2;
            (x2, x1, y2, y1) = (x1, x, y1, lp);
            let (got_x, got_y) = got.expect("every sample is fused");
            let want = if (k as f64) * dt < tau { dir(&x) } else { dir(&lp) };
            if (k as f64) * dt < tau || k >= settle {
                assert!(
                    (got_x - want.0).abs() < 1e-9 && (got_y - want.1).abs() < 1e-9,
                    "sample {k} (τ = {tau:.3} s): fused ({got_x}, {got_y}), want {want:?}"
                );
            }
        }
        // before the filter has seen τ the raw sample is fused, however violent the motion (±4 m/s²)
        let violent = |k: usize| {
            let v = shake(k);
            Vector3::new(4.0 * v.x, 4.0 * v.y, v.z)
        };
        let early = (tau / dt) as usize;
        let (_, got) = fused_directions(p, early, violent);
        for (k, got) in got.iter().enumerate() {
            let (want, got) = (dir(&violent(k)), got.expect("fused"));
            assert!(
                (got.0 - want.0).abs() < 1e-12 && (got.1 - want.1).abs() < 1e-12,
                "early sample {k}: {got:?} vs {want:?}"
            );
        }
        // raw throughout without the low-pass
        let raw = Params {
            acc_lowpass_time: 0.0,
            ..p
        };
        let (mut f, got) = fused_directions(raw, 100, shake);
        for (k, got) in got.iter().enumerate() {
            let (want, got) = (dir(&shake(k)), got.expect("fused"));
            assert!(
                (got.0 - want.0).abs() < 1e-12 && (got.1 - want.1).abs() < 1e-12,
                "sample {k}: {got:?} vs {want:?}"
            );
        }
        // a specific force 6 m/s² from g (gate 5) is gated, and counted
        let gated = f.state.health.gated_acc;
        let mut rows = Rows::new();
        assert!(!f.fuse_acc(&Vector3::new(0.0, 0.0, -(g + 6.0)), &Matrix3::identity(), dt, &mut rows));
        assert_eq!((f.state.health.gated_acc, rows.n), (gated + 1, 0));
    }
    /// The accelerometer's consistency is the normalized innovation squared per degree of
    /// freedom, `ν = yᵀ S⁻¹ y / 2` with `S = H P_θθ Hᵀ + r₀ I` (module docs), here checked against
    /// the dense 2×2 inverse for a `P` with cross-covariances, through the 1-s mean it feeds:
    /// one sample moves it from 1 by `α (ν − 1)`.
    #[test]
    fn the_accelerometer_consistency_is_the_dense_normalized_innovation() {
        let dt = 0.01;
        let pt = correlated_attitude_covariance();
        let mut f = ready_to_fuse(Params::<f64>::default(), &pt, dt);
        let acc = Vector3::new(1.2, -0.7, -9.7);
        let mut rows = Rows::new();
        f.fuse_acc(&acc, &Matrix3::identity(), dt, &mut rows);
        // identity attitude: e₁ = e_N = x, e₂ = −e_E = −y, H = [−e₂ᵀ; e₁ᵀ], y = (a_x, −a_y)/|a|
        let (e1, e2) = (Vector3::<f64>::x(), -Vector3::<f64>::y());
        let h = acc_jacobian(&e1, &e2);
        let r0 = f.state.dtc.acc_r0;
        let s: nalgebra::Matrix2<f64> = h * pt * h.transpose() + nalgebra::Matrix2::identity() * r0;
        let y = nalgebra::Vector2::new(acc.x, -acc.y) / acc.norm();
        let nu = (y.transpose() * s.try_inverse().unwrap() * y)[0] / 2.0;
        assert!(
            nu > 1.5 && nu < ACC_NIS_SAMPLE_MAX,
            "the case must be informative: ν = {nu}"
        );
        let want = 1.0 + f.state.dtc.acc_nis_alpha * (nu - 1.0);
        assert!(
            (f.state.acc_nis - want).abs() < 1e-12 * want,
            "mean NIS {} vs {want} (ν = {nu})",
            f.state.acc_nis
        );
        // a mean above ACC_NIS_NOMINAL inflates the noise fused by λ = (ν̄/ACC_NIS_NOMINAL)²
        f.state.acc_nis = 3.0;
        let mut rows = Rows::new();
        assert!(f.fuse_acc(&acc, &Matrix3::identity(), dt, &mut rows), "fused");
        let mean = 3.0 + f.state.dtc.acc_nis_alpha * (nu - 3.0);
        let lambda = (mean / ACC_NIS_NOMINAL) * (mean / ACC_NIS_NOMINAL);
        assert!(
            (rows.r[0] / (r0 * lambda) - 1.0).abs() < 1e-12,
            "r = {} vs r₀ λ = {}",
            rows.r[0],
            r0 * lambda
        );
        // an innovation far beyond the gate (20° of tilt against a P of 1e-8 rad²) is not fused,
        // and counted as gated
        for k in 0..3 {
            f.state.p[(ATT + k, ATT + k)] = 1e-8;
        }
        let tilted = Vector3::new(9.81 * 20f64.to_radians().sin(), 0.0, -9.81 * 20f64.to_radians().cos());
        let (gated, mut rows) = (f.state.health.gated_acc, Rows::new());
        assert!(!f.fuse_acc(&tilted, &Matrix3::identity(), dt, &mut rows));
        assert_eq!((f.state.health.gated_acc, rows.n), (gated + 1, 0));
    }

    /// While the low-passed direction is fused, its consistency is judged against the white
    /// noise as it leaves the low-pass, `r₀ κ` with `κ = √(dt/(2τ))` (module docs): `ν = yᵀ S⁻¹ y
    /// / 2` with `S = H P_θθ Hᵀ + r₀ κ I`, against the dense 2×2 inverse. Checked on a sample
    /// whose step differs from the earlier ones (an IMU's jitter, or a fusion rate that changes),
    /// so `κ` and the filter's coefficients must follow `dt`; and without the low-pass
    /// (`acc_lowpass_time = 0`), where `κ = 1`.
    #[test]
    fn the_low_passed_innovation_is_judged_against_the_low_passed_noise() {
        let p = Params::<f64>::default();
        let (g, dt, tau) = (p.gravity, 0.01, documented_tau(&p));
        let raw = Params {
            acc_lowpass_time: 0.0,
            ..p
        };
        let pt = correlated_attitude_covariance() * 1e-3;
        let (e1, e2) = (Vector3::<f64>::x(), -Vector3::<f64>::y());
        let h = acc_jacobian(&e1, &e2);
        let steps = 600;
        for (params, kappa_of) in [(p, Some(tau)), (raw, None)] {
            let (mut f, _) = fused_directions(params, steps, |k| shake(k, dt, g));
            let dt2 = 0.02;
            let kappa = kappa_of.map_or(1.0, |tau| (dt2 / (2.0 * tau)).sqrt());
            f.state.p.fixed_view_mut::<3, 3>(ATT, ATT).copy_from(&pt);
            f.state.dtc.refresh(&f.params, &f.coef, dt2);
            f.state.acc_nis = 1.0;
            let r0 = f.state.dtc.acc_r0.max(f.state.acc_noise.psd() * f.coef.inv_g2 / dt2);
            let mut rows = Rows::new();
            assert!(
                f.fuse_acc(&shake(steps, dt, g), &Matrix3::identity(), dt2, &mut rows),
                "fused"
            );
            let y = nalgebra::Vector2::new(rows.y[0], rows.y[1]);
            let nis = |r: f64| {
                let s: nalgebra::Matrix2<f64> = h * pt * h.transpose() + nalgebra::Matrix2::identity() * r;
                (y.transpose() * s.try_inverse().unwrap() * y)[0] / 2.0
            };
            // the κ of the earlier step (or none at all, without the low-pass) must give another ν
            let stale = kappa_of.map_or(0.0, |tau| (dt / (2.0 * tau)).sqrt());
            let nu = nis(r0 * kappa);
            assert!(
                nu < ACC_NIS_SAMPLE_MAX && (nis(r0 * stale) / nu - 1.0).abs() > 0.1,
                "the case must be informative: ν = {nu}, {} with κ = {stale}",
                nis(r0 * stale)
            );
            let want = 1.0 + f.state.dtc.acc_nis_alpha * (nu - 1.0);
            assert!(
                (f.state.acc_nis - want).abs() < 1e-12 * want,
                "κ = {kappa}: mean NIS {} vs {want} (ν = {nu})",
                f.state.acc_nis
            );
        }
    }
}
