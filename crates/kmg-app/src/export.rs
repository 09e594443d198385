//! Exports of the mesher's mesh — Export mesh… (refined, raised to the chosen order, in the
//! chosen format) and Export picture ▸ SVG — on the core's one output pipeline
//! ([`kmg_core::output::produce`]), as `kmg mesh` writes them. Run on the worker thread, where
//! the mesher lives; failures are an [`ExportError`].

use std::path::{Path, PathBuf};
use std::sync::Arc;

use kmg_core::io::IoError;
use kmg_core::output::OutputError;
use kmg_core::{Format, Mesher};

/// What Export mesh… writes besides the file type.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ExportOptions {
    /// The file type when the chosen file's extension does not name one.
    pub format: Format,
    /// Regular refinement levels applied before writing (0–4).
    pub refine: u32,
    /// Element order: 1 (3-node) or 2 (6-node triangles).
    pub order: u8,
    /// With order 2: boundary midpoints projected onto the curved boundary.
    pub curved: bool,
}

impl Default for ExportOptions {
    fn default() -> Self {
        Self {
            format: Format::Msh41,
            refine: 0,
            order: 1,
            curved: true,
        }
    }
}

/// Most refinement levels Export mesh… offers.
pub const MAX_EXPORT_REFINE: u32 = 4;

/// Why an export wrote nothing (an earlier file at the path is left intact).
#[derive(Clone, Debug, thiserror::Error)]
pub enum ExportError {
    /// More refinement levels than [`MAX_EXPORT_REFINE`].
    #[error("{0} refinement levels: at most {MAX_EXPORT_REFINE}")]
    RefineLevels(u32),
    /// An element order other than 1 or 2.
    #[error("element order {0}: 1 or 2")]
    Order(u8),
    /// The worker has no mesher (it is being built, or it failed).
    #[error("no mesh to export")]
    NoMesher,
    /// The mesher has no mesh to give (a named boundary part is lost, say).
    #[error("no mesh to export: {0}")]
    NoMesh(String),
    /// The output pipeline refused (memory, a limit) or could not write.
    #[error(transparent)]
    Output(Arc<OutputError>),
    /// The SVG writer failed.
    #[error(transparent)]
    Write(Arc<IoError>),
}

impl PartialEq for ExportError {
    fn eq(&self, other: &Self) -> bool {
        self.to_string() == other.to_string()
    }
}

/// The file type of `path`: the chosen format when the extension is its own (`.msh` has four),
/// else the format the extension names, else the chosen one.
pub fn format_for(path: &Path, chosen: Format) -> Format {
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase());
    match ext {
        Some(e) if e == chosen.extension() => chosen,
        Some(_) => Format::from_path(path).unwrap_or(chosen),
        None => chosen,
    }
}

/// The mesher's current mesh, refined and raised to the chosen order, written to `path`;
/// returns the files written. Earlier files are left intact on failure (the writers write to
/// a temporary file and rename).
pub fn export_mesh(
    mesher: &Mesher,
    path: &Path,
    opts: &ExportOptions,
) -> Result<Vec<PathBuf>, ExportError> {
    if opts.refine > MAX_EXPORT_REFINE {
        return Err(ExportError::RefineLevels(opts.refine));
    }
    if !matches!(opts.order, 1 | 2) {
        return Err(ExportError::Order(opts.order));
    }
    // The mesh as `kmg mesh` writes it: refused when a named boundary part is lost.
    let mesh = mesher
        .result()
        .map_err(|e| ExportError::NoMesh(e.to_string()))?
        .mesh;
    // The core's one pipeline: refused with the estimate and the limit, never an abort,
    // when memory is short; the old file stays on any failure.
    let output = kmg_core::output::Output {
        refine: opts.refine,
        order: opts.order,
        curved: opts.curved,
        file: Some((path.to_owned(), format_for(path, opts.format))),
        ..Default::default()
    };
    // Interfaces and curves: refined and 6-node midpoints go onto their curves.
    let scene = mesher.scene();
    let curves = scene
        .regions
        .as_deref()
        .map(|r| r.curves_for(&mesh.tag_names));
    let curves = curves
        .as_ref()
        .map(|c| c as &dyn kmg_core::refine::InnerCurves);
    kmg_core::output::produce_on(mesh, scene.geometry.as_ref(), curves, &output, &mut |_| {
        true
    })
    .map(|out| out.files)
    .map_err(|e| ExportError::Output(Arc::new(e)))
}

/// The mesher's current mesh as an SVG picture at `path`.
pub fn export_svg(mesher: &Mesher, path: &Path) -> Result<Vec<PathBuf>, ExportError> {
    let mesh = mesher
        .result()
        .map_err(|e| ExportError::NoMesh(e.to_string()))?
        .mesh;
    kmg_core::io::write_mesh(path, &mesh, Format::Svg).map_err(|e| ExportError::Write(Arc::new(e)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn format_for_keeps_the_chosen_msh_flavour_and_follows_other_extensions() {
        let p = Path::new("a.msh");
        assert_eq!(format_for(p, Format::Msh22), Format::Msh22);
        assert_eq!(format_for(Path::new("a.vtu"), Format::Msh41), Format::Vtu);
        assert_eq!(format_for(Path::new("noext"), Format::Vtu), Format::Vtu);
    }

    #[test]
    fn bad_options_are_typed_refusals_before_anything_is_written() {
        let Some(scene) = kmg_core::examples::scene("disc") else {
            panic!("the disc example is built in");
        };
        let mesher = Mesher::new(scene).expect("the disc meshes");
        let path = std::env::temp_dir().join(format!("kmg-export-{}.msh", std::process::id()));
        let bad = ExportOptions {
            refine: MAX_EXPORT_REFINE + 1,
            ..Default::default()
        };
        assert!(matches!(
            export_mesh(&mesher, &path, &bad),
            Err(ExportError::RefineLevels(5))
        ));
        let bad = ExportOptions {
            order: 3,
            ..Default::default()
        };
        assert!(matches!(
            export_mesh(&mesher, &path, &bad),
            Err(ExportError::Order(3))
        ));
        assert!(!path.exists());
    }
}
