//! Triangle files.
use std::io::{self, Write};
use std::path::{Path, PathBuf};

use super::IoError;
use crate::mesh::Mesh;

#[derive(Clone, Copy, Debug)]
pub(crate) enum Part {
    Node,
    Ele,
    Edge,
    Neigh,
    Poly,
}
impl Part {
    pub const ALL: [Part; 5] = [Part::Node, Part::Ele, Part::Edge, Part::Neigh, Part::Poly];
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
pub(crate) fn base_path(path: &Path) -> PathBuf {
    match path.extension().and_then(|e| e.to_str()) {
        Some("node" | "ele" | "edge" | "neigh" | "poly") => path.with_extension(""),
        _ => path.to_owned(),
    }
}
pub(crate) fn write<W: Write>(_w: &mut W, _mesh: &Mesh, _part: Part) -> io::Result<()> {
    Err(io::Error::other("the Triangle writer is not written yet"))
}
pub(crate) fn read(path: &Path) -> Result<Mesh, IoError> {
    Err(IoError::Unsupported {
        path: path.to_owned(),
        what: "the Triangle reader is not written yet".into(),
    })
}
