//! The keyword arguments of `kmg.mesh`, `kmg.example`, `kmg.distmesh`, `kmg.Mesher` and
//! `Scene.replace`: the scene's values (`h0`, `seed`, `q_min`, `alpha`, `refine`, `order`,
//! `curved`, `iter_max`, `tags`) and every field of kmg-core's [`Params`], each checked with a
//! message that names the argument and the value given (`seed=-1: ...`, `h0='0.1': ...`).

use std::sync::Arc;

use kmg_core::{ForceLaw, Params, QualityFix, Schedule, SizeEval, SizeFunction};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyString};

use crate::errors;
use crate::scene::PyScene;

/// The keywords of the scene itself (not in `Params`).
pub const SCENE_KEYWORDS: [&str; 11] = [
    "h0", "seed", "q_min", "alpha", "refine", "order", "curved", "iter_max", "tags", "sizes",
    "grade",
];

/// The fields of kmg-core's `Params` that are keywords too (`seed`, `q_min`, `iter_max` and
/// `curved_midpoints`, as `curved`, are among the scene's).
pub const PARAM_KEYWORDS: [&str; 19] = [
    "fscale",
    "dt",
    "epsp",
    "epsr",
    "freeze_after",
    "split_threshold",
    "force",
    "quality_fix",
    "ma_threshold",
    "size_eval",
    "rebuild_every",
    "flip_fraction",
    "coarse_levels",
    "parallel",
    "relative_stop",
    "schedule",
    "polish_sweeps",
    "multilevel_epsp",
    "multilevel_max_iterations",
];

/// `name=repr(value)` for messages.
pub fn named(name: &str, v: &Bound<'_, PyAny>) -> String {
    let r = v
        .repr()
        .map_or_else(|_| "?".to_owned(), |r| r.to_string_lossy().into_owned());
    format!("{name}={r}")
}

fn type_name(v: &Bound<'_, PyAny>) -> String {
    v.get_type()
        .name()
        .map_or_else(|_| "?".to_owned(), |n| n.to_string())
}

/// A float argument: an int or a float (NumPy's too), not a bool or a string.
pub fn float(name: &str, v: &Bound<'_, PyAny>) -> PyResult<f64> {
    let refused = v.is_instance_of::<PyBool>() || v.is_instance_of::<PyString>();
    match v.extract::<f64>() {
        Ok(x) if !refused => Ok(x),
        _ => Err(errors::bad_argument(format!(
            "{}: must be a number, not {}",
            named(name, v),
            type_name(v)
        ))),
    }
}

/// A positive finite float argument.
pub fn positive(name: &str, v: &Bound<'_, PyAny>) -> PyResult<f64> {
    let x = float(name, v)?;
    if x.is_finite() && x > 0.0 {
        Ok(x)
    } else {
        Err(errors::bad_argument(format!(
            "{}: must be a positive finite number",
            named(name, v)
        )))
    }
}

/// An integer argument in `min..=max`: an int (NumPy's too), not a bool or a float.
pub fn int(name: &str, v: &Bound<'_, PyAny>, min: i128, max: i128) -> PyResult<i128> {
    let not_int = || {
        errors::bad_argument(format!(
            "{}: must be an integer, not {}",
            named(name, v),
            type_name(v)
        ))
    };
    if v.is_instance_of::<PyBool>() || v.is_instance_of::<PyFloat>() {
        return Err(not_int());
    }
    let x: i128 = v.extract().map_err(|_| not_int())?;
    if x < min || x > max {
        let range = if max == i128::from(u64::MAX) || max == usize::MAX as i128 {
            format!("an integer >= {min}")
        } else {
            format!("an integer from {min} to {max}")
        };
        return Err(errors::bad_argument(format!(
            "{}: must be {range}",
            named(name, v)
        )));
    }
    Ok(x)
}

/// A bool argument (True or False, NumPy's too; not 0 or 1).
pub fn boolean(name: &str, v: &Bound<'_, PyAny>) -> PyResult<bool> {
    // Python's bool, or NumPy's (`numpy.bool_`, named "bool" since NumPy 2).
    let is_bool = v.is_instance_of::<PyBool>()
        || (!v.is_instance_of::<PyInt>() && matches!(type_name(v).as_str(), "bool" | "bool_"));
    if is_bool && let Ok(b) = v.is_truthy() {
        return Ok(b);
    }
    Err(errors::bad_argument(format!(
        "{}: must be True or False, not {}",
        named(name, v),
        type_name(v)
    )))
}

/// One of `choices` (strings; `_` and `-` alike, case ignored).
fn choice<T: Copy>(name: &str, v: &Bound<'_, PyAny>, choices: &[(&str, T)]) -> PyResult<T> {
    let list = choices
        .iter()
        .map(|c| format!("{:?}", c.0))
        .collect::<Vec<_>>()
        .join(", ");
    let bad = || errors::bad_argument(format!("{}: must be one of {list}", named(name, v)));
    let s: String = v
        .cast::<PyString>()
        .map_err(|_| bad())?
        .to_string_lossy()
        .to_lowercase()
        .replace('-', "_");
    choices
        .iter()
        .find(|c| c.0 == s)
        .map(|c| c.1)
        .ok_or_else(bad)
}

fn set_param(p: &mut Params, name: &str, v: &Bound<'_, PyAny>) -> PyResult<()> {
    let usize_max = usize::MAX as i128;
    match name {
        "fscale" => p.fscale = float(name, v)?,
        "dt" => p.dt = float(name, v)?,
        "epsp" => p.epsp = float(name, v)?,
        "epsr" => p.epsr = float(name, v)?,
        "freeze_after" => p.freeze_after = float(name, v)?,
        "split_threshold" => p.split_threshold = float(name, v)?,
        "ma_threshold" => p.ma_threshold = float(name, v)?,
        "flip_fraction" => p.flip_fraction = positive(name, v)?,
        "multilevel_epsp" => p.multilevel_epsp = float(name, v)?,
        "rebuild_every" => p.rebuild_every = int(name, v, 1, usize_max)? as usize,
        "coarse_levels" => p.coarse_levels = int(name, v, 0, 16)? as usize,
        "polish_sweeps" => p.polish_sweeps = int(name, v, 0, usize_max)? as usize,
        "multilevel_max_iterations" => {
            p.multilevel_max_iterations = int(name, v, 0, usize_max)? as usize;
        }
        "parallel" => {
            p.parallelism = if boolean(name, v)? {
                kmg_core::Parallelism::Rayon
            } else {
                kmg_core::Parallelism::Sequential
            };
        }
        "relative_stop" => p.relative_stop = boolean(name, v)?,
        "force" => {
            p.force = choice(
                name,
                v,
                &[
                    ("bossen_heckbert", ForceLaw::BossenHeckbert),
                    ("persson_strang", ForceLaw::PerssonStrang),
                ],
            )?;
        }
        "quality_fix" => {
            p.quality_fix = choice(
                name,
                v,
                &[
                    ("repair", QualityFix::Repair),
                    ("original", QualityFix::Original),
                ],
            )?;
        }
        "schedule" => {
            p.schedule = choice(
                name,
                v,
                &[
                    ("multilevel", Schedule::Multilevel),
                    ("paper", Schedule::Paper),
                ],
            )?;
        }
        "size_eval" => {
            p.size_eval = choice(
                name,
                v,
                &[("grid", SizeEval::Grid), ("kdtree", SizeEval::KdTree)],
            )?;
        }
        _ => unreachable!("only PARAM_KEYWORDS reach set_param"),
    }
    Ok(())
}

/// The keywords of a call, checked against `allowed` (a `TypeError` naming an unknown one and
/// listing the others, as Python's own).
fn check_names(func: &str, kw: &Bound<'_, PyDict>, allowed: &[&str]) -> PyResult<()> {
    for k in kw.keys() {
        let k: String = k.extract()?;
        if !allowed.contains(&k.as_str()) {
            return Err(pyo3::exceptions::PyTypeError::new_err(format!(
                "{func}() got an unexpected keyword argument {k:?}; its keywords are: {}",
                allowed.join(", ")
            )));
        }
    }
    Ok(())
}

/// Every keyword but `except`.
pub fn keywords(except: &[&str]) -> Vec<&'static str> {
    SCENE_KEYWORDS
        .iter()
        .chain(PARAM_KEYWORDS.iter())
        .copied()
        .filter(|k| !except.contains(k))
        .collect()
}

/// A copy of `scene` with the keywords applied (`None` values keep the scene's); `func` names
/// the function for a `TypeError`, `except` the keywords it does not take.
pub fn apply(
    scene: &PyScene,
    kw: Option<&Bound<'_, PyDict>>,
    func: &str,
    except: &[&str],
) -> PyResult<PyScene> {
    let mut s = scene.clone();
    let Some(kw) = kw else {
        return Ok(s);
    };
    check_names(func, kw, &keywords(except))?;
    let get = |name: &str| -> PyResult<Option<Bound<'_, PyAny>>> {
        Ok(kw.get_item(name)?.filter(|v| !v.is_none()))
    };
    if let Some(v) = get("h0")? {
        s.scene.h0 = positive("h0", &v)?;
    }
    if let Some(v) = get("seed")? {
        s.scene.params.seed = int("seed", &v, 0, i128::from(u64::MAX))? as u64;
    }
    if let Some(v) = get("q_min")? {
        let q = float("q_min", &v)?;
        if !(q.is_finite() && (0.0..1.0).contains(&q)) {
            return Err(errors::bad_argument(format!(
                "{}: must be in [0, 1)",
                named("q_min", &v)
            )));
        }
        s.scene.params.q_min = q;
    }
    if let Some(v) = get("iter_max")? {
        s.scene.params.iter_max = int("iter_max", &v, 1, usize::MAX as i128)? as usize;
    }
    if let Some(v) = get("alpha")? {
        let alpha = positive("alpha", &v)?;
        match &mut s.scene.size {
            SizeFunction::Geometric { alpha: a } => *a = alpha,
            _ => {
                return Err(errors::bad_argument(format!(
                    "{}: alpha applies only to the geometry-based size function; this scene \
                     has another",
                    named("alpha", &v)
                )));
            }
        }
    }
    if let Some(v) = get("refine")? {
        s.refine = int("refine", &v, 0, 12)? as u32;
    }
    if let Some(v) = get("order")? {
        s.order = int("order", &v, 1, 2)? as u8;
    }
    if let Some(v) = get("curved")? {
        let c = boolean("curved", &v)?;
        s.curved = c;
        s.scene.params.curved_midpoints = c;
    }
    if let Some(v) = get("tags")? {
        if !v.is_callable() {
            return Err(errors::bad_argument(format!(
                "{}: must be a callable taking the (b, 2) midpoints of the boundary edges and \
                 returning b names",
                named("tags", &v)
            )));
        }
        s.tags = Some(Arc::new(v.unbind()));
    }
    for name in PARAM_KEYWORDS {
        if let Some(v) = get(name)? {
            set_param(&mut s.scene.params, name, &v)?;
            // The core's own range check, named as the argument.
            if let Err(kmg_core::MeshError::BadParameter { name: n, why, .. }) =
                s.scene.params.check()
                && n == name
            {
                return Err(errors::bad_argument(format!("{}: {why}", named(name, &v))));
            }
        }
    }
    if s.curved && s.order != 2 {
        return Err(errors::bad_argument(
            "curved=True applies to 6-node meshes only: give order=2 as well".to_owned(),
        ));
    }
    let h0 = get("h0")?.map(|v| positive("h0", &v)).transpose()?;
    if let Some(t) = crate::sizes::apply(&s, get("sizes")?, get("grade")?, h0)? {
        s = t;
    }
    s.sync_file();
    Ok(s)
}
