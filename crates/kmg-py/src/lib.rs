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
mod pymesh;
mod scene;

use callbacks::{hex_grid, take_errors};
use pymesh::PyMesh;
use scene::{Callables, Overrides, PyScene, example_scene};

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

/// What the binding remembers between steps to predict the points the next step evaluates.
#[derive(Default)]
struct Prefetcher {
    /// Node positions at the last retriangulation (as far as the events tell).
    p_tri: Vec<DVec2>,
    /// The last event.
    last: Option<StepEvent>,
}

impl Prefetcher {
    /// Evaluates the Python callables, in one batch each, at the points the next step asks
    /// for: `fh` at the midpoints of the current edges (Step 2's bars); `fd`, when a
    /// retriangulation is due, at the nodes and at the centroids of the current triangles
    /// (each corner order), which a Delaunay rebuild checks.
    fn before_step(&mut self, py: Python<'_>, mesher: &Mesher, callables: &Callables) {
        let p = mesher.points();
        let params = &mesher.scene().params;
        let limit = params.epsr * params.flip_fraction * mesher.scene().h0;
        let due = !matches!(self.last, Some(StepEvent::Moved { .. }))
            || self.p_tri.len() != p.len()
            || p.iter()
                .zip(&self.p_tri)
                .any(|(a, b)| (*a - *b).length() > limit);
        // A retriangulation (edge flips towards Delaunay, or a rebuild) is due: the next
        // triangles are those of the Delaunay triangulation of the current nodes, up to the
        // few nodes the rebuild brings back inside.
        let delaunay = if due {
            kmg_core::delaunay(p).unwrap_or_default()
        } else {
            Vec::new()
        };
        let t: &[[u32; 3]] = if due { &delaunay } else { mesher.triangles() };
        if let Some(fh) = &callables.fh {
            let mid = |a: u32, b: u32| (p[a as usize] + p[b as usize]) * 0.5;
            let mut mids: Vec<DVec2> = mesher.edges().iter().map(|e| mid(e[0], e[1])).collect();
            if due {
                for tri in t {
                    for k in 0..3 {
                        mids.push(mid(tri[k], tri[(k + 1) % 3]));
                    }
                }
            }
            fh.prefetch(py, &mids);
        }
        if let Some(fd) = &callables.fd
            && due
        {
            let mut pts = Vec::with_capacity(p.len() + 3 * t.len());
            pts.extend_from_slice(p);
            for tri in t {
                let [a, b, c] = tri.map(|v| p[v as usize]);
                pts.push((a + b + c) / 3.0);
                pts.push((b + c + a) / 3.0);
                pts.push((c + a + b) / 3.0);
            }
            fd.prefetch(py, &pts);
        }
    }

    /// Records the step's event; `before` are the positions the step started from.
    fn after_step(&mut self, before: Vec<DVec2>, event: StepEvent) {
        match event {
            StepEvent::Moved {
                retriangulated: true,
                ..
            } => self.p_tri = before,
            StepEvent::Moved { .. } => {}
            _ => self.p_tri.clear(),
        }
        self.last = Some(event);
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
        let before = if one_at_a_time {
            prefetcher.before_step(py, mesher, callables);
            mesher.points().to_vec()
        } else {
            Vec::new()
        };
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
        if let (true, Some(&(_, e))) = (one_at_a_time, batch.last()) {
            prefetcher.after_step(before, e);
        }
        events.extend(batch);
        py.check_signals()?;
    }
    Ok(events)
}

/// The mesh of the mesher's current state, without the GIL.
fn result(py: Python<'_>, mesher: &Mesher, scene: &PyScene) -> PyResult<PyMesh> {
    if let Some(fd) = &scene.callables.fd {
        fd.prefetch(py, mesher.points());
    }
    let r = py.detach(|| catch_unwind(AssertUnwindSafe(|| mesher.result())));
    let result = settle(r, &scene.callables)?;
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

/// Meshes a scene to the end, then refines and converts to 6-node triangles as it says.
fn mesh_scene(py: Python<'_>, scene: &PyScene) -> PyResult<PyMesh> {
    let mut mesher = start(py, scene)?;
    drive(
        py,
        &mut mesher,
        &scene.callables,
        &mut Prefetcher::default(),
        None,
    )?;
    let mut m = result(py, &mesher, scene)?;
    drop(mesher);
    if scene.refine > 0 {
        m = m.refine_levels(py, scene.refine as usize)?;
    }
    if scene.order == 2 {
        m = m.quadratic(py, scene.curved)?;
    }
    Ok(m)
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

fn overrides(
    h0: Option<f64>,
    seed: Option<u64>,
    q_min: Option<f64>,
    alpha: Option<f64>,
    refine: Option<u32>,
    order: Option<u8>,
    curved: Option<bool>,
    iter_max: Option<usize>,
) -> Overrides {
    Overrides {
        h0,
        seed,
        q_min,
        alpha,
        refine,
        order,
        curved,
        iter_max,
    }
}

/// Meshes a scene: a `kmg.Scene`, a path to a scene file or RON text. Keyword overrides
/// replace the scene's values; `refine` levels and `order=2` (with `curved`) are applied to
/// the mesh. Raises `kmg.SceneError` for a bad scene (with `line` and `column`),
/// `kmg.MeshError` when the mesher cannot finish, `KeyboardInterrupt` on Ctrl+C.
#[pyfunction]
#[pyo3(signature = (scene, *, h0=None, seed=None, q_min=None, alpha=None, refine=None, order=None, curved=None, iter_max=None))]
fn mesh(
    py: Python<'_>,
    scene: &Bound<'_, PyAny>,
    h0: Option<f64>,
    seed: Option<u64>,
    q_min: Option<f64>,
    alpha: Option<f64>,
    refine: Option<u32>,
    order: Option<u8>,
    curved: Option<bool>,
    iter_max: Option<usize>,
) -> PyResult<PyMesh> {
    let o = overrides(h0, seed, q_min, alpha, refine, order, curved, iter_max);
    let scene = PyScene::from_any(scene)?.with_overrides(&o)?;
    mesh_scene(py, &scene)
}

/// Meshes a built-in example (`kmg.examples()`), as `kmg mesh --example NAME`.
#[pyfunction]
#[pyo3(signature = (name, h0=None, seed=0, *, q_min=None, alpha=None, refine=None, order=None, curved=None, iter_max=None))]
fn example(
    py: Python<'_>,
    name: &str,
    h0: Option<f64>,
    seed: u64,
    q_min: Option<f64>,
    alpha: Option<f64>,
    refine: Option<u32>,
    order: Option<u8>,
    curved: Option<bool>,
    iter_max: Option<usize>,
) -> PyResult<PyMesh> {
    let o = overrides(
        h0,
        Some(seed),
        q_min,
        alpha,
        refine,
        order,
        curved,
        iter_max,
    );
    let scene = example_scene(name)?.with_overrides(&o)?;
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
#[pyo3(signature = (fd, fh, h0, bbox, pfix=None, *, seed=None, q_min=None, alpha=None, refine=None, order=None, curved=None, iter_max=None))]
fn distmesh(
    py: Python<'_>,
    fd: &Bound<'_, PyAny>,
    fh: Option<&Bound<'_, PyAny>>,
    h0: f64,
    bbox: &Bound<'_, PyAny>,
    pfix: Option<&Bound<'_, PyAny>>,
    seed: Option<u64>,
    q_min: Option<f64>,
    alpha: Option<f64>,
    refine: Option<u32>,
    order: Option<u8>,
    curved: Option<bool>,
    iter_max: Option<usize>,
) -> PyResult<PyMesh> {
    let scene = PyScene::distmesh(fd, fh, h0, bbox, pfix, alpha)?;
    let o = overrides(None, seed, q_min, None, refine, order, curved, iter_max);
    let scene = scene.with_overrides(&o)?;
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
    #[pyo3(signature = (scene, *, h0=None, seed=None, q_min=None, alpha=None, refine=None, order=None, curved=None, iter_max=None))]
    fn py_new(
        py: Python<'_>,
        scene: &Bound<'_, PyAny>,
        h0: Option<f64>,
        seed: Option<u64>,
        q_min: Option<f64>,
        alpha: Option<f64>,
        refine: Option<u32>,
        order: Option<u8>,
        curved: Option<bool>,
        iter_max: Option<usize>,
    ) -> PyResult<Self> {
        let o = overrides(h0, seed, q_min, alpha, refine, order, curved, iter_max);
        let scene = PyScene::from_any(scene)?.with_overrides(&o)?;
        let inner = start(py, &scene)?;
        Ok(Self {
            inner,
            scene,
            events: Vec::new(),
            prefetcher: Prefetcher::default(),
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
        let mut m = result(py, &self.inner, &self.scene)?;
        if self.scene.refine > 0 {
            m = m.refine_levels(py, self.scene.refine as usize)?;
        }
        if self.scene.order == 2 {
            m = m.quadratic(py, self.scene.curved)?;
        }
        Ok(m)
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
    m.add_class::<PyScene>()?;
    m.add_class::<PyMesh>()?;
    m.add_class::<PyMesher>()?;
    m.add("KmgError", py.get_type::<errors::KmgError>())?;
    m.add("SceneError", py.get_type::<errors::SceneError>())?;
    m.add("MeshError", py.get_type::<errors::MeshError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
