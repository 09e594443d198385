//! The Python exceptions and the conversions from kmg-core's errors.

use kmg_core::{ExprError, IoError, MeshError as CoreMeshError, SceneError as CoreSceneError};
use pyo3::create_exception;
use pyo3::exceptions::{PyException, PyOSError, PyUserWarning};
use pyo3::prelude::*;

create_exception!(
    kmg,
    KmgError,
    PyException,
    "Base class of the errors of kmg."
);
create_exception!(
    kmg,
    SceneError,
    KmgError,
    "A scene (file, RON text, expression or argument) is invalid. `line` and `column` \
     (1-based) say where, when known; `path` is the place in the scene tree, when known."
);
create_exception!(
    kmg,
    MeshError,
    KmgError,
    "The mesher could not start or finish, or a mesh violates an invariant."
);

create_exception!(
    kmg,
    ConvergenceWarning,
    PyUserWarning,
    "A run ended without converging (the iteration limit) or short of q_min; the mesh is \
     returned, with `converged` False."
);

fn scene_error(
    py: Python<'_>,
    message: String,
    line: Option<usize>,
    column: Option<usize>,
    path: Option<String>,
) -> PyErr {
    let err = SceneError::new_err(message);
    let value = err.value(py);
    // Setting attributes on a fresh exception instance cannot fail.
    let _ = value.setattr("line", line);
    let _ = value.setattr("column", column);
    let _ = value.setattr("path", path);
    err
}

/// A kmg-core scene error as `kmg.SceneError` with `line`, `column` and `path`.
pub fn from_scene(e: &CoreSceneError) -> PyErr {
    Python::attach(|py| {
        let (line, column) = e.position().unzip();
        let path = match e {
            CoreSceneError::Invalid { path, .. } => Some(path.clone()),
            CoreSceneError::Io { path, .. } => Some(path.display().to_string()),
            CoreSceneError::Syntax { .. } => None,
        };
        scene_error(py, e.to_string(), line, column, path)
    })
}

/// A typed-expression error (`what` is `"fd"` or `"fh"`) as `kmg.SceneError` on line 1.
pub fn from_expr(e: &ExprError, what: &str, text: &str) -> PyErr {
    Python::attach(|py| {
        scene_error(
            py,
            format!(
                "{what} = {text:?}: line 1, column {}: {}",
                e.column, e.message
            ),
            Some(1),
            Some(e.column),
            Some(what.to_owned()),
        )
    })
}

/// A `kmg.SceneError` about an argument, without a position.
pub fn bad_argument(message: String) -> PyErr {
    Python::attach(|py| scene_error(py, message, None, None, None))
}

/// A kmg-core mesher error as `kmg.MeshError`.
pub fn from_mesh(e: &CoreMeshError) -> PyErr {
    MeshError::new_err(e.to_string())
}

/// A file error as `OSError` with the core's message (which names the file).
pub fn from_io(e: &IoError) -> PyErr {
    PyOSError::new_err(e.to_string())
}
