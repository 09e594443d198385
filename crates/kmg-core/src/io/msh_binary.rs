//! Gmsh MSH 4.1 and 2.2 binary (little-endian, 8-byte `size_t`): the same contents as the
//! ASCII files of [`super::msh`], with the node, entity and element data as raw numbers.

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

fn int<W: Write>(w: &mut W, v: i32) -> io::Result<()> {
    w.write_all(&v.to_le_bytes())
}

fn size<W: Write>(w: &mut W, v: usize) -> io::Result<()> {
    w.write_all(&(v as u64).to_le_bytes())
}

fn float<W: Write>(w: &mut W, v: f64) -> io::Result<()> {
    w.write_all(&v.to_le_bytes())
}

fn header<W: Write>(w: &mut W, version: &str) -> io::Result<()> {
    write!(w, "$MeshFormat\n{version} 1 8\n")?;
    int(w, 1)?;
    writeln!(w, "\n$EndMeshFormat")
}

/// An `i32` from a count the file format stores as `int`.
fn i(v: usize) -> io::Result<i32> {
    i32::try_from(v).map_err(|_| io::Error::other(format!("{v} does not fit a 32-bit int")))
}

pub(crate) fn write41<W: Write>(w: &mut W, mesh: &Mesh) -> io::Result<()> {
    let k = mesh.tag_names.len();
    let np = mesh.points.len();
    let nt = mesh.triangles.len();
    let by_tag = LinesByTag::of(mesh)?;
    let by_region = TrianglesByRegion::of(mesh)?;
    let nr = by_region.regions();
    let (tri_type, line_type) = if mesh.order() == 2 { (9, 8) } else { (2, 1) };
    let groups = Groups::of(mesh);
    header(w, "4.1")?;
    write_physical_names(w, &groups)?;
    writeln!(w, "$Entities")?;
    for n in [0, k, nr, 0] {
        size(w, n)?;
    }
    for t in 0..k {
        let [x0, y0, x1, y1] = bbox(mesh, by_tag.nodes(mesh, t));
        int(w, i(t + 1)?)?;
        for v in [x0, y0, 0.0, x1, y1, 0.0] {
            float(w, v)?;
        }
        size(w, 1)?;
        int(w, i(groups.of_tag[t])?)?;
        size(w, 0)?;
    }
    let used = || (0..k).filter(|&t| !by_tag.edges(t).is_empty());
    for (r, curves) in surface_curves(mesh, &by_tag, nr).iter().enumerate() {
        let [x0, y0, x1, y1] = region_bbox(mesh, &by_region, r);
        int(w, i(r + 1)?)?;
        for v in [x0, y0, 0.0, x1, y1, 0.0] {
            float(w, v)?;
        }
        size(w, 1)?;
        int(w, i(groups.region(r as u32))?)?;
        size(w, curves.len())?;
        for &c in curves {
            int(w, i(c)?)?;
        }
    }
    writeln!(w, "\n$EndEntities")?;
    writeln!(w, "$Nodes")?;
    for n in [1, np, 1, np] {
        size(w, n)?;
    }
    int(w, 2)?;
    int(w, 1)?;
    int(w, 0)?;
    size(w, np)?;
    for v in 1..=np {
        size(w, v)?;
    }
    for p in &mesh.points {
        float(w, p.x)?;
        float(w, p.y)?;
        float(w, 0.0)?;
    }
    writeln!(w, "\n$EndNodes")?;
    let nl = by_tag.len();
    writeln!(w, "$Elements")?;
    for n in [
        used().count() + by_region.used().count(),
        nl + nt,
        1,
        nl + nt,
    ] {
        size(w, n)?;
    }
    let mut id = 0usize;
    for t in used() {
        int(w, 1)?;
        int(w, i(t + 1)?)?;
        int(w, line_type)?;
        size(w, by_tag.edges(t).len())?;
        for &b in by_tag.edges(t) {
            id += 1;
            size(w, id)?;
            let (l, n) = by_tag.line(mesh, b);
            for &v in &l[..n] {
                size(w, v as usize + 1)?;
            }
        }
    }
    // Triangle t is element nl + t + 1 whatever its region's block.
    for r in by_region.used() {
        let tris = by_region.of_region(r);
        int(w, 2)?;
        int(w, i(r + 1)?)?;
        int(w, tri_type)?;
        size(w, tris.len())?;
        for &t in tris {
            size(w, nl + t as usize + 1)?;
            let (nodes, n) = triangle_nodes(mesh, t as usize);
            for &v in &nodes[..n] {
                size(w, v as usize + 1)?;
            }
        }
    }
    writeln!(w, "\n$EndElements")
}

pub(crate) fn write22<W: Write>(w: &mut W, mesh: &Mesh) -> io::Result<()> {
    let np = mesh.points.len();
    let nt = mesh.triangles.len();
    let by_tag = LinesByTag::of(mesh)?;
    let (tri_type, line_type) = if mesh.order() == 2 { (9, 8) } else { (2, 1) };
    let groups = Groups::of(mesh);
    header(w, "2.2")?;
    write_physical_names(w, &groups)?;
    writeln!(w, "$Nodes\n{np}")?;
    for (v, p) in mesh.points.iter().enumerate() {
        int(w, i(v + 1)?)?;
        float(w, p.x)?;
        float(w, p.y)?;
        float(w, 0.0)?;
    }
    writeln!(w, "\n$EndNodes")?;
    writeln!(w, "$Elements\n{}", by_tag.len() + nt)?;
    let mut id = 0usize;
    for t in 0..mesh.tag_names.len() {
        let lines = by_tag.edges(t);
        if lines.is_empty() {
            continue;
        }
        int(w, line_type)?;
        int(w, i(lines.len())?)?;
        int(w, 2)?;
        for &b in lines {
            id += 1;
            int(w, i(id)?)?;
            int(w, i(groups.of_tag[t])?)?;
            int(w, i(t + 1)?)?;
            let (l, n) = by_tag.line(mesh, b);
            for &v in &l[..n] {
                int(w, i(v as usize + 1)?)?;
            }
        }
    }
    int(w, tri_type)?;
    int(w, i(nt)?)?;
    int(w, 2)?;
    for t in 0..nt {
        id += 1;
        let r = mesh.region_of(t);
        int(w, i(id)?)?;
        int(w, i(groups.region(r))?)?;
        int(w, i(r as usize + 1)?)?;
        let (nodes, n) = triangle_nodes(mesh, t);
        for &v in &nodes[..n] {
            int(w, i(v as usize + 1)?)?;
        }
    }
    writeln!(w, "\n$EndElements")
}

/// A reading position in a binary MSH file.
struct Bin<'a> {
    path: &'a Path,
    data: &'a [u8],
    pos: usize,
    /// Newlines counted so far, up to byte `counted` (line numbers in linear time).
    newlines: usize,
    counted: usize,
}

impl<'a> Bin<'a> {
    /// The 1-based line of byte `at`, which must not be before an earlier call's.
    fn line_of(&mut self, at: usize) -> usize {
        let at = at.min(self.data.len());
        if at > self.counted {
            self.newlines += self.data[self.counted..at]
                .iter()
                .filter(|&&c| c == b'\n')
                .count();
            self.counted = at;
        }
        self.newlines + 1
    }

    /// A capacity for `n` declared items of `bytes` bytes each, capped by what is left.
    fn capacity(&self, n: usize, bytes: usize) -> usize {
        n.min(self.data.len().saturating_sub(self.pos) / bytes.max(1))
    }

    fn err(&self, what: impl std::fmt::Display) -> IoError {
        IoError::invalid(self.path, format!("at byte {}: {what}", self.pos))
    }

    /// The next text line (without its newline).
    fn line(&mut self) -> Result<&'a str, IoError> {
        if self.pos >= self.data.len() {
            return Err(self.err("unexpected end of file"));
        }
        let rest = &self.data[self.pos..];
        let n = rest.iter().position(|&b| b == b'\n').unwrap_or(rest.len());
        let s = std::str::from_utf8(&rest[..n])
            .map_err(|_| self.err("expected a text line, found binary data"))?;
        self.pos += (n + 1).min(rest.len());
        Ok(s.trim_end_matches('\r'))
    }

    fn take<const N: usize>(&mut self) -> Result<[u8; N], IoError> {
        let Some(b) = self.data.get(self.pos..self.pos + N) else {
            return Err(self.err("unexpected end of file in binary data"));
        };
        self.pos += N;
        let mut out = [0u8; N];
        out.copy_from_slice(b);
        Ok(out)
    }

    fn int(&mut self) -> Result<i32, IoError> {
        Ok(i32::from_le_bytes(self.take()?))
    }

    fn size(&mut self) -> Result<usize, IoError> {
        let v = u64::from_le_bytes(self.take()?);
        // A count larger than the file cannot be right; refuse it before allocating.
        if v > self.data.len() as u64 {
            return Err(self.err(format!("count {v} is larger than the file")));
        }
        Ok(v as usize)
    }

    fn count(&mut self, v: i64) -> Result<usize, IoError> {
        if v < 0 || v as u64 > self.data.len() as u64 {
            return Err(self.err(format!("bad count {v}")));
        }
        Ok(v as usize)
    }

    fn float(&mut self) -> Result<f64, IoError> {
        let v = f64::from_le_bytes(self.take()?);
        if v.is_finite() {
            Ok(v)
        } else {
            Err(self.err(format!("coordinate {v} is not finite")))
        }
    }

    fn skip_to(&mut self, end: &str) -> Result<(), IoError> {
        loop {
            if self.line()? == end {
                return Ok(());
            }
        }
    }

    fn element(
        &mut self,
        p: &mut Parsed,
        etype: i32,
        group: i64,
        id: i64,
        wide: bool,
    ) -> Result<(), IoError> {
        let Some(n) = u32::try_from(etype).ok().and_then(nodes_of_type) else {
            return Err(self.err(format!("element type {etype} is not supported")));
        };
        let mut nodes = Vec::with_capacity(n);
        for _ in 0..n {
            nodes.push(if wide {
                self.size()? as i64
            } else {
                i64::from(self.int()?)
            });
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
}

/// Reads a binary MSH 4.1 or 2.2 file (`v41` tells which) after its `$MeshFormat` line pair.
pub(crate) fn read(path: &Path, data: &[u8], v41: bool) -> Result<Mesh, IoError> {
    let mut b = Bin {
        path,
        data,
        pos: 0,
        newlines: 0,
        counted: 0,
    };
    let mut p = Parsed::default();
    b.skip_to("$MeshFormat")?;
    let fmt = b.line()?;
    let size_t = fmt.split_whitespace().nth(2);
    if size_t != Some("8") {
        return Err(b.err(format!("data size {size_t:?}; only 8-byte size_t is read")));
    }
    if b.int()? != 1 {
        return Err(b.err("big-endian MSH files are not read"));
    }
    b.skip_to("$EndMeshFormat")?;
    while b.pos < data.len() {
        let section = b.line()?;
        match section {
            "" => {}
            "$PhysicalNames" => {
                let start = b.pos;
                b.skip_to("$EndPhysicalNames")?;
                let text = std::str::from_utf8(&data[start..b.pos])
                    .map_err(|_| IoError::invalid(path, "$PhysicalNames is not text"))?;
                let first_line = b.line_of(start);
                let mut tk = Tokens::at_line(path, text, None, first_line);
                let n: usize = tk.parse("the number of physical names")?;
                for _ in 0..n {
                    let dim: u32 = tk.parse("a physical dimension")?;
                    let tag: i64 = tk.parse("a physical tag")?;
                    let name = tk.rest_of_line().trim_matches('"').to_owned();
                    p.names.push((dim, tag, name));
                }
            }
            "$Entities" if v41 => {
                let counts = [b.size()?, b.size()?, b.size()?, b.size()?];
                for (dim, &n) in counts.iter().enumerate() {
                    for _ in 0..n {
                        let tag = i64::from(b.int()?);
                        for _ in 0..if dim == 0 { 3 } else { 6 } {
                            b.float()?;
                        }
                        let nphys = b.size()?;
                        for j in 0..nphys {
                            let ph = i64::from(b.int()?);
                            if j == 0 {
                                p.entity_physical.insert((dim as u32, tag), ph);
                            }
                        }
                        if dim > 0 {
                            let nb = b.size()?;
                            for _ in 0..nb {
                                b.int()?;
                            }
                        }
                    }
                }
                b.skip_to("$EndEntities")?;
            }
            "$Nodes" if v41 => {
                let blocks = b.size()?;
                for _ in 0..3 {
                    b.size()?;
                }
                for _ in 0..blocks {
                    let dim = b.int()?;
                    b.int()?;
                    let parametric = b.int()?;
                    let n = b.size()?;
                    let mut tags = Vec::with_capacity(b.capacity(n, 8));
                    for _ in 0..n {
                        tags.push(b.size()? as i64);
                    }
                    for tag in tags {
                        let (x, y) = (b.float()?, b.float()?);
                        b.float()?;
                        if parametric == 1 {
                            for _ in 0..dim.clamp(0, 3) {
                                b.float()?;
                            }
                        }
                        p.nodes.push((tag, DVec2::new(x, y)));
                    }
                }
                b.skip_to("$EndNodes")?;
            }
            "$Nodes" => {
                let n: i64 = b
                    .line()?
                    .trim()
                    .parse()
                    .map_err(|_| b.err("expected the number of nodes"))?;
                let n = b.count(n)?;
                for _ in 0..n {
                    let tag = i64::from(b.int()?);
                    let (x, y) = (b.float()?, b.float()?);
                    b.float()?;
                    p.nodes.push((tag, DVec2::new(x, y)));
                }
                b.skip_to("$EndNodes")?;
            }
            "$Elements" if v41 => {
                let blocks = b.size()?;
                for _ in 0..3 {
                    b.size()?;
                }
                for _ in 0..blocks {
                    let dim = b.int()?;
                    let tag = i64::from(b.int()?);
                    let etype = b.int()?;
                    let n = b.size()?;
                    let group = p
                        .entity_physical
                        .get(&(dim.max(0) as u32, tag))
                        .copied()
                        .unwrap_or(tag);
                    for _ in 0..n {
                        let id = b.size()? as i64;
                        b.element(&mut p, etype, group, id, true)?;
                    }
                }
                b.skip_to("$EndElements")?;
            }
            "$Elements" => {
                let total: i64 = b
                    .line()?
                    .trim()
                    .parse()
                    .map_err(|_| b.err("expected the number of elements"))?;
                let total = b.count(total)?;
                let mut seen = 0;
                while seen < total {
                    let etype = b.int()?;
                    let n = b.int()?;
                    let n = b.count(i64::from(n))?;
                    let ntags = b.int()?;
                    let ntags = b.count(i64::from(ntags))?;
                    if n == 0 {
                        return Err(b.err("an element block of no element"));
                    }
                    for _ in 0..n {
                        let id = i64::from(b.int()?);
                        let mut group = 0;
                        for j in 0..ntags {
                            let t = i64::from(b.int()?);
                            if j == 0 {
                                group = t;
                            }
                        }
                        b.element(&mut p, etype, group, id, false)?;
                    }
                    seen += n;
                }
                b.skip_to("$EndElements")?;
            }
            s if s.starts_with('$') && !s.starts_with("$End") => {
                let end = format!("$End{}", &s[1..]);
                b.skip_to(&end)?;
            }
            s => return Err(b.err(format!("expected a section such as $Nodes, found {s:?}"))),
        }
    }
    build(path, p)
}
