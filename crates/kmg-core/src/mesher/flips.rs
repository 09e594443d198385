//! Edge flips of the quality polish, in place of Lawson's Delaunay flips:
//! - a **valence flip** where the flip brings the valences of the edge's four nodes closer to
//!   the ideal (6 triangles at an interior node; at a boundary node one per 60° of the
//!   domain's angle there, its deviation weighted more): the flip is tried together with a
//!   few relaxation moves of its four nodes and their neighbours, and kept only if every
//!   triangle around them stays positive and above a floor, and a region that was good
//!   stays so ([`POOR`], [`GOOD`]);
//! - a **quality flip** where the valences stay as good and the worse of the two triangles
//!   gets better.
//!
//! Valence defects keep a smoothed mesh from the regular lattice: a boundary node with two
//! triangles (two right angles) is the usual worst triangle of a small uniform mesh.
//! Sequential, in triangle order: the same bits on any thread count.

use glam::DVec2;

use crate::quality::{signed_area, triangle_quality};

/// A region whose worst triangle is below this may keep a valence flip with its worst
/// anywhere above the floor: the sweeps after the flips lift it.
const POOR: f64 = 0.76;
/// Elsewhere a valence flip is kept only if the region's worst stays at least
/// `min(before, GOOD)`, so that a good corner is not traded for valences.
const GOOD: f64 = 0.75;
/// cos 30°.
const COS_30: f64 = 0.866_025_403_784_438_6;
/// cos 85°: one triangle at a corner below 85°, two above (at 90° two triangles of 45° have
/// q 0.94, one right-angled 0.83).
const COS_85: f64 = 0.087_155_742_747_658_17;

/// The ideal number of triangles at a boundary node whose boundary neighbours are `prev`
/// (the edge `prev → x` on the boundary) and `next` (`x → next`), the domain on the left of
/// both: the domain's angle at `x` in 60° steps, rounded (the step from one to two at 85°),
/// at least 1. No trigonometry (the same bits everywhere): the angle is compared with 85°,
/// 150°, 210°, … through its cosine and the sign of its sine.
pub(super) fn ideal_boundary_triangles(prev: DVec2, x: DVec2, next: DVec2) -> i32 {
    // The domain's angle at x runs counter-clockwise from (next - x) to (prev - x).
    let (u, w) = (next - x, prev - x);
    let norm = u.length() * w.length();
    if !(norm > 0.0) {
        return 3;
    }
    let c = u.dot(w) / norm;
    if u.perp_dot(w) >= 0.0 {
        // The angle in [0°, 180°].
        if c > COS_85 {
            1
        } else if c > -COS_30 {
            2
        } else {
            3
        }
    } else if c < -COS_30 {
        // The angle in (180°, 360°).
        3
    } else if c < 0.0 {
        4
    } else if c < COS_30 {
        5
    } else {
        6
    }
}

/// A boundary node's slide from `x` towards `y` between its boundary neighbours (before,
/// after): the position on the boundary, or `None` where the slide would leave it.
pub(super) type Slide<'a> = dyn Fn(DVec2, DVec2, DVec2, DVec2) -> Option<DVec2> + 'a;

/// How a node may move during a valence flip's relaxation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Mobility {
    /// A fixed point, or a node in no triangle.
    Fixed,
    /// Free, inside.
    Interior,
    /// Free, on the boundary: each move projected back onto it.
    Boundary,
}

/// The triangulation and node data a flip pass works on.
pub(super) struct FlipMesh<'a> {
    pub t: &'a mut [[u32; 3]],
    /// Neighbours across each local edge (kept mutual).
    pub nbr: &'a mut [[u32; 3]],
    pub p: &'a mut [DVec2],
    /// Triangles at each node (kept current).
    pub count: &'a mut [i32],
    /// The ideal number of triangles at each node.
    pub ideal: &'a [i32],
    /// The weight of each node's deviation from its ideal; 0: no flip touches the node.
    pub weight: &'a [u8],
    pub mobility: &'a [Mobility],
    /// Each boundary node's neighbours along the boundary (before, after; `u32::MAX`: none).
    pub prev: &'a [u32],
    pub next: &'a [u32],
    /// A triangle at each node (kept current), to walk its star from.
    pub at: &'a mut [u32],
}

/// What a flip pass did.
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct FlipOutcome {
    pub flips: usize,
    /// The change of the sum of the qualities of the triangles.
    pub gain: f64,
}

/// The triangles around node `v` (its star), from `m.at[v]`, walking across the neighbours
/// both ways; appended to `out`.
fn star_of(t: &[[u32; 3]], nbr: &[[u32; 3]], at: u32, v: u32, out: &mut Vec<u32>) {
    let start = out.len();
    let local = |ti: u32| t[ti as usize].iter().position(|&x| x == v);
    let mut ti = at;
    // Counter-clockwise: across the edge (t[j+2], v), local edge j+2.
    loop {
        out.push(ti);
        let Some(j) = local(ti) else { return };
        let u = nbr[ti as usize][(j + 2) % 3];
        if u == u32::MAX {
            break;
        }
        if u == at || out.len() - start > 64 {
            return;
        }
        ti = u;
    }
    // Clockwise from `at`: across the edge (v, t[j+1]), local edge j.
    let mut ti = at;
    loop {
        let Some(j) = local(ti) else { return };
        let u = nbr[ti as usize][j];
        if u == u32::MAX || out.len() - start > 64 {
            return;
        }
        out.push(u);
        ti = u;
    }
}

/// The worst quality and the quality sum of the triangles `tris`, and whether all are positive.
fn quality_of(t: &[[u32; 3]], p: &[DVec2], tris: &[u32]) -> (f64, f64, bool) {
    let (mut worst, mut sum, mut positive) = (f64::INFINITY, 0.0, true);
    for &k in tris {
        let [a, b, c] = t[k as usize].map(|v| p[v as usize]);
        positive &= signed_area(a, b, c) > 0.0;
        let q = triangle_quality(a, b, c);
        worst = worst.min(q);
        sum += q;
    }
    (worst, sum, positive)
}

/// The relaxation of a valence flip: each movable node of `nodes`, a few times in turn,
/// moved to the mean of the equilateral apexes over its star's opposite edges (for a boundary
/// node, `slide(x, y, before, after)`: `y` on the boundary, or `None` where the slide would
/// leave it), where its star stays positive.
fn relax(m: &mut FlipMesh<'_>, nodes: &[u32], slide: &Slide<'_>) {
    let mut star = Vec::with_capacity(16);
    for _round in 0..3 {
        for &v in nodes {
            let mob = m.mobility[v as usize];
            if mob == Mobility::Fixed {
                continue;
            }
            star.clear();
            star_of(m.t, m.nbr, m.at[v as usize], v, &mut star);
            let mut sum = DVec2::ZERO;
            for &k in &star {
                let t = m.t[k as usize];
                let j = t.iter().position(|&x| x == v).unwrap_or(0);
                let (b, c) = (m.p[t[(j + 1) % 3] as usize], m.p[t[(j + 2) % 3] as usize]);
                let e = c - b;
                sum += (b + c) * 0.5 + DVec2::new(-e.y, e.x) * (0.75f64).sqrt();
            }
            let mut y = sum / star.len() as f64;
            if mob == Mobility::Boundary {
                let (a, b) = (m.prev[v as usize], m.next[v as usize]);
                if a == u32::MAX || b == u32::MAX {
                    continue;
                }
                let (pa, pb) = (m.p[a as usize], m.p[b as usize]);
                match slide(m.p[v as usize], y, pa, pb) {
                    Some(z) => y = z,
                    None => continue,
                }
            }
            let ok = star.iter().all(|&k| {
                let t = m.t[k as usize];
                let j = t.iter().position(|&x| x == v).unwrap_or(0);
                signed_area(
                    y,
                    m.p[t[(j + 1) % 3] as usize],
                    m.p[t[(j + 2) % 3] as usize],
                ) > 0.0
            });
            if ok {
                m.p[v as usize] = y;
            }
        }
    }
}

/// Flips the edge `k` of triangle `ti` (opposite `tu`'s local edge `j`): the triangles
/// become `[c, a, d]` and `[d, b, c]`, the neighbours follow.
fn flip(m: &mut FlipMesh<'_>, ti: usize, k: usize, u: usize, j: usize) {
    let tt = m.t[ti];
    let (a, b, c) = (tt[k], tt[(k + 1) % 3], tt[(k + 2) % 3]);
    let d = m.t[u][(j + 2) % 3];
    super::topology::flip_edge(m.t, m.nbr, ti, k, u, j);
    m.count[a as usize] -= 1;
    m.count[b as usize] -= 1;
    m.count[c as usize] += 1;
    m.count[d as usize] += 1;
    m.at[a as usize] = ti as u32;
    m.at[b as usize] = u as u32;
    m.at[c as usize] = ti as u32;
    m.at[d as usize] = ti as u32;
}

/// One pass of flips over the interior edges, in triangle order (see the module's text).
/// No flip leaves a triangle below `floor`; valence flips only with `valence`.
/// `touched[v]` is set for the nodes of every flip (and those a relaxation moved).
pub(super) fn flip_pass(
    m: &mut FlipMesh<'_>,
    floor: f64,
    slide: &Slide<'_>,
    touched: &mut [bool],
) -> FlipOutcome {
    let mut out = FlipOutcome::default();
    // A bound on the work (each flip lowers the deviation or raises a worst quality, so
    // cycles cannot last, but the bound makes that plain).
    let limit = 2 * m.t.len() + 16;
    let mut region = Vec::with_capacity(64);
    let mut saved: Vec<(DVec2, u32)> = Vec::with_capacity(32);
    let mut movers: Vec<u32> = Vec::with_capacity(32);
    for ti in 0..m.t.len() {
        let mut k = 0;
        while k < 3 && out.flips < limit {
            let u = m.nbr[ti][k];
            if u == u32::MAX || (u as usize) < ti {
                k += 1;
                continue;
            }
            let u = u as usize;
            let tt = m.t[ti];
            let (a, b, c) = (tt[k], tt[(k + 1) % 3], tt[(k + 2) % 3]);
            let tu = m.t[u];
            let Some(j) = (0..3).find(|&j| tu[j] == b && tu[(j + 1) % 3] == a) else {
                k += 1;
                continue;
            };
            let d = tu[(j + 2) % 3];
            if [a, b, c, d].iter().any(|&v| m.weight[v as usize] == 0) {
                k += 1;
                continue;
            }
            let dev = |v: u32| m.count[v as usize] - m.ideal[v as usize];
            let w = |v: u32| i32::from(m.weight[v as usize]);
            // Σ w dev² after minus before: a and b lose a triangle, c and d gain one.
            let d_energy = w(a) * (1 - 2 * dev(a))
                + w(b) * (1 - 2 * dev(b))
                + w(c) * (1 + 2 * dev(c))
                + w(d) * (1 + 2 * dev(d));
            if d_energy > 0 {
                k += 1;
                continue;
            }
            let (pa, pb, pc, pd) = (
                m.p[a as usize],
                m.p[b as usize],
                m.p[c as usize],
                m.p[d as usize],
            );
            if signed_area(pc, pa, pd) <= 0.0 || signed_area(pd, pb, pc) <= 0.0 {
                k += 1;
                continue;
            }
            let (q1, q2) = (triangle_quality(pa, pb, pc), triangle_quality(pb, pa, pd));
            if d_energy == 0 {
                let (q3, q4) = (triangle_quality(pc, pa, pd), triangle_quality(pd, pb, pc));
                if q3.min(q4) > q1.min(q2) + 1e-3 && q3.min(q4) >= floor {
                    flip(m, ti, k, u, j);
                    out.flips += 1;
                    out.gain += (q3 + q4) - (q1 + q2);
                    for v in [a, b, c, d] {
                        touched[v as usize] = true;
                    }
                    k = 0;
                } else {
                    k += 1;
                }
                continue;
            }
            // A valence flip, tried with the relaxation of its four nodes and their
            // neighbours, judged on the triangles around those.
            movers.clear();
            movers.extend([a, b, c, d]);
            region.clear();
            for v in [a, b, c, d] {
                star_of(m.t, m.nbr, m.at[v as usize], v, &mut region);
            }
            for &k in &region {
                movers.extend(m.t[k as usize]);
            }
            movers.sort_unstable();
            movers.dedup();
            // The flip's own four first, then the ring (sorted: the same order every time).
            movers.retain(|&v| ![a, b, c, d].contains(&v));
            movers.splice(0..0, [a, b, c, d]);
            region.clear();
            for &v in &movers {
                if m.at[v as usize] != u32::MAX {
                    star_of(m.t, m.nbr, m.at[v as usize], v, &mut region);
                }
            }
            region.sort_unstable();
            region.dedup();
            let (worst_before, sum_before, _) = quality_of(m.t, m.p, &region);
            saved.clear();
            saved.extend(movers.iter().map(|&v| (m.p[v as usize], m.at[v as usize])));
            let (old_ti, old_u, old_nti, old_nu) = (m.t[ti], m.t[u], m.nbr[ti], m.nbr[u]);
            flip(m, ti, k, u, j);
            relax(m, &movers, slide);
            // The same triangles (two of them replaced by the flip) cover the region.
            let (worst_after, sum_after, positive) = quality_of(m.t, m.p, &region);
            // A poor spot may get worse for a while (the sweeps lift it); a good one stays good.
            let kept = worst_before < POOR || worst_after >= worst_before.min(GOOD);
            if positive && worst_after >= floor && kept {
                out.flips += 1;
                out.gain += sum_after - sum_before;
                for &v in &movers {
                    touched[v as usize] = true;
                }
                k = 0;
                continue;
            }
            // Undo: the two triangles, their neighbours' back-pointers, the counts, the nodes.
            flip_back(m, ti, u, old_ti, old_u, old_nti, old_nu);
            for (i, &v) in movers.iter().enumerate() {
                (m.p[v as usize], m.at[v as usize]) = saved[i];
            }
            k += 1;
        }
    }
    out
}

/// Undoes [`flip`]: triangles `ti` and `u` back to `old_ti` and `old_u` with their
/// neighbours, the outer neighbours' back-pointers and the counts restored.
fn flip_back(
    m: &mut FlipMesh<'_>,
    ti: usize,
    u: usize,
    old_ti: [u32; 3],
    old_u: [u32; 3],
    old_nti: [u32; 3],
    old_nu: [u32; 3],
) {
    // After the flip, n_ad (now nbr[ti][1]) points to ti and n_bc (now nbr[u][1]) to u.
    let n_ad = m.nbr[ti][1];
    let n_bc = m.nbr[u][1];
    let [c, a, d] = m.t[ti];
    let b = m.t[u][1];
    m.t[ti] = old_ti;
    m.t[u] = old_u;
    m.nbr[ti] = old_nti;
    m.nbr[u] = old_nu;
    if n_ad != u32::MAX {
        for x in &mut m.nbr[n_ad as usize] {
            if *x == ti as u32 {
                *x = u as u32;
            }
        }
    }
    if n_bc != u32::MAX {
        for x in &mut m.nbr[n_bc as usize] {
            if *x == u as u32 {
                *x = ti as u32;
            }
        }
    }
    m.count[a as usize] += 1;
    m.count[b as usize] += 1;
    m.count[c as usize] -= 1;
    m.count[d as usize] -= 1;
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The ideal triangle count at a boundary node of the given domain angle (degrees): the
    /// domain on the left of prev -> x -> next.
    fn ideal_at(angle_deg: f64) -> i32 {
        let a = angle_deg.to_radians();
        // next along +x; prev at the angle, counter-clockwise from next through the domain.
        let x = DVec2::new(0.3, -0.2);
        let next = x + DVec2::new(1.0, 0.0);
        let prev = x + 0.7 * DVec2::new(a.cos(), a.sin());
        ideal_boundary_triangles(prev, x, next)
    }

    #[test]
    fn ideal_counts_follow_the_domain_angle() {
        for (angle, want) in [
            (20.0, 1),
            (60.0, 1),
            (80.0, 1),
            (90.0, 2),
            (120.0, 2),
            (170.0, 3),
            (180.0, 3),
            (190.0, 3),
            (240.0, 4),
            (300.0, 5),
            (350.0, 6),
        ] {
            assert_eq!(ideal_at(angle), want, "at {angle} degrees");
        }
    }

    /// Two flat triangles on a long edge: no flip while it would worsen the valences; with
    /// ideal counts that ask for it, the flip to the short diagonal, both triangles better,
    /// positive, and the neighbours mutual.
    #[test]
    fn a_valence_flip_keeps_the_neighbours_mutual() {
        // A thin quad a, b with c above and d below: the edge a-b is long, c-d short.
        let mut p = vec![
            DVec2::new(0.0, 0.0),
            DVec2::new(2.0, 0.0),
            DVec2::new(1.0, 0.6),
            DVec2::new(1.0, -0.6),
        ];
        let mut t = vec![[0u32, 1, 2], [1, 0, 3]];
        let mut nbr = vec![[1u32, u32::MAX, u32::MAX], [0, u32::MAX, u32::MAX]];
        let mut count = vec![2, 2, 1, 1];
        let ideal = vec![2, 2, 1, 1];
        let weight = vec![1u8; 4];
        let mobility = vec![Mobility::Fixed; 4];
        let none = vec![u32::MAX; 4];
        let mut at = vec![0, 0, 0, 1];
        let mut touched = vec![false; 4];
        let before = triangle_quality(p[0], p[1], p[2]).min(triangle_quality(p[1], p[0], p[3]));
        let mut m = FlipMesh {
            t: &mut t,
            nbr: &mut nbr,
            p: &mut p,
            count: &mut count,
            ideal: &ideal,
            weight: &weight,
            mobility: &mobility,
            prev: &none,
            next: &none,
            at: &mut at,
        };
        // The flip a-b -> c-d changes the counts by -1, -1, +1, +1: deviation 0 -> 4, so no
        // flip; with the ideal counts of the flipped pair, deviation 4 -> 0.
        let o = flip_pass(&mut m, 0.0, &|_, y, _, _| Some(y), &mut touched);
        assert_eq!(o.flips, 0, "a flip that worsens the valences");
        let ideal = vec![1, 1, 2, 2];
        m.ideal = &ideal;
        let o = flip_pass(&mut m, 0.0, &|_, y, _, _| Some(y), &mut touched);
        assert_eq!(o.flips, 1);
        let after = t
            .iter()
            .map(|t| triangle_quality(p[t[0] as usize], p[t[1] as usize], p[t[2] as usize]))
            .fold(1.0, f64::min);
        assert!(after > before, "{after} <= {before}");
        for (k, tr) in t.iter().enumerate() {
            assert!(signed_area(p[tr[0] as usize], p[tr[1] as usize], p[tr[2] as usize]) > 0.0);
            for e in 0..3 {
                let u = nbr[k][e];
                if u != u32::MAX {
                    assert!(nbr[u as usize].contains(&(k as u32)));
                    let (a, b) = (tr[e], tr[(e + 1) % 3]);
                    assert!(t[u as usize].contains(&a) && t[u as usize].contains(&b));
                }
            }
        }
        assert!(t.iter().all(|tr| tr.contains(&2) && tr.contains(&3)));
    }
}
