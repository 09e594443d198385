//! Grids over a bounding box, counted with checked arithmetic: one [`grid_points`] for every
//! grid (the mesher's start grid, the size function's `h0/2` grid), so a request too large is
//! refused with a message instead of overflowing; and Step 0's hexagonal grid itself
//! ([`start_grid_size`], [`hex_grid`], reserved fallibly through [`crate::limits`]).

use glam::DVec2;

use crate::bbox::BBox;
use crate::error::MeshError;

/// The most points of the mesher's start grid (Step 0).
pub const START_GRID_LIMIT: u64 = 60_000_000;

/// The `(nx, ny)` of Step 0's hexagonal grid of spacing `h0` over `bbox` (rows `h0·√3/2`
/// apart), counted by `grid_points` as "the start grid", at most 60 000 000 points.
pub fn start_grid_size(bbox: BBox, h0: f64) -> Result<(usize, usize), MeshError> {
    let s = bbox.size();
    grid_points(
        "start grid",
        [s.x, s.y],
        h0,
        h0 * 3f64.sqrt() / 2.0,
        START_GRID_LIMIT,
    )
}

/// Step 0's hexagonal grid (the paper's Step 0): `nx × ny` points (from
/// [`start_grid_size`]), row `j` at `min.y + j·h0·√3/2`, point `i` of it at
/// `min.x + i·h0`, odd rows shifted by `h0/2`; row by row. Reserved fallibly.
pub fn hex_grid(bbox: BBox, h0: f64, nx: usize, ny: usize) -> Result<Vec<DVec2>, MeshError> {
    let dy = h0 * 3f64.sqrt() / 2.0;
    let mut grid = crate::limits::try_vec("the start grid", nx.saturating_mul(ny))?;
    for j in 0..ny {
        let shift = if j % 2 == 1 { h0 / 2.0 } else { 0.0 };
        for i in 0..nx {
            grid.push(DVec2::new(
                bbox.min[0] + i as f64 * h0 + shift,
                bbox.min[1] + j as f64 * dy,
            ));
        }
    }
    Ok(grid)
}

/// The number of points `nx × ny` of a grid of spacings `dx`, `dy` over a box of `extent`
/// (`floor(extent / spacing + 1e-9) + 1` per axis), counted in floating point so that no
/// spacing or extent overflows: an extent that is not finite or a count above `limit` is an
/// error naming the grid (`what`), its spacing and the count.
pub fn grid_points(
    what: &'static str,
    extent: [f64; 2],
    dx: f64,
    dy: f64,
    limit: u64,
) -> Result<(usize, usize), MeshError> {
    let count = |e: f64, s: f64| (e / s + 1e-9).floor() + 1.0;
    let (nx, ny) = (count(extent[0], dx), count(extent[1], dy));
    let points = nx * ny;
    // Each axis has at least one point (a negative spacing gives negative counts, whose
    // product could look fine).
    let fits = points.is_finite() && nx >= 1.0 && ny >= 1.0 && points <= limit as f64;
    if !(extent[0].is_finite() && extent[1].is_finite() && fits) {
        return Err(MeshError::GridTooLarge {
            what,
            spacing: dx,
            extent,
            points,
            limit,
        });
    }
    Ok((nx as usize, ny as usize))
}

/// Step 0's hexagonal grid of spacing `h0` over `bb` (`nx × ny` points, counted by
/// [`grid_points`]), kept where `d < geps`: the start of `Mesher::new` and of
/// the grown part in `set_geometry`. A NaN distance and a grid with no point inside are errors.
pub(crate) fn hex_grid_inside(
    geometry: &dyn crate::distance::Distance,
    bb: BBox,
    h0: f64,
    nx: usize,
    ny: usize,
    geps: f64,
) -> Result<Vec<DVec2>, MeshError> {
    let grid = hex_grid(bb, h0, nx, ny)?;
    let mut d = Vec::new();
    geometry.distance_many(&grid, &mut d);
    if let Some(k) = d.iter().position(|x| x.is_nan()) {
        return Err(MeshError::BadDistance {
            value: d[k],
            x: grid[k].x,
            y: grid[k].y,
        });
    }
    let inside: Vec<DVec2> = grid
        .iter()
        .zip(&d)
        .filter(|(_, d)| **d < geps)
        .map(|(p, _)| *p)
        .collect();
    if !inside.iter().any(|&p| geometry.distance(p) < 0.0) {
        return Err(MeshError::EmptyDomain { h0 });
    }
    Ok(inside)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_counts_are_checked_for_tiny_spacings_and_huge_boxes() {
        assert_eq!(grid_points("grid", [1.0, 2.0], 0.5, 0.5, 100), Ok((3, 5)));
        // h0 = 1e-20 on the unit box: 1e40 points, refused (no overflow, no wrap to 0).
        let e = grid_points("start grid", [2.0, 2.0], 1e-20, 1e-20, 60_000_000).unwrap_err();
        let msg = e.to_string();
        assert!(msg.contains("start grid") && msg.contains("4e40"), "{msg}");
        // A ±1e300 box at h0 = 0.1, and a box whose extent overflows.
        assert!(grid_points("grid", [2e300, 2e300], 0.1, 0.1, 60_000_000).is_err());
        let e = grid_points("grid", [f64::INFINITY, 1.0], 0.1, 0.1, 60_000_000).unwrap_err();
        assert!(e.to_string().contains("inf"), "{e}");
        // The same box at a spacing that fits is fine.
        assert_eq!(
            grid_points("grid", [2e300, 2e300], 1e299, 1e299, 1000),
            Ok((21, 21))
        );
    }

    #[test]
    fn the_start_grid_is_hexagonal_over_the_box() {
        let bb = BBox::new([-1.0, 0.0], [1.0, 1.0]);
        let (nx, ny) = start_grid_size(bb, 0.5).unwrap();
        // 2 / 0.5 + 1 = 5 columns; rows 0.433 apart: floor(1 / 0.433) + 1 = 3.
        assert_eq!((nx, ny), (5, 3));
        let g = hex_grid(bb, 0.5, nx, ny).unwrap();
        assert_eq!(g.len(), 15);
        let dy = 0.25 * 3f64.sqrt();
        assert_eq!(g[0], DVec2::new(-1.0, 0.0));
        assert_eq!(g[4], DVec2::new(1.0, 0.0));
        // The second row is shifted by h0/2.
        assert_eq!(g[5], DVec2::new(-0.75, dy));
        assert_eq!(g[14], DVec2::new(1.0, 2.0 * dy));
        // Every neighbour in a row is h0 away, and across rows too (equilateral).
        assert!(((g[5] - g[0]).length() - 0.5).abs() < 1e-15);
        assert!(((g[6] - g[5]).length() - 0.5).abs() < 1e-15);
        // The count is checked: a tiny h0 and a bad one are refused, not wrapped.
        assert!(start_grid_size(bb, 1e-20).is_err());
        assert!(start_grid_size(bb, -0.5).is_err());
        assert!(start_grid_size(bb, f64::NAN).is_err());
    }
}
