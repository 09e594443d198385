//! Thin features: distmesh's NACA0012 script translated exactly (fixed points included),
//! and a family of blades, slivers, cusps and trailing edges, checked for what a centroid
//! test misses: a boundary edge off the boundary, an edge that leaves the domain.

use kmg_core::geometry::from_fn;
use kmg_core::{
    BBox, DVec2, Distance, Mesh, MeshError, Params, Scene, Schedule, Shape, SizeFunction, generate,
};
use proptest::prelude::*;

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
                bad.push((a, b, worst / l));
            }
        }
    }
    bad
}

#[test]
fn naca0012_keeps_its_trailing_edge() {
    let mut refused = 0;
    for schedule in [Schedule::Multilevel, Schedule::Paper] {
        for seed in 0..5 {
            let scene = naca0012(seed, schedule);
            let g = scene.geometry.clone();
            let fixed = scene.fixed.clone();
            let r = match generate(scene) {
                Ok(r) => r,
                // The paper's schedule has no local fixes (its bits are pinned): where its
                // centroid rule keeps a triangle across the trailing edge, the mesh is
                // refused, never returned.
                Err(MeshError::EdgeOffDomain { .. } | MeshError::FixedPointUnused { .. })
                    if schedule == Schedule::Paper =>
                {
                    refused += 1;
                    continue;
                }
                Err(e) => panic!("{schedule:?} seed {seed}: {e}"),
            };
            let bad = edges_outside(&r.mesh, &*g);
            assert!(
                bad.is_empty(),
                "{schedule:?} seed {seed}: edges across the airfoil {bad:?}"
            );
            r.mesh.validate_on(&*g, &fixed, false).unwrap();
        }
    }
    eprintln!("the paper's schedule refused {refused} of 5 seeds");
}

/// Whether the segments `a-b` and `c-d` cross (each has the other's ends strictly on both
/// sides).
fn segments_cross(a: DVec2, b: DVec2, c: DVec2, d: DVec2) -> bool {
    let side = |p: DVec2, q: DVec2, r: DVec2| (q - p).perp_dot(r - p);
    side(a, b, c) * side(a, b, d) < 0.0 && side(c, d, a) * side(c, d, b) < 0.0
}

/// The mesh's edges that cross `skeleton` (a polyline inside a thin hole of the domain,
/// its camber line or midline, away from its round nose): an edge that crosses it joins the
/// hole's two sides across the hole.
fn edges_across(mesh: &Mesh, skeleton: &[DVec2]) -> Vec<[u32; 2]> {
    mesh.edges
        .iter()
        .filter(|e| {
            let (a, b) = (mesh.points[e[0] as usize], mesh.points[e[1] as usize]);
            skeleton
                .windows(2)
                .any(|w| segments_cross(a, b, w[0], w[1]))
        })
        .copied()
        .collect()
}

/// A thin hole in the box `[-0.5, 1.5] × [-0.5, 0.5]`: its outline (counter-clockwise), the
/// fixed points at its sharp corners, and the skeleton no edge may cross.
struct ThinHole {
    outline: Vec<[f64; 2]>,
    fixed: Vec<[f64; 2]>,
    skeleton: Vec<DVec2>,
}

/// A NACA 4-digit profile (camber `m` at `p`, thickness `t`, closed trailing edge), the
/// thickness laid off vertically from the camber line, `n` points a side (cosine spacing).
fn naca4(m: f64, p: f64, t: f64, n: usize) -> ThinHole {
    let a = naca_coefficients(t);
    let yt = |x: f64| a[0] * x.sqrt() + poly(&a, x);
    let yc = |x: f64| {
        if m == 0.0 {
            0.0
        } else if x < p {
            m / (p * p) * (2.0 * p * x - x * x)
        } else {
            m / ((1.0 - p) * (1.0 - p)) * ((1.0 - 2.0 * p) + 2.0 * p * x - x * x)
        }
    };
    // Cosine spacing, and distmesh's fixed points along the tail: 1 - 0.01 Σ 1.3^k.
    let mut cum = 0.0;
    let tail: Vec<f64> = (0..5)
        .map(|k| {
            cum += 1.3f64.powi(k);
            1.0 - 0.01 * cum
        })
        .collect();
    let mut xs: Vec<f64> = (0..=n)
        .map(|i| 0.5 * (1.0 - (std::f64::consts::PI * i as f64 / n as f64).cos()))
        .filter(|&x| tail.iter().all(|&t| (x - t).abs() > 0.002))
        .chain(tail.iter().copied())
        .collect();
    xs.sort_by(f64::total_cmp);
    let n = xs.len() - 1;
    // Lower surface from the nose to the tail, then the upper one back.
    let mut outline: Vec<[f64; 2]> = xs.iter().map(|&x| [x, yc(x) - yt(x)]).collect();
    outline.extend(xs[1..n].iter().rev().map(|&x| [x, yc(x) + yt(x)]));
    let skeleton = (0..=40)
        .map(|i| {
            let x = 0.3 + 0.7 * (1.0 - 1e-6) * i as f64 / 40.0;
            DVec2::new(x, yc(x))
        })
        .collect();
    let mut fixed = vec![[1.0, 0.0]];
    fixed.extend(
        tail.iter()
            .flat_map(|&x| [[x, yc(x) - yt(x)], [x, yc(x) + yt(x)]]),
    );
    ThinHole {
        outline,
        fixed,
        skeleton,
    }
}

/// A wedge of `angle` degrees at its tip (1, 0), its base at x = 0.
fn wedge(angle: f64) -> ThinHole {
    let w = (angle.to_radians() / 2.0).tan();
    // Fixed points along the tail as distmesh's NACA script places them: 1 - 0.01 Σ 1.3^k.
    let mut cum = 0.0;
    let tail: Vec<f64> = (0..5)
        .map(|k| {
            cum += 1.3f64.powi(k);
            1.0 - 0.01 * cum
        })
        .collect();
    let mut outline = vec![[0.0, -w]];
    outline.extend(tail.iter().rev().map(|&x| [x, -w * (1.0 - x)]));
    outline.push([1.0, 0.0]);
    outline.extend(tail.iter().map(|&x| [x, w * (1.0 - x)]));
    outline.push([0.0, w]);
    ThinHole {
        fixed: outline.clone(),
        outline,
        skeleton: vec![DVec2::new(1e-3, 0.0), DVec2::new(1.0 - 1e-6, 0.0)],
    }
}

/// A slot of `width` from x = 0.2 to 0.8.
fn sliver(width: f64) -> ThinHole {
    let h = width / 2.0;
    let outline = vec![[0.2, -h], [0.8, -h], [0.8, h], [0.2, h]];
    ThinHole {
        fixed: outline.clone(),
        outline,
        skeleton: vec![DVec2::new(0.2 + 1e-6, 0.0), DVec2::new(0.8 - 1e-6, 0.0)],
    }
}

/// The box minus the hole, graded towards the hole's tail and nose (distmesh's NACA size:
/// `min(0.01 + 0.3 r_tail, 0.02 + 0.3 r_nose, 0.2)`, relative to h0 = 0.01).
fn thin_hole_scene(hole: &ThinHole, seed: u64, schedule: Schedule) -> Scene {
    let shape = Shape::rectangle(-0.5, 1.5, -0.5, 0.5).minus(Shape::polygon(&hole.outline));
    let fh = |p: DVec2| {
        ((0.01 + 0.3 * (p - DVec2::new(1.0, 0.0)).length())
            .min(0.02 + 0.3 * p.length())
            .min(0.2))
            / 0.01
    };
    Scene::new(shape, 0.01, BBox::new([-0.5, -0.5], [1.5, 0.5]))
        .with_size(SizeFunction::from_fn(fh))
        .with_fixed(&hole.fixed)
        .with_params(Params {
            seed,
            schedule,
            ..Params::default()
        })
}

/// Meshes `scene`: a valid mesh (`validate_on`, no edge across `skeleton`) or a typed error
/// naming a feature too thin for the size, never a mesh across the hole. Whether it meshed.
fn meshes_or_refuses(scene: Scene, skeleton: &[DVec2]) -> Result<bool, TestCaseError> {
    let g = scene.geometry.clone();
    let fixed = scene.fixed.clone();
    match generate(scene) {
        Ok(r) => {
            r.mesh
                .validate_on(&*g, &fixed, false)
                .map_err(|e| TestCaseError::fail(format!("{e}")))?;
            let across = edges_across(&r.mesh, skeleton);
            let at: Vec<_> = across
                .iter()
                .map(|e| (r.mesh.points[e[0] as usize], r.mesh.points[e[1] as usize]))
                .collect();
            prop_assert!(
                across.is_empty(),
                "edges across the hole: {across:?} {at:?}"
            );
            Ok(true)
        }
        Err(
            e @ (MeshError::EdgeOffDomain { .. }
            | MeshError::Pinched { .. }
            | MeshError::TouchingNotFixed { .. }
            | MeshError::FixedPointUnused { .. }
            | MeshError::NodeOutside { .. }),
        ) => {
            eprintln!("refused: {e}");
            Ok(false)
        }
        Err(e) => Err(TestCaseError::fail(format!("{e}"))),
    }
}

#[test]
fn naca0006_2412_and_a_4_degree_wedge_mesh_without_crossing() {
    let holes = [
        ("NACA 0006", naca4(0.0, 0.0, 0.06, 80)),
        ("NACA 2412", naca4(0.02, 0.4, 0.12, 80)),
        ("wedge 4°", wedge(4.0)),
    ];
    let mut refused = Vec::new();
    for (name, hole) in &holes {
        for schedule in [Schedule::Multilevel, Schedule::Paper] {
            let scene = thin_hole_scene(hole, 1, schedule);
            let meshed = meshes_or_refuses(scene, &hole.skeleton)
                .unwrap_or_else(|e| panic!("{name} {schedule:?}: {e}"));
            // Never a crossed mesh (checked above); the multilevel schedule's local fixes mesh
            // most of them, a typed refusal is allowed (NACA 0006 at this seed is refused since
            // the level start flips the refined coarse triangulation).
            if !meshed {
                eprintln!("{name} {schedule:?}: refused with a typed error");
                refused.push((*name, schedule));
            }
        }
    }
    assert!(
        refused
            .iter()
            .all(|(n, s)| *s == Schedule::Paper || *n == "NACA 0006"),
        "refused under the multilevel schedule: {refused:?}"
    );
}

/// The disc of radius 1 minus the disc of radius `r` centred at `(c, 0)`: thin where the
/// circles come close. An edge leaves the domain where one of its points lies outside the
/// outer disc, or inside the inner one deeper than the sagitta of a chord of its length.
fn crescent_crossings(mesh: &Mesh, c: f64, r: f64) -> usize {
    let centre = DVec2::new(c, 0.0);
    mesh.edges
        .iter()
        .filter(|e| {
            let (a, b) = (mesh.points[e[0] as usize], mesh.points[e[1] as usize]);
            let l = (b - a).length();
            let sagitta = r - (r * r - (l * l / 4.0).min(r * r)).sqrt();
            [0.25, 0.5, 0.75].iter().any(|&s| {
                let q = a + (b - a) * s;
                q.length() > 1.0 + 1e-9 || r - (q - centre).length() > 1.001 * sagitta + 1e-9
            })
        })
        .count()
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 12,
        rng_seed: proptest::test_runner::RngSeed::Fixed(25),
        failure_persistence: None,
        timeout: 120_000,
        ..ProptestConfig::default()
    })]

    /// Blades (NACA 00tt and cambered), wedges of a few degrees and slivers thinner than the
    /// edges: a valid mesh with no edge across the hole, or a typed refusal.
    #[test]
    fn thin_holes_are_meshed_or_refused_never_crossed(
        kind in 0usize..4,
        x in 0.0f64..1.0,
        seed in 0u64..1000,
        paper in proptest::bool::ANY,
    ) {
        let hole = match kind {
            0 => naca4(0.0, 0.0, 0.04 + 0.1 * x, 60),
            1 => naca4(0.01 + 0.05 * x, 0.4, 0.12, 60),
            2 => wedge(2.0 + 8.0 * x),
            _ => sliver(0.002 + 0.01 * x),
        };
        let schedule = if paper { Schedule::Paper } else { Schedule::Multilevel };
        meshes_or_refuses(thin_hole_scene(&hole, seed, schedule), &hole.skeleton)?;
    }

    /// Crescents (a disc minus an offset disc, uniform h0): a valid mesh with no edge outside,
    /// or a typed refusal.
    #[test]
    fn crescents_are_meshed_or_refused_never_crossed(
        offset in 0.05f64..0.18,
        seed in 0u64..1000,
        paper in proptest::bool::ANY,
    ) {
        let (c, r) = (offset, 0.8);
        let shape = Shape::circle([0.0, 0.0], 1.0).minus(Shape::circle([c, 0.0], r));
        let schedule = if paper { Schedule::Paper } else { Schedule::Multilevel };
        let scene = Scene::new(shape.clone(), 0.05, BBox::new([-1.0, -1.0], [1.0, 1.0]))
            .with_params(Params { seed, schedule, ..Params::default() });
        match generate(scene) {
            Ok(res) => {
                res.mesh.validate_on(&shape, &[], false)
                    .map_err(|e| TestCaseError::fail(format!("{e}")))?;
                let n = crescent_crossings(&res.mesh, c, r);
                prop_assert_eq!(n, 0, "edges outside the crescent");
            }
            Err(MeshError::EdgeOffDomain { .. } | MeshError::Pinched { .. }
                | MeshError::NodeOutside { .. } | MeshError::NoTriangles { .. }) => {}
            Err(e) => return Err(TestCaseError::fail(format!("{e}"))),
        }
    }
}

/// `validate_on` refuses a mesh that covers a slot of the domain while `validate` (topology,
/// orientation) passes it, and passes the same mesh without the slot's triangles.
#[test]
fn validate_on_refuses_triangles_across_a_slot() {
    let slot = Shape::polygon(&[[0.5, 0.49], [1.5, 0.49], [1.5, 0.51], [0.5, 0.51]]);
    let domain = Shape::rectangle(0.0, 2.0, 0.0, 1.0).minus(slot);
    let points: Vec<DVec2> = [
        [0.0, 0.0],
        [2.0, 0.0],
        [2.0, 1.0],
        [0.0, 1.0],
        [0.5, 0.49],
        [1.5, 0.49],
        [1.5, 0.51],
        [0.5, 0.51],
    ]
    .iter()
    .map(|&[x, y]| DVec2::new(x, y))
    .collect();
    let ring = vec![
        [0, 1, 5],
        [0, 5, 4],
        [1, 2, 6],
        [1, 6, 5],
        [2, 3, 7],
        [2, 7, 6],
        [3, 0, 4],
        [3, 4, 7],
    ];
    let good = Mesh::from_triangles(points.clone(), ring.clone(), 0);
    good.validate_on(&domain, &[], false).unwrap();
    // The slot covered: every node still on the boundary, the slot's edges inside it.
    let mut covered = ring;
    covered.extend([[4, 5, 6], [4, 6, 7]]);
    let bad = Mesh::from_triangles(points, covered, 0);
    bad.validate().unwrap();
    let err = bad.validate_on(&domain, &[], false).unwrap_err();
    assert!(err.0.contains("leaves the domain"), "{err}");
}
