//! The scene file's size objects (`sizes:`, `grade:`): checked, compiled into the scene's size
//! function with the drawing's local sizes ([`crate::size::SizeObjects`]), and the warnings
//! for an object that has no effect ([`SceneFile::size_warnings`]).
//!
//! A `Part` or `Label` name that does not exist is an error, not a warning: it is a mistake in
//! the file (a typo, a renamed part), and meshing without the size asked would hide it.

use std::sync::Arc;

use glam::DVec2;

use super::check::Problem;
use super::{SceneError, SceneFile, SizeSpec};
use crate::distance::Distance;
use crate::expr::ExprKind;
use crate::geometry::Shape;
use crate::mesher::Scene;
use crate::size::estimate::grid_bytes;
use crate::size::objects::{Item, find_part};
use crate::size::{
    ExprSize, GeometricSize, SizeField, SizeFunction, SizeObject, SizeObjects, SizeWarning, Target,
};

/// The `grade` of a scene file that leaves it out (the drawing's default too).
pub const DEFAULT_GRADE: f64 = 0.3;

/// Samples per side of the grid a size expression's smallest value is looked for on.
const EXPR_SAMPLES: usize = 64;

impl SceneFile {
    /// The grade of the size objects (`grade`, or [`DEFAULT_GRADE`]).
    pub fn size_grade(&self) -> f64 {
        self.grade.unwrap_or(DEFAULT_GRADE)
    }

    pub(super) fn check_sizes(&self) -> Result<(), Problem> {
        let field = |path: &str, message: String| {
            let f = path.split('/').next().unwrap_or(path);
            Problem::new(path, message, Some((format!("{f}:"), 1)))
        };
        if let Some(g) = self.grade
            && !(g.is_finite() && g >= 0.0)
        {
            return Err(field(
                "grade",
                format!(
                    "grade must be a finite number >= 0 (edge length per unit distance), got {g}"
                ),
            ));
        }
        for (i, o) in self.sizes.iter().enumerate() {
            let path = format!("sizes/{i}");
            if let Some(h) = o.h()
                && !(h.is_finite() && h > 0.0)
            {
                return Err(field(
                    &path,
                    format!("size object {i}: h must be a positive finite edge length, got {h}"),
                ));
            }
            match o {
                SizeObject::Near { at, .. } => {
                    self.target_shape(at).map_err(|m| field(&path, m))?;
                }
                SizeObject::Box { min, max, .. } => {
                    if !(min.iter().chain(max).all(|x| x.is_finite())
                        && min[0] < max[0]
                        && min[1] < max[1])
                    {
                        return Err(field(
                            &path,
                            format!(
                                "size object {i}: a Box needs finite min < max, got min {min:?} max {max:?}"
                            ),
                        ));
                    }
                }
                SizeObject::Expr(e) => {
                    if e.kind() != ExprKind::Size {
                        return Err(field(
                            &path,
                            format!(
                                "size object {i}: the expression was compiled as a distance function"
                            ),
                        ));
                    }
                    if let (_, Some((p, v))) = self.expr_minimum(e) {
                        return Err(field(
                            &path,
                            format!(
                                "size object {i}: the expression gives {v} at ({}, {}) inside the domain; an edge length must be positive and finite",
                                p.x, p.y
                            ),
                        ));
                    }
                }
            }
        }
        Ok(())
    }

    /// The world shape a `Part` or `Label` target measures its distance to (`None` for a
    /// point); an error message naming the missing name and the names there are.
    fn target_shape(&self, at: &Target) -> Result<Option<Shape>, String> {
        match at {
            Target::Point(p) => {
                if p.iter().all(|x| x.is_finite()) {
                    Ok(None)
                } else {
                    Err(format!("a Near point must be finite, got {p:?}"))
                }
            }
            Target::Part(name) => find_part(&self.geometry, name).map(Some).ok_or_else(|| {
                let mut names = Vec::new();
                named_parts(&self.geometry, &mut names);
                format!(
                    "no part of the geometry is named \"{name}\" (named parts: {})",
                    if names.is_empty() {
                        "none".to_owned()
                    } else {
                        names.join(", ")
                    }
                )
            }),
            Target::Label(label) => {
                let Some(d) = &self.drawing else {
                    return Err(format!(
                        "Label(\"{label}\") needs a drawing; this scene has none (use Part for a named part of the geometry)"
                    ));
                };
                d.primitive(label)
                    .map(|p| Some(p.to_shape()))
                    .ok_or_else(|| {
                        format!(
                            "the drawing has no primitive labelled \"{label}\" (labels: {})",
                            d.labels().join(", ")
                        )
                    })
            }
        }
    }

    /// A size expression's smallest value at the sample points inside the domain, and the
    /// first point where it is not positive and finite.
    fn expr_minimum(&self, e: &crate::expr::Expression) -> (f64, Option<(DVec2, f64)>) {
        let bb = self.bbox;
        let s = bb.size();
        let mut ps = Vec::with_capacity(EXPR_SAMPLES * EXPR_SAMPLES);
        for j in 0..EXPR_SAMPLES {
            for i in 0..EXPR_SAMPLES {
                let t = DVec2::new(
                    (i as f64 + 0.5) / EXPR_SAMPLES as f64,
                    (j as f64 + 0.5) / EXPR_SAMPLES as f64,
                );
                ps.push(DVec2::new(bb.min[0], bb.min[1]) + t * s);
            }
        }
        let g: &dyn Distance = &self.geometry;
        let mut d = Vec::new();
        g.distance_many(&ps, &mut d);
        let inside: Vec<DVec2> = ps
            .iter()
            .zip(&d)
            .filter(|(_, d)| **d < 0.0)
            .map(|(p, _)| *p)
            .collect();
        let mut v = Vec::new();
        e.eval_many(&inside, &mut v, Some(g));
        let mut lo = f64::INFINITY;
        for (p, &h) in inside.iter().zip(&v) {
            if !(h.is_finite() && h > 0.0) {
                return (lo, Some((*p, h)));
            }
            lo = lo.min(h);
        }
        (lo, None)
    }

    /// The warnings for the size objects that have no effect, or less than asked
    /// ([`SizeWarning`]): an edge length not below h0, a target outside the domain, an edge
    /// length whose start grid the memory limit refuses. The file must check
    /// ([`SceneFile::check`]).
    pub fn size_warnings(&self) -> Result<Vec<SizeWarning>, SceneError> {
        self.check()?;
        let mut out = Vec::new();
        let grade = self.size_grade();
        let g: &dyn Distance = &self.geometry;
        let limit = crate::limits::memory_limit().map(|(l, _)| l);
        for (index, o) in self.sizes.iter().enumerate() {
            let Some(h) = o.h() else { continue };
            if h >= self.h0 {
                out.push(SizeWarning::AboveH0 {
                    index,
                    h,
                    h0: self.h0,
                });
                continue;
            }
            let outside = match o {
                SizeObject::Near {
                    at: Target::Point(p),
                    ..
                } => g.distance(DVec2::new(p[0], p[1])),
                SizeObject::Box { min, max, .. } => box_outside(g, *min, *max),
                _ => 0.0,
            };
            if outside > 0.0 {
                let reach = h + grade * outside;
                out.push(SizeWarning::OutsideDomain {
                    index,
                    distance: outside,
                    reach,
                    effect: reach < self.h0,
                });
                if reach >= self.h0 {
                    continue;
                }
            }
            if let Some(limit) = limit {
                let needed = grid_bytes(self.bbox, h);
                if needed > limit as f64 {
                    out.push(SizeWarning::BelowMemory {
                        index,
                        h,
                        h_allowed: h * (needed / limit as f64).sqrt(),
                        needed,
                        limit,
                    });
                }
            }
        }
        Ok(out)
    }
}

/// How far outside the domain a box lies: 0 when a sample of it (a 17 × 17 grid) is inside,
/// else the smallest distance at the samples.
fn box_outside(g: &dyn Distance, min: [f64; 2], max: [f64; 2]) -> f64 {
    const K: usize = 17;
    let mut ps = Vec::with_capacity(K * K);
    for j in 0..K {
        for i in 0..K {
            let t = DVec2::new(i as f64, j as f64) / (K - 1) as f64;
            ps.push(DVec2::new(
                min[0] + t.x * (max[0] - min[0]),
                min[1] + t.y * (max[1] - min[1]),
            ));
        }
    }
    let mut d = Vec::new();
    g.distance_many(&ps, &mut d);
    d.iter().copied().fold(f64::INFINITY, f64::min).max(0.0)
}

fn named_parts(s: &Shape, out: &mut Vec<String>) {
    if let Shape::Named { name, .. } = s
        && !out.contains(name)
    {
        out.push(name.clone());
    }
    match s {
        Shape::Named { shape, .. }
        | Shape::Translate { shape, .. }
        | Shape::Rotate { shape, .. }
        | Shape::Scale { shape, .. } => named_parts(shape, out),
        Shape::Union(c) | Shape::Intersection(c) => c.iter().for_each(|c| named_parts(c, out)),
        Shape::Difference(a, b) => {
            named_parts(a, out);
            named_parts(b, out);
        }
        _ => {}
    }
}

/// The size part of [`SceneFile::to_scene`]: the drawing's local sizes `locals` (at the
/// drawing's `drawing_grade`) and the file's size objects compiled over the scene's size;
/// the scene's h0 becomes the finest length asked inside the domain. Nothing changes when
/// there are neither (the same bits as before size objects).
pub(super) fn blend(
    file: &SceneFile,
    scene: &mut Scene,
    locals: Vec<(Shape, f64)>,
    drawing_grade: f64,
) -> Result<(), SceneError> {
    if locals.is_empty() && file.sizes.is_empty() {
        return Ok(());
    }
    let invalid = |path: &str, e: String| SceneError::Invalid {
        path: path.to_owned(),
        message: e,
        position: None,
    };
    let base: Option<Arc<dyn SizeField>> = match (&scene.size, &file.size) {
        (SizeFunction::Uniform, _) => None,
        (SizeFunction::Custom(f), _) => Some(f.clone()),
        (SizeFunction::Geometric { alpha }, SizeSpec::Geometric { .. }) => Some(Arc::new(
            GeometricSize::new(
                scene.geometry.clone(),
                scene.bbox,
                scene.h0,
                *alpha,
                scene.params.ma_threshold,
                &scene.fixed,
                scene.params.size_eval,
            )
            .map_err(|e| invalid("size", e.to_string()))?,
        )),
        (SizeFunction::Geometric { .. }, _) => None,
    };
    let h0 = scene.h0;
    if file.sizes.is_empty() {
        // A drawing's local sizes alone: exactly the field they always gave.
        let field = SizeObjects::new(base, locals, drawing_grade, h0);
        scene.h0 = field.mesher_h0();
        scene.size = SizeFunction::Custom(Arc::new(field));
        return Ok(());
    }
    let mut h0_mesher = locals.iter().fold(h0, |m, (_, h)| m.min(*h));
    let mut items: Vec<Item> = locals
        .into_iter()
        .map(|(shape, h)| Item::Outline {
            shape: Arc::new(shape),
            h,
            grade: drawing_grade,
        })
        .collect();
    let grade = file.size_grade();
    let g = scene.geometry.clone();
    for (i, o) in file.sizes.iter().enumerate() {
        let path = format!("sizes/{i}");
        let (item, lowest) = match o {
            SizeObject::Near {
                at: Target::Point(p),
                h,
            } => {
                let at = DVec2::new(p[0], p[1]);
                let out = g.distance(at).max(0.0);
                (Item::Point { at, h: *h, grade }, h + grade * out)
            }
            SizeObject::Near { at, h } => {
                match file.target_shape(at).map_err(|m| invalid(&path, m))? {
                    // A point (handled above).
                    None => continue,
                    Some(shape) => {
                        let shape: Arc<dyn Distance> = Arc::new(shape);
                        let shape = shape.accelerated().unwrap_or(shape);
                        (
                            Item::Outline {
                                shape,
                                h: *h,
                                grade,
                            },
                            *h,
                        )
                    }
                }
            }
            SizeObject::Box { min, max, h } => (
                Item::Box {
                    min: DVec2::new(min[0], min[1]),
                    max: DVec2::new(max[0], max[1]),
                    h: *h,
                    grade,
                },
                h + grade * box_outside(&*g, *min, *max),
            ),
            SizeObject::Expr(e) => (
                Item::Expr(ExprSize::new(e.clone(), g.clone())),
                file.expr_minimum(e).0,
            ),
        };
        h0_mesher = h0_mesher.min(lowest);
        items.push(item);
    }
    let field = SizeObjects::from_items(base, items, h0, h0_mesher);
    scene.h0 = h0_mesher;
    scene.size = SizeFunction::Custom(Arc::new(field));
    Ok(())
}
