//! Times `write_mesh` and `read_mesh` for every format on a structured mesh of the unit square
//! with `2·n²` triangles (3-node, and 6-node with `--order 2`).
//!
//! ```text
//! cargo run --release -p kmg-core --example export_bench -- [n] [--order 2]
//! ```

use std::time::Instant;

use kmg_core::io::{Format, read_mesh, write_mesh};
use kmg_core::{DVec2, Mesh, Shape, to_quadratic};

fn grid(n: u32) -> Mesh {
    let mut points = Vec::new();
    for j in 0..=n {
        for i in 0..=n {
            points.push(DVec2::new(
                f64::from(i) / f64::from(n),
                f64::from(j) / f64::from(n),
            ));
        }
    }
    let v = |i: u32, j: u32| j * (n + 1) + i;
    let mut triangles = Vec::new();
    for j in 0..n {
        for i in 0..n {
            triangles.push([v(i, j), v(i + 1, j), v(i + 1, j + 1)]);
            triangles.push([v(i, j), v(i + 1, j + 1), v(i, j + 1)]);
        }
    }
    Mesh::from_triangles(points, triangles, 0)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let n: u32 = args.first().and_then(|s| s.parse().ok()).unwrap_or(500);
    let order2 = args.windows(2).any(|w| w[0] == "--order" && w[1] == "2");
    let mut mesh = grid(n);
    if order2 {
        mesh = to_quadratic(&mesh, &Shape::rectangle(0.0, 1.0, 0.0, 1.0), false);
    }
    mesh.validate()?;
    let dir = std::env::temp_dir().join(format!("kmg-export-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir)?;
    println!(
        "{} nodes, {} triangles ({}-node)",
        mesh.points.len(),
        mesh.triangles.len(),
        3 * mesh.order()
    );
    println!(
        "{:<14} {:>10} {:>10} {:>10}",
        "format", "MB", "write s", "read s"
    );
    for format in Format::ALL {
        let path = dir.join(format!("m.{}", format.extension()));
        let t = Instant::now();
        let files = write_mesh(&path, &mesh, format)?;
        let w = t.elapsed().as_secs_f64();
        let bytes: u64 = files
            .iter()
            .map(|f| std::fs::metadata(f).map_or(0, |m| m.len()))
            .sum();
        let r = if format.can_read() {
            let t = Instant::now();
            let back = read_mesh(&path, format)?;
            let r = t.elapsed().as_secs_f64();
            assert_eq!(back.triangles.len(), mesh.triangles.len());
            format!("{r:.3}")
        } else {
            "-".into()
        };
        println!(
            "{:<14} {:>10.1} {:>10.3} {:>10}",
            format.name(),
            bytes as f64 / 1e6,
            w,
            r
        );
    }
    std::fs::remove_dir_all(&dir)?;
    Ok(())
}
