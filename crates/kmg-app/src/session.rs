//! The one place where the studio talks to the mesher: settings, restarts, live edits, stepping
//! within a time budget, and the history the plots show.
//!
//! Every change goes through [`Session::apply`] with a [`Command`], so a later undo stack, a File
//! menu or a fixed-point drag only adds commands; the panels never touch the [`Mesher`] directly.

use std::time::{Duration, Instant};

use kmg_core::{
    BBox, DVec2, Expression, ForceLaw, Histogram, Mesh, Mesher, Parallelism, QualityStats, Scene,
    SceneFile, Shape, SizeSpec, StepEvent, refine,
};

/// Bins of the quality histogram.
pub const HISTOGRAM_BINS: usize = 20;

/// Which size function the mesher uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SizeChoice {
    /// The example's own size function, as in the paper.
    Example,
    /// Uniform size, `h = 1`.
    Uniform,
    /// The geometry-based size function of Section 7 with the settings' α.
    Geometric,
}

impl SizeChoice {
    /// A short label for the UI.
    pub fn label(self) -> &'static str {
        match self {
            SizeChoice::Example => "as in the paper",
            SizeChoice::Uniform => "uniform",
            SizeChoice::Geometric => "geometry-based (α)",
        }
    }
}

/// What the person chose in the left panel, on top of the scene they opened.
#[derive(Clone, Debug, PartialEq)]
pub struct Settings {
    /// The scene's name: an example of [`kmg_core::examples::EXAMPLES`] or a scene file's stem.
    pub example: String,
    /// The scene as opened (an example's [`SceneFile::from_example`] or a file read by
    /// [`kmg_core::scene_file::load`]); its fixed points follow the edits.
    pub file: SceneFile,
    /// The reference edge length.
    pub h0: f64,
    /// The size function.
    pub size: SizeChoice,
    /// α of the geometry-based size function.
    pub alpha: f64,
    /// The prescribed minimum quality.
    pub q_min: f64,
    /// The force law.
    pub force: ForceLaw,
    /// Seed of the rejection step.
    pub seed: u64,
    /// A typed distance function `d(x, y)` that replaces the scene's geometry.
    pub distance: Option<Expression>,
    /// A typed size function `h(x, y)` that replaces the size function.
    pub size_expr: Option<Expression>,
}

impl Settings {
    /// The paper's settings for the named example; `None` for an unknown name.
    pub fn for_example(name: &str) -> Option<Self> {
        SceneFile::from_example(name).map(|f| Self::from_file(name, f))
    }

    /// Settings that reproduce a scene file exactly ([`Settings::scene_file`] gives it back).
    pub fn from_file(name: &str, file: SceneFile) -> Self {
        let alpha = match file.size {
            SizeSpec::Geometric { alpha } => alpha,
            _ => 0.4,
        };
        Self {
            example: name.to_owned(),
            h0: file.h0,
            size: SizeChoice::Example,
            alpha,
            q_min: file.params.q_min,
            force: file.params.force,
            seed: file.params.seed,
            distance: None,
            size_expr: None,
            file,
        }
    }

    /// The scene file these settings describe (what Save writes).
    pub fn scene_file(&self) -> SceneFile {
        let mut f = self.file.clone();
        f.h0 = self.h0;
        if let Some(d) = &self.distance {
            f.geometry = Shape::Expr(d.clone());
        }
        f.size = if let Some(h) = &self.size_expr {
            SizeSpec::Expr(h.clone())
        } else {
            match self.size {
                SizeChoice::Example => match &self.file.size {
                    SizeSpec::Geometric { .. } => SizeSpec::Geometric { alpha: self.alpha },
                    other => other.clone(),
                },
                SizeChoice::Uniform => SizeSpec::Uniform,
                SizeChoice::Geometric => SizeSpec::Geometric { alpha: self.alpha },
            }
        };
        f.params.q_min = self.q_min;
        f.params.force = self.force;
        f.params.seed = self.seed;
        f
    }

    /// The scene these settings describe.
    pub fn scene(&self) -> Result<Scene, String> {
        let h0 = self.h0;
        if !(h0.is_finite() && h0 > 0.0) {
            return Err(format!("h0 = {h0} must be a positive number"));
        }
        let file = self.scene_file();
        let size = file.bbox.size();
        let estimate = (size.x / h0 + 1.0) * (size.y / (h0 * 0.75f64.sqrt()) + 1.0);
        if estimate > MAX_STUDIO_GRID as f64 {
            return Err(format!(
                "h0 = {h0} is too small for the studio: about {estimate:.0} grid points in the \
                 bounding box, the limit is {MAX_STUDIO_GRID}"
            ));
        }
        file.to_scene().map_err(|e| e.to_string())
    }

    /// Whether the size function in use is geometry-based (so α applies).
    pub fn is_geometric(&self) -> bool {
        matches!(self.scene_file().size, SizeSpec::Geometric { .. })
    }
}

/// The most Step-0 grid points the studio accepts (larger h0 keep the window responsive).
pub const MAX_STUDIO_GRID: u64 = 4_000_000;

/// An edit of the session. Changing the domain, h0, the size function or the seed restarts;
/// α, q_min and the force law are changed live.
#[derive(Clone, Debug, PartialEq)]
pub enum Command {
    /// Start again from Step 0 with the current settings.
    Reset,
    /// Pick another example (its paper settings are loaded) and restart.
    SetExample(String),
    /// Change h0 and restart.
    SetH0(f64),
    /// Change the size function and restart.
    SetSize(SizeChoice),
    /// Change α (live when the size function is geometry-based).
    SetAlpha(f64),
    /// Change q_min (live).
    SetQMin(f64),
    /// Change the force law (live).
    SetForce(ForceLaw),
    /// Change the seed and restart.
    SetSeed(u64),
    /// Move the fixed point at `from` to `to` (live; refused outside the domain).
    MoveFixed {
        /// Where the fixed point is now (found by its exact position).
        from: DVec2,
        /// Where it goes.
        to: DVec2,
    },
    /// Add a fixed point (live; refused outside the domain).
    AddFixed(DVec2),
    /// Remove the fixed point at this position (live; its node stays as a free node).
    RemoveFixed(DVec2),
    /// Replace the geometry by a typed `d(x, y)` (empty text: back to the scene's own) and
    /// restart; fixed points outside the new domain are dropped. A bad expression is refused
    /// and the last good mesh stays.
    SetDistance(String),
    /// Replace the size function by a typed `h(x, y)` (empty text: back to the chosen one) and
    /// restart; a bad expression is refused and the last good mesh stays.
    SetSizeExpr(String),
    /// Open a scene (new settings) and restart; the undo history starts afresh.
    Open(Box<Settings>),
    /// Put back earlier settings and restart (what undoing a restarting edit does).
    Restore(Box<Settings>),
    /// Show the current mesh refined this many times (Section 6: each triangle split into
    /// four, boundary midpoints projected); 0 shows the mesher's mesh again. Any step or other
    /// edit also goes back to the mesher's mesh.
    Refine(usize),
}

/// The most triangles a refinement may make in the studio.
pub const MAX_REFINED_TRIANGLES: usize = 8_000_000;

/// A refined copy of the mesher's mesh, shown instead of it.
pub struct Refined {
    /// How many refinement levels.
    pub levels: usize,
    /// The refined mesh (validated).
    pub mesh: Mesh,
    qualities: Vec<f64>,
}

/// What the viewport shows: the mesher's live state or a refined mesh.
#[derive(Clone, Copy)]
pub struct Shown<'a> {
    /// Node positions; the first `n_fixed` are the fixed points.
    pub points: &'a [DVec2],
    /// Triangles (counter-clockwise).
    pub triangles: &'a [[u32; 3]],
    /// Unique edges.
    pub edges: &'a [[u32; 2]],
    /// Number of fixed points.
    pub n_fixed: usize,
    /// The medial-axis points of the size function.
    pub medial_axis: &'a [DVec2],
    /// The scene's bounding box.
    pub bbox: BBox,
    /// A typical edge length when there are no edges yet (h0).
    pub h0: f64,
    /// The quality of each triangle.
    pub qualities: &'a [f64],
}

impl Command {
    /// Whether the command starts again from Step 0.
    pub fn restarts(&self) -> bool {
        matches!(
            self,
            Command::Reset
                | Command::SetExample(_)
                | Command::SetH0(_)
                | Command::SetSize(_)
                | Command::SetSeed(_)
                | Command::SetDistance(_)
                | Command::SetSizeExpr(_)
                | Command::Open(_)
                | Command::Restore(_)
        )
    }

    /// A short description for the Edit menu.
    pub fn label(&self) -> &'static str {
        match self {
            Command::Reset => "reset",
            Command::SetExample(_) | Command::Open(_) => "open scene",
            Command::SetH0(_) => "h0",
            Command::SetSize(_) => "size function",
            Command::SetAlpha(_) => "α",
            Command::SetQMin(_) => "q_min",
            Command::SetForce(_) => "force law",
            Command::SetSeed(_) => "seed",
            Command::MoveFixed { .. } => "move fixed point",
            Command::AddFixed(_) => "add fixed point",
            Command::RemoveFixed(_) => "remove fixed point",
            Command::SetDistance(_) => "d(x, y)",
            Command::SetSizeExpr(_) => "h(x, y)",
            Command::Restore(_) => "settings",
            Command::Refine(_) => "refine",
        }
    }
}

/// One undoable edit: the command that did it and the command that takes it back.
#[derive(Clone, Debug, PartialEq)]
pub struct Edit {
    /// What was done (applied again by redo).
    pub forward: Command,
    /// What undoes it.
    pub inverse: Command,
}

/// Undo entries kept at most.
pub const UNDO_LIMIT: usize = 200;

/// One iteration as the convergence plot sees it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HistoryPoint {
    /// The iteration number after the step (1 for the first step).
    pub iteration: usize,
    /// The event of the step.
    pub event: StepEvent,
    /// tolp of the step (the largest interior move over h0), for steps that moved nodes;
    /// the converging step has it too (it is below epsp there).
    pub tolp: Option<f64>,
    /// Whether the step began with a Delaunay retriangulation.
    pub retriangulated: bool,
}

/// The mesher and everything the panels show about it.
pub struct Session {
    settings: Settings,
    mesher: Option<Mesher>,
    error: Option<String>,
    history: Vec<HistoryPoint>,
    refined: Option<Refined>,
    qualities: Vec<f64>,
    stats: QualityStats,
    histogram: Histogram,
    version: u64,
    step_ms: f64,
    restarts: u64,
    undo: Vec<Edit>,
    redo: Vec<Edit>,
    dirty: bool,
}

impl Session {
    /// A session on the given settings (a failure is kept as [`Session::error`], not returned).
    pub fn new(settings: Settings) -> Self {
        let mut s = Self {
            settings,
            mesher: None,
            error: None,
            history: Vec::new(),
            refined: None,
            qualities: Vec::new(),
            stats: QualityStats::of(&[]),
            histogram: Histogram::new(&[], HISTOGRAM_BINS),
            version: 0,
            step_ms: 0.0,
            restarts: 0,
            undo: Vec::new(),
            redo: Vec::new(),
            dirty: false,
        };
        s.restart();
        s
    }

    /// A session on a named example with the paper's settings.
    pub fn for_example(name: &str) -> Option<Self> {
        Settings::for_example(name).map(Self::new)
    }

    fn restart(&mut self) {
        match self
            .settings
            .scene()
            .and_then(|s| Mesher::new(s).map_err(|e| e.to_string()))
        {
            Ok(m) => self.start_with(m),
            Err(e) => {
                self.begin();
                self.mesher = None;
                self.error = Some(e);
                self.refresh();
            }
        }
    }

    fn begin(&mut self) {
        self.history.clear();
        self.step_ms = 0.0;
        self.restarts += 1;
        self.version += 1;
    }

    fn start_with(&mut self, mesher: Mesher) {
        self.begin();
        self.mesher = Some(mesher);
        self.error = None;
        self.refresh();
    }

    fn refresh(&mut self) {
        self.qualities = self
            .mesher
            .as_ref()
            .map(Mesher::qualities)
            .unwrap_or_default();
        let q = self
            .refined
            .as_ref()
            .map_or(&self.qualities, |r| &r.qualities);
        self.stats = QualityStats::of(q);
        self.histogram = Histogram::new(q, HISTOGRAM_BINS);
    }

    fn refine(&mut self, levels: usize) -> Result<(), String> {
        self.refined = None;
        if levels == 0 {
            return Ok(());
        }
        let Some(m) = &self.mesher else {
            return Err("nothing to refine: there is no mesh".to_owned());
        };
        let base = m.mesh().map_err(|e| e.to_string())?;
        let estimate = base
            .triangles
            .len()
            .saturating_mul(4usize.saturating_pow(levels.min(30) as u32));
        if estimate > MAX_REFINED_TRIANGLES {
            return Err(format!(
                "{levels} refinements would make {estimate} triangles; the studio's limit is {MAX_REFINED_TRIANGLES}"
            ));
        }
        let mesh = refine(&base, &*m.scene().geometry, levels, Parallelism::Rayon);
        mesh.validate().map_err(|e| e.to_string())?;
        let qualities = mesh.qualities();
        self.refined = Some(Refined {
            levels,
            mesh,
            qualities,
        });
        Ok(())
    }

    /// Applies an edit and records it for undo. A refused edit changes nothing; its error is
    /// returned and, except for typed expressions (whose errors belong under their field),
    /// kept in [`Session::error`].
    pub fn apply(&mut self, command: Command) -> Result<(), String> {
        self.apply_recorded(command, false)
    }

    /// Like [`Session::apply`], but a command of the same kind as the last undo entry replaces
    /// that entry's forward command (one undo step for a whole slider drag).
    pub fn apply_coalesced(&mut self, command: Command) -> Result<(), String> {
        self.apply_recorded(command, true)
    }

    fn apply_recorded(&mut self, command: Command, coalesce: bool) -> Result<(), String> {
        let inverse = self.inverse_of(&command);
        let typed = matches!(command, Command::SetDistance(_) | Command::SetSizeExpr(_));
        let fresh = matches!(command, Command::SetExample(_) | Command::Open(_));
        let result = self.apply_unrecorded(command.clone());
        match &result {
            Err(e) if !typed => self.error = Some(e.clone()),
            Err(_) => {}
            Ok(()) if fresh => {
                self.undo.clear();
                self.redo.clear();
                self.dirty = false;
            }
            Ok(()) => {
                if let Some(inverse) = inverse {
                    let merge = coalesce
                        && self.redo.is_empty()
                        && self.undo.last().is_some_and(|e| {
                            std::mem::discriminant(&e.forward) == std::mem::discriminant(&command)
                        });
                    if merge {
                        if let Some(last) = self.undo.last_mut() {
                            last.forward = command;
                        }
                    } else {
                        self.record(Edit {
                            forward: command,
                            inverse,
                        });
                    }
                }
            }
        }
        result
    }

    /// Records an edit that was already applied (a whole fixed-point drag, say) for undo.
    pub fn record(&mut self, edit: Edit) {
        self.undo.push(edit);
        if self.undo.len() > UNDO_LIMIT {
            self.undo.remove(0);
        }
        self.redo.clear();
        self.dirty = true;
    }

    /// Applies an edit without recording it (each frame of a drag). Errors are only returned.
    pub fn apply_unrecorded(&mut self, command: Command) -> Result<(), String> {
        let result = self.apply_inner(command);
        if result.is_ok() && self.mesher.is_some() {
            // A good edit clears an earlier refusal, so that stepping goes on.
            self.error = None;
        }
        result
    }

    /// The command that undoes `command` in the current state (`None`: not undoable).
    fn inverse_of(&self, command: &Command) -> Option<Command> {
        let s = &self.settings;
        Some(match command {
            Command::Reset | Command::SetExample(_) | Command::Open(_) | Command::Refine(_) => {
                return None;
            }
            Command::SetH0(_) => Command::SetH0(s.h0),
            Command::SetSize(_) => Command::SetSize(s.size),
            Command::SetAlpha(_) => Command::SetAlpha(s.alpha),
            Command::SetQMin(_) => Command::SetQMin(s.q_min),
            Command::SetForce(_) => Command::SetForce(s.force),
            Command::SetSeed(_) => Command::SetSeed(s.seed),
            Command::MoveFixed { from, to } => Command::MoveFixed {
                from: *to,
                to: *from,
            },
            Command::AddFixed(p) => Command::RemoveFixed(*p),
            Command::RemoveFixed(p) => Command::AddFixed(*p),
            Command::SetDistance(_) | Command::SetSizeExpr(_) | Command::Restore(_) => {
                Command::Restore(Box::new(s.clone()))
            }
        })
    }

    /// Takes back the last recorded edit; returns what it was, or `None` when there is none.
    pub fn undo(&mut self) -> Option<&'static str> {
        let edit = self.undo.pop()?;
        let label = edit.forward.label();
        match self.apply_unrecorded(edit.inverse.clone()) {
            Ok(()) => {
                self.redo.push(edit);
                self.dirty = true;
                Some(label)
            }
            Err(e) => {
                self.error = Some(format!("cannot undo {label}: {e}"));
                None
            }
        }
    }

    /// Does again the last undone edit.
    pub fn redo(&mut self) -> Option<&'static str> {
        let edit = self.redo.pop()?;
        let label = edit.forward.label();
        match self.apply_unrecorded(edit.forward.clone()) {
            Ok(()) => {
                self.undo.push(edit);
                self.dirty = true;
                Some(label)
            }
            Err(e) => {
                self.error = Some(format!("cannot redo {label}: {e}"));
                None
            }
        }
    }

    /// What undo would take back.
    pub fn undo_label(&self) -> Option<&'static str> {
        self.undo.last().map(|e| e.forward.label())
    }
    /// What redo would do again.
    pub fn redo_label(&self) -> Option<&'static str> {
        self.redo.last().map(|e| e.forward.label())
    }
    /// Whether there are edits since the scene was opened or saved.
    pub fn dirty(&self) -> bool {
        self.dirty
    }
    /// Marks the scene as saved.
    pub fn mark_saved(&mut self) {
        self.dirty = false;
    }

    /// The scene as it stands now, fixed points included: what Save writes.
    pub fn scene_file(&self) -> SceneFile {
        self.settings.scene_file()
    }

    /// Index of the fixed point at exactly `p` (or, failing that, within 1e-12 of it).
    pub fn fixed_index(&self, p: DVec2) -> Option<usize> {
        let m = self.mesher.as_ref()?;
        let fixed = &m.scene().fixed;
        fixed
            .iter()
            .position(|&q| q == p)
            .or_else(|| m.fixed_point_near(p, 1e-12))
    }

    fn sync_fixed(&mut self) {
        if let Some(m) = &self.mesher {
            self.settings.file.fixed = m.scene().fixed.iter().map(|p| [p.x, p.y]).collect();
        }
    }

    fn with_expression(&mut self, candidate: Settings) -> Result<(), String> {
        // Build the mesher first: a refused expression leaves the current one running.
        let scene = candidate.scene()?;
        let mesher = Mesher::new(scene).map_err(|e| e.to_string())?;
        self.settings = candidate;
        self.start_with(mesher);
        Ok(())
    }

    fn apply_inner(&mut self, command: Command) -> Result<(), String> {
        if let Command::Refine(levels) = command {
            let r = self.refine(levels);
            self.version += 1;
            self.refresh();
            return r;
        }
        if self.refined.take().is_some() {
            self.refresh();
        }
        match command {
            Command::Reset => self.restart(),
            Command::SetExample(name) => {
                let Some(settings) = Settings::for_example(&name) else {
                    return Err(format!("unknown example {name:?}"));
                };
                self.settings = settings;
                self.restart();
            }
            Command::SetH0(h0) => {
                if !(h0.is_finite() && h0 > 0.0) {
                    return Err(format!("h0 = {h0} must be a positive number"));
                }
                self.settings.h0 = h0;
                self.restart();
            }
            Command::SetSize(size) => {
                self.settings.size = size;
                self.restart();
            }
            Command::SetSeed(seed) => {
                self.settings.seed = seed;
                self.restart();
            }
            Command::SetAlpha(alpha) => {
                if !(alpha.is_finite() && alpha > 0.0) {
                    return Err(format!("α = {alpha} must be > 0"));
                }
                self.settings.alpha = alpha;
                if self.settings.is_geometric() {
                    if let Some(m) = &mut self.mesher {
                        m.set_alpha(alpha).map_err(|e| e.to_string())?;
                    } else {
                        self.restart();
                    }
                }
            }
            Command::SetQMin(q_min) => {
                if !(0.0..1.0).contains(&q_min) {
                    return Err(format!("q_min = {q_min} must be in [0, 1)"));
                }
                self.settings.q_min = q_min;
                match &mut self.mesher {
                    Some(m) => m.set_q_min(q_min).map_err(|e| e.to_string())?,
                    None => self.restart(),
                }
            }
            Command::Refine(_) => {}
            Command::SetForce(force) => {
                self.settings.force = force;
                match &mut self.mesher {
                    Some(m) => m.set_force(force),
                    None => self.restart(),
                }
            }
            Command::MoveFixed { from, to } => {
                let i = self
                    .fixed_index(from)
                    .ok_or_else(|| format!("no fixed point at ({}, {})", from.x, from.y))?;
                if let Some(m) = &mut self.mesher {
                    m.move_fixed_point(i, to).map_err(|e| e.to_string())?;
                }
                self.sync_fixed();
            }
            Command::AddFixed(p) => {
                let Some(m) = &mut self.mesher else {
                    return Err("no mesh to add a fixed point to".to_owned());
                };
                m.add_fixed_point(p).map_err(|e| e.to_string())?;
                self.sync_fixed();
            }
            Command::RemoveFixed(p) => {
                let i = self
                    .fixed_index(p)
                    .ok_or_else(|| format!("no fixed point at ({}, {})", p.x, p.y))?;
                if let Some(m) = &mut self.mesher {
                    m.remove_fixed_point(i).map_err(|e| e.to_string())?;
                }
                self.sync_fixed();
            }
            Command::SetDistance(text) => {
                let mut candidate = self.settings.clone();
                if text.trim().is_empty() {
                    candidate.distance = None;
                } else {
                    let e = Expression::distance(&text).map_err(|e| e.to_string())?;
                    // Fixed points outside the new domain are dropped.
                    let shape = Shape::Expr(e.clone());
                    candidate.file.fixed.retain(|p| {
                        kmg_core::Distance::distance(&shape, DVec2::new(p[0], p[1])) <= 0.0
                    });
                    candidate.distance = Some(e);
                }
                self.with_expression(candidate)?;
            }
            Command::SetSizeExpr(text) => {
                let mut candidate = self.settings.clone();
                candidate.size_expr = if text.trim().is_empty() {
                    None
                } else {
                    Some(Expression::size(&text).map_err(|e| e.to_string())?)
                };
                self.with_expression(candidate)?;
            }
            Command::Open(settings) | Command::Restore(settings) => {
                self.settings = *settings;
                self.restart();
            }
        }
        self.version += 1;
        Ok(())
    }

    /// Performs up to `max` iterations, stopping early when the run is over, on an error, or
    /// once `budget` has passed (at least one step is done when `max > 0`). Returns how many.
    pub fn step(&mut self, max: usize, budget: Duration) -> usize {
        let Some(m) = &mut self.mesher else {
            return 0;
        };
        let start = Instant::now();
        let mut done = 0;
        if max > 0 && !m.finished() {
            self.refined = None;
        }
        while done < max && !m.finished() {
            let t = Instant::now();
            let retri_before = m.stats().retriangulations;
            match m.step() {
                Ok(event) => {
                    let ms = t.elapsed().as_secs_f64() * 1e3;
                    self.step_ms = if done == 0 && self.history.is_empty() {
                        ms
                    } else {
                        0.8 * self.step_ms + 0.2 * ms
                    };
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
                    done += 1;
                }
                Err(e) => {
                    self.error = Some(e.to_string());
                    break;
                }
            }
            if start.elapsed() >= budget {
                break;
            }
        }
        if done > 0 {
            self.version += 1;
            self.refresh();
        }
        done
    }

    /// The current settings.
    pub fn settings(&self) -> &Settings {
        &self.settings
    }
    /// The mesher, if the settings produced one.
    pub fn mesher(&self) -> Option<&Mesher> {
        self.mesher.as_ref()
    }
    /// The last error (a bad setting or a failed step), if any.
    pub fn error(&self) -> Option<&str> {
        self.error.as_deref()
    }
    /// Every step since the last restart.
    pub fn history(&self) -> &[HistoryPoint] {
        &self.history
    }
    /// The quality of every triangle shown (the refined mesh's when there is one): the data
    /// of the histogram.
    pub fn qualities(&self) -> &[f64] {
        self.refined
            .as_ref()
            .map_or(&self.qualities, |r| &r.qualities)
    }
    /// The refined mesh shown instead of the mesher's, if any.
    pub fn refined(&self) -> Option<&Refined> {
        self.refined.as_ref()
    }
    /// What the viewport shows (`None` without a mesher).
    pub fn shown(&self) -> Option<Shown<'_>> {
        let m = self.mesher.as_ref()?;
        let scene = m.scene();
        Some(match &self.refined {
            Some(r) => Shown {
                points: &r.mesh.points,
                triangles: &r.mesh.triangles,
                edges: &r.mesh.edges,
                n_fixed: r.mesh.n_fixed,
                medial_axis: m.medial_axis(),
                bbox: scene.bbox,
                h0: scene.h0,
                qualities: &r.qualities,
            },
            None => Shown {
                points: m.points(),
                triangles: m.triangles(),
                edges: m.edges(),
                n_fixed: m.n_fixed(),
                medial_axis: m.medial_axis(),
                bbox: scene.bbox,
                h0: scene.h0,
                qualities: &self.qualities,
            },
        })
    }
    /// The histogram of [`Session::qualities`] ([`HISTOGRAM_BINS`] bins over `[0, 1]`).
    pub fn histogram(&self) -> &Histogram {
        &self.histogram
    }
    /// How many triangles are below q_min now.
    pub fn count_below_q_min(&self) -> usize {
        QualityStats::count_below(self.qualities(), self.settings.q_min)
    }
    /// Statistics of [`Session::qualities`].
    pub fn quality_stats(&self) -> &QualityStats {
        &self.stats
    }
    /// Grows whenever what is drawn could have changed (steps, edits, restarts).
    pub fn version(&self) -> u64 {
        self.version
    }
    /// How many times the session (re)started from Step 0.
    pub fn restarts(&self) -> u64 {
        self.restarts
    }
    /// A running average of the milliseconds per step.
    pub fn step_ms(&self) -> f64 {
        self.step_ms
    }
    /// Iterations so far (0 before the first step or without a mesher).
    pub fn iteration(&self) -> usize {
        self.mesher.as_ref().map_or(0, Mesher::iteration)
    }
    /// Whether the run converged.
    pub fn converged(&self) -> bool {
        self.mesher.as_ref().is_some_and(Mesher::converged)
    }
    /// Whether the run is over (or cannot run).
    pub fn finished(&self) -> bool {
        self.mesher.as_ref().is_none_or(Mesher::finished) || self.error.is_some()
    }
    /// The event of the last step, in words.
    pub fn last_event_text(&self) -> String {
        match self.mesher.as_ref().and_then(Mesher::last_event) {
            None => "Step 0: initial nodes, not yet triangulated".to_owned(),
            Some(e) => describe(e),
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
        StepEvent::Converged => "converged: every triangle has q ≥ q_min".to_owned(),
        StepEvent::IterationLimit => "stopped at the iteration limit (not converged)".to_owned(),
    }
}
