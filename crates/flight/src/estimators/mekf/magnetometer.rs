//! The 3-axis magnetometer's heading update, its magnetic reference and disturbance test, and
//! the 2-axis compass (parent module docs, "3-axis magnetometer", "2-axis compass"; the compass
//! is the paper's eq. (10)).

use super::*;

/// The magnetic reference is learned only from samples whose accelerometer agrees
/// with the tilt: normalized innovation squared per degree of freedom at most this
/// (`d² ≤ 9`, 99 % of consistent samples) and no noise inflation.
pub const MAG_LEARN_NIS_MAX: f64 = 4.5;

/// A compass (2 axes) is rejected when the horizontal field fraction it sees,
/// `n_x² + n_y²`, is below this (tilt beyond 60°).
pub const COMPASS_HORIZONTAL_MIN: f64 = 0.25;

/// Time constant of the low-pass of the current field's norm and dip that the gates judge (s), as VQF.
pub const MAG_CURRENT_TIME: f64 = 0.05;

/// The candidate reference counts time only while the body turns faster than this (rad/s, 20 °/s
/// as VQF): a new field seen from one attitude only may be a disturbance that moves with the body.
pub const MAG_NEW_MIN_RATE: f64 = 0.349;

/// The longest span (s) one magnetometer (or 2-axis compass) reading stands for: a slower one's
/// reading is fused with the noise density over the time since the last one, but over at most
/// this, twice the ≈ 0.25 s over which the field's errors are correlated
/// ([`Params::mag_noise_density`]), so that after a gap one reading counts no more than that
/// correlated error (about 1 % of the field) allows.
pub const MAG_READING_SPAN_MAX: f64 = 0.5;

/// Time constant (s) of the heading innovation's excess variance (module docs, "Consistency"):
/// thirty of the one-second means the gate judges, so that the variance is known to about ±25 %
/// (√(2/30)), while a room's field, seen along a path, changes over a few seconds to a minute.
pub const HEADING_EXCESS_TIME: f64 = 30.0;

/// The heading innovation's mean square counts as beyond the model's only above this many times
/// what the model expects of it: over [`HEADING_EXCESS_TIME`] it is the mean of about 30
/// independent one-second means, whose mean square has a relative std of √(2/30) = 0.26; 2 is
/// four of those above 1, so that white noise alone does not read as an error `P` does not hold
/// (1.5 did, on one of eight simulated 100-s runs in a uniform field).
pub const HEADING_EXCESS_MARGIN: f64 = 2.0;

/// A magnetometer is rejected when the horizontal fraction of the field, `n/|w|²`,
/// is below this (field within ~6° of vertical: no heading).
pub const MAG_HORIZONTAL_MIN: f64 = 0.01;

/// The learned magnetic reference and its gating state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct MagReference<T: Float> {
    /// running sum of unit field directions in the world frame
    pub(super) dir_sum_world: Vector3<T>,
    /// running sum of field norms
    pub(super) norm_sum: T,
    /// number of samples in the sums
    pub(super) count: T,
    /// time spent learning (s)
    pub(super) learn_time: T,
    /// mean norm (any unit)
    pub(super) norm: T,
    /// sin of the dip (positive: field points down)
    pub(super) sin_dip: T,
    /// cos of the dip
    pub(super) cos_dip: T,
    /// cos and sin of the heading of the horizontal field in the world frame
    pub(super) heading_cos: T,
    pub(super) heading_sin: T,
    /// continuous time the magnetometer has been gated out (s)
    pub(super) rejected_time: T,
    /// time the heading innovation gate has rejected fields that passed the other gates (s)
    pub(super) inn_rejected_time: T,
    /// low-pass norm and dip (rad) of the current field ([`MAG_CURRENT_TIME`])
    pub(super) norm_lp: T,
    pub(super) dip_lp: T,
    /// the reference dip (rad)
    pub(super) dip: T,
    /// time the field has passed the gates without a break (s)
    pub(super) undisturbed_time: T,
    /// cos of the candidate's dip when it was (re)started (its gate's scale)
    pub(super) cand_cos_dip: T,
    /// the candidate has agreed with the field this long, turning or not (s)
    pub(super) cand_still_time: T,
    /// the candidate's mean horizontal direction (world x, y of `w/|w|`)
    pub(super) dir_lp: Vector2<T>,
    /// candidate reference: norm, dip (rad), and the time the field has agreed with it while turning (s)
    pub(super) cand_norm: T,
    pub(super) cand_dip: T,
    pub(super) cand_time: T,
    /// time since the last fused magnetic reading (s)
    pub(super) since_fused: T,
    /// a magnetic reading was fused since the reset
    pub(super) ever_fused: bool,
    /// the reference heading is learned too (after a re-adoption, or when the filter started
    /// without a magnetic reading); otherwise it is [`Params::mag_declination`]
    pub(super) learn_heading: bool,
    /// the reference is the home field (the one before the first re-adoption away from it)
    pub(super) at_home: bool,
    /// the home field, kept from the re-adoption that left it (meaningful once `at_home` is false)
    pub(super) home: HomeField<T>,
    /// time the field has agreed with the home field (and not with the reference) without a break (s)
    pub(super) home_time: T,
    /// the heading innovation low-passed over [`Params::mag_innovation_mean_time`] (rad)
    pub(super) inn_mean: T,
    /// time the mean innovation has been beyond its gate without a break (s)
    pub(super) mean_rejected_time: T,
    /// away from home: the variance the heading would have without the foreign reference's
    /// fields, relative to the home field (rad²): its variance when it left, plus the gyro's
    /// process noise since
    pub(super) home_var: T,
    /// the heading innovation's mean squared beyond what the model expects of it,
    /// `ȳ² − (H P Hᵀ + r a/2)`, low-passed over [`HEADING_EXCESS_TIME`] (rad²; at most 0 where the
    /// model explains the innovations): the heading error the filter's `P` does not hold
    pub(super) heading_excess_var: T,
    /// the smallest heading variance the reference's field leaves (rad²; 0 before a fused
    /// reading): [`Params::mag_field_error`] over the horizontal field's fraction, set by each
    /// fused reading
    pub(super) heading_floor_var: T,
}

/// The home field (module docs, "3-axis magnetometer"): the reference as it was when a
/// re-adoption replaced it, its heading included.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct HomeField<T: Float> {
    pub(super) norm: T,
    pub(super) dip: T,
    pub(super) sin_dip: T,
    pub(super) cos_dip: T,
    pub(super) heading_cos: T,
    pub(super) heading_sin: T,
}

impl<T: Float> HomeField<T> {
    /// The reference's norm, dip and heading now.
    fn of(r: &MagReference<T>) -> Self {
        Self {
            norm: r.norm,
            dip: r.dip,
            sin_dip: r.sin_dip,
            cos_dip: r.cos_dip,
            heading_cos: r.heading_cos,
            heading_sin: r.heading_sin,
        }
    }

    /// Make it the reference again: its norm, dip and heading (north as it defined it).
    fn restore_into(&self, r: &mut MagReference<T>) {
        r.norm = self.norm;
        r.dip = self.dip;
        r.sin_dip = self.sin_dip;
        r.cos_dip = self.cos_dip;
        r.heading_cos = self.heading_cos;
        r.heading_sin = self.heading_sin;
    }
}

impl<T: Float> MagReference<T> {
    pub(super) fn new(declination: T) -> Self {
        let (heading_sin, heading_cos) = declination.sin_cos();
        Self {
            dir_sum_world: Vector3::zeros(),
            norm_sum: T::zero(),
            count: T::zero(),
            learn_time: T::zero(),
            norm: T::zero(),
            sin_dip: T::zero(),
            cos_dip: T::one(),
            heading_cos,
            heading_sin,
            rejected_time: T::zero(),
            inn_rejected_time: T::zero(),
            norm_lp: T::zero(),
            dip_lp: T::zero(),
            dip: T::zero(),
            undisturbed_time: T::zero(),
            cand_cos_dip: T::one(),
            cand_still_time: T::zero(),
            dir_lp: Vector2::zeros(),
            cand_norm: T::zero(),
            cand_dip: T::zero(),
            cand_time: T::zero(),
            since_fused: T::zero(),
            ever_fused: false,
            learn_heading: false,
            at_home: true,
            home: HomeField {
                norm: T::zero(),
                dip: T::zero(),
                sin_dip: T::zero(),
                cos_dip: T::one(),
                heading_cos,
                heading_sin,
            },
            home_time: T::zero(),
            inn_mean: T::zero(),
            mean_rejected_time: T::zero(),
            home_var: T::zero(),
            heading_excess_var: T::zero(),
            heading_floor_var: T::zero(),
        }
    }

    /// Start fusing against the field that is now the reference (a re-adoption): the gates'
    /// timers restart, the field counts as undisturbed.
    fn readopted(&mut self, p: &Params<T>) {
        self.undisturbed_time = p.mag_min_undisturbed_time;
        self.rejected_time = T::zero();
        self.cand_time = T::zero();
        self.cand_still_time = T::zero();
        self.home_time = T::zero();
        self.inn_mean = T::zero();
        self.mean_rejected_time = T::zero();
    }

    pub(super) fn learning(&self, p: &Params<T>) -> bool {
        self.learn_time < p.mag_ref_learn_time
    }

    /// Add one field sample (`w` = field in the world frame by the current estimate).
    pub(super) fn learn(&mut self, w: &Vector3<T>, dt: T) {
        let nrm = w.norm();
        self.dir_sum_world += w / nrm;
        self.norm_sum += nrm;
        self.count += T::one();
        self.learn_time += dt;
        let d = self.dir_sum_world / self.count;
        self.norm = self.norm_sum / self.count;
        let dn = d.norm();
        self.sin_dip = d.z / dn;
        self.cos_dip = (d.x * d.x + d.y * d.y).sqrt() / dn;
        self.dip = asin_fast(self.sin_dip);
        self.norm_lp = self.norm;
        self.dip_lp = self.dip;
        self.undisturbed_time = T::zero();
        if self.learn_heading {
            let dh = (d.x * d.x + d.y * d.y).sqrt();
            if dh > T::zero() {
                self.heading_cos = d.x / dh;
                self.heading_sin = d.y / dh;
            }
        }
    }
}

/// Below this `|y/x|` [`atan2_near_zero`] uses its series (first dropped term `t¹¹/11 < 5e-16`).
pub const ATAN_SERIES_MAX: f64 = 0.05;

/// `atan2(y, x)`, by the series of `atan(y/x)` when the angle is small (`x > 0`,
/// `|y| ≤ 0.05 x`: the usual case of an innovation), else by `atan2`.
pub fn atan2_near_zero<T: Float>(y: T, x: T) -> T {
    if x > T::zero() && y.abs() <= c::<T>(ATAN_SERIES_MAX) * x {
        let t = y / x;
        let t2 = t * t;
        // atan t = t (1 − t²/3 + t⁴/5 − t⁶/7 + t⁸/9)
        t * (T::one()
            - t2 * (c::<T>(1.0 / 3.0) - t2 * (c::<T>(1.0 / 5.0) - t2 * (c::<T>(1.0 / 7.0) - t2 * c::<T>(1.0 / 9.0)))))
    } else {
        y.atan2(x)
    }
}

/// The variance of the attitude about world down, `uᵀ P_θθ u` (`u` = world down in the body frame).
pub(super) fn heading_variance<T: Float>(p: &Matrix6<T>, u: &Vector3<T>) -> T {
    (p.fixed_view::<3, 3>(ATT, ATT) * u).dot(u)
}

/// The horizontal angle (rad) of the body-frame field `m_body` seen in the world
/// frame through `q`: `α = atan2(w_y, w_x)`, `w = R(q) m`.
pub fn mag_heading<T: Float>(q: &UnitQuaternion<T>, m_body: &Vector3<T>) -> T {
    let w = q * m_body;
    w.y.atan2(w.x)
}

/// `∂α/∂δθ` of [`mag_heading`] for `q ⊗ Exp(δθ)` (body-frame δθ): `(∂α/∂φ) R(q)` with
/// `∂α/∂φ = (−w_z w_x/n, −w_z w_y/n, 1)`, `n = w_x² + w_y²` (module docs).
pub fn mag_heading_jacobian<T: Float>(q: &UnitQuaternion<T>, m_body: &Vector3<T>) -> Vector3<T> {
    let w = q * m_body;
    let n = w.x * w.x + w.y * w.y;
    let g_world = Vector3::new(-w.z * w.x / n, -w.z * w.y / n, T::one());
    // row vector g_worldᵀ R  ⇔  column Rᵀ g_world
    q.inverse_transform_vector(&g_world)
}

/// The 2-axis compass model: the angle of the predicted reading `atan2(n_y, n_x)`, `n = R(q)ᵀ e_N`.
pub fn compass_angle<T: Float>(q: &UnitQuaternion<T>) -> T {
    let n = q.inverse_transform_vector(&Vector3::x());
    n.y.atan2(n.x)
}

/// `∂h/∂δθ` of [`compass_angle`]: `(n_x n_z, n_y n_z, −(n_x² + n_y²)) / (n_x² + n_y²)` (module docs).
pub fn compass_jacobian<T: Float>(q: &UnitQuaternion<T>) -> Vector3<T> {
    compass_jacobian_of_north(&q.inverse_transform_vector(&Vector3::x()))
}

/// [`compass_jacobian`] from the predicted body-frame north `n = R(q)ᵀ e_N`.
pub(super) fn compass_jacobian_of_north<T: Float>(n: &Vector3<T>) -> Vector3<T> {
    let h2 = n.x * n.x + n.y * n.y;
    Vector3::new(n.x * n.z / h2, n.y * n.z / h2, -T::one())
}

/// The heading row `H_θ = (∂α/∂φ) R̂` that [`Mekf::fuse_mag3`] fuses for the field `w = R̂ m`
/// in the world frame (`R̂ = r_bw`, body to world), with `∂α/∂φ = (−w_z w_x/n, −w_z w_y/n, 1)`,
/// and `1/n`, `n = w_x² + w_y²`: [`mag_heading_jacobian`] from the rotation matrix.
pub(super) fn mag_heading_row<T: Float>(w: &Vector3<T>, r_bw: &Matrix3<T>) -> (Vector3<T>, T) {
    let inv_n = T::one() / (w.x * w.x + w.y * w.y);
    let g_world = Vector3::new(-w.z * w.x * inv_n, -w.z * w.y * inv_n, T::one());
    (r_bw.transpose() * g_world, inv_n)
}

/// The white-noise variance of a reading of density² `psd` that stands for `span` (s): `psd/span`,
/// the span counted up to [`MAG_READING_SPAN_MAX`] (one reading is no surer than the field's
/// correlated error); `cached` is `psd/dt` for the fusion interval `dt`, taken as it is when the
/// span is that interval (to the bit).
#[inline]
fn reading_variance<T: Float>(psd: T, span: T, dt: T, cached: T) -> T {
    if span == dt {
        cached
    } else {
        psd / span.min(c(MAG_READING_SPAN_MAX))
    }
}

impl<T: Float> Mekf<T> {
    /// The 3-axis magnetometer update (module docs); returns whether it was fused. `dt` is the
    /// span the reading stands for, the time since the last one (module docs, "Fusion rate"):
    /// the fusion interval when every interval has a reading, longer for a slower magnetometer.
    pub(super) fn fuse_mag3(
        &mut self,
        m: &Vector3<T>,
        omega: &Vector3<T>,
        r_bw: &Matrix3<T>,
        dt: T,
        mag: &mut Rows<T>,
    ) -> bool {
        let dtc = &self.state.dtc;
        let mag_r = reading_variance(self.coef.mag_psd, dt, dtc.dt, dtc.mag_r);
        let span = dt.min(c(MAG_READING_SPAN_MAX));
        let delay_alpha = if dt == dtc.dt {
            dtc.mag_delay_alpha
        } else {
            dt / (c::<T>(MAG_DELAY_HIGHPASS_TIME) + dt)
        };
        // a body-fixed field (hard iron, module docs) is taken off once it is established; the
        // rest of the reading is the world-fixed field the gyro turns
        let delay = self.state.mag_delay.delay;
        if self.params.mag_hard_iron && !self.state.gyr_clipped {
            let mr = &self.state.mag;
            let floor = if mr.learning(&self.params) {
                T::zero()
            } else {
                self.params.mag_norm_gate * mr.norm * mr.cos_dip
            };
            let ref_norm = mr.norm;
            let hi = &mut self.state.hard_iron;
            let m_now = m - omega.cross(&(m - hi.offset())) * delay;
            hi.observe(&m_now, floor);
            if hi.active {
                // the norm gate's test on the raw and the corrected reading (floor: its tolerance)
                let fits = |v: &Vector3<T>| (v.norm() - ref_norm).abs() <= floor;
                let (raw_fits, corrected_fits) = (fits(m), fits(&(m - hi.offset())));
                hi.watch_removal(raw_fits, corrected_fits, dt, self.params.mag_min_undisturbed_time);
            }
        }
        let m = &(m - self.state.hard_iron.offset());
        // the field now, from the delayed reading: m(t) ≈ m(t − δ) − δ ω × m (module docs)
        let wxm = omega.cross(m);
        let w = r_bw * (m - wxm * delay);
        let w2 = w.norm_squared();
        let n = w.x * w.x + w.y * w.y;
        if self.state.mag.learning(&self.params) {
            if !self.state.tilt_consistent {
                // the field seen through a wrong tilt would be learned wrong: wait
                self.state.health.gated_mag += 1;
                return false;
            }
            self.state.mag.learn(&w, dt);
        } else if !self.gate_mag(&w, w2, dt, r_bw) {
            return false;
        }
        let st = &mut self.state;
        let horizontal_enough = n > c::<T>(MAG_HORIZONTAL_MIN) * w2;
        if !horizontal_enough {
            st.health.gated_mag += 1;
            return false;
        }
        // y = α_ref − α(w), wrapped: the signed angle from w's horizontal direction to the reference's
        let (rc, rs) = (st.mag.heading_cos, st.mag.heading_sin);
        let y = atan2_near_zero(w.x * rs - w.y * rc, w.x * rc + w.y * rs);
        // full Jacobian H_θ = (∂α/∂φ) R̂ (module docs): the innovation's tilt part enters S
        let (h, inv_n) = mag_heading_row(&w, r_bw);
        let ts = self.params.mag_timing_std;
        let mut r = (mag_r + ts * ts * omega.norm_squared()) * w2 * inv_n;
        if st.hard_iron.active {
            // the offset's own error turns the heading: ∂α/∂b = −(−w_y, w_x, 0) R̂ / n (module docs).
            // That error is a bias, the same in every reading until the body has turned by about
            // a radian (g turns with the body): white noise of the same effect on the heading has
            // the variance times 2τ/dt, τ = 1/|ω|, at most the estimate's memory
            let g = r_bw.transpose() * Vector3::new(-w.y, w.x, T::zero()) * inv_n;
            let tau = (T::one() / omega.norm().max(T::default_epsilon())).min(c(HARD_IRON_MEMORY));
            r += (st.hard_iron.cov * g).dot(&g) * (c::<T>(2.0) * tau / span);
        }
        // innovation gates: a field that passes the norm and dip tests but disagrees with the
        // heading is a disturbance that mimics the earth's field — unless the disagreement lasts
        // (then the heading is wrong, not the field). One reading is judged against its own
        // innovation variance; the innovation's mean over [`Params::mag_innovation_mean_time`] against the
        // mean's (module docs)
        let pt = st.p.fixed_view::<3, 3>(ATT, ATT);
        let hph = (pt * h).dot(&h);
        let s_inn = hph + r;
        let g2 = self.params.mag_innovation_gate * self.params.mag_innovation_gate;
        let a = dt / (self.params.mag_innovation_mean_time + dt);
        st.mag.inn_mean += (y - st.mag.inn_mean) * a;
        // the mean of white noise of variance r over the low-pass: r a/2 (its equivalent bandwidth)
        let gm = self.params.mag_innovation_mean_gate;
        let mean_var = hph + r * a * c::<T>(0.5);
        let mean2 = st.mag.inn_mean * st.mag.inn_mean;
        let excess = mean2 - c::<T>(HEADING_EXCESS_MARGIN) * mean_var;
        st.mag.heading_excess_var += (excess - st.mag.heading_excess_var) * (dt / (c::<T>(HEADING_EXCESS_TIME) + dt));
        let mean_off = mean2 > gm * gm * mean_var;
        if mean_off {
            st.mag.mean_rejected_time += dt;
        } else {
            st.mag.mean_rejected_time = T::zero();
        }
        let reading_off = y * y > g2 * s_inn;
        if reading_off && st.mag.inn_rejected_time < self.params.mag_innovation_gate_time {
            st.mag.inn_rejected_time += dt;
            st.health.gated_mag += 1;
            return false;
        }
        st.mag.inn_rejected_time = T::zero();
        if mean_off && st.mag.mean_rejected_time < self.params.mag_max_rejection_time {
            st.health.gated_mag += 1;
            return false;
        }
        mag.push(h, y, r);
        // the field's own error turns the heading by its fraction of the horizontal field
        // (module docs, "Consistency")
        st.mag.heading_floor_var =
            self.coef.mag_field_var / (st.mag.cos_dip * st.mag.cos_dip).max(c(MAG_HORIZONTAL_MIN));
        // s = ∂α/∂δ̂ with d = R̂ (ω × m) (module docs)
        let d = mul3v(r_bw, &wxm);
        let sens = (w.y * d.x - w.x * d.y) * inv_n;
        // the delay is the sensor's, constant: it is learned only from a field undisturbed for a while
        if st.mag.undisturbed_time >= c(MAG_DELAY_TRUST_TIME) && !st.gyr_clipped {
            st.mag_delay.update(y, sens, r, delay_alpha);
        }
        true
    }

    /// The magnetic disturbance test (module docs): whether the field `w` (world frame by the
    /// estimate, `w2 = |w|²`) may be fused; updates the reference, the candidate and the timers,
    /// and, leaving or regaining the home field, the heading variance (`r_bw` = `R(q)`).
    pub(super) fn gate_mag(&mut self, w: &Vector3<T>, w2: T, dt: T, r_bw: &Matrix3<T>) -> bool {
        let p = &self.params;
        let st = &mut self.state;
        let nrm = w2.sqrt();
        let dip = asin_fast((w.z / nrm).max(-T::one()).min(T::one()));
        let mr = &mut st.mag;
        let a = dt / (c::<T>(MAG_CURRENT_TIME) + dt);
        mr.norm_lp += (nrm - mr.norm_lp) * a;
        mr.dip_lp += (dip - mr.dip_lp) * a;
        // the norm gate is relative to the horizontal field (`|m| cos dip`): a disturbance of norm δ
        // turns the horizontal field by up to δ/(|m| cos dip), the heading error it can cause
        let (norm_lp, dip_lp) = (mr.norm_lp, mr.dip_lp);
        let consistent = |n: T, d: T, cos_d: T| {
            (norm_lp - n).abs() <= p.mag_norm_gate * n * cos_d && (dip_lp - d).abs() <= p.mag_dip_gate
        };
        let undisturbed_now = consistent(mr.norm, mr.dip, mr.cos_dip);
        // away from home, a field that agrees with the home field (and not with the reference)
        // for mag_min_undisturbed_time brings the home field back, heading included (module docs)
        if !mr.at_home && !undisturbed_now && consistent(mr.home.norm, mr.home.dip, mr.home.cos_dip) {
            mr.home_time += dt;
        } else {
            mr.home_time = T::zero();
        }
        // a candidate for a new reference: the field consistent with itself while the body turns
        if consistent(mr.cand_norm, mr.cand_dip, mr.cand_cos_dip) {
            let rate = st.rest.gyr_mean - st.bias;
            if rate.norm_squared() >= c::<T>(MAG_NEW_MIN_RATE * MAG_NEW_MIN_RATE) {
                mr.cand_time += dt;
            }
            mr.cand_still_time += dt;
            // the candidate's mean horizontal direction (the mean over its whole life, at most
            // the last mag_ref_time)
            let kd = dt / (mr.cand_still_time.min(p.mag_ref_time) + dt);
            mr.dir_lp += (Vector2::new(w.x, w.y) / nrm - mr.dir_lp) * kd;
            let k = dt / (p.mag_ref_time + dt);
            mr.cand_norm += (mr.norm_lp - mr.cand_norm) * k;
            mr.cand_dip += (mr.dip_lp - mr.cand_dip) * k;
        } else {
            mr.cand_time = T::zero();
            mr.cand_still_time = T::zero();
            mr.dir_lp = Vector2::new(w.x, w.y) / nrm;
            mr.cand_norm = mr.norm_lp;
            mr.cand_dip = mr.dip_lp;
            mr.cand_cos_dip = mr.dip_lp.cos();
        }
        if undisturbed_now {
            mr.undisturbed_time += dt;
        } else {
            mr.undisturbed_time = T::zero();
            // the environment changed: a field consistent with itself for mag_new_time while the
            // body turned, or for as long after mag_max_rejection_time of rejection, gives the
            // reference its norm and dip; the reference heading stays (module docs)
            let long_rejected = mr.rejected_time >= p.mag_max_rejection_time && mr.cand_still_time >= p.mag_new_time;
            if mr.home_time >= p.mag_min_undisturbed_time {
                // back home: the home field's norm, dip and heading (north as it was defined)
                let home = mr.home;
                home.restore_into(mr);
                mr.at_home = true;
                mr.readopted(p);
                // relative to the home field the heading is known only as well as it would be
                // without the foreign reference's fields (module docs)
                let u = r_bw.row(2).transpose();
                let more = mr.home_var - heading_variance(&st.p, &u);
                if more > T::zero() {
                    let mut ptt = st.p.fixed_view_mut::<3, 3>(ATT, ATT);
                    ptt += u * u.transpose() * more;
                }
                st.health.mag_readoptions += 1;
            } else if mr.cand_time >= p.mag_new_time || long_rejected {
                if mr.at_home {
                    mr.home = HomeField::of(mr);
                    mr.at_home = false;
                    // the heading's variance now, about world down
                    mr.home_var = heading_variance(&st.p, &r_bw.row(2).transpose());
                }
                mr.norm = mr.cand_norm;
                mr.dip = mr.cand_dip;
                let (sd, cd) = mr.dip.sin_cos();
                mr.sin_dip = sd;
                mr.cos_dip = cd;
                mr.readopted(p);
                // a new field that points further from the reference heading than a gated
                // disturbance can turn it is a new place's field: its heading is taken from the
                // estimate (no jump); closer, north stays where it was
                let (dx, dy) = (mr.dir_lp.x, mr.dir_lp.y);
                let dn = (dx * dx + dy * dy).sqrt();
                if dn > T::zero() {
                    let cos_off = (dx * mr.heading_cos + dy * mr.heading_sin) / dn;
                    if cos_off < p.mag_norm_gate.cos() {
                        mr.heading_cos = dx / dn;
                        mr.heading_sin = dy / dn;
                    }
                }
                st.health.mag_readoptions += 1;
            }
        }
        if mr.undisturbed_time >= p.mag_min_undisturbed_time && consistent(mr.norm, mr.dip, mr.cos_dip) {
            // the reference follows the undisturbed field slowly
            let k = dt / (p.mag_ref_time + dt);
            mr.norm += (mr.norm_lp - mr.norm) * k;
            let dd = (mr.dip_lp - mr.dip) * k;
            mr.dip += dd;
            // sin and cos of the dip, turned by the (tiny) step dd to first order: no sin_cos per
            // sample (the step is at most mag_dip_gate · dt/mag_ref_time, its square negligible)
            let (sd, cd) = (mr.sin_dip, mr.cos_dip);
            mr.sin_dip = sd + cd * dd;
            mr.cos_dip = cd - sd * dd;
            mr.rejected_time = (mr.rejected_time - dt - dt).max(T::zero());
            return true;
        }
        st.health.gated_mag += 1;
        mr.rejected_time += dt;
        false
    }

    /// The 2-axis compass update (module docs); returns whether it was fused. `span` is the time
    /// the reading stands for, as in [`Mekf::fuse_mag3`].
    pub(super) fn fuse_compass(&mut self, x: T, y: T, r_bw: &Matrix3<T>, span: T, rows: &mut Rows<T>) -> bool {
        let dtc = &self.state.dtc;
        let compass_r = reading_variance(self.coef.compass_psd, span, dtc.dt, dtc.compass_r);
        let st = &mut self.state;
        let nb = r_bw.row(0).transpose();
        let n2 = nb.x * nb.x + nb.y * nb.y;
        let horizontal_enough = n2 >= c::<T>(COMPASS_HORIZONTAL_MIN);
        if !horizontal_enough {
            st.health.gated_mag += 1;
            return false;
        }
        // wrap(atan2(y, x) − atan2(n_y, n_x)): the signed angle from the predicted to the measured reading
        let innovation = atan2_near_zero(nb.x * y - nb.y * x, nb.x * x + nb.y * y);
        let hj = compass_jacobian_of_north(&nb);
        // heading-only: project on the rotation about world down (u = R̂ᵀ e_D)
        let u = r_bw.row(2).transpose();
        let h = u * hj.dot(&u);
        rows.push(h, innovation, compass_r);
        // the field's own error: a compass reads the horizontal field itself (module docs, "Consistency")
        st.mag.heading_floor_var = self.coef.mag_field_var;
        true
    }
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;
    use nalgebra::UnitQuaternion;

    /// `atan2_near_zero` is `atan2` (libm's) to 1e-15 over the whole circle, on the series'
    /// edge (`|y| = 0.05 x`), on the axes and at the origin (0, as `atan2(0, 0)`).
    #[test]
    fn atan2_near_zero_is_atan2() {
        let mut cases = std::vec![(0.0f64, 0.0f64), (0.0, 1.0), (0.0, -1.0), (1.0, 0.0), (-1.0, 0.0)];
        for k in 0..720 {
            let a = (k as f64 + 0.25) * core::f64::consts::PI / 360.0;
            cases.push((3.0 * a.sin(), 3.0 * a.cos()));
        }
        for x in [1e-3, 1.0, 250.0] {
            for f in [0.05, -0.05, 0.049_999, 1e-9, -1e-9, 0.0] {
                cases.push((f * x, x));
            }
        }
        for (y, x) in cases {
            let (got, want) = (atan2_near_zero(y, x), y.atan2(x));
            assert!(
                (got - want).abs() < 1e-15,
                "atan2_near_zero({y}, {x}) = {got}, atan2 {want}"
            );
        }
    }

    /// The row `fuse_mag3` fuses is the derivative of the heading `α(R(q ⊗ Exp(δθ)) m)` it
    /// predicts, by central finite differences, tilt part included (step 1e-6), at attitudes over
    /// the whole sphere and fields of several dips.
    #[test]
    fn fused_magnetometer_row_matches_finite_differences() {
        const H: f64 = 1e-6;
        let fields = [
            Vector3::new(0.4, 0.05, 0.9),
            Vector3::new(-0.2, 0.6, -0.3),
            Vector3::new(0.7, -0.5, 0.1),
        ];
        let mut checked = 0;
        for i in 0..7 {
            for j in 0..7 {
                for k in 0..5 {
                    let q = UnitQuaternion::from_euler_angles(
                        -3.0 + 0.9 * i as f64,
                        -1.5 + 0.47 * j as f64,
                        -3.1 + 1.4 * k as f64,
                    );
                    let r_bw = q.to_rotation_matrix().into_inner();
                    for m in &fields {
                        let w = r_bw * m;
                        let n = w.x * w.x + w.y * w.y;
                        if n < 0.05 * w.norm_squared() {
                            continue;
                        }
                        let (row, inv_n) = mag_heading_row(&w, &r_bw);
                        assert!((inv_n * n - 1.0).abs() < 1e-12);
                        for a in 0..3 {
                            let mut d = Vector3::zeros();
                            d[a] = H;
                            let fp = mag_heading(&(q * UnitQuaternion::from_scaled_axis(d)), m);
                            let fm = mag_heading(&(q * UnitQuaternion::from_scaled_axis(-d)), m);
                            let fd = crate::attitude::wrap_pi(fp - fm) / (2.0 * H);
                            assert!(
                                (fd - row[a]).abs() < 1e-6,
                                "component {a} at {q:?}, m {m}: fd {fd} vs {}",
                                row[a]
                            );
                        }
                        checked += 1;
                    }
                }
            }
        }
        assert!(checked > 400, "only {checked} cases had a horizontal field");
    }

    /// The reference learned from a field is the mean of its unit directions in the world
    /// frame, `d̄ = Σ wₖ/|wₖ| / n`: its dip `asin(d̄_z/|d̄|)` (sin and cos from `d̄`), its
    /// heading `d̄_h/|d̄_h|` when the heading is learned too (kept when `d̄_h = 0`), and the mean
    /// of the norms; written out by hand on fields of unequal norms and directions.
    #[test]
    fn the_learned_reference_is_the_mean_unit_direction_and_the_mean_norm() {
        let fields = [
            Vector3::new(20.0, 2.0, 40.0),
            Vector3::new(10.0, -3.0, 25.0),
            Vector3::new(45.0, 8.0, 70.0),
            Vector3::new(18.0, 1.0, 35.0),
        ];
        for learn_heading in [false, true] {
            let mut mr = MagReference::<f64>::new(0.3);
            mr.learn_heading = learn_heading;
            let (mut sum, mut norms) = (Vector3::zeros(), 0.0);
            for (k, w) in fields.iter().enumerate() {
                mr.learn(w, 0.01);
                sum += w / w.norm();
                norms += w.norm();
                let n = (k + 1) as f64;
                let d = sum / n;
                let (dh, dn) = ((d.x * d.x + d.y * d.y).sqrt(), d.norm());
                let close = |a: f64, b: f64| (a - b).abs() < 1e-12 * b.abs().max(1.0);
                assert!(close(mr.norm, norms / n), "norm {} vs {}", mr.norm, norms / n);
                assert!(
                    close(mr.sin_dip, d.z / dn) && close(mr.cos_dip, dh / dn),
                    "dip after {n}"
                );
                assert!(
                    (mr.dip - (d.z / dn).asin()).abs() < 1e-12,
                    "dip {} vs {}",
                    mr.dip,
                    (d.z / dn).asin()
                );
                assert!((mr.learn_time - 0.01 * n).abs() < 1e-15 && mr.count == n);
                let (hc, hs) = if learn_heading {
                    (d.x / dh, d.y / dh)
                } else {
                    (0.3f64.cos(), 0.3f64.sin())
                };
                assert!(
                    close(mr.heading_cos, hc) && close(mr.heading_sin, hs),
                    "heading after {n}"
                );
            }
        }
        // a vertical field has no heading: the reference heading stays as it was
        let mut mr = MagReference::<f64>::new(0.3);
        mr.learn_heading = true;
        mr.learn(&Vector3::new(0.0, 0.0, 45.0), 0.01);
        assert_eq!(
            (mr.heading_cos, mr.heading_sin, mr.sin_dip),
            (0.3f64.cos(), 0.3f64.sin(), 1.0)
        );
    }

    const DT: f64 = 0.01;

    /// The reference heading of [`with_reference`] (deg from world x).
    const REF_HEADING: f64 = 20.0;

    /// A filter whose magnetic reference is learned: norm 50, dip 60°, heading
    /// [`REF_HEADING`], the low-passes and the candidate at the reference, undisturbed for the
    /// minimum time.
    fn with_reference() -> Mekf<f64> {
        let mut f = Mekf::new(Params::<f64>::default());
        let min_time = f.params.mag_min_undisturbed_time;
        let mr = &mut f.state.mag;
        mr.learn_time = f.params.mag_ref_learn_time;
        (mr.count, mr.norm, mr.norm_lp, mr.cand_norm) = (100.0, 50.0, 50.0, 50.0);
        mr.undisturbed_time = min_time;
        point_reference(mr, 60.0, REF_HEADING);
        f
    }

    /// Gives the reference, its low-pass and its candidate the dip `dip` and the heading
    /// `heading` (degrees).
    fn point_reference(mr: &mut MagReference<f64>, dip: f64, heading: f64) {
        let dip = dip.to_radians();
        (mr.dip, mr.dip_lp, mr.cand_dip) = (dip, dip, dip);
        (mr.sin_dip, mr.cos_dip) = dip.sin_cos();
        mr.cand_cos_dip = mr.cos_dip;
        (mr.heading_sin, mr.heading_cos) = heading.to_radians().sin_cos();
        mr.dir_lp = Vector2::new(mr.heading_cos, mr.heading_sin);
    }

    /// The world-frame field of norm `n`, dip `dip` and heading `heading` (degrees; z down).
    fn field(n: f64, dip: f64, heading: f64) -> Vector3<f64> {
        let (d, h) = (dip.to_radians(), heading.to_radians());
        Vector3::new(n * d.cos() * h.cos(), n * d.cos() * h.sin(), n * d.sin())
    }

    fn gate(f: &mut Mekf<f64>, w: &Vector3<f64>) -> bool {
        f.gate_mag(w, w.norm_squared(), DT, &nalgebra::Matrix3::identity())
    }

    /// An undisturbed field is fused and the reference follows it (module docs): the current
    /// norm and dip are low-passed with `a = dt/(MAG_CURRENT_TIME + dt)`, the reference moves
    /// towards them by `k = dt/(mag_ref_time + dt)` (the dip's sin and cos turned to first
    /// order), the undisturbed time grows by dt and the rejection time shrinks by 2 dt, down
    /// to 0. Written out by hand for one sample.
    #[test]
    fn an_undisturbed_field_is_fused_and_followed_slowly() {
        let mut f = with_reference();
        f.state.mag.rejected_time = 0.05;
        let w = field(51.0, 61.0, 3.0);
        assert!(gate(&mut f, &w), "fused");
        let (a, k) = (DT / (MAG_CURRENT_TIME + DT), DT / (f.params.mag_ref_time + DT));
        let dip0 = 60f64.to_radians();
        let norm_lp = 50.0 + (w.norm() - 50.0) * a;
        let dip_lp = dip0 + ((w.z / w.norm()).asin() - dip0) * a;
        let mr = f.state.mag;
        assert!((mr.norm_lp - norm_lp).abs() < 1e-12 && (mr.dip_lp - dip_lp).abs() < 1e-12);
        assert!(
            (mr.norm - (50.0 + (norm_lp - 50.0) * k)).abs() < 1e-12,
            "norm {}",
            mr.norm
        );
        let dd = (dip_lp - dip0) * k;
        assert!((mr.dip - (dip0 + dd)).abs() < 1e-15, "dip {}", mr.dip);
        assert!((mr.sin_dip - (dip0.sin() + dip0.cos() * dd)).abs() < 1e-15);
        assert!((mr.cos_dip - (dip0.cos() - dip0.sin() * dd)).abs() < 1e-15);
        assert!((mr.undisturbed_time - (f.params.mag_min_undisturbed_time + DT)).abs() < 1e-15);
        assert!((mr.rejected_time - 0.03).abs() < 1e-15, "rejected {}", mr.rejected_time);
        assert_eq!(f.state.health.gated_mag, 0);
        f.state.mag.rejected_time = 0.01;
        assert!(gate(&mut f, &w));
        assert_eq!(f.state.mag.rejected_time, 0.0, "floored at 0");
    }

    /// A field 20 % stronger (10 of 50 against a gate of 0.2 of the horizontal field, 5 at 60°
    /// of dip: twice the gate) or with a dip 13° off (gate 10°: 1.3 times) is rejected once its
    /// low-pass leaves the gate, at the first `n` with `D (1 − (1 − a)ⁿ) > 1` (`D` the excess in
    /// gate units), each rejected sample counted and timed. Back in the reference field it is
    /// inside the gate again at the first `n` with `D (1 − a)ⁿ ≤ 1`, and fused once it has
    /// passed the gates for `mag_min_undisturbed_time` (50 samples) without a break.
    #[test]
    fn a_disturbed_field_is_rejected_until_the_field_has_been_undisturbed_for_a_while() {
        let a = DT / (MAG_CURRENT_TIME + DT);
        let first_n = |pred: &dyn Fn(i32) -> bool| (1..1000).find(|&n| pred(n)).unwrap() as usize;
        for (w, d) in [(field(60.0, 60.0, 0.0), 2.0), (field(50.0, 73.0, 0.0), 1.3)] {
            let mut f = with_reference();
            let fused: std::vec::Vec<bool> = (0..100).map(|_| gate(&mut f, &w)).collect();
            let out = first_n(&|n| d * (1.0 - (1.0 - a).powi(n)) > 1.0) - 1;
            assert!(
                fused[..out].iter().all(|x| *x) && fused[out..].iter().all(|x| !x),
                "{w}: rejected from {:?}, want {out}",
                fused.iter().position(|x| !x)
            );
            let rejected = 100 - out;
            assert_eq!(f.state.health.gated_mag, rejected as u32);
            assert!((f.state.mag.rejected_time - rejected as f64 * DT).abs() < 1e-9);
            assert_eq!(f.state.mag.undisturbed_time, 0.0);
            let back = field(50.0, 60.0, 0.0);
            let fused: std::vec::Vec<bool> = (0..200).map(|_| gate(&mut f, &back)).collect();
            let first = fused.iter().position(|x| *x).expect("fused again");
            assert!(fused[first..].iter().all(|x| *x), "{w}: fused, then not");
            let inside = first_n(&|n| d * (1.0 - a).powi(n) <= 1.0);
            assert!(
                (inside + 48..=inside + 49).contains(&first),
                "{w}: fused again from sample {first}, inside the gate from {inside}"
            );
            assert_eq!(f.state.health.mag_readoptions, 0);
        }
    }

    /// A new field (20 % stronger, dip 55°, its heading alternating ±5° about 30° from the
    /// reference's) is adopted after `mag_new_time` (20 s) consistent with itself while the body
    /// turns faster than 20 °/s (the mean rate less the gyro bias): norm and dip from the
    /// candidate, heading the mean of the field's unit horizontal directions over the candidate's
    /// life (30° and 15° are further from the reference than the norm gate can turn it, 0.2 rad
    /// = 11.5°); a new field 5° off keeps the reference heading. Without turning, or when the
    /// turn is the gyro's bias, it is adopted only after `mag_max_rejection_time` (60 s) of rejection.
    #[test]
    fn a_new_field_is_adopted_after_its_time_with_its_norm_dip_and_heading() {
        let (turning, still) = (Vector3::new(0.0, 0.0, 0.5), Vector3::zeros());
        for (offset, rate, bias, want_s, heading_after) in [
            (30.0, turning, still, 20.0, REF_HEADING + 30.0),
            (5.0, turning, still, 20.0, REF_HEADING),
            (15.0, turning, still, 20.0, REF_HEADING + 15.0),
            (30.0, still, still, 60.0, REF_HEADING + 30.0),
            (30.0, turning, Vector3::new(0.0, 0.0, 0.3), 60.0, REF_HEADING + 30.0),
        ] {
            let mut f = with_reference();
            (f.state.rest.gyr_mean, f.state.bias) = (rate, bias);
            // the norm alternates with the heading (61 at +5°, 59 at −5°): the mean of the unit
            // directions is the middle one, a mean weighted by the norm would not be
            let w = |i: usize| {
                let e = if i.is_multiple_of(2) { 1.0 } else { -1.0 };
                field(60.0 + e, 55.0, REF_HEADING + offset + 5.0 * e)
            };
            let mut restart = None;
            let adopted = (0..8000).position(|i| {
                gate(&mut f, &w(i));
                if f.state.mag.cand_still_time == 0.0 && f.state.health.mag_readoptions == 0 {
                    restart = Some((f.state.mag.cand_norm, f.state.mag.cand_dip, i));
                }
                f.state.health.mag_readoptions > 0
            });
            let t = adopted.expect("adopted") as f64 * DT;
            assert!(
                t >= want_s && t < want_s + 0.5,
                "offset {offset}, rate {rate}, bias {bias}: adopted at {t} s"
            );
            // the candidate restarted when the low-passed field left its gate, at (n_r, d_r), and
            // followed the field with the 20-s constant since: 60 + (n_r − 60)(1 − k)^N
            let (n_r, d_r, since) = restart.expect("the candidate restarted");
            let k = DT / (f.params.mag_ref_time + DT);
            let decay = (1.0 - k).powi((adopted.unwrap() - since) as i32);
            let d55 = 55f64.to_radians();
            let (want_n, want_d) = (60.0 + (n_r - 60.0) * decay, d55 + (d_r - d55) * decay);
            let mr = f.state.mag;
            assert!(
                (mr.norm - want_n).abs() < 0.05 && (mr.dip - want_d).abs() < 1e-3,
                "norm {} dip {} want {want_n} {want_d}",
                mr.norm,
                mr.dip
            );
            let h = mr.heading_sin.atan2(mr.heading_cos).to_degrees();
            assert!(
                (h - heading_after).abs() < 0.05,
                "reference heading {h}, want {heading_after}"
            );
            assert!(gate(&mut f, &w(0)), "the new field is fused");
            assert_eq!(f.state.health.mag_readoptions, 1);
        }
    }

    /// With the hard-iron offset corrected, the heading noise adds the offset's error as a
    /// bias correlated over `τ = 1/|ω|` (at most `HARD_IRON_MEMORY`): `g C_b gᵀ · 2τ/dt`, with
    /// `g = ∂α/∂b` taken here by central differences of the heading of `R̂ (m − b)` in `b` (the
    /// reading taken off the offset, no delay), for a turning and a still body.
    #[test]
    fn the_hard_iron_offsets_error_enters_the_heading_noise_as_a_correlated_bias() {
        let q = UnitQuaternion::from_euler_angles(0.2, -0.3, 0.4);
        let r_bw = q.to_rotation_matrix().into_inner();
        let b = Vector3::new(4.0, -3.0, 2.0);
        let cov = Matrix3::new(0.5, 0.1, 0.0, 0.1, 0.3, -0.05, 0.0, -0.05, 0.4);
        let earth = r_bw.transpose() * field(50.0, 60.0, REF_HEADING + 5.0);
        let heading = |bb: &Vector3<f64>| {
            let w = r_bw * (earth + b - bb);
            w.y.atan2(w.x)
        };
        let step = 1e-5;
        let g = Vector3::from_fn(|i, _| {
            let e = Vector3::ith(i, step);
            (heading(&(b + e)) - heading(&(b - e))) / (2.0 * step)
        });
        for (omega, tau) in [
            (Vector3::new(0.2, -0.3, 0.5), 1.0 / 0.38f64.sqrt()),
            (Vector3::zeros(), HARD_IRON_MEMORY),
        ] {
            let noise = |hard_iron: bool| {
                let mut f = with_reference();
                f.state.mag_delay.delay = 0.0;
                f.state.dtc.refresh(&f.params, &f.coef, DT);
                // a P so large that the innovation gates pass the 5° reading
                for i in 0..3 {
                    f.state.p[(ATT + i, ATT + i)] = 1.0;
                }
                if hard_iron {
                    let hi = &mut f.state.hard_iron;
                    (hi.active, hi.estimate, hi.cov) = (true, b, cov);
                }
                // the same corrected field in both: the offset's reading with the correction,
                // the earth's alone without it
                let reading = if hard_iron { earth + b } else { earth };
                let mut rows = Rows::new();
                assert!(f.fuse_mag3(&reading, &omega, &r_bw, DT, &mut rows), "fused");
                rows.r[0]
            };
            let want = (cov * g).dot(&g) * 2.0 * tau / DT;
            let got = noise(true) - noise(false);
            assert!(
                (got / want - 1.0).abs() < 1e-6,
                "|ω| {}: {got:e} vs {want:e}",
                omega.norm()
            );
        }
    }

    /// One `fuse_mag3` (module docs, "3-axis magnetometer"): the reading is carried forward by the
    /// delay estimate, `w = R̂ (m − δ̂ ω × m)`; the row is [`mag_heading_jacobian`] of that field,
    /// the innovation the reference heading minus `atan2(w_y, w_x)`, the noise `(σ_m²/dt + σ_t²
    /// |ω|²) |w|²/(w_x² + w_y²)`; once the field has been undisturbed for
    /// [`MAG_DELAY_TRUST_TIME`] the delay is updated with the sensitivity `∂α/∂δ` taken here by
    /// central finite differences of the heading in `δ`. An innovation beyond the gate is refused
    /// and counted, until such refusals have lasted `mag_innovation_gate_time` (the fused one
    /// restarts that time); a field within 6° of vertical is refused; while learning, a sample
    /// whose tilt is not consistent is refused.
    #[test]
    fn the_magnetometer_update_fuses_the_heading_with_its_documented_noise() {
        let q = UnitQuaternion::from_euler_angles(0.2, -0.3, 0.4);
        let r_bw = q.to_rotation_matrix().into_inner();
        let omega = Vector3::new(0.2, -0.3, 0.5);
        let delay = 0.01;
        // the body reading of a field 15° east of the reference heading, 60° of dip
        let m = r_bw.transpose() * field(50.0, 60.0, REF_HEADING + 15.0);
        let w_of = |d: f64| r_bw * (m - omega.cross(&m) * d);
        let heading = |w: &Vector3<f64>| w.y.atan2(w.x);
        let w = w_of(delay);
        let p = Params::<f64>::default();
        let (sm, st) = (p.mag_noise_density, p.mag_timing_std);
        let want_r = (sm * sm / DT + st * st * omega.norm_squared()) * w.norm_squared() / (w.x * w.x + w.y * w.y);
        let h = mag_heading_jacobian(&q, &(m - omega.cross(&m) * delay));
        // P = r/|h|² I makes H P Hᵀ = r: the 15° innovation (ν² = 0.07) passes the gate on
        // S = 2r (4² · 0.04), but not on r, r², or without the gate's factor 4²
        let ready = |undisturbed: f64| {
            let mut f = with_reference();
            f.state.mag.undisturbed_time = undisturbed;
            f.state.mag_delay.delay = delay;
            f.state.dtc.refresh(&f.params, &f.coef, DT);
            for i in 0..3 {
                f.state.p[(ATT + i, ATT + i)] = want_r / h.norm_squared();
            }
            f
        };
        for trusted in [false, true] {
            let mut f = ready(if trusted { MAG_DELAY_TRUST_TIME } else { 1.0 });
            let before = f.state.mag_delay;
            let mut rows = Rows::new();
            assert!(f.fuse_mag3(&m, &omega, &r_bw, DT, &mut rows), "fused");
            assert_eq!(rows.n, 1);
            let want_y = crate::attitude::wrap_pi(REF_HEADING.to_radians() - heading(&w));
            assert!((rows.y[0] - want_y).abs() < 1e-12, "y {} vs {want_y}", rows.y[0]);
            assert!((rows.h[0] - h).norm() < 1e-12, "row {} vs {h}", rows.h[0]);
            assert!((rows.r[0] / want_r - 1.0).abs() < 1e-12, "r {} vs {want_r}", rows.r[0]);
            let step = 1e-6;
            let sens = (heading(&w_of(delay + step)) - heading(&w_of(delay - step))) / (2.0 * step);
            let mut want = before;
            if trusted {
                want.update(rows.y[0], sens, rows.r[0], f.state.dtc.mag_delay_alpha);
                assert!(want.delay != before.delay, "the case must move the delay");
            }
            let got = f.state.mag_delay;
            assert!(
                (got.delay - want.delay).abs() < 1e-9 * want.delay.abs().max(1e-6)
                    && (got.var / want.var - 1.0).abs() < 1e-6,
                "trusted {trusted}: delay {got:?} vs {want:?}"
            );
        }
        // 40° off the reference heading against a tight P: refused and counted until 2 s of it
        // (the reading gate alone: the mean-innovation gate, tested below, is off)
        let m40 = r_bw.transpose() * field(50.0, 60.0, REF_HEADING + 40.0);
        let mut f = ready(1.0);
        f.params.mag_innovation_mean_gate = 1e5;
        for i in 0..3 {
            f.state.p[(ATT + i, ATT + i)] = 1e-6;
        }
        let steps = (f.params.mag_innovation_gate_time / DT).round() as usize;
        let zero = Vector3::zeros();
        let fused: std::vec::Vec<bool> = (0..steps + 3)
            .map(|_| f.fuse_mag3(&m40, &zero, &r_bw, DT, &mut Rows::new()))
            .collect();
        let first = fused.iter().position(|x| *x).expect("fused after the gate time");
        assert!(
            (steps..=steps + 1).contains(&first),
            "fused from {first}, gate time {steps} samples"
        );
        // fusing it restarts the gate's time (here nothing corrects the heading)
        assert_eq!(fused.iter().filter(|x| **x).count(), 1, "{fused:?}");
        assert_eq!(f.state.health.gated_mag as usize, steps + 2);
        // a field 5° from vertical (reference dip 85°): refused and counted
        let mut f = ready(1.0);
        point_reference(&mut f.state.mag, 85.0, REF_HEADING);
        let steep = r_bw.transpose() * field(50.0, 85.0, 0.0);
        assert!(!f.fuse_mag3(&steep, &zero, &r_bw, DT, &mut Rows::new()));
        assert_eq!(f.state.health.gated_mag, 1);
        // 6° from vertical (n = 1.09 % of |w|², the limit 1 %) it is fused, whichever way the
        // horizontal field points (10° and 80°: either component nearly all of it)
        for heading in [10.0, 80.0] {
            let mut f = ready(1.0);
            point_reference(&mut f.state.mag, 84.0, heading);
            let steep = r_bw.transpose() * field(50.0, 84.0, heading);
            assert!(
                f.fuse_mag3(&steep, &zero, &r_bw, DT, &mut Rows::new()),
                "heading {heading}"
            );
        }

        // learning: refused (and counted) without a consistent tilt, learned and fused with one
        let mut f = Mekf::new(Params::<f64>::default());
        f.state.dtc.refresh(&f.params, &f.coef, DT);
        assert!(!f.fuse_mag3(&m, &zero, &r_bw, DT, &mut Rows::new()));
        assert_eq!((f.state.health.gated_mag, f.state.mag.count), (1, 0.0));
        f.state.tilt_consistent = true;
        assert!(f.fuse_mag3(&m, &zero, &r_bw, DT, &mut Rows::new()));
        assert_eq!((f.state.health.gated_mag, f.state.mag.count), (1, 1.0));
    }

    /// The mean-innovation gate (module docs): the mean is the low-pass `ȳ ← ȳ + a (y − ȳ)`,
    /// `a = dt/(τ + dt)`; a reading that passes the reading gate is refused while
    /// `ȳ² > g_m² (H P Hᵀ + r a/2)`, for at most `mag_max_rejection_time`. Checked on either side
    /// of the bound (±0.1 %) from the closed forms, and at the time limit.
    #[test]
    fn the_mean_innovation_gate_judges_the_low_passed_innovation_against_its_own_sigma() {
        let q = UnitQuaternion::from_euler_angles(0.1, -0.2, 0.3);
        let r_bw = q.to_rotation_matrix().into_inner();
        let zero = Vector3::zeros();
        // a field 15° east of the reference heading (the reading gate passes it on S = 2r)
        let m = r_bw.transpose() * field(50.0, 60.0, REF_HEADING + 15.0);
        let w = r_bw * m;
        let p = Params::<f64>::default();
        let r = p.mag_noise_density * p.mag_noise_density / DT * w.norm_squared() / (w.x * w.x + w.y * w.y);
        let h = mag_heading_jacobian(&q, &m);
        let p_att = r / h.norm_squared();
        let y = crate::attitude::wrap_pi(REF_HEADING.to_radians() - w.y.atan2(w.x));
        let a = DT / (p.mag_innovation_mean_time + DT);
        let bound = p.mag_innovation_mean_gate * (p_att * h.norm_squared() + r * a / 2.0).sqrt();
        // the filter with `ȳ` set so that after this reading it is `after`
        let ready = |after: f64, rejected_for: f64| {
            let mut f = with_reference();
            f.state.mag.undisturbed_time = 1.0;
            f.state.mag_delay.delay = 0.0;
            f.state.dtc.refresh(&f.params, &f.coef, DT);
            for i in 0..3 {
                f.state.p[(ATT + i, ATT + i)] = p_att;
            }
            f.state.mag.inn_mean = (after - a * y) / (1.0 - a);
            f.state.mag.mean_rejected_time = rejected_for;
            f
        };
        // from 0, one reading moves the mean by a y
        let mut f = ready(a * y, 0.0);
        f.state.mag.inn_mean = 0.0;
        assert!(
            f.fuse_mag3(&m, &zero, &r_bw, DT, &mut Rows::new()),
            "a first reading is fused"
        );
        assert!(
            (f.state.mag.inn_mean - a * y).abs() < 1e-15,
            "ȳ {} vs a y {}",
            f.state.mag.inn_mean,
            a * y
        );
        for (after, fused) in [(bound * 0.999, true), (bound * 1.001, false), (-bound * 1.001, false)] {
            let mut f = ready(after, 0.0);
            let got = f.fuse_mag3(&m, &zero, &r_bw, DT, &mut Rows::new());
            assert!((f.state.mag.inn_mean - after).abs() < 1e-12 * bound);
            assert_eq!(got, fused, "ȳ = {:.4} of the bound", after / bound);
            assert_eq!(f.state.mag.mean_rejected_time, if fused { 0.0 } else { DT });
        }
        // beyond the bound for the whole time limit: taken as right
        let limit = p.mag_max_rejection_time;
        let mut f = ready(bound * 1.05, limit - 1.5 * DT);
        assert!(
            !f.fuse_mag3(&m, &zero, &r_bw, DT, &mut Rows::new()),
            "just before the limit"
        );
        let next = f.state.mag.inn_mean + a * (y - f.state.mag.inn_mean);
        assert!(
            next.abs() > bound,
            "the next reading's mean must still be beyond the bound"
        );
        assert!(f.fuse_mag3(&m, &zero, &r_bw, DT, &mut Rows::new()), "at the limit");
    }

    /// One `fuse_compass` (eq. (10), module docs "2-axis compass"): the innovation is the angle
    /// from the predicted reading `n = R̂ᵀ e_N` to the measured one, `wrap(atan2(y, x) −
    /// atan2(n_y, n_x))`, the row the derivative of [`compass_angle`] (central differences)
    /// projected on the rotation about world down, `u (H·u)` with `u = R̂ᵀ e_D`, the noise
    /// `compass_density²/dt`. A body pitched 70° (north's horizontal fraction 0.12, below
    /// [`COMPASS_HORIZONTAL_MIN`]) is refused and counted; at 55° (0.33) it is fused.
    #[test]
    fn the_compass_update_fuses_the_heading_about_world_down() {
        let mut f = Mekf::new(Params::<f64>::default());
        f.state.dtc.refresh(&f.params, &f.coef, DT);
        let q = UnitQuaternion::from_euler_angles(0.2, -0.3, 0.4);
        let r_bw = q.to_rotation_matrix().into_inner();
        // the reading of a body turned 2° further, at another scale (the compass's units)
        let n_true = UnitQuaternion::from_euler_angles(0.2, -0.3, 0.4 + 2f64.to_radians())
            .inverse_transform_vector(&Vector3::x());
        let (x, y) = (0.7 * n_true.x, 0.7 * n_true.y);
        let mut rows = Rows::new();
        assert!(f.fuse_compass(x, y, &r_bw, DT, &mut rows));
        let nb = q.inverse_transform_vector(&Vector3::x());
        let want = crate::attitude::wrap_pi(y.atan2(x) - nb.y.atan2(nb.x));
        assert!((rows.y[0] - want).abs() < 1e-12, "innovation {} vs {want}", rows.y[0]);
        assert!(want.abs() > 1e-2, "the case must be informative");
        // the model's derivative by central differences (step 1e-6), projected
        let u = q.inverse_transform_vector(&Vector3::z());
        let hj = Vector3::from_fn(|a, _| {
            let d = Vector3::from_fn(|i, _| if i == a { 1e-6 } else { 0.0 });
            let plus = compass_angle(&(q * UnitQuaternion::from_scaled_axis(d)));
            let minus = compass_angle(&(q * UnitQuaternion::from_scaled_axis(-d)));
            crate::attitude::wrap_pi(plus - minus) / 2e-6
        });
        let h = u * hj.dot(&u);
        assert!((rows.h[0] - h).norm() < 1e-7, "row {} vs {h}", rows.h[0]);
        let d = f.params.compass_noise_density;
        assert!((rows.r[0] / (d * d / DT) - 1.0).abs() < 1e-12);
        for (pitch, fused) in [(70.0, false), (55.0, true)] {
            let q = UnitQuaternion::from_euler_angles(0.0, f64::to_radians(pitch), 0.3);
            let r_bw = q.to_rotation_matrix().into_inner();
            let gated = f.state.health.gated_mag;
            assert_eq!(
                f.fuse_compass(1.0, 0.2, &r_bw, DT, &mut Rows::new()),
                fused,
                "pitch {pitch}"
            );
            assert_eq!(f.state.health.gated_mag, gated + u32::from(!fused));
        }
    }

    /// A reading that stands for a longer span than the fusion interval (a slower sensor, module
    /// docs "Fusion rate") has the density's variance over that span, `psd/span`, up to
    /// [`MAG_READING_SPAN_MAX`]; over the interval itself the cached `psd/dt`. Checked on the
    /// compass's row and on the 3-axis reading's (its heading row: `r` times `|w|²/(w_x² + w_y²)`).
    #[test]
    fn a_reading_s_noise_is_the_density_over_the_span_it_stands_for() {
        let q = UnitQuaternion::from_euler_angles(0.1, -0.2, 0.3);
        let r_bw = q.to_rotation_matrix().into_inner();
        let zero = Vector3::zeros();
        let p = Params::<f64>::default();
        let compass_psd = p.compass_noise_density * p.compass_noise_density;
        let mag_psd = p.mag_noise_density * p.mag_noise_density;
        let m = r_bw.transpose() * field(50.0, 60.0, REF_HEADING);
        let w = r_bw * m;
        let horizontal = w.norm_squared() / (w.x * w.x + w.y * w.y);
        for (span, counted) in [(DT, DT), (10.0 * DT, 10.0 * DT), (2.0, MAG_READING_SPAN_MAX)] {
            let mut f = Mekf::new(Params::<f64>::default());
            f.state.dtc.refresh(&f.params, &f.coef, DT);
            let mut rows = Rows::new();
            assert!(f.fuse_compass(1.0, 0.2, &r_bw, span, &mut rows));
            let want = compass_psd / counted;
            assert!(
                (rows.r[0] - want).abs() <= 1e-12 * want,
                "compass, span {span}: {} vs {want}",
                rows.r[0]
            );
            let mut f = with_reference();
            f.state.mag.undisturbed_time = 1.0;
            f.state.mag_delay.delay = 0.0;
            f.state.dtc.refresh(&f.params, &f.coef, DT);
            let mut rows = Rows::new();
            assert!(f.fuse_mag3(&m, &zero, &r_bw, span, &mut rows), "3-axis, span {span}");
            let want = mag_psd / counted * horizontal;
            assert!(
                (rows.r[0] - want).abs() <= 1e-12 * want,
                "3-axis, span {span}: {} vs {want}",
                rows.r[0]
            );
        }
    }
}
