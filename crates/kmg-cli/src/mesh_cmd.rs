//! `kmg mesh`: scene → mesher → refinement → 6-node conversion → files and statistics.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, bail};
use kmg_core::io::Format;
use kmg_core::output::{self, Output, OutputError, RunReport, Stage};
use kmg_core::size::SizeWarning;
use kmg_core::{
    ForceLaw, Mesh, Mesher, Parallelism, RunStats, Scene, Schedule, SizeFunction, StepEvent,
};

use crate::progress::Progress;
use crate::{MeshArgs, Outcome, example_scene, pick_format};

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
    /// The files written.
    pub files: Vec<PathBuf>,
    /// Achieved over asked edge length of the mesh before refinement.
    pub size_fidelity: Option<kmg_core::size::SizeFidelity>,
}

impl Run {
    /// Meshing, refinement and conversion time (no file output).
    pub fn seconds(&self) -> f64 {
        self.mesh_seconds + self.refine_seconds.iter().sum::<f64>() + self.quadratic_seconds
    }
}

/// Meshes `scene`, then refines, converts to order 2 and writes as `output` says (the core's
/// one pipeline, [`kmg_core::output::produce`]); with `measure_size`, the achieved over asked
/// edge lengths of the mesh before refinement ([`Run::size_fidelity`]).
pub fn generate(
    scene: Scene,
    output: &Output,
    progress: &mut Progress,
    label: &str,
    measure_size: bool,
) -> anyhow::Result<Run> {
    // A count no mesh can be refined by (4^levels alone is past the limit, from one triangle)
    // is refused before meshing, in constant time.
    let (levels, max) = (output.refine, output.max_triangles);
    if 4u64.saturating_pow(levels) > max {
        bail!(
            "--refine {levels} multiplies the triangles by 4^{levels}, past the limit of \
             {max} triangles from a single one; use fewer refinements (at most {})",
            max.max(1).ilog(4)
        );
    }
    let geometry = scene.geometry.clone();
    let regions = scene.regions.clone();
    let asked = measure_size.then(|| scene.clone());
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
    let result = mesher.into_result().context("meshing failed")?;
    let mesh_seconds = t0.elapsed().as_secs_f64();
    let base_nodes = result.mesh.points.len();
    let size_fidelity = match &asked {
        Some(s) => kmg_core::size::achieved(&result.mesh, s).context("the achieved sizes")?,
        None => None,
    };
    let levels = output.refine;
    // Interfaces and curves: their refined and 6-node midpoints go onto the curves.
    let curves = regions
        .as_deref()
        .map(|r| r.curves_for(&result.mesh.tag_names));
    let curves = curves
        .as_ref()
        .map(|c| c as &dyn kmg_core::refine::InnerCurves);
    let produced = output::produce_on(result.mesh, &*geometry, curves, output, &mut |stage| {
        match stage {
            Stage::Refining {
                level,
                levels,
                nodes,
            } => {
                progress.stage(&format!(
                    "{label}: refinement {level}/{levels} ({nodes} nodes)"
                ));
            }
            Stage::Quadratic => progress.stage(&format!("{label}: 6-node triangles")),
            Stage::Writing(path) => {
                progress.stage(&format!("{label}: writing {}", path.display()));
            }
        }
        true
    })
    .map_err(|e| match e {
        OutputError::Write(e) => anyhow::Error::new(e).context("cannot write the mesh"),
        OutputError::QuadraticMemory(e) => anyhow::Error::new(e).context("--order 2"),
        e => anyhow::Error::new(e).context(format!("--refine {levels}")),
    })?;
    progress.finish();
    Ok(Run {
        mesh: produced.mesh,
        base_nodes,
        stats: result.stats,
        converged: result.converged,
        mesh_seconds,
        refine_seconds: produced.refine_seconds,
        quadratic_seconds: produced.quadratic_seconds,
        files: produced.files,
        size_fidelity,
    })
}

/// Achieved over asked edge length, in words.
pub fn fidelity_text(f: &kmg_core::size::SizeFidelity) -> String {
    format!(
        "achieved/asked edge length: median {:.3}, 5 % {:.3}, 95 % {:.3} ({} interior edges)",
        f.median, f.q05, f.q95, f.edges
    )
}

/// The scene named by the arguments with the overrides applied, its label, and the
/// refinement levels and element order to use.
fn scene_of(args: &MeshArgs) -> anyhow::Result<(Scene, String, u32, u8, Vec<SizeWarning>)> {
    let mut warnings = Vec::new();
    let mut h0_in_file = false;
    let (mut scene, label, refine, order) = match (&args.scene, &args.example) {
        (Some(_), Some(_)) => bail!("give either SCENE_FILE or --example NAME, not both"),
        (None, None) => bail!("give a SCENE_FILE or --example NAME (see `kmg examples`)"),
        (None, Some(name)) => (example_scene(name)?, name.clone(), 0, 1),
        (Some(path), None) => {
            let mut file = kmg_core::scene_file::load(path)
                .with_context(|| format!("cannot read the scene file {}", path.display()))?;
            // With size objects the mesher's h0 is the finest length asked, and regions and
            // curves sample their chains at the edge length: --h0 is the file's h0 (the
            // largest edge), and the scene is built from it.
            if let Some(h0) = args.h0
                && file.depends_on_h0()
                && h0.is_finite()
                && h0 > 0.0
            {
                file.h0 = h0;
                h0_in_file = true;
            }
            let scene = file
                .to_scene()
                .with_context(|| format!("invalid scene file {}", path.display()))?;
            warnings = file
                .size_warnings()
                .with_context(|| format!("invalid scene file {}", path.display()))?;
            let label = path
                .file_stem()
                .map_or_else(|| "scene".to_owned(), |s| s.to_string_lossy().into_owned());
            (scene, label, file.refine, file.order)
        }
    };
    let refine = args.refine.unwrap_or(refine);
    let order = args.order.unwrap_or(order);
    if order != 1 && order != 2 {
        bail!("the element order must be 1 or 2, got {order}");
    }
    if let Some(h0) = args.h0 {
        if !(h0.is_finite() && h0 > 0.0) {
            bail!("--h0 must be a positive finite number, got {h0}");
        }
        let grid = kmg_core::scene_file::grid_estimate(h0, scene.bbox);
        if !(grid < kmg_core::scene_file::GRID_OVERFLOW_GUARD) {
            bail!(
                "--h0 {h0} over the bounding box min {:?} max {:?} gives about {grid:e} grid \
                 points, far more than the mesher takes; use a larger h0 and --refine",
                scene.bbox.min,
                scene.bbox.max
            );
        }
        if !h0_in_file {
            scene = scene.with_h0(h0);
        }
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
    if let Some(schedule) = args.schedule {
        scene.params.schedule = match schedule {
            crate::ScheduleArg::Multilevel => Schedule::Multilevel,
            crate::ScheduleArg::Paper => Schedule::Paper,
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
    Ok((scene, label, refine, order, warnings))
}

/// `kmg mesh --estimate`'s report.
fn estimate_text(label: &str, e: &kmg_core::size::Estimate) -> String {
    format!(
        "{label}: about {:.0} nodes and {:.0} triangles expected (area {:.6}, edges from {:.4e} to {:.4e}); \
         the mesher's start grid: {} points, {} (limit: {})",
        e.nodes,
        e.triangles,
        e.area,
        e.h_min,
        e.h_max,
        e.grid_points,
        kmg_core::limits::mib(e.memory_bytes.min(u64::MAX as f64) as u64),
        e.memory_limit
            .map_or_else(|| "none known".to_owned(), kmg_core::limits::mib)
    )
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
    let (scene, label, levels, order, warnings) = scene_of(args)?;
    for w in &warnings {
        err!("warning: {w}");
    }
    let estimate = kmg_core::size::estimate(&scene).context("cannot estimate the size")?;
    if args.estimate {
        out!("{}", estimate_text(&label, &estimate));
        return Ok(Outcome::Done);
    }
    if args.curved && order != 2 {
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
        if let (Some(out), Some(format)) = (&args.output, format) {
            for file in kmg_core::io::output_paths(out, format) {
                if same_file(&file, path) {
                    bail!(
                        "-o {} and --stats-json {} name the same file {}: the statistics would \
                         replace the mesh; give them different names",
                        out.display(),
                        path.display(),
                        file.display()
                    );
                }
            }
        }
    }
    let par = if args.sequential {
        Parallelism::Sequential
    } else {
        Parallelism::Rayon
    };
    let h0 = scene.h0;
    let seed = scene.params.seed;
    let q_min_asked = scene.params.q_min;
    let curved = scene.params.curved_midpoints;
    let mut progress = Progress::new(args.quiet);
    let output = Output {
        refine: levels,
        order,
        curved,
        parallelism: par,
        file: args.output.clone().zip(format),
        ..Output::default()
    };
    let run = generate(scene, &output, &mut progress, &label, true)?;
    let mesh = &run.mesh;
    let q = mesh.quality_stats();
    let files = &run.files;
    if let Some(path) = &args.stats_json {
        let report = RunReport {
            scene: Some(label.clone()),
            h0: Some(h0),
            seed: Some(seed),
            base_nodes: Some(run.base_nodes),
            seconds: Some(run.seconds()),
            mesh_seconds: Some(run.mesh_seconds),
            refine_seconds: Some(run.refine_seconds.clone()),
            quadratic_seconds: Some(run.quadratic_seconds),
            refinements: Some(levels),
            curved: curved && mesh.order() == 2,
            format: format.map(|f| f.name().to_owned()),
            files: files.iter().map(|p| p.display().to_string()).collect(),
            estimate: Some(estimate.clone()),
            size_fidelity: run.size_fidelity.clone(),
            ..RunReport::new(mesh, &run.stats, run.converged)
        };
        kmg_core::io::write_bytes(path, format!("{}\n", report.to_json()).as_bytes())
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
            if levels > 0 {
                format!(", {levels} refinements")
            } else {
                String::new()
            },
            run.seconds(),
        );
        for line in kmg_core::regions::region_lines(mesh) {
            out!("{line}");
        }
        if let Some(f) = &run.size_fidelity {
            out!(
                "{label}: {}; {:.0} nodes estimated",
                fidelity_text(f),
                estimate.nodes
            );
        }
    }
    if !run.stats.sharp_corners.is_empty() {
        err!(
            "note: {} fixed corner(s) sharper than q_min allows, their triangles accepted from {} of the best: {}",
            run.stats.sharp_corners.len(),
            kmg_core::mesher::corner_bound::ACCEPT_FRACTION,
            run.stats
                .sharp_corners
                .iter()
                .map(|c| format!(
                    "({}, {}) at {:.2}° allows q <= {:.3}",
                    c.x, c.y, c.angle_deg, c.bound
                ))
                .collect::<Vec<_>>()
                .join("; ")
        );
    }
    if run.converged {
        Ok(Outcome::Done)
    } else {
        let kept = if files.is_empty() {
            "it is returned as it is"
        } else {
            "it was written as it is"
        };
        if run.stats.q_min_not_reached {
            err!(
                "warning: q_min {} was not reached: Step 5's repairs stopped after removing a seventh of the nodes (q_min of the mesh {:.3}, {} iterations); {kept}",
                q_min_asked,
                q.q_min,
                run.stats.iterations,
            );
        } else {
            err!(
                "warning: the mesh did not converge within {} iterations (q_min {:.3}); {kept}",
                run.stats.iterations,
                q.q_min,
            );
        }
        Ok(Outcome::NotConverged)
    }
}

/// Whether `a` and `b` are the same file: the same device and inode when both exist (so
/// different spellings, `./x`, `dir/../x`, hard and symbolic links all count), else the same
/// folder (resolved) and name.
fn same_file(a: &Path, b: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    if let (Ok(x), Ok(y)) = (std::fs::metadata(a), std::fs::metadata(b)) {
        return x.dev() == y.dev() && x.ino() == y.ino();
    }
    let resolved = |p: &Path| -> Option<PathBuf> {
        // A dangling symbolic link names the file it would create.
        let p = match std::fs::read_link(p) {
            Ok(target) => p.parent().map_or(target.clone(), |d| d.join(target)),
            Err(_) => p.to_owned(),
        };
        let folder = match p.parent() {
            Some(d) if !d.as_os_str().is_empty() => d.to_owned(),
            _ => PathBuf::from("."),
        };
        Some(std::fs::canonicalize(folder).ok()?.join(p.file_name()?))
    };
    match (resolved(a), resolved(b)) {
        (Some(x), Some(y)) => x == y,
        _ => a == b,
    }
}
