//! Table 9: the unit disc with h = 1 + r, h0 = 0.025, refined five times; prints each level's
//! node count, q_min and time.
//! `cargo run --release -p kmg-core --example refine_disc [seq] [compare]`: `seq` refines on one
//! thread, `compare` also times the sort-based topology (`Mesh::from_triangles`) of level 5.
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
    let mut total_cpu = 0.0;
    for level in 1..=5 {
        let t = Instant::now();
        let c = cpu_seconds();
        mesh = refine(&mesh, &*g, 1, par);
        let s = t.elapsed().as_secs_f64();
        let cpu = cpu_seconds() - c;
        total += s;
        total_cpu += cpu;
        println!(
            "level {level}: N = {:8}  T = {:8}  q_min = {:.4}  cpu {cpu:.2} s  refine {:.4} s",
            mesh.points.len(),
            mesh.triangles.len(),
            mesh.quality_stats().q_min,
            s
        );
    }
    println!("five levels: cpu {total_cpu:.2} s  wall {total:.4} s");
    if !std::env::args().any(|a| a == "compare") {
        return;
    }
    // For comparison: the level-5 topology by sorting half-edges (Mesh::from_triangles).
    let t = Instant::now();
    let rebuilt = kmg_core::Mesh::from_triangles(mesh.points.clone(), mesh.triangles.clone(), 5);
    println!(
        "sort-based topology of the same level-5 triangles: {:.4} s (same edges: {})",
        t.elapsed().as_secs_f64(),
        rebuilt.edges == mesh.edges && rebuilt.neighbours == mesh.neighbours
    );
}

/// User + system CPU seconds of this process so far (Linux `/proc/self/stat`, 100 ticks a
/// second; 0 elsewhere).
fn cpu_seconds() -> f64 {
    let Ok(stat) = std::fs::read_to_string("/proc/self/stat") else {
        return 0.0;
    };
    let Some(rest) = stat.rsplit(')').next() else {
        return 0.0;
    };
    let fields: Vec<&str> = rest.split_whitespace().collect();
    let tick = |i: usize| {
        fields
            .get(i)
            .and_then(|f| f.parse::<f64>().ok())
            .unwrap_or(0.0)
    };
    (tick(11) + tick(12)) / 100.0
}
