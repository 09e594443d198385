//! A local size per primitive, blended into the scene's size function.
//!
//! A primitive with a local size `h` asks for edges of length `h` on its boundary, growing
//! away from it by `grade` times the distance: `L_i(p) = h + grade · |d_i(p)|`. Elsewhere
//! the edge length is the scene's, `h0 · base(p)`. The blended edge length is the smallest,
//! `L(p) = min(h0 · base(p), min_i L_i(p))`, and the field handed to the mesher is
//! `L(p) / h0'` with the mesher's `h0' = min(h0, min_i h)`, the finest length asked for
//! (the mesher starts from a grid of spacing `h0'`). Lengths are exact for a uniform base
//! size (`base = 1`); for other bases they are relative to the base in the same way `h0` is.
//!
//! ```
//! use kmg_core::size::LocalSizes;
//! use kmg_core::{DVec2, Shape, size::SizeField};
//! // Edges of 0.025 on the circle, 0.1 far away: the mesher's h0 becomes 0.025.
//! let f = LocalSizes::new(None, vec![(Shape::circle([0.0, 0.0], 0.5), 0.025)], 0.3, 0.1);
//! assert_eq!(f.mesher_h0(), 0.025);
//! assert_eq!(f.size(DVec2::new(0.5, 0.0)), 1.0);
//! assert!((f.size(DVec2::new(0.6, 0.0)) - (0.025 + 0.3 * 0.1) / 0.025).abs() < 1e-12);
//! assert_eq!(f.size(DVec2::new(5.0, 0.0)), 4.0);
//! ```

use std::sync::Arc;

use glam::DVec2;

use super::SizeField;
use crate::distance::Distance;
use crate::geometry::Shape;

/// The base size function with every primitive's local size blended in.
pub struct LocalSizes {
    base: Option<Arc<dyn SizeField>>,
    locals: Vec<(Shape, f64)>,
    grade: f64,
    /// The scene's h0.
    h0: f64,
    /// The mesher's h0: the finest length asked for.
    h0_mesher: f64,
}

impl LocalSizes {
    /// `base` (`None`: the uniform size 1) for the scene's `h0`, with the primitives `locals`
    /// (world-coordinate shapes and their edge lengths `h`), growing by `grade` (edge length
    /// per distance).
    pub fn new(
        base: Option<Arc<dyn SizeField>>,
        locals: Vec<(Shape, f64)>,
        grade: f64,
        h0: f64,
    ) -> Self {
        let h0_mesher = locals.iter().fold(h0, |m, (_, h)| m.min(*h));
        Self {
            base,
            locals,
            grade,
            h0,
            h0_mesher,
        }
    }

    /// The h0 the mesher must use with this field: `min(h0, min_i h_i)`.
    pub fn mesher_h0(&self) -> f64 {
        self.h0_mesher
    }
}

impl SizeField for LocalSizes {
    fn size(&self, p: DVec2) -> f64 {
        let base = self.h0 * self.base.as_ref().map_or(1.0, |b| b.size(p));
        let length = self.locals.iter().fold(base, |l, (shape, hi)| {
            l.min(hi + self.grade * shape.distance(p).abs())
        });
        length / self.h0_mesher
    }
    /// The base asked in one batch (a callable is called once): the same bits as
    /// [`LocalSizes::size`] point by point.
    fn size_many(&self, ps: &[DVec2], out: &mut Vec<f64>) {
        match &self.base {
            Some(b) => b.size_many(ps, out),
            None => {
                out.clear();
                out.resize(ps.len(), 1.0);
            }
        }
        for (h, &p) in out.iter_mut().zip(ps) {
            let base = self.h0 * *h;
            let length = self.locals.iter().fold(base, |l, (shape, hi)| {
                l.min(hi + self.grade * shape.distance(p).abs())
            });
            *h = length / self.h0_mesher;
        }
    }
}
