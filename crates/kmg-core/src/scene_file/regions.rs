//! A scene file's regions, background, embedded curves and named points turned into the
//! mesher's [`Regions`]: chain nodes first among the fixed points, region sizes blended into
//! the size function, the largest region q_min kept.

use std::sync::Arc;

use glam::DVec2;

use super::{SceneError, SceneFile};
use crate::distance::Distance;
use crate::geometry::Shape;
use crate::mesh::DEFAULT_REGION;
use crate::mesher::Scene;
use crate::regions::Regions;
use crate::size::{SizeField, SizeFunction};

fn invalid(path: &str, message: String) -> SceneError {
    SceneError::Invalid {
        path: path.to_owned(),
        message,
        position: None,
    }
}

/// The scene's size with each region's own edge length: `min(h0 · base(p) / base_min, h_k)`
/// inside region k, over the mesher's h0 (the finest length asked for).
struct RegionSize {
    base: Option<Arc<dyn SizeField>>,
    base_min: f64,
    shapes: Vec<(Shape, Option<f64>)>,
    h0: f64,
    h0_mesher: f64,
}

impl RegionSize {
    /// The edge length at `p`.
    fn length(&self, p: DVec2) -> f64 {
        let base = self.h0
            * self
                .base
                .as_ref()
                .map_or(1.0, |b| b.size(p) / self.base_min);
        for (s, h) in &self.shapes {
            if s.distance(p) < 0.0 {
                return h.map_or(base, |h| base.min(h));
            }
        }
        base
    }
}

impl SizeField for RegionSize {
    fn size(&self, p: DVec2) -> f64 {
        self.length(p) / self.h0_mesher
    }
}

/// Compiles `file`'s regions and curves into `scene` (a no-op for a scene without them,
/// which keeps its bits).
pub(crate) fn finish_regions(file: &SceneFile, scene: &mut Scene) -> Result<(), SceneError> {
    let drawing = file.drawing.as_ref();
    let drawn = drawing.map_or(&[][..], |d| d.regions.as_slice());
    if file.regions.is_empty()
        && drawn.is_empty()
        && file.curves.is_empty()
        && file.points.is_empty()
    {
        return Ok(());
    }
    if !file.regions.is_empty() && !drawn.is_empty() {
        return Err(invalid(
            "regions",
            "regions are given both in the scene and in its drawing: keep one list".into(),
        ));
    }
    let background = file
        .background
        .clone()
        .or_else(|| drawing.and_then(|d| d.background.clone()))
        .unwrap_or_else(|| DEFAULT_REGION.to_owned());
    let mut list: Vec<(String, Shape, Option<f64>, Option<f64>)> = Vec::new();
    for (k, r) in file.regions.iter().chain(drawn).enumerate() {
        let path = format!(
            "regions/{}",
            if r.name.is_empty() {
                k.to_string()
            } else {
                r.name.clone()
            }
        );
        let shape = match (&r.shape, r.formula.trim().is_empty(), drawing) {
            (Some(s), true, _) => s.clone(),
            (None, false, Some(d)) => d
                .region_shape(&r.formula)
                .map_err(|e| invalid(&path, e.to_string()))?,
            (None, false, None) => {
                return Err(invalid(
                    &path,
                    "a formula needs a drawing (its labels); give a shape instead".into(),
                ));
            }
            (Some(_), false, _) => {
                return Err(invalid(&path, "give a shape or a formula, not both".into()));
            }
            (None, true, _) => {
                return Err(invalid(
                    &path,
                    "the region has neither a shape nor a formula".into(),
                ));
            }
        };
        shape.check().map_err(|e| invalid(&path, e.to_string()))?;
        if let Some(h) = r.h
            && !(h.is_finite() && h > 0.0)
        {
            return Err(invalid(&path, format!("h = {h} is not a positive length")));
        }
        if let Some(q) = r.q_min
            && !(q.is_finite() && (0.0..1.0).contains(&q))
        {
            return Err(invalid(&path, format!("q_min = {q} is not in [0, 1)")));
        }
        list.push((r.name.clone(), shape, r.h, r.q_min));
    }
    for (k, p) in file.points.iter().enumerate() {
        if p.name.is_empty() || !(p.at[0].is_finite() && p.at[1].is_finite()) {
            return Err(invalid(
                &format!("points/{k}"),
                "a point needs a name and finite coordinates".into(),
            ));
        }
    }
    // The size: the scene's, with the regions' own lengths.
    let h0 = scene.h0;
    let bb = scene.bbox;
    let base: Option<Arc<dyn SizeField>> = match &scene.size {
        SizeFunction::Uniform => None,
        SizeFunction::Custom(f) => Some(f.clone()),
        SizeFunction::Geometric { .. } => {
            if list.iter().any(|r| r.2.is_some()) {
                return Err(invalid(
                    "regions",
                    "a region's h cannot be combined with the geometry-based size".into(),
                ));
            }
            None
        }
    };
    // The base size's smallest value in the domain (a 64 × 64 sample), which the mesher's
    // edges at h0 correspond to.
    let base_min = match &base {
        None => 1.0,
        Some(f) => {
            let (w, hgt) = (bb.max[0] - bb.min[0], bb.max[1] - bb.min[1]);
            let mut m = f64::INFINITY;
            for j in 0..64 {
                for i in 0..64 {
                    let p = DVec2::new(
                        bb.min[0] + w * (i as f64 + 0.5) / 64.0,
                        bb.min[1] + hgt * (j as f64 + 0.5) / 64.0,
                    );
                    if scene.geometry.distance(p) < 0.0 {
                        m = m.min(f.size(p));
                    }
                }
            }
            if m.is_finite() && m > 0.0 { m } else { 1.0 }
        }
    };
    let h0_mesher = list.iter().filter_map(|r| r.2).fold(h0, f64::min);
    let field = RegionSize {
        base: base.clone(),
        base_min,
        shapes: list.iter().map(|r| (r.1.clone(), r.2)).collect(),
        h0,
        h0_mesher,
    };
    let spacing = |p: DVec2| field.length(p);
    let regions = Regions::compile(
        &*scene.geometry,
        bb,
        &list,
        &file.curves,
        &background,
        &spacing,
    )
    .map_err(|e| invalid(&e.path, e.message))?;
    if list.iter().any(|r| r.2.is_some()) {
        scene.size = SizeFunction::Custom(Arc::new(field));
        scene.h0 = h0_mesher;
    }
    if let Some(q) = list.iter().filter_map(|r| r.3).reduce(f64::max) {
        scene.params.q_min = scene.params.q_min.max(q);
    }
    // The chain nodes first; the other fixed points after them, unless on a chain node.
    let near = 0.01 * scene.h0;
    let mut fixed = regions.points.clone();
    for &f in &scene.fixed {
        if !regions.points.iter().any(|&c| (c - f).length() <= near) {
            fixed.push(f);
        }
    }
    for p in &file.points {
        let q = DVec2::new(p.at[0], p.at[1]);
        if !fixed.iter().any(|&c| (c - q).length() <= near) {
            fixed.push(q);
        }
    }
    scene.fixed = fixed;
    scene.regions = Some(Arc::new(regions));
    Ok(())
}
