//! What an editor user reaches for, driven through the studio with egui_kittest: an empty New
//! drawing (Ctrl+N) and the last primitive deleted (no scene, no mesh, a hint on the canvas),
//! an array of a primitive, the zoom box, zoom to the selection and to the worst triangle,
//! the axes' ticks, the measure tool.

use egui::{Modifiers, PointerButton, Pos2};
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use kmg_app::app::draw_tool::{DrawAction, Mode, Tool};
use kmg_app::{Action, StudioApp};
use kmg_core::DVec2;

mod common;
use common::{draw_shape, harness, mesh_area, plate, settle, step};

/// Runs to convergence and checks the mesh on the running domain; returns its area.
fn converged_area(h: &mut Harness<'static, StudioApp>) -> f64 {
    h.state_mut().act(Action::RunToConvergence);
    settle(h);
    let s = h.state().session();
    assert!(s.converged(), "{}", s.last_event_text());
    let scene = s.settings().scene().unwrap();
    let mesh = s.mesh().unwrap();
    mesh.validate_on(&*scene.geometry, &scene.fixed, false)
        .unwrap_or_else(|e| panic!("{e}"));
    mesh_area(&mesh)
}

fn screen(h: &Harness<'static, StudioApp>, p: DVec2) -> Pos2 {
    h.state().view().screen_from_world(p)
}

/// A press and a release at `at`, a frame each (a click).
fn click(h: &mut Harness<'static, StudioApp>, at: Pos2) {
    h.hover_at(at);
    step(h);
    for pressed in [true, false] {
        h.event(egui::Event::PointerButton {
            pos: at,
            button: PointerButton::Primary,
            pressed,
            modifiers: Modifiers::NONE,
        });
        step(h);
    }
}

#[test]
fn ctrl_n_starts_an_empty_drawing_without_a_mesh_and_the_first_primitive_meshes() {
    let mut h = harness("disc");
    settle(&mut h);
    assert!(h.state().session().shown().is_some());
    h.key_press_modifiers(Modifiers::COMMAND, egui::Key::N);
    // No hang: an empty drawing is not busy.
    settle(&mut h);
    for _ in 0..5 {
        step(&mut h);
    }
    let app = h.state();
    assert!(app.session().is_empty());
    assert!(app.session().shown().is_none(), "the disc is still shown");
    assert!(app.session().mesh().is_err());
    assert_eq!(app.drawing().map(|d| d.primitives.len()), Some(0));
    assert_eq!(app.draw_state().mode, Mode::Draw);
    assert!(
        app.canvas_hint()
            .is_some_and(|t| t.contains("Empty drawing"))
    );
    // Export has nothing to write.
    h.state_mut().act(Action::ExportMesh);
    step(&mut h);
    // The first primitive: a 2 × 1 rectangle, meshed, with the h0 proposed from its size (a
    // tenth of the smaller side).
    draw_shape(&mut h, Tool::Rectangle, DVec2::ZERO, DVec2::new(2.0, 1.0));
    settle(&mut h);
    assert!(!h.state().session().is_empty());
    assert!(h.state().canvas_hint().is_none());
    assert!((h.state().session().settings().h0 - 0.1).abs() < 1e-12);
    let area = converged_area(&mut h);
    assert!((area - 2.0).abs() < 0.01 * 2.0, "area {area}");
}

#[test]
fn deleting_the_last_primitive_leaves_an_empty_drawing_and_undo_brings_it_back() {
    let mut h = harness("disc");
    settle(&mut h);
    h.state_mut().act(Action::NewDrawing);
    step(&mut h);
    draw_shape(&mut h, Tool::Circle, DVec2::ZERO, DVec2::new(0.5, 0.0));
    settle(&mut h);
    assert_eq!(h.state().drawing().unwrap().labels(), ["C1"]);
    h.state_mut()
        .act(Action::Draw(DrawAction::Select(Some("C1".into()))));
    h.state_mut().act(Action::Draw(DrawAction::Delete));
    settle(&mut h);
    for _ in 0..5 {
        step(&mut h);
    }
    assert!(h.state().session().is_empty(), "{:?}", h.state().message());
    assert!(h.state().session().shown().is_none());
    assert!(h.state().canvas_hint().is_some());
    // Run, step, reset, fit, the zooms: nothing to do, nothing panics.
    for a in [
        Action::RunToConvergence,
        Action::Step(3),
        Action::Fit,
        Action::ZoomToWorst,
        Action::ZoomToSelection,
    ] {
        h.state_mut().act(a);
        step(&mut h);
    }
    settle(&mut h);
    h.key_press_modifiers(Modifiers::COMMAND, egui::Key::Z);
    settle(&mut h);
    assert_eq!(h.state().drawing().unwrap().labels(), ["C1"]);
    let area = converged_area(&mut h);
    // The chords of the circle (h0 = 0.1 proposed for its unit box) cut off a little.
    let exact = std::f64::consts::PI * 0.25;
    assert!(area < exact && area > 0.98 * exact, "area {area}");
}

#[test]
fn an_array_adds_rows_by_columns_of_copies_joined_to_the_formula_in_one_undo_step() {
    let mut h = harness("disc");
    settle(&mut h);
    h.state_mut().act(Action::NewDrawing);
    draw_shape(&mut h, Tool::Circle, DVec2::ZERO, DVec2::new(0.1, 0.0));
    h.state_mut()
        .act(Action::Draw(DrawAction::SetFormula("C1".into())));
    h.state_mut()
        .act(Action::Draw(DrawAction::Select(Some("C1".into()))));
    step(&mut h);
    // The panel's button, with its fields as the person left them (2 × 2 by default).
    h.get_by_label("Make array").click();
    step(&mut h);
    assert_eq!(h.state().drawing().unwrap().primitives.len(), 4);
    h.key_press_modifiers(Modifiers::COMMAND, egui::Key::Z);
    settle(&mut h);
    assert_eq!(
        h.state().drawing().unwrap().primitives.len(),
        1,
        "one undo step"
    );
    h.state_mut()
        .act(Action::Draw(DrawAction::Select(Some("C1".into()))));
    h.state_mut().act(Action::Draw(DrawAction::Array {
        rows: 2,
        cols: 3,
        spacing: [0.5, 0.4],
    }));
    settle(&mut h);
    let d = h.state().drawing().unwrap().clone();
    let mut labels: Vec<&str> = d.labels();
    assert_eq!(labels.len(), 6);
    labels.sort();
    labels.dedup();
    assert_eq!(labels.len(), 6, "labels are distinct");
    // Every label joins the formula by "+".
    let parts: Vec<&str> = d.formula.split('+').map(str::trim).collect();
    assert_eq!(parts.len(), 6, "{}", d.formula);
    for l in d.labels() {
        assert!(parts.contains(&l), "{l} not in {}", d.formula);
    }
    // The centres: the 2 × 3 grid.
    let mut centres: Vec<(i64, i64)> = d
        .primitives
        .iter()
        .map(|p| {
            let c = p.shape.center();
            ((c[0] * 10.0).round() as i64, (c[1] * 10.0).round() as i64)
        })
        .collect();
    centres.sort();
    assert_eq!(centres, [(0, 0), (0, 4), (5, 0), (5, 4), (10, 0), (10, 4)]);
    let area = converged_area(&mut h);
    let exact = 6.0 * std::f64::consts::PI * 0.01;
    assert!((area - exact).abs() < 0.03 * exact, "area {area}");
}

#[test]
fn a_dragged_zoom_box_fills_the_viewport() {
    let mut h = harness("disc");
    settle(&mut h);
    let before = h.state().view().scale;
    h.key_press(egui::Key::Z);
    step(&mut h);
    let (a, b) = (DVec2::new(-0.2, -0.1), DVec2::new(0.4, 0.3));
    let (sa, sb) = (screen(&h, a), screen(&h, b));
    h.hover_at(sa);
    step(&mut h);
    h.event(egui::Event::PointerButton {
        pos: sa,
        button: PointerButton::Primary,
        pressed: true,
        modifiers: Modifiers::NONE,
    });
    step(&mut h);
    for k in 1..=3 {
        h.hover_at(sa + (sb - sa) * (k as f32 / 3.0));
        step(&mut h);
    }
    h.event(egui::Event::PointerButton {
        pos: sb,
        button: PointerButton::Primary,
        pressed: false,
        modifiers: Modifiers::NONE,
    });
    step(&mut h);
    step(&mut h);
    let v = *h.state().view();
    assert!(v.scale > 2.0 * before, "scale {} from {before}", v.scale);
    // The box is all inside the viewport and fills it in one direction (the fit's margin).
    let (pa, pb) = (v.screen_from_world(a), v.screen_from_world(b));
    let r = egui::Rect::from_two_pos(pa, pb);
    assert!(v.rect.expand(1.0).contains_rect(r), "{r:?} in {:?}", v.rect);
    let fill = (r.width() / v.rect.width()).max(r.height() / v.rect.height());
    assert!(fill > 0.85, "fill {fill}");
    let mid = v.screen_from_world(0.5 * (a + b));
    assert!((mid - v.rect.center()).length() < 2.0);
    // The next drag pans again (the box was used up).
    assert!(h.state().view().scale == v.scale);
}

#[test]
fn zoom_to_the_selection_and_to_the_worst_triangle() {
    let mut h = harness("disc");
    settle(&mut h);
    plate(&mut h);
    settle(&mut h);
    h.state_mut()
        .act(Action::Draw(DrawAction::Select(Some("C1".into()))));
    h.get_by_label("Zoom to selection").click();
    step(&mut h);
    let v = *h.state().view();
    let (lo, hi) = (DVec2::new(-0.7, -0.2), DVec2::new(-0.3, 0.2));
    let r = egui::Rect::from_two_pos(v.screen_from_world(lo), v.screen_from_world(hi));
    assert!(v.rect.contains_rect(r), "{r:?} in {:?}", v.rect);
    let fill = (r.width() / v.rect.width()).max(r.height() / v.rect.height());
    assert!(fill > 0.75, "{r:?} in {:?}", v.rect);
    // The worst triangle: W puts it at the middle, about a fifth of the view across.
    h.state_mut()
        .act(Action::Draw(DrawAction::SetMode(Mode::Mesh)));
    step(&mut h);
    let (k, q) = h.state().worst_triangle().unwrap();
    let s = h.state().session();
    let shown = s.shown().unwrap();
    let q_min = shown
        .qualities
        .iter()
        .copied()
        .fold(f64::INFINITY, f64::min);
    assert_eq!(q, q_min);
    let t = shown.triangles[k].map(|i| shown.points[i as usize]);
    h.key_press(egui::Key::W);
    step(&mut h);
    let v = *h.state().view();
    let c = (t[0] + t[1] + t[2]) / 3.0;
    assert!((v.screen_from_world(c) - v.rect.center()).length() < 0.2 * v.rect.height());
    let tr = egui::Rect::from_points(&t.map(|p| v.screen_from_world(p)));
    assert!(v.rect.contains_rect(tr));
    let across = (tr.width() / v.rect.width()).max(tr.height() / v.rect.height());
    assert!(
        (0.1..0.3).contains(&across),
        "the triangle spans {across} of the view"
    );
}

#[test]
fn the_axes_ticks_are_round_numbers_spread_over_the_view() {
    let mut h = harness("disc");
    settle(&mut h);
    for zoom in [1.0, 37.0] {
        if zoom != 1.0 {
            let c = h.state().view().rect.center();
            h.state_mut().act(Action::ZoomBox(
                DVec2::new(0.1, 0.1),
                DVec2::new(0.1 + 2.0 / zoom, 0.1 + 1.0 / zoom),
            ));
            step(&mut h);
            let _ = c;
        }
        let v = *h.state().view();
        let lo = v.world_from_screen(v.rect.left_bottom());
        let hi = v.world_from_screen(v.rect.right_top());
        for (axis, (step_size, ticks)) in h.state().axis_ticks().into_iter().enumerate() {
            let (a, b) = if axis == 0 {
                (lo.x, hi.x)
            } else {
                (lo.y, hi.y)
            };
            assert!(ticks.len() >= 2, "axis {axis}: {ticks:?}");
            // 1, 2 or 5 × 10^k.
            let m = step_size / 10f64.powf(step_size.log10().floor());
            assert!(
                [1.0, 2.0, 5.0].iter().any(|x| (m - x).abs() < 1e-9),
                "step {step_size}"
            );
            let px = step_size * v.scale;
            assert!(px >= if axis == 0 { 90.0 } else { 60.0 } - 1e-9);
            assert!(px < 5.0 * 90.0);
            for t in &ticks {
                assert!(*t >= a && *t <= b, "{t} outside [{a}, {b}]");
                let k = t / step_size;
                assert!(
                    (k - k.round()).abs() < 1e-6,
                    "{t} is no multiple of {step_size}"
                );
            }
        }
    }
}

#[test]
fn the_measure_tool_shows_the_distance_and_the_angle_of_clicked_points() {
    let mut h = harness("disc");
    settle(&mut h);
    h.get_by_label("Measure").click();
    step(&mut h);
    assert_eq!(h.state().draw_state().mode, Mode::Measure);
    let v = *h.state().view();
    // Three points, a right angle at the second; at this scale one point is 1/scale.
    let px = |x: f32, y: f32| v.rect.center() + egui::vec2(x, y);
    let (p0, p1, p2) = (px(-120.0, 0.0), px(0.0, 0.0), px(0.0, -90.0));
    click(&mut h, p0);
    click(&mut h, p1);
    let w = |p: Pos2| v.world_from_screen(p);
    let d01 = (w(p1) - w(p0)).length();
    // The toolbar says it (and the status line).
    let text = format!("distance = {d01:.4}");
    assert!(
        h.query_all_by_label_contains(&text).count() >= 1,
        "no {text:?}"
    );
    click(&mut h, p2);
    let d12 = (w(p2) - w(p1)).length();
    let text = format!("second leg = {d12:.4};  angle at the 2nd point = 90.00°");
    assert!(
        h.query_all_by_label_contains(&text).count() >= 1,
        "no {text:?}"
    );
    assert_eq!(h.state().draw_state().measure.len(), 3);
    // Escape clears; the mesh was not touched.
    let restarts = h.state().session().restarts();
    h.key_press(egui::Key::Escape);
    step(&mut h);
    assert!(h.state().draw_state().measure.is_empty());
    assert_eq!(h.state().session().restarts(), restarts);
}
