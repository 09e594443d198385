//! The smaller things an editor user trips on: Stop while Run to convergence runs, no "-0.00",
//! a new drawing's scene has no old description, export names from the drawing, SVG outlines
//! where the file puts them, a usable viewport in Draw mode at 1024 × 700, the in-app dialog
//! takes the typing.

use std::path::PathBuf;
use std::sync::{Arc, Mutex};

use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use kmg_app::app::draw_tool::{DrawAction, Mode, Tool};
use kmg_app::args::AppConfig;
use kmg_app::files::{FileDialogs, FileFilter, NoDialogs};
use kmg_app::{Action, RunMode, StudioApp};
use kmg_core::DVec2;

mod common;
use common::{draw_shape, harness, harness_h0, settle, step};

#[test]
fn run_to_convergence_shows_a_pause_button_that_stops_it() {
    let mut h = harness_h0("disc", Some(0.01));
    settle(&mut h);
    h.get_by_label("Run to convergence").click();
    step(&mut h);
    assert_eq!(h.state().run_mode(), RunMode::ToConvergence);
    h.get_by_label("Pause").click();
    step(&mut h);
    assert_eq!(h.state().run_mode(), RunMode::Paused);
    assert!(!h.state().session().converged());
}

#[test]
fn coordinates_near_zero_show_without_a_minus_sign() {
    assert_eq!(kmg_app::app::draw_tool::coordinate_text(-1e-9), "0.0000");
    assert_eq!(kmg_app::app::draw_tool::coordinate_text(-0.0), "0.0000");
    assert_eq!(kmg_app::app::draw_tool::coordinate_text(-0.25), "-0.2500");
    // In the toolbar: the cursor on the grid point (0, 0) reads (0.0000, 0.0000).
    let mut h = harness("disc");
    settle(&mut h);
    h.state_mut()
        .act(Action::Draw(DrawAction::SetMode(Mode::Draw)));
    step(&mut h);
    let p = h.state().view().screen_from_world(DVec2::new(-0.01, -0.01));
    h.hover_at(p);
    step(&mut h);
    assert!(
        h.query_by_label_contains("(0.0000, 0.0000)").is_some(),
        "{:?}",
        h.state().draw_state().cursor
    );
}

/// Dialogs that answer one path and remember the file name they proposed.
#[derive(Default)]
struct Recording {
    proposed: Mutex<Vec<String>>,
    answer: Mutex<Option<PathBuf>>,
}

impl FileDialogs for Recording {
    fn open(&self, _: &str, _: &[FileFilter]) -> Option<PathBuf> {
        None
    }
    fn save(&self, _: &str, file_name: &str, _: &[FileFilter]) -> Option<PathBuf> {
        self.proposed.lock().unwrap().push(file_name.to_owned());
        self.answer.lock().unwrap().take()
    }
}

#[test]
fn a_drawing_made_over_an_opened_scene_saves_no_old_description_and_exports_by_its_own_name() {
    let dir = std::env::temp_dir().join(format!("kmg-details-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let dialogs = Arc::new(Recording::default());
    let mut h = harness("disc");
    h.state_mut().set_dialogs(dialogs.clone());
    settle(&mut h);
    assert!(!h.state().session().scene_file().description.is_empty());
    // Import the plate: exports are proposed as plate.*, the scene has no disc description.
    let plate = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../assets/drawings/plate.svg");
    h.state_mut().act(Action::ImportPath(plate));
    common::discard_if_asked(&mut h);
    settle(&mut h);
    assert_eq!(h.state().drawing().unwrap().primitives.len(), 3);
    assert_eq!(h.state().session().scene_file().description, "");
    h.state_mut().act(Action::ExportSvg);
    settle(&mut h);
    assert_eq!(
        dialogs.proposed.lock().unwrap().last().unwrap(),
        "plate.svg"
    );
    // An SVG outline lands where the file draws it: the plate is [0, 40] × [0, 20] mm.
    let b = h.state().drawing().unwrap().bbox().unwrap();
    assert!(
        b.min[1].abs() < 1e-6 && (b.max[1] - 20.0).abs() < 1e-6,
        "the plate is at y ∈ [{}, {}]",
        b.min[1],
        b.max[1]
    );
    // A rectangle drawn over an example: no example description either.
    h.state_mut().act(Action::New("disc".into()));
    common::discard_if_asked(&mut h);
    settle(&mut h);
    draw_shape(
        &mut h,
        Tool::Rectangle,
        DVec2::new(-1.0, -0.5),
        DVec2::new(1.0, 0.5),
    );
    settle(&mut h);
    assert_eq!(h.state().session().scene_file().description, "");
}

#[test]
fn draw_mode_at_1024_by_700_leaves_the_viewport_most_of_the_width() {
    let config = AppConfig {
        example: "disc".to_owned(),
        ..AppConfig::default()
    };
    let mut h: Harness<'static, StudioApp> = Harness::builder()
        .with_size([1024.0, 700.0])
        .with_step_dt(1.0 / 60.0)
        .build_eframe(move |cc| StudioApp::new(cc, config));
    settle(&mut h);
    h.state_mut()
        .act(Action::Draw(DrawAction::SetMode(Mode::Draw)));
    step(&mut h);
    step(&mut h);
    let w = h.state().view().rect.width();
    assert!(w >= 450.0, "the viewport is {w} px wide");
}

#[test]
fn the_in_app_dialog_takes_the_typing_not_the_shortcuts() {
    let mut h = harness("disc");
    h.state_mut()
        .set_dialogs(Arc::new(NoDialogs("no portal in this test".into())));
    settle(&mut h);
    let it = h.state().session().iteration();
    h.state_mut().act(Action::SaveSceneAs);
    step(&mut h);
    step(&mut h);
    // "s" is one step in the viewport; here it goes into the path field.
    h.key_press(egui::Key::S);
    h.event(egui::Event::Text("s".into()));
    step(&mut h);
    settle(&mut h);
    assert_eq!(
        h.state().session().iteration(),
        it,
        "the typing stepped the mesher"
    );
    assert_eq!(h.state().pending_steps(), 0);
}

#[test]
fn the_typed_coordinates_stay_in_place_as_the_primitive_list_grows() {
    let mut h = harness("disc");
    settle(&mut h);
    draw_shape(
        &mut h,
        Tool::Rectangle,
        DVec2::new(-1.0, -0.5),
        DVec2::new(1.0, 0.5),
    );
    settle(&mut h);
    let at = |h: &mut Harness<'static, StudioApp>| {
        h.state_mut()
            .act(Action::Draw(DrawAction::Select(Some("R1".into()))));
        step(h);
        h.get_by_label("x min").rect().min.y
    };
    let before = at(&mut h);
    for k in 0..3 {
        let c = DVec2::new(-0.6 + 0.4 * k as f64, 0.0);
        draw_shape(&mut h, Tool::Circle, c, c + DVec2::new(0.1, 0.0));
        settle(&mut h);
    }
    assert_eq!(h.state().drawing().unwrap().primitives.len(), 4);
    let after = at(&mut h);
    assert_eq!(before, after, "the fields moved from {before} to {after}");
}
