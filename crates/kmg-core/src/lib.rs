//! # kmg-core
//!
//! The headless heart of KMG: Koko's KMG2D mesh generator (Persson–Strang's distmesh with the
//! Bossen–Heckbert force, boundary projection, a guaranteed minimum quality and boundary data)
//! as a steppable Rust state machine.
//!
//! ```
//! use kmg_core::{examples, Mesher};
//! let scene = examples::scene("disc").unwrap();
//! let result = Mesher::new(scene).unwrap().run().unwrap();
//! assert!(result.converged);
//! result.mesh.validate().unwrap();
//! assert!(result.mesh.quality_stats().q_min >= 0.5);
//! ```

// The public modules: the domain (geometry, drawing, import, scene files, examples), the
// mesher and its results (mesh, quality, refine, io), sizes, expressions, errors and limits.
pub mod drawing;
pub mod error;
pub mod examples;
pub mod expr;
pub mod geometry;
pub mod import;
pub mod io;
pub mod limits;
pub mod mesh;
pub mod mesher;
pub mod output;
pub mod quality;
pub mod refine;
pub mod regions;
pub mod scene_file;
pub mod size;

// Internals: reached through the public types, or through the few items re-exported below.
mod bbox;
mod delaunay;
mod distance;
mod geometry_grid;
mod kdtree;
mod par;
mod projection;

pub use bbox::BBox;
/// The Delaunay triangulation the mesher's Step 1 rebuilds with (spade, stable bulk load).
pub use delaunay::delaunay;
pub use error::{GeometryError, InvalidMesh, MeshError};
pub use expr::{ExprError, ExprKind, Expression};
pub use geometry::{Distance, Shape, domain_box};
/// Step 0's hexagonal grid and its size (the Python bindings prefetch the size function on it).
pub use geometry_grid::{hex_grid, start_grid_size};
pub use io::{Format, IoError, read_mesh, write_mesh};
pub use mesh::{DEFAULT_REGION, InnerEdge, Mesh, NO_NEIGHBOUR};
pub use mesher::{
    ForceLaw, LevelProfile, MeshResult, Mesher, Params, QualityFix, RunStats, Scene, Schedule,
    SharpCorner, StepEvent, generate,
};
pub use par::Parallelism;
/// The batched Newton projection onto the boundary (the Python bindings simulate the final
/// projection's queries with it).
pub use projection::newton_many;
pub use quality::{Histogram, QualityStats};
pub use refine::{InnerCurves, refine, refine_on, refine_with, to_quadratic, to_quadratic_on};
pub use scene_file::{SceneError, SceneFile, SizeSpec};
pub use size::{SizeEval, SizeField, SizeFunction};

/// Re-exported vector type used throughout the API.
pub use glam::DVec2;
