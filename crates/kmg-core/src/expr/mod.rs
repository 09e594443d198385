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
use std::fmt;
use std::sync::Arc;

use glam::DVec2;
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use thiserror::Error;

use crate::distance::Distance;

mod bridge;
mod lex;
mod machine;
#[cfg(test)]
mod tests;

use bridge::compile;
use machine::Program;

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
