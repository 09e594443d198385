//! Writes the holes mesh of the paper, 3-node and 6-node, in every format into a folder, with
//! a `manifest.json` of what each file holds, for `tests/readers/check_exports.py` to check
//! with real readers (meshio, gmsh, Octave); and a mesh with regions, 3-node and 6-node: the
//! unit square as an 8 × 8 grid of triangle pairs whose triangles in the sub-square
//! [1/4, 3/4]² are region "inclusion" (area 1/4) and the rest "matrix" (3/4), the grid edges
//! on the sub-square's border the interface "interface" and three grid edges at y = 1/8 the
//! embedded curve "crack" (conforming by construction, so the areas are exact).
//!
//! ```text
//! cargo run -p kmg-core --example export_samples -- OUT_DIR
//! ```

use std::path::PathBuf;

use kmg_core::geometry::Shape;
use kmg_core::io::{Format, write_mesh};
use kmg_core::{DVec2, InnerEdge, Mesh, examples, generate, to_quadratic};

/// The sub-square grid mesh with its regions (see the module documentation).
fn regions_sample() -> Mesh {
    const N: usize = 8;
    let node = |i: usize, j: usize| (j * (N + 1) + i) as u32;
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
    m.assign_tags(&Shape::rectangle(0.0, 1.0, 0.0, 1.0).named("box"));
    let interface = m.tag_names.len() as u32;
    m.tag_names.push("interface".into());
    m.tag_names.push("crack".into());
    m.region_names = vec!["matrix".into(), "inclusion".into()];
    m.regions = m
        .triangles
        .iter()
        .map(|t| {
            let c = t.iter().map(|&v| m.points[v as usize]).sum::<DVec2>() / 3.0;
            u32::from(c.x > 0.25 && c.x < 0.75 && c.y > 0.25 && c.y < 0.75)
        })
        .collect();
    let edge = |a: u32, b: u32, tag: u32, left: u32| InnerEdge {
        nodes: [a, b],
        tag,
        left,
        right: 0,
    };
    for k in 2..6 {
        m.inner_edges
            .push(edge(node(k, 2), node(k + 1, 2), interface, 1));
        m.inner_edges
            .push(edge(node(6, k), node(6, k + 1), interface, 1));
        m.inner_edges
            .push(edge(node(k + 1, 6), node(k, 6), interface, 1));
        m.inner_edges
            .push(edge(node(2, k + 1), node(2, k), interface, 1));
    }
    for i in 1..4 {
        m.inner_edges
            .push(edge(node(i, 1), node(i + 1, 1), interface + 1, 0));
    }
    m.inner_edges.sort_by_key(|e| e.nodes);
    m
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let Some(out) = std::env::args_os().nth(1).map(PathBuf::from) else {
        return Err("usage: export_samples OUT_DIR".into());
    };
    std::fs::create_dir_all(&out)?;
    let scene = examples::scene("holes").ok_or("no holes example")?;
    let geometry = scene.geometry.clone();
    let p1 = generate(scene)?.mesh;
    let p2 = to_quadratic(&p1, &*geometry, false);
    let r1 = regions_sample();
    let r2 = to_quadratic(&r1, &Shape::rectangle(0.0, 1.0, 0.0, 1.0), false);
    let mut manifest = Vec::new();
    for (label, mesh) in [
        ("holes-p1", &p1),
        ("holes-p2", &p2),
        ("regions-p1", &r1),
        ("regions-p2", &r2),
    ] {
        mesh.validate()?;
        let mut files = serde_json::Map::new();
        for format in Format::ALL {
            let name = match format {
                Format::Msh22 => format!("{label}-v22.msh"),
                Format::Msh41Binary => format!("{label}-v41-binary.msh"),
                Format::Msh22Binary => format!("{label}-v22-binary.msh"),
                Format::Triangle => label.to_owned(),
                _ => format!("{label}.{}", format.extension()),
            };
            let written = write_mesh(&out.join(&name), mesh, format)?;
            let names: Vec<String> = written
                .iter()
                .filter_map(|p| p.file_name().map(|n| n.to_string_lossy().into_owned()))
                .collect();
            files.insert(format.name().to_owned(), names.into());
        }
        let mut per_tag = vec![0usize; mesh.tag_names.len()];
        for &t in &mesh.boundary_tags {
            per_tag[t as usize] += 1;
        }
        let stats = mesh.quality_stats();
        let mut region_triangles = vec![0usize; mesh.region_names.len()];
        let mut region_areas = vec![0.0f64; mesh.region_names.len()];
        for (t, a) in mesh.areas().iter().enumerate() {
            region_triangles[mesh.region_of(t) as usize] += 1;
            region_areas[mesh.region_of(t) as usize] += a;
        }
        let mut inner_per_tag = vec![0usize; mesh.tag_names.len()];
        for e in &mesh.inner_edges {
            inner_per_tag[e.tag as usize] += 1;
        }
        let regions = (!mesh.regions.is_empty()).then(|| {
            serde_json::json!({
                "region_names": mesh.region_names,
                "triangles_per_region": region_triangles,
                "area_per_region": region_areas,
                "inner_edges": mesh.inner_edges.len(),
                "inner_edges_per_tag": inner_per_tag,
            })
        });
        manifest.push(serde_json::json!({
            "regions": regions,
            "label": label,
            "order": mesh.order(),
            "nodes": mesh.points.len(),
            "triangles": mesh.triangles.len(),
            "boundary_edges": mesh.boundary_edges.len(),
            "boundary_nodes": mesh.boundary_nodes.len(),
            "n_fixed": mesh.n_fixed,
            "tag_names": mesh.tag_names,
            "edges_per_tag": per_tag,
            "q_min": stats.q_min,
            "files": files,
        }));
        println!(
            "{label}: {} nodes, {} triangles, {} boundary edges",
            mesh.points.len(),
            mesh.triangles.len(),
            mesh.boundary_edges.len()
        );
    }
    std::fs::write(
        out.join("manifest.json"),
        serde_json::to_string_pretty(&manifest)?,
    )?;
    Ok(())
}
