//! Exact gradients of the [`Shape`] tree, for the boundary projection: the gradient of the
//! primitive that wins each min/max, in one pass (the forward differences of the original cost
//! three evaluations of the whole tree).

use glam::DVec2;

use crate::distance::{Distance, dellipse, polygon_nearest};
use crate::geometry::Shape;

#[inline]
fn v(a: [f64; 2]) -> DVec2 {
    DVec2::new(a[0], a[1])
}

/// Forward differences of `f` at `p` with step `h`.
fn forward<F: Fn(DVec2) -> f64>(f: F, p: DVec2, h: f64) -> (f64, DVec2) {
    let d = f(p);
    (
        d,
        DVec2::new(
            (f(p + DVec2::new(h, 0.0)) - d) / h,
            (f(p + DVec2::new(0.0, h)) - d) / h,
        ),
    )
}

impl Shape {
    /// The signed distance at `p` and its gradient: exact where the winning primitive's
    /// distance is differentiable at `p`, forward differences of step `h` where it is not
    /// (a point exactly on a polygon side or at a circle's centre) and for leaves without a
    /// closed form.
    pub fn eval_gradient(&self, p: DVec2, h: f64) -> (f64, DVec2) {
        match self {
            Shape::Circle { center, radius } => {
                let q = p - v(*center);
                let l = q.length();
                if l > 0.0 {
                    (l - radius, q / l)
                } else {
                    forward(|x| self.distance(x), p, h)
                }
            }
            Shape::Rectangle { min, max } => {
                let s = [p.y - min[1], max[0] - p.x, max[1] - p.y, p.x - min[0]];
                let mut k = 0;
                for i in 1..4 {
                    if s[i] < s[k] {
                        k = i;
                    }
                }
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
                    forward(|x| self.distance(x), p, h)
                }
            }
            Shape::HalfPlane { point, normal } => {
                let n = v(*normal);
                let l = n.length();
                ((p - v(*point)).dot(n) / l, n / l)
            }
            Shape::Union(children) => {
                let mut best = (f64::INFINITY, DVec2::ZERO);
                for c in children {
                    let r = c.eval_gradient(p, h);
                    if r.0 < best.0 || r.0.is_nan() {
                        best = r;
                    }
                }
                best
            }
            Shape::Intersection(children) => {
                let mut best = (f64::NEG_INFINITY, DVec2::ZERO);
                for c in children {
                    let r = c.eval_gradient(p, h);
                    if r.0 > best.0 || r.0.is_nan() {
                        best = r;
                    }
                }
                best
            }
            Shape::Difference(a, b) => {
                let ra = a.eval_gradient(p, h);
                let rb = b.eval_gradient(p, h);
                if -rb.0 > ra.0 || rb.0.is_nan() {
                    (-rb.0, -rb.1)
                } else {
                    ra
                }
            }
            Shape::Translate { offset, shape } => shape.eval_gradient(p - v(*offset), h),
            Shape::Rotate {
                angle,
                center,
                shape,
            } => {
                let c = v(*center);
                let (s, co) = (-angle).sin_cos();
                let q = p - c;
                let (d, g) =
                    shape.eval_gradient(c + DVec2::new(co * q.x - s * q.y, s * q.x + co * q.y), h);
                // Rotate the gradient back by +angle.
                (d, DVec2::new(co * g.x + s * g.y, -s * g.x + co * g.y))
            }
            Shape::Scale { factor, shape } => {
                let (d, g) = shape.eval_gradient(p / *factor, h / factor);
                (d * factor, g)
            }
            Shape::Named { shape, .. } => shape.eval_gradient(p, h),
            Shape::Ellipse { center, radii } => {
                let c = v(*center);
                forward(|x| dellipse(x - c, radii[0], radii[1]), p, h)
            }
            #[allow(unreachable_patterns)]
            _ => forward(|x| self.distance(x), p, h),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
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
