//! Gmsh MSH 4.1 and 2.2, ASCII.
//!
//! Boundary tag `i` is curve entity `i + 1` (one per tag) in the physical curve group of its
//! name: one group per distinct name, numbered from 1 in the order the names first appear
//! (tags that share a name share a group); the triangles are the physical surface group after
//! them, one per region (named as the region; `"domain"` for a mesh without regions), each
//! region surface entity `r + 1`. Inner edges (interfaces, embedded curves) are line elements
//! of their tag's curve entity after its boundary edges, oriented with their left region on
//! the left. In MSH 4.1 the triangles are grouped in one block per region but keep element
//! tags `lines + t + 1` of their index `t`, so a reader that sorts them by tag (this one does)
//! gets them in the mesh's order. Names are written between quotes: a `"` becomes `'`, a line break a space.
//! Triangles are element type 2 (or 9 for 6 nodes), boundary edges type 1 (or 8 with their
//! midpoint). Node `i` of the mesh is node tag `i + 1`. MSH 4.1 always has `$Entities`.

use std::io::{self, Write};
use std::path::Path;

use glam::DVec2;

use super::msh_common::{
    Groups, LinesByTag, Parsed, TrianglesByRegion, bbox, build, nodes_of_type, region_bbox,
    surface_curves, write_physical_names,
};
use super::text::Tokens;
use super::{IoError, triangle_nodes};
use crate::mesh::Mesh;

pub(crate) fn write41<W: Write>(w: &mut W, mesh: &Mesh) -> io::Result<()> {
    let k = mesh.tag_names.len();
    let np = mesh.points.len();
    let nt = mesh.triangles.len();
    let by_tag = LinesByTag::of(mesh)?;
    let by_region = TrianglesByRegion::of(mesh)?;
    let nr = by_region.regions();
    let (tri_type, line_type) = if mesh.order() == 2 { (9, 8) } else { (2, 1) };
    let groups = Groups::of(mesh);
    writeln!(w, "$MeshFormat\n4.1 0 8\n$EndMeshFormat")?;
    write_physical_names(w, &groups)?;
    writeln!(w, "$Entities")?;
    writeln!(w, "0 {k} {nr} 0")?;
    for i in 0..k {
        let [x0, y0, x1, y1] = bbox(mesh, by_tag.nodes(mesh, i));
        writeln!(
            w,
            "{} {x0:?} {y0:?} 0 {x1:?} {y1:?} 0 1 {} 0",
            i + 1,
            groups.of_tag[i]
        )?;
    }
    let used = || (0..k).filter(|&i| !by_tag.edges(i).is_empty());
    for (r, curves) in surface_curves(mesh, &by_tag, nr).iter().enumerate() {
        let [x0, y0, x1, y1] = region_bbox(mesh, &by_region, r);
        write!(
            w,
            "{} {x0:?} {y0:?} 0 {x1:?} {y1:?} 0 1 {} {}",
            r + 1,
            groups.region(r as u32),
            curves.len()
        )?;
        for c in curves {
            write!(w, " {c}")?;
        }
        writeln!(w)?;
    }
    writeln!(w, "$EndEntities")?;
    // All nodes on the first surface entity.
    writeln!(w, "$Nodes")?;
    writeln!(w, "1 {np} 1 {np}")?;
    writeln!(w, "2 1 0 {np}")?;
    for i in 1..=np {
        writeln!(w, "{i}")?;
    }
    for p in &mesh.points {
        writeln!(w, "{:?} {:?} 0", p.x, p.y)?;
    }
    writeln!(w, "$EndNodes")?;
    let nl = by_tag.len();
    writeln!(w, "$Elements")?;
    writeln!(
        w,
        "{} {} 1 {}",
        used().count() + by_region.used().count(),
        nl + nt,
        nl + nt
    )?;
    let mut id = 0usize;
    for i in used() {
        writeln!(w, "1 {} {line_type} {}", i + 1, by_tag.edges(i).len())?;
        for &b in by_tag.edges(i) {
            id += 1;
            write!(w, "{id}")?;
            let (l, n) = by_tag.line(mesh, b);
            for v in &l[..n] {
                write!(w, " {}", v + 1)?;
            }
            writeln!(w)?;
        }
    }
    // Triangle t is element nl + t + 1 whatever its region's block.
    for r in by_region.used() {
        let tris = by_region.of_region(r);
        writeln!(w, "2 {} {tri_type} {}", r + 1, tris.len())?;
        for &t in tris {
            write!(w, "{}", nl + t as usize + 1)?;
            let (nodes, n) = triangle_nodes(mesh, t as usize);
            for v in &nodes[..n] {
                write!(w, " {}", v + 1)?;
            }
            writeln!(w)?;
        }
    }
    writeln!(w, "$EndElements")
}

pub(crate) fn write22<W: Write>(w: &mut W, mesh: &Mesh) -> io::Result<()> {
    let np = mesh.points.len();
    let nt = mesh.triangles.len();
    let by_tag = LinesByTag::of(mesh)?;
    let (tri_type, line_type) = if mesh.order() == 2 { (9, 8) } else { (2, 1) };
    let groups = Groups::of(mesh);
    writeln!(w, "$MeshFormat\n2.2 0 8\n$EndMeshFormat")?;
    write_physical_names(w, &groups)?;
    writeln!(w, "$Nodes\n{np}")?;
    for (i, p) in mesh.points.iter().enumerate() {
        writeln!(w, "{} {:?} {:?} 0", i + 1, p.x, p.y)?;
    }
    writeln!(w, "$EndNodes")?;
    writeln!(w, "$Elements\n{}", by_tag.len() + nt)?;
    let mut id = 0usize;
    for i in 0..mesh.tag_names.len() {
        for &b in by_tag.edges(i) {
            id += 1;
            write!(w, "{id} {line_type} 2 {} {}", groups.of_tag[i], i + 1)?;
            let (l, n) = by_tag.line(mesh, b);
            for v in &l[..n] {
                write!(w, " {}", v + 1)?;
            }
            writeln!(w)?;
        }
    }
    for t in 0..nt {
        id += 1;
        let r = mesh.region_of(t);
        write!(w, "{id} {tri_type} 2 {} {}", groups.region(r), r + 1)?;
        let (nodes, n) = triangle_nodes(mesh, t);
        for v in &nodes[..n] {
            write!(w, " {}", v + 1)?;
        }
        writeln!(w)?;
    }
    writeln!(w, "$EndElements")
}

/// Reads an ASCII or binary MSH 4.1 or 2.2 file.
pub(crate) fn read_bytes(path: &Path, data: &[u8]) -> Result<Mesh, IoError> {
    let head = &data[..data.len().min(256)];
    let head = String::from_utf8_lossy(head);
    let mut lines = head.lines().map(str::trim).filter(|l| !l.is_empty());
    if lines.next() != Some("$MeshFormat") {
        return Err(IoError::parse(
            path,
            1,
            "no $MeshFormat section: not a Gmsh MSH file",
        ));
    }
    let fmt: Vec<&str> = lines.next().unwrap_or("").split_whitespace().collect();
    if fmt.get(1) == Some(&"1") {
        let v41 = match fmt.first() {
            Some(&"4.1") => true,
            Some(&("2.2" | "2.1" | "2.0")) => false,
            v => {
                return Err(IoError::parse(
                    path,
                    2,
                    format!("MSH version {v:?} is not supported (2.2 and 4.1 are)"),
                ));
            }
        };
        return super::msh_binary::read(path, data, v41);
    }
    let text = std::str::from_utf8(data)
        .map_err(|_| IoError::invalid(path, "an ASCII MSH file that is not valid UTF-8 text"))?;
    read(path, text)
}

fn read(path: &Path, text: &str) -> Result<Mesh, IoError> {
    let mut tk = Tokens::new(path, text, None);
    let mut p = Parsed::default();
    let mut version: Option<bool> = None; // Some(true): 4.1
    while let Some(section) = tk.try_next() {
        match section {
            "$MeshFormat" => {
                let v: f64 = tk.parse("the format version")?;
                let file_type: u32 = tk.parse("the file type")?;
                let _size: u32 = tk.parse("the data size")?;
                if file_type != 0 {
                    return Err(tk.error("a binary $MeshFormat after the first"));
                }
                if !(v == 2.2 || v == 2.0 || v == 2.1 || v == 4.1) {
                    return Err(tk.error(format!(
                        "MSH version {v} is not supported (2.2 and 4.1 are)"
                    )));
                }
                version = Some(v == 4.1);
                tk.expect("$EndMeshFormat")?;
            }
            "$PhysicalNames" => {
                let n: usize = tk.parse("the number of physical names")?;
                for _ in 0..n {
                    let dim: u32 = tk.parse("a physical dimension")?;
                    let tag: i64 = tk.parse("a physical tag")?;
                    let name = tk.rest_of_line().trim_matches('"').to_owned();
                    p.names.push((dim, tag, name));
                }
                tk.expect("$EndPhysicalNames")?;
            }
            "$Entities" => read_entities(&mut tk, &mut p)?,
            "$Nodes" => match version {
                Some(true) => read_nodes41(&mut tk, &mut p)?,
                Some(_) => read_nodes22(&mut tk, &mut p)?,
                None => return Err(tk.error("$Nodes before $MeshFormat")),
            },
            "$Elements" => match version {
                Some(true) => read_elements41(&mut tk, &mut p)?,
                Some(_) => read_elements22(&mut tk, &mut p)?,
                None => return Err(tk.error("$Elements before $MeshFormat")),
            },
            s if s.starts_with('$') && !s.starts_with("$End") => {
                let end = format!("$End{}", &s[1..]);
                tk.skip_to(&end, s)?;
            }
            s => return Err(tk.error(format!("expected a section such as $Nodes, found {s:?}"))),
        }
    }
    if version.is_none() {
        return Err(IoError::parse(
            path,
            1,
            "no $MeshFormat section: not a Gmsh MSH file",
        ));
    }
    build(path, p)
}

fn read_entities(tk: &mut Tokens<'_>, p: &mut Parsed) -> Result<(), IoError> {
    let counts: [usize; 4] = [
        tk.parse("the number of points")?,
        tk.parse("the number of curves")?,
        tk.parse("the number of surfaces")?,
        tk.parse("the number of volumes")?,
    ];
    for (dim, &n) in counts.iter().enumerate() {
        for _ in 0..n {
            let tag: i64 = tk.parse("an entity tag")?;
            let coords = if dim == 0 { 3 } else { 6 };
            for _ in 0..coords {
                tk.float("an entity bounding box")?;
            }
            let nphys: usize = tk.parse("the number of physical tags")?;
            for j in 0..nphys {
                let ph: i64 = tk.parse("a physical tag")?;
                if j == 0 {
                    p.entity_physical.insert((dim as u32, tag), ph);
                }
            }
            if dim > 0 {
                let nb: usize = tk.parse("the number of bounding entities")?;
                for _ in 0..nb {
                    let _: i64 = tk.parse("a bounding entity tag")?;
                }
            }
        }
    }
    tk.expect("$EndEntities")
}

fn read_nodes41(tk: &mut Tokens<'_>, p: &mut Parsed) -> Result<(), IoError> {
    let blocks: usize = tk.parse("the number of node blocks")?;
    let _total: usize = tk.parse("the number of nodes")?;
    let _min: i64 = tk.parse("the minimum node tag")?;
    let _max: i64 = tk.parse("the maximum node tag")?;
    for _ in 0..blocks {
        let dim: usize = tk.parse("an entity dimension")?;
        let _tag: i64 = tk.parse("an entity tag")?;
        let parametric: u32 = tk.parse("the parametric flag")?;
        let n: usize = tk.parse("the number of nodes in the block")?;
        let mut tags = Vec::with_capacity(tk.capacity(n, 1));
        for _ in 0..n {
            tags.push(tk.parse::<i64>("a node tag")?);
        }
        for tag in tags {
            let x = tk.float("x")?;
            let y = tk.float("y")?;
            tk.float("z")?;
            if parametric == 1 {
                for _ in 0..dim.min(3) {
                    tk.float("a parametric coordinate")?;
                }
            }
            p.nodes.push((tag, DVec2::new(x, y)));
        }
    }
    tk.expect("$EndNodes")
}

fn read_nodes22(tk: &mut Tokens<'_>, p: &mut Parsed) -> Result<(), IoError> {
    let n: usize = tk.parse("the number of nodes")?;
    for _ in 0..n {
        let tag: i64 = tk.parse("a node tag")?;
        let x = tk.float("x")?;
        let y = tk.float("y")?;
        tk.float("z")?;
        p.nodes.push((tag, DVec2::new(x, y)));
    }
    tk.expect("$EndNodes")
}

fn element(
    tk: &mut Tokens<'_>,
    p: &mut Parsed,
    etype: u32,
    group: i64,
    id: i64,
) -> Result<(), IoError> {
    let Some(n) = nodes_of_type(etype) else {
        return Err(tk.error(format!("element type {etype} is not supported")));
    };
    let mut nodes = Vec::with_capacity(n);
    for _ in 0..n {
        nodes.push(tk.parse::<i64>("a node tag")?);
    }
    match etype {
        1 | 8 => p.lines.push(([nodes[0], nodes[1]], group)),
        2 | 9 => {
            p.triangles.push(nodes);
            p.triangle_ids.push((id, group));
        }
        _ => {}
    }
    Ok(())
}

fn read_elements41(tk: &mut Tokens<'_>, p: &mut Parsed) -> Result<(), IoError> {
    let blocks: usize = tk.parse("the number of element blocks")?;
    let _total: usize = tk.parse("the number of elements")?;
    let _min: i64 = tk.parse("the minimum element tag")?;
    let _max: i64 = tk.parse("the maximum element tag")?;
    for _ in 0..blocks {
        let dim: u32 = tk.parse("an entity dimension")?;
        let tag: i64 = tk.parse("an entity tag")?;
        let etype: u32 = tk.parse("an element type")?;
        let n: usize = tk.parse("the number of elements in the block")?;
        let group = p.entity_physical.get(&(dim, tag)).copied().unwrap_or(tag);
        for _ in 0..n {
            let id: i64 = tk.parse("an element tag")?;
            element(tk, p, etype, group, id)?;
        }
    }
    tk.expect("$EndElements")
}

fn read_elements22(tk: &mut Tokens<'_>, p: &mut Parsed) -> Result<(), IoError> {
    let n: usize = tk.parse("the number of elements")?;
    for _ in 0..n {
        let id: i64 = tk.parse("an element number")?;
        let etype: u32 = tk.parse("an element type")?;
        let ntags: usize = tk.parse("the number of tags")?;
        let mut group = 0;
        for j in 0..ntags {
            let t: i64 = tk.parse("an element tag")?;
            if j == 0 {
                group = t;
            }
        }
        element(tk, p, etype, group, id)?;
    }
    tk.expect("$EndElements")
}
