//! Criterion benchmarks over the paper's cases (its Figures 3–11 and Tables 5–9).
//!
//! `cargo bench -p kmg-core --bench paper` (add `-- lshape` etc. to filter). The speed
//! targets, single-threaded, release: L-shape h0 = 0.05/8 under 0.5 s, h0 = 0.05/16 under
//! 3 s, hook with the geometry-based size function under 50 ms.
#![allow(missing_docs)]

use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use kmg_core::{QualityFix, SizeEval, examples, generate};

fn paper_cases(c: &mut Criterion) {
    let mut g = c.benchmark_group("paper");
    g.sample_size(10)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(5));
    for name in ["disc", "disc-graded", "hook", "holes", "cavity"] {
        let scene = examples::scene(name).unwrap();
        g.bench_function(name, |b| b.iter(|| generate(scene.clone()).unwrap()));
    }
    for k in [1u32, 2, 4, 8, 16] {
        let scene = examples::scene("lshape")
            .unwrap()
            .with_h0(0.05 / f64::from(k));
        g.bench_function(format!("lshape h0=0.05/{k}"), |b| {
            b.iter(|| generate(scene.clone()).unwrap())
        });
        if k >= 8 {
            let mut par = scene.clone();
            par.params.parallelism = kmg_core::Parallelism::Rayon;
            g.bench_function(format!("lshape h0=0.05/{k} parallel"), |b| {
                b.iter(|| generate(par.clone()).unwrap())
            });
        }
    }
    g.finish();
}

/// The variants worth comparing: size-function evaluation by grid sampling
/// or k-d tree, the repair of all bad triangles at once or the original's worst-only collapse,
/// and edge flips between rebuilds or a rebuild every time.
fn variants(c: &mut Criterion) {
    let mut g = c.benchmark_group("variants");
    g.sample_size(10)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(5));
    let hook = examples::scene("hook").unwrap();
    let mut kd = hook.clone();
    kd.params.size_eval = SizeEval::KdTree;
    g.bench_function("hook size=grid", |b| {
        b.iter(|| generate(hook.clone()).unwrap())
    });
    g.bench_function("hook size=kdtree", |b| {
        b.iter(|| generate(kd.clone()).unwrap())
    });
    let mut orig = hook.clone();
    orig.params.quality_fix = QualityFix::Original;
    g.bench_function("hook fix=original", |b| {
        b.iter(|| generate(orig.clone()).unwrap())
    });
    let l8 = examples::scene("lshape").unwrap().with_h0(0.05 / 8.0);
    let mut rebuild = l8.clone();
    rebuild.params.rebuild_every = 1;
    g.bench_function("lshape/8 rebuild every time", |b| {
        b.iter(|| generate(rebuild.clone()).unwrap())
    });
    g.finish();
}

criterion_group!(benches, paper_cases, variants);
criterion_main!(benches);
