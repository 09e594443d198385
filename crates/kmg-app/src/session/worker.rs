//! The mesher's worker thread (`kmg-mesher`), owned by [`super::Session`].
//!
//! Protocol: the session sends [`Msg`]s numbered by a sequence number; the worker applies them
//! between steps, steps at the pace of the [`Run`] mode (full speed, a rate, a count), and
//! hands back a [`Snapshot`] (positions, triangles, qualities, the latest event, the new
//! history points, the GPU-ready [`MeshLayer`]) through a one-slot mailbox, at most one
//! waiting at a time: a snapshot is only made when the slot is empty (the UI took the last
//! one), after an edit, and when the worker becomes idle. Restarts (`Mesher::new`: Step 0 and
//! the size function) and refinements run on helper threads with a progress record and a
//! cancel flag; the mesher running until then stays.

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, AtomicU32, Ordering};
use std::sync::mpsc::{self, Receiver, RecvTimeoutError, Sender};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use kmg_core::{
    DVec2, ForceLaw, Histogram, Mesh, Mesher, Parallelism, QualityStats, Scene, StepEvent,
    refine_with,
};

use super::error::SessionError;
use super::history::{HISTOGRAM_BINS, HistoryPoint};
use super::refined::{MAX_REFINED_TRIANGLES, Refined};
use crate::export::{ExportError, ExportOptions, export_mesh, export_svg};
use crate::gpu_mesh::Shown;
use crate::gpu_mesh::{MeshLayer, next_version};

/// How the worker steps.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Run {
    /// Only counted steps ([`Msg::Steps`]).
    Paused,
    /// This many steps per second.
    Rate(f64),
    /// As fast as it can, until the run is over.
    Full,
}

/// What is being exported.
#[derive(Clone, Debug, PartialEq)]
pub enum ExportKind {
    /// The mesh with the export options (refinement, order, format).
    Mesh(ExportOptions),
    /// An SVG picture of the mesh.
    Svg,
}

/// A finished export: the files written or why not.
#[derive(Clone, Debug, PartialEq)]
pub struct ExportReport {
    /// The path asked for.
    pub path: PathBuf,
    /// The files written, or the error.
    pub result: Result<Vec<PathBuf>, ExportError>,
}

/// A closure run on the worker's mesher ([`Msg::Query`]).
pub type Query = Box<dyn FnOnce(Option<&Mesher>) + Send>;

/// A message to the worker.
pub enum Msg {
    /// Build a mesher for this scene on a helper thread; it replaces the running one when
    /// built (generation `generation`).
    Start {
        /// The generation the new mesher will have.
        generation: u64,
        /// The scene.
        scene: Box<Scene>,
    },
    /// The helper's answer to [`Msg::Start`].
    Built {
        /// Its generation.
        generation: u64,
        /// The mesher or why not.
        result: Result<Box<Mesher>, SessionError>,
    },
    /// The run mode.
    Run(Run),
    /// This many more steps.
    Steps(usize),
    /// α (live).
    Alpha(f64),
    /// q_min (live).
    QMin(f64),
    /// The force law (live).
    Force(ForceLaw),
    /// Move fixed point `index`.
    MoveFixed(usize, DVec2),
    /// Add a fixed point.
    AddFixed(DVec2),
    /// Remove fixed point `index`.
    RemoveFixed(usize),
    /// Swap the domain between steps (`Mesher::set_geometry`: a drawing edited live).
    SetGeometry(Box<Scene>),
    /// The same domain with other boundary names (`Mesher::rename_boundary`).
    Rename(Arc<dyn kmg_core::Distance>),
    /// Refine the current mesh this many times on a helper thread (0: show the mesher's).
    Refine(usize),
    /// The helper's answer to [`Msg::Refine`].
    Refined {
        /// Which refinement (later ones win).
        token: u64,
        /// The refined mesh or why not.
        result: Result<Arc<Refined>, SessionError>,
    },
    /// Cancel the build or refinement in progress.
    Cancel,
    /// Export the current mesh.
    Export(PathBuf, ExportKind),
    /// Send back the current mesh (`Mesher::mesh`).
    Mesh(Sender<Result<Mesh, SessionError>>),
    /// The display's pixels per point (sizes in the GPU layer).
    PixelsPerPoint(f32),
    /// Run this on the mesher (tests and scripts; the answer goes back on the closure's own
    /// channel).
    Query(Query),
    /// Stop the thread.
    Quit,
}

/// Long work in progress, as the progress bar shows it.
#[derive(Clone, Debug, PartialEq)]
pub struct Progress {
    /// What is being done, in words.
    pub what: String,
    /// How far, from 0 to 1, when known.
    pub fraction: Option<f32>,
    /// When it began.
    pub started: Instant,
}

/// Where the worker's time went since the running mesher was built: its own steps against
/// the snapshots it made for the UI (copies, qualities, the GPU-ready buffers).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WorkerTimes {
    /// Steps made.
    pub steps: usize,
    /// Milliseconds in `Mesher::step`.
    pub step_ms: f64,
    /// Snapshots made.
    pub snapshots: usize,
    /// Milliseconds making them.
    pub snapshot_ms: f64,
}

/// What the worker hands the UI.
#[derive(Clone)]
pub struct Snapshot {
    /// The mesher's generation (a restart makes a new one).
    pub generation: u64,
    /// The last message applied.
    pub seq: u64,
    /// Node positions (fixed points first).
    pub points: Vec<DVec2>,
    /// Triangles.
    pub triangles: Vec<[u32; 3]>,
    /// Unique edges.
    pub edges: Vec<[u32; 2]>,
    /// Fixed points.
    pub n_fixed: usize,
    /// The medial axis of the size function.
    pub medial_axis: Arc<Vec<DVec2>>,
    /// Quality of each triangle.
    pub qualities: Vec<f64>,
    /// Statistics of the shown qualities (the refined mesh's when refined).
    pub stats: QualityStats,
    /// Their histogram.
    pub histogram: Histogram,
    /// Iterations so far.
    pub iteration: usize,
    /// Whether the run converged.
    pub converged: bool,
    /// Whether the run is over.
    pub finished: bool,
    /// The last step's event.
    pub last_event: Option<StepEvent>,
    /// The stage of the run in words (coarse levels, smoothing, polish sweep, done):
    /// `Mesher::stage`.
    pub stage: String,
    /// Retriangulations so far.
    pub retriangulations: usize,
    /// History points since the previous snapshot.
    pub history: Vec<HistoryPoint>,
    /// Running mean of the milliseconds per step.
    pub step_ms: f64,
    /// The worker's time, steps against snapshots.
    pub times: WorkerTimes,
    /// A failed step or refused live edit.
    pub error: Option<SessionError>,
    /// Nothing to do: paused with no steps left, or finished, and no helper at work.
    pub idle: bool,
    /// Counted steps still to do.
    pub pending_steps: usize,
    /// The refined mesh shown instead of the mesher's, if any.
    pub refined: Option<Arc<Refined>>,
    /// The GPU-ready buffers of what is shown.
    pub layer: Arc<MeshLayer>,
    /// Milliseconds from the restart (Step 0) to the end of the run, once it ended.
    pub run_ms: Option<f64>,
    /// How the last restart ended: its generation and whether the mesher was built (an
    /// error or a cancel leaves the previous mesher running).
    pub build_outcome: Option<(u64, Result<(), SessionError>)>,
}

/// The share of the refinement progress bar the levels take (the check, the qualities and the
/// GPU buffers take the rest).
const REFINE_SHARE: f64 = 0.7;

/// The refinement's progress in words, `f` the fraction of the levels' work done (level `k`
/// weighs `4^k`).
fn refine_what(levels: usize, estimate: usize, f: f64) -> String {
    let total: f64 = (1..=levels).map(|k| 4f64.powi(k as i32)).sum();
    let mut done = 0.0;
    let mut level = levels;
    for k in 1..=levels {
        done += 4f64.powi(k as i32);
        if f * total < done - 1e-9 {
            level = k;
            break;
        }
    }
    format!("refining {levels}× to {estimate} triangles: level {level} of {levels}")
}

/// The shared state between the session and its worker.
pub struct Shared {
    /// The newest snapshot not yet taken.
    pub slot: Mutex<Option<Snapshot>>,
    /// Long work in progress.
    pub progress: Mutex<Option<Progress>>,
    /// Finished exports not yet reported.
    pub exports: Mutex<Vec<ExportReport>>,
    /// Called when a snapshot or report is ready (the UI's repaint).
    pub waker: Mutex<Option<Box<dyn Fn() + Send>>>,
    /// Set to cancel the helper at work.
    pub cancel: Mutex<Arc<AtomicBool>>,
}

impl Shared {
    fn new() -> Self {
        Shared {
            slot: Mutex::new(None),
            progress: Mutex::new(None),
            exports: Mutex::new(Vec::new()),
            waker: Mutex::new(None),
            cancel: Mutex::new(Arc::new(AtomicBool::new(false))),
        }
    }

    fn wake(&self) {
        if let Ok(w) = self.waker.lock()
            && let Some(w) = w.as_ref()
        {
            w();
        }
    }
    fn set_progress(&self, p: Option<Progress>) {
        if let Ok(mut s) = self.progress.lock() {
            *s = p;
        }
        self.wake();
    }
    /// A helper's progress, unless it was cancelled (checked under the lock, so that a
    /// cancelled helper cannot put back a record the worker just cleared).
    ///
    /// Only the first record wakes the window (the bar appears at once); later ones are read
    /// at the window's next frame, which comes every [`crate::app::busy_frame_delay`] while
    /// a bar is shown: a wake per record would repaint at full rate and take the cores from
    /// the work whose progress it shows.
    fn helper_progress(&self, cancel: &AtomicBool, p: Progress) {
        let mut first = false;
        if let Ok(mut s) = self.progress.lock() {
            if cancel.load(Ordering::SeqCst) {
                return;
            }
            first = s.is_none();
            *s = Some(p);
        }
        if first {
            self.wake();
        }
    }
}

/// The session's handle on the worker thread.
pub struct Worker {
    tx: Sender<(u64, Msg)>,
    seq: std::sync::atomic::AtomicU64,
    /// The shared mailbox.
    pub shared: Arc<Shared>,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl Worker {
    /// Starts the thread.
    pub fn spawn() -> Self {
        Self::spawn_gated(None)
    }

    /// Starts the thread; with a `gate`, the thread takes no message (they queue, in order)
    /// until something is sent on the gate or its sender is dropped.
    pub fn spawn_gated(gate: Option<Receiver<()>>) -> Self {
        let (tx, rx) = mpsc::channel();
        let shared = Arc::new(Shared::new());
        let s2 = shared.clone();
        let helper_tx = tx.clone();
        let thread = std::thread::Builder::new()
            .name("kmg-mesher".to_owned())
            .spawn(move || {
                if let Some(gate) = gate {
                    let _ = gate.recv();
                }
                State::new(s2, helper_tx).run(rx)
            })
            .ok();
        Self {
            tx,
            seq: std::sync::atomic::AtomicU64::new(0),
            shared,
            thread,
        }
    }

    /// Sends a message; returns its sequence number (`Err` when the thread is gone).
    pub fn send(&self, msg: Msg) -> Result<u64, SessionError> {
        if let Msg::Cancel = msg
            && let Ok(c) = self.shared.cancel.lock()
        {
            c.store(true, Ordering::SeqCst);
        }
        let seq = self.seq.fetch_add(1, Ordering::SeqCst) + 1;
        self.tx
            .send((seq, msg))
            .map_err(|_| SessionError::WorkerGone)?;
        Ok(seq)
    }

    /// The last sequence number sent.
    pub fn seq(&self) -> u64 {
        self.seq.load(Ordering::SeqCst)
    }

    /// Takes the waiting snapshot, if any.
    pub fn take(&self) -> Option<Snapshot> {
        self.shared.slot.lock().ok()?.take()
    }

    /// Whether the thread is still there.
    pub fn alive(&self) -> bool {
        self.thread.as_ref().is_some_and(|t| !t.is_finished())
    }
}

impl Drop for Worker {
    fn drop(&mut self) {
        let _ = self.tx.send((u64::MAX, Msg::Quit));
        if let Ok(c) = self.shared.cancel.lock() {
            c.store(true, Ordering::SeqCst);
        }
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

struct State {
    shared: Arc<Shared>,
    tx: Sender<(u64, Msg)>,
    mesher: Option<Box<Mesher>>,
    generation: u64,
    seq: u64,
    run: Run,
    pending: usize,
    credit: f64,
    last_tick: Instant,
    history: Vec<HistoryPoint>,
    step_ms: f64,
    steps_this_gen: usize,
    times: WorkerTimes,
    error: Option<SessionError>,
    building: Option<u64>,
    refining: Option<u64>,
    /// The cancel flags of the build and the refinement at work (set when superseded or
    /// cancelled).
    build_cancel: Arc<AtomicBool>,
    refine_cancel: Arc<AtomicBool>,
    token: u64,
    refined: Option<Arc<Refined>>,
    medial: Arc<Vec<DVec2>>,
    ppp: Arc<AtomicU32>,
    changed: bool,
    was_idle: bool,
    build_outcome: Option<(u64, Result<(), SessionError>)>,
    /// The progress record goes once the snapshot with the result is out (so that a waiter
    /// that sees no progress finds the result).
    clear_progress: bool,
    build_started: Instant,
    run_started: Instant,
    run_ms: Option<f64>,
    /// Whether the next publication must wake the UI (an edit, a result, the end of a run);
    /// plain steps wait for the UI's own next frame.
    urgent: bool,
}

impl State {
    fn new(shared: Arc<Shared>, tx: Sender<(u64, Msg)>) -> Self {
        Self {
            shared,
            tx,
            mesher: None,
            generation: 0,
            seq: 0,
            run: Run::Paused,
            pending: 0,
            credit: 0.0,
            last_tick: Instant::now(),
            history: Vec::new(),
            step_ms: 0.0,
            steps_this_gen: 0,
            times: WorkerTimes::default(),
            error: None,
            building: None,
            refining: None,
            build_cancel: Arc::new(AtomicBool::new(false)),
            refine_cancel: Arc::new(AtomicBool::new(false)),
            token: 0,
            refined: None,
            medial: Arc::new(Vec::new()),
            ppp: Arc::new(AtomicU32::new(1.0f32.to_bits())),
            changed: false,
            was_idle: false,
            build_outcome: None,
            clear_progress: false,
            build_started: Instant::now(),
            run_started: Instant::now(),
            run_ms: None,
            urgent: false,
        }
    }

    fn can_step(&self) -> bool {
        self.error.is_none() && self.mesher.as_ref().is_some_and(|m| !m.finished())
    }

    fn wants_step(&self) -> bool {
        self.can_step()
            && (self.pending > 0
                || self.run == Run::Full
                || matches!(self.run, Run::Rate(_)) && self.credit >= 1.0)
    }

    fn idle(&self) -> bool {
        self.building.is_none()
            && self.refining.is_none()
            && !(self.can_step() && (self.pending > 0 || self.run != Run::Paused))
    }

    fn run(mut self, rx: Receiver<(u64, Msg)>) {
        loop {
            self.tick_credit();
            // Wait for a message unless there is a step to do.
            let first = if self.wants_step() {
                match rx.try_recv() {
                    Ok(m) => Some(m),
                    Err(mpsc::TryRecvError::Empty) => None,
                    Err(mpsc::TryRecvError::Disconnected) => return,
                }
            } else if let (Run::Rate(rate), true) = (self.run, self.can_step()) {
                let wait = ((1.0 - self.credit) / rate.max(1e-3)).clamp(0.0005, 0.25);
                match rx.recv_timeout(Duration::from_secs_f64(wait)) {
                    Ok(m) => Some(m),
                    Err(RecvTimeoutError::Timeout) => None,
                    Err(RecvTimeoutError::Disconnected) => return,
                }
            } else {
                match rx.recv() {
                    Ok(m) => Some(m),
                    Err(_) => return,
                }
            };
            let mut got = first.is_some();
            let mut next = first;
            while let Some((seq, msg)) = next {
                if let Msg::Quit = msg {
                    return;
                }
                if seq != 0 {
                    self.seq = self.seq.max(seq);
                }
                self.handle(msg);
                next = rx.try_recv().ok();
            }
            if got {
                self.changed = true;
            }
            if self.wants_step() {
                self.step();
                got = true;
            }
            let idle = self.idle();
            self.urgent = self.changed || (idle && !self.was_idle);
            let force = (got && self.changed_needs_show()) || (idle && !self.was_idle);
            self.was_idle = idle;
            if force || (got && self.slot_empty()) {
                self.publish();
            }
        }
    }

    fn changed_needs_show(&self) -> bool {
        // Edits and restarts are shown at once; plain steps only when the UI took the last
        // snapshot.
        self.changed
    }

    fn slot_empty(&self) -> bool {
        self.shared
            .slot
            .lock()
            .map(|s| s.is_none())
            .unwrap_or(false)
    }

    fn tick_credit(&mut self) {
        let now = Instant::now();
        let dt = (now - self.last_tick).as_secs_f64();
        self.last_tick = now;
        if let Run::Rate(rate) = self.run {
            // At most a quarter second of steps owed, so a slow step does not cause a burst.
            self.credit = (self.credit + dt * rate).min(1.0 + 0.25 * rate);
        }
    }

    fn live<T>(
        &mut self,
        f: impl FnOnce(&mut Mesher) -> Result<T, kmg_core::MeshError>,
    ) -> Option<T> {
        let m = self.mesher.as_mut()?;
        match f(m) {
            Ok(v) => {
                self.error = None;
                self.unrefine();
                Some(v)
            }
            Err(e) => {
                self.error = Some(SessionError::Mesh(e));
                None
            }
        }
    }

    fn unrefine(&mut self) {
        self.refined = None;
        self.refining = None;
    }

    fn handle(&mut self, msg: Msg) {
        match msg {
            Msg::Quit => {}
            Msg::Start { generation, scene } => {
                self.building = Some(generation);
                self.build_started = Instant::now();
                self.pending = 0;
                // A build still at work is superseded: it stops at its next check.
                self.build_cancel.store(true, Ordering::SeqCst);
                let cancel = self.fresh_cancel();
                self.build_cancel = cancel.clone();
                let tx = self.tx.clone();
                let shared = self.shared.clone();
                let nodes_hint = {
                    let s = scene.bbox.size();
                    (s.x * s.y / (scene.h0 * scene.h0 * 0.866)).max(0.0) as u64
                };
                let started = Instant::now();
                let what = move |phase: &str| {
                    format!("Step 0 ({nodes_hint} grid points at most): {phase}")
                };
                shared.set_progress(Some(Progress {
                    what: what("starting"),
                    fraction: Some(0.0),
                    started,
                }));
                let spawned = std::thread::Builder::new()
                    .name("kmg-build".to_owned())
                    .spawn(move || {
                        let (c2, s2) = (cancel.clone(), shared.clone());
                        let result =
                            Mesher::new_cancellable(*scene, cancel.clone(), move |ph, f| {
                                s2.helper_progress(
                                    &c2,
                                    Progress {
                                        what: what(ph.what()),
                                        fraction: Some(f as f32),
                                        started,
                                    },
                                );
                            })
                            .map(Box::new)
                            .map_err(SessionError::Mesh);
                        if !cancel.load(Ordering::SeqCst) {
                            let _ = tx.send((0, Msg::Built { generation, result }));
                        }
                    });
                if spawned.is_err() {
                    self.building = None;
                    self.error = Some(SessionError::WorkerGone);
                }
            }
            Msg::Built { generation, result } => {
                if self.building != Some(generation) {
                    return; // cancelled or superseded
                }
                self.building = None;
                self.clear_progress = true;
                match result {
                    Ok(m) => {
                        self.mesher = Some(m);
                        self.run_started = self.build_started;
                        self.run_ms = None;
                        self.generation = generation;
                        self.build_outcome = Some((generation, Ok(())));
                        self.history.clear();
                        self.steps_this_gen = 0;
                        self.step_ms = 0.0;
                        self.times = WorkerTimes::default();
                        self.error = None;
                        self.credit = 0.0;
                        self.unrefine();
                        self.medial = Arc::new(
                            self.mesher
                                .as_ref()
                                .map(|m| m.medial_axis().to_vec())
                                .unwrap_or_default(),
                        );
                    }
                    Err(e) => {
                        // The running mesher stays; the session puts its settings back.
                        self.build_outcome = Some((generation, Err(e)));
                    }
                }
            }
            Msg::Run(run) => {
                if run != self.run {
                    self.credit = 0.0;
                }
                self.run = run;
            }
            Msg::Steps(n) => self.pending = self.pending.saturating_add(n),
            Msg::Alpha(a) => {
                if self.live(|m| m.set_alpha(a)).is_some() {
                    self.medial = Arc::new(
                        self.mesher
                            .as_ref()
                            .map(|m| m.medial_axis().to_vec())
                            .unwrap_or_default(),
                    );
                }
            }
            Msg::QMin(q) => {
                self.live(|m| m.set_q_min(q));
            }
            Msg::Force(f) => {
                self.live(|m| {
                    m.set_force(f);
                    Ok(())
                });
            }
            Msg::MoveFixed(i, p) => {
                self.live(|m| m.move_fixed_point(i, p));
            }
            Msg::AddFixed(p) => {
                self.live(|m| m.add_fixed_point(p));
            }
            Msg::RemoveFixed(i) => {
                self.live(|m| m.remove_fixed_point(i));
            }
            Msg::SetGeometry(scene) => {
                if self.live(|m| m.set_geometry(*scene)).is_some() {
                    // The new domain has no triangulation until the next step (and a resize
                    // takes a few): step until there is one, so that every snapshot of a drag
                    // shows a mesh. These steps leave counted steps and the rate alone.
                    let (pending, credit) = (self.pending, self.credit);
                    for _ in 0..12 {
                        if self
                            .mesher
                            .as_ref()
                            .is_none_or(|m| !m.triangles().is_empty())
                        {
                            break;
                        }
                        self.step();
                    }
                    (self.pending, self.credit) = (pending, credit);
                }
            }
            Msg::Rename(geometry) => {
                self.live(|m| m.rename_boundary(geometry));
            }
            Msg::Refine(levels) => self.start_refine(levels),
            Msg::Refined { token, result } => {
                if self.refining != Some(token) {
                    return;
                }
                self.refining = None;
                self.clear_progress = true;
                match result {
                    Ok(r) => self.refined = Some(r),
                    Err(e) => self.error = Some(e),
                }
            }
            Msg::Cancel => {
                self.build_cancel.store(true, Ordering::SeqCst);
                self.refine_cancel.store(true, Ordering::SeqCst);
                if let Some(generation) = self.building.take() {
                    let e = SessionError::Cancelled("building the new mesh");
                    self.build_outcome = Some((generation, Err(e)));
                }
                if self.refining.take().is_some() {
                    self.error = Some(SessionError::Cancelled("refinement"));
                }
                self.shared.set_progress(None);
                self.pending = 0;
                self.run = Run::Paused;
            }
            Msg::Export(path, kind) => {
                let result = match &self.mesher {
                    None => Err(ExportError::NoMesher),
                    Some(m) => match kind {
                        ExportKind::Mesh(opts) => export_mesh(m, &path, &opts),
                        ExportKind::Svg => export_svg(m, &path),
                    },
                };
                if let Ok(mut v) = self.shared.exports.lock() {
                    v.push(ExportReport { path, result });
                }
                self.shared.wake();
            }
            Msg::Mesh(reply) => {
                let r = match &self.mesher {
                    Some(m) => m.mesh().map_err(SessionError::Mesh),
                    None => Err(SessionError::NoMesh),
                };
                let _ = reply.send(r);
            }
            Msg::Query(f) => f(self.mesher.as_deref()),
            Msg::PixelsPerPoint(ppp) => {
                self.ppp.store(ppp.to_bits(), Ordering::Relaxed);
            }
        }
    }

    fn fresh_cancel(&self) -> Arc<AtomicBool> {
        let c = Arc::new(AtomicBool::new(false));
        if let Ok(mut slot) = self.shared.cancel.lock() {
            *slot = c.clone();
        }
        c
    }

    fn start_refine(&mut self, levels: usize) {
        self.unrefine();
        if levels == 0 {
            return;
        }
        let Some(m) = &self.mesher else {
            self.error = Some(SessionError::NoMesh);
            return;
        };
        // The mesh as `kmg mesh` returns it: refused when a named part is lost.
        let base = match m.result() {
            Ok(r) => r.mesh,
            Err(e) => {
                self.error = Some(SessionError::Mesh(e));
                return;
            }
        };
        let estimate = base
            .triangles
            .len()
            .saturating_mul(4usize.saturating_pow(levels.min(30) as u32));
        if estimate > MAX_REFINED_TRIANGLES {
            self.error = Some(SessionError::TooManyTriangles {
                levels,
                estimate,
                limit: MAX_REFINED_TRIANGLES,
            });
            return;
        }
        self.token += 1;
        let token = self.token;
        self.refining = Some(token);
        let geometry = m.scene().geometry.clone();
        let bbox = m.scene().bbox;
        let h0 = m.scene().h0;
        let medial = self.medial.clone();
        self.refine_cancel.store(true, Ordering::SeqCst);
        let cancel = self.fresh_cancel();
        self.refine_cancel = cancel.clone();
        let tx = self.tx.clone();
        let shared = self.shared.clone();
        let ppp = self.ppp.clone();
        let started = Instant::now();
        shared.set_progress(Some(Progress {
            what: refine_what(levels, estimate, 0.0),
            fraction: Some(0.0),
            started,
        }));
        let spawned = std::thread::Builder::new()
            .name("kmg-refine".to_owned())
            .spawn(move || {
                // The levels take the first REFINE_SHARE of the bar, the check, the
                // qualities and the GPU buffers the rest.
                let shown_percent = AtomicU32::new(0);
                let report = |f: f64, what: &dyn Fn() -> String| {
                    let percent = (100.0 * f).floor().clamp(0.0, 100.0) as u32;
                    // At most one record per percent (the hook runs every 32 768 triangles,
                    // from several threads).
                    if shown_percent.fetch_max(percent + 1, Ordering::Relaxed) <= percent {
                        shared.helper_progress(
                            &cancel,
                            Progress {
                                what: what(),
                                fraction: Some(f as f32),
                                started,
                            },
                        );
                    }
                    !cancel.load(Ordering::Relaxed)
                };
                let t_refine = Instant::now();
                let Some(mesh) = refine_with(&base, &*geometry, levels, Parallelism::Rayon, &|f| {
                    report(REFINE_SHARE * f, &|| refine_what(levels, estimate, f))
                }) else {
                    return;
                };
                drop(base);
                if !report(REFINE_SHARE, &|| {
                    "checking the refined mesh, building the picture".to_owned()
                }) {
                    return;
                }
                let refine_ms = t_refine.elapsed().as_secs_f64() * 1e3;
                // One check of the final mesh (the levels are not checked one by one), on
                // a thread of its own while the qualities and the GPU buffers are built.
                let (valid, built, check_ms, build_ms) = std::thread::scope(|scope| {
                    let check = scope.spawn(|| {
                        let t = Instant::now();
                        (mesh.validate(), t.elapsed().as_secs_f64() * 1e3)
                    });
                    let t = Instant::now();
                    let built = Self::build_refined(&mesh, &medial, bbox, h0, &ppp);
                    let build_ms = t.elapsed().as_secs_f64() * 1e3;
                    let (valid, check_ms) = check.join().unwrap_or_else(|_| {
                        let e = "the check of the refined mesh panicked";
                        (Err(kmg_core::InvalidMesh(e.into())), 0.0)
                    });
                    (valid, built, check_ms, build_ms)
                });
                if !report(1.0, &|| "done".to_owned()) {
                    return;
                }
                let result = valid.map_err(SessionError::Invalid).map(|()| {
                    let (qualities, layer) = built;
                    Arc::new(Refined {
                        levels,
                        stats: QualityStats::of(&qualities),
                        histogram: Histogram::new(&qualities, HISTOGRAM_BINS),
                        mesh,
                        qualities,
                        layer: Arc::new(layer),
                        times_ms: [refine_ms, check_ms, build_ms],
                    })
                });
                if !cancel.load(Ordering::SeqCst) {
                    let _ = tx.send((0, Msg::Refined { token, result }));
                }
            });
        if spawned.is_err() {
            self.refining = None;
            self.error = Some(SessionError::WorkerGone);
        }
    }

    /// The qualities and the GPU-ready buffers of a refined mesh.
    fn build_refined(
        mesh: &Mesh,
        medial: &[DVec2],
        bbox: kmg_core::BBox,
        h0: f64,
        ppp: &AtomicU32,
    ) -> (Vec<f64>, MeshLayer) {
        // `Mesh::qualities` in parallel (each triangle its own slot: the same values).
        let qualities: Vec<f64> = {
            use rayon::prelude::*;
            let p = &mesh.points;
            mesh.triangles
                .par_iter()
                .with_min_len(4096)
                .map(|t| {
                    kmg_core::quality::triangle_quality(
                        p[t[0] as usize],
                        p[t[1] as usize],
                        p[t[2] as usize],
                    )
                })
                .collect()
        };
        let shown = Shown {
            points: &mesh.points,
            triangles: &mesh.triangles,
            edges: &mesh.edges,
            n_fixed: mesh.n_fixed,
            medial_axis: medial,
            bbox,
            h0,
            qualities: &qualities,
        };
        let layer = MeshLayer::build_with_boundary(
            shown,
            &mesh.boundary_edges,
            next_version(),
            f32::from_bits(ppp.load(Ordering::Relaxed)),
        );
        (qualities, layer)
    }

    fn step(&mut self) {
        let Some(m) = &mut self.mesher else {
            return;
        };
        self.refined = None;
        let t = Instant::now();
        let retri_before = m.stats().retriangulations;
        match m.step() {
            Ok(event) => {
                let ms = t.elapsed().as_secs_f64() * 1e3;
                self.times.steps += 1;
                self.times.step_ms += ms;
                self.step_ms = if self.steps_this_gen == 0 {
                    ms
                } else {
                    0.8 * self.step_ms + 0.2 * ms
                };
                self.steps_this_gen += 1;
                let tolp = match event {
                    StepEvent::EdgesSplit { .. }
                    | StepEvent::Resized { .. }
                    | StepEvent::IterationLimit => None,
                    _ => Some(m.last_tolp()).filter(|t| t.is_finite()),
                };
                self.history.push(HistoryPoint {
                    iteration: m.iteration(),
                    event,
                    tolp,
                    retriangulated: m.stats().retriangulations > retri_before,
                });
                if matches!(event, StepEvent::Resized { .. }) {
                    self.medial = Arc::new(m.medial_axis().to_vec());
                }
            }
            Err(e) => self.error = Some(SessionError::Mesh(e)),
        }
        if self.pending > 0 {
            self.pending -= 1;
        }
        if let Run::Rate(_) = self.run {
            self.credit = (self.credit - 1.0).max(0.0);
        }
        if let Some(m) = self.mesher.as_ref().filter(|m| m.finished()) {
            self.pending = 0;
            // The run is over: the named-part check of `Mesher::result` (what `kmg mesh`
            // reports and refuses), once; a lost part stops the run with its error.
            if self.error.is_none()
                && let Err(e) = m.result()
            {
                self.error = Some(SessionError::Mesh(e));
            }
            if self.run_ms.is_none() {
                self.run_ms = Some(self.run_started.elapsed().as_secs_f64() * 1e3);
            }
        }
    }

    fn publish(&mut self) {
        let t = Instant::now();
        self.changed = false;
        let idle = self.idle();
        let ppp = f32::from_bits(self.ppp.load(Ordering::Relaxed));
        let mut history = std::mem::take(&mut self.history);
        let snap = match &self.mesher {
            Some(m) => {
                let qualities = m.qualities();
                let scene = m.scene();
                let (stats, histogram, layer) = match &self.refined {
                    Some(r) => (r.stats.clone(), r.histogram.clone(), r.layer.clone()),
                    None => {
                        let shown = Shown {
                            points: m.points(),
                            triangles: m.triangles(),
                            edges: m.edges(),
                            n_fixed: m.n_fixed(),
                            medial_axis: &self.medial,
                            bbox: scene.bbox,
                            h0: scene.h0,
                            qualities: &qualities,
                        };
                        (
                            QualityStats::of(&qualities),
                            Histogram::new(&qualities, HISTOGRAM_BINS),
                            Arc::new(MeshLayer::build(shown, next_version(), ppp)),
                        )
                    }
                };
                Snapshot {
                    generation: self.generation,
                    seq: self.seq,
                    points: m.points().to_vec(),
                    triangles: m.triangles().to_vec(),
                    edges: m.edges().to_vec(),
                    n_fixed: m.n_fixed(),
                    medial_axis: self.medial.clone(),
                    qualities,
                    stats,
                    histogram,
                    iteration: m.iteration(),
                    converged: m.converged(),
                    finished: m.finished(),
                    last_event: m.last_event(),
                    stage: m.stage(),
                    retriangulations: m.stats().retriangulations,
                    history: Vec::new(),
                    step_ms: self.step_ms,
                    times: self.times,
                    error: self.error.clone(),
                    idle,
                    pending_steps: self.pending,
                    refined: self.refined.clone(),
                    layer,
                    build_outcome: self.build_outcome.clone(),
                    run_ms: self.run_ms,
                }
            }
            None => Snapshot {
                generation: self.generation,
                seq: self.seq,
                points: Vec::new(),
                triangles: Vec::new(),
                edges: Vec::new(),
                n_fixed: 0,
                medial_axis: self.medial.clone(),
                qualities: Vec::new(),
                stats: QualityStats::of(&[]),
                histogram: Histogram::new(&[], HISTOGRAM_BINS),
                iteration: 0,
                converged: false,
                finished: true,
                last_event: None,
                stage: String::new(),
                retriangulations: 0,
                history: Vec::new(),
                step_ms: 0.0,
                times: self.times,
                error: self.error.clone(),
                idle,
                pending_steps: self.pending,
                refined: None,
                layer: Arc::new(MeshLayer {
                    version: next_version(),
                    ..MeshLayer::default()
                }),
                build_outcome: self.build_outcome.clone(),
                run_ms: None,
            },
        };
        if let Ok(mut slot) = self.shared.slot.lock() {
            // An unread snapshot's history is kept: the plots miss no step.
            if let Some(old) = slot.take()
                && old.generation == snap.generation
            {
                let mut h = old.history;
                h.append(&mut history);
                history = h;
            }
            *slot = Some(Snapshot { history, ..snap });
        }
        self.times.snapshots += 1;
        self.times.snapshot_ms += t.elapsed().as_secs_f64() * 1e3;
        if std::mem::take(&mut self.clear_progress) {
            self.shared.set_progress(None);
        }
        if std::mem::take(&mut self.urgent) {
            self.shared.wake();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::AtomicUsize;

    #[test]
    fn only_the_first_progress_record_of_a_helper_wakes_the_window() {
        let shared = Shared::new();
        let wakes = Arc::new(AtomicUsize::new(0));
        let w = wakes.clone();
        *shared.waker.lock().unwrap() = Some(Box::new(move || {
            w.fetch_add(1, Ordering::SeqCst);
        }));
        let cancel = AtomicBool::new(false);
        let record = |i: usize| Progress {
            what: format!("record {i}"),
            fraction: Some(i as f32 / 100.0),
            started: Instant::now(),
        };
        for i in 0..100 {
            shared.helper_progress(&cancel, record(i));
        }
        assert_eq!(wakes.load(Ordering::SeqCst), 1);
        // The newest record is the one shown.
        assert_eq!(
            shared.progress.lock().unwrap().as_ref().unwrap().what,
            "record 99"
        );
        // The end wakes; the next job's first record wakes again.
        shared.set_progress(None);
        assert_eq!(wakes.load(Ordering::SeqCst), 2);
        shared.helper_progress(&cancel, record(0));
        shared.helper_progress(&cancel, record(1));
        assert_eq!(wakes.load(Ordering::SeqCst), 3);
        // A cancelled helper puts nothing back and wakes nobody.
        shared.set_progress(None);
        cancel.store(true, Ordering::SeqCst);
        shared.helper_progress(&cancel, record(2));
        assert!(shared.progress.lock().unwrap().is_none());
        assert_eq!(wakes.load(Ordering::SeqCst), 4);
    }
}
