//! Step 1: the triangulation. A full rebuild (nodes outside brought back, nodes on a fixed
//! point or duplicated dropped, spade's Delaunay triangulation, triangles whose centroid is
//! outside dropped, roles and bars rebuilt), or, between rebuilds, Lawson edge flips on the
//! current triangulation.

use super::topology::delaunay_inside;
use super::{Mesher, Retri};
use crate::error::MeshError;
use crate::mesher::finish::dead_nodes;

impl Mesher {
    /// Step 1: Delaunay, drop triangles whose centroid is outside, orient, edges, boundary.
    /// Between full rebuilds the Delaunay property is restored by Lawson edge flips instead.
    pub(super) fn retriangulate(&mut self) -> Result<(), MeshError> {
        let every = self.scene.params.rebuild_every.max(1);
        if self.need_retri == Retri::Flip
            && self.flips_since_full + 1 < every
            && !self.topo.t.is_empty()
            && self.topo.no_inverted(&self.nodes.p)
        {
            self.stats.flips += self.topo.legalize(&self.nodes.p);
            self.topo.bars_from_adjacency(self.nodes.len());
            self.nodes.p_tri.clone_from(&self.nodes.p);
            self.need_retri = Retri::No;
            self.flips_since_full += 1;
            self.stats.retriangulations += 1;
            return Ok(());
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
        dead.sort_unstable();
        dead.dedup();
        if !dead.is_empty() {
            self.remove_nodes(&dead);
        }
        let (t, nbr) = match delaunay_inside(g, self.geps, self.scene.h0, &self.nodes.p) {
            Err(MeshError::Triangulation(_)) => {
                // spade dropped exact duplicates: remove them and try again.
                let dead = dead_nodes(&self.nodes.p, self.nodes.n_fixed, self.geps, true);
                self.remove_nodes(&dead);
                delaunay_inside(g, self.geps, self.scene.h0, &self.nodes.p)?
            }
            other => other?,
        };
        self.topo.set(t, nbr, &mut self.nodes.role);
        self.nodes.p_tri.clone_from(&self.nodes.p);
        self.need_retri = Retri::No;
        self.stats.retriangulations += 1;
        Ok(())
    }

    /// Whether `t` is a valid triangulation of the current nodes (no pending rebuild, no
    /// inverted triangle).
    pub(super) fn triangulation_current(&self) -> bool {
        self.need_retri != Retri::Full
            && !self.topo.t.is_empty()
            && self.topo.no_inverted(&self.nodes.p)
    }
}
