//! Boundary names: Enter in the name field applies it, naming changes the tags only (no
//! restart, segments pickable at once); an imported outline has one name per outline, its
//! original pieces (an SVG arc) selectable as one segment each.

use std::path::PathBuf;

use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use kmg_app::app::draw_tool::{DrawAction, Mode};
use kmg_app::{Action, StudioApp};
use kmg_core::DVec2;

mod common;
use common::{harness, plate, settle, step};

fn tag_names(h: &Harness<'static, StudioApp>) -> Vec<String> {
    h.state()
        .session()
        .with_mesher(|m| m.result().map(|r| r.mesh.tag_names))
        .unwrap()
        .unwrap()
}

#[test]
fn enter_names_the_selection_without_a_restart() {
    let mut h = harness("disc");
    settle(&mut h);
    plate(&mut h);
    h.state_mut().act(Action::RunToConvergence);
    settle(&mut h);
    assert!(h.state().session().converged());
    let restarts = h.state().session().restarts();
    let iteration = h.state().session().iteration();
    h.state_mut()
        .act(Action::Draw(DrawAction::SetMode(Mode::Boundary)));
    step(&mut h);
    h.state_mut().act(Action::Draw(DrawAction::SelectSegment {
        at: DVec2::new(0.05, 0.5),
        add: false,
    }));
    step(&mut h);
    assert_eq!(h.state().draw_state().segments.len(), 1);
    // Type the name and press Enter.
    h.get_by_label("Boundary name").click();
    step(&mut h);
    h.get_by_label("Boundary name").type_text("inlet");
    step(&mut h);
    h.key_press(egui::Key::Enter);
    step(&mut h);
    settle(&mut h);
    let d = h.state().drawing().unwrap().clone();
    assert_eq!(
        d.primitive("R1").unwrap().sides.get(&2).map(String::as_str),
        Some("inlet"),
        "Enter did not name the segment"
    );
    // No restart: the same run, still converged, the names in its mesh.
    assert_eq!(h.state().session().restarts(), restarts, "naming restarted");
    assert!(h.state().session().iteration() >= iteration);
    assert!(h.state().session().converged());
    assert!(tag_names(&h).iter().any(|n| n == "inlet"));
    // A segment can be picked at once.
    assert!(!h.state_mut().boundary_segments().is_empty());
    h.state_mut().act(Action::Draw(DrawAction::SelectSegment {
        at: DVec2::new(0.05, -0.5),
        add: false,
    }));
    step(&mut h);
    assert_eq!(
        h.state().draw_state().segments.len(),
        1,
        "no segment to pick after naming"
    );
}

/// A D-shaped outline (a line, a quadratic Bézier bulging to x = 25, two lines) with a
/// round bore.
const D_SHAPE: &str = r#"<svg xmlns="http://www.w3.org/2000/svg" width="40mm" height="20mm" viewBox="0 0 40 20">
  <path id="outer" d="M 0 0 L 20 0 Q 30 10 20 20 L 0 20 Z"/>
  <circle id="bore" cx="10" cy="10" r="4"/>
</svg>"#;

#[test]
fn an_imported_outline_has_one_name_and_its_arc_is_one_segment() {
    let dir = std::env::temp_dir().join(format!("kmg-dshape-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let file: PathBuf = dir.join("d.svg");
    std::fs::write(&file, D_SHAPE).unwrap();
    let mut h = harness("disc");
    settle(&mut h);
    h.state_mut().act(Action::ImportPath(file));
    settle(&mut h);
    h.state_mut().act(Action::RunToConvergence);
    settle(&mut h);
    let names: Vec<String> = h
        .state()
        .boundary_legend()
        .into_iter()
        .map(|(n, _)| n)
        .collect();
    assert_eq!(names.len(), 2, "one name per outline: {names:?}");
    assert_eq!(tag_names(&h).len(), 2, "{:?}", tag_names(&h));
    // The rightmost point of the outer outline is on the curve: a click there selects it.
    let d = h.state().drawing().unwrap().clone();
    let right = d
        .primitives
        .iter()
        .flat_map(|p| p.vertices())
        .max_by(|a, b| a.x.total_cmp(&b.x))
        .unwrap();
    h.state_mut()
        .act(Action::Draw(DrawAction::SetMode(Mode::Boundary)));
    step(&mut h);
    h.state_mut().act(Action::Draw(DrawAction::SelectSegment {
        at: right,
        add: false,
    }));
    h.state_mut()
        .act(Action::Draw(DrawAction::NameSelection("arc".into())));
    settle(&mut h);
    // The segments named "arc" make the whole Bézier: its length by Simpson's rule on
    // |B'(t)| = |(20 - 40 t, 20)| (control points (20, 0), (30, 10), (20, 20) in the file).
    let d = h.state().drawing().unwrap().clone();
    let length: f64 = h
        .state_mut()
        .boundary_segments()
        .to_vec()
        .iter()
        .filter(|(_, k)| kmg_app::app::draw_tool::side_name(&d, k) == "arc")
        .map(|(s, _)| (s[1] - s[0]).length())
        .sum();
    let n = 1000;
    let speed = |t: f64| ((20.0 - 40.0 * t).powi(2) + 400.0).sqrt();
    let want = (0..n)
        .map(|i| {
            let (a, b) = (i as f64 / n as f64, (i + 1) as f64 / n as f64);
            (b - a) / 6.0 * (speed(a) + 4.0 * speed(0.5 * (a + b)) + speed(b))
        })
        .sum::<f64>();
    assert!(
        (length - want).abs() < 0.03 * want,
        "the curve named is {length} long, not {want}"
    );
}
