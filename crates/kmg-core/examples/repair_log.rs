//! Logs Step 5's repair rounds of one example at a raised q_min: per round the bad triangles,
//! the repaired ones, the nodes left and the quality distribution.
//!
//! `cargo run --release -p kmg-core --example repair_log -- hook 0.7 multilevel`

use kmg_core::{Mesher, Schedule, StepEvent, examples};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let name = args.get(1).map_or("hook", String::as_str);
    let q_min: f64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(0.7);
    let schedule = match args.get(3).map(String::as_str) {
        Some("paper") => Schedule::Paper,
        _ => Schedule::Multilevel,
    };
    let mut scene = examples::scene(name).expect("an example");
    scene.params.schedule = schedule;
    // With a fourth argument "edit": converge at the scene's q_min first, then raise it.
    let edit = args.get(4).is_some_and(|a| a == "edit");
    if !edit {
        scene.params.q_min = q_min;
    }
    let mut m = Mesher::new(scene).expect("a mesher");
    if edit {
        m.run().expect("a run");
        println!(
            "converged at the scene's q_min after {} iterations",
            m.iteration()
        );
        m.set_q_min(q_min).expect("q_min");
    }
    let mut since = 0;
    loop {
        let before = m.points().len();
        let q0 = m.qualities();
        let e = match m.step() {
            Ok(e) => e,
            Err(err) => {
                println!("error after {} iterations: {err}", m.iteration());
                return;
            }
        };
        since += 1;
        if let StepEvent::QualityFix { triangles, worst_q } = e {
            let bad = q0.iter().filter(|&&x| x < q_min).count();
            let low = q0.iter().filter(|&&x| x < 0.5).count();
            let mean = q0.iter().sum::<f64>() / q0.len() as f64;
            println!(
                "it {:5} level {:?} +{since:3} moves tolp {:.4}: bad {bad:3} (<0.5: {low:3}) repaired {triangles:3} worst {worst_q:.3} q_mean {mean:.3} nodes {before} -> {}",
                m.iteration(),
                m.level(),
                m.last_tolp(),
                m.points().len()
            );
            since = 0;
        } else if !matches!(e, StepEvent::Moved { .. }) {
            println!("it {:5} {e:?}", m.iteration());
            since = 0;
        }
        if e.is_final() {
            let r = m.result().expect("a mesh");
            let q = r.mesh.qualities();
            let qmin = q.iter().copied().fold(1.0, f64::min);
            println!(
                "{e:?} after {} iterations: {} nodes, q_min {qmin:.3} stats {:?}",
                m.iteration(),
                r.mesh.points.len(),
                r.stats
            );
            break;
        }
    }
}
