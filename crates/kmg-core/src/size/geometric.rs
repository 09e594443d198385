//! The geometry-based size function of Section 7 ([`GeometricSize`]): the medial axis found on
//! the `h0/2` grid by a squared Euclidean distance transform ([`squared_edt`]), the fixed
//! field, and its evaluation by grid interpolation or a k-d tree.

use std::sync::Arc;

use glam::DVec2;

use super::{SizeEval, SizeField};
use crate::bbox::BBox;
use crate::distance::Distance;
use crate::error::MeshError;
use crate::kdtree::KdTree;

/// The geometry-based size function of Section 7, compiled for one geometry, bbox and h0.
pub struct GeometricSize {
    /// α of (7.1).
    alpha: f64,
    /// Grid origin, spacing and dimensions.
    pub(super) origin: DVec2,
    pub(super) inv_spacing: f64,
    pub(super) nx: usize,
    pub(super) ny: usize,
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
