//! The multilevel schedule (`Schedule::Multilevel`): the coarse levels, the refined start, the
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
/// its result, and the mean quality is above what the paper's schedule gives on the same case
/// (on a custom size, where the polish moves only the stars below q 0.8 so that the edges
/// keep following h, at least that less 0.01: the 126-node L-shape's seed 1 is 0.006 below,
/// the small graded disc's 0.0001).
#[test]
fn every_paper_case_meshes_valid_and_better_on_average() {
    for name in PAPER_CASES {
        for seed in 0..2 {
            let mut paper = examples::scene(name).unwrap();
            paper.params.seed = seed;
            paper.params.schedule = Schedule::Paper;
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
            let graded = matches!(ml.size, kmg_core::SizeFunction::Custom(..));
            let base = generate(paper).unwrap();
            let qb = base.mesh.quality_stats();
            let margin = if graded { -0.01 } else { 0.0 };
            assert!(
                q.q_mean > qb.q_mean + margin,
                "{name}/{seed}: q_mean {} (paper schedule {})",
                q.q_mean,
                qb.q_mean
            );
        }
    }
}

/// The graded L-shape at 7 400 nodes: one coarse level, the finest level's iterations
/// (smoothing and polish) well under 150, and the quality targets below. (q_mean was 0.985
/// while the polish pulled every star to equilateral; on a graded size it now lifts only the
/// stars below 0.8, so the edges keep following h: q_mean 0.980 against Gmsh FD's 0.985 and
/// the paper schedule's 0.975, for a P1 error 1.045× Gmsh's instead of 1.25×; see
/// `tests/fidelity.rs`.)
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
    assert!(q.q_mean >= 0.978, "q_mean {}", q.q_mean);
}

/// Same scene → the same mesh, bit for bit, on one thread and on rayon threads.
#[test]
fn multilevel_is_deterministic_and_thread_independent() {
    for name in ["lshape", "hook", "holes"] {
        let scene = multilevel(examples::scene(name).unwrap());
        let a = generate(scene.clone()).unwrap().mesh;
        let b = generate(scene.clone()).unwrap().mesh;
        let mut par = scene.clone();
        par.params.parallelism = kmg_core::Parallelism::Rayon;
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
    assert_eq!(
        sweeps[0],
        format!(
            "quality polish: sweep 1 of {}",
            Params::default().polish_sweeps
        )
    );
    assert_eq!(m.stats().polish_sweeps, sweeps.len() + 1);
}

/// The default schedule is the multilevel one.
#[test]
fn multilevel_is_the_default() {
    assert_eq!(Params::default().schedule, Schedule::Multilevel);
    assert_eq!(
        examples::scene("lshape").unwrap().params.schedule,
        Schedule::Multilevel
    );
}

/// A uniform disc of about 11 000 nodes has two coarse levels (coarsest about 700 nodes).
fn three_level_disc() -> Scene {
    examples::scene("disc").unwrap().with_h0(0.018)
}

/// Steps a run to its end, checking at every step that the current level's mesh is the one
/// shown, and collects (event, stage, level, node count, triangle count) of every step.
/// One step as seen from outside: event, stage, level, node count, triangle count.
type Seen = (StepEvent, String, (usize, usize), usize, usize);

fn step_to_end(m: &mut Mesher) -> Vec<Seen> {
    let mut log = Vec::new();
    for _ in 0..20_000 {
        let e = m.step().unwrap();
        let entry = (
            e,
            m.stage(),
            m.level(),
            m.points().len(),
            m.triangles().len(),
        );
        log.push(entry);
        if e.is_final() {
            return log;
        }
    }
    panic!("no end in 20 000 steps: {}", m.stage());
}

/// Stepping shows every level: the coarse levels' steps say "coarse level k of 3", each
/// refinement is one `LevelRefined` step whose node count is the new level's (about four
/// times the level before, and triangulated at once), then "smoothing", the polish sweeps
/// and "done"; the stats count each level's iterations; the mesh is valid at every level.
#[test]
fn stepping_shows_every_level_and_each_stage_is_valid() {
    let scene = three_level_disc();
    let mut m = Mesher::new(scene.clone()).unwrap();
    assert_eq!(m.level(), (1, 3));
    assert!(m.triangles().is_empty());
    let before_first = m.points().len();
    assert!(
        (300..1500).contains(&before_first),
        "the coarsest level's Step 0: {before_first} nodes"
    );
    assert!(
        m.stage().starts_with("coarse level 1 of 3"),
        "{}",
        m.stage()
    );
    let mut refined = Vec::new();
    let mut last_nodes = 0;
    let mut levels_seen = Vec::new();
    let mut steps = 0;
    loop {
        let e = m.step().unwrap();
        steps += 1;
        assert_eq!(m.iteration(), steps, "one step, one count");
        let stage = m.stage();
        let level = m.level();
        if levels_seen.last() != Some(&level) {
            levels_seen.push(level);
        }
        match e {
            StepEvent::LevelRefined {
                level: k,
                of,
                nodes,
            } => {
                assert_eq!(of, 3);
                assert_eq!(m.level(), (k, 3));
                assert_eq!(nodes, m.points().len());
                assert!(
                    !m.triangles().is_empty(),
                    "the refined level is triangulated"
                );
                // Nodes plus edge midpoints: about 4× (V + E ≈ 4V on a triangulation).
                let ratio = nodes as f64 / last_nodes as f64;
                assert!((3.3..4.2).contains(&ratio), "level {k}: ×{ratio}");
                assert!(stage.starts_with("refining to level"), "{stage}");
                assert!(stage.contains(&format!("level {k} of 3")), "{stage}");
                // The refined start is a valid mesh of the domain.
                m.mesh()
                    .unwrap()
                    .validate_on(&*scene.geometry, &scene.fixed, false)
                    .unwrap_or_else(|e| panic!("level {k} start: {e}"));
                refined.push(k);
            }
            _ if level.0 < 3 => {
                assert!(
                    stage.starts_with(&format!("coarse level {} of 3", level.0)),
                    "{stage}"
                );
            }
            _ => {}
        }
        // Just before a refinement the coarse level's own mesh is what is shown: valid too.
        if level.0 < 3 && steps % 25 == 0 {
            m.mesh()
                .unwrap()
                .validate_on(&*scene.geometry, &scene.fixed, false)
                .unwrap_or_else(|e| panic!("level {}: {e}", level.0));
        }
        last_nodes = m.points().len();
        if e.is_final() {
            assert_eq!(e, StepEvent::Converged);
            break;
        }
        assert!(steps < 20_000);
    }
    assert_eq!(refined, vec![2, 3]);
    assert_eq!(levels_seen, vec![(1, 3), (2, 3), (3, 3)]);
    assert!(m.stage().starts_with("done"), "{}", m.stage());
    let st = m.stats();
    assert_eq!(st.coarse_levels, 2);
    assert_eq!(st.level_iterations.len(), 2);
    assert!(st.level_iterations.iter().all(|&k| k > 0), "{st:?}");
    assert_eq!(
        st.coarse_iterations,
        st.level_iterations.iter().sum::<usize>()
    );
    // Each step counted once (a refinement is the step that ends the coarser level).
    assert_eq!(m.iteration(), st.iterations + st.coarse_iterations);
    assert_eq!(m.iteration(), steps);
    let r = m.result().unwrap();
    r.mesh
        .validate_on(&*scene.geometry, &scene.fixed, false)
        .unwrap();
    assert!(r.mesh.quality_stats().q_min >= scene.params.q_min);
}

/// The same run stepped one by one and run at once, and with rayon: the same mesh, bit for
/// bit, and the same event sequence twice.
#[test]
fn stepping_does_not_change_the_multilevel_mesh() {
    let scene = three_level_disc();
    let mut a = Mesher::new(scene.clone()).unwrap();
    let log_a = step_to_end(&mut a);
    let mut b = Mesher::new(scene.clone()).unwrap();
    let log_b = step_to_end(&mut b);
    assert_eq!(log_a, log_b);
    let ra = a.result().unwrap();
    let rb = generate(scene.clone()).unwrap();
    let mut par = scene.clone();
    par.params.parallelism = kmg_core::Parallelism::Rayon;
    let rc = generate(par).unwrap();
    assert_eq!(ra.mesh, rb.mesh);
    assert_eq!(ra.mesh, rc.mesh);
    assert_eq!(ra.stats, rb.stats);
    let bits = |m: &kmg_core::Mesh| {
        m.points
            .iter()
            .map(|p| (p.x.to_bits(), p.y.to_bits()))
            .collect::<Vec<_>>()
    };
    assert_eq!(bits(&ra.mesh), bits(&rc.mesh));
}

/// Live edits during a coarse level go to that level and stay for the finer ones: a fixed
/// point added, then moved, q_min raised; the end is valid with the point where it was moved
/// and every `q >= ` the new q_min.
#[test]
fn edits_during_a_coarse_level_hold_at_every_level() {
    let scene = three_level_disc();
    let mut m = Mesher::new(scene.clone()).unwrap();
    for _ in 0..5 {
        m.step().unwrap();
    }
    assert_eq!(m.level(), (1, 3));
    let n0 = m.n_fixed();
    let idx = m.add_fixed_point(DVec2::new(0.3, 0.2)).unwrap();
    assert_eq!((idx, m.n_fixed()), (n0, n0 + 1));
    assert_eq!(m.points()[idx], DVec2::new(0.3, 0.2));
    for _ in 0..5 {
        m.step().unwrap();
    }
    let target = DVec2::new(-0.25, 0.4);
    m.move_fixed_point(idx, target).unwrap();
    assert_eq!(m.points()[idx], target, "the coarse level shows the move");
    m.set_q_min(0.6).unwrap();
    // An edit outside the domain is refused at any level.
    assert!(m.move_fixed_point(idx, DVec2::new(3.0, 0.0)).is_err());
    let log = step_to_end(&mut m);
    assert!(
        log.iter()
            .filter(|l| matches!(l.0, StepEvent::LevelRefined { .. }))
            .count()
            == 2
    );
    let r = m.result().unwrap();
    assert!(r.converged);
    let mut fixed = scene.fixed.clone();
    fixed.push(target);
    assert_eq!(m.scene().fixed, fixed);
    r.mesh.validate_on(&*scene.geometry, &fixed, false).unwrap();
    assert_eq!(r.mesh.points[idx], target);
    assert!(r.mesh.quality_stats().q_min >= 0.6);
    // The same edits at the same steps give the same mesh.
    let mut again = Mesher::new(scene).unwrap();
    for _ in 0..5 {
        again.step().unwrap();
    }
    again.add_fixed_point(DVec2::new(0.3, 0.2)).unwrap();
    for _ in 0..5 {
        again.step().unwrap();
    }
    again.move_fixed_point(idx, target).unwrap();
    again.set_q_min(0.6).unwrap();
    assert_eq!(again.run().unwrap().mesh, r.mesh);
}

/// A new domain during a coarse level: the run goes on on the new domain at every level.
#[test]
fn a_new_geometry_during_a_coarse_level_is_meshed() {
    let scene = three_level_disc();
    let mut m = Mesher::new(scene.clone()).unwrap();
    for _ in 0..8 {
        m.step().unwrap();
    }
    assert_eq!(m.level(), (1, 3));
    let square = Scene::new(
        Shape::rectangle(-0.9, 0.9, -0.9, 0.9),
        scene.h0,
        BBox::new([-1.0, -1.0], [1.0, 1.0]),
    )
    .with_fixed(&[[-0.9, -0.9], [0.9, -0.9], [0.9, 0.9], [-0.9, 0.9]]);
    m.set_geometry(square.clone()).unwrap();
    let r = m.run().unwrap();
    assert!(r.converged);
    r.mesh
        .validate_on(&*square.geometry, &square.fixed, false)
        .unwrap();
    let area: f64 = r.mesh.areas().iter().sum();
    assert!((area - 3.24).abs() < 1e-9, "{area}");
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

/// The size function is compiled once, by the finest level, and shared by every coarse level
/// (the same field at their own h0), for the geometry-based, a custom and the uniform size;
/// the paper's own coarse levels ([`Params::coarse_levels`]) still compile theirs.
#[test]
fn the_levels_share_one_compiled_size_function() {
    for (name, h0) in [("cavity", 0.0), ("lshape", 0.05 / 16.0), ("disc", 0.018)] {
        let mut scene = multilevel(examples::scene(name).unwrap());
        if h0 > 0.0 {
            scene.h0 = h0;
        }
        let m = Mesher::new(scene.clone()).unwrap();
        let ids = m.size_field_ids();
        assert!(ids.len() >= 2, "{name}: {} levels", ids.len());
        assert_eq!(ids.len(), m.level().1, "{name}");
        assert!(ids.iter().all(|&id| id == ids[0]), "{name}: {ids:?}");
        assert_eq!(ids[0] == 0, name == "disc", "{name}: {ids:?}");
    }
    let mut paper = examples::scene("cavity").unwrap();
    paper.params.schedule = Schedule::Paper;
    paper.params.coarse_levels = 1;
    let ids = Mesher::new(paper).unwrap().size_field_ids();
    assert_eq!(ids.len(), 2);
    assert_ne!(
        ids[0], ids[1],
        "the paper's coarse level compiles its own size"
    );
}

/// The geometry-based cases with the shared size (the cavity with a coarse level): every
/// level's start mesh is valid, q_min >= 0.7, and the result is the same, bit for bit,
/// stepped, run and on threads.
#[test]
fn geometry_based_cases_mesh_every_level_valid_and_deterministic() {
    for name in ["hook", "holes", "cavity"] {
        let scene = multilevel(examples::scene(name).unwrap());
        let mut m = Mesher::new(scene.clone()).unwrap();
        assert!(
            name != "cavity" || m.level().1 >= 2,
            "{name}: {:?}",
            m.level()
        );
        let mut refined = 0;
        loop {
            let e = m.step().unwrap();
            if let StepEvent::LevelRefined { level, .. } = e {
                refined += 1;
                let mesh = m.mesh().unwrap();
                mesh.validate_on(&*scene.geometry, &scene.fixed, false)
                    .unwrap_or_else(|err| panic!("{name}: level {level}'s start: {err}"));
            }
            if e.is_final() {
                break;
            }
        }
        assert_eq!(refined, m.level().1 - 1, "{name}");
        let a = m.mesh().unwrap();
        a.validate_on(&*scene.geometry, &scene.fixed, false)
            .unwrap();
        assert!(
            a.quality_stats().q_min >= 0.7,
            "{name}: {:?}",
            a.quality_stats()
        );
        let b = generate(scene.clone()).unwrap().mesh;
        let mut par = scene;
        par.params.parallelism = kmg_core::Parallelism::Rayon;
        let c = generate(par).unwrap().mesh;
        let bits = |m: &kmg_core::Mesh| {
            m.points
                .iter()
                .map(|p| (p.x.to_bits(), p.y.to_bits()))
                .collect::<Vec<_>>()
        };
        assert_eq!(bits(&a), bits(&b), "{name}: stepping and run() differ");
        assert_eq!(bits(&a), bits(&c), "{name}: threads change the mesh");
        assert_eq!(a.triangles, c.triangles, "{name}");
    }
}

/// The finest level's iterations do not grow with N: on the uniform disc at 4× the nodes
/// its smoothing iterations (the polish's sweeps apart) differ by at most 10, and the polish
/// takes at most `polish_sweeps` sweeps whatever N (its stopping rule may end it sooner on
/// the smaller mesh). The smoothing is capped at `multilevel_max_iterations` moves; only the
/// repairs of a capped level add iterations (two each: the repair and one move), so 10
/// allows five more repair rounds at the larger N (the growth this replaces was 10 moves a
/// round, 37 → 92 iterations on the graded L-shape from 7k to 116k nodes).
#[test]
fn the_finest_levels_iterations_are_flat_in_n() {
    let run = |h0: f64| {
        let scene = multilevel(examples::scene("disc").unwrap().with_h0(h0));
        let r = generate(scene.clone()).unwrap();
        r.mesh
            .validate_on(&*scene.geometry, &scene.fixed, false)
            .unwrap();
        assert!(r.converged);
        assert!(r.stats.polish_sweeps <= Params::default().polish_sweeps);
        (
            r.mesh.points.len(),
            r.stats.iterations - r.stats.polish_sweeps,
            r.stats.coarse_levels,
        )
    };
    let (n1, it1, l1) = run(0.02);
    let (n2, it2, l2) = run(0.01);
    let ratio = n2 as f64 / n1 as f64;
    assert!((3.5..4.5).contains(&ratio), "{n1} → {n2} nodes");
    assert!(l1 >= 1 && l2 >= l1, "coarse levels {l1}, {l2}");
    let p = Params::default();
    let bound = p.multilevel_max_iterations + 10;
    assert!(it1 <= bound && it2 <= bound, "{it1}, {it2} > {bound}");
    assert!(
        it1.abs_diff(it2) <= 10,
        "{n1} nodes: {it1}, {n2} nodes: {it2}"
    );
}

/// A coarse level too coarse for a thin part of the domain (the plate's slot at twice its
/// h0 pinches) does not fail the run: the finer level starts from Step 0's random nodes
/// instead, converges, and its mesh is valid with every `q >= q_min`. (The multilevel
/// schedule asks for no coarse level at this node count; the paper's `coarse_levels` does.)
#[test]
fn a_coarse_level_too_coarse_for_a_thin_part_falls_back_to_step_0() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../assets/scenes/plate-slot-holes.ron");
    let mut scene = kmg_core::scene_file::load(&path)
        .unwrap()
        .to_scene()
        .unwrap();
    scene.params.seed = 1;
    scene.params.schedule = Schedule::Paper;
    scene.params.coarse_levels = 1;
    let mut m = Mesher::new(scene.clone()).unwrap();
    assert_eq!(m.level(), (1, 2));
    let mut refined = false;
    loop {
        let e = m.step().unwrap();
        refined |= matches!(e, StepEvent::LevelRefined { .. });
        if e.is_final() {
            break;
        }
    }
    assert!(!refined, "the pinched coarse level was refined");
    assert!(m.converged(), "{:?}", m.stats());
    assert!(m.stats().coarse_iterations > 0, "{:?}", m.stats());
    let mesh = m.mesh().unwrap();
    mesh.validate_on(&*scene.geometry, &scene.fixed, false)
        .unwrap();
    assert!(mesh.quality_stats().q_min >= scene.params.q_min);
}

/// A new geometry during the quality polish drops the polish of the old nodes: the run goes
/// on from the new nodes and polishes them in turn (it used to finish the old polish on the
/// new nodes and report a converged mesh without triangles).
#[test]
fn a_new_geometry_during_the_polish_polishes_the_new_mesh() {
    let scene = examples::scene("hook").unwrap();
    let mut m = Mesher::new(scene.clone()).unwrap();
    while !m.stage().starts_with("quality polish") {
        assert!(!m.step().unwrap().is_final(), "no polish");
    }
    let sweeps = m.stats().polish_sweeps;
    m.set_geometry(scene.clone()).unwrap();
    let r = m.run().unwrap();
    assert!(r.converged);
    assert!(!m.triangles().is_empty());
    assert!(
        r.stats.polish_sweeps > sweeps + 1,
        "the new mesh was not polished"
    );
    r.mesh
        .validate_on(&*scene.geometry, &scene.fixed, false)
        .unwrap();
}

/// First aid: a q_min raised on a converged mesh to what the polish reaches (0.8 on the hook,
/// whose force equilibrium has triangles near 0.6) is met by polishing, without repairs: no
/// node is lost (a repair takes nodes, and repairs at 0.75 used to erode the hook to 1 300 of
/// its 1 500 nodes without reaching it).
#[test]
fn a_raised_q_min_is_met_by_the_polish_without_repairs() {
    for name in ["hook", "holes", "cavity"] {
        let scene = examples::scene(name).unwrap();
        let mut m = Mesher::new(scene.clone()).unwrap();
        let before = m.run().unwrap();
        m.set_q_min(0.8).unwrap();
        let r = m.run().unwrap();
        assert!(r.converged, "{name}");
        assert_eq!(r.stats.repaired, before.stats.repaired, "{name}: repairs");
        assert_eq!(r.mesh.points.len(), before.mesh.points.len(), "{name}");
        assert!(r.mesh.quality_stats().q_min >= 0.8, "{name}");
        r.mesh
            .validate_on(&*scene.geometry, &scene.fixed, false)
            .unwrap();
    }
}
