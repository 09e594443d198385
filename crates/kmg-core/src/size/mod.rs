//! Element size functions `h(p)`: uniform, any closure, and the geometry-based function of
//! Section 7 built on an approximate medial axis.
//!
//! The geometry-based function is computed once, when the mesher starts, as a fixed field:
//! `h(x) = α + |d(x)| / max|d| + d_MA(x) / max d_MA`, both maxima taken over the grid points
//! inside the domain (the original normalises over whatever points it is evaluated at, so its
//! field drifts from one iteration to the next).

use std::sync::Arc;

use glam::DVec2;

use crate::bbox::BBox;
use crate::distance::Distance;
use crate::error::MeshError;
use crate::expr::Expression;
use crate::kdtree::KdTree;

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

/// The geometry-based size function of Section 7, compiled for one geometry, bbox and h0.
pub struct GeometricSize {
    /// α of (7.1).
    alpha: f64,
    /// Grid origin, spacing and dimensions.
    origin: DVec2,
    inv_spacing: f64,
    nx: usize,
    ny: usize,
    max_x: f64,
    max_y: f64,
    last_cell_x: usize,
    last_cell_y: usize,
    /// `|d|/max|d| + d_MA/max d_MA` at each grid point (row-major, x fastest).
    base: Vec<f64>,
    /// The approximate medial axis points.
    medial_axis: Vec<DVec2>,
    /// Nearest medial-axis point search (built for `SizeEval::KdTree` only).
    tree: KdTree,
    geometry: Arc<dyn Distance>,
    d_max: f64,
    dma_max: f64,
    eval: SizeEval,
}

impl GeometricSize {
    /// Builds the field: grid of spacing `h0/2` over `bbox`, `∇d` by central differences
    /// (one-sided at the border, like MATLAB's `gradient`), medial axis points where
    /// `|∇d| < threshold` and `d <= 0`, plus the fixed points.
    pub fn new(
        geometry: Arc<dyn Distance>,
        bbox: BBox,
        h0: f64,
        alpha: f64,
        threshold: f64,
        fixed: &[DVec2],
        eval: SizeEval,
    ) -> Result<Self, MeshError> {
        let spacing = h0 / 2.0;
        let size = bbox.size();
        const LIMIT: u64 = 40_000_000;
        let (nx, ny) = crate::geometry_grid::grid_points(
            "size function grid (h0/2)",
            [size.x, size.y],
            spacing,
            spacing,
            LIMIT,
        )?;
        // Points, distances, flags and the field: about 48 bytes a point.
        crate::limits::check_memory(
            "the geometry-based size function's grid",
            (nx * ny) as f64 * 48.0,
        )?;
        let origin = DVec2::new(bbox.min[0], bbox.min[1]);
        let mut pts = crate::limits::try_vec("the size function grid", nx * ny)?;
        for j in 0..ny {
            for i in 0..nx {
                pts.push(origin + DVec2::new(i as f64, j as f64) * spacing);
            }
        }
        let mut d = Vec::new();
        geometry.distance_many(&pts, &mut d);
        if let Some(k) = d.iter().position(|x| !x.is_finite()) {
            return Err(MeshError::BadDistance {
                value: d[k],
                x: pts[k].x,
                y: pts[k].y,
            });
        }
        let idx = |i: usize, j: usize| j * nx + i;
        let mut medial_axis = Vec::new();
        let mut medial_axis_flags = vec![false; pts.len()];
        for j in 0..ny {
            for i in 0..nx {
                let k = idx(i, j);
                if d[k] > 0.0 {
                    continue;
                }
                let gx = if nx < 2 {
                    0.0
                } else if i == 0 {
                    (d[idx(1, j)] - d[k]) / spacing
                } else if i == nx - 1 {
                    (d[k] - d[idx(i - 1, j)]) / spacing
                } else {
                    (d[idx(i + 1, j)] - d[idx(i - 1, j)]) / (2.0 * spacing)
                };
                let gy = if ny < 2 {
                    0.0
                } else if j == 0 {
                    (d[idx(i, 1)] - d[k]) / spacing
                } else if j == ny - 1 {
                    (d[k] - d[idx(i, j - 1)]) / spacing
                } else {
                    (d[idx(i, j + 1)] - d[idx(i, j - 1)]) / (2.0 * spacing)
                };
                if (gx * gx + gy * gy).sqrt() < threshold {
                    medial_axis.push(pts[k]);
                    medial_axis_flags[k] = true;
                }
            }
        }
        let mut is_ma = vec![false; pts.len()];
        for j in 0..ny {
            for i in 0..nx {
                let k = idx(i, j);
                is_ma[k] = medial_axis_flags[k];
            }
        }
        medial_axis.extend_from_slice(fixed);
        let tree = if eval == SizeEval::KdTree {
            KdTree::new(&medial_axis)
        } else {
            KdTree::new(&[])
        };
        // d_MA on the grid: an exact Euclidean distance transform to the medial-axis grid
        // points (O(n)), then the fixed points (off the grid) by direct comparison.
        let mut dma2 = squared_edt(&is_ma, nx, ny);
        for (k, v) in dma2.iter_mut().enumerate() {
            *v *= spacing * spacing;
            for &f in fixed {
                *v = v.min((pts[k] - f).length_squared());
            }
        }
        let dma: Vec<f64> = dma2
            .iter()
            .map(|&v| if v.is_finite() { v.sqrt() } else { 0.0 })
            .collect();
        let mut d_max = 0.0f64;
        let mut dma_max = 0.0f64;
        for k in 0..pts.len() {
            if d[k] <= 0.0 {
                d_max = d_max.max(d[k].abs());
                dma_max = dma_max.max(dma[k]);
            }
        }
        let d_max = if d_max > 0.0 { d_max } else { 1.0 };
        let dma_max = if dma_max > 0.0 { dma_max } else { 1.0 };
        let base = d
            .iter()
            .zip(&dma)
            .map(|(&dk, &m)| dk.abs() / d_max + m / dma_max)
            .collect();
        Ok(Self {
            alpha,
            origin,
            inv_spacing: 1.0 / spacing,
            nx,
            ny,
            max_x: (nx - 1) as f64,
            max_y: (ny - 1) as f64,
            last_cell_x: nx.saturating_sub(2),
            last_cell_y: ny.saturating_sub(2),
            base,
            medial_axis,
            tree,
            geometry,
            d_max,
            dma_max,
            eval,
        })
    }

    /// The approximate medial axis points (grid points, then the fixed points).
    pub fn medial_axis(&self) -> &[DVec2] {
        &self.medial_axis
    }

    /// α of (7.1).
    pub fn alpha(&self) -> f64 {
        self.alpha
    }

    /// Changes α; the field changes at once (no recomputation needed).
    pub fn set_alpha(&mut self, alpha: f64) {
        self.alpha = alpha;
    }

    #[inline]
    fn grid_base(&self, p: DVec2) -> f64 {
        let q = (p - self.origin) * self.inv_spacing;
        let fx = q.x.clamp(0.0, self.max_x);
        let fy = q.y.clamp(0.0, self.max_y);
        // i32 conversions are single instructions on x86-64 (usize ones are not).
        let i = (fx as i32).min(self.last_cell_x as i32);
        let j = (fy as i32).min(self.last_cell_y as i32);
        let (tx, ty) = (fx - f64::from(i), fy - f64::from(j));
        let k = j as usize * self.nx + i as usize;
        let (dx, dy) = (
            usize::from(self.nx > 1),
            if self.ny > 1 { self.nx } else { 0 },
        );
        let b = &self.base;
        let b0 = b[k] * (1.0 - tx) + b[k + dx] * tx;
        let b1 = b[k + dy] * (1.0 - tx) + b[k + dy + dx] * tx;
        b0 * (1.0 - ty) + b1 * ty
    }

    fn exact_base(&self, p: DVec2) -> f64 {
        let d = self.geometry.distance(p).abs();
        let mut m2 = self.tree.nearest(p).map_or(f64::INFINITY, |(_, d2)| d2);
        if self.tree.is_empty() {
            m2 = 0.0;
        }
        let m = m2.sqrt();
        d / self.d_max + m / self.dma_max
    }
}

/// Exact squared Euclidean distance transform (Felzenszwalb–Huttenlocher), in grid units², of
/// the `nx × ny` row-major mask: 0 at set cells, the squared distance to the nearest set cell
/// elsewhere (infinity when no cell is set).
pub fn squared_edt(mask: &[bool], nx: usize, ny: usize) -> Vec<f64> {
    let mut g: Vec<f64> = mask
        .iter()
        .map(|&m| if m { 0.0 } else { f64::INFINITY })
        .collect();
    let mut f = Vec::new();
    let mut out = Vec::new();
    for j in 0..ny {
        f.clear();
        f.extend_from_slice(&g[j * nx..(j + 1) * nx]);
        edt_1d(&f, &mut out);
        g[j * nx..(j + 1) * nx].copy_from_slice(&out);
    }
    for i in 0..nx {
        f.clear();
        f.extend((0..ny).map(|j| g[j * nx + i]));
        edt_1d(&f, &mut out);
        for j in 0..ny {
            g[j * nx + i] = out[j];
        }
    }
    g
}

/// One-dimensional squared distance transform of the sampled function `f` (lower envelope
/// of parabolas).
fn edt_1d(f: &[f64], out: &mut Vec<f64>) {
    let n = f.len();
    out.clear();
    out.resize(n, f64::INFINITY);
    let mut v = vec![0usize; n];
    let mut z = vec![0.0f64; n + 1];
    let mut k: usize = 0;
    let Some(first) = f.iter().position(|x| x.is_finite()) else {
        return;
    };
    v[0] = first;
    z[0] = f64::NEG_INFINITY;
    z[1] = f64::INFINITY;
    for q in first + 1..n {
        if !f[q].is_finite() {
            continue;
        }
        loop {
            let p = v[k];
            let s =
                ((f[q] + (q * q) as f64) - (f[p] + (p * p) as f64)) / (2.0 * (q as f64 - p as f64));
            if s <= z[k] && k > 0 {
                k -= 1;
                continue;
            }
            if s <= z[k] {
                // k == 0 and the new parabola wins everywhere.
                v[0] = q;
                z[0] = f64::NEG_INFINITY;
                z[1] = f64::INFINITY;
                break;
            }
            k += 1;
            v[k] = q;
            z[k] = s;
            z[k + 1] = f64::INFINITY;
            break;
        }
    }
    let mut k = 0;
    for (q, o) in out.iter_mut().enumerate() {
        while z[k + 1] < q as f64 {
            k += 1;
        }
        let p = v[k];
        let dq = q as f64 - p as f64;
        *o = dq * dq + f[p];
    }
}

impl GeometricSize {
    /// The field at `p` with `alpha` in place of its own α: bit for bit [`SizeField::size`]
    /// when `alpha` is [`GeometricSize::alpha`]. The mesher's levels share one compiled field
    /// and keep α beside it (a live α edit changes no shared state).
    #[inline]
    pub fn size_at_alpha(&self, p: DVec2, alpha: f64) -> f64 {
        let base = match self.eval {
            SizeEval::Grid => self.grid_base(p),
            SizeEval::KdTree => self.exact_base(p),
        };
        // Sizes are relative: beyond 2^60, α + base rounds to α (base ≤ 2) and 1/h² would
        // underflow; (α + base)/α is the same field, at unit scale.
        if alpha > HUGE_ALPHA {
            1.0 + base / alpha
        } else {
            alpha + base
        }
    }
}

impl SizeField for GeometricSize {
    #[inline]
    fn size(&self, p: DVec2) -> f64 {
        self.size_at_alpha(p, self.alpha)
    }
}

/// Above this α the geometry-based size is evaluated relative to α.
const HUGE_ALPHA: f64 = 1.152_921_504_606_847e18; // 2^60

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
