//! JSON: every list of the mesh, 0-based, one entry per line.
//!
//! ```json
//! { "format": "kmg-mesh", "version": 1, "order": 1, "n_fixed": 4,
//!   "points": [[x, y], …], "triangles": [[a, b, c], …] (or 6 nodes: corners, then the
//!   midpoints of edges 1–2, 2–3, 3–1), "edges": [[a, b], …], "edge_midpoints": [m, …] (6-node),
//!   "triangle_edges": [[e0, e1, e2], …], "neighbours": [[t0, t1, t2], …] (-1: none),
//!   "boundary_edges": [[a, b], …] (or [a, b, m]), "boundary_edge_ids": [e, …],
//!   "boundary_tags": [k, …], "tag_names": ["…", …], "boundary_nodes": [v, …],
//!   "regions": [r, …], "region_names": ["…", …],
//!   "inner_edges": [{"nodes": [a, b], "tag": k, "left": r, "right": s}, …],
//!   "quality": [q, …] }
//! ```
//! The three region lists are written only for a mesh with regions ([`Mesh::regions`], inner
//! edges or region names of its own); a file without them reads as one region, `"domain"`.
//! Only `points` and `triangles` are required to read a file back; missing lists are rebuilt.

use std::io::{self, Write};
use std::path::Path;

use glam::DVec2;
use serde::Deserialize;

use super::{IoError, RawMesh};
use crate::mesh::{InnerEdge, Mesh, NO_NEIGHBOUR};

/// The name in the `format` field.
const FORMAT: &str = "kmg-mesh";

/// `"key": [ … ]` with item `i` of `n` on a line of its own, written by `item`.
fn list<W: Write>(
    w: &mut W,
    key: &str,
    n: usize,
    last: bool,
    mut item: impl FnMut(&mut W, usize) -> io::Result<()>,
) -> io::Result<()> {
    write!(w, "  \"{key}\": [")?;
    for i in 0..n {
        w.write_all(if i == 0 { b"\n    " } else { b",\n    " })?;
        item(w, i)?;
    }
    if n == 0 {
        write!(w, "]")?;
    } else {
        write!(w, "\n  ]")?;
    }
    w.write_all(if last { b"\n" } else { b",\n" })
}

fn ints<W: Write>(w: &mut W, v: &[u32]) -> io::Result<()> {
    w.write_all(b"[")?;
    for (i, x) in v.iter().enumerate() {
        if i > 0 {
            w.write_all(b", ")?;
        }
        write!(w, "{x}")?;
    }
    w.write_all(b"]")
}

pub(crate) fn write<W: Write>(w: &mut W, mesh: &Mesh) -> io::Result<()> {
    writeln!(w, "{{")?;
    writeln!(w, "  \"format\": \"{FORMAT}\",")?;
    writeln!(w, "  \"version\": 1,")?;
    writeln!(w, "  \"order\": {},", mesh.order())?;
    writeln!(w, "  \"n_fixed\": {},", mesh.n_fixed)?;
    list(w, "points", mesh.points.len(), false, |w, i| {
        let p = mesh.points[i];
        write!(w, "[{:?}, {:?}]", p.x, p.y)
    })?;
    list(w, "triangles", mesh.triangles.len(), false, |w, t| {
        let (v, n) = super::triangle_nodes(mesh, t);
        ints(w, &v[..n])
    })?;
    list(w, "edges", mesh.edges.len(), false, |w, e| {
        ints(w, &mesh.edges[e])
    })?;
    if let Some(em) = &mesh.edge_midpoints {
        write!(w, "  \"edge_midpoints\": ")?;
        ints(w, em)?;
        writeln!(w, ",")?;
    }
    list(
        w,
        "triangle_edges",
        mesh.triangle_edges.len(),
        false,
        |w, t| ints(w, &mesh.triangle_edges[t]),
    )?;
    list(w, "neighbours", mesh.neighbours.len(), false, |w, t| {
        let v = mesh.neighbours[t].map(|x| if x == NO_NEIGHBOUR { -1 } else { i64::from(x) });
        write!(w, "[{}, {}, {}]", v[0], v[1], v[2])
    })?;
    list(
        w,
        "boundary_edges",
        mesh.boundary_edges.len(),
        false,
        |w, i| {
            let (v, n) = super::boundary_line(mesh, i);
            ints(w, &v[..n])
        },
    )?;
    write!(w, "  \"boundary_edge_ids\": ")?;
    ints(w, &mesh.boundary_edge_ids)?;
    writeln!(w, ",")?;
    write!(w, "  \"boundary_tags\": ")?;
    ints(w, &mesh.boundary_tags)?;
    writeln!(w, ",")?;
    write!(w, "  \"tag_names\": [")?;
    for (i, n) in mesh.tag_names.iter().enumerate() {
        let sep = if i == 0 { "" } else { ", " };
        let name = serde_json::to_string(n).unwrap_or_else(|_| "\"?\"".into());
        write!(w, "{sep}{name}")?;
    }
    writeln!(w, "],")?;
    write!(w, "  \"boundary_nodes\": ")?;
    ints(w, &mesh.boundary_nodes)?;
    writeln!(w, ",")?;
    if super::has_regions(mesh) {
        write!(w, "  \"regions\": ")?;
        ints(w, &mesh.regions)?;
        writeln!(w, ",")?;
        write!(w, "  \"region_names\": [")?;
        for (i, n) in super::region_names(mesh).iter().enumerate() {
            let sep = if i == 0 { "" } else { ", " };
            let name = serde_json::to_string(n).unwrap_or_else(|_| "\"?\"".into());
            write!(w, "{sep}{name}")?;
        }
        writeln!(w, "],")?;
        list(w, "inner_edges", mesh.inner_edges.len(), false, |w, i| {
            let e = &mesh.inner_edges[i];
            write!(
                w,
                "{{\"nodes\": [{}, {}], \"tag\": {}, \"left\": {}, \"right\": {}}}",
                e.nodes[0], e.nodes[1], e.tag, e.left, e.right
            )
        })?;
    }
    write!(w, "  \"quality\": [")?;
    let p = &mesh.points;
    for (i, t) in mesh.triangles.iter().enumerate() {
        if i > 0 {
            w.write_all(b", ")?;
        }
        let x =
            crate::quality::triangle_quality(p[t[0] as usize], p[t[1] as usize], p[t[2] as usize]);
        write!(w, "{x:?}")?;
    }
    writeln!(w, "]")?;
    writeln!(w, "}}")
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct JsonMesh {
    #[serde(default)]
    format: Option<String>,
    #[serde(default)]
    version: Option<u32>,
    #[serde(default)]
    order: Option<u8>,
    #[serde(default)]
    n_fixed: usize,
    points: Vec<[f64; 2]>,
    triangles: Vec<Vec<u32>>,
    edges: Option<Vec<[u32; 2]>>,
    edge_midpoints: Option<Vec<u32>>,
    triangle_edges: Option<Vec<[u32; 3]>>,
    neighbours: Option<Vec<[i64; 3]>>,
    boundary_edges: Option<Vec<Vec<u32>>>,
    boundary_edge_ids: Option<Vec<u32>>,
    boundary_tags: Option<Vec<u32>>,
    tag_names: Option<Vec<String>>,
    boundary_nodes: Option<Vec<u32>>,
    #[serde(default)]
    regions: Vec<u32>,
    #[serde(default)]
    region_names: Vec<String>,
    #[serde(default)]
    inner_edges: Vec<InnerEdge>,
    #[serde(default)]
    #[allow(dead_code)]
    quality: Option<Vec<f64>>,
}

pub(crate) fn read(path: &Path, text: &str) -> Result<Mesh, IoError> {
    let j: JsonMesh =
        serde_json::from_str(text).map_err(|e| IoError::parse(path, e.line(), e.to_string()))?;
    let bad = |what: String| Err(IoError::invalid(path, what));
    if let Some(f) = &j.format
        && f != FORMAT
    {
        return bad(format!("format is {f:?}, expected {FORMAT:?}"));
    }
    if let Some(v) = j.version
        && v != 1
    {
        return bad(format!(
            "version {v} is not supported (this reader knows 1)"
        ));
    }
    let points: Vec<DVec2> = j.points.iter().map(|&[x, y]| DVec2::new(x, y)).collect();
    if let Some(i) = points.iter().position(|p| !p.is_finite()) {
        return bad(format!("point {i} is not finite"));
    }
    let np = points.len();
    let width = j.triangles.first().map_or(3, Vec::len);
    if width != 3 && width != 6 {
        return bad(format!("triangles have {width} nodes; 3 or 6 expected"));
    }
    if let Some(t) = j.triangles.iter().position(|t| t.len() != width) {
        return bad(format!(
            "triangle {t} has {} nodes, triangle 0 has {width}",
            j.triangles[t].len()
        ));
    }
    if let Some(o) = j.order
        && usize::from(o) != width / 3
    {
        return bad(format!("order is {o} but triangles have {width} nodes"));
    }
    let triangles: Vec<[u32; 3]> = j.triangles.iter().map(|t| [t[0], t[1], t[2]]).collect();
    let mid_nodes: Option<Vec<[u32; 3]>> =
        (width == 6).then(|| j.triangles.iter().map(|t| [t[3], t[4], t[5]]).collect());
    let nt = triangles.len();
    let node_ok = |v: u32| (v as usize) < np;
    if let Some(t) = triangles
        .iter()
        .position(|t| !t.iter().all(|&v| node_ok(v)))
    {
        return bad(format!(
            "triangle {t} refers to a node past the {np} points"
        ));
    }
    if let Some(m) = &mid_nodes
        && let Some(t) = m.iter().position(|t| !t.iter().all(|&v| node_ok(v)))
    {
        return bad(format!("triangle {t} has a midpoint past the {np} points"));
    }
    let tag_names = j.tag_names.unwrap_or_else(|| vec!["boundary".to_owned()]);
    // The boundary edges (and for 6-node, their midpoints) as given.
    let be_width = 2 + usize::from(width == 6);
    let boundary_edges: Option<Vec<[u32; 2]>> = match &j.boundary_edges {
        None => None,
        Some(be) => {
            if let Some(i) = be
                .iter()
                .position(|e| e.len() != be_width || !e.iter().all(|&v| node_ok(v)))
            {
                return bad(format!(
                    "boundary edge {i} must have {be_width} nodes, each below {np}"
                ));
            }
            Some(be.iter().map(|e| [e[0], e[1]]).collect())
        }
    };
    if let (Some(be), Some(tags)) = (&boundary_edges, &j.boundary_tags) {
        if be.len() != tags.len() {
            return bad(format!(
                "{} boundary edges but {} boundary tags",
                be.len(),
                tags.len()
            ));
        }
        if let Some(t) = tags.iter().find(|&&t| t as usize >= tag_names.len()) {
            return bad(format!(
                "boundary tag {t} has no name ({} names)",
                tag_names.len()
            ));
        }
    }
    let complete = j.edges.is_some()
        && j.triangle_edges.is_some()
        && j.neighbours.is_some()
        && boundary_edges.is_some()
        && j.boundary_edge_ids.is_some()
        && j.boundary_tags.is_some()
        && j.boundary_nodes.is_some()
        && (width == 3 || j.edge_midpoints.is_some());
    if !complete {
        let mut lines: Vec<([u32; 2], u32)> = match (&boundary_edges, &j.boundary_tags) {
            (Some(be), Some(tags)) => be.iter().copied().zip(tags.iter().copied()).collect(),
            _ => Vec::new(),
        };
        // Inner edges as lines: their sides come back from the regions.
        if let Some(i) = j
            .inner_edges
            .iter()
            .position(|e| !e.nodes.iter().all(|&v| node_ok(v)) || e.tag as usize >= tag_names.len())
        {
            return bad(format!(
                "inner edge {i} refers to a node past the {np} points or a tag past the {} names",
                tag_names.len()
            ));
        }
        lines.extend(j.inner_edges.iter().map(|e| (e.nodes, e.tag)));
        let has_lines = !lines.is_empty();
        let raw = RawMesh {
            points,
            triangles,
            mid_nodes,
            lines,
            tag_names: if has_lines { tag_names } else { Vec::new() },
            n_fixed: j.n_fixed,
            regions: j.regions,
            region_names: j.region_names,
        };
        return raw.build(path);
    }
    // Every list given: keep them as they are, indices checked, for `validate` to judge.
    let edges = j.edges.unwrap_or_default();
    let ne = edges.len();
    if let Some(i) = edges.iter().position(|e| !e.iter().all(|&v| node_ok(v))) {
        return bad(format!("edge {i} refers to a node past the {np} points"));
    }
    let triangle_edges = j.triangle_edges.unwrap_or_default();
    if triangle_edges.len() != nt || triangle_edges.iter().flatten().any(|&e| e as usize >= ne) {
        return bad(format!(
            "triangle_edges must have {nt} rows of edge indices below {ne}"
        ));
    }
    let neighbours_in = j.neighbours.unwrap_or_default();
    if neighbours_in.len() != nt {
        return bad(format!("neighbours must have {nt} rows"));
    }
    let mut neighbours = Vec::with_capacity(nt);
    for (t, n) in neighbours_in.iter().enumerate() {
        let mut row = [NO_NEIGHBOUR; 3];
        for k in 0..3 {
            if n[k] >= 0 && (n[k] as u64) < nt as u64 {
                row[k] = n[k] as u32;
            } else if n[k] != -1 {
                return bad(format!(
                    "neighbour {k} of triangle {t} is {}, not a triangle or -1",
                    n[k]
                ));
            }
        }
        neighbours.push(row);
    }
    let boundary_edges = boundary_edges.unwrap_or_default();
    let boundary_edge_ids = j.boundary_edge_ids.unwrap_or_default();
    if boundary_edge_ids.len() != boundary_edges.len()
        || boundary_edge_ids.iter().any(|&e| e as usize >= ne)
    {
        return bad(format!(
            "boundary_edge_ids must have one edge index below {ne} per boundary edge"
        ));
    }
    let boundary_nodes = j.boundary_nodes.unwrap_or_default();
    if boundary_nodes.iter().any(|&v| !node_ok(v)) {
        return bad(format!("a boundary node is past the {np} points"));
    }
    let edge_midpoints = j.edge_midpoints;
    if let Some(em) = &edge_midpoints
        && (em.len() != ne || em.iter().any(|&v| !node_ok(v)))
    {
        return bad(format!(
            "edge_midpoints must have {ne} node indices below {np}"
        ));
    }
    if edge_midpoints.is_some() && mid_nodes.is_none() {
        return bad("edge_midpoints given for 3-node triangles".into());
    }
    let mesh = Mesh {
        points,
        triangles,
        mid_nodes,
        edges,
        edge_midpoints,
        triangle_edges,
        neighbours,
        boundary_edges,
        boundary_edge_ids,
        boundary_tags: j.boundary_tags.unwrap_or_default(),
        tag_names,
        boundary_nodes,
        n_fixed: j.n_fixed,
        regions: j.regions,
        region_names: if j.region_names.is_empty() {
            vec![crate::mesh::DEFAULT_REGION.to_owned()]
        } else {
            j.region_names
        },
        inner_edges: j.inner_edges,
    };
    super::check_regions(&mesh).map_err(|e| IoError::invalid(path, e))?;
    Ok(mesh)
}
