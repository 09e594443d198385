//! The size refined near the domain's features smaller than h0 ([`FeatureSize`]), which
//! Step 0 meshes instead of losing them.

use std::sync::Arc;

use glam::DVec2;

use super::SizeField;

/// The size refined near features smaller than h0: `1` (edges of `fine`) at each
/// feature, growing by 30 % of an edge per edge away from it, up to `coarse` (the h0 asked
/// for, over `fine`).
/// A custom size function (`base`, smallest value `base_min`) is scaled the same way.
pub(crate) struct FeatureSize {
    pub(crate) coarse: f64,
    pub(crate) fine: f64,
    pub(crate) features: Vec<(DVec2, f64)>,
    pub(crate) base: Option<Arc<dyn SizeField>>,
    pub(crate) base_min: f64,
}

impl SizeField for FeatureSize {
    fn size(&self, p: DVec2) -> f64 {
        let far = match &self.base {
            None => self.coarse,
            Some(f) => f.size(p) / self.base_min * self.coarse,
        };
        self.features
            .iter()
            .map(|&(c, r)| 1.0 + 0.3 * ((p - c).length() - r).max(0.0) / self.fine)
            .fold(far, f64::min)
    }
    /// The base asked in one batch (a callable is called once): the same bits as
    /// [`FeatureSize::size`] point by point.
    fn size_many(&self, ps: &[DVec2], out: &mut Vec<f64>) {
        match &self.base {
            Some(f) => {
                f.size_many(ps, out);
                for h in out.iter_mut() {
                    *h = *h / self.base_min * self.coarse;
                }
            }
            None => {
                out.clear();
                out.resize(ps.len(), self.coarse);
            }
        }
        for (h, &p) in out.iter_mut().zip(ps) {
            *h = self
                .features
                .iter()
                .map(|&(c, r)| 1.0 + 0.3 * ((p - c).length() - r).max(0.0) / self.fine)
                .fold(*h, f64::min);
        }
    }
}
