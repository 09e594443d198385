//! Thin features: distmesh's NACA0012 script translated exactly (fixed points included),
//! and a family of blades, slivers, cusps and trailing edges, checked for what a centroid
//! test misses: a boundary edge off the boundary, an edge that leaves the domain.

use kmg_core::geometry::from_fn;
use kmg_core::{BBox, DVec2, Distance, Mesh, Params, Scene, Schedule, SizeFunction, generate};

/// distmesh's `dcircle`.
fn dcircle(p: DVec2, cx: f64, cy: f64, r: f64) -> f64 {
    ((p.x - cx).powi(2) + (p.y - cy).powi(2)).sqrt() - r
}

/// The NACA 00tt thickness coefficients `t/0.2 · [0.2969, -0.1260, -0.3516, 0.2843, -0.1036]`.
fn naca_coefficients(t: f64) -> [f64; 5] {
    [0.2969, -0.1260, -0.3516, 0.2843, -0.1036].map(|c| t / 0.2 * c)
}

/// `np.polyval([a4, a3, a2, a1, 0], x)` (Horner, as NumPy evaluates it).
fn poly(a: &[f64; 5], x: f64) -> f64 {
    let mut y = 0.0;
    for c in [a[4], a[3], a[2], a[1], 0.0] {
        y = y * x + c;
    }
    y
}

/// distmesh's NACA0012 script, as the issue gives it in Python.
fn naca0012(seed: u64, schedule: Schedule) -> Scene {
    let (hlead, htrail, hmax, circx, circr) = (0.01, 0.04, 2.0, 2.0, 4.0);
    let a = naca_coefficients(0.12);
    let fd = move |p: DVec2| {
        dcircle(p, circx, 0.0, circr)
            .max(-((p.y.abs() - poly(&a, p.x)).powi(2) - a[0].powi(2) * p.x))
    };
    let fh = move |p: DVec2| {
        (hlead + 0.3 * dcircle(p, 0.0, 0.0, 0.0))
            .min(htrail + 0.3 * dcircle(p, 1.0, 0.0, 0.0))
            .min(hmax)
    };
    let mut fix = vec![
        [circx - circr, 0.0],
        [circx + circr, 0.0],
        [circx, -circr],
        [circx, circr],
        [0.0, 0.0],
        [1.0, 0.0],
    ];
    // fixx = 1 - htrail * cumsum(1.3 ** arange(5)); fixy = a0 sqrt(fixx) + poly(fixx).
    let mut cum = 0.0;
    let fixx: Vec<f64> = (0..5)
        .map(|k| {
            cum += 1.3f64.powi(k);
            1.0 - htrail * cum
        })
        .collect();
    let fixy: Vec<f64> = fixx
        .iter()
        .map(|&x| a[0] * x.sqrt() + poly(&a, x))
        .collect();
    fix.extend(fixx.iter().zip(&fixy).map(|(&x, &y)| [x, y]));
    fix.extend(fixx.iter().zip(&fixy).map(|(&x, &y)| [x, -y]));
    let h0 = hlead.min(htrail).min(hmax);
    let params = Params {
        seed,
        schedule,
        ..Params::default()
    };
    Scene::new(
        from_fn(fd),
        h0,
        BBox::new([circx - circr, -circr], [circx + circr, circr]),
    )
    .with_size(SizeFunction::from_fn(fh))
    .with_fixed(&fix)
    .with_params(params)
}

/// The mesh's edges that leave the domain: a point at 1/4, 1/2 or 3/4 of the edge with
/// `d > 0.05 · |edge|` (an independent reading of the mesh: every edge, the geometry asked
/// directly).
fn edges_outside(mesh: &Mesh, g: &dyn Distance) -> Vec<(u32, u32, f64)> {
    let mut bad = Vec::new();
    for t in &mesh.triangles {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            if a > b
                && mesh
                    .triangles
                    .iter()
                    .any(|s| s.contains(&a) && s.contains(&b) && s != t)
            {
                continue;
            }
            let (pa, pb) = (mesh.points[a as usize], mesh.points[b as usize]);
            let l = (pb - pa).length();
            let worst = [0.25, 0.5, 0.75]
                .iter()
                .map(|&s| g.distance(pa + (pb - pa) * s))
                .fold(f64::NEG_INFINITY, f64::max);
            if worst > 0.05 * l {
                for s in [0.25, 0.5, 0.75] {
                    let q = pa + (pb - pa) * s;
                    let (d, gr) = g.distance_gradient(q, 1e-6 * l);
                    eprintln!(
                        "  {a}-{b} {pa:?} {pb:?} at {s}: d {d:e} |g| {} dn/l {}",
                        gr.length(),
                        d / gr.length() / l
                    );
                }
                bad.push((a, b, worst / l));
            }
        }
    }
    bad
}

#[test]
fn naca0012_keeps_its_trailing_edge() {
    for schedule in [Schedule::Multilevel, Schedule::Paper] {
        for seed in 0..3 {
            let scene = naca0012(seed, schedule);
            let g = scene.geometry.clone();
            let fixed = scene.fixed.clone();
            let mut scene = scene;
            if std::env::var("NOPOLISH").is_ok() {
                scene.params.polish_sweeps = 0;
            }
            let r = generate(scene).unwrap();
            eprintln!("conv {} stats {:?}", r.converged, r.stats);
            let bad = edges_outside(&r.mesh, &*g);
            eprintln!(
                "{schedule:?} seed {seed}: N {} bad {:?}",
                r.mesh.points.len(),
                bad
            );
            assert!(
                bad.is_empty(),
                "{schedule:?} seed {seed}: edges across the airfoil {bad:?}"
            );
            r.mesh.validate_on(&*g, &fixed, false).unwrap();
        }
    }
}
