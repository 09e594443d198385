//! A static 2-d tree for nearest-point queries (the distance to the medial axis).

use glam::DVec2;

/// A balanced 2-d tree over a fixed set of points, stored implicitly in one array.
pub struct KdTree {
    /// Points in tree order: the median of each range sits in its middle.
    points: Vec<DVec2>,
    /// Original index of each point in `points`.
    index: Vec<u32>,
}

impl KdTree {
    /// Builds the tree in O(n log² n).
    pub fn new(points: &[DVec2]) -> Self {
        let mut items: Vec<(DVec2, u32)> = points
            .iter()
            .enumerate()
            .map(|(i, &p)| (p, i as u32))
            .collect();
        build(&mut items, 0);
        Self {
            points: items.iter().map(|x| x.0).collect(),
            index: items.iter().map(|x| x.1).collect(),
        }
    }

    /// Number of points.
    #[cfg(test)]
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// Whether the tree holds no point.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// The original index of the nearest point to `q` and its squared distance.
    pub fn nearest(&self, q: DVec2) -> Option<(u32, f64)> {
        if self.points.is_empty() {
            return None;
        }
        let mut best = (0usize, f64::INFINITY);
        self.search(q, 0, self.points.len(), 0, &mut best);
        Some((self.index[best.0], best.1))
    }

    fn search(&self, q: DVec2, lo: usize, hi: usize, axis: usize, best: &mut (usize, f64)) {
        if lo >= hi {
            return;
        }
        let mid = lo + (hi - lo) / 2;
        let p = self.points[mid];
        let d2 = (p - q).length_squared();
        if d2 < best.1 {
            *best = (mid, d2);
        }
        let diff = if axis == 0 { q.x - p.x } else { q.y - p.y };
        let (near, far) = if diff < 0.0 {
            ((lo, mid), (mid + 1, hi))
        } else {
            ((mid + 1, hi), (lo, mid))
        };
        self.search(q, near.0, near.1, 1 - axis, best);
        if diff * diff < best.1 {
            self.search(q, far.0, far.1, 1 - axis, best);
        }
    }
}

fn build(items: &mut [(DVec2, u32)], axis: usize) {
    if items.len() <= 1 {
        return;
    }
    let mid = items.len() / 2;
    let key = |a: &(DVec2, u32)| if axis == 0 { a.0.x } else { a.0.y };
    items.select_nth_unstable_by(mid, |a, b| key(a).total_cmp(&key(b)).then(a.1.cmp(&b.1)));
    let (left, right) = items.split_at_mut(mid);
    build(left, 1 - axis);
    build(&mut right[1..], 1 - axis);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_brute_force() {
        // A deterministic scatter of points.
        let pts: Vec<DVec2> = (0..997)
            .map(|i| {
                let t = i as f64;
                DVec2::new(
                    (t * 0.618_033_988_7).fract() * 3.0 - 1.0,
                    (t * 0.414_213_562_3).fract() * 2.0,
                )
            })
            .collect();
        let tree = KdTree::new(&pts);
        assert_eq!(tree.len(), pts.len());
        for k in 0..300 {
            let t = k as f64;
            let q = DVec2::new(
                (t * 0.754_877_666).fract() * 4.0 - 1.5,
                (t * 0.569_840_29).fract() * 3.0 - 0.5,
            );
            let (_, d2) = tree.nearest(q).unwrap();
            let brute = pts
                .iter()
                .map(|p| (*p - q).length_squared())
                .fold(f64::INFINITY, f64::min);
            assert_eq!(d2, brute);
        }
        assert!(KdTree::new(&[]).nearest(DVec2::ZERO).is_none());
    }
}
