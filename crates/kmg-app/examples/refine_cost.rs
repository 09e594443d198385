//! Where the studio's refinement time goes: the disc refined 5× (to about 1.1 M triangles),
//! phase by phase as the worker's refinement helper does it.
//! `cargo run --release -p kmg-app --example refine_cost [-- EXAMPLE LEVELS]`

use std::time::Instant;

use kmg_app::HISTOGRAM_BINS;
use kmg_app::gpu_mesh::{MeshLayer, next_version};
use kmg_app::session::Shown;
use kmg_core::{Histogram, Parallelism, QualityStats, examples, generate, refine_with};

fn main() {
    let mut args = std::env::args().skip(1);
    let name = args.next().unwrap_or_else(|| "disc".to_owned());
    let levels: usize = args.next().and_then(|s| s.parse().ok()).unwrap_or(5);
    let scene = examples::scene(&name).expect("an example");
    let t = Instant::now();
    let base = generate(scene.clone()).expect("meshes").mesh;
    let mesh_s = t.elapsed().as_secs_f64();
    let mut lap = Instant::now();
    let mut split = |what: &str| {
        println!("{what:>28}: {:7.1} ms", lap.elapsed().as_secs_f64() * 1e3);
        lap = Instant::now();
    };
    println!(
        "{name}: mesh {:.1} ms, {} triangles",
        mesh_s * 1e3,
        base.triangles.len()
    );
    let mesh = refine_with(&base, &*scene.geometry, levels, Parallelism::Rayon, &|_| {
        true
    })
    .expect("not cancelled");
    split(&format!(
        "refine_with {levels} ({} tri)",
        mesh.triangles.len()
    ));
    mesh.validate().expect("valid");
    split("validate");
    let q = mesh.qualities();
    split("qualities");
    let stats = QualityStats::of(&q);
    let _h = Histogram::new(&q, HISTOGRAM_BINS);
    split("stats + histogram");
    let shown = Shown {
        points: &mesh.points,
        triangles: &mesh.triangles,
        edges: &mesh.edges,
        n_fixed: mesh.n_fixed,
        medial_axis: &[],
        bbox: scene.bbox,
        h0: scene.h0,
        qualities: &q,
    };
    let layer = MeshLayer::build_with_boundary(shown, &mesh.boundary_edges, next_version(), 1.0);
    split("MeshLayer::build_with_boundary");
    println!(
        "q_min {:.4}, layer {} triangle vertices",
        stats.q_min,
        layer.triangles.len()
    );
}
