//! Step 5's repairs at a raised q_min: the multilevel schedule's runs end with a
//! valid mesh that keeps most of its nodes, and say honestly whether q_min was reached.

use kmg_core::quality::triangle_quality;
use kmg_core::{Mesher, Schedule, examples, generate};

fn nodes_at(name: &str, q_min: f64) -> (usize, kmg_core::MeshResult) {
    let mut scene = examples::scene(name).unwrap();
    scene.params.schedule = Schedule::Multilevel;
    scene.params.q_min = q_min;
    let r = Mesher::new(scene.clone())
        .unwrap()
        .run()
        .unwrap_or_else(|e| panic!("{name} at q_min {q_min}: {e}"));
    r.mesh
        .validate_on(&*scene.geometry, &scene.fixed, false)
        .unwrap_or_else(|e| panic!("{name} at q_min {q_min}: {e}"));
    (r.mesh.points.len(), r)
}

fn check(name: &str, q_mins: &[f64]) {
    // The default q_min's run: the node count the raised ones are held to.
    let (n0, _) = nodes_at(name, 0.5);
    for &q_min in q_mins {
        let (n, r) = nodes_at(name, q_min);
        assert!(
            n * 5 >= n0 * 4,
            "{name} at q_min {q_min}: {n} nodes of {n0} at q_min 0.5"
        );
        let worst = r
            .mesh
            .triangles
            .iter()
            .map(|t| {
                let p = t.map(|v| r.mesh.points[v as usize]);
                triangle_quality(p[0], p[1], p[2])
            })
            .fold(1.0, f64::min);
        if r.converged {
            assert!(!r.stats.q_min_not_reached, "{name} at q_min {q_min}");
            assert!(
                worst >= q_min,
                "{name} at q_min {q_min}: converged with a triangle of q {worst}"
            );
        } else {
            // Only the repair budget ends a run early here (far below the iteration limit).
            assert!(
                r.stats.q_min_not_reached,
                "{name} at q_min {q_min}: not converged, budget not spent"
            );
            assert!(worst < q_min, "{name} at q_min {q_min}: q_min was reached");
        }
    }
}

#[test]
fn raised_q_min_keeps_the_disc_and_the_l_shape() {
    check("disc", &[0.6, 0.7, 0.75]);
    check("lshape", &[0.6, 0.7, 0.75]);
}

#[test]
fn raised_q_min_keeps_the_geometry_based_cases() {
    check("holes", &[0.7, 0.75]);
    check("hook", &[0.7, 0.75]);
    check("cavity", &[0.7, 0.75]);
}

/// A run stopped by the repair budget (the hook at q_min 0.9, out of its reach) is flagged
/// and ends with the best mesh its first aid left (the polished mesh, not the one the repairs
/// eroded after it); an edit that lowers q_min reopens it, clears the flag and converges.
#[test]
fn an_edit_after_the_repair_budget_reopens_the_run_and_clears_the_flag() {
    let mut scene = examples::scene("hook").unwrap();
    scene.params.schedule = Schedule::Multilevel;
    let converged = generate(scene.clone()).unwrap();
    scene.params.q_min = 0.9;
    let mut m = Mesher::new(scene.clone()).unwrap();
    while !m.finished() {
        m.step().unwrap();
    }
    assert!(!m.converged());
    assert!(m.stats().q_min_not_reached, "the budget was not spent");
    let kept = m.result().unwrap().mesh;
    kept.validate_on(&*scene.geometry, &scene.fixed, false)
        .unwrap();
    let worst = kept.quality_stats().q_min;
    assert!(
        worst >= 0.75,
        "the budget stop kept a mesh of q_min {worst}"
    );
    assert!(
        kept.points.len() * 100 >= converged.mesh.points.len() * 95,
        "the budget stop kept {} of {} nodes",
        kept.points.len(),
        converged.mesh.points.len()
    );
    let at_stop = m.iteration();
    m.set_q_min(0.5).unwrap();
    assert!(!m.finished());
    assert!(!m.stats().q_min_not_reached, "the flag outlived the edit");
    m.step().unwrap();
    assert!(m.iteration() > at_stop, "the reopened run did not step");
    let r = m.run().unwrap();
    assert!(
        r.converged,
        "the reopened run did not converge at q_min 0.5"
    );
    r.mesh
        .validate_on(&*scene.geometry, &scene.fixed, false)
        .unwrap();
}
