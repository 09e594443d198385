//! Step 4: the termination criterion (tolp, the largest interior move relative to the
//! desired length) and the retriangulation criterion (tolr, the largest move since the last
//! triangulation), and, once converged, the check that no node drifted outside.

use super::forces::CHUNK;
use super::nodes::Role;
use super::{Mesher, Retri, StepEvent};

impl Mesher {
    /// The tolerance on tolp that ends the smoothing: [`Params::stop_tolerance`], or the
    /// [`settled_tolerance`](Self::settled_tolerance) while the level settles before a repair
    /// (see `repair`).
    ///
    /// [`Params::stop_tolerance`]: super::Params::stop_tolerance
    pub(super) fn stop_tolerance(&self) -> f64 {
        let params = &self.scene.params;
        if self.level.settling {
            params.stop_tolerance().min(self.settled_tolerance())
        } else {
            params.stop_tolerance()
        }
    }

    /// The tolerance of a settled mesh: the paper's `epsp`, or a quarter of
    /// `multilevel_epsp` where that is tighter (a coarse level of the multilevel start runs
    /// the paper's schedule at `epsp = multilevel_epsp`). A Step 5 check at a larger tolp is
    /// a loose one (the mesh still moves).
    pub(super) fn settled_tolerance(&self) -> f64 {
        let params = &self.scene.params;
        params.epsp.min(0.25 * params.multilevel_epsp)
    }

    /// Step 4: returns tolp (also kept as [`Mesher::last_tolp`]) and asks for a flip pass
    /// when some node moved more than `flip_fraction · epsr · h0` since the last one.
    pub(super) fn termination_measure(&mut self) -> f64 {
        let params = &self.scene.params;
        let h0 = self.scene.h0;
        let n = self.nodes.len();
        // tolp over the interior nodes, tolr (the largest move since the last
        // triangulation) over all: maxima, the same in any order, so chunks on threads
        // give the same bits.
        let relative = params.relative_stop;
        let (dt, h_min) = (params.dt, self.bar.h_min);
        let (n_fixed, nodes, node_h) = (self.nodes.n_fixed, &self.nodes, &self.bar.node_h);
        let chunk = |c: usize| {
            let (mut tolp, mut tolr): (f64, f64) = (0.0, 0.0);
            #[allow(clippy::needless_range_loop)] // five arrays at one index
            for i in c * CHUNK..((c + 1) * CHUNK).min(n) {
                tolr = tolr.max((nodes.p[i] - nodes.p_tri[i]).length_squared());
                if i < n_fixed || nodes.role[i] != Role::Interior {
                    continue;
                }
                let mv = (nodes.force[i] * dt).length();
                tolp = tolp.max(if relative {
                    // Each node's move against its own desired edge length (the largest of
                    // its bars', from the force gather), never looser than against h0 where
                    // the mesh is finest.
                    let h = node_h[i].max(h_min);
                    mv / (h0 * h / h_min)
                } else {
                    mv / h0
                });
            }
            (tolp, tolr)
        };
        let chunks = n.div_ceil(CHUNK);
        let parts: Vec<(f64, f64)> = if params.parallelism.is_parallel() {
            use rayon::prelude::*;
            (0..chunks).into_par_iter().map(chunk).collect()
        } else {
            (0..chunks).map(chunk).collect()
        };
        let (tolp, tolr) = parts
            .iter()
            .fold((0.0f64, 0.0f64), |a, b| (a.0.max(b.0), a.1.max(b.1)));
        self.last_tolp = tolp;
        if tolr.sqrt() / h0 > params.epsr * params.flip_fraction {
            self.need_retri = self.need_retri.max(Retri::Flip);
        }
        tolp
    }

    /// Nodes that drifted outside between rebuilds: brought back by the next rebuild.
    pub(super) fn nodes_outside(&mut self) -> Option<StepEvent> {
        let outside = self.outside_from(&self.nodes.p, self.nodes.n_fixed).len();
        if outside > 0 {
            self.need_retri = Retri::Full;
            return Some(StepEvent::NodesOutside { count: outside });
        }
        None
    }
}
