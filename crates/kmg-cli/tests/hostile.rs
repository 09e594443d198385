//! The `kmg` binary against hostile input (the hostile-input campaign's cases): limits (`ulimit -f`, `ulimit -v`),
//! special files as `-o`, the same file twice, long names, bad option values, misspelt scene
//! fields, a bbox that cuts the domain, a fixed point outside it, names that break lines, and
//! seeded random command lines. Each run must exit 0, 1 (bad input, the message naming the
//! option, field or place) or 2 (not converged) — never a signal or a panic — leave old files
//! intact and leave no temporary file.

use std::os::unix::fs::FileTypeExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const KMG: &str = env!("CARGO_BIN_EXE_kmg");

fn kmg(args: &[&str]) -> Output {
    Command::new(KMG).args(args).output().expect("kmg runs")
}

/// `kmg ARGS` under bash with `limits` (e.g. `ulimit -f 8`) set first.
fn kmg_limited(limits: &str, args: &[&str], dir: &Path) -> Output {
    let quoted: Vec<String> = args
        .iter()
        .map(|a| format!("'{}'", a.replace('\'', "'\\''")))
        .collect();
    Command::new("bash")
        .arg("-c")
        .arg(format!("{limits}; exec '{KMG}' {}", quoted.join(" ")))
        .current_dir(dir)
        .output()
        .expect("bash runs")
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("kmg-cli-hostile-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Exit 1 with a message holding every one of `words`; no panic, no signal.
fn refused(o: &Output, words: &[&str]) {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(1), "exit {:?}: {err}", o.status);
    assert!(!err.contains("panicked"), "{err}");
    for w in words {
        assert!(err.contains(w), "the message does not name {w:?}: {err}");
    }
}

/// No `.kmg-…` temporary or backup file in `dir`.
fn no_temp_left(dir: &Path) {
    for e in std::fs::read_dir(dir).unwrap() {
        let name = e.unwrap().file_name().to_string_lossy().into_owned();
        assert!(
            !name.starts_with(".kmg-") && !name.ends_with(".tmp"),
            "left behind: {name}"
        );
    }
}

#[test]
fn a_file_size_limit_fails_cleanly_and_keeps_the_old_file() {
    let dir = temp_dir("fsize");
    std::fs::write(dir.join("out.json"), "old mesh").unwrap();
    // 8 blocks of 1 KiB: far less than the disc's JSON.
    let o = kmg_limited(
        "ulimit -f 8",
        &["mesh", "--example", "disc", "-q", "-o", "out.json"],
        &dir,
    );
    refused(&o, &["out.json", "file too large", "ulimit -f"]);
    assert_eq!(
        std::fs::read_to_string(dir.join("out.json")).unwrap(),
        "old mesh"
    );
    // The same for the statistics file and for Triangle's five files.
    let o = kmg_limited(
        "ulimit -f 8",
        &["mesh", "--example", "disc", "-q", "-o", "t.node"],
        &dir,
    );
    refused(&o, &["file too large"]);
    assert!(!dir.join("t.node").exists() && !dir.join("t.ele").exists());
    no_temp_left(&dir);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn refinement_past_the_memory_limit_is_refused_with_estimate_and_limit() {
    let dir = temp_dir("vlimit");
    std::fs::write(dir.join("out.msh"), "old mesh").unwrap();
    // 1.5 GiB of address space; --refine 8 of the disc needs over 3 GiB.
    let o = kmg_limited(
        "ulimit -v 1500000",
        &[
            "mesh",
            "--example",
            "disc",
            "-q",
            "--refine",
            "8",
            "-o",
            "out.msh",
        ],
        &dir,
    );
    refused(&o, &["--refine 8", "needs about", "MiB", "ulimit -v"]);
    assert_eq!(
        std::fs::read_to_string(dir.join("out.msh")).unwrap(),
        "old mesh"
    );
    no_temp_left(&dir);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_6_node_conversion_and_big_writes_short_of_memory_fail_cleanly() {
    let dir = temp_dir("vlimit-order2");
    let run = |limit: &str, refine: &str, out: &str| {
        std::fs::write(dir.join(out), "old mesh").unwrap();
        let args = [
            "mesh",
            "--example",
            "disc",
            "-q",
            "--refine",
            refine,
            "--order",
            "2",
            "-o",
            out,
        ];
        kmg_limited(limit, &args, &dir)
    };
    // 500 MB of address space: the refinement fits, its 6-node mesh (about 262 MiB) not
    // (it aborted in `to_quadratic`).
    let o = run("ulimit -v 500000", "6", "out.msh");
    refused(&o, &["--order 2", "6-node mesh", "needs about", "MiB"]);
    assert_eq!(
        std::fs::read_to_string(dir.join("out.msh")).unwrap(),
        "old mesh"
    );
    no_temp_left(&dir);
    // One level less, a file of about 100 MB, under several limits: each format either writes
    // its whole file or fails with a message, the old file intact; never a signal (the MATLAB
    // writer aborted past its first 64 MiB, leaving its temporary file).
    for limit in ["ulimit -v 300000", "ulimit -v 450000", "ulimit -v 700000"] {
        for out in ["out.m", "out.json", "out.vtk", "out.msh", "out.svg"] {
            let o = run(limit, "5", out);
            let err = stderr(&o);
            assert!(!err.contains("panicked"), "{limit} {out}: {err}");
            match o.status.code() {
                Some(0) => {
                    let len = std::fs::metadata(dir.join(out)).unwrap().len();
                    assert!(len > 10 << 20, "{limit} {out}: only {len} bytes");
                }
                Some(1) => {
                    assert!(err.contains("memory"), "{limit} {out}: {err}");
                    assert_eq!(
                        std::fs::read_to_string(dir.join(out)).unwrap(),
                        "old mesh",
                        "{limit} {out}"
                    );
                }
                code => panic!("{limit} {out}: exit {code:?} ({:?}): {err}", o.status),
            }
            no_temp_left(&dir);
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn special_files_as_output_are_written_into() {
    let dir = temp_dir("special");
    if Path::new("/dev/null").exists() {
        let o = kmg(&[
            "mesh",
            "--example",
            "disc",
            "-q",
            "-o",
            "/dev/null",
            "--format",
            "json",
        ]);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        assert!(
            std::fs::metadata("/dev/null")
                .unwrap()
                .file_type()
                .is_char_device(),
            "/dev/null was replaced by a regular file"
        );
    }
    let fifo = dir.join("pipe.msh");
    assert!(
        Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .unwrap()
            .success()
    );
    let reader = {
        let fifo = fifo.clone();
        std::thread::spawn(move || std::fs::read(fifo).unwrap())
    };
    let o = kmg(&[
        "mesh",
        "--example",
        "disc",
        "-q",
        "-o",
        fifo.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let bytes = reader.join().unwrap();
    assert!(bytes.starts_with(b"$MeshFormat\n4.1 0 8\n"));
    assert!(
        std::fs::symlink_metadata(&fifo)
            .unwrap()
            .file_type()
            .is_fifo()
    );
    // What came through the FIFO is the mesh: kmg check reads it.
    std::fs::write(dir.join("copy.msh"), &bytes).unwrap();
    let o = kmg(&[
        "check",
        dir.join("copy.msh").to_str().unwrap(),
        "--example",
        "disc",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    no_temp_left(&dir);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_same_file_for_mesh_and_statistics_is_refused() {
    let dir = temp_dir("same");
    std::fs::create_dir(dir.join("sub")).unwrap();
    std::fs::write(dir.join("x.json"), "old mesh").unwrap();
    std::os::unix::fs::symlink("x.json", dir.join("link.json")).unwrap();
    for stats in ["x.json", "./x.json", "sub/../x.json", "link.json"] {
        let o = kmg_limited(
            "true",
            &[
                "mesh",
                "--example",
                "disc",
                "-q",
                "-o",
                "x.json",
                "--stats-json",
                stats,
            ],
            &dir,
        );
        refused(&o, &["-o x.json", "--stats-json", "same file"]);
        assert_eq!(
            std::fs::read_to_string(dir.join("x.json")).unwrap(),
            "old mesh"
        );
    }
    // Triangle: the statistics on one of the five parts.
    let o = kmg_limited(
        "true",
        &[
            "mesh",
            "--example",
            "disc",
            "-q",
            "-o",
            "t.node",
            "--stats-json",
            "t.ele",
        ],
        &dir,
    );
    refused(&o, &["same file", "t.ele"]);
    no_temp_left(&dir);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn output_names_of_255_bytes_and_triangle_sets() {
    let dir = temp_dir("names");
    let name = format!("{}.msh", "m".repeat(251));
    assert_eq!(name.len(), 255);
    let o = kmg_limited(
        "true",
        &["mesh", "--example", "disc", "-q", "-o", &name],
        &dir,
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let o = kmg_limited("true", &["check", &name, "--example", "disc"], &dir);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    // A Triangle set over an old one whose .neigh cannot be replaced: none is replaced.
    let o = kmg_limited(
        "true",
        &["mesh", "--example", "disc", "-q", "-o", "t.node"],
        &dir,
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let old_node = std::fs::read(dir.join("t.node")).unwrap();
    std::fs::remove_file(dir.join("t.neigh")).unwrap();
    std::fs::create_dir(dir.join("t.neigh")).unwrap();
    let o = kmg_limited(
        "true",
        &[
            "mesh",
            "--example",
            "disc",
            "--h0",
            "0.2",
            "-q",
            "-o",
            "t.node",
        ],
        &dir,
    );
    refused(&o, &["t.neigh"]);
    assert_eq!(std::fs::read(dir.join("t.node")).unwrap(), old_node);
    no_temp_left(&dir);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bad_option_values_name_the_option() {
    for (args, words) in [
        (vec!["--h0", "--1"], vec!["--h0", "--1"]),
        (vec!["--h0", "-1"], vec!["--h0", "-1"]),
        (vec!["--alpha", "-inf"], vec!["--alpha", "-inf"]),
        (vec!["--qmin", "nan"], vec!["--qmin", "NaN"]),
        (vec!["--refine", "-1"], vec!["--refine", "-1"]),
        (vec!["--seed", "-5"], vec!["--seed", "-5"]),
        (vec!["--iter-max", "--x"], vec!["--iter-max", "--x"]),
        (vec!["--order", "3"], vec!["--order", "3"]),
    ] {
        let example = if args[0] == "--alpha" { "hook" } else { "disc" };
        let mut all = vec!["mesh", "--example", example, "-q"];
        all.extend(&args);
        let o = kmg(&all);
        refused(&o, &words);
    }
}

/// A scene file around `body`'s fields.
fn scene(dir: &Path, name: &str, text: &str) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn scene_file_mistakes_are_refused_naming_field_and_place() {
    let dir = temp_dir("scenes");
    let disc = "geometry: Circle(center: (0, 0), radius: 1), h0: 0.2";
    let bb = "bbox: (min: (-1, -1), max: (1, 1))";
    for (text, words) in [
        (
            format!("({disc}, {bb}, params: (q_mni: 0.9))"),
            vec!["q_mni", "Params", "line 1, column"],
        ),
        (
            format!("(geometry: Circle(center: (0, 0), radius: 1, r: 2), h0: 0.2, {bb})"),
            vec!["`r`", "Circle"],
        ),
        (
            format!("({disc}, {bb}, size: Radial(a: 1, b: 1, centre: (0, 0)))"),
            vec!["centre", "Radial"],
        ),
        (
            format!("({disc}, bbox: (min: (-1, -1), max: (1, 1), mid: (0, 0)))"),
            vec!["mid"],
        ),
        (
            format!("({disc}, bbox: (min: (-1, -1), max: (0, 1)))"),
            vec!["bbox", "cuts the domain"],
        ),
        (
            format!("({disc}, {bb}, fixed: [(1.0001, 0)])"),
            vec!["fixed/0", "(1.0001, 0)", "outside the domain", "d = "],
        ),
    ] {
        let path = scene(&dir, "s.ron", &text);
        let o = kmg(&["mesh", path.to_str().unwrap(), "-q"]);
        refused(&o, &words);
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn names_that_break_lines_write_files_that_read_back() {
    let dir = temp_dir("tagnames");
    let path = scene(
        &dir,
        "n.ron",
        "(geometry: Difference(Named(name: \"outer \\\"wall\\\"\\nline two\", shape: \
         Rectangle(min: (-1, -1), max: (1, 1))), Named(name: \"hole's <&>\", shape: \
         Circle(center: (0, 0), radius: 0.4))), h0: 0.2, bbox: (min: (-1, -1), max: (1, 1)), \
         fixed: [(-1, -1), (1, -1), (1, 1), (-1, 1)])",
    );
    for ext in ["msh", "vtu", "vtk", "node", "m", "json"] {
        let out = dir.join(format!("n.{ext}"));
        let o = kmg(&[
            "mesh",
            path.to_str().unwrap(),
            "-q",
            "-o",
            out.to_str().unwrap(),
        ]);
        assert_eq!(o.status.code(), Some(0), "{ext}: {}", stderr(&o));
        let o = kmg(&["check", out.to_str().unwrap()]);
        assert_eq!(o.status.code(), Some(0), "{ext}: {}", stderr(&o));
        let report = String::from_utf8_lossy(&o.stdout).into_owned();
        assert!(report.contains("invariants      ok"), "{ext}: {report}");
    }
    for format in ["msh22", "msh41-binary", "msh22-binary"] {
        let out = dir.join(format!("n-{format}.msh"));
        let o = kmg(&[
            "mesh",
            path.to_str().unwrap(),
            "-q",
            "-o",
            out.to_str().unwrap(),
            "--format",
            format,
        ]);
        assert_eq!(o.status.code(), Some(0), "{format}: {}", stderr(&o));
        let o = kmg(&["check", out.to_str().unwrap()]);
        assert_eq!(o.status.code(), Some(0), "{format}: {}", stderr(&o));
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_named_node_over_several_circles_is_one_physical_group() {
    let dir = temp_dir("groups");
    let scene_path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/scenes/plate-slot-holes.ron");
    let out = dir.join("p.msh");
    // h0 = 0.07: at 0.08 the default (multilevel) schedule refuses the mesh with a typed
    // error (it pinches at (2, -0.32): too thin for h0); the paper's converges there.
    let o = kmg(&[
        "mesh",
        scene_path.to_str().unwrap(),
        "--h0",
        "0.07",
        "-q",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(matches!(o.status.code(), Some(0 | 2)), "{}", stderr(&o));
    let text = std::fs::read_to_string(&out).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let at = lines.iter().position(|l| *l == "$PhysicalNames").unwrap();
    let n: usize = lines[at + 1].parse().unwrap();
    let names: Vec<&str> = lines[at + 2..at + 2 + n]
        .iter()
        .map(|l| l.splitn(3, ' ').nth(2).unwrap())
        .collect();
    let mut unique = names.clone();
    unique.sort_unstable();
    unique.dedup();
    assert_eq!(
        unique.len(),
        names.len(),
        "a physical name twice: {names:?}"
    );
    assert_eq!(
        names.iter().filter(|n| **n == "\"slot\"").count(),
        1,
        "{names:?}"
    );
    let o = kmg(&["check", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A tiny seeded generator for the random command lines.
struct Lcg(u64);

impl Lcg {
    fn u(&mut self, n: usize) -> usize {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 33) % n.max(1) as u64) as usize
    }
}

/// Values each option takes.
fn good_values(opt: &str) -> &'static [&'static str] {
    match opt {
        "--h0" => &["0.3", "0.25", "0.4"],
        "--seed" => &["1", "7", "123456789"],
        "--refine" => &["0", "1", "2"],
        "--order" => &["1", "2"],
        "--alpha" => &["0.3", "1"],
        "--qmin" => &["0.3", "0.5", "0"],
        "--force" => &["persson-strang", "bossen-heckbert"],
        "--iter-max" => &["40", "400"],
        "--format" => &[
            "json",
            "msh22",
            "msh41-binary",
            "vtu",
            "triangle",
            "m",
            "svg",
        ],
        "-o" => &[
            "out.json",
            "out.msh",
            "out.node",
            "out.vtu",
            "out.vtk",
            "out.m",
            "/dev/null",
        ],
        "--stats-json" => &["s.json"],
        "--example" => &["disc", "lshape", "disc-graded", "square"],
        _ => &[],
    }
}

#[test]
fn random_command_lines_exit_0_1_or_2() {
    let cases: usize = std::env::var("KMG_CLI_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(40);
    let dir = temp_dir("fuzz");
    let options: &[&str] = &[
        "--h0",
        "--seed",
        "--refine",
        "--order",
        "--alpha",
        "--qmin",
        "--force",
        "--iter-max",
        "--format",
        "-o",
        "--stats-json",
        "--curved",
        "--sequential",
        "--example",
    ];
    let values: &[&str] = &[
        "0.3",
        "0.5",
        "1",
        "2",
        "0",
        "-1",
        "--1",
        "-inf",
        "inf",
        "nan",
        "1e300",
        "1e-300",
        "3",
        "msh",
        "json",
        "vtk",
        "triangle",
        "svg",
        "bogus",
        "out.json",
        "out.msh",
        "out.node",
        "/dev/null",
        "",
        "persson-strang",
        "disc",
        "lshape",
        "nope",
        "18446744073709551616",
    ];
    let mut r = Lcg(13);
    let mut codes = [0usize; 3];
    for case in 0..cases {
        let mut args: Vec<String> = vec!["mesh".into(), "-q".into()];
        let mut used: Vec<&str> = Vec::new();
        for _ in 0..1 + r.u(4) {
            let opt = options[r.u(options.len())];
            // Mostly distinct options (a repeated one is a usage error, tried now and then).
            if used.contains(&opt) && r.u(8) > 0 {
                continue;
            }
            used.push(opt);
            args.push(opt.into());
            if r.u(6) > 0 {
                // A good value for the option more often than not, else any hostile one.
                let good = good_values(opt);
                let v = if !good.is_empty() && r.u(5) < 3 {
                    good[r.u(good.len())]
                } else {
                    values[r.u(values.len())]
                };
                args.push(v.into());
            }
        }
        // A domain and a coarse h0 unless the case chose its own.
        for (opt, value) in [("--example", "disc"), ("--h0", "0.3")] {
            if !used.contains(&opt) {
                args.push(opt.into());
                args.push(value.into());
            }
        }
        let refs: Vec<&str> = args.iter().map(String::as_str).collect();
        let o = kmg_limited("ulimit -v 4000000", &refs, &dir);
        let err = stderr(&o);
        let code = o.status.code();
        assert!(
            matches!(code, Some(0..=2)),
            "case {case}: {args:?} ended with {:?}: {err}",
            o.status
        );
        assert!(!err.contains("panicked"), "case {case}: {args:?}: {err}");
        if code == Some(1) {
            assert!(err.starts_with("error: "), "case {case}: {args:?}: {err}");
        }
        codes[code.unwrap() as usize] += 1;
        no_temp_left(&dir);
    }
    eprintln!(
        "{cases} command lines: exit 0 ×{}, 1 ×{}, 2 ×{}",
        codes[0], codes[1], codes[2]
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn kmg_check_on_corrupt_files_exits_0_or_1() {
    let dir = temp_dir("check");
    let o = kmg_limited(
        "true",
        &[
            "mesh",
            "--example",
            "disc",
            "--h0",
            "0.3",
            "-q",
            "-o",
            "m.msh",
        ],
        &dir,
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let good = std::fs::read(dir.join("m.msh")).unwrap();
    let cases: usize = std::env::var("KMG_CLI_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .map_or(30, |n: usize| n.max(30));
    let mut r = Lcg(7);
    let mut codes = [0usize; 2];
    for case in 0..cases {
        let mut bad = good.clone();
        for _ in 0..1 + r.u(3) {
            let at = r.u(bad.len());
            if bad.is_empty() {
                break;
            }
            match r.u(3) {
                0 => bad[at] = b"0123456789-e. \n$"[r.u(16)],
                1 => bad.truncate(at),
                _ => {
                    bad.splice(at..at, b"4611686018427387904 ".iter().copied());
                }
            }
        }
        std::fs::write(dir.join("bad.msh"), &bad).unwrap();
        let o = kmg_limited("true", &["check", "bad.msh"], &dir);
        let err = stderr(&o);
        assert!(
            matches!(o.status.code(), Some(0 | 1)),
            "case {case}: {:?}: {err}",
            o.status
        );
        assert!(!err.contains("panicked"), "case {case}: {err}");
        codes[o.status.code().unwrap() as usize] += 1;
    }
    eprintln!(
        "{cases} corrupt files checked: exit 0 ×{}, 1 ×{}",
        codes[0], codes[1]
    );
    // The crafted 6-node JSON with more edge midpoints than points.
    std::fs::write(
        dir.join("six.json"),
        r#"{"points": [[0,0],[1,0],[0,1],[0.5,0],[0.5,0.5],[0,0.5]],
        "triangles": [[0,1,2,3,4,5]],
        "edges": [[0,1],[0,2],[1,2],[0,1],[0,2],[1,2],[0,1]],
        "edge_midpoints": [3,5,4,3,5,4,3],
        "triangle_edges": [[0,2,1]], "neighbours": [[-1,-1,-1]],
        "boundary_edges": [[0,1,3],[1,2,4],[2,0,5]], "boundary_edge_ids": [0,2,1],
        "boundary_tags": [0,0,0], "tag_names": ["b"], "boundary_nodes": [0,1,2,3,4,5]}"#,
    )
    .unwrap();
    let o = kmg_limited("true", &["check", "six.json"], &dir);
    refused(&o, &["six.json", "edge midpoints"]);
    std::fs::remove_dir_all(&dir).unwrap();
}
