//! Meshes every built-in example once and prints N, iterations, q_min and time.
use std::time::Instant;
fn main() {
    let names: Vec<String> = std::env::args().skip(1).collect();
    for ex in kmg_core::examples::EXAMPLES {
        if !names.is_empty() && !names.iter().any(|n| n == ex.name) {
            continue;
        }
        let scene = kmg_core::examples::scene(ex.name).unwrap();
        let fixed = scene.fixed.clone();
        let g = scene.geometry.clone();
        let t0 = Instant::now();
        let r = kmg_core::generate(scene).unwrap();
        let s = t0.elapsed().as_secs_f64();
        let q = r.mesh.quality_stats();
        let v = r.mesh.validate_on(&*g, &fixed, false);
        println!(
            "{:12} N={:6} T={:6} it={:5} retri={:4} fixes={} coll={} conv={} qmin={:.3} qmean={:.3} {:.3}s valid={:?}",
            ex.name,
            r.mesh.points.len(),
            r.mesh.triangles.len(),
            r.stats.iterations,
            r.stats.retriangulations,
            r.stats.quality_fixes,
            r.stats.repaired,
            r.converged,
            q.q_min,
            q.q_mean,
            s,
            v.err()
        );
    }
}
