//! `kmg bench`: the paper's Tables 5, 6, 8 and 9 and its three geometry-based cases, rerun
//! and printed beside the paper's figures (MATLAB 7.6 on a 2.67 GHz Xeon).

use std::time::Instant;

use anyhow::{Context, bail};
use kmg_core::output::Output;
use kmg_core::{Parallelism, Scene, Schedule, SizeFunction};

use crate::mesh_cmd::{Run, generate};
use crate::progress::Progress;
use crate::{BenchArgs, Outcome, example_scene};

/// One row of the paper: N, iterations, seconds, q_min (None where the paper gives none).
struct Paper {
    n: usize,
    iter: Option<usize>,
    seconds: Option<f64>,
    q_min: f64,
}

const fn paper(n: usize, iter: usize, seconds: f64, q_min: f64) -> Paper {
    Paper {
        n,
        iter: Some(iter),
        seconds: Some(seconds),
        q_min,
    }
}

/// Table 5: ten runs, all alike (uniform size: the rejection step keeps every point).
const TABLE5: Paper = paper(364, 203, 0.25, 0.51);

/// Table 6, runs 1 to 10.
const TABLE6: [Paper; 10] = [
    paper(613, 451, 0.94, 0.56),
    paper(613, 272, 0.59, 0.78),
    paper(602, 327, 0.66, 0.72),
    paper(586, 259, 0.60, 0.64),
    paper(580, 230, 0.51, 0.71),
    paper(599, 492, 0.92, 0.69),
    paper(599, 305, 0.66, 0.74),
    paper(581, 352, 0.71, 0.73),
    paper(613, 506, 1.08, 0.64),
    paper(591, 352, 0.65, 0.72),
];

/// Table 8, h0 = 0.05 / 2^k for k = 0..=5.
const TABLE8: [Paper; 6] = [
    paper(129, 270, 0.94, 0.71),
    paper(479, 404, 1.99, 0.57),
    paper(1911, 1062, 14.64, 0.65),
    paper(7453, 991, 52.94, 0.59),
    paper(29195, 1813, 418.16, 0.56),
    paper(116241, 4954, 3952.44, 0.54),
];

/// Table 9: N and seconds for 0 to 5 refinements (q_min 0.68 throughout).
const TABLE9: [(usize, f64); 6] = [
    (2262, 2.35),
    (8938, 0.02),
    (35475, 0.15),
    (141429, 0.48),
    (564777, 1.88),
    (2257233, 7.94),
];

/// The geometry-based cases of Section 8.3: name, paper's N, iterations, q_min.
const GEOMETRY: [(&str, usize, usize, f64); 3] = [
    ("hook", 1520, 563, 0.71),
    ("holes", 1184, 665, 0.60),
    ("cavity", 2629, 349, 0.64),
];

fn header(first: &str) {
    out!(
        "  {first:<10} {:>18} {:>14} {:>18} {:>14}  conv",
        "N (paper)",
        "iter (paper)",
        "seconds (paper)",
        "q_min (paper)"
    );
}

fn row(first: &str, run: &Run, p: &Paper) {
    let opt_usize = |x: Option<usize>| x.map_or_else(|| "-".to_owned(), |v| v.to_string());
    let opt_f64 = |x: Option<f64>| x.map_or_else(|| "-".to_owned(), |v| format!("{v:.2}"));
    let q = run.mesh.quality_stats().q_min;
    out!(
        "  {first:<10} {:>18} {:>14} {:>18} {:>14}  {}",
        format!("{} ({})", run.mesh.points.len(), p.n),
        format!("{} ({})", run.stats.iterations, opt_usize(p.iter)),
        format!("{:.3} ({})", run.mesh_seconds, opt_f64(p.seconds)),
        format!("{q:.2} ({:.2})", p.q_min),
        if run.converged { "yes" } else { "NO" }
    );
}

fn mesh(scene: Scene, label: &str, progress: &mut Progress) -> anyhow::Result<Run> {
    generate(scene, &Output::default(), progress, label, false)
}

/// An example scene on the paper's schedule (the default is the multilevel one): the tables
/// reproduce the paper's Algorithm 1.
fn paper_scene(name: &str) -> anyhow::Result<Scene> {
    let mut scene = example_scene(name)?;
    scene.params.schedule = Schedule::Paper;
    Ok(scene)
}

/// `kmg bench`.
pub fn run(args: &BenchArgs) -> anyhow::Result<Outcome> {
    if args.profile {
        return profile(args);
    }
    if args.triangle {
        return triangle(args);
    }
    if args.peers {
        return peers(args);
    }
    const KNOWN: [&str; 5] = ["5", "6", "8", "9", "geometry"];
    if let Some(t) = args.tables.iter().find(|t| !KNOWN.contains(&t.as_str())) {
        bail!("unknown table {t:?} in --tables; known: 5, 6, 8, 9, geometry");
    }
    let want = |t: &str| args.tables.is_empty() || args.tables.iter().any(|x| x == t);
    let mut progress = Progress::new(false);
    let started = Instant::now();
    out!("kmg bench: ours (paper: MATLAB 7.6, 2.67 GHz Xeon); seconds are meshing time only");

    if want("5") {
        out!("\nTable 5: unit disc, h = 1, h0 = 0.1 (the caption says 0.05; N = 364 is h0 = 0.1)");
        header("run");
        for seed in 1..=10u64 {
            let mut scene = paper_scene("disc")?;
            scene.params.seed = seed;
            let r = mesh(scene, "table 5", &mut progress)?;
            row(&seed.to_string(), &r, &TABLE5);
        }
    }
    if want("6") {
        out!("\nTable 6: unit disc, h = 1 + r, h0 = 0.05, ten seeds");
        header("run");
        for (i, p) in TABLE6.iter().enumerate() {
            let mut scene = paper_scene("disc-graded")?;
            scene.params.seed = i as u64 + 1;
            let r = mesh(scene, "table 6", &mut progress)?;
            row(&(i + 1).to_string(), &r, p);
        }
    }
    if want("8") {
        let last = if args.full { 5 } else { 3 };
        out!(
            "\nTable 8: L-shape, h = 1 + 5r, h0 = 0.05 / 2^k, k = 0..{last}{}",
            if args.full {
                ""
            } else {
                " (--full for 0.05/16 and 0.05/32)"
            }
        );
        header("h0");
        for (k, p) in TABLE8.iter().enumerate().take(last + 1) {
            let scene = paper_scene("lshape")?;
            let h0 = scene.h0 / f64::from(1u32 << k);
            let r = mesh(scene.with_h0(h0), "table 8", &mut progress)?;
            let label = if k == 0 {
                "0.05".to_owned()
            } else {
                format!("0.05/{}", 1 << k)
            };
            row(&label, &r, p);
        }
    }
    if want("9") {
        out!(
            "\nTable 9: unit disc, h = 1 + r, h0 = 0.025, refined five times \
             (rayon, and on one thread)"
        );
        out!(
            "  {:<10} {:>22} {:>18} {:>10} {:>14}",
            "levels",
            "N (paper)",
            "seconds (paper)",
            "1 thread",
            "q_min (paper)"
        );
        let scene = paper_scene("disc-graded")?.with_h0(0.025);
        let geometry = scene.geometry.clone();
        let base = mesh(scene, "table 9", &mut progress)?;
        let mut m = base.mesh;
        let (mut total, mut total_seq) = (0.0, 0.0);
        for (level, &(n, paper_seconds)) in TABLE9.iter().enumerate() {
            let (seconds, seq) = if level == 0 {
                (base.mesh_seconds, "-".to_owned())
            } else {
                progress.stage(&format!("table 9: refinement {level}"));
                let t = Instant::now();
                let one = kmg_core::refine(&m, &*geometry, 1, Parallelism::Sequential);
                let s_seq = t.elapsed().as_secs_f64();
                let t = Instant::now();
                let child = kmg_core::refine(&m, &*geometry, 1, Parallelism::Rayon);
                let s = t.elapsed().as_secs_f64();
                if child != one {
                    bail!("refinement level {level}: sequential and rayon results differ");
                }
                drop(one);
                m = child;
                total += s;
                total_seq += s_seq;
                (s, format!("{s_seq:.4}"))
            };
            progress.finish();
            out!(
                "  {level:<10} {:>22} {:>18} {:>10} {:>14}",
                format!("{} ({n})", m.points.len()),
                format!("{seconds:.4} ({paper_seconds:.2})"),
                seq,
                format!("{:.2} (0.68)", m.quality_stats().q_min)
            );
        }
        out!(
            "  five refinements: {total:.3} s, on one thread {total_seq:.3} s (paper: 11.47 s); \
             both results identical"
        );
    }
    if want("geometry") {
        out!(
            "\nGeometry-based size function, alpha = 0.4 (Section 8.3; the paper gives no \
             times, the original code takes 90 s, 112 s and 139 s under Octave)"
        );
        header("case");
        for (name, n, iter, q) in GEOMETRY {
            let scene = paper_scene(name)?;
            let r = mesh(scene, name, &mut progress)?;
            row(
                name,
                &r,
                &Paper {
                    n,
                    iter: Some(iter),
                    seconds: None,
                    q_min: q,
                },
            );
        }
    }
    progress.finish();
    out!("\ntotal {:.1} s", started.elapsed().as_secs_f64());
    Ok(Outcome::Done)
}

/// One case of `kmg bench --peers`: label, example (geometry and fixed points), the Gmsh
/// script's case name, h0, whether the size is uniform, whether only with --full.
const PEER_CASES: [(&str, &str, &str, f64, bool, bool); 7] = [
    ("L-shape 7k", "lshape", "lshape", 0.05 / 8.0, false, false),
    ("L-shape 29k", "lshape", "lshape", 0.05 / 16.0, false, false),
    ("L-shape 116k", "lshape", "lshape", 0.05 / 32.0, false, true),
    ("disc 2k", "disc", "disc", 0.0407, true, false),
    ("disc 35k", "disc", "disc", 0.0102, true, false),
    ("holes 1k", "holes", "holes", 0.0556, true, false),
    ("holes 20k", "holes", "holes", 0.01362, true, false),
];

/// Median of five runs of ours, on one thread: (run of the median time, median seconds).
fn ours_median(scene: &Scene, label: &str, progress: &mut Progress) -> anyhow::Result<(Run, f64)> {
    let mut runs = Vec::new();
    for _ in 0..5 {
        let r = generate(scene.clone(), &Output::default(), progress, label, false)?;
        runs.push(r);
    }
    progress.finish();
    for r in &runs[1..] {
        if r.mesh != runs[0].mesh {
            bail!("{label}: two runs of the same scene gave different meshes");
        }
    }
    runs.sort_by(|a, b| a.mesh_seconds.total_cmp(&b.mesh_seconds));
    let median = runs[2].mesh_seconds;
    Ok((runs.swap_remove(2), median))
}

/// Gmsh's side: `peers_gmsh.py CASE N` → (N, seconds, q_min, q_mean).
fn gmsh_side(python: &str, case: &str, n: usize) -> anyhow::Result<(usize, f64, f64, f64)> {
    let script = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../kmg-core/benches/peers_gmsh.py"
    );
    let out = std::process::Command::new(python)
        .arg(script)
        .arg(case)
        .arg(n.to_string())
        .output()
        .with_context(|| format!("cannot run {python} {script}"))?;
    let stdout = String::from_utf8_lossy(&out.stdout);
    if !out.status.success() {
        bail!(
            "{python} {script} {case} {n} failed: {}",
            String::from_utf8_lossy(&out.stderr).trim()
        );
    }
    let line = stdout
        .lines()
        .rev()
        .find(|l| l.starts_with('{'))
        .with_context(|| format!("no JSON line from {script}: {stdout}"))?;
    let v: serde_json::Value =
        serde_json::from_str(line).context("bad JSON from the Gmsh script")?;
    let num = |k: &str| {
        v[k].as_f64()
            .with_context(|| format!("no {k} in the Gmsh script's answer {line}"))
    };
    Ok((
        num("n")? as usize,
        num("seconds")?,
        num("q_min")?,
        num("q_mean")?,
    ))
}

/// `kmg bench --peers`: ours and Gmsh's Frontal-Delaunay side by side.
fn peers(args: &BenchArgs) -> anyhow::Result<Outcome> {
    let schedule = match args.schedule.as_str() {
        "multilevel" => Schedule::Multilevel,
        "paper" => Schedule::Paper,
        other => bail!("unknown --schedule {other:?}; known: multilevel, paper"),
    };
    let python = args.python.clone().unwrap_or_else(|| {
        std::env::var("KMG_PYTHON").unwrap_or_else(|_| {
            if std::path::Path::new(".venv/bin/python").exists() {
                ".venv/bin/python".to_owned()
            } else {
                "python3".to_owned()
            }
        })
    });
    let mut progress = Progress::new(false);
    out!(
        "kmg bench --peers: ours ({schedule:?} schedule, one thread) beside Gmsh Frontal-Delaunay \
         (Mesh.Algorithm 6, one thread); seconds: median of 5, meshing only"
    );
    out!(
        "  {:<13} {:>7} {:>10} {:>8} {:>6} {:>7} | {:>7} {:>8} {:>6} {:>7} | {:>6}",
        "case",
        "N",
        "iter",
        "seconds",
        "q_min",
        "q_mean",
        "N",
        "seconds",
        "q_min",
        "q_mean",
        "ratio"
    );
    for (label, example, gmsh_case, h0, uniform, full_only) in PEER_CASES {
        if full_only && !args.full {
            continue;
        }
        let mut scene = example_scene(example)?.with_h0(h0);
        if uniform {
            scene = scene.with_size(SizeFunction::Uniform);
        }
        scene.params.schedule = schedule;
        scene.params.parallelism = kmg_core::Parallelism::Sequential;
        let (r, seconds) = ours_median(&scene, label, &mut progress)?;
        let geometry = scene.geometry.clone();
        r.mesh
            .validate_on(&*geometry, &scene.fixed, false)
            .with_context(|| format!("{label}: our mesh is invalid"))?;
        let q = r.mesh.quality_stats();
        let n = r.mesh.points.len();
        let (gn, gs, gq_min, gq_mean) = gmsh_side(&python, gmsh_case, n)?;
        out!(
            "  {label:<13} {n:>7} {:>10} {seconds:>8.3} {:>6.3} {:>7.4} | {gn:>7} {gs:>8.3} {gq_min:>6.3} \
             {gq_mean:>7.4} | {:>6.2}",
            format!("{}+{}", r.stats.iterations, r.stats.coarse_iterations),
            q.q_min,
            q.q_mean,
            seconds / gs
        );
    }
    out!("\nGeometry-based size, alpha = 0.4 (ours only)");
    out!(
        "  {:<13} {:>7} {:>10} {:>8} {:>6} {:>7}",
        "case",
        "N",
        "iter",
        "seconds",
        "q_min",
        "q_mean"
    );
    for name in ["hook", "holes", "cavity"] {
        let mut scene = example_scene(name)?;
        scene.params.schedule = schedule;
        scene.params.parallelism = kmg_core::Parallelism::Sequential;
        let (r, seconds) = ours_median(&scene, name, &mut progress)?;
        r.mesh
            .validate_on(&*scene.geometry, &scene.fixed, false)
            .with_context(|| format!("{name}: our mesh is invalid"))?;
        let q = r.mesh.quality_stats();
        out!(
            "  {name:<13} {:>7} {:>10} {seconds:>8.3} {:>6.3} {:>7.4}",
            r.mesh.points.len(),
            format!("{}+{}", r.stats.iterations, r.stats.coarse_iterations),
            q.q_min,
            q.q_mean
        );
    }
    out!(
        "\niter: iterations on the finest level (smoothing and polish sweeps) + on the coarse \
         levels; ratio: ours / Gmsh"
    );
    Ok(Outcome::Done)
}

/// The cases of `kmg bench --profile` and of the Triangle comparison: label, example, h0,
/// uniform size. The disc at h0 = 0.0019 has about 950 000 nodes; the L-shape (area 6) at
/// h0 = 0.0075 / 0.015 / 0.0303 about 116 000 / 29 000 / 7 000.
const PROFILE_CASES: [(&str, &str, f64); 2] = [
    ("disc-1m", "disc", 0.0019),
    ("lshape-116k", "lshape", 0.0075),
];

/// The process's user + system CPU seconds so far (`/proc/self/stat`, clock ticks of 1/100 s).
pub(crate) fn cpu_seconds() -> f64 {
    let Ok(stat) = std::fs::read_to_string("/proc/self/stat") else {
        return f64::NAN;
    };
    // The fields after the command name (which is in parentheses and may hold spaces).
    let Some(rest) = stat.rfind(')').map(|k| &stat[k + 2..]) else {
        return f64::NAN;
    };
    let f: Vec<&str> = rest.split_whitespace().collect();
    let tick = |k: usize| {
        f.get(k)
            .and_then(|v| v.parse::<f64>().ok())
            .unwrap_or(f64::NAN)
    };
    // utime and stime are fields 14 and 15 of the line, 12 and 13 after the name and state.
    (tick(11) + tick(12)) / 100.0
}

/// The calling thread's CPU seconds (`/proc/thread-self/schedstat`, nanoseconds), or NaN.
fn thread_cpu_seconds() -> f64 {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|s| {
            s.split_whitespace()
                .next()
                .and_then(|v| v.parse::<f64>().ok())
        })
        .map_or(f64::NAN, |ns| ns * 1e-9)
}

/// Seconds since the first call (wall time).
fn wall_seconds() -> f64 {
    static START: std::sync::OnceLock<Instant> = std::sync::OnceLock::new();
    START.get_or_init(Instant::now).elapsed().as_secs_f64()
}

/// A `VmHWM` / `VmRSS` line of `/proc/self/status` in MiB.
fn status_mib(key: &str) -> f64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with(key))
                .and_then(|l| l.split_whitespace().nth(1))
                .and_then(|v| v.parse::<f64>().ok())
        })
        .map_or(f64::NAN, |kib| kib / 1024.0)
}

/// The peak resident memory since the last [`reset_peak`], in MiB.
pub(crate) fn peak_mib() -> f64 {
    status_mib("VmHWM:")
}

/// Resets the peak resident memory to the current one (Linux: `5` into `clear_refs`), so
/// [`peak_mib`] measures what follows; false where that is not possible.
pub(crate) fn reset_peak() -> bool {
    std::fs::write("/proc/self/clear_refs", "5").is_ok()
}

/// One profiled run: the mesher stepped to the end, the per-level stage timers, memory at
/// each level's end, `mesh()` and the writer.
struct Profiled {
    levels: Vec<(kmg_core::LevelProfile, f64)>,
    step0: f64,
    step0_mib: f64,
    finish: f64,
    finish_mib: f64,
    write: f64,
    write_mib: f64,
    wall: f64,
    cpu: f64,
    peak: f64,
    mesh: kmg_core::Mesh,
    iterations: usize,
}

fn profile_run(
    scene: Scene,
    write_to: Option<&std::path::Path>,
    clock: fn() -> f64,
) -> anyhow::Result<Profiled> {
    reset_peak();
    let (cpu0, wall0) = (cpu_seconds(), Instant::now());
    let t = clock();
    let mut mesher = kmg_core::Mesher::new(scene).context("cannot start the mesher")?;
    let step0 = clock() - t;
    let step0_mib = peak_mib();
    let mut peak = step0_mib;
    // Each stage's own peak: the counter reset after each reading.
    let read = |peak: &mut f64| {
        let m = peak_mib();
        *peak = peak.max(m);
        reset_peak();
        m
    };
    reset_peak();
    let mut level_peak = Vec::new();
    let mut level = mesher.level().0;
    loop {
        let event = mesher.step().context("meshing failed")?;
        let now = mesher.level().0;
        if now != level {
            // The step that refined into the next level ended the last one.
            level_peak.push(read(&mut peak));
            level = now;
        }
        if event.is_final() {
            break;
        }
    }
    level_peak.push(read(&mut peak));
    let levels = mesher.profile().into_iter().zip(level_peak).collect();
    let t = clock();
    let result = mesher.into_result().context("meshing failed")?;
    let finish = clock() - t;
    let finish_mib = read(&mut peak);
    let (mut write, mut write_mib) = (0.0, f64::NAN);
    if let Some(path) = write_to {
        let t = clock();
        kmg_core::io::write_mesh(path, &result.mesh, kmg_core::io::Format::Msh41)
            .context("cannot write the mesh")?;
        write = clock() - t;
        write_mib = read(&mut peak);
        let _ = std::fs::remove_file(path);
    }
    Ok(Profiled {
        levels,
        step0,
        step0_mib,
        finish,
        finish_mib,
        write,
        write_mib,
        wall: wall0.elapsed().as_secs_f64(),
        cpu: cpu_seconds() - cpu0,
        peak,
        iterations: result.stats.iterations + result.stats.coarse_iterations,
        mesh: result.mesh,
    })
}

fn print_profile(label: &str, r: &Profiled) {
    let q = r.mesh.quality_stats();
    out!(
        "\n{label}: {} nodes, {} iterations, q_min {:.3}, q_mean {:.4}; wall {:.2} s, CPU {:.2} s, \
         peak RSS {:.0} MiB",
        r.mesh.points.len(),
        r.iterations,
        q.q_min,
        q.q_mean,
        r.wall,
        r.cpu,
        r.peak
    );
    out!(
        "  {:<8} {:>8} {:>5} {:>7} {:>11} {:>10} {:>7} {:>7} {:>7} {:>6} {:>7} {:>7} {:>6} {:>7} {:>8} {:>7}",
        "stage",
        "nodes",
        "iter",
        "start",
        "rebuild(n)",
        "flips(n)",
        "bars",
        "forces",
        "project",
        "stop",
        "repair",
        "polish",
        "other",
        "total",
        "ns/n·it",
        "HWM MiB"
    );
    out!(
        "  {:<8} {:>8} {:>5} {:>7.3} {:>11} {:>10} {:>7} {:>7} {:>7} {:>6} {:>7} {:>7} {:>6} {:>7.3} {:>8} {:>7.0}",
        "Step 0",
        "",
        "",
        r.step0,
        "",
        "",
        "",
        "",
        "",
        "",
        "",
        "",
        "",
        r.step0,
        "",
        r.step0_mib
    );
    let mut sum = kmg_core::LevelProfile::default();
    for (l, mib) in &r.levels {
        let per = if l.node_iterations > 0 {
            format!(
                "{:.0}",
                1e9 * (l.total() - l.polish - l.start) / l.node_iterations as f64
            )
        } else {
            "-".to_owned()
        };
        out!(
            "  {:<8} {:>8} {:>5} {:>7.3} {:>11} {:>10} {:>7.3} {:>7.3} {:>7.3} {:>6.3} {:>7.3} {:>7.3} {:>6.3} {:>7.3} {:>8} {:>7.0}",
            format!("level {}", l.level),
            l.nodes,
            l.iterations,
            l.start,
            format!("{:.3}({})", l.rebuild, l.rebuilds),
            format!("{:.3}({})", l.flips, l.flip_passes),
            l.bars,
            l.forces,
            l.projection,
            l.stop,
            l.repair,
            l.polish,
            l.other,
            l.total(),
            per,
            mib
        );
        sum.iterations += l.iterations;
        sum.node_iterations += l.node_iterations;
        sum.start += l.start;
        sum.rebuild += l.rebuild;
        sum.rebuilds += l.rebuilds;
        sum.flips += l.flips;
        sum.flip_passes += l.flip_passes;
        sum.bars += l.bars;
        sum.forces += l.forces;
        sum.projection += l.projection;
        sum.stop += l.stop;
        sum.repair += l.repair;
        sum.polish += l.polish;
        sum.other += l.other;
    }
    out!(
        "  {:<8} {:>8} {:>5} {:>7.3} {:>11} {:>10} {:>7.3} {:>7.3} {:>7.3} {:>6.3} {:>7.3} {:>7.3} {:>6.3} {:>7.3} {:>8} {:>7}",
        "levels",
        "",
        sum.iterations,
        sum.start,
        format!("{:.3}({})", sum.rebuild, sum.rebuilds),
        format!("{:.3}({})", sum.flips, sum.flip_passes),
        sum.bars,
        sum.forces,
        sum.projection,
        sum.stop,
        sum.repair,
        sum.polish,
        sum.other,
        sum.total(),
        "",
        ""
    );
    out!(
        "  mesh() {:.3} s (HWM {:.0} MiB); writer (MSH 4.1 ASCII) {:.3} s (HWM {:.0} MiB)",
        r.finish,
        r.finish_mib,
        r.write,
        r.write_mib
    );
}

/// `kmg bench --profile`: time and memory per stage and level, one thread unless `--threads`.
pub fn profile(args: &BenchArgs) -> anyhow::Result<Outcome> {
    let cases: Vec<(String, String, f64)> = if args.cases.is_empty() {
        PROFILE_CASES
            .iter()
            .map(|(l, e, h)| ((*l).to_owned(), (*e).to_owned(), *h))
            .collect()
    } else {
        args.cases
            .iter()
            .map(|c| {
                let (e, h) = c
                    .split_once(':')
                    .with_context(|| format!("--case {c:?}: give EXAMPLE:H0, e.g. disc:0.0019"))?;
                let h: f64 = h.parse().with_context(|| format!("--case {c:?}: bad h0"))?;
                Ok((c.clone(), e.to_owned(), h))
            })
            .collect::<anyhow::Result<_>>()?
    };
    let threads = args.threads.max(1);
    // One thread: the stages in its CPU time (the machine may be shared); more: wall time.
    let cpu = threads == 1
        && thread_cpu_seconds().is_finite()
        && kmg_core::mesher::profile::set_clock(thread_cpu_seconds);
    out!(
        "kmg bench --profile: {} seconds per stage and level ({threads} thread{}); \
         ns/n·it: seconds of the smoothing steps per node and iteration; HWM: the stage's peak RSS",
        if cpu { "CPU" } else { "wall" },
        if threads == 1 { "" } else { "s" }
    );
    let load = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    out!("load average: {}", load.trim());
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .context("cannot start the thread pool")?;
    let tmp = std::env::temp_dir().join(format!("kmg-profile-{}.msh", std::process::id()));
    for (label, example, h0) in cases {
        let mut scene = example_scene(&example)?
            .with_h0(h0)
            .with_size(SizeFunction::Uniform);
        scene.params.parallelism = if threads > 1 {
            Parallelism::Rayon
        } else {
            Parallelism::Sequential
        };
        let clock: fn() -> f64 = if cpu {
            thread_cpu_seconds
        } else {
            wall_seconds
        };
        let r = pool.install(|| profile_run(scene.clone(), Some(&tmp), clock))?;
        r.mesh
            .validate_on(&*scene.geometry, &scene.fixed, false)
            .with_context(|| format!("{label}: the mesh is invalid"))?;
        print_profile(&label, &r);
    }
    Ok(Outcome::Done)
}

/// The cases of `kmg bench --triangle`: label, example, h0 (uniform size).
const TRIANGLE_CASES: [(&str, &str, f64); 4] = [
    ("L-shape 7k", "lshape", 0.0303),
    ("L-shape 29k", "lshape", 0.015),
    ("L-shape 116k", "lshape", 0.0075),
    ("disc 1M", "disc", 0.0019),
];

/// Triangle's side: `peers_triangle.py CASE N` → its JSON answer.
fn triangle_side(python: &str, case: &str, n: usize) -> anyhow::Result<serde_json::Value> {
    let script = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../kmg-core/benches/peers_triangle.py"
    );
    let out = std::process::Command::new(python)
        .arg(script)
        .arg(case)
        .arg(n.to_string())
        .output()
        .with_context(|| format!("cannot run {python} {script}"))?;
    let stdout = String::from_utf8_lossy(&out.stdout);
    if !out.status.success() {
        bail!(
            "{python} {script} {case} {n} failed: {}",
            String::from_utf8_lossy(&out.stderr).trim()
        );
    }
    let line = stdout
        .lines()
        .rev()
        .find(|l| l.starts_with('{'))
        .with_context(|| format!("no JSON line from {script}: {stdout}"))?;
    serde_json::from_str(line).context("bad JSON from the Triangle script")
}

/// `kmg bench --triangle`: ours (one thread, default schedule) beside Triangle `-pq30` at the
/// same node count, one run each: CPU seconds and peak RSS of each side, quality; then the
/// disc on `--threads` threads (default 2) against one, the same mesh.
pub fn triangle(args: &BenchArgs) -> anyhow::Result<Outcome> {
    let python = args.python.clone().unwrap_or_else(|| {
        std::env::var("KMG_PYTHON").unwrap_or_else(|_| {
            if std::path::Path::new(".venv/bin/python").exists() {
                ".venv/bin/python".to_owned()
            } else {
                "python3".to_owned()
            }
        })
    });
    let load = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    out!(
        "kmg bench --triangle: ours (one thread) beside Triangle -pq30 (the `triangle` package), \
         one run each; CPU: user + system seconds of meshing only (ours: Mesher::new to the \
         mesh; Triangle: triangulate()); RSS: peak resident memory of the process (ours: this \
         process from the run's start; Triangle: its whole Python process); load average {}",
        load.trim()
    );
    out!(
        "  {:<13} {:>8} {:>7} {:>7} {:>6} {:>7} | {:>8} {:>7} {:>7} {:>6} {:>7} | {:>6} {:>6}",
        "case",
        "N",
        "CPU s",
        "RSS MiB",
        "q_min",
        "q_mean",
        "N",
        "CPU s",
        "RSS MiB",
        "q_min",
        "q_mean",
        "CPU ×",
        "RSS ×"
    );
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .context("cannot start the thread pool")?;
    let mut disc: Option<(Scene, Profiled)> = None;
    for (label, example, h0) in TRIANGLE_CASES {
        let mut scene = example_scene(example)?
            .with_h0(h0)
            .with_size(SizeFunction::Uniform);
        scene.params.parallelism = Parallelism::Sequential;
        let r = one.install(|| profile_run(scene.clone(), None, wall_seconds))?;
        r.mesh
            .validate_on(&*scene.geometry, &scene.fixed, false)
            .with_context(|| format!("{label}: our mesh is invalid"))?;
        let q = r.mesh.quality_stats();
        let n = r.mesh.points.len();
        let t = triangle_side(&python, example, n)?;
        let num = |k: &str| t[k].as_f64().unwrap_or(f64::NAN);
        out!(
            "  {label:<13} {n:>8} {:>7.3} {:>7.0} {:>6.3} {:>7.4} | {:>8} {:>7.3} {:>7.0} {:>6.3} {:>7.4} | {:>6.2} {:>6.2}",
            r.cpu,
            r.peak,
            q.q_min,
            q.q_mean,
            num("n"),
            num("cpu"),
            num("rss_mib"),
            num("q_min"),
            num("q_mean"),
            r.cpu / num("cpu"),
            r.peak / num("rss_mib")
        );
        if example == "disc" {
            disc = Some((scene, r));
        }
    }
    if let Some((mut scene, one_thread)) = disc {
        let threads = if args.threads > 1 { args.threads } else { 2 };
        scene.params.parallelism = Parallelism::Rayon;
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .context("cannot start the thread pool")?;
        let r = pool.install(|| profile_run(scene.clone(), None, wall_seconds))?;
        let same = r.mesh == one_thread.mesh;
        out!(
            "\n  disc 1M on {threads} threads: wall {:.2} s against {:.2} s on one ({:.2}× the speed), \
             CPU {:.2} s; the same mesh: {}",
            r.wall,
            one_thread.wall,
            one_thread.wall / r.wall,
            r.cpu,
            if same { "yes" } else { "NO" }
        );
        if !same {
            bail!("the disc on {threads} threads gave another mesh than on one");
        }
    }
    Ok(Outcome::Done)
}
