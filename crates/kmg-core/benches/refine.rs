//! Regular refinement and 6-node conversion of the unit disc, h = 1 + r, h0 = 0.025 (Table 9):
//! each level from 2 262 to 2.26 million nodes, sequential and with rayon.
//! `cargo bench -p kmg-core --bench refine`
#![allow(missing_docs)]

use std::time::Duration;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use kmg_core::{Parallelism, examples, generate, refine, to_quadratic};

fn bench(c: &mut Criterion) {
    let scene = examples::scene("disc-graded")
        .expect("built-in example")
        .with_h0(0.025);
    let g = scene.geometry.clone();
    let mut meshes = vec![generate(scene).expect("the disc meshes").mesh];
    for _ in 0..4 {
        let next = refine(meshes.last().expect("one mesh"), &*g, 1, Parallelism::Rayon);
        meshes.push(next);
    }
    let mut group = c.benchmark_group("refine-disc");
    group
        .sample_size(10)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(3));
    for (level, mesh) in meshes.iter().enumerate() {
        group.throughput(Throughput::Elements(mesh.triangles.len() as u64 * 4));
        for par in [Parallelism::Sequential, Parallelism::Rayon] {
            let id = BenchmarkId::new(format!("{par:?}"), format!("level{}", level + 1));
            group.bench_with_input(id, mesh, |b, m| b.iter(|| refine(m, &*g, 1, par)));
        }
    }
    group.finish();
    let mut group = c.benchmark_group("to-quadratic");
    group.sample_size(10);
    let mesh = &meshes[3];
    group.throughput(Throughput::Elements(mesh.edges.len() as u64));
    group.bench_function("disc-level4", |b| b.iter(|| to_quadratic(mesh, &*g, false)));
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
