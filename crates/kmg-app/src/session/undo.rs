//! The undo stack: the edits that can be taken back and done again, and whether there are
//! edits since the scene was opened or saved.

use super::command::{Command, Edit};

/// Undo entries kept at most.
pub const UNDO_LIMIT: usize = 200;

/// The recorded edits (at most [`UNDO_LIMIT`]), the undone ones, and the dirty flag.
#[derive(Clone, Debug, Default)]
pub struct UndoStack {
    undo: Vec<Edit>,
    redo: Vec<Edit>,
    dirty: bool,
}

impl UndoStack {
    /// Forgets every edit: a freshly opened scene, nothing to save.
    pub fn clear(&mut self) {
        self.undo.clear();
        self.redo.clear();
        self.dirty = false;
    }

    /// Records an applied edit (the redo list goes; the oldest entry beyond the limit too).
    pub fn record(&mut self, edit: Edit) {
        self.undo.push(edit);
        if self.undo.len() > UNDO_LIMIT {
            self.undo.remove(0);
        }
        self.redo.clear();
        self.dirty = true;
    }

    /// When nothing was undone and the last entry is a command of the same kind, `command`
    /// becomes that entry's forward command (one undo step for a whole slider drag) and
    /// `true` is returned; otherwise nothing changes.
    pub fn coalesce(&mut self, command: &Command) -> bool {
        if !self.redo.is_empty() {
            return false;
        }
        match self.undo.last_mut() {
            Some(last)
                if std::mem::discriminant(&last.forward) == std::mem::discriminant(command) =>
            {
                last.forward = command.clone();
                true
            }
            _ => false,
        }
    }

    /// Drops the last recorded entry (its edit was refused after all).
    pub fn drop_last(&mut self) {
        self.undo.pop();
    }

    /// The entry undo takes back (put it back with [`UndoStack::undone`] once applied).
    pub fn take_undo(&mut self) -> Option<Edit> {
        self.undo.pop()
    }

    /// An entry taken back: redo can do it again.
    pub fn undone(&mut self, edit: Edit) {
        self.redo.push(edit);
        self.dirty = true;
    }

    /// The entry redo does again (put it back with [`UndoStack::redone`] once applied).
    pub fn take_redo(&mut self) -> Option<Edit> {
        self.redo.pop()
    }

    /// An entry done again: undo can take it back.
    pub fn redone(&mut self, edit: Edit) {
        self.undo.push(edit);
        self.dirty = true;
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

    /// Marks the scene as saved (or, for another domain, as nothing to save yet).
    pub fn mark_clean(&mut self) {
        self.dirty = false;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn edit(q: f64) -> Edit {
        Edit {
            forward: Command::SetQMin(q),
            inverse: Command::SetQMin(0.5),
        }
    }

    #[test]
    fn record_undo_redo_move_entries_between_the_lists() {
        let mut s = UndoStack::default();
        assert!(!s.dirty());
        s.record(edit(0.6));
        assert!(s.dirty());
        assert_eq!(s.undo_label(), Some("q_min"));
        let e = s.take_undo().unwrap();
        assert_eq!(s.undo_label(), None);
        s.undone(e);
        assert_eq!(s.redo_label(), Some("q_min"));
        let e = s.take_redo().unwrap();
        s.redone(e);
        assert_eq!((s.undo_label(), s.redo_label()), (Some("q_min"), None));
        s.mark_clean();
        assert!(!s.dirty());
    }

    #[test]
    fn a_new_record_drops_the_redo_list_and_the_limit_drops_the_oldest() {
        let mut s = UndoStack::default();
        for i in 0..UNDO_LIMIT + 5 {
            s.record(edit(i as f64));
        }
        let mut n = 0;
        let mut last = None;
        while let Some(e) = s.take_undo() {
            last = Some(e);
            n += 1;
        }
        assert_eq!(n, UNDO_LIMIT);
        // The first five went: the oldest kept is the sixth.
        assert_eq!(last.unwrap().forward, Command::SetQMin(5.0));
        s.record(edit(1.0));
        let e = s.take_undo().unwrap();
        s.undone(e);
        s.record(edit(2.0));
        assert_eq!(s.redo_label(), None);
    }

    #[test]
    fn coalesce_replaces_the_last_entry_of_the_same_kind_only() {
        let mut s = UndoStack::default();
        assert!(!s.coalesce(&Command::SetQMin(0.7)), "nothing to merge into");
        s.record(edit(0.6));
        assert!(s.coalesce(&Command::SetQMin(0.7)));
        assert!(!s.coalesce(&Command::SetAlpha(0.3)), "another kind");
        let e = s.take_undo().unwrap();
        assert_eq!(e.forward, Command::SetQMin(0.7));
        assert_eq!(e.inverse, Command::SetQMin(0.5), "the drag's start is kept");
        assert!(s.take_undo().is_none(), "one entry for the whole drag");
    }
}
