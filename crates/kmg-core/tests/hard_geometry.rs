//! Issue 13's hard and large geometries: level sets that are not distances, large polygons
//! and unions meshed with the spatial index (the same mesh as without it), grids that
//! overflow, domains far from unit scale.

use kmg_core::{BBox, DVec2, Distance, Expression, MeshError, Mesher, Scene, Shape, generate};

/// The shape without its index (every query linear), to compare meshes against.
struct Linear(Shape);

impl Distance for Linear {
    fn distance(&self, p: DVec2) -> f64 {
        self.0.distance(p)
    }
    fn distance_many(&self, ps: &[DVec2], out: &mut Vec<f64>) {
        self.0.distance_many(ps, out);
    }
    fn distance_gradient(&self, p: DVec2, h: f64) -> (f64, DVec2) {
        self.0.distance_gradient(p, h)
    }
    fn boundary_tag(&self, p: DVec2) -> u32 {
        self.0.boundary_tag(p)
    }
    fn tag_names(&self) -> Vec<String> {
        self.0.tag_names()
    }
}

fn wavy(n: usize, r: f64) -> Vec<[f64; 2]> {
    (0..n)
        .map(|i| {
            let t = i as f64 / n as f64 * std::f64::consts::TAU;
            let rr = r * (1.0 + 0.2 * (7.0 * t).sin());
            [rr * t.cos(), rr * t.sin()]
        })
        .collect()
}

#[test]
fn a_level_set_ellipse_converges_with_good_quality() {
    // Not a distance: |∇d| runs from 1 (at x = ±2) to 10 (at y = ±0.2).
    let d = Expression::distance("(x/2)^2 + (y/0.2)^2 - 1").unwrap();
    let shape = Shape::Expr(d);
    let scene = Scene::new(shape.clone(), 0.05, BBox::new([-2.1, -0.3], [2.1, 0.3]));
    let r = generate(scene).unwrap();
    assert!(r.converged, "{:?}", r.stats);
    r.mesh.validate_on(&shape, &[], false).unwrap();
    let q = r.mesh.quality_stats();
    assert!(q.q_min >= 0.5, "q_min {}", q.q_min);
    // Every boundary node lies on the level set, not inside it.
    for &v in &r.mesh.boundary_nodes {
        let p = r.mesh.points[v as usize];
        assert!(
            shape.distance(p).abs() < 1e-6,
            "{p:?}: {}",
            shape.distance(p)
        );
    }
    // The area is the ellipse's, π·2·0.2, to the polygonal approximation's error.
    let area: f64 = r
        .mesh
        .triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| r.mesh.points[i as usize]);
            (b - a).perp_dot(c - a) / 2.0
        })
        .sum();
    let exact = std::f64::consts::PI * 0.4;
    assert!(
        (area - exact).abs() < 0.02 * exact,
        "area {area} vs {exact}"
    );
}

#[test]
fn a_large_polygon_meshes_as_without_the_index_bit_for_bit() {
    let shape = Shape::polygon(&wavy(2000, 1.0));
    assert!(shape.accelerated().is_some());
    let bbox = BBox::new([-1.3, -1.3], [1.3, 1.3]);
    let a = generate(Scene::new(shape.clone(), 0.2, bbox)).unwrap();
    let b = generate(Scene::new(Linear(shape.clone()), 0.2, bbox)).unwrap();
    a.mesh.validate_on(&shape, &[], false).unwrap();
    assert_eq!(a.mesh.triangles, b.mesh.triangles);
    assert_eq!(a.mesh.boundary_tags, b.mesh.boundary_tags);
    let bits = |m: &kmg_core::Mesh| -> Vec<u64> {
        m.points
            .iter()
            .flat_map(|p| [p.x.to_bits(), p.y.to_bits()])
            .collect()
    };
    assert_eq!(bits(&a.mesh), bits(&b.mesh));
    assert_eq!(a.stats.iterations, b.stats.iterations);
}

#[test]
fn a_union_of_many_circles_meshes_as_without_the_index_bit_for_bit() {
    let shape = Shape::Union(
        (0..200)
            .map(|k| {
                let t = k as f64 / 200.0 * std::f64::consts::TAU;
                Shape::circle([3.0 * t.cos(), 3.0 * t.sin()], 0.5 + 0.02 * (k % 3) as f64)
            })
            .collect(),
    );
    let bbox = BBox::new([-3.6, -3.6], [3.6, 3.6]);
    let a = generate(Scene::new(shape.clone(), 0.25, bbox)).unwrap();
    let b = generate(Scene::new(Linear(shape.clone()), 0.25, bbox)).unwrap();
    a.mesh.validate_on(&shape, &[], false).unwrap();
    assert!(a.converged);
    assert_eq!(a.mesh.triangles, b.mesh.triangles);
    assert_eq!(a.mesh.boundary_tags, b.mesh.boundary_tags);
    assert!(
        a.mesh
            .points
            .iter()
            .zip(&b.mesh.points)
            .all(|(p, q)| p.x.to_bits() == q.x.to_bits() && p.y.to_bits() == q.y.to_bits())
    );
}

#[test]
fn tiny_h0_and_huge_boxes_are_refused_for_what_they_are() {
    let disc = Shape::circle([0.0, 0.0], 1.0);
    let bbox = BBox::new([-1.0, -1.0], [1.0, 1.0]);
    let e = Mesher::new(Scene::new(disc.clone(), 1e-20, bbox))
        .err()
        .unwrap();
    assert!(
        matches!(
            e,
            MeshError::GridTooLarge {
                what: "start grid",
                ..
            }
        ),
        "{e}"
    );
    assert!(e.to_string().contains("larger h0"), "{e}");
    // A ±1e300 box at h0 = 0.1: too many points, not "the domain is empty".
    let huge = BBox::new([-1e300, -1e300], [1e300, 1e300]);
    let e = Mesher::new(Scene::new(disc.clone(), 0.1, huge))
        .err()
        .unwrap();
    assert!(matches!(e, MeshError::GridTooLarge { .. }), "{e}");
    // A box whose extent overflows (max - min = inf).
    let inf = BBox::new([-1e308, -1.0], [1e308, 1.0]);
    let e = Mesher::new(Scene::new(disc.clone(), 0.1, inf))
        .err()
        .unwrap();
    assert!(matches!(e, MeshError::GridTooLarge { .. }), "{e}");
    // The geometry-based size function's h0/2 grid is checked the same way.
    let scene =
        Scene::new(disc, 1e-20, bbox).with_size(kmg_core::SizeFunction::Geometric { alpha: 0.5 });
    assert!(Mesher::new(scene).is_err());
}

fn expr_size(text: &str, domain: &Shape) -> kmg_core::SizeFunction {
    let e = Expression::size(text).unwrap();
    let domain: std::sync::Arc<dyn Distance> = std::sync::Arc::new(domain.clone());
    kmg_core::SizeFunction::Custom(std::sync::Arc::new(kmg_core::size::ExprSize::new(
        e, domain,
    )))
}

#[test]
fn sizes_far_from_unit_scale_mesh_like_the_plain_forms() {
    let disc = Shape::circle([0.0, 0.0], 1.0);
    let bbox = BBox::new([-1.0, -1.0], [1.0, 1.0]);
    let mesh = |size: kmg_core::SizeFunction| {
        let r = generate(Scene::new(disc.clone(), 0.1, bbox).with_size(size)).unwrap();
        r.mesh.validate_on(&disc, &[], false).unwrap();
        assert!(r.converged);
        assert!(r.mesh.quality_stats().q_min >= 0.5);
        r.mesh
    };
    let plain = mesh(expr_size("1", &disc));
    for text in ["1e300", "1e-300"] {
        let m = mesh(expr_size(text, &disc));
        // A constant size: the same rejection (every ratio is 1) and the same mesh up to
        // the rounding of the desired lengths' scale.
        let (a, b) = (m.points.len() as f64, plain.points.len() as f64);
        assert!((a - b).abs() <= 0.02 * b, "{text}: {a} nodes vs {b}");
    }
    let graded = mesh(expr_size("1 + abs(x)", &disc));
    let tiny = mesh(expr_size("1e-200*(1 + abs(x))", &disc));
    let (a, b) = (tiny.points.len() as f64, graded.points.len() as f64);
    assert!((a - b).abs() <= 0.05 * b, "{a} nodes vs {b}");
    // α = 1e300: the geometry-based size is uniform at that scale.
    let huge = mesh(kmg_core::SizeFunction::Geometric { alpha: 1e300 });
    let uniform = mesh(kmg_core::SizeFunction::Uniform);
    let (a, b) = (huge.points.len() as f64, uniform.points.len() as f64);
    assert!((a - b).abs() <= 0.05 * b, "{a} nodes vs {b}");
    // A size varying by a factor beyond 1e150 is refused for what it is.
    let e = Mesher::new(
        Scene::new(disc.clone(), 0.1, bbox).with_size(expr_size("1e-200 + max(x, 0)", &disc)),
    )
    .err()
    .unwrap();
    assert!(
        e.to_string().contains("varies by more than a factor 1e150"),
        "{e}"
    );
}

#[test]
fn a_hole_smaller_than_h0_is_kept_by_refining_near_it() {
    let shape = Shape::rectangle(0.0, 1.0, 0.0, 1.0)
        .named("outer")
        .minus(Shape::circle([0.5, 0.5], 0.01).named("hole"));
    let bbox = BBox::new([0.0, 0.0], [1.0, 1.0]);
    let r = generate(Scene::new(shape.clone(), 0.05, bbox)).unwrap();
    r.mesh.validate_on(&shape, &[], false).unwrap();
    assert!(r.converged);
    assert!(r.mesh.quality_stats().q_min >= 0.5);
    // The hole has boundary edges, every one of them on the circle and tagged "hole".
    let names = shape.tag_names();
    let hole = names.iter().position(|n| n == "hole").unwrap() as u32;
    let on_hole: Vec<usize> = (0..r.mesh.boundary_edges.len())
        .filter(|&k| r.mesh.boundary_tags[k] == hole)
        .collect();
    assert!(on_hole.len() >= 5, "{} edges on the hole", on_hole.len());
    for &k in &on_hole {
        for v in r.mesh.boundary_edges[k] {
            let p = r.mesh.points[v as usize];
            assert!(
                ((p - DVec2::new(0.5, 0.5)).length() - 0.01).abs() < 1e-6,
                "{p:?}"
            );
        }
    }
    // Far from the hole the edges keep their length (about h0).
    let far = r
        .mesh
        .points
        .iter()
        .filter(|p| (**p - DVec2::new(0.5, 0.5)).length() > 0.3)
        .count();
    assert!(far < 600, "{far} nodes far from the hole");
    // With a custom size function the same: refined near the hole.
    let graded = Scene::new(shape.clone(), 0.05, bbox)
        .with_size(kmg_core::SizeFunction::from_fn(|p: DVec2| 1.0 + p.x));
    let g = generate(graded).unwrap();
    g.mesh.validate_on(&shape, &[], false).unwrap();
    assert!(g.mesh.boundary_tags.iter().filter(|&&t| t == hole).count() >= 5);
    // With the geometry-based size function it is refused, naming the part.
    let scene =
        Scene::new(shape, 0.05, bbox).with_size(kmg_core::SizeFunction::Geometric { alpha: 0.5 });
    let e = Mesher::new(scene).err().unwrap();
    assert!(matches!(e, MeshError::FeatureLost { .. }), "{e}");
    assert!(e.to_string().contains("\"hole\""), "{e}");
}
