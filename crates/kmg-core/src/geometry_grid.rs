//! Grids over a bounding box, counted with checked arithmetic, and the memory a request
//! needs: one [`grid_points`] for every grid (the mesher's start grid, the size function's
//! `h0/2` grid), an estimate compared with the memory this process may use
//! ([`memory_limit`], [`check_memory`]), and fallible reservation of the large buffers
//! ([`try_vec`]), so a request too large is refused with a message instead of aborting.

use crate::error::MeshError;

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
    let fits = points.is_finite() && points >= 1.0 && points <= limit as f64;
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

/// The memory, in bytes, this process may use: [`crate::refine::memory_limit`] (the smaller
/// of `MemAvailable` and what `ulimit -v` leaves), or `KMG_MEMORY_LIMIT` (bytes) when set;
/// `u64::MAX` where none is known.
pub fn memory_limit() -> u64 {
    crate::refine::memory_limit().map_or(u64::MAX, |(bytes, _)| bytes)
}

/// Refuses a request whose estimated memory `bytes` exceeds [`memory_limit`], naming the
/// estimate, the limit and what needs it.
pub fn check_memory(what: &'static str, bytes: f64) -> Result<(), MeshError> {
    let limit = memory_limit();
    if !(bytes <= limit as f64) {
        return Err(MeshError::OutOfMemory { what, bytes, limit });
    }
    Ok(())
}

/// An empty vector with room for `n` elements, or an error naming the buffer and its size
/// when the allocation fails (instead of aborting the process).
pub fn try_vec<T>(what: &'static str, n: usize) -> Result<Vec<T>, MeshError> {
    let mut v = Vec::new();
    v.try_reserve_exact(n).map_err(|_| MeshError::OutOfMemory {
        what,
        bytes: n as f64 * std::mem::size_of::<T>() as f64,
        limit: memory_limit(),
    })?;
    Ok(v)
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
    fn memory_estimates_above_the_limit_are_refused() {
        assert!(check_memory("test", 1024.0).is_ok());
        let e = check_memory("the start grid", 1e30)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("the start grid") && e.contains("MiB this process may use"),
            "{e}"
        );
        assert!(try_vec::<u64>("huge buffer", usize::MAX / 4).is_err());
        assert!(try_vec::<u64>("small buffer", 10).unwrap().capacity() >= 10);
    }
}
