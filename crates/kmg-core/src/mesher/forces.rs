//! Step 2: bar lengths and desired lengths, the bar force kernel (per-edge forces gathered
//! per node through the CSR incidence, optionally on rayon threads with identical bits), the
//! move of the free nodes, and the splitting of long edges.

use glam::DVec2;

use super::nodes::Role;
use super::topology::Sign;
use super::{ForceLaw, Mesher, Retri, StepEvent};

/// Per-bar (and per-node) scratch of the force step, kept between steps and levels.
#[derive(Clone, Debug, Default)]
pub(crate) struct BarData {
    /// The bar's length.
    pub len: Vec<f64>,
    /// The size function at its midpoint.
    pub h: Vec<f64>,
    /// The bar force on its first node.
    pub force: Vec<DVec2>,
    /// Each node's largest `h` over its bars (from the force gather; for the relative stop).
    pub node_h: Vec<f64>,
    /// The smallest `h` over all bars.
    pub h_min: f64,
}

/// Bars (and nodes) a task of the parallel kernels takes; the partial sums are per chunk of
/// this size and added in chunk order, so the thread count never changes a bit.
pub(super) const CHUNK: usize = 2048;

impl Mesher {
    /// Fills the bar scratch buffers and returns the scale of the desired lengths,
    /// `Fscale · sqrt(Σ L² / Σ h²)`, the sums taken per fixed-size chunk and then over chunks
    /// in order, so the parallel and sequential paths agree bit for bit.
    pub(super) fn measure_bars(&mut self) -> f64 {
        let nb = self.topo.bars.len();
        self.bar.len.resize(nb, 0.0);
        self.bar.h.resize(nb, 0.0);
        let p = &self.nodes.p;
        let size = &self.size;
        let bars = &self.topo.bars;
        type Chunk<'a> = ((&'a [[u32; 2]], &'a mut [f64]), &'a mut [f64]);
        // Typed size expressions (and callables of the bindings) are evaluated a chunk of
        // midpoints at a time: the same bits as point by point, a fraction of the cost.
        let batched = matches!(size, super::start::Size::Custom(..));
        let uniform = matches!(size, super::start::Size::Uniform);
        let work = |((bars, len), hh): Chunk<'_>| {
            let (mut l2, mut h2, mut h_min) = (0.0, 0.0, f64::INFINITY);
            let mut sizes = Vec::new();
            if batched {
                let mids: Vec<DVec2> = bars
                    .iter()
                    .map(|b| (p[b[0] as usize] + p[b[1] as usize]) * 0.5)
                    .collect();
                size.at_many(&mids, &mut sizes);
            }
            for i in 0..bars.len() {
                let (pa, pb) = (p[bars[i][0] as usize], p[bars[i][1] as usize]);
                let l = (pa - pb).length();
                let h = if batched {
                    sizes[i]
                } else if uniform {
                    1.0
                } else {
                    size.at((pa + pb) * 0.5)
                };
                len[i] = l;
                hh[i] = h;
                l2 += l * l;
                h2 += h * h;
                h_min = h_min.min(h);
            }
            (l2, h2, h_min)
        };
        let partials: Vec<(f64, f64, f64)> = if self.scene.params.parallelism.is_parallel() {
            use rayon::prelude::*;
            bars.par_chunks(CHUNK)
                .zip(self.bar.len.par_chunks_mut(CHUNK))
                .zip(self.bar.h.par_chunks_mut(CHUNK))
                .map(work)
                .collect()
        } else {
            bars.chunks(CHUNK)
                .zip(self.bar.len.chunks_mut(CHUNK))
                .zip(self.bar.h.chunks_mut(CHUNK))
                .map(work)
                .collect()
        };
        let (sum_l2, sum_h2) = partials
            .iter()
            .fold((0.0, 0.0), |a, b| (a.0 + b.0, a.1 + b.1));
        self.bar.h_min = partials.iter().map(|x| x.2).fold(f64::INFINITY, f64::min);
        self.scene.params.fscale * (sum_l2 / sum_h2).sqrt()
    }

    /// Edge splitting, N iterations after the start (or the last split): every bar longer
    /// than `split_threshold` times its desired length gets a node at its midpoint.
    pub(super) fn split_long_edges(&mut self, scale: f64) -> Option<StepEvent> {
        let n = self.nodes.len();
        if self.stats.iterations <= self.split_base + n {
            return None;
        }
        let threshold = self.scene.params.split_threshold;
        let long: Vec<usize> = (0..self.topo.bars.len())
            .filter(|&i| self.bar.len[i] / (self.bar.h[i] * scale) > threshold)
            .collect();
        if long.is_empty() {
            return None;
        }
        for &i in &long {
            let b = self.topo.bars[i];
            let m = (self.nodes.p[b[0] as usize] + self.nodes.p[b[1] as usize]) * 0.5;
            self.nodes.push_free(m);
        }
        self.split_base = self.stats.iterations;
        self.stats.splits += 1;
        self.need_retri = Retri::Full;
        Some(StepEvent::EdgesSplit { count: long.len() })
    }

    /// The forces and the move `p ← p + Δt F` of the free nodes; after `m·N` iterations a
    /// triangulated node slower than `Δt·epsp·h0` is frozen.
    pub(super) fn move_nodes(&mut self, scale: f64) {
        let params = &self.scene.params;
        let (law, dt, h0) = (params.force, params.dt, self.scene.h0);
        let n = self.nodes.len();
        let freeze = self.stats.iterations as f64 > params.freeze_after * n as f64;
        let vmin = dt * params.epsp * h0;
        let parallel = params.parallelism.is_parallel();
        self.assemble_forces(scale, law);
        let nodes = &mut self.nodes;
        let n_fixed = nodes.n_fixed;
        // Each node on its own: chunks on threads give the same bits.
        type Chunk<'a> = (
            usize,
            (
                ((&'a mut [DVec2], &'a mut [DVec2]), &'a mut [bool]),
                &'a [Role],
            ),
        );
        let step = |(c, (((p, force), frozen), role)): Chunk<'_>| {
            let base = c * CHUNK;
            for j in 0..p.len() {
                if base + j < n_fixed || frozen[j] {
                    force[j] = DVec2::ZERO;
                    continue;
                }
                let dp = force[j] * dt;
                if freeze && role[j] != Role::Unused && dp.length() < vmin {
                    frozen[j] = true;
                }
                p[j] += dp;
            }
        };
        if parallel {
            use rayon::prelude::*;
            nodes
                .p
                .par_chunks_mut(CHUNK)
                .zip(nodes.force.par_chunks_mut(CHUNK))
                .zip(nodes.frozen.par_chunks_mut(CHUNK))
                .zip(nodes.role.par_chunks(CHUNK))
                .enumerate()
                .for_each(step);
        } else {
            nodes
                .p
                .chunks_mut(CHUNK)
                .zip(nodes.force.chunks_mut(CHUNK))
                .zip(nodes.frozen.chunks_mut(CHUNK))
                .zip(nodes.role.chunks(CHUNK))
                .enumerate()
                .for_each(step);
        }
    }

    /// Bar forces, then each node's total gathered over its incident bars in a fixed order
    /// (and its largest `h`).
    fn assemble_forces(&mut self, scale: f64, law: ForceLaw) {
        let nb = self.topo.bars.len();
        let n = self.nodes.len();
        self.bar.force.resize(nb, DVec2::ZERO);
        self.bar.node_h.resize(n, 0.0);
        let p = &self.nodes.p;
        let bar_fn = |b: &[u32; 2], l: f64, h: f64| {
            let ln = l / (h * scale);
            if !(ln > 0.0) {
                // Two nodes on one point (moved together since the last rebuild, which drops
                // one of them): no direction, no force, rather than 0·∞ = NaN.
                return DVec2::ZERO;
            }
            let f = match law {
                ForceLaw::BossenHeckbert => {
                    let l4 = (ln * ln) * (ln * ln);
                    (1.0 - l4) * exp_neg(l4) / ln
                }
                ForceLaw::PerssonStrang => (1.0 - ln).max(0.0) / ln,
            };
            (p[b[0] as usize] - p[b[1] as usize]) * f
        };
        let bars_chunk = |(k0, out): (usize, &mut [DVec2])| {
            let base = k0 * CHUNK;
            for (j, f) in out.iter_mut().enumerate() {
                let k = base + j;
                *f = bar_fn(&self.topo.bars[k], self.bar.len[k], self.bar.h[k]);
            }
        };
        let inc_start = &self.topo.inc_start;
        let inc = &self.topo.inc;
        let bh = &self.bar.h;
        let parallel = self.scene.params.parallelism.is_parallel();
        if parallel {
            use rayon::prelude::*;
            self.bar
                .force
                .par_chunks_mut(CHUNK)
                .enumerate()
                .for_each(bars_chunk);
        } else {
            self.bar
                .force
                .chunks_mut(CHUNK)
                .enumerate()
                .for_each(bars_chunk);
        }
        let bf = &self.bar.force;
        let nodes_chunk = |(c, (force, node_h)): (usize, (&mut [DVec2], &mut [f64]))| {
            let base = c * CHUNK;
            for (j, (f, hm)) in force.iter_mut().zip(node_h.iter_mut()).enumerate() {
                (*f, *hm) = gather(bf, bh, inc, inc_start, base + j);
            }
        };
        if parallel {
            use rayon::prelude::*;
            self.nodes
                .force
                .par_chunks_mut(CHUNK)
                .zip(self.bar.node_h.par_chunks_mut(CHUNK))
                .enumerate()
                .for_each(nodes_chunk);
        } else {
            self.nodes
                .force
                .chunks_mut(CHUNK)
                .zip(self.bar.node_h.chunks_mut(CHUNK))
                .enumerate()
                .for_each(nodes_chunk);
        }
    }
}

/// `e^(-x)` for `x >= 0` in plain IEEE arithmetic (range reduction by ln 2, a degree-13
/// Taylor polynomial, exact scaling by a power of two): the same bits on every machine, unlike
/// the platform's `exp`, and about twice as fast. Relative error below 1e-15.
#[inline]
pub fn exp_neg(x: f64) -> f64 {
    if !(x < 708.0) {
        return if x.is_nan() { f64::NAN } else { 0.0 };
    }
    // ln 2 split as fdlibm does: the high part has trailing zero bits, so k·LN2_HI is exact.
    const LN2_HI: f64 = f64::from_bits(0x3fe6_2e42_fee0_0000);
    const LN2_LO: f64 = f64::from_bits(0x3dea_39ef_3579_3c76);
    // k = round(x / ln 2) by truncation of a non-negative number (one instruction; `round`
    // is a library call on baseline x86-64).
    let k = -(((x * std::f64::consts::LOG2_E + 0.5) as i64) as f64);
    let r = (-x - k * LN2_HI) - k * LN2_LO;
    // Taylor series of e^r for |r| <= ln2 / 2, Horner form.
    let mut e = 1.0 / 6_227_020_800.0;
    for c in [
        1.0 / 479_001_600.0,
        1.0 / 39_916_800.0,
        1.0 / 3_628_800.0,
        1.0 / 362_880.0,
        1.0 / 40_320.0,
        1.0 / 5_040.0,
        1.0 / 720.0,
        1.0 / 120.0,
        1.0 / 24.0,
        1.0 / 6.0,
        0.5,
        1.0,
        1.0,
    ] {
        e = e * r + c;
    }
    // 2^k is a normal number here (k >= -1022).
    let scale = f64::from_bits(((k as i64 + 1023) as u64) << 52);
    e * scale
}

/// The total force on node `i` (its incident bar forces, signed, in incidence order) and its
/// largest incident `h` (`-∞` for a node in no bar).
#[inline]
fn gather(
    bar_force: &[DVec2],
    bar_h: &[f64],
    inc: &[(u32, Sign)],
    inc_start: &[u32],
    i: usize,
) -> (DVec2, f64) {
    let mut f = DVec2::ZERO;
    let mut h = f64::NEG_INFINITY;
    let Some(range) = inc_start.get(i..i + 2) else {
        // A node added since the incidence was built (an edge split): no bar yet.
        return (f, h);
    };
    for &(k, sign) in &inc[range[0] as usize..range[1] as usize] {
        let b = bar_force[k as usize];
        // Adding -b is adding b · (-1): the same bits as the signed product.
        f += match sign {
            Sign::Plus => b,
            Sign::Minus => -b,
        };
        h = h.max(bar_h[k as usize]);
    }
    (f, h)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exp_neg_matches_the_platform_exp() {
        let mut worst: f64 = 0.0;
        for i in 0..200_000 {
            let x = i as f64 * 0.003_5;
            let (a, b) = (exp_neg(x), (-x).exp());
            worst = worst.max(((a - b) / b).abs());
        }
        assert!(worst < 1e-15, "relative error {worst:e}");
        assert_eq!(exp_neg(0.0), 1.0);
        assert_eq!(exp_neg(800.0), 0.0);
        assert_eq!(exp_neg(f64::INFINITY), 0.0);
        assert!(exp_neg(f64::NAN).is_nan());
    }
}
