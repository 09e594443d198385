//! # kmg-py
//!
//! The Python module `kmg` (built by maturin from `pyproject.toml`): meshes from scene files,
//! the built-in examples or distmesh-style `fd`/`fh` (Python callables or typed expressions),
//! results as NumPy arrays, a stepping `Mesher`, meshio output and kmg-core's writers.
//!
//! The GIL is released while the mesher runs; it is taken again every few iterations (and at
//! each call of a Python `fd`/`fh`) to let Ctrl+C stop the run with `KeyboardInterrupt`.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::time::{Duration, Instant};

use kmg_core::{DVec2, Mesher, StepEvent};
use pyo3::prelude::*;
use pyo3::types::PyDict;

mod callbacks;
mod errors;
mod params;
mod pymesh;
mod scene;
mod sizes;

use callbacks::{hex_grid, take_errors};
use pymesh::PyMesh;
use scene::{Callables, PyScene, example_scene};

/// How long the mesher runs without the GIL before Ctrl+C is checked.
const SIGNAL_EVERY: Duration = Duration::from_millis(20);

/// The error of a mesher call: the Python callable's exception first, then the core's error,
/// then a panic (which kmg-core should never raise) as `kmg.MeshError`.
fn settle<T>(
    r: std::thread::Result<Result<T, kmg_core::MeshError>>,
    callables: &Callables,
) -> PyResult<T> {
    if let Some(e) = take_errors(&callables.all()) {
        return Err(e);
    }
    match r {
        Ok(Ok(v)) => Ok(v),
        Ok(Err(e)) => Err(errors::from_mesh(&e)),
        Err(panic) => {
            let what = panic
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| panic.downcast_ref::<&str>().map(|s| (*s).to_owned()))
                .unwrap_or_default();
            Err(errors::MeshError::new_err(format!(
                "internal error in the mesher: {what}"
            )))
        }
    }
}

/// The binding's prefetch before each step: the core asks `fd` in batches everywhere in a
/// step (the projection once per Newton iteration, the rebuild's centroids, the stop's nodes,
/// the local fixes), so only `fh` at the current edges' midpoints is prefetched, in one call
/// (Step 2 asks them a chunk at a time; the bars a rebuild adds are asked in batches too).
#[derive(Default)]
struct Prefetcher;

impl Prefetcher {
    /// Evaluates `fh`, in one batch, at the midpoints of the current edges (Step 2's bars).
    fn before_step(&mut self, py: Python<'_>, mesher: &Mesher, callables: &Callables) {
        // The quality polish asks about its own trial points, in batches of its own.
        if mesher.stage().starts_with("quality polish") {
            return;
        }
        if let Some(fh) = &callables.fh {
            let p = mesher.points();
            let mid = |a: u32, b: u32| (p[a as usize] + p[b as usize]) * 0.5;
            let mids: Vec<DVec2> = mesher.edges().iter().map(|e| mid(e[0], e[1])).collect();
            fh.prefetch(py, &mids);
        }
    }
}

/// Starts a mesher on the scene without the GIL (Python callables prefetched on Step 0's grid).
fn start(py: Python<'_>, scene: &PyScene) -> PyResult<Mesher> {
    let c = &scene.callables;
    for f in c.all() {
        f.reset_counts();
    }
    if c.any() {
        let mut grid = hex_grid(&scene.scene.bbox, scene.scene.h0).unwrap_or_default();
        if let Some(fh) = &c.fh {
            fh.prefetch(py, &grid);
        }
        if let Some(fd) = &c.fd {
            grid.extend_from_slice(&scene.scene.fixed);
            fd.prefetch(py, &grid);
        }
    }
    let s = scene.scene.clone();
    let r = py.detach(|| catch_unwind(AssertUnwindSafe(|| Mesher::new(s))));
    for f in c.all() {
        f.clear();
    }
    settle(r, c)
}

/// Steps the mesher without the GIL until the run is over or `max_steps` steps were done;
/// checks Ctrl+C every few milliseconds. Returns the events.
fn drive(
    py: Python<'_>,
    mesher: &mut Mesher,
    callables: &Callables,
    prefetcher: &mut Prefetcher,
    max_steps: Option<usize>,
) -> PyResult<Vec<(usize, StepEvent)>> {
    let mut events = Vec::new();
    let mut left = max_steps.unwrap_or(usize::MAX);
    while left > 0 {
        let one_at_a_time = callables.any();
        if one_at_a_time {
            prefetcher.before_step(py, mesher, callables);
        }
        let r = py.detach(|| {
            catch_unwind(AssertUnwindSafe(|| {
                let t0 = Instant::now();
                let mut batch = Vec::new();
                while left > 0 {
                    let e = mesher.step()?;
                    left -= 1;
                    batch.push((mesher.iteration(), e));
                    if e.is_final() {
                        left = 0;
                    }
                    if one_at_a_time || t0.elapsed() >= SIGNAL_EVERY {
                        break;
                    }
                }
                Ok(batch)
            }))
        });
        let batch = settle(r, callables)?;
        events.extend(batch);
        py.check_signals()?;
    }
    Ok(events)
}

/// The mesh of the mesher's current state, without the GIL.
fn result(py: Python<'_>, mesher: &Mesher, scene: &PyScene) -> PyResult<PyMesh> {
    if let Some(fd) = &scene.callables.fd {
        fd.prefetch(py, mesher.points());
        prefetch_final_projection(mesher, scene, fd);
    }
    let r = py.detach(|| catch_unwind(AssertUnwindSafe(|| mesher.result())));
    let mut result = settle(r, &scene.callables)?;
    if let Some(tags) = &scene.tags {
        apply_tags(py, &mut result.mesh, tags.bind(py))?;
    }
    Ok(PyMesh::new(
        result.mesh,
        scene.scene.geometry.clone(),
        scene.scene.fixed.clone(),
        false,
        result.converged,
        result.stats,
        scene.callables.clone(),
    ))
}

/// Names the boundary edges with `tags`, a Python callable from the (b, 2) midpoints of the
/// boundary edges to b names (strings), called once: the names become `tag_names` in the
/// order they first appear.
pub fn apply_tags(
    py: Python<'_>,
    mesh: &mut kmg_core::Mesh,
    tags: &Bound<'_, PyAny>,
) -> PyResult<()> {
    let mids: Vec<DVec2> = mesh
        .boundary_edges
        .iter()
        .map(|e| (mesh.points[e[0] as usize] + mesh.points[e[1] as usize]) * 0.5)
        .collect();
    let arr = pymesh::points_array(py, &mids);
    let out = tags.call1((arr,))?;
    let names: Vec<String> = out
        .try_iter()
        .and_then(|it| {
            it.map(|v| v.and_then(|v| v.str().map(|s| s.to_string())))
                .collect()
        })
        .map_err(|_| {
            pyo3::exceptions::PyTypeError::new_err(format!(
                "tags returned {}: it must return one name (a string) per boundary edge",
                out.repr()
                    .map_or_else(|_| "?".to_owned(), |r| r.to_string())
            ))
        })?;
    if names.len() != mids.len() {
        return Err(pyo3::exceptions::PyValueError::new_err(format!(
            "tags returned {} names for {} boundary edges: it must return one per edge",
            names.len(),
            mids.len()
        )));
    }
    let mut unique: Vec<String> = Vec::new();
    let mut index = std::collections::HashMap::new();
    mesh.boundary_tags = names
        .into_iter()
        .map(|n| {
            *index.entry(n.clone()).or_insert_with(|| {
                unique.push(n);
                unique.len() as u32 - 1
            })
        })
        .collect();
    if unique.is_empty() {
        unique.push("boundary".to_owned());
    }
    mesh.tag_names = unique;
    Ok(())
}

/// The mesh's final projection asks for the boundary nodes one by one (Newton to 1e-13 of the
/// bbox's diameter, up to 30 iterations, each a 3-point gradient call, then d at every node):
/// the same iterations for all of them at once ([`kmg_core::newton_many`], the
/// same bits as one by one, one call into Python per iteration), their values kept in the cache.
fn prefetch_final_projection(mesher: &Mesher, scene: &PyScene, fd: &callbacks::PyFn) {
    let s = &scene.scene;
    let deps = f64::EPSILON.sqrt() * s.h0;
    let tol = 1e-13 * s.bbox.diameter();
    let p = mesher.points();
    let mut ps: Vec<DVec2> = mesher
        .boundary_nodes()
        .iter()
        .map(|&v| v as usize)
        .filter(|&v| v >= mesher.n_fixed() && v < p.len())
        .map(|v| p[v])
        .collect();
    fd.record(|| {
        kmg_core::newton_many(&*s.geometry, &mut ps, deps, tol, 30);
        let mut d = Vec::new();
        s.geometry.distance_many(&ps, &mut d);
    });
}

/// Meshes a scene to the end, then finishes the mesh ([`finish`]).
fn mesh_scene(py: Python<'_>, scene: &PyScene) -> PyResult<PyMesh> {
    let mut mesher = start(py, scene)?;
    drive(py, &mut mesher, &scene.callables, &mut Prefetcher, None)?;
    let m = result(py, &mesher, scene)?;
    let tolp = mesher.last_tolp();
    drop(mesher);
    finish(py, m, scene, Some(tolp))
}

/// A run's mesh made final: refused when it covers too little of the domain
/// ([`check_coverage`]), refined and converted to 6-node triangles as the scene says, and a
/// `kmg.ConvergenceWarning` when the run ended unconverged or short of q_min.
fn finish(
    py: Python<'_>,
    mut m: PyMesh,
    scene: &PyScene,
    last_tolp: Option<f64>,
) -> PyResult<PyMesh> {
    check_coverage(py, &m, scene)?;
    let size_fidelity = sizes::fidelity(&m.mesh, scene);
    if scene.refine > 0 {
        m = m.refine_levels(py, scene.refine as usize)?;
    }
    if scene.order == 2 {
        m = m.quadratic(py, scene.curved)?;
    }
    if !m.converged {
        let p = &scene.scene.params;
        let msg = if m.stats.q_min_not_reached {
            format!(
                "the run stopped short of q_min = {}: the worst triangle has q = {:.4} (the \
                 quality repairs had removed a seventh of the nodes, so the best mesh of the run \
                 is returned; stats[\"q_min_not_reached\"] is True); lower q_min, or use a \
                 smaller h0 near the worst triangles",
                p.q_min,
                m.mesh.quality_stats().q_min
            )
        } else {
            let tolp = last_tolp.map_or_else(String::new, |t| {
                format!(" (the largest move of the last iteration: {t:.3e} h0)")
            });
            format!(
                "the run did not converge within iter_max = {} iterations{tolp}; the mesh is its \
                 state at the limit (converged is False); allow more iterations with iter_max=",
                p.iter_max
            )
        };
        let msg = std::ffi::CString::new(msg).unwrap_or_default();
        PyErr::warn(py, &py.get_type::<errors::ConvergenceWarning>(), &msg, 1)?;
    }
    m.size_fidelity = size_fidelity;
    Ok(m)
}

/// Meshes with fewer triangles than this are compared with the area of the domain.
const COVERAGE_TRIANGLES: usize = 200;
/// The least fraction of the domain's area a mesh must cover.
const COVERAGE_MIN: f64 = 0.5;
/// Samples per side of the grid that estimates the domain's area.
const COVERAGE_GRID: usize = 128;

/// Refuses a mesh of a few triangles that covers less than half the domain (its area against
/// the domain's, estimated on a 128 × 128 grid over the bbox): what a size function whose
/// largest edges are longer than the domain gives (distmesh's `fh = 0.01 + 0.3 r` with
/// h0 = 0.2: one triangle for a disc), converged and valid, but no mesh of the domain.
fn check_coverage(py: Python<'_>, m: &PyMesh, scene: &PyScene) -> PyResult<()> {
    if m.mesh.triangles.len() >= COVERAGE_TRIANGLES {
        return Ok(());
    }
    let bb = scene.scene.bbox;
    let n = COVERAGE_GRID;
    let size = bb.size();
    let mut grid = Vec::with_capacity(n * n);
    for j in 0..n {
        for i in 0..n {
            let t = DVec2::new((i as f64 + 0.5) / n as f64, (j as f64 + 0.5) / n as f64);
            grid.push(DVec2::new(bb.min[0], bb.min[1]) + t * size);
        }
    }
    let g = scene.scene.geometry.clone();
    let mut d = Vec::new();
    if let Some(fd) = &scene.callables.fd {
        d = fd.some(&grid);
    } else {
        py.detach(|| g.distance_many(&grid, &mut d));
    }
    if let Some(e) = take_errors(&scene.callables.all()) {
        return Err(e);
    }
    let inside: Vec<DVec2> = grid
        .iter()
        .zip(&d)
        .filter(|(_, d)| **d < 0.0)
        .map(|(p, _)| *p)
        .collect();
    let domain = inside.len() as f64 * size.x * size.y / (n * n) as f64;
    let area: f64 = m.mesh.areas().iter().map(|a| a.abs()).sum();
    if inside.len() < 16 || area >= COVERAGE_MIN * domain {
        return Ok(());
    }
    let h0 = scene.scene.h0;
    let mut msg = format!(
        "the mesh ({} triangle{}) covers {:.0}% of the domain (area {area:.4} of about \
         {domain:.4}): h0 = {h0} and the size function make edges too long for it",
        m.mesh.triangles.len(),
        if m.mesh.triangles.len() == 1 { "" } else { "s" },
        100.0 * area / domain
    );
    let sizes: Option<Vec<f64>> = match (&scene.callables.fh, &scene.scene.size) {
        (Some(fh), _) => Some(fh.some(&inside)),
        (None, kmg_core::SizeFunction::Custom(f)) => {
            Some(inside.iter().map(|&p| f.size(p)).collect())
        }
        _ => None,
    };
    if let Some(e) = take_errors(&scene.callables.all()) {
        return Err(e);
    }
    match sizes {
        Some(h) => {
            let lo = h.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = h.iter().copied().fold(0.0, f64::max);
            msg.push_str(&format!(
                "; fh runs from {lo:.4} to {hi:.4} in the domain, and edges are about \
                 h0 · fh / min(fh): up to {:.4} here. fh is relative to its smallest value; \
                 for an fh in absolute lengths give h0 = its smallest value, h0 = {lo:.4}",
                h0 * hi / lo
            ));
        }
        None => msg.push_str("; use a smaller h0"),
    }
    Err(errors::MeshError::new_err(msg))
}

/// A step event as a dict: `kind` ("moved", "edges_split", "negative_area", "resized",
/// "nodes_outside", "quality_fix", "level_refined", "converged", "iteration_limit"),
/// `iteration`, and the event's numbers.
fn event_dict<'py>(py: Python<'py>, it: usize, e: &StepEvent) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("iteration", it)?;
    let kind = match *e {
        StepEvent::Moved {
            tolp,
            retriangulated,
        } => {
            d.set_item("tolp", tolp)?;
            d.set_item("retriangulated", retriangulated)?;
            "moved"
        }
        StepEvent::EdgesSplit { count } => {
            d.set_item("count", count)?;
            "edges_split"
        }
        StepEvent::NegativeArea { count } => {
            d.set_item("count", count)?;
            "negative_area"
        }
        StepEvent::Resized { added, removed } => {
            d.set_item("added", added)?;
            d.set_item("removed", removed)?;
            "resized"
        }
        StepEvent::NodesOutside { count } => {
            d.set_item("count", count)?;
            "nodes_outside"
        }
        StepEvent::QualityFix { triangles, worst_q } => {
            d.set_item("triangles", triangles)?;
            d.set_item("worst_q", worst_q)?;
            "quality_fix"
        }
        StepEvent::LevelRefined { level, of, nodes } => {
            d.set_item("level", level)?;
            d.set_item("of", of)?;
            d.set_item("nodes", nodes)?;
            "level_refined"
        }
        StepEvent::Converged => "converged",
        StepEvent::IterationLimit => "iteration_limit",
    };
    d.set_item("kind", kind)?;
    Ok(d)
}

/// Meshes a scene: a `kmg.Scene`, a path to a scene file, RON text or a shape of the
/// geometry builder (`kmg.Rectangle(...) - kmg.Circle(...)`, with `h0=`). Keywords replace the
/// scene's values: `h0`, `seed`, `q_min`, `alpha`, `refine`, `order`, `curved`, `iter_max`,
/// `tags`, and every parameter of the mesher (`schedule`, `polish_sweeps`, `force`, ...; see
/// the stub). Raises `kmg.SceneError` for a bad scene or argument (with `line` and `column`),
/// `kmg.MeshError` when the mesher cannot finish, `KeyboardInterrupt` on Ctrl+C; warns with
/// `kmg.ConvergenceWarning` when the run ends unconverged or short of q_min.
#[pyfunction]
#[pyo3(signature = (scene, **kwargs))]
fn mesh(
    py: Python<'_>,
    scene: &Bound<'_, PyAny>,
    kwargs: Option<&Bound<'_, PyDict>>,
) -> PyResult<PyMesh> {
    let scene = PyScene::from_any_with(scene, kwargs)?;
    let scene = params::apply(&scene, kwargs, "mesh", &[])?;
    if scene.file.as_ref().is_some_and(|f| !f.sizes.is_empty()) {
        sizes::warn(py, &scene)?;
    }
    mesh_scene(py, &scene)
}

/// Meshes a built-in example (`kmg.examples()`), as `kmg mesh --example NAME`; the keywords
/// of `kmg.mesh`.
#[pyfunction]
#[pyo3(signature = (name, h0=None, seed=None, **kwargs))]
fn example(
    py: Python<'_>,
    name: &str,
    h0: Option<&Bound<'_, PyAny>>,
    seed: Option<&Bound<'_, PyAny>>,
    kwargs: Option<&Bound<'_, PyDict>>,
) -> PyResult<PyMesh> {
    let kw = PyDict::new(py);
    if let Some(k) = kwargs {
        kw.update(k.as_mapping())?;
    }
    if let Some(h0) = h0 {
        kw.set_item("h0", h0)?;
    }
    if let Some(seed) = seed {
        kw.set_item("seed", seed)?;
    }
    let scene = params::apply(&example_scene(name)?, Some(&kw), "example", &[])?;
    mesh_scene(py, &scene)
}

/// The names of the built-in examples.
#[pyfunction]
fn examples() -> Vec<&'static str> {
    kmg_core::examples::EXAMPLES
        .iter()
        .map(|e| e.name)
        .collect()
}

/// distmesh's call shape: `p, t = kmg.distmesh(fd, fh, h0, bbox, pfix)`. `fd` and `fh` are
/// Python callables taking an (n, 2) array and returning n values (called in batches), or
/// typed expression strings; `fh=None` or `kmg.huniform` is the uniform size, and `alpha`
/// without `fh` the geometry-based size. Returns a `kmg.Mesh` (which unpacks as `p, t`).
#[pyfunction]
#[pyo3(signature = (fd, fh, h0, bbox, pfix=None, **kwargs))]
fn distmesh(
    py: Python<'_>,
    fd: &Bound<'_, PyAny>,
    fh: Option<&Bound<'_, PyAny>>,
    h0: &Bound<'_, PyAny>,
    bbox: &Bound<'_, PyAny>,
    pfix: Option<&Bound<'_, PyAny>>,
    kwargs: Option<&Bound<'_, PyDict>>,
) -> PyResult<PyMesh> {
    let scene = PyScene::distmesh_with(fd, fh, h0, bbox, pfix, kwargs, "distmesh")?;
    mesh_scene(py, &scene)
}

/// Algorithm 1 one iteration at a time, for notebooks: `m = kmg.Mesher(scene); m.step();
/// m.points; m.events`. `run()` steps to the end and returns the `kmg.Mesh` (refined and
/// converted as the scene says); `result()` is the mesh of the current state.
#[pyclass(module = "kmg", name = "Mesher")]
struct PyMesher {
    inner: Mesher,
    scene: PyScene,
    events: Vec<(usize, StepEvent)>,
    prefetcher: Prefetcher,
}

#[pymethods]
impl PyMesher {
    #[new]
    #[pyo3(signature = (scene, **kwargs))]
    fn py_new(
        py: Python<'_>,
        scene: &Bound<'_, PyAny>,
        kwargs: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let scene = PyScene::from_any_with(scene, kwargs)?;
        let scene = params::apply(&scene, kwargs, "Mesher", &[])?;
        let inner = start(py, &scene)?;
        Ok(Self {
            inner,
            scene,
            events: Vec::new(),
            prefetcher: Prefetcher,
        })
    }

    /// Performs `n` iterations (fewer if the run ends) and returns the last event as a dict
    /// (`kind`, `iteration`, and the event's numbers: `tolp`, `count`, `worst_q`, ...).
    #[pyo3(signature = (n=1))]
    fn step<'py>(&mut self, py: Python<'py>, n: usize) -> PyResult<Bound<'py, PyDict>> {
        let n = n.max(1);
        let new = drive(
            py,
            &mut self.inner,
            &self.scene.callables,
            &mut self.prefetcher,
            Some(n),
        )?;
        self.events.extend(&new);
        let (it, e) = *self.events.last().expect("at least one step was done");
        event_dict(py, it, &e)
    }

    /// Steps to the end and returns the mesh (refined and 6-node as the scene says).
    fn run(&mut self, py: Python<'_>) -> PyResult<PyMesh> {
        let new = drive(
            py,
            &mut self.inner,
            &self.scene.callables,
            &mut self.prefetcher,
            None,
        )?;
        self.events.extend(&new);
        let m = result(py, &self.inner, &self.scene)?;
        finish(py, m, &self.scene, Some(self.inner.last_tolp()))
    }

    /// The mesh of the current state (3-node, unrefined): boundary nodes projected, unused
    /// nodes dropped, topology and tags built.
    fn result(&self, py: Python<'_>) -> PyResult<PyMesh> {
        result(py, &self.inner, &self.scene)
    }

    /// Changes α of the geometry-based size function; the next steps resize the mesh.
    fn set_alpha(&mut self, alpha: f64) -> PyResult<()> {
        self.inner
            .set_alpha(alpha)
            .map_err(|e| errors::from_mesh(&e))
    }

    /// Changes q_min; the next quality check uses it.
    fn set_q_min(&mut self, q_min: f64) -> PyResult<()> {
        self.inner
            .set_q_min(q_min)
            .map_err(|e| errors::from_mesh(&e))
    }

    /// The current node positions, (n, 2) float64 (a copy).
    #[getter]
    fn points<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        pymesh::points_array(py, self.inner.points())
    }
    /// The current triangles, (m, 3) int64 (empty before the first step).
    #[getter]
    fn triangles<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        pymesh::rows_array(py, self.inner.triangles())
    }
    /// The current edges (bars), (e, 2) int64.
    #[getter]
    fn edges<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        pymesh::rows_array(py, self.inner.edges())
    }
    /// The current boundary nodes.
    #[getter]
    fn boundary_nodes<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        pymesh::indices_array(py, self.inner.boundary_nodes())
    }
    /// The quality of each current triangle.
    #[getter]
    fn quality(&self) -> Vec<f64> {
        self.inner.qualities()
    }
    /// Every event so far, as dicts (see `step`).
    #[getter]
    fn events<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        self.events
            .iter()
            .map(|(it, e)| event_dict(py, *it, e))
            .collect()
    }
    /// Iterations done.
    #[getter]
    fn iteration(&self) -> usize {
        self.inner.iteration()
    }
    /// Whether the run converged.
    #[getter]
    fn converged(&self) -> bool {
        self.inner.converged()
    }
    /// The stage of the run, in words: "coarse level k of L: smoothing (n nodes)", "refining
    /// to level k of L", "smoothing", "quality polish: sweep k of n", or the end.
    #[getter]
    fn stage(&self) -> String {
        self.inner.stage()
    }
    /// `(level, levels)`: the level being smoothed (1 = the coarsest) and how many there are
    /// (1 unless the start is multilevel).
    #[getter]
    fn level(&self) -> (usize, usize) {
        self.inner.level()
    }
    /// Whether the run is over (converged or at the iteration limit).
    #[getter]
    fn finished(&self) -> bool {
        self.inner.finished()
    }
    /// The largest interior move of the last iteration, over h0.
    #[getter]
    fn last_tolp(&self) -> f64 {
        self.inner.last_tolp()
    }
    /// The scene.
    #[getter]
    fn scene(&self) -> PyScene {
        self.scene.clone()
    }
    fn __repr__(&self) -> String {
        format!(
            "kmg.Mesher({:?}, iteration {}, {} nodes, finished {})",
            self.scene.label,
            self.inner.iteration(),
            self.inner.points().len(),
            self.inner.finished()
        )
    }
}

/// The compiled part of the `kmg` package.
#[pymodule]
fn _kmg(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add_function(wrap_pyfunction!(mesh, m)?)?;
    m.add_function(wrap_pyfunction!(example, m)?)?;
    m.add_function(wrap_pyfunction!(examples, m)?)?;
    m.add_function(wrap_pyfunction!(distmesh, m)?)?;
    m.add_function(wrap_pyfunction!(pymesh::read, m)?)?;
    m.add_function(wrap_pyfunction!(sizes::estimate, m)?)?;
    m.add("SizeWarning", py.get_type::<sizes::SizeWarning>())?;
    m.add_class::<PyScene>()?;
    m.add_class::<PyMesh>()?;
    m.add_class::<PyMesher>()?;
    m.add("KmgError", py.get_type::<errors::KmgError>())?;
    m.add("SceneError", py.get_type::<errors::SceneError>())?;
    m.add("MeshError", py.get_type::<errors::MeshError>())?;
    m.add(
        "ConvergenceWarning",
        py.get_type::<errors::ConvergenceWarning>(),
    )?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
