//! Fuzz-style, seeded and time-capped, as `io_fuzz.rs` does for the mesh readers: the
//! outline importers (`import::svg::read`, `import::dxf::read`, through the public API)
//! get mutated copies of the sample drawings in `assets/drawings` and of a few small files
//! (bytes flipped, ranges cut or repeated, hostile numbers and tokens put in place of values
//! and group codes, truncation) and must answer a drawing or an error — never a panic or a
//! hang. Every refusal says where: a DXF error names the line (and an outline error the
//! entity), an SVG outline error the path. A drawing it answers must give a shape and a box
//! without a panic.
//!
//! `KMG_FUZZ_CASES` sets the cases per format (default 300) and `KMG_FUZZ_SECONDS` the time
//! cap per format (default 3 s); `KMG_FUZZ_SEED` the seed (default 13).

use std::path::Path;
use std::sync::mpsc;
use std::time::{Duration, Instant};

use kmg_core::import::{self, ImportError, ImportOptions};
use rand_core::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;

struct R(Pcg64Mcg);

impl R {
    fn u(&mut self, n: usize) -> usize {
        (self.0.next_u64() % n.max(1) as u64) as usize
    }
}

fn env(name: &str, default: u64) -> u64 {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

/// Values and tokens that break readers that trust them.
const HOSTILE: &[&str] = &[
    "4611686018427387904",
    "18446744073709551615",
    "4294967295",
    "-1",
    "0",
    "1e308",
    "-1e308",
    "1e-320",
    "nan",
    "inf",
    "-inf",
    "99999999",
    "360",
    "-720",
    "1e9",
    "42",
    "70",
    "90",
    "10",
    "SECTION",
    "ENDSEC",
    "ENTITIES",
    "EOF",
    "LWPOLYLINE",
    "POLYLINE",
    "VERTEX",
    "SEQEND",
    "ARC",
    "CIRCLE",
    "LINE",
    "$INSUNITS",
    "<path d=\"M 0 0 L 1e308 0 L 0 1e308 Z\"/>",
    "<g transform=\"scale(1e308)\">",
    "</g>",
    "<svg>",
    "</svg>",
    "M",
    "Z",
    "A 1e308 1 0 1 1 0 0",
    "Q 0 0 0 0",
    "C 1 1 1 1 1 1",
    "matrix(0 0 0 0 0 0)",
    "rotate(nan)",
    "viewBox=\"0 0 0 0\"",
    "width=\"0\"",
    "\"",
    "<",
    ">",
    "&",
    "\n",
];

fn mutate(r: &mut R, data: &[u8]) -> Vec<u8> {
    let mut d = data.to_vec();
    let rounds = 1 + r.u(3);
    for _ in 0..rounds {
        if d.is_empty() {
            d.extend_from_slice(HOSTILE[r.u(HOSTILE.len())].as_bytes());
            continue;
        }
        let at = r.u(d.len());
        match r.u(7) {
            0 => d[at] = r.u(256) as u8,
            1 => {
                let end = (at + 1 + r.u(64)).min(d.len());
                d.drain(at..end);
            }
            2 => {
                let end = (at + 1 + r.u(256)).min(d.len());
                let piece = d[at..end].to_vec();
                let times = 1 + r.u(20);
                for _ in 0..times {
                    d.splice(at..at, piece.iter().copied());
                }
            }
            3 => d.truncate(at),
            _ => {
                // A hostile token in place of the token (a DXF line, an SVG word) at `at`.
                let is_sep = |c: u8| c.is_ascii_whitespace() || b",\"<>=()".contains(&c);
                let mut s = at;
                while s > 0 && !is_sep(d[s - 1]) {
                    s -= 1;
                }
                let mut e = at;
                while e < d.len() && !is_sep(d[e]) {
                    e += 1;
                }
                let tok = HOSTILE[r.u(HOSTILE.len())].as_bytes().to_vec();
                d.splice(s..e, tok);
            }
        }
    }
    d
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Kind {
    Svg,
    Dxf,
}

fn read(kind: Kind, text: &str) -> Result<kmg_core::drawing::Drawing, ImportError> {
    let opts = ImportOptions::default();
    match kind {
        Kind::Svg => import::svg::read(text, &opts),
        Kind::Dxf => import::dxf::read(text, &opts),
    }
}

/// What is wrong with the answer to one file, if anything: an error that does not say where,
/// or a drawing whose shape or box cannot be built.
fn judge(kind: Kind, answer: &Result<kmg_core::drawing::Drawing, ImportError>) -> Option<String> {
    match answer {
        Ok(d) => {
            let shape = d
                .to_shape()
                .map_err(|e| format!("drawing without a shape: {e}"));
            let bbox = d.bbox().map_err(|e| format!("drawing without a box: {e}"));
            shape.err().or(bbox.err())
        }
        Err(e) => {
            let says_line = |s: &str| {
                s.split("line ")
                    .skip(1)
                    .any(|rest| rest.starts_with(|c: char| c.is_ascii_digit()))
            };
            match (kind, e) {
                (_, ImportError::Empty(_)) => None,
                (_, ImportError::Io { .. }) => Some(format!("an I/O error from text: {e}")),
                (Kind::Dxf, ImportError::Syntax { message }) => {
                    (!says_line(message)).then(|| format!("no line in {message:?}"))
                }
                (Kind::Dxf, ImportError::Outline { what, .. }) => (!(says_line(what)
                    || what.starts_with("the outline of")))
                .then(|| format!("no entity and line in {e:?}")),
                (Kind::Svg, ImportError::Syntax { message }) => message
                    .is_empty()
                    .then(|| "an empty syntax error".to_owned()),
                (Kind::Svg, ImportError::Outline { what, .. }) => (!(what.contains("path")
                    || what.starts_with("the outline of")))
                .then(|| format!("no path named in {e:?}")),
            }
        }
    }
}

/// Reads `text` on a thread of its own: the answer, a panic, or nothing within `limit` (a
/// hang; the thread is left behind and the test fails).
fn guarded(kind: Kind, text: String, limit: Duration) -> Result<Option<String>, String> {
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let r = std::panic::catch_unwind(|| {
            let answer = read(kind, &text);
            judge(kind, &answer)
        });
        let _ = tx.send(r.map_err(|_| ()));
    });
    match rx.recv_timeout(limit) {
        Ok(Ok(problem)) => Ok(problem),
        Ok(Err(())) => Err("panicked".to_owned()),
        Err(_) => Err(format!("no answer within {limit:?} (a hang)")),
    }
}

fn samples(kind: Kind) -> Vec<String> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/drawings");
    let mut v: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| {
            p.extension().is_some_and(|e| match kind {
                Kind::Svg => e == "svg",
                Kind::Dxf => e == "dxf",
            })
        })
        .map(|p| std::fs::read_to_string(p).unwrap())
        .collect();
    match kind {
        Kind::Svg => v.push(
            r#"<svg xmlns="http://www.w3.org/2000/svg" width="10" height="10"><path id="a" d="M 0 0 L 10 0 A 5 5 0 0 1 0 0 Z"/><circle cx="5" cy="2" r="1"/><rect x="1" y="1" width="2" height="1" rx="0.5"/></svg>"#
                .to_owned(),
        ),
        Kind::Dxf => v.push(
            "  0\nSECTION\n  2\nENTITIES\n  0\nLWPOLYLINE\n 90\n3\n 70\n1\n 10\n0\n 20\n0\n 10\n4\n 20\n0\n 42\n0.5\n 10\n0\n 20\n3\n  0\nCIRCLE\n 10\n1\n 20\n1\n 40\n0.5\n  0\nENDSEC\n  0\nEOF\n"
                .to_owned(),
        ),
    }
    v
}

fn campaign(kind: Kind, seed: u64) -> (usize, Vec<String>) {
    let cases = env("KMG_FUZZ_CASES", 300) as usize;
    let cap = Duration::from_secs_f64(env("KMG_FUZZ_SECONDS", 3) as f64);
    let originals = samples(kind);
    // The samples themselves import.
    for (i, s) in originals.iter().enumerate() {
        let d = read(kind, s).unwrap_or_else(|e| panic!("{kind:?} sample {i}: {e}"));
        assert_eq!(judge(kind, &Ok(d)), None, "{kind:?} sample {i}");
    }
    let mut r = R(Pcg64Mcg::seed_from_u64(seed));
    let mut failures = Vec::new();
    let start = Instant::now();
    let mut n = 0;
    while n < cases && start.elapsed() < cap {
        let base = &originals[r.u(originals.len())];
        let bytes = mutate(&mut r, base.as_bytes());
        let text = String::from_utf8_lossy(&bytes).into_owned();
        n += 1;
        match guarded(kind, text.clone(), Duration::from_secs(20)) {
            Ok(None) => {}
            Ok(Some(problem)) => failures.push(format!("{kind:?} case {n}: {problem}\n{text}")),
            Err(what) => {
                failures.push(format!("{kind:?} case {n} (seed {seed}) {what}:\n{text}"));
                if what.contains("hang") {
                    break;
                }
            }
        }
    }
    (n, failures)
}

#[test]
fn mutated_svg_and_dxf_files_never_panic_or_hang_and_refusals_say_where() {
    let seed = env("KMG_FUZZ_SEED", 13);
    for (k, kind) in [Kind::Svg, Kind::Dxf].into_iter().enumerate() {
        let (cases, failures) = campaign(kind, seed + k as u64);
        assert!(cases > 0, "{kind:?}: no case ran");
        let heads: Vec<&str> = failures.iter().filter_map(|f| f.lines().next()).collect();
        assert!(
            failures.is_empty(),
            "{kind:?}: {} of {cases} cases failed: {heads:#?}\nthe first in full: {}",
            failures.len(),
            failures[0]
        );
    }
}

/// A fuzz finding: a bulge of -1e308 makes the arc's points infinite; the refusal named "the
/// imported drawing" instead of the polyline and its line.
#[test]
fn a_polyline_with_a_huge_bulge_is_refused_by_its_entity_and_line() {
    let text = "  0\nSECTION\n  2\nENTITIES\n  0\nLWPOLYLINE\n 90\n3\n 70\n1\n 10\n0\n 20\n0\n 10\n4\n 20\n0\n 42\n-1e308\n 10\n0\n 20\n3\n  0\nENDSEC\n  0\nEOF\n";
    let e = read(Kind::Dxf, text).unwrap_err();
    assert_eq!(judge(Kind::Dxf, &Err(e.clone())), None, "{e}");
    let ImportError::Outline { what, message } = e else {
        panic!("not an outline error: {e}")
    };
    assert!(
        what.contains("LWPOLYLINE") && what.contains("line 5"),
        "{what}: {message}"
    );
}
