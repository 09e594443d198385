//! A one-line progress display on stderr (`\r` redrawn), shown only on a terminal.

use std::io::{IsTerminal, Write};
use std::time::{Duration, Instant};

/// Redraws at most this often.
const PERIOD: Duration = Duration::from_millis(100);

/// A progress line: iteration, nodes and tolp while the mesher runs.
pub struct Progress {
    enabled: bool,
    last: Option<Instant>,
    drawn: bool,
}

impl Progress {
    /// Enabled when stderr is a terminal and `quiet` is off.
    pub fn new(quiet: bool) -> Self {
        Self {
            enabled: !quiet && std::io::stderr().is_terminal(),
            last: None,
            drawn: false,
        }
    }

    /// Shows the state of the run, at most every 100 ms.
    pub fn update(&mut self, iteration: usize, nodes: usize, tolp: f64, what: &str) {
        if !self.enabled {
            return;
        }
        let now = Instant::now();
        if self.last.is_some_and(|t| now.duration_since(t) < PERIOD) {
            return;
        }
        self.last = Some(now);
        let tolp = if tolp.is_finite() {
            format!("{tolp:.2e}")
        } else {
            "-".to_owned()
        };
        let mut err = std::io::stderr().lock();
        let _ = write!(
            err,
            "\r\x1b[K{what}: iteration {iteration:>5}  nodes {nodes:>8}  tolp {tolp}"
        );
        let _ = err.flush();
        self.drawn = true;
    }

    /// Shows a one-off stage (e.g. refinement level) on the line.
    pub fn stage(&mut self, text: &str) {
        if !self.enabled {
            return;
        }
        let mut err = std::io::stderr().lock();
        let _ = write!(err, "\r\x1b[K{text}");
        let _ = err.flush();
        self.drawn = true;
    }

    /// Clears the line.
    pub fn finish(&mut self) {
        if self.enabled && self.drawn {
            let mut err = std::io::stderr().lock();
            let _ = write!(err, "\r\x1b[K");
            let _ = err.flush();
            self.drawn = false;
        }
    }
}

impl Drop for Progress {
    fn drop(&mut self) {
        self.finish();
    }
}
