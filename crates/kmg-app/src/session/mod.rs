//! The one place where the studio talks to the mesher: settings, restarts, live edits, the
//! undo stack, and the history the plots show.
//!
//! Every change goes through [`Session::apply`] with a [`Command`]; the panels never touch the
//! mesher. The [`kmg_core::Mesher`] itself lives on the worker thread of [`worker`]: commands
//! go to it as messages and take effect at its next step, and the session shows the latest
//! [`worker::Snapshot`] it handed back ([`Session::poll`], once a frame).

pub mod command;
pub mod error;
pub mod history;
pub mod refined;
pub mod settings;
pub mod undo;
pub mod worker;

use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant};

use kmg_core::domain_box::{self, DomainBoxError};
use kmg_core::drawing::Drawing;
use kmg_core::scene_file::SceneError;
use kmg_core::{
    BBox, DVec2, Distance, Expression, Histogram, Mesh, QualityStats, Scene, SceneFile, Shape,
    SizeSpec, StepEvent,
};

pub use command::{Command, Edit};
pub use error::{Field, SessionError};
pub use history::{HISTOGRAM_BINS, HistoryPoint};
pub use refined::{
    MAX_REFINED_TRIANGLES, Refined, STUDIO_BYTES_PER_REFINED_TRIANGLE, refine_memory,
};
pub use settings::{MAX_STUDIO_GRID, Settings, SizeChoice, proposed_h0};
pub use undo::{UNDO_LIMIT, UndoStack};
use worker::{ExportKind, ExportReport, Msg, Progress, Run, Snapshot, Worker};

use crate::gpu_mesh::MeshLayer;
pub use crate::gpu_mesh::Shown;

/// What the session knows of the running mesher's scene (for checks on the UI thread).
#[derive(Clone)]
struct Meta {
    geometry: Arc<dyn Distance>,
    bbox: BBox,
    h0: f64,
    stop_tolerance: f64,
    /// Where the domain runs out of the box (checked once per scene, 200 samples a side).
    leaves_box: Option<DVec2>,
}

impl Meta {
    fn of(scene: &Scene) -> Self {
        let leaves_box = domain_box::touches_box(
            &*scene.geometry,
            scene.bbox,
            200,
            1e-9 * scene.bbox.diameter(),
        );
        Self {
            geometry: scene.geometry.clone(),
            bbox: scene.bbox,
            h0: scene.h0,
            stop_tolerance: scene.params.stop_tolerance(),
            leaves_box,
        }
    }
}

/// A restart waiting for its mesher.
struct Build {
    generation: u64,
    previous: Settings,
    recorded: bool,
    meta: Meta,
}

/// How the mesher advances, as the app asks for it.
pub use worker::Run as RunRate;

/// The mesher (on its worker thread) and everything the panels show about it.
pub struct Session {
    settings: Settings,
    worker: Worker,
    generation: u64,
    building: Option<Build>,
    meta: Option<Meta>,
    snap: Option<Snapshot>,
    history: Vec<HistoryPoint>,
    error: Option<SessionError>,
    version: u64,
    restarts: u64,
    edits: UndoStack,
    exports: Vec<ExportReport>,
    run: Run,
    ppp: f32,
    empty: Arc<MeshLayer>,
    no_points: Arc<Vec<DVec2>>,
    /// Holds the worker back until the window's first frames ([`Session::new_held`]).
    gate: Option<std::sync::mpsc::Sender<()>>,
    /// The memory limit for refinements, when a test sets one.
    memory_limit: Option<(u64, String)>,
}

impl Session {
    /// A session on the given settings: the worker thread starts and builds the first mesher
    /// (a failure is kept as [`Session::error`], not returned).
    pub fn new(settings: Settings) -> Self {
        Self::with_worker(settings, Worker::spawn(), None)
    }

    /// A session whose worker takes nothing (not even the first Step 0) until
    /// [`Session::release`]: the window shows its first frames before the mesher starts, so
    /// that egui's start-up and the first rasterizing do not share the cores with Step 0.
    pub fn new_held(settings: Settings) -> Self {
        let (tx, rx) = std::sync::mpsc::channel();
        Self::with_worker(settings, Worker::spawn_gated(Some(rx)), Some(tx))
    }

    /// Lets a held worker start (nothing when it is not held).
    pub fn release(&mut self) {
        if let Some(gate) = self.gate.take() {
            let _ = gate.send(());
        }
    }

    /// Whether the worker is still held back ([`Session::new_held`]).
    pub fn held(&self) -> bool {
        self.gate.is_some()
    }

    fn with_worker(
        settings: Settings,
        worker: Worker,
        gate: Option<std::sync::mpsc::Sender<()>>,
    ) -> Self {
        let mut s = Self {
            settings: settings.clone(),
            worker,
            gate,
            memory_limit: None,
            generation: 0,
            building: None,
            meta: None,
            snap: None,
            history: Vec::new(),
            error: None,
            version: 0,
            restarts: 0,
            edits: UndoStack::default(),
            exports: Vec::new(),
            run: Run::Paused,
            ppp: 1.0,
            empty: Arc::new(MeshLayer::default()),
            no_points: Arc::new(Vec::new()),
        };
        if let Err(e) = s.restart(settings) {
            s.error = Some(e);
        }
        s
    }

    /// A session on a named example with the paper's settings.
    pub fn for_example(name: &str) -> Option<Self> {
        Settings::for_example(name).map(Self::new)
    }

    /// Asks the worker for a mesher of `candidate`; the settings are `candidate` from now on
    /// and go back if the build fails or is cancelled. A scene that cannot be made is refused
    /// here and changes nothing.
    fn restart(&mut self, candidate: Settings) -> Result<(), SessionError> {
        if candidate.is_empty_drawing() {
            self.clear(candidate);
            return Ok(());
        }
        let scene = candidate.scene()?;
        let meta = Meta::of(&scene);
        self.generation += 1;
        let generation = self.generation;
        self.worker.send(Msg::Start {
            generation,
            scene: Box::new(scene),
        })?;
        let previous = std::mem::replace(&mut self.settings, candidate);
        // A build in progress is superseded; its settings were never shown.
        let previous = match self.building.take() {
            Some(b) => b.previous,
            None => previous,
        };
        self.building = Some(Build {
            generation,
            previous,
            recorded: false,
            meta,
        });
        self.restarts += 1;
        self.set_run(Run::Paused);
        Ok(())
    }

    /// The empty drawing (`candidate`, no primitive): no scene, no mesh. The worker is paused
    /// and a build in progress cancelled; what it still hands back is not shown
    /// ([`Session::poll`]) until a primitive makes a scene again.
    fn clear(&mut self, candidate: Settings) {
        if self.building.take().is_some() {
            let _ = self.worker.send(Msg::Cancel);
        }
        self.generation += 1;
        self.settings = candidate;
        self.meta = None;
        self.snap = None;
        self.history.clear();
        self.error = None;
        self.restarts += 1;
        self.version += 1;
        self.set_run(Run::Paused);
    }

    /// Whether the scene is an empty drawing: nothing to mesh, no mesh shown.
    pub fn is_empty(&self) -> bool {
        self.settings.is_empty_drawing()
    }

    /// Takes what the worker handed back since the last call: the newest snapshot (the mesh,
    /// the history points, errors), the outcome of a restart, finished exports. Call once a
    /// frame; returns whether anything changed.
    pub fn poll(&mut self) -> bool {
        let mut changed = false;
        if let Ok(mut v) = self.worker.shared.exports.lock()
            && !v.is_empty()
        {
            self.exports.append(&mut v);
            changed = true;
        }
        if self.is_empty() {
            // What the paused worker still hands back is of the scene before.
            let _ = self.worker.take();
            return changed;
        }
        let Some(mut snap) = self.worker.take() else {
            if !self.worker.alive() && self.error.is_none() {
                self.error = Some(SessionError::WorkerGone);
                return true;
            }
            return changed;
        };
        if let Some(b) = &self.building
            && let Some((generation, outcome)) = &snap.build_outcome
            && *generation == b.generation
        {
            let b = self.building.take();
            match (outcome, b) {
                (Ok(()), Some(b)) => {
                    self.meta = Some(b.meta);
                    self.history.clear();
                    self.error = None;
                }
                (Err(e), Some(b)) => {
                    // The last good mesh stays, with its settings and the error.
                    self.settings = b.previous;
                    if b.recorded {
                        self.edits.drop_last();
                    }
                    self.error = Some(e.clone());
                }
                _ => {}
            }
        }
        let same = self
            .snap
            .as_ref()
            .is_some_and(|s| s.generation == snap.generation);
        if !same {
            self.history.clear();
        }
        self.history.append(&mut snap.history);
        self.snap = Some(snap);
        self.version += 1;
        true
    }

    /// Waits (polling) until the worker has nothing left to do, at most `timeout`; returns
    /// whether it got there. For tests and scripts, not for a frame.
    pub fn wait_idle(&mut self, timeout: Duration) -> bool {
        self.release();
        let end = Instant::now() + timeout;
        loop {
            self.poll();
            if !self.busy() {
                return true;
            }
            if Instant::now() >= end {
                return false;
            }
            std::thread::sleep(Duration::from_millis(1));
        }
    }

    /// Waits (polling) until the worker has answered every message sent so far and no
    /// restart or refinement is in progress (a run may go on), at most `timeout`; returns
    /// whether it got there. For tests and scripts.
    pub fn sync(&mut self, timeout: Duration) -> bool {
        self.release();
        let end = Instant::now() + timeout;
        loop {
            self.poll();
            let answered = self
                .snap
                .as_ref()
                .is_some_and(|s| s.seq >= self.worker.seq());
            let helpers = self
                .worker
                .shared
                .progress
                .lock()
                .is_ok_and(|p| p.is_none());
            // The empty drawing waits for nothing (its worker's answers are not shown).
            let empty = self.is_empty() && helpers;
            if !self.worker.alive() || empty || (answered && self.building.is_none() && helpers) {
                return true;
            }
            if Instant::now() >= end {
                return false;
            }
            std::thread::sleep(Duration::from_millis(1));
        }
    }

    /// Whether the worker has work in hand: a build or refinement, steps to do, a run, or
    /// messages it has not answered with a snapshot yet.
    pub fn busy(&self) -> bool {
        if !self.worker.alive() || self.is_empty() {
            return false;
        }
        self.building.is_some()
            || self
                .snap
                .as_ref()
                .is_none_or(|s| s.seq < self.worker.seq() || !s.idle)
    }

    /// Sets how the worker steps (sent only when it changes).
    pub fn set_run(&mut self, run: Run) {
        if run != self.run {
            self.run = run;
            if self.worker.send(Msg::Run(run)).is_err() {
                self.error = Some(SessionError::WorkerGone);
            }
        }
    }

    /// The run mode last set.
    pub fn run(&self) -> Run {
        self.run
    }

    /// Asks for `n` more steps.
    pub fn add_steps(&mut self, n: usize) {
        if n > 0 && self.worker.send(Msg::Steps(n)).is_err() {
            self.error = Some(SessionError::WorkerGone);
        }
    }

    /// Counted steps the worker has still to do (as of the last snapshot).
    pub fn pending_steps(&self) -> usize {
        self.snap.as_ref().map_or(0, |s| s.pending_steps)
    }

    /// Cancels the restart or refinement in progress: the mesh shown stays.
    pub fn cancel(&mut self) {
        if self.worker.send(Msg::Cancel).is_err() {
            self.error = Some(SessionError::WorkerGone);
        }
        self.run = Run::Paused;
    }

    /// Long work in progress (a restart's Step 0, a refinement), for the progress bar.
    pub fn progress(&self) -> Option<Progress> {
        let p = self.worker.shared.progress.lock().ok()?.clone();
        p.or_else(|| {
            self.building.as_ref().map(|_| Progress {
                what: "building the new mesh".to_owned(),
                fraction: None,
                started: Instant::now(),
            })
        })
    }

    /// The pixels per point the worker builds its layers for.
    pub fn pixels_per_point(&self) -> f32 {
        self.ppp
    }

    /// The display's pixels per point, for the worker's GPU layers.
    pub fn set_pixels_per_point(&mut self, ppp: f32) {
        if ppp != self.ppp {
            self.ppp = ppp;
            let _ = self.worker.send(Msg::PixelsPerPoint(ppp));
        }
    }

    /// Called whenever the worker has something new (the UI's repaint request).
    pub fn set_waker(&self, waker: impl Fn() + Send + 'static) {
        if let Ok(mut w) = self.worker.shared.waker.lock() {
            *w = Some(Box::new(waker));
        }
    }

    /// Exports the current mesh on the worker; the outcome comes back in
    /// [`Session::take_exports`].
    pub fn export(&mut self, path: PathBuf, kind: ExportKind) -> Result<(), SessionError> {
        if self.is_empty() {
            return Err(SessionError::NoMesh);
        }
        self.worker.send(Msg::Export(path, kind)).map(|_| ())
    }

    /// Exports finished since the last call.
    pub fn take_exports(&mut self) -> Vec<ExportReport> {
        std::mem::take(&mut self.exports)
    }

    /// The mesher's current mesh, asked of the worker and waited for (tests and scripts; the
    /// UI exports through [`Session::export`]).
    pub fn mesh(&self) -> Result<Mesh, SessionError> {
        if self.is_empty() {
            return Err(SessionError::NoMesh);
        }
        let (tx, rx) = std::sync::mpsc::channel();
        self.worker.send(Msg::Mesh(tx))?;
        rx.recv_timeout(Duration::from_secs(120))
            .map_err(|_| SessionError::WorkerGone)?
    }

    /// Runs `f` on the worker's mesher and waits for the answer (tests and scripts: it waits
    /// for the step in progress).
    pub fn with_mesher<T: Send + 'static>(
        &self,
        f: impl FnOnce(&kmg_core::Mesher) -> T + Send + 'static,
    ) -> Result<T, SessionError> {
        let (tx, rx) = std::sync::mpsc::channel();
        self.worker.send(Msg::Query(Box::new(move |m| {
            let _ = tx.send(m.map(f));
        })))?;
        rx.recv_timeout(Duration::from_secs(120))
            .map_err(|_| SessionError::WorkerGone)?
            .ok_or(SessionError::NoMesh)
    }

    /// Applies an edit and records it for undo. A refused edit changes nothing; its error is
    /// returned and, except for typed expressions (whose errors belong under their field),
    /// kept in [`Session::error`].
    pub fn apply(&mut self, command: Command) -> Result<(), SessionError> {
        self.apply_recorded(command, false)
    }

    /// Like [`Session::apply`], but a command of the same kind as the last undo entry replaces
    /// that entry's forward command (one undo step for a whole slider drag).
    pub fn apply_coalesced(&mut self, command: Command) -> Result<(), SessionError> {
        self.apply_recorded(command, true)
    }

    fn apply_recorded(&mut self, command: Command, coalesce: bool) -> Result<(), SessionError> {
        let inverse = self.inverse_of(&command);
        let typed = matches!(command, Command::SetDistance(_) | Command::SetSizeExpr(_));
        let fresh = matches!(command, Command::Open(_));
        let switch = matches!(command, Command::SetExample(_));
        let restarts = command.restarts();
        let result = self.apply_unrecorded(command.clone());
        match &result {
            Err(e) if !typed => self.error = Some(e.clone()),
            Err(_) => {}
            Ok(()) if fresh => self.edits.clear(),
            Ok(()) => {
                if let Some(inverse) = inverse
                    && !(coalesce && self.edits.coalesce(&command))
                {
                    self.record(Edit {
                        forward: command,
                        inverse,
                    });
                    if restarts && let Some(b) = &mut self.building {
                        b.recorded = true;
                    }
                }
                if switch {
                    // Another domain: nothing of it to save yet (undo brings the old back).
                    self.edits.mark_clean();
                }
            }
        }
        result
    }

    /// Records an edit that was already applied (a whole fixed-point drag, say) for undo.
    pub fn record(&mut self, edit: Edit) {
        self.edits.record(edit);
    }

    /// Applies an edit without recording it (each frame of a drag). Errors are only returned.
    pub fn apply_unrecorded(&mut self, command: Command) -> Result<(), SessionError> {
        let result = self.apply_inner(command);
        if result.is_ok() {
            // A good edit clears an earlier refusal.
            self.error = None;
        }
        result
    }

    /// The command that undoes `command` in the current state (`None`: not undoable).
    fn inverse_of(&self, command: &Command) -> Option<Command> {
        let s = &self.settings;
        Some(match command {
            Command::Reset | Command::Open(_) | Command::Refine(_) => {
                return None;
            }
            Command::SetH0(_) => Command::SetH0(s.h0),
            Command::SetSize(_) => Command::SetSize(s.size),
            Command::SetAlpha(_) => Command::SetAlpha(s.alpha),
            Command::SetQMin(_) => Command::SetQMin(s.q_min),
            Command::SetForce(_) => Command::SetForce(s.force),
            Command::SetSeed(_) => Command::SetSeed(s.seed),
            Command::SetKeepFixed(_) => Command::SetKeepFixed(s.keep_fixed),
            Command::MoveFixed { from, to } => Command::MoveFixed {
                from: *to,
                to: *from,
            },
            Command::SetDrawing(_) | Command::DragDrawing(_) if s.is_drawing() => {
                Command::SetDrawing(Box::new(
                    s.file
                        .drawing
                        .clone()
                        .unwrap_or_else(|| Drawing::new(Vec::new())),
                ))
            }
            Command::RenameDrawing(_) if s.is_drawing() => Command::RenameDrawing(Box::new(
                s.file
                    .drawing
                    .clone()
                    .unwrap_or_else(|| Drawing::new(Vec::new())),
            )),
            Command::SetDrawing(_)
            | Command::DragDrawing(_)
            | Command::ImportDrawing(..)
            | Command::RenameDrawing(_) => Command::Restore(Box::new(s.clone())),
            Command::AddFixed(p) => Command::RemoveFixed(*p),
            Command::RemoveFixed(p) => Command::AddFixed(*p),
            Command::SetExample(_)
            | Command::SetDistance(_)
            | Command::SetSizeExpr(_)
            | Command::SetBBox(_)
            | Command::Restore(_) => Command::Restore(Box::new(s.clone())),
        })
    }

    /// Takes back the last recorded edit; returns what it was, or `None` when there is none.
    pub fn undo(&mut self) -> Option<&'static str> {
        let edit = self.edits.take_undo()?;
        let label = edit.forward.label();
        match self.apply_unrecorded(edit.inverse.clone()) {
            Ok(()) => {
                self.edits.undone(edit);
                Some(label)
            }
            Err(e) => {
                self.error = Some(e);
                None
            }
        }
    }

    /// Does again the last undone edit.
    pub fn redo(&mut self) -> Option<&'static str> {
        let edit = self.edits.take_redo()?;
        let label = edit.forward.label();
        match self.apply_unrecorded(edit.forward.clone()) {
            Ok(()) => {
                self.edits.redone(edit);
                Some(label)
            }
            Err(e) => {
                self.error = Some(e);
                None
            }
        }
    }

    /// What undo would take back.
    pub fn undo_label(&self) -> Option<&'static str> {
        self.edits.undo_label()
    }
    /// What redo would do again.
    pub fn redo_label(&self) -> Option<&'static str> {
        self.edits.redo_label()
    }
    /// Whether there are edits since the scene was opened or saved.
    pub fn dirty(&self) -> bool {
        self.edits.dirty()
    }
    /// Marks the scene as saved.
    pub fn mark_saved(&mut self) {
        self.edits.mark_clean();
    }

    /// The scene as it stands now, fixed points included: what Save writes.
    pub fn scene_file(&self) -> SceneFile {
        self.settings.scene_file()
    }

    /// The fixed points, in the mesher's order.
    pub fn fixed_points(&self) -> Vec<DVec2> {
        self.settings
            .file
            .fixed
            .iter()
            .map(|p| DVec2::new(p[0], p[1]))
            .collect()
    }

    /// Index of the fixed point at exactly `p` (or, failing that, within 1e-12 of it).
    pub fn fixed_index(&self, p: DVec2) -> Option<usize> {
        let fixed = self.fixed_points();
        fixed
            .iter()
            .position(|&q| q == p)
            .or_else(|| fixed.iter().position(|&q| (q - p).length() <= 1e-12))
    }

    /// The fixed point nearest to `p` within `radius`.
    pub fn fixed_near(&self, p: DVec2, radius: f64) -> Option<DVec2> {
        self.fixed_points()
            .into_iter()
            .map(|q| (q, (q - p).length()))
            .filter(|&(_, d)| d <= radius)
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(q, _)| q)
    }

    /// The signed distance of the running mesher's domain at `p` (`None` before the first
    /// mesher).
    pub fn distance(&self, p: DVec2) -> Option<f64> {
        self.meta.as_ref().map(|m| m.geometry.distance(p))
    }

    /// The running mesher's geometry.
    pub fn geometry(&self) -> Option<Arc<dyn Distance>> {
        self.meta.as_ref().map(|m| m.geometry.clone())
    }

    /// The running scene's stopping tolerance on tolp: `epsp` under the paper's schedule,
    /// `multilevel_epsp` under the multilevel one.
    pub fn stop_tolerance(&self) -> f64 {
        self.meta.as_ref().map_or(0.005, |m| m.stop_tolerance)
    }

    /// Inside the domain as a scene file checks it (d ≤ the scene's fixed-point tolerance, so
    /// the point saves into a file that loads) and, as the mesher checks, on no other fixed
    /// point (closer than 0.001·h0).
    fn check_fixed(&self, p: DVec2, skip: Option<usize>) -> Result<(), SessionError> {
        if self.building.is_some() {
            return Err(SessionError::Cancelled(
                "editing fixed points while the new mesh is built is",
            ));
        }
        let Some(meta) = &self.meta else {
            return Err(SessionError::NoMesh);
        };
        let geps = 0.001 * meta.h0;
        let d = meta.geometry.distance(p);
        if !p.is_finite() || !(d <= kmg_core::scene_file::fixed_point_tolerance(meta.bbox)) {
            return Err(SessionError::FixedOutside { x: p.x, y: p.y, d });
        }
        let clash = self
            .fixed_points()
            .iter()
            .enumerate()
            .any(|(j, &q)| Some(j) != skip && (q - p).length() <= geps);
        if clash {
            return Err(SessionError::FixedCoincides { x: p.x, y: p.y });
        }
        Ok(())
    }

    /// Refuses a refinement whose [`refine_memory`] is above the memory this process may
    /// still use ([`kmg_core::limits::memory_limit`], or [`Session::set_memory_limit`]).
    fn check_refine_memory(
        &self,
        nodes: usize,
        edges: usize,
        triangles: usize,
        levels: usize,
    ) -> Result<(), SessionError> {
        let needed = refine_memory(nodes, edges, triangles, levels);
        let limit = match &self.memory_limit {
            Some(l) => Some(l.clone()),
            None => kmg_core::limits::memory_limit(),
        };
        match limit {
            Some((limit, limit_name)) if needed > limit => {
                let refined = (triangles as u64).saturating_mul(4u64.saturating_pow(levels as u32));
                Err(SessionError::Memory(kmg_core::error::MemoryError {
                    what: format!(
                        "refining {triangles} triangles {levels} time{} (to about {refined} \
                         triangles) in the studio",
                        if levels == 1 { "" } else { "s" }
                    ),
                    needed,
                    limit,
                    limit_name,
                    advice: "use fewer refinements or a larger h0 (or export the refined mesh, \
                             which holds no picture of it)"
                        .to_owned(),
                }))
            }
            _ => Ok(()),
        }
    }

    /// Replaces the memory limit refinements are checked against (`None`: the machine's,
    /// [`kmg_core::limits::memory_limit`]); for tests.
    pub fn set_memory_limit(&mut self, limit: Option<(u64, String)>) {
        self.memory_limit = limit;
    }

    fn send(&mut self, msg: Msg) -> Result<(), SessionError> {
        self.worker.send(msg).map(|_| ())
    }

    fn apply_inner(&mut self, command: Command) -> Result<(), SessionError> {
        match command {
            Command::Refine(levels) => {
                if levels > 0 {
                    let n = self.snap.as_ref().map_or(0, |s| s.triangles.len());
                    if n == 0 {
                        return Err(SessionError::NoMesh);
                    }
                    let estimate = n.saturating_mul(4usize.saturating_pow(levels.min(30) as u32));
                    if estimate > MAX_REFINED_TRIANGLES {
                        return Err(SessionError::TooManyTriangles {
                            levels,
                            estimate,
                            limit: MAX_REFINED_TRIANGLES,
                        });
                    }
                    if let Some(snap) = &self.snap {
                        self.check_refine_memory(snap.points.len(), snap.edges.len(), n, levels)?;
                    }
                }
                self.send(Msg::Refine(levels))?;
            }
            Command::Reset => self.restart(self.settings.clone())?,
            Command::SetExample(name) => {
                let Some(settings) = Settings::for_example(&name) else {
                    return Err(SessionError::UnknownExample(name));
                };
                self.restart(settings)?;
            }
            Command::SetH0(h0) => {
                if !(h0.is_finite() && h0 > 0.0) {
                    return Err(SessionError::BadValue {
                        name: "h0",
                        value: h0,
                        why: "must be a positive number",
                    });
                }
                let mut c = self.settings.clone();
                c.h0 = h0;
                self.restart(c)?;
            }
            Command::SetSize(size) => {
                let mut c = self.settings.clone();
                c.size = size;
                self.restart(c)?;
            }
            Command::SetSeed(seed) => {
                let mut c = self.settings.clone();
                c.seed = seed;
                self.restart(c)?;
            }
            Command::SetAlpha(alpha) => {
                if !(alpha.is_finite() && alpha > 0.0) {
                    return Err(SessionError::BadValue {
                        name: "α",
                        value: alpha,
                        why: "must be > 0",
                    });
                }
                self.settings.alpha = alpha;
                if self.settings.is_geometric() {
                    self.send(Msg::Alpha(alpha))?;
                }
            }
            Command::SetQMin(q_min) => {
                if !(0.0..1.0).contains(&q_min) {
                    return Err(SessionError::BadValue {
                        name: "q_min",
                        value: q_min,
                        why: "must be in [0, 1)",
                    });
                }
                self.settings.q_min = q_min;
                self.send(Msg::QMin(q_min))?;
            }
            Command::SetForce(force) => {
                self.settings.force = force;
                self.send(Msg::Force(force))?;
            }
            Command::SetKeepFixed(keep) => self.settings.keep_fixed = keep,
            Command::MoveFixed { from, to } => {
                let i = self.fixed_index(from).ok_or(SessionError::NoFixedPoint {
                    x: from.x,
                    y: from.y,
                })?;
                self.check_fixed(to, Some(i))?;
                self.send(Msg::MoveFixed(i, to))?;
                self.settings.file.fixed[i] = [to.x, to.y];
            }
            Command::AddFixed(p) => {
                self.check_fixed(p, None)?;
                self.send(Msg::AddFixed(p))?;
                self.settings.file.fixed.push([p.x, p.y]);
            }
            Command::RemoveFixed(p) => {
                let i = self
                    .fixed_index(p)
                    .ok_or(SessionError::NoFixedPoint { x: p.x, y: p.y })?;
                if self.building.is_some() {
                    return Err(SessionError::Cancelled(
                        "editing fixed points while the new mesh is built is",
                    ));
                }
                self.send(Msg::RemoveFixed(i))?;
                self.settings.file.fixed.remove(i);
            }
            Command::SetDistance(text) => {
                let mut c = self.settings.clone();
                if text.trim().is_empty() {
                    c.distance = None;
                    c.bbox = None;
                } else {
                    let e =
                        Expression::distance(&text).map_err(|error| SessionError::Expression {
                            field: Field::Distance,
                            error,
                        })?;
                    let shape = Shape::Expr(e.clone());
                    // The box follows the domain: searched from the box in use.
                    let b = domain_box::search_bbox(&shape, c.bbox())?;
                    if c.keep_fixed {
                        c.file.fixed.retain(|p| {
                            shape.distance(DVec2::new(p[0], p[1])) <= 0.0 && b.contains((*p).into())
                        });
                    } else {
                        c.file.fixed.clear();
                    }
                    c.distance = Some(e);
                    c.bbox = Some(b);
                }
                self.restart(c)?;
            }
            Command::SetSizeExpr(text) => {
                let mut c = self.settings.clone();
                c.size_expr = if text.trim().is_empty() {
                    None
                } else {
                    Some(
                        Expression::size(&text).map_err(|error| SessionError::Expression {
                            field: Field::Size,
                            error,
                        })?,
                    )
                };
                self.restart(c)?;
            }
            Command::SetBBox(b) => {
                if let Some(b) = b {
                    let ok = b.min.iter().chain(&b.max).all(|v| v.is_finite())
                        && b.min[0] < b.max[0]
                        && b.min[1] < b.max[1];
                    if !ok {
                        return Err(SessionError::BadBox([
                            b.min[0], b.max[0], b.min[1], b.max[1],
                        ]));
                    }
                }
                let mut c = self.settings.clone();
                c.bbox = b;
                self.restart(c)?;
            }
            Command::Open(settings) | Command::Restore(settings) => self.restart(*settings)?,
            Command::SetDrawing(drawing) => self.set_drawing(*drawing, false, None)?,
            Command::DragDrawing(drawing) => self.set_drawing(*drawing, true, None)?,
            Command::ImportDrawing(drawing, name) => {
                self.set_drawing(*drawing, false, Some(name))?
            }
            Command::RenameDrawing(drawing) => self.rename_drawing(*drawing)?,
        }
        Ok(())
    }

    /// [`Command::SetDrawing`] and [`Command::DragDrawing`] (`live`: through
    /// `Mesher::set_geometry` when the running scene is a drawing).
    ///
    /// `fresh` (an import, with the scene's new name): the drawing replaces the scene as if
    /// it were no drawing.
    fn set_drawing(
        &mut self,
        drawing: Drawing,
        live: bool,
        fresh: Option<String>,
    ) -> Result<(), SessionError> {
        // Live from the first iteration on (`set_geometry` keeps the nodes of a mesher that
        // has made no step yet).
        let live =
            live && self.settings.is_drawing() && self.meta.is_some() && self.building.is_none();
        let mut c = self.settings.clone();
        if drawing.primitives.is_empty() {
            // The empty drawing: no scene until a primitive is drawn.
            c.distance = None;
            c.size_expr = None;
            c.bbox = None;
            c.size = SizeChoice::Uniform;
            c.file.size = SizeSpec::Uniform;
            c.file.fixed.clear();
            c.file.description.clear();
            c.example = fresh.unwrap_or_else(|| "drawing".into());
            c.file.drawing = Some(drawing);
            self.clear(c);
            return Ok(());
        }
        if !c.is_drawing() || fresh.is_some() || c.is_empty_drawing() {
            // A new drawing replaces the scene: its own size, no typed functions.
            c.distance = None;
            c.size_expr = None;
            c.bbox = None;
            c.size = SizeChoice::Uniform;
            c.file.size = SizeSpec::Uniform;
            c.file.fixed.clear();
            let b = drawing.bbox().map_err(|e| {
                SessionError::Scene(SceneError::Invalid {
                    path: "drawing".into(),
                    message: e.to_string(),
                    position: None,
                })
            })?;
            let s = b.size();
            c.h0 = proposed_h0(s.x, s.y);
            c.file.h0 = c.h0;
            c.example = fresh.unwrap_or_else(|| "drawing".into());
            // The old scene's words are not the drawing's.
            c.file.description.clear();
        }
        c.file.h0 = c.h0;
        c.file.set_drawing(drawing)?;
        let shape = c.file.geometry.clone();
        c.file
            .fixed
            .retain(|p| shape.distance(DVec2::new(p[0], p[1])) <= 0.0);
        if live {
            let scene = c.scene()?;
            let meta = Meta::of(&scene);
            self.send(Msg::SetGeometry(Box::new(scene)))?;
            self.meta = Some(meta);
            self.settings = c;
            Ok(())
        } else {
            self.restart(c)
        }
    }

    /// [`Command::RenameDrawing`].
    fn rename_drawing(&mut self, drawing: Drawing) -> Result<(), SessionError> {
        let same = self.settings.is_drawing()
            && self.meta.is_some()
            && self.building.is_none()
            && self.settings.file.drawing.as_ref().is_some_and(|d| {
                d.formula == drawing.formula
                    && d.primitives.len() == drawing.primitives.len()
                    && d.primitives.iter().zip(&drawing.primitives).all(|(a, b)| {
                        a.label == b.label && a.shape == b.shape && a.angle == b.angle && a.h == b.h
                    })
            });
        if !same {
            return self.set_drawing(drawing, false, None);
        }
        let mut c = self.settings.clone();
        c.file.set_drawing(drawing)?;
        let scene = c.scene()?;
        self.send(Msg::Rename(scene.geometry.clone()))?;
        if let Some(m) = &mut self.meta {
            m.geometry = scene.geometry;
        }
        self.settings = c;
        Ok(())
    }

    /// The box the domain fits in, for the panel's "Fit box to domain": from the geometry
    /// tree where known, else searched from the box in use.
    pub fn fitted_bbox(&self) -> Result<BBox, DomainBoxError> {
        domain_box::domain_box(&self.settings.geometry(), self.settings.bbox())
    }

    /// Where the domain runs out of its bounding box (a point on the box's side with d < 0),
    /// if it does: the mesh is then cut off at the box.
    pub fn domain_leaves_box(&self) -> Option<DVec2> {
        self.meta.as_ref()?.leaves_box
    }

    /// The current settings (those of the restart in progress, if one is).
    pub fn settings(&self) -> &Settings {
        &self.settings
    }
    /// The last error (a refused edit, a failed restart or step), if any.
    pub fn error(&self) -> Option<&SessionError> {
        self.error
            .as_ref()
            .or_else(|| self.snap.as_ref().and_then(|s| s.error.as_ref()))
    }
    /// Whether a mesher runs (a snapshot of it arrived).
    pub fn has_mesh(&self) -> bool {
        self.meta.is_some() && self.snap.as_ref().is_some_and(|s| !s.points.is_empty())
    }
    /// Whether a restart is waiting for its mesher.
    pub fn building(&self) -> bool {
        self.building.is_some()
    }
    /// Every step since the last restart.
    pub fn history(&self) -> &[HistoryPoint] {
        &self.history
    }
    /// The quality of every triangle shown (the refined mesh's when there is one): the data
    /// of the histogram.
    pub fn qualities(&self) -> &[f64] {
        match &self.snap {
            Some(s) => s.refined.as_ref().map_or(&s.qualities, |r| &r.qualities),
            None => &[],
        }
    }
    /// The refined mesh shown instead of the mesher's, if any.
    pub fn refined(&self) -> Option<&Refined> {
        self.snap.as_ref()?.refined.as_deref()
    }
    /// What the viewport shows (`None` before the first mesher).
    pub fn shown(&self) -> Option<Shown<'_>> {
        let s = self.snap.as_ref()?;
        let meta = self.meta.as_ref()?;
        Some(match &s.refined {
            Some(r) => Shown {
                points: &r.mesh.points,
                triangles: &r.mesh.triangles,
                edges: &r.mesh.edges,
                n_fixed: r.mesh.n_fixed,
                medial_axis: &s.medial_axis,
                bbox: meta.bbox,
                h0: meta.h0,
                qualities: &r.qualities,
            },
            None => Shown {
                points: &s.points,
                triangles: &s.triangles,
                edges: &s.edges,
                n_fixed: s.n_fixed,
                medial_axis: &s.medial_axis,
                bbox: meta.bbox,
                h0: meta.h0,
                qualities: &s.qualities,
            },
        })
    }
    /// The GPU-ready buffers of what is shown, built on the worker.
    pub fn layer(&self) -> Arc<MeshLayer> {
        self.snap
            .as_ref()
            .map_or_else(|| self.empty.clone(), |s| s.layer.clone())
    }
    /// The medial-axis points of the size function.
    pub fn medial_axis(&self) -> Arc<Vec<DVec2>> {
        self.snap
            .as_ref()
            .map_or_else(|| self.no_points.clone(), |s| s.medial_axis.clone())
    }
    /// The running scene's bounding box.
    pub fn bbox(&self) -> Option<BBox> {
        self.meta.as_ref().map(|m| m.bbox)
    }
    /// The histogram of [`Session::qualities`] ([`HISTOGRAM_BINS`] bins over `[0, 1]`).
    pub fn histogram(&self) -> Histogram {
        self.snap.as_ref().map_or_else(
            || Histogram::new(&[], HISTOGRAM_BINS),
            |s| s.histogram.clone(),
        )
    }
    /// How many triangles are below q_min now.
    pub fn count_below_q_min(&self) -> usize {
        QualityStats::count_below(self.qualities(), self.settings.q_min)
    }
    /// Statistics of [`Session::qualities`].
    pub fn quality_stats(&self) -> QualityStats {
        self.snap
            .as_ref()
            .map_or_else(|| QualityStats::of(&[]), |s| s.stats.clone())
    }
    /// Grows whenever what is drawn could have changed (a new snapshot).
    pub fn version(&self) -> u64 {
        self.version
    }
    /// How many times the session (re)started from Step 0.
    pub fn restarts(&self) -> u64 {
        self.restarts
    }
    /// A running average of the milliseconds per step.
    pub fn step_ms(&self) -> f64 {
        self.snap.as_ref().map_or(0.0, |s| s.step_ms)
    }
    /// Where the worker's time went since the running mesher was built (as of the last
    /// snapshot: the snapshot being made is not in it).
    pub fn worker_times(&self) -> worker::WorkerTimes {
        self.snap
            .as_ref()
            .map_or_else(Default::default, |s| s.times)
    }
    /// Iterations so far (0 before the first step or without a mesher).
    pub fn iteration(&self) -> usize {
        self.snap.as_ref().map_or(0, |s| s.iteration)
    }
    /// Retriangulations so far.
    pub fn retriangulations(&self) -> usize {
        self.snap.as_ref().map_or(0, |s| s.retriangulations)
    }
    /// Nodes of the mesher.
    pub fn node_count(&self) -> usize {
        self.snap.as_ref().map_or(0, |s| s.points.len())
    }
    /// Milliseconds the worker took from the restart (Step 0) to the end of the run, once it
    /// ended (what `kmg mesh` reports as its time).
    pub fn run_ms(&self) -> Option<f64> {
        self.snap.as_ref().and_then(|s| s.run_ms)
    }
    /// Whether the run converged.
    pub fn converged(&self) -> bool {
        self.snap.as_ref().is_some_and(|s| s.converged)
    }
    /// Whether the run is over (or cannot run).
    pub fn finished(&self) -> bool {
        self.snap.as_ref().is_none_or(|s| s.finished) || self.error().is_some()
    }
    /// The event of the last step, in words, with the stage of the run (coarse levels,
    /// smoothing, quality polish) after it.
    pub fn last_event_text(&self) -> String {
        let Some(snap) = self.snap.as_ref() else {
            return "Step 0: initial nodes, not yet triangulated".to_owned();
        };
        let event = match snap.last_event {
            None => "Step 0: initial nodes, not yet triangulated".to_owned(),
            Some(e) => describe(e),
        };
        if snap.stage.is_empty() {
            event
        } else {
            format!("{event} — {}", snap.stage)
        }
    }
}

/// A [`StepEvent`] in words.
pub fn describe(event: StepEvent) -> String {
    match event {
        StepEvent::Moved {
            tolp,
            retriangulated: true,
        } => format!("retriangulated (Delaunay), then moved the nodes: tolp = {tolp:.2e}"),
        StepEvent::Moved { tolp, .. } => format!("moved the nodes: tolp = {tolp:.2e}"),
        StepEvent::EdgesSplit { count } => {
            format!("split {count} long edges at their midpoints; retriangulating next")
        }
        StepEvent::Resized { added, removed } => format!(
            "the size function changed: {added} nodes added, {removed} merged; retriangulating next"
        ),
        StepEvent::NodesOutside { count } => {
            format!("converged, but {count} nodes were outside the domain: brought back")
        }
        StepEvent::NegativeArea { count } => {
            format!("converged, but {count} triangles were inverted: retriangulating")
        }
        StepEvent::QualityFix { triangles, worst_q } => format!(
            "quality fix: {triangles} triangles below q_min (worst q = {worst_q:.3}) collapsed to \
             their centres; smoothing again"
        ),
        StepEvent::LevelRefined { level, of, nodes } => format!(
            "refined each triangle into 4: level {level} of {of} starts from {nodes} nodes (the \
             coarse nodes and edge midpoints)"
        ),
        StepEvent::Converged => "converged: every triangle has q ≥ q_min".to_owned(),
        StepEvent::IterationLimit => "stopped at the iteration limit (not converged)".to_owned(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const WAIT: Duration = Duration::from_secs(120);

    fn disc() -> Session {
        let mut s = Session::for_example("disc").unwrap();
        assert!(s.wait_idle(WAIT));
        assert!(s.has_mesh(), "{:?}", s.error());
        s
    }

    /// The disc on the paper's schedule, whose Step 0 builds the whole grid at h0 (the
    /// multilevel start builds only its coarsest level's, too quickly to be caught running).
    fn disc_paper() -> Session {
        let mut settings = Settings::for_example("disc").unwrap();
        settings.file.params.schedule = kmg_core::mesher::Schedule::Paper;
        let mut s = Session::new(settings);
        assert!(s.wait_idle(WAIT));
        assert!(s.has_mesh(), "{:?}", s.error());
        s
    }

    #[test]
    fn steps_and_live_edits_reach_the_worker_and_come_back_in_snapshots() {
        let mut s = disc();
        assert_eq!(s.iteration(), 0);
        s.add_steps(5);
        assert!(s.wait_idle(WAIT));
        assert_eq!(s.iteration(), 5);
        let its: Vec<usize> = s.history().iter().map(|h| h.iteration).collect();
        assert_eq!(its, vec![1, 2, 3, 4, 5]);
        let restarts = s.restarts();
        s.apply(Command::SetQMin(0.6)).unwrap();
        assert!(s.sync(WAIT));
        assert_eq!(s.with_mesher(|m| m.scene().params.q_min).unwrap(), 0.6);
        assert_eq!(s.restarts(), restarts, "q_min restarted");
        assert_eq!(s.undo_label(), Some("q_min"));
        // The snapshot is the mesher's state: same nodes.
        let pts = s.with_mesher(|m| m.points().to_vec()).unwrap();
        assert_eq!(s.shown().unwrap().points, &pts[..]);
        // A fixed point outside is refused on the UI side, with the mesher's words.
        let e = s
            .apply(Command::AddFixed(DVec2::new(5.0, 0.0)))
            .unwrap_err();
        assert!(matches!(e, SessionError::FixedOutside { .. }), "{e:?}");
        let mut fixed = s.fixed_points();
        s.apply(Command::AddFixed(DVec2::new(0.1, 0.2))).unwrap();
        assert!(s.sync(WAIT));
        fixed.push(DVec2::new(0.1, 0.2));
        assert_eq!(s.with_mesher(|m| m.scene().fixed.clone()).unwrap(), fixed);
        assert_eq!(s.fixed_points(), fixed);
        s.set_run(Run::Full);
        assert!(s.wait_idle(WAIT));
        assert!(s.converged());
        let mesh = s.mesh().unwrap();
        mesh.validate().unwrap();
        assert!(mesh.points.contains(&DVec2::new(0.1, 0.2)));
    }

    #[test]
    fn a_failed_restart_keeps_the_last_mesh_and_its_settings() {
        let mut s = disc();
        let before = s.settings().clone();
        let nodes = s.node_count();
        // Refused before the worker sees it.
        let e = s.apply(Command::SetH0(1e-5)).unwrap_err();
        assert!(matches!(e, SessionError::TooFine { .. }), "{e:?}");
        assert_eq!(s.settings(), &before);
        // Refused by the mesher on its helper: a box that holds none of the disc.
        let far = BBox::new([10.0, 10.0], [11.0, 11.0]);
        s.apply(Command::SetBBox(Some(far))).unwrap();
        assert!(s.wait_idle(WAIT));
        assert!(
            matches!(s.error(), Some(SessionError::Mesh(_))),
            "{:?}",
            s.error()
        );
        assert_eq!(s.settings(), &before, "the failed box was kept");
        assert_eq!(s.undo_label(), None, "the failed edit is in the undo stack");
        assert_eq!(s.node_count(), nodes);
        assert_eq!(s.bbox(), Some(before.bbox()));
    }

    #[test]
    fn cancel_keeps_the_running_mesh() {
        let mut s = disc_paper();
        let before = s.settings().clone();
        let nodes = s.node_count();
        // A grid of about 400 000 points: Step 0 is still at work when the cancel comes.
        s.apply(Command::SetH0(0.003)).unwrap();
        assert!(s.building());
        s.cancel();
        assert!(s.wait_idle(WAIT));
        assert!(
            matches!(s.error(), Some(SessionError::Cancelled(_))),
            "{:?}",
            s.error()
        );
        assert_eq!(s.settings(), &before);
        assert_eq!(s.node_count(), nodes);
        // And it goes on from there.
        s.add_steps(3);
        assert!(s.wait_idle(WAIT));
        assert_eq!(s.iteration(), 3);
    }

    #[test]
    fn a_domain_switch_is_undone_and_redone() {
        let mut s = disc();
        let n0 = s.fixed_points().len();
        s.apply(Command::SetExample("lshape".to_owned())).unwrap();
        assert!(s.wait_idle(WAIT));
        assert_eq!(s.settings().example, "lshape");
        assert_eq!(s.with_mesher(|m| m.n_fixed()).unwrap(), 6);
        assert_eq!(s.undo(), Some("domain"));
        assert!(s.wait_idle(WAIT));
        assert_eq!(s.settings().example, "disc");
        assert_eq!(s.with_mesher(|m| m.n_fixed()).unwrap(), n0);
        assert_eq!(s.redo(), Some("domain"));
        assert!(s.wait_idle(WAIT));
        assert_eq!(s.settings().example, "lshape");
    }

    #[test]
    fn refinement_runs_on_a_helper_and_a_live_edit_drops_it() {
        let mut s = disc();
        s.set_run(Run::Full);
        assert!(s.wait_idle(WAIT));
        let base = s.mesh().unwrap();
        s.apply(Command::Refine(2)).unwrap();
        assert!(s.wait_idle(WAIT));
        let r = s.refined().expect("refined");
        assert_eq!(r.levels, 2);
        r.mesh.validate().unwrap();
        assert_eq!(r.mesh.triangles.len(), 16 * base.triangles.len());
        assert_eq!(s.qualities().len(), r.mesh.triangles.len());
        assert_eq!(s.layer().triangles.len(), 3 * r.mesh.triangles.len());
        // The boundary drawn is the mesh's own: the edges of one triangle only.
        let mut drawn: Vec<[u32; 2]> = crate::gpu_mesh::boundary_edges(&r.mesh.triangles)
            .into_iter()
            .map(|[a, b]| [a.min(b), a.max(b)])
            .collect();
        let mut known: Vec<[u32; 2]> = r
            .mesh
            .boundary_edges
            .iter()
            .map(|&[a, b]| [a.min(b), a.max(b)])
            .collect();
        drawn.sort_unstable();
        known.sort_unstable();
        assert_eq!(drawn, known);
        assert_eq!(s.layer().boundary.len(), known.len());
        s.apply(Command::SetQMin(0.55)).unwrap();
        assert!(s.wait_idle(WAIT));
        assert!(s.refined().is_none());
        let e = s.apply(Command::Refine(12)).unwrap_err();
        assert!(matches!(e, SessionError::TooManyTriangles { .. }), "{e:?}");
    }

    #[test]
    fn a_typed_domain_gets_its_own_box_and_drops_the_fixed_points() {
        let mut s = Session::for_example("lshape").unwrap();
        assert!(s.wait_idle(WAIT));
        assert_eq!(s.fixed_points().len(), 6);
        // A disc of radius 3 about (5, 5): far outside the L-shape's box.
        s.apply(Command::SetDistance(
            "sqrt((x-5)^2 + (y-5)^2) - 3".to_owned(),
        ))
        .unwrap();
        assert!(s.wait_idle(WAIT));
        let b = s.bbox().unwrap();
        assert!(
            b.min[0] < 2.0 && b.max[0] > 8.0 && b.min[1] < 2.0 && b.max[1] > 8.0,
            "{b:?}"
        );
        assert!(s.fixed_points().is_empty());
        assert_eq!(s.domain_leaves_box(), None);
        // Back to the scene's own: its box and (after undo) its fixed points.
        s.undo();
        assert!(s.wait_idle(WAIT));
        assert_eq!(s.bbox().unwrap().min, [-1.0, -2.0]);
        assert_eq!(s.fixed_points().len(), 6);
        // An unbounded typed domain is refused with the search's words.
        let e = s.apply(Command::SetDistance("y".to_owned())).unwrap_err();
        assert!(matches!(e, SessionError::Domain(_)), "{e:?}");
        assert!(e.to_string().contains("no bounding box"), "{e}");
    }

    /// Polls `s` until `done` says so, collecting the progress records seen; at most `WAIT`.
    fn watch(s: &mut Session, mut done: impl FnMut(&Session) -> bool) -> Vec<Progress> {
        let end = Instant::now() + WAIT;
        let mut seen: Vec<Progress> = Vec::new();
        while Instant::now() < end {
            s.poll();
            if let Some(p) = s.progress()
                && seen.last() != Some(&p)
            {
                seen.push(p);
            }
            if done(s) {
                break;
            }
            std::thread::sleep(Duration::from_micros(200));
        }
        seen
    }

    #[test]
    fn refinement_reports_its_progress_and_is_cancelled_inside_a_level() {
        let mut s = disc();
        s.add_steps(3);
        assert!(s.wait_idle(WAIT));
        // To the end: fractions from 0 to 1, never going down, level by level.
        s.apply(Command::Refine(3)).unwrap();
        let seen = watch(&mut s, |s| !s.busy());
        assert!(s.wait_idle(WAIT));
        assert_eq!(s.refined().map(|r| r.levels), Some(3));
        let fractions: Vec<f32> = seen.iter().filter_map(|p| p.fraction).collect();
        assert!(!fractions.is_empty(), "{seen:?}");
        assert!(
            fractions.iter().all(|f| (0.0..=1.0).contains(f)),
            "{fractions:?}"
        );
        assert!(fractions.windows(2).all(|w| w[0] <= w[1]), "{fractions:?}");
        assert!(seen.iter().all(|p| !p.what.is_empty()));
        // Cancelled once it is past the first levels: no refined mesh, the mesher's shown,
        // and the helper's records do not come back after the cancel.
        s.apply(Command::Refine(6)).unwrap();
        let seen = watch(&mut s, |s| {
            s.progress()
                .and_then(|p| p.fraction)
                .is_some_and(|f| f > 0.05)
        });
        assert!(s.progress().is_some(), "{seen:?}");
        s.cancel();
        assert!(s.wait_idle(WAIT));
        assert!(
            matches!(s.error(), Some(SessionError::Cancelled("refinement"))),
            "{:?}",
            s.error()
        );
        assert!(s.refined().is_none());
        let tris = s.with_mesher(|m| m.triangles().to_vec()).unwrap();
        assert_eq!(s.shown().unwrap().triangles, &tris[..]);
        std::thread::sleep(Duration::from_millis(300));
        s.poll();
        assert!(s.progress().is_none(), "{:?}", s.progress());
        s.mesh().unwrap().validate().unwrap();
    }

    #[test]
    fn a_restart_reports_step_0_phases_and_is_cancelled_between_them() {
        let mut s = disc_paper();
        let nodes = s.node_count();
        // A fine grid (about 400 000 points): Step 0 takes a while in a test build.
        s.apply(Command::SetH0(0.003)).unwrap();
        let seen = watch(&mut s, |s| {
            s.progress()
                .and_then(|p| p.fraction)
                .is_some_and(|f| f >= 0.25)
        });
        assert!(
            seen.iter()
                .any(|p| p.what.starts_with("Step 0") && p.fraction.is_some()),
            "{seen:?}"
        );
        s.cancel();
        assert!(s.wait_idle(WAIT));
        assert!(
            matches!(s.error(), Some(SessionError::Cancelled(_))),
            "{:?}",
            s.error()
        );
        assert_eq!(s.node_count(), nodes);
        std::thread::sleep(Duration::from_millis(300));
        s.poll();
        assert!(s.progress().is_none(), "{:?}", s.progress());
        // A restart after it builds and steps.
        s.apply(Command::SetH0(0.15)).unwrap();
        assert!(s.wait_idle(WAIT));
        assert!(s.error().is_none(), "{:?}", s.error());
        s.add_steps(3);
        assert!(s.wait_idle(WAIT));
        assert_eq!(s.iteration(), 3);
    }

    #[test]
    fn a_drawing_drag_is_live_from_the_first_iteration() {
        use kmg_core::drawing::{Primitive, PrimitiveShape};
        let rect = Primitive::new(
            "R1",
            PrimitiveShape::Rectangle {
                min: [0.0, 0.0],
                max: [2.0, 1.0],
            },
        );
        let hole = |x: f64| {
            Primitive::new(
                "C1",
                PrimitiveShape::Circle {
                    center: [x, 0.5],
                    radius: 0.2,
                },
            )
        };
        let drawing = |x: f64| {
            let mut d = Drawing::new(vec![rect.clone(), hole(x)]);
            d.formula = "R1 - C1".to_owned();
            d
        };
        let mut s = disc();
        s.apply(Command::SetDrawing(Box::new(drawing(0.8))))
            .unwrap();
        assert!(s.wait_idle(WAIT));
        assert!(s.settings().is_drawing());
        assert_eq!(s.iteration(), 0);
        let nodes = s.node_count();
        let restarts = s.restarts();
        // Dragged before any step: through set_geometry, no restart.
        s.apply(Command::DragDrawing(Box::new(drawing(1.0))))
            .unwrap();
        assert!(s.sync(WAIT));
        assert_eq!(s.restarts(), restarts, "the drag restarted");
        s.add_steps(40);
        assert!(s.wait_idle(WAIT));
        let m = s.mesh().unwrap();
        let (g, fixed) = s
            .with_mesher(|m| (m.scene().geometry.clone(), m.scene().fixed.clone()))
            .unwrap();
        m.validate_on(&*g, &fixed, false).unwrap();
        // The nodes are kept (not merged away): about as many as before the drag.
        assert!(
            m.points.len() * 2 > nodes && m.points.len() < nodes * 2,
            "{} nodes after the drag, {nodes} before",
            m.points.len()
        );
        // The hole moved: (1.0, 0.5) is outside the domain now, (0.6, 0.5) inside.
        assert!(g.distance(DVec2::new(1.0, 0.5)) > 0.0);
        assert!(g.distance(DVec2::new(0.6, 0.5)) < 0.0);
    }
    #[test]
    fn a_refinement_past_the_memory_limit_is_refused_with_the_estimate() {
        let mut s = disc();
        s.set_run(Run::Full);
        assert!(s.wait_idle(WAIT));
        let mesh = s.mesh().unwrap();
        // The studio's estimate from the snapshot's counts: the core's, computed on the
        // mesh itself, plus the picture; the boundary counted as 2E - 3T is the mesh's.
        assert_eq!(
            2 * mesh.edges.len() - 3 * mesh.triangles.len(),
            mesh.boundary_edges.len()
        );
        let (n, e, t) = (mesh.points.len(), mesh.edges.len(), mesh.triangles.len());
        let needed = refine_memory(n, e, t, 3);
        let extra = (t as u64) * 64 * STUDIO_BYTES_PER_REFINED_TRIANGLE;
        assert_eq!(needed, kmg_core::refine::refine_memory(&mesh, 3) + extra);
        // One byte short of the estimate: refused, naming the estimate and the limit.
        s.set_memory_limit(Some((needed - 1, "a test limit".to_owned())));
        let err = s.apply(Command::Refine(3)).unwrap_err();
        match &err {
            SessionError::Memory(m) => {
                assert_eq!(m.needed, needed);
                assert_eq!(m.limit, needed - 1);
            }
            other => panic!("{other}"),
        }
        let text = err.to_string();
        assert!(
            text.contains("needs about") && text.contains("a test limit"),
            "{text}"
        );
        assert!(text.contains(&format!("{t} triangles 3 times")), "{text}");
        assert!(s.wait_idle(WAIT));
        assert!(s.refined().is_none());
        // At the estimate: accepted, and the refinement is made.
        s.set_memory_limit(Some((needed, "a test limit".to_owned())));
        s.apply(Command::Refine(3)).unwrap();
        assert!(s.wait_idle(WAIT));
        assert_eq!(s.refined().expect("refined").mesh.triangles.len(), 64 * t);
    }

    #[test]
    fn a_lost_named_part_stops_the_run_with_its_name_and_refuses_the_export() {
        use kmg_core::Shape;
        // The boss lies inside the plate: its boundary is nowhere on the domain's.
        let shape = Shape::Union(vec![
            Shape::rectangle(0.0, 1.0, 0.0, 1.0).named("plate"),
            Shape::circle([0.5, 0.5], 0.2).named("boss"),
        ]);
        let file = SceneFile::new(shape, 0.1, BBox::new([0.0, 0.0], [1.0, 1.0]));
        let mut s = Session::new(Settings::from_file("plate", file));
        assert!(s.wait_idle(WAIT));
        s.set_run(Run::Full);
        assert!(s.wait_idle(WAIT));
        match s.error() {
            Some(SessionError::Mesh(kmg_core::MeshError::PartLost { name, .. })) => {
                assert_eq!(name, "boss");
            }
            other => panic!("{other:?}"),
        }
        assert!(s.error().unwrap().to_string().contains("\"boss\""));
        let dir = std::env::temp_dir().join(format!("kmg-lost-part-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("plate.msh");
        s.export(
            path.clone(),
            ExportKind::Mesh(crate::export::ExportOptions::default()),
        )
        .unwrap();
        let end = Instant::now() + WAIT;
        let report = loop {
            s.poll();
            if let Some(r) = s.take_exports().pop() {
                break r;
            }
            assert!(Instant::now() < end, "no export report");
            std::thread::sleep(Duration::from_millis(2));
        };
        let e = report.result.unwrap_err().to_string();
        assert!(e.contains("\"boss\""), "{e}");
        assert!(!path.exists());
        let _ = std::fs::remove_dir_all(&dir);
        // Unnamed, the same domain meshes and exports.
        let shape = Shape::Union(vec![
            Shape::rectangle(0.0, 1.0, 0.0, 1.0),
            Shape::circle([0.5, 0.5], 0.2),
        ]);
        let file = SceneFile::new(shape, 0.1, BBox::new([0.0, 0.0], [1.0, 1.0]));
        let mut s = Session::new(Settings::from_file("plate", file));
        assert!(s.wait_idle(WAIT));
        s.set_run(Run::Full);
        assert!(s.wait_idle(WAIT));
        assert!(s.error().is_none(), "{:?}", s.error());
        s.mesh().unwrap().validate().unwrap();
    }

    #[test]
    fn a_held_session_takes_nothing_until_released() {
        let mut s = Session::new_held(Settings::for_example("disc").unwrap());
        assert!(s.held());
        std::thread::sleep(Duration::from_millis(100));
        s.poll();
        assert!(!s.has_mesh());
        assert_eq!(s.iteration(), 0);
        assert!(s.worker.shared.progress.lock().unwrap().is_none());
        s.release();
        assert!(!s.held());
        assert!(s.wait_idle(WAIT));
        assert!(s.has_mesh(), "{:?}", s.error());
        s.mesh().unwrap().validate().unwrap();
    }
}
