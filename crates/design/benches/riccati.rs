//! The paper's two Riccati problems: the 12-state CARE (eq. 13, 14) and the
//! 8-state DARE (eq. 24, 25, Ts = 0.02 s), solver alone and full design
//! (checks, solve, gain, closed-loop eigenvalues).
//! Reference on this machine: python-control + slycot ≈ 140 µs, scipy ≈ 1 ms.

use criterion::{Criterion, criterion_group, criterion_main};
use hoverlab_design::paper::{self, ControllerConfig};
use hoverlab_design::riccati::{RiccatiOptions, care, dare};
use hoverlab_design::zoh;
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let cfg = ControllerConfig::default();
    let (a12, b12) = (paper::a12(paper::G0), paper::b12());
    let opts = RiccatiOptions::default();
    c.bench_function("care_12_state (checks + SDA + refinement)", |bch| {
        bch.iter(|| care(black_box(&a12), black_box(&b12), &cfg.lqr12.q, &cfg.lqr12.r, &opts).unwrap())
    });
    let (ad, bd) = zoh(&paper::a8(), &paper::b8(), cfg.dlqr8.ts_s).unwrap();
    c.bench_function("dare_8_state (checks + SDA + refinement)", |bch| {
        bch.iter(|| {
            dare(
                black_box(&ad),
                black_box(&bd),
                &cfg.dlqr8.weights.q,
                &cfg.dlqr8.weights.r,
                &opts,
            )
            .unwrap()
        })
    });
    c.bench_function("lqr12_default (full design)", |bch| {
        bch.iter(|| paper::lqr12_default().unwrap())
    });
    c.bench_function("dlqr8_default (ZOH + full design)", |bch| {
        bch.iter(|| paper::dlqr8_default().unwrap())
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
