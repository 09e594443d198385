//! What the ASCII ([`super::msh`]) and binary ([`super::msh_binary`]) Gmsh readers and
//! writers share: physical names and groups, lines by tag, bounding boxes, element sizes, the
//! parsed contents and the numbering into a [`Mesh`]. A leaf: it uses neither of them.

use std::collections::HashMap;
use std::io::{self, Write};
use std::path::Path;

use glam::DVec2;

use super::{IoError, RawMesh};
use crate::mesh::Mesh;

/// A tag name as Gmsh reads it between quotes on one line: a `"` becomes `'`, a line break
/// or other control character a space (Gmsh has no escape inside a quoted name).
pub(crate) fn quoted(name: &str) -> String {
    name.chars()
        .map(|c| match c {
            '"' => '\'',
            c if c.is_control() => ' ',
            c => c,
        })
        .collect()
}

/// The physical groups of a mesh: one per distinct (quoted) tag name, so tags that share a
/// name (a `Named` node over several pieces) share a group; then one surface group per
/// region (a mesh without regions: the one region `"domain"`).
pub(crate) struct Groups {
    /// The 1-based physical group of each boundary (or inner edge) tag.
    pub of_tag: Vec<usize>,
    /// The name of each group, in order (group `i + 1`).
    pub names: Vec<String>,
    /// The physical surface group of the triangles of region 0.
    pub domain: usize,
    /// The (quoted) name of each region; region `r` is group `domain + r`.
    pub regions: Vec<String>,
}

impl Groups {
    pub fn of(mesh: &Mesh) -> Self {
        let mut index: HashMap<String, usize> = HashMap::new();
        let mut names = Vec::new();
        let of_tag = mesh
            .tag_names
            .iter()
            .map(|n| {
                let q = quoted(n);
                *index.entry(q.clone()).or_insert_with(|| {
                    names.push(q);
                    names.len()
                })
            })
            .collect();
        let domain = names.len() + 1;
        let regions = super::region_names(mesh)
            .iter()
            .map(|n| quoted(n))
            .collect();
        Groups {
            of_tag,
            names,
            domain,
            regions,
        }
    }

    /// The physical surface group of region `r`.
    pub fn region(&self, r: u32) -> usize {
        self.domain + r as usize
    }
}

pub(crate) fn write_physical_names<W: Write>(w: &mut W, groups: &Groups) -> io::Result<()> {
    writeln!(w, "$PhysicalNames")?;
    writeln!(w, "{}", groups.names.len() + groups.regions.len())?;
    for (i, name) in groups.names.iter().enumerate() {
        writeln!(w, "1 {} \"{name}\"", i + 1)?;
    }
    for (r, name) in groups.regions.iter().enumerate() {
        writeln!(w, "2 {} \"{name}\"", groups.domain + r)?;
    }
    writeln!(w, "$EndPhysicalNames")
}

/// The boundary edges of each tag, in order, then the inner edges of the tag (a counting
/// sort into buffers reserved fallibly; each line's nodes come from [`LinesByTag::line`]).
pub(crate) struct LinesByTag {
    /// Lines of tag `k` are `order[start[k]..start[k + 1]]`: boundary edge `i` as `i`,
    /// inner edge `j` as `nb + j`.
    start: Vec<usize>,
    order: Vec<u32>,
    nb: usize,
}

impl LinesByTag {
    pub fn of(mesh: &Mesh) -> io::Result<Self> {
        let k = mesh.tag_names.len();
        let nb = mesh.boundary_edges.len();
        let tags = || {
            mesh.boundary_tags
                .iter()
                .copied()
                .chain(mesh.inner_edges.iter().map(|e| e.tag))
        };
        let mut start = super::try_filled("the boundary edges by tag", k + 1, 0usize)?;
        for tag in tags() {
            start[tag as usize + 1] += 1;
        }
        for i in 0..k {
            start[i + 1] += start[i];
        }
        let mut next = super::try_collect("the boundary edges by tag", start[..k].iter().copied())?;
        let mut order = super::try_filled("the boundary edges by tag", start[k], 0u32)?;
        for (i, tag) in tags().enumerate() {
            order[next[tag as usize]] = i as u32;
            next[tag as usize] += 1;
        }
        Ok(LinesByTag { start, order, nb })
    }

    /// The lines of tag `k`: boundary edges, then inner edges (see [`LinesByTag::line`]).
    pub fn edges(&self, k: usize) -> &[u32] {
        &self.order[self.start[k]..self.start[k + 1]]
    }

    /// The nodes of line `id` of [`LinesByTag::edges`] as a line element.
    pub fn line(&self, mesh: &Mesh, id: u32) -> ([u32; 3], usize) {
        let id = id as usize;
        if id < self.nb {
            super::boundary_line(mesh, id)
        } else {
            super::inner_line(mesh, id - self.nb)
        }
    }

    /// How many lines there are (boundary and inner edges).
    pub fn len(&self) -> usize {
        self.order.len()
    }

    /// The nodes of the lines of tag `k`, ends and midpoints.
    pub fn nodes<'a>(&'a self, mesh: &'a Mesh, k: usize) -> impl Iterator<Item = u32> + 'a {
        self.edges(k).iter().flat_map(move |&i| {
            let (l, n) = self.line(mesh, i);
            l.into_iter().take(n)
        })
    }
}

/// The triangles of each region, each in increasing order (a counting sort).
pub(crate) struct TrianglesByRegion {
    start: Vec<usize>,
    order: Vec<u32>,
}

impl TrianglesByRegion {
    pub fn of(mesh: &Mesh) -> io::Result<Self> {
        let k = super::region_names(mesh).len();
        let nt = mesh.triangles.len();
        let mut start = super::try_filled("the triangles by region", k + 1, 0usize)?;
        for t in 0..nt {
            start[mesh.region_of(t) as usize + 1] += 1;
        }
        for i in 0..k {
            start[i + 1] += start[i];
        }
        let mut next = super::try_collect("the triangles by region", start[..k].iter().copied())?;
        let mut order = super::try_filled("the triangles by region", nt, 0u32)?;
        for t in 0..nt {
            let r = mesh.region_of(t) as usize;
            order[next[r]] = t as u32;
            next[r] += 1;
        }
        Ok(TrianglesByRegion { start, order })
    }

    /// The triangles of region `r`.
    pub fn of_region(&self, r: usize) -> &[u32] {
        &self.order[self.start[r]..self.start[r + 1]]
    }

    /// The regions with triangles.
    pub fn used(&self) -> impl Iterator<Item = usize> + '_ {
        (0..self.start.len() - 1).filter(|&r| self.start[r] < self.start[r + 1])
    }

    /// The region count.
    pub fn regions(&self) -> usize {
        self.start.len() - 1
    }
}

/// The curve entities (1-based tags) bounding each region's surface entity: the tags of
/// the boundary edges along its triangles and of the inner edges beside it, increasing.
pub(crate) fn surface_curves(mesh: &Mesh, by_tag: &LinesByTag, regions: usize) -> Vec<Vec<usize>> {
    let k = mesh.tag_names.len();
    let mut seen = vec![vec![false; k]; regions];
    if regions == 1 {
        for (t, s) in seen[0].iter_mut().enumerate() {
            *s = !by_tag.edges(t).is_empty();
        }
    } else {
        let mut tri_of_edge = vec![0u32; mesh.edges.len()];
        for (t, te) in mesh.triangle_edges.iter().enumerate() {
            for &e in te {
                tri_of_edge[e as usize] = t as u32;
            }
        }
        for (i, &e) in mesh.boundary_edge_ids.iter().enumerate() {
            let r = mesh.region_of(tri_of_edge[e as usize] as usize) as usize;
            seen[r][mesh.boundary_tags[i] as usize] = true;
        }
        for e in &mesh.inner_edges {
            seen[e.left as usize][e.tag as usize] = true;
            seen[e.right as usize][e.tag as usize] = true;
        }
    }
    seen.iter()
        .map(|s| (0..k).filter(|&t| s[t]).map(|t| t + 1).collect())
        .collect()
}

/// The bounding box of region `r`'s nodes (every node where there is one region).
pub(crate) fn region_bbox(mesh: &Mesh, by_region: &TrianglesByRegion, r: usize) -> [f64; 4] {
    if by_region.regions() == 1 {
        return bbox(mesh, 0..mesh.points.len() as u32);
    }
    bbox(
        mesh,
        by_region.of_region(r).iter().flat_map(|&t| {
            let (nodes, n) = super::triangle_nodes(mesh, t as usize);
            nodes.into_iter().take(n)
        }),
    )
}

pub(crate) fn bbox(mesh: &Mesh, nodes: impl Iterator<Item = u32>) -> [f64; 4] {
    let mut lo = DVec2::splat(f64::INFINITY);
    let mut hi = DVec2::splat(f64::NEG_INFINITY);
    for v in nodes {
        lo = lo.min(mesh.points[v as usize]);
        hi = hi.max(mesh.points[v as usize]);
    }
    if lo.x > hi.x {
        [0.0; 4]
    } else {
        [lo.x, lo.y, hi.x, hi.y]
    }
}

/// Nodes per element of the Gmsh types this reader can skip or use.
pub(crate) fn nodes_of_type(t: u32) -> Option<usize> {
    Some(match t {
        1 => 2,
        2 => 3,
        3 => 4,
        4 => 4,
        5 => 8,
        6 => 6,
        7 => 5,
        8 => 3,
        9 => 6,
        10 => 9,
        11 => 10,
        15 => 1,
        16 => 8,
        _ => return None,
    })
}

/// What an MSH file holds, before numbering: the ASCII and binary readers both fill it.
#[derive(Default)]
pub(crate) struct Parsed {
    /// `$PhysicalNames`: dimension, tag, name.
    pub names: Vec<(u32, i64, String)>,
    /// Physical tag of each entity `(dim, tag)`.
    pub entity_physical: HashMap<(u32, i64), i64>,
    /// Node tags and coordinates.
    pub nodes: Vec<(i64, DVec2)>,
    /// Triangles as node tags: 3 corners, then for 6 nodes the midpoints.
    pub triangles: Vec<Vec<i64>>,
    /// The element tag and the physical group of each triangle.
    pub triangle_ids: Vec<(i64, i64)>,
    /// Lines as node tags, with their physical group.
    pub lines: Vec<([i64; 2], i64)>,
}

pub(crate) fn build(path: &Path, mut p: Parsed) -> Result<Mesh, IoError> {
    p.nodes.sort_by_key(|n| n.0);
    if let Some(w) = p.nodes.windows(2).find(|w| w[0].0 == w[1].0) {
        return Err(IoError::invalid(
            path,
            format!("node tag {} appears twice", w[0].0),
        ));
    }
    let index: HashMap<i64, u32> = p
        .nodes
        .iter()
        .enumerate()
        .map(|(i, n)| (n.0, i as u32))
        .collect();
    let look = |tag: i64| {
        index.get(&tag).copied().ok_or_else(|| {
            IoError::invalid(
                path,
                format!("an element refers to node tag {tag}, which is not in $Nodes"),
            )
        })
    };
    // Triangles in the order of their element tags (a file that groups them by region
    // numbers them in the mesh's order).
    if p.triangle_ids.len() == p.triangles.len()
        && p.triangle_ids.windows(2).any(|w| w[0].0 > w[1].0)
    {
        let mut order: Vec<usize> = (0..p.triangles.len()).collect();
        order.sort_by_key(|&i| p.triangle_ids[i].0);
        p.triangles = order
            .iter()
            .map(|&i| std::mem::take(&mut p.triangles[i]))
            .collect();
        p.triangle_ids = order.iter().map(|&i| p.triangle_ids[i]).collect();
    }
    let width = p.triangles.first().map_or(3, Vec::len);
    if p.triangles.iter().any(|t| t.len() != width) {
        return Err(IoError::invalid(
            path,
            "the file mixes 3-node and 6-node triangles",
        ));
    }
    let mut triangles = Vec::with_capacity(p.triangles.len());
    let mut mids = Vec::new();
    for t in &p.triangles {
        triangles.push([look(t[0])?, look(t[1])?, look(t[2])?]);
        if width == 6 {
            mids.push([look(t[3])?, look(t[4])?, look(t[5])?]);
        }
    }
    let mut lines = Vec::with_capacity(p.lines.len());
    for (l, g) in &p.lines {
        lines.push(([look(l[0])?, look(l[1])?], *g));
    }
    let names: Vec<(i64, String)> = p
        .names
        .iter()
        .filter(|n| n.0 == 1)
        .map(|n| (n.1, n.2.clone()))
        .collect();
    let (tag_names, lines) = super::tags_from_groups(&names, lines);
    let surface_names: Vec<(i64, String)> = p
        .names
        .iter()
        .filter(|n| n.0 == 2)
        .map(|n| (n.1, n.2.clone()))
        .collect();
    let groups: Vec<i64> = p.triangle_ids.iter().map(|t| t.1).collect();
    let (region_names, regions) = if groups.len() == triangles.len() {
        super::regions_from_groups(&surface_names, &groups)
    } else {
        (Vec::new(), Vec::new())
    };
    RawMesh {
        points: p.nodes.iter().map(|n| n.1).collect(),
        triangles,
        mid_nodes: (width == 6).then_some(mids),
        lines,
        tag_names,
        n_fixed: 0,
        regions,
        region_names,
    }
    .build(path)
}
