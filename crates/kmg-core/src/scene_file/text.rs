//! Scene files as text: RON in ([`parse`], [`load`], errors placed at their line and column)
//! and out ([`SceneFile::to_ron`], [`save`], atomic).

use std::path::Path;

use super::{SceneError, SceneFile};
use crate::expr;

/// Line and column (1-based, in characters) of the first occurrence of `needle` in `text`
/// that starts before byte `before` (the last such one), or the first one anywhere.
pub(super) fn locate(text: &str, needle: &str, before: Option<usize>) -> Option<(usize, usize)> {
    let starts: Vec<usize> = text.match_indices(needle).map(|(i, _)| i).collect();
    let at = match before {
        Some(b) => starts.iter().rev().find(|&&i| i < b).or(starts.first()),
        None => starts.first(),
    }?;
    Some(line_col(text, *at))
}

fn line_col(text: &str, byte: usize) -> (usize, usize) {
    let head = &text[..byte];
    let line = head.matches('\n').count() + 1;
    let col = head.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

fn byte_of(text: &str, line: usize, col: usize) -> usize {
    let mut offset = 0;
    for (i, l) in text.split_inclusive('\n').enumerate() {
        if i + 1 == line {
            return offset
                + l.char_indices()
                    .nth(col.saturating_sub(1))
                    .map_or(l.len(), |(b, _)| b);
        }
        offset += l.len();
    }
    text.len()
}

impl SceneFile {
    /// The scene as RON text (pretty-printed; every field written but, with a drawing, the
    /// geometry and bbox derived from it).
    pub fn to_ron(&self) -> String {
        let file = super::drawing::for_writing(self);
        let config = ron::ser::PrettyConfig::new()
            .depth_limit(64)
            .indentor("    ")
            .compact_arrays(false);
        // Serialising plain data with finite numbers cannot fail.
        ron::ser::to_string_pretty(&*file, config).unwrap_or_else(|e| format!("// {e}"))
    }
}

/// Reads a scene from RON text and checks it ([`SceneFile::check`]); every error carries the
/// line and column where it was found when it can be placed.
pub fn parse(text: &str) -> Result<SceneFile, SceneError> {
    let _ = expr::take_last_error();
    let mut file: SceneFile = match ron::from_str(text) {
        Ok(f) => f,
        Err(e) => return Err(syntax_error(text, &e)),
    };
    super::drawing::complete(&mut file);
    file.problems().map_err(|p| p.into_error(Some(text)))?;
    Ok(file)
}

fn syntax_error(text: &str, e: &ron::error::SpannedError) -> SceneError {
    let (mut line, mut column) = (e.span.start.line.max(1), e.span.start.col.max(1));
    if let Some(ee) = expr::take_last_error() {
        // Place the expression's own column: find the string literal ending where the reader
        // stopped and count from its opening quote.
        let end = byte_of(text, e.span.end.line, e.span.end.col);
        let head = &text[..end.min(text.len())];
        if let Some(close) = head.rfind('"')
            && let Some(open) = head[..close].rfind('"')
        {
            let (l, c) = line_col(text, open);
            line = l;
            column = c + ee.column;
        }
    }
    SceneError::Syntax {
        line,
        column,
        message: e.code.to_string(),
    }
}

/// Reads and checks a scene file.
pub fn load(path: impl AsRef<Path>) -> Result<SceneFile, SceneError> {
    let path = path.as_ref();
    let text = std::fs::read_to_string(path).map_err(|e| SceneError::Io {
        path: path.to_owned(),
        message: e.to_string(),
    })?;
    parse(&text)
}

/// Writes a scene file atomically as [`crate::io::write_mesh`] writes a mesh: to a temporary
/// file with a short name in the same folder, then renamed (a FIFO or device is written
/// into, a symbolic link followed); on an error the old file stays and nothing is left.
pub fn save(path: impl AsRef<Path>, file: &SceneFile) -> Result<(), SceneError> {
    let path = path.as_ref();
    let mut text = file.to_ron();
    text.push('\n');
    crate::io::write_bytes(path, text.as_bytes()).map_err(|e| SceneError::Io {
        path: path.to_owned(),
        message: match e {
            crate::io::IoError::Io { source, .. } => source.to_string(),
            other => other.to_string(),
        },
    })
}
