//! Scene files: every asset round-trips and meshes the same, the paper's assets equal the
//! built-in examples, boundary tags name the right pieces, bad files give placed errors.

use std::path::{Path, PathBuf};

use kmg_core::scene_file::{self, SceneError, SceneFile};
use kmg_core::{DVec2, Distance, Mesh, Mesher, examples};

fn assets() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/scenes")
}

fn asset_files() -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(assets())
        .expect("assets/scenes exists")
        .map(|e| e.expect("readable").path())
        .filter(|p| p.extension().is_some_and(|e| e == "ron"))
        .collect();
    v.sort();
    v
}

fn temp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("kmg-scene-test-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The file with h0 raised so that the initial grid has at most about `points` points.
fn coarse(mut f: SceneFile, points: f64) -> SceneFile {
    let s = f.bbox.size();
    f.h0 = f.h0.max((s.x * s.y / points).sqrt());
    f
}

fn mesh(f: &SceneFile) -> Mesh {
    let scene = f.to_scene().unwrap_or_else(|e| panic!("{e}"));
    let r = Mesher::new(scene).unwrap().run().unwrap();
    r.mesh.validate().unwrap_or_else(|e| {
        panic!(
            "{}: {e} (converged: {}, {:?})",
            f.description, r.converged, r.stats
        )
    });
    r.mesh
}

fn same_mesh(a: &Mesh, b: &Mesh) -> bool {
    a.points.len() == b.points.len()
        && a.points
            .iter()
            .zip(&b.points)
            .all(|(p, q)| p.x.to_bits() == q.x.to_bits() && p.y.to_bits() == q.y.to_bits())
        && a.triangles == b.triangles
        && a.boundary_tags == b.boundary_tags
        && a.tag_names == b.tag_names
}

#[test]
fn every_asset_round_trips_and_meshes_the_same() {
    let files = asset_files();
    assert!(files.len() >= 11, "{files:?}");
    let dir = temp_dir("roundtrip");
    for path in &files {
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let a = scene_file::load(path).unwrap_or_else(|e| panic!("{name}: {e}"));
        let out = dir.join(&name);
        scene_file::save(&out, &a).unwrap();
        let b = scene_file::load(&out).unwrap();
        assert_eq!(a, b, "{name}");
        assert_eq!(scene_file::parse(&a.to_ron()).unwrap(), a, "{name}");
        // No temporary file is left behind.
        let left: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .filter(|n| n.ends_with(".tmp"))
            .collect();
        assert!(left.is_empty(), "{left:?}");
        let (ma, mb) = (mesh(&coarse(a.clone(), 1500.0)), mesh(&coarse(b, 1500.0)));
        assert!(
            same_mesh(&ma, &mb),
            "{name}: the reloaded scene meshes differently"
        );
        assert!(ma.triangles.len() > 20, "{name}");
        // Every boundary edge carries a tag named by the tree (never the untagged default).
        assert!(ma.tag_names.iter().all(|t| t != "boundary"), "{name}");
        assert_eq!(ma.boundary_tags.len(), ma.boundary_edges.len());
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn shape_batches_equal_single_points() {
    for path in asset_files() {
        let f = scene_file::load(&path).unwrap();
        let bb = f.bbox;
        let ps: Vec<DVec2> = (0..997)
            .map(|i| {
                let t = i as f64;
                DVec2::new(
                    bb.min[0] + (bb.max[0] - bb.min[0]) * (0.5 + 0.6 * (t * 0.37).sin()),
                    bb.min[1] + (bb.max[1] - bb.min[1]) * (0.5 + 0.6 * (t * 0.91).cos()),
                )
            })
            .collect();
        let mut out = Vec::new();
        f.geometry.distance_many(&ps, &mut out);
        for (p, d) in ps.iter().zip(&out) {
            assert_eq!(
                d.to_bits(),
                f.geometry.distance(*p).to_bits(),
                "{path:?} {p:?}"
            );
        }
    }
}

/// The built-in examples are the bundled files (`examples` compiles them in), and they hold
/// the paper's values, written out here on their own.
#[test]
fn paper_assets_are_the_built_in_examples() {
    // name, h0, bbox, number of fixed points, size.
    let paper: [(&str, f64, [f64; 4], usize, &str); 8] = [
        ("disc", 0.1, [-1.0, -1.0, 1.0, 1.0], 5, "Uniform"),
        (
            "disc-graded",
            0.05,
            [-1.0, -1.0, 1.0, 1.0],
            5,
            "Radial(1, 1)",
        ),
        ("lshape", 0.05, [-1.0, -2.0, 2.0, 2.0], 6, "Radial(1, 5)"),
        ("polygon", 0.055, [-1.0, -1.0, 2.0, 1.0], 10, "Expr"),
        ("hook", 0.0125, [-1.0, 0.0, 1.0, 1.0], 4, "Geometric(0.4)"),
        ("holes", 0.025, [-1.0, -1.0, 1.0, 1.0], 4, "Geometric(0.4)"),
        (
            "cavity",
            0.0125,
            [-0.25, -1.0, 1.25, 0.25],
            8,
            "Geometric(0.4)",
        ),
        (
            "two-circles",
            0.035,
            [-1.0, -1.0, 1.0, 1.0],
            3,
            "Geometric(0.4)",
        ),
    ];
    assert_eq!(examples::EXAMPLES.len(), paper.len());
    for (name, h0, bb, nfixed, size) in paper {
        let path = assets().join(format!("{name}.ron"));
        let file = scene_file::load(&path).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(SceneFile::from_example(name).unwrap(), file, "{name}");
        assert_eq!(file.h0, h0, "{name}");
        assert_eq!(
            [
                file.bbox.min[0],
                file.bbox.min[1],
                file.bbox.max[0],
                file.bbox.max[1]
            ],
            bb,
            "{name}"
        );
        assert_eq!(file.fixed.len(), nfixed, "{name}");
        let spec = match &file.size {
            kmg_core::SizeSpec::Uniform => "Uniform".to_owned(),
            kmg_core::SizeSpec::Radial { a, b, center } => {
                assert_eq!(*center, [0.0, 0.0], "{name}");
                format!("Radial({a}, {b})")
            }
            kmg_core::SizeSpec::Geometric { alpha } => format!("Geometric({alpha})"),
            kmg_core::SizeSpec::Expr(_) => "Expr".to_owned(),
        };
        assert_eq!(spec, size, "{name}");
    }
}

/// The files' size functions (`Radial`, the typed `Expr`) mesh exactly like the paper's
/// closures `1 + r`, `1 + 5r` and `1 + min(y, 0)^2 / 2` would.
#[test]
fn file_scenes_mesh_exactly_like_the_paper_closures() {
    use kmg_core::SizeFunction;
    let closures: [(&str, SizeFunction); 3] = [
        (
            "disc-graded",
            SizeFunction::from_fn(|p: DVec2| 1.0 + p.length()),
        ),
        (
            "lshape",
            SizeFunction::from_fn(|p: DVec2| 1.0 + 5.0 * p.length()),
        ),
        (
            "polygon",
            SizeFunction::from_fn(|p: DVec2| 1.0 + 0.5 * p.y.min(0.0).powi(2)),
        ),
    ];
    for (name, size) in closures {
        let file = coarse(SceneFile::from_example(name).unwrap(), 2500.0);
        let native = file.to_scene().unwrap().with_size(size);
        let a = Mesher::new(native).unwrap().run().unwrap().mesh;
        a.validate().unwrap();
        let b = mesh(&file);
        assert!(same_mesh(&a, &b), "{name}");
    }
}

/// Checks each boundary edge's tag against the pieces on which both its end points lie
/// (boundary nodes are projected onto the boundary, corners to within 1e-6 or so; an edge whose two ends lie on
/// two pieces, at a corner, is skipped), and that every expected tag occurs.
fn check_tags(m: &Mesh, pieces: &[(&str, &dyn Fn(DVec2) -> f64)]) {
    let mut seen = std::collections::BTreeSet::new();
    let mut checked = 0;
    for (e, &t) in m.boundary_edges.iter().zip(&m.boundary_tags) {
        let tag = m.tag_names[t as usize].clone();
        let (a, b) = (m.points[e[0] as usize], m.points[e[1] as usize]);
        seen.insert(tag.clone());
        let on: Vec<&str> = pieces
            .iter()
            .filter(|(_, f)| f(a).abs() < 1e-6 && f(b).abs() < 1e-6)
            .map(|(n, _)| *n)
            .collect();
        assert!(!on.is_empty(), "edge {a:?}-{b:?} ({tag}) lies on no piece");
        if on.len() == 1 {
            assert_eq!(tag, on[0], "edge {a:?}-{b:?}");
            checked += 1;
        }
    }
    assert!(
        checked * 10 >= m.boundary_edges.len() * 9,
        "too few edges checked"
    );
    let want: std::collections::BTreeSet<String> =
        pieces.iter().map(|(n, _)| (*n).to_owned()).collect();
    assert_eq!(seen, want);
}

/// A curve as the distance to it.
type Piece = Box<dyn Fn(DVec2) -> f64>;

fn circle(c: [f64; 2], r: f64) -> impl Fn(DVec2) -> f64 {
    move |p: DVec2| (p - DVec2::new(c[0], c[1])).length() - r
}

fn segment(a: [f64; 2], b: [f64; 2]) -> impl Fn(DVec2) -> f64 {
    move |p: DVec2| {
        let (a, b) = (DVec2::new(a[0], a[1]), DVec2::new(b[0], b[1]));
        let t = ((p - a).dot(b - a) / (b - a).length_squared()).clamp(0.0, 1.0);
        (p - (a + (b - a) * t)).length()
    }
}

#[test]
fn holes_edges_carry_their_hole_and_side() {
    let f = scene_file::load(assets().join("holes.ron")).unwrap();
    let m = mesh(&SceneFile { h0: 0.05, ..f });
    let (h1, h2, h3, h4) = (
        circle([-0.5, -0.5], 0.25),
        circle([0.5, -0.5], 0.25),
        circle([0.5, 0.5], 0.25),
        circle([-0.5, 0.5], 0.25),
    );
    let (b, r, t, l) = (
        segment([-1.0, -1.0], [1.0, -1.0]),
        segment([1.0, -1.0], [1.0, 1.0]),
        segment([1.0, 1.0], [-1.0, 1.0]),
        segment([-1.0, 1.0], [-1.0, -1.0]),
    );
    check_tags(
        &m,
        &[
            ("hole1", &h1),
            ("hole2", &h2),
            ("hole3", &h3),
            ("hole4", &h4),
            ("outer.bottom", &b),
            ("outer.right", &r),
            ("outer.top", &t),
            ("outer.left", &l),
        ],
    );
    // The boundary has five loops: the square and the four holes.
    assert_eq!(m.boundary_loops(), 5);
    // Tags survive refinement and the 6-node conversion (straight and curved midpoints).
    let scene = f_scene();
    let refined = kmg_core::refine(&m, &*scene.geometry, 2, kmg_core::Parallelism::Sequential);
    refined
        .validate_on(&*scene.geometry, &scene.fixed, false)
        .unwrap();
    let quadratic = kmg_core::to_quadratic(&refined, &*scene.geometry, true);
    quadratic
        .validate_on(&*scene.geometry, &scene.fixed, true)
        .unwrap();
    for mm in [&refined, &quadratic] {
        check_tags(
            mm,
            &[
                ("hole1", &h1),
                ("hole2", &h2),
                ("hole3", &h3),
                ("hole4", &h4),
                ("outer.bottom", &b),
                ("outer.right", &r),
                ("outer.top", &t),
                ("outer.left", &l),
            ],
        );
    }
    assert_eq!(refined.boundary_edges.len(), 4 * m.boundary_edges.len());
    assert_eq!(quadratic.boundary_tags, refined.boundary_tags);
}

fn f_scene() -> kmg_core::Scene {
    let f = scene_file::load(assets().join("holes.ron")).unwrap();
    SceneFile { h0: 0.05, ..f }.to_scene().unwrap()
}

#[test]
fn cavity_edges_carry_their_side() {
    let f = scene_file::load(assets().join("cavity.ron")).unwrap();
    let m = mesh(&SceneFile { h0: 0.03, ..f });
    let pieces: Vec<(&str, Piece)> = vec![
        ("cavity.bottom", Box::new(segment([0.0, -1.0], [1.0, -1.0]))),
        ("cavity.right", Box::new(segment([1.0, -1.0], [1.0, 0.0]))),
        ("cavity.left", Box::new(segment([0.0, 0.0], [0.0, -1.0]))),
        (
            "channel.bottom",
            Box::new(|p: DVec2| {
                segment([-0.25, 0.0], [0.0, 0.0])(p).min(segment([1.0, 0.0], [1.25, 0.0])(p))
            }),
        ),
        (
            "channel.right",
            Box::new(segment([1.25, 0.0], [1.25, 0.25])),
        ),
        (
            "channel.top",
            Box::new(segment([1.25, 0.25], [-0.25, 0.25])),
        ),
        (
            "channel.left",
            Box::new(segment([-0.25, 0.25], [-0.25, 0.0])),
        ),
    ];
    let refs: Vec<(&str, &dyn Fn(DVec2) -> f64)> =
        pieces.iter().map(|(n, f)| (*n, f.as_ref())).collect();
    check_tags(&m, &refs);
}

#[test]
fn hook_edges_carry_their_curve() {
    let f = scene_file::load(assets().join("hook.ron")).unwrap();
    let m = mesh(&SceneFile { h0: 0.025, ..f });
    let outer = circle([0.0, 0.0], 1.0);
    let inner = circle([-0.4, 0.0], 0.55);
    let bottom = |p: DVec2| p.y;
    check_tags(
        &m,
        &[("outer", &outer), ("bottom", &bottom), ("inner", &inner)],
    );
}

#[test]
fn a_typed_domain_has_one_tag_per_expression() {
    let f = scene_file::load(assets().join("flower.ron")).unwrap();
    let m = mesh(&coarse(f, 2000.0));
    let names: std::collections::BTreeSet<&str> = m
        .boundary_tags
        .iter()
        .map(|&t| m.tag_names[t as usize].as_str())
        .collect();
    assert_eq!(names, ["hub", "petals"].into_iter().collect());
}

fn placed(text: &str) -> (SceneError, usize, usize) {
    match scene_file::parse(text) {
        Ok(_) => panic!("accepted:\n{text}"),
        Err(e) => {
            let (l, c) = e
                .position()
                .unwrap_or_else(|| panic!("no line and column in `{e}`"));
            (e, l, c)
        }
    }
}

const GOOD: &str = r#"(
    geometry: Difference(
        Named(name: "outer", shape: Rectangle(min: (-1, -1), max: (1, 1))),
        Named(name: "hole", shape: Circle(center: (0, 0), radius: 0.25)),
    ),
    h0: 0.1,
    bbox: (min: (-1, -1), max: (1, 1)),
)"#;

#[test]
fn bad_files_give_their_line_and_column() {
    assert!(scene_file::parse(GOOD).is_ok());
    // A missing bracket.
    let (e, l, _) = placed(&GOOD.replacen(
        "(min: (-1, -1), max: (1, 1))),",
        "(min: (-1, -1), max: (1, 1)),",
        1,
    ));
    assert!(matches!(e, SceneError::Syntax { .. }), "{e}");
    assert!(l >= 3, "{e}");
    // An unknown primitive, on line 4.
    let (e, l, c) = placed(&GOOD.replace("Circle", "Circel"));
    assert_eq!(l, 4, "{e}");
    assert!(c > 30, "{e}");
    assert!(e.to_string().contains("Circel"), "{e}");
    // A negative radius: placed on the circle's line.
    let (e, l, _) = placed(&GOOD.replace("radius: 0.25", "radius: -0.25"));
    assert_eq!(l, 4, "{e}");
    assert!(e.to_string().contains("radius"), "{e}");
    // A polygon with two points, and one crossing itself.
    let (e, l, _) = placed(&GOOD.replace(
        "Circle(center: (0, 0), radius: 0.25)",
        "Polygon(vertices: [(0, 0), (0.5, 0)])",
    ));
    assert_eq!(l, 4, "{e}");
    assert!(e.to_string().contains("at least 3"), "{e}");
    let (e, l, _) = placed(&GOOD.replace(
        "Circle(center: (0, 0), radius: 0.25)",
        "Polygon(vertices: [(0, 0), (0.5, 0.5), (0.5, 0), (0, 0.5)])",
    ));
    assert_eq!(l, 4, "{e}");
    assert!(e.to_string().contains("cross"), "{e}");
    // An unknown function: the column is the function's own.
    let text = GOOD.replace(
        "Circle(center: (0, 0), radius: 0.25)",
        r#"Expr("sqrt(sqr(x) + y^2) - 0.25")"#,
    );
    let (e, l, c) = placed(&text);
    assert_eq!(l, 4, "{e}");
    let line = text.lines().nth(3).unwrap();
    assert_eq!(&line[c - 1..c + 2], "sqr", "{e}");
    assert!(e.to_string().contains("unknown function `sqr`"), "{e}");
    // A division by zero that makes NaN, with the point where it happened.
    let (e, l, c) = placed(&GOOD.replace(
        "Circle(center: (0, 0), radius: 0.25)",
        r#"Expr("sqrt(x^2 + y^2) - 0.25 + 0/(x - x)")"#,
    ));
    assert_eq!((l, c), (4, 41), "{e}");
    assert!(e.to_string().contains("NaN at ("), "{e}");
    // An infinity at x = 0.
    let (e, _, _) = placed(&GOOD.replace(
        "Circle(center: (0, 0), radius: 0.25)",
        r#"Expr("sqrt(x^2 + y^2) - 0.25 + 1/x")"#,
    ));
    assert!(e.to_string().contains("inf at (0, "), "{e}");
    // A misspelt field, a bad h0, a bad parameter, a size function that is not positive.
    let (e, l, _) = placed(&GOOD.replace("h0:", "h_0:"));
    assert_eq!(l, 6, "{e}");
    let (e, l, c) = placed(&GOOD.replace("h0: 0.1", "h0: -0.1"));
    assert_eq!((l, c), (6, 5), "{e}");
    let (e, l, _) = placed(&GOOD.replace("h0: 0.1,", "h0: 0.1, params: (q_min: 2),"));
    assert_eq!(l, 6, "{e}");
    assert!(e.to_string().contains("q_min"), "{e}");
    let (e, l, _) = placed(&GOOD.replace("h0: 0.1,", "h0: 0.1,\n    size: Expr(\"x\"),"));
    assert_eq!(l, 7, "{e}");
    assert!(e.to_string().contains("positive"), "{e}");
    let (e, _, _) = placed(&GOOD.replace("h0: 0.1,", "h0: 0.1, size: Expr(\"1 + z\"),"));
    assert!(e.to_string().contains("unknown variable `z`"), "{e}");
    // An empty file and a file of something else.
    placed("");
    placed("[1, 2, 3]");
}

#[test]
fn to_scene_names_the_path_of_a_bad_node() {
    let mut f = scene_file::parse(GOOD).unwrap();
    f.geometry = kmg_core::Shape::Difference(
        Box::new(kmg_core::Shape::rectangle(-1.0, 1.0, -1.0, 1.0)),
        Box::new(kmg_core::Shape::circle([0.0, 0.0], -0.25).named("hole")),
    );
    let e = f.to_scene().err().expect("refused");
    match &e {
        SceneError::Invalid { path, position, .. } => {
            assert_eq!(path, "geometry/1/hole");
            assert_eq!(*position, None);
        }
        other => panic!("{other}"),
    }
    assert!(scene_file::load("/nonexistent/scene.ron").is_err());
}

#[test]
fn the_typed_hook_is_the_native_hook() {
    let typed = scene_file::load(assets().join("hook-typed.ron")).unwrap();
    let native = scene_file::load(assets().join("hook.ron")).unwrap();
    let ps: Vec<DVec2> = (0..20_000)
        .map(|i| {
            let t = i as f64;
            DVec2::new(
                (t * 0.618_034).fract() * 2.2 - 1.1,
                (t * 0.414_214).fract() * 1.2 - 0.1,
            )
        })
        .collect();
    let (mut a, mut b) = (Vec::new(), Vec::new());
    typed.geometry.distance_many(&ps, &mut a);
    native.geometry.distance_many(&ps, &mut b);
    // max is exact, so the two formulas agree to the last bit (up to the sign of zero).
    assert!(a.iter().zip(&b).all(|(x, y)| x == y));
    // And so do their meshes, node for node, once both project with the same (finite
    // difference) gradient: the native tree otherwise uses its exact gradient. Only the tags
    // differ (one piece against three).
    let h0 = 0.04;
    let typed = SceneFile { h0, ..typed };
    let native = SceneFile { h0, ..native };
    let ma = mesh(&typed);
    let mb = mesh(&native);
    assert_eq!(ma.tag_names, ["hook"]);
    assert_eq!(mb.tag_names, ["outer", "bottom", "inner"]);
    let ratio = ma.points.len() as f64 / mb.points.len() as f64;
    assert!(
        (0.95..1.05).contains(&ratio),
        "{} vs {} nodes",
        ma.points.len(),
        mb.points.len()
    );
    let mut hidden = native.to_scene().unwrap();
    let g = hidden.geometry.clone();
    hidden.geometry = std::sync::Arc::new(kmg_core::geometry::from_fn(move |p| g.distance(p)));
    let mc = Mesher::new(hidden).unwrap().run().unwrap().mesh;
    mc.validate().unwrap();
    assert_eq!(ma.points, mc.points);
    assert_eq!(ma.triangles, mc.triangles);
}

#[test]
fn a_fixed_point_the_studio_accepts_is_one_the_scene_file_accepts() {
    // The studio's edit check is `d <= fixed_point_tolerance(bbox)`; the scene check must
    // answer the same on either side of it, so a point dragged just outside the unit disc is
    // refused by both (the studio's old 0.001·h0 let d = 0.0005·h0 through, into a file that
    // no longer loaded).
    let h0 = 0.2;
    let bbox = kmg_core::BBox::new([-1.1, -1.1], [1.1, 1.1]);
    let tol = scene_file::fixed_point_tolerance(bbox);
    assert!(tol > 0.0 && tol < 1e-8, "{tol}");
    let disc = kmg_core::Shape::circle([0.0, 0.0], 1.0);
    let scene_accepts = |x: f64| {
        scene_file::parse(&format!(
            "(geometry: Circle(center: (0, 0), radius: 1), h0: {h0}, \
             bbox: (min: (-1.1, -1.1), max: (1.1, 1.1)), fixed: [({x:?}, 0)])"
        ))
        .is_ok()
    };
    let mut both = [0, 0];
    for k in -8..=8 {
        let x = 1.0 + f64::from(k) * tol / 4.0;
        let edit_accepts = disc.distance(DVec2::new(x, 0.0)) <= tol;
        assert_eq!(edit_accepts, scene_accepts(x), "x = 1 + {k}·tol/4");
        both[usize::from(edit_accepts)] += 1;
    }
    // Both sides of the tolerance were tried.
    assert!(both[0] >= 3 && both[1] >= 3, "{both:?}");
    let x = 1.0 + 0.0005 * h0;
    assert!(disc.distance(DVec2::new(x, 0.0)) > tol && !scene_accepts(x));
}
