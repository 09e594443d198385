//! Size objects: absolute edge lengths aimed at a point, a named part, a drawing's
//! primitive, a box, or a typed expression, combined with the scene's own size and limited in
//! their grading.
//!
//! Each object `i` asks for edges of length `h_i` at its target and lets them grow by at most
//! `grade` per unit of distance from it: `L_i(x) = h_i + grade · dist_i(x)`. The scene's size
//! asks for `h0 · base(x)`. The edge length asked is the smallest,
//! `L(x) = min(h0 · base(x), min_i L_i(x))` — the closed form of the gradient-limited minimum
//! of these objects (the cone `h_i + grade · dist` is the largest field under `h_i` at the
//! target whose slope is at most `grade`, and a minimum of such cones keeps that slope), so
//! neighbouring edges differ by at most about `1 + grade`. A typed [`SizeObject::Expr`] is
//! taken as written (its own slope is the user's; it is not graded).
//!
//! The field handed to the mesher is `L(x) / h0'`, with `h0'` the smallest length asked
//! inside the domain (the mesher starts from a grid of spacing `h0'` and its smallest relative
//! size is that spacing), so `L` is an absolute edge length.
//!
//! A drawing's per-primitive `h` (with the drawing's `grade`) is the same object:
//! `Near(at: Label("R1"), h)`, the distance taken to the primitive's outline.
//!
//! ```
//! use kmg_core::size::{SizeObjects, SizeField};
//! use kmg_core::{DVec2, Shape};
//! // Edges of 0.025 on the circle, 0.1 far away: the mesher's h0 becomes 0.025.
//! let f = SizeObjects::new(None, vec![(Shape::circle([0.0, 0.0], 0.5), 0.025)], 0.3, 0.1);
//! assert_eq!(f.mesher_h0(), 0.025);
//! assert_eq!(f.size(DVec2::new(0.5, 0.0)), 1.0);
//! assert!((f.size(DVec2::new(0.6, 0.0)) - (0.025 + 0.3 * 0.1) / 0.025).abs() < 1e-12);
//! assert_eq!(f.size(DVec2::new(5.0, 0.0)), 4.0);
//! ```

use std::sync::Arc;

use glam::DVec2;
use serde::{Deserialize, Serialize};

use super::{ExprSize, SizeField};
use crate::distance::Distance;
use crate::expr::{self, Expression};
use crate::geometry::Shape;

/// What a [`SizeObject::Near`] aims at.
///
/// `Part` names a [`Shape::Named`] piece of the scene's geometry (a boundary part); the
/// regions and embedded curves of the regions work will be looked up by the same name (the
/// lookup is [`find_part`], one place to extend).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum Target {
    /// A point `(x, y)`.
    Point([f64; 2]),
    /// A named part of the geometry: the distance is to that piece's boundary.
    Part(String),
    /// A drawing's primitive by its label: the distance is to the primitive's outline.
    Label(String),
}

/// One size object of a scene file's `sizes:` list (absolute edge lengths).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum SizeObject {
    /// Edges of `h` at `at`, growing by the scene's `grade` per unit of distance from it.
    Near {
        /// The target.
        at: Target,
        /// The edge length there, > 0.
        h: f64,
    },
    /// Edges of `h` inside the box, growing by `grade` per unit of distance outside it.
    Box {
        /// The lower left corner.
        min: [f64; 2],
        /// The upper right corner.
        max: [f64; 2],
        /// The edge length inside, > 0.
        h: f64,
    },
    /// A typed edge length `h(x, y)` (may use `d`), taken as written (not graded).
    #[serde(deserialize_with = "expr::deserialize_size")]
    Expr(Expression),
}

impl SizeObject {
    /// The object's edge length at its target (`None` for an expression).
    pub fn h(&self) -> Option<f64> {
        match self {
            SizeObject::Near { h, .. } | SizeObject::Box { h, .. } => Some(*h),
            SizeObject::Expr(_) => None,
        }
    }
}

/// A compiled size object: its edge length at world point `p` is [`Item::length`].
pub enum Item {
    /// `h + grade · |d(p)|`: the distance to a shape's boundary (a part, a primitive).
    Outline {
        /// The shape, in world coordinates.
        shape: Arc<dyn Distance>,
        /// The edge length on its boundary.
        h: f64,
        /// The growth per unit of distance.
        grade: f64,
    },
    /// `h + grade · |p - at|`.
    Point {
        /// The point.
        at: DVec2,
        /// The edge length at the point.
        h: f64,
        /// The growth per unit of distance.
        grade: f64,
    },
    /// `h + grade · dist(p, box)`.
    Box {
        /// Lower left.
        min: DVec2,
        /// Upper right.
        max: DVec2,
        /// The edge length inside.
        h: f64,
        /// The growth per unit of distance.
        grade: f64,
    },
    /// A typed edge length.
    Expr(ExprSize),
}

impl Item {
    /// The edge length this object asks for at `p`.
    #[inline]
    pub fn length(&self, p: DVec2) -> f64 {
        match self {
            Item::Outline { shape, h, grade } => h + grade * shape.distance(p).abs(),
            Item::Point { at, h, grade } => h + grade * (p - *at).length(),
            Item::Box { min, max, h, grade } => h + grade * box_distance(*min, *max, p),
            Item::Expr(e) => e.size(p),
        }
    }

    /// [`Item::length`] at every point of `ps` into `out`, bit for bit.
    pub fn length_many(&self, ps: &[DVec2], out: &mut Vec<f64>) {
        match self {
            Item::Outline { shape, h, grade } => {
                shape.distance_many(ps, out);
                for d in out.iter_mut() {
                    *d = h + grade * d.abs();
                }
            }
            Item::Expr(e) => e.size_many(ps, out),
            _ => {
                out.clear();
                out.extend(ps.iter().map(|&p| self.length(p)));
            }
        }
    }
}

/// The distance from `p` to the box `[min, max]` (0 inside).
#[inline]
pub fn box_distance(min: DVec2, max: DVec2, p: DVec2) -> f64 {
    let dx = (min.x - p.x).max(p.x - max.x).max(0.0);
    let dy = (min.y - p.y).max(p.y - max.y).max(0.0);
    (dx * dx + dy * dy).sqrt()
}

/// The scene's size with its size objects: `L(p) = min(h0 · base(p), min_i L_i(p))`, handed to
/// the mesher as `L(p) / h0'` (see the module's documentation).
pub struct SizeObjects {
    base: Option<Arc<dyn SizeField>>,
    items: Vec<Item>,
    /// The scene's h0.
    h0: f64,
    /// The mesher's h0: the finest length asked for inside the domain.
    h0_mesher: f64,
}

/// The former name of [`SizeObjects`] (a drawing's local sizes are size objects).
pub type LocalSizes = SizeObjects;

impl SizeObjects {
    /// `base` (`None`: the uniform size 1) for the scene's `h0`, with the outlines `locals`
    /// (world-coordinate shapes and their edge lengths `h`, a drawing's local sizes), growing
    /// by `grade` (edge length per distance); the mesher's h0 is `min(h0, min_i h_i)`.
    pub fn new(
        base: Option<Arc<dyn SizeField>>,
        locals: Vec<(Shape, f64)>,
        grade: f64,
        h0: f64,
    ) -> Self {
        let h0_mesher = locals.iter().fold(h0, |m, (_, h)| m.min(*h));
        let items = locals
            .into_iter()
            .map(|(shape, h)| Item::Outline {
                shape: Arc::new(shape),
                h,
                grade,
            })
            .collect();
        Self {
            base,
            items,
            h0,
            h0_mesher,
        }
    }

    /// Compiled `items` over `base` at `h0`, the mesher's h0 given (the smallest length asked
    /// inside the domain, at most `h0`).
    pub fn from_items(
        base: Option<Arc<dyn SizeField>>,
        items: Vec<Item>,
        h0: f64,
        h0_mesher: f64,
    ) -> Self {
        Self {
            base,
            items,
            h0,
            h0_mesher,
        }
    }

    /// The h0 the mesher must use with this field.
    pub fn mesher_h0(&self) -> f64 {
        self.h0_mesher
    }

    /// The absolute edge length asked at `p` (`size(p) · mesher_h0()`, before the division).
    pub fn length(&self, p: DVec2) -> f64 {
        let base = self.h0 * self.base.as_ref().map_or(1.0, |b| b.size(p));
        self.items.iter().fold(base, |l, it| l.min(it.length(p)))
    }

    /// The objects.
    pub fn items(&self) -> &[Item] {
        &self.items
    }
}

impl SizeField for SizeObjects {
    fn size(&self, p: DVec2) -> f64 {
        self.length(p) / self.h0_mesher
    }

    fn reference(&self) -> Option<f64> {
        Some(1.0)
    }

    fn size_many(&self, ps: &[DVec2], out: &mut Vec<f64>) {
        match &self.base {
            Some(b) => {
                b.size_many(ps, out);
                for v in out.iter_mut() {
                    *v *= self.h0;
                }
            }
            None => {
                out.clear();
                out.resize(ps.len(), self.h0);
            }
        }
        let mut tmp = Vec::with_capacity(ps.len());
        for it in &self.items {
            it.length_many(ps, &mut tmp);
            for (l, v) in out.iter_mut().zip(&tmp) {
                *l = l.min(*v);
            }
        }
        for l in out.iter_mut() {
            *l /= self.h0_mesher;
        }
    }
}

/// Every [`Shape::Named`] piece called `name` in `shape`, placed in world coordinates (the
/// transforms above it kept), their union when there are several; `None` when no piece has
/// that name. Regions and embedded curves will be looked up here too.
pub fn find_part(shape: &Shape, name: &str) -> Option<Shape> {
    let mut found = Vec::new();
    collect_named(shape, name, &mut found);
    match found.len() {
        0 => None,
        1 => found.pop(),
        _ => Some(Shape::Union(found)),
    }
}

fn collect_named(shape: &Shape, name: &str, out: &mut Vec<Shape>) {
    let mut inner = Vec::new();
    match shape {
        Shape::Named { name: n, shape: s } => {
            if n == name {
                out.push((**s).clone());
                return;
            }
            collect_named(s, name, out);
            return;
        }
        Shape::Union(c) | Shape::Intersection(c) => {
            for s in c {
                collect_named(s, name, out);
            }
            return;
        }
        Shape::Difference(a, b) => {
            collect_named(a, name, out);
            collect_named(b, name, out);
            return;
        }
        Shape::Translate { shape: s, .. }
        | Shape::Rotate { shape: s, .. }
        | Shape::Scale { shape: s, .. } => collect_named(s, name, &mut inner),
        _ => return,
    }
    // A placement: each piece found below gets this node's transform.
    for piece in inner {
        out.push(match shape {
            Shape::Translate { offset, .. } => Shape::Translate {
                offset: *offset,
                shape: Box::new(piece),
            },
            Shape::Rotate { angle, center, .. } => Shape::Rotate {
                angle: *angle,
                center: *center,
                shape: Box::new(piece),
            },
            Shape::Scale { factor, .. } => Shape::Scale {
                factor: *factor,
                shape: Box::new(piece),
            },
            _ => piece,
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn batched_lengths_have_the_bits_of_point_by_point() {
        let g: Arc<dyn Distance> = Arc::new(Shape::circle([0.0, 0.0], 1.0));
        let items = vec![
            Item::Point {
                at: DVec2::new(0.3, 0.1),
                h: 0.01,
                grade: 0.2,
            },
            Item::Box {
                min: DVec2::new(-0.5, -0.2),
                max: DVec2::new(0.0, 0.3),
                h: 0.02,
                grade: 0.4,
            },
            Item::Outline {
                shape: Arc::new(Shape::circle([0.5, 0.5], 0.1)),
                h: 0.005,
                grade: 0.3,
            },
            Item::Expr(ExprSize::new(
                Expression::size("0.03 + 0.1*abs(d)").unwrap(),
                g,
            )),
        ];
        let f = SizeObjects::from_items(None, items, 0.1, 0.005);
        let ps: Vec<DVec2> = (0..500)
            .map(|i| {
                let t = i as f64;
                DVec2::new(
                    (t * 0.618).fract() * 2.0 - 1.0,
                    (t * 0.414).fract() * 2.0 - 1.0,
                )
            })
            .collect();
        let mut out = Vec::new();
        f.size_many(&ps, &mut out);
        for (&p, &h) in ps.iter().zip(&out) {
            assert_eq!(h.to_bits(), f.size(p).to_bits());
            // The closed form, independently.
            let l = [
                0.1,
                0.01 + 0.2 * (p - DVec2::new(0.3, 0.1)).length(),
                0.03 + 0.1 * (p.length() - 1.0).abs(),
                0.005 + 0.3 * ((p - DVec2::new(0.5, 0.5)).length() - 0.1).abs(),
            ]
            .into_iter()
            .fold(f64::INFINITY, f64::min);
            let bx = {
                let dx = (-0.5 - p.x).max(p.x).max(0.0);
                let dy = (-0.2 - p.y).max(p.y - 0.3).max(0.0);
                0.02 + 0.4 * dx.hypot(dy)
            };
            assert!((h * 0.005 - l.min(bx)).abs() < 1e-12, "{p:?}");
        }
    }

    #[test]
    fn parts_are_found_in_world_coordinates() {
        let s = Shape::Difference(
            Box::new(Shape::rectangle(0.0, 2.0, 0.0, 1.0).named("plate")),
            Box::new(Shape::Translate {
                offset: [0.5, 0.5],
                shape: Box::new(Shape::circle([0.0, 0.0], 0.1).named("hole")),
            }),
        );
        let hole = find_part(&s, "hole").unwrap();
        assert!(hole.distance(DVec2::new(0.6, 0.5)).abs() < 1e-12);
        assert!((hole.distance(DVec2::new(0.5, 0.5)) + 0.1).abs() < 1e-12);
        assert!(find_part(&s, "plate").is_some());
        assert!(find_part(&s, "nothing").is_none());
    }
}
