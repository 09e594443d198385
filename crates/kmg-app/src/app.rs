//! The studio's state and its frame loop: `logic()` steps the mesher within a per-frame time
//! budget, `ui()` draws the panels and the viewport.

use std::collections::VecDeque;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use egui::{Key, Pos2, Sense};
use kmg_core::DVec2;

use crate::args::{AppConfig, Script, ScriptSteps};
use crate::draw::{FrameDraw, Layers, MeshLayer, pick_node, pick_triangle};
use crate::render::{GpuCounters, GpuResources, ViewUniform, ViewportCallback};
use crate::session::{Command, Session, Settings};
use crate::view::View;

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
        let mut app = Self::headless(config);
        app.has_gpu = has_gpu;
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
            .unwrap_or_else(|| Settings {
                example: config.example.clone(),
                h0: 0.05,
                size: crate::session::SizeChoice::Uniform,
                alpha: 0.4,
                q_min: 0.5,
                force: kmg_core::ForceLaw::BossenHeckbert,
                seed: 0,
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
        };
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
            Action::Session(command) => {
                let restarts = matches!(
                    command,
                    Command::Reset
                        | Command::SetExample(_)
                        | Command::SetH0(_)
                        | Command::SetSize(_)
                        | Command::SetSeed(_)
                );
                let example_changed = matches!(command, Command::SetExample(_));
                // A refused edit is shown in the left panel (Session::error); nothing else to do.
                let _ = self.session.apply(command);
                if restarts {
                    self.pending_steps = 0;
                    self.run_mode = RunMode::Paused;
                }
                if example_changed {
                    self.needs_fit = true;
                }
                self.draft_h0 = self.session.settings().h0;
                self.draft_seed = self.session.settings().seed;
            }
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
        }
    }

    fn flush_actions(&mut self) {
        for a in std::mem::take(&mut self.actions) {
            self.act(a);
        }
    }

    fn shortcuts(&mut self, ctx: &egui::Context) {
        if ctx.egui_wants_keyboard_input() {
            return;
        }
        let (space, step, reset, fit) = ctx.input(|i| {
            (
                i.key_pressed(Key::Space),
                i.key_pressed(Key::S) || i.key_pressed(Key::ArrowRight),
                i.key_pressed(Key::R),
                i.key_pressed(Key::F),
            )
        });
        if space {
            self.act(Action::TogglePlay);
        }
        if step {
            self.act(Action::Step(1));
        }
        if reset {
            self.act(Action::Session(Command::Reset));
        }
        if fit {
            self.act(Action::Fit);
        }
    }

    /// Advances the mesher within the frame budget.
    fn advance(&mut self, dt: f64) {
        let wanted = match self.run_mode {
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
        !self.session.finished() && (self.pending_steps > 0 || self.run_mode != RunMode::Paused)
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
        self.shortcuts(ctx);
        let dt = f64::from(ctx.input(|i| i.stable_dt)).clamp(0.0, 0.1);
        self.advance(dt);
        self.script_logic(ctx);
        if self.busy() {
            ctx.request_repaint();
        }
    }

    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        egui::Panel::top("run controls").show(ui, |ui| self.controls_ui(ui));
        egui::Panel::bottom("status").show(ui, |ui| self.status_ui(ui));
        egui::Panel::left("settings")
            .resizable(false)
            .exact_size(230.0)
            .show(ui, |ui| {
                egui::ScrollArea::vertical().show(ui, |ui| self.settings_ui(ui));
            });
        egui::Panel::right("plots")
            .resizable(false)
            .exact_size(330.0)
            .show(ui, |ui| {
                egui::ScrollArea::vertical().show(ui, |ui| self.plots_ui(ui));
            });
        egui::CentralPanel::default()
            .frame(egui::Frame::NONE)
            .show(ui, |ui| self.viewport_ui(ui));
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
        if response.dragged() {
            self.view.pan(response.drag_delta());
        }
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
        if response.double_clicked() {
            self.needs_fit = true;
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
        self.legend_ui(&painter, rect);
        self.hover_ui(ui, &response, &painter);
    }

    fn hover_ui(&mut self, ui: &egui::Ui, response: &egui::Response, painter: &egui::Painter) {
        // No hover in a scripted start: the pointer of a virtual display sits anywhere.
        let pos = if response.dragged() || self.script.is_some() {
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
