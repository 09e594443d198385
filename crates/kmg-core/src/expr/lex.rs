//! The checking lexer: the text's tokens, the functions and their arities, and the rewrite that
//! exmex reads (numbers as named constants, `d(px, py)` as a call), with mistakes at their column.

use super::{ExprError, ExprKind, err};

// ---------------------------------------------------------------------------------------------
// Functions

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(super) enum Func {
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
pub(super) const FUNCS: &[(&str, Func, usize, usize)] = &[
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

pub(super) fn lookup_func(name: &str, kind: ExprKind) -> Option<(Func, usize, usize)> {
    FUNCS
        .iter()
        .find(|f| f.0 == name && (f.1 != Func::D || kind == ExprKind::Size))
        .map(|f| (f.1, f.2, f.3))
}

// ---------------------------------------------------------------------------------------------
// Lexer and checker

#[derive(Clone, Debug, PartialEq)]
pub(super) enum Tok {
    Num(f64),
    Ident(String),
    Op(char),
    Open,
    Close,
    Comma,
}

pub(super) fn lex(text: &str) -> Result<Vec<(Tok, usize)>, ExprError> {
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
pub(super) struct Frame {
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

pub(super) fn describe(t: &Tok) -> String {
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
pub(super) struct Checked {
    pub(super) text: String,
    pub(super) numbers: Vec<f64>,
}

/// Longest expression accepted, in symbols (numbers, names, operators, parentheses).
pub(super) const MAX_TOKENS: usize = 4096;
/// Deepest nesting of parentheses accepted.
pub(super) const MAX_DEPTH: usize = 64;

pub(super) fn check_and_rewrite(text: &str, kind: ExprKind) -> Result<Checked, ExprError> {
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
