//! Element size functions `h(p)`: uniform, any closure, and the geometry-based function of
//! Section 7 built on an approximate medial axis.
//!
//! The geometry-based function is computed once, when the mesher starts, as a fixed field:
//! `h(x) = α + |d(x)| / max|d| + d_MA(x) / max d_MA`, both maxima taken over the grid points
//! inside the domain (the original normalises over whatever points it is evaluated at, so its
//! field drifts from one iteration to the next).

use std::sync::Arc;

use glam::DVec2;

use crate::distance::Distance;
use crate::expr::Expression;

pub(crate) mod compiled;
pub(crate) mod corner;
pub mod estimate;
pub(crate) mod feature;
mod geometric;
pub mod objects;

pub use estimate::{Estimate, SizeFidelity, SizeWarning, achieved, estimate};
pub use geometric::{GeometricSize, squared_edt};
pub use objects::{LocalSizes, SizeObject, SizeObjects, Target};

/// A size function: relative desired edge length at a point (positive, finite).
pub trait SizeField: Send + Sync {
    /// The relative size at `p`.
    fn size(&self, p: DVec2) -> f64;

    /// The relative size at every point of `ps`, into `out` (resized to `ps.len()`): bit for
    /// bit [`SizeField::size`] point by point. Typed expressions ([`ExprSize`]) evaluate a
    /// batch at a time.
    fn size_many(&self, ps: &[DVec2], out: &mut Vec<f64>) {
        out.clear();
        out.extend(ps.iter().map(|&p| self.size(p)));
    }

    /// The relative size that stands for the scene's h0, when the field knows it (size
    /// objects: 1, their lengths are absolute); `None` (the default): the smallest value over
    /// the domain, as the mesher normalises it. Used by [`estimate()`] and [`achieved()`].
    fn reference(&self) -> Option<f64> {
        None
    }

    /// For the mesher's own size graded towards sharp corners: the size it grades, the h0 it
    /// was asked for and the graded h0 (so that `Mesher::new` grades a coarser level anew
    /// and does not grade twice); `None` for every other field.
    #[doc(hidden)]
    fn sharp_corner_grading(&self) -> Option<(&SizeFunction, f64, f64)> {
        None
    }
}

/// A closure `Fn(DVec2) -> f64` as a size function.
pub struct FnSize<F>(pub F);

impl<F: Fn(DVec2) -> f64 + Send + Sync> SizeField for FnSize<F> {
    fn size(&self, p: DVec2) -> f64 {
        (self.0)(p)
    }
}

/// How the geometry-based size function is evaluated at the mesh's edge midpoints.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub enum SizeEval {
    /// Bilinear interpolation of the field sampled on the `h0/2` grid (nanoseconds a point).
    #[default]
    Grid,
    /// Exact evaluation: `d(x)` and a k-d tree nearest medial-axis point search at every query.
    KdTree,
}

/// Which size function a scene uses.
#[derive(Clone)]
pub enum SizeFunction {
    /// `h = 1` everywhere.
    Uniform,
    /// The geometry-based function (7.1).
    Geometric {
        /// α > 0: the ratio of edge lengths between thick and thin regions grows as α shrinks.
        alpha: f64,
    },
    /// Any size field.
    Custom(Arc<dyn SizeField>),
}

impl std::fmt::Debug for SizeFunction {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SizeFunction::Uniform => write!(f, "Uniform"),
            SizeFunction::Geometric { alpha } => write!(f, "Geometric {{ alpha: {alpha} }}"),
            SizeFunction::Custom(_) => write!(f, "Custom(..)"),
        }
    }
}

impl SizeFunction {
    /// A closure as a custom size function.
    pub fn from_fn<F: Fn(DVec2) -> f64 + Send + Sync + 'static>(f: F) -> Self {
        SizeFunction::Custom(Arc::new(FnSize(f)))
    }
}

/// A size expression `h(x, y)` bound to the domain whose `d` it may use.
pub struct ExprSize {
    expr: Expression,
    domain: Arc<dyn Distance>,
}

impl ExprSize {
    /// Binds `expr` to `domain` (its spatial index, when it has one: the same values).
    pub fn new(expr: Expression, domain: Arc<dyn Distance>) -> Self {
        let domain = domain.accelerated().unwrap_or(domain);
        Self { expr, domain }
    }
    /// The expression.
    pub fn expression(&self) -> &Expression {
        &self.expr
    }
}

impl SizeField for ExprSize {
    fn size(&self, p: DVec2) -> f64 {
        self.expr.eval(p, Some(&*self.domain))
    }
    fn size_many(&self, ps: &[DVec2], out: &mut Vec<f64>) {
        self.expr.eval_many(ps, out, Some(&*self.domain));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bbox::BBox;
    use crate::geometry::Shape;

    #[test]
    fn batched_expression_sizes_have_the_bits_of_point_by_point() {
        let g: Arc<dyn Distance> = Arc::new(crate::examples::shape("hook").unwrap());
        let e = Expression::size("0.2 + abs(d)^1.5 + 0.1*sin(3*x)*cos(2*y)").unwrap();
        let s = ExprSize::new(e, g);
        let ps: Vec<DVec2> = (0..1000)
            .map(|i| {
                let t = i as f64;
                DVec2::new(
                    (t * 0.618_034).fract() * 2.4 - 1.2,
                    (t * 0.414_214).fract() * 2.4 - 1.2,
                )
            })
            .collect();
        let mut out = Vec::new();
        s.size_many(&ps, &mut out);
        assert_eq!(out.len(), ps.len());
        for (&p, &h) in ps.iter().zip(&out) {
            assert_eq!(h.to_bits(), s.size(p).to_bits(), "{p:?}");
        }
        assert!(out.iter().any(|&h| h > 0.3) && out.iter().any(|&h| h < 0.3));
    }

    #[test]
    fn medial_axis_of_a_disc_is_near_its_centre() {
        let g: Arc<dyn Distance> = Arc::new(Shape::circle([0.0, 0.0], 1.0));
        let s = GeometricSize::new(
            g,
            BBox::new([-1.0, -1.0], [1.0, 1.0]),
            0.1,
            0.4,
            0.99,
            &[],
            SizeEval::Grid,
        )
        .unwrap();
        assert!(!s.medial_axis().is_empty());
        // Central differences blur the cone's apex over a few grid spacings (0.05 here).
        assert!(
            s.medial_axis().iter().all(|p| p.length() < 0.25),
            "{:?}",
            s.medial_axis()
        );
        let g: Arc<dyn Distance> = Arc::new(Shape::circle([0.0, 0.0], 1.0));
        let strict = GeometricSize::new(
            g,
            BBox::new([-1.0, -1.0], [1.0, 1.0]),
            0.1,
            0.4,
            0.9,
            &[],
            SizeEval::Grid,
        )
        .unwrap();
        assert!(strict.medial_axis().len() < s.medial_axis().len());
        assert!(strict.medial_axis().iter().all(|p| p.length() < 0.15));
        // At the centre |d| = max|d| and d_MA = 0; at the boundary d = 0 and d_MA ~ max d_MA:
        // both give h ~ alpha + 1; in between h is smaller.
        assert!((s.size(DVec2::ZERO) - 1.4).abs() < 0.05);
        assert!((s.size(DVec2::new(0.999, 0.0)) - 1.4).abs() < 0.05);
        assert!(s.size(DVec2::new(0.5, 0.0)) < 1.35);
    }

    #[test]
    fn distance_transform_matches_brute_force() {
        let (nx, ny) = (37, 23);
        let mask: Vec<bool> = (0..nx * ny)
            .map(|k| (k * 7919) % 97 == 3 || k == 5)
            .collect();
        let edt = squared_edt(&mask, nx, ny);
        for j in 0..ny {
            for i in 0..nx {
                let brute = (0..nx * ny)
                    .filter(|&k| mask[k])
                    .map(|k| {
                        let (a, b) = ((k % nx) as f64 - i as f64, (k / nx) as f64 - j as f64);
                        a * a + b * b
                    })
                    .fold(f64::INFINITY, f64::min);
                assert_eq!(edt[j * nx + i], brute, "at ({i}, {j})");
            }
        }
        assert!(
            squared_edt(&[false; 6], 3, 2)
                .iter()
                .all(|v| v.is_infinite())
        );
    }

    #[test]
    fn grid_distance_to_medial_axis_equals_the_kd_tree_at_grid_points() {
        let g: Arc<dyn Distance> = Arc::new(crate::examples::shape("hook").unwrap());
        let bb = BBox::new([-1.0, 0.0], [1.0, 1.0]);
        let fixed = [DVec2::new(-1.0, 0.0), DVec2::new(0.15, 0.0)];
        let a = GeometricSize::new(g.clone(), bb, 0.05, 0.4, 0.99, &fixed, SizeEval::Grid).unwrap();
        let b = GeometricSize::new(g, bb, 0.05, 0.4, 0.99, &fixed, SizeEval::KdTree).unwrap();
        for j in 0..a.ny {
            for i in 0..a.nx {
                let p = a.origin + DVec2::new(i as f64, j as f64) / a.inv_spacing;
                assert!((a.size(p) - b.size(p)).abs() < 1e-9, "{p:?}");
            }
        }
    }

    #[test]
    fn grid_and_kd_tree_agree() {
        let g: Arc<dyn Distance> = Arc::new(Shape::rectangle(-1.0, 1.0, -0.5, 0.5));
        let bb = BBox::new([-1.0, -0.5], [1.0, 0.5]);
        let a = GeometricSize::new(g.clone(), bb, 0.05, 0.3, 0.99, &[], SizeEval::Grid).unwrap();
        let b = GeometricSize::new(g, bb, 0.05, 0.3, 0.99, &[], SizeEval::KdTree).unwrap();
        for i in 0..50 {
            let p = DVec2::new(-0.95 + 0.038 * i as f64, 0.3 * (i as f64 * 0.7).sin());
            assert!(
                (a.size(p) - b.size(p)).abs() < 0.06,
                "{p:?}: {} vs {}",
                a.size(p),
                b.size(p)
            );
        }
    }
}
