//! Regular refinement and 6-node meshes on the paper's cases.

use kmg_core::{DVec2, Distance, Mesh, Parallelism, examples, generate, refine, to_quadratic};

/// Meshes a built-in example at the paper's h0.
fn mesh_of(name: &str) -> (Mesh, kmg_core::Scene) {
    let scene = examples::scene(name).unwrap();
    let r = generate(scene.clone()).unwrap();
    r.mesh
        .validate_on(&*scene.geometry, &scene.fixed, false)
        .unwrap();
    (r.mesh, scene)
}

fn bits(m: &Mesh) -> Vec<(u64, u64)> {
    m.points
        .iter()
        .map(|p| (p.x.to_bits(), p.y.to_bits()))
        .collect()
}

#[test]
fn refinement_keeps_every_invariant_on_the_paper_cases() {
    for ex in examples::EXAMPLES {
        let (mesh, scene) = mesh_of(ex.name);
        let g = &*scene.geometry;
        let q0 = mesh.quality_stats().q_min;
        let mut parent = mesh;
        for level in 1..=2 {
            let child = refine(&parent, g, 1, Parallelism::Rayon);
            child
                .validate_on(g, &scene.fixed, false)
                .unwrap_or_else(|e| panic!("{} level {level}: {e}", ex.name));
            // Counts: one node per parent edge, four children per triangle, each edge split in
            // two plus three interior edges per triangle, each boundary edge in two.
            assert_eq!(child.points.len(), parent.points.len() + parent.edges.len());
            assert_eq!(child.triangles.len(), 4 * parent.triangles.len());
            assert_eq!(
                child.edges.len(),
                2 * parent.edges.len() + 3 * parent.triangles.len()
            );
            assert_eq!(child.boundary_edges.len(), 2 * parent.boundary_edges.len());
            assert_eq!(child.boundary_loops(), parent.boundary_loops());
            assert_eq!(child.n_fixed, parent.n_fixed);
            // The parent's nodes keep their places; new node N + e is the (projected) midpoint
            // of parent edge e.
            let n = parent.points.len();
            assert_eq!(&child.points[..n], &parent.points[..]);
            let on_boundary: std::collections::HashSet<u32> =
                parent.boundary_edge_ids.iter().copied().collect();
            for (e, &[a, b]) in parent.edges.iter().enumerate() {
                let mid = (parent.points[a as usize] + parent.points[b as usize]) * 0.5;
                let p = child.points[n + e];
                if on_boundary.contains(&(e as u32)) {
                    let len = (parent.points[a as usize] - parent.points[b as usize]).length();
                    assert!(
                        (p - mid).length() < 0.5 * len,
                        "{}: projected too far",
                        ex.name
                    );
                } else {
                    assert_eq!(p, mid);
                }
            }
            // Children with no projected midpoint are similar to their parent: same quality.
            let qp = parent.qualities();
            let qc = child.qualities();
            for (c, tri) in child.triangles.iter().enumerate() {
                let projected = tri
                    .iter()
                    .any(|&v| v as usize >= n && on_boundary.contains(&(v - n as u32)));
                if !projected {
                    assert!(
                        (qc[c] - qp[c / 4]).abs() < 1e-9,
                        "{}: child {c} q {} parent q {}",
                        ex.name,
                        qc[c],
                        qp[c / 4]
                    );
                }
            }
            // Each half of a boundary edge carries the parent edge's tag.
            for (i, &[a, b]) in child.boundary_edges.iter().enumerate() {
                let m = a.max(b) as usize - n;
                let j = parent
                    .boundary_edge_ids
                    .iter()
                    .position(|&e| e as usize == m)
                    .unwrap();
                assert_eq!(child.boundary_tags[i], parent.boundary_tags[j]);
                assert_eq!(child.tag_names, parent.tag_names);
            }
            parent = child;
        }
        // Quality: only children with a projected boundary midpoint can differ from their
        // parents (checked exactly above), where the boundary is curved: by the sagitta of
        // the parent's boundary edge against its triangle's height. The geometry-based holes
        // have boundary edges turning by up to 25° on their holes (the size function's
        // choice at α = 0.4: edges of 0.1 on circles of radius 0.25), whose worst child
        // loses about 0.075 over two levels; the other cases under 0.03.
        let q2 = parent.quality_stats().q_min;
        let allowed = if ex.name == "holes" { 0.1 } else { 0.03 };
        assert!(
            q2 >= q0 - allowed && q2 >= 0.7,
            "{}: q_min {q0} fell to {q2} after two levels",
            ex.name
        );
    }
}

#[test]
fn refined_disc_stays_on_the_circle_and_keeps_q_min() {
    let scene = examples::scene("disc-graded").unwrap();
    let g = scene.geometry.clone();
    let mesh = generate(scene.clone()).unwrap().mesh;
    let q0 = mesh.quality_stats().q_min;
    let fine = refine(&mesh, &*g, 3, Parallelism::Rayon);
    fine.validate_on(&*g, &scene.fixed, false).unwrap();
    assert_eq!(fine.triangles.len(), 64 * mesh.triangles.len());
    for &v in &fine.boundary_nodes {
        let r = fine.points[v as usize].length();
        assert!((r - 1.0).abs() < 1e-10, "boundary node {v} at radius {r}");
    }
    // Only children with a projected boundary midpoint differ from their parents, slightly
    // (the bound of the test above; measured 0.024 on the multilevel mesh, 0.01 on the
    // paper's).
    let q3 = fine.quality_stats().q_min;
    assert!(q3 >= q0 - 0.03 && q3 <= q0 + 0.01, "q_min {q0} -> {q3}");
    // Three levels at once equal three single levels.
    let mut step = mesh.clone();
    for _ in 0..3 {
        step = refine(&step, &*g, 1, Parallelism::Sequential);
    }
    assert_eq!(step, fine);
    assert_eq!(bits(&step), bits(&fine));
}

#[test]
fn sequential_and_rayon_agree_bit_for_bit() {
    for name in ["disc-graded", "lshape", "two-circles"] {
        let (mesh, scene) = mesh_of(name);
        let g = &*scene.geometry;
        let a = refine(&mesh, g, 3, Parallelism::Sequential);
        let b = refine(&mesh, g, 3, Parallelism::Rayon);
        assert_eq!(a, b);
        assert_eq!(bits(&a), bits(&b));
        b.validate().unwrap();
    }
}

#[test]
fn zero_levels_copy() {
    let (mesh, scene) = mesh_of("lshape");
    assert_eq!(
        refine(&mesh, &*scene.geometry, 0, Parallelism::Sequential),
        mesh
    );
}

/// The 6-node checks shared by the straight and curved variants.
fn check_quadratic(lin: &Mesh, quad: &Mesh, g: &dyn Distance, curved: bool) {
    quad.validate().unwrap();
    assert_eq!(quad.order(), 2);
    let n = lin.points.len();
    assert_eq!(quad.points.len(), n + lin.edges.len());
    assert_eq!(&quad.points[..n], &lin.points[..]);
    assert_eq!(quad.triangles, lin.triangles);
    let mid = quad.mid_nodes.as_ref().unwrap();
    let em = quad.edge_midpoints.as_ref().unwrap();
    let boundary: std::collections::HashSet<[u32; 2]> = lin
        .boundary_edges
        .iter()
        .map(|&[a, b]| [a.min(b), a.max(b)])
        .collect();
    for (t, tri) in quad.triangles.iter().enumerate() {
        let nodes = quad.element_nodes(t);
        assert_eq!(nodes.len(), 6);
        for k in 0..3 {
            let (a, b) = (tri[k], tri[(k + 1) % 3]);
            let want = (quad.points[a as usize] + quad.points[b as usize]) * 0.5;
            let got = quad.points[mid[t][k] as usize];
            assert_eq!(nodes[3 + k], mid[t][k]);
            if curved && boundary.contains(&[a.min(b), a.max(b)]) {
                assert!(g.distance(got).abs() < 1e-10 * quad.extent());
                assert!((got - want).length() < 0.5 * (quad.points[a as usize] - want).length());
            } else {
                assert_eq!(got, want, "triangle {t} local edge {k}");
            }
        }
    }
    for (e, &[a, b]) in quad.edges.iter().enumerate() {
        assert!((a as usize) < n && (b as usize) < n);
        assert!(em[e] as usize >= n);
    }
    // Boundary nodes: the corners' plus one midpoint per boundary edge.
    assert_eq!(
        quad.boundary_nodes.len(),
        lin.boundary_nodes.len() + lin.boundary_edges.len()
    );
    for (i, &e) in quad.boundary_edge_ids.iter().enumerate() {
        assert!(quad.boundary_nodes.binary_search(&em[e as usize]).is_ok());
        assert_eq!(quad.boundary_tags[i], lin.boundary_tags[i]);
    }
}

#[test]
fn six_node_meshes_have_the_right_midpoints() {
    for name in ["disc", "lshape", "holes"] {
        let (lin, scene) = mesh_of(name);
        let g = &*scene.geometry;
        let straight = to_quadratic(&lin, g, false);
        check_quadratic(&lin, &straight, g, false);
        straight.validate_on(g, &scene.fixed, false).unwrap();
        let curved = to_quadratic(&lin, g, true);
        check_quadratic(&lin, &curved, g, true);
        curved.validate_on(g, &scene.fixed, true).unwrap();
        // Refining a 6-node mesh refines its corners.
        let r = refine(&straight, g, 1, Parallelism::Rayon);
        assert_eq!(r, refine(&lin, g, 1, Parallelism::Rayon));
        // Converting twice gives the same mesh.
        assert_eq!(to_quadratic(&straight, g, false), straight);
    }
}

#[test]
fn curved_disc_midpoints_lie_on_the_circle() {
    let (lin, scene) = mesh_of("disc");
    let quad = to_quadratic(&lin, &*scene.geometry, true);
    let em = quad.edge_midpoints.as_ref().unwrap();
    for &e in &quad.boundary_edge_ids {
        let r = quad.points[em[e as usize] as usize].length();
        assert!((r - 1.0).abs() < 1e-11, "midpoint at radius {r}");
    }
    let straight = to_quadratic(&lin, &*scene.geometry, false);
    let em = straight.edge_midpoints.as_ref().unwrap();
    for &e in &straight.boundary_edge_ids {
        let r = straight.points[em[e as usize] as usize].length();
        assert!(r < 1.0 - 1e-6, "straight midpoint at radius {r}");
    }
    assert_eq!(DVec2::ZERO, straight.points[4]);
}
