//! SVG picture.
use std::io::{self, Write};

use crate::mesh::Mesh;

/// The SVG picture of `mesh` as a string.
pub fn svg_string(_mesh: &Mesh) -> String {
    String::new()
}
pub(crate) fn write<W: Write>(_w: &mut W, _mesh: &Mesh) -> io::Result<()> {
    Err(io::Error::other("the SVG writer is not written yet"))
}
