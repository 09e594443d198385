//! A new domain between steps ([`Mesher::set_geometry`]): the mesh flows onto it without a
//! restart. Nodes that fall outside are projected onto the new boundary (within a band of
//! half an edge) or dropped, new nodes appear where the domain grew (Step 0's rejection on
//! the grown part of the grid, then the resize machinery that α uses moves the count to what
//! the new domain asks for), boundary nodes are re-projected by the next steps, and the new
//! fixed points (the new corners) replace the old.

use glam::DVec2;
use rand_core::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;

use super::nodes::Nodes;
use super::topology::Topology;
use super::{Mesher, Retri, Scene, State};
use crate::error::MeshError;
use crate::projection;
use crate::size::compiled::Size;

/// Buckets of points on a square grid, for "is any kept node within r?" queries.
struct Buckets {
    cell: f64,
    map: std::collections::HashMap<(i64, i64), Vec<DVec2>>,
}

impl Buckets {
    fn new(cell: f64) -> Self {
        Self {
            cell,
            map: std::collections::HashMap::new(),
        }
    }
    fn key(&self, p: DVec2) -> (i64, i64) {
        (
            (p.x / self.cell).floor() as i64,
            (p.y / self.cell).floor() as i64,
        )
    }
    fn insert(&mut self, p: DVec2) {
        let k = self.key(p);
        self.map.entry(k).or_default().push(p);
    }
    /// Whether a point lies within `r <= cell` of `p`.
    fn near(&self, p: DVec2, r: f64) -> bool {
        let (i, j) = self.key(p);
        (i - 1..=i + 1).any(|a| {
            (j - 1..=j + 1).any(|b| {
                self.map
                    .get(&(a, b))
                    .is_some_and(|v| v.iter().any(|q| (*q - p).length() < r))
            })
        })
    }
}

impl Mesher {
    /// Replaces the names of the domain's boundary parts and nothing else: `geometry` is the
    /// same domain (the same distance at every node) with other names on its leaves. The run
    /// goes on where it is (a converged mesh stays converged, no node moves) and the next
    /// [`Mesher::mesh`] tags its boundary edges with the new names.
    ///
    /// Errors (the mesher is left unchanged): the distance of `geometry` differs from the
    /// running domain's at a node (that is a new domain: [`Mesher::set_geometry`]).
    pub fn rename_boundary(
        &mut self,
        geometry: std::sync::Arc<dyn crate::geometry::Distance>,
    ) -> Result<(), MeshError> {
        let tol = 1e-12 * self.scene.h0;
        for &p in &self.nodes.p {
            let (a, b) = (self.scene.geometry.distance(p), geometry.distance(p));
            if !(a == b || (a - b).abs() <= tol) {
                return Err(MeshError::BadParameter {
                    name: "geometry",
                    value: b - a,
                    why: "a renaming keeps the domain: its distance differs at a node",
                });
            }
        }
        if let Some(c) = self.coarse.as_deref_mut() {
            c.rename_boundary(geometry.clone())?;
        }
        self.scene.geometry = geometry;
        Ok(())
    }

    /// Replaces the domain between steps with `scene`'s geometry, size function, h0, bounding
    /// box and fixed points (the parameters stay as they are, live edits included), and goes
    /// on from the current nodes instead of restarting:
    ///
    /// - nodes inside the new domain stay; those outside within half an edge of it are
    ///   projected onto its boundary, the others dropped (projected nodes that land within a
    ///   quarter edge of a kept node are dropped too);
    /// - where the domain grew (grid points inside the new domain more than half an edge
    ///   outside the old), nodes are added by Step 0's rejection, seeded by the parameters'
    ///   seed and the iteration, so the same edits give the same mesh;
    /// - the new fixed points (e.g. the new drawing's corners) replace the old ones; the old
    ///   ones become free nodes;
    /// - the next step rebuilds the triangulation, projects the boundary nodes onto the new
    ///   boundary and resizes the node count towards what Step 0 would give the new domain
    ///   (as after an α change); a converged run starts running again.
    ///
    /// Errors (the mesher is left unchanged): a bad h0 or bbox, a fixed point outside the new
    /// domain or two that coincide, a size function that is not positive, an empty domain.
    pub fn set_geometry(&mut self, scene: Scene) -> Result<(), MeshError> {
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
        let (nx, ny) = crate::geometry_grid::start_grid_size(bb, h0)?;
        crate::limits::check_memory("the mesh at this h0", (nx * ny) as f64 * 250.0)?;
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
            if scene.fixed[..index]
                .iter()
                .any(|&g| (g - f).length() <= geps)
            {
                return Err(MeshError::BadParameter {
                    name: "fixed points",
                    value: index as f64,
                    why: "two fixed points coincide (closer than 0.001·h0)",
                });
            }
        }
        // During a coarse level: the new domain goes to that level (at its own h0); this
        // level takes the new size function and grid, and starts from the coarse level's
        // mesh as before.
        if let Some(c) = self.coarse.as_deref_mut() {
            let mut coarse = scene.clone();
            coarse.h0 = h0 * (c.scene.h0 / self.scene.h0);
            c.set_geometry(coarse)?;
        }
        let params = &self.scene.params;
        let compiled = Size::compile(
            &scene.size,
            &geometry,
            bb,
            h0,
            params.ma_threshold,
            params.size_eval,
            &scene.fixed,
        )?;
        // The new Step 0 grid, inside the new domain.
        let inside = crate::geometry_grid::hex_grid_inside(&*geometry, bb, h0, nx, ny, geps)?;
        let mut h = Vec::with_capacity(inside.len());
        for &p in &inside {
            let v = compiled.at(p);
            if !(v.is_finite() && v > 0.0) {
                return Err(MeshError::BadSize {
                    value: v,
                    x: p.x,
                    y: p.y,
                });
            }
            h.push(v);
        }
        let h_min = h.iter().copied().fold(f64::INFINITY, f64::min);
        // The edge length Step 0 aims at near p.
        let edge = |hp: f64| h0 * hp / h_min;

        // The nodes carried over: the new fixed points first, then every old node (the old
        // fixed points as free nodes) inside, or projected from within half an edge outside.
        let n_fixed = scene.fixed.len();
        let mut p: Vec<DVec2> = scene.fixed.clone();
        let mut kept = Buckets::new(h0);
        for &f in &p {
            kept.insert(f);
        }
        let mut projected = Vec::new();
        for &q in &self.nodes.p {
            if !q.is_finite() {
                continue;
            }
            let dq = geometry.distance(q);
            if dq <= geps {
                if !kept.near(q, geps.max(1e-300)) {
                    kept.insert(q);
                    p.push(q);
                }
            } else if dq <= 0.5 * h0 {
                projected.push(q);
            }
        }
        for q in projected {
            let b = projection::onto_boundary(&*geometry, q, deps, 1000.0 * deps);
            if b.is_finite() && geometry.distance(b).abs() <= geps && !kept.near(b, 0.25 * h0) {
                kept.insert(b);
                p.push(b);
            }
        }
        // Where the domain grew: Step 0's rejection on the grid points more than half an edge
        // outside the old domain.
        let old = self.scene.geometry.clone();
        let mut rng = Pcg64Mcg::seed_from_u64(
            params.seed ^ (self.stats.iterations as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15),
        );
        for (&q, &hq) in inside.iter().zip(&h) {
            let u = (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64);
            let r = (h_min / hq) * (h_min / hq);
            if u < r && old.distance(q) > 0.5 * edge(hq) && !kept.near(q, 0.5 * h0) {
                kept.insert(q);
                p.push(q);
            }
        }

        self.scene.geometry = scene.geometry;
        self.scene.size = scene.size;
        self.scene.h0 = h0;
        self.scene.bbox = bb;
        self.scene.fixed = scene.fixed;
        self.scene.regions = scene.regions;
        self.size = compiled;
        self.geps = geps;
        self.deps = deps;
        self.grid_inside = std::sync::OnceLock::from(inside);
        self.nodes = Nodes::new(p, n_fixed);
        self.topo = Topology::default();
        self.need_retri = Retri::Full;
        self.flips_since_full = 0;
        self.last_tolp = f64::INFINITY;
        self.resize_to = Some(self.expected_nodes());
        self.resize_rounds = 0;
        if self.state == State::Converged
            || (self.state == State::Limit && self.stats.iterations < self.scene.params.iter_max)
        {
            self.state = State::Running;
        }
        self.split_base = self.stats.iterations;
        // A polish in progress was of the old nodes.
        self.polish = None;
        self.restart_repairs();
        if self.coarse.is_some() {
            self.nodes = Nodes::new(self.scene.fixed.clone(), n_fixed);
            self.resize_to = None;
        }
        Ok(())
    }
}
