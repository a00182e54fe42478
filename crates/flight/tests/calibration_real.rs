//! The start-up calibration on a real IMU at rest: BROAD trial 07's excerpt
//! (`crates/replay/tests/data/broad/`, CC BY 4.0), whose first 7 s lie still on the
//! table. Its magnetometer's noise is correlated from sample to sample (lag-2
//! differences 2.7 times the lag-1 ones: a slower sensor brought to the IMU's
//! 286 Hz), which the white-noise formula for the heading trend's error did not
//! know: on several 2-s windows it saw turns of 0.3–0.5 °/s beyond 3 of its σ, and
//! took them off the gyro bias. The optical reference is the independent witness
//! that the body did not turn.

use hoverlab_flight::calibration::{CalibrationParams, StartupCalibration};
use hoverlab_flight::{ImuSample, MagReading};
use nalgebra::{Quaternion, UnitQuaternion, Vector3};

/// One row of the excerpt, converted as the CLI does (sensor z-up to body: `v_B = (x, −y, −z)`).
struct Row {
    t: f64,
    gyr: Vector3<f64>,
    acc: Vector3<f64>,
    mag: Vector3<f64>,
    /// the optical reference, sensor to ENU (a rotation about the vertical is a heading change
    /// in either frame)
    q_ref: UnitQuaternion<f64>,
}

fn excerpt() -> Vec<Row> {
    let path = format!(
        "{}/../replay/tests/data/broad/07_undisturbed_fast_rotation_B_excerpt_std.csv",
        env!("CARGO_MANIFEST_DIR")
    );
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().expect("header").split(',').collect();
    let col = |name: &str| {
        header
            .iter()
            .position(|h| *h == name)
            .unwrap_or_else(|| panic!("{path}: no {name}"))
    };
    let names = [
        "t_s", "gyr_x", "gyr_y", "gyr_z", "acc_x", "acc_y", "acc_z", "mag_x", "mag_y", "mag_z", "quat_w", "quat_x",
        "quat_y", "quat_z",
    ];
    let idx: Vec<usize> = names.iter().map(|n| col(n)).collect();
    let flip = |x: f64, y: f64, z: f64| Vector3::new(x, -y, -z);
    lines
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|x| x.trim().parse().expect("number")).collect();
            let g = |i: usize| v[idx[i]];
            Row {
                t: g(0),
                gyr: flip(g(1), g(2), g(3)),
                acc: flip(g(4), g(5), g(6)),
                mag: flip(g(7), g(8), g(9)),
                q_ref: UnitQuaternion::from_quaternion(Quaternion::new(g(10), g(11), g(12), g(13))),
            }
        })
        .collect()
}

/// The reference's mean rate about the vertical over rows `a..b` (°/s).
fn reference_turn_deg_s(rows: &[Row], a: usize, b: usize) -> f64 {
    let d = rows[a].q_ref.inverse() * rows[b - 1].q_ref;
    let world = rows[a].q_ref * d.scaled_axis();
    world.z.to_degrees() / (rows[b - 1].t - rows[a].t)
}

#[test]
fn a_still_imu_with_a_correlated_magnetometer_is_not_taken_for_a_turning_one() {
    let rows = excerpt();
    let dt = rows[1].t - rows[0].t;
    let n = (2.0 / dt).ceil() as usize;
    // 2-s windows starting every 0.5 s over the rest (the motion starts after 25.5 s)
    let starts: Vec<usize> = (0..).map(|k| k * n / 4).take_while(|&s| rows[s + n].t < 25.5).collect();
    assert!(starts.len() >= 10, "{} windows", starts.len());
    for &s in &starts {
        let turn = reference_turn_deg_s(&rows, s, s + n);
        // the witness: the optical reference does not turn (at most 0.03 °/s over these windows)
        assert!(
            turn.abs() < 0.05,
            "window at {:.1} s: the reference turns {turn:.3} °/s",
            rows[s].t
        );
        let mut cal = StartupCalibration::new(CalibrationParams::<f64>::default());
        for r in &rows[s..s + n] {
            cal.push(&ImuSample::new(dt, r.gyr, r.acc).with_mag(MagReading::Mag3(r.mag)));
        }
        let c = cal
            .finish()
            .unwrap_or_else(|e| panic!("window at {:.1} s: {e}", rows[s].t));
        assert!(
            !c.turning,
            "window at {:.1} s: a turn of {:.2} °/s taken off the bias (the reference: {turn:.3} °/s)",
            rows[s].t,
            c.turn_rate_body.norm().to_degrees()
        );
        // still, the bias is the mean gyro
        let mean = rows[s..s + n].iter().map(|r| r.gyr).sum::<Vector3<f64>>() / n as f64;
        assert!((c.gyro_bias - mean).amax() < 1e-12, "window at {:.1} s", rows[s].t);
    }
}
