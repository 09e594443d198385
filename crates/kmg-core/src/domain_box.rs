//! The bounding box of a domain: exact from the [`Shape`] tree where the tree knows it, found by
//! a search for any other signed distance function (a typed `d(x, y)`), and a check that a
//! domain does not run out of a given box (Step 0 only places nodes inside the box, so a domain
//! larger than its box is meshed cut off).
//!
//! Built on kmg-core's public API only ([`Shape`], [`Distance`], [`BBox`]).

use std::fmt;

use glam::DVec2;

use crate::geometry::{BBox, Distance, Shape};

/// The largest box side the search accepts before it gives up (the domain is taken to be
/// unbounded, e.g. a half-plane or `-1`).
pub const SEARCH_LIMIT: f64 = 1.0e6;

/// Grid points per side of the sampling grids of [`search_bbox`].
const GRID: usize = 256;

/// Why no box could be found.
#[derive(Clone, Debug, PartialEq)]
pub enum DomainBoxError {
    /// d > 0 at every sample of the searched box: the domain is empty (or smaller than the
    /// sampling can see).
    Empty {
        /// The largest box searched.
        searched: BBox,
    },
    /// The domain still reaches the box's sides once the box is [`SEARCH_LIMIT`] across: it is
    /// unbounded (or far larger than a mesh can be).
    Unbounded {
        /// The last box tried.
        searched: BBox,
        /// A sample on that box's boundary where d ≤ 0.
        at: [f64; 2],
    },
    /// The start box is not a box (a corner not finite, or min > max).
    BadStart(BBox),
}

impl fmt::Display for DomainBoxError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            DomainBoxError::Empty { searched } => write!(
                f,
                "the domain is empty: d(x, y) > 0 everywhere in [{}, {}] × [{}, {}]",
                searched.min[0], searched.max[0], searched.min[1], searched.max[1]
            ),
            DomainBoxError::Unbounded { searched, at } => write!(
                f,
                "the domain has no bounding box: d(x, y) ≤ 0 at ({:.4}, {:.4}) on the side of a \
                 box {:.0} across (the search stops at {SEARCH_LIMIT:.0})",
                at[0],
                at[1],
                searched.size().max_element()
            ),
            DomainBoxError::BadStart(b) => write!(
                f,
                "the start box [{}, {}] × [{}, {}] is not a box",
                b.min[0], b.max[0], b.min[1], b.max[1]
            ),
        }
    }
}

impl std::error::Error for DomainBoxError {}

fn is_box(b: &BBox) -> bool {
    b.min.iter().chain(&b.max).all(|v| v.is_finite()) && b.min[0] < b.max[0] && b.min[1] < b.max[1]
}

fn union(a: BBox, b: BBox) -> BBox {
    BBox::new(
        [a.min[0].min(b.min[0]), a.min[1].min(b.min[1])],
        [a.max[0].max(b.max[0]), a.max[1].max(b.max[1])],
    )
}

fn of_points(ps: impl IntoIterator<Item = DVec2>) -> Option<BBox> {
    let mut it = ps.into_iter();
    let first = it.next()?;
    let b = it.fold(BBox::new(first.into(), first.into()), |b, p| {
        union(b, BBox::new(p.into(), p.into()))
    });
    Some(b)
}

fn corners(b: BBox) -> [DVec2; 4] {
    [
        DVec2::new(b.min[0], b.min[1]),
        DVec2::new(b.max[0], b.min[1]),
        DVec2::new(b.max[0], b.max[1]),
        DVec2::new(b.min[0], b.max[1]),
    ]
}

/// The box of `shape` from its tree, where the tree knows it: exact for circles, rectangles,
/// ellipses, polygons and their unions; intersections take the common part of their bounded
/// children, differences their first shape's box, transforms move the box (a rotation keeps
/// the rotated box's corners, so it may be larger than the shape's). `None` where a leaf does
/// not tell (typed expressions, half-planes unless intersected with something bounded) or the
/// box is empty.
pub fn shape_bbox(shape: &Shape) -> Option<BBox> {
    let b = match shape {
        Shape::Circle { center, radius } => BBox::new(
            [center[0] - radius, center[1] - radius],
            [center[0] + radius, center[1] + radius],
        ),
        Shape::Rectangle { min, max } => BBox::new(*min, *max),
        Shape::Ellipse { center, radii } => BBox::new(
            [center[0] - radii[0], center[1] - radii[1]],
            [center[0] + radii[0], center[1] + radii[1]],
        ),
        Shape::Polygon { vertices } => of_points(vertices.iter().map(|v| DVec2::from(*v)))?,
        Shape::HalfPlane { .. } | Shape::Expr(_) => return None,
        Shape::Union(children) => {
            let mut it = children.iter().map(shape_bbox);
            let first = it.next()??;
            it.try_fold(first, |acc, b| b.map(|b| union(acc, b)))?
        }
        Shape::Intersection(children) => {
            let mut bounded = children.iter().filter_map(shape_bbox);
            let first = bounded.next()?;
            bounded.fold(first, |a, b| {
                BBox::new(
                    [a.min[0].max(b.min[0]), a.min[1].max(b.min[1])],
                    [a.max[0].min(b.max[0]), a.max[1].min(b.max[1])],
                )
            })
        }
        Shape::Difference(a, _) => shape_bbox(a)?,
        Shape::Translate { offset, shape } => {
            let b = shape_bbox(shape)?;
            BBox::new(
                [b.min[0] + offset[0], b.min[1] + offset[1]],
                [b.max[0] + offset[0], b.max[1] + offset[1]],
            )
        }
        Shape::Rotate {
            angle,
            center,
            shape,
        } => {
            let b = shape_bbox(shape)?;
            let c = DVec2::from(*center);
            let rot = DVec2::from_angle(*angle);
            of_points(corners(b).map(|p| c + rot.rotate(p - c)))?
        }
        Shape::Scale { factor, shape } => {
            let b = shape_bbox(shape)?;
            BBox::new(
                [b.min[0] * factor, b.min[1] * factor],
                [b.max[0] * factor, b.max[1] * factor],
            )
        }
        Shape::Named { shape, .. } => shape_bbox(shape)?,
    };
    is_box(&b).then_some(b)
}

/// `n` samples along each side of `b` (corners included), in order around the box.
fn boundary_samples(b: BBox, n: usize) -> impl Iterator<Item = DVec2> {
    let c = corners(b);
    (0..4).flat_map(move |side| {
        let (p, q) = (c[side], c[(side + 1) % 4]);
        (0..n).map(move |k| p + (q - p) * (k as f64 / n as f64))
    })
}

/// The first sample on the boundary of `bbox` (`n` per side) where the domain reaches past
/// the box, i.e. `d < -tolerance`; `None` when the domain stays inside (touching the box with
/// its own boundary, `d ≈ 0`, is fine).
pub fn touches_box(d: &dyn Distance, bbox: BBox, n: usize, tolerance: f64) -> Option<DVec2> {
    boundary_samples(bbox, n.max(1)).find(|&p| d.distance(p) < -tolerance)
}

/// Grows `b` by `factor` of its size on every side.
fn grown(b: BBox, factor: f64) -> BBox {
    let s = b.size() * factor;
    BBox::new(
        [b.min[0] - s.x, b.min[1] - s.y],
        [b.max[0] + s.x, b.max[1] + s.y],
    )
}

/// The box of the region `d ≤ 0` for a signed distance function the tree cannot bound (a typed
/// `d(x, y)`): starting from `start`, the box is doubled until d > 0 at every sample of its
/// boundary and some sample inside has d ≤ 0; then it is tightened to the samples with
/// `d ≤` one grid cell and padded by two cells (and a twentieth of its size), checked again,
/// and sampled again while that halves it. Fails with a typed error when the box passes [`SEARCH_LIMIT`] or nothing inside has
/// d ≤ 0.
pub fn search_bbox(d: &dyn Distance, start: BBox) -> Result<BBox, DomainBoxError> {
    if !is_box(&start) {
        return Err(DomainBoxError::BadStart(start));
    }
    let mut b = start;
    loop {
        if b.size().max_element() > SEARCH_LIMIT {
            let at = touches_box(d, b, GRID, 0.0).map_or(b.min, Into::into);
            return Err(DomainBoxError::Unbounded { searched: b, at });
        }
        if touches_box(d, b, GRID, 0.0).is_some() {
            b = grown(b, 0.5);
            continue;
        }
        // Nothing reaches the sides: the samples inside with d ≤ one cell bound the domain.
        let size = b.size();
        let cell = size / GRID as f64;
        let reach = cell.length();
        let samples = (0..=GRID).flat_map(|j| {
            (0..=GRID).map(move |i| {
                DVec2::new(
                    b.min[0] + size.x * i as f64 / GRID as f64,
                    b.min[1] + size.y * j as f64 / GRID as f64,
                )
            })
        });
        let mut inside = false;
        let near = of_points(samples.filter(|&p| {
            let v = d.distance(p);
            inside |= v <= 0.0;
            v <= reach
        }));
        let Some(near) = near.filter(|_| inside) else {
            // Maybe the domain is smaller than a cell or lies outside: look further out.
            if b.size().max_element() * 2.0 > SEARCH_LIMIT {
                return Err(DomainBoxError::Empty { searched: b });
            }
            b = grown(b, 0.5);
            continue;
        };
        let pad = 2.0 * reach + 0.05 * near.size().max_element();
        let tight = BBox::new(
            [near.min[0] - pad, near.min[1] - pad],
            [near.max[0] + pad, near.max[1] + pad],
        );
        if touches_box(d, tight, GRID, 0.0).is_none() {
            if tight.size().max_element() < 0.5 * b.size().max_element() {
                // Much smaller: sample it again with finer cells.
                b = tight;
                continue;
            }
            return Ok(tight);
        }
        // The tightened box cuts a thin part the coarse grid missed: keep the large one.
        return Ok(b);
    }
}

/// The domain's box: from the tree where known ([`shape_bbox`], padded by a twentieth of its
/// size so that the domain's boundary is inside), else found by [`search_bbox`] from `start`.
pub fn domain_box(shape: &Shape, start: BBox) -> Result<BBox, DomainBoxError> {
    match shape_bbox(shape) {
        Some(b) => Ok(grown(b, 0.05)),
        None => search_bbox(shape, start),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Expression;

    fn close(a: BBox, b: [f64; 4], tol: f64) -> bool {
        (a.min[0] - b[0]).abs() <= tol
            && (a.min[1] - b[1]).abs() <= tol
            && (a.max[0] - b[2]).abs() <= tol
            && (a.max[1] - b[3]).abs() <= tol
    }

    #[test]
    fn tree_boxes_of_leaves_unions_differences_and_transforms() {
        let disc = Shape::Circle {
            center: [1.0, 2.0],
            radius: 0.5,
        };
        assert_eq!(shape_bbox(&disc), Some(BBox::new([0.5, 1.5], [1.5, 2.5])));
        let rect = Shape::Rectangle {
            min: [-1.0, -0.5],
            max: [1.0, 0.5],
        };
        let plate = Shape::Difference(Box::new(rect.clone()), Box::new(disc.clone()));
        assert_eq!(shape_bbox(&plate), shape_bbox(&rect));
        let u = Shape::Union(vec![rect.clone(), disc.clone()]);
        assert_eq!(shape_bbox(&u), Some(BBox::new([-1.0, -0.5], [1.5, 2.5])));
        let moved = Shape::Translate {
            offset: [10.0, 0.0],
            shape: Box::new(rect.clone()),
        };
        assert_eq!(
            shape_bbox(&moved),
            Some(BBox::new([9.0, -0.5], [11.0, 0.5]))
        );
        // A quarter turn of the 2 × 1 rectangle about the origin is 1 × 2.
        let turned = Shape::Rotate {
            angle: std::f64::consts::FRAC_PI_2,
            center: [0.0, 0.0],
            shape: Box::new(rect.clone()),
        };
        let b = shape_bbox(&turned).unwrap();
        assert!(close(b, [-0.5, -1.0, 0.5, 1.0], 1e-12), "{b:?}");
        let half = Shape::HalfPlane {
            point: [0.0, 0.0],
            normal: [1.0, 0.0],
        };
        assert_eq!(shape_bbox(&half), None);
        // A half-plane cut of a bounded shape is bounded by that shape.
        let cut = Shape::Intersection(vec![rect.clone(), half]);
        assert_eq!(shape_bbox(&cut), shape_bbox(&rect));
        let typed = Shape::Expr(Expression::distance("sqrt(x^2+y^2)-1").unwrap());
        assert_eq!(shape_bbox(&typed), None);
    }

    #[test]
    fn search_finds_the_typed_plate_from_a_smaller_box() {
        // A plate with two holes, 2 × 1, searched from a box that cuts it.
        let plate = Expression::distance(
            "max(drectangle(x,y,-1,1,-0.5,0.5), -dcircle(x,y,-0.4,0,0.2), -dcircle(x,y,0.4,0,0.2))",
        )
        .unwrap();
        let start = BBox::new([-0.3, -0.3], [0.3, 0.3]);
        assert!(touches_box(&plate, start, 64, 0.0).is_some());
        let b = search_bbox(&plate, start).unwrap();
        // It contains the plate and is not much larger.
        assert!(
            b.min[0] < -1.0 && b.max[0] > 1.0 && b.min[1] < -0.5 && b.max[1] > 0.5,
            "{b:?}"
        );
        assert!(
            b.max[0] - b.min[0] < 2.6 && b.max[1] - b.min[1] < 1.6,
            "{b:?}"
        );
        assert_eq!(touches_box(&plate, b, 500, 0.0), None);
        // A far too large start box is tightened too.
        let big = search_bbox(&plate, BBox::new([-50.0, -50.0], [50.0, 50.0])).unwrap();
        assert!(big.size().max_element() < 3.5, "{big:?}");
        assert_eq!(touches_box(&plate, big, 500, 0.0), None);
    }

    #[test]
    fn unbounded_and_empty_domains_are_typed_errors() {
        let half = Expression::distance("x").unwrap();
        let e = search_bbox(&half, BBox::new([-1.0, -1.0], [1.0, 1.0])).unwrap_err();
        assert!(matches!(e, DomainBoxError::Unbounded { .. }), "{e:?}");
        assert!(e.to_string().contains("no bounding box"), "{e}");
        let empty = Expression::distance("1").unwrap();
        let e = search_bbox(&empty, BBox::new([-1.0, -1.0], [1.0, 1.0])).unwrap_err();
        assert!(matches!(e, DomainBoxError::Empty { .. }), "{e:?}");
        let bad = BBox::new([1.0, 0.0], [0.0, 1.0]);
        assert_eq!(
            search_bbox(&empty, bad).unwrap_err(),
            DomainBoxError::BadStart(bad)
        );
    }

    #[test]
    fn touching_is_reported_only_past_the_box() {
        let disc = Shape::Circle {
            center: [0.0, 0.0],
            radius: 1.0,
        };
        // The disc's own box: d = 0 only where the circle meets the sides.
        let own = BBox::new([-1.0, -1.0], [1.0, 1.0]);
        assert_eq!(touches_box(&disc, own, 101, 1e-9), None);
        let small = BBox::new([-0.5, -2.0], [2.0, 2.0]);
        let at = touches_box(&disc, small, 101, 1e-9).unwrap();
        assert!((at.x + 0.5).abs() < 1e-12 && at.y.abs() < 1.0, "{at:?}");
        let b = domain_box(&disc, small).unwrap();
        assert!(close(b, [-1.1, -1.1, 1.1, 1.1], 1e-12), "{b:?}");
    }
}
