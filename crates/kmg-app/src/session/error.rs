//! [`SessionError`]: why an edit was refused or a run stopped, naming what is wrong and where.

use std::fmt;

use kmg_core::domain_box::DomainBoxError;
use kmg_core::{ExprError, MeshError, SceneError};

/// Which typed function an expression error belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Field {
    /// The distance function `d(x, y)`.
    Distance,
    /// The size function `h(x, y)`.
    Size,
}

/// Why the session refused an edit or stopped.
#[derive(Clone, Debug, PartialEq)]
pub enum SessionError {
    /// A parameter outside its range.
    BadValue {
        /// The parameter (`h0`, `α`, `q_min`).
        name: &'static str,
        /// The value given.
        value: f64,
        /// The range it must be in.
        why: &'static str,
    },
    /// h0 so small that Step 0 would place more grid points than the studio accepts.
    TooFine {
        /// The h0 asked for.
        h0: f64,
        /// About how many grid points.
        estimate: f64,
        /// The limit.
        limit: u64,
    },
    /// A typed function that does not parse.
    Expression {
        /// Which field.
        field: Field,
        /// The parser's error (with its column).
        error: ExprError,
    },
    /// The domain's bounding box could not be found.
    Domain(DomainBoxError),
    /// The scene could not be turned into a mesher's scene.
    Scene(SceneError),
    /// The mesher refused the scene, an edit or a step.
    Mesh(MeshError),
    /// A mesh broke an invariant (a bug, reported rather than shown).
    Invalid(kmg_core::InvalidMesh),
    /// No fixed point at this position.
    NoFixedPoint {
        /// x.
        x: f64,
        /// y.
        y: f64,
    },
    /// A fixed point asked for outside the domain.
    FixedOutside {
        /// x.
        x: f64,
        /// y.
        y: f64,
        /// d there.
        d: f64,
    },
    /// A fixed point on top of another.
    FixedCoincides {
        /// x.
        x: f64,
        /// y.
        y: f64,
    },
    /// The operation needs a mesh and there is none yet.
    NoMesh,
    /// No example of this name.
    UnknownExample(String),
    /// A refinement past the studio's triangle limit.
    TooManyTriangles {
        /// Levels asked for.
        levels: usize,
        /// Triangles they would make.
        estimate: usize,
        /// The limit.
        limit: usize,
    },
    /// A refinement that needs more memory than the process may use (the estimate and the
    /// limit named, as the export refuses).
    Memory(kmg_core::error::MemoryError),
    /// A bounding box that is not one (corners not finite or min ≥ max).
    BadBox([f64; 4]),
    /// The work was cancelled.
    Cancelled(&'static str),
    /// The mesher's worker thread is gone (it panicked); the session cannot go on.
    WorkerGone,
}

impl fmt::Display for SessionError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SessionError::BadValue { name, value, why } => write!(f, "{name} = {value}: {why}"),
            SessionError::TooFine {
                h0,
                estimate,
                limit,
            } => write!(
                f,
                "h0 = {h0} is too small for the studio: about {estimate:.0} grid points in the \
                 bounding box, the limit is {limit}"
            ),
            SessionError::Expression { field, error } => {
                let name = match field {
                    Field::Distance => "d(x, y)",
                    Field::Size => "h(x, y)",
                };
                write!(f, "{name}: {error}")
            }
            SessionError::Domain(e) => write!(f, "bounding box: {e}"),
            SessionError::Scene(e) => write!(f, "{e}"),
            SessionError::Mesh(e) => write!(f, "{e}"),
            SessionError::Invalid(e) => write!(f, "{e}"),
            SessionError::NoFixedPoint { x, y } => write!(f, "no fixed point at ({x}, {y})"),
            SessionError::FixedOutside { x, y, d } => write!(
                f,
                "({x:.4}, {y:.4}) is outside the domain (d = {d:.3e}): a fixed point must be inside"
            ),
            SessionError::FixedCoincides { x, y } => {
                write!(f, "({x:.4}, {y:.4}) is on another fixed point")
            }
            SessionError::NoMesh => write!(f, "there is no mesh yet"),
            SessionError::UnknownExample(name) => write!(f, "unknown example {name:?}"),
            SessionError::TooManyTriangles {
                levels,
                estimate,
                limit,
            } => write!(
                f,
                "{levels} refinements would make {estimate} triangles; the studio's limit is {limit}"
            ),
            SessionError::BadBox([x1, x2, y1, y2]) => write!(
                f,
                "[{x1}, {x2}] × [{y1}, {y2}] is not a box (finite corners, x1 < x2, y1 < y2)"
            ),
            SessionError::Memory(e) => write!(f, "{e}"),
            SessionError::Cancelled(what) => write!(f, "{what} cancelled"),
            SessionError::WorkerGone => write!(f, "the mesher's thread stopped unexpectedly"),
        }
    }
}

impl std::error::Error for SessionError {}

impl From<MeshError> for SessionError {
    fn from(e: MeshError) -> Self {
        SessionError::Mesh(e)
    }
}
impl From<SceneError> for SessionError {
    fn from(e: SceneError) -> Self {
        SessionError::Scene(e)
    }
}
impl From<DomainBoxError> for SessionError {
    fn from(e: DomainBoxError) -> Self {
        SessionError::Domain(e)
    }
}
