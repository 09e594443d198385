//! What the mesher is given: the [`Scene`] (geometry, size function, h0, bbox, fixed points)
//! and the [`Params`] of Algorithm 1, with the force law and the quality-fix strategy.

use std::sync::Arc;

use glam::DVec2;
use serde::{Deserialize, Serialize};

use crate::bbox::BBox;
use crate::distance::Distance;
use crate::error::MeshError;
use crate::par::Parallelism;
use crate::size::{SizeEval, SizeFunction};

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

/// How the iterations are scheduled.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum Schedule {
    /// The paper's Algorithm 1: Step 0's random nodes (or [`Params::coarse_levels`] coarse
    /// levels, as set), smoothed until converged with every `q >= q_min`. Reproduces the
    /// paper's Tables 5–8.
    Paper,
    /// A multilevel start with as many coarse levels as the node count asks for (the coarsest
    /// with about [`MULTILEVEL_COARSEST`] nodes, at least [`MULTILEVEL_SMALLEST`]; each
    /// level's nodes plus its edge midpoints starting the next), the paper's smoothing on the
    /// finest level, then a quality polish: sweeps of local (over-relaxed) moves of the free
    /// nodes towards the mean of the ideal (equilateral) apexes their triangles offer, each kept only where the star's mean quality rises and
    /// its worst stays above `min(worst before, 0.82)` and `q_min`, with valence and quality
    /// flips after the first sweep and every fifth. Every level stops at
    /// [`Params::multilevel_epsp`] instead of `epsp`. Triangles below `q_min` at convergence
    /// are polished first and repaired only if still below. Between rebuilds, a node pressed
    /// onto a boundary edge joins the boundary and a few inverted triangles are undone
    /// locally. The default.
    #[default]
    Multilevel,
}

/// The node count the coarsest level of [`Schedule::Multilevel`] aims at.
pub const MULTILEVEL_COARSEST: f64 = 600.0;

/// The fewest nodes a coarse level of [`Schedule::Multilevel`] has, so that small meshes (the
/// paper's geometry-based hook and holes) still start from one coarse level.
pub const MULTILEVEL_SMALLEST: f64 = 150.0;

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
    /// keeps triangles from inverting at the cost of more flip passes).
    pub flip_fraction: f64,
    /// A multilevel start instead of Step 0's random nodes: mesh at `2·h0` (recursively,
    /// this many levels), then start from its nodes plus its edge midpoints. 0 (the default)
    /// is the paper's Step 0.
    pub coarse_levels: usize,
    /// Whether the per-edge and per-node work is spread over rayon's threads
    /// ([`Parallelism::Rayon`]) or done on the calling thread (the default): the result is
    /// identical, bit for bit. Scene files may still say `parallel: true` / `false`, the old
    /// name of this switch (read as `Rayon` / `Sequential`).
    #[serde(alias = "parallel", deserialize_with = "parallelism_or_bool")]
    pub parallelism: Parallelism,
    /// Stop when every interior node's move is below `epsp` times its own desired edge length
    /// relative to the finest, so coarse regions need not settle to a fraction of the finest
    /// edges' length (the default: graded meshes settle in fewer iterations at the same node
    /// count and q_min). `false` is the paper's `max |Δp| / h0 < epsp`; both are the same for a
    /// uniform size function.
    pub relative_stop: bool,
    /// The schedule: the multilevel start with a quality polish (the default), or the paper's
    /// Algorithm 1 ([`Schedule::Paper`], for its Tables 5–8).
    pub schedule: Schedule,
    /// Sweeps of the quality polish of [`Schedule::Multilevel`] at most (25; 0: none); the
    /// polish ends earlier when a sweep moves no node or, after 4, once the gains die out.
    pub polish_sweeps: usize,
    /// The stopping tolerance that replaces `epsp` on every level of
    /// [`Schedule::Multilevel`] (0.02): the start is close, and the polish does the fine work.
    pub multilevel_epsp: f64,
    /// Smoothing iterations in a row after which a level of [`Schedule::Multilevel`] that
    /// started from a refined coarser level (every level but the coarsest) counts as settled
    /// even if its largest move is still above `multilevel_epsp`: Step 5 checks it
    /// as usual (q_min is still guaranteed) and the next level, or the polish, goes on from
    /// there. It keeps the iterations flat in N, where the largest of ever more moves settles
    /// ever later (0: no limit).
    pub multilevel_max_iterations: usize,
}

/// [`Parallelism`] from its name (`Sequential`, `Rayon`) or from the old `parallel: bool`.
fn parallelism_or_bool<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Parallelism, D::Error> {
    struct V;
    impl<'de> serde::de::Visitor<'de> for V {
        type Value = Parallelism;
        fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
            f.write_str("Sequential, Rayon, or (the old `parallel`) true or false")
        }
        fn visit_bool<E: serde::de::Error>(self, v: bool) -> Result<Parallelism, E> {
            Ok(if v {
                Parallelism::Rayon
            } else {
                Parallelism::Sequential
            })
        }
        fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<Parallelism, E> {
            // RON hands `true` and `false` to an enum as identifiers.
            match v {
                "Sequential" | "false" => Ok(Parallelism::Sequential),
                "Rayon" | "true" => Ok(Parallelism::Rayon),
                other => Err(E::unknown_variant(other, &["Sequential", "Rayon"])),
            }
        }
        fn visit_enum<A: serde::de::EnumAccess<'de>>(self, a: A) -> Result<Parallelism, A::Error> {
            use serde::de::VariantAccess;
            let (Name(p), rest) = a.variant()?;
            rest.unit_variant()?;
            Ok(p)
        }
    }
    /// The variant's name, read as an identifier (which `true` and `false` are to RON here).
    struct Name(Parallelism);
    impl<'de> Deserialize<'de> for Name {
        fn deserialize<D2: serde::Deserializer<'de>>(d: D2) -> Result<Name, D2::Error> {
            d.deserialize_identifier(V).map(Name)
        }
    }
    d.deserialize_enum("Parallelism", &["Sequential", "Rayon"], V)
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
            parallelism: Parallelism::Sequential,
            relative_stop: true,
            schedule: Schedule::Multilevel,
            polish_sweeps: 25,
            multilevel_epsp: 0.02,
            multilevel_max_iterations: 20,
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
    /// Sets the schedule.
    pub fn with_schedule(mut self, schedule: Schedule) -> Self {
        self.schedule = schedule;
        self
    }
    /// Sets how the geometry-based size is evaluated.
    pub fn with_size_eval(mut self, eval: SizeEval) -> Self {
        self.size_eval = eval;
        self
    }

    /// The tolerance on tolp that ends the smoothing: `multilevel_epsp` under
    /// [`Schedule::Multilevel`] (the polish does the fine work), else `epsp`.
    pub fn stop_tolerance(&self) -> f64 {
        match self.schedule {
            Schedule::Multilevel => self.multilevel_epsp,
            Schedule::Paper => self.epsp,
        }
    }

    /// Checks every parameter's range (what [`Mesher::new`](crate::mesher::Mesher::new) checks).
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
            "multilevel_epsp",
            self.multilevel_epsp,
            self.multilevel_epsp > 0.0,
            "must be > 0",
        )?;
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
    /// Regions and embedded curves ([`crate::regions`]): their chain nodes are the first
    /// fixed points, their chain edges are kept by every triangulation. `None`: one region.
    pub regions: Option<Arc<crate::regions::Regions>>,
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
            regions: None,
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

#[cfg(test)]
mod tests {
    use super::*;

    /// The parallelism switch reads its own name and the old `parallel: bool`, and writes its
    /// own name (which reads back).
    #[test]
    fn parallelism_reads_the_old_parallel_flag() {
        let read = |text: &str| ron::from_str::<Params>(text).map(|p| p.parallelism);
        assert_eq!(read("(parallel: true)").unwrap(), Parallelism::Rayon);
        assert_eq!(read("(parallel: false)").unwrap(), Parallelism::Sequential);
        assert_eq!(read("(parallelism: Rayon)").unwrap(), Parallelism::Rayon);
        assert_eq!(
            read("(parallelism: Sequential)").unwrap(),
            Parallelism::Sequential
        );
        assert_eq!(read("()").unwrap(), Parallelism::Sequential);
        let err = read("(parallelism: Fast)").unwrap_err().to_string();
        assert!(err.contains("Fast"), "{err}");
        assert!(read("(parallel: 3)").is_err());
        let p = Params {
            parallelism: Parallelism::Rayon,
            ..Params::default()
        };
        let text = ron::to_string(&p).unwrap();
        assert!(text.contains("parallelism:Rayon"), "{text}");
        assert_eq!(ron::from_str::<Params>(&text).unwrap(), p);
    }
}
