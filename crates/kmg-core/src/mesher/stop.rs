//! Step 4: the termination criterion (tolp, the largest interior move relative to the
//! desired length) and the retriangulation criterion (tolr, the largest move since the last
//! triangulation), and, once converged, the check that no node drifted outside.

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
        if self.settling {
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
        let mut tolp: f64 = 0.0;
        if params.relative_stop {
            // Each node's move against its own desired edge length (the largest of its bars'),
            // never looser than against h0 where the mesh is finest.
            let h_min = self.bar.h.iter().copied().fold(f64::INFINITY, f64::min);
            for i in self.nodes.n_fixed..n {
                if self.nodes.role[i] == Role::Interior {
                    let range =
                        self.topo.inc_start[i] as usize..self.topo.inc_start[i + 1] as usize;
                    let h = self.topo.inc[range]
                        .iter()
                        .map(|&(k, _)| self.bar.h[k as usize])
                        .fold(h_min, f64::max);
                    tolp = tolp.max((self.nodes.force[i] * params.dt).length() / (h0 * h / h_min));
                }
            }
        } else {
            for i in self.nodes.n_fixed..n {
                if self.nodes.role[i] == Role::Interior {
                    tolp = tolp.max((self.nodes.force[i] * params.dt).length() / h0);
                }
            }
        }
        self.last_tolp = tolp;
        let mut tolr: f64 = 0.0;
        for (a, b) in self.nodes.p.iter().zip(&self.nodes.p_tri) {
            tolr = tolr.max((*a - *b).length_squared());
        }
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
