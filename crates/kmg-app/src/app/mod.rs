//! The studio's state, split by concern into rooms:
//!
//! - this file — [`StudioApp`] and the types the panels and tests see ([`Action`], [`RunMode`]…);
//! - `actions` — [`StudioApp::act`], the one place where actions change the state; keys; stepping;
//! - `file_ops` — open, save, the file dialogs (native or in-app) and the exports;
//! - `viewport` — the mesh view, mouse edits (drag, double-click, right-click), hover;
//! - `script` — the scripted start (`--steps/--run/--screenshot/--report`);
//! - `clock` — frame-time measurements;
//! - `frame` — the `eframe::App` implementation (`logic()` then `ui()`).

use std::path::PathBuf;
use std::sync::{Arc, Mutex};
use std::time::Duration;

use kmg_core::DVec2;

use crate::args::{AppConfig, Script, ScriptSteps};
use crate::export::ExportOptions;
use crate::files::{self, FileDialogs, NativeDialogs, format_filter, scene_filter};
use crate::gpu_mesh::{FrameDraw, Layers, MeshLayer, pick_node, pick_triangle, zero_contour};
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
    ("Ctrl+N", "new empty drawing"),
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
    ("Z, then drag", "zoom box: show the dragged rectangle"),
    ("W", "zoom to the worst triangle"),
    ("G", "zoom to the selected primitive"),
    (
        "Measure mode: click",
        "points: the distance of the first two, the angle at the second with a third",
    ),
    (
        "Draw mode: drag",
        "draw the chosen shape (snapped to the grid and to vertices)",
    ),
    (
        "Draw mode, Polygon: click",
        "add a vertex; click the first to close; Backspace removes the last; Escape drops it",
    ),
    (
        "Draw mode, Select: drag",
        "move a primitive, or resize / rotate it by its handles (the mesh follows)",
    ),
    ("Draw mode: Delete", "delete the selected primitive"),
    (
        "Draw mode: Ctrl+C / Ctrl+V / Ctrl+D",
        "copy / paste (a grid step right and down) / duplicate the selected primitive",
    ),
    (
        "Boundary mode: click / Shift-click",
        "select boundary segments / add to the selection",
    ),
    ("right or middle drag (Draw, Boundary)", "pan"),
];

/// The node estimate's cache: the running geometry (held, so that its address is not reused),
/// the h0 in the field and the settings' h0 (as bits) it is of, and the estimated node count
/// (`None`: the scene does not build).
pub(crate) type EstimateCache = ((Option<Arc<dyn kmg_core::Distance>>, u64, u64), Option<f64>);

/// The outline's cache: the geometry and box it is of, and its segments.
type OutlineCache = (
    Option<(Arc<dyn kmg_core::Distance>, kmg_core::BBox)>,
    Vec<[DVec2; 2]>,
);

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

/// How often the window repaints while the mesher runs flat out (Run to convergence, Play at
/// max) on a machine with four cores or more: the view follows ten times a second and the
/// rasterizer leaves the cores to the mesher.
pub const FLAT_OUT_FRAME: std::time::Duration = std::time::Duration::from_millis(100);

/// The repaint interval while the mesher runs flat out on a machine with fewer than four
/// cores: a software rasterizer (llvmpipe) spends about 90 ms of CPU on a 1600 × 1000 frame
/// of the L-shape at 7 400 nodes (measured under Xvfb), so ten frames a second would take
/// most of two cores from the mesher.
pub const FLAT_OUT_FRAME_FEW_CORES: std::time::Duration = std::time::Duration::from_millis(400);

/// The repaint interval while the mesher runs flat out on `cores` cores: [`FLAT_OUT_FRAME`],
/// or [`FLAT_OUT_FRAME_FEW_CORES`] below four.
pub fn flat_out_frame_for(cores: usize) -> std::time::Duration {
    if cores >= 4 {
        FLAT_OUT_FRAME
    } else {
        FLAT_OUT_FRAME_FEW_CORES
    }
}

/// [`flat_out_frame_for`] this machine's cores.
pub fn flat_out_frame() -> std::time::Duration {
    flat_out_frame_for(cores())
}

/// How long the window waits for its next frame while the studio is busy (zero: at once).
///
/// While long work shows its progress bar (`progress`: Step 0, a refinement) the window looks
/// every [`progress_frame_for`] `cores`, while the mesher runs flat out (`flat_out`: Run to
/// convergence, Play at max) every [`flat_out_frame_for`] `cores`, when no drag is in
/// progress: a frame at once after every frame would let the rasterizer (llvmpipe on a
/// machine without a GPU) take the cores from the work.
/// A drag, or Play at a chosen rate, repaints at once (the worker paces the steps and the
/// edit must follow the pointer).
pub fn busy_frame_delay(flat_out: bool, progress: bool, dragging: bool, cores: usize) -> Duration {
    if dragging {
        Duration::ZERO
    } else if progress {
        progress_frame_for(cores)
    } else if flat_out {
        flat_out_frame_for(cores)
    } else {
        Duration::ZERO
    }
}

/// The repaint interval while a progress bar shows (Step 0, a refinement) on a machine with
/// fewer than four cores: the view does not change, and a frame of the software rasterizer
/// costs about as much CPU as 0.1–0.2 s of the work whose progress it shows (measured at
/// 1.1 M triangles under Xvfb).
pub const PROGRESS_FRAME_FEW_CORES: Duration = Duration::from_millis(1000);

/// The repaint interval while a progress bar shows: [`FLAT_OUT_FRAME`] on four cores or
/// more, [`PROGRESS_FRAME_FEW_CORES`] below.
pub fn progress_frame_for(cores: usize) -> Duration {
    if cores >= 4 {
        FLAT_OUT_FRAME
    } else {
        PROGRESS_FRAME_FEW_CORES
    }
}

/// The number of cores [`flat_out_frame`] counts.
pub fn cores() -> usize {
    static CORES: std::sync::OnceLock<usize> = std::sync::OnceLock::new();
    *CORES.get_or_init(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
}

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
    /// A drag begins on the fixed point at this position.
    GrabFixed(DVec2),
    /// The dragged fixed point follows the pointer here (refused outside the domain).
    DragFixed(DVec2),
    /// The drag ends: one undo entry for all of it.
    DropFixed,
    /// A double-click in the viewport at this world position: a fixed point inside the
    /// domain, a fit outside.
    DoubleClick(DVec2),
    /// Cancel the restart or refinement in progress.
    Cancel,
    /// Fit the bounding box to the domain (tree box or search) and restart.
    FitBox,
    /// A Draw / Boundary mode edit (`draw_tool`).
    Draw(DrawAction),
    /// File ▸ Import outline…: the dialog, then the outline replaces the drawing.
    ImportOutline,
    /// Import this outline file (SVG or DXF) as the drawing.
    ImportPath(PathBuf),
    /// File ▸ New drawing (Ctrl+N): an empty drawing, no mesh (asks about unsaved changes).
    NewDrawing,
    /// The next primary drag in the viewport draws a zoom box (Z).
    ArmZoomBox,
    /// Show this world rectangle (two opposite corners) as large as the viewport allows.
    ZoomBox(DVec2, DVec2),
    /// Zoom to the selected primitive (Draw mode) or the dragged/hovered fixed point.
    ZoomToSelection,
    /// Zoom to the triangle of the lowest quality.
    ZoomToWorst,
}

/// What an open file dialog is for.
#[derive(Clone, Debug, PartialEq)]
pub enum DialogPurpose {
    /// Open a scene.
    Open,
    /// Save the scene, then perform the action (the one that asked about unsaved changes).
    SaveAs(Option<Box<Action>>),
    /// Export the mesh with the options of [`FilesState::export`].
    ExportMesh,
    /// A PNG of the viewport.
    ExportPng,
    /// An SVG of the mesh.
    ExportSvg,
    /// File ▸ Import outline (SVG, DXF) as a drawing.
    ImportOutline,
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

/// The studio: the session, and the UI's state split by what it is about — the camera and
/// the viewport's gestures ([`ViewState`]), how the mesher is run ([`RunState`]), files and
/// dialogs ([`FilesState`]), the panels' drafts ([`Drafts`]), the drawing tool
/// ([`DrawState`]) — each a type with its own `impl`.
pub struct StudioApp {
    session: Session,
    /// The camera, the viewport's rectangle, fitting, hover and the fixed-point drag.
    pub(crate) viewport: ViewState,
    /// How the mesher advances (mode, speed, budget, queued steps).
    pub run: RunState,
    /// Scene path, recent files, dialogs, the export options and the questions asked.
    pub files: FilesState,
    /// The panels' typed drafts, not yet applied.
    pub(crate) drafts: Drafts,
    /// The Draw / Boundary modes.
    pub(crate) drawing: DrawState,
    /// Which layers are shown.
    pub layers: Layers,
    layer: Arc<MeshLayer>,
    layer_key: (u64, u32),
    frame_draw: FrameDraw,
    counters: Arc<GpuCounters>,
    has_gpu: bool,
    ctx_waker_set: Option<()>,
    clock: FrameClock,
    actions: Vec<Action>,
    script: Option<ScriptRunner>,
    distance_failure: Option<String>,
    ctx: Option<egui::Context>,
    message: Option<(String, bool)>,
    /// The draft h0 of the panel's field (here, not in [`Drafts`], so that the node
    /// estimate's function keeps its body while it is rewritten elsewhere).
    pub(crate) draft_h0: f64,
    /// The node estimate's cache ([`EstimateCache`]).
    pub(crate) estimate: Option<EstimateCache>,
}

/// A question the studio asks before it writes.
#[derive(Clone, Debug, PartialEq)]
pub enum Question {
    /// The mesh is not converged: export it anyway?
    Unconverged(Action),
    /// The file exists: replace it?
    Replace(DialogPurpose, PathBuf),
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
        // In a real window the mesher waits for the first frames (egui's start-up and the
        // first rasterizing would otherwise share the cores with Step 0).
        let mut app = Self::build(config, has_gpu);
        app.has_gpu = has_gpu;
        app.files.dialogs = Arc::new(NativeDialogs);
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
        Self::build(config, false)
    }

    fn build(config: AppConfig, held: bool) -> Self {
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
        let session = if held {
            Session::new_held(settings)
        } else {
            Session::new(settings)
        };
        let layers = Layers {
            medial_axis: config.medial_axis,
            ..Layers::default()
        };
        let mut app = Self {
            draft_h0: session.settings().h0,
            drafts: Drafts::new(session.settings().seed),
            session,
            viewport: ViewState::default(),
            run: RunState::default(),
            files: FilesState::new(),
            drawing: DrawState::default(),
            layers,
            layer: Arc::new(MeshLayer::default()),
            layer_key: (u64::MAX, 0),
            frame_draw: FrameDraw::default(),
            counters: Arc::new(GpuCounters::default()),
            has_gpu: false,
            ctx_waker_set: None,
            clock: FrameClock::default(),
            actions: Vec::new(),
            script: None,
            distance_failure: None,
            ctx: None,
            message: None,
            estimate: None,
        };
        if let Some(path) = config.scene.clone() {
            app.open_path(&path);
        }
        if let Some(d) = config.distance.clone() {
            app.drafts.d_text = d.clone();
            if let Err(e) = app.command(Command::SetDistance(d), false) {
                app.fail(format!("--distance: {e}"));
                app.distance_failure = Some(e.to_string());
            }
        }
        // The scripted or plain start shows the scene as given (the typed d does not run it).
        app.run.run_mode = RunMode::Paused;
        if let Some(script) = config.script {
            match script.steps {
                ScriptSteps::None => {}
                ScriptSteps::Count(n) => app.run.pending_steps = n,
                ScriptSteps::ToEnd => app.run.run_mode = RunMode::ToConvergence,
            }
            app.script = Some(ScriptRunner {
                script,
                phase: ScriptPhase::Stepping,
                shot: Arc::new(Mutex::new(None)),
                outcome: Arc::new(Mutex::new(ScriptOutcome::default())),
                uploads_before: 0,
                started: None,
                refine_started: None,
                causes: Default::default(),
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
    /// The session, to wait on its worker ([`Session::sync`]) in tests.
    pub fn session_mut(&mut self) -> &mut Session {
        &mut self.session
    }
    /// The camera.
    pub fn view(&self) -> &View {
        &self.viewport.view
    }
    /// The run mode.
    pub fn run_mode(&self) -> RunMode {
        self.run.run_mode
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
        self.viewport.hover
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
        self.run.pending_steps
    }
    /// The h0 the panel's field shows.
    pub fn draft_h0(&self) -> f64 {
        self.draft_h0
    }
}

mod actions;
mod clock;
mod drafts;
pub mod draw_tool;
mod file_dialog;
mod file_ops;
mod frame;
mod run;
mod script;
mod viewport;

pub use drafts::Drafts;
pub use file_ops::FilesState;
pub use run::RunState;
pub use viewport::ViewState;

pub use clock::{FrameClock, frame_summary};
pub use draw_tool::{DrawAction, DrawState, Mode, Tool};
pub use file_dialog::InAppDialog;
pub use script::ScriptOutcome;
use script::{ScriptPhase, ScriptRunner};
