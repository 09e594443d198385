//! A typed expression of the hook against the native hook (`examples::shape("hook")`), per
//! point: batches of 10 000 points through `distance_many`, and single points through
//! `distance`.
#![allow(missing_docs)]
use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use kmg_core::{DVec2, Distance, Expression, examples};

const HOOK: &str = "max(max(sqrt(x^2+y^2)-1, -(sqrt((x+.4)^2+y^2)-.55)), -y)";

fn points(n: usize) -> Vec<DVec2> {
    (0..n)
        .map(|i| {
            let t = i as f64;
            DVec2::new((t * 0.618_034).fract() * 2.0 - 1.0, (t * 0.414_214).fract())
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let native = examples::shape("hook").expect("the hook exists");
    let typed = Expression::distance(HOOK).expect("a valid expression");
    let ps = points(10_000);
    let mut g = c.benchmark_group("hook distance");
    g.throughput(Throughput::Elements(ps.len() as u64));
    let mut out = Vec::with_capacity(ps.len());
    g.bench_function("native batch", |b| {
        b.iter(|| {
            native.distance_many(black_box(&ps), &mut out);
            black_box(&out);
        })
    });
    g.bench_function("typed batch", |b| {
        b.iter(|| {
            typed.distance_many(black_box(&ps), &mut out);
            black_box(&out);
        })
    });
    g.bench_function("native point", |b| {
        b.iter(|| {
            let mut s = 0.0;
            for &p in black_box(&ps) {
                s += native.distance(p);
            }
            black_box(s)
        })
    });
    g.bench_function("typed point", |b| {
        b.iter(|| {
            let mut s = 0.0;
            for &p in black_box(&ps) {
                s += typed.distance(p);
            }
            black_box(s)
        })
    });
    g.finish();
    c.bench_function("compile hook expression", |b| {
        b.iter(|| Expression::distance(black_box(HOOK)))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
