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

use std::path::{Path, PathBuf};
use std::sync::Arc;

use glam::DVec2;
use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::examples;
use crate::expr::{self, Expression};
use crate::geometry::{BBox, Distance, Shape};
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
        default = "crate::drawing::scene::missing_geometry",
        skip_serializing_if = "crate::drawing::scene::is_missing_geometry"
    )]
    pub geometry: Shape,
    /// The relative size function.
    #[serde(default)]
    pub size: SizeSpec,
    /// The reference edge length.
    pub h0: f64,
    /// A box containing the domain. May be left out when [`SceneFile::drawing`] is given
    /// (derived from it, [`crate::drawing::Drawing::bbox`]).
    #[serde(
        default = "crate::drawing::scene::missing_bbox",
        skip_serializing_if = "crate::drawing::scene::is_missing_bbox"
    )]
    pub bbox: BBox,
    /// Points that are nodes of the mesh and never move.
    #[serde(default)]
    pub fixed: Vec<[f64; 2]>,
    /// Whether the geometry's corners ([`crate::drawing::corners::find`]) join the fixed
    /// points; left out: yes for a drawing or when no fixed points are listed
    /// ([`crate::drawing::scene::corners_enabled`]).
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

/// A semantic problem before it is placed in the text: path, message and what to look for.
struct Problem {
    path: String,
    message: String,
    /// Text to find in the file to place the error (a field name or an expression's text),
    /// and the column inside it.
    needle: Option<(String, usize)>,
}

impl Problem {
    fn new(path: &str, message: String, needle: Option<(String, usize)>) -> Self {
        Self {
            path: path.to_owned(),
            message,
            needle,
        }
    }

    fn field(path: &str, message: String) -> Self {
        let field = path.split('/').next().unwrap_or(path);
        Self::new(path, message, Some((format!("{field}:"), 1)))
    }

    fn into_error(self, text: Option<&str>) -> SceneError {
        let position = match (text, &self.needle) {
            (Some(t), Some((needle, col))) => {
                locate(t, needle, None).map(|(l, c)| (l, c + col - 1))
            }
            _ => None,
        };
        SceneError::Invalid {
            path: self.path,
            message: self.message,
            position,
        }
    }
}

/// Line and column (1-based, in characters) of the first occurrence of `needle` in `text`
/// that starts before byte `before` (the last such one), or the first one anywhere.
fn locate(text: &str, needle: &str, before: Option<usize>) -> Option<(usize, usize)> {
    let starts: Vec<usize> = text.match_indices(needle).map(|(i, _)| i).collect();
    let at = match before {
        Some(b) => starts.iter().rev().find(|&&i| i < b).or(starts.first()),
        None => starts.first(),
    }?;
    Some(line_col(text, *at))
}

fn line_col(text: &str, byte: usize) -> (usize, usize) {
    let head = &text[..byte];
    let line = head.matches('\n').count() + 1;
    let col = head.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

fn byte_of(text: &str, line: usize, col: usize) -> usize {
    let mut offset = 0;
    for (i, l) in text.split_inclusive('\n').enumerate() {
        if i + 1 == line {
            return offset
                + l.char_indices()
                    .nth(col.saturating_sub(1))
                    .map_or(l.len(), |(b, _)| b);
        }
        offset += l.len();
    }
    text.len()
}

/// Grid points per side of the check of typed expressions over the bbox.
const CHECK_GRID: usize = 129;

/// The number of points of the mesher's Step-0 hexagonal grid over `bbox` at spacing `h0`,
/// in floating point (so a tiny h0 cannot overflow it): `(w/h0 + 1)·(h/(h0·√3/2) + 1)`;
/// infinite or NaN when h0 is not a positive finite number.
pub fn grid_estimate(h0: f64, bbox: BBox) -> f64 {
    let s = bbox.size();
    (s.x / h0 + 1.0) * (s.y / (h0 * 3f64.sqrt() / 2.0) + 1.0)
}

/// Grid sizes past this are refused before the mesher's integer arithmetic sees them.
pub const GRID_OVERFLOW_GUARD: f64 = 1e15;

/// Points per side of the bbox at which the domain must not be inside (d < 0).
pub const BBOX_SAMPLES: usize = 1024;

/// How far outside the domain a fixed point of a scene over `bbox` may lie: d ≤ 1e-9 of the
/// box's diagonal. The scene check ([`SceneFile::check`]) and the studio's check of a dragged
/// or added fixed point both use it, so a point the studio accepts is saved into a file that
/// loads.
pub fn fixed_point_tolerance(bbox: BBox) -> f64 {
    1e-9 * bbox.diameter()
}

impl SceneFile {
    /// A scene file with uniform size and default everything else.
    pub fn new(geometry: Shape, h0: f64, bbox: BBox) -> Self {
        Self {
            description: String::new(),
            geometry,
            size: SizeSpec::Uniform,
            h0,
            bbox,
            fixed: Vec::new(),
            corners: None,
            drawing: None,
            params: Params::default(),
            refine: 0,
            order: 1,
        }
    }

    /// The file form of a built-in example ([`crate::examples`]); `None` for an unknown name.
    pub fn from_example(name: &str) -> Option<Self> {
        let scene = examples::scene(name)?;
        let geometry = examples::shape(name)?;
        let size = match name {
            "disc-graded" => SizeSpec::Radial {
                a: 1.0,
                b: 1.0,
                center: [0.0, 0.0],
            },
            "lshape" => SizeSpec::Radial {
                a: 1.0,
                b: 5.0,
                center: [0.0, 0.0],
            },
            "polygon" => {
                SizeSpec::Expr(Expression::size("1 + 0.5*min(y, 0)^2").expect("a valid expression"))
            }
            _ => match scene.size {
                SizeFunction::Geometric { alpha } => SizeSpec::Geometric { alpha },
                _ => SizeSpec::Uniform,
            },
        };
        let description = examples::EXAMPLES
            .iter()
            .find(|e| e.name == name)
            .map(|e| e.description.to_owned())
            .unwrap_or_default();
        Some(Self {
            description,
            geometry,
            size,
            h0: scene.h0,
            bbox: scene.bbox,
            fixed: scene.fixed.iter().map(|p| [p.x, p.y]).collect(),
            corners: None,
            drawing: None,
            params: scene.params,
            refine: 0,
            order: 1,
        })
    }

    /// The scene as RON text (pretty-printed; every field written but, with a drawing, the
    /// geometry and bbox derived from it).
    pub fn to_ron(&self) -> String {
        let file = crate::drawing::scene::for_writing(self);
        let config = ron::ser::PrettyConfig::new()
            .depth_limit(64)
            .indentor("    ")
            .compact_arrays(false);
        // Serialising plain data with finite numbers cannot fail.
        ron::ser::to_string_pretty(&*file, config).unwrap_or_else(|e| format!("// {e}"))
    }

    /// Checks every value: the geometry tree ([`Shape::check`]), h0, bbox, fixed points,
    /// size function, parameters, refinement and order, and that typed expressions give
    /// finite values on a grid over the bbox (a size expression: positive and finite at the
    /// grid points inside the domain).
    pub fn check(&self) -> Result<(), SceneError> {
        self.problems().map_err(|p| p.into_error(None))
    }

    fn problems(&self) -> Result<(), Problem> {
        if let Some((path, message, needle)) = crate::drawing::scene::problem(self) {
            return Err(Problem::new(&path, message, needle));
        }
        self.geometry.check().map_err(|e| match e {
            crate::GeometryError::Invalid { path, what } => {
                Problem::new(&path, what, Some(("geometry:".to_owned(), 1)))
            }
        })?;
        if !(self.h0.is_finite() && self.h0 > 0.0) {
            return Err(Problem::field(
                "h0",
                format!("h0 must be a positive finite number, got {}", self.h0),
            ));
        }
        let bb = self.bbox;
        if !bb.min.iter().chain(&bb.max).all(|x| x.is_finite())
            || bb.min[0] >= bb.max[0]
            || bb.min[1] >= bb.max[1]
        {
            return Err(Problem::field(
                "bbox",
                format!(
                    "the bounding box needs min < max with finite corners, got min {:?} max {:?}",
                    bb.min, bb.max
                ),
            ));
        }
        let grid = grid_estimate(self.h0, bb);
        if !(grid < GRID_OVERFLOW_GUARD) {
            return Err(Problem::field(
                "h0",
                format!(
                    "h0 = {} over the bounding box min {:?} max {:?} gives about {grid:e} grid \
                     points, far more than the mesher takes; use a larger h0 and refine",
                    self.h0, bb.min, bb.max
                ),
            ));
        }
        if let Some(i) = self
            .fixed
            .iter()
            .position(|p| !p.iter().all(|x| x.is_finite()))
        {
            return Err(Problem::field(
                &format!("fixed/{i}"),
                format!("fixed point {i} is not finite: {:?}", self.fixed[i]),
            ));
        }
        match &self.size {
            SizeSpec::Uniform | SizeSpec::Expr(_) => {}
            SizeSpec::Geometric { alpha } => {
                if !(alpha.is_finite() && *alpha > 0.0) {
                    return Err(Problem::field(
                        "size",
                        format!("alpha must be a positive finite number, got {alpha}"),
                    ));
                }
            }
            SizeSpec::Radial { a, b, center } => {
                let ok = a.is_finite()
                    && *a > 0.0
                    && b.is_finite()
                    && *b >= 0.0
                    && center.iter().all(|x| x.is_finite());
                if !ok {
                    return Err(Problem::field(
                        "size",
                        format!("a radial size needs a > 0 and b >= 0, got a = {a}, b = {b}"),
                    ));
                }
            }
        }
        if let SizeSpec::Expr(e) = &self.size
            && e.kind() != expr::ExprKind::Size
        {
            return Err(Problem::field(
                "size",
                "the size expression was compiled as a distance function".to_owned(),
            ));
        }
        self.params.check().map_err(|e| {
            let name = match &e {
                crate::MeshError::BadParameter { name, .. } => *name,
                _ => "params",
            };
            Problem::new(
                &format!("params/{name}"),
                e.to_string(),
                Some((format!("{name}:"), 1)),
            )
        })?;
        if self.refine > 12 {
            return Err(Problem::field(
                "refine",
                format!(
                    "{} refinement levels multiply the triangles by 4^{}; at most 12",
                    self.refine, self.refine
                ),
            ));
        }
        if self.order != 1 && self.order != 2 {
            return Err(Problem::field(
                "order",
                format!(
                    "element order must be 1 (3-node) or 2 (6-node), got {}",
                    self.order
                ),
            ));
        }
        self.check_expressions()?;
        self.check_placement()?;
        self.bbox_problem()
    }

    /// The fixed points inside the domain (d at most [`fixed_point_tolerance`]; the mesher's
    /// own tolerance, 0.001·h0, would let a point just outside through to fail later with a
    /// vaguer message).
    fn check_placement(&self) -> Result<(), Problem> {
        let tol = fixed_point_tolerance(self.bbox);
        // The shape's spatial index (the same bits) where it has one: O(log n) a point.
        let fast = if self.fixed.len() > 8 {
            self.geometry.accelerated()
        } else {
            None
        };
        let geometry: &dyn Distance = fast.as_deref().unwrap_or(&self.geometry);
        for (i, p) in self.fixed.iter().enumerate() {
            let d = geometry.distance(DVec2::new(p[0], p[1]));
            if !(d <= tol) {
                return Err(Problem::field(
                    &format!("fixed/{i}"),
                    format!(
                        "fixed point {i} at ({}, {}) lies outside the domain: d = {d:e} > 0",
                        p[0], p[1]
                    ),
                ));
            }
        }
        Ok(())
    }

    /// Whether the bbox holds the whole domain: d ≥ 0 (to a relative 1e-9 of its diagonal) at
    /// [`BBOX_SAMPLES`] points along each side. A bbox that cuts the domain would mesh only
    /// the part inside it: [`SceneFile::check`] (and so [`parse`] and [`load`], for `kmg mesh`
    /// and the studio alike) refuses it, naming the deepest point of the domain on the box's
    /// sides and d there.
    fn bbox_problem(&self) -> Result<(), Problem> {
        let bb = self.bbox;
        let tol = 1e-9 * bb.size().length();
        let lo = DVec2::new(bb.min[0], bb.min[1]);
        let hi = DVec2::new(bb.max[0], bb.max[1]);
        let corners = [lo, DVec2::new(hi.x, lo.y), hi, DVec2::new(lo.x, hi.y)];
        let mut pts = Vec::with_capacity(4 * BBOX_SAMPLES);
        for k in 0..4 {
            let (a, b) = (corners[k], corners[(k + 1) % 4]);
            for i in 0..BBOX_SAMPLES {
                pts.push(a.lerp(b, i as f64 / BBOX_SAMPLES as f64));
            }
        }
        let mut d = Vec::new();
        // The shape's spatial index (the same bits): 4096 points cost O(log n) each.
        let fast = self.geometry.accelerated();
        let geometry: &dyn Distance = fast.as_deref().unwrap_or(&self.geometry);
        geometry.distance_many(&pts, &mut d);
        // The deepest point of the domain on the bbox's sides.
        if let Some((k, &dk)) = d
            .iter()
            .enumerate()
            .filter(|(_, v)| **v < -tol)
            .min_by(|a, b| a.1.total_cmp(b.1))
        {
            return Err(Problem::field(
                "bbox",
                format!(
                    "the bounding box min {:?} max {:?} cuts the domain: at ({}, {}) on its side \
                     d = {dk:e} < 0, so only the part inside the box would be meshed; enlarge it",
                    bb.min, bb.max, pts[k].x, pts[k].y
                ),
            ));
        }
        Ok(())
    }

    fn check_grid(&self) -> Vec<DVec2> {
        let bb = self.bbox;
        let s = bb.size();
        let n = CHECK_GRID;
        let mut pts = Vec::with_capacity(n * n);
        for j in 0..n {
            for i in 0..n {
                let t = DVec2::new(i as f64, j as f64) / (n - 1) as f64;
                pts.push(DVec2::new(bb.min[0], bb.min[1]) + t * s);
            }
        }
        pts
    }

    fn check_expressions(&self) -> Result<(), Problem> {
        let leaves = self.geometry.expressions();
        let size_expr = match &self.size {
            SizeSpec::Expr(e) => Some(e),
            _ => None,
        };
        if leaves.is_empty() && size_expr.is_none() {
            return Ok(());
        }
        let grid = self.check_grid();
        let mut out = Vec::new();
        for (path, local, e) in leaves {
            let q: Vec<DVec2> = grid.iter().map(|&p| local.transform_point2(p)).collect();
            e.eval_many(&q, &mut out, None);
            if let Some(k) = out.iter().position(|v| !v.is_finite()) {
                return Err(Problem::new(
                    &path,
                    format!(
                        "the expression {:?} gives {} at ({}, {}) inside the bounding box",
                        e.text(),
                        out[k],
                        grid[k].x,
                        grid[k].y
                    ),
                    Some((format!("{:?}", e.text()), 1)),
                ));
            }
        }
        if let Some(e) = size_expr {
            let mut d = Vec::new();
            let fast = self.geometry.accelerated();
            let geometry: &dyn Distance = fast.as_deref().unwrap_or(&self.geometry);
            geometry.distance_many(&grid, &mut d);
            let inside: Vec<DVec2> = grid
                .iter()
                .zip(&d)
                .filter(|(_, d)| **d <= 0.0)
                .map(|(p, _)| *p)
                .collect();
            e.eval_many(&inside, &mut out, Some(geometry));
            if let Some(k) = out.iter().position(|v| !(v.is_finite() && *v > 0.0)) {
                return Err(Problem::new(
                    "size",
                    format!(
                        "the size expression {:?} gives {} at ({}, {}); it must be positive and finite in the domain",
                        e.text(),
                        out[k],
                        inside[k].x,
                        inside[k].y
                    ),
                    Some((format!("{:?}", e.text()), 1)),
                ));
            }
        }
        Ok(())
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
        };
        crate::drawing::scene::finish_scene(self, &mut scene)?;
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

/// Reads a scene from RON text and checks it ([`SceneFile::check`]); every error carries the
/// line and column where it was found when it can be placed.
pub fn parse(text: &str) -> Result<SceneFile, SceneError> {
    let _ = expr::take_last_error();
    let mut file: SceneFile = match ron::from_str(text) {
        Ok(f) => f,
        Err(e) => return Err(syntax_error(text, &e)),
    };
    crate::drawing::scene::complete(&mut file);
    file.problems().map_err(|p| p.into_error(Some(text)))?;
    Ok(file)
}

fn syntax_error(text: &str, e: &ron::error::SpannedError) -> SceneError {
    let (mut line, mut column) = (e.span.start.line.max(1), e.span.start.col.max(1));
    if let Some(ee) = expr::take_last_error() {
        // Place the expression's own column: find the string literal ending where the reader
        // stopped and count from its opening quote.
        let end = byte_of(text, e.span.end.line, e.span.end.col);
        let head = &text[..end.min(text.len())];
        if let Some(close) = head.rfind('"')
            && let Some(open) = head[..close].rfind('"')
        {
            let (l, c) = line_col(text, open);
            line = l;
            column = c + ee.column;
        }
    }
    SceneError::Syntax {
        line,
        column,
        message: e.code.to_string(),
    }
}

/// Reads and checks a scene file.
pub fn load(path: impl AsRef<Path>) -> Result<SceneFile, SceneError> {
    let path = path.as_ref();
    let text = std::fs::read_to_string(path).map_err(|e| SceneError::Io {
        path: path.to_owned(),
        message: e.to_string(),
    })?;
    parse(&text)
}

/// Writes a scene file atomically as [`crate::io::write_mesh`] writes a mesh: to a temporary
/// file with a short name in the same folder, then renamed (a FIFO or device is written
/// into, a symbolic link followed); on an error the old file stays and nothing is left.
pub fn save(path: impl AsRef<Path>, file: &SceneFile) -> Result<(), SceneError> {
    let path = path.as_ref();
    let mut text = file.to_ron();
    text.push('\n');
    crate::io::write_bytes(path, text.as_bytes()).map_err(|e| SceneError::Io {
        path: path.to_owned(),
        message: match e {
            crate::io::IoError::Io { source, .. } => source.to_string(),
            other => other.to_string(),
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;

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
