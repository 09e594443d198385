//! Size fidelity of the default (multilevel) schedule on the paper's graded L-shape
//! (h = 1 + 5r): the edge lengths follow h, as Gmsh's Frontal-Delaunay does at the same node
//! count (`crates/kmg-core/benches/fidelity.py` prints both side by side).
//!
//! Computed here from the mesh alone, independently of the mesher: the unique edges from the
//! triangles, h at each edge's midpoint from the closed form, the least-squares slope of
//! log(length) against log h, and the coefficient of variation of length / h^slope.

use std::collections::BTreeSet;

use kmg_core::{DVec2, Schedule, examples, generate};

/// (slope, spread) of the edges of `(p, t)` against `h`.
fn slope_and_spread(p: &[DVec2], t: &[[u32; 3]], h: impl Fn(DVec2) -> f64) -> (f64, f64) {
    let mut edges = BTreeSet::new();
    for tri in t {
        for k in 0..3 {
            let (a, b) = (tri[k], tri[(k + 1) % 3]);
            edges.insert((a.min(b), a.max(b)));
        }
    }
    let (x, y): (Vec<f64>, Vec<f64>) = edges
        .iter()
        .map(|&(a, b)| {
            let (pa, pb) = (p[a as usize], p[b as usize]);
            (h((pa + pb) * 0.5).ln(), (pa - pb).length().ln())
        })
        .unzip();
    let n = x.len() as f64;
    let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let sxy: f64 = x.iter().zip(&y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let sxx: f64 = x.iter().map(|a| (a - mx) * (a - mx)).sum();
    let slope = sxy / sxx;
    // length / h^slope = exp(y - slope x).
    let r: Vec<f64> = x
        .iter()
        .zip(&y)
        .map(|(a, b)| (b - slope * a).exp())
        .collect();
    let mean = r.iter().sum::<f64>() / n;
    let var = r.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / n;
    (slope, var.sqrt() / mean)
}

/// The graded L-shape at the paper's 7 500 nodes (h0 = 0.05/8), two seeds: slope within
/// 1 ± 0.015 and a spread below 0.08, Gmsh Frontal-Delaunay's at the same N (its slope
/// 0.995–0.996, spread 0.080). Before the fix the default schedule gave a slope of 1.029 and
/// a spread of 0.117 here (the coarsest level stopped early, and the polish pulled every
/// star to equilateral); the paper's schedule gives 0.994 and 0.077.
#[test]
fn graded_lshape_edges_follow_h() {
    let h = |p: DVec2| 1.0 + 5.0 * p.length();
    for seed in 0..2 {
        let mut scene = examples::scene("lshape").unwrap().with_h0(0.05 / 8.0);
        scene.params.seed = seed;
        assert_eq!(scene.params.schedule, Schedule::Multilevel);
        let r = generate(scene.clone()).unwrap();
        r.mesh
            .validate_on(&*scene.geometry, &scene.fixed, false)
            .unwrap();
        assert!(r.converged);
        let (slope, spread) = slope_and_spread(&r.mesh.points, &r.mesh.triangles, h);
        assert!((slope - 1.0).abs() <= 0.015, "seed {seed}: slope {slope}");
        assert!(spread <= 0.08, "seed {seed}: spread {spread}");
        let q = r.mesh.quality_stats();
        assert!(q.q_min >= 0.75, "seed {seed}: q_min {}", q.q_min);
    }
}

/// The measure itself on meshes built by hand: a strip graded geometrically against h = x has
/// slope 1 (and the spread of its four edge kinds); a strip of equal cells against a growing
/// h has slope 0.
#[test]
fn the_measure_reads_a_known_grading() {
    // Nodes at x_k = g^k on two rows, the upper at height 0.3 x_k: every edge (bottom, top,
    // vertical, diagonal) is a fixed multiple of g^k long and its midpoint's x is another.
    let g: f64 = 1.1;
    let mut p = Vec::new();
    for k in 0..40 {
        let x = g.powi(k);
        p.push(DVec2::new(x, 0.0));
        p.push(DVec2::new(x, 0.3 * x));
    }
    let mut t = Vec::new();
    for k in 0..39u32 {
        let (a, b, c, d) = (2 * k, 2 * k + 2, 2 * k + 3, 2 * k + 1);
        t.push([a, b, c]);
        t.push([a, c, d]);
    }
    // Against h = x, log length = log h + one of four constants: slope 1 (up to the small
    // correlation of those constants with x), a spread from the four ratios.
    let (slope, spread) = slope_and_spread(&p, &t, |q| q.x);
    assert!((slope - 1.0).abs() < 2e-3, "slope {slope}");
    assert!(spread > 0.0 && spread < 1.0);
    // A strip of equal cells against a size growing along it: slope 0.
    let q: Vec<DVec2> = (0..80)
        .map(|i| DVec2::new((i / 2) as f64, (i % 2) as f64))
        .collect();
    let (slope0, _) = slope_and_spread(&q, &t, |q| 1.0 + q.x);
    assert!(slope0.abs() < 0.05, "slope {slope0}");
}
