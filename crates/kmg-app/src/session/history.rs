//! What the plots show of a run: one [`HistoryPoint`] per step, and the histogram's bins.

use kmg_core::StepEvent;

/// Bins of the quality histogram.
pub const HISTOGRAM_BINS: usize = 20;

/// One iteration as the convergence plot sees it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HistoryPoint {
    /// The iteration number after the step (1 for the first step).
    pub iteration: usize,
    /// The event of the step.
    pub event: StepEvent,
    /// tolp of the step (the largest interior move over h0), for steps that moved nodes;
    /// the converging step has it too (below the stopping tolerance there, unless the polish
    /// began in the same step).
    pub tolp: Option<f64>,
    /// Whether the step began with a Delaunay retriangulation.
    pub retriangulated: bool,
}
