//! Typed expressions: a distance function `d(x, y)` or a size function `h(x, y)` written as text,
//! compiled once into a register program and evaluated in batches.
//!
//! The language: numbers (`2`, `.55`, `1e-3`), the variables `x` and `y` (and, in a size
//! function, `d`: the domain's own signed distance at `(x, y)`), the constant `pi`, the operators
//! `+ - * / ^` and the functions
//!
//! | functions | arguments |
//! |---|---|
//! | `sqrt abs exp ln log log10 sin cos tan asin acos atan sinh cosh tanh` | 1 |
//! | `atan2(y, x)`, `pow(a, b)`, `hypot(a, b)` | 2 |
//! | `min`, `max` | 2 or more |
//! | `dcircle(x, y, cx, cy, r)`, `drectangle(x, y, x1, x2, y1, y2)` | 5, 6 |
//! | `ddiff(d1, d2)`, `dunion(d1, d2)`, `dintersect(d1, d2)` | 2 |
//! | `d(px, py)` (size functions only): the domain's distance at any point | 2 |
//!
//! `*` and `/` bind tighter than `+` and `-`, `^` tighter still; operators of the same level go
//! left to right. Two forms whose reading differs between conventions are refused with a request
//! for parentheses: a unary minus in front of a power (`-x^2`) and a chain of powers (`a^b^c`).
//! `min`, `max` and the helpers propagate NaN (so a bad value is caught, not hidden).
//!
//! Parsing: a small lexer checks the text and reports mistakes with their column
//! ("unknown function `sqr` at column 7"); [exmex] then builds the operator tree (with a
//! symbolic value type, so the tree comes out as data), which is lowered to a list of register
//! instructions with common subexpressions shared and constants folded. A batch evaluation runs
//! each instruction over up to 64 points at a time, so its dispatch cost is shared by the batch.

use std::cell::RefCell;
use std::collections::HashMap;
use std::fmt;
use std::rc::Rc;
use std::str::FromStr;
use std::sync::Arc;

use exmex::{BinOp, Express, FlatEx, MakeOperators, NumberMatcher, Operator};
use glam::DVec2;
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use thiserror::Error;

use crate::distance::Distance;

/// What an expression describes: it decides which variables and functions it may use.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ExprKind {
    /// A signed distance function `d(x, y)`: variables `x`, `y`.
    Distance,
    /// A size function `h(x, y)`: variables `x`, `y`, `d` and the function `d(px, py)`.
    Size,
}

/// A mistake in the text of an expression, with its 1-based column (in characters).
#[derive(Clone, Debug, PartialEq, Eq, Error)]
#[error("{message} at column {column}")]
pub struct ExprError {
    /// 1-based column of the offending character in the expression text.
    pub column: usize,
    /// What is wrong.
    pub message: String,
}

fn err<T>(column: usize, message: String) -> Result<T, ExprError> {
    Err(ExprError { column, message })
}

// ---------------------------------------------------------------------------------------------
// Functions

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
enum Func {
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
    Atan2,
    Pow,
    Hypot,
    Min,
    Max,
    DCircle,
    DRectangle,
    DDiff,
    DUnion,
    DIntersect,
    D,
}

/// (name in the text, function, minimum and maximum number of arguments).
const FUNCS: &[(&str, Func, usize, usize)] = &[
    ("sqrt", Func::Sqrt, 1, 1),
    ("abs", Func::Abs, 1, 1),
    ("exp", Func::Exp, 1, 1),
    ("ln", Func::Ln, 1, 1),
    ("log", Func::Ln, 1, 1),
    ("log10", Func::Log10, 1, 1),
    ("sin", Func::Sin, 1, 1),
    ("cos", Func::Cos, 1, 1),
    ("tan", Func::Tan, 1, 1),
    ("asin", Func::Asin, 1, 1),
    ("acos", Func::Acos, 1, 1),
    ("atan", Func::Atan, 1, 1),
    ("sinh", Func::Sinh, 1, 1),
    ("cosh", Func::Cosh, 1, 1),
    ("tanh", Func::Tanh, 1, 1),
    ("atan2", Func::Atan2, 2, 2),
    ("pow", Func::Pow, 2, 2),
    ("hypot", Func::Hypot, 2, 2),
    ("min", Func::Min, 2, usize::MAX),
    ("max", Func::Max, 2, usize::MAX),
    ("dcircle", Func::DCircle, 5, 5),
    ("drectangle", Func::DRectangle, 6, 6),
    ("ddiff", Func::DDiff, 2, 2),
    ("dunion", Func::DUnion, 2, 2),
    ("dintersect", Func::DIntersect, 2, 2),
    ("d", Func::D, 2, 2),
];

fn lookup_func(name: &str, kind: ExprKind) -> Option<(Func, usize, usize)> {
    FUNCS
        .iter()
        .find(|f| f.0 == name && (f.1 != Func::D || kind == ExprKind::Size))
        .map(|f| (f.1, f.2, f.3))
}

// ---------------------------------------------------------------------------------------------
// Lexer and checker

#[derive(Clone, Debug, PartialEq)]
enum Tok {
    Num(f64),
    Ident(String),
    Op(char),
    Open,
    Close,
    Comma,
}

fn lex(text: &str) -> Result<Vec<(Tok, usize)>, ExprError> {
    let chars: Vec<char> = text.chars().collect();
    let mut out = Vec::new();
    let mut i = 0;
    while i < chars.len() {
        let c = chars[i];
        let col = i + 1;
        if c.is_whitespace() {
            i += 1;
        } else if c.is_ascii_digit()
            || (c == '.' && chars.get(i + 1).is_some_and(char::is_ascii_digit))
        {
            let start = i;
            while i < chars.len() && chars[i].is_ascii_digit() {
                i += 1;
            }
            if i < chars.len() && chars[i] == '.' {
                i += 1;
                while i < chars.len() && chars[i].is_ascii_digit() {
                    i += 1;
                }
            }
            if i < chars.len() && (chars[i] == 'e' || chars[i] == 'E') {
                let mut j = i + 1;
                if j < chars.len() && (chars[j] == '+' || chars[j] == '-') {
                    j += 1;
                }
                if j < chars.len() && chars[j].is_ascii_digit() {
                    while j < chars.len() && chars[j].is_ascii_digit() {
                        j += 1;
                    }
                    i = j;
                }
            }
            let s: String = chars[start..i].iter().collect();
            let Ok(v) = s.parse::<f64>() else {
                return err(col, format!("bad number `{s}`"));
            };
            if !v.is_finite() {
                return err(col, format!("number `{s}` is too large"));
            }
            out.push((Tok::Num(v), col));
        } else if c.is_ascii_alphabetic() || c == '_' {
            let start = i;
            while i < chars.len() && (chars[i].is_ascii_alphanumeric() || chars[i] == '_') {
                i += 1;
            }
            out.push((Tok::Ident(chars[start..i].iter().collect()), col));
        } else {
            let t = match c {
                '+' | '-' | '*' | '/' | '^' => Tok::Op(c),
                '(' => Tok::Open,
                ')' => Tok::Close,
                ',' => Tok::Comma,
                _ => return err(col, format!("unexpected character `{c}`")),
            };
            out.push((t, col));
            i += 1;
        }
    }
    Ok(out)
}

/// A parenthesis level while checking.
struct Frame {
    /// The function called, with its name, arity range and column; `None` for a plain group.
    call: Option<(Func, &'static str, usize, usize)>,
    open_col: usize,
    args: usize,
    /// Nothing seen since `(` or `,`.
    fresh: bool,
    expect_operand: bool,
    /// Column of a unary minus whose operand is being read (no binary operator since).
    unary_minus: Option<usize>,
    /// The last binary operator at this level was `^` (and its right operand followed).
    after_pow: bool,
}

impl Frame {
    fn new(call: Option<(Func, &'static str, usize, usize)>, open_col: usize) -> Self {
        Frame {
            call,
            open_col,
            args: 1,
            fresh: true,
            expect_operand: true,
            unary_minus: None,
            after_pow: false,
        }
    }
}

fn describe(t: &Tok) -> String {
    match t {
        Tok::Num(v) => format!("number {v}"),
        Tok::Ident(s) => format!("`{s}`"),
        Tok::Op(c) => format!("`{c}`"),
        Tok::Open => "`(`".to_owned(),
        Tok::Close => "`)`".to_owned(),
        Tok::Comma => "`,`".to_owned(),
    }
}

/// A checked token stream, rewritten for exmex: numbers become variables `cK` (their values
/// kept aside), functions become unary operators `f_NAME` applied to a tuple built by `#`.
struct Checked {
    text: String,
    numbers: Vec<f64>,
}

/// Longest expression accepted, in symbols (numbers, names, operators, parentheses).
const MAX_TOKENS: usize = 4096;
/// Deepest nesting of parentheses accepted.
const MAX_DEPTH: usize = 64;

fn check_and_rewrite(text: &str, kind: ExprKind) -> Result<Checked, ExprError> {
    let toks = lex(text)?;
    if toks.is_empty() {
        return err(1, "empty expression".to_owned());
    }
    if toks.len() > MAX_TOKENS {
        return err(
            toks[MAX_TOKENS].1,
            format!("the expression is too long (more than {MAX_TOKENS} symbols)"),
        );
    }
    let mut stack = vec![Frame::new(None, 0)];
    let mut out = String::new();
    let mut numbers = Vec::new();
    let mut k = 0;
    let operand = |frame: &mut Frame, t: &Tok, col: usize| -> Result<(), ExprError> {
        if !frame.expect_operand {
            return err(col, format!("missing operator before {}", describe(t)));
        }
        frame.expect_operand = false;
        frame.fresh = false;
        Ok(())
    };
    while k < toks.len() {
        let (t, col) = (&toks[k].0, toks[k].1);
        let next_is_open = matches!(toks.get(k + 1), Some((Tok::Open, _)));
        let frame = stack.last_mut().expect("the bottom frame is never popped");
        match t {
            Tok::Num(v) => {
                operand(frame, t, col)?;
                out.push_str(&format!(" c{} ", numbers.len()));
                numbers.push(*v);
            }
            Tok::Ident(name) if next_is_open => {
                let Some((f, lo, hi)) = lookup_func(name, kind) else {
                    let hint = if name == "d" {
                        " (`d` may be used only in a size function)"
                    } else {
                        ""
                    };
                    return err(col, format!("unknown function `{name}`{hint}"));
                };
                operand(frame, t, col)?;
                if stack.len() > MAX_DEPTH {
                    return err(
                        col,
                        format!("parentheses nested more than {MAX_DEPTH} deep"),
                    );
                }
                let entry = FUNCS.iter().find(|e| e.1 == f).expect("listed");
                out.push_str(&format!(" f_{}(", entry.0));
                stack.push(Frame::new(Some((f, entry.0, lo, hi)), toks[k + 1].1));
                k += 2;
                continue;
            }
            Tok::Ident(name) => {
                let var = match (name.as_str(), kind) {
                    ("x", _) => "x".to_owned(),
                    ("y", _) => "y".to_owned(),
                    ("d", ExprKind::Size) => "v_d".to_owned(),
                    ("pi", _) => {
                        numbers.push(std::f64::consts::PI);
                        format!("c{}", numbers.len() - 1)
                    }
                    _ => {
                        if lookup_func(name, kind).is_some() {
                            return err(
                                col,
                                format!("function `{name}` needs its arguments in parentheses"),
                            );
                        }
                        let vars = match kind {
                            ExprKind::Distance => "x, y and pi",
                            ExprKind::Size => "x, y, d and pi",
                        };
                        return err(
                            col,
                            format!("unknown variable `{name}` (the names allowed are {vars})"),
                        );
                    }
                };
                operand(frame, t, col)?;
                out.push_str(&format!(" {var} "));
            }
            Tok::Open => {
                operand(frame, t, col)?;
                if stack.len() > MAX_DEPTH {
                    return err(
                        col,
                        format!("parentheses nested more than {MAX_DEPTH} deep"),
                    );
                }
                // `operand` marked the frame as having its operand; the group supplies it.
                out.push('(');
                stack.push(Frame::new(None, col));
            }
            Tok::Close => {
                if stack.len() == 1 {
                    return err(col, "unmatched `)`".to_owned());
                }
                let frame = stack.pop().expect("checked above");
                if frame.expect_operand {
                    return match (frame.call, frame.fresh) {
                        (Some((_, name, lo, _)), true) if frame.args == 1 => err(
                            col,
                            format!(
                                "`{name}` takes {lo} argument{}, got none",
                                if lo == 1 { "" } else { "s" }
                            ),
                        ),
                        (Some(_), true) => err(col, "missing argument before `)`".to_owned()),
                        (None, true) => err(col, "empty parentheses".to_owned()),
                        _ => err(col, "missing operand before `)`".to_owned()),
                    };
                }
                if let Some((_, name, lo, hi)) = frame.call
                    && !(lo..=hi).contains(&frame.args)
                {
                    let want = if lo == hi {
                        format!("{lo}")
                    } else {
                        format!("at least {lo}")
                    };
                    return err(
                        frame.open_col - name.chars().count(),
                        format!(
                            "`{name}` takes {want} argument{}, got {}",
                            if lo == 1 && hi == 1 { "" } else { "s" },
                            frame.args
                        ),
                    );
                }
                out.push(')');
            }
            Tok::Comma => {
                if frame.call.is_none() {
                    return err(
                        col,
                        "unexpected `,` outside a function's arguments".to_owned(),
                    );
                }
                if frame.expect_operand {
                    return err(col, "missing argument before `,`".to_owned());
                }
                frame.args += 1;
                frame.fresh = true;
                frame.expect_operand = true;
                frame.unary_minus = None;
                frame.after_pow = false;
                out.push_str(" # ");
            }
            Tok::Op(c) => {
                if frame.expect_operand {
                    if *c == '-' || *c == '+' {
                        if *c == '-' && frame.unary_minus.is_none() {
                            frame.unary_minus = Some(col);
                        }
                        frame.fresh = false;
                        out.push(*c);
                    } else {
                        return err(col, format!("missing operand before `{c}`"));
                    }
                } else {
                    if *c == '^' {
                        if let Some(m) = frame.unary_minus {
                            return err(
                                m,
                                "a minus sign in front of a power is ambiguous: write -(a^b) or (-a)^b"
                                    .to_owned(),
                            );
                        }
                        if frame.after_pow {
                            return err(
                                col,
                                "a chain of powers is ambiguous: write a^(b^c) or (a^b)^c"
                                    .to_owned(),
                            );
                        }
                        frame.after_pow = true;
                    } else {
                        frame.after_pow = false;
                        frame.unary_minus = None;
                    }
                    frame.expect_operand = true;
                    out.push_str(&format!(" {c} "));
                }
            }
        }
        k += 1;
    }
    if stack.len() > 1 {
        let f = stack.last().expect("non-empty");
        return err(f.open_col, "unclosed `(`".to_owned());
    }
    let frame = &stack[0];
    if frame.expect_operand {
        let (t, col) = toks.last().expect("non-empty");
        return err(*col, format!("the expression ends with {}", describe(t)));
    }
    Ok(Checked { text: out, numbers })
}

// ---------------------------------------------------------------------------------------------
// Symbolic values: exmex evaluates the expression on these and returns the operator tree.

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
enum BinK {
    Add,
    Sub,
    Mul,
    Div,
    Pow,
}

#[derive(Debug)]
enum SymNode {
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
struct Sym(Option<Rc<SymNode>>);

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

fn bin(k: BinK, a: Sym, b: Sym) -> Sym {
    Sym::node(SymNode::Bin(k, a, b))
}

fn tuple(a: Sym, b: Sym) -> Sym {
    let mut items = match a.0.as_deref() {
        Some(SymNode::Tuple(v)) => v.clone(),
        _ => vec![a],
    };
    items.push(b);
    Sym::node(SymNode::Tuple(items))
}

fn call(f: Func, a: Sym) -> Sym {
    let args = match a.0.as_deref() {
        Some(SymNode::Tuple(v)) => v.clone(),
        _ => vec![a],
    };
    Sym::node(SymNode::Call(f, args))
}

#[derive(Clone, Debug)]
struct SymOps;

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

// ---------------------------------------------------------------------------------------------
// The register program

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
enum U {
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
enum B {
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
enum Op {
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
    fn key(&self) -> (u8, u32, u32, u64) {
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
fn un(u: U, a: f64) -> f64 {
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
fn min_nan(a: f64, b: f64) -> f64 {
    if a <= b || a.is_nan() { a } else { b }
}

/// `max` that propagates NaN.
#[inline(always)]
fn max_nan(a: f64, b: f64) -> f64 {
    if a >= b || a.is_nan() { a } else { b }
}

#[inline(always)]
fn bi(b: B, x: f64, y: f64) -> f64 {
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
fn map1(a: &[f64], o: &mut [f64], f: impl Fn(f64) -> f64) {
    for (o, &a) in o.iter_mut().zip(a) {
        *o = f(a);
    }
}

#[inline(always)]
fn map2(a: &[f64], b: &[f64], o: &mut [f64], f: impl Fn(f64, f64) -> f64) {
    for ((o, &a), &b) in o.iter_mut().zip(a).zip(b) {
        *o = f(a, b);
    }
}

fn un_lanes(u: U, a: &[f64], o: &mut [f64]) {
    // One loop per operation, so that the simple ones vectorise.
    match u {
        U::Neg => map1(a, o, |a| -a),
        U::Sqrt => map1(a, o, f64::sqrt),
        U::Abs => map1(a, o, f64::abs),
        _ => map1(a, o, |a| un(u, a)),
    }
}

fn bin_lanes(b: B, x: &[f64], y: &[f64], o: &mut [f64]) {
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
const LANES: usize = 64;

/// A compiled expression: instruction `i` writes register `i`.
#[derive(Debug)]
struct Program {
    code: Vec<Op>,
    result: u32,
    uses_d: bool,
}

struct Builder {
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

fn compile(text: &str, kind: ExprKind) -> Result<Program, ExprError> {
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
fn drop_dead(code: &[Op], result: u32) -> (Vec<Op>, u32) {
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

impl Program {
    fn eval_one(&self, p: DVec2, domain: Option<&dyn Distance>) -> f64 {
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

    fn eval_many(&self, ps: &[DVec2], out: &mut Vec<f64>, domain: Option<&dyn Distance>) {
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

// ---------------------------------------------------------------------------------------------
// The public type

/// A compiled expression and its text. Serialised as its text; two expressions are equal when
/// their texts and kinds are.
#[derive(Clone)]
pub struct Expression {
    text: String,
    kind: ExprKind,
    program: Arc<Program>,
}

impl Expression {
    /// Compiles `text` as an expression of the given kind.
    pub fn new(text: &str, kind: ExprKind) -> Result<Self, ExprError> {
        let program = compile(text, kind)?;
        Ok(Self {
            text: text.to_owned(),
            kind,
            program: Arc::new(program),
        })
    }

    /// Compiles a distance function `d(x, y)`.
    pub fn distance(text: &str) -> Result<Self, ExprError> {
        Self::new(text, ExprKind::Distance)
    }

    /// Compiles a size function `h(x, y)` (which may use `d`).
    pub fn size(text: &str) -> Result<Self, ExprError> {
        Self::new(text, ExprKind::Size)
    }

    /// The text as written.
    pub fn text(&self) -> &str {
        &self.text
    }

    /// What the expression describes.
    pub fn kind(&self) -> ExprKind {
        self.kind
    }

    /// Whether it uses the domain's distance `d`.
    pub fn uses_domain_distance(&self) -> bool {
        self.program.uses_d
    }

    /// The number of instructions of the compiled program (after sharing and folding).
    pub fn instruction_count(&self) -> usize {
        self.program.code.len()
    }

    /// The value at `p`; `domain` supplies `d` (NaN where it is needed and missing).
    pub fn eval(&self, p: DVec2, domain: Option<&dyn Distance>) -> f64 {
        self.program.eval_one(p, domain)
    }

    /// The value at every point of `ps`, written to `out`; bit for bit the same as
    /// [`Expression::eval`] point by point.
    pub fn eval_many(&self, ps: &[DVec2], out: &mut Vec<f64>, domain: Option<&dyn Distance>) {
        self.program.eval_many(ps, out, domain);
    }
}

impl fmt::Debug for Expression {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "Expression({:?})", self.text)
    }
}

impl PartialEq for Expression {
    fn eq(&self, other: &Self) -> bool {
        self.text == other.text && self.kind == other.kind
    }
}

impl Distance for Expression {
    fn distance(&self, p: DVec2) -> f64 {
        self.eval(p, None)
    }
    fn distance_many(&self, ps: &[DVec2], out: &mut Vec<f64>) {
        self.eval_many(ps, out, None);
    }
}

impl Serialize for Expression {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(&self.text)
    }
}

thread_local! {
    /// The last expression error raised while deserialising on this thread, so that a scene
    /// file reader can turn its column into a position in the file.
    static LAST_ERROR: RefCell<Option<ExprError>> = const { RefCell::new(None) };
}

/// Takes the expression error recorded by the last failed deserialisation on this thread.
pub(crate) fn take_last_error() -> Option<ExprError> {
    LAST_ERROR.with(|e| e.borrow_mut().take())
}

fn deserialize_kind<'de, D: Deserializer<'de>>(
    d: D,
    kind: ExprKind,
) -> Result<Expression, D::Error> {
    let text = String::deserialize(d)?;
    Expression::new(&text, kind).map_err(|e| {
        let msg = format!("in expression {text:?}: {e}");
        LAST_ERROR.with(|l| *l.borrow_mut() = Some(e));
        serde::de::Error::custom(msg)
    })
}

impl<'de> Deserialize<'de> for Expression {
    /// Reads a distance expression.
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        deserialize_kind(d, ExprKind::Distance)
    }
}

/// Reads a size expression (for `#[serde(deserialize_with = ...)]`).
pub fn deserialize_size<'de, D: Deserializer<'de>>(d: D) -> Result<Expression, D::Error> {
    deserialize_kind(d, ExprKind::Size)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ev(text: &str, x: f64, y: f64) -> f64 {
        Expression::distance(text)
            .unwrap_or_else(|e| panic!("{text}: {e}"))
            .eval(DVec2::new(x, y), None)
    }

    #[test]
    fn arithmetic_follows_the_usual_rules() {
        assert_eq!(ev("1 + 2 * 3", 0.0, 0.0), 7.0);
        assert_eq!(ev("2 * 3 ^ 2", 0.0, 0.0), 18.0);
        assert_eq!(ev("8 / 2 / 2", 0.0, 0.0), 2.0);
        assert_eq!(ev("8 - 2 - 2", 0.0, 0.0), 4.0);
        assert_eq!(ev("2 * x / 4", 3.0, 0.0), 1.5);
        assert_eq!(ev("-x + 1", 3.0, 0.0), -2.0);
        assert_eq!(ev("x * -y", 3.0, 2.0), -6.0);
        assert_eq!(ev("2 ^ -x", 1.0, 0.0), 0.5);
        assert_eq!(ev("-(x^2)", 3.0, 0.0), -9.0);
        assert_eq!(ev("(-x)^2", 3.0, 0.0), 9.0);
        assert_eq!(ev("--x", 3.0, 0.0), 3.0);
        assert_eq!(ev(".5 + 1e-1 + 2.5E1", 0.0, 0.0), 0.5 + 0.1 + 25.0);
        assert_eq!(ev("sqrt(x)^2", 4.0, 0.0), 4.0);
        assert_eq!(ev("(x + y) * (x - y)", 3.0, 2.0), 5.0);
        assert!((ev("pi", 0.0, 0.0) - std::f64::consts::PI).abs() == 0.0);
    }

    #[test]
    fn functions_match_rust() {
        let (x, y) = (0.3f64, -0.7f64);
        let cases: &[(&str, f64)] = &[
            ("sqrt(x^2 + y^2)", (x * x + y * y).sqrt()),
            ("abs(y)", y.abs()),
            ("exp(x) + ln(2) + log(3)", x.exp() + 2f64.ln() + 3f64.ln()),
            ("log10(100)", 2.0),
            ("sin(x) * cos(y) + tan(x)", x.sin() * y.cos() + x.tan()),
            (
                "asin(x) + acos(x) + atan(y)",
                x.asin() + x.acos() + y.atan(),
            ),
            (
                "sinh(x) + cosh(y) + tanh(x)",
                x.sinh() + y.cosh() + x.tanh(),
            ),
            ("atan2(y, x)", y.atan2(x)),
            (
                "pow(x, 3) + pow(2, .5) + x^2.5",
                x.powi(3) + 2f64.powf(0.5) + x.powf(2.5),
            ),
            ("hypot(x, y)", (x * x + y * y).sqrt()),
            ("min(x, y, 0.1)", y),
            ("max(x, y, 0.1)", x),
            (
                "dcircle(x, y, 1, 2, 0.5)",
                crate::distance::dcircle(DVec2::new(x, y), DVec2::new(1.0, 2.0), 0.5),
            ),
            (
                "drectangle(x, y, -1, 1, -0.5, 0.5)",
                crate::distance::drectangle(DVec2::new(x, y), -1.0, 1.0, -0.5, 0.5),
            ),
            ("ddiff(x, y)", crate::distance::ddiff(x, y)),
            ("dunion(x, y)", crate::distance::dunion(x, y)),
            ("dintersect(x, y)", crate::distance::dintersect(x, y)),
        ];
        for (text, want) in cases {
            let got = ev(text, x, y);
            assert!(
                (got - want).abs() <= 1e-15 * want.abs().max(1.0),
                "{text}: {got} vs {want}"
            );
        }
    }

    fn error(text: &str, kind: ExprKind) -> ExprError {
        match Expression::new(text, kind) {
            Ok(_) => panic!("{text:?} should be refused"),
            Err(e) => e,
        }
    }

    #[test]
    fn mistakes_are_reported_with_their_column() {
        let d = ExprKind::Distance;
        let e = error("sqrt(sqr(x) + 1)", d);
        assert_eq!(e.to_string(), "unknown function `sqr` at column 6");
        let e = error("x + z", d);
        assert_eq!(e.column, 5);
        assert!(e.message.contains("unknown variable `z`"), "{e}");
        assert_eq!(error("(x + 1", d).to_string(), "unclosed `(` at column 1");
        assert_eq!(error("x + 1)", d).to_string(), "unmatched `)` at column 6");
        assert_eq!(error("x + * y", d).column, 5);
        assert_eq!(error("x y", d).column, 3);
        assert_eq!(error("x +", d).column, 3);
        assert_eq!(error("", d).column, 1);
        assert_eq!(
            error("2 % 3", d).to_string(),
            "unexpected character `%` at column 3"
        );
        assert_eq!(
            error("max(x)", d).to_string(),
            "`max` takes at least 2 arguments, got 1 at column 1"
        );
        assert_eq!(error("1 + atan2(x, y, 1)", d).column, 5);
        assert_eq!(error("dcircle(x, y, 0, 0)", d).column, 1);
        assert_eq!(error("sqrt()", d).column, 6);
        assert_eq!(error("max(x, )", d).column, 8);
        assert_eq!(error("(x, y)", d).column, 3);
        assert_eq!(error("()", d).column, 2);
        assert_eq!(error("sqrt + 1", d).column, 1);
        assert_eq!(error("-x^2", d).column, 1);
        assert_eq!(error("1 - -sin(x)^2", d).column, 5);
        assert_eq!(error("2^x^2", d).column, 4);
        assert_eq!(error("1e999", d).column, 1);
        // `d` belongs to size functions only.
        assert!(error("d(x, y)", d).message.contains("size function"));
        assert!(error("d + 1", d).message.contains("unknown variable"));
        assert!(Expression::size("1 + d(x, y) + d").is_ok());
    }

    #[test]
    fn size_expressions_use_the_domain_distance() {
        let disc = crate::geometry::Shape::circle([0.0, 0.0], 1.0);
        let h = Expression::size("0.1 + abs(d) + d(x + 1, y)").unwrap();
        assert!(h.uses_domain_distance());
        let p = DVec2::new(0.25, 0.5);
        let want = 0.1 + disc.distance(p).abs() + disc.distance(p + DVec2::X);
        assert_eq!(h.eval(p, Some(&disc)), want);
        let ps: Vec<DVec2> = (0..200)
            .map(|i| DVec2::new(i as f64 * 0.01 - 1.0, 0.3))
            .collect();
        let mut out = Vec::new();
        h.eval_many(&ps, &mut out, Some(&disc));
        for (p, v) in ps.iter().zip(&out) {
            assert_eq!(v.to_bits(), h.eval(*p, Some(&disc)).to_bits());
        }
    }

    #[test]
    fn batches_equal_single_points_bit_for_bit() {
        let e = Expression::distance(
            "max(max(sqrt(x^2+y^2)-1, -(sqrt((x+.4)^2+y^2)-.55)), -y) + 0*sin(x*y) + atan2(y, x)^3/100",
        )
        .unwrap();
        let ps: Vec<DVec2> = (0..1000)
            .map(|i| DVec2::new((i as f64 * 0.37).sin(), (i as f64 * 0.71).cos()))
            .collect();
        let mut out = Vec::new();
        e.eval_many(&ps, &mut out, None);
        assert_eq!(out.len(), ps.len());
        for (p, v) in ps.iter().zip(&out) {
            assert_eq!(v.to_bits(), e.eval(*p, None).to_bits(), "{p:?}");
        }
    }

    #[test]
    fn common_parts_are_shared_and_constants_folded() {
        let e = Expression::distance("sqrt(x^2 + y^2) + sqrt(x^2 + y^2) + 2*3").unwrap();
        // x, y, x², y², +, sqrt, + (shared), 6, +
        assert_eq!(e.instruction_count(), 9);
    }

    /// Random expression trees rendered with the fewest parentheses the usual rules need,
    /// with their values computed from the tree: the parser must read back the same tree.
    struct Gen(u64);

    impl Gen {
        fn u(&mut self, n: u64) -> u64 {
            // SplitMix64.
            self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
            (z ^ (z >> 31)) % n
        }

        /// (text, precedence: 1 additive, 2 multiplicative, 3 unary minus, 4 power, 5 atom,
        /// value at (x, y)).
        fn tree(&mut self, depth: u32, x: f64, y: f64) -> (String, u8, f64) {
            let paren = |(t, p, v): (String, u8, f64), min: u8| {
                if p >= min {
                    (t, v)
                } else {
                    (format!("({t})"), v)
                }
            };
            let k = if depth == 0 { self.u(3) } else { self.u(9) };
            match k {
                0 => {
                    let v = self.u(40) as f64 / 8.0;
                    (format!("{v}"), 5, v)
                }
                1 => ("x".to_owned(), 5, x),
                2 => ("y".to_owned(), 5, y),
                3 | 4 => {
                    let (a, av) = paren(self.tree(depth - 1, x, y), 1);
                    let (b, bv) = paren(self.tree(depth - 1, x, y), 2);
                    if k == 3 {
                        (format!("{a} + {b}"), 1, av + bv)
                    } else {
                        (format!("{a} - {b}"), 1, av - bv)
                    }
                }
                5 | 6 => {
                    let (a, av) = paren(self.tree(depth - 1, x, y), 2);
                    let (b, bv) = paren(self.tree(depth - 1, x, y), 3);
                    if k == 5 {
                        (format!("{a}*{b}"), 2, av * bv)
                    } else {
                        (format!("{a}/{b}"), 2, av / bv)
                    }
                }
                7 => {
                    let (a, av) = paren(self.tree(depth - 1, x, y), 5);
                    (format!("-{a}"), 3, -av)
                }
                _ => {
                    let (a, av) = paren(self.tree(depth - 1, x, y), 5);
                    let n = self.u(3) as i32 + 1;
                    (format!("{a}^{n}"), 4, av.powi(n))
                }
            }
        }
    }

    #[test]
    fn precedence_and_associativity_read_back_the_tree() {
        let mut g = Gen(42);
        let (x, y) = (0.7, -1.3);
        for _ in 0..3000 {
            let seed = g.0;
            let (text, _, want) = g.tree(5, x, y);
            let got = ev(&text, x, y);
            let close = (got - want).abs() <= 1e-9 * want.abs().max(1.0)
                || (got.is_nan() && want.is_nan())
                || (got.is_infinite() && got == want);
            assert!(close, "{text}: {got} vs {want} (seed {seed})");
        }
    }

    #[test]
    fn long_and_deep_expressions_are_bounded() {
        // Long but within the limits: compiles and evaluates (x + x + ... = 2000 x).
        let long = vec!["x"; 2000].join(" + ");
        assert_eq!(ev(&long, 1.0, 0.0), 2000.0);
        let deep = format!("{}x{}", "(".repeat(60), ")".repeat(60));
        assert_eq!(ev(&deep, 2.0, 0.0), 2.0);
        // Beyond them: an error, not a stack overflow.
        let too_long = vec!["x"; 3000].join(" + ");
        assert!(
            error(&too_long, ExprKind::Distance)
                .message
                .contains("too long")
        );
        let too_deep = format!("{}x{}", "sqrt(".repeat(100), ")".repeat(100));
        assert_eq!(error(&too_deep, ExprKind::Distance).column, 1 + 5 * 64);
    }

    #[test]
    fn nan_propagates_through_min_and_max() {
        assert!(ev("max(0/0, 1)", 0.0, 0.0).is_nan());
        assert!(ev("min(1, 0/0)", 0.0, 0.0).is_nan());
        assert!(ev("ddiff(1, 0/0)", 0.0, 0.0).is_nan());
    }

    #[test]
    fn serde_uses_the_text() {
        let e = Expression::distance("x + 1").unwrap();
        let s = ron::to_string(&e).unwrap();
        assert_eq!(s, "\"x + 1\"");
        let back: Expression = ron::from_str(&s).unwrap();
        assert_eq!(back, e);
        assert!(ron::from_str::<Expression>("\"sqr(x)\"").is_err());
        assert_eq!(take_last_error().map(|e| e.column), Some(1));
    }
}
