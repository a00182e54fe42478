//! Nanoseconds per sample of every estimator on the noisy synthetic fixture
//! (6000 samples at 100 Hz, 3-axis magnetometer unless the name says otherwise).
//!
//! `cargo bench -p hoverlab-flight --bench estimators`. Each iteration runs a fresh
//! clone of the filter over the whole file; "thrpt" is reported directly in ns per
//! sample (the `update` call, including the Euler angles and the output struct every
//! call returns).
//!
//! The clock is the **thread's CPU time** (`clock_gettime(CLOCK_THREAD_CPUTIME_ID)`),
//! not wall time: on a shared machine the wall clock also counts the time other
//! processes hold the core, which made wall-time numbers several times too large.

#[path = "../tests/common/mod.rs"]
mod common;

use common::{MagMode, noisy, sample};
use criterion::measurement::{Measurement, ValueFormatter};
use criterion::{BatchSize, Criterion, Throughput, criterion_group, criterion_main};
use hoverlab_flight::estimators::FilterKind;
use hoverlab_flight::estimators::any::{AnyEstimator, FilterParams};
use hoverlab_flight::estimators::{madgwick, mahony, mekf};
use hoverlab_flight::types::Float;
use hoverlab_flight::{AttitudeEstimator, ImuSample};
use std::hint::black_box;

/// The prototype's operating point PWM_0 (µs), for the filters that need PWM (docs/vehicle.md, Table II).
const PWM0_US: [f64; 4] = [1254.2, 1250.0, 1265.9, 1322.9];

/// `struct timespec` of Linux on 64-bit targets.
#[repr(C)]
struct Timespec {
    tv_sec: i64,
    tv_nsec: i64,
}

unsafe extern "C" {
    fn clock_gettime(clock: i32, tp: *mut Timespec) -> i32;
}

/// `CLOCK_THREAD_CPUTIME_ID` of Linux.
const CLOCK_THREAD_CPUTIME_ID: i32 = 3;

/// CPU time of the calling thread (ns).
fn thread_cpu_ns() -> u64 {
    let mut t = Timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: `t` is a valid, writable `struct timespec`; the clock id is a Linux constant.
    let rc = unsafe { clock_gettime(CLOCK_THREAD_CPUTIME_ID, &mut t) };
    assert_eq!(rc, 0, "clock_gettime(CLOCK_THREAD_CPUTIME_ID) failed");
    t.tv_sec as u64 * 1_000_000_000 + t.tv_nsec as u64
}

/// A criterion measurement: the thread's CPU time in ns.
struct ThreadCpuTime;

impl Measurement for ThreadCpuTime {
    type Intermediate = u64;
    type Value = u64;
    fn start(&self) -> u64 {
        thread_cpu_ns()
    }
    fn end(&self, start: u64) -> u64 {
        thread_cpu_ns() - start
    }
    fn add(&self, a: &u64, b: &u64) -> u64 {
        a + b
    }
    fn zero(&self) -> u64 {
        0
    }
    fn to_f64(&self, v: &u64) -> f64 {
        *v as f64
    }
    fn formatter(&self) -> &dyn ValueFormatter {
        &CpuFormatter
    }
}

/// Times in ns/µs/ms of CPU; throughput as ns of CPU per element (sample).
struct CpuFormatter;

impl ValueFormatter for CpuFormatter {
    fn scale_values(&self, typical: f64, values: &mut [f64]) -> &'static str {
        let (div, unit) = if typical < 1e3 {
            (1.0, "ns cpu")
        } else if typical < 1e6 {
            (1e3, "µs cpu")
        } else {
            (1e6, "ms cpu")
        };
        values.iter_mut().for_each(|v| *v /= div);
        unit
    }
    fn scale_throughputs(&self, _typical: f64, throughput: &Throughput, values: &mut [f64]) -> &'static str {
        let n = match *throughput {
            Throughput::Elements(n) | Throughput::Bytes(n) | Throughput::BytesDecimal(n) | Throughput::Bits(n) => {
                n as f64
            }
            _ => 1.0,
        };
        values.iter_mut().for_each(|v| *v /= n);
        "ns cpu/sample"
    }
    fn scale_for_machines(&self, _values: &mut [f64]) -> &'static str {
        "ns"
    }
}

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
    c: &mut Criterion<ThreadCpuTime>,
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

fn estimators(c: &mut Criterion<ThreadCpuTime>) {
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

criterion_group! {
    name = benches;
    config = Criterion::default().with_measurement(ThreadCpuTime);
    targets = estimators
}
criterion_main!(benches);
