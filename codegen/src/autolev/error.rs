//! The reader's error: where (line, column, the statement) and what.

use std::fmt;

/// A place in the source: 1-based line and column (in characters) and the
/// byte range of the token or statement it names.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Span {
    /// 1-based line.
    pub line: usize,
    /// 1-based column, in characters.
    pub col: usize,
    /// Byte offset of the start.
    pub start: usize,
    /// Byte offset one past the end.
    pub end: usize,
}

impl Span {
    /// The span from the start of `self` to the end of `other`.
    pub fn to(self, other: Span) -> Span {
        Span {
            end: other.end.max(self.end),
            ..self
        }
    }
}

/// What kind of mistake an [`AutolevError`] reports.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum ErrorKind {
    /// A character or token the lexer does not know.
    Lex,
    /// The statement does not follow the grammar.
    Syntax,
    /// A name that is not declared (with the nearest declared name, if any).
    UnknownName {
        /// The name as written.
        name: String,
        /// The nearest declared name (edit distance), if one is close.
        suggestion: Option<String>,
    },
    /// A function or command given the wrong number of arguments.
    Arity,
    /// A valid statement the reader does not support (rather than build a
    /// different model).
    Unsupported,
    /// A statement that is well formed but wrong for its values (types,
    /// frames, shapes).
    Semantic,
    /// Kane's method or the model builder refused the system.
    Model,
    /// The input is too large or too deeply nested.
    Limit,
}

/// The details of an [`AutolevError`].
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ErrorData {
    /// What kind of error.
    pub kind: ErrorKind,
    /// The message (without the location).
    pub message: String,
    /// 1-based line.
    pub line: usize,
    /// 1-based column (characters).
    pub col: usize,
    /// The source line the error is on (without its newline).
    pub source_line: String,
    /// The statement's text (possibly spanning continued lines).
    pub statement: String,
}

/// An error reading an Autolev file: its [`Display`](fmt::Display) is
/// `line:col: message`, then the source line and a caret under the place.
/// (Boxed, so that results stay small.)
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub struct AutolevError(pub Box<ErrorData>);

impl std::ops::Deref for AutolevError {
    type Target = ErrorData;
    fn deref(&self) -> &ErrorData {
        &self.0
    }
}

impl fmt::Display for AutolevError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "{}:{}: {}", self.line, self.col, self.message)?;
        writeln!(f, "{}", self.source_line)?;
        // the caret under the column; tabs kept so it lines up
        let pad: String = self
            .source_line
            .chars()
            .take(self.col.saturating_sub(1))
            .map(|c| if c == '\t' { '\t' } else { ' ' })
            .collect();
        write!(f, "{pad}^")
    }
}

impl AutolevError {
    /// An error of `kind` at `at` in `src`, inside the statement `stmt`.
    pub(crate) fn new(
        kind: ErrorKind,
        message: impl Into<String>,
        src: &str,
        at: Span,
        stmt: Span,
    ) -> AutolevError {
        let mut a = at.start.min(src.len());
        while !src.is_char_boundary(a) {
            a -= 1;
        }
        let line_start = src[..a].rfind('\n').map_or(0, |i| i + 1);
        let line_end = src[line_start..]
            .find('\n')
            .map_or(src.len(), |i| line_start + i);
        let source_line = src[line_start..line_end].trim_end_matches('\r').to_string();
        let s0 = stmt.start.min(src.len());
        let s1 = stmt.end.clamp(s0, src.len());
        AutolevError(Box::new(ErrorData {
            kind,
            message: message.into(),
            line: at.line.max(1),
            col: at.col.max(1),
            source_line,
            statement: src.get(s0..s1).unwrap_or("").trim().to_string(),
        }))
    }
}

/// Levenshtein distance between two strings (case-insensitive), for the
/// "did you mean" of an unknown name.
pub(crate) fn edit_distance(a: &str, b: &str) -> usize {
    let a: Vec<char> = a.to_ascii_uppercase().chars().collect();
    let b: Vec<char> = b.to_ascii_uppercase().chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    let mut cur = vec![0; b.len() + 1];
    for i in 1..=a.len() {
        cur[0] = i;
        for j in 1..=b.len() {
            let sub = prev[j - 1] + usize::from(a[i - 1] != b[j - 1]);
            cur[j] = sub.min(prev[j] + 1).min(cur[j - 1] + 1);
        }
        std::mem::swap(&mut prev, &mut cur);
    }
    prev[b.len()]
}

/// The nearest of `names` to `name` within a distance that makes sense for
/// its length (ties: the first in `names`' order, which callers sort).
pub(crate) fn nearest<'a>(name: &str, names: impl Iterator<Item = &'a str>) -> Option<String> {
    let limit = (name.chars().count() / 3).clamp(1, 3);
    let mut best: Option<(usize, &str)> = None;
    for n in names {
        let d = edit_distance(name, n);
        if d <= limit && best.is_none_or(|(bd, _)| d < bd) {
            best = Some((d, n));
        }
    }
    best.map(|(_, n)| n.to_string())
}
