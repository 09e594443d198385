//! The studio's state and its frame loop: `logic()` steps the mesher within a per-frame time
//! budget, `ui()` draws the panels and the viewport.

use std::collections::VecDeque;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, mpsc};
use std::time::{Duration, Instant};

use egui::{Key, KeyboardShortcut, Modifiers, Pos2, Sense};
use kmg_core::{DVec2, Format, scene_file, write_mesh};

use crate::args::{AppConfig, Script, ScriptSteps};
use crate::draw::{FrameDraw, Layers, MeshLayer, pick_node, pick_triangle, zero_contour};
use crate::files::{
    self, ExportOptions, FileDialogs, NativeDialogs, export_mesh, format_filter, scene_filter,
};
use crate::render::{GpuCounters, GpuResources, ViewUniform, ViewportCallback};
use crate::session::{Command, Edit, Session, Settings};
use crate::view::View;

/// Every keyboard shortcut and mouse gesture, as Help ▸ Keyboard shortcuts lists them.
pub const SHORTCUTS: &[(&str, &str)] = &[
    ("Space", "play / pause"),
    ("S or Right arrow", "one step"),
    ("R", "reset to Step 0"),
    ("F", "fit the view to the domain"),
    ("Ctrl+Z", "undo (fixed points, parameters, typed functions)"),
    ("Ctrl+Shift+Z or Ctrl+Y", "redo"),
    ("Ctrl+O", "open scene…"),
    ("Ctrl+S", "save scene"),
    ("Ctrl+Shift+S", "save scene as…"),
    ("Ctrl+E", "export mesh…"),
    ("Ctrl+Q", "quit"),
    ("F1", "this list"),
    ("Delete", "remove the fixed point under the cursor"),
    (
        "drag a fixed point",
        "move it; the mesh follows (refused outside the domain)",
    ),
    ("double-click inside", "add a fixed point"),
    ("double-click outside", "fit the view"),
    ("right-click a fixed point", "remove it"),
    ("drag elsewhere", "pan"),
    ("wheel", "zoom about the cursor"),
];

/// Where a requested screenshot arrives.
type ShotSlot = Arc<Mutex<Option<Arc<egui::ColorImage>>>>;

/// Grab radius of a fixed point, in points.
const GRAB_RADIUS: f32 = 9.0;
/// Recent scenes kept.
const RECENT_LIMIT: usize = 8;
/// Storage keys of eframe persistence.
const KEY_RECENT: &str = "kmg.recent";
const KEY_SCENE: &str = "kmg.last_scene";
const KEY_NAME: &str = "kmg.last_scene_name";
const KEY_PATH: &str = "kmg.last_scene_path";

/// Height of the legend box, in points.
const LEGEND_HEIGHT: f32 = 104.0;

/// How the mesher advances between frames.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RunMode {
    /// Only explicit steps.
    Paused,
    /// Steps at the chosen speed.
    Playing,
    /// As many steps per frame as the budget allows, until the run is over.
    ToConvergence,
}

/// Something the panels or the keyboard asked for; handled in one place, [`StudioApp::act`].
#[derive(Clone, Debug, PartialEq)]
pub enum Action {
    /// An edit of the session.
    Session(Command),
    /// Do this many steps (spread over frames within the budget).
    Step(usize),
    /// Toggle Play/Pause.
    TogglePlay,
    /// Run to convergence.
    RunToConvergence,
    /// Fit the view to the domain.
    Fit,
    /// An edit of the session in the middle of a slider drag: one undo entry for the drag.
    Live(Command),
    /// Take back the last edit.
    Undo,
    /// Do the last undone edit again.
    Redo,
    /// File ▸ New from example (asks about unsaved changes first).
    New(String),
    /// File ▸ Open scene…: the dialog (asks about unsaved changes first).
    OpenScene,
    /// Open this scene file (a recent one, one of `assets/scenes/`); asks about unsaved changes.
    OpenPath(PathBuf),
    /// File ▸ Save scene (Save as… when the scene has no file yet).
    SaveScene,
    /// File ▸ Save scene as…
    SaveSceneAs,
    /// File ▸ Export mesh…: the options window.
    ShowExport,
    /// The export window's Export… button: the dialog, then the mesh written.
    ExportMesh,
    /// File ▸ Export picture ▸ PNG of the viewport.
    ExportPng,
    /// File ▸ Export picture ▸ SVG of the mesh.
    ExportSvg,
    /// File ▸ Quit (asks about unsaved changes first).
    Quit,
    /// Help ▸ Keyboard shortcuts.
    ShowShortcuts,
}

/// What an open file dialog is for.
#[derive(Clone, Debug, PartialEq)]
pub enum DialogPurpose {
    /// Open a scene.
    Open,
    /// Save the scene, then perform the action (the one that asked about unsaved changes).
    SaveAs(Option<Box<Action>>),
    /// Export the mesh with [`StudioApp::export`].
    ExportMesh,
    /// A PNG of the viewport.
    ExportPng,
    /// An SVG of the mesh.
    ExportSvg,
}

/// A fixed point being dragged.
#[derive(Clone, Debug, PartialEq)]
pub struct FixedDrag {
    /// Where it was when the drag began.
    pub origin: DVec2,
    /// Where it is now (the last accepted position).
    pub current: DVec2,
    /// Why the position under the pointer was refused, if it was.
    pub refused: Option<String>,
    /// The pointer, in world coordinates.
    pub pointer: DVec2,
}

/// What the pointer is over in the viewport.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Hover {
    /// A node (fixed points are the first nodes).
    Node {
        /// Its index.
        index: usize,
        /// Whether it is a fixed point.
        fixed: bool,
    },
    /// A triangle.
    Triangle {
        /// Its index.
        index: usize,
        /// Its quality.
        q: f64,
    },
}

/// Frame-time measurements.
#[derive(Clone, Debug, Default)]
pub struct FrameClock {
    last: Option<Instant>,
    recent: VecDeque<f64>,
    /// Every frame interval recorded since the last [`FrameClock::mark`], in seconds.
    pub recorded: Vec<f64>,
    work_start: Option<Instant>,
    /// The app's own time (logic + ui) of every frame since the last mark, in seconds.
    pub work: Vec<f64>,
}

impl FrameClock {
    fn tick(&mut self) {
        let now = Instant::now();
        if let Some(last) = self.last {
            let dt = (now - last).as_secs_f64();
            self.recent.push_back(dt);
            if self.recent.len() > 60 {
                self.recent.pop_front();
            }
            self.recorded.push(dt);
        }
        self.last = Some(now);
        self.work_start = Some(now);
    }
    fn end_work(&mut self) {
        if let Some(t) = self.work_start.take() {
            self.work.push(t.elapsed().as_secs_f64());
        }
    }
    /// Frames per second over the last 60 frames (0 before two frames).
    pub fn fps(&self) -> f64 {
        let sum: f64 = self.recent.iter().sum();
        if sum > 0.0 {
            self.recent.len() as f64 / sum
        } else {
            0.0
        }
    }
    /// Starts a new recording; returns the previous frame intervals and app times.
    pub fn mark(&mut self) -> (Vec<f64>, Vec<f64>) {
        (
            std::mem::take(&mut self.recorded),
            std::mem::take(&mut self.work),
        )
    }
}

/// Frame intervals and app times in words: frames, mean fps, the slowest frame, and the app's
/// own milliseconds per frame (logic + ui, without the rasterizer).
pub fn frame_summary((dts, work): &(Vec<f64>, Vec<f64>)) -> String {
    let sum: f64 = dts.iter().sum();
    let worst = dts.iter().copied().fold(0.0, f64::max);
    let mean = if sum > 0.0 {
        dts.len() as f64 / sum
    } else {
        0.0
    };
    let min = if worst > 0.0 { 1.0 / worst } else { 0.0 };
    let wsum: f64 = work.iter().sum();
    let wmean = if work.is_empty() {
        0.0
    } else {
        1e3 * wsum / work.len() as f64
    };
    let wmax = 1e3 * work.iter().copied().fold(0.0, f64::max);
    format!(
        "{} frames, mean {mean:.1} fps, slowest frame {min:.1} fps; app time per frame mean {wmean:.1} ms, max {wmax:.1} ms",
        dts.len()
    )
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum ScriptPhase {
    Stepping,
    Settling(u32),
    PanZoom(usize),
    WaitingForScreenshot,
    Done,
}

/// The outcome of a scripted start, read by `main` after the window closed.
#[derive(Clone, Debug, Default)]
pub struct ScriptOutcome {
    /// What went wrong, if anything (the process then exits non-zero).
    pub error: Option<String>,
    /// Lines to print (the report, the viewport rectangle of the screenshot).
    pub lines: Vec<String>,
    /// Whether the script reached its end.
    pub finished: bool,
}

struct ScriptRunner {
    script: Script,
    phase: ScriptPhase,
    shot: Arc<Mutex<Option<Arc<egui::ColorImage>>>>,
    outcome: Arc<Mutex<ScriptOutcome>>,
    uploads_before: u64,
}

/// The studio.
pub struct StudioApp {
    session: Session,
    view: View,
    needs_fit: bool,
    /// Which layers are shown.
    pub layers: Layers,
    run_mode: RunMode,
    /// Steps per second while playing.
    pub speed: f64,
    /// Play as fast as the frame budget allows.
    pub max_speed: bool,
    step_credit: f64,
    pending_steps: usize,
    /// Time the mesher may use per frame.
    pub budget: Duration,
    /// Levels for the Refine button.
    pub refine_levels: usize,
    layer: Arc<MeshLayer>,
    layer_ppp: f32,
    frame_draw: FrameDraw,
    counters: Arc<GpuCounters>,
    has_gpu: bool,
    hover: Option<Hover>,
    hover_key: Option<(Pos2, u64)>,
    clock: FrameClock,
    actions: Vec<Action>,
    /// Drafts of the restarting settings (applied when an edit is finished).
    pub(crate) draft_h0: f64,
    pub(crate) draft_seed: u64,
    script: Option<ScriptRunner>,
    viewport_rect: egui::Rect,
    drag: Option<FixedDrag>,
    dialogs: Arc<dyn FileDialogs>,
    dialog: Option<(DialogPurpose, mpsc::Receiver<Option<PathBuf>>)>,
    ctx: Option<egui::Context>,
    scene_path: Option<PathBuf>,
    recent: Vec<PathBuf>,
    message: Option<(String, bool)>,
    pub(crate) confirm: Option<Action>,
    /// What Export mesh… writes.
    pub export: ExportOptions,
    pub(crate) show_export: bool,
    pub(crate) show_shortcuts: bool,
    png: Option<(PathBuf, ShotSlot)>,
    quit: bool,
    title: String,
    /// The text of the typed distance function.
    pub(crate) d_text: String,
    /// The text of the typed size function.
    pub(crate) h_text: String,
    d_error: Option<String>,
    h_error: Option<String>,
    outline: (u64, Vec<[DVec2; 2]>),
    bundled: Vec<PathBuf>,
    pub(crate) file_menu_rect: egui::Rect,
}

impl StudioApp {
    /// Creates the app from eframe's creation context (installs the GPU pipelines when a wgpu
    /// renderer is there).
    pub fn new(cc: &eframe::CreationContext<'_>, config: AppConfig) -> Self {
        let has_gpu = if let Some(rs) = &cc.wgpu_render_state {
            GpuResources::install(rs);
            true
        } else {
            false
        };
        let restore = config.restore && config.script.is_none();
        let mut app = Self::headless(config);
        app.has_gpu = has_gpu;
        app.dialogs = Arc::new(NativeDialogs);
        if restore && let Some(storage) = cc.storage {
            app.restore(storage);
        }
        if let Some(s) = &app.script
            && !has_gpu
        {
            s.fail("no wgpu renderer: the window has no GPU adapter".to_owned());
        }
        app
    }

    /// The app without a GPU (what tests drive).
    pub fn headless(config: AppConfig) -> Self {
        let mut settings = Settings::for_example(&config.example)
            .or_else(|| Settings::for_example("hook"))
            .unwrap_or_else(|| {
                // Not reached (the hook is built in), but no panic if it were.
                let disc = kmg_core::Shape::Circle {
                    center: [0.0, 0.0],
                    radius: 1.0,
                };
                let bbox = kmg_core::BBox::new([-1.0, -1.0], [1.0, 1.0]);
                Settings::from_file("disc", kmg_core::SceneFile::new(disc, 0.1, bbox))
            });
        if let Some(h0) = config.h0 {
            settings.h0 = h0;
        }
        if let Some(seed) = config.seed {
            settings.seed = seed;
        }
        let session = Session::new(settings);
        let layers = Layers {
            medial_axis: config.medial_axis,
            ..Layers::default()
        };
        let mut app = Self {
            draft_h0: session.settings().h0,
            draft_seed: session.settings().seed,
            session,
            view: View::default(),
            needs_fit: true,
            layers,
            run_mode: RunMode::Paused,
            speed: 30.0,
            max_speed: false,
            step_credit: 0.0,
            pending_steps: 0,
            budget: Duration::from_millis(8),
            refine_levels: 1,
            layer: Arc::new(MeshLayer::default()),
            layer_ppp: 0.0,
            frame_draw: FrameDraw::default(),
            counters: Arc::new(GpuCounters::default()),
            has_gpu: false,
            hover: None,
            hover_key: None,
            clock: FrameClock::default(),
            actions: Vec::new(),
            script: None,
            viewport_rect: egui::Rect::NOTHING,
            drag: None,
            dialogs: Arc::new(files::QueuedPaths::default()),
            dialog: None,
            ctx: None,
            scene_path: None,
            recent: Vec::new(),
            message: None,
            confirm: None,
            export: ExportOptions::default(),
            show_export: false,
            show_shortcuts: false,
            png: None,
            quit: false,
            title: String::new(),
            d_text: String::new(),
            h_text: String::new(),
            d_error: None,
            h_error: None,
            outline: (u64::MAX, Vec::new()),
            bundled: files::bundled_scenes(),
            file_menu_rect: egui::Rect::NOTHING,
        };
        if let Some(path) = config.scene.clone() {
            app.open_path(&path);
        }
        if let Some(script) = config.script {
            match script.steps {
                ScriptSteps::None => {}
                ScriptSteps::Count(n) => app.pending_steps = n,
                ScriptSteps::ToEnd => app.run_mode = RunMode::ToConvergence,
            }
            app.script = Some(ScriptRunner {
                script,
                phase: ScriptPhase::Stepping,
                shot: Arc::new(Mutex::new(None)),
                outcome: Arc::new(Mutex::new(ScriptOutcome::default())),
                uploads_before: 0,
            });
        }
        app
    }

    /// The outcome of the scripted start, shared with `main`.
    pub fn script_outcome(&self) -> Option<Arc<Mutex<ScriptOutcome>>> {
        self.script.as_ref().map(|s| s.outcome.clone())
    }

    /// The session (settings, mesher, history).
    pub fn session(&self) -> &Session {
        &self.session
    }
    /// The camera.
    pub fn view(&self) -> &View {
        &self.view
    }
    /// The run mode.
    pub fn run_mode(&self) -> RunMode {
        self.run_mode
    }
    /// What the last frame drew.
    pub fn frame_draw(&self) -> FrameDraw {
        self.frame_draw
    }
    /// The buffers the viewport shows.
    pub fn mesh_layer(&self) -> &MeshLayer {
        &self.layer
    }
    /// What the pointer is over.
    pub fn hover(&self) -> Option<Hover> {
        self.hover
    }
    /// Measured frames per second.
    pub fn fps(&self) -> f64 {
        self.clock.fps()
    }
    /// GPU upload and frame counters.
    pub fn gpu_counters(&self) -> &GpuCounters {
        &self.counters
    }
    /// Whether a wgpu renderer draws the viewport.
    pub fn has_gpu(&self) -> bool {
        self.has_gpu
    }
    /// Steps still queued by Step / Step ×10.
    pub fn pending_steps(&self) -> usize {
        self.pending_steps
    }

    /// Queues an action (it is handled at the end of the frame).
    pub fn push(&mut self, action: Action) {
        self.actions.push(action);
    }

    /// Handles one action now: the only place where panels and keys change the state.
    pub fn act(&mut self, action: Action) {
        match action {
            Action::Session(command) => self.command(command, false),
            Action::Live(command) => self.command(command, true),
            Action::Step(n) => {
                self.run_mode = RunMode::Paused;
                self.pending_steps = self.pending_steps.saturating_add(n);
            }
            Action::TogglePlay => {
                self.run_mode = if self.run_mode == RunMode::Paused {
                    RunMode::Playing
                } else {
                    RunMode::Paused
                };
                self.step_credit = 0.0;
            }
            Action::RunToConvergence => self.run_mode = RunMode::ToConvergence,
            Action::Fit => self.needs_fit = true,
            Action::Undo => {
                let restarts = self.session.restarts();
                match self.session.undo() {
                    Some(label) => self.note(format!("undid {label}")),
                    None if self.session.undo_label().is_none() => self.note("nothing to undo"),
                    None => {}
                }
                self.after_history(restarts);
            }
            Action::Redo => {
                let restarts = self.session.restarts();
                match self.session.redo() {
                    Some(label) => self.note(format!("redid {label}")),
                    None => self.note("nothing to redo"),
                }
                self.after_history(restarts);
            }
            Action::New(_) | Action::OpenScene | Action::OpenPath(_) | Action::Quit
                if self.session.dirty() =>
            {
                self.confirm = Some(action);
            }
            other => self.perform(other),
        }
    }

    /// Carries out a File action without asking about unsaved changes.
    fn perform(&mut self, action: Action) {
        match action {
            Action::New(name) => {
                self.command(Command::SetExample(name), false);
                self.scene_path = None;
            }
            Action::OpenScene => self.start_dialog(DialogPurpose::Open),
            Action::OpenPath(path) => self.open_path(&path),
            Action::SaveScene => match self.scene_path.clone() {
                Some(path) => {
                    self.save_to(&path);
                }
                None => self.start_dialog(DialogPurpose::SaveAs(None)),
            },
            Action::SaveSceneAs => self.start_dialog(DialogPurpose::SaveAs(None)),
            Action::ShowExport => self.show_export = true,
            Action::ExportMesh => self.start_dialog(DialogPurpose::ExportMesh),
            Action::ExportPng => self.start_dialog(DialogPurpose::ExportPng),
            Action::ExportSvg => self.start_dialog(DialogPurpose::ExportSvg),
            Action::Quit => {
                self.quit = true;
                if let Some(ctx) = &self.ctx {
                    ctx.send_viewport_cmd(egui::ViewportCommand::Close);
                }
            }
            Action::ShowShortcuts => self.show_shortcuts = true,
            other => self.act(other),
        }
    }

    /// Applies a session command; `coalesce` merges it with the last undo entry of its kind.
    fn command(&mut self, command: Command, coalesce: bool) {
        let restarts = command.restarts();
        let fresh = matches!(command, Command::SetExample(_) | Command::Open(_));
        let which = match command {
            Command::SetDistance(_) => Some(true),
            Command::SetSizeExpr(_) => Some(false),
            _ => None,
        };
        let result = if coalesce {
            self.session.apply_coalesced(command)
        } else {
            self.session.apply(command)
        };
        match which {
            Some(true) => self.d_error = result.as_ref().err().cloned(),
            Some(false) => self.h_error = result.as_ref().err().cloned(),
            None => {
                // A refused edit is shown in the left panel (Session::error).
            }
        }
        if restarts && result.is_ok() {
            self.pending_steps = 0;
            self.run_mode = RunMode::Paused;
        }
        if fresh && result.is_ok() {
            self.needs_fit = true;
            self.sync_texts();
        }
        self.draft_h0 = self.session.settings().h0;
        self.draft_seed = self.session.settings().seed;
    }

    fn after_history(&mut self, restarts: u64) {
        if self.session.restarts() != restarts {
            self.pending_steps = 0;
            self.run_mode = RunMode::Paused;
        }
        self.sync_texts();
        self.draft_h0 = self.session.settings().h0;
        self.draft_seed = self.session.settings().seed;
    }

    fn sync_texts(&mut self) {
        let s = self.session.settings();
        self.d_text = s
            .distance
            .as_ref()
            .map(|e| e.text().to_owned())
            .unwrap_or_default();
        self.h_text = s
            .size_expr
            .as_ref()
            .map(|e| e.text().to_owned())
            .unwrap_or_default();
        self.d_error = None;
        self.h_error = None;
    }

    /// The scene files of `assets/scenes/` that New from example offers.
    pub fn bundled_scenes(&self) -> &[PathBuf] {
        &self.bundled
    }

    /// The unsaved-changes question answered Save: save, then carry on.
    pub(crate) fn save_then(&mut self, action: Action) {
        match self.scene_path.clone() {
            Some(path) => {
                if self.save_to(&path) {
                    self.perform(action);
                }
            }
            None => self.start_dialog(DialogPurpose::SaveAs(Some(Box::new(action)))),
        }
    }

    /// The unsaved-changes question answered Discard: carry on.
    pub(crate) fn discard_then(&mut self, action: Action) {
        self.perform(action);
    }

    fn note(&mut self, text: impl Into<String>) {
        self.message = Some((text.into(), false));
    }
    fn fail(&mut self, text: impl Into<String>) {
        self.message = Some((text.into(), true));
    }

    /// The last File message: its text and whether it is an error.
    pub fn message(&self) -> Option<(&str, bool)> {
        self.message.as_ref().map(|(t, e)| (t.as_str(), *e))
    }
    /// The scene file being edited, once opened or saved.
    pub fn scene_path(&self) -> Option<&Path> {
        self.scene_path.as_deref()
    }
    /// Recent scene files, newest first.
    pub fn recent(&self) -> &[PathBuf] {
        &self.recent
    }
    /// The action waiting for an answer about unsaved changes.
    pub fn confirming(&self) -> Option<&Action> {
        self.confirm.as_ref()
    }
    /// The fixed point being dragged.
    pub fn fixed_drag(&self) -> Option<&FixedDrag> {
        self.drag.as_ref()
    }
    /// Whether a file dialog is open (or its answer not yet handled).
    pub fn dialog_pending(&self) -> bool {
        self.dialog.is_some()
    }
    /// The error under the d(x, y) field.
    pub fn distance_error(&self) -> Option<&str> {
        self.d_error.as_deref()
    }
    /// The error under the h(x, y) field.
    pub fn size_error(&self) -> Option<&str> {
        self.h_error.as_deref()
    }
    /// Hands in the file dialogs (tests use [`files::QueuedPaths`]).
    pub fn set_dialogs(&mut self, dialogs: Arc<dyn FileDialogs>) {
        self.dialogs = dialogs;
    }
    /// Whether Quit was chosen (and confirmed).
    pub fn quitting(&self) -> bool {
        self.quit
    }

    fn push_recent(&mut self, path: &Path) {
        let path = path.canonicalize().unwrap_or_else(|_| path.to_owned());
        self.recent.retain(|p| p != &path);
        self.recent.insert(0, path);
        self.recent.truncate(RECENT_LIMIT);
    }

    /// Opens a scene file; a failure is shown as the File message and changes nothing.
    pub fn open_path(&mut self, path: &Path) {
        match scene_file::load(path) {
            Ok(file) => {
                let settings = Settings::from_file(&files::stem(path), file);
                self.command(Command::Open(Box::new(settings)), false);
                if self.session.error().is_none() {
                    self.scene_path = Some(path.to_owned());
                    self.push_recent(path);
                    self.note(format!("opened {}", path.display()));
                } else {
                    let e = self.session.error().unwrap_or_default().to_owned();
                    self.fail(format!("{}: {e}", path.display()));
                }
            }
            Err(e) => self.fail(format!("cannot open {}: {e}", path.display())),
        }
    }

    /// Saves the scene to `path`; returns whether it worked (a failure is the File message).
    pub fn save_to(&mut self, path: &Path) -> bool {
        match scene_file::save(path, &self.session.scene_file()) {
            Ok(()) => {
                self.session.mark_saved();
                self.scene_path = Some(path.to_owned());
                self.push_recent(path);
                self.note(format!("saved {}", path.display()));
                true
            }
            Err(e) => {
                self.fail(format!("cannot save: {e}"));
                false
            }
        }
    }

    fn start_dialog(&mut self, purpose: DialogPurpose) {
        if self.dialog.is_some() {
            return;
        }
        let dialogs = self.dialogs.clone();
        let ctx = self.ctx.clone();
        let name = files::stem(Path::new(&self.session.settings().example));
        let (tx, rx) = mpsc::channel();
        let kind = purpose.clone();
        let format = self.export.format;
        std::thread::spawn(move || {
            let answer = match kind {
                DialogPurpose::Open => dialogs.open("Open scene", &[scene_filter()]),
                DialogPurpose::SaveAs(_) => {
                    dialogs.save("Save scene as", &format!("{name}.ron"), &[scene_filter()])
                }
                DialogPurpose::ExportMesh => {
                    let mut filters = vec![format_filter(format)];
                    filters.extend(
                        Format::ALL
                            .iter()
                            .filter(|f| **f != format)
                            .map(|f| format_filter(*f)),
                    );
                    dialogs.save(
                        "Export mesh",
                        &format!("{name}.{}", format.extension()),
                        &filters,
                    )
                }
                DialogPurpose::ExportPng => dialogs.save(
                    "Export picture (PNG)",
                    &format!("{name}.png"),
                    &[files::FileFilter::new("PNG", &["png"])],
                ),
                DialogPurpose::ExportSvg => dialogs.save(
                    "Export picture (SVG)",
                    &format!("{name}.svg"),
                    &[files::FileFilter::new("SVG", &["svg"])],
                ),
            };
            let _ = tx.send(answer);
            if let Some(ctx) = ctx {
                ctx.request_repaint();
            }
        });
        self.dialog = Some((purpose, rx));
    }

    fn poll_dialog(&mut self) {
        let Some((_, rx)) = &self.dialog else {
            return;
        };
        let answer = match rx.try_recv() {
            Ok(a) => a,
            Err(mpsc::TryRecvError::Empty) => return,
            Err(mpsc::TryRecvError::Disconnected) => None,
        };
        let Some((purpose, _)) = self.dialog.take() else {
            return;
        };
        let Some(path) = answer else {
            return; // cancelled
        };
        match purpose {
            DialogPurpose::Open => self.open_path(&path),
            DialogPurpose::SaveAs(then) => {
                let path = files::with_default_extension(path, "ron");
                if self.save_to(&path)
                    && let Some(action) = then
                {
                    self.perform(*action);
                }
            }
            DialogPurpose::ExportMesh => {
                let path = files::with_default_extension(path, self.export.format.extension());
                let result = match self.session.mesher() {
                    Some(m) => export_mesh(m, &path, &self.export),
                    None => Err("no mesh to export".to_owned()),
                };
                match result {
                    Ok(written) => {
                        let names: Vec<String> =
                            written.iter().map(|p| p.display().to_string()).collect();
                        self.note(format!("exported {}", names.join(", ")));
                    }
                    Err(e) => self.fail(format!("export failed: {e}")),
                }
            }
            DialogPurpose::ExportSvg => {
                let path = files::with_default_extension(path, "svg");
                let result = match self.session.mesher() {
                    Some(m) => m
                        .mesh()
                        .map_err(|e| format!("no mesh yet: {e}"))
                        .and_then(|mesh| {
                            write_mesh(&path, &mesh, Format::Svg).map_err(|e| e.to_string())
                        }),
                    None => Err("no mesh".to_owned()),
                };
                match result {
                    Ok(_) => self.note(format!("wrote {}", path.display())),
                    Err(e) => self.fail(format!("SVG export failed: {e}")),
                }
            }
            DialogPurpose::ExportPng => {
                let path = files::with_default_extension(path, "png");
                match &self.ctx {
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
                        self.png = Some((path, slot));
                    }
                    _ => self.fail("PNG export needs the GPU renderer (the window's picture)"),
                }
            }
        }
    }

    fn poll_png(&mut self, ctx: &egui::Context) {
        let Some((path, slot)) = &self.png else {
            return;
        };
        let Some(image) = slot.lock().ok().and_then(|mut s| s.take()) else {
            return;
        };
        let path = path.clone();
        self.png = None;
        let ppp = image.width() as f32 / ctx.content_rect().width().max(1.0);
        let region = image.region(&self.viewport_rect, Some(ppp));
        match save_png(&path, &region) {
            Ok(()) => self.note(format!("wrote {}", path.display())),
            Err(e) => self.fail(format!("cannot write {}: {e}", path.display())),
        }
    }

    fn restore(&mut self, storage: &dyn eframe::Storage) {
        if let Some(r) = storage.get_string(KEY_RECENT) {
            self.recent = r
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
            self.command(
                Command::Open(Box::new(Settings::from_file(&name, file))),
                false,
            );
            self.scene_path = storage
                .get_string(KEY_PATH)
                .filter(|p| !p.is_empty())
                .map(PathBuf::from);
        }
    }

    fn flush_actions(&mut self) {
        for a in std::mem::take(&mut self.actions) {
            self.act(a);
        }
    }

    fn shortcuts(&mut self, ctx: &egui::Context) {
        let sc = |m: Modifiers, k: Key| KeyboardShortcut::new(m, k);
        let shift_cmd = Modifiers::COMMAND | Modifiers::SHIFT;
        let typing = ctx.egui_wants_keyboard_input();
        let mut actions = Vec::new();
        ctx.input_mut(|i| {
            // The longer shortcuts first: Ctrl+Z would also match Ctrl+Shift+Z.
            if i.consume_shortcut(&sc(shift_cmd, Key::S)) {
                actions.push(Action::SaveSceneAs);
            }
            if i.consume_shortcut(&sc(Modifiers::COMMAND, Key::S)) {
                actions.push(Action::SaveScene);
            }
            if i.consume_shortcut(&sc(Modifiers::COMMAND, Key::O)) {
                actions.push(Action::OpenScene);
            }
            if i.consume_shortcut(&sc(Modifiers::COMMAND, Key::E)) {
                actions.push(Action::ShowExport);
            }
            if i.consume_shortcut(&sc(Modifiers::COMMAND, Key::Q)) {
                actions.push(Action::Quit);
            }
            if typing {
                return; // Ctrl+Z in a text field is the field's own undo.
            }
            if i.consume_shortcut(&sc(shift_cmd, Key::Z))
                || i.consume_shortcut(&sc(Modifiers::COMMAND, Key::Y))
            {
                actions.push(Action::Redo);
            }
            if i.consume_shortcut(&sc(Modifiers::COMMAND, Key::Z)) {
                actions.push(Action::Undo);
            }
            if i.modifiers.command || i.modifiers.alt {
                return;
            }
            if i.key_pressed(Key::Space) {
                actions.push(Action::TogglePlay);
            }
            if i.key_pressed(Key::S) || i.key_pressed(Key::ArrowRight) {
                actions.push(Action::Step(1));
            }
            if i.key_pressed(Key::R) {
                actions.push(Action::Session(Command::Reset));
            }
            if i.key_pressed(Key::F) {
                actions.push(Action::Fit);
            }
            if i.key_pressed(Key::F1) {
                actions.push(Action::ShowShortcuts);
            }
        });
        if !typing
            && ctx.input(|i| i.key_pressed(Key::Delete) || i.key_pressed(Key::Backspace))
            && let Some(Hover::Node { index, fixed: true }) = self.hover
            && let Some(p) = self
                .session
                .mesher()
                .and_then(|m| m.points().get(index).copied())
        {
            actions.push(Action::Session(Command::RemoveFixed(p)));
        }
        for a in actions {
            self.act(a);
        }
    }

    /// Advances the mesher within the frame budget.
    fn advance(&mut self, dt: f64) {
        let wanted = match self.run_mode {
            // While a fixed point is dragged the mesh keeps smoothing, even when paused.
            RunMode::Paused if self.drag.is_some() => {
                self.step_credit = (self.step_credit + dt * self.speed.max(30.0)).min(1000.0);
                (self.step_credit.floor() as usize).max(self.pending_steps)
            }
            RunMode::Paused => self.pending_steps,
            RunMode::Playing if self.max_speed => usize::MAX,
            RunMode::Playing => {
                self.step_credit = (self.step_credit + dt * self.speed).min(1000.0);
                self.step_credit.floor() as usize
            }
            RunMode::ToConvergence => usize::MAX,
        };
        if wanted > 0 && !self.session.finished() {
            let done = self.session.step(wanted, self.budget);
            match self.run_mode {
                RunMode::Paused if self.drag.is_some() => {
                    self.step_credit = (self.step_credit - done as f64).max(0.0);
                    self.pending_steps -= done.min(self.pending_steps);
                }
                RunMode::Paused => self.pending_steps -= done.min(self.pending_steps),
                RunMode::Playing if !self.max_speed => self.step_credit -= done as f64,
                _ => {}
            }
        }
        if self.session.finished() {
            self.pending_steps = 0;
            self.run_mode = RunMode::Paused;
        }
    }

    /// Whether the mesher is still to be stepped.
    pub fn busy(&self) -> bool {
        !self.session.finished()
            && (self.pending_steps > 0 || self.run_mode != RunMode::Paused || self.drag.is_some())
    }

    fn script_logic(&mut self, ctx: &egui::Context) {
        let busy = self.busy();
        let uploads = self
            .counters
            .uploads
            .load(std::sync::atomic::Ordering::Relaxed);
        let nodes = self.session.mesher().map_or(0, |m| m.points().len());
        let Some(run) = &mut self.script else {
            return;
        };
        ctx.request_repaint();
        match run.phase {
            ScriptPhase::Stepping => {
                if let Some(e) = self.session.error() {
                    run.fail(format!("the mesher failed: {e}"));
                    run.phase = ScriptPhase::Done;
                } else if !busy {
                    if run.script.refine > 0 {
                        let levels = run.script.refine;
                        let t = Instant::now();
                        match self.session.apply(Command::Refine(levels)) {
                            Ok(()) => run.line(format!(
                                "refined {levels}x in {:.0} ms: {} triangles",
                                t.elapsed().as_secs_f64() * 1e3,
                                self.session.qualities().len()
                            )),
                            Err(e) => run.fail(format!("refinement failed: {e}")),
                        }
                    }
                    let summary = frame_summary(&self.clock.mark());
                    run.line(format!(
                        "smoothing: {} iterations, {nodes} nodes, {:.2} ms per step, {summary}",
                        self.session.iteration(),
                        self.session.step_ms()
                    ));
                    run.phase = ScriptPhase::Settling(3);
                    self.needs_fit = true;
                }
            }
            ScriptPhase::Settling(n) => {
                if n > 0 {
                    run.phase = ScriptPhase::Settling(n - 1);
                } else if run.script.pan_zoom_frames > 0 {
                    run.uploads_before = uploads;
                    self.clock.mark();
                    run.phase = ScriptPhase::PanZoom(0);
                } else {
                    run.phase = ScriptPhase::WaitingForScreenshot;
                    run.request_shot(ctx);
                }
            }
            ScriptPhase::PanZoom(i) => {
                let total = run.script.pan_zoom_frames;
                if i < total {
                    // Zoom in for the first half and out for the second, panning all along.
                    let factor = if i < total / 2 { 1.03 } else { 1.0 / 1.03 };
                    let anchor = self.view.rect.center() + egui::vec2(40.0, -25.0);
                    self.view.zoom_about(anchor, factor);
                    self.view.pan(egui::vec2(2.0, 1.0));
                    run.phase = ScriptPhase::PanZoom(i + 1);
                } else {
                    let summary = frame_summary(&self.clock.mark());
                    let tris = self.layer.triangles.len() / 3;
                    run.line(format!(
                        "pan/zoom: {tris} triangles, {summary}, GPU mesh uploads during pan/zoom: \
                         {}",
                        uploads - run.uploads_before
                    ));
                    run.phase = ScriptPhase::WaitingForScreenshot;
                    run.request_shot(ctx);
                }
            }
            ScriptPhase::WaitingForScreenshot => {
                if run.script.screenshot.is_none() {
                    run.phase = ScriptPhase::Done;
                } else if let Some(image) = run.shot.lock().ok().and_then(|mut s| s.take()) {
                    if let Some(path) = run.script.screenshot.clone() {
                        match save_png(&path, &image) {
                            Ok(()) => run.line(format!("screenshot: {}", path.display())),
                            Err(e) => run.fail(format!("cannot save {}: {e}", path.display())),
                        }
                    }
                    let ppp = image.width() as f32 / ctx.content_rect().width().max(1.0);
                    let r = self.viewport_rect;
                    run.line(format!(
                        "viewport_px={},{},{},{}",
                        (r.min.x * ppp).round(),
                        (r.min.y * ppp).round(),
                        (r.max.x * ppp).round(),
                        (r.max.y * ppp).round()
                    ));
                    run.phase = ScriptPhase::Done;
                }
            }
            ScriptPhase::Done => return,
        }
        if run.phase == ScriptPhase::Done {
            if let Ok(mut o) = run.outcome.lock() {
                o.finished = true;
                if run.script.report {
                    o.lines.push(format!(
                        "gpu: {} mesh uploads, {} frames painted",
                        uploads,
                        self.counters
                            .frames
                            .load(std::sync::atomic::Ordering::Relaxed)
                    ));
                }
            }
            ctx.send_viewport_cmd(egui::ViewportCommand::Close);
        }
    }
}

impl ScriptRunner {
    fn line(&self, s: String) {
        if let Ok(mut o) = self.outcome.lock() {
            o.lines.push(s);
        }
    }
    fn fail(&self, e: String) {
        if let Ok(mut o) = self.outcome.lock() {
            o.error.get_or_insert(e);
        }
    }
    fn request_shot(&self, ctx: &egui::Context) {
        if self.script.screenshot.is_some() {
            let slot = self.shot.clone();
            let repaint = ctx.clone();
            ctx.request_screenshot(move |image| {
                if let Ok(mut s) = slot.lock() {
                    *s = Some(image);
                }
                repaint.request_repaint();
            });
        }
    }
}

/// Writes `image` as an RGBA PNG, through a temporary file in the same folder and a rename.
pub fn save_png(path: &Path, image: &egui::ColorImage) -> Result<(), String> {
    let [w, h] = image.size;
    let mut bytes = Vec::with_capacity(w * h * 4);
    for c in &image.pixels {
        bytes.extend_from_slice(&c.to_srgba_unmultiplied());
    }
    let tmp: PathBuf = {
        let mut name = path.file_name().unwrap_or_default().to_os_string();
        name.push(".tmp");
        path.with_file_name(name)
    };
    let write = || -> Result<(), String> {
        let file = std::fs::File::create(&tmp).map_err(|e| e.to_string())?;
        let mut enc = png::Encoder::new(std::io::BufWriter::new(file), w as u32, h as u32);
        enc.set_color(png::ColorType::Rgba);
        enc.set_depth(png::BitDepth::Eight);
        let mut writer = enc.write_header().map_err(|e| e.to_string())?;
        writer.write_image_data(&bytes).map_err(|e| e.to_string())?;
        writer.finish().map_err(|e| e.to_string())?;
        std::fs::rename(&tmp, path).map_err(|e| e.to_string())
    };
    let r = write();
    if r.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    r
}

impl eframe::App for StudioApp {
    fn logic(&mut self, ctx: &egui::Context, _frame: &mut eframe::Frame) {
        self.clock.tick();
        if self.ctx.is_none() {
            self.ctx = Some(ctx.clone());
        }
        self.shortcuts(ctx);
        self.poll_dialog();
        self.poll_png(ctx);
        if self.script.is_none()
            && !self.quit
            && self.session.dirty()
            && ctx.input(|i| i.viewport().close_requested())
        {
            ctx.send_viewport_cmd(egui::ViewportCommand::CancelClose);
            self.confirm = Some(Action::Quit);
        }
        let title = format!(
            "KMG Studio — {}{}",
            self.scene_path.as_deref().map_or_else(
                || self.session.settings().example.clone(),
                |p| p.display().to_string()
            ),
            if self.session.dirty() { " •" } else { "" }
        );
        if title != self.title {
            ctx.send_viewport_cmd(egui::ViewportCommand::Title(title.clone()));
            self.title = title;
        }
        if self.dialog.is_some() || self.png.is_some() {
            ctx.request_repaint_after(Duration::from_millis(50));
        }
        let dt = f64::from(ctx.input(|i| i.stable_dt)).clamp(0.0, 0.1);
        self.advance(dt);
        self.script_logic(ctx);
        if self.busy() {
            ctx.request_repaint();
        }
    }

    fn save(&mut self, storage: &mut dyn eframe::Storage) {
        let recent: Vec<String> = self
            .recent
            .iter()
            .map(|p| p.display().to_string())
            .collect();
        storage.set_string(KEY_RECENT, recent.join("\n"));
        storage.set_string(KEY_SCENE, self.session.scene_file().to_ron());
        storage.set_string(KEY_NAME, self.session.settings().example.clone());
        storage.set_string(
            KEY_PATH,
            self.scene_path
                .as_deref()
                .map(|p| p.display().to_string())
                .unwrap_or_default(),
        );
    }

    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        egui::Panel::top("menu bar").show(ui, |ui| self.menu_ui(ui));
        egui::Panel::top("run controls").show(ui, |ui| self.controls_ui(ui));
        egui::Panel::bottom("status").show(ui, |ui| self.status_ui(ui));
        egui::Panel::left("settings")
            .resizable(true)
            .default_size(240.0)
            .show(ui, |ui| {
                egui::ScrollArea::vertical().show(ui, |ui| self.settings_ui(ui));
            });
        egui::Panel::right("plots")
            .resizable(true)
            .default_size(330.0)
            .show(ui, |ui| {
                egui::ScrollArea::vertical().show(ui, |ui| self.plots_ui(ui));
            });
        egui::CentralPanel::default()
            .frame(egui::Frame::NONE)
            .show(ui, |ui| self.viewport_ui(ui));
        self.windows_ui(ui.ctx());
        self.flush_actions();
        if self.busy() {
            ui.ctx().request_repaint();
        }
        self.clock.end_work();
    }
}

impl StudioApp {
    fn refresh_layer(&mut self, ppp: f32) {
        let version = self.session.version();
        if self.layer.version == version && self.layer_ppp == ppp {
            return;
        }
        self.layer = Arc::new(match self.session.shown() {
            Some(shown) => MeshLayer::build(shown, version, ppp),
            None => MeshLayer {
                version,
                ..MeshLayer::default()
            },
        });
        self.layer_ppp = ppp;
    }

    fn viewport_ui(&mut self, ui: &mut egui::Ui) {
        let (rect, response) = ui.allocate_exact_size(ui.available_size(), Sense::click_and_drag());
        self.viewport_rect = rect;
        self.view.rect = rect;
        if self.needs_fit {
            if let Some(m) = self.session.mesher() {
                // Keep the legend's strip free when there is room.
                let top = if rect.height() > 500.0 {
                    LEGEND_HEIGHT + 16.0
                } else {
                    0.0
                };
                self.view.fit_below(m.scene().bbox, top);
            }
            self.needs_fit = false;
        }
        self.edit_ui(ui, &response);
        if response.hovered() {
            let (scroll, zoom, pointer) = ui.input(|i| {
                (
                    i.smooth_scroll_delta.y,
                    i.zoom_delta(),
                    i.pointer.hover_pos(),
                )
            });
            if let Some(p) = pointer {
                let factor = f64::from(zoom) * (f64::from(scroll) * 0.002).exp();
                if factor != 1.0 {
                    self.view.zoom_about(p, factor);
                }
            }
        }
        let ppp = ui.ctx().pixels_per_point();
        self.refresh_layer(ppp);
        let edge_px = self.layer.mean_edge * self.view.scale;
        self.frame_draw = FrameDraw::of(&self.layer, self.layers, edge_px);

        let painter = ui.painter_at(rect);
        painter.rect_filled(rect, 0.0, egui::Color32::from_gray(236));
        if self.has_gpu {
            let origin = self.layer.origin;
            let w = f64::from(rect.width().max(1.0));
            let h = f64::from(rect.height().max(1.0));
            let uniform = ViewUniform {
                center_scale: [
                    (self.view.center.x - origin.x) as f32,
                    (self.view.center.y - origin.y) as f32,
                    (2.0 * self.view.scale / w) as f32,
                    (2.0 * self.view.scale / h) as f32,
                ],
                viewport: [
                    rect.width() * ppp,
                    rect.height() * ppp,
                    self.session.settings().q_min as f32,
                    self.frame_draw.edge_alpha,
                ],
                flags: [0; 4],
            };
            painter.add(egui_wgpu::Callback::new_paint_callback(
                rect,
                ViewportCallback {
                    layer: self.layer.clone(),
                    uniform,
                    draw: self.frame_draw,
                    counters: self.counters.clone(),
                },
            ));
        } else {
            painter.text(
                rect.center(),
                egui::Align2::CENTER_CENTER,
                "no GPU renderer",
                egui::FontId::proportional(14.0),
                egui::Color32::GRAY,
            );
        }
        self.outline_ui(&painter);
        self.legend_ui(&painter, rect);
        self.hover_ui(ui, &response, &painter);
        self.drag_ui(&painter);
    }

    /// The fixed point within grab reach of a screen position.
    fn fixed_under(&self, pos: Pos2) -> Option<DVec2> {
        let m = self.session.mesher()?;
        let world = self.view.world_from_screen(pos);
        let i = m.fixed_point_near(world, f64::from(GRAB_RADIUS) / self.view.scale)?;
        m.points().get(i).copied()
    }

    /// Mouse edits of the viewport: drag a fixed point (or pan), double-click adds a fixed
    /// point (or fits, outside the domain), right-click removes one.
    fn edit_ui(&mut self, ui: &egui::Ui, response: &egui::Response) {
        if response.drag_started_by(egui::PointerButton::Primary) {
            let origin = ui.input(|i| i.pointer.press_origin());
            if let Some(p) = origin.and_then(|o| self.fixed_under(o)) {
                self.drag = Some(FixedDrag {
                    origin: p,
                    current: p,
                    refused: None,
                    pointer: p,
                });
            }
        }
        if let Some(mut drag) = self.drag.take() {
            if let Some(pos) = response.interact_pointer_pos() {
                let w = self.view.world_from_screen(pos);
                drag.pointer = w;
                if w != drag.current {
                    match self.session.apply_unrecorded(Command::MoveFixed {
                        from: drag.current,
                        to: w,
                    }) {
                        Ok(()) => {
                            drag.current = w;
                            drag.refused = None;
                        }
                        Err(e) => drag.refused = Some(e),
                    }
                }
            }
            if response.dragged() {
                self.drag = Some(drag);
            } else {
                // Released: one undo entry for the whole drag.
                if drag.current != drag.origin {
                    self.session.record(Edit {
                        forward: Command::MoveFixed {
                            from: drag.origin,
                            to: drag.current,
                        },
                        inverse: Command::MoveFixed {
                            from: drag.current,
                            to: drag.origin,
                        },
                    });
                }
                if drag.refused.is_some() {
                    self.fail("the fixed point stays inside the domain");
                }
            }
        } else if response.dragged() {
            self.view.pan(response.drag_delta());
        }
        let click_pos = ui.input(|i| i.pointer.interact_pos());

        if response.double_clicked()
            && let Some(pos) = click_pos
        {
            let w = self.view.world_from_screen(pos);
            let inside = self
                .session
                .mesher()
                .is_some_and(|m| m.scene().geometry.distance(w) < 0.0);
            if inside {
                if let Err(e) = self.session.apply(Command::AddFixed(w)) {
                    self.fail(format!("cannot add a fixed point: {e}"));
                }
            } else {
                self.needs_fit = true;
            }
        }
        if response.secondary_clicked()
            && let Some(pos) = click_pos
            && let Some(p) = self.fixed_under(pos)
        {
            self.act(Action::Session(Command::RemoveFixed(p)));
        }
    }

    /// The domain's outline (the zero contour of d) while there are no triangles yet.
    fn outline_ui(&mut self, painter: &egui::Painter) {
        let Some(m) = self.session.mesher() else {
            return;
        };
        if !m.triangles().is_empty() {
            return;
        }
        let key = self.session.restarts();
        if self.outline.0 != key {
            self.outline = (
                key,
                zero_contour(m.scene().geometry.as_ref(), m.scene().bbox, 200),
            );
        }
        let stroke = egui::Stroke::new(1.5, egui::Color32::from_rgb(30, 60, 160));
        for [a, b] in &self.outline.1 {
            painter.line_segment(
                [
                    self.view.screen_from_world(*a),
                    self.view.screen_from_world(*b),
                ],
                stroke,
            );
        }
    }

    /// The dragged point's handle, and the hint when the pointer is outside the domain.
    fn drag_ui(&self, painter: &egui::Painter) {
        use egui::{Color32, FontId, Stroke};
        let Some(d) = &self.drag else {
            return;
        };
        let at = self.view.screen_from_world(d.current);
        painter.circle_stroke(at, GRAB_RADIUS + 3.0, Stroke::new(2.5, Color32::BLACK));
        if d.refused.is_some() {
            let ptr = self.view.screen_from_world(d.pointer);
            painter.line_segment([at, ptr], Stroke::new(1.5, crate::colormap::BAD_RED));
            painter.circle_stroke(ptr, GRAB_RADIUS, Stroke::new(2.0, crate::colormap::BAD_RED));
            let text = "outside the domain: the fixed point stays at its last place inside";
            let galley =
                painter.layout_no_wrap(text.to_owned(), FontId::proportional(13.0), Color32::WHITE);
            let pos = ptr + egui::vec2(14.0, -26.0);
            let bg = egui::Rect::from_min_size(pos, galley.size()).expand(4.0);
            painter.rect_filled(bg, 3.0, crate::colormap::BAD_RED);
            painter.galley(pos, galley, Color32::WHITE);
        }
    }

    fn hover_ui(&mut self, ui: &egui::Ui, response: &egui::Response, painter: &egui::Painter) {
        // No hover in a scripted start: the pointer of a virtual display sits anywhere.
        let pos = if response.dragged() || (self.script.is_some() && self.drag.is_none()) {
            None
        } else {
            response.hover_pos()
        };
        let Some(pos) = pos else {
            self.hover = None;
            self.hover_key = None;
            return;
        };
        let key = (pos, self.session.version());
        if self.hover_key != Some(key) {
            self.hover_key = Some(key);
            self.hover = self.session.shown().and_then(|m| {
                let world: DVec2 = self.view.world_from_screen(pos);
                let radius = 6.0 / self.view.scale;
                if let Some(i) = pick_node(m.points, world, radius) {
                    return Some(Hover::Node {
                        index: i,
                        fixed: i < m.n_fixed,
                    });
                }
                let k = pick_triangle(m.points, m.triangles, world)?;
                let q = m.qualities.get(k).copied()?;
                Some(Hover::Triangle { index: k, q })
            });
        }
        let text = match self.hover {
            Some(Hover::Node { index, fixed: true }) => format!("fixed point, node {index}"),
            Some(Hover::Node { index, .. }) => format!("node {index}"),
            Some(Hover::Triangle { index, q }) => format!("triangle {index}: q = {q:.3}"),
            None => return,
        };
        let font = egui::FontId::proportional(13.0);
        let galley = ui
            .painter()
            .layout_no_wrap(text, font, egui::Color32::WHITE);
        let at = pos + egui::vec2(14.0, 10.0);
        let bg = egui::Rect::from_min_size(at, galley.size()).expand(4.0);
        painter.rect_filled(bg, 3.0, egui::Color32::from_black_alpha(200));
        painter.galley(at, galley, egui::Color32::WHITE);
    }

    fn legend_ui(&self, painter: &egui::Painter, rect: egui::Rect) {
        use egui::{Color32, FontId, Rect, Stroke, pos2, vec2};
        let origin = rect.min + vec2(12.0, 12.0);
        let bar = Rect::from_min_size(origin + vec2(8.0, 22.0), vec2(170.0, 14.0));
        let bg = Rect::from_min_size(origin, vec2(186.0, LEGEND_HEIGHT));
        painter.rect_filled(bg, 4.0, Color32::from_white_alpha(225));
        painter.text(
            origin + vec2(8.0, 4.0),
            egui::Align2::LEFT_TOP,
            "triangle quality q",
            FontId::proportional(13.0),
            Color32::BLACK,
        );
        let mut mesh = egui::Mesh::default();
        let n = 32;
        for i in 0..=n {
            let t = f64::from(i) / f64::from(n);
            let x = bar.left() + bar.width() * t as f32;
            let c = crate::colormap::viridis_color(t);
            mesh.colored_vertex(pos2(x, bar.top()), c);
            mesh.colored_vertex(pos2(x, bar.bottom()), c);
            if i > 0 {
                let k = 2 * i;
                mesh.add_triangle(k - 2, k - 1, k);
                mesh.add_triangle(k - 1, k + 1, k);
            }
        }
        painter.add(mesh);
        let q_min = self.session.settings().q_min;
        let xq = bar.left() + bar.width() * q_min as f32;
        painter.line_segment(
            [pos2(xq, bar.top() - 3.0), pos2(xq, bar.bottom() + 3.0)],
            Stroke::new(2.0, crate::colormap::BAD_RED),
        );
        for (t, label) in [(0.0, "0"), (0.5, "0.5"), (1.0, "1")] {
            painter.text(
                pos2(bar.left() + bar.width() * t, bar.bottom() + 2.0),
                egui::Align2::CENTER_TOP,
                label,
                FontId::proportional(11.0),
                Color32::BLACK,
            );
        }
        // The hatched swatch for q < q_min, drawn like the shader's stripes.
        let sw = Rect::from_min_size(pos2(bar.left(), bar.bottom() + 18.0), vec2(26.0, 14.0));
        painter.rect_filled(sw, 0.0, Color32::from_rgb(255, 217, 217));
        let clip = painter.with_clip_rect(sw);
        let mut x = sw.left() - sw.height();
        while x < sw.right() {
            clip.line_segment(
                [pos2(x, sw.bottom()), pos2(x + sw.height(), sw.top())],
                Stroke::new(3.0, crate::colormap::BAD_RED),
            );
            x += 7.0;
        }
        painter.text(
            pos2(sw.right() + 6.0, sw.center().y),
            egui::Align2::LEFT_CENTER,
            format!("q < q_min = {q_min:.2}"),
            FontId::proportional(12.0),
            Color32::BLACK,
        );
        if self.frame_draw.medial_axis_points > 0 {
            let c = pos2(bar.left() + 13.0, sw.bottom() + 12.0);
            painter.circle(
                c,
                3.0,
                crate::draw::MEDIAL_COLOR,
                Stroke::new(1.0, Color32::BLACK),
            );
            painter.text(
                pos2(sw.right() + 6.0, c.y),
                egui::Align2::LEFT_CENTER,
                "medial axis",
                FontId::proportional(12.0),
                Color32::BLACK,
            );
        }
    }
}
