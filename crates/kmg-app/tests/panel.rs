//! The settings panel tells what is meshed: the Domain list highlights no example
//! once a typed d(x, y) replaces the domain (and the example again after undo), and a drawing
//! with local sizes shows them as its size function instead of "uniform".

use std::time::{Duration, Instant};

use egui::accesskit::Toggled;
use egui_kittest::Harness;
use egui_kittest::kittest::{NodeT, Queryable};
use kmg_app::StudioApp;
use kmg_app::session::Command;
use kmg_core::drawing::{Drawing, Primitive, PrimitiveShape};

mod common;
use common::harness;

fn settle(h: &mut Harness<'static, StudioApp>) {
    let end = Instant::now() + Duration::from_secs(300);
    loop {
        assert!(
            h.state_mut().session_mut().sync(Duration::from_secs(120)),
            "the mesher's worker did not answer"
        );
        h.step();
        if !h.state().busy() {
            break;
        }
        assert!(Instant::now() < end, "still busy after 300 s");
        std::thread::sleep(Duration::from_millis(2));
    }
    h.step();
    h.step();
}

fn toggled(h: &Harness<'static, StudioApp>, label: &str) -> Option<Toggled> {
    h.get_by_label(label).accesskit_node().toggled()
}

#[test]
fn the_domain_list_shows_no_example_for_a_typed_domain() {
    let mut h = harness("hook");
    settle(&mut h);
    assert_eq!(toggled(&h, "hook"), Some(Toggled::True));
    assert_eq!(toggled(&h, "disc"), Some(Toggled::False));
    h.state_mut()
        .session_mut()
        .apply(Command::SetDistance("sqrt(x^2 + y^2) - 1".to_owned()))
        .unwrap();
    settle(&mut h);
    assert!(h.state().session().settings().distance.is_some());
    assert_eq!(toggled(&h, "hook"), Some(Toggled::False));
    assert_eq!(toggled(&h, "disc"), Some(Toggled::False));
    assert_eq!(h.state_mut().session_mut().undo(), Some("d(x, y)"));
    settle(&mut h);
    assert_eq!(toggled(&h, "hook"), Some(Toggled::True));
}

#[test]
fn a_drawing_with_local_sizes_says_so_instead_of_uniform() {
    let mut h = harness("disc");
    settle(&mut h);
    assert!(h.query_by_label("uniform").is_some());
    assert!(h.query_by_label("the drawing's local sizes").is_none());
    let rect = Primitive::new(
        "R1",
        PrimitiveShape::Rectangle {
            min: [0.0, 0.0],
            max: [2.0, 1.0],
        },
    );
    let hole = Primitive::new(
        "C1",
        PrimitiveShape::Circle {
            center: [1.0, 0.5],
            radius: 0.2,
        },
    )
    .with_h(0.02);
    let mut d = Drawing::new(vec![rect.clone(), hole]);
    d.formula = "R1 - C1".to_owned();
    h.state_mut()
        .session_mut()
        .apply(Command::SetDrawing(Box::new(d)))
        .unwrap();
    settle(&mut h);
    assert!(h.state().session().settings().has_local_sizes());
    assert!(h.query_by_label("the drawing's local sizes").is_some());
    assert!(h.query_by_label("uniform").is_none());
    // Without local sizes the drawing's size is uniform, and says so.
    let mut plain = Drawing::new(vec![rect]);
    plain.formula = "R1".to_owned();
    h.state_mut()
        .session_mut()
        .apply(Command::SetDrawing(Box::new(plain)))
        .unwrap();
    settle(&mut h);
    assert!(!h.state().session().settings().has_local_sizes());
    assert!(h.query_by_label("uniform").is_some());
    // No example is highlighted for a drawing either.
    assert_eq!(toggled(&h, "disc"), Some(Toggled::False));
}

#[test]
fn a_flat_out_run_repaints_less_often_on_few_cores() {
    use kmg_app::app::{FLAT_OUT_FRAME, FLAT_OUT_FRAME_FEW_CORES, flat_out_frame_for};
    assert_eq!(flat_out_frame_for(1), FLAT_OUT_FRAME_FEW_CORES);
    assert_eq!(flat_out_frame_for(2), FLAT_OUT_FRAME_FEW_CORES);
    assert_eq!(flat_out_frame_for(4), FLAT_OUT_FRAME);
    assert_eq!(flat_out_frame_for(64), FLAT_OUT_FRAME);
    // Never faster than 10 Hz, never slower than 2 Hz.
    for n in 1..=64 {
        let f = flat_out_frame_for(n).as_secs_f64();
        assert!((0.1..=0.5).contains(&f), "{n} cores: {f} s");
    }
}

#[test]
fn busy_frames_wait_while_flat_out_or_showing_progress_but_not_during_a_drag() {
    use kmg_app::app::{busy_frame_delay, flat_out_frame_for, progress_frame_for};
    use std::time::Duration;
    for cores in [1, 2, 3, 4, 16] {
        let slow = flat_out_frame_for(cores);
        let bar = progress_frame_for(cores);
        assert!(slow >= Duration::from_millis(100), "{cores} cores");
        // The bar moves at least once a second, never more often than the flat-out view.
        assert!(
            bar >= slow && bar <= Duration::from_secs(1),
            "{cores} cores"
        );
        // (flat out, progress bar shown, drag in progress)
        assert_eq!(busy_frame_delay(true, false, false, cores), slow);
        assert_eq!(busy_frame_delay(false, true, false, cores), bar);
        assert_eq!(busy_frame_delay(true, true, false, cores), bar);
        // A drag follows the pointer; Play at a chosen rate is paced by the worker.
        assert_eq!(busy_frame_delay(true, false, true, cores), Duration::ZERO);
        assert_eq!(busy_frame_delay(false, true, true, cores), Duration::ZERO);
        assert_eq!(busy_frame_delay(false, false, true, cores), Duration::ZERO);
        assert_eq!(busy_frame_delay(false, false, false, cores), Duration::ZERO);
    }
}

#[test]
fn a_run_to_convergence_asks_for_no_frame_at_once_while_flat_out() {
    use kmg_app::{Action, RunMode};
    // The L-shape at h0 = 0.003 (33 000 nodes, 150 iterations): long enough to look at a
    // few frames in the middle of its run.
    let mut h = common::harness_h0("lshape", Some(0.003));
    common::sync(&mut h);
    h.state_mut().act(Action::RunToConvergence);
    let running = |h: &Harness<'static, StudioApp>| {
        let app = h.state();
        app.run_mode() == RunMode::ToConvergence
            && app.session().progress().is_none()
            && !app.session().finished()
    };
    // The worker's wake-up for the Run command comes when it takes the command, which on a
    // loaded machine may be a few passes late: start counting once it has stepped.
    let end = Instant::now() + Duration::from_secs(120);
    while h.state().session().iteration() == 0 && Instant::now() < end {
        h.step();
        std::thread::sleep(Duration::from_millis(5));
    }
    // (running after the pass, the delay the pass asked for)
    let mut passes = Vec::new();
    while passes.len() < 12 && Instant::now() < end {
        h.step();
        let delay = h.output().viewport_output[&egui::ViewportId::ROOT].repaint_delay;
        passes.push((running(&h), delay));
        if !running(&h) && passes.len() > 4 {
            break;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    // The first passes take the Run command's wake-up; a pass whose next pass still saw the
    // run going had no finish in it: none of those asks for a frame at once.
    let checked: Vec<Duration> = passes
        .windows(2)
        .skip(3)
        .filter(|w| w[0].0 && w[1].0)
        .map(|w| w[0].1)
        .collect();
    assert!(!checked.is_empty(), "the run ended too soon: {passes:?}");
    for d in &checked {
        assert!(*d >= Duration::from_millis(100), "{passes:?}");
    }
}
