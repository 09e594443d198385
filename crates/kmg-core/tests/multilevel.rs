//! The multilevel schedule (issue 10, Part 2): the coarse levels, the refined start, the
//! smoothing and the quality polish, on every paper case and on random scenes. Every mesh is
//! validated; quality, determinism, thread independence and live edits in the polish are
//! checked against independent criteria.

use std::f64::consts::TAU;

use kmg_core::{
    BBox, DVec2, MeshError, Mesher, Params, Scene, Schedule, Shape, StepEvent, examples, generate,
};
use proptest::prelude::*;

const PAPER_CASES: [&str; 8] = [
    "disc",
    "disc-graded",
    "lshape",
    "polygon",
    "hook",
    "holes",
    "cavity",
    "two-circles",
];

fn multilevel(mut scene: Scene) -> Scene {
    scene.params.schedule = Schedule::Multilevel;
    scene
}

/// Every paper case, two seeds: converged, valid, every `q >= q_min`, the polish ran and kept
/// its result, and the mean quality is above what the paper's schedule gives on the same case.
#[test]
fn every_paper_case_meshes_valid_and_better_on_average() {
    for name in PAPER_CASES {
        for seed in 0..2 {
            let mut paper = examples::scene(name).unwrap();
            paper.params.seed = seed;
            let ml = multilevel(paper.clone());
            let r = generate(ml.clone()).unwrap_or_else(|e| panic!("{name}/{seed}: {e}"));
            r.mesh
                .validate_on(&*ml.geometry, &ml.fixed, false)
                .unwrap_or_else(|e| panic!("{name}/{seed}: {e}"));
            assert!(r.converged, "{name}/{seed}: not converged {:?}", r.stats);
            let q = r.mesh.quality_stats();
            assert!(
                q.q_min >= ml.params.q_min,
                "{name}/{seed}: q_min {}",
                q.q_min
            );
            assert!(r.stats.polish_sweeps > 0, "{name}/{seed}: no polish");
            assert!(!r.stats.polish_undone, "{name}/{seed}: polish undone");
            let base = generate(paper).unwrap();
            let qb = base.mesh.quality_stats();
            assert!(
                q.q_mean > qb.q_mean,
                "{name}/{seed}: q_mean {} (paper schedule {})",
                q.q_mean,
                qb.q_mean
            );
        }
    }
}

/// The graded L-shape at 7 400 nodes: one coarse level, the finest level's iterations
/// (smoothing and polish) well under 150, and the targets on quality.
#[test]
fn lshape_graded_starts_multilevel_and_converges_in_few_iterations() {
    let h0 = 0.05 / 8.0;
    let scene = multilevel(examples::scene("lshape").unwrap().with_h0(h0));
    let r = generate(scene.clone()).unwrap();
    r.mesh
        .validate_on(&*scene.geometry, &scene.fixed, false)
        .unwrap();
    assert_eq!(r.stats.coarse_levels, 1);
    assert!(r.stats.iterations <= 150, "{:?}", r.stats);
    let q = r.mesh.quality_stats();
    assert!(q.q_min >= 0.75, "q_min {}", q.q_min);
    assert!(q.q_mean >= 0.985, "q_mean {}", q.q_mean);
}

/// Same scene → the same mesh, bit for bit, on one thread and on rayon threads.
#[test]
fn multilevel_is_deterministic_and_thread_independent() {
    for name in ["lshape", "hook", "holes"] {
        let scene = multilevel(examples::scene(name).unwrap());
        let a = generate(scene.clone()).unwrap().mesh;
        let b = generate(scene.clone()).unwrap().mesh;
        let mut par = scene.clone();
        par.params.parallel = true;
        let c = generate(par).unwrap().mesh;
        assert_eq!(a, b, "{name}: two runs differ");
        assert_eq!(a, c, "{name}: threads change the mesh");
        let bits = |m: &kmg_core::Mesh| {
            m.points
                .iter()
                .map(|p| (p.x.to_bits(), p.y.to_bits()))
                .collect::<Vec<_>>()
        };
        assert_eq!(bits(&a), bits(&c), "{name}: position bits differ");
    }
}

/// A fixed point moved while the polish runs: the run goes back to smoothing, polishes again
/// and ends valid with the point where it was moved.
#[test]
fn an_edit_during_the_polish_restarts_the_smoothing() {
    let scene = multilevel(examples::scene("holes").unwrap());
    let mut m = Mesher::new(scene).unwrap();
    let mut polishing = false;
    for _ in 0..2000 {
        m.step().unwrap();
        if m.stage().starts_with("quality polish") {
            polishing = true;
            break;
        }
    }
    assert!(polishing, "the polish never started: {}", m.stage());
    let target = DVec2::new(-0.98, -1.0);
    m.move_fixed_point(0, target).unwrap();
    assert!(!m.stage().contains("quality polish"), "{}", m.stage());
    let r = m.run().unwrap();
    assert!(r.converged);
    let s = m.scene();
    r.mesh.validate_on(&*s.geometry, &s.fixed, false).unwrap();
    assert_eq!(r.mesh.points[0], target);
    assert!(m.stage().starts_with("done: polished"), "{}", m.stage());
}

/// Each polish sweep is one step: the run's events after convergence of the smoothing are
/// `Moved` (the sweeps) and then `Converged`, and the stage text names the sweeps.
#[test]
fn the_polish_sweeps_are_steps_with_their_stage() {
    let scene = multilevel(examples::scene("disc-graded").unwrap());
    let mut m = Mesher::new(scene).unwrap();
    let mut sweeps = Vec::new();
    loop {
        let e = m.step().unwrap();
        let stage = m.stage();
        if stage.starts_with("quality polish") {
            assert!(matches!(e, StepEvent::Moved { .. }), "{e:?}");
            sweeps.push(stage);
        }
        if e.is_final() {
            assert_eq!(e, StepEvent::Converged);
            break;
        }
    }
    assert!(!sweeps.is_empty());
    assert_eq!(sweeps[0], "quality polish: sweep 1 of 10");
    assert_eq!(m.stats().polish_sweeps, sweeps.len() + 1);
}

/// Bad multilevel parameters are refused with their name.
#[test]
fn a_bad_multilevel_tolerance_is_refused() {
    let mut scene = multilevel(examples::scene("disc").unwrap());
    scene.params.multilevel_epsp = 0.0;
    match Mesher::new(scene) {
        Err(MeshError::BadParameter { name, .. }) => assert_eq!(name, "multilevel_epsp"),
        other => panic!("{:?}", other.err()),
    }
}

fn star_polygon(radii: &[f64], phase: f64) -> Vec<[f64; 2]> {
    let n = radii.len();
    (0..n)
        .map(|i| {
            let a = phase + TAU * i as f64 / n as f64;
            [radii[i] * a.cos(), radii[i] * a.sin()]
        })
        .collect()
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 24,
        rng_seed: proptest::test_runner::RngSeed::Fixed(0x6d6c),
        .. ProptestConfig::default()
    })]

    /// Random star polygons with graded sizes: a valid mesh (or a typed refusal of a domain
    /// too thin for h0), every `q >= q_min` when converged.
    #[test]
    fn random_polygons_give_valid_multilevel_meshes(
        radii in prop::collection::vec(0.3f64..1.0, 3..10),
        phase in 0.0f64..TAU,
        h0 in 0.015f64..0.1,
        seed in 0u64..1000,
    ) {
        let poly = star_polygon(&radii, phase);
        let scene = Scene::new(Shape::polygon(&poly), h0, BBox::new([-1.0, -1.0], [1.0, 1.0]))
            .with_fixed(&poly)
            .with_size(kmg_core::SizeFunction::from_fn(|p: DVec2| 1.0 + 2.0 * p.length()))
            .with_params(
                Params::default()
                    .with_seed(seed)
                    .with_iter_max(1500)
                    .with_schedule(Schedule::Multilevel),
            );
        let fixed = scene.fixed.clone();
        let g = scene.geometry.clone();
        let r = match generate(scene) {
            Ok(r) => r,
            Err(
                MeshError::FixedPointUnused { .. }
                | MeshError::Pinched { .. }
                | MeshError::NodeOutside { .. }
                | MeshError::NoTriangles { .. },
            ) => return Err(TestCaseError::reject("too thin for h0")),
            Err(e) => return Err(TestCaseError::fail(format!("{e}"))),
        };
        r.mesh.validate_on(&*g, &fixed, false).map_err(|e| TestCaseError::fail(format!("{e}")))?;
        if r.converged {
            prop_assert!(r.mesh.quality_stats().q_min >= 0.5);
        }
    }
}
