//! The set formula of a drawing, as in MATLAB's pdetool: labels combined with `+` (union),
//! `*` (intersection) and `-` (difference), parentheses for grouping.
//!
//! `-` binds tighter than `+` and `*`, which bind equally; all three group from the left:
//! `R1 + C1 - C2` is `R1 + (C1 - C2)`, `R1 - C1 - C2` is `(R1 - C1) - C2` and
//! `R1 * R2 + C1` is `(R1 * R2) + C1`.
//!
//! ```
//! use kmg_core::drawing::formula::{self, Formula};
//! let f = formula::parse("R1 + C1 - C2", &["R1", "C1", "C2"]).unwrap();
//! assert_eq!(
//!     f,
//!     Formula::Union(vec![
//!         Formula::Label("R1".into()),
//!         Formula::Difference(
//!             Box::new(Formula::Label("C1".into())),
//!             Box::new(Formula::Label("C2".into())),
//!         ),
//!     ])
//! );
//! let e = formula::parse("R1 + (C1", &["R1", "C1"]).unwrap_err();
//! assert_eq!(e.column, 6);
//! ```

use std::fmt;

use thiserror::Error;

/// A parsed set formula.
#[derive(Clone, Debug, PartialEq)]
pub enum Formula {
    /// One primitive, by its label.
    Label(String),
    /// The union of the operands (`+`).
    Union(Vec<Formula>),
    /// The intersection of the operands (`*`).
    Intersection(Vec<Formula>),
    /// The first minus the second (`-`).
    Difference(Box<Formula>, Box<Formula>),
}

impl Formula {
    /// Every label the formula uses, in order of first appearance.
    pub fn labels(&self) -> Vec<&str> {
        let mut out = Vec::new();
        self.collect(&mut out);
        out
    }

    fn collect<'a>(&'a self, out: &mut Vec<&'a str>) {
        match self {
            Formula::Label(l) => {
                if !out.contains(&l.as_str()) {
                    out.push(l);
                }
            }
            Formula::Union(v) | Formula::Intersection(v) => v.iter().for_each(|f| f.collect(out)),
            Formula::Difference(a, b) => {
                a.collect(out);
                b.collect(out);
            }
        }
    }
}

impl fmt::Display for Formula {
    /// Writes the formula back with parentheses only where needed.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let chain = |x: &Formula| matches!(x, Formula::Union(_) | Formula::Intersection(_));
        match self {
            Formula::Label(l) => write!(f, "{l}"),
            Formula::Union(v) | Formula::Intersection(v) => {
                let op = if matches!(self, Formula::Union(_)) {
                    " + "
                } else {
                    " * "
                };
                for (i, x) in v.iter().enumerate() {
                    if i > 0 {
                        write!(f, "{op}")?;
                    }
                    // A chain operand needs brackets, but for a first operand of the same
                    // kind (which the parser would have merged anyway).
                    let same = std::mem::discriminant(x) == std::mem::discriminant(self);
                    if chain(x) && !(i == 0 && same) {
                        write!(f, "({x})")?;
                    } else {
                        write!(f, "{x}")?;
                    }
                }
                Ok(())
            }
            Formula::Difference(a, b) => {
                if chain(a) {
                    write!(f, "({a}) - ")?;
                } else {
                    write!(f, "{a} - ")?;
                }
                if matches!(**b, Formula::Label(_)) {
                    write!(f, "{b}")
                } else {
                    write!(f, "({b})")
                }
            }
        }
    }
}

/// A mistake in a set formula, at its column (1-based, in characters).
#[derive(Clone, Debug, PartialEq, Eq, Error)]
#[error("column {column}: {message}")]
pub struct FormulaError {
    /// 1-based column of the offending character (one past the end for a formula that stops
    /// too early).
    pub column: usize,
    /// What is wrong.
    pub message: String,
}

#[derive(Clone, Debug, PartialEq)]
enum Tok {
    Label(String),
    Plus,
    Star,
    Minus,
    Open,
    Close,
}

fn describe(t: &Tok) -> String {
    match t {
        Tok::Label(l) => format!("the label {l:?}"),
        Tok::Plus => "'+'".into(),
        Tok::Star => "'*'".into(),
        Tok::Minus => "'-'".into(),
        Tok::Open => "'('".into(),
        Tok::Close => "')'".into(),
    }
}

fn lex(text: &str) -> Result<(Vec<(Tok, usize)>, usize), FormulaError> {
    let chars: Vec<char> = text.chars().collect();
    let mut out = Vec::new();
    let mut i = 0;
    while i < chars.len() {
        let c = chars[i];
        let col = i + 1;
        let tok = match c {
            ' ' | '\t' | '\n' | '\r' => {
                i += 1;
                continue;
            }
            '+' => Tok::Plus,
            '*' => Tok::Star,
            '-' => Tok::Minus,
            '(' => Tok::Open,
            ')' => Tok::Close,
            c if c.is_ascii_alphabetic() || c == '_' => {
                let start = i;
                while i < chars.len() && (chars[i].is_ascii_alphanumeric() || chars[i] == '_') {
                    i += 1;
                }
                out.push((Tok::Label(chars[start..i].iter().collect()), col));
                continue;
            }
            other => {
                return Err(FormulaError {
                    column: col,
                    message: format!(
                        "unexpected character {other:?}; a formula has labels, + (union), * (intersection), - (difference) and parentheses"
                    ),
                });
            }
        };
        out.push((tok, col));
        i += 1;
    }
    Ok((out, chars.len() + 1))
}

struct Parser<'a> {
    toks: Vec<(Tok, usize)>,
    at: usize,
    end: usize,
    labels: &'a [&'a str],
    /// Columns of the open parentheses not yet closed.
    open: Vec<usize>,
}

impl Parser<'_> {
    fn peek(&self) -> Option<&(Tok, usize)> {
        self.toks.get(self.at)
    }

    fn expr(&mut self) -> Result<Formula, FormulaError> {
        let mut left = self.term()?;
        while let Some((t, _)) = self.peek() {
            let union = match t {
                Tok::Plus => true,
                Tok::Star => false,
                _ => break,
            };
            self.at += 1;
            let right = self.term()?;
            left = match (left, union) {
                (Formula::Union(mut v), true) => {
                    v.push(right);
                    Formula::Union(v)
                }
                (Formula::Intersection(mut v), false) => {
                    v.push(right);
                    Formula::Intersection(v)
                }
                (l, true) => Formula::Union(vec![l, right]),
                (l, false) => Formula::Intersection(vec![l, right]),
            };
        }
        Ok(left)
    }

    fn term(&mut self) -> Result<Formula, FormulaError> {
        let mut left = self.atom()?;
        while let Some((Tok::Minus, _)) = self.peek() {
            self.at += 1;
            let right = self.atom()?;
            left = Formula::Difference(Box::new(left), Box::new(right));
        }
        Ok(left)
    }

    fn atom(&mut self) -> Result<Formula, FormulaError> {
        let Some((tok, col)) = self.peek().cloned() else {
            return Err(FormulaError {
                column: self.end,
                message: "the formula ends where a label or '(' is expected".into(),
            });
        };
        self.at += 1;
        match tok {
            Tok::Label(l) => {
                if !self.labels.contains(&l.as_str()) {
                    let known = if self.labels.is_empty() {
                        "the drawing has no primitives".to_owned()
                    } else {
                        format!("the labels are {}", self.labels.join(", "))
                    };
                    return Err(FormulaError {
                        column: col,
                        message: format!("unknown label {l:?}; {known}"),
                    });
                }
                Ok(Formula::Label(l))
            }
            Tok::Open => {
                self.open.push(col);
                let inner = self.expr()?;
                match self.peek() {
                    Some((Tok::Close, _)) => {
                        self.at += 1;
                        self.open.pop();
                        Ok(inner)
                    }
                    Some((t, c)) => Err(FormulaError {
                        column: *c,
                        message: format!("expected an operator or ')', found {}", describe(t)),
                    }),
                    None => Err(FormulaError {
                        column: col,
                        message: "this '(' is never closed".into(),
                    }),
                }
            }
            Tok::Close => Err(FormulaError {
                column: col,
                message: if self.open.is_empty() {
                    "')' without a matching '('".into()
                } else {
                    "empty parentheses or a missing operand before ')'".into()
                },
            }),
            t => Err(FormulaError {
                column: col,
                message: format!("expected a label or '(', found {}", describe(&t)),
            }),
        }
    }
}

/// Parses `text` against the drawing's `labels`. An empty (or blank) formula is an error
/// here; [`crate::drawing::Drawing`] treats it as the union of all primitives.
pub fn parse(text: &str, labels: &[&str]) -> Result<Formula, FormulaError> {
    let (toks, end) = lex(text)?;
    if toks.is_empty() {
        return Err(FormulaError {
            column: 1,
            message: "the formula is empty".into(),
        });
    }
    let mut p = Parser {
        toks,
        at: 0,
        end,
        labels,
        open: Vec::new(),
    };
    let f = p.expr()?;
    if let Some((t, c)) = p.peek() {
        let message = match t {
            Tok::Close => "')' without a matching '('".to_owned(),
            t => format!("expected an operator (+, *, -), found {}", describe(t)),
        };
        return Err(FormulaError {
            column: *c,
            message,
        });
    }
    Ok(f)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn l(s: &str) -> Formula {
        Formula::Label(s.into())
    }

    const LABELS: &[&str] = &["R1", "R2", "C1", "C2", "SQ1"];

    #[test]
    fn display_round_trips() {
        for text in [
            "R1 + C1 - C2",
            "(R1 + C1) - C2",
            "R1 - C1 - C2",
            "R1 - (C1 - C2)",
            "R1 * R2 + C1",
            "R1 * (R2 + C1)",
            "(R1 + R2) * (C1 + C2) - SQ1",
            "R1 - (C1 + C2)",
            "R1 - C1 * R2",
        ] {
            let f = parse(text, LABELS).unwrap();
            let back = f.to_string();
            assert_eq!(parse(&back, LABELS).unwrap(), f, "{text} -> {back}");
        }
        assert_eq!(
            parse("R1 - C1 * R2", LABELS).unwrap(),
            Formula::Intersection(vec![
                Formula::Difference(Box::new(l("R1")), Box::new(l("C1"))),
                l("R2")
            ])
        );
    }
}
