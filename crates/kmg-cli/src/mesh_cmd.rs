//! `kmg mesh`: scene → mesher → refinement → 6-node conversion → files and statistics.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, bail};
use kmg_core::io::{Format, write_mesh};
use kmg_core::{ForceLaw, Mesh, Mesher, Parallelism, RunStats, Scene, SizeFunction, StepEvent};

use crate::progress::Progress;
use crate::{MeshArgs, Outcome, example_scene, pick_format};

/// Refuse refinements that would produce more triangles than this (about 56 bytes each).
const MAX_TRIANGLES: u64 = 150_000_000;

/// What a run produced, with its timings.
pub struct Run {
    /// The final mesh (refined, 6-node if asked).
    pub mesh: Mesh,
    /// Nodes before refinement.
    pub base_nodes: usize,
    /// The mesher's counters.
    pub stats: RunStats,
    /// Whether the mesher converged.
    pub converged: bool,
    /// Seconds in the mesher.
    pub mesh_seconds: f64,
    /// Seconds of each refinement level.
    pub refine_seconds: Vec<f64>,
    /// Seconds of the 6-node conversion.
    pub quadratic_seconds: f64,
}

impl Run {
    /// Meshing, refinement and conversion time (no file output).
    pub fn seconds(&self) -> f64 {
        self.mesh_seconds + self.refine_seconds.iter().sum::<f64>() + self.quadratic_seconds
    }
}

/// Meshes `scene`, refines `levels` times and converts to order 2 if asked.
pub fn generate(
    scene: Scene,
    levels: u32,
    order: u8,
    curved: bool,
    par: Parallelism,
    progress: &mut Progress,
    label: &str,
) -> anyhow::Result<Run> {
    let geometry = scene.geometry.clone();
    let t0 = Instant::now();
    let mut mesher = Mesher::new(scene).context("cannot start the mesher")?;
    loop {
        let event = mesher.step().context("meshing failed")?;
        progress.update(
            mesher.iteration(),
            mesher.points().len(),
            mesher.last_tolp(),
            label,
        );
        if event.is_final() {
            debug_assert!(matches!(
                event,
                StepEvent::Converged | StepEvent::IterationLimit
            ));
            break;
        }
    }
    let result = mesher.result().context("meshing failed")?;
    let mesh_seconds = t0.elapsed().as_secs_f64();
    let base_nodes = result.mesh.points.len();
    let estimate = (result.mesh.triangles.len() as u64).saturating_mul(4u64.saturating_pow(levels));
    if estimate > MAX_TRIANGLES {
        bail!(
            "--refine {levels} would make about {estimate} triangles from {} (limit {MAX_TRIANGLES}, \
             some {} GiB of memory); use fewer refinements or a larger h0",
            result.mesh.triangles.len(),
            estimate.saturating_mul(56) >> 30
        );
    }
    let mut mesh = result.mesh;
    let mut refine_seconds = Vec::new();
    for level in 1..=levels {
        progress.stage(&format!(
            "{label}: refinement {level}/{levels} ({} nodes)",
            mesh.points.len()
        ));
        let t = Instant::now();
        mesh = kmg_core::refine(&mesh, &*geometry, 1, par);
        refine_seconds.push(t.elapsed().as_secs_f64());
    }
    let mut quadratic_seconds = 0.0;
    if order == 2 {
        let t = Instant::now();
        mesh = kmg_core::to_quadratic(&mesh, &*geometry, curved);
        quadratic_seconds = t.elapsed().as_secs_f64();
    }
    progress.finish();
    Ok(Run {
        mesh,
        base_nodes,
        stats: result.stats,
        converged: result.converged,
        mesh_seconds,
        refine_seconds,
        quadratic_seconds,
    })
}

/// The scene named by the arguments, with the overrides applied.
fn scene_of(args: &MeshArgs) -> anyhow::Result<(Scene, String)> {
    let (mut scene, label) = match (&args.scene, &args.example) {
        (Some(_), Some(_)) => bail!("give either SCENE_FILE or --example NAME, not both"),
        (None, None) => bail!("give a SCENE_FILE or --example NAME (see `kmg examples`)"),
        (None, Some(name)) => (example_scene(name)?, name.clone()),
        (Some(path), None) => bail!(
            "{}: scene files are not supported yet; use --example NAME (see `kmg examples`)",
            path.display()
        ),
    };
    if let Some(h0) = args.h0 {
        if !(h0.is_finite() && h0 > 0.0) {
            bail!("--h0 must be a positive finite number, got {h0}");
        }
        scene = scene.with_h0(h0);
    }
    if let Some(seed) = args.seed {
        scene.params.seed = seed;
    }
    if let Some(q) = args.qmin {
        if !(q.is_finite() && (0.0..1.0).contains(&q)) {
            bail!("--qmin must be in [0, 1), got {q}");
        }
        scene.params.q_min = q;
    }
    if let Some(force) = args.force {
        scene.params.force = match force {
            crate::Force::BossenHeckbert => ForceLaw::BossenHeckbert,
            crate::Force::PerssonStrang => ForceLaw::PerssonStrang,
        };
    }
    if let Some(n) = args.iter_max {
        scene.params.iter_max = n;
    }
    if let Some(alpha) = args.alpha {
        if !(alpha.is_finite() && alpha > 0.0) {
            bail!("--alpha must be a positive finite number, got {alpha}");
        }
        match &mut scene.size {
            SizeFunction::Geometric { alpha: a } => *a = alpha,
            _ => bail!(
                "--alpha applies only to the geometry-based size function; {label} uses {:?}",
                scene.size
            ),
        }
    }
    if args.curved {
        scene.params.curved_midpoints = true;
    }
    Ok((scene, label))
}

/// Checks that the folder of `path` exists, so a long run does not fail at the end.
fn check_folder(path: &Path, what: &str) -> anyhow::Result<()> {
    let folder = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    if !folder.is_dir() {
        bail!(
            "{what} {}: the folder {} does not exist",
            path.display(),
            folder.display()
        );
    }
    if path.is_dir() {
        bail!("{what} {} is a folder", path.display());
    }
    Ok(())
}

/// `kmg mesh`.
pub fn run(args: &MeshArgs) -> anyhow::Result<Outcome> {
    let (scene, label) = scene_of(args)?;
    if args.curved && args.order != 2 {
        bail!("--curved applies to 6-node meshes only: add --order 2");
    }
    let format = match &args.output {
        Some(out) => {
            let f = pick_format(out, args.format.as_deref())?;
            check_folder(out, "output")?;
            Some(f)
        }
        None => {
            if let Some(name) = &args.format {
                Format::from_name(name).with_context(|| format!("unknown --format {name:?}"))?;
                bail!("--format needs an output file: add -o OUT");
            }
            None
        }
    };
    if let Some(path) = &args.stats_json {
        check_folder(path, "--stats-json")?;
    }
    let par = if args.sequential {
        Parallelism::Sequential
    } else {
        Parallelism::Rayon
    };
    let h0 = scene.h0;
    let seed = scene.params.seed;
    let curved = scene.params.curved_midpoints;
    let mut progress = Progress::new(args.quiet);
    let run = generate(
        scene,
        args.refine,
        args.order,
        curved,
        par,
        &mut progress,
        &label,
    )?;
    let mesh = &run.mesh;
    let q = mesh.quality_stats();
    let mut files: Vec<PathBuf> = Vec::new();
    if let (Some(out), Some(format)) = (&args.output, format) {
        progress.stage(&format!("{label}: writing {}", out.display()));
        files = write_mesh(out, mesh, format).context("cannot write the mesh")?;
        progress.finish();
    }
    if let Some(path) = &args.stats_json {
        let stats = serde_json::json!({
            "scene": label,
            "h0": h0,
            "seed": seed,
            "nodes": mesh.points.len(),
            "corner_nodes": mesh.corner_count(),
            "base_nodes": run.base_nodes,
            "triangles": mesh.triangles.len(),
            "edges": mesh.edges.len(),
            "boundary_edges": mesh.boundary_edges.len(),
            "boundary_nodes": mesh.boundary_nodes.len(),
            "iterations": run.stats.iterations,
            "retriangulations": run.stats.retriangulations,
            "quality_fixes": run.stats.quality_fixes,
            "splits": run.stats.splits,
            "converged": run.converged,
            "q_min": q.q_min,
            "q_mean": q.q_mean,
            "seconds": run.seconds(),
            "mesh_seconds": run.mesh_seconds,
            "refine_seconds": run.refine_seconds,
            "quadratic_seconds": run.quadratic_seconds,
            "refinements": args.refine,
            "order": mesh.order(),
            "curved": curved && mesh.order() == 2,
            "format": format.map(|f| f.name()),
            "files": files.iter().map(|p| p.display().to_string()).collect::<Vec<_>>(),
        });
        let text = serde_json::to_string_pretty(&stats).context("cannot format statistics")?;
        write_atomic(path, format!("{text}\n").as_bytes())
            .with_context(|| format!("cannot write --stats-json {}", path.display()))?;
    }
    if !args.quiet {
        let wrote = if files.is_empty() {
            String::new()
        } else {
            format!(
                "; wrote {}",
                files
                    .iter()
                    .map(|p| p.display().to_string())
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        };
        out!(
            "{label}: {} nodes, {} triangles ({}-node), {} boundary edges, q_min {:.3}, q_mean {:.3}, \
             {} iterations, {}{}, {:.3} s{wrote}",
            mesh.points.len(),
            mesh.triangles.len(),
            if mesh.order() == 2 { 6 } else { 3 },
            mesh.boundary_edges.len(),
            q.q_min,
            q.q_mean,
            run.stats.iterations,
            if run.converged {
                "converged"
            } else {
                "not converged"
            },
            if args.refine > 0 {
                format!(", {} refinements", args.refine)
            } else {
                String::new()
            },
            run.seconds(),
        );
    }
    if run.converged {
        Ok(Outcome::Done)
    } else {
        err!(
            "warning: the mesh did not converge within {} iterations (q_min {:.3}); {}",
            run.stats.iterations,
            q.q_min,
            if files.is_empty() {
                "it is returned as it is"
            } else {
                "it was written as it is"
            }
        );
        Ok(Outcome::NotConverged)
    }
}

/// Writes `bytes` to a temporary file beside `path` and renames it over `path`.
fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let name = path.file_name().map_or_else(
        || std::ffi::OsString::from("stats"),
        std::ffi::OsStr::to_os_string,
    );
    let mut temp_name = std::ffi::OsString::from(".");
    temp_name.push(&name);
    temp_name.push(format!(".{}.tmp", std::process::id()));
    let temp = path.with_file_name(temp_name);
    let result = std::fs::write(&temp, bytes).and_then(|()| std::fs::rename(&temp, path));
    if result.is_err() {
        let _ = std::fs::remove_file(&temp);
    }
    result
}
