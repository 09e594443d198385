//! Algorithm 1 of the paper as a state machine the caller drives: [`Mesher::step`] performs
//! exactly one iteration and says what happened; [`Mesher::run`] steps to the end.
//!
//! The mesher never draws, prints, sleeps or writes files. Between steps a caller may move,
//! add or remove fixed points and change α, q_min and the force law; the next step takes the
//! change into account without restarting from scratch.

use std::sync::Arc;

use glam::DVec2;
use rand_core::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;
use serde::{Deserialize, Serialize};

use crate::delaunay::TrianglesWithNeighbours;
use crate::error::MeshError;
use crate::geometry::{BBox, Distance};
use crate::mesh::Mesh;
use crate::projection;
use crate::quality::{signed_area, triangle_quality};
use crate::size::{GeometricSize, SizeEval, SizeField, SizeFunction};

/// The bar force law of the smoothing step, as a function of the normalised length `L`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum ForceLaw {
    /// `F = (1 - L⁴) exp(-L⁴) / L` along the edge vector (the paper's default).
    #[default]
    BossenHeckbert,
    /// `F = max(1 - L, 0) / L` along the edge vector (distmesh).
    PerssonStrang,
}

/// What the quality check (Step 5) does with triangles below `q_min`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum QualityFix {
    /// Repair every bad triangle that shares no node with a worse one, at once: a flat
    /// triangle whose wide-angled free corner faces a boundary edge has that corner moved onto
    /// the boundary (it splits the boundary edge); any other bad triangle is collapsed to its
    /// centre of mass.
    #[default]
    Repair,
    /// The original code: collapse only the worst triangle to its centre of mass.
    Original,
}

/// The parameters of Algorithm 1, with the original `kmg2d.m` defaults.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
#[serde(deny_unknown_fields)]
pub struct Params {
    /// `Fscale`: desired lengths are this much longer than the mean (1.2).
    pub fscale: f64,
    /// `dt`, the time step (0.1).
    pub dt: f64,
    /// `epsp`: stop when the largest interior move is below `epsp·h0` (0.005).
    pub epsp: f64,
    /// `epsr`: retriangulate when a node moved more than `epsr·h0` since the last one (0.5).
    pub epsr: f64,
    /// The iteration limit (5000); reaching it is not an error.
    pub iter_max: usize,
    /// `m`: nodes slower than `dt·epsp` are frozen after `m·N` iterations (5).
    pub freeze_after: f64,
    /// The prescribed minimum quality (0.5).
    pub q_min: f64,
    /// Edges longer than this normalised length are split (1.5).
    pub split_threshold: f64,
    /// The force law.
    pub force: ForceLaw,
    /// What the quality check does.
    pub quality_fix: QualityFix,
    /// Seed of the rejection step's random numbers (PCG-64 MCG).
    pub seed: u64,
    /// Medial-axis threshold on `|∇d|` for the geometry-based size (0.99; the paper says 0.9).
    pub ma_threshold: f64,
    /// How the geometry-based size is evaluated.
    pub size_eval: SizeEval,
    /// Project boundary midpoints of 6-node meshes onto the curved boundary (false).
    pub curved_midpoints: bool,
    /// Retriangulations between full Delaunay rebuilds: the others restore the Delaunay
    /// property by edge flips on the current triangulation (much cheaper; 1 = always rebuild,
    /// as the original code does). A rebuild also happens whenever a triangle is inverted or
    /// the node set changed.
    pub rebuild_every: usize,
    /// Flip passes happen when a node moved more than `flip_fraction · epsr · h0` since the
    /// last retriangulation (1: the original schedule; smaller values flip more often, which
    /// keeps triangles from inverting but was measured slower on the paper's cases).
    pub flip_fraction: f64,
    /// A multilevel start instead of Step 0's random nodes: mesh at `2·h0` (recursively,
    /// this many levels), then start from its nodes plus its edge midpoints. 0 (the default)
    /// is the paper's Step 0.
    pub coarse_levels: usize,
    /// Spread the per-edge and per-node work over threads with rayon. The result is identical
    /// to the sequential one, bit for bit.
    pub parallel: bool,
    /// Stop when every interior node's move is below `epsp` times its own desired edge length
    /// relative to the finest, so coarse regions need not settle to a fraction of the finest
    /// edges' length (the default; measured 2–3× fewer iterations on graded meshes at the same
    /// node count and guaranteed q_min). `false` is the paper's `max |Δp| / h0 < epsp`; both are
    /// the same for a uniform size function.
    pub relative_stop: bool,
}

impl Default for Params {
    fn default() -> Self {
        Self {
            fscale: 1.2,
            dt: 0.1,
            epsp: 0.005,
            epsr: 0.5,
            iter_max: 5000,
            freeze_after: 5.0,
            q_min: 0.5,
            split_threshold: 1.5,
            force: ForceLaw::BossenHeckbert,
            quality_fix: QualityFix::Repair,
            seed: 0,
            ma_threshold: 0.99,
            size_eval: SizeEval::Grid,
            curved_midpoints: false,
            rebuild_every: 16,
            flip_fraction: 1.0,
            coarse_levels: 0,
            parallel: false,
            relative_stop: true,
        }
    }
}

impl Params {
    /// Sets `q_min`.
    pub fn with_q_min(mut self, q_min: f64) -> Self {
        self.q_min = q_min;
        self
    }
    /// Sets the seed.
    pub fn with_seed(mut self, seed: u64) -> Self {
        self.seed = seed;
        self
    }
    /// Sets the force law.
    pub fn with_force(mut self, force: ForceLaw) -> Self {
        self.force = force;
        self
    }
    /// Sets the iteration limit.
    pub fn with_iter_max(mut self, iter_max: usize) -> Self {
        self.iter_max = iter_max;
        self
    }
    /// Sets the quality-fix strategy.
    pub fn with_quality_fix(mut self, fix: QualityFix) -> Self {
        self.quality_fix = fix;
        self
    }
    /// Sets how the geometry-based size is evaluated.
    pub fn with_size_eval(mut self, eval: SizeEval) -> Self {
        self.size_eval = eval;
        self
    }

    /// Checks every parameter's range (what [`Mesher::new`] checks).
    pub fn check(&self) -> Result<(), MeshError> {
        let range = |name: &'static str, value: f64, ok: bool, why: &'static str| {
            if ok && value.is_finite() {
                Ok(())
            } else {
                Err(MeshError::BadParameter { name, value, why })
            }
        };
        range("fscale", self.fscale, self.fscale > 0.0, "must be > 0")?;
        range("dt", self.dt, self.dt > 0.0, "must be > 0")?;
        range("epsp", self.epsp, self.epsp > 0.0, "must be > 0")?;
        range("epsr", self.epsr, self.epsr > 0.0, "must be > 0")?;
        range(
            "q_min",
            self.q_min,
            (0.0..1.0).contains(&self.q_min),
            "must be in [0, 1)",
        )?;
        range(
            "split_threshold",
            self.split_threshold,
            self.split_threshold > 1.0,
            "must be > 1",
        )?;
        range(
            "freeze_after",
            self.freeze_after,
            self.freeze_after >= 0.0,
            "must be >= 0",
        )?;
        range(
            "ma_threshold",
            self.ma_threshold,
            self.ma_threshold > 0.0,
            "must be > 0",
        )?;
        Ok(())
    }
}

/// Everything a mesh needs: geometry, size function, h0, bbox, fixed points and parameters.
#[derive(Clone)]
pub struct Scene {
    /// The domain `d < 0`.
    pub geometry: Arc<dyn Distance>,
    /// The relative size function.
    pub size: SizeFunction,
    /// The reference edge length.
    pub h0: f64,
    /// A box containing the domain.
    pub bbox: BBox,
    /// Points that are nodes of the mesh and never move.
    pub fixed: Vec<DVec2>,
    /// Algorithm parameters.
    pub params: Params,
}

impl Scene {
    /// A scene with uniform size, no fixed points and default parameters.
    pub fn new(geometry: impl Distance + 'static, h0: f64, bbox: BBox) -> Self {
        Self {
            geometry: Arc::new(geometry),
            size: SizeFunction::Uniform,
            h0,
            bbox,
            fixed: Vec::new(),
            params: Params::default(),
        }
    }
    /// Sets the size function.
    pub fn with_size(mut self, size: SizeFunction) -> Self {
        self.size = size;
        self
    }
    /// Sets the fixed points.
    pub fn with_fixed(mut self, fixed: &[[f64; 2]]) -> Self {
        self.fixed = fixed.iter().map(|a| DVec2::new(a[0], a[1])).collect();
        self
    }
    /// Sets the parameters.
    pub fn with_params(mut self, params: Params) -> Self {
        self.params = params;
        self
    }
    /// Sets h0.
    pub fn with_h0(mut self, h0: f64) -> Self {
        self.h0 = h0;
        self
    }
}

/// What one call of [`Mesher::step`] did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum StepEvent {
    /// Nodes moved (Step 2–4); `tolp` is the largest interior move over h0 (over the node's
    /// own relative size with [`Params::relative_stop`]).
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
    /// The size function changed ([`Mesher::set_alpha`]): nodes were added at the midpoints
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
    /// [`QualityFix`]) and the smoothing restarts.
    QualityFix {
        /// How many triangles were repaired.
        triangles: usize,
        /// The worst quality found.
        worst_q: f64,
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
    /// Iterations performed.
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
}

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

/// The compiled size function.
enum Size {
    Uniform,
    Geometric(Box<GeometricSize>),
    Custom(Arc<dyn SizeField>),
}

impl Size {
    #[inline]
    fn at(&self, p: DVec2) -> f64 {
        match self {
            Size::Uniform => 1.0,
            Size::Geometric(g) => g.size(p),
            Size::Custom(f) => f.size(p),
        }
    }
}

/// Upper bound on the number of points of the initial grid.
const MAX_GRID_POINTS: u64 = 60_000_000;

/// The steppable mesh generator.
pub struct Mesher {
    scene: Scene,
    size: Size,
    geps: f64,
    deps: f64,
    /// Node positions; the first `n_fixed` are the fixed points.
    p: Vec<DVec2>,
    n_fixed: usize,
    /// Positions at the last triangulation.
    p_tri: Vec<DVec2>,
    t: Vec<[u32; 3]>,
    bars: Vec<[u32; 2]>,
    boundary: Vec<u32>,
    /// Per node: 0 unused, 1 interior, 2 boundary.
    role: Vec<u8>,
    frozen: Vec<bool>,
    force: Vec<DVec2>,
    /// Per bar: its vector `p[a] - p[b]`, length, and size at its midpoint (scratch).
    bar_vec: Vec<DVec2>,
    bar_len: Vec<f64>,
    bar_h: Vec<f64>,
    /// Per bar: the bar force vector on its first node (scratch).
    bar_force: Vec<DVec2>,
    /// Node-to-bar incidence in CSR form: bars of node i are `inc[inc_start[i]..inc_start[i+1]]`,
    /// each with its sign (+1 for the bar's first node).
    inc_start: Vec<u32>,
    inc: Vec<(u32, f64)>,
    need_retri: Retri,
    /// Step 0's grid points inside the domain (for the node count a new size function asks for).
    grid_inside: Vec<DVec2>,
    /// A node count to move to, after the size function changed.
    resize_to: Option<usize>,
    resize_rounds: usize,
    /// Neighbour triangle across each local edge of `t` (u32::MAX on the boundary).
    nbr: Vec<[u32; 3]>,
    /// Flip-based retriangulations since the last full rebuild.
    flips_since_full: usize,
    state: State,
    stats: RunStats,
    /// Iteration of the start or of the last split.
    split_base: usize,
    last_tolp: f64,
    last_event: Option<StepEvent>,
}

impl Mesher {
    /// Checks the scene and performs Step 0: the hexagonal grid, the rejection method and the
    /// fixed points. No triangulation yet: the first [`Mesher::step`] does it.
    pub fn new(scene: Scene) -> Result<Self, MeshError> {
        let h0 = scene.h0;
        if !(h0.is_finite() && h0 > 0.0) {
            return Err(MeshError::BadH0(h0));
        }
        let bb = scene.bbox;
        let corners_ok = bb.min.iter().chain(&bb.max).all(|x| x.is_finite());
        if !corners_ok || bb.min[0] >= bb.max[0] || bb.min[1] >= bb.max[1] {
            return Err(MeshError::BadBBox {
                min: bb.min,
                max: bb.max,
            });
        }
        scene.params.check()?;
        let size = bb.size();
        let nx = (size.x / h0 + 1e-9).floor() as u64 + 1;
        let ny = (size.y / (h0 * 3f64.sqrt() / 2.0) + 1e-9).floor() as u64 + 1;
        if nx.saturating_mul(ny) > MAX_GRID_POINTS {
            return Err(MeshError::TooManyPoints {
                h0,
                points: nx.saturating_mul(ny),
                limit: MAX_GRID_POINTS,
            });
        }
        let geps = 0.001 * h0;
        let deps = f64::EPSILON.sqrt() * h0;
        let geometry = scene.geometry.clone();
        for (index, &f) in scene.fixed.iter().enumerate() {
            let d = geometry.distance(f);
            if !f.is_finite() || !(d <= geps) {
                return Err(MeshError::FixedPointOutside {
                    index,
                    x: f.x,
                    y: f.y,
                    d,
                });
            }
        }
        let compiled = match &scene.size {
            SizeFunction::Uniform => Size::Uniform,
            SizeFunction::Geometric { alpha } => {
                if !(alpha.is_finite() && *alpha > 0.0) {
                    return Err(MeshError::BadParameter {
                        name: "alpha",
                        value: *alpha,
                        why: "must be > 0",
                    });
                }
                Size::Geometric(Box::new(GeometricSize::new(
                    geometry.clone(),
                    bb,
                    h0,
                    *alpha,
                    scene.params.ma_threshold,
                    &scene.fixed,
                    scene.params.size_eval,
                )?))
            }
            SizeFunction::Custom(f) => Size::Custom(f.clone()),
        };
        // Step 0: the hexagonal grid.
        let dy = h0 * 3f64.sqrt() / 2.0;
        let mut grid = Vec::new();
        for j in 0..ny {
            let shift = if j % 2 == 1 { h0 / 2.0 } else { 0.0 };
            for i in 0..nx {
                grid.push(DVec2::new(
                    bb.min[0] + i as f64 * h0 + shift,
                    bb.min[1] + j as f64 * dy,
                ));
            }
        }
        let mut d = Vec::new();
        geometry.distance_many(&grid, &mut d);
        if let Some(k) = d.iter().position(|x| x.is_nan()) {
            return Err(MeshError::BadDistance {
                value: d[k],
                x: grid[k].x,
                y: grid[k].y,
            });
        }
        let inside: Vec<DVec2> = grid
            .iter()
            .zip(&d)
            .filter(|(_, d)| **d < geps)
            .map(|(p, _)| *p)
            .collect();
        if !inside.iter().any(|&p| geometry.distance(p) < 0.0) {
            return Err(MeshError::EmptyDomain { h0 });
        }
        let mut r0 = Vec::with_capacity(inside.len());
        for &p in &inside {
            let h = compiled.at(p);
            if !(h.is_finite() && h > 0.0) {
                return Err(MeshError::BadSize {
                    value: h,
                    x: p.x,
                    y: p.y,
                });
            }
            r0.push(1.0 / (h * h));
        }
        let r_max = r0.iter().copied().fold(0.0, f64::max);
        let mut rng = Pcg64Mcg::seed_from_u64(scene.params.seed);
        let mut p: Vec<DVec2> = scene.fixed.clone();
        let mut coarse_stats = None;
        // De-duplicate the fixed points themselves (within geps), keeping the first.
        let mut n_fixed = 0;
        let mut fixed_unique: Vec<DVec2> = Vec::new();
        for &f in &p {
            if fixed_unique.iter().all(|&g| (g - f).length() > geps) {
                fixed_unique.push(f);
            }
            n_fixed += 1;
        }
        if fixed_unique.len() != n_fixed {
            return Err(MeshError::BadParameter {
                name: "fixed points",
                value: (n_fixed - fixed_unique.len()) as f64,
                why: "two fixed points coincide (closer than 0.001·h0)",
            });
        }
        p.truncate(n_fixed);
        if scene.params.coarse_levels > 0 {
            // A better start: mesh at 2·h0, then put a node at every edge midpoint (boundary
            // midpoints projected onto the boundary), as one regular refinement would.
            let mut coarse = scene.clone();
            coarse.h0 = 2.0 * h0;
            coarse.params.coarse_levels -= 1;
            let mut m = Mesher::new(coarse)?;
            while !m.step()?.is_final() {}
            let mut st = m.stats.clone();
            st.iterations += st.coarse_iterations;
            coarse_stats = Some(st);
            p.extend_from_slice(&m.p[m.n_fixed..]);
            let tol = 1000.0 * deps;
            for (ti, (t, nb)) in m.t.iter().zip(&m.nbr).enumerate() {
                for k in 0..3 {
                    if nb[k] == u32::MAX || (nb[k] as usize) > ti {
                        let mid = (m.p[t[k] as usize] + m.p[t[(k + 1) % 3] as usize]) * 0.5;
                        p.push(if nb[k] == u32::MAX {
                            m.project(mid, tol, 20)
                        } else {
                            mid
                        });
                    }
                }
            }
            // Coarse nodes that are in no triangle are not kept.
            let mut used = vec![false; m.p.len()];
            for t in &m.t {
                for &v in t {
                    used[v as usize] = true;
                }
            }
            let keep: Vec<bool> = (0..p.len())
                .map(|i| i < n_fixed || i >= m.p.len() || used[i])
                .collect();
            let mut i = 0;
            p.retain(|_| {
                i += 1;
                keep[i - 1]
            });
        } else {
            for (q, r) in inside.iter().zip(&r0) {
                let u = uniform(&mut rng);
                if u < r / r_max && scene.fixed.iter().all(|&f| (f - *q).length() > geps) {
                    p.push(*q);
                }
            }
        }
        let n = p.len();
        Ok(Self {
            size: compiled,
            geps,
            deps,
            p_tri: vec![DVec2::splat(f64::INFINITY); n],
            role: vec![0; n],
            frozen: vec![false; n],
            force: vec![DVec2::ZERO; n],
            bar_vec: Vec::new(),
            bar_len: Vec::new(),
            bar_h: Vec::new(),
            bar_force: Vec::new(),
            inc_start: Vec::new(),
            inc: Vec::new(),
            p,
            n_fixed,
            t: Vec::new(),
            bars: Vec::new(),
            boundary: Vec::new(),
            need_retri: Retri::Full,
            grid_inside: inside,
            resize_to: None,
            resize_rounds: 0,
            nbr: Vec::new(),
            flips_since_full: 0,
            state: State::Running,
            stats: RunStats {
                coarse_iterations: coarse_stats.map_or(0, |s| s.iterations),
                ..RunStats::default()
            },
            split_base: 0,
            last_tolp: f64::INFINITY,
            last_event: None,
            scene,
        })
    }

    /// The scene being meshed (with the fixed points and parameters as currently set).
    pub fn scene(&self) -> &Scene {
        &self.scene
    }
    /// Current node positions (fixed points first). Before the first step: the Step 0 nodes.
    pub fn points(&self) -> &[DVec2] {
        &self.p
    }
    /// The triangles of the current triangulation (empty before the first step).
    pub fn triangles(&self) -> &[[u32; 3]] {
        &self.t
    }
    /// The unique edges of the current triangulation.
    pub fn edges(&self) -> &[[u32; 2]] {
        &self.bars
    }
    /// The boundary nodes of the current triangulation.
    pub fn boundary_nodes(&self) -> &[u32] {
        &self.boundary
    }
    /// Number of fixed points (the first nodes).
    pub fn n_fixed(&self) -> usize {
        self.n_fixed
    }
    /// Iterations performed so far.
    pub fn iteration(&self) -> usize {
        self.stats.iterations
    }
    /// Counters of the run so far.
    pub fn stats(&self) -> &RunStats {
        &self.stats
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
        self.last_tolp
    }
    /// The event of the last step.
    pub fn last_event(&self) -> Option<StepEvent> {
        self.last_event
    }
    /// The approximate medial axis (empty unless the size function is geometry-based).
    pub fn medial_axis(&self) -> &[DVec2] {
        match &self.size {
            Size::Geometric(g) => g.medial_axis(),
            _ => &[],
        }
    }
    /// The size function at `p`.
    pub fn size_at(&self, p: DVec2) -> f64 {
        self.size.at(p)
    }
    /// The quality of every current triangle.
    pub fn qualities(&self) -> Vec<f64> {
        self.t
            .iter()
            .map(|t| {
                triangle_quality(
                    self.p[t[0] as usize],
                    self.p[t[1] as usize],
                    self.p[t[2] as usize],
                )
            })
            .collect()
    }

    /// Changes α of the geometry-based size function; a no-op error for other size functions.
    pub fn set_alpha(&mut self, alpha: f64) -> Result<(), MeshError> {
        if !(alpha.is_finite() && alpha > 0.0) {
            return Err(MeshError::BadParameter {
                name: "alpha",
                value: alpha,
                why: "must be > 0",
            });
        }
        match &mut self.size {
            Size::Geometric(g) => {
                g.set_alpha(alpha);
                self.scene.size = SizeFunction::Geometric { alpha };
                self.resize_to = Some(self.expected_nodes());
                self.resize_rounds = 0;
                self.reopen();
                Ok(())
            }
            _ => Err(MeshError::BadParameter {
                name: "alpha",
                value: alpha,
                why: "the size function is not geometry-based",
            }),
        }
    }

    /// The node count Step 0 gives the current size function on average: the fixed points
    /// plus, for each inside grid point, its keep probability `(h_min / h)²`.
    pub fn expected_nodes(&self) -> usize {
        let h: Vec<f64> = self.grid_inside.iter().map(|&p| self.size.at(p)).collect();
        let h_min = h.iter().copied().fold(f64::INFINITY, f64::min);
        let kept: f64 = h.iter().map(|&x| (h_min / x) * (h_min / x)).sum();
        self.n_fixed + kept.round() as usize
    }

    /// Changes q_min; a converged run re-checks its quality at the next step.
    pub fn set_q_min(&mut self, q_min: f64) -> Result<(), MeshError> {
        let mut params = self.scene.params.clone();
        params.q_min = q_min;
        params.check()?;
        self.scene.params = params;
        self.reopen();
        Ok(())
    }

    /// Changes the force law.
    pub fn set_force(&mut self, force: ForceLaw) {
        self.scene.params.force = force;
        self.reopen();
    }

    /// Changes the iteration limit.
    pub fn set_iter_max(&mut self, iter_max: usize) {
        self.scene.params.iter_max = iter_max;
        if self.state == State::Limit && self.stats.iterations < iter_max {
            self.state = State::Running;
        }
    }

    fn check_inside(&self, index: usize, p: DVec2) -> Result<(), MeshError> {
        let d = self.scene.geometry.distance(p);
        if !p.is_finite() || !(d <= self.geps) {
            return Err(MeshError::FixedPointOutside {
                index,
                x: p.x,
                y: p.y,
                d,
            });
        }
        if let Some(j) = self.p[..self.n_fixed]
            .iter()
            .enumerate()
            .position(|(j, &q)| j != index && (q - p).length() <= self.geps)
        {
            return Err(MeshError::BadParameter {
                name: "fixed point",
                value: j as f64,
                why: "coincides with another fixed point",
            });
        }
        Ok(())
    }

    /// Moves fixed point `index` to `p`; refused if `p` lies outside the domain.
    pub fn move_fixed_point(&mut self, index: usize, p: DVec2) -> Result<(), MeshError> {
        if index >= self.n_fixed {
            return Err(MeshError::NoSuchFixedPoint {
                index,
                count: self.n_fixed,
            });
        }
        self.check_inside(index, p)?;
        self.p[index] = p;
        self.scene.fixed[index] = p;
        // Free nodes that the point ran over are removed so that no two nodes coincide.
        let geps = self.geps;
        let victims: Vec<usize> = (self.n_fixed..self.p.len())
            .filter(|&i| (self.p[i] - p).length() <= geps)
            .collect();
        if !victims.is_empty() {
            self.remove_nodes(&victims);
        }
        self.need_retri = Retri::Full;
        self.reopen();
        Ok(())
    }

    /// Adds a fixed point at `p` (it becomes fixed point number `n_fixed`); returns its index.
    pub fn add_fixed_point(&mut self, p: DVec2) -> Result<usize, MeshError> {
        self.check_inside(usize::MAX, p)?;
        let idx = self.n_fixed;
        // Remove free nodes too close to it, then insert at `idx` and shift the others.
        let geps = self.geps;
        let victims: Vec<usize> = (self.n_fixed..self.p.len())
            .filter(|&i| (self.p[i] - p).length() <= geps)
            .collect();
        if !victims.is_empty() {
            self.remove_nodes(&victims);
        }
        let n = self.p.len();
        let mut order: Vec<u32> = (0..n as u32).collect();
        order.insert(idx, u32::MAX);
        self.apply_order(&order, Some(p));
        self.n_fixed += 1;
        self.scene.fixed.push(p);
        self.need_retri = Retri::Full;
        self.reopen();
        Ok(idx)
    }

    /// Removes fixed point `index`: its node stays as a free node.
    pub fn remove_fixed_point(&mut self, index: usize) -> Result<(), MeshError> {
        if index >= self.n_fixed {
            return Err(MeshError::NoSuchFixedPoint {
                index,
                count: self.n_fixed,
            });
        }
        let n = self.p.len();
        let mut order: Vec<u32> = (0..n as u32).filter(|&i| i as usize != index).collect();
        order.insert(self.n_fixed - 1, index as u32);
        self.apply_order(&order, None);
        self.n_fixed -= 1;
        self.scene.fixed.remove(index);
        self.need_retri = Retri::Full;
        self.reopen();
        Ok(())
    }

    /// The index of the fixed point nearest to `p` within `radius`, if any.
    pub fn fixed_point_near(&self, p: DVec2, radius: f64) -> Option<usize> {
        (0..self.n_fixed)
            .map(|i| (i, (self.p[i] - p).length()))
            .filter(|&(_, d)| d <= radius)
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(i, _)| i)
    }

    fn reopen(&mut self) {
        if self.state == State::Converged
            || (self.state == State::Limit && self.stats.iterations < self.scene.params.iter_max)
        {
            self.state = State::Running;
        }
        self.frozen.iter_mut().for_each(|f| *f = false);
        self.split_base = self.stats.iterations;
    }

    /// Reorders nodes: new node `k` is old node `order[k]`, or `new_point` where `u32::MAX`.
    /// Triangles and bars are remapped (those touching a dropped node are dropped).
    fn apply_order(&mut self, order: &[u32], new_point: Option<DVec2>) {
        let old_n = self.p.len();
        let mut map = vec![u32::MAX; old_n];
        for (k, &o) in order.iter().enumerate() {
            if o != u32::MAX {
                map[o as usize] = k as u32;
            }
        }
        let pick = |v: &Vec<DVec2>, fill: DVec2| {
            order
                .iter()
                .map(|&o| if o == u32::MAX { fill } else { v[o as usize] })
                .collect()
        };
        let np = new_point.unwrap_or(DVec2::ZERO);
        self.p = pick(&self.p, np);
        self.p_tri = pick(&self.p_tri, DVec2::splat(f64::INFINITY));
        self.force = vec![DVec2::ZERO; order.len()];
        self.frozen = vec![false; order.len()];
        self.role = order
            .iter()
            .map(|&o| {
                if o == u32::MAX {
                    0
                } else {
                    self.role[o as usize]
                }
            })
            .collect();
        self.t = self
            .t
            .iter()
            .filter_map(|t| {
                let m = [map[t[0] as usize], map[t[1] as usize], map[t[2] as usize]];
                (!m.contains(&u32::MAX)).then_some(m)
            })
            .collect();
        self.bars = self
            .bars
            .iter()
            .filter_map(|b| {
                let m = [map[b[0] as usize], map[b[1] as usize]];
                (!m.contains(&u32::MAX)).then_some(m)
            })
            .collect();
        // Triangle indices changed: the adjacency is rebuilt at the next (full) retriangulation.
        self.nbr.clear();
        self.inc.clear();
        self.inc_start.clear();
        self.boundary = self
            .boundary
            .iter()
            .filter_map(|&b| (map[b as usize] != u32::MAX).then_some(map[b as usize]))
            .collect();
    }

    fn remove_nodes(&mut self, victims: &[usize]) {
        let mut dead = vec![false; self.p.len()];
        for &v in victims {
            dead[v] = true;
        }
        let order: Vec<u32> = (0..self.p.len() as u32)
            .filter(|&i| !dead[i as usize])
            .collect();
        self.apply_order(&order, None);
    }

    /// Performs one iteration of Algorithm 1 and says what happened. After the run is over it
    /// returns the final event again without doing anything.
    pub fn step(&mut self) -> Result<StepEvent, MeshError> {
        let event = self.step_inner()?;
        self.last_event = Some(event);
        Ok(event)
    }

    fn step_inner(&mut self) -> Result<StepEvent, MeshError> {
        match self.state {
            State::Converged => return Ok(StepEvent::Converged),
            State::Limit => return Ok(StepEvent::IterationLimit),
            State::Running => {}
        }
        if self.stats.iterations >= self.scene.params.iter_max {
            self.state = State::Limit;
            if !self.triangulation_current() {
                self.need_retri = Retri::Full;
                self.retriangulate()?;
            }
            return Ok(StepEvent::IterationLimit);
        }
        self.stats.iterations += 1;
        let h0 = self.scene.h0;
        let retriangulated = self.need_retri != Retri::No;
        if retriangulated {
            self.retriangulate()?;
        }
        let params = self.scene.params.clone();
        let n = self.p.len();

        // Step 2: bar lengths and forces.
        let (sum_l2, sum_h2) = self.measure_bars();
        let scale = params.fscale * (sum_l2 / sum_h2).sqrt();
        if let Some(target) = self.resize_to.take() {
            let (added, removed) = self.resize(target, scale);
            if added + removed > 0 {
                // Again after the retriangulation, until nothing changes (at most 8 rounds).
                self.resize_rounds += 1;
                if self.resize_rounds < 8 {
                    self.resize_to = Some(target);
                }
                self.need_retri = Retri::Full;
                return Ok(StepEvent::Resized { added, removed });
            }
        }
        // Edge splitting after N iterations since the start (or the last split).
        if self.stats.iterations > self.split_base + n {
            let long: Vec<usize> = (0..self.bars.len())
                .filter(|&i| self.bar_len[i] / (self.bar_h[i] * scale) > params.split_threshold)
                .collect();
            if !long.is_empty() {
                for &i in &long {
                    let b = self.bars[i];
                    let m = (self.p[b[0] as usize] + self.p[b[1] as usize]) * 0.5;
                    self.p.push(m);
                    self.p_tri.push(DVec2::splat(f64::INFINITY));
                    self.role.push(0);
                    self.frozen.push(false);
                    self.force.push(DVec2::ZERO);
                }
                self.split_base = self.stats.iterations;
                self.stats.splits += 1;
                self.need_retri = Retri::Full;
                return Ok(StepEvent::EdgesSplit { count: long.len() });
            }
        }
        self.assemble_forces(scale, params.force);
        for f in &mut self.force[..self.n_fixed] {
            *f = DVec2::ZERO;
        }
        let freeze = self.stats.iterations as f64 > params.freeze_after * n as f64;
        let vmin = params.dt * params.epsp * h0;
        for i in self.n_fixed..n {
            if self.frozen[i] {
                self.force[i] = DVec2::ZERO;
                continue;
            }
            let dp = self.force[i] * params.dt;
            if freeze && self.role[i] != 0 && dp.length() < vmin {
                self.frozen[i] = true;
            }
            self.p[i] += dp;
        }

        // Step 3: project boundary nodes onto the boundary.
        let tol = 1000.0 * self.deps;
        for k in 0..self.boundary.len() {
            let i = self.boundary[k] as usize;
            if i >= self.n_fixed {
                self.p[i] = self.project(self.p[i], tol, 10);
            }
        }

        // Step 4: termination and retriangulation criteria.
        let mut tolp: f64 = 0.0;
        if params.relative_stop {
            // Each node's move against its own desired edge length (the largest of its bars'),
            // never looser than against h0 where the mesh is finest.
            let h_min = self.bar_h.iter().copied().fold(f64::INFINITY, f64::min);
            for i in self.n_fixed..n {
                if self.role[i] == 1 {
                    let range = self.inc_start[i] as usize..self.inc_start[i + 1] as usize;
                    let h = self.inc[range]
                        .iter()
                        .map(|&(k, _)| self.bar_h[k as usize])
                        .fold(h_min, f64::max);
                    tolp = tolp.max((self.force[i] * params.dt).length() / (h0 * h / h_min));
                }
            }
        } else {
            for i in self.n_fixed..n {
                if self.role[i] == 1 {
                    tolp = tolp.max((self.force[i] * params.dt).length() / h0);
                }
            }
        }
        self.last_tolp = tolp;
        let mut tolr: f64 = 0.0;
        for (a, b) in self.p.iter().zip(&self.p_tri) {
            tolr = tolr.max((*a - *b).length_squared());
        }
        if tolr.sqrt() / h0 > params.epsr * params.flip_fraction {
            self.need_retri = self.need_retri.max(Retri::Flip);
        }
        if tolp >= params.epsp {
            return Ok(StepEvent::Moved {
                tolp,
                retriangulated,
            });
        }

        // Nodes that drifted outside between rebuilds: bring them back and go to Step 1.
        let outside = (self.n_fixed..n)
            .filter(|&i| self.scene.geometry.distance(self.p[i]) > self.geps)
            .count();
        if outside > 0 {
            self.need_retri = Retri::Full;
            return Ok(StepEvent::NodesOutside { count: outside });
        }
        // Step 5: quality check.
        let mut negative = 0;
        let mut bad: Vec<(f64, usize)> = Vec::new();
        for (k, t) in self.t.iter().enumerate() {
            let (a, b, c) = (
                self.p[t[0] as usize],
                self.p[t[1] as usize],
                self.p[t[2] as usize],
            );
            if signed_area(a, b, c) <= 0.0 {
                negative += 1;
            } else {
                let q = triangle_quality(a, b, c);
                if q < params.q_min {
                    bad.push((q, k));
                }
            }
        }
        if negative > 0 {
            self.need_retri = Retri::Full;
            return Ok(StepEvent::NegativeArea { count: negative });
        }
        if bad.is_empty() {
            if retriangulated || self.t.is_empty() {
                // Converged on a fresh triangulation: final.
            }
            self.state = State::Converged;
            return Ok(StepEvent::Converged);
        }
        bad.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        let worst_q = bad[0].0;
        let mut taken = vec![false; n];
        let mut dead = Vec::new();
        let mut added = Vec::new();
        let mut snapped = Vec::new();
        let mut repaired = 0;
        for &(_, k) in &bad {
            let t = self.t[k];
            if t.iter().any(|&v| taken[v as usize]) {
                continue;
            }
            let free: Vec<u32> = t
                .iter()
                .copied()
                .filter(|&v| v as usize >= self.n_fixed)
                .collect();
            if free.is_empty() {
                continue;
            }
            for &v in &t {
                taken[v as usize] = true;
            }
            repaired += 1;
            if params.quality_fix == QualityFix::Repair
                && let Some((apex, target)) = self.cap_against_boundary(t)
            {
                snapped.push((apex, target));
                continue;
            }
            let c = (self.p[t[0] as usize] + self.p[t[1] as usize] + self.p[t[2] as usize]) / 3.0;
            dead.extend(free.iter().map(|&v| v as usize));
            added.push(c);
            if params.quality_fix == QualityFix::Original {
                break;
            }
        }
        if repaired == 0 {
            // Every bad triangle has only fixed corners: nothing can be done; accept.
            self.state = State::Converged;
            return Ok(StepEvent::Converged);
        }
        for (apex, target) in snapped {
            self.p[apex] = target;
        }
        self.remove_nodes(&dead);
        for c in added {
            self.p.push(c);
            self.p_tri.push(DVec2::splat(f64::INFINITY));
            self.role.push(0);
            self.frozen.push(false);
            self.force.push(DVec2::ZERO);
        }
        self.stats.quality_fixes += 1;
        self.stats.repaired += repaired;
        self.need_retri = Retri::Full;
        Ok(StepEvent::QualityFix {
            triangles: repaired,
            worst_q,
        })
    }

    /// Moves the node count towards `target`: splits the longest interior edges (relative to
    /// their desired length) or merges the two ends of the shortest ones (a free end goes; a
    /// free interior survivor moves to the midpoint), at most one change per node. Returns
    /// (added, removed).
    fn resize(&mut self, target: usize, scale: f64) -> (usize, usize) {
        let n = self.p.len();
        let rel: Vec<f64> = (0..self.bars.len())
            .map(|i| self.bar_len[i] / (self.bar_h[i] * scale))
            .collect();
        let mut used = vec![false; n];
        // Where the mesh is too dense for the new size (edges under half their desired
        // length) nodes merge; where too sparse (over 1.25) edges split; then the count is
        // moved towards the target with the next shortest or longest edges.
        let mut by_len: Vec<usize> = (0..self.bars.len()).collect();
        by_len.sort_by(|&a, &b| rel[a].total_cmp(&rel[b]).then(a.cmp(&b)));
        let mut dead = Vec::new();
        let mut moved = Vec::new();
        let mut added = Vec::new();
        let try_merge = |i: usize,
                         used: &mut Vec<bool>,
                         dead: &mut Vec<usize>,
                         moved: &mut Vec<(usize, DVec2)>| {
            let [a, b] = self.bars[i].map(|v| v as usize);
            if used[a] || used[b] || (a < self.n_fixed && b < self.n_fixed) {
                return;
            }
            used[a] = true;
            used[b] = true;
            let (keep, gone) = if a < self.n_fixed {
                (a, b)
            } else if b < self.n_fixed {
                (b, a)
            } else {
                (a.min(b), a.max(b))
            };
            if keep >= self.n_fixed && self.role[keep] != 2 && self.role[gone] != 2 {
                moved.push((keep, (self.p[a] + self.p[b]) * 0.5));
            }
            dead.push(gone);
        };
        let try_split = |i: usize, used: &mut Vec<bool>, added: &mut Vec<DVec2>| {
            let [a, b] = self.bars[i].map(|v| v as usize);
            // Not a boundary edge: its midpoint would sit on the chord, off the boundary.
            if used[a] || used[b] || (self.role[a] == 2 && self.role[b] == 2) {
                return;
            }
            used[a] = true;
            used[b] = true;
            added.push((self.p[a] + self.p[b]) * 0.5);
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
            self.p[k] = q;
        }
        for m in &added {
            self.p.push(*m);
            self.p_tri.push(DVec2::splat(f64::INFINITY));
            self.role.push(0);
            self.frozen.push(false);
            self.force.push(DVec2::ZERO);
        }
        dead.sort_unstable();
        self.remove_nodes(&dead);
        (added.len(), dead.len())
    }

    /// Fills the bar scratch buffers and returns `(Σ L², Σ h²)`, summed per fixed-size chunk
    /// and then over chunks in order, so the parallel and sequential paths agree bit for bit.
    fn measure_bars(&mut self) -> (f64, f64) {
        const CHUNK: usize = 2048;
        let nb = self.bars.len();
        self.bar_vec.resize(nb, DVec2::ZERO);
        self.bar_len.resize(nb, 0.0);
        self.bar_h.resize(nb, 0.0);
        let p = &self.p;
        let size = &self.size;
        let bars = &self.bars;
        type Chunk<'a> = (
            ((&'a [[u32; 2]], &'a mut [DVec2]), &'a mut [f64]),
            &'a mut [f64],
        );
        let work = |(((bars, vec), len), hh): Chunk<'_>| {
            let (mut l2, mut h2) = (0.0, 0.0);
            for i in 0..bars.len() {
                let (pa, pb) = (p[bars[i][0] as usize], p[bars[i][1] as usize]);
                let v = pa - pb;
                let l = v.length();
                let h = size.at((pa + pb) * 0.5);
                vec[i] = v;
                len[i] = l;
                hh[i] = h;
                l2 += l * l;
                h2 += h * h;
            }
            (l2, h2)
        };
        let partials: Vec<(f64, f64)> = if self.scene.params.parallel {
            use rayon::prelude::*;
            bars.par_chunks(CHUNK)
                .zip(self.bar_vec.par_chunks_mut(CHUNK))
                .zip(self.bar_len.par_chunks_mut(CHUNK))
                .zip(self.bar_h.par_chunks_mut(CHUNK))
                .map(work)
                .collect()
        } else {
            bars.chunks(CHUNK)
                .zip(self.bar_vec.chunks_mut(CHUNK))
                .zip(self.bar_len.chunks_mut(CHUNK))
                .zip(self.bar_h.chunks_mut(CHUNK))
                .map(work)
                .collect()
        };
        partials
            .iter()
            .fold((0.0, 0.0), |a, b| (a.0 + b.0, a.1 + b.1))
    }

    /// Bar forces, then each node's total gathered over its incident bars in a fixed order.
    fn assemble_forces(&mut self, scale: f64, law: ForceLaw) {
        let nb = self.bars.len();
        self.bar_force.resize(nb, DVec2::ZERO);
        let bar_fn = |(v, l, h): (&DVec2, &f64, &f64)| {
            let ln = l / (h * scale);
            let f = match law {
                ForceLaw::BossenHeckbert => {
                    let l4 = (ln * ln) * (ln * ln);
                    (1.0 - l4) * exp_neg(l4) / ln
                }
                ForceLaw::PerssonStrang => (1.0 - ln).max(0.0) / ln,
            };
            *v * f
        };
        let inc_start = &self.inc_start;
        let inc = &self.inc;
        if self.scene.params.parallel {
            use rayon::prelude::*;
            self.bar_vec
                .par_iter()
                .zip(self.bar_len.par_iter())
                .zip(self.bar_h.par_iter())
                .map(|((v, l), h)| bar_fn((v, l, h)))
                .collect_into_vec(&mut self.bar_force);
            let bf = &self.bar_force;
            self.force.par_iter_mut().enumerate().for_each(|(i, f)| {
                *f = gather(bf, inc, inc_start, i);
            });
        } else {
            for (i, ((v, l), h)) in self
                .bar_vec
                .iter()
                .zip(&self.bar_len)
                .zip(&self.bar_h)
                .enumerate()
            {
                self.bar_force[i] = bar_fn((v, l, h));
            }
            let bf = &self.bar_force;
            for (i, f) in self.force.iter_mut().enumerate() {
                *f = gather(bf, inc, inc_start, i);
            }
        }
    }

    /// Rebuilds the node-to-bar incidence after the bars changed.
    fn build_incidence(&mut self) {
        let n = self.p.len();
        let mut count = vec![0u32; n + 1];
        for b in &self.bars {
            count[b[0] as usize + 1] += 1;
            count[b[1] as usize + 1] += 1;
        }
        for i in 0..n {
            count[i + 1] += count[i];
        }
        let mut fill = count.clone();
        self.inc.clear();
        self.inc.resize(2 * self.bars.len(), (0, 0.0));
        for (k, b) in self.bars.iter().enumerate() {
            for (v, sign) in [(b[0], 1.0), (b[1], -1.0)] {
                let at = &mut fill[v as usize];
                self.inc[*at as usize] = (k as u32, sign);
                *at += 1;
            }
        }
        self.inc_start = count;
    }

    /// For a flat triangle whose widest corner is a free interior node facing two boundary
    /// nodes, the corner and its projection onto the boundary, if that projection falls
    /// between the two boundary nodes (so it splits the boundary edge they share).
    fn cap_against_boundary(&self, t: [u32; 3]) -> Option<(usize, DVec2)> {
        let pts = t.map(|v| self.p[v as usize]);
        // The widest corner is opposite the longest side (no trigonometry: portable bits).
        let side2 = |k: usize| (pts[(k + 1) % 3] - pts[(k + 2) % 3]).length_squared();
        let k = (0..3).max_by(|&a, &b| side2(a).total_cmp(&side2(b)))?;
        let apex = t[k] as usize;
        let (b0, b1) = (t[(k + 1) % 3] as usize, t[(k + 2) % 3] as usize);
        if apex < self.n_fixed || self.role[apex] != 1 || self.role[b0] != 2 || self.role[b1] != 2 {
            return None;
        }
        // Law of cosines: the corner is wider than 100° when cos < cos 100°.
        let (u, w) = (pts[(k + 1) % 3] - pts[k], pts[(k + 2) % 3] - pts[k]);
        const COS_100_DEG: f64 = -0.173_648_177_666_930_3;
        if u.dot(w) >= COS_100_DEG * (u.length() * w.length()) {
            return None;
        }
        let target = self.project(self.p[apex], 1000.0 * self.deps, 20);
        let (a, b) = (self.p[b0], self.p[b1]);
        let ab = b - a;
        let s = (target - a).dot(ab) / ab.length_squared();
        let moved = (target - self.p[apex]).length();
        (s > 0.15 && s < 0.85 && moved < 0.5 * ab.length()).then_some((apex, target))
    }

    /// Newton-like projection `p <- p - d ∇d` (forward differences with step deps) until
    /// `|d| < tol` or `max_iter` iterations.
    fn project(&self, p: DVec2, tol: f64, max_iter: usize) -> DVec2 {
        projection::newton(&*self.scene.geometry, p, self.deps, tol, max_iter)
    }

    /// Step 1: Delaunay, drop triangles whose centroid is outside, orient, edges, boundary.
    /// Between full rebuilds the Delaunay property is restored by Lawson edge flips instead.
    fn retriangulate(&mut self) -> Result<(), MeshError> {
        let every = self.scene.params.rebuild_every.max(1);
        if self.need_retri == Retri::Flip
            && self.flips_since_full + 1 < every
            && !self.t.is_empty()
            && self.no_inverted()
        {
            self.legalize();
            self.bars_from_adjacency();
            self.p_tri.clone_from(&self.p);
            self.need_retri = Retri::No;
            self.flips_since_full += 1;
            self.stats.retriangulations += 1;
            return Ok(());
        }
        self.flips_since_full = 0;
        self.stats.rebuilds += 1;
        // Nodes that drifted outside without being boundary nodes are brought back first.
        for i in self.n_fixed..self.p.len() {
            self.p[i] = self.bring_inside(self.p[i]);
        }
        let mut dead = dead_nodes(&self.p, self.n_fixed, self.geps, false);
        // Free nodes the projection could not bring back (e.g. at a very sharp corner) go.
        let g = &*self.scene.geometry;
        dead.extend((self.n_fixed..self.p.len()).filter(|&i| g.distance(self.p[i]) > self.geps));
        dead.sort_unstable();
        dead.dedup();
        if !dead.is_empty() {
            self.remove_nodes(&dead);
        }
        let (t, nbr) = match self.delaunay_inside_with_neighbours(&self.p) {
            Err(MeshError::Triangulation(_)) => {
                // spade dropped exact duplicates: remove them and try again.
                let dead = dead_nodes(&self.p, self.n_fixed, self.geps, true);
                self.remove_nodes(&dead);
                self.delaunay_inside_with_neighbours(&self.p)?
            }
            other => other?,
        };
        self.t = t;
        self.nbr = nbr;
        self.build_bars();
        self.p_tri.clone_from(&self.p);
        self.need_retri = Retri::No;
        self.stats.retriangulations += 1;
        Ok(())
    }

    /// A node outside the domain (beyond geps) projected back onto the boundary.
    fn bring_inside(&self, p: DVec2) -> DVec2 {
        if self.scene.geometry.distance(p) > self.geps {
            self.project(p, 1000.0 * self.deps, 10)
        } else {
            p
        }
    }

    /// Delaunay triangles of `p` whose centroid lies inside (`d < -geps`), counter-clockwise.
    fn delaunay_inside(&self, p: &[DVec2]) -> Result<Vec<[u32; 3]>, MeshError> {
        Ok(self.delaunay_inside_with_neighbours(p)?.0)
    }

    /// [`Mesher::delaunay_inside`] with the neighbours across each local edge among the kept
    /// triangles (`u32::MAX` where the neighbour was dropped or on the hull).
    fn delaunay_inside_with_neighbours(
        &self,
        p: &[DVec2],
    ) -> Result<TrianglesWithNeighbours, MeshError> {
        let g = &*self.scene.geometry;
        let geps = self.geps;
        let (all, nbr_all) = crate::delaunay::delaunay_with_neighbours(p)?;
        let mut new_index = vec![u32::MAX; all.len()];
        let mut t = Vec::with_capacity(all.len());
        for (k, tri) in all.iter().enumerate() {
            let (a, b, c) = (p[tri[0] as usize], p[tri[1] as usize], p[tri[2] as usize]);
            // spade's faces are counter-clockwise by its exact predicates; a sliver whose
            // area rounds to zero or below is dropped like one outside.
            if g.distance((a + b + c) / 3.0) < -geps && signed_area(a, b, c) > 0.0 {
                new_index[k] = t.len() as u32;
                t.push(*tri);
            }
        }
        if t.is_empty() {
            return Err(MeshError::NoTriangles { h0: self.scene.h0 });
        }
        let nbr = (0..all.len())
            .filter(|&k| new_index[k] != u32::MAX)
            .map(|k| {
                nbr_all[k].map(|u| {
                    if u == u32::MAX {
                        u32::MAX
                    } else {
                        new_index[u as usize]
                    }
                })
            })
            .collect();
        Ok((t, nbr))
    }

    /// Whether `t` is a valid triangulation of the current nodes (no pending rebuild, no
    /// inverted triangle).
    fn triangulation_current(&self) -> bool {
        self.need_retri != Retri::Full && !self.t.is_empty() && self.no_inverted()
    }

    /// Builds bars, roles and boundary nodes from `t` and its neighbours `nbr`.
    fn build_bars(&mut self) {
        let n = self.p.len();
        self.role.clear();
        self.role.resize(n, 0);
        for t in &self.t {
            for &v in t {
                self.role[v as usize] = 1;
            }
        }
        let mut boundary = Vec::new();
        for (t, nb) in self.t.iter().zip(&self.nbr) {
            for k in 0..3 {
                if nb[k] == u32::MAX {
                    boundary.push(t[k]);
                    boundary.push(t[(k + 1) % 3]);
                }
            }
        }
        boundary.sort_unstable();
        boundary.dedup();
        for &b in &boundary {
            self.role[b as usize] = 2;
        }
        self.boundary = boundary;
        self.bars_from_adjacency();
    }

    /// The unique edges from `t` and `nbr`, in triangle order (no sorting).
    fn bars_from_adjacency(&mut self) {
        self.bars.clear();
        for (ti, (t, nb)) in self.t.iter().zip(&self.nbr).enumerate() {
            for k in 0..3 {
                if nb[k] == u32::MAX || (nb[k] as usize) > ti {
                    let (a, b) = (t[k], t[(k + 1) % 3]);
                    self.bars.push([a.min(b), a.max(b)]);
                }
            }
        }
        self.build_incidence();
    }

    fn no_inverted(&self) -> bool {
        let p = &self.p;
        self.t
            .iter()
            .all(|t| signed_area(p[t[0] as usize], p[t[1] as usize], p[t[2] as usize]) > 0.0)
    }

    /// Lawson's algorithm: flip every interior edge whose opposite node lies inside the
    /// circumcircle, until none does. Requires a valid triangulation (no inverted triangle).
    fn legalize(&mut self) {
        let nt = self.t.len();
        let mut stack: Vec<(u32, u8)> = Vec::with_capacity(3 * nt / 2);
        for ti in 0..nt {
            for k in 0..3u8 {
                let u = self.nbr[ti][k as usize];
                if u != u32::MAX && (u as usize) > ti {
                    stack.push((ti as u32, k));
                }
            }
        }
        let limit = 50 * nt + 1000;
        let mut flips = 0;
        while let Some((ti, k)) = stack.pop() {
            if flips > limit {
                break;
            }
            let (ti, k) = (ti as usize, k as usize);
            let u = self.nbr[ti][k];
            if u == u32::MAX {
                continue;
            }
            let u = u as usize;
            let t = self.t[ti];
            let (a, b, c) = (t[k], t[(k + 1) % 3], t[(k + 2) % 3]);
            let tu = self.t[u];
            let Some(j) = (0..3).find(|&j| tu[j] == b && tu[(j + 1) % 3] == a) else {
                continue;
            };
            let d = tu[(j + 2) % 3];
            let (pa, pb, pc, pd) = (
                self.p[a as usize],
                self.p[b as usize],
                self.p[c as usize],
                self.p[d as usize],
            );
            if !in_circle(pa, pb, pc, pd) {
                continue;
            }
            // The new diagonal c-d must leave both triangles positive.
            if signed_area(pc, pa, pd) <= 0.0 || signed_area(pd, pb, pc) <= 0.0 {
                continue;
            }
            let n_bc = self.nbr[ti][(k + 1) % 3];
            let n_ca = self.nbr[ti][(k + 2) % 3];
            let n_ad = self.nbr[u][(j + 1) % 3];
            let n_db = self.nbr[u][(j + 2) % 3];
            self.t[ti] = [c, a, d];
            self.nbr[ti] = [n_ca, n_ad, u as u32];
            self.t[u] = [d, b, c];
            self.nbr[u] = [n_db, n_bc, ti as u32];
            // Back-pointers: n_ad pointed to u, now to ti; n_bc pointed to ti, now to u.
            if n_ad != u32::MAX {
                for x in &mut self.nbr[n_ad as usize] {
                    if *x == u as u32 {
                        *x = ti as u32;
                    }
                }
            }
            if n_bc != u32::MAX {
                for x in &mut self.nbr[n_bc as usize] {
                    if *x == ti as u32 {
                        *x = u as u32;
                    }
                }
            }
            flips += 1;
            stack.push((ti as u32, 0));
            stack.push((ti as u32, 1));
            stack.push((u as u32, 0));
            stack.push((u as u32, 1));
        }
        self.stats.flips += flips;
    }

    /// Steps until the run is over and returns the mesh.
    pub fn run(&mut self) -> Result<MeshResult, MeshError> {
        while !self.step()?.is_final() {}
        self.result()
    }

    /// Builds the mesh from the current state: boundary nodes projected to a tight tolerance,
    /// unused nodes dropped, topology and boundary tags computed. The result satisfies every
    /// invariant of [`Mesh::validate_on`] or is an error naming why it cannot (a domain
    /// thinner than h0 somewhere, or nodes still so far from settled that projecting the
    /// boundary nodes inverts a triangle even after retriangulating).
    pub fn mesh(&self) -> Result<Mesh, MeshError> {
        let geometry = &*self.scene.geometry;
        let all_inside = (self.n_fixed..self.p.len())
            .all(|i| self.role.get(i) == Some(&0) || geometry.distance(self.p[i]) <= self.geps);
        let mut pts = self.p.clone();
        let mut tris = (self.triangulation_current() && all_inside).then(|| self.t.clone());
        for _attempt in 0..6 {
            let t = match tris.take() {
                Some(t) => t,
                None => {
                    // Nodes were added or removed, or a triangle is inverted: triangulate anew.
                    for q in &mut pts[self.n_fixed..] {
                        *q = self.bring_inside(*q);
                    }
                    let mut dead = dead_nodes(&pts, self.n_fixed, self.geps, true);
                    dead.extend(
                        (self.n_fixed..pts.len())
                            .filter(|&i| geometry.distance(pts[i]) > self.geps),
                    );
                    dead.sort_unstable();
                    dead.dedup();
                    let mut k = 0;
                    pts.retain(|_| {
                        k += 1;
                        dead.binary_search(&(k - 1)).is_err()
                    });
                    self.delaunay_inside(&pts)?
                }
            };
            let mesh = self.finish_mesh(&pts, &t)?;
            if mesh.areas().iter().all(|&a| a > 0.0) {
                return Ok(mesh);
            }
            // Projecting the boundary nodes inverted a triangle: start again from the
            // projected nodes (fixed points are still first and in order).
            pts = mesh.points;
        }
        Err(MeshError::Unsettled {
            iteration: self.stats.iterations,
        })
    }

    /// Compacts `pts`/`tris` into a [`Mesh`], checks thin-domain failures, projects the
    /// boundary nodes tightly, checks every node is inside and assigns the boundary tags.
    fn finish_mesh(&self, pts: &[DVec2], tris: &[[u32; 3]]) -> Result<Mesh, MeshError> {
        let geometry = &*self.scene.geometry;
        let n = pts.len();
        let mut used = vec![false; n];
        for t in tris {
            for &v in t {
                used[v as usize] = true;
            }
        }
        // Keep the fixed points first and in order.
        let mut map = vec![u32::MAX; n];
        let mut points = Vec::with_capacity(n);
        for i in 0..n {
            if used[i] || i < self.n_fixed {
                map[i] = points.len() as u32;
                points.push(pts[i]);
            }
        }
        let triangles: Vec<[u32; 3]> = tris
            .iter()
            .map(|t| [map[t[0] as usize], map[t[1] as usize], map[t[2] as usize]])
            .collect();
        let h0 = self.scene.h0;
        if let Some(index) = (0..self.n_fixed).find(|&i| !used[i]) {
            let f = pts[index];
            return Err(MeshError::FixedPointUnused {
                index,
                x: f.x,
                y: f.y,
                h0,
            });
        }
        let mut mesh = Mesh::from_triangles(points, triangles, self.n_fixed);
        let mut out_degree = vec![0u8; mesh.points.len()];
        for e in &mesh.boundary_edges {
            let d = &mut out_degree[e[0] as usize];
            *d = d.saturating_add(1);
            if *d > 1 {
                let q = mesh.points[e[0] as usize];
                return Err(MeshError::Pinched { x: q.x, y: q.y, h0 });
            }
        }
        // Final tight projection of the boundary nodes (fixed points never move).
        let tol = 1e-13 * self.scene.bbox.diameter();
        for k in 0..mesh.boundary_nodes.len() {
            let v = mesh.boundary_nodes[k] as usize;
            if v >= self.n_fixed {
                mesh.points[v] =
                    projection::onto_boundary(geometry, mesh.points[v], self.deps, tol);
            }
        }
        let tol = 1e-10 * mesh.extent();
        for (i, &q) in mesh.points.iter().enumerate() {
            let d = geometry.distance(q);
            if !(d < tol) {
                return Err(MeshError::NodeOutside {
                    index: i,
                    x: q.x,
                    y: q.y,
                    d,
                    h0,
                });
            }
        }
        mesh.assign_tags(geometry);
        Ok(mesh)
    }

    /// The mesh and the counters of the run so far.
    pub fn result(&self) -> Result<MeshResult, MeshError> {
        Ok(MeshResult {
            mesh: self.mesh()?,
            converged: self.converged(),
            stats: self.stats.clone(),
        })
    }
}

/// `e^(-x)` for `x >= 0` in plain IEEE arithmetic (range reduction by ln 2, a degree-13
/// Taylor polynomial, exact scaling by a power of two): the same bits on every machine, unlike
/// the platform's `exp`, and about twice as fast. Relative error below 1e-15.
#[inline]
pub fn exp_neg(x: f64) -> f64 {
    if !(x < 708.0) {
        return if x.is_nan() { f64::NAN } else { 0.0 };
    }
    // ln 2 split as fdlibm does: the high part has trailing zero bits, so k·LN2_HI is exact.
    const LN2_HI: f64 = f64::from_bits(0x3fe6_2e42_fee0_0000);
    const LN2_LO: f64 = f64::from_bits(0x3dea_39ef_3579_3c76);
    // k = round(x / ln 2) by truncation of a non-negative number (one instruction; `round`
    // is a library call on baseline x86-64).
    let k = -(((x * std::f64::consts::LOG2_E + 0.5) as i64) as f64);
    let r = (-x - k * LN2_HI) - k * LN2_LO;
    // Taylor series of e^r for |r| <= ln2 / 2, Horner form.
    let mut e = 1.0 / 6_227_020_800.0;
    for c in [
        1.0 / 479_001_600.0,
        1.0 / 39_916_800.0,
        1.0 / 3_628_800.0,
        1.0 / 362_880.0,
        1.0 / 40_320.0,
        1.0 / 5_040.0,
        1.0 / 720.0,
        1.0 / 120.0,
        1.0 / 24.0,
        1.0 / 6.0,
        0.5,
        1.0,
        1.0,
    ] {
        e = e * r + c;
    }
    // 2^k is a normal number here (k >= -1022).
    let scale = f64::from_bits(((k as i64 + 1023) as u64) << 52);
    e * scale
}

/// Free nodes (index >= `n_fixed`) that must go before a triangulation, sorted: those within
/// `geps` of a fixed point and (if asked) exact duplicates of an earlier node.
fn dead_nodes(p: &[DVec2], n_fixed: usize, geps: f64, exact_duplicates: bool) -> Vec<usize> {
    let mut dead: Vec<usize> = (n_fixed..p.len())
        .filter(|&i| p[..n_fixed].iter().any(|&f| (f - p[i]).length() <= geps))
        .collect();
    if !exact_duplicates {
        return dead;
    }
    let mut idx: Vec<u32> = (0..p.len() as u32).collect();
    idx.sort_by(|&a, &b| {
        let (pa, pb) = (p[a as usize], p[b as usize]);
        pa.x.total_cmp(&pb.x)
            .then(pa.y.total_cmp(&pb.y))
            .then(a.cmp(&b))
    });
    for w in idx.windows(2) {
        if p[w[0] as usize] == p[w[1] as usize] {
            let v = w[0].max(w[1]) as usize;
            if v >= n_fixed {
                dead.push(v);
            }
        }
    }
    dead.sort_unstable();
    dead.dedup();
    dead
}

/// The total force on node `i`: its incident bar forces, signed, in incidence order.
#[inline]
fn gather(bar_force: &[DVec2], inc: &[(u32, f64)], inc_start: &[u32], i: usize) -> DVec2 {
    let mut f = DVec2::ZERO;
    for &(k, sign) in &inc[inc_start[i] as usize..inc_start[i + 1] as usize] {
        f += bar_force[k as usize] * sign;
    }
    f
}

/// Whether `d` lies strictly inside the circumcircle of the counter-clockwise triangle
/// `a, b, c` (with a small relative margin so that cocircular points never flip back and forth).
#[inline]
fn in_circle(a: DVec2, b: DVec2, c: DVec2, d: DVec2) -> bool {
    let (ad, bd, cd) = (a - d, b - d, c - d);
    let (la, lb, lc) = (
        ad.length_squared(),
        bd.length_squared(),
        cd.length_squared(),
    );
    let det = la * bd.perp_dot(cd) - lb * ad.perp_dot(cd) + lc * ad.perp_dot(bd);
    let scale = la.max(lb).max(lc);
    det > 1e-10 * scale * scale
}

/// A uniform number in `[0, 1)` from the top 53 bits of a 64-bit draw (portable).
fn uniform(rng: &mut Pcg64Mcg) -> f64 {
    (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// Meshes a scene: [`Mesher::new`] then [`Mesher::run`].
pub fn generate(scene: Scene) -> Result<MeshResult, MeshError> {
    Mesher::new(scene)?.run()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exp_neg_matches_the_platform_exp() {
        let mut worst: f64 = 0.0;
        for i in 0..200_000 {
            let x = i as f64 * 0.003_5;
            let (a, b) = (exp_neg(x), (-x).exp());
            worst = worst.max(((a - b) / b).abs());
        }
        assert!(worst < 1e-15, "relative error {worst:e}");
        assert_eq!(exp_neg(0.0), 1.0);
        assert_eq!(exp_neg(800.0), 0.0);
        assert_eq!(exp_neg(f64::INFINITY), 0.0);
        assert!(exp_neg(f64::NAN).is_nan());
    }
}
