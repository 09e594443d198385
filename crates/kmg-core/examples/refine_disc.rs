//! Table 9: the unit disc with h = 1 + r, h0 = 0.025, refined five times; prints each level's
//! node count, q_min and time. `cargo run --release -p kmg-core --example refine_disc [seq]`.
use std::time::Instant;

use kmg_core::{Parallelism, examples, refine};

fn main() {
    let par = if std::env::args().any(|a| a == "seq") {
        Parallelism::Sequential
    } else {
        Parallelism::Rayon
    };
    let scene = examples::scene("disc-graded")
        .expect("built-in example")
        .with_h0(0.025);
    let g = scene.geometry.clone();
    let t0 = Instant::now();
    let result = kmg_core::generate(scene).expect("the disc meshes");
    let mut mesh = result.mesh;
    println!(
        "level 0: N = {:8}  T = {:8}  q_min = {:.4}  meshing {:.3} s  ({par:?})",
        mesh.points.len(),
        mesh.triangles.len(),
        mesh.quality_stats().q_min,
        t0.elapsed().as_secs_f64()
    );
    let mut total = 0.0;
    for level in 1..=5 {
        let t = Instant::now();
        mesh = refine(&mesh, &*g, 1, par);
        let s = t.elapsed().as_secs_f64();
        total += s;
        println!(
            "level {level}: N = {:8}  T = {:8}  q_min = {:.4}  refine {:.4} s",
            mesh.points.len(),
            mesh.triangles.len(),
            mesh.quality_stats().q_min,
            s
        );
    }
    println!("five levels: {total:.4} s");
}
