//! `mekf` does not care how the IMU is mounted: turning the sensor in its case by a fixed
//! rotation `M` (every reading `v' = M v`) turns the body frame and nothing else, so the
//! estimate must be the same attitude of the world, `R'_WB = R_WB Mᵀ`, with the gyro bias
//! `b' = M b` and the attitude covariance (body rotation) `Σ' = M Σ Mᵀ`. The reference is that
//! closed form, not an earlier run: a per-axis step in the filter (a gate, a variance clamp, a
//! range, a noise meter read axis by axis) would break it. Checked on both fixtures, from a
//! start on the side as well as level, sample by sample, fusing every sample and, down-sampled,
//! every third. `tools/mekf-reversed` checks the same on BROAD's trials (identical scores) and,
//! beside it, the trials played backwards.

mod common;

use common::{MagMode, Row, body_rotation_covariance, load, q64, sample};
use hoverlab_flight::AttitudeEstimator;
use hoverlab_flight::estimators::mekf::{Mekf, Params};
use nalgebra::{Rotation3, UnitQuaternion};

/// The mountings: a quarter turn about body x (the IMU on its side), and a turn about no
/// particular axis (Euler x-y-z 120°, 0°, 45°).
fn mountings() -> [(&'static str, Rotation3<f64>); 2] {
    [
        (
            "90° about x",
            Rotation3::from_euler_angles(90f64.to_radians(), 0.0, 0.0),
        ),
        (
            "120°, 0°, 45°",
            Rotation3::from_euler_angles(120f64.to_radians(), 0.0, 45f64.to_radians()),
        ),
    ]
}

fn remounted(rows: &[Row], m: &Rotation3<f64>) -> Vec<Row> {
    rows.iter()
        .map(|r| Row {
            gyr: m * r.gyr,
            acc: m * r.acc,
            mag: m * r.mag,
            ..*r
        })
        .collect()
}

/// The angle between two attitudes (deg), from the vector part of `a ⊗ b⁻¹`: `2 asin |v|`,
/// exact near zero, where `2 acos |w|` cannot resolve below 3e-6°.
fn angle_deg(a: &UnitQuaternion<f64>, b: &UnitQuaternion<f64>) -> f64 {
    let d = a * b.inverse();
    (2.0 * d.quaternion().imag().norm().min(1.0).asin()).to_degrees()
}

/// Largest gaps over the run between the remounted filter and the closed form: attitude (deg),
/// bias (rad/s), covariance (relative, Frobenius).
fn gaps(rows: &[Row], m: &Rotation3<f64>, params: Params<f64>) -> (f64, f64, f64) {
    let moved = remounted(rows, m);
    let q_m = UnitQuaternion::from_rotation_matrix(m);
    let (mut a, mut b) = (Mekf::new(params), Mekf::new(params));
    let (mut att, mut bias, mut cov) = (0.0f64, 0.0f64, 0.0f64);
    for (r, r_m) in rows.iter().zip(&moved) {
        let ea = a.update(&sample::<f64>(r, MagMode::Mag3));
        let eb = b.update(&sample::<f64>(r_m, MagMode::Mag3));
        att = att.max(angle_deg(&q64(&eb), &(q64(&ea) * q_m.inverse())));
        let (Some(ba), Some(bb)) = (ea.gyro_bias, eb.gyro_bias) else {
            panic!("mekf reports its gyro bias");
        };
        bias = bias.max((bb - m * ba).amax());
        let (sa, sb) = (body_rotation_covariance(&a), body_rotation_covariance(&b));
        let want = m.matrix() * sa * m.matrix().transpose();
        cov = cov.max((sb - want).norm() / want.norm());
    }
    (att, bias, cov)
}

#[test]
fn a_remounted_imu_gives_the_same_attitude_bias_and_covariance() {
    for fixture in ["synthetic_imu_100hz.csv", "hover_vibration_100hz.csv"] {
        let rows = load(fixture);
        // fusing every sample, and every third (the down-sampled path of a fast IMU)
        let fusing = [
            Params::default(),
            Params {
                fusion_period: 0.03,
                ..Params::default()
            },
        ];
        for ((name, m), params) in mountings().into_iter().flat_map(|mount| fusing.map(|p| (mount, p))) {
            let (att, bias, cov) = gaps(&rows, &m, params);
            let name = format!("{name}, fusion period {} s", params.fusion_period);
            // f64 rounding (1e-16 a step), kept there by a filter that forgets (measured: 4e-13°,
            // 3e-15 rad/s, 8e-15)
            assert!(att < 1e-9, "{fixture}, {name}: attitude {att:.2e}° from R_WB Mᵀ");
            assert!(bias < 1e-12, "{fixture}, {name}: bias {bias:.2e} rad/s from M b");
            assert!(
                cov < 1e-10,
                "{fixture}, {name}: covariance {cov:.2e} (relative) from M Σ Mᵀ"
            );
        }
    }
}
