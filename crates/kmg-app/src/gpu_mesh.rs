//! The GPU mesh layer, a leaf module (it uses nothing else of the studio): what the viewport
//! shows of the mesher ([`Shown`]), built on the CPU into flat vertex and instance buffers
//! ([`MeshLayer`], mirrored field for field in the WGSL of `shaders/`), rebuilt only when the
//! session's version changes, plus the per-frame [`FrameDraw`] counts that tests read and the
//! picking of nodes and triangles. The session, its worker and the renderer all build on it.

use bytemuck::{Pod, Zeroable};
use egui::Color32;
use kmg_core::{BBox, DVec2};
use rayon::prelude::*;

/// What the viewport shows: the mesher's live state or a refined mesh.
#[derive(Clone, Copy)]
pub struct Shown<'a> {
    /// Node positions; the first `n_fixed` are the fixed points.
    pub points: &'a [DVec2],
    /// Triangles (counter-clockwise).
    pub triangles: &'a [[u32; 3]],
    /// Unique edges.
    pub edges: &'a [[u32; 2]],
    /// Number of fixed points.
    pub n_fixed: usize,
    /// The medial-axis points of the size function.
    pub medial_axis: &'a [DVec2],
    /// The scene's bounding box.
    pub bbox: BBox,
    /// A typical edge length when there are no edges yet (h0).
    pub h0: f64,
    /// The quality of each triangle.
    pub qualities: &'a [f64],
}

/// Triangles (or edges) a task of the parallel buffer fill takes.
const FILL_CHUNK: usize = 16_384;

/// One corner of a filled triangle (`shaders/triangles.wgsl`).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct TriVertex {
    /// World position relative to [`MeshLayer::origin`].
    pub pos: [f32; 2],
    /// The triangle's quality (the same at its three corners).
    pub q: f32,
}

/// A round marker (`shaders/points.wgsl`).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct PointInstance {
    /// World position relative to the origin.
    pub pos: [f32; 2],
    /// Radius in physical pixels.
    pub radius_px: f32,
    /// Packed RGBA8 (red in the lowest byte).
    pub color: u32,
}

/// A thick segment (`shaders/segments.wgsl`).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct SegmentInstance {
    /// First end, relative to the origin.
    pub a: [f32; 2],
    /// Second end, relative to the origin.
    pub b: [f32; 2],
    /// Width in physical pixels.
    pub width_px: f32,
    /// Packed RGBA8.
    pub color: u32,
}

static VERSIONS: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(1);

/// A fresh [`MeshLayer::version`], unique in the process (layers are built on the mesher's
/// worker, its helpers and the UI thread).
pub fn next_version() -> u64 {
    VERSIONS.fetch_add(1, std::sync::atomic::Ordering::Relaxed)
}

/// Packs a colour for the shaders' `unpack4x8unorm`.
pub fn pack(c: Color32) -> u32 {
    let [r, g, b, a] = c.to_srgba_unmultiplied();
    u32::from_le_bytes([r, g, b, a])
}

/// Colour of free nodes.
pub const NODE_COLOR: Color32 = Color32::from_rgb(245, 245, 245);
/// Colour of fixed-point handles.
pub const FIXED_COLOR: Color32 = Color32::from_rgb(255, 140, 0);
/// Colour of medial-axis points.
pub const MEDIAL_COLOR: Color32 = Color32::from_rgb(255, 40, 200);
/// Colour of the boundary.
pub const BOUNDARY_COLOR: Color32 = Color32::from_rgb(20, 20, 20);

/// Radius of a free node, in points.
pub const NODE_RADIUS: f32 = 2.5;
/// Radius of a fixed-point handle, in points.
pub const FIXED_RADIUS: f32 = 6.0;
/// Radius of a medial-axis point, in points.
pub const MEDIAL_RADIUS: f32 = 2.0;
/// Width of the boundary, in points.
pub const BOUNDARY_WIDTH: f32 = 2.5;

/// The geometry of the mesh as GPU-ready buffers; changes with every step.
#[derive(Clone, Debug, Default)]
pub struct MeshLayer {
    /// The session version it was built from.
    pub version: u64,
    /// World origin subtracted from every position (keeps f32 precise).
    pub origin: DVec2,
    /// Three vertices per triangle.
    pub triangles: Vec<TriVertex>,
    /// Two vertices per edge.
    pub edges: Vec<[f32; 2]>,
    /// One instance per boundary edge.
    pub boundary: Vec<SegmentInstance>,
    /// One instance per free node (the Step-0 nodes before the first triangulation).
    pub nodes: Vec<PointInstance>,
    /// One instance per fixed point (the handles).
    pub fixed: Vec<PointInstance>,
    /// One instance per medial-axis point.
    pub medial_axis: Vec<PointInstance>,
    /// Mean edge length in world units (h0 before the first triangulation).
    pub mean_edge: f64,
}

impl MeshLayer {
    /// Builds the buffers from what the session shows (the mesher's current state or a
    /// refined mesh); sizes are in physical pixels.
    pub fn build(shown: Shown<'_>, version: u64, pixels_per_point: f32) -> Self {
        let boundary = boundary_edges(shown.triangles);
        Self::build_with_boundary(shown, &boundary, version, pixels_per_point)
    }

    /// [`MeshLayer::build`] with the boundary edges known (a refined mesh's
    /// `boundary_edges`): no search over every triangle edge for them.
    pub fn build_with_boundary(
        shown: Shown<'_>,
        boundary: &[[u32; 2]],
        version: u64,
        pixels_per_point: f32,
    ) -> Self {
        let bb = shown.bbox;
        let origin = DVec2::new(0.5 * (bb.min[0] + bb.max[0]), 0.5 * (bb.min[1] + bb.max[1]));
        let rel = |p: DVec2| [(p.x - origin.x) as f32, (p.y - origin.y) as f32];
        let p = shown.points;
        let t = shown.triangles;
        let q = shown.qualities;
        let n_fixed = shown.n_fixed.min(p.len());
        let ppp = pixels_per_point.max(0.1);

        // Each triangle's and edge's vertices have their own slots: filled in parallel
        // chunks, the same buffers as one loop.
        let nt = t.len().min(q.len());
        let mut triangles = vec![TriVertex::zeroed(); 3 * nt];
        triangles
            .par_chunks_mut(3 * FILL_CHUNK)
            .zip(t[..nt].par_chunks(FILL_CHUNK))
            .zip(q[..nt].par_chunks(FILL_CHUNK))
            .for_each(|((out, tris), qs)| {
                for ((slot, tri), &qk) in out.chunks_exact_mut(3).zip(tris).zip(qs) {
                    for (s, &v) in slot.iter_mut().zip(tri) {
                        *s = TriVertex {
                            pos: rel(p[v as usize]),
                            q: qk as f32,
                        };
                    }
                }
            });
        let mut edges = vec![[0.0f32; 2]; 2 * shown.edges.len()];
        edges
            .par_chunks_mut(2 * FILL_CHUNK)
            .zip(shown.edges.par_chunks(FILL_CHUNK))
            .for_each(|(out, es)| {
                for (slot, e) in out.chunks_exact_mut(2).zip(es) {
                    slot[0] = rel(p[e[0] as usize]);
                    slot[1] = rel(p[e[1] as usize]);
                }
            });
        // The mean edge length in one sequential sum (the same bits as before).
        let sum: f64 = shown
            .edges
            .iter()
            .map(|e| (p[e[0] as usize] - p[e[1] as usize]).length())
            .sum();
        let mean_edge = if shown.edges.is_empty() {
            shown.h0
        } else {
            sum / shown.edges.len() as f64
        };
        let boundary = boundary
            .iter()
            .map(|&[a, b]| SegmentInstance {
                a: rel(p[a as usize]),
                b: rel(p[b as usize]),
                width_px: BOUNDARY_WIDTH * ppp,
                color: pack(BOUNDARY_COLOR),
            })
            .collect();
        let marker = |q: DVec2, r: f32, c: Color32| PointInstance {
            pos: rel(q),
            radius_px: r * ppp,
            color: pack(c),
        };
        let nodes = p[n_fixed..]
            .iter()
            .map(|&q| marker(q, NODE_RADIUS, NODE_COLOR))
            .collect();
        let fixed = p[..n_fixed]
            .iter()
            .map(|&q| marker(q, FIXED_RADIUS, FIXED_COLOR))
            .collect();
        let medial_axis = shown
            .medial_axis
            .iter()
            .map(|&q| marker(q, MEDIAL_RADIUS, MEDIAL_COLOR))
            .collect();
        Self {
            version,
            origin,
            triangles,
            edges,
            boundary,
            nodes,
            fixed,
            medial_axis,
            mean_edge,
        }
    }
}

/// The edges used by exactly one triangle, each as `[a, b]` in the triangle's (counter-clockwise)
/// order, sorted by their smaller node.
pub fn boundary_edges(triangles: &[[u32; 3]]) -> Vec<[u32; 2]> {
    let mut keys: Vec<(u64, [u32; 2])> = Vec::with_capacity(3 * triangles.len());
    for t in triangles {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            keys.push(((u64::from(a.min(b)) << 32) | u64::from(a.max(b)), [a, b]));
        }
    }
    keys.sort_unstable_by_key(|k| k.0);
    let mut out = Vec::new();
    let mut i = 0;
    while i < keys.len() {
        let mut j = i + 1;
        while j < keys.len() && keys[j].0 == keys[i].0 {
            j += 1;
        }
        if j - i == 1 {
            out.push(keys[i].1);
        }
        i = j;
    }
    out
}

/// Which layers are shown.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Layers {
    /// Mesh edges.
    pub edges: bool,
    /// Free nodes.
    pub nodes: bool,
    /// Fixed-point handles.
    pub fixed: bool,
    /// The boundary.
    pub boundary: bool,
    /// The medial-axis points.
    pub medial_axis: bool,
}

impl Default for Layers {
    fn default() -> Self {
        Self {
            edges: true,
            nodes: true,
            fixed: true,
            boundary: true,
            medial_axis: false,
        }
    }
}

/// What one frame of the viewport drew: primitive counts per layer (0 for a hidden layer).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FrameDraw {
    /// Filled triangles.
    pub triangles: usize,
    /// Edge lines.
    pub edges: usize,
    /// Boundary segments.
    pub boundary_segments: usize,
    /// Free-node markers.
    pub nodes: usize,
    /// Fixed-point handles.
    pub fixed_points: usize,
    /// Medial-axis markers.
    pub medial_axis_points: usize,
    /// Opacity of the edge lines (they fade out when shorter than a few pixels).
    pub edge_alpha: f32,
}

impl FrameDraw {
    /// The counts for `layer` with `layers` shown and edges `edge_px` points long on average.
    pub fn of(layer: &MeshLayer, layers: Layers, edge_px: f64) -> Self {
        // Edges fade in between 3 and 10 points; nodes show when edges are over 8 points long
        // (always before the first triangulation: the Step-0 nodes are all there is).
        let edge_alpha = (((edge_px - 3.0) / 7.0).clamp(0.0, 1.0) * 0.55) as f32;
        let pre_triangulation = layer.triangles.is_empty();
        let show_nodes = layers.nodes && (pre_triangulation || edge_px > 8.0);
        Self {
            triangles: layer.triangles.len() / 3,
            edges: if layers.edges && edge_alpha > 0.0 {
                layer.edges.len() / 2
            } else {
                0
            },
            boundary_segments: if layers.boundary {
                layer.boundary.len()
            } else {
                0
            },
            nodes: if show_nodes { layer.nodes.len() } else { 0 },
            fixed_points: if layers.fixed { layer.fixed.len() } else { 0 },
            medial_axis_points: if layers.medial_axis {
                layer.medial_axis.len()
            } else {
                0
            },
            edge_alpha,
        }
    }
}

/// The node nearest to `p` within `radius`, if any.
pub fn pick_node(points: &[DVec2], p: DVec2, radius: f64) -> Option<usize> {
    let r2 = radius * radius;
    let mut best: Option<(usize, f64)> = None;
    for (i, q) in points.iter().enumerate() {
        let d2 = (*q - p).length_squared();
        if d2 <= r2 && best.is_none_or(|(_, b)| d2 < b) {
            best = Some((i, d2));
        }
    }
    best.map(|(i, _)| i)
}

/// The triangle containing `p`, if any.
pub fn pick_triangle(points: &[DVec2], triangles: &[[u32; 3]], p: DVec2) -> Option<usize> {
    triangles.iter().position(|t| {
        let (Some(&a), Some(&b), Some(&c)) = (
            points.get(t[0] as usize),
            points.get(t[1] as usize),
            points.get(t[2] as usize),
        ) else {
            return false;
        };
        let s1 = (b - a).perp_dot(p - a);
        let s2 = (c - b).perp_dot(p - b);
        let s3 = (a - c).perp_dot(p - c);
        (s1 >= 0.0 && s2 >= 0.0 && s3 >= 0.0) || (s1 <= 0.0 && s2 <= 0.0 && s3 <= 0.0)
    })
}

/// The zero contour of `d` over `bbox` (slightly enlarged) by marching squares on an
/// `n × n` grid: the domain's outline as segments, for drawing before the first triangulation.
pub fn zero_contour(d: &dyn kmg_core::Distance, bbox: kmg_core::BBox, n: usize) -> Vec<[DVec2; 2]> {
    let n = n.clamp(2, 1000);
    let lo = DVec2::new(bbox.min[0], bbox.min[1]);
    let hi = DVec2::new(bbox.max[0], bbox.max[1]);
    let pad = (hi - lo) * 0.02;
    let (lo, hi) = (lo - pad, hi + pad);
    let step = (hi - lo) / n as f64;
    let at = |i: usize, j: usize| lo + DVec2::new(i as f64 * step.x, j as f64 * step.y);
    let values: Vec<f64> = (0..=n)
        .flat_map(|j| (0..=n).map(move |i| (i, j)))
        .map(|(i, j)| d.distance(at(i, j)))
        .collect();
    let v = |i: usize, j: usize| values[j * (n + 1) + i];
    let cross = |a: DVec2, b: DVec2, fa: f64, fb: f64| {
        let t = if fa == fb { 0.5 } else { fa / (fa - fb) };
        a + (b - a) * t.clamp(0.0, 1.0)
    };
    let mut out = Vec::new();
    for j in 0..n {
        for i in 0..n {
            let corners = [(i, j), (i + 1, j), (i + 1, j + 1), (i, j + 1)];
            let f: Vec<f64> = corners.iter().map(|&(a, b)| v(a, b)).collect();
            if f.iter().any(|x| !x.is_finite()) {
                continue;
            }
            let mut pts = Vec::with_capacity(4);
            for k in 0..4 {
                let (a, b) = (k, (k + 1) % 4);
                if (f[a] < 0.0) != (f[b] < 0.0) {
                    let pa = at(corners[a].0, corners[a].1);
                    let pb = at(corners[b].0, corners[b].1);
                    pts.push(cross(pa, pb, f[a], f[b]));
                }
            }
            match pts.len() {
                2 => out.push([pts[0], pts[1]]),
                4 => {
                    out.push([pts[0], pts[1]]);
                    out.push([pts[2], pts[3]]);
                }
                _ => {}
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn boundary_of_two_triangles_is_the_square() {
        let t = [[0, 1, 2], [0, 2, 3]];
        let b = boundary_edges(&t);
        assert_eq!(b, vec![[0, 1], [3, 0], [1, 2], [2, 3]]);
    }

    #[test]
    fn picking() {
        let p = [DVec2::ZERO, DVec2::X, DVec2::new(1.0, 1.0), DVec2::Y];
        let t = [[0, 1, 2], [0, 2, 3]];
        assert_eq!(pick_triangle(&p, &t, DVec2::new(0.7, 0.2)), Some(0));
        assert_eq!(pick_triangle(&p, &t, DVec2::new(0.2, 0.7)), Some(1));
        assert_eq!(pick_triangle(&p, &t, DVec2::new(1.5, 0.5)), None);
        assert_eq!(pick_node(&p, DVec2::new(0.95, 0.02), 0.1), Some(1));
        assert_eq!(pick_node(&p, DVec2::new(0.5, 0.5), 0.1), None);
    }

    #[test]
    fn colours_pack_red_first() {
        assert_eq!(pack(Color32::from_rgb(1, 2, 3)), 0xff03_0201);
    }

    #[test]
    fn the_zero_contour_of_a_circle_lies_on_it() {
        let c = kmg_core::Shape::Circle {
            center: [0.0, 0.0],
            radius: 1.0,
        };
        let segs = super::zero_contour(&c, kmg_core::BBox::new([-1.0, -1.0], [1.0, 1.0]), 100);
        assert!(segs.len() > 200, "{}", segs.len());
        for s in &segs {
            for p in s {
                assert!((p.length() - 1.0).abs() < 1e-3, "{p:?}");
            }
        }
    }
}
