//! Fuzz-style, seeded and time-capped: every mesh reader gets mutated copies of files that kmg
//! wrote (bytes flipped, ranges cut or repeated, hostile numbers put in place of counts and
//! indices, truncation) and must answer a mesh or an error — never a panic, an abort or a hang;
//! a mesh it answers must pass or fail `validate()` without a panic, and one that passes
//! must write and read back.
//!
//! `KMG_FUZZ_CASES` sets the cases per format (default 300) and `KMG_FUZZ_SECONDS` the time
//! cap per format (default 3 s); `KMG_FUZZ_SEED` the seed (default 13).

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use kmg_core::Mesh;
use kmg_core::io::{Format, read_mesh, write_mesh};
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

/// Numbers that break readers that trust them.
const HOSTILE: &[&str] = &[
    "4611686018427387904",
    "18446744073709551615",
    "9223372036854775807",
    "-9223372036854775808",
    "4294967295",
    "4294967296",
    "2147483648",
    "-1",
    "0",
    "1e308",
    "-1e308",
    "nan",
    "inf",
    "1e-320",
    "99999999",
    "\"",
    "$EndNodes",
    "$PhysicalNames",
    "<DataArray>",
    "</DataArray>",
    "]",
    "[",
    "{",
    "%",
    "#",
];

/// Eight-byte values put over binary data.
const HOSTILE_U64: &[u64] = &[
    u64::MAX,
    1 << 62,
    1 << 40,
    1 << 32,
    u32::MAX as u64,
    i32::MAX as u64,
    0,
    1,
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
        match r.u(8) {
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
            4 => {
                let end = (at + 8).min(d.len());
                let v = HOSTILE_U64[r.u(HOSTILE_U64.len())].to_le_bytes();
                d.splice(at..end, v);
            }
            _ => {
                // A hostile token in place of the token at `at`.
                let is_sep = |c: u8| c.is_ascii_whitespace() || c == b',' || c == b'[';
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

/// The holes domain at h0 = 0.1, 3-node, and its 6-node form (curved).
fn seeds() -> Vec<Mesh> {
    let scene = kmg_core::examples::scene("holes").unwrap().with_h0(0.1);
    let g = scene.geometry.clone();
    let m = kmg_core::generate(scene).unwrap().mesh;
    m.validate().unwrap();
    let q = kmg_core::to_quadratic(&m, &*g, true);
    q.validate().unwrap();
    vec![m, q]
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("kmg-io-fuzz-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// What one format's campaign found.
#[derive(Default, Debug)]
struct Tally {
    cases: usize,
    read_ok: usize,
    valid: usize,
    errors: usize,
    failures: Vec<String>,
}

fn campaign(format: Format, meshes: &[Mesh], dir: &Path, seed: u64) -> Tally {
    let cases = env("KMG_FUZZ_CASES", 300) as usize;
    let cap = Duration::from_secs_f64(env("KMG_FUZZ_SECONDS", 3) as f64);
    let mut r = R(Pcg64Mcg::seed_from_u64(seed));
    let mut t = Tally::default();
    // The files kmg writes, as the starting points.
    let mut originals: Vec<Vec<(PathBuf, Vec<u8>)>> = Vec::new();
    for (i, m) in meshes.iter().enumerate() {
        let path = dir.join(format!("seed{i}.{}", format.extension()));
        let files = write_mesh(&path, m, format).unwrap();
        originals.push(
            files
                .iter()
                .map(|f| (f.clone(), std::fs::read(f).unwrap()))
                .collect(),
        );
    }
    let start = Instant::now();
    while t.cases < cases && start.elapsed() < cap {
        let set = &originals[r.u(originals.len())];
        // Mutate one file of the set (Triangle has five), the others as written.
        let k = r.u(set.len());
        let case_dir = dir.join("case");
        let _ = std::fs::remove_dir_all(&case_dir);
        std::fs::create_dir_all(&case_dir).unwrap();
        let mut first = PathBuf::new();
        for (j, (file, bytes)) in set.iter().enumerate() {
            let target = case_dir.join(file.file_name().unwrap());
            let data = if j == k {
                mutate(&mut r, bytes)
            } else {
                bytes.clone()
            };
            std::fs::write(&target, &data).unwrap();
            if j == 0 {
                first = target;
            }
        }
        t.cases += 1;
        let result = std::panic::catch_unwind(|| read_mesh(&first, format));
        match result {
            Err(_) => t.failures.push(format!(
                "{format}: case {} (seed {seed}) panicked in read_mesh",
                t.cases
            )),
            Ok(Err(e)) => {
                t.errors += 1;
                let msg = e.to_string();
                // Every error names the file (for Triangle, the part) it is about.
                if !msg.contains(case_dir.to_str().unwrap()) {
                    t.failures.push(format!(
                        "{format}: case {}: the error does not name the file: {msg}",
                        t.cases
                    ));
                }
            }
            Ok(Ok(mesh)) => {
                t.read_ok += 1;
                match std::panic::catch_unwind(|| mesh.validate()) {
                    Err(_) => t.failures.push(format!(
                        "{format}: case {} (seed {seed}) panicked in validate",
                        t.cases
                    )),
                    Ok(Ok(())) => {
                        t.valid += 1;
                        // A valid mesh writes and reads back as JSON.
                        let out = case_dir.join("back.json");
                        let back = write_mesh(&out, &mesh, Format::Json)
                            .map_err(|e| e.to_string())
                            .and_then(|_| read_mesh(&out, Format::Json).map_err(|e| e.to_string()));
                        match back {
                            Ok(b) if b.points == mesh.points && b.triangles == mesh.triangles => {}
                            other => t.failures.push(format!(
                                "{format}: case {}: a valid mesh did not round-trip: {:?}",
                                t.cases,
                                other.err()
                            )),
                        }
                    }
                    Ok(Err(_)) => {}
                }
            }
        }
    }
    t
}

#[test]
fn mutated_mesh_files_never_panic() {
    let meshes = seeds();
    let seed = env("KMG_FUZZ_SEED", 13);
    let dir = temp_dir("all");
    let mut failures = Vec::new();
    let mut total = 0;
    for (i, format) in Format::ALL.into_iter().filter(|f| f.can_read()).enumerate() {
        let sub = dir.join(format.name());
        std::fs::create_dir_all(&sub).unwrap();
        let t = campaign(format, &meshes, &sub, seed.wrapping_add(i as u64));
        eprintln!(
            "{format}: {} cases, {} read ({} valid), {} errors, {} failures",
            t.cases,
            t.read_ok,
            t.valid,
            t.errors,
            t.failures.len()
        );
        assert!(t.cases > 0);
        total += t.cases;
        failures.extend(t.failures);
    }
    eprintln!("{total} mutated files in all");
    std::fs::remove_dir_all(&dir).unwrap();
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
