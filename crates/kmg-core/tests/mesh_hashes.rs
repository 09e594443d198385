//! Pins the meshes of the paper's cases, bit for bit: a hash of every node position's bits,
//! every triangle and the run's counters, for a few seeds. The expected values were recorded
//! on the single-file mesher before it was split into stage modules (`mesher/`), so
//! this test proves the split changed nothing. A deliberate change of the algorithm's output
//! must update them (and say so in its commit).

use kmg_core::{DVec2, Mesh, Mesher, RunStats, Scene, Schedule, examples};

/// FNV-1a, 64 bit, over a stream of u64 words.
struct Fnv(u64);

impl Fnv {
    fn new() -> Self {
        Self(0xcbf2_9ce4_8422_2325)
    }
    fn word(&mut self, w: u64) {
        for b in w.to_le_bytes() {
            self.0 ^= u64::from(b);
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
}

fn mesh_hash(mesh: &Mesh, stats: &RunStats) -> u64 {
    let mut h = Fnv::new();
    h.word(mesh.points.len() as u64);
    for p in &mesh.points {
        h.word(p.x.to_bits());
        h.word(p.y.to_bits());
    }
    h.word(mesh.triangles.len() as u64);
    for t in &mesh.triangles {
        for &v in t {
            h.word(u64::from(v));
        }
    }
    for c in [
        stats.iterations,
        stats.retriangulations,
        stats.rebuilds,
        stats.flips,
        stats.coarse_iterations,
        stats.splits,
        stats.quality_fixes,
        stats.repaired,
    ] {
        h.word(c as u64);
    }
    h.0
}

/// The mesh of `scene`, validated, and its hash.
fn run(label: &str, mut scene: Scene) -> u64 {
    // The hashes pin the paper's schedule (the default is the multilevel one).
    scene.params.schedule = Schedule::Paper;
    let mut m = Mesher::new(scene.clone()).unwrap_or_else(|e| panic!("{label}: {e}"));
    let r = m.run().unwrap_or_else(|e| panic!("{label}: {e}"));
    r.mesh
        .validate_on(&*scene.geometry, &scene.fixed, false)
        .unwrap_or_else(|e| panic!("{label}: {e}"));
    mesh_hash(&r.mesh, &r.stats)
}

/// Compares every case, then reports all mismatches at once (with the new values, to paste
/// after a deliberate change).
fn compare(cases: Vec<(String, u64)>, expected: &[(&str, u64)]) {
    let mut bad = Vec::new();
    if cases.len() != expected.len() {
        let all: Vec<String> = cases
            .iter()
            .map(|(l, h)| format!("(\"{l}\", 0x{h:016x}),"))
            .collect();
        panic!("case count differs; the cases are:\n{}", all.join("\n"));
    }
    for ((label, got), (want_label, want)) in cases.iter().zip(expected) {
        assert_eq!(label, want_label, "case order");
        if got != want {
            bad.push(format!("(\"{label}\", 0x{got:016x}),"));
        }
    }
    assert!(bad.is_empty(), "changed meshes:\n{}", bad.join("\n"));
}

/// The paper's cases at their default h0 (the graded L-shape at h0 = 0.025 too), seeds 0–2.
#[test]
fn paper_cases_are_unchanged() {
    let mut cases = Vec::new();
    for name in [
        "disc",
        "disc-graded",
        "lshape",
        "polygon",
        "hook",
        "holes",
        "cavity",
        "two-circles",
    ] {
        for seed in 0..3 {
            let mut s = examples::scene(name).unwrap();
            s.params.seed = seed;
            cases.push((format!("{name}/{seed}"), run(name, s)));
        }
    }
    for seed in 0..2 {
        let mut s = examples::scene("lshape").unwrap().with_h0(0.025);
        s.params.seed = seed;
        cases.push((format!("lshape-h0.025/{seed}"), run("lshape/2", s)));
    }
    compare(cases, EXPECTED_PAPER);
}

/// The options off the default path: the multilevel start, threads, the paper's stopping
/// rule, the original quality fix and the rebuild-every-time schedule.
#[test]
fn option_paths_are_unchanged() {
    let mut cases = Vec::new();
    type Variant = (&'static str, fn(&mut Scene));
    let variants: [Variant; 6] = [
        ("coarse1", |s| s.params.coarse_levels = 1),
        ("coarse2", |s| s.params.coarse_levels = 2),
        ("parallel", |s| {
            s.params.parallelism = kmg_core::Parallelism::Rayon
        }),
        ("absolute-stop", |s| s.params.relative_stop = false),
        ("original-fix", |s| {
            s.params.quality_fix = kmg_core::QualityFix::Original;
        }),
        ("rebuild-always", |s| {
            s.params.rebuild_every = 1;
            s.params.force = kmg_core::ForceLaw::PerssonStrang;
        }),
    ];
    for (label, f) in variants {
        for name in ["lshape", "holes"] {
            let mut s = examples::scene(name).unwrap();
            f(&mut s);
            cases.push((format!("{name}/{label}"), run(label, s)));
        }
    }
    compare(cases, EXPECTED_OPTIONS);
}

/// Live edits between steps: fixed points moved, added and removed, α and q_min changed.
#[test]
fn live_edits_are_unchanged() {
    let mut scene = examples::scene("hook").unwrap();
    scene.params.schedule = Schedule::Paper;
    let mut m = Mesher::new(scene.clone()).unwrap();
    for _ in 0..30 {
        m.step().unwrap();
    }
    m.move_fixed_point(2, DVec2::new(-0.97, 0.0)).unwrap();
    for _ in 0..10 {
        m.step().unwrap();
    }
    // A point of the domain: the midpoint of a current triangle's corner and centroid.
    let t = m.triangles()[m.triangles().len() / 2];
    let c = t.map(|v| m.points()[v as usize]);
    let at = (c[0] * 2.0 + c[1] + c[2]) / 4.0;
    let added = m.add_fixed_point(at).unwrap();
    for _ in 0..10 {
        m.step().unwrap();
    }
    m.set_alpha(0.25).unwrap();
    for _ in 0..20 {
        m.step().unwrap();
    }
    m.remove_fixed_point(added).unwrap();
    m.set_q_min(0.6).unwrap();
    let r = m.run().unwrap();
    let s = m.scene();
    r.mesh.validate_on(&*s.geometry, &s.fixed, false).unwrap();
    let cases = vec![("hook/edits".to_string(), mesh_hash(&r.mesh, &r.stats))];
    compare(cases, EXPECTED_EDITS);
}

const EXPECTED_PAPER: &[(&str, u64)] = &[
    ("disc/0", 0x86a1d3aba7eea669),
    ("disc/1", 0x86a1d3aba7eea669),
    ("disc/2", 0x86a1d3aba7eea669),
    ("disc-graded/0", 0xc4c4ad6ef5cf64fb),
    ("disc-graded/1", 0xd14f4307d69d5043),
    ("disc-graded/2", 0xf13a0ce0994fbb23),
    ("lshape/0", 0xd96ccf9511ec5ac3),
    ("lshape/1", 0x67f65341326896a3),
    ("lshape/2", 0xc156a4fc4d53cbf7),
    ("polygon/0", 0x75d7151711283abb),
    ("polygon/1", 0x3fe5353ce341b480),
    ("polygon/2", 0xec94d560edfa654f),
    ("hook/0", 0xdc8adb9326a4cff0),
    ("hook/1", 0xd1f54f40b057c706),
    ("hook/2", 0x0fac9a59083cbe5a),
    ("holes/0", 0x6c3cf5c5249fc656),
    ("holes/1", 0x69ec52feb488d5e3),
    ("holes/2", 0x48b11f52324d91dc),
    ("cavity/0", 0x6e9a8fef559943ce),
    ("cavity/1", 0x75f95f203ff28cc3),
    ("cavity/2", 0x5e0af4ff31c014e5),
    ("two-circles/0", 0xd2abb4017aba72f3),
    ("two-circles/1", 0x6224d366df830e18),
    ("two-circles/2", 0xe3e6d8be4638905d),
    ("lshape-h0.025/0", 0x5bf078753508486a),
    ("lshape-h0.025/1", 0x60072a1bf2d974ee),
];
const EXPECTED_OPTIONS: &[(&str, u64)] = &[
    ("lshape/coarse1", 0x6b134070c9257f3f),
    ("holes/coarse1", 0x5e4d0ffdab946421),
    ("lshape/coarse2", 0x2bcd0b0cc0a7df11),
    ("holes/coarse2", 0x74d99b9c4102a4a3),
    ("lshape/parallel", 0xd96ccf9511ec5ac3),
    ("holes/parallel", 0x6c3cf5c5249fc656),
    ("lshape/absolute-stop", 0xb99c76c4d158e6a9),
    ("holes/absolute-stop", 0xbb0f5180456d0c21),
    ("lshape/original-fix", 0xd96ccf9511ec5ac3),
    ("holes/original-fix", 0xadb076c750877266),
    ("lshape/rebuild-always", 0x336067e2ffc30020),
    ("holes/rebuild-always", 0xef824fa76347ee89),
];
const EXPECTED_EDITS: &[(&str, u64)] = &[("hook/edits", 0x7035c535e530d536)];
