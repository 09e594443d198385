//! The parallel kernels (bar measures, forces, the move, the stop measures) in fixed chunks:
//! the same mesh, bit for bit, on one thread and on pools of 2 and 3 threads, on meshes large
//! enough that every kernel runs over many chunks (more than 2 048 nodes and bars), under the
//! multilevel schedule (the Hilbert order and the 1 → 4 level starts included) and the paper's.

use kmg_core::{Mesh, Parallelism, Schedule, SizeFunction, examples, generate};

fn bits(m: &Mesh) -> Vec<(u64, u64)> {
    m.points
        .iter()
        .map(|p| (p.x.to_bits(), p.y.to_bits()))
        .collect()
}

fn on_threads(threads: usize, scene: kmg_core::Scene) -> Mesh {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(|| generate(scene).unwrap().mesh)
}

#[test]
fn thread_counts_give_the_same_mesh() {
    let cases = [
        ("disc", 0.025, Schedule::Multilevel),
        ("lshape", 0.035, Schedule::Multilevel),
        ("lshape", 0.035, Schedule::Paper),
    ];
    for (name, h0, schedule) in cases {
        let mut scene = examples::scene(name)
            .unwrap()
            .with_h0(h0)
            .with_size(SizeFunction::Uniform);
        scene.params.schedule = schedule;
        let geometry = scene.geometry.clone();
        let fixed = scene.fixed.clone();
        let one = generate(scene.clone()).unwrap().mesh;
        one.validate_on(&*geometry, &fixed, false).unwrap();
        assert!(
            one.points.len() > 2 * 2048,
            "{name}: {} nodes, too few for several chunks",
            one.points.len()
        );
        scene.params.parallelism = Parallelism::Rayon;
        for threads in [1, 2, 3] {
            let m = on_threads(threads, scene.clone());
            assert_eq!(
                m, one,
                "{name} {schedule:?}: {threads} threads change the mesh"
            );
            assert_eq!(bits(&m), bits(&one), "{name}: position bits differ");
        }
    }
}
