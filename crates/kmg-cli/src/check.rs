//! `kmg check FILE`: load a mesh, check its invariants, report its quality.

use anyhow::{Context, bail};
use kmg_core::io::read_mesh;
use kmg_core::{Histogram, QualityStats};

use crate::{CheckArgs, Outcome, example_scene, pick_format};

/// `kmg check`.
pub fn run(args: &CheckArgs) -> anyhow::Result<Outcome> {
    let format = pick_format(&args.file, args.format.as_deref())?;
    if !format.can_read() {
        bail!(
            "{}: {format} files cannot be read back as meshes",
            args.file.display()
        );
    }
    let mut scene = args.example.as_deref().map(example_scene).transpose()?;
    if let Some(path) = &args.scene {
        let mut file = kmg_core::scene_file::load(path)
            .with_context(|| format!("--scene {}", path.display()))?;
        if let Some(h0) = args.h0 {
            if !(h0.is_finite() && h0 > 0.0) {
                bail!("--h0 must be a positive finite number, got {h0}");
            }
            file.h0 = h0;
        }
        scene = Some(
            file.to_scene()
                .with_context(|| format!("--scene {}", path.display()))?,
        );
    }
    if args.curved && scene.is_none() {
        bail!("--curved needs --example NAME or --scene FILE (the geometry to check against)");
    }
    let mut mesh = read_mesh(&args.file, format).context("cannot read the mesh")?;
    // Most formats do not store which nodes are fixed; `kmg mesh` writes them first, in order.
    let mut restored = false;
    if let Some(s) = &scene {
        let k = s.fixed.len();
        if mesh.n_fixed == 0 && k > 0 && mesh.points.len() >= k && mesh.points[..k] == s.fixed[..] {
            mesh.n_fixed = k;
            restored = true;
        }
    }
    // Lists whose indices are out of range: say so before anything indexes with them.
    if let Err(e) = mesh.check_indices() {
        bail!("{}: {e}", args.file.display());
    }
    let q = mesh.qualities();
    let stats = QualityStats::of(&q);
    let nc = mesh.corner_count();
    out!("file            {} ({format})", args.file.display());
    out!(
        "nodes           {} ({} corners, {} midpoints)",
        mesh.points.len(),
        nc,
        mesh.points.len() - nc
    );
    out!(
        "triangles       {} ({}-node)",
        mesh.triangles.len(),
        if mesh.order() == 2 { 6 } else { 3 }
    );
    out!("edges           {}", mesh.edges.len());
    out!(
        "boundary        {} edges, {} nodes, tags: {}",
        mesh.boundary_edges.len(),
        mesh.boundary_nodes.len(),
        mesh.tag_names.join(", ")
    );
    out!(
        "fixed points    {}{}",
        mesh.n_fixed,
        if restored {
            " (the example's, found as the first nodes)"
        } else {
            ""
        }
    );
    let areas = mesh.areas();
    let area: f64 = areas.iter().sum();
    out!("area            {area:.9}");
    out!(
        "quality         q_min {:.4}  q_mean {:.4}  below 0.5: {}",
        stats.q_min,
        stats.q_mean,
        QualityStats::count_below(&q, 0.5)
    );
    let hist = Histogram::new(&q, 10);
    let line: Vec<String> = hist
        .counts
        .iter()
        .enumerate()
        .map(|(i, c)| format!("{:.1}:{c}", hist.bin_start(i)))
        .collect();
    out!("histogram       {}", line.join(" "));
    // Regions: each region's triangles, area and quality; validate checks conformity.
    for line in kmg_core::regions::region_lines(&mesh) {
        out!("{line}");
    }
    let verdict = match &scene {
        Some(s) => mesh
            .validate_on(&*s.geometry, &s.fixed, args.curved)
            .and_then(|()| {
                s.regions
                    .as_deref()
                    .map_or(Ok(()), |r| mesh.validate_regions_on(r))
            }),
        None => mesh.validate(),
    };
    match verdict {
        Ok(()) => {
            if let Some(path) = &args.size {
                size_report(&mesh, path)?;
            }
            out!(
                "invariants      ok (V - E + F = {}, {} boundary loops, {} component{}{})",
                nc as i64 - mesh.edges.len() as i64 + mesh.triangles.len() as i64,
                mesh.boundary_loops(),
                mesh.components(),
                if mesh.components() == 1 { "" } else { "s" },
                match (&args.example, &args.scene) {
                    (Some(name), _) => format!("; on the geometry of {name}"),
                    (_, Some(path)) =>
                        format!("; on the geometry and regions of {}", path.display()),
                    _ => String::new(),
                }
            );
            Ok(Outcome::Done)
        }
        Err(e) => bail!("{}: {e}", args.file.display()),
    }
}

/// `kmg check --size SCENE_FILE`: the scene's estimate beside the mesh's node count, and the
/// achieved over asked edge lengths (the asked size is the scene's as meshed, before any
/// refinement).
fn size_report(mesh: &kmg_core::Mesh, path: &std::path::Path) -> anyhow::Result<()> {
    let file = kmg_core::scene_file::load(path)
        .with_context(|| format!("cannot read the scene file {}", path.display()))?;
    let scene = file
        .to_scene()
        .with_context(|| format!("invalid scene file {}", path.display()))?;
    let e = kmg_core::size::estimate(&scene).context("--size: cannot estimate the size")?;
    out!(
        "estimate        {:.0} nodes asked by {}, {} in the mesh ({:.2}x)",
        e.nodes,
        path.display(),
        mesh.corner_count(),
        mesh.corner_count() as f64 / e.nodes
    );
    match kmg_core::size::achieved(mesh, &scene).context("--size")? {
        Some(f) => out!("size            {}", crate::mesh_cmd::fidelity_text(&f)),
        None => out!("size            no interior edge to measure"),
    }
    Ok(())
}
