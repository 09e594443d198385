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

pub mod delaunay;
pub mod distance;
pub mod domain_box;
pub mod drawing;
pub mod error;
pub mod examples;
pub mod expr;
pub mod geometry;
pub mod geometry_grid;
pub mod geometry_index;
pub mod import;
pub mod io;
pub mod kdtree;
pub mod mesh;
pub mod mesher;
pub mod output;
pub mod par;
pub mod projection;
pub mod quality;
pub mod refine;
pub mod scene_file;
pub mod shape_gradient;
pub mod size;

pub use error::{GeometryError, InvalidMesh, MeshError};
pub use expr::{ExprError, ExprKind, Expression};
pub use geometry::{BBox, Distance, Shape};
pub use io::{Format, IoError, read_mesh, write_mesh};
pub use mesh::{Mesh, NO_NEIGHBOUR};
pub use mesher::{
    ForceLaw, LevelProfile, MeshResult, Mesher, Params, QualityFix, RunStats, Scene, Schedule,
    SharpCorner, StepEvent, generate,
};
pub use par::Parallelism;
pub use quality::{Histogram, QualityStats};
pub use refine::{refine, refine_with, to_quadratic};
pub use scene_file::{SceneError, SceneFile, SizeSpec};
pub use size::{SizeEval, SizeField, SizeFunction};

/// Re-exported vector type used throughout the API.
pub use glam::DVec2;
