//! Progress and cancel: `refine_with` (between and inside levels) and
//! `Mesher::new_cancellable` (between Step 0's phases).

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};

use kmg_core::mesher::cancel::Phase;
use kmg_core::{Mesh, MeshError, Mesher, Parallelism, examples, generate, refine, refine_with};

fn disc() -> (Mesh, kmg_core::Scene) {
    let scene = examples::scene("disc").unwrap();
    let r = generate(scene.clone()).unwrap();
    (r.mesh, scene)
}

fn bits(m: &Mesh) -> Vec<(u64, u64)> {
    m.points
        .iter()
        .map(|p| (p.x.to_bits(), p.y.to_bits()))
        .collect()
}

#[test]
fn refine_with_gives_refines_mesh_and_reports_up_to_one() {
    let (mesh, scene) = disc();
    let g = &*scene.geometry;
    for par in [Parallelism::Sequential, Parallelism::Rayon] {
        let seen = Mutex::new(Vec::new());
        let out = refine_with(&mesh, g, 3, par, &|f| {
            seen.lock().unwrap().push(f);
            true
        })
        .expect("not cancelled");
        let plain = refine(&mesh, g, 3, par);
        assert_eq!(bits(&out), bits(&plain));
        assert_eq!(out.triangles, plain.triangles);
        assert_eq!(out.edges, plain.edges);
        assert_eq!(out.boundary_edges, plain.boundary_edges);
        out.validate_on(g, &scene.fixed, false).unwrap();
        let seen = seen.into_inner().unwrap();
        assert!(seen.iter().all(|f| (0.0..=1.0).contains(f)), "{seen:?}");
        assert_eq!(seen.first(), Some(&0.0));
        assert_eq!(seen.last(), Some(&1.0));
        // The ends of the levels: 4/84 and 20/84 of the work (levels weigh 4, 16, 64).
        for f in [4.0 / 84.0, 20.0 / 84.0] {
            assert!(
                seen.iter().any(|x| (x - f).abs() < 1e-12),
                "{f} in {seen:?}"
            );
        }
    }
}

#[test]
fn refine_with_stops_between_and_inside_levels() {
    let (mesh, scene) = disc();
    let g = &*scene.geometry;
    // Stop once the first level is done.
    let calls = AtomicUsize::new(0);
    let out = refine_with(&mesh, g, 4, Parallelism::Rayon, &|f| {
        calls.fetch_add(1, Ordering::Relaxed);
        f < 4.0 / 340.0
    });
    assert!(out.is_none());
    // Stop inside the last level (its children are built in chunks of 32 768 parents: a
    // 4-level disc's last level has more than that): no call after the stop but those in
    // flight on other threads.
    let (mesh4, total) = (refine(&mesh, g, 3, Parallelism::Rayon), 340.0);
    assert!(mesh4.triangles.len() > 32_768, "{}", mesh4.triangles.len());
    let stop_at = (84.0 + 0.5 * 256.0) / total;
    let inside = AtomicBool::new(false);
    let after = AtomicUsize::new(0);
    let out = refine_with(&mesh, g, 4, Parallelism::Sequential, &|f| {
        if inside.load(Ordering::Relaxed) {
            after.fetch_add(1, Ordering::Relaxed);
        }
        if f >= stop_at {
            // It stops inside level 4, before its end.
            assert!(f < 1.0, "{f}");
            inside.store(true, Ordering::Relaxed);
            return false;
        }
        true
    });
    assert!(out.is_none());
    assert!(inside.load(Ordering::Relaxed));
    assert_eq!(after.load(Ordering::Relaxed), 0);
}

#[test]
fn new_cancellable_builds_the_same_mesher_and_reports_its_phases() {
    for name in ["hook", "lshape"] {
        let scene = examples::scene(name).unwrap();
        let phases = Arc::new(Mutex::new(Vec::new()));
        let p2 = phases.clone();
        let cancel = Arc::new(AtomicBool::new(false));
        let mut a = Mesher::new_cancellable(scene.clone(), cancel, move |ph, f| {
            p2.lock().unwrap().push((ph, f));
        })
        .unwrap();
        let mut b = Mesher::new(scene).unwrap();
        let phases = phases.lock().unwrap().clone();
        assert_eq!(phases.first().map(|p| p.0), Some(Phase::SizeFunction));
        assert_eq!(phases.last(), Some(&(Phase::Done, 1.0)));
        for w in phases.windows(2) {
            assert!(w[0].1 <= w[1].1, "{phases:?}");
        }
        for ph in [Phase::Grid, Phase::Sizes, Phase::Rejection] {
            assert!(phases.iter().any(|p| p.0 == ph), "{ph:?} in {phases:?}");
        }
        // Bit for bit the same run.
        for _ in 0..5 {
            a.step().unwrap();
            b.step().unwrap();
        }
        let pa: Vec<_> = a
            .points()
            .iter()
            .map(|p| (p.x.to_bits(), p.y.to_bits()))
            .collect();
        let pb: Vec<_> = b
            .points()
            .iter()
            .map(|p| (p.x.to_bits(), p.y.to_bits()))
            .collect();
        assert_eq!(pa, pb, "{name}");
    }
}

/// A multilevel start (the graded L-shape at 4 levels, the geometry-based cavity at 2) reports
/// each of Step 0's phases exactly once, in order, from 0 to 1: the coarse levels share the
/// finest level's size function and report nothing of their own.
#[test]
fn a_multilevel_start_reports_each_phase_once_in_order() {
    for (name, h0) in [("lshape", 0.05 / 16.0), ("cavity", 0.0)] {
        let mut scene = examples::scene(name).unwrap();
        if h0 > 0.0 {
            scene.h0 = h0;
        }
        assert_eq!(scene.params.schedule, kmg_core::Schedule::Multilevel);
        let phases = Arc::new(Mutex::new(Vec::new()));
        let p2 = phases.clone();
        let m = Mesher::new_cancellable(scene, Arc::new(AtomicBool::new(false)), move |ph, f| {
            p2.lock().unwrap().push((ph, f));
        })
        .unwrap();
        assert!(m.level().1 >= 2, "{name}: {:?} levels", m.level());
        let phases = phases.lock().unwrap().clone();
        let expected = [
            (Phase::SizeFunction, 0.0),
            (Phase::Grid, Phase::Grid.fraction()),
            (Phase::Sizes, Phase::Sizes.fraction()),
            (Phase::Rejection, Phase::Rejection.fraction()),
            (Phase::Done, 1.0),
        ];
        assert_eq!(phases, expected, "{name}");
    }
}

#[test]
fn new_cancellable_stops_at_the_phase_where_the_flag_is_set() {
    let scene = examples::scene("lshape").unwrap();
    // Set before: refused at once.
    let cancel = Arc::new(AtomicBool::new(true));
    let e = Mesher::new_cancellable(scene.clone(), cancel, |_, _| {})
        .err()
        .expect("cancelled");
    assert!(matches!(e, MeshError::Cancelled { .. }), "{e:?}");
    // Set when the grid is reached: stopped before the sizes.
    for (at, during) in [
        (Phase::Grid, "the start grid"),
        (Phase::Sizes, "the sizes at the grid points"),
        (Phase::Rejection, "the rejection method"),
    ] {
        let cancel = Arc::new(AtomicBool::new(false));
        let c2 = cancel.clone();
        let later = Arc::new(Mutex::new(Vec::new()));
        let l2 = later.clone();
        let e = Mesher::new_cancellable(scene.clone(), cancel, move |ph, _| {
            if c2.load(Ordering::Relaxed) {
                l2.lock().unwrap().push(ph);
            }
            if ph == at {
                c2.store(true, Ordering::Relaxed);
            }
        })
        .err()
        .expect("cancelled");
        assert_eq!(e, MeshError::Cancelled { during }, "{at:?}");
        assert!(e.to_string().contains(during));
        assert!(later.lock().unwrap().is_empty(), "{at:?}: {later:?}");
    }
    // The hook is gone after the call: a plain Mesher::new on this thread is not cancelled.
    assert!(Mesher::new(scene).is_ok());
}
