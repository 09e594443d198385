//! Files that keep work: Import outline asks about unsaved changes and starts an untitled
//! scene, an existing file is replaced only when the person says so; h0 around drawings and
//! imports: proposed from the domain's size, shown, uncapped, with its node estimate.

use std::path::PathBuf;
use std::sync::Arc;

use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use kmg_app::app::draw_tool::Tool;
use kmg_app::files::QueuedPaths;
use kmg_app::session::Command;
use kmg_app::{Action, StudioApp};
use kmg_core::DVec2;

mod common;
use common::{draw_shape, harness, harness_h0, settle, step};

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("kmg-files-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn plate_svg() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../assets/drawings/plate.svg")
}

#[test]
fn import_asks_about_unsaved_changes_and_starts_an_untitled_scene() {
    let dir = temp_dir("import");
    let dialogs = Arc::new(QueuedPaths::default());
    let mut h = harness("disc");
    h.state_mut().set_dialogs(dialogs.clone());
    settle(&mut h);
    draw_shape(
        &mut h,
        Tool::Rectangle,
        DVec2::new(-1.0, -0.5),
        DVec2::new(1.0, 0.5),
    );
    settle(&mut h);
    let scene = dir.join("mine.ron");
    assert!(h.state_mut().save_to(&scene));
    let saved = std::fs::read_to_string(&scene).unwrap();
    // An unsaved edit, then Import: the question comes first and nothing is imported.
    draw_shape(
        &mut h,
        Tool::Circle,
        DVec2::new(0.0, 0.0),
        DVec2::new(0.2, 0.0),
    );
    settle(&mut h);
    assert!(h.state().session().dirty());
    h.state_mut().act(Action::ImportPath(plate_svg()));
    step(&mut h);
    assert!(
        h.state().confirming().is_some(),
        "Import went ahead without asking about the unsaved changes"
    );
    assert_eq!(h.state().drawing().unwrap().labels(), ["R1", "C1"]);
    h.get_by_label("Discard changes").click();
    settle(&mut h);
    assert_eq!(h.state().drawing().unwrap().primitives.len(), 3);
    // An untitled scene: Save asks for a file (none given here) and mine.ron stays as it was.
    assert_eq!(h.state().scene_path(), None);
    h.state_mut().act(Action::SaveScene);
    settle(&mut h);
    assert_eq!(std::fs::read_to_string(&scene).unwrap(), saved);
}

#[test]
fn export_and_save_as_ask_before_replacing_an_existing_file() {
    let dir = temp_dir("replace");
    let dialogs = Arc::new(QueuedPaths::default());
    let mut h = harness("disc");
    h.state_mut().set_dialogs(dialogs.clone());
    settle(&mut h);
    h.state_mut().act(Action::RunToConvergence);
    settle(&mut h);
    let out = dir.join("mesh.msh");
    std::fs::write(&out, "keep me").unwrap();
    dialogs.push_save(&out);
    h.state_mut().act(Action::ExportMesh);
    settle(&mut h);
    assert_eq!(std::fs::read_to_string(&out).unwrap(), "keep me");
    h.get_by_label("Replace").click();
    settle(&mut h);
    let mesh = kmg_core::read_mesh(&out, kmg_core::Format::Msh41).unwrap();
    mesh.validate().unwrap();
    // Save as onto an existing file: asked, kept when cancelled.
    let scene = dir.join("scene.ron");
    std::fs::write(&scene, "keep me too").unwrap();
    dialogs.push_save(&scene);
    h.state_mut().act(Action::SaveSceneAs);
    settle(&mut h);
    assert_eq!(std::fs::read_to_string(&scene).unwrap(), "keep me too");
    h.get_by_label("Cancel").click();
    settle(&mut h);
    assert_eq!(std::fs::read_to_string(&scene).unwrap(), "keep me too");
}

/// The node estimate the panel shows beside h0.
fn shown_estimate(h: &mut Harness<'static, StudioApp>) -> f64 {
    assert!(h.query_by_label_contains("nodes expected").is_some());
    let text = h.state_mut().node_estimate_text();
    let digits: String = text.chars().filter(|c| c.is_ascii_digit()).collect();
    digits
        .parse()
        .unwrap_or_else(|_| panic!("no estimate in {text:?}"))
}

#[test]
fn a_new_drawing_and_an_import_propose_h0_from_their_size_shown_uncapped_with_the_estimate() {
    let mut h = harness_h0("disc", Some(0.0125));
    settle(&mut h);
    // A 2 × 1 rectangle: h0 from its size, in the field too.
    draw_shape(
        &mut h,
        Tool::Rectangle,
        DVec2::new(-1.0, -0.5),
        DVec2::new(1.0, 0.5),
    );
    settle(&mut h);
    let h0 = h.state().session().settings().h0;
    assert!((0.02..=0.2).contains(&h0), "h0 {h0} for a 2 × 1 rectangle");
    assert_eq!(h.state().draft_h0(), h0, "the field shows another h0");
    // The estimate beside it: 2·area/(√3 h0²).
    let want = 2.0 * 2.0 / (3f64.sqrt() * h0 * h0);
    let shown = shown_estimate(&mut h);
    assert!(
        (shown - want).abs() <= 0.03 * want + 1.0,
        "{shown} against {want}"
    );
    // The plate (40 × 20 mm) replaces it: h0 from its size, not the rectangle's.
    h.state_mut().act(Action::ImportPath(plate_svg()));
    common::discard_if_asked(&mut h);
    settle(&mut h);
    let h0 = h.state().session().settings().h0;
    assert!((0.4..=4.0).contains(&h0), "h0 {h0} for a 40 × 20 mm plate");
    assert_eq!(h.state().draft_h0(), h0);
    // Any positive h0 (2.5 mm here): not cut to 1.
    h.state_mut().act(Action::Session(Command::SetH0(2.5)));
    settle(&mut h);
    step(&mut h);
    assert_eq!(h.state().session().settings().h0, 2.5);
    assert_eq!(h.state().draft_h0(), 2.5);
}
