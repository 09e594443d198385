//! Step 1: the triangulation. A full rebuild (nodes outside brought back, nodes on a fixed
//! point or duplicated dropped, spade's Delaunay triangulation, triangles whose centroid is
//! outside dropped, roles and bars rebuilt), or, between rebuilds, Lawson edge flips on the
//! current triangulation.

use glam::DVec2;

use super::nodes::Role;
use super::topology::delaunay_inside;
use super::{Mesher, Retri};
use crate::distance::segment_distance_sq;
use crate::error::MeshError;
use crate::mesher::finish::dead_nodes;
use crate::quality::signed_area;

/// How flat a boundary triangle is before its third node joins the boundary
/// ([`Mesher::capture_boundary_nodes`]): its height against its boundary edge's length.
const CAPTURE_HEIGHT: f64 = 0.1;

/// Rounds of [`Mesher::revert_inverted`].
const REVERT_ROUNDS: usize = 4;

impl Mesher {
    /// Step 1: Delaunay, drop triangles whose centroid is outside, orient, edges, boundary.
    /// Between full rebuilds the Delaunay property is restored by Lawson edge flips instead.
    pub(super) fn retriangulate(&mut self) -> Result<(), MeshError> {
        let every = self.scene.params.rebuild_every.max(1);
        let local = self.local_fixes;
        // Regions: their chain edges are kept by the flips and the rebuilds.
        self.topo.locked.clone_from(&self.scene.regions);
        let flip = self.need_retri == Retri::Flip
            && self.flips_since_full + 1 < every
            && !self.topo.t.is_empty();
        if flip && local {
            self.capture_boundary_nodes();
        }
        if flip && (self.topo.no_inverted(&self.nodes.p) || (local && self.revert_inverted())) {
            self.stats.flips += self.topo.legalize(&self.nodes.p);
            // With the local fixes the flips stand in for more rebuilds, so they keep the
            // rebuild's rule too: a triangle at the boundary whose centroid is not
            // inside (spanning a notch, e.g. the cavity's concave corner after the 1 → 4
            // refinement of a coarser level) sends the step to the full rebuild.
            if !local || self.boundary_triangles_inside() {
                self.topo.bars_from_adjacency(self.nodes.len());
                self.nodes.p_tri.clone_from(&self.nodes.p);
                self.need_retri = Retri::No;
                self.flips_since_full += 1;
                self.stats.retriangulations += 1;
                return Ok(());
            }
        }
        self.flips_since_full = 0;
        self.stats.rebuilds += 1;
        // Nodes that drifted outside without being boundary nodes are brought back first.
        let mut free = self.nodes.p.split_off(self.nodes.n_fixed);
        self.bring_inside_many(&mut free);
        self.nodes.p.append(&mut free);
        let mut dead = dead_nodes(&self.nodes.p, self.nodes.n_fixed, self.geps, false);
        // Free nodes the projection could not bring back (e.g. at a very sharp corner) go.
        let geometry = self.scene.geometry.clone();
        let g = &*geometry;
        dead.extend(self.outside_from(&self.nodes.p, self.nodes.n_fixed));
        let regions = self.scene.regions.clone();
        let locked = regions.as_deref().map_or(&[][..], |r| r.edges());
        if let Some(r) = regions.as_deref() {
            // A free node on an interface edge: the constrained triangulation cannot keep both.
            dead.extend(r.near_chain(&self.nodes.p, self.nodes.n_fixed, self.geps));
        }
        dead.sort_unstable();
        dead.dedup();
        if !dead.is_empty() {
            self.remove_nodes(&dead);
        }
        let (mut t, mut nbr) =
            match delaunay_inside(g, self.geps, self.scene.h0, &self.nodes.p, locked) {
                Err(MeshError::Triangulation(_)) => {
                    // spade dropped exact duplicates: remove them and try again.
                    let dead = dead_nodes(&self.nodes.p, self.nodes.n_fixed, self.geps, true);
                    self.remove_nodes(&dead);
                    delaunay_inside(g, self.geps, self.scene.h0, &self.nodes.p, locked)?
                }
                other => other?,
            };
        if local {
            // spade's faces in the order of their smallest node, as a level's start has them
            // (the bars then walk the nodes nearly in order; the paper's bits are pinned).
            (t, nbr) = by_first_node(t, nbr);
        }
        self.topo.set(t, nbr, &mut self.nodes.role);
        if local {
            self.drop_triangles_off_domain();
            self.capture_boundary_nodes();
        }
        self.nodes.p_tri.clone_from(&self.nodes.p);
        self.need_retri = Retri::No;
        self.stats.retriangulations += 1;
        Ok(())
    }

    /// The start of a level from its coarser level's triangulation `ct` (with neighbours
    /// `cnbr`): each coarse triangle split 1 → 4 at its edge midpoints `mids` (node indices
    /// before `index` maps them, as the coarse corners, to this level's nodes), the triangles
    /// ordered by their first node, then made Delaunay by Lawson's flips: what a Delaunay
    /// triangulation from scratch gives (up to cocircular ties) without its cost. Returns
    /// false, with the nodes as they were, where a node is outside, a child triangle is not
    /// positive or a triangle at the boundary has its centroid outside (the rebuild's rule):
    /// then the caller rebuilds.
    pub(super) fn triangulate_refined(
        &mut self,
        ct: &[[u32; 3]],
        cnbr: &[[u32; 3]],
        mids: &[[u32; 3]],
        index: &[u32],
    ) -> bool {
        const NONE: u32 = u32::MAX;
        let p = &self.nodes.p;
        if ct.len() != cnbr.len() || !self.outside_from(p, self.nodes.n_fixed).is_empty() {
            return false;
        }
        let at = |v: u32| index.get(v as usize).copied().unwrap_or(NONE);
        let mut t = Vec::with_capacity(4 * ct.len());
        let mut nbr = Vec::with_capacity(4 * ct.len());
        for (ti, (tri, nb)) in ct.iter().zip(cnbr).enumerate() {
            let v = tri.map(at);
            let m = mids[ti].map(at);
            if v.contains(&NONE) || m.contains(&NONE) {
                return false;
            }
            let base = 4 * ti as u32;
            t.extend([
                [v[0], m[0], m[2]],
                [v[1], m[1], m[0]],
                [v[2], m[2], m[1]],
                [m[0], m[1], m[2]],
            ]);
            // Corner child e holds the first half of coarse edge e (its local edge 0) and
            // the second half of edge e - 1 (its local edge 2); its edge 1 faces the centre.
            let mut n4 = [
                [NONE, base + 3, NONE],
                [NONE, base + 3, NONE],
                [NONE, base + 3, NONE],
                [base + 1, base + 2, base],
            ];
            for e in 0..3 {
                let u = nb[e];
                if u == NONE {
                    continue;
                }
                let tu = ct[u as usize];
                let (a, b) = (tri[e], tri[(e + 1) % 3]);
                let Some(j) = (0..3).find(|&j| tu[j] == b && tu[(j + 1) % 3] == a) else {
                    return false;
                };
                n4[e][0] = 4 * u + ((j + 1) % 3) as u32;
                n4[(e + 1) % 3][2] = 4 * u + j as u32;
            }
            nbr.extend(n4);
        }
        if t.iter()
            .any(|c| signed_area(p[c[0] as usize], p[c[1] as usize], p[c[2] as usize]) <= 0.0)
        {
            return false;
        }
        // Triangles in the order of their smallest node (the nodes are in Hilbert order), so
        // the bars built from them walk the nodes nearly in order.
        let (t, nbr) = by_first_node(t, nbr);
        self.topo.t = t;
        self.topo.nbr = nbr;
        let flips = self.topo.legalize(&self.nodes.p);
        let (t, nbr) = (
            std::mem::take(&mut self.topo.t),
            std::mem::take(&mut self.topo.nbr),
        );
        self.topo.set(t, nbr, &mut self.nodes.role);
        if !self.boundary_triangles_inside() {
            return false;
        }
        self.stats.flips += flips;
        self.capture_boundary_nodes();
        self.nodes.p_tri.clone_from(&self.nodes.p);
        self.need_retri = Retri::No;
        self.flips_since_full = 0;
        self.stats.retriangulations += 1;
        true
    }

    /// Boundary capture: a triangle with one boundary edge `a → b` whose third node `c` is an
    /// interior node pressed flat against the edge (within [`CAPTURE_HEIGHT`] of its length,
    /// above the edge) or past it is dropped, so `c` joins the boundary between `a` and `b`
    /// and Step 3 projects it onto the boundary (only where that lands near the edge, not on
    /// another part of a thin domain). Otherwise such a node sits at `d ≈ 0⁻`,
    /// never projected, with a triangle of `q ≈ 0` that only Step 5's repair removes at the
    /// end. At most one triangle goes at each node, so the boundary stays manifold.
    fn capture_boundary_nodes(&mut self) {
        let (p, role) = (&self.nodes.p, &self.nodes.role);
        let (t, nbr) = (&self.topo.t, &self.topo.nbr);
        let g = &*self.scene.geometry;
        let tol = 1000.0 * self.deps;
        // The triangles the rule may drop, by their shape alone: (triangle, a, b, c, beyond).
        let mut cands: Vec<(usize, usize, usize, usize, DVec2)> = Vec::new();
        for (ti, (tri, nb)) in t.iter().zip(nbr).enumerate() {
            let mut open = (0..3).filter(|&k| nb[k] == u32::MAX);
            let (Some(k), None) = (open.next(), open.next()) else {
                continue;
            };
            let (a, b, c) = (
                tri[k] as usize,
                tri[(k + 1) % 3] as usize,
                tri[(k + 2) % 3] as usize,
            );
            if c < self.nodes.n_fixed || role[c] != Role::Interior {
                continue;
            }
            let ab = p[b] - p[a];
            let ac = p[c] - p[a];
            let l2 = ab.length_squared();
            let s = ac.dot(ab);
            if !(s > 0.0 && s < l2) || ab.perp_dot(ac) >= CAPTURE_HEIGHT * l2 {
                continue;
            }
            let beyond = (p[a] + p[b]) * 0.5 + DVec2::new(ab.y, -ab.x) * CAPTURE_HEIGHT;
            cands.push((ti, a, b, c, beyond));
        }
        if cands.is_empty() {
            return;
        }
        // The geometry asked in batches (the same values as one by one): d just beyond each
        // edge, then the landing of each c on the boundary and the normal there.
        let beyond: Vec<DVec2> = cands.iter().map(|c| c.4).collect();
        let mut d_beyond = Vec::with_capacity(beyond.len());
        g.distance_many(&beyond, &mut d_beyond);
        let outside: Vec<usize> = (0..cands.len()).filter(|&k| d_beyond[k] > 0.0).collect();
        let mut landing: Vec<DVec2> = outside.iter().map(|&k| p[cands[k].3]).collect();
        crate::projection::newton_many(g, &mut landing, self.deps, tol, 10);
        let mut normals = Vec::with_capacity(landing.len());
        g.distance_gradient_many(&landing, self.deps, &mut normals);
        let mut taken = vec![false; p.len()];
        let mut drop = vec![false; t.len()];
        let mut any = false;
        for (j, &k) in outside.iter().enumerate() {
            let (ti, a, b, c, _) = cands[k];
            if taken[c] {
                continue;
            }
            // c within CAPTURE_HEIGHT·|ab| above a → b (or past it); the edge on the real
            // boundary, outside just beyond it (a union's shared side, where min(d1, d2) = 0
            // inside the domain, is not); and c landing on the boundary near the edge (not on
            // another part of a thin domain).
            // And the boundary's normal there facing the edge's outward side (not the far
            // side of a feature thinner than the edge).
            let ab = p[b] - p[a];
            let l2 = ab.length_squared();
            let normal = normals[j].1;
            if segment_distance_sq(landing[j], p[a], p[b]).sqrt()
                <= 0.5 * CAPTURE_HEIGHT * l2.sqrt()
                && normal.dot(DVec2::new(ab.y, -ab.x)) > 0.0
            {
                drop[ti] = true;
                taken[c] = true;
                any = true;
            }
        }
        if any {
            self.keep_triangles(&drop);
        }
    }

    /// After a rebuild: the triangles with an edge between two boundary nodes that leaves
    /// the domain ([`crate::mesh::edge_off_domain`]'s rule) are dropped, where the centroid
    /// rule kept them (a triangle below a thin trailing edge with two corners on its far
    /// side). A local fix: the paper's schedule keeps its bits.
    fn drop_triangles_off_domain(&mut self) {
        let role = &self.nodes.role;
        let p = &self.nodes.p;
        let mut edges = Vec::new();
        for (ti, t) in self.topo.t.iter().enumerate() {
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                if role[a as usize] != Role::Interior && role[b as usize] != Role::Interior {
                    edges.push(([a.min(b), a.max(b)], ti));
                }
            }
        }
        let mut drop = vec![false; self.topo.t.len()];
        let mut any = false;
        let g = &*self.scene.geometry;
        // One edge at a time is enough: such edges are few, and the common case (none) asks
        // one batch.
        let list: Vec<[u32; 2]> = edges.iter().map(|e| e.0).collect();
        if crate::mesh::edge_off_domain(p, &list, &[], g).is_none() {
            return;
        }
        for (e, ti) in &edges {
            if crate::mesh::edge_off_domain(p, std::slice::from_ref(e), &[], g).is_some() {
                drop[*ti] = true;
                any = true;
            }
        }
        if any {
            self.keep_triangles(&drop);
        }
    }

    /// Drops the triangles marked in `drop`, the neighbours remapped, roles anew.
    fn keep_triangles(&mut self, drop: &[bool]) {
        let (t, nbr) = (&self.topo.t, &self.topo.nbr);
        let mut index = vec![u32::MAX; t.len()];
        let mut kept_t = Vec::with_capacity(t.len());
        let mut kept_nbr = Vec::with_capacity(t.len());
        for ti in 0..t.len() {
            if !drop[ti] {
                index[ti] = kept_t.len() as u32;
                kept_t.push(t[ti]);
                kept_nbr.push(nbr[ti]);
            }
        }
        for nb in &mut kept_nbr {
            for u in nb.iter_mut() {
                if *u != u32::MAX {
                    *u = index[*u as usize];
                }
            }
        }
        self.topo.set(kept_t, kept_nbr, &mut self.nodes.role);
    }

    /// Whether every triangle with a boundary node has its centroid inside (`d < -geps`, the
    /// rebuild's rule) and no edge between boundary nodes leaves the domain
    /// ([`Mesher::edges_off_domain`]).
    fn boundary_triangles_inside(&self) -> bool {
        let p = &self.nodes.p;
        let role = &self.nodes.role;
        let centroids: Vec<DVec2> = self
            .topo
            .t
            .iter()
            .filter(|t| t.iter().any(|&v| role[v as usize] != Role::Interior))
            .map(|t| (p[t[0] as usize] + p[t[1] as usize] + p[t[2] as usize]) / 3.0)
            .collect();
        let mut d = Vec::with_capacity(centroids.len());
        self.scene.geometry.distance_many(&centroids, &mut d);
        d.iter().all(|&d| d < -self.geps) && !self.edges_off_domain()
    }

    /// Whether an edge between two boundary nodes (a boundary edge among them) leaves the
    /// domain or lies off the boundary, by [`crate::mesh::edge_off_domain`]'s rule: the
    /// local fixes' guard against joining two sides of a thin feature (only boundary nodes
    /// move the mesh's outline; interior moves and flips keep it).
    pub(super) fn edges_off_domain(&self) -> bool {
        let role = &self.nodes.role;
        let mut edges = Vec::new();
        let mut boundary = Vec::new();
        for (t, nb) in self.topo.t.iter().zip(&self.topo.nbr) {
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                if nb[k] == u32::MAX {
                    boundary.push([a, b]);
                    edges.push([a, b]);
                } else if a < b
                    && role[a as usize] != Role::Interior
                    && role[b as usize] != Role::Interior
                {
                    edges.push([a, b]);
                }
            }
        }
        crate::mesh::edge_off_domain(&self.nodes.p, &edges, &boundary, &*self.scene.geometry)
            .is_some()
    }

    /// A few inverted triangles between rebuilds (typically a node next to the boundary that
    /// crossed the chord of a boundary edge): their free nodes go back to where they were at
    /// the last triangulation, where every triangle was positive, and so on for the triangles
    /// this inverts in turn, at most [`REVERT_ROUNDS`] rounds and `max(8, N/64)` nodes; then
    /// the edge flips go on instead of a full rebuild. Returns false, with every position as
    /// it was, when that is not enough.
    fn revert_inverted(&mut self) -> bool {
        let (p, p_tri) = (&mut self.nodes.p, &self.nodes.p_tri);
        let n_fixed = self.nodes.n_fixed;
        let cap = (p.len() / 64).max(8);
        let inverted = |p: &[DVec2]| -> Vec<usize> {
            self.topo
                .t
                .iter()
                .enumerate()
                .filter(|(_, t)| {
                    signed_area(p[t[0] as usize], p[t[1] as usize], p[t[2] as usize]) <= 0.0
                })
                .map(|(i, _)| i)
                .collect()
        };
        let mut undo: Vec<(usize, DVec2)> = Vec::new();
        let mut bad = inverted(p);
        for _ in 0..REVERT_ROUNDS {
            for &ti in &bad {
                for v in self.topo.t[ti] {
                    let v = v as usize;
                    if v >= n_fixed && p[v] != p_tri[v] {
                        undo.push((v, p[v]));
                        p[v] = p_tri[v];
                    }
                }
            }
            if undo.len() > cap {
                break;
            }
            bad = inverted(p);
            if bad.is_empty() {
                return true;
            }
        }
        for &(v, q) in undo.iter().rev() {
            p[v] = q;
        }
        false
    }

    /// Whether `t` is a valid triangulation of the current nodes (no pending rebuild, no
    /// inverted triangle).
    pub(super) fn triangulation_current(&self) -> bool {
        self.need_retri != Retri::Full
            && !self.topo.t.is_empty()
            && self.topo.no_inverted(&self.nodes.p)
    }
}

/// The triangles `t` (with neighbours `nbr`) sorted by their smallest node, ties by their
/// place: with the nodes in Hilbert order the bars built from them, in triangle order, walk
/// the nodes nearly in order.
fn by_first_node(t: Vec<[u32; 3]>, nbr: Vec<[u32; 3]>) -> (Vec<[u32; 3]>, Vec<[u32; 3]>) {
    let mut by_node: Vec<(u32, u32)> = t
        .iter()
        .enumerate()
        .map(|(k, c)| (c[0].min(c[1]).min(c[2]), k as u32))
        .collect();
    by_node.sort_unstable();
    let mut new_of = vec![0u32; t.len()];
    for (k, &(_, o)) in by_node.iter().enumerate() {
        new_of[o as usize] = k as u32;
    }
    let sorted_t = by_node.iter().map(|&(_, o)| t[o as usize]).collect();
    let sorted_nbr = by_node
        .iter()
        .map(|&(_, o)| nbr[o as usize].map(|u| if u == u32::MAX { u } else { new_of[u as usize] }))
        .collect();
    (sorted_t, sorted_nbr)
}
