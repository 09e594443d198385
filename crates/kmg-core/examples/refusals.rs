//! Refusals in constant time, checks before meshing in O(n log n), and touching domains: the
//! figures of the benchmark, each timed once.
//!
//! - the refinement memory estimate for 4 294 967 295 levels (closed form), beside the
//!   level-by-level loop it replaced (run for 10⁸ levels and scaled: the whole loop takes
//!   half a minute);
//! - a scene file holding a polygon of 100 000 vertices: parsing and checking it, building
//!   the scene (its corners found and fixed), then meshing it;
//! - the touching domains (two squares sharing a corner, a triangle's vertex on a square's
//!   side, a polygon whose vertex touches its own side) meshed at h0 = 0.05.
//!
//! Each figure is the process's CPU time (`/proc/self/stat`, 10 ms ticks; user + system, all
//! threads) and its wall time: on a shared machine the CPU time is the one to compare.
//!
//! ```sh
//! cargo run --release -p kmg-core --example refusals
//! ```

use std::time::Instant;

/// A stopwatch of CPU and wall time.
struct Watch {
    cpu: f64,
    wall: Instant,
}

/// The process's CPU time in seconds (user + system, from `/proc/self/stat`; 0 elsewhere).
fn cpu_seconds() -> f64 {
    let Ok(stat) = std::fs::read_to_string("/proc/self/stat") else {
        return 0.0;
    };
    // Fields after the command name (which may hold spaces) end with ')'.
    let rest = stat.rsplit_once(')').map_or("", |r| r.1);
    let f: Vec<f64> = rest
        .split_whitespace()
        .filter_map(|x| x.parse().ok())
        .collect();
    // utime and stime are fields 14 and 15 of the line, 12 and 13 after the name and state.
    (f.get(10).copied().unwrap_or(0.0) + f.get(11).copied().unwrap_or(0.0)) / 100.0
}

impl Watch {
    fn start() -> Self {
        Watch {
            cpu: cpu_seconds(),
            wall: Instant::now(),
        }
    }
    /// "CPU s (wall s)".
    fn show(&self) -> String {
        format!(
            "{:.2} s CPU ({:.2} s wall)",
            cpu_seconds() - self.cpu,
            self.wall.elapsed().as_secs_f64()
        )
    }
}

use kmg_core::refine::refine_memory_of_counts;
use kmg_core::scene_file::{self, SceneFile};
use kmg_core::{BBox, Mesher, Shape};

/// The estimate as it was: one step a level, saturating `u64`.
fn stepped(mut n: u64, mut e: u64, mut t: u64, mut b: u64, levels: u64) -> u64 {
    let bytes = |n: u64, e: u64, t: u64, b: u64| {
        20u64
            .saturating_mul(n)
            .saturating_add(36u64.saturating_mul(t))
            .saturating_add(8u64.saturating_mul(e))
            .saturating_add(16u64.saturating_mul(b))
    };
    let mut peak = 0u64;
    for _ in 0..levels {
        let (cn, ce, ct, cb) = (
            n.saturating_add(e),
            e.saturating_mul(2).saturating_add(t.saturating_mul(3)),
            t.saturating_mul(4),
            b.saturating_mul(2),
        );
        let work = 12u64
            .saturating_mul(e)
            .saturating_add(4u64.saturating_mul(n));
        peak = peak.max(
            bytes(n, e, t, b)
                .saturating_add(bytes(cn, ce, ct, cb))
                .saturating_add(work),
        );
        (n, e, t, b) = (cn, ce, ct, cb);
    }
    peak
}

fn polygon_file(n: usize) -> String {
    let mut s = String::from("(\n    geometry: Polygon(vertices: [");
    for i in 0..n {
        let a = std::f64::consts::TAU * i as f64 / n as f64;
        let r = 1.0 + 0.05 * (7.0 * a).sin();
        s.push_str(&format!("({:.12}, {:.12}), ", r * a.cos(), r * a.sin()));
    }
    s.push_str("]),\n    h0: 0.02,\n    bbox: (min: (-1.2, -1.2), max: (1.2, 1.2)),\n)\n");
    s
}

fn main() {
    // The disc example's mesh counts at h0 = 0.2 (about what `kmg mesh --example disc` has).
    let (n, e, t, b) = (102u64, 271u64, 170u64, 32u64);
    let levels = 4_294_967_295usize;
    let t0 = Instant::now();
    let closed = refine_memory_of_counts(n, e, t, b, levels);
    let closed_s = t0.elapsed().as_secs_f64();
    let sample = 100_000_000u64;
    let c0 = cpu_seconds();
    let looped = stepped(n, e, t, b, sample);
    let loop_s = (cpu_seconds() - c0) * levels as f64 / sample as f64;
    assert_eq!(closed, looped);
    println!(
        "refine estimate, {levels} levels: closed form {:.3} µs wall; the loop ~{loop_s:.1} s \
         CPU (10^8 levels timed, scaled); both {closed} bytes",
        closed_s * 1e6
    );

    let text = polygon_file(100_000);
    let w = Watch::start();
    let file = scene_file::parse(&text).expect("the 100 000-gon parses");
    let parse_s = w.show();
    let w = Watch::start();
    let scene = file.to_scene().expect("the scene builds");
    let scene_s = w.show();
    let w = Watch::start();
    let r = Mesher::new(scene.clone())
        .and_then(|mut m| m.run())
        .expect("the 100 000-gon meshes");
    let mesh_s = w.show();
    r.mesh
        .validate_on(&*scene.geometry, &scene.fixed, false)
        .expect("valid");
    println!(
        "100 000-gon: parse + check {parse_s}, to_scene (check again, corners: {} found) \
         {scene_s}, mesh {mesh_s} ({} nodes)",
        scene.fixed.len(),
        r.mesh.points.len()
    );

    let rect = |min, max| Shape::Rectangle { min, max };
    let poly = |v: &[[f64; 2]]| Shape::Polygon {
        vertices: v.to_vec(),
    };
    let cases = [
        (
            "two squares sharing a corner",
            Shape::Union(vec![
                rect([0.0, 0.0], [1.0, 1.0]),
                rect([1.0, 1.0], [2.0, 2.0]),
            ]),
        ),
        (
            "a triangle's vertex on a square's side",
            Shape::Union(vec![
                rect([0.0, 0.0], [1.0, 1.0]),
                poly(&[[1.0, 0.5], [2.0, 0.0], [2.0, 1.0]]),
            ]),
        ),
        (
            "a polygon's vertex on its own side",
            poly(&[
                [0.0, 0.0],
                [2.0, 0.0],
                [2.0, 1.0],
                [1.2, 1.0],
                [1.0, 0.0],
                [0.8, 1.0],
                [0.0, 1.0],
            ]),
        ),
    ];
    let bbox = BBox {
        min: [-0.1, -0.1],
        max: [2.1, 2.1],
    };
    for (name, shape) in cases {
        let w = Watch::start();
        let scene = SceneFile::new(shape, 0.05, bbox).to_scene().expect("scene");
        let r = Mesher::new(scene.clone())
            .and_then(|mut m| m.run())
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        let s = w.show();
        r.mesh
            .validate_on(&*scene.geometry, &scene.fixed, false)
            .expect("valid");
        println!(
            "{name}: {s}, {} nodes, q_min {:.3}, converged {}",
            r.mesh.points.len(),
            r.mesh.quality_stats().q_min,
            r.converged
        );
    }
}
