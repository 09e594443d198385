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
        Self::at_line(path, text, comment, 1)
    }

    /// Tokens of `text`, a part of a file that starts at line `first_line`.
    pub fn at_line(
        path: &'a Path,
        text: &'a str,
        comment: Option<char>,
        first_line: usize,
    ) -> Self {
        Tokens {
            path,
            text,
            pos: 0,
            line: first_line,
            token_line: first_line,
            comment,
        }
    }

    /// The reading position, to go back to with [`Tokens::restore`].
    pub fn save(&self) -> (usize, usize, usize) {
        (self.pos, self.line, self.token_line)
    }

    /// Goes back to a position from [`Tokens::save`].
    pub fn restore(&mut self, state: (usize, usize, usize)) {
        (self.pos, self.line, self.token_line) = state;
    }

    /// A capacity for `n` items of `tokens_per_item` tokens each, as declared by the file,
    /// capped by what the rest of the text can hold (a token and its separator take at least
    /// two bytes): a declared count never allocates more than the input could fill.
    pub fn capacity(&self, n: usize, tokens_per_item: usize) -> usize {
        let rest = self.text.len().saturating_sub(self.pos);
        n.min(rest / (2 * tokens_per_item.max(1)) + 1)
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

    /// The whole next line (after the current one), trimmed; `None` at the end of the file.
    pub fn next_line(&mut self) -> Option<&'a str> {
        let bytes = self.text.as_bytes();
        while self.pos < bytes.len() && bytes[self.pos] != b'\n' {
            self.pos += 1;
        }
        if self.pos >= bytes.len() {
            return None;
        }
        self.pos += 1;
        self.line += 1;
        self.token_line = self.line;
        Some(self.rest_of_line())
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
