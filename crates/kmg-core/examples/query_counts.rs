//! How often the mesher asks the geometry and the size, and how many points a call carries:
//! what a costly callable (a Python `fd`/`fh`) pays per call. A counting wrapper around the
//! hook's geometry and a 400-vertex polygon's (its vertices fixed, a closure size), both
//! schedules.
//!
//! `cargo run --release -p kmg-core --example query_counts`

use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};

use kmg_core::{
    BBox, DVec2, Distance, Params, Scene, Schedule, Shape, SizeField, SizeFunction, examples,
    generate,
};

/// Calls and points, and calls of at most 3 points.
#[derive(Default)]
struct Count {
    calls: AtomicUsize,
    points: AtomicUsize,
    small: AtomicUsize,
}

impl Count {
    fn add(&self, n: usize) {
        self.calls.fetch_add(1, Ordering::Relaxed);
        self.points.fetch_add(n, Ordering::Relaxed);
        if n <= 3 {
            self.small.fetch_add(1, Ordering::Relaxed);
        }
    }
    fn line(&self, what: &str) -> String {
        let (c, p, s) = (
            self.calls.load(Ordering::Relaxed),
            self.points.load(Ordering::Relaxed),
            self.small.load(Ordering::Relaxed),
        );
        format!(
            "{what}: {c} calls, {p} points, {:.1} points a call, {:.1} % of calls with <= 3 points",
            p as f64 / c.max(1) as f64,
            100.0 * s as f64 / c.max(1) as f64
        )
    }
}

/// A geometry that counts every call as a callable would see it (a gradient by forward
/// differences: one call of three points).
struct Counted(Arc<dyn Distance>, Arc<Count>);

impl Distance for Counted {
    fn distance(&self, p: DVec2) -> f64 {
        self.1.add(1);
        self.0.distance(p)
    }
    fn distance_many(&self, ps: &[DVec2], out: &mut Vec<f64>) {
        self.1.add(ps.len());
        self.0.distance_many(ps, out);
    }
    fn distance_gradient(&self, p: DVec2, h: f64) -> (f64, DVec2) {
        self.1.add(3);
        self.0.distance_gradient(p, h)
    }
    fn distance_gradient_many(&self, ps: &[DVec2], h: f64, out: &mut Vec<(f64, DVec2)>) {
        self.1.add(3 * ps.len());
        self.0.distance_gradient_many(ps, h, out);
    }
    fn boundary_tag(&self, p: DVec2) -> u32 {
        self.0.boundary_tag(p)
    }
    fn tag_names(&self) -> Vec<String> {
        self.0.tag_names()
    }
}

/// A size field that counts its calls.
struct CountedSize<F>(F, Arc<Count>);

impl<F: Fn(DVec2) -> f64 + Send + Sync> SizeField for CountedSize<F> {
    fn size(&self, p: DVec2) -> f64 {
        self.1.add(1);
        (self.0)(p)
    }
    fn size_many(&self, ps: &[DVec2], out: &mut Vec<f64>) {
        self.1.add(ps.len());
        out.clear();
        out.extend(ps.iter().map(|&p| (self.0)(p)));
    }
}

fn run(name: &str, scene: Scene, size: Option<Arc<Count>>) {
    for schedule in [Schedule::Multilevel, Schedule::Paper] {
        let count = Arc::new(Count::default());
        let mut s = scene.clone();
        s.geometry = Arc::new(Counted(scene.geometry.clone(), count.clone()));
        s.params = Params {
            schedule,
            ..s.params.clone()
        };
        if let Some(c) = &size {
            c.calls.store(0, Ordering::Relaxed);
            c.points.store(0, Ordering::Relaxed);
            c.small.store(0, Ordering::Relaxed);
        }
        let r = generate(s).expect("meshes");
        println!("{name} {schedule:?}: N = {}", r.mesh.points.len());
        println!("  {}", count.line("distance"));
        if let Some(c) = &size {
            println!("  {}", c.line("size"));
        }
    }
}

fn main() {
    run("hook", examples::scene("hook").expect("the hook"), None);
    // A 400-vertex star polygon, its vertices fixed, a closure size.
    let n = 400;
    let pts: Vec<[f64; 2]> = (0..n)
        .map(|i| {
            let t = i as f64 / n as f64 * std::f64::consts::TAU;
            let r = 1.0 + 0.1 * (5.0 * t).sin();
            [r * t.cos(), r * t.sin()]
        })
        .collect();
    let count = Arc::new(Count::default());
    let size = CountedSize(|p: DVec2| 1.0 + 0.5 * p.length(), count.clone());
    let scene = Scene::new(
        Shape::polygon(&pts),
        0.03,
        BBox::new([-1.2, -1.2], [1.2, 1.2]),
    )
    .with_size(SizeFunction::Custom(Arc::new(size)))
    .with_fixed(&pts);
    run("polygon 400", scene, Some(count));
}
