//! Nanoseconds per sample of every estimator on the noisy synthetic fixture
//! (6000 samples at 100 Hz, 3-axis magnetometer unless the name says otherwise).
//!
//! `cargo bench -p hoverlab-flight --bench estimators`. Each iteration runs a fresh
//! clone of the filter over the whole file; the reported throughput is samples per
//! second, and `time / 6000` is the time per sample (the `update` call, including the
//! Euler angles and the output struct every call returns).

#[path = "../tests/common/mod.rs"]
mod common;

use common::{MagMode, noisy, sample};
use criterion::{BatchSize, Criterion, Throughput, criterion_group, criterion_main};
use hoverlab_flight::estimators::FilterKind;
use hoverlab_flight::estimators::any::{AnyEstimator, FilterParams};
use hoverlab_flight::estimators::{madgwick, mahony, mekf};
use hoverlab_flight::types::Float;
use hoverlab_flight::{AttitudeEstimator, ImuSample};
use std::hint::black_box;

/// The prototype's operating point PWM_0 (µs), for the filters that need PWM (DESIGN.md, Table II).
const PWM0_US: [f64; 4] = [1254.2, 1250.0, 1265.9, 1322.9];

fn samples<T: Float>(mag: MagMode, pwm: bool) -> Vec<ImuSample<T>> {
    noisy()
        .iter()
        .map(|r| {
            let s = sample::<T>(r, mag);
            if pwm {
                s.with_pwm_us(PWM0_US.map(hoverlab_flight::types::c::<T>))
            } else {
                s
            }
        })
        .collect()
}

fn bench_one<T: Float, E: AttitudeEstimator<T> + Clone>(
    c: &mut Criterion,
    name: &str,
    proto: E,
    data: &[ImuSample<T>],
) {
    let mut g = c.benchmark_group("estimators");
    g.throughput(Throughput::Elements(data.len() as u64));
    g.bench_function(name, |b| {
        b.iter_batched(
            || proto.clone(),
            |mut f| {
                for s in data {
                    black_box(f.update(black_box(s)));
                }
                f
            },
            BatchSize::SmallInput,
        )
    });
    g.finish();
}

fn estimators(c: &mut Criterion) {
    let mag3 = samples::<f64>(MagMode::Mag3, false);
    let none = samples::<f64>(MagMode::None, false);
    let compass = samples::<f64>(MagMode::Compass2, false);
    let mag3_f32 = samples::<f32>(MagMode::Mag3, false);

    bench_one(
        c,
        "mekf/f64/mag3",
        mekf::Mekf::new(mekf::Params::<f64>::default()),
        &mag3,
    );
    bench_one(
        c,
        "mekf/f64/compass2",
        mekf::Mekf::new(mekf::Params::<f64>::default()),
        &compass,
    );
    bench_one(
        c,
        "mekf/f64/no-mag",
        mekf::Mekf::new(mekf::Params::<f64>::default()),
        &none,
    );
    bench_one(
        c,
        "mekf/f32/mag3",
        mekf::Mekf::new(mekf::Params::<f32>::default()),
        &mag3_f32,
    );
    bench_one(
        c,
        "madgwick/f64/mag3",
        madgwick::Madgwick::new(madgwick::Params::<f64>::default()),
        &mag3,
    );
    bench_one(
        c,
        "madgwick/f64/no-mag",
        madgwick::Madgwick::new(madgwick::Params::<f64>::default()),
        &none,
    );
    bench_one(
        c,
        "mahony/f64/mag3",
        mahony::Mahony::new(mahony::Params::<f64>::default()),
        &mag3,
    );
    bench_one(
        c,
        "mahony/f64/no-mag",
        mahony::Mahony::new(mahony::Params::<f64>::default()),
        &none,
    );

    // the paper's filters, through the runtime selector (whatever this build has)
    let params = FilterParams::<f64>::default();
    for kind in FilterKind::ALL {
        if matches!(kind, FilterKind::Mekf | FilterKind::Madgwick | FilterKind::Mahony) {
            continue;
        }
        let Some(f) = AnyEstimator::new(kind, &params) else {
            eprintln!("{}: not in this build, not benchmarked", kind.name());
            continue;
        };
        let data = if kind.needs_pwm() {
            samples::<f64>(MagMode::Mag3, true)
        } else {
            mag3.clone()
        };
        bench_one(c, &format!("{}/f64/mag3", kind.name()), f, &data);
    }
}

criterion_group!(benches, estimators);
criterion_main!(benches);
