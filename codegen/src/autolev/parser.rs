//! The statements of an Autolev file as a tree with spans.
//!
//! Written by hand rather than generated (SymPy's reader uses ANTLR, and no
//! maintained Rust crate parses Autolev): every node keeps its span for
//! messages with a caret, keywords are recognised case-insensitively in
//! context (so `MASS A = M` is a declaration but `MASS(P)` a function), the
//! messages can say what was expected, and recursion is bounded
//! ([`MAX_DEPTH`]) so that deep nesting is an error, not a stack overflow.

use super::error::{AutolevError, ErrorKind, Span};
use super::lexer::{Tok, Token};
use rustc_hash::FxHashMap;
use std::rc::Rc;

/// Deepest nesting of expressions the parser accepts.
pub const MAX_DEPTH: usize = 200;

/// A name as written, with its span.
#[derive(Clone, Debug, PartialEq)]
pub struct Name {
    /// As written (identifiers are compared upper-cased). Shared: a file
    /// names the same few things thousands of times, and the parser keeps
    /// one copy of each spelling.
    pub text: Rc<str>,
    /// Where.
    pub span: Span,
    /// `text` upper-cased (how Autolev compares names), made once per
    /// spelling.
    upper: Rc<str>,
}

impl Name {
    /// The name `text` at `at`.
    pub fn new(text: impl Into<Rc<str>>, span: Span) -> Name {
        let text: Rc<str> = text.into();
        let upper = if text.bytes().any(|c| c.is_ascii_lowercase()) {
            text.to_ascii_uppercase().into()
        } else {
            text.clone()
        };
        Name { text, span, upper }
    }

    /// The name upper-cased (how Autolev compares names).
    pub fn key(&self) -> String {
        self.upper.to_string()
    }

    /// The name upper-cased, borrowed (no allocation).
    pub fn upper(&self) -> &str {
        &self.upper
    }

    /// The name upper-cased, shared (no allocation).
    pub fn upper_rc(&self) -> Rc<str> {
        self.upper.clone()
    }
}

/// Binary operators.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BinOp {
    /// `+`
    Add,
    /// `-`
    Sub,
    /// `*`
    Mul,
    /// `/`
    Div,
    /// `^`
    Pow,
}

/// An expression.
#[derive(Clone, Debug, PartialEq)]
pub struct Expr {
    /// What it is.
    pub kind: ExprKind,
    /// Where.
    pub span: Span,
}

/// The kinds of expression.
#[derive(Clone, Debug, PartialEq)]
pub enum ExprKind {
    /// A number.
    Num(f64),
    /// A name with `primes` time derivatives (`Q1''`).
    Name(Name, usize),
    /// A vector name (`N1>`, `P_O_P>`).
    Vector(Name),
    /// A dyadic name (`I_A_O>>`).
    Dyadic(Name),
    /// `0>`.
    ZeroVec,
    /// `1>>`.
    UnitDyadic,
    /// `F(args)`.
    Call(Name, Vec<Expr>),
    /// `M[i]` or `M[i, j]` (args may be `Q1'` in `CONSTRAIN(D[Q1'])`).
    Index(Name, Vec<Expr>),
    /// `[a, b; c, d]`: rows.
    Matrix(Vec<Vec<Expr>>),
    /// `-a`.
    Neg(Box<Expr>),
    /// `a ^ b` (the only binary operator kept as a pair).
    Bin(BinOp, Box<Expr>, Box<Expr>),
    /// `a op b op c ...`, left to right, all `+`/`-` or all `*`/`/`: kept
    /// flat, so that a long sum is not a deep tree (the tree's height is
    /// bounded by [`MAX_DEPTH`], and so is every recursion over it). The
    /// operands in order (at least two) with the operator before each; the
    /// first's is `+` in a sum, `*` in a product (one allocation a chain).
    Chain(Vec<(BinOp, Expr)>),
}

/// A declared name: `Q{3}'`, `L{1:3}`, `S2+`, `F = 3`.
#[derive(Clone, Debug, PartialEq)]
pub struct DeclItem {
    /// The name.
    pub name: Name,
    /// Index ranges from `{n}`, `{a:b}`, `{a:b, c:d}` or `{n, m}`, each
    /// `(first, last)` inclusive.
    pub ranges: Vec<(i64, i64)>,
    /// `+` or `-` after the name (a sign declaration).
    pub sign: Option<char>,
    /// Primes after the name (derivatives declared).
    pub primes: usize,
    /// `= value`.
    pub value: Option<Expr>,
}

/// What an assignment assigns to.
#[derive(Clone, Debug, PartialEq)]
pub enum Target {
    /// `X` or `X'` (primes).
    Name(Name, usize),
    /// `V>` (1 `>`) or `D>>` (2).
    Vector(Name, usize),
    /// `M[i]`, `M[i, j]`.
    Index(Name, Vec<Expr>),
}

/// A unit after an `INPUT` or `OUTPUT` value: `DEG`, `DEG/SEC`,
/// `M/SEC^2`, `KG*M^2`, as (name, exponent) parts.
#[derive(Clone, Debug, PartialEq)]
pub struct Unit {
    /// The parts with their exponents (negative after `/`).
    pub parts: Vec<(Name, i32)>,
}

/// One statement.
#[derive(Clone, Debug, PartialEq)]
pub struct Stmt {
    /// What it is.
    pub kind: StmtKind,
    /// Where (the whole statement).
    pub span: Span,
}

/// The kinds of statement.
#[derive(Clone, Debug, PartialEq)]
pub enum StmtKind {
    /// A declaration: the keyword (upper-cased, singular forms accepted),
    /// primes after it (`MOTIONVARIABLES'`), the items.
    Decl(Name, usize, Vec<DeclItem>),
    /// `MASS A = MA, B = MB`.
    Mass(Vec<(Name, Expr)>),
    /// `INERTIA A(O), IXX, IYY, IZZ[, IXY, IYZ, IZX]`.
    Inertia(Name, Option<Name>, Vec<Expr>),
    /// `X = e`, `V> = e`, `M[i] = e`, with the operator (`=`, `+=`, ...).
    Assign(Target, &'static str, Expr),
    /// A command: `SIMPROT(N, A, 3, Q)`.
    Call(Expr),
    /// `INPUT X = 1 DEG, ...`: name, primes, value, unit.
    Input(Vec<(Name, usize, Expr, Option<Unit>)>),
    /// `OUTPUT X DEG, ...`.
    Output(Vec<(Expr, Option<Unit>)>),
    /// `UNITSYSTEM KG, METER, SEC`.
    UnitSystem(Vec<Name>),
    /// A setting or command word and the rest of the statement, not
    /// parsed (`AUTOZ ON`, `CODE DYNAMICS() x.c`, `SAVE X.ALL`).
    Word(Name, String),
}

const DECLS: [&str; 20] = [
    "NEWTONIAN",
    "FRAMES",
    "FRAME",
    "BODIES",
    "BODY",
    "PARTICLES",
    "PARTICLE",
    "POINTS",
    "POINT",
    "CONSTANTS",
    "CONSTANT",
    "SPECIFIEDS",
    "SPECIFIED",
    "IMAGINARY",
    "VARIABLES",
    "VARIABLE",
    "MOTIONVARIABLES",
    "MOTIONVARIABLE",
    "VARIABLES'",
    "MOTIONVARIABLES'",
];

/// Commands whose rest is kept as text (code generation, files, display).
const WORDS: [&str; 4] = ["CODE", "SAVE", "ENCODE", "PAUSE"];

struct Parser<'a> {
    src: &'a str,
    toks: &'a [Token<'a>],
    pos: usize,
    depth: usize,
    stmt_start: Span,
    /// One shared copy of each spelling of a name, and of its upper-case
    /// form (looked up, never iterated).
    spellings: FxHashMap<&'a str, (Rc<str>, Rc<str>)>,
}

/// Parses the tokens of `src` into statements.
pub fn parse<'a>(src: &'a str, toks: &'a [Token<'a>]) -> Result<Vec<Stmt>, AutolevError> {
    let mut p = Parser {
        src,
        toks,
        pos: 0,
        depth: 0,
        stmt_start: Span::default(),
        spellings: FxHashMap::default(),
    };
    // one statement per end token at most: one allocation
    let mut out = Vec::with_capacity(toks.iter().filter(|t| t.tok == Tok::End).count());
    while p.pos < toks.len() {
        if p.peek() == &Tok::End {
            p.pos += 1;
            continue;
        }
        p.stmt_start = p.span();
        let s = p.stmt()?;
        if p.peek() != &Tok::End {
            return Err(p.err_here(
                ErrorKind::Syntax,
                format!("expected the end of the statement, found {}", p.describe()),
            ));
        }
        p.pos += 1;
        out.push(s);
    }
    Ok(out)
}

impl<'a> Parser<'a> {
    fn peek(&self) -> &Tok<'a> {
        self.toks.get(self.pos).map_or(&Tok::End, |t| &t.tok)
    }
    fn peek_at(&self, k: usize) -> &Tok<'a> {
        self.toks.get(self.pos + k).map_or(&Tok::End, |t| &t.tok)
    }
    fn span(&self) -> Span {
        self.toks
            .get(self.pos)
            .or(self.toks.last())
            .map_or(Span::default(), |t| t.span)
    }
    fn prev_span(&self) -> Span {
        self.toks
            .get(self.pos.saturating_sub(1))
            .map_or(Span::default(), |t| t.span)
    }
    fn describe(&self) -> String {
        match self.peek() {
            Tok::Ident(s) => format!("`{s}`"),
            Tok::Num(v) => format!("the number {v}"),
            Tok::ZeroVec => "`0>`".into(),
            Tok::UnitDyadic => "`1>>`".into(),
            Tok::Punct(p) => format!("`{p}`"),
            Tok::End => "the end of the statement".into(),
        }
    }
    fn stmt_span(&self) -> Span {
        // through the end of this statement
        let mut k = self.pos;
        while k < self.toks.len() && self.toks[k].tok != Tok::End {
            k += 1;
        }
        let end = self
            .toks
            .get(k.saturating_sub(1))
            .map_or(self.stmt_start.end, |t| t.span.end);
        Span {
            end: end.max(self.stmt_start.start),
            ..self.stmt_start
        }
    }
    fn err_at(&self, kind: ErrorKind, msg: impl Into<String>, at: Span) -> AutolevError {
        AutolevError::new(kind, msg, self.src, at, self.stmt_span())
    }
    fn err_here(&self, kind: ErrorKind, msg: impl Into<String>) -> AutolevError {
        self.err_at(kind, msg, self.span())
    }
    fn eat(&mut self, p: &str) -> bool {
        // punctuation is one or two bytes: compared without `memcmp`
        let same = |q: &str| {
            let (q, p) = (q.as_bytes(), p.as_bytes());
            q.len() == p.len() && q[0] == p[0] && (q.len() == 1 || q[1] == p[1])
        };
        if matches!(self.peek(), Tok::Punct(q) if same(q)) {
            self.pos += 1;
            true
        } else {
            false
        }
    }
    fn expect(&mut self, p: &str) -> Result<Span, AutolevError> {
        if self.eat(p) {
            Ok(self.prev_span())
        } else {
            Err(self.err_here(
                ErrorKind::Syntax,
                format!("expected `{p}`, found {}", self.describe()),
            ))
        }
    }
    fn ident(&mut self) -> Result<Name, AutolevError> {
        match *self.peek() {
            Tok::Ident(s) => {
                self.pos += 1;
                let (text, upper) = self
                    .spellings
                    .entry(s)
                    .or_insert_with(|| {
                        let text: Rc<str> = s.into();
                        // a name written in upper case is its own key
                        let upper = if s.bytes().any(|c| c.is_ascii_lowercase()) {
                            s.to_ascii_uppercase().into()
                        } else {
                            text.clone()
                        };
                        (text, upper)
                    })
                    .clone();
                Ok(Name {
                    text,
                    span: self.prev_span(),
                    upper,
                })
            }
            _ => Err(self.err_here(
                ErrorKind::Syntax,
                format!("expected a name, found {}", self.describe()),
            )),
        }
    }
    fn primes(&mut self) -> usize {
        let mut n = 0;
        while self.eat("'") {
            n += 1;
        }
        n
    }
    fn int(&mut self) -> Result<i64, AutolevError> {
        match *self.peek() {
            Tok::Num(v) if v.fract() == 0.0 && v.abs() < 1e9 => {
                self.pos += 1;
                Ok(v as i64)
            }
            _ => Err(self.err_here(
                ErrorKind::Syntax,
                format!("expected an integer, found {}", self.describe()),
            )),
        }
    }
    fn rest_text(&mut self) -> String {
        let start = self.span().start;
        let mut end = start;
        while self.peek() != &Tok::End {
            end = self.span().end;
            self.pos += 1;
        }
        self.src.get(start..end).unwrap_or("").trim().to_string()
    }

    fn stmt(&mut self) -> Result<Stmt, AutolevError> {
        let start = self.span();
        let kind = self.stmt_kind()?;
        Ok(Stmt {
            kind,
            span: start.to(self.prev_span()),
        })
    }

    fn stmt_kind(&mut self) -> Result<StmtKind, AutolevError> {
        let head = match *self.peek() {
            Tok::Ident(s) => s.to_ascii_uppercase(),
            _ => {
                return Err(self.err_here(
                    ErrorKind::Syntax,
                    format!("a statement starts with a name, found {}", self.describe()),
                ));
            }
        };
        let next = *self.peek_at(1);
        let next_is_ident = matches!(next, Tok::Ident(_));
        if DECLS.contains(&head.as_str()) && (next_is_ident || next == Tok::Punct("'")) {
            let kw = self.ident()?;
            let primes = self.primes();
            let mut items = vec![self.decl_item()?];
            while self.eat(",") {
                items.push(self.decl_item()?);
            }
            return Ok(StmtKind::Decl(kw, primes, items));
        }
        if head == "MASS" && next_is_ident {
            self.pos += 1;
            let mut items = Vec::new();
            loop {
                let n = self.ident()?;
                self.expect("=")?;
                items.push((n, self.expr()?));
                if !self.eat(",") {
                    break;
                }
            }
            return Ok(StmtKind::Mass(items));
        }
        if head == "INERTIA" && next_is_ident {
            self.pos += 1;
            let body = self.ident()?;
            let about = if self.eat("(") {
                let a = self.ident()?;
                self.expect(")")?;
                Some(a)
            } else {
                None
            };
            let mut args = Vec::new();
            while self.eat(",") {
                args.push(self.expr()?);
            }
            return Ok(StmtKind::Inertia(body, about, args));
        }
        if (head == "INPUT" || head == "INPUTS") && next_is_ident {
            self.pos += 1;
            let mut items = Vec::new();
            loop {
                let n = self.ident()?;
                let primes = self.primes();
                self.expect("=")?;
                let v = self.expr()?;
                let unit = self.unit()?;
                items.push((n, primes, v, unit));
                if !self.eat(",") {
                    break;
                }
            }
            return Ok(StmtKind::Input(items));
        }
        if head == "OUTPUT" && next != Tok::Punct("=") && next != Tok::End {
            self.pos += 1;
            let mut items = Vec::new();
            loop {
                let e = self.expr()?;
                let unit = self.unit()?;
                items.push((e, unit));
                if !self.eat(",") {
                    break;
                }
            }
            return Ok(StmtKind::Output(items));
        }
        if head == "UNITSYSTEM" && next_is_ident {
            self.pos += 1;
            let mut items = vec![self.ident()?];
            while self.eat(",") {
                items.push(self.ident()?);
            }
            return Ok(StmtKind::UnitSystem(items));
        }
        if WORDS.contains(&head.as_str()) {
            let w = self.ident()?;
            let rest = self.rest_text();
            return Ok(StmtKind::Word(w, rest));
        }
        // a setting: a name alone or followed by one word or number
        if next == Tok::End
            || (next_is_ident && self.peek_at(2) == &Tok::End)
            || (matches!(next, Tok::Num(_)) && self.peek_at(2) == &Tok::End)
        {
            let w = self.ident()?;
            let rest = self.rest_text();
            return Ok(StmtKind::Word(w, rest));
        }
        let name = self.ident()?;
        if next == Tok::Punct("(") {
            // a command, unless an assignment follows (it cannot)
            self.pos -= 1;
            let e = self.primary()?;
            return Ok(StmtKind::Call(e));
        }
        let target = if self.eat("[") {
            let args = self.args("]")?;
            Target::Index(name, args)
        } else if matches!(self.peek(), Tok::Punct(">")) {
            let mut n = 0;
            while self.eat(">") {
                n += 1;
            }
            Target::Vector(name, n)
        } else {
            let primes = self.primes();
            Target::Name(name, primes)
        };
        let op = match self.peek() {
            Tok::Punct(p @ ("=" | "+=" | "-=" | ":=" | "*=" | "/=" | "^=")) => *p,
            _ => {
                return Err(self.err_here(
                    ErrorKind::Syntax,
                    format!("expected `=` (an assignment), found {}", self.describe()),
                ));
            }
        };
        self.pos += 1;
        let value = self.expr()?;
        Ok(StmtKind::Assign(target, op, value))
    }

    fn unit(&mut self) -> Result<Option<Unit>, AutolevError> {
        if !matches!(self.peek(), Tok::Ident(_)) {
            return Ok(None);
        }
        let mut parts = Vec::new();
        let mut sign = 1;
        loop {
            let n = self.ident()?;
            let mut e = 1;
            if self.eat("^") {
                let neg = self.eat("-");
                let k = self.int()?;
                if !(1..=9).contains(&k) {
                    return Err(self.err_here(ErrorKind::Syntax, "a unit's exponent is 1 to 9"));
                }
                e = if neg { -(k as i32) } else { k as i32 };
            }
            parts.push((n, sign * e));
            if self.eat("/") {
                sign = -1;
            } else if self.eat("*") {
                // a product keeps the side it is on
            } else {
                break;
            }
        }
        Ok(Some(Unit { parts }))
    }

    fn decl_item(&mut self) -> Result<DeclItem, AutolevError> {
        let name = self.ident()?;
        let mut ranges = Vec::new();
        while self.eat("{") {
            loop {
                let a = self.int()?;
                if self.eat(":") {
                    let b = self.int()?;
                    ranges.push((a, b));
                } else {
                    ranges.push((1, a));
                }
                if !self.eat(",") {
                    break;
                }
            }
            self.expect("}")?;
        }
        let sign = if self.eat("+") {
            Some('+')
        } else if self.eat("-") {
            Some('-')
        } else {
            None
        };
        let primes = self.primes();
        let value = if self.eat("=") {
            Some(self.expr()?)
        } else {
            None
        };
        Ok(DeclItem {
            name,
            ranges,
            sign,
            primes,
            value,
        })
    }

    fn args(&mut self, close: &str) -> Result<Vec<Expr>, AutolevError> {
        if self.eat(close) {
            return Ok(Vec::new());
        }
        // allocated once for the usual one to four arguments
        let mut v = Vec::with_capacity(4);
        loop {
            v.push(self.expr()?);
            if self.eat(close) {
                return Ok(v);
            }
            if !self.eat(",") {
                return Err(self.err_here(
                    ErrorKind::Syntax,
                    format!("expected `,` or `{close}`, found {}", self.describe()),
                ));
            }
        }
    }

    fn enter(&mut self) -> Result<(), AutolevError> {
        self.depth += 1;
        if self.depth > MAX_DEPTH {
            return Err(self.err_here(
                ErrorKind::Limit,
                format!("expression nested more than {MAX_DEPTH} deep"),
            ));
        }
        Ok(())
    }

    /// An expression: sums of products of powers.
    pub fn expr(&mut self) -> Result<Expr, AutolevError> {
        self.enter()?;
        let a = self.chain(&[("+", BinOp::Add), ("-", BinOp::Sub)], Self::term)?;
        self.depth -= 1;
        Ok(a)
    }

    fn term(&mut self) -> Result<Expr, AutolevError> {
        self.chain(&[("*", BinOp::Mul), ("/", BinOp::Div)], Self::unary)
    }

    /// `operand (op operand)*` for the operators `ops`, kept flat as one
    /// [`ExprKind::Chain`] (a long sum or product is no deep tree).
    fn chain(
        &mut self,
        ops: &[(&str, BinOp)],
        operand: fn(&mut Self) -> Result<Expr, AutolevError>,
    ) -> Result<Expr, AutolevError> {
        let a = operand(self)?;
        let Some(&(_, op)) = ops.iter().find(|(t, _)| self.eat(t)) else {
            return Ok(a);
        };
        let start = a.span;
        // most chains have two to four operands: one allocation
        let mut v = Vec::with_capacity(4);
        v.push((ops[0].1, a));
        v.push((op, operand(self)?));
        while let Some(&(_, op)) = ops.iter().find(|(t, _)| self.eat(t)) {
            v.push((op, operand(self)?));
        }
        let span = start.to(v[v.len() - 1].1.span);
        Ok(Expr {
            kind: ExprKind::Chain(v),
            span,
        })
    }

    fn unary(&mut self) -> Result<Expr, AutolevError> {
        self.enter()?;
        let start = self.span();
        let r = if self.eat("-") {
            let a = self.unary()?;
            let span = start.to(a.span);
            Expr {
                kind: ExprKind::Neg(Box::new(a)),
                span,
            }
        } else if self.eat("+") {
            self.unary()?
        } else {
            let base = self.primary()?;
            if self.eat("^") {
                let e = self.unary()?;
                let span = base.span.to(e.span);
                Expr {
                    kind: ExprKind::Bin(BinOp::Pow, Box::new(base), Box::new(e)),
                    span,
                }
            } else {
                base
            }
        };
        self.depth -= 1;
        Ok(r)
    }

    fn primary(&mut self) -> Result<Expr, AutolevError> {
        let start = self.span();
        let tok = *self.peek();
        let kind = match tok {
            Tok::Num(v) => {
                self.pos += 1;
                ExprKind::Num(v)
            }
            Tok::ZeroVec => {
                self.pos += 1;
                ExprKind::ZeroVec
            }
            Tok::UnitDyadic => {
                self.pos += 1;
                ExprKind::UnitDyadic
            }
            Tok::Punct("(") => {
                self.pos += 1;
                let e = self.expr()?;
                self.expect(")")?;
                return Ok(Expr {
                    kind: e.kind,
                    span: start.to(self.prev_span()),
                });
            }
            Tok::Punct("[") => {
                self.pos += 1;
                self.enter()?;
                let mut rows = vec![vec![self.expr()?]];
                loop {
                    if self.eat(",") {
                        let e = self.expr()?;
                        if let Some(r) = rows.last_mut() {
                            r.push(e);
                        }
                    } else if self.eat(";") {
                        rows.push(vec![self.expr()?]);
                    } else {
                        break;
                    }
                }
                self.expect("]")?;
                self.depth -= 1;
                ExprKind::Matrix(rows)
            }
            Tok::Ident(_) => {
                let name = self.ident()?;
                if self.eat("(") {
                    self.enter()?;
                    let args = self.args(")")?;
                    self.depth -= 1;
                    ExprKind::Call(name, args)
                } else if self.eat("[") {
                    self.enter()?;
                    let args = self.args("]")?;
                    self.depth -= 1;
                    ExprKind::Index(name, args)
                } else if self.eat(">") {
                    if self.eat(">") {
                        ExprKind::Dyadic(name)
                    } else {
                        ExprKind::Vector(name)
                    }
                } else if matches!(self.peek(), Tok::Punct("{")) {
                    return Err(self.err_here(
                        ErrorKind::Unsupported,
                        "index ranges `{…}` are only supported in declarations",
                    ));
                } else {
                    let p = self.primes();
                    ExprKind::Name(name, p)
                }
            }
            _ => {
                return Err(self.err_here(
                    ErrorKind::Syntax,
                    format!("expected an expression, found {}", self.describe()),
                ));
            }
        };
        Ok(Expr {
            kind,
            span: start.to(self.prev_span()),
        })
    }
}
