//! Round trips and error cases of the mesh files.

use std::path::PathBuf;
use std::sync::{Arc, OnceLock};

use glam::DVec2;

use super::*;
use crate::distance::Distance;
use crate::mesh::Mesh;
use crate::quality;

/// The holes domain of the paper (tags outer.bottom/right/top/left, hole1..hole4), meshed once,
/// with its geometry.
fn holes_case() -> &'static (Arc<dyn Distance>, Mesh) {
    static CASE: OnceLock<(Arc<dyn Distance>, Mesh)> = OnceLock::new();
    CASE.get_or_init(|| {
        let scene = crate::examples::scene("holes").unwrap();
        let geometry = scene.geometry.clone();
        let fixed = scene.fixed.clone();
        let mesh = crate::generate(scene).unwrap().mesh;
        mesh.validate_on(&*geometry, &fixed, false).unwrap();
        (geometry, mesh)
    })
}

pub(crate) fn holes() -> &'static Mesh {
    &holes_case().1
}

/// The 6-node holes mesh, straight-sided.
pub(crate) fn holes6() -> &'static Mesh {
    static MESH: OnceLock<Mesh> = OnceLock::new();
    MESH.get_or_init(|| {
        let (g, m) = holes_case();
        let q = crate::to_quadratic(m, &**g, false);
        q.validate().unwrap();
        q
    })
}

/// The 6-node holes mesh with its boundary midpoints on the circles.
fn holes6_curved() -> &'static Mesh {
    static MESH: OnceLock<Mesh> = OnceLock::new();
    MESH.get_or_init(|| {
        let (g, m) = holes_case();
        let q = crate::to_quadratic(m, &**g, true);
        q.validate().unwrap();
        q
    })
}

/// The holes mesh refined once (1 → 4).
fn holes_refined() -> &'static Mesh {
    static MESH: OnceLock<Mesh> = OnceLock::new();
    MESH.get_or_init(|| {
        let (g, m) = holes_case();
        let r = crate::refine(m, &**g, 1, crate::Parallelism::Sequential);
        r.validate().unwrap();
        r
    })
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
    for (label, mesh) in [
        ("p1", holes()),
        ("p2", holes6()),
        ("p2-curved", holes6_curved()),
        ("refined", holes_refined()),
    ] {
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
fn msh41_binary_round_trip() {
    round_trip(Format::Msh41Binary, false);
}

#[test]
fn msh22_binary_round_trip() {
    round_trip(Format::Msh22Binary, false);
}

#[test]
fn binary_msh_starts_like_gmsh_and_truncation_is_an_error() {
    let dir = temp_dir("binary");
    let path = dir.join("b.msh");
    write_mesh(&path, &two_triangles(), Format::Msh41Binary).unwrap();
    let data = std::fs::read(&path).unwrap();
    // Header: version, file type 1, size_t 8, then the integer 1 in binary.
    assert!(data.starts_with(b"$MeshFormat\n4.1 1 8\n\x01\x00\x00\x00\n$EndMeshFormat\n"));
    // Nodes: 1 block, 4 nodes, tags 1..4 as 8-byte size_t, then node 2's x = 1.0.
    let at = data.windows(7).position(|w| w == b"$Nodes\n").unwrap() + 7;
    let size_t =
        |i: usize| u64::from_le_bytes(data[at + 8 * i..at + 8 * i + 8].try_into().unwrap());
    assert_eq!([size_t(0), size_t(1), size_t(2), size_t(3)], [1, 4, 1, 4]);
    let coords = at + 32 + 12 + 8 + 4 * 8;
    let x2 = f64::from_le_bytes(data[coords + 24..coords + 32].try_into().unwrap());
    assert_eq!(x2, 1.0);
    std::fs::write(&path, &data[..data.len() - 40]).unwrap();
    let err = read_mesh(&path, Format::Msh41Binary).unwrap_err();
    assert!(err.to_string().contains("end of file"), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn vtu_round_trip() {
    round_trip(Format::Vtu, false);
}

#[test]
fn vtk_round_trip() {
    round_trip(Format::Vtk, false);
}

#[test]
fn triangle_round_trip() {
    round_trip(Format::Triangle, true);
}

/// Rows of a Triangle file as numbers, comments and the header line skipped.
fn triangle_rows(path: &std::path::Path) -> Vec<Vec<f64>> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .filter(|l| !l.trim_start().starts_with('#') && !l.trim().is_empty())
        .skip(1)
        .map(|l| l.split_whitespace().map(|t| t.parse().unwrap()).collect())
        .collect()
}

#[test]
fn triangle_files_follow_triangles_conventions() {
    let dir = temp_dir("triangle-conv");
    let mesh = holes6();
    let written = write_mesh(&dir.join("m.ele"), mesh, Format::Triangle).unwrap();
    let names: Vec<String> = written
        .iter()
        .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names, ["m.node", "m.ele", "m.edge", "m.neigh", "m.poly"]);
    let node = triangle_rows(&dir.join("m.node"));
    let xy = |i: f64| DVec2::new(node[i as usize - 1][1], node[i as usize - 1][2]);
    let ele = triangle_rows(&dir.join("m.ele"));
    assert_eq!(ele.len(), mesh.triangles.len());
    for row in &ele {
        // Node 4 is the midpoint of the edge opposite corner 1 (corners 2–3), and so on.
        let (c1, c2, c3) = (xy(row[1]), xy(row[2]), xy(row[3]));
        assert!((xy(row[4]) - (c2 + c3) * 0.5).length() < 1e-12);
        assert!((xy(row[5]) - (c3 + c1) * 0.5).length() < 1e-12);
        assert!((xy(row[6]) - (c1 + c2) * 0.5).length() < 1e-12);
        assert!(quality::signed_area(c1, c2, c3) > 0.0);
    }
    // Neighbour j is across the edge opposite corner j: it shares the two other corners.
    let neigh = triangle_rows(&dir.join("m.neigh"));
    let mut boundary_sides = 0;
    for (t, row) in neigh.iter().enumerate() {
        for j in 0..3 {
            let n = row[1 + j];
            if n < 0.0 {
                boundary_sides += 1;
                continue;
            }
            let other = &ele[n as usize - 1][1..4];
            for k in 0..3 {
                let corner = ele[t][1 + k];
                assert_eq!(other.contains(&corner), k != j, "triangle {t} side {j}");
            }
        }
    }
    assert_eq!(boundary_sides, mesh.boundary_edges.len());
    // Boundary markers: every boundary node is marked, interior corners are not.
    let marked = node.iter().filter(|r| r[3] > 0.0).count();
    assert_eq!(marked, mesh.boundary_nodes.len());
    let edge = triangle_rows(&dir.join("m.edge"));
    assert_eq!(edge.len(), mesh.edges.len());
    assert_eq!(
        edge.iter().filter(|r| r[3] > 0.0).count(),
        mesh.boundary_edges.len()
    );
    // The .poly file has one point inside each of the four holes (circles of radius 0.25).
    let poly = std::fs::read_to_string(dir.join("m.poly")).unwrap();
    let rows: Vec<&str> = poly.lines().filter(|l| !l.starts_with('#')).collect();
    let nseg: usize = rows[1].split_whitespace().next().unwrap().parse().unwrap();
    let holes: Vec<DVec2> = rows[3 + nseg..]
        .iter()
        .map(|l| {
            let v: Vec<f64> = l.split_whitespace().map(|t| t.parse().unwrap()).collect();
            DVec2::new(v[1], v[2])
        })
        .collect();
    assert_eq!(rows[2 + nseg].trim(), "4");
    for c in [[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]] {
        let c = DVec2::from(c);
        assert_eq!(
            holes.iter().filter(|h| (**h - c).length() < 0.25).count(),
            1,
            "hole at {c:?}: {holes:?}"
        );
    }
    // Reading from the base name or the .node file gives the same mesh.
    let a = read_mesh(&dir.join("m"), Format::Triangle).unwrap();
    let b = read_mesh(&dir.join("m.node"), Format::Triangle).unwrap();
    assert_eq!(a, b);
    // A base name with a dot keeps it: "run.v2" gives run.v2.node, …
    let written = write_mesh(&dir.join("run.v2"), mesh, Format::Triangle).unwrap();
    assert_eq!(written[0], dir.join("run.v2.node"));
    assert_eq!(
        read_mesh(&dir.join("run.v2.ele"), Format::Triangle).unwrap(),
        a
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn matlab_round_trip() {
    round_trip(Format::Matlab, true);
}

#[test]
fn matlab_script_defines_the_arrays() {
    let dir = temp_dir("matlab");
    let path = dir.join("m.m");
    let mesh = holes6();
    write_mesh(&path, mesh, Format::Matlab).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    // Each array's rows, counted independently of the reader.
    let rows = |name: &str| -> Vec<Vec<f64>> {
        let start = text.find(&format!("\n{name} = [\n")).unwrap() + name.len() + 6;
        let end = start + text[start..].find("];").unwrap();
        text[start..end]
            .lines()
            .map(|l| l.split_whitespace().map(|t| t.parse().unwrap()).collect())
            .collect()
    };
    let t = rows("t");
    assert_eq!(t.len(), mesh.triangles.len());
    assert!(t.iter().all(|r| r.len() == 6));
    // 1-based: the smallest index is 1 and the largest is N.
    let all: Vec<f64> = t.iter().flatten().copied().collect();
    assert_eq!(all.iter().copied().fold(f64::INFINITY, f64::min), 1.0);
    assert_eq!(
        all.iter().copied().fold(0.0, f64::max),
        mesh.points.len() as f64
    );
    assert_eq!(rows("p").len(), mesh.points.len());
    assert_eq!(rows("be").len(), mesh.boundary_edges.len());
    assert!(rows("be").iter().all(|r| r.len() == 3));
    assert_eq!(rows("bn").len(), mesh.boundary_nodes.len());
    let bt = rows("bt");
    assert_eq!(bt.iter().map(|r| r[0]).fold(0.0, f64::max), 8.0);
    assert!(text.contains("tag_names = {'outer.bottom', 'outer.right', 'outer.top', 'outer.left', 'hole1', 'hole2', 'hole3', 'hole4'};"));
    assert!(text.contains("nfix = 4;"));
    assert!(text.contains("pde_e = [be(:, 1:2)'"));
    // A bad number is reported with its line.
    let broken = text.replacen("\n1 ", "\n1x ", 1);
    let line = broken[..broken.find("1x ").unwrap()].lines().count() + 1;
    std::fs::write(&path, broken).unwrap();
    match read_mesh(&path, Format::Matlab).unwrap_err() {
        IoError::Parse { line: l, .. } => assert_eq!(l, line),
        e => panic!("{e:?}"),
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn viridis_ends_and_middle() {
    // matplotlib's viridis: #440154 at 0, #21918c at 0.5 (within rounding), #fde725 at 1.
    assert_eq!(svg::viridis(0.0), "#440154");
    assert_eq!(svg::viridis(1.0), "#fde725");
    assert_eq!(svg::viridis(-3.0), "#440154");
    assert_eq!(svg::viridis(f64::NAN), "#440154");
    let mid = svg::viridis(0.5);
    let c = |k: usize| i64::from_str_radix(&mid[1 + 2 * k..3 + 2 * k], 16).unwrap();
    assert!(
        (c(0) - 0x21).abs() <= 4 && (c(1) - 0x91).abs() <= 4 && (c(2) - 0x8c).abs() <= 4,
        "{mid}"
    );
}

#[test]
fn svg_picture_has_a_polygon_per_triangle_and_a_legend() {
    let mesh = holes();
    let s = svg_string(mesh);
    assert!(s.starts_with("<svg xmlns=\"http://www.w3.org/2000/svg\""));
    assert!(s.trim_end().ends_with("</svg>"));
    assert_eq!(s.matches("<polygon ").count(), mesh.triangles.len());
    assert_eq!(s.matches("<g").count(), s.matches("</g>").count());
    assert!(s.contains("id=\"legend\"") && s.contains("quality q"));
    // The worst triangle gets the darkest colours (scale from q_min rounded down to 0.1).
    let q = mesh.qualities();
    let stats = mesh.quality_stats();
    let lo = (stats.q_min * 10.0).floor() / 10.0;
    let worst = stats.worst.unwrap();
    let polys: Vec<&str> = s.lines().filter(|l| l.starts_with("<polygon ")).collect();
    let fill = |l: &str| l[l.find("fill=\"").unwrap() + 6..][..7].to_owned();
    assert_eq!(
        fill(polys[worst]),
        svg::viridis((q[worst] - lo) / (1.0 - lo))
    );
    assert!(s.contains(&format!("{} nodes", mesh.points.len())));
    // A 6-node mesh draws its boundary through the midpoints.
    assert!(svg_string(holes6()).contains("Q"));
    let dir = temp_dir("svg");
    let path = dir.join("m.svg");
    assert_eq!(
        write_mesh(&path, mesh, Format::Svg).unwrap(),
        std::slice::from_ref(&path)
    );
    assert_eq!(std::fs::read_to_string(&path).unwrap(), s);
    std::fs::remove_dir_all(&dir).unwrap();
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
        ("msh41-binary", Format::Msh41Binary),
        ("msh2-binary", Format::Msh22Binary),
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

#[test]
fn writer_buffers_are_reserved_fallibly() {
    // A buffer no machine has: an out-of-memory error naming it, not an abort.
    let e = super::try_filled("the edge markers", usize::MAX / 16, 0u64).unwrap_err();
    assert_eq!(e.kind(), std::io::ErrorKind::OutOfMemory);
    assert!(e.to_string().contains("the edge markers"), "{e}");
    assert_eq!(super::try_filled("a few", 3, 7u8).unwrap(), [7, 7, 7]);
}
