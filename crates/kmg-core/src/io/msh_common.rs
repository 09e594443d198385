//! What the ASCII ([`super::msh`]) and binary ([`super::msh_binary`]) Gmsh readers and
//! writers share: physical names and groups, lines by tag, bounding boxes, element sizes, the
//! parsed contents and the numbering into a [`Mesh`]. A leaf: it uses neither of them.

use std::collections::HashMap;
use std::io::{self, Write};
use std::path::Path;

use glam::DVec2;

use super::{IoError, RawMesh};
use crate::mesh::Mesh;

/// Name of the physical surface group of the triangles.
pub(crate) const DOMAIN: &str = "domain";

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
/// name (a `Named` node over several pieces) share a group; the domain comes last.
pub(crate) struct Groups {
    /// The 1-based physical group of each boundary tag.
    pub of_tag: Vec<usize>,
    /// The name of each group, in order (group `i + 1`).
    pub names: Vec<String>,
    /// The physical group of the triangles.
    pub domain: usize,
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
        Groups {
            of_tag,
            names,
            domain,
        }
    }
}

pub(crate) fn write_physical_names<W: Write>(w: &mut W, groups: &Groups) -> io::Result<()> {
    writeln!(w, "$PhysicalNames")?;
    writeln!(w, "{}", groups.names.len() + 1)?;
    for (i, name) in groups.names.iter().enumerate() {
        writeln!(w, "1 {} \"{name}\"", i + 1)?;
    }
    writeln!(w, "2 {} \"{DOMAIN}\"", groups.domain)?;
    writeln!(w, "$EndPhysicalNames")
}

/// The boundary edges of each tag, in order (a counting sort into buffers reserved
/// fallibly; each edge's nodes come from [`super::boundary_line`]).
pub(crate) struct LinesByTag {
    /// Edges of tag `k` are `order[start[k]..start[k + 1]]`.
    start: Vec<usize>,
    order: Vec<u32>,
}

impl LinesByTag {
    pub fn of(mesh: &Mesh) -> io::Result<Self> {
        let k = mesh.tag_names.len();
        let mut start = super::try_filled("the boundary edges by tag", k + 1, 0usize)?;
        for &tag in &mesh.boundary_tags {
            start[tag as usize + 1] += 1;
        }
        for i in 0..k {
            start[i + 1] += start[i];
        }
        let mut next = super::try_collect("the boundary edges by tag", start[..k].iter().copied())?;
        let mut order = super::try_filled("the boundary edges by tag", start[k], 0u32)?;
        for (i, &tag) in mesh.boundary_tags.iter().enumerate() {
            order[next[tag as usize]] = i as u32;
            next[tag as usize] += 1;
        }
        Ok(LinesByTag { start, order })
    }

    /// The boundary edges (indices into `mesh.boundary_edges`) of tag `k`.
    pub fn edges(&self, k: usize) -> &[u32] {
        &self.order[self.start[k]..self.start[k + 1]]
    }

    /// The nodes of the boundary edges of tag `k`, ends and midpoints.
    pub fn nodes<'a>(&'a self, mesh: &'a Mesh, k: usize) -> impl Iterator<Item = u32> + 'a {
        self.edges(k).iter().flat_map(move |&i| {
            let (l, n) = super::boundary_line(mesh, i as usize);
            l.into_iter().take(n)
        })
    }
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
    RawMesh {
        points: p.nodes.iter().map(|n| n.1).collect(),
        triangles,
        mid_nodes: (width == 6).then_some(mids),
        lines,
        tag_names,
        n_fixed: 0,
    }
    .build(path)
}
