//! Cheap per-stage timers of a run, for `kmg bench --profile`: the time of each stage of each
//! level (wall time, or the clock given to [`set_clock`]), taken around whole stages (one
//! clock read a stage, never inside a kernel), so they cost nothing measurable and leave the
//! mesh bit for bit as it is.

use std::sync::OnceLock;
use std::time::Instant;

/// Seconds spent per stage on one level of a run, and the work it did.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LevelProfile {
    /// The level (1 = the coarsest).
    pub level: usize,
    /// Its node count when it ended (or now, while it runs).
    pub nodes: usize,
    /// Its iterations (smoothing steps and polish sweeps).
    pub iterations: usize,
    /// The sum of the node counts of its smoothing steps (for the cost per node-iteration).
    pub node_iterations: u64,
    /// The refinement 1 → 4 of the coarser level into this one's start (its rebuild apart).
    pub start: f64,
    /// Full Delaunay rebuilds (Step 1): seconds and count.
    pub rebuild: f64,
    /// See `rebuild`.
    pub rebuilds: usize,
    /// Edge-flip retriangulations (Step 1 between rebuilds): seconds and count.
    pub flips: f64,
    /// See `flips`.
    pub flip_passes: usize,
    /// Bar lengths and the size function at their midpoints (Step 2).
    pub bars: f64,
    /// The force kernel and the move (Step 2).
    pub forces: f64,
    /// The boundary projection (Step 3).
    pub projection: f64,
    /// The termination measure and the nodes-outside check (Step 4).
    pub stop: f64,
    /// The quality check and the repairs (Step 5).
    pub repair: f64,
    /// The quality polish (its sweeps).
    pub polish: f64,
    /// Resizing and edge splitting.
    pub other: f64,
}

impl LevelProfile {
    /// The stages' seconds added up.
    pub fn total(&self) -> f64 {
        self.start
            + self.rebuild
            + self.flips
            + self.bars
            + self.forces
            + self.projection
            + self.stop
            + self.repair
            + self.polish
            + self.other
    }
}

/// The clock of the stage timers, if set ([`set_clock`]); wall time otherwise.
static CLOCK: OnceLock<fn() -> f64> = OnceLock::new();

/// The start of the wall clock of the stage timers.
static WALL: OnceLock<Instant> = OnceLock::new();

/// Makes the stage timers read `clock` (seconds, e.g. the calling thread's CPU time: on a
/// loaded machine wall time mostly measures the other processes) instead of wall time, for
/// the rest of the process. Returns false if a clock was set already.
pub fn set_clock(clock: fn() -> f64) -> bool {
    CLOCK.set(clock).is_ok()
}

fn now() -> f64 {
    match CLOCK.get() {
        Some(clock) => clock(),
        None => WALL.get_or_init(Instant::now).elapsed().as_secs_f64(),
    }
}

/// A started stage clock: [`Clock::lap`] adds the seconds since the last lap to a stage.
pub(crate) struct Clock(f64);

impl Clock {
    pub fn start() -> Self {
        Clock(now())
    }
    /// Adds the seconds since the start or the last lap to `stage`.
    pub fn lap(&mut self, stage: &mut f64) {
        let t = now();
        *stage += t - self.0;
        self.0 = t;
    }
}
