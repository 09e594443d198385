//! Invariants on random scenes, determinism, both force laws, bad input, live edits.

use std::f64::consts::TAU;
use std::sync::Arc;

use kmg_core::geometry::from_fn;
use kmg_core::{
    BBox, DVec2, Distance, ForceLaw, MeshError, Mesher, Params, Scene, Schedule, Shape,
    SizeFunction, StepEvent, examples, generate,
};
use proptest::prelude::*;

/// A random star-shaped (hence simple) polygon around the origin.
fn star_polygon(radii: &[f64], phase: f64) -> Vec<[f64; 2]> {
    let n = radii.len();
    (0..n)
        .map(|i| {
            let a = phase + TAU * i as f64 / n as f64;
            [radii[i] * a.cos(), radii[i] * a.sin()]
        })
        .collect()
}

fn bbox_of(points: &[[f64; 2]], pad: f64) -> BBox {
    let mut lo = [f64::INFINITY; 2];
    let mut hi = [f64::NEG_INFINITY; 2];
    for p in points {
        for k in 0..2 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    BBox::new([lo[0] - pad, lo[1] - pad], [hi[0] + pad, hi[1] + pad])
}

fn mesh_and_check(scene: Scene) -> Result<kmg_core::MeshResult, TestCaseError> {
    let fixed = scene.fixed.clone();
    let g = scene.geometry.clone();
    let r = match generate(scene) {
        Ok(r) => r,
        // A domain thinner than h0 somewhere is refused with its location, and one only a
        // few h0 across can lose all its triangles to quality repairs: allowed outcomes.
        Err(
            MeshError::FixedPointUnused { .. }
            | MeshError::Pinched { .. }
            | MeshError::NodeOutside { .. }
            | MeshError::NoTriangles { .. },
        ) => {
            return Err(TestCaseError::reject("too thin for h0"));
        }
        Err(e) => return Err(TestCaseError::fail(format!("{e}"))),
    };
    r.mesh
        .validate_on(&*g, &fixed, false)
        .map_err(|e| TestCaseError::fail(format!("{e}")))?;
    Ok(r)
}

proptest! {
    // A fixed seed: the same cases on every run (plus the saved regressions).
    #![proptest_config(ProptestConfig {
        cases: 64,
        rng_seed: proptest::test_runner::RngSeed::Fixed(0x6b6d67),
        .. ProptestConfig::default()
    })]

    #[test]
    fn random_polygons_give_valid_meshes(
        radii in prop::collection::vec(0.2f64..1.0, 3..12),
        phase in 0.0f64..TAU,
        h0 in 0.04f64..0.2,
        seed in 0u64..1000,
        fix_corners in any::<bool>(),
    ) {
        let poly = star_polygon(&radii, phase);
        let mut scene = Scene::new(Shape::polygon(&poly), h0, bbox_of(&poly, 0.0))
            .with_params(Params::default().with_seed(seed).with_iter_max(1500));
        if fix_corners {
            scene = scene.with_fixed(&poly);
        }
        let r = mesh_and_check(scene)?;
        if r.converged {
            prop_assert!(r.mesh.quality_stats().q_min >= 0.5);
        }
    }

    #[test]
    fn random_boolean_combinations_give_valid_meshes(
        c in (-0.4f64..0.4, -0.4f64..0.4),
        r in 0.05f64..0.6,
        op in 0usize..3,
        h0 in 0.03f64..0.2,
        seed in 0u64..1000,
    ) {
        let disc = Shape::circle([0.0, 0.0], 1.0);
        let other = Shape::circle([c.0, c.1], r);
        let square = Shape::rectangle(-0.7, 0.7, -0.7, 0.7);
        let shape = match op {
            0 => disc.minus(other),
            1 => Shape::Union(vec![square, Shape::circle([0.8, 0.0], 0.4)]),
            _ => Shape::Intersection(vec![disc, square.translated([c.0, c.1])]),
        };
        let scene = Scene::new(shape, h0, BBox::new([-1.3, -1.3], [1.3, 1.3]))
            .with_size(SizeFunction::from_fn(move |p: DVec2| 1.0 + 0.5 * p.length()))
            .with_params(Params::default().with_seed(seed).with_iter_max(1500));
        let r = mesh_and_check(scene)?;
        if r.converged {
            prop_assert!(r.mesh.quality_stats().q_min >= 0.5);
        }
    }
}

#[test]
fn same_seed_same_mesh_bit_for_bit_and_parallel_equals_sequential() {
    for name in ["lshape", "hook", "disc-graded"] {
        let scene = examples::scene(name).unwrap();
        let a = generate(scene.clone()).unwrap().mesh;
        let b = generate(scene.clone()).unwrap().mesh;
        let mut par = scene.clone();
        par.params.parallelism = kmg_core::Parallelism::Rayon;
        let c = generate(par).unwrap().mesh;
        a.validate_on(&*scene.geometry, &scene.fixed, false)
            .unwrap();
        let bits = |m: &kmg_core::Mesh| {
            m.points
                .iter()
                .flat_map(|p| [p.x.to_bits(), p.y.to_bits()])
                .collect::<Vec<_>>()
        };
        assert_eq!(bits(&a), bits(&b), "{name}: two runs differ");
        assert_eq!(a.triangles, b.triangles);
        assert_eq!(
            bits(&a),
            bits(&c),
            "{name}: parallel differs from sequential"
        );
        assert_eq!(a.triangles, c.triangles);
        // A different seed gives a different mesh.
        let mut other = scene.clone();
        other.params.seed = 99;
        assert_ne!(
            bits(&a),
            bits(&generate(other).unwrap().mesh),
            "{name}: the seed is ignored"
        );
    }
}

#[test]
fn both_force_laws_converge_with_guaranteed_quality() {
    for name in ["disc-graded", "lshape", "holes"] {
        for law in [ForceLaw::BossenHeckbert, ForceLaw::PerssonStrang] {
            let mut scene = examples::scene(name).unwrap();
            scene.params.force = law;
            let r = generate(scene.clone()).unwrap();
            r.mesh
                .validate_on(&*scene.geometry, &scene.fixed, false)
                .unwrap();
            assert!(r.converged, "{name} {law:?}");
            assert!(r.mesh.quality_stats().q_min >= 0.5, "{name} {law:?}");
        }
    }
}

#[test]
fn fixed_points_are_present_once_and_unmoved() {
    // (0, 0) is also a point of the initial grid up to rounding: it must not be duplicated.
    let scene = examples::scene("disc").unwrap();
    let r = generate(scene.clone()).unwrap();
    r.mesh
        .validate_on(&*scene.geometry, &scene.fixed, false)
        .unwrap();
    for (i, f) in scene.fixed.iter().enumerate() {
        assert_eq!(r.mesh.points[i], *f);
        let near = r
            .mesh
            .points
            .iter()
            .filter(|p| (**p - *f).length() < 1e-3 * scene.h0)
            .count();
        assert_eq!(near, 1, "fixed point {f:?} appears {near} times");
    }
}

#[test]
fn scaled_domains_stay_valid_from_1e_minus_6_to_1e6() {
    for s in [1e-6, 1e-3, 1.0, 1e3, 1e6] {
        let shape = Shape::Scale {
            factor: s,
            shape: Box::new(examples::shape("lshape").unwrap()),
        };
        let fixed: Vec<[f64; 2]> = examples::scene("lshape")
            .unwrap()
            .fixed
            .iter()
            .map(|p| [p.x * s, p.y * s])
            .collect();
        let scene = Scene::new(
            shape,
            0.1 * s,
            BBox::new([-s, -2.0 * s], [2.0 * s, 2.0 * s]),
        )
        .with_fixed(&fixed);
        let r = generate(scene.clone()).unwrap();
        r.mesh
            .validate_on(&*scene.geometry, &scene.fixed, false)
            .unwrap_or_else(|e| panic!("scale {s}: {e}"));
        assert!(r.converged);
        let area: f64 = r.mesh.areas().iter().sum();
        // The L-shape's area is 6 (in units of s²); the mesh cuts no corner (they are fixed).
        assert!(
            (area / (s * s) - 6.0).abs() < 1e-6,
            "scale {s}: area {area}"
        );
    }
}

#[test]
fn mesh_area_matches_the_domain() {
    // The disc's boundary is approximated by chords: the area is slightly below pi.
    let r = generate(examples::scene("disc").unwrap()).unwrap();
    let area: f64 = r.mesh.areas().iter().sum();
    assert!(
        area < std::f64::consts::PI && area > std::f64::consts::PI - 0.02,
        "{area}"
    );
    // Holes: 4 - 4 * pi * 0.25^2, plus the circular segment each boundary chord on a hole
    // cuts off the hole (r²/2 (θ - sin θ), θ = 2 asin(L / 2r)); the square's sides are exact.
    let scene = examples::scene("holes").unwrap();
    let r = generate(scene).unwrap();
    assert_eq!(r.mesh.boundary_loops(), 5);
    let exact = 4.0 - 4.0 * std::f64::consts::PI * 0.0625;
    let p = &r.mesh.points;
    let on_square = |q: DVec2| (q.x.abs() - 1.0).abs() < 1e-9 || (q.y.abs() - 1.0).abs() < 1e-9;
    let mut segments = 0.0;
    for e in &r.mesh.boundary_edges {
        let (a, b) = (p[e[0] as usize], p[e[1] as usize]);
        if on_square(a) && on_square(b) {
            continue;
        }
        let theta = 2.0 * ((a - b).length() / 0.5).asin();
        segments += 0.0625 / 2.0 * (theta - theta.sin());
    }
    let area: f64 = r.mesh.areas().iter().sum();
    assert!(
        (area - exact - segments).abs() < 1e-6,
        "{area} vs {exact} + segments {segments}"
    );
}

#[test]
fn bad_input_gives_typed_errors() {
    let disc = || Shape::circle([0.0, 0.0], 1.0);
    let bb = BBox::new([-1.0, -1.0], [1.0, 1.0]);
    let err = |scene: Scene| Mesher::new(scene).err().expect("an error");
    assert!(matches!(
        err(Scene::new(disc(), 0.0, bb)),
        MeshError::BadH0(_)
    ));
    assert!(matches!(
        err(Scene::new(disc(), -0.1, bb)),
        MeshError::BadH0(_)
    ));
    assert!(matches!(
        err(Scene::new(disc(), f64::NAN, bb)),
        MeshError::BadH0(_)
    ));
    assert!(matches!(
        err(Scene::new(disc(), f64::INFINITY, bb)),
        MeshError::BadH0(_)
    ));
    assert!(matches!(
        err(Scene::new(disc(), 0.1, BBox::new([1.0, -1.0], [-1.0, 1.0]))),
        MeshError::BadBBox { .. }
    ));
    assert!(matches!(
        err(Scene::new(disc(), 0.1, BBox::new([0.0, 0.0], [0.0, 1.0]))),
        MeshError::BadBBox { .. }
    ));
    assert!(matches!(
        err(Scene::new(
            disc(),
            0.1,
            BBox::new([f64::NAN, 0.0], [1.0, 1.0])
        )),
        MeshError::BadBBox { .. }
    ));
    // A domain outside the bbox: no grid point inside.
    let far = Shape::circle([10.0, 10.0], 0.5);
    assert!(matches!(
        err(Scene::new(far, 0.1, bb)),
        MeshError::EmptyDomain { .. }
    ));
    let neg = Scene::new(disc(), 0.1, bb).with_size(SizeFunction::from_fn(|p: DVec2| p.x));
    assert!(matches!(err(neg), MeshError::BadSize { .. }));
    let nan = Scene::new(disc(), 0.1, bb).with_size(SizeFunction::from_fn(|_| f64::NAN));
    assert!(matches!(err(nan), MeshError::BadSize { .. }));
    let outside = Scene::new(disc(), 0.1, bb).with_fixed(&[[0.0, 0.0], [0.9, 0.9]]);
    match err(outside) {
        MeshError::FixedPointOutside { index, .. } => assert_eq!(index, 1),
        e => panic!("{e}"),
    }
    let nan_d = Scene::new(
        from_fn(|p: DVec2| {
            if p.x > 0.5 {
                f64::NAN
            } else {
                p.length() - 1.0
            }
        }),
        0.1,
        bb,
    );
    assert!(matches!(err(nan_d), MeshError::BadDistance { .. }));
    let mut bad_q = Scene::new(disc(), 0.1, bb);
    bad_q.params.q_min = 1.5;
    assert!(matches!(
        err(bad_q),
        MeshError::BadParameter { name: "q_min", .. }
    ));
    let alpha = Scene::new(disc(), 0.1, bb).with_size(SizeFunction::Geometric { alpha: 0.0 });
    assert!(matches!(
        err(alpha),
        MeshError::BadParameter { name: "alpha", .. }
    ));
    let bad_poly = Shape::polygon(&[[0.0, 0.0], [1.0, 1.0], [1.0, 0.0], [0.0, 1.0]]);
    assert!(bad_poly.check().is_err());
    // The messages name what is wrong and where.
    let msg = err(Scene::new(disc(), 0.1, bb).with_fixed(&[[2.0, 0.0]])).to_string();
    assert!(
        msg.contains("fixed point 0") && msg.contains("(2, 0)"),
        "{msg}"
    );
}

#[test]
fn iteration_limit_is_not_an_error() {
    let mut scene = examples::scene("lshape").unwrap();
    scene.params.iter_max = 5;
    let r = generate(scene.clone()).unwrap();
    assert!(!r.converged);
    assert_eq!(r.stats.iterations, 5);
    r.mesh
        .validate_on(&*scene.geometry, &scene.fixed, false)
        .unwrap();
}

#[test]
fn steps_report_what_happened() {
    // The paper's schedule: its stop is `tolp < epsp` (the multilevel stepping is checked in
    // tests/multilevel.rs).
    let mut scene = examples::scene("disc-graded").unwrap();
    scene.params.schedule = Schedule::Paper;
    let mut m = Mesher::new(scene).unwrap();
    assert!(
        m.triangles().is_empty() && !m.points().is_empty(),
        "Step 0 nodes before the first step"
    );
    let first = m.step().unwrap();
    assert!(
        matches!(
            first,
            StepEvent::Moved {
                retriangulated: true,
                ..
            }
        ),
        "{first:?}"
    );
    assert_eq!(m.iteration(), 1);
    let before = m.points().to_vec();
    m.step().unwrap();
    assert_ne!(before, m.points(), "a step moves nodes");
    let mut events = vec![first];
    loop {
        let e = m.step().unwrap();
        events.push(e);
        if e.is_final() {
            break;
        }
    }
    assert_eq!(events.last(), Some(&StepEvent::Converged));
    // After the end, step() does nothing and repeats the final event.
    let it = m.iteration();
    assert_eq!(m.step().unwrap(), StepEvent::Converged);
    assert_eq!(m.iteration(), it);
    // tolp of the last move is below the stopping tolerance.
    let last_move = events.iter().rev().find_map(|e| match e {
        StepEvent::Moved { tolp, .. } => Some(*tolp),
        _ => None,
    });
    assert!(last_move.is_some());
    assert!(m.last_tolp() < 0.005);
}

#[test]
fn moving_adding_and_removing_fixed_points_between_steps() {
    let scene = examples::scene("disc-graded").unwrap();
    let g: Arc<dyn Distance> = scene.geometry.clone();
    let mut m = Mesher::new(scene).unwrap();
    for _ in 0..30 {
        m.step().unwrap();
    }
    let target = DVec2::new(0.3, 0.4);
    m.move_fixed_point(4, target).unwrap();
    // Outside the domain: refused, nothing changes.
    assert!(m.move_fixed_point(4, DVec2::new(2.0, 0.0)).is_err());
    assert!(m.move_fixed_point(17, target).is_err());
    let added = m.add_fixed_point(DVec2::new(-0.5, -0.2)).unwrap();
    assert_eq!(added, 5);
    m.remove_fixed_point(0).unwrap();
    let r = m.run().unwrap();
    assert!(r.converged);
    let fixed = m.scene().fixed.clone();
    assert_eq!(fixed.len(), 5);
    r.mesh.validate_on(&*g, &fixed, false).unwrap();
    assert_eq!(
        r.mesh.points[3], target,
        "the moved fixed point is a node exactly there"
    );
    assert!(r.mesh.points.contains(&DVec2::new(-0.5, -0.2)));
}

#[test]
fn q_min_and_alpha_change_without_restarting() {
    let mut m = Mesher::new(examples::scene("hook").unwrap()).unwrap();
    let r = m.run().unwrap();
    assert!(r.converged);
    let n_before = r.mesh.points.len();
    let it_before = m.iteration();
    m.set_q_min(0.7).unwrap();
    let r = m.run().unwrap();
    assert!(r.converged);
    assert!(r.mesh.quality_stats().q_min >= 0.7);
    assert!(m.iteration() >= it_before, "no restart from scratch");
    assert!(m.set_q_min(1.2).is_err());
    // A larger alpha makes the size function more uniform relative to its smallest value,
    // which h0 stands for: more elements of size ~h0, more nodes.
    let mut scene = examples::scene("hook").unwrap();
    scene.size = SizeFunction::Geometric { alpha: 1.0 };
    let n_alpha1 = generate(scene).unwrap().mesh.points.len();
    assert!(
        n_alpha1 > n_before,
        "alpha 1: {n_alpha1} nodes, alpha 0.4: {n_before}"
    );
    assert!(m.set_alpha(-1.0).is_err());
    m.set_alpha(1.0).unwrap();
    assert!(!m.finished(), "a new alpha reopens a converged run");
}

#[test]
fn frozen_finding_iteration_limit_right_after_an_edge_split_still_gives_a_valid_mesh() {
    // Found by the random-polygon property test: a star polygon whose sharp fixed corners
    // make q_min 0.5 unreachable; the run stops at the limit one step after an edge split.
    let radii = [
        0.242594, 0.173402, 0.435973, 0.641749, 0.178511, 0.778616, 0.15, 0.520491, 0.323019, 0.15,
        0.549841,
    ];
    let poly = star_polygon(&radii, 0.0);
    // The paper's schedule: the finding is about its trajectory.
    let scene = Scene::new(Shape::polygon(&poly), 0.057249, bbox_of(&poly, 0.0))
        .with_params(
            Params::default()
                .with_iter_max(1500)
                .with_schedule(Schedule::Paper),
        )
        .with_fixed(&poly);
    let r = generate(scene.clone()).unwrap();
    r.mesh
        .validate_on(&*scene.geometry, &scene.fixed, false)
        .unwrap();
    assert!(r.mesh.quality_stats().q_min > 0.0);
}

#[test]
fn frozen_finding_sharp_corners_of_a_crescent_do_not_trap_nodes_outside() {
    // Found by the boolean property test: the unit disc minus a circle that barely crosses
    // it has two nearly tangent corners where the projection zig-zags; such nodes used to be
    // brought back, fail, and trigger a rebuild at every step until the iteration limit.
    let shape =
        Shape::circle([0.0, 0.0], 1.0).minus(Shape::circle([0.272473, -0.368263], 0.554916));
    let scene = Scene::new(shape, 0.19185, BBox::new([-1.3, -1.3], [1.3, 1.3]))
        .with_size(SizeFunction::from_fn(|p: DVec2| 1.0 + 0.5 * p.length()))
        .with_params(Params::default().with_seed(100).with_iter_max(1500));
    let r = generate(scene.clone()).unwrap();
    r.mesh
        .validate_on(&*scene.geometry, &scene.fixed, false)
        .unwrap();
    assert!(r.stats.rebuilds < 300, "{:?}", r.stats);
}

#[test]
fn a_hole_smaller_than_h0_gives_a_valid_mesh_or_a_typed_error() {
    // A hole of radius 0.02 with h0 = 0.2 cannot be resolved (features smaller than h0 are
    // out of reach of any distmesh-like method): the outcome is a valid mesh (no node inside
    // the hole) or an error naming the place, never a panic or an invalid mesh.
    let shape = Shape::circle([0.0, 0.0], 1.0).minus(Shape::circle([0.013, 0.021], 0.02));
    let scene = Scene::new(shape, 0.2, BBox::new([-1.0, -1.0], [1.0, 1.0]));
    match generate(scene.clone()) {
        Ok(r) => r
            .mesh
            .validate_on(&*scene.geometry, &scene.fixed, false)
            .unwrap(),
        Err(e) => assert!(
            matches!(e, MeshError::NodeOutside { .. } | MeshError::Pinched { .. }),
            "{e}"
        ),
    }
}

#[test]
fn multilevel_start_gives_a_valid_mesh_of_the_same_size() {
    // `coarse_levels` of the paper's schedule (the multilevel schedule picks its own).
    let mut scene = examples::scene("lshape").unwrap().with_h0(0.025);
    scene.params.schedule = Schedule::Paper;
    let direct = generate(scene.clone()).unwrap();
    scene.params.coarse_levels = 1;
    let r = generate(scene.clone()).unwrap();
    r.mesh
        .validate_on(&*scene.geometry, &scene.fixed, false)
        .unwrap();
    assert!(r.converged);
    assert!(r.stats.coarse_iterations > 0);
    let ratio = r.mesh.points.len() as f64 / direct.mesh.points.len() as f64;
    assert!((0.85..1.15).contains(&ratio), "{ratio}");
    assert!(r.mesh.quality_stats().q_min >= 0.5);
}

#[test]
fn the_papers_stopping_rule_is_kept_as_an_option() {
    // relative_stop (the default) measures each node's move against its own size; the
    // paper's rule against h0 everywhere. Same domain, same start: both converge with the
    // guaranteed quality and the same node count; the paper's rule needs more iterations on
    // a graded mesh.
    let relative = examples::scene("lshape").unwrap().with_h0(0.025);
    let mut paper = relative.clone();
    paper.params.relative_stop = false;
    let a = generate(relative.clone()).unwrap();
    let b = generate(paper.clone()).unwrap();
    for (r, s) in [(&a, &relative), (&b, &paper)] {
        r.mesh.validate_on(&*s.geometry, &s.fixed, false).unwrap();
        assert!(r.converged && r.mesh.quality_stats().q_min >= 0.5);
    }
    assert_eq!(a.mesh.points.len(), b.mesh.points.len());
    assert!(
        a.stats.iterations < b.stats.iterations,
        "{} vs {}",
        a.stats.iterations,
        b.stats.iterations
    );
}

#[test]
fn alpha_changes_the_node_count_live() {
    // A new alpha asks Step 0 for another density: the running mesher merges nodes where the
    // mesh is now too dense and splits edges where it is too sparse, moving the count to
    // what Step 0 would give, and smooths on without a restart.
    let scene = examples::scene("hook").unwrap();
    let mut m = Mesher::new(scene.clone()).unwrap();
    let first = m.run().unwrap();
    let it = m.iteration();
    let n0 = first.mesh.points.len();
    let fresh = |alpha: f64| {
        let mut s = scene.clone();
        s.size = SizeFunction::Geometric { alpha };
        generate(s).unwrap().mesh.points.len()
    };
    let (n_up, n_down) = (fresh(1.0), fresh(0.2));
    m.set_alpha(1.0).unwrap();
    assert!(matches!(m.step().unwrap(), StepEvent::Resized { added, .. } if added > 0));
    let r = m.run().unwrap();
    assert!(r.converged, "{:?}", r.stats);
    assert!(m.iteration() > it);
    r.mesh
        .validate_on(&*scene.geometry, &scene.fixed, false)
        .unwrap();
    assert!(r.mesh.quality_stats().q_min >= 0.5);
    let n1 = r.mesh.points.len();
    assert!(n1 > n0, "alpha 1: {n1} nodes, alpha 0.4: {n0}");
    assert!(
        (n1 as f64 / n_up as f64 - 1.0).abs() < 0.1,
        "{n1} vs a fresh run's {n_up}"
    );
    m.set_alpha(0.2).unwrap();
    let r = m.run().unwrap();
    assert!(r.converged, "{:?}", r.stats);
    r.mesh
        .validate_on(&*scene.geometry, &scene.fixed, false)
        .unwrap();
    assert!(r.mesh.quality_stats().q_min >= 0.5);
    let n2 = r.mesh.points.len();
    assert!(n2 < n1, "alpha 0.2: {n2} nodes, alpha 1: {n1}");
    assert!(
        (n2 as f64 / n_down as f64 - 1.0).abs() < 0.15,
        "{n2} vs a fresh run's {n_down}"
    );
}
