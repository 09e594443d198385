//! The exmex bridge: exmex parses the checked text with a symbolic value type, so the operator
//! tree comes out as data ([`Sym`]), which [`compile`] lowers to register instructions with
//! common subexpressions shared and constants folded.

use std::collections::HashMap;
use std::rc::Rc;
use std::str::FromStr;

use exmex::{BinOp, Express, FlatEx, MakeOperators, NumberMatcher, Operator};

use super::lex::{Func, check_and_rewrite};
use super::machine::{B, Op, Program, U, bi, un};
use super::{ExprError, ExprKind};

// ---------------------------------------------------------------------------------------------
// Symbolic values: exmex evaluates the expression on these and returns the operator tree.

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(super) enum BinK {
    Add,
    Sub,
    Mul,
    Div,
    Pow,
}

#[derive(Debug)]
pub(super) enum SymNode {
    Num(f64),
    X,
    Y,
    DVar,
    Neg(Sym),
    Bin(BinK, Sym, Sym),
    Call(Func, Vec<Sym>),
    Tuple(Vec<Sym>),
}

/// A node of the operator tree as exmex's value type (`None` only as exmex's default value).
#[derive(Clone, Debug, Default)]
pub(super) struct Sym(Option<Rc<SymNode>>);

impl Sym {
    fn node(n: SymNode) -> Sym {
        Sym(Some(Rc::new(n)))
    }
}

impl FromStr for Sym {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        s.parse::<f64>()
            .map(|v| Sym::node(SymNode::Num(v)))
            .map_err(|e| e.to_string())
    }
}

pub(super) fn bin(k: BinK, a: Sym, b: Sym) -> Sym {
    Sym::node(SymNode::Bin(k, a, b))
}

pub(super) fn tuple(a: Sym, b: Sym) -> Sym {
    let mut items = match a.0.as_deref() {
        Some(SymNode::Tuple(v)) => v.clone(),
        _ => vec![a],
    };
    items.push(b);
    Sym::node(SymNode::Tuple(items))
}

pub(super) fn call(f: Func, a: Sym) -> Sym {
    let args = match a.0.as_deref() {
        Some(SymNode::Tuple(v)) => v.clone(),
        _ => vec![a],
    };
    Sym::node(SymNode::Call(f, args))
}

#[derive(Clone, Debug)]
pub(super) struct SymOps;

macro_rules! func_ops {
    ($($repr:literal => $f:ident),* $(,)?) => {
        vec![$(Operator::make_unary($repr, |a| call(Func::$f, a))),*]
    };
}

impl MakeOperators<Sym> for SymOps {
    fn make<'a>() -> Vec<Operator<'a, Sym>> {
        let mut ops = vec![
            Operator::make_bin(
                "^",
                BinOp {
                    apply: |a, b| bin(BinK::Pow, a, b),
                    prio: 4,
                    is_commutative: false,
                },
            ),
            Operator::make_bin(
                "*",
                BinOp {
                    apply: |a, b| bin(BinK::Mul, a, b),
                    prio: 3,
                    is_commutative: false,
                },
            ),
            Operator::make_bin(
                "/",
                BinOp {
                    apply: |a, b| bin(BinK::Div, a, b),
                    prio: 3,
                    is_commutative: false,
                },
            ),
            Operator::make_bin_unary(
                "+",
                BinOp {
                    apply: |a, b| bin(BinK::Add, a, b),
                    prio: 2,
                    is_commutative: false,
                },
                |a| a,
            ),
            Operator::make_bin_unary(
                "-",
                BinOp {
                    apply: |a, b| bin(BinK::Sub, a, b),
                    prio: 2,
                    is_commutative: false,
                },
                |a| Sym::node(SymNode::Neg(a)),
            ),
            Operator::make_bin(
                "#",
                BinOp {
                    apply: tuple,
                    prio: 0,
                    is_commutative: false,
                },
            ),
        ];
        ops.extend(func_ops!(
            "f_sqrt" => Sqrt, "f_abs" => Abs, "f_exp" => Exp, "f_ln" => Ln, "f_log" => Ln,
            "f_log10" => Log10, "f_sin" => Sin, "f_cos" => Cos, "f_tan" => Tan,
            "f_asin" => Asin, "f_acos" => Acos, "f_atan" => Atan, "f_sinh" => Sinh,
            "f_cosh" => Cosh, "f_tanh" => Tanh, "f_atan2" => Atan2, "f_pow" => Pow,
            "f_hypot" => Hypot, "f_min" => Min, "f_max" => Max, "f_dcircle" => DCircle,
            "f_drectangle" => DRectangle, "f_ddiff" => DDiff, "f_dunion" => DUnion,
            "f_dintersect" => DIntersect, "f_d" => D,
        ));
        ops
    }
}
pub(super) struct Builder {
    code: Vec<Op>,
    seen: HashMap<(u8, u32, u32, u64), u32>,
}

impl Builder {
    fn push(&mut self, op: Op) -> u32 {
        // Fold constants.
        let c = |r: u32| match self.code[r as usize] {
            Op::Const(v) => Some(v),
            _ => None,
        };
        let op = match op {
            Op::Un(u, a) => c(a).map_or(op, |a| Op::Const(un(u, a))),
            Op::Bin(b, x, y) => match (c(x), c(y)) {
                (Some(x), Some(y)) => Op::Const(bi(b, x, y)),
                _ => op,
            },
            Op::Powi(a, n) => c(a).map_or(op, |a| Op::Const(a.powi(n))),
            _ => op,
        };
        let key = op.key();
        if let Some(&r) = self.seen.get(&key) {
            return r;
        }
        let r = self.code.len() as u32;
        self.code.push(op);
        self.seen.insert(key, r);
        r
    }

    fn un(&mut self, u: U, a: u32) -> u32 {
        self.push(Op::Un(u, a))
    }

    fn bin(&mut self, b: B, x: u32, y: u32) -> u32 {
        self.push(Op::Bin(b, x, y))
    }

    fn lower(&mut self, s: &Sym) -> Result<u32, String> {
        let Some(node) = s.0.as_deref() else {
            return Err("the expression could not be read".to_owned());
        };
        Ok(match node {
            SymNode::Num(v) => self.push(Op::Const(*v)),
            SymNode::X => self.push(Op::X),
            SymNode::Y => self.push(Op::Y),
            SymNode::DVar => self.push(Op::D),
            SymNode::Neg(a) => {
                let a = self.lower(a)?;
                self.un(U::Neg, a)
            }
            SymNode::Tuple(_) => return Err("unexpected `,`".to_owned()),
            SymNode::Bin(k, a, b) => {
                let x = self.lower(a)?;
                let y = self.lower(b)?;
                match k {
                    BinK::Add => self.bin(B::Add, x, y),
                    BinK::Sub => self.bin(B::Sub, x, y),
                    BinK::Mul => self.bin(B::Mul, x, y),
                    BinK::Div => self.bin(B::Div, x, y),
                    BinK::Pow => self.pow(x, y),
                }
            }
            SymNode::Call(f, args) => {
                let a = args
                    .iter()
                    .map(|s| self.lower(s))
                    .collect::<Result<Vec<_>, _>>()?;
                self.call(*f, &a)?
            }
        })
    }

    fn pow(&mut self, x: u32, y: u32) -> u32 {
        if let Op::Const(n) = self.code[y as usize]
            && n == n.round()
            && n.abs() <= 64.0
        {
            return match n as i32 {
                1 => x,
                2 => self.bin(B::Mul, x, x),
                k => self.push(Op::Powi(x, k)),
            };
        }
        self.bin(B::Powf, x, y)
    }

    fn call(&mut self, f: Func, a: &[u32]) -> Result<u32, String> {
        let n = a.len();
        let want = |k: usize| {
            if n == k {
                Ok(())
            } else {
                Err(format!("{f:?} takes {k} arguments, got {n}"))
            }
        };
        let unary = |b: &mut Self, u: U| -> Result<u32, String> {
            want(1)?;
            Ok(b.un(u, a[0]))
        };
        Ok(match f {
            Func::Sqrt => unary(self, U::Sqrt)?,
            Func::Abs => unary(self, U::Abs)?,
            Func::Exp => unary(self, U::Exp)?,
            Func::Ln => unary(self, U::Ln)?,
            Func::Log10 => unary(self, U::Log10)?,
            Func::Sin => unary(self, U::Sin)?,
            Func::Cos => unary(self, U::Cos)?,
            Func::Tan => unary(self, U::Tan)?,
            Func::Asin => unary(self, U::Asin)?,
            Func::Acos => unary(self, U::Acos)?,
            Func::Atan => unary(self, U::Atan)?,
            Func::Sinh => unary(self, U::Sinh)?,
            Func::Cosh => unary(self, U::Cosh)?,
            Func::Tanh => unary(self, U::Tanh)?,
            Func::Atan2 => {
                want(2)?;
                self.bin(B::Atan2, a[0], a[1])
            }
            Func::Pow => {
                want(2)?;
                self.pow(a[0], a[1])
            }
            Func::Hypot => {
                want(2)?;
                let xx = self.bin(B::Mul, a[0], a[0]);
                let yy = self.bin(B::Mul, a[1], a[1]);
                let s = self.bin(B::Add, xx, yy);
                self.un(U::Sqrt, s)
            }
            Func::Min | Func::Max => {
                if n < 2 {
                    return Err(format!("{f:?} takes at least 2 arguments, got {n}"));
                }
                let b = if f == Func::Min { B::Min } else { B::Max };
                let mut r = a[0];
                for &x in &a[1..] {
                    r = self.bin(b, r, x);
                }
                r
            }
            Func::DCircle => {
                // As distance::dcircle: |p - c| - r.
                want(5)?;
                let dx = self.bin(B::Sub, a[0], a[2]);
                let dy = self.bin(B::Sub, a[1], a[3]);
                let xx = self.bin(B::Mul, dx, dx);
                let yy = self.bin(B::Mul, dy, dy);
                let s = self.bin(B::Add, xx, yy);
                let l = self.un(U::Sqrt, s);
                self.bin(B::Sub, l, a[4])
            }
            Func::DRectangle => {
                // As distance::drectangle: -min(y - y1, y2 - y, x - x1, x2 - x).
                want(6)?;
                let (x, y, x1, x2, y1, y2) = (a[0], a[1], a[2], a[3], a[4], a[5]);
                let s1 = self.bin(B::Sub, y, y1);
                let s2 = self.bin(B::Sub, y2, y);
                let s3 = self.bin(B::Sub, x, x1);
                let s4 = self.bin(B::Sub, x2, x);
                let m = self.bin(B::Min, s1, s2);
                let m = self.bin(B::Min, m, s3);
                let m = self.bin(B::Min, m, s4);
                self.un(U::Neg, m)
            }
            Func::DDiff => {
                want(2)?;
                let nb = self.un(U::Neg, a[1]);
                self.bin(B::Max, a[0], nb)
            }
            Func::DUnion => {
                want(2)?;
                self.bin(B::Min, a[0], a[1])
            }
            Func::DIntersect => {
                want(2)?;
                self.bin(B::Max, a[0], a[1])
            }
            Func::D => {
                want(2)?;
                if matches!(self.code[a[0] as usize], Op::X)
                    && matches!(self.code[a[1] as usize], Op::Y)
                {
                    self.push(Op::D)
                } else {
                    self.push(Op::DAt(a[0], a[1]))
                }
            }
        })
    }
}

pub(super) fn compile(text: &str, kind: ExprKind) -> Result<Program, ExprError> {
    let checked = check_and_rewrite(text, kind)?;
    let internal = |m: String| ExprError {
        column: 1,
        message: format!("cannot read the expression: {m}"),
    };
    let flat = FlatEx::<Sym, SymOps, NumberMatcher>::parse(&checked.text)
        .map_err(|e| internal(e.msg().to_owned()))?;
    let mut vars = Vec::new();
    for name in flat.var_names() {
        let v = match name.as_str() {
            "x" => Sym::node(SymNode::X),
            "y" => Sym::node(SymNode::Y),
            "v_d" => Sym::node(SymNode::DVar),
            c => {
                let k: usize = c
                    .strip_prefix('c')
                    .and_then(|k| k.parse().ok())
                    .ok_or_else(|| internal(format!("unexpected name `{c}`")))?;
                Sym::node(SymNode::Num(checked.numbers[k]))
            }
        };
        vars.push(v);
    }
    let tree = flat.eval(&vars).map_err(|e| internal(e.msg().to_owned()))?;
    let mut b = Builder {
        code: Vec::new(),
        seen: HashMap::new(),
    };
    let result = b.lower(&tree).map_err(internal)?;
    let (code, result) = drop_dead(&b.code, result);
    let uses_d = code.iter().any(|op| matches!(op, Op::D | Op::DAt(..)));
    Ok(Program {
        code,
        result,
        uses_d,
    })
}

/// Keeps only the instructions the result depends on (constants folded away leave their
/// operands behind), renumbered in order.
pub(super) fn drop_dead(code: &[Op], result: u32) -> (Vec<Op>, u32) {
    let mut live = vec![false; code.len()];
    live[result as usize] = true;
    for i in (0..code.len()).rev() {
        if !live[i] {
            continue;
        }
        match code[i] {
            Op::Un(_, a) | Op::Powi(a, _) => live[a as usize] = true,
            Op::Bin(_, a, b) | Op::DAt(a, b) => {
                live[a as usize] = true;
                live[b as usize] = true;
            }
            Op::X | Op::Y | Op::D | Op::Const(_) => {}
        }
    }
    let mut map = vec![u32::MAX; code.len()];
    let mut out = Vec::new();
    for (i, op) in code.iter().enumerate() {
        if !live[i] {
            continue;
        }
        let m = |r: u32| map[r as usize];
        let op = match *op {
            Op::Un(u, a) => Op::Un(u, m(a)),
            Op::Powi(a, n) => Op::Powi(m(a), n),
            Op::Bin(b, x, y) => Op::Bin(b, m(x), m(y)),
            Op::DAt(x, y) => Op::DAt(m(x), m(y)),
            other => other,
        };
        map[i] = out.len() as u32;
        out.push(op);
    }
    (out, map[result as usize])
}
