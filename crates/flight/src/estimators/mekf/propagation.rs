//! Propagation by the gyro: `q ← q ⊗ Exp(ω dt)` and `P ← Φ P Φᵀ + Q` (parent module docs,
//! "Propagation"; the paper's kinematics, eq. (3), in quaternion form).

use super::*;

/// Below this `|φ|` (rad) `J_r(φ)` is evaluated by its Taylor series: the first dropped
/// terms, `θ¹⁴/16!` in `c₁` and `θ¹⁴/17!` in `c₂`, are below 3e-18 there (f64 rounding of
/// `c₁ ≈ 1/2` is 5.6e-17). A fusion step at 100 Hz stays inside it below 50 rad/s.
pub const SERIES_ANGLE: f64 = 0.5;

/// `Σₖ coef[k] x2ᵏ` by Horner's rule: a Taylor series in `x²`, highest term last.
#[inline]
fn series<T: Float, const N: usize>(x2: T, coef: &[f64; N]) -> T {
    let mut acc = T::zero();
    for &a in coef.iter().rev() {
        acc = acc * x2 + c::<T>(a);
    }
    acc
}

/// `(1 − cos θ)/θ² = Σₖ (−1)ᵏ θ²ᵏ/(2k+2)!`, k = 0…6.
const C1_SERIES: [f64; 7] = [
    1.0 / 2.0,
    -1.0 / 24.0,
    1.0 / 720.0,
    -1.0 / 40_320.0,
    1.0 / 3_628_800.0,
    -1.0 / 479_001_600.0,
    1.0 / 87_178_291_200.0,
];

/// `(θ − sin θ)/θ³ = Σₖ (−1)ᵏ θ²ᵏ/(2k+3)!`, k = 0…6.
const C2_SERIES: [f64; 7] = [
    1.0 / 6.0,
    -1.0 / 120.0,
    1.0 / 5_040.0,
    -1.0 / 362_880.0,
    1.0 / 39_916_800.0,
    -1.0 / 6_227_020_800.0,
    1.0 / 1_307_674_368_000.0,
];

/// The error-state transition of one gyro step with the bias-corrected rate `omega` (rad/s):
/// `(A, B, Exp(ω dt))` with `A = R(φ)ᵀ`, `B = −J_r(φ) dt`, `φ = ω dt` (module docs).
pub fn error_transition<T: Float>(omega: &Vector3<T>, dt: T) -> (Matrix3<T>, Matrix3<T>, UnitQuaternion<T>) {
    let phi = omega * dt;
    let angle2 = phi.norm_squared();
    let dq = exp_rotation(&phi);
    let a = dq.to_rotation_matrix().into_inner().transpose();
    // J_r(φ) = I − c1 [φ]× + c2 [φ]×²
    let lim: T = c(SERIES_ANGLE);
    let (c1, c2) = if angle2 < lim * lim {
        (series(angle2, &C1_SERIES), series(angle2, &C2_SERIES))
    } else {
        let angle = angle2.sqrt();
        let (s, co) = angle.sin_cos();
        ((T::one() - co) / angle2, (angle - s) / (angle2 * angle))
    };
    // [φ]×² = φφᵀ − |φ|² I, so J_r = (1 − c2 |φ|²) I − c1 [φ]× + c2 φφᵀ
    let k = phi.cross_matrix();
    let jr = Matrix3::identity() * (T::one() - c2 * angle2) - k * c1 + phi * phi.transpose() * c2;
    (a, -jr * dt, dq)
}

/// Below this half angle (rad) [`exp_rotation`] uses its Taylor series: the first dropped
/// terms, `x¹⁴/14!` and `x¹⁴/15!`, are below 5e-20 there (f64 rounding). A gyro step or a
/// fusion step at 100 Hz stays inside it below 50 rad/s.
pub const EXP_SERIES_HALF_ANGLE: f64 = 0.25;

/// `cos x = Σₖ (−1)ᵏ x²ᵏ/(2k)!`, k = 0…6.
const COS_SERIES: [f64; 7] = [
    1.0,
    -1.0 / 2.0,
    1.0 / 24.0,
    -1.0 / 720.0,
    1.0 / 40_320.0,
    -1.0 / 3_628_800.0,
    1.0 / 479_001_600.0,
];

/// `sin(x)/x = Σₖ (−1)ᵏ x²ᵏ/(2k+1)!`, k = 0…6.
const SINC_SERIES: [f64; 7] = [
    1.0,
    -1.0 / 6.0,
    1.0 / 120.0,
    -1.0 / 5_040.0,
    1.0 / 362_880.0,
    -1.0 / 39_916_800.0,
    1.0 / 6_227_020_800.0,
];

/// `Exp(φ)`: the unit quaternion of the rotation vector `φ` (rad),
/// `(cos(|φ|/2), sin(|φ|/2) φ/|φ|)`; by its Taylor series for small angles (every gyro step
/// and correction of a filter at ≥ 100 Hz below 50 rad/s), which avoids `sin`/`cos` with no
/// loss of accuracy.
pub fn exp_rotation<T: Float>(phi: &Vector3<T>) -> UnitQuaternion<T> {
    let half: T = c(0.5);
    let x2 = phi.norm_squared() * half * half;
    let lim: T = c(EXP_SERIES_HALF_ANGLE);
    if x2 < lim * lim {
        let v = phi * (half * series(x2, &SINC_SERIES));
        UnitQuaternion::new_unchecked(Quaternion::new(series(x2, &COS_SERIES), v.x, v.y, v.z))
    } else {
        UnitQuaternion::from_scaled_axis(*phi)
    }
}

/// Below this `tan(θ/2)` [`log_rotation`] uses its series: the first dropped term, `x¹⁶/17`,
/// is below 6e-18 there (f64 rounding). A fusion interval of 10 ms stays inside it below 19 rad/s.
pub const LOG_SERIES_TAN_HALF: f64 = 0.1;

/// `atan(x)/x = Σₖ (−1)ᵏ x²ᵏ/(2k+1)`, k = 0…7.
const ATAN_SERIES: [f64; 8] = [
    1.0,
    -1.0 / 3.0,
    1.0 / 5.0,
    -1.0 / 7.0,
    1.0 / 9.0,
    -1.0 / 11.0,
    1.0 / 13.0,
    -1.0 / 15.0,
];

/// `Log(q)`: the rotation vector (rad) of the unit quaternion `q = ±(cos(θ/2), sin(θ/2) u)`,
/// `θ u` with `θ ∈ [0, π]`, the inverse of [`exp_rotation`]. For small angles
/// `θ u = v · 2 atan(x)/(x w)` with `x = |v|/w = tan(θ/2)`, by its series (no `atan2`, no root).
pub fn log_rotation<T: Float>(q: &UnitQuaternion<T>) -> Vector3<T> {
    let (w, v) = (q.scalar(), q.imag());
    // q and −q are the same rotation: the one with w ≥ 0 has θ ≤ π
    let (w, v) = if w < T::zero() { (-w, -v) } else { (w, v) };
    let n2 = v.norm_squared();
    let lim: T = c(LOG_SERIES_TAN_HALF);
    if n2 < lim * lim * w * w {
        let inv_w = T::one() / w;
        v * (c::<T>(2.0) * inv_w * series(n2 * inv_w * inv_w, &ATAN_SERIES))
    } else {
        q.scaled_axis()
    }
}

impl<T: Float> Mekf<T> {
    /// `P ← Φ P Φᵀ + Q` by 3×3 blocks (module docs, "Propagation"), and `q ← q ⊗ Exp(ω dt)`;
    /// returns `Exp(ω dt)`.
    pub(super) fn propagate(&mut self, omega: &Vector3<T>, dt: T) -> UnitQuaternion<T> {
        let (a, b, dq) = error_transition(omega, dt);
        let gyr_psd = self.gyr_psd_in_use();
        let p = &mut self.state.p;
        let ptt = p.fixed_view::<3, 3>(ATT, ATT).into_owned();
        let ptb = p.fixed_view::<3, 3>(ATT, BIAS).into_owned();
        let pbb = p.fixed_view::<3, 3>(BIAS, BIAS).into_owned();
        // Pθb⁺ = A Pθb + B Pbb ;  Pθθ⁺ = (A Pθθ + B Pbθ) Aᵀ + Pθb⁺ Bᵀ  (Pbθ = Pθbᵀ)
        let x = mul3(&a, &ptb) + mul3(&b, &pbb);
        let y = mul3(&a, &ptt) + mul3_bt(&b, &ptb);
        // Pθθ⁺ is symmetric: its upper triangle, mirrored
        let mut ptt_new = Matrix3::zeros();
        for i in 0..3 {
            for j in i..3 {
                let v = y[(i, 0)] * a[(j, 0)]
                    + y[(i, 1)] * a[(j, 1)]
                    + y[(i, 2)] * a[(j, 2)]
                    + x[(i, 0)] * b[(j, 0)]
                    + x[(i, 1)] * b[(j, 1)]
                    + x[(i, 2)] * b[(j, 2)];
                ptt_new[(i, j)] = v;
                ptt_new[(j, i)] = v;
            }
        }
        let mut ptb_new = x;
        let mut pbb_new = pbb;
        let dtc = &self.state.dtc;
        let q_tt = (gyr_psd + self.coef.gyr_scale_psd * omega.norm_squared()) * dt + dtc.q_tt_bias;
        let (q_tb, q_bb) = (dtc.q_tb, dtc.q_bb);
        if !self.state.mag.at_home {
            // the heading relative to the home field grows uncertain as the gyro drifts
            self.state.mag.home_var += q_tt;
        }
        for i in 0..3 {
            ptt_new[(i, i)] += q_tt;
            ptb_new[(i, i)] += q_tb;
            pbb_new[(i, i)] += q_bb;
        }
        p.fixed_view_mut::<3, 3>(ATT, ATT).copy_from(&ptt_new);
        p.fixed_view_mut::<3, 3>(ATT, BIAS).copy_from(&ptb_new);
        p.fixed_view_mut::<3, 3>(BIAS, ATT).copy_from(&ptb_new.transpose());
        p.fixed_view_mut::<3, 3>(BIAS, BIAS).copy_from(&pbb_new);
        self.state.q *= dq;
        dq
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Matrix6;

    /// `J_r(φ) = I − (1 − cos θ)/θ² [φ]× + (θ − sin θ)/θ³ [φ]×²`, θ = |φ| (Sola 2018, eq. 143),
    /// with `[φ]×²` the matrix product.
    fn right_jacobian(phi: &Vector3<f64>) -> Matrix3<f64> {
        let t = phi.norm();
        let k = phi.cross_matrix();
        Matrix3::identity() - k * ((1.0 - t.cos()) / (t * t)) + k * k * ((t - t.sin()) / (t * t * t))
    }

    /// `error_transition` is `A = R(φ)ᵀ` (nalgebra's rotation of the scaled axis), `B = −J_r(φ) dt`
    /// with the textbook `J_r`, and `Exp(φ)`: on both sides of the series' bound (θ from 0.03 to
    /// 2 rad; below 0.03 the textbook form's cancellation exceeds the check), to 1e-13 (the
    /// series' truncation is below 3e-18).
    #[test]
    fn the_error_transition_is_the_rotation_and_the_right_jacobian() {
        let dt = 0.01;
        for (i, t) in [0.03, 0.06, 0.1, 0.3, 0.4999, 0.5001, 2.0].into_iter().enumerate() {
            let axis = Vector3::new(0.3, -0.8 + 0.1 * i as f64, 0.5).normalize();
            let omega = axis * (t / dt);
            let (a, b, dq) = error_transition(&omega, dt);
            let phi = omega * dt;
            let r = UnitQuaternion::from_scaled_axis(phi).to_rotation_matrix().into_inner();
            assert!((a - r.transpose()).norm() < 1e-14, "A at θ = {t}");
            let jr = right_jacobian(&phi);
            let tol = 1e-13;
            assert!(
                (b + jr * dt).norm() < tol * dt,
                "B at θ = {t}: {}",
                (b + jr * dt).norm() / dt
            );
            assert!(
                dq.angle_to(&UnitQuaternion::from_scaled_axis(phi)) < 1e-14,
                "Exp at θ = {t}"
            );
        }
    }

    /// `exp_rotation` by its series is `Exp` component by component to 4e-16, below the
    /// series' bound (half angle 0.25) and above it (the library's own Exp there).
    #[test]
    fn the_exp_series_is_the_quaternion_of_the_rotation_vector() {
        for half in [0.001, 0.008, 0.02, 0.1, 0.2, 0.2499, 0.2501, 0.5, 1.4] {
            let phi = Vector3::new(0.6, 0.48, -0.64) * (2.0 * half);
            let got = exp_rotation(&phi).into_inner();
            let want = UnitQuaternion::from_scaled_axis(phi).into_inner();
            let d = (got.coords - want.coords).abs().max();
            assert!(d < 4e-16, "half angle {half}: {d:e}");
        }
    }

    /// `log_rotation` is nalgebra's `scaled_axis` (the library's `atan2`), below the series'
    /// bound (`tan(θ/2)` = 0.1) and above it, for `q` and `−q` (the same rotation), to 4e-16
    /// relative; and it inverts `exp_rotation`. The zero rotation gives the zero vector exactly.
    #[test]
    fn the_log_series_is_the_rotation_vector_of_the_quaternion() {
        for half in [1e-9, 0.001, 0.02, 0.05, 0.0996, 0.0998, 0.15, 0.19, 0.3, 1.5] {
            let phi = Vector3::new(-0.36, 0.48, 0.8) * (2.0 * half);
            let q = UnitQuaternion::from_scaled_axis(phi);
            let want = q.scaled_axis();
            for q in [q, UnitQuaternion::new_unchecked(-q.into_inner())] {
                let got = log_rotation(&q);
                let d = (got - want).abs().max() / want.norm();
                assert!(d < 4e-16, "half angle {half}: {d:e}");
            }
            let back = log_rotation(&exp_rotation(&phi));
            assert!((back - phi).abs().max() <= 4e-16 * phi.norm(), "half angle {half}");
        }
        assert_eq!(log_rotation(&UnitQuaternion::<f64>::identity()), Vector3::zeros());
    }

    /// One `propagate` is the dense `P ← Φ P Φᵀ + Q dt`, `Φ = [[A, B], [0, I]]` (error-state
    /// transition, module docs) with the discrete noise of a gyro white noise `σ_g²` plus its
    /// rate-proportional part `s_g² |ω|²` and a bias random walk `σ_b²`: `Q_θθ = (σ_g² +
    /// s_g²|ω|²) dt + σ_b² dt³/3`, `Q_θb = −σ_b² dt²/2`, `Q_bb = σ_b² dt`, on a `P` with every
    /// cross-covariance; and `q ← q ⊗ Exp(ω dt)`.
    #[test]
    fn propagation_is_the_dense_covariance_update() {
        let p = Params::<f64> {
            gyr_noise_density: 0.004,
            gyr_scale_error: 0.03,
            gyr_bias_random_walk: 2e-3,
            ..Params::default()
        };
        let mut f = Mekf::new(p);
        let dt = 0.012;
        f.state.dtc.refresh(&f.params, &f.coef, dt);
        let l = Matrix6::from_fn(|i, j| {
            if j <= i {
                0.01 * (1.0 + (i * 7 + j * 3) as f64 % 5.0)
            } else {
                0.0
            }
        });
        let p0 = l * l.transpose();
        f.state.p = p0;
        let q0 = UnitQuaternion::from_euler_angles(0.3, -0.2, 1.1);
        f.state.q = q0;
        let omega = Vector3::new(0.9, -2.1, 1.4);
        f.propagate(&omega, dt);
        let (a, b, dq) = error_transition(&omega, dt);
        let mut phi = Matrix6::identity();
        phi.fixed_view_mut::<3, 3>(ATT, ATT).copy_from(&a);
        phi.fixed_view_mut::<3, 3>(ATT, BIAS).copy_from(&b);
        let (sg2, ss2, sb2) = (0.004f64 * 0.004, 0.03f64 * 0.03, 2e-3f64 * 2e-3);
        let psd = sg2.max(f.state.gyr_noise.psd());
        assert_eq!(psd, sg2, "no gyro noise measured yet");
        let mut q = Matrix6::zeros();
        for i in 0..3 {
            q[(ATT + i, ATT + i)] = (psd + ss2 * omega.norm_squared()) * dt + sb2 * dt * dt * dt / 3.0;
            q[(ATT + i, BIAS + i)] = -sb2 * dt * dt / 2.0;
            q[(BIAS + i, ATT + i)] = -sb2 * dt * dt / 2.0;
            q[(BIAS + i, BIAS + i)] = sb2 * dt;
        }
        let want = phi * p0 * phi.transpose() + q;
        let err = (f.state.p - want).abs().max();
        assert!(err < 1e-15, "P differs by {err:e}");
        assert!(f.state.q.angle_to(&(q0 * dq)) < 1e-15);
    }

    /// A zero rate (a still gyro with its bias removed exactly) gives `A = I`, `B = −I dt` and
    /// the identity rotation, exactly: the series' side of `J_r` (the closed form is 0/0 there).
    #[test]
    fn a_zero_rate_transition_is_the_identity() {
        let (a, b, dq) = error_transition(&Vector3::<f64>::zeros(), 0.01);
        assert_eq!(a, Matrix3::identity());
        assert_eq!(b, -Matrix3::identity() * 0.01);
        assert_eq!(dq, UnitQuaternion::identity());
    }
}
