//! The drawing model: the set formula (precedence, errors at their column), drawing → `Shape`
//! against hand-written trees, corners on the paper's domains and on crossing primitives
//! (against exact points), scene files with a drawing (derived geometry, bbox and corners,
//! round trip, placed errors), local sizes, and boundary names carried into `.msh` groups.

use std::collections::BTreeSet;
use std::path::PathBuf;

use kmg_core::drawing::formula::{self, Formula};
use kmg_core::drawing::{Drawing, Primitive, PrimitiveShape, corners};
use kmg_core::scene_file::{self, SceneError, SceneFile};
use kmg_core::{BBox, DVec2, Distance, Format, Mesh, Mesher, Shape, examples};

fn lab(s: &str) -> Formula {
    Formula::Label(s.into())
}

fn diff(a: Formula, b: Formula) -> Formula {
    Formula::Difference(Box::new(a), Box::new(b))
}

const LABELS: &[&str] = &["R1", "R2", "C1", "C2", "SQ1", "E1", "P1"];

#[test]
fn formula_precedence_follows_pdetool() {
    let p = |t: &str| formula::parse(t, LABELS).unwrap_or_else(|e| panic!("{t}: {e}"));
    // '-' binds tighter than '+' and '*'.
    assert_eq!(
        p("R1 + C1 - C2"),
        Formula::Union(vec![lab("R1"), diff(lab("C1"), lab("C2"))])
    );
    // Differences group from the left.
    assert_eq!(
        p("R1 - C1 - C2"),
        diff(diff(lab("R1"), lab("C1")), lab("C2"))
    );
    // '+' and '*' bind equally, from the left.
    assert_eq!(
        p("R1 * R2 + C1"),
        Formula::Union(vec![
            Formula::Intersection(vec![lab("R1"), lab("R2")]),
            lab("C1")
        ])
    );
    assert_eq!(
        p("R1 + R2 * C1"),
        Formula::Intersection(vec![Formula::Union(vec![lab("R1"), lab("R2")]), lab("C1")])
    );
    // Parentheses override.
    assert_eq!(
        p("(R1 + C1) - C2"),
        diff(Formula::Union(vec![lab("R1"), lab("C1")]), lab("C2"))
    );
    assert_eq!(
        p("R1 - (C1 + C2)"),
        diff(lab("R1"), Formula::Union(vec![lab("C1"), lab("C2")]))
    );
    assert_eq!(p("((SQ1))"), lab("SQ1"));
    assert_eq!(
        p("R1+C1+C2+E1"),
        Formula::Union(vec![lab("R1"), lab("C1"), lab("C2"), lab("E1")])
    );
}

#[test]
fn formula_errors_name_their_column() {
    let e = |t: &str| formula::parse(t, LABELS).unwrap_err();
    let unknown = e("R1 + C9 - C2");
    assert_eq!(unknown.column, 6);
    assert!(
        unknown.message.contains("unknown label \"C9\""),
        "{unknown}"
    );
    assert!(unknown.message.contains("R1, R2"), "{unknown}");
    let open = e("(R1 + C1 - C2");
    assert_eq!(open.column, 1);
    assert!(open.message.contains("never closed"), "{open}");
    let open2 = e("R1 - ((C1 + C2)");
    assert_eq!(open2.column, 6);
    let close = e("R1 + C1) - C2");
    assert_eq!(close.column, 8);
    assert!(close.message.contains("without a matching '('"), "{close}");
    let missing = e("R1 + ");
    assert_eq!(missing.column, 6);
    let twice = e("R1 + * C1");
    assert_eq!(twice.column, 6);
    let adjacent = e("R1 C1");
    assert_eq!(adjacent.column, 4);
    assert!(
        adjacent.message.contains("expected an operator"),
        "{adjacent}"
    );
    let bad = e("R1 / C1");
    assert_eq!(bad.column, 4);
    let empty_parens = e("R1 + ()");
    assert_eq!(empty_parens.column, 7);
    assert_eq!(e("   ").column, 1);
    // Columns count characters, not bytes.
    assert_eq!(e("R1 + é").column, 6);
}

fn rect(label: &str, min: [f64; 2], max: [f64; 2]) -> Primitive {
    Primitive::new(label, PrimitiveShape::Rectangle { min, max })
}

fn circle(label: &str, center: [f64; 2], radius: f64) -> Primitive {
    Primitive::new(label, PrimitiveShape::Circle { center, radius })
}

fn drawing(prims: Vec<Primitive>, formula: &str) -> Drawing {
    let mut d = Drawing::new(prims);
    d.formula = formula.into();
    d
}

#[test]
fn drawing_gives_the_hand_written_tree() {
    let d = drawing(
        vec![
            rect("R1", [-1.0, -1.0], [1.0, 1.0]),
            circle("C1", [-0.5, 0.0], 0.25),
            circle("C2", [0.5, 0.0], 0.25),
            Primitive::new(
                "E1",
                PrimitiveShape::Ellipse {
                    center: [0.0, 1.0],
                    radii: [0.5, 0.25],
                },
            )
            .rotated(0.5),
            Primitive::new(
                "SQ1",
                PrimitiveShape::Square {
                    min: [2.0, 0.0],
                    side: 0.5,
                },
            ),
            Primitive::new(
                "P1",
                PrimitiveShape::Polygon {
                    vertices: vec![[0.0, -1.0], [1.0, -2.0], [2.0, -1.0]],
                },
            ),
        ],
        "R1 - C1 - C2 + E1 * (SQ1 + P1)",
    );
    let hand = Shape::Intersection(vec![
        Shape::Union(vec![
            Shape::rectangle(-1.0, 1.0, -1.0, 1.0)
                .named("R1")
                .minus(Shape::circle([-0.5, 0.0], 0.25).named("C1"))
                .minus(Shape::circle([0.5, 0.0], 0.25).named("C2")),
            Shape::Rotate {
                angle: 0.5,
                center: [0.0, 1.0],
                shape: Box::new(Shape::Ellipse {
                    center: [0.0, 1.0],
                    radii: [0.5, 0.25],
                }),
            }
            .named("E1"),
        ]),
        Shape::Union(vec![
            Shape::rectangle(2.0, 2.5, 0.0, 0.5).named("SQ1"),
            Shape::polygon(&[[0.0, -1.0], [1.0, -2.0], [2.0, -1.0]]).named("P1"),
        ]),
    ]);
    assert_eq!(d.to_shape().unwrap(), hand);
    // The default formula is the union of all, in drawing order.
    let all = drawing(
        vec![
            rect("R1", [0.0, 0.0], [1.0, 1.0]),
            circle("C1", [1.0, 1.0], 0.5),
        ],
        "",
    );
    assert_eq!(
        all.to_shape().unwrap(),
        Shape::Union(vec![
            Shape::rectangle(0.0, 1.0, 0.0, 1.0).named("R1"),
            Shape::circle([1.0, 1.0], 0.5).named("C1"),
        ])
    );
    // A drawing's errors say which primitive or where in the formula.
    let mut bad = all.clone();
    bad.formula = "R1 - C3".into();
    let e = bad.to_shape().unwrap_err().to_string();
    assert!(e.contains("column 6") && e.contains("C3"), "{e}");
    let mut dup = all.clone();
    dup.primitives[1].label = "R1".into();
    assert!(dup.check().unwrap_err().to_string().contains("used twice"));
    let mut neg = all.clone();
    neg.primitives[1].shape = PrimitiveShape::Circle {
        center: [0.0, 0.0],
        radius: -1.0,
    };
    let e = neg.check().unwrap_err().to_string();
    assert!(e.contains("C1") && e.contains("radius"), "{e}");
    let mut side = all.clone();
    side.primitives[0].sides.insert(4, "x".into());
    assert!(
        side.check()
            .unwrap_err()
            .to_string()
            .contains("sides 0 to 3")
    );
    assert_eq!(
        all.next_label(&PrimitiveShape::Circle {
            center: [0.0; 2],
            radius: 1.0
        }),
        "C2"
    );
}

/// Asserts that `found` equals `expected` as sets, each point within `tol`.
fn same_points(found: &[DVec2], expected: &[[f64; 2]], tol: f64) {
    assert_eq!(found.len(), expected.len(), "{found:?} vs {expected:?}");
    for e in expected {
        let e = DVec2::from(*e);
        assert!(
            found.iter().any(|f| (*f - e).length() <= tol),
            "{e:?} missing from {found:?}"
        );
    }
}

#[test]
fn corners_of_the_paper_domains() {
    let find = |name: &str| {
        let s = examples::scene(name).unwrap();
        corners::find(&examples::shape(name).unwrap(), s.bbox)
    };
    // The L-shape's six vertices (Figures 3 and 7), written out here independently of the file.
    let lshape = [
        [-1.0, -1.0],
        [0.0, -2.0],
        [2.0, 0.0],
        [0.0, 2.0],
        [-1.0, 1.0],
        [0.0, 0.0],
    ];
    same_points(&find("lshape"), &lshape, 1e-15);
    same_points(
        &find("holes"),
        &[[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]],
        1e-15,
    );
    assert!(find("disc").is_empty());
    assert!(find("disc-graded").is_empty());
    // The hook: where the two circles meet the x axis.
    same_points(
        &find("hook"),
        &[[-1.0, 0.0], [1.0, 0.0], [-0.95, 0.0], [0.15, 0.0]],
        1e-12,
    );
    // The cavity's eight corners, two of them where the rectangles meet.
    let cavity = examples::scene("cavity").unwrap();
    let listed: Vec<[f64; 2]> = cavity.fixed.iter().map(|p| [p.x, p.y]).collect();
    same_points(&find("cavity"), &listed, 1e-15);
}

#[test]
fn corners_where_primitives_cross() {
    let bb = |d: &Drawing| d.bbox().unwrap();
    // Line–circle: a rectangle and a circle centred on its corner.
    let d = drawing(
        vec![
            rect("R1", [0.0, 0.0], [2.0, 1.0]),
            circle("C1", [2.0, 1.0], 0.5),
        ],
        "R1 + C1",
    );
    let c = corners::find(&d.to_shape().unwrap(), bb(&d));
    same_points(
        &c,
        &[[0.0, 0.0], [2.0, 0.0], [0.0, 1.0], [1.5, 1.0], [2.0, 0.5]],
        1e-14,
    );
    // The same minus the circle: the corner (2, 1) is cut away, the crossings stay.
    let d = drawing(d.primitives.clone(), "R1 - C1");
    let c = corners::find(&d.to_shape().unwrap(), bb(&d));
    same_points(
        &c,
        &[[0.0, 0.0], [2.0, 0.0], [0.0, 1.0], [1.5, 1.0], [2.0, 0.5]],
        1e-14,
    );
    // Circle–circle: two unit discs a unit apart meet at (1/2, ±√3/2).
    let h = 3f64.sqrt() / 2.0;
    let d = drawing(
        vec![circle("C1", [0.0, 0.0], 1.0), circle("C2", [1.0, 0.0], 1.0)],
        "",
    );
    same_points(
        &corners::find(&d.to_shape().unwrap(), bb(&d)),
        &[[0.5, h], [0.5, -h]],
        1e-14,
    );
    // Line–line: a plus sign of two bars, one rotated by 90° about its centre.
    let bar = rect("R1", [-1.0, -0.25], [1.0, 0.25]);
    let d = drawing(
        vec![
            bar.clone(),
            Primitive {
                label: "R2".into(),
                ..bar
            }
            .rotated(std::f64::consts::FRAC_PI_2),
        ],
        "R1 + R2",
    );
    let q = 0.25;
    same_points(
        &corners::find(&d.to_shape().unwrap(), bb(&d)),
        &[
            [-1.0, -q],
            [1.0, -q],
            [1.0, q],
            [-1.0, q],
            [q, -1.0],
            [q, 1.0],
            [-q, 1.0],
            [-q, -1.0],
            [q, q],
            [-q, q],
            [q, -q],
            [-q, -q],
        ],
        1e-12,
    );
    // Ellipse–line by the bracketed solve: x²/4 + y² = 1 meets x = 1 at y = ±√3/2.
    let d = drawing(
        vec![
            Primitive::new(
                "E1",
                PrimitiveShape::Ellipse {
                    center: [0.0, 0.0],
                    radii: [2.0, 1.0],
                },
            ),
            rect("R1", [1.0, -2.0], [3.0, 2.0]),
        ],
        "E1 + R1",
    );
    same_points(
        &corners::find(&d.to_shape().unwrap(), bb(&d)),
        &[
            [1.0, h],
            [1.0, -h],
            [1.0, -2.0],
            [3.0, -2.0],
            [3.0, 2.0],
            [1.0, 2.0],
        ],
        1e-12,
    );
    // A rotated ellipse cut by a horizontal line through its centre: the crossings are the
    // ends of the diameter along y = 0, at the distance 1/sqrt(cos²θ/a² + sin²θ/b²).
    let theta: f64 = 0.6;
    let (a, b) = (2.0, 1.0);
    let r = 1.0 / ((theta.cos() / a).powi(2) + (theta.sin() / b).powi(2)).sqrt();
    let d = drawing(
        vec![
            Primitive::new(
                "E1",
                PrimitiveShape::Ellipse {
                    center: [0.0, 0.0],
                    radii: [a, b],
                },
            )
            .rotated(theta),
            rect("R1", [-3.0, 0.0], [3.0, 3.0]),
        ],
        "E1 * R1",
    );
    same_points(
        &corners::find(&d.to_shape().unwrap(), bb(&d)),
        &[[r, 0.0], [-r, 0.0]],
        1e-12,
    );
    // A vertex on a straight stretch of the boundary is no corner: two squares side by side.
    let d = drawing(
        vec![
            rect("R1", [0.0, 0.0], [1.0, 1.0]),
            rect("R2", [1.0, 0.0], [2.0, 1.0]),
        ],
        "",
    );
    same_points(
        &corners::find(&d.to_shape().unwrap(), bb(&d)),
        &[[0.0, 0.0], [2.0, 0.0], [2.0, 1.0], [0.0, 1.0]],
        1e-15,
    );
}

#[test]
fn bbox_follows_the_formula() {
    let d = drawing(
        vec![
            rect("R1", [0.0, 0.0], [4.0, 1.0]),
            circle("C1", [4.0, 0.5], 1.0),
            rect("R2", [-1.0, -1.0], [1.0, 3.0]).rotated(std::f64::consts::FRAC_PI_4),
        ],
        "R1 - C1",
    );
    assert_eq!(d.bbox().unwrap(), BBox::new([0.0, 0.0], [4.0, 1.0]));
    let d = drawing(d.primitives.clone(), "R1 + C1");
    assert_eq!(d.bbox().unwrap(), BBox::new([0.0, -0.5], [5.0, 1.5]));
    let d = drawing(d.primitives.clone(), "R1 * R2");
    let b = d.bbox().unwrap();
    // R2 rotated by 45° about (0, 1): its corners reach x = ±(2 + 1)/√2·... check against
    // the rotated vertices themselves.
    let s = std::f64::consts::FRAC_1_SQRT_2;
    let xs = [(-1.0f64, -2.0f64), (1.0, -2.0), (1.0, 2.0), (-1.0, 2.0)].map(|(x, y)| x * s - y * s);
    let ys = [(-1.0f64, -2.0f64), (1.0, -2.0), (1.0, 2.0), (-1.0, 2.0)]
        .map(|(x, y)| x * s + y * s + 1.0);
    let xmax = xs.iter().copied().fold(f64::MIN, f64::max);
    let ymin = ys.iter().copied().fold(f64::MAX, f64::min);
    assert!(
        (b.min[0] - 0.0).abs() < 1e-15 && (b.max[0] - xmax.min(4.0)).abs() < 1e-12,
        "{b:?}"
    );
    assert!(
        (b.min[1] - ymin.max(0.0)).abs() < 1e-12 && (b.max[1] - 1.0).abs() < 1e-15,
        "{b:?}"
    );
}

const DRAWN: &str = r#"// A plate with two holes, drawn: no geometry, bbox or fixed points are written.
(
    description: "rectangle minus two circles",
    drawing: (
        primitives: [
            (label: "R1", shape: Rectangle(min: (0, 0), max: (2, 1)), sides: {2: "inlet"}),
            (label: "C1", shape: Circle(center: (0.6, 0.5), radius: 0.2), name: "holes"),
            (label: "C2", shape: Circle(center: (1.4, 0.5), radius: 0.2), name: "holes"),
        ],
        formula: "R1 - C1 - C2",
    ),
    h0: 0.1,
)"#;

fn run(file: &SceneFile) -> (Mesh, kmg_core::Scene) {
    let scene = file.to_scene().unwrap_or_else(|e| panic!("{e}"));
    let r = Mesher::new(scene.clone()).unwrap().run().unwrap();
    r.mesh.validate().unwrap();
    r.mesh
        .validate_on(&*scene.geometry, &scene.fixed, false)
        .unwrap_or_else(|e| panic!("{e}"));
    (r.mesh, scene)
}

#[test]
fn a_drawn_scene_file_meshes_with_derived_geometry_bbox_and_corners() {
    let file = scene_file::parse(DRAWN).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(file.bbox, BBox::new([0.0, 0.0], [2.0, 1.0]));
    assert_eq!(
        file.geometry,
        file.drawing.as_ref().unwrap().to_shape().unwrap()
    );
    // Round trip through RON, and the written file still has its drawing.
    let text = file.to_ron();
    assert!(text.contains("formula: \"R1 - C1 - C2\""), "{text}");
    // The derived geometry and bbox are not written.
    assert!(
        !text.contains("geometry") && !text.contains("bbox"),
        "{text}"
    );
    assert_eq!(scene_file::parse(&text).unwrap(), file);
    let (mesh, scene) = run(&file);
    // The rectangle's corners are the fixed points, and the mesh's first nodes.
    same_points(
        &scene.fixed,
        &[[0.0, 0.0], [2.0, 0.0], [2.0, 1.0], [0.0, 1.0]],
        0.0,
    );
    assert_eq!(mesh.n_fixed, 4);
    for (i, f) in scene.fixed.iter().enumerate() {
        assert_eq!(mesh.points[i], *f);
    }
    // The boundary names: the top side, the two holes as one group, the other sides by label.
    let mut names = mesh.tag_names.clone();
    names.sort();
    assert_eq!(
        names,
        ["R1.bottom", "R1.left", "R1.right", "holes", "inlet"]
    );
    // Each boundary edge's tag is the piece both its ends lie on.
    for (e, &t) in mesh.boundary_edges.iter().zip(&mesh.boundary_tags) {
        let (a, b) = (mesh.points[e[0] as usize], mesh.points[e[1] as usize]);
        let on = |p: DVec2| match mesh.tag_names[t as usize].as_str() {
            "inlet" => (p.y - 1.0).abs() < 1e-9,
            "R1.bottom" => p.y.abs() < 1e-9,
            "R1.left" => p.x.abs() < 1e-9,
            "R1.right" => (p.x - 2.0).abs() < 1e-9,
            "holes" => {
                ((p - DVec2::new(0.6, 0.5)).length() - 0.2).abs() < 1e-9
                    || ((p - DVec2::new(1.4, 0.5)).length() - 0.2).abs() < 1e-9
            }
            other => panic!("{other}"),
        };
        assert!(on(a) && on(b), "{a:?} {b:?} {}", mesh.tag_names[t as usize]);
    }
    // Saying `corners: false` leaves them out.
    let off = scene_file::parse(&DRAWN.replace("h0: 0.1,", "h0: 0.1, corners: false,")).unwrap();
    assert!(off.to_scene().unwrap().fixed.is_empty());
    // A written geometry that disagrees with the drawing is refused at its line.
    let stale = DRAWN.replace(
        "    h0: 0.1,",
        "    h0: 0.1,\n    geometry: Circle(center: (0, 0), radius: 1),",
    );
    match scene_file::parse(&stale).unwrap_err() {
        SceneError::Invalid { path, position, .. } => {
            assert_eq!(path, "geometry");
            assert_eq!(position, Some((13, 5)));
        }
        other => panic!("{other}"),
    }
}

#[test]
fn drawing_errors_in_scene_files_are_placed() {
    let bad = DRAWN.replace("\"R1 - C1 - C2\"", "\"R1 - (C1 - C3\"");
    let e = scene_file::parse(&bad).unwrap_err();
    // The formula is on line 10, its opening quote at column 18; C3 is its 12th character.
    assert_eq!(e.position(), Some((10, 18 + 12)), "{e}");
    assert!(e.to_string().contains("unknown label \"C3\""), "{e}");
    let bad = DRAWN.replace(
        "radius: 0.2), name: \"holes\"),\n            (label: \"C2\"",
        "radius: -0.2), name: \"holes\"),\n            (label: \"C2\"",
    );
    let e = scene_file::parse(&bad).unwrap_err();
    assert_eq!(e.position().map(|p| p.0), Some(7), "{e}");
    assert!(e.to_string().contains("C1"), "{e}");
    // A formula whose boxes do not meet has an empty domain.
    let far = DRAWN.replace("\"R1 - C1 - C2\"", "\"R1 * C3\"").replace(
        "        ],\n",
        "            (label: \"C3\", shape: Circle(center: (9, 9), radius: 0.2)),\n        ],\n",
    );
    let e = scene_file::parse(&far).unwrap_err();
    assert!(e.to_string().contains("empty"), "{e}");
    // A drawing set by hand without its derived fields is refused, not meshed wrongly.
    let mut file = scene_file::parse(DRAWN).unwrap();
    file.geometry = Shape::Union(Vec::new());
    let Err(e) = file.to_scene() else {
        panic!("a scene from a drawing without its geometry")
    };
    assert!(e.to_string().contains("set_drawing"), "{e}");
    // Without a drawing, geometry and bbox stay required.
    let e = scene_file::parse("(h0: 0.1, bbox: (min: (0, 0), max: (1, 1)))").unwrap_err();
    assert!(e.to_string().contains("geometry"), "{e}");
    let e =
        scene_file::parse("(geometry: Circle(center: (0, 0), radius: 1), h0: 0.1)").unwrap_err();
    assert!(e.to_string().contains("bbox"), "{e}");
}

#[test]
fn local_sizes_refine_near_their_primitive() {
    let mut file = scene_file::parse(DRAWN).unwrap();
    let d = file.drawing.as_mut().unwrap();
    d.primitives[1].h = Some(0.03);
    let (mesh, scene) = run(&file);
    // The mesher starts from the finest length asked for.
    assert_eq!(scene.h0, 0.03);
    // Mean boundary edge length on each hole: C1 (h = 0.03) against C2 (the scene's 0.1).
    let mean_on = |c: DVec2| {
        let ls: Vec<f64> = mesh
            .boundary_edges
            .iter()
            .map(|e| (mesh.points[e[0] as usize], mesh.points[e[1] as usize]))
            .filter(|(a, b)| {
                ((*a - c).length() - 0.2).abs() < 0.01 && ((*b - c).length() - 0.2).abs() < 0.01
            })
            .map(|(a, b)| (a - b).length())
            .collect();
        ls.iter().sum::<f64>() / ls.len() as f64
    };
    let (fine, coarse) = (mean_on(DVec2::new(0.6, 0.5)), mean_on(DVec2::new(1.4, 0.5)));
    assert!((0.02..0.045).contains(&fine), "{fine}");
    assert!((0.07..0.15).contains(&coarse), "{coarse}");
    // The blended field itself, relative to the mesher's h0: h on C1's boundary, growing by
    // 0.3 per unit distance, the scene's h0 far away.
    let kmg_core::SizeFunction::Custom(f) = &scene.size else {
        panic!("a custom size")
    };
    assert!((f.size(DVec2::new(0.8, 0.5)) - 1.0).abs() < 1e-12);
    assert!((f.size(DVec2::new(0.9, 0.5)) - (0.03 + 0.3 * 0.1) / 0.03).abs() < 1e-12);
    assert!((f.size(DVec2::new(1.9, 0.1)) - 0.1 / 0.03).abs() < 1e-12);
}

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("kmg-drawing-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

#[test]
fn a_named_top_edge_is_a_physical_group_in_msh() {
    let file = scene_file::parse(DRAWN).unwrap();
    let (mesh, _) = run(&file);
    let path = temp("inlet.msh");
    kmg_core::write_mesh(&path, &mesh, Format::Msh41).unwrap();
    let back = kmg_core::read_mesh(&path, Format::Msh41).unwrap();
    back.validate().unwrap();
    std::fs::remove_file(&path).unwrap();
    let inlet = back
        .tag_names
        .iter()
        .position(|n| n == "inlet")
        .expect("a group inlet") as u32;
    let key = |m: &Mesh, e: &[u32; 2]| {
        let (a, b) = (m.points[e[0] as usize], m.points[e[1] as usize]);
        let (a, b) = if (a.x, a.y) < (b.x, b.y) {
            (a, b)
        } else {
            (b, a)
        };
        [a.x.to_bits(), a.y.to_bits(), b.x.to_bits(), b.y.to_bits()]
    };
    let tagged: BTreeSet<_> = back
        .boundary_edges
        .iter()
        .zip(&back.boundary_tags)
        .filter(|(_, t)| **t == inlet)
        .map(|(e, _)| key(&back, e))
        .collect();
    // The top edge's segments, found geometrically in the mesh that was written.
    let top: BTreeSet<_> = mesh
        .boundary_edges
        .iter()
        .filter(|e| {
            e.iter()
                .all(|&i| (mesh.points[i as usize].y - 1.0).abs() < 1e-12)
        })
        .map(|e| key(&mesh, e))
        .collect();
    assert!(top.len() >= 10, "{}", top.len());
    assert_eq!(tagged, top);
    // They cover the top side: their lengths add up to its width.
    let length: f64 = top
        .iter()
        .map(|k| (f64::from_bits(k[2]) - f64::from_bits(k[0])).abs())
        .sum();
    assert!((length - 2.0).abs() < 1e-12, "{length}");
}

#[test]
fn named_boundary_keeps_the_shapes_distances() {
    let file = scene_file::parse(DRAWN).unwrap();
    let geometry = file.drawing.as_ref().unwrap().geometry().unwrap();
    let shape = file.geometry.clone();
    for i in 0..500 {
        let p = DVec2::new(
            2.2 * (i as f64 * 0.37).sin().abs() - 0.1,
            1.2 * (i as f64 * 0.91).cos().abs() - 0.1,
        );
        assert_eq!(geometry.distance(p).to_bits(), shape.distance(p).to_bits());
        let (d, g) = geometry.distance_gradient(p, 1e-8);
        let (d2, g2) = shape.distance_gradient(p, 1e-8);
        assert_eq!(
            (d.to_bits(), g.x.to_bits(), g.y.to_bits()),
            (d2.to_bits(), g2.x.to_bits(), g2.y.to_bits())
        );
        let own = &shape.tag_names()[shape.boundary_tag(p) as usize];
        let renamed = &geometry.tag_names()[geometry.boundary_tag(p) as usize];
        let expect = match own.as_str() {
            "R1.top" => "inlet",
            "C1" | "C2" => "holes",
            o => o,
        };
        assert_eq!(renamed, expect);
    }
}

#[test]
fn polygon_sides_and_rotated_rectangles_carry_their_names() {
    // A triangle with its base named, beside a rectangle rotated by 90° about its centre
    // whose (local) top side is named: after the rotation that side faces -x.
    let d = drawing(
        vec![
            Primitive::new(
                "P1",
                PrimitiveShape::Polygon {
                    vertices: vec![[0.0, 0.0], [2.0, 0.0], [1.0, 1.0]],
                },
            )
            .with_side_name(0, "base")
            .named("roof"),
            rect("R1", [3.0, 0.0], [5.0, 1.0])
                .rotated(std::f64::consts::FRAC_PI_2)
                .with_side_name(2, "face"),
        ],
        "",
    );
    let g = d.geometry().unwrap();
    let name = |x: f64, y: f64| g.tag_names()[g.boundary_tag(DVec2::new(x, y)) as usize].clone();
    assert_eq!(name(1.0, 0.001), "base");
    assert_eq!(name(0.5, 0.499), "roof");
    assert_eq!(name(1.5, 0.499), "roof");
    // R1 rotated about (4, 0.5) covers x in [3.5, 4.5], y in [-0.5, 1.5]; its local top
    // (y = 1) is now at x = 3.5.
    assert_eq!(name(3.501, 0.5), "face");
    assert_eq!(name(4.499, 0.5), "R1.bottom");
    // "roof" covers two sides but is one tag.
    let mut names = g.tag_names();
    names.sort();
    assert_eq!(
        names,
        ["R1.bottom", "R1.left", "R1.right", "base", "face", "roof"]
    );
    // The rotated rectangle's corners are corners of the union.
    let c = corners::find(&d.to_shape().unwrap(), d.bbox().unwrap());
    same_points(
        &c,
        &[
            [0.0, 0.0],
            [2.0, 0.0],
            [1.0, 1.0],
            [4.5, -0.5],
            [4.5, 1.5],
            [3.5, 1.5],
            [3.5, -0.5],
        ],
        1e-12,
    );
    assert_eq!(d.bbox().unwrap(), BBox::new([0.0, -0.5], [4.5, 1.5]));
}
