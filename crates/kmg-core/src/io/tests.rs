//! Round trips and error cases of the mesh files.

use std::path::PathBuf;
use std::sync::OnceLock;

use glam::DVec2;

use super::*;
use crate::mesh::Mesh;

/// The holes domain of the paper (tags outer.bottom/right/top/left, hole1..hole4).
pub(crate) fn holes() -> &'static Mesh {
    static MESH: OnceLock<Mesh> = OnceLock::new();
    MESH.get_or_init(|| {
        let scene = crate::examples::scene("holes").unwrap();
        let mesh = crate::generate(scene).unwrap().mesh;
        mesh.validate().unwrap();
        mesh
    })
}

/// The 6-node version of a 3-node mesh: one new node at the middle of every edge, numbered
/// after the corners in edge order (test-only; the library's own is `to_quadratic`).
pub(crate) fn quadratic(mesh: &Mesh) -> Mesh {
    let mut m = mesh.clone();
    let nc = m.points.len() as u32;
    for e in &mesh.edges {
        m.points
            .push((mesh.points[e[0] as usize] + mesh.points[e[1] as usize]) * 0.5);
    }
    let em: Vec<u32> = (0..mesh.edges.len() as u32).map(|e| nc + e).collect();
    m.mid_nodes = Some(
        mesh.triangle_edges
            .iter()
            .map(|te| te.map(|e| em[e as usize]))
            .collect(),
    );
    m.edge_midpoints = Some(em);
    let (tags, names) = (m.boundary_tags.clone(), m.tag_names.clone());
    m.rebuild_topology();
    m.boundary_tags = tags;
    m.tag_names = names;
    m.validate().unwrap();
    m
}

pub(crate) fn holes6() -> &'static Mesh {
    static MESH: OnceLock<Mesh> = OnceLock::new();
    MESH.get_or_init(|| quadratic(holes()))
}

/// A fresh empty folder under the system's temporary folder.
pub(crate) fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("kmg-io-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Everything a file must give back: nodes, triangles, boundary edges, tags and names.
fn assert_same(a: &Mesh, b: &Mesh, format: Format, carries_fixed: bool) {
    b.validate()
        .unwrap_or_else(|e| panic!("{format}: read mesh invalid: {e}"));
    assert_eq!(a.points.len(), b.points.len(), "{format}: node count");
    if let Some(i) = (0..a.points.len()).find(|&i| a.points[i] != b.points[i]) {
        panic!(
            "{format}: node {i} is {:?}, was {:?}",
            b.points[i], a.points[i]
        );
    }
    assert_eq!(a.triangles, b.triangles, "{format}: triangles");
    assert_eq!(a.mid_nodes, b.mid_nodes, "{format}: midpoint nodes");
    assert_eq!(
        a.edge_midpoints, b.edge_midpoints,
        "{format}: edge midpoints"
    );
    assert_eq!(a.edges, b.edges, "{format}: edges");
    assert_eq!(a.neighbours, b.neighbours, "{format}: neighbours");
    assert_eq!(
        a.boundary_edges, b.boundary_edges,
        "{format}: boundary edges"
    );
    assert_eq!(
        a.boundary_nodes, b.boundary_nodes,
        "{format}: boundary nodes"
    );
    assert_eq!(a.tag_names, b.tag_names, "{format}: tag names");
    assert_eq!(a.boundary_tags, b.boundary_tags, "{format}: boundary tags");
    if carries_fixed {
        assert_eq!(a.n_fixed, b.n_fixed, "{format}: fixed points");
    }
}

fn round_trip(format: Format, carries_fixed: bool) {
    let dir = temp_dir(&format!("rt-{}", format.name()));
    for (label, mesh) in [("p1", holes()), ("p2", holes6())] {
        let path = dir.join(format!("{label}.{}", format.extension()));
        let written = write_mesh(&path, mesh, format).unwrap();
        assert!(written.iter().all(|f| f.is_file()), "{written:?}");
        let back = read_mesh(&path, format).unwrap();
        assert_same(mesh, &back, format, carries_fixed);
    }
    // No temporary files are left behind.
    for entry in std::fs::read_dir(&dir).unwrap() {
        let name = entry.unwrap().file_name();
        assert!(
            !name.to_string_lossy().ends_with(".tmp"),
            "temporary file left: {name:?}"
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_holes_mesh_has_the_named_tags() {
    let m = holes();
    assert_eq!(
        m.tag_names,
        [
            "outer.bottom",
            "outer.right",
            "outer.top",
            "outer.left",
            "hole1",
            "hole2",
            "hole3",
            "hole4"
        ]
    );
    // Every tag is used, and holes are tagged by the circle they lie on.
    for (k, name) in m.tag_names.iter().enumerate() {
        assert!(m.boundary_tags.contains(&(k as u32)), "{name} unused");
    }
    for (e, &t) in m.boundary_edges.iter().zip(&m.boundary_tags) {
        let mid = (m.points[e[0] as usize] + m.points[e[1] as usize]) * 0.5;
        let name = &m.tag_names[t as usize];
        if name.starts_with("hole") {
            assert!(mid.x.abs() < 0.8 && mid.y.abs() < 0.8, "{name} at {mid:?}");
        } else {
            assert!(mid.x.abs().max(mid.y.abs()) > 0.99, "{name} at {mid:?}");
        }
    }
}

#[test]
fn json_round_trip() {
    round_trip(Format::Json, true);
}

#[test]
fn msh41_round_trip() {
    round_trip(Format::Msh41, false);
}

#[test]
fn msh22_round_trip() {
    round_trip(Format::Msh22, false);
}

#[test]
fn formats_by_extension_and_name() {
    use std::path::Path;
    assert_eq!(Format::from_path(Path::new("a/b.msh")), Some(Format::Msh41));
    assert_eq!(Format::from_path(Path::new("b.VTU")), Some(Format::Vtu));
    assert_eq!(Format::from_path(Path::new("b.vtk")), Some(Format::Vtk));
    assert_eq!(
        Format::from_path(Path::new("b.node")),
        Some(Format::Triangle)
    );
    assert_eq!(
        Format::from_path(Path::new("b.ele")),
        Some(Format::Triangle)
    );
    assert_eq!(Format::from_path(Path::new("b.m")), Some(Format::Matlab));
    assert_eq!(Format::from_path(Path::new("b.json")), Some(Format::Json));
    assert_eq!(Format::from_path(Path::new("b.svg")), Some(Format::Svg));
    assert_eq!(Format::from_path(Path::new("b.txt")), None);
    assert_eq!(Format::from_path(Path::new("noext")), None);
    for (name, f) in [
        ("msh", Format::Msh41),
        ("msh41", Format::Msh41),
        ("msh2", Format::Msh22),
        ("msh22", Format::Msh22),
        ("vtu", Format::Vtu),
        ("vtk", Format::Vtk),
        ("triangle", Format::Triangle),
        ("matlab", Format::Matlab),
        ("json", Format::Json),
        ("svg", Format::Svg),
    ] {
        assert_eq!(Format::from_name(name), Some(f), "{name}");
    }
    assert_eq!(Format::from_name("stl"), None);
    for f in Format::ALL {
        assert_eq!(Format::from_name(f.name()), Some(f));
    }
}

#[test]
fn write_errors_name_the_path_and_keep_earlier_files() {
    let dir = temp_dir("errors");
    let mesh = holes();
    // A folder that does not exist.
    let missing = dir.join("no-such-folder").join("m.json");
    let err = write_mesh(&missing, mesh, Format::Json).unwrap_err();
    assert!(matches!(err, IoError::Io { .. }), "{err:?}");
    assert!(err.to_string().contains("no-such-folder"), "{err}");
    // A folder sits at the target: the rename fails and the folder stays as it was.
    let target = dir.join("taken.msh");
    std::fs::create_dir(&target).unwrap();
    std::fs::write(target.join("inside"), "keep").unwrap();
    let err = write_mesh(&target, mesh, Format::Msh41).unwrap_err();
    assert_eq!(err.path(), target.as_path());
    assert_eq!(
        std::fs::read_to_string(target.join("inside")).unwrap(),
        "keep"
    );
    // An invalid mesh is refused before anything is written; the earlier file stays.
    let earlier = dir.join("earlier.json");
    std::fs::write(&earlier, "earlier contents").unwrap();
    let mut bad = mesh.clone();
    bad.triangles[0][0] = 1_000_000;
    let err = write_mesh(&earlier, &bad, Format::Json).unwrap_err();
    assert!(matches!(err, IoError::Invalid { .. }), "{err:?}");
    assert!(err.to_string().contains("earlier.json"), "{err}");
    assert_eq!(
        std::fs::read_to_string(&earlier).unwrap(),
        "earlier contents"
    );
    // Nothing else was left in the folder.
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names, ["earlier.json", "taken.msh"]);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A small hand-made mesh: the unit square cut into two triangles.
fn two_triangles() -> Mesh {
    let p = vec![
        DVec2::new(0.0, 0.0),
        DVec2::new(1.0, 0.0),
        DVec2::new(1.0, 1.0),
        DVec2::new(0.0, 1.0),
    ];
    Mesh::from_triangles(p, vec![[0, 1, 2], [0, 2, 3]], 0)
}

#[test]
fn msh41_file_layout() {
    let dir = temp_dir("layout41");
    let path = dir.join("sq.msh");
    write_mesh(&path, &two_triangles(), Format::Msh41).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    let expected = "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n\
$PhysicalNames\n2\n1 1 \"boundary\"\n2 2 \"domain\"\n$EndPhysicalNames\n\
$Entities\n0 1 1 0\n1 0.0 0.0 0 1.0 1.0 0 1 1 0\n1 0.0 0.0 0 1.0 1.0 0 1 2 1 1\n$EndEntities\n\
$Nodes\n1 4 1 4\n2 1 0 4\n1\n2\n3\n4\n0.0 0.0 0\n1.0 0.0 0\n1.0 1.0 0\n0.0 1.0 0\n$EndNodes\n\
$Elements\n2 6 1 6\n1 1 1 4\n1 1 2\n2 4 1\n3 2 3\n4 3 4\n2 1 2 2\n5 1 2 3\n6 1 3 4\n$EndElements\n";
    assert_eq!(text, expected);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn msh_parse_errors_give_the_line() {
    let dir = temp_dir("parse");
    let path = dir.join("bad.msh");
    let good = {
        write_mesh(&path, &two_triangles(), Format::Msh22).unwrap();
        std::fs::read_to_string(&path).unwrap()
    };
    // Line 12 is node 2's line ("2 1.0 0.0 0"): break its x coordinate.
    let lines: Vec<&str> = good.lines().collect();
    assert_eq!(lines[11], "2 1.0 0.0 0");
    let broken = good.replacen("2 1.0 0.0 0", "2 one 0.0 0", 1);
    std::fs::write(&path, broken).unwrap();
    let err = read_mesh(&path, Format::Msh22).unwrap_err();
    match &err {
        IoError::Parse { line, what, .. } => {
            assert_eq!(*line, 12, "{err}");
            assert!(what.contains("\"one\""), "{what}");
        }
        other => panic!("expected a parse error, got {other:?}"),
    }
    assert!(err.to_string().contains("bad.msh:12:"), "{err}");
    // A triangle that names a node that does not exist.
    let broken = good.replacen("2 2 2 1 1 3 4", "2 2 2 1 1 3 9", 1);
    assert_ne!(broken, good);
    std::fs::write(&path, broken).unwrap();
    let err = read_mesh(&path, Format::Msh22).unwrap_err();
    assert!(err.to_string().contains("node tag 9"), "{err}");
    // Truncated file.
    std::fs::write(&path, &good[..good.len() / 2]).unwrap();
    let err = read_mesh(&path, Format::Msh22).unwrap_err();
    assert!(err.to_string().contains("unexpected end of file"), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn json_reader_checks_indices_and_keeps_lists_for_validate() {
    let dir = temp_dir("json");
    let path = dir.join("m.json");
    write_mesh(&path, &two_triangles(), Format::Json).unwrap();
    let good = std::fs::read_to_string(&path).unwrap();
    // The file as written reads back and validates.
    read_mesh(&path, Format::Json).unwrap().validate().unwrap();
    // Syntax error: the line is reported.
    let broken = good.replacen("\"n_fixed\": 0,", "\"n_fixed\": ,", 1);
    std::fs::write(&path, &broken).unwrap();
    match read_mesh(&path, Format::Json).unwrap_err() {
        IoError::Parse { line, .. } => assert_eq!(line, 5),
        e => panic!("{e:?}"),
    }
    // An index past the nodes.
    let broken = good.replacen("[0, 1, 2]", "[0, 1, 7]", 1);
    std::fs::write(&path, &broken).unwrap();
    let err = read_mesh(&path, Format::Json).unwrap_err();
    assert!(err.to_string().contains("triangle 0"), "{err}");
    // A wrong neighbour list is kept, and validate reports it.
    let broken = good.replacen("[-1, -1, 1]", "[-1, -1, -1]", 1);
    assert_ne!(broken, good);
    std::fs::write(&path, &broken).unwrap();
    let mesh = read_mesh(&path, Format::Json).unwrap();
    assert!(mesh.validate().is_err());
    // Only points and triangles: everything else is rebuilt.
    std::fs::write(
        &path,
        r#"{"points": [[0,0],[1,0],[1,1],[0,1]], "triangles": [[0,1,2],[0,3,2]]}"#,
    )
    .unwrap();
    let mesh = read_mesh(&path, Format::Json).unwrap();
    mesh.validate().unwrap();
    assert_eq!(mesh.triangles, [[0, 1, 2], [0, 2, 3]]); // turned counter-clockwise
    assert_eq!(mesh.boundary_edges.len(), 4);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn reading_svg_is_refused() {
    let err = read_mesh(std::path::Path::new("x.svg"), Format::Svg).unwrap_err();
    assert!(matches!(err, IoError::Unsupported { .. }));
}
