//! Jonathan Shewchuk's Triangle files, 1-based: `.node` (nodes with boundary markers),
//! `.ele` (triangles; 6-node triangles in Triangle's own order: corners, then the midpoints
//! opposite corners 1, 2, 3), `.edge` (every edge with its marker), `.neigh` (neighbour
//! opposite each corner, -1 for none) and `.poly` (the boundary segments with markers and a
//! point in each hole).
//!
//! Marker of a boundary edge: its tag + 1; of a boundary node: the marker of the boundary edge
//! that leaves it (for a midpoint, its edge's); interior edges and nodes: 0. The tag names and
//! the number of fixed points are kept in comments (`# tag 1 outer.bottom`, `# n_fixed 4`).
//!
//! Regions (a mesh with [`Mesh::regions`], inner edges or region names of its own; one
//! without is written exactly as before): `.ele` has one attribute per triangle, region + 1
//! (as `triangle -A` writes the regional attribute), the names in comments
//! (`# region 2 inclusion`); inner edges carry their tag's marker in `.edge` (nodes in their
//! orientation, left region on the left) and are segments of `.poly`, whose regional
//! attribute list has a point in every connected piece of every region.

use std::io::{self, Write};
use std::path::{Path, PathBuf};

use glam::DVec2;

use super::text::Tokens;
use super::{IoError, RawMesh};
use crate::mesh::{Mesh, NO_NEIGHBOUR};
use crate::quality;

/// One of the files of a Triangle mesh.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Part {
    Node,
    Ele,
    Edge,
    Neigh,
    Poly,
}

impl Part {
    /// The files, in the order they are written.
    pub const ALL: [Part; 5] = [Part::Node, Part::Ele, Part::Edge, Part::Neigh, Part::Poly];

    /// The file's extension.
    pub fn extension(self) -> &'static str {
        match self {
            Part::Node => "node",
            Part::Ele => "ele",
            Part::Edge => "edge",
            Part::Neigh => "neigh",
            Part::Poly => "poly",
        }
    }
}

/// The path without a Triangle extension: `mesh.node` → `mesh`; other names are kept whole
/// (`mesh.v2` → `mesh.v2`).
pub(crate) fn base_path(path: &Path) -> PathBuf {
    match path.extension().and_then(|e| e.to_str()) {
        Some("node" | "ele" | "edge" | "neigh" | "poly") => path.with_extension(""),
        _ => path.to_owned(),
    }
}

/// `base` with `.ext` appended (not replacing an extension of the base name).
pub(crate) fn part_path(base: &Path, ext: &str) -> PathBuf {
    let mut s = base.as_os_str().to_owned();
    s.push(".");
    s.push(ext);
    PathBuf::from(s)
}

fn tag_comments<W: Write>(w: &mut W, mesh: &Mesh) -> io::Result<()> {
    for (i, name) in mesh.tag_names.iter().enumerate() {
        writeln!(w, "# tag {} {}", i + 1, super::one_line(name))?;
    }
    Ok(())
}

pub(crate) fn write<W: Write>(w: &mut W, mesh: &Mesh, part: Part) -> io::Result<()> {
    let np = mesh.points.len();
    let nt = mesh.triangles.len();
    match part {
        Part::Node => {
            let mut marker = super::try_filled("the node markers", np, 0u32)?;
            for (i, (e, &tag)) in mesh
                .boundary_edges
                .iter()
                .zip(&mesh.boundary_tags)
                .enumerate()
            {
                marker[e[0] as usize] = tag + 1;
                if let Some(m) = super::boundary_midpoint(mesh, i) {
                    marker[m as usize] = tag + 1;
                }
            }
            writeln!(
                w,
                "# KMG mesh: {np} nodes (x, y, boundary marker = tag + 1)"
            )?;
            writeln!(w, "# n_fixed {}", mesh.n_fixed)?;
            writeln!(w, "{np} 2 0 1")?;
            for (i, p) in mesh.points.iter().enumerate() {
                writeln!(w, "{} {:?} {:?} {}", i + 1, p.x, p.y, marker[i])?;
            }
        }
        Part::Ele => {
            writeln!(
                w,
                "# KMG mesh: {nt} triangles, counter-clockwise{}",
                if mesh.order() == 2 {
                    "; corners, then the midpoints opposite corners 1, 2, 3"
                } else {
                    ""
                }
            )?;
            let regions = super::has_regions(mesh);
            if regions {
                region_comments(w, mesh)?;
            }
            writeln!(
                w,
                "{nt} {} {}",
                3 * usize::from(mesh.order()),
                usize::from(regions)
            )?;
            for (t, c) in mesh.triangles.iter().enumerate() {
                write!(w, "{} {} {} {}", t + 1, c[0] + 1, c[1] + 1, c[2] + 1)?;
                if let Some(m) = &mesh.mid_nodes {
                    let [m12, m23, m31] = m[t];
                    write!(w, " {} {} {}", m23 + 1, m31 + 1, m12 + 1)?;
                }
                if regions {
                    write!(w, " {}", mesh.region_of(t) + 1)?;
                }
                writeln!(w)?;
            }
        }
        Part::Edge => {
            let mut marker = super::try_filled("the edge markers", mesh.edges.len(), 0u32)?;
            for (&e, &tag) in mesh.boundary_edge_ids.iter().zip(&mesh.boundary_tags) {
                marker[e as usize] = tag + 1;
            }
            // Inner edges: their tag's marker, their nodes in their own orientation.
            let mut nodes = mesh.edges.clone();
            for ie in &mesh.inner_edges {
                if let Some(e) = super::edge_index(mesh, ie.nodes[0], ie.nodes[1]) {
                    marker[e] = ie.tag + 1;
                    nodes[e] = ie.nodes;
                }
            }
            writeln!(w, "# KMG mesh: every edge, boundary marker = tag + 1")?;
            tag_comments(w, mesh)?;
            writeln!(w, "{} 1", mesh.edges.len())?;
            for (i, e) in nodes.iter().enumerate() {
                writeln!(w, "{} {} {} {}", i + 1, e[0] + 1, e[1] + 1, marker[i])?;
            }
        }
        Part::Neigh => {
            writeln!(
                w,
                "# KMG mesh: the triangle opposite each corner, -1 for none"
            )?;
            writeln!(w, "{nt} 3")?;
            let one = |n: u32| {
                if n == NO_NEIGHBOUR {
                    -1
                } else {
                    i64::from(n) + 1
                }
            };
            for (t, n) in mesh.neighbours.iter().enumerate() {
                // Our neighbour k is across edge k (corners k, k+1): opposite corner k+2.
                writeln!(w, "{} {} {} {}", t + 1, one(n[1]), one(n[2]), one(n[0]))?;
            }
        }
        Part::Poly => {
            writeln!(
                w,
                "# KMG mesh: boundary segments (domain on the left), marker = tag + 1"
            )?;
            tag_comments(w, mesh)?;
            writeln!(w, "0 2 0 1")?;
            let nb = mesh.boundary_edges.len();
            writeln!(w, "{} 1", nb + mesh.inner_edges.len())?;
            for (i, (e, &tag)) in mesh
                .boundary_edges
                .iter()
                .zip(&mesh.boundary_tags)
                .enumerate()
            {
                writeln!(w, "{} {} {} {}", i + 1, e[0] + 1, e[1] + 1, tag + 1)?;
            }
            for (j, e) in mesh.inner_edges.iter().enumerate() {
                let [a, b] = e.nodes;
                writeln!(w, "{} {} {} {}", nb + j + 1, a + 1, b + 1, e.tag + 1)?;
            }
            let holes = hole_points(mesh)?;
            writeln!(w, "{}", holes.len())?;
            for (i, h) in holes.iter().enumerate() {
                writeln!(w, "{} {:?} {:?}", i + 1, h.x, h.y)?;
            }
            if super::has_regions(mesh) {
                // Regional attributes (as `triangle -A` reads them): a point in every
                // connected piece of every region, its attribute the region + 1, no area
                // constraint (-1).
                let seeds = region_seeds(mesh);
                writeln!(w, "{}", seeds.len())?;
                for (i, (p, r)) in seeds.iter().enumerate() {
                    writeln!(w, "{} {:?} {:?} {} -1", i + 1, p.x, p.y, r + 1)?;
                }
            }
        }
    }
    Ok(())
}

fn region_comments<W: Write>(w: &mut W, mesh: &Mesh) -> io::Result<()> {
    writeln!(w, "# attribute: region + 1")?;
    for (r, name) in super::region_names(mesh).iter().enumerate() {
        writeln!(w, "# region {} {}", r + 1, super::one_line(name))?;
    }
    Ok(())
}

/// A point inside each connected piece of each region (pieces joined across edges that are
/// neither boundary nor inner edges), with its region: the centroid of the piece's first
/// triangle.
fn region_seeds(mesh: &Mesh) -> Vec<(DVec2, u32)> {
    let nt = mesh.triangles.len();
    let mut wall = vec![false; mesh.edges.len()];
    for ie in &mesh.inner_edges {
        if let Some(e) = super::edge_index(mesh, ie.nodes[0], ie.nodes[1]) {
            wall[e] = true;
        }
    }
    let mut seen = vec![false; nt];
    let mut out = Vec::new();
    let mut stack = Vec::new();
    for t0 in 0..nt {
        if seen[t0] {
            continue;
        }
        seen[t0] = true;
        let r = mesh.region_of(t0);
        let [a, b, c] = mesh.triangles[t0].map(|v| mesh.points[v as usize]);
        out.push(((a + b + c) / 3.0, r));
        stack.push(t0);
        while let Some(t) = stack.pop() {
            for k in 0..3 {
                let n = mesh.neighbours[t][k];
                if n == NO_NEIGHBOUR || wall[mesh.triangle_edges[t][k] as usize] {
                    continue;
                }
                let n = n as usize;
                if !seen[n] && mesh.region_of(n) == r {
                    seen[n] = true;
                    stack.push(n);
                }
            }
        }
    }
    out
}

/// The boundary loops, each as its node sequence.
fn loops(mesh: &Mesh) -> io::Result<Vec<Vec<u32>>> {
    let np = mesh.points.len();
    let mut next = super::try_filled("the boundary loops", np, u32::MAX)?;
    for e in &mesh.boundary_edges {
        next[e[0] as usize] = e[1];
    }
    let mut seen = super::try_filled("the boundary loops", np, false)?;
    let mut out = Vec::new();
    for e in &mesh.boundary_edges {
        let start = e[0];
        if seen[start as usize] {
            continue;
        }
        let mut lp = Vec::new();
        let mut v = start;
        while !seen[v as usize] && next[v as usize] != u32::MAX {
            seen[v as usize] = true;
            lp.push(v);
            v = next[v as usize];
        }
        out.push(lp);
    }
    Ok(out)
}

fn winding(poly: &[DVec2], p: DVec2) -> i32 {
    let mut w = 0;
    for i in 0..poly.len() {
        let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
        if a.y <= p.y {
            if b.y > p.y && quality::signed_area(a, b, p) > 0.0 {
                w += 1;
            }
        } else if b.y <= p.y && quality::signed_area(a, b, p) < 0.0 {
            w -= 1;
        }
    }
    w
}

/// A point inside each hole: each clockwise boundary loop gets a point just to the right
/// (outside the domain) of its longest edge, inside the loop.
pub(crate) fn hole_points(mesh: &Mesh) -> io::Result<Vec<DVec2>> {
    let mut out = Vec::new();
    for lp in loops(mesh)? {
        let poly: Vec<DVec2> = lp.iter().map(|&v| mesh.points[v as usize]).collect();
        if poly.len() < 3 || super::super::geometry::polygon_area(&poly) >= 0.0 {
            continue;
        }
        let n = poly.len();
        let i = (0..n)
            .max_by(|&i, &j| {
                let li = (poly[(i + 1) % n] - poly[i]).length();
                let lj = (poly[(j + 1) % n] - poly[j]).length();
                li.total_cmp(&lj)
            })
            .unwrap_or(0);
        let (a, b) = (poly[i], poly[(i + 1) % n]);
        let d = b - a;
        let right = DVec2::new(d.y, -d.x);
        let mut s = 0.25;
        for _ in 0..40 {
            let p = (a + b) * 0.5 + right * s;
            if winding(&poly, p) != 0 {
                out.push(p);
                break;
            }
            s *= 0.5;
        }
    }
    Ok(out)
}

/// Region names (`# region 1 inclusion`) from the comments of a Triangle file.
fn region_names(text: &str) -> Vec<(i64, String)> {
    let mut out: Vec<(i64, String)> = Vec::new();
    for line in text.lines() {
        let Some(rest) = line.trim_start().strip_prefix('#') else {
            continue;
        };
        let mut it = rest.trim_start().splitn(3, ' ');
        if let (Some("region"), Some(k), Some(name)) = (it.next(), it.next(), it.next())
            && let Ok(k) = k.parse::<i64>()
            && !out.iter().any(|n| n.0 == k)
        {
            out.push((k, name.trim().to_owned()));
        }
    }
    out
}

/// Tag names and `n_fixed` from the comments of a Triangle file.
fn comments(text: &str, names: &mut Vec<(i64, String)>, n_fixed: &mut usize) {
    let mut seen: std::collections::HashSet<i64> = names.iter().map(|n| n.0).collect();
    for line in text.lines() {
        let Some(rest) = line.trim_start().strip_prefix('#') else {
            continue;
        };
        let mut it = rest.trim_start().splitn(3, ' ');
        match (it.next(), it.next(), it.next()) {
            (Some("tag"), Some(k), Some(name)) => {
                if let Ok(k) = k.parse::<i64>()
                    && seen.insert(k)
                {
                    names.push((k, name.trim().to_owned()));
                }
            }
            (Some("n_fixed"), Some(k), None) => {
                if let Ok(k) = k.trim().parse() {
                    *n_fixed = k;
                }
            }
            _ => {}
        }
    }
}

fn index(tk: &Tokens<'_>, v: i64, base: i64, count: usize, what: &str) -> Result<u32, IoError> {
    let i = v.checked_sub(base).unwrap_or(-1);
    if i < 0 || i as u64 >= count as u64 {
        Err(tk.error(format!(
            "{what} {v} is out of range {base}..={}",
            count as i64 - 1 + base
        )))
    } else {
        Ok(i as u32)
    }
}

pub(crate) fn read(path: &Path) -> Result<Mesh, IoError> {
    let base = base_path(path);
    let node_path = part_path(&base, "node");
    let ele_path = part_path(&base, "ele");
    let mut names = Vec::new();
    let mut n_fixed = 0;
    // Nodes.
    let text = super::read_text(&node_path)?;
    comments(&text, &mut Vec::new(), &mut n_fixed);
    let mut tk = Tokens::new(&node_path, &text, Some('#'));
    let n: usize = tk.parse("the number of nodes")?;
    let dim: usize = tk.parse("the dimension")?;
    if dim != 2 {
        return Err(tk.error(format!("dimension {dim}; Triangle files are 2-d")));
    }
    let attrs: usize = tk.parse("the number of attributes")?;
    let markers: usize = tk.parse("the number of boundary markers (0 or 1)")?;
    let Some(extra) = attrs.checked_add(markers.min(1)) else {
        return Err(tk.error(format!("{attrs} attributes per node is too many")));
    };
    let mut points = Vec::with_capacity(tk.capacity(n, 3));
    let mut node_base = 1;
    for i in 0..n {
        let id: i64 = tk.parse("a node number")?;
        if i == 0 {
            node_base = id;
            if id != 0 && id != 1 {
                return Err(tk.error(format!("the first node is {id}; 0 or 1 expected")));
            }
        }
        if id != i as i64 + node_base {
            return Err(tk.error(format!(
                "node {id} out of sequence: {} expected",
                i as i64 + node_base
            )));
        }
        let x = tk.float("x")?;
        let y = tk.float("y")?;
        for _ in 0..extra {
            tk.parse::<f64>("a node attribute or marker")?;
        }
        points.push(DVec2::new(x, y));
    }
    // Triangles.
    let text = super::read_text(&ele_path)?;
    let mut tk = Tokens::new(&ele_path, &text, Some('#'));
    let nt: usize = tk.parse("the number of triangles")?;
    let per: usize = tk.parse("the nodes per triangle")?;
    if per != 3 && per != 6 {
        return Err(tk.error(format!("{per} nodes per triangle; 3 or 6 expected")));
    }
    let attrs: usize = tk.parse("the number of attributes")?;
    let mut triangles = Vec::with_capacity(tk.capacity(nt, 4));
    let mut mids = Vec::new();
    // The first attribute of each triangle is its region (as `triangle -A` writes it).
    let mut groups: Vec<i64> = Vec::new();
    let ele_region_names = region_names(&text);
    for _ in 0..nt {
        tk.parse::<i64>("a triangle number")?;
        let mut v = [0u32; 6];
        for x in v.iter_mut().take(per) {
            let id: i64 = tk.parse("a node number")?;
            *x = index(&tk, id, node_base, n, "node")?;
        }
        for k in 0..attrs {
            let a = tk.parse::<f64>("a triangle attribute")?;
            if k == 0 {
                if a.fract() != 0.0 || a.abs() > 1e9 {
                    return Err(tk.error(format!(
                        "triangle attribute {a} is not a region number (an integer)"
                    )));
                }
                groups.push(a as i64);
            }
        }
        triangles.push([v[0], v[1], v[2]]);
        if per == 6 {
            // Triangle: midpoints opposite corners 1, 2, 3 = edges 2–3, 3–1, 1–2.
            mids.push([v[5], v[3], v[4]]);
        }
    }
    // Boundary markers: the .edge file, or else the .poly file's segments.
    let mut lines = Vec::new();
    let edge_path = part_path(&base, "edge");
    let poly_path = part_path(&base, "poly");
    if edge_path.is_file() {
        let text = super::read_text(&edge_path)?;
        comments(&text, &mut names, &mut n_fixed);
        let mut tk = Tokens::new(&edge_path, &text, Some('#'));
        let ne: usize = tk.parse("the number of edges")?;
        let markers: usize = tk.parse("the number of boundary markers")?;
        for _ in 0..ne {
            tk.parse::<i64>("an edge number")?;
            let a: i64 = tk.parse("a node number")?;
            let b: i64 = tk.parse("a node number")?;
            let a = index(&tk, a, node_base, n, "node")?;
            let b = index(&tk, b, node_base, n, "node")?;
            if markers > 0 {
                let m: i64 = tk.parse("an edge marker")?;
                if m != 0 {
                    lines.push(([a, b], m));
                }
            }
        }
    } else if poly_path.is_file() {
        let text = super::read_text(&poly_path)?;
        comments(&text, &mut names, &mut n_fixed);
        let mut tk = Tokens::new(&poly_path, &text, Some('#'));
        let pn: usize = tk.parse("the number of nodes")?;
        if pn != 0 {
            return Err(tk.error("a .poly file with its own nodes is not read; use the .node file"));
        }
        for _ in 0..3 {
            tk.parse::<usize>("the node header")?;
        }
        let ns: usize = tk.parse("the number of segments")?;
        let markers: usize = tk.parse("the number of boundary markers")?;
        for _ in 0..ns {
            tk.parse::<i64>("a segment number")?;
            let a: i64 = tk.parse("a node number")?;
            let b: i64 = tk.parse("a node number")?;
            let a = index(&tk, a, node_base, n, "node")?;
            let b = index(&tk, b, node_base, n, "node")?;
            let m: i64 = if markers > 0 {
                tk.parse("a segment marker")?
            } else {
                1
            };
            lines.push(([a, b], m));
        }
    }
    let (tag_names, lines) = super::tags_from_groups(&names, lines);
    let (region_names, regions) = if groups.is_empty() {
        (Vec::new(), Vec::new())
    } else {
        super::regions_from_groups(&ele_region_names, &groups)
    };
    RawMesh {
        points,
        triangles,
        mid_nodes: (per == 6).then_some(mids),
        lines,
        tag_names,
        n_fixed,
        regions,
        region_names,
    }
    .build(&ele_path)
}
