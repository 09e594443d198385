//! The 3 × 3 fibre cell (issue 21's benchmark): nine fibres of radius 0.12 in a unit cell,
//! meshed with its interfaces, and the same unit cell without them at the same h0 (the cost
//! of the regions); prints nodes, triangles, seconds, q_min and q_mean of each, and writes
//! `target/fibre_cell.json` (the node count Gmsh is matched to by
//! `crates/kmg-core/benches/fibre_cell_gmsh.py`).
//!
//! ```sh
//! cargo run --release -p kmg-core --example fibre_cell -- 0.01
//! /work/main/.venv/bin/python crates/kmg-core/benches/fibre_cell_gmsh.py target/fibre_cell.json
//! ```

use std::time::Instant;

use kmg_core::scene_file;
use kmg_core::{Mesher, QualityStats};

fn scene(h0: f64, regions: bool) -> kmg_core::Scene {
    let mut circles = Vec::new();
    for j in 0..3 {
        for i in 0..3 {
            circles.push(format!(
                "Circle(center: ({}, {}), radius: 0.12)",
                (i as f64 + 0.5) / 3.0,
                (j as f64 + 0.5) / 3.0
            ));
        }
    }
    let extra = if regions {
        format!(
            "regions: [(name: \"fibre\", shape: Union([{}]))], background: \"matrix\",",
            circles.join(", ")
        )
    } else {
        String::new()
    };
    scene_file::parse(&format!(
        "(geometry: Rectangle(min: (0, 0), max: (1, 1)), h0: {h0}, bbox: (min: (0, 0), max: (1, 1)), {extra})"
    ))
    .and_then(|f| f.to_scene())
    .unwrap_or_else(|e| panic!("{e}"))
}

fn main() {
    let h0: f64 = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(0.01);
    let mut json = Vec::new();
    for regions in [true, false] {
        let s = scene(h0, regions);
        let t = Instant::now();
        let r = Mesher::new(s.clone())
            .and_then(|mut m| m.run())
            .unwrap_or_else(|e| panic!("{e}"));
        let secs = t.elapsed().as_secs_f64();
        if let Some(reg) = s.regions.as_deref() {
            r.mesh
                .validate_regions_on(reg)
                .unwrap_or_else(|e| panic!("{e}"));
        } else {
            r.mesh.validate().unwrap_or_else(|e| panic!("{e}"));
        }
        let q = QualityStats::of(&r.mesh.qualities());
        let what = if regions { "with regions" } else { "without" };
        println!(
            "kmg {what:13} h0 {h0}: {} nodes, {} triangles, {secs:.3} s, q_min {:.4}, q_mean {:.4}, converged {}, {} iterations",
            r.mesh.points.len(),
            r.mesh.triangles.len(),
            q.q_min,
            q.q_mean,
            r.converged,
            r.stats.iterations
        );
        for line in kmg_core::regions::region_lines(&r.mesh) {
            println!("    {line}");
        }
        json.push(format!(
            "{{\"regions\": {regions}, \"h0\": {h0}, \"nodes\": {}, \"triangles\": {}, \"seconds\": {secs}, \"q_min\": {}, \"q_mean\": {}}}",
            r.mesh.points.len(),
            r.mesh.triangles.len(),
            q.q_min,
            q.q_mean
        ));
    }
    let out = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../target/fibre_cell.json");
    if let Err(e) = std::fs::write(&out, format!("[{}]\n", json.join(",\n"))) {
        eprintln!("cannot write {}: {e}", out.display());
    }
}
