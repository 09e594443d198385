//! The register machine: instruction `i` writes register `i`; a batch runs each instruction over
//! up to [`LANES`] points at a time.

use glam::DVec2;

use crate::distance::Distance;

// ---------------------------------------------------------------------------------------------
// The register program

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(super) enum U {
    Neg,
    Sqrt,
    Abs,
    Exp,
    Ln,
    Log10,
    Sin,
    Cos,
    Tan,
    Asin,
    Acos,
    Atan,
    Sinh,
    Cosh,
    Tanh,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(super) enum B {
    Add,
    Sub,
    Mul,
    Div,
    Powf,
    Atan2,
    Min,
    Max,
}

#[derive(Clone, Copy, Debug)]
pub(super) enum Op {
    X,
    Y,
    /// The domain's distance at `(x, y)`.
    D,
    Const(f64),
    Un(U, u32),
    Bin(B, u32, u32),
    Powi(u32, i32),
    /// The domain's distance at `(r_a, r_b)`.
    DAt(u32, u32),
}

impl Op {
    pub(super) fn key(&self) -> (u8, u32, u32, u64) {
        match *self {
            Op::X => (0, 0, 0, 0),
            Op::Y => (1, 0, 0, 0),
            Op::D => (2, 0, 0, 0),
            Op::Const(v) => (3, 0, 0, v.to_bits()),
            Op::Un(u, a) => (4, a, 0, u as u64),
            Op::Bin(b, a, c) => (5, a, c, b as u64),
            Op::Powi(a, n) => (6, a, 0, n as u64),
            Op::DAt(a, b) => (7, a, b, 0),
        }
    }
}

#[inline(always)]
pub(super) fn un(u: U, a: f64) -> f64 {
    match u {
        U::Neg => -a,
        U::Sqrt => a.sqrt(),
        U::Abs => a.abs(),
        U::Exp => a.exp(),
        U::Ln => a.ln(),
        U::Log10 => a.log10(),
        U::Sin => a.sin(),
        U::Cos => a.cos(),
        U::Tan => a.tan(),
        U::Asin => a.asin(),
        U::Acos => a.acos(),
        U::Atan => a.atan(),
        U::Sinh => a.sinh(),
        U::Cosh => a.cosh(),
        U::Tanh => a.tanh(),
    }
}

/// `min` that propagates NaN.
#[inline(always)]
pub(super) fn min_nan(a: f64, b: f64) -> f64 {
    if a <= b || a.is_nan() { a } else { b }
}

/// `max` that propagates NaN.
#[inline(always)]
pub(super) fn max_nan(a: f64, b: f64) -> f64 {
    if a >= b || a.is_nan() { a } else { b }
}

#[inline(always)]
pub(super) fn bi(b: B, x: f64, y: f64) -> f64 {
    match b {
        B::Add => x + y,
        B::Sub => x - y,
        B::Mul => x * y,
        B::Div => x / y,
        B::Powf => x.powf(y),
        B::Atan2 => x.atan2(y),
        B::Min => min_nan(x, y),
        B::Max => max_nan(x, y),
    }
}

#[inline(always)]
pub(super) fn map1(a: &[f64], o: &mut [f64], f: impl Fn(f64) -> f64) {
    for (o, &a) in o.iter_mut().zip(a) {
        *o = f(a);
    }
}

#[inline(always)]
pub(super) fn map2(a: &[f64], b: &[f64], o: &mut [f64], f: impl Fn(f64, f64) -> f64) {
    for ((o, &a), &b) in o.iter_mut().zip(a).zip(b) {
        *o = f(a, b);
    }
}

pub(super) fn un_lanes(u: U, a: &[f64], o: &mut [f64]) {
    // One loop per operation, so that the simple ones vectorise.
    match u {
        U::Neg => map1(a, o, |a| -a),
        U::Sqrt => map1(a, o, f64::sqrt),
        U::Abs => map1(a, o, f64::abs),
        _ => map1(a, o, |a| un(u, a)),
    }
}

pub(super) fn bin_lanes(b: B, x: &[f64], y: &[f64], o: &mut [f64]) {
    match b {
        B::Add => map2(x, y, o, |x, y| x + y),
        B::Sub => map2(x, y, o, |x, y| x - y),
        B::Mul => map2(x, y, o, |x, y| x * y),
        B::Div => map2(x, y, o, |x, y| x / y),
        B::Min => map2(x, y, o, min_nan),
        B::Max => map2(x, y, o, max_nan),
        B::Powf => map2(x, y, o, f64::powf),
        B::Atan2 => map2(x, y, o, f64::atan2),
    }
}

/// Points evaluated together by a batch evaluation.
pub(super) const LANES: usize = 64;

/// A compiled expression: instruction `i` writes register `i`.
#[derive(Debug)]
pub(super) struct Program {
    pub(super) code: Vec<Op>,
    pub(super) result: u32,
    pub(super) uses_d: bool,
}

impl Program {
    pub(super) fn eval_one(&self, p: DVec2, domain: Option<&dyn Distance>) -> f64 {
        // Registers on the stack for the usual sizes (zeroing them is part of the cost).
        let n = self.code.len();
        if n <= 24 {
            self.eval_in(&mut [0.0; 24][..n], p, domain)
        } else if n <= 128 {
            self.eval_in(&mut [0.0; 128][..n], p, domain)
        } else {
            self.eval_in(&mut vec![0.0; n], p, domain)
        }
    }

    fn eval_in(&self, regs: &mut [f64], p: DVec2, domain: Option<&dyn Distance>) -> f64 {
        let dist = |q: DVec2| domain.map_or(f64::NAN, |g| g.distance(q));
        for (i, op) in self.code.iter().enumerate() {
            let r = |k: u32| regs[k as usize];
            regs[i] = match *op {
                Op::X => p.x,
                Op::Y => p.y,
                Op::D => dist(p),
                Op::Const(v) => v,
                Op::Un(u, a) => un(u, r(a)),
                Op::Bin(b, x, y) => bi(b, r(x), r(y)),
                Op::Powi(a, n) => r(a).powi(n),
                Op::DAt(x, y) => dist(DVec2::new(r(x), r(y))),
            };
        }
        regs[self.result as usize]
    }

    pub(super) fn eval_many(
        &self,
        ps: &[DVec2],
        out: &mut Vec<f64>,
        domain: Option<&dyn Distance>,
    ) {
        out.clear();
        out.resize(ps.len(), 0.0);
        let n = self.code.len();
        let mut regs = vec![0.0f64; n * LANES];
        for (i, op) in self.code.iter().enumerate() {
            if let Op::Const(v) = op {
                regs[i * LANES..(i + 1) * LANES].fill(*v);
            }
        }
        let mut dbuf = Vec::new();
        let mut qbuf = Vec::new();
        let mut dat = Vec::new();
        for (c, chunk) in ps.chunks(LANES).enumerate() {
            let m = chunk.len();
            if self.uses_d {
                match domain {
                    Some(g) => g.distance_many(chunk, &mut dbuf),
                    None => {
                        dbuf.clear();
                        dbuf.resize(m, f64::NAN);
                    }
                }
            }
            for (i, op) in self.code.iter().enumerate() {
                let (lo, hi) = regs.split_at_mut(i * LANES);
                let o = &mut hi[..m];
                let r = |k: u32| &lo[k as usize * LANES..k as usize * LANES + m];
                match *op {
                    Op::Const(_) => {}
                    Op::X => {
                        for (o, p) in o.iter_mut().zip(chunk) {
                            *o = p.x;
                        }
                    }
                    Op::Y => {
                        for (o, p) in o.iter_mut().zip(chunk) {
                            *o = p.y;
                        }
                    }
                    Op::D => o.copy_from_slice(&dbuf[..m]),
                    Op::Un(u, a) => un_lanes(u, r(a), o),
                    Op::Bin(b, x, y) => bin_lanes(b, r(x), r(y), o),
                    Op::Powi(a, k) => map1(r(a), o, |a| a.powi(k)),
                    Op::DAt(x, y) => {
                        qbuf.clear();
                        qbuf.extend(r(x).iter().zip(r(y)).map(|(&a, &b)| DVec2::new(a, b)));
                        match domain {
                            Some(g) => {
                                g.distance_many(&qbuf, &mut dat);
                                o.copy_from_slice(&dat);
                            }
                            None => o.fill(f64::NAN),
                        }
                    }
                }
            }
            let r = self.result as usize * LANES;
            out[c * LANES..c * LANES + m].copy_from_slice(&regs[r..r + m]);
        }
    }
}
