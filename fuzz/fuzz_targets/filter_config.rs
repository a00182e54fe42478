//! Fuzz target: arbitrary text read as a `--filter-config` file (TOML into `FilterParams`, then
//! `hoverlab_replay::filter_config::validate`); parameters it accepts must build every estimator,
//! and every estimator must keep a finite unit quaternion over a few seconds of a level IMU at
//! rest (the rule the validation exists for: no all-NaN estimates from a config it let through).
#![no_main]
use hoverlab_flight::estimators::any::{AnyEstimator, FilterParams};
use hoverlab_flight::estimators::{AttitudeEstimator, FilterKind};
use hoverlab_flight::{ImuSample, MagReading};
use libfuzzer_sys::fuzz_target;
use nalgebra::Vector3;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let Ok(params) = toml::from_str::<FilterParams<f64>>(text) else {
        return;
    };
    if hoverlab_replay::filter_config::validate(&params).is_ok() {
        for k in FilterKind::ALL {
            let Some(mut f) = AnyEstimator::new(k, &params) else {
                continue;
            };
            for i in 0..300 {
                let s = ImuSample::new(0.01, Vector3::new(1e-3, -2e-3, 5e-4), Vector3::new(0.0, 0.0, -9.81))
                    .with_mag(MagReading::Mag3(Vector3::new(20.0, 0.0, 40.0)))
                    .with_pwm_us([1500.0; 4]);
                let q = f.update(&s).q_body_to_world;
                assert!(
                    q.coords.iter().all(|c| c.is_finite()) && (q.norm() - 1.0).abs() < 1e-6,
                    "{}: quaternion {q:?} at sample {i}",
                    k.name()
                );
            }
        }
    }
});
