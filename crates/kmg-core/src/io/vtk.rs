//! VTK: the XML unstructured grid `.vtu` (ParaView) and the legacy `.vtk` in the 4.2 layout
//! (`CELLS n size`, which Gmsh reads; the reader also takes the 5.1 `OFFSETS`/`CONNECTIVITY`
//! layout), both ASCII.
//!
//! Cells: the triangles (type 5, or 22 for 6 nodes), then the boundary edges (type 3, or 21 with
//! their midpoint). Cell data: `quality` (q of the triangle; for a boundary line, q of the
//! triangle it bounds) and `boundary_tag` (0 for triangles, tag + 1 for boundary lines). The
//! tag names: in `.vtu`, field data with one integer array per tag, named after it, holding its
//! `boundary_tag` value; in `.vtk` the same arrays as dataset field data after `CELL_TYPES`, their
//! names encoded as VTK encodes them (`%20` for a space), and as many as fit on the title
//! line (`… boundary tags: 1 outer.bottom, …`), which older files have alone.
//!
//! Regions (a mesh with [`Mesh::regions`], inner edges or region names of its own; one
//! without is written exactly as before): the inner edges are line cells after the boundary
//! lines (`boundary_tag` their tag + 1), an integer cell array `region` holds each cell's
//! region (a triangle's, a boundary line's triangle's, an inner edge's left region, 0-based
//! as in [`Mesh::regions`]), and field arrays `region:NAME` hold each region's number.
//! meshio reads `region` as cell data (it makes no cell sets from VTK files).

use std::io::{self, Write};
use std::path::Path;

use glam::DVec2;

use super::text::Tokens;
use super::{IoError, RawMesh, safe_name};
use crate::mesh::Mesh;

/// The prefix of the field arrays that name the regions (`region:inclusion` = 1).
const REGION_PREFIX: &str = "region:";

/// The cells of a mesh as both VTK writers list them, triangles first, then the boundary
/// lines: computed as they are written (no per-cell lists), from two buffers reserved
/// fallibly.
struct Cells<'m> {
    mesh: &'m Mesh,
    /// q of each triangle.
    q: Vec<f64>,
    /// A triangle of each edge (a boundary line gets its triangle's q).
    tri_of_edge: Vec<u32>,
}

impl<'m> Cells<'m> {
    fn of(mesh: &'m Mesh) -> io::Result<Self> {
        let q = super::try_qualities(mesh)?;
        let mut tri_of_edge =
            super::try_filled("the triangle of each edge", mesh.edges.len(), 0u32)?;
        for (t, te) in mesh.triangle_edges.iter().enumerate() {
            for &e in te {
                tri_of_edge[e as usize] = t as u32;
            }
        }
        Ok(Cells {
            mesh,
            q,
            tri_of_edge,
        })
    }

    fn len(&self) -> usize {
        self.mesh.triangles.len() + self.mesh.boundary_edges.len() + self.mesh.inner_edges.len()
    }

    /// The nodes of cell `i` (the array and how many of it are used).
    fn nodes(&self, i: usize) -> ([u32; 6], usize) {
        let nt = self.mesh.triangles.len();
        let nb = self.mesh.boundary_edges.len();
        if i < nt {
            super::triangle_nodes(self.mesh, i)
        } else {
            let (l, n) = if i < nt + nb {
                super::boundary_line(self.mesh, i - nt)
            } else {
                super::inner_line(self.mesh, i - nt - nb)
            };
            ([l[0], l[1], l[2], 0, 0, 0], n)
        }
    }

    fn kind(&self, i: usize) -> u8 {
        let quad = self.mesh.order() == 2;
        match (i < self.mesh.triangles.len(), quad) {
            (true, false) => 5,
            (true, true) => 22,
            (false, false) => 3,
            (false, true) => 21,
        }
    }

    /// The triangle of cell `i`: itself, the one a boundary line bounds, one beside an inner
    /// edge.
    fn triangle(&self, i: usize) -> usize {
        let nt = self.mesh.triangles.len();
        let nb = self.mesh.boundary_edges.len();
        if i < nt {
            i
        } else if i < nt + nb {
            let e = self.mesh.boundary_edge_ids[i - nt] as usize;
            self.tri_of_edge[e] as usize
        } else {
            let [a, b] = self.mesh.inner_edges[i - nt - nb].nodes;
            let e = super::edge_index(self.mesh, a, b).unwrap_or(0);
            self.tri_of_edge[e] as usize
        }
    }

    fn quality(&self, i: usize) -> f64 {
        self.q[self.triangle(i)]
    }

    fn tag(&self, i: usize) -> u32 {
        let nt = self.mesh.triangles.len();
        let nb = self.mesh.boundary_edges.len();
        if i < nt {
            0
        } else if i < nt + nb {
            self.mesh.boundary_tags[i - nt] + 1
        } else {
            self.mesh.inner_edges[i - nt - nb].tag + 1
        }
    }

    /// The `region` of cell `i`: a triangle's, a boundary line's triangle's, an inner edge's
    /// left region.
    fn region(&self, i: usize) -> u32 {
        let nt = self.mesh.triangles.len();
        let nb = self.mesh.boundary_edges.len();
        if i < nt + nb {
            self.mesh.region_of(self.triangle(i))
        } else {
            self.mesh.inner_edges[i - nt - nb].left
        }
    }
}

/// Text for an XML attribute value: markup characters as entities, tab, line feed and
/// carriage return as character references (so XML readers keep them), other control
/// characters (not allowed in XML 1.0) as spaces.
fn xml_escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\t' => out.push_str("&#9;"),
            '\n' => out.push_str("&#10;"),
            '\r' => out.push_str("&#13;"),
            c if c.is_control() => out.push(' '),
            c => out.push(c),
        }
    }
    out
}

fn xml_unescape(s: &str) -> String {
    s.replace("&lt;", "<")
        .replace("&gt;", ">")
        .replace("&quot;", "\"")
        .replace("&apos;", "'")
        .replace("&#9;", "\t")
        .replace("&#10;", "\n")
        .replace("&#13;", "\r")
        .replace("&amp;", "&")
}

pub(crate) fn write_vtu<W: Write>(w: &mut W, mesh: &Mesh) -> io::Result<()> {
    let c = Cells::of(mesh)?;
    writeln!(w, "<?xml version=\"1.0\"?>")?;
    writeln!(
        w,
        "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">"
    )?;
    writeln!(w, "  <UnstructuredGrid>")?;
    writeln!(w, "    <FieldData>")?;
    for (i, name) in mesh.tag_names.iter().enumerate() {
        writeln!(
            w,
            "      <DataArray type=\"Int32\" Name=\"{}\" NumberOfTuples=\"1\" format=\"ascii\">{}</DataArray>",
            xml_escape(name),
            i + 1
        )?;
    }
    let regions = super::has_regions(mesh);
    if regions {
        for (r, name) in super::region_names(mesh).iter().enumerate() {
            writeln!(
                w,
                "      <DataArray type=\"Int32\" Name=\"{REGION_PREFIX}{}\" NumberOfTuples=\"1\" format=\"ascii\">{r}</DataArray>",
                xml_escape(name),
            )?;
        }
    }
    writeln!(w, "    </FieldData>")?;
    writeln!(
        w,
        "    <Piece NumberOfPoints=\"{}\" NumberOfCells=\"{}\">",
        mesh.points.len(),
        c.len()
    )?;
    writeln!(w, "      <Points>")?;
    writeln!(
        w,
        "        <DataArray type=\"Float64\" Name=\"Points\" NumberOfComponents=\"3\" format=\"ascii\">"
    )?;
    for p in &mesh.points {
        writeln!(w, "{:?} {:?} 0", p.x, p.y)?;
    }
    writeln!(w, "        </DataArray>")?;
    writeln!(w, "      </Points>")?;
    writeln!(w, "      <Cells>")?;
    writeln!(
        w,
        "        <DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">"
    )?;
    for i in 0..c.len() {
        let (v, n) = c.nodes(i);
        for (k, x) in v[..n].iter().enumerate() {
            write!(w, "{}{x}", if k == 0 { "" } else { " " })?;
        }
        writeln!(w)?;
    }
    writeln!(w, "        </DataArray>")?;
    writeln!(
        w,
        "        <DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">"
    )?;
    let mut off = 0;
    for i in 0..c.len() {
        off += c.nodes(i).1;
        writeln!(w, "{off}")?;
    }
    writeln!(w, "        </DataArray>")?;
    writeln!(
        w,
        "        <DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">"
    )?;
    for i in 0..c.len() {
        writeln!(w, "{}", c.kind(i))?;
    }
    writeln!(w, "        </DataArray>")?;
    writeln!(w, "      </Cells>")?;
    writeln!(w, "      <CellData Scalars=\"quality\">")?;
    writeln!(
        w,
        "        <DataArray type=\"Float64\" Name=\"quality\" format=\"ascii\">"
    )?;
    for i in 0..c.len() {
        writeln!(w, "{:?}", c.quality(i))?;
    }
    writeln!(w, "        </DataArray>")?;
    writeln!(
        w,
        "        <DataArray type=\"Int32\" Name=\"boundary_tag\" format=\"ascii\">"
    )?;
    for i in 0..c.len() {
        writeln!(w, "{}", c.tag(i))?;
    }
    writeln!(w, "        </DataArray>")?;
    if regions {
        writeln!(
            w,
            "        <DataArray type=\"Int32\" Name=\"region\" format=\"ascii\">"
        )?;
        for i in 0..c.len() {
            writeln!(w, "{}", c.region(i))?;
        }
        writeln!(w, "        </DataArray>")?;
    }
    writeln!(w, "      </CellData>")?;
    writeln!(w, "    </Piece>")?;
    writeln!(w, "  </UnstructuredGrid>")?;
    writeln!(w, "</VTKFile>")
}

pub(crate) fn write_legacy<W: Write>(w: &mut W, mesh: &Mesh) -> io::Result<()> {
    let c = Cells::of(mesh)?;
    let n = c.len();
    writeln!(w, "# vtk DataFile Version 4.2")?;
    writeln!(w, "{}", legacy_title(mesh))?;
    writeln!(w, "ASCII")?;
    writeln!(w, "DATASET UNSTRUCTURED_GRID")?;
    writeln!(w, "POINTS {} double", mesh.points.len())?;
    for p in &mesh.points {
        writeln!(w, "{:?} {:?} 0", p.x, p.y)?;
    }
    let size: usize = (0..n).map(|i| c.nodes(i).1 + 1).sum();
    writeln!(w, "CELLS {n} {size}")?;
    for i in 0..n {
        let (v, k) = c.nodes(i);
        write!(w, "{k}")?;
        for x in &v[..k] {
            write!(w, " {x}")?;
        }
        writeln!(w)?;
    }
    writeln!(w, "CELL_TYPES {n}")?;
    for i in 0..c.len() {
        writeln!(w, "{}", c.kind(i))?;
    }
    // The tag names, whole, as dataset field data after the cells (where Gmsh has stopped
    // reading and VTK and meshio read it): one integer array per tag, named after it (encoded
    // as VTK encodes array names), holding its `boundary_tag` value, as in `.vtu`.
    // The region names likewise, prefixed `region:`, holding the region's number.
    let regions = super::has_regions(mesh);
    let region_names = if regions {
        super::region_names(mesh)
    } else {
        Vec::new()
    };
    if !mesh.tag_names.is_empty() || regions {
        writeln!(
            w,
            "FIELD FieldData {}",
            mesh.tag_names.len() + region_names.len()
        )?;
        for (i, name) in mesh.tag_names.iter().enumerate() {
            writeln!(w, "{} 1 1 int\n{}", encode_name(name), i + 1)?;
        }
        for (r, name) in region_names.iter().enumerate() {
            writeln!(
                w,
                "{} 1 1 int\n{r}",
                encode_name(&format!("{REGION_PREFIX}{name}"))
            )?;
        }
    }
    writeln!(w, "CELL_DATA {n}")?;
    writeln!(w, "SCALARS quality double 1\nLOOKUP_TABLE default")?;
    for i in 0..c.len() {
        writeln!(w, "{:?}", c.quality(i))?;
    }
    writeln!(w, "SCALARS boundary_tag int 1\nLOOKUP_TABLE default")?;
    for i in 0..c.len() {
        writeln!(w, "{}", c.tag(i))?;
    }
    if regions {
        writeln!(w, "SCALARS region int 1\nLOOKUP_TABLE default")?;
        for i in 0..c.len() {
            writeln!(w, "{}", c.region(i))?;
        }
    }
    Ok(())
}

/// An array name as VTK's legacy writer encodes it: every byte that is not printable ASCII,
/// and `%` and `"`, as `%XX` (hexadecimal), so the name is one token that VTK decodes back;
/// an empty name as `%00`... (see [`decode_name`]), which none is in practice.
fn encode_name(name: &str) -> String {
    use std::fmt::Write as _;
    if name.is_empty() {
        return "%00".to_owned();
    }
    let mut out = String::with_capacity(name.len());
    for &b in name.as_bytes() {
        if (33..=126).contains(&b) && b != b'%' && b != b'"' {
            out.push(char::from(b));
        } else {
            let _ = write!(out, "%{b:02X}");
        }
    }
    out
}

/// The name [`encode_name`] encoded (`%XX` decoded, `%00` alone the empty name); a name
/// that is not valid UTF-8 once decoded, or a `%` without two hexadecimal digits, is kept as
/// it is.
fn decode_name(token: &str) -> String {
    if token == "%00" {
        return String::new();
    }
    let bytes = token.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        let hex = bytes
            .get(i + 1..i + 3)
            .filter(|h| h.iter().all(u8::is_ascii_hexdigit))
            .and_then(|h| u8::from_str_radix(std::str::from_utf8(h).ok()?, 16).ok());
        match (bytes[i], hex) {
            (b'%', Some(b)) => {
                out.push(b);
                i += 3;
            }
            (b, _) => {
                out.push(b);
                i += 1;
            }
        }
    }
    String::from_utf8(out).unwrap_or_else(|_| token.to_owned())
}

/// The title line: counts, then the tag names as `boundary tags: 1 name, 2 name, …`, as many
/// as fit VTK's 256-byte header line, for a human reader and for files written before the
/// names went in a `FIELD` (Gmsh stops reading at any section before `POINTS`, so that one
/// comes after the cells).
fn legacy_title(mesh: &Mesh) -> String {
    let mut title = format!(
        "KMG mesh: {} nodes, {} triangles of order {}; boundary tags:",
        mesh.points.len(),
        mesh.triangles.len(),
        mesh.order()
    );
    for (i, name) in mesh.tag_names.iter().enumerate() {
        let entry = format!(" {} {}", i + 1, safe_name(name).replace(',', "_"));
        if title.len() + entry.len() + 1 > 255 {
            break;
        }
        if i > 0 {
            title.push(',');
        }
        title.push_str(&entry);
    }
    title
}

/// Tag names from a title written by [`legacy_title`].
fn names_from_title(title: &str) -> Vec<(i64, String)> {
    let Some((_, list)) = title.split_once("boundary tags:") else {
        return Vec::new();
    };
    list.split(',')
        .filter_map(|e| {
            let (k, name) = e.trim().split_once(' ')?;
            Some((k.parse().ok()?, name.trim().to_owned()))
        })
        .collect()
}

/// What both readers collect before building the mesh.
#[derive(Default)]
struct Grid {
    points: Vec<DVec2>,
    /// Cell node lists and VTK types.
    cells: Vec<(u8, Vec<u32>)>,
    /// `boundary_tag` per cell, if the file has it.
    boundary_tag: Option<Vec<i64>>,
    /// Field data: name and value of single-integer arrays.
    names: Vec<(i64, String)>,
    /// `region` per cell, if the file has it.
    region: Option<Vec<i64>>,
}

impl Grid {
    fn build(self, path: &Path) -> Result<Mesh, IoError> {
        let np = self.points.len();
        if let Some(bt) = &self.boundary_tag
            && bt.len() != self.cells.len()
        {
            return Err(IoError::invalid(
                path,
                format!(
                    "boundary_tag has {} values for {} cells",
                    bt.len(),
                    self.cells.len()
                ),
            ));
        }
        if let Some(r) = &self.region
            && r.len() != self.cells.len()
        {
            return Err(IoError::invalid(
                path,
                format!(
                    "region has {} values for {} cells",
                    r.len(),
                    self.cells.len()
                ),
            ));
        }
        let mut triangles = Vec::new();
        let mut mids = Vec::new();
        let mut lines = Vec::new();
        let mut tri_regions = Vec::new();
        let mut kinds = (false, false);
        for (i, (ty, v)) in self.cells.iter().enumerate() {
            if let Some(&bad) = v.iter().find(|&&x| x as usize >= np) {
                return Err(IoError::invalid(
                    path,
                    format!("cell {i} refers to point {bad} but there are {np} points"),
                ));
            }
            let want = match ty {
                5 => 3,
                22 | 21 => 6 - 3 * usize::from(*ty == 21),
                3 => 2,
                _ => continue,
            };
            if v.len() != want {
                return Err(IoError::invalid(
                    path,
                    format!("cell {i} of type {ty} has {} points, not {want}", v.len()),
                ));
            }
            if matches!(ty, 5 | 22) {
                tri_regions.push(self.region.as_ref().map_or(0, |r| r[i]));
            }
            match ty {
                5 => {
                    kinds.0 = true;
                    triangles.push([v[0], v[1], v[2]]);
                }
                22 => {
                    kinds.1 = true;
                    triangles.push([v[0], v[1], v[2]]);
                    mids.push([v[3], v[4], v[5]]);
                }
                _ => {
                    let g = self.boundary_tag.as_ref().map_or(1, |b| b[i]);
                    lines.push(([v[0], v[1]], g));
                }
            }
        }
        if kinds.0 && kinds.1 {
            return Err(IoError::invalid(
                path,
                "the file mixes 3-node and 6-node triangles",
            ));
        }
        // Field arrays `region:NAME` name the regions; the others the boundary tags.
        let (region_names, tag_names): (Vec<_>, Vec<_>) = self
            .names
            .into_iter()
            .partition(|n| n.1.starts_with(REGION_PREFIX));
        let region_names: Vec<(i64, String)> = region_names
            .into_iter()
            .map(|(v, n)| (v, n[REGION_PREFIX.len()..].to_owned()))
            .collect();
        let (tag_names, lines) = super::tags_from_groups(&tag_names, lines);
        let (region_names, regions) = if self.region.is_some() {
            if let Some(bad) = tri_regions
                .iter()
                .find(|&&r| r < 0 || r > i64::from(u32::MAX) / 2)
            {
                return Err(IoError::invalid(
                    path,
                    format!("region {bad} of a triangle is not a region number"),
                ));
            }
            super::regions_from_groups(&region_names, &tri_regions)
        } else {
            (Vec::new(), Vec::new())
        };
        RawMesh {
            points: self.points,
            triangles,
            mid_nodes: kinds.1.then_some(mids),
            lines,
            tag_names,
            n_fixed: 0,
            regions,
            region_names,
        }
        .build(path)
    }
}

fn read_points(tk: &mut Tokens<'_>, n: usize, grid: &mut Grid) -> Result<(), IoError> {
    grid.points.reserve(tk.capacity(n, 3));
    for _ in 0..n {
        let x = tk.float("x")?;
        let y = tk.float("y")?;
        tk.float("z")?;
        grid.points.push(DVec2::new(x, y));
    }
    Ok(())
}

fn ints(tk: &mut Tokens<'_>, n: usize, what: &str) -> Result<Vec<i64>, IoError> {
    (0..n).map(|_| tk.parse::<i64>(what)).collect()
}

fn node_index(tk: &Tokens<'_>, v: i64) -> Result<u32, IoError> {
    u32::try_from(v).map_err(|_| tk.error(format!("point index {v} is out of range")))
}

pub(crate) fn read_legacy(path: &Path, text: &str) -> Result<Mesh, IoError> {
    let mut tk = Tokens::new(path, text, None);
    let head = tk.rest_of_line();
    if !head.starts_with("# vtk DataFile Version") {
        return Err(IoError::parse(
            path,
            1,
            "not a legacy VTK file: the first line must be \"# vtk DataFile Version x.y\"",
        ));
    }
    let title = tk.next_line().unwrap_or("");
    let Some(kind) = tk.next_line() else {
        return Err(tk.error("unexpected end of file after the title"));
    };
    if !kind.eq_ignore_ascii_case("ASCII") {
        return Err(tk.error(format!("only ASCII legacy VTK is read, not {kind:?}")));
    }
    let mut g = Grid::default();
    // The names of the title, unless a `FIELD` gives them whole.
    let title_names = names_from_title(title);
    let mut cell_count = 0usize;
    let mut in_cell_data = false;
    let mut data_n = 0usize;
    let mut types: Vec<u8> = Vec::new();
    let mut cells: Vec<Vec<u32>> = Vec::new();
    while let Some(word) = tk.try_next() {
        match word {
            "DATASET" => {
                let ty = tk.next("a dataset type")?;
                if ty != "UNSTRUCTURED_GRID" {
                    return Err(tk.error(format!("dataset {ty} is not an unstructured grid")));
                }
            }
            "FIELD" => {
                tk.next("the field name")?;
                let arrays: usize = tk.parse("the number of field arrays")?;
                for _ in 0..arrays {
                    let name = tk.next("an array name")?.to_owned();
                    let comps: usize = tk.parse("the number of components")?;
                    let tuples: usize = tk.parse("the number of tuples")?;
                    let ty = tk.next("a data type")?.to_ascii_lowercase();
                    let Some(count) = comps.checked_mul(tuples) else {
                        return Err(tk.error(format!(
                            "field array {name}: {comps} components × {tuples} tuples is too many"
                        )));
                    };
                    let mut values = Vec::with_capacity(tk.capacity(count, 1));
                    for _ in 0..count {
                        values.push(tk.parse::<f64>("a field value")?);
                    }
                    if in_cell_data && name == "boundary_tag" && values.len() == data_n {
                        g.boundary_tag = Some(values.iter().map(|&v| v as i64).collect());
                    } else if in_cell_data && name == "region" && values.len() == data_n {
                        g.region = Some(values.iter().map(|&v| v as i64).collect());
                    } else if !in_cell_data && count == 1 && ty.contains("int") {
                        g.names.push((values[0] as i64, decode_name(&name)));
                    }
                }
            }
            "POINTS" => {
                let n: usize = tk.parse("the number of points")?;
                tk.next("the point data type")?;
                read_points(&mut tk, n, &mut g)?;
            }
            "CELLS" => {
                let n: usize = tk.parse("the number of cells")?;
                let size: usize = tk.parse("the size of the cell list")?;
                cell_count = n;
                // 5.1 layout: OFFSETS and CONNECTIVITY arrays.
                let save = tk.save();
                let next = tk.next("the cells")?;
                if next == "OFFSETS" {
                    tk.next("the offsets' type")?;
                    let off = ints(&mut tk, n, "an offset")?;
                    tk.expect("CONNECTIVITY")?;
                    tk.next("the connectivity's type")?;
                    let conn = ints(&mut tk, size, "a point index")?;
                    for w in off.windows(2) {
                        let (a, b) = (w[0], w[1]);
                        if a < 0 || b < a || b as usize > conn.len() {
                            return Err(tk.error("OFFSETS are not increasing within CONNECTIVITY"));
                        }
                        let mut c = Vec::new();
                        for &v in &conn[a as usize..b as usize] {
                            c.push(node_index(&tk, v)?);
                        }
                        cells.push(c);
                    }
                    cell_count = cells.len();
                } else {
                    tk.restore(save);
                    for _ in 0..n {
                        let k: usize = tk.parse("the number of points of a cell")?;
                        let mut c = Vec::with_capacity(tk.capacity(k, 1));
                        for _ in 0..k {
                            let v: i64 = tk.parse("a point index")?;
                            c.push(node_index(&tk, v)?);
                        }
                        cells.push(c);
                    }
                }
            }
            "CELL_TYPES" => {
                let n: usize = tk.parse("the number of cell types")?;
                for _ in 0..n {
                    types.push(tk.parse::<u8>("a cell type")?);
                }
            }
            "CELL_DATA" | "POINT_DATA" => {
                in_cell_data = word == "CELL_DATA";
                data_n = tk.parse("the number of values")?;
            }
            "SCALARS" => {
                let name = tk.next("the scalars' name")?.to_owned();
                tk.next("the scalars' type")?;
                let mut tok = tk.next("LOOKUP_TABLE")?;
                let mut comps = 1usize;
                if tok != "LOOKUP_TABLE" {
                    comps = tok
                        .parse()
                        .map_err(|_| tk.error(format!("expected LOOKUP_TABLE, found {tok:?}")))?;
                    tok = tk.next("LOOKUP_TABLE")?;
                }
                if tok != "LOOKUP_TABLE" {
                    return Err(tk.error(format!("expected LOOKUP_TABLE, found {tok:?}")));
                }
                tk.next("the lookup table's name")?;
                let Some(count) = data_n.checked_mul(comps) else {
                    return Err(tk.error(format!(
                        "scalars {name}: {data_n} values × {comps} components is too many"
                    )));
                };
                let mut values = Vec::with_capacity(tk.capacity(count, 1));
                for _ in 0..count {
                    values.push(tk.parse::<f64>("a scalar value")?);
                }
                if in_cell_data && name == "boundary_tag" && comps == 1 {
                    g.boundary_tag = Some(values.iter().map(|&v| v as i64).collect());
                }
                if in_cell_data && name == "region" && comps == 1 {
                    g.region = Some(values.iter().map(|&v| v as i64).collect());
                }
            }
            "METADATA" => {
                // Skip to the blank line that ends it: not written by us; refuse plainly.
                return Err(tk.error("METADATA sections are not supported"));
            }
            other => {
                return Err(tk.error(format!("unexpected {other:?} in a legacy VTK file")));
            }
        }
    }
    if types.len() != cells.len() || cells.len() != cell_count {
        return Err(IoError::invalid(
            path,
            format!("{} cells but {} cell types", cells.len(), types.len()),
        ));
    }
    g.cells = types.into_iter().zip(cells).collect();
    if g.names.is_empty() {
        g.names = title_names;
    }
    g.build(path)
}

/// The attribute `key` of an XML start tag's text.
fn attribute(tag: &str, key: &str) -> Option<String> {
    let pat = format!("{key}=\"");
    let mut from = 0;
    while let Some(i) = tag[from..].find(&pat) {
        let at = from + i;
        // Must start an attribute: preceded by white space.
        if at > 0 && tag.as_bytes()[at - 1].is_ascii_whitespace() {
            let start = at + pat.len();
            let end = tag[start..].find('"')? + start;
            return Some(xml_unescape(&tag[start..end]));
        }
        from = at + pat.len();
    }
    None
}

pub(crate) fn read_vtu(path: &Path, text: &str) -> Result<Mesh, IoError> {
    // Line numbers counted as the reader moves forward: linear in the file, not quadratic.
    let mut counted = (0usize, 1usize);
    let mut line_at = |pos: usize| {
        let (from, line) = counted;
        let pos = pos.max(from);
        let line = line
            + text.as_bytes()[from..pos]
                .iter()
                .filter(|&&b| b == b'\n')
                .count();
        counted = (pos, line);
        line
    };
    if !text.contains("<VTKFile") || !text.contains("UnstructuredGrid") {
        return Err(IoError::parse(
            path,
            1,
            "not a VTK XML unstructured grid (no <VTKFile type=\"UnstructuredGrid\">)",
        ));
    }
    let mut g = Grid::default();
    let mut section = String::new();
    let mut connectivity: Option<Vec<i64>> = None;
    let mut offsets: Option<Vec<i64>> = None;
    let mut types: Option<Vec<i64>> = None;
    let mut n_points: Option<usize> = None;
    let mut pos = 0;
    while let Some(i) = text[pos..].find('<') {
        let start = pos + i;
        let Some(j) = text[start..].find('>') else {
            return Err(IoError::parse(path, line_at(start), "unterminated XML tag"));
        };
        let tag = &text[start + 1..start + j];
        pos = start + j + 1;
        let name = tag
            .split(|c: char| c.is_whitespace() || c == '/')
            .next()
            .unwrap_or("");
        match name {
            "Points" | "Cells" | "CellData" | "PointData" | "FieldData" => {
                section = name.to_owned();
            }
            "Piece" => {
                n_points = attribute(tag, "NumberOfPoints").and_then(|s| s.parse().ok());
            }
            "AppendedData" => {
                return Err(IoError::Unsupported {
                    path: path.to_owned(),
                    what: "appended (raw or base64) VTU data is not read; write ASCII".into(),
                });
            }
            "DataArray" => {
                let line = line_at(start);
                let format = attribute(tag, "format").unwrap_or_else(|| "ascii".into());
                if format != "ascii" {
                    return Err(IoError::Unsupported {
                        path: path.to_owned(),
                        what: format!(
                            "line {line}: DataArray format {format:?} is not read; write ASCII"
                        ),
                    });
                }
                let (body, body_line) = if tag.ends_with('/') {
                    // <DataArray … />: an empty array.
                    ("", line)
                } else {
                    let Some(end) = text[pos..].find("</DataArray>") else {
                        return Err(IoError::parse(path, line, "DataArray without </DataArray>"));
                    };
                    let body = &text[pos..pos + end];
                    let body_line = line_at(pos);
                    pos += end + "</DataArray>".len();
                    (body, body_line)
                };
                let array_name = attribute(tag, "Name").unwrap_or_default();
                let mut tk = Tokens::at_line(path, body, None, body_line);
                match section.as_str() {
                    "Points" => {
                        let comps: usize = attribute(tag, "NumberOfComponents")
                            .and_then(|s| s.parse().ok())
                            .unwrap_or(3);
                        if comps != 3 {
                            return Err(IoError::parse(
                                path,
                                line,
                                format!("points have {comps} components, 3 expected"),
                            ));
                        }
                        let mut k = 0;
                        while tk.try_next().is_some() {
                            k += 1;
                        }
                        if k % 3 != 0 {
                            return Err(IoError::parse(
                                path,
                                line,
                                format!("{k} point coordinates is not a multiple of 3"),
                            ));
                        }
                        let mut tk = Tokens::at_line(path, body, None, body_line);
                        read_points(&mut tk, k / 3, &mut g)?;
                    }
                    "Cells" => {
                        let mut v = Vec::new();
                        while let Some(t) = tk.try_next() {
                            v.push(t.parse::<i64>().map_err(|_| {
                                tk.error(format!(
                                    "expected an integer in {array_name}, found {t:?}"
                                ))
                            })?);
                        }
                        match array_name.as_str() {
                            "connectivity" => connectivity = Some(v),
                            "offsets" => offsets = Some(v),
                            "types" => types = Some(v),
                            _ => {}
                        }
                    }
                    "CellData" if array_name == "region" => {
                        let mut v = Vec::new();
                        while let Some(t) = tk.try_next() {
                            v.push(t.parse::<i64>().map_err(|_| {
                                tk.error(format!("expected an integer region, found {t:?}"))
                            })?);
                        }
                        g.region = Some(v);
                    }
                    "CellData" if array_name == "boundary_tag" => {
                        let mut v = Vec::new();
                        while let Some(t) = tk.try_next() {
                            v.push(t.parse::<i64>().map_err(|_| {
                                tk.error(format!("expected an integer boundary tag, found {t:?}"))
                            })?);
                        }
                        g.boundary_tag = Some(v);
                    }
                    "FieldData" => {
                        let ty = attribute(tag, "type").unwrap_or_default();
                        let vals: Vec<&str> = std::iter::from_fn(|| tk.try_next()).collect();
                        if ty.contains("Int")
                            && vals.len() == 1
                            && let Ok(v) = vals[0].parse::<i64>()
                        {
                            g.names.push((v, array_name));
                        }
                    }
                    _ => {}
                }
            }
            _ => {}
        }
    }
    let (Some(conn), Some(off), Some(types)) = (connectivity, offsets, types) else {
        return Err(IoError::invalid(
            path,
            "the <Cells> need connectivity, offsets and types arrays",
        ));
    };
    if off.len() != types.len() {
        return Err(IoError::invalid(
            path,
            format!("{} offsets but {} cell types", off.len(), types.len()),
        ));
    }
    if let Some(n) = n_points
        && n != g.points.len()
    {
        return Err(IoError::invalid(
            path,
            format!(
                "NumberOfPoints is {n} but {} points are listed",
                g.points.len()
            ),
        ));
    }
    let mut prev = 0i64;
    for (&o, &ty) in off.iter().zip(&types) {
        if o < prev || o as usize > conn.len() {
            return Err(IoError::invalid(
                path,
                "offsets are not increasing within the connectivity",
            ));
        }
        let mut c = Vec::with_capacity((o - prev) as usize);
        for &v in &conn[prev as usize..o as usize] {
            c.push(
                u32::try_from(v).map_err(|_| {
                    IoError::invalid(path, format!("point index {v} is out of range"))
                })?,
            );
        }
        g.cells.push((u8::try_from(ty).unwrap_or(0), c));
        prev = o;
    }
    g.build(path)
}
