//! Mesh files that finite-element tools read: Gmsh MSH 4.1 and 2.2, VTK XML `.vtu` and legacy
//! `.vtk`, Triangle `.node`/`.ele`/`.edge`/`.neigh`/`.poly`, MATLAB/Octave `.m`, JSON, and an SVG
//! picture coloured by quality.
//!
//! [`write_mesh`] writes every file to a temporary file in the same folder and renames it, so an
//! error leaves an earlier file at that path intact and no temporary file (see `write`: FIFOs
//! and devices are written into, Triangle's five files replaced all or none, the file-size
//! limit respected); [`read_mesh`] reads every format but SVG back into a [`Mesh`] (node and
//! triangle order kept, boundary tags and their names restored where the format carries
//! them). Readers never allocate from a declared count more than the rest of the file can
//! hold, are linear in their input, refuse devices, and answer an [`IoError`] naming the file
//! (and line or byte) for any malformed input — never a panic.
//!
//! Tag names: JSON, `.vtu` and the legacy `.vtk` (in a `FIELD`) keep any name; Gmsh files
//! write a `"` as `'` and a control character (a line break) as a space, Triangle comments and
//! MATLAB scripts the control characters as spaces.
//!
//! Tag numbers in files: boundary tag `i` (an index into [`Mesh::tag_names`]) is written as
//! `i + 1`, so every tag is at least 1; the domain (the triangles) is group `tag_names.len() + 1`
//! in Gmsh files and tag 0 in the VTK `boundary_tag` cell data.

mod json;
mod matlab;
mod msh;
mod msh_binary;
mod msh_common;
mod svg;
mod text;
mod triangle;
mod vtk;
mod write;

use std::io::Write;
use std::path::{Path, PathBuf};

use glam::DVec2;
use thiserror::Error;

use crate::mesh::{InnerEdge, Mesh};
use crate::quality;

pub use svg::svg_string;

/// A mesh file format.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Format {
    /// Gmsh MSH 4.1 ASCII, with `$Entities` and physical groups (the default for `.msh`).
    Msh41,
    /// Gmsh MSH 2.2 ASCII with `$PhysicalNames` (what MFEM, sfepy and flow123d read).
    Msh22,
    /// Gmsh MSH 4.1 binary (little-endian), otherwise as [`Format::Msh41`].
    Msh41Binary,
    /// Gmsh MSH 2.2 binary (little-endian), otherwise as [`Format::Msh22`].
    Msh22Binary,
    /// VTK XML unstructured grid (`.vtu`, ParaView), ASCII.
    Vtu,
    /// Legacy VTK in the 4.2 layout (`CELLS n size`), ASCII.
    Vtk,
    /// Triangle's `.node`, `.ele`, `.edge`, `.neigh` and `.poly` files with boundary markers.
    Triangle,
    /// A MATLAB/Octave script defining `p`, `t`, `be`, `bn`, the tags, and PDE-Toolbox `p, e, t`.
    Matlab,
    /// JSON: points, triangles, edges, boundary edges with tags, boundary nodes, neighbours, q.
    Json,
    /// SVG picture with triangles coloured by quality and a legend (write only).
    Svg,
}

impl Format {
    /// Every format, in the order of the enum.
    pub const ALL: [Format; 10] = [
        Format::Msh41,
        Format::Msh22,
        Format::Msh41Binary,
        Format::Msh22Binary,
        Format::Vtu,
        Format::Vtk,
        Format::Triangle,
        Format::Matlab,
        Format::Json,
        Format::Svg,
    ];

    /// The format of a file by its extension: `.msh` → MSH 4.1, `.vtu`, `.vtk`, `.node` or
    /// `.ele` → Triangle, `.m` → MATLAB, `.json`, `.svg` (case-insensitive).
    pub fn from_path(path: &Path) -> Option<Format> {
        let ext = path.extension()?.to_str()?.to_ascii_lowercase();
        Some(match ext.as_str() {
            "msh" => Format::Msh41,
            "vtu" => Format::Vtu,
            "vtk" => Format::Vtk,
            "node" | "ele" => Format::Triangle,
            "m" => Format::Matlab,
            "json" => Format::Json,
            "svg" => Format::Svg,
            _ => return None,
        })
    }

    /// The format for a `--format` value: `msh`, `msh41`, `msh4`, `msh2`, `msh22`,
    /// `msh41-binary` (or `msh-binary`, `msh4-binary`), `msh22-binary` (or `msh2-binary`), `vtu`,
    /// `vtk`, `triangle`, `matlab` (or `m`, `octave`), `json`, `svg` (case-insensitive).
    pub fn from_name(name: &str) -> Option<Format> {
        Some(match name.to_ascii_lowercase().as_str() {
            "msh" | "msh41" | "msh4" | "gmsh" => Format::Msh41,
            "msh2" | "msh22" | "gmsh22" => Format::Msh22,
            "msh41-binary" | "msh4-binary" | "msh-binary" => Format::Msh41Binary,
            "msh22-binary" | "msh2-binary" => Format::Msh22Binary,
            "vtu" => Format::Vtu,
            "vtk" => Format::Vtk,
            "triangle" | "node" | "ele" => Format::Triangle,
            "matlab" | "octave" | "m" => Format::Matlab,
            "json" => Format::Json,
            "svg" => Format::Svg,
            _ => return None,
        })
    }

    /// The canonical `--format` name of the format.
    pub fn name(self) -> &'static str {
        match self {
            Format::Msh41 => "msh41",
            Format::Msh22 => "msh22",
            Format::Msh41Binary => "msh41-binary",
            Format::Msh22Binary => "msh22-binary",
            Format::Vtu => "vtu",
            Format::Vtk => "vtk",
            Format::Triangle => "triangle",
            Format::Matlab => "matlab",
            Format::Json => "json",
            Format::Svg => "svg",
        }
    }

    /// The usual file extension (without the dot); Triangle's is `node`.
    pub fn extension(self) -> &'static str {
        match self {
            Format::Msh41 | Format::Msh22 | Format::Msh41Binary | Format::Msh22Binary => "msh",
            Format::Vtu => "vtu",
            Format::Vtk => "vtk",
            Format::Triangle => "node",
            Format::Matlab => "m",
            Format::Json => "json",
            Format::Svg => "svg",
        }
    }

    /// Whether [`read_mesh`] reads the format (all but SVG).
    pub fn can_read(self) -> bool {
        self != Format::Svg
    }
}

impl std::fmt::Display for Format {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Why a mesh file could not be written or read; every variant names the file.
#[derive(Debug, Error)]
pub enum IoError {
    /// The operating system refused (no such folder, no permission, disk full, …).
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The error from the system.
        #[source]
        source: std::io::Error,
    },
    /// The file's contents do not follow the format.
    #[error("{}:{line}: {what}", path.display())]
    Parse {
        /// The file.
        path: PathBuf,
        /// The 1-based line where the problem was found.
        line: usize,
        /// What is wrong.
        what: String,
    },
    /// The file parses but does not describe a usable mesh (bad index, wrong sizes, …).
    #[error("{}: {what}", path.display())]
    Invalid {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        what: String,
    },
    /// The format cannot do what was asked (e.g. reading an SVG picture back).
    #[error("{}: {what}", path.display())]
    Unsupported {
        /// The file.
        path: PathBuf,
        /// What is not supported.
        what: String,
    },
}

impl IoError {
    /// The file the error is about.
    pub fn path(&self) -> &Path {
        match self {
            IoError::Io { path, .. }
            | IoError::Parse { path, .. }
            | IoError::Invalid { path, .. }
            | IoError::Unsupported { path, .. } => path,
        }
    }

    pub(crate) fn io(path: &Path, source: std::io::Error) -> Self {
        IoError::Io {
            path: path.to_owned(),
            source,
        }
    }

    pub(crate) fn invalid(path: &Path, what: impl Into<String>) -> Self {
        IoError::Invalid {
            path: path.to_owned(),
            what: what.into(),
        }
    }

    pub(crate) fn parse(path: &Path, line: usize, what: impl Into<String>) -> Self {
        IoError::Parse {
            path: path.to_owned(),
            line,
            what: what.into(),
        }
    }
}

/// The files [`write_mesh`] writes for `path` in `format`: `path` itself, or Triangle's five
/// (`.node`, `.ele`, `.edge`, `.neigh`, `.poly` on the base name of `path`).
pub fn output_paths(path: &Path, format: Format) -> Vec<PathBuf> {
    match format {
        Format::Triangle => {
            let base = triangle::base_path(path);
            triangle::Part::ALL
                .iter()
                .map(|part| triangle::part_path(&base, part.extension()))
                .collect()
        }
        _ => vec![path.to_owned()],
    }
}

/// Writes `mesh` to `path` in `format` and returns the files written (one, or five for
/// Triangle: the base name of `path` gets `.node`, `.ele`, `.edge`, `.neigh` and `.poly`).
///
/// Each file is first written to a temporary file in the same folder (a short name, so any
/// valid target name works) and then renamed over the target, so on any error an earlier
/// file at that path stays intact and no temporary file is left; the error names the path.
/// Triangle's five files are replaced all or none. A target that is a FIFO or a device
/// (`/dev/null`, `/dev/stdout`) is written into, never replaced; a symbolic link is followed.
/// A write that would pass the process's file-size limit fails with "file too large"
/// instead of being killed by SIGXFSZ. The mesh must pass [`Mesh::check_indices`]; one with
/// out-of-range indices is refused before anything is written.
pub fn write_mesh(path: &Path, mesh: &Mesh, format: Format) -> Result<Vec<PathBuf>, IoError> {
    check_indices(path, mesh)?;
    match format {
        Format::Triangle => {
            let parts: Vec<(PathBuf, write::Body<'_>)> = output_paths(path, format)
                .into_iter()
                .zip(triangle::Part::ALL)
                .map(|(file, part)| {
                    let body: write::Body<'_> =
                        Box::new(move |w: &mut write::Out<'_>| triangle::write(w, mesh, part));
                    (file, body)
                })
                .collect();
            write::write_set(parts)
        }
        _ => {
            let file = write::write_one(path, |w: &mut write::Out<'_>| match format {
                Format::Msh41 => msh::write41(w, mesh),
                Format::Msh22 => msh::write22(w, mesh),
                Format::Msh41Binary => msh_binary::write41(w, mesh),
                Format::Msh22Binary => msh_binary::write22(w, mesh),
                Format::Vtu => vtk::write_vtu(w, mesh),
                Format::Vtk => vtk::write_legacy(w, mesh),
                Format::Matlab => matlab::write(w, mesh),
                Format::Json => json::write(w, mesh),
                Format::Svg => svg::write(w, mesh),
                Format::Triangle => unreachable!("handled above"),
            })?;
            Ok(vec![file])
        }
    }
}

/// Writes `bytes` to `path` as [`write_mesh`] writes a file: through a temporary file and a
/// rename, or into a FIFO or device; nothing left behind on an error.
pub fn write_bytes(path: &Path, bytes: &[u8]) -> Result<(), IoError> {
    write::write_one(path, |w| w.write_all(bytes)).map(|_| ())
}

/// Reads a mesh written in `format` (every format but [`Format::Svg`]); the four Gmsh formats
/// each read ASCII and binary MSH 4.1 and 2.2 alike. For Triangle, `path`
/// may name the `.node` or the `.ele` file or the base name; `.ele` and `.node` are needed, the
/// boundary markers come from `.edge` (or `.poly`), and tag names from their comments.
///
/// Node and triangle order are kept; clockwise triangles are turned counter-clockwise; for
/// 6-node meshes the corner nodes are numbered before the midpoints (as [`Mesh`] wants), and
/// nodes in no triangle are dropped. The JSON reader keeps the file's edge, neighbour and
/// boundary lists as they are (checking only that indices are in range), so
/// [`Mesh::validate`] tells whether the file is consistent.
pub fn read_mesh(path: &Path, format: Format) -> Result<Mesh, IoError> {
    match format {
        Format::Msh41 | Format::Msh22 | Format::Msh41Binary | Format::Msh22Binary => {
            let data = read_bytes(path)?;
            msh::read_bytes(path, &data)
        }
        Format::Vtu => vtk::read_vtu(path, &read_text(path)?),
        Format::Vtk => vtk::read_legacy(path, &read_text(path)?),
        Format::Triangle => triangle::read(path),
        Format::Matlab => matlab::read(path, &read_text(path)?),
        Format::Json => json::read(path, &read_text(path)?),
        Format::Svg => Err(IoError::Unsupported {
            path: path.to_owned(),
            what: "an SVG picture cannot be read back as a mesh".into(),
        }),
    }
}

/// The most bytes a reader takes from a file: a quarter of the memory this process may use
/// ([`crate::limits::memory_limit`]; parsing needs several times the file), at most 64 GiB.
fn read_limit() -> u64 {
    crate::limits::memory_limit()
        .map_or(64 << 30, |(bytes, _)| bytes / 4)
        .clamp(1 << 20, 64 << 30)
}

/// The bytes of a mesh file. A device (`/dev/zero`, a disk) is refused: it is no mesh file
/// and may never end; a FIFO or a file is read up to [`read_limit`], past which the file is
/// refused as too large rather than read until memory runs out.
pub(crate) fn read_bytes(path: &Path) -> Result<Vec<u8>, IoError> {
    use std::io::Read;
    use std::os::unix::fs::FileTypeExt;
    let meta = std::fs::metadata(path).map_err(|e| IoError::io(path, e))?;
    let ft = meta.file_type();
    if ft.is_char_device() || ft.is_block_device() {
        return Err(IoError::invalid(
            path,
            "is a device, not a mesh file (a mesh is read from a file or a pipe)",
        ));
    }
    if ft.is_dir() {
        return Err(IoError::invalid(path, "is a folder, not a mesh file"));
    }
    let limit = read_limit();
    if meta.len() > limit {
        return Err(IoError::invalid(
            path,
            format!(
                "the file has {} bytes; at most {limit} are read (a quarter of the memory available)",
                meta.len()
            ),
        ));
    }
    if ft.is_file() {
        // Its size is known and within the limit.
        return std::fs::read(path).map_err(|e| IoError::io(path, e));
    }
    let file = std::fs::File::open(path).map_err(|e| IoError::io(path, e))?;
    let mut data = Vec::new();
    // The size the file says it has, reserved fallibly (a pipe says 0 and grows).
    data.try_reserve_exact(meta.len() as usize + 1)
        .map_err(|_| {
            IoError::invalid(
                path,
                format!("not enough memory to read its {} bytes", meta.len()),
            )
        })?;
    file.take(limit + 1)
        .read_to_end(&mut data)
        .map_err(|e| IoError::io(path, e))?;
    if data.len() as u64 > limit {
        return Err(IoError::invalid(
            path,
            format!("more than {limit} bytes come from it; at most that many are read"),
        ));
    }
    Ok(data)
}

pub(crate) fn read_text(path: &Path) -> Result<String, IoError> {
    String::from_utf8(read_bytes(path)?).map_err(|e| {
        IoError::invalid(
            path,
            format!(
                "not text: invalid UTF-8 at byte {}",
                e.utf8_error().valid_up_to()
            ),
        )
    })
}

/// Refuses meshes whose indices would make a writer index out of bounds: those of
/// [`Mesh::check_indices`], then the regions and the inner edges.
fn check_indices(path: &Path, mesh: &Mesh) -> Result<(), IoError> {
    mesh.check_indices()
        .map_err(|e| IoError::invalid(path, format!("cannot write the mesh: {}", e.0)))?;
    check_regions(mesh).map_err(|e| IoError::invalid(path, format!("cannot write the mesh: {e}")))
}

/// The region lists of `mesh` refer to what exists: one region per triangle (or none), each
/// named, and every inner edge an edge of the mesh with a named tag and named regions.
pub(crate) fn check_regions(mesh: &Mesh) -> Result<(), String> {
    let nt = mesh.triangles.len();
    let nr = mesh.region_names.len().max(1);
    if !mesh.regions.is_empty() && mesh.regions.len() != nt {
        return Err(format!(
            "{} region entries for {nt} triangles",
            mesh.regions.len()
        ));
    }
    if let Some(t) = mesh.regions.iter().position(|&r| r as usize >= nr) {
        return Err(format!(
            "triangle {t} is in region {}, past the {nr} region names",
            mesh.regions[t]
        ));
    }
    for (j, e) in mesh.inner_edges.iter().enumerate() {
        let [a, b] = e.nodes;
        if edge_index(mesh, a, b).is_none() {
            return Err(format!(
                "inner edge {j} ({a}–{b}) is not an edge of the mesh"
            ));
        }
        if e.tag as usize >= mesh.tag_names.len() {
            return Err(format!(
                "inner edge {j} has tag {}, past the {} tag names",
                e.tag,
                mesh.tag_names.len()
            ));
        }
        if e.left.max(e.right) as usize >= nr {
            return Err(format!(
                "inner edge {j} lies between regions {} and {}, past the {nr} region names",
                e.left, e.right
            ));
        }
    }
    Ok(())
}

/// Whether `mesh` carries regions a writer must write: a region list, inner edges, or region
/// names other than the one default (a mesh without them is written exactly as before
/// regions existed).
pub(crate) fn has_regions(mesh: &Mesh) -> bool {
    !mesh.regions.is_empty()
        || !mesh.inner_edges.is_empty()
        || mesh.region_names.len() != 1
        || mesh.region_names[0] != crate::mesh::DEFAULT_REGION
}

/// The region names of `mesh`, never empty (`["domain"]` stands for an empty list).
pub(crate) fn region_names(mesh: &Mesh) -> Vec<String> {
    if mesh.region_names.is_empty() {
        vec![crate::mesh::DEFAULT_REGION.to_owned()]
    } else {
        mesh.region_names.clone()
    }
}

/// The index in `mesh.edges` of the edge between nodes `a` and `b`.
pub(crate) fn edge_index(mesh: &Mesh, a: u32, b: u32) -> Option<usize> {
    let key = [a.min(b), a.max(b)];
    mesh.edges.binary_search(&key).ok()
}

/// The nodes of inner edge `j` as a line element: its two ends (oriented with its left region
/// on the left), then for 6-node meshes its midpoint; the array and how many are used. The
/// edge must exist ([`check_regions`]).
pub(crate) fn inner_line(mesh: &Mesh, j: usize) -> ([u32; 3], usize) {
    let [a, b] = mesh.inner_edges[j].nodes;
    match (&mesh.edge_midpoints, edge_index(mesh, a, b)) {
        (Some(em), Some(e)) => ([a, b, em[e]], 3),
        _ => ([a, b, 0], 2),
    }
}

/// The 1-based left and right subdomains of each edge of `mesh` as PDE Toolbox's `e(6:7,:)`
/// and Triangle's attributes count regions: region `r` is `r + 1`, 0 is outside.
pub(crate) fn edge_sides(mesh: &Mesh) -> Vec<[u32; 2]> {
    let mut sides = vec![[0u32; 2]; mesh.edges.len()];
    for (t, tri) in mesh.triangles.iter().enumerate() {
        let r = mesh.region_of(t) + 1;
        for (&v, &e) in tri.iter().zip(&mesh.triangle_edges[t]) {
            // The triangle is on the left of its counter-clockwise edge v → next corner.
            let side = usize::from(mesh.edges[e as usize][0] != v);
            sides[e as usize][side] = r;
        }
    }
    sides
}

/// The midpoint node of boundary edge `i` of a 6-node mesh (`None` for 3 nodes).
pub(crate) fn boundary_midpoint(mesh: &Mesh, i: usize) -> Option<u32> {
    let em = mesh.edge_midpoints.as_ref()?;
    Some(em[mesh.boundary_edge_ids[i] as usize])
}

/// The nodes of boundary edge `i` as a line element: its two ends, then for 6-node meshes
/// its midpoint; the array and how many of it are used. No allocation.
pub(crate) fn boundary_line(mesh: &Mesh, i: usize) -> ([u32; 3], usize) {
    let [a, b] = mesh.boundary_edges[i];
    match boundary_midpoint(mesh, i) {
        Some(m) => ([a, b, m], 3),
        None => ([a, b, 0], 2),
    }
}

/// The nodes of triangle `t` (3 corners, then for order 2 the 3 midpoints) without the
/// allocation of [`Mesh::element_nodes`]: the array and how many of it are used.
pub(crate) fn triangle_nodes(mesh: &Mesh, t: usize) -> ([u32; 6], usize) {
    let [a, b, c] = mesh.triangles[t];
    match &mesh.mid_nodes {
        Some(m) => {
            let [d, e, f] = m[t];
            ([a, b, c, d, e, f], 6)
        }
        None => ([a, b, c, 0, 0, 0], 3),
    }
}

/// The error of a writer whose buffer of `bytes` could not be reserved.
pub(crate) fn no_memory(what: &str, bytes: u64) -> std::io::Error {
    std::io::Error::new(
        std::io::ErrorKind::OutOfMemory,
        format!(
            "out of memory: {what} ({}) could not be reserved",
            crate::limits::mib(bytes)
        ),
    )
}

/// The items of `items` in a vector reserved fallibly: a writer's large buffers come from
/// here, so that a write short of memory fails with an error instead of aborting.
pub(crate) fn try_collect<T>(
    what: &str,
    items: impl ExactSizeIterator<Item = T>,
) -> std::io::Result<Vec<T>> {
    crate::limits::try_collect(items).map_err(|bytes| no_memory(what, bytes))
}

/// `n` copies of `value` in a vector reserved fallibly (see [`try_collect`]).
pub(crate) fn try_filled<T: Clone>(what: &str, n: usize, value: T) -> std::io::Result<Vec<T>> {
    try_collect(what, std::iter::repeat_n(value, n))
}

/// The quality of every triangle, in a vector reserved fallibly.
pub(crate) fn try_qualities(mesh: &Mesh) -> std::io::Result<Vec<f64>> {
    let p = &mesh.points;
    try_collect(
        "the triangle qualities",
        mesh.triangles.iter().map(|t| {
            quality::triangle_quality(p[t[0] as usize], p[t[1] as usize], p[t[2] as usize])
        }),
    )
}

/// A mesh as most files describe it: nodes, elements and tagged boundary lines.
pub(crate) struct RawMesh {
    pub points: Vec<DVec2>,
    pub triangles: Vec<[u32; 3]>,
    pub mid_nodes: Option<Vec<[u32; 3]>>,
    /// Boundary lines `[a, b]` with their tag (an index into `tag_names`).
    pub lines: Vec<([u32; 2], u32)>,
    pub tag_names: Vec<String>,
    pub n_fixed: usize,
    /// The region of each triangle (an index into `region_names`), or empty: all region 0.
    /// Lines of `lines` on interior edges become the mesh's inner edges, their left and
    /// right regions those of the triangles on either side.
    pub regions: Vec<u32>,
    /// The region names; empty stands for `["domain"]`.
    pub region_names: Vec<String>,
}

impl RawMesh {
    /// Builds the full [`Mesh`]: orientation, corner-first numbering, topology, 6-node lists and
    /// the boundary tags of the lines.
    pub fn build(mut self, path: &Path) -> Result<Mesh, IoError> {
        let np = self.points.len();
        if self.triangles.is_empty() {
            return Err(IoError::invalid(path, "the file has no triangle"));
        }
        let check = |v: u32, what: &str| {
            if v as usize >= np {
                Err(IoError::invalid(
                    path,
                    format!("{what} refers to node {v} but there are {np} nodes"),
                ))
            } else {
                Ok(())
            }
        };
        for t in &self.triangles {
            for &v in t {
                check(v, "a triangle")?;
            }
        }
        if let Some(m) = &self.mid_nodes {
            if m.len() != self.triangles.len() {
                return Err(IoError::invalid(
                    path,
                    "one midpoint triple per triangle expected",
                ));
            }
            for t in m {
                for &v in t {
                    check(v, "a triangle's midpoint")?;
                }
            }
        }
        for (l, tag) in &self.lines {
            check(l[0], "a boundary line")?;
            check(l[1], "a boundary line")?;
            if *tag as usize >= self.tag_names.len() {
                return Err(IoError::invalid(
                    path,
                    format!("boundary tag {tag} has no name"),
                ));
            }
        }
        let nr = self.region_names.len().max(1);
        if !self.regions.is_empty() && self.regions.len() != self.triangles.len() {
            return Err(IoError::invalid(
                path,
                format!(
                    "{} region numbers for {} triangles",
                    self.regions.len(),
                    self.triangles.len()
                ),
            ));
        }
        if let Some(t) = self.regions.iter().position(|&r| r as usize >= nr) {
            return Err(IoError::invalid(
                path,
                format!(
                    "triangle {t} is in region {}, but there are {nr} regions",
                    self.regions[t]
                ),
            ));
        }
        // Counter-clockwise triangles.
        for (t, tri) in self.triangles.iter_mut().enumerate() {
            let [a, b, c] = tri.map(|v| self.points[v as usize]);
            if quality::signed_area(a, b, c) < 0.0 {
                tri.swap(1, 2);
                if let Some(m) = &mut self.mid_nodes {
                    let [m12, m23, m31] = m[t];
                    m[t] = [m31, m23, m12];
                }
            }
        }
        // Corners first, then midpoints; unused nodes dropped; order otherwise kept.
        let mut role = vec![0u8; np]; // 1 corner, 2 midpoint
        for &v in self.triangles.iter().flatten() {
            role[v as usize] = 1;
        }
        if let Some(m) = &self.mid_nodes {
            for &v in m.iter().flatten() {
                if role[v as usize] == 1 {
                    return Err(IoError::invalid(
                        path,
                        format!("node {v} is both a corner and a midpoint"),
                    ));
                }
                role[v as usize] = 2;
            }
        }
        let order: Vec<usize> = (0..np)
            .filter(|&v| role[v] == 1)
            .chain((0..np).filter(|&v| role[v] == 2))
            .collect();
        if order.len() != np || order.iter().enumerate().any(|(i, &v)| i != v) {
            let mut new_index = vec![u32::MAX; np];
            for (i, &v) in order.iter().enumerate() {
                new_index[v] = i as u32;
            }
            let kept_fixed = (0..self.n_fixed.min(np))
                .take_while(|&v| new_index[v] == v as u32)
                .count();
            self.n_fixed = kept_fixed;
            self.points = order.iter().map(|&v| self.points[v]).collect();
            for t in &mut self.triangles {
                *t = t.map(|v| new_index[v as usize]);
            }
            if let Some(m) = &mut self.mid_nodes {
                for t in m.iter_mut() {
                    *t = t.map(|v| new_index[v as usize]);
                }
            }
            let mut lines = Vec::with_capacity(self.lines.len());
            for (l, tag) in &self.lines {
                let l = l.map(|v| new_index[v as usize]);
                if l.contains(&u32::MAX) {
                    return Err(IoError::invalid(
                        path,
                        "a boundary line uses a node that is in no triangle",
                    ));
                }
                lines.push((l, *tag));
            }
            self.lines = lines;
        }
        let nc = role.iter().filter(|&&r| r == 1).count();
        if self.n_fixed > nc {
            self.n_fixed = nc;
        }
        let mut mesh = Mesh::from_triangles(self.points, self.triangles, self.n_fixed);
        if let Some(mid) = self.mid_nodes {
            let mut em = vec![u32::MAX; mesh.edges.len()];
            for (t, m) in mid.iter().enumerate() {
                for (k, &mk) in m.iter().enumerate() {
                    let e = mesh.triangle_edges[t][k] as usize;
                    if em[e] != u32::MAX && em[e] != mk {
                        let [a, b] = mesh.edges[e];
                        return Err(IoError::invalid(
                            path,
                            format!(
                                "edge {a}–{b} has two different midpoint nodes, {} and {}",
                                em[e], mk
                            ),
                        ));
                    }
                    em[e] = mk;
                }
            }
            mesh.mid_nodes = Some(mid);
            mesh.edge_midpoints = Some(em);
            mesh.rebuild_topology();
        }
        // Boundary tags from the lines.
        if !self.tag_names.is_empty() {
            let mut by_key: Vec<(u64, usize)> = mesh
                .boundary_edges
                .iter()
                .enumerate()
                .map(|(i, e)| (edge_key(e[0], e[1]), i))
                .collect();
            by_key.sort_unstable();
            let mut tags = vec![u32::MAX; mesh.boundary_edges.len()];
            let mut inner = Vec::new();
            for (l, tag) in &self.lines {
                let key = edge_key(l[0], l[1]);
                if let Ok(j) = by_key.binary_search_by(|probe| probe.0.cmp(&key)) {
                    tags[by_key[j].1] = *tag;
                } else if let Some(e) = edge_index(&mesh, l[0], l[1]) {
                    inner.push((*l, *tag, e));
                }
            }
            if !inner.is_empty() {
                mesh.regions = std::mem::take(&mut self.regions);
                let sides = edge_sides(&mesh);
                mesh.inner_edges = inner
                    .iter()
                    .map(|&([a, b], tag, e)| {
                        // sides[e] is (left, right) of the edge low → high, 1-based.
                        let [l, r] = sides[e].map(|s| s.saturating_sub(1));
                        let (left, right) = if a < b { (l, r) } else { (r, l) };
                        InnerEdge {
                            nodes: [a, b],
                            tag,
                            left,
                            right,
                        }
                    })
                    .collect();
                mesh.inner_edges.sort_by_key(|e| (e.nodes, e.tag));
                mesh.inner_edges.dedup_by_key(|e| (e.nodes, e.tag));
                self.regions = std::mem::take(&mut mesh.regions);
            }
            let mut names = self.tag_names;
            if tags.contains(&u32::MAX) {
                let untagged = names.len() as u32;
                names.push("untagged".to_owned());
                for t in &mut tags {
                    if *t == u32::MAX {
                        *t = untagged;
                    }
                }
            }
            mesh.boundary_tags = tags;
            mesh.tag_names = names;
        }
        if self.regions.iter().any(|&r| r != 0) {
            mesh.regions = self.regions;
        }
        if !self.region_names.is_empty() {
            mesh.region_names = self.region_names;
        }
        if !mesh.regions.is_empty() {
            add_missing_interfaces(&mut mesh);
        }
        Ok(mesh)
    }
}

/// Makes every edge between triangles of two regions an inner edge: a file that gives the
/// regions but no line on some interface (a Gmsh mesh of two physical surfaces without a
/// physical curve between them) gets those edges tagged `"a|b"` (the higher-numbered
/// region's name first, as the mesher names an unnamed interface), oriented from the lower
/// node to the higher.
fn add_missing_interfaces(mesh: &mut Mesh) {
    let sides = edge_sides(mesh);
    let mut have = vec![false; mesh.edges.len()];
    for e in &mesh.inner_edges {
        if let Some(k) = edge_index(mesh, e.nodes[0], e.nodes[1]) {
            have[k] = true;
        }
    }
    let mut added = Vec::new();
    for (k, &[l, r]) in sides.iter().enumerate() {
        if l != 0 && r != 0 && l != r && !have[k] {
            let (left, right) = (l - 1, r - 1);
            let name = {
                let n = |x: u32| {
                    mesh.region_names
                        .get(x as usize)
                        .cloned()
                        .unwrap_or_default()
                };
                format!("{}|{}", n(left.max(right)), n(left.min(right)))
            };
            let tag = match mesh.tag_names.iter().position(|t| *t == name) {
                Some(t) => t as u32,
                None => {
                    mesh.tag_names.push(name);
                    (mesh.tag_names.len() - 1) as u32
                }
            };
            added.push(InnerEdge {
                nodes: mesh.edges[k],
                tag,
                left,
                right,
            });
        }
    }
    if !added.is_empty() {
        mesh.inner_edges.extend(added);
        mesh.inner_edges.sort_by_key(|e| (e.nodes, e.tag));
    }
}

/// Boundary tags from the group numbers of the lines (physical tags, VTK `boundary_tag`s):
/// the groups named in the file and those used by lines, in increasing order, become tags
/// 0, 1, …; a group without a name is called `tag<group>`.
pub(crate) fn tags_from_groups(
    names: &[(i64, String)],
    lines: Vec<([u32; 2], i64)>,
) -> (Vec<String>, Vec<([u32; 2], u32)>) {
    let of: Vec<i64> = lines.iter().map(|l| l.1).collect();
    let (tag_names, index) = numbered_groups(names, &of, "tag");
    let lines = lines
        .into_iter()
        .zip(index)
        .map(|((l, _), i)| (l, i))
        .collect();
    (tag_names, lines)
}

/// Regions from the group numbers of the triangles (physical surfaces, VTK `region`s,
/// Triangle attributes): as [`tags_from_groups`], a group without a name called
/// `region<group>` — or `"domain"` when it is the only one. The region of each triangle,
/// empty when all are in region 0.
pub(crate) fn regions_from_groups(
    names: &[(i64, String)],
    of_triangle: &[i64],
) -> (Vec<String>, Vec<u32>) {
    let (mut region_names, mut regions) = numbered_groups(names, of_triangle, "region");
    if region_names.len() == 1 && !names.iter().any(|n| Some(&n.0) == of_triangle.first()) {
        region_names[0] = crate::mesh::DEFAULT_REGION.to_owned();
    }
    if regions.iter().all(|&r| r == 0) {
        regions.clear();
    }
    (region_names, regions)
}

/// The distinct groups of `names` and `of` in increasing order, numbered 0, 1, …: their
/// names (the first given, else `<prefix><group>`) and the number of each of `of`.
fn numbered_groups(names: &[(i64, String)], of: &[i64], prefix: &str) -> (Vec<String>, Vec<u32>) {
    let mut groups: Vec<i64> = names
        .iter()
        .map(|n| n.0)
        .chain(of.iter().copied())
        .collect();
    groups.sort_unstable();
    groups.dedup();
    // The first name given for each group, as a linear look-up.
    let mut by_group: std::collections::HashMap<i64, &str> = std::collections::HashMap::new();
    for (g, name) in names {
        by_group.entry(*g).or_insert(name);
    }
    let group_names = groups
        .iter()
        .map(|&g| {
            by_group
                .get(&g)
                .map_or_else(|| format!("{prefix}{g}"), |n| (*n).to_owned())
        })
        .collect();
    let index = of
        .iter()
        .map(|g| groups.binary_search(g).unwrap_or(0) as u32)
        .collect();
    (group_names, index)
}

fn edge_key(a: u32, b: u32) -> u64 {
    (u64::from(a.min(b)) << 32) | u64::from(a.max(b))
}

/// A boundary tag name on one line: every control character (a line break, a tab, …)
/// becomes a space, for formats with no escape for them.
pub(crate) fn one_line(name: &str) -> String {
    name.chars()
        .map(|c| if c.is_control() { ' ' } else { c })
        .collect()
}

/// A boundary tag name made safe for formats that split on white space.
pub(crate) fn safe_name(name: &str) -> String {
    let s: String = name
        .chars()
        .map(|c| {
            if c.is_whitespace() || c.is_control() || c == '"' || c == '\'' {
                '_'
            } else {
                c
            }
        })
        .collect();
    if s.is_empty() { "_".to_owned() } else { s }
}

#[cfg(test)]
pub(crate) mod tests;
