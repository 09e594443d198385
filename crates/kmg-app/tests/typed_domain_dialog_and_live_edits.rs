//! The studio's typed domains and file dialog, driven through its UI with egui_kittest: a typed domain
//! larger than the scene's box meshes whole, the in-app file dialog without a portal, the
//! domain list asks about unsaved changes and is undoable, and the worker driven through edits
//! during a run.

use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant};

use egui::accesskit::Role;
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use kmg_app::files::NoDialogs;
use kmg_app::session::Command;
use kmg_app::{Action, StudioApp};
use kmg_core::{DVec2, Distance, Expression, scene_file};

mod common;
use common::{harness, harness_h0, step};

const PLATE: &str =
    "max(drectangle(x,y,-1,1,-0.5,0.5), -dcircle(x,y,-0.4,0,0.2), -dcircle(x,y,0.4,0,0.2))";

fn settle(h: &mut Harness<'static, StudioApp>) {
    let end = Instant::now() + Duration::from_secs(300);
    step(h);
    while h.state().busy() {
        assert!(Instant::now() < end, "still busy after 300 s");
        step(h);
        std::thread::sleep(Duration::from_millis(2));
    }
    step(h);
}

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("kmg-scenes-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn a_typed_plate_larger_than_the_hooks_box_meshes_whole() {
    let mut h = harness("hook");
    settle(&mut h);
    let hook_box = h.state().session().bbox().unwrap();
    // The plate runs out of the hook's box.
    let plate = Expression::distance(PLATE).unwrap();
    assert!(
        !(hook_box.min[0] < -1.0 && hook_box.max[0] > 1.0),
        "{hook_box:?} already holds the plate: the test would prove nothing"
    );
    // Typed into the d field and applied with Enter.
    h.query_all_by_role(Role::MultilineTextInput)
        .next()
        .unwrap()
        .focus();
    step(&mut h);
    h.query_all_by_role(Role::MultilineTextInput)
        .next()
        .unwrap()
        .type_text(PLATE);
    step(&mut h);
    h.key_press(egui::Key::Enter);
    step(&mut h);
    assert!(
        h.state().distance_error().is_none(),
        "{:?}",
        h.state().distance_error()
    );
    settle(&mut h);
    let s = h.state().session();
    // The box followed the domain and the domain does not run out of it.
    let b = s.bbox().unwrap();
    assert!(
        b.min[0] < -1.0 && b.max[0] > 1.0 && b.min[1] < -0.5 && b.max[1] > 0.5,
        "{b:?}"
    );
    assert_eq!(s.domain_leaves_box(), None);
    // The hook's fixed points were not carried into the plate.
    assert!(s.fixed_points().is_empty(), "{:?}", s.fixed_points());
    h.get_by_label("Run to convergence").click();
    settle(&mut h);
    let s = h.state().session();
    assert!(s.converged(), "{}", s.last_event_text());
    let mesh = s.mesh().unwrap();
    mesh.validate().unwrap();
    // Whole: nodes reach all four sides of the plate and the holes' edges.
    let (mut lo, mut hi) = (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY));
    for p in &mesh.points {
        lo = lo.min(*p);
        hi = hi.max(*p);
        assert!(plate.distance(*p) < 1e-3, "node {p:?} outside the plate");
    }
    assert!(
        (lo.x + 1.0).abs() < 1e-3 && (hi.x - 1.0).abs() < 1e-3,
        "{lo:?} {hi:?}"
    );
    assert!(
        (lo.y + 0.5).abs() < 1e-3 && (hi.y - 0.5).abs() < 1e-3,
        "{lo:?} {hi:?}"
    );
    assert!(s.quality_stats().q_min >= s.settings().q_min);
    // Area: 2 × 1 minus two discs of radius 0.2, within the boundary's polygonal error.
    let area: f64 = mesh
        .triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| mesh.points[i as usize]);
            0.5 * (b - a).perp_dot(c - a)
        })
        .sum();
    let exact = 2.0 - 2.0 * std::f64::consts::PI * 0.04;
    assert!((area - exact).abs() < 0.02, "area {area} vs {exact}");
    // The view was fitted to the new box: its corners are on screen.
    let v = *h.state().view();
    for p in [[b.min[0], b.min[1]], [b.max[0], b.max[1]]] {
        assert!(
            v.rect
                .expand(1.0)
                .contains(v.screen_from_world(DVec2::from(p)))
        );
    }
}

#[test]
fn without_a_portal_the_in_app_dialog_saves_a_scene_that_reopens_equal() {
    let dir = temp_dir("dialog");
    let mut h = harness("lshape");
    settle(&mut h);
    h.state_mut()
        .set_dialogs(Arc::new(NoDialogs("no portal in this test".to_owned())));
    h.state_mut().act(Action::Session(Command::SetQMin(0.62)));
    step(&mut h);
    h.state_mut().act(Action::SaveSceneAs);
    step(&mut h);
    let d = h
        .state()
        .in_app_dialog()
        .expect("the in-app dialog")
        .clone();
    assert!(d.save);
    assert_eq!(d.path, "lshape.ron", "the name comes from the scene");
    let (msg, err) = h.state().message().unwrap();
    assert!(err && msg.contains("no portal in this test"), "{msg}");
    assert!(
        h.query_all_by_label_contains("no portal in this test")
            .count()
            >= 2,
        "the reason is in the dialog and in the status line"
    );
    // Type a whole path into the path field and press Save.
    let path = dir.join("saved.ron");
    let field = h.get_by_label("path");
    field.focus();
    step(&mut h);
    for _ in 0..20 {
        h.key_press(egui::Key::Backspace);
    }
    step(&mut h);
    h.get_by_label("path").type_text(path.to_str().unwrap());
    step(&mut h);
    h.get_by_label("Save").click();
    step(&mut h);
    assert!(h.state().in_app_dialog().is_none());
    assert!(path.is_file(), "{}", h.state().message().unwrap().0);
    let saved = h.state().session().scene_file();
    let read = scene_file::load(&path).unwrap();
    assert_eq!(read, saved);
    assert_eq!(read.params.q_min, 0.62);
    // Open it again through the in-app dialog: the folder listing shows it; double-click.
    h.state_mut().act(Action::New("disc".to_owned()));
    settle(&mut h);
    h.state_mut().act(Action::OpenScene);
    step(&mut h);
    let d = h.state().in_app_dialog().expect("the in-app dialog");
    assert!(!d.save);
    assert!(
        d.entries.iter().any(|(n, dir)| n == "saved.ron" && !dir),
        "{:?}",
        d.entries
    );
    // Browse: the dialog lists the scene's folder; pick the file by the path field.
    h.get_by_label("path").focus();
    step(&mut h);
    h.get_by_label("path").type_text(path.to_str().unwrap());
    step(&mut h);
    h.get_by_label("Open").click();
    settle(&mut h);
    assert!(h.state().in_app_dialog().is_none());
    assert_eq!(h.state().session().scene_file(), saved);
    assert_eq!(h.state().scene_path(), Some(path.as_path()));
    // A folder that does not exist is refused in the dialog, with words.
    h.state_mut().act(Action::SaveSceneAs);
    step(&mut h);
    h.get_by_label("path").focus();
    step(&mut h);
    for _ in 0..200 {
        h.key_press(egui::Key::Backspace);
    }
    h.get_by_label("path")
        .type_text(dir.join("no/such/x.ron").to_str().unwrap());
    step(&mut h);
    h.get_by_label("Save").click();
    step(&mut h);
    let d = h.state().in_app_dialog().expect("still open");
    assert!(d.error.as_deref().unwrap_or("").contains("does not exist"));
    h.get_by_label("Cancel").click();
    step(&mut h);
    assert!(h.state().in_app_dialog().is_none());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn switching_domain_asks_about_unsaved_changes_and_is_undoable() {
    let mut h = harness("hook");
    settle(&mut h);
    // An edit: a typed size function makes the scene dirty.
    h.state_mut().act(Action::Session(Command::SetSizeExpr(
        "1 + abs(d)".to_owned(),
    )));
    settle(&mut h);
    assert!(h.state().session().dirty());
    let typed = h.state().session().settings().clone();
    // Click another entry of the Domain list: the question, nothing thrown away yet.
    h.get_by_label("lshape").click();
    step(&mut h);
    assert!(matches!(h.state().confirming(), Some(Action::New(n)) if n == "lshape"));
    assert_eq!(h.state().session().settings(), &typed);
    h.step();
    h.step();
    h.get_by_label("Cancel").click();
    step(&mut h);
    assert!(h.state().confirming().is_none());
    assert_eq!(h.state().session().settings(), &typed);
    // Asked again and discarded: the L-shape, and undo brings the typed hook back.
    h.get_by_label("lshape").click();
    step(&mut h);
    h.step();
    h.step();
    h.get_by_label("Discard changes").click();
    settle(&mut h);
    assert_eq!(h.state().session().settings().example, "lshape");
    assert_eq!(h.state().session().undo_label(), Some("domain"));
    h.state_mut().act(Action::Undo);
    settle(&mut h);
    let s = h.state().session();
    assert_eq!(s.settings(), &typed);
    assert_eq!(
        s.settings().size_expr.as_ref().unwrap().text(),
        "1 + abs(d)"
    );
    s.mesh().unwrap().validate().unwrap();
}

#[test]
fn the_worker_takes_edits_during_a_run_and_ends_with_a_valid_mesh() {
    // The hook at h0 / 2.5 (some 10 000 nodes): the multilevel schedule ends the example's
    // own run before the edits are done.
    let mut h = harness_h0("hook", Some(0.005));
    settle(&mut h);
    h.state_mut().act(Action::TogglePlay);
    h.state_mut().run.max_speed = true;
    step(&mut h);
    let mut last = 0;
    let mut seen_progress = 0;
    let edits: Vec<Command> = vec![
        Command::SetQMin(0.55),
        Command::SetAlpha(0.6),
        Command::AddFixed(DVec2::new(0.1, 0.3)),
        Command::SetForce(kmg_core::ForceLaw::PerssonStrang),
        Command::MoveFixed {
            from: DVec2::new(0.1, 0.3),
            to: DVec2::new(0.12, 0.28),
        },
        Command::SetQMin(0.6),
    ];
    for (k, c) in edits.into_iter().enumerate() {
        h.state_mut().act(Action::Session(c.clone()));
        for _ in 0..3 {
            step(&mut h);
        }
        // The worker runs on its own thread: on a loaded machine wait (up to 10 s) for its
        // next step to show, unless the run is over.
        let deadline = std::time::Instant::now() + std::time::Duration::from_secs(10);
        while h.state().session().iteration() <= last
            && !h.state().session().finished()
            && std::time::Instant::now() < deadline
        {
            step(&mut h);
            std::thread::sleep(std::time::Duration::from_millis(2));
        }
        let s = h.state().session();
        assert!(s.error().is_none(), "edit {k} {c:?}: {:?}", s.error());
        // The run goes on (or has converged and an edit reopened it).
        assert!(
            s.iteration() >= last,
            "went back: {} < {last}",
            s.iteration()
        );
        if s.iteration() > last {
            seen_progress += 1;
        }
        last = s.iteration();
    }
    assert!(seen_progress >= 2, "the mesher hardly ran while edited");
    h.state_mut().act(Action::RunToConvergence);
    settle(&mut h);
    let s = h.state().session();
    assert!(s.converged(), "{}", s.last_event_text());
    let mesh = s.mesh().unwrap();
    mesh.validate().unwrap();
    assert!(mesh.points.contains(&DVec2::new(0.12, 0.28)));
    assert!(s.quality_stats().q_min >= 0.6);
    let (q_min, force) = s
        .with_mesher(|m| (m.scene().params.q_min, m.scene().params.force))
        .unwrap();
    assert_eq!(q_min, 0.6);
    assert_eq!(force, kmg_core::ForceLaw::PerssonStrang);
    // The history the plots show has every step, once.
    let its: Vec<usize> = s.history().iter().map(|p| p.iteration).collect();
    assert!(its.windows(2).all(|w| w[1] == w[0] + 1), "{its:?}");
    assert_eq!(its.last().copied(), Some(s.iteration()));
}
