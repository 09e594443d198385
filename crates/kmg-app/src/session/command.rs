//! The edits of the session ([`Command`]) and an undoable edit ([`Edit`]).

use kmg_core::drawing::Drawing;
use kmg_core::{BBox, DVec2, ForceLaw};

use super::settings::{Settings, SizeChoice};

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
    /// Replace the bounding box (`None`: back to the scene's own, or the one found for a typed
    /// domain) and restart.
    SetBBox(Option<BBox>),
    /// Whether a new typed domain keeps the fixed points (live, no restart).
    SetKeepFixed(bool),
    /// Show the current mesh refined this many times (Section 6: each triangle split into
    /// four, boundary midpoints projected); 0 shows the mesher's mesh again. Any step or other
    /// edit also goes back to the mesher's mesh.
    Refine(usize),
    /// Replace the drawing (primitives, set formula, boundary names) and restart; a scene
    /// that was no drawing gets the drawing's own box, uniform size, an h0 from its size and
    /// no fixed points.
    SetDrawing(Box<Drawing>),
    /// Replace the drawing while a handle is dragged: live through `Mesher::set_geometry`
    /// when the running scene is already a drawing (a restart otherwise).
    DragDrawing(Box<Drawing>),
    /// A new drawing from a file (File ▸ Import outline) replaces the scene, named after the
    /// file: like [`Command::SetDrawing`] on a scene that is no drawing (its own box, uniform
    /// size, an h0 proposed from its size, no fixed points, no description), whatever the
    /// scene was.
    ImportDrawing(Box<Drawing>, String),
    /// The same drawing with other boundary names: the running mesh is renamed
    /// (`Mesher::rename_boundary`), no restart, no node moves; a restart only when the
    /// running scene is not this drawing.
    RenameDrawing(Box<Drawing>),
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
                | Command::SetBBox(_)
                | Command::SetDrawing(_)
                | Command::ImportDrawing(..)
        )
    }

    /// A short description for the Edit menu.
    pub fn label(&self) -> &'static str {
        match self {
            Command::Reset => "reset",
            Command::SetExample(_) => "domain",
            Command::Open(_) => "open scene",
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
            Command::SetBBox(_) => "bounding box",
            Command::SetKeepFixed(_) => "keep fixed points",
            Command::SetDrawing(_) => "drawing",
            Command::DragDrawing(_) => "drag",
            Command::ImportDrawing(..) => "import outline",
            Command::RenameDrawing(_) => "boundary names",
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
