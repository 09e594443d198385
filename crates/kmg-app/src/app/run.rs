//! How the mesher is run: the mode, the speed, the frame budget, the queued steps.

use std::time::Duration;

use super::RunMode;
use crate::session::RunRate;

/// The run controls' state.
#[derive(Clone, Debug)]
pub struct RunState {
    pub(crate) run_mode: RunMode,
    /// Steps per second while playing.
    pub speed: f64,
    /// Play as fast as the frame budget allows.
    pub max_speed: bool,
    pub(crate) step_credit: f64,
    pub(crate) pending_steps: usize,
    /// Time the mesher may use per frame.
    pub budget: Duration,
    /// Levels for the Refine button.
    pub refine_levels: usize,
}

impl Default for RunState {
    fn default() -> Self {
        Self {
            run_mode: RunMode::Paused,
            speed: 30.0,
            max_speed: false,
            step_credit: 0.0,
            pending_steps: 0,
            budget: Duration::from_millis(8),
            refine_levels: 1,
        }
    }
}

impl RunState {
    /// The worker's rate for this mode; while something is `dragging` the mesh keeps
    /// smoothing (at 30 steps a second at least), even when paused.
    pub fn rate(&self, dragging: bool) -> RunRate {
        match self.run_mode {
            RunMode::Paused if dragging => RunRate::Rate(self.speed.max(30.0)),
            RunMode::Paused => RunRate::Paused,
            RunMode::Playing if self.max_speed => RunRate::Full,
            RunMode::Playing => RunRate::Rate(self.speed),
            RunMode::ToConvergence => RunRate::Full,
        }
    }

    /// Whether the mesher runs flat out (Run to convergence, Play at max speed).
    pub fn flat_out(&self) -> bool {
        self.run_mode == RunMode::ToConvergence
            || (self.run_mode == RunMode::Playing && self.max_speed)
    }

    /// Queues `n` more explicit steps (and pauses).
    pub fn queue_steps(&mut self, n: usize) {
        self.run_mode = RunMode::Paused;
        self.pending_steps = self.pending_steps.saturating_add(n);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_rate_follows_the_mode_and_a_drag_smooths_a_paused_mesh() {
        let mut r = RunState::default();
        assert_eq!(r.rate(false), RunRate::Paused);
        assert_eq!(r.rate(true), RunRate::Rate(30.0));
        r.speed = 60.0;
        assert_eq!(r.rate(true), RunRate::Rate(60.0));
        r.run_mode = RunMode::Playing;
        assert_eq!(r.rate(false), RunRate::Rate(60.0));
        assert!(!r.flat_out());
        r.max_speed = true;
        assert_eq!(r.rate(false), RunRate::Full);
        assert!(r.flat_out());
        r.queue_steps(3);
        r.queue_steps(usize::MAX);
        assert_eq!((r.run_mode, r.pending_steps), (RunMode::Paused, usize::MAX));
    }
}
