//! Consistency of a filter's reported attitude covariance: the attitude NEES and the σ coverage.
//!
//! For a filter that reports [`AttitudeCovariance`] `P` (rad²) after each update, the true error
//! `δ` of a sample is taken in the filter's own parametrization:
//!
//! | covariance | `δ` (rad) |
//! | --- | --- |
//! | [`AttitudeCovariance::BodyRotation`] (`mekf`) | `δθ = Log(q_est⁻¹ ⊗ q_ref)`, the body-frame rotation vector with `q_ref = q_est ⊗ Exp(δθ)` (angle in [0, π]) |
//! | [`AttitudeCovariance::EulerZyx`] (`ekf`, `ekf-bias`, `linear-kf`) | `(φ, θ, ψ)_ref − (φ, θ, ψ)_est`, each difference wrapped to (−π, π] |
//!
//! and its normalized estimation error squared is `NEES = δᵀ P⁻¹ δ` (3 degrees of freedom). For a
//! consistent filter `δ ~ N(0, P)`, so NEES follows χ²₃: mean 3.
//!
//! **σ coverage.** A sample's error lies *within kσ* when its NEES is at most the χ²₃ quantile of
//! the probability that a 1-D Gaussian gives to ±kσ: `P(|x| ≤ kσ)` = 0.6827, 0.9545, 0.9973 for
//! k = 1, 2, 3, whose χ²₃ quantiles are [`CHI2_3_QUANTILES`] = 3.5267, 8.0249, 14.1564. So the
//! error is inside the kσ-equivalent ellipsoid of `P`, and a consistent filter has about 68.3 %,
//! 95.4 %, 99.7 % of its samples within 1σ, 2σ, 3σ. (One test on the whole 3-D error, not per axis.)
//!
//! **A reference with an error of its own.** A reference attitude is a measurement too: motion
//! capture's markers, a calibration between its body and the IMU's. With its error an isotropic
//! body-frame rotation `ε ~ N(0, σ_r² I)` independent of the estimate's (`q_ref = q_true ⊗
//! Exp(ε)`), the error seen against it is, to first order, the estimate's own plus `ε` in the body
//! rotation parametrization, and plus `T(Φ_ref) ε` in the Euler one (`T` the Euler kinematics of
//! paper eq. (6), [`euler_kinematics`], at the reference's roll and pitch). So the NEES against it
//! takes `P + σ_r² I` or `P + σ_r² T Tᵀ` ([`reference_covariance`]); `σ_r` is
//! [`Recording::reference_std`](crate::Recording::reference_std), 0 (exact) unless the user states it
//! (`--reference-std-deg`). Without it a consistent filter scored against a reference as good as
//! itself shows a NEES of twice its due.
//!
//! **Unusable covariance.** A sample whose `P` has a non-finite entry or is not positive definite
//! (Cholesky fails: singular or indefinite) has no NEES: it is left out of the mean and of the
//! coverage and counted in [`Consistency::unusable_covariance_samples`]. When no scored sample has
//! a usable `P`, there is no [`Consistency`] (`None`), never a NaN.
//!
//! # Example
//! ```
//! use hoverlab_flight::AttitudeCovariance;
//! use hoverlab_replay::consistency::nees;
//! use nalgebra::{Matrix3, UnitQuaternion, Vector3};
//! let q_est = UnitQuaternion::from_euler_angles(0.1, 0.2, 0.3);
//! let delta = Vector3::new(0.01, -0.02, 0.0);
//! let q_ref = q_est * UnitQuaternion::from_scaled_axis(delta);
//! let p = AttitudeCovariance::BodyRotation(Matrix3::from_diagonal_element(1e-4));
//! let e = nees(&p, &q_est, &q_ref).unwrap();
//! assert!((e - (1e-4 + 4e-4) / 1e-4).abs() < 1e-9);
//! ```

use hoverlab_flight::AttitudeCovariance;
use hoverlab_flight::attitude::{euler_from_quaternion, euler_kinematics, wrap_pi};
use nalgebra::{Matrix3, UnitQuaternion, Vector3};
use serde::Serialize;

/// The probabilities of ±1σ, ±2σ, ±3σ of a 1-D Gaussian.
pub const SIGMA_PROBABILITIES: [f64; 3] = [0.682_689_492_137_086, 0.954_499_736_103_642, 0.997_300_203_936_740];

/// The χ² quantiles with 3 degrees of freedom of [`SIGMA_PROBABILITIES`] (scipy:
/// `chi2.ppf([0.6827, 0.9545, 0.9973], 3)` with the exact probabilities).
pub const CHI2_3_QUANTILES: [f64; 3] = [3.526_732_957_449_657, 8.024_881_760_489_181, 14.156_413_609_126_766];

/// The true attitude error `δ` (rad) in the parametrization of `cov` (module documentation).
pub fn true_error(
    cov: &AttitudeCovariance<f64>,
    q_est: &UnitQuaternion<f64>,
    q_ref: &UnitQuaternion<f64>,
) -> Vector3<f64> {
    match cov {
        AttitudeCovariance::BodyRotation(_) => {
            let d = q_est.inverse() * q_ref;
            // The shorter of ±d: rotation angle in [0, π].
            let d = if d.w < 0.0 {
                UnitQuaternion::new_unchecked(-d.into_inner())
            } else {
                d
            };
            d.scaled_axis()
        }
        AttitudeCovariance::EulerZyx(_) => {
            let e = euler_from_quaternion(q_est);
            let r = euler_from_quaternion(q_ref);
            Vector3::new(
                wrap_pi(r.roll - e.roll),
                wrap_pi(r.pitch - e.pitch),
                wrap_pi(r.yaw - e.yaw),
            )
        }
    }
}

/// `δᵀ P⁻¹ δ` by Cholesky; `None` when `P` has a non-finite entry or is not positive definite.
pub fn nees_of(p: &Matrix3<f64>, delta: &Vector3<f64>) -> Option<f64> {
    if !p.iter().all(|x| x.is_finite()) || !delta.iter().all(|x| x.is_finite()) {
        return None;
    }
    // Symmetrize against rounding before factorizing.
    let p = (p + p.transpose()) * 0.5;
    let chol = p.cholesky()?;
    let y = chol.l().solve_lower_triangular(delta)?;
    let e = y.norm_squared();
    e.is_finite().then_some(e)
}

/// The NEES of one sample against an exact reference (module documentation); `None` when `P` is
/// unusable.
pub fn nees(cov: &AttitudeCovariance<f64>, q_est: &UnitQuaternion<f64>, q_ref: &UnitQuaternion<f64>) -> Option<f64> {
    nees_of(cov.matrix(), &true_error(cov, q_est, q_ref))
}

/// The covariance of the reference's own error `ε ~ N(0, σ_r² I)` (body rotation, `σ_r =
/// reference_std` rad) in the parametrization of `cov` (module documentation, "A reference with an
/// error of its own"): `σ_r² I`, or `σ_r² T Tᵀ` with `T` the Euler kinematics at `q_ref`'s roll and
/// pitch (its `cos θ` clamped near ±90° as [`euler_kinematics`] does).
pub fn reference_covariance(
    cov: &AttitudeCovariance<f64>,
    q_ref: &UnitQuaternion<f64>,
    reference_std: f64,
) -> Matrix3<f64> {
    let var = reference_std * reference_std;
    match cov {
        AttitudeCovariance::BodyRotation(_) => Matrix3::identity() * var,
        AttitudeCovariance::EulerZyx(_) => {
            let e = euler_from_quaternion(q_ref);
            let (t, _) = euler_kinematics(e.roll, e.pitch);
            t * t.transpose() * var
        }
    }
}

/// The NEES of one sample against a reference with an error of std `reference_std` (rad) of its
/// own: `δᵀ (P + C_ref)⁻¹ δ` with `C_ref` = [`reference_covariance`] (the plain [`nees`] at 0);
/// `None` when `P` is unusable.
pub fn nees_against(
    cov: &AttitudeCovariance<f64>,
    q_est: &UnitQuaternion<f64>,
    q_ref: &UnitQuaternion<f64>,
    reference_std: f64,
) -> Option<f64> {
    if reference_std == 0.0 {
        return nees(cov, q_est, q_ref);
    }
    let p = cov.matrix() + reference_covariance(cov, q_ref, reference_std);
    // a `P` that is unusable alone stays unusable: the reference's error must not mend it
    nees_of(cov.matrix(), &Vector3::zeros())?;
    nees_of(&p, &true_error(cov, q_est, q_ref))
}

/// The consistency of one run over its scored samples.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Consistency {
    /// the error parametrization of the covariance: `body-rotation` or `euler-zyx`
    pub parametrization: &'static str,
    /// mean NEES over the scored samples with a usable covariance (3 dof: 3 when consistent)
    pub mean_nees: f64,
    /// fraction of those samples with NEES ≤ χ²₃(0.6827) = 3.527 (consistent: 0.683)
    pub within_1sigma: f64,
    /// fraction with NEES ≤ χ²₃(0.9545) = 8.025 (consistent: 0.954)
    pub within_2sigma: f64,
    /// fraction with NEES ≤ χ²₃(0.9973) = 14.156 (consistent: 0.997)
    pub within_3sigma: f64,
    /// samples the figures are over
    pub samples: usize,
    /// scored samples left out: covariance non-finite or not positive definite
    pub unusable_covariance_samples: usize,
    /// the reference's own error (std, deg) the NEES allows for; 0: the reference taken as exact
    pub reference_std_deg: f64,
}

/// The name of a covariance's parametrization.
pub fn parametrization(cov: &AttitudeCovariance<f64>) -> &'static str {
    match cov {
        AttitudeCovariance::BodyRotation(_) => "body-rotation",
        AttitudeCovariance::EulerZyx(_) => "euler-zyx",
    }
}

/// The consistency over the samples where `window` is true and the reference exists (and the
/// estimate is finite) — the samples [`crate::metrics::score`] scores — against a reference whose
/// own error has std `reference_std` (rad; 0: exact; [`nees_against`]). `None` when no such sample
/// has a usable covariance.
pub fn consistency(
    estimates: &[UnitQuaternion<f64>],
    covariance: &[AttitudeCovariance<f64>],
    reference: &[Option<UnitQuaternion<f64>>],
    window: &[bool],
    reference_std: f64,
) -> Option<Consistency> {
    let mut sum = 0.0;
    let mut n = 0usize;
    let mut within = [0usize; 3];
    let mut unusable = 0usize;
    let mut name = None;
    for (((q, p), r), &inside) in estimates.iter().zip(covariance).zip(reference).zip(window) {
        let Some(r) = r else { continue };
        if !inside || !q.coords.iter().all(|x| x.is_finite()) {
            continue;
        }
        name.get_or_insert(parametrization(p));
        match nees_against(p, q, r, reference_std) {
            Some(e) => {
                sum += e;
                n += 1;
                for (w, &c) in within.iter_mut().zip(&CHI2_3_QUANTILES) {
                    if e <= c {
                        *w += 1;
                    }
                }
            }
            None => unusable += 1,
        }
    }
    if n == 0 {
        return None;
    }
    let f = |k: usize| within[k] as f64 / n as f64;
    Some(Consistency {
        parametrization: name.unwrap_or("body-rotation"),
        mean_nees: sum / n as f64,
        within_1sigma: f(0),
        within_2sigma: f(1),
        within_3sigma: f(2),
        samples: n,
        unusable_covariance_samples: unusable,
        reference_std_deg: reference_std.to_degrees(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use nalgebra::Rotation3;
    use rand::SeedableRng;
    use rand_distr::{Distribution, StandardNormal};

    #[test]
    fn body_rotation_error_of_a_known_perturbation_gives_the_closed_form_nees() {
        let q_est = UnitQuaternion::from_euler_angles(0.7, -0.3, 2.9);
        let delta = Vector3::new(0.02, -0.05, 0.01);
        let q_ref = q_est * UnitQuaternion::from_scaled_axis(delta);
        let s = Vector3::new(0.01, 0.02, 0.04);
        let p = AttitudeCovariance::BodyRotation(Matrix3::from_diagonal(&s.component_mul(&s)));
        assert_relative_eq!(true_error(&p, &q_est, &q_ref), delta, epsilon = 1e-12);
        let hand = (0.02f64 / 0.01).powi(2) + (0.05f64 / 0.02).powi(2) + (0.01f64 / 0.04).powi(2);
        assert_relative_eq!(nees(&p, &q_est, &q_ref).unwrap(), hand, epsilon = 1e-9);
        // −q_ref is the same attitude.
        let neg = UnitQuaternion::new_unchecked(-q_ref.into_inner());
        assert_relative_eq!(nees(&p, &q_est, &neg).unwrap(), hand, epsilon = 1e-9);
        // a reference with an error of its own (std r): each axis's variance grows by r²
        let r = 0.015f64;
        let with_ref: f64 = (0..3).map(|i| delta[i] * delta[i] / (s[i] * s[i] + r * r)).sum();
        assert_relative_eq!(nees_against(&p, &q_est, &q_ref, r).unwrap(), with_ref, epsilon = 1e-9);
        assert_eq!(nees_against(&p, &q_est, &q_ref, 0.0), nees(&p, &q_est, &q_ref));
    }

    #[test]
    fn a_correlated_covariance_matches_the_explicit_inverse() {
        let a = Matrix3::new(2.0, 0.3, -0.1, 0.3, 1.0, 0.2, -0.1, 0.2, 0.5) * 1e-4;
        let d = Vector3::new(0.01, 0.003, -0.02);
        let hand = (d.transpose() * a.try_inverse().unwrap() * d)[0];
        assert_relative_eq!(nees_of(&a, &d).unwrap(), hand, epsilon = 1e-9);
    }

    #[test]
    fn euler_error_wraps_the_yaw_across_pi() {
        let q_est = UnitQuaternion::from_euler_angles(0.1, 0.2, 179f64.to_radians());
        let q_ref = UnitQuaternion::from_euler_angles(0.12, 0.19, -179f64.to_radians());
        let p = AttitudeCovariance::EulerZyx(Matrix3::identity());
        let d = true_error(&p, &q_est, &q_ref);
        assert_relative_eq!(d, Vector3::new(0.02, -0.01, 2f64.to_radians()), epsilon = 1e-9);
    }

    #[test]
    fn singular_or_non_finite_covariances_are_unusable_not_nan() {
        let d = Vector3::new(0.01, 0.0, 0.0);
        assert_eq!(nees_of(&Matrix3::zeros(), &d), None);
        assert_eq!(nees_of(&Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, 0.0)), &d), None);
        assert_eq!(
            nees_of(&Matrix3::from_diagonal(&Vector3::new(1.0, -1.0, 1.0)), &d),
            None
        );
        assert_eq!(nees_of(&(Matrix3::identity() * f64::NAN), &d), None);
        let q = vec![UnitQuaternion::identity(); 2];
        let r = vec![Some(UnitQuaternion::identity()); 2];
        let p = vec![AttitudeCovariance::BodyRotation(Matrix3::zeros()); 2];
        assert_eq!(consistency(&q, &p, &r, &[true, true], 0.0), None);
        assert_eq!(consistency(&q, &p, &r, &[true, true], 0.01), None);
    }

    #[test]
    fn errors_drawn_from_the_covariance_give_nees_3_and_the_gaussian_coverage() {
        // δ = L z with z ~ N(0, I): NEES ~ χ²₃ (mean 3, sd of the mean √(6/n) = 0.024 at n = 10⁴).
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let p = Matrix3::new(4.0, 1.0, 0.5, 1.0, 3.0, -0.4, 0.5, -0.4, 2.0) * 1e-5;
        let l = p.cholesky().unwrap().l();
        let n = 10_000;
        let mut qs = Vec::new();
        let mut refs = Vec::new();
        for k in 0..n {
            let z = Vector3::from_fn(|_, _| StandardNormal.sample(&mut rng));
            let q = UnitQuaternion::from_euler_angles(0.001 * k as f64, 0.3, -1.0);
            qs.push(q);
            refs.push(Some(q * UnitQuaternion::from_scaled_axis(l * z)));
        }
        let covs = vec![AttitudeCovariance::BodyRotation(p); n];
        let c = consistency(&qs, &covs, &refs, &vec![true; n], 0.0).unwrap();
        assert_eq!((c.samples, c.parametrization), (n, "body-rotation"));
        assert!((c.mean_nees - 3.0).abs() < 0.1, "{c:?}");
        assert!((c.within_1sigma - 0.6827).abs() < 0.015, "{c:?}");
        assert!((c.within_2sigma - 0.9545).abs() < 0.008, "{c:?}");
        assert!((c.within_3sigma - 0.9973).abs() < 0.003, "{c:?}");
    }

    #[test]
    fn in_euler_angles_the_reference_error_goes_through_the_euler_kinematics() {
        // At roll 0 and pitch θ, T = [[1, 0, tan θ], [0, 1, 0], [0, 0, 1/cos θ]] (paper eq. (6)):
        // T Tᵀ by hand.
        let th = 1.0f64;
        let q_ref = UnitQuaternion::from_euler_angles(0.0, th, 0.4);
        let p = AttitudeCovariance::EulerZyx(Matrix3::identity());
        let (t, c) = (th.tan(), th.cos());
        let hand = Matrix3::new(1.0 + t * t, 0.0, t / c, 0.0, 1.0, 0.0, t / c, 0.0, 1.0 / (c * c)) * 4e-4;
        assert_relative_eq!(reference_covariance(&p, &q_ref, 0.02), hand, epsilon = 1e-12);
        // level: the identity, as for the body rotation
        let level = UnitQuaternion::from_euler_angles(0.0, 0.0, -2.0);
        assert_relative_eq!(
            reference_covariance(&p, &level, 0.02),
            Matrix3::identity() * 4e-4,
            epsilon = 1e-12
        );
    }

    /// Errors drawn for the estimate from `P` and for the reference from `σ_r² I` (a body rotation of
    /// the true attitude), at a pitch of 50° where the Euler kinematics is far from the identity:
    /// against that reference the NEES is χ²₃ (mean 3) with the reference's covariance added, and
    /// inflated without it.
    #[test]
    fn errors_drawn_for_estimate_and_reference_give_nees_3_only_with_the_reference_covariance() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(12);
        let p = Matrix3::new(4.0, 1.0, 0.5, 1.0, 3.0, -0.4, 0.5, -0.4, 2.0) * 1e-5;
        let l = p.cholesky().unwrap().l();
        let sr = 0.006;
        let n = 10_000;
        for euler in [false, true] {
            let (mut qs, mut refs) = (Vec::new(), Vec::new());
            for k in 0..n {
                let z = Vector3::from_fn(|_, _| StandardNormal.sample(&mut rng));
                let w = Vector3::from_fn(|_, _| StandardNormal.sample(&mut rng));
                let truth = UnitQuaternion::from_euler_angles(0.35, 50f64.to_radians(), 0.001 * k as f64);
                let q_ref = truth * UnitQuaternion::from_scaled_axis(w * sr);
                let q_est = if euler {
                    // the Euler error is ref − est: the estimate is the truth's angles less L z
                    let (r, pi, y) = truth.euler_angles();
                    let d = l * z;
                    UnitQuaternion::from_euler_angles(r - d.x, pi - d.y, y - d.z)
                } else {
                    truth * UnitQuaternion::from_scaled_axis(-(l * z))
                };
                qs.push(q_est);
                refs.push(Some(q_ref));
            }
            let covs = vec![
                if euler {
                    AttitudeCovariance::EulerZyx(p)
                } else {
                    AttitudeCovariance::BodyRotation(p)
                };
                n
            ];
            let with = consistency(&qs, &covs, &refs, &vec![true; n], sr).unwrap();
            let without = consistency(&qs, &covs, &refs, &vec![true; n], 0.0).unwrap();
            assert!((with.mean_nees - 3.0).abs() < 0.1, "euler {euler}: {with:?}");
            assert!((with.within_1sigma - 0.6827).abs() < 0.015, "euler {euler}: {with:?}");
            assert_relative_eq!(with.reference_std_deg, sr.to_degrees(), epsilon = 1e-12);
            assert!(without.mean_nees > 4.5, "euler {euler}: {without:?}");
        }
    }

    #[test]
    fn the_rotation_vector_equals_the_matrix_logarithm() {
        // Independent route: δθ from the rotation matrix R_estᵀ R_ref.
        let q_est = UnitQuaternion::from_euler_angles(-1.2, 0.4, 0.2);
        let q_ref = UnitQuaternion::from_euler_angles(-1.1, 0.35, 0.3);
        let r: Rotation3<f64> = q_est.to_rotation_matrix().transpose() * q_ref.to_rotation_matrix();
        let p = AttitudeCovariance::BodyRotation(Matrix3::identity());
        assert_relative_eq!(true_error(&p, &q_est, &q_ref), r.scaled_axis(), epsilon = 1e-12);
    }
}
