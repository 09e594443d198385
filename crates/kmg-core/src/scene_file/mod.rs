//! Scene files: everything a mesh needs (geometry tree, size function, h0, bbox, fixed points,
//! the mesher's parameters, refinement levels and element order) as one serde struct,
//! written in RON.
//!
//! ```
//! use kmg_core::scene_file;
//! let file = scene_file::parse(r#"(
//!     geometry: Named(name: "outer", shape: Circle(center: (0, 0), radius: 1)),
//!     size: Radial(a: 1, b: 1),
//!     h0: 0.2,
//!     bbox: (min: (-1, -1), max: (1, 1)),
//!     params: (seed: 7),
//! )"#).unwrap();
//! let scene = file.to_scene().unwrap();
//! let mesh = kmg_core::generate(scene).unwrap().mesh;
//! mesh.validate().unwrap();
//! assert!(mesh.tag_names.iter().any(|t| t == "outer"));
//! ```
//!
//! Fields left out take their defaults (uniform size, no fixed points, the paper's parameters,
//! no refinement, 3-node triangles); `geometry`, `h0` and `bbox` are required. Reading checks
//! the file as [`SceneFile::to_scene`] does and reports a mistake with its line and column:
//! syntax errors where the RON reader stopped, a bad node of the tree just after the node,
//! an expression's mistake at its character, other values at their field.

mod check;
mod drawing;
mod regions;
mod sizes;
mod text;

pub use check::{BBOX_SAMPLES, GRID_OVERFLOW_GUARD, fixed_point_tolerance, grid_estimate};
pub use drawing::{added_corners, corners_enabled};
pub use sizes::DEFAULT_GRADE;
pub use text::{load, parse, save};

use std::path::PathBuf;
use std::sync::Arc;

use glam::DVec2;
use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::bbox::BBox;
use crate::distance::Distance;
use crate::expr::{self, Expression};
use crate::geometry::Shape;
use crate::mesher::{Params, Scene};
use crate::size::{ExprSize, SizeField, SizeFunction};

/// The size function of a scene file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub enum SizeSpec {
    /// `h = 1`.
    #[default]
    Uniform,
    /// The geometry-based size function of Section 7 with its α.
    Geometric {
        /// α > 0.
        alpha: f64,
    },
    /// `h = a + b·|p - center|` (the paper's `1 + r` and `1 + 5r`).
    Radial {
        /// Value at the centre, > 0.
        a: f64,
        /// Growth per unit distance, >= 0.
        b: f64,
        /// The centre (the origin if left out).
        #[serde(default)]
        center: [f64; 2],
    },
    /// A typed size function `h(x, y)`, which may use `d`, the domain's distance.
    #[serde(deserialize_with = "expr::deserialize_size")]
    Expr(Expression),
}

/// Everything a mesh needs, as written in a scene file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    /// One line about the scene.
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub description: String,
    /// The domain. May be left out when [`SceneFile::drawing`] is given (it is derived).
    #[serde(
        default = "crate::scene_file::drawing::missing_geometry",
        skip_serializing_if = "crate::scene_file::drawing::is_missing_geometry"
    )]
    pub geometry: Shape,
    /// The relative size function.
    #[serde(default)]
    pub size: SizeSpec,
    /// The reference edge length.
    pub h0: f64,
    /// Size objects (absolute edge lengths): `Near`, `Box`, `Expr`
    /// ([`crate::size::SizeObject`]), combined with `size` by the smallest, each growing by at
    /// most `grade` per unit of distance.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub sizes: Vec<crate::size::SizeObject>,
    /// How fast the size objects' edges grow away from them (edge length per distance, >= 0;
    /// left out: [`DEFAULT_GRADE`]).
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        with = "crate::drawing::bare_option"
    )]
    pub grade: Option<f64>,
    /// A box containing the domain. May be left out when [`SceneFile::drawing`] is given
    /// (derived from it, [`crate::drawing::Drawing::bbox`]).
    #[serde(
        default = "crate::scene_file::drawing::missing_bbox",
        skip_serializing_if = "crate::scene_file::drawing::is_missing_bbox"
    )]
    pub bbox: BBox,
    /// Points that are nodes of the mesh and never move.
    #[serde(default)]
    pub fixed: Vec<[f64; 2]>,
    /// Whether the geometry's corners ([`crate::drawing::corners::find`]) join the fixed
    /// points; left out: yes for a drawing or when no fixed points are listed
    /// ([`corners_enabled`]).
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        with = "crate::drawing::bare_option"
    )]
    pub corners: Option<bool>,
    /// The drawing the geometry comes from (primitives, set formula, boundary names, local
    /// sizes), when the scene was drawn.
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        with = "crate::drawing::bare_option"
    )]
    pub drawing: Option<crate::drawing::Drawing>,
    /// The mesher's parameters (each left out takes the paper's default).
    #[serde(default)]
    pub params: Params,
    /// Regular refinement levels to apply after meshing.
    #[serde(default)]
    pub refine: u32,
    /// Element order: 1 (3-node triangles) or 2 (6-node triangles).
    #[serde(default = "default_order")]
    pub order: u8,
    // ---- regions and embedded curves (crate::regions) ----
    /// Regions (materials) in order: region k is its shape within the domain minus the
    /// regions before it; each may have its own `h` and `q_min`.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub regions: Vec<crate::regions::RegionSpec>,
    /// The name of what the regions leave (`"domain"` when left out).
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        with = "crate::drawing::bare_option"
    )]
    pub background: Option<String>,
    /// Curves embedded in the domain: their edges are mesh edges.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub curves: Vec<crate::regions::CurveSpec>,
    /// Named points embedded in the mesh (nodes that never move).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub points: Vec<crate::regions::PointSpec>,
}

fn default_order() -> u8 {
    1
}

/// Why a scene file could not be read, written or turned into a scene.
#[derive(Clone, Debug, PartialEq, Error)]
pub enum SceneError {
    /// The file could not be read or written.
    #[error("{}: {message}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// What the system said.
        message: String,
    },
    /// The text is not a valid scene (RON syntax, unknown primitive or field, a bad node).
    #[error("line {line}, column {column}: {message}")]
    Syntax {
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// What is wrong.
        message: String,
    },
    /// A value is invalid; `path` says where in the scene (e.g. `geometry/0/hole1`).
    #[error("{}{path}: {message}", position.map_or_else(String::new, |(l, c)| format!("line {l}, column {c}: ")))]
    Invalid {
        /// Where in the scene.
        path: String,
        /// What is wrong.
        message: String,
        /// Line and column in the file, when the scene was read from text.
        position: Option<(usize, usize)>,
    },
}

impl SceneError {
    /// Line and column in the file, when known.
    pub fn position(&self) -> Option<(usize, usize)> {
        match self {
            SceneError::Syntax { line, column, .. } => Some((*line, *column)),
            SceneError::Invalid { position, .. } => *position,
            SceneError::Io { .. } => None,
        }
    }
}

impl SceneFile {
    /// Whether the scene built from this file depends on `h0` beyond [`Scene::h0`] itself:
    /// size objects (absolute lengths against h0) and regions, curves or embedded points
    /// (their chains are sampled at the edge length). A front end that changes h0 must then
    /// set [`SceneFile::h0`] and build the scene again ([`SceneFile::to_scene`]);
    /// [`Scene::with_h0`] alone would keep chains sampled at the old length.
    pub fn depends_on_h0(&self) -> bool {
        !self.sizes.is_empty()
            || !self.regions.is_empty()
            || !self.curves.is_empty()
            || !self.points.is_empty()
            || self.drawing.as_ref().is_some_and(|d| !d.regions.is_empty())
    }

    /// A scene file with uniform size and default everything else.
    pub fn new(geometry: Shape, h0: f64, bbox: BBox) -> Self {
        Self {
            description: String::new(),
            geometry,
            size: SizeSpec::Uniform,
            h0,
            sizes: Vec::new(),
            grade: None,
            bbox,
            fixed: Vec::new(),
            corners: None,
            drawing: None,
            params: Params::default(),
            refine: 0,
            order: 1,
            regions: Vec::new(),
            background: None,
            curves: Vec::new(),
            points: Vec::new(),
        }
    }

    /// Checks the file ([`SceneFile::check`]) and builds the mesher's scene. Refinement and
    /// order are not part of [`Scene`]: the caller applies [`SceneFile::refine`] and
    /// [`SceneFile::order`] to the mesh.
    pub fn to_scene(&self) -> Result<Scene, SceneError> {
        self.check()?;
        let shape = Arc::new(self.geometry.clone());
        let geometry: Arc<dyn Distance> = shape.clone();
        let size = match &self.size {
            SizeSpec::Uniform => SizeFunction::Uniform,
            SizeSpec::Geometric { alpha } => SizeFunction::Geometric { alpha: *alpha },
            SizeSpec::Radial { a, b, center } => SizeFunction::Custom(Arc::new(RadialSize {
                a: *a,
                b: *b,
                center: DVec2::new(center[0], center[1]),
            })),
            SizeSpec::Expr(e) => {
                SizeFunction::Custom(Arc::new(ExprSize::new(e.clone(), geometry.clone())))
            }
        };
        let mut scene = Scene {
            geometry,
            size,
            h0: self.h0,
            bbox: self.bbox,
            fixed: self.fixed.iter().map(|p| DVec2::new(p[0], p[1])).collect(),
            params: self.params.clone(),
            regions: None,
        };
        crate::scene_file::drawing::finish_scene(self, &mut scene)?;
        regions::finish_regions(self, &mut scene)?;
        Ok(scene)
    }
}

/// `h = a + b·|p - center|`.
#[derive(Clone, Copy, Debug)]
pub struct RadialSize {
    /// Value at the centre.
    pub a: f64,
    /// Growth per unit distance.
    pub b: f64,
    /// The centre.
    pub center: DVec2,
}

impl SizeField for RadialSize {
    fn size(&self, p: DVec2) -> f64 {
        self.a + self.b * (p - self.center).length()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::examples;

    #[test]
    fn defaults_fill_what_is_left_out() {
        let f = parse("(geometry: Circle(center: (0, 0), radius: 1), h0: 0.1, bbox: (min: (-1, -1), max: (1, 1)))")
            .unwrap();
        assert_eq!(f.size, SizeSpec::Uniform);
        assert_eq!(f.params, Params::default());
        assert_eq!(f.order, 1);
        assert_eq!(f.refine, 0);
        assert!(f.fixed.is_empty());
    }

    #[test]
    fn expression_checks_follow_the_transforms() {
        // 1/x is infinite at local x = 0, that is at world x = 0.25 after the translation.
        let text = "(geometry: Named(name: \"wall\", shape: Translate(offset: (0.25, 0), \
            shape: Expr(\"x - 2 + 0*(1/x)\"))), h0: 0.1, bbox: (min: (-1, -1), max: (1, 1)))";
        let e = parse(text).unwrap_err();
        match &e {
            SceneError::Invalid { path, message, .. } => {
                assert_eq!(path, "geometry/wall/translate");
                assert!(message.contains("NaN at (0.25, -1)"), "{message}");
            }
            other => panic!("{other}"),
        }
        // The leaf maps of `Shape::expressions` agree with the tree's own evaluation.
        let leaf = Expression::distance("x + 2*y").unwrap();
        let tree = Shape::Translate {
            offset: [0.3, -0.2],
            shape: Box::new(Shape::Rotate {
                angle: 0.7,
                center: [0.1, 0.4],
                shape: Box::new(Shape::Scale {
                    factor: 1.5,
                    shape: Box::new(Shape::Expr(leaf.clone())),
                }),
            }),
        };
        let leaves = tree.expressions();
        assert_eq!(leaves.len(), 1);
        let (_, local, e) = &leaves[0];
        for i in 0..50 {
            let p = DVec2::new((i as f64 * 0.3).sin(), (i as f64 * 0.7).cos());
            // Scale multiplies the leaf's distance by its factor.
            let via_map = 1.5 * e.eval(local.transform_point2(p), None);
            assert!((via_map - tree.distance(p)).abs() < 1e-12, "{p:?}");
        }
    }

    #[test]
    fn every_example_has_a_file_form() {
        for ex in examples::EXAMPLES {
            let f = SceneFile::from_example(ex.name).unwrap();
            f.check().unwrap();
            assert_eq!(parse(&f.to_ron()).unwrap(), f, "{}", ex.name);
        }
    }
}
