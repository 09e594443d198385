//! The in-app file dialog, shown when no native dialog can be: a path field, a folder listing
//! and the reason the native one is missing.

use std::path::{Path, PathBuf};

use egui::RichText;

use super::*;
use crate::colormap::BAD_RED;

/// An in-app file dialog in progress.
#[derive(Clone, Debug, PartialEq)]
pub struct InAppDialog {
    /// What the answer is for.
    pub purpose: DialogPurpose,
    /// The window's title ("Save scene as", …).
    pub title: String,
    /// Why the native dialog is not used.
    pub reason: String,
    /// Whether a file is to be written (else read).
    pub save: bool,
    /// The folder listed.
    pub dir: PathBuf,
    /// The path field: a name in `dir`, or a whole path.
    pub path: String,
    /// Extensions listed (without the dot; empty: every file).
    pub extensions: Vec<String>,
    /// The folder's entries: name, whether a folder.
    pub entries: Vec<(String, bool)>,
    /// Why the folder cannot be listed or the path not used.
    pub error: Option<String>,
    /// Whether the path field was given the keyboard focus (once, when the dialog opens).
    pub focused: bool,
}

impl InAppDialog {
    /// A dialog for `purpose` in `dir`, proposing `file_name`.
    pub fn new(
        purpose: DialogPurpose,
        title: &str,
        reason: String,
        save: bool,
        dir: PathBuf,
        file_name: &str,
        extensions: Vec<String>,
    ) -> Self {
        let mut d = Self {
            purpose,
            title: title.to_owned(),
            reason,
            save,
            dir,
            path: file_name.to_owned(),
            extensions,
            entries: Vec::new(),
            error: None,
            focused: false,
        };
        d.list();
        d
    }

    /// Reads the folder (folders first, then the files with a listed extension).
    pub fn list(&mut self) {
        self.entries.clear();
        self.error = None;
        match std::fs::read_dir(&self.dir) {
            Ok(rd) => {
                let mut v: Vec<(String, bool)> = rd
                    .filter_map(Result::ok)
                    .filter_map(|e| {
                        let name = e.file_name().to_string_lossy().into_owned();
                        let is_dir = e.file_type().ok()?.is_dir();
                        let shown = is_dir
                            || self.extensions.is_empty()
                            || Path::new(&name).extension().is_some_and(|x| {
                                let x = x.to_string_lossy().to_ascii_lowercase();
                                self.extensions.contains(&x)
                            });
                        (shown && !name.starts_with('.')).then_some((name, is_dir))
                    })
                    .collect();
                v.sort_by(|a, b| b.1.cmp(&a.1).then_with(|| a.0.cmp(&b.0)));
                self.entries = v;
            }
            Err(e) => self.error = Some(format!("cannot list {}: {e}", self.dir.display())),
        }
    }

    /// The path the field names (relative names are in the listed folder).
    pub fn chosen(&self) -> Option<PathBuf> {
        let t = self.path.trim();
        if t.is_empty() {
            return None;
        }
        let p = PathBuf::from(t);
        Some(if p.is_absolute() { p } else { self.dir.join(p) })
    }

    fn enter(&mut self, dir: PathBuf) {
        self.dir = dir;
        if !self.save {
            self.path.clear();
        }
        self.list();
    }
}

/// What the window asked for this frame.
enum Answer {
    None,
    Accept(PathBuf),
    Cancel,
}

impl StudioApp {
    /// Opens the in-app dialog for `purpose` (the native one could not be shown: `reason`).
    pub(crate) fn open_in_app_dialog(&mut self, purpose: DialogPurpose, reason: String) {
        let (title, save, name, exts) = self.dialog_spec(&purpose);
        let dir = self
            .files
            .last_dir
            .clone()
            .or_else(|| {
                self.files
                    .scene_path
                    .as_deref()
                    .and_then(Path::parent)
                    .map(Path::to_path_buf)
            })
            .or_else(|| std::env::current_dir().ok())
            .unwrap_or_else(|| PathBuf::from("."));
        self.fail(format!(
            "{title}: {reason}; using the studio's own file dialog"
        ));
        self.files.in_app = Some(InAppDialog::new(
            purpose, &title, reason, save, dir, &name, exts,
        ));
    }

    /// The in-app dialog, if one is open.
    pub fn in_app_dialog(&self) -> Option<&InAppDialog> {
        self.files.in_app.as_ref()
    }

    pub(crate) fn in_app_dialog_ui(&mut self, ctx: &egui::Context) {
        let Some(mut d) = self.files.in_app.take() else {
            return;
        };
        let mut answer = Answer::None;
        let mut open = true;
        egui::Window::new(d.title.clone())
            .id(egui::Id::unique("in-app file dialog"))
            .open(&mut open)
            .collapsible(false)
            .default_size([520.0, 420.0])
            .show(ctx, |ui| {
                ui.label(RichText::new(&d.reason).weak());
                ui.horizontal(|ui| {
                    ui.label("folder");
                    ui.monospace(d.dir.display().to_string());
                });
                ui.horizontal(|ui| {
                    if ui.button("Up").clicked()
                        && let Some(parent) = d.dir.parent().map(Path::to_path_buf)
                    {
                        d.enter(parent);
                    }
                    if let Some(home) = std::env::var_os("HOME").map(PathBuf::from)
                        && ui.button("home").clicked()
                    {
                        d.enter(home);
                    }
                });
                let mut go: Option<PathBuf> = None;
                egui::ScrollArea::vertical()
                    .max_height(240.0)
                    .auto_shrink([false, true])
                    .show(ui, |ui| {
                        for (name, is_dir) in d.entries.clone() {
                            let label = if is_dir {
                                format!("{name}/")
                            } else {
                                name.clone()
                            };
                            let r = ui.selectable_label(d.path == name, label);
                            if r.double_clicked() && !is_dir {
                                answer = Answer::Accept(d.dir.join(&name));
                            } else if r.clicked() {
                                if is_dir {
                                    go = Some(d.dir.join(&name));
                                } else {
                                    d.path = name.clone();
                                }
                            }
                        }
                        if d.entries.is_empty() {
                            ui.label(RichText::new("(no matching files)").weak());
                        }
                    });
                if let Some(dir) = go {
                    d.enter(dir);
                }
                ui.horizontal(|ui| {
                    let label = ui.label("path");
                    let r = ui
                        .add(egui::TextEdit::singleline(&mut d.path).desired_width(380.0))
                        .labelled_by(label.id);
                    // The typing goes into the path, not to the single-key shortcuts.
                    if !d.focused {
                        r.request_focus();
                        d.focused = true;
                    }
                    if r.lost_focus() && ui.input(|i| i.key_pressed(egui::Key::Enter)) {
                        match d.chosen() {
                            Some(p) => answer = Answer::Accept(p),
                            None => d.error = Some("type a file name".to_owned()),
                        }
                    }
                });
                if let Some(e) = &d.error {
                    ui.label(RichText::new(e).color(BAD_RED));
                }
                ui.horizontal(|ui| {
                    let ok = if d.save { "Save" } else { "Open" };
                    if ui.button(ok).clicked() {
                        match d.chosen() {
                            Some(p) => answer = Answer::Accept(p),
                            None => d.error = Some("type a file name".to_owned()),
                        }
                    }
                    if ui.button("Cancel").clicked() {
                        answer = Answer::Cancel;
                    }
                });
            });
        if !open {
            answer = Answer::Cancel;
        }
        match answer {
            Answer::None => self.files.in_app = Some(d),
            Answer::Cancel => self.note(format!("{}: cancelled", d.title)),
            Answer::Accept(p) => {
                if p.is_dir() {
                    d.enter(p);
                    self.files.in_app = Some(d);
                } else if !d.save && !p.is_file() {
                    d.error = Some(format!("{} is not a file", p.display()));
                    self.files.in_app = Some(d);
                } else if d.save
                    && p.parent()
                        .is_some_and(|dir| !dir.as_os_str().is_empty() && !dir.is_dir())
                {
                    d.error = Some(format!("the folder of {} does not exist", p.display()));
                    self.files.in_app = Some(d);
                } else {
                    self.files.last_dir = p.parent().map(Path::to_path_buf);
                    self.dialog_answer(d.purpose, Some(p));
                }
            }
        }
    }
}
