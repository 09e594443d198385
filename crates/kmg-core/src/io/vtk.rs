//! VTK XML `.vtu` and legacy `.vtk` (4.2 layout).
use std::io::{self, Write};
use std::path::Path;

use super::IoError;
use crate::mesh::Mesh;

pub(crate) fn write_vtu<W: Write>(_w: &mut W, _mesh: &Mesh) -> io::Result<()> {
    Err(io::Error::other("the VTU writer is not written yet"))
}
pub(crate) fn write_legacy<W: Write>(_w: &mut W, _mesh: &Mesh) -> io::Result<()> {
    Err(io::Error::other("the VTK writer is not written yet"))
}
pub(crate) fn read_vtu(path: &Path, _text: &str) -> Result<Mesh, IoError> {
    Err(IoError::Unsupported {
        path: path.to_owned(),
        what: "the VTU reader is not written yet".into(),
    })
}
pub(crate) fn read_legacy(path: &Path, _text: &str) -> Result<Mesh, IoError> {
    Err(IoError::Unsupported {
        path: path.to_owned(),
        what: "the VTK reader is not written yet".into(),
    })
}
