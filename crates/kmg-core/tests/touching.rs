//! Domains that touch themselves at a point mesh: two squares sharing a corner, a triangle's
//! vertex on a square's side (two parts of a union meeting at a single point), a polygon whose
//! vertex touches one of its own sides. The touching point is a node shared by both parts,
//! found as a corner and fixed by the scene file; the mesh passes `validate_on`, whose check
//! of such a node refuses a pinch where the domain is merely thin (the mesher's pinch error,
//! whose advice a smaller h0 then makes true).

use kmg_core::mesher::Schedule;
use kmg_core::scene_file::SceneFile;
use kmg_core::{BBox, DVec2, Distance, Mesh, MeshError, Mesher, Shape};

fn rect(min: [f64; 2], max: [f64; 2]) -> Shape {
    Shape::Rectangle { min, max }
}

fn polygon(v: &[[f64; 2]]) -> Shape {
    Shape::Polygon {
        vertices: v.to_vec(),
    }
}

/// Two unit squares sharing the corner (1, 1): area 2.
fn corner_squares() -> Shape {
    Shape::Union(vec![
        rect([0.0, 0.0], [1.0, 1.0]),
        rect([1.0, 1.0], [2.0, 2.0]),
    ])
}

/// A unit square and the triangle (1, 0.5), (2, 0), (2, 1) whose vertex lies on the square's
/// right side: area 1.5.
fn triangle_on_side() -> Shape {
    Shape::Union(vec![
        rect([0.0, 0.0], [1.0, 1.0]),
        polygon(&[[1.0, 0.5], [2.0, 0.0], [2.0, 1.0]]),
    ])
}

/// The rectangle [0, 2] × [0, 1] with a notch from the top whose tip (1, 0) touches the bottom
/// side: one polygon, area 2 - 0.4·1/2 = 1.8.
fn notch_polygon() -> Shape {
    polygon(&[
        [0.0, 0.0],
        [2.0, 0.0],
        [2.0, 1.0],
        [1.2, 1.0],
        [1.0, 0.0],
        [0.8, 1.0],
        [0.0, 1.0],
    ])
}

fn cases() -> Vec<(&'static str, Shape, f64, DVec2)> {
    vec![
        (
            "corner squares",
            corner_squares(),
            2.0,
            DVec2::new(1.0, 1.0),
        ),
        (
            "triangle on a side",
            triangle_on_side(),
            1.5,
            DVec2::new(1.0, 0.5),
        ),
        ("notch polygon", notch_polygon(), 1.8, DVec2::new(1.0, 0.0)),
    ]
}

fn file(shape: Shape, h0: f64) -> SceneFile {
    let bbox = BBox {
        min: [-0.1, -0.1],
        max: [2.1, 2.1],
    };
    SceneFile::new(shape, h0, bbox)
}

/// Meshes `f` under `schedule`, checks the mesh with `validate_on` and returns it.
fn mesh(f: &SceneFile, schedule: Schedule) -> (Mesh, kmg_core::mesher::Scene, bool) {
    let mut scene = f.to_scene().unwrap_or_else(|e| panic!("{e}"));
    scene.params.schedule = schedule;
    let r = Mesher::new(scene.clone())
        .and_then(|mut m| m.run())
        .unwrap_or_else(|e| panic!("{} under {schedule:?}: {e}", f.description));
    r.mesh
        .validate_on(&*scene.geometry, &scene.fixed, false)
        .unwrap_or_else(|e| panic!("{schedule:?}: {e}"));
    (r.mesh, scene, r.converged)
}

#[test]
fn touching_domains_mesh_with_the_point_a_node_of_both_parts() {
    for (name, shape, area, at) in cases() {
        for schedule in [Schedule::Multilevel, Schedule::Paper] {
            let f = file(shape.clone(), 0.1);
            let (m, scene, converged) = mesh(&f, schedule);
            assert!(converged, "{name} under {schedule:?} did not converge");
            // The touching point is a fixed point (found as a corner) and a node with two
            // fans, one per part, the only such node.
            let touching = m.touching_fans().unwrap();
            assert_eq!(touching.len(), 1, "{name} {schedule:?}: {touching:?}");
            let t = &touching[0];
            assert_eq!(m.points[t.node as usize], at, "{name} {schedule:?}");
            assert!(
                (t.node as usize) < m.n_fixed,
                "{name}: the node is a fixed point"
            );
            assert_eq!(t.fans.len(), 2, "{name} {schedule:?}");
            assert!(scene.fixed.contains(&at), "{name}");
            // Straight sides with their corners fixed: the triangles tile the domain.
            let a: f64 = m.areas().iter().sum();
            assert!(
                (a - area).abs() < 1e-12 * area,
                "{name} {schedule:?}: area {a}, exact {area}"
            );
            let q = m.quality_stats().q_min;
            assert!(
                q >= scene.params.q_min,
                "{name} {schedule:?}: q_min {q} below {}",
                scene.params.q_min
            );
            // The parts are joined only through the node: the triangles fall into two pieces
            // (the notch runs from the top side down to the bottom one).
            assert_eq!(m.components(), 2, "{name}");
            assert_eq!(m.boundary_loops(), 2, "{name}");
        }
    }
}

#[test]
fn the_touching_point_is_found_without_listed_corners() {
    // A file that lists its own fixed points (so no corners are added) still gets the
    // touching point: the mesh needs a node there.
    let mut f = file(corner_squares(), 0.1);
    f.fixed = vec![[0.0, 0.0], [2.0, 2.0]];
    assert!(!kmg_core::scene_file::corners_enabled(&f));
    let (m, scene, _) = mesh(&f, Schedule::Multilevel);
    assert_eq!(scene.fixed.len(), 3, "{:?}", scene.fixed);
    assert_eq!(scene.fixed[2], DVec2::new(1.0, 1.0));
    assert_eq!(m.touching_fans().unwrap().len(), 1);
}

#[test]
fn a_scene_without_the_touching_point_fixed_is_told_to_fix_it() {
    // The mesher alone (no scene file to find corners) cannot mesh the touching squares
    // without a node at the corner: the error says so instead of advising a smaller h0.
    let mut scene = file(corner_squares(), 0.1).to_scene().unwrap();
    scene.fixed.retain(|p| *p != DVec2::new(1.0, 1.0));
    match Mesher::new(scene).and_then(|mut m| m.run()) {
        Err(e @ MeshError::TouchingNotFixed { .. }) => {
            let text = e.to_string();
            assert!(text.contains("fixed point"), "{text}");
            assert!(!text.contains("smaller h0"), "{text}");
        }
        Err(e @ MeshError::Pinched { .. }) => {
            // A node near the corner pinched: the advice names the fixed point too.
            let text = e.to_string();
            assert!(text.contains("make that point a fixed point"), "{text}");
        }
        Err(e) => panic!("{e}"),
        Ok(r) => {
            // Or it found a mesh bridging nothing: then it is valid.
            r.mesh.validate().unwrap();
        }
    }
}

/// The two squares of [`corner_squares`] as four triangles, pinched at (1, 1).
fn pinched_mesh() -> Mesh {
    let p = [
        [0.0, 0.0],
        [1.0, 0.0],
        [1.0, 1.0],
        [0.0, 1.0],
        [2.0, 1.0],
        [2.0, 2.0],
        [1.0, 2.0],
    ]
    .map(DVec2::from)
    .to_vec();
    Mesh::from_triangles(p, vec![[0, 1, 2], [0, 2, 3], [2, 4, 5], [2, 5, 6]], 0)
}

#[test]
fn validate_on_accepts_a_touching_node_only_where_the_geometry_touches() {
    let m = pinched_mesh();
    // The topology alone: two fans at node 2, V - E + F with node 2 counted twice.
    m.validate().unwrap();
    let fans = m.touching_fans().unwrap();
    assert_eq!(fans.len(), 1);
    assert_eq!(fans[0].node, 2);
    assert_eq!(fans[0].fans.iter().map(|f| f.triangles).sum::<usize>(), 4);
    assert_eq!(m.boundary_loops(), 2);
    m.validate_on(&corner_squares(), &[], false).unwrap();
    // The same mesh on a domain that also holds a thin wedge from (1, 1) into the gap between
    // the squares: the domain does not touch itself there, the mesh pinches it.
    let wedge = Shape::Union(vec![
        corner_squares(),
        polygon(&[[1.0, 1.0], [1.2, 0.7], [1.3, 0.8]]),
    ]);
    let e = m.validate_on(&wedge, &[], false).unwrap_err().to_string();
    assert!(e.contains("does not"), "{e}");
    // A node whose triangles do not split into fans between its boundary edges (here a
    // closed ring of six more triangles about it, on nodes of their own) is refused by
    // `validate`.
    let mut bad = pinched_mesh();
    for k in 0..6 {
        let a = std::f64::consts::TAU * k as f64 / 6.0;
        bad.points
            .push(DVec2::new(1.0, 1.0) + 0.1 * DVec2::from_angle(a));
    }
    for k in 0..6u32 {
        bad.triangles.push([2, 7 + k, 7 + (k + 1) % 6]);
    }
    bad.rebuild_topology();
    let e = bad.validate().unwrap_err().to_string();
    assert!(e.contains("in no fan"), "{e}");
}

#[test]
fn a_thin_neck_is_a_pinch_that_a_smaller_h0_cures() {
    // Two 0.2-squares joined by a channel 0.02 wide: at h0 = 0.05 the mesh cannot follow the
    // channel; whatever it says then, it never claims the domain touches itself, and at
    // h0 = 0.005 (the advice of a pinch) it meshes the channel too.
    let neck = Shape::Union(vec![
        rect([0.0, 0.0], [0.2, 0.2]),
        rect([0.2, 0.09], [0.3, 0.11]),
        rect([0.3, 0.0], [0.5, 0.2]),
    ]);
    let bbox = BBox {
        min: [-0.01, -0.01],
        max: [0.51, 0.21],
    };
    let coarse = SceneFile::new(neck.clone(), 0.05, bbox);
    let scene = coarse.to_scene().unwrap();
    match Mesher::new(scene.clone()).and_then(|mut m| m.run()) {
        Ok(r) => r
            .mesh
            .validate_on(&*scene.geometry, &scene.fixed, false)
            .unwrap(),
        Err(e) => {
            let text = e.to_string();
            assert!(!matches!(e, MeshError::TouchingNotFixed { .. }), "{text}");
            assert!(text.contains("smaller h0"), "{text}");
        }
    }
    let fine = SceneFile::new(neck, 0.005, bbox);
    let (m, _, _) = mesh(&fine, Schedule::Multilevel);
    assert!(m.touching_fans().unwrap().is_empty());
    assert_eq!(m.components(), 1);
    let a: f64 = m.areas().iter().sum();
    let exact = 2.0 * 0.04 + 0.1 * 0.02;
    assert!((a - exact).abs() < 1e-12, "area {a}, exact {exact}");
}

#[test]
fn a_polygon_touching_its_own_side_passes_the_check_and_a_crossing_one_does_not() {
    notch_polygon().check().unwrap();
    // The tip pushed through the bottom side: the polygon crosses itself.
    let crossing = polygon(&[
        [0.0, 0.0],
        [2.0, 0.0],
        [2.0, 1.0],
        [1.2, 1.0],
        [1.0, -0.1],
        [0.8, 1.0],
        [0.0, 1.0],
    ]);
    assert!(crossing.check().is_err());
    // A vertex on a vertex (not inside a side) stays refused, and so does a tip that touches
    // the side and goes on along it.
    let along = polygon(&[
        [0.0, 0.0],
        [2.0, 0.0],
        [2.0, 1.0],
        [1.2, 1.0],
        [1.0, 0.0],
        [0.9, 0.0],
        [0.8, 1.0],
        [0.0, 1.0],
    ]);
    assert!(along.check().is_err());
    // The distance function sees two sectors inside at the tip.
    let d = notch_polygon();
    let tip = DVec2::new(1.0, 0.0);
    assert!(d.distance(tip).abs() < 1e-15);
    assert!(
        d.distance(tip + DVec2::new(0.0, 0.01)) > 0.0,
        "the notch is outside"
    );
    assert!(d.distance(tip + DVec2::new(0.1, 0.01)) < 0.0);
    assert!(d.distance(tip + DVec2::new(-0.1, 0.01)) < 0.0);
}
