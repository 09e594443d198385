//! The Draw mode's mouse and its formula: a click without a drag arms nothing, deleting a
//! primitive takes its label out of the formula, the formula field shows the formula in
//! effect after Open, New, Undo and Redo.

use egui::{Modifiers, PointerButton};
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use kmg_app::app::draw_tool::{DrawAction, Mode, Tool};
use kmg_app::{Action, StudioApp};
use kmg_core::DVec2;

mod common;
use common::{draw_shape, harness, plate, settle, step};

/// A press and its release in one frame (what a quick click at a low frame rate sends):
/// straight into the next frame's input (`Harness::event` would run a frame for each).
fn quick_click(h: &mut Harness<'static, StudioApp>, p: DVec2) {
    let pos = h.state().view().screen_from_world(p);
    h.hover_at(pos);
    step(h);
    for pressed in [true, false] {
        h.input_mut().events.push(egui::Event::PointerButton {
            pos,
            button: PointerButton::Primary,
            pressed,
            modifiers: Modifiers::NONE,
        });
    }
    step(h);
}

#[test]
fn a_click_without_a_drag_with_a_shape_tool_draws_nothing_later() {
    let mut h = harness("disc");
    settle(&mut h);
    draw_shape(
        &mut h,
        Tool::Rectangle,
        DVec2::new(-1.0, -0.5),
        DVec2::new(1.0, 0.5),
    );
    settle(&mut h);
    assert_eq!(h.state().drawing().unwrap().primitives.len(), 1);
    for tool in [Tool::Circle, Tool::Rectangle, Tool::Ellipse] {
        h.state_mut().act(Action::Draw(DrawAction::SetTool(tool)));
        step(&mut h);
        quick_click(&mut h, DVec2::new(0.2, 0.1));
        // The next click lands on "R1" in the Primitives list, its press and release in two
        // frames: it selects R1, draws nothing.
        let at = h.get_by_label("R1").rect().center();
        h.hover_at(at);
        step(&mut h);
        for pressed in [true, false] {
            h.event(egui::Event::PointerButton {
                pos: at,
                button: PointerButton::Primary,
                pressed,
                modifiers: Modifiers::NONE,
            });
            step(&mut h);
        }
        settle(&mut h);
        let d = h.state().drawing().unwrap();
        assert_eq!(
            d.labels(),
            ["R1"],
            "{tool:?}: a click armed a shape that the next release drew"
        );
    }
}

#[test]
fn deleting_a_primitive_takes_its_label_out_of_the_formula() {
    let mut h = harness("disc");
    settle(&mut h);
    plate(&mut h);
    settle(&mut h);
    h.state_mut()
        .act(Action::Draw(DrawAction::Select(Some("C1".into()))));
    h.state_mut().act(Action::Draw(DrawAction::Delete));
    settle(&mut h);
    let d = h.state().drawing().unwrap().clone();
    assert_eq!(d.labels(), ["R1", "C2"]);
    assert_eq!(
        d.formula.replace(' ', ""),
        "R1-C2",
        "{:?}",
        h.state().message()
    );
    assert_eq!(h.state().draw_state().formula_text, d.formula);
    // C2's hole is still a hole, C1's place is meshed.
    let g = h.state().session().geometry().unwrap();
    assert!(
        g.distance(DVec2::new(0.5, 0.0)) > 0.0,
        "C2's hole was filled"
    );
    assert!(g.distance(DVec2::new(-0.5, 0.0)) < 0.0);
    assert!(h.state().session().error().is_none());
}

#[test]
fn the_formula_field_shows_the_formula_in_effect_after_undo_redo_new_and_open() {
    let dir = std::env::temp_dir().join(format!("kmg-formula-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let mut h = harness("disc");
    settle(&mut h);
    plate(&mut h);
    settle(&mut h);
    let text = |h: &Harness<'static, StudioApp>| h.state().draw_state().formula_text.clone();
    assert_eq!(text(&h), "R1 - C1 - C2");
    let scene = dir.join("plate.ron");
    assert!(h.state_mut().save_to(&scene));
    // Undo the formula: the field shows the union of all again.
    h.state_mut().act(Action::Undo);
    settle(&mut h);
    let f = h.state().drawing().unwrap().formula.clone();
    assert_eq!(text(&h), f, "after undo");
    // Redo: the difference again; Apply keeps the holes.
    h.state_mut().act(Action::Redo);
    settle(&mut h);
    assert_eq!(text(&h), "R1 - C1 - C2", "after redo");
    // New from example, then a new rectangle: the field is that drawing's.
    h.state_mut().act(Action::New("disc".into()));
    common::discard_if_asked(&mut h);
    settle(&mut h);
    assert!(h.state().drawing().is_none());
    assert_eq!(text(&h), "", "after New");
    // Open: the plate's formula shows, and Apply keeps the holes.
    h.state_mut().act(Action::OpenPath(scene.clone()));
    settle(&mut h);
    assert_eq!(h.state().draw_state().mode, Mode::Draw);
    assert_eq!(text(&h), "R1 - C1 - C2", "after Open");
    h.get_by_label("Apply formula").click();
    settle(&mut h);
    let g = h.state().session().geometry().unwrap();
    assert!(
        g.distance(DVec2::new(0.5, 0.0)) > 0.0,
        "Apply filled a hole"
    );
}

#[test]
fn the_outline_drawn_before_the_first_triangles_is_the_new_domains() {
    // The disc at Step 0 (no triangles yet): its outline is drawn.
    let mut h = harness("disc");
    settle(&mut h);
    assert!(h.state().session().shown().unwrap().triangles.is_empty());
    // A rectangle replaces it; frames are drawn while the new mesher is built.
    h.state_mut()
        .act(Action::Draw(DrawAction::SetMode(Mode::Draw)));
    h.state_mut()
        .act(Action::Draw(DrawAction::SetTool(Tool::Rectangle)));
    h.state_mut()
        .act(Action::Draw(DrawAction::Press(DVec2::new(-0.3, -0.2))));
    h.state_mut()
        .act(Action::Draw(DrawAction::Release(DVec2::new(0.3, 0.2))));
    for _ in 0..3 {
        h.step();
    }
    settle(&mut h);
    // Every segment of the outline drawn lies on the rectangle's boundary.
    let g = h.state().session().geometry().unwrap();
    let outline = h.state_mut().domain_outline().to_vec();
    assert!(!outline.is_empty());
    for [a, b] in outline {
        for p in [a, b, 0.5 * (a + b)] {
            assert!(
                g.distance(p).abs() < 0.02,
                "the outline point {p} is {} from the new domain's boundary",
                g.distance(p)
            );
        }
    }
}

#[test]
fn ctrl_d_duplicates_and_ctrl_c_ctrl_v_paste_the_selected_primitive() {
    let mut h = harness("disc");
    settle(&mut h);
    plate(&mut h);
    settle(&mut h);
    h.state_mut()
        .act(Action::Draw(DrawAction::Select(Some("C1".into()))));
    let over = h.state().view().screen_from_world(DVec2::new(0.0, 0.3));
    h.hover_at(over);
    step(&mut h);
    h.key_press_modifiers(Modifiers::COMMAND, egui::Key::D);
    step(&mut h);
    settle(&mut h);
    let d = h.state().drawing().unwrap().clone();
    assert_eq!(
        d.labels(),
        ["R1", "C1", "C2", "C3"],
        "{:?}",
        h.state().message()
    );
    // A grid step (0.1) right and down, the same radius, added to the formula.
    use kmg_core::drawing::PrimitiveShape::Circle;
    let (
        Circle {
            center: c1,
            radius: r1,
        },
        Circle {
            center: c3,
            radius: r3,
        },
    ) = (
        d.primitive("C1").unwrap().shape.clone(),
        d.primitive("C3").unwrap().shape.clone(),
    )
    else {
        panic!("{d:?}")
    };
    assert_eq!(r1, r3);
    assert!((c3[0] - c1[0] - 0.1).abs() < 1e-12 && (c3[1] - c1[1] + 0.1).abs() < 1e-12);
    assert_eq!(d.formula, "R1 - C1 - C2 + C3");
    assert_eq!(h.state().draw_state().selected.as_deref(), Some("C3"));
    // Ctrl+C on R1 and Ctrl+V: R2 beside it; the mesh converges on the new drawing.
    h.state_mut()
        .act(Action::Draw(DrawAction::Select(Some("R1".into()))));
    step(&mut h);
    h.key_press_modifiers(Modifiers::COMMAND, egui::Key::C);
    step(&mut h);
    h.key_press_modifiers(Modifiers::COMMAND, egui::Key::V);
    step(&mut h);
    settle(&mut h);
    let d = h.state().drawing().unwrap().clone();
    assert_eq!(d.labels().len(), 5);
    assert!(d.primitive("R2").is_some());
    assert!(h.state().session().converged());
}
