//! Resizing after the size function changed ([`Mesher::set_alpha`]): nodes merged where the
//! mesh is too dense for the new size, edges split where too sparse, the node count moved
//! towards what Step 0 would give the new size function.

use glam::DVec2;

use super::nodes::Role;
use super::{Mesher, Retri, StepEvent};

/// How far the measured scale of the desired lengths may exceed the one the node count
/// implies before the resize stops trusting it ([`Mesher::resize_if_asked`]). Settled meshes
/// (the paper cases and live edits of the tests) measure 0.99–1.17; a triangulation of Step
/// 0's nodes, whose corners are joined by bars as long as a side, 1.7–1.9.
const SCALE_SLACK: f64 = 1.25;

impl Mesher {
    /// A pending resize: one round of merges and splits (the next step retriangulates and
    /// does another, until nothing changes or 8 rounds).
    ///
    /// `scale` is the force step's `Fscale · sqrt(Σ L² / Σ h²)` of the current triangulation.
    /// The resize measures bars against it only as far as it agrees with the node count: it
    /// is capped at [`SCALE_SLACK`] times the scale that the current count implies for the
    /// Step 0 spacing ([`Mesher::count_scale`]). On a settled mesh the two agree within a
    /// few tens of percent and the cap does nothing; on a triangulation of nodes that have not
    /// reached the boundary yet (Step 0's nodes, or one or two steps after: the grid's last
    /// row sits up to a row spacing inside the domain, so the corners are joined to it by
    /// bars as long as a whole side) those few bars dominate `Σ L²`, every ordinary bar would
    /// read as under half its desired length and be merged, and each round would repeat that
    /// on a coarser mesh, down to a handful of nodes.
    pub(super) fn resize_if_asked(&mut self, scale: f64) -> Option<StepEvent> {
        let target = self.resize_to.take()?;
        let scale = scale.min(SCALE_SLACK * self.count_scale(target));
        let (added, removed) = self.resize(target, scale);
        if added + removed == 0 {
            return None;
        }
        // Again after the retriangulation, until nothing changes (at most 8 rounds).
        self.resize_rounds += 1;
        if self.resize_rounds < 8 {
            self.resize_to = Some(target);
        }
        self.need_retri = Retri::Full;
        Some(StepEvent::Resized { added, removed })
    }

    /// The node count Step 0 gives the current size function on average: the fixed points
    /// plus, for each inside grid point, its keep probability `(h_min / h)²`.
    pub fn expected_nodes(&self) -> usize {
        let h: Vec<f64> = self
            .grid_inside()
            .iter()
            .map(|&p| self.size.at(p))
            .collect();
        let h_min = h.iter().copied().fold(f64::INFINITY, f64::min);
        let kept: f64 = h.iter().map(|&x| (h_min / x) * (h_min / x)).sum();
        self.nodes.n_fixed + kept.round() as usize
    }

    /// The scale of the desired lengths that a mesh of the current node count would have if
    /// `target` nodes make Step 0's spacing (`h0` where the size function is smallest, `h0 ·
    /// h / h_min` elsewhere): `Fscale · h0 / h_min · sqrt(target / n)`.
    fn count_scale(&self, target: usize) -> f64 {
        let h_min = self
            .grid_inside()
            .iter()
            .map(|&p| self.size.at(p))
            .fold(f64::INFINITY, f64::min);
        let n = self.nodes.p.len().max(1) as f64;
        self.scene.params.fscale * self.scene.h0 / h_min * (target as f64 / n).sqrt()
    }

    /// Moves the node count towards `target`: splits the longest interior edges (relative to
    /// their desired length) or merges the two ends of the shortest ones (a free end goes; a
    /// free interior survivor moves to the midpoint), at most one change per node. Returns
    /// (added, removed).
    fn resize(&mut self, target: usize, scale: f64) -> (usize, usize) {
        let n = self.nodes.p.len();
        let rel: Vec<f64> = (0..self.topo.bars.len())
            .map(|i| self.bar.len[i] / (self.bar.h[i] * scale))
            .collect();
        let mut used = vec![false; n];
        // Where the mesh is too dense for the new size (edges under half their desired
        // length) nodes merge; where too sparse (over 1.25) edges split; then the count is
        // moved towards the target with the next shortest or longest edges.
        let mut by_len: Vec<usize> = (0..self.topo.bars.len()).collect();
        by_len.sort_by(|&a, &b| rel[a].total_cmp(&rel[b]).then(a.cmp(&b)));
        let mut dead = Vec::new();
        let mut moved = Vec::new();
        let mut added = Vec::new();
        let try_merge = |i: usize,
                         used: &mut Vec<bool>,
                         dead: &mut Vec<usize>,
                         moved: &mut Vec<(usize, DVec2)>| {
            let [a, b] = self.topo.bars[i].map(|v| v as usize);
            if used[a] || used[b] || (a < self.nodes.n_fixed && b < self.nodes.n_fixed) {
                return;
            }
            used[a] = true;
            used[b] = true;
            let (keep, gone) = if a < self.nodes.n_fixed {
                (a, b)
            } else if b < self.nodes.n_fixed {
                (b, a)
            } else {
                (a.min(b), a.max(b))
            };
            if keep >= self.nodes.n_fixed
                && self.nodes.role[keep] != Role::Boundary
                && self.nodes.role[gone] != Role::Boundary
            {
                moved.push((keep, (self.nodes.p[a] + self.nodes.p[b]) * 0.5));
            }
            dead.push(gone);
        };
        let try_split = |i: usize, used: &mut Vec<bool>, added: &mut Vec<DVec2>| {
            let [a, b] = self.topo.bars[i].map(|v| v as usize);
            // Not a boundary edge: its midpoint would sit on the chord, off the boundary.
            if used[a]
                || used[b]
                || (self.nodes.role[a] == Role::Boundary && self.nodes.role[b] == Role::Boundary)
            {
                return;
            }
            used[a] = true;
            used[b] = true;
            added.push((self.nodes.p[a] + self.nodes.p[b]) * 0.5);
        };
        for &i in &by_len {
            if rel[i] >= 0.5 {
                break;
            }
            try_merge(i, &mut used, &mut dead, &mut moved);
        }
        for &i in by_len.iter().rev() {
            if rel[i] <= 1.25 {
                break;
            }
            try_split(i, &mut used, &mut added);
        }
        let count = |added: &Vec<DVec2>, dead: &Vec<usize>| n + added.len() - dead.len();
        for &i in by_len.iter().rev() {
            if count(&added, &dead) >= target {
                break;
            }
            try_split(i, &mut used, &mut added);
        }
        for &i in &by_len {
            if count(&added, &dead) <= target {
                break;
            }
            try_merge(i, &mut used, &mut dead, &mut moved);
        }
        for (k, q) in moved {
            self.nodes.p[k] = q;
        }
        for m in &added {
            self.nodes.push_free(*m);
        }
        dead.sort_unstable();
        // Removing nothing would still remap the topology and clear its incidence, which the
        // force step of this same iteration needs when nothing changed.
        if !dead.is_empty() {
            self.remove_nodes(&dead);
        }
        (added.len(), dead.len())
    }
}
