//! A white-space tokenizer that knows line numbers, for the text formats.

use std::path::Path;
use std::str::FromStr;

use super::IoError;

/// Tokens of a text file, with the line of the last token read.
pub(crate) struct Tokens<'a> {
    path: &'a Path,
    text: &'a str,
    pos: usize,
    line: usize,
    /// Line of the last token returned.
    token_line: usize,
    comment: Option<char>,
}

impl<'a> Tokens<'a> {
    /// Tokens of `text`; `comment` starts a comment that runs to the end of the line.
    pub fn new(path: &'a Path, text: &'a str, comment: Option<char>) -> Self {
        Tokens {
            path,
            text,
            pos: 0,
            line: 1,
            token_line: 1,
            comment,
        }
    }

    /// The line of the last token read (1-based).
    #[allow(dead_code)] // used by the Triangle reader (next commit)
    pub fn current_line(&self) -> usize {
        self.token_line
    }

    /// A parse error at the last token's line.
    pub fn error(&self, what: impl Into<String>) -> IoError {
        IoError::parse(self.path, self.token_line, what)
    }

    fn skip_space(&mut self) {
        let bytes = self.text.as_bytes();
        while self.pos < bytes.len() {
            let c = bytes[self.pos];
            if c == b'\n' {
                self.line += 1;
                self.pos += 1;
            } else if c.is_ascii_whitespace() {
                self.pos += 1;
            } else if self.comment.is_some_and(|cc| c == cc as u8) {
                while self.pos < bytes.len() && bytes[self.pos] != b'\n' {
                    self.pos += 1;
                }
            } else {
                break;
            }
        }
    }

    /// The next token, or `None` at the end.
    pub fn try_next(&mut self) -> Option<&'a str> {
        self.skip_space();
        let bytes = self.text.as_bytes();
        if self.pos >= bytes.len() {
            self.token_line = self.line;
            return None;
        }
        let start = self.pos;
        while self.pos < bytes.len() && !bytes[self.pos].is_ascii_whitespace() {
            self.pos += 1;
        }
        self.token_line = self.line;
        Some(&self.text[start..self.pos])
    }

    /// The next token; an error at the end of the file.
    pub fn next(&mut self, what: &str) -> Result<&'a str, IoError> {
        self.try_next()
            .ok_or_else(|| self.error(format!("unexpected end of file: expected {what}")))
    }

    /// The next token parsed as `T`.
    pub fn parse<T: FromStr>(&mut self, what: &str) -> Result<T, IoError> {
        let tok = self.next(what)?;
        tok.parse()
            .map_err(|_| self.error(format!("expected {what}, found {tok:?}")))
    }

    /// The next token as a finite number.
    pub fn float(&mut self, what: &str) -> Result<f64, IoError> {
        let x: f64 = self.parse(what)?;
        if x.is_finite() {
            Ok(x)
        } else {
            Err(self.error(format!("{what} is not finite: {x}")))
        }
    }

    /// The next token, which must be `word`.
    pub fn expect(&mut self, word: &str) -> Result<(), IoError> {
        let tok = self.next(word)?;
        if tok == word {
            Ok(())
        } else {
            Err(self.error(format!("expected {word}, found {tok:?}")))
        }
    }

    /// The rest of the current line (after the last token), trimmed; moves to the next line.
    pub fn rest_of_line(&mut self) -> &'a str {
        let bytes = self.text.as_bytes();
        let start = self.pos;
        while self.pos < bytes.len() && bytes[self.pos] != b'\n' {
            self.pos += 1;
        }
        self.text[start..self.pos].trim()
    }

    /// Skips tokens until `word` (inclusive); an error naming `section` if the file ends.
    pub fn skip_to(&mut self, word: &str, section: &str) -> Result<(), IoError> {
        loop {
            match self.try_next() {
                Some(t) if t == word => return Ok(()),
                Some(_) => {}
                None => {
                    return Err(
                        self.error(format!("unexpected end of file: {section} has no {word}"))
                    );
                }
            }
        }
    }
}

/// A 1-based index from a file made 0-based, checked against `count`.
#[allow(dead_code)] // used by the Triangle reader (next commit)
pub(crate) fn one_based(
    tokens: &Tokens<'_>,
    v: i64,
    count: usize,
    what: &str,
) -> Result<u32, IoError> {
    if v < 1 || v as u64 > count as u64 {
        Err(tokens.error(format!("{what} {v} is out of range 1..={count}")))
    } else {
        Ok((v - 1) as u32)
    }
}
