//! Tables IV–VI (the vehicle held still with motors on) against the truth it was held at,
//! not against the experiment's own bookkeeping: the mean estimate must be the held
//! attitude — the heading the one the 2-axis compass of eq. (10) reads with the vehicle's
//! hard-iron bias, a closed form — and the error std the accelerometer's and compass's
//! noise level (`√(PSD · bandwidth)`, the paper's noise reading), the level of Table III.

use hoverlab_flight::estimators::FilterKind;
use hoverlab_model::Vehicle;
use hoverlab_sim::experiments::held_still;

/// The attitudes of Tables IV–VI (deg): level; φ = 10°; θ = 10°; headings 0, 10, 90, 180°.
const HELD: [[f64; 3]; 7] = [
    [0.0, 0.0, 0.0],
    [10.0, 0.0, 0.0],
    [0.0, 10.0, 0.0],
    [0.0, 0.0, 0.0],
    [0.0, 0.0, 10.0],
    [0.0, 0.0, 90.0],
    [0.0, 0.0, 180.0],
];

/// The paper's noise bandwidth (one sample's variance = the PSD · 1 Hz).
const BANDWIDTH_HZ: f64 = 1.0;

/// The heading (deg) the 2-axis compass of eq. (10) reads held level at heading `psi_deg`
/// with hard-iron bias `b` on a unit horizontal field along north:
/// `N̄ = (cos ψ + b_x, −sin ψ + b_y)`, heading `atan2(−N̄_y, N̄_x)`.
fn compass_heading_deg(psi_deg: f64, b: [f64; 3]) -> f64 {
    let psi = psi_deg.to_radians();
    (psi.sin() - b[1]).atan2(psi.cos() + b[0]).to_degrees()
}

fn wrap180(a: f64) -> f64 {
    (a + 180.0).rem_euclid(360.0) - 180.0
}

/// The error std of an estimator that follows the accelerometer's direction (deg): the axis's
/// noise std over g, `√(PSD · bandwidth) / g` (roll from a_y, pitch from a_x).
fn tilt_noise_std_deg(v: &Vehicle) -> [f64; 2] {
    let psd = v.accelerometer.noise_psd_m2_s4_hz;
    let g = 9.81;
    [
        ((psd[1] * BANDWIDTH_HZ).sqrt() / g).to_degrees(),
        ((psd[0] * BANDWIDTH_HZ).sqrt() / g).to_degrees(),
    ]
}

fn check_tables(v: &Vehicle, seed_base: u64) -> Vec<String> {
    let mut failures = Vec::new();
    let tilt_std = tilt_noise_std_deg(v);
    let compass_std = (v.compass.heading_noise_psd_deg2_hz * BANDWIDTH_HZ).sqrt();
    for (i, held) in HELD.iter().enumerate() {
        let r = held_still(v, *held, 20.0, FilterKind::Ekf, 1, seed_base + i as u64).unwrap();
        let want = [held[0], held[1], compass_heading_deg(held[2], v.compass.hard_iron_bias)];
        for k in 0..3 {
            let off = wrap180(r.mean_estimate_deg[k] - want[k]);
            // roll / pitch: the accelerometer's mean over 2000 samples is exact to 0.04°;
            // heading: the compass's, 0.01°; the EKF's gyro integration adds its bias residual
            println!(
                "held {held:?} axis {k}: mean {:.3} want {:.3} (off {off:.3}), std {:.3}",
                r.mean_estimate_deg[k], want[k], r.error[k].std
            );
            if off.abs() > 0.3 {
                failures.push(format!(
                    "held {held:?}: axis {k} mean estimate {:.3}° vs {:.3}°",
                    r.mean_estimate_deg[k], want[k]
                ));
            }
            // the error is taken against the held attitude itself
            let err_mean = wrap180(r.mean_estimate_deg[k] - held[k]);
            if (err_mean - r.error[k].mean).abs() > 1e-6 {
                failures.push(format!(
                    "held {held:?}: axis {k} error mean {} vs estimate − truth {err_mean}",
                    r.error[k].mean
                ));
            }
        }
        for (k, noise) in tilt_std.iter().enumerate() {
            let std = r.error[k].std;
            if !(0.85..=1.05).contains(&(std / noise)) {
                failures.push(format!(
                    "held {held:?}: axis {k} std {std:.3}° vs accelerometer noise {noise:.3}°"
                ));
            }
        }
        let ratio = r.error[2].std / compass_std;
        // at 10° of tilt the roll / pitch noise (1.7°) enters the heading through T(Φ), sin 10° · 1.7° ≈ 0.3°
        // in quadrature: 0.41° measured there, 0.31° level
        if !(0.7..=1.3).contains(&ratio) {
            failures.push(format!(
                "held {held:?}: heading std {:.3}° vs compass noise {compass_std:.3}°",
                r.error[2].std
            ));
        }
    }
    failures
}

#[test]
fn tables_iv_to_vi_estimate_the_held_attitude_on_the_prototype() {
    let v = Vehicle::default();
    let f = check_tables(&v, 100);
    assert!(f.is_empty(), "{}", f.join("\n"));
}

#[test]
fn tables_iv_to_vi_estimate_the_held_heading_within_1_degree_without_hard_iron() {
    let mut v = Vehicle::default();
    v.compass.hard_iron_bias = [0.0; 3];
    let f = check_tables(&v, 200);
    assert!(f.is_empty(), "{}", f.join("\n"));
    for (i, held) in HELD.iter().enumerate() {
        let r = held_still(&v, *held, 20.0, FilterKind::Ekf, 1, 300 + i as u64).unwrap();
        for k in 0..3 {
            let off = wrap180(r.mean_estimate_deg[k] - held[k]);
            assert!(
                off.abs() < 1.0,
                "held {held:?}: axis {k} mean {:.3}°",
                r.mean_estimate_deg[k]
            );
        }
    }
}
