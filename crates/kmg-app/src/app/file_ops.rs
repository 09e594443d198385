//! Open, save, file dialogs and exports.

use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, mpsc};

use kmg_core::{Format, scene_file};

use super::*;

/// A native dialog that answers faster than this was not shown.
const NOT_SHOWN: Duration = Duration::from_millis(150);

/// What the dialog thread sends back.
pub(crate) enum DialogReply {
    /// The native dialog's answer.
    Answer(Option<PathBuf>),
    /// No native dialog could be shown.
    NotShown,
}
use crate::session::worker::ExportKind;

/// Files and dialogs: the scene's path, the recent and bundled scenes, the file dialog being
/// shown (native or the studio's own), the export options, the windows of the File and Help
/// menus, the questions asked before an action, and the window title.
pub struct FilesState {
    pub(crate) dialogs: Arc<dyn FileDialogs>,
    pub(crate) dialog: Option<(DialogPurpose, mpsc::Receiver<DialogReply>)>,
    pub(crate) in_app: Option<super::file_dialog::InAppDialog>,
    pub(crate) last_dir: Option<PathBuf>,
    /// The scene's file (`None`: untitled).
    pub(crate) scene_path: Option<PathBuf>,
    pub(crate) recent: Vec<PathBuf>,
    pub(crate) bundled: Vec<PathBuf>,
    /// A PNG of the viewport waiting for its screenshot.
    pub(crate) png: Option<(PathBuf, ShotSlot)>,
    pub(crate) file_menu_rect: egui::Rect,
    /// What Export mesh… writes.
    pub export: ExportOptions,
    pub(crate) show_export: bool,
    pub(crate) show_shortcuts: bool,
    /// An action waiting for the unsaved-changes question.
    pub(crate) confirm: Option<Action>,
    /// A question before a write (an unconverged mesh, a file to replace).
    pub(crate) question: Option<Question>,
    pub(crate) quit: bool,
    pub(crate) title: String,
}

impl FilesState {
    /// No scene file yet, queued dialogs (the app installs the native ones).
    pub fn new() -> Self {
        Self {
            dialogs: Arc::new(files::QueuedPaths::default()),
            dialog: None,
            in_app: None,
            last_dir: None,
            scene_path: None,
            recent: Vec::new(),
            bundled: files::bundled_scenes(),
            png: None,
            file_menu_rect: egui::Rect::NOTHING,
            export: ExportOptions::default(),
            show_export: false,
            show_shortcuts: false,
            confirm: None,
            question: None,
            quit: false,
            title: String::new(),
        }
    }

    /// `path` first among the recent scenes (once, at most [`RECENT_LIMIT`] kept).
    pub(crate) fn push_recent(&mut self, path: &Path) {
        let path = path.canonicalize().unwrap_or_else(|_| path.to_owned());
        self.recent.retain(|p| p != &path);
        self.recent.insert(0, path);
        self.recent.truncate(RECENT_LIMIT);
    }
}

impl Default for FilesState {
    fn default() -> Self {
        Self::new()
    }
}

impl StudioApp {
    /// Opens a scene file; a failure is shown as the File message and changes nothing.
    pub fn open_path(&mut self, path: &Path) {
        match scene_file::load(path) {
            Ok(file) => {
                let settings = Settings::from_file(&files::stem(path), file);
                match self.command(Command::Open(Box::new(settings)), false) {
                    Ok(()) => {
                        self.files.scene_path = Some(path.to_owned());
                        self.files.push_recent(path);
                        self.note(format!("opened {}", path.display()));
                    }
                    Err(e) => self.fail(format!("{}: {e}", path.display())),
                }
            }
            Err(e) => self.fail(format!("cannot open {}: {e}", path.display())),
        }
    }

    /// Saves the scene to `path`; returns whether it worked (a failure is the File message).
    pub fn save_to(&mut self, path: &Path) -> bool {
        if self.session.is_empty() {
            self.fail("the drawing is empty: draw a primitive before saving");
            return false;
        }
        match scene_file::save(path, &self.session.scene_file()) {
            Ok(()) => {
                self.session.mark_saved();
                self.files.scene_path = Some(path.to_owned());
                self.files.push_recent(path);
                self.note(format!("saved {}", path.display()));
                true
            }
            Err(e) => {
                self.fail(format!("cannot save: {e}"));
                false
            }
        }
    }

    /// The name files are proposed under: the scene file's stem, else the scene's name.
    pub(crate) fn file_stem(&self) -> String {
        match &self.files.scene_path {
            Some(p) => files::stem(p),
            None => files::stem(Path::new(&self.session.settings().example)),
        }
    }

    /// Title, whether it writes, the proposed file name and the filters of a dialog.
    pub(crate) fn dialog_spec(
        &self,
        purpose: &DialogPurpose,
    ) -> (String, bool, String, Vec<String>) {
        let name = self.file_stem();
        let format = self.files.export.format;
        let (title, save, file, exts): (&str, bool, String, Vec<String>) = match purpose {
            DialogPurpose::Open => ("Open scene", false, String::new(), vec!["ron".into()]),
            DialogPurpose::SaveAs(_) => (
                "Save scene as",
                true,
                format!("{name}.ron"),
                vec!["ron".into()],
            ),
            DialogPurpose::ExportMesh => (
                "Export mesh",
                true,
                format!("{name}.{}", format.extension()),
                Format::ALL
                    .iter()
                    .map(|f| f.extension().to_owned())
                    .collect(),
            ),
            DialogPurpose::ExportPng => (
                "Export picture (PNG)",
                true,
                format!("{name}.png"),
                vec!["png".into()],
            ),
            DialogPurpose::ExportSvg => (
                "Export picture (SVG)",
                true,
                format!("{name}.svg"),
                vec!["svg".into()],
            ),
            DialogPurpose::ImportOutline => (
                "Import outline (SVG, DXF)",
                false,
                String::new(),
                vec!["svg".into(), "dxf".into()],
            ),
        };
        (title.to_owned(), save, file, exts)
    }

    /// Asks for a file: the native dialog on a thread, or the in-app one when no native
    /// dialog can be shown.
    pub(crate) fn start_dialog(&mut self, purpose: DialogPurpose) {
        if self.files.dialog.is_some() || self.files.in_app.is_some() {
            return;
        }
        if let Some(reason) = self.files.dialogs.unavailable() {
            self.open_in_app_dialog(purpose, reason);
            return;
        }
        let dialogs = self.files.dialogs.clone();
        let ctx = self.ctx.clone();
        let (title, save, file, _) = self.dialog_spec(&purpose);
        let (tx, rx) = mpsc::channel();
        let kind = purpose.clone();
        let format = self.files.export.format;
        std::thread::spawn(move || {
            let t = std::time::Instant::now();
            let filters = match kind {
                DialogPurpose::Open | DialogPurpose::SaveAs(_) => vec![scene_filter()],
                DialogPurpose::ExportMesh => {
                    let mut filters = vec![format_filter(format)];
                    filters.extend(
                        Format::ALL
                            .iter()
                            .filter(|f| **f != format)
                            .map(|f| format_filter(*f)),
                    );
                    filters
                }
                DialogPurpose::ExportPng => vec![files::FileFilter::new("PNG", &["png"])],
                DialogPurpose::ExportSvg => vec![files::FileFilter::new("SVG", &["svg"])],
                DialogPurpose::ImportOutline => {
                    vec![files::FileFilter::new("Outlines", &["svg", "dxf"])]
                }
            };
            let answer = if save {
                dialogs.save(&title, &file, &filters)
            } else {
                dialogs.open(&title, &filters)
            };
            // No person cancels a dialog within 150 ms: none was shown.
            let not_shown = answer.is_none() && dialogs.native() && t.elapsed() < NOT_SHOWN;
            let _ = tx.send(if not_shown {
                DialogReply::NotShown
            } else {
                DialogReply::Answer(answer)
            });
            if let Some(ctx) = ctx {
                ctx.request_repaint();
            }
        });
        self.files.dialog = Some((purpose, rx));
    }

    pub(crate) fn poll_dialog(&mut self) {
        let Some((_, rx)) = &self.files.dialog else {
            return;
        };
        let reply = match rx.try_recv() {
            Ok(a) => a,
            Err(mpsc::TryRecvError::Empty) => return,
            Err(mpsc::TryRecvError::Disconnected) => DialogReply::Answer(None),
        };
        let Some((purpose, _)) = self.files.dialog.take() else {
            return;
        };
        match reply {
            DialogReply::NotShown => self.open_in_app_dialog(
                purpose,
                "the system's file dialog could not be shown (no XDG desktop portal answered)"
                    .to_owned(),
            ),
            DialogReply::Answer(answer) => self.dialog_answer(purpose, answer),
        }
    }

    /// Carries out what a dialog was for with its answer (`None`: cancelled).
    pub(crate) fn dialog_answer(&mut self, purpose: DialogPurpose, answer: Option<PathBuf>) {
        let Some(path) = answer else {
            return; // cancelled
        };
        let path = match &purpose {
            DialogPurpose::Open | DialogPurpose::ImportOutline => path,
            DialogPurpose::SaveAs(_) => files::with_default_extension(path, "ron"),
            DialogPurpose::ExportMesh => {
                files::with_default_extension(path, self.files.export.format.extension())
            }
            DialogPurpose::ExportSvg => files::with_default_extension(path, "svg"),
            DialogPurpose::ExportPng => files::with_default_extension(path, "png"),
        };
        let writes = !matches!(purpose, DialogPurpose::Open | DialogPurpose::ImportOutline);
        // The system's dialog asks before replacing a file itself; the others do not.
        if writes && path.exists() && !self.files.dialogs.native() {
            self.files.question = Some(Question::Replace(purpose, path));
            return;
        }
        self.write_answer(purpose, path);
    }

    /// Carries out a dialog's answer (asked about a file to replace already).
    pub(crate) fn write_answer(&mut self, purpose: DialogPurpose, path: PathBuf) {
        match purpose {
            DialogPurpose::Open => self.open_path(&path),
            DialogPurpose::ImportOutline => self.import_outline(&path),
            DialogPurpose::SaveAs(then) => {
                if self.save_to(&path)
                    && let Some(action) = then
                {
                    self.perform(*action);
                }
            }
            DialogPurpose::ExportMesh => {
                self.export_to(path, ExportKind::Mesh(self.files.export));
            }
            DialogPurpose::ExportSvg => {
                self.export_to(path, ExportKind::Svg);
            }
            DialogPurpose::ExportPng => match &self.ctx {
                Some(ctx) if self.has_gpu => {
                    let slot = Arc::new(Mutex::new(None));
                    let s2 = slot.clone();
                    let repaint = ctx.clone();
                    ctx.request_screenshot(move |image| {
                        if let Ok(mut s) = s2.lock() {
                            *s = Some(image);
                        }
                        repaint.request_repaint();
                    });
                    self.files.png = Some((path, slot));
                }
                _ => self.fail("PNG export needs the GPU renderer (the window's picture)"),
            },
        }
    }

    /// Hands an export to the mesher's worker; the outcome is reported by
    /// [`StudioApp::poll_exports`].
    pub(crate) fn export_to(&mut self, path: PathBuf, kind: ExportKind) {
        if !self.session.has_mesh() {
            self.fail(format!(
                "cannot write {}: there is no mesh yet",
                path.display()
            ));
            return;
        }
        match self.session.export(path.clone(), kind) {
            Ok(()) => self.note(format!("writing {}…", path.display())),
            Err(e) => self.fail(format!("cannot write {}: {e}", path.display())),
        }
    }

    /// Reports finished exports in the status line.
    pub(crate) fn poll_exports(&mut self) {
        for r in self.session.take_exports() {
            match r.result {
                Ok(written) => {
                    let names: Vec<String> =
                        written.iter().map(|p| p.display().to_string()).collect();
                    self.note(format!("exported {}", names.join(", ")));
                }
                Err(e) => self.fail(format!("export failed: {}: {e}", r.path.display())),
            }
        }
    }

    pub(crate) fn poll_png(&mut self, ctx: &egui::Context) {
        let Some((path, slot)) = &self.files.png else {
            return;
        };
        let Some(image) = slot.lock().ok().and_then(|mut s| s.take()) else {
            return;
        };
        let path = path.clone();
        self.files.png = None;
        let ppp = image.width() as f32 / ctx.content_rect().width().max(1.0);
        let region = image.region(&self.viewport.rect, Some(ppp));
        match crate::png_out::save_png(&path, &region) {
            Ok(()) => self.note(format!("wrote {}", path.display())),
            Err(e) => self.fail(format!("cannot write {}: {e}", path.display())),
        }
    }

    pub(crate) fn restore(&mut self, storage: &dyn eframe::Storage) {
        if let Some(r) = storage.get_string(KEY_RECENT) {
            self.files.recent = r
                .lines()
                .filter(|l| !l.is_empty())
                .map(PathBuf::from)
                .collect();
        }
        let Some(text) = storage.get_string(KEY_SCENE) else {
            return;
        };
        if let Ok(file) = scene_file::parse(&text) {
            let name = storage
                .get_string(KEY_NAME)
                .unwrap_or_else(|| "scene".to_owned());
            let _ = self.command(
                Command::Open(Box::new(Settings::from_file(&name, file))),
                false,
            );
            self.files.scene_path = storage
                .get_string(KEY_PATH)
                .filter(|p| !p.is_empty())
                .map(PathBuf::from);
        }
    }
}
