//! Size objects from Python (`sizes=`, `grade=`, the classes of `python/kmg/_sizes.py`),
//! `kmg.estimate`, the no-effect warnings (`kmg.SizeWarning`) and the achieved sizes of a
//! mesh (`Mesh.stats["size_fidelity"]`).

use kmg_core::size::{self, SizeFidelity, SizeObject, Target};
use kmg_core::{Expression, Mesh};
use pyo3::create_exception;
use pyo3::exceptions::PyUserWarning;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};

use crate::errors;
use crate::params::{float, named, positive};
use crate::scene::PyScene;

create_exception!(
    kmg,
    SizeWarning,
    PyUserWarning,
    "A size object that has no effect (or less than asked): above h0, outside the domain, below what the memory allows."
);

fn pair(name: &str, v: &Bound<'_, PyAny>) -> PyResult<[f64; 2]> {
    let bad = || {
        errors::bad_argument(format!(
            "{}: must be a pair (x, y) of numbers",
            named(name, v)
        ))
    };
    let items: Vec<Bound<'_, PyAny>> = v.try_iter().map_err(|_| bad())?.collect::<PyResult<_>>()?;
    if items.len() != 2 {
        return Err(bad());
    }
    Ok([float(name, &items[0])?, float(name, &items[1])?])
}

/// One of `kmg.Near`, `kmg.Box`, `kmg.Expr` as the core's size object.
fn object(i: usize, v: &Bound<'_, PyAny>) -> PyResult<SizeObject> {
    let what = format!("sizes[{i}]");
    let kind: String = v.getattr("_kind").and_then(|k| k.extract()).map_err(|_| {
        errors::bad_argument(format!(
            "{}: must be kmg.Near, kmg.Box or kmg.Expr",
            named(&what, v)
        ))
    })?;
    match kind.as_str() {
        "near" => {
            let at = v.getattr("at")?;
            let target = match at.getattr("_kind").and_then(|k| k.extract::<String>()) {
                Ok(k) if k == "part" => Target::Part(at.getattr("name")?.extract()?),
                Ok(k) if k == "label" => Target::Label(at.getattr("name")?.extract()?),
                _ => Target::Point(pair(&format!("{what}.at"), &at)?),
            };
            Ok(SizeObject::Near {
                at: target,
                h: positive(&format!("{what}.h"), &v.getattr("h")?)?,
            })
        }
        "box" => Ok(SizeObject::Box {
            min: pair(&format!("{what}.min"), &v.getattr("min")?)?,
            max: pair(&format!("{what}.max"), &v.getattr("max")?)?,
            h: positive(&format!("{what}.h"), &v.getattr("h")?)?,
        }),
        "expr" => {
            let text = v.getattr("text")?;
            let text = text.cast::<PyString>().map_err(|_| {
                errors::bad_argument(format!(
                    "{}: must be a string",
                    named(&format!("{what}.text"), &text)
                ))
            })?;
            let e = Expression::size(&text.to_string_lossy())
                .map_err(|e| errors::bad_argument(format!("{what}: {e}")))?;
            Ok(SizeObject::Expr(e))
        }
        other => Err(errors::bad_argument(format!(
            "{what}: unknown size object kind {other:?}"
        ))),
    }
}

/// `sizes=` and `grade=` applied to a copy of `s` (its scene file's `sizes` and `grade`, the
/// scene rebuilt from the file; `h0=` then sets the file's h0, not the mesher's): `Ok(None)`
/// when neither is given.
pub fn apply(
    s: &PyScene,
    sizes: Option<Bound<'_, PyAny>>,
    grade: Option<Bound<'_, PyAny>>,
    h0: Option<f64>,
) -> PyResult<Option<PyScene>> {
    // Size objects and regions or curves depend on h0 beyond the scene's value: rebuild.
    let has_sizes = s.file.as_ref().is_some_and(|f| f.depends_on_h0());
    if sizes.is_none() && grade.is_none() && !(has_sizes && h0.is_some()) {
        return Ok(None);
    }
    let mut s = s.clone();
    let params = s.scene.params.clone();
    let Some(file) = &mut s.file else {
        return Err(errors::bad_argument(
            "sizes= and grade= need a scene with a scene file (a file, RON text, an example or a shape of the builder), not a distmesh call".to_owned(),
        ));
    };
    if let Some(v) = &sizes {
        let list: Vec<Bound<'_, PyAny>> = v
            .try_iter()
            .map_err(|_| {
                errors::bad_argument(format!(
                    "{}: must be a list of size objects",
                    named("sizes", v)
                ))
            })?
            .collect::<PyResult<_>>()?;
        file.sizes = list
            .iter()
            .enumerate()
            .map(|(i, o)| object(i, o))
            .collect::<PyResult<_>>()?;
    }
    if let Some(g) = &grade {
        let x = float("grade", g)?;
        if !(x.is_finite() && x >= 0.0) {
            return Err(errors::bad_argument(format!(
                "{}: must be a finite number >= 0",
                named("grade", g)
            )));
        }
        file.grade = Some(x);
    }
    if let Some(h0) = h0 {
        file.h0 = h0;
    }
    file.params = params;
    s.scene = file.to_scene().map_err(|e| errors::from_scene(&e))?;
    Ok(Some(s))
}

/// Warns (`kmg.SizeWarning`) of each size object of the scene that has no effect.
pub fn warn(py: Python<'_>, s: &PyScene) -> PyResult<()> {
    let Some(file) = &s.file else { return Ok(()) };
    let warnings = file.size_warnings().map_err(|e| errors::from_scene(&e))?;
    for w in warnings {
        let msg = std::ffi::CString::new(w.to_string()).unwrap_or_default();
        PyErr::warn(py, &py.get_type::<SizeWarning>(), &msg, 1)?;
    }
    Ok(())
}

/// `kmg.estimate(scene, **kwargs)`: the node count and memory the scene's size asks for,
/// without meshing, as a dict (`nodes`, `triangles`, `area`, `h_min`, `h_max`,
/// `grid_points`, `memory_bytes`, `memory_limit`); warns (`kmg.SizeWarning`) of each size
/// object that has no effect. The keywords of `kmg.mesh`.
#[pyfunction]
#[pyo3(signature = (scene, **kwargs))]
pub fn estimate<'py>(
    py: Python<'py>,
    scene: &Bound<'py, PyAny>,
    kwargs: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyDict>> {
    let s = PyScene::from_any_with(scene, kwargs)?;
    let s = crate::params::apply(&s, kwargs, "estimate", &[])?;
    if s.callables.any() {
        return Err(errors::bad_argument(
            "kmg.estimate takes typed scenes (files, RON, examples, the builder, typed expressions), not Python callables".to_owned(),
        ));
    }
    warn(py, &s)?;
    let e = py
        .detach(|| size::estimate(&s.scene))
        .map_err(|e| errors::from_mesh(&e))?;
    let d = PyDict::new(py);
    d.set_item("nodes", e.nodes)?;
    d.set_item("triangles", e.triangles)?;
    d.set_item("area", e.area)?;
    d.set_item("h_min", e.h_min)?;
    d.set_item("h_max", e.h_max)?;
    d.set_item("grid_points", e.grid_points)?;
    d.set_item("memory_bytes", e.memory_bytes)?;
    d.set_item("memory_limit", e.memory_limit)?;
    Ok(d)
}

/// Achieved over asked edge length of a run's mesh (before refinement) for its scene; `None`
/// with Python callables (they are not called again after the run) or no interior edge.
pub fn fidelity(mesh: &Mesh, s: &PyScene) -> Option<SizeFidelity> {
    if s.callables.any() {
        return None;
    }
    size::achieved(mesh, &s.scene).ok().flatten()
}
