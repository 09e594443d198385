//! What the kittest files share: a studio in a 1400 × 900 harness at 60 frames a second, and
//! the wait for the mesher's worker.

// Each test file uses the part it needs.
#![allow(dead_code)]

use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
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

/// One frame, the worker answered, another frame.
pub fn step(h: &mut Harness<'static, StudioApp>) {
    h.step();
    sync(h);
    h.step();
    sync(h);
}

/// Frames until the studio is no longer busy (at most two minutes); no button is pressed.
pub fn settle(h: &mut Harness<'static, StudioApp>) {
    step(h);
    let end = std::time::Instant::now() + std::time::Duration::from_secs(120);
    while h.state().busy() || h.state().dialog_pending() {
        assert!(std::time::Instant::now() < end, "still busy after 120 s");
        step(h);
        std::thread::sleep(std::time::Duration::from_millis(1));
    }
    step(h);
}

/// Frames until the studio is no longer busy, at most `limit` × 100 of them and two minutes;
/// it must then be idle.
pub fn settle_within(h: &mut Harness<'static, StudioApp>, limit: usize) {
    step(h);
    let end = std::time::Instant::now() + std::time::Duration::from_secs(120);
    for _ in 0..limit.max(1) * 100 {
        if !h.state().busy() && !h.state().dialog_pending() {
            break;
        }
        assert!(std::time::Instant::now() < end, "still busy after 120 s");
        step(h);
        std::thread::sleep(std::time::Duration::from_millis(1));
    }
    step(h);
    assert!(!h.state().busy(), "still stepping after {limit} frames");
}

/// Draws with the chosen tool from `a` to `b` through the Draw mode's actions (what the
/// mouse sends).
pub fn draw_shape(
    h: &mut Harness<'static, StudioApp>,
    tool: kmg_app::app::draw_tool::Tool,
    a: kmg_core::DVec2,
    b: kmg_core::DVec2,
) {
    use kmg_app::Action;
    use kmg_app::app::draw_tool::{DrawAction, Mode};
    let app = h.state_mut();
    app.act(Action::Draw(DrawAction::SetMode(Mode::Draw)));
    app.act(Action::Draw(DrawAction::SetTool(tool)));
    app.act(Action::Draw(DrawAction::Press(a)));
    app.act(Action::Draw(DrawAction::Drag(b)));
    app.act(Action::Draw(DrawAction::Release(b)));
    step(h);
}

/// The 2 × 1 plate with two holes of radius 0.2 at (±0.5, 0): `R1 - C1 - C2`, drawn.
pub fn plate(h: &mut Harness<'static, StudioApp>) {
    use kmg_app::Action;
    use kmg_app::app::draw_tool::{DrawAction, Tool};
    use kmg_core::DVec2;
    draw_shape(
        h,
        Tool::Rectangle,
        DVec2::new(-1.0, -0.5),
        DVec2::new(1.0, 0.5),
    );
    draw_shape(
        h,
        Tool::Circle,
        DVec2::new(-0.5, 0.0),
        DVec2::new(-0.3, 0.0),
    );
    draw_shape(h, Tool::Circle, DVec2::new(0.5, 0.0), DVec2::new(0.7, 0.0));
    h.state_mut()
        .act(Action::Draw(DrawAction::SetFormula("R1 - C1 - C2".into())));
    step(h);
}

/// The area of a mesh's triangles.
pub fn mesh_area(mesh: &kmg_core::Mesh) -> f64 {
    mesh.triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|v| mesh.points[v as usize]);
            0.5 * (b - a).perp_dot(c - a)
        })
        .sum()
}

/// Answers "Discard changes" when the unsaved-changes question is up.
pub fn discard_if_asked(h: &mut Harness<'static, StudioApp>) {
    if h.state().confirming().is_some() {
        step(h);
        h.get_by_label("Discard changes").click();
        step(h);
    }
}
