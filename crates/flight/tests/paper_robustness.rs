//! Scenarios for the paper's filters: bad readings never reach the state, the
//! EKF through θ = ±90°, the linear KF's 57° heading bound, snapshots, reset,
//! no magnetometer, and the start-up calibration.

mod paper_common;

use hoverlab_flight::attitude::quaternion_from_euler;
use hoverlab_flight::calibration::{CalibrationError, CalibrationParams, StartupCalibration};
use hoverlab_flight::estimators::dcm_complementary::DcmComplementary;
use hoverlab_flight::estimators::ekf::{self, Ekf, EkfBias};
use hoverlab_flight::estimators::linear_kf::LinearKf;
use hoverlab_flight::estimators::madgwick::Madgwick;
use hoverlab_flight::estimators::mahony::Mahony;
use hoverlab_flight::estimators::mekf::Mekf;
use hoverlab_flight::estimators::passive_complementary::{PassiveComplementary, PassiveComplementaryBias};
use hoverlab_flight::{AttitudeEstimate, AttitudeEstimator, Euler, ImuSample, MagReading};
use nalgebra::{UnitQuaternion, Vector3};
use paper_common::{Mag, Row, error_deg, rmse_deg, sample, to_f64};

const G: f64 = 9.81;

fn all_filters() -> Vec<Box<dyn AttitudeEstimator<f64>>> {
    vec![
        Box::new(DcmComplementary::new(Default::default())),
        Box::new(PassiveComplementary::new(Default::default())),
        Box::new(PassiveComplementaryBias::paper()),
        Box::new(LinearKf::new(Default::default())),
        Box::new(Ekf::paper()),
        Box::new(EkfBias::paper()),
        Box::new(Madgwick::new(Default::default())),
        Box::new(Mahony::new(Default::default())),
    ]
}

/// The paper's filters, the baselines and the MEKF (whose heading window is its own, so it is
/// not in [`all_filters`]).
fn all_filters_and_mekf() -> Vec<Box<dyn AttitudeEstimator<f64>>> {
    let mut v = all_filters();
    v.push(Box::new(Mekf::new(Default::default())));
    v
}

fn finite(e: &AttitudeEstimate<f64>) -> bool {
    let q = e.q_body_to_world.coords;
    q.iter().all(|v| v.is_finite())
        && [e.euler().roll, e.euler().pitch, e.euler().yaw]
            .iter()
            .all(|v| v.is_finite())
        && e.attitude_std.is_none_or(|s| s.iter().all(|v| v.is_finite()))
        && e.gyro_bias.is_none_or(|b| b.iter().all(|v| v.is_finite()))
}

/// The clean fixture with bad readings injected: (row, what) pairs.
fn corrupt(rows: &[Row], k: usize) -> (ImuSample<f64>, &'static str) {
    let mut s = sample::<f64>(&rows[k], Mag::Mag3);
    let what = match k {
        1000..=1009 => {
            s.gyr_body.y = f64::NAN;
            "gyr"
        }
        1500..=1504 => {
            s.gyr_body.x = f64::INFINITY;
            "gyr"
        }
        2000..=2009 => {
            s.acc_body.z = f64::NAN;
            "acc"
        }
        2500..=2504 => {
            s.acc_body = Vector3::zeros();
            "acc"
        }
        3000..=3009 => {
            s.mag = MagReading::Mag3(Vector3::new(f64::NAN, 0.0, 0.0));
            "mag"
        }
        3500..=3504 => {
            s.mag = MagReading::Compass2 {
                x: f64::NEG_INFINITY,
                y: 0.0,
            };
            "mag"
        }
        _ => "",
    };
    (s, what)
}

#[test]
fn nan_inf_and_zero_readings_never_reach_the_state() {
    let rows = paper_common::clean();
    for mut f in all_filters() {
        let name = f.name();
        let (q0, _) =
            hoverlab_flight::calibration::attitude_from_acc_mag(&rows[0].acc, &MagReading::Mag3(rows[0].mag)).unwrap();
        f.initialize(q0, Vector3::zeros());
        let mut prev = f.estimate();
        let mut est = vec![to_f64(&prev.q_body_to_world)];
        for k in 1..rows.len() {
            let (s, what) = corrupt(&rows, k);
            let e = f.update(&s);
            assert!(finite(&e), "{name}: non-finite estimate at row {k} ({what}): {e:?}");
            match what {
                "gyr" if name != "linear-kf" => {
                    assert!(e.flags.gyr_rejected, "{name}: row {k} gyro not flagged");
                    assert_eq!(
                        e.q_body_to_world, prev.q_body_to_world,
                        "{name}: a bad gyro must hold the state"
                    );
                    // a held state fused nothing: the other readings are flagged as not fused
                    assert!(
                        e.flags.acc_rejected && e.flags.mag_rejected,
                        "{name}: row {k} held, but flags {:?}",
                        e.flags
                    );
                }
                "gyr" => assert!(e.flags.gyr_rejected, "{name}: row {k} gyro not flagged"),
                "acc" => assert!(e.flags.acc_rejected, "{name}: row {k} accelerometer not flagged"),
                "mag" => assert!(e.flags.mag_rejected, "{name}: row {k} magnetometer not flagged"),
                _ => {}
            }
            prev = e;
            est.push(to_f64(&e.q_body_to_world));
        }
        let h = f.health();
        assert_eq!(
            (h.skipped_gyr, h.skipped_acc, h.skipped_mag),
            (15, 15, 15),
            "{name}: health {h:?}"
        );
        if name != "linear-kf" {
            // a held gyro loses the motion of those steps (the rule): the filter must
            // recover; 5 s after the last bad row (t = 35.04 s) it is back on the truth
            let all = rmse_deg(&est, &rows, 0.0);
            let after = rmse_deg(&est, &rows, 40.0);
            println!("{name}: RMSE with bad rows {all:.4}° overall, {after:.4}° from t = 40 s");
            assert!(after <= 0.3, "{name}: RMSE {after:.4}° after the bad rows");
        }
    }
}

/// Pitch at a constant ±0.5 rad/s from level for 6 s: θ passes ±90° at t = π s
/// (the attitude then reads θ = ±(180° − 0.5 t), φ = ψ = 180°). Exact gyro,
/// accelerometer and 3-axis magnetometer.
fn loop_through_vertical(rate: f64) -> Vec<(ImuSample<f64>, UnitQuaternion<f64>)> {
    let dt = 0.01;
    (1..=600)
        .map(|k| {
            let t = k as f64 * dt;
            let q = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), rate * t);
            let acc = q.inverse() * Vector3::new(0.0, 0.0, -G);
            let mag = q.inverse() * Vector3::new(1.0, 0.0, 0.0);
            let s = ImuSample::new(dt, Vector3::new(0.0, rate, 0.0), acc).with_mag(MagReading::Mag3(mag));
            (s, q)
        })
        .collect()
}

/// Pitch up to exactly 90° and hold there 3 s while turning slowly about body x
/// (0.05 rad/s), the worst case for T(Φ): the state sits on the singularity.
fn hold_at_vertical() -> Vec<(ImuSample<f64>, UnitQuaternion<f64>)> {
    let dt = 0.01;
    let up = std::f64::consts::FRAC_PI_2;
    let mut q = UnitQuaternion::identity();
    (1..=(157 + 300))
        .map(|k| {
            let w = if k <= 157 {
                Vector3::new(0.0, up / 1.57, 0.0)
            } else {
                Vector3::new(0.05, 0.0, 0.0)
            };
            q *= UnitQuaternion::from_scaled_axis(w * dt);
            let acc = q.inverse() * Vector3::new(0.0, 0.0, -G);
            let mag = q.inverse() * Vector3::new(1.0, 0.0, 0.0);
            (ImuSample::new(dt, w, acc).with_mag(MagReading::Mag3(mag)), q)
        })
        .collect()
}

#[test]
fn ekf_through_pitch_90_deg_clamps_flags_and_stays_finite() {
    for (label, run, settle) in [
        ("pitch up through +90°", loop_through_vertical(0.5), 400),
        ("pitch down through −90°", loop_through_vertical(-0.5), 400),
        ("held at +90°", hold_at_vertical(), usize::MAX),
    ] {
        // the paper's tunings trust the accelerometer and compass; the sensor-noise
        // tuning trusts the prediction, where T(Φ) is clamped
        let sensor_tuned = EkfBias::new(ekf::Params::from_sensor_noise(0.01, 0.05, 0.3, 0.02, 2e-5, 1e-4));
        let filters: [Box<dyn AttitudeEstimator<f64>>; 3] = [
            Box::new(Ekf::<f64>::paper()),
            Box::new(EkfBias::<f64>::paper()),
            Box::new(sensor_tuned),
        ];
        for mut f in filters {
            let name = f.name();
            let mut flagged = 0;
            let mut worst_after = 0.0f64;
            let mut worst = 0.0f64;
            for (k, (s, q)) in run.iter().enumerate() {
                let e = f.update(s);
                assert!(finite(&e), "{name}, {label}: non-finite estimate at step {k}: {e:?}");
                assert!(
                    e.euler().pitch.abs() <= std::f64::consts::FRAC_PI_2 + 1e-12,
                    "{name}: θ {}",
                    e.euler().pitch
                );
                if e.flags.gimbal_clamped {
                    flagged += 1;
                }
                let err = error_deg(&e.q_body_to_world, q);
                worst = worst.max(err);
                if k >= settle {
                    worst_after = worst_after.max(err);
                }
            }
            println!(
                "{name}, {label}: {flagged} clamped steps ({} in Health); worst error {worst:.3}°, \
                 2 s after the vertical {worst_after:.3}°",
                f.health().gimbal_clamps
            );
            assert!(flagged > 0, "{name}, {label}: θ reached 90° without a gimbal flag");
            assert_eq!(f.health().gimbal_clamps, flagged, "{name}");
            assert!(worst_after < 1.0, "{name}, {label}: did not recover, {worst_after:.3}°");
        }
    }
}

/// A step that carries θ past +90° maps the state to the equivalent triple
/// `(φ + π, π − θ, ψ + π)` and the covariance by `J P Jᵀ`, `J = diag(1, −1, 1, 1, 1, 1)`:
/// the predicted P = F P0 Fᵀ + Q dt with the pitch row and column negated (the diagonal unchanged).
#[test]
fn folding_the_pitch_past_90_deg_maps_the_covariance_by_the_folds_jacobian() {
    use hoverlab_flight::estimators::ekf::{idx, prediction_jacobian};
    use nalgebra::{Matrix6, Vector6};
    let params = ekf::Params::<f64> {
        p0: [0.01, 0.02, 0.03],
        bias_p0: 1e-4,
        ..ekf::Params::paper()
    };
    let mut f = EkfBias::new(params);
    let start = Euler {
        roll: 0.3,
        pitch: 89.9f64.to_radians(),
        yaw: -0.5,
    };
    f.initialize(quaternion_from_euler(&start), Vector3::new(0.01, -0.02, 0.015));
    let x0 = f.state_vector();
    let p0 = f.covariance();
    // 1 rad/s about body y (and some x, z) carries θ 0.5° past the vertical in one 10-ms step;
    // no accelerometer and no compass, so only the prediction acts
    let (w, dt) = (Vector3::new(0.2, 1.0, -0.3), 0.01);
    let fjac = prediction_jacobian(&x0, &w, dt);
    let q: Vec<f64> = params
        .bias_filter_q_k
        .iter()
        .map(|q| q / params.reference_dt * dt)
        .collect();
    let qb = params.bias_q_k / params.reference_dt * dt;
    let q = Matrix6::from_diagonal(&Vector6::new(q[0], q[1], q[2], qb, qb, qb));
    let mut j = Matrix6::identity();
    j[(idx::PITCH, idx::PITCH)] = -1.0;
    let want = j * (fjac * p0 * fjac.transpose() + q) * j;
    f.update(&ImuSample::new(dt, w, Vector3::zeros()));
    let x = f.state_vector();
    // θ̇ = cos φ u_y − sin φ u_z (eq. 6), u = ω − b
    let (sf, cf) = x0[idx::ROLL].sin_cos();
    let unfolded = x0[idx::PITCH] + dt * (cf * (w.y - x0[idx::BIAS_Y]) - sf * (w.z - x0[idx::BIAS_Z]));
    assert!(
        unfolded > std::f64::consts::FRAC_PI_2,
        "the step must cross 90°: {unfolded}"
    );
    assert!(
        x[idx::PITCH] < std::f64::consts::FRAC_PI_2,
        "θ folded back below 90°: {}",
        x[idx::PITCH]
    );
    let got = f.covariance();
    assert!(
        want[(idx::ROLL, idx::PITCH)].abs() > 1e-6,
        "the step must correlate roll and pitch"
    );
    let err = (got - want).abs().max();
    assert!(
        err < 1e-12 * want.abs().max(),
        "P after the fold\n{got}\nwanted J (F P0 Fᵀ + Q dt) Jᵀ\n{want}"
    );
}

/// Level, heading ramps 0 → 120° in 10 s and holds 5 s; the paper's 2-axis compass.
fn heading_ramp() -> Vec<(ImuSample<f64>, f64)> {
    let dt = 0.01;
    let rate = 12f64.to_radians();
    (1..=1500)
        .map(|k| {
            let t = k as f64 * dt;
            let (w, psi) = if t <= 10.0 {
                (rate, rate * t)
            } else {
                (0.0, rate * 10.0)
            };
            let s = ImuSample::new(dt, Vector3::new(0.0, 0.0, w), Vector3::new(0.0, 0.0, -G)).with_mag(
                MagReading::Compass2 {
                    x: psi.cos(),
                    y: -psi.sin(),
                },
            );
            (s, psi)
        })
        .collect()
}

#[test]
fn linear_kf_heading_saturates_near_57_deg_while_the_ekf_follows() {
    let mut kf = LinearKf::<f64>::new(Default::default());
    let mut ekf = Ekf::<f64>::paper();
    let (mut max_kf, mut max_truth, mut last_ekf) = (f64::MIN, f64::MIN, 0.0);
    for (s, psi) in heading_ramp() {
        max_kf = max_kf.max(kf.update(&s).euler().yaw.to_degrees());
        last_ekf = ekf.update(&s).euler().yaw.to_degrees();
        max_truth = max_truth.max(psi.to_degrees());
    }
    println!("truth reaches {max_truth:.1}°, linear KF at most {max_kf:.2}°, EKF ends at {last_ekf:.2}°");
    assert!(max_truth > 119.0);
    assert!(
        (50.0..=60.0).contains(&max_kf),
        "linear KF max heading {max_kf:.2}° (expected ≈ 57°)"
    );
    assert!((last_ekf - 120.0).abs() < 1.0, "EKF heading {last_ekf:.2}°");
    assert_eq!(kf.samples_without_pwm(), 1500, "samples without PWM are counted");
    assert!(kf.last_pwm_missing());
}

#[test]
fn linear_kf_uses_the_pwm_input() {
    // Motor 2 above PWM_0, motor 4 below: a roll moment (B row Ṗ = 1.0851 u2 − 1.0743 u4).
    let p = hoverlab_flight::estimators::linear_kf::Params::<f64>::default();
    let kf = LinearKf::new(p);
    let (ad, bd) = kf.discrete_model(0.01);
    // A is nilpotent: Ad = I + A dt, Bd = B dt + A B dt²/2 exactly
    assert!((ad[(3, 0)] - 0.01).abs() < 1e-15 && (ad[(3, 3)] - 1.0).abs() < 1e-15);
    assert!((bd[(0, 1)] - 1.0851 * 0.01).abs() < 1e-15, "{}", bd[(0, 1)]);
    assert!((bd[(3, 1)] - 1.0851 * 0.5e-4).abs() < 1e-15, "{}", bd[(3, 1)]);
    let mut kf = LinearKf::new(p);
    let mut pwm = p.pwm0_us;
    pwm[1] += 10.0;
    pwm[3] -= 10.0;
    // no sensors but the gyro reading zero would fight the model: give no sensor at all but PWM
    let s = ImuSample::new(0.01, Vector3::new(f64::NAN, f64::NAN, f64::NAN), Vector3::zeros()).with_pwm_us(pwm);
    for _ in 0..10 {
        kf.update(&s);
    }
    let rate_p = kf.state_vector()[0];
    let expected = (1.0851 + 1.0743) * 10.0 * 0.1;
    println!("P after 0.1 s of roll command: {rate_p:.4} rad/s (model {expected:.4})");
    assert!((rate_p - expected).abs() < 1e-9, "P {rate_p} vs {expected}");
    assert_eq!(kf.samples_without_pwm(), 0);
    assert!(!kf.last_pwm_missing(), "the last sample had its PWM");
}

/// Measurements equal to the model's outputs, eq. (13) `y = C x + D u` with the PWM input's
/// feedthrough `D` (eq. 13d), leave the linear KF on its model's trajectory
/// `x_k+1 = Ad x_k + Bd u`: every innovation is zero, the accelerometer's included only if
/// the filter predicts it with `+ D u`.
#[test]
fn linear_kf_fed_its_models_outputs_follows_the_model() {
    use nalgebra::{Matrix6, Matrix6x4, Vector4, Vector6};
    let p = hoverlab_flight::estimators::linear_kf::Params::<f64>::default();
    let mut kf = LinearKf::new(p);
    let dt = 0.01;
    let (ad, bd) = kf.discrete_model(dt);
    let mut pwm = p.pwm0_us;
    pwm[0] += 8.0;
    pwm[1] += 3.0;
    pwm[2] -= 6.0;
    let u = Vector4::from(pwm) - Vector4::from(p.pwm0_us);
    let c = Matrix6::from_fn(|i, j| p.c[i][j]);
    let d = Matrix6x4::from_fn(|i, j| p.d[i][j]);
    assert!((d * u).norm() > 0.5, "the feedthrough is exercised: D u = {}", d * u);
    let mut x = Vector6::zeros();
    for k in 0..50 {
        x = ad * x + bd * u;
        let y = c * x + d * u;
        let ny = y[5];
        let s = ImuSample::new(dt, Vector3::new(y[2], y[3], y[4]), Vector3::new(y[0], y[1], -9.8))
            .with_mag(MagReading::Compass2 {
                x: (1.0 - ny * ny).sqrt(),
                y: ny,
            })
            .with_pwm_us(pwm);
        kf.update(&s);
        let err = (kf.state_vector() - x).norm();
        assert!(
            err < 1e-9 * (1.0 + x.norm()),
            "step {k}: state off the model by {err:e}"
        );
    }
}

/// A time step that is not finite and positive holds the linear KF's state, flags every
/// sensor and is counted with the gyro; a PWM with a NaN in it is no PWM (u = 0, counted).
#[test]
fn linear_kf_holds_on_a_bad_time_step_and_takes_a_nan_pwm_as_missing() {
    let p = hoverlab_flight::estimators::linear_kf::Params::<f64>::default();
    let good = ImuSample::new(0.01, Vector3::new(0.1, -0.05, 0.02), Vector3::new(0.3, -0.2, -9.8));
    let mut kf = LinearKf::new(p);
    kf.update(&good);
    let x = kf.state_vector();
    for (n, dt) in [0.0, -0.01, f64::NAN, f64::INFINITY].into_iter().enumerate() {
        let mut s = good;
        s.dt = dt;
        let e = kf.update(&s);
        assert_eq!(kf.state_vector(), x, "dt = {dt}");
        assert!(
            e.flags.gyr_rejected && e.flags.acc_rejected && e.flags.mag_rejected,
            "dt = {dt}"
        );
        assert_eq!(kf.health().skipped_gyr as usize, n + 1, "dt = {dt}");
    }
    let (mut with_nan, mut without) = (LinearKf::new(p), LinearKf::new(p));
    let mut pwm = p.pwm0_us;
    pwm[0] += 20.0;
    pwm[1] = f64::NAN;
    with_nan.update(&good.with_pwm_us(pwm));
    without.update(&good);
    assert_eq!(with_nan.state_vector(), without.state_vector());
    assert!(with_nan.last_pwm_missing());
    assert_eq!(with_nan.samples_without_pwm(), 1);
}

#[test]
fn linear_kf_discretizes_a_non_nilpotent_model_to_its_taylor_order() {
    // A user's model with rate damping (−4 1/s) and a coupling, so that A² ≠ 0: Ad and Bd are
    // the second- and third-order Taylor series of exp(A dt) and ∫₀^dt exp(A s) ds B, so they
    // differ from the matrix exponential (nalgebra's Padé) by at most the first dropped term,
    // (‖A‖ dt)³/6 · e^(‖A‖ dt) and (‖A‖ dt)³ dt ‖B‖/24 · e^(‖A‖ dt)
    let mut p = hoverlab_flight::estimators::linear_kf::Params::<f64>::default();
    for i in 0..3 {
        p.a[i][i] = -4.0;
    }
    p.a[0][1] = 2.0;
    p.a[4][0] = 0.5;
    let kf = LinearKf::new(p);
    let dt = 0.02;
    let (ad, bd) = kf.discrete_model(dt);
    let a = nalgebra::SMatrix::<f64, 6, 6>::from_fn(|i, j| p.a[i][j]);
    let b = nalgebra::SMatrix::<f64, 6, 4>::from_fn(|i, j| p.b[i][j]);
    assert!((a * a).amax() > 1.0, "the test model must not be nilpotent");
    // exp of the augmented [[A, B], [0, 0]] dt: its top blocks are exp(A dt) and the integral
    let mut m = nalgebra::SMatrix::<f64, 10, 10>::zeros();
    m.fixed_view_mut::<6, 6>(0, 0).copy_from(&(a * dt));
    m.fixed_view_mut::<6, 4>(0, 6).copy_from(&(b * dt));
    let e = m.exp();
    let (ad_ref, bd_ref) = (
        e.fixed_view::<6, 6>(0, 0).into_owned(),
        e.fixed_view::<6, 4>(0, 6).into_owned(),
    );
    let x = a.norm() * dt;
    let (tol_a, tol_b) = (x.powi(3) / 6.0 * x.exp(), x.powi(3) * dt * b.norm() / 24.0 * x.exp());
    let (da, db) = ((ad - ad_ref).amax(), (bd - bd_ref).amax());
    println!("non-nilpotent A: |Ad − exp| {da:.2e} (bound {tol_a:.2e}), |Bd − ∫exp B| {db:.2e} (bound {tol_b:.2e})");
    assert!(da <= tol_a, "Ad off by {da:e} > {tol_a:e}");
    assert!(db <= tol_b, "Bd off by {db:e} > {tol_b:e}");
    // and the second-order terms are there: without A² dt²/2 the error would be far larger
    let first_order = nalgebra::SMatrix::<f64, 6, 6>::identity() + a * dt;
    assert!((first_order - ad_ref).amax() > 2.0 * tol_a);
}

#[test]
fn a_clone_is_a_snapshot_that_continues_exactly_and_reset_returns_to_new() {
    let rows = paper_common::noisy();
    for mut f in all_filters() {
        let name = f.name();
        let fresh = f.estimate();
        for r in &rows[..3000] {
            f.update(&sample(r, Mag::Mag3));
        }
        // Box<dyn …> is not Clone: compare two runs of the same type through the concrete types below
        f.reset();
        assert_eq!(f.estimate(), fresh, "{name}: reset is not the state after construction");
        assert_eq!(f.health(), Default::default(), "{name}: reset keeps Health");
    }
    fn check<E: AttitudeEstimator<f64> + Clone + PartialEq + std::fmt::Debug>(mut f: E, rows: &[Row]) {
        let new = f.clone();
        for r in &rows[..3000] {
            f.update(&sample(r, Mag::Mag3));
        }
        let mut snapshot = f.clone();
        for r in &rows[3000..] {
            let a = f.update(&sample(r, Mag::Mag3));
            let b = snapshot.update(&sample(r, Mag::Mag3));
            assert_eq!(a, b, "{}: snapshot diverged", f.name());
        }
        f.reset();
        assert_eq!(f, new, "{}: reset differs from construction", f.name());
    }
    check(DcmComplementary::new(Default::default()), &rows);
    check(PassiveComplementary::new(Default::default()), &rows);
    check(PassiveComplementaryBias::paper(), &rows);
    check(LinearKf::new(Default::default()), &rows);
    check(Ekf::paper(), &rows);
    check(EkfBias::paper(), &rows);
}

#[test]
fn without_magnetometer_heading_is_gyro_only_and_tilt_is_still_right() {
    let rows = paper_common::clean();
    let mut f = Ekf::<f64>::paper();
    let q0 = rows[0].q_true;
    f.initialize(q0, Vector3::zeros());
    let mut worst_tilt = 0.0f64;
    let mut e = f.estimate();
    for r in &rows[1..] {
        e = f.update(&sample(r, Mag::None));
        let down_est = e.q_body_to_world.inverse() * Vector3::z();
        let down_true = r.q_true.inverse() * Vector3::z();
        worst_tilt = worst_tilt.max(down_est.angle(&down_true).to_degrees());
    }
    println!("ekf without magnetometer: worst tilt error {worst_tilt:.4}°");
    assert!(!e.heading_observable);
    assert!(e.flags.mag_rejected);
    assert_eq!(
        f.health().skipped_mag,
        0,
        "an absent magnetometer is not a skipped reading"
    );
    assert!(worst_tilt < 0.3, "tilt error {worst_tilt:.4}°");
    // and with the compass back, the heading is observable again
    let e = f.update(&sample(&rows[0], Mag::Compass2));
    assert!(e.heading_observable);
}

#[test]
fn ekf_bias_learns_the_fixture_gyro_bias() {
    let rows = paper_common::noisy();
    let mut f = EkfBias::<f64>::new(ekf::Params::from_sensor_noise(0.01, 0.05, 0.3, 0.02, 2e-5, 1e-4));
    paper_common::run::<f64, _>(&mut f, &rows, Mag::Mag3);
    let b = f.estimate().gyro_bias.unwrap();
    println!("ekf-bias (sensor tuning) bias after 60 s: {b:?} (truth 0.02 rad/s each)");
    assert!((b - Vector3::repeat(0.02)).amax() < 0.005, "bias {b:?}");
    // the paper's λi = 5 makes this estimate noisy: compare its mean over the last 30 s
    let mut f = PassiveComplementaryBias::<f64>::paper();
    let (q0, _) =
        hoverlab_flight::calibration::attitude_from_acc_mag(&rows[0].acc, &MagReading::Mag3(rows[0].mag)).unwrap();
    f.initialize(q0, Vector3::zeros());
    let mut sum = Vector3::zeros();
    for r in &rows[1..] {
        let b = f.update(&sample(r, Mag::Mag3)).gyro_bias.unwrap();
        if r.t >= 30.0 {
            sum += b;
        }
    }
    let b = sum / 3000.0;
    println!("passive-complementary-bias mean bias over 30–60 s: {b:?}");
    assert!((b - Vector3::repeat(0.02)).amax() < 0.005, "bias {b:?}");
}

/// A deterministic pseudo-noise in [−1, 1] (no rand in the flight crate's dev-deps).
fn noise(k: usize, axis: usize) -> f64 {
    let x = ((k * 3 + axis) as f64 * 12.9898).sin() * 43758.5453;
    2.0 * (x - x.floor()) - 1.0
}

fn rest_samples(n: usize, bias: Vector3<f64>, att: &Euler<f64>, mag: bool) -> Vec<ImuSample<f64>> {
    let q = quaternion_from_euler(att);
    (0..n)
        .map(|k| {
            let nz = |a: usize| Vector3::new(noise(k, a), noise(k, a + 1), noise(k, a + 2));
            let gyr = bias + nz(0) * 0.05;
            let acc = q.inverse() * Vector3::new(0.0, 0.0, -G) + nz(3) * 0.5;
            let s = ImuSample::new(0.01, gyr, acc);
            if mag {
                s.with_mag(MagReading::Mag3(
                    q.inverse() * Vector3::new(0.5, 0.0, 0.8) + nz(6) * 0.01,
                ))
            } else {
                s
            }
        })
        .collect()
}

#[test]
fn calibration_at_rest_gives_bias_and_attitude_and_initializes_every_filter() {
    let bias = Vector3::new(0.012, -0.017, 0.008);
    let att = Euler {
        roll: 0.05,
        pitch: -0.08,
        yaw: 2.0,
    };
    let mut cal = StartupCalibration::new(CalibrationParams::<f64>::default());
    for s in rest_samples(300, bias, &att, true) {
        cal.push(&s);
    }
    let r = cal.finish().expect("at rest");
    let e = r.euler();
    println!(
        "calibration: bias error {:.2e} rad/s, roll {:.3}°, pitch {:.3}°, yaw {:.3}°",
        (r.gyro_bias - bias).norm(),
        e.roll.to_degrees(),
        e.pitch.to_degrees(),
        e.yaw.to_degrees()
    );
    assert!((r.gyro_bias - bias).norm() < 0.005);
    assert!(error_deg(&r.q_body_to_world, &quaternion_from_euler(&att)) < 1.0);
    assert!(r.heading_observable && r.samples == 300);
    for mut f in all_filters() {
        r.apply(f.as_mut());
        let err = error_deg(&f.estimate().q_body_to_world, &r.q_body_to_world);
        assert!(err < 1e-9, "{}: initialize gave {err}°", f.name());
    }
    // ekf-bias starts its bias state at the calibration's
    let mut f = EkfBias::<f64>::paper();
    r.apply(&mut f);
    assert_eq!(f.estimate().gyro_bias, Some(r.gyro_bias));
}

#[test]
fn calibration_refuses_motion_short_windows_and_reports_heading_without_mag() {
    let level = Euler::default();
    let p = CalibrationParams::<f64>::default();
    // too few samples, too short
    let mut cal = StartupCalibration::new(p);
    for s in rest_samples(20, Vector3::zeros(), &level, true) {
        cal.push(&s);
    }
    assert_eq!(cal.finish(), Err(CalibrationError::TooFewSamples));
    let mut cal = StartupCalibration::new(p);
    for s in rest_samples(150, Vector3::zeros(), &level, true) {
        cal.push(&s);
    }
    assert_eq!(cal.finish(), Err(CalibrationError::TooShort));
    // turning at 0.5 rad/s about z: the mean gyro is no bias
    let mut cal = StartupCalibration::new(p);
    for s in rest_samples(300, Vector3::new(0.0, 0.0, 0.5), &level, true) {
        cal.push(&s);
    }
    assert_eq!(cal.finish(), Err(CalibrationError::GyroBiasTooLarge));
    // tilting by 60° during the window (gyro and accelerometer consistent)
    let mut cal = StartupCalibration::new(p);
    let tilt_rate = 60f64.to_radians() / 3.0;
    for (k, mut s) in rest_samples(300, Vector3::zeros(), &level, true)
        .into_iter()
        .enumerate()
    {
        let a = tilt_rate * 0.01 * k as f64;
        s.acc_body = Vector3::new(G * a.sin(), 0.0, -G * a.cos());
        s.gyr_body.y += tilt_rate;
        cal.push(&s);
    }
    let err = cal.finish().unwrap_err();
    println!("tilting window: {err}");
    assert!(
        matches!(err, CalibrationError::GyroBiasTooLarge | CalibrationError::AccNotAtRest),
        "{err:?}"
    );
    // the accelerometer alone sees a shake: ±5 m/s² along x, switching every 0.25 s. (This
    // used to alternate every sample; the rest test now measures the noise from successive
    // differences and refuses only the motion beyond it, and a ±5 m/s² alternation at the
    // Nyquist rate is indistinguishable from vibration noise of σ = 5 m/s², which averages out
    // of the mean like any noise: a motion has to last longer than a sample to be one.)
    let mut cal = StartupCalibration::new(p);
    for (k, mut s) in rest_samples(300, Vector3::zeros(), &level, true)
        .into_iter()
        .enumerate()
    {
        s.acc_body.x += if (k / 25) % 2 == 0 { 5.0 } else { -5.0 };
        cal.push(&s);
    }
    assert_eq!(cal.finish(), Err(CalibrationError::AccNotAtRest));
    // NaN samples are ignored; no magnetometer gives heading 0, not observable
    let mut cal = StartupCalibration::new(p);
    for (k, mut s) in rest_samples(
        300,
        Vector3::zeros(),
        &Euler {
            roll: 0.1,
            pitch: 0.0,
            yaw: 1.0,
        },
        false,
    )
    .into_iter()
    .enumerate()
    {
        if k % 10 == 0 {
            s.gyr_body.x = f64::NAN;
        }
        cal.push(&s);
    }
    let r = cal.finish().expect("at rest");
    assert_eq!(r.samples, 270);
    assert!(!r.heading_observable);
    assert!(
        r.euler().yaw.abs() < 1e-12 && (r.euler().roll - 0.1).abs() < 0.01,
        "{:?}",
        r.euler()
    );
}

#[test]
fn paper_presets_are_the_printed_numbers() {
    let p = ekf::Params::<f64>::paper();
    assert_eq!((p.q_k, p.p0), ([0.02, 0.02, 2.0], [0.0; 3]));
    assert_eq!(p.r_k, [0.09325, 0.08853, 0.245, 0.3012, 0.1961, 0.295]);
    let f = ekf::Params::<f64>::paper_feedback();
    assert_eq!(f.q_k, [0.05, 0.05, 0.1]);
    assert_eq!(f.r_k, [0.2, 0.2, 0.05, 0.05, 0.1, 0.01]);
    // eq. (26) is printed "for both filters": the bias filter's angle Q is the same
    assert_eq!(f.bias_filter_q_k, [0.05, 0.05, 0.1]);
    // the bias filter's default angle Q: section II-C's gyro PSD over one 10-ms step, in rad²
    let deg = std::f64::consts::PI / 180.0;
    for (q, s) in p.bias_filter_q_k.iter().zip([0.245, 0.301, 0.196]) {
        assert!(
            (q - s * deg * deg * 0.01).abs() < 1e-18,
            "{q} vs PSD {s} (°/s)²/Hz · 10 ms"
        );
    }
    let l = hoverlab_flight::estimators::linear_kf::Params::<f64>::default();
    assert_eq!(l.q_k, [0.001, 0.001, 1.0, 0.001, 0.001, 10.0]);
    assert_eq!(l.p0, [1.0; 6]);
    let pc = hoverlab_flight::estimators::passive_complementary::Params::<f64>::default();
    assert_eq!((pc.k_mag, pc.k_acc, pc.k_bias), (0.5, 0.6, 5.0));
    assert_eq!(
        hoverlab_flight::estimators::dcm_complementary::Params::<f64>::default().time_constant,
        0.8
    );
}

#[test]
fn the_sensor_noise_tuning_is_its_closed_form() {
    // dt = 5 ms, σ_g = 0.05 rad/s, σ_a = 0.3 m/s², σ_ψ = 0.02 rad, bias walk 2e-5 rad/s, P0 1e-4 rad²
    let p = ekf::Params::<f64>::from_sensor_noise(0.005, 0.05, 0.3, 0.02, 2e-5, 1e-4);
    let qa = (0.05f64 * 0.005).powi(2);
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-15 * b.abs().max(1e-300);
    for q in p.q_k.iter().chain(p.bias_filter_q_k.iter()) {
        assert!(close(*q, qa), "angle Q {q} vs (σ_g dt)² = {qa}");
    }
    assert!(close(p.bias_q_k, 4e-10), "bias walk {}", p.bias_q_k);
    assert!(
        close(p.r_k[0], 0.09) && close(p.r_k[1], 0.09) && close(p.acc_z_var, 0.09),
        "{:?}",
        p
    );
    assert!(close(p.r_k[5], 4e-4), "heading variance {}", p.r_k[5]);
    assert_eq!(p.p0, [1e-4; 3]);
    assert_eq!(p.reference_dt, 0.005, "the per-step Q refer to the given step");
    // what the sensors do not set stays the paper's
    let d = ekf::Params::<f64>::paper();
    assert_eq!(
        (p.r_k[2..5].to_vec(), p.bias_p0, p.gravity),
        (d.r_k[2..5].to_vec(), d.bias_p0, d.gravity)
    );
}

#[test]
fn dcm_low_and_high_pass_sum_to_one_across_the_heading_wrap() {
    // Both attitudes agree (exact data): the output must equal them at every step,
    // including when ψ crosses ±180° (the paper's atan discontinuity).
    let dt = 0.01;
    let rate = 1.0; // rad/s about z, starting at ψ = 170°
    let mut f = DcmComplementary::<f64>::new(Default::default());
    let start = 170f64.to_radians();
    f.initialize(
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), start),
        Vector3::zeros(),
    );
    let mut worst = 0.0f64;
    for k in 1..=300 {
        let psi = start + rate * dt * k as f64;
        let q = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), psi);
        let s = ImuSample::new(dt, Vector3::new(0.0, 0.0, rate), Vector3::new(0.0, 0.0, -G))
            .with_mag(MagReading::Mag3(q.inverse() * Vector3::x()));
        let e = f.update(&s);
        worst = worst.max(error_deg(&e.q_body_to_world, &q));
    }
    println!("dcm-complementary across the ψ wrap: worst error {worst:.5}°");
    assert!(worst < 0.01, "worst error {worst}°");
}

#[test]
fn the_kalman_filters_report_their_euler_covariance_block() {
    // The estimate's NEES and σ-coverage (`estimate`'s diagnostics) read the attitude covariance
    // through the trait: for the Euler-angle Kalman filters it is the (φ, θ, ψ) block of P.
    let rows = paper_common::noisy();
    let mut kf = LinearKf::<f64>::new(Default::default());
    let mut e = Ekf::<f64>::paper();
    let mut eb = EkfBias::<f64>::paper();
    for r in &rows[..500] {
        kf.update(&sample(r, Mag::Mag3));
        e.update(&sample(r, Mag::Mag3));
        eb.update(&sample(r, Mag::Mag3));
    }
    use hoverlab_flight::AttitudeCovariance;
    let block = |p: nalgebra::Matrix6<f64>, at: usize| p.fixed_view::<3, 3>(at, at).into_owned();
    let lk = hoverlab_flight::estimators::linear_kf::idx::ROLL;
    let ek = ekf::idx::ROLL;
    for (name, reported, want) in [
        ("linear-kf", kf.attitude_covariance(), block(kf.covariance(), lk)),
        ("ekf", e.attitude_covariance(), block(e.covariance(), ek)),
        ("ekf-bias", eb.attitude_covariance(), block(eb.covariance(), ek)),
    ] {
        let Some(AttitudeCovariance::EulerZyx(m)) = reported else {
            panic!("{name}: no Euler-angle covariance reported ({reported:?})");
        };
        assert_eq!(m, want, "{name}: the reported covariance is not P's attitude block");
        assert!(m.trace() > 0.0, "{name}: empty covariance");
    }
}

#[test]
fn initialize_sets_the_attitude_of_every_filter() {
    // an attitude no sensor has shown the filter: the estimate must be it, before any update
    let q = UnitQuaternion::from_euler_angles(0.3, -0.2, 1.1);
    for mut f in all_filters_and_mekf() {
        let name = f.name();
        f.initialize(q, Vector3::zeros());
        let e = f.estimate();
        let err = e.q_body_to_world.angle_to(&q).to_degrees();
        assert!(
            err < 1e-6,
            "{name}: initialize({q:?}) gives {:?}, {err}° off",
            e.q_body_to_world
        );
    }
}

/// Every filter says the heading is observable while a compass reading was fused within
/// `HEADING_OBSERVABLE_TIMEOUT` (1 s) and not after: 0.5 s after the last reading it still is,
/// 1.5 s after it no longer. Madgwick's and Mahony's rule is their own (this sample's field was
/// fused), so they say no at once.
#[test]
fn the_heading_is_observable_for_a_second_after_the_last_compass_reading() {
    let dt = 0.01;
    let level = Vector3::new(0.0, 0.0, -9.81);
    let with_mag = ImuSample::new(dt, Vector3::zeros(), level).with_mag(MagReading::Mag3(Vector3::new(0.4, 0.0, 0.8)));
    let without = ImuSample::new(dt, Vector3::zeros(), level);
    for mut f in all_filters() {
        let name = f.name();
        for _ in 0..100 {
            f.update(&with_mag);
        }
        assert!(f.estimate().heading_observable, "{name}: with a compass");
        for _ in 0..50 {
            f.update(&without);
        }
        let timeout_rule = !matches!(name, "madgwick" | "mahony");
        assert_eq!(
            f.estimate().heading_observable,
            timeout_rule,
            "{name}: 0.5 s after the last compass reading"
        );
        for _ in 0..100 {
            f.update(&without);
        }
        assert!(
            !f.estimate().heading_observable,
            "{name}: 1.5 s after the last compass reading"
        );
        // the same without the accelerometer either: the clock runs on
        for _ in 0..100 {
            f.update(&with_mag);
        }
        let blind = ImuSample::new(dt, Vector3::zeros(), Vector3::new(f64::NAN, f64::NAN, f64::NAN));
        for _ in 0..150 {
            f.update(&blind);
        }
        assert!(
            !f.estimate().heading_observable,
            "{name}: 1.5 s without compass or accelerometer"
        );
    }
}

/// A field along gravity has no horizontal part to take a heading from: the complementary
/// filters gate it (counted as gated, not as an invalid reading) and say the heading is not
/// observable.
#[test]
fn a_vertical_field_is_gated_by_the_complementary_filters_and_the_ekfs() {
    let filters: Vec<Box<dyn AttitudeEstimator<f64>>> = vec![
        Box::new(DcmComplementary::new(Default::default())),
        Box::new(PassiveComplementary::new(Default::default())),
        Box::new(PassiveComplementaryBias::paper()),
        Box::new(Ekf::paper()),
        Box::new(EkfBias::paper()),
    ];
    let s = ImuSample::new(0.01, Vector3::zeros(), Vector3::new(0.0, 0.0, -9.81))
        .with_mag(MagReading::Mag3(Vector3::new(0.0, 0.0, 0.8)));
    for mut f in filters {
        f.initialize(UnitQuaternion::identity(), Vector3::zeros());
        for _ in 0..150 {
            f.update(&s);
        }
        let h = f.health();
        assert_eq!((h.gated_mag, h.skipped_mag), (150, 0), "{}", f.name());
        assert!(!f.estimate().heading_observable, "{}", f.name());
    }
}

/// The gyro bias given to `initialize` is subtracted from every reading: a body at rest whose
/// gyro reads only that bias (≈ 3 °/s per axis), with no other sensor, keeps its attitude.
/// (Madgwick's filter has no bias and ignores it, as documented: it turns by the bias.)
#[test]
fn every_filter_subtracts_the_gyro_bias_it_was_given() {
    let q = UnitQuaternion::from_euler_angles(0.2, -0.1, 0.7);
    let bias = Vector3::new(0.05, -0.04, 0.06);
    let nan = Vector3::new(f64::NAN, f64::NAN, f64::NAN);
    for mut f in all_filters_and_mekf() {
        let name = f.name();
        f.initialize(q, bias);
        for _ in 0..100 {
            f.update(&ImuSample::new(0.01, bias, nan));
        }
        let err = f.estimate().q_body_to_world.angle_to(&q).to_degrees();
        if name == "madgwick" {
            let turned = bias.norm().to_degrees();
            assert!(
                (err - turned).abs() < 0.01 * turned,
                "{name}: {err}° against the bias's {turned}°"
            );
        } else {
            assert!(err < 0.01, "{name}: {err}° off after 1 s of a gyro reading its bias");
        }
    }
}
