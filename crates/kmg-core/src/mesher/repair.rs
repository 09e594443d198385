//! Step 5: the quality check once the smoothing converged. Inverted triangles send the run
//! back to Step 1; triangles below q_min are repaired ([`QualityFix`]): a flat triangle whose
//! wide free corner faces a boundary edge has that corner moved onto the boundary, any other
//! bad triangle is collapsed to its centre of mass; then the smoothing restarts. At a sharp
//! fixed corner ([`corner_bound`](super::corner_bound)) the triangles touching it are
//! accepted from the corner's bound, and the nodes of an accepted one are never collapsed
//! or moved.

use glam::DVec2;

use super::nodes::Role;
use super::polish::Polish;
use super::{Mesher, QualityFix, Retri, Schedule, State, StepEvent};
use crate::quality::{signed_area, triangle_quality};

/// Nodes (at least; 1 % of them on larger meshes) that the repairs after loose checks (tolp
/// above the settled tolerance) of one level may remove before the level settles to that
/// tolerance ahead of each further repair.
const LOSS_BEFORE_SETTLING: usize = 4;

/// The repairs of a level stop once they removed `1 / REPAIR_BUDGET_FRACTION` of its nodes
/// (of those it had before them), and at least `REPAIR_BUDGET_MIN` nodes (a small mesh,
/// e.g. the annulus scene at 3·h0 with 80 nodes, may need a dozen to reach q_min).
const REPAIR_BUDGET_FRACTION: usize = 7;

/// Polishes begun with triangles below q_min (first aid) per edit, before the repairs go on
/// without.
const FIRST_AID_TRIES: usize = 3;

/// The fewest nodes the repairs of a level may remove before they stop.
const REPAIR_BUDGET_MIN: usize = 16;

/// What Step 5's repairs of a level may still take, since the level started or the last
/// edit: the nodes they removed, and the polishes begun with triangles below q_min.
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct RepairBudget {
    /// Nodes removed by the repairs (collapses take more than they add).
    pub loss: usize,
    /// Polishes begun as first aid (at most [`FIRST_AID_TRIES`]).
    pub first_aid_tries: usize,
}

impl RepairBudget {
    /// Whether another first aid may be tried.
    fn first_aid_left(&self) -> bool {
        self.first_aid_tries < FIRST_AID_TRIES
    }

    /// Whether the repairs after loose checks took enough of the `n` nodes that the level
    /// settles to the tight tolerance before each further repair.
    fn settle_first(&self, n: usize) -> bool {
        self.loss >= LOSS_BEFORE_SETTLING.max(n / 100)
    }

    /// Whether the repairs took a seventh of the nodes (of the `n + loss` they had), at
    /// least [`REPAIR_BUDGET_MIN`]: no more repairs.
    fn spent(&self, n: usize) -> bool {
        self.loss >= ((n + self.loss) / REPAIR_BUDGET_FRACTION).max(REPAIR_BUDGET_MIN)
    }
}

impl Mesher {
    /// The worst triangle quality of the current triangulation (1 without triangles).
    pub(super) fn worst_quality(&self) -> f64 {
        let p = &self.nodes.p;
        self.topo
            .t
            .iter()
            .map(|t| triangle_quality(p[t[0] as usize], p[t[1] as usize], p[t[2] as usize]))
            .fold(1.0, f64::min)
    }

    /// Step 5: converged with every `q >= q_min`, or the repairs done this time.
    pub(super) fn quality_check(&mut self) -> StepEvent {
        let params = self.scene.params.clone();
        let n = self.nodes.len();
        let mut negative = 0;
        let mut bad: Vec<(f64, usize)> = Vec::new();
        // The nodes of the triangles accepted at sharp corners: kept as they are.
        let mut kept = vec![
            false;
            if self.stats.sharp_corners.is_empty() {
                0
            } else {
                n
            }
        ];
        for (k, t) in self.topo.t.iter().enumerate() {
            let (a, b, c) = (
                self.nodes.p[t[0] as usize],
                self.nodes.p[t[1] as usize],
                self.nodes.p[t[2] as usize],
            );
            if signed_area(a, b, c) <= 0.0 {
                negative += 1;
            } else {
                let q = triangle_quality(a, b, c);
                if !kept.is_empty() && self.accepted_at_corner(*t, q) {
                    for &v in t {
                        kept[v as usize] = true;
                    }
                } else if q < params.q_min {
                    bad.push((q, k));
                }
            }
        }
        if negative > 0 {
            self.need_retri = Retri::Full;
            return StepEvent::NegativeArea { count: negative };
        }
        // First aid (the multilevel schedule): triangles below q_min are polished before any
        // is repaired. The polish reaches qualities the force equilibrium does not (the hook's
        // worst triangle 0.58 at equilibrium, 0.82 polished), while each repair takes nodes
        // and the next equilibrium has new bad triangles (a q_min raised to 0.75 on the
        // converged hook eroded it from 1 506 to 1 303 nodes, q_min 0.31, in 2 500
        // iterations).
        let first_aid = !bad.is_empty()
            && !std::mem::take(&mut self.skip_first_aid)
            && self.budget.first_aid_left();
        if (bad.is_empty() || first_aid)
            && params.schedule == Schedule::Multilevel
            && params.polish_sweeps > 0
            && !self.polished
        {
            self.budget.first_aid_tries += usize::from(first_aid);
            let mut clock = super::profile::Clock::start();
            self.polish = Some(Polish::new(self, first_aid));
            self.polished = true;
            let event = self.polish_step();
            clock.lap(&mut self.profile.polish);
            return event;
        }
        if bad.is_empty() {
            self.state = State::Converged;
            return StepEvent::Converged;
        }
        // A loose check (the multilevel tolerance, or a capped level) sees triangles that are
        // still moving. A few repairs there are cheap; repeated ones erode the mesh (each
        // collapse takes two nodes, the sparser mesh is more strained, more triangles fall
        // below q_min: the hook at q_min 0.7 lost half its nodes in 179 rounds). So after
        // such rounds took 1 % of the nodes (`LOSS_BEFORE_SETTLING`) the level first settles
        // to the paper's `epsp`, uncapped, as the paper's schedule does, and repairs only
        // what is still bad then. The paper's own runs check at `epsp` already: unchanged.
        let loose = self.last_tolp >= self.settled_tolerance();
        if !self.level.settling && loose && self.budget.settle_first(n) {
            self.level.settling = true;
            self.level.moves_in_a_row = 0;
            return StepEvent::Moved {
                tolp: self.last_tolp,
                retriangulated: false,
            };
        }
        // The repair budget: a mesh that lost a seventh of its nodes to repairs is not repaired
        // further (each round would take more); the run ends with it, short of q_min. It holds
        // under the multilevel schedule and on levels that settle (a coarse level of it); the
        // paper's schedule repairs as the paper does.
        let budgeted = self.level.settling || params.schedule == Schedule::Multilevel;
        if budgeted && self.budget.spent(n) {
            self.state = State::Limit;
            self.stats.q_min_not_reached = true;
            // The best mesh a first aid left, where the repairs since made it worse.
            if let Some(best) = self.best.take()
                && best.0 > self.worst_quality()
            {
                let (_, nodes, topo) = *best;
                self.nodes = nodes;
                self.topo = topo;
                self.need_retri = Retri::No;
            }
            return StepEvent::IterationLimit;
        }
        bad.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        let worst_q = bad[0].0;
        let mut taken = vec![false; n];
        let mut dead = Vec::new();
        let mut added = Vec::new();
        let mut snapped = Vec::new();
        let mut repaired = 0;
        for &(_, k) in &bad {
            let t = self.topo.t[k];
            if t.iter().any(|&v| taken[v as usize]) {
                continue;
            }
            let free: Vec<u32> = t
                .iter()
                .copied()
                .filter(|&v| {
                    v as usize >= self.nodes.n_fixed
                        && !kept.get(v as usize).copied().unwrap_or(false)
                })
                .collect();
            if free.is_empty() {
                continue;
            }
            for &v in &t {
                taken[v as usize] = true;
            }
            repaired += 1;
            if !kept.is_empty()
                && let Some(corner) = self.sharp_corner_of(t)
            {
                // No room for a centre of mass in a sharp wedge: nodes go, none comes.
                dead.extend(self.corner_victims(corner, &free));
                continue;
            }
            if params.quality_fix == QualityFix::Repair
                && let Some((apex, target)) = self.cap_against_boundary(t)
                && !kept.get(apex).copied().unwrap_or(false)
            {
                snapped.push((apex, target));
                continue;
            }
            let c = (self.nodes.p[t[0] as usize]
                + self.nodes.p[t[1] as usize]
                + self.nodes.p[t[2] as usize])
                / 3.0;
            dead.extend(free.iter().map(|&v| v as usize));
            added.push(c);
            if params.quality_fix == QualityFix::Original {
                break;
            }
        }
        if repaired == 0 {
            // Every bad triangle has only fixed corners: nothing can be done; accept.
            self.state = State::Converged;
            return StepEvent::Converged;
        }
        self.budget.loss += dead.len().saturating_sub(added.len());
        for (apex, target) in snapped {
            self.nodes.p[apex] = target;
        }
        self.remove_nodes(&dead);
        for c in added {
            self.nodes.push_free(c);
        }
        self.stats.quality_fixes += 1;
        self.stats.repaired += repaired;
        self.need_retri = Retri::Full;
        StepEvent::QualityFix {
            triangles: repaired,
            worst_q,
        }
    }

    /// For a flat triangle whose widest corner is a free interior node facing two boundary
    /// nodes, the corner and its projection onto the boundary, if that projection falls
    /// between the two boundary nodes (so it splits the boundary edge they share).
    fn cap_against_boundary(&self, t: [u32; 3]) -> Option<(usize, DVec2)> {
        let pts = t.map(|v| self.nodes.p[v as usize]);
        // The widest corner is opposite the longest side (no trigonometry: portable bits).
        let side2 = |k: usize| (pts[(k + 1) % 3] - pts[(k + 2) % 3]).length_squared();
        let k = (0..3).max_by(|&a, &b| side2(a).total_cmp(&side2(b)))?;
        let apex = t[k] as usize;
        let (b0, b1) = (t[(k + 1) % 3] as usize, t[(k + 2) % 3] as usize);
        if apex < self.nodes.n_fixed
            || self.nodes.role[apex] != Role::Interior
            || self.nodes.role[b0] != Role::Boundary
            || self.nodes.role[b1] != Role::Boundary
        {
            return None;
        }
        // Law of cosines: the corner is wider than 100° when cos < cos 100°.
        let (u, w) = (pts[(k + 1) % 3] - pts[k], pts[(k + 2) % 3] - pts[k]);
        const COS_100_DEG: f64 = -0.173_648_177_666_930_3;
        if u.dot(w) >= COS_100_DEG * (u.length() * w.length()) {
            return None;
        }
        let target = self.project(self.nodes.p[apex], 1000.0 * self.deps, 20);
        let (a, b) = (self.nodes.p[b0], self.nodes.p[b1]);
        let ab = b - a;
        let s = (target - a).dot(ab) / ab.length_squared();
        let moved = (target - self.nodes.p[apex]).length();
        (s > 0.15 && s < 0.85 && moved < 0.5 * ab.length()).then_some((apex, target))
    }
}
