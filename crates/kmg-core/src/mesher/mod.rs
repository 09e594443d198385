//! Algorithm 1 of the paper as a state machine the caller drives: [`Mesher::step`] performs
//! exactly one iteration and says what happened; [`Mesher::run`] steps to the end.
//!
//! The mesher never draws, prints, sleeps or writes files. Between steps a caller may move,
//! add or remove fixed points and change α, q_min and the force law; the next step takes the
//! change into account without restarting from scratch.
//!
//! One module per concern, in the order of the paper:
//! - [`scene`] — what the mesher is given: [`Scene`], [`Params`], [`ForceLaw`], [`QualityFix`];
//! - [`event`] — what it reports: [`StepEvent`], [`RunStats`], [`MeshResult`];
//! - `nodes` — positions, roles (`Role`), frozen flags and forces (`Nodes`);
//! - `topology` — triangles, neighbours, bars, incidence, Lawson's `legalize` and the
//!   `sanity_check` run after every step in debug and test builds (`Topology`);
//! - [`cancel`] — Step 0 that can be cancelled, with progress ([`Mesher::new_cancellable`]);
//! - `start` — Step 0 (hexagonal grid, rejection) and the multilevel start ([`Mesher::new`]);
//! - `triangulate` — Step 1: Delaunay rebuilds with spade, or edge flips in between;
//! - `forces` — Step 2: bar lengths, the force kernel, the move, edge splitting;
//! - `boundary` — Step 3: boundary nodes projected back onto the boundary;
//! - `stop` — Step 4: the termination and retriangulation criteria;
//! - `repair` — Step 5: the quality check and the repair of triangles below q_min;
//! - `polish`, `flips` — the multilevel schedule's quality polish and its edge flips;
//! - `resize` — node count changes after α changed;
//! - `edits` — live edits between steps (fixed points, α, q_min, force law);
//! - `set_geometry` — a new domain between steps ([`Mesher::set_geometry`]);
//! - `finish` — [`Mesher::mesh`]: the final, always valid, mesh;
//! - [`profile`] — the stage timers of `kmg bench --profile` ([`LevelProfile`]);
//! - [`corner_bound`] — sharp fixed corners (graded, accepted, reported) and lost parts.

use glam::DVec2;

use crate::error::MeshError;
use crate::quality::triangle_quality;

mod boundary;
pub mod cancel;
pub mod corner_bound;
mod edits;
pub mod event;
mod finish;
mod flips;
mod forces;
mod nodes;
mod polish;
pub mod profile;
mod repair;
mod resize;
pub mod scene;
mod set_geometry;
mod start;
mod stop;
mod topology;
mod triangulate;

pub use corner_bound::SharpCorner;
pub use event::{MeshResult, RunStats, StepEvent};
pub use forces::exp_neg;
pub use scene::{
    ForceLaw, MULTILEVEL_COARSEST, MULTILEVEL_SMALLEST, Params, QualityFix, Scene, Schedule,
};

use forces::BarData;
use nodes::Nodes;
use profile::Clock;
pub use profile::LevelProfile;
use start::Size;
use topology::Topology;

/// At most this many triangles repaired at once by a capped level's check count as a few:
/// one move, not ten, before the next check ([`Mesher::step`]).
const FEW_REPAIRS: usize = 8;

/// Repair rounds of a level (since its start or the last edit) followed by one move only.
const QUICK_REPAIRS: usize = 3;

/// What the next retriangulation must do.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
enum Retri {
    No,
    /// Nodes moved far: restore the Delaunay property by edge flips if the triangulation is
    /// still valid (no inverted triangle), else rebuild.
    Flip,
    /// The node set changed: rebuild with spade.
    Full,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum State {
    Running,
    Converged,
    Limit,
}

/// A level of the schedule (the paper's has one) and its counters since it started, the node
/// set changed, a repair or an edit ([`Level::restart`]).
#[derive(Clone, Debug, Default)]
struct Level {
    /// This level's number (1 = the coarsest) and the number of levels.
    number: usize,
    of: usize,
    /// Smoothing iterations in a row after which this level counts as settled
    /// ([`Params::multilevel_max_iterations`] under [`Schedule::Multilevel`]; 0: no limit).
    cap: usize,
    /// `Moved` steps of the smoothing in a row.
    moves_in_a_row: usize,
    /// Repair rounds followed by one move only.
    quick_repairs: usize,
    /// Whether this level settles to `epsp`, uncapped, before Step 5 repairs (see `repair`).
    settling: bool,
}

impl Level {
    /// The counters start over (the level started, or an edit).
    fn restart(&mut self) {
        self.moves_in_a_row = 0;
        self.quick_repairs = 0;
        self.settling = false;
    }

    /// Whether the capped level has moved enough in a row to count as settled, after one
    /// more move.
    fn capped(&self) -> bool {
        self.cap > 0 && !self.settling && self.moves_in_a_row + 1 >= self.cap
    }

    /// The counters after a step of this level that ended with `event`.
    fn after(&mut self, event: StepEvent) {
        match event {
            StepEvent::Moved { .. } => {}
            // Nodes brought back inside or a retriangulation: a few more moves, not a new
            // count, before the capped level is checked again.
            StepEvent::NodesOutside { .. } | StepEvent::NegativeArea { .. } => {
                self.moves_in_a_row = self.moves_in_a_row.min(self.cap.saturating_sub(5));
            }
            // A few repaired triangles at a capped level: one move (the retriangulation
            // around them) and the check again. More moves of the whole level let other
            // boundary triangles, slowly flattened by the smoothing, fall below q_min in
            // turn. Many repairs at once, or repairs again and again (a raised q_min),
            // reshape whole regions: those settle in 10 moves before the next check, or the
            // repairs erode the mesh.
            StepEvent::QualityFix { triangles, .. } => {
                let quick = triangles <= FEW_REPAIRS && self.quick_repairs < QUICK_REPAIRS;
                let settle = if quick { 1 } else { 10 };
                self.quick_repairs += usize::from(quick);
                self.moves_in_a_row = self.moves_in_a_row.min(self.cap.saturating_sub(settle));
            }
            _ => self.moves_in_a_row = 0,
        }
    }
}

/// The steppable mesh generator.
pub struct Mesher {
    scene: Scene,
    size: Size,
    geps: f64,
    deps: f64,
    nodes: Nodes,
    topo: Topology,
    /// Per-bar scratch of the force step.
    bar: BarData,
    need_retri: Retri,
    /// The multilevel schedule's local fixes between rebuilds (boundary capture, inverted
    /// triangles undone, the flips' centroid rule): on its finest level and on its coarse
    /// levels (those that share its size), not under the paper's schedule (pinned bits).
    local_fixes: bool,
    /// Step 0's grid points inside the domain (for the node count a new size function asks
    /// for); computed when first asked for on a level that starts from a coarser one.
    grid_inside: std::sync::OnceLock<Vec<DVec2>>,
    /// A node count to move to, after the size function changed.
    resize_to: Option<usize>,
    resize_rounds: usize,
    /// Flip-based retriangulations since the last full rebuild.
    flips_since_full: usize,
    state: State,
    stats: RunStats,
    /// Iteration of the start or of the last split.
    split_base: usize,
    last_tolp: f64,
    last_event: Option<StepEvent>,
    /// The quality polish in progress ([`Schedule::Multilevel`]).
    polish: Option<polish::Polish>,
    /// Whether the polish ran since the last edit.
    polished: bool,
    /// Whether the next check goes straight to the repair (the polish just failed to lift
    /// the triangles below q_min).
    skip_first_aid: bool,
    /// The best mesh a first aid left since the last edit (its worst quality, nodes and
    /// triangulation): what a run stopped by the repair budget returns if the repairs
    /// only made it worse.
    best: Option<Box<(f64, nodes::Nodes, topology::Topology)>>,
    /// The coarser level being smoothed before this one starts (a multilevel start): each
    /// step goes to it until it is over, then one step refines it 1 → 4 into this level's
    /// start. This level's size function and grid are ready; its nodes are only the fixed
    /// points meanwhile.
    coarse: Option<Box<Mesher>>,
    /// This level's place among the levels and its counters since it started.
    level: Level,
    /// What Step 5's repairs may still take since the level started or the last edit.
    budget: repair::RepairBudget,
    /// This level's stage timers, and those of the coarser levels already over.
    profile: LevelProfile,
    profile_done: Vec<LevelProfile>,
}

impl Mesher {
    /// The scene being meshed (with the fixed points and parameters as currently set).
    pub fn scene(&self) -> &Scene {
        &self.scene
    }
    /// Current node positions (fixed points first). Before the first step: the Step 0 nodes.
    pub fn points(&self) -> &[DVec2] {
        &self.current().nodes.p
    }
    /// The triangles of the current triangulation (empty before the first step).
    pub fn triangles(&self) -> &[[u32; 3]] {
        &self.current().topo.t
    }
    /// The unique edges of the current triangulation.
    pub fn edges(&self) -> &[[u32; 2]] {
        &self.current().topo.bars
    }
    /// The boundary nodes of the current triangulation.
    pub fn boundary_nodes(&self) -> &[u32] {
        &self.current().topo.boundary
    }
    /// Number of fixed points (the first nodes).
    pub fn n_fixed(&self) -> usize {
        self.nodes.n_fixed
    }
    /// Iterations performed so far, the coarse levels' included: each step that does work
    /// counts one (a refinement into the next level is the step that ends the coarser one).
    pub fn iteration(&self) -> usize {
        self.stats.iterations + self.stats.coarse_iterations
    }
    /// The level being smoothed (1 = the coarsest) and the number of levels (1 unless the
    /// start is multilevel).
    pub fn level(&self) -> (usize, usize) {
        (self.current().level.number, self.level.of)
    }
    /// Step 0's grid points inside the domain, at this level's h0 (computed on first use
    /// where Step 0 did not need them: a level that starts from a coarser one).
    fn grid_inside(&self) -> &[DVec2] {
        self.grid_inside.get_or_init(|| {
            let s = &self.scene;
            crate::geometry_grid::start_grid_size(s.bbox, s.h0)
                .and_then(|(nx, ny)| {
                    start::hex_grid_inside(&*s.geometry, s.bbox, s.h0, nx, ny, self.geps)
                })
                .unwrap_or_default()
        })
    }
    /// The level whose mesh is current: the coarsest level still running, or this one.
    fn current(&self) -> &Mesher {
        let mut m = self;
        while let Some(c) = &m.coarse {
            m = c;
        }
        m
    }
    /// Counters of the run so far.
    pub fn stats(&self) -> &RunStats {
        &self.stats
    }
    /// The stage timers of every level so far, the coarsest first (see [`LevelProfile`]).
    pub fn profile(&self) -> Vec<LevelProfile> {
        let mut all = match &self.coarse {
            Some(c) => c.profile(),
            None => self.profile_done.clone(),
        };
        let mut own = self.profile.clone();
        own.level = self.level.number;
        own.nodes = self.nodes.len();
        all.push(own);
        all
    }
    /// Whether the run converged.
    pub fn converged(&self) -> bool {
        self.state == State::Converged
    }
    /// Whether the run is over (converged or at the iteration limit).
    pub fn finished(&self) -> bool {
        self.state != State::Running
    }
    /// The tolp of the last move.
    pub fn last_tolp(&self) -> f64 {
        self.current().last_tolp
    }
    /// The event of the last step.
    pub fn last_event(&self) -> Option<StepEvent> {
        self.last_event
    }
    /// The approximate medial axis (empty unless the size function is geometry-based).
    pub fn medial_axis(&self) -> &[DVec2] {
        match &self.size {
            Size::Geometric(g, _) => g.medial_axis(),
            _ => &[],
        }
    }
    /// The address of each level's compiled size field, this level first, then the coarse
    /// levels not yet meshed (0 for a uniform size): equal addresses are one field compiled
    /// once and shared. For tests.
    #[doc(hidden)]
    pub fn size_field_ids(&self) -> Vec<usize> {
        let mut ids = Vec::new();
        let mut m = Some(self);
        while let Some(l) = m {
            ids.push(match &l.size {
                Size::Uniform => 0,
                Size::Geometric(g, _) => std::sync::Arc::as_ptr(g) as *const () as usize,
                Size::Custom(f, _) => std::sync::Arc::as_ptr(f) as *const () as usize,
            });
            m = l.coarse.as_deref();
        }
        ids
    }
    /// The size function at `p`.
    pub fn size_at(&self, p: DVec2) -> f64 {
        self.size.at(p)
    }
    /// The quality of every current triangle.
    pub fn qualities(&self) -> Vec<f64> {
        let m = self.current();
        m.topo
            .t
            .iter()
            .map(|t| {
                triangle_quality(
                    m.nodes.p[t[0] as usize],
                    m.nodes.p[t[1] as usize],
                    m.nodes.p[t[2] as usize],
                )
            })
            .collect()
    }

    /// The stage the run is in, in words, for a live view: "coarse level k of L" (a level
    /// of the multilevel start being smoothed), "refining to level k of L" (just refined 1 → 4),
    /// "smoothing", "quality polish: sweep k of n" ([`Schedule::Multilevel`]) or the end.
    pub fn stage(&self) -> String {
        let m = self.current();
        let nodes = m.nodes.len();
        if matches!(m.last_event, Some(StepEvent::LevelRefined { .. })) {
            return format!(
                "refining to level {} of {}: {nodes} nodes (the coarse nodes and edge midpoints)",
                m.level.number, self.level.of
            );
        }
        if m.level.number < self.level.of {
            return format!(
                "coarse level {} of {}: smoothing ({nodes} nodes)",
                m.level.number, self.level.of
            );
        }
        let of = if self.level.of > 1 {
            format!("level {} of {}, ", self.level.number, self.level.of)
        } else {
            String::new()
        };
        match (&self.polish, self.state) {
            (Some(p), _) => format!(
                "quality polish: sweep {} of {}",
                p.done, self.scene.params.polish_sweeps
            ),
            (None, State::Converged) if self.stats.polish_sweeps > 0 => format!(
                "done: polished ({} sweeps, {} moves{})",
                self.stats.polish_sweeps,
                self.stats.polish_moves,
                if self.stats.polish_undone {
                    "; undone: the polished mesh failed the check"
                } else {
                    ""
                }
            ),
            (None, State::Converged) => "done: converged".to_owned(),
            (None, State::Limit) => "done: stopped at the iteration limit".to_owned(),
            (None, State::Running) => format!("smoothing ({of}Steps 1–5, {nodes} nodes)"),
        }
    }

    /// Performs one iteration of Algorithm 1 and says what happened. After the run is over it
    /// returns the final event again without doing anything.
    pub fn step(&mut self) -> Result<StepEvent, MeshError> {
        let event = self.step_inner()?;
        // A coarse level's step counts for that level only (it keeps its own counts).
        if self.coarse.is_none() {
            self.level.after(event);
        }
        #[cfg(debug_assertions)]
        if self.coarse.is_none() {
            self.sanity_check();
        }
        self.last_event = Some(event);
        Ok(event)
    }

    /// The paper's Steps 1–5, each in its own module; a step that changes the node set
    /// (resize, split, repair) ends the iteration early.
    fn step_inner(&mut self) -> Result<StepEvent, MeshError> {
        // A coarse level first (multilevel start): its steps until it is over, then the
        // refinement 1 → 4 into this level.
        if let Some(c) = self.coarse.as_deref_mut() {
            let event = match c.step() {
                Ok(event) => event,
                Err(MeshError::Cancelled { during }) => {
                    return Err(MeshError::Cancelled { during });
                }
                // A coarse level too coarse for the domain: this level from Step 0 instead.
                Err(_) => {
                    self.stats.coarse_iterations = c.stats.iterations + c.stats.coarse_iterations;
                    self.profile_done = c.profile();
                    self.start_without_coarse_levels()?;
                    return self.step_inner();
                }
            };
            self.stats.coarse_iterations = c.stats.iterations + c.stats.coarse_iterations;
            self.stats
                .level_iterations
                .clone_from(&c.stats.level_iterations);
            self.stats.level_iterations.push(c.stats.iterations);
            if !event.is_final() {
                return Ok(event);
            }
            let mut clock = Clock::start();
            let event = self.refine_level();
            clock.lap(&mut self.profile.start);
            return event;
        }
        if let Some(event) = self.check_finished()? {
            return Ok(event);
        }
        self.stats.iterations += 1;
        self.profile.iterations += 1;
        let mut clock = Clock::start();
        // After convergence, the quality polish of the multilevel schedule.
        if self.polish.is_some() {
            let event = self.polish_step();
            clock.lap(&mut self.profile.polish);
            return Ok(event);
        }
        self.profile.node_iterations += self.nodes.len() as u64;
        // Step 1: retriangulate (full rebuild or edge flips) when asked to.
        let retriangulated = self.need_retri != Retri::No;
        if retriangulated {
            let rebuilds = self.stats.rebuilds;
            self.retriangulate()?;
            if self.stats.rebuilds > rebuilds {
                self.profile.rebuilds += 1;
                clock.lap(&mut self.profile.rebuild);
            } else {
                self.profile.flip_passes += 1;
                clock.lap(&mut self.profile.flips);
            }
        }
        // Step 2: bar lengths; pending resizing or edge splitting; forces and the move.
        let scale = self.measure_bars();
        clock.lap(&mut self.profile.bars);
        if let Some(event) = self.resize_if_asked(scale) {
            clock.lap(&mut self.profile.other);
            return Ok(event);
        }
        if let Some(event) = self.split_long_edges(scale) {
            clock.lap(&mut self.profile.other);
            return Ok(event);
        }
        clock.lap(&mut self.profile.other);
        self.move_nodes(scale);
        clock.lap(&mut self.profile.forces);
        // Step 3: boundary nodes back onto the boundary.
        self.project_boundary();
        clock.lap(&mut self.profile.projection);
        // Step 4: termination (tolp) and retriangulation (tolr) criteria.
        let tolp = self.termination_measure();
        if tolp >= self.stop_tolerance() && !self.level.capped() {
            self.level.moves_in_a_row += 1;
            clock.lap(&mut self.profile.stop);
            return Ok(StepEvent::Moved {
                tolp,
                retriangulated,
            });
        }
        let outside = self.nodes_outside();
        clock.lap(&mut self.profile.stop);
        if let Some(event) = outside {
            return Ok(event);
        }
        // Step 5: quality check, repair below q_min.
        // (The polish a check begins counts as polish.)
        let polish_before = self.profile.polish;
        let event = self.quality_check();
        let mut check = 0.0;
        clock.lap(&mut check);
        self.profile.repair += check - (self.profile.polish - polish_before);
        Ok(event)
    }

    /// The final event again once the run is over; at the iteration limit, the final
    /// triangulation made current first.
    fn check_finished(&mut self) -> Result<Option<StepEvent>, MeshError> {
        match self.state {
            State::Converged => return Ok(Some(StepEvent::Converged)),
            State::Limit => return Ok(Some(StepEvent::IterationLimit)),
            State::Running => {}
        }
        if self.stats.iterations >= self.scene.params.iter_max {
            self.state = State::Limit;
            if !self.triangulation_current() {
                self.need_retri = Retri::Full;
                self.retriangulate()?;
            }
            return Ok(Some(StepEvent::IterationLimit));
        }
        Ok(None)
    }

    /// Panics if the node or triangulation structures are inconsistent (debug and test
    /// builds, after every step).
    #[cfg(debug_assertions)]
    fn sanity_check(&self) {
        if let Err(e) = self
            .nodes
            .sanity_check()
            .and_then(|()| self.topo.sanity_check(self.nodes.len(), &self.nodes.role))
        {
            panic!(
                "mesher sanity check failed after iteration {}: {e}",
                self.stats.iterations
            );
        }
    }

    /// Reorders nodes: new node `k` is old node `order[k]`, or `new_point` where `u32::MAX`.
    /// Triangles and bars are remapped (those touching a dropped node are dropped).
    fn apply_order(&mut self, order: &[u32], new_point: Option<DVec2>) {
        let map = self.nodes.reorder(order, new_point);
        self.topo.remap(&map);
    }

    /// The level's counters and the repair budget start over (the level starts anew).
    fn restart_counters(&mut self) {
        self.level.restart();
        self.budget = repair::RepairBudget::default();
    }

    /// After an edit: the counters, the budget and the first aid start over (the polish may
    /// run again, and the best mesh of the old scene is forgotten).
    fn restart_repairs(&mut self) {
        self.restart_counters();
        self.polished = false;
        self.skip_first_aid = false;
        self.best = None;
    }

    /// Removes the nodes `victims` (any order), keeping the others in order.
    fn remove_nodes(&mut self, victims: &[usize]) {
        let order = self.nodes.order_without(victims);
        self.apply_order(&order, None);
    }

    /// Steps until the run is over and returns the mesh.
    pub fn run(&mut self) -> Result<MeshResult, MeshError> {
        while !self.step()?.is_final() {}
        self.result()
    }

    /// [`Mesher::result`], the mesher given up: its scratch (bar data, incidence, the
    /// polish's state, the best mesh kept for the repair budget) is freed before the mesh is
    /// built, so the peak memory of a large run is the mesher's or the mesh's, not both. The
    /// same mesh as [`Mesher::result`].
    pub fn into_result(mut self) -> Result<MeshResult, MeshError> {
        if self.coarse.is_none() {
            self.bar = BarData::default();
            self.polish = None;
            self.best = None;
            self.grid_inside = std::sync::OnceLock::new();
            self.topo.bars = Vec::new();
            self.topo.inc = Vec::new();
            self.topo.inc_start = Vec::new();
        }
        self.result()
    }

    /// The mesh and the counters of the run so far.
    pub fn result(&self) -> Result<MeshResult, MeshError> {
        let mesh = self.mesh()?;
        corner_bound::check_named_parts(&mesh, &*self.scene.geometry, self.scene.h0)?;
        Ok(MeshResult {
            mesh,
            converged: self.converged(),
            stats: self.stats.clone(),
        })
    }
}

/// Meshes a scene: [`Mesher::new`] then [`Mesher::run`].
pub fn generate(scene: Scene) -> Result<MeshResult, MeshError> {
    Mesher::new(scene)?.run()
}
