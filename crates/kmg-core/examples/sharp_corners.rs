//! Crescents with sharp horn tips: the unit disc minus the disc of radius 0.8 centred at (a, 0), with `a`
//! chosen for horn tips of θ degrees, both tips fixed. For each θ, h0 and schedule: the
//! iterations, nodes, the triangles at the tips against the bound, the worst triangle off the
//! tips, the area error and the time.
//!
//! `cargo run --release -p kmg-core --example sharp_corners`

use std::time::Instant;

use kmg_core::{BBox, Params, Scene, Schedule, Shape, generate};

fn main() {
    println!(
        "| θ | h0 | schedule | converged | iterations | nodes | sharp corners | bound | tip q (worst) | q off the tips | area error | time |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|");
    let cases: Vec<(f64, f64)> = [10.0, 12.0, 14.0, 16.0, 18.0, 20.0, 22.0]
        .iter()
        .map(|&d| (d, 0.05))
        .chain([(14.0, 0.1), (14.0, 0.03), (14.0, 0.02)])
        .collect();
    for (deg, h0) in cases {
        for schedule in [Schedule::Paper, Schedule::Multilevel] {
            let (r, theta) = (0.8f64, deg.to_radians());
            let a = (1.0 + r * r - 2.0 * r * theta.cos()).sqrt();
            let x = (1.0 - r * r + a * a) / (2.0 * a);
            let y = (1.0 - x * x).sqrt();
            let cap = |rr: f64, h: f64| rr * rr * (h / rr).acos() - h * (rr * rr - h * h).sqrt();
            let exact =
                std::f64::consts::PI - (cap(1.0, x) + std::f64::consts::PI * r * r - cap(r, x - a));
            let shape = Shape::circle([0.0, 0.0], 1.0).minus(Shape::circle([a, 0.0], r));
            let scene = Scene::new(shape, h0, BBox::new([-1.0, -1.0], [1.0, 1.0]))
                .with_fixed(&[[x, y], [x, -y]])
                .with_params(Params::default().with_schedule(schedule));
            let t = Instant::now();
            let res = match generate(scene) {
                Ok(res) => res,
                Err(e) => {
                    println!("| {deg}° | {h0} | {schedule:?} | error: {e} |");
                    continue;
                }
            };
            let secs = t.elapsed().as_secs_f64();
            let q = res.mesh.qualities();
            let (mut tip, mut off) = (1.0f64, 1.0f64);
            for (tri, &qt) in res.mesh.triangles.iter().zip(&q) {
                if tri.iter().any(|&v| v < 2) {
                    tip = tip.min(qt);
                } else {
                    off = off.min(qt);
                }
            }
            let area: f64 = res.mesh.areas().iter().sum();
            let bound = res.sharp_corners().first().map_or(f64::NAN, |c| c.bound);
            println!(
                "| {deg}° | {h0} | {schedule:?} | {} | {} | {} | {} | {bound:.3} | {tip:.3} | {off:.3} | {:+.3} % | {secs:.3} s |",
                res.converged,
                res.stats.iterations,
                res.mesh.points.len(),
                res.sharp_corners().len(),
                100.0 * (area - exact) / exact,
            );
        }
    }
}
