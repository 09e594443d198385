//! What the kittest files share: a studio in a 1400 × 900 harness at 60 frames a second, and
//! the wait for the mesher's worker.

// Each test file uses the part it needs.
#![allow(dead_code)]

use egui_kittest::Harness;
use kmg_app::{StudioApp, args::AppConfig};

/// The studio on a built-in example.
pub fn harness(example: &str) -> Harness<'static, StudioApp> {
    harness_h0(example, None)
}

/// The studio on a built-in example at the given h0 (the example's own when `None`).
pub fn harness_h0(example: &str, h0: Option<f64>) -> Harness<'static, StudioApp> {
    let config = AppConfig {
        example: example.to_owned(),
        h0,
        ..AppConfig::default()
    };
    Harness::builder()
        .with_size([1400.0, 900.0])
        .with_step_dt(1.0 / 60.0)
        .build_eframe(move |cc| StudioApp::new(cc, config))
}

/// Waits (at most two minutes) until the worker has applied every command sent so far.
pub fn sync(h: &mut Harness<'static, StudioApp>) {
    assert!(
        h.state_mut()
            .session_mut()
            .sync(std::time::Duration::from_secs(120)),
        "the mesher's worker did not answer"
    );
}
