//! End-to-end tests of the `kmg` binary: every example meshed, written, read back and checked;
//! refinement and 6-node counts; exit codes; bad arguments never panic.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use serde_json::Value;

fn kmg(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_kmg"))
        .args(args)
        .output()
        .expect("the kmg binary runs")
}

/// A fresh folder for one test's files.
fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("kmg-cli-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

fn read_json(path: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

fn no_panic(out: &Output) {
    let err = text(&out.stderr);
    assert!(!err.contains("panicked"), "panic: {err}");
    assert_ne!(out.status.code(), Some(101), "panic exit: {err}");
}

/// h0 for each example in the tests: the paper's, coarser for the slow ones.
fn test_h0(name: &str) -> Option<&'static str> {
    match name {
        "hook" | "cavity" => Some("0.025"),
        "holes" => Some("0.05"),
        _ => None,
    }
}

#[test]
fn every_example_meshes_writes_and_checks() {
    let dir = temp_dir("examples");
    for ex in kmg_core::examples::EXAMPLES {
        let out_file = dir.join(format!("{}.json", ex.name));
        let msh_file = dir.join(format!("{}.msh", ex.name));
        let stats_file = dir.join(format!("{}.stats.json", ex.name));
        let mut args = vec![
            "mesh",
            "--example",
            ex.name,
            "-o",
            out_file.to_str().unwrap(),
            "--stats-json",
            stats_file.to_str().unwrap(),
            "--quiet",
        ];
        if let Some(h0) = test_h0(ex.name) {
            args.extend(["--h0", h0]);
        }
        let out = kmg(&args);
        no_panic(&out);
        let stats = read_json(&stats_file);
        let converged = stats["converged"].as_bool().unwrap();
        // Exit code 0 exactly when converged, 2 otherwise (the mesh is still written).
        assert_eq!(
            out.status.code(),
            Some(if converged { 0 } else { 2 }),
            "{}: {}",
            ex.name,
            text(&out.stderr)
        );
        if !converged {
            assert!(text(&out.stderr).contains("warning"));
        }
        assert!(text(&out.stdout).is_empty(), "--quiet prints nothing");
        for key in [
            "nodes",
            "triangles",
            "boundary_edges",
            "iterations",
            "retriangulations",
            "converged",
            "q_min",
            "q_mean",
            "seconds",
            "refinements",
            "order",
        ] {
            assert!(!stats[key].is_null(), "{}: stats lack {key}", ex.name);
        }
        // The stats agree with the mesh file, read independently.
        let mesh = read_json(&out_file);
        let points = mesh["points"].as_array().unwrap().len();
        let triangles = mesh["triangles"].as_array().unwrap().len();
        assert_eq!(stats["nodes"].as_u64().unwrap() as usize, points);
        assert_eq!(stats["triangles"].as_u64().unwrap() as usize, triangles);
        assert_eq!(
            stats["boundary_edges"].as_u64().unwrap() as usize,
            mesh["boundary_edges"].as_array().unwrap().len()
        );
        assert_eq!(stats["order"], 1);
        assert_eq!(stats["refinements"], 0);
        let q_min = stats["q_min"].as_f64().unwrap();
        let q_file = mesh["quality"]
            .as_array()
            .unwrap()
            .iter()
            .map(|q| q.as_f64().unwrap())
            .fold(1.0, f64::min);
        assert!((q_min - q_file).abs() < 1e-12);
        if converged {
            assert!(q_min >= 0.5, "{}: converged with q_min {q_min}", ex.name);
        }
        assert!(stats["seconds"].as_f64().unwrap() > 0.0);
        // kmg check accepts the file, on the example's geometry too.
        let out = kmg(&["check", out_file.to_str().unwrap(), "--example", ex.name]);
        no_panic(&out);
        assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
        assert!(text(&out.stdout).contains("invariants      ok"));
        // The same mesh through Gmsh, with the format from the extension.
        let mut args = vec![
            "mesh",
            "--example",
            ex.name,
            "-o",
            msh_file.to_str().unwrap(),
            "--quiet",
        ];
        if let Some(h0) = test_h0(ex.name) {
            args.extend(["--h0", h0]);
        }
        no_panic(&kmg(&args));
        let out = kmg(&["check", msh_file.to_str().unwrap(), "--example", ex.name]);
        assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
        assert!(text(&out.stdout).contains(&format!("nodes           {points} ")));
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn refinement_and_six_node_counts() {
    let dir = temp_dir("refine");
    let run = |extra: &[&str], name: &str| -> (Value, Value) {
        let stats = dir.join(format!("{name}.stats.json"));
        let file = dir.join(format!("{name}.json"));
        let mut args = vec![
            "mesh",
            "--example",
            "disc-graded",
            "--seed",
            "3",
            "--quiet",
            "-o",
            file.to_str().unwrap(),
            "--stats-json",
            stats.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        let out = kmg(&args);
        no_panic(&out);
        assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
        (read_json(&stats), read_json(&file))
    };
    let (base, base_mesh) = run(&[], "base");
    let n = base["nodes"].as_u64().unwrap();
    let t = base["triangles"].as_u64().unwrap();
    let e = base_mesh["edges"].as_array().unwrap().len() as u64;
    let b = base["boundary_edges"].as_u64().unwrap();
    let (one, one_mesh) = run(&["--refine", "1"], "one");
    assert_eq!(one["nodes"].as_u64().unwrap(), n + e);
    assert_eq!(one["triangles"].as_u64().unwrap(), 4 * t);
    assert_eq!(one["boundary_edges"].as_u64().unwrap(), 2 * b);
    assert_eq!(one["refinements"], 1);
    // Refined boundary nodes lie on the unit circle.
    let points = one_mesh["points"].as_array().unwrap();
    for v in one_mesh["boundary_nodes"].as_array().unwrap() {
        let p = &points[v.as_u64().unwrap() as usize];
        let r = p[0].as_f64().unwrap().hypot(p[1].as_f64().unwrap());
        assert!((r - 1.0).abs() < 1e-10, "boundary node at radius {r}");
    }
    // Two levels: 16 times the triangles; the same with --sequential, bit for bit.
    let (two, two_mesh) = run(&["--refine", "2"], "two");
    assert_eq!(two["triangles"].as_u64().unwrap(), 16 * t);
    let (_, two_seq) = run(&["--refine", "2", "--sequential"], "two-seq");
    assert_eq!(two_mesh, two_seq);
    // 6-node: one node per edge, midpoints straight.
    let (quad, quad_mesh) = run(&["--order", "2"], "quad");
    assert_eq!(quad["order"], 2);
    assert_eq!(quad["nodes"].as_u64().unwrap(), n + e);
    assert_eq!(quad["triangles"].as_u64().unwrap(), t);
    let tris = quad_mesh["triangles"].as_array().unwrap();
    assert_eq!(tris[0].as_array().unwrap().len(), 6);
    let qp = quad_mesh["points"].as_array().unwrap();
    let xy = |v: &Value| {
        let p = &qp[v.as_u64().unwrap() as usize];
        (p[0].as_f64().unwrap(), p[1].as_f64().unwrap())
    };
    for tri in tris {
        let tri = tri.as_array().unwrap();
        for k in 0..3 {
            let (a, b) = (xy(&tri[k]), xy(&tri[(k + 1) % 3]));
            let m = xy(&tri[3 + k]);
            assert_eq!(m, ((a.0 + b.0) * 0.5, (a.1 + b.1) * 0.5));
        }
    }
    let (curved, _) = run(&["--order", "2", "--curved"], "curved");
    assert_eq!(curved["curved"], true);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn scene_files_mesh_with_their_refinement_and_order() {
    let dir = temp_dir("scenes");
    let assets = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/scenes");
    let mut count = 0;
    for entry in std::fs::read_dir(&assets).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_none_or(|e| e != "ron") {
            continue;
        }
        count += 1;
        let stats = dir.join("s.json");
        let out_file = dir.join("m.msh");
        let out = kmg(&[
            "mesh",
            path.to_str().unwrap(),
            "--h0",
            "0.06",
            "-q",
            "-o",
            out_file.to_str().unwrap(),
            "--stats-json",
            stats.to_str().unwrap(),
        ]);
        no_panic(&out);
        let s = read_json(&stats);
        let code = if s["converged"].as_bool().unwrap() {
            0
        } else {
            2
        };
        assert_eq!(
            out.status.code(),
            Some(code),
            "{}: {}",
            path.display(),
            text(&out.stderr)
        );
        let out = kmg(&["check", out_file.to_str().unwrap()]);
        assert_eq!(
            out.status.code(),
            Some(0),
            "{}: {}",
            path.display(),
            text(&out.stderr)
        );
    }
    assert!(
        count >= 5,
        "only {count} scene files in {}",
        assets.display()
    );
    // refine and order come from the file unless given on the command line.
    let scene = dir.join("disc.ron");
    std::fs::write(
        &scene,
        "(geometry: Circle(center: (0, 0), radius: 1), h0: 0.2, \
         bbox: (min: (-1, -1), max: (1, 1)), refine: 1, order: 2)",
    )
    .unwrap();
    let stats = dir.join("d.json");
    let run = |extra: &[&str]| {
        let mut args = vec![
            "mesh",
            scene.to_str().unwrap(),
            "-q",
            "--stats-json",
            stats.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        let out = kmg(&args);
        assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
        read_json(&stats)
    };
    let s = run(&[]);
    assert_eq!(
        (s["refinements"].as_u64(), s["order"].as_u64()),
        (Some(1), Some(2))
    );
    let s = run(&["--refine", "0", "--order", "1"]);
    assert_eq!(
        (s["refinements"].as_u64(), s["order"].as_u64()),
        (Some(0), Some(1))
    );
    // A mistake in the file is reported with its line and column.
    std::fs::write(&scene, "(geometry: Circle(center: (0, 0), radius: -1), h0: 0.2,\n bbox: (min: (-1, -1), max: (1, 1)))").unwrap();
    let out = kmg(&["mesh", scene.to_str().unwrap()]);
    no_panic(&out);
    assert_eq!(out.status.code(), Some(1));
    let err = text(&out.stderr);
    assert!(err.contains("disc.ron") && err.contains("line 1"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn not_converged_exits_2_and_still_writes() {
    let dir = temp_dir("limit");
    let file = dir.join("l.msh");
    let stats = dir.join("s.json");
    let out = kmg(&[
        "mesh",
        "--example",
        "lshape",
        "--iter-max",
        "3",
        "-o",
        file.to_str().unwrap(),
        "--stats-json",
        stats.to_str().unwrap(),
    ]);
    no_panic(&out);
    assert_eq!(out.status.code(), Some(2));
    assert!(text(&out.stderr).contains("did not converge"));
    assert!(file.is_file());
    let s = read_json(&stats);
    assert_eq!(s["converged"], false);
    assert_eq!(s["iterations"], 3);
    // The summary line is printed without --quiet.
    assert!(text(&out.stdout).contains("not converged"));
    let _ = std::fs::remove_dir_all(&dir);
}

/// A q_min the repairs cannot reach on the hook (0.9) ends with the mesh as it is, exit 2,
/// and a message that says q_min was not reached (not that the iterations ran out); the
/// written mesh reads back valid and its worst triangle really is below the q_min asked.
#[test]
fn an_unreachable_q_min_exits_2_and_says_so() {
    let dir = temp_dir("unreachable");
    let file = dir.join("h.msh");
    let stats = dir.join("s.json");
    let out = kmg(&[
        "mesh",
        "--example",
        "hook",
        "--qmin",
        "0.9",
        "-o",
        file.to_str().unwrap(),
        "--stats-json",
        stats.to_str().unwrap(),
    ]);
    no_panic(&out);
    assert_eq!(out.status.code(), Some(2), "{}", text(&out.stderr));
    assert!(
        text(&out.stderr).contains("q_min 0.9 was not reached"),
        "{}",
        text(&out.stderr)
    );
    let s = read_json(&stats);
    assert_eq!(s["converged"], false);
    assert_eq!(s["q_min_not_reached"], true);
    let mesh = kmg_core::io::read_mesh(&file, kmg_core::io::Format::Msh41).unwrap();
    mesh.validate().unwrap();
    let worst = mesh
        .triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|v| mesh.points[v as usize]);
            kmg_core::quality::triangle_quality(a, b, c)
        })
        .fold(f64::INFINITY, f64::min);
    assert!(worst < 0.9, "{worst}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_arguments_exit_1_with_a_message() {
    let dir = temp_dir("bad");
    let garbage = dir.join("garbage.msh");
    std::fs::write(&garbage, "not a mesh\n").unwrap();
    let g = garbage.to_str().unwrap();
    let missing = dir.join("missing.json");
    let m = missing.to_str().unwrap();
    let into_missing_folder = dir.join("no/such/folder/x.msh");
    let f = into_missing_folder.to_str().unwrap();
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (vec![], "Usage"),
        (vec!["frobnicate"], "frobnicate"),
        (vec!["mesh"], "SCENE_FILE"),
        (vec!["mesh", "--example", "nope"], "unknown example"),
        (vec!["mesh", "--example", "disc", "--h0", "abc"], "--h0"),
        (vec!["mesh", "--example", "disc", "--h0", "-1"], "--h0"),
        (vec!["mesh", "--example", "disc", "--h0", "0"], "--h0"),
        (vec!["mesh", "--example", "disc", "--h0", "nan"], "--h0"),
        (vec!["mesh", "--example", "disc", "--h0", "inf"], "--h0"),
        (vec!["mesh", "--example", "disc", "--h0", "1e-9"], "h0"),
        (vec!["mesh", "--example", "disc", "--seed", "-3"], "--seed"),
        (
            vec!["mesh", "--example", "disc", "--refine", "-1"],
            "--refine",
        ),
        (
            vec!["mesh", "--example", "disc", "--refine", "40"],
            "--refine 40",
        ),
        (
            vec!["mesh", "--example", "disc", "--refine", "4294967295"],
            "--refine 4294967295",
        ),
        (vec!["mesh", "--example", "disc", "--order", "3"], "--order"),
        (vec!["mesh", "--example", "disc", "--qmin", "1.5"], "--qmin"),
        (vec!["mesh", "--example", "disc", "--qmin", "x"], "--qmin"),
        (
            vec!["mesh", "--example", "disc", "--alpha", "0.3"],
            "--alpha",
        ),
        (
            vec!["mesh", "--example", "hook", "--alpha", "-1"],
            "--alpha",
        ),
        (
            vec!["mesh", "--example", "disc", "--force", "gravity"],
            "--force",
        ),
        (vec!["mesh", "--example", "disc", "--curved"], "--curved"),
        (vec!["mesh", "--example", "disc", "-o", "x.xyz"], "x.xyz"),
        (
            vec![
                "mesh",
                "--example",
                "disc",
                "-o",
                "x.msh",
                "--format",
                "doc",
            ],
            "--format",
        ),
        (vec!["mesh", "--example", "disc", "--format", "msh"], "-o"),
        (vec!["mesh", "--example", "disc", "-o", f], "does not exist"),
        (
            vec!["mesh", "--example", "disc", "--stats-json", f],
            "does not exist",
        ),
        (vec!["mesh", "no-such-scene.ron"], "no-such-scene.ron"),
        (vec!["mesh", g], "cannot read the scene file"),
        (
            vec!["mesh", "scene.ron", "--example", "disc"],
            "cannot be used",
        ),
        (vec!["check"], "FILE"),
        (vec!["check", m], "missing.json"),
        (vec!["check", g], "garbage.msh"),
        (vec!["check", g, "--format", "zip"], "--format"),
        (vec!["check", "mesh.svg"], "svg"),
        (vec!["check", m, "--example", "nope"], "unknown example"),
        (vec!["bench", "--tables", "7"], "unknown table"),
    ];
    for (args, needle) in cases {
        let out = kmg(&args);
        no_panic(&out);
        let err = text(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {needle:?} not in {err}");
    }
    assert!(!dir.join("no").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn check_rejects_a_broken_mesh() {
    let dir = temp_dir("broken");
    let file = dir.join("d.json");
    let out = kmg(&[
        "mesh",
        "--example",
        "disc",
        "-o",
        file.to_str().unwrap(),
        "-q",
    ]);
    assert_eq!(out.status.code(), Some(0));
    // Turn one triangle clockwise: the file still parses, an invariant breaks.
    let mut mesh = read_json(&file);
    let t = mesh["triangles"][0].as_array().unwrap().clone();
    mesh["triangles"][0] = Value::Array(vec![t[0].clone(), t[2].clone(), t[1].clone()]);
    std::fs::write(&file, serde_json::to_string(&mesh).unwrap()).unwrap();
    let out = kmg(&["check", file.to_str().unwrap()]);
    no_panic(&out);
    assert_eq!(out.status.code(), Some(1));
    assert!(
        text(&out.stderr).contains("invariant"),
        "{}",
        text(&out.stderr)
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn help_examples_and_bench() {
    for args in [
        vec!["--help"],
        vec!["mesh", "--help"],
        vec!["examples", "--help"],
        vec!["check", "--help"],
        vec!["bench", "--help"],
        vec!["help", "mesh"],
    ] {
        let out = kmg(&args);
        assert_eq!(out.status.code(), Some(0), "{args:?}");
        assert!(text(&out.stdout).contains("Usage"), "{args:?}");
    }
    let out = kmg(&["examples"]);
    assert_eq!(out.status.code(), Some(0));
    let listing = text(&out.stdout);
    for ex in kmg_core::examples::EXAMPLES {
        assert!(
            listing.lines().any(|l| l.starts_with(ex.name)),
            "{}",
            ex.name
        );
    }
    let out = kmg(&["bench", "--tables", "5"]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let table = text(&out.stdout);
    assert!(table.contains("Table 5"));
    assert_eq!(table.matches("(364)").count(), 10);
    assert!(!table.contains("Table 6"));
}

#[test]
fn sharp_corners_are_noted_and_lost_parts_exit_1_naming_them() {
    let dir = temp_dir("corners");
    // The crescent: horn tips of 14°, fixed.
    let (r, theta) = (0.8f64, 14f64.to_radians());
    let a = (1.0 + r * r - 2.0 * r * theta.cos()).sqrt();
    let x = (1.0 - r * r + a * a) / (2.0 * a);
    let y = (1.0 - x * x).sqrt();
    let scene = dir.join("crescent.ron");
    std::fs::write(
        &scene,
        format!(
            "(geometry: Difference(Circle(center: (0, 0), radius: 1), Circle(center: ({a:?}, 0), radius: 0.8)),\n \
             h0: 0.05, bbox: (min: (-1, -1), max: (1, 1)), fixed: [({x:?}, {y:?}), ({x:?}, {:?})])\n",
            -y
        ),
    )
    .unwrap();
    let stats = dir.join("s.json");
    let out = kmg(&[
        "mesh",
        scene.to_str().unwrap(),
        "--stats-json",
        stats.to_str().unwrap(),
    ]);
    no_panic(&out);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let note = text(&out.stderr);
    assert!(
        note.contains("2 fixed corner(s) sharper than q_min"),
        "{note}"
    );
    assert_eq!(note.lines().filter(|l| l.starts_with("note:")).count(), 1);
    let s = read_json(&stats);
    let corners = s["sharp_corners"].as_array().unwrap();
    assert_eq!(corners.len(), 2);
    for c in corners {
        assert!(
            (c["angle_deg"].as_f64().unwrap() - 14.0).abs() < 0.05,
            "{c}"
        );
        assert!((c["bound"].as_f64().unwrap() - 0.428).abs() < 1e-3, "{c}");
    }
    assert!(s["converged"].as_bool().unwrap());
    // A named part the domain does not keep: exit 1, named.
    let lost = dir.join("lost.ron");
    std::fs::write(
        &lost,
        "(geometry: Intersection([Named(name: \"box\", shape: Rectangle(min: (0, 0), max: (1, 1))), \
         Named(name: \"cap\", shape: Circle(center: (0.5, 0.5), radius: 2))]),\n \
         h0: 0.1, bbox: (min: (0, 0), max: (1, 1)))\n",
    )
    .unwrap();
    let out = kmg(&["mesh", lost.to_str().unwrap()]);
    no_panic(&out);
    assert_eq!(out.status.code(), Some(1), "{}", text(&out.stderr));
    assert!(
        text(&out.stderr).contains("\"cap\""),
        "{}",
        text(&out.stderr)
    );
}

#[test]
fn touching_domains_mesh_and_check_from_scene_files() {
    // Two squares sharing a corner, and a polygon whose vertex touches its own side: the
    // touching point is found as a corner, fixed, and the mesh passes `kmg check`.
    let dir = temp_dir("touching");
    let scenes = [
        (
            "squares",
            "(geometry: Union([Rectangle(min: (0, 0), max: (1, 1)), \
             Rectangle(min: (1, 1), max: (2, 2))]), h0: 0.1, \
             bbox: (min: (-0.1, -0.1), max: (2.1, 2.1)))",
            2.0,
        ),
        (
            "notch",
            "(geometry: Polygon(vertices: [(0, 0), (2, 0), (2, 1), (1.2, 1), (1, 0), \
             (0.8, 1), (0, 1)]), h0: 0.1, bbox: (min: (-0.1, -0.1), max: (2.1, 1.1)))",
            1.8,
        ),
    ];
    for (name, ron, area) in scenes {
        let scene = dir.join(format!("{name}.ron"));
        std::fs::write(&scene, ron).unwrap();
        let json = dir.join(format!("{name}.json"));
        let out = kmg(&[
            "mesh",
            scene.to_str().unwrap(),
            "-q",
            "-o",
            json.to_str().unwrap(),
        ]);
        no_panic(&out);
        assert_eq!(out.status.code(), Some(0), "{name}: {}", text(&out.stderr));
        let out = kmg(&["check", json.to_str().unwrap()]);
        assert_eq!(out.status.code(), Some(0), "{name}: {}", text(&out.stderr));
        assert!(text(&out.stdout).contains("invariants      ok"), "{name}");
        // The mesh read back independently: its triangles tile the exact area, and one node
        // carries two fans.
        let m = kmg_core::read_mesh(&json, kmg_core::Format::Json).unwrap();
        m.validate().unwrap();
        let a: f64 = m.areas().iter().sum();
        assert!((a - area).abs() < 1e-9, "{name}: area {a}, exact {area}");
        let t = m.touching_fans().unwrap();
        assert_eq!(t.len(), 1, "{name}");
        assert_eq!(t[0].fans.len(), 2, "{name}");
    }
}
