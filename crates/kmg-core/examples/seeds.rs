//! Meshes one example over seeds 0..n and prints the node-count and q_min ranges, the most
//! iterations, failures (not converged, q_min < 0.5 or invalid) and the mean time: the
//! ten-seed table of a change's notes.
//!
//! `cargo run --release -p kmg-core --example seeds -- NAME [SEEDS] [H0]`; the environment
//! picks variants: `PAR=1` (rayon), `ORIG=1` (the original's worst-only quality fix),
//! `KD=1` (k-d tree size evaluation), `RB=N` (rebuild every N retriangulations),
//! `PAPER_STOP=1` (the paper's absolute stopping rule), `V=1` (one line per seed).

use std::time::Instant;

use kmg_core::{QualityFix, SizeEval, examples, generate};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let Some(name) = args.first() else {
        eprintln!("usage: seeds NAME [SEEDS] [H0]");
        std::process::exit(1);
    };
    let seeds: u64 = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(10);
    let h0: Option<f64> = args.get(2).and_then(|s| s.parse().ok());
    let Some(base) = examples::scene(name) else {
        eprintln!("unknown example {name}");
        std::process::exit(1);
    };
    let env = |k: &str| std::env::var(k).ok();
    let (mut n_lo, mut n_hi, mut q_lo, mut q_hi) = (usize::MAX, 0, 1.0f64, 0.0f64);
    let (mut it_max, mut fails, mut seconds) = (0, 0, 0.0);
    for seed in 0..seeds {
        let mut s = base.clone();
        if let Some(h) = h0 {
            s.h0 = h;
        }
        s.params.seed = seed;
        s.params.parallelism = if env("PAR").is_some() {
            kmg_core::Parallelism::Rayon
        } else {
            kmg_core::Parallelism::Sequential
        };
        if env("ORIG").is_some() {
            s.params.quality_fix = QualityFix::Original;
        }
        if env("KD").is_some() {
            s.params.size_eval = SizeEval::KdTree;
        }
        if let Some(rb) = env("RB").and_then(|v| v.parse().ok()) {
            s.params.rebuild_every = rb;
        }
        if env("PAPER_STOP").is_some() {
            s.params.relative_stop = false;
        }
        let t = Instant::now();
        let r = match generate(s.clone()) {
            Ok(r) => r,
            Err(e) => {
                println!("seed {seed}: {e}");
                fails += 1;
                continue;
            }
        };
        seconds += t.elapsed().as_secs_f64();
        let q = r.mesh.quality_stats().q_min;
        let valid = r.mesh.validate_on(&*s.geometry, &s.fixed, false);
        if env("V").is_some() {
            println!(
                "seed {seed}: N {} {:?} {:.3} s",
                r.mesh.points.len(),
                r.stats,
                t.elapsed().as_secs_f64()
            );
        }
        if !r.converged || q < 0.5 || valid.is_err() {
            fails += 1;
            println!(
                "seed {seed}: converged {} q_min {q:.3} iterations {} {:?}",
                r.converged,
                r.stats.iterations,
                valid.err()
            );
        }
        n_lo = n_lo.min(r.mesh.points.len());
        n_hi = n_hi.max(r.mesh.points.len());
        q_lo = q_lo.min(q);
        q_hi = q_hi.max(q);
        it_max = it_max.max(r.stats.iterations);
    }
    println!(
        "{name}: N {n_lo}-{n_hi} q_min {q_lo:.3}-{q_hi:.3} max it {it_max} fails {fails} mean {:.3}s",
        seconds / seeds as f64
    );
}
