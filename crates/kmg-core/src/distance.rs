//! The leaf of the geometry: the [`Distance`] trait every domain implements, closures as
//! distances ([`FnDistance`]) and the primitive signed distances (distmesh's `dcircle`,
//! `drectangle`, the boolean combinations, polygons, segments, ellipses).
//!
//! It depends on nothing else in the crate, so `expr` (whose distance expressions are
//! `Distance`s), `size` and `geometry` all build on it without an import circle.
//! `crate::geometry` re-exports everything here.

use glam::DVec2;

/// `f(p)` and its gradient by forward differences of step `h`, as the original code takes
/// them: the one place they are written.
#[inline]
pub(crate) fn forward_difference(f: impl Fn(DVec2) -> f64, p: DVec2, h: f64) -> (f64, DVec2) {
    let d = f(p);
    (
        d,
        DVec2::new(
            (f(p + DVec2::new(h, 0.0)) - d) / h,
            (f(p + DVec2::new(0.0, h)) - d) / h,
        ),
    )
}

/// A signed distance function describing a domain `{ p : d(p) < 0 }`.
///
/// Implementors need only [`Distance::distance`]; the batch, gradient and tag methods have
/// defaults. Implementations must be pure: the same point gives the same value.
pub trait Distance: Send + Sync {
    /// The signed distance at `p`.
    fn distance(&self, p: DVec2) -> f64;

    /// The signed distance at every point of `ps`, written to `out` (resized to `ps.len()`).
    fn distance_many(&self, ps: &[DVec2], out: &mut Vec<f64>) {
        out.clear();
        out.extend(ps.iter().map(|&p| self.distance(p)));
    }

    /// The gradient of `d` at `p` by forward differences with step `h`, as the original code
    /// computes it. Implementations with a cheap exact gradient may override it.
    fn gradient(&self, p: DVec2, h: f64) -> DVec2 {
        forward_difference(|x| self.distance(x), p, h).1
    }

    /// The distance at `p` and its gradient. The default takes forward differences with step
    /// `h` (three evaluations, as the original code); `Shape` overrides it with the exact
    /// gradient of the winning primitive (one evaluation).
    fn distance_gradient(&self, p: DVec2, h: f64) -> (f64, DVec2) {
        forward_difference(|x| self.distance(x), p, h)
    }

    /// [`Distance::distance_gradient`] at every point of `ps`, into `out`. The default asks
    /// point by point; a geometry whose calls are costly (a callable of the Python bindings)
    /// overrides it to evaluate all the points in one call, with the same arithmetic, so the
    /// bits are those of the point-by-point form.
    fn distance_gradient_many(&self, ps: &[DVec2], h: f64, out: &mut Vec<(f64, DVec2)>) {
        out.clear();
        out.extend(ps.iter().map(|&p| self.distance_gradient(p, h)));
    }

    /// The boundary piece active at `p`: an index into [`Distance::tag_names`].
    /// A geometry with a single piece returns 0.
    fn boundary_tag(&self, _p: DVec2) -> u32 {
        0
    }

    /// The same geometry with a spatial index, when one makes evaluation faster (a
    /// [`crate::geometry::Shape`] with a polygon of many sides or a union of many shapes:
    /// `IndexedShape`); the same values, tags and gradients bit for
    /// bit. `None` (the default): evaluate `self`.
    fn accelerated(&self) -> Option<std::sync::Arc<dyn Distance>> {
        None
    }

    /// Parts of the geometry smaller than `h0` across whose boundary is part of the domain's
    /// (a small hole or island), as `(name, centre, radius)`: a mesh of edge length `h0`
    /// would lose them. The default knows none; [`crate::geometry::Shape`] finds its
    /// primitives' (`small_features` of its spatial index).
    fn small_features(&self, _h0: f64) -> Vec<(String, DVec2, f64)> {
        Vec::new()
    }

    /// The names of the boundary pieces, indexed by [`Distance::boundary_tag`].
    fn tag_names(&self) -> Vec<String> {
        vec!["boundary".to_owned()]
    }

    /// The names of [`Distance::tag_names`] that a user gave (not made up from a drawing's
    /// labels): those a mesh must keep (the mesher's lost-part check, `check_named_parts`).
    /// The default: all of them.
    fn user_names(&self) -> Vec<String> {
        self.tag_names()
    }
}

/// A closure `Fn(DVec2) -> f64` used as a signed distance function.
pub struct FnDistance<F>(pub F);

impl<F: Fn(DVec2) -> f64 + Send + Sync> Distance for FnDistance<F> {
    fn distance(&self, p: DVec2) -> f64 {
        (self.0)(p)
    }
}

/// A closure as a [`Distance`].
pub fn from_fn<F: Fn(DVec2) -> f64 + Send + Sync>(f: F) -> FnDistance<F> {
    FnDistance(f)
}

/// Distance from `p` to the circle of centre `c` and radius `r` (distmesh's `dcircle`).
#[inline]
pub fn dcircle(p: DVec2, c: DVec2, r: f64) -> f64 {
    (p - c).length() - r
}

/// distmesh's `drectangle`: `-min(-y1+y, y2-y, -x1+x, x2-x)`. Exact inside and along the
/// sides, the max of the side distances beyond the corners.
#[inline]
pub fn drectangle(p: DVec2, x1: f64, x2: f64, y1: f64, y2: f64) -> f64 {
    -((p.y - y1).min(y2 - p.y).min(p.x - x1).min(x2 - p.x))
}

/// Union of two domains (distmesh's `dunion`).
#[inline]
pub fn dunion(d1: f64, d2: f64) -> f64 {
    d1.min(d2)
}

/// Difference `A \ B` (distmesh's `ddiff`).
#[inline]
pub fn ddiff(d1: f64, d2: f64) -> f64 {
    d1.max(-d2)
}

/// Intersection of two domains (distmesh's `dintersect`).
#[inline]
pub fn dintersect(d1: f64, d2: f64) -> f64 {
    d1.max(d2)
}

/// Exact signed distance to a closed polygon: distance to the nearest segment, negative inside
/// (even–odd rule, which equals the winding rule for simple polygons).
pub fn dpolygon(p: DVec2, vertices: &[DVec2]) -> f64 {
    polygon_nearest(p, vertices.len(), |i| vertices[i]).0
}

/// The side of the closed polygon with `n` vertices (`vertex(i)`, the last joined to the
/// first) nearest to `p`: the signed distance (negative inside, by crossing parity), the side's
/// index and the nearest point on it. The one polygon query behind [`dpolygon`], the tagged
/// evaluation and the exact gradient of `Shape::Polygon` (crate::geometry).
pub fn polygon_nearest(p: DVec2, n: usize, vertex: impl Fn(usize) -> DVec2) -> (f64, usize, DVec2) {
    let mut best = f64::INFINITY;
    let mut side = 0;
    let mut nearest = p;
    let mut inside = false;
    for i in 0..n {
        let a = vertex(i);
        let b = vertex((i + 1) % n);
        let q = segment_closest(p, a, b);
        let d2 = (p - q).length_squared();
        if d2 < best {
            best = d2;
            side = i;
            nearest = q;
        }
        if (a.y > p.y) != (b.y > p.y) {
            let x = a.x + (p.y - a.y) / (b.y - a.y) * (b.x - a.x);
            if p.x < x {
                inside = !inside;
            }
        }
    }
    let d = best.sqrt();
    (if inside { -d } else { d }, side, nearest)
}

/// The point of the segment `[a, b]` nearest to `p`.
#[inline]
pub fn segment_closest(p: DVec2, a: DVec2, b: DVec2) -> DVec2 {
    let ab = b - a;
    let len2 = ab.length_squared();
    let t = if len2 > 0.0 {
        ((p - a).dot(ab) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    a + ab * t
}

/// Squared distance from `p` to the segment `[a, b]`.
#[inline]
pub fn segment_distance_sq(p: DVec2, a: DVec2, b: DVec2) -> f64 {
    (p - segment_closest(p, a, b)).length_squared()
}

/// Signed distance to an axis-aligned ellipse centred at the origin with semi-axes `a`, `b`.
/// Exact (Newton iteration on the closest-point parameter, 24 iterations, robust for any point).
pub fn dellipse(p: DVec2, a: f64, b: f64) -> f64 {
    // Work in the first quadrant.
    let q = p.abs();
    if (a - b).abs() <= 1e-15 * a.max(b) {
        return q.length() - a;
    }
    // Closest point parameter t on (a cos t, b sin t), t in [0, pi/2].
    let mut t = if q.length_squared() == 0.0 {
        if a < b {
            0.0
        } else {
            std::f64::consts::FRAC_PI_2
        }
    } else {
        (q.y * a).atan2(q.x * b)
    };
    for _ in 0..24 {
        let (s, c) = t.sin_cos();
        let ex = a * c;
        let ey = b * s;
        // f(t) = (E(t) - q) . E'(t), E'(t) = (-a s, b c)
        let f = (ex - q.x) * (-a * s) + (ey - q.y) * (b * c);
        let df =
            (a * s) * (a * s) + (b * c) * (b * c) + (ex - q.x) * (-a * c) + (ey - q.y) * (-b * s);
        if df.abs() < 1e-300 {
            break;
        }
        t = (t - f / df).clamp(0.0, std::f64::consts::FRAC_PI_2);
    }
    let (s, c) = t.sin_cos();
    let e = DVec2::new(a * c, b * s);
    let dist = (q - e).length();
    let inside = (q.x / a).powi(2) + (q.y / b).powi(2) < 1.0;
    if inside { -dist } else { dist }
}
