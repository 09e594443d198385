//! What the person chose in the left panel ([`Settings`]) on top of the scene they opened.

use kmg_core::{BBox, Expression, ForceLaw, Scene, SceneFile, Shape, SizeSpec};

use super::error::SessionError;

/// Which size function the mesher uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SizeChoice {
    /// The example's own size function, as in the paper.
    Example,
    /// Uniform size, `h = 1`.
    Uniform,
    /// The geometry-based size function of Section 7 with the settings' α.
    Geometric,
}

impl SizeChoice {
    /// A short label for the UI.
    pub fn label(self) -> &'static str {
        match self {
            SizeChoice::Example => "the scene's own",
            SizeChoice::Uniform => "uniform",
            SizeChoice::Geometric => "geometry-based (α)",
        }
    }
}

/// What the person chose in the left panel, on top of the scene they opened.
#[derive(Clone, Debug, PartialEq)]
pub struct Settings {
    /// The scene's name: an example of [`kmg_core::examples::EXAMPLES`] or a scene file's stem.
    pub example: String,
    /// The scene as opened (an example's [`SceneFile::from_example`] or a file read by
    /// [`kmg_core::scene_file::load`]); its fixed points follow the edits.
    pub file: SceneFile,
    /// The reference edge length.
    pub h0: f64,
    /// The size function.
    pub size: SizeChoice,
    /// α of the geometry-based size function.
    pub alpha: f64,
    /// The prescribed minimum quality.
    pub q_min: f64,
    /// The force law.
    pub force: ForceLaw,
    /// Seed of the rejection step.
    pub seed: u64,
    /// A typed distance function `d(x, y)` that replaces the scene's geometry.
    pub distance: Option<Expression>,
    /// A typed size function `h(x, y)` that replaces the size function.
    pub size_expr: Option<Expression>,
    /// A bounding box that replaces the scene's (found for a typed domain, or typed).
    pub bbox: Option<BBox>,
    /// Whether the fixed points are kept when a new typed domain replaces the scene's.
    pub keep_fixed: bool,
}

impl Settings {
    /// The paper's settings for the named example; `None` for an unknown name.
    pub fn for_example(name: &str) -> Option<Self> {
        SceneFile::from_example(name).map(|f| Self {
            // The paper's size function, whatever kind it is.
            size: SizeChoice::Example,
            ..Self::from_file(name, f)
        })
    }

    /// Settings that reproduce a scene file exactly ([`Settings::scene_file`] gives it back);
    /// a scene with typed functions shows them in the typed fields.
    pub fn from_file(name: &str, file: SceneFile) -> Self {
        let alpha = match file.size {
            SizeSpec::Geometric { alpha } => alpha,
            _ => 0.4,
        };
        let distance = match &file.geometry {
            Shape::Expr(e) => Some(e.clone()),
            _ => None,
        };
        let size_expr = match &file.size {
            SizeSpec::Expr(e) => Some(e.clone()),
            _ => None,
        };
        // The panel shows the file's own size choice.
        let size = match file.size {
            SizeSpec::Uniform => SizeChoice::Uniform,
            SizeSpec::Geometric { .. } => SizeChoice::Geometric,
            _ => SizeChoice::Example,
        };
        Self {
            example: name.to_owned(),
            h0: file.h0,
            size,
            alpha,
            q_min: file.params.q_min,
            force: file.params.force,
            seed: file.params.seed,
            distance,
            size_expr,
            bbox: None,
            keep_fixed: false,
            file,
        }
    }

    /// The bounding box in use.
    pub fn bbox(&self) -> BBox {
        self.bbox.unwrap_or(self.file.bbox)
    }

    /// The geometry in use (the typed d or the scene's tree).
    pub fn geometry(&self) -> Shape {
        match &self.distance {
            Some(d) => Shape::Expr(d.clone()),
            None => self.file.geometry.clone(),
        }
    }

    /// The scene file these settings describe (what Save writes).
    pub fn scene_file(&self) -> SceneFile {
        let mut f = self.file.clone();
        f.h0 = self.h0;
        f.bbox = self.bbox();
        if let Some(d) = &self.distance {
            f.geometry = Shape::Expr(d.clone());
        }
        f.size = if let Some(h) = &self.size_expr {
            SizeSpec::Expr(h.clone())
        } else {
            match self.size {
                SizeChoice::Example => match &self.file.size {
                    SizeSpec::Geometric { .. } => SizeSpec::Geometric { alpha: self.alpha },
                    other => other.clone(),
                },
                SizeChoice::Uniform => SizeSpec::Uniform,
                SizeChoice::Geometric => SizeSpec::Geometric { alpha: self.alpha },
            }
        };
        f.params.q_min = self.q_min;
        f.params.force = self.force;
        f.params.seed = self.seed;
        f
    }

    /// The scene these settings describe.
    pub fn scene(&self) -> Result<Scene, SessionError> {
        let h0 = self.h0;
        if !(h0.is_finite() && h0 > 0.0) {
            return Err(SessionError::BadValue {
                name: "h0",
                value: h0,
                why: "must be a positive number",
            });
        }
        let file = self.scene_file();
        let size = file.bbox.size();
        let estimate = (size.x / h0 + 1.0) * (size.y / (h0 * 0.75f64.sqrt()) + 1.0);
        if estimate > MAX_STUDIO_GRID as f64 {
            return Err(SessionError::TooFine {
                h0,
                estimate,
                limit: MAX_STUDIO_GRID,
            });
        }
        Ok(file.to_scene()?)
    }

    /// Whether the scene is a drawing (and no typed d replaces it).
    pub fn is_drawing(&self) -> bool {
        self.file.drawing.is_some() && self.distance.is_none()
    }

    /// Whether the domain is a drawing without a primitive (nothing to mesh).
    pub fn is_empty_drawing(&self) -> bool {
        self.is_drawing()
            && self
                .file
                .drawing
                .as_ref()
                .is_some_and(|d| d.primitives.is_empty())
    }

    /// Whether the domain is a drawing with local sizes on some primitive (the "uniform"
    /// size is then graded by them).
    pub fn has_local_sizes(&self) -> bool {
        self.is_drawing()
            && self
                .file
                .drawing
                .as_ref()
                .is_some_and(|d| d.primitives.iter().any(|p| p.h.is_some()))
    }

    /// Whether the size function in use is geometry-based (so α applies).
    pub fn is_geometric(&self) -> bool {
        matches!(self.scene_file().size, SizeSpec::Geometric { .. })
    }
}

/// The h0 proposed for a new drawing or an import whose box is `w` × `h`: a tenth of the
/// smaller side, at least a fortieth of the larger (a few hundred nodes at most for a thin
/// strip, about 230 for a 2 × 1 plate).
pub fn proposed_h0(w: f64, h: f64) -> f64 {
    (w.min(h) / 10.0).max(w.max(h) / 40.0)
}

/// The most Step-0 grid points the studio accepts (larger h0 keep the window responsive).
pub const MAX_STUDIO_GRID: u64 = 4_000_000;
