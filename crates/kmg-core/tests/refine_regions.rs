//! Refinement and 6-node triangles of meshes with regions: a circular inclusion (radius 1/2)
//! in the square [-1, 1]², meshed conforming by the mesher, refined with and without a
//! projector onto the circle. Checked against the circle itself: the interface nodes'
//! radius, each region's area against the exact π/4 and 4 − π/4 (less the chord segments),
//! the children's orientation, and `validate` (which checks conformity).

use std::f64::consts::PI;

use kmg_core::scene_file;
use kmg_core::{DVec2, Mesh, Mesher, Parallelism, refine, refine_on, to_quadratic_on};

const SCENE: &str = r#"(
    geometry: Named(name: "outer", shape: Rectangle(min: (-1, -1), max: (1, 1))),
    regions: [
        (name: "inclusion", shape: Named(name: "interface", shape: Circle(center: (0, 0), radius: 0.5))),
    ],
    background: "matrix",
    h0: 0.2,
    bbox: (min: (-1, -1), max: (1, 1)),
)"#;

fn meshed() -> (Mesh, kmg_core::Scene) {
    let scene = scene_file::parse(SCENE).unwrap().to_scene().unwrap();
    let r = Mesher::new(scene.clone()).unwrap().run().unwrap();
    r.mesh.validate().unwrap();
    (r.mesh, scene)
}

fn on_circle(tag: u32, p: DVec2, interface: u32) -> Option<DVec2> {
    (tag == interface).then(|| p * (0.5 / p.length()))
}

fn inclusion_area(m: &Mesh) -> f64 {
    let inc = m
        .region_names
        .iter()
        .position(|n| n == "inclusion")
        .unwrap() as u32;
    m.areas()
        .iter()
        .enumerate()
        .filter(|&(t, _)| m.region_of(t) == inc)
        .map(|(_, a)| a)
        .sum()
}

/// The area the chords of the interface cut off the disc: sum of the circular segments.
fn chord_loss(m: &Mesh, interface: u32) -> f64 {
    m.inner_edges
        .iter()
        .filter(|e| e.tag == interface)
        .map(|e| {
            let [a, b] = e.nodes.map(|v| m.points[v as usize]);
            let theta = 2.0 * ((a - b).length() / 2.0 / 0.5).asin();
            0.125 * (theta - theta.sin())
        })
        .sum()
}

#[test]
fn refinement_splits_the_interface_and_with_a_projector_keeps_it_on_the_circle() {
    let (m, scene) = meshed();
    let interface = m.tag_names.iter().position(|n| n == "interface").unwrap() as u32;
    let n_inner = m.inner_edges.len();
    assert!(n_inner > 10);
    let proj = move |tag: u32, p: DVec2| on_circle(tag, p, interface);
    let mut prev_err = f64::INFINITY;
    for levels in 1..=2 {
        let r = refine_on(&m, &*scene.geometry, &proj, levels, Parallelism::Sequential);
        r.validate()
            .unwrap_or_else(|e| panic!("level {levels}: {e}"));
        assert_eq!(r.inner_edges.len(), n_inner << levels);
        // Every interface node on the circle.
        for e in &r.inner_edges {
            for v in e.nodes {
                let d = (r.points[v as usize].length() - 0.5).abs();
                assert!(d < 1e-10, "level {levels}: node {v} off the circle by {d}");
            }
        }
        // The inclusion: the disc less the chord segments, exactly.
        let a = inclusion_area(&r);
        let loss = chord_loss(&r, interface);
        assert!(
            (a + loss - PI / 4.0).abs() < 1e-12,
            "level {levels}: {a} + {loss}"
        );
        let err = PI / 4.0 - a;
        assert!(
            err < prev_err / 3.5,
            "level {levels}: area error {err} after {prev_err}"
        );
        prev_err = err;
        // Each region's triangles on their side of the circle.
        let inc = r
            .region_names
            .iter()
            .position(|n| n == "inclusion")
            .unwrap() as u32;
        for (t, tri) in r.triangles.iter().enumerate() {
            let c = tri.iter().map(|&v| r.points[v as usize]).sum::<DVec2>() / 3.0;
            assert_eq!(r.region_of(t) == inc, c.length() < 0.5, "triangle {t}");
        }
    }
}

#[test]
fn children_of_an_inner_edge_keep_its_orientation_tag_and_sides() {
    let (m, scene) = meshed();
    let r = refine(&m, &*scene.geometry, 1, Parallelism::Sequential);
    r.validate().unwrap();
    let n = m.points.len();
    for e in &m.inner_edges {
        let [a, b] = e.nodes;
        let mid = r
            .inner_edges
            .iter()
            .find(|c| c.nodes[0] == a && c.nodes[1] as usize >= n)
            .unwrap()
            .nodes[1];
        let second = r.inner_edges.iter().find(|c| c.nodes == [mid, b]).unwrap();
        assert_eq!(
            (second.tag, second.left, second.right),
            (e.tag, e.left, e.right)
        );
        // Without a projector the shared node is the chord's midpoint.
        let (pa, pb) = (m.points[a as usize], m.points[b as usize]);
        assert_eq!(r.points[mid as usize], (pa + pb) * 0.5);
    }
}

#[test]
fn six_node_triangles_are_curved_on_the_interface_with_a_projector() {
    let (m, scene) = meshed();
    let interface = m.tag_names.iter().position(|n| n == "interface").unwrap() as u32;
    let proj = move |tag: u32, p: DVec2| on_circle(tag, p, interface);
    let q = to_quadratic_on(&m, &*scene.geometry, true, Some(&proj));
    q.validate().unwrap();
    let em = q.edge_midpoints.as_ref().unwrap();
    for e in &q.inner_edges {
        let [a, b] = e.nodes;
        let k = q.edges.binary_search(&[a.min(b), a.max(b)]).unwrap();
        let d = (q.points[em[k] as usize].length() - 0.5).abs();
        assert!(d < 1e-12, "midpoint of {a}–{b} off the circle by {d}");
    }
    let straight = to_quadratic_on(&m, &*scene.geometry, true, None);
    let e = q.inner_edges[0];
    let k = q
        .edges
        .binary_search(&[e.nodes[0].min(e.nodes[1]), e.nodes[0].max(e.nodes[1])])
        .unwrap();
    let em2 = straight.edge_midpoints.as_ref().unwrap();
    assert!((straight.points[em2[k] as usize].length() - 0.5).abs() > 1e-4);
}
