//! Hard and large geometries: level sets that are not distances, large polygons
//! and unions meshed with the spatial index (the same mesh as without it), grids that
//! overflow, domains far from unit scale, fixed corners sharper than q_min allows (the
//! crescent), named parts the mesh would lose.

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

// ---- Sharp corners ----

use kmg_core::mesher::corner_bound::{
    ACCEPT_FRACTION, below_60_degrees, chord_angle, corner_bound, corner_directions,
};
use kmg_core::quality::triangle_quality;
use kmg_core::{Params, Schedule};

/// The triangle with apex `theta` at the origin and legs `l1`, `l2`.
fn wedge_triangle(theta: f64, l1: f64, l2: f64) -> [DVec2; 3] {
    [
        DVec2::ZERO,
        DVec2::new(l1, 0.0),
        DVec2::new(l2 * theta.cos(), l2 * theta.sin()),
    ]
}

/// The closed formula of the isosceles triangle's quality with apex `theta`:
/// `8 sin(A/2) sin(B/2) sin(C/2)` with `B = C = (π − θ)/2`.
fn isosceles_formula(theta: f64) -> f64 {
    let s = ((std::f64::consts::PI - theta) / 4.0).sin();
    8.0 * (theta / 2.0).sin() * s * s
}

/// The ccw angle from `u` to `v` in `[0, 2π)` (the test may use trigonometry).
fn ccw_angle(u: DVec2, v: DVec2) -> f64 {
    let a = u.perp_dot(v).atan2(u.dot(v));
    if a < 0.0 {
        a + std::f64::consts::TAU
    } else {
        a
    }
}

#[test]
fn the_corner_bound_is_the_isosceles_triangles_quality() {
    for deg in [1.0f64, 5.0, 10.0, 14.0, 20.0, 30.0, 45.0, 59.0, 60.0] {
        let theta = deg.to_radians();
        let (u, v) = (DVec2::X, DVec2::new(theta.cos(), theta.sin()));
        let q = isosceles_formula(theta);
        assert!((corner_bound(u, v) - q).abs() < 1e-12, "{deg}°");
        // The chord gives the angle back.
        assert!((chord_angle(u, v) - theta).abs() < 1e-5, "{deg}°");
        if deg < 60.0 {
            assert!(below_60_degrees(u, v), "{deg}°");
        }
        assert!(!below_60_degrees(v, u), "{deg}° clockwise");
        // No other triangle with that angle does better.
        for l2 in [0.3, 0.7, 0.9, 0.99, 1.01, 1.5, 3.0] {
            let [a, b, c] = wedge_triangle(theta, 1.0, l2);
            assert!(
                triangle_quality(a, b, c) <= q + 1e-12,
                "{deg}° legs 1, {l2}"
            );
        }
    }
    // 14°: about 0.428, below the default q_min 0.5; 60°: the equilateral triangle.
    let t = 14f64.to_radians();
    let b14 = corner_bound(DVec2::X, DVec2::new(t.cos(), t.sin()));
    assert!((b14 - 0.4281).abs() < 1e-3, "{b14}");
    // Past 60° the dot product says so.
    let t = 61f64.to_radians();
    assert!(!below_60_degrees(DVec2::X, DVec2::new(t.cos(), t.sin())));
}

#[test]
fn the_interior_angle_is_measured_from_the_distance() {
    let rho = 1e-4;
    let angle = |d: &dyn Distance, p: DVec2| {
        let (u, v) = corner_directions(d, p, rho).unwrap();
        assert!((u.length() - 1.0).abs() < 1e-14 && (v.length() - 1.0).abs() < 1e-14);
        ccw_angle(u, v).to_degrees()
    };
    let square = Shape::rectangle(0.0, 1.0, 0.0, 1.0);
    let a = angle(&square, DVec2::new(1.0, 1.0));
    assert!((a - 90.0).abs() < 1e-6, "{a}");
    // A 25° polygon vertex; the chord's angle is the same.
    let t = 25f64.to_radians();
    let tri = Shape::polygon(&[[0.0, 0.0], [1.0, 0.0], [t.cos(), t.sin()]]);
    let a = angle(&tri, DVec2::ZERO);
    assert!((a - 25.0).abs() < 1e-6, "{a}");
    let (u, v) = corner_directions(&tri, DVec2::ZERO, rho).unwrap();
    assert!((chord_angle(u, v).to_degrees() - 25.0).abs() < 1e-4);
    assert!(below_60_degrees(u, v));
    // A typed level set (|∇d| != 1): the same angle.
    let d = Expression::distance("max(-y, y - x*tan(25*pi/180))").unwrap();
    let a = angle(&Shape::Expr(d), DVec2::ZERO);
    assert!((a - 25.0).abs() < 1e-6, "{a}");
    // A reflex corner (an L's inner corner): 270°, not below 60°.
    let l = Shape::polygon(&[
        [0.0, 0.0],
        [2.0, 0.0],
        [2.0, 1.0],
        [1.0, 1.0],
        [1.0, 2.0],
        [0.0, 2.0],
    ]);
    let a = angle(&l, DVec2::new(1.0, 1.0));
    assert!((a - 270.0).abs() < 1e-6, "{a}");
    let (u, v) = corner_directions(&l, DVec2::new(1.0, 1.0), rho).unwrap();
    assert!(!below_60_degrees(u, v));
    // On a smooth boundary: 180°; inside or outside: none.
    let disc = Shape::circle([0.0, 0.0], 1.0);
    let a = angle(&disc, DVec2::new(1.0, 0.0));
    assert!((a - 180.0).abs() < 0.01, "{a}");
    assert!(corner_directions(&disc, DVec2::ZERO, rho).is_none());
    assert!(corner_directions(&disc, DVec2::new(2.0, 0.0), rho).is_none());
}

/// The crescent: the unit disc minus the disc of radius 0.8 centred at (a, 0), with `a`
/// chosen for horn tips of `deg` degrees; its shape, tips and exact area.
struct Crescent {
    shape: Shape,
    a: f64,
    tip: DVec2,
    area: f64,
}

fn crescent(deg: f64) -> Crescent {
    let (r, theta) = (0.8f64, deg.to_radians());
    // At a tip the two radii meet at the crescent's angle: a² = 1 + r² - 2r cos θ.
    let a = (1.0 + r * r - 2.0 * r * theta.cos()).sqrt();
    let x = (1.0 - r * r + a * a) / (2.0 * a);
    let tip = DVec2::new(x, (1.0 - x * x).sqrt());
    // The lens both discs share: the unit disc's cap beyond x plus the small disc short of it.
    let cap = |rr: f64, h: f64| rr * rr * (h / rr).acos() - h * (rr * rr - h * h).sqrt();
    let lens = cap(1.0, x) + std::f64::consts::PI * r * r - cap(r, x - a);
    Crescent {
        shape: Shape::circle([0.0, 0.0], 1.0).minus(Shape::circle([a, 0.0], r)),
        a,
        tip,
        area: std::f64::consts::PI - lens,
    }
}

/// The area of `{x > x0}` ∩ the triangle.
fn clipped_area(tri: [DVec2; 3], x0: f64) -> f64 {
    let mut poly: Vec<DVec2> = Vec::new();
    for k in 0..3 {
        let (p, q) = (tri[k], tri[(k + 1) % 3]);
        if p.x > x0 {
            poly.push(p);
        }
        if (p.x > x0) != (q.x > x0) {
            let s = (x0 - p.x) / (q.x - p.x);
            poly.push(p + (q - p) * s);
        }
    }
    let n = poly.len();
    (0..n)
        .map(|i| poly[i].perp_dot(poly[(i + 1) % n]))
        .sum::<f64>()
        / 2.0
}

fn mesh_crescent(deg: f64, h0: f64, schedule: Schedule) {
    mesh_crescent_sized(deg, h0, schedule, kmg_core::SizeFunction::Uniform);
}

fn mesh_crescent_sized(deg: f64, h0: f64, schedule: Schedule, size: kmg_core::SizeFunction) {
    let c = crescent(deg);
    let fixed = [[c.tip.x, c.tip.y], [c.tip.x, -c.tip.y]];
    let scene = Scene::new(c.shape.clone(), h0, BBox::new([-1.0, -1.0], [1.0, 1.0]))
        .with_fixed(&fixed)
        .with_size(size)
        .with_params(Params::default().with_schedule(schedule));
    let q_min = scene.params.q_min;
    let r = generate(scene).unwrap();
    let fixed_pts = [DVec2::from(fixed[0]), DVec2::from(fixed[1])];
    r.mesh.validate_on(&c.shape, &fixed_pts, false).unwrap();
    assert!(r.converged, "{:?}", r.stats);
    // Both tips reported, with their angle and bound.
    let bound = {
        let [a, b, t] = wedge_triangle(deg.to_radians(), 1.0, 1.0);
        triangle_quality(a, b, t)
    };
    let corners = r.sharp_corners();
    assert_eq!(corners.len(), 2, "{corners:?}");
    for (k, s) in corners.iter().enumerate() {
        assert_eq!(s.index, k);
        assert_eq!(DVec2::new(s.x, s.y), fixed_pts[k]);
        assert!((s.angle_deg - deg).abs() < 0.05, "{s:?}");
        assert!((s.bound - bound).abs() < 2e-3, "{s:?} vs {bound}");
    }
    // The quality: the tips' triangles from a fraction of the bound, every other from q_min.
    let q = r.mesh.qualities();
    let floor = q_min.min(ACCEPT_FRACTION * bound) - 1e-3;
    for (t, &qt) in r.mesh.triangles.iter().zip(&q) {
        if t.iter().any(|&v| v < 2) {
            assert!(qt >= floor, "tip triangle q {qt} < {floor}");
        } else {
            assert!(qt >= q_min, "triangle {t:?} off the tips: q {qt}");
        }
    }
    assert!(r.mesh.quality_stats().q_min >= floor);
    // Both horns keep their area: the mesh right of x0, upper and lower, against the exact
    // area between the two circles there.
    let x0 = 0.5;
    let thickness = |x: f64| (1.0 - x * x).sqrt() - (0.64 - (x - c.a) * (x - c.a)).max(0.0).sqrt();
    let n = 20_000;
    let dx = (c.tip.x - x0) / n as f64;
    let horn: f64 = (0..n)
        .map(|i| thickness(x0 + (i as f64 + 0.5) * dx).max(0.0) * dx)
        .sum();
    let (mut upper, mut lower, mut total) = (0.0, 0.0, 0.0);
    for t in &r.mesh.triangles {
        let tri = t.map(|v| r.mesh.points[v as usize]);
        total += (tri[1] - tri[0]).perp_dot(tri[2] - tri[0]) / 2.0;
        let a = clipped_area(tri, x0);
        if tri.iter().map(|p| p.y).sum::<f64>() > 0.0 {
            upper += a;
        } else {
            lower += a;
        }
    }
    for (name, got) in [("upper", upper), ("lower", lower)] {
        assert!(
            (got - horn).abs() < 0.03 * horn,
            "{name} horn: area {got} vs {horn}"
        );
    }
    assert!(
        (total - c.area).abs() < 0.01 * c.area,
        "area {total} vs {}",
        c.area
    );
}

#[test]
fn a_crescent_with_14_degree_tips_converges_with_the_paper_schedule() {
    mesh_crescent(14.0, 0.05, Schedule::Paper);
}

#[test]
fn a_crescent_with_14_degree_tips_converges_with_the_multilevel_schedule() {
    mesh_crescent(14.0, 0.05, Schedule::Multilevel);
}

#[test]
fn crescents_from_10_to_20_degrees_converge() {
    for (deg, h0) in [(10.0, 0.05), (14.0, 0.1), (14.0, 0.03), (20.0, 0.05)] {
        mesh_crescent(deg, h0, Schedule::Paper);
    }
}

#[test]
fn a_crescent_with_a_graded_or_geometry_based_size_converges() {
    mesh_crescent_sized(
        14.0,
        0.05,
        Schedule::Paper,
        kmg_core::SizeFunction::from_fn(|p: DVec2| 1.0 + 0.5 * (p.x + 1.0)),
    );
    mesh_crescent_sized(
        14.0,
        0.05,
        Schedule::Paper,
        kmg_core::SizeFunction::Geometric { alpha: 0.5 },
    );
}

#[test]
fn corners_of_60_degrees_and_more_are_not_reported() {
    let t = 60f64.to_radians();
    let tri = [[0.0, 0.0], [1.0, 0.0], [t.cos(), t.sin()]];
    let shape = Shape::polygon(&tri);
    let r = generate(
        Scene::new(shape.clone(), 0.1, BBox::new([0.0, 0.0], [1.0, 1.0])).with_fixed(&tri),
    )
    .unwrap();
    assert!(r.converged);
    assert!(r.sharp_corners().is_empty(), "{:?}", r.sharp_corners());
    let square = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
    let r = generate(
        Scene::new(
            Shape::rectangle(0.0, 1.0, 0.0, 1.0),
            0.1,
            BBox::new([0.0, 0.0], [1.0, 1.0]),
        )
        .with_fixed(&square),
    )
    .unwrap();
    assert!(r.sharp_corners().is_empty());
    // The paper's examples have none either.
    for e in kmg_core::examples::EXAMPLES {
        let scene = kmg_core::examples::scene(e.name).unwrap();
        let s = kmg_core::mesher::corner_bound::sharp_corners(
            &*scene.geometry,
            &scene.fixed,
            scene.bbox,
            scene.params.q_min,
        );
        assert!(s.is_empty(), "{}: {s:?}", e.name);
    }
}

// ---- Named parts lost ----

#[test]
fn a_named_part_outside_an_intersection_is_an_error_naming_it() {
    // The disc contains the square: its boundary is nowhere on the domain's.
    let shape = Shape::Intersection(vec![
        Shape::rectangle(0.0, 1.0, 0.0, 1.0).named("box"),
        Shape::circle([0.5, 0.5], 2.0).named("cap"),
    ]);
    let bbox = BBox::new([0.0, 0.0], [1.0, 1.0]);
    let e = generate(Scene::new(shape, 0.1, bbox)).err().unwrap();
    assert!(
        matches!(&e, MeshError::PartLost { name, .. } if name == "cap"),
        "{e}"
    );
    assert!(e.to_string().contains("\"cap\""), "{e}");
    // Unnamed, the same domain meshes: automatic names are no parts.
    let shape = Shape::Intersection(vec![
        Shape::rectangle(0.0, 1.0, 0.0, 1.0),
        Shape::circle([0.5, 0.5], 2.0),
    ]);
    let r = generate(Scene::new(shape.clone(), 0.1, bbox)).unwrap();
    r.mesh.validate_on(&shape, &[], false).unwrap();
    // A named part that is swallowed by a union: lost, named.
    let shape = Shape::Union(vec![
        Shape::rectangle(0.0, 1.0, 0.0, 1.0).named("plate"),
        Shape::circle([0.5, 0.5], 0.2).named("boss"),
    ]);
    let e = generate(Scene::new(shape, 0.1, bbox)).err().unwrap();
    assert!(
        matches!(&e, MeshError::PartLost { name, .. } if name == "boss"),
        "{e}"
    );
}

#[test]
fn every_example_still_meshes_with_its_parts() {
    for e in kmg_core::examples::EXAMPLES {
        let mut scene = kmg_core::examples::scene(e.name).unwrap();
        scene.h0 = scene.h0.max(0.05);
        let r = generate(scene.clone()).unwrap_or_else(|err| panic!("{}: {err}", e.name));
        r.mesh
            .validate_on(&*scene.geometry, &scene.fixed, false)
            .unwrap_or_else(|err| panic!("{}: {err}", e.name));
    }
}

#[test]
fn a_drawings_labels_are_no_parts_but_its_users_names_are() {
    use kmg_core::drawing::{Drawing, Primitive, PrimitiveShape};
    let rect = Primitive::new(
        "R1",
        PrimitiveShape::Rectangle {
            min: [0.0, 0.0],
            max: [1.0, 1.0],
        },
    );
    let circle = |center: [f64; 2]| {
        Primitive::new(
            "C1",
            PrimitiveShape::Circle {
                center,
                radius: 0.2,
            },
        )
    };
    let bbox = BBox::new([0.0, 0.0], [1.0, 1.0]);
    // R1 + C1 with C1 inside R1 (mid-edit in the studio): C1's boundary is nowhere on the
    // domain's, but "C1" is only a label: the square meshes.
    let d = Drawing::new(vec![rect.clone(), circle([0.5, 0.5])]);
    let g = d.geometry().unwrap();
    assert!(g.tag_names().contains(&"C1".to_owned()));
    assert!(g.user_names().is_empty(), "{:?}", g.user_names());
    let r = generate(Scene::new(g.clone(), 0.1, bbox)).unwrap();
    r.mesh.validate_on(&g, &[], false).unwrap();
    // R1 − C1 with C1 outside R1: the same unnamed, meshes …
    let mut d = Drawing::new(vec![rect.clone(), circle([2.0, 0.5])]);
    d.formula = "R1 - C1".into();
    let g = d.geometry().unwrap();
    let r = generate(Scene::new(g.clone(), 0.1, bbox)).unwrap();
    r.mesh.validate_on(&g, &[], false).unwrap();
    // … but named "hole" by the user, the lost hole is an error naming it.
    d.primitives[1].name = "hole".into();
    let g = d.geometry().unwrap();
    assert_eq!(g.user_names(), vec!["hole".to_owned()]);
    let e = generate(Scene::new(g, 0.1, bbox)).err().unwrap();
    assert!(
        matches!(&e, MeshError::PartLost { name, .. } if name == "hole"),
        "{e}"
    );
    assert!(e.to_string().contains("\"hole\""), "{e}");
    // A side the user named counts too; the other sides (R1.bottom …) do not.
    let mut d = Drawing::new(vec![rect.with_side_name(2, "lid"), circle([0.5, 0.5])]);
    d.formula = "R1 + C1".into();
    let g = d.geometry().unwrap();
    assert_eq!(g.user_names(), vec!["lid".to_owned()]);
    let r = generate(Scene::new(g.clone(), 0.1, bbox)).unwrap();
    r.mesh.validate_on(&g, &[], false).unwrap();
}

#[test]
fn two_nodes_on_one_point_get_no_force_instead_of_nan() {
    // Found by a sweep of h0 × seed over the examples: at h0 = 0.025·3 (not 0.075 exactly)
    // with seed 2, two nodes of the holes meet between rebuilds; their bar of length 0 gave
    // the force 0·∞ = NaN, and the next rebuild failed with "triangulation failed: NAN".
    for schedule in [kmg_core::Schedule::Paper, kmg_core::Schedule::Multilevel] {
        let mut scene = kmg_core::examples::scene("holes")
            .unwrap()
            .with_h0(0.025 * 3.0);
        scene.params.seed = 2;
        scene.params.schedule = schedule;
        let geometry = scene.geometry.clone();
        let fixed = scene.fixed.clone();
        let r = generate(scene).unwrap_or_else(|e| panic!("{schedule:?}: {e}"));
        assert!(r.converged, "{schedule:?}: {:?}", r.stats);
        assert!(r.mesh.points.iter().all(|p| p.is_finite()));
        r.mesh.validate_on(&*geometry, &fixed, false).unwrap();
    }
}
