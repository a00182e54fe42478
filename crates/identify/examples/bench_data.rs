//! Write simulated bench measurements (paper section II) for the paper's
//! prototype into a folder, to rehearse `hoverlab identify` before the bench:
//!
//! ```text
//! cargo run -p hoverlab-identify --example bench_data -- OUT_DIR
//! hoverlab identify range-finder --input OUT_DIR/range_finder.csv
//! ```
//!
//! Files: `range_finder.csv` (Fig. 3), `motor_static.csv` (Table I, Fig. 5),
//! `motor_step.csv` (Fig. 6), `imu_motors_on.csv` and `imu_motors_off.csv`
//! (section II-C; "off" with a quarter of the noise PSD).

use hoverlab_identify::synth;
use hoverlab_model::Vehicle;
use std::path::PathBuf;

fn main() -> std::io::Result<()> {
    let dir = PathBuf::from(std::env::args().nth(1).unwrap_or_else(|| "bench_data".into()));
    std::fs::create_dir_all(&dir)?;
    let v = Vehicle::default();
    let distances: Vec<f64> = (0..=28).map(|k| 10.0 + 5.0 * k as f64).collect();
    std::fs::write(
        dir.join("range_finder.csv"),
        synth::range_finder_sweep(&v, &distances, 3, 1).to_csv(),
    )?;
    let mut pwm: Vec<f64> = (1150..1300).map(f64::from).collect();
    pwm.extend((1300..=1900).step_by(10).map(f64::from));
    std::fs::write(
        dir.join("motor_static.csv"),
        synth::motor_sweep(&v, &pwm, 3.0, 2).to_csv(),
    )?;
    let step = synth::motor_step_response(&v, 1, 1250.0, 1350.0, 0.5, 2.0, 200.0, 4.0, 3);
    std::fs::write(dir.join("motor_step.csv"), step.to_csv())?;
    std::fs::write(
        dir.join("imu_motors_on.csv"),
        synth::imu_at_rest(&v, 100.0, 600.0, 4, 0).to_csv(),
    )?;
    let mut quiet = v.clone();
    quiet.gyro.noise_psd_deg2_s2_hz = v.gyro.noise_psd_deg2_s2_hz.map(|x| x / 4.0);
    quiet.accelerometer.noise_psd_m2_s4_hz = v.accelerometer.noise_psd_m2_s4_hz.map(|x| x / 4.0);
    std::fs::write(
        dir.join("imu_motors_off.csv"),
        synth::imu_at_rest(&quiet, 100.0, 600.0, 5, 0).to_csv(),
    )?;
    println!("wrote simulated bench data to {}", dir.display());
    Ok(())
}
