//! Projection of points onto the boundary `d = 0`.

use glam::DVec2;

use crate::distance::Distance;

/// Newton's projection onto `d = 0`: `p <- p - d(p) ∇d(p) / |∇d(p)|²` until `|d| < tol` or
/// `max_iter` iterations, with `∇d` from [`Distance::distance_gradient`] (forward differences
/// of step `fd_step` unless the geometry knows its exact gradient).
///
/// For an exact distance `|∇d| = 1` and this is the paper's `p <- p - d ∇d` (4.2); where
/// `|∇d|²` is 1 to within 1e-12 that step is taken as is, so exact distances give the same
/// bits as the paper's form. A level set that is not a distance (`|∇d| ≠ 1`, as most typed
/// functions are) needs the division to land on the boundary.
pub fn newton(g: &dyn Distance, mut p: DVec2, fd_step: f64, tol: f64, max_iter: usize) -> DVec2 {
    let (mut d, mut grad) = g.distance_gradient(p, fd_step);
    let mut it = 0;
    while d.abs() > tol && it < max_iter {
        let q = p - newton_step(grad, d);
        if !q.is_finite() {
            break;
        }
        p = q;
        (d, grad) = g.distance_gradient(p, fd_step);
        it += 1;
    }
    p
}

/// `newton` for every point of `ps` at once, in place: each point follows exactly the
/// iteration `newton` gives it (the same bits), but the distances and gradients of all
/// points still moving are asked for in one [`Distance::distance_gradient_many`] call per
/// iteration, so a geometry with costly calls is called `max_iter + 1` times, not once per
/// point and iteration.
pub fn newton_many(g: &dyn Distance, ps: &mut [DVec2], fd_step: f64, tol: f64, max_iter: usize) {
    let mut dg = Vec::with_capacity(ps.len());
    g.distance_gradient_many(ps, fd_step, &mut dg);
    // The points still iterating, with their latest d and gradient.
    let mut moving: Vec<(usize, f64, DVec2)> = dg
        .iter()
        .enumerate()
        .map(|(k, &(d, grad))| (k, d, grad))
        .collect();
    let mut asked = Vec::with_capacity(ps.len());
    for _ in 0..max_iter {
        moving.retain(|&(k, d, grad)| {
            if !(d.abs() > tol) {
                return false;
            }
            let q = ps[k] - newton_step(grad, d);
            if !q.is_finite() {
                return false;
            }
            ps[k] = q;
            true
        });
        if moving.is_empty() {
            return;
        }
        asked.clear();
        asked.extend(moving.iter().map(|&(k, _, _)| ps[k]));
        g.distance_gradient_many(&asked, fd_step, &mut dg);
        for (m, &(d, grad)) in moving.iter_mut().zip(&dg) {
            m.1 = d;
            m.2 = grad;
        }
    }
}

/// The Newton step `d ∇d / |∇d|²`, exactly `∇d · d` where `|∇d|² = 1 ± 1e-12`; zero where
/// the gradient vanishes or is not finite.
#[inline]
pub fn newton_step(grad: DVec2, d: f64) -> DVec2 {
    let g2 = grad.length_squared();
    if (g2 - 1.0).abs() <= 1e-12 {
        grad * d
    } else if g2 > 0.0 && g2.is_finite() {
        grad * (d / g2)
    } else {
        DVec2::ZERO
    }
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
    fn projects_level_sets_that_are_not_distances() {
        // (x/2)² + (y/0.2)² - 1: |∇d| runs from 1 to 10 along the boundary.
        let e = crate::expr::Expression::distance("(x/2)^2 + (y/0.2)^2 - 1").unwrap();
        let s = Shape::Expr(e);
        for k in 0..64 {
            let t = k as f64 / 64.0 * std::f64::consts::TAU;
            let p = DVec2::new(2.3 * t.cos(), 0.3 * t.sin());
            let q = newton(&s, p, 1e-9, 1e-12, 20);
            assert!(
                s.distance(q).abs() <= 1e-12,
                "{p:?} -> {q:?}: {}",
                s.distance(q)
            );
        }
        // The unit step is kept for exact distances (same bits as p - d ∇d).
        let g = DVec2::new(0.6, 0.8);
        assert_eq!(newton_step(g, 0.25), g * 0.25);
        assert_eq!(newton_step(DVec2::ZERO, 0.25), DVec2::ZERO);
        assert_eq!(
            newton_step(DVec2::new(0.0, 10.0), 1.0),
            DVec2::new(0.0, 0.1)
        );
    }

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
