//! Step 3: the boundary nodes of the current triangulation projected back onto the boundary
//! (`p ← p − d∇d`), and the same projection for nodes found outside.

use glam::DVec2;

use super::Mesher;
use crate::projection;

impl Mesher {
    /// Step 3: every free boundary node projected onto the boundary (Newton, 10 iterations).
    pub(super) fn project_boundary(&mut self) {
        let tol = 1000.0 * self.deps;
        for k in 0..self.topo.boundary.len() {
            let i = self.topo.boundary[k] as usize;
            if i >= self.nodes.n_fixed {
                self.nodes.p[i] = self.project(self.nodes.p[i], tol, 10);
            }
        }
    }

    /// Newton-like projection `p <- p - d ∇d` (forward differences with step deps) until
    /// `|d| < tol` or `max_iter` iterations.
    pub(super) fn project(&self, p: DVec2, tol: f64, max_iter: usize) -> DVec2 {
        projection::newton(&*self.scene.geometry, p, self.deps, tol, max_iter)
    }

    /// A node outside the domain (beyond geps) projected back onto the boundary.
    pub(super) fn bring_inside(&self, p: DVec2) -> DVec2 {
        if self.scene.geometry.distance(p) > self.geps {
            self.project(p, 1000.0 * self.deps, 10)
        } else {
            p
        }
    }
}
