//! The quality polish of the multilevel schedule (smoothing sweeps, valence and quality
//! flips): against the same run without it (`polish_sweeps: 0`, the mesh the polish starts
//! from), on every paper case and on the uniform cases of `kmg bench --peers`. Quality is
//! computed here from the inradius and circumradius, not with the library's function.

use kmg_core::{Mesh, Scene, SizeFunction, examples, generate};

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

/// `2 r_in / r_out` from the side lengths and the area (Heron's formula, not the
/// library's product formula).
fn quality(mesh: &Mesh, t: [u32; 3]) -> f64 {
    let [a, b, c] = t.map(|v| mesh.points[v as usize]);
    let (la, lb, lc) = ((b - c).length(), (c - a).length(), (a - b).length());
    let s = 0.5 * (la + lb + lc);
    let area = (s * (s - la) * (s - lb) * (s - lc)).max(0.0).sqrt();
    if area == 0.0 {
        return 0.0;
    }
    let r_in = area / s;
    let r_out = la * lb * lc / (4.0 * area);
    2.0 * r_in / r_out
}

fn worst_and_mean(mesh: &Mesh) -> (f64, f64) {
    let q: Vec<f64> = mesh.triangles.iter().map(|&t| quality(mesh, t)).collect();
    (
        q.iter().copied().fold(1.0, f64::min),
        q.iter().sum::<f64>() / q.len() as f64,
    )
}

/// The scene's mesh with the polish and without it.
fn with_and_without(scene: &Scene) -> (Mesh, Mesh) {
    let polished = generate(scene.clone()).unwrap_or_else(|e| panic!("{e}"));
    assert!(polished.converged);
    assert!(polished.stats.polish_sweeps > 0, "no polish");
    assert!(!polished.stats.polish_undone, "the polish was undone");
    let mut bare = scene.clone();
    bare.params.polish_sweeps = 0;
    let bare = generate(bare).unwrap();
    (polished.mesh, bare.mesh)
}

/// Every paper case, two seeds: the polished mesh is valid, its worst triangle is no worse
/// and its mean quality higher than the mesh it started from, its boundary nodes lie on the
/// boundary, its fixed points did not move, and every named boundary part keeps its edges.
#[test]
fn the_polish_never_lowers_the_worst_quality_and_keeps_the_boundary() {
    for name in PAPER_CASES {
        for seed in 0..2 {
            let mut scene = examples::scene(name).unwrap();
            scene.params.seed = seed;
            let (m, bare) = with_and_without(&scene);
            let g = &*scene.geometry;
            m.validate_on(g, &scene.fixed, false)
                .unwrap_or_else(|e| panic!("{name}/{seed}: {e}"));
            let ((q, mean), (q0, mean0)) = (worst_and_mean(&m), worst_and_mean(&bare));
            assert!(q >= q0, "{name}/{seed}: worst {q} < {q0} before the polish");
            assert!(mean > mean0, "{name}/{seed}: mean {mean} <= {mean0}");
            // Boundary nodes on the boundary (within geps = 0.001 h0).
            let geps = 1e-3 * scene.h0;
            for &b in &m.boundary_nodes {
                let d = g.distance(m.points[b as usize]);
                assert!(
                    d.abs() <= geps,
                    "{name}/{seed}: boundary node {b} at d = {d}"
                );
            }
            // Fixed points first, unmoved, bit for bit.
            assert_eq!(
                &m.points[..scene.fixed.len()],
                &scene.fixed[..],
                "{name}/{seed}"
            );
            // The named parts: the same names, each with edges, as before the polish.
            assert_eq!(m.tag_names, bare.tag_names, "{name}/{seed}");
            for tag in 0..m.tag_names.len() as u32 {
                let count = |mesh: &Mesh| mesh.boundary_tags.iter().filter(|&&x| x == tag).count();
                assert_eq!(
                    count(&m) > 0,
                    count(&bare) > 0,
                    "{name}/{seed}: part {}",
                    m.tag_names[tag as usize]
                );
            }
        }
    }
}

/// The holes' named parts after the polish: every edge tagged `holeK` lies on that circle
/// (radius 0.25 about its centre), every edge tagged `outer.SIDE` on that side of the square.
#[test]
fn the_holes_edges_keep_their_parts() {
    let scene = examples::scene("holes")
        .unwrap()
        .with_h0(0.0556)
        .with_size(SizeFunction::Uniform);
    let m = generate(scene.clone()).unwrap().mesh;
    let centres = [(-0.5, -0.5), (0.5, -0.5), (0.5, 0.5), (-0.5, 0.5)];
    for (e, &tag) in m.boundary_edges.iter().zip(&m.boundary_tags) {
        let mid = (m.points[e[0] as usize] + m.points[e[1] as usize]) * 0.5;
        let name = &m.tag_names[tag as usize];
        if let Some(k) = name.strip_prefix("hole") {
            let (cx, cy) = centres[k.parse::<usize>().unwrap() - 1];
            let r = ((mid.x - cx).powi(2) + (mid.y - cy).powi(2)).sqrt();
            assert!((r - 0.25).abs() < 0.01, "{name}: edge midpoint at r = {r}");
        } else {
            let off = match name.as_str() {
                "outer.bottom" => mid.y + 1.0,
                "outer.top" => mid.y - 1.0,
                "outer.left" => mid.x + 1.0,
                "outer.right" => mid.x - 1.0,
                other => panic!("unexpected part {other}"),
            };
            assert!(off.abs() < 1e-9, "{name}: edge midpoint {mid}");
        }
    }
}

/// The uniform cases of `kmg bench --peers` at the bench's h0 (disc N ≈ 2 200, square with
/// four holes N ≈ 1 200): q_min >= 0.80 (a boundary node with two right-angled triangles was
/// the worst before the valence flips) and the mean quality above Gmsh's Frontal-Delaunay
/// on the same case (0.9947 and 0.9751, from the bench), for two seeds; the same bits with
/// `parallel` on.
/// An example at `h0` with the uniform size and `seed`: the scene and its validated mesh.
fn uniform_mesh(name: &str, h0: f64, seed: u64) -> (kmg_core::Scene, kmg_core::MeshResult) {
    let mut scene = examples::scene(name)
        .unwrap()
        .with_h0(h0)
        .with_size(SizeFunction::Uniform);
    scene.params.seed = seed;
    let r = generate(scene.clone()).unwrap();
    r.mesh
        .validate_on(&*scene.geometry, &scene.fixed, false)
        .unwrap();
    (scene, r)
}

#[test]
fn small_uniform_meshes_reach_the_quality_floors() {
    for (name, h0, q_floor, mean_floor) in
        [("disc", 0.0407, 0.80, 0.995), ("holes", 0.0556, 0.80, 0.98)]
    {
        for seed in 0..2 {
            let (scene, r) = uniform_mesh(name, h0, seed);
            let (q, mean) = worst_and_mean(&r.mesh);
            assert!(q >= q_floor, "{name}/{seed}: q_min {q}");
            assert!(mean >= mean_floor, "{name}/{seed}: q_mean {mean}");
            let mut par = scene.clone();
            par.params.parallelism = kmg_core::Parallelism::Rayon;
            assert_eq!(
                generate(par).unwrap().mesh,
                r.mesh,
                "{name}/{seed}: parallel"
            );
        }
    }
}

/// The square with four holes of `kmg bench --peers` at N ≈ 19 000, uniform: q_min >= 0.80
/// and the mean quality at least Gmsh's Frontal-Delaunay's on it (0.9951, from the bench),
/// for two seeds (the over-relaxed moves and the strip along the walls as right-angled pairs,
/// `WORST_KEPT` in the polish, take it from 0.9933).
#[test]
fn the_uniform_holes_at_20k_reach_gmsh_mean_quality() {
    for seed in 0..2 {
        let (_, r) = uniform_mesh("holes", 0.01362, seed);
        let (q, mean) = worst_and_mean(&r.mesh);
        assert!(q >= 0.80, "{seed}: q_min {q}");
        assert!(mean >= 0.9951, "{seed}: q_mean {mean}");
    }
}

/// The polish stops by its rule before `polish_sweeps` where the gains die out, and its
/// reported move is on Step 4's scale (a fraction of the local edge length, not of h0: the
/// graded L-shape's coarse edges are 6 h0 long).
#[test]
fn the_polish_stops_early_and_reports_moves_on_the_local_scale() {
    let scene = examples::scene("lshape").unwrap().with_h0(0.05 / 8.0);
    let mut m = kmg_core::Mesher::new(scene.clone()).unwrap();
    let mut tolp: Vec<f64> = Vec::new();
    loop {
        let e = m.step().unwrap();
        if e.is_final() {
            break;
        }
        if m.stage().starts_with("quality polish") {
            tolp.push(m.last_tolp());
        }
    }
    assert!(!tolp.is_empty());
    assert!(
        m.stats().polish_sweeps < scene.params.polish_sweeps,
        "{} sweeps",
        m.stats().polish_sweeps
    );
    assert!(tolp.iter().all(|&t| t < 1.0), "{tolp:?}");
}
