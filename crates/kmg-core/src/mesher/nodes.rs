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
