//! The "≈ N nodes expected" beside h0 is the core's estimate and within 25 % of the converged
//! mesh's node count, for a drawing with a local size under h0 (it read 154 for a 564-node
//! mesh of assets/scenes/plate-drawn.ron when it normalised the size by its grid minimum) and
//! for the size objects.

mod common;

use std::path::Path;

use common::settle;
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use kmg_app::{StudioApp, args::AppConfig};

fn shown_against_converged(file: &str) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../assets/scenes")
        .join(file);
    let config = AppConfig {
        scene: Some(path),
        ..AppConfig::default()
    };
    let mut h = Harness::builder()
        .with_size([1400.0, 900.0])
        .with_step_dt(1.0 / 60.0)
        .build_eframe(move |cc| StudioApp::new(cc, config));
    settle(&mut h);
    h.get_by_label("Run to convergence").click();
    settle(&mut h);
    assert!(h.query_by_label_contains("nodes expected").is_some());
    let text = h.state_mut().node_estimate_text();
    let digits: String = text.chars().filter(|c| c.is_ascii_digit()).collect();
    let shown: f64 = digits
        .parse()
        .unwrap_or_else(|_| panic!("no estimate in {text:?}"));
    let s = h.state().session();
    assert!(s.converged(), "{}", s.last_event_text());
    let mesh = s.mesh().unwrap();
    mesh.validate().unwrap();
    let nodes = mesh.points.len() as f64;
    eprintln!("{file}: shown {shown}, converged {nodes}");
    assert!(
        (0.75..=1.25).contains(&(nodes / shown)),
        "{file}: {text} for a mesh of {nodes} nodes"
    );
}

#[test]
fn the_estimate_of_a_drawn_local_size_matches_the_converged_mesh() {
    shown_against_converged("plate-drawn.ron");
}

#[test]
fn the_estimate_of_size_objects_matches_the_converged_mesh() {
    shown_against_converged("sizes-plate.ron");
}
