//! What the mesher reports: the [`StepEvent`] of each step, the counters of a run
//! ([`RunStats`]) and the final [`MeshResult`].

use serde::{Deserialize, Serialize};

use crate::mesh::Mesh;

/// What one call of [`Mesher::step`](crate::mesher::Mesher::step) did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum StepEvent {
    /// Nodes moved (Step 2–4); `tolp` is the largest interior move over h0 (over the node's
    /// own relative size with [`Params::relative_stop`](crate::mesher::Params::relative_stop)).
    Moved {
        /// Largest interior move / h0.
        tolp: f64,
        /// Whether this iteration started with a Delaunay retriangulation.
        retriangulated: bool,
    },
    /// Edges longer than the split threshold got a midpoint each; the next step retriangulates.
    EdgesSplit {
        /// How many edges were split.
        count: usize,
    },
    /// The smoothing converged but some triangle had non-positive area: retriangulate, go on.
    NegativeArea {
        /// How many triangles.
        count: usize,
    },
    /// The size function changed ([`Mesher::set_alpha`](crate::mesher::Mesher::set_alpha)): nodes were added at the midpoints
    /// of the longest interior edges or merged at the shortest ones, moving the node count
    /// towards the density Step 0 would give the new size function; the next step
    /// retriangulates.
    Resized {
        /// Nodes added.
        added: usize,
        /// Nodes removed.
        removed: usize,
    },
    /// The smoothing converged but some node lies outside the domain: they are brought back
    /// and the nodes retriangulated.
    NodesOutside {
        /// How many nodes.
        count: usize,
    },
    /// The smoothing converged but triangles were below q_min: they were repaired (see
    /// [`QualityFix`](crate::mesher::QualityFix)) and the smoothing restarts.
    QualityFix {
        /// How many triangles were repaired.
        triangles: usize,
        /// The worst quality found.
        worst_q: f64,
    },
    /// A level of the multilevel start was over: its mesh was refined 1 → 4 (its nodes and
    /// its edge midpoints, boundary midpoints projected onto the boundary) into the start of
    /// level `level` of `of`, and triangulated; the next steps smooth that level.
    LevelRefined {
        /// The level now started (1 = the coarsest; `of` is the finest).
        level: usize,
        /// The number of levels.
        of: usize,
        /// Its node count.
        nodes: usize,
    },
    /// Converged with every triangle at `q >= q_min`: the mesh is final.
    Converged,
    /// The iteration limit was reached: the mesh is returned as it is, `converged: false`.
    IterationLimit,
}

impl StepEvent {
    /// Whether the run is over.
    pub fn is_final(&self) -> bool {
        matches!(self, StepEvent::Converged | StepEvent::IterationLimit)
    }
}

/// The outcome of a whole run.
#[derive(Clone, Debug)]
pub struct MeshResult {
    /// The mesh.
    pub mesh: Mesh,
    /// Whether the smoothing converged with every `q >= q_min`.
    pub converged: bool,
    /// Counters of the run.
    pub stats: RunStats,
}

/// Counters of a run.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RunStats {
    /// Iterations performed on the finest level (the polish sweeps included; the coarse
    /// levels' are `coarse_iterations`).
    pub iterations: usize,
    /// Retriangulations (full Delaunay rebuilds and edge-flip passes).
    pub retriangulations: usize,
    /// Full Delaunay rebuilds with spade.
    pub rebuilds: usize,
    /// Edge flips done by the flip passes.
    pub flips: usize,
    /// Iterations spent on the coarser levels of a multilevel start (`Params::coarse_levels`).
    pub coarse_iterations: usize,
    /// Edge-splitting passes.
    pub splits: usize,
    /// Quality-fix passes.
    pub quality_fixes: usize,
    /// Triangles repaired by the quality fixes.
    pub repaired: usize,
    /// Sweeps of the quality polish ([`Schedule::Multilevel`](crate::mesher::Schedule)).
    pub polish_sweeps: usize,
    /// Node moves the polish kept.
    pub polish_moves: usize,
    /// Whether the polished mesh failed the final check, so the mesh before it was kept.
    pub polish_undone: bool,
    /// Coarse levels of the multilevel start.
    pub coarse_levels: usize,
    /// Whether Step 5's repairs stopped short of q_min: they had removed a seventh of the
    /// nodes, so the run ended (as at the iteration limit, `converged: false`) with the mesh
    /// it had rather than erode it further. A coarse level's is not counted.
    #[serde(default)]
    pub q_min_not_reached: bool,
    /// Iterations of each coarse level of the multilevel start, the coarsest first (the
    /// finest level's are `iterations`).
    #[serde(default)]
    pub level_iterations: Vec<usize>,
    /// The fixed corners too sharp for q_min: meshed graded towards them, the triangles
    /// touching them accepted from their bound's fraction (see [`corner_bound`](super::corner_bound)).
    #[serde(default)]
    pub sharp_corners: Vec<super::corner_bound::SharpCorner>,
}

impl MeshResult {
    /// The fixed corners too sharp for q_min, each with its angle and quality bound.
    pub fn sharp_corners(&self) -> &[super::corner_bound::SharpCorner] {
        &self.stats.sharp_corners
    }
}
