//! The quality polish of [`Schedule::Multilevel`](super::Schedule::Multilevel), after the
//! smoothing converged with every `q >= q_min`: sweeps over the free nodes, in index
//! order (Gauss–Seidel, so the result does not depend on threads), each node moved towards the
//! mean of the ideal positions its star offers (for each triangle of the star, the apex of the
//! equilateral triangle on the opposite side: scale-free, so graded meshes need no size
//! evaluation; a boundary node's move projected back onto the boundary), the move kept only if every triangle of the star
//! stays positive with `q >= q_min` and either the star's mean quality rises with its worst
//! kept above `min(worst before, 0.9)`, or its worst (below 0.9) rises. Lawson flips follow each sweep. If the
//! polished mesh fails the quality check after all, the converged mesh before the polish is
//! kept.

use glam::DVec2;

use super::nodes::Role;
use super::{Mesher, State, StepEvent};
use crate::quality::{signed_area, triangle_quality};

/// What the polish keeps to undo itself.
#[derive(Clone, Debug)]
pub(super) struct Polish {
    /// Sweeps done.
    pub done: usize,
    /// Positions and triangles of the converged mesh before the polish.
    saved_p: Vec<DVec2>,
    saved_t: Vec<[u32; 3]>,
    saved_nbr: Vec<[u32; 3]>,
}

impl Polish {
    pub fn new(m: &Mesher) -> Self {
        Self {
            done: 0,
            saved_p: m.nodes.p.clone(),
            saved_t: m.topo.t.clone(),
            saved_nbr: m.topo.nbr.clone(),
        }
    }
}

impl Mesher {
    /// One polish sweep; after the last, the final check (and the undo if it fails).
    pub(super) fn polish_step(&mut self) -> StepEvent {
        let q_floor = self.scene.params.q_min;
        let n = self.nodes.len();
        // Node-to-triangle incidence (CSR).
        let mut start = vec![0u32; n + 1];
        for t in &self.topo.t {
            for &v in t {
                start[v as usize + 1] += 1;
            }
        }
        for i in 0..n {
            start[i + 1] += start[i];
        }
        let mut fill = start.clone();
        let mut star = vec![0u32; 3 * self.topo.t.len()];
        for (k, t) in self.topo.t.iter().enumerate() {
            for &v in t {
                star[fill[v as usize] as usize] = k as u32;
                fill[v as usize] += 1;
            }
        }
        let mut moved = 0usize;
        let mut largest: f64 = 0.0;
        let h0 = self.scene.h0;
        let mut corners: Vec<(DVec2, DVec2)> = Vec::with_capacity(12);
        let tol = 1000.0 * self.deps;
        for i in self.nodes.n_fixed..n {
            let on_boundary = match self.nodes.role[i] {
                Role::Interior => false,
                Role::Boundary => true,
                Role::Unused => continue,
            };
            let x = self.nodes.p[i];
            corners.clear();
            let (mut old_min, mut old_sum) = (f64::INFINITY, 0.0);
            let (mut wsum, mut csum) = (0.0, DVec2::ZERO);
            let mut worst_apex = x;
            for &k in &star[start[i] as usize..start[i + 1] as usize] {
                let t = self.topo.t[k as usize];
                let j = t.iter().position(|&v| v as usize == i).unwrap_or(0);
                let (b, c) = (
                    self.nodes.p[t[(j + 1) % 3] as usize],
                    self.nodes.p[t[(j + 2) % 3] as usize],
                );
                corners.push((b, c));
                let q = triangle_quality(x, b, c);
                // The apex of the equilateral triangle on the opposite side.
                let e = c - b;
                let apex = (b + c) * 0.5 + DVec2::new(-e.y, e.x) * (0.75f64).sqrt();
                if q < old_min {
                    old_min = q;
                    worst_apex = apex;
                }
                old_sum += q;
                wsum += 1.0;
                csum += apex;
            }
            if corners.is_empty() || !(wsum > 0.0) {
                continue;
            }
            let target = csum / wsum;
            let floor = old_min.min(0.9).max(q_floor);
            // The mean of the apexes, half-way, then (for a poor star) towards its worst
            // triangle's own apex.
            let candidates = [
                (target, 1.0),
                (target, 0.5),
                (worst_apex, 0.5),
                (worst_apex, 0.25),
            ];
            let tries = if old_min < 0.9 { 4 } else { 2 };
            for &(goal, omega) in &candidates[..tries] {
                let mut y = x + (goal - x) * omega;
                if on_boundary {
                    // Slide along the boundary: the move projected back onto it.
                    y = self.project(y, tol, 10);
                }
                let (mut new_min, mut new_sum) = (f64::INFINITY, 0.0);
                let mut ok = true;
                for &(b, c) in &corners {
                    if signed_area(y, b, c) <= 0.0 {
                        ok = false;
                        break;
                    }
                    let q = triangle_quality(y, b, c);
                    new_min = new_min.min(q);
                    new_sum += q;
                }
                // A better star on average, or a better worst triangle where it is poor.
                let better_mean = new_min >= floor && new_sum > old_sum;
                let better_worst = old_min < 0.9 && new_min > old_min && new_min >= q_floor;
                if ok && (better_mean || better_worst) {
                    self.nodes.p[i] = y;
                    moved += 1;
                    largest = largest.max((y - x).length() / h0);
                    break;
                }
            }
        }
        self.stats.flips += self.topo.legalize(&self.nodes.p);
        let polish = self.polish.as_mut().expect("polishing");
        polish.done += 1;
        self.stats.polish_sweeps += 1;
        self.stats.polish_moves += moved;
        self.last_tolp = largest;
        if polish.done < self.scene.params.polish_sweeps && moved > 0 {
            // The bars and the incidence follow the flips only after the last sweep (the
            // sweeps use the triangles alone); the sanity check sees them stale meanwhile.
            self.topo.inc_start.clear();
            self.topo.inc.clear();
            self.topo.bars.clear();
            return StepEvent::Moved {
                tolp: largest,
                retriangulated: false,
            };
        }
        // The final check: every triangle positive with q >= q_min, or the mesh before.
        let p = &self.nodes.p;
        let good = self.topo.t.iter().all(|t| {
            let (a, b, c) = (p[t[0] as usize], p[t[1] as usize], p[t[2] as usize]);
            let q = triangle_quality(a, b, c);
            signed_area(a, b, c) > 0.0 && (q >= q_floor || self.accepted_at_corner(*t, q))
        });
        let polish = self.polish.take().expect("polishing");
        if !good {
            self.nodes.p = polish.saved_p;
            self.topo.t = polish.saved_t;
            self.topo.nbr = polish.saved_nbr;
            self.stats.polish_undone = true;
        }
        self.nodes.p_tri.clone_from(&self.nodes.p);
        self.topo.bars_from_adjacency(n);
        self.state = State::Converged;
        StepEvent::Converged
    }
}
