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
use super::{
    MULTILEVEL_COARSEST, MULTILEVEL_SMALLEST, Mesher, Retri, RunStats, Scene, Schedule, State,
    StepEvent,
};
use crate::error::MeshError;
use crate::geometry_grid::hex_grid_inside;
use crate::size::compiled::Size;
use crate::size::feature::FeatureSize;
use crate::size::{SizeField, SizeFunction};

impl Mesher {
    /// Checks the scene and performs Step 0: the hexagonal grid, the rejection method and the
    /// fixed points. No triangulation yet: the first [`Mesher::step`] does it.
    pub fn new(mut scene: Scene) -> Result<Self, MeshError> {
        // Large geometries get a spatial index (same bits, log-time evaluation).
        if let Some(g) = scene.geometry.accelerated() {
            scene.geometry = g;
        }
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
        // A hole or island smaller than h0 would vanish: refine near it (uniform size), or
        // say which part it is.
        let small = scene.geometry.small_features(h0);
        if let Some((name, c, r)) = small.first() {
            let lost = || MeshError::FeatureLost {
                name: name.clone(),
                x: c.x,
                y: c.y,
                size: 2.0 * r,
                h0,
            };
            let base: Option<Arc<dyn SizeField>> = match &scene.size {
                SizeFunction::Uniform => None,
                SizeFunction::Custom(f) => Some(f.clone()),
                SizeFunction::Geometric { .. } => return Err(lost()),
            };
            // The size function's smallest value in the domain, sampled on a 64 × 64 grid
            // (an overestimate only makes the far edges finer than asked).
            let base_min = match &base {
                None => 1.0,
                Some(f) => {
                    let (w, hgt) = (bb.max[0] - bb.min[0], bb.max[1] - bb.min[1]);
                    let mut m = f64::INFINITY;
                    for j in 0..64 {
                        for i in 0..64 {
                            let p = DVec2::new(
                                bb.min[0] + w * (i as f64 + 0.5) / 64.0,
                                bb.min[1] + hgt * (j as f64 + 0.5) / 64.0,
                            );
                            if scene.geometry.distance(p) < 0.0 {
                                m = m.min(f.size(p));
                            }
                        }
                    }
                    m
                }
            };
            if !(base_min.is_finite() && base_min > 0.0) {
                return Err(lost());
            }
            let fine = small.iter().map(|f| 0.75 * f.2).fold(h0, f64::min);
            let features: Vec<(DVec2, f64)> = small.iter().map(|f| (f.1, f.2)).collect();
            let mut refined = scene.clone();
            refined.h0 = fine;
            refined.size = SizeFunction::Custom(Arc::new(FeatureSize {
                coarse: h0 / fine,
                fine,
                features,
                base,
                base_min,
            }));
            return Mesher::new(refined);
        }
        // Fixed corners sharper than q_min allows (`corner_bound`): meshed graded towards them.
        let sharp_corners = super::corner_bound::sharp_corners(
            &*scene.geometry,
            &scene.fixed,
            bb,
            scene.params.q_min,
        );
        if let Some(graded) = super::corner_bound::graded_scene(&scene, &sharp_corners)? {
            return Mesher::new(graded);
        }
        Mesher::level_of(scene, sharp_corners, None)
    }

    /// Step 0 of one level of a checked scene (its small features refined and its sharp
    /// corners graded by [`Mesher::new`]): the size function compiled, unless `shared` gives
    /// the finest level's (a coarse level of [`Schedule::Multilevel`]: the same relative
    /// field, the index, features and corners of the finest, and no progress reported), the
    /// grid, the rejection or the coarser levels.
    fn level_of(
        scene: Scene,
        sharp_corners: Vec<super::SharpCorner>,
        shared: Option<Size>,
    ) -> Result<Self, MeshError> {
        let h0 = scene.h0;
        let bb = scene.bbox;
        // Progress and cancellation: once, by the finest level.
        let check = |phase| {
            if shared.is_none() {
                super::cancel::check(phase)
            } else {
                Ok(())
            }
        };
        let (nx, ny) = crate::geometry_grid::start_grid_size(bb, h0)?;
        let grid_len = nx * ny;
        // The start grid with its distances (48 bytes a point), and the nodes, triangles,
        // bars and incidence of a mesh on at most that many nodes (about 200 bytes a node);
        // the geometry-based size adds its own grid at h0/2 (checked there).
        crate::limits::check_memory("the mesh at this h0", grid_len as f64 * 250.0)?;
        let geps = 0.001 * h0;
        let deps = f64::EPSILON.sqrt() * h0;
        let geometry = scene.geometry.clone();
        let mut fixed_d = Vec::with_capacity(scene.fixed.len());
        geometry.distance_many(&scene.fixed, &mut fixed_d);
        for (index, (&f, &d)) in scene.fixed.iter().zip(&fixed_d).enumerate() {
            if !f.is_finite() || !(d <= geps) {
                return Err(MeshError::FixedPointOutside {
                    index,
                    x: f.x,
                    y: f.y,
                    d,
                });
            }
        }
        check(super::cancel::Phase::SizeFunction)?;
        let mut compiled = match &shared {
            Some(size) => size.clone(),
            None => Size::compile(
                &scene.size,
                &geometry,
                bb,
                h0,
                scene.params.ma_threshold,
                scene.params.size_eval,
                &scene.fixed,
            )?,
        };
        // Step 0: the hexagonal grid. A level of a multilevel start needs it only where it
        // draws Step 0's random nodes (the coarsest); the finest level counts its nodes on
        // the grid at 4·h0 (a sixteenth of the points; the count only sets the number of
        // levels) and an intermediate level none. Their grids at h0 follow on demand.
        check(super::cancel::Phase::Grid)?;
        let intermediate = shared.is_some() && scene.params.coarse_levels > 0;
        let estimate = scene.params.schedule == Schedule::Multilevel
            && shared.is_none()
            && sharp_corners.is_empty();
        let mut factor = 1.0;
        let mut inside = Vec::new();
        if estimate {
            let h = 4.0 * h0;
            let sparse = crate::geometry_grid::start_grid_size(bb, h)
                .and_then(|(cx, cy)| hex_grid_inside(&*geometry, bb, h, cx, cy, geps));
            if let Ok(g) = sparse
                && g.len() >= 1000
            {
                inside = g;
                factor = 16.0;
            }
        }
        if factor == 1.0 && !intermediate {
            inside = hex_grid_inside(&*geometry, bb, h0, nx, ny, geps)?;
        }
        check(super::cancel::Phase::Sizes)?;
        let hs = start_sizes(&mut compiled, &inside)?;
        let mut r0 = Vec::with_capacity(inside.len());
        for &h in &hs {
            r0.push(1.0 / (h * h));
        }
        let r_max = r0.iter().copied().fold(0.0, f64::max);
        let mut rng = Pcg64Mcg::seed_from_u64(scene.params.seed);
        let mut p: Vec<DVec2> = scene.fixed.clone();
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
        check(super::cancel::Phase::Rejection)?;
        let levels = match scene.params.schedule {
            // Regions: one level (the chains are at the finest level's spacing).
            _ if scene.regions.is_some() => 0,
            Schedule::Paper => scene.params.coarse_levels,
            // A coarser level cannot carry the graded strips of sharp corners.
            Schedule::Multilevel if !sharp_corners.is_empty() => 0,
            Schedule::Multilevel => {
                // Step 0's expected node count, divided by 4 per level down to the coarsest.
                let mut expected =
                    n_fixed as f64 + factor * r0.iter().map(|r| r / r_max).sum::<f64>();
                let mut k = 0;
                while expected > 4.0 * MULTILEVEL_COARSEST && k < 10 {
                    expected /= 4.0;
                    k += 1;
                }
                // A small mesh (600–2 400 nodes) still starts from one coarse level.
                if k == 0 && expected > 4.0 * MULTILEVEL_SMALLEST {
                    k = 1;
                }
                k
            }
        };
        // A multilevel start: the level at 2·h0 first (itself multilevel when more levels
        // are asked for), smoothed by the next steps; this level starts from its nodes and
        // edge midpoints (`refine_level`).
        let coarse = if levels > 0 {
            let mut coarse = scene.clone();
            coarse.h0 = 2.0 * h0;
            coarse.params.coarse_levels = levels - 1;
            if scene.params.schedule == Schedule::Multilevel {
                coarse.params.schedule = Schedule::Paper;
                coarse.params.epsp = scene.params.multilevel_epsp;
                // The finest level guarantees q_min; a coarse level only seeds it, and
                // repairs to a raised q_min there take nodes the finer level needs.
                coarse.params.q_min = coarse.params.q_min.min(COARSE_Q_MIN);
            }
            // Multilevel (and a Paper level below it): the finest level's size shared; the
            // paper's own coarse levels compile theirs (its pinned bits).
            let share = scene.params.schedule == Schedule::Multilevel || shared.is_some();
            Some(Box::new(if share {
                Mesher::level_of(coarse, Vec::new(), Some(compiled.clone()))?
            } else {
                Mesher::new(coarse)?
            }))
        } else {
            if factor != 1.0 || intermediate {
                // Counted on the sparse grid, but Step 0 draws from the grid at h0.
                inside = hex_grid_inside(&*geometry, bb, h0, nx, ny, geps)?;
                let hs = start_sizes(&mut compiled, &inside)?;
                r0 = hs.iter().map(|&h| 1.0 / (h * h)).collect();
                factor = 1.0;
            }
            let r_max = r0.iter().copied().fold(0.0, f64::max);
            rejection(&mut rng, &inside, &r0, r_max, &scene.fixed, geps, &mut p);
            None
        };
        let grid_inside = if factor == 1.0 && !(intermediate && levels > 0) {
            std::sync::OnceLock::from(inside)
        } else {
            std::sync::OnceLock::new()
        };
        let mut m = Self {
            size: compiled,
            geps,
            deps,
            nodes: Nodes::new(p, n_fixed),
            topo: Topology::default(),
            bar: BarData::default(),
            need_retri: Retri::Full,
            local_fixes: scene.params.schedule == Schedule::Multilevel || shared.is_some(),
            grid_inside,
            resize_to: None,
            resize_rounds: 0,
            flips_since_full: 0,
            state: State::Running,
            stats: RunStats {
                coarse_levels: levels,
                sharp_corners,
                ..RunStats::default()
            },
            split_base: 0,
            last_tolp: f64::INFINITY,
            last_event: None,
            polish: None,
            polished: false,
            skip_first_aid: false,
            best: None,
            coarse,
            level: super::Level {
                number: levels + 1,
                of: levels + 1,
                ..super::Level::default()
            },
            budget: super::repair::RepairBudget::default(),
            profile: super::LevelProfile::default(),
            profile_done: Vec::new(),
            scene,
        };
        let cap = match m.scene.params.schedule {
            Schedule::Multilevel => m.scene.params.multilevel_max_iterations,
            Schedule::Paper => 0,
        };
        m.number_levels(levels + 1, cap);
        Ok(m)
    }

    /// Sets the number of levels, and the iteration cap of the levels that start from a
    /// refined coarser one (the coarsest starts from Step 0's random nodes and settles in
    /// full), on this level and every coarser one.
    fn number_levels(&mut self, levels: usize, cap: usize) {
        self.level.of = levels;
        self.level.cap = if self.level.number > 1 { cap } else { 0 };
        if let Some(c) = self.coarse.as_deref_mut() {
            c.number_levels(levels, cap);
        }
    }

    /// The step after the coarse level is over: its nodes plus a node at every edge midpoint
    /// (boundary midpoints projected onto the boundary), as one regular refinement 1 → 4
    /// would give, start this level; they are triangulated at once so that the new level's
    /// mesh is what the caller sees.
    pub(super) fn refine_level(&mut self) -> Result<StepEvent, MeshError> {
        if self.coarse.as_deref().is_some_and(Mesher::too_coarse) {
            // The coarse level is too coarse for a thin part of the domain: this level
            // starts from Step 0 instead (its first iteration is this step).
            self.start_without_coarse_levels()?;
            return self.step_inner();
        }
        let m = self.coarse.take().expect("a coarse level");
        self.profile_done = m.profile();
        let n_fixed = self.scene.fixed.len();
        debug_assert_eq!(m.nodes.n_fixed, n_fixed);
        let mut p: Vec<DVec2> = self.scene.fixed.clone();
        p.extend_from_slice(&m.nodes.p[m.nodes.n_fixed..]);
        let tol = 1000.0 * self.deps;
        // The paper's own coarse levels keep their pinned bits.
        let sagitta = if self.scene.params.schedule == Schedule::Multilevel {
            COARSE_SAGITTA
        } else {
            f64::INFINITY
        };
        // The node at each coarse triangle's edge midpoints (for the 1 → 4 triangulation),
        // and whether a boundary edge got its quarter points too (then spade triangulates).
        let mut mids = vec![[u32::MAX; 3]; m.topo.t.len()];
        let mut quarter = false;
        // The boundary midpoints projected onto the boundary in one batch, then the quarter
        // points of the edges that need them in a second ([`crate::projection::newton_many`]:
        // the same bits as one by one, a callable `fd` called once per Newton iteration).
        let g = &*m.scene.geometry;
        let mut ons: Vec<DVec2> = Vec::new();
        for (t, nb) in m.topo.t.iter().zip(&m.topo.nbr) {
            for k in 0..3 {
                if nb[k] == u32::MAX {
                    let (a, b) = (m.nodes.p[t[k] as usize], m.nodes.p[t[(k + 1) % 3] as usize]);
                    ons.push((a + b) * 0.5);
                }
            }
        }
        crate::projection::newton_many(g, &mut ons, m.deps, tol, 20);
        let mut quarters: Vec<DVec2> = Vec::new();
        let mut e = 0;
        for (t, nb) in m.topo.t.iter().zip(&m.topo.nbr) {
            for k in 0..3 {
                if nb[k] == u32::MAX {
                    let (a, b) = (m.nodes.p[t[k] as usize], m.nodes.p[t[(k + 1) % 3] as usize]);
                    let (mid, on) = ((a + b) * 0.5, ons[e]);
                    e += 1;
                    if (on - mid).length() > sagitta * (b - a).length() {
                        quarters.extend([(a + on) * 0.5, (on + b) * 0.5]);
                    }
                }
            }
        }
        crate::projection::newton_many(g, &mut quarters, m.deps, tol, 20);
        let (mut ons, mut quarters) = (ons.into_iter(), quarters.into_iter());
        for (ti, (t, nb)) in m.topo.t.iter().zip(&m.topo.nbr).enumerate() {
            for k in 0..3 {
                if nb[k] == u32::MAX || (nb[k] as usize) > ti {
                    let (a, b) = (m.nodes.p[t[k] as usize], m.nodes.p[t[(k + 1) % 3] as usize]);
                    let mid = (a + b) * 0.5;
                    mids[ti][k] = p.len() as u32;
                    if nb[k] != u32::MAX {
                        let u = nb[k] as usize;
                        let tu = m.topo.t[u];
                        if let Some(j) =
                            (0..3).find(|&j| tu[j] == t[(k + 1) % 3] && tu[(j + 1) % 3] == t[k])
                        {
                            mids[u][j] = p.len() as u32;
                        }
                        p.push(mid);
                        continue;
                    }
                    let on = ons.next().unwrap_or(mid);
                    p.push(on);
                    // A boundary edge too long for the curve (the coarse level's edges on a
                    // small hole of the geometry-based holes turn by 50°): its quarter points
                    // too, so the halves do not carry the coarse level's sagitta into this
                    // level (and into each 1 → 4 refinement of its mesh).
                    if (on - mid).length() > sagitta * (b - a).length() {
                        quarter = true;
                        p.push(quarters.next().unwrap_or((a + on) * 0.5));
                        p.push(quarters.next().unwrap_or((on + b) * 0.5));
                    }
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
        // The multilevel schedule's levels: the free nodes in the order of a Hilbert curve
        // (neighbours near in memory), and the coarse triangles split 1 → 4 and made
        // Delaunay by edge flips instead of a Delaunay triangulation from scratch. The
        // paper's own coarse levels keep their pinned bits.
        let fast = self.local_fixes;
        let mut index = Vec::new();
        if fast {
            let order = super::nodes::hilbert_order(&p, n_fixed);
            let mut new_of = vec![0u32; p.len()];
            for (k, &o) in order.iter().enumerate() {
                new_of[o as usize] = k as u32;
            }
            p = order.iter().map(|&o| p[o as usize]).collect();
            let mut kept = 0u32;
            index = keep
                .iter()
                .map(|&k| {
                    if k {
                        kept += 1;
                        new_of[kept as usize - 1]
                    } else {
                        u32::MAX
                    }
                })
                .collect();
        }
        // The coarse level's counters were taken by the step that ended it (`step_inner`).
        self.nodes = Nodes::new(p, n_fixed);
        self.topo = Topology::default();
        self.need_retri = Retri::Full;
        self.resize_to = None;
        self.resize_rounds = 0;
        self.flips_since_full = 0;
        self.last_tolp = f64::INFINITY;
        if !(fast && !quarter && self.triangulate_refined(&m.topo.t, &m.topo.nbr, &mids, &index)) {
            self.need_retri = Retri::Full;
            self.retriangulate()?;
        }
        Ok(StepEvent::LevelRefined {
            level: self.level.number,
            of: self.level.of,
            nodes: self.nodes.len(),
        })
    }
}
/// The sagitta of a coarse level's boundary edge, against its length, above which the finer
/// level starts with its quarter points as well as its midpoint (sagitta / length ≈ turn / 8:
/// the coarse edge turns by more than about 45°, its halves by more than about 23°).
const COARSE_SAGITTA: f64 = 0.1;

/// The sizes at Step 0's grid points `inside`, checked (positive, finite, within a factor
/// 1e150 of each other); a custom size field far from 1 (1e300, 1e-300) gets a power of two
/// in `compiled`, which leaves every ratio of sizes, hence the mesh, as it would be (set
/// once: a size scaled already is in range).
fn start_sizes(compiled: &mut Size, inside: &[DVec2]) -> Result<Vec<f64>, MeshError> {
    let mut hs: Vec<f64> = crate::limits::try_vec("the start sizes", inside.len())?;
    compiled.at_many(inside, &mut hs);
    if let Some(k) = hs.iter().position(|h| !(h.is_finite() && *h > 0.0)) {
        return Err(MeshError::BadSize {
            value: hs[k],
            x: inside[k].x,
            y: inside[k].y,
        });
    }
    if hs.is_empty() {
        return Ok(hs);
    }
    let h_min = hs.iter().copied().fold(f64::INFINITY, f64::min);
    let h_max = hs.iter().copied().fold(0.0, f64::max);
    if !(h_max / h_min <= 1e150) {
        return Err(MeshError::BadParameter {
            name: "size function",
            value: h_max / h_min,
            why: "varies by more than a factor 1e150 over the domain (its largest value over its smallest)",
        });
    }
    if let Size::Custom(_, scale) = compiled
        && !(h_max <= 2f64.powi(100) && h_min >= 2f64.powi(-100))
    {
        let k = (-(h_max.log2().floor()) as i64).clamp(-1000, 1000);
        *scale = f64::from_bits(((1023 + k) as u64) << 52);
        for h in &mut hs {
            *h *= *scale;
        }
    }
    Ok(hs)
}

/// Step 0's rejection method: each grid point of `inside` kept with probability
/// `r / r_max` (its `1/h²` over the largest), unless on a fixed point; appended to `p`.
fn rejection(
    rng: &mut Pcg64Mcg,
    inside: &[DVec2],
    r0: &[f64],
    r_max: f64,
    fixed: &[DVec2],
    geps: f64,
    p: &mut Vec<DVec2>,
) {
    for (q, r) in inside.iter().zip(r0) {
        let u = uniform(rng);
        if u < r / r_max && fixed.iter().all(|&f| (f - *q).length() > geps) {
            p.push(*q);
        }
    }
}

impl Mesher {
    /// Whether this (coarse) level's final triangulation cannot start a finer level: a fixed
    /// point in no triangle, or two boundary loops touching at a node (a pinch, where the
    /// domain is thinner than this level's h0), which the finer level would inherit.
    fn too_coarse(&self) -> bool {
        let n = self.nodes.len();
        let mut used = vec![false; n];
        let mut out = vec![0u8; n];
        for (t, nb) in self.topo.t.iter().zip(&self.topo.nbr) {
            for k in 0..3 {
                used[t[k] as usize] = true;
                if nb[k] == u32::MAX {
                    let d = &mut out[t[k] as usize];
                    *d = d.saturating_add(1);
                }
            }
        }
        if self.topo.t.is_empty()
            || self.topo.nbr.len() != self.topo.t.len()
            || used[..self.nodes.n_fixed].contains(&false)
        {
            return true;
        }
        // A node where two boundary loops touch: a pinch, unless it is a fixed point where
        // the geometry itself touches (two parts meeting at a point), which every level keeps.
        let n_fixed = self.nodes.n_fixed;
        if out[n_fixed..].iter().any(|&d| d > 1) {
            return true;
        }
        if out[..n_fixed].iter().any(|&d| d > 1) {
            let mesh = crate::mesh::Mesh::from_triangles(
                self.nodes.p.clone(),
                self.topo.t.clone(),
                n_fixed,
            );
            return self.check_touching(&mesh).is_err();
        }
        false
    }

    /// A coarse level failed (too coarse for a thin part of the domain: a pinch, a fixed
    /// point in no triangle): this level starts from Step 0's random nodes instead, as it
    /// would without coarse levels (the same rejection, seed and sizes), and settles in full.
    pub(super) fn start_without_coarse_levels(&mut self) -> Result<(), MeshError> {
        self.coarse = None;
        let inside = self.grid_inside().to_vec();
        let mut hs = Vec::new();
        self.size.at_many(&inside, &mut hs);
        let r0: Vec<f64> = hs.iter().map(|&h| 1.0 / (h * h)).collect();
        let r_max = r0.iter().copied().fold(0.0, f64::max);
        let mut rng = Pcg64Mcg::seed_from_u64(self.scene.params.seed);
        let mut p = self.scene.fixed.clone();
        rejection(
            &mut rng,
            &inside,
            &r0,
            r_max,
            &self.scene.fixed,
            self.geps,
            &mut p,
        );
        self.nodes = Nodes::new(p, self.scene.fixed.len());
        self.topo = Topology::default();
        self.need_retri = Retri::Full;
        self.resize_to = None;
        self.resize_rounds = 0;
        self.flips_since_full = 0;
        self.last_tolp = f64::INFINITY;
        self.level.cap = 0;
        self.restart_counters();
        Ok(())
    }
}

/// The highest q_min a coarse level of [`Schedule::Multilevel`] repairs to: a higher one costs
/// the coarse levels nodes to repairs that the finest level would not need.
const COARSE_Q_MIN: f64 = 0.5;

/// A uniform number in `[0, 1)` from the top 53 bits of a 64-bit draw (portable).
fn uniform(rng: &mut Pcg64Mcg) -> f64 {
    (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}
