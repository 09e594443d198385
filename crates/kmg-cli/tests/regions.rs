//! `kmg mesh` on a scene with regions and curves: `--h0` resamples the chains (they were kept
//! at the file's h0, so a finer --h0 ran 5000 iterations to q_min 0), and refinement and curved
//! 6-node triangles keep interface and curve nodes on their curves.

use std::path::Path;
use std::process::{Command, Output};

fn kmg(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_kmg"))
        .args(args)
        .output()
        .expect("kmg runs")
}

/// The number of inner edges `kmg mesh` prints ("inner edges     N: …").
fn inner_edges(stdout: &str) -> usize {
    stdout
        .lines()
        .find_map(|l| l.strip_prefix("inner edges"))
        .and_then(|l| l.trim().split(':').next())
        .and_then(|n| n.trim().parse().ok())
        .unwrap_or_else(|| panic!("no inner-edge line in {stdout}"))
}

#[test]
fn a_finer_h0_resamples_the_interface_and_the_crack() {
    let scene =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/scenes/inclusion-crack.ron");
    let out = std::env::temp_dir().join(format!("kmg-cli-regions-h0-{}.json", std::process::id()));
    let o = kmg(&[
        "mesh",
        scene.to_str().unwrap(),
        "--h0",
        "0.03",
        "-o",
        out.to_str().unwrap(),
    ]);
    let stdout = String::from_utf8_lossy(&o.stdout);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(0), "{stderr}");
    assert!(!stdout.contains("not converged"), "{stdout}\n{stderr}");
    // The interface (a circle of radius 0.5) and the crack (length 0.8) at edges about 0.03:
    // at least (π + 0.8) / (1.1 · 0.03) ≈ 119 chain edges; at the file's h0 0.05 it is ≤ 79.
    let n = inner_edges(&stdout);
    let least = ((std::f64::consts::PI + 0.8) / (1.1 * 0.03)).floor() as usize;
    assert!(
        n >= least,
        "{n} inner edges at h0 0.03, expected at least {least}\n{stdout}"
    );
    // The mesh is readable and passes `kmg check` with the scene (conformity, nodes on curves).
    let c = kmg(&[
        "check",
        out.to_str().unwrap(),
        "--scene",
        scene.to_str().unwrap(),
        "--h0",
        "0.03",
    ]);
    assert_eq!(
        c.status.code(),
        Some(0),
        "{}{}",
        String::from_utf8_lossy(&c.stdout),
        String::from_utf8_lossy(&c.stderr)
    );
    let _ = std::fs::remove_file(&out);
}

/// The nodes of the inner edges tagged `name`, read back from a mesh file `kmg mesh` wrote.
fn inner_nodes(mesh: &kmg_core::Mesh, name: &str) -> Vec<Point> {
    let tag = mesh
        .tag_names
        .iter()
        .position(|n| n == name)
        .unwrap_or_else(|| panic!("no tag {name} in {:?}", mesh.tag_names)) as u32;
    let mut nodes: Vec<u32> = mesh
        .inner_edges
        .iter()
        .filter(|e| e.tag == tag)
        .flat_map(|e| e.nodes)
        .collect();
    nodes.sort_unstable();
    nodes.dedup();
    nodes
        .iter()
        .map(|&v| {
            let p = mesh.points[v as usize];
            (p.x, p.y)
        })
        .collect()
}

/// A point as (x, y).
type Point = (f64, f64);

/// `--refine` and `--order 2 --curved` on a scene with an interface and a crack: the new
/// nodes of the interface lie on its circle (|p| = 0.5) and those of the crack on its line
/// (y = 0.8), checked against the closed forms. They were left on the chords (7e-4 off the
/// circle after one refinement) while `kmg mesh` reported success.
#[test]
fn refined_and_curved_6_node_interfaces_stay_on_their_curves() {
    let scene =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/scenes/inclusion-crack.ron");
    for (k, extra) in [
        &["--refine", "2"][..],
        &["--order", "2", "--curved"][..],
        &["--refine", "1", "--order", "2", "--curved"][..],
    ]
    .iter()
    .enumerate()
    {
        let out = std::env::temp_dir().join(format!(
            "kmg-cli-regions-refine-{}-{k}.json",
            std::process::id()
        ));
        let mut args = vec!["mesh", scene.to_str().unwrap(), "-o", out.to_str().unwrap()];
        args.extend_from_slice(extra);
        let o = kmg(&args);
        assert_eq!(
            o.status.code(),
            Some(0),
            "{extra:?}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let mesh = kmg_core::io::read_mesh(&out, kmg_core::io::Format::Json).expect("reads back");
        mesh.validate().expect("valid");
        // 6-node meshes: the midpoint node of each inner edge is among the curve's nodes.
        let with_mids = |name: &str| {
            let mut pts = inner_nodes(&mesh, name);
            if let (Some(mid), true) = (&mesh.edge_midpoints, mesh.order() == 2) {
                let tag = mesh.tag_names.iter().position(|n| n == name).unwrap() as u32;
                for e in mesh.inner_edges.iter().filter(|e| e.tag == tag) {
                    let [a, b] = [e.nodes[0].min(e.nodes[1]), e.nodes[0].max(e.nodes[1])];
                    let id = mesh
                        .edges
                        .binary_search(&[a, b])
                        .expect("an inner edge is an edge");
                    let p = mesh.points[mid[id] as usize];
                    pts.push((p.x, p.y));
                }
            }
            pts
        };
        let circle = with_mids("interface");
        let line = with_mids("crack");
        assert!(
            circle.len() > 100 && line.len() > 20,
            "{extra:?}: {} / {}",
            circle.len(),
            line.len()
        );
        let off_circle = circle
            .iter()
            .map(|&(x, y)| (x.hypot(y) - 0.5).abs())
            .fold(0.0, f64::max);
        let off_line = line
            .iter()
            .map(|&(_, y)| (y - 0.8).abs())
            .fold(0.0, f64::max);
        assert!(
            off_circle < 1e-10,
            "{extra:?}: an interface node {off_circle:e} off the circle"
        );
        assert!(
            off_line < 1e-10,
            "{extra:?}: a crack node {off_line:e} off its line"
        );
        let _ = std::fs::remove_file(&out);
    }
}
