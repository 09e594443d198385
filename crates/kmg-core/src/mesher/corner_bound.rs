//! Hard geometry: fixed corners sharper than q_min allows, and named boundary parts
//! that the final mesh lost.
//!
//! **Sharp corners.** A triangle with an angle θ has at best the quality of the isosceles
//! triangle with apex θ ([`corner_bound`]); a fixed point where the boundary turns by an
//! interior angle θ (its two boundary directions [`corner_directions`], measured from the
//! distance function on a small circle around it) carries such a triangle. Where that bound
//! is below `q_min / ACCEPT_FRACTION` the corner is *sharp* ([`sharp_corners`]): the size is
//! reduced towards it so that the wedge is meshed as a graded strip (`h(r) ≈ c·θ·r`, θ from
//! the chord [`chord_angle`], blended by `min` with the scene's size, [`Mesher::new`] meshes
//! the graded scene), the triangles touching it are accepted from `ACCEPT_FRACTION · bound`
//! and never collapsed by the repair, and the corner is reported in
//! [`RunStats::sharp_corners`](super::RunStats::sharp_corners).
//!
//! Every decision here is portable arithmetic (the same bits on every machine): the circle's
//! directions from a rational parametrisation, the bound a [`triangle_quality`], "below 60°"
//! a dot product, θ an arcsine series of the chord, the grading's exponent in quarters by
//! square roots; no sin/cos/atan/hypot/powf/log.
//!
//! **Lost parts.** [`check_named_parts`]: every boundary name a user gave
//! ([`Distance::user_names`]: not a drawing's label-based names, nor the automatic names of a
//! scene's unnamed primitives) owns at least one boundary edge of the final mesh,
//! or the run fails with [`MeshError::PartLost`] naming it.

use std::sync::Arc;

use glam::DVec2;
use serde::{Deserialize, Serialize};

use super::{Mesher, Scene};
use crate::error::MeshError;
use crate::geometry::{BBox, Distance};
use crate::mesh::Mesh;
use crate::quality::triangle_quality;
use crate::size::{GeometricSize, SizeField, SizeFunction};

/// The fraction of a sharp corner's bound from which the triangles touching it are accepted.
pub const ACCEPT_FRACTION: f64 = 0.8;

/// The slope `c` of the graded size `h(r) = c·θ·r` towards a sharp corner (1.2: the strip's
/// triangles a little longer than wide, measured best on crescents of 10°–20°).
const GRADE: f64 = 1.2;

/// The best quality a triangle at a corner between the unit directions `u` and `v` can have
/// (the interior angle θ from `u` to `v` below 60°): the quality of the isosceles triangle
/// `(0, u, v)` with apex θ, `8 sin(θ/2) sin²((π−θ)/4)` in closed form, evaluated by
/// [`triangle_quality`] (square roots only: the same bits on every machine).
pub fn corner_bound(u: DVec2, v: DVec2) -> f64 {
    triangle_quality(DVec2::ZERO, u, v)
}

/// The interior angle (radians) of a corner between the unit directions `u` and `v` below
/// 60°, from the chord `|u − v| = 2 sin(θ/2)`: `θ = 2 asin(|u − v| / 2)`, the arcsine as its
/// Taylor series to `x¹³` (within 1e-5 rad below 60°; no libm, the same bits everywhere).
pub fn chord_angle(u: DVec2, v: DVec2) -> f64 {
    let x = 0.5 * (u - v).length();
    let x2 = x * x;
    // asin x = x (1 + x²/6 + 3x⁴/40 + 5x⁶/112 + 35x⁸/1152 + 63x¹⁰/2816 + 231x¹²/13312 …)
    let c = [
        1.0,
        1.0 / 6.0,
        3.0 / 40.0,
        5.0 / 112.0,
        35.0 / 1152.0,
        63.0 / 2816.0,
        231.0 / 13312.0,
    ];
    2.0 * x * c.iter().rev().fold(0.0, |acc, &k| acc * x2 + k)
}

/// Whether the ccw angle from `u` to `v` is below 60°: `u × v > 0` and `u · v > 1/2`.
pub fn below_60_degrees(u: DVec2, v: DVec2) -> bool {
    u.perp_dot(v) > 0.0 && u.dot(v) > 0.5 * u.length() * v.length()
}

/// A monotone stand-in for the ccw angle from `u` to `v` in `[0, 2π)` (unit vectors): in
/// `[0, 4)`, `1 − u·v` over the first half turn, `3 + u·v` over the second.
fn pseudo_angle(u: DVec2, v: DVec2) -> f64 {
    if u.perp_dot(v) >= 0.0 {
        1.0 - u.dot(v)
    } else {
        3.0 + u.dot(v)
    }
}

/// The unit direction at the parameter `s` (`[0, 4)` once around, ccw, `s = 0` along +x):
/// quarter `⌊s⌋` of the rational parametrisation `((1−t²)/(1+t²), 2t/(1+t²))`, `t = s − ⌊s⌋`,
/// turned by exact quarter turns. Arithmetic only: the same bits on every machine.
fn direction(s: f64) -> DVec2 {
    let q = s.floor();
    let t = s - q;
    let w = 1.0 + t * t;
    let mut d = DVec2::new((1.0 - t * t) / w, 2.0 * t / w);
    for _ in 0..(q as i64).rem_euclid(4) {
        d = d.perp();
    }
    d
}

/// The two boundary directions `(u, v)` of the domain `d < 0` at `p`: on the circle of radius
/// `rho` around `p` (360 directions of a rational parametrisation, each end bisected),
/// `d < 0` from `u` ccw to `v`; the narrowest such arc where there are several. `None` where
/// the circle lies wholly inside or wholly outside.
pub fn corner_directions(d: &dyn Distance, p: DVec2, rho: f64) -> Option<(DVec2, DVec2)> {
    const N: usize = 360;
    const PER_QUARTER: f64 = (N / 4) as f64;
    let at = |s: f64| p + rho * direction(s);
    let param = |k: usize| k as f64 / PER_QUARTER;
    let pts: Vec<DVec2> = (0..N).map(|k| at(param(k))).collect();
    let mut ds = Vec::with_capacity(N);
    d.distance_many(&pts, &mut ds);
    let inside: Vec<bool> = ds.iter().map(|&x| x < 0.0).collect();
    if inside.iter().all(|&b| b) || !inside.iter().any(|&b| b) {
        return None;
    }
    // The direction between samples k and k + 1 where d < 0 starts or ends.
    let edge = |k: usize| {
        let (mut lo, mut hi) = (param(k), param(k + 1));
        let want = inside[k];
        for _ in 0..40 {
            let mid = 0.5 * (lo + hi);
            if (d.distance(at(mid)) < 0.0) == want {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        direction(0.5 * (lo + hi))
    };
    // Walk once around from the start of an arc.
    let first = (0..N).find(|&k| !inside[k] && inside[(k + 1) % N])?;
    let mut best: Option<(f64, DVec2, DVec2)> = None;
    let mut start = edge(first);
    for step in 1..=N {
        let k = (first + step) % N;
        let next = (k + 1) % N;
        if inside[k] && !inside[next] {
            let end = edge(k);
            let a = pseudo_angle(start, end);
            if best.is_none_or(|(b, _, _)| a < b) {
                best = Some((a, start, end));
            }
        } else if !inside[k] && inside[next] {
            start = edge(k);
        }
    }
    best.map(|(_, u, v)| (u, v))
}

/// A fixed corner whose angle bounds the quality of the triangles at it below
/// `q_min / ACCEPT_FRACTION`: reported, graded towards and accepted from `accept`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SharpCorner {
    /// The fixed point's index (and node index: fixed points are the first nodes).
    pub index: usize,
    /// Where.
    pub x: f64,
    /// Where.
    pub y: f64,
    /// The interior angle, in degrees ([`chord_angle`]).
    pub angle_deg: f64,
    /// The best quality a triangle at this corner can have ([`corner_bound`]).
    pub bound: f64,
    /// The quality from which the triangles touching it are accepted
    /// (`ACCEPT_FRACTION · bound`).
    pub accept: f64,
}

/// The radius of the circle on which a corner's angle is measured: a ten-thousandth of the
/// box (the same for every level of a run, so every level finds the same corners).
fn probe_radius(bbox: BBox) -> f64 {
    1e-4 * bbox.diameter()
}

/// The fixed points of `fixed` that are sharp corners of `d < 0` for `q_min`: an interior
/// angle below 60° ([`below_60_degrees`] of its [`corner_directions`]) whose [`corner_bound`]
/// is below `q_min / ACCEPT_FRACTION`. No trigonometry decides: the same corners, bounds and
/// angles ([`chord_angle`]) on every machine.
pub fn sharp_corners(
    d: &dyn Distance,
    fixed: &[DVec2],
    bbox: BBox,
    q_min: f64,
) -> Vec<SharpCorner> {
    let rho = probe_radius(bbox);
    if !(rho > 0.0 && rho.is_finite() && q_min > 0.0) {
        return Vec::new();
    }
    fixed
        .iter()
        .enumerate()
        .filter(|(_, f)| f.is_finite())
        .filter_map(|(index, &f)| {
            let (u, v) = corner_directions(d, f, rho)?;
            let bound = corner_bound(u, v);
            (below_60_degrees(u, v) && bound < q_min / ACCEPT_FRACTION).then(|| SharpCorner {
                index,
                x: f.x,
                y: f.y,
                angle_deg: chord_angle(u, v).to_degrees(),
                bound,
                accept: ACCEPT_FRACTION * bound,
            })
        })
        .collect()
}

/// One corner's grading, in units of the graded scene's h0.
struct Grade {
    at: DVec2,
    /// `c·θ / fine`: the size's growth per unit distance from the corner.
    slope: f64,
    /// Inside this radius (the original h0) the size grows again towards the tip, so that
    /// the tip triangle's long legs are not split.
    r_f: f64,
    /// The exponent of that growth, `(r_f / r)^(bump_quarters / 4)`.
    bump_quarters: u32,
}

/// `z^(n/4)` by square roots and products (no `powf`: the same bits on every machine).
fn quarter_power(z: f64, n: u32) -> f64 {
    let whole = (0..n / 4).fold(1.0, |acc, _| acc * z);
    match n % 4 {
        0 => whole,
        1 => whole * z.sqrt().sqrt(),
        2 => whole * z.sqrt(),
        _ => whole * z.sqrt() * z.sqrt().sqrt(),
    }
}

/// `max(4, round(4·log2(x)) + 3)`, i.e. `log2(x) + 0.75` at least 1 in quarters, by
/// comparisons with powers of `2^(1/4)` (no `log2`: the same on every machine).
fn bump_quarters(x: f64) -> u32 {
    let q = 2f64.sqrt().sqrt();
    let mut y = x * q.sqrt(); // rounds to the nearest quarter
    let mut m = 0u32;
    while y >= q && m < 4096 {
        y /= q;
        m += 1;
    }
    (m + 3).max(4)
}

/// The scene's size (`base`, scaled so that its smallest value is the original h0) with
/// `min` of the graded sizes towards the sharp corners; relative to the graded h0.
struct CornerSize {
    /// The scene's size function, its h0 and the graded h0.
    ungraded: (SizeFunction, f64, f64),
    base: Option<Arc<dyn SizeField>>,
    far_scale: f64,
    grades: Vec<Grade>,
}

impl CornerSize {
    #[inline]
    fn graded(&self, p: DVec2, far: f64) -> f64 {
        self.grades.iter().fold(far, |h, g| {
            let r = (p - g.at).length();
            let s = if r >= g.r_f {
                g.slope * r
            } else {
                g.slope * g.r_f * quarter_power(g.r_f / r.max(1e-300), g.bump_quarters)
            };
            h.min(s)
        })
    }
}

impl SizeField for CornerSize {
    fn size(&self, p: DVec2) -> f64 {
        let far = self.base.as_ref().map_or(1.0, |f| f.size(p)) * self.far_scale;
        self.graded(p, far)
    }
    fn size_many(&self, ps: &[DVec2], out: &mut Vec<f64>) {
        match &self.base {
            Some(f) => f.size_many(ps, out),
            None => {
                out.clear();
                out.resize(ps.len(), 1.0);
            }
        }
        for (h, &p) in out.iter_mut().zip(ps) {
            *h = self.graded(p, *h * self.far_scale);
        }
    }
    fn sharp_corner_grading(&self) -> Option<(&SizeFunction, f64, f64)> {
        let (size, h0, fine) = &self.ungraded;
        Some((size, *h0, *fine))
    }
}

/// The scene with its size reduced towards its sharp corners (a graded strip in each wedge)
/// and h0 the smallest graded size; `None` where it has none or its size already is graded
/// at this h0. A graded scene at another h0 (a coarse level of the multilevel start) is
/// graded anew from the size it grades, at the h0 scaled alike.
pub(super) fn graded_scene(
    scene: &Scene,
    corners: &[SharpCorner],
) -> Result<Option<Scene>, MeshError> {
    if corners.is_empty() {
        return Ok(None);
    }
    if let SizeFunction::Custom(f) = &scene.size
        && let Some((size, h0, fine)) = f.sharp_corner_grading()
    {
        if scene.h0 == fine {
            return Ok(None);
        }
        let mut ungraded = scene.clone();
        ungraded.size = size.clone();
        ungraded.h0 = h0 * (scene.h0 / fine);
        return graded_scene(&ungraded, corners);
    }
    let h0 = scene.h0;
    let base: Option<Arc<dyn SizeField>> = match &scene.size {
        SizeFunction::Uniform => None,
        SizeFunction::Custom(f) => Some(f.clone()),
        SizeFunction::Geometric { alpha } => {
            if !(alpha.is_finite() && *alpha > 0.0) {
                return Ok(None); // refused as it is by the ungraded start
            }
            Some(Arc::new(GeometricSize::new(
                scene.geometry.clone(),
                scene.bbox,
                h0,
                *alpha,
                scene.params.ma_threshold,
                &scene.fixed,
                scene.params.size_eval,
            )?))
        }
    };
    // The base's smallest value over Step 0's grid at h0: that value means edges of h0.
    let base_min = match &base {
        None => 1.0,
        Some(f) => {
            let bb = scene.bbox;
            let (nx, ny) = crate::geometry_grid::start_grid_size(bb, h0)?;
            let inside =
                super::start::hex_grid_inside(&*scene.geometry, bb, h0, nx, ny, 0.001 * h0)?;
            let mut hs = Vec::new();
            f.size_many(&inside, &mut hs);
            hs.iter().copied().fold(f64::INFINITY, f64::min)
        }
    };
    if !(base_min.is_finite() && base_min > 0.0) {
        return Ok(None); // refused as it is by the ungraded start (BadSize)
    }
    let theta = |c: &SharpCorner| c.angle_deg.to_radians();
    // The tip triangle's legs are about h0 long; the strip's edges c·θ·r from there on.
    let fine = corners
        .iter()
        .map(|c| (GRADE * theta(c) * h0).max(h0 / 16.0))
        .fold(h0, f64::min);
    let grades = corners
        .iter()
        .map(|c| {
            let slope = GRADE * theta(c);
            let floor = (slope * h0).max(h0 / 16.0);
            Grade {
                at: DVec2::new(c.x, c.y),
                slope: slope / fine,
                r_f: floor / slope,
                // At half the legs' length the size is about the legs' length.
                bump_quarters: bump_quarters(1.0 / slope),
            }
        })
        .collect();
    let mut graded = scene.clone();
    graded.h0 = fine;
    // The strip settles slowly: the multilevel schedule stops at the paper's tolerance there.
    graded.params.multilevel_epsp = graded.params.multilevel_epsp.min(graded.params.epsp);
    graded.size = SizeFunction::Custom(Arc::new(CornerSize {
        ungraded: (scene.size.clone(), h0, fine),
        base,
        far_scale: h0 / (base_min * fine),
        grades,
    }));
    Ok(Some(graded))
}

impl Mesher {
    /// Whether the triangle `t` of quality `q` touches a sharp corner (still where it was
    /// found) and is accepted there: `q` at least the corner's `accept`.
    pub(super) fn accepted_at_corner(&self, t: [u32; 3], q: f64) -> bool {
        self.stats.sharp_corners.iter().any(|c| {
            q >= c.accept
                && t.contains(&(c.index as u32))
                && self.nodes.p.get(c.index) == Some(&DVec2::new(c.x, c.y))
        })
    }

    /// The sharp corner (still where it was found) that the triangle `t` touches, if any.
    pub(super) fn sharp_corner_of(&self, t: [u32; 3]) -> Option<DVec2> {
        self.stats.sharp_corners.iter().find_map(|c| {
            let at = DVec2::new(c.x, c.y);
            (t.contains(&(c.index as u32)) && self.nodes.p.get(c.index) == Some(&at)).then_some(at)
        })
    }

    /// The repair of a bad triangle at a sharp corner: its free interior nodes removed (a
    /// wedge narrower than an edge has no room for them), or, with both free nodes on the
    /// boundary, the one nearer the corner (the triangle at the tip grows along the wedge).
    pub(super) fn corner_victims(&self, corner: DVec2, free: &[u32]) -> Vec<usize> {
        use super::nodes::Role;
        let interior: Vec<usize> = free
            .iter()
            .map(|&v| v as usize)
            .filter(|&v| self.nodes.role[v] == Role::Interior)
            .collect();
        if !interior.is_empty() {
            return interior;
        }
        free.iter()
            .map(|&v| v as usize)
            .min_by(|&a, &b| {
                let (da, db) = (
                    (self.nodes.p[a] - corner).length_squared(),
                    (self.nodes.p[b] - corner).length_squared(),
                );
                da.total_cmp(&db).then(a.cmp(&b))
            })
            .into_iter()
            .collect()
    }
}

/// The part a boundary name belongs to: an automatic name of an unnamed primitive
/// (`circle3`, `rectangle0.left`, `polygon2.5`) belongs to none; a side of a named rectangle
/// or polygon (`plate.left`, `plate.3`) to its primitive's name; any other name to itself.
fn part_of(name: &str) -> Option<&str> {
    let head = match name.split_once('.') {
        Some((h, s))
            if ["bottom", "right", "top", "left"].contains(&s)
                || (!s.is_empty() && s.bytes().all(|b| b.is_ascii_digit())) =>
        {
            h
        }
        _ => name,
    };
    let automatic = [
        "circle",
        "ellipse",
        "halfplane",
        "expr",
        "rectangle",
        "polygon",
    ]
    .iter()
    .any(|kind| {
        head.strip_prefix(kind)
            .is_some_and(|k| !k.is_empty() && k.bytes().all(|b| b.is_ascii_digit()))
    });
    (!automatic).then_some(head)
}

/// Checks that every boundary part a user named in `geometry` ([`Distance::user_names`]) owns at least one boundary edge of
/// `mesh` (tags assigned): otherwise [`MeshError::PartLost`] naming the first part lost.
pub fn check_named_parts(mesh: &Mesh, geometry: &dyn Distance, h0: f64) -> Result<(), MeshError> {
    let declared = geometry.user_names();
    let mut owned = vec![false; mesh.tag_names.len()];
    for &t in &mesh.boundary_tags {
        if let Some(o) = owned.get_mut(t as usize) {
            *o = true;
        }
    }
    let owning: Vec<&str> = mesh
        .tag_names
        .iter()
        .zip(&owned)
        .filter(|(_, o)| **o)
        .filter_map(|(n, _)| part_of(n))
        .collect();
    for name in &declared {
        if let Some(part) = part_of(name)
            && !owning.contains(&part)
        {
            return Err(MeshError::PartLost {
                name: part.to_owned(),
                h0,
            });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_grading_exponent_is_powf_and_log2_in_quarters() {
        for x in [0.5f64, 0.79, 1.0, 1.3, 2.0, 4.77, 10.0, 57.3] {
            let want = (4.0 * (x.log2() + 0.75)).round().max(4.0);
            assert_eq!(bump_quarters(x) as f64, want, "{x}");
        }
        for z in [1.0f64, 1.5, 3.0, 1e3, 1e30] {
            for n in 0..30 {
                let want = z.powf(n as f64 / 4.0);
                let got = quarter_power(z, n);
                assert!(
                    (got / want - 1.0).abs() < 1e-13,
                    "{z}^({n}/4): {got} vs {want}"
                );
            }
        }
    }

    #[test]
    fn the_circles_directions_are_unit_and_ccw() {
        let mut last = direction(0.0);
        assert_eq!(last, DVec2::X);
        for k in 1..=400 {
            let d = direction(k as f64 / 100.0);
            assert!((d.length() - 1.0).abs() < 1e-15, "{k}");
            assert!(last.perp_dot(d) > 0.0, "{k}");
            last = d;
        }
        assert_eq!(direction(1.0), DVec2::Y);
        assert_eq!(direction(4.0), DVec2::X);
    }

    #[test]
    fn automatic_names_belong_to_no_part() {
        assert_eq!(part_of("circle3"), None);
        assert_eq!(part_of("rectangle0.left"), None);
        assert_eq!(part_of("polygon2.5"), None);
        assert_eq!(part_of("plate.left"), Some("plate"));
        assert_eq!(part_of("plate.3"), Some("plate"));
        assert_eq!(part_of("hole"), Some("hole"));
        assert_eq!(part_of("R1.top"), Some("R1"));
        assert_eq!(part_of("C1"), Some("C1"));
        assert_eq!(part_of("circles"), Some("circles"));
        assert_eq!(part_of("inlet.a"), Some("inlet.a"));
    }
}
