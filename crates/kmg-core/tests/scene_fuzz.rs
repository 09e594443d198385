//! Fuzz-style, seeded: thousands of random and mutated scene texts and expressions each end in
//! a mesh (valid) or a typed error, never a panic or a hang.

use std::path::Path;

use kmg_core::domain_box;
use kmg_core::expr::{ExprKind, Expression};
use kmg_core::scene_file::{self, SceneFile};
use kmg_core::{BBox, DVec2, Mesher, Shape};
use rand_core::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;

struct R(Pcg64Mcg);

impl R {
    fn new(seed: u64) -> Self {
        R(Pcg64Mcg::seed_from_u64(seed))
    }
    fn u(&mut self, n: usize) -> usize {
        (self.0.next_u64() % n as u64) as usize
    }
    fn f(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * ((self.0.next_u64() >> 11) as f64 / (1u64 << 53) as f64)
    }
    fn chance(&mut self, p: f64) -> bool {
        self.f(0.0, 1.0) < p
    }
    fn pick<'a>(&mut self, xs: &[&'a str]) -> &'a str {
        xs[self.u(xs.len())]
    }
}

fn num(r: &mut R) -> String {
    match r.u(60) {
        0 => r
            .pick(&["0", "-1", "1e9", "1e-12", "NaN", "inf", "-inf", "-0.0"])
            .to_owned(),
        1..=3 => format!("{}", r.u(3)),
        _ => format!("{:.3}", r.f(-1.5, 1.5)),
    }
}

fn pos(r: &mut R) -> String {
    format!("{:.3}", r.f(0.05, 1.2))
}

fn point(r: &mut R) -> String {
    format!("({}, {})", num(r), num(r))
}

fn expression(r: &mut R, depth: usize, kind: ExprKind) -> String {
    let k = if depth == 0 { r.u(3) } else { r.u(11) };
    let sub = |r: &mut R| expression(r, depth - 1, kind);
    match k {
        0 => format!("{:.2}", r.f(-2.0, 2.0))
            .trim_start_matches('-')
            .to_owned(),
        1 => "x".to_owned(),
        2 => "y".to_owned(),
        3 => {
            let op = r.pick(&["+", "-", "*", "/", "^"]);
            format!("{} {op} {}", sub(r), sub(r))
        }
        4 => format!("({})", sub(r)),
        5 => {
            let f = r.pick(&[
                "sqrt", "abs", "exp", "ln", "sin", "cos", "tan", "atan", "tanh", "log10",
            ]);
            format!("{f}({})", sub(r))
        }
        6 => {
            let f = r.pick(&[
                "min",
                "max",
                "atan2",
                "pow",
                "hypot",
                "ddiff",
                "dunion",
                "dintersect",
            ]);
            format!("{f}({}, {})", sub(r), sub(r))
        }
        7 => format!("-({})", sub(r)),
        8 => {
            if r.chance(0.5) {
                format!("dcircle(x, y, {}, {}, {})", sub(r), sub(r), sub(r))
            } else {
                format!("drectangle(x, y, -1, 1, {}, {})", sub(r), sub(r))
            }
        }
        9 => match kind {
            ExprKind::Size if r.chance(0.5) => "abs(d)".to_owned(),
            ExprKind::Size => format!("d({}, {})", sub(r), sub(r)),
            ExprKind::Distance => "sqrt(x^2 + y^2) - 1".to_owned(),
        },
        _ => format!("max({}, {}, {})", sub(r), sub(r), sub(r)),
    }
}

/// Replaces, deletes, inserts or duplicates a few characters.
fn mutate(r: &mut R, text: &str, snippets: &[&str]) -> String {
    let mut s: Vec<char> = text.chars().collect();
    for _ in 0..1 + r.u(3) {
        if s.is_empty() {
            break;
        }
        let i = r.u(s.len());
        match r.u(5) {
            0 => {
                let n = (1 + r.u(8)).min(s.len() - i);
                s.drain(i..i + n);
            }
            1 => {
                let c = r.pick(&[
                    "(", ")", "[", "]", ",", ":", "-", ".", "0", "9", "e", "\"", "x", " ",
                ]);
                s.insert(i, c.chars().next().unwrap_or(' '));
            }
            2 => {
                let sn = r.pick(snippets);
                for (k, c) in sn.chars().enumerate() {
                    s.insert(i + k, c);
                }
            }
            3 => {
                let n = (1 + r.u(12)).min(s.len() - i);
                let part: Vec<char> = s[i..i + n].to_vec();
                for (k, c) in part.into_iter().enumerate() {
                    s.insert(i + n + k, c);
                }
            }
            _ => {
                let c = r.pick(&["0", "1", "-", "(", ")", "a", "/", "^", "*"]);
                s[i] = c.chars().next().unwrap_or('0');
            }
        }
    }
    s.into_iter().collect()
}

fn shape(r: &mut R, depth: usize) -> String {
    let k = if depth == 0 { r.u(6) } else { r.u(13) };
    let sub = |r: &mut R| shape(r, depth - 1);
    match k {
        0 => format!("Circle(center: {}, radius: {})", point(r), pos(r)),
        1 => {
            let (x, y) = (r.f(-1.5, 0.5), r.f(-1.5, 0.5));
            format!(
                "Rectangle(min: ({x:.3}, {y:.3}), max: ({:.3}, {:.3}))",
                x + r.f(-0.2, 2.0),
                y + r.f(-0.2, 2.0)
            )
        }
        2 => format!(
            "Ellipse(center: {}, radii: ({}, {}))",
            point(r),
            pos(r),
            pos(r)
        ),
        3 => {
            let n = 2 + r.u(6);
            let pts: Vec<String> = (0..n)
                .map(|i| {
                    let a = i as f64 / n as f64 * std::f64::consts::TAU + r.f(-0.5, 0.5);
                    let rad = r.f(0.3, 1.3);
                    format!("({:.3}, {:.3})", rad * a.cos(), rad * a.sin())
                })
                .collect();
            format!("Polygon(vertices: [{}])", pts.join(", "))
        }
        4 => format!("HalfPlane(point: {}, normal: {})", point(r), point(r)),
        5 => format!("Expr({:?})", expression(r, 3, ExprKind::Distance)),
        6 | 7 => {
            let n = r.u(4);
            let c: Vec<String> = (0..n).map(|_| sub(r)).collect();
            let op = if k == 6 { "Union" } else { "Intersection" };
            format!("{op}([{}])", c.join(", "))
        }
        8 => format!("Difference({}, {})", sub(r), sub(r)),
        9 => format!("Translate(offset: {}, shape: {})", point(r), sub(r)),
        10 => format!("Rotate(angle: {}, shape: {})", num(r), sub(r)),
        11 => {
            let f = if r.chance(0.9) { pos(r) } else { num(r) };
            format!("Scale(factor: {f}, shape: {})", sub(r))
        }
        _ => format!("Named(name: \"n{}\", shape: {})", r.u(5), sub(r)),
    }
}

/// The box of the domain of a geometry text ([`domain_box::domain_box`]: exact from the tree
/// where it knows, else searched), if it parses and is bounded.
fn honest_box(geometry: &str) -> Option<BBox> {
    let shape: Shape = ron::from_str(geometry).ok()?;
    shape.check().ok()?;
    domain_box::domain_box(&shape, BBox::new([-1.5, -1.5], [1.5, 1.5])).ok()
}

fn scene_text(r: &mut R) -> String {
    let size = match r.u(5) {
        0 => "Uniform".to_owned(),
        1 => format!("Geometric(alpha: {})", pos(r)),
        2 => format!("Radial(a: {}, b: {})", pos(r), num(r)),
        3 => format!("Expr({:?})", expression(r, 3, ExprKind::Size)),
        _ => format!(
            "Expr({:?})",
            format!("0.2 + abs(d) + {}", expression(r, 2, ExprKind::Size))
        ),
    };
    let geometry = shape(r, 3);
    // An honest box (one that holds the domain: a box that cuts it is refused) where the
    // domain has one; now and then a random one, mostly refused.
    let bbox = match honest_box(&geometry) {
        Some(b) if r.chance(0.9) => format!(
            "(min: ({:?}, {:?}), max: ({:?}, {:?}))",
            b.min[0], b.min[1], b.max[0], b.max[1]
        ),
        _ if r.chance(0.5) => "(min: (-1.5, -1.5), max: (1.5, 1.5))".to_owned(),
        _ => format!("(min: {}, max: {})", point(r), point(r)),
    };
    let fixed = if r.chance(0.3) {
        format!("fixed: [{}],", point(r))
    } else {
        String::new()
    };
    format!(
        "(geometry: {geometry}, size: {size}, h0: {}, bbox: {bbox}, {fixed} params: (seed: {}, iter_max: {}))",
        if r.chance(0.9) { pos(r) } else { num(r) },
        r.u(100),
        r.u(80)
    )
}

#[derive(Default, Debug)]
struct Tally {
    parse_errors: usize,
    scene_errors: usize,
    mesh_errors: usize,
    meshes: usize,
    /// Meshes that fail `validate()` (a mesher issue, printed).
    invalid: usize,
}

/// Parses; on success meshes cheaply (a coarse grid, few iterations); every mesh is valid.
fn run_scene(text: &str, tally: &mut Tally) {
    let mut file: SceneFile = match scene_file::parse(text) {
        Ok(f) => f,
        Err(e) => {
            assert!(!e.to_string().is_empty());
            tally.parse_errors += 1;
            return;
        }
    };
    let s = file.bbox.size();
    file.h0 = file.h0.max((s.x * s.y / 300.0).sqrt());
    file.params.iter_max = file.params.iter_max.min(60);
    let scene = match file.to_scene() {
        Ok(s) => s,
        Err(_) => {
            tally.scene_errors += 1;
            return;
        }
    };
    match Mesher::new(scene).and_then(|mut m| m.run()) {
        Ok(r) => {
            // A mesh that fails its invariants is a mesher defect: counted, printed, and the
            // tests below assert there is none.
            if let Err(e) = r.mesh.validate() {
                eprintln!(
                    "MESHER FINDING: {e} (converged {}, iterations {}) from\n{text}\n(h0 {})",
                    r.converged, r.stats.iterations, file.h0
                );
                tally.invalid += 1;
            }
            tally.meshes += 1;
        }
        Err(_) => tally.mesh_errors += 1,
    }
}

#[test]
fn random_scene_texts_end_in_a_mesh_or_an_error() {
    let mut r = R::new(0x5ce4e);
    let mut tally = Tally::default();
    for _ in 0..1200 {
        let text = scene_text(&mut r);
        let text = if r.chance(0.3) {
            mutate(
                &mut r,
                &text,
                &["radius: -1", "Circel", ")", "(", "\"sqr(x)\"", "NaN"],
            )
        } else {
            text
        };
        run_scene(&text, &mut tally);
    }
    eprintln!("{tally:?}");
    assert_eq!(tally.invalid, 0, "meshes that fail validate(): {tally:?}");
    // The generator reaches every outcome.
    assert!(tally.parse_errors > 100, "{tally:?}");
    assert!(tally.meshes > 50, "{tally:?}");
    assert!(tally.mesh_errors + tally.scene_errors > 20, "{tally:?}");
}

#[test]
fn mutated_asset_files_end_in_a_mesh_or_an_error() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/scenes");
    let mut texts = Vec::new();
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "ron") {
            texts.push(std::fs::read_to_string(p).unwrap());
        }
    }
    texts.sort();
    let snippets = [
        "radius: -1, ",
        "Circel",
        "]",
        ")",
        "(",
        "Expr(\"sqr(x)\")",
        "Expr(\"0/0\")",
        "1e308",
        "-",
        "h0: 0,",
        "Union([]), ",
        "Polygon(vertices: [(0, 0), (1, 1), (1, 0), (0, 1)])",
    ];
    let mut r = R::new(0xa55e7);
    let mut tally = Tally::default();
    for _ in 0..2000 {
        let text = &texts[r.u(texts.len())];
        let m = mutate(&mut r, text, &snippets);
        run_scene(&m, &mut tally);
    }
    eprintln!("{tally:?}");
    assert_eq!(tally.invalid, 0, "meshes that fail validate(): {tally:?}");
    assert!(tally.parse_errors > 200, "{tally:?}");
    assert!(tally.meshes > 200, "{tally:?}");
}

#[test]
fn boxes_that_cut_the_domain_are_refused() {
    // Honest boxes of random bounded geometries, shrunk on one side past the domain: every one
    // refused, naming the bbox; the honest box itself passes.
    let mut r = R::new(0xb0c5);
    let (mut refused, mut tried) = (0, 0);
    for _ in 0..5000 {
        if tried == 150 {
            break;
        }
        let geometry = shape(&mut r, 2);
        let Some(b) = honest_box(&geometry) else {
            continue;
        };
        let text = |b: BBox| {
            format!(
                "(geometry: {geometry}, h0: 10, bbox: (min: ({:?}, {:?}), max: ({:?}, {:?})))",
                b.min[0], b.min[1], b.max[0], b.max[1]
            )
        };
        let Ok(file) = scene_file::parse(&text(b)) else {
            // Refused for another reason (h0 against an expression, …).
            continue;
        };
        tried += 1;
        // Cut at the middle of the domain's own box (tightened from the honest one).
        let inner = kmg_core::domain_box::shape_bbox(&file.geometry).unwrap_or(b);
        let mut cut = b;
        let side = r.u(4);
        let mid = [
            0.5 * (inner.min[0] + inner.max[0]),
            0.5 * (inner.min[1] + inner.max[1]),
        ];
        match side {
            0 => cut.min[0] = mid[0],
            1 => cut.max[0] = mid[0],
            2 => cut.min[1] = mid[1],
            _ => cut.max[1] = mid[1],
        }
        // A line through the box's middle need not cross the domain (a ring, two far
        // pieces): only a cut whose side has d < 0 somewhere must be refused.
        let crosses = (0..=256).any(|i| {
            let t = f64::from(i) / 256.0;
            let p = match side {
                0 | 1 => DVec2::new(mid[0], cut.min[1] + t * (cut.max[1] - cut.min[1])),
                _ => DVec2::new(cut.min[0] + t * (cut.max[0] - cut.min[0]), mid[1]),
            };
            kmg_core::Distance::distance(&file.geometry, p) < -1e-6 * b.diameter()
        });
        if !crosses {
            continue;
        }
        let e = scene_file::parse(&text(cut)).unwrap_err().to_string();
        assert!(e.contains("bbox") && e.contains("cuts the domain"), "{e}");
        refused += 1;
    }
    assert!(refused > 50, "{refused} of {tried}");
}

#[test]
fn random_expressions_compile_or_fail_with_a_column() {
    let mut r = R::new(0xe4b7);
    let disc = kmg_core::Shape::circle([0.0, 0.0], 1.0);
    let pts: Vec<DVec2> = (0..70)
        .map(|i| DVec2::new((i as f64 * 0.7).sin() * 1.3, (i as f64 * 1.3).cos() * 1.3))
        .collect();
    let (mut ok, mut bad) = (0, 0);
    for i in 0..3000 {
        let kind = if i % 2 == 0 {
            ExprKind::Distance
        } else {
            ExprKind::Size
        };
        let mut text = expression(&mut r, 4, kind);
        if r.chance(0.4) {
            text = mutate(&mut r, &text, &["sqr(", ",", "z", "^-", "()", "%", "1e999"]);
        }
        match Expression::new(&text, kind) {
            Ok(e) => {
                ok += 1;
                // The batch and the single-point evaluations agree bit for bit.
                let mut out = Vec::new();
                e.eval_many(&pts, &mut out, Some(&disc));
                for (p, v) in pts.iter().zip(&out) {
                    let w = e.eval(*p, Some(&disc));
                    assert!(
                        v.to_bits() == w.to_bits() || (v.is_nan() && w.is_nan()),
                        "{text} at {p:?}: {v} vs {w}"
                    );
                }
            }
            Err(e) => {
                bad += 1;
                assert!(
                    e.column >= 1 && e.column <= text.chars().count().max(1),
                    "{text:?}: {e}"
                );
            }
        }
    }
    assert!(ok > 1000 && bad > 300, "ok {ok}, bad {bad}");
}

/// Found by `random_scene_texts_end_in_a_mesh_or_an_error`: the mesher (main at cf4fcee)
/// returns a converged mesh with a negative-area triangle for this scene (h0 is large for the
/// domain, so the mesh has a handful of nodes). Fixed: the final projection is checked and
/// the nodes retriangulated when it inverts a triangle.
#[test]
fn frozen_mesher_finding() {
    let text = "(geometry: Union([Scale(factor: 1.396, shape: Rotate(angle: 0.093, shape: \
        Rectangle(min: (-1.094, 0.348), max: (0.573, 1.166)))), Rectangle(min: (-0.736, -0.051), \
        max: (0.477, 0.682))]), size: Radial(a: 0.264, b: 1.220), h0: 0.773, \
        bbox: (min: (-2, -2), max: (2, 2)), params: (seed: 3, iter_max: 50))";
    // The finding's box, (-1.5, -1.5)–(1.5, 1.5), cuts the scaled rectangle (a scene file
    // refuses it now); the mesher itself still takes it, as the finding had it.
    let mut scene = scene_file::parse(text).unwrap().to_scene().unwrap();
    scene.bbox = BBox::new([-1.5, -1.5], [1.5, 1.5]);
    if let Ok(r) = Mesher::new(scene).and_then(|mut m| m.run()) {
        r.mesh.validate().unwrap();
    }
}
