//! Size objects (issue 22): the scene files of the issue, the estimate, the achieved sizes,
//! the grading limit, the warnings.

use std::path::{Path, PathBuf};

use kmg_core::scene_file::{self, SceneFile};
use kmg_core::size::{self, SizeWarning};
use kmg_core::{DVec2, Mesh, Mesher};

fn asset(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/scenes").join(name)
}

fn mesh(f: &SceneFile) -> Mesh {
    let scene = f.to_scene().unwrap_or_else(|e| panic!("{e}"));
    let r = Mesher::new(scene).unwrap().run().unwrap();
    assert!(r.converged);
    r.mesh.validate().unwrap();
    r.mesh
}

#[test]
fn figures() {
    for name in ["sizes-point.ron", "sizes-plate.ron", "plate-drawn.ron"] {
        let f = scene_file::load(&asset(name)).unwrap();
        let scene = f.to_scene().unwrap();
        let e = size::estimate(&scene).unwrap();
        let t = std::time::Instant::now();
        let m = mesh(&f);
        let a = size::achieved(&m, &f.to_scene().unwrap()).unwrap().unwrap();
        eprintln!("{name}: est {:.0} nodes {} ratio {:.3}  achieved {a:?} h0m {} {:?}", e.nodes, m.points.len(), m.points.len() as f64 / e.nodes, scene.h0, t.elapsed());
    }
}
