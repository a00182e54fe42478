//! The time offset between a recording's reference attitude and its IMU, and the reference
//! read at shifted times.
//!
//! A motion-capture reference and an IMU are two clocks, synchronized by the dataset's authors.
//! Whatever is left of their offset is an error of every estimator's score, however good: an
//! attitude that turns at `|ω|` is off by `|ω| δt` from a reference `δt` late (on BROAD's fast
//! rotations, 400 °/s × 2.5 ms = 1°). No estimator can see it in its own data (the gyro, the
//! accelerometer and the magnetometer share the IMU's clock), so the scores are not corrected
//! for it; [`measure`] reports it beside them, and [`reference_at`] gives the reference at shifted
//! times for a user who wants the score with the clocks aligned (`--reference-shift-ms`).
//!
//! **The measurement** compares the turn rate the gyro reads with the one the reference shows,
//! as IMU–motion-capture calibrations do (the angular rates' cross-correlation): the rate's norm
//! needs no alignment of the two body frames, and neither the gyro's bias (a fraction of a degree
//! per second against the hundreds of a turn) nor the accelerometer's linear acceleration enters
//! it. A gyro sample is the mean rate over the step it ends (every estimator here integrates it
//! from the previous sample's time to its own), so it is compared at the step's middle,
//! `t − dt/2`: the shift found is then the one that aligns the attitudes. The reference's rate at
//! sample `k` is `|Log(q_{k−h}⁻¹ q_{k+h})| / (t_{k+h} − t_{k−h})`, `h` = [`RATE_HALF_SPAN`] samples
//! (centred, so its smoothing does not shift it in time); for a shift `s` it is read at `t + s` by
//! linear interpolation. The offset is the `s` that minimizes the mean of
//! `(|ω_gyro(t)| − |ω_ref|(t + s))²` over the scored samples; the search runs over ±[`SEARCH_MS`]
//! in steps of [`STEP_MS`], refined by the parabola through the smallest value and its
//! neighbours. Its standard error is that of a least-squares fit in one unknown (the residual's
//! variance over `Σ J²`, from the cost's curvature, counting the samples over the reference
//! rate's span as one); a shift known worse than [`MAX_STD_MS`] is not reported.
//!
//! On BROAD's 14 trials the reference is 2.4–2.6 ms ahead of the IMU (± 0.01–0.05 ms); an
//! accelerometer-based first version (gravity's direction against the reference's) gave −7.5 to
//! +14.7 ms on nine of them and nothing on five, its linear acceleration being the noise.

use crate::recording::{Recording, ReferenceKind};
use nalgebra::{Quaternion, UnitQuaternion};
use serde::Serialize;

/// Half-width of the search (ms).
pub const SEARCH_MS: f64 = 20.0;

/// Step of the search (ms).
pub const STEP_MS: f64 = 0.5;

/// Half the span (samples) of the reference's rate difference.
pub const RATE_HALF_SPAN: usize = 2;

/// A recording whose gyro turns slower than this (RMS over the compared samples, rad/s; 6 °/s)
/// gives no measurement: without a turn the timing does not show.
pub const MIN_RMS_RATE: f64 = 0.1;

/// A shift whose standard error exceeds this (ms) is not reported: the turn rate's changes are
/// too slow or too noisy to time it.
pub const MAX_STD_MS: f64 = 0.5;

/// Fewer samples than this give no measurement.
pub const MIN_SAMPLES: usize = 1000;

/// The measured offset between a reference and its IMU.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ReferenceTiming {
    /// the gyro at `t` agrees best with the reference at `t + shift_ms` (ms): negative when the
    /// IMU lags the reference
    pub shift_ms: f64,
    /// its standard error (ms)
    pub std_ms: f64,
    /// the samples the measurement used
    pub samples: usize,
    /// RMS difference of the two turn rates at that shift (deg/s): the reference's noise, mostly
    pub residual_dps: f64,
    /// the same at no shift (deg/s)
    pub residual_unshifted_dps: f64,
}

impl ReferenceTiming {
    /// The measurement in a sentence (the text table's and the HTML report's line).
    pub fn describe(&self) -> String {
        format!(
            "reference timing: the gyro's turn rate agrees best with the reference's {:.1} ± {:.2} ms {} (RMS difference {:.1} °/s, {:.1} unshifted; {} samples); the scores use the reference as recorded (--reference-shift-ms aligns it)",
            self.shift_ms.abs(),
            self.std_ms,
            if self.shift_ms < 0.0 { "earlier" } else { "later" },
            self.residual_dps,
            self.residual_unshifted_dps,
            self.samples
        )
    }
}

/// `q₀` and `q₁` interpolated at `x ∈ [0, 1]`: normalized linear interpolation on the same
/// hemisphere (between two samples a few ms apart it equals the slerp to far below the
/// reference's own error, and it has no antipodal case to fail on).
fn interpolate(q0: &UnitQuaternion<f64>, q1: &UnitQuaternion<f64>, x: f64) -> UnitQuaternion<f64> {
    let (a, b) = (q0.quaternion(), q1.quaternion());
    let b = if a.dot(b) < 0.0 { -b } else { *b };
    UnitQuaternion::new_normalize(Quaternion::from(a.coords * (1.0 - x) + b.coords * x))
}

/// Where time `t` falls among the samples: the index `i` of the sample at or before it and the
/// fraction `x ∈ [0, 1)` of the way to the next (`x = 0` exactly at a sample's time, the last
/// one's included); `None` before the first sample or after the last.
fn bracket(ts: &[f64], t: f64) -> Option<(usize, f64)> {
    bracket_at(ts, t, ts.partition_point(|&x| x <= t))
}

/// [`bracket`] given `j`, the number of samples at or before `t`.
fn bracket_at(ts: &[f64], t: f64, j: usize) -> Option<(usize, f64)> {
    if j == 0 {
        return None;
    }
    if ts[j - 1] == t {
        return Some((j - 1, 0.0));
    }
    (j < ts.len()).then(|| (j - 1, (t - ts[j - 1]) / (ts[j] - ts[j - 1])))
}

/// [`bracket`] for a sweep of times: a cursor that moves forward while the times do (linear in
/// the samples over a whole sweep, where a binary search per time is `N log N`), and starts
/// again from a binary search at a time earlier than the last (or NaN).
struct Sweep<'a> {
    ts: &'a [f64],
    /// samples at or before the last time
    j: usize,
    last: f64,
}

impl<'a> Sweep<'a> {
    fn new(ts: &'a [f64]) -> Self {
        Self {
            ts,
            j: 0,
            last: f64::NEG_INFINITY,
        }
    }

    fn bracket(&mut self, t: f64) -> Option<(usize, f64)> {
        if t >= self.last {
            while self.j < self.ts.len() && self.ts[self.j] <= t {
                self.j += 1;
            }
        } else {
            self.j = self.ts.partition_point(|&x| x <= t);
        }
        self.last = t;
        bracket_at(self.ts, t, self.j)
    }
}

/// The reference at time `t` (s, the recording's clock), interpolated between the two samples
/// around it (a sample's own time gives its own reference); `None` outside the recording or where
/// either of them has no reference.
pub fn reference_near(rec: &Recording, t: f64) -> Option<UnitQuaternion<f64>> {
    reference_in(rec, bracket(&rec.t_s, t)?)
}

/// The reference at a bracketed time.
fn reference_in(rec: &Recording, (i, x): (usize, f64)) -> Option<UnitQuaternion<f64>> {
    if x == 0.0 {
        rec.reference[i]
    } else {
        Some(interpolate(&rec.reference[i]?, &rec.reference[i + 1]?, x))
    }
}

/// The reference read `shift` seconds later than each sample's time (`--reference-shift-ms`).
pub fn reference_at(rec: &Recording, shift: f64) -> Vec<Option<UnitQuaternion<f64>>> {
    let mut sweep = Sweep::new(&rec.t_s);
    rec.t_s
        .iter()
        .map(|&t| reference_in(rec, sweep.bracket(t + shift)?))
        .collect()
}

/// The reference's turn rate (rad/s) centred on each sample (module docs); `None` where it has
/// no reference `RATE_HALF_SPAN` samples either side.
fn reference_rates(rec: &Recording) -> Vec<Option<f64>> {
    let (n, h) = (rec.len(), RATE_HALF_SPAN);
    (0..n)
        .map(|k| {
            if k < h || k + h >= n {
                return None;
            }
            let (q0, q1) = (rec.reference[k - h]?, rec.reference[k + h]?);
            let span = rec.t_s[k + h] - rec.t_s[k - h];
            (span > 0.0).then(|| q0.rotation_to(&q1).angle() / span)
        })
        .collect()
}

/// `rates` read at time `t` by linear interpolation between the samples around it.
fn rate_at(sweep: &mut Sweep, rates: &[Option<f64>], t: f64) -> Option<f64> {
    match sweep.bracket(t)? {
        (i, 0.0) => rates[i],
        (i, x) => {
            let (r0, r1) = (rates[i]?, rates[i + 1]?);
            Some(r0 + (r1 - r0) * x)
        }
    }
}

/// The mean of `(|ω_gyro| − |ω_ref|(t + shift))²` over `samples` (index, gyro rate, the time the
/// gyro sample stands for); `None` when fewer than [`MIN_SAMPLES`] have a reference rate there.
fn cost(rec: &Recording, rates: &[Option<f64>], samples: &[(usize, f64, f64)], shift: f64) -> Option<(f64, usize)> {
    let (mut sum, mut n) = (0.0, 0usize);
    let mut sweep = Sweep::new(&rec.t_s);
    for &(_, w, t) in samples {
        if let Some(r) = rate_at(&mut sweep, rates, t + shift) {
            sum += (w - r) * (w - r);
            n += 1;
        }
    }
    (n >= MIN_SAMPLES).then(|| (sum / n as f64, n))
}

/// The offset between `rec`'s reference and its IMU (module docs), over the samples where
/// `window` is true; `None` for a reference that is not an external measurement (another
/// estimator's output shares the IMU's clock), when fewer than [`MIN_SAMPLES`] can be compared, when the gyro turns
/// slower than [`MIN_RMS_RATE`], when the shift's standard error exceeds [`MAX_STD_MS`], or when the best
/// shift lies at the edge of the search (beyond it, or no clear minimum).
pub fn measure(rec: &Recording, window: &[bool]) -> Option<ReferenceTiming> {
    if rec.reference_kind != ReferenceKind::GroundTruth {
        return None;
    }
    let rates = reference_rates(rec);
    // a gyro sample is the mean rate over the step it ends (every estimator here integrates it
    // from the last sample's time to its own): it stands for the step's middle
    let samples: Vec<(usize, f64, f64)> = rec
        .samples
        .iter()
        .enumerate()
        .filter(|(k, s)| {
            window.get(*k).copied().unwrap_or(false) && s.dt.is_finite() && s.gyr_body.iter().all(|x| x.is_finite())
        })
        .map(|(k, s)| (k, s.gyr_body.norm(), rec.t_s[k] - 0.5 * s.dt))
        .collect();
    if samples.len() < MIN_SAMPLES {
        return None;
    }
    let mean_square = samples.iter().map(|s| s.1 * s.1).sum::<f64>() / samples.len() as f64;
    if mean_square.sqrt() < MIN_RMS_RATE {
        return None;
    }
    let steps = (SEARCH_MS / STEP_MS).round() as i32;
    let costs: Vec<Option<(f64, usize)>> = (-steps..=steps)
        .map(|i| cost(rec, &rates, &samples, f64::from(i) * STEP_MS * 1e-3))
        .collect();
    let (best, &(c1, n)) = costs
        .iter()
        .enumerate()
        .filter_map(|(i, c)| c.as_ref().map(|c| (i, c)))
        .min_by(|a, b| a.1.0.total_cmp(&b.1.0))?;
    if best == 0 || best + 1 == costs.len() {
        return None;
    }
    let (c0, c2) = (costs[best - 1]?.0, costs[best + 1]?.0);
    let curvature = c0 - 2.0 * c1 + c2;
    if curvature <= 0.0 {
        return None;
    }
    let offset = 0.5 * (c0 - c2) / curvature;
    let shift_ms = (f64::from(best as i32 - steps) + offset) * STEP_MS;
    // least squares in one unknown: var(ŝ) = σ² / Σ J², with σ² the residual's variance (c₁),
    // Σ J² = N_eff κ / 2 (κ the cost's curvature per ms²), N_eff the samples over the reference
    // rate's span (its differences of neighbouring samples share their reference samples)
    let n_eff = n as f64 / (2 * RATE_HALF_SPAN + 1) as f64;
    let std_ms = (2.0 * c1 / (n_eff * curvature / (STEP_MS * STEP_MS))).sqrt();
    if std_ms > MAX_STD_MS {
        return None;
    }
    let unshifted = costs[steps as usize].map_or(f64::NAN, |c| c.0);
    Some(ReferenceTiming {
        shift_ms,
        std_ms,
        samples: n,
        residual_dps: c1.sqrt().to_degrees(),
        residual_unshifted_dps: unshifted.sqrt().to_degrees(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::recording::{Format, Frame};
    use hoverlab_flight::ImuSample;
    use nalgebra::{Unit, Vector3};

    /// BROAD's sample period (s).
    const DT: f64 = 0.0035;

    /// The rotation angle (rad) about the fixed axis at time `t`: two sines, so that the rate
    /// changes sign and size (peaks near 250 °/s).
    fn angle(t: f64) -> f64 {
        0.8 * (2.0 * std::f64::consts::PI * 0.7 * t).sin() + 0.3 * (2.0 * std::f64::consts::PI * 1.9 * t).sin()
    }

    fn axis() -> Unit<Vector3<f64>> {
        Unit::new_normalize(Vector3::new(1.0, 2.0, 2.0))
    }

    /// `seconds` of a body turning about a fixed axis: the gyro reads each step's exact mean
    /// rate (the angle's change over the step, / dt), the reference is the attitude at
    /// `t + reference_ahead` (a reference clock that runs ahead of the IMU's).
    fn turning(seconds: f64, reference_ahead: f64) -> Recording {
        let n = (seconds / DT) as usize;
        let t_s: Vec<f64> = (0..n).map(|k| k as f64 * DT).collect();
        let samples = t_s
            .iter()
            .map(|&t| {
                let rate = (angle(t) - angle(t - DT)) / DT;
                ImuSample::new(DT, axis().into_inner() * rate, Vector3::new(0.0, 0.0, -9.81))
            })
            .collect();
        let reference = t_s
            .iter()
            .map(|&t| Some(UnitQuaternion::from_axis_angle(&axis(), angle(t + reference_ahead))))
            .collect();
        Recording {
            source: "turning".into(),
            format: Format::Csv,
            frame: Frame::Ned,
            t_s,
            samples,
            reference,
            movement: None,
            has_mag: false,
            has_pwm: false,
            reference_kind: ReferenceKind::GroundTruth,
            reference_std: 0.0,
            notes: Vec::new(),
        }
    }

    /// The clock offset built into the recording is found, to 0.1 ms, whichever its sign, and
    /// none where there is none (the gyro compared at its step's middle: at the sample's own
    /// time the answer would be half a step, 1.75 ms, off).
    #[test]
    fn a_known_clock_offset_is_found() {
        for ahead_ms in [0.0, 2.3, -4.15, 11.0] {
            let rec = turning(60.0, ahead_ms * 1e-3);
            let window = vec![true; rec.len()];
            let m = measure(&rec, &window).expect("a turning recording gives a measurement");
            assert!(
                (m.shift_ms + ahead_ms).abs() < 0.1,
                "reference {ahead_ms} ms ahead: measured shift {} ms",
                m.shift_ms
            );
            assert!(m.residual_dps <= m.residual_unshifted_dps + 1e-12);
            assert!(m.std_ms < 0.05, "{}", m.std_ms);
            assert!(m.samples >= MIN_SAMPLES);
        }
    }

    /// Shifting the reference by the measured offset leaves none to measure, and the shifted
    /// reference is the attitude of the shifted time (the closed form), to the interpolation's
    /// error between two samples 3.5 ms apart.
    #[test]
    fn the_reference_read_at_the_measured_shift_is_aligned() {
        let rec = turning(60.0, 3.0e-3);
        let shifted = reference_at(&rec, -3.0e-3);
        let mut worst: f64 = 0.0;
        for (k, q) in shifted.iter().enumerate() {
            let t = rec.t_s[k];
            match q {
                Some(q) => {
                    let truth = UnitQuaternion::from_axis_angle(&axis(), angle(t));
                    worst = worst.max(q.angle_to(&truth));
                }
                None => assert!(t < 3.0e-3 + DT, "sample {k} at {t} s lost its reference"),
            }
        }
        // linear interpolation of a turn of ≤ 250 °/s × 3.5 ms: the chord's sagitta, ~1e-5 rad
        assert!(worst < 2e-4, "{worst}");
        let aligned = Recording {
            reference: shifted,
            ..rec
        };
        let m = measure(&aligned, &vec![true; aligned.len()]).unwrap();
        assert!(m.shift_ms.abs() < 0.1, "{}", m.shift_ms);
    }

    /// At a sample's time the reference is that sample's, exactly; halfway it is nalgebra's slerp;
    /// outside the recording, or next to a sample without one, there is none.
    #[test]
    fn reading_between_samples_interpolates_and_gaps_stay_gaps() {
        let mut rec = turning(1.0, 0.0);
        assert_eq!(reference_at(&rec, 0.0), rec.reference);
        for k in [10, 100, 200] {
            let (q0, q1) = (rec.reference[k].unwrap(), rec.reference[k + 1].unwrap());
            let mid = reference_near(&rec, rec.t_s[k] + 0.5 * DT).unwrap();
            assert!(mid.angle_to(&q0.slerp(&q1, 0.5)) < 1e-12);
        }
        assert_eq!(reference_near(&rec, -0.001), None);
        assert_eq!(reference_near(&rec, rec.t_s[rec.len() - 1] + 0.001), None);
        rec.reference[50] = None;
        assert_eq!(reference_near(&rec, rec.t_s[49] + 0.5 * DT), None);
        assert_eq!(reference_near(&rec, rec.t_s[50] + 0.5 * DT), None);
        assert!(reference_near(&rec, rec.t_s[51] + 0.5 * DT).is_some());
    }

    /// The sweep's cursor is the binary search's answer for every time: increasing and repeated
    /// times, exact sample times, before the first and after the last, a step back, NaN.
    #[test]
    fn a_sweep_brackets_as_the_binary_search_does() {
        let ts: Vec<f64> = (0..50)
            .map(|k| k as f64 * 0.01 + 0.003 * ((k * 7) % 5) as f64)
            .collect();
        let mut times: Vec<f64> = vec![-1.0, ts[0], ts[0]];
        times.extend((0..400).map(|k| -0.02 + k as f64 * 0.0014));
        times.extend([
            ts[49],
            ts[49] + 0.1,
            ts[10],
            ts[10] - 1e-9,
            0.2,
            f64::NAN,
            0.2,
            0.1,
            0.35,
            ts[30],
        ]);
        let mut sweep = Sweep::new(&ts);
        for &t in &times {
            assert_eq!(sweep.bracket(t), bracket(&ts, t), "t = {t}");
        }
    }

    /// A body at rest shows no timing (every shift fits alike), a gyro lost in noise none that can
    /// be trusted, and too short a window none either.
    #[test]
    fn no_turn_or_too_few_samples_gives_no_measurement() {
        let mut still = turning(10.0, 0.0);
        for s in &mut still.samples {
            s.gyr_body = Vector3::zeros();
        }
        let q = UnitQuaternion::from_euler_angles(0.1, 0.2, 0.3);
        still.reference = vec![Some(q); still.len()];
        assert_eq!(measure(&still, &vec![true; still.len()]), None);
        // a gyro swamped by noise (uniform ±6 rad/s, a deterministic LCG) cannot be timed to 0.5 ms
        let mut noisy = turning(10.0, 2e-3);
        let mut x: u64 = 12345;
        for s in &mut noisy.samples {
            for v in s.gyr_body.iter_mut() {
                x = x.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                *v += 12.0 * ((x >> 11) as f64 / (1u64 << 53) as f64 - 0.5);
            }
        }
        assert_eq!(measure(&noisy, &vec![true; noisy.len()]), None);
        let rec = turning(10.0, 2e-3);
        let mut window = vec![false; rec.len()];
        for w in window.iter_mut().take(MIN_SAMPLES - 1) {
            *w = true;
        }
        assert_eq!(measure(&rec, &window), None);
    }
}
