//! The File menu's dialogs: file dialogs behind [`FileDialogs`] (rfd's native dialogs on a
//! worker thread in the app, [`QueuedPaths`] in tests and scripts), their file-type filters,
//! default extensions and the bundled scenes. The writers they lead to are in
//! [`crate::export`] (meshes) and [`crate::png_out`] (pictures).

use std::collections::VecDeque;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use kmg_core::Format;

/// One entry of a dialog's file-type list.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct FileFilter {
    /// What the person reads, e.g. `"Scene (RON)"`.
    pub name: String,
    /// Extensions without the dot.
    pub extensions: Vec<String>,
}

impl FileFilter {
    /// A filter from a name and extensions.
    pub fn new(name: &str, extensions: &[&str]) -> Self {
        Self {
            name: name.to_owned(),
            extensions: extensions.iter().map(|e| (*e).to_owned()).collect(),
        }
    }
}

/// The filter of scene files.
pub fn scene_filter() -> FileFilter {
    FileFilter::new("KMG scene (RON)", &["ron"])
}

/// The filter of a mesh format.
pub fn format_filter(format: Format) -> FileFilter {
    FileFilter::new(format.name(), &[format.extension()])
}

/// Asks the person for a file. Implementations may block (they are called on a worker thread);
/// `None` means the dialog was cancelled.
pub trait FileDialogs: Send + Sync {
    /// A file to open.
    fn open(&self, title: &str, filters: &[FileFilter]) -> Option<PathBuf>;
    /// A file to write, suggesting `file_name`.
    fn save(&self, title: &str, file_name: &str, filters: &[FileFilter]) -> Option<PathBuf>;
    /// Why these dialogs cannot be shown at all (the studio then shows its own), if so.
    fn unavailable(&self) -> Option<String> {
        None
    }
    /// Whether these are the system's dialogs (an answer within a few milliseconds then
    /// means none was shown).
    fn native(&self) -> bool {
        false
    }
}

/// No dialogs at all: what a session without a desktop portal has (the studio shows its own
/// dialog, with this reason).
#[derive(Clone, Debug, Default)]
pub struct NoDialogs(pub String);

impl FileDialogs for NoDialogs {
    fn open(&self, _title: &str, _filters: &[FileFilter]) -> Option<PathBuf> {
        None
    }
    fn save(&self, _title: &str, _file_name: &str, _filters: &[FileFilter]) -> Option<PathBuf> {
        None
    }
    fn unavailable(&self) -> Option<String> {
        Some(self.0.clone())
    }
}

/// The system's dialogs through rfd (the XDG portal on Linux; `None` at once without one).
#[derive(Clone, Copy, Debug, Default)]
pub struct NativeDialogs;

fn rfd_dialog(title: &str, filters: &[FileFilter]) -> rfd::FileDialog {
    let mut d = rfd::FileDialog::new().set_title(title);
    for f in filters {
        d = d.add_filter(&f.name, &f.extensions);
    }
    d
}

impl FileDialogs for NativeDialogs {
    fn open(&self, title: &str, filters: &[FileFilter]) -> Option<PathBuf> {
        rfd_dialog(title, filters).pick_file()
    }
    fn save(&self, title: &str, file_name: &str, filters: &[FileFilter]) -> Option<PathBuf> {
        rfd_dialog(title, filters)
            .set_file_name(file_name)
            .save_file()
    }
    fn unavailable(&self) -> Option<String> {
        // rfd reaches the XDG desktop portal over the D-Bus session bus; `KMG_FILE_DIALOG=app`
        // asks for the studio's own dialog.
        if std::env::var("KMG_FILE_DIALOG").is_ok_and(|v| v == "app") {
            return Some("KMG_FILE_DIALOG=app asks for the studio's own file dialog".to_owned());
        }
        if std::env::var_os("DBUS_SESSION_BUS_ADDRESS").is_none() {
            return Some(
                "no D-Bus session bus, so no XDG desktop portal to show the system's file dialog"
                    .to_owned(),
            );
        }
        None
    }
    fn native(&self) -> bool {
        true
    }
}

/// Dialogs that answer with paths handed in beforehand, first in first out (`None`, as a
/// cancelled dialog, when none is left). What tests and scripted starts use.
#[derive(Debug, Default)]
pub struct QueuedPaths {
    open: Mutex<VecDeque<PathBuf>>,
    save: Mutex<VecDeque<PathBuf>>,
}

impl QueuedPaths {
    /// Queues the answer of the next Open dialog.
    pub fn push_open(&self, path: impl Into<PathBuf>) {
        if let Ok(mut q) = self.open.lock() {
            q.push_back(path.into());
        }
    }
    /// Queues the answer of the next Save dialog.
    pub fn push_save(&self, path: impl Into<PathBuf>) {
        if let Ok(mut q) = self.save.lock() {
            q.push_back(path.into());
        }
    }
}

impl FileDialogs for QueuedPaths {
    fn open(&self, _title: &str, _filters: &[FileFilter]) -> Option<PathBuf> {
        self.open.lock().ok()?.pop_front()
    }
    fn save(&self, _title: &str, _file_name: &str, _filters: &[FileFilter]) -> Option<PathBuf> {
        self.save.lock().ok()?.pop_front()
    }
}

/// `path` with the extension of `format` when it has none.
pub fn with_default_extension(path: PathBuf, extension: &str) -> PathBuf {
    if path.extension().is_some() {
        path
    } else {
        path.with_extension(extension)
    }
}

/// The scene files shipped in `assets/scenes/`, sorted by name (empty if the folder is not
/// there: an installed binary without the source tree).
pub fn bundled_scenes() -> Vec<PathBuf> {
    let mut dirs = vec![PathBuf::from("assets/scenes")];
    dirs.push(Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/scenes"));
    for dir in dirs {
        if let Ok(rd) = std::fs::read_dir(&dir) {
            let mut v: Vec<PathBuf> = rd
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.extension().is_some_and(|e| e == "ron"))
                .collect();
            v.sort();
            if !v.is_empty() {
                return v;
            }
        }
    }
    Vec::new()
}

/// A file's stem for titles and scene names.
pub fn stem(path: &Path) -> String {
    path.file_stem()
        .map_or_else(|| "scene".to_owned(), |s| s.to_string_lossy().into_owned())
}
