//! A spatial index over a [`Shape`] tree, so that evaluating the distance of a large geometry
//! costs about `log n` in the number of primitives and polygon sides instead of `n`, with the
//! same bits as [`Shape`]'s own (linear) evaluation.
//!
//! [`IndexedShape`] mirrors the tree: a polygon with many sides gets a bounding-volume
//! hierarchy (BVH) over its sides (nearest side by branch and bound, the crossing parity from
//! the boxes the horizontal ray meets); a union with many children gets a BVH over the
//! children's bounding boxes, each box with a lower bound of its subtree's distance (a child
//! whose bound exceeds the best distance so far cannot win). Every bound is made conservative
//! against rounding (a relative slack of 1e-12), so the value, the winning leaf (first on
//! ties, as the linear evaluation) and the gradient are those of [`Shape`] bit for bit.
//! Subtrees without a large polygon or union are evaluated by [`Shape`] itself.
//!
//! Where bit-identity could depend on NaN propagation the index is not used: a child holding
//! a typed expression is never pruned, and a point that is not finite or whose coordinates
//! exceed 1e150 is evaluated linearly.

use glam::DVec2;

use super::Shape;
use super::walk::{self, Aabb, Node as View, Place, decide, wins_difference, wins_intersection};
use crate::distance::{Distance, forward_difference, polygon_nearest, segment_closest};

/// Polygons with at least this many sides get a side index.
const POLYGON_MIN: usize = 32;
/// Unions with at least this many children get a child index.
const UNION_MIN: usize = 8;
/// Beyond this magnitude a point (or a box) is treated linearly.
const SAFE: f64 = 1e150;
/// Items per BVH leaf.
const LEAF: usize = 4;

/// A [`Shape`] with a spatial index: the same distances, tags and gradients, faster for
/// polygons with many sides and unions of many shapes.
pub struct IndexedShape {
    shape: Shape,
    root: Node,
}

impl IndexedShape {
    /// Builds the index of `shape` (O(n log n) in its sides and primitives).
    pub fn new(shape: Shape) -> Self {
        let root = Node::build(&shape);
        Self { shape, root }
    }
    /// Whether any part of the tree is indexed (otherwise this is the plain [`Shape`]).
    pub fn is_indexed(&self) -> bool {
        !matches!(self.root, Node::Plain)
    }
    /// The signed distance and the index of the leaf that determines it, as
    /// [`Shape::distance_tagged`].
    #[cfg(test)]
    pub fn distance_tagged(&self, p: DVec2) -> (f64, u32) {
        eval(&self.shape, &self.root, p, 0)
    }
}

impl Distance for IndexedShape {
    fn distance(&self, p: DVec2) -> f64 {
        eval(&self.shape, &self.root, p, 0).0
    }
    fn distance_many(&self, ps: &[DVec2], out: &mut Vec<f64>) {
        out.clear();
        out.resize(ps.len(), 0.0);
        eval_many(&self.shape, &self.root, ps, out);
    }
    fn boundary_tag(&self, p: DVec2) -> u32 {
        eval(&self.shape, &self.root, p, 0).1
    }
    fn distance_gradient(&self, p: DVec2, h: f64) -> (f64, DVec2) {
        grad(&self.shape, &self.root, p, h)
    }
    fn tag_names(&self) -> Vec<String> {
        self.shape.tag_names()
    }
    fn small_features(&self, h0: f64) -> Vec<(String, DVec2, f64)> {
        small_features(&self.shape, self, h0)
            .into_iter()
            .map(|f| (f.name, f.center, f.radius))
            .collect()
    }
}

/// Whether a box's corners are below [`SAFE`] in magnitude.
fn is_safe(b: &Aabb) -> bool {
    b.magnitude() < SAFE
}

/// A flat binary BVH over items with boxes; `items` is the permutation of the items' indices.
#[derive(Debug, Default)]
struct Bvh {
    nodes: Vec<BNode>,
    items: Vec<u32>,
}

#[derive(Debug, Clone, Copy)]
struct BNode {
    bbox: Aabb,
    /// Leaf: `items[start..start + count]`; inner (`count == 0`): children `start`, `start + 1`.
    start: u32,
    count: u32,
    /// The smallest lower-bound factor below (unions only).
    c: f64,
}

impl Bvh {
    fn build(boxes: &[Aabb], factors: &[f64]) -> Self {
        let mut bvh = Bvh {
            nodes: Vec::with_capacity(2 * boxes.len() / LEAF + 2),
            items: (0..boxes.len() as u32).collect(),
        };
        if boxes.is_empty() {
            return bvh;
        }
        bvh.nodes.push(BNode {
            bbox: boxes[0],
            start: 0,
            count: 0,
            c: 1.0,
        });
        let mut stack = vec![(0usize, 0usize, boxes.len())];
        while let Some((node, lo, hi)) = stack.pop() {
            let items = &mut bvh.items[lo..hi];
            let mut bbox = boxes[items[0] as usize];
            let mut c = f64::INFINITY;
            for &i in items.iter() {
                bbox = bbox.join(boxes[i as usize]);
                c = c.min(factors.get(i as usize).copied().unwrap_or(1.0));
            }
            if hi - lo <= LEAF {
                bvh.nodes[node] = BNode {
                    bbox,
                    start: lo as u32,
                    count: (hi - lo) as u32,
                    c,
                };
                continue;
            }
            let ext = bbox.max - bbox.min;
            let axis = usize::from(ext.y > ext.x);
            let key = |i: &u32| {
                let b = boxes[*i as usize];
                let m = (b.min + b.max) * 0.5;
                if axis == 0 { m.x } else { m.y }
            };
            items.sort_unstable_by(|a, b| key(a).total_cmp(&key(b)).then(a.cmp(b)));
            let mid = lo + (hi - lo) / 2;
            let first = bvh.nodes.len();
            let blank = BNode {
                bbox,
                start: 0,
                count: 0,
                c,
            };
            bvh.nodes.push(blank);
            bvh.nodes.push(blank);
            bvh.nodes[node] = BNode {
                bbox,
                start: first as u32,
                count: 0,
                c,
            };
            stack.push((first, lo, mid));
            stack.push((first + 1, mid, hi));
        }
        bvh
    }
}

/// The slack that makes a bound safe against rounding, relative to the magnitudes involved.
#[inline]
fn slack(p: DVec2, b: &Aabb) -> f64 {
    1e-12 * (p.abs().max_element() + b.magnitude())
}

#[inline]
fn safe_point(p: DVec2) -> bool {
    p.abs().max_element() < SAFE
}

/// A polygon's sides in a BVH.
struct SegIndex {
    v: Vec<DVec2>,
    bvh: Bvh,
    /// Every vertex below [`SAFE`] in magnitude: else queries are linear.
    safe: bool,
}

impl SegIndex {
    fn new(v: Vec<DVec2>) -> Self {
        let n = v.len();
        let boxes: Vec<Aabb> = (0..n).map(|i| Aabb::of(v[i], v[(i + 1) % n])).collect();
        let safe = boxes.iter().all(is_safe);
        let bvh = Bvh::build(&boxes, &[]);
        Self { v, bvh, safe }
    }

    /// [`polygon_nearest`] with the index: the same signed distance, side and nearest point.
    fn nearest(&self, p: DVec2) -> (f64, usize, DVec2) {
        let n = self.v.len();
        if !self.safe || !safe_point(p) {
            return polygon_nearest(p, n, |i| self.v[i]);
        }
        let seg = |i: usize| (self.v[i], self.v[(i + 1) % n]);
        let mut best = f64::INFINITY;
        let mut side = usize::MAX;
        let mut nearest = p;
        let nodes = &self.bvh.nodes;
        let lb = |b: &Aabb| {
            let g = (b.gap(p).length() - slack(p, b)).max(0.0);
            g * g * (1.0 - 1e-12)
        };
        let mut stack = vec![(0u32, 0.0f64)];
        while let Some((k, bound)) = stack.pop() {
            if bound > best {
                continue;
            }
            let node = nodes[k as usize];
            if node.count > 0 {
                for &i in &self.bvh.items[node.start as usize..(node.start + node.count) as usize] {
                    let i = i as usize;
                    let (a, b) = seg(i);
                    let q = segment_closest(p, a, b);
                    let d2 = (p - q).length_squared();
                    if d2 < best || (d2 == best && i < side) {
                        best = d2;
                        side = i;
                        nearest = q;
                    }
                }
            } else {
                let (l, r) = (node.start, node.start + 1);
                let (bl, br) = (lb(&nodes[l as usize].bbox), lb(&nodes[r as usize].bbox));
                // The nearer child is popped first.
                if bl <= br {
                    stack.push((r, br));
                    stack.push((l, bl));
                } else {
                    stack.push((l, bl));
                    stack.push((r, br));
                }
            }
        }
        if side == usize::MAX {
            // No finite distance: as the linear query, side 0 and p itself.
            side = 0;
            nearest = p;
        }
        // The crossing parity of the ray from p towards +x.
        let mut inside = false;
        let mut stack = vec![0u32];
        while let Some(k) = stack.pop() {
            let node = nodes[k as usize];
            let b = node.bbox;
            // A side crosses the line y = p.y only if one end is above and one is not; its
            // crossing lies left of p (not counted) if the box ends left of p (with slack).
            let slack_x = 1e-12 * (b.min.x.abs() + b.max.x.abs()) + f64::MIN_POSITIVE;
            if !(b.min.y <= p.y && p.y < b.max.y) || p.x > b.max.x + slack_x {
                continue;
            }
            if node.count > 0 {
                for &i in &self.bvh.items[node.start as usize..(node.start + node.count) as usize] {
                    let (a, b) = seg(i as usize);
                    if (a.y > p.y) != (b.y > p.y) {
                        let x = a.x + (p.y - a.y) / (b.y - a.y) * (b.x - a.x);
                        if p.x < x {
                            inside = !inside;
                        }
                    }
                }
            } else {
                stack.push(node.start);
                stack.push(node.start + 1);
            }
        }
        let d = best.sqrt();
        (if inside { -d } else { d }, side, nearest)
    }

    /// The first pair of non-adjacent sides that cross or touch, as
    /// [`crate::geometry::polygon_self_intersection`] defines it.
    fn self_intersection(&self, cross: impl Fn(usize, usize) -> bool) -> Option<(usize, usize)> {
        let n = self.v.len();
        let mut stack = Vec::new();
        for i in 0..n {
            let (a, b) = (self.v[i], self.v[(i + 1) % n]);
            if a == b {
                return Some((i, i));
            }
            let sb = Aabb::of(a, b);
            let bb = sb.grown(1e-9 * sb.magnitude() + f64::MIN_POSITIVE);
            let mut first: Option<usize> = None;
            stack.clear();
            stack.push(0u32);
            while let Some(k) = stack.pop() {
                let node = self.bvh.nodes[k as usize];
                if !node.bbox.overlaps(&bb) {
                    continue;
                }
                if node.count > 0 {
                    for &j in
                        &self.bvh.items[node.start as usize..(node.start + node.count) as usize]
                    {
                        let j = j as usize;
                        if j <= i + 1 || (i == 0 && j == n - 1) || first.is_some_and(|f| j >= f) {
                            continue;
                        }
                        if cross(i, j) {
                            first = Some(j);
                        }
                    }
                } else {
                    stack.push(node.start);
                    stack.push(node.start + 1);
                }
            }
            if let Some(j) = first {
                return Some((i, j));
            }
        }
        None
    }
}

/// The first pair of non-adjacent sides of the closed polygon `pts` that cross or touch
/// (`(i, i)` for a side of zero length), found with a BVH over the sides in O(n log n) for
/// polygons that do not cross; the same answer as the pairwise search.
pub(crate) fn polygon_self_intersection_indexed(
    pts: &[DVec2],
    cross: impl Fn(usize, usize) -> bool,
) -> Option<(usize, usize)> {
    SegIndex::new(pts.to_vec()).self_intersection(cross)
}

/// A union's children in a BVH.
struct ChildIndex {
    /// Children that are always evaluated (no bound), in order.
    always: Vec<usize>,
    /// The children with bounds: child index, box and factor, indexed by `bvh`.
    bounded: Vec<usize>,
    boxes: Vec<Aabb>,
    factors: Vec<f64>,
    bvh: Bvh,
}

/// The index mirroring one node of the tree.
enum Node {
    /// No index below: the [`Shape`] evaluates itself.
    Plain,
    Polygon(SegIndex),
    Union {
        kids: Vec<Node>,
        /// The first leaf id of each child, relative to the union's own.
        offsets: Vec<u32>,
        index: Option<ChildIndex>,
    },
    Intersection {
        kids: Vec<Node>,
        offsets: Vec<u32>,
    },
    Difference(Box<Node>, Box<Node>, u32),
    /// Translate, rotate, scale or name.
    Unary(Box<Node>),
}

fn contains_expr(s: &Shape) -> bool {
    let mut any = false;
    walk::leaves(s, &mut |l| any |= matches!(l.shape, Shape::Expr(_)));
    any
}

/// A box containing the subtree's domain and a factor `c` such that its distance is at
/// least `c · L∞(p, box)` for every `p` outside the box; `None` for unbounded subtrees and
/// for subtrees holding an expression (whose NaN must not be pruned).
fn bound(s: &Shape) -> Option<(Aabb, f64)> {
    let v = |a: [f64; 2]| DVec2::new(a[0], a[1]);
    let r = match s.node() {
        View::Leaf(Shape::Circle { center, radius }) => {
            let c = v(*center);
            (
                Aabb::of(c - DVec2::splat(*radius), c + DVec2::splat(*radius)),
                1.0,
            )
        }
        View::Leaf(Shape::Rectangle { min, max }) => (Aabb::of(v(*min), v(*max)), 1.0),
        View::Leaf(Shape::Ellipse { center, radii }) => {
            let c = v(*center);
            (Aabb::of(c - v(*radii), c + v(*radii)), 1.0)
        }
        View::Leaf(Shape::Polygon { vertices }) => {
            let mut b = Aabb::of(v(vertices[0]), v(vertices[0]));
            for &p in vertices {
                b = b.join(Aabb::of(v(p), v(p)));
            }
            (b, 1.0)
        }
        View::Leaf(_) => return None,
        View::Union(children) => {
            let mut acc: Option<(Aabb, f64)> = None;
            for c in children {
                let (b, f) = bound(c)?;
                acc = Some(match acc {
                    None => (b, f),
                    Some((ab, af)) => (ab.join(b), af.min(f)),
                });
            }
            acc?
        }
        View::Intersection(children) => {
            if children.iter().any(contains_expr) {
                return None;
            }
            children
                .iter()
                .filter_map(bound)
                .min_by(|a, b| a.0.area().total_cmp(&b.0.area()))?
        }
        View::Difference(a, b) => {
            if contains_expr(b) {
                return None;
            }
            bound(a)?
        }
        View::Placed(place @ Place::Rotate { .. }, shape) => {
            let (b, f) = bound(shape)?;
            let r = place.box_out(b);
            // Grow by the rounding of the rotation; L∞ is not rotation invariant: 1/√2.
            (
                r.grown(1e-12 * r.magnitude()),
                f * (std::f64::consts::FRAC_1_SQRT_2 * (1.0 - 1e-12)),
            )
        }
        View::Placed(place, shape) => {
            let (b, f) = bound(shape)?;
            (place.box_out(b), f)
        }
        View::Named(_, shape) => bound(shape)?,
    };
    (is_safe(&r.0) && r.0.min.is_finite() && r.0.max.is_finite()).then_some(r)
}

fn offsets(children: &[Shape]) -> Vec<u32> {
    let mut acc = 0;
    children
        .iter()
        .map(|c| {
            let o = acc;
            acc += c.leaf_count();
            o
        })
        .collect()
}

impl Node {
    fn build(s: &Shape) -> Node {
        match s.node() {
            View::Leaf(Shape::Polygon { vertices }) if vertices.len() >= POLYGON_MIN => {
                let v = vertices.iter().map(|a| DVec2::new(a[0], a[1])).collect();
                let ix = SegIndex::new(v);
                if ix.safe {
                    Node::Polygon(ix)
                } else {
                    Node::Plain
                }
            }
            View::Union(children) => {
                let kids: Vec<Node> = children.iter().map(Node::build).collect();
                let index = (children.len() >= UNION_MIN).then(|| {
                    let mut ix = ChildIndex {
                        always: Vec::new(),
                        bounded: Vec::new(),
                        boxes: Vec::new(),
                        factors: Vec::new(),
                        bvh: Bvh::default(),
                    };
                    for (i, c) in children.iter().enumerate() {
                        match bound(c) {
                            Some((b, f)) => {
                                ix.bounded.push(i);
                                ix.boxes.push(b);
                                ix.factors.push(f);
                            }
                            None => ix.always.push(i),
                        }
                    }
                    ix.bvh = Bvh::build(&ix.boxes, &ix.factors);
                    ix
                });
                let index = index.filter(|ix| ix.bounded.len() >= UNION_MIN);
                if index.is_none() && kids.iter().all(|k| matches!(k, Node::Plain)) {
                    Node::Plain
                } else {
                    Node::Union {
                        kids,
                        offsets: offsets(children),
                        index,
                    }
                }
            }
            View::Intersection(children) => {
                let kids: Vec<Node> = children.iter().map(Node::build).collect();
                if kids.iter().all(|k| matches!(k, Node::Plain)) {
                    Node::Plain
                } else {
                    Node::Intersection {
                        kids,
                        offsets: offsets(children),
                    }
                }
            }
            View::Difference(a, b) => {
                let (ka, kb) = (Node::build(a), Node::build(b));
                if matches!(ka, Node::Plain) && matches!(kb, Node::Plain) {
                    Node::Plain
                } else {
                    Node::Difference(Box::new(ka), Box::new(kb), a.leaf_count())
                }
            }
            View::Placed(_, shape) | View::Named(_, shape) => match Node::build(shape) {
                Node::Plain => Node::Plain,
                k => Node::Unary(Box::new(k)),
            },
            View::Leaf(_) => Node::Plain,
        }
    }
}

/// The child of a placement or a name, and its placement (`None` for a name).
fn inner(s: &Shape) -> (&Shape, Option<Place>) {
    match s.node() {
        View::Placed(place, shape) => (shape, Some(place)),
        View::Named(_, shape) => (shape, None),
        _ => unreachable!("only placements and names have one child"),
    }
}

/// The lexicographic minimum of `(d, child)` over a union's children (what the linear
/// evaluation's first-wins `<` gives), visiting only children whose bound can win.
/// `None` when a visited child gave NaN: the caller then evaluates linearly.
fn union_min<X: Copy>(
    ix: &ChildIndex,
    p: DVec2,
    mut child: impl FnMut(usize) -> (f64, X),
) -> Option<(f64, usize, X)> {
    let mut best: Option<(f64, usize, X)> = None;
    let take = |i: usize, r: (f64, X), best: &mut Option<(f64, usize, X)>| -> bool {
        if r.0.is_nan() {
            return false;
        }
        let better = match best {
            None => r.0 < f64::INFINITY,
            Some((d, j, _)) => r.0 < *d || (r.0 == *d && i < *j),
        };
        if better {
            *best = Some((r.0, i, r.1));
        }
        true
    };
    for &i in &ix.always {
        let r = child(i);
        if !take(i, r, &mut best) {
            return None;
        }
    }
    let nodes = &ix.bvh.nodes;
    let lb = |b: &Aabb, c: f64| {
        let g = b.gap(p).max_element();
        if g > 0.0 {
            c * g * (1.0 - 1e-12) - slack(p, b)
        } else {
            f64::NEG_INFINITY
        }
    };
    let best_d = |best: &Option<(f64, usize, X)>| best.map_or(f64::INFINITY, |b| b.0);
    let mut stack = vec![(0u32, f64::NEG_INFINITY)];
    while let Some((k, bnd)) = stack.pop() {
        if bnd > best_d(&best) {
            continue;
        }
        let node = nodes[k as usize];
        if node.count > 0 {
            for &m in &ix.bvh.items[node.start as usize..(node.start + node.count) as usize] {
                let m = m as usize;
                if lb(&ix.boxes[m], ix.factors[m]) > best_d(&best) {
                    continue;
                }
                let i = ix.bounded[m];
                let r = child(i);
                if !take(i, r, &mut best) {
                    return None;
                }
            }
        } else {
            let (l, r) = (node.start, node.start + 1);
            let bl = lb(&nodes[l as usize].bbox, nodes[l as usize].c);
            let br = lb(&nodes[r as usize].bbox, nodes[r as usize].c);
            if bl <= br {
                stack.push((r, br));
                stack.push((l, bl));
            } else {
                stack.push((l, bl));
                stack.push((r, br));
            }
        }
    }
    // None also when every child is at +∞: the linear evaluation keeps its initial value.
    best
}

fn eval(s: &Shape, node: &Node, p: DVec2, base: u32) -> (f64, u32) {
    match (node, s.node()) {
        (Node::Plain, _) => {
            let mut next = base;
            s.eval(p, &mut next)
        }
        (Node::Polygon(ix), _) => {
            let (d, side, _) = ix.nearest(p);
            (d, base + side as u32)
        }
        (
            Node::Union {
                kids,
                offsets,
                index,
            },
            View::Union(children),
        ) => {
            if let Some(ix) = index.as_ref().filter(|_| safe_point(p))
                && let Some((d, _, id)) = union_min(ix, p, |i| {
                    eval(&children[i], &kids[i], p, base + offsets[i])
                })
            {
                return (d, id);
            }
            decide(true, children.len(), 0, |i| {
                eval(&children[i], &kids[i], p, base + offsets[i])
            })
        }
        (Node::Intersection { kids, offsets }, View::Intersection(children)) => {
            decide(false, children.len(), 0, |i| {
                eval(&children[i], &kids[i], p, base + offsets[i])
            })
        }
        (Node::Difference(ka, kb, off), View::Difference(a, b)) => {
            let ra = eval(a, ka, p, base);
            let rb = eval(b, kb, p, base + off);
            if wins_difference(ra.0, rb.0) {
                (-rb.0, rb.1)
            } else {
                ra
            }
        }
        (Node::Unary(k), _) => match inner(s) {
            (c, Some(place)) => {
                let (d, id) = eval(c, k, place.point_in(p), base);
                (place.distance_out(d), id)
            }
            (c, None) => eval(c, k, p, base),
        },
        _ => unreachable!("the index mirrors the shape"),
    }
}

fn eval_many(s: &Shape, node: &Node, ps: &[DVec2], out: &mut [f64]) {
    match (node, s.node()) {
        (Node::Plain, _) => s.eval_many(ps, out),
        (Node::Polygon(_) | Node::Union { .. }, _) => {
            for (o, &p) in out.iter_mut().zip(ps) {
                *o = eval(s, node, p, 0).0;
            }
        }
        (Node::Intersection { kids, .. }, View::Intersection(children)) => {
            out.fill(f64::NEG_INFINITY);
            let mut tmp = vec![0.0; ps.len()];
            for (c, k) in children.iter().zip(kids) {
                eval_many(c, k, ps, &mut tmp);
                for (best, &r) in out.iter_mut().zip(&tmp) {
                    if wins_intersection(r, *best) {
                        *best = r;
                    }
                }
            }
        }
        (Node::Difference(ka, kb, _), View::Difference(a, b)) => {
            eval_many(a, ka, ps, out);
            let mut tmp = vec![0.0; ps.len()];
            eval_many(b, kb, ps, &mut tmp);
            for (ra, &rb) in out.iter_mut().zip(&tmp) {
                if wins_difference(*ra, rb) {
                    *ra = -rb;
                }
            }
        }
        (Node::Unary(k), _) => match inner(s) {
            (c, Some(place)) => {
                eval_many(c, k, &place.points_in(ps), out);
                place.distances_out(out);
            }
            (c, None) => eval_many(c, k, ps, out),
        },
        _ => unreachable!("the index mirrors the shape"),
    }
}

fn grad(s: &Shape, node: &Node, p: DVec2, h: f64) -> (f64, DVec2) {
    match (node, s.node()) {
        (Node::Plain, _) => s.eval_gradient(p, h),
        (Node::Polygon(ix), _) => {
            let (d, _, nearest) = ix.nearest(p);
            if d != 0.0 {
                (d, (p - nearest) / d)
            } else {
                forward_difference(|x| ix.nearest(x).0, p, h)
            }
        }
        (Node::Union { kids, index, .. }, View::Union(children)) => {
            if let Some(ix) = index.as_ref().filter(|_| safe_point(p))
                && let Some((d, _, g)) = union_min(ix, p, |i| grad(&children[i], &kids[i], p, h))
            {
                return (d, g);
            }
            decide(true, children.len(), DVec2::ZERO, |i| {
                grad(&children[i], &kids[i], p, h)
            })
        }
        (Node::Intersection { kids, .. }, View::Intersection(children)) => {
            decide(false, children.len(), DVec2::ZERO, |i| {
                grad(&children[i], &kids[i], p, h)
            })
        }
        (Node::Difference(ka, kb, _), View::Difference(a, b)) => {
            let ra = grad(a, ka, p, h);
            let rb = grad(b, kb, p, h);
            if wins_difference(ra.0, rb.0) {
                (-rb.0, -rb.1)
            } else {
                ra
            }
        }
        (Node::Unary(k), _) => match inner(s) {
            (c, Some(place)) => {
                let (d, g) = grad(c, k, place.point_in(p), place.step_in(h));
                (place.distance_out(d), place.gradient_out(g))
            }
            (c, None) => grad(c, k, p, h),
        },
        _ => unreachable!("the index mirrors the shape"),
    }
}

/// Boxes in a BVH, for the checks before meshing that pair up the geometry's pieces (the
/// corner finder's crossings and near vertices): each query visits the boxes it overlaps,
/// O(log n + k) for k hits, instead of all n.
pub(crate) struct BoxIndex {
    boxes: Vec<Aabb>,
    bvh: Bvh,
}

impl BoxIndex {
    /// The index of the boxes `(min, max)`, item `i` for `boxes[i]`.
    pub(crate) fn new(boxes: &[(DVec2, DVec2)]) -> Self {
        let boxes: Vec<Aabb> = boxes.iter().map(|&(a, b)| Aabb::of(a, b)).collect();
        let bvh = Bvh::build(&boxes, &[]);
        BoxIndex { boxes, bvh }
    }

    /// The items whose boxes overlap the box `(min, max)` (closed boxes; a NaN box meets
    /// none), in increasing order.
    pub(crate) fn overlapping(&self, min: DVec2, max: DVec2, out: &mut Vec<usize>) {
        out.clear();
        if self.boxes.is_empty() {
            return;
        }
        let q = Aabb { min, max };
        let mut stack = vec![0u32];
        while let Some(k) = stack.pop() {
            let node = self.bvh.nodes[k as usize];
            if !node.bbox.overlaps(&q) {
                continue;
            }
            if node.count > 0 {
                for &j in &self.bvh.items[node.start as usize..(node.start + node.count) as usize] {
                    if self.boxes[j as usize].overlaps(&q) {
                        out.push(j as usize);
                    }
                }
            } else {
                stack.push(node.start);
                stack.push(node.start + 1);
            }
        }
        out.sort_unstable();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::expr::Expression;
    use crate::geometry::polygon_self_intersection_pairwise;
    use rand_core::{Rng, SeedableRng};
    use rand_pcg::Pcg64Mcg;

    fn uniform(rng: &mut Pcg64Mcg) -> f64 {
        (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// A wavy closed polygon of `n` vertices about `c`.
    fn wavy(n: usize, c: [f64; 2], r: f64) -> Vec<[f64; 2]> {
        (0..n)
            .map(|i| {
                let t = i as f64 / n as f64 * std::f64::consts::TAU;
                let rr = r * (1.0 + 0.2 * (7.0 * t).sin());
                [c[0] + rr * t.cos(), c[1] + rr * t.sin()]
            })
            .collect()
    }

    fn circles(n: usize) -> Shape {
        Shape::Union(
            (0..n)
                .map(|k| {
                    let (i, j) = ((k % 40) as f64, (k / 40) as f64);
                    Shape::circle([i * 0.12, j * 0.12], 0.08 + 0.01 * ((k % 3) as f64))
                })
                .collect(),
        )
    }

    fn shapes() -> Vec<Shape> {
        let rects = Shape::Union(
            (0..50)
                .map(|k| {
                    let x = k as f64 * 0.1;
                    Shape::Rotate {
                        angle: 0.1 * k as f64,
                        center: [x, 0.0],
                        shape: Box::new(Shape::rectangle(x - 0.08, x + 0.08, -0.03, 0.03)),
                    }
                })
                .collect(),
        );
        let expr = Shape::Expr(Expression::distance("sqrt(x^2 + y^2) - 0.3").unwrap());
        let mut with_expr = (0..20)
            .map(|k| Shape::circle([k as f64 * 0.2, 0.5], 0.15).named(&format!("c{k}")))
            .collect::<Vec<_>>();
        with_expr.insert(7, expr);
        with_expr.push(Shape::HalfPlane {
            point: [0.0, -3.0],
            normal: [0.0, -1.0],
        });
        vec![
            Shape::polygon(&wavy(500, [0.0, 0.0], 1.0)),
            circles(1000),
            Shape::rectangle(-0.5, 5.0, -0.5, 3.5).minus(circles(300)),
            rects,
            Shape::Scale {
                factor: 3.0,
                shape: Box::new(Shape::Translate {
                    offset: [0.5, -0.2],
                    shape: Box::new(Shape::polygon(&wavy(200, [0.1, 0.0], 0.5))),
                }),
            },
            Shape::Union(with_expr),
            Shape::Intersection(vec![
                circles(64),
                Shape::polygon(&wavy(100, [2.0, 1.0], 1.5)),
            ]),
            // Coincident circles: ties between children must keep the first.
            Shape::Union((0..12).map(|_| Shape::circle([0.3, 0.3], 0.5)).collect()),
        ]
    }

    #[test]
    fn indexed_evaluation_has_the_same_bits_as_the_linear_one() {
        let mut rng = Pcg64Mcg::seed_from_u64(7);
        let h = 1e-8;
        for s in shapes() {
            let ix = IndexedShape::new(s.clone());
            assert!(ix.is_indexed(), "{s:?}");
            let mut pts: Vec<DVec2> = (0..3000)
                .map(|_| DVec2::new(uniform(&mut rng) * 7.0 - 1.5, uniform(&mut rng) * 6.0 - 2.0))
                .collect();
            // Points on vertices and sides, far away, and not finite.
            if let Shape::Polygon { vertices } = &s {
                for w in vertices.windows(2).take(50) {
                    pts.push(DVec2::new(w[0][0], w[0][1]));
                    pts.push(DVec2::new(
                        (w[0][0] + w[1][0]) / 2.0,
                        (w[0][1] + w[1][1]) / 2.0,
                    ));
                }
            }
            pts.extend([
                DVec2::new(1e9, -3e8),
                DVec2::new(0.3, 0.3),
                DVec2::new(f64::NAN, 0.0),
                DVec2::new(f64::INFINITY, 1.0),
                DVec2::new(1e200, 1e200),
            ]);
            for &p in &pts {
                let (a, b) = (s.distance_tagged(p), ix.distance_tagged(p));
                assert_eq!(a.0.to_bits(), b.0.to_bits(), "{p:?}: {a:?} vs {b:?}");
                assert_eq!(a.1, b.1, "{p:?}");
                let (ga, gb) = (s.eval_gradient(p, h), ix.distance_gradient(p, h));
                assert_eq!(ga.0.to_bits(), gb.0.to_bits(), "{p:?}");
                assert_eq!(ga.1.x.to_bits(), gb.1.x.to_bits(), "{p:?}");
                assert_eq!(ga.1.y.to_bits(), gb.1.y.to_bits(), "{p:?}");
            }
            let (mut da, mut db) = (Vec::new(), Vec::new());
            s.distance_many(&pts, &mut da);
            ix.distance_many(&pts, &mut db);
            for (x, y) in da.iter().zip(&db) {
                assert_eq!(x.to_bits(), y.to_bits());
            }
            assert_eq!(s.tag_names(), ix.tag_names());
        }
    }

    #[test]
    fn small_shapes_are_not_indexed() {
        let s = Shape::rectangle(0.0, 1.0, 0.0, 1.0).minus(Shape::circle([0.5, 0.5], 0.2));
        assert!(s.accelerated().is_none());
        assert!(
            Shape::polygon(&wavy(1000, [0.0, 0.0], 1.0))
                .accelerated()
                .is_some()
        );
    }

    #[test]
    fn indexed_self_intersection_finds_the_pairwise_answer() {
        let mut rng = Pcg64Mcg::seed_from_u64(3);
        let mut crossing = 0;
        for case in 0..300 {
            let n = 16 + (case % 40);
            let mut pts: Vec<DVec2> = wavy(n, [0.0, 0.0], 1.0)
                .into_iter()
                .map(|a| DVec2::new(a[0], a[1]))
                .collect();
            // Move a few vertices at random (often making the polygon cross itself), and
            // sometimes repeat a vertex or put one on a side.
            for _ in 0..case % 4 {
                let k = (rng.next_u64() % n as u64) as usize;
                pts[k] = DVec2::new(uniform(&mut rng) * 2.4 - 1.2, uniform(&mut rng) * 2.4 - 1.2);
            }
            if case % 17 == 0 {
                pts[5] = pts[4];
            }
            if case % 13 == 0 {
                pts[9] = (pts[2] + pts[3]) * 0.5;
            }
            let a = polygon_self_intersection_pairwise(&pts);
            let b = crate::geometry::polygon_self_intersection(&pts);
            assert_eq!(a, b, "case {case}");
            crossing += usize::from(a.is_some());
        }
        assert!(crossing > 100 && crossing < 290, "{crossing}");
    }

    /// Whether the segments cross, by solving for the parameters (independent of the
    /// orientation predicate used by the check).
    fn segments_cross_independently(a: DVec2, b: DVec2, c: DVec2, d: DVec2) -> bool {
        let (r, s) = (b - a, d - c);
        let den = r.perp_dot(s);
        if den == 0.0 {
            return false;
        }
        let t = (c - a).perp_dot(s) / den;
        let u = (c - a).perp_dot(r) / den;
        (0.0..=1.0).contains(&t) && (0.0..=1.0).contains(&u)
    }

    #[test]
    fn the_self_crossing_check_of_a_30000_gon_is_fast_enough_to_run_here() {
        // 30 000 vertices: the pairwise check makes 4.5e8 pair tests; the index a few per side.
        let mut v = wavy(30_000, [0.0, 0.0], 1.0);
        // Vertex 20 000 (at 240°) moved out beyond the vertices near 0°: its two sides cross
        // the boundary near 340°; no other pair crosses.
        v[20_000] = [1.5, 0.0];
        let pts: Vec<DVec2> = v.iter().map(|a| DVec2::new(a[0], a[1])).collect();
        let (i, j) = crate::geometry::polygon_self_intersection(&pts).unwrap();
        assert!(
            [19_999, 20_000].contains(&i) || [19_999, 20_000].contains(&j),
            "{i} {j}"
        );
        let (a, b) = (pts[i], pts[i + 1]);
        let (c, d) = (pts[j], pts[(j + 1) % pts.len()]);
        assert!(segments_cross_independently(a, b, c, d), "{i} {j}");
        let e = Shape::polygon(&v).check().unwrap_err().to_string();
        assert!(
            e.contains(&format!("polygon edges {i} and {j} cross")),
            "{e}"
        );
        assert!(
            Shape::polygon(&wavy(30_000, [0.0, 0.0], 1.0))
                .check()
                .is_ok()
        );
    }
}

/// A primitive of the tree much smaller than the mesh size, whose boundary is part of the
/// domain's: a hole or an island that a mesh of edge length `h0` would lose.
#[derive(Clone, Debug, PartialEq)]
pub struct SmallFeature {
    /// The leaf's boundary name (as in [`Distance::tag_names`]).
    pub name: String,
    /// The centre of its bounding box, in world coordinates.
    pub center: DVec2,
    /// Half the diagonal of its bounding box.
    pub radius: f64,
}

/// The world-frame box of every bounded primitive, with its first leaf id.
fn leaf_boxes(s: &Shape) -> Vec<(u32, Aabb)> {
    let mut out = Vec::new();
    walk::leaves(s, &mut |l| {
        if let Some((b, _)) = bound(l.shape) {
            // The innermost placement first.
            out.push((l.id, l.places().rev().fold(b, |b, place| place.box_out(b))));
        }
    });
    out
}

/// The primitives of `shape` smaller than `h0` across (bounding-box diagonal under `h0`)
/// whose boundary is part of the domain's: the domain's sign at the box centre differs from
/// its sign somewhere on a ring of radius `h0` around it (a hole inside the domain, or an
/// island outside it). `d` is the domain's distance.
pub fn small_features(shape: &Shape, d: &dyn Distance, h0: f64) -> Vec<SmallFeature> {
    let boxes = leaf_boxes(shape);
    let names = shape.leaf_names();
    let mut out = Vec::new();
    for (id, b) in boxes {
        let radius = (b.max - b.min).length() / 2.0;
        if !(radius.is_finite() && 2.0 * radius < h0) {
            continue;
        }
        let center = (b.min + b.max) * 0.5;
        let inside = d.distance(center) < 0.0;
        let differs = (0..16).any(|k| {
            let t = k as f64 / 16.0 * std::f64::consts::TAU;
            let q = center + DVec2::new(t.cos(), t.sin()) * (radius + h0);
            (d.distance(q) < 0.0) != inside
        });
        if differs {
            out.push(SmallFeature {
                name: names[id as usize].clone(),
                center,
                radius,
            });
        }
    }
    out
}
