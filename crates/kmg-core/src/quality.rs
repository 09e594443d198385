//! Triangle quality `q = 2 r_in / r_out`, signed areas and their statistics.

use glam::DVec2;
use serde::{Deserialize, Serialize};

/// Signed area of the triangle `a, b, c` (positive when counter-clockwise).
#[inline]
pub fn signed_area(a: DVec2, b: DVec2, c: DVec2) -> f64 {
    0.5 * (b - a).perp_dot(c - a)
}

/// The quality `q = 2 r_in / r_out = (b+c-a)(c+a-b)(a+b-c) / (abc)` of the paper's (2.1):
/// 1 for an equilateral triangle, 0 for a degenerate one.
#[inline]
pub fn triangle_quality(p1: DVec2, p2: DVec2, p3: DVec2) -> f64 {
    let a = (p2 - p3).length();
    let b = (p3 - p1).length();
    let c = (p1 - p2).length();
    let abc = a * b * c;
    if abc <= 0.0 {
        return 0.0;
    }
    ((b + c - a) * (c + a - b) * (a + b - c) / abc).max(0.0)
}

/// Quality of every triangle of `triangles` over `points`.
pub fn qualities(points: &[DVec2], triangles: &[[u32; 3]]) -> Vec<f64> {
    triangles
        .iter()
        .map(|t| {
            triangle_quality(
                points[t[0] as usize],
                points[t[1] as usize],
                points[t[2] as usize],
            )
        })
        .collect()
}

/// Summary statistics of a set of triangle qualities.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct QualityStats {
    /// Smallest q (1 when there is no triangle).
    pub q_min: f64,
    /// Mean q (0 when there is no triangle).
    pub q_mean: f64,
    /// Index of the worst triangle, if any.
    pub worst: Option<usize>,
    /// Number of triangles.
    pub count: usize,
}

impl QualityStats {
    /// Statistics of `q` (summed in order, so the result is reproducible).
    pub fn of(q: &[f64]) -> Self {
        let mut q_min = 1.0;
        let mut worst = None;
        let mut sum = 0.0;
        for (i, &x) in q.iter().enumerate() {
            sum += x;
            if worst.is_none() || x < q_min {
                q_min = x;
                worst = Some(i);
            }
        }
        Self {
            q_min,
            q_mean: if q.is_empty() {
                0.0
            } else {
                sum / q.len() as f64
            },
            worst,
            count: q.len(),
        }
    }

    /// How many of `q` lie strictly below `threshold`.
    pub fn count_below(q: &[f64], threshold: f64) -> usize {
        q.iter().filter(|&&x| x < threshold).count()
    }
}

/// A histogram of q over `[0, 1]` with equal bins.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Histogram {
    /// Counts per bin; bin `i` covers `[i/n, (i+1)/n)`, the last one includes 1.
    pub counts: Vec<usize>,
}

impl Histogram {
    /// Bins `q` into `bins` equal bins of `[0, 1]` (at least one bin).
    pub fn new(q: &[f64], bins: usize) -> Self {
        let bins = bins.max(1);
        let mut counts = vec![0; bins];
        for &x in q {
            let i = ((x.clamp(0.0, 1.0) * bins as f64) as usize).min(bins - 1);
            counts[i] += 1;
        }
        Self { counts }
    }
    /// The lower edge of bin `i`.
    pub fn bin_start(&self, i: usize) -> f64 {
        i as f64 / self.counts.len() as f64
    }
    /// The width of a bin.
    pub fn bin_width(&self) -> f64 {
        1.0 / self.counts.len() as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quality_of_known_triangles() {
        let s3 = 3f64.sqrt();
        let eq = triangle_quality(DVec2::ZERO, DVec2::new(1.0, 0.0), DVec2::new(0.5, s3 / 2.0));
        assert!((eq - 1.0).abs() < 1e-14);
        // Right isosceles triangle: r_in = (2 - sqrt2)/2, r_out = sqrt2/2 for legs 1.
        let ri = (2.0 - 2f64.sqrt()) / 2.0;
        let ro = 2f64.sqrt() / 2.0;
        let q = triangle_quality(DVec2::ZERO, DVec2::new(1.0, 0.0), DVec2::new(0.0, 1.0));
        assert!((q - 2.0 * ri / ro).abs() < 1e-14);
        assert_eq!(
            triangle_quality(DVec2::ZERO, DVec2::X, DVec2::new(2.0, 0.0)),
            0.0
        );
        assert!(signed_area(DVec2::ZERO, DVec2::X, DVec2::Y) > 0.0);
        assert!(signed_area(DVec2::ZERO, DVec2::Y, DVec2::X) < 0.0);
    }

    #[test]
    fn histogram_and_stats() {
        let q = [0.05, 0.5, 0.55, 1.0, 0.99];
        let h = Histogram::new(&q, 10);
        assert_eq!(h.counts.iter().sum::<usize>(), 5);
        assert_eq!(h.counts[0], 1);
        assert_eq!(h.counts[5], 2);
        assert_eq!(h.counts[9], 2);
        let s = QualityStats::of(&q);
        assert_eq!(s.worst, Some(0));
        assert!((s.q_mean - 3.09 / 5.0).abs() < 1e-12);
        assert_eq!(QualityStats::count_below(&q, 0.5), 1);
    }
}
