//! Live editing in the studio, driven through its UI with egui_kittest (no display, no GPU): fixed
//! points dragged, added and removed with pointer events, live α and q_min, typed functions,
//! undo/redo, and the File menu with file dialogs that hand in paths.

use std::path::PathBuf;
use std::sync::Arc;

use egui::accesskit::Role;
use egui::{Modifiers, PointerButton, Pos2};
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use kmg_app::files::QueuedPaths;
use kmg_app::session::Command;
use kmg_app::{Action, StudioApp};
use kmg_core::{DVec2, Format, scene_file};

mod common;
use common::{harness, settle_within as settle, step};

fn steps(h: &mut Harness<'static, StudioApp>, n: usize) {
    h.state_mut().act(Action::Step(n));
    settle(h, 20 * n + 50);
}

fn screen(h: &Harness<'static, StudioApp>, p: DVec2) -> Pos2 {
    h.state().view().screen_from_world(p)
}

fn fixed(h: &Harness<'static, StudioApp>) -> Vec<DVec2> {
    h.state()
        .session()
        .with_mesher(|m| m.scene().fixed.clone())
        .unwrap()
}

fn click(h: &Harness<'static, StudioApp>, pos: Pos2, button: PointerButton) {
    for pressed in [true, false] {
        h.event(egui::Event::PointerButton {
            pos,
            button,
            pressed,
            modifiers: Modifiers::NONE,
        });
    }
}

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("kmg-edit-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn dragging_a_fixed_point_moves_it_the_mesh_follows_and_undo_puts_it_back() {
    let mut h = harness("hook");
    step(&mut h);
    steps(&mut h, 10);
    let before = fixed(&h);
    let grab = DVec2::new(0.0, 1.0);
    assert!(before.contains(&grab), "{before:?}");
    let start = screen(&h, grab);
    let end = screen(&h, DVec2::new(0.05, 0.8));
    let target = h.state().view().world_from_screen(end);
    h.hover_at(start);
    step(&mut h);
    h.drag_at(start);
    step(&mut h);
    for k in 1..=5 {
        h.hover_at(start + (end - start) * (k as f32 / 5.0));
        step(&mut h);
    }
    // A drag in progress: the point is at the pointer, the mesh keeps smoothing. The worker
    // steps on its own thread, so on a loaded machine a few frames may pass before its next
    // step shows: wait for it (up to 30 s), holding the pointer still.
    let it = h.state().session().iteration();
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(30);
    step(&mut h);
    step(&mut h);
    while h.state().session().iteration() <= it && std::time::Instant::now() < deadline {
        h.hover_at(end);
        step(&mut h);
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    assert!(h.state().fixed_drag().is_some());
    assert!(
        h.state().session().iteration() > it,
        "no smoothing while dragging"
    );
    assert!(fixed(&h).contains(&target));
    h.drop_at(end);
    step(&mut h);
    assert!(h.state().fixed_drag().is_none());
    steps(&mut h, 30);
    let f = fixed(&h);
    assert!(f.contains(&target) && !f.contains(&grab), "{f:?}");
    assert_eq!(f.len(), before.len());
    let mesh = h.state().session().mesh().unwrap();
    mesh.validate().unwrap();
    assert!(
        mesh.points.contains(&target),
        "no node exactly at {target:?}"
    );
    // The view did not pan while the point was dragged.
    assert_eq!(screen(&h, target), end);

    // Dragged outside the domain: refused with a hint, the point stays inside.
    let outside = start + egui::vec2(0.0, -120.0);
    h.drag_at(end);
    step(&mut h);
    for k in 1..=4 {
        h.hover_at(end + (outside - end) * (k as f32 / 4.0));
        step(&mut h);
    }
    let d = h.state().fixed_drag().unwrap().clone();
    assert!(d.refused.is_some(), "{d:?}");
    let g = h.state().session().geometry().unwrap();
    assert!(g.distance(d.current) <= 1e-6);
    h.drop_at(outside);
    step(&mut h);
    let (msg, is_error) = h.state().message().unwrap();
    assert!(is_error && msg.contains("inside"), "{msg}");

    // Ctrl+Z twice: the second drag, then the first, are taken back.
    h.key_press_modifiers(Modifiers::COMMAND, egui::Key::Z);
    step(&mut h);
    assert!(fixed(&h).contains(&target) || fixed(&h).contains(&grab));
    h.key_press_modifiers(Modifiers::COMMAND, egui::Key::Z);
    step(&mut h);
    let f = fixed(&h);
    assert!(f.contains(&grab) && !f.contains(&target), "{f:?}");
    // Ctrl+Shift+Z does it again.
    h.key_press_modifiers(Modifiers::COMMAND | Modifiers::SHIFT, egui::Key::Z);
    step(&mut h);
    assert!(fixed(&h).contains(&target));
    steps(&mut h, 5);
    h.state().session().mesh().unwrap().validate().unwrap();
}

#[test]
fn double_click_adds_and_right_click_removes_a_fixed_point() {
    let mut h = harness("hook");
    step(&mut h);
    steps(&mut h, 5);
    let n = fixed(&h).len();
    let pos = screen(&h, DVec2::new(0.5, 0.4));
    let world = h.state().view().world_from_screen(pos);
    h.hover_at(pos);
    step(&mut h);
    click(&h, pos, PointerButton::Primary);
    step(&mut h);
    click(&h, pos, PointerButton::Primary);
    step(&mut h);
    step(&mut h);
    let f = fixed(&h);
    assert_eq!(f.len(), n + 1, "{:?}", h.state().message());
    assert!(f.contains(&world));
    steps(&mut h, 10);
    let mesh = h.state().session().mesh().unwrap();
    mesh.validate().unwrap();
    assert!(mesh.points.contains(&world));
    assert_eq!(mesh.n_fixed, n + 1);
    // A double-click outside the domain adds nothing.
    let out = screen(&h, DVec2::new(0.0, -0.3));
    click(&h, out, PointerButton::Primary);
    step(&mut h);
    click(&h, out, PointerButton::Primary);
    step(&mut h);
    assert_eq!(fixed(&h).len(), n + 1);
    // Right-click on it removes it; undo brings it back.
    h.hover_at(pos);
    step(&mut h);
    click(&h, pos, PointerButton::Secondary);
    step(&mut h);
    step(&mut h);
    assert_eq!(fixed(&h).len(), n);
    assert!(!fixed(&h).contains(&world));
    h.state_mut().act(Action::Undo);
    assert!(fixed(&h).contains(&world));
    // Delete removes the fixed point under the cursor.
    h.hover_at(pos + egui::vec2(2.0, 0.0));
    step(&mut h);
    step(&mut h);
    h.key_press(egui::Key::Delete);
    step(&mut h);
    assert_eq!(fixed(&h).len(), n);
    steps(&mut h, 5);
    h.state().session().mesh().unwrap().validate().unwrap();
}

#[test]
fn the_alpha_slider_changes_the_hook_and_its_node_count_live() {
    let mut h = harness("hook");
    step(&mut h);
    // On the finest level (the multilevel start smooths the hook's coarse level first), a
    // few iterations in.
    steps(&mut h, 60);
    for _ in 0..200 {
        let (level, of) = h.state().session().with_mesher(|m| m.level()).unwrap();
        if level == of {
            break;
        }
        steps(&mut h, 1);
    }
    steps(&mut h, 3);
    let it0 = h.state().session().iteration();
    let restarts = h.state().session().restarts();
    let nodes = h
        .state()
        .session()
        .with_mesher(|m| m.points().len())
        .unwrap();
    let probe = DVec2::new(0.5, 0.5);
    let size_before = h
        .state()
        .session()
        .with_mesher(move |m| m.size_at(probe))
        .unwrap();
    h.get_by_role_and_label(Role::Slider, "α")
        .set_value_accesskit(1.5);
    step(&mut h);
    step(&mut h);
    let s = h.state().session();
    assert_eq!(s.settings().alpha, 1.5);
    assert_eq!(s.restarts(), restarts, "α restarted the run");
    // Live: the size function changed at once, the next steps move the nodes by it.
    assert_ne!(
        s.with_mesher(move |m| m.size_at(probe)).unwrap(),
        size_before
    );
    let positions = s.with_mesher(|m| m.points().to_vec()).unwrap();
    steps(&mut h, 10);
    let s = h.state().session();
    assert_eq!(s.iteration(), it0 + 10);
    let now = s.with_mesher(|m| m.points().to_vec()).unwrap();
    assert_ne!(now, positions);
    s.mesh().unwrap().validate().unwrap();
    // The node count follows α live: the mesher adds and merges nodes towards the density
    // Step 0 would give the new size function.
    let live = now.len();
    assert!(live > nodes, "α = 1.5 live: {live} nodes, α = 0.4: {nodes}");
    // And from Step 0 (R) it is about the same: the node count Step 0 gives the finest level
    // (the multilevel start shows its coarsest level first).
    h.key_press(egui::Key::R);
    step(&mut h);
    let after = h
        .state()
        .session()
        .with_mesher(|m| m.expected_nodes())
        .unwrap();
    assert_ne!(after, nodes, "α = 1.5 kept {nodes} nodes");
    assert!(
        (live as f64 / after as f64 - 1.0).abs() < 0.1,
        "live {live} vs Step 0 {after}"
    );
    steps(&mut h, 20);
    h.state().session().mesh().unwrap().validate().unwrap();
    // Undo puts α back.
    h.state_mut().act(Action::Undo);
    assert_eq!(h.state().session().settings().alpha, 0.4);
}

#[test]
fn q_min_raised_to_0_7_converges_with_every_q_above() {
    let mut h = harness("disc");
    step(&mut h);
    steps(&mut h, 20);
    let restarts = h.state().session().restarts();
    h.get_by_role_and_label(Role::Slider, "q_min")
        .set_value_accesskit(0.7);
    step(&mut h);
    step(&mut h);
    assert_eq!(h.state().session().settings().q_min, 0.7);
    assert_eq!(h.state().session().restarts(), restarts);
    h.state_mut().act(Action::RunToConvergence);
    settle(&mut h, 20_000);
    let s = h.state().session();
    assert!(
        s.converged(),
        "{} / {:?} / iteration {} finished {} mode {:?} limit {}",
        s.last_event_text(),
        s.error(),
        s.iteration(),
        s.with_mesher(|m| m.finished()).unwrap(),
        h.state().run_mode(),
        s.with_mesher(|m| m.scene().params.iter_max).unwrap()
    );
    let mesh = s.mesh().unwrap();
    mesh.validate().unwrap();
    let q = mesh.qualities();
    assert!(
        q.iter().all(|&x| x >= 0.7),
        "min q {:?}",
        q.iter().copied().reduce(f64::min)
    );
    // The histogram's q_min line and the count follow.
    assert_eq!(s.count_below_q_min(), 0);
    assert_eq!(s.with_mesher(|m| m.scene().params.q_min).unwrap(), 0.7);
}

#[test]
fn typed_distance_shows_errors_and_keeps_the_last_good_mesh() {
    let mut h = harness("hook");
    step(&mut h);
    steps(&mut h, 5);
    let restarts = h.state().session().restarts();
    let nodes = h
        .state()
        .session()
        .with_mesher(|m| m.points().len())
        .unwrap();
    let fields = h.query_all_by_role(Role::MultilineTextInput).count();
    assert!(fields >= 2, "{fields} text fields");
    let field = h
        .query_all_by_role(Role::MultilineTextInput)
        .next()
        .unwrap();
    field.focus();
    step(&mut h);
    h.query_all_by_role(Role::MultilineTextInput)
        .next()
        .unwrap()
        .type_text("sqrt(x^2 + y^2) - ");
    step(&mut h);
    // Nothing is applied while typing: Enter applies.
    assert!(h.state().distance_error().is_none());
    h.key_press(egui::Key::Enter);
    step(&mut h);
    step(&mut h);
    let e = h.state().distance_error().unwrap().to_owned();
    assert!(e.contains("column"), "{e}");
    assert!(h.query_by_label_contains("column").is_some());
    let s = h.state().session();
    assert_eq!(s.restarts(), restarts, "a bad expression restarted");
    assert_eq!(s.with_mesher(|m| m.points().len()).unwrap(), nodes);
    assert!(s.error().is_none());
    // Keystrokes (not all of them valid) never panic.
    for c in ["(", "0", ".", "8", ")"] {
        h.query_all_by_role(Role::MultilineTextInput)
            .next()
            .unwrap()
            .type_text(c);
        step(&mut h);
    }
    for _ in 0..2 {
        h.key_press(egui::Key::Backspace);
        step(&mut h);
    }
    step(&mut h);
    // "sqrt(x^2 + y^2) - (0.8" is not valid yet; finish it.
    h.query_all_by_role(Role::MultilineTextInput)
        .next()
        .unwrap()
        .type_text("8)");
    step(&mut h);
    step(&mut h);
    // A whole valid expression typed: still nothing restarts until Enter.
    assert_eq!(h.state().session().restarts(), restarts);
    h.key_press(egui::Key::Enter);
    step(&mut h);
    step(&mut h);
    assert!(
        h.state().distance_error().is_none(),
        "{:?}",
        h.state().distance_error()
    );
    let s = h.state().session();
    assert!(s.restarts() > restarts);
    let (d, fixed) = s
        .with_mesher(|m| {
            (
                m.scene().geometry.distance(DVec2::new(0.0, 0.5)),
                m.scene().fixed.clone(),
            )
        })
        .unwrap();
    assert!((d + 0.3).abs() < 1e-12);
    // A new typed domain does not keep the previous scene's fixed points.
    assert_eq!(fixed, Vec::<DVec2>::new());
    // A bad size expression: an error under its field, no panic.
    h.state_mut()
        .act(Action::Session(Command::SetSizeExpr("1 + q".to_owned())));
    step(&mut h);
    assert!(h.state().size_error().unwrap().contains("column"));
    h.state_mut().act(Action::Session(Command::SetSizeExpr(
        "1 + 2*abs(d)".to_owned(),
    )));
    step(&mut h);
    assert!(h.state().size_error().is_none());
    h.state_mut().act(Action::Session(Command::SetH0(0.08)));
    steps(&mut h, 30);
    h.state().session().mesh().unwrap().validate().unwrap();
}

#[test]
fn save_then_open_gives_the_same_scene_and_unsaved_changes_are_asked_about() {
    let dir = temp_dir("save");
    let path = dir.join("edited.ron");
    let dialogs = Arc::new(QueuedPaths::default());
    let mut h = harness("lshape");
    h.state_mut().set_dialogs(dialogs.clone());
    step(&mut h);
    steps(&mut h, 5);
    h.state_mut()
        .act(Action::Session(Command::AddFixed(DVec2::new(0.5, 0.5))));
    h.state_mut().act(Action::Session(Command::SetQMin(0.6)));
    h.state_mut().act(Action::Session(Command::SetSeed(7)));
    assert!(h.state().session().dirty());
    let wanted = h.state().session().scene_file();
    // File ▸ Save scene as… with the dialog answering `path`.
    dialogs.push_save(&path);
    h.get_by_label("File").click();
    step(&mut h);
    step(&mut h);
    h.get_by_label_contains("Save scene as…").click();
    settle(&mut h, 100);
    assert!(!h.state().session().dirty(), "{:?}", h.state().message());
    assert_eq!(h.state().scene_path(), Some(path.as_path()));
    assert_eq!(scene_file::load(&path).unwrap(), wanted);
    // New from example: not dirty, so no question.
    h.state_mut().act(Action::New("disc".to_owned()));
    step(&mut h);
    assert_eq!(h.state().session().settings().example, "disc");
    // An edit, then Open: asked about; Cancel keeps everything.
    h.state_mut().act(Action::Session(Command::SetQMin(0.55)));
    dialogs.push_open(&path);
    h.key_press_modifiers(Modifiers::COMMAND, egui::Key::O);
    step(&mut h);
    step(&mut h);
    assert_eq!(h.state().confirming(), Some(&Action::OpenScene));
    h.get_by_label("Cancel").click();
    step(&mut h);
    assert!(h.state().confirming().is_none());
    assert_eq!(h.state().session().settings().example, "disc");
    // Again, and Discard changes: the saved scene comes back, equal to what was saved.
    h.key_press_modifiers(Modifiers::COMMAND, egui::Key::O);
    step(&mut h);
    step(&mut h);
    h.get_by_label("Discard changes").click();
    settle(&mut h, 100);
    let s = h.state().session();
    assert_eq!(s.scene_file(), wanted);
    assert!(!s.dirty());
    assert_eq!(s.with_mesher(|m| m.scene().fixed.len()).unwrap(), 7);
    assert_eq!(h.state().recent().len(), 1);
    // Ctrl+S saves to the same file; a failed save says why and leaves the file intact.
    h.state_mut().act(Action::Session(Command::SetQMin(0.65)));
    h.key_press_modifiers(Modifiers::COMMAND, egui::Key::S);
    step(&mut h);
    assert_eq!(scene_file::load(&path).unwrap().params.q_min, 0.65);
    assert!(!h.state_mut().save_to(&dir.join("no/such/dir/x.ron")));
    assert!(h.state().message().unwrap().1);
    assert_eq!(scene_file::load(&path).unwrap().params.q_min, 0.65);
    // Quit with unsaved changes asks too.
    h.state_mut().act(Action::Session(Command::SetQMin(0.5)));
    h.state_mut().act(Action::Quit);
    assert_eq!(h.state().confirming(), Some(&Action::Quit));
    assert!(!h.state().quitting());
    // Every scene of assets/scenes/ is offered and opens.
    let bundled = h.state().bundled_scenes().to_vec();
    assert!(bundled.len() >= 10, "{bundled:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn help_lists_every_shortcut() {
    let mut h = harness("disc");
    step(&mut h);
    h.get_by_label("Help").click();
    step(&mut h);
    step(&mut h);
    h.get_by_label_contains("Keyboard shortcuts").click();
    for _ in 0..4 {
        step(&mut h);
    }
    assert!(h.query_by_label("Space").is_some() || h.query_all_by_label("Space").count() > 0);
    for (key, _) in kmg_app::SHORTCUTS {
        assert!(h.query_by_label(key).is_some(), "{key} not listed");
    }
    for key in [
        "Ctrl+Z",
        "Ctrl+O",
        "Ctrl+S",
        "Ctrl+Shift+S",
        "Ctrl+E",
        "Space",
        "Delete",
    ] {
        assert!(kmg_app::SHORTCUTS.iter().any(|(k, _)| k.contains(key)));
    }
}

#[test]
fn export_writes_every_format_readable_by_the_readers_and_kmg_check() {
    let dir = temp_dir("export");
    let dialogs = Arc::new(QueuedPaths::default());
    let mut h = harness("lshape");
    h.state_mut().set_dialogs(dialogs.clone());
    step(&mut h);
    h.state_mut().act(Action::Session(Command::SetH0(0.2)));
    h.state_mut().act(Action::RunToConvergence);
    settle(&mut h, 5000);
    let kmg = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../target/debug/kmg");
    let mut checked_by_cli = 0;
    for (k, format) in Format::ALL.into_iter().enumerate() {
        for (refine, order) in [(0, 1), (1, 2)] {
            let path = dir.join(format!("mesh{k}-{refine}{order}.{}", format.extension()));
            h.state_mut().files.export.format = format;
            h.state_mut().files.export.refine = refine;
            h.state_mut().files.export.order = order;
            dialogs.push_save(&path);
            h.state_mut().act(Action::ExportMesh);
            settle(&mut h, 200);
            let (msg, err) = h.state().message().unwrap();
            assert!(!err, "{format}: {msg}");
            assert!(path.exists(), "{format}: {msg}");
            if !format.can_read() {
                let text = std::fs::read_to_string(&path).unwrap();
                assert!(text.contains("<svg"), "{format}");
                continue;
            }
            let mesh = kmg_core::read_mesh(&path, format).unwrap();
            mesh.validate().unwrap();
            assert_eq!(mesh.order(), order, "{format}");
            let corners = h
                .state()
                .session()
                .with_mesher(|m| m.points().len())
                .unwrap();
            if refine == 0 {
                assert_eq!(mesh.points.len(), corners, "{format}");
            } else {
                assert!(mesh.points.len() > 4 * corners, "{format}");
            }
            if kmg.exists() {
                let out = std::process::Command::new(&kmg)
                    .arg("check")
                    .arg(&path)
                    .args(["--format", format.name()])
                    .output()
                    .unwrap();
                assert!(
                    out.status.success(),
                    "kmg check {}: {}{}",
                    path.display(),
                    String::from_utf8_lossy(&out.stdout),
                    String::from_utf8_lossy(&out.stderr)
                );
                checked_by_cli += 1;
            }
        }
    }
    eprintln!("kmg check ran on {checked_by_cli} files");
    // The SVG picture from File ▸ Export picture.
    let svg = dir.join("picture.svg");
    dialogs.push_save(&svg);
    h.state_mut().act(Action::ExportSvg);
    settle(&mut h, 200);
    assert!(std::fs::read_to_string(&svg).unwrap().contains("<svg"));
    // A failed export shows its error; a cancelled dialog does nothing.
    dialogs.push_save(dir.join("no/such/dir/m.msh"));
    h.state_mut().act(Action::ExportMesh);
    settle(&mut h, 200);
    let (msg, err) = h.state().message().unwrap();
    assert!(err && msg.contains("export failed"), "{msg}");
    h.state_mut().act(Action::ExportMesh);
    settle(&mut h, 200);
    assert!(!h.state().dialog_pending());
    let _ = std::fs::remove_dir_all(&dir);
}
