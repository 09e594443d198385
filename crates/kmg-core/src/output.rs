//! One output pipeline for every front end: a finished mesh refined, raised to 6-node
//! triangles and written ([`produce`]), and one serialisable record of a run ([`RunReport`]).
//! `kmg mesh` (its `--stats-json` is the report), the studio's Export mesh and Python's
//! `Mesh.refine` / `to_quadratic` / `write` / `stats` all go through here, so they refuse,
//! check memory and count alike.
//!
//! ```
//! use kmg_core::output::{self, Output, RunReport};
//! use kmg_core::{Mesher, examples};
//! let scene = examples::scene("disc").unwrap().with_h0(0.2);
//! let geometry = scene.geometry.clone();
//! let result = Mesher::new(scene).unwrap().run().unwrap();
//! let opts = Output { refine: 1, order: 2, curved: true, ..Output::default() };
//! let out = output::produce(result.mesh.clone(), &*geometry, &opts, &mut |_| true).unwrap();
//! out.mesh.validate().unwrap();
//! assert_eq!(out.mesh.triangles.len(), 4 * result.mesh.triangles.len());
//! let report = RunReport::new(&out.mesh, &result.stats, result.converged);
//! assert_eq!(report.order, 2);
//! ```

use std::path::{Path, PathBuf};
use std::time::Instant;

use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::error::MemoryError;
use crate::geometry::Distance;
use crate::io::{Format, IoError, write_mesh};
use crate::mesh::Mesh;
use crate::mesher::{RunStats, SharpCorner};
use crate::par::Parallelism;

/// Refinements that would make more triangles than this are refused before they start
/// (some 56 bytes a triangle: 8 GiB).
pub const MAX_TRIANGLES: u64 = 150_000_000;

/// What [`produce`] does with a mesh.
#[derive(Clone, Debug, PartialEq)]
pub struct Output {
    /// Regular 1 → 4 refinement levels.
    pub refine: u32,
    /// Element order: 1 (3-node) or 2 (6-node triangles).
    pub order: u8,
    /// With order 2: boundary midpoints projected onto the curved boundary.
    pub curved: bool,
    /// How the refinement runs (the mesh is the same either way).
    pub parallelism: Parallelism,
    /// Refinements past this many triangles are refused ([`MAX_TRIANGLES`] by default).
    pub max_triangles: u64,
    /// The memory limit the refinement and the 6-node conversion check against (bytes and
    /// its name); `None`: [`crate::limits::memory_limit`].
    pub memory_limit: Option<(u64, String)>,
    /// Where and in which format to write the mesh; `None`: not written.
    pub file: Option<(PathBuf, Format)>,
}

impl Default for Output {
    fn default() -> Self {
        Self {
            refine: 0,
            order: 1,
            curved: false,
            parallelism: Parallelism::Rayon,
            max_triangles: MAX_TRIANGLES,
            memory_limit: None,
            file: None,
        }
    }
}

/// Where [`produce`] is, for a progress line; the hook's `false` cancels it there.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Stage<'a> {
    /// Refinement level `level` of `levels` is about to start, from a mesh of `nodes` nodes.
    Refining {
        /// 1-based.
        level: u32,
        /// All levels.
        levels: u32,
        /// Nodes of the mesh being refined.
        nodes: usize,
    },
    /// The 6-node conversion is about to start.
    Quadratic,
    /// The file is about to be written.
    Writing(&'a Path),
}

/// Why [`produce`] gave no mesh or file.
#[derive(Debug, Error)]
pub enum OutputError {
    /// The element order is neither 1 nor 2.
    #[error("element order {0}: it must be 1 (3-node) or 2 (6-node triangles)")]
    Order(u8),
    /// A 6-node mesh was to be refined or converted again.
    #[error("the mesh has 6-node triangles already: refine a 3-node mesh, then raise its order")]
    Quadratic,
    /// The refinement would make more triangles than [`Output::max_triangles`].
    #[error(
        "{levels} refinement levels would make about {estimate} triangles from {triangles} \
         (limit {limit}, some {} GiB of memory); use fewer refinements or a larger h0",
        estimate.saturating_mul(56) >> 30
    )]
    TooManyTriangles {
        /// Levels asked for.
        levels: u32,
        /// Triangles of the mesh.
        triangles: usize,
        /// Triangles after the levels.
        estimate: u64,
        /// The limit.
        limit: u64,
    },
    /// The refinement needs more memory than the process may use.
    #[error(transparent)]
    RefineMemory(MemoryError),
    /// The 6-node conversion needs more memory than the process may use.
    #[error(transparent)]
    QuadraticMemory(MemoryError),
    /// The hook asked to stop.
    #[error("cancelled")]
    Cancelled,
    /// The file could not be written (the old one, if any, is kept).
    #[error("cannot write the mesh: {0}")]
    Write(IoError),
}

/// What [`produce`] made, with its timings.
#[derive(Debug)]
pub struct Produced {
    /// The mesh, refined and of the order asked for.
    pub mesh: Mesh,
    /// The files written (empty when [`Output::file`] is `None`).
    pub files: Vec<PathBuf>,
    /// Seconds of each refinement level.
    pub refine_seconds: Vec<f64>,
    /// Seconds of the 6-node conversion (0 for order 1).
    pub quadratic_seconds: f64,
}

/// Refines `mesh` ([`Output::refine`] levels through [`crate::refine::try_refine_levels`],
/// after the triangle count and the memory of all levels are checked), raises it to 6-node
/// triangles ([`crate::refine::try_to_quadratic`]) and writes it ([`write_mesh`]: a
/// temporary file renamed) as `opts` says. `progress` hears each stage before it starts
/// and stops the pipeline there with `false`. The mesh is the same, bit for bit, whichever
/// front end asks.
pub fn produce(
    mesh: Mesh,
    geometry: &dyn Distance,
    opts: &Output,
    progress: &mut dyn FnMut(Stage<'_>) -> bool,
) -> Result<Produced, OutputError> {
    produce_on(mesh, geometry, None, opts, progress)
}

/// [`produce`] for a mesh with interfaces or embedded curves: `curves` puts the midpoints
/// of their edges on the curves at each refinement level and, for curved 6-node triangles,
/// in the 6-node conversion ([`crate::regions::Regions::curves_for`] gives it for a scene's
/// regions). `None` is [`produce`], bit for bit.
pub fn produce_on(
    mesh: Mesh,
    geometry: &dyn Distance,
    curves: Option<&dyn crate::refine::InnerCurves>,
    opts: &Output,
    progress: &mut dyn FnMut(Stage<'_>) -> bool,
) -> Result<Produced, OutputError> {
    if !matches!(opts.order, 1 | 2) {
        return Err(OutputError::Order(opts.order));
    }
    let levels = opts.refine;
    if mesh.order() != 1 && (levels > 0 || opts.order == 2) {
        return Err(OutputError::Quadratic);
    }
    // Read from the system only when there is work that needs it.
    let limit = if levels > 0 || opts.order == 2 {
        opts.memory_limit
            .clone()
            .or_else(crate::limits::memory_limit)
    } else {
        None
    };
    if levels > 0 {
        // The memory all levels need, against what this process may use, before any runs.
        let needed = crate::refine::refine_memory(&mesh, levels as usize);
        if let Some((bytes, name)) = &limit
            && needed > *bytes
        {
            return Err(OutputError::RefineMemory(MemoryError {
                what: format!(
                    "refining {} triangles {levels} times (to about {} triangles)",
                    mesh.triangles.len(),
                    (mesh.triangles.len() as u64).saturating_mul(4u64.saturating_pow(levels))
                ),
                needed,
                limit: *bytes,
                limit_name: name.clone(),
                advice: "use fewer refinements or a larger h0".to_owned(),
            }));
        }
        let estimate = (mesh.triangles.len() as u64).saturating_mul(4u64.saturating_pow(levels));
        if estimate > opts.max_triangles {
            return Err(OutputError::TooManyTriangles {
                levels,
                triangles: mesh.triangles.len(),
                estimate,
                limit: opts.max_triangles,
            });
        }
    }
    let mut mesh = mesh;
    let mut refine_seconds = Vec::with_capacity(levels as usize);
    if levels > 0 {
        // All levels in one call (one projection tolerance, as `refine::refine`), timed
        // level by level.
        let mut t = Instant::now();
        let refined = crate::refine::try_refine_levels_on(
            &mesh,
            geometry,
            curves,
            levels as usize,
            opts.parallelism,
            limit.clone(),
            &mut |level, m| {
                if level > 1 {
                    refine_seconds.push(t.elapsed().as_secs_f64());
                }
                let go = progress(Stage::Refining {
                    level: level as u32,
                    levels,
                    nodes: m.points.len(),
                });
                t = Instant::now();
                go
            },
        )
        .map_err(OutputError::RefineMemory)?;
        refine_seconds.push(t.elapsed().as_secs_f64());
        mesh = refined.ok_or(OutputError::Cancelled)?;
    }
    let mut quadratic_seconds = 0.0;
    if opts.order == 2 {
        if !progress(Stage::Quadratic) {
            return Err(OutputError::Cancelled);
        }
        let t = Instant::now();
        mesh = crate::refine::try_to_quadratic_on(&mesh, geometry, opts.curved, curves, limit)
            .map_err(OutputError::QuadraticMemory)?;
        quadratic_seconds = t.elapsed().as_secs_f64();
    }
    let mut files = Vec::new();
    if let Some((path, format)) = &opts.file {
        if !progress(Stage::Writing(path)) {
            return Err(OutputError::Cancelled);
        }
        files = write_mesh(path, &mesh, *format).map_err(OutputError::Write)?;
    }
    Ok(Produced {
        mesh,
        files,
        refine_seconds,
        quadratic_seconds,
    })
}

/// Everything known about one run, serialisable: the scene, the mesh's sizes and quality,
/// the mesher's counters, the timings and the files. `kmg mesh --stats-json` writes it as
/// JSON; Python's `Mesh.stats` is it as a dict. What a front end does not know (the timings
/// and the scene in Python, the Python callables' counts in the CLI) is left out.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RunReport {
    /// The scene's name (an example's or a file's stem).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scene: Option<String>,
    /// The reference edge length.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub h0: Option<f64>,
    /// The random seed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seed: Option<u64>,
    /// Nodes of the mesh (with the midpoints of a 6-node mesh).
    pub nodes: usize,
    /// Corner nodes (all nodes of a 3-node mesh).
    pub corner_nodes: usize,
    /// Nodes before refinement.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub base_nodes: Option<usize>,
    /// Triangles.
    pub triangles: usize,
    /// Edges.
    pub edges: usize,
    /// Boundary edges.
    pub boundary_edges: usize,
    /// Boundary nodes.
    pub boundary_nodes: usize,
    /// Mesher iterations (finest level; the polish sweeps included).
    pub iterations: usize,
    /// Retriangulations (rebuilds and flip passes).
    pub retriangulations: usize,
    /// Full Delaunay rebuilds.
    pub rebuilds: usize,
    /// Edge flips of the flip passes.
    pub flips: usize,
    /// Iterations on the coarse levels of the multilevel start.
    pub coarse_iterations: usize,
    /// Quality-fix passes.
    pub quality_fixes: usize,
    /// Triangles repaired by them.
    pub repaired: usize,
    /// Edge-splitting passes.
    pub splits: usize,
    /// Whether the mesher converged.
    pub converged: bool,
    /// Whether Step 5's repair budget ran out short of q_min.
    pub q_min_not_reached: bool,
    /// The smallest triangle quality.
    pub q_min: f64,
    /// The mean triangle quality.
    pub q_mean: f64,
    /// Meshing, refinement and conversion seconds (no file output).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seconds: Option<f64>,
    /// Seconds in the mesher.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mesh_seconds: Option<f64>,
    /// Seconds of each refinement level.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub refine_seconds: Option<Vec<f64>>,
    /// Seconds of the 6-node conversion.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub quadratic_seconds: Option<f64>,
    /// Refinement levels applied.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub refinements: Option<u32>,
    /// Element order of the mesh (1 or 2).
    pub order: u8,
    /// Whether the 6-node midpoints follow the curved boundary.
    pub curved: bool,
    /// The format written, if any.
    pub format: Option<String>,
    /// The files written.
    pub files: Vec<String>,
    /// Fixed corners sharper than q_min allows.
    pub sharp_corners: Vec<SharpCorner>,
    /// Calls into a Python `fd` during the run.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fd_calls: Option<u64>,
    /// Points those calls carried.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fd_points: Option<u64>,
    /// Calls into a Python `fh` during the run.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fh_calls: Option<u64>,
    /// Points those calls carried.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fh_points: Option<u64>,
    // ---- regions (crate::regions) ----
    /// Each region's triangles, area and quality (a mesh with regions).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub regions: Option<Vec<crate::regions::RegionStat>>,
    /// Interface and curve edges (a mesh with regions or curves).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub inner_edges: Option<usize>,
    // Sizes: the estimate and the achieved edge lengths.
    /// The node count and memory the scene's size asked for, estimated before meshing
    /// ([`crate::size::estimate()`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub estimate: Option<crate::size::Estimate>,
    /// How closely the mesh (before refinement) follows the size asked
    /// ([`crate::size::achieved`]): achieved over asked edge length on the interior edges.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub size_fidelity: Option<crate::size::SizeFidelity>,
}

impl RunReport {
    /// The report of `mesh` (the final one: refined, 6-node as asked) made by a run with these
    /// counters; the scene, timings, output and callables' fields are left for the front end.
    pub fn new(mesh: &Mesh, stats: &RunStats, converged: bool) -> Self {
        let q = mesh.quality_stats();
        Self {
            nodes: mesh.points.len(),
            corner_nodes: mesh.corner_count(),
            triangles: mesh.triangles.len(),
            edges: mesh.edges.len(),
            boundary_edges: mesh.boundary_edges.len(),
            boundary_nodes: mesh.boundary_nodes.len(),
            iterations: stats.iterations,
            retriangulations: stats.retriangulations,
            rebuilds: stats.rebuilds,
            flips: stats.flips,
            coarse_iterations: stats.coarse_iterations,
            quality_fixes: stats.quality_fixes,
            repaired: stats.repaired,
            splits: stats.splits,
            converged,
            q_min_not_reached: stats.q_min_not_reached,
            q_min: q.q_min,
            q_mean: q.q_mean,
            order: mesh.order(),
            sharp_corners: stats.sharp_corners.clone(),
            regions: (!mesh.regions.is_empty() || !mesh.inner_edges.is_empty())
                .then(|| crate::regions::region_stats(mesh)),
            inner_edges: (!mesh.regions.is_empty() || !mesh.inner_edges.is_empty())
                .then_some(mesh.inner_edges.len()),
            ..Self::default()
        }
    }

    /// The report as pretty-printed JSON (what `--stats-json` writes, without the last
    /// line break).
    pub fn to_json(&self) -> String {
        // Plain data: serialising cannot fail (non-finite numbers become null).
        serde_json::to_string_pretty(self).unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Mesher, examples};

    fn disc() -> (crate::MeshResult, std::sync::Arc<dyn Distance>) {
        let scene = examples::scene("disc").unwrap().with_h0(0.25);
        let g = scene.geometry.clone();
        (Mesher::new(scene).unwrap().run().unwrap(), g)
    }

    #[test]
    fn stages_come_in_order_and_a_false_cancels() {
        let (r, g) = disc();
        let mut seen = Vec::new();
        let opts = Output {
            refine: 2,
            order: 2,
            ..Output::default()
        };
        let out = produce(r.mesh.clone(), &*g, &opts, &mut |s| {
            seen.push(format!("{s:?}"));
            true
        })
        .unwrap();
        out.mesh.validate().unwrap();
        // Each level quadruples the triangles; the 6-node mesh adds a node per edge.
        assert_eq!(out.mesh.triangles.len(), 16 * r.mesh.triangles.len());
        assert_eq!(out.refine_seconds.len(), 2);
        assert_eq!(seen.len(), 3, "{seen:?}");
        assert!(seen[0].starts_with("Refining { level: 1, levels: 2"));
        assert_eq!(seen[2], "Quadratic");
        let stopped = produce(r.mesh.clone(), &*g, &opts, &mut |s| {
            !matches!(s, Stage::Refining { level: 2, .. })
        });
        assert!(matches!(stopped, Err(OutputError::Cancelled)));
    }

    #[test]
    fn refusals_name_what_and_why() {
        let (r, g) = disc();
        let t = r.mesh.triangles.len();
        let too_many = Output {
            refine: 12,
            max_triangles: 1000,
            memory_limit: Some((u64::MAX, "test".into())),
            ..Output::default()
        };
        let e = produce(r.mesh.clone(), &*g, &too_many, &mut |_| true).unwrap_err();
        assert!(
            e.to_string().contains(&format!(
                "about {} triangles from {t}",
                t as u64 * 4u64.pow(12)
            )),
            "{e}"
        );
        let short = Output {
            refine: 3,
            memory_limit: Some((1000, "a test limit".into())),
            ..Output::default()
        };
        let e = produce(r.mesh.clone(), &*g, &short, &mut |_| true).unwrap_err();
        assert!(matches!(e, OutputError::RefineMemory(_)), "{e}");
        assert!(e.to_string().contains("more than a test limit"), "{e}");
        let order = Output {
            order: 3,
            ..Output::default()
        };
        let e = produce(r.mesh.clone(), &*g, &order, &mut |_| true).unwrap_err();
        assert!(matches!(e, OutputError::Order(3)));
        let q = crate::refine::to_quadratic(&r.mesh, &*g, false);
        let again = Output {
            refine: 1,
            ..Output::default()
        };
        let e = produce(q, &*g, &again, &mut |_| true).unwrap_err();
        assert!(matches!(e, OutputError::Quadratic));
    }

    #[test]
    fn the_report_counts_the_mesh_it_is_given() {
        let (r, _) = disc();
        let rep = RunReport::new(&r.mesh, &r.stats, r.converged);
        let m = &r.mesh;
        assert_eq!(rep.nodes, m.points.len());
        assert_eq!(rep.triangles, m.triangles.len());
        // Euler for a disc (one boundary loop, no holes): V − E + T = 1.
        assert_eq!(
            rep.nodes as i64 - rep.edges as i64 + rep.triangles as i64,
            1
        );
        // On a closed boundary loop, as many boundary nodes as boundary edges.
        assert_eq!(rep.boundary_nodes, rep.boundary_edges);
        assert_eq!(rep.iterations, r.stats.iterations);
        let json: serde_json::Value = serde_json::from_str(&rep.to_json()).unwrap();
        // What the front end did not fill is left out, not written as 0.
        assert!(json.get("seconds").is_none() && json.get("fd_calls").is_none());
        assert_eq!(json["format"], serde_json::Value::Null);
        let back: RunReport = serde_json::from_str(&rep.to_json()).unwrap();
        assert_eq!(back, rep);
    }
}
