//! Numerical hygiene of the MEKF's fast paths: the attitude stays a unit quaternion to
//! rounding over the whole fixture (the renormalization after each correction is one
//! Newton step from 1 while `|q|² − 1` is at rounding level), in f64 and f32, and a
//! quaternion far from unit (given through `initialize`) is renormalized exactly.

mod common;

use common::{MagMode, noisy, sample};
use hoverlab_flight::AttitudeEstimator;
use hoverlab_flight::estimators::mekf::{Mekf, Params};
use hoverlab_flight::types::Float;
use nalgebra::{Quaternion, UnitQuaternion, Vector3};

/// Largest `| |q| − 1 |` of the estimate over the fixture.
fn worst_norm_error<T: Float>(mag: MagMode) -> f64 {
    let mut f = Mekf::<T>::new(Params::default());
    let mut worst = 0.0f64;
    for r in &noisy() {
        let e = f.update(&sample::<T>(r, mag));
        let n: f64 = nalgebra::try_convert(e.q_body_to_world.norm()).unwrap();
        worst = worst.max((n - 1.0).abs());
    }
    worst
}

#[test]
fn the_attitude_stays_unit_to_rounding_over_the_fixture() {
    for mag in [MagMode::Mag3, MagMode::Compass2, MagMode::None] {
        let e64 = worst_norm_error::<f64>(mag);
        assert!(e64 < 1e-15, "{mag:?} f64: | |q| - 1 | up to {e64:e}");
        let e32 = worst_norm_error::<f32>(mag);
        assert!(e32 < 4e-7, "{mag:?} f32: | |q| - 1 | up to {e32:e}");
    }
}

#[test]
fn a_quaternion_far_from_unit_is_renormalized_exactly() {
    let rows = noisy();
    let mut f = Mekf::<f64>::new(Params::default());
    let q = UnitQuaternion::new_unchecked(Quaternion::new(1.3, 0.2, -0.1, 0.4));
    f.initialize(q, Vector3::zeros());
    let e = f.update(&sample::<f64>(&rows[0], MagMode::Mag3));
    assert!(
        (e.q_body_to_world.norm() - 1.0).abs() < 1e-15,
        "{}",
        e.q_body_to_world.norm()
    );
}
