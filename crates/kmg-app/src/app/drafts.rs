//! The panels' drafts: what is typed in a field before it is applied.

/// The drafts of the settings panel: the seed, the typed `d(x, y)` and `h(x, y)` with their
/// errors, the bounding box being typed, and when a typed field applies itself.
#[derive(Clone, Debug, Default)]
pub struct Drafts {
    /// The seed field.
    pub(crate) draft_seed: u64,
    /// The text of the typed distance function.
    pub(crate) d_text: String,
    /// The text of the typed size function.
    pub(crate) h_text: String,
    pub(crate) d_error: Option<String>,
    pub(crate) h_error: Option<String>,
    /// The bounding box as typed and as it was when typing began.
    pub(crate) bbox_draft: Option<([f64; 4], [f64; 4])>,
    /// Which typed field changed last (`true`: d) and when, in seconds.
    pub(crate) typed_at: Option<(bool, f64)>,
    /// Typed fields: applied this long after the last keystroke (`None`: on Enter only).
    pub apply_after: Option<f64>,
}

impl Drafts {
    /// Drafts showing `seed`, nothing typed.
    pub fn new(seed: u64) -> Self {
        Self {
            draft_seed: seed,
            ..Self::default()
        }
    }

    /// A keystroke in the d field (`distance`) or the h field at `now`.
    pub(crate) fn typed(&mut self, distance: bool, now: f64) {
        self.typed_at = Some((distance, now));
    }

    /// Whether the field (`distance`: d, else h) applies itself at `now`: its pause after the
    /// last keystroke is over (the keystroke is then forgotten).
    pub(crate) fn due(&mut self, distance: bool, now: f64) -> bool {
        if let (Some(pause), Some((which, at))) = (self.apply_after, self.typed_at)
            && which == distance
            && now - at >= pause
        {
            self.typed_at = None;
            return true;
        }
        false
    }

    /// Whether a typed field waits for its pause to end.
    pub(crate) fn waiting(&self, distance: bool) -> bool {
        self.apply_after.is_some() && self.typed_at.is_some_and(|(w, _)| w == distance)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_typed_field_is_due_after_its_pause_and_only_once() {
        let mut d = Drafts::new(7);
        assert_eq!(d.draft_seed, 7);
        d.typed(true, 1.0);
        assert!(!d.due(true, 1.5), "on Enter only by default");
        d.apply_after = Some(0.8);
        assert!(d.waiting(true) && !d.waiting(false));
        assert!(!d.due(false, 5.0), "the other field");
        assert!(!d.due(true, 1.5));
        assert!(d.due(true, 1.8));
        assert!(!d.due(true, 9.0), "once");
    }
}
