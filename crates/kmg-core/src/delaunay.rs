//! Delaunay triangulation of the current nodes through spade.

use glam::DVec2;
use spade::{DelaunayTriangulation, Point2, Triangulation};

use crate::error::MeshError;

/// Counter-clockwise Delaunay triangles of `points`, indexed as the input.
///
/// Uses spade's `bulk_load_stable`, which keeps the input order; it silently drops exact
/// duplicates, so the vertex count is checked and an error returned if any was dropped.
pub fn delaunay(points: &[DVec2]) -> Result<Vec<[u32; 3]>, MeshError> {
    let verts: Vec<Point2<f64>> = points.iter().map(|p| Point2::new(p.x, p.y)).collect();
    let tri: DelaunayTriangulation<Point2<f64>> = DelaunayTriangulation::bulk_load_stable(verts)
        .map_err(|e| MeshError::Triangulation(format!("{e:?}")))?;
    if tri.num_vertices() != points.len() {
        return Err(MeshError::Triangulation(format!(
            "{} of {} points are exact duplicates",
            points.len() - tri.num_vertices(),
            points.len()
        )));
    }
    Ok(tri
        .inner_faces()
        .map(|f| {
            let [a, b, c] = f.vertices();
            [
                a.fix().index() as u32,
                b.fix().index() as u32,
                c.fix().index() as u32,
            ]
        })
        .collect())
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
        let dup = [DVec2::ZERO, DVec2::X, DVec2::Y, DVec2::X];
        assert!(delaunay(&dup).is_err());
    }
}
