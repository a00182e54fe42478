//! The hard-iron offset: a field fixed in the body (a magnet or a magnetized part carried by
//! the vehicle) added to the earth's, estimated online from the gyro alone (parent module
//! docs, "Hard-iron offset").
//!
//! The model is the magnetometer's classic hard-iron one, `m = Rᵀ e + b` with `e` the world
//! field and `b` constant in the body frame. The gyro turns the body-frame reading of any
//! world-fixed field: over a window from `t₁` to `t₂` whose gyro rotation is `A` (body at `t₂`
//! to body at `t₁`), `m₁ − b = A (m₂ − b)`, so
//!
//! `(I − A) b = m₁ − A m₂`
//!
//! is linear in `b` and needs neither the attitude nor the earth field (its rate form,
//! `ṁ = −ω × (m − b)`, is the one of Troni & Whitcomb 2019's angular-rate calibration). Its least-squares
//! solution over the windows of the last [`HARD_IRON_MEMORY`] is `b̂`; the residuals give the
//! noise, so a field that is not body-fixed plus uniform (a magnet the body moves past, a field
//! that varies in space) shows as large residuals, not as an offset.

use super::*;

/// Length of one window of the offset's equation (s): long enough for the body to turn, short
/// enough that the gyro's bias error over it (a few °/s · 0.25 s) is far below the turn.
pub const HARD_IRON_WINDOW: f64 = 0.25;

/// Memory of the least-squares estimate (s): older windows are forgotten with this time
/// constant, so an offset that changes (a magnet taken off) is followed.
pub const HARD_IRON_MEMORY: f64 = 60.0;

/// The offset is corrected only when it is this far from zero in its own uncertainty
/// (`b̂ᵀ I b̂ / s² ≥` this; χ² with 3 dof at probability 1e-4, 21.1) ...
pub const HARD_IRON_CHI2: f64 = 21.1;

/// ... when it is larger than the field error the norm gate lets through
/// (`mag_norm_gate · |m| cos dip`: smaller offsets never take the field out of the gates, and are
/// left to them, as the field's own small differences are; the estimate's own error, about 1 % of
/// the field, is far below that) ...
///
/// ... when the windows in memory have turned the body about every axis, the smallest
/// eigenvalue of `Σ (I − A)ᵀ(I − A)` at least this (a quarter turn about each axis gives 2) ...
pub const HARD_IRON_MIN_INFO: f64 = 2.0;

/// Fewest windows (in memory, by weight) before the offset may be corrected: 2 s.
pub const HARD_IRON_MIN_WINDOWS: f64 = 8.0;

/// The residuals' std is taken as at least this fraction of the reading's norm (rounding: an f32
/// reading resolves 6e-8 of itself), so that noiseless data do not make every rounding error a change.
pub const HARD_IRON_RESOLUTION: f64 = 1e-6;

/// The online hard-iron estimate (module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct HardIron<T: Float> {
    /// gyro rotation since the window's start: body now → body at the start
    rot: UnitQuaternion<T>,
    /// the reading at the window's start
    m_start: Vector3<T>,
    /// time since the window's start (s)
    elapsed: T,
    /// a window is open
    open: bool,
    /// `Σ λ (I − A)ᵀ(I − A)`, `Σ λ (I − A)ᵀ y`, `Σ λ |y|²`, `Σ λ` over the windows in memory
    info: Matrix3<T>,
    rhs: Vector3<T>,
    yy: T,
    windows: T,
    /// the least-squares offset
    pub(super) estimate: Vector3<T>,
    /// the offset is corrected (it passed the tests of [`HARD_IRON_CHI2`] and below)
    pub(super) active: bool,
    /// the estimate's covariance, `s² (Σ (I − A)ᵀ(I − A))⁻¹`
    pub(super) cov: Matrix3<T>,
    /// time the offset has been corrected, in all (s)
    pub(super) corrected_time: T,
    /// the residuals' std per axis, `s` (the magnetometer's unit)
    pub(super) residual_std: T,
    /// time the raw reading has fit the reference's norm while the corrected one has not (s)
    gone_time: T,
}

/// Whether the symmetric `m − x I` is positive definite (Sylvester: its leading minors),
/// i.e. whether every eigenvalue of `m` exceeds `x`.
fn eigenvalues_above<T: Float>(m: &Matrix3<T>, x: T) -> bool {
    let (a, b, cc) = (m[(0, 0)] - x, m[(1, 1)] - x, m[(2, 2)] - x);
    let (d, e, f) = (m[(0, 1)], m[(0, 2)], m[(1, 2)]);
    let minor2 = a * b - d * d;
    let det = a * (b * cc - f * f) - d * (d * cc - f * e) + e * (d * f - b * e);
    a > T::zero() && minor2 > T::zero() && det > T::zero()
}

impl<T: Float> HardIron<T> {
    pub(super) fn new() -> Self {
        Self {
            rot: UnitQuaternion::identity(),
            m_start: Vector3::zeros(),
            elapsed: T::zero(),
            open: false,
            info: Matrix3::zeros(),
            rhs: Vector3::zeros(),
            yy: T::zero(),
            windows: T::zero(),
            estimate: Vector3::zeros(),
            active: false,
            cov: Matrix3::zeros(),
            corrected_time: T::zero(),
            residual_std: T::zero(),
            gone_time: T::zero(),
        }
    }

    /// The offset to take off the reading: the estimate when it is corrected, else zero.
    pub(super) fn offset(&self) -> Vector3<T> {
        if self.active { self.estimate } else { Vector3::zeros() }
    }

    /// Whether the raw reading (`raw_fits`) and the corrected one (`corrected_fits`) have the
    /// reference field's norm (called while the offset is corrected; a window that leaves it
    /// uncorrected clears the time). While the offset is corrected, a raw reading that fits when the
    /// corrected one does not, for `min_time`, is a magnet taken off: the correction ends and the
    /// estimate starts over. The window test of [`HardIron::observe`] sees that only while the
    /// body turns; this one sees it at rest and in translation too (module docs).
    pub(super) fn watch_removal(&mut self, raw_fits: bool, corrected_fits: bool, dt: T, min_time: T) {
        if self.active && raw_fits && !corrected_fits {
            self.gone_time += dt;
        } else {
            self.gone_time = T::zero();
        }
        if self.gone_time >= min_time {
            *self = Self {
                corrected_time: self.corrected_time,
                ..Self::new()
            };
        }
    }

    /// The gyro turned the body by `dq` (body after → body before) over `dt`.
    pub(super) fn turn(&mut self, dq: &UnitQuaternion<T>, dt: T) {
        if self.open {
            self.rot *= *dq;
            self.elapsed += dt;
        }
        if self.active {
            self.corrected_time += dt;
        }
    }

    /// The gyro's rotation of the open window is not known (a clipped gyro): the window is
    /// dropped, and the next reading opens a new one.
    pub(super) fn interrupt(&mut self) {
        self.open = false;
    }

    /// A reading `m`; `floor` is the smallest offset that is corrected (the norm gate's
    /// tolerance, [`HARD_IRON_CHI2`]; zero before the reference is learned: no correction).
    pub(super) fn observe(&mut self, m: &Vector3<T>, floor: T) {
        if !self.open {
            self.restart(m);
            return;
        }
        if self.elapsed < c(HARD_IRON_WINDOW) {
            return;
        }
        let a = self.rot.to_rotation_matrix().into_inner();
        let mm = Matrix3::identity() - a;
        let y = self.m_start - a * m;
        let resolution = m.norm_squared() * c::<T>(HARD_IRON_RESOLUTION * HARD_IRON_RESOLUTION);
        if self.active {
            // the newest window disagrees with the offset in use: the offset changed (a magnet
            // taken off or moved); start over
            let e = y - mm * self.estimate;
            if e.norm_squared() > c::<T>(HARD_IRON_CHI2) * self.variance(resolution) {
                *self = Self {
                    corrected_time: self.corrected_time,
                    ..Self::new()
                };
                self.restart(m);
                return;
            }
        }
        let forget = T::one() - self.elapsed / c::<T>(HARD_IRON_MEMORY);
        let forget = forget.max(T::zero());
        self.info = self.info * forget + mm.transpose() * mm;
        self.rhs = self.rhs * forget + mm.transpose() * y;
        self.yy = self.yy * forget + y.norm_squared();
        self.windows = self.windows * forget + T::one();
        // the next window starts at this reading: chained windows telescope (their sum is the
        // long baseline from the first reading to the last); the covariance below ignores the
        // shared readings' correlation and so overstates the error (module docs)
        self.restart(m);
        self.solve(floor, resolution);
        if !self.active {
            self.gone_time = T::zero();
        }
    }

    /// The residuals' variance per axis, `s² = (Σ|y|² − rhsᵀ b̂) / (3 n − 3)` (the sum of squared
    /// residuals at the least-squares solution over its degrees of freedom), at least `resolution`.
    fn variance(&self, resolution: T) -> T {
        let dof = c::<T>(3.0) * (self.windows - T::one());
        if dof <= T::zero() {
            return resolution;
        }
        ((self.yy - self.rhs.dot(&self.estimate)) / dof).max(resolution)
    }

    fn solve(&mut self, floor: T, resolution: T) {
        self.active = false;
        let informed = eigenvalues_above(&self.info, c(HARD_IRON_MIN_INFO));
        if !informed {
            return;
        }
        let Some(inv) = self.info.try_inverse() else {
            return;
        };
        self.estimate = inv * self.rhs;
        if self.windows < c(HARD_IRON_MIN_WINDOWS) {
            return;
        }
        // significant when b̂ᵀ I b̂ ≥ χ² s²
        let s2 = self.variance(resolution);
        self.cov = inv * s2;
        self.residual_std = s2.sqrt();
        let significant = (self.info * self.estimate).dot(&self.estimate) >= c::<T>(HARD_IRON_CHI2) * s2;
        let large = self.estimate.norm() >= floor;
        self.active = significant && large && floor > T::zero();
    }

    fn restart(&mut self, m: &Vector3<T>) {
        self.m_start = *m;
        self.rot = UnitQuaternion::identity();
        self.elapsed = T::zero();
        self.open = true;
    }
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;

    const DT: f64 = 0.01;

    use super::super::test_numbers::Numbers;

    /// A body, level at first, whose magnetometer reads the world field turned into the body,
    /// plus an offset, plus white noise `sigma` per axis; the estimate sees each step's `Exp(ω dt)`
    /// and reading, with floor `floor`.
    struct Body {
        est: HardIron<f64>,
        q: UnitQuaternion<f64>,
        t: f64,
        sigma: f64,
        floor: f64,
        noise: Numbers,
    }

    impl Body {
        fn new(seed: u64, sigma: f64, floor: f64) -> Self {
            let (est, q, t, noise) = (HardIron::new(), UnitQuaternion::identity(), 0.0, Numbers(seed));
            Self {
                est,
                q,
                t,
                sigma,
                floor,
                noise,
            }
        }

        /// Turn at `rate(t)` for `seconds` with the body-fixed field `offset`.
        fn run(&mut self, seconds: f64, rate: impl Fn(f64) -> Vector3<f64>, offset: Vector3<f64>) {
            let e = Vector3::new(0.3, 0.0, 0.5);
            for _ in 0..(seconds / DT).round() as usize {
                let dq = UnitQuaternion::from_scaled_axis(rate(self.t) * DT);
                self.q *= dq;
                self.t += DT;
                self.est.turn(&dq, DT);
                // uniform noise of std `sigma` per axis
                let noise = self.noise.vec3() * (self.sigma * 3f64.sqrt());
                let m = self.q.inverse_transform_vector(&e) + offset + noise;
                self.est.observe(&m, self.floor);
            }
        }
    }

    fn tumbling(t: f64) -> Vector3<f64> {
        Vector3::new(
            1.5 * (0.7 * t).sin(),
            1.2 * (0.5 * t + 1.0).sin(),
            2.0 * (0.3 * t + 2.0).sin(),
        )
    }

    /// A window whose gyro rotation is not known (a clipped gyro: the estimate sees half the
    /// turn) is dropped by `interrupt`, and the noiseless offset stays exact; seen as a turn,
    /// the wrong rotation enters the equation and the offset is off.
    #[test]
    fn an_interrupted_window_leaves_the_offset_exact() {
        let b = Vector3::new(0.05, -0.08, 0.12);
        let e = Vector3::new(0.3, 0.0, 0.5);
        let mut errors = [0.0; 2];
        for (k, interrupt) in [true, false].into_iter().enumerate() {
            let (mut est, mut q) = (HardIron::new(), UnitQuaternion::identity());
            for step in 0..2000 {
                let t = step as f64 * DT;
                let dq = UnitQuaternion::from_scaled_axis(tumbling(t) * DT);
                q *= dq;
                // from 5 s to 6 s, and 12 s to 12.5 s, the gyro reads half the rate
                let clipped = (5.0..6.0).contains(&t) || (12.0..12.5).contains(&t);
                match (clipped, interrupt) {
                    (true, true) => est.interrupt(),
                    (true, false) => est.turn(&UnitQuaternion::from_scaled_axis(tumbling(t) * DT * 0.5), DT),
                    (false, _) => est.turn(&dq, DT),
                }
                est.observe(&(q.inverse_transform_vector(&e) + b), 0.1);
            }
            errors[k] = (est.estimate - b).norm();
        }
        assert!(errors[0] < 1e-9, "interrupted: {}", errors[0]);
        assert!(errors[1] > 1e-3, "not interrupted: {}", errors[1]);
    }

    /// Without noise, the least-squares offset is the true one (the windows' equation
    /// `(I − A) b = m₁ − A m₂` holds exactly), and it is corrected when above the floor only.
    #[test]
    fn a_noiseless_offset_is_recovered_exactly_and_corrected_above_the_floor() {
        let b = Vector3::new(0.05, -0.08, 0.12);
        for (floor, corrected) in [(0.1, true), (0.2, false)] {
            let mut body = Body::new(1, 0.0, floor);
            body.run(20.0, tumbling, b);
            let est = body.est;
            assert!((est.estimate - b).norm() < 1e-9, "estimate {:?}", est.estimate);
            assert_eq!(est.active, corrected, "floor {floor} for |b| = {}", b.norm());
            assert_eq!(est.offset(), if corrected { est.estimate } else { Vector3::zeros() });
            // corrected from some time on, to the end; never when below the floor
            let t = est.corrected_time;
            assert!(
                if corrected { t > 1.0 && t < 18.0 } else { t == 0.0 },
                "corrected for {t} s"
            );
            // noiseless residuals: the variance is the resolution's, 1e-6 of the reading's norm
            // (|m| lies within |e| ± |b| = 0.583 ± 0.153)
            let (lo, hi) = (1e-6 * (0.583 - 0.153), 1e-6 * (0.583 + 0.153));
            assert!(
                est.residual_std >= lo && est.residual_std <= hi,
                "residual std {}",
                est.residual_std
            );
        }
    }

    /// A body that turns about one axis only cannot tell the offset along that axis from the
    /// field's: the information's smallest eigenvalue stays zero, nothing is corrected.
    #[test]
    fn turning_about_one_axis_only_corrects_nothing() {
        let mut body = Body::new(2, 0.001, 0.01);
        let about_z = |t: f64| Vector3::new(0.0, 0.0, 2.0 * (0.5 * t).sin());
        body.run(30.0, about_z, Vector3::new(0.1, 0.1, 0.2));
        assert!(!body.est.active);
        assert_eq!(body.est.corrected_time, 0.0);
    }

    /// With white noise σ per axis, each window's `y = m₁ − A m₂` has noise `√2 σ` per axis (A is
    /// a rotation); the residual std is that, and the estimate's error lies within its reported
    /// covariance (Mahalanobis distance below χ²(3) at 1e-4), which overstates it (chained windows).
    #[test]
    fn the_residuals_measure_the_noise_and_the_covariance_bounds_the_error() {
        let (b, sigma) = (Vector3::new(0.1, 0.0, -0.1), 0.01);
        let mut mean_d2 = 0.0;
        for seed in 3..8 {
            let mut body = Body::new(seed, sigma, 0.05);
            body.run(40.0, tumbling, b);
            let est = body.est;
            let want = 2f64.sqrt() * sigma;
            assert!(
                (est.residual_std - want).abs() < 0.15 * want,
                "residual std {}, want {want}",
                est.residual_std
            );
            let d = est.estimate - b;
            let cov_inv = est.cov.try_inverse().unwrap();
            let d2 = (cov_inv * d).dot(&d);
            assert!(d2 < HARD_IRON_CHI2, "error {d:?}, covariance {:?}", est.cov);
            mean_d2 += d2 / 5.0;
            assert!(est.active);
        }
        // the covariance is conservative: a consistent estimate's squared Mahalanobis error has
        // mean 3 (3 dof), but chained windows share a reading, whose noise enters the two with
        // opposite signs and partly cancels in the sum, which the covariance ignores; measured
        // 0.38 here, so the reported std is about 2.8 times the error's (and no more than 10 times)
        std::println!("mean squared Mahalanobis error {mean_d2}");
        assert!(
            mean_d2 > 0.03 && mean_d2 < 3.0,
            "mean squared Mahalanobis error {mean_d2}"
        );
    }

    /// When the offset changes (the magnet is taken off), the first window that disagrees with
    /// the corrected offset ends the correction, and the new (zero) offset is not corrected.
    #[test]
    fn a_changed_offset_ends_the_correction_at_once() {
        let mut body = Body::new(9, 0.005, 0.05);
        body.run(20.0, tumbling, Vector3::new(0.1, -0.1, 0.2));
        assert!(body.est.active);
        let before = body.est.corrected_time;
        body.run(2.0 * HARD_IRON_WINDOW, tumbling, Vector3::zeros());
        let est = &body.est;
        assert!(!est.active, "still corrected after the change: {:?}", est.estimate);
        // the total time corrected is kept through the restart, and grew by at most the windows
        // before the change was seen
        assert!(est.corrected_time >= before && est.corrected_time - before <= 2.0 * HARD_IRON_WINDOW + 1e-9);
        body.run(20.0, tumbling, Vector3::zeros());
        assert!(!body.est.active);
        assert!(body.est.estimate.norm() < 0.01, "new estimate {:?}", body.est.estimate);
    }

    /// A magnet taken off slowly (over 3 s) while the body is still. A window of a still body
    /// sees only the offset's own change (`A = I`: `y = m₁ − m₂`), here `|b|/12` per window, below
    /// the χ² test against the residuals' noise: the window test alone keeps the old offset for
    /// good. The norm test ends the correction once the raw reading has had the field's norm and
    /// the corrected one has not for `min_time`, and not while the corrected one has it.
    #[test]
    fn a_magnet_taken_off_slowly_at_rest_ends_the_correction_by_the_norm() {
        let e = Vector3::new(0.3f64, 0.0, 0.5);
        let (floor, min_time, ramp) = (0.05, 0.5, 3.0);
        let b = Vector3::new(0.1, -0.1, 0.2);
        let still = |_: f64| Vector3::zeros();
        let fits = |v: &Vector3<f64>| (v.norm() - e.norm()).abs() <= floor;
        for (taken_off, watched) in [(true, true), (true, false), (false, true)] {
            let mut body = Body::new(11, 0.005, floor);
            body.run(20.0, tumbling, b);
            // still for a second first, so that no open window holds a turn
            body.run(1.0, still, b);
            assert!(body.est.active);
            let mut ended_at = None;
            for k in 1..=800 {
                let t = k as f64 * DT;
                let offset = if taken_off { b * (1.0 - t / ramp).max(0.0) } else { b };
                body.run(DT, still, offset);
                let m = body.q.inverse_transform_vector(&e) + offset;
                if watched {
                    body.est
                        .watch_removal(fits(&m), fits(&(m - body.est.offset())), DT, min_time);
                }
                if !body.est.active && ended_at.is_none() {
                    ended_at = Some(t);
                }
            }
            if taken_off && watched {
                let t = ended_at.expect("the correction ends");
                assert!(t >= min_time && t <= ramp + min_time + DT, "ended after {t} s");
                assert_eq!(body.est.offset(), Vector3::zeros());
            } else {
                assert_eq!(ended_at, None, "taken off {taken_off}, watched {watched}");
            }
        }
    }

    /// The norm test counts one unbroken stretch: 0.3 s of "raw fits, corrected does not", one
    /// reading that breaks it, 0.3 s more keep the correction; 0.55 s unbroken end it.
    #[test]
    fn the_norm_test_needs_an_unbroken_stretch() {
        let mut body = Body::new(12, 0.005, 0.05);
        body.run(20.0, tumbling, Vector3::new(0.1, -0.1, 0.2));
        assert!(body.est.active);
        let est = &mut body.est;
        let steps = |s: f64| (s / DT).round() as usize;
        for _ in 0..steps(0.3) {
            est.watch_removal(true, false, DT, 0.5);
        }
        est.watch_removal(true, true, DT, 0.5);
        for _ in 0..steps(0.3) {
            est.watch_removal(true, false, DT, 0.5);
        }
        assert!(est.active, "ended by 0.6 s that were not one stretch");
        for _ in 0..steps(0.25) {
            est.watch_removal(true, false, DT, 0.5);
        }
        assert!(!est.active, "not ended by 0.55 s unbroken");
    }

    /// `eigenvalues_above` against nalgebra's symmetric eigen-decomposition, on random symmetric
    /// matrices just above and below their smallest eigenvalue and between the others, on one
    /// with two negative eigenvalues, and on a singular case exactly at its smallest
    /// (`diag(3, 2, 1)` at 1: its determinant is 0, not above).
    #[test]
    fn the_eigenvalue_test_is_the_smallest_eigenvalue() {
        let mut n = Numbers(5);
        for _ in 0..200 {
            let a = Matrix3::from_fn(|_, _| n.next());
            let m = a * a.transpose() - Matrix3::identity() * (0.5 * n.next());
            let mut l = m.symmetric_eigen().eigenvalues;
            l.as_mut_slice().sort_by(f64::total_cmp);
            for dx in [-1e-6, 1e-6] {
                let x = l[0] + dx;
                assert_eq!(eigenvalues_above(&m, x), dx < 0.0, "{m:?} at {x} (eigenvalues {l:?})");
            }
            // between the other eigenvalues too (one or two of m − x I negative: not above)
            for x in [(l[0] + l[1]) / 2.0, (l[1] + l[2]) / 2.0, l[2] + 1.0] {
                assert!(!eigenvalues_above(&m, x), "{m:?} at {x} (eigenvalues {l:?})");
            }
        }
        // positive diagonal and determinant, but two negative eigenvalues (3, −1, −1): only the
        // second leading minor (1 − 4) says so
        let m = Matrix3::new(1.0, 2.0, 0.0, 2.0, 1.0, 0.0, 0.0, 0.0, -1.0);
        assert!(!eigenvalues_above(&m, 0.0));
        let m = Matrix3::from_diagonal(&Vector3::new(3.0, 2.0, 1.0));
        assert!(!eigenvalues_above(&m, 1.0));
        assert!(eigenvalues_above(&m, 0.999));
        assert!(!eigenvalues_above(&Matrix3::zeros(), 0.0));
    }

    /// Windows older than the memory are forgotten: an offset that moves slowly (every window
    /// agrees with the estimate, so nothing restarts it) is followed, and two memories after it
    /// stopped the estimate is the new offset to a small part of the move.
    #[test]
    fn an_offset_that_moves_slowly_is_followed_within_the_memory() {
        let (b1, b2) = (Vector3::new(0.1, -0.1, 0.2), Vector3::new(0.2, -0.05, 0.15));
        let mut body = Body::new(12, 0.02, 0.05);
        body.run(30.0, tumbling, b1);
        assert!(body.est.active);
        let (t0, before) = (body.t, body.est.corrected_time);
        for k in 0..60 {
            let f = (k as f64 + 0.5) / 60.0;
            body.run(1.0, tumbling, b1 + (b2 - b1) * f);
        }
        body.run(2.0 * HARD_IRON_MEMORY, tumbling, b2);
        // followed, not restarted: corrected without a break since
        let t = body.est.corrected_time - before;
        assert!(
            body.est.active && t > body.t - t0 - 0.02,
            "corrected {t} s of {} s",
            body.t - t0
        );
        let err = (body.est.estimate - b2).norm();
        assert!(
            err < 0.2 * (b2 - b1).norm(),
            "estimate {:?}, offset {b2:?}",
            body.est.estimate
        );
        assert!(body.est.active);
    }

    /// The offset is corrected only after [`HARD_IRON_MIN_WINDOWS`] windows, even when a fast
    /// tumble informs it in a few.
    #[test]
    fn nothing_is_corrected_before_the_fewest_windows() {
        let fast = |t: f64| {
            Vector3::new(
                6.0 * (3.0 * t).sin(),
                6.0 * (2.3 * t).cos(),
                5.0 * (1.7 * t + 1.0).sin(),
            )
        };
        let mut body = Body::new(13, 0.001, 0.05);
        body.run(1.5, fast, Vector3::new(0.1, -0.1, 0.2));
        assert!(
            eigenvalues_above(&body.est.info, HARD_IRON_MIN_INFO),
            "not informed yet"
        );
        assert!(!body.est.active, "corrected after {} windows", body.est.windows);
        body.run(3.0, fast, Vector3::new(0.1, -0.1, 0.2));
        let e = &body.est;
        assert!(
            e.active,
            "not corrected after 4.5 s: {} windows, info {:?}",
            e.windows, e.info
        );
    }
}
