//! Outlines imported from SVG and DXF files as drawing primitives: every closed outline
//! becomes a polygon (curves flattened to a chord tolerance), a DXF circle stays a circle, and
//! the set formula subtracts the outlines that lie inside others ([`to_drawing`]).
//!
//! - [`svg`] reads paths and shapes (`usvg`, transforms applied, y pointing up);
//! - [`dxf`] reads ASCII DXF: `LINE`, `LWPOLYLINE`/`POLYLINE` (with bulges), `ARC`, `CIRCLE`;
//!   lines and arcs are chained end to end into closed outlines.
//!
//! An outline that does not close, crosses itself or crosses another is refused with an
//! error that names it and where.
//!
//! ```
//! use kmg_core::import::{self, ImportOptions};
//! let svg = r#"<svg xmlns="http://www.w3.org/2000/svg" width="20" height="10">
//!     <path d="M 0 0 H 20 V 10 H 0 Z"/></svg>"#;
//! let d = import::svg::read(svg, &ImportOptions::default()).unwrap();
//! assert_eq!(d.primitives.len(), 1);
//! ```

pub mod dxf;
pub mod svg;

use std::path::Path;

use glam::DVec2;
use thiserror::Error;

use crate::drawing::{Drawing, Primitive, PrimitiveShape};
use crate::geometry::{polygon_area, polygon_self_intersection};

/// The unit the imported coordinates are given in.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Unit {
    /// The file's own numbers: SVG user units after the viewBox (CSS pixels, 96 per inch),
    /// DXF drawing units.
    #[default]
    Source,
    /// Millimetres.
    Millimetre,
    /// Centimetres.
    Centimetre,
    /// Metres.
    Metre,
    /// Inches.
    Inch,
}

impl Unit {
    /// Millimetres per unit (`None` for [`Unit::Source`]).
    pub fn millimetres(self) -> Option<f64> {
        match self {
            Unit::Source => None,
            Unit::Millimetre => Some(1.0),
            Unit::Centimetre => Some(10.0),
            Unit::Metre => Some(1000.0),
            Unit::Inch => Some(25.4),
        }
    }
}

/// How to import.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImportOptions {
    /// The unit of the resulting coordinates.
    pub unit: Unit,
    /// The largest distance between a curve and its flattened chords, in the resulting unit;
    /// `None`: 1e-4 of the outlines' bounding box diagonal.
    pub tolerance: Option<f64>,
}

impl Default for ImportOptions {
    fn default() -> Self {
        Self {
            unit: Unit::Source,
            tolerance: None,
        }
    }
}

impl ImportOptions {
    /// Sets the unit.
    pub fn with_unit(mut self, unit: Unit) -> Self {
        self.unit = unit;
        self
    }
    /// Sets the flattening tolerance.
    pub fn with_tolerance(mut self, tolerance: f64) -> Self {
        self.tolerance = Some(tolerance);
        self
    }
}

/// Why an outline file could not be imported.
#[derive(Clone, Debug, PartialEq, Error)]
pub enum ImportError {
    /// The file could not be read.
    #[error("{path}: {message}")]
    Io {
        /// The file.
        path: String,
        /// What the system said.
        message: String,
    },
    /// The file is not valid SVG or DXF.
    #[error("{message}")]
    Syntax {
        /// What is wrong, with its line where known.
        message: String,
    },
    /// An outline cannot be used as a domain boundary.
    #[error("{what}: {message}")]
    Outline {
        /// Which outline (SVG: the path's id or number; DXF: the entity and its line).
        what: String,
        /// What is wrong (open, crossing itself, ...).
        message: String,
    },
    /// The file holds nothing that can be imported.
    #[error("{0}")]
    Empty(String),
}

/// A closed outline found in a file, before it becomes a primitive.
#[derive(Clone, Debug, PartialEq)]
pub enum Outline {
    /// A closed polygon (the last vertex joins the first).
    Polygon {
        /// Where it comes from, for errors.
        what: String,
        /// The vertices.
        vertices: Vec<DVec2>,
    },
    /// An exact circle (DXF `CIRCLE`).
    Circle {
        /// Where it comes from, for errors.
        what: String,
        /// Centre.
        center: DVec2,
        /// Radius.
        radius: f64,
    },
}

impl Outline {
    fn what(&self) -> &str {
        match self {
            Outline::Polygon { what, .. } | Outline::Circle { what, .. } => what,
        }
    }

    fn scaled(self, s: f64) -> Self {
        match self {
            Outline::Polygon { what, vertices } => Outline::Polygon {
                what,
                vertices: vertices.into_iter().map(|v| v * s).collect(),
            },
            Outline::Circle {
                what,
                center,
                radius,
            } => Outline::Circle {
                what,
                center: center * s,
                radius: radius * s,
            },
        }
    }

    /// Whether the point is inside (even–odd for polygons).
    fn contains(&self, p: DVec2) -> bool {
        match self {
            Outline::Circle { center, radius, .. } => (p - *center).length() < *radius,
            Outline::Polygon { vertices, .. } => {
                crate::geometry::polygon_nearest(p, vertices.len(), |i| vertices[i]).0 < 0.0
            }
        }
    }

    /// A point of the outline (for nesting tests).
    fn sample(&self) -> DVec2 {
        match self {
            Outline::Circle { center, radius, .. } => *center + DVec2::new(*radius, 0.0),
            Outline::Polygon { vertices, .. } => vertices[0],
        }
    }

    /// The outline's area.
    pub fn area(&self) -> f64 {
        match self {
            Outline::Circle { radius, .. } => std::f64::consts::PI * radius * radius,
            Outline::Polygon { vertices, .. } => polygon_area(vertices).abs(),
        }
    }
}

/// Removes repeated vertices (within `eps`) and the closing vertex equal to the first.
fn clean(mut v: Vec<DVec2>, eps: f64) -> Vec<DVec2> {
    v.dedup_by(|a, b| (*a - *b).length() <= eps);
    while v.len() > 1 && (v[0] - v[v.len() - 1]).length() <= eps {
        v.pop();
    }
    v
}

/// Checks the outlines (at least three vertices, not crossing themselves or each other) and
/// makes the drawing: polygons `P1, P2, ...` and circles `C1, ...`, with the formula that
/// subtracts the outlines nested an odd number of times inside others
/// (`(P1) - (P2 + C1) + (P3)` for an island inside a hole inside `P1`).
pub fn to_drawing(outlines: Vec<Outline>) -> Result<Drawing, ImportError> {
    to_drawing_with_pieces(outlines, &[])
}

/// [`to_drawing`] with the first vertex of each original piece of each outline (`pieces[i]`
/// for `outlines[i]`, missing or empty: none known): the polygons' [`Primitive::pieces`].
fn to_drawing_with_pieces(
    outlines: Vec<Outline>,
    pieces: &[Vec<DVec2>],
) -> Result<Drawing, ImportError> {
    if outlines.is_empty() {
        return Err(ImportError::Empty(
            "the file has no closed outline to import".into(),
        ));
    }
    let mut outlines = outlines;
    // A coordinate past f64 (a huge value in the file, or one scaled by its unit) is named with
    // its outline, not later as the drawing's.
    for o in &outlines {
        let bad = match o {
            Outline::Polygon { vertices, .. } => vertices.iter().find(|v| !v.is_finite()).copied(),
            Outline::Circle { center, radius, .. } => {
                (!(center.is_finite() && radius.is_finite())).then_some(*center)
            }
        };
        if let Some(p) = bad {
            return Err(ImportError::Outline {
                what: o.what().to_owned(),
                message: format!(
                    "a point of the outline is not a finite number ({}, {}): a coordinate, \
                     bulge or radius too large (for the unit)",
                    p.x, p.y
                ),
            });
        }
    }
    for o in &mut outlines {
        if let Outline::Polygon { what, vertices } = o {
            let size = vertices
                .iter()
                .fold((DVec2::INFINITY, DVec2::NEG_INFINITY), |(a, b), &v| {
                    (a.min(v), b.max(v))
                });
            let eps = 1e-12 * (size.1 - size.0).length();
            let v = clean(std::mem::take(vertices), eps);
            if v.len() < 3 {
                return Err(ImportError::Outline {
                    what: what.clone(),
                    message: format!(
                        "the outline has {} distinct vertices; at least 3 are needed",
                        v.len()
                    ),
                });
            }
            if let Some((i, j)) = polygon_self_intersection(&v) {
                let at = |k: usize| v[k];
                return Err(ImportError::Outline {
                    what: what.clone(),
                    message: format!(
                        "the outline crosses itself: its segment from ({:.6}, {:.6}) and its segment from ({:.6}, {:.6}) meet",
                        at(i).x,
                        at(i).y,
                        at(j).x,
                        at(j).y
                    ),
                });
            }
            if polygon_area(&v) == 0.0 {
                return Err(ImportError::Outline {
                    what: what.clone(),
                    message: "the outline has zero area".into(),
                });
            }
            *vertices = v;
        }
    }
    // Outlines must not cross each other: each one's sample point decides nesting.
    for i in 0..outlines.len() {
        for j in i + 1..outlines.len() {
            if let Some(p) = crossing(&outlines[i], &outlines[j]) {
                return Err(ImportError::Outline {
                    what: outlines[i].what().to_owned(),
                    message: format!(
                        "it crosses {} near ({:.6}, {:.6}); outlines must be disjoint or nested",
                        outlines[j].what(),
                        p.x,
                        p.y
                    ),
                });
            }
        }
    }
    let depth: Vec<usize> = (0..outlines.len())
        .map(|i| {
            let s = outlines[i].sample();
            (0..outlines.len())
                .filter(|&j| j != i && outlines[j].contains(s))
                .count()
        })
        .collect();
    let mut prims = Vec::new();
    let (mut np, mut nc) = (0, 0);
    let mut labels = Vec::new();
    let mut starts_of = Vec::new();
    for (index, o) in outlines.into_iter().enumerate() {
        let mut starts = Vec::new();
        let (label, shape) = match o {
            Outline::Polygon { vertices, .. } => {
                np += 1;
                starts = piece_starts(&vertices, pieces.get(index).map_or(&[], Vec::as_slice));
                (
                    format!("P{np}"),
                    PrimitiveShape::Polygon {
                        vertices: vertices.iter().map(|v| [v.x, v.y]).collect(),
                    },
                )
            }
            Outline::Circle { center, radius, .. } => {
                nc += 1;
                (
                    format!("C{nc}"),
                    PrimitiveShape::Circle {
                        center: [center.x, center.y],
                        radius,
                    },
                )
            }
        };
        labels.push(label.clone());
        prims.push(Primitive::new(&label, shape));
        starts_of.push(starts);
    }
    for (p, starts) in prims.iter_mut().zip(starts_of) {
        p.pieces = starts;
    }
    let max_depth = depth.iter().copied().max().unwrap_or(0);
    let mut formula = String::new();
    for k in 0..=max_depth {
        let group: Vec<&str> = labels
            .iter()
            .zip(&depth)
            .filter(|(_, d)| **d == k)
            .map(|(l, _)| l.as_str())
            .collect();
        if group.is_empty() {
            continue;
        }
        if !formula.is_empty() {
            formula.push_str(if k % 2 == 1 { " - " } else { " + " });
        }
        formula.push('(');
        formula.push_str(&group.join(" + "));
        formula.push(')');
    }
    let mut d = Drawing::new(prims);
    d.formula = formula;
    d.check().map_err(|e| ImportError::Outline {
        what: "the imported drawing".into(),
        message: e.to_string(),
    })?;
    Ok(d)
}

/// The sides of `vertices` that begin a piece: those whose first vertex is one of `starts`
/// (within 1e-9 of the outline's size); empty when every side would be its own piece or none
/// is known.
fn piece_starts(vertices: &[DVec2], starts: &[DVec2]) -> Vec<u32> {
    if starts.is_empty() {
        return Vec::new();
    }
    let lo = vertices.iter().fold(DVec2::INFINITY, |a, &v| a.min(v));
    let hi = vertices.iter().fold(DVec2::NEG_INFINITY, |a, &v| a.max(v));
    let eps = 1e-9 * (hi - lo).length();
    let mut sorted: Vec<DVec2> = starts.to_vec();
    sorted.sort_by(|a, b| a.x.total_cmp(&b.x));
    let hit = |v: DVec2| {
        let i = sorted.partition_point(|s| s.x < v.x - eps);
        sorted[i..]
            .iter()
            .take_while(|s| s.x <= v.x + eps)
            .any(|s| (*s - v).length() <= eps)
    };
    let out: Vec<u32> = (0..vertices.len())
        .filter(|&i| hit(vertices[i]))
        .map(|i| i as u32)
        .collect();
    if out.len() == vertices.len() {
        Vec::new()
    } else {
        out
    }
}

/// A point where two outlines' boundaries cross or touch, if any.
fn crossing(a: &Outline, b: &Outline) -> Option<DVec2> {
    let segs = |o: &Outline| -> Vec<(DVec2, DVec2)> {
        match o {
            Outline::Polygon { vertices, .. } => (0..vertices.len())
                .map(|i| (vertices[i], vertices[(i + 1) % vertices.len()]))
                .collect(),
            Outline::Circle { .. } => Vec::new(),
        }
    };
    match (a, b) {
        (
            Outline::Circle {
                center: c1,
                radius: r1,
                ..
            },
            Outline::Circle {
                center: c2,
                radius: r2,
                ..
            },
        ) => {
            let d = (*c1 - *c2).length();
            (d <= r1 + r2 && d >= (r1 - r2).abs()).then_some((*c1 + *c2) * 0.5)
        }
        (Outline::Circle { center, radius, .. }, p)
        | (p, Outline::Circle { center, radius, .. }) => {
            // A circle crosses a polygon where a side has points on both sides of it.
            segs(p).into_iter().find_map(|(s, e)| {
                let near = crate::geometry::segment_closest(*center, s, e);
                let far = if (s - *center).length() > (e - *center).length() {
                    s
                } else {
                    e
                };
                ((near - *center).length() <= *radius && (far - *center).length() >= *radius)
                    .then_some(near)
            })
        }
        _ => {
            let (sa, sb) = (segs(a), segs(b));
            let bb = |s: &[(DVec2, DVec2)]| {
                s.iter().fold(
                    (DVec2::INFINITY, DVec2::NEG_INFINITY),
                    |(lo, hi), (p, q)| (lo.min(*p).min(*q), hi.max(*p).max(*q)),
                )
            };
            let (ba, bbx) = (bb(&sa), bb(&sb));
            if ba.1.x < bbx.0.x || bbx.1.x < ba.0.x || ba.1.y < bbx.0.y || bbx.1.y < ba.0.y {
                return None;
            }
            for &(p, q) in &sa {
                for &(r, s) in &sb {
                    if segments_meet(p, q, r, s) {
                        return Some(p);
                    }
                }
            }
            None
        }
    }
}

fn segments_meet(a: DVec2, b: DVec2, c: DVec2, d: DVec2) -> bool {
    let o = |p: DVec2, q: DVec2, r: DVec2| (q - p).perp_dot(r - p);
    let (d1, d2, d3, d4) = (o(c, d, a), o(c, d, b), o(a, b, c), o(a, b, d));
    let on = |p: DVec2, q: DVec2, r: DVec2| {
        r.x >= p.x.min(q.x) && r.x <= p.x.max(q.x) && r.y >= p.y.min(q.y) && r.y <= p.y.max(q.y)
    };
    ((d1 > 0.0) != (d2 > 0.0)
        && d1 != 0.0
        && d2 != 0.0
        && (d3 > 0.0) != (d4 > 0.0)
        && d3 != 0.0
        && d4 != 0.0)
        || (d1 == 0.0 && on(c, d, a))
        || (d2 == 0.0 && on(c, d, b))
        || (d3 == 0.0 && on(a, b, c))
        || (d4 == 0.0 && on(a, b, d))
}

/// Reads an SVG (`.svg`) or DXF (`.dxf`) file, by its extension.
pub fn load(path: impl AsRef<Path>, options: &ImportOptions) -> Result<Drawing, ImportError> {
    let path = path.as_ref();
    let text = std::fs::read_to_string(path).map_err(|e| ImportError::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    })?;
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    match ext.as_str() {
        "svg" => svg::read(&text, options),
        "dxf" => dxf::read(&text, options),
        other => Err(ImportError::Io {
            path: path.display().to_string(),
            message: format!("cannot import a .{other} file; outlines come from .svg or .dxf"),
        }),
    }
}

/// The flattening tolerance in source units: the option (given in the resulting unit)
/// divided by `scale`, or 1e-4 of the diagonal of `extent`.
fn source_tolerance(options: &ImportOptions, scale: f64, extent: (DVec2, DVec2)) -> f64 {
    match options.tolerance {
        Some(t) if t.is_finite() && t > 0.0 => t / scale,
        _ => {
            let diag = (extent.1 - extent.0).length();
            if diag.is_finite() && diag > 0.0 {
                1e-4 * diag
            } else {
                1e-3
            }
        }
    }
}

/// The largest turn between two chords of a flattened curve (4°): below the corner
/// threshold [`crate::drawing::corners::MIN_TURN`], so a flattened curve gets no corners.
pub const MAX_TURN: f64 = 4.0 * std::f64::consts::PI / 180.0;

/// Points of the circular arc about `c` of radius `r` from angle `a0` through the signed
/// sweep `sweep` (radians), the first point left out, with chords within `tol` of the arc
/// and turning by at most [`MAX_TURN`].
fn arc_points(c: DVec2, r: f64, a0: f64, sweep: f64, tol: f64) -> Vec<DVec2> {
    let step = if tol < r {
        2.0 * (1.0 - tol / r).acos()
    } else {
        std::f64::consts::FRAC_PI_2
    }
    .min(MAX_TURN);
    let n = ((sweep.abs() / step).ceil() as usize).clamp(1, 100_000);
    (1..=n)
        .map(|k| c + DVec2::from_angle(a0 + sweep * k as f64 / n as f64) * r)
        .collect()
}
