//! The finite-element mesh: nodes, 3- or 6-node triangles, unique edges, boundary edges with
//! tags, boundary nodes, triangle edges and neighbours (`kmg2dedg` and `kmg2dtng`), and
//! [`Mesh::validate`], the checker of every invariant in DESIGN.md.
//!
//! Conventions (0-based):
//! - triangles are counter-clockwise; the fixed points are the first `n_fixed` nodes;
//! - local edge `k` of a triangle joins its corners `k` and `(k + 1) % 3`, so edges 0, 1, 2
//!   are 1–2, 2–3, 3–1 in the paper's 1-based words; `triangle_edges[t][k]` is its index in
//!   `edges` and `neighbours[t][k]` the triangle across it ([`NO_NEIGHBOUR`] on the boundary);
//! - a 6-node triangle is `[c1, c2, c3, m12, m23, m31]` (Gmsh `triangle6` / VTK order);
//! - a boundary edge `[a, b]` has the domain on its left (outer loops counter-clockwise).

use glam::DVec2;
use serde::{Deserialize, Serialize};

use crate::error::InvalidMesh;
use crate::geometry::Distance;
use crate::quality::{self, QualityStats};

/// Marks "no triangle" in [`Mesh::neighbours`].
pub const NO_NEIGHBOUR: u32 = u32::MAX;

/// A triangular mesh with everything a finite-element code needs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Mesh {
    /// Node coordinates: corners first (fixed points leading), then edge midpoints for order 2.
    pub points: Vec<DVec2>,
    /// Corner nodes of each triangle, counter-clockwise.
    pub triangles: Vec<[u32; 3]>,
    /// For a 6-node mesh, the midpoint nodes of local edges 1–2, 2–3, 3–1 of each triangle.
    pub mid_nodes: Option<Vec<[u32; 3]>>,
    /// Unique edges `[a, b]` with `a < b`, sorted.
    pub edges: Vec<[u32; 2]>,
    /// For a 6-node mesh, the midpoint node of each edge.
    pub edge_midpoints: Option<Vec<u32>>,
    /// For each triangle, the index in `edges` of its local edges 0, 1, 2.
    pub triangle_edges: Vec<[u32; 3]>,
    /// For each triangle, the triangle across each local edge, or [`NO_NEIGHBOUR`].
    pub neighbours: Vec<[u32; 3]>,
    /// Boundary edges, oriented with the domain on their left.
    pub boundary_edges: Vec<[u32; 2]>,
    /// For each boundary edge, its index in `edges`.
    pub boundary_edge_ids: Vec<u32>,
    /// For each boundary edge, its tag: an index into `tag_names`.
    pub boundary_tags: Vec<u32>,
    /// Names of the boundary tags.
    pub tag_names: Vec<String>,
    /// Sorted boundary nodes (corner nodes, and midpoints of boundary edges for order 2).
    pub boundary_nodes: Vec<u32>,
    /// The first `n_fixed` nodes are the fixed points.
    pub n_fixed: usize,
}

impl Mesh {
    /// Builds a 3-node mesh and all its topology from points and counter-clockwise triangles.
    /// Boundary edges get tag 0 (`"boundary"`) until [`Mesh::assign_tags`] is called.
    pub fn from_triangles(points: Vec<DVec2>, triangles: Vec<[u32; 3]>, n_fixed: usize) -> Self {
        let mut mesh = Mesh {
            points,
            triangles,
            mid_nodes: None,
            edges: Vec::new(),
            edge_midpoints: None,
            triangle_edges: Vec::new(),
            neighbours: Vec::new(),
            boundary_edges: Vec::new(),
            boundary_edge_ids: Vec::new(),
            boundary_tags: Vec::new(),
            tag_names: vec!["boundary".to_owned()],
            boundary_nodes: Vec::new(),
            n_fixed,
        };
        mesh.rebuild_topology();
        mesh
    }

    /// Recomputes edges, triangle edges, neighbours, boundary edges and nodes from `triangles`
    /// (keeping `mid_nodes`; boundary tags are reset to 0).
    pub fn rebuild_topology(&mut self) {
        let nt = self.triangles.len();
        // Half-edge keys: (min, max) packed, with the half-edge index.
        let mut half: Vec<(u64, u32)> = Vec::with_capacity(3 * nt);
        for (t, tri) in self.triangles.iter().enumerate() {
            for k in 0..3 {
                let a = tri[k];
                let b = tri[(k + 1) % 3];
                let key = (u64::from(a.min(b)) << 32) | u64::from(a.max(b));
                half.push((key, (3 * t + k) as u32));
            }
        }
        half.sort_unstable();
        let mut edges = Vec::with_capacity(half.len() / 2 + 16);
        let mut tri_edges = vec![[0u32; 3]; nt];
        let mut neighbours = vec![[NO_NEIGHBOUR; 3]; nt];
        let mut boundary_edges = Vec::new();
        let mut boundary_edge_ids = Vec::new();
        let mut i = 0;
        while i < half.len() {
            let key = half[i].0;
            let mut j = i + 1;
            while j < half.len() && half[j].0 == key {
                j += 1;
            }
            let e = edges.len() as u32;
            edges.push([(key >> 32) as u32, key as u32]);
            for h in &half[i..j] {
                let (t, k) = ((h.1 / 3) as usize, (h.1 % 3) as usize);
                tri_edges[t][k] = e;
            }
            if j - i == 2 {
                let (t0, k0) = ((half[i].1 / 3) as usize, (half[i].1 % 3) as usize);
                let (t1, k1) = ((half[i + 1].1 / 3) as usize, (half[i + 1].1 % 3) as usize);
                neighbours[t0][k0] = t1 as u32;
                neighbours[t1][k1] = t0 as u32;
            } else if j - i == 1 {
                let (t, k) = ((half[i].1 / 3) as usize, (half[i].1 % 3) as usize);
                let tri = self.triangles[t];
                boundary_edges.push([tri[k], tri[(k + 1) % 3]]);
                boundary_edge_ids.push(e);
            }
            i = j;
        }
        let mut bn: Vec<u32> = boundary_edges.iter().flatten().copied().collect();
        if let (Some(mid), true) = (&self.edge_midpoints, self.mid_nodes.is_some())
            && mid.len() == edges.len()
        {
            bn.extend(boundary_edge_ids.iter().map(|&e| mid[e as usize]));
        }
        bn.sort_unstable();
        bn.dedup();
        self.boundary_tags = vec![0; boundary_edges.len()];
        self.tag_names = vec!["boundary".to_owned()];
        self.edges = edges;
        self.triangle_edges = tri_edges;
        self.neighbours = neighbours;
        self.boundary_edges = boundary_edges;
        self.boundary_edge_ids = boundary_edge_ids;
        self.boundary_nodes = bn;
    }

    /// Tags every boundary edge with the geometry piece active at its midpoint. Pieces that
    /// share a name (a `Named` node over several circles) share one tag: `tag_names` holds
    /// each name once, in the order the names first appear.
    pub fn assign_tags(&mut self, geometry: &dyn Distance) {
        let mut names = geometry.tag_names();
        if names.is_empty() {
            names.push("boundary".to_owned());
        }
        let mut index: std::collections::HashMap<&str, u32> = std::collections::HashMap::new();
        let mut unique: Vec<String> = Vec::new();
        let remap: Vec<u32> = names
            .iter()
            .map(|name| {
                *index.entry(name.as_str()).or_insert_with(|| {
                    unique.push(name.clone());
                    unique.len() as u32 - 1
                })
            })
            .collect();
        let last = remap.len() - 1;
        self.boundary_tags = self
            .boundary_edges
            .iter()
            .map(|e| {
                let m = (self.points[e[0] as usize] + self.points[e[1] as usize]) * 0.5;
                remap[(geometry.boundary_tag(m) as usize).min(last)]
            })
            .collect();
        self.tag_names = unique;
    }

    /// 1 for 3-node triangles, 2 for 6-node triangles.
    pub fn order(&self) -> u8 {
        if self.mid_nodes.is_some() { 2 } else { 1 }
    }

    /// The nodes of triangle `t`: 3 corners, then for order 2 the 3 midpoints.
    pub fn element_nodes(&self, t: usize) -> Vec<u32> {
        let mut v = self.triangles[t].to_vec();
        if let Some(m) = &self.mid_nodes {
            v.extend_from_slice(&m[t]);
        }
        v
    }

    /// The triangle across local edge `k` of triangle `t`, if any.
    pub fn neighbour(&self, t: usize, k: usize) -> Option<u32> {
        let n = self.neighbours[t][k];
        (n != NO_NEIGHBOUR).then_some(n)
    }

    /// The quality q of every triangle (of its corners).
    pub fn qualities(&self) -> Vec<f64> {
        quality::qualities(&self.points, &self.triangles)
    }

    /// Quality statistics of the mesh.
    pub fn quality_stats(&self) -> QualityStats {
        QualityStats::of(&self.qualities())
    }

    /// Signed area of every triangle.
    pub fn areas(&self) -> Vec<f64> {
        self.triangles
            .iter()
            .map(|t| {
                quality::signed_area(
                    self.points[t[0] as usize],
                    self.points[t[1] as usize],
                    self.points[t[2] as usize],
                )
            })
            .collect()
    }

    /// Number of corner nodes (all nodes for order 1); 0 for an inconsistent 6-node mesh with
    /// more edge midpoints than nodes (which [`Mesh::validate`] refuses).
    pub fn corner_count(&self) -> usize {
        match &self.edge_midpoints {
            Some(m) => self.points.len().saturating_sub(m.len()),
            None => self.points.len(),
        }
    }

    /// Checks that every index in every list refers to something that exists and that the
    /// per-triangle and per-boundary-edge lists have their lengths, before anything indexes
    /// with them: a crafted file whose lists disagree gets an error, never a panic. Called
    /// first by [`Mesh::validate`]; statistics such as [`Mesh::qualities`] are safe once it
    /// passes.
    pub fn check_indices(&self) -> Result<(), InvalidMesh> {
        let err = |s: String| Err(InvalidMesh(s));
        let np = self.points.len();
        let nt = self.triangles.len();
        let ne = self.edges.len();
        if let Some((t, v)) = self
            .triangles
            .iter()
            .enumerate()
            .find_map(|(t, tri)| tri.iter().find(|&&v| v as usize >= np).map(|&v| (t, v)))
        {
            return err(format!(
                "triangle {t} refers to node {v}, past the {np} nodes"
            ));
        }
        match (&self.mid_nodes, &self.edge_midpoints) {
            (None, None) => {}
            (Some(mid), Some(em)) => {
                if mid.len() != nt {
                    return err(format!("{} midpoint triples for {nt} triangles", mid.len()));
                }
                if em.len() != ne {
                    return err(format!("{} edge midpoints for {ne} edges", em.len()));
                }
                if em.len() > np {
                    return err(format!("{} edge midpoints but only {np} nodes", em.len()));
                }
                if let Some(&v) = mid.iter().flatten().chain(em).find(|&&v| v as usize >= np) {
                    return err(format!("midpoint node {v} is past the {np} nodes"));
                }
            }
            (Some(_), None) => return err("6-node triangles without edge midpoints".into()),
            (None, Some(_)) => return err("edge midpoints given for 3-node triangles".into()),
        }
        if let Some(e) = self
            .edges
            .iter()
            .find(|e| e.iter().any(|&v| v as usize >= np))
        {
            return err(format!("edge {e:?} refers to a node past the {np} nodes"));
        }
        if self.triangle_edges.len() != nt || self.neighbours.len() != nt {
            return err(format!(
                "{} triangle-edge rows and {} neighbour rows for {nt} triangles",
                self.triangle_edges.len(),
                self.neighbours.len()
            ));
        }
        if let Some(&e) = self
            .triangle_edges
            .iter()
            .flatten()
            .find(|&&e| e as usize >= ne)
        {
            return err(format!(
                "a triangle refers to edge {e}, past the {ne} edges"
            ));
        }
        if let Some(&n) = self
            .neighbours
            .iter()
            .flatten()
            .find(|&&n| n != NO_NEIGHBOUR && n as usize >= nt)
        {
            return err(format!(
                "a triangle lists neighbour {n}, past the {nt} triangles"
            ));
        }
        let nb = self.boundary_edges.len();
        if let Some(e) = self
            .boundary_edges
            .iter()
            .find(|e| e.iter().any(|&v| v as usize >= np))
        {
            return err(format!(
                "boundary edge {e:?} refers to a node past the {np} nodes"
            ));
        }
        if self.boundary_edge_ids.len() != nb || self.boundary_tags.len() != nb {
            return err(format!(
                "{} boundary edge ids and {} boundary tags for {nb} boundary edges",
                self.boundary_edge_ids.len(),
                self.boundary_tags.len()
            ));
        }
        if let Some(&e) = self.boundary_edge_ids.iter().find(|&&e| e as usize >= ne) {
            return err(format!("boundary edge id {e} is past the {ne} edges"));
        }
        if let Some(&t) = self
            .boundary_tags
            .iter()
            .find(|&&t| t as usize >= self.tag_names.len())
        {
            return err(format!(
                "boundary tag {t} has no name ({} names)",
                self.tag_names.len()
            ));
        }
        if let Some(&v) = self.boundary_nodes.iter().find(|&&v| v as usize >= np) {
            return err(format!("boundary node {v} is past the {np} nodes"));
        }
        Ok(())
    }

    /// Number of closed boundary loops (outer boundaries plus holes).
    pub fn boundary_loops(&self) -> usize {
        let n = self.points.len();
        let mut next = vec![u32::MAX; n];
        for e in &self.boundary_edges {
            next[e[0] as usize] = e[1];
        }
        let mut seen = vec![false; n];
        let mut loops = 0;
        for e in &self.boundary_edges {
            let start = e[0] as usize;
            if seen[start] {
                continue;
            }
            loops += 1;
            let mut v = start;
            while !seen[v] && next[v] != u32::MAX {
                seen[v] = true;
                v = next[v] as usize;
            }
        }
        loops
    }

    /// Number of connected pieces (triangles connected through shared edges).
    pub fn components(&self) -> usize {
        let nt = self.triangles.len();
        let mut comp = vec![usize::MAX; nt];
        let mut count = 0;
        let mut stack = Vec::new();
        for s in 0..nt {
            if comp[s] != usize::MAX {
                continue;
            }
            comp[s] = count;
            stack.push(s);
            while let Some(t) = stack.pop() {
                for &n in &self.neighbours[t] {
                    if n != NO_NEIGHBOUR && comp[n as usize] == usize::MAX {
                        comp[n as usize] = count;
                        stack.push(n as usize);
                    }
                }
            }
            count += 1;
        }
        count
    }

    /// Checks the topological and geometric invariants that need no distance function:
    /// valid indices, no unused or duplicate nodes, positive areas, every edge used by one or
    /// two triangles, consistent edges, neighbours and boundary lists, boundary edges forming
    /// closed loops with one edge in and one out at each boundary node, and the Euler
    /// characteristic `V - E + F = 2·components - loops` (which is `1 - holes` for a connected
    /// domain). For 6-node meshes also the midpoint nodes.
    pub fn validate(&self) -> Result<(), InvalidMesh> {
        let err = |s: String| Err(InvalidMesh(s));
        self.check_indices()?;
        let np = self.points.len();
        let nc = self.corner_count();
        if self.triangles.is_empty() {
            return err("the mesh has no triangle".into());
        }
        if self.n_fixed > nc {
            return err(format!(
                "n_fixed = {} exceeds the {nc} corner nodes",
                self.n_fixed
            ));
        }
        if let Some(i) = self.points.iter().position(|p| !p.is_finite()) {
            return err(format!("node {i} is not finite: {:?}", self.points[i]));
        }
        // Indices, degenerate triangles and positive areas.
        let mut used = vec![false; np];
        for (t, tri) in self.triangles.iter().enumerate() {
            for &v in tri {
                if v as usize >= nc {
                    return err(format!(
                        "triangle {t} refers to node {v}, past the {nc} corner nodes"
                    ));
                }
                used[v as usize] = true;
            }
            if tri[0] == tri[1] || tri[1] == tri[2] || tri[2] == tri[0] {
                return err(format!("triangle {t} repeats a node: {tri:?}"));
            }
            let a = quality::signed_area(
                self.points[tri[0] as usize],
                self.points[tri[1] as usize],
                self.points[tri[2] as usize],
            );
            if !(a > 0.0) {
                return err(format!("triangle {t} {tri:?} has non-positive area {a:e}"));
            }
        }
        // Topology lists consistent with the triangles.
        let mut fresh = self.clone();
        fresh.rebuild_topology();
        if fresh.edges != self.edges
            || fresh.triangle_edges != self.triangle_edges
            || fresh.neighbours != self.neighbours
        {
            return err("edges, triangle edges or neighbours do not match the triangles".into());
        }
        if fresh.boundary_edges != self.boundary_edges
            || fresh.boundary_edge_ids != self.boundary_edge_ids
        {
            return err("boundary edges do not match the triangles".into());
        }
        if fresh.boundary_nodes != self.boundary_nodes {
            return err("boundary nodes are not the end points of the boundary edges".into());
        }
        if self.boundary_tags.len() != self.boundary_edges.len() {
            return err("one boundary tag per boundary edge expected".into());
        }
        if let Some(t) = self
            .boundary_tags
            .iter()
            .find(|&&t| t as usize >= self.tag_names.len())
        {
            return err(format!("boundary tag {t} has no name"));
        }
        // Each edge used by one or two triangles.
        let mut uses = vec![0u8; self.edges.len()];
        for te in &self.triangle_edges {
            for &e in te {
                uses[e as usize] = uses[e as usize].saturating_add(1);
            }
        }
        if let Some(e) = uses.iter().position(|&u| u > 2) {
            return err(format!(
                "edge {:?} is shared by more than two triangles",
                self.edges[e]
            ));
        }
        // Neighbour symmetry.
        for (t, ns) in self.neighbours.iter().enumerate() {
            for &n in ns {
                if n != NO_NEIGHBOUR && !self.neighbours[n as usize].contains(&(t as u32)) {
                    return err(format!(
                        "triangle {t} lists {n} as neighbour but not the other way"
                    ));
                }
            }
        }
        // Boundary: exactly one edge out and one in at each boundary corner.
        let mut out_deg = vec![0u32; np];
        let mut in_deg = vec![0u32; np];
        for e in &self.boundary_edges {
            out_deg[e[0] as usize] += 1;
            in_deg[e[1] as usize] += 1;
        }
        for v in 0..nc {
            if out_deg[v] != in_deg[v] {
                return err(format!("boundary edges do not close at node {v}"));
            }
            if out_deg[v] > 1 {
                return err(format!(
                    "boundary touches itself at node {v} ({} loops pass through it)",
                    out_deg[v]
                ));
            }
        }
        // Unused and duplicate nodes.
        if let Some(v) = (0..nc).find(|&v| !used[v]) {
            return err(format!("node {v} {:?} is in no triangle", self.points[v]));
        }
        let scale = self.extent().max(f64::MIN_POSITIVE);
        let mut order: Vec<u32> = (0..np as u32).collect();
        order.sort_unstable_by(|&a, &b| {
            self.points[a as usize]
                .x
                .total_cmp(&self.points[b as usize].x)
        });
        let tol = 1e-12 * scale;
        for i in 0..order.len() {
            let p = self.points[order[i] as usize];
            for &j in &order[i + 1..] {
                let q = self.points[j as usize];
                if q.x - p.x > tol {
                    break;
                }
                if (q - p).length() <= tol {
                    return err(format!("nodes {} and {j} coincide at {p:?}", order[i]));
                }
            }
        }
        // Euler characteristic.
        let chi = nc as i64 - self.edges.len() as i64 + self.triangles.len() as i64;
        let expect = 2 * self.components() as i64 - self.boundary_loops() as i64;
        if chi != expect {
            return err(format!(
                "Euler characteristic V - E + F = {chi} but 2·components - boundary loops = {expect}: the mesh overlaps itself"
            ));
        }
        // Quadratic elements.
        if let Some(mid) = &self.mid_nodes {
            let Some(em) = &self.edge_midpoints else {
                return err("6-node mesh without edge midpoints".into());
            };
            if mid.len() != self.triangles.len() || em.len() != self.edges.len() {
                return err("6-node lists have the wrong length".into());
            }
            if np != nc + em.len() {
                return err("a 6-node mesh has one node per corner and one per edge".into());
            }
            let mut seen = vec![false; np];
            for (e, &m) in em.iter().enumerate() {
                if (m as usize) < nc || m as usize >= np || seen[m as usize] {
                    return err(format!(
                        "edge {e} has an invalid or repeated midpoint node {m}"
                    ));
                }
                seen[m as usize] = true;
            }
            for (t, m) in mid.iter().enumerate() {
                for k in 0..3 {
                    if m[k] != em[self.triangle_edges[t][k] as usize] {
                        return err(format!(
                            "triangle {t} midpoint {k} is not the node of its edge"
                        ));
                    }
                }
            }
        }
        Ok(())
    }

    /// [`Mesh::validate`] plus the invariants that need the geometry: every boundary node on
    /// the boundary (`|d| < 1e-10` relative to the mesh extent; for 6-node meshes with
    /// straight boundary edges only the corners are checked), every node inside
    /// (`d < 1e-10·extent`), and the fixed points present, in order, unmoved.
    pub fn validate_on(
        &self,
        geometry: &dyn Distance,
        fixed: &[DVec2],
        curved_midpoints: bool,
    ) -> Result<(), InvalidMesh> {
        self.validate()?;
        let tol = 1e-10 * self.extent().max(1e-300);
        let nc = self.corner_count();
        for &v in &self.boundary_nodes {
            if (v as usize) >= nc && !curved_midpoints {
                continue;
            }
            let d = geometry.distance(self.points[v as usize]);
            if !(d.abs() < tol) {
                return Err(InvalidMesh(format!(
                    "boundary node {v} at {:?} is off the boundary: d = {d:e}",
                    self.points[v as usize]
                )));
            }
        }
        for (v, &p) in self.points.iter().enumerate() {
            let d = geometry.distance(p);
            if !(d < tol) && ((v < nc) || curved_midpoints) {
                return Err(InvalidMesh(format!(
                    "node {v} at {p:?} lies outside the domain: d = {d:e}"
                )));
            }
        }
        if self.n_fixed != fixed.len() {
            return Err(InvalidMesh(format!(
                "{} fixed points expected, the mesh has {}",
                fixed.len(),
                self.n_fixed
            )));
        }
        for (i, &f) in fixed.iter().enumerate() {
            if self.points[i] != f {
                return Err(InvalidMesh(format!(
                    "fixed point {i} moved from {f:?} to {:?}",
                    self.points[i]
                )));
            }
        }
        Ok(())
    }

    /// The length of the diagonal of the nodes' bounding box.
    pub fn extent(&self) -> f64 {
        let mut lo = DVec2::splat(f64::INFINITY);
        let mut hi = DVec2::splat(f64::NEG_INFINITY);
        for &p in &self.points {
            lo = lo.min(p);
            hi = hi.max(p);
        }
        if self.points.is_empty() {
            0.0
        } else {
            (hi - lo).length()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square() -> Mesh {
        let p = vec![
            DVec2::new(0.0, 0.0),
            DVec2::new(1.0, 0.0),
            DVec2::new(1.0, 1.0),
            DVec2::new(0.0, 1.0),
            DVec2::new(0.5, 0.5),
        ];
        let t = vec![[0, 1, 4], [1, 2, 4], [2, 3, 4], [3, 0, 4]];
        Mesh::from_triangles(p, t, 0)
    }

    #[test]
    fn topology_of_a_square() {
        let m = square();
        m.validate().unwrap();
        assert_eq!(m.edges.len(), 8);
        assert_eq!(m.boundary_edges.len(), 4);
        assert_eq!(m.boundary_nodes, vec![0, 1, 2, 3]);
        assert_eq!(m.boundary_loops(), 1);
        // Triangle 0's edge 1 is (1, 4), shared with triangle 1's edge 2 (4, 1).
        assert_eq!(m.neighbour(0, 1), Some(1));
        assert_eq!(m.neighbour(0, 0), None);
        assert_eq!(m.edges[m.triangle_edges[0][1] as usize], [1, 4]);
        // Boundary edges have the domain on the left: counter-clockwise around the square.
        assert!(m.boundary_edges.contains(&[0, 1]));
    }

    #[test]
    fn validate_catches_defects() {
        let mut m = square();
        m.triangles[0] = [0, 4, 1]; // clockwise
        m.rebuild_topology();
        assert!(m.validate().is_err());

        let mut m = square();
        m.points.push(DVec2::new(3.0, 3.0)); // unused node
        m.rebuild_topology();
        assert!(m.validate().unwrap_err().0.contains("in no triangle"));

        // An overlapping extra triangle breaks the Euler characteristic or edge sharing.
        let mut m = square();
        m.triangles.push([0, 1, 2]);
        m.rebuild_topology();
        assert!(m.validate().is_err());

        let mut m = square();
        m.neighbours[0][1] = NO_NEIGHBOUR;
        assert!(m.validate().is_err());
    }
}
