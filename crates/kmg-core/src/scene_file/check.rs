//! The checks of a scene file ([`SceneFile::check`]): every value, typed expressions on a
//! grid over the bbox, fixed points inside the domain, the bbox around it; each problem placed
//! at its line and column when the file was read from text.

use glam::DVec2;

use super::text::locate;
use super::{SceneError, SceneFile, SizeSpec};
use crate::bbox::BBox;
use crate::distance::Distance;
use crate::expr;

/// A semantic problem before it is placed in the text: path, message and what to look for.
pub(super) struct Problem {
    path: String,
    message: String,
    /// Text to find in the file to place the error (a field name or an expression's text),
    /// and the column inside it.
    needle: Option<(String, usize)>,
}

impl Problem {
    pub(super) fn new(path: &str, message: String, needle: Option<(String, usize)>) -> Self {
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

    pub(super) fn into_error(self, text: Option<&str>) -> SceneError {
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
    /// Checks every value: the geometry tree ([`crate::geometry::Shape::check`]), h0, bbox,
    /// fixed points, size function, parameters, refinement and order, and that typed
    /// expressions give finite values on a grid over the bbox (a size expression: positive and
    /// finite at the grid points inside the domain).
    pub fn check(&self) -> Result<(), SceneError> {
        self.problems().map_err(|p| p.into_error(None))
    }

    pub(super) fn problems(&self) -> Result<(), Problem> {
        if let Some((path, message, needle)) = super::drawing::problem(self) {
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
        self.check_sizes()?;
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
    /// the part inside it: [`SceneFile::check`] (and so [`super::parse`] and
    /// [`super::load`], for `kmg mesh` and the studio alike) refuses it, naming the deepest
    /// point of the domain on the box's sides and d there.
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
}
