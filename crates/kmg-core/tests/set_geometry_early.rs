//! `Mesher::set_geometry` on a mesher that has made few steps (0, 1, 2, 5): the run on the
//! new domain ends with about as many nodes as a fresh `Mesher::new` on it (within ±30 %),
//! and its mesh is valid for the new domain.

use kmg_core::drawing::{Drawing, Primitive, PrimitiveShape};
use kmg_core::scene_file::SceneFile;
use kmg_core::{Mesher, Scene};

fn plate() -> Primitive {
    Primitive::new(
        "R1",
        PrimitiveShape::Rectangle {
            min: [-0.8, -0.4],
            max: [0.8, 0.4],
        },
    )
}

fn circle(label: &str, x: f64) -> Primitive {
    Primitive::new(
        label,
        PrimitiveShape::Circle {
            center: [x, 0.0],
            radius: 0.2,
        },
    )
}

fn scene(d: Drawing) -> Scene {
    SceneFile::from_drawing(d, 0.08)
        .unwrap()
        .to_scene()
        .unwrap()
}

fn old_domain() -> Scene {
    scene(Drawing::new(vec![plate()]))
}

fn new_domain() -> Scene {
    let mut d = Drawing::new(vec![plate(), circle("C1", -0.4), circle("C2", 0.4)]);
    d.formula = "R1 - C1 - C2".into();
    scene(d)
}

/// Steps to the end or `k` steps, whichever comes first.
fn steps(m: &mut Mesher, k: usize) {
    for _ in 0..k {
        if m.step().unwrap().is_final() {
            break;
        }
    }
}

/// Node count of a fresh run on the new domain, and of a run switched to it after `before`
/// steps on the plain plate (each checked valid on the new domain).
fn switched_after(before: usize) -> usize {
    let new = new_domain();
    let mut m = Mesher::new(old_domain()).unwrap();
    steps(&mut m, before);
    m.set_geometry(new.clone()).unwrap();
    steps(&mut m, 400);
    assert!(
        m.finished(),
        "after {before} steps: not finished in 400 more"
    );
    let n = m.points().len();
    assert!(
        n >= 50,
        "after {before} steps: the mesh collapsed to {n} nodes"
    );
    let mesh = m.mesh().unwrap();
    mesh.validate().unwrap();
    mesh.validate_on(&*new.geometry, &new.fixed, false)
        .unwrap_or_else(|e| panic!("after {before} steps: {e}"));
    mesh.points.len()
}

fn fresh() -> usize {
    let new = new_domain();
    let mut m = Mesher::new(new.clone()).unwrap();
    steps(&mut m, 400);
    assert!(m.finished());
    let mesh = m.mesh().unwrap();
    mesh.validate().unwrap();
    mesh.validate_on(&*new.geometry, &new.fixed, false).unwrap();
    mesh.points.len()
}

#[test]
fn set_geometry_after_few_steps_keeps_the_node_count() {
    let want = fresh() as f64;
    for before in [0, 1, 2, 5] {
        let got = switched_after(before) as f64;
        eprintln!("after {before} steps: {got} nodes, fresh {want}");
        assert!(
            (got - want).abs() <= 0.3 * want,
            "set_geometry after {before} steps: {got} nodes, a fresh mesher gives {want}"
        );
    }
}
