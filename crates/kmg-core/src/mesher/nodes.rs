//! The nodes of the mesh being smoothed: positions (the fixed points first), each node's
//! [`Role`] in the current triangulation, frozen flags and the total force of the last step.

use glam::DVec2;

/// A node's place in the current triangulation (set by each full rebuild).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub(crate) enum Role {
    /// In no triangle (a new node, or one the rebuild left out).
    #[default]
    Unused,
    /// In a triangle, on no boundary edge.
    Interior,
    /// On a boundary edge: projected onto the boundary in Step 3.
    Boundary,
}

/// Node positions and per-node state, all of the same length.
#[derive(Clone, Debug, Default)]
pub(crate) struct Nodes {
    /// Positions; the first `n_fixed` are the fixed points, in order.
    pub p: Vec<DVec2>,
    /// How many of the first nodes are fixed points.
    pub n_fixed: usize,
    /// Positions at the last retriangulation (infinite for a node added since).
    pub p_tri: Vec<DVec2>,
    /// Each node's role in the current triangulation.
    pub role: Vec<Role>,
    /// Nodes frozen by the `m·N` rule (they no longer move).
    pub frozen: Vec<bool>,
    /// The total force of the last step.
    pub force: Vec<DVec2>,
}

impl Nodes {
    /// The nodes `p`, of which the first `n_fixed` are fixed, none triangulated yet.
    pub fn new(p: Vec<DVec2>, n_fixed: usize) -> Self {
        let n = p.len();
        Self {
            p,
            n_fixed,
            p_tri: vec![DVec2::splat(f64::INFINITY); n],
            role: vec![Role::Unused; n],
            frozen: vec![false; n],
            force: vec![DVec2::ZERO; n],
        }
    }

    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.p.len()
    }

    /// Appends a free node at `q` (in no triangle yet).
    pub fn push_free(&mut self, q: DVec2) {
        self.p.push(q);
        self.p_tri.push(DVec2::splat(f64::INFINITY));
        self.role.push(Role::Unused);
        self.frozen.push(false);
        self.force.push(DVec2::ZERO);
    }

    /// Reorders the nodes: new node `k` is old node `order[k]`, or `new_point` where
    /// `order[k]` is `u32::MAX`. Forces and frozen flags are reset. Returns the map from old
    /// index to new (`u32::MAX` for a dropped node).
    pub fn reorder(&mut self, order: &[u32], new_point: Option<DVec2>) -> Vec<u32> {
        let old_n = self.p.len();
        let mut map = vec![u32::MAX; old_n];
        for (k, &o) in order.iter().enumerate() {
            if o != u32::MAX {
                map[o as usize] = k as u32;
            }
        }
        let pick = |v: &Vec<DVec2>, fill: DVec2| {
            order
                .iter()
                .map(|&o| if o == u32::MAX { fill } else { v[o as usize] })
                .collect()
        };
        let np = new_point.unwrap_or(DVec2::ZERO);
        self.p = pick(&self.p, np);
        self.p_tri = pick(&self.p_tri, DVec2::splat(f64::INFINITY));
        self.force = vec![DVec2::ZERO; order.len()];
        self.frozen = vec![false; order.len()];
        self.role = order
            .iter()
            .map(|&o| {
                if o == u32::MAX {
                    Role::Unused
                } else {
                    self.role[o as usize]
                }
            })
            .collect();
        map
    }

    /// The order that keeps every node but `victims` (sorted or not), for [`Nodes::reorder`].
    pub fn order_without(&self, victims: &[usize]) -> Vec<u32> {
        let mut dead = vec![false; self.p.len()];
        for &v in victims {
            dead[v] = true;
        }
        (0..self.p.len() as u32)
            .filter(|&i| !dead[i as usize])
            .collect()
    }

    /// Checks that every per-node vector has the node count.
    #[cfg(debug_assertions)]
    pub fn sanity_check(&self) -> Result<(), String> {
        let n = self.p.len();
        if self.n_fixed > n {
            return Err(format!("{} fixed points among {n} nodes", self.n_fixed));
        }
        for (name, len) in [
            ("p_tri", self.p_tri.len()),
            ("role", self.role.len()),
            ("frozen", self.frozen.len()),
            ("force", self.force.len()),
        ] {
            if len != n {
                return Err(format!("{name} has {len} entries for {n} nodes"));
            }
        }
        Ok(())
    }
}

/// The order of the points `p[from..]` along a Hilbert curve over their bounding box (16 bits
/// an axis; ties by index): neighbours in the plane become neighbours in memory, so the
/// per-bar and per-node loops of a level walk the arrays nearly in order. Deterministic: the
/// same points give the same order on every machine.
pub(crate) fn hilbert_order(p: &[DVec2], from: usize) -> Vec<u32> {
    let tail = &p[from.min(p.len())..];
    let (mut lo, mut hi) = (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY));
    for q in tail {
        lo = lo.min(*q);
        hi = hi.max(*q);
    }
    let span = (hi - lo).max_element();
    let scale = if span > 0.0 { 65535.0 / span } else { 0.0 };
    let mut keys: Vec<(u32, u32)> = tail
        .iter()
        .enumerate()
        .map(|(k, q)| {
            let x = (((q.x - lo.x) * scale) as u32).min(65535);
            let y = (((q.y - lo.y) * scale) as u32).min(65535);
            (hilbert_key(x, y), (from + k) as u32)
        })
        .collect();
    keys.sort_unstable();
    (0..from as u32)
        .chain(keys.into_iter().map(|(_, i)| i))
        .collect()
}

/// The index of the cell `(x, y)` of a 65536 × 65536 grid along the Hilbert curve.
fn hilbert_key(mut x: u32, mut y: u32) -> u32 {
    let mut d: u32 = 0;
    let mut s: u32 = 1 << 15;
    while s > 0 {
        let rx = u32::from(x & s > 0);
        let ry = u32::from(y & s > 0);
        d += s * s * ((3 * rx) ^ ry);
        // Rotate the quadrant.
        if ry == 0 {
            if rx == 1 {
                x = 65535 - x;
                y = 65535 - y;
            }
            std::mem::swap(&mut x, &mut y);
        }
        s >>= 1;
    }
    d
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The Hilbert order is a permutation that keeps the first nodes in place and walks a
    /// shuffled grid in steps of about one spacing (the curve's own steps are one cell; a
    /// random order's average about half the grid).
    #[test]
    fn hilbert_order_walks_neighbours() {
        let side = 64;
        let mut p: Vec<DVec2> = (0..side * side)
            .map(|k| DVec2::new((k % side) as f64, (k / side) as f64))
            .collect();
        // A fixed shuffle (an LCG), the first two points kept as "fixed".
        let mut s: u64 = 1;
        for i in (3..p.len()).rev() {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let j = 2 + (s >> 33) as usize % (i - 1);
            p.swap(i, j);
        }
        let order = hilbert_order(&p, 2);
        assert_eq!(&order[..2], &[0, 1]);
        let mut seen = order.clone();
        seen.sort_unstable();
        assert_eq!(seen, (0..p.len() as u32).collect::<Vec<_>>());
        let walk: Vec<DVec2> = order[2..].iter().map(|&o| p[o as usize]).collect();
        let mean =
            walk.windows(2).map(|w| (w[1] - w[0]).length()).sum::<f64>() / (walk.len() - 1) as f64;
        assert!(mean < 1.2, "mean step {mean}");
        let shuffled = p[2..]
            .windows(2)
            .map(|w| (w[1] - w[0]).length())
            .sum::<f64>()
            / (p.len() - 3) as f64;
        assert!(shuffled > 10.0, "the shuffle is no shuffle: {shuffled}");
        // Deterministic, and no points at all is no order.
        assert_eq!(hilbert_order(&p, 2), order);
        assert_eq!(hilbert_order(&p[..2], 2), vec![0, 1]);
    }
}
