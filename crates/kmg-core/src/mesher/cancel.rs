//! Step 0 that can be cancelled and reports how far it got ([`Mesher::new_cancellable`]).
//!
//! [`Mesher::new`] calls `check` between its phases (the size function, the start grid, the
//! sizes at the grid points, the rejection or the coarse levels, the end before the first
//! triangulation). Outside [`Mesher::new_cancellable`] a check does nothing; inside it, the
//! caller's hook on this thread is told the phase and a fraction, and a `false` from it stops
//! Step 0 with [`MeshError::Cancelled`]. The hook lives in a thread-local for the duration of
//! the call, so Step 0's own recursion (coarse levels, refinement near small features) is
//! covered without a parameter threaded through it, and the mesh is bit for bit the one
//! [`Mesher::new`] builds.

use std::cell::RefCell;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use super::Mesher;
use super::scene::Scene;
use crate::error::MeshError;

/// A phase of Step 0, as Step 0's `check` names it before it starts.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase {
    /// The size function (the medial axis for the geometry-based one).
    SizeFunction,
    /// The hexagonal start grid and its distances.
    Grid,
    /// The sizes at the grid points.
    Sizes,
    /// The rejection method (a multilevel start's coarser levels are set up here too; they
    /// are meshed later, one step at a time).
    Rejection,
    /// Step 0 done: the first triangulation comes next (at the first step).
    Done,
}

impl Phase {
    /// The phase in words.
    pub fn what(self) -> &'static str {
        match self {
            Phase::SizeFunction => "the size function",
            Phase::Grid => "the start grid",
            Phase::Sizes => "the sizes at the grid points",
            Phase::Rejection => "the rejection method",
            Phase::Done => "the first triangulation",
        }
    }

    /// How far Step 0 is when this phase starts, from 0 to 1 (by the phases' usual cost).
    pub fn fraction(self) -> f64 {
        match self {
            Phase::SizeFunction => 0.0,
            Phase::Grid => 0.25,
            Phase::Sizes => 0.5,
            Phase::Rejection => 0.7,
            Phase::Done => 1.0,
        }
    }
}

type Hook = Box<dyn FnMut(Phase, f64) -> bool>;

thread_local! {
    static HOOK: RefCell<Option<(Hook, f64)>> = const { RefCell::new(None) };
}

/// Puts the previous hook back when the call ends (also on a panic).
struct Restore(Option<(Hook, f64)>);

impl Drop for Restore {
    fn drop(&mut self) {
        let previous = self.0.take();
        HOOK.with(|h| {
            if let Ok(mut h) = h.try_borrow_mut() {
                *h = previous;
            }
        });
    }
}

/// Called by Step 0 before `phase`: `Err(Cancelled)` when the hook says stop. The fractions
/// passed on never go down (Step 0's recursion starts its phases again).
pub(super) fn check(phase: Phase) -> Result<(), MeshError> {
    let go_on = HOOK.with(|h| {
        let Ok(mut h) = h.try_borrow_mut() else {
            return true; // the hook itself started a mesher: no nested reports
        };
        match h.as_mut() {
            None => true,
            Some((hook, last)) => {
                *last = last.max(phase.fraction());
                let f = *last;
                hook(phase, f)
            }
        }
    });
    if go_on {
        Ok(())
    } else {
        Err(MeshError::Cancelled {
            during: phase.what(),
        })
    }
}

impl Mesher {
    /// [`Mesher::new`] that checks `cancel` between Step 0's phases (and between the steps of
    /// a multilevel start's coarse levels) and returns [`MeshError::Cancelled`] once it is
    /// set; `progress` is told each phase with the fraction of Step 0 done (from 0 to 1, never
    /// going down). The mesh is bit for bit the one [`Mesher::new`] builds.
    pub fn new_cancellable(
        scene: Scene,
        cancel: Arc<AtomicBool>,
        mut progress: impl FnMut(Phase, f64) + 'static,
    ) -> Result<Self, MeshError> {
        if cancel.load(Ordering::Relaxed) {
            return Err(MeshError::Cancelled {
                during: Phase::SizeFunction.what(),
            });
        }
        let hook: Hook = Box::new(move |phase, f| {
            progress(phase, f);
            !cancel.load(Ordering::Relaxed)
        });
        let previous = HOOK.with(|h| {
            h.try_borrow_mut()
                .ok()
                .and_then(|mut h| h.replace((hook, 0.0)))
        });
        let _restore = Restore(previous);
        let m = Mesher::new(scene)?;
        check(Phase::Done)?;
        Ok(m)
    }
}
