//! `kmg.Mesh`: a finished mesh as NumPy arrays, with refinement, 6-node conversion, files and
//! meshio.

use std::path::Path;
use std::sync::Arc;

use kmg_core::geometry::Distance;
use kmg_core::io::{self, Format};
use kmg_core::output::{Output, OutputError, RunReport};
use kmg_core::{DVec2, Mesh, NO_NEIGHBOUR, Parallelism, RunStats};
use numpy::IntoPyArray;
use numpy::ndarray::{Array1, Array2};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyDict, PyList};

use crate::errors;
use crate::scene::Callables;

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
    pub mesh: Mesh,
    pub geometry: Arc<dyn Distance>,
    pub fixed: Vec<DVec2>,
    pub curved: bool,
    pub converged: bool,
    pub stats: RunStats,
    pub callables: Callables,
    /// Calls into Python and points they carried, for `fd` and `fh`, during the run.
    counts: [Option<(u64, u64)>; 2],
    arrays: [PyOnceLock<Py<PyAny>>; 8],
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
            mesh,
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
        }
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

    /// The core's output pipeline ([`kmg_core::output::produce`]) on this mesh: refinement
    /// levels or the 6-node conversion, checked as `kmg mesh` checks them (triangle count,
    /// memory: Python's `MemoryError` naming the estimate and the limit, no abort).
    fn produce(&self, py: Python<'_>, output: &Output) -> PyResult<Mesh> {
        let out = py.detach(|| {
            kmg_core::output::produce(self.mesh.clone(), &*self.geometry, output, &mut |_| true)
        });
        self.check_errors()?;
        match out {
            Ok(p) => Ok(p.mesh),
            Err(e @ (OutputError::RefineMemory(_) | OutputError::QuadraticMemory(_))) => {
                Err(pyo3::exceptions::PyMemoryError::new_err(e.to_string()))
            }
            Err(e) => Err(PyValueError::new_err(e.to_string())),
        }
    }

    /// `levels` regular refinements (see `refine`).
    pub fn refine_levels(&self, py: Python<'_>, levels: usize) -> PyResult<Self> {
        if self.mesh.order() != 1 {
            return Err(PyValueError::new_err(
                "refine a 3-node mesh, then call to_quadratic",
            ));
        }
        let output = Output {
            refine: u32::try_from(levels).unwrap_or(u32::MAX),
            parallelism: Parallelism::Sequential,
            ..Output::default()
        };
        let mesh = self.produce(py, &output)?;
        Ok(self.derived(mesh, self.curved))
    }
    /// The 6-node mesh (see `to_quadratic`).
    pub fn quadratic(&self, py: Python<'_>, curved: bool) -> PyResult<Self> {
        if self.mesh.order() != 1 {
            return Err(PyValueError::new_err(
                "the mesh has 6-node triangles already",
            ));
        }
        let output = Output {
            order: 2,
            curved,
            ..Output::default()
        };
        let mesh = self.produce(py, &output)?;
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
    /// The names of the boundary tags.
    #[getter]
    fn tag_names(&self) -> Vec<String> {
        self.mesh.tag_names.clone()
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
    /// Iterations of the mesher.
    #[getter]
    fn iterations(&self) -> usize {
        self.stats.iterations
    }
    /// The mesher's counters, the mesh's sizes and quality, and (with Python callables) how
    /// often `fd` and `fh` were called during the run and for how many points.
    #[getter]
    fn stats<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        // The core's run report (the keys of `kmg mesh --stats-json`), as a dict.
        let mut report = RunReport::new(&self.mesh, &self.stats, self.converged);
        report.curved = self.curved && self.mesh.order() == 2;
        if let Some((calls, points)) = self.counts[0] {
            (report.fd_calls, report.fd_points) = (Some(calls), Some(points));
        }
        if let Some((calls, points)) = self.counts[1] {
            (report.fh_calls, report.fh_points) = (Some(calls), Some(points));
        }
        let value = serde_json::to_value(&report)
            .map_err(|e| PyValueError::new_err(format!("the run report: {e}")))?;
        let d = PyDict::new(py);
        if let serde_json::Value::Object(fields) = value {
            for (key, v) in fields {
                if key != "sharp_corners" {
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
            fd.prefetch(py, &self.mesh.points);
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
    /// `gmsh:geometrical` cell data and the tag names in `field_data`, so meshio's Gmsh and VTU
    /// writers keep the groups.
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
        format!(
            "kmg.Mesh({} nodes, {} triangles (order {}), {} boundary edges, tags {:?}, q_min {:.4}, converged {})",
            self.mesh.points.len(),
            self.mesh.triangles.len(),
            self.mesh.order(),
            self.mesh.boundary_edges.len(),
            self.mesh.tag_names,
            self.mesh.quality_stats().q_min,
            self.converged
        )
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
