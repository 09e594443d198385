//! Step 0: the scene checked, the size function compiled, the hexagonal grid, the rejection
//! method with PCG-64 and the fixed points; or the multilevel start (a mesh at `2·h0`, its
//! nodes plus its edge midpoints).

use std::sync::Arc;

use glam::DVec2;
use rand_core::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;

use super::forces::BarData;
use super::nodes::Nodes;
use super::topology::Topology;
use super::{Mesher, Retri, RunStats, Scene, State};
use crate::error::MeshError;
use crate::size::{GeometricSize, SizeField, SizeFunction};

/// The compiled size function.
pub(super) enum Size {
    Uniform,
    Geometric(Box<GeometricSize>),
    Custom(Arc<dyn SizeField>),
}

impl Size {
    #[inline]
    pub(super) fn at(&self, p: DVec2) -> f64 {
        match self {
            Size::Uniform => 1.0,
            Size::Geometric(g) => g.size(p),
            Size::Custom(f) => f.size(p),
        }
    }
}

/// Upper bound on the number of points of the initial grid.
const MAX_GRID_POINTS: u64 = 60_000_000;

impl Mesher {
    /// Checks the scene and performs Step 0: the hexagonal grid, the rejection method and the
    /// fixed points. No triangulation yet: the first [`Mesher::step`] does it.
    pub fn new(scene: Scene) -> Result<Self, MeshError> {
        let h0 = scene.h0;
        if !(h0.is_finite() && h0 > 0.0) {
            return Err(MeshError::BadH0(h0));
        }
        let bb = scene.bbox;
        let corners_ok = bb.min.iter().chain(&bb.max).all(|x| x.is_finite());
        if !corners_ok || bb.min[0] >= bb.max[0] || bb.min[1] >= bb.max[1] {
            return Err(MeshError::BadBBox {
                min: bb.min,
                max: bb.max,
            });
        }
        scene.params.check()?;
        let size = bb.size();
        let nx = (size.x / h0 + 1e-9).floor() as u64 + 1;
        let ny = (size.y / (h0 * 3f64.sqrt() / 2.0) + 1e-9).floor() as u64 + 1;
        if nx.saturating_mul(ny) > MAX_GRID_POINTS {
            return Err(MeshError::TooManyPoints {
                h0,
                points: nx.saturating_mul(ny),
                limit: MAX_GRID_POINTS,
            });
        }
        let geps = 0.001 * h0;
        let deps = f64::EPSILON.sqrt() * h0;
        let geometry = scene.geometry.clone();
        for (index, &f) in scene.fixed.iter().enumerate() {
            let d = geometry.distance(f);
            if !f.is_finite() || !(d <= geps) {
                return Err(MeshError::FixedPointOutside {
                    index,
                    x: f.x,
                    y: f.y,
                    d,
                });
            }
        }
        let compiled = match &scene.size {
            SizeFunction::Uniform => Size::Uniform,
            SizeFunction::Geometric { alpha } => {
                if !(alpha.is_finite() && *alpha > 0.0) {
                    return Err(MeshError::BadParameter {
                        name: "alpha",
                        value: *alpha,
                        why: "must be > 0",
                    });
                }
                Size::Geometric(Box::new(GeometricSize::new(
                    geometry.clone(),
                    bb,
                    h0,
                    *alpha,
                    scene.params.ma_threshold,
                    &scene.fixed,
                    scene.params.size_eval,
                )?))
            }
            SizeFunction::Custom(f) => Size::Custom(f.clone()),
        };
        // Step 0: the hexagonal grid.
        let dy = h0 * 3f64.sqrt() / 2.0;
        let mut grid = Vec::new();
        for j in 0..ny {
            let shift = if j % 2 == 1 { h0 / 2.0 } else { 0.0 };
            for i in 0..nx {
                grid.push(DVec2::new(
                    bb.min[0] + i as f64 * h0 + shift,
                    bb.min[1] + j as f64 * dy,
                ));
            }
        }
        let mut d = Vec::new();
        geometry.distance_many(&grid, &mut d);
        if let Some(k) = d.iter().position(|x| x.is_nan()) {
            return Err(MeshError::BadDistance {
                value: d[k],
                x: grid[k].x,
                y: grid[k].y,
            });
        }
        let inside: Vec<DVec2> = grid
            .iter()
            .zip(&d)
            .filter(|(_, d)| **d < geps)
            .map(|(p, _)| *p)
            .collect();
        if !inside.iter().any(|&p| geometry.distance(p) < 0.0) {
            return Err(MeshError::EmptyDomain { h0 });
        }
        let mut r0 = Vec::with_capacity(inside.len());
        for &p in &inside {
            let h = compiled.at(p);
            if !(h.is_finite() && h > 0.0) {
                return Err(MeshError::BadSize {
                    value: h,
                    x: p.x,
                    y: p.y,
                });
            }
            r0.push(1.0 / (h * h));
        }
        let r_max = r0.iter().copied().fold(0.0, f64::max);
        let mut rng = Pcg64Mcg::seed_from_u64(scene.params.seed);
        let mut p: Vec<DVec2> = scene.fixed.clone();
        let mut coarse_stats = None;
        // De-duplicate the fixed points themselves (within geps), keeping the first.
        let mut n_fixed = 0;
        let mut fixed_unique: Vec<DVec2> = Vec::new();
        for &f in &p {
            if fixed_unique.iter().all(|&g| (g - f).length() > geps) {
                fixed_unique.push(f);
            }
            n_fixed += 1;
        }
        if fixed_unique.len() != n_fixed {
            return Err(MeshError::BadParameter {
                name: "fixed points",
                value: (n_fixed - fixed_unique.len()) as f64,
                why: "two fixed points coincide (closer than 0.001·h0)",
            });
        }
        p.truncate(n_fixed);
        if scene.params.coarse_levels > 0 {
            // A better start: mesh at 2·h0, then put a node at every edge midpoint (boundary
            // midpoints projected onto the boundary), as one regular refinement would.
            let mut coarse = scene.clone();
            coarse.h0 = 2.0 * h0;
            coarse.params.coarse_levels -= 1;
            let mut m = Mesher::new(coarse)?;
            while !m.step()?.is_final() {}
            let mut st = m.stats.clone();
            st.iterations += st.coarse_iterations;
            coarse_stats = Some(st);
            p.extend_from_slice(&m.nodes.p[m.nodes.n_fixed..]);
            let tol = 1000.0 * deps;
            for (ti, (t, nb)) in m.topo.t.iter().zip(&m.topo.nbr).enumerate() {
                for k in 0..3 {
                    if nb[k] == u32::MAX || (nb[k] as usize) > ti {
                        let mid =
                            (m.nodes.p[t[k] as usize] + m.nodes.p[t[(k + 1) % 3] as usize]) * 0.5;
                        p.push(if nb[k] == u32::MAX {
                            m.project(mid, tol, 20)
                        } else {
                            mid
                        });
                    }
                }
            }
            // Coarse nodes that are in no triangle are not kept.
            let mut used = vec![false; m.nodes.p.len()];
            for t in &m.topo.t {
                for &v in t {
                    used[v as usize] = true;
                }
            }
            let keep: Vec<bool> = (0..p.len())
                .map(|i| i < n_fixed || i >= m.nodes.p.len() || used[i])
                .collect();
            let mut i = 0;
            p.retain(|_| {
                i += 1;
                keep[i - 1]
            });
        } else {
            for (q, r) in inside.iter().zip(&r0) {
                let u = uniform(&mut rng);
                if u < r / r_max && scene.fixed.iter().all(|&f| (f - *q).length() > geps) {
                    p.push(*q);
                }
            }
        }
        Ok(Self {
            size: compiled,
            geps,
            deps,
            nodes: Nodes::new(p, n_fixed),
            topo: Topology::default(),
            bar: BarData::default(),
            need_retri: Retri::Full,
            grid_inside: inside,
            resize_to: None,
            resize_rounds: 0,
            flips_since_full: 0,
            state: State::Running,
            stats: RunStats {
                coarse_iterations: coarse_stats.map_or(0, |s| s.iterations),
                ..RunStats::default()
            },
            split_base: 0,
            last_tolp: f64::INFINITY,
            last_event: None,
            scene,
        })
    }
}

/// A uniform number in `[0, 1)` from the top 53 bits of a 64-bit draw (portable).
fn uniform(rng: &mut Pcg64Mcg) -> f64 {
    (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}
