//! Exact gradients of the [`Shape`] tree, for the boundary projection: the gradient of the
//! primitive that wins each min/max, in one pass (the forward differences of the original cost
//! three evaluations of the whole tree).

use glam::DVec2;

use super::walk::{Node, decide, rectangle_sides, wins_difference};
use super::{Shape, leaf_distance};
use crate::distance::{forward_difference, polygon_nearest};

#[inline]
fn v(a: [f64; 2]) -> DVec2 {
    DVec2::new(a[0], a[1])
}

impl Shape {
    /// The signed distance at `p` and its gradient: exact where the winning primitive's
    /// distance is differentiable at `p`, forward differences of step `h` where it is not
    /// (a point exactly on a polygon side or at a circle's centre) and for leaves without a
    /// closed form.
    pub fn eval_gradient(&self, p: DVec2, h: f64) -> (f64, DVec2) {
        match self.node() {
            Node::Leaf(leaf) => leaf_gradient(leaf, p, h),
            Node::Union(c) => decide(true, c.len(), DVec2::ZERO, |i| c[i].eval_gradient(p, h)),
            Node::Intersection(c) => {
                decide(false, c.len(), DVec2::ZERO, |i| c[i].eval_gradient(p, h))
            }
            Node::Difference(a, b) => {
                let ra = a.eval_gradient(p, h);
                let rb = b.eval_gradient(p, h);
                if wins_difference(ra.0, rb.0) {
                    (-rb.0, -rb.1)
                } else {
                    ra
                }
            }
            Node::Placed(place, shape) => {
                let (d, g) = shape.eval_gradient(place.point_in(p), place.step_in(h));
                (place.distance_out(d), place.gradient_out(g))
            }
            Node::Named(_, shape) => shape.eval_gradient(p, h),
        }
    }
}

/// A leaf's distance at `p` and its gradient (see [`Shape::eval_gradient`]).
pub(crate) fn leaf_gradient(leaf: &Shape, p: DVec2, h: f64) -> (f64, DVec2) {
    let forward = |p: DVec2| forward_difference(|x| leaf_distance(leaf, x).0, p, h);
    match leaf {
        Shape::Circle { center, radius } => {
            let q = p - v(*center);
            let l = q.length();
            if l > 0.0 {
                (l - radius, q / l)
            } else {
                forward(p)
            }
        }
        Shape::Rectangle { min, max } => {
            let (s, k) = rectangle_sides(*min, *max, p);
            let g = [
                DVec2::new(0.0, -1.0),
                DVec2::new(1.0, 0.0),
                DVec2::new(0.0, 1.0),
                DVec2::new(-1.0, 0.0),
            ][k];
            (-s[k], g)
        }
        Shape::Polygon { vertices } => {
            let (d, _, nearest) = polygon_nearest(p, vertices.len(), |i| v(vertices[i]));
            if d != 0.0 {
                // The gradient points from the nearest boundary point, outwards.
                (d, (p - nearest) / d)
            } else {
                forward(p)
            }
        }
        Shape::HalfPlane { point, normal } => {
            let n = v(*normal);
            let l = n.length();
            ((p - v(*point)).dot(n) / l, n / l)
        }
        // Ellipses and expressions: forward differences.
        _ => forward(p),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::distance::Distance;
    use crate::examples;

    #[test]
    fn exact_gradients_match_central_differences_away_from_kinks() {
        let shapes = [
            examples::shape("hook").unwrap(),
            examples::shape("holes").unwrap(),
            examples::shape("cavity").unwrap(),
            examples::shape("lshape").unwrap(),
            Shape::Rotate {
                angle: 0.7,
                center: [0.1, 0.2],
                shape: Box::new(Shape::rectangle(-0.5, 0.5, -0.2, 0.2)),
            },
            Shape::Scale {
                factor: 3.0,
                shape: Box::new(Shape::circle([0.1, 0.0], 0.5)),
            },
            Shape::HalfPlane {
                point: [0.0, 0.1],
                normal: [1.0, 2.0],
            },
        ];
        let h = 1e-6;
        let mut checked = 0;
        for s in &shapes {
            for i in 0..400 {
                let t = i as f64;
                let p = DVec2::new(
                    (t * 0.618_034).fract() * 2.4 - 1.2,
                    (t * 0.414_214).fract() * 2.4 - 1.2,
                );
                let (d, g) = s.eval_gradient(p, 1e-8);
                assert_eq!(d, s.distance(p));
                let cx = (s.distance(p + DVec2::X * h) - s.distance(p - DVec2::X * h)) / (2.0 * h);
                let cy = (s.distance(p + DVec2::Y * h) - s.distance(p - DVec2::Y * h)) / (2.0 * h);
                let fd = DVec2::new(cx, cy);
                // Skip points within 1e-4 of a kink, where one-sided slopes differ.
                let kink = [
                    DVec2::new(1e-4, 0.0),
                    DVec2::new(-1e-4, 0.0),
                    DVec2::new(0.0, 1e-4),
                    DVec2::new(0.0, -1e-4),
                ]
                .iter()
                .any(|&e| {
                    let q = p + e;
                    ((s.distance(q) - d) - g.dot(q - p)).abs() > 1e-6
                });
                if !kink {
                    assert!((g - fd).length() < 1e-5, "{s:?} at {p:?}: {g:?} vs {fd:?}");
                    checked += 1;
                }
            }
        }
        assert!(checked > 2000, "{checked}");
    }
}
