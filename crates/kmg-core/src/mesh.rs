//! The finite-element mesh: nodes, 3- or 6-node triangles, unique edges, boundary edges with
//! tags, boundary nodes, triangle edges and neighbours (`kmg2dedg` and `kmg2dtng`), and
//! [`Mesh::validate`], the checker of every invariant a mesh keeps.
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

use crate::distance::Distance;
use crate::error::InvalidMesh;
use crate::quality::{self, QualityStats};
use rayon::prelude::*;

/// Items a rayon task takes at least in the checks of [`Mesh::validate`].
const PAR_MIN: usize = 4096;

/// Where [`edge_off_domain`] asks the distance along an edge: its quarter points and midpoint,
/// and a sixteenth from each end, where a node's own side decides the normal (a sharp tail
/// cut off next to a node).
const SAMPLES: [f64; 5] = [0.0625, 0.25, 0.5, 0.75, 0.9375];

/// How far (`d/|∇d|`) a point of an edge may lie outside the domain, against the edge's
/// length ([`Mesh::validate_edges_on`]): a chord of a hole's boundary lies outside by its
/// sagitta, 0.134 of its length where six edges ring the hole, 0.29 where three do.
pub const EDGE_OUTSIDE: f64 = 0.3;

/// How far (`|d|/|∇d|`) a boundary edge's midpoint may lie from the boundary, against the
/// edge's length ([`Mesh::validate_edges_on`]): a chord cutting a 20° corner off lies 0.49 of
/// its length inside.
pub const EDGE_OFF_BOUNDARY: f64 = 0.5;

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
    /// Region (material) of each triangle: an index into `region_names`. Empty means every
    /// triangle lies in region 0 (a scene without regions; also what older files read as).
    #[serde(default)]
    pub regions: Vec<u32>,
    /// Names of the regions; `["domain"]` for a scene without regions.
    #[serde(default = "default_region_names")]
    pub region_names: Vec<String>,
    /// Interior edges that lie on an interface between regions or on an embedded curve,
    /// sorted by `nodes`; empty for a scene without either.
    #[serde(default)]
    pub inner_edges: Vec<InnerEdge>,
}

/// The name of the one region of a mesh without regions.
pub const DEFAULT_REGION: &str = "domain";

fn default_region_names() -> Vec<String> {
    vec![DEFAULT_REGION.to_owned()]
}

/// An interior edge on an interface or an embedded curve ([`Mesh::inner_edges`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct InnerEdge {
    /// Its two corner nodes, oriented with region `left` on the left.
    pub nodes: [u32; 2],
    /// Its tag: an index into [`Mesh::tag_names`] (interfaces and curves are named as
    /// boundary parts are).
    pub tag: u32,
    /// The region on its left (an index into [`Mesh::region_names`]).
    pub left: u32,
    /// The region on its right; equal to `left` for a curve inside one region.
    pub right: u32,
}

/// A node where the mesh's boundary touches itself ([`Mesh::touching_fans`]): two parts of
/// the domain that meet at a single point, or a polygon's vertex on its own side.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct TouchingNode {
    /// The node.
    pub node: u32,
    /// Its fans, counter-clockwise from their boundary edge out of the node.
    pub fans: Vec<Fan>,
}

/// The triangles about a touching node between two of its boundary edges.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Fan {
    /// The boundary edge (index into `boundary_edges`) out of the node where the fan starts.
    pub out_edge: u32,
    /// The boundary edge into the node where it ends.
    pub in_edge: u32,
    /// How many triangles.
    pub triangles: usize,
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
            regions: Vec::new(),
            region_names: default_region_names(),
            inner_edges: Vec::new(),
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

    /// The region of triangle `t` (0 where [`Mesh::regions`] is empty).
    pub fn region_of(&self, t: usize) -> u32 {
        self.regions.get(t).copied().unwrap_or(0)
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

    /// Number of closed boundary loops (outer boundaries plus holes). Where the boundary
    /// touches itself at a node ([`Mesh::touching_fans`]) a loop arriving through one fan
    /// leaves through the same fan: two squares sharing a corner have two loops.
    pub fn boundary_loops(&self) -> usize {
        let n = self.points.len();
        let nb = self.boundary_edges.len();
        // The boundary edge out of each node, and at touching nodes the fan's out edge after
        // each in edge.
        let mut out_of = vec![u32::MAX; n];
        for (i, e) in self.boundary_edges.iter().enumerate() {
            if let Some(o) = out_of.get_mut(e[0] as usize) {
                *o = i as u32;
            }
        }
        let mut after = vec![u32::MAX; nb];
        for t in self.touching_fans().unwrap_or_default() {
            for f in t.fans {
                after[f.in_edge as usize] = f.out_edge;
            }
        }
        let mut seen = vec![false; nb];
        let mut loops = 0;
        for s in 0..nb {
            if seen[s] {
                continue;
            }
            loops += 1;
            let mut e = s;
            while !seen[e] {
                seen[e] = true;
                let next = if after[e] != u32::MAX {
                    after[e]
                } else {
                    out_of
                        .get(self.boundary_edges[e][1] as usize)
                        .copied()
                        .unwrap_or(u32::MAX)
                };
                if next == u32::MAX {
                    break;
                }
                e = next as usize;
            }
        }
        loops
    }

    /// The nodes where the boundary touches itself (more than one boundary edge out of the
    /// node) with their fans: the triangles about such a node, walked counter-clockwise
    /// across shared edges, must split into one fan per boundary edge out of it, each from
    /// that edge to a boundary edge into the node, and use every triangle at the node (no
    /// other arrangement is a mesh of a domain touching itself there). In node order.
    /// Needs valid indices and neighbours ([`Mesh::validate`] checks them first).
    pub fn touching_fans(&self) -> Result<Vec<TouchingNode>, InvalidMesh> {
        let n = self.points.len();
        let mut out_deg = vec![0u32; n];
        for e in &self.boundary_edges {
            if let Some(d) = out_deg.get_mut(e[0] as usize) {
                *d += 1;
            }
        }
        let nodes: Vec<u32> = (0..n as u32).filter(|&v| out_deg[v as usize] > 1).collect();
        if nodes.is_empty() {
            return Ok(Vec::new());
        }
        let nt = self.triangles.len();
        if self.neighbours.len() != nt || self.triangle_edges.len() != nt {
            return Err(InvalidMesh(
                "the neighbour or triangle-edge lists do not match the triangles".into(),
            ));
        }
        let bad = |v: u32, why: &str| {
            InvalidMesh(format!(
                "boundary touches itself at node {v} ({} loops pass through it) but {why}",
                out_deg[v as usize]
            ))
        };
        // Slot of each touching node, the triangles at each (CSR), the boundary edge of each
        // edge id.
        let mut slot = vec![u32::MAX; n];
        for (k, &v) in nodes.iter().enumerate() {
            slot[v as usize] = k as u32;
        }
        let mut at: Vec<Vec<(u32, u8)>> = vec![Vec::new(); nodes.len()];
        for (t, tri) in self.triangles.iter().enumerate() {
            for (k, &v) in tri.iter().enumerate() {
                if let Some(&s) = slot.get(v as usize)
                    && s != u32::MAX
                {
                    at[s as usize].push((t as u32, k as u8));
                }
            }
        }
        let mut boundary_of = std::collections::HashMap::new();
        for (i, &e) in self.boundary_edge_ids.iter().enumerate() {
            boundary_of.insert(e, i as u32);
        }
        let mut result = Vec::with_capacity(nodes.len());
        for (s, &v) in nodes.iter().enumerate() {
            let tris = &at[s];
            let local = |t: u32| tris.iter().find(|x| x.0 == t).map(|x| x.1 as usize);
            let mut used = vec![false; tris.len()];
            let mut fans = Vec::new();
            for (i, &(t0, k0)) in tris.iter().enumerate() {
                let k0 = k0 as usize;
                if self.neighbours[t0 as usize][k0] != NO_NEIGHBOUR {
                    continue;
                }
                // A fan starts at the boundary edge v → tri[k + 1] of triangle t0.
                let out_edge = boundary_of
                    .get(&self.triangle_edges[t0 as usize][k0])
                    .copied()
                    .ok_or_else(|| bad(v, "a fan's first edge is not a boundary edge"))?;
                let (mut t, mut k, mut idx) = (t0 as usize, k0, i);
                let mut count = 0;
                let in_edge = loop {
                    if used[idx] {
                        return Err(bad(v, "its triangles overlap"));
                    }
                    used[idx] = true;
                    count += 1;
                    let across = (k + 2) % 3;
                    let nb = self.neighbours[t][across];
                    if nb == NO_NEIGHBOUR {
                        break boundary_of
                            .get(&self.triangle_edges[t][across])
                            .copied()
                            .ok_or_else(|| bad(v, "a fan's last edge is not a boundary edge"))?;
                    }
                    let Some(kn) = local(nb) else {
                        return Err(bad(v, "a neighbour about it does not hold it"));
                    };
                    idx = tris.iter().position(|x| x.0 == nb).unwrap_or(idx);
                    (t, k) = (nb as usize, kn);
                };
                fans.push(Fan {
                    out_edge,
                    in_edge,
                    triangles: count,
                });
            }
            if used.contains(&false) {
                return Err(bad(
                    v,
                    "some of its triangles lie in no fan between its boundary edges",
                ));
            }
            result.push(TouchingNode { node: v, fans });
        }
        Ok(result)
    }

    /// Number of connected pieces (triangles connected through shared edges).
    pub fn components(&self) -> usize {
        let nt = self.triangles.len();
        let mut seen = vec![false; nt];
        let mut count = 0;
        let mut stack: Vec<u32> = Vec::new();
        for s in 0..nt {
            if seen[s] {
                continue;
            }
            seen[s] = true;
            stack.push(s as u32);
            while let Some(t) = stack.pop() {
                for &n in &self.neighbours[t as usize] {
                    if n != NO_NEIGHBOUR && !seen[n as usize] {
                        seen[n as usize] = true;
                        stack.push(n);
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
        if !self.regions.is_empty() && self.regions.len() != self.triangles.len() {
            return err(format!(
                "{} region entries for {} triangles",
                self.regions.len(),
                self.triangles.len()
            ));
        }
        if let Some(t) = self
            .regions
            .iter()
            .position(|&r| r as usize >= self.region_names.len())
        {
            return err(format!(
                "triangle {t} is in region {}, past the {} region names",
                self.regions[t],
                self.region_names.len()
            ));
        }
        if self.n_fixed > nc {
            return err(format!(
                "n_fixed = {} exceeds the {nc} corner nodes",
                self.n_fixed
            ));
        }
        if let Some(i) = self.points.par_iter().position_first(|p| !p.is_finite()) {
            return err(format!("node {i} is not finite: {:?}", self.points[i]));
        }
        // Indices, degenerate triangles and positive areas: the first bad triangle, found in
        // parallel and described in the order the checks are listed.
        let bad_triangle = |tri: &[u32; 3]| {
            tri.iter().any(|&v| v as usize >= nc)
                || tri[0] == tri[1]
                || tri[1] == tri[2]
                || tri[2] == tri[0]
                || !(self.signed_area_of(tri) > 0.0)
        };
        if let Some(t) = self
            .triangles
            .par_iter()
            .with_min_len(PAR_MIN)
            .position_first(bad_triangle)
        {
            let tri = self.triangles[t];
            if let Some(&v) = tri.iter().find(|&&v| v as usize >= nc) {
                return err(format!(
                    "triangle {t} refers to node {v}, past the {nc} corner nodes"
                ));
            }
            if tri[0] == tri[1] || tri[1] == tri[2] || tri[2] == tri[0] {
                return err(format!("triangle {t} repeats a node: {tri:?}"));
            }
            let a = self.signed_area_of(&tri);
            return err(format!("triangle {t} {tri:?} has non-positive area {a:e}"));
        }
        let mut used = vec![false; np];
        for &v in self.triangles.iter().flatten() {
            used[v as usize] = true;
        }
        // Topology lists: exactly what `rebuild_topology` makes of the triangles.
        self.check_topology()?;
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
        // Neighbour symmetry.
        if let Some(t) = self
            .neighbours
            .par_iter()
            .with_min_len(PAR_MIN)
            .enumerate()
            .position_first(|(t, ns)| {
                ns.iter().any(|&n| {
                    n != NO_NEIGHBOUR && !self.neighbours[n as usize].contains(&(t as u32))
                })
            })
        {
            let n = self.neighbours[t]
                .iter()
                .copied()
                .find(|&n| n != NO_NEIGHBOUR && !self.neighbours[n as usize].contains(&(t as u32)))
                .unwrap_or(NO_NEIGHBOUR);
            return err(format!(
                "triangle {t} lists {n} as neighbour but not the other way"
            ));
        }
        // Boundary: exactly one edge out and one in at each boundary corner.
        // (Saturating counts: a count past 255 is past 1, refused either way.)
        let mut out_deg = vec![0u8; np];
        let mut in_deg = vec![0u8; np];
        for e in &self.boundary_edges {
            out_deg[e[0] as usize] = out_deg[e[0] as usize].saturating_add(1);
            in_deg[e[1] as usize] = in_deg[e[1] as usize].saturating_add(1);
        }
        for v in 0..nc {
            if out_deg[v] != in_deg[v] {
                return err(format!("boundary edges do not close at node {v}"));
            }
        }
        // A node where the boundary touches itself: its triangles must form one fan per
        // boundary edge out of it (`validate_on` checks the geometry touches itself there).
        let touching = self.touching_fans()?;
        // Unused and duplicate nodes.
        if let Some(v) = (0..nc).find(|&v| !used[v]) {
            return err(format!("node {v} {:?} is in no triangle", self.points[v]));
        }
        if let Some((a, b)) = self.coinciding_nodes() {
            return err(format!(
                "nodes {a} and {b} coincide at {:?}",
                self.points[a as usize]
            ));
        }
        // Euler characteristic.
        // (A touching node counts once per fan: the mesh with its fans pulled apart.)
        let split = touching
            .iter()
            .map(|t| t.fans.len() as i64 - 1)
            .sum::<i64>();
        let chi = nc as i64 + split - self.edges.len() as i64 + self.triangles.len() as i64;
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
        self.check_conformity()
    }

    /// [`Mesh::validate`], and the mesh against a scene's compiled regions: the region names,
    /// each triangle's region at its centroid, every interface and curve node on its curve
    /// (see [`crate::regions::Regions::validate_mesh`]).
    pub fn validate_regions_on(
        &self,
        regions: &crate::regions::Regions,
    ) -> Result<(), InvalidMesh> {
        regions.validate_mesh(self)
    }

    /// Regions and inner edges: each inner edge an interior edge of the mesh with the regions
    /// of the triangles beside it as `left` / `right` and a named tag, listed once, sorted;
    /// and, where the mesh lists inner edges, every edge between triangles of different
    /// regions among them (a mesh read from a format without interface edges may carry
    /// regions alone).
    fn check_conformity(&self) -> Result<(), InvalidMesh> {
        let err = |s: String| Err(InvalidMesh(s));
        if self.inner_edges.is_empty() {
            return Ok(());
        }
        if self.region_names.is_empty() {
            return err("inner edges in a mesh without region names".into());
        }
        let nc = self.corner_count() as u32;
        let edge_id = |a: u32, b: u32| {
            let key = [a.min(b), a.max(b)];
            self.edges.binary_search(&key).ok()
        };
        let mut prev: Option<[u32; 2]> = None;
        let mut is_inner = vec![false; self.edges.len()];
        // The (at most two) triangles using each edge.
        let mut users = vec![[NO_NEIGHBOUR; 2]; self.edges.len()];
        for (t, te) in self.triangle_edges.iter().enumerate() {
            for &e in te {
                let u = &mut users[e as usize];
                if u[0] == NO_NEIGHBOUR {
                    u[0] = t as u32;
                } else {
                    u[1] = t as u32;
                }
            }
        }
        for (i, e) in self.inner_edges.iter().enumerate() {
            let [a, b] = e.nodes;
            if a >= nc || b >= nc || a == b {
                return err(format!("inner edge {i} has invalid nodes {:?}", e.nodes));
            }
            if prev.is_some_and(|p| p >= e.nodes) {
                return err(format!(
                    "inner edges are not sorted by nodes, or repeat one, at {i}: {:?}",
                    e.nodes
                ));
            }
            prev = Some(e.nodes);
            if e.tag as usize >= self.tag_names.len() {
                return err(format!(
                    "inner edge {i} {:?} has tag {} without a name",
                    e.nodes, e.tag
                ));
            }
            let n = self.region_names.len() as u32;
            if e.left >= n || e.right >= n {
                return err(format!(
                    "inner edge {i} {:?} names region {} or {}, past the {n} region names",
                    e.nodes, e.left, e.right
                ));
            }
            let Some(id) = edge_id(a, b) else {
                return err(format!(
                    "inner edge {i} {:?} is not an edge of the mesh",
                    e.nodes
                ));
            };
            if is_inner[id] {
                return err(format!("inner edge {i} {:?} is listed twice", e.nodes));
            }
            is_inner[id] = true;
            // The triangles beside it: the one with a → b (left) and the one with b → a.
            let mut left = None;
            let mut right = None;
            for &t in &users[id] {
                if t == NO_NEIGHBOUR {
                    continue;
                }
                let tri = self.triangles[t as usize];
                for k in 0..3 {
                    if tri[k] == a && tri[(k + 1) % 3] == b {
                        left = Some(t);
                    }
                    if tri[k] == b && tri[(k + 1) % 3] == a {
                        right = Some(t);
                    }
                }
            }
            let (Some(l), Some(r)) = (left, right) else {
                return err(format!(
                    "inner edge {i} {:?} from {:?} to {:?} is not an interior edge (a triangle on each side)",
                    e.nodes, self.points[a as usize], self.points[b as usize]
                ));
            };
            if self.region_of(l as usize) != e.left || self.region_of(r as usize) != e.right {
                return err(format!(
                    "inner edge {i} {:?} says regions {} | {}, the triangles beside it are in {} | {}",
                    e.nodes,
                    e.left,
                    e.right,
                    self.region_of(l as usize),
                    self.region_of(r as usize)
                ));
            }
        }
        // Every edge between two regions is an inner edge: the mesh conforms.
        for (t, nb) in self.neighbours.iter().enumerate() {
            for k in 0..3 {
                let u = nb[k];
                if u == NO_NEIGHBOUR || (u as usize) < t {
                    continue;
                }
                if self.region_of(t) != self.region_of(u as usize)
                    && !is_inner[self.triangle_edges[t][k] as usize]
                {
                    let tri = self.triangles[t];
                    let (a, b) = (tri[k], tri[(k + 1) % 3]);
                    return err(format!(
                        "edge {a}-{b} from {:?} to {:?} lies between regions {} and {} but is no interface edge: the mesh does not conform",
                        self.points[a as usize],
                        self.points[b as usize],
                        self.region_of(t),
                        self.region_of(u as usize)
                    ));
                }
            }
        }
        Ok(())
    }

    fn signed_area_of(&self, tri: &[u32; 3]) -> f64 {
        quality::signed_area(
            self.points[tri[0] as usize],
            self.points[tri[1] as usize],
            self.points[tri[2] as usize],
        )
    }

    /// Checks that `edges`, `triangle_edges`, `neighbours`, `boundary_edges`,
    /// `boundary_edge_ids` and `boundary_nodes` are exactly what [`Mesh::rebuild_topology`]
    /// makes of the triangles, without building them again: the edges strictly sorted with
    /// `a < b`, every local edge pointing at its own edge, every edge used once or twice,
    /// the neighbour across each local edge the other user of its edge, and the boundary
    /// the edges used once, in edge order, oriented as in their triangle. Called by
    /// [`Mesh::validate`] after the index and triangle checks.
    fn check_topology(&self) -> Result<(), InvalidMesh> {
        let mismatch = || {
            Err(InvalidMesh(
                "edges, triangle edges or neighbours do not match the triangles".into(),
            ))
        };
        let key = |e: &[u32; 2]| (u64::from(e[0]) << 32) | u64::from(e[1]);
        let ne = self.edges.len();
        if self.edges.par_iter().any(|e| e[0] >= e[1])
            || self
                .edges
                .par_windows(2)
                .with_min_len(PAR_MIN)
                .any(|w| key(&w[0]) >= key(&w[1]))
        {
            return mismatch();
        }
        let own_edges = |(tri, te): (&[u32; 3], &[u32; 3])| {
            (0..3).all(|k| {
                let (a, b) = (tri[k], tri[(k + 1) % 3]);
                self.edges[te[k] as usize] == [a.min(b), a.max(b)]
            })
        };
        if !self
            .triangles
            .par_iter()
            .with_min_len(PAR_MIN)
            .zip(self.triangle_edges.par_iter())
            .all(own_edges)
        {
            return mismatch();
        }
        // How many local edges use each edge.
        let mut uses = vec![0u8; ne];
        for &e in self.triangle_edges.iter().flatten() {
            uses[e as usize] = uses[e as usize].saturating_add(1);
        }
        if let Some(e) = uses.iter().position(|&u| u > 2) {
            return Err(InvalidMesh(format!(
                "edge {:?} is shared by more than two triangles",
                self.edges[e]
            )));
        }
        if uses.contains(&0) {
            return mismatch();
        }
        // Across an edge used twice, the neighbour is another triangle with that edge that
        // names this one back across it: with two users only, the other user. Across an
        // edge used once, none.
        let neighbours_right = |(t, ns): (usize, &[u32; 3])| {
            (0..3).all(|k| {
                let e = self.triangle_edges[t][k];
                match (uses[e as usize], ns[k]) {
                    (1, NO_NEIGHBOUR) => true,
                    (2, n) if n != NO_NEIGHBOUR && n as usize != t => {
                        let back = &self.triangle_edges[n as usize];
                        (0..3).any(|j| back[j] == e && self.neighbours[n as usize][j] == t as u32)
                    }
                    _ => false,
                }
            })
        };
        if !self
            .neighbours
            .par_iter()
            .with_min_len(PAR_MIN)
            .enumerate()
            .all(neighbours_right)
        {
            return mismatch();
        }
        // The boundary: the local edges with no neighbour (the edges used once), oriented
        // as in their triangle, in edge order.
        let boundary_wrong = || {
            Err(InvalidMesh(
                "boundary edges do not match the triangles".into(),
            ))
        };
        let mut boundary: Vec<(u32, [u32; 2])> = self
            .neighbours
            .par_iter()
            .with_min_len(PAR_MIN)
            .enumerate()
            .flat_map_iter(|(t, ns)| {
                let tri = self.triangles[t];
                (0..3)
                    .filter(move |&k| ns[k] == NO_NEIGHBOUR)
                    .map(move |k| (self.triangle_edges[t][k], [tri[k], tri[(k + 1) % 3]]))
            })
            .collect();
        boundary.sort_unstable_by_key(|b| b.0);
        if boundary.len() != self.boundary_edges.len()
            || boundary.len() != self.boundary_edge_ids.len()
            || boundary
                .iter()
                .zip(self.boundary_edges.iter().zip(&self.boundary_edge_ids))
                .any(|((e, be), (b, id))| e != id || be != b)
        {
            return boundary_wrong();
        }
        let mut bn: Vec<u32> = self.boundary_edges.iter().flatten().copied().collect();
        if let (Some(mid), true) = (&self.edge_midpoints, self.mid_nodes.is_some())
            && mid.len() == ne
        {
            bn.extend(self.boundary_edge_ids.iter().map(|&e| mid[e as usize]));
        }
        bn.sort_unstable();
        bn.dedup();
        if bn != self.boundary_nodes {
            return Err(InvalidMesh(
                "boundary nodes are not the end points of the boundary edges".into(),
            ));
        }
        Ok(())
    }

    /// Two nodes closer than `1e-12` times the extent, if any (the pair with the smallest
    /// x first, as a sweep in x finds it).
    fn coinciding_nodes(&self) -> Option<(u32, u32)> {
        let scale = self.extent().max(f64::MIN_POSITIVE);
        let tol = 1e-12 * scale;
        let mut order: Vec<(f64, u32)> = self
            .points
            .iter()
            .enumerate()
            .map(|(i, p)| (p.x, i as u32))
            .collect();
        order.par_sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        let n = order.len();
        let hit = (0..n)
            .into_par_iter()
            .with_min_len(PAR_MIN)
            .find_first(|&i| {
                let p = self.points[order[i].1 as usize];
                order[i + 1..]
                    .iter()
                    .take_while(|q| q.0 - p.x <= tol)
                    .any(|q| (self.points[q.1 as usize] - p).length() <= tol)
            })?;
        let p = self.points[order[hit].1 as usize];
        let j = order[hit + 1..]
            .iter()
            .find(|q| (self.points[q.1 as usize] - p).length() <= tol)?;
        Some((order[hit].1, j.1))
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
        for t in self.touching_fans()? {
            self.touches_itself(geometry, &t, tol)?;
        }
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
        self.validate_edges_on(geometry)?;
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

    /// The edge invariants of [`Mesh::validate_on`], which a centroid test misses (two
    /// surfaces of a thin feature joined across it): no edge leaves the domain (at 1/4, 1/2
    /// and 3/4 of every edge between corner nodes, `d/|∇d|` at most [`EDGE_OUTSIDE`] times
    /// the edge's length), and every boundary edge lies on the boundary (at its midpoint
    /// `|d|/|∇d|` at most [`EDGE_OFF_BOUNDARY`] times its length). `|∇d|` (forward
    /// differences) makes the test scale-free for level sets that are not distances; it is
    /// asked only where `d` alone could fail it.
    pub fn validate_edges_on(&self, geometry: &dyn Distance) -> Result<(), InvalidMesh> {
        if let Some((a, b, what, d)) = self.edge_off_domain(geometry) {
            let (pa, pb) = (self.points[a as usize], self.points[b as usize]);
            return Err(InvalidMesh(format!(
                "{what} {a}-{b} from {pa:?} to {pb:?} {}: d/|grad d| = {d:e} against its length {:e}",
                if what == "edge" {
                    "leaves the domain"
                } else {
                    "is off the boundary"
                },
                (pb - pa).length()
            )));
        }
        Ok(())
    }

    /// Whether the geometry really touches itself at the touching node `t` (and the mesh is
    /// not merely pinched where the domain is thin): between each two fans, on the bisector
    /// of the gap from one fan's last boundary edge to the next fan's first, the domain stays
    /// out, `d > -tol` at `s = r/2^j` (`j = 0..=40`, `r` half the shorter of the two edges)
    /// and `d > tol` at `r`. A domain thinner than the mesh there fails: the bisector runs
    /// into its interior.
    pub fn touches_itself(
        &self,
        geometry: &dyn Distance,
        t: &TouchingNode,
        tol: f64,
    ) -> Result<(), InvalidMesh> {
        let v = self.points[t.node as usize];
        let toward = |e: u32, out: bool| {
            let [a, b] = self.boundary_edges[e as usize];
            self.points[if out { b } else { a } as usize] - v
        };
        // The fans counter-clockwise by their first edge's direction.
        let mut fans = t.fans.clone();
        let angle = |d: DVec2| d.y.atan2(d.x);
        fans.sort_by(|a, b| {
            angle(toward(a.out_edge, true)).total_cmp(&angle(toward(b.out_edge, true)))
        });
        for (i, f) in fans.iter().enumerate() {
            let next = fans[(i + 1) % fans.len()];
            let (last, first) = (toward(f.in_edge, false), toward(next.out_edge, true));
            let gap = (angle(first) - angle(last)).rem_euclid(std::f64::consts::TAU);
            let dir = DVec2::from_angle(angle(last) + 0.5 * gap);
            let r = 0.5 * last.length().min(first.length());
            let inside = (0..=40).find_map(|j| {
                let q = v + dir * (r * 0.5f64.powi(j));
                let d = geometry.distance(q);
                (!(d > -tol) || (j == 0 && !(d > tol))).then_some((q, d))
            });
            if let Some((q, d)) = inside {
                return Err(InvalidMesh(format!(
                    "the boundary touches itself at node {} {v:?} but the domain does not: \
                     between two of its fans, at {q:?}, d = {d:e} (a pinch, the domain thinner \
                     than the mesh)",
                    t.node
                )));
            }
        }
        Ok(())
    }

    /// The first edge [`Mesh::validate_edges_on`] refuses: its nodes, `"edge"` or `"boundary
    /// edge"`, and `d/|∇d|` where it fails.
    pub fn edge_off_domain(
        &self,
        geometry: &dyn Distance,
    ) -> Option<(u32, u32, &'static str, f64)> {
        edge_off_domain(&self.points, &self.edges, &self.boundary_edges, geometry)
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

/// The first of `edges` (unique, any order) with a point of `SAMPLES` outside the domain by more than [`EDGE_OUTSIDE`] of its length, or two such points outside whose
/// normals (`∇d`) point against each other (by more than 104°: the two sides of a thin
/// feature), then the first of `boundary_edges`
/// whose midpoint lies off the boundary by more than [`EDGE_OFF_BOUNDARY`] of its length (both
/// by `d/|∇d|`, forward differences, so that level sets that are not distances are measured
/// alike): its nodes, `"edge"` or `"boundary edge"`, and `d/|∇d|` there. The distances are
/// asked in one batch per chunk of points; the gradients only where a point could fail.
pub fn edge_off_domain(
    points: &[DVec2],
    edges: &[[u32; 2]],
    boundary_edges: &[[u32; 2]],
    geometry: &dyn Distance,
) -> Option<(u32, u32, &'static str, f64)> {
    const S: usize = SAMPLES.len();
    // Edges per block of the first pass: its points and distances take O(BLOCK) memory, not
    // O(edges) (5 points an edge: 0.5 GiB for the edges of a million nodes).
    const BLOCK: usize = 1 << 16;
    let length = |e: &[u32; 2]| (points[e[1] as usize] - points[e[0] as usize]).length();
    let samples = |e: &[u32; 2]| {
        let (a, b) = (points[e[0] as usize], points[e[1] as usize]);
        SAMPLES.map(|s| a + (b - a) * s)
    };
    let distances = |pts: &[DVec2], d: &mut Vec<f64>| {
        d.clear();
        d.resize(pts.len(), 0.0);
        d.par_chunks_mut(PAR_MIN)
            .zip(pts.par_chunks(PAR_MIN))
            .for_each(|(out, ps)| {
                let mut v = Vec::with_capacity(ps.len());
                geometry.distance_many(ps, &mut v);
                out.copy_from_slice(&v);
            });
    };
    // First pass, block by block: the edges with a sample point outside (`!(d <= 0)`: only
    // those can fail) and their distances.
    let (mut pts, mut d) = (Vec::with_capacity(S * BLOCK.min(edges.len())), Vec::new());
    let mut outside: Vec<usize> = Vec::new();
    let mut d_out: Vec<f64> = Vec::new();
    for (c, block) in edges.chunks(BLOCK).enumerate() {
        pts.clear();
        pts.extend(block.iter().flat_map(samples));
        distances(&pts, &mut d);
        for (j, ds) in d.chunks_exact(S).enumerate() {
            if ds.iter().any(|&x| !(x <= 0.0)) {
                outside.push(c * BLOCK + j);
                d_out.extend_from_slice(ds);
            }
        }
    }
    // The asked points: those of the edges outside, then the boundary edges' midpoints.
    pts.clear();
    pts.extend(outside.iter().flat_map(|&k| samples(&edges[k])));
    let n_out = pts.len();
    pts.extend(
        boundary_edges
            .iter()
            .map(|e| (points[e[0] as usize] + points[e[1] as usize]) * 0.5),
    );
    distances(&pts[n_out..], &mut d);
    d_out.extend_from_slice(&d);
    let d = d_out;
    let edge_of = |i: usize| {
        if i < n_out {
            &edges[outside[i / S]]
        } else {
            &boundary_edges[i - n_out]
        }
    };
    // The gradients where a point could fail (the points of edges outside, the boundary
    // edges' midpoints), in one batch: forward differences of a millionth of the shortest
    // edge among them.
    let asked: Vec<usize> = (0..n_out)
        .filter(|&i| !(d[i] <= 0.0))
        .chain(n_out..pts.len())
        .collect();
    let h = 1e-6
        * asked
            .iter()
            .map(|&i| length(edge_of(i)))
            .filter(|&l| l > 0.0)
            .fold(f64::INFINITY, f64::min);
    let mut grad = vec![DVec2::ZERO; pts.len()];
    if h.is_finite() {
        let batch: Vec<DVec2> = asked.iter().map(|&i| pts[i]).collect();
        let mut out = Vec::with_capacity(batch.len());
        geometry.distance_gradient_many(&batch, h, &mut out);
        for (&i, &(_, g)) in asked.iter().zip(&out) {
            grad[i] = g;
        }
    }
    let normalised = |i: usize| {
        let g = grad[i].length();
        // A level set flat at a point: exactly on it counts as on (a mesh from arrays has
        // d = 0 everywhere), off it as off by any amount.
        if g > 0.0 {
            d[i] / g
        } else if d[i] == 0.0 {
            0.0
        } else {
            f64::INFINITY
        }
    };
    // The edges with every point inside pass: only those outside are checked, in order.
    for (m, &k) in outside.iter().enumerate() {
        let e = &edges[k];
        let l = length(e);
        // Only a point outside can fail: deep outside, or outside near two sides that face
        // each other (the normals of its points outside opposed: a chord of a hole's
        // boundary keeps them within the arc's angle).
        let mut normals = [DVec2::ZERO; SAMPLES.len()];
        let mut deepest: f64 = 0.0;
        for (s, i) in (S * m..S * m + S).enumerate() {
            if !(d[i] <= 0.0) {
                let dn = normalised(i);
                if !(dn <= EDGE_OUTSIDE * l) {
                    return Some((e[0], e[1], "edge", dn));
                }
                deepest = deepest.max(dn);
                if dn > 1e-9 * l {
                    normals[s] = grad[i].normalize_or_zero();
                }
            }
        }
        let opposed = (0..S).any(|s| (s + 1..S).any(|t| normals[s].dot(normals[t]) < -0.25));
        if opposed {
            return Some((e[0], e[1], "edge", deepest));
        }
    }
    for (k, e) in boundary_edges.iter().enumerate() {
        let i = n_out + k;
        let l = length(e);
        let dn = normalised(i).abs();
        if !(dn <= EDGE_OFF_BOUNDARY * l) {
            return Some((e[0], e[1], "boundary edge", dn));
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The sequential check `validate` was before it was made parallel and stopped cloning
    /// the mesh: the verdicts of both are compared on broken meshes.
    fn validate_reference(m: &Mesh) -> Result<(), InvalidMesh> {
        let this = m;
        let err = |s: String| Err(InvalidMesh(s));
        this.check_indices()?;
        let np = this.points.len();
        let nc = this.corner_count();
        if this.triangles.is_empty() {
            return err("the mesh has no triangle".into());
        }
        if this.n_fixed > nc {
            return err(format!(
                "n_fixed = {} exceeds the {nc} corner nodes",
                this.n_fixed
            ));
        }
        if let Some(i) = this.points.iter().position(|p| !p.is_finite()) {
            return err(format!("node {i} is not finite: {:?}", this.points[i]));
        }
        // Indices, degenerate triangles and positive areas.
        let mut used = vec![false; np];
        for (t, tri) in this.triangles.iter().enumerate() {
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
                this.points[tri[0] as usize],
                this.points[tri[1] as usize],
                this.points[tri[2] as usize],
            );
            if !(a > 0.0) {
                return err(format!("triangle {t} {tri:?} has non-positive area {a:e}"));
            }
        }
        // Topology lists consistent with the triangles.
        let mut fresh = this.clone();
        fresh.rebuild_topology();
        if fresh.edges != this.edges
            || fresh.triangle_edges != this.triangle_edges
            || fresh.neighbours != this.neighbours
        {
            return err("edges, triangle edges or neighbours do not match the triangles".into());
        }
        if fresh.boundary_edges != this.boundary_edges
            || fresh.boundary_edge_ids != this.boundary_edge_ids
        {
            return err("boundary edges do not match the triangles".into());
        }
        if fresh.boundary_nodes != this.boundary_nodes {
            return err("boundary nodes are not the end points of the boundary edges".into());
        }
        if this.boundary_tags.len() != this.boundary_edges.len() {
            return err("one boundary tag per boundary edge expected".into());
        }
        if let Some(t) = this
            .boundary_tags
            .iter()
            .find(|&&t| t as usize >= this.tag_names.len())
        {
            return err(format!("boundary tag {t} has no name"));
        }
        // Each edge used by one or two triangles.
        let mut uses = vec![0u8; this.edges.len()];
        for te in &this.triangle_edges {
            for &e in te {
                uses[e as usize] = uses[e as usize].saturating_add(1);
            }
        }
        if let Some(e) = uses.iter().position(|&u| u > 2) {
            return err(format!(
                "edge {:?} is shared by more than two triangles",
                this.edges[e]
            ));
        }
        // Neighbour symmetry.
        for (t, ns) in this.neighbours.iter().enumerate() {
            for &n in ns {
                if n != NO_NEIGHBOUR && !this.neighbours[n as usize].contains(&(t as u32)) {
                    return err(format!(
                        "triangle {t} lists {n} as neighbour but not the other way"
                    ));
                }
            }
        }
        // Boundary: exactly one edge out and one in at each boundary corner.
        let mut out_deg = vec![0u32; np];
        let mut in_deg = vec![0u32; np];
        for e in &this.boundary_edges {
            out_deg[e[0] as usize] += 1;
            in_deg[e[1] as usize] += 1;
        }
        for v in 0..nc {
            if out_deg[v] != in_deg[v] {
                return err(format!("boundary edges do not close at node {v}"));
            }
        }
        // A node where the boundary touches itself: its triangles must form one fan per
        // boundary edge out of it (`validate_on` checks the geometry touches itself there).
        let touching = this.touching_fans()?;
        // Unused and duplicate nodes.
        if let Some(v) = (0..nc).find(|&v| !used[v]) {
            return err(format!("node {v} {:?} is in no triangle", this.points[v]));
        }
        let scale = this.extent().max(f64::MIN_POSITIVE);
        let mut order: Vec<u32> = (0..np as u32).collect();
        order.sort_unstable_by(|&a, &b| {
            this.points[a as usize]
                .x
                .total_cmp(&this.points[b as usize].x)
        });
        let tol = 1e-12 * scale;
        for i in 0..order.len() {
            let p = this.points[order[i] as usize];
            for &j in &order[i + 1..] {
                let q = this.points[j as usize];
                if q.x - p.x > tol {
                    break;
                }
                if (q - p).length() <= tol {
                    return err(format!("nodes {} and {j} coincide at {p:?}", order[i]));
                }
            }
        }
        // Euler characteristic.
        let split = touching
            .iter()
            .map(|t| t.fans.len() as i64 - 1)
            .sum::<i64>();
        let chi = nc as i64 + split - this.edges.len() as i64 + this.triangles.len() as i64;
        let expect = 2 * this.components() as i64 - this.boundary_loops() as i64;
        if chi != expect {
            return err(format!(
                "Euler characteristic V - E + F = {chi} but 2·components - boundary loops = {expect}: the mesh overlaps itself"
            ));
        }
        // Quadratic elements.
        if let Some(mid) = &this.mid_nodes {
            let Some(em) = &this.edge_midpoints else {
                return err("6-node mesh without edge midpoints".into());
            };
            if mid.len() != this.triangles.len() || em.len() != this.edges.len() {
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
                    if m[k] != em[this.triangle_edges[t][k] as usize] {
                        return err(format!(
                            "triangle {t} midpoint {k} is not the node of its edge"
                        ));
                    }
                }
            }
        }
        Ok(())
    }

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

    /// A structured `n × n` square of `2n²` triangles (more than the parallel chunk size
    /// for n ≥ 46), its diagonals alternating.
    fn grid(n: u32) -> Mesh {
        let mut p = Vec::new();
        for j in 0..=n {
            for i in 0..=n {
                p.push(DVec2::new(f64::from(i), f64::from(j)) / f64::from(n));
            }
        }
        let id = |i: u32, j: u32| j * (n + 1) + i;
        let mut t = Vec::new();
        for j in 0..n {
            for i in 0..n {
                let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
                if (i + j) % 2 == 0 {
                    t.push([a, b, c]);
                    t.push([a, c, d]);
                } else {
                    t.push([a, b, d]);
                    t.push([b, c, d]);
                }
            }
        }
        Mesh::from_triangles(p, t, 0)
    }

    /// The 6-node version of `m` (straight midpoints), built by hand.
    fn quadratic(m: &Mesh) -> Mesh {
        let mut q = m.clone();
        let nc = q.points.len() as u32;
        let em: Vec<u32> = (0..q.edges.len() as u32).map(|e| nc + e).collect();
        for e in &q.edges {
            q.points
                .push(0.5 * (m.points[e[0] as usize] + m.points[e[1] as usize]));
        }
        q.mid_nodes = Some(
            q.triangle_edges
                .iter()
                .map(|te| [em[te[0] as usize], em[te[1] as usize], em[te[2] as usize]])
                .collect(),
        );
        q.edge_midpoints = Some(em);
        q.rebuild_topology();
        q
    }

    /// Each way of breaking one invariant, applied to `base` (which must be valid); the
    /// names say what breaks.
    fn broken(base: &Mesh) -> Vec<(&'static str, Mesh)> {
        let mut out: Vec<(&'static str, Mesh)> = Vec::new();
        let nt = base.triangles.len();
        let mid = nt / 2;
        let interior = (0..nt)
            .find(|&t| base.neighbours[t].iter().all(|&n| n != NO_NEIGHBOUR))
            .expect("an interior triangle");
        let mut add = |name, f: &dyn Fn(&mut Mesh)| {
            let mut m = base.clone();
            f(&mut m);
            out.push((name, m));
        };
        add("a node at infinity", &|m| m.points[1].x = f64::INFINITY);
        add("a NaN node", &|m| {
            let last = m.points.len() - 1;
            m.points[last].y = f64::NAN;
        });
        add("a clockwise triangle", &|m| {
            m.triangles[mid].swap(0, 1);
            m.rebuild_topology();
        });
        add("a triangle repeating a node", &|m| {
            m.triangles[mid][1] = m.triangles[mid][0];
        });
        add("a flat triangle", &|m| {
            let [a, b, c] = m.triangles[interior];
            m.points[c as usize] = 0.5 * (m.points[a as usize] + m.points[b as usize]);
        });
        add("n_fixed past the corners", &|m| {
            m.n_fixed = m.corner_count() + 1
        });
        add("two edges swapped", &|m| m.edges.swap(3, 4));
        add("an edge backwards", &|m| m.edges[5].swap(0, 1));
        add("a duplicated edge", &|m| {
            let e = m.edges[6];
            m.edges[7] = e;
        });
        add("a local edge pointing at another edge", &|m| {
            m.triangle_edges[mid].swap(0, 1);
        });
        add("a wrong neighbour", &|m| {
            m.neighbours[interior][0] = m.neighbours[interior][1];
        });
        add("a lost neighbour", &|m| {
            m.neighbours[interior][2] = NO_NEIGHBOUR
        });
        add("a neighbour on the boundary", &|m| {
            let (t, k) = (0..m.triangles.len())
                .flat_map(|t| (0..3).map(move |k| (t, k)))
                .find(|&(t, k)| m.neighbours[t][k] == NO_NEIGHBOUR)
                .unwrap();
            m.neighbours[t][k] = if t == 0 { 1 } else { 0 };
        });
        add("a boundary edge reversed", &|m| {
            m.boundary_edges[2].swap(0, 1)
        });
        add("boundary edges out of order", &|m| {
            m.boundary_edges.swap(0, 1);
            m.boundary_edge_ids.swap(0, 1);
        });
        add("a wrong boundary edge id", &|m| {
            m.boundary_edge_ids[1] = m.boundary_edge_ids[0];
        });
        add("a boundary edge missing", &|m| {
            m.boundary_edges.pop();
            m.boundary_edge_ids.pop();
            m.boundary_tags.pop();
        });
        add("an extra boundary edge", &|m| {
            let e = m.triangle_edges[interior][0];
            m.boundary_edges.push(m.edges[e as usize]);
            m.boundary_edge_ids.push(e);
            m.boundary_tags.push(0);
        });
        add("a boundary node missing", &|m| {
            m.boundary_nodes.remove(1);
        });
        add("an interior node on the boundary list", &|m| {
            let v = m.triangles[interior]
                .into_iter()
                .find(|v| m.boundary_nodes.binary_search(v).is_err())
                .unwrap_or(0);
            m.boundary_nodes.push(v);
            m.boundary_nodes.sort_unstable();
        });
        add("a boundary tag without a name", &|m| m.boundary_tags[0] = 7);
        add("an edge of three triangles", &|m| {
            let [a, b, _] = m.triangles[interior];
            let far = m.triangles[(interior + nt / 3) % nt][2];
            let mut tri = [a, b, far];
            if m.signed_area_of(&tri) < 0.0 {
                tri = [b, a, far];
            }
            m.triangles.push(tri);
            if let Some(mid) = m.mid_nodes.as_mut() {
                let r = mid[interior];
                mid.push(r);
            }
            m.rebuild_topology();
        });
        add("an unused node", &|m| {
            if m.mid_nodes.is_none() {
                m.points.push(DVec2::new(3.0, 3.0));
                m.rebuild_topology();
            } else {
                m.edge_midpoints.as_mut().unwrap()[0] = 0;
            }
        });
        add("two coinciding nodes", &|m| {
            // A second copy of the mesh beside it, touching it at one corner with a node of
            // its own there.
            let nc = m.corner_count() as u32;
            let (x1, x0) = (
                m.points.iter().map(|p| p.x).fold(f64::MIN, f64::max),
                m.points.iter().map(|p| p.x).fold(f64::MAX, f64::min),
            );
            let shift = DVec2::new(x1 - x0, 0.0);
            let mut c = Mesh::from_triangles(
                m.points[..nc as usize].iter().map(|&p| p + shift).collect(),
                m.triangles.clone(),
                0,
            );
            let mut p = m.points[..nc as usize].to_vec();
            p.append(&mut c.points);
            let mut t = m.triangles.clone();
            t.extend(c.triangles.drain(..).map(|t| t.map(|v| v + nc)));
            *m = Mesh::from_triangles(p, t, 0);
        });
        add("6-node lists on a 3-node mesh", &|m| {
            if m.mid_nodes.is_none() {
                m.mid_nodes = Some(vec![[0, 1, 2]; m.triangles.len()]);
            } else {
                m.edge_midpoints = None;
            }
        });
        add("a midpoint of the wrong edge", &|m| {
            if let Some(mid) = m.mid_nodes.as_mut() {
                mid[interior].swap(0, 1);
            } else {
                m.triangles.truncate(0);
                m.rebuild_topology();
            }
        });
        out
    }

    #[test]
    fn validate_refuses_each_broken_invariant_as_the_sequential_check_did() {
        for (label, base) in [
            ("a 4 × 4 grid", grid(4)),
            ("a 60 × 60 grid", grid(60)),
            ("a 6-node 4 × 4 grid", quadratic(&grid(4))),
            ("a 6-node 50 × 50 grid", quadratic(&grid(50))),
        ] {
            assert_eq!(base.validate(), Ok(()), "{label}");
            assert_eq!(validate_reference(&base), Ok(()), "{label}");
            for (what, m) in broken(&base) {
                let new = m.validate();
                let old = validate_reference(&m);
                assert!(new.is_err(), "{label}, {what}: accepted");
                assert!(old.is_err(), "{label}, {what}: the old check accepted it");
                // The same words, except which pair of coinciding nodes is named (the
                // sort in x breaks ties differently).
                if what == "two coinciding nodes" {
                    assert!(new.unwrap_err().0.contains("coincide at"), "{label}");
                } else {
                    assert_eq!(new, old, "{label}, {what}");
                }
            }
        }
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
