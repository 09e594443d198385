//! Regions (materials) and embedded curves: the scene's specs ([`RegionSpec`], [`CurveSpec`],
//! [`CurveShape`]), and their compiled form [`Regions`] that the mesher conforms to.
//!
//! Region `k` is its shape intersected with the domain, minus the regions before it; what is
//! left is the background (region 0, named first in [`Regions::names`]). The interfaces are
//! found on the boundaries of the regions' primitives (circles, ellipses, rectangles,
//! polygons, half-planes, under translations, rotations and scales): a stretch of such a
//! boundary is an interface where the region label differs on its two sides, both inside the
//! domain. Every interface and embedded curve is sampled as a 1-D mesh at the edge length
//! `h(x)` (as Gmsh meshes curves before surfaces); the points where stretches end or cross
//! (interfaces meeting each other or the outer boundary, curve ends, crossings) are shared
//! nodes. These chain nodes are the mesher's first fixed points (they never move, and lie
//! on their curve to rounding), and the chain edges are constrained: every rebuild is a
//! constrained Delaunay triangulation, and no flip removes a chain edge. Each triangle then
//! lies in one region, found at its centroid.

use std::collections::HashSet;

use glam::{DAffine2, DVec2};
use serde::{Deserialize, Serialize};

use crate::bbox::BBox;
use crate::distance::Distance;
use crate::geometry::Shape;
use crate::mesh::{InnerEdge, Mesh};

/// One region of a scene file: a shape (or, in a drawing, a formula over the labels), with
/// an optional edge length and minimum quality inside it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RegionSpec {
    /// The region's name (a physical surface in exports).
    pub name: String,
    /// Its shape (a scene with a `geometry`); a `Named` in it names its interface.
    #[serde(default, skip_serializing_if = "Option::is_none", with = "bare_option")]
    pub shape: Option<Shape>,
    /// In a drawing: a set formula over the primitives' labels (`C1 + C2`).
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub formula: String,
    /// An edge length inside the region (at most the scene's elsewhere).
    #[serde(default, skip_serializing_if = "Option::is_none", with = "bare_option")]
    pub h: Option<f64>,
    /// A minimum quality inside the region (the mesher keeps the largest asked anywhere).
    #[serde(default, skip_serializing_if = "Option::is_none", with = "bare_option")]
    pub q_min: Option<f64>,
}

/// The shape of an embedded curve.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum CurveShape {
    /// An open polyline through the points.
    Polyline {
        /// At least two points.
        points: Vec<[f64; 2]>,
    },
    /// A circular arc from angle `start` to `end` (radians, counter-clockwise when
    /// `end > start`).
    Arc {
        /// Centre.
        center: [f64; 2],
        /// Radius, > 0.
        radius: f64,
        /// Start angle (radians).
        start: f64,
        /// End angle (radians).
        end: f64,
    },
    /// A closed circle.
    Circle {
        /// Centre.
        center: [f64; 2],
        /// Radius, > 0.
        radius: f64,
    },
    /// A closed polygon.
    Polygon {
        /// At least three vertices.
        vertices: Vec<[f64; 2]>,
    },
}

/// An embedded curve: its edges are mesh edges with the mesh on both sides.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CurveSpec {
    /// The curve's name (its tag).
    pub name: String,
    /// Its shape.
    pub shape: CurveShape,
    /// An edge length along it (at most the size there).
    #[serde(default, skip_serializing_if = "Option::is_none", with = "bare_option")]
    pub h: Option<f64>,
}

/// A named point embedded in the mesh (a node that never moves).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PointSpec {
    /// Its name.
    pub name: String,
    /// Where it is.
    pub at: [f64; 2],
}

/// An optional field written bare (`h: 0.5`), as `crate::drawing`'s (kept here: the drawing
/// model uses this module, not the other way round).
mod bare_option {
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    /// Writes the value inside (called only for `Some`).
    pub fn serialize<T: Serialize, S: Serializer>(v: &Option<T>, s: S) -> Result<S::Ok, S::Error> {
        match v {
            Some(x) => x.serialize(s),
            None => s.serialize_none(),
        }
    }

    /// Reads a bare value as `Some`.
    pub fn deserialize<'de, T: Deserialize<'de>, D: Deserializer<'de>>(
        d: D,
    ) -> Result<Option<T>, D::Error> {
        T::deserialize(d).map(Some)
    }
}

/// A piece of a primitive's boundary (or of an embedded curve), parametrised on `[0, 1]`
/// (a closed piece periodically beyond).
#[derive(Clone, Debug)]
pub(crate) enum Geo {
    /// The segment from the first point to the second.
    Seg(DVec2, DVec2),
    /// `m` applied to the unit circle's point at angle `t0 + s (t1 - t0)`.
    Ell {
        /// The map of the unit circle.
        m: DAffine2,
        /// Start angle.
        t0: f64,
        /// End angle.
        t1: f64,
    },
}

impl Geo {
    fn at(&self, s: f64) -> DVec2 {
        match *self {
            Geo::Seg(a, b) => a + (b - a) * s,
            Geo::Ell { m, t0, t1 } => {
                let t = t0 + s * (t1 - t0);
                m.transform_point2(DVec2::new(t.cos(), t.sin()))
            }
        }
    }

    fn tangent(&self, s: f64) -> DVec2 {
        match *self {
            Geo::Seg(a, b) => b - a,
            Geo::Ell { m, t0, t1 } => {
                let t = t0 + s * (t1 - t0);
                m.transform_vector2(DVec2::new(-t.sin(), t.cos())) * (t1 - t0)
            }
        }
    }

    fn closed(&self) -> bool {
        match *self {
            Geo::Seg(..) => false,
            Geo::Ell { t0, t1, .. } => ((t1 - t0).abs() - std::f64::consts::TAU).abs() < 1e-12,
        }
    }

    /// Whether `m` maps the unit circle to a circle (a similarity).
    fn circle(m: &DAffine2) -> Option<(DVec2, f64)> {
        let (x, y) = (m.matrix2.x_axis, m.matrix2.y_axis);
        let r = x.length();
        ((y.length() - r).abs() <= 1e-14 * r && x.dot(y).abs() <= 1e-14 * r * r)
            .then_some((m.translation, r))
    }

    /// The parameter of the point of the piece nearest to `p`.
    fn param_of(&self, p: DVec2) -> f64 {
        match *self {
            Geo::Seg(a, b) => {
                let ab = b - a;
                ((p - a).dot(ab) / ab.length_squared()).clamp(0.0, 1.0)
            }
            Geo::Ell { m, t0, t1 } => {
                let span = t1 - t0;
                let wrap = self.closed();
                if Geo::circle(&m).is_some() {
                    let q = m.inverse().transform_point2(p);
                    let t = q.y.atan2(q.x);
                    let s = ((t - t0) / span).rem_euclid(1.0);
                    if wrap {
                        return s;
                    }
                    // An open arc: of the turns of s (and the ends), the nearest point.
                    let mut best = (f64::INFINITY, 0.0);
                    for c in [s, s + 1.0, s - 1.0, 0.0, 1.0] {
                        let c = c.clamp(0.0, 1.0);
                        let d = (self.at(c) - p).length_squared();
                        if d < best.0 {
                            best = (d, c);
                        }
                    }
                    return best.1;
                }
                // An ellipse: the best of a sampling, refined by golden sections.
                let n = 256;
                let f = |s: f64| (self.at(s) - p).length_squared();
                let mut best = (f64::INFINITY, 0.0);
                for k in 0..=n {
                    let s = k as f64 / n as f64;
                    let v = f(s);
                    if v < best.0 {
                        best = (v, s);
                    }
                }
                let (mut lo, mut hi) = (best.1 - 1.0 / n as f64, best.1 + 1.0 / n as f64);
                if !wrap {
                    lo = lo.max(0.0);
                    hi = hi.min(1.0);
                }
                let g = 0.5 * (5f64.sqrt() - 1.0);
                for _ in 0..80 {
                    let (x1, x2) = (hi - g * (hi - lo), lo + g * (hi - lo));
                    if f(x1) < f(x2) {
                        hi = x2;
                    } else {
                        lo = x1;
                    }
                }
                let s = 0.5 * (lo + hi);
                if wrap { s - s.floor() } else { s }
            }
        }
    }

    /// The distance from `p` to the piece.
    pub(crate) fn dist(&self, p: DVec2) -> f64 {
        if let Geo::Ell { m, .. } = self
            && self.closed()
            && let Some((c, r)) = Geo::circle(m)
        {
            return ((p - c).length() - r).abs();
        }
        (self.at(self.param_of(p)) - p).length()
    }

    /// A function whose sign changes across the piece's line (for crossings).
    fn side(&self, p: DVec2) -> f64 {
        match *self {
            Geo::Seg(a, b) => (b - a).normalize_or_zero().perp_dot(p - a),
            Geo::Ell { m, .. } => m.inverse().transform_point2(p).length() - 1.0,
        }
    }

    fn bbox(&self) -> (DVec2, DVec2) {
        match *self {
            Geo::Seg(a, b) => (a.min(b), a.max(b)),
            Geo::Ell { m, .. } => {
                let ext = m.matrix2.x_axis.abs() + m.matrix2.y_axis.abs();
                (m.translation - ext, m.translation + ext)
            }
        }
    }

    fn length(&self) -> f64 {
        let n = 256;
        (0..n)
            .map(|k| (self.at((k + 1) as f64 / n as f64) - self.at(k as f64 / n as f64)).length())
            .sum()
    }
}

/// The curves of a scene's interfaces and embedded curves by a mesh's tags: what the
/// refinement and the 6-node conversion put inner-edge midpoints on
/// ([`crate::refine::InnerCurves`]; [`Regions::curves_for`]).
pub struct RegionCurves<'a> {
    regions: &'a Regions,
    /// For each of the mesh's tags, the pieces of the chains of that name.
    by_tag: Vec<Vec<usize>>,
}

impl crate::refine::InnerCurves for RegionCurves<'_> {
    fn project(&self, tag: u32, p: DVec2) -> Option<DVec2> {
        let pieces = self.by_tag.get(tag as usize)?;
        let geo = pieces
            .iter()
            .map(|&k| &self.regions.pieces[k])
            .min_by(|a, b| a.dist(p).total_cmp(&b.dist(p)))?;
        Some(geo.at(geo.param_of(p)))
    }
}

/// What a compiled piece is.
#[derive(Clone, Debug)]
struct Piece {
    geo: Geo,
    /// The interface's name from a `Named` above the leaf, or the curve's name.
    name: Option<String>,
    /// The region whose shape it bounds (an index into the listed regions), or `None` for
    /// an embedded curve.
    region: Option<usize>,
    /// The curve's index, for an embedded curve.
    curve: Option<usize>,
    /// Its own edge length (a curve's `h`).
    h: Option<f64>,
}

/// A chain: the nodes of one stretch of an interface or curve, in order along it.
#[derive(Clone, Debug)]
pub struct Chain {
    /// Its tag: an index into [`Regions::tag_names`].
    pub tag: u32,
    /// Its nodes (indices into [`Regions::points`], the first fixed points of the scene).
    pub nodes: Vec<u32>,
    /// Whether the last node connects to the first.
    pub closed: bool,
    /// Whether it is an embedded curve (else an interface).
    pub curve: bool,
    piece: usize,
}

/// The compiled regions and curves of a scene: region labels, the chains and their nodes.
#[derive(Debug)]
pub struct Regions {
    /// Region names: the background first (index 0), then the listed regions in order.
    pub names: Vec<String>,
    shapes: Vec<Shape>,
    /// Each region's own edge length and minimum quality (background first).
    pub h: Vec<Option<f64>>,
    /// Each region's minimum quality (background first).
    pub q_min: Vec<Option<f64>>,
    /// The chain nodes: the scene's first fixed points.
    pub points: Vec<DVec2>,
    /// The chains.
    pub chains: Vec<Chain>,
    /// Names of the chains' tags.
    pub tag_names: Vec<String>,
    pieces: Vec<Geo>,
    locked: HashSet<(u32, u32)>,
    /// Segment index for [`Regions::near_chain`]: cell size and, per cell, the edges.
    grid: SegGrid,
}

#[derive(Debug, Default)]
struct SegGrid {
    cell: f64,
    origin: DVec2,
    nx: usize,
    ny: usize,
    cells: Vec<Vec<u32>>,
    edges: Vec<[u32; 2]>,
}

/// The label of a point outside the domain.
const OUTSIDE: i64 = -1;

/// Why a scene's regions or curves are refused: where (`regions/NAME`, `curves/NAME`) and what.
#[derive(Clone, Debug, PartialEq)]
pub struct RegionError {
    /// Where in the scene.
    pub path: String,
    /// What is wrong.
    pub message: String,
}

fn refuse(path: &str, message: String) -> RegionError {
    RegionError {
        path: path.to_owned(),
        message,
    }
}

/// The pieces of the boundaries of `shape`'s primitives, mapped by `m`, with the innermost
/// name above each.
fn pieces_of(
    shape: &Shape,
    m: DAffine2,
    name: Option<&str>,
    bbox: BBox,
    out: &mut Vec<(Geo, Option<String>)>,
) -> Result<(), String> {
    let v = |a: [f64; 2]| DVec2::new(a[0], a[1]);
    let named = || name.map(str::to_owned);
    match shape {
        Shape::Circle { center, radius } => out.push((
            Geo::Ell {
                m: m * DAffine2::from_translation(v(*center))
                    * DAffine2::from_scale(DVec2::splat(*radius)),
                t0: 0.0,
                t1: std::f64::consts::TAU,
            },
            named(),
        )),
        Shape::Ellipse { center, radii } => out.push((
            Geo::Ell {
                m: m * DAffine2::from_translation(v(*center)) * DAffine2::from_scale(v(*radii)),
                t0: 0.0,
                t1: std::f64::consts::TAU,
            },
            named(),
        )),
        Shape::Rectangle { min, max } => {
            let c = [
                DVec2::new(min[0], min[1]),
                DVec2::new(max[0], min[1]),
                DVec2::new(max[0], max[1]),
                DVec2::new(min[0], max[1]),
            ];
            for k in 0..4 {
                out.push((
                    Geo::Seg(m.transform_point2(c[k]), m.transform_point2(c[(k + 1) % 4])),
                    named(),
                ));
            }
        }
        Shape::Polygon { vertices } => {
            let n = vertices.len();
            for k in 0..n {
                out.push((
                    Geo::Seg(
                        m.transform_point2(v(vertices[k])),
                        m.transform_point2(v(vertices[(k + 1) % n])),
                    ),
                    named(),
                ));
            }
        }
        Shape::HalfPlane { point, normal } => {
            // The line, clipped generously to the box (mapped back into the leaf's frame).
            let inv = m.inverse();
            let corners = [
                DVec2::new(bbox.min[0], bbox.min[1]),
                DVec2::new(bbox.max[0], bbox.max[1]),
                DVec2::new(bbox.min[0], bbox.max[1]),
                DVec2::new(bbox.max[0], bbox.min[1]),
            ]
            .map(|c| inv.transform_point2(c));
            let p = v(*point);
            let dir = v(*normal).normalize().perp();
            let reach = corners
                .iter()
                .map(|c| (*c - p).length())
                .fold(0.0, f64::max)
                * 1.01;
            out.push((
                Geo::Seg(
                    m.transform_point2(p - dir * reach),
                    m.transform_point2(p + dir * reach),
                ),
                named(),
            ));
        }
        Shape::Union(v) | Shape::Intersection(v) => {
            for s in v {
                pieces_of(s, m, name, bbox, out)?;
            }
        }
        Shape::Difference(a, b) => {
            pieces_of(a, m, name, bbox, out)?;
            pieces_of(b, m, name, bbox, out)?;
        }
        Shape::Translate { offset, shape } => {
            pieces_of(
                shape,
                m * DAffine2::from_translation(v(*offset)),
                name,
                bbox,
                out,
            )?;
        }
        Shape::Rotate {
            angle,
            center,
            shape,
        } => {
            let c = v(*center);
            let r = DAffine2::from_translation(c)
                * DAffine2::from_angle(*angle)
                * DAffine2::from_translation(-c);
            pieces_of(shape, m * r, name, bbox, out)?;
        }
        Shape::Scale { factor, shape } => {
            pieces_of(
                shape,
                m * DAffine2::from_scale(DVec2::splat(*factor)),
                name,
                bbox,
                out,
            )?;
        }
        Shape::Named { name, shape } => pieces_of(shape, m, Some(name), bbox, out)?,
        Shape::Expr(_) => {
            return Err(
                "a typed expression's boundary cannot be traced as an interface (use circles, \
                 ellipses, rectangles, polygons or half-planes)"
                    .into(),
            );
        }
    }
    Ok(())
}

impl CurveShape {
    fn pieces(&self) -> Result<Vec<Geo>, String> {
        let v = |a: [f64; 2]| DVec2::new(a[0], a[1]);
        let finite = |a: &[f64; 2]| a[0].is_finite() && a[1].is_finite();
        match self {
            CurveShape::Polyline { points } => {
                if points.len() < 2 || !points.iter().all(finite) {
                    return Err("a polyline needs at least two finite points".into());
                }
                let mut out = Vec::new();
                for w in points.windows(2) {
                    if v(w[0]) == v(w[1]) {
                        return Err(format!("the polyline repeats the point {:?}", w[0]));
                    }
                    out.push(Geo::Seg(v(w[0]), v(w[1])));
                }
                Ok(out)
            }
            CurveShape::Polygon { vertices } => {
                if vertices.len() < 3 || !vertices.iter().all(finite) {
                    return Err("a polygon needs at least three finite vertices".into());
                }
                let n = vertices.len();
                Ok((0..n)
                    .map(|k| Geo::Seg(v(vertices[k]), v(vertices[(k + 1) % n])))
                    .collect())
            }
            CurveShape::Arc {
                center,
                radius,
                start,
                end,
            } => {
                let ok = finite(center)
                    && *radius > 0.0
                    && radius.is_finite()
                    && start.is_finite()
                    && end.is_finite()
                    && start != end
                    && (end - start).abs() <= std::f64::consts::TAU;
                if !ok {
                    return Err(
                        "an arc needs a finite centre, a positive radius and start ≠ end within a turn"
                            .into(),
                    );
                }
                Ok(vec![Geo::Ell {
                    m: DAffine2::from_translation(v(*center))
                        * DAffine2::from_scale(DVec2::splat(*radius)),
                    t0: *start,
                    t1: *end,
                }])
            }
            CurveShape::Circle { center, radius } => {
                if !(finite(center) && *radius > 0.0 && radius.is_finite()) {
                    return Err("a circle needs a finite centre and a positive radius".into());
                }
                Ok(vec![Geo::Ell {
                    m: DAffine2::from_translation(v(*center))
                        * DAffine2::from_scale(DVec2::splat(*radius)),
                    t0: 0.0,
                    t1: std::f64::consts::TAU,
                }])
            }
        }
    }
}

/// A stretch of a piece: parameters `a < b` (a closed piece's stretch may pass 1).
#[derive(Clone, Copy, Debug)]
struct Run {
    a: f64,
    b: f64,
    /// The whole closed piece (no end).
    whole: bool,
}

impl Regions {
    /// Compiles a scene's regions and curves against its domain. `spacing(x)` is the edge
    /// length the mesh will have near `x` (the chains are sampled at it); `background` names
    /// what the regions leave. Errors name the region or curve and what is wrong: a region
    /// outside the domain (empty), a curve leaving the domain, a boundary that cannot be
    /// traced.
    pub fn compile(
        domain: &dyn Distance,
        bbox: BBox,
        regions: &[(String, Shape, Option<f64>, Option<f64>)],
        curves: &[CurveSpec],
        background: &str,
        spacing: &dyn Fn(DVec2) -> f64,
    ) -> Result<Regions, RegionError> {
        let diam = bbox.diameter();
        let tol = 1e-9 * diam;
        let mut names = vec![background.to_owned()];
        for (k, (name, ..)) in regions.iter().enumerate() {
            if name.is_empty() || names.contains(name) {
                return Err(refuse(
                    &format!("regions/{k}"),
                    format!(
                        "region name {name:?} is empty or used twice (the background is {background:?})"
                    ),
                ));
            }
            names.push(name.clone());
        }
        let shapes: Vec<Shape> = regions.iter().map(|r| r.1.clone()).collect();
        let label = |p: DVec2| -> i64 {
            if !(domain.distance(p) < 0.0) {
                return OUTSIDE;
            }
            shapes
                .iter()
                .position(|s| s.distance(p) < 0.0)
                .map_or(0, |k| k as i64 + 1)
        };
        let mut pieces: Vec<Piece> = Vec::new();
        for (k, (name, shape, ..)) in regions.iter().enumerate() {
            let mut out = Vec::new();
            pieces_of(shape, DAffine2::IDENTITY, None, bbox, &mut out)
                .map_err(|e| refuse(&format!("regions/{name}"), e))?;
            for (geo, n) in out {
                pieces.push(Piece {
                    geo,
                    name: n,
                    region: Some(k),
                    curve: None,
                    h: None,
                });
            }
        }
        for (c, curve) in curves.iter().enumerate() {
            if curve.name.is_empty() {
                return Err(refuse(
                    &format!("curves/{c}"),
                    "a curve needs a name".into(),
                ));
            }
            if let Some(h) = curve.h
                && !(h.is_finite() && h > 0.0)
            {
                return Err(refuse(
                    &format!("curves/{}", curve.name),
                    format!("h = {h} is not a positive length"),
                ));
            }
            for geo in curve
                .shape
                .pieces()
                .map_err(|e| refuse(&format!("curves/{}", curve.name), e))?
            {
                pieces.push(Piece {
                    geo,
                    name: Some(curve.name.clone()),
                    region: None,
                    curve: Some(c),
                    h: curve.h,
                });
            }
        }
        let h_min = {
            // The finest spacing along the pieces, for the scan's resolution.
            let mut m = f64::INFINITY;
            for p in &pieces {
                for k in 0..=32 {
                    m = m.min(spacing(p.geo.at(k as f64 / 32.0)));
                }
                if let Some(h) = p.h {
                    m = m.min(h);
                }
            }
            m
        };
        if !(h_min.is_finite() && h_min > 0.0) {
            return Err(refuse(
                "regions",
                format!("the edge length {h_min} along the interfaces is not positive"),
            ));
        }
        // Each region has some area inside the domain (the areas are checked on a grid
        // after the chains; here: the region's label occurs somewhere along its pieces or
        // at a grid point).
        let eps = 1e-7 * diam;
        let mut runs: Vec<Vec<Run>> = Vec::with_capacity(pieces.len());
        let mut samples: Vec<usize> = Vec::with_capacity(pieces.len());
        for i in 0..pieces.len() {
            let piece = &pieces[i];
            let geo = &piece.geo;
            let len = geo.length();
            let m = ((8.0 * len / h_min).ceil() as usize).clamp(16, 2_000_000);
            samples.push(m);
            let covered = |x: DVec2, runs: &[Vec<Run>]| {
                (0..i).any(|j| {
                    pieces[j].geo.dist(x) < tol && {
                        let s = pieces[j].geo.param_of(x);
                        runs[j].iter().any(|r| in_run(r, s, pieces[j].geo.closed()))
                    }
                })
            };
            let on = |s: f64, runs: &[Vec<Run>]| -> bool {
                let x = geo.at(s);
                if piece.curve.is_some() {
                    return domain.distance(x) <= tol && !covered(x, runs);
                }
                let n = geo.tangent(s).perp().normalize_or_zero();
                let (l1, l2) = (label(x + n * eps), label(x - n * eps));
                l1 != l2 && l1 != OUTSIDE && l2 != OUTSIDE && !covered(x, runs)
            };
            if let Some(c) = piece.curve {
                // A curve may touch the boundary, not leave the domain.
                for k in 0..=m {
                    let x = geo.at(k as f64 / m as f64);
                    let d = domain.distance(x);
                    if !(d <= tol) {
                        return Err(refuse(
                            &format!("curves/{}", curves[c].name),
                            format!(
                                "the curve leaves the domain at ({:.6}, {:.6}) (d = {d:.3e})",
                                x.x, x.y
                            ),
                        ));
                    }
                }
            }
            let closed = geo.closed();
            let flags: Vec<bool> = (0..m + usize::from(!closed))
                .map(|k| on(k as f64 / m as f64, &runs))
                .collect();
            let mut mine = Vec::new();
            if flags.iter().all(|&f| f) && closed {
                mine.push(Run {
                    a: 0.0,
                    b: 1.0,
                    whole: true,
                });
            } else if flags.iter().any(|&f| f) {
                // Bisect each change between samples k (flag f) and k + 1.
                let edge = |k: usize, rising: bool| -> f64 {
                    let (mut lo, mut hi) = (k as f64 / m as f64, (k + 1) as f64 / m as f64);
                    for _ in 0..64 {
                        let mid = 0.5 * (lo + hi);
                        if on(mid, &runs) != rising {
                            lo = mid;
                        } else {
                            hi = mid;
                        }
                    }
                    if rising { hi } else { lo }
                };
                let count = flags.len();
                // Start the scan at a sample that is off (closed) or at 0 (open).
                let start = if closed {
                    flags.iter().position(|&f| !f).unwrap_or(0)
                } else {
                    0
                };
                let mut open_at: Option<f64> = None;
                if !closed && flags[0] {
                    open_at = Some(0.0);
                }
                let steps = if closed { count } else { count - 1 };
                for q in 0..steps {
                    let k = start + q;
                    let (f0, f1) = (flags[k % count], flags[(k + 1) % count]);
                    let base = k as f64 / m as f64;
                    let kk = k % count;
                    let shift = base - kk as f64 / m as f64;
                    if !f0 && f1 {
                        open_at = Some(edge(kk, true) + shift);
                    } else if f0
                        && !f1
                        && let Some(a) = open_at.take()
                    {
                        mine.push(Run {
                            a,
                            b: edge(kk, false) + shift,
                            whole: false,
                        });
                    }
                }
                if let Some(a) = open_at {
                    mine.push(Run {
                        a,
                        b: 1.0,
                        whole: false,
                    });
                }
                mine.retain(|r| r.b - r.a > 1e-12);
            }
            runs.push(mine);
        }
        // Each listed region must have some area in the domain: a sample of its label.
        for (k, (name, ..)) in regions.iter().enumerate() {
            let want = k as i64 + 1;
            let mut found = false;
            'outer: for (i, p) in pieces.iter().enumerate() {
                if p.region != Some(k) {
                    continue;
                }
                for r in &runs[i] {
                    let s = 0.5 * (r.a + r.b);
                    let x = p.geo.at(s);
                    let n = p.geo.tangent(s).perp().normalize_or_zero();
                    if label(x + n * eps) == want || label(x - n * eps) == want {
                        found = true;
                        break 'outer;
                    }
                }
            }
            if !found {
                // A region without an interface may still fill its part (one covering the
                // domain, or bounded only by the outer boundary): look on a grid.
                let g = 200;
                'grid: for j in 0..g {
                    for i in 0..g {
                        let x = DVec2::new(
                            bbox.min[0] + (bbox.max[0] - bbox.min[0]) * (i as f64 + 0.5) / g as f64,
                            bbox.min[1] + (bbox.max[1] - bbox.min[1]) * (j as f64 + 0.5) / g as f64,
                        );
                        if label(x) == want {
                            found = true;
                            break 'grid;
                        }
                    }
                }
            }
            if !found {
                return Err(refuse(
                    &format!("regions/{name}"),
                    "the region has no area inside the domain (outside it, or covered by the regions before it)".into(),
                ));
            }
        }
        // Hard points: the ends of every run, and the crossings of runs.
        let mut hard: Vec<DVec2> = Vec::new();
        let add_hard = |hard: &mut Vec<DVec2>, x: DVec2| {
            if !hard.iter().any(|&y| (y - x).length() < 1e3 * tol) {
                hard.push(x);
            }
        };
        for (i, rs) in runs.iter().enumerate() {
            for r in rs {
                if !r.whole {
                    add_hard(&mut hard, pieces[i].geo.at(r.a));
                    add_hard(&mut hard, pieces[i].geo.at(r.b));
                }
            }
        }
        let boxes: Vec<(DVec2, DVec2)> = pieces.iter().map(|p| p.geo.bbox()).collect();
        let lengths: Vec<f64> = pieces.iter().map(|p| p.geo.length()).collect();
        for i in 0..pieces.len() {
            for j in 0..pieces.len() {
                if i == j || runs[i].is_empty() || runs[j].is_empty() {
                    continue;
                }
                let (a, b) = (boxes[i], boxes[j]);
                if a.1.x < b.0.x - tol
                    || b.1.x < a.0.x - tol
                    || a.1.y < b.0.y - tol
                    || b.1.y < a.0.y - tol
                {
                    continue;
                }
                let (gi, gj) = (&pieces[i].geo, &pieces[j].geo);
                let m = samples[i];
                for r in &runs[i] {
                    let n = (((r.b - r.a) * m as f64).ceil() as usize).max(2);
                    let s_at = |k: usize| r.a + (r.b - r.a) * k as f64 / n as f64;
                    let mut prev = gj.side(gi.at(s_at(0)));
                    for k in 1..=n {
                        let cur = gj.side(gi.at(s_at(k)));
                        if (prev < 0.0) != (cur < 0.0) {
                            let (mut lo, mut hi) = (s_at(k - 1), s_at(k));
                            let neg_lo = prev < 0.0;
                            for _ in 0..80 {
                                let mid = 0.5 * (lo + hi);
                                if (gj.side(gi.at(mid)) < 0.0) == neg_lo {
                                    lo = mid;
                                } else {
                                    hi = mid;
                                }
                            }
                            let x = gi.at(0.5 * (lo + hi));
                            if gj.dist(x) < 100.0 * tol {
                                let sj = gj.param_of(x);
                                if runs[j].iter().any(|rj| in_run(rj, sj, gj.closed())) {
                                    add_hard(&mut hard, x);
                                }
                            }
                        }
                        prev = cur;
                    }
                }
            }
        }
        // Each hard point onto the pieces it lies on (alternating projections): where two
        // curves meet, the node is on both to rounding, whichever run end found it first.
        for x in &mut hard {
            let near: Vec<usize> = (0..pieces.len())
                .filter(|&i| !runs[i].is_empty() && pieces[i].geo.dist(*x) < 1e4 * tol)
                .collect();
            for _ in 0..if near.len() > 1 { 60 } else { 1 } {
                for &i in &near {
                    let g = &pieces[i].geo;
                    *x = g.at(g.param_of(*x));
                }
            }
        }
        // The chains: each run cut at the hard points on it, each part sampled at h(x).
        let mut points: Vec<DVec2> = Vec::new();
        let mut hard_node: Vec<u32> = vec![u32::MAX; hard.len()];
        let mut tag_names: Vec<String> = Vec::new();
        let mut chains: Vec<Chain> = Vec::new();
        for (i, piece) in pieces.iter().enumerate() {
            let geo = &piece.geo;
            let closed = geo.closed();
            for r in &runs[i] {
                // The hard points on this run, by parameter.
                let mut cuts: Vec<(f64, usize)> = Vec::new();
                // Slack in the parameter: the run ends are found to the cover tolerance.
                let slack = 1e4 * tol / lengths[i].max(1e-300);
                for (h, &x) in hard.iter().enumerate() {
                    if geo.dist(x) < 100.0 * tol {
                        let mut s = geo.param_of(x);
                        if closed && s < r.a - slack {
                            s += 1.0;
                        }
                        if r.whole || (s >= r.a - slack && s <= r.b + slack) {
                            cuts.push((s, h));
                        }
                    }
                }
                cuts.sort_by(|a, b| a.0.total_cmp(&b.0));
                cuts.dedup_by(|a, b| a.1 == b.1);
                let (ring, ends): (bool, Vec<(f64, Option<usize>)>) = if r.whole {
                    if cuts.is_empty() {
                        (true, vec![(0.0, None), (1.0, None)])
                    } else {
                        let mut e: Vec<(f64, Option<usize>)> =
                            cuts.iter().map(|&(s, h)| (s, Some(h))).collect();
                        e.push((cuts[0].0 + 1.0, Some(cuts[0].1)));
                        (false, e)
                    }
                } else {
                    (false, cuts.iter().map(|&(s, h)| (s, Some(h))).collect())
                };
                if ends.len() < 2 {
                    continue;
                }
                // Each stretch between hard points is a chain of its own, tagged by the
                // piece's name, else "region|other" at its middle.
                for w in 0..ends.len() - 1 {
                    let (u, hu) = ends[w];
                    let (v, hv) = ends[w + 1];
                    let tag_name = match &piece.name {
                        Some(n) => n.clone(),
                        None => {
                            let s = 0.5 * (u + v);
                            let x = geo.at(s);
                            let n = geo.tangent(s).perp().normalize_or_zero();
                            let (l1, l2) = (label(x + n * eps), label(x - n * eps));
                            let own = piece.region.map_or(0, |k| k as i64 + 1);
                            let other = if l1 == own { l2 } else { l1 };
                            let nm =
                                |l: i64| names.get(l.max(0) as usize).cloned().unwrap_or_default();
                            format!("{}|{}", nm(own), nm(other))
                        }
                    };
                    let tag = match tag_names.iter().position(|t| *t == tag_name) {
                        Some(t) => t as u32,
                        None => {
                            tag_names.push(tag_name);
                            (tag_names.len() - 1) as u32
                        }
                    };
                    let mut nodes: Vec<u32> = Vec::new();
                    let mut node_of = |h: Option<usize>, x: DVec2| -> u32 {
                        match h {
                            Some(h) => {
                                if hard_node[h] == u32::MAX {
                                    hard_node[h] = points.len() as u32;
                                    points.push(hard[h]);
                                }
                                hard_node[h]
                            }
                            None => {
                                points.push(x);
                                (points.len() - 1) as u32
                            }
                        }
                    };
                    nodes.push(node_of(hu, geo.at(u)));
                    // ∫ ds / h along [u, v], tabulated.
                    let q = (((v - u) * samples[i] as f64).ceil() as usize).max(8);
                    let mut table = vec![0.0f64; q + 1];
                    for k in 0..q {
                        let s0 = u + (v - u) * k as f64 / q as f64;
                        let s1 = u + (v - u) * (k + 1) as f64 / q as f64;
                        let (x0, x1) = (geo.at(s0), geo.at(s1));
                        let mut hx = spacing(0.5 * (x0 + x1));
                        if let Some(h) = piece.h {
                            hx = hx.min(h);
                        }
                        table[k + 1] = table[k] + (x1 - x0).length() / hx;
                    }
                    let total = table[q];
                    // Edges of at most 1.1 h: a longer chain edge pulls the free nodes on
                    // both sides onto it (the bar force attracts beyond about 1.2 h).
                    let n = ((total / 1.1).ceil() as usize).max(if ring { 3 } else { 1 });
                    for kk in 1..n {
                        let target = total * kk as f64 / n as f64;
                        let k = table.partition_point(|&t| t < target).clamp(1, q);
                        let f = (target - table[k - 1]) / (table[k] - table[k - 1]).max(1e-300);
                        let s = u + (v - u) * ((k - 1) as f64 + f) / q as f64;
                        nodes.push(node_of(None, geo.at(s)));
                    }
                    if !ring {
                        nodes.push(node_of(hv, geo.at(v)));
                    }
                    chains.push(Chain {
                        tag,
                        nodes,
                        closed: ring,
                        curve: piece.curve.is_some(),
                        piece: i,
                    });
                }
            }
        }
        // Chain nodes must not coincide (a stretch shorter than the rounding).
        let mut locked = HashSet::new();
        let mut edges = Vec::new();
        for c in &chains {
            let n = c.nodes.len();
            let m = if c.closed { n } else { n - 1 };
            for k in 0..m {
                let (a, b) = (c.nodes[k], c.nodes[(k + 1) % n]);
                if a == b || (points[a as usize] - points[b as usize]).length() < 1e-6 * h_min {
                    return Err(refuse(
                        &piece_path(&pieces[c.piece], regions, curves),
                        format!(
                            "two interface nodes coincide near ({:.6}, {:.6}): interfaces or curves touch at a point there",
                            points[a as usize].x, points[a as usize].y
                        ),
                    ));
                }
                locked.insert((a.min(b), a.max(b)));
                edges.push([a, b]);
            }
        }
        // Two chain edges that cross (curves tangent to each other, a touching point) are
        // refused: no mesh edge can be both.
        let grid = SegGrid::new(&points, &edges);
        if let Some((e, f)) = grid.crossing(&points) {
            let p = points[edges[e][0] as usize];
            let _ = f;
            return Err(refuse(
                "regions",
                format!(
                    "two interfaces or curves touch or cross where no node can be shared, near ({:.6}, {:.6})",
                    p.x, p.y
                ),
            ));
        }
        let mut h = vec![None];
        let mut q_min = vec![None];
        for r in regions {
            h.push(r.2);
            q_min.push(r.3);
        }
        Ok(Regions {
            names,
            shapes,
            h,
            q_min,
            points,
            chains,
            tag_names,
            pieces: pieces.into_iter().map(|p| p.geo).collect(),
            locked,
            grid,
        })
    }

    /// The region of a point inside the domain.
    pub fn label(&self, p: DVec2) -> u32 {
        self.shapes
            .iter()
            .position(|s| s.distance(p) < 0.0)
            .map_or(0, |k| k as u32 + 1)
    }

    /// The number of chain nodes (the scene's first fixed points).
    pub fn node_count(&self) -> usize {
        self.points.len()
    }

    /// Whether the edge `a`-`b` (node indices of the mesher, chain nodes first) is a chain
    /// edge, which no flip may remove.
    #[inline]
    pub fn is_locked(&self, a: u32, b: u32) -> bool {
        let n = self.points.len() as u32;
        a < n && b < n && self.locked.contains(&(a.min(b), a.max(b)))
    }

    /// The chain edges, each once.
    pub fn edges(&self) -> &[[u32; 2]] {
        &self.grid.edges
    }

    /// The tag of each chain edge, as [`Regions::edges`] lists them.
    fn edge_tags(&self) -> Vec<u32> {
        let mut out = Vec::new();
        for c in &self.chains {
            let n = c.nodes.len();
            let m = if c.closed { n } else { n - 1 };
            out.extend(std::iter::repeat_n(c.tag, m));
        }
        out
    }

    /// The nodes of `p` from `from` on within `tol` of a chain edge (free nodes that would
    /// sit on a constrained edge), sorted.
    pub fn near_chain(&self, p: &[DVec2], from: usize, tol: f64) -> Vec<usize> {
        (from..p.len())
            .filter(|&i| self.grid.near(&self.points, p[i], tol))
            .collect()
    }

    /// The largest distance of a chain node from its curve (0 up to rounding).
    pub fn max_off_curve(&self, points: &[DVec2]) -> (f64, usize) {
        let mut worst = (0.0, 0);
        for c in &self.chains {
            for &v in &c.nodes {
                if let Some(&q) = points.get(v as usize) {
                    let d = self.pieces[c.piece].dist(q);
                    if d > worst.0 {
                        worst = (d, v as usize);
                    }
                }
            }
        }
        worst
    }

    /// The curves of the chains by the tags of `tag_names` (a mesh's [`Mesh::tag_names`]):
    /// the projector [`crate::output::produce_on`], [`crate::refine::refine_on`] and
    /// [`crate::refine::to_quadratic_on`] take. A tag that names no chain projects nowhere.
    pub fn curves_for(&self, tag_names: &[String]) -> RegionCurves<'_> {
        let by_tag = tag_names
            .iter()
            .map(|name| {
                let mut pieces: Vec<usize> = self
                    .chains
                    .iter()
                    .filter(|c| self.tag_names.get(c.tag as usize) == Some(name))
                    .map(|c| c.piece)
                    .collect();
                pieces.sort_unstable();
                pieces.dedup();
                pieces
            })
            .collect();
        RegionCurves {
            regions: self,
            by_tag,
        }
    }

    /// Makes the centroid labels agree with the chains: the triangles connected across edges
    /// that are no chain edge form one piece, and each piece takes the label of the most of
    /// its area. A centroid decides alone only where the mesh is settled; a sliver between a
    /// chain's chord and its curve (an unconverged mesh) has its centroid on the other side
    /// of the curve than the chain puts it, and would cross the interface. Pieces whose
    /// triangles all agree (every converged mesh) are left as they are.
    fn settle_labels(&self, mesh: &mut Mesh) {
        let nt = mesh.triangles.len();
        let areas = mesh.areas();
        let mut piece = vec![u32::MAX; nt];
        let mut stack = Vec::new();
        let mut members = Vec::new();
        for seed in 0..nt {
            if piece[seed] != u32::MAX {
                continue;
            }
            piece[seed] = seed as u32;
            stack.push(seed);
            members.clear();
            while let Some(t) = stack.pop() {
                members.push(t);
                let tri = mesh.triangles[t];
                for k in 0..3 {
                    let u = mesh.neighbours[t][k];
                    if u == crate::mesh::NO_NEIGHBOUR || piece[u as usize] != u32::MAX {
                        continue;
                    }
                    if self.is_locked(tri[k], tri[(k + 1) % 3]) {
                        continue;
                    }
                    piece[u as usize] = seed as u32;
                    stack.push(u as usize);
                }
            }
            let first = mesh.regions[members[0]];
            if members.iter().all(|&t| mesh.regions[t] == first) {
                continue;
            }
            let mut weight = vec![0.0f64; self.names.len()];
            for &t in &members {
                if let Some(w) = weight.get_mut(mesh.regions[t] as usize) {
                    *w += areas[t];
                }
            }
            let best = (0..weight.len())
                .max_by(|&a, &b| weight[a].total_cmp(&weight[b]).then(b.cmp(&a)))
                .unwrap_or(0) as u32;
            for &t in &members {
                mesh.regions[t] = best;
            }
        }
    }

    /// Fills the regions and inner edges of `mesh` (its first nodes are the chain nodes, in
    /// order): each triangle's region at its centroid, each chain edge with its tag (added to
    /// the mesh's tag names) and the regions beside it. An error names a chain edge that is
    /// not a mesh edge (never, by construction).
    pub fn apply(&self, mesh: &mut Mesh) -> Result<(), String> {
        mesh.region_names = self.names.clone();
        mesh.regions = mesh
            .triangles
            .iter()
            .map(|t| {
                let c = (mesh.points[t[0] as usize]
                    + mesh.points[t[1] as usize]
                    + mesh.points[t[2] as usize])
                    / 3.0;
                self.label(c)
            })
            .collect();
        self.settle_labels(mesh);
        let tag_of: Vec<u32> = self
            .tag_names
            .iter()
            .map(|n| match mesh.tag_names.iter().position(|t| t == n) {
                Some(k) => k as u32,
                None => {
                    mesh.tag_names.push(n.clone());
                    (mesh.tag_names.len() - 1) as u32
                }
            })
            .collect();
        // The triangle on the left of each directed edge.
        let mut left_of = std::collections::HashMap::with_capacity(3 * mesh.triangles.len());
        for (ti, t) in mesh.triangles.iter().enumerate() {
            for k in 0..3 {
                left_of.insert((t[k], t[(k + 1) % 3]), ti as u32);
            }
        }
        let tags = self.edge_tags();
        let mut inner = Vec::with_capacity(tags.len());
        for (e, &tag) in self.edges().iter().zip(&tags) {
            let (a, b) = (e[0], e[1]);
            let (l, r) = (left_of.get(&(a, b)), left_of.get(&(b, a)));
            let (Some(&l), Some(&r)) = (l, r) else {
                let (pa, pb) = (mesh.points[a as usize], mesh.points[b as usize]);
                return Err(format!(
                    "the interface edge {a}-{b} from {pa:?} to {pb:?} is not an interior edge of the mesh"
                ));
            };
            inner.push(InnerEdge {
                nodes: [a, b],
                tag: tag_of[tag as usize],
                left: mesh.regions[l as usize],
                right: mesh.regions[r as usize],
            });
        }
        inner.sort_by_key(|e| e.nodes);
        mesh.inner_edges = inner;
        Ok(())
    }
}

fn piece_path(
    piece: &Piece,
    regions: &[(String, Shape, Option<f64>, Option<f64>)],
    curves: &[CurveSpec],
) -> String {
    match (piece.region, piece.curve) {
        (Some(k), _) => format!("regions/{}", regions[k].0),
        (_, Some(c)) => format!("curves/{}", curves[c].name),
        _ => "regions".into(),
    }
}

fn in_run(r: &Run, s: f64, closed: bool) -> bool {
    if r.whole {
        return true;
    }
    let slack = 1e-9;
    let inside = |s: f64| s >= r.a - slack && s <= r.b + slack;
    inside(s) || (closed && (inside(s + 1.0) || inside(s - 1.0)))
}

impl SegGrid {
    fn new(points: &[DVec2], edges: &[[u32; 2]]) -> Self {
        if edges.is_empty() {
            return SegGrid::default();
        }
        let (mut lo, mut hi) = (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY));
        let mut longest: f64 = 0.0;
        for e in edges {
            let (a, b) = (points[e[0] as usize], points[e[1] as usize]);
            lo = lo.min(a).min(b);
            hi = hi.max(a).max(b);
            longest = longest.max((b - a).length());
        }
        let span = (hi - lo).max_element().max(1e-300);
        let cell = longest.max(span / 2048.0).max(1e-300);
        let nx = (((hi.x - lo.x) / cell) as usize + 1).min(4096);
        let ny = (((hi.y - lo.y) / cell) as usize + 1).min(4096);
        let mut g = SegGrid {
            cell,
            origin: lo,
            nx,
            ny,
            cells: vec![Vec::new(); nx * ny],
            edges: edges.to_vec(),
        };
        for (k, e) in edges.iter().enumerate() {
            let (a, b) = (points[e[0] as usize], points[e[1] as usize]);
            let (i0, j0) = g.cell_of(a.min(b));
            let (i1, j1) = g.cell_of(a.max(b));
            for j in j0..=j1 {
                for i in i0..=i1 {
                    g.cells[j * nx + i].push(k as u32);
                }
            }
        }
        g
    }

    fn cell_of(&self, p: DVec2) -> (usize, usize) {
        let q = (p - self.origin) / self.cell;
        (
            (q.x.max(0.0) as usize).min(self.nx - 1),
            (q.y.max(0.0) as usize).min(self.ny - 1),
        )
    }

    /// Whether `q` is within `tol` of a chain edge (not at its ends' nodes themselves).
    fn near(&self, points: &[DVec2], q: DVec2, tol: f64) -> bool {
        if self.edges.is_empty() {
            return false;
        }
        let (i0, j0) = self.cell_of(q - DVec2::splat(tol));
        let (i1, j1) = self.cell_of(q + DVec2::splat(tol));
        for j in j0..=j1 {
            for i in i0..=i1 {
                for &k in &self.cells[j * self.nx + i] {
                    let e = self.edges[k as usize];
                    let (a, b) = (points[e[0] as usize], points[e[1] as usize]);
                    if crate::distance::segment_distance_sq(q, a, b) <= tol * tol {
                        return true;
                    }
                }
            }
        }
        false
    }

    /// Two edges that cross or overlap (sharing no node), if any.
    fn crossing(&self, points: &[DVec2]) -> Option<(usize, usize)> {
        for cell in &self.cells {
            for (x, &e) in cell.iter().enumerate() {
                for &f in &cell[x + 1..] {
                    let (ea, fa) = (self.edges[e as usize], self.edges[f as usize]);
                    if ea.iter().any(|v| fa.contains(v)) {
                        continue;
                    }
                    let (a, b) = (points[ea[0] as usize], points[ea[1] as usize]);
                    let (c, d) = (points[fa[0] as usize], points[fa[1] as usize]);
                    let o = |p: DVec2, q: DVec2, r: DVec2| (q - p).perp_dot(r - p);
                    let (d1, d2) = (o(a, b, c), o(a, b, d));
                    let (d3, d4) = (o(c, d, a), o(c, d, b));
                    if d1 == 0.0 && d2 == 0.0 {
                        // Collinear: an overlap of their extents along the line.
                        let u = (b - a).normalize_or_zero();
                        let (s0, s1) = (0.0, (b - a).dot(u));
                        let (t0, t1) = ((c - a).dot(u), (d - a).dot(u));
                        let (t0, t1) = (t0.min(t1), t0.max(t1));
                        if t0 < s1 && t1 > s0 {
                            return Some((e as usize, f as usize));
                        }
                        continue;
                    }
                    if d1 * d2 <= 0.0 && d3 * d4 <= 0.0 {
                        return Some((e as usize, f as usize));
                    }
                }
            }
        }
        None
    }
}

impl Regions {
    /// Checks `mesh` against these regions ([`Mesh::validate_regions_on`]): the mesh's own
    /// invariants and conformity ([`Mesh::validate`]), the region names, each triangle's
    /// region at its centroid, every chain edge's nodes present (a 3-node mesh of these
    /// regions lists every chain edge) and every node of an inner edge on its curve within
    /// `1e-10` of the mesh's extent.
    pub fn validate_mesh(&self, mesh: &Mesh) -> Result<(), crate::error::InvalidMesh> {
        use crate::error::InvalidMesh;
        mesh.validate()?;
        if mesh.region_names != self.names {
            return Err(InvalidMesh(format!(
                "region names {:?}, the scene's are {:?}",
                mesh.region_names, self.names
            )));
        }
        if mesh.regions.len() != mesh.triangles.len() {
            return Err(InvalidMesh(format!(
                "{} region entries for {} triangles",
                mesh.regions.len(),
                mesh.triangles.len()
            )));
        }
        for (t, tri) in mesh.triangles.iter().enumerate() {
            let c = (mesh.points[tri[0] as usize]
                + mesh.points[tri[1] as usize]
                + mesh.points[tri[2] as usize])
                / 3.0;
            let want = self.label(c);
            // A triangle on a chain edge whose centroid lies between the chord and the curve
            // (an unsettled sliver) is in the region the chain puts it in, not the curve:
            // conformity (`validate`) decides there.
            let n_chain = self.points.len() as u32;
            let on_chord = tri.iter().filter(|&&v| v < n_chain).count() >= 2 && {
                let longest = (0..3)
                    .map(|k| {
                        (mesh.points[tri[k] as usize] - mesh.points[tri[(k + 1) % 3] as usize])
                            .length()
                    })
                    .fold(0.0, f64::max);
                self.pieces
                    .iter()
                    .map(|g| g.dist(c))
                    .fold(f64::INFINITY, f64::min)
                    <= longest
            };
            if mesh.regions[t] != want && !on_chord {
                return Err(InvalidMesh(format!(
                    "triangle {t} with its centroid at {c:?} is in region {} ({}), the scene says {} ({})",
                    mesh.regions[t],
                    self.names
                        .get(mesh.regions[t] as usize)
                        .map_or("?", |s| s.as_str()),
                    want,
                    self.names[want as usize]
                )));
            }
        }
        let mut chain_edges = 0;
        for c in &self.chains {
            chain_edges += if c.closed {
                c.nodes.len()
            } else {
                c.nodes.len() - 1
            };
        }
        if mesh.inner_edges.len() < chain_edges {
            return Err(InvalidMesh(format!(
                "{} inner edges for {chain_edges} interface and curve edges",
                mesh.inner_edges.len()
            )));
        }
        let tol = 1e-10 * mesh.extent().max(1e-300);
        for e in &mesh.inner_edges {
            for v in e.nodes {
                let q = mesh.points[v as usize];
                let d = self
                    .pieces
                    .iter()
                    .map(|g| g.dist(q))
                    .fold(f64::INFINITY, f64::min);
                if !(d <= tol) {
                    return Err(InvalidMesh(format!(
                        "node {v} at {q:?} of the inner edge {:?} ({}) is {d:e} off its curve",
                        e.nodes,
                        mesh.tag_names
                            .get(e.tag as usize)
                            .map_or("?", |s| s.as_str())
                    )));
                }
            }
        }
        Ok(())
    }
}

/// One region's share of a mesh ([`region_stats`]): what `kmg check`, `kmg mesh` and the run
/// report list per region.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RegionStat {
    /// The region's name.
    pub name: String,
    /// Its triangles.
    pub triangles: usize,
    /// Its area (the sum of its triangles' areas).
    pub area: f64,
    /// Its worst triangle quality (1 for a region without triangles).
    pub q_min: f64,
    /// Its mean triangle quality (0 without triangles).
    pub q_mean: f64,
}

/// Triangles, area and quality of each region of `mesh`, in the order of its region names.
pub fn region_stats(mesh: &Mesh) -> Vec<RegionStat> {
    let q = mesh.qualities();
    let areas = mesh.areas();
    let mut out: Vec<RegionStat> = mesh
        .region_names
        .iter()
        .map(|n| RegionStat {
            name: n.clone(),
            triangles: 0,
            area: 0.0,
            q_min: 1.0,
            q_mean: 0.0,
        })
        .collect();
    for t in 0..mesh.triangles.len() {
        let r = mesh.region_of(t) as usize;
        if let Some(s) = out.get_mut(r) {
            s.triangles += 1;
            s.area += areas[t];
            s.q_min = s.q_min.min(q[t]);
            s.q_mean += q[t];
        }
    }
    for s in &mut out {
        if s.triangles > 0 {
            s.q_mean /= s.triangles as f64;
        }
    }
    out
}

/// The lines `kmg check` and `kmg mesh` print for the regions and inner edges of `mesh`
/// (none for a mesh of one region without inner edges).
pub fn region_lines(mesh: &Mesh) -> Vec<String> {
    if mesh.regions.is_empty() && mesh.inner_edges.is_empty() {
        return Vec::new();
    }
    let mut lines = Vec::new();
    for s in region_stats(mesh) {
        lines.push(format!(
            "region          {}: {} triangles, area {:.9}, q_min {:.4}, q_mean {:.4}",
            s.name, s.triangles, s.area, s.q_min, s.q_mean
        ));
    }
    let mut by_tag: Vec<(u32, usize)> = Vec::new();
    for e in &mesh.inner_edges {
        match by_tag.iter_mut().find(|(t, _)| *t == e.tag) {
            Some(x) => x.1 += 1,
            None => by_tag.push((e.tag, 1)),
        }
    }
    by_tag.sort_unstable();
    let list: Vec<String> = by_tag
        .iter()
        .map(|(t, n)| {
            format!(
                "{} ({n})",
                mesh.tag_names.get(*t as usize).map_or("?", |s| s.as_str())
            )
        })
        .collect();
    lines.push(format!(
        "inner edges     {}{}{}",
        mesh.inner_edges.len(),
        if list.is_empty() { "" } else { ": " },
        list.join(", ")
    ));
    lines
}
