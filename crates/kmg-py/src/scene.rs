//! `kmg.Scene`: a scene file, RON text, a built-in example or a distmesh-style call, with the
//! keyword overrides of `kmg.mesh`.

use std::sync::Arc;

use kmg_core::geometry::Distance;
use kmg_core::scene_file::{self, SceneFile};
use kmg_core::size::ExprSize;
use kmg_core::{BBox, DVec2, Expression, Scene, SizeFunction, examples};
use numpy::PyReadonlyArray1;
use pyo3::prelude::*;
use pyo3::types::{PyAnyMethods, PyString, PyStringMethods};

use crate::callbacks::{PyDistance, PyFn, PySize};
use crate::errors;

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
}

/// The keyword overrides shared by `kmg.mesh`, `kmg.example`, `kmg.Mesher` and `Scene.replace`.
#[derive(Clone, Copy, Default)]
pub struct Overrides {
    pub h0: Option<f64>,
    pub seed: Option<u64>,
    pub q_min: Option<f64>,
    pub alpha: Option<f64>,
    pub refine: Option<u32>,
    pub order: Option<u8>,
    pub curved: Option<bool>,
    pub iter_max: Option<usize>,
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
        })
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

    /// A copy with the overrides applied.
    pub fn with_overrides(&self, o: &Overrides) -> PyResult<Self> {
        let mut s = self.clone();
        if let Some(h0) = o.h0 {
            if !(h0.is_finite() && h0 > 0.0) {
                return Err(errors::bad_argument(format!(
                    "h0 must be a positive finite number, got {h0}"
                )));
            }
            s.scene.h0 = h0;
        }
        if let Some(seed) = o.seed {
            s.scene.params.seed = seed;
        }
        if let Some(q) = o.q_min {
            if !(q.is_finite() && (0.0..1.0).contains(&q)) {
                return Err(errors::bad_argument(format!(
                    "q_min must be in [0, 1), got {q}"
                )));
            }
            s.scene.params.q_min = q;
        }
        if let Some(n) = o.iter_max {
            s.scene.params.iter_max = n;
        }
        if let Some(alpha) = o.alpha {
            if !(alpha.is_finite() && alpha > 0.0) {
                return Err(errors::bad_argument(format!(
                    "alpha must be a positive finite number, got {alpha}"
                )));
            }
            match &mut s.scene.size {
                SizeFunction::Geometric { alpha: a } => *a = alpha,
                other => {
                    return Err(errors::bad_argument(format!(
                        "alpha applies only to the geometry-based size function; this scene \
                         uses {other:?}"
                    )));
                }
            }
        }
        if let Some(levels) = o.refine {
            s.refine = levels;
        }
        if let Some(order) = o.order {
            if order != 1 && order != 2 {
                return Err(errors::bad_argument(format!(
                    "the element order must be 1 or 2, got {order}"
                )));
            }
            s.order = order;
        }
        if let Some(c) = o.curved {
            s.curved = c;
            s.scene.params.curved_midpoints = c;
        }
        if s.curved && s.order != 2 {
            return Err(errors::bad_argument(
                "curved applies to 6-node meshes only: give order=2 as well".to_owned(),
            ));
        }
        if let Some(file) = &mut s.file {
            file.h0 = s.scene.h0;
            file.params = s.scene.params.clone();
            file.refine = s.refine;
            file.order = s.order;
            if let (kmg_core::SizeSpec::Geometric { alpha }, SizeFunction::Geometric { alpha: a }) =
                (&mut file.size, &s.scene.size)
            {
                *alpha = *a;
            }
        }
        Ok(s)
    }

    /// The scene of `distmesh(fd, fh, h0, bbox, pfix)`.
    pub fn distmesh(
        fd: &Bound<'_, PyAny>,
        fh: Option<&Bound<'_, PyAny>>,
        h0: f64,
        bbox: &Bound<'_, PyAny>,
        pfix: Option<&Bound<'_, PyAny>>,
        alpha: Option<f64>,
    ) -> PyResult<Self> {
        let py = fd.py();
        if !(h0.is_finite() && h0 > 0.0) {
            return Err(errors::bad_argument(format!(
                "h0 must be a positive finite number, got {h0}"
            )));
        }
        let np = py.import("numpy")?;
        let b: PyReadonlyArray1<'_, f64> = np
            .call_method1("asarray", (bbox, "float64"))?
            .call_method1("reshape", (-1,))?
            .extract()?;
        let b: Vec<f64> = b.as_array().iter().copied().collect();
        if b.len() != 4 {
            return Err(errors::bad_argument(format!(
                "bbox must be [xmin, ymin, xmax, ymax] or [[xmin, ymin], [xmax, ymax]], got {} \
                 numbers",
                b.len()
            )));
        }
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
                "fd must be a callable or a typed expression string, not {}",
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
                    "fh must be None, kmg.huniform, a callable or a typed expression string, \
                     not {}",
                    fh.get_type().name()?
                )));
            }
        };
        let fixed: Vec<DVec2> = match pfix {
            Some(p) if !p.is_none() => {
                let a: PyReadonlyArray1<'_, f64> = np
                    .call_method1("asarray", (p, "float64"))?
                    .call_method1("reshape", (-1,))?
                    .extract()?;
                let a: Vec<f64> = a.as_array().iter().copied().collect();
                if !a.len().is_multiple_of(2) {
                    return Err(errors::bad_argument(format!(
                        "pfix must be an (k, 2) array of points, got {} numbers",
                        a.len()
                    )));
                }
                a.chunks(2).map(|c| DVec2::new(c[0], c[1])).collect()
            }
            _ => Vec::new(),
        };
        let scene = Scene {
            geometry,
            size,
            h0,
            bbox,
            fixed,
            params: Default::default(),
        };
        Ok(Self {
            scene,
            file: None,
            refine: 0,
            order: 1,
            curved: false,
            callables,
            label: "distmesh".to_owned(),
        })
    }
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
    #[pyo3(name = "distmesh", signature = (fd, fh, h0, bbox, pfix=None, *, alpha=None))]
    fn py_distmesh(
        fd: &Bound<'_, PyAny>,
        fh: Option<&Bound<'_, PyAny>>,
        h0: f64,
        bbox: &Bound<'_, PyAny>,
        pfix: Option<&Bound<'_, PyAny>>,
        alpha: Option<f64>,
    ) -> PyResult<Self> {
        Self::distmesh(fd, fh, h0, bbox, pfix, alpha)
    }

    /// A copy with overrides (each `None` keeps the scene's value).
    #[pyo3(signature = (*, h0=None, seed=None, q_min=None, alpha=None, refine=None, order=None, curved=None, iter_max=None))]
    fn replace(
        &self,
        h0: Option<f64>,
        seed: Option<u64>,
        q_min: Option<f64>,
        alpha: Option<f64>,
        refine: Option<u32>,
        order: Option<u8>,
        curved: Option<bool>,
        iter_max: Option<usize>,
    ) -> PyResult<Self> {
        self.with_overrides(&Overrides {
            h0,
            seed,
            q_min,
            alpha,
            refine,
            order,
            curved,
            iter_max,
        })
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
