//! Projection of points onto the boundary `d = 0`.

use glam::DVec2;

use crate::geometry::Distance;

/// The paper's Newton-like projection (4.2): `p <- p - d(p) ∇d(p)` until `|d| < tol` or
/// `max_iter` iterations, with `∇d` from [`Distance::distance_gradient`] (forward differences
/// of step `fd_step` unless the geometry knows its exact gradient).
pub fn newton(g: &dyn Distance, mut p: DVec2, fd_step: f64, tol: f64, max_iter: usize) -> DVec2 {
    let (mut d, mut grad) = g.distance_gradient(p, fd_step);
    let mut it = 0;
    while d.abs() > tol && it < max_iter {
        let q = p - grad * d;
        if !q.is_finite() {
            break;
        }
        p = q;
        (d, grad) = g.distance_gradient(p, fd_step);
        it += 1;
    }
    p
}

/// A point of the boundary near `p`, to `|d| <= tol`: Newton first; where it converges
/// slowly (at a concave corner the iteration zig-zags between the two pieces) the sign change
/// of `d` along the gradient is bracketed (within 16·|d|) and bisected. Returns the Newton
/// result if no bracket is found so close.
pub fn onto_boundary(g: &dyn Distance, p: DVec2, fd_step: f64, tol: f64) -> DVec2 {
    let p = newton(g, p, fd_step, tol, 30);
    let d0 = g.distance(p);
    if !(d0.abs() > tol) {
        return p;
    }
    let grad = DVec2::new(
        (g.distance(p + DVec2::new(fd_step, 0.0)) - g.distance(p - DVec2::new(fd_step, 0.0)))
            / (2.0 * fd_step),
        (g.distance(p + DVec2::new(0.0, fd_step)) - g.distance(p - DVec2::new(0.0, fd_step)))
            / (2.0 * fd_step),
    );
    let Some(dir) = grad.try_normalize() else {
        return p;
    };
    // Move against the sign of d: outward if inside, inward if outside.
    let dir = if d0 > 0.0 { -dir } else { dir };
    let mut step = 2.0 * d0.abs();
    for _ in 0..4 {
        let q = p + dir * step;
        let dq = g.distance(q);
        if dq.signum() != d0.signum() || dq == 0.0 {
            let (mut a, mut b) = (p, q);
            let da = d0;
            for _ in 0..200 {
                let m = (a + b) * 0.5;
                let dm = g.distance(m);
                if dm.abs() <= tol {
                    return m;
                }
                if dm.signum() == da.signum() {
                    a = m;
                } else {
                    b = m;
                }
                if a == m && b == m {
                    break;
                }
            }
            return if g.distance(a).abs() < g.distance(b).abs() {
                a
            } else {
                b
            };
        }
        step *= 2.0;
    }
    p
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Shape;

    #[test]
    fn projects_onto_a_circle_and_into_a_concave_corner() {
        let c = Shape::circle([0.0, 0.0], 1.0);
        let q = newton(&c, DVec2::new(1.3, 0.4), 1e-9, 1e-12, 20);
        assert!(c.distance(q).abs() < 1e-12);
        // The concave corner of the union of a square and a disc.
        let u = Shape::Union(vec![
            Shape::rectangle(-0.7, 0.7, -0.7, 0.7),
            Shape::circle([0.8, 0.0], 0.4),
        ]);
        let corner = DVec2::new(0.7, (0.16f64 - 0.01).sqrt());
        let p = corner + DVec2::new(-1e-4, 2e-4);
        let q = onto_boundary(&u, p, 1e-9, 1e-13);
        assert!(u.distance(q).abs() <= 1e-13, "{}", u.distance(q));
        assert!((q - corner).length() < 1e-3);
    }
}
