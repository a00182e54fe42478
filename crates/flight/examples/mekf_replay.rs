//! Replays a recording through `mekf` for the instruction count of its update
//! (`tools/callgrind-mekf`): reads a BROAD `_std.csv` (ENU sensor frame, converted as the CLI does:
//! `v_B = (x, −y, −z)`), runs the first N samples (default 20000) and prints the final quaternion
//! so the work cannot be optimized away. The update is `Mekf::update`, which callgrind counts with
//! `--toggle-collect`.
//!
//! `cargo run --release -p hoverlab-flight --example mekf_replay -- FILE [N]`

use hoverlab_flight::estimators::mekf::{Mekf, Params};
use hoverlab_flight::{AttitudeEstimator, ImuSample, MagReading};
use nalgebra::Vector3;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let Some(path) = args.get(1) else {
        eprintln!("usage: mekf_replay FILE_std.csv [N]");
        std::process::exit(2);
    };
    let n: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(20000);
    let text = match std::fs::read_to_string(path) {
        Ok(t) => t,
        Err(e) => {
            eprintln!("mekf_replay: {path}: {e}");
            std::process::exit(1);
        }
    };
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap_or("").split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name);
    let names = [
        "t_s", "gyr_x", "gyr_y", "gyr_z", "acc_x", "acc_y", "acc_z", "mag_x", "mag_y", "mag_z",
    ];
    let Some(idx) = names.iter().map(|c| col(c)).collect::<Option<Vec<usize>>>() else {
        eprintln!("mekf_replay: {path}: header lacks one of {names:?}");
        std::process::exit(1);
    };
    let mut samples = Vec::with_capacity(n);
    let mut t_prev = None;
    for line in lines.take(n) {
        let v: Vec<f64> = line.split(',').map(|x| x.trim().parse().unwrap_or(f64::NAN)).collect();
        let g = |i: usize| v.get(idx[i]).copied().unwrap_or(f64::NAN);
        let dt = t_prev.map_or(1.0 / 285.714, |tp| g(0) - tp);
        t_prev = Some(g(0));
        let flip = |x: f64, y: f64, z: f64| Vector3::new(x, -y, -z);
        samples.push(
            ImuSample::new(dt, flip(g(1), g(2), g(3)), flip(g(4), g(5), g(6))).with_mag(MagReading::Mag3(flip(
                g(7),
                g(8),
                g(9),
            ))),
        );
    }
    let mut f = Mekf::new(Params::<f64>::default());
    let mut q = f.estimate().q_body_to_world;
    for s in &samples {
        q = run_update(&mut f, s);
    }
    println!("{} samples, final q = {:?}", samples.len(), q.coords.as_slice());
}

/// One update, not inlined, so that callgrind can count it by name.
#[inline(never)]
fn run_update(f: &mut Mekf<f64>, s: &ImuSample<f64>) -> nalgebra::UnitQuaternion<f64> {
    f.update(s).q_body_to_world
}
