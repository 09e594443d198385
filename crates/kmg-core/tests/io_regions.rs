//! Regions through every mesh file: a structured mesh of the unit square whose triangles
//! with their centroid in the sub-square [1/4, 3/4]² are region 1 ("inclusion"), the rest
//! region 0 ("matrix"), the grid edges on the sub-square's border its interface (inclusion on
//! the left) and three grid edges at y = 1/8 an embedded curve ("crack"): conforming by
//! construction, with exact areas (1/4 and 3/4). Each file is written, read back and
//! compared; the region lists are also checked against the geometry, not against the code.

use std::path::PathBuf;

use kmg_core::geometry::Shape;
use kmg_core::{DVec2, Format, InnerEdge, Mesh, read_mesh, to_quadratic, write_mesh};

const N: usize = 8;

fn node(i: usize, j: usize) -> u32 {
    (j * (N + 1) + i) as u32
}

fn inside_sub_square(p: DVec2) -> bool {
    p.x > 0.25 && p.x < 0.75 && p.y > 0.25 && p.y < 0.75
}

fn square() -> Shape {
    Shape::rectangle(0.0, 1.0, 0.0, 1.0).named("box")
}

/// The grid mesh of the unit square, without regions.
fn plain() -> Mesh {
    let h = 1.0 / N as f64;
    let mut points = Vec::new();
    for j in 0..=N {
        for i in 0..=N {
            points.push(DVec2::new(i as f64 * h, j as f64 * h));
        }
    }
    let mut triangles = Vec::new();
    for j in 0..N {
        for i in 0..N {
            let (a, b, c, d) = (
                node(i, j),
                node(i + 1, j),
                node(i + 1, j + 1),
                node(i, j + 1),
            );
            triangles.push([a, b, c]);
            triangles.push([a, c, d]);
        }
    }
    let mut m = Mesh::from_triangles(points, triangles, 0);
    m.assign_tags(&square());
    m
}

/// The grid mesh with its two regions, the interface and the crack.
fn with_regions() -> Mesh {
    let mut m = plain();
    let interface = m.tag_names.len() as u32;
    m.tag_names.push("interface".into());
    m.tag_names.push("crack".into());
    let crack = interface + 1;
    m.region_names = vec!["matrix".into(), "inclusion".into()];
    m.regions = m
        .triangles
        .iter()
        .map(|t| {
            let c = t.iter().map(|&v| m.points[v as usize]).sum::<DVec2>() / 3.0;
            u32::from(inside_sub_square(c))
        })
        .collect();
    let mut inner = Vec::new();
    let edge = |a: u32, b: u32, tag: u32, left: u32, right: u32| InnerEdge {
        nodes: [a, b],
        tag,
        left,
        right,
    };
    for k in 2..6 {
        // Counter-clockwise about the sub-square: the inclusion on the left.
        inner.push(edge(node(k, 2), node(k + 1, 2), interface, 1, 0));
        inner.push(edge(node(6, k), node(6, k + 1), interface, 1, 0));
        inner.push(edge(node(k + 1, 6), node(k, 6), interface, 1, 0));
        inner.push(edge(node(2, k + 1), node(2, k), interface, 1, 0));
    }
    for i in 1..4 {
        inner.push(edge(node(i, 1), node(i + 1, 1), crack, 0, 0));
    }
    inner.sort_by_key(|e| e.nodes);
    m.inner_edges = inner;
    m.validate().unwrap();
    m
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("kmg-io-regions-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The area of each region of `m`.
fn region_areas(m: &Mesh) -> Vec<f64> {
    let mut a = vec![0.0; m.region_names.len()];
    for (t, area) in m.areas().iter().enumerate() {
        a[m.region_of(t) as usize] += area;
    }
    a
}

/// The region on the left of inner edge `e` of `m`, from the geometry: which side of the
/// sub-square's border a point just left of its midpoint lies.
fn left_by_geometry(m: &Mesh, e: &InnerEdge) -> u32 {
    let [a, b] = e.nodes.map(|v| m.points[v as usize]);
    let d = b - a;
    let p = (a + b) * 0.5 + DVec2::new(-d.y, d.x) * 0.01;
    u32::from(inside_sub_square(p))
}

const READABLE: [Format; 9] = [
    Format::Msh41,
    Format::Msh22,
    Format::Msh41Binary,
    Format::Msh22Binary,
    Format::Vtu,
    Format::Vtk,
    Format::Triangle,
    Format::Matlab,
    Format::Json,
];

fn round_trip(m: &Mesh, dir: &str) {
    let dir = temp_dir(dir);
    for format in READABLE {
        let path = dir.join(format!("m.{}", format.extension()));
        write_mesh(&path, m, format).unwrap();
        let r = read_mesh(&path, format).unwrap_or_else(|e| panic!("{format}: {e}"));
        r.validate().unwrap_or_else(|e| panic!("{format}: {e}"));
        assert_eq!(r.points, m.points, "{format}: points");
        assert_eq!(r.triangles, m.triangles, "{format}: triangles");
        assert_eq!(r.mid_nodes, m.mid_nodes, "{format}: midpoints");
        assert_eq!(r.region_names, m.region_names, "{format}: region names");
        assert_eq!(r.regions, m.regions, "{format}: regions");
        assert_eq!(
            r.inner_edges.len(),
            m.inner_edges.len(),
            "{format}: inner edges"
        );
        for (x, y) in r.inner_edges.iter().zip(&m.inner_edges) {
            assert_eq!(x.nodes, y.nodes, "{format}: inner edge nodes");
            assert_eq!(x.left, y.left, "{format}: inner edge left");
            assert_eq!(x.right, y.right, "{format}: inner edge right");
            assert_eq!(
                r.tag_names[x.tag as usize], m.tag_names[y.tag as usize],
                "{format}: inner edge tag"
            );
        }
        for (i, e) in r.boundary_edges.iter().enumerate() {
            let j = m.boundary_edges.iter().position(|f| f == e).unwrap();
            assert_eq!(
                r.tag_names[r.boundary_tags[i] as usize], m.tag_names[m.boundary_tags[j] as usize],
                "{format}: boundary tag of {e:?}"
            );
        }
        // Independent of the writer: the exact areas and the sides from the geometry.
        let a = region_areas(&r);
        assert!(
            (a[0] - 0.75).abs() < 1e-12 && (a[1] - 0.25).abs() < 1e-12,
            "{format}: {a:?}"
        );
        for e in &r.inner_edges {
            assert_eq!(e.left, left_by_geometry(&r, e), "{format}: {e:?}");
        }
    }
}

#[test]
fn every_format_reads_back_the_regions_and_inner_edges() {
    let m = with_regions();
    assert_eq!(m.inner_edges.len(), 19);
    round_trip(&m, "p1");
}

#[test]
fn six_node_meshes_keep_regions_and_inner_edge_midpoints() {
    let m = to_quadratic(&with_regions(), &square(), false);
    m.validate().unwrap();
    assert_eq!(m.regions, with_regions().regions);
    round_trip(&m, "p2");
}

#[test]
fn a_mesh_without_regions_reads_back_as_one_region() {
    let m = plain();
    let dir = temp_dir("plain");
    for format in READABLE {
        let path = dir.join(format!("m.{}", format.extension()));
        write_mesh(&path, &m, format).unwrap();
        let r = read_mesh(&path, format).unwrap();
        assert!(r.regions.is_empty(), "{format}");
        assert_eq!(r.region_names, vec!["domain".to_owned()], "{format}");
        assert!(r.inner_edges.is_empty(), "{format}");
    }
}

#[test]
fn gmsh_files_name_one_physical_surface_per_region_and_curves_for_interfaces() {
    let m = with_regions();
    let dir = temp_dir("msh");
    let path = dir.join("m.msh");
    write_mesh(&path, &m, Format::Msh41).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    let names: Vec<&str> = text
        .split("$PhysicalNames\n")
        .nth(1)
        .unwrap()
        .split("$EndPhysicalNames")
        .next()
        .unwrap()
        .lines()
        .skip(1)
        .collect();
    // Four sides, the interface and the crack (dimension 1), then the two regions.
    assert!(names.contains(&"1 5 \"interface\""), "{names:?}");
    assert!(names.contains(&"1 6 \"crack\""), "{names:?}");
    assert!(names.contains(&"2 7 \"matrix\""), "{names:?}");
    assert!(names.contains(&"2 8 \"inclusion\""), "{names:?}");
    // The inclusion's block (surface entity 2) has the triangles with their centroid inside.
    let inside = m
        .triangles
        .iter()
        .filter(|t| inside_sub_square(t.iter().map(|&v| m.points[v as usize]).sum::<DVec2>() / 3.0))
        .count();
    assert_eq!(inside, 32);
    assert!(
        text.contains(&format!("\n2 2 2 {inside}\n")),
        "no block of {inside} triangles"
    );
    // MSH 2.2: physical group 8 on exactly those triangles.
    write_mesh(&path, &m, Format::Msh22).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    let tagged = text
        .lines()
        .filter(|l| l.split(' ').nth(1) == Some("2") && l.split(' ').nth(3) == Some("8"))
        .count();
    assert_eq!(tagged, inside);
}

#[test]
fn matlab_has_the_pde_toolbox_subdomains() {
    let m = with_regions();
    let dir = temp_dir("m");
    let path = dir.join("m.m");
    write_mesh(&path, &m, Format::Matlab).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    let block = |name: &str| -> Vec<Vec<u32>> {
        text.split(&format!("\n{name} = [\n"))
            .nth(1)
            .unwrap_or_else(|| panic!("no {name}"))
            .split("];")
            .next()
            .unwrap()
            .lines()
            .map(|l| l.split(' ').map(|x| x.parse().unwrap()).collect())
            .collect()
    };
    let t = block("t");
    let tr = block("tr");
    for (tri, r) in t.iter().zip(&tr) {
        let c = tri.iter().map(|&v| m.points[v as usize - 1]).sum::<DVec2>() / 3.0;
        assert_eq!(r[0], 1 + u32::from(inside_sub_square(c)));
    }
    let ie = block("ie");
    let isd = block("isd");
    assert_eq!(ie.len(), 19);
    for (e, s) in ie.iter().zip(&isd) {
        let [a, b] = [e[0], e[1]].map(|v| m.points[v as usize - 1]);
        let on_crack = (a.y - 0.125).abs() < 1e-12 && (b.y - 0.125).abs() < 1e-12;
        if on_crack {
            assert_eq!(s, &vec![1, 1]);
        } else {
            let d = b - a;
            let left = (a + b) * 0.5 + DVec2::new(-d.y, d.x) * 0.01;
            let right = (a + b) * 0.5 - DVec2::new(-d.y, d.x) * 0.01;
            assert_eq!(s[0], 1 + u32::from(inside_sub_square(left)));
            assert_eq!(s[1], 1 + u32::from(inside_sub_square(right)));
        }
    }
    // Every boundary edge borders the matrix (subdomain 1).
    assert!(block("bsd").iter().all(|r| r == &vec![1]));
    assert!(text.contains("pde_t = [t(:, 1:3)'; tr'];"));
}

#[test]
fn triangle_files_carry_the_region_attribute_and_regional_points() {
    let m = with_regions();
    let dir = temp_dir("tri");
    write_mesh(&dir.join("m.node"), &m, Format::Triangle).unwrap();
    let ele = std::fs::read_to_string(dir.join("m.ele")).unwrap();
    let rows: Vec<Vec<f64>> = ele
        .lines()
        .filter(|l| !l.starts_with('#'))
        .map(|l| l.split_whitespace().map(|x| x.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows[0], vec![128.0, 3.0, 1.0]);
    for r in &rows[1..] {
        let c = r[1..4]
            .iter()
            .map(|&v| m.points[v as usize - 1])
            .sum::<DVec2>()
            / 3.0;
        assert_eq!(r[4], 1.0 + f64::from(u8::from(inside_sub_square(c))));
    }
    let poly = std::fs::read_to_string(dir.join("m.poly")).unwrap();
    let rows: Vec<Vec<f64>> = poly
        .lines()
        .filter(|l| !l.starts_with('#'))
        .map(|l| l.split_whitespace().map(|x| x.parse().unwrap()).collect())
        .collect();
    // Header, 32 boundary + 19 inner segments, no hole, two regional points.
    assert_eq!(rows[1], vec![51.0, 1.0]);
    assert_eq!(rows[53], vec![0.0]);
    assert_eq!(rows[54], vec![2.0]);
    for r in &rows[55..57] {
        let p = DVec2::new(r[1], r[2]);
        assert_eq!(r[3], 1.0 + f64::from(u8::from(inside_sub_square(p))));
    }
}

#[test]
fn svg_colours_by_region_with_a_legend() {
    let m = with_regions();
    let svg = kmg_core::io::svg_string(&m);
    assert!(svg.contains(">inclusion (32)</text>"), "legend");
    assert!(svg.contains(">matrix (96)</text>"), "legend");
    let fills = |c: &str| svg.matches(&format!("\" fill=\"{c}\"/>")).count();
    assert_eq!(fills("#ff7f0e"), 32);
    assert_eq!(fills("#1f77b4"), 96);
    assert!(svg.contains(
        "class=\"region\" x=\"850.0\" y=\"64.0\" width=\"14\" height=\"14\" fill=\"#ff7f0e\""
    ));
    assert!(svg.contains("id=\"inner-edges\""));
    // Without regions: coloured by quality as before (no region legend).
    assert!(!kmg_core::io::svg_string(&plain()).contains("regions</text>"));
}

#[test]
fn a_bad_inner_edge_is_refused_before_anything_is_written() {
    let mut m = with_regions();
    m.inner_edges.push(InnerEdge {
        nodes: [node(0, 0), node(2, 2)],
        tag: 0,
        left: 0,
        right: 0,
    });
    let dir = temp_dir("bad");
    for format in READABLE {
        let path = dir.join(format!("m.{}", format.extension()));
        let e = write_mesh(&path, &m, format).unwrap_err().to_string();
        assert!(e.contains("is not an edge of the mesh"), "{format}: {e}");
        assert!(!path.exists(), "{format}");
    }
    let mut m = with_regions();
    m.regions[5] = 2;
    let e = write_mesh(&dir.join("m.msh"), &m, Format::Msh41)
        .unwrap_err()
        .to_string();
    assert!(e.contains("triangle 5 is in region 2"), "{e}");
}

#[test]
fn a_json_file_with_a_region_past_its_names_is_refused() {
    let m = with_regions();
    let dir = temp_dir("json");
    let path = dir.join("m.json");
    write_mesh(&path, &m, Format::Json).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    let bad = text.replacen(
        "\"region_names\": [\"matrix\", \"inclusion\"]",
        "\"region_names\": [\"matrix\"]",
        1,
    );
    assert_ne!(bad, text);
    std::fs::write(&path, bad).unwrap();
    let e = read_mesh(&path, Format::Json).unwrap_err().to_string();
    assert!(e.contains("region 1"), "{e}");
}

#[test]
fn regions_without_interface_lines_read_back_with_their_interface() {
    // A file with the regions but no line between them (a Gmsh mesh of two physical surfaces
    // without a physical curve): the edges between the regions come back as inner edges.
    let mut m = with_regions();
    let crack = m.tag_names.iter().position(|n| n == "crack").unwrap() as u32;
    m.inner_edges.retain(|e| e.tag == crack);
    let dir = temp_dir("no-interface");
    for format in [Format::Msh22, Format::Msh41, Format::Vtu] {
        let path = dir.join(format!("m.{}", format.extension()));
        write_mesh(&path, &m, format).unwrap();
        let r = read_mesh(&path, format).unwrap();
        r.validate().unwrap_or_else(|e| panic!("{format}: {e}"));
        let iface: Vec<&InnerEdge> = r
            .inner_edges
            .iter()
            .filter(|e| r.tag_names[e.tag as usize] == "inclusion|matrix")
            .collect();
        assert_eq!(iface.len(), 16, "{format}");
        for e in iface {
            assert_eq!(e.left, left_by_geometry(&r, e), "{format}: {e:?}");
            assert_ne!(e.left, e.right, "{format}");
        }
    }
}
