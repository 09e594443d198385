//! Corners of a [`Shape`] found automatically: the vertices of its rectangles and polygons and
//! the points where two primitives' boundaries cross (line–line, line–circle and circle–circle
//! exactly, ellipses by a bracketed solve), kept where they lie on the final boundary and the
//! boundary turns there by more than [`MIN_TURN`].
//!
//! ```
//! use kmg_core::{drawing::corners, examples};
//! let lshape = examples::shape("lshape").unwrap();
//! let bbox = examples::scene("lshape").unwrap().bbox;
//! assert_eq!(corners::find(&lshape, bbox).len(), 6);
//! ```

use glam::{DAffine2, DVec2};

use crate::bbox::BBox;
use crate::distance::Distance;
use crate::geometry::index::BoxIndex;
use crate::geometry::{Shape, walk};

/// The smallest turn of the boundary's direction (radians, 5°) that makes a point a corner:
/// smaller kinks (a polygon's nearly straight vertex, a flattened curve's joints) are left to
/// the boundary projection.
pub const MIN_TURN: f64 = 5.0 * std::f64::consts::PI / 180.0;

/// A primitive's boundary curve in world coordinates.
#[derive(Clone, Copy, Debug)]
enum Curve {
    /// The segment from `a` to `b`, or the whole line through them when `bounded` is false.
    Linear { a: DVec2, b: DVec2, bounded: bool },
    /// A circle.
    Circle { c: DVec2, r: f64 },
    /// The ellipse `c + u cos t + v sin t` (`u ⟂ v`).
    Ellipse { c: DVec2, u: DVec2, v: DVec2 },
}

/// A vertex of a rectangle or polygon: where, its own turn there, and the range of its
/// polygon's sides in the curve list.
#[derive(Clone, Copy, Debug)]
struct Vertex {
    p: DVec2,
    turn: f64,
    sides: (usize, usize),
}

fn collect(shape: &Shape, m: DAffine2, curves: &mut Vec<Curve>, vertices: &mut Vec<Vertex>) {
    walk::leaves(shape, &mut |l| {
        let m = l.places().fold(m, |m, place| m * place.world_affine());
        collect_leaf(l.shape, m, curves, vertices);
    });
}

/// The curves (and vertices) of one leaf placed by `m`.
fn collect_leaf(shape: &Shape, m: DAffine2, curves: &mut Vec<Curve>, vertices: &mut Vec<Vertex>) {
    let at = |p: [f64; 2]| m.transform_point2(DVec2::from(p));
    let mut polygon = |pts: Vec<DVec2>, curves: &mut Vec<Curve>| {
        let n = pts.len();
        let first = curves.len();
        for i in 0..n {
            curves.push(Curve::Linear {
                a: pts[i],
                b: pts[(i + 1) % n],
                bounded: true,
            });
        }
        for i in 0..n {
            let (a, b, c) = (pts[(i + n - 1) % n], pts[i], pts[(i + 1) % n]);
            vertices.push(Vertex {
                p: b,
                turn: (b - a).angle_to(c - b).abs(),
                sides: (first, first + n),
            });
        }
    };
    match shape {
        Shape::Circle { center, radius } => curves.push(Curve::Circle {
            c: at(*center),
            r: radius * m.matrix2.x_axis.length(),
        }),
        Shape::Rectangle { min, max } => polygon(
            vec![
                at(*min),
                at([max[0], min[1]]),
                at(*max),
                at([min[0], max[1]]),
            ],
            curves,
        ),
        Shape::Polygon { vertices: vs } => polygon(vs.iter().map(|&p| at(p)).collect(), curves),
        Shape::Ellipse { center, radii } => curves.push(Curve::Ellipse {
            c: at(*center),
            u: m.transform_vector2(DVec2::new(radii[0], 0.0)),
            v: m.transform_vector2(DVec2::new(0.0, radii[1])),
        }),
        Shape::HalfPlane { point, normal } => {
            let a = at(*point);
            let n = m.transform_vector2(DVec2::from(*normal));
            curves.push(Curve::Linear {
                a,
                b: a + n.perp(),
                bounded: false,
            });
        }
        // A typed distance function has no curve to intersect; other nodes are not leaves.
        _ => {}
    }
}

const PARAM_EPS: f64 = 1e-12;

fn in_range(t: f64, bounded: bool) -> bool {
    !bounded || (-PARAM_EPS..=1.0 + PARAM_EPS).contains(&t)
}

/// The implicit function of a curve (zero on it) and, for a segment, whether a point of its
/// line lies within it.
fn implicit(c: &Curve, p: DVec2) -> f64 {
    match *c {
        Curve::Linear { a, b, .. } => {
            let d = b - a;
            (p - a).perp_dot(d) / d.length()
        }
        Curve::Circle { c, r } => (p - c).length() - r,
        Curve::Ellipse { c, u, v } => {
            let q = p - c;
            let x = q.dot(u) / u.length_squared();
            let y = q.dot(v) / v.length_squared();
            (x * x + y * y).sqrt() - 1.0
        }
    }
}

/// Whether `p` lies within `tol` of the curve (for an ellipse, of its implicit level set,
/// scaled by its larger semi-axis: a generous test).
fn near(c: &Curve, p: DVec2, tol: f64) -> bool {
    match *c {
        Curve::Linear { a, b, bounded } => {
            let q = if bounded {
                crate::geometry::segment_closest(p, a, b)
            } else {
                let d = b - a;
                a + d * ((p - a).dot(d) / d.length_squared())
            };
            (p - q).length() <= tol
        }
        Curve::Circle { c, r } => ((p - c).length() - r).abs() <= tol,
        Curve::Ellipse { u, v, .. } => {
            implicit(c, p).abs() * u.length().max(v.length()) <= 10.0 * tol
        }
    }
}

fn within(c: &Curve, p: DVec2) -> bool {
    match *c {
        Curve::Linear { a, b, bounded } => {
            let d = b - a;
            in_range((p - a).dot(d) / d.length_squared(), bounded)
        }
        _ => true,
    }
}

fn intersections(x: &Curve, y: &Curve, out: &mut Vec<DVec2>) {
    match (*x, *y) {
        (
            Curve::Linear {
                a: a1,
                b: b1,
                bounded: s1,
            },
            Curve::Linear {
                a: a2,
                b: b2,
                bounded: s2,
            },
        ) => {
            let (d1, d2) = (b1 - a1, b2 - a2);
            let den = d1.perp_dot(d2);
            if den.abs() <= 1e-14 * d1.length() * d2.length() {
                return;
            }
            let w = a2 - a1;
            let t = w.perp_dot(d2) / den;
            let u = w.perp_dot(d1) / den;
            if in_range(t, s1) && in_range(u, s2) {
                out.push(a1 + d1 * t);
            }
        }
        (Curve::Linear { a, b, bounded }, Curve::Circle { c, r })
        | (Curve::Circle { c, r }, Curve::Linear { a, b, bounded }) => {
            let d = b - a;
            let f = a - c;
            let (qa, qb, qc) = (d.dot(d), 2.0 * f.dot(d), f.dot(f) - r * r);
            let disc = qb * qb - 4.0 * qa * qc;
            if disc < 0.0 {
                return;
            }
            let s = disc.sqrt();
            // The numerically stable pair of roots.
            let q = -0.5 * (qb + qb.signum() * s);
            let mut roots = if q == 0.0 {
                vec![0.0]
            } else {
                vec![q / qa, qc / q]
            };
            if disc == 0.0 {
                roots.truncate(1);
            }
            for t in roots {
                if in_range(t, bounded) {
                    out.push(a + d * t);
                }
            }
        }
        (Curve::Circle { c: c1, r: r1 }, Curve::Circle { c: c2, r: r2 }) => {
            let d = c2 - c1;
            let l = d.length();
            if l == 0.0 || l > r1 + r2 || l < (r1 - r2).abs() {
                return;
            }
            let a = (r1 * r1 - r2 * r2 + l * l) / (2.0 * l);
            let h = (r1 * r1 - a * a).max(0.0).sqrt();
            let e = d / l;
            let m = c1 + e * a;
            out.push(m + e.perp() * h);
            if h > 0.0 {
                out.push(m - e.perp() * h);
            }
        }
        (Curve::Ellipse { c, u, v }, other) | (other, Curve::Ellipse { c, u, v }) => {
            // Bracket sign changes of the other curve's implicit function along the ellipse,
            // then bisect.
            const N: usize = 720;
            let at = |t: f64| c + u * t.cos() + v * t.sin();
            let f = |t: f64| implicit(&other, at(t));
            let step = std::f64::consts::TAU / N as f64;
            let mut t0 = 0.0;
            let mut f0 = f(t0);
            for i in 1..=N {
                let t1 = i as f64 * step;
                let f1 = f(t1);
                if f0 == 0.0 || (f0 < 0.0) != (f1 < 0.0) && f1 != 0.0 {
                    let (mut lo, mut hi, mut flo) = (t0, t1, f0);
                    for _ in 0..60 {
                        let mid = 0.5 * (lo + hi);
                        let fm = f(mid);
                        if (fm < 0.0) == (flo < 0.0) {
                            lo = mid;
                            flo = fm;
                        } else {
                            hi = mid;
                        }
                    }
                    let p = at(if f0 == 0.0 { t0 } else { 0.5 * (lo + hi) });
                    if within(&other, p) {
                        out.push(p);
                    }
                }
                t0 = t1;
                f0 = f1;
            }
        }
    }
}

/// Whether the boundary of `d` turns at `p` by more than [`MIN_TURN`] (or is not a
/// simple curve there), looking at the sign of `d` on a small circle of radius `eps` about `p`.
fn is_corner(d: &dyn Distance, p: DVec2, eps: f64) -> bool {
    let crossings = ring_crossings(d, p, eps);
    match crossings.len() {
        0 => false,
        2 => {
            let gap = (crossings[1] - crossings[0]).rem_euclid(std::f64::consts::TAU);
            (gap - std::f64::consts::PI).abs() > MIN_TURN
        }
        _ => true,
    }
}

/// The angles where the sign of `d` changes on the circle of radius `eps` about `p` (360
/// samples, each change bisected), in increasing order.
fn ring_crossings(d: &dyn Distance, p: DVec2, eps: f64) -> Vec<f64> {
    const M: usize = 360;
    let ring = |a: f64| p + DVec2::from_angle(a) * eps;
    let angles: Vec<f64> = (0..M)
        .map(|i| i as f64 * std::f64::consts::TAU / M as f64)
        .collect();
    let pts: Vec<DVec2> = angles.iter().map(|&a| ring(a)).collect();
    let mut v = Vec::new();
    d.distance_many(&pts, &mut v);
    let inside: Vec<bool> = v.iter().map(|&x| x <= 0.0).collect();
    let mut crossings = Vec::new();
    for i in 0..M {
        let j = (i + 1) % M;
        if inside[i] != inside[j] {
            let (mut lo, mut hi) = (angles[i], angles[i] + std::f64::consts::TAU / M as f64);
            for _ in 0..50 {
                let mid = 0.5 * (lo + hi);
                if (d.distance(ring(mid)) <= 0.0) == inside[i] {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            crossings.push(0.5 * (lo + hi));
        }
    }
    crossings
}

/// The points of [`find`] where the shape touches itself: two parts meeting at a single
/// point, a polygon's vertex on its own side (the sign of `d` changes four or more times on
/// a small circle about the point, two or more separate arcs inside). Each must be a node of
/// the mesh, shared by both parts: [`crate::scene_file::added_corners`] adds them to the
/// fixed points whether or not the other corners are.
pub fn touching(shape: &Shape, bbox: BBox) -> Vec<DVec2> {
    let l = bbox.diameter();
    let fast = shape.accelerated();
    let d: &dyn Distance = fast.as_deref().unwrap_or(shape);
    find(shape, bbox)
        .into_iter()
        .filter(|&p| ring_crossings(d, p, 1e-6 * l).len() >= 4)
        .collect()
}

/// The box of a bounded curve, grown by `grow` (`None` for an unbounded line, which may meet
/// anything, and for an ellipse, whose nearness test is looser than its box).
fn curve_box(c: &Curve, grow: f64) -> Option<(DVec2, DVec2)> {
    let g = |lo: DVec2, hi: DVec2| {
        let m = grow + 1e-9 * lo.abs().max(hi.abs()).max_element();
        (lo - DVec2::splat(m), hi + DVec2::splat(m))
    };
    match *c {
        Curve::Linear {
            a,
            b,
            bounded: true,
        } => Some(g(a.min(b), a.max(b))),
        Curve::Circle { c, r } => Some(g(c - DVec2::splat(r), c + DVec2::splat(r))),
        Curve::Linear { bounded: false, .. } | Curve::Ellipse { .. } => None,
    }
}

/// The curves in a box index, for the pairs that can meet: bounded curves (segments,
/// circles) by their boxes, the others (lines, ellipses: a few primitives) with everything.
struct Curves<'a> {
    curves: &'a [Curve],
    boxes: Vec<Option<(DVec2, DVec2)>>,
    /// The indexed curves' ids, item by item.
    ids: Vec<usize>,
    index: BoxIndex,
    /// The curves without a box, in order.
    always: Vec<usize>,
}

impl<'a> Curves<'a> {
    fn new(curves: &'a [Curve], grow: f64) -> Self {
        let boxes: Vec<Option<(DVec2, DVec2)>> =
            curves.iter().map(|c| curve_box(c, grow)).collect();
        let ids: Vec<usize> = (0..curves.len()).filter(|&k| boxes[k].is_some()).collect();
        let items: Vec<(DVec2, DVec2)> = ids.iter().filter_map(|&k| boxes[k]).collect();
        let always = (0..curves.len()).filter(|&k| boxes[k].is_none()).collect();
        Curves {
            curves,
            index: BoxIndex::new(&items),
            boxes,
            ids,
            always,
        }
    }

    /// The curves whose boxes meet the box `(lo, hi)` and those without a box, in increasing
    /// order (a superset of the curves that pass within the box).
    fn near_box(&self, lo: DVec2, hi: DVec2, hits: &mut Vec<usize>, out: &mut Vec<usize>) {
        self.index.overlapping(lo, hi, hits);
        out.clear();
        out.extend(hits.iter().map(|&i| self.ids[i]));
        out.extend(&self.always);
        out.sort_unstable();
    }

    /// The curves after `i` that may meet curve `i`, in increasing order.
    fn partners(&self, i: usize, hits: &mut Vec<usize>, out: &mut Vec<usize>) {
        match self.boxes[i] {
            Some((lo, hi)) => self.near_box(lo, hi, hits, out),
            None => {
                out.clear();
                out.extend(0..self.curves.len());
            }
        }
        out.retain(|&j| j > i);
    }
}

/// The corners of `shape` inside `bbox`: vertices of rectangles and polygons and crossings of
/// two primitives' boundaries that lie on the boundary of the whole shape (`|d| ≤ 1e-9·L`,
/// `L` the box's diameter) where the boundary turns by more than [`MIN_TURN`]. In a fixed
/// order (the tree's leaves depth-first, then the crossings pair by pair), without duplicates.
/// Typed-expression leaves contribute no vertices or crossings.
///
/// O(n log n) in the number of sides and primitives (for boundaries that cross each other
/// a bounded number of times): the pairs of curves that may meet and the curves near a vertex
/// come from a box index, the duplicates from a grid, the distances from the shape's spatial
/// index (the same bits as the shape's own); the result is that of trying every pair.
pub fn find(shape: &Shape, bbox: BBox) -> Vec<DVec2> {
    let mut curves = Vec::new();
    let mut vertices = Vec::new();
    collect(shape, DAffine2::IDENTITY, &mut curves, &mut vertices);
    let l = bbox.diameter();
    let same = 1e-9 * l;
    let near_tol = 1e-6 * l;
    let index = Curves::new(&curves, near_tol);
    let (mut hits, mut found) = (Vec::new(), Vec::new());
    // A vertex where its own polygon turns by less than MIN_TURN and no other curve passes
    // is no corner, whatever the formula: skip the ring test (flattened curves have many).
    let mut cand: Vec<DVec2> = Vec::new();
    for v in &vertices {
        let keep = v.turn > MIN_TURN || {
            let r = DVec2::splat(near_tol);
            index.near_box(v.p - r, v.p + r, &mut hits, &mut found);
            found
                .iter()
                .any(|&k| !(v.sides.0..v.sides.1).contains(&k) && near(&curves[k], v.p, near_tol))
        };
        if keep {
            cand.push(v.p);
        }
    }
    // The polygon each curve belongs to: two sides of one (simple) polygon meet only at
    // their shared vertex, already a candidate.
    let mut owner: Vec<usize> = (0..curves.len()).collect();
    let mut last = None;
    for v in &vertices {
        // Once a polygon (its vertices share the range): O(n), not O(n²).
        if last != Some(v.sides) {
            last = Some(v.sides);
            for o in &mut owner[v.sides.0..v.sides.1] {
                *o = v.sides.0;
            }
        }
    }
    for i in 0..curves.len() {
        index.partners(i, &mut hits, &mut found);
        for &j in &found {
            if owner[i] != owner[j] {
                intersections(&curves[i], &curves[j], &mut cand);
            }
        }
    }
    let on_tol = 1e-9 * l;
    let inside_box = |p: DVec2| {
        p.x >= bbox.min[0] - on_tol
            && p.x <= bbox.max[0] + on_tol
            && p.y >= bbox.min[1] - on_tol
            && p.y <= bbox.max[1] + on_tol
    };
    // Each point once (a polygon's vertex is also where its two sides meet), in order: the
    // points kept so far in a grid of cells `same` wide, a new point compared with those of
    // the cells around its own.
    let mut seen: Vec<DVec2> = Vec::new();
    let mut grid: std::collections::HashMap<(i64, i64), Vec<usize>> =
        std::collections::HashMap::new();
    let cell = |p: DVec2| {
        let q = ((p - DVec2::new(bbox.min[0], bbox.min[1])) / same.max(f64::MIN_POSITIVE)).floor();
        (q.x as i64, q.y as i64)
    };
    for p in cand {
        if !(p.is_finite() && inside_box(p)) {
            continue;
        }
        let (cx, cy) = cell(p);
        let dup = (-2..=2).any(|dx| {
            (-2..=2).any(|dy| {
                grid.get(&(cx + dx, cy + dy))
                    .is_some_and(|ks| ks.iter().any(|&k| (seen[k] - p).length() <= same))
            })
        });
        if !dup {
            grid.entry((cx, cy)).or_default().push(seen.len());
            seen.push(p);
        }
    }
    let fast = shape.accelerated();
    let d: &dyn Distance = fast.as_deref().unwrap_or(shape);
    seen.into_iter()
        .filter(|&p| d.distance(p).abs() <= on_tol && is_corner(d, p, 1e-6 * l))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ellipse_crossings_match_the_exact_points() {
        // The ellipse x²/4 + y² = 1 meets the circle x² + y² = 2 where x² = 4/3, y² = 2/3.
        let e = Curve::Ellipse {
            c: DVec2::ZERO,
            u: DVec2::new(2.0, 0.0),
            v: DVec2::new(0.0, 1.0),
        };
        let c = Curve::Circle {
            c: DVec2::ZERO,
            r: 2f64.sqrt(),
        };
        let mut out = Vec::new();
        intersections(&e, &c, &mut out);
        assert_eq!(out.len(), 4, "{out:?}");
        for p in out {
            assert!((p.x.abs() - (4.0f64 / 3.0).sqrt()).abs() < 1e-12, "{p:?}");
            assert!((p.y.abs() - (2.0f64 / 3.0).sqrt()).abs() < 1e-12, "{p:?}");
        }
    }

    /// The pairwise search [`find`] replaced (every pair of curves, every kept point), the
    /// reference its answers are compared with.
    fn find_pairwise(shape: &Shape, bbox: BBox) -> Vec<DVec2> {
        let mut curves = Vec::new();
        let mut vertices = Vec::new();
        collect(shape, DAffine2::IDENTITY, &mut curves, &mut vertices);
        let l = bbox.diameter();
        let same = 1e-9 * l;
        // A vertex where its own polygon turns by less than MIN_TURN and no other curve passes
        // is no corner, whatever the formula: skip the ring test (flattened curves have many).
        let mut cand: Vec<DVec2> = vertices
            .iter()
            .filter(|v| {
                v.turn > MIN_TURN
                    || curves.iter().enumerate().any(|(k, c)| {
                        !(v.sides.0..v.sides.1).contains(&k) && near(c, v.p, 1e-6 * l)
                    })
            })
            .map(|v| v.p)
            .collect();
        // The polygon each curve belongs to: two sides of one (simple) polygon meet only at
        // their shared vertex, already a candidate.
        let mut owner: Vec<usize> = (0..curves.len()).collect();
        for v in &vertices {
            for o in &mut owner[v.sides.0..v.sides.1] {
                *o = v.sides.0;
            }
        }
        for i in 0..curves.len() {
            for j in i + 1..curves.len() {
                if owner[i] != owner[j] {
                    intersections(&curves[i], &curves[j], &mut cand);
                }
            }
        }
        let on_tol = 1e-9 * l;
        let inside_box = |p: DVec2| {
            p.x >= bbox.min[0] - on_tol
                && p.x <= bbox.max[0] + on_tol
                && p.y >= bbox.min[1] - on_tol
                && p.y <= bbox.max[1] + on_tol
        };
        // Each point once (a polygon's vertex is also where its two sides meet), in order.
        let mut seen: Vec<DVec2> = Vec::new();
        for p in cand {
            if p.is_finite() && inside_box(p) && !seen.iter().any(|q| (*q - p).length() <= same) {
                seen.push(p);
            }
        }
        seen.into_iter()
            .filter(|&p| shape.distance(p).abs() <= on_tol && is_corner(shape, p, 1e-6 * l))
            .collect()
    }

    #[test]
    fn the_indexed_search_finds_the_pairwise_corners() {
        use crate::geometry::Shape as S;
        let poly = |n: usize, c: [f64; 2], r: f64, wobble: f64| S::Polygon {
            vertices: (0..n)
                .map(|i| {
                    let a = std::f64::consts::TAU * i as f64 / n as f64;
                    let rr = r * (1.0 + wobble * (5.0 * a).sin());
                    [c[0] + rr * a.cos(), c[1] + rr * a.sin()]
                })
                .collect(),
        };
        let shapes = [
            crate::examples::shape("lshape").unwrap(),
            S::Union(vec![
                S::Rectangle {
                    min: [0.0, 0.0],
                    max: [1.0, 1.0],
                },
                S::Rectangle {
                    min: [1.0, 1.0],
                    max: [2.0, 2.0],
                },
            ]),
            S::Difference(
                Box::new(poly(300, [0.0, 0.0], 1.0, 0.1)),
                Box::new(S::Union(vec![
                    S::Circle {
                        center: [0.3, 0.0],
                        radius: 0.3,
                    },
                    poly(7, [-0.4, 0.2], 0.35, 0.0),
                    S::Ellipse {
                        center: [0.0, -0.5],
                        radii: [0.4, 0.2],
                    },
                ])),
            ),
            S::Intersection(vec![
                poly(200, [0.0, 0.0], 1.0, 0.2),
                S::HalfPlane {
                    point: [0.1, 0.0],
                    normal: [1.0, 0.3],
                },
                S::Rotate {
                    angle: 0.3,
                    center: [0.0, 0.0],
                    shape: Box::new(S::Rectangle {
                        min: [-0.8, -0.9],
                        max: [0.8, 0.7],
                    }),
                },
            ]),
            S::Union(
                (0..12)
                    .map(|k| S::Circle {
                        center: [0.3 * k as f64, 0.0],
                        radius: 0.2,
                    })
                    .collect(),
            ),
        ];
        let bbox = BBox {
            min: [-3.0, -3.0],
            max: [4.0, 3.0],
        };
        for (k, s) in shapes.iter().enumerate() {
            let fast = find(s, bbox);
            assert!(!fast.is_empty(), "shape {k}");
            assert_eq!(fast, find_pairwise(s, bbox), "shape {k}");
        }
    }
}
