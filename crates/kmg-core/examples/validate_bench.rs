//! The check of a large mesh: the disc with h = 1 + r refined five times
//! (1.1 M triangles), timed through [`Mesh::validate`] and [`Mesh::validate_on`].
//! `cargo run --release -p kmg-core --example validate_bench [levels]`
use std::time::Instant;

use kmg_core::{Parallelism, examples, refine};

fn main() {
    let levels: usize = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(5);
    let scene = examples::scene("disc-graded").expect("built-in example");
    let g = scene.geometry.clone();
    let fixed = scene.fixed.clone();
    let mesh = kmg_core::generate(scene).expect("the disc meshes").mesh;
    let mesh = refine(&mesh, &*g, levels, Parallelism::Rayon);
    println!(
        "{} nodes, {} triangles, {} edges",
        mesh.points.len(),
        mesh.triangles.len(),
        mesh.edges.len()
    );
    for _ in 0..3 {
        let t = Instant::now();
        mesh.validate().expect("valid");
        let a = t.elapsed().as_secs_f64() * 1e3;
        let t = Instant::now();
        mesh.validate_on(&*g, &fixed, true).expect("valid");
        let b = t.elapsed().as_secs_f64() * 1e3;
        let t = Instant::now();
        let parts = (mesh.components(), mesh.boundary_loops());
        let c = t.elapsed().as_secs_f64() * 1e3;
        println!(
            "validate {a:.1} ms, validate_on {b:.1} ms (of which components and loops {parts:?}: {c:.1} ms)"
        );
    }
}
