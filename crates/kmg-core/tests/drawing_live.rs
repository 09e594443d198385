//! `Mesher::set_geometry` during a run: a drawn domain edited between steps (a hole moved, the
//! plate widened, a hole removed) ends in a mesh valid for the new domain, with the new
//! corners as its fixed points; the same edits give the same mesh.

use kmg_core::drawing::PrimitiveShape;
use kmg_core::scene_file::{self, SceneFile};
use kmg_core::{DVec2, Mesh, Mesher, Scene};

const DRAWN: &str = r#"(
    drawing: (
        primitives: [
            (label: "R1", shape: Rectangle(min: (0, 0), max: (2, 1)), sides: {2: "inlet"}),
            (label: "C1", shape: Circle(center: (0.6, 0.5), radius: 0.2), name: "holes"),
            (label: "C2", shape: Circle(center: (1.4, 0.5), radius: 0.2), name: "holes"),
        ],
        formula: "R1 - C1 - C2",
    ),
    h0: 0.08,
)"#;

fn edited(f: &SceneFile, edit: impl Fn(&mut kmg_core::drawing::Drawing)) -> SceneFile {
    let mut d = f.drawing.clone().unwrap();
    edit(&mut d);
    let mut g = f.clone();
    g.set_drawing(d).unwrap();
    g
}

fn check(m: &Mesher, scene: &Scene) -> Mesh {
    let mesh = m.mesh().unwrap();
    mesh.validate().unwrap();
    mesh.validate_on(&*scene.geometry, &scene.fixed, false)
        .unwrap_or_else(|e| panic!("{e}"));
    mesh
}

/// Steps `k` times (or to the end).
fn steps(m: &mut Mesher, k: usize) {
    for _ in 0..k {
        if m.step().unwrap().is_final() {
            break;
        }
    }
}

fn live_run() -> (Mesh, Scene, usize, usize) {
    let file = scene_file::parse(DRAWN).unwrap();
    let mut m = Mesher::new(file.to_scene().unwrap()).unwrap();
    steps(&mut m, 15);
    // Drag C2 to the right in three small moves, a few steps each, as a handle would.
    let mut f = file.clone();
    for x in [1.45, 1.5, 1.55] {
        f = edited(&f, |d| {
            d.primitives[2].shape = PrimitiveShape::Circle {
                center: [x, 0.5],
                radius: 0.2,
            }
        });
        m.set_geometry(f.to_scene().unwrap()).unwrap();
        steps(&mut m, 3);
    }
    let moved_nodes = m.points().len();
    // Widen the plate to x = 3: the domain grows by half.
    let wide = edited(&f, |d| {
        d.primitives[0].shape = PrimitiveShape::Rectangle {
            min: [0.0, 0.0],
            max: [3.0, 1.0],
        }
    });
    let scene = wide.to_scene().unwrap();
    m.set_geometry(scene.clone()).unwrap();
    assert!(!m.finished());
    m.run().unwrap();
    let wide_nodes = m.points().len();
    (check(&m, &scene), scene, moved_nodes, wide_nodes)
}

#[test]
fn set_geometry_during_a_run_ends_valid_for_the_new_domain() {
    let (mesh, scene, moved_nodes, wide_nodes) = live_run();
    // The new corners are the fixed points: the widened rectangle's four.
    let expect = [[0.0, 0.0], [3.0, 0.0], [3.0, 1.0], [0.0, 1.0]];
    assert_eq!(scene.fixed.len(), 4);
    for (f, e) in scene.fixed.iter().zip(expect) {
        assert_eq!(*f, DVec2::from(e));
    }
    assert_eq!(mesh.n_fixed, 4);
    assert_eq!(&mesh.points[..4], &scene.fixed[..]);
    // The grown domain got about half as many nodes again.
    let ratio = wide_nodes as f64 / moved_nodes as f64;
    assert!((1.3..1.8).contains(&ratio), "{moved_nodes} -> {wide_nodes}");
    // Triangles cover the new domain: their area is the plate's less the two holes.
    let area: f64 = mesh
        .triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| mesh.points[i as usize]);
            0.5 * (b - a).perp_dot(c - a)
        })
        .sum();
    let exact = 3.0 - 2.0 * std::f64::consts::PI * 0.04;
    assert!((area - exact).abs() < 0.01 * exact, "{area} vs {exact}");
    // The moved hole's boundary nodes lie on the circle at its new place.
    let c2 = DVec2::new(1.55, 0.5);
    let on_c2 = mesh
        .boundary_nodes
        .iter()
        .filter(|&&i| ((mesh.points[i as usize] - c2).length() - 0.2).abs() < 1e-6)
        .count();
    assert!(on_c2 >= 10, "{on_c2}");
    // The names follow: the top edge of the wide plate is still "inlet".
    assert!(mesh.tag_names.iter().any(|n| n == "inlet"));
    // The same edits give the same mesh, bit for bit.
    let (again, ..) = live_run();
    assert_eq!(mesh.points.len(), again.points.len());
    assert!(
        mesh.points
            .iter()
            .zip(&again.points)
            .all(|(a, b)| a.x.to_bits() == b.x.to_bits() && a.y.to_bits() == b.y.to_bits())
    );
    assert_eq!(mesh.triangles, again.triangles);
}

#[test]
fn set_geometry_shrinks_and_refuses_bad_scenes() {
    let file = scene_file::parse(DRAWN).unwrap();
    let mut m = Mesher::new(file.to_scene().unwrap()).unwrap();
    m.run().unwrap();
    let before = m.points().len();
    // Drop C2 and cut the plate to x = 1.2: the converged run starts again.
    let small = edited(&file, |d| {
        d.primitives.truncate(2);
        d.formula = "R1 - C1".into();
        d.primitives[0].shape = PrimitiveShape::Rectangle {
            min: [0.0, 0.0],
            max: [1.2, 1.0],
        };
    });
    let scene = small.to_scene().unwrap();
    m.set_geometry(scene.clone()).unwrap();
    assert!(!m.finished());
    m.run().unwrap();
    let mesh = check(&m, &scene);
    assert!(
        mesh.points.len() < before * 3 / 4,
        "{before} -> {}",
        mesh.points.len()
    );
    // A fixed point outside the new domain is refused and the mesher is left as it was.
    let mut bad = scene.clone();
    bad.fixed.push(DVec2::new(5.0, 5.0));
    let n = m.points().len();
    assert!(m.set_geometry(bad).is_err());
    assert_eq!(m.points().len(), n);
    assert!(m.finished());
}
