//! The studio driven through its UI with egui_kittest (no display, no GPU).

use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use kmg_app::args::AppConfig;
use kmg_app::session::Command;
use kmg_app::{Action, HISTOGRAM_BINS, RunMode, StudioApp};
use kmg_core::Histogram;

mod common;
use common::{settle_within as settle, step};

fn harness(example: &str) -> Harness<'static, StudioApp> {
    let config = AppConfig {
        example: example.to_owned(),
        ..AppConfig::default()
    };
    Harness::builder()
        .with_size([1400.0, 900.0])
        .build_eframe(move |cc| StudioApp::new(cc, config))
}

#[test]
fn step_advances_the_iteration_and_moves_nodes() {
    let mut h = harness("disc");
    settle(&mut h, 5);
    assert_eq!(h.state().session().iteration(), 0);
    h.get_by_label("Step").click();
    settle(&mut h, 10);
    assert_eq!(h.state().session().iteration(), 1);
    let before = h
        .state()
        .session()
        .with_mesher(|m| m.points().to_vec())
        .unwrap();
    h.get_by_label("Step").click();
    settle(&mut h, 10);
    assert_eq!(h.state().session().iteration(), 2);
    let after = h
        .state()
        .session()
        .with_mesher(|m| m.points().to_vec())
        .unwrap();
    assert_eq!(before.len(), after.len());
    let n_fixed = h.state().session().with_mesher(|m| m.n_fixed()).unwrap();
    let moved = before.iter().zip(&after).filter(|(a, b)| a != b).count();
    // (Step 0's hexagonal grid leaves the disc's interior nodes at rest at first: about
    // half of them move at the second iteration.)
    assert!(
        moved > before.len() / 3,
        "only {moved} of {} nodes moved",
        before.len()
    );
    // Fixed points never move.
    assert_eq!(&before[..n_fixed], &after[..n_fixed]);
    // Step ×10 and the keyboard (S and the right arrow) step too.
    h.get_by_label("Step ×10").click();
    settle(&mut h, 50);
    assert_eq!(h.state().session().iteration(), 12);
    h.key_press(egui::Key::S);
    settle(&mut h, 10);
    h.key_press(egui::Key::ArrowRight);
    settle(&mut h, 10);
    assert_eq!(h.state().session().iteration(), 14);
    // The status bar says what the last step did.
    let text = h.state().session().last_event_text();
    assert!(text.contains("tolp"), "{text}");
}

#[test]
fn run_to_convergence_ends_converged_above_q_min() {
    let mut h = harness("disc");
    step(&mut h);
    h.get_by_label("Run to convergence").click();
    settle(&mut h, 20_000);
    let s = h.state().session();
    assert!(s.converged(), "{}", s.last_event_text());
    assert_eq!(h.state().run_mode(), RunMode::Paused);
    let q_min = s.settings().q_min;
    let q = s.qualities();
    assert!(!q.is_empty());
    assert!(
        q.iter().all(|&x| x >= q_min),
        "min q {}",
        s.quality_stats().q_min
    );
    // The histogram's bars below q_min are empty; its counts add up to the triangles.
    let hist = s.histogram();
    assert_eq!(hist.counts.len(), HISTOGRAM_BINS);
    assert_eq!(hist.counts.iter().sum::<usize>(), q.len());
    assert_eq!(s.count_below_q_min(), 0);
    // The histogram counts exactly the session's qualities.
    assert_eq!(hist, Histogram::new(q, HISTOGRAM_BINS));
    for (i, &c) in hist.counts.iter().enumerate() {
        if hist.bin_start(i) + hist.bin_width() <= q_min {
            assert_eq!(c, 0, "bin {i}");
        }
    }
    let mesh = s.mesh().unwrap();
    mesh.validate().unwrap();
    assert_eq!(mesh.triangles.len(), q.len());
    // The statistics panel shows the result.
    h.get_by_label("yes");
    // The convergence history reaches below the stopping tolerance (`multilevel_epsp` on the
    // multilevel schedule; the polish sweeps after it are plotted too).
    let tol = s
        .with_mesher(|m| m.scene().params.stop_tolerance())
        .unwrap();
    // The step at which the smoothing converges runs the polish's first sweep and reports
    // its move, so below the tolerance shows only where a repair followed the convergence.
    let polished = s.with_mesher(|m| m.stats().polish_sweeps).unwrap() > 0;
    assert!(polished || s.history().iter().any(|p| p.tolp.is_some_and(|t| t < tol)));
    assert!(s.history().iter().any(|p| p.retriangulated));
}

#[test]
fn reset_returns_to_step_zero() {
    let mut h = harness("disc");
    step(&mut h);
    let start = h
        .state()
        .session()
        .with_mesher(|m| m.points().to_vec())
        .unwrap();
    h.get_by_label("Step ×10").click();
    settle(&mut h, 50);
    assert_eq!(h.state().session().iteration(), 10);
    h.get_by_label("Reset").click();
    settle(&mut h, 5);
    let s = h.state().session();
    assert_eq!(s.iteration(), 0);
    assert!(s.history().is_empty());
    assert!(s.with_mesher(|m| m.triangles().is_empty()).unwrap());
    // The same seed gives the same Step-0 nodes.
    assert_eq!(s.with_mesher(|m| m.points().to_vec()).unwrap(), &start[..]);
    // The R key resets too.
    h.key_press(egui::Key::S);
    settle(&mut h, 10);
    assert_eq!(h.state().session().iteration(), 1);
    h.key_press(egui::Key::R);
    settle(&mut h, 5);
    assert_eq!(h.state().session().iteration(), 0);
}

#[test]
fn changing_the_domain_restarts() {
    let mut h = harness("disc");
    step(&mut h);
    h.get_by_label("Step ×10").click();
    settle(&mut h, 50);
    let restarts = h.state().session().restarts();
    let disc_nodes = h
        .state()
        .session()
        .with_mesher(|m| m.points().len())
        .unwrap();
    h.get_by_label("lshape").click();
    settle(&mut h, 5);
    let s = h.state().session();
    assert_eq!(s.settings().example, "lshape");
    assert_eq!(s.restarts(), restarts + 1);
    assert_eq!(s.iteration(), 0);
    let (n_fixed, nodes, bbox) = s
        .with_mesher(|m| (m.n_fixed(), m.points().len(), m.scene().bbox))
        .unwrap();
    assert_eq!(n_fixed, 6);
    assert_ne!(nodes, disc_nodes);
    assert_eq!(bbox.min, [-1.0, -2.0]);
    // The view was fitted to the new domain: its corners are on screen.
    let v = *h.state().view();
    for p in [[-1.0, -2.0], [2.0, 2.0]] {
        assert!(
            v.rect
                .contains(v.screen_from_world(kmg_core::DVec2::new(p[0], p[1])))
        );
    }
}

#[test]
fn step_zero_nodes_are_drawn_before_the_first_triangulation() {
    let mut h = harness("lshape");
    step(&mut h);
    let d = h.state().frame_draw();
    let (nodes, n_fixed) = h
        .state()
        .session()
        .with_mesher(|m| (m.points().len(), m.n_fixed()))
        .unwrap();
    assert_eq!(d.triangles, 0);
    assert_eq!(d.nodes, nodes - n_fixed);
    assert!(d.nodes > 50);
    assert_eq!(d.fixed_points, 6);
    h.get_by_label("Step").click();
    settle(&mut h, 10);
    let d = h.state().frame_draw();
    assert_eq!(d.triangles, h.state().session().qualities().len());
    assert!(d.triangles > 0 && d.boundary_segments > 0 && d.edges > 0);
}

#[test]
fn toggling_the_medial_axis_changes_what_is_drawn() {
    let mut h = harness("hook");
    step(&mut h);
    assert_eq!(h.state().frame_draw().medial_axis_points, 0);
    let n_ma = h
        .state()
        .session()
        .with_mesher(|m| m.medial_axis().len())
        .unwrap();
    assert!(n_ma > 10);
    h.get_by_label("Medial axis").click();
    for _ in 0..2 {
        step(&mut h);
    }
    assert_eq!(h.state().frame_draw().medial_axis_points, n_ma);
    assert_eq!(h.state().mesh_layer().medial_axis.len(), n_ma);
    h.get_by_label("Medial axis").click();
    for _ in 0..2 {
        step(&mut h);
    }
    assert_eq!(h.state().frame_draw().medial_axis_points, 0);
    // Edges can be hidden the same way.
    h.get_by_label("Step").click();
    settle(&mut h, 10);
    assert!(h.state().frame_draw().edges > 0);
    h.get_by_label("Edges").click();
    for _ in 0..2 {
        step(&mut h);
    }
    assert_eq!(h.state().frame_draw().edges, 0);
}

#[test]
fn play_and_pause_with_the_space_key() {
    let mut h = harness("disc");
    h.state_mut().run.speed = 2.0;
    step(&mut h);
    let t0 = std::time::Instant::now();
    h.key_press(egui::Key::Space);
    step(&mut h);
    assert_eq!(h.state().run_mode(), RunMode::Playing);
    // The worker paces itself in real time (2 steps a second): frames until it has stepped
    // (at most 10 s), then the count must match the pace, not a flat-out run.
    for _ in 0..30 {
        step(&mut h);
    }
    while h.state().session().iteration() == 0 && t0.elapsed().as_secs_f64() < 10.0 {
        step(&mut h);
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    let it = h.state().session().iteration();
    let secs = t0.elapsed().as_secs_f64();
    assert!(
        it > 0 && (it as f64) <= 2.0 * secs + 3.0,
        "{it} steps in {secs:.2} s at 2 steps/s"
    );
    h.get_by_label("Pause").click();
    step(&mut h);
    step(&mut h);
    assert_eq!(h.state().run_mode(), RunMode::Paused);
    let it = h.state().session().iteration();
    for _ in 0..5 {
        step(&mut h);
    }
    assert_eq!(h.state().session().iteration(), it);
}

#[test]
fn live_edits_and_bad_values_do_not_panic() {
    let mut h = harness("hook");
    step(&mut h);
    h.state_mut().act(Action::Step(5));
    settle(&mut h, 50);
    // q_min and α are changed live: no restart.
    let restarts = h.state().session().restarts();
    h.state_mut().act(Action::Session(Command::SetQMin(0.6)));
    h.state_mut().act(Action::Session(Command::SetAlpha(0.8)));
    step(&mut h);
    let s = h.state().session();
    assert_eq!(s.restarts(), restarts);
    assert_eq!(s.iteration(), 5);
    assert_eq!(s.with_mesher(|m| m.scene().params.q_min).unwrap(), 0.6);
    assert!(s.error().is_none());
    // Out-of-range values are refused with a message, the app keeps running.
    h.state_mut().act(Action::Session(Command::SetQMin(1.5)));
    assert!(
        h.state()
            .session()
            .error()
            .unwrap()
            .to_string()
            .contains("q_min")
    );
    h.state_mut().act(Action::Session(Command::SetAlpha(-1.0)));
    h.state_mut().act(Action::Session(Command::SetH0(f64::NAN)));
    step(&mut h);
    // An h0 far too small for the studio: an error, the last good mesh stays.
    let shown = h.state().frame_draw().triangles;
    assert!(shown > 0);
    let h0_before = h.state().session().settings().h0;
    h.state_mut().act(Action::Session(Command::SetH0(1e-4)));
    for _ in 0..3 {
        step(&mut h);
    }
    let s = h.state().session();
    assert!(
        s.error().unwrap().to_string().contains("too small"),
        "{:?}",
        s.error()
    );
    assert_eq!(s.settings().h0, h0_before, "the refused h0 is not kept");
    assert_eq!(h.state().frame_draw().triangles, shown);
    h.get_by_label("Step").click();
    for _ in 0..3 {
        step(&mut h);
    }
    // A good h0 brings it back.
    h.state_mut().act(Action::Session(Command::SetH0(0.05)));
    for _ in 0..2 {
        step(&mut h);
    }
    assert!(h.state().session().has_mesh());
    assert!(h.state().session().error().is_none());
}

#[test]
fn hover_reports_nodes_and_triangles() {
    let mut h = harness("disc");
    step(&mut h);
    h.get_by_label("Step ×10").click();
    settle(&mut h, 50);
    let (p, world_tri) = {
        let s = h.state().session();
        let m = s.shown().unwrap();
        let t = m.triangles[0];
        let c = (m.points[t[0] as usize] + m.points[t[1] as usize] + m.points[t[2] as usize]) / 3.0;
        (m.points[0], c)
    };
    let v = *h.state().view();
    h.hover_at(v.screen_from_world(p));
    for _ in 0..2 {
        step(&mut h);
    }
    assert_eq!(
        h.state().hover(),
        Some(kmg_app::Hover::Node {
            index: 0,
            fixed: true
        })
    );
    h.hover_at(v.screen_from_world(world_tri));
    for _ in 0..2 {
        step(&mut h);
    }
    match h.state().hover() {
        Some(kmg_app::Hover::Triangle { q, .. }) => assert!(q > 0.0 && q <= 1.0),
        Some(kmg_app::Hover::Node { .. }) => {} // a node can be within 6 points of a centroid
        None => panic!("nothing under the pointer"),
    }
}

#[test]
fn drag_pans_wheel_zooms_about_the_cursor_and_f_fits() {
    let mut h = harness("disc");
    for _ in 0..2 {
        step(&mut h);
    }
    let v0 = *h.state().view();
    let anchor = v0.rect.center() + egui::vec2(60.0, -40.0);
    let world = v0.world_from_screen(anchor);
    h.hover_at(anchor);
    step(&mut h);
    h.event(egui::Event::MouseWheel {
        unit: egui::MouseWheelUnit::Point,
        delta: egui::vec2(0.0, 120.0),
        phase: egui::TouchPhase::Move,
        source: egui::MouseWheelSource::Wheel,
        modifiers: egui::Modifiers::NONE,
    });
    for _ in 0..20 {
        step(&mut h);
    }
    let v1 = *h.state().view();
    assert!(v1.scale > v0.scale * 1.05, "{} -> {}", v0.scale, v1.scale);
    // The world point under the cursor stayed there.
    let s = v1.screen_from_world(world);
    assert!((s - anchor).length() < 1.0, "{s:?} vs {anchor:?}");
    // A drag moves the picture with the pointer.
    let start = v1.rect.center();
    let end = start + egui::vec2(80.0, 30.0);
    let p = kmg_core::DVec2::new(0.2, 0.1);
    let before = v1.screen_from_world(p);
    h.drag_at(start);
    step(&mut h);
    h.hover_at(start + egui::vec2(40.0, 15.0));
    step(&mut h);
    h.hover_at(end);
    step(&mut h);
    h.drop_at(end);
    for _ in 0..3 {
        step(&mut h);
    }
    let v2 = *h.state().view();
    let moved = v2.screen_from_world(p) - before;
    assert!((moved - egui::vec2(80.0, 30.0)).length() < 2.0, "{moved:?}");
    // F fits the domain again.
    h.key_press(egui::Key::F);
    for _ in 0..2 {
        step(&mut h);
    }
    let v3 = *h.state().view();
    assert!((v3.scale - v0.scale).abs() < 1e-9 * v0.scale);
    assert!((v3.center - v0.center).length() < 1e-12);
}

#[test]
fn refine_shows_four_times_the_triangles_until_an_edit() {
    let mut h = harness("disc");
    step(&mut h);
    h.get_by_label("Run to convergence").click();
    settle(&mut h, 20_000);
    assert!(h.state().session().converged());
    let base = h.state().session().mesh().unwrap();
    base.validate().unwrap();
    h.get_by_label("Refine").click();
    for _ in 0..3 {
        step(&mut h);
    }
    let s = h.state().session();
    let r = s.refined().expect("a refined mesh");
    assert_eq!(r.levels, 1);
    r.mesh.validate().unwrap();
    assert_eq!(r.mesh.triangles.len(), 4 * base.triangles.len());
    // Each level adds one node per edge.
    assert_eq!(r.mesh.points.len(), base.points.len() + base.edges.len());
    assert_eq!(s.qualities().len(), r.mesh.triangles.len());
    assert_eq!(
        s.histogram().counts.iter().sum::<usize>(),
        r.mesh.triangles.len()
    );
    assert_eq!(h.state().frame_draw().triangles, r.mesh.triangles.len());
    h.get_by_label("Unrefine").click();
    for _ in 0..3 {
        step(&mut h);
    }
    assert!(h.state().session().refined().is_none());
    assert_eq!(h.state().frame_draw().triangles, base.triangles.len());
    // Refine again, then a live edit (q_min) goes back to the mesher's mesh.
    h.get_by_label("Refine").click();
    for _ in 0..3 {
        step(&mut h);
    }
    assert!(h.state().session().refined().is_some());
    h.state_mut().act(Action::Session(Command::SetQMin(0.55)));
    for _ in 0..2 {
        step(&mut h);
    }
    assert!(h.state().session().refined().is_none());
    // Too many levels: refused with a message, no panic.
    h.state_mut().act(Action::Session(Command::Refine(9)));
    for _ in 0..2 {
        step(&mut h);
    }
    assert!(
        h.state()
            .session()
            .error()
            .unwrap()
            .to_string()
            .contains("limit")
    );
    assert!(h.state().session().refined().is_none());
}
