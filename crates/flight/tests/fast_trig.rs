//! The libm-free `atan2`/`asin` of the Euler output ([`atan2_fast`], [`asin_fast`])
//! against the platform's libm: within 2 ulp of it (glibc's are correctly rounded
//! but for rare cases) over every octant, near the octant boundaries, at tiny and
//! huge ratios and at the special values (signed zeros, infinities, NaN).

use hoverlab_flight::attitude::{asin_fast, atan2_fast};
use proptest::prelude::*;
use proptest::test_runner::RngSeed;

/// Distance in ulps between two f64 of the same sign (or both zero).
fn ulps(a: f64, b: f64) -> u64 {
    if a == b {
        return 0;
    }
    assert_eq!(a.is_sign_negative(), b.is_sign_negative(), "{a} vs {b}: signs differ");
    (a.abs().to_bits() as i64 - b.abs().to_bits() as i64).unsigned_abs()
}

/// Largest ulp distance of [`atan2_fast`] from libm's `atan2` on the four sign combinations of `(y, x)`.
fn worst_atan2(y: f64, x: f64) -> u64 {
    [(y, x), (-y, x), (y, -x), (-y, -x)]
        .iter()
        .map(|&(y, x)| ulps(atan2_fast(y, x), y.atan2(x)))
        .max()
        .unwrap()
}

/// Every octant boundary (`b/a` = tan(π/8), 1, tan(3π/8)) and the axes, with neighbours.
#[test]
fn atan2_at_the_octant_boundaries_and_axes() {
    let t8 = std::f64::consts::SQRT_2 - 1.0;
    for r in [0.0, 1e-300, 1e-20, 1e-8, t8, 0.5, 1.0, 2.0, 1.0 / t8, 1e8, 1e20, 1e300] {
        for k in -40i64..=40 {
            let r = if r == 0.0 {
                0.0
            } else {
                f64::from_bits((r.to_bits() as i64 + k) as u64)
            };
            for x in [1.0, 3.7e-5, 2.9e7] {
                let y = r * x;
                let u = worst_atan2(y, x);
                assert!(u <= 2, "atan2({y}, {x}): {u} ulp");
                let u = worst_atan2(x, y);
                assert!(u <= 2, "atan2({x}, {y}): {u} ulp");
            }
        }
    }
}

/// Signed zeros, infinities and NaN take libm's values.
#[test]
fn atan2_special_values_are_libm_s() {
    let s = [
        0.0,
        -0.0,
        1.0,
        -1.0,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::MIN_POSITIVE,
        5e-324,
    ];
    for &y in &s {
        for &x in &s {
            let (a, b) = (atan2_fast(y, x), y.atan2(x));
            assert!(
                a.to_bits() == b.to_bits() || ulps(a, b) <= 2,
                "atan2({y}, {x}): {a} vs {b}"
            );
        }
    }
    assert!(atan2_fast(f64::NAN, 1.0).is_nan() && atan2_fast(1.0, f64::NAN).is_nan());
    assert!(asin_fast(1.5f64).is_nan() && asin_fast(f64::NAN).is_nan());
    assert_eq!(asin_fast(1.0f64), std::f64::consts::FRAC_PI_2);
    assert_eq!(asin_fast(-1.0f64), -std::f64::consts::FRAC_PI_2);
    assert_eq!(asin_fast(0.0f64).to_bits(), 0.0f64.to_bits());
    assert_eq!(asin_fast(-0.0f64).to_bits(), (-0.0f64).to_bits());
}

/// A dense sweep of the angle over the full circle, and of `asin` over [−1, 1]: the
/// largest error, in rad, is below 4.5e-16 (the ≤ 1e-9 rad the Euler output promises
/// with 6 orders of magnitude to spare).
#[test]
fn sweeps_over_the_circle_and_the_asin_domain() {
    let n = 200_000;
    let (mut worst_ulp, mut worst_rad) = (0u64, 0.0f64);
    for i in 0..=n {
        let th = -std::f64::consts::PI + 2.0 * std::f64::consts::PI * i as f64 / n as f64;
        let (y, x) = (th.sin(), th.cos());
        let (a, b) = (atan2_fast(y, x), y.atan2(x));
        worst_ulp = worst_ulp.max(ulps(a, b));
        worst_rad = worst_rad.max((a - b).abs());
        let s = -1.0 + 2.0 * i as f64 / n as f64;
        let (a, b) = (asin_fast(s), s.asin());
        worst_ulp = worst_ulp.max(ulps(a, b));
        worst_rad = worst_rad.max((a - b).abs());
    }
    assert!(
        worst_ulp <= 2 && worst_rad < 4.5e-16,
        "{worst_ulp} ulp, {worst_rad:e} rad"
    );
}

/// `asin` near ±1, where its derivative is unbounded.
#[test]
fn asin_near_one() {
    for k in 0..2000u64 {
        let s = f64::from_bits(1.0f64.to_bits() - k * k);
        for s in [s, -s] {
            let u = ulps(asin_fast(s), s.asin());
            assert!(u <= 2, "asin({s}): {u} ulp");
        }
    }
}

/// f32: within 3 ulp of f32 (libm's f64 result rounded to f32 as the reference).
#[test]
fn f32_is_accurate_to_f32() {
    let n = 100_000;
    for i in 0..=n {
        let th = -std::f64::consts::PI + 2.0 * std::f64::consts::PI * i as f64 / n as f64;
        let (y, x) = (th.sin() as f32, th.cos() as f32);
        let a = atan2_fast(y, x);
        let b = (y as f64).atan2(x as f64) as f32;
        let d = (a.to_bits() as i64 - b.to_bits() as i64).unsigned_abs();
        assert!(d <= 2 || a == b, "atan2({y}, {x}) f32: {a} vs {b}");
        let s = (-1.0 + 2.0 * i as f64 / n as f64) as f32;
        let (a, b) = (asin_fast(s), (s as f64).asin() as f32);
        let d = (a.to_bits() as i64 - b.to_bits() as i64).unsigned_abs();
        assert!(d <= 3 || a == b, "asin({s}) f32: {a} vs {b}");
    }
}

proptest! {
    // a fixed seed: the same cases on every run (the project's streams are all seeded)
    #![proptest_config(ProptestConfig {
        cases: 20_000,
        rng_seed: RngSeed::Fixed(20240607),
        ..ProptestConfig::default()
    })]

    /// Random points of every octant and of widely different scales.
    #[test]
    fn atan2_within_2_ulp_of_libm(y in -1.0..1.0f64, x in -1.0..1.0f64, ey in -30i32..30, ex in -30i32..30) {
        let (y, x) = (y * 2f64.powi(ey), x * 2f64.powi(ex));
        prop_assume!(x != 0.0 || y != 0.0);
        let u = worst_atan2(y, x);
        prop_assert!(u <= 2, "atan2({}, {}): {} ulp", y, x, u);
    }

    /// Random sines of the whole domain.
    #[test]
    fn asin_within_2_ulp_of_libm(s in -1.0..=1.0f64) {
        let u = ulps(asin_fast(s), s.asin());
        prop_assert!(u <= 2, "asin({}): {} ulp", s, u);
    }
}
