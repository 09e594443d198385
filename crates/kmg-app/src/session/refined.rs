//! A refined copy of the mesher's mesh ([`Refined`]) and what a refinement may cost.

use std::sync::Arc;

use kmg_core::{Histogram, Mesh, QualityStats};

use crate::gpu_mesh::MeshLayer;

/// The most triangles a refinement may make in the studio.
pub const MAX_REFINED_TRIANGLES: usize = 8_000_000;

/// Bytes the studio holds per triangle of a refined mesh on top of the mesh itself: its
/// quality (8) and the picture's triangle and edge vertices (about 1.5 edges a triangle),
/// twice (the buffers built on the worker and their copy in the GPU's memory, which is the
/// machine's own under a software renderer).
pub const STUDIO_BYTES_PER_REFINED_TRIANGLE: u64 = 8 + 2
    * (3 * std::mem::size_of::<crate::gpu_mesh::TriVertex>() as u64
        + 3 * std::mem::size_of::<[f32; 2]>() as u64);

/// The peak memory of a studio refinement, in bytes, of a 3-node mesh with `nodes` nodes,
/// `edges` edges and `triangles` triangles, `levels` times: the core's estimate
/// ([`kmg_core::refine::refine_memory_of_counts`], the boundary edges counted as
/// `2E - 3T`) plus [`STUDIO_BYTES_PER_REFINED_TRIANGLE`] per refined triangle.
pub fn refine_memory(nodes: usize, edges: usize, triangles: usize, levels: usize) -> u64 {
    let (n, e, t) = (nodes as u64, edges as u64, triangles as u64);
    let boundary = (2 * e).saturating_sub(3 * t);
    let core = kmg_core::refine::refine_memory_of_counts(n, e, t, boundary, levels);
    let refined = t.saturating_mul(4u64.saturating_pow(levels.min(31) as u32));
    core.saturating_add(refined.saturating_mul(STUDIO_BYTES_PER_REFINED_TRIANGLE))
}

/// A refined copy of the mesher's mesh, shown instead of it (made on a helper thread).
pub struct Refined {
    /// How many refinement levels.
    pub levels: usize,
    /// The refined mesh (validated).
    pub mesh: Mesh,
    /// The quality of each triangle.
    pub qualities: Vec<f64>,
    /// Their statistics.
    pub stats: QualityStats,
    /// Their histogram.
    pub histogram: Histogram,
    /// The GPU-ready buffers.
    pub layer: Arc<MeshLayer>,
    /// Milliseconds on the helper: the refinement, the check (`validate`) and the qualities
    /// with the buffers (the last two side by side).
    pub times_ms: [f64; 3],
}
