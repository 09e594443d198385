//! A MATLAB/Octave script, 1-based as in the paper: `p` (N×2), `t` (NT×3 or NT×6), `be`
//! (NB×2, or NB×3 with the midpoint), `bt` (tag of each boundary edge, 1-based index into
//! `tag_names`), `bn` (boundary nodes), `tag_names` (cell array), `nfix` (the first `nfix`
//! nodes are the fixed points), `q` (quality per triangle), and the PDE Toolbox's
//! `pde_p` (2×N), `pde_e` (7×NB) and `pde_t` (4×NT), computed from them.
//!
//! A mesh with regions also gets `tr` (subdomain of each triangle, 1-based into
//! `region_names`), the inner edges `ie`, `it`, `isd` and `bsd` (see `write_regions`), and
//! the PDE Toolbox layout with its subdomains: `pde_t(4,:)` the subdomain, `pde_e` the
//! boundary edges then the inner edges with their left and right subdomains in rows 6–7.

use std::io::{self, Write};
use std::path::Path;

use glam::DVec2;

use super::{IoError, RawMesh};
use crate::mesh::Mesh;

/// `name = [ … ];` with one row a line, each row written by `row` (no list built first).
fn matrix<W: Write>(
    w: &mut W,
    name: &str,
    cols: usize,
    rows: usize,
    mut row: impl FnMut(&mut W, usize) -> io::Result<()>,
) -> io::Result<()> {
    if rows == 0 {
        return writeln!(w, "{name} = zeros(0, {cols});");
    }
    writeln!(w, "{name} = [")?;
    for r in 0..rows {
        row(w, r)?;
        writeln!(w)?;
    }
    writeln!(w, "];")
}

/// The 1-based indices `v`, separated by spaces.
fn one_based<W: Write>(w: &mut W, v: &[u32]) -> io::Result<()> {
    for (i, &x) in v.iter().enumerate() {
        write!(w, "{}{}", if i == 0 { "" } else { " " }, u64::from(x) + 1)?;
    }
    Ok(())
}

pub(crate) fn write<W: Write>(w: &mut W, mesh: &Mesh) -> io::Result<()> {
    let np = mesh.points.len();
    let nt = mesh.triangles.len();
    let nb = mesh.boundary_edges.len();
    let order = mesh.order();
    writeln!(
        w,
        "% KMG mesh: {np} nodes, {nt} triangles of order {order}, {nb} boundary edges."
    )?;
    writeln!(
        w,
        "% Run in MATLAB or GNU Octave (run('mesh.m') or source). Indices are 1-based."
    )?;
    writeln!(
        w,
        "% p: nodes (N x 2); the first nfix are the fixed points."
    )?;
    writeln!(
        w,
        "% t: triangles, counter-clockwise (NT x 3; for 6 nodes NT x 6: corners, then the midpoints of edges 1-2, 2-3, 3-1)."
    )?;
    writeln!(
        w,
        "% be: boundary edges with the domain on the left (NB x 2, or NB x 3 with the midpoint);"
    )?;
    writeln!(
        w,
        "% bt: tag of each boundary edge (index into tag_names); bn: boundary nodes; q: quality."
    )?;
    writeln!(
        w,
        "% pde_p, pde_e, pde_t: the same mesh in the PDE Toolbox layout (p', 7 x NB edges, 4 x NT)."
    )?;
    matrix(w, "p", 2, np, |w, i| {
        let p = mesh.points[i];
        write!(w, "{:?} {:?}", p.x, p.y)
    })?;
    matrix(w, "t", 3 * usize::from(order), nt, |w, t| {
        let (v, n) = super::triangle_nodes(mesh, t);
        one_based(w, &v[..n])
    })?;
    matrix(w, "be", 2 + usize::from(order == 2), nb, |w, i| {
        let (v, n) = super::boundary_line(mesh, i);
        one_based(w, &v[..n])
    })?;
    matrix(w, "bt", 1, nb, |w, i| {
        one_based(w, &[mesh.boundary_tags[i]])
    })?;
    matrix(w, "bn", 1, mesh.boundary_nodes.len(), |w, i| {
        one_based(w, &[mesh.boundary_nodes[i]])
    })?;
    write!(w, "tag_names = {{")?;
    for (i, n) in mesh.tag_names.iter().enumerate() {
        let sep = if i == 0 { "" } else { ", " };
        write!(w, "{sep}'{}'", super::one_line(n).replace('\'', "''"))?;
    }
    writeln!(w, "}};")?;
    writeln!(w, "nfix = {};", mesh.n_fixed)?;
    let q = super::try_qualities(mesh)?;
    matrix(w, "q", 1, nt, |w, t| write!(w, "{:?}", q[t]))?;
    if super::has_regions(mesh) {
        return write_regions(w, mesh);
    }
    writeln!(
        w,
        "% PDE Toolbox layout: subdomain 1 on the left of every boundary edge."
    )?;
    writeln!(w, "pde_p = p';")?;
    writeln!(
        w,
        "pde_e = [be(:, 1:2)'; zeros(1, {nb}); ones(1, {nb}); bt'; ones(1, {nb}); zeros(1, {nb})];"
    )?;
    writeln!(w, "pde_t = [t(:, 1:3)'; ones(1, {nt})];")
}

/// The regions and the PDE Toolbox layout of a mesh with regions: `tr` (subdomain of each
/// triangle, 1-based index into `region_names`), `ie` (inner edges, left subdomain on the
/// left; NI x 2 or NI x 3 with the midpoint), `it` (their tags), `isd` (their left and right
/// subdomains), `bsd` (the subdomain of each boundary edge's triangle); `pde_t(4,:)` is `tr`,
/// `pde_e` has the boundary edges and then the inner edges, rows 6–7 their left and right
/// subdomains, 0 outside.
fn write_regions<W: Write>(w: &mut W, mesh: &Mesh) -> io::Result<()> {
    let nt = mesh.triangles.len();
    let nb = mesh.boundary_edges.len();
    let ni = mesh.inner_edges.len();
    let order = mesh.order();
    writeln!(
        w,
        "% tr: subdomain of each triangle (index into region_names); ie, it, isd: inner edges (interfaces, curves) with their left subdomain on the left, their tags, their left and right subdomains; bsd: subdomain of each boundary edge."
    )?;
    matrix(w, "tr", 1, nt, |w, t| one_based(w, &[mesh.region_of(t)]))?;
    write!(w, "region_names = {{")?;
    for (i, n) in super::region_names(mesh).iter().enumerate() {
        let sep = if i == 0 { "" } else { ", " };
        write!(w, "{sep}'{}'", super::one_line(n).replace('\'', "''"))?;
    }
    writeln!(w, "}};")?;
    matrix(w, "ie", 2 + usize::from(order == 2), ni, |w, j| {
        let (v, n) = super::inner_line(mesh, j);
        one_based(w, &v[..n])
    })?;
    matrix(w, "it", 1, ni, |w, j| {
        one_based(w, &[mesh.inner_edges[j].tag])
    })?;
    matrix(w, "isd", 2, ni, |w, j| {
        let e = &mesh.inner_edges[j];
        one_based(w, &[e.left, e.right])
    })?;
    let sides = super::edge_sides(mesh);
    matrix(w, "bsd", 1, nb, |w, i| {
        let [l, r] = sides[mesh.boundary_edge_ids[i] as usize];
        write!(w, "{}", l.max(r))
    })?;
    writeln!(
        w,
        "% PDE Toolbox layout: boundary edges, then inner edges; rows 6-7 the left and right subdomains (0 outside)."
    )?;
    writeln!(w, "pde_p = p';")?;
    writeln!(
        w,
        "pde_e = [be(:, 1:2)' ie(:, 1:2)'; zeros(1, {n}); ones(1, {n}); bt' it'; bsd' isd(:, 1)'; zeros(1, {nb}) isd(:, 2)'];",
        n = nb + ni
    )?;
    writeln!(w, "pde_t = [t(:, 1:3)'; tr'];")
}

/// The numbers of a `name = [ … ];` block, with the line of the block.
struct Block {
    line: usize,
    rows: Vec<Vec<f64>>,
}

pub(crate) fn read(path: &Path, text: &str) -> Result<Mesh, IoError> {
    use std::collections::HashMap;
    let mut blocks: HashMap<String, Block> = HashMap::new();
    let mut tag_names: Option<Vec<String>> = None;
    let mut region_names: Option<Vec<String>> = None;
    let mut n_fixed = 0usize;
    let mut lines = text.lines().enumerate().map(|(i, l)| (i + 1, l));
    while let Some((ln, raw)) = lines.next() {
        // Tag names may hold a '%'; other lines lose their comments.
        let line = if raw.trim_start().starts_with("tag_names")
            || raw.trim_start().starts_with("region_names")
        {
            raw.trim()
        } else {
            raw.split('%').next().unwrap_or("").trim()
        };
        if line.is_empty() {
            continue;
        }
        let Some((name, value)) = line.split_once('=') else {
            return Err(IoError::parse(
                path,
                ln,
                format!("expected name = value, found {line:?}"),
            ));
        };
        let name = name.trim().to_owned();
        let value = value.trim();
        if value == "[" {
            let mut rows = Vec::new();
            loop {
                let Some((rl, row)) = lines.next() else {
                    return Err(IoError::parse(
                        path,
                        ln,
                        format!("{name} = [ has no closing ];"),
                    ));
                };
                let row = row.split('%').next().unwrap_or("").trim();
                if row == "];" || row == "]" {
                    break;
                }
                let nums: Result<Vec<f64>, _> = row
                    .split(|c: char| c.is_whitespace() || c == ',' || c == ';')
                    .filter(|s| !s.is_empty())
                    .map(str::parse::<f64>)
                    .collect();
                match nums {
                    Ok(v) if v.iter().all(|x| x.is_finite()) => rows.push(v),
                    _ => {
                        return Err(IoError::parse(
                            path,
                            rl,
                            format!("expected a row of finite numbers in {name}, found {row:?}"),
                        ));
                    }
                }
            }
            blocks.insert(name, Block { line: ln, rows });
        } else if let Some(cols) = value
            .strip_prefix("zeros(0,")
            .and_then(|s| s.strip_suffix(");"))
        {
            if cols.trim().parse::<usize>().is_err() {
                return Err(IoError::parse(
                    path,
                    ln,
                    format!("bad empty matrix {value:?}"),
                ));
            }
            blocks.insert(
                name,
                Block {
                    line: ln,
                    rows: Vec::new(),
                },
            );
        } else if name == "region_names" {
            let inner = value
                .strip_prefix('{')
                .and_then(|s| s.trim_end_matches(';').strip_suffix('}'))
                .ok_or_else(|| IoError::parse(path, ln, "region_names must be {'…', …};"))?;
            region_names = Some(parse_names(inner).ok_or_else(|| {
                IoError::parse(path, ln, "region_names must be a list of quoted names")
            })?);
        } else if name == "tag_names" {
            let inner = value
                .strip_prefix('{')
                .and_then(|s| s.strip_suffix("};"))
                .ok_or_else(|| IoError::parse(path, ln, "tag_names must be {'…', …};"))?;
            tag_names = Some(parse_names(inner).ok_or_else(|| {
                IoError::parse(path, ln, "tag_names must be a list of quoted names")
            })?);
        } else if name == "nfix" {
            n_fixed = value.trim_end_matches(';').trim().parse().map_err(|_| {
                IoError::parse(path, ln, format!("nfix must be a count, found {value:?}"))
            })?;
        }
        // Other statements (the PDE Toolbox arrays) are computed from these; skipped.
    }
    let get = |name: &str| {
        blocks
            .get(name)
            .ok_or_else(|| IoError::invalid(path, format!("the script defines no {name}")))
    };
    let index = |b: &Block, x: f64, count: usize, what: &str| -> Result<u32, IoError> {
        if x.fract() != 0.0 || x < 1.0 || x > count as f64 {
            Err(IoError::parse(
                path,
                b.line,
                format!("{what} {x} is not an index in 1..={count}"),
            ))
        } else {
            Ok(x as u32 - 1)
        }
    };
    let pb = get("p")?;
    let mut points = Vec::with_capacity(pb.rows.len());
    for r in &pb.rows {
        if r.len() != 2 {
            return Err(IoError::parse(path, pb.line, "p must have 2 columns"));
        }
        points.push(DVec2::new(r[0], r[1]));
    }
    let np = points.len();
    let tb = get("t")?;
    let width = tb.rows.first().map_or(3, Vec::len);
    if (width != 3 && width != 6) || tb.rows.iter().any(|r| r.len() != width) {
        return Err(IoError::parse(path, tb.line, "t must have 3 or 6 columns"));
    }
    let mut triangles = Vec::new();
    let mut mids = Vec::new();
    for r in &tb.rows {
        let mut v = [0u32; 6];
        for (k, x) in r.iter().enumerate() {
            v[k] = index(tb, *x, np, "node")?;
        }
        triangles.push([v[0], v[1], v[2]]);
        if width == 6 {
            mids.push([v[3], v[4], v[5]]);
        }
    }
    let names = tag_names.unwrap_or_else(|| vec!["boundary".to_owned()]);
    let mut lines = Vec::new();
    if let (Some(be), Some(bt)) = (blocks.get("be"), blocks.get("bt")) {
        if be.rows.len() != bt.rows.len() {
            return Err(IoError::invalid(
                path,
                format!("be has {} rows but bt has {}", be.rows.len(), bt.rows.len()),
            ));
        }
        for (e, t) in be.rows.iter().zip(&bt.rows) {
            if e.len() < 2 || t.len() != 1 {
                return Err(IoError::parse(
                    path,
                    be.line,
                    "be needs 2 or 3 columns, bt 1",
                ));
            }
            let a = index(be, e[0], np, "node")?;
            let b = index(be, e[1], np, "node")?;
            let tag = index(bt, t[0], names.len(), "tag")?;
            lines.push(([a, b], tag));
        }
    }
    // Inner edges: `ie` with their tags `it` (their sides come from the regions).
    if let (Some(ie), Some(it)) = (blocks.get("ie"), blocks.get("it")) {
        if ie.rows.len() != it.rows.len() {
            return Err(IoError::invalid(
                path,
                format!("ie has {} rows but it has {}", ie.rows.len(), it.rows.len()),
            ));
        }
        for (e, t) in ie.rows.iter().zip(&it.rows) {
            if e.len() < 2 || t.len() != 1 {
                return Err(IoError::parse(
                    path,
                    ie.line,
                    "ie needs 2 or 3 columns, it 1",
                ));
            }
            let a = index(ie, e[0], np, "node")?;
            let b = index(ie, e[1], np, "node")?;
            let tag = index(it, t[0], names.len(), "tag")?;
            lines.push(([a, b], tag));
        }
    }
    let region_names = region_names.unwrap_or_default();
    let mut regions = Vec::new();
    if let Some(tr) = blocks.get("tr") {
        if tr.rows.len() != triangles.len() {
            return Err(IoError::invalid(
                path,
                format!(
                    "tr has {} rows for {} triangles",
                    tr.rows.len(),
                    triangles.len()
                ),
            ));
        }
        let nr = region_names.len().max(1);
        for r in &tr.rows {
            if r.len() != 1 {
                return Err(IoError::parse(path, tr.line, "tr needs 1 column"));
            }
            regions.push(index(tr, r[0], nr, "subdomain")?);
        }
    }
    RawMesh {
        points,
        triangles,
        mid_nodes: (width == 6).then_some(mids),
        lines,
        tag_names: names,
        n_fixed,
        regions,
        region_names,
    }
    .build(path)
}

/// `'a', 'b''c'` → `["a", "b'c"]`.
fn parse_names(s: &str) -> Option<Vec<String>> {
    let mut out = Vec::new();
    let mut chars = s.chars().peekable();
    loop {
        while chars.peek().is_some_and(|c| c.is_whitespace() || *c == ',') {
            chars.next();
        }
        match chars.next() {
            None => return Some(out),
            Some('\'') => {}
            Some(_) => return None,
        }
        let mut name = String::new();
        loop {
            match chars.next() {
                None => return None,
                Some('\'') if chars.peek() == Some(&'\'') => {
                    chars.next();
                    name.push('\'');
                }
                Some('\'') => break,
                Some(c) => name.push(c),
            }
        }
        out.push(name);
    }
}
