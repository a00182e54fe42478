//! A gyro at the end of its range (parent module docs, "Gyro clipping"): the reading of an axis
//! whose true rate exceeds the sensor's full scale stays at the full scale, so the attitude the
//! gyro integrates (the paper's kinematics, eq. (3)) falls behind by the excess, in one
//! direction, for as long as the motion lasts. Nothing in the reading says by how much; what
//! the filter can do is know it: the attitude's variance about that axis grows with the clipped
//! time, so the accelerometer and the magnetometer take the attitude back afterwards at the gain
//! that error needs, and their gates do not refuse them as disturbed.

use super::*;

/// A magnitude the gyro's largest reading so far keeps, to the bit, for this many samples in a
/// row is taken as the gyro's range when [`Params::gyr_range`] is 0 (learned). A smooth rate stays
/// within a sensor's resolution of its peak for a sample or two; BROAD's 14 trials (286 Hz,
/// a 16-bit gyro) show at most 4 at a new largest magnitude, and a clipped axis keeps its value
/// for as long as the motion exceeds the range (RepoIMU's T-stick trials at 7.36 rad/s: tens of
/// samples at 100 Hz).
pub const GYR_CLIP_REPEATS: u32 = 8;

/// A flat top below this (rad/s; 125 °/s, the smallest range of common MEMS gyros) is a steady
/// turn, not a range: a turntable, or a simulated constant rate, keeps its reading to the bit too.
pub const GYR_RANGE_MIN: f64 = 2.18;

/// Relative tolerance of "at the range": an axis within this fraction of the range is clipped,
/// one beyond the range by more than it shows that the learned range was none (a 16-bit gyro's
/// two ends differ by one code, 3e-5 of the range).
pub const GYR_CLIP_TOL: f64 = 1e-3;

/// Std of the true rate beyond the range while an axis is clipped, as a multiple of the range.
/// The excess is unknown; a sensor is chosen for its vehicle's motion, so a rate beyond twice
/// its range is a misconfigured sensor, and a std of one range makes such a motion a 1σ event.
/// It is a bias while it lasts, so the angle's std grows as this rate times the clipped time.
pub const GYR_CLIP_EXCESS: f64 = 1.0;

/// The gyro's range at each end of each axis, known or learned, and the clipped stretch of each
/// axis. The ends are learned apart (`2i` is axis `i`'s positive end, `2i + 1` its negative one):
/// a gyro whose output is calibrated reads its full scale through its own per-axis scale factor
/// and offset, so its six ends differ by a percent or two, more than [`GYR_CLIP_TOL`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct GyroRange<T: Float> {
    /// the range in use at each end (rad/s; 0: none known)
    range: [T; 6],
    /// the range is the parameter's (not learned)
    fixed: bool,
    /// some end has a range
    any_range: bool,
    /// the largest magnitude each end has read so far, and for how many samples in a row its
    /// axis has read it
    peak: [T; 6],
    repeats: [u32; 6],
    /// how long each axis has been at the range without a break (s)
    stretch: Vector3<T>,
    /// the attitude variance the clipped samples since the last fusion add, per body axis (rad²)
    pending: Vector3<T>,
    /// a sample since the last fusion was clipped
    clipped: bool,
}

impl<T: Float> GyroRange<T> {
    /// `range` is [`Params::gyr_range`]: > 0 the sensor's range at every end (above any rate:
    /// none), 0 to learn each end's.
    pub(super) fn new(range: T) -> Self {
        let fixed = range > T::zero();
        Self {
            range: [if fixed { range } else { T::zero() }; 6],
            fixed,
            any_range: fixed,
            peak: [T::zero(); 6],
            repeats: [0; 6],
            stretch: Vector3::zeros(),
            pending: Vector3::zeros(),
            clipped: false,
        }
    }

    /// The range in use at axis `axis`' positive (`negative` false) or negative end (rad/s), if one
    /// is known.
    #[cfg(test)]
    pub(super) fn range(&self, axis: usize, negative: bool) -> Option<T> {
        let r = self.range[2 * axis + usize::from(negative)];
        (r > T::zero()).then_some(r)
    }

    /// One usable gyro reading `g` (rad/s) over `dt`: returns whether an axis is at its end's
    /// range, and gathers the variance its clipped time adds (for [`GyroRange::take`]).
    pub(super) fn observe(&mut self, g: &Vector3<T>, dt: T) -> bool {
        let p = &self.peak;
        if !self.any_range && g.x < p[0] && -g.x < p[1] && g.y < p[2] && -g.y < p[3] && g.z < p[4] && -g.z < p[5] {
            // the usual sample: every axis inside its two ends' largest so far, and no range known
            self.repeats = [0; 6];
            return false;
        }
        let end = |v: T, i: usize| if v < T::zero() { (2 * i + 1, -v) } else { (2 * i, v) };
        let ends = [end(g.x, 0), end(g.y, 1), end(g.z, 2)];
        let tol: T = c(GYR_CLIP_TOL);
        let mut clipped = false;
        for (i, &(e, m)) in ends.iter().enumerate() {
            // the other end of the axis is not read now: its run is broken
            self.repeats[e ^ 1] = 0;
            if !self.fixed {
                if m > self.peak[e] {
                    self.peak[e] = m;
                    self.repeats[e] = 1;
                } else if m == self.peak[e] {
                    self.repeats[e] = self.repeats[e].saturating_add(1);
                } else {
                    self.repeats[e] = 0;
                }
                if self.range[e] > T::zero() && m > self.range[e] * (T::one() + tol) {
                    // a reading beyond it: that was not the range
                    self.range[e] = T::zero();
                    self.any_range = self.range.iter().any(|&r| r > T::zero());
                }
                if self.range[e] == T::zero() && self.repeats[e] >= GYR_CLIP_REPEATS && self.peak[e] >= c(GYR_RANGE_MIN)
                {
                    self.range[e] = self.peak[e];
                    self.any_range = true;
                    // the flat top began `repeats` samples ago: the axis has been clipped since,
                    // and the angle error of that time is the variance's first part
                    let sigma = self.peak[e] * c::<T>(GYR_CLIP_EXCESS);
                    let t = dt * c::<T>(f64::from(self.repeats[e] - 1));
                    self.stretch[i] = t;
                    self.pending[i] += sigma * sigma * t * t;
                }
            }
            let range = self.range[e];
            if range > T::zero() && m >= range * (T::one() - tol) {
                // the angle's std is σ·t over the stretch: its variance grows by σ²((t + dt)² − t²)
                let sigma = range * c::<T>(GYR_CLIP_EXCESS);
                let t = self.stretch[i];
                self.pending[i] += sigma * sigma * dt * (t + t + dt);
                self.stretch[i] = t + dt;
                clipped = true;
            } else {
                self.stretch[i] = T::zero();
            }
        }
        self.clipped |= clipped;
        clipped
    }

    /// The variance gathered since the last fusion, and a fresh start; `None` when no sample was
    /// clipped.
    pub(super) fn take(&mut self) -> Option<Vector3<T>> {
        if !self.clipped {
            return None;
        }
        self.clipped = false;
        Some(core::mem::replace(&mut self.pending, Vector3::zeros()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const DT: f64 = 0.01;

    fn feed(r: &mut GyroRange<f64>, g: Vector3<f64>, n: usize) -> usize {
        (0..n).filter(|_| r.observe(&g, DT)).count()
    }

    /// A flat top of [`GYR_CLIP_REPEATS`] samples is the range; the samples of the flat top
    /// before that count as clipped: after `n` samples at the range the variance gathered is
    /// `(σ n dt)²`, the closed form of an angle error growing at σ for `n dt`.
    #[test]
    fn a_flat_top_is_learned_as_the_range_and_its_time_counts_from_its_start() {
        let mut r = GyroRange::new(0.0);
        assert_eq!(feed(&mut r, Vector3::new(1.0, -2.0, 0.5), 1), 0);
        let top = Vector3::new(0.3, -7.36, 1.0);
        let n = 20;
        let clipped = feed(&mut r, top, n);
        assert_eq!(
            clipped,
            n - (GYR_CLIP_REPEATS as usize - 1),
            "clipped from the learning sample on"
        );
        assert_eq!(r.range(1, true), Some(7.36));
        assert_eq!(r.range(1, false), None, "the other end is its own");
        let v = r.take().expect("clipped samples");
        let want = (7.36 * GYR_CLIP_EXCESS * n as f64 * DT).powi(2);
        assert!((v.y - want).abs() <= 1e-12 * want, "{} vs {want}", v.y);
        assert_eq!((v.x, v.z), (0.0, 0.0));
        assert_eq!(r.take(), None, "taken once");
    }

    /// A peak held for fewer samples is a smooth rate's, not a range, and so is a slow steady turn;
    /// a reading beyond a learned range means it was none.
    #[test]
    fn a_short_peak_is_no_range_and_a_larger_reading_forgets_one() {
        let mut r = GyroRange::new(0.0);
        assert_eq!(feed(&mut r, Vector3::new(0.0, 0.5, 0.0), 100), 0, "a steady 0.5 rad/s");
        assert_eq!(r.range(1, false), None);
        let short = GYR_CLIP_REPEATS as usize - 1;
        assert_eq!(feed(&mut r, Vector3::new(0.0, 0.0, 3.4), short), 0);
        assert_eq!(feed(&mut r, Vector3::new(0.0, 0.0, 3.0), 1), 0);
        assert_eq!(feed(&mut r, Vector3::new(0.0, 0.0, 3.4), short), 0);
        assert_eq!(r.range(2, false), None);
        feed(&mut r, Vector3::new(3.4, 0.0, 0.0), 10);
        assert_eq!(r.range(0, false), Some(3.4));
        assert_eq!(
            feed(&mut r, Vector3::new(3.41, 0.0, 0.0), 1),
            0,
            "beyond the range by 0.3 %"
        );
        assert_eq!(r.range(0, false), None);
    }

    /// Each end is learned on its own: a calibrated gyro's ends differ by a percent or two (here
    /// x+ 7.47, x− 7.29, y+ 7.21), and each is clipped at its own level once its flat top is seen;
    /// a rate at one end's level does not clip the other, and an axis whose reading alternates
    /// between its two ends' peaks is no flat top.
    #[test]
    fn each_end_of_each_axis_has_its_own_range() {
        let mut r = GyroRange::new(0.0);
        let n = 12;
        for (g, axis, negative, level) in [
            (Vector3::new(7.47, 1.0, 0.0), 0, false, 7.47),
            (Vector3::new(-7.29, 1.0, 0.0), 0, true, 7.29),
            (Vector3::new(0.5, 7.21, 0.0), 1, false, 7.21),
        ] {
            let clipped = feed(&mut r, g, n);
            assert_eq!(clipped, n - (GYR_CLIP_REPEATS as usize - 1), "{g:?}");
            assert_eq!(r.range(axis, negative), Some(level));
            let v = r.take().expect("clipped samples");
            let want = (level * GYR_CLIP_EXCESS * n as f64 * DT).powi(2);
            assert!((v[axis] - want).abs() <= 1e-12 * want, "{} vs {want}", v[axis]);
        }
        // x+ at x−'s level is 2.4 % below its own range: not clipped; y− has learned nothing
        assert_eq!(feed(&mut r, Vector3::new(7.29, 0.0, 0.0), 1), 0);
        assert_eq!(feed(&mut r, Vector3::new(0.0, -7.21, 0.0), 1), 0);
        assert_eq!(r.range(1, true), None);
        // z alternating between ±3.0 (each end's peak) is read at neither end twice in a row
        let mut alt = GyroRange::new(0.0);
        for k in 0..40 {
            let z = if k % 2 == 0 { 3.0 } else { -3.0 };
            assert!(!alt.observe(&Vector3::new(0.0, 0.0, z), DT));
        }
        assert_eq!((alt.range(2, false), alt.range(2, true)), (None, None));
    }

    /// A given range clips at once, both signs, within [`GYR_CLIP_TOL`]; one above every rate never.
    #[test]
    fn a_given_range_clips_from_the_first_sample_and_one_above_every_rate_never() {
        let mut r = GyroRange::new(5.0);
        assert_eq!(feed(&mut r, Vector3::new(-4.999, 0.0, 0.0), 1), 1);
        assert_eq!(feed(&mut r, Vector3::new(0.0, 4.99, 0.0), 1), 0);
        assert_eq!(
            feed(&mut r, Vector3::new(0.0, 0.0, 6.0), 1),
            1,
            "a given range is not forgotten"
        );
        let mut off = GyroRange::new(1e6);
        assert_eq!(feed(&mut off, Vector3::new(7.0, 7.0, 7.0), 50), 0);
        assert_eq!(off.take(), None);
    }
}
