//! The cost of size objects (issue 22): 1, 10 and 100 `Near` points and boxes against the
//! plain (uniform) size, per batch of 10 000 points through the mesher's batched path
//! (`size_many`), and per mesh of the unit square at h0 = 0.02 (the objects ask for 0.019,
//! just under h0, so that the node count stays that of the plain mesh and only the size's
//! cost differs).
#![allow(missing_docs)]
use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use kmg_core::scene_file::SceneFile;
use kmg_core::size::{SizeFunction, SizeObject, Target};
use kmg_core::{BBox, DVec2, Mesher, Shape};

fn points(n: usize) -> Vec<DVec2> {
    (0..n)
        .map(|i| {
            let t = i as f64;
            DVec2::new((t * 0.618_034).fract(), (t * 0.414_214).fract())
        })
        .collect()
}

/// The unit square with `n` size objects (half points, half boxes) of edge `h`.
fn scene(n: usize, h: f64) -> SceneFile {
    let mut f = SceneFile::new(
        Shape::rectangle(0.0, 1.0, 0.0, 1.0),
        0.02,
        BBox::new([0.0, 0.0], [1.0, 1.0]),
    );
    let ps = points(n);
    f.sizes = ps
        .iter()
        .enumerate()
        .map(|(i, p)| {
            if i % 2 == 0 {
                SizeObject::Near {
                    at: Target::Point([p.x, p.y]),
                    h,
                }
            } else {
                SizeObject::Box {
                    min: [p.x * 0.9, p.y * 0.9],
                    max: [p.x * 0.9 + 0.05, p.y * 0.9 + 0.05],
                    h,
                }
            }
        })
        .collect();
    f.grade = Some(0.3);
    f
}

fn bench(c: &mut Criterion) {
    let ps = points(10_000);
    let mut g = c.benchmark_group("size field, 10 000 points");
    g.throughput(Throughput::Elements(ps.len() as u64));
    let mut out = Vec::with_capacity(ps.len());
    for n in [0usize, 1, 10, 100] {
        let s = scene(n, 0.019).to_scene().expect("a valid scene");
        let label = if n == 0 {
            "plain".to_owned()
        } else {
            format!("{n} objects")
        };
        match &s.size {
            SizeFunction::Custom(f) => {
                let f = f.clone();
                g.bench_function(&label, |b| {
                    b.iter(|| {
                        f.size_many(black_box(&ps), &mut out);
                        black_box(&out);
                    })
                });
            }
            _ => {
                // The plain size: what the mesher's uniform size costs (a fill).
                g.bench_function(&label, |b| {
                    b.iter(|| {
                        out.clear();
                        out.resize(black_box(&ps).len(), 1.0);
                        black_box(&out);
                    })
                });
            }
        }
    }
    g.finish();
    let mut g = c.benchmark_group("mesh of the unit square, h0 0.02");
    g.sample_size(10);
    for n in [0usize, 1, 10, 100] {
        let s = scene(n, 0.019).to_scene().expect("a valid scene");
        let label = if n == 0 {
            "plain".to_owned()
        } else {
            format!("{n} objects")
        };
        g.bench_function(&label, |b| {
            b.iter(|| {
                let r = Mesher::new(s.clone())
                    .expect("starts")
                    .run()
                    .expect("meshes");
                black_box(r.mesh.points.len())
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
