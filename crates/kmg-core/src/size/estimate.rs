//! Before meshing, how many nodes a scene's size asks for and the memory it needs
//! ([`estimate`]); after meshing, how closely the mesh follows the size ([`achieved`]); and the
//! warnings for a size input that has no effect ([`SizeWarning`]).
//!
//! The mesher's edge length at `x` is `L(x) = h0 · h(x) / h_min`, with `h` its relative size and
//! `h_min` its smallest value over the domain (Step 0 keeps a point of its grid of spacing h0
//! with probability `(h_min / h)²`): the node count of a mesh of equilateral triangles of
//! side `L` is `N ≈ ∫ 2 / (√3 L²) dA`, which [`estimate`] integrates on an adaptive quadtree
//! over the bbox (cells split where the domain's boundary or a fast change of `h` crosses
//! them), in batches.

use glam::DVec2;
use serde::{Deserialize, Serialize};

use super::compiled::Size;
use crate::bbox::BBox;
use crate::error::MeshError;
use crate::mesh::Mesh;
use crate::mesher::Scene;

/// Bytes per point of the mesher's start grid, as `Mesher::new` checks them (the grid with
/// its distances, and the nodes, triangles, bars and incidence of a mesh on that many nodes).
pub const BYTES_PER_GRID_POINT: f64 = 250.0;

/// What a scene's size asks for, before meshing.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Estimate {
    /// The expected node count, `∫ 2 / (√3 L²) dA` plus the fixed points.
    pub nodes: f64,
    /// The expected triangle count, about twice the nodes.
    pub triangles: f64,
    /// The domain's area, as integrated.
    pub area: f64,
    /// The smallest edge length asked inside the domain (the mesher's h0).
    pub h_min: f64,
    /// The largest edge length asked inside the domain.
    pub h_max: f64,
    /// The points of the mesher's start grid (spacing h0 over the bbox).
    pub grid_points: u64,
    /// The memory the mesher checks before it starts: the start grid's points at
    /// [`BYTES_PER_GRID_POINT`] each.
    pub memory_bytes: f64,
    /// The memory limit in force ([`crate::limits::memory_limit`]), if any.
    pub memory_limit: Option<u64>,
}

/// Cells along the bbox's longer side before any split.
const START_CELLS: usize = 48;
/// Splits of a start cell at most (a cell 4096 times finer than the bbox).
const MAX_DEPTH: u32 = 8;
/// The most cells integrated; past it no cell splits further.
const MAX_CELLS: usize = 600_000;
/// A cell whose sizes differ by more than this factor is split.
const SIZE_RATIO: f64 = 1.15;

/// The node count and memory `scene` asks for ([`Estimate`]), without meshing: its size
/// compiled as the mesher compiles it (the geometry-based size builds its medial axis here),
/// then integrated. Costs a few milliseconds for a typed or uniform size.
pub fn estimate(scene: &Scene) -> Result<Estimate, MeshError> {
    scene.params.check()?;
    let geometry = scene
        .geometry
        .accelerated()
        .unwrap_or_else(|| scene.geometry.clone());
    let size = Size::compile(
        &scene.size,
        &scene.geometry,
        scene.bbox,
        scene.h0,
        scene.params.ma_threshold,
        scene.params.size_eval,
        &scene.fixed,
    )?;
    let bb = scene.bbox;
    let ext = bb.size();
    let s0 = ext.x.max(ext.y) / START_CELLS as f64;
    let (nx, ny) = (
        ((ext.x / s0).ceil() as usize).max(1),
        ((ext.y / s0).ceil() as usize).max(1),
    );
    let mut cells: Vec<(DVec2, f64)> = Vec::with_capacity(nx * ny);
    for j in 0..ny {
        for i in 0..nx {
            let c =
                DVec2::new(bb.min[0], bb.min[1]) + DVec2::new(i as f64 + 0.5, j as f64 + 0.5) * s0;
            cells.push((c, s0));
        }
    }
    // Leaves: (inside area, relative size at the centre).
    let mut leaves: Vec<(f64, f64)> = Vec::new();
    let mut h_lo = f64::INFINITY;
    let mut h_hi: f64 = 0.0;
    let mut total = cells.len();
    let (mut ps, mut ds, mut hs) = (Vec::new(), Vec::new(), Vec::new());
    for depth in 0..=MAX_DEPTH {
        if cells.is_empty() {
            break;
        }
        ps.clear();
        for &(c, s) in &cells {
            let r = 0.5 * s;
            ps.extend([
                c,
                c + DVec2::new(-r, -r),
                c + DVec2::new(r, -r),
                c + DVec2::new(r, r),
                c + DVec2::new(-r, r),
            ]);
        }
        geometry.distance_many(&ps, &mut ds);
        size.at_many(&ps, &mut hs);
        let mut next = Vec::new();
        for (k, &(c, s)) in cells.iter().enumerate() {
            let d = &ds[5 * k..5 * k + 5];
            let h = &hs[5 * k..5 * k + 5];
            let far = d[0].abs() > 0.708 * s;
            if far && d[0] > 0.0 {
                continue;
            }
            for (&dk, &hk) in d.iter().zip(h) {
                if dk < 0.0 && hk.is_finite() && hk > 0.0 {
                    h_lo = h_lo.min(hk);
                    h_hi = h_hi.max(hk);
                }
            }
            let (lo, hi) = h
                .iter()
                .fold((f64::INFINITY, 0.0f64), |(a, b), &x| (a.min(x), b.max(x)));
            let split = !far || hi > SIZE_RATIO * lo;
            if split && depth < MAX_DEPTH && total + 3 <= MAX_CELLS {
                let q = 0.25 * s;
                for o in [(-q, -q), (q, -q), (q, q), (-q, q)] {
                    next.push((c + DVec2::new(o.0, o.1), 0.5 * s));
                }
                total += 3;
            } else {
                // The part of the cell inside a straight boundary at the centre's distance.
                let frac = if far {
                    1.0
                } else {
                    (0.5 - d[0] / s).clamp(0.0, 1.0)
                };
                if frac > 0.0 {
                    leaves.push((frac * s * s, h[0]));
                }
            }
        }
        cells = next;
    }
    if let Some(&(_, h)) = leaves.iter().find(|(_, h)| !(h.is_finite() && *h > 0.0)) {
        return Err(MeshError::BadParameter {
            name: "size function",
            value: h,
            why: "must be positive and finite inside the domain",
        });
    }
    if !h_lo.is_finite() {
        h_lo = leaves.iter().fold(f64::INFINITY, |m, &(_, h)| m.min(h));
    }
    if let Some(r) = reference(&size) {
        h_lo = r;
    }
    let h0 = scene.h0;
    let mut nodes = 0.0;
    let mut area = 0.0;
    for &(a, h) in &leaves {
        let l = h0 * (h / h_lo).max(1.0);
        nodes += a * 2.0 / (3f64.sqrt() * l * l);
        area += a;
    }
    nodes += scene.fixed.len() as f64;
    let (gx, gy) = crate::geometry_grid::start_grid_size(bb, h0).unwrap_or((usize::MAX, 1));
    let grid_points = (gx as u64).saturating_mul(gy as u64);
    Ok(Estimate {
        nodes,
        triangles: 2.0 * nodes,
        area,
        h_min: h0,
        h_max: if h_hi > 0.0 { h0 * h_hi / h_lo } else { h0 },
        grid_points,
        memory_bytes: grid_points as f64 * BYTES_PER_GRID_POINT,
        memory_limit: crate::limits::memory_limit().map(|(l, _)| l),
    })
}

/// The relative size that stands for h0 when the field knows it ([`super::SizeField::reference`]:
/// size objects, absolute lengths); `None`: the smallest over the domain.
fn reference(size: &Size) -> Option<f64> {
    match size {
        Size::Custom(f, scale) => f.reference().map(|r| r * scale),
        _ => None,
    }
}

/// How closely a mesh follows the size it was asked for: achieved over asked edge length on
/// the interior edges (no node on the boundary), the asked length `L` taken at each edge's
/// midpoint.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SizeFidelity {
    /// The edges measured.
    pub edges: usize,
    /// The median of length / asked.
    pub median: f64,
    /// The 5 % quantile.
    pub q05: f64,
    /// The 95 % quantile.
    pub q95: f64,
}

/// Achieved over asked edge length of `mesh` for `scene` ([`SizeFidelity`]); the asked length
/// is `h0 · h(x) / h_min` with `h_min` the smallest relative size at the mesh's nodes (the
/// mesher's own normalisation, [`estimate`]'s), or the field's own reference where it has one
/// (size objects: the absolute lengths asked). `None` when the mesh has no interior edge.
pub fn achieved(mesh: &Mesh, scene: &Scene) -> Result<Option<SizeFidelity>, MeshError> {
    let size = Size::compile(
        &scene.size,
        &scene.geometry,
        scene.bbox,
        scene.h0,
        scene.params.ma_threshold,
        scene.params.size_eval,
        &scene.fixed,
    )?;
    let mut on_boundary = vec![false; mesh.points.len()];
    for &b in &mesh.boundary_nodes {
        on_boundary[b as usize] = true;
    }
    let edges: Vec<[u32; 2]> = mesh
        .edges
        .iter()
        .copied()
        .filter(|e| !on_boundary[e[0] as usize] && !on_boundary[e[1] as usize])
        .collect();
    if edges.is_empty() {
        return Ok(None);
    }
    let corners: Vec<DVec2> = {
        let n = mesh
            .triangles
            .iter()
            .flatten()
            .fold(0, |m, &v| m.max(v + 1));
        mesh.points[..n as usize].to_vec()
    };
    let mut hn = Vec::new();
    size.at_many(&corners, &mut hn);
    let h_min =
        reference(&size).unwrap_or_else(|| hn.iter().copied().fold(f64::INFINITY, f64::min));
    let mids: Vec<DVec2> = edges
        .iter()
        .map(|e| 0.5 * (mesh.points[e[0] as usize] + mesh.points[e[1] as usize]))
        .collect();
    let mut hm = Vec::new();
    size.at_many(&mids, &mut hm);
    let mut r: Vec<f64> = edges
        .iter()
        .zip(&hm)
        .map(|(e, &h)| {
            let len = (mesh.points[e[0] as usize] - mesh.points[e[1] as usize]).length();
            len / (scene.h0 * (h / h_min).max(1.0))
        })
        .collect();
    r.sort_by(f64::total_cmp);
    let q = |f: f64| r[((r.len() - 1) as f64 * f).round() as usize];
    Ok(Some(SizeFidelity {
        edges: r.len(),
        median: q(0.5),
        q05: q(0.05),
        q95: q(0.95),
    }))
}

/// A size input that has no effect (or less than asked), found before meshing
/// ([`crate::SceneFile::size_warnings`]). `index` is the object's place in the scene's
/// `sizes` list.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum SizeWarning {
    /// The object asks for edges of `h` ≥ h0: the scene's own size is finer everywhere.
    AboveH0 {
        /// The object.
        index: usize,
        /// Its edge length.
        h: f64,
        /// The scene's h0.
        h0: f64,
    },
    /// The object's target lies outside the domain (`distance` away): it reaches the mesh
    /// only through its grading, with edges of `reach` at the nearest point.
    OutsideDomain {
        /// The object.
        index: usize,
        /// How far outside.
        distance: f64,
        /// The edge length it asks for at the domain, `h + grade · distance`.
        reach: f64,
        /// Whether that is still below h0 (some effect) or not (none).
        effect: bool,
    },
    /// The object's edge length needs more memory than the limit allows: the mesher will
    /// refuse it; `h_allowed` is about the smallest the limit takes.
    BelowMemory {
        /// The object.
        index: usize,
        /// Its edge length.
        h: f64,
        /// About the smallest edge length the memory limit allows.
        h_allowed: f64,
        /// The memory it needs, bytes.
        needed: f64,
        /// The limit, bytes.
        limit: u64,
    },
}

impl std::fmt::Display for SizeWarning {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SizeWarning::AboveH0 { index, h, h0 } => write!(
                f,
                "sizes/{index}: h = {h} is not below h0 = {h0}; it has no effect"
            ),
            SizeWarning::OutsideDomain {
                index,
                distance,
                reach,
                effect,
            } => write!(
                f,
                "sizes/{index}: the target lies outside the domain ({distance:.3e} away); {}",
                if *effect {
                    format!(
                        "it reaches the domain only through its grading, with edges of {reach:.3e}"
                    )
                } else {
                    format!(
                        "with its grading it asks for edges of {reach:.3e} at the domain, not below h0: it has no effect"
                    )
                }
            ),
            SizeWarning::BelowMemory {
                index,
                h,
                h_allowed,
                needed,
                limit,
            } => write!(
                f,
                "sizes/{index}: h = {h} needs about {} for the mesher's start grid, above the memory limit {}; the limit allows h ≥ {h_allowed:.3e}",
                crate::limits::mib(*needed as u64),
                crate::limits::mib(*limit)
            ),
        }
    }
}

/// The bytes the mesher's start grid at spacing `h` over `bb` needs, as it checks them.
pub(crate) fn grid_bytes(bb: BBox, h: f64) -> f64 {
    let s = bb.size();
    let points = (s.x / h + 1.0) * (s.y / (h * 3f64.sqrt() / 2.0) + 1.0);
    points * BYTES_PER_GRID_POINT
}
