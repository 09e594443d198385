//! Delaunay triangulation of the current nodes through spade.

use glam::DVec2;
use spade::{ConstrainedDelaunayTriangulation, DelaunayTriangulation, Point2, Triangulation};

use crate::error::MeshError;

/// Triangles and, for each, its neighbour across each local edge (`u32::MAX`: none).
pub type TrianglesWithNeighbours = (Vec<[u32; 3]>, Vec<[u32; 3]>);

/// Counter-clockwise Delaunay triangles of `points`, indexed as the input.
///
/// Uses spade's `bulk_load_stable`, which keeps the input order; it silently drops exact
/// duplicates, so the vertex count is checked and an error returned if any was dropped.
pub fn delaunay(points: &[DVec2]) -> Result<Vec<[u32; 3]>, MeshError> {
    Ok(delaunay_with_neighbours(points)?.0)
}

/// The Delaunay triangles and, for each, the triangle across its local edge `k` (from corner
/// `k` to corner `k + 1`), or `u32::MAX` on the convex hull — read off spade's half-edges,
/// so no sorting is needed.
pub fn delaunay_with_neighbours(points: &[DVec2]) -> Result<TrianglesWithNeighbours, MeshError> {
    // A coordinate below spade's smallest (≈ 1.8e-43, e.g. a node projected onto the line
    // y = 0 of the hook) is rounded to zero, not an error (`TooSmall`).
    let verts: Vec<Point2<f64>> = points
        .iter()
        .map(|p| spade::mitigate_underflow(Point2::new(p.x, p.y)))
        .collect();
    let tri: DelaunayTriangulation<Point2<f64>> = DelaunayTriangulation::bulk_load_stable(verts)
        .map_err(|e| MeshError::Triangulation(format!("{e:?}")))?;
    if tri.num_vertices() != points.len() {
        return Err(MeshError::Triangulation(format!(
            "{} of {} points are exact duplicates",
            points.len() - tri.num_vertices(),
            points.len()
        )));
    }
    let mut position = vec![u32::MAX; tri.num_all_faces()];
    for (k, f) in tri.inner_faces().enumerate() {
        position[f.fix().index()] = k as u32;
    }
    let mut triangles = Vec::with_capacity(tri.num_inner_faces());
    let mut neighbours = Vec::with_capacity(tri.num_inner_faces());
    for f in tri.inner_faces() {
        let edges = f.adjacent_edges();
        triangles.push(edges.map(|e| e.from().fix().index() as u32));
        neighbours.push(edges.map(|e| position[e.rev().face().fix().index()]));
    }
    Ok((triangles, neighbours))
}

/// The constrained Delaunay triangles of `points` with every edge of `edges` kept (spade's
/// `ConstrainedDelaunayTriangulation`), and their neighbours, as
/// [`delaunay_with_neighbours`]. An error where points are exact duplicates or a constraint
/// could not be kept (two that cross, or a point on one).
pub(crate) fn constrained_with_neighbours(
    points: &[DVec2],
    edges: &[[u32; 2]],
) -> Result<TrianglesWithNeighbours, MeshError> {
    let verts: Vec<Point2<f64>> = points
        .iter()
        .map(|p| spade::mitigate_underflow(Point2::new(p.x, p.y)))
        .collect();
    let list: Vec<[usize; 2]> = edges
        .iter()
        .map(|e| [e[0] as usize, e[1] as usize])
        .collect();
    let mut conflicts = 0usize;
    let tri: ConstrainedDelaunayTriangulation<Point2<f64>> =
        ConstrainedDelaunayTriangulation::try_bulk_load_cdt(verts, list, |_| conflicts += 1)
            .map_err(|e| MeshError::Triangulation(format!("{e:?}")))?;
    if tri.num_vertices() != points.len() {
        return Err(MeshError::Triangulation(format!(
            "{} of {} points are exact duplicates",
            points.len() - tri.num_vertices(),
            points.len()
        )));
    }
    if conflicts > 0 || tri.num_constraints() != edges.len() {
        return Err(MeshError::Triangulation(format!(
            "{} of {} interface edges could not be kept",
            edges.len() - tri.num_constraints().min(edges.len()),
            edges.len()
        )));
    }
    let mut position = vec![u32::MAX; tri.num_all_faces()];
    for (k, f) in tri.inner_faces().enumerate() {
        position[f.fix().index()] = k as u32;
    }
    let mut triangles = Vec::with_capacity(tri.num_inner_faces());
    let mut neighbours = Vec::with_capacity(tri.num_inner_faces());
    for f in tri.inner_faces() {
        let edges = f.adjacent_edges();
        triangles.push(edges.map(|e| e.from().fix().index() as u32));
        neighbours.push(edges.map(|e| position[e.rev().face().fix().index()]));
    }
    Ok((triangles, neighbours))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::quality::signed_area;

    #[test]
    fn triangulates_a_square_counter_clockwise() {
        let p = [
            DVec2::new(0.0, 0.0),
            DVec2::new(1.0, 0.0),
            DVec2::new(1.0, 1.0),
            DVec2::new(0.0, 1.0),
            DVec2::new(0.4, 0.6),
        ];
        let t = delaunay(&p).unwrap();
        assert_eq!(t.len(), 4);
        for tri in &t {
            assert!(signed_area(p[tri[0] as usize], p[tri[1] as usize], p[tri[2] as usize]) > 0.0);
        }
        let (t2, n2) = delaunay_with_neighbours(&p).unwrap();
        assert_eq!(t2, t);
        // Neighbours are symmetric and share the edge, reversed.
        for (i, tri) in t2.iter().enumerate() {
            for k in 0..3 {
                let u = n2[i][k];
                if u == u32::MAX {
                    continue;
                }
                let (a, b) = (tri[k], tri[(k + 1) % 3]);
                let o = t2[u as usize];
                let j = (0..3)
                    .find(|&j| o[j] == b && o[(j + 1) % 3] == a)
                    .expect("shared edge");
                assert_eq!(n2[u as usize][j], i as u32);
            }
        }
        let dup = [DVec2::ZERO, DVec2::X, DVec2::Y, DVec2::X];
        assert!(delaunay(&dup).is_err());
    }
}
