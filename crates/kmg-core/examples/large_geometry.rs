//! Large geometries meshed at h0 = 0.1: a 100 000-vertex polygon and a union of
//! 1 000 circles, with the spatial index (`geometry_index`, the default) and without it (the
//! linear evaluation of the `Shape` tree), timing `Shape::check`, `Mesher::new` and the run.
//!
//! ```sh
//! cargo run --release -p kmg-core --example large_geometry            # indexed and linear
//! cargo run --release -p kmg-core --example large_geometry -- indexed # indexed only
//! ```

use std::time::Instant;

use glam::DVec2;
use kmg_core::{BBox, Distance, Mesher, Scene, Shape};

/// The shape without its index: every query linear in the primitives and sides.
struct Linear(Shape);

impl Distance for Linear {
    fn distance(&self, p: DVec2) -> f64 {
        self.0.distance(p)
    }
    fn distance_many(&self, ps: &[DVec2], out: &mut Vec<f64>) {
        self.0.distance_many(ps, out);
    }
    fn distance_gradient(&self, p: DVec2, h: f64) -> (f64, DVec2) {
        self.0.distance_gradient(p, h)
    }
    fn boundary_tag(&self, p: DVec2) -> u32 {
        self.0.boundary_tag(p)
    }
    fn tag_names(&self) -> Vec<String> {
        self.0.tag_names()
    }
}

fn wavy(n: usize) -> Shape {
    let v: Vec<[f64; 2]> = (0..n)
        .map(|i| {
            let t = i as f64 / n as f64 * std::f64::consts::TAU;
            let r = 1.0 + 0.2 * (7.0 * t).sin();
            [r * t.cos(), r * t.sin()]
        })
        .collect();
    Shape::polygon(&v)
}

fn circles(n: usize) -> Shape {
    Shape::Union(
        (0..n)
            .map(|k| {
                // A ring of discs: an annulus with a scalloped rim.
                let t = k as f64 / n as f64 * std::f64::consts::TAU;
                Shape::circle(
                    [3.0 * t.cos(), 3.0 * t.sin()],
                    0.5 + 0.02 * ((k % 3) as f64),
                )
            })
            .collect(),
    )
}

fn run(name: &str, shape: Shape, bbox: BBox, linear: bool) {
    let t0 = Instant::now();
    shape.check().expect("valid shape");
    let check = t0.elapsed().as_secs_f64();
    let t1 = Instant::now();
    let scene = if linear {
        Scene::new(Linear(shape), 0.1, bbox)
    } else {
        Scene::new(shape, 0.1, bbox)
    };
    let mut m = Mesher::new(scene).expect("start");
    let start = t1.elapsed().as_secs_f64();
    let r = m.run().expect("mesh");
    let total = t1.elapsed().as_secs_f64();
    r.mesh.validate().expect("valid mesh");
    let q = r.mesh.quality_stats();
    println!(
        "{name:<22} {:<8} check {check:7.3} s  start {start:7.3} s  mesh {total:8.3} s  \
         nodes {:6}  triangles {:6}  iterations {:5}  converged {}  q_min {:.3}",
        if linear { "linear" } else { "indexed" },
        r.mesh.points.len(),
        r.mesh.triangles.len(),
        r.stats.iterations,
        r.converged,
        q.q_min,
    );
}

fn main() {
    let indexed_only = std::env::args().any(|a| a == "indexed");
    // The polygon self-crossing check on 30 000 vertices: the BVH against the pairwise one.
    let Shape::Polygon { vertices } = wavy(30_000) else {
        unreachable!()
    };
    let pts: Vec<DVec2> = vertices.iter().map(|a| DVec2::new(a[0], a[1])).collect();
    let t = Instant::now();
    assert!(kmg_core::geometry::polygon_self_intersection(&pts).is_none());
    let fast = t.elapsed().as_secs_f64();
    if !indexed_only {
        let t = Instant::now();
        assert!(kmg_core::geometry::polygon_self_intersection_pairwise(&pts).is_none());
        let slow = t.elapsed().as_secs_f64();
        println!("self-crossing check, 30 000 vertices: indexed {fast:.4} s, pairwise {slow:.3} s");
    } else {
        println!("self-crossing check, 30 000 vertices: indexed {fast:.4} s");
    }
    if std::env::args().any(|a| a == "circles-linear") {
        run(
            "union of 1 000 circles",
            circles(1000),
            BBox::new([-3.6, -3.6], [3.6, 3.6]),
            true,
        );
        return;
    }
    let gon = BBox::new([-1.3, -1.3], [1.3, 1.3]);
    let disks = BBox::new([-3.6, -3.6], [3.6, 3.6]);
    for linear in [false, true] {
        if linear && indexed_only {
            break;
        }
        run("polygon 100 000 sides", wavy(100_000), gon, linear);
        run("union of 1 000 circles", circles(1000), disks, linear);
    }
}
