//! Step 3: the boundary nodes of the current triangulation projected back onto the boundary
//! (`p ← p − d∇d`), and the same projection for nodes found outside.

use glam::DVec2;

use super::Mesher;
use crate::projection;

impl Mesher {
    /// Step 3: every free boundary node projected onto the boundary (Newton, 10 iterations).
    /// All of them in one batch ([`projection::newton_many`]: the same bits as one by one, the
    /// geometry asked once per Newton iteration).
    pub(super) fn project_boundary(&mut self) {
        let tol = 1000.0 * self.deps;
        let free: Vec<usize> = self
            .topo
            .boundary
            .iter()
            .map(|&i| i as usize)
            .filter(|&i| i >= self.nodes.n_fixed)
            .collect();
        let mut ps: Vec<DVec2> = free.iter().map(|&i| self.nodes.p[i]).collect();
        projection::newton_many(&*self.scene.geometry, &mut ps, self.deps, tol, 10);
        for (&i, p) in free.iter().zip(ps) {
            self.nodes.p[i] = p;
        }
    }

    /// Newton-like projection `p <- p - d ∇d` (forward differences with step deps) until
    /// `|d| < tol` or `max_iter` iterations.
    pub(super) fn project(&self, p: DVec2, tol: f64, max_iter: usize) -> DVec2 {
        projection::newton(&*self.scene.geometry, p, self.deps, tol, max_iter)
    }

    /// Nodes outside the domain (beyond geps) projected back onto the boundary, every point
    /// of `ps` in place, with one batched distance call and one batched projection
    /// ([`projection::newton_many`]): the same bits as one by one.
    pub(super) fn bring_inside_many(&self, ps: &mut [DVec2]) {
        let g = &*self.scene.geometry;
        let mut d = Vec::with_capacity(ps.len());
        g.distance_many(ps, &mut d);
        let out: Vec<usize> = (0..ps.len()).filter(|&k| d[k] > self.geps).collect();
        if out.is_empty() {
            return;
        }
        let mut q: Vec<DVec2> = out.iter().map(|&k| ps[k]).collect();
        projection::newton_many(g, &mut q, self.deps, 1000.0 * self.deps, 10);
        for (&k, p) in out.iter().zip(q) {
            ps[k] = p;
        }
    }

    /// The indices `from..ps.len()` of the points of `ps` outside the domain (beyond geps),
    /// from one batched distance call.
    pub(super) fn outside_from(&self, ps: &[DVec2], from: usize) -> Vec<usize> {
        let mut d = Vec::with_capacity(ps.len() - from.min(ps.len()));
        self.scene
            .geometry
            .distance_many(&ps[from.min(ps.len())..], &mut d);
        (0..d.len())
            .filter(|&k| d[k] > self.geps)
            .map(|k| k + from)
            .collect()
    }
}
