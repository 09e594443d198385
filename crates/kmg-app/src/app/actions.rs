//! [`StudioApp::act`]: every edit and command of the panels, the keys and the mouse goes
//! through it; keyboard shortcuts; stepping the mesher.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use egui::{Key, KeyboardShortcut, Modifiers};

use super::*;
use crate::session::{RunRate, SessionError};

impl StudioApp {
    /// Queues an action (it is handled at the end of the frame).
    pub fn push(&mut self, action: Action) {
        self.actions.push(action);
    }

    /// Handles one action now: the only place where panels and keys change the state.
    pub fn act(&mut self, action: Action) {
        match action {
            Action::Session(command) => {
                let _ = self.command(command, false);
            }
            Action::Live(command) => {
                let _ = self.command(command, true);
            }
            Action::Step(n) => self.run.queue_steps(n),
            Action::TogglePlay => {
                self.run.run_mode = if self.run.run_mode == RunMode::Paused {
                    RunMode::Playing
                } else {
                    RunMode::Paused
                };
                self.run.step_credit = 0.0;
            }
            Action::RunToConvergence => self.run.run_mode = RunMode::ToConvergence,
            Action::GrabFixed(p) => {
                self.viewport.drag = Some(FixedDrag {
                    origin: p,
                    current: p,
                    refused: None,
                    pointer: p,
                });
            }
            Action::DragFixed(to) => {
                if let Some(mut drag) = self.viewport.drag.take() {
                    drag.pointer = to;
                    if to != drag.current {
                        match self.session.apply_unrecorded(Command::MoveFixed {
                            from: drag.current,
                            to,
                        }) {
                            Ok(()) => {
                                drag.current = to;
                                drag.refused = None;
                            }
                            Err(e) => drag.refused = Some(e.to_string()),
                        }
                    }
                    self.viewport.drag = Some(drag);
                }
            }
            Action::DropFixed => {
                if let Some(drag) = self.viewport.drag.take() {
                    // One undo entry for the whole drag.
                    if drag.current != drag.origin {
                        self.session.record(Edit {
                            forward: Command::MoveFixed {
                                from: drag.origin,
                                to: drag.current,
                            },
                            inverse: Command::MoveFixed {
                                from: drag.current,
                                to: drag.origin,
                            },
                        });
                    }
                    if drag.refused.is_some() {
                        self.fail("the fixed point stays inside the domain");
                    }
                }
            }
            Action::DoubleClick(w) => {
                if self.session.distance(w).is_some_and(|d| d < 0.0) {
                    if let Err(e) = self.command(Command::AddFixed(w), false) {
                        self.fail(format!("cannot add a fixed point: {e}"));
                    }
                } else {
                    self.viewport.needs_fit = true;
                }
            }
            Action::Draw(a) => self.draw_act(a),
            Action::Cancel => self.session.cancel(),
            Action::FitBox => match self.session.fitted_bbox() {
                Ok(b) => {
                    let _ = self.command(Command::SetBBox(Some(b)), false);
                }
                Err(e) => self.fail(format!("cannot fit the box: {e}")),
            },
            Action::Fit => self.viewport.needs_fit = true,
            Action::Undo => {
                let restarts = self.session.restarts();
                let drawing = self.session.settings().file.drawing.clone();
                match self.session.undo() {
                    Some(label) => self.note(format!("undid {label}")),
                    None if self.session.undo_label().is_none() => self.note("nothing to undo"),
                    None => {}
                }
                self.after_history(restarts, drawing);
            }
            Action::Redo => {
                let restarts = self.session.restarts();
                let drawing = self.session.settings().file.drawing.clone();
                match self.session.redo() {
                    Some(label) => self.note(format!("redid {label}")),
                    None => self.note("nothing to redo"),
                }
                self.after_history(restarts, drawing);
            }
            Action::New(_)
            | Action::OpenScene
            | Action::OpenPath(_)
            | Action::Quit
            | Action::ImportOutline
            | Action::ImportPath(_)
            | Action::NewDrawing
                if self.session.dirty() =>
            {
                self.files.confirm = Some(action);
            }
            other => self.perform(other),
        }
    }

    /// Carries out a File action without asking about unsaved changes.
    pub(crate) fn perform(&mut self, action: Action) {
        match action {
            Action::New(name) => {
                if self.command(Command::SetExample(name), false).is_ok() {
                    self.files.scene_path = None;
                }
            }
            Action::NewDrawing => self.new_drawing(),
            Action::ArmZoomBox => {
                self.viewport.zoom_box = Some(None);
                self.note("drag a rectangle to zoom to it (Escape: no zoom)");
            }
            Action::ZoomBox(a, b) => {
                self.viewport.zoom_box = None;
                if !self.viewport.zoom_to(a, b, 0.0) {
                    self.note("drag a larger rectangle to zoom");
                }
            }
            Action::ZoomToSelection => self.zoom_to_selection(),
            Action::ZoomToWorst => self.zoom_to_worst(),
            Action::OpenScene => self.start_dialog(DialogPurpose::Open),
            Action::OpenPath(path) => self.open_path(&path),
            Action::ImportOutline => self.start_dialog(DialogPurpose::ImportOutline),
            Action::ImportPath(path) => self.import_outline(&path),
            Action::SaveScene => match self.files.scene_path.clone() {
                Some(path) => {
                    self.save_to(&path);
                }
                None => self.start_dialog(DialogPurpose::SaveAs(None)),
            },
            Action::SaveSceneAs => self.start_dialog(DialogPurpose::SaveAs(None)),
            Action::ShowExport => self.files.show_export = true,
            // A mesh that is not converged is written only when the person says so.
            Action::ExportMesh | Action::ExportSvg if !self.session.converged() => {
                self.files.question = Some(Question::Unconverged(action));
            }
            Action::ExportMesh => self.start_dialog(DialogPurpose::ExportMesh),
            Action::ExportPng => self.start_dialog(DialogPurpose::ExportPng),
            Action::ExportSvg => self.start_dialog(DialogPurpose::ExportSvg),
            Action::Quit => {
                self.files.quit = true;
                if let Some(ctx) = &self.ctx {
                    ctx.send_viewport_cmd(egui::ViewportCommand::Close);
                }
            }
            Action::ShowShortcuts => self.files.show_shortcuts = true,
            other => self.act(other),
        }
    }

    /// Applies a session command; `coalesce` merges it with the last undo entry of its kind.
    pub(crate) fn command(&mut self, command: Command, coalesce: bool) -> Result<(), SessionError> {
        let restarts = command.restarts();
        let bbox_before = self.session.settings().bbox();
        let fresh = matches!(command, Command::SetExample(_) | Command::Open(_));
        // An edit of the domain, its names or its size ends in a converged mesh of it; a
        // reset, another scene, a refinement and the live parameters (q_min, α, the force
        // law, fixed points) leave the run as it is.
        let follows = matches!(
            command,
            Command::SetH0(_)
                | Command::SetSize(_)
                | Command::SetSeed(_)
                | Command::SetDistance(_)
                | Command::SetSizeExpr(_)
                | Command::SetBBox(_)
                | Command::SetDrawing(_)
                | Command::DragDrawing(_)
                | Command::ImportDrawing(..)
                | Command::RenameDrawing(_)
        );
        let which = match command {
            Command::SetDistance(_) => Some(true),
            Command::SetSizeExpr(_) => Some(false),
            _ => None,
        };
        let result = if coalesce {
            self.session.apply_coalesced(command)
        } else {
            self.session.apply(command)
        };
        match which {
            Some(true) => self.drafts.d_error = result.as_ref().err().map(ToString::to_string),
            Some(false) => self.drafts.h_error = result.as_ref().err().map(ToString::to_string),
            None => {
                // A refused edit is shown in the left panel (Session::error).
            }
        }
        if restarts && result.is_ok() {
            self.run.pending_steps = 0;
            self.run.run_mode = RunMode::Paused;
        }
        if result.is_ok() && follows {
            self.follow();
        }
        if fresh && result.is_ok() {
            self.viewport.needs_fit = true;
            self.sync_texts();
        }
        if self.session.settings().bbox() != bbox_before {
            // The box followed the domain: show all of it.
            self.viewport.needs_fit = true;
        }
        self.draft_h0 = self.session.settings().h0;
        self.drafts.draft_seed = self.session.settings().seed;
        result
    }

    /// After an undo or redo (`restarts` and `drawing` from before it): an undone or redone
    /// edit of the domain ends in a converged mesh too.
    pub(crate) fn after_history(
        &mut self,
        restarts: u64,
        drawing: Option<kmg_core::drawing::Drawing>,
    ) {
        let restarted = self.session.restarts() != restarts;
        if restarted {
            self.run.pending_steps = 0;
            self.run.run_mode = RunMode::Paused;
        }
        if restarted || self.session.settings().file.drawing != drawing {
            self.follow();
        }
        self.sync_texts();
        self.draft_h0 = self.session.settings().h0;
        self.drafts.draft_seed = self.session.settings().seed;
    }

    /// After an edit: the mesh flows on to convergence for the new input (Play at its rate
    /// goes on playing; paused or converged, it runs to convergence).
    pub(crate) fn follow(&mut self) {
        if self.run.run_mode != RunMode::Playing {
            self.run.run_mode = RunMode::ToConvergence;
        }
    }

    pub(crate) fn sync_texts(&mut self) {
        let s = self.session.settings();
        self.drafts.d_text = s
            .distance
            .as_ref()
            .map(|e| e.text().to_owned())
            .unwrap_or_default();
        self.drafts.h_text = s
            .size_expr
            .as_ref()
            .map(|e| e.text().to_owned())
            .unwrap_or_default();
        self.drafts.d_error = None;
        self.drafts.h_error = None;
        // The formula field shows the formula in effect.
        self.drawing.formula_text = self
            .drawing()
            .map(|d| d.formula.clone())
            .unwrap_or_default();
        self.drawing.formula_error = None;
    }

    /// The scene files of `assets/scenes/` that New from example offers.
    pub fn bundled_scenes(&self) -> &[PathBuf] {
        &self.files.bundled
    }

    /// The unsaved-changes question answered Save: save, then carry on.
    pub(crate) fn save_then(&mut self, action: Action) {
        match self.files.scene_path.clone() {
            Some(path) => {
                if self.save_to(&path) {
                    self.perform(action);
                }
            }
            None => self.start_dialog(DialogPurpose::SaveAs(Some(Box::new(action)))),
        }
    }

    /// The unsaved-changes question answered Discard: carry on.
    pub(crate) fn discard_then(&mut self, action: Action) {
        self.perform(action);
    }

    pub(crate) fn note(&mut self, text: impl Into<String>) {
        self.message = Some((text.into(), false));
    }
    pub(crate) fn fail(&mut self, text: impl Into<String>) {
        self.message = Some((text.into(), true));
    }

    /// The last File message: its text and whether it is an error.
    pub fn message(&self) -> Option<(&str, bool)> {
        self.message.as_ref().map(|(t, e)| (t.as_str(), *e))
    }
    /// The scene file being edited, once opened or saved.
    pub fn scene_path(&self) -> Option<&Path> {
        self.files.scene_path.as_deref()
    }
    /// Recent scene files, newest first.
    pub fn recent(&self) -> &[PathBuf] {
        &self.files.recent
    }
    /// The action waiting for an answer about unsaved changes.
    pub fn confirming(&self) -> Option<&Action> {
        self.files.confirm.as_ref()
    }
    /// The fixed point being dragged.
    pub fn fixed_drag(&self) -> Option<&FixedDrag> {
        self.viewport.drag.as_ref()
    }
    /// Whether a file dialog is open (or its answer not yet handled).
    pub fn dialog_pending(&self) -> bool {
        self.files.dialog.is_some()
    }
    /// The error under the d(x, y) field.
    pub fn distance_error(&self) -> Option<&str> {
        self.drafts.d_error.as_deref()
    }
    /// The error under the h(x, y) field.
    pub fn size_error(&self) -> Option<&str> {
        self.drafts.h_error.as_deref()
    }
    /// Hands in the file dialogs (tests use [`files::QueuedPaths`]).
    pub fn set_dialogs(&mut self, dialogs: Arc<dyn FileDialogs>) {
        self.files.dialogs = dialogs;
    }
    /// Whether Quit was chosen (and confirmed).
    pub fn quitting(&self) -> bool {
        self.files.quit
    }

    pub(crate) fn flush_actions(&mut self) {
        for a in std::mem::take(&mut self.actions) {
            self.act(a);
        }
    }

    pub(crate) fn shortcuts(&mut self, ctx: &egui::Context) {
        let sc = |m: Modifiers, k: Key| KeyboardShortcut::new(m, k);
        let shift_cmd = Modifiers::COMMAND | Modifiers::SHIFT;
        let typing = ctx.egui_wants_keyboard_input();
        let mut actions = Vec::new();
        ctx.input_mut(|i| {
            // The longer shortcuts first: Ctrl+Z would also match Ctrl+Shift+Z.
            if i.consume_shortcut(&sc(shift_cmd, Key::S)) {
                actions.push(Action::SaveSceneAs);
            }
            if i.consume_shortcut(&sc(Modifiers::COMMAND, Key::S)) {
                actions.push(Action::SaveScene);
            }
            if i.consume_shortcut(&sc(Modifiers::COMMAND, Key::O)) {
                actions.push(Action::OpenScene);
            }
            if i.consume_shortcut(&sc(Modifiers::COMMAND, Key::N)) {
                actions.push(Action::NewDrawing);
            }
            if i.consume_shortcut(&sc(Modifiers::COMMAND, Key::E)) {
                actions.push(Action::ShowExport);
            }
            if i.consume_shortcut(&sc(Modifiers::COMMAND, Key::Q)) {
                actions.push(Action::Quit);
            }
            if typing {
                return; // Ctrl+Z in a text field is the field's own undo.
            }
            if i.consume_shortcut(&sc(shift_cmd, Key::Z))
                || i.consume_shortcut(&sc(Modifiers::COMMAND, Key::Y))
            {
                actions.push(Action::Redo);
            }
            if i.consume_shortcut(&sc(Modifiers::COMMAND, Key::Z)) {
                actions.push(Action::Undo);
            }
            if i.modifiers.command || i.modifiers.alt {
                return;
            }
            if i.key_pressed(Key::Space) {
                actions.push(Action::TogglePlay);
            }
            if i.key_pressed(Key::S) || i.key_pressed(Key::ArrowRight) {
                actions.push(Action::Step(1));
            }
            if i.key_pressed(Key::R) {
                actions.push(Action::Session(Command::Reset));
            }
            if i.key_pressed(Key::F) {
                actions.push(Action::Fit);
            }
            if i.key_pressed(Key::F1) {
                actions.push(Action::ShowShortcuts);
            }
            if i.key_pressed(Key::Z) {
                actions.push(Action::ArmZoomBox);
            }
            if i.key_pressed(Key::W) {
                actions.push(Action::ZoomToWorst);
            }
            if i.key_pressed(Key::G) {
                actions.push(Action::ZoomToSelection);
            }
        });
        if !typing
            && ctx.input(|i| i.key_pressed(Key::Delete) || i.key_pressed(Key::Backspace))
            && let Some(Hover::Node { index, fixed: true }) = self.viewport.hover
            && let Some(p) = self.session.fixed_points().get(index).copied()
        {
            actions.push(Action::Session(Command::RemoveFixed(p)));
        }
        for a in actions {
            self.act(a);
        }
    }

    /// Tells the worker how to step: the run mode, the speed, counted steps (the worker
    /// paces the steps itself; the frame only sends what changed).
    pub(crate) fn advance(&mut self) {
        let dragging = self.viewport.drag.is_some() || self.drawing_dragged();
        let run = self.run.rate(dragging);
        self.session.set_run(run);
        if self.run.pending_steps > 0 {
            self.session.add_steps(self.run.pending_steps);
            self.run.pending_steps = 0;
        }
        if self.session.finished()
            && !self.session.busy()
            && self.viewport.drag.is_none()
            && !self.drawing_dragged()
        {
            self.run.run_mode = RunMode::Paused;
            self.session.set_run(RunRate::Paused);
        }
    }

    /// Whether the mesher is still to be stepped.
    pub fn busy(&self) -> bool {
        self.run.pending_steps > 0
            || self.session.busy()
            || (!self.session.finished()
                && (self.run.run_mode != RunMode::Paused
                    || self.viewport.drag.is_some()
                    || self.drawing_dragged()))
    }
}
