//! `hoverlab bench`: the full loop's simulated seconds per wall second on one
//! thread, each estimator's ns per sample, and the CARE / DARE solve times.
//! (Criterion benchmarks, `cargo bench`, measure the same pieces more carefully.)

use anyhow::Result;
use hoverlab_flight::estimators::any::FilterParams;
use hoverlab_flight::estimators::{AttitudeEstimator, FilterKind};
use hoverlab_flight::{ImuSample, MagReading};
use hoverlab_sim::closed_loop::build_filter;
use hoverlab_sim::{Designed, RunOptions};
use nalgebra::Vector3;
use serde_json::json;
use std::collections::BTreeMap;
use std::hint::black_box;
use std::time::Instant;

/// Arguments of `hoverlab bench`.
#[derive(clap::Args)]
#[command(after_help = "Examples:
  hoverlab bench
  hoverlab bench --vehicle my_vehicle.toml --json")]
pub struct Args {
    /// Print the figures as JSON.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    vehicle: crate::common::VehicleArg,
}

/// Median of `reps` timings of `f`, in seconds.
fn median_s(reps: usize, mut f: impl FnMut()) -> f64 {
    let mut t: Vec<f64> = (0..reps)
        .map(|_| {
            let s = Instant::now();
            f();
            s.elapsed().as_secs_f64()
        })
        .collect();
    t.sort_by(f64::total_cmp);
    t[t.len() / 2]
}

/// Run the benchmarks.
pub fn run(args: Args) -> Result<()> {
    let vehicle = args.vehicle.load()?;
    // The full loop: plant + motors + sensors + EKF + dlqr8, on this thread.
    let sc = hoverlab_sim::experiments::table7(FilterKind::Ekf);
    let designed = Designed::paper(&vehicle, sc.rates.control_hz)?;
    let wall = median_s(5, || {
        black_box(hoverlab_sim::run(&sc, &vehicle, &designed, 0, RunOptions { record: false }).ok());
    });
    let sim_realtime_factor = (sc.duration_s + sc.calibration_s) / wall;

    // Estimators: the sensor data of Fig. 7's flight (9 filters × 4500 samples).
    let fig7 = hoverlab_sim::experiments::fig7();
    let run = hoverlab_sim::run(&fig7, &vehicle, &designed, 0, RunOptions { record: true })?;
    let col = |f: fn(&hoverlab_sim::series::Row) -> f64| run.series.map(f);
    let (gx, gy, gz, ax, ay, az, mx, my) = (
        col(|r| r.gyr_body[0]),
        col(|r| r.gyr_body[1]),
        col(|r| r.gyr_body[2]),
        col(|r| r.acc_body[0]),
        col(|r| r.acc_body[1]),
        col(|r| r.acc_body[2]),
        col(|r| r.mag[0]),
        col(|r| r.mag[1]),
    );
    let pwm: Vec<Vec<f64>> = (0..4).map(|i| run.series.map(|r| r.pwm_us[i])).collect();
    let samples: Vec<ImuSample<f64>> = (0..gx.len())
        .map(|i| {
            ImuSample::new(
                0.01,
                Vector3::new(gx[i], gy[i], gz[i]),
                Vector3::new(ax[i], ay[i], az[i]),
            )
            .with_mag(MagReading::Compass2 { x: mx[i], y: my[i] })
            .with_pwm_us([pwm[0][i], pwm[1][i], pwm[2][i], pwm[3][i]])
        })
        .collect();
    let mut ns = BTreeMap::new();
    for k in FilterKind::ALL {
        let params = FilterParams::default();
        let t = median_s(7, || {
            let mut f = build_filter(k, &params);
            for s in &samples {
                black_box(f.update(black_box(s)));
            }
        });
        ns.insert(k.name().to_string(), t * 1e9 / samples.len() as f64);
    }
    // The Riccati solves of the paper's two designs (eq. 14 and eq. 25, Ts = 0.02 s).
    let model = hoverlab_model::try_linearize(&vehicle)?;
    let (a8, b8) = hoverlab_model::reduce_to_8(&model);
    let cfg = hoverlab_design::paper::ControllerConfig::default();
    let (ad, bd) = hoverlab_design::zoh(&a8, &b8, cfg.dlqr8.ts_s)?;
    let (q12, r12) = (&cfg.lqr12.q, &cfg.lqr12.r);
    let (q8, r8) = (&cfg.dlqr8.weights.q, &cfg.dlqr8.weights.r);
    let opts = hoverlab_design::RiccatiOptions::default();
    let care12_us = median_s(201, || {
        black_box(hoverlab_design::care(&model.a, &model.b, q12, r12, &opts).ok());
    }) * 1e6;
    let dare8_us = median_s(201, || {
        black_box(hoverlab_design::dare(&ad, &bd, q8, r8, &opts).ok());
    }) * 1e6;
    let out = json!({
        "sim_realtime_factor": sim_realtime_factor,
        "estimator_ns_per_sample": ns,
        "care12_us": care12_us,
        "dare8_us": dare8_us,
    });
    if args.json {
        outln!("{}", serde_json::to_string_pretty(&out)?);
    } else {
        outln!(
            "full loop (plant 1 kHz RK4 + motors + sensors + EKF + dlqr8), one thread: {sim_realtime_factor:.0}× real time"
        );
        for (k, v) in &ns {
            outln!("  {k:28} {v:8.1} ns/sample (f64, 2-axis compass)");
        }
        outln!("CARE 12-state: {care12_us:.1} µs, DARE 8-state: {dare8_us:.1} µs");
    }
    Ok(())
}
