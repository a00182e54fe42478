//! Propagation by the gyro: `q ← q ⊗ Exp(ω dt)` and `P ← Φ P Φᵀ + Q` (parent module docs,
//! "Propagation"; the paper's kinematics, eq. (3), in quaternion form).

use super::*;

/// Below this `|φ|` (rad) `J_r(φ)` is evaluated by its Taylor series (exact to f64 rounding there).
pub const SERIES_ANGLE: f64 = 0.1;

/// The error-state transition of one gyro step with the bias-corrected rate `omega` (rad/s):
/// `(A, B, Exp(ω dt))` with `A = R(φ)ᵀ`, `B = −J_r(φ) dt`, `φ = ω dt` (module docs).
pub fn error_transition<T: Float>(omega: &Vector3<T>, dt: T) -> (Matrix3<T>, Matrix3<T>, UnitQuaternion<T>) {
    let phi = omega * dt;
    let angle2 = phi.norm_squared();
    let dq = exp_rotation(&phi);
    let a = dq.to_rotation_matrix().into_inner().transpose();
    // J_r(φ) = I − c1 [φ]× + c2 [φ]×²
    let series: T = c(SERIES_ANGLE);
    let (c1, c2) = if angle2 < series * series {
        let a4 = angle2 * angle2;
        (
            c::<T>(0.5) - angle2 * c::<T>(1.0 / 24.0) + a4 * c::<T>(1.0 / 720.0),
            c::<T>(1.0 / 6.0) - angle2 * c::<T>(1.0 / 120.0) + a4 * c::<T>(1.0 / 5040.0),
        )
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

/// Below this half angle (rad) [`exp_rotation`] uses its Taylor series: the first
/// dropped terms, `x⁷/5040` and `x⁸/40320`, are below 3e-16 there (f64 rounding).
pub const EXP_SERIES_HALF_ANGLE: f64 = 0.02;

/// `Exp(φ)`: the unit quaternion of the rotation vector `φ` (rad),
/// `(cos(|φ|/2), sin(|φ|/2) φ/|φ|)`; by its Taylor series for small angles (every
/// gyro step and correction of a filter at ≥ 100 Hz below 4 rad/s), which avoids
/// `sin`/`cos` with no loss of accuracy.
pub fn exp_rotation<T: Float>(phi: &Vector3<T>) -> UnitQuaternion<T> {
    let half: T = c(0.5);
    let x2 = phi.norm_squared() * half * half;
    let lim: T = c(EXP_SERIES_HALF_ANGLE);
    if x2 < lim * lim {
        // cos x = 1 − x²/2 + x⁴/24 − x⁶/720;  sin(x)/x = 1 − x²/6 + x⁴/120 − x⁶/5040
        let cos = T::one() - x2 * (c::<T>(0.5) - x2 * (c::<T>(1.0 / 24.0) - x2 * c::<T>(1.0 / 720.0)));
        let sinc = T::one() - x2 * (c::<T>(1.0 / 6.0) - x2 * (c::<T>(1.0 / 120.0) - x2 * c::<T>(1.0 / 5040.0)));
        let v = phi * (half * sinc);
        UnitQuaternion::new_unchecked(Quaternion::new(cos, v.x, v.y, v.z))
    } else {
        UnitQuaternion::from_scaled_axis(*phi)
    }
}

impl<T: Float> Mekf<T> {
    /// `P ← Φ P Φᵀ + Q` by 3×3 blocks (module docs, "Propagation"), and `q ← q ⊗ Exp(ω dt)`.
    pub(super) fn propagate(&mut self, omega: &Vector3<T>, dt: T) {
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
    }
}
