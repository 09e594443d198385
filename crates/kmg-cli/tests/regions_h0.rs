//! `kmg mesh --h0` on a scene with regions and curves: the chains are sampled at the new edge
//! length (they were kept at the file's h0, so a finer --h0 ran 5000 iterations to q_min 0).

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
