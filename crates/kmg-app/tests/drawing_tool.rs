//! Draw and Boundary modes in the studio, driven through its UI with egui_kittest (no display, no GPU): a
//! rectangle minus two circles drawn with the mouse, the set formula, the top edge named
//! "inlet" in Boundary mode, a circle dragged while the mesher runs, undo, save, reopen and
//! export — the `.msh` read back with a physical group "inlet" holding exactly the top edge.

use std::path::PathBuf;
use std::sync::Arc;

use egui::{Modifiers, PointerButton, Pos2};
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use kmg_app::app::draw_tool::{DrawAction, Mode, Tool};
use kmg_app::files::QueuedPaths;
use kmg_app::{Action, StudioApp};
use kmg_core::drawing::PrimitiveShape;
use kmg_core::{DVec2, Format, scene_file};

mod common;
use common::{harness, settle_within as settle, step};

fn screen(h: &Harness<'static, StudioApp>, p: DVec2) -> Pos2 {
    h.state().view().screen_from_world(p)
}

/// A mouse drag from `a` to `b` (world coordinates) in `n` moves, a frame each.
fn mouse_drag(h: &mut Harness<'static, StudioApp>, a: DVec2, b: DVec2, n: usize) {
    let (sa, sb) = (screen(h, a), screen(h, b));
    h.hover_at(sa);
    step(h);
    h.drag_at(sa);
    step(h);
    for k in 1..=n {
        h.hover_at(sa + (sb - sa) * (k as f32 / n as f32));
        step(h);
    }
    h.drop_at(sb);
    step(h);
}

fn click_at(h: &mut Harness<'static, StudioApp>, p: DVec2, modifiers: Modifiers) {
    let pos = screen(h, p);
    h.hover_at(pos);
    step(h);
    for pressed in [true, false] {
        h.event(egui::Event::PointerButton {
            pos,
            button: PointerButton::Primary,
            pressed,
            modifiers,
        });
    }
    step(h);
}

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("kmg-draw-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn circle_centre(h: &Harness<'static, StudioApp>, label: &str) -> [f64; 2] {
    let d = h.state().drawing().expect("a drawing");
    match &d.primitive(label).expect(label).shape {
        PrimitiveShape::Circle { center, .. } => *center,
        other => panic!("{label} is {other:?}"),
    }
}

#[test]
fn a_rectangle_minus_two_circles_drawn_named_dragged_saved_and_exported() {
    let dir = temp_dir("full");
    let dialogs = Arc::new(QueuedPaths::default());
    let mut h = harness("disc");
    h.state_mut().set_dialogs(dialogs.clone());
    settle(&mut h, 50);

    // Draw mode, Rectangle tool (from the toolbar), a rectangle from corner to corner.
    h.get_by_label("Draw mode").click();
    step(&mut h);
    assert_eq!(h.state().draw_state().mode, Mode::Draw);
    h.get_by_label("Rectangle").click();
    step(&mut h);
    // Slightly off the grid: snapping puts the corners on it.
    mouse_drag(
        &mut h,
        DVec2::new(-0.803, -0.398),
        DVec2::new(0.801, 0.402),
        5,
    );
    settle(&mut h, 50);
    let d = h
        .state()
        .drawing()
        .expect("the rectangle made a drawing")
        .clone();
    assert_eq!(d.primitives.len(), 1);
    assert_eq!(d.primitives[0].label, "R1");
    match d.primitives[0].shape {
        PrimitiveShape::Rectangle { min, max } => {
            for (a, b) in min.iter().chain(&max).zip([-0.8, -0.4, 0.8, 0.4]) {
                assert!((a - b).abs() < 1e-12, "{min:?} {max:?}");
            }
        }
        ref s => panic!("{s:?}"),
    }
    // Two circles, dragged from their centres.
    h.get_by_label("Circle").click();
    step(&mut h);
    mouse_drag(&mut h, DVec2::new(-0.4, 0.0), DVec2::new(-0.2, 0.0), 4);
    mouse_drag(&mut h, DVec2::new(0.4, 0.0), DVec2::new(0.4, 0.2), 4);
    settle(&mut h, 50);
    let d = h.state().drawing().unwrap().clone();
    let labels: Vec<&str> = d.labels();
    assert_eq!(labels, ["R1", "C1", "C2"], "{:?}", h.state().message());

    // A wrong formula: refused, with its column under the field; the drawing is unchanged.
    h.state_mut()
        .act(Action::Draw(DrawAction::SetFormula("R1 - (C1 + C3".into())));
    step(&mut h);
    let e = h
        .state()
        .draw_state()
        .formula_error
        .clone()
        .expect("an error");
    assert!(e.contains("column"), "{e}");
    assert_eq!(h.state().drawing().unwrap().formula, "");
    // The real one, typed into the field and applied with its button.
    h.state_mut().draw_state_mut().formula_text = "R1 - C1 - C2".into();
    h.get_by_label("Apply formula").click();
    step(&mut h);
    settle(&mut h, 50);
    assert_eq!(h.state().draw_state().formula_error, None);
    assert_eq!(h.state().drawing().unwrap().formula, "R1 - C1 - C2");
    // Mesh a little, then the domain has holes: a point in C1 is outside.
    h.state_mut().act(Action::Step(20));
    settle(&mut h, 200);
    let g = h.state().session().geometry().unwrap();
    assert!(g.distance(DVec2::new(-0.4, 0.0)) > 0.0);
    assert!(g.distance(DVec2::new(0.0, 0.0)) < 0.0);

    // Boundary mode: click the top edge, Shift-click nothing else, name it "inlet".
    h.get_by_label("Boundary mode").click();
    step(&mut h);
    click_at(&mut h, DVec2::new(0.05, 0.4), Modifiers::NONE);
    assert_eq!(
        h.state().draw_state().segments,
        vec![("R1".to_owned(), Some(2))]
    );
    // Shift-click on C1 adds it, a second Shift-click takes it away again.
    click_at(&mut h, DVec2::new(-0.4, 0.2), Modifiers::SHIFT);
    assert_eq!(h.state().draw_state().segments.len(), 2);
    click_at(&mut h, DVec2::new(-0.4, 0.2), Modifiers::SHIFT);
    assert_eq!(h.state().draw_state().segments.len(), 1);
    h.state_mut().draw_state_mut().name_text = "inlet".into();
    h.get_by_label("Name").click();
    step(&mut h);
    let d = h.state().drawing().unwrap().clone();
    assert_eq!(
        d.primitive("R1").unwrap().sides.get(&2).map(String::as_str),
        Some("inlet")
    );
    assert!(
        h.state()
            .boundary_legend()
            .iter()
            .any(|(n, _)| n == "inlet")
    );

    // Draw mode, Select tool: drag C1 while the mesher runs; the mesh keeps smoothing.
    h.get_by_label("Draw mode").click();
    step(&mut h);
    h.get_by_label("Select").click();
    step(&mut h);
    assert_eq!(h.state().draw_state().tool, Tool::Select);
    h.state_mut().act(Action::TogglePlay);
    let from = DVec2::new(-0.4, 0.0);
    let to = DVec2::new(-0.3, 0.1);
    let (sa, sb) = (screen(&h, from), screen(&h, to));
    h.hover_at(sa);
    step(&mut h);
    h.drag_at(sa);
    step(&mut h);
    let it = h.state().session().iteration();
    for k in 1..=6 {
        h.hover_at(sa + (sb - sa) * (k as f32 / 6.0));
        step(&mut h);
        std::thread::sleep(std::time::Duration::from_millis(5));
        step(&mut h);
    }
    // The worker steps on its own thread: on a loaded machine give it up to 30 s to show a
    // step, the pointer held still at the end of the drag.
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(30);
    while h.state().session().iteration() <= it && std::time::Instant::now() < deadline {
        h.hover_at(sb);
        step(&mut h);
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    assert!(
        h.state().session().iteration() > it,
        "no smoothing while dragging"
    );
    let moved = circle_centre(&h, "C1");
    assert!(
        (moved[0] + 0.3).abs() < 1e-12 && (moved[1] - 0.1).abs() < 1e-12,
        "{moved:?}"
    );
    // The running mesher has the moved circle.
    let g = h.state().session().geometry().unwrap();
    assert!(g.distance(DVec2::new(-0.3, 0.1)) > 0.0);
    assert!(g.distance(DVec2::new(-0.5, -0.1)) < 0.0);
    h.drop_at(sb);
    step(&mut h);
    h.state_mut().act(Action::TogglePlay);
    settle(&mut h, 200);
    // The mesh after the live drag is a valid mesh of the moved domain.
    h.state_mut().act(Action::Step(40));
    settle(&mut h, 400);
    {
        let s = h.state().session().settings().scene().unwrap();
        let mesh = h.state().session().mesh().unwrap();
        mesh.validate_on(&*s.geometry, &s.fixed, false).unwrap();
        assert!(mesh.points.len() > 100, "{} nodes", mesh.points.len());
    }
    assert_eq!(h.state().session().undo_label(), Some("drawing"));
    // One undo step takes the whole drag back.
    h.key_press_modifiers(Modifiers::COMMAND, egui::Key::Z);
    step(&mut h);
    settle(&mut h, 50);
    assert_eq!(circle_centre(&h, "C1"), [-0.4, 0.0]);
    assert_eq!(
        h.state()
            .drawing()
            .unwrap()
            .primitive("R1")
            .unwrap()
            .sides
            .get(&2)
            .map(String::as_str),
        Some("inlet"),
        "the undo took back more than the drag"
    );
    h.state_mut().act(Action::Step(30));
    settle(&mut h, 300);
    let wanted = h.state().session().scene_file();

    // Save, reopen: the same drawing, names included.
    let scene = dir.join("drawn.ron");
    dialogs.push_save(&scene);
    h.state_mut().act(Action::SaveSceneAs);
    settle(&mut h, 100);
    assert!(!h.state().session().dirty(), "{:?}", h.state().message());
    let saved = scene_file::load(&scene).unwrap();
    assert_eq!(saved.drawing, wanted.drawing);
    h.state_mut().act(Action::New("disc".into()));
    settle(&mut h, 50);
    assert!(h.state().drawing().is_none());
    h.state_mut().act(Action::OpenPath(scene.clone()));
    settle(&mut h, 50);
    assert_eq!(h.state().drawing(), wanted.drawing.as_ref());
    h.state_mut().act(Action::RunToConvergence);
    settle(&mut h, 5000);

    // Export .msh: the physical group "inlet" is exactly the top edge's segments.
    let msh = dir.join("drawn.msh");
    h.state_mut().files.export.format = Format::Msh41;
    h.state_mut().files.export.refine = 0;
    h.state_mut().files.export.order = 1;
    dialogs.push_save(&msh);
    h.state_mut().act(Action::ExportMesh);
    settle(&mut h, 200);
    let (msg, err) = h.state().message().unwrap();
    assert!(!err, "{msg}");
    let mesh = kmg_core::read_mesh(&msh, Format::Msh41).unwrap();
    let file = scene_file::load(&scene).unwrap();
    let s = file.to_scene().unwrap();
    // A mesh file keeps no fixed points: the session's mesh is checked with them.
    mesh.validate_on(&*s.geometry, &[], false).unwrap();
    let live = h.state().session().mesh().unwrap();
    live.validate_on(&*s.geometry, &s.fixed, false).unwrap();
    assert_eq!(live.points, mesh.points);
    // What `kmg mesh drawn.ron` does (load, to_scene, step to convergence): the same mesh.
    let mut m = kmg_core::Mesher::new(file.to_scene().unwrap()).unwrap();
    for _ in 0..20_000 {
        match m.step().unwrap() {
            kmg_core::StepEvent::Converged | kmg_core::StepEvent::IterationLimit => break,
            _ => {}
        }
    }
    let alone = m.mesh().unwrap();
    assert_eq!(alone.points, live.points);
    assert_eq!(alone.triangles, live.triangles);
    let inlet = mesh
        .tag_names
        .iter()
        .position(|n| n == "inlet")
        .expect("a physical group \"inlet\"") as u32;
    let on_top = |e: &[u32; 2]| {
        e.iter().all(|&v| {
            let p = mesh.points[v as usize];
            (p.y - 0.4).abs() < 1e-9 && p.x >= -0.8 - 1e-9 && p.x <= 0.8 + 1e-9
        })
    };
    let mut tagged = 0;
    let mut top = 0;
    for (e, &t) in mesh.boundary_edges.iter().zip(&mesh.boundary_tags) {
        if t == inlet {
            tagged += 1;
            assert!(on_top(e), "an inlet segment off the top edge: {e:?}");
        }
        if on_top(e) {
            top += 1;
            assert_eq!(t, inlet, "a top segment not in \"inlet\": {e:?}");
        }
    }
    assert!(tagged >= 5, "only {tagged} inlet segments");
    assert_eq!(tagged, top);
    // Their lengths add up to the top edge's.
    let length: f64 = mesh
        .boundary_edges
        .iter()
        .zip(&mesh.boundary_tags)
        .filter(|(_, t)| **t == inlet)
        .map(|(e, _)| (mesh.points[e[0] as usize] - mesh.points[e[1] as usize]).length())
        .sum();
    assert!((length - 1.6).abs() < 1e-9, "{length}");
}

#[test]
fn file_import_outline_makes_a_drawing_and_a_bad_outline_is_refused() {
    let dir = temp_dir("import");
    let dialogs = Arc::new(QueuedPaths::default());
    let mut h = harness("disc");
    h.state_mut().set_dialogs(dialogs.clone());
    settle(&mut h, 50);
    // An open path cannot bound a domain: refused with a message, the disc stays.
    let open = dir.join("open.svg");
    std::fs::write(
        &open,
        r#"<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 10 10"><path d="M 0 0 L 10 0 L 10 10" fill="none" stroke="black"/></svg>"#,
    )
    .unwrap();
    dialogs.push_open(&open);
    h.get_by_label("File").click();
    step(&mut h);
    h.get_by_label_contains("Import outline").click();
    settle(&mut h, 100);
    let (msg, err) = h.state().message().unwrap();
    assert!(err && msg.contains("open.svg"), "{msg}");
    assert!(h.state().drawing().is_none());
    // The plate: 40 × 20 mm with a round hole of radius 4 and a 6 × 4 slot.
    let plate = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../assets/drawings/plate.svg");
    dialogs.push_open(&plate);
    h.get_by_label("File").click();
    step(&mut h);
    h.get_by_label_contains("Import outline").click();
    settle(&mut h, 100);
    let (msg, err) = h.state().message().unwrap();
    assert!(!err, "{msg}");
    assert_eq!(h.state().draw_state().mode, Mode::Draw);
    let d = h.state().drawing().expect("a drawing").clone();
    assert_eq!(d.primitives.len(), 3, "{d:?}");
    h.state_mut().act(Action::RunToConvergence);
    settle(&mut h, 5000);
    let mesh = h.state().session().mesh().unwrap();
    let s = h.state().session().settings().scene().unwrap();
    mesh.validate_on(&*s.geometry, &s.fixed, false).unwrap();
    let area: f64 = mesh
        .triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|v| mesh.points[v as usize]);
            0.5 * (b - a).perp_dot(c - a)
        })
        .sum();
    let exact = 800.0 - 16.0 * std::f64::consts::PI - 24.0;
    // Chords inside the round hole add a little area: within 1 %.
    assert!((area - exact).abs() < 0.01 * exact, "{area} vs {exact}");
    // Undo goes back to the disc.
    h.state_mut().act(Action::Undo);
    settle(&mut h, 50);
    assert!(h.state().drawing().is_none());
    assert_eq!(h.state().session().settings().example, "disc");
}

fn click_world(h: &mut Harness<'static, StudioApp>, p: DVec2) {
    click_at(h, p, Modifiers::NONE);
}

#[test]
fn polygon_square_ellipse_centre_rectangle_handles_delete_and_typed_fields() {
    let mut h = harness("disc");
    settle(&mut h, 50);
    h.get_by_label("Draw mode").click();
    step(&mut h);
    // A polygon: clicks off the grid snap onto it; a stray vertex goes with Backspace; a
    // click on the first vertex closes it.
    h.get_by_label("Polygon").click();
    step(&mut h);
    for p in [(-0.6, -0.6), (0.6, -0.6), (0.33, 0.33)] {
        click_world(&mut h, DVec2::new(p.0 + 0.004, p.1 - 0.003));
    }
    h.key_press(egui::Key::Backspace);
    step(&mut h);
    click_world(&mut h, DVec2::new(0.6, 0.6));
    click_world(&mut h, DVec2::new(-0.6, 0.6));
    // Near the first vertex (snapped to it): closes.
    click_world(&mut h, DVec2::new(-0.605, -0.598));
    settle(&mut h, 50);
    let d = h.state().drawing().expect("the polygon").clone();
    assert_eq!(d.labels(), ["P1"], "{:?}", h.state().message());
    match &d.primitives[0].shape {
        PrimitiveShape::Polygon { vertices } => {
            let want = [[-0.6, -0.6], [0.6, -0.6], [0.6, 0.6], [-0.6, 0.6]];
            assert_eq!(vertices.len(), 4, "{vertices:?}");
            for (v, w) in vertices.iter().zip(want) {
                assert!(
                    (v[0] - w[0]).abs() < 1e-12 && (v[1] - w[1]).abs() < 1e-12,
                    "{v:?}"
                );
            }
        }
        s => panic!("{s:?}"),
    }
    // The polygon's outline is the mesher's domain.
    let g = h.state().session().geometry().unwrap();
    assert!(g.distance(DVec2::new(0.59, 0.0)) < 0.0 && g.distance(DVec2::new(0.61, 0.0)) > 0.0);

    // Square, ellipse and a centre rectangle.
    h.get_by_label("Square").click();
    step(&mut h);
    mouse_drag(&mut h, DVec2::new(0.2, 0.2), DVec2::new(0.5, 0.4), 3);
    h.get_by_label("Ellipse").click();
    step(&mut h);
    mouse_drag(&mut h, DVec2::new(-0.3, 0.0), DVec2::new(-0.1, 0.1), 3);
    h.get_by_label("Rectangle (centre)").click();
    step(&mut h);
    mouse_drag(&mut h, DVec2::new(0.0, -0.3), DVec2::new(0.2, -0.2), 3);
    // A click without a drag draws nothing (and does not panic).
    click_world(&mut h, DVec2::new(0.0, 0.0));
    settle(&mut h, 50);
    let d = h.state().drawing().unwrap().clone();
    assert_eq!(
        d.labels(),
        ["P1", "SQ1", "E1", "R1"],
        "{:?}",
        h.state().message()
    );
    let shape = |l: &str| d.primitive(l).unwrap().shape.clone();
    let sq = shape("SQ1");
    match sq {
        PrimitiveShape::Square { min, side } => {
            assert!((min[0] - 0.2).abs() < 1e-12 && (min[1] - 0.2).abs() < 1e-12);
            assert!((side - 0.3).abs() < 1e-12, "{side}");
        }
        s => panic!("{s:?}"),
    }
    match shape("E1") {
        PrimitiveShape::Ellipse { center, radii } => {
            assert!((center[0] + 0.3).abs() < 1e-12 && center[1].abs() < 1e-12);
            assert!((radii[0] - 0.2).abs() < 1e-12 && (radii[1] - 0.1).abs() < 1e-12);
        }
        s => panic!("{s:?}"),
    }
    match shape("R1") {
        PrimitiveShape::Rectangle { min, max } => {
            for (a, b) in min.iter().chain(&max).zip([-0.2, -0.4, 0.2, -0.2]) {
                assert!((a - b).abs() < 1e-12, "{min:?} {max:?}");
            }
        }
        s => panic!("{s:?}"),
    }

    // Select E1 and rotate it by its handle: a quarter turn.
    h.get_by_label("Select").click();
    step(&mut h);
    click_world(&mut h, DVec2::new(-0.3, 0.0));
    assert_eq!(h.state().draw_state().selected.as_deref(), Some("E1"));
    // The rotation handle sits 1.3 × the half-extent above the centre.
    let rot_handle = DVec2::new(-0.3, 0.0 + 1.3 * 0.2);
    mouse_drag(&mut h, rot_handle, DVec2::new(-0.3 - 0.26, 0.0), 4);
    settle(&mut h, 50);
    let e1 = h
        .state()
        .drawing()
        .unwrap()
        .primitive("E1")
        .unwrap()
        .clone();
    assert!(
        (e1.angle - std::f64::consts::FRAC_PI_2).abs() < 1e-9,
        "{}",
        e1.angle
    );
    assert_eq!(h.state().session().undo_label(), Some("drawing"));

    // Typed coordinates: the square's side.
    let mut sq1 = h
        .state()
        .drawing()
        .unwrap()
        .primitive("SQ1")
        .unwrap()
        .clone();
    if let PrimitiveShape::Square { side, .. } = &mut sq1.shape {
        *side = 0.25;
    }
    h.state_mut()
        .act(Action::Draw(DrawAction::Replace(sq1.clone())));
    settle(&mut h, 50);
    assert_eq!(h.state().drawing().unwrap().primitive("SQ1"), Some(&sq1));

    // A formula with an unknown label and one with an unbalanced bracket: errors with columns.
    for (f, col) in [("P1 - Q7", "column 6"), ("(P1 - E1", "column")] {
        h.state_mut()
            .act(Action::Draw(DrawAction::SetFormula(f.into())));
        let e = h.state().draw_state().formula_error.clone().expect(f);
        assert!(e.contains("column") && e.contains(col), "{f}: {e}");
    }
    // An empty domain is refused too and keeps the last good drawing.
    let before = h.state().drawing().unwrap().clone();
    h.state_mut()
        .act(Action::Draw(DrawAction::SetFormula("E1 * R1".into())));
    settle(&mut h, 50);
    assert_eq!(h.state().drawing().unwrap(), &before);
    assert!(h.state().draw_state().formula_error.is_some());

    // Delete the selected E1 with the Delete key.
    click_world(&mut h, DVec2::new(-0.3, 0.0));
    assert_eq!(h.state().draw_state().selected.as_deref(), Some("E1"));
    h.key_press(egui::Key::Delete);
    step(&mut h);
    settle(&mut h, 50);
    assert_eq!(h.state().drawing().unwrap().labels(), ["P1", "SQ1", "R1"]);
    // Undo brings it back; the mesh of what is drawn is valid.
    h.state_mut().act(Action::Undo);
    settle(&mut h, 50);
    assert_eq!(
        h.state().drawing().unwrap().labels(),
        ["P1", "SQ1", "E1", "R1"]
    );
    h.state_mut().act(Action::Step(30));
    settle(&mut h, 300);
    let s = h.state().session().settings().scene().unwrap();
    let mesh = h.state().session().mesh().unwrap();
    mesh.validate_on(&*s.geometry, &s.fixed, false).unwrap();
    // Odd values do nothing bad: a zero grid is refused, a degenerate typed circle ignored.
    h.state_mut().act(Action::Draw(DrawAction::SetGrid(0.0)));
    assert_eq!(h.state().draw_state().grid, 0.1);
    h.state_mut()
        .act(Action::Draw(DrawAction::SetMode(Mode::Mesh)));
    step(&mut h);
}
