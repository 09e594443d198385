//! `kmg mesh --estimate`, the size warnings, the achieved/asked line, `--stats-json`'s estimate
//! and size_fidelity, and `kmg check --size` (issue 22).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn kmg(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_kmg"))
        .args(args)
        .output()
        .expect("kmg runs")
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

fn asset(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../assets/scenes")
        .join(name)
        .display()
        .to_string()
}

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("kmg-cli-sizes-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

#[test]
fn estimate_prints_the_count_without_meshing() {
    let out = temp("none.msh");
    let o = kmg(&[
        "mesh",
        &asset("sizes-plate.ron"),
        "--estimate",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let s = text(&o.stdout);
    assert!(s.contains("nodes and") && s.contains("start grid"), "{s}");
    assert!(!out.exists(), "--estimate writes no mesh");
    // The count: the area 2 - π/100 needs at least 2·area/(√3·0.04²) nodes at h0.
    let n: f64 = s
        .split("about ")
        .nth(1)
        .and_then(|t| t.split(' ').next())
        .and_then(|t| t.parse().ok())
        .unwrap_or_else(|| panic!("{s}"));
    assert!(n > 2.0 * 1.968 / (3f64.sqrt() * 0.0016), "{n}");
}

#[test]
fn mesh_reports_the_achieved_sizes_and_check_agrees() {
    let out = temp("plate.msh");
    let json = temp("plate.json");
    let o = kmg(&[
        "mesh",
        &asset("sizes-plate.ron"),
        "-o",
        out.to_str().unwrap(),
        "--stats-json",
        json.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    assert!(text(&o.stdout).contains("achieved/asked edge length: median"));
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let median = v["size_fidelity"]["median"].as_f64().unwrap();
    assert!((0.85..=1.15).contains(&median), "{median}");
    let nodes = v["nodes"].as_f64().unwrap();
    let est = v["estimate"]["nodes"].as_f64().unwrap();
    assert!((0.75..=1.25).contains(&(nodes / est)), "{nodes} {est}");
    let o = kmg(&[
        "check",
        "--size",
        &asset("sizes-plate.ron"),
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let s = text(&o.stdout);
    assert!(s.contains(&format!("median {median:.3}")), "{s}");
}

#[test]
fn a_size_with_no_effect_warns_on_stderr() {
    let scene = temp("above.ron");
    std::fs::write(
        &scene,
        "(geometry: Rectangle(min: (0, 0), max: (1, 1)), h0: 0.1, bbox: (min: (0, 0), max: (1, 1)), \
         sizes: [Near(at: Point((0.5, 0.5)), h: 0.2), Box(min: (5, 5), max: (6, 6), h: 0.01)])",
    )
    .unwrap();
    let o = kmg(&["mesh", scene.to_str().unwrap(), "--estimate"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let e = text(&o.stderr);
    assert!(
        e.contains("warning: sizes/0") && e.contains("not below h0"),
        "{e}"
    );
    assert!(
        e.contains("warning: sizes/1") && e.contains("outside the domain"),
        "{e}"
    );
}
