//! Geometry as signed distance functions: `d(p) < 0` inside, `> 0` outside, `0` on the boundary.
//!
//! [`Distance`] is the trait every geometry implements; [`Shape`] is a tree of the paper's
//! primitives (circle, distmesh's rectangle, polygon, half-plane, ellipse) combined with union,
//! difference, intersection and transforms, and leaves that are typed expressions
//! ([`crate::expr::Expression`]); [`FnDistance`] wraps any Rust closure.

use glam::{DAffine2, DVec2};
use serde::{Deserialize, Deserializer, Serialize};

pub mod domain_box;
mod gradient;
pub(crate) mod index;
pub(crate) mod walk;

pub use crate::distance::{
    Distance, FnDistance, dcircle, ddiff, dellipse, dintersect, dpolygon, drectangle, dunion,
    from_fn, polygon_nearest, segment_closest, segment_distance_sq,
};
use crate::error::GeometryError;
use crate::expr::{ExprKind, Expression};
use walk::{Node, decide, wins_difference, wins_intersection, wins_union};

/// A geometry tree: the paper's primitives, boolean operations and transforms.
///
/// Every node of the tree may carry a name through [`Shape::Named`]; the primitives are the
/// leaves, numbered depth-first, and a boundary edge's tag is the leaf active at its midpoint.
///
/// Deserialising checks each node's own parameters (as [`Shape::check`] does), so a reader
/// with positions (RON) reports a bad node where it is written.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub enum Shape {
    /// Disc of the given centre and radius.
    Circle {
        /// Centre.
        center: [f64; 2],
        /// Radius, > 0.
        radius: f64,
    },
    /// Axis-aligned rectangle `[x1, x2] × [y1, y2]` with distmesh's `drectangle` distance.
    Rectangle {
        /// Lower-left corner.
        min: [f64; 2],
        /// Upper-right corner.
        max: [f64; 2],
    },
    /// Axis-aligned ellipse.
    Ellipse {
        /// Centre.
        center: [f64; 2],
        /// Semi-axes along x and y, both > 0.
        radii: [f64; 2],
    },
    /// Simple closed polygon (at least three vertices, not crossing itself).
    Polygon {
        /// The vertices in order (either orientation); the last connects to the first.
        vertices: Vec<[f64; 2]>,
    },
    /// Half-plane `{ p : (p - point) · normal < 0 }`: `normal` points out of the domain.
    HalfPlane {
        /// A point on the boundary line.
        point: [f64; 2],
        /// Outward normal (need not be unit length, must be non-zero).
        normal: [f64; 2],
    },
    /// Union of the children (min of their distances).
    Union(Vec<Shape>),
    /// Intersection of the children (max of their distances).
    Intersection(Vec<Shape>),
    /// The first shape minus the second (`max(d1, -d2)`).
    Difference(Box<Shape>, Box<Shape>),
    /// The shape moved by `offset`.
    Translate {
        /// Translation.
        offset: [f64; 2],
        /// The shape moved.
        shape: Box<Shape>,
    },
    /// The shape rotated by `angle` radians counter-clockwise about `center`.
    Rotate {
        /// Angle in radians.
        angle: f64,
        /// Centre of rotation.
        #[serde(default)]
        center: [f64; 2],
        /// The shape rotated.
        shape: Box<Shape>,
    },
    /// The shape scaled by `factor` about the origin (distances scale too).
    Scale {
        /// Scale factor, > 0.
        factor: f64,
        /// The shape scaled.
        shape: Box<Shape>,
    },
    /// A name for a subtree; boundary tags of the leaves below take this name.
    Named {
        /// The name, as it will appear in boundary tags and exported physical groups.
        name: String,
        /// The shape named.
        shape: Box<Shape>,
    },
    /// A typed distance function `d(x, y)` (one boundary tag), e.g.
    /// `Expr("max(sqrt(x^2+y^2)-1, -y)")`.
    Expr(Expression),
}

/// The serde mirror of [`Shape`]: `Shape`'s `Deserialize` reads this, then checks the node.
/// Keep it variant for variant equal to `Shape`.
#[derive(Deserialize)]
#[serde(remote = "Shape", rename = "Shape")]
#[serde(deny_unknown_fields)]
enum ShapeDef {
    Circle {
        center: [f64; 2],
        radius: f64,
    },
    Rectangle {
        min: [f64; 2],
        max: [f64; 2],
    },
    Ellipse {
        center: [f64; 2],
        radii: [f64; 2],
    },
    Polygon {
        vertices: Vec<[f64; 2]>,
    },
    HalfPlane {
        point: [f64; 2],
        normal: [f64; 2],
    },
    Union(Vec<Shape>),
    Intersection(Vec<Shape>),
    Difference(Box<Shape>, Box<Shape>),
    Translate {
        offset: [f64; 2],
        shape: Box<Shape>,
    },
    Rotate {
        angle: f64,
        #[serde(default)]
        center: [f64; 2],
        shape: Box<Shape>,
    },
    Scale {
        factor: f64,
        shape: Box<Shape>,
    },
    Named {
        name: String,
        shape: Box<Shape>,
    },
    Expr(Expression),
}

impl<'de> Deserialize<'de> for Shape {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let shape = ShapeDef::deserialize(d)?;
        shape.check_node().map_err(serde::de::Error::custom)?;
        Ok(shape)
    }
}

#[inline]
fn v(a: [f64; 2]) -> DVec2 {
    DVec2::new(a[0], a[1])
}

impl Shape {
    /// A disc.
    pub fn circle(center: [f64; 2], radius: f64) -> Self {
        Shape::Circle { center, radius }
    }
    /// A rectangle `[x1, x2] × [y1, y2]`.
    pub fn rectangle(x1: f64, x2: f64, y1: f64, y2: f64) -> Self {
        Shape::Rectangle {
            min: [x1, y1],
            max: [x2, y2],
        }
    }
    /// A polygon through the given vertices.
    pub fn polygon(vertices: &[[f64; 2]]) -> Self {
        Shape::Polygon {
            vertices: vertices.to_vec(),
        }
    }
    /// `self \ other`.
    pub fn minus(self, other: Shape) -> Self {
        Shape::Difference(Box::new(self), Box::new(other))
    }
    /// Gives this subtree a name.
    pub fn named(self, name: &str) -> Self {
        Shape::Named {
            name: name.to_owned(),
            shape: Box::new(self),
        }
    }
    /// Moves the shape by `offset`.
    pub fn translated(self, offset: [f64; 2]) -> Self {
        Shape::Translate {
            offset,
            shape: Box::new(self),
        }
    }

    /// Checks the parameters of every node: finite numbers, positive radii and scale factors,
    /// non-empty rectangles, polygons with at least three distinct vertices that do not cross.
    pub fn check(&self) -> Result<(), GeometryError> {
        self.check_at("geometry")
    }

    fn check_at(&self, path: &str) -> Result<(), GeometryError> {
        self.check_node().map_err(|what| GeometryError::Invalid {
            path: path.to_owned(),
            what,
        })?;
        for (step, child) in self.node().children() {
            child.check_at(&format!("{path}/{step}"))?;
        }
        Ok(())
    }

    /// Checks this node's own parameters (not its children's).
    fn check_node(&self) -> Result<(), String> {
        let bad = |what: String| Err(what);
        let finite = |a: &[f64]| a.iter().all(|x| x.is_finite());
        match self {
            Shape::Circle { center, radius } => {
                if !finite(center) || !radius.is_finite() || *radius <= 0.0 {
                    return bad(format!(
                        "circle radius must be a positive finite number, got {radius}"
                    ));
                }
            }
            Shape::Rectangle { min, max } => {
                if !finite(min) || !finite(max) || min[0] >= max[0] || min[1] >= max[1] {
                    return bad(format!(
                        "rectangle needs min < max, got min {min:?} max {max:?}"
                    ));
                }
            }
            Shape::Ellipse { center, radii } => {
                if !finite(center) || !finite(radii) || radii[0] <= 0.0 || radii[1] <= 0.0 {
                    return bad(format!("ellipse radii must be positive, got {radii:?}"));
                }
            }
            Shape::Polygon { vertices } => {
                if vertices.len() < 3 {
                    return bad(format!(
                        "polygon needs at least 3 vertices, got {}",
                        vertices.len()
                    ));
                }
                if !vertices.iter().all(|p| finite(p)) {
                    return bad("polygon vertex is not a finite number".to_owned());
                }
                let pts: Vec<DVec2> = vertices.iter().map(|&a| v(a)).collect();
                if let Some((i, j)) = polygon_crossing(&pts) {
                    return bad(format!("polygon edges {i} and {j} cross or touch"));
                }
                let area = polygon_area(&pts);
                if area.abs() <= 0.0 {
                    return bad("polygon has zero area".to_owned());
                }
            }
            Shape::HalfPlane { point, normal } => {
                if !finite(point) || !finite(normal) || v(*normal).length_squared() == 0.0 {
                    return bad("half-plane needs a finite non-zero normal".to_owned());
                }
            }
            Shape::Union(children) | Shape::Intersection(children) => {
                if children.is_empty() {
                    return bad("union or intersection with no shapes".to_owned());
                }
            }
            Shape::Difference(..) => {}
            Shape::Translate { offset, .. } => {
                if !finite(offset) {
                    return bad("translation is not finite".to_owned());
                }
            }
            Shape::Rotate { angle, center, .. } => {
                if !angle.is_finite() || !finite(center) {
                    return bad("rotation is not finite".to_owned());
                }
            }
            Shape::Scale { factor, .. } => {
                if !factor.is_finite() || *factor <= 0.0 {
                    return bad(format!("scale factor must be positive, got {factor}"));
                }
            }
            Shape::Named { name, .. } => {
                if name.is_empty() {
                    return bad("a name must not be empty".to_owned());
                }
            }
            Shape::Expr(e) => {
                if e.kind() != ExprKind::Distance {
                    return bad(format!(
                        "expression {:?} is a size function, not a distance function",
                        e.text()
                    ));
                }
            }
        }
        Ok(())
    }

    /// Signed distance and the index of the leaf (primitive) that determines it.
    ///
    /// Rectangles and polygons count one leaf per side, so the sides can be told apart.
    pub fn distance_tagged(&self, p: DVec2) -> (f64, u32) {
        let mut next = 0u32;
        self.eval(p, &mut next)
    }

    pub(crate) fn leaf_count(&self) -> u32 {
        let mut n = 0;
        walk::leaves(self, &mut |l| n += walk::pieces(l.shape));
        n
    }

    pub(crate) fn eval(&self, p: DVec2, next: &mut u32) -> (f64, u32) {
        match self.node() {
            Node::Leaf(leaf) => {
                let id = *next;
                *next += walk::pieces(leaf);
                let (d, piece) = leaf_distance(leaf, p);
                (d, id + piece)
            }
            Node::Union(c) => decide(true, c.len(), 0, |i| c[i].eval(p, next)),
            Node::Intersection(c) => decide(false, c.len(), 0, |i| c[i].eval(p, next)),
            Node::Difference(a, b) => {
                let ra = a.eval(p, next);
                let rb = b.eval(p, next);
                if wins_difference(ra.0, rb.0) {
                    (-rb.0, rb.1)
                } else {
                    ra
                }
            }
            Node::Placed(place, shape) => {
                let (d, id) = shape.eval(place.point_in(p), next);
                (place.distance_out(d), id)
            }
            Node::Named(_, shape) => shape.eval(p, next),
        }
    }

    /// The signed distance at every point of `ps`, into `out` (same length): the batch form
    /// of [`Shape::distance_tagged`]`.0`, equal to it bit for bit. Expression leaves are
    /// evaluated a batch at a time.
    pub(crate) fn eval_many(&self, ps: &[DVec2], out: &mut [f64]) {
        match self.node() {
            Node::Leaf(Shape::Expr(e)) => {
                let mut v = Vec::new();
                e.eval_many(ps, &mut v, None);
                out.copy_from_slice(&v);
            }
            Node::Leaf(leaf) => {
                for (o, &p) in out.iter_mut().zip(ps) {
                    *o = leaf_distance(leaf, p).0;
                }
            }
            node @ (Node::Union(children) | Node::Intersection(children)) => {
                let union = matches!(node, Node::Union(_));
                out.fill(if union {
                    f64::INFINITY
                } else {
                    f64::NEG_INFINITY
                });
                let mut tmp = vec![0.0; ps.len()];
                for c in children {
                    c.eval_many(ps, &mut tmp);
                    for (best, &r) in out.iter_mut().zip(&tmp) {
                        let better = if union {
                            wins_union(r, *best)
                        } else {
                            wins_intersection(r, *best)
                        };
                        if better {
                            *best = r;
                        }
                    }
                }
            }
            Node::Difference(a, b) => {
                a.eval_many(ps, out);
                let mut tmp = vec![0.0; ps.len()];
                b.eval_many(ps, &mut tmp);
                for (ra, &rb) in out.iter_mut().zip(&tmp) {
                    if wins_difference(*ra, rb) {
                        *ra = -rb;
                    }
                }
            }
            Node::Placed(place, shape) => {
                shape.eval_many(&place.points_in(ps), out);
                place.distances_out(out);
            }
            Node::Named(_, shape) => shape.eval_many(ps, out),
        }
    }

    /// Every expression leaf with its path in the tree (as in [`Shape::check`]'s errors) and
    /// the map from world coordinates to the leaf's own (the inverse of the transforms above it).
    pub fn expressions(&self) -> Vec<(String, DAffine2, &Expression)> {
        let mut out = Vec::new();
        walk::leaves(self, &mut |l| {
            if let Shape::Expr(e) = l.shape {
                let local = l
                    .places()
                    .fold(DAffine2::IDENTITY, |m, place| place.local_affine() * m);
                out.push((l.path(), local, e));
            }
        });
        out
    }

    /// The name of every leaf, depth-first: the innermost enclosing [`Shape::Named`] name
    /// (with a side suffix for rectangles and polygons when a name covers several leaves),
    /// or a generated name such as `circle0` or `rectangle1.bottom`.
    pub fn leaf_names(&self) -> Vec<String> {
        let mut out = Vec::new();
        walk::leaves(self, &mut |l| {
            // A name on a single circle/ellipse/half-plane is used as is; on a many-sided
            // leaf it gets the side suffix.
            let k = out.len();
            let base = |kind: &str| l.name().map_or_else(|| format!("{kind}{k}"), str::to_owned);
            match l.shape {
                Shape::Circle { .. } => out.push(base("circle")),
                Shape::Ellipse { .. } => out.push(base("ellipse")),
                Shape::HalfPlane { .. } => out.push(base("halfplane")),
                Shape::Expr(_) => out.push(base("expr")),
                Shape::Rectangle { .. } => {
                    let b = base("rectangle");
                    for s in ["bottom", "right", "top", "left"] {
                        out.push(format!("{b}.{s}"));
                    }
                }
                Shape::Polygon { vertices } => {
                    let b = base("polygon");
                    for i in 0..vertices.len() {
                        out.push(format!("{b}.{i}"));
                    }
                }
                _ => {}
            }
        });
        out
    }
}

/// A leaf's signed distance at `p` and the piece (side) that determines it.
#[inline]
pub(crate) fn leaf_distance(leaf: &Shape, p: DVec2) -> (f64, u32) {
    match leaf {
        Shape::Circle { center, radius } => (dcircle(p, v(*center), *radius), 0),
        Shape::Rectangle { min, max } => {
            let (s, k) = walk::rectangle_sides(*min, *max, p);
            (-s[k], k as u32)
        }
        Shape::Ellipse { center, radii } => (dellipse(p - v(*center), radii[0], radii[1]), 0),
        Shape::Polygon { vertices } => {
            let (d, side, _) = polygon_nearest(p, vertices.len(), |i| v(vertices[i]));
            (d, side as u32)
        }
        Shape::HalfPlane { point, normal } => {
            let n = v(*normal);
            ((p - v(*point)).dot(n) / n.length(), 0)
        }
        Shape::Expr(e) => (e.eval(p, None), 0),
        _ => unreachable!("not a leaf"),
    }
}

impl Distance for Shape {
    fn distance(&self, p: DVec2) -> f64 {
        self.distance_tagged(p).0
    }
    fn distance_many(&self, ps: &[DVec2], out: &mut Vec<f64>) {
        out.clear();
        out.resize(ps.len(), 0.0);
        self.eval_many(ps, out);
    }
    fn boundary_tag(&self, p: DVec2) -> u32 {
        self.distance_tagged(p).1
    }
    fn distance_gradient(&self, p: DVec2, h: f64) -> (f64, DVec2) {
        self.eval_gradient(p, h)
    }
    fn small_features(&self, h0: f64) -> Vec<(String, DVec2, f64)> {
        index::small_features(self, self, h0)
            .into_iter()
            .map(|f| (f.name, f.center, f.radius))
            .collect()
    }
    fn accelerated(&self) -> Option<std::sync::Arc<dyn Distance>> {
        let ix = index::IndexedShape::new(self.clone());
        ix.is_indexed()
            .then(|| std::sync::Arc::new(ix) as std::sync::Arc<dyn Distance>)
    }
    fn tag_names(&self) -> Vec<String> {
        let names = self.leaf_names();
        debug_assert_eq!(names.len() as u32, self.leaf_count());
        names
    }
}

/// Signed area of a polygon (positive when counter-clockwise).
pub fn polygon_area(pts: &[DVec2]) -> f64 {
    let n = pts.len();
    (0..n)
        .map(|i| pts[i].perp_dot(pts[(i + 1) % n]))
        .sum::<f64>()
        / 2.0
}

/// The first pair of non-adjacent polygon edges that intersect, if any (`(i, i)` for a side
/// of zero length): O(n log n) with a BVH over the sides for polygons that do not cross
/// themselves, the same answer as the pairwise search.
pub fn polygon_self_intersection(pts: &[DVec2]) -> Option<(usize, usize)> {
    let n = pts.len();
    if n >= 16 && pts.iter().all(|p| p.is_finite()) {
        return index::polygon_self_intersection_indexed(pts, |i, j| {
            segments_intersect(pts[i], pts[(i + 1) % n], pts[j], pts[(j + 1) % n])
        });
    }
    polygon_self_intersection_pairwise(pts)
}

/// The pairwise O(n²) search behind [`polygon_self_intersection`] (small polygons, and the
/// reference the indexed search is tested against).
pub fn polygon_self_intersection_pairwise(pts: &[DVec2]) -> Option<(usize, usize)> {
    let n = pts.len();
    for i in 0..n {
        let (a, b) = (pts[i], pts[(i + 1) % n]);
        if a == b {
            return Some((i, i));
        }
        for j in i + 1..n {
            if j == i + 1 || (i == 0 && j == n - 1) {
                continue;
            }
            let (c, d) = (pts[j], pts[(j + 1) % n]);
            if segments_intersect(a, b, c, d) {
                return Some((i, j));
            }
        }
    }
    None
}

/// [`polygon_self_intersection`] less the pairs that only touch where the polygon touches
/// itself without crossing: a vertex lying inside a non-adjacent side (exactly, off its
/// ends), with the vertex's two sides off that side's line and on the same side of it (a
/// notch closing on a side, or two lobes meeting at a point: a domain that meshes, the
/// vertex a node of both parts). O(n log n) as the search it filters.
pub fn polygon_crossing(pts: &[DVec2]) -> Option<(usize, usize)> {
    let n = pts.len();
    let cross = |i: usize, j: usize| {
        let side = |k: usize| (pts[k % n], pts[(k + 1) % n]);
        let (a, b) = side(i);
        let (c, d) = side(j);
        segments_intersect(a, b, c, d) && !(touches_only(pts, i, j) || touches_only(pts, j, i))
    };
    if n >= 16 && pts.iter().all(|p| p.is_finite()) {
        return index::polygon_self_intersection_indexed(pts, cross);
    }
    for i in 0..n {
        if pts[i] == pts[(i + 1) % n] {
            return Some((i, i));
        }
        for j in i + 2..n {
            if !(i == 0 && j == n - 1) && cross(i, j) {
                return Some((i, j));
            }
        }
    }
    None
}

/// Whether side `j` of the closed polygon `pts` meets side `i` only at one of its end
/// vertices, which lies strictly inside side `i` on its line, the vertex's two sides both
/// strictly on one side of that line (the polygon touches side `i` there, not crossing it).
fn touches_only(pts: &[DVec2], i: usize, j: usize) -> bool {
    let n = pts.len();
    let at = |k: usize| pts[k % n];
    let (a, b) = (at(i), at(i + 1));
    let o = |p: DVec2| (b - a).perp_dot(p - a);
    let strictly_inside = |p: DVec2| {
        o(p) == 0.0 && p != a && p != b && {
            let t = (p - a).dot(b - a);
            t > 0.0 && t < (b - a).length_squared()
        }
    };
    // The vertex of side j on side i, and the other ends of its two sides.
    let (c, d) = (at(j), at(j + 1));
    let ends = if strictly_inside(c) {
        [d, at(j + n - 1)]
    } else if strictly_inside(d) {
        [c, at(j + 2)]
    } else {
        return false;
    };
    let (s0, s1) = (o(ends[0]), o(ends[1]));
    s0 != 0.0 && s1 != 0.0 && (s0 > 0.0) == (s1 > 0.0)
}

fn segments_intersect(a: DVec2, b: DVec2, c: DVec2, d: DVec2) -> bool {
    let o = |p: DVec2, q: DVec2, r: DVec2| (q - p).perp_dot(r - p);
    let on = |p: DVec2, q: DVec2, r: DVec2| {
        r.x >= p.x.min(q.x) && r.x <= p.x.max(q.x) && r.y >= p.y.min(q.y) && r.y <= p.y.max(q.y)
    };
    let (d1, d2, d3, d4) = (o(c, d, a), o(c, d, b), o(a, b, c), o(a, b, d));
    if ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0))
        && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0))
    {
        return true;
    }
    (d1 == 0.0 && on(c, d, a))
        || (d2 == 0.0 && on(c, d, b))
        || (d3 == 0.0 && on(a, b, c))
        || (d4 == 0.0 && on(a, b, d))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn polygon_distance_matches_segments_and_sign() {
        let sq = [
            DVec2::new(0.0, 0.0),
            DVec2::new(1.0, 0.0),
            DVec2::new(1.0, 1.0),
            DVec2::new(0.0, 1.0),
        ];
        assert!((dpolygon(DVec2::new(0.5, 0.5), &sq) + 0.5).abs() < 1e-15);
        assert!((dpolygon(DVec2::new(2.0, 0.5), &sq) - 1.0).abs() < 1e-15);
        assert!((dpolygon(DVec2::new(2.0, 2.0), &sq) - 2f64.sqrt()).abs() < 1e-15);
    }

    #[test]
    fn ellipse_distance_is_exact_on_axes_and_reduces_to_circle() {
        assert!((dellipse(DVec2::new(3.0, 0.0), 2.0, 1.0) - 1.0).abs() < 1e-12);
        assert!((dellipse(DVec2::new(0.0, 3.0), 2.0, 1.0) - 2.0).abs() < 1e-12);
        assert!((dellipse(DVec2::new(0.0, 0.0), 2.0, 1.0) + 1.0).abs() < 1e-12);
        assert!((dellipse(DVec2::new(0.3, 0.4), 1.0, 1.0) + 0.5).abs() < 1e-12);
        // A point on the ellipse has zero distance.
        let t: f64 = 0.7;
        let on = DVec2::new(2.0 * t.cos(), t.sin());
        assert!(dellipse(on, 2.0, 1.0).abs() < 1e-10);
        // Distance is 1-Lipschitz: compare with brute-force sampling of the curve.
        let q = DVec2::new(1.3, 1.7);
        let brute = (0..200_000)
            .map(|i| {
                let s = i as f64 / 200_000.0 * std::f64::consts::TAU;
                (q - DVec2::new(2.0 * s.cos(), s.sin())).length()
            })
            .fold(f64::INFINITY, f64::min);
        assert!((dellipse(q, 2.0, 1.0) - brute).abs() < 1e-6);
    }

    #[test]
    fn rectangle_tags_tell_sides_apart() {
        let r = Shape::rectangle(-1.0, 1.0, -1.0, 1.0).named("box");
        let names = r.tag_names();
        assert_eq!(names, ["box.bottom", "box.right", "box.top", "box.left"]);
        assert_eq!(r.boundary_tag(DVec2::new(0.0, -0.99)), 0);
        assert_eq!(r.boundary_tag(DVec2::new(0.99, 0.0)), 1);
        assert_eq!(r.boundary_tag(DVec2::new(0.0, 0.99)), 2);
        assert_eq!(r.boundary_tag(DVec2::new(-0.99, 0.0)), 3);
    }

    #[test]
    fn boolean_tags_follow_the_winning_argument() {
        let s = Shape::rectangle(-1.0, 1.0, -1.0, 1.0)
            .named("outer")
            .minus(Shape::Union(vec![
                Shape::circle([-0.5, -0.5], 0.25).named("hole1"),
                Shape::circle([0.5, 0.5], 0.25).named("hole2"),
            ]));
        let names = s.tag_names();
        let tag = |x, y| names[s.boundary_tag(DVec2::new(x, y)) as usize].clone();
        assert_eq!(tag(-0.5, -0.25), "hole1");
        assert_eq!(tag(0.5, 0.75), "hole2");
        assert_eq!(tag(0.0, 0.999), "outer.top");
    }

    #[test]
    fn check_rejects_bad_parameters() {
        assert!(Shape::circle([0.0, 0.0], -1.0).check().is_err());
        assert!(Shape::polygon(&[[0.0, 0.0], [1.0, 0.0]]).check().is_err());
        // A bow tie crosses itself.
        assert!(
            Shape::polygon(&[[0.0, 0.0], [1.0, 1.0], [1.0, 0.0], [0.0, 1.0]])
                .check()
                .is_err()
        );
        assert!(
            Shape::polygon(&[[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
                .check()
                .is_ok()
        );
    }

    #[test]
    fn transforms_move_the_domain() {
        let c = Shape::circle([0.0, 0.0], 1.0);
        let t = c.clone().translated([2.0, 0.0]);
        assert!((t.distance(DVec2::new(2.0, 0.0)) + 1.0).abs() < 1e-15);
        let r = Shape::Rotate {
            angle: std::f64::consts::FRAC_PI_2,
            center: [0.0, 0.0],
            shape: Box::new(Shape::rectangle(0.0, 2.0, -0.5, 0.5)),
        };
        // Rotated by 90°, the rectangle now covers x in [-0.5, 0.5], y in [0, 2].
        assert!(r.distance(DVec2::new(0.0, 1.0)) < 0.0);
        assert!(r.distance(DVec2::new(1.0, 0.0)) > 0.0);
        let s = Shape::Scale {
            factor: 2.0,
            shape: Box::new(c),
        };
        assert!((s.distance(DVec2::new(3.0, 0.0)) - 1.0).abs() < 1e-15);
    }
}
