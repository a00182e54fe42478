//! Attitude error metrics, as BROAD defines them (Laidig et al. 2021,
//! `example_code/broad_utils.py`).
//!
//! With the estimate `q_est` and the reference `q_ref`, both body-to-world:
//!
//! ```text
//! q_err  = q_est ⊗ q_ref⁻¹                       (error in the world frame)
//! total  = 2·acos(|w|)                            (angle of q_err)
//! heading = 2·atan(|z / w|)                       (part about the vertical axis)
//! inclination = 2·acos(√(w² + z²))                (the rest: tilt of the vertical)
//! ```
//!
//! The three are the same in ENU and NED (the world frames differ by a rotation
//! that keeps the vertical axis vertical), so they can be computed after the
//! conversion to NED.

use crate::io::Recording;
use hoverlab_flight::attitude::{euler_from_quaternion, wrap_pi};
use nalgebra::UnitQuaternion;
use serde::Serialize;

/// The three BROAD error angles of one sample (rad).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AttitudeError {
    /// total rotation angle between estimate and reference (rad)
    pub total: f64,
    /// rotation about the world vertical (rad)
    pub heading: f64,
    /// tilt of the vertical axis (rad)
    pub inclination: f64,
}

/// The BROAD error of `q_est` against `q_ref` (both body-to-world).
pub fn attitude_error(q_est: &UnitQuaternion<f64>, q_ref: &UnitQuaternion<f64>) -> AttitudeError {
    let d = (q_est * q_ref.inverse()).into_inner().normalize();
    let (w, x, y, z) = (d.w.abs(), d.i, d.j, d.k.abs());
    // The same angles as BROAD's acos forms for a unit quaternion (acos(c) = atan2(√(1−c²), c)),
    // written with atan2 so that small errors keep their precision (acos loses it near 1).
    let total = 2.0 * (x * x + y * y + z * z).sqrt().atan2(w);
    let heading = 2.0 * z.atan2(w);
    let inclination = 2.0 * (x * x + y * y).sqrt().atan2((w * w + z * z).sqrt());
    AttitudeError {
        total,
        heading,
        inclination,
    }
}

/// Root-mean-square of the three error angles (deg).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Rmse {
    /// total angle RMSE (deg)
    pub total: f64,
    /// inclination RMSE (deg)
    pub inclination: f64,
    /// heading RMSE (deg)
    pub heading: f64,
}

/// Mean and standard deviation of one Euler-angle error (deg).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct MeanStd {
    /// mean (deg)
    pub mean: f64,
    /// population standard deviation (deg)
    pub std: f64,
}

/// Statistics of the ZYX Euler-angle errors `estimate − reference`, wrapped into (−180°, 180°].
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct EulerError {
    /// roll error φ (deg)
    pub roll: MeanStd,
    /// pitch error θ (deg)
    pub pitch: MeanStd,
    /// yaw error ψ (deg)
    pub yaw: MeanStd,
}

/// The score of one estimate sequence against a recording's reference.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Score {
    /// RMSE of the BROAD angles, `None` when no sample could be scored
    pub rmse_deg: Option<Rmse>,
    /// Euler-angle error statistics, `None` when no sample could be scored
    pub euler_error_deg: Option<EulerError>,
    /// samples that were scored
    pub scored_samples: usize,
    /// samples inside the scoring window left out because the reference (or the estimate) is NaN
    pub skipped_samples: usize,
}

/// Which samples count: those with `movement = 1` when the recording has that
/// column, else those at least `skip_s` seconds after the first sample.
pub fn scoring_window(rec: &Recording, skip_s: f64) -> Vec<bool> {
    match &rec.movement {
        Some(m) => m.clone(),
        None => {
            let t0 = rec.t_s.first().copied().unwrap_or(0.0);
            rec.t_s.iter().map(|&t| t - t0 >= skip_s).collect()
        }
    }
}

#[derive(Default)]
struct Moments {
    n: usize,
    sum: f64,
    sum_sq: f64,
}

impl Moments {
    fn push(&mut self, x: f64) {
        self.n += 1;
        self.sum += x;
        self.sum_sq += x * x;
    }
    fn rms(&self) -> f64 {
        (self.sum_sq / self.n as f64).sqrt()
    }
    fn mean_std(&self) -> MeanStd {
        let mean = self.sum / self.n as f64;
        let var = (self.sum_sq / self.n as f64 - mean * mean).max(0.0);
        MeanStd { mean, std: var.sqrt() }
    }
}

/// Score `estimates` (one per sample, body-to-world) against `reference` over the samples where
/// `window` is true. A sample with no reference (NaN) or a non-finite estimate is left out and counted.
pub fn score(estimates: &[UnitQuaternion<f64>], reference: &[Option<UnitQuaternion<f64>>], window: &[bool]) -> Score {
    assert_eq!(estimates.len(), reference.len());
    assert_eq!(estimates.len(), window.len());
    let (mut tot, mut head, mut inc) = (Moments::default(), Moments::default(), Moments::default());
    let (mut roll, mut pitch, mut yaw) = (Moments::default(), Moments::default(), Moments::default());
    let mut skipped = 0;
    for ((q_est, q_ref), &inside) in estimates.iter().zip(reference).zip(window) {
        if !inside {
            continue;
        }
        let Some(q_ref) = q_ref else {
            skipped += 1;
            continue;
        };
        if !q_est.coords.iter().all(|x| x.is_finite()) {
            skipped += 1;
            continue;
        }
        let e = attitude_error(q_est, q_ref);
        tot.push(e.total.to_degrees());
        head.push(e.heading.to_degrees());
        inc.push(e.inclination.to_degrees());
        let ee = euler_from_quaternion(q_est);
        let er = euler_from_quaternion(q_ref);
        roll.push(wrap_pi(ee.roll - er.roll).to_degrees());
        pitch.push(wrap_pi(ee.pitch - er.pitch).to_degrees());
        yaw.push(wrap_pi(ee.yaw - er.yaw).to_degrees());
    }
    if tot.n == 0 {
        return Score {
            rmse_deg: None,
            euler_error_deg: None,
            scored_samples: 0,
            skipped_samples: skipped,
        };
    }
    Score {
        rmse_deg: Some(Rmse {
            total: tot.rms(),
            inclination: inc.rms(),
            heading: head.rms(),
        }),
        euler_error_deg: Some(EulerError {
            roll: roll.mean_std(),
            pitch: pitch.mean_std(),
            yaw: yaw.mean_std(),
        }),
        scored_samples: tot.n,
        skipped_samples: skipped,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use nalgebra::Vector3;

    fn q(axis: Vector3<f64>, angle_deg: f64) -> UnitQuaternion<f64> {
        UnitQuaternion::from_scaled_axis(axis.normalize() * angle_deg.to_radians())
    }

    fn recording_at(t_s: Vec<f64>, movement: Option<Vec<bool>>) -> Recording {
        Recording {
            source: "test.csv".into(),
            format: crate::io::Format::Csv,
            frame: crate::io::Frame::Ned,
            t_s,
            samples: Vec::new(),
            reference: Vec::new(),
            movement,
            has_mag: false,
            has_pwm: false,
            reference_kind: crate::io::ReferenceKind::None,
            reference_std: 0.0,
            notes: Vec::new(),
        }
    }

    #[test]
    fn the_scoring_window_skips_the_first_seconds_from_the_first_sample_or_follows_movement() {
        // a log that starts at t = 100 s, a sample every 0.5 s: with skip 2 s the first four
        // samples (100.0 … 101.5 s) are left out, 102.0 s (exactly 2 s in) counts
        let t: Vec<f64> = (0..10).map(|k| 100.0 + 0.5 * k as f64).collect();
        let w = scoring_window(&recording_at(t.clone(), None), 2.0);
        assert_eq!(w, [vec![false; 4], vec![true; 6]].concat());
        assert_eq!(scoring_window(&recording_at(t.clone(), None), 0.0), vec![true; 10]);
        // BROAD's movement column wins over skip_s
        let m = vec![true, false, true, false, false, true, true, false, true, true];
        assert_eq!(scoring_window(&recording_at(t, Some(m.clone())), 2.0), m);
    }

    #[test]
    fn euler_errors_are_estimate_minus_reference_per_angle_and_bad_estimates_are_counted() {
        // the estimate is the reference's Euler angles plus (a, b, c): the mean errors are exactly
        // those, with their signs, and the std is 0
        let (r0, p0, y0) = (0.1, -0.2, 2.9);
        let (a, b, c) = (0.02, -0.03, 0.5);
        let q_ref = UnitQuaternion::from_euler_angles(r0, p0, y0);
        let q_est = UnitQuaternion::from_euler_angles(r0 + a, p0 + b, y0 + c);
        let nan = UnitQuaternion::new_unchecked(nalgebra::Quaternion::new(f64::NAN, 0.0, 0.0, 0.0));
        let est = [q_est, nan, q_est, q_est];
        let refs = [Some(q_ref), Some(q_ref), None, Some(q_ref)];
        let s = score(&est, &refs, &[true; 4]);
        assert_eq!((s.scored_samples, s.skipped_samples), (2, 2), "{s:?}");
        let e = s.euler_error_deg.unwrap();
        // yaw wraps: 2.9 + 0.5 rad passes π, the error is still +0.5 rad
        for (got, want) in [(e.roll, a), (e.pitch, b), (e.yaw, c)] {
            assert_relative_eq!(got.mean, want.to_degrees(), epsilon = 1e-9);
            assert!(got.std < 1e-6, "{got:?}");
        }
    }

    #[test]
    fn a_rotation_about_the_vertical_is_pure_heading_error() {
        let q_ref = UnitQuaternion::from_euler_angles(0.3, -0.2, 1.0);
        for angle in [-170.0, -30.0, 5.0, 90.0, 179.0] {
            // Error in the world frame: q_est = q_z ⊗ q_ref.
            let q_est = q(Vector3::z(), angle) * q_ref;
            let e = attitude_error(&q_est, &q_ref);
            assert_relative_eq!(e.total.to_degrees(), f64::abs(angle), epsilon = 1e-9);
            assert_relative_eq!(e.heading.to_degrees(), f64::abs(angle), epsilon = 1e-9);
            assert!(e.inclination.to_degrees() < 1e-9, "inclination {}", e.inclination);
        }
    }

    #[test]
    fn a_rotation_about_a_horizontal_axis_is_pure_inclination_error() {
        let q_ref = UnitQuaternion::from_euler_angles(-0.5, 0.4, 2.0);
        for (axis, angle) in [
            (Vector3::x(), 12.0),
            (Vector3::new(1.0, -2.0, 0.0), 75.0),
            (Vector3::y(), -3.0),
        ] {
            let q_est = q(axis, angle) * q_ref;
            let e = attitude_error(&q_est, &q_ref);
            assert_relative_eq!(e.total.to_degrees(), f64::abs(angle), epsilon = 1e-9);
            assert_relative_eq!(e.inclination.to_degrees(), f64::abs(angle), epsilon = 1e-9);
            assert!(e.heading.to_degrees() < 1e-9);
        }
    }

    #[test]
    fn a_composed_error_splits_into_heading_then_inclination() {
        // q_err = q_inc ⊗ q_head with a horizontal-axis q_inc: BROAD's decomposition
        // recovers both angles exactly, and the total follows the spherical law of cosines.
        let (a, b) = (20.0_f64, 35.0_f64);
        let q_err = q(Vector3::x(), a) * q(Vector3::z(), b);
        let q_ref = UnitQuaternion::from_euler_angles(0.1, 0.2, 0.3);
        let e = attitude_error(&(q_err * q_ref), &q_ref);
        assert_relative_eq!(e.heading.to_degrees(), b, epsilon = 1e-9);
        assert_relative_eq!(e.inclination.to_degrees(), a, epsilon = 1e-9);
        let cos_half_total = (a.to_radians() / 2.0).cos() * (b.to_radians() / 2.0).cos();
        assert_relative_eq!(e.total, 2.0 * cos_half_total.acos(), epsilon = 1e-12);
    }

    #[test]
    fn the_atan2_forms_equal_broads_acos_forms() {
        for (axis, angle) in [
            (Vector3::new(0.3, -0.2, 0.9), 50.0),
            (Vector3::new(1.0, 1.0, 0.1), 170.0),
        ] {
            let d = q(axis, angle);
            let (w, z) = (d.w.abs(), d.k);
            let e = attitude_error(&d, &UnitQuaternion::identity());
            assert_relative_eq!(e.total, 2.0 * w.acos(), epsilon = 1e-12);
            assert_relative_eq!(e.heading, 2.0 * (z / w).abs().atan(), epsilon = 1e-12);
            assert_relative_eq!(e.inclination, 2.0 * (w * w + z * z).sqrt().acos(), epsilon = 1e-12);
        }
    }

    #[test]
    fn q_and_minus_q_give_the_same_error() {
        let q_ref = UnitQuaternion::from_euler_angles(0.3, 0.1, -2.0);
        let q_est = q(Vector3::new(0.2, 0.5, 1.0), 40.0) * q_ref;
        let neg = UnitQuaternion::new_unchecked(-q_est.into_inner());
        assert_eq!(attitude_error(&q_est, &q_ref), attitude_error(&neg, &q_ref));
    }

    #[test]
    fn rmse_of_a_constant_error_is_that_error_and_nan_references_are_counted() {
        let n = 10;
        let q_ref: Vec<_> = (0..n)
            .map(|i| {
                if i == 3 || i == 7 {
                    None
                } else {
                    Some(UnitQuaternion::from_euler_angles(0.0, 0.0, i as f64 * 0.1))
                }
            })
            .collect();
        let q_est: Vec<_> = (0..n)
            .map(|i| UnitQuaternion::from_euler_angles(0.0, 0.0, i as f64 * 0.1 + 2f64.to_radians()))
            .collect();
        let mut window = vec![true; n];
        window[0] = false;
        let s = score(&q_est, &q_ref, &window);
        assert_eq!(s.scored_samples, 7);
        assert_eq!(s.skipped_samples, 2);
        let r = s.rmse_deg.unwrap();
        assert_relative_eq!(r.total, 2.0, epsilon = 1e-9);
        assert_relative_eq!(r.heading, 2.0, epsilon = 1e-9);
        assert!(r.inclination < 1e-6);
        let eu = s.euler_error_deg.unwrap();
        assert_relative_eq!(eu.yaw.mean, 2.0, epsilon = 1e-9);
        assert!(eu.yaw.std < 1e-6 && eu.roll.mean.abs() < 1e-9);
    }

    #[test]
    fn rmse_weights_errors_quadratically() {
        // Errors 1° and 3° about x: RMSE = √5.
        let q_ref = vec![Some(UnitQuaternion::identity()); 2];
        let q_est = vec![q(Vector3::x(), 1.0), q(Vector3::x(), 3.0)];
        let s = score(&q_est, &q_ref, &[true, true]);
        assert_relative_eq!(s.rmse_deg.unwrap().inclination, 5f64.sqrt(), epsilon = 1e-9);
        assert_relative_eq!(s.euler_error_deg.unwrap().roll.mean, 2.0, epsilon = 1e-9);
        assert_relative_eq!(s.euler_error_deg.unwrap().roll.std, 1.0, epsilon = 1e-9);
    }
}
