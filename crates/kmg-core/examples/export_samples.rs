//! Writes the holes mesh of the paper, 3-node and 6-node, in every format into a folder, with
//! a `manifest.json` of what each file holds, for `tests/readers/check_exports.py` to check
//! with real readers (meshio, gmsh, Octave).
//!
//! ```text
//! cargo run -p kmg-core --example export_samples -- OUT_DIR
//! ```

use std::path::PathBuf;

use kmg_core::io::{Format, write_mesh};
use kmg_core::{examples, generate, to_quadratic};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let Some(out) = std::env::args_os().nth(1).map(PathBuf::from) else {
        return Err("usage: export_samples OUT_DIR".into());
    };
    std::fs::create_dir_all(&out)?;
    let scene = examples::scene("holes").ok_or("no holes example")?;
    let geometry = scene.geometry.clone();
    let p1 = generate(scene)?.mesh;
    let p2 = to_quadratic(&p1, &*geometry, false);
    let mut manifest = Vec::new();
    for (label, mesh) in [("holes-p1", &p1), ("holes-p2", &p2)] {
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
        manifest.push(serde_json::json!({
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
