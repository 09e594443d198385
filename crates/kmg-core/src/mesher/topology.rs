//! The triangulation of the nodes: triangles (counter-clockwise), the neighbour across each
//! local edge, the unique edges ("bars"), the boundary nodes and the node-to-bar incidence.
//! Lawson's [`Topology::legalize`] restores the Delaunay property by edge flips between full
//! rebuilds; [`Topology::sanity_check`] checks the structure after every step in debug and
//! test builds.

use glam::DVec2;

use super::nodes::Role;
use crate::delaunay::TrianglesWithNeighbours;
use crate::distance::Distance;
use crate::error::MeshError;
use crate::quality::signed_area;

/// The triangulation and the structures derived from it.
#[derive(Clone, Debug, Default)]
pub(crate) struct Topology {
    /// Triangles, counter-clockwise.
    pub t: Vec<[u32; 3]>,
    /// Neighbour triangle across each local edge `k` (from corner `k` to `k + 1`) of `t`
    /// (`u32::MAX` on the boundary). Empty while the triangle indices are stale.
    pub nbr: Vec<[u32; 3]>,
    /// The unique edges, `[min, max]`, in triangle order.
    pub bars: Vec<[u32; 2]>,
    /// The boundary nodes, sorted.
    pub boundary: Vec<u32>,
    /// Node-to-bar incidence in CSR form: bars of node i are `inc[inc_start[i]..inc_start[i+1]]`,
    /// each with its sign ([`Sign::Plus`] for the bar's first node).
    pub inc_start: Vec<u32>,
    /// See `inc_start`.
    pub inc: Vec<(u32, Sign)>,
    /// The scene's regions, whose chain edges no flip removes (set by each retriangulation).
    pub locked: Option<std::sync::Arc<crate::regions::Regions>>,
}

/// Which end of a bar a node is: the bar force acts on its first node as it is, on its
/// second negated (one byte, where an `f64` ±1 took eight and padded the entry to 16).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub(crate) enum Sign {
    Plus,
    Minus,
}

impl Topology {
    /// Remaps node indices after [`super::nodes::Nodes::reorder`]: triangles, bars and
    /// boundary nodes touching a dropped node are dropped; the adjacency and the incidence are
    /// cleared (they are rebuilt at the next full retriangulation).
    pub fn remap(&mut self, map: &[u32]) {
        self.t = self
            .t
            .iter()
            .filter_map(|t| {
                let m = [map[t[0] as usize], map[t[1] as usize], map[t[2] as usize]];
                (!m.contains(&u32::MAX)).then_some(m)
            })
            .collect();
        self.bars = self
            .bars
            .iter()
            .filter_map(|b| {
                let m = [map[b[0] as usize], map[b[1] as usize]];
                (!m.contains(&u32::MAX)).then_some(m)
            })
            .collect();
        // Triangle indices changed: the adjacency is rebuilt at the next (full) retriangulation.
        self.nbr.clear();
        self.inc.clear();
        self.inc_start.clear();
        self.boundary = self
            .boundary
            .iter()
            .filter_map(|&b| (map[b as usize] != u32::MAX).then_some(map[b as usize]))
            .collect();
    }

    /// Takes a new triangulation of `role.len()` nodes: builds the bars, the incidence and the
    /// boundary nodes, and sets every node's role.
    pub fn set(&mut self, t: Vec<[u32; 3]>, nbr: Vec<[u32; 3]>, role: &mut Vec<Role>) {
        self.t = t;
        self.nbr = nbr;
        let n = role.len();
        role.clear();
        role.resize(n, Role::Unused);
        for t in &self.t {
            for &v in t {
                role[v as usize] = Role::Interior;
            }
        }
        let mut boundary = Vec::new();
        for (t, nb) in self.t.iter().zip(&self.nbr) {
            for k in 0..3 {
                if nb[k] == u32::MAX {
                    boundary.push(t[k]);
                    boundary.push(t[(k + 1) % 3]);
                }
            }
        }
        boundary.sort_unstable();
        boundary.dedup();
        for &b in &boundary {
            role[b as usize] = Role::Boundary;
        }
        self.boundary = boundary;
        self.bars_from_adjacency(n);
    }

    /// The unique edges from `t` and `nbr`, in triangle order (no sorting), and the incidence
    /// of `n` nodes.
    pub fn bars_from_adjacency(&mut self, n: usize) {
        self.bars.clear();
        for (ti, (t, nb)) in self.t.iter().zip(&self.nbr).enumerate() {
            for k in 0..3 {
                if nb[k] == u32::MAX || (nb[k] as usize) > ti {
                    let (a, b) = (t[k], t[(k + 1) % 3]);
                    self.bars.push([a.min(b), a.max(b)]);
                }
            }
        }
        self.build_incidence(n);
    }

    /// Rebuilds the node-to-bar incidence of `n` nodes after the bars changed.
    fn build_incidence(&mut self, n: usize) {
        let mut count = vec![0u32; n + 1];
        for b in &self.bars {
            count[b[0] as usize + 1] += 1;
            count[b[1] as usize + 1] += 1;
        }
        for i in 0..n {
            count[i + 1] += count[i];
        }
        let mut fill = count.clone();
        self.inc.clear();
        self.inc.resize(2 * self.bars.len(), (0, Sign::Plus));
        for (k, b) in self.bars.iter().enumerate() {
            for (v, sign) in [(b[0], Sign::Plus), (b[1], Sign::Minus)] {
                let at = &mut fill[v as usize];
                self.inc[*at as usize] = (k as u32, sign);
                *at += 1;
            }
        }
        self.inc_start = count;
    }

    /// Whether every triangle has positive area at the positions `p`.
    pub fn no_inverted(&self, p: &[DVec2]) -> bool {
        self.t
            .iter()
            .all(|t| signed_area(p[t[0] as usize], p[t[1] as usize], p[t[2] as usize]) > 0.0)
    }

    /// Lawson's algorithm: flip every interior edge whose opposite node lies inside the
    /// circumcircle, until none does; returns the number of flips. Requires a valid triangulation (no inverted triangle).
    pub fn legalize(&mut self, p: &[DVec2]) -> usize {
        let nt = self.t.len();
        let mut stack: Vec<(u32, u8)> = Vec::with_capacity(3 * nt / 2);
        for ti in 0..nt {
            for k in 0..3u8 {
                let u = self.nbr[ti][k as usize];
                if u != u32::MAX && (u as usize) > ti {
                    stack.push((ti as u32, k));
                }
            }
        }
        let limit = 50 * nt + 1000;
        let mut flips = 0;
        while let Some((ti, k)) = stack.pop() {
            if flips > limit {
                break;
            }
            let (ti, k) = (ti as usize, k as usize);
            let u = self.nbr[ti][k];
            if u == u32::MAX {
                continue;
            }
            let u = u as usize;
            let t = self.t[ti];
            let (a, b, c) = (t[k], t[(k + 1) % 3], t[(k + 2) % 3]);
            let tu = self.t[u];
            let Some(j) = (0..3).find(|&j| tu[j] == b && tu[(j + 1) % 3] == a) else {
                continue;
            };
            let d = tu[(j + 2) % 3];
            if self.locked.as_ref().is_some_and(|r| r.is_locked(a, b)) {
                continue;
            }
            let (pa, pb, pc, pd) = (p[a as usize], p[b as usize], p[c as usize], p[d as usize]);
            if !in_circle(pa, pb, pc, pd) {
                continue;
            }
            // The new diagonal c-d must leave both triangles positive.
            if signed_area(pc, pa, pd) <= 0.0 || signed_area(pd, pb, pc) <= 0.0 {
                continue;
            }
            flip_edge(&mut self.t, &mut self.nbr, ti, k, u, j);
            flips += 1;
            stack.push((ti as u32, 0));
            stack.push((ti as u32, 1));
            stack.push((u as u32, 0));
            stack.push((u as u32, 1));
        }
        flips
    }

    /// Checks the structure against `n` nodes with roles `role`: indices in range, distinct
    /// corners, neighbours mutual and sharing the edge, and, where the derived structures are
    /// current (`nbr` not cleared), bars that are exactly the triangles' edges, the incidence
    /// listing each bar at both ends (nodes appended since have none and no role), and roles
    /// and boundary nodes that match the triangles.
    #[cfg(debug_assertions)]
    pub fn sanity_check(&self, n: usize, role: &[Role]) -> Result<(), String> {
        for (ti, t) in self.t.iter().enumerate() {
            if t.iter().any(|&v| v as usize >= n) {
                return Err(format!("triangle {ti} {t:?} has a corner beyond {n} nodes"));
            }
            if t[0] == t[1] || t[1] == t[2] || t[2] == t[0] {
                return Err(format!("triangle {ti} {t:?} repeats a corner"));
            }
        }
        if self.nbr.is_empty() {
            return Ok(());
        }
        if self.nbr.len() != self.t.len() {
            return Err(format!(
                "{} neighbour entries for {} triangles",
                self.nbr.len(),
                self.t.len()
            ));
        }
        let mut boundary_edges = 0;
        for (ti, (t, nb)) in self.t.iter().zip(&self.nbr).enumerate() {
            for k in 0..3 {
                let u = nb[k];
                if u == u32::MAX {
                    boundary_edges += 1;
                    continue;
                }
                let (a, b) = (t[k], t[(k + 1) % 3]);
                let Some(tu) = self.t.get(u as usize) else {
                    return Err(format!("triangle {ti}: neighbour {u} does not exist"));
                };
                let j = (0..3).find(|&j| tu[j] == b && tu[(j + 1) % 3] == a);
                match j {
                    Some(j) if self.nbr[u as usize][j] == ti as u32 => {}
                    _ => {
                        return Err(format!(
                            "triangles {ti} {t:?} and {u} {tu:?} are not mutual neighbours \
                             across edge {a}-{b}"
                        ));
                    }
                }
            }
        }
        if self.bars.is_empty() && self.inc_start.is_empty() {
            // Between the polish's sweeps: the bars follow after the last one.
            return Ok(());
        }
        let edges = (3 * self.t.len() + boundary_edges) / 2;
        if self.bars.len() != edges {
            return Err(format!(
                "{} bars for {} triangle edges",
                self.bars.len(),
                edges
            ));
        }
        // Nodes appended since (edge splits, repairs) are in no triangle and not in the
        // incidence yet.
        let m = self.inc_start.len().saturating_sub(1);
        if self.inc_start.is_empty() || m > n || self.inc.len() != 2 * self.bars.len() {
            return Err(format!(
                "incidence of {m} nodes and {} entries for {n} nodes and {} bars",
                self.inc.len(),
                self.bars.len()
            ));
        }
        for i in 0..m {
            for &(k, sign) in &self.inc[self.inc_start[i] as usize..self.inc_start[i + 1] as usize]
            {
                let b = self.bars[k as usize];
                let end = if sign == Sign::Plus { b[0] } else { b[1] };
                if end as usize != i {
                    return Err(format!("incidence of node {i} lists bar {k} {b:?}"));
                }
            }
        }
        if let Some(i) = (m..n).find(|&i| role.get(i).is_some_and(|&r| r != Role::Unused)) {
            return Err(format!(
                "node {i}, added since the triangulation, has a role"
            ));
        }
        if role.len() == n {
            for &b in &self.boundary {
                if role[b as usize] != Role::Boundary {
                    return Err(format!("boundary node {b} has role {:?}", role[b as usize]));
                }
            }
            for t in &self.t {
                for &v in t {
                    if role[v as usize] == Role::Unused {
                        return Err(format!("node {v} of a triangle has no role"));
                    }
                }
            }
        }
        Ok(())
    }
}

/// Delaunay triangles of `p` whose centroid lies inside `g` (`d < -geps`), counter-clockwise,
/// with the neighbours across each local edge among the kept triangles (`u32::MAX` where the
/// neighbour was dropped or on the hull).
pub(crate) fn delaunay_inside(
    g: &dyn Distance,
    geps: f64,
    h0: f64,
    p: &[DVec2],
    locked: &[[u32; 2]],
) -> Result<TrianglesWithNeighbours, MeshError> {
    // Regions: a constrained triangulation keeps every interface and curve edge.
    let (all, nbr_all) = if locked.is_empty() {
        crate::delaunay::delaunay_with_neighbours(p)?
    } else {
        crate::delaunay::constrained_with_neighbours(p, locked)?
    };
    let mut new_index = vec![u32::MAX; all.len()];
    let mut t = Vec::with_capacity(all.len());
    // The centroids' distances in one batched call.
    let centroids: Vec<DVec2> = all
        .iter()
        .map(|tri| (p[tri[0] as usize] + p[tri[1] as usize] + p[tri[2] as usize]) / 3.0)
        .collect();
    let mut dc = Vec::with_capacity(all.len());
    g.distance_many(&centroids, &mut dc);
    for (k, tri) in all.iter().enumerate() {
        let (a, b, c) = (p[tri[0] as usize], p[tri[1] as usize], p[tri[2] as usize]);
        // spade's faces are counter-clockwise by its exact predicates; a sliver whose
        // area rounds to zero or below is dropped like one outside.
        if dc[k] < -geps && signed_area(a, b, c) > 0.0 {
            new_index[k] = t.len() as u32;
            t.push(*tri);
        }
    }
    if t.is_empty() {
        return Err(MeshError::NoTriangles { h0 });
    }
    let nbr = (0..all.len())
        .filter(|&k| new_index[k] != u32::MAX)
        .map(|k| {
            nbr_all[k].map(|u| {
                if u == u32::MAX {
                    u32::MAX
                } else {
                    new_index[u as usize]
                }
            })
        })
        .collect();
    Ok((t, nbr))
}

/// Whether `d` lies strictly inside the circumcircle of the counter-clockwise triangle
/// `a, b, c` (with a small relative margin so that cocircular points never flip back and forth).
#[inline]
fn in_circle(a: DVec2, b: DVec2, c: DVec2, d: DVec2) -> bool {
    let (ad, bd, cd) = (a - d, b - d, c - d);
    let (la, lb, lc) = (
        ad.length_squared(),
        bd.length_squared(),
        cd.length_squared(),
    );
    let det = la * bd.perp_dot(cd) - lb * ad.perp_dot(cd) + lc * ad.perp_dot(bd);
    let scale = la.max(lb).max(lc);
    det > 1e-10 * scale * scale
}

/// Flips the edge `k` of triangle `ti`, which is local edge `j` of its neighbour `u`: with
/// `ti = [a, b, c]` (edge a-b) and `d` the apex of `u`, the triangles become `[c, a, d]` and
/// `[d, b, c]`, and the neighbours (back-pointers included) follow.
pub(super) fn flip_edge(
    t: &mut [[u32; 3]],
    nbr: &mut [[u32; 3]],
    ti: usize,
    k: usize,
    u: usize,
    j: usize,
) {
    let tt = t[ti];
    let (a, b, c) = (tt[k], tt[(k + 1) % 3], tt[(k + 2) % 3]);
    let d = t[u][(j + 2) % 3];
    let n_bc = nbr[ti][(k + 1) % 3];
    let n_ca = nbr[ti][(k + 2) % 3];
    let n_ad = nbr[u][(j + 1) % 3];
    let n_db = nbr[u][(j + 2) % 3];
    t[ti] = [c, a, d];
    nbr[ti] = [n_ca, n_ad, u as u32];
    t[u] = [d, b, c];
    nbr[u] = [n_db, n_bc, ti as u32];
    // Back-pointers: n_ad pointed to u, now to ti; n_bc pointed to ti, now to u.
    if n_ad != u32::MAX {
        for x in &mut nbr[n_ad as usize] {
            if *x == u as u32 {
                *x = ti as u32;
            }
        }
    }
    if n_bc != u32::MAX {
        for x in &mut nbr[n_bc as usize] {
            if *x == ti as u32 {
                *x = u as u32;
            }
        }
    }
}
