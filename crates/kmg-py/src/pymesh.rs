//! `kmg.Mesh`: a finished mesh as NumPy arrays, with refinement, 6-node conversion, files and
//! meshio.

use std::path::Path;
use std::sync::Arc;

use kmg_core::geometry::Distance;
use kmg_core::io::{self, Format};
use kmg_core::output::RunReport;
use kmg_core::{DVec2, Mesh, NO_NEIGHBOUR, Parallelism, RunStats};
use numpy::IntoPyArray;
use numpy::ndarray::{Array1, Array2};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyDict, PyList};

use std::sync::atomic::{AtomicBool, Ordering};

use crate::errors;
use crate::scene::Callables;

/// How often a long refinement or conversion checks Ctrl+C.
const SIGNAL_EVERY: std::time::Duration = std::time::Duration::from_millis(20);

/// Refuse refinements that would produce more triangles than this (as `kmg mesh`).
const MAX_TRIANGLES: u64 = 150_000_000;

/// The geometry of a mesh built from arrays or read from a file: d = 0 everywhere, so
/// projecting a boundary midpoint leaves it on its straight edge, and `validate_on` checks the
/// mesh's own invariants.
pub struct NoGeometry;

impl Distance for NoGeometry {
    fn distance(&self, _p: DVec2) -> f64 {
        0.0
    }
}

/// An int64 array-like as rows of K indices, each below `n`; `what` names it.
fn index_rows<const K: usize>(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Vec<[i64; K]>> {
    let np = obj.py().import("numpy")?;
    let a = np.call_method1("asarray", (obj,))?;
    let kind: String = a.getattr("dtype")?.getattr("kind")?.extract()?;
    let shape: Vec<usize> = a.getattr("shape")?.extract()?;
    if !matches!(kind.as_str(), "i" | "u") || shape.len() != 2 || shape[1] != K {
        return Err(PyValueError::new_err(format!(
            "{what} must be an (m, {K}) array of integers, got shape {shape:?} of kind {kind:?}"
        )));
    }
    let flat: numpy::PyReadonlyArray1<'_, i64> = a
        .call_method1("astype", ("int64",))?
        .call_method1("reshape", (-1,))?
        .extract()?;
    let flat = flat.as_array();
    Ok((0..shape[0])
        .map(|r| std::array::from_fn(|k| flat[r * K + k]))
        .collect())
}

/// The checked mesh of `Mesh(points, triangles)`.
fn mesh_from_arrays(
    py: Python<'_>,
    points: &Bound<'_, PyAny>,
    triangles: &Bound<'_, PyAny>,
    n_fixed: usize,
) -> PyResult<Mesh> {
    let np = py.import("numpy")?;
    let a = np.call_method1("asarray", (points, "float64"))?;
    let shape: Vec<usize> = a.getattr("shape")?.extract()?;
    if shape.len() != 2 || shape[1] != 2 {
        return Err(PyValueError::new_err(format!(
            "points must be an (n, 2) array, got shape {shape:?}"
        )));
    }
    let flat: numpy::PyReadonlyArray1<'_, f64> = a.call_method1("reshape", (-1,))?.extract()?;
    let p: Vec<DVec2> = flat
        .as_array()
        .as_slice()
        .unwrap_or(&[])
        .chunks(2)
        .map(|c| DVec2::new(c[0], c[1]))
        .collect();
    if let Some(i) = p.iter().position(|q| !q.is_finite()) {
        return Err(PyValueError::new_err(format!(
            "point {i} is {:?}: the points must be finite",
            p[i]
        )));
    }
    let ncols = np
        .call_method1("shape", (triangles,))?
        .extract::<Vec<usize>>()?
        .get(1)
        .copied()
        .unwrap_or(0);
    let (mut corners, mut mids): (Vec<[u32; 3]>, Option<Vec<[u32; 3]>>) = if ncols == 6 {
        let rows = index_rows::<6>(triangles, "triangles")?;
        let mut c = Vec::with_capacity(rows.len());
        let mut m = Vec::with_capacity(rows.len());
        for (t, r) in rows.iter().enumerate() {
            let r = check_row(r, p.len(), t)?;
            c.push([r[0], r[1], r[2]]);
            m.push([r[3], r[4], r[5]]);
        }
        (c, Some(m))
    } else {
        let rows = index_rows::<3>(triangles, "triangles")?;
        let mut c = Vec::with_capacity(rows.len());
        for (t, r) in rows.iter().enumerate() {
            c.push(check_row(r, p.len(), t)?);
        }
        (c, None)
    };
    if corners.is_empty() {
        return Err(PyValueError::new_err("triangles is empty"));
    }
    for (t, tri) in corners.iter_mut().enumerate() {
        let [a, b, c] = tri.map(|v| p[v as usize]);
        let area = (b - a).perp_dot(c - a);
        if area == 0.0 {
            return Err(PyValueError::new_err(format!(
                "triangle {t} {tri:?} has no area (its corners are collinear)"
            )));
        }
        if area < 0.0 {
            tri.swap(1, 2);
            if let Some(m) = &mut mids {
                let [m12, m23, m31] = m[t];
                m[t] = [m31, m23, m12];
            }
        }
    }
    let mut used = vec![0u8; p.len()];
    for &v in corners.iter().flatten() {
        used[v as usize] = 1;
    }
    let nc = used.iter().filter(|&&u| u == 1).count();
    if let Some(i) = used.iter().take(nc).position(|&u| u == 0) {
        return Err(PyValueError::new_err(format!(
            "node {i} is no corner of a triangle: every node must be in a triangle, the \
             corners numbered first"
        )));
    }
    if let Some(m) = &mids {
        for &v in m.iter().flatten() {
            if (v as usize) < nc {
                return Err(PyValueError::new_err(format!(
                    "midpoint node {v} is numbered among the {nc} corner nodes: number the \
                     corners first, then the midpoints"
                )));
            }
            used[v as usize] = 2;
        }
    }
    if let Some(i) = used.iter().position(|&u| u == 0) {
        return Err(PyValueError::new_err(format!("node {i} is in no triangle")));
    }
    if n_fixed > nc {
        return Err(PyValueError::new_err(format!(
            "n_fixed={n_fixed}, but there are {nc} corner nodes"
        )));
    }
    let mut mesh = Mesh::from_triangles(p, corners, n_fixed);
    if let Some(mid) = mids {
        let mut em = vec![u32::MAX; mesh.edges.len()];
        for (t, m) in mid.iter().enumerate() {
            for (k, &mk) in m.iter().enumerate() {
                let e = mesh.triangle_edges[t][k] as usize;
                if em[e] != u32::MAX && em[e] != mk {
                    let [a, b] = mesh.edges[e];
                    return Err(PyValueError::new_err(format!(
                        "edge {a}–{b} has two midpoint nodes, {} and {mk}",
                        em[e]
                    )));
                }
                em[e] = mk;
            }
        }
        mesh.mid_nodes = Some(mid);
        mesh.edge_midpoints = Some(em);
        mesh.rebuild_topology();
    }
    mesh.validate()
        .map_err(|e| errors::MeshError::new_err(e.to_string()))?;
    Ok(mesh)
}

fn check_row<const K: usize>(r: &[i64; K], n: usize, t: usize) -> PyResult<[u32; K]> {
    for &v in r {
        if v < 0 || v as usize >= n {
            return Err(PyValueError::new_err(format!(
                "triangle {t} refers to node {v}, but there are {n} nodes (0 to {})",
                n.saturating_sub(1)
            )));
        }
    }
    Ok(r.map(|v| v as u32))
}

/// Reads a mesh file in any format kmg writes but SVG (Gmsh MSH 4.1/2.2 ASCII or binary, VTU,
/// legacy VTK, Triangle, MATLAB, JSON), the format from `format` or the extension; its
/// boundary groups become the tags. The mesh has no geometry (see `Mesh(points,
/// triangles)`). Raises `OSError` naming the file and what is wrong.
#[pyfunction]
#[pyo3(signature = (path, format=None))]
pub fn read(py: Python<'_>, path: &Bound<'_, PyAny>, format: Option<&str>) -> PyResult<PyMesh> {
    let p: String = py
        .import("os")?
        .call_method1("fspath", (path,))?
        .extract()?;
    let path = Path::new(&p);
    let format = match format {
        Some(name) => Format::from_name(name)
            .ok_or_else(|| PyValueError::new_err(format!("unknown mesh format {name:?}")))?,
        None => Format::from_path(path).ok_or_else(|| {
            PyValueError::new_err(format!(
                "cannot tell the format of {p:?} from its extension; give format="
            ))
        })?,
    };
    if !format.can_read() {
        return Err(PyValueError::new_err(format!(
            "kmg writes {} but does not read it",
            format.name()
        )));
    }
    let mesh = py
        .detach(|| io::read_mesh(path, format))
        .map_err(|e| errors::from_io(&e))?;
    Ok(PyMesh::unattached(mesh, true, RunStats::default()))
}

/// A triangular mesh for the finite element method.
///
/// Arrays (read-only NumPy arrays, made once): `points` (n, 2) float64, `triangles` (m, 3) or
/// (m, 6) int64 (counter-clockwise corners, then the midpoints of edges 1–2, 2–3, 3–1),
/// `edges` (e, 2), `neighbours` (m, 3) (the triangle across local edge k = corners k, k+1;
/// −1 on the boundary), `boundary_edges` (b, 2) (domain on the left), `boundary_tags` (b,)
/// indices into `tag_names`, `boundary_nodes`, `quality` (m,) float64. `p, t = mesh` unpacks
/// points and triangles, as distmesh returns them.
#[pyclass(module = "kmg", name = "Mesh", frozen)]
pub struct PyMesh {
    pub mesh: Arc<Mesh>,
    pub geometry: Arc<dyn Distance>,
    pub fixed: Vec<DVec2>,
    pub curved: bool,
    pub converged: bool,
    pub stats: RunStats,
    pub callables: Callables,
    /// Calls into Python and points they carried, for `fd` and `fh`, during the run.
    counts: [Option<(u64, u64)>; 2],
    arrays: [PyOnceLock<Py<PyAny>>; 11],
    /// Achieved over asked edge length of the run's mesh before refinement (`stats`'s
    /// `size_fidelity`; pickled).
    pub size_fidelity: Option<kmg_core::size::SizeFidelity>,
}

fn read_only<'py>(a: Bound<'py, PyAny>) -> PyResult<Py<PyAny>> {
    a.getattr("flags")?.setattr("writeable", false)?;
    Ok(a.unbind())
}

fn index_array<'py, const K: usize>(py: Python<'py>, rows: &[[u32; K]]) -> Bound<'py, PyAny> {
    let flat: Vec<i64> = rows
        .iter()
        .flat_map(|r| r.map(|v| if v == NO_NEIGHBOUR { -1 } else { i64::from(v) }))
        .collect();
    Array2::from_shape_vec((rows.len(), K), flat)
        .expect("rows of K")
        .into_pyarray(py)
        .into_any()
}

fn index_vec<'py>(py: Python<'py>, v: &[u32]) -> Bound<'py, PyAny> {
    Array1::from_vec(v.iter().map(|&i| i64::from(i)).collect::<Vec<_>>())
        .into_pyarray(py)
        .into_any()
}

/// An (n, 2) float64 array of points.
pub fn points_array<'py>(py: Python<'py>, points: &[DVec2]) -> Bound<'py, PyAny> {
    let flat: Vec<f64> = points.iter().flat_map(|p| [p.x, p.y]).collect();
    Array2::from_shape_vec((points.len(), 2), flat)
        .expect("rows of 2")
        .into_pyarray(py)
        .into_any()
}

/// An (m, K) int64 array.
pub fn rows_array<'py, const K: usize>(py: Python<'py>, rows: &[[u32; K]]) -> Bound<'py, PyAny> {
    index_array(py, rows)
}

/// A 1-d int64 array.
pub fn indices_array<'py>(py: Python<'py>, v: &[u32]) -> Bound<'py, PyAny> {
    index_vec(py, v)
}

impl PyMesh {
    /// Wraps a mesh.
    pub fn new(
        mesh: Mesh,
        geometry: Arc<dyn Distance>,
        fixed: Vec<DVec2>,
        curved: bool,
        converged: bool,
        stats: RunStats,
        callables: Callables,
    ) -> Self {
        Self {
            mesh: Arc::new(mesh),
            geometry,
            fixed,
            curved,
            converged,
            stats,
            counts: [
                callables.fd.as_ref().map(|f| f.counts()),
                callables.fh.as_ref().map(|f| f.counts()),
            ],
            callables,
            arrays: std::array::from_fn(|_| PyOnceLock::new()),
            size_fidelity: None,
        }
    }

    /// A mesh without geometry or callables (from arrays, a file or a pickle).
    pub fn unattached(mesh: Mesh, converged: bool, stats: RunStats) -> Self {
        let fixed = mesh.points[..mesh.n_fixed.min(mesh.points.len())].to_vec();
        Self::new(
            mesh,
            Arc::new(NoGeometry),
            fixed,
            false,
            converged,
            stats,
            Callables::default(),
        )
    }

    fn derived(&self, mesh: Mesh, curved: bool) -> Self {
        let mut m = Self::new(
            mesh,
            self.geometry.clone(),
            self.fixed.clone(),
            curved,
            self.converged,
            self.stats.clone(),
            self.callables.clone(),
        );
        m.counts = self.counts;
        m
    }

    fn array(
        &self,
        py: Python<'_>,
        k: usize,
        make: impl FnOnce(Python<'_>) -> Bound<'_, PyAny>,
    ) -> PyResult<Py<PyAny>> {
        let cell = &self.arrays[k];
        if let Some(a) = cell.get(py) {
            return Ok(a.clone_ref(py));
        }
        let a = read_only(make(py))?;
        Ok(cell.get_or_init(py, || a).clone_ref(py))
    }

    /// `levels` regular refinements (see `refine`).
    pub fn refine_levels(&self, py: Python<'_>, levels: usize) -> PyResult<Self> {
        if self.mesh.order() != 1 {
            return Err(PyValueError::new_err(
                "refine a 3-node mesh, then call to_quadratic",
            ));
        }
        let estimate = (self.mesh.triangles.len() as u64)
            .saturating_mul(4u64.saturating_pow(levels.min(64) as u32));
        if estimate > MAX_TRIANGLES {
            return Err(PyValueError::new_err(format!(
                "refine({levels}) would make about {estimate} triangles (limit {MAX_TRIANGLES})"
            )));
        }
        // On a worker thread; this one checks Ctrl+C every few milliseconds and stops the
        // refinement through refine_with's callback.
        let stop = AtomicBool::new(false);
        let mesh = &*self.mesh;
        let geometry = &*self.geometry;
        let mut interrupted = None;
        let refined = std::thread::scope(|sc| {
            let worker = sc.spawn(|| {
                kmg_core::refine_with(mesh, geometry, levels, Parallelism::Sequential, &|_| {
                    !stop.load(Ordering::Relaxed)
                })
            });
            while !worker.is_finished() {
                py.detach(|| std::thread::sleep(SIGNAL_EVERY));
                if interrupted.is_none()
                    && let Err(e) = py.check_signals()
                {
                    stop.store(true, Ordering::Relaxed);
                    for f in self.callables.all() {
                        f.halt();
                    }
                    interrupted = Some(e);
                }
            }
            py.detach(|| worker.join())
        });
        if let Some(e) = interrupted {
            let _ = self.check_errors();
            return Err(e);
        }
        self.check_errors()?;
        let mesh = match refined {
            Ok(Some(m)) => m,
            Ok(None) => return Err(errors::MeshError::new_err("the refinement was stopped")),
            Err(_) => {
                return Err(errors::MeshError::new_err(
                    "internal error in the refinement",
                ));
            }
        };
        Ok(self.derived(mesh, self.curved))
    }
    /// The 6-node mesh (see `to_quadratic`).
    pub fn quadratic(&self, py: Python<'_>, curved: bool) -> PyResult<Self> {
        if self.mesh.order() != 1 {
            return Err(PyValueError::new_err(
                "the mesh has 6-node triangles already",
            ));
        }
        // Short of memory: Python's MemoryError naming the estimate and the limit, no abort.
        // On a thread of its own, so that Ctrl+C returns at once (the conversion has no
        // callback to stop it: it finishes in the background and its result is dropped).
        let (mesh, geometry) = (self.mesh.clone(), self.geometry.clone());
        let worker = std::thread::spawn(move || {
            kmg_core::refine::try_to_quadratic(&mesh, &*geometry, curved, None)
        });
        while !worker.is_finished() {
            py.detach(|| std::thread::sleep(SIGNAL_EVERY));
            if let Err(e) = py.check_signals() {
                // With Python callables, they answer NaN from now on (no more calls into
                // Python), so the conversion ends soon: wait for it, then make them usable
                // again. Without, it goes on in the background and its result is dropped.
                if self.callables.any() {
                    for f in self.callables.all() {
                        f.halt();
                    }
                    let _ = py.detach(|| worker.join());
                    let _ = self.check_errors();
                }
                return Err(e);
            }
        }
        let mesh = py
            .detach(|| worker.join())
            .map_err(|_| errors::MeshError::new_err("internal error in the 6-node conversion"))?;
        self.check_errors()?;
        let mesh = mesh.map_err(|e| pyo3::exceptions::PyMemoryError::new_err(e.to_string()))?;
        Ok(self.derived(mesh, curved))
    }

    fn check_errors(&self) -> PyResult<()> {
        match crate::callbacks::take_errors(&self.callables.all()) {
            Some(e) => Err(e),
            None => Ok(()),
        }
    }
}

#[pymethods]
impl PyMesh {
    /// Node coordinates, (n, 2) float64.
    #[getter]
    fn points(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        self.array(py, 0, |py| points_array(py, &self.mesh.points))
    }
    /// Triangles, (m, 3) or (m, 6) int64.
    #[getter]
    fn triangles(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        self.array(py, 1, |py| match &self.mesh.mid_nodes {
            None => index_array(py, &self.mesh.triangles),
            Some(mid) => {
                let rows: Vec<[u32; 6]> = self
                    .mesh
                    .triangles
                    .iter()
                    .zip(mid)
                    .map(|(c, m)| [c[0], c[1], c[2], m[0], m[1], m[2]])
                    .collect();
                index_array(py, &rows)
            }
        })
    }
    /// Unique edges `[a, b]`, a < b, sorted; (e, 2) int64.
    #[getter]
    fn edges(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        self.array(py, 2, |py| index_array(py, &self.mesh.edges))
    }
    /// The triangle across each local edge, −1 on the boundary; (m, 3) int64.
    #[getter]
    fn neighbours(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        self.array(py, 3, |py| index_array(py, &self.mesh.neighbours))
    }
    /// Boundary edges with the domain on their left; (b, 2) int64.
    #[getter]
    fn boundary_edges(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        self.array(py, 4, |py| index_array(py, &self.mesh.boundary_edges))
    }
    /// The tag of each boundary edge, an index into `tag_names`; (b,) int64.
    #[getter]
    fn boundary_tags(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        self.array(py, 5, |py| index_vec(py, &self.mesh.boundary_tags))
    }
    /// Sorted boundary nodes; int64.
    #[getter]
    fn boundary_nodes(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        self.array(py, 6, |py| index_vec(py, &self.mesh.boundary_nodes))
    }
    /// The quality q = 2 r_in / r_out of each triangle; (m,) float64.
    #[getter]
    fn quality(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        self.array(py, 7, |py| {
            Array1::from_vec(self.mesh.qualities())
                .into_pyarray(py)
                .into_any()
        })
    }
    /// The names of the boundary tags (and of the interfaces' and curves' tags).
    #[getter]
    fn tag_names(&self) -> Vec<String> {
        self.mesh.tag_names.clone()
    }
    /// The region of each triangle, an index into `region_names` (all 0 for a mesh without
    /// regions); (m,) int64.
    #[getter]
    fn regions(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        self.array(py, 8, |py| {
            let r: Vec<u32> = (0..self.mesh.triangles.len())
                .map(|t| self.mesh.region_of(t))
                .collect();
            index_vec(py, &r)
        })
    }
    /// The names of the regions (`["domain"]` for a mesh without regions).
    #[getter]
    fn region_names(&self) -> Vec<String> {
        if self.mesh.region_names.is_empty() {
            vec![kmg_core::DEFAULT_REGION.to_owned()]
        } else {
            self.mesh.region_names.clone()
        }
    }
    /// The inner edges (on interfaces between regions and on embedded curves), oriented with
    /// their left region on the left; (k, 2) int64.
    #[getter]
    fn inner_edges(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        self.array(py, 9, |py| {
            let e: Vec<[u32; 2]> = self.mesh.inner_edges.iter().map(|e| e.nodes).collect();
            index_array(py, &e)
        })
    }
    /// The tag of each inner edge, an index into `tag_names`; (k,) int64.
    #[getter]
    fn inner_tags(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        let t: Vec<u32> = self.mesh.inner_edges.iter().map(|e| e.tag).collect();
        read_only(index_vec(py, &t))
    }
    /// The regions on the left and on the right of each inner edge (equal for a curve inside
    /// one region), indices into `region_names`; (k, 2) int64.
    #[getter]
    fn inner_sides(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        self.array(py, 10, |py| {
            let s: Vec<[u32; 2]> = self
                .mesh
                .inner_edges
                .iter()
                .map(|e| [e.left, e.right])
                .collect();
            index_array(py, &s)
        })
    }
    /// The first `n_fixed` nodes are the fixed points.
    #[getter]
    fn n_fixed(&self) -> usize {
        self.mesh.n_fixed
    }
    /// 1 for 3-node, 2 for 6-node triangles.
    #[getter]
    fn order(&self) -> u8 {
        self.mesh.order()
    }
    /// Whether the mesher converged with every triangle at q >= q_min.
    #[getter]
    fn converged(&self) -> bool {
        self.converged
    }
    /// Iterations of the mesher, every level of a multilevel start counted (the sum of
    /// `level_iterations`).
    #[getter]
    fn iterations(&self) -> usize {
        self.stats.iterations + self.stats.coarse_iterations
    }
    /// Iterations of each level, the coarsest first and the finest (the polish sweeps
    /// included) last; one entry unless the start is multilevel.
    #[getter]
    fn level_iterations(&self) -> Vec<usize> {
        let mut v = self.stats.level_iterations.clone();
        v.push(self.stats.iterations);
        v
    }
    /// The mesher's counters, the mesh's sizes and quality, and (with Python callables) how
    /// often `fd` and `fh` were called during the run and for how many points.
    #[getter]
    fn stats<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        // The core's run report (the keys of `kmg mesh --stats-json`), as a dict.
        let mut report = RunReport::new(&self.mesh, &self.stats, self.converged);
        if let Some((calls, points)) = self.counts[0] {
            (report.fd_calls, report.fd_points) = (Some(calls), Some(points));
        }
        if let Some((calls, points)) = self.counts[1] {
            (report.fh_calls, report.fh_points) = (Some(calls), Some(points));
        }
        report.size_fidelity = self.size_fidelity.clone();
        let value = serde_json::to_value(&report)
            .map_err(|e| PyValueError::new_err(format!("the run report: {e}")))?;
        let d = PyDict::new(py);
        if let serde_json::Value::Object(fields) = value {
            for (key, v) in fields {
                // The output's fields (`curved`, `format`, `files`) describe what `kmg mesh`
                // wrote; a Python mesh has its own `write`, and a pickled one no geometry.
                if !matches!(
                    key.as_str(),
                    "sharp_corners" | "curved" | "format" | "files"
                ) {
                    d.set_item(key, json_to_py(py, &v)?)?;
                }
            }
        }
        // Fixed corners sharper than q_min allows: where, their interior angle in degrees
        // and the best quality a triangle there can have (Python's own keys).
        let corners = PyList::empty(py);
        for c in &report.sharp_corners {
            let cd = PyDict::new(py);
            cd.set_item("x", c.x)?;
            cd.set_item("y", c.y)?;
            cd.set_item("angle", c.angle_deg)?;
            cd.set_item("bound", c.bound)?;
            corners.append(cd)?;
        }
        d.set_item("sharp_corners", corners)?;
        Ok(d)
    }
    /// The signed area of each triangle (its corners); (m,) float64.
    fn areas(&self, py: Python<'_>) -> Py<PyAny> {
        Array1::from_vec(self.mesh.areas())
            .into_pyarray(py)
            .into_any()
            .unbind()
    }
    /// Checks every invariant of the mesh (kmg-core's `validate_on`: topology, orientation,
    /// boundary nodes on the boundary, nodes inside, fixed points unmoved); raises
    /// `kmg.MeshError` naming the first violation.
    fn validate(&self, py: Python<'_>) -> PyResult<()> {
        if let Some(fd) = &self.callables.fd {
            // The nodes and every edge's midpoint (where the boundary-edge checks look), in
            // one call.
            let p = &self.mesh.points;
            let mut pts = p.clone();
            pts.extend(
                self.mesh
                    .edges
                    .iter()
                    .map(|e| (p[e[0] as usize] + p[e[1] as usize]) * 0.5),
            );
            fd.prefetch(py, &pts);
        }
        let r = py.detach(|| {
            self.mesh
                .validate_on(&*self.geometry, &self.fixed, self.curved)
        });
        self.check_errors()?;
        r.map_err(|e| errors::MeshError::new_err(e.to_string()))
    }
    /// `levels` regular 1 → 4 refinements (boundary midpoints projected onto the boundary).
    #[pyo3(signature = (levels=1))]
    fn refine(&self, py: Python<'_>, levels: usize) -> PyResult<Self> {
        self.refine_levels(py, levels)
    }
    /// The 6-node mesh: a midpoint node on every edge; with `curved`, boundary midpoints are
    /// projected onto the curved boundary. Raises `MemoryError` (the estimate and the limit)
    /// where its memory cannot be had.
    #[pyo3(signature = (curved=false))]
    fn to_quadratic(&self, py: Python<'_>, curved: bool) -> PyResult<Self> {
        self.quadratic(py, curved)
    }
    /// Writes the mesh with kmg-core's writers; the format is the name given (msh, msh22,
    /// msh-binary, msh22-binary, vtu, vtk, triangle, matlab, json, svg) or comes from the
    /// extension. Returns the paths written. Raises `OSError` naming the file.
    #[pyo3(signature = (path, format=None))]
    fn write(
        &self,
        py: Python<'_>,
        path: &Bound<'_, PyAny>,
        format: Option<&str>,
    ) -> PyResult<Vec<String>> {
        let p: String = py
            .import("os")?
            .call_method1("fspath", (path,))?
            .extract()?;
        let path = Path::new(&p);
        let format = match format {
            Some(name) => Format::from_name(name)
                .ok_or_else(|| PyValueError::new_err(format!("unknown mesh format {name:?}")))?,
            None => Format::from_path(path).ok_or_else(|| {
                PyValueError::new_err(format!(
                    "cannot tell the format of {p:?} from its extension; give format="
                ))
            })?,
        };
        let written = py
            .detach(|| io::write_mesh(path, &self.mesh, format))
            .map_err(|e| errors::from_io(&e))?;
        Ok(written.iter().map(|p| p.display().to_string()).collect())
    }
    /// A `meshio.Mesh` (meshio must be installed): "triangle"/"triangle6" and "line"/"line3"
    /// cells, one cell set per boundary tag (and "domain"), `gmsh:physical` /
    /// `gmsh:geometrical` cell data and the tag names in `field_data`. Two caveats of meshio:
    /// a `.msh` file needs `file_format="gmsh"` (by its extension meshio takes `.msh` for
    /// ANSYS), and meshio's `.vtu` writer keeps the groups' numbers (`gmsh:physical`) but
    /// drops their names. `Mesh.write` keeps numbers and names in every format. A mesh with
    /// regions: a physical surface and a cell set per region (named after it, instead of
    /// "domain"; the triangles' `gmsh:physical` is `len(tag_names) + 1 + region`), and the
    /// inner edges as line blocks after the boundary lines, in their tag's group and cell set.
    fn to_meshio<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyAny>> {
        slf.py()
            .import("kmg._meshio")?
            .call_method1("to_meshio", (slf,))
    }
    /// `p, t = mesh`: points and triangles, as distmesh returns them.
    fn __iter__<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyAny>> {
        let py = slf.py();
        let me = slf.get();
        let l = PyList::new(py, [me.points(py)?, me.triangles(py)?])?;
        l.call_method0("__iter__")
    }
    fn __repr__(&self) -> String {
        let q = self.mesh.quality_stats();
        let order = if self.mesh.order() == 2 {
            ", 6-node"
        } else {
            ""
        };
        let unconverged = if self.converged {
            ""
        } else {
            ", not converged"
        };
        format!(
            "<kmg.Mesh {} nodes, {} triangles{order}, q_min {:.3}, tags {}{unconverged}>",
            self.mesh.points.len(),
            self.mesh.triangles.len(),
            q.q_min,
            self.mesh.tag_names.join("|"),
        )
    }

    /// A mesh from arrays: `points` (n, 2), `triangles` (m, 3), or (m, 6) with the corner
    /// nodes numbered before the midpoints. Checked: indices in range, no degenerate
    /// triangle, every node in a triangle, a valid triangulation (`validate()`); clockwise
    /// triangles are turned counter-clockwise. The boundary edges, nodes and neighbours are
    /// built; the boundary edges are named "boundary", or by `tags`, a callable from their
    /// (b, 2) midpoints to b names. The first `n_fixed` nodes count as fixed. Such a mesh (and
    /// one read from a file or unpickled) has no geometry: `refine` and `to_quadratic` keep
    /// the boundary midpoints on the straight edges.
    #[new]
    #[pyo3(signature = (points, triangles, *, n_fixed=0, tags=None))]
    fn py_new(
        py: Python<'_>,
        points: &Bound<'_, PyAny>,
        triangles: &Bound<'_, PyAny>,
        n_fixed: usize,
        tags: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let mut mesh = mesh_from_arrays(py, points, triangles, n_fixed)?;
        if let Some(t) = tags.filter(|t| !t.is_none()) {
            crate::apply_tags(py, &mut mesh, t)?;
        }
        Ok(Self::unattached(mesh, true, RunStats::default()))
    }

    /// Pickling: the whole mesh (exact), `converged`, the run's counters and the achieved
    /// sizes; the geometry and the callables are not kept (see `Mesh(points, triangles)`).
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, (String,))> {
        let py = slf.py();
        let me = slf.get();
        let state = serde_json::json!({
            "mesh": &*me.mesh,
            "converged": me.converged,
            "stats": &me.stats,
            "size_fidelity": &me.size_fidelity,
        });
        let text = serde_json::to_string(&state)
            .map_err(|e| errors::MeshError::new_err(format!("cannot pickle the mesh: {e}")))?;
        let f = py
            .import("kmg._kmg")?
            .getattr("Mesh")?
            .getattr("_from_state")?;
        Ok((f, (text,)))
    }

    /// The mesh of a pickled state (see `__reduce__`), checked with `validate()`.
    #[staticmethod]
    fn _from_state(state: &str) -> PyResult<Self> {
        #[derive(serde::Deserialize)]
        struct State {
            mesh: Mesh,
            converged: bool,
            stats: RunStats,
            #[serde(default)]
            size_fidelity: Option<kmg_core::size::SizeFidelity>,
        }
        let s: State = serde_json::from_str(state)
            .map_err(|e| PyValueError::new_err(format!("not a pickled kmg.Mesh: {e}")))?;
        s.mesh
            .validate()
            .map_err(|e| errors::MeshError::new_err(format!("the pickled mesh: {e}")))?;
        let mut m = Self::unattached(s.mesh, s.converged, s.stats);
        m.size_fidelity = s.size_fidelity;
        Ok(m)
    }

    /// Draws the mesh with matplotlib (which must be installed): the triangles coloured by
    /// their quality q, the boundary edges by tag, on `ax` (a new figure's when None).
    /// Returns the axes.
    #[pyo3(signature = (ax=None, *, quality=true, boundary=true))]
    fn plot<'py>(
        slf: &Bound<'py, Self>,
        ax: Option<&Bound<'py, PyAny>>,
        quality: bool,
        boundary: bool,
    ) -> PyResult<Bound<'py, PyAny>> {
        slf.py()
            .import("kmg._plot")?
            .call_method1("plot", (slf, ax, quality, boundary))
    }
}

/// A JSON value of the run report as a Python object (numbers, booleans, strings, lists;
/// `null` as `None`).
fn json_to_py<'py>(py: Python<'py>, v: &serde_json::Value) -> PyResult<Bound<'py, PyAny>> {
    use pyo3::IntoPyObjectExt;
    Ok(match v {
        serde_json::Value::Null => py.None().into_bound(py),
        serde_json::Value::Bool(b) => b.into_bound_py_any(py)?,
        serde_json::Value::Number(n) => match (n.as_u64(), n.as_i64()) {
            (Some(u), _) => u.into_bound_py_any(py)?,
            (None, Some(i)) => i.into_bound_py_any(py)?,
            _ => n.as_f64().unwrap_or(f64::NAN).into_bound_py_any(py)?,
        },
        serde_json::Value::String(s) => s.into_bound_py_any(py)?,
        serde_json::Value::Array(a) => {
            let l = PyList::empty(py);
            for x in a {
                l.append(json_to_py(py, x)?)?;
            }
            l.into_any()
        }
        serde_json::Value::Object(o) => {
            let d = PyDict::new(py);
            for (k, x) in o {
                d.set_item(k, json_to_py(py, x)?)?;
            }
            d.into_any()
        }
    })
}
