//! Every edit of a drawing ends in a converged mesh of the new input without a button
//! pressed: a handle drag on a converged mesh, a drag on a paused one, an undo, a new h0; and
//! an export of a mesh that is not converged asks first.

use std::sync::Arc;

use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use kmg_app::app::draw_tool::{DrawAction, Tool};
use kmg_app::files::QueuedPaths;
use kmg_app::session::Command;
use kmg_app::{Action, StudioApp};
use kmg_core::DVec2;
use kmg_core::drawing::PrimitiveShape;

mod common;
use common::{harness, mesh_area, plate, settle, step};

/// The mesh shown is converged, valid on the running domain, and covers it (no tear): its
/// area is the plate's within 1 % (the chords of the holes cut off a little).
fn assert_converged_plate(h: &Harness<'static, StudioApp>, what: &str) {
    let s = h.state().session();
    assert!(
        s.converged(),
        "{what}: not converged (iteration {}, {})",
        s.iteration(),
        s.last_event_text()
    );
    let scene = s.settings().scene().unwrap();
    let mesh = s.mesh().unwrap();
    mesh.validate_on(&*scene.geometry, &scene.fixed, false)
        .unwrap_or_else(|e| panic!("{what}: {e}"));
    let exact = 2.0 - 2.0 * std::f64::consts::PI * 0.04;
    let area = mesh_area(&mesh);
    assert!(
        (area - exact).abs() < 0.01 * exact,
        "{what}: area {area} against {exact} (a torn mesh)"
    );
    let q = mesh.qualities().into_iter().fold(1.0, f64::min);
    assert!(q > 0.3, "{what}: q_min {q}");
}

fn centre(h: &Harness<'static, StudioApp>, label: &str) -> [f64; 2] {
    match &h.state().drawing().unwrap().primitive(label).unwrap().shape {
        PrimitiveShape::Circle { center, .. } => *center,
        s => panic!("{s:?}"),
    }
}

/// A Select-tool drag from `a` to `b` in a few moves, a frame each.
fn select_drag(h: &mut Harness<'static, StudioApp>, a: DVec2, b: DVec2) {
    h.state_mut()
        .act(Action::Draw(DrawAction::SetTool(Tool::Select)));
    h.state_mut().act(Action::Draw(DrawAction::Press(a)));
    step(h);
    for k in 1..=4 {
        let p = a + (b - a) * (k as f64 / 4.0);
        h.state_mut().act(Action::Draw(DrawAction::Drag(p)));
        step(h);
    }
    h.state_mut().act(Action::Draw(DrawAction::Release(b)));
    step(h);
}

#[test]
fn a_drag_resize_undo_and_h0_on_a_converged_mesh_each_end_converged_without_play() {
    let mut h = harness("disc");
    settle(&mut h);
    plate(&mut h);
    h.state_mut().act(Action::RunToConvergence);
    settle(&mut h);
    assert_converged_plate(&h, "the plate");

    // Drag C1 by its body: the mesh flows onto the moved hole and converges again.
    select_drag(&mut h, DVec2::new(-0.5, 0.0), DVec2::new(-0.4, 0.1));
    assert_eq!(centre(&h, "C1"), [-0.4, 0.1]);
    settle(&mut h);
    assert_converged_plate(&h, "after the drag");
    let g = h.state().session().geometry().unwrap();
    assert!(g.distance(DVec2::new(-0.4, 0.1)) > 0.0, "the hole moved");

    // Undo: the hole is back, converged again.
    h.state_mut().act(Action::Undo);
    settle(&mut h);
    assert_eq!(centre(&h, "C1"), [-0.5, 0.0]);
    assert_converged_plate(&h, "after the undo");

    // A new h0 (a restart) ends converged too.
    h.state_mut().act(Action::Session(Command::SetH0(0.08)));
    settle(&mut h);
    assert_converged_plate(&h, "after h0 = 0.08");
}

#[test]
fn a_drag_on_a_paused_unconverged_mesh_ends_converged() {
    let mut h = harness("disc");
    settle(&mut h);
    plate(&mut h);
    // Paused after a few steps.
    h.state_mut().act(Action::Step(3));
    settle(&mut h);
    select_drag(&mut h, DVec2::new(0.5, 0.0), DVec2::new(0.5, 0.2));
    assert_eq!(centre(&h, "C2"), [0.5, 0.2]);
    settle(&mut h);
    assert_converged_plate(&h, "after a drag on a paused mesh");
}

#[test]
fn an_export_of_a_mesh_that_is_not_converged_asks_first() {
    let dir = std::env::temp_dir().join(format!("kmg-export-ask-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let dialogs = Arc::new(QueuedPaths::default());
    let mut h = harness("disc");
    h.state_mut().set_dialogs(dialogs.clone());
    settle(&mut h);
    h.state_mut().act(Action::Step(3));
    settle(&mut h);
    assert!(!h.state().session().converged());
    let out = dir.join("early.msh");
    dialogs.push_save(&out);
    h.state_mut().act(Action::ExportMesh);
    settle(&mut h);
    assert!(
        !out.exists(),
        "an unconverged mesh was written without a word"
    );
    // The question names the state; "Export anyway" writes it.
    h.get_by_label("Export anyway").click();
    settle(&mut h);
    assert!(out.exists(), "{:?}", h.state().message());
    let mesh = kmg_core::read_mesh(&out, kmg_core::Format::Msh41).unwrap();
    mesh.validate().unwrap();
}
