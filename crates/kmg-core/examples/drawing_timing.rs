//! Timings of the drawing pieces: corner detection, outline import, and a live domain change
//! (`Mesher::set_geometry`, then stepping to convergence) against a restart on the new domain.
//!
//! `cargo run -p kmg-core --example drawing_timing` (kmg-core is optimised in every profile).

use std::path::Path;
use std::time::Instant;

use kmg_core::drawing::{PrimitiveShape, corners};
use kmg_core::import::{self, ImportOptions, Unit};
use kmg_core::scene_file::{self, SceneFile};
use kmg_core::{Mesher, examples};

/// Median seconds of `reps` runs of `f`.
fn median(reps: usize, mut f: impl FnMut()) -> f64 {
    let mut t: Vec<f64> = (0..reps)
        .map(|_| {
            let s = Instant::now();
            f();
            s.elapsed().as_secs_f64()
        })
        .collect();
    t.sort_by(f64::total_cmp);
    t[reps / 2]
}

fn main() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    println!("corners::find (median of 21)");
    for name in ["lshape", "holes", "cavity", "hook"] {
        let shape = examples::shape(name).unwrap();
        let bbox = examples::scene(name).unwrap().bbox;
        let n = corners::find(&shape, bbox).len();
        let t = median(21, || {
            std::hint::black_box(corners::find(&shape, bbox));
        });
        println!("  {name:<12} {n:>3} corners  {:>9.1} µs", t * 1e6);
    }
    let dxf = import::load(
        root.join("assets/drawings/bracket.dxf"),
        &ImportOptions::default().with_unit(Unit::Millimetre),
    )
    .unwrap();
    let vertices: usize = dxf
        .primitives
        .iter()
        .map(|p| match &p.shape {
            PrimitiveShape::Polygon { vertices } => vertices.len(),
            _ => 1,
        })
        .sum();
    let file = SceneFile::from_drawing(dxf, 2.5).unwrap();
    let n = corners::find(&file.geometry, file.bbox).len();
    let t = median(21, || {
        std::hint::black_box(corners::find(&file.geometry, file.bbox));
    });
    println!(
        "  {:<12} {n:>3} corners  {:>9.1} µs  ({vertices} vertices)",
        "bracket.dxf",
        t * 1e6
    );

    println!("import (median of 21)");
    for name in ["plate.svg", "tab.svg", "bracket.dxf"] {
        let path = root.join("assets/drawings").join(name);
        let t = median(21, || {
            std::hint::black_box(import::load(&path, &ImportOptions::default()).unwrap());
        });
        println!("  {name:<12} {:>9.1} µs", t * 1e6);
    }

    println!("a hole dragged by 0.05 on plate-drawn.ron, after convergence (median of 5)");
    let base = scene_file::load(root.join("assets/scenes/plate-drawn.ron")).unwrap();
    let mut moved = base.drawing.clone().unwrap();
    moved.primitives[2].shape = PrimitiveShape::Circle {
        center: [1.45, 0.5],
        radius: 0.2,
    };
    let mut after = base.clone();
    after.set_drawing(moved).unwrap();
    let new_scene = after.to_scene().unwrap();
    let t_scene = median(5, || {
        std::hint::black_box(after.to_scene().unwrap());
    });
    // Five runs each: a converged mesh, then the swap and the steps to convergence again.
    let (mut swaps, mut lives, mut live_iters) = (Vec::new(), Vec::new(), 0);
    for _ in 0..5 {
        let mut m = Mesher::new(base.to_scene().unwrap()).unwrap();
        m.run().unwrap();
        let start = m.iteration();
        let s = Instant::now();
        m.set_geometry(new_scene.clone()).unwrap();
        swaps.push(s.elapsed().as_secs_f64());
        let r = m.run().unwrap();
        lives.push(s.elapsed().as_secs_f64());
        assert!(r.converged);
        r.mesh
            .validate_on(&*new_scene.geometry, &new_scene.fixed, false)
            .unwrap();
        live_iters = m.iteration() - start;
    }
    swaps.sort_by(f64::total_cmp);
    lives.sort_by(f64::total_cmp);
    let (swap, live) = (swaps[2], lives[2]);
    let mut fresh_iters = 0;
    let t_fresh = median(5, || {
        let mut m = Mesher::new(new_scene.clone()).unwrap();
        let r = m.run().unwrap();
        assert!(r.converged);
        fresh_iters = m.iteration();
    });
    println!(
        "  to_scene (drawing → scene, corners)      {:>8.2} ms",
        t_scene * 1e3
    );
    println!(
        "  set_geometry itself                      {:>8.2} ms",
        swap * 1e3
    );
    println!(
        "  set_geometry + steps to convergence      {:>8.2} ms  {live_iters} iterations",
        live * 1e3
    );
    println!(
        "  restart (Mesher::new + run)              {:>8.2} ms  {fresh_iters} iterations",
        t_fresh * 1e3
    );
}
