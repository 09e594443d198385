//! A local size per primitive, blended into the scene's size function.
//!
//! A primitive with a local size `h` asks for the (relative) size `h` on its boundary,
//! growing away from it so that the edge length grows by `grade` times the distance:
//! `h_i(p) = h + grade · |d_i(p)| / h0`. The blended field is the smallest of the base size
//! function and every primitive's: `h(p) = min(base(p), min_i h_i(p))`.
//!
//! ```
//! use kmg_core::drawing::size::LocalSizes;
//! use kmg_core::{DVec2, Shape, size::SizeField};
//! let f = LocalSizes::new(None, vec![(Shape::circle([0.0, 0.0], 0.5), 0.25)], 0.3, 0.1);
//! assert_eq!(f.size(DVec2::new(0.5, 0.0)), 0.25);
//! assert!((f.size(DVec2::new(0.6, 0.0)) - (0.25 + 0.3)).abs() < 1e-12);
//! assert_eq!(f.size(DVec2::new(5.0, 0.0)), 1.0);
//! ```

use std::sync::Arc;

use glam::DVec2;

use crate::geometry::{Distance, Shape};
use crate::size::SizeField;

/// The base size function with every primitive's local size blended in.
pub struct LocalSizes {
    base: Option<Arc<dyn SizeField>>,
    locals: Vec<(Shape, f64)>,
    /// `grade / h0`.
    slope: f64,
}

impl LocalSizes {
    /// `base` (`None`: the uniform size 1) with the primitives `locals` (world-coordinate
    /// shapes and their sizes `h`), growing by `grade` (edge length per distance) for the
    /// reference length `h0`.
    pub fn new(
        base: Option<Arc<dyn SizeField>>,
        locals: Vec<(Shape, f64)>,
        grade: f64,
        h0: f64,
    ) -> Self {
        Self {
            base,
            locals,
            slope: grade / h0,
        }
    }
}

impl SizeField for LocalSizes {
    fn size(&self, p: DVec2) -> f64 {
        let base = self.base.as_ref().map_or(1.0, |b| b.size(p));
        self.locals.iter().fold(base, |h, (shape, hi)| {
            h.min(hi + self.slope * shape.distance(p).abs())
        })
    }
}
