//! MATLAB/Octave `.m`.
use std::io::{self, Write};
use std::path::Path;

use super::IoError;
use crate::mesh::Mesh;

pub(crate) fn write<W: Write>(_w: &mut W, _mesh: &Mesh) -> io::Result<()> {
    Err(io::Error::other("the MATLAB writer is not written yet"))
}
pub(crate) fn read(path: &Path, _text: &str) -> Result<Mesh, IoError> {
    Err(IoError::Unsupported {
        path: path.to_owned(),
        what: "the MATLAB reader is not written yet".into(),
    })
}
