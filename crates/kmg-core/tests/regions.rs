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
use kmg_core::{DVec2, Mesh, Mesher, Schedule};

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
    scene_file::load(assets().join(name)).unwrap_or_else(|e| panic!("{e}"))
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
    assert_eq!(c.mesh.region_names, ["matrix", "inclusion"]);
    mesh.validate_regions_on(scene.regions.as_deref().unwrap())
        .unwrap();
}

fn parse(text: &str) -> SceneFile {
    scene_file::parse(text).unwrap_or_else(|e| panic!("{e}"))
}

/// Whether `x` is a node of `mesh` (to 1e-12).
fn is_node(mesh: &Mesh, x: DVec2) -> bool {
    mesh.points.iter().any(|p| (*p - x).length() < 1e-12)
}

fn q_ok(c: &Checked, q_min: f64) {
    for (name, q) in &c.q {
        assert!(*q >= q_min, "{name}: q {q} below {q_min}");
    }
}

/// Two squares side by side, touching along x = 0: polygonal, so the areas are exact; the
/// shared side is one interface "left|right", the others "left|matrix", "right|matrix".
#[test]
fn touching_inclusions() {
    let file = parse(
        "(geometry: Rectangle(min: (-1, -1), max: (1, 1)), h0: 0.08, bbox: (min: (-1, -1), max: (1, 1)),
          regions: [(name: \"left\", shape: Rectangle(min: (-0.5, -0.5), max: (0, 0.5))),
                    (name: \"right\", shape: Rectangle(min: (0, -0.5), max: (0.5, 0.5)))],
          background: \"matrix\")",
    );
    for schedule in [Schedule::Multilevel, Schedule::Paper] {
        let (mesh, scene) = run(&file, schedule);
        let known = [
            Known {
                name: "left",
                inside: Box::new(|p: DVec2| p.x > -0.5 && p.x < 0.0 && p.y.abs() < 0.5),
                area: 0.5,
            },
            Known {
                name: "right",
                inside: Box::new(|p: DVec2| p.x > 0.0 && p.x < 0.5 && p.y.abs() < 0.5),
                area: 0.5,
            },
        ];
        let c = check(&mesh, &scene, &known, "matrix");
        for k in &known {
            assert!(
                (c.areas[k.name] - k.area).abs() < 1e-12,
                "{}: {}",
                k.name,
                c.areas[k.name]
            );
        }
        let shared = tagged(&mesh, "left|right");
        let len: f64 = shared.iter().map(|(a, b)| (*b - *a).length()).sum();
        assert!((len - 1.0).abs() < 1e-12, "shared side {len}");
        assert!(
            shared
                .iter()
                .all(|(a, b)| a.x.abs() < 1e-15 && b.x.abs() < 1e-15)
        );
        // The corners where three regions meet are nodes.
        for y in [-0.5, 0.5] {
            assert!(is_node(&mesh, DVec2::new(0.0, y)), "triple point (0, {y})");
        }
        q_ok(&c, scene.params.q_min);
        mesh.validate_regions_on(scene.regions.as_deref().unwrap())
            .unwrap();
    }
}

/// A bottom layer touching three sides of the outer boundary, and a disc cut by the right
/// side: the interface ends on the boundary are nodes; the layer's area is exact.
#[test]
fn regions_touching_the_outer_boundary() {
    let file = parse(
        "(geometry: Rectangle(min: (-1, -1), max: (1, 1)), h0: 0.07, bbox: (min: (-1, -1), max: (1, 1)),
          regions: [(name: \"layer\", shape: Named(name: \"top of layer\", shape: HalfPlane(point: (0, -0.3), normal: (0, 1)))),
                    (name: \"cap\", shape: Circle(center: (1, 0.3), radius: 0.4))])",
    );
    let (mesh, scene) = run(&file, Schedule::Multilevel);
    let known = [
        Known {
            name: "layer",
            inside: Box::new(|p: DVec2| p.y < -0.3),
            area: 1.4,
        },
        Known {
            name: "cap",
            inside: Box::new(|p: DVec2| (p - DVec2::new(1.0, 0.3)).length() < 0.4),
            area: PI * 0.16 / 2.0,
        },
    ];
    let c = check(&mesh, &scene, &known, "domain");
    assert!(
        (c.areas["layer"] - 1.4).abs() < 1e-12,
        "{}",
        c.areas["layer"]
    );
    let arc = tagged(&mesh, "cap|domain");
    on_circle(&arc, DVec2::new(1.0, 0.3), 0.4);
    let cap = c.areas["cap"];
    assert!(
        cap <= known[1].area + 1e-12 && cap >= known[1].area - chord_loss(0.4, &arc) - 1e-12,
        "cap {cap}"
    );
    for x in [
        DVec2::new(-1.0, -0.3),
        DVec2::new(1.0, -0.3),
        DVec2::new(1.0, -0.1),
        DVec2::new(1.0, 0.7),
    ] {
        assert!(
            is_node(&mesh, x),
            "{x:?} where an interface meets the boundary"
        );
    }
    let top = tagged(&mesh, "top of layer");
    let len: f64 = top.iter().map(|(a, b)| (*b - *a).length()).sum();
    assert!((len - 2.0).abs() < 1e-12, "the layer's top {len}");
    q_ok(&c, scene.params.q_min);
    mesh.validate_regions_on(scene.regions.as_deref().unwrap())
        .unwrap();
}

/// Nested discs: the core first, the ring is its disc minus the core.
#[test]
fn nested_regions() {
    let file = parse(
        "(geometry: Circle(center: (0, 0), radius: 1), h0: 0.06, bbox: (min: (-1, -1), max: (1, 1)),
          regions: [(name: \"core\", shape: Named(name: \"inner\", shape: Circle(center: (0.1, 0), radius: 0.3))),
                    (name: \"ring\", shape: Named(name: \"outer\", shape: Circle(center: (0, 0), radius: 0.65)))],
          background: \"shell\")",
    );
    let (mesh, scene) = run(&file, Schedule::Multilevel);
    let known = [
        Known {
            name: "core",
            inside: Box::new(|p: DVec2| (p - DVec2::new(0.1, 0.0)).length() < 0.3),
            area: PI * 0.09,
        },
        Known {
            name: "ring",
            inside: Box::new(|p: DVec2| p.length() < 0.65),
            area: PI * (0.4225 - 0.09),
        },
    ];
    let c = check(&mesh, &scene, &known, "shell");
    let (inner, outer) = (tagged(&mesh, "inner"), tagged(&mesh, "outer"));
    on_circle(&inner, DVec2::new(0.1, 0.0), 0.3);
    on_circle(&outer, DVec2::ZERO, 0.65);
    let (li, lo) = (chord_loss(0.3, &inner), chord_loss(0.65, &outer));
    let core = c.areas["core"];
    assert!(
        core <= PI * 0.09 + 1e-12 && core >= PI * 0.09 - li - 1e-12,
        "core {core}"
    );
    let ring = c.areas["ring"];
    // The ring loses the outer chords and gains the inner ones.
    let exact = PI * (0.4225 - 0.09);
    assert!(
        ring >= exact - lo - 1e-12 && ring <= exact + li + 1e-12,
        "ring {ring}"
    );
    // Every triangle beside the inner circle: core on one side, ring on the other.
    let names = &mesh.region_names;
    for e in &mesh.inner_edges {
        let pair = (
            names[e.left as usize].as_str(),
            names[e.right as usize].as_str(),
        );
        assert!(
            matches!(
                pair,
                ("core", "ring") | ("ring", "core") | ("ring", "shell") | ("shell", "ring")
            ),
            "{pair:?}"
        );
    }
    q_ok(&c, scene.params.q_min);
}

/// A disc over a half-plane: three regions meet at (±0.5, 0), which are nodes.
#[test]
fn triple_junction() {
    let file = parse(
        "(geometry: Rectangle(min: (-1, -1), max: (1, 1)), h0: 0.07, bbox: (min: (-1, -1), max: (1, 1)),
          regions: [(name: \"disc\", shape: Circle(center: (0, 0), radius: 0.5)),
                    (name: \"lower\", shape: HalfPlane(point: (0, 0), normal: (0, 1)))],
          background: \"upper\")",
    );
    for schedule in [Schedule::Multilevel, Schedule::Paper] {
        let (mesh, scene) = run(&file, schedule);
        let known = [
            Known {
                name: "disc",
                inside: Box::new(|p: DVec2| p.length() < 0.5),
                area: PI / 4.0,
            },
            Known {
                name: "lower",
                inside: Box::new(|p: DVec2| p.y < 0.0),
                area: 2.0 - PI / 8.0,
            },
        ];
        let c = check(&mesh, &scene, &known, "upper");
        for x in [
            DVec2::new(-0.5, 0.0),
            DVec2::new(0.5, 0.0),
            DVec2::new(-1.0, 0.0),
            DVec2::new(1.0, 0.0),
        ] {
            assert!(is_node(&mesh, x), "{x:?}");
        }
        let total: f64 = c.areas.values().sum();
        assert!((total - 4.0).abs() < 1e-12);
        // The flat interfaces are exact: lower + the disc's lower half = 2 - the lower chords.
        let lower_line: f64 = tagged(&mesh, "lower|upper")
            .iter()
            .map(|(a, b)| (*b - *a).length())
            .sum();
        assert!(
            (lower_line - 1.0).abs() < 1e-12,
            "the two stretches of y = 0 outside the disc: {lower_line}"
        );
        q_ok(&c, scene.params.q_min);
        mesh.validate_regions_on(scene.regions.as_deref().unwrap())
            .unwrap();
    }
}

/// A curve crossing the inclusion's interface twice, and one from the matrix ending at the
/// inclusion's centre: the crossings and ends are nodes, the curves are chains of their
/// exact lengths, with a region on each side that matches.
#[test]
fn curves_crossing_an_interface_and_ending_inside() {
    let file = parse(
        "(geometry: Rectangle(min: (-1, -1), max: (1, 1)), h0: 0.06, bbox: (min: (-1, -1), max: (1, 1)),
          regions: [(name: \"inclusion\", shape: Circle(center: (0, 0), radius: 0.5))],
          background: \"matrix\",
          curves: [(name: \"line\", shape: Polyline(points: [(-0.9, -0.2), (0.9, -0.2)])),
                   (name: \"probe\", shape: Polyline(points: [(0.3, 0.9), (0.3, 0.6), (0, 0)])),
                   (name: \"arc\", shape: Arc(center: (0, 0), radius: 0.75, start: 0.5, end: 2.5))])",
    );
    for schedule in [Schedule::Multilevel, Schedule::Paper] {
        let (mesh, scene) = run(&file, schedule);
        let known = [Known {
            name: "inclusion",
            inside: Box::new(|p: DVec2| p.length() < 0.5),
            area: PI / 4.0,
        }];
        let c = check(&mesh, &scene, &known, "matrix");
        let line = tagged(&mesh, "line");
        let len: f64 = line.iter().map(|(a, b)| (*b - *a).length()).sum();
        assert!((len - 1.8).abs() < 1e-12, "line {len}");
        let xc = (0.25f64 - 0.04).sqrt();
        for x in [
            DVec2::new(-xc, -0.2),
            DVec2::new(xc, -0.2),
            DVec2::new(0.0, 0.0),
            DVec2::new(0.3, 0.9),
            DVec2::new(0.3, 0.6),
        ] {
            assert!(
                mesh.points.iter().any(|p| (*p - x).length() < 1e-9),
                "{x:?} is a node"
            );
        }
        let probe = tagged(&mesh, "probe");
        let len: f64 = probe.iter().map(|(a, b)| (*b - *a).length()).sum();
        assert!((len - (0.3 + 0.45f64.sqrt())).abs() < 1e-12, "probe {len}");
        let arc = tagged(&mesh, "arc");
        on_circle(&arc, DVec2::ZERO, 0.75);
        // Curves inside one region have that region on both sides; the line's part in the
        // inclusion has it on both sides.
        for e in &mesh.inner_edges {
            let tag = &mesh.tag_names[e.tag as usize];
            if tag == "line" || tag == "probe" || tag == "arc" {
                assert_eq!(e.left, e.right, "{tag} {e:?}");
            }
        }
        let inc = c.areas["inclusion"];
        let iface = tagged(&mesh, "inclusion|matrix");
        on_circle(&iface, DVec2::ZERO, 0.5);
        assert!(inc <= PI / 4.0 + 1e-12 && inc >= PI / 4.0 - chord_loss(0.5, &iface) - 1e-12);
        q_ok(&c, scene.params.q_min);
        mesh.validate_regions_on(scene.regions.as_deref().unwrap())
            .unwrap();
    }
}

/// The 3 × 3 fibre cell: nine fibres (one region, a union of circles) in a unit cell.
fn fibre_cell(h0: f64) -> SceneFile {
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
    parse(&format!(
        "(geometry: Rectangle(min: (0, 0), max: (1, 1)), h0: {h0}, bbox: (min: (0, 0), max: (1, 1)),
          regions: [(name: \"fibre\", shape: Named(name: \"fibre surface\", shape: Union([{}])))],
          background: \"matrix\")",
        circles.join(", ")
    ))
}

#[test]
fn fibre_cell_three_by_three() {
    let file = fibre_cell(0.025);
    let (mesh, scene) = run(&file, Schedule::Multilevel);
    let centres: Vec<DVec2> = (0..9)
        .map(|k| DVec2::new(((k % 3) as f64 + 0.5) / 3.0, ((k / 3) as f64 + 0.5) / 3.0))
        .collect();
    let cc = centres.clone();
    let known = [Known {
        name: "fibre",
        inside: Box::new(move |p: DVec2| cc.iter().any(|c| (p - *c).length() < 0.12)),
        area: 9.0 * PI * 0.0144,
    }];
    let c = check(&mesh, &scene, &known, "matrix");
    let surf = tagged(&mesh, "fibre surface");
    let mut loss = 0.0;
    for ctr in &centres {
        let mine: Vec<(DVec2, DVec2)> = surf
            .iter()
            .copied()
            .filter(|(a, _)| (*a - *ctr).length() < 0.2)
            .collect();
        on_circle(&mine, *ctr, 0.12);
        loss += chord_loss(0.12, &mine);
        assert!(mine.len() >= 20, "a fibre of {} edges", mine.len());
    }
    let f = c.areas["fibre"];
    assert!(
        f <= known[0].area + 1e-12 && f >= known[0].area - loss - 1e-12,
        "fibres {f} against {} - {loss}",
        known[0].area
    );
    assert!((f + c.areas["matrix"] - 1.0).abs() < 1e-12);
    q_ok(&c, scene.params.q_min);
    mesh.validate_regions_on(scene.regions.as_deref().unwrap())
        .unwrap();
}

/// A region's own h and q_min: the inclusion's edges are about half the matrix's, and its
/// triangles keep q >= 0.7.
#[test]
fn region_h_and_q_min() {
    let file = parse(
        "(geometry: Rectangle(min: (-1, -1), max: (1, 1)), h0: 0.1, bbox: (min: (-1, -1), max: (1, 1)),
          regions: [(name: \"fine\", shape: Circle(center: (0, 0), radius: 0.5), h: 0.05, q_min: 0.7)])",
    );
    let (mesh, scene) = run(&file, Schedule::Multilevel);
    let known = [Known {
        name: "fine",
        inside: Box::new(|p: DVec2| p.length() < 0.5),
        area: PI / 4.0,
    }];
    let c = check(&mesh, &scene, &known, "domain");
    assert!(c.q["fine"] >= 0.7, "{}", c.q["fine"]);
    let mean_edge = |r: u32| {
        let (mut s, mut n) = (0.0, 0);
        for (t, tri) in mesh.triangles.iter().enumerate() {
            if mesh.regions[t] == r {
                for k in 0..3 {
                    s += (mesh.points[tri[k] as usize] - mesh.points[tri[(k + 1) % 3] as usize])
                        .length();
                    n += 1;
                }
            }
        }
        s / n as f64
    };
    let (fine, coarse) = (mean_edge(1), mean_edge(0));
    assert!(
        fine < 0.7 * coarse && fine > 0.035 && fine < 0.07,
        "fine {fine}, coarse {coarse}"
    );
}

/// The inclusion dragged by set_geometry while the mesher runs: after each move the mesh
/// conforms to the new interface (and only to it).
#[test]
fn inclusion_dragged_by_set_geometry() {
    let at = |x: f64| {
        parse(&format!(
            "(geometry: Rectangle(min: (-1, -1), max: (1, 1)), h0: 0.08, bbox: (min: (-1, -1), max: (1, 1)),
              regions: [(name: \"inclusion\", shape: Circle(center: ({x}, 0.1), radius: 0.35))],
              background: \"matrix\")"
        ))
        .to_scene()
        .unwrap()
    };
    let mut m = Mesher::new(at(-0.3)).unwrap();
    for _ in 0..40 {
        m.step().unwrap();
    }
    for x in [-0.2, -0.05, 0.1, 0.3] {
        let scene = at(x);
        m.set_geometry(scene.clone()).unwrap();
        for _ in 0..15 {
            m.step().unwrap();
        }
        // Mid-drag: the mesh of the moment conforms.
        let mesh = m.mesh().unwrap();
        mesh.validate_regions_on(scene.regions.as_deref().unwrap())
            .unwrap();
    }
    let r = m.run().unwrap();
    assert!(r.converged);
    let scene = at(0.3);
    let c0 = DVec2::new(0.3, 0.1);
    let known = [Known {
        name: "inclusion",
        inside: Box::new(move |p: DVec2| (p - c0).length() < 0.35),
        area: PI * 0.1225,
    }];
    let c = check(&r.mesh, &scene, &known, "matrix");
    let iface = tagged(&r.mesh, "inclusion|matrix");
    on_circle(&iface, c0, 0.35);
    let inc = c.areas["inclusion"];
    assert!(
        inc <= known[0].area + 1e-12 && inc >= known[0].area - chord_loss(0.35, &iface) - 1e-12
    );
    q_ok(&c, scene.params.q_min);
}

/// Live edits keep the guarantee: a fixed point added, q_min raised, α changed mid-run; a
/// chain node cannot be moved or removed alone.
#[test]
fn live_edits_keep_the_interfaces() {
    let file = load("inclusion-crack.ron");
    let scene = file.to_scene().unwrap();
    let mut m = Mesher::new(scene.clone()).unwrap();
    for _ in 0..30 {
        m.step().unwrap();
    }
    let added = m.add_fixed_point(DVec2::new(0.7, -0.6)).unwrap();
    assert!(m.move_fixed_point(0, DVec2::new(0.1, 0.1)).is_err());
    assert!(m.remove_fixed_point(1).is_err());
    for _ in 0..30 {
        m.step().unwrap();
    }
    m.set_q_min(0.7).unwrap();
    m.move_fixed_point(added, DVec2::new(0.75, -0.55)).unwrap();
    let r = m.run().unwrap();
    assert!(r.converged);
    let known = [Known {
        name: "inclusion",
        inside: Box::new(|p: DVec2| p.length() < 0.5),
        area: PI / 4.0,
    }];
    let c = check(&r.mesh, &m.scene().clone(), &known, "matrix");
    q_ok(&c, 0.7);
    assert!(is_node(&r.mesh, DVec2::new(0.75, -0.55)));
    r.mesh
        .validate_regions_on(scene.regions.as_deref().unwrap())
        .unwrap();
}

/// Bad input is refused with what and where.
#[test]
fn bad_regions_and_curves_are_refused() {
    let base = "geometry: Rectangle(min: (-1, -1), max: (1, 1)), h0: 0.1, bbox: (min: (-1, -1), max: (1, 1))";
    let refused = |extra: &str| -> String {
        match parse(&format!("({base}, {extra})")).to_scene() {
            Ok(_) => panic!("accepted: {extra}"),
            Err(e) => e.to_string(),
        }
    };
    let e = refused("regions: [(name: \"far\", shape: Circle(center: (5, 5), radius: 0.5))]");
    assert!(
        e.contains("regions/far") && e.contains("no area inside the domain"),
        "{e}"
    );
    let e = refused("curves: [(name: \"long\", shape: Polyline(points: [(0, 0), (1.5, 0)]))]");
    assert!(
        e.contains("curves/long") && e.contains("leaves the domain at (1."),
        "{e}"
    );
    let e = refused("regions: [(name: \"a\", formula: \"C1\")]");
    assert!(
        e.contains("regions/a") && e.contains("needs a drawing"),
        "{e}"
    );
    let e = refused(
        "regions: [(name: \"a\", shape: Circle(center: (0, 0), radius: 0.2)), (name: \"a\", shape: Circle(center: (0.5, 0), radius: 0.2))]",
    );
    assert!(e.contains("used twice"), "{e}");
    let e = refused("regions: [(name: \"t\", shape: Expr(\"sqrt(x^2 + y^2) - 0.5\"))]");
    assert!(
        e.contains("regions/t") && e.contains("typed expression"),
        "{e}"
    );
    // An unknown label in a drawing's region formula: named, with its column.
    let drawn =
        "(drawing: (primitives: [(label: \"R1\", shape: Rectangle(min: (-1, -1), max: (1, 1)))],
        regions: [(name: \"inc\", formula: \"C9\")]), h0: 0.1)";
    let e = parse(drawn).to_scene().map(|_| ()).unwrap_err().to_string();
    assert!(e.contains("regions/inc") && e.contains("C9"), "{e}");
}

/// Random circular inclusions (seeded, disjoint with a gap): conformity, areas, q_min.
#[test]
fn random_inclusions_property() {
    let start = std::time::Instant::now();
    let mut s: u64 = 0x2545_F491_4F6C_DD1D;
    let mut next = || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut cases = 0;
    while cases < 8 && start.elapsed().as_secs() < 90 {
        let h0 = 0.06;
        let mut discs: Vec<(DVec2, f64)> = Vec::new();
        for _ in 0..40 {
            if discs.len() == 5 {
                break;
            }
            let r = 0.12 + 0.2 * next();
            let c = DVec2::new(-0.95 + 1.9 * next(), -0.95 + 1.9 * next());
            // Inside the square with a gap of 2 h0, and apart from the others by 2 h0.
            let inside = c.x.abs() + r < 1.0 - 2.0 * h0 && c.y.abs() + r < 1.0 - 2.0 * h0;
            if inside
                && discs
                    .iter()
                    .all(|(d, q)| (*d - c).length() > r + q + 2.0 * h0)
            {
                discs.push((c, r));
            }
        }
        let list: Vec<String> = discs
            .iter()
            .enumerate()
            .map(|(k, (c, r))| {
                format!(
                    "(name: \"d{k}\", shape: Circle(center: ({}, {}), radius: {r}))",
                    c.x, c.y
                )
            })
            .collect();
        let file = parse(&format!(
            "(geometry: Rectangle(min: (-1, -1), max: (1, 1)), h0: {h0}, bbox: (min: (-1, -1), max: (1, 1)),
              params: (seed: {cases}), regions: [{}])",
            list.join(", ")
        ));
        let (mesh, scene) = run(&file, Schedule::Multilevel);
        let names: Vec<String> = (0..discs.len()).map(|k| format!("d{k}")).collect();
        let known: Vec<Known> = discs
            .iter()
            .zip(&names)
            .map(|(&(c, r), n)| Known {
                name: Box::leak(n.clone().into_boxed_str()),
                inside: Box::new(move |p: DVec2| (p - c).length() < r),
                area: PI * r * r,
            })
            .collect();
        let ch = check(&mesh, &scene, &known, "domain");
        for (k, (c, r)) in discs.iter().enumerate() {
            let edges = tagged(&mesh, &format!("d{k}|domain"));
            on_circle(&edges, *c, *r);
            let a = ch.areas[&names[k]];
            let exact = PI * r * r;
            assert!(
                a <= exact + 1e-12 && a >= exact - chord_loss(*r, &edges) - 1e-12,
                "case {cases} disc {k}: {a} against {exact}"
            );
        }
        q_ok(&ch, scene.params.q_min);
        mesh.validate_regions_on(scene.regions.as_deref().unwrap())
            .unwrap();
        cases += 1;
    }
    assert!(cases >= 3, "only {cases} cases in the time cap");
}

/// validate's conformity checks fail where they should: an inner edge left out, a triangle's
/// region changed, left and right swapped; and the same square meshed without the interface
/// has triangles across the circle, which validate_regions_on refuses.
#[test]
fn validate_refuses_a_mesh_that_does_not_conform() {
    let file = load("inclusion-drawn.ron");
    let (mesh, scene) = run(&file, Schedule::Multilevel);
    let regions = scene.regions.as_deref().unwrap();
    mesh.validate_regions_on(regions).unwrap();
    let mut m = mesh.clone();
    let gone = m.inner_edges.remove(3);
    let e = m.validate().unwrap_err().to_string();
    assert!(e.contains("does not conform"), "{e}");
    let mut m = mesh.clone();
    let e0 = m.inner_edges[0];
    m.inner_edges[0] = kmg_core::InnerEdge {
        left: e0.right,
        right: e0.left,
        ..e0
    };
    let e = m.validate().unwrap_err().to_string();
    assert!(e.contains("the triangles beside it"), "{e}");
    // A triangle beside the removed edge moved to the other region.
    let mut m = mesh.clone();
    let t = m
        .triangles
        .iter()
        .position(|t| (0..3).any(|k| t[k] == gone.nodes[0] && t[(k + 1) % 3] == gone.nodes[1]))
        .unwrap();
    m.regions[t] = gone.right;
    assert!(m.validate().is_err());
    // Without the interface: a plain mesh of the square, its regions by centroid.
    let mut plain = file.clone();
    plain.drawing.as_mut().unwrap().regions.clear();
    plain.drawing.as_mut().unwrap().background = None;
    let (mut p, _) = run(&plain, Schedule::Multilevel);
    p.region_names = regions.names.clone();
    p.regions = p
        .triangles
        .iter()
        .map(|t| {
            regions.label(
                (p.points[t[0] as usize] + p.points[t[1] as usize] + p.points[t[2] as usize]) / 3.0,
            )
        })
        .collect();
    p.validate().unwrap(); // regions alone, no inner edges: nothing claimed
    let crossing = p
        .triangles
        .iter()
        .filter(|t| {
            let r: Vec<f64> = t
                .iter()
                .map(|&v| p.points[v as usize].length() - 0.5)
                .collect();
            r.iter().any(|&x| x < -1e-9) && r.iter().any(|&x| x > 1e-9)
        })
        .count();
    assert!(crossing > 10, "{crossing} triangles across the circle");
    assert!(p.validate_regions_on(regions).is_err());
}

/// Found by `scene_fuzz`: the issue's inclusion meshed at h0 0.115 and stopped after 60
/// iterations, unconverged, gave a sliver between a chain's chord and the circle whose
/// centroid lies inside the circle while the chain puts it outside: an edge between
/// regions that was no interface edge, and `validate()` failed. The regions now follow the
/// chains (each piece between chain edges takes the region of most of its area).
#[test]
fn an_unconverged_mesh_with_regions_still_conforms() {
    let mut file = load("inclusion-crack.ron");
    file.h0 = (4.0f64 / 300.0).sqrt();
    for iter_max in [20, 40, 60] {
        file.params.iter_max = iter_max;
        let scene = file.to_scene().unwrap();
        let regions = scene.regions.clone().unwrap();
        let r = Mesher::new(scene).and_then(|mut m| m.run()).unwrap();
        r.mesh
            .validate()
            .unwrap_or_else(|e| panic!("iter_max {iter_max}: {e}"));
        r.mesh
            .validate_regions_on(&regions)
            .unwrap_or_else(|e| panic!("iter_max {iter_max}: {e}"));
        // Every edge between two regions is an inner edge on the interface (the circle).
        for e in &r.mesh.inner_edges {
            if e.left != e.right {
                for v in e.nodes {
                    let p = r.mesh.points[v as usize];
                    assert!((p.length() - 0.5).abs() < 1e-10, "{p:?} off the circle");
                }
            }
        }
    }
}
