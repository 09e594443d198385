//! The check of a large mesh: the disc with h = 1 + r refined five times
//! (1.1 M triangles), timed through [`Mesh::validate`] and [`Mesh::validate_on`].
//! `cargo run --release -p kmg-core --example validate_bench [levels]`
use std::time::Instant;

use kmg_core::{InvalidMesh, Mesh, Parallelism, examples, refine};

fn main() {
    let levels: usize = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(5);
    let scene = examples::scene("disc-graded").expect("built-in example");
    let g = scene.geometry.clone();
    let fixed = scene.fixed.clone();
    let mesh = kmg_core::generate(scene).expect("the disc meshes").mesh;
    let mesh = refine(&mesh, &*g, levels, Parallelism::Rayon);
    println!(
        "{} nodes, {} triangles, {} edges",
        mesh.points.len(),
        mesh.triangles.len(),
        mesh.edges.len()
    );
    let runs = 10;
    let c0 = cpu_seconds();
    let t0 = Instant::now();
    for _ in 0..runs {
        mesh.validate().expect("valid");
    }
    println!(
        "validate x{runs}: {:.1} ms wall, {:.1} ms of CPU each",
        t0.elapsed().as_secs_f64() * 1e3 / runs as f64,
        (cpu_seconds() - c0) * 1e3 / runs as f64
    );
    let c0 = cpu_seconds();
    let t0 = Instant::now();
    for _ in 0..runs {
        validate_reference(&mesh).expect("valid");
    }
    println!(
        "the sequential check validate was before it ran in parallel, x{runs}: {:.1} ms wall, {:.1} ms of CPU each",
        t0.elapsed().as_secs_f64() * 1e3 / runs as f64,
        (cpu_seconds() - c0) * 1e3 / runs as f64
    );
    for _ in 0..3 {
        let t = Instant::now();
        mesh.validate().expect("valid");
        let a = t.elapsed().as_secs_f64() * 1e3;
        let t = Instant::now();
        mesh.validate_on(&*g, &fixed, true).expect("valid");
        let b = t.elapsed().as_secs_f64() * 1e3;
        let t = Instant::now();
        let parts = (mesh.components(), mesh.boundary_loops());
        let c = t.elapsed().as_secs_f64() * 1e3;
        println!(
            "validate {a:.1} ms, validate_on {b:.1} ms (of which components and loops {parts:?}: {c:.1} ms)"
        );
    }
}

/// User + system CPU seconds of this process (`/proc/self/stat`, in ticks of 10 ms).
fn cpu_seconds() -> f64 {
    let Ok(stat) = std::fs::read_to_string("/proc/self/stat") else {
        return 0.0;
    };
    let Some(rest) = stat.rsplit(')').next() else {
        return 0.0;
    };
    let fields: Vec<&str> = rest.split_whitespace().collect();
    let tick = |i: usize| {
        fields
            .get(i)
            .and_then(|f| f.parse::<f64>().ok())
            .unwrap_or(0.0)
    };
    (tick(11) + tick(12)) / 100.0
}

/// `Mesh::validate` as it was before it ran in parallel (a clone and a rebuild of the topology, one
/// thread), for the comparison; the unit tests of `mesh.rs` hold the same copy.
fn validate_reference(m: &Mesh) -> Result<(), InvalidMesh> {
    let this = m;
    let err = |s: String| Err(InvalidMesh(s));
    this.check_indices()?;
    let np = this.points.len();
    let nc = this.corner_count();
    if this.triangles.is_empty() {
        return err("the mesh has no triangle".into());
    }
    if this.n_fixed > nc {
        return err(format!(
            "n_fixed = {} exceeds the {nc} corner nodes",
            this.n_fixed
        ));
    }
    if let Some(i) = this.points.iter().position(|p| !p.is_finite()) {
        return err(format!("node {i} is not finite: {:?}", this.points[i]));
    }
    // Indices, degenerate triangles and positive areas.
    let mut used = vec![false; np];
    for (t, tri) in this.triangles.iter().enumerate() {
        for &v in tri {
            if v as usize >= nc {
                return err(format!(
                    "triangle {t} refers to node {v}, past the {nc} corner nodes"
                ));
            }
            used[v as usize] = true;
        }
        if tri[0] == tri[1] || tri[1] == tri[2] || tri[2] == tri[0] {
            return err(format!("triangle {t} repeats a node: {tri:?}"));
        }
        let a = kmg_core::quality::signed_area(
            this.points[tri[0] as usize],
            this.points[tri[1] as usize],
            this.points[tri[2] as usize],
        );
        if !(a > 0.0) {
            return err(format!("triangle {t} {tri:?} has non-positive area {a:e}"));
        }
    }
    // Topology lists consistent with the triangles.
    let mut fresh = this.clone();
    fresh.rebuild_topology();
    if fresh.edges != this.edges
        || fresh.triangle_edges != this.triangle_edges
        || fresh.neighbours != this.neighbours
    {
        return err("edges, triangle edges or neighbours do not match the triangles".into());
    }
    if fresh.boundary_edges != this.boundary_edges
        || fresh.boundary_edge_ids != this.boundary_edge_ids
    {
        return err("boundary edges do not match the triangles".into());
    }
    if fresh.boundary_nodes != this.boundary_nodes {
        return err("boundary nodes are not the end points of the boundary edges".into());
    }
    if this.boundary_tags.len() != this.boundary_edges.len() {
        return err("one boundary tag per boundary edge expected".into());
    }
    if let Some(t) = this
        .boundary_tags
        .iter()
        .find(|&&t| t as usize >= this.tag_names.len())
    {
        return err(format!("boundary tag {t} has no name"));
    }
    // Each edge used by one or two triangles.
    let mut uses = vec![0u8; this.edges.len()];
    for te in &this.triangle_edges {
        for &e in te {
            uses[e as usize] = uses[e as usize].saturating_add(1);
        }
    }
    if let Some(e) = uses.iter().position(|&u| u > 2) {
        return err(format!(
            "edge {:?} is shared by more than two triangles",
            this.edges[e]
        ));
    }
    // Neighbour symmetry.
    for (t, ns) in this.neighbours.iter().enumerate() {
        for &n in ns {
            if n != kmg_core::mesh::NO_NEIGHBOUR
                && !this.neighbours[n as usize].contains(&(t as u32))
            {
                return err(format!(
                    "triangle {t} lists {n} as neighbour but not the other way"
                ));
            }
        }
    }
    // Boundary: exactly one edge out and one in at each boundary corner.
    let mut out_deg = vec![0u32; np];
    let mut in_deg = vec![0u32; np];
    for e in &this.boundary_edges {
        out_deg[e[0] as usize] += 1;
        in_deg[e[1] as usize] += 1;
    }
    for v in 0..nc {
        if out_deg[v] != in_deg[v] {
            return err(format!("boundary edges do not close at node {v}"));
        }
        if out_deg[v] > 1 {
            return err(format!(
                "boundary touches itself at node {v} ({} loops pass through it)",
                out_deg[v]
            ));
        }
    }
    // Unused and duplicate nodes.
    if let Some(v) = (0..nc).find(|&v| !used[v]) {
        return err(format!("node {v} {:?} is in no triangle", this.points[v]));
    }
    let scale = this.extent().max(f64::MIN_POSITIVE);
    let mut order: Vec<u32> = (0..np as u32).collect();
    order.sort_unstable_by(|&a, &b| {
        this.points[a as usize]
            .x
            .total_cmp(&this.points[b as usize].x)
    });
    let tol = 1e-12 * scale;
    for i in 0..order.len() {
        let p = this.points[order[i] as usize];
        for &j in &order[i + 1..] {
            let q = this.points[j as usize];
            if q.x - p.x > tol {
                break;
            }
            if (q - p).length() <= tol {
                return err(format!("nodes {} and {j} coincide at {p:?}", order[i]));
            }
        }
    }
    // Euler characteristic.
    let chi = nc as i64 - this.edges.len() as i64 + this.triangles.len() as i64;
    let expect = 2 * this.components() as i64 - this.boundary_loops() as i64;
    if chi != expect {
        return err(format!(
            "Euler characteristic V - E + F = {chi} but 2·components - boundary loops = {expect}: the mesh overlaps itself"
        ));
    }
    // Quadratic elements.
    if let Some(mid) = &this.mid_nodes {
        let Some(em) = &this.edge_midpoints else {
            return err("6-node mesh without edge midpoints".into());
        };
        if mid.len() != this.triangles.len() || em.len() != this.edges.len() {
            return err("6-node lists have the wrong length".into());
        }
        if np != nc + em.len() {
            return err("a 6-node mesh has one node per corner and one per edge".into());
        }
        let mut seen = vec![false; np];
        for (e, &m) in em.iter().enumerate() {
            if (m as usize) < nc || m as usize >= np || seen[m as usize] {
                return err(format!(
                    "edge {e} has an invalid or repeated midpoint node {m}"
                ));
            }
            seen[m as usize] = true;
        }
        for (t, m) in mid.iter().enumerate() {
            for k in 0..3 {
                if m[k] != em[this.triangle_edges[t][k] as usize] {
                    return err(format!(
                        "triangle {t} midpoint {k} is not the node of its edge"
                    ));
                }
            }
        }
    }
    Ok(())
}
