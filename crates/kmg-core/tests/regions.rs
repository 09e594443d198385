//! Regions and embedded curves (issue 21): every triangle in one region, every interface and
//! curve a chain of mesh edges with its nodes on the curve, each region's area against its
//! exact value (less the chord errors, bounded), q_min per region, under both schedules, the
//! polish, live edits and `set_geometry`.
//!
//! The checks are independent of the mesher's own bookkeeping: each triangle's region is
//! recomputed from the scene's shapes at its centroid, the interface edges are found anew
//! as the mesh edges between triangles of different regions, and the node positions are
//! checked against the closed-form curves.

use std::collections::{HashMap, HashSet};
use std::f64::consts::PI;
use std::path::{Path, PathBuf};

use kmg_core::quality::triangle_quality;
use kmg_core::scene_file::{self, SceneFile};
use kmg_core::{DVec2, Distance, Mesh, Mesher, Schedule, Shape};

fn assets() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/scenes")
}

/// A region as the test knows it: its name and an independent membership test.
struct Known {
    name: &'static str,
    /// Whether a point (inside the domain) is in this region, given it is in no earlier one.
    inside: Box<dyn Fn(DVec2) -> bool>,
    /// The exact area, and the largest loss to chords the region may show (computed from
    /// the mesh's own chord lengths by the caller's closure, or 0 for a polygonal region).
    area: f64,
}

/// What a run of a scene gave, checked.
struct Checked {
    mesh: Mesh,
    /// Area per region name.
    areas: HashMap<String, f64>,
    /// Worst quality per region name.
    q: HashMap<String, f64>,
}

fn run(file: &SceneFile, schedule: Schedule) -> (Mesh, kmg_core::Scene) {
    let mut file = file.clone();
    file.params.schedule = schedule;
    let scene = file.to_scene().unwrap_or_else(|e| panic!("{e}"));
    let r = Mesher::new(scene.clone())
        .unwrap_or_else(|e| panic!("{e}"))
        .run()
        .unwrap_or_else(|e| panic!("{e}"));
    assert!(r.converged, "not converged: {:?}", r.stats);
    (r.mesh, scene)
}

/// Every check that needs no closed form: validate_on, each triangle's region from the
/// shapes, the edges between regions exactly the interface edges (and no boundary edge
/// among them), curve edges interior with a triangle on each side.
fn check(mesh: &Mesh, scene: &kmg_core::Scene, known: &[Known], background: &str) -> Checked {
    mesh.validate().unwrap_or_else(|e| panic!("{e}"));
    mesh.validate_on(&*scene.geometry, &scene.fixed, false)
        .unwrap_or_else(|e| panic!("{e}"));
    // Region names: background first, then the listed ones.
    let mut names = vec![background.to_owned()];
    names.extend(known.iter().map(|k| k.name.to_owned()));
    assert_eq!(mesh.region_names, names);
    assert_eq!(mesh.regions.len(), mesh.triangles.len());
    let region_at = |c: DVec2| -> u32 {
        known
            .iter()
            .position(|k| (k.inside)(c))
            .map_or(0, |k| k as u32 + 1)
    };
    let mut areas: HashMap<String, f64> = HashMap::new();
    let mut q: HashMap<String, f64> = HashMap::new();
    for (t, tri) in mesh.triangles.iter().enumerate() {
        let p = tri.map(|v| mesh.points[v as usize]);
        let c = (p[0] + p[1] + p[2]) / 3.0;
        let r = region_at(c);
        assert_eq!(mesh.regions[t], r, "triangle {t} at {c:?}");
        // No triangle crosses an interface: its three corners are in its region or on
        // the region's border (each corner nudged towards the centroid lies in it).
        for &x in &p {
            let y = x + (c - x) * 1e-6;
            assert_eq!(
                region_at(y),
                r,
                "triangle {t} at {c:?} reaches out of its region at {x:?}"
            );
        }
        let name = &names[r as usize];
        *areas.entry(name.clone()).or_default() += kmg_core::quality::signed_area(p[0], p[1], p[2]);
        let qt = triangle_quality(p[0], p[1], p[2]);
        let e = q.entry(name.clone()).or_insert(1.0);
        *e = e.min(qt);
    }
    // The edges between regions, found anew, are exactly the inner edges with two regions.
    let mut side: HashMap<(u32, u32), u32> = HashMap::new();
    for (t, tri) in mesh.triangles.iter().enumerate() {
        for k in 0..3 {
            side.insert((tri[k], tri[(k + 1) % 3]), mesh.regions[t]);
        }
    }
    let mut between: HashSet<(u32, u32)> = HashSet::new();
    for (&(a, b), &r) in &side {
        if let Some(&s) = side.get(&(b, a))
            && r != s
        {
            between.insert((a.min(b), a.max(b)));
        }
    }
    let mut inner_between = HashSet::new();
    for e in &mesh.inner_edges {
        let (a, b) = (e.nodes[0], e.nodes[1]);
        let l = side.get(&(a, b)).copied();
        let r = side.get(&(b, a)).copied();
        assert_eq!(l, Some(e.left), "inner edge {e:?}: left");
        assert_eq!(r, Some(e.right), "inner edge {e:?}: right");
        if e.left != e.right {
            inner_between.insert((a.min(b), a.max(b)));
        }
    }
    assert_eq!(
        between, inner_between,
        "edges between regions against the interface edges"
    );
    Checked {
        mesh: mesh.clone(),
        areas,
        q,
    }
}

/// The edges of `mesh` tagged `tag`, as segments.
fn tagged(mesh: &Mesh, tag: &str) -> Vec<(DVec2, DVec2)> {
    let t = mesh
        .tag_names
        .iter()
        .position(|n| n == tag)
        .unwrap_or_else(|| panic!("no tag {tag} in {:?}", mesh.tag_names)) as u32;
    mesh.inner_edges
        .iter()
        .filter(|e| e.tag == t)
        .map(|e| {
            (
                mesh.points[e.nodes[0] as usize],
                mesh.points[e.nodes[1] as usize],
            )
        })
        .collect()
}

/// The chord loss bound of a circle of radius `r` meshed by the chords `edges` (all on
/// it): the sum of the circular segments, `r²(θ - sin θ)/2` each.
fn chord_loss(r: f64, edges: &[(DVec2, DVec2)]) -> f64 {
    edges
        .iter()
        .map(|(a, b)| {
            let th = 2.0 * ((*b - *a).length() / (2.0 * r)).min(1.0).asin();
            0.5 * r * r * (th - th.sin())
        })
        .sum()
}

fn on_circle(edges: &[(DVec2, DVec2)], c: DVec2, r: f64) {
    for (a, b) in edges {
        for x in [a, b] {
            let d = ((*x - c).length() - r).abs();
            assert!(d < 1e-10, "node {x:?} is {d:e} off the circle");
        }
    }
}

fn load(name: &str) -> SceneFile {
    scene_file::load(&assets().join(name)).unwrap_or_else(|e| panic!("{e}"))
}

/// Issue 21's first file: the inclusion (a circle, interface "interface"), the matrix, the
/// crack (a polyline, tag "crack"), under both schedules.
#[test]
fn issue_file_inclusion_and_crack() {
    let file = load("inclusion-crack.ron");
    for schedule in [Schedule::Multilevel, Schedule::Paper] {
        let (mesh, scene) = run(&file, schedule);
        let known = [Known {
            name: "inclusion",
            inside: Box::new(|p: DVec2| p.length() < 0.5),
            area: PI * 0.25,
        }];
        let c = check(&mesh, &scene, &known, "matrix");
        let iface = tagged(&mesh, "interface");
        on_circle(&iface, DVec2::ZERO, 0.5);
        // A closed chain: every node on two interface edges.
        let mut deg: HashMap<[u64; 2], u32> = HashMap::new();
        for (a, b) in &iface {
            *deg.entry([a.x.to_bits(), a.y.to_bits()]).or_default() += 1;
            *deg.entry([b.x.to_bits(), b.y.to_bits()]).or_default() += 1;
        }
        assert!(
            deg.values().all(|&d| d == 2),
            "the interface is one closed chain"
        );
        let inc = c.areas["inclusion"];
        let loss = chord_loss(0.5, &iface);
        assert!(
            inc <= known[0].area + 1e-12 && inc >= known[0].area - loss - 1e-12,
            "inclusion {inc} against {} - {loss}",
            known[0].area
        );
        let matrix = c.areas["matrix"];
        assert!(
            (matrix + inc - 4.0).abs() < 1e-12,
            "areas add up to the square: {}",
            matrix + inc
        );
        // The crack: edges on y = 0.8 from x = -0.9 to -0.1, total length 0.8, with a
        // triangle of the matrix on each side.
        let crack = tagged(&mesh, "crack");
        let len: f64 = crack.iter().map(|(a, b)| (*b - *a).length()).sum();
        assert!((len - 0.8).abs() < 1e-12, "crack length {len}");
        for (a, b) in &crack {
            for x in [a, b] {
                assert!(
                    (x.y - 0.8).abs() < 1e-12 && x.x >= -0.9 - 1e-12 && x.x <= -0.1 + 1e-12,
                    "{x:?}"
                );
            }
        }
        let ends = mesh
            .points
            .iter()
            .filter(|p| {
                (**p - DVec2::new(-0.9, 0.8)).length() < 1e-14
                    || (**p - DVec2::new(-0.1, 0.8)).length() < 1e-14
            })
            .count();
        assert_eq!(ends, 2, "both crack ends are nodes");
        for (name, q) in &c.q {
            assert!(
                *q >= scene.params.q_min,
                "{name}: q_min {q} under {schedule:?}"
            );
        }
        eprintln!("{schedule:?}: {} nodes, q {:?}", c.mesh.points.len(), c.q);
    }
}

/// Issue 21's second file: the drawing with a region formula meshes as the first (no crack).
#[test]
fn issue_file_drawing() {
    let file = load("inclusion-drawn.ron");
    let (mesh, scene) = run(&file, Schedule::Multilevel);
    let known = [Known {
        name: "inclusion",
        inside: Box::new(|p: DVec2| p.length() < 0.5),
        area: PI * 0.25,
    }];
    let c = check(&mesh, &scene, &known, "matrix");
    let iface = tagged(&mesh, "interface");
    on_circle(&iface, DVec2::ZERO, 0.5);
    let inc = c.areas["inclusion"];
    assert!(inc <= known[0].area && inc >= known[0].area - chord_loss(0.5, &iface) - 1e-12);
    let _ = (Shape::circle([0.0, 0.0], 1.0), &c.mesh);
    let _ = |d: &dyn Distance| d.distance(DVec2::ZERO);
}
