//! A domain that touches itself at a point, opened in the studio from a scene file: two
//! squares sharing a corner mesh to convergence, the corner a node of both squares.

use std::time::{Duration, Instant};

use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use kmg_app::{StudioApp, args::AppConfig};

fn sync(h: &mut Harness<'static, StudioApp>) {
    assert!(
        h.state_mut().session_mut().sync(Duration::from_secs(120)),
        "the mesher's worker did not answer"
    );
}

fn settle(h: &mut Harness<'static, StudioApp>) {
    let end = Instant::now() + Duration::from_secs(300);
    h.step();
    sync(h);
    while h.state().busy() {
        assert!(Instant::now() < end, "still busy after 300 s");
        h.step();
        sync(h);
        std::thread::sleep(Duration::from_millis(2));
    }
    h.step();
}

#[test]
fn two_squares_sharing_a_corner_mesh_to_convergence_in_the_studio() {
    let dir = std::env::temp_dir().join(format!("kmg-touching-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("corner-squares.ron");
    std::fs::write(
        &path,
        "(geometry: Union([Rectangle(min: (0, 0), max: (1, 1)), \
         Rectangle(min: (1, 1), max: (2, 2))]), h0: 0.1, \
         bbox: (min: (-0.1, -0.1), max: (2.1, 2.1)))",
    )
    .unwrap();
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
    let s = h.state().session();
    assert!(s.converged(), "{}", s.last_event_text());
    let mesh = s.mesh().unwrap();
    let scene = s.scene_file().to_scene().unwrap();
    mesh.validate_on(&*scene.geometry, &scene.fixed, false)
        .unwrap();
    let touching = mesh.touching_fans().unwrap();
    assert_eq!(touching.len(), 1);
    assert_eq!(
        mesh.points[touching[0].node as usize],
        kmg_core::DVec2::new(1.0, 1.0)
    );
    let area: f64 = mesh.areas().iter().sum();
    assert!((area - 2.0).abs() < 1e-12, "area {area}");
}
