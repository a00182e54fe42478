//! A runtime choice among the estimators: [`AnyEstimator`] holds one of them and is itself an
//! [`AttitudeEstimator`], so a host tool picks filters by name (`--filter mekf`) and a board can
//! switch filter without allocation (the enum is as large as its largest variant).
//!
//! [`FilterParams`] holds every estimator's `Params`; with the `serde` feature it reads from a
//! TOML file with one section per filter, named as on the command line (`[mekf]`, `[ekf]`,
//! `[dcm-complementary]`, …). Sections and fields left out keep their defaults; an unknown
//! section or field is an error.
//!
//! # Example
//! ```
//! use hoverlab_flight::estimators::any::{AnyEstimator, FilterParams};
//! use hoverlab_flight::estimators::FilterKind;
//! use hoverlab_flight::{AttitudeEstimator, ImuSample};
//! use nalgebra::Vector3;
//!
//! let params = FilterParams::<f64>::default();
//! let mut est = AnyEstimator::new(FilterKind::Mekf, &params).expect("mekf is built in");
//! assert_eq!(est.name(), "mekf");
//! let e = est.update(&ImuSample::new(0.01, Vector3::zeros(), Vector3::new(0.0, 0.0, -9.81)));
//! assert!(e.q_body_to_world.angle() < 1e-9);
//! ```

use super::{
    AttitudeEstimator, FilterKind, dcm_complementary, ekf, linear_kf, madgwick, mahony, mekf, passive_complementary,
};
use crate::types::{AttitudeCovariance, AttitudeEstimate, Float, Health, ImuSample};
use nalgebra::{UnitQuaternion, Vector3};

/// Declares [`FilterParams`], [`AnyEstimator`] and their dispatch from one list:
/// `Variant(kind, "toml-section", params field, estimator type, params type)`.
macro_rules! any_estimator {
    ($($variant:ident($kind:path, $section:literal, $field:ident, $est:ty, $params:ty)),+ $(,)?) => {
        /// Every estimator's parameters, one field per filter (the TOML sections of
        /// `--filter-config`, named as the filters on the command line).
        #[derive(Clone, Debug, PartialEq)]
        #[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
        #[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
        #[cfg_attr(feature = "serde", serde(bound(
            serialize = "T: Float + serde::Serialize",
            deserialize = "T: Float + serde::Deserialize<'de>"
        )))]
        pub struct FilterParams<T: Float> {
            $(
                #[doc = concat!("`[", $section, "]`")]
                #[cfg_attr(feature = "serde", serde(rename = $section))]
                pub $field: $params,
            )+
        }

        impl<T: Float> Default for FilterParams<T> {
            fn default() -> Self {
                Self { $($field: <$params>::default(),)+ }
            }
        }

        /// One of the estimators, chosen at run time.
        #[derive(Clone, Debug)]
        #[allow(clippy::large_enum_variant)]
        pub enum AnyEstimator<T: Float> {
            $(
                #[doc = concat!("`", $section, "`")]
                $variant($est),
            )+
        }

        impl<T: Float> AnyEstimator<T> {
            /// The estimator `kind` with its parameters from `params`; `None` when this build
            /// does not have that estimator.
            pub fn new(kind: FilterKind, params: &FilterParams<T>) -> Option<Self> {
                #[allow(unreachable_patterns)]
                match kind {
                    $($kind => Some(AnyEstimator::$variant(<$est>::new(params.$field.clone()))),)+
                    _ => None,
                }
            }

            /// Which estimator this is.
            pub fn kind(&self) -> FilterKind {
                match self {
                    $(AnyEstimator::$variant(_) => $kind,)+
                }
            }

            /// The estimator inside, as the trait.
            pub fn as_dyn(&self) -> &dyn AttitudeEstimator<T> {
                match self {
                    $(AnyEstimator::$variant(e) => e,)+
                }
            }

            /// The estimator inside, as the trait (mutable).
            pub fn as_dyn_mut(&mut self) -> &mut dyn AttitudeEstimator<T> {
                match self {
                    $(AnyEstimator::$variant(e) => e,)+
                }
            }
        }

        /// Whether this build has an estimator of `kind`.
        pub fn is_available(kind: FilterKind) -> bool {
            matches!(kind, $($kind)|+)
        }
    };
}

any_estimator! {
    DcmComplementary(FilterKind::DcmComplementary, "dcm-complementary", dcm_complementary,
        dcm_complementary::DcmComplementary<T>, dcm_complementary::Params<T>),
    PassiveComplementary(FilterKind::PassiveComplementary, "passive-complementary", passive_complementary,
        passive_complementary::PassiveComplementary<T>, passive_complementary::Params<T>),
    PassiveComplementaryBias(FilterKind::PassiveComplementaryBias, "passive-complementary-bias",
        passive_complementary_bias, passive_complementary::PassiveComplementaryBias<T>, passive_complementary::Params<T>),
    LinearKf(FilterKind::LinearKf, "linear-kf", linear_kf, linear_kf::LinearKf<T>, linear_kf::Params<T>),
    Ekf(FilterKind::Ekf, "ekf", ekf, ekf::Ekf<T>, ekf::Params<T>),
    EkfBias(FilterKind::EkfBias, "ekf-bias", ekf_bias, ekf::EkfBias<T>, ekf::Params<T>),
    Mekf(FilterKind::Mekf, "mekf", mekf, mekf::Mekf<T>, mekf::Params<T>),
    Madgwick(FilterKind::Madgwick, "madgwick", madgwick, madgwick::Madgwick<T>, madgwick::Params<T>),
    Mahony(FilterKind::Mahony, "mahony", mahony, mahony::Mahony<T>, mahony::Params<T>),
}

impl<T: Float> AttitudeEstimator<T> for AnyEstimator<T> {
    fn name(&self) -> &'static str {
        self.kind().name()
    }
    fn update(&mut self, sample: &ImuSample<T>) -> AttitudeEstimate<T> {
        self.as_dyn_mut().update(sample)
    }
    fn estimate(&self) -> AttitudeEstimate<T> {
        self.as_dyn().estimate()
    }
    fn initialize(&mut self, q_body_to_world: UnitQuaternion<T>, gyro_bias: Vector3<T>) {
        self.as_dyn_mut().initialize(q_body_to_world, gyro_bias)
    }
    fn reset(&mut self) {
        self.as_dyn_mut().reset()
    }
    fn health(&self) -> Health {
        self.as_dyn().health()
    }
    fn attitude_covariance(&self) -> Option<AttitudeCovariance<T>> {
        self.as_dyn().attitude_covariance()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::MagReading;

    #[test]
    fn every_available_kind_builds_and_names_itself() {
        let params = FilterParams::<f64>::default();
        for kind in FilterKind::ALL {
            match AnyEstimator::new(kind, &params) {
                Some(e) => {
                    assert!(is_available(kind));
                    assert_eq!(e.kind(), kind);
                    assert_eq!(e.name(), kind.name());
                }
                None => assert!(!is_available(kind)),
            }
        }
    }

    #[test]
    fn every_kind_is_built_in() {
        for kind in FilterKind::ALL {
            assert!(is_available(kind), "{}", kind.name());
        }
    }

    #[test]
    fn the_selector_runs_exactly_as_the_estimator_inside() {
        let params = FilterParams::<f64>::default();
        let mut any = AnyEstimator::new(FilterKind::Mekf, &params).unwrap();
        let mut direct = mekf::Mekf::new(params.mekf);
        for k in 0..200 {
            let t = k as f64 * 0.01;
            let s = ImuSample::new(
                0.01,
                Vector3::new(0.3 * t.sin(), 0.1, -0.2),
                Vector3::new(0.5, -0.2, -9.7),
            )
            .with_mag(MagReading::Mag3(Vector3::new(0.4, 0.1, 0.9)));
            assert_eq!(any.update(&s), direct.update(&s));
        }
        assert_eq!(any.health(), direct.health());
        any.reset();
        direct.reset();
        assert_eq!(any.estimate(), direct.estimate());
    }
}
