//! `kmg.Scene`: a scene file, RON text, a built-in example or a distmesh-style call, with the
//! keyword overrides of `kmg.mesh`.

use std::sync::Arc;

use kmg_core::geometry::Distance;
use kmg_core::scene_file::{self, SceneFile};
use kmg_core::size::ExprSize;
use kmg_core::{BBox, DVec2, Expression, Scene, SizeFunction, examples};
use numpy::PyReadonlyArray1;
use pyo3::prelude::*;
use pyo3::types::{PyAnyMethods, PyDict, PyString, PyStringMethods};

use crate::callbacks::{PyDistance, PyFn, PySize};
use crate::{errors, params};

/// The Python callables of a scene (for prefetching and their errors).
#[derive(Clone, Default)]
pub struct Callables {
    /// `fd`, when it is a Python callable.
    pub fd: Option<Arc<PyFn>>,
    /// `fh`, when it is a Python callable.
    pub fh: Option<Arc<PyFn>>,
}

impl Callables {
    /// Both, as a list.
    pub fn all(&self) -> Vec<Arc<PyFn>> {
        self.fd.iter().chain(&self.fh).cloned().collect()
    }
    /// Whether there is any.
    pub fn any(&self) -> bool {
        self.fd.is_some() || self.fh.is_some()
    }
}

/// A scene: the domain, the size function, h0, the bounding box, the fixed points, the
/// mesher's parameters, and the refinement levels and element order applied after meshing.
///
/// Build one with `Scene(source)` (a path to a scene file, or RON text), `Scene.example(name)`
/// or `Scene.distmesh(fd, fh, h0, bbox, pfix)`; `replace(...)` gives a copy with overrides.
#[pyclass(module = "kmg", name = "Scene", frozen)]
#[derive(Clone)]
pub struct PyScene {
    pub scene: Scene,
    pub file: Option<SceneFile>,
    pub refine: u32,
    pub order: u8,
    pub curved: bool,
    pub callables: Callables,
    pub label: String,
    /// `tags=`: a Python callable from the (b, 2) midpoints of the boundary edges to their
    /// names, applied to every mesh of the scene.
    pub tags: Option<Arc<Py<PyAny>>>,
}

impl PyScene {
    fn from_file(file: SceneFile, label: String) -> PyResult<Self> {
        let scene = file.to_scene().map_err(|e| errors::from_scene(&e))?;
        Ok(Self {
            scene,
            refine: file.refine,
            order: file.order,
            curved: file.params.curved_midpoints,
            file: Some(file),
            callables: Callables::default(),
            label,
            tags: None,
        })
    }

    /// [`PyScene::from_any`], or a shape of the geometry builder (an object with
    /// `__kmg_shape__`), meshed at the `h0` of the keywords.
    pub fn from_any_with(obj: &Bound<'_, PyAny>, kw: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        // A shapely Polygon or MultiPolygon, through the builder.
        let converted;
        let obj = if !obj.hasattr("__kmg_shape__")? && obj.hasattr("geom_type")? {
            converted = obj
                .py()
                .import("kmg._shapes")?
                .call_method1("from_shapely", (obj,))?;
            &converted
        } else {
            obj
        };
        if obj.hasattr("__kmg_shape__")? {
            let h0 = match kw {
                Some(k) => k.get_item("h0")?.filter(|v| !v.is_none()),
                None => None,
            };
            let Some(h0) = h0 else {
                return Err(errors::bad_argument(
                    "a shape needs h0=: the edge length of its mesh".to_owned(),
                ));
            };
            let h0 = params::positive("h0", &h0)?;
            let text: String = obj.call_method1("to_ron", (h0,))?.extract()?;
            let mut s = Self::from_ron_text(&text)?;
            s.label = "shape".to_owned();
            return Ok(s);
        }
        Self::from_any(obj)
    }

    /// A scene from a `kmg.Scene`, a path (`str` or `os.PathLike`) or RON text.
    pub fn from_any(obj: &Bound<'_, PyAny>) -> PyResult<Self> {
        if let Ok(s) = obj.cast::<PyScene>() {
            return Ok(s.get().clone());
        }
        if let Ok(text) = obj.cast::<PyString>() {
            let text: &str = &text.to_cow()?;
            if looks_like_ron(text) {
                return Self::from_ron_text(text);
            }
            return Self::load_path(text);
        }
        let os = obj.py().import("os")?;
        match os.call_method1("fspath", (obj,)) {
            Ok(p) => Self::load_path(&p.extract::<String>()?),
            Err(_) => Err(errors::bad_argument(format!(
                "a scene must be a kmg.Scene, a path to a scene file or RON text, not {}",
                obj.get_type().name()?
            ))),
        }
    }

    fn from_ron_text(text: &str) -> PyResult<Self> {
        let file = scene_file::parse(text).map_err(|e| errors::from_scene(&e))?;
        Self::from_file(file, "scene".to_owned())
    }

    fn load_path(path: &str) -> PyResult<Self> {
        let file = scene_file::load(path).map_err(|e| errors::from_scene(&e))?;
        let label = std::path::Path::new(path)
            .file_stem()
            .map_or_else(|| "scene".to_owned(), |s| s.to_string_lossy().into_owned());
        Self::from_file(file, label)
    }

    /// Copies the scene's values into its scene file (for `to_ron`).
    pub fn sync_file(&mut self) {
        if let Some(file) = &mut self.file {
            // With size objects the mesher's h0 is the finest length asked, not the file's.
            if !file.depends_on_h0() {
                file.h0 = self.scene.h0;
            }
            file.params = self.scene.params.clone();
            file.refine = self.refine;
            file.order = self.order;
            if let (kmg_core::SizeSpec::Geometric { alpha }, SizeFunction::Geometric { alpha: a }) =
                (&mut file.size, &self.scene.size)
            {
                *alpha = *a;
            }
        }
    }

    /// [`PyScene::distmesh`] with the keywords of `kmg.distmesh` applied (`alpha` among them).
    pub fn distmesh_with(
        fd: &Bound<'_, PyAny>,
        fh: Option<&Bound<'_, PyAny>>,
        h0: &Bound<'_, PyAny>,
        bbox: &Bound<'_, PyAny>,
        pfix: Option<&Bound<'_, PyAny>>,
        kwargs: Option<&Bound<'_, PyDict>>,
        func: &str,
    ) -> PyResult<Self> {
        let alpha = match kwargs {
            Some(kw) => kw.get_item("alpha")?,
            None => None,
        };
        let s = Self::distmesh(fd, fh, h0, bbox, pfix, alpha.as_ref())?;
        params::apply(&s, kwargs, func, &["h0"])
    }

    /// The scene of `distmesh(fd, fh, h0, bbox, pfix)`.
    pub fn distmesh(
        fd: &Bound<'_, PyAny>,
        fh: Option<&Bound<'_, PyAny>>,
        h0: &Bound<'_, PyAny>,
        bbox: &Bound<'_, PyAny>,
        pfix: Option<&Bound<'_, PyAny>>,
        alpha: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let h0 = params::positive("h0", h0)?;
        let alpha = match alpha {
            Some(a) if !a.is_none() => Some(params::positive("alpha", a)?),
            _ => None,
        };
        let bbox_arg = bbox;
        let b = float_array(bbox).map_err(|_| {
            errors::bad_argument(format!(
                "{}: must be [xmin, ymin, xmax, ymax] or [[xmin, ymin], [xmax, ymax]] (numbers)",
                params::named("bbox", bbox_arg)
            ))
        })?;
        if b.0.len() != 4 {
            return Err(errors::bad_argument(format!(
                "{}: must be [xmin, ymin, xmax, ymax] or [[xmin, ymin], [xmax, ymax]], got {} \
                 numbers",
                params::named("bbox", bbox_arg),
                b.0.len()
            )));
        }
        let b = b.0;
        let bbox = BBox::new([b[0], b[1]], [b[2], b[3]]);
        let mut callables = Callables::default();
        let geometry: Arc<dyn Distance> = if let Ok(text) = fd.cast::<PyString>() {
            let text: &str = &text.to_cow()?;
            Arc::new(Expression::distance(text).map_err(|e| errors::from_expr(&e, "fd", text))?)
        } else if fd.is_callable() {
            let f = Arc::new(PyFn::new(fd.clone().unbind(), "fd"));
            callables.fd = Some(f.clone());
            Arc::new(PyDistance(f))
        } else {
            return Err(errors::bad_argument(format!(
                "{}: fd must be a callable or a typed expression string, not {}",
                params::named("fd", fd),
                fd.get_type().name()?
            )));
        };
        let uniform = match fh {
            None => true,
            Some(f) => f.is_none() || f.hasattr("__kmg_uniform__")?,
        };
        let size = if uniform {
            match alpha {
                Some(alpha) => SizeFunction::Geometric { alpha },
                None => SizeFunction::Uniform,
            }
        } else {
            if alpha.is_some() {
                return Err(errors::bad_argument(
                    "alpha selects the geometry-based size function: give fh=None with it"
                        .to_owned(),
                ));
            }
            let fh = fh.expect("not uniform, so given");
            if let Ok(text) = fh.cast::<PyString>() {
                let text: &str = &text.to_cow()?;
                let e = Expression::size(text).map_err(|e| errors::from_expr(&e, "fh", text))?;
                SizeFunction::Custom(Arc::new(ExprSize::new(e, geometry.clone())))
            } else if fh.is_callable() {
                let f = Arc::new(PyFn::new(fh.clone().unbind(), "fh"));
                callables.fh = Some(f.clone());
                SizeFunction::Custom(Arc::new(PySize(f)))
            } else {
                return Err(errors::bad_argument(format!(
                    "{}: fh must be None, kmg.huniform, a callable or a typed expression \
                     string, not {}",
                    params::named("fh", fh),
                    fh.get_type().name()?
                )));
            }
        };
        let fixed = match pfix {
            Some(p) if !p.is_none() => fixed_points(p)?,
            _ => Vec::new(),
        };
        let valid = b.iter().all(|v| v.is_finite()) && b[0] < b[2] && b[1] < b[3];
        if valid {
            check_bbox(&*geometry, &bbox, &callables)?;
        }
        let scene = Scene {
            geometry,
            size,
            h0,
            bbox,
            fixed,
            params: Default::default(),
            regions: None,
        };
        Ok(Self {
            scene,
            file: None,
            refine: 0,
            order: 1,
            curved: false,
            callables,
            label: "distmesh".to_owned(),
            tags: None,
        })
    }
}

/// An array-like as float64 numbers (flattened) with its shape.
fn float_array(obj: &Bound<'_, PyAny>) -> PyResult<(Vec<f64>, Vec<usize>)> {
    let np = obj.py().import("numpy")?;
    let a = np.call_method1("asarray", (obj, "float64"))?;
    let shape: Vec<usize> = a.getattr("shape")?.extract()?;
    let flat: PyReadonlyArray1<'_, f64> = a.call_method1("reshape", (-1,))?.extract()?;
    Ok((flat.as_array().iter().copied().collect(), shape))
}

/// distmesh's `pfix`: an (k, 2) array of points (one point may be given as a pair). A (2, k)
/// array is refused (its columns would be read as k other points); a row that repeats an
/// earlier one (distmesh's polygon example passes the closed vertex list, last row = first)
/// is merged into it, said once in a `UserWarning`.
fn fixed_points(p: &Bound<'_, PyAny>) -> PyResult<Vec<DVec2>> {
    let py = p.py();
    let (a, shape) = float_array(p).map_err(|_| {
        errors::bad_argument(format!(
            "{}: must be an (k, 2) array of points (numbers)",
            params::named("pfix", p)
        ))
    })?;
    let rows = match shape.as_slice() {
        [0] => 0,
        [2] => 1,
        [_, 2] => shape[0],
        [2, k] => {
            return Err(errors::bad_argument(format!(
                "pfix: an array of shape (2, {k}), but the fixed points are its rows, an (k, 2) \
                 array; pass its transpose (pfix.T)"
            )));
        }
        _ => {
            return Err(errors::bad_argument(format!(
                "pfix: an array of shape {shape:?}; the fixed points must be an (k, 2) array"
            )));
        }
    };
    let mut fixed: Vec<DVec2> = Vec::with_capacity(rows);
    let mut merged = Vec::new();
    for (i, c) in a.chunks(2).enumerate().take(rows) {
        let q = DVec2::new(c[0], c[1]);
        if !q.is_finite() {
            return Err(errors::bad_argument(format!(
                "pfix: row {i} is ({}, {}); fixed points must be finite",
                c[0], c[1]
            )));
        }
        match fixed.iter().position(|f| *f == q) {
            Some(j) => merged.push(format!("row {i} repeats row {j}")),
            None => fixed.push(q),
        }
    }
    if !merged.is_empty() {
        let closed = if rows > 1 && a[..2] == a[2 * rows - 2..2 * rows] {
            " (a closed vertex list: its last row is its first)"
        } else {
            ""
        };
        let msg = std::ffi::CString::new(format!(
            "pfix: {}{closed}; each point is fixed once",
            merged.join(", ")
        ))
        .unwrap_or_default();
        PyErr::warn(
            py,
            &py.get_type::<pyo3::exceptions::PyUserWarning>(),
            &msg,
            2,
        )?;
    }
    Ok(fixed)
}

/// The scene path's bounding-box check ([`kmg_core::scene_file::BBOX_SAMPLES`] points along
/// each side, d >= 0 to a relative 1e-9 of the diagonal): a box that cuts the domain would
/// mesh only the part inside it. With the same message as `kmg mesh`; an `fd` negative on
/// every sample is said to be negative everywhere.
fn check_bbox(geometry: &dyn Distance, bb: &BBox, callables: &Callables) -> PyResult<()> {
    let n = kmg_core::scene_file::BBOX_SAMPLES;
    let tol = 1e-9 * bb.size().length();
    let lo = DVec2::new(bb.min[0], bb.min[1]);
    let hi = DVec2::new(bb.max[0], bb.max[1]);
    let corners = [lo, DVec2::new(hi.x, lo.y), hi, DVec2::new(lo.x, hi.y)];
    let mut pts = Vec::with_capacity(4 * n);
    for k in 0..4 {
        let (a, b) = (corners[k], corners[(k + 1) % 4]);
        for i in 0..n {
            pts.push(a.lerp(b, i as f64 / n as f64));
        }
    }
    let mut d = Vec::new();
    geometry.distance_many(&pts, &mut d);
    if let Some(e) = crate::callbacks::take_errors(&callables.all()) {
        return Err(e);
    }
    if d.iter().all(|v| *v < -tol) {
        return Err(errors::bad_argument(format!(
            "fd is negative everywhere on the sides of the bounding box min {:?} max {:?} \
             (d = {:e} at ({}, {})): the domain is not inside the box, or fd has the wrong \
             sign (d < 0 inside, d > 0 outside); enlarge the box or check fd",
            bb.min, bb.max, d[0], pts[0].x, pts[0].y
        )));
    }
    if let Some((k, &dk)) = d
        .iter()
        .enumerate()
        .filter(|(_, v)| **v < -tol)
        .min_by(|a, b| a.1.total_cmp(b.1))
    {
        return Err(errors::bad_argument(format!(
            "bbox: the bounding box min {:?} max {:?} cuts the domain: at ({}, {}) on its side \
             d = {dk:e} < 0, so only the part inside the box would be meshed; enlarge it",
            bb.min, bb.max, pts[k].x, pts[k].y
        )));
    }
    Ok(())
}

/// RON text rather than a path: starts with `(` or a comment, or spans several lines.
fn looks_like_ron(text: &str) -> bool {
    let t = text.trim_start();
    t.starts_with('(') || t.starts_with("//") || t.starts_with("/*") || text.contains('\n')
}

/// A built-in example's scene, or a `kmg.SceneError` listing the names.
pub fn example_scene(name: &str) -> PyResult<PyScene> {
    match SceneFile::from_example(name) {
        Some(file) => PyScene::from_file(file, name.to_owned()),
        None => {
            let names: Vec<&str> = examples::EXAMPLES.iter().map(|e| e.name).collect();
            Err(errors::bad_argument(format!(
                "unknown example {name:?}; the examples are: {}",
                names.join(", ")
            )))
        }
    }
}

#[pymethods]
impl PyScene {
    /// A scene from a path to a scene file (RON) or from RON text.
    #[new]
    fn py_new(source: &Bound<'_, PyAny>) -> PyResult<Self> {
        Self::from_any(source)
    }

    /// The scene of a built-in example (see `kmg.examples()`).
    #[staticmethod]
    fn example(name: &str) -> PyResult<Self> {
        example_scene(name)
    }

    /// A scene from RON text.
    #[staticmethod]
    fn from_ron(text: &str) -> PyResult<Self> {
        Self::from_ron_text(text)
    }

    /// A scene from a scene file.
    #[staticmethod]
    fn load(path: &Bound<'_, PyAny>) -> PyResult<Self> {
        let p: String = path
            .py()
            .import("os")?
            .call_method1("fspath", (path,))?
            .extract()?;
        Self::load_path(&p)
    }

    /// distmesh's call shape: `fd` and `fh` are callables taking an (n, 2) array and
    /// returning n values (called in batches), or typed expression strings (`"sqrt(x^2 +
    /// y^2) - 1"`); `fh=None` (or `kmg.huniform`) is the uniform size, and with `alpha` the
    /// geometry-based size of the paper's Section 7. `bbox` is `[xmin, ymin, xmax, ymax]` or
    /// `[[xmin, ymin], [xmax, ymax]]`; `pfix` the fixed points, an (k, 2) array.
    #[staticmethod]
    #[pyo3(name = "distmesh", signature = (fd, fh, h0, bbox, pfix=None, **kwargs))]
    fn py_distmesh(
        fd: &Bound<'_, PyAny>,
        fh: Option<&Bound<'_, PyAny>>,
        h0: &Bound<'_, PyAny>,
        bbox: &Bound<'_, PyAny>,
        pfix: Option<&Bound<'_, PyAny>>,
        kwargs: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        Self::distmesh_with(fd, fh, h0, bbox, pfix, kwargs, "Scene.distmesh")
    }

    /// A copy with keyword overrides (each `None` keeps the scene's value): the keywords of
    /// `kmg.mesh`.
    #[pyo3(signature = (**kwargs))]
    fn replace(&self, kwargs: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        params::apply(self, kwargs, "Scene.replace", &[])
    }

    /// The scene as RON text (for scenes read from a file, RON text or an example).
    fn to_ron(&self) -> PyResult<String> {
        match &self.file {
            Some(f) => Ok(f.to_ron()),
            None => Err(errors::bad_argument(
                "a scene with Python callables or typed fd/fh arguments has no RON form".to_owned(),
            )),
        }
    }

    /// The reference edge length.
    #[getter]
    fn h0(&self) -> f64 {
        self.scene.h0
    }
    /// `(xmin, ymin, xmax, ymax)`.
    #[getter]
    fn bbox(&self) -> (f64, f64, f64, f64) {
        let b = self.scene.bbox;
        (b.min[0], b.min[1], b.max[0], b.max[1])
    }
    /// The fixed points, as a list of `(x, y)`.
    #[getter]
    fn fixed(&self) -> Vec<(f64, f64)> {
        self.scene.fixed.iter().map(|p| (p.x, p.y)).collect()
    }
    /// The seed of Step 0's random numbers.
    #[getter]
    fn seed(&self) -> u64 {
        self.scene.params.seed
    }
    /// The guaranteed minimum quality.
    #[getter]
    fn q_min(&self) -> f64 {
        self.scene.params.q_min
    }
    /// α of the geometry-based size function, or None.
    #[getter]
    fn alpha(&self) -> Option<f64> {
        match self.scene.size {
            SizeFunction::Geometric { alpha } => Some(alpha),
            _ => None,
        }
    }
    /// Regular refinement levels applied after meshing.
    #[getter]
    fn refine(&self) -> u32 {
        self.refine
    }
    /// Element order: 1 (3-node) or 2 (6-node triangles).
    #[getter]
    fn order(&self) -> u8 {
        self.order
    }
    /// Whether 6-node boundary midpoints lie on the curved boundary.
    #[getter]
    fn curved(&self) -> bool {
        self.curved
    }
    /// The iteration limit.
    #[getter]
    fn iter_max(&self) -> usize {
        self.scene.params.iter_max
    }
    /// The names of the boundary tags.
    #[getter]
    fn tag_names(&self) -> Vec<String> {
        self.scene.geometry.tag_names()
    }
    /// The signed distance at each point of an (n, 2) array.
    fn distance(&self, points: &Bound<'_, PyAny>) -> PyResult<Vec<f64>> {
        let py = points.py();
        let a: PyReadonlyArray1<'_, f64> = py
            .import("numpy")?
            .call_method1("asarray", (points, "float64"))?
            .call_method1("reshape", (-1,))?
            .extract()?;
        let a: Vec<f64> = a.as_array().iter().copied().collect();
        let ps: Vec<DVec2> = a.chunks(2).map(|c| DVec2::new(c[0], c[1])).collect();
        let g = self.scene.geometry.clone();
        let mut out = Vec::new();
        py.detach(|| g.distance_many(&ps, &mut out));
        if let Some(e) = crate::callbacks::take_errors(&self.callables.all()) {
            return Err(e);
        }
        Ok(out)
    }
    fn __repr__(&self) -> String {
        let b = self.scene.bbox;
        format!(
            "kmg.Scene({:?}, h0={}, bbox=({}, {}, {}, {}), fixed={}, q_min={}, seed={}, refine={}, order={})",
            self.label,
            self.scene.h0,
            b.min[0],
            b.min[1],
            b.max[0],
            b.max[1],
            self.scene.fixed.len(),
            self.scene.params.q_min,
            self.scene.params.seed,
            self.refine,
            self.order
        )
    }
}
