//! The tokens of Autolev: names (case-insensitive, kept as written),
//! numbers, punctuation, and the end of each statement (a newline, unless
//! the line is continued with `&`: a statement never runs on silently, so
//! an unclosed bracket is reported on its own line). `%` starts a comment
//! that runs to the end of the line.

use super::error::{AutolevError, ErrorKind, Span};

/// One token (a name borrows its text from the source: tokens are `Copy`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Tok<'s> {
    /// A name: a letter, then letters, digits or `_`.
    Ident(&'s str),
    /// A number (integer, decimal or with an exponent).
    Num(f64),
    /// `0>`, the zero vector.
    ZeroVec,
    /// `1>>`, the unit dyadic.
    UnitDyadic,
    /// One of `( ) [ ] { } , ; : = + - * / ^ ' > .` or a compound
    /// assignment `+= -= := *= /= ^=`.
    Punct(&'static str),
    /// The end of a statement.
    End,
}

/// A token and where it is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Token<'s> {
    /// The token.
    pub tok: Tok<'s>,
    /// Where.
    pub span: Span,
}

/// Splits `src` into tokens; the last is always [`Tok::End`].
pub fn lex(src: &str) -> Result<Vec<Token<'_>>, AutolevError> {
    let b = src.as_bytes();
    // about one token in two bytes of a model file (`E5 = E4*0.5 +
    // SIN(Q5)...` is 2.2 bytes a token): one allocation, not a dozen
    // doublings of a vector of a megabyte (reserved up to the 1 M tokens
    // of a 4 MiB file at four bytes a token, as before)
    let mut out: Vec<Token> = Vec::with_capacity((src.len() / 2 + 1).min(1 << 20));
    let (mut i, mut line, mut line_start) = (0usize, 1usize, 0usize);
    // every byte before a token on its line is ASCII (anything else is an
    // error at once, and comments run to the end of the line), so the
    // column in characters is the byte offset in the line
    let col_of = |start: usize, line_start: usize| start - line_start + 1;
    while i < b.len() {
        let c = b[i];
        let start = i;
        let span = |end: usize| Span {
            line,
            col: col_of(start, line_start),
            start,
            end,
        };
        match c {
            b'\n' => {
                if !matches!(out.last(), Some(Token { tok: Tok::End, .. }) | None) {
                    out.push(Token {
                        tok: Tok::End,
                        span: span(i + 1),
                    });
                }
                i += 1;
                line += 1;
                line_start = i;
            }
            b' ' | b'\t' | b'\r' => i += 1,
            b'%' => {
                while i < b.len() && b[i] != b'\n' {
                    i += 1;
                }
            }
            b'&' => {
                // continuation: skip to the end of this line and past its newline
                i += 1;
                while i < b.len() && matches!(b[i], b' ' | b'\t' | b'\r') {
                    i += 1;
                }
                if i < b.len() && b[i] == b'%' {
                    while i < b.len() && b[i] != b'\n' {
                        i += 1;
                    }
                }
                if i < b.len() && b[i] == b'\n' {
                    i += 1;
                    line += 1;
                    line_start = i;
                }
            }
            b'0'..=b'9' | b'.' => {
                if c == b'0'
                    && b.get(i + 1) == Some(&b'>')
                    && b.get(i + 2).is_none_or(|d| *d != b'>')
                {
                    out.push(Token {
                        tok: Tok::ZeroVec,
                        span: span(i + 2),
                    });
                    i += 2;
                    continue;
                }
                if c == b'1' && b.get(i + 1) == Some(&b'>') && b.get(i + 2) == Some(&b'>') {
                    out.push(Token {
                        tok: Tok::UnitDyadic,
                        span: span(i + 3),
                    });
                    i += 3;
                    continue;
                }
                let mut j = i;
                while j < b.len() && b[j].is_ascii_digit() {
                    j += 1;
                }
                if j < b.len() && b[j] == b'.' {
                    j += 1;
                    while j < b.len() && b[j].is_ascii_digit() {
                        j += 1;
                    }
                }
                if j == i + 1 && c == b'.' {
                    // a dot that starts no number (file names: `x.c`)
                    out.push(Token {
                        tok: Tok::Punct("."),
                        span: span(j),
                    });
                    i = j;
                    continue;
                }
                // exponent: E, optional sign, digits
                if j < b.len() && (b[j] == b'e' || b[j] == b'E') {
                    let mut k = j + 1;
                    if k < b.len() && (b[k] == b'-' || b[k] == b'+') {
                        k += 1;
                    }
                    if k < b.len() && b[k].is_ascii_digit() {
                        while k < b.len() && b[k].is_ascii_digit() {
                            k += 1;
                        }
                        j = k;
                    }
                }
                let text = &src[i..j];
                let v: f64 = text.parse().map_err(|_| {
                    AutolevError::new(
                        ErrorKind::Lex,
                        format!("`{text}` is not a number"),
                        src,
                        span(j),
                        span(j),
                    )
                })?;
                out.push(Token {
                    tok: Tok::Num(v),
                    span: span(j),
                });
                i = j;
            }
            c if c.is_ascii_alphabetic() => {
                let mut j = i;
                while j < b.len() && (b[j].is_ascii_alphanumeric() || b[j] == b'_') {
                    j += 1;
                }
                out.push(Token {
                    tok: Tok::Ident(&src[i..j]),
                    span: span(j),
                });
                i = j;
            }
            _ => {
                // punctuation, matched on bytes (a compound assignment
                // first): no string comparisons
                let next = b.get(i + 1).copied();
                let compound = match (c, next) {
                    (b'+', Some(b'=')) => Some("+="),
                    (b'-', Some(b'=')) => Some("-="),
                    (b':', Some(b'=')) => Some(":="),
                    (b'*', Some(b'=')) => Some("*="),
                    (b'/', Some(b'=')) => Some("/="),
                    (b'^', Some(b'=')) => Some("^="),
                    _ => None,
                };
                if let Some(p) = compound {
                    out.push(Token {
                        tok: Tok::Punct(p),
                        span: span(i + 2),
                    });
                    i += 2;
                    continue;
                }
                let single = match c {
                    b'(' => Some("("),
                    b')' => Some(")"),
                    b'[' => Some("["),
                    b']' => Some("]"),
                    b'{' => Some("{"),
                    b'}' => Some("}"),
                    b',' => Some(","),
                    b';' => Some(";"),
                    b':' => Some(":"),
                    b'=' => Some("="),
                    b'+' => Some("+"),
                    b'-' => Some("-"),
                    b'*' => Some("*"),
                    b'/' => Some("/"),
                    b'^' => Some("^"),
                    b'\'' => Some("'"),
                    b'>' => Some(">"),
                    _ => None,
                };
                match single {
                    Some(p) => {
                        out.push(Token {
                            tok: Tok::Punct(p),
                            span: span(i + 1),
                        });
                        i += 1;
                    }
                    None => {
                        let ch = src[i..].chars().next().unwrap_or('\0');
                        return Err(AutolevError::new(
                            ErrorKind::Lex,
                            format!("unexpected character `{}`", ch.escape_debug()),
                            src,
                            span(i + ch.len_utf8()),
                            span(i + ch.len_utf8()),
                        ));
                    }
                }
            }
        }
    }
    let end = Span {
        line,
        col: col_of(b.len(), line_start),
        start: b.len(),
        end: b.len(),
    };
    if !matches!(out.last(), Some(Token { tok: Tok::End, .. }) | None) {
        out.push(Token {
            tok: Tok::End,
            span: end,
        });
    }
    if out.is_empty() {
        out.push(Token {
            tok: Tok::End,
            span: end,
        });
    }
    Ok(out)
}
