//! The size graded towards the domain's sharp corners ([`CornerSize`]: a strip in each wedge,
//! `h ≈ 1.2·θ·r`), computed without `powf` or `log2` so that it has the same bits on every
//! machine.

use std::sync::Arc;

use glam::DVec2;

use super::{SizeField, SizeFunction};

/// One corner's grading, in units of the graded scene's h0.
pub(crate) struct Grade {
    pub(crate) at: DVec2,
    /// `c·θ / fine`: the size's growth per unit distance from the corner.
    pub(crate) slope: f64,
    /// Inside this radius (the original h0) the size grows again towards the tip, so that
    /// the tip triangle's long legs are not split.
    pub(crate) r_f: f64,
    /// The exponent of that growth, `(r_f / r)^(bump_quarters / 4)`.
    pub(crate) bump_quarters: u32,
}

/// `z^(n/4)` by square roots and products (no `powf`: the same bits on every machine).
fn quarter_power(z: f64, n: u32) -> f64 {
    let whole = (0..n / 4).fold(1.0, |acc, _| acc * z);
    match n % 4 {
        0 => whole,
        1 => whole * z.sqrt().sqrt(),
        2 => whole * z.sqrt(),
        _ => whole * z.sqrt() * z.sqrt().sqrt(),
    }
}

/// `max(4, round(4·log2(x)) + 3)`, i.e. `log2(x) + 0.75` at least 1 in quarters, by
/// comparisons with powers of `2^(1/4)` (no `log2`: the same on every machine).
pub(crate) fn bump_quarters(x: f64) -> u32 {
    let q = 2f64.sqrt().sqrt();
    let mut y = x * q.sqrt(); // rounds to the nearest quarter
    let mut m = 0u32;
    while y >= q && m < 4096 {
        y /= q;
        m += 1;
    }
    (m + 3).max(4)
}

/// The scene's size (`base`, scaled so that its smallest value is the original h0) with
/// `min` of the graded sizes towards the sharp corners; relative to the graded h0.
pub(crate) struct CornerSize {
    /// The scene's size function, its h0 and the graded h0.
    pub(crate) ungraded: (SizeFunction, f64, f64),
    pub(crate) base: Option<Arc<dyn SizeField>>,
    pub(crate) far_scale: f64,
    pub(crate) grades: Vec<Grade>,
}

impl CornerSize {
    #[inline]
    fn graded(&self, p: DVec2, far: f64) -> f64 {
        self.grades.iter().fold(far, |h, g| {
            let r = (p - g.at).length();
            let s = if r >= g.r_f {
                g.slope * r
            } else {
                g.slope * g.r_f * quarter_power(g.r_f / r.max(1e-300), g.bump_quarters)
            };
            h.min(s)
        })
    }
}

impl SizeField for CornerSize {
    fn size(&self, p: DVec2) -> f64 {
        let far = self.base.as_ref().map_or(1.0, |f| f.size(p)) * self.far_scale;
        self.graded(p, far)
    }
    fn size_many(&self, ps: &[DVec2], out: &mut Vec<f64>) {
        match &self.base {
            Some(f) => f.size_many(ps, out),
            None => {
                out.clear();
                out.resize(ps.len(), 1.0);
            }
        }
        for (h, &p) in out.iter_mut().zip(ps) {
            *h = self.graded(p, *h * self.far_scale);
        }
    }
    fn sharp_corner_grading(&self) -> Option<(&SizeFunction, f64, f64)> {
        let (size, h0, fine) = &self.ungraded;
        Some((size, *h0, *fine))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_grading_exponent_is_powf_and_log2_in_quarters() {
        for x in [0.5f64, 0.79, 1.0, 1.3, 2.0, 4.77, 10.0, 57.3] {
            let want = (4.0 * (x.log2() + 0.75)).round().max(4.0);
            assert_eq!(bump_quarters(x) as f64, want, "{x}");
        }
        for z in [1.0f64, 1.5, 3.0, 1e3, 1e30] {
            for n in 0..30 {
                let want = z.powf(n as f64 / 4.0);
                let got = quarter_power(z, n);
                assert!(
                    (got / want - 1.0).abs() < 1e-13,
                    "{z}^({n}/4): {got} vs {want}"
                );
            }
        }
    }
}
