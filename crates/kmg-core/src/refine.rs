//! Regular refinement and 6-node triangles (Section 6 of the paper).
//!
//! [`refine`] splits every triangle into four through its edge midpoints, projects the
//! midpoints of boundary edges onto the boundary and builds the children's topology directly
//! from the parent's (each edge splits into two, each triangle adds three interior edges), so
//! no sort over the whole mesh is needed. [`to_quadratic`] adds one node per edge midpoint.
//!
//! Node numbering of a refined mesh: the parent's `N` nodes keep their indices (so the fixed
//! points stay the first `n_fixed` nodes), and the midpoint of parent edge `e` is node `N + e`;
//! hence `N' = N + E` exactly. The children of parent triangle `t = [v1, v2, v3]` are
//! `4t .. 4t + 4`: `[v1 m12 m31]`, `[m12 v2 m23]`, `[m31 m23 v3]`, `[m12 m23 m31]`, with `m12`
//! the midpoint of local edge 1–2 and so on (the published `kmg2dref.m` pairs the corners with
//! the wrong midpoints and builds an overlapping mesh; this is the order that reproduces
//! Table 9).

use std::borrow::Cow;
use std::sync::atomic::{AtomicBool, Ordering};

use glam::DVec2;

use crate::distance::Distance;
use crate::limits::{MemoryError, memory_limit, mib, try_collect, try_copy};
use crate::mesh::{InnerEdge, Mesh, NO_NEIGHBOUR};
use crate::par::Parallelism;
use crate::projection;

/// Where [`refine_on`] and [`to_quadratic_on`] put the midpoint of an inner edge
/// ([`Mesh::inner_edges`]: an interface or an embedded curve): onto the curve of its tag.
/// Any `Fn(u32, DVec2) -> Option<DVec2> + Sync` closure is one.
pub trait InnerCurves: Sync {
    /// The point of the curve of inner-edge tag `tag` (an index into [`Mesh::tag_names`])
    /// nearest to `p`, the chord midpoint of one of its edges; `None` leaves `p` where it is.
    fn project(&self, tag: u32, p: DVec2) -> Option<DVec2>;
}

impl<F: Fn(u32, DVec2) -> Option<DVec2> + Sync> InnerCurves for F {
    fn project(&self, tag: u32, p: DVec2) -> Option<DVec2> {
        self(tag, p)
    }
}

/// The inner edges of `m` split at the midpoint node `n + e` of their edge `e`, each half
/// oriented as its parent with its tag and sides, sorted; the midpoints put on their curve
/// by `curves` when given. `None` if an inner edge is not an edge of `m`.
fn split_inner_edges(
    m: &Mesh,
    points: &mut [DVec2],
    n: usize,
    curves: Option<&dyn InnerCurves>,
) -> Option<Vec<InnerEdge>> {
    let mut out = Vec::with_capacity(2 * m.inner_edges.len());
    for ie in &m.inner_edges {
        let [a, b] = ie.nodes;
        let e = m.edges.binary_search(&[a.min(b), a.max(b)]).ok()?;
        let mid = (n + e) as u32;
        if let Some(c) = curves
            && let Some(q) = c.project(ie.tag, points[mid as usize])
            && q.is_finite()
        {
            points[mid as usize] = q;
        }
        out.push(InnerEdge {
            nodes: [a, mid],
            ..*ie
        });
        out.push(InnerEdge {
            nodes: [mid, b],
            ..*ie
        });
    }
    out.sort_unstable_by_key(|e| (e.nodes, e.tag));
    Some(out)
}

/// Projection tolerance relative to the mesh extent (the mesh invariant is 1e-10).
const PROJECT_REL_TOL: f64 = 1e-12;

/// Whether the lists of `m` (restricted to its first `nc` nodes) have the right lengths and
/// indices in range: what [`refine_once_with`] needs to run; it checks the rest (every triangle edge
/// the edge of its corners, every neighbour across it sharing it) as it goes.
fn in_range(m: &Mesh, nc: usize, par: Parallelism) -> bool {
    let (nt, ne, nb) = (m.triangles.len(), m.edges.len(), m.boundary_edges.len());
    if m.triangle_edges.len() != nt
        || m.neighbours.len() != nt
        || m.boundary_edge_ids.len() != nb
        || m.boundary_tags.len() != nb
        || nc + ne > u32::MAX as usize
        || 4 * nt > u32::MAX as usize
    {
        return false;
    }
    let (n, ne32, nt32) = (nc as u32, ne as u32, nt as u32);
    par.all(ne, |e| {
        let [a, b] = m.edges[e];
        a < b && b < n
    }) && par.all(nt, |t| {
        m.triangles[t].iter().all(|&v| v < n)
            && m.triangle_edges[t].iter().all(|&e| e < ne32)
            && m.neighbours[t]
                .iter()
                .all(|&u| u == NO_NEIGHBOUR || (u < nt32 && u as usize != t))
    }) && (0..nb).all(|i| {
        let [a, b] = m.boundary_edges[i];
        let e = m.boundary_edge_ids[i] as usize;
        e < ne && m.edges[e] == [a.min(b), a.max(b)]
    }) && m.boundary_nodes.iter().all(|&v| v < n)
}

/// The corners of `mesh` with topology rebuilt from its triangles (dropping any that name a
/// node that does not exist) and tagged against `geometry`.
fn rebuilt(mesh: &Mesh, geometry: &dyn Distance) -> Mesh {
    let nc = mesh.corner_count().min(mesh.points.len());
    let mut m = mesh.clone();
    m.points.truncate(nc);
    m.mid_nodes = None;
    m.edge_midpoints = None;
    m.triangles.retain(|t| t.iter().all(|&v| (v as usize) < nc));
    m.n_fixed = m.n_fixed.min(nc);
    m.rebuild_topology();
    m.assign_tags(geometry);
    m
}

/// Whether the triangle edges and neighbours of `m` (whose lists are [`in_range`]) match its
/// triangles.
fn matches_triangles(m: &Mesh) -> bool {
    Parallelism::Rayon.all(m.triangles.len(), |t| {
        let tri = m.triangles[t];
        (0..3).all(|k| {
            let (a, b) = (tri[k], tri[(k + 1) % 3]);
            let e = m.triangle_edges[t][k];
            let u = m.neighbours[t][k];
            m.edges[e as usize] == [a.min(b), a.max(b)]
                && (u == NO_NEIGHBOUR || m.triangle_edges[u as usize].contains(&e))
        })
    })
}

/// The 3-node mesh of the corners: as given if its lists are [`in_range`], else [`rebuilt`].
fn linear<'a>(mesh: &'a Mesh, geometry: &dyn Distance, par: Parallelism) -> Cow<'a, Mesh> {
    let nc = mesh.corner_count().min(mesh.points.len());
    if !in_range(mesh, nc, par) {
        return Cow::Owned(rebuilt(mesh, geometry));
    }
    if mesh.mid_nodes.is_none() && mesh.edge_midpoints.is_none() {
        return Cow::Borrowed(mesh);
    }
    let mut m = mesh.clone();
    m.points.truncate(nc);
    m.mid_nodes = None;
    m.edge_midpoints = None;
    m.boundary_nodes.retain(|&v| (v as usize) < nc);
    Cow::Owned(m)
}

/// One level, rebuilding the topology first if the given one turns out inconsistent.
fn refine_checked(m: &Mesh, geometry: &dyn Distance, tol: f64, par: Parallelism) -> Mesh {
    refine_checked_on(m, geometry, None, tol, par)
}

/// [`refine_checked`] with the inner edges' midpoints put on their curves.
fn refine_checked_on(
    m: &Mesh,
    geometry: &dyn Distance,
    curves: Option<&dyn InnerCurves>,
    tol: f64,
    par: Parallelism,
) -> Mesh {
    if let Ok(child) = refine_once_with(m, geometry, curves, tol, par, &|_| true) {
        return child;
    }
    let fresh = rebuilt(m, geometry);
    // A rebuilt topology is consistent by construction; should it not be, return it unrefined
    // rather than fail.
    refine_once_with(&fresh, geometry, curves, tol, par, &|_| true).unwrap_or(fresh)
}

/// [`refine`] that also puts the midpoints of the inner edges (interfaces and embedded
/// curves) on their curves: `curves` projects the midpoint of each inner edge onto the curve
/// of its tag at every level. [`refine`] splits the inner edges alike but leaves their
/// midpoints at the chord's midpoint (right for straight interfaces; a curved one stays
/// the polygon of the coarse mesh).
pub fn refine_on(
    mesh: &Mesh,
    geometry: &dyn Distance,
    curves: &dyn InnerCurves,
    levels: usize,
    par: Parallelism,
) -> Mesh {
    if levels == 0 {
        return mesh.clone();
    }
    let base = linear(mesh, geometry, par);
    let tol = PROJECT_REL_TOL * base.extent().max(f64::MIN_POSITIVE);
    let mut current = refine_checked_on(&base, geometry, Some(curves), tol, par);
    drop(base);
    for _ in 1..levels {
        current = refine_checked_on(&current, geometry, Some(curves), tol, par);
    }
    current
}

/// Refines `mesh` `levels` times by regular 1 → 4 splitting (0 levels: a copy).
///
/// Every level adds one node per edge (`N' = N + E`), projects the midpoints of boundary edges
/// onto the boundary of `geometry` (`projection::onto_boundary`, to `1e-12` of the mesh
/// extent), and rebuilds edges, triangle edges, neighbours, boundary edges, boundary nodes and
/// tags (a boundary edge's two halves inherit its tag). Regions: the four children of a
/// triangle keep its region; each inner edge splits into two halves oriented as it, with its
/// tag and sides, their shared node at the chord's midpoint (see [`refine_on`] to put it on
/// the curve). The fixed points stay the first `n_fixed` nodes. A 6-node mesh is refined
/// through its corner triangles and comes back as a 3-node mesh (apply [`to_quadratic`] after).
/// The input's edges, triangle edges and neighbours are used as they are when they agree with
/// its triangles (a check of one pass); otherwise they are rebuilt first. The result is the
/// same bit for bit whatever `par` is.
pub fn refine(mesh: &Mesh, geometry: &dyn Distance, levels: usize, par: Parallelism) -> Mesh {
    if levels == 0 {
        return mesh.clone();
    }
    let base = linear(mesh, geometry, par);
    let tol = PROJECT_REL_TOL * base.extent().max(f64::MIN_POSITIVE);
    let mut current = refine_checked(&base, geometry, tol, par);
    drop(base);
    for _ in 1..levels {
        current = refine_checked(&current, geometry, tol, par);
    }
    current
}

/// [`refine`] that reports progress and can be stopped: `progress` is called with the fraction
/// of the whole work done (from 0 to 1; level `k` counts `4^k`, as its size; between the
/// phases of a level and every 32 768 parent triangles inside it, from the worker threads of
/// `par` too, so calls may come slightly out of order) and returns whether to go on. `None`
/// when it said stop; otherwise the mesh is [`refine`]'s, bit for bit.
pub fn refine_with(
    mesh: &Mesh,
    geometry: &dyn Distance,
    levels: usize,
    par: Parallelism,
    progress: &(dyn Fn(f64) -> bool + Sync),
) -> Option<Mesh> {
    if !progress(0.0) {
        return None;
    }
    if levels == 0 {
        return Some(mesh.clone());
    }
    let weight = |k: usize| 4f64.powi(k.min(60) as i32);
    let total: f64 = (1..=levels).map(weight).sum();
    let base = linear(mesh, geometry, par);
    let tol = PROJECT_REL_TOL * base.extent().max(f64::MIN_POSITIVE);
    let mut done = 0.0;
    let mut current: Option<Mesh> = None;
    for k in 1..=levels {
        let w = weight(k);
        let hook = |f: f64| progress((done + w * f.clamp(0.0, 1.0)) / total);
        let parent = current.as_ref().unwrap_or(&*base);
        let child = match refine_once_with(parent, geometry, None, tol, par, &hook) {
            Ok(child) => child,
            Err(Stopped::Cancelled) => return None,
            Err(Stopped::Inconsistent) => {
                let fresh = rebuilt(parent, geometry);
                match refine_once_with(&fresh, geometry, None, tol, par, &hook) {
                    Ok(child) => child,
                    Err(Stopped::Cancelled) => return None,
                    Err(Stopped::Inconsistent) => fresh,
                }
            }
        };
        current = Some(child);
        done += w;
        if !progress(done / total) {
            return None;
        }
    }
    current
}

/// Node, edge, triangle and boundary-edge counts of a mesh.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Counts {
    n: u64,
    e: u64,
    t: u64,
    b: u64,
}

impl Counts {
    /// Bytes of a 3-node mesh of these counts (every list of [`Mesh`]).
    fn bytes(self) -> u64 {
        let Counts { n, e, t, b } = self;
        // points 16, boundary_nodes 4 (at most n), triangles + triangle_edges + neighbours 36,
        // edges 8, boundary_edges + ids + tags 16.
        20u64
            .saturating_mul(n)
            .saturating_add(36u64.saturating_mul(t))
            .saturating_add(8u64.saturating_mul(e))
            .saturating_add(16u64.saturating_mul(b))
    }

    /// The counts after one level: `N + E` nodes, `2E + 3T` edges, `4T` triangles, `2B` (the
    /// recurrence [`Wide::after`] solves; the tests step it level by level).
    #[cfg(test)]
    fn child(self) -> Counts {
        Counts {
            n: self.n.saturating_add(self.e),
            e: self
                .e
                .saturating_mul(2)
                .saturating_add(self.t.saturating_mul(3)),
            t: self.t.saturating_mul(4),
            b: self.b.saturating_mul(2),
        }
    }
}

/// The peak memory, in bytes, of [`refine`] applied `levels` times to `mesh`: at each level
/// the parent, the child and the level's work lists (12 bytes an edge, 4 a node); the largest
/// over the levels (`u64::MAX` when it overflows).
pub fn refine_memory(mesh: &Mesh, levels: usize) -> u64 {
    refine_memory_of_counts(
        mesh.corner_count() as u64,
        mesh.edges.len() as u64,
        mesh.triangles.len() as u64,
        mesh.boundary_edges.len() as u64,
        levels,
    )
}

/// [`refine_memory`] from the counts of a 3-node mesh alone: `nodes` corner nodes, `edges`,
/// `triangles` and `boundary_edges` (for a caller that holds the mesher's arrays, not a
/// [`Mesh`]: the studio's Refine button).
pub fn refine_memory_of_counts(
    nodes: u64,
    edges: u64,
    triangles: u64,
    boundary_edges: u64,
    levels: usize,
) -> u64 {
    // Every count grows with each level, so the peak is the last level's: parent `levels - 1`
    // and child `levels`, both in closed form (no loop over the levels: a count of 4 294 967 295
    // is refused as fast as 1).
    if levels == 0 {
        return 0;
    }
    let start = Wide::of(nodes, edges, triangles, boundary_edges);
    let parent = start.after(levels - 1);
    let child = start.after(levels);
    let work = parent.e.mul(12).add(parent.n.mul(4));
    parent.bytes().add(child.bytes()).add(work).to_u64()
}

/// A count in `u128` that saturates (`u128::MAX` stands for "more than any memory"): wide
/// enough that every value an estimate of `u64` counts passes through is exact or saturated,
/// so the estimate clamped to `u64` is what `u64` saturating arithmetic level by level gives.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Sat(u128);

impl Sat {
    fn add(self, o: Sat) -> Sat {
        Sat(self.0.saturating_add(o.0))
    }
    fn mul(self, k: u128) -> Sat {
        Sat(self.0.saturating_mul(k))
    }
    fn times(self, o: Sat) -> Sat {
        Sat(self.0.saturating_mul(o.0))
    }
    /// `2^k` (saturated past `u128`).
    fn pow2(k: usize) -> Sat {
        Sat(if k < 128 { 1u128 << k } else { u128::MAX })
    }
    /// `self - 1` for `self >= 1` (a saturated value stays out of `u64` range).
    fn less_one(self) -> Sat {
        Sat(self.0 - 1)
    }
    fn to_u64(self) -> u64 {
        u64::try_from(self.0).unwrap_or(u64::MAX)
    }
}

/// [`Counts`] in saturating `u128` ([`Sat`]), with the counts after any number of levels in
/// closed form.
#[derive(Clone, Copy, Debug)]
struct Wide {
    n: Sat,
    e: Sat,
    t: Sat,
    b: Sat,
}

impl Wide {
    fn of(n: u64, e: u64, t: u64, b: u64) -> Wide {
        let w = |x: u64| Sat(u128::from(x));
        Wide {
            n: w(n),
            e: w(e),
            t: w(t),
            b: w(b),
        }
    }

    /// The counts after `k` levels of [`Counts::child`] (`N' = N + E`, `E' = 2E + 3T`,
    /// `T' = 4T`, `B' = 2B`) solved: `T_k = 4^k T`, `B_k = 2^k B`,
    /// `E_k = 2^k E + 3T·2^(k-1)(2^k - 1)` and `N_k = N + (2^k - 1)E + (2^k - 1)(2^(k-1) - 1)T`.
    fn after(self, k: usize) -> Wide {
        if k == 0 {
            return self;
        }
        let p = Sat::pow2(k);
        let half = Sat::pow2(k - 1);
        let p1 = p.less_one();
        Wide {
            n: self
                .n
                .add(self.e.times(p1))
                .add(self.t.times(p1).times(half.less_one())),
            e: self.e.times(p).add(self.t.mul(3).times(half).times(p1)),
            t: self.t.times(p).times(p),
            b: self.b.times(p),
        }
    }

    /// [`Counts::bytes`] of these counts.
    fn bytes(self) -> Sat {
        self.n
            .mul(20)
            .add(self.t.mul(36))
            .add(self.e.mul(8))
            .add(self.b.mul(16))
    }
}

/// [`refine`] that first estimates the memory it needs ([`refine_memory`]) and refuses when
/// that is more than `limit` bytes (by default [`memory_limit`]), and that reserves each
/// level's memory fallibly before building it, so a run short of memory gets a
/// [`MemoryError`] naming the estimate and the limit instead of
/// an abort. The mesh is the same as [`refine`]'s, bit for bit.
pub fn try_refine(
    mesh: &Mesh,
    geometry: &dyn Distance,
    levels: usize,
    par: Parallelism,
    limit: Option<(u64, String)>,
) -> Result<Mesh, crate::error::MemoryError> {
    try_refine_levels(mesh, geometry, levels, par, limit, &mut |_, _| true)
        .map(|m| m.unwrap_or_else(|| mesh.clone()))
}

/// [`try_refine`] with `before_level(k, m)` called before level `k` (1-based) refines `m`;
/// `false` stops there (`Ok(None)`). The same mesh as [`try_refine`], bit for bit.
pub fn try_refine_levels(
    mesh: &Mesh,
    geometry: &dyn Distance,
    levels: usize,
    par: Parallelism,
    limit: Option<(u64, String)>,
    before_level: &mut dyn FnMut(usize, &Mesh) -> bool,
) -> Result<Option<Mesh>, crate::error::MemoryError> {
    try_refine_levels_on(mesh, geometry, None, levels, par, limit, before_level)
}

/// [`try_refine_levels`] that also puts the inner edges' midpoints on their curves
/// (`curves`, as [`refine_on`] does); `None` is [`try_refine_levels`], bit for bit.
pub fn try_refine_levels_on(
    mesh: &Mesh,
    geometry: &dyn Distance,
    curves: Option<&dyn InnerCurves>,
    levels: usize,
    par: Parallelism,
    limit: Option<(u64, String)>,
    before_level: &mut dyn FnMut(usize, &Mesh) -> bool,
) -> Result<Option<Mesh>, crate::error::MemoryError> {
    let what = |levels: usize| {
        format!(
            "refining {} triangles {levels} time{} (to about {} triangles)",
            mesh.triangles.len(),
            if levels == 1 { "" } else { "s" },
            (mesh.triangles.len() as u64).saturating_mul(4u64.saturating_pow(levels as u32))
        )
    };
    let advice = "use fewer refinements or a larger h0".to_owned();
    let needed = refine_memory(mesh, levels);
    let limit = limit.or_else(memory_limit);
    if let Some((limit, name)) = &limit
        && needed > *limit
    {
        return Err(MemoryError {
            what: what(levels),
            needed,
            limit: *limit,
            limit_name: name.clone(),
            advice,
        });
    }
    if levels == 0 {
        return Ok(Some(mesh.clone()));
    }
    // Each level's peak is reserved (and released) before the level runs: under an
    // address-space limit the reservation fails cleanly where the level's own allocations
    // would abort.
    let probe = |m: &Mesh| -> Result<(), MemoryError> {
        let bytes = refine_memory(m, 1);
        let mut v: Vec<u8> = Vec::new();
        v.try_reserve_exact(usize::try_from(bytes).unwrap_or(usize::MAX))
            .map_err(|_| MemoryError {
                what: what(levels),
                needed,
                limit: limit.as_ref().map_or(bytes, |l| l.0),
                limit_name: format!(
                    "what could be reserved (a reservation of {} for one level failed)",
                    mib(bytes)
                ),
                advice: advice.clone(),
            })
    };
    if !before_level(1, mesh) {
        return Ok(None);
    }
    probe(mesh)?;
    let base = linear(mesh, geometry, par);
    let tol = PROJECT_REL_TOL * base.extent().max(f64::MIN_POSITIVE);
    let mut current = refine_checked_on(&base, geometry, curves, tol, par);
    drop(base);
    for level in 2..=levels {
        if !before_level(level, &current) {
            return Ok(None);
        }
        probe(&current)?;
        current = refine_checked_on(&current, geometry, curves, tol, par);
    }
    Ok(Some(current))
}

/// Projects the midpoint nodes `base + e` of the boundary edges `ids` (edges `edges[e]`).
fn project_midpoints(
    points: &mut [DVec2],
    edges: &[[u32; 2]],
    ids: &[u32],
    base: usize,
    geometry: &dyn Distance,
    tol: f64,
) {
    for &e in ids {
        let [a, b] = edges[e as usize];
        let h = (points[a as usize] - points[b as usize]).length();
        let v = base + e as usize;
        let step = f64::EPSILON.sqrt() * h.max(tol);
        points[v] = projection::onto_boundary(geometry, points[v], step, tol);
    }
}

/// Why [`refine_once_with`] gave no mesh.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Stopped {
    /// The triangle edges or neighbours do not match the triangles.
    Inconsistent,
    /// The hook said stop.
    Cancelled,
}

/// How many parent triangles between two calls of the hook inside a level.
const HOOK_EVERY: usize = 1 << 15;

/// One level of refinement of a 3-node mesh whose lists are [`in_range`], the inner edges'
/// midpoints put on their curves by `curves` when given; calls `hook` with the fraction of
/// the level done (between its phases and every [`HOOK_EVERY`] parent triangles; calls from
/// several threads may come out of order) and stops when it returns `false`;
/// `Inconsistent` if its triangle edges or neighbours do not match its triangles.
fn refine_once_with(
    m: &Mesh,
    geometry: &dyn Distance,
    curves: Option<&dyn InnerCurves>,
    tol: f64,
    par: Parallelism,
    hook: &(dyn Fn(f64) -> bool + Sync),
) -> Result<Mesh, Stopped> {
    let go_on = |f: f64| {
        if hook(f) {
            Ok(())
        } else {
            Err(Stopped::Cancelled)
        }
    };
    go_on(0.0)?;
    let n = m.points.len();
    let ne = m.edges.len();
    let nt = m.triangles.len();
    // Nodes: the parent's, then one per edge.
    let mut points = Vec::with_capacity(n + ne);
    points.extend_from_slice(&m.points);
    {
        let (p, edges) = (&m.points, &m.edges);
        par.extend_range(&mut points, ne, |e| {
            let [a, b] = edges[e];
            (p[a as usize] + p[b as usize]) * 0.5
        });
    }
    go_on(0.1)?;
    project_midpoints(
        &mut points,
        &m.edges,
        &m.boundary_edge_ids,
        n,
        geometry,
        tol,
    );
    let inner_edges = if m.inner_edges.is_empty() {
        Vec::new()
    } else {
        split_inner_edges(m, &mut points, n, curves).ok_or(Stopped::Inconsistent)?
    };
    go_on(0.2)?;

    // Edges, sorted by (min, max) as `Mesh::rebuild_topology` orders them. First the halves
    // [v, n + e] of the parent edges (v < n), grouped by v and, within a group, by e.
    let n_half = 2 * ne;
    let mut edges: Vec<[u32; 2]> = vec![[0; 2]; n_half + 3 * nt];
    let mut cursor = vec![0u32; n + 1];
    for &[a, b] in &m.edges {
        cursor[a as usize + 1] += 1;
        cursor[b as usize + 1] += 1;
    }
    for v in 0..n {
        cursor[v + 1] += cursor[v];
    }
    // halves[e] = [index of [a, n+e], index of [b, n+e]] for parent edge e = [a, b].
    let mut halves = vec![[0u32; 2]; ne];
    for (e, &[a, b]) in m.edges.iter().enumerate() {
        let mid = (n + e) as u32;
        let ia = cursor[a as usize];
        cursor[a as usize] += 1;
        let ib = cursor[b as usize];
        cursor[b as usize] += 1;
        edges[ia as usize] = [a, mid];
        edges[ib as usize] = [b, mid];
        halves[e] = [ia, ib];
    }
    drop(cursor);
    // Then the interior edges [n + lo, n + hi] (three per parent triangle: interior edge k of
    // triangle t joins the midpoints of its local edges k and k + 1), grouped by lo and sorted
    // by hi within a group. The group of lo holds the interior edges of the (at most two)
    // triangles on either side of parent edge lo, so each position is found locally.
    let mut start = vec![0u32; ne + 1];
    for te in &m.triangle_edges {
        let [e0, e1, e2] = *te;
        start[e0.min(e1) as usize + 1] += 1;
        start[e1.min(e2) as usize + 1] += 1;
        start[e2.min(e0) as usize + 1] += 1;
    }
    for e in 0..ne {
        start[e + 1] += start[e];
    }
    go_on(0.3)?;

    // Children, their edges and neighbours, four per parent triangle.
    // The index of the half [v, n + e] of parent edge e = [a, b] (a < b) at its end v.
    let half_at =
        |e: u32, v: u32, other: u32| -> u32 { halves[e as usize][usize::from(v > other)] };
    let inconsistent = AtomicBool::new(false);
    let cancelled = AtomicBool::new(false);
    let mut triangles = vec![[0u32; 3]; 4 * nt];
    let mut triangle_edges = vec![[0u32; 3]; 4 * nt];
    let mut neighbours = vec![[0u32; 3]; 4 * nt];
    par.for_each_chunk3_mut(
        &mut triangles,
        &mut triangle_edges,
        &mut neighbours,
        4,
        |t, ct, ce, cn| {
            if t % HOOK_EVERY == 0
                && !cancelled.load(Ordering::Relaxed)
                && !hook(0.3 + 0.6 * t as f64 / nt.max(1) as f64)
            {
                cancelled.store(true, Ordering::Relaxed);
            }
            if cancelled.load(Ordering::Relaxed) {
                return;
            }
            let tri = m.triangles[t];
            let te = m.triangle_edges[t];
            let nb = m.neighbours[t];
            // Each local edge must be the parent edge of its corners.
            let mut ok = (0..3).all(|k| {
                let (a, b) = (tri[k], tri[(k + 1) % 3]);
                m.edges[te[k] as usize] == [a.min(b), a.max(b)]
            });
            // Across local edge k = (v_k, v_k+1): the corner children of the neighbour at
            // v_k and at v_k+1 (its edge runs v_k+1 -> v_k), and how many of its edges lie
            // strictly between (lo, hi) for the interior edges of t that start at edge k.
            let mut at = [[NO_NEIGHBOUR; 2]; 3];
            let mut nbe = [[u32::MAX; 3]; 3];
            for k in 0..3 {
                let u = nb[k];
                if u != NO_NEIGHBOUR {
                    let tu = m.triangles[u as usize];
                    let v = tri[k];
                    let j = if tu[0] == v {
                        0
                    } else if tu[1] == v {
                        1
                    } else {
                        2
                    };
                    at[k] = [4 * u + j, 4 * u + (j + 2) % 3];
                    nbe[k] = m.triangle_edges[u as usize];
                    // The neighbour runs the shared edge the other way round.
                    ok &= tu[j as usize] == v
                        && tu[(j as usize + 2) % 3] == tri[(k + 1) % 3]
                        && nbe[k][(j as usize + 2) % 3] == te[k];
                }
            }
            // Interior edge k joins the midpoints of local edges k and k + 1; its index is
            // its group's start plus the group members before it (the third edge of t, and the
            // edges of the triangle across lo, that lie strictly between lo and hi).
            let i: [u32; 3] = std::array::from_fn(|k| {
                let (x, y) = (te[k], te[(k + 1) % 3]);
                let (lo, hi, kl) = if x < y {
                    (x, y, k)
                } else {
                    (y, x, (k + 1) % 3)
                };
                let between = |z: u32| u32::from(lo < z && z < hi);
                let [z0, z1, z2] = nbe[kl];
                let pos = start[lo as usize]
                    + between(te[(k + 2) % 3])
                    + between(z0)
                    + between(z1)
                    + between(z2);
                n_half as u32 + pos
            });
            let [v0, v1, v2] = tri;
            let [e0, e1, e2] = te;
            let [m0, m1, m2] = te.map(|e| (n as u32) + e);
            ct[0] = [v0, m0, m2];
            ct[1] = [m0, v1, m1];
            ct[2] = [m2, m1, v2];
            ct[3] = [m0, m1, m2];
            ce[0] = [half_at(e0, v0, v1), i[2], half_at(e2, v0, v2)];
            ce[1] = [half_at(e0, v1, v0), half_at(e1, v1, v2), i[0]];
            ce[2] = [i[1], half_at(e1, v2, v1), half_at(e2, v2, v0)];
            ce[3] = i;
            let t4 = 4 * t as u32;
            cn[0] = [at[0][0], t4 + 3, at[2][1]];
            cn[1] = [at[0][1], at[1][0], t4 + 3];
            cn[2] = [t4 + 3, at[1][1], at[2][0]];
            cn[3] = [t4 + 1, t4 + 2, t4];
            if !ok {
                inconsistent.store(true, Ordering::Relaxed);
            }
        },
    );
    drop(start);
    if cancelled.into_inner() {
        return Err(Stopped::Cancelled);
    }
    if inconsistent.into_inner() {
        return Err(Stopped::Inconsistent);
    }
    go_on(0.9)?;
    // The interior edges themselves; the centre child's edges are the interior edges.
    for (t, te) in m.triangle_edges.iter().enumerate() {
        let i = triangle_edges[4 * t + 3];
        for k in 0..3 {
            let (x, y) = (te[k], te[(k + 1) % 3]);
            edges[i[k] as usize] = [n as u32 + x.min(y), n as u32 + x.max(y)];
        }
    }

    // Boundary edges in edge order, each half with its parent's tag.
    let mut boundary: Vec<(u32, [u32; 2], u32)> = Vec::with_capacity(2 * m.boundary_edges.len());
    for (i, &[a, b]) in m.boundary_edges.iter().enumerate() {
        let e = m.boundary_edge_ids[i];
        let mid = (n as u32) + e;
        let tag = m.boundary_tags[i];
        boundary.push((half_at(e, a, b), [a, mid], tag));
        boundary.push((half_at(e, b, a), [mid, b], tag));
    }
    boundary.sort_unstable_by_key(|x| x.0);
    let mut boundary_nodes = m.boundary_nodes.clone();
    let mut mids: Vec<u32> = m.boundary_edge_ids.iter().map(|&e| n as u32 + e).collect();
    mids.sort_unstable();
    boundary_nodes.extend(mids);

    Ok(Mesh {
        points,
        triangles,
        mid_nodes: None,
        edges,
        edge_midpoints: None,
        triangle_edges,
        neighbours,
        boundary_edge_ids: boundary.iter().map(|x| x.0).collect(),
        boundary_edges: boundary.iter().map(|x| x.1).collect(),
        boundary_tags: boundary.iter().map(|x| x.2).collect(),
        tag_names: m.tag_names.clone(),
        boundary_nodes,
        n_fixed: m.n_fixed,
        // Each triangle's four children are `4t..4t + 4`.
        regions: m.regions.iter().flat_map(|&r| [r; 4]).collect(),
        region_names: m.region_names.clone(),
        inner_edges,
    })
}

/// The 6-node mesh of `mesh`'s corner triangles: one node per edge at its midpoint, numbered
/// `N + e` after the `N` corners; `mid_nodes[t]` lists the midpoints of local edges 1–2, 2–3,
/// 3–1; `edge_midpoints[e]` is edge `e`'s node; the boundary nodes include the midpoints of
/// boundary edges. Boundary midpoints stay on the straight edge unless `curved`, which projects
/// them onto the boundary of `geometry`. A 6-node input is rebuilt from its corners.
///
/// Panics when its memory cannot be had; [`try_to_quadratic`] answers an error instead.
pub fn to_quadratic(mesh: &Mesh, geometry: &dyn Distance, curved: bool) -> Mesh {
    to_quadratic_on(mesh, geometry, curved, None)
}

/// [`to_quadratic`] that, when `curved`, also puts the midpoint nodes of the inner edges
/// (interfaces and embedded curves) on their curves through `curves`: curved 6-node
/// triangles on both sides of an interface. Without `curves` (or not `curved`) those
/// midpoints stay at the chord's midpoint, as in [`to_quadratic`].
pub fn to_quadratic_on(
    mesh: &Mesh,
    geometry: &dyn Distance,
    curved: bool,
    curves: Option<&dyn InnerCurves>,
) -> Mesh {
    match quadratic(mesh, geometry, curved, curves) {
        Ok(m) => m,
        Err(bytes) => panic!(
            "out of memory: the 6-node mesh could not reserve {}",
            mib(bytes)
        ),
    }
}

/// The bytes of the 6-node mesh of `mesh` (a 3-node one of its counts, plus a node, a point
/// and an `edge_midpoints` entry per edge, a `mid_nodes` triple per triangle and a boundary
/// node per boundary edge): what [`to_quadratic`] allocates.
pub fn quadratic_memory(mesh: &Mesh) -> u64 {
    let c = Counts {
        n: mesh.corner_count() as u64,
        e: mesh.edges.len() as u64,
        t: mesh.triangles.len() as u64,
        b: mesh.boundary_edges.len() as u64,
    };
    c.bytes()
        .saturating_add(20u64.saturating_mul(c.e))
        .saturating_add(12u64.saturating_mul(c.t))
        .saturating_add(4u64.saturating_mul(c.b))
}

/// [`to_quadratic`] that first compares the memory it needs ([`quadratic_memory`]) with
/// `limit` (by default [`memory_limit`]) and reserves every buffer of the 6-node mesh
/// fallibly, so a run short of memory gets a [`MemoryError`]
/// naming the estimate and the limit instead of an abort. The mesh is the same as
/// [`to_quadratic`]'s, bit for bit.
pub fn try_to_quadratic(
    mesh: &Mesh,
    geometry: &dyn Distance,
    curved: bool,
    limit: Option<(u64, String)>,
) -> Result<Mesh, MemoryError> {
    try_to_quadratic_on(mesh, geometry, curved, None, limit)
}

/// [`try_to_quadratic`] that also puts the inner edges' midpoints on their curves when
/// `curved` (`curves`, as [`to_quadratic_on`] does); `None` is [`try_to_quadratic`].
pub fn try_to_quadratic_on(
    mesh: &Mesh,
    geometry: &dyn Distance,
    curved: bool,
    curves: Option<&dyn InnerCurves>,
    limit: Option<(u64, String)>,
) -> Result<Mesh, MemoryError> {
    let what = format!(
        "the 6-node mesh of {} triangles ({} edges)",
        mesh.triangles.len(),
        mesh.edges.len()
    );
    let advice = "use fewer refinements or a larger h0, or order 1".to_owned();
    let needed = quadratic_memory(mesh);
    let limit = limit.or_else(memory_limit);
    if let Some((bytes, name)) = &limit
        && needed > *bytes
    {
        return Err(MemoryError {
            what,
            needed,
            limit: *bytes,
            limit_name: name.clone(),
            advice,
        });
    }
    quadratic(mesh, geometry, curved, curves).map_err(|bytes| MemoryError {
        what,
        needed,
        limit: limit.as_ref().map_or(bytes, |l| l.0),
        limit_name: format!(
            "what could be reserved (a reservation of {} failed)",
            mib(bytes)
        ),
        advice,
    })
}

/// [`to_quadratic`]'s work, every buffer of the result reserved fallibly; `Err` holds the
/// bytes of the reservation that failed.
fn quadratic(
    mesh: &Mesh,
    geometry: &dyn Distance,
    curved: bool,
    curves: Option<&dyn InnerCurves>,
) -> Result<Mesh, u64> {
    let mut base = linear(mesh, geometry, Parallelism::Rayon);
    if !matches_triangles(&base) {
        base = Cow::Owned(rebuilt(&base, geometry));
    }
    let n = base.points.len();
    let ne = base.edges.len();
    let nb = base.boundary_edge_ids.len();
    let b: &Mesh = &base;
    let mut points = try_copy(&b.points, ne)?;
    for &[a, c] in &b.edges {
        points.push((points[a as usize] + points[c as usize]) * 0.5);
    }
    if curved {
        let tol = PROJECT_REL_TOL * b.extent().max(f64::MIN_POSITIVE);
        project_midpoints(
            &mut points,
            &b.edges,
            &b.boundary_edge_ids,
            n,
            geometry,
            tol,
        );
        if let Some(c) = curves {
            for ie in &b.inner_edges {
                let [x, y] = ie.nodes;
                if let Ok(e) = b.edges.binary_search(&[x.min(y), x.max(y)])
                    && let Some(q) = c.project(ie.tag, points[n + e])
                    && q.is_finite()
                {
                    points[n + e] = q;
                }
            }
        }
    }
    let nu = n as u32;
    let mid_nodes = try_collect(b.triangle_edges.iter().map(|te| te.map(|e| nu + e)))?;
    let edge_midpoints = try_collect((0..ne as u32).map(|e| nu + e))?;
    let mut mids = try_collect(b.boundary_edge_ids.iter().map(|&e| nu + e))?;
    mids.sort_unstable();
    let mut boundary_nodes = try_copy(&b.boundary_nodes, nb)?;
    boundary_nodes.extend(mids);
    Ok(Mesh {
        points,
        triangles: try_copy(&b.triangles, 0)?,
        mid_nodes: Some(mid_nodes),
        edges: try_copy(&b.edges, 0)?,
        edge_midpoints: Some(edge_midpoints),
        triangle_edges: try_copy(&b.triangle_edges, 0)?,
        neighbours: try_copy(&b.neighbours, 0)?,
        boundary_edge_ids: try_copy(&b.boundary_edge_ids, 0)?,
        boundary_edges: try_copy(&b.boundary_edges, 0)?,
        boundary_tags: try_copy(&b.boundary_tags, 0)?,
        tag_names: b.tag_names.clone(),
        boundary_nodes,
        n_fixed: b.n_fixed,
        regions: try_copy(&b.regions, 0)?,
        region_names: b.region_names.clone(),
        inner_edges: try_copy(&b.inner_edges, 0)?,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::distance::from_fn;

    fn square() -> Mesh {
        let p = vec![
            DVec2::new(0.0, 0.0),
            DVec2::new(1.0, 0.0),
            DVec2::new(1.0, 1.0),
            DVec2::new(0.0, 1.0),
            DVec2::new(0.5, 0.5),
        ];
        let t = vec![[0, 1, 4], [1, 2, 4], [2, 3, 4], [3, 0, 4]];
        Mesh::from_triangles(p, t, 4)
    }

    fn square_d() -> impl Distance {
        from_fn(|p: DVec2| crate::geometry::drectangle(p, 0.0, 1.0, 0.0, 1.0))
    }

    #[test]
    fn try_to_quadratic_refuses_past_the_limit_and_otherwise_equals_to_quadratic() {
        let m = refine(&square(), &square_d(), 2, Parallelism::Sequential);
        for curved in [false, true] {
            let q = try_to_quadratic(&m, &square_d(), curved, None).unwrap();
            assert_eq!(q, to_quadratic(&m, &square_d(), curved));
            q.validate().unwrap();
        }
        // The estimate covers what the 6-node mesh holds.
        let q = to_quadratic(&m, &square_d(), false);
        let held = 16 * q.points.len()
            + 4 * q.boundary_nodes.len()
            + 12 * 4 * q.triangles.len()
            + 12 * q.edges.len()
            + 16 * q.boundary_edges.len();
        assert!(quadratic_memory(&m) as usize >= held, "{held}");
        let e = try_to_quadratic(&m, &square_d(), false, Some((1000, "a test limit".into())))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("6-node mesh of 64 triangles") && e.contains("a test limit"),
            "{e}"
        );
    }

    #[test]
    fn one_level_of_a_square() {
        let m = square();
        let r = refine(&m, &square_d(), 1, Parallelism::Sequential);
        r.validate().unwrap();
        assert_eq!(r.points.len(), m.points.len() + m.edges.len());
        assert_eq!(r.triangles.len(), 16);
        assert_eq!(r.edges.len(), 2 * m.edges.len() + 3 * m.triangles.len());
        assert_eq!(r.boundary_edges.len(), 8);
        // Child 0 of triangle [0, 1, 4] is [v1, m12, m31]: corner 0, midpoint of 0–1 at
        // (0.5, 0), midpoint of 4–0 at (0.25, 0.25).
        let c = r.triangles[0];
        assert_eq!(c[0], 0);
        assert_eq!(r.points[c[1] as usize], DVec2::new(0.5, 0.0));
        assert_eq!(r.points[c[2] as usize], DVec2::new(0.25, 0.25));
        // The centre child has the three midpoints.
        let c = r.triangles[3];
        assert_eq!(r.points[c[0] as usize], DVec2::new(0.5, 0.0));
        assert_eq!(r.points[c[1] as usize], DVec2::new(0.75, 0.25));
        assert_eq!(r.points[c[2] as usize], DVec2::new(0.25, 0.25));
        // Against a from-scratch rebuild of the same triangles.
        let fresh = Mesh::from_triangles(r.points.clone(), r.triangles.clone(), 4);
        assert_eq!(fresh.edges, r.edges);
        assert_eq!(fresh.neighbours, r.neighbours);
        assert_eq!(fresh.boundary_edges, r.boundary_edges);
        assert_eq!(fresh.boundary_nodes, r.boundary_nodes);
        assert_eq!(r.n_fixed, 4);
        assert_eq!(&r.points[..5], &m.points[..]);
    }

    #[test]
    fn inconsistent_topology_is_rebuilt() {
        let good = refine(&square(), &square_d(), 1, Parallelism::Sequential);
        let mut wrong_neighbours = square();
        wrong_neighbours.neighbours[0] = [2, 2, 2];
        let mut swapped_edges = square();
        swapped_edges.edges.swap(0, 1);
        let mut out_of_range = square();
        out_of_range.triangle_edges[1][0] = 99;
        for m in [wrong_neighbours, swapped_edges, out_of_range] {
            for par in [Parallelism::Sequential, Parallelism::Rayon] {
                let r = refine(&m, &square_d(), 1, par);
                r.validate().unwrap();
                assert_eq!(r, good);
                let q = to_quadratic(&m, &square_d(), false);
                q.validate().unwrap();
                assert_eq!(q, to_quadratic(&square(), &square_d(), false));
            }
        }
        let mut m = square();
        m.triangle_edges.pop();
        refine(&m, &square_d(), 2, Parallelism::Rayon)
            .validate()
            .unwrap();
        // A triangle naming a node that does not exist is dropped.
        let mut m = square();
        m.triangles.push([0, 1, 77]);
        let r = refine(&m, &square_d(), 1, Parallelism::Rayon);
        r.validate().unwrap();
        assert_eq!(r.triangles.len(), 16);
    }

    #[test]
    fn zero_levels_is_a_copy() {
        let m = square();
        assert_eq!(refine(&m, &square_d(), 0, Parallelism::Rayon), m);
    }

    #[test]
    fn quadratic_square() {
        let m = square();
        let q = to_quadratic(&m, &square_d(), false);
        q.validate().unwrap();
        assert_eq!(q.order(), 2);
        assert_eq!(q.points.len(), 5 + 8);
        assert_eq!(q.boundary_nodes.len(), 8);
        let mid = q.mid_nodes.as_ref().unwrap();
        for (t, tri) in q.triangles.iter().enumerate() {
            for k in 0..3 {
                let a = q.points[tri[k] as usize];
                let b = q.points[tri[(k + 1) % 3] as usize];
                assert_eq!(q.points[mid[t][k] as usize], (a + b) * 0.5);
            }
        }
        // Back to linear and refined: a 3-node mesh again.
        let r = refine(&q, &square_d(), 1, Parallelism::Rayon);
        assert_eq!(r.order(), 1);
        r.validate().unwrap();
        assert_eq!(r, refine(&m, &square_d(), 1, Parallelism::Rayon));
    }

    /// The estimate level by level, as it was computed before the closed form: `u64`
    /// saturating arithmetic, the largest level's parent + child + work lists.
    fn refine_memory_stepped(n: u64, e: u64, t: u64, b: u64, levels: usize) -> u64 {
        let mut c = Counts { n, e, t, b };
        let mut peak = 0u64;
        for _ in 0..levels {
            let child = c.child();
            let work = 12u64
                .saturating_mul(c.e)
                .saturating_add(4u64.saturating_mul(c.n));
            peak = peak.max(c.bytes().saturating_add(child.bytes()).saturating_add(work));
            c = child;
        }
        peak
    }

    #[test]
    fn refine_memory_closed_form_is_the_level_by_level_estimate() {
        use rand_core::{Rng, SeedableRng};
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(20);
        let mut cases: Vec<[u64; 4]> = vec![
            [0, 0, 0, 0],
            [3, 3, 1, 3],
            [5, 0, 0, 0],
            [0, 7, 0, 0],
            [0, 0, 9, 0],
            [u64::MAX, 1, 1, 1],
            [1, 1, u64::MAX / 36, 1],
            [u64::MAX; 4],
        ];
        for _ in 0..200 {
            let mut c = || {
                let shift = (rng.next_u64() % 64) as u32;
                rng.next_u64() >> shift
            };
            cases.push([c(), c(), c(), c()]);
        }
        for [n, e, t, b] in cases {
            for levels in (0..80).chain([127, 128, 129, 1000, 65_536]) {
                assert_eq!(
                    refine_memory_of_counts(n, e, t, b, levels),
                    refine_memory_stepped(n, e, t, b, levels),
                    "counts {n} {e} {t} {b}, {levels} levels"
                );
            }
        }
        // A real mesh's counts, against the counts of the refined mesh itself.
        let m = square();
        let unit = from_fn(|p| crate::distance::drectangle(p, 0.0, 1.0, 0.0, 1.0));
        let r3 = refine(&m, &unit, 3, Parallelism::Sequential);
        let c = |m: &Mesh| {
            [
                m.corner_count(),
                m.edges.len(),
                m.triangles.len(),
                m.boundary_edges.len(),
            ]
            .map(|x| x as u64)
        };
        let [n, e, t, b] = c(&m);
        let a = Wide::of(n, e, t, b).after(3);
        assert_eq!([a.n, a.e, a.t, a.b].map(|x| x.to_u64()), c(&r3));
        // Constant time: four billion levels are refused at once (saturated).
        assert_eq!(refine_memory(&m, 4_294_967_295), u64::MAX);
    }
}
