//! The drawing side of a scene file: a `drawing` gives the geometry, the bbox and the corners
//! (derived when the file is read, left out when it is written), its problems are placed in
//! the file, and [`SceneFile::to_scene`] names the boundary and blends the local sizes. The
//! drawing itself ([`crate::drawing`]) is a model that knows nothing of scene files.

use std::sync::Arc;

use glam::DVec2;

use super::{SceneError, SceneFile};
use crate::bbox::BBox;
use crate::drawing::{Drawing, DrawingError, corners};
use crate::geometry::Shape;
use crate::mesher::Scene;

/// The `geometry` of a scene file that leaves it out (a drawing gives it).
pub(crate) fn missing_geometry() -> Shape {
    Shape::Union(Vec::new())
}

/// The `bbox` of a scene file that leaves it out (a drawing gives it).
pub(crate) fn missing_bbox() -> BBox {
    BBox::new([f64::NAN; 2], [f64::NAN; 2])
}

/// Whether `geometry` was left out (serde's `skip_serializing_if`).
pub(crate) fn is_missing_geometry(s: &Shape) -> bool {
    matches!(s, Shape::Union(v) if v.is_empty())
}

/// Whether `bbox` was left out (serde's `skip_serializing_if`).
pub(crate) fn is_missing_bbox(b: &BBox) -> bool {
    b.min.iter().chain(&b.max).all(|x| x.is_nan())
}

/// The file as it is written: with a drawing, the geometry and a bbox equal to the drawing's
/// are left out (they are derived again when the file is read).
pub(crate) fn for_writing(file: &SceneFile) -> std::borrow::Cow<'_, SceneFile> {
    let Some(d) = &file.drawing else {
        return std::borrow::Cow::Borrowed(file);
    };
    let mut out = file.clone();
    if d.to_shape().is_ok_and(|s| s == file.geometry) {
        out.geometry = missing_geometry();
    }
    if d.bbox().is_ok_and(|b| b == file.bbox) {
        out.bbox = missing_bbox();
    }
    std::borrow::Cow::Owned(out)
}

/// Fills a left-out `geometry` and `bbox` from the drawing (when the drawing is valid; an
/// invalid one is reported by [`problem`]).
pub(crate) fn complete(file: &mut SceneFile) {
    let Some(d) = &file.drawing else { return };
    if is_missing_geometry(&file.geometry)
        && let Ok(s) = d.to_shape()
    {
        file.geometry = s;
    }
    if is_missing_bbox(&file.bbox)
        && let Ok(b) = d.bbox()
    {
        file.bbox = b;
    }
}

/// A problem of the drawing part of a scene file: its path, message, and the text to look
/// for in the file with the column inside it.
pub(crate) type FileProblem = (String, String, Option<(String, usize)>);

/// The first problem with the scene file's drawing (or its missing geometry), if any.
pub(crate) fn problem(file: &SceneFile) -> Option<FileProblem> {
    let Some(d) = &file.drawing else {
        if is_missing_geometry(&file.geometry) {
            return Some((
                "geometry".into(),
                "a scene needs a geometry (a shape tree) or a drawing".into(),
                None,
            ));
        }
        if is_missing_bbox(&file.bbox) {
            return Some((
                "bbox".into(),
                "a scene needs a bbox (only a drawing's box is derived)".into(),
                None,
            ));
        }
        return None;
    };
    if let Err(e) = d.check() {
        return Some(drawing_problem(d, &e));
    }
    if is_missing_bbox(&file.bbox)
        && let Err(e) = d.bbox()
    {
        return Some(drawing_problem(d, &e));
    }
    if is_missing_geometry(&file.geometry) || is_missing_bbox(&file.bbox) {
        return Some((
            "geometry".into(),
            "the geometry and bbox were not derived from the drawing: read the file with scene_file::parse or load, or set the drawing with SceneFile::set_drawing".into(),
            None,
        ));
    }
    match d.to_shape() {
        Ok(s) if s != file.geometry => {
            return Some((
                "geometry".into(),
                "the geometry differs from the drawing's; leave geometry out of a scene with a drawing (it is derived from the drawing)".into(),
                Some(("geometry:".into(), 1)),
            ));
        }
        Ok(_) => {}
        Err(e) => return Some(drawing_problem(d, &e)),
    }
    None
}

fn drawing_problem(d: &Drawing, e: &DrawingError) -> FileProblem {
    match e {
        DrawingError::Formula { error, .. } => (
            "drawing/formula".into(),
            e.to_string(),
            Some((format!("{:?}", d.formula), error.column + 1)),
        ),
        DrawingError::Primitive { label, .. } if !label.is_empty() => (
            format!("drawing/{label}"),
            e.to_string(),
            Some((format!("{label:?}"), 1)),
        ),
        DrawingError::Primitive { .. } => (
            "drawing".into(),
            e.to_string(),
            Some(("drawing:".into(), 1)),
        ),
    }
}

/// Whether the scene's corners are added to its fixed points: `corners: true` or `false` when
/// the file says so; otherwise for a drawing, or when the file lists no fixed points.
pub fn corners_enabled(file: &SceneFile) -> bool {
    file.corners
        .unwrap_or(file.drawing.is_some() || file.fixed.is_empty())
}

/// The corners [`SceneFile::to_scene`] adds to the fixed points: [`corners::find`] on the
/// geometry, less those within `0.01·h0` of a listed fixed point. When [`corners_enabled`]
/// is false only the points where the domain touches itself ([`corners::touching`]).
pub fn added_corners(file: &SceneFile) -> Vec<DVec2> {
    let listed: Vec<DVec2> = file.fixed.iter().map(|&p| DVec2::from(p)).collect();
    // Where the domain touches itself the mesh needs a node: those corners always join.
    let found = if corners_enabled(file) {
        corners::find(&file.geometry, file.bbox)
    } else {
        corners::touching(&file.geometry, file.bbox)
    };
    found
        .into_iter()
        .filter(|c| listed.iter().all(|f| (*f - *c).length() > 0.01 * file.h0))
        .collect()
}

/// The drawing's and the corners' part of [`SceneFile::to_scene`]: the corners join the fixed
/// points; with a drawing the geometry's boundary tags carry its names and the local sizes
/// are blended into the size function.
pub(crate) fn finish_scene(file: &SceneFile, scene: &mut Scene) -> Result<(), SceneError> {
    scene.fixed.extend(added_corners(file));
    let invalid = |path: &str, e: String| SceneError::Invalid {
        path: path.to_owned(),
        message: e,
        position: None,
    };
    // A drawing's local sizes are size objects (`Near(at: Label(..))`) with its grade.
    let (mut locals, mut grade) = (Vec::new(), 0.0);
    if let Some(d) = &file.drawing {
        let geometry = d
            .geometry()
            .map_err(|e| invalid("drawing", e.to_string()))?;
        scene.geometry = Arc::new(geometry);
        locals = d
            .local_sizes()
            .map_err(|e| invalid("drawing", e.to_string()))?;
        grade = d.grade;
    }
    super::sizes::blend(file, scene, locals, grade)
}

impl SceneFile {
    /// A scene file meshing `drawing` with uniform size and reference length `h0`: the
    /// geometry and the bounding box are derived from the drawing, its corners are fixed.
    pub fn from_drawing(drawing: Drawing, h0: f64) -> Result<Self, SceneError> {
        let shape = drawing.to_shape().map_err(|e| {
            let (path, message, _) = drawing_problem(&drawing, &e);
            SceneError::Invalid {
                path,
                message,
                position: None,
            }
        })?;
        let bbox = drawing.bbox().map_err(|e| SceneError::Invalid {
            path: "drawing".into(),
            message: e.to_string(),
            position: None,
        })?;
        let mut f = SceneFile::new(shape, h0, bbox);
        f.drawing = Some(drawing);
        Ok(f)
    }

    /// Replaces the drawing and re-derives the geometry and the bounding box from it.
    pub fn set_drawing(&mut self, drawing: Drawing) -> Result<(), SceneError> {
        let h0 = self.h0;
        let f = SceneFile::from_drawing(drawing, h0)?;
        self.geometry = f.geometry;
        self.bbox = f.bbox;
        self.drawing = f.drawing;
        Ok(())
    }
}
