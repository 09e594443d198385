//! The quality polish of [`Schedule::Multilevel`](super::Schedule::Multilevel), after the
//! smoothing converged with every `q >= q_min`: sweeps over the free nodes, in index order
//! (Gauss–Seidel, so the result does not depend on threads), each node moved towards the mean
//! of the ideal positions its star offers (for each triangle of the star, the apex of the
//! equilateral triangle on the opposite side: scale-free, so graded meshes need no size
//! evaluation; a boundary node's move projected back onto the boundary, so it slides along
//! it), the move kept only if every triangle of the star stays positive with `q >= q_min` and
//! either the star's mean quality rises with its worst kept above `min(worst before,`
//! [`WORST_KEPT`]`)`, or its worst (below 0.9) rises.
//!
//! - The move tried first is over-relaxed (1.8 times the way to the mean of the apexes),
//!   then ever shorter ones ([`OMEGAS`]); the first that the rule above keeps is made.
//! - After the first sweep and every [`FLIP_EVERY`] after it, the [`flips`](super::flips)
//!   pass: valence flips (a boundary node with two right-angled triangles is the usual worst
//!   triangle of a small uniform mesh) and quality flips, in place of Lawson's Delaunay flips. No flip leaves a triangle below the
//!   worst before the polish, so the polish never lowers the worst quality.
//! - An active set that shrinks: a sweep visits only the nodes whose star changed in the
//!   sweep before by a move that counted (at least [`WAKE`] of the node's length scale and,
//!   in a good star, a gain of at least [`WAKE_GAIN`] per triangle), or by a flip.
//! - The interior nodes first, in index order; then the boundary nodes in rounds of nodes
//!   with disjoint stars, each round's trial positions projected and checked in batched
//!   queries (a Python `fd` is called a few times a round, not per node and iteration).
//! - The stopping rule: at least [`MIN_SWEEPS`], at most `polish_sweeps`; in between it goes
//!   on while a poor star's worst triangle still rises or a sweep still gains
//!   [`STOP_FRACTION`] of the first sweep's mean quality gain.
//! - The reported move (`tolp`) is on Step 4's scale: the move against `h0` times the node's
//!   desired edge length relative to the finest, so the convergence plot goes on smoothly.
//!
//! If the polished mesh fails the quality check after all, the converged mesh before the
//! polish is kept.

use glam::DVec2;

use super::flips::{FlipMesh, Mobility, flip_pass, ideal_boundary_triangles};
use super::nodes::Role;
use super::{Mesher, State, StepEvent};
use crate::distance::Distance;
use crate::quality::{signed_area, triangle_quality};

/// What the polish keeps between sweeps, and to undo itself.
#[derive(Clone, Debug)]
pub(super) struct Polish {
    /// Sweeps done.
    pub done: usize,
    /// Positions and triangles of the converged mesh before the polish.
    saved_p: Vec<DVec2>,
    saved_t: Vec<[u32; 3]>,
    saved_nbr: Vec<[u32; 3]>,
    /// The ideal number of triangles at each node (6 inside; at a boundary node, from the
    /// domain's angle there).
    ideal: Vec<i32>,
    /// The weight of each node's valence deviation: a boundary node's counts more (its
    /// defect makes right angles, an interior one only a 5–7 pair).
    weight: Vec<u8>,
    /// Each node's length scale for the reported move: Step 4's (`h0` times its desired edge
    /// length relative to the finest), so the convergence plot goes on smoothly.
    scale: Vec<f64>,
    /// The nodes the next sweep visits: those whose star changed in the last sweep.
    active: Vec<bool>,
    /// The worst quality before the polish: no flip makes a triangle below it.
    q_start: f64,
    /// The first sweep's mean quality gain per triangle (for the stopping rule).
    first_gain: f64,
    /// First aid: the polish began with triangles below q_min (a move may then raise a
    /// star's worst without reaching q_min); if some are still below at the end, the
    /// polished mesh (never worse) goes to Step 5's repair with Step 4's last move.
    first_aid: bool,
    saved_tolp: f64,
    /// Each boundary node's neighbours along the boundary (`u32::MAX`: none).
    prev: Vec<u32>,
    next: Vec<u32>,
    /// Node-to-triangle incidence (CSR) of the current triangles, kept between sweeps;
    /// emptied when flips change the triangles.
    inc_start: Vec<u32>,
    inc_tri: Vec<u32>,
}

impl Polish {
    /// Whether the boundary turns by more than 20° at boundary node `i`: such a node stays
    /// where it is in the sweeps and the flips' relaxation, which would otherwise slide a
    /// corner node that is no fixed point (the hook's, where its bottom line meets the
    /// arc) round the corner, a little each sweep, and cut the corner off.
    fn turns(&self, p: &[DVec2], i: usize) -> bool {
        let (a, b) = (self.prev[i], self.next[i]);
        if a == u32::MAX || b == u32::MAX {
            return true;
        }
        let (u, w) = (p[b as usize] - p[i], p[a as usize] - p[i]);
        u.dot(w) > -COS_20 * u.length() * w.length()
    }

    pub fn new(m: &Mesher, first_aid: bool) -> Self {
        let n = m.nodes.len();
        let p = &m.nodes.p;
        let mut ideal = vec![6; n];
        let mut weight = vec![1u8; n];
        // The boundary edges a -> b (domain on the left): each node's neighbours on them.
        let mut prev = vec![u32::MAX; n];
        let mut next = vec![u32::MAX; n];
        for (t, nb) in m.topo.t.iter().zip(&m.topo.nbr) {
            for k in 0..3 {
                if nb[k] == u32::MAX {
                    let (a, b) = (t[k], t[(k + 1) % 3]);
                    next[a as usize] = b;
                    prev[b as usize] = a;
                }
            }
        }
        for i in 0..n {
            if prev[i] != u32::MAX && next[i] != u32::MAX {
                let (a, x, b) = (p[prev[i] as usize], p[i], p[next[i] as usize]);
                ideal[i] = ideal_boundary_triangles(a, x, b);
                weight[i] = BOUNDARY_WEIGHT;
                // Where the boundary turns by 20°–30° at a smooth node (edges long against
                // the curve's radius) the curve sets the triangles' shapes: no flips there.
                let (u, w) = (b - x, a - x);
                let c = u.dot(w) / (u.length() * w.length());
                if i >= m.nodes.n_fixed && c > -COS_20 && c < -COS_30 {
                    weight[i] = 0;
                }
            }
        }
        let h0 = m.scene.h0;
        let mut scale = vec![h0; n];
        let bh = &m.bar.h;
        if bh.len() == m.topo.bars.len() && m.topo.inc_start.len() == n + 1 {
            let h_min = bh.iter().copied().fold(f64::INFINITY, f64::min);
            if h_min > 0.0 && h_min.is_finite() {
                for (i, s) in scale.iter_mut().enumerate() {
                    let range = m.topo.inc_start[i] as usize..m.topo.inc_start[i + 1] as usize;
                    let h = m.topo.inc[range]
                        .iter()
                        .map(|&(k, _)| bh[k as usize])
                        .fold(h_min, f64::max);
                    *s = h0 * h / h_min;
                }
            }
        }
        let q_start = m.worst_quality();
        Self {
            done: 0,
            saved_p: m.nodes.p.clone(),
            saved_t: m.topo.t.clone(),
            saved_nbr: m.topo.nbr.clone(),
            ideal,
            weight,
            scale,
            active: vec![true; n],
            q_start,
            first_gain: 0.0,
            first_aid,
            saved_tolp: m.last_tolp,
            prev,
            next,
            inc_start: Vec::new(),
            inc_tri: Vec::new(),
        }
    }
}

/// Whether a boundary node may slide from `x` to `y` (on the boundary) between its boundary
/// neighbours `a` (the edge `a → x`) and `b` (`x → b`): the boundary's normal (`∇d`, forward
/// differences of step `h`) turns by less than 60° from `x` to `y` (a slide across a feature
/// thinner than the edges lands on its far side, the normal reversed), and the new boundary
/// edges `a → y`, `y → b` lie on the boundary (their midpoints within [`SLIDE_OFF`] of their
/// length, by `|d|/|∇d|`). Otherwise the triangles at `y` would cover the feature.
pub(super) fn slide_keeps_boundary(
    g: &dyn Distance,
    x: DVec2,
    y: DVec2,
    a: DVec2,
    b: DVec2,
    h: f64,
) -> bool {
    let mut ok = [false];
    slides_keep_boundary(g, x, &[y], a, b, h, &mut ok);
    ok[0]
}

/// [`slide_keeps_boundary`] for every slide of `ys`, into `ok`, in one batched query.
fn slides_keep_boundary(
    g: &dyn Distance,
    x: DVec2,
    ys: &[DVec2],
    a: DVec2,
    b: DVec2,
    h: f64,
    ok: &mut [bool],
) {
    let mut pts = Vec::with_capacity(1 + 3 * ys.len());
    pts.push(x);
    for &y in ys {
        pts.extend([y, (a + y) * 0.5, (y + b) * 0.5]);
    }
    let mut dg = Vec::with_capacity(pts.len());
    g.distance_gradient_many(&pts, h, &mut dg);
    let gx = dg[0].1;
    for (k, (&y, ok)) in ys.iter().zip(ok.iter_mut()).enumerate() {
        let gy = dg[1 + 3 * k].1;
        *ok = gx.dot(gy) > 0.5 * gx.length() * gy.length()
            && [(dg[2 + 3 * k], a), (dg[3 + 3 * k], b)]
                .iter()
                .all(|&((d, gm), e)| d.abs() <= SLIDE_OFF * (e - y).length() * gm.length());
    }
}

/// How far (`|d|/|∇d|`) a slid boundary node's new boundary edges' midpoints may lie from the
/// boundary, against their length ([`slide_keeps_boundary`]): a sliding node's boundary turns
/// by under 20°, so its chords' sagittas stay under 0.09 of their length.
const SLIDE_OFF: f64 = 0.15;

/// cos 20° and cos 30°.
const COS_20: f64 = 0.939_692_620_785_908_4;
const COS_30: f64 = 0.866_025_403_784_438_6;
/// The weight of a boundary node's valence deviation against an interior node's 1.
const BOUNDARY_WEIGHT: u8 = 3;
/// No valence flip leaves a triangle below this (nor below q_min or the worst quality before
/// the polish); the sweeps after it lift what it leaves between this and 0.8.
const VALENCE_FLOOR: f64 = 0.55;
/// The polish goes on at least this many sweeps.
const MIN_SWEEPS: usize = 4;
/// Then it stops once a sweep's mean quality gain falls below this fraction of the first
/// sweep's (and no poor star's worst triangle rose).
const STOP_FRACTION: f64 = 0.015;
/// The fractions of the way to the mean of the apexes a node's move tries, first to last:
/// over-relaxed first, as the strain the walls leave spreads over many rows; shorter after.
const OMEGAS: [f64; 6] = [1.8, 1.2, 0.6, 0.3, 0.15, 0.07];
/// A move that raises its star's mean quality may lower its worst triangle down to this (or
/// to the worst before): just below a right triangle's q (0.828), the best strip along a wall.
const WORST_KEPT: f64 = 0.82;
/// The flip pass runs after the first sweep and then after every this many.
const FLIP_EVERY: usize = 5;
/// A move this small against the node's length scale does not wake its star for the next
/// sweep (nor does one that gains less than [`WAKE_GAIN`]).
const WAKE: f64 = 0.03;
/// A move that raises its star's mean quality by less than this (a good star: its worst at
/// least 0.9) does not wake its star for the next sweep.
const WAKE_GAIN: f64 = 5e-5;

/// The quality `q = (b+c-a)(c+a-b)(a+b-c) / (abc)` of a triangle from its side lengths.
#[inline]
fn q_of_sides(a: f64, b: f64, c: f64) -> f64 {
    let abc = a * b * c;
    if abc <= 0.0 {
        return 0.0;
    }
    ((b + c - a) * (c + a - b) * (a + b - c) / abc).max(0.0)
}

/// One node's star during a sweep: its neighbours (each once) and, per triangle, the local
/// indices of its other two corners (counter-clockwise) and the length of the opposite side.
#[derive(Default)]
struct Star {
    nb: Vec<u32>,
    pos: Vec<DVec2>,
    spoke: Vec<f64>,
    tri: Vec<(usize, usize, f64)>,
}

impl Star {
    fn local(&mut self, v: u32, p: DVec2) -> usize {
        if let Some(k) = self.nb.iter().position(|&u| u == v) {
            return k;
        }
        self.nb.push(v);
        self.pos.push(p);
        self.nb.len() - 1
    }
    /// The worst and the summed quality of the star with its centre at `y`, or `None` if a
    /// triangle is not positive.
    fn quality_at(&mut self, y: DVec2) -> Option<(f64, f64)> {
        for &(b, c, _) in &self.tri {
            if signed_area(y, self.pos[b], self.pos[c]) <= 0.0 {
                return None;
            }
        }
        self.spoke.clear();
        self.spoke
            .extend(self.pos.iter().map(|&q| (q - y).length()));
        let (mut worst, mut sum) = (f64::INFINITY, 0.0);
        for &(b, c, opp) in &self.tri {
            let q = q_of_sides(opp, self.spoke[c], self.spoke[b]);
            worst = worst.min(q);
            sum += q;
        }
        Some((worst, sum))
    }
    /// [`Star::quality_at`] for a trial move, `None` also as soon as a triangle's quality
    /// `q` makes `reject(q)` true (a move the polish's rule refuses whatever the others:
    /// the same decisions, fewer square roots).
    fn quality_at_unless(&mut self, y: DVec2, reject: impl Fn(f64) -> bool) -> Option<(f64, f64)> {
        for &(b, c, _) in &self.tri {
            if signed_area(y, self.pos[b], self.pos[c]) <= 0.0 {
                return None;
            }
        }
        let (mut worst, mut sum) = (f64::INFINITY, 0.0);
        for &(b, c, opp) in &self.tri {
            let q = q_of_sides(opp, (self.pos[c] - y).length(), (self.pos[b] - y).length());
            if reject(q) {
                return None;
            }
            worst = worst.min(q);
            sum += q;
        }
        Some((worst, sum))
    }
}

/// The most candidate positions a node's move tries.
const TRIES: usize = OMEGAS.len() + 2;

/// Fills `star` with node `i`'s star (its triangles `tris`) at the positions `p`; returns the
/// mean of the equilateral apexes over the opposite sides, or `None` for an empty star.
fn build_star(
    star: &mut Star,
    t: &[[u32; 3]],
    p: &[DVec2],
    tris: &[u32],
    i: usize,
) -> Option<DVec2> {
    star.nb.clear();
    star.pos.clear();
    star.tri.clear();
    let (mut wsum, mut csum) = (0.0, DVec2::ZERO);
    for &k in tris {
        let t = t[k as usize];
        let j = t.iter().position(|&v| v as usize == i).unwrap_or(0);
        let (vb, vc) = (t[(j + 1) % 3], t[(j + 2) % 3]);
        let (b, c) = (p[vb as usize], p[vc as usize]);
        let (lb, lc) = (star.local(vb, b), star.local(vc, c));
        let e = c - b;
        star.tri.push((lb, lc, e.length()));
        // The apex of the equilateral triangle on the opposite side.
        csum += (b + c) * 0.5 + DVec2::new(-e.y, e.x) * (0.75f64).sqrt();
        wsum += 1.0;
    }
    (!star.tri.is_empty()).then(|| csum / wsum)
}

/// A node's trial moves from `x` (its star in `star`, the mean of the apexes `target`): the
/// mean over-relaxed ([`OMEGAS`]) and then ever shorter, then (for a poor star) half and a
/// quarter of the way to its worst triangle's own apex. Returns the star's worst and summed
/// quality at `x`, the positions and how many there are; `None` where the star at `x` is not
/// positive.
fn trial_moves(
    star: &mut Star,
    x: DVec2,
    target: DVec2,
) -> Option<(f64, f64, [DVec2; TRIES], usize)> {
    let (old_min, old_sum) = star.quality_at(x)?;
    let mut candidates = [(target, 1.0); TRIES];
    for (c, &omega) in candidates.iter_mut().zip(&OMEGAS) {
        c.1 = omega;
    }
    let tries = if old_min < 0.9 {
        let (mut worst, mut apex) = (f64::INFINITY, x);
        for &(b, c, opp) in &star.tri {
            let q = q_of_sides(opp, star.spoke[c], star.spoke[b]);
            if q < worst {
                let (pb, pc) = (star.pos[b], star.pos[c]);
                let e = pc - pb;
                worst = q;
                apex = (pb + pc) * 0.5 + DVec2::new(-e.y, e.x) * (0.75f64).sqrt();
            }
        }
        candidates[OMEGAS.len()] = (apex, 0.5);
        candidates[OMEGAS.len() + 1] = (apex, 0.25);
        TRIES
    } else {
        OMEGAS.len()
    };
    let mut ys = [x; TRIES];
    for (y, &(goal, omega)) in ys.iter_mut().zip(&candidates[..tries]) {
        *y = x + (goal - x) * omega;
    }
    Some((old_min, old_sum, ys, tries))
}

/// What a sweep adds up.
#[derive(Default)]
struct Tally {
    moved: usize,
    largest: f64,
    gain: f64,
    /// Poor stars whose worst triangle rose.
    poor: usize,
}

/// The polish's rule for one node (see the module's text): the first of the trial positions
/// `ys` (those with `slides` true) that the star keeps, made, its neighbours woken; `star`
/// holds the node's star, `old` its worst and summed quality at `x`.
#[allow(clippy::too_many_arguments)]
fn move_node(
    p: &mut [DVec2],
    i: usize,
    star: &mut Star,
    ys: &[DVec2],
    slides: &[bool],
    old: (f64, f64),
    q_lift: f64,
    scale: f64,
    next_active: &mut [bool],
    tally: &mut Tally,
) {
    let (old_min, old_sum) = old;
    let x = p[i];
    let floor = old_min.min(WORST_KEPT).max(q_lift);
    for (&y, &slide) in ys.iter().zip(slides) {
        if !slide {
            continue;
        }
        // A triangle below the floor refuses the move unless it may still raise a poor
        // star's worst (above the worst before and q_lift).
        let reject = |q: f64| q < floor && (old_min >= 0.9 || q < q_lift || q <= old_min);
        let Some((new_min, new_sum)) = star.quality_at_unless(y, reject) else {
            continue;
        };
        // A better star on average, or a better worst triangle where it is poor.
        let better_mean = new_min >= floor && new_sum > old_sum;
        let better_worst = old_min < 0.9 && new_min > old_min && new_min >= q_lift;
        if better_mean || better_worst {
            if old_min < 0.8 && new_min > old_min + 1e-3 {
                tally.poor += 1;
            }
            p[i] = y;
            tally.moved += 1;
            tally.gain += new_sum - old_sum;
            let rel = (y - x).length() / scale;
            tally.largest = tally.largest.max(rel);
            // A move wakes its star for the next sweep only if it went far enough and
            // gained enough (or lifted a poor star): the strain waves that only shave
            // quality's last digits die out, so the active set shrinks.
            let per_tri = (new_sum - old_sum) / star.tri.len() as f64;
            if rel >= WAKE && (per_tri >= WAKE_GAIN || old_min < 0.9) {
                next_active[i] = true;
                for &v in &star.nb {
                    next_active[v as usize] = true;
                }
            }
            return;
        }
    }
}

/// [`slides_keep_boundary`] for several nodes at once, in one batched query: node `k` slides
/// from `xs[k].0` between its boundary neighbours `xs[k].1`, `xs[k].2` to the positions
/// `ys[at[k]..at[k + 1]]`; `ok` gets one answer per position.
fn slides_keep_boundary_many(
    g: &dyn Distance,
    xs: &[(DVec2, DVec2, DVec2)],
    ys: &[DVec2],
    at: &[usize],
    h: f64,
    ok: &mut Vec<bool>,
) {
    let mut pts = Vec::with_capacity(xs.len() + 3 * ys.len());
    for (k, &(x, a, b)) in xs.iter().enumerate() {
        pts.push(x);
        for &y in &ys[at[k]..at[k + 1]] {
            pts.extend([y, (a + y) * 0.5, (y + b) * 0.5]);
        }
    }
    let mut dg = Vec::with_capacity(pts.len());
    g.distance_gradient_many(&pts, h, &mut dg);
    ok.clear();
    let mut q = 0;
    for (k, &(_, a, b)) in xs.iter().enumerate() {
        let gx = dg[q].1;
        q += 1;
        for &y in &ys[at[k]..at[k + 1]] {
            let gy = dg[q].1;
            ok.push(
                gx.dot(gy) > 0.5 * gx.length() * gy.length()
                    && [(dg[q + 1], a), (dg[q + 2], b)]
                        .iter()
                        .all(|&((d, gm), e)| d.abs() <= SLIDE_OFF * (e - y).length() * gm.length()),
            );
            q += 3;
        }
    }
}

impl Mesher {
    /// One polish sweep; after the last, the final check (and the undo if it fails).
    ///
    /// The active interior nodes first, in index order (Gauss–Seidel); then the active
    /// boundary nodes that may slide, in rounds: each round takes, in index order, the
    /// pending nodes none of whose stars holds another of the round (so no move of the round
    /// changes another's star), projects all their trial positions onto the boundary and
    /// checks their slides in batched queries (a callable `fd` is called a few times a round,
    /// not per node), then moves them in order. Sequential: the same bits on any thread count.
    pub(super) fn polish_step(&mut self) -> StepEvent {
        let q_floor = self.scene.params.q_min;
        let n = self.nodes.len();
        let nt = self.topo.t.len();
        let mut polish = self.polish.take().expect("polishing");
        // Node-to-triangle incidence (CSR), kept while no flip changes the triangles.
        if polish.inc_start.len() != n + 1 {
            let start = &mut polish.inc_start;
            start.clear();
            start.resize(n + 1, 0);
            for t in &self.topo.t {
                for &v in t {
                    start[v as usize + 1] += 1;
                }
            }
            for i in 0..n {
                start[i + 1] += start[i];
            }
            let mut fill = start.clone();
            polish.inc_tri.clear();
            polish.inc_tri.resize(3 * nt, 0);
            for (k, t) in self.topo.t.iter().enumerate() {
                for &v in t {
                    polish.inc_tri[fill[v as usize] as usize] = k as u32;
                    fill[v as usize] += 1;
                }
            }
        }
        // Under first aid a poor star's worst may rise without reaching q_min.
        let q_lift = if polish.first_aid {
            q_floor.min(polish.q_start)
        } else {
            q_floor
        };
        let mut next_active = vec![false; n];
        let mut tally = Tally::default();
        let mut star = Star::default();
        let tol = 1000.0 * self.deps;
        let all = [true; TRIES];
        let mut pending: Vec<u32> = Vec::new();
        {
            let (start, star_of) = (&polish.inc_start, &polish.inc_tri);
            for i in self.nodes.n_fixed..n {
                if !polish.active[i] {
                    continue;
                }
                match self.nodes.role[i] {
                    Role::Interior => {}
                    Role::Boundary if polish.turns(&self.nodes.p, i) => continue,
                    Role::Boundary => {
                        pending.push(i as u32);
                        continue;
                    }
                    Role::Unused => continue,
                }
                let tris = &star_of[start[i] as usize..start[i + 1] as usize];
                let p = &mut self.nodes.p;
                let Some(target) = build_star(&mut star, &self.topo.t, p, tris, i) else {
                    continue;
                };
                let Some((old_min, old_sum, ys, tries)) = trial_moves(&mut star, p[i], target)
                else {
                    continue;
                };
                let old = (old_min, old_sum);
                let scale = polish.scale[i];
                move_node(
                    p,
                    i,
                    &mut star,
                    &ys[..tries],
                    &all,
                    old,
                    q_lift,
                    scale,
                    &mut next_active,
                    &mut tally,
                );
            }
            // The boundary nodes, in rounds of nodes with disjoint stars.
            let g = &*self.scene.geometry;
            let mut blocked = vec![u32::MAX; n];
            let mut round_no = 0u32;
            let (mut round, mut rest) = (Vec::new(), Vec::new());
            let (mut xs, mut ys_all, mut at, mut olds, mut ok) =
                (Vec::new(), Vec::new(), vec![0usize], Vec::new(), Vec::new());
            while !pending.is_empty() {
                round.clear();
                rest.clear();
                for &i in &pending {
                    let i = i as usize;
                    if blocked[i] == round_no {
                        rest.push(i as u32);
                        continue;
                    }
                    round.push(i);
                    for &k in &star_of[start[i] as usize..start[i + 1] as usize] {
                        for &v in &self.topo.t[k as usize] {
                            blocked[v as usize] = round_no;
                        }
                    }
                }
                xs.clear();
                ys_all.clear();
                at.truncate(1);
                olds.clear();
                let p = &self.nodes.p;
                round.retain(|&i| {
                    let tris = &star_of[start[i] as usize..start[i + 1] as usize];
                    let Some(target) = build_star(&mut star, &self.topo.t, p, tris, i) else {
                        return false;
                    };
                    let Some((old_min, old_sum, ys, tries)) = trial_moves(&mut star, p[i], target)
                    else {
                        return false;
                    };
                    let (a, b) = (polish.prev[i] as usize, polish.next[i] as usize);
                    xs.push((p[i], p[a], p[b]));
                    ys_all.extend_from_slice(&ys[..tries]);
                    at.push(ys_all.len());
                    olds.push((old_min, old_sum));
                    true
                });
                // Slide along the boundary: the moves projected back onto it, and kept only
                // on the same side of a thin feature; every candidate of the round in one batch.
                crate::projection::newton_many(g, &mut ys_all, self.deps, tol, 10);
                slides_keep_boundary_many(g, &xs, &ys_all, &at, self.deps, &mut ok);
                for (k, &i) in round.iter().enumerate() {
                    let p = &mut self.nodes.p;
                    let tris = &star_of[start[i] as usize..start[i + 1] as usize];
                    if build_star(&mut star, &self.topo.t, p, tris, i).is_none() {
                        continue;
                    }
                    let (ys, slides) = (&ys_all[at[k]..at[k + 1]], &ok[at[k]..at[k + 1]]);
                    let scale = polish.scale[i];
                    move_node(
                        p,
                        i,
                        &mut star,
                        ys,
                        slides,
                        olds[k],
                        q_lift,
                        scale,
                        &mut next_active,
                        &mut tally,
                    );
                }
                std::mem::swap(&mut pending, &mut rest);
                round_no += 1;
            }
        }
        let Tally {
            moved,
            largest,
            mut gain,
            poor,
        } = tally;
        // Valence and quality flips after the first sweep and every FLIP_EVERY sweeps after
        // it (the over-relaxed sweeps leave a few more to make).
        let flips = if polish.done.is_multiple_of(FLIP_EVERY) {
            self.polish_flips(&polish, tol, &mut next_active, &mut gain)
        } else {
            0
        };
        if flips > 0 {
            // The triangles changed: the incidence is rebuilt at the next sweep.
            polish.inc_start.clear();
        }
        self.stats.flips += flips;
        polish.done += 1;
        polish.active = next_active;
        self.stats.polish_sweeps += 1;
        self.stats.polish_moves += moved;
        self.last_tolp = largest;
        let mean_gain = gain / nt.max(1) as f64;
        if polish.done == 1 {
            polish.first_gain = mean_gain;
        }
        // The stopping rule: at least MIN_SWEEPS, at most `polish_sweeps`; in between, on
        // while a poor star's worst triangle still rises or the mean quality still gains
        // STOP_FRACTION of what the first sweep gained.
        let more = polish.done < self.scene.params.polish_sweeps
            && (moved > 0 || flips > 0)
            && (polish.done < MIN_SWEEPS
                || poor > 0
                || mean_gain >= STOP_FRACTION * polish.first_gain);
        if more {
            // The bars and the incidence follow the flips only after the last sweep (the
            // sweeps use the triangles alone); the sanity check sees them stale meanwhile.
            self.topo.inc_start.clear();
            self.topo.inc.clear();
            self.topo.bars.clear();
            self.polish = Some(polish);
            return StepEvent::Moved {
                tolp: largest,
                retriangulated: false,
            };
        }
        // The final check: every triangle positive with q >= q_min, or the mesh before.
        let p = &self.nodes.p;
        let good = self.topo.t.iter().all(|t| {
            let (a, b, c) = (p[t[0] as usize], p[t[1] as usize], p[t[2] as usize]);
            let q = triangle_quality(a, b, c);
            signed_area(a, b, c) > 0.0 && (q >= q_floor || self.accepted_at_corner(*t, q))
        });
        // A polish that joined two sides of a thin feature is undone whatever its quality.
        let crossed = self.edges_off_domain();
        if !good && !crossed && polish.first_aid {
            self.nodes.p_tri.clone_from(&self.nodes.p);
            self.topo.bars_from_adjacency(n);
            let worst = self.worst_quality();
            if self.best.as_ref().is_none_or(|b| worst > b.0) {
                self.best = Some(Box::new((worst, self.nodes.clone(), self.topo.clone())));
            }
            self.polished = false;
            self.skip_first_aid = true;
            self.last_tolp = polish.saved_tolp;
            return self.quality_check();
        }
        if !good || crossed {
            self.nodes.p = polish.saved_p;
            self.topo.t = polish.saved_t;
            self.topo.nbr = polish.saved_nbr;
            self.stats.polish_undone = true;
        }
        self.nodes.p_tri.clone_from(&self.nodes.p);
        self.topo.bars_from_adjacency(n);
        self.state = State::Converged;
        StepEvent::Converged
    }

    /// The flip pass of the polish ([`flip_pass`]): valence flips with their relaxation
    /// (no triangle below `max(VALENCE_FLOOR, q_min, the worst before the polish)`) and
    /// quality flips. Returns the number of flips.
    fn polish_flips(
        &mut self,
        polish: &Polish,
        tol: f64,
        touched: &mut [bool],
        gain: &mut f64,
    ) -> usize {
        let n = self.nodes.len();
        let mut count = vec![0i32; n];
        let mut at = vec![u32::MAX; n];
        for (k, t) in self.topo.t.iter().enumerate() {
            for &v in t {
                count[v as usize] += 1;
                at[v as usize] = k as u32;
            }
        }
        let n_fixed = self.nodes.n_fixed;
        let p = &self.nodes.p;
        let turns = |i: usize| polish.turns(p, i);
        let mobility: Vec<Mobility> = (0..n)
            .map(|i| match self.nodes.role[i] {
                _ if i < n_fixed || at[i] == u32::MAX => Mobility::Fixed,
                Role::Boundary if turns(i) => Mobility::Fixed,
                Role::Boundary => Mobility::Boundary,
                _ => Mobility::Interior,
            })
            .collect();
        let geometry = self.scene.geometry.clone();
        let deps = self.deps;
        let slide = move |x: DVec2, y: DVec2, a: DVec2, b: DVec2| {
            let y = crate::projection::newton(&*geometry, y, deps, tol, 10);
            slide_keeps_boundary(&*geometry, x, y, a, b, deps).then_some(y)
        };
        let floor = VALENCE_FLOOR
            .max(self.scene.params.q_min)
            .max(polish.q_start);
        // Regions: no polish flip touches a chain node (its chain edges stay).
        let chain_weight;
        let weight = match self.scene.regions.as_deref() {
            Some(r) => {
                let mut w = polish.weight.clone();
                w[..r.node_count().min(n)].fill(0);
                chain_weight = w;
                &chain_weight
            }
            None => &polish.weight,
        };
        let mut fm = FlipMesh {
            t: &mut self.topo.t,
            nbr: &mut self.topo.nbr,
            p: &mut self.nodes.p,
            count: &mut count,
            ideal: &polish.ideal,
            weight,
            mobility: &mobility,
            prev: &polish.prev,
            next: &polish.next,
            at: &mut at,
        };
        let o = flip_pass(&mut fm, floor, &slide, touched);
        *gain += o.gain;
        o.flips
    }
}
