//! The quality polish on the `kmg bench --peers` cases (ours only): N, iterations, seconds
//! (best of `KMG_RUNS`, default 3), q_min, q_mean, and where the triangles below 0.8 lie (how
//! many touch the boundary). `KMG_SWEEPS` sets `polish_sweeps`; `KMG_CASES` picks cases by
//! label prefix (comma separated).
//!
//! `cargo run --release -p kmg-core --example polish_probe`

use std::time::Instant;

use kmg_core::{SizeFunction, examples, generate, quality::triangle_quality};

const CASES: [(&str, &str, f64, bool); 9] = [
    ("L-shape 7k", "lshape", 0.05 / 8.0, false),
    ("disc 2k", "disc", 0.0407, true),
    ("disc 35k", "disc", 0.0102, true),
    ("holes 1k", "holes", 0.0556, true),
    ("holes 20k", "holes", 0.01362, true),
    ("L-shape 29k", "lshape", 0.05 / 16.0, false),
    // The geometry-based cases at their own h0 (0: the example's).
    ("hook", "hook", 0.0, false),
    ("geo holes", "holes", 0.0, false),
    ("cavity", "cavity", 0.0, false),
];

fn main() {
    let runs: usize = std::env::var("KMG_RUNS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(3);
    let sweeps: Option<usize> = std::env::var("KMG_SWEEPS")
        .ok()
        .and_then(|s| s.parse().ok());
    let pick = std::env::var("KMG_CASES").unwrap_or_default();
    for (label, name, h0, uniform) in CASES {
        if !pick.is_empty() && !pick.split(',').any(|p| label.starts_with(p)) {
            continue;
        }
        let mut scene = examples::scene(name).unwrap();
        if h0 > 0.0 {
            scene = scene.with_h0(h0);
        }
        let h0 = scene.h0;
        if uniform {
            scene = scene.with_size(SizeFunction::Uniform);
        }
        if let Some(s) = sweeps {
            scene.params.polish_sweeps = s;
        }
        let mut best = f64::INFINITY;
        let mut result = None;
        for _ in 0..runs {
            let t0 = Instant::now();
            let r = generate(scene.clone()).unwrap();
            best = best.min(t0.elapsed().as_secs_f64());
            result = Some(r);
        }
        let r = result.unwrap();
        r.mesh
            .validate_on(&*scene.geometry, &scene.fixed, false)
            .unwrap();
        let q = r.mesh.quality_stats();
        let on_b: std::collections::HashSet<u32> = r.mesh.boundary_nodes.iter().copied().collect();
        let (mut bad, mut bad_b) = (0, 0);
        let mut valence = vec![0usize; r.mesh.points.len()];
        for e in &r.mesh.edges {
            valence[e[0] as usize] += 1;
            valence[e[1] as usize] += 1;
        }
        let defects = (0..valence.len())
            .filter(|&i| !on_b.contains(&(i as u32)) && valence[i] != 6)
            .count();
        // The loss 1 - q summed over triangles at the boundary, at an interior valence
        // defect, and the others.
        let mut loss = [0.0f64; 3];
        for t in &r.mesh.triangles {
            let p = t.map(|v| r.mesh.points[v as usize]);
            let l = 1.0 - triangle_quality(p[0], p[1], p[2]);
            let k = if t.iter().any(|v| on_b.contains(v)) {
                0
            } else if t.iter().any(|&v| valence[v as usize] != 6) {
                1
            } else {
                2
            };
            loss[k] += l;
        }
        let nt = r.mesh.triangles.len() as f64;
        if let Ok(path) = std::env::var("KMG_QMAP") {
            use std::io::Write;
            let mut f = std::io::BufWriter::new(std::fs::File::create(path).unwrap());
            for t in &r.mesh.triangles {
                let p = t.map(|v| r.mesh.points[v as usize]);
                let c = (p[0] + p[1] + p[2]) / 3.0;
                writeln!(f, "{} {} {}", c.x, c.y, triangle_quality(p[0], p[1], p[2])).unwrap();
            }
        }
        println!(
            "    interior defects {defects}; loss/nt: boundary {:.5} defects {:.5} regular {:.5}",
            loss[0] / nt,
            loss[1] / nt,
            loss[2] / nt
        );
        for t in &r.mesh.triangles {
            let p = t.map(|v| r.mesh.points[v as usize]);
            if triangle_quality(p[0], p[1], p[2]) < 0.8 {
                bad += 1;
                if std::env::var("KMG_DUMP").is_ok() {
                    let len = |a: usize, b: usize| (p[a] - p[b]).length() / h0;
                    println!(
                        "      q {:.3} at ({:.3},{:.3}) boundary {:?} valence {:?} lengths {:.2} {:.2} {:.2}",
                        triangle_quality(p[0], p[1], p[2]),
                        p[0].x,
                        p[0].y,
                        t.map(|v| on_b.contains(&v) as u8),
                        t.map(|v| valence[v as usize]),
                        len(1, 2),
                        len(2, 0),
                        len(0, 1)
                    );
                }
                if t.iter().any(|v| on_b.contains(v)) {
                    bad_b += 1;
                }
            }
        }
        println!(
            "{label:<12} N {:>6} iter {:>3}+{:<3} {:>7.4} s  q_min {:.3} q_mean {:.4}  below 0.8: {bad} ({bad_b} at the boundary)  sweeps {} moves {}{}",
            r.mesh.points.len(),
            r.stats.iterations,
            r.stats.coarse_iterations,
            best,
            q.q_min,
            q.q_mean,
            r.stats.polish_sweeps,
            r.stats.polish_moves,
            if r.stats.polish_undone { " UNDONE" } else { "" }
        );
    }
}
