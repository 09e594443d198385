//! The size function as the mesher evaluates it ([`Size`]): compiled once for the domain, its
//! box and h0, shared by the levels of the multilevel schedule.

use std::sync::Arc;

use glam::DVec2;

use super::{GeometricSize, SizeEval, SizeField, SizeFunction};
use crate::bbox::BBox;
use crate::distance::Distance;
use crate::error::MeshError;

/// The compiled size function. Cloning shares the compiled field: under
/// `Schedule::Multilevel` every level uses the finest level's (the coarse levels' sizes are
/// the same relative field at their own h0).
#[derive(Clone)]
pub(crate) enum Size {
    Uniform,
    /// The compiled geometry-based field and the α it is evaluated with (a live α edit
    /// changes this α only, the shared field stays).
    Geometric(Arc<GeometricSize>, f64),
    /// A size field and the power of two it is multiplied by (1 unless its values lie
    /// beyond 2^±100, where `1/h²` would over- or underflow: sizes are relative).
    Custom(Arc<dyn SizeField>, f64),
}

impl Size {
    /// The size function of a scene compiled for `geometry`, its box and `h0` (the
    /// geometry-based one builds its medial axis here); `Custom` starts unscaled.
    pub(crate) fn compile(
        size: &SizeFunction,
        geometry: &Arc<dyn Distance>,
        bb: BBox,
        h0: f64,
        ma_threshold: f64,
        size_eval: SizeEval,
        fixed: &[DVec2],
    ) -> Result<Size, MeshError> {
        Ok(match size {
            SizeFunction::Uniform => Size::Uniform,
            SizeFunction::Geometric { alpha } => {
                if !(alpha.is_finite() && *alpha > 0.0) {
                    return Err(MeshError::BadParameter {
                        name: "alpha",
                        value: *alpha,
                        why: "must be > 0",
                    });
                }
                Size::Geometric(
                    Arc::new(GeometricSize::new(
                        geometry.clone(),
                        bb,
                        h0,
                        *alpha,
                        ma_threshold,
                        fixed,
                        size_eval,
                    )?),
                    *alpha,
                )
            }
            SizeFunction::Custom(f) => Size::Custom(f.clone(), 1.0),
        })
    }

    /// The size at every point of `ps` into `out`: bit for bit [`Size::at`] point by point,
    /// typed size expressions evaluated a batch at a time.
    pub(crate) fn at_many(&self, ps: &[DVec2], out: &mut Vec<f64>) {
        match self {
            Size::Uniform => {
                out.clear();
                out.resize(ps.len(), 1.0);
            }
            Size::Geometric(g, alpha) => {
                out.clear();
                out.extend(ps.iter().map(|&p| g.size_at_alpha(p, *alpha)));
            }
            Size::Custom(f, scale) => {
                f.size_many(ps, out);
                for h in out.iter_mut() {
                    *h *= scale;
                }
            }
        }
    }

    #[inline]
    pub(crate) fn at(&self, p: DVec2) -> f64 {
        match self {
            Size::Uniform => 1.0,
            Size::Geometric(g, alpha) => g.size_at_alpha(p, *alpha),
            Size::Custom(f, scale) => f.size(p) * scale,
        }
    }
}
