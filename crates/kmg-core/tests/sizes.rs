//! Size objects (issue 22): the issue's two scene files and a graded drawing mesh at the sizes
//! asked (achieved over asked edge length computed here from the closed forms), the node
//! estimate against closed-form integrals and real meshes, the grading limit on random size
//! objects (on the field and on meshes), a warning per no-effect input, and the drawing's
//! local sizes meshing bit for bit as before they became size objects.

use std::path::{Path, PathBuf};

use kmg_core::scene_file::{self, SceneFile};
use kmg_core::size::{self, SizeFunction, SizeObject, SizeWarning, Target};
use kmg_core::{DVec2, Mesh, Mesher, Shape};

fn asset(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../assets/scenes")
        .join(name)
}

fn mesh(f: &SceneFile) -> Mesh {
    let scene = f.to_scene().unwrap_or_else(|e| panic!("{e}"));
    let r = Mesher::new(scene).unwrap().run().unwrap();
    assert!(r.converged);
    r.mesh.validate().unwrap();
    r.mesh
}

/// Quantiles 5 %, 50 %, 95 % of length / asked over the edges with no boundary node, `asked`
/// written by the test from the closed form.
fn ratios(m: &Mesh, asked: impl Fn(DVec2) -> f64) -> (f64, f64, f64) {
    let mut b = vec![false; m.points.len()];
    for &k in &m.boundary_nodes {
        b[k as usize] = true;
    }
    let mut r: Vec<f64> = m
        .edges
        .iter()
        .filter(|e| !b[e[0] as usize] && !b[e[1] as usize])
        .map(|e| {
            let (p, q) = (m.points[e[0] as usize], m.points[e[1] as usize]);
            (p - q).length() / asked(0.5 * (p + q))
        })
        .collect();
    r.sort_by(f64::total_cmp);
    let q = |f: f64| r[((r.len() - 1) as f64 * f).round() as usize];
    (q(0.05), q(0.5), q(0.95))
}

fn check_fidelity(name: &str, m: &Mesh, f: &SceneFile, asked: impl Fn(DVec2) -> f64) {
    let (lo, mid, hi) = ratios(m, &asked);
    eprintln!("{name}: 5 % {lo:.3}, median {mid:.3}, 95 % {hi:.3}");
    assert!((0.85..=1.15).contains(&mid), "{name}: median {mid}");
    assert!(lo >= 0.7 && hi <= 1.35, "{name}: 5-95 % {lo}..{hi}");
    // The core's own measure agrees with the closed form.
    let a = size::achieved(m, &f.to_scene().unwrap()).unwrap().unwrap();
    assert!((a.median - mid).abs() < 0.02, "{name}: {a:?} vs {mid}");
    // The node count within 25 % of the estimate.
    let e = size::estimate(&f.to_scene().unwrap()).unwrap();
    let ratio = m.points.len() as f64 / e.nodes;
    eprintln!(
        "{name}: {} nodes, {:.0} estimated ({ratio:.3})",
        m.points.len(),
        e.nodes
    );
    assert!((0.75..=1.25).contains(&ratio), "{name}: {ratio}");
}

#[test]
fn the_issue_point_file_meshes_at_the_sizes_asked() {
    let f = scene_file::load(asset("sizes-point.ron")).unwrap();
    assert_eq!(
        f.sizes,
        vec![SizeObject::Near {
            at: Target::Point([0.5, 0.5]),
            h: 0.005
        }]
    );
    let m = mesh(&f);
    let c = DVec2::new(0.5, 0.5);
    check_fidelity("sizes-point", &m, &f, |p| {
        (0.005 + 0.3 * (p - c).length()).min(0.05)
    });
    // The finest edges are at the point: the shortest edge near it, the longest far away.
    let near = m.edges.iter().any(|e| {
        let (p, q) = (m.points[e[0] as usize], m.points[e[1] as usize]);
        (0.5 * (p + q) - c).length() < 0.02 && (p - q).length() < 0.009
    });
    assert!(near);
}

#[test]
fn the_issue_plate_file_meshes_at_the_sizes_asked() {
    let f = scene_file::load(asset("sizes-plate.ron")).unwrap();
    let m = mesh(&f);
    let hole = DVec2::new(0.5, 0.5);
    check_fidelity("sizes-plate", &m, &f, |p| {
        let near = 0.004 + 0.25 * ((p - hole).length() - 0.1).abs();
        let dx = (1.6 - p.x).max(p.x - 1.9).max(0.0);
        let dy = (0.2 - p.y).max(p.y - 0.8).max(0.0);
        let bx = 0.01 + 0.25 * dx.hypot(dy);
        near.min(bx).min(0.04)
    });
    assert!(m.tag_names.iter().any(|t| t == "hole"));
}

/// A drawn plate with a graded hole, meshed at the sizes asked (its local size is a
/// `Near(Label)` object).
#[test]
fn a_graded_drawing_meshes_at_the_sizes_asked() {
    let text = r#"(
        drawing: (
            primitives: [
                (label: "R1", shape: Rectangle(min: (0, 0), max: (2, 1))),
                (label: "C1", shape: Circle(center: (0.7, 0.5), radius: 0.15), h: 0.008),
            ],
            formula: "R1 - C1",
            grade: 0.25,
        ),
        h0: 0.05,
    )"#;
    let f = scene_file::parse(text).unwrap();
    let m = mesh(&f);
    let c = DVec2::new(0.7, 0.5);
    check_fidelity("graded drawing", &m, &f, |p| {
        (0.008 + 0.25 * ((p - c).length() - 0.15).abs()).min(0.05)
    });
}

#[test]
fn the_estimate_integrates_the_closed_forms() {
    // Uniform: 2 / (√3 h0²) nodes per unit area.
    let f = scene_file::parse(
        "(geometry: Rectangle(min: (0, 0), max: (2, 1)), h0: 0.02, bbox: (min: (0, 0), max: (2, 1)))",
    )
    .unwrap();
    let e = size::estimate(&f.to_scene().unwrap()).unwrap();
    let exact = 2.0 * 2.0 / (3f64.sqrt() * 0.02 * 0.02) + 4.0; // and the 4 fixed corners
    assert!(
        (e.nodes / exact - 1.0).abs() < 0.01,
        "{} vs {exact}",
        e.nodes
    );
    assert!((e.area - 2.0).abs() < 1e-9);
    // A disc of radius R with edges of h + g r out from its centre: N = ∫ 2πr · 2/(√3 (h+gr)²) dr
    // = 4π/(√3 g²) (ln((h+gR)/h) + h/(h+gR) - 1).
    let (h, g, r) = (0.004, 0.5, 0.8);
    let f = scene_file::parse(&format!(
        "(geometry: Circle(center: (0, 0), radius: {r}), h0: 10, bbox: (min: (-{r}, -{r}), max: ({r}, {r})), \
         sizes: [Near(at: Point((0, 0)), h: {h})], grade: {g})"
    ))
    .unwrap();
    let e = size::estimate(&f.to_scene().unwrap()).unwrap();
    let a = h + g * r;
    let exact = 4.0 * std::f64::consts::PI / (3f64.sqrt() * g * g) * ((a / h).ln() + h / a - 1.0);
    assert!(
        (e.nodes / exact - 1.0).abs() < 0.03,
        "{} vs {exact}",
        e.nodes
    );
    assert!((e.h_min - h).abs() < 1e-15);
    assert!((e.area - std::f64::consts::PI * r * r).abs() < 1e-3);
}

/// Random size objects: the field's slope is at most `grade` (sampled on segments), and on a
/// mesh the mean edge lengths at the two ends of an edge differ by at most about 1 + grade.
#[test]
fn the_grading_limit_holds_on_random_size_objects() {
    let mut state = 0x2545_f491_4f6c_dd1du64;
    let mut rnd = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    for case in 0..4 {
        let grade = 0.2 + 0.3 * rnd();
        let mut sizes = Vec::new();
        for _ in 0..6 {
            let h = 0.008 + 0.02 * rnd();
            if rnd() < 0.5 {
                sizes.push(SizeObject::Near {
                    at: Target::Point([rnd(), rnd()]),
                    h,
                });
            } else {
                let (x, y) = (0.8 * rnd(), 0.8 * rnd());
                sizes.push(SizeObject::Box {
                    min: [x, y],
                    max: [x + 0.2 * rnd() + 0.01, y + 0.2 * rnd() + 0.01],
                    h,
                });
            }
        }
        let mut f = SceneFile::new(
            Shape::rectangle(0.0, 1.0, 0.0, 1.0),
            0.06,
            kmg_core::BBox::new([0.0, 0.0], [1.0, 1.0]),
        );
        f.sizes = sizes;
        f.grade = Some(grade);
        let scene = f.to_scene().unwrap();
        let SizeFunction::Custom(field) = &scene.size else {
            panic!("size objects give a custom field")
        };
        // The absolute length's slope, on 2000 random short segments.
        let length = |p: DVec2| field.size(p) * scene.h0;
        for _ in 0..2000 {
            let p = DVec2::new(rnd(), rnd());
            let q = p + 0.01 * DVec2::new(rnd() - 0.5, rnd() - 0.5);
            let slope = (length(p) - length(q)).abs() / (p - q).length();
            assert!(
                slope <= grade * (1.0 + 1e-9),
                "case {case}: {slope} > {grade}"
            );
        }
        let m = mesh(&f);
        let (q99, max) = neighbour_ratios(&m);
        eprintln!("case {case}: grade {grade:.3}: neighbour ratio 99 % {q99:.3}, max {max:.3}");
        if case == 0 {
            f.sizes.clear();
            let m = mesh(&f);
            let (q, x) = neighbour_ratios(&m);
            eprintln!("uniform: 99 % {q:.3} max {x:.3}");
            assert!(q < 1.25 && x < 1.35, "uniform: {q} {x}");
        }
        // The mesh's own noise is about 1.2 at 99 % on a uniform mesh (measured below): the
        // size's grading adds at most its grade over the ~0.6 edge between two centroids.
        assert!(q99 <= 1.0 + grade + 0.1, "case {case}: {q99}");
        assert!(max <= 1.0 + grade + 0.35, "case {case}: {max}");
    }
}

fn unit_square(sizes: &str) -> SceneFile {
    scene_file::parse(&format!(
        "(geometry: Named(name: \"box\", shape: Rectangle(min: (0, 0), max: (1, 1))), h0: 0.05, \
         bbox: (min: (0, 0), max: (1, 1)), sizes: [{sizes}])"
    ))
    .unwrap()
}

#[test]
fn a_size_above_h0_warns() {
    let w = unit_square("Near(at: Point((0.5, 0.5)), h: 0.08)")
        .size_warnings()
        .unwrap();
    assert!(
        matches!(w[..], [SizeWarning::AboveH0 { index: 0, h, .. }] if h == 0.08),
        "{w:?}"
    );
    assert!(w[0].to_string().contains("no effect"));
    // One below h0 does not warn.
    let w = unit_square("Near(at: Point((0.5, 0.5)), h: 0.01)")
        .size_warnings()
        .unwrap();
    assert!(w.is_empty(), "{w:?}");
}

#[test]
fn a_box_outside_the_domain_warns() {
    // 2 away from the square: with grade 0.3 it asks for 0.01 + 0.6 > h0 at the domain.
    let w = unit_square("Box(min: (3, 0), max: (4, 1), h: 0.01)")
        .size_warnings()
        .unwrap();
    match &w[..] {
        [
            SizeWarning::OutsideDomain {
                index: 0,
                distance,
                effect: false,
                ..
            },
        ] => {
            assert!((distance - 2.0).abs() < 1e-9, "{distance}");
        }
        other => panic!("{other:?}"),
    }
    // Just outside: it still grades into the domain, and says so.
    let w = unit_square("Box(min: (1.05, 0), max: (1.5, 1), h: 0.01)")
        .size_warnings()
        .unwrap();
    assert!(
        matches!(w[..], [SizeWarning::OutsideDomain { effect: true, .. }]),
        "{w:?}"
    );
    // A point outside too; one inside or overlapping warns of nothing.
    let w = unit_square("Near(at: Point((2, 2)), h: 0.01)")
        .size_warnings()
        .unwrap();
    assert!(
        matches!(w[..], [SizeWarning::OutsideDomain { .. }]),
        "{w:?}"
    );
    let w = unit_square("Box(min: (0.9, 0.2), max: (1.5, 0.4), h: 0.01)")
        .size_warnings()
        .unwrap();
    assert!(w.is_empty(), "{w:?}");
    // The box outside does not shrink the mesher's h0: the mesh is the plain one's.
    let s = unit_square("Box(min: (3, 0), max: (4, 1), h: 0.01)")
        .to_scene()
        .unwrap();
    assert_eq!(s.h0, 0.05);
}

#[test]
fn a_size_below_what_the_memory_allows_warns() {
    // 1e-5 over the unit square: about 1.2e10 grid points, far past any memory.
    let w = unit_square("Near(at: Point((0.5, 0.5)), h: 0.00001)")
        .size_warnings()
        .unwrap();
    let limit = kmg_core::limits::memory_limit();
    match (&w[..], &limit) {
        ([SizeWarning::BelowMemory { h_allowed, .. }], Some(_)) => assert!(*h_allowed > 1e-5),
        ([], None) => {}
        (other, _) => panic!("{other:?} (limit {limit:?})"),
    }
    assert!(limit.is_some(), "this machine knows its memory");
}

#[test]
fn a_target_name_that_does_not_exist_is_an_error() {
    let text = "(geometry: Named(name: \"box\", shape: Rectangle(min: (0, 0), max: (1, 1))), h0: 0.05, \
                bbox: (min: (0, 0), max: (1, 1)),\n sizes: [Near(at: Part(\"hole\"), h: 0.01)])";
    let e = scene_file::parse(text).unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.contains("sizes/0") && msg.contains("\"hole\"") && msg.contains("box"),
        "{msg}"
    );
    assert_eq!(e.position().map(|p| p.0), Some(2), "{msg}");
    let text = text.replace("Part(\"hole\")", "Label(\"R1\")");
    let msg = scene_file::parse(&text).unwrap_err().to_string();
    assert!(msg.contains("needs a drawing"), "{msg}");
}

#[test]
fn bad_size_objects_are_refused_at_their_place() {
    for (sizes, what) in [
        ("Near(at: Point((0.5, 0.5)), h: -1)", "positive"),
        ("Box(min: (1, 0), max: (0, 1), h: 0.01)", "min < max"),
        ("Expr(\"x - 0.5\")", "positive and finite"),
    ] {
        let text = format!(
            "(geometry: Rectangle(min: (0, 0), max: (1, 1)), h0: 0.05, bbox: (min: (0, 0), max: (1, 1)), sizes: [{sizes}])"
        );
        let msg = scene_file::parse(&text).unwrap_err().to_string();
        assert!(
            msg.contains(what) && msg.contains("sizes/0"),
            "{sizes}: {msg}"
        );
    }
    let msg = scene_file::parse(
        "(geometry: Rectangle(min: (0, 0), max: (1, 1)), h0: 0.05, bbox: (min: (0, 0), max: (1, 1)), grade: -0.1)",
    )
    .unwrap_err()
    .to_string();
    assert!(msg.contains("grade"), "{msg}");
}

#[test]
fn a_typed_size_object_is_an_absolute_length() {
    let f = unit_square("Expr(\"0.01 + 0.2*x\")");
    let scene = f.to_scene().unwrap();
    // Its smallest value inside (at x ≈ 0) is the mesher's h0, to the sampling grid.
    assert!((scene.h0 - 0.01).abs() < 0.2 / 64.0, "{}", scene.h0);
    let SizeFunction::Custom(field) = &scene.size else {
        panic!()
    };
    let p = DVec2::new(0.1, 0.5);
    assert!((field.size(p) * scene.h0 - 0.03).abs() < 1e-12);
    let p = DVec2::new(0.9, 0.5);
    assert!(
        (field.size(p) * scene.h0 - 0.05).abs() < 1e-12,
        "h0 caps it"
    );
}

/// The drawing's local sizes became size objects: the plate drawn meshes bit for bit as with
/// the formula they always had, `min(h0, h + grade·|d_C1|) / min(h0, h)`, point by point.
#[test]
fn drawn_local_sizes_mesh_bit_for_bit_as_before() {
    let f = scene_file::load(asset("plate-drawn.ron")).unwrap();
    let scene = f.to_scene().unwrap();
    let c1 = Shape::circle([0.6, 0.5], 0.2);
    let mut old = scene.clone();
    old.size = SizeFunction::from_fn(move |p| {
        use kmg_core::Distance;
        0.06f64.min(0.03 + 0.3 * c1.distance(p).abs()) / 0.03
    });
    assert_eq!(old.h0, 0.03);
    let a = Mesher::new(scene).unwrap().run().unwrap().mesh;
    let b = Mesher::new(old).unwrap().run().unwrap().mesh;
    a.validate().unwrap();
    assert_eq!(a.points.len(), b.points.len());
    assert!(
        a.points
            .iter()
            .zip(&b.points)
            .all(|(p, q)| p.x.to_bits() == q.x.to_bits() && p.y.to_bits() == q.y.to_bits())
    );
    assert_eq!(a.triangles, b.triangles);
}

#[test]
fn scenes_without_size_objects_write_none() {
    let f = scene_file::load(asset("disc.ron")).unwrap();
    assert!(f.sizes.is_empty() && f.grade.is_none());
    let text = f.to_ron();
    assert!(!text.contains("sizes") && !text.contains("grade"), "{text}");
    let g = scene_file::load(asset("sizes-plate.ron")).unwrap();
    assert_eq!(scene_file::parse(&g.to_ron()).unwrap(), g);
}

/// Over the pairs of neighbouring triangles with no boundary node, the ratio of their mean
/// edge lengths (larger over smaller): its 99 % quantile and its largest.
fn neighbour_ratios(m: &Mesh) -> (f64, f64) {
    let mut b = vec![false; m.points.len()];
    for &k in &m.boundary_nodes {
        b[k as usize] = true;
    }
    let mean = |t: &[u32; 3]| {
        (0..3)
            .map(|k| (m.points[t[k] as usize] - m.points[t[(k + 1) % 3] as usize]).length())
            .sum::<f64>()
            / 3.0
    };
    let inner = |t: &[u32; 3]| t.iter().all(|&v| !b[v as usize]);
    let mut r = Vec::new();
    for (i, (t, nb)) in m.triangles.iter().zip(&m.neighbours).enumerate() {
        for &j in nb {
            if j != kmg_core::NO_NEIGHBOUR
                && (j as usize) > i
                && inner(t)
                && inner(&m.triangles[j as usize])
            {
                let (x, y) = (mean(t), mean(&m.triangles[j as usize]));
                r.push(x.max(y) / x.min(y));
            }
        }
    }
    r.sort_by(f64::total_cmp);
    (r[(r.len() - 1) * 99 / 100], r[r.len() - 1])
}
