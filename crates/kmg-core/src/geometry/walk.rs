//! The one lowering of a [`Shape`] tree that every walk over it uses.
//!
//! [`Shape::node`] shows a node as one of six kinds ([`Node`]): a leaf, a union, an
//! intersection, a difference, a placement (translate, rotate, scale: a [`Place`]) or a name.
//! [`Place`] holds the transforms' arithmetic once — a point into the child's frame, the
//! distance, step and gradient back out, a box or point out to the world, the affine maps —
//! and [`wins_union`], [`wins_intersection`] and [`wins_difference`] the combinations' rule of
//! which child decides (the first on ties, NaN always). [`leaves`] visits the leaves in the
//! tree's depth-first order with their first boundary piece, placements, name and path.
//!
//! The distance and its batch ([`super`]), the gradient ([`super::gradient`]), the names, the
//! expression leaves, the spatial index and its boxes ([`super::index`]), the small features,
//! the domain's box ([`super::domain_box`]) and the drawing's corners
//! ([`crate::drawing::corners`]) all walk the tree through this module, so their arithmetic is
//! the same bit for bit. A new consumer matches on [`Node`] or visits [`leaves`].

use std::fmt;

use glam::{DAffine2, DVec2};

use super::Shape;

/// A node of the tree as a walk sees it.
#[derive(Clone, Copy)]
pub(crate) enum Node<'a> {
    /// A primitive or a typed expression (the shape itself; see [`pieces`]).
    Leaf(&'a Shape),
    /// The children's union (the least distance).
    Union(&'a [Shape]),
    /// The children's intersection (the largest distance).
    Intersection(&'a [Shape]),
    /// The first minus the second.
    Difference(&'a Shape, &'a Shape),
    /// The child placed by a transform.
    Placed(Place, &'a Shape),
    /// The child under a name.
    Named(&'a str, &'a Shape),
}

impl Shape {
    /// This node as a walk sees it.
    #[inline]
    pub(crate) fn node(&self) -> Node<'_> {
        let v = |a: [f64; 2]| DVec2::new(a[0], a[1]);
        match self {
            Shape::Union(c) => Node::Union(c),
            Shape::Intersection(c) => Node::Intersection(c),
            Shape::Difference(a, b) => Node::Difference(a, b),
            Shape::Translate { offset, shape } => Node::Placed(Place::Translate(v(*offset)), shape),
            Shape::Rotate {
                angle,
                center,
                shape,
            } => Node::Placed(
                Place::Rotate {
                    angle: *angle,
                    center: v(*center),
                },
                shape,
            ),
            Shape::Scale { factor, shape } => Node::Placed(Place::Scale(*factor), shape),
            Shape::Named { name, shape } => Node::Named(name, shape),
            Shape::Circle { .. }
            | Shape::Rectangle { .. }
            | Shape::Ellipse { .. }
            | Shape::Polygon { .. }
            | Shape::HalfPlane { .. }
            | Shape::Expr(_) => Node::Leaf(self),
        }
    }
}

impl<'a> Node<'a> {
    /// The children with the step that leads to each (in the tree's order).
    pub(crate) fn children(self) -> Vec<(Step<'a>, &'a Shape)> {
        match self {
            Node::Leaf(_) => Vec::new(),
            Node::Union(c) | Node::Intersection(c) => c
                .iter()
                .enumerate()
                .map(|(i, s)| (Step::Child(i), s))
                .collect(),
            Node::Difference(a, b) => vec![(Step::Child(0), a), (Step::Child(1), b)],
            Node::Placed(p, s) => vec![(Step::Place(p), s)],
            Node::Named(n, s) => vec![(Step::Name(n), s)],
        }
    }
}

/// The boundary pieces (leaf ids) of a leaf: one per side of a rectangle or polygon, one
/// otherwise. Not a leaf: 0.
pub(crate) fn pieces(leaf: &Shape) -> u32 {
    match leaf {
        Shape::Rectangle { .. } => 4,
        Shape::Polygon { vertices } => vertices.len() as u32,
        Shape::Circle { .. } | Shape::Ellipse { .. } | Shape::HalfPlane { .. } | Shape::Expr(_) => {
            1
        }
        _ => 0,
    }
}

/// A rectangle's inward distances to its sides at `p` (0 bottom, 1 right, 2 top, 3 left) and
/// the side nearest (the first on ties).
#[inline]
pub(crate) fn rectangle_sides(min: [f64; 2], max: [f64; 2], p: DVec2) -> ([f64; 4], usize) {
    let s = [p.y - min[1], max[0] - p.x, max[1] - p.y, p.x - min[0]];
    let mut k = 0;
    for i in 1..4 {
        if s[i] < s[k] {
            k = i;
        }
    }
    (s, k)
}

/// Whether a union's child at distance `r` replaces the best so far (first on ties, NaN wins).
#[inline]
pub(crate) fn wins_union(r: f64, best: f64) -> bool {
    r < best || r.is_nan()
}

/// Whether an intersection's child at distance `r` replaces the best so far.
#[inline]
pub(crate) fn wins_intersection(r: f64, best: f64) -> bool {
    r > best || r.is_nan()
}

/// Whether a difference `a − b` is decided by the second shape (`-b`) rather than the first.
#[inline]
pub(crate) fn wins_difference(a: f64, b: f64) -> bool {
    -b > a || b.is_nan()
}

/// The result of the child that decides a union (`union`: the first least distance) or an
/// intersection (the first largest), NaN always: `f(i)` evaluates child `i` of `n` in order;
/// `empty` is the payload of a combination of no children.
#[inline]
pub(crate) fn decide<T>(
    union: bool,
    n: usize,
    empty: T,
    mut f: impl FnMut(usize) -> (f64, T),
) -> (f64, T) {
    let mut best = (
        if union {
            f64::INFINITY
        } else {
            f64::NEG_INFINITY
        },
        empty,
    );
    for i in 0..n {
        let r = f(i);
        let wins = if union {
            wins_union(r.0, best.0)
        } else {
            wins_intersection(r.0, best.0)
        };
        if wins {
            best = r;
        }
    }
    best
}

/// `q` turned by the angle whose sine and cosine are `s` and `co`: the one rotation formula.
#[inline]
pub(crate) fn turn(q: DVec2, s: f64, co: f64) -> DVec2 {
    DVec2::new(co * q.x - s * q.y, s * q.x + co * q.y)
}

/// A transform of the tree: the child's frame relative to its parent's.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Place {
    /// Moved by the offset.
    Translate(DVec2),
    /// Turned by `angle` radians counter-clockwise about `center`.
    Rotate {
        /// The angle.
        angle: f64,
        /// The centre.
        center: DVec2,
    },
    /// Scaled by the factor about the origin (distances scale too).
    Scale(f64),
}

/// [`Place::point_in`] with its sine and cosine taken once, for a batch of points.
#[derive(Clone, Copy)]
pub(crate) enum Inward {
    Shift(DVec2),
    Turn { center: DVec2, s: f64, co: f64 },
    Divide(f64),
}

impl Inward {
    /// A world point in the child's frame.
    #[inline]
    pub(crate) fn apply(self, p: DVec2) -> DVec2 {
        match self {
            Inward::Shift(o) => p - o,
            Inward::Turn { center: c, s, co } => c + turn(p - c, s, co),
            Inward::Divide(f) => p / f,
        }
    }
}

impl Place {
    /// The map from the parent's frame to the child's.
    #[inline]
    pub(crate) fn inward(self) -> Inward {
        match self {
            Place::Translate(o) => Inward::Shift(o),
            Place::Rotate { angle, center } => {
                let (s, co) = (-angle).sin_cos();
                Inward::Turn { center, s, co }
            }
            Place::Scale(f) => Inward::Divide(f),
        }
    }

    /// A point of the parent's frame in the child's.
    #[inline]
    pub(crate) fn point_in(self, p: DVec2) -> DVec2 {
        self.inward().apply(p)
    }

    /// Points of the parent's frame in the child's.
    pub(crate) fn points_in(self, ps: &[DVec2]) -> Vec<DVec2> {
        let m = self.inward();
        ps.iter().map(|&p| m.apply(p)).collect()
    }

    /// A finite-difference step of the parent's frame in the child's.
    #[inline]
    pub(crate) fn step_in(self, h: f64) -> f64 {
        match self {
            Place::Scale(f) => h / f,
            _ => h,
        }
    }

    /// A distance of the child's frame in the parent's.
    #[inline]
    pub(crate) fn distance_out(self, d: f64) -> f64 {
        match self {
            Place::Scale(f) => d * f,
            _ => d,
        }
    }

    /// [`Place::distance_out`] for a batch, in place.
    pub(crate) fn distances_out(self, ds: &mut [f64]) {
        if let Place::Scale(f) = self {
            for d in ds {
                *d *= f;
            }
        }
    }

    /// A gradient of the child's frame in the parent's (turned back by the rotation).
    #[inline]
    pub(crate) fn gradient_out(self, g: DVec2) -> DVec2 {
        match self {
            Place::Rotate { angle, .. } => {
                let (s, co) = (-angle).sin_cos();
                turn(g, -s, co)
            }
            _ => g,
        }
    }

    /// A point of the child's frame in the parent's.
    #[inline]
    pub(crate) fn point_out(self, p: DVec2) -> DVec2 {
        match self {
            Place::Translate(o) => p + o,
            Place::Rotate { angle, center: c } => {
                let (s, co) = angle.sin_cos();
                c + turn(p - c, s, co)
            }
            Place::Scale(f) => p * f,
        }
    }

    /// A box of the child's frame as a box of the parent's: the placed corners' box (a
    /// rotation keeps the four turned corners, so the box may grow).
    pub(crate) fn box_out(self, b: Aabb) -> Aabb {
        match self {
            Place::Rotate { .. } => {
                let out = |q: DVec2| self.point_out(q);
                Aabb::of(out(b.min), out(b.max)).join(Aabb::of(
                    out(DVec2::new(b.min.x, b.max.y)),
                    out(DVec2::new(b.max.x, b.min.y)),
                ))
            }
            _ => Aabb::of(self.point_out(b.min), self.point_out(b.max)),
        }
    }

    /// The affine map from the child's frame to the parent's.
    pub(crate) fn world_affine(self) -> DAffine2 {
        match self {
            Place::Translate(o) => DAffine2::from_translation(o),
            Place::Rotate { angle, center: c } => {
                DAffine2::from_translation(c)
                    * DAffine2::from_angle(angle)
                    * DAffine2::from_translation(-c)
            }
            Place::Scale(f) => DAffine2::from_scale(DVec2::splat(f)),
        }
    }

    /// The affine map from the parent's frame to the child's.
    pub(crate) fn local_affine(self) -> DAffine2 {
        match self {
            Place::Translate(o) => DAffine2::from_translation(-o),
            Place::Rotate { angle, center: c } => {
                DAffine2::from_translation(c)
                    * DAffine2::from_angle(-angle)
                    * DAffine2::from_translation(-c)
            }
            Place::Scale(f) => DAffine2::from_scale(DVec2::splat(1.0 / f)),
        }
    }
}

/// A step from a node to one of its children, as a path names it (`geometry/0/rotate/outer`).
#[derive(Clone, Copy, Debug)]
pub(crate) enum Step<'a> {
    /// The `i`-th child of a union, an intersection (or `0`/`1` of a difference).
    Child(usize),
    /// Into a placement.
    Place(Place),
    /// Into a name.
    Name(&'a str),
}

impl fmt::Display for Step<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Step::Child(i) => write!(f, "{i}"),
            Step::Place(Place::Translate(_)) => f.write_str("translate"),
            Step::Place(Place::Rotate { .. }) => f.write_str("rotate"),
            Step::Place(Place::Scale(_)) => f.write_str("scale"),
            Step::Name(n) => f.write_str(n),
        }
    }
}

/// A leaf met by [`leaves`].
pub(crate) struct Leaf<'a, 's> {
    /// The leaf.
    pub shape: &'a Shape,
    /// Its first boundary piece (leaf id).
    pub id: u32,
    /// The steps from the root to it.
    pub steps: &'s [Step<'a>],
}

impl<'a> Leaf<'a, '_> {
    /// The placements above the leaf, outermost first.
    pub(crate) fn places(&self) -> impl DoubleEndedIterator<Item = Place> + '_ {
        self.steps.iter().filter_map(|s| match s {
            Step::Place(p) => Some(*p),
            _ => None,
        })
    }
    /// The innermost name above the leaf.
    pub(crate) fn name(&self) -> Option<&'a str> {
        self.steps.iter().rev().find_map(|s| match s {
            Step::Name(n) => Some(*n),
            _ => None,
        })
    }
    /// Its path, as [`Shape::check`]'s errors write it (`geometry/1/rotate`).
    pub(crate) fn path(&self) -> String {
        let mut p = "geometry".to_owned();
        for s in self.steps {
            p = format!("{p}/{s}");
        }
        p
    }
}

/// Visits every leaf of `shape` in the tree's depth-first order (the order of the leaf ids).
pub(crate) fn leaves<'a>(shape: &'a Shape, visit: &mut dyn FnMut(&Leaf<'a, '_>)) {
    fn go<'a>(
        s: &'a Shape,
        steps: &mut Vec<Step<'a>>,
        next: &mut u32,
        visit: &mut dyn FnMut(&Leaf<'a, '_>),
    ) {
        match s.node() {
            Node::Leaf(leaf) => {
                visit(&Leaf {
                    shape: leaf,
                    id: *next,
                    steps,
                });
                *next += pieces(leaf);
            }
            node => {
                for (step, child) in node.children() {
                    steps.push(step);
                    go(child, steps, next, visit);
                    steps.pop();
                }
            }
        }
    }
    go(shape, &mut Vec::new(), &mut 0, visit);
}

/// An axis-aligned box of `DVec2` corners, as the walks that combine boxes use it.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Aabb {
    pub min: DVec2,
    pub max: DVec2,
}

impl Aabb {
    /// The box of two points.
    #[inline]
    pub(crate) fn of(a: DVec2, b: DVec2) -> Self {
        Self {
            min: a.min(b),
            max: a.max(b),
        }
    }
    /// The box of both.
    #[inline]
    pub(crate) fn join(self, o: Aabb) -> Self {
        Self {
            min: self.min.min(o.min),
            max: self.max.max(o.max),
        }
    }
    /// The largest coordinate magnitude of its corners.
    #[inline]
    pub(crate) fn magnitude(&self) -> f64 {
        self.min.abs().max(self.max.abs()).max_element()
    }
    /// The per-axis gap from `p` to the box (0 inside along that axis).
    #[inline]
    pub(crate) fn gap(&self, p: DVec2) -> DVec2 {
        (self.min - p).max(p - self.max).max(DVec2::ZERO)
    }
    /// Its area.
    pub(crate) fn area(&self) -> f64 {
        let s = self.max - self.min;
        s.x * s.y
    }
    /// Whether the boxes share a point.
    pub(crate) fn overlaps(&self, o: &Aabb) -> bool {
        self.min.x <= o.max.x
            && o.min.x <= self.max.x
            && self.min.y <= o.max.y
            && o.min.y <= self.max.y
    }
    /// The box grown by `by` on every side.
    pub(crate) fn grown(&self, by: f64) -> Self {
        Self {
            min: self.min - DVec2::splat(by),
            max: self.max + DVec2::splat(by),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn leaves_come_depth_first_with_their_ids_names_paths_and_placements() {
        let s = Shape::Union(vec![
            Shape::rectangle(0.0, 1.0, 0.0, 1.0).named("box"),
            Shape::Rotate {
                angle: 0.5,
                center: [1.0, 0.0],
                shape: Box::new(Shape::circle([0.0, 0.0], 1.0).translated([2.0, 0.0])),
            }
            .named("outer"),
        ])
        .minus(Shape::polygon(&[[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]));
        let mut seen = Vec::new();
        leaves(&s, &mut |l| {
            seen.push((
                l.id,
                l.name().map(str::to_owned),
                l.path(),
                l.places().count(),
            ))
        });
        let want = [
            (0, Some("box".to_owned()), "geometry/0/0/box".to_owned(), 0),
            (
                4,
                Some("outer".to_owned()),
                "geometry/0/1/outer/rotate/translate".to_owned(),
                2,
            ),
            (5, None, "geometry/1".to_owned(), 0),
        ];
        assert_eq!(seen, want);
    }

    #[test]
    fn a_placement_maps_points_in_and_out_inversely() {
        let places = [
            Place::Translate(DVec2::new(0.5, -2.0)),
            Place::Rotate {
                angle: 0.7,
                center: DVec2::new(0.1, 0.2),
            },
            Place::Scale(3.0),
        ];
        let p = DVec2::new(0.3, -1.1);
        for pl in places {
            let back = pl.point_out(pl.point_in(p));
            assert!((back - p).length() < 1e-15, "{pl:?}");
            let a = pl.world_affine().transform_point2(pl.point_in(p));
            assert!((a - p).length() < 1e-15, "{pl:?}");
            let l = pl.local_affine().transform_point2(p);
            assert!((l - pl.point_in(p)).length() < 1e-15, "{pl:?}");
        }
        // A quarter turn about the origin: (1, 0) goes to (0, 1); a gradient turns with it.
        let q = Place::Rotate {
            angle: std::f64::consts::FRAC_PI_2,
            center: DVec2::ZERO,
        };
        assert!((q.point_out(DVec2::X) - DVec2::Y).length() < 1e-15);
        assert!((q.gradient_out(DVec2::X) - DVec2::Y).length() < 1e-15);
    }
}
