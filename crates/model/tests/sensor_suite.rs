//! The sensor suite on a flying plant (paper section II-C): reproducibility per
//! seed, the accelerometer's convention and lever arm against finite differences
//! of the simulated trajectory, and the noise switch.

use hoverlab_flight::MagReading;
use hoverlab_model::params::RangeFinderMode;
use hoverlab_model::{Plant, PlantState, SensorConfig, SensorReadings, SensorSuite, Vehicle};
use nalgebra::Vector3;

const NOISE_OFF: SensorConfig = SensorConfig {
    noise: false,
    rate_hz: 100.0,
};

/// A plant that rolls, pitches and yaws: unequal rotor speeds, non-zero rates.
fn manoeuvring_plant(v: &Vehicle) -> Plant {
    let mut s = PlantState::hover(v).at_height(0.8);
    s.omega_body = Vector3::new(1.5, -2.0, 0.7);
    s.vel_body = Vector3::new(0.3, -0.2, 0.1);
    s.motor_omega_rad_s = [440.0, 380.0, 400.0, 420.0];
    Plant::new(v.clone(), s)
}

fn run(seed: u64, trial: u64, n: usize) -> Vec<SensorReadings> {
    let v = Vehicle::default();
    let mut plant = manoeuvring_plant(&v);
    let mut suite = SensorSuite::new(&v, SensorConfig::default(), seed, trial);
    let cmd = plant.state.motor_omega_rad_s;
    (0..n)
        .map(|_| {
            for _ in 0..10 {
                plant.step_omega_command(&cmd, 1e-3);
            }
            suite.sample(&plant)
        })
        .collect()
}

#[test]
fn the_same_seed_gives_identical_output() {
    let a = run(42, 3, 500);
    let b = run(42, 3, 500);
    assert_eq!(a, b);
    assert_ne!(a, run(42, 4, 500), "another trial must give other noise");
    assert_ne!(a, run(43, 3, 500), "another seed must give other noise");
}

#[test]
fn the_noise_stream_is_pinned() {
    // Change indication: the first gyro noise draw of seed 42, trial 0 (ChaCha20 +
    // rand_distr's StandardNormal). A change here means every recorded run changes.
    let v = Vehicle::default();
    let plant = Plant::new(v.clone(), PlantState::hover(&v).at_height(1.0));
    let mut suite = SensorSuite::new(&v, SensorConfig::default(), 42, 0);
    let r = suite.sample(&plant);
    let noise = r.gyr_body - r.gyro_bias_true;
    println!(
        "pinned: gyro noise {:?}, bias {:?}",
        noise.as_slice(),
        r.gyro_bias_true.as_slice()
    );
    let pinned = PINNED_GYRO_NOISE;
    for i in 0..3 {
        assert!(
            (noise[i] - pinned[i]).abs() < 1e-15,
            "axis {i}: {} vs pinned {}",
            noise[i],
            pinned[i]
        );
    }
}
const PINNED_GYRO_NOISE: [f64; 3] = [0.0038595492464251688, -0.02352053743924022, -0.057660045371526886];

#[test]
fn accelerometer_reads_minus_g_level_at_hover_rest() {
    let v = Vehicle::default();
    let plant = Plant::new(v.clone(), PlantState::hover(&v).at_height(1.0));
    let mut suite = SensorSuite::new(&v, NOISE_OFF, 1, 0);
    let r = suite.sample(&plant);
    println!("hover accelerometer {:?}", r.acc_body.as_slice());
    assert!(
        (r.acc_body - Vector3::new(0.0, 0.0, -9.81)).norm() < 1e-12,
        "{}",
        r.acc_body
    );
    assert_eq!(r.gyr_body, Vector3::zeros());
    assert_eq!(r.gyro_bias_true, Vector3::zeros());
    // level, ψ = 0: compass (1, 0) + hard iron (0.02, −0.01)
    let MagReading::Compass2 { x, y } = r.mag else {
        panic!("default compass is two-axis")
    };
    assert!((x - 1.02).abs() < 1e-12 && (y + 0.01).abs() < 1e-12);
    assert!(!r.range.saturated && (r.range.height_m - 1.0).abs() < 0.01);
}

#[test]
fn accelerometer_lever_arm_matches_a_finite_difference_of_the_trajectory() {
    // Independent reference: the sensor point's world position p + R r, differentiated
    // twice numerically along the simulated trajectory, gives f = Rᵀ (p̈_s − g).
    let v = Vehicle::default();
    let r_body = Vector3::from(v.accelerometer.position_m);
    let mut plant = manoeuvring_plant(&v);
    plant.state.pos_ned = Vector3::zeros(); // small coordinates: less rounding in the difference
    let cmd = plant.state.motor_omega_rad_s;
    // second difference: truncation h² p⁗ / 12 ≈ 4e-8 · 100 m/s⁴ here, rounding ε / h² ≈ 6e-9
    let h = 2e-4;
    let sub = 4;
    let sensor_pos = |p: &Plant| p.state.pos_ned + p.state.q_body_to_world * r_body;
    let p0 = sensor_pos(&plant);
    let advance = |p: &mut Plant| {
        for _ in 0..sub {
            p.step_omega_command(&cmd, h / sub as f64);
        }
    };
    advance(&mut plant);
    let p1 = sensor_pos(&plant);
    let mut suite = SensorSuite::new(&v, NOISE_OFF, 1, 0);
    let f_model = suite.sample(&plant).acc_body;
    let at_t1 = plant.clone();
    advance(&mut plant);
    let p2 = sensor_pos(&plant);
    let accel_fd = (p2 - 2.0 * p1 + p0) / (h * h);
    let f_fd = at_t1.state.q_body_to_world.inverse() * (accel_fd - Vector3::new(0.0, 0.0, 9.81));
    let lever = f_model - at_t1.kinematics().specific_force_body;
    println!("accelerometer: model {f_model:?}, finite difference {f_fd:?}, lever-arm part {lever:?}");
    assert!(lever.norm() > 0.1, "the lever arm must matter in this test: {lever}");
    assert!(
        (f_model - f_fd).norm() < 3e-6,
        "model {f_model} vs finite difference {f_fd}"
    );
}

#[test]
fn noise_off_sensors_equal_the_truth() {
    let v = Vehicle::default();
    let plant = manoeuvring_plant(&v);
    let mut suite = SensorSuite::new(&v, NOISE_OFF, 1, 0);
    let r = suite.sample(&plant);
    assert_eq!(r.gyr_body, plant.state.omega_body);
    let again = SensorSuite::new(&v, NOISE_OFF, 99, 7).sample(&plant);
    assert_eq!(r, again, "without noise the seed does not matter");
}

#[test]
fn noise_on_readings_scatter_by_the_configured_amount() {
    let v = Vehicle::default();
    let plant = Plant::new(v.clone(), PlantState::hover(&v).at_height(1.0));
    let mut suite = SensorSuite::new(&v, SensorConfig::default(), 8, 0);
    let n = 20_000;
    let mut s2 = 0.0;
    for _ in 0..n {
        let r = suite.sample(&plant);
        s2 += (r.acc_body.z + 9.81).powi(2);
    }
    let var = s2 / n as f64;
    let expect = 0.0302 * 100.0;
    assert!((var / expect - 1.0).abs() < 0.05, "{var} vs {expect}");
}

#[test]
fn range_finder_modes_through_the_suite() {
    let mut v = Vehicle::default();
    let plant = Plant::new(v.clone(), PlantState::hover(&v).at_height(2.0));
    let r = SensorSuite::new(&v, NOISE_OFF, 1, 0).sample(&plant).range;
    assert!(
        r.saturated && r.adc_counts == Some(0),
        "2 m is beyond the real sensor: {r:?}"
    );
    v.range_finder.mode = RangeFinderMode::Ideal;
    let r = SensorSuite::new(&v, NOISE_OFF, 1, 0).sample(&plant).range;
    assert!(!r.saturated && r.adc_counts.is_none() && (r.height_m - 2.0).abs() < 1e-12);
}

#[test]
fn bad_rates_are_refused_by_try_new() {
    let v = Vehicle::default();
    for rate_hz in [0.0, -100.0, f64::NAN, f64::INFINITY] {
        let cfg = SensorConfig { noise: true, rate_hz };
        assert!(SensorSuite::try_new(&v, cfg, 0, 0).is_err(), "{rate_hz}");
    }
    assert!(SensorSuite::try_new(&v, SensorConfig::default(), 0, 0).is_ok());
}
