//! The paper's cases of Section 8 (its Figures 3–11 and Tables 5–8): node counts within ±15 % of the
//! paper, every one of ten seeds converged with `q_min >= 0.5`, every mesh valid.

use kmg_core::{Mesh, MeshResult, Scene, examples, generate};

/// Meshes `scene` with seeds 0..10 and checks every run; returns the node counts.
fn ten_seeds(name: &str, scene: &Scene) -> Vec<usize> {
    let mut counts = Vec::new();
    for seed in 0..10 {
        let mut s = scene.clone();
        s.params.seed = seed;
        let r: MeshResult =
            generate(s.clone()).unwrap_or_else(|e| panic!("{name} seed {seed}: {e}"));
        check(name, seed, &s, &r.mesh);
        assert!(
            r.converged,
            "{name} seed {seed} did not converge: {:?}",
            r.stats
        );
        assert!(
            r.stats.iterations < s.params.iter_max,
            "{name} seed {seed} hit the iteration limit"
        );
        let q = r.mesh.quality_stats().q_min;
        assert!(
            q >= s.params.q_min,
            "{name} seed {seed}: q_min {q} < {}",
            s.params.q_min
        );
        counts.push(r.mesh.points.len());
    }
    counts
}

fn check(name: &str, seed: u64, scene: &Scene, mesh: &Mesh) {
    mesh.validate_on(&*scene.geometry, &scene.fixed, false)
        .unwrap_or_else(|e| panic!("{name} seed {seed}: {e}"));
}

fn assert_near(name: &str, counts: &[usize], paper: f64) {
    for &n in counts {
        let ratio = n as f64 / paper;
        assert!(
            (0.85..=1.15).contains(&ratio),
            "{name}: N = {n} is not within 15 % of the paper's {paper}"
        );
    }
}

#[test]
fn table5_unit_disc_uniform() {
    let counts = ten_seeds("disc", &examples::scene("disc").unwrap());
    assert_near("disc", &counts, 364.0);
}

#[test]
fn table6_unit_disc_graded() {
    let counts = ten_seeds("disc-graded", &examples::scene("disc-graded").unwrap());
    // The paper's ten runs give N = 580 … 613.
    assert_near("disc-graded", &counts, 597.0);
}

#[test]
fn table8_lshape_h0_005_and_005_over_2() {
    let base = examples::scene("lshape").unwrap();
    assert_near("lshape h0=0.05", &ten_seeds("lshape", &base), 129.0);
    assert_near(
        "lshape h0=0.05/2",
        &ten_seeds("lshape/2", &base.clone().with_h0(0.025)),
        479.0,
    );
}

#[test]
fn table8_lshape_h0_005_over_4() {
    let base = examples::scene("lshape").unwrap().with_h0(0.05 / 4.0);
    assert_near("lshape h0=0.05/4", &ten_seeds("lshape/4", &base), 1911.0);
}

#[test]
fn table8_lshape_h0_005_over_8() {
    let base = examples::scene("lshape").unwrap().with_h0(0.05 / 8.0);
    assert_near("lshape h0=0.05/8", &ten_seeds("lshape/8", &base), 7453.0);
}

#[test]
fn figure8_hook() {
    let counts = ten_seeds("hook", &examples::scene("hook").unwrap());
    assert_near("hook", &counts, 1520.0);
}

#[test]
fn figure10_square_with_holes() {
    let counts = ten_seeds("holes", &examples::scene("holes").unwrap());
    assert_near("holes", &counts, 1184.0);
}

#[test]
fn figure11_cavity() {
    let counts = ten_seeds("cavity", &examples::scene("cavity").unwrap());
    assert_near("cavity", &counts, 2629.0);
}

#[test]
fn figure4_polygon_and_two_circles_converge_with_guaranteed_quality() {
    // No node count in the paper for these two: quality and validity only.
    ten_seeds("polygon", &examples::scene("polygon").unwrap());
    ten_seeds("two-circles", &examples::scene("two-circles").unwrap());
}
