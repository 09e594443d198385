//! The axis-aligned box of a domain ([`BBox`]): a leaf that depends on nothing in the crate, so
//! the modules that need only the box (the scene, the grids, the size function, the drawing)
//! do not depend on the geometry.

use glam::DVec2;
use serde::{Deserialize, Serialize};

/// An axis-aligned bounding box.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BBox {
    /// Lower-left corner.
    pub min: [f64; 2],
    /// Upper-right corner.
    pub max: [f64; 2],
}

impl BBox {
    /// A box from its corners.
    pub fn new(min: [f64; 2], max: [f64; 2]) -> Self {
        Self { min, max }
    }
    /// Width and height.
    pub fn size(&self) -> DVec2 {
        DVec2::new(self.max[0] - self.min[0], self.max[1] - self.min[1])
    }
    /// The length of the diagonal.
    pub fn diameter(&self) -> f64 {
        self.size().length()
    }
    /// Whether `p` lies inside or on the box.
    pub fn contains(&self, p: DVec2) -> bool {
        p.x >= self.min[0] && p.x <= self.max[0] && p.y >= self.min[1] && p.y <= self.max[1]
    }
}
