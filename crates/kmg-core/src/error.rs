//! Typed errors: each names what is wrong and where.

use thiserror::Error;

pub use crate::limits::{MemoryError, mib};

/// A geometry tree node with a bad parameter.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum GeometryError {
    /// A parameter of the node at `path` is invalid.
    #[error("invalid geometry at {path}: {what}")]
    Invalid {
        /// Where in the tree, e.g. `geometry/0/hole1`.
        path: String,
        /// What is wrong.
        what: String,
    },
}

/// Why a mesh could not be started or finished.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum MeshError {
    /// h0 must be a positive finite number.
    #[error("h0 must be a positive finite number, got {0}")]
    BadH0(f64),
    /// The bounding box is inverted, empty or not finite.
    #[error("bounding box must have min < max with finite corners, got min {min:?} max {max:?}")]
    BadBBox {
        /// Lower-left corner as given.
        min: [f64; 2],
        /// Upper-right corner as given.
        max: [f64; 2],
    },
    /// A grid over the bounding box would have too many points (or its count overflows).
    #[error(
        "the {what} (spacing {spacing:e} over a {w:e} × {h:e} bounding box) would have {points:e} points (limit {limit}); use a larger h0 or a smaller bounding box",
        w = extent[0],
        h = extent[1]
    )]
    GridTooLarge {
        /// Which grid.
        what: &'static str,
        /// Its spacing.
        spacing: f64,
        /// The bounding box's width and height.
        extent: [f64; 2],
        /// The points it would have (may be infinite).
        points: f64,
        /// The limit.
        limit: u64,
    },
    /// A request needs more memory than this process may use (estimated, or a reservation
    /// that failed).
    #[error(transparent)]
    OutOfMemory(#[from] MemoryError),
    /// A part of the boundary is smaller than h0 and would vanish from the mesh.
    #[error(
        "the boundary part {name:?} at ({x}, {y}) is {size:e} across, smaller than h0 = {h0}: the mesh would lose it; use h0 <= {size:e}, or the uniform size function (refined near it automatically)"
    )]
    FeatureLost {
        /// The part's boundary name.
        name: String,
        /// Where (its centre).
        x: f64,
        /// Where (its centre).
        y: f64,
        /// Its extent (the diagonal of its bounding box).
        size: f64,
        /// The h0 asked for.
        h0: f64,
    },
    /// A named boundary part has no edge on the final mesh's boundary.
    #[error(
        "the boundary part {name:?} has no edge on the boundary of the mesh (h0 = {h0}): it lies outside the domain, inside another part, or is too small for this h0; remove it from the geometry, or use a smaller h0"
    )]
    PartLost {
        /// The part's boundary name.
        name: String,
        /// The h0 used.
        h0: f64,
    },
    /// No grid point lies inside the domain.
    #[error(
        "the domain is empty: no point of the initial grid (h0 = {h0}) lies inside d < 0 in the bounding box"
    )]
    EmptyDomain {
        /// The h0 used.
        h0: f64,
    },
    /// The size function returned a non-positive or non-finite value.
    #[error("the size function returned {value} at ({x}, {y}); it must be positive and finite")]
    BadSize {
        /// The value returned.
        value: f64,
        /// Where.
        x: f64,
        /// Where.
        y: f64,
    },
    /// The distance function returned NaN or infinity.
    #[error("the distance function returned {value} at ({x}, {y})")]
    BadDistance {
        /// The value returned.
        value: f64,
        /// Where.
        x: f64,
        /// Where.
        y: f64,
    },
    /// A fixed point lies outside the domain (d > tolerance) or is not finite.
    #[error("fixed point {index} at ({x}, {y}) lies outside the domain (d = {d})")]
    FixedPointOutside {
        /// Index in the list of fixed points.
        index: usize,
        /// Its coordinates.
        x: f64,
        /// Its coordinates.
        y: f64,
        /// The distance function there.
        d: f64,
    },
    /// A fixed point index that does not exist.
    #[error("there is no fixed point {index} (there are {count})")]
    NoSuchFixedPoint {
        /// The index asked for.
        index: usize,
        /// How many fixed points there are.
        count: usize,
    },
    /// A parameter is out of its range.
    #[error("parameter {name} = {value} is out of range: {why}")]
    BadParameter {
        /// The parameter.
        name: &'static str,
        /// Its value.
        value: f64,
        /// The allowed range.
        why: &'static str,
    },
    /// The geometry tree is invalid.
    #[error(transparent)]
    Geometry(#[from] GeometryError),
    /// The triangulation failed (e.g. all points collinear).
    #[error("triangulation failed: {0}")]
    Triangulation(String),
    /// A fixed point ended up in no triangle: the domain is thinner than h0 around it.
    #[error(
        "fixed point {index} at ({x}, {y}) is in no triangle: the domain is too thin there for h0 = {h0}; use a smaller h0"
    )]
    FixedPointUnused {
        /// Index of the fixed point.
        index: usize,
        /// Its coordinates.
        x: f64,
        /// Its coordinates.
        y: f64,
        /// The h0 used.
        h0: f64,
    },
    /// Two parts of the mesh touch at a single node: the domain is thinner than h0 there (or
    /// touches itself at a point near it that is not a fixed point: scene files fix those).
    #[error(
        "the mesh pinches at ({x}, {y}) (two boundary loops touch): the domain is too thin there for h0 = {h0}; use a smaller h0 (or, where two parts of the domain meet at a single point there, make that point a fixed point)"
    )]
    Pinched {
        /// Where.
        x: f64,
        /// Where.
        y: f64,
        /// The h0 used.
        h0: f64,
    },
    /// An edge of the mesh leaves the domain or a boundary edge lies off the boundary
    /// ([`crate::Mesh::validate_edges_on`]): two sides of a feature thinner than the local
    /// edge length joined across it.
    #[error(
        "the mesh edge from ({x1}, {y1}) to ({x2}, {y2}) {what}: a feature there is thinner than the local edge length (h0 = {h0}); use a smaller h0 or a finer size there"
    )]
    EdgeOffDomain {
        /// One end of the edge.
        x1: f64,
        /// One end of the edge.
        y1: f64,
        /// The other end.
        x2: f64,
        /// The other end.
        y2: f64,
        /// `leaves the domain` or `is off the boundary`.
        what: &'static str,
        /// The h0 used.
        h0: f64,
    },
    /// The domain touches itself at a point (two parts meeting at a single point, a polygon's
    /// vertex on its own side) that is not a fixed point: the mesh needs a node there.
    #[error(
        "the domain touches itself at about ({x}, {y}) (two parts meet at a point there): make that point a fixed point (a scene file adds it itself)"
    )]
    TouchingNotFixed {
        /// Where (the mesh's node nearest the touching point).
        x: f64,
        /// Where.
        y: f64,
    },
    /// A node of the mesh lies outside the domain and could not be brought back: a hole or a
    /// notch of the domain is smaller than h0.
    #[error(
        "mesh node {index} at ({x}, {y}) lies outside the domain (d = {d:e}): a hole or notch is smaller than h0 = {h0}; use a smaller h0"
    )]
    NodeOutside {
        /// The node.
        index: usize,
        /// Where.
        x: f64,
        /// Where.
        y: f64,
        /// The distance function there.
        d: f64,
        /// The h0 used.
        h0: f64,
    },
    /// The run stopped (iteration limit) so early that no valid mesh can be built from its
    /// nodes: projecting the boundary nodes inverts triangles even after retriangulating.
    #[error(
        "after {iteration} iterations the nodes are too far from settled to give a valid mesh; allow more iterations"
    )]
    Unsettled {
        /// Iterations performed.
        iteration: usize,
    },
    /// The mesh left no triangle inside the domain.
    #[error("no triangle lies inside the domain (h0 = {h0} may be too large for it)")]
    NoTriangles {
        /// The h0 used.
        h0: f64,
    },
    /// The caller cancelled the work ([`crate::Mesher::new_cancellable`]).
    #[error("cancelled during {during}")]
    Cancelled {
        /// The phase that was about to start, e.g. `the start grid`.
        during: &'static str,
    },
}

/// An invariant of a mesh that does not hold (from [`crate::Mesh::validate`]).
#[derive(Debug, Clone, PartialEq, Error)]
#[error("mesh invariant violated: {0}")]
pub struct InvalidMesh(pub String);
