//! Runs the statements: declarations become symbols, frames, points and
//! bodies; assignments build expressions in one [`Graph`]; `ZERO = FR() +
//! FRSTAR()` (or `KANE()`) takes the system as it stands, and at the end of
//! the file it goes through [`crate::kane::derive`] and the
//! [`crate::model::ModelBuilder`], like the systems of [`crate::systems`].
//!
//! Time-varying names (`VARIABLES`, `MOTIONVARIABLES`, `SPECIFIED`) get one
//! symbol per derivative (`q1`, `q1_d`, `q1_dd`, ...); a time derivative
//! maps each to the next. The kinematic equations (`Q1' = U1`, or
//! `OMEGA = THETA'`) replace the coordinates' derivatives at the end; a
//! motion variable declared with two primes and no kinematic equation is a
//! coordinate whose speed is its derivative (`q1_d`).

use rustc_hash::FxHashMap;
use std::collections::BTreeMap;
use std::rc::Rc;

use super::error::{AutolevError, ErrorKind, Span, nearest};
use super::parser::{BinOp, DeclItem, Expr, ExprKind, Name, Stmt, StmtKind, Target, Unit};
use crate::expr::{Graph, Id, SymId};
use crate::frame::{Dyadic, FrameId, Frames, Vector};
use crate::kane::{self, Body, Load, System};
use crate::model::{BuildError, Domain, Model};

/// A statement the reader accepted without acting on it, and why.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Ignored {
    /// 1-based line of the statement.
    pub line: usize,
    /// The statement's text.
    pub statement: String,
    /// Why it changes nothing in the model.
    pub reason: String,
}

/// A value of the language.
#[derive(Clone, Debug)]
pub enum Value {
    /// A scalar expression.
    Scalar(Id),
    /// A vector.
    Vector(Vector),
    /// A matrix of scalars, row-major.
    Matrix {
        /// Rows.
        rows: usize,
        /// Columns.
        cols: usize,
        /// Entries, row-major.
        data: Vec<Id>,
    },
    /// A dyadic, by its matrix on one frame's basis.
    Dyadic(Dyadic),
    /// `FR() + FRSTAR()`: the equations of motion, derived at the end.
    Kane,
}

/// A table by upper-case name, keyed by shared strings (so that a key is
/// stored in several tables without a copy) and looked up by `&str`;
/// hashed, so never iterated to order an output (only sorted).
#[derive(Debug)]
struct Keyed<V>(FxHashMap<Rc<str>, V>);

impl<V> Default for Keyed<V> {
    fn default() -> Self {
        Keyed(FxHashMap::default())
    }
}

impl<V> Keyed<V> {
    fn get(&self, k: &str) -> Option<&V> {
        self.0.get(k)
    }
    fn get_mut(&mut self, k: &str) -> Option<&mut V> {
        self.0.get_mut(k)
    }
    fn contains_key(&self, k: &str) -> bool {
        self.0.contains_key(k)
    }
    fn insert(&mut self, k: impl Into<Rc<str>>, v: V) -> Option<V> {
        self.0.insert(k.into(), v)
    }
    fn len(&self) -> usize {
        self.0.len()
    }
}

impl Keyed<Rc<str>> {
    /// The name `k` as first written (`k` itself if not declared).
    fn show<'a>(&'a self, k: &'a str) -> &'a str {
        self.get(k).map_or(k, |d| d)
    }
}

/// An operand of a sum ([`Session::sum_operand`]).
enum Operand {
    /// A value.
    Value(Value),
    /// The scalar product `a * b` (as written) of `x` and the number `c`,
    /// its node not made yet.
    Scaled { a: Id, b: Id, x: Id, c: f64 },
}

impl Operand {
    /// The operand as a term `(expression, coefficient)` of a sum, if it
    /// is a scalar.
    fn term(&self) -> Option<(Id, f64)> {
        match self {
            Operand::Value(Value::Scalar(x)) => Some((*x, 1.0)),
            Operand::Scaled { x, c, .. } => Some((*x, *c)),
            Operand::Value(_) => None,
        }
    }

    /// The operand's value (the product's node made as `binop` makes it).
    fn value(self, g: &mut Graph) -> Value {
        match self {
            Operand::Value(v) => v,
            Operand::Scaled { a, b, .. } => Value::Scalar(g.mul(a, b)),
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum VarKind {
    Motion,
    Plain,
    Specified,
}

#[derive(Clone, Debug)]
enum Binding {
    Frame,
    Body,
    Particle,
    Point,
    Constant {
        sym: SymId,
        sign: Option<char>,
    },
    /// A named constant with a value (`CONSTANTS F = 3`).
    Known(Id),
    Var {
        kind: VarKind,
        levels: Vec<SymId>,
        declared: usize,
    },
    Value(Value),
}

/// The constraints of CONSTRAIN and the dependent speeds (name, primes).
type Constrain = (Vec<Id>, Vec<(String, usize, Span)>);

/// Most frames a file may orient (the angular velocities are resolved
/// along the chains of rotations, recursively).
pub const MAX_FRAMES: usize = 1000;

/// Derivative levels created beyond those declared.
const EXTRA_LEVELS: usize = 3;

#[derive(Clone, Debug)]
struct Snapshot {
    bodies: Vec<Body>,
    loads: Vec<Load>,
    omegas: Vec<(FrameId, Vector)>,
    constraints: Vec<Id>,
    dependent: Vec<(String, usize, Span)>,
    span: Span,
}

/// Run settings from `INPUT` and what the reader saw; see
/// [`super::AutolevModel`].
#[derive(Clone, Debug, Default)]
pub(crate) struct RunInputs {
    pub values: BTreeMap<String, f64>,
    pub tfinal: Option<f64>,
    pub integstp: Option<f64>,
    pub abserr: Option<f64>,
    pub relerr: Option<f64>,
    pub tinitial: Option<f64>,
    pub printint: Option<f64>,
}

/// The state of a reading: everything declared and computed so far.
pub struct Session<'s> {
    src: &'s str,
    /// The expressions.
    pub graph: Graph,
    /// The frames, once the Newtonian frame is known.
    pub frames: Option<Frames>,
    root_name: Option<String>,
    /// Every declared or assigned name (upper-cased) and what it is: looked
    /// up for every name in every expression, so hashed; iterated only in
    /// sorted order or through `order`.
    names: Keyed<Binding>,
    /// The declared names in order, and each one's spelling as first
    /// written (keys shared with `names`: a declaration allocates nothing).
    order: Vec<Rc<str>>,
    display: Keyed<Rc<str>>,
    pub(super) frame_ids: BTreeMap<String, FrameId>,
    pub(super) simprot_parent: BTreeMap<String, String>,
    w_explicit: Vec<(String, String, Vector)>,
    /// Angular velocities resolved since the last change (cleared by
    /// [`Session::sync_omegas`], which every change calls).
    omega_cache: BTreeMap<String, Vector>,
    /// Every value assigned, in order: (line, name, value).
    history: Vec<(usize, String, Value)>,
    /// Where each symbol was declared (the name, the statement).
    symbol_spans: BTreeMap<String, (Span, Span)>,
    positions: Vec<(String, String, Vector)>,
    /// Positions summed along their chains since the last `P_A_B> =`
    /// (cleared by it), so a position used again is not summed again.
    /// Positions found, by the point they are from, then the point they are
    /// to (nested so that a lookup borrows both names; hashed: looked up
    /// and cleared, never iterated).
    position_cache: FxHashMap<String, FxHashMap<String, Vector>>,
    /// DOT's results by its two vectors' terms (frame and component ids;
    /// looked up, never iterated), and the buffer the key is built in.
    dots: FxHashMap<Vec<u32>, Id>,
    dot_key: Vec<u32>,
    /// A reused buffer for the keys of vector names (`K>`).
    key_buf: String,
    /// A reused buffer for the terms of a sum.
    terms_buf: Vec<(Id, f64)>,
    velocities: Vec<(String, String, Vector)>,
    accelerations: Vec<(String, String, Vector)>,
    alf: Vec<(String, String, Vector)>,
    masses: BTreeMap<String, Id>,
    inertias: BTreeMap<String, [[Id; 3]; 3]>,
    gravity: Option<Vector>,
    forces: Vec<(String, Vector)>,
    torques: Vec<(String, Vector)>,
    pub(super) rates: Vec<(SymId, Id)>,
    /// The Euler parameters of `EULERPARAMETERS`, for the unit norm.
    pub(super) quaternions: Vec<[SymId; 4]>,
    kin: Vec<(String, Id, Span)>,
    constrain: Option<Constrain>,
    config: Vec<(Id, Span)>,
    snapshot: Option<Snapshot>,
    solutions: BTreeMap<(String, usize), Id>,
    time: Option<SymId>,
    outputs: Vec<(String, Vec<Id>, Span)>,
    pub(crate) run: RunInputs,
    pub(crate) ignored: Vec<Ignored>,
    stmt: Span,
}

pub(super) type R<T> = Result<T, AutolevError>;

/// The frames, borrowing only that field (so the graph can be borrowed
/// mutably beside it); an error when there is no Newtonian frame.
macro_rules! frames {
    ($s:ident, $at:expr) => {
        match $s.frames.as_ref() {
            Some(f) => f,
            None => {
                return Err(AutolevError::new(
                    ErrorKind::Semantic,
                    "no Newtonian frame (declare one with NEWTONIAN)",
                    $s.src,
                    $at,
                    $s.stmt,
                ))
            }
        }
    };
}

fn is_vector_prefix(p: &str) -> bool {
    matches!(p, "P" | "V" | "A" | "W" | "ALF" | "FORCE" | "TORQUE")
}

/// The known functions, for suggestions.
const FUNCTIONS: [&str; 36] = [
    "SIN",
    "COS",
    "TAN",
    "EXP",
    "LOG",
    "LN",
    "ABS",
    "SQRT",
    "ATAN",
    "ATAN2",
    "ASIN",
    "ACOS",
    "DOT",
    "CROSS",
    "MAG",
    "UNITVEC",
    "EXPRESS",
    "DT",
    "D",
    "EXPLICIT",
    "TRANSPOSE",
    "RHS",
    "KE",
    "MASS",
    "SIMPROT",
    "V2PTS",
    "A2PTS",
    "GRAVITY",
    "KANE",
    "CONSTRAIN",
    "SOLVE",
    "ANGVEL",
    "CM",
    "PARTIALS",
    "INERTIA",
    "EULERPARAMETERS",
];

impl<'s> Session<'s> {
    /// A fresh session over the source `src` of `stmts`.
    pub(crate) fn new(src: &'s str, stmts: &[Stmt]) -> Session<'s> {
        // the root frame: the Newtonian frame, or the first SIMPROT's parent
        let mut root = None;
        for s in stmts {
            if let StmtKind::Decl(kw, _, items) = &s.kind
                && kw.key() == "NEWTONIAN"
            {
                root = items.first().map(|i| i.name.key());
                break;
            }
        }
        if root.is_none() {
            for s in stmts {
                if let StmtKind::Call(Expr {
                    kind: ExprKind::Call(f, args),
                    ..
                }) = &s.kind
                    && f.key() == "SIMPROT"
                    && let Some(Expr {
                        kind: ExprKind::Name(n, 0),
                        ..
                    }) = args.first()
                {
                    root = Some(n.key());
                    break;
                }
            }
        }
        if root.is_none() {
            // no Newtonian frame and no rotation: the first frame declared
            root = stmts.iter().find_map(|s| match &s.kind {
                StmtKind::Decl(kw, _, items)
                    if matches!(kw.key().as_str(), "FRAMES" | "FRAME" | "BODIES" | "BODY") =>
                {
                    items.first().map(|i| i.name.key())
                }
                _ => None,
            });
        }
        let frames = root.as_ref().map(|r| Frames::new(&r.to_ascii_lowercase()));
        let mut frame_ids = BTreeMap::new();
        if let Some(r) = &root {
            frame_ids.insert(r.clone(), FrameId(0));
        }
        Session {
            src,
            graph: Graph::new(),
            frames,
            root_name: root,
            names: Keyed(FxHashMap::with_capacity_and_hasher(
                stmts.len(),
                Default::default(),
            )),
            order: Vec::new(),
            display: Keyed(FxHashMap::with_capacity_and_hasher(
                stmts.len(),
                Default::default(),
            )),
            frame_ids,
            simprot_parent: BTreeMap::new(),
            w_explicit: Vec::new(),
            omega_cache: BTreeMap::new(),
            symbol_spans: BTreeMap::new(),
            history: Vec::new(),
            positions: Vec::new(),
            position_cache: FxHashMap::default(),
            dots: FxHashMap::default(),
            dot_key: Vec::new(),
            key_buf: String::new(),
            terms_buf: Vec::new(),
            velocities: Vec::new(),
            accelerations: Vec::new(),
            alf: Vec::new(),
            masses: BTreeMap::new(),
            inertias: BTreeMap::new(),
            gravity: None,
            forces: Vec::new(),
            torques: Vec::new(),
            rates: Vec::new(),
            quaternions: Vec::new(),
            kin: Vec::new(),
            constrain: None,
            config: Vec::new(),
            snapshot: None,
            solutions: BTreeMap::new(),
            time: None,
            outputs: Vec::new(),
            run: RunInputs::default(),
            ignored: Vec::new(),
            stmt: Span::default(),
        }
    }

    pub(super) fn err(&self, kind: ErrorKind, msg: impl Into<String>, at: Span) -> AutolevError {
        AutolevError::new(kind, msg, self.src, at, self.stmt)
    }

    /// An error if the equations of motion were already formed: a change
    /// to masses, velocities, loads or constraints after `ZERO = FR() +
    /// FRSTAR()` would not reach them (Autolev's ZERO keeps the old
    /// values), so it is refused rather than silently dropped.
    pub(super) fn mechanics_change(&self, what: &str, at: Span) -> R<()> {
        if let Some(s) = &self.snapshot {
            return Err(self.err(
                ErrorKind::Unsupported,
                format!(
                    "{what} after the equations of motion were formed (line {}): move it before `ZERO = FR() + FRSTAR()`",
                    s.span.line
                ),
                at,
            ));
        }
        Ok(())
    }

    fn ignore(&mut self, reason: impl Into<String>) {
        let s0 = self.stmt.start.min(self.src.len());
        let s1 = self.stmt.end.clamp(s0, self.src.len());
        self.ignored.push(Ignored {
            line: self.stmt.line,
            statement: self.src[s0..s1].trim().to_string(),
            reason: reason.into(),
        });
    }

    fn unknown(&self, name: &Name) -> AutolevError {
        let sug = nearest(name.upper(), self.order.iter().map(|k| &**k));
        let msg = match &sug {
            Some(s) => format!(
                "unknown name `{}`; did you mean `{}`?",
                name.text,
                self.display.show(s)
            ),
            None => format!("unknown name `{}`", name.text),
        };
        self.err(
            ErrorKind::UnknownName {
                name: name.text.to_string(),
                suggestion: sug,
            },
            msg,
            name.span,
        )
    }

    /// Runs every statement.
    pub(crate) fn run(&mut self, stmts: &[Stmt]) -> R<()> {
        for s in stmts {
            self.stmt = s.span;
            self.statement(s)?;
        }
        Ok(())
    }

    fn declare(&mut self, name: &Name, b: Binding) -> R<()> {
        let k = name.upper_rc();
        if self.names.contains_key(&k) {
            return Err(self.err(
                ErrorKind::Semantic,
                format!("`{}` is already declared", name.text),
                name.span,
            ));
        }
        self.names.insert(k.clone(), b);
        self.display.insert(k.clone(), name.text.clone());
        self.order.push(k);
        Ok(())
    }

    fn new_symbol(&mut self, name: &str, at: Span) -> R<SymId> {
        let lower = name.to_ascii_lowercase();
        if self.graph.find_symbol(&lower).is_some() {
            return Err(self.err(
                ErrorKind::Semantic,
                format!("`{name}` collides with a name already used for a symbol (`{lower}`)"),
                at,
            ));
        }
        self.symbol_spans.insert(lower.clone(), (at, self.stmt));
        Ok(self.graph.symbol(&lower))
    }

    fn statement(&mut self, s: &Stmt) -> R<()> {
        match &s.kind {
            StmtKind::Decl(kw, primes, items) => self.decl(kw, *primes, items),
            StmtKind::Mass(items) => {
                self.mechanics_change("MASS", s.span)?;
                for (n, e) in items {
                    let k = n.key();
                    match self.names.get(&k) {
                        Some(Binding::Body | Binding::Particle) => {}
                        Some(_) => {
                            return Err(self.err(
                                ErrorKind::Semantic,
                                format!("MASS needs a body or particle; `{}` is neither", n.text),
                                n.span,
                            ));
                        }
                        None => return Err(self.unknown(n)),
                    }
                    let m = self.auto_constant(e)?;
                    self.masses.insert(k, m);
                }
                Ok(())
            }
            StmtKind::Inertia(body, about, args) => {
                self.mechanics_change("INERTIA", s.span)?;
                let k = body.key();
                match self.names.get(&k) {
                    Some(Binding::Body) => {}
                    Some(_) => {
                        return Err(self.err(
                            ErrorKind::Semantic,
                            format!("INERTIA needs a body; `{}` is not one", body.text),
                            body.span,
                        ));
                    }
                    None => return Err(self.unknown(body)),
                }
                if let Some(a) = about
                    && a.key() != format!("{k}O")
                {
                    return Err(self.err(
                        ErrorKind::Unsupported,
                        "INERTIA about a point other than the mass centre is not supported",
                        a.span,
                    ));
                }
                if args.len() != 3 && args.len() != 6 {
                    return Err(self.err(
                        ErrorKind::Arity,
                        format!(
                            "INERTIA takes 3 or 6 moments and products of inertia, got {}",
                            args.len()
                        ),
                        s.span,
                    ));
                }
                let mut v = Vec::new();
                for a in args {
                    v.push(self.auto_constant(a)?);
                }
                let z = self.graph.num(0.0);
                let (xy, yz, zx) = if v.len() == 6 {
                    (v[3], v[4], v[5])
                } else {
                    (z, z, z)
                };
                let m = [[v[0], xy, zx], [xy, v[1], yz], [zx, yz, v[2]]];
                self.inertias.insert(k, m);
                Ok(())
            }
            StmtKind::Assign(t, op, e) => self.assign(t, op, e),
            StmtKind::Call(e) => self.command(e),
            StmtKind::Input(items) => self.input(items),
            StmtKind::Output(items) => self.output(items),
            StmtKind::UnitSystem(units) => {
                let keys: Vec<String> = units.iter().map(Name::key).collect();
                let si = keys.len() == 3
                    && matches!(keys[0].as_str(), "KG")
                    && matches!(keys[1].as_str(), "M" | "METER" | "METERS")
                    && matches!(keys[2].as_str(), "S" | "SEC" | "SECOND" | "SECONDS");
                if !si {
                    return Err(self.err(
                        ErrorKind::Unsupported,
                        "only UNITSYSTEM KG, METER, SEC is supported",
                        s.span,
                    ));
                }
                self.ignore("SI units are what kanegen's models use already");
                Ok(())
            }
            StmtKind::Word(w, _) => {
                let reason = match w.key().as_str() {
                    "AUTOZ" => {
                        "a setting of Autolev's printed equations (intermediate z variables); kanegen's tape does its own common-subexpression elimination"
                    }
                    "AUTORHS" => {
                        "a setting of Autolev's printed equations; the model is solved numerically"
                    }
                    "AUTOEPS" | "AUTOLEV" => "a setting of Autolev's display",
                    "OVERWRITE" => "a setting for Autolev's output files",
                    "BEEPSOUND" => "a setting of Autolev's user interface",
                    "CODE" => {
                        "code generation: kanegen emits code from the model itself (emit, tape)"
                    }
                    "SAVE" | "ENCODE" => "a command that writes files",
                    "PAUSE" | "DISPLAY" => "a command of Autolev's interactive session",
                    _ => {
                        return Err(self.err(
                            ErrorKind::Unsupported,
                            format!("unsupported statement `{}`", w.text),
                            w.span,
                        ));
                    }
                };
                self.ignore(reason);
                Ok(())
            }
        }
    }

    /// The value of a MASS or INERTIA entry: a bare undeclared name
    /// declares a constant (as Autolev does).
    fn auto_constant(&mut self, e: &Expr) -> R<Id> {
        if let ExprKind::Name(n, 0) = &e.kind
            && !self.names.contains_key(&n.key())
            && !matches!(n.key().as_str(), "T" | "PI")
        {
            let sym = self.new_symbol(&n.text, n.span)?;
            self.declare(n, Binding::Constant { sym, sign: None })?;
            return Ok(self.graph.sym(sym));
        }
        self.scalar(e)
    }

    fn expand(&self, item: &DeclItem) -> R<Vec<Name>> {
        let n = &item.name;
        match item.ranges.as_slice() {
            [] => Ok(vec![n.clone()]),
            [(a, b)] => {
                if b < a || b - a > 1000 {
                    return Err(self.err(ErrorKind::Semantic, "empty or huge index range", n.span));
                }
                Ok((*a..=*b)
                    .map(|i| Name::new(format!("{}{i}", n.text), n.span))
                    .collect())
            }
            [(a, b), (c, d)] => {
                if b < a || d < c || (b - a + 1) * (d - c + 1) > 1000 {
                    return Err(self.err(ErrorKind::Semantic, "empty or huge index range", n.span));
                }
                let mut v = Vec::new();
                for i in *a..=*b {
                    for j in *c..=*d {
                        v.push(Name::new(format!("{}{i}{j}", n.text), n.span));
                    }
                }
                Ok(v)
            }
            _ => Err(self.err(ErrorKind::Unsupported, "more than two index ranges", n.span)),
        }
    }

    fn decl(&mut self, kw: &Name, kw_primes: usize, items: &[DeclItem]) -> R<()> {
        let k = kw.key();
        for item in items {
            let names = self.expand(item)?;
            for n in names {
                match k.as_str() {
                    "NEWTONIAN" | "FRAMES" | "FRAME" => {
                        if k == "NEWTONIAN" && self.root_name.as_deref() != Some(&n.key()) {
                            return Err(self.err(
                                ErrorKind::Unsupported,
                                "only one NEWTONIAN frame",
                                n.span,
                            ));
                        }
                        self.declare(&n, Binding::Frame)?;
                    }
                    "BODIES" | "BODY" => {
                        self.declare(&n, Binding::Body)?;
                        let o = Name::new(format!("{}O", n.text), n.span);
                        self.declare(&o, Binding::Point)?;
                    }
                    "PARTICLES" | "PARTICLE" => self.declare(&n, Binding::Particle)?,
                    "POINTS" | "POINT" => self.declare(&n, Binding::Point)?,
                    "CONSTANTS" | "CONSTANT" => {
                        if let Some(v) = &item.value {
                            let e = self.scalar(v)?;
                            self.declare(&n, Binding::Known(e))?;
                        } else {
                            let sym = self.new_symbol(&n.text, n.span)?;
                            self.declare(
                                &n,
                                Binding::Constant {
                                    sym,
                                    sign: item.sign,
                                },
                            )?;
                        }
                    }
                    "IMAGINARY" => {
                        return Err(self.err(
                            ErrorKind::Unsupported,
                            "IMAGINARY is not supported (the model is real)",
                            kw.span,
                        ));
                    }
                    "SPECIFIEDS" | "SPECIFIED" | "VARIABLES" | "VARIABLE" | "MOTIONVARIABLES"
                    | "MOTIONVARIABLE" => {
                        let kind = match k.as_str() {
                            "SPECIFIEDS" | "SPECIFIED" => VarKind::Specified,
                            "VARIABLES" | "VARIABLE" => VarKind::Plain,
                            _ => VarKind::Motion,
                        };
                        let declared = item.primes.max(kw_primes);
                        let mut levels = Vec::new();
                        for l in 0..=declared + EXTRA_LEVELS {
                            let nm = format!(
                                "{}{}",
                                n.text,
                                if l == 0 {
                                    String::new()
                                } else {
                                    format!("_{}", "d".repeat(l))
                                }
                            );
                            levels.push(self.new_symbol(&nm, n.span)?);
                        }
                        for w in levels.windows(2) {
                            let next = self.graph.sym(w[1]);
                            self.rates.push((w[0], next));
                        }
                        if let Some(v) = &item.value {
                            // SPECIFIED F = expr: the name stands for the expression
                            let e = self.scalar(v)?;
                            self.declare(&n, Binding::Value(Value::Scalar(e)))?;
                        } else {
                            self.declare(
                                &n,
                                Binding::Var {
                                    kind,
                                    levels,
                                    declared,
                                },
                            )?;
                        }
                    }
                    _ => {
                        return Err(self.err(
                            ErrorKind::Unsupported,
                            format!("unsupported declaration `{}`", kw.text),
                            kw.span,
                        ));
                    }
                }
            }
        }
        Ok(())
    }

    // ---------------------------------------------------------------- frames

    fn is_frame(&self, k: &str) -> bool {
        matches!(self.names.get(k), Some(Binding::Frame | Binding::Body))
    }

    /// A point's name, where a body stands for its mass centre.
    /// The bodies and particles `names` name (keys, in order), or all of
    /// them in declaration order when `names` is empty: the members of
    /// CM(O, ...) and INERTIA(O, ...).
    fn members(&self, names: &[Name]) -> R<Vec<String>> {
        if names.is_empty() {
            return Ok(self
                .order
                .iter()
                .filter(|k| matches!(self.names.get(k), Some(Binding::Body | Binding::Particle)))
                .map(|k| k.to_string())
                .collect());
        }
        names
            .iter()
            .map(|n| match self.names.get(&n.key()) {
                Some(Binding::Body | Binding::Particle) => Ok(n.key()),
                Some(_) => Err(self.err(
                    ErrorKind::Semantic,
                    format!("`{}` is not a body or particle", n.text),
                    n.span,
                )),
                None => Err(self.unknown(n)),
            })
            .collect()
    }

    fn point_key(&self, n: &Name) -> R<String> {
        let k = n.key();
        match self.names.get(&k) {
            Some(Binding::Point | Binding::Particle) => Ok(k),
            Some(Binding::Body) => Ok(format!("{k}O")),
            Some(_) => Err(self.err(
                ErrorKind::Semantic,
                format!("`{}` is not a point", n.text),
                n.span,
            )),
            None => Err(self.unknown(n)),
        }
    }

    /// The symbol of motion variable `n` (its level 0), if it is one.
    pub(super) fn motion_symbol(&self, n: &Name) -> Option<SymId> {
        match self.names.get(&n.key()) {
            Some(Binding::Var {
                kind: VarKind::Motion,
                levels,
                ..
            }) => Some(levels[0]),
            _ => None,
        }
    }

    /// A declared name (upper-case key `k`) as written, placed at `at`.
    fn name_at(&self, k: &str, at: Span) -> Name {
        Name::new(self.display.show(k), at)
    }

    pub(super) fn frame_key(&self, n: &Name) -> R<String> {
        let k = n.key();
        match self.names.get(&k) {
            Some(Binding::Frame | Binding::Body) => Ok(k),
            Some(_) => Err(self.err(
                ErrorKind::Semantic,
                format!("`{}` is not a frame", n.text),
                n.span,
            )),
            None => Err(self.unknown(n)),
        }
    }

    pub(super) fn frame_id(&self, k: &str, at: Span) -> R<FrameId> {
        self.frame_ids.get(k).copied().ok_or_else(|| {
            self.err(
                ErrorKind::Semantic,
                format!(
                    "frame `{}` is not oriented relative to the Newtonian frame{} (no SIMPROT defines it yet)",
                    self.display.show(k),
                    self.root_name
                        .as_ref()
                        .map_or(String::new(), |r| format!(" `{}`", self.display.show(r)))
                ),
                at,
            )
        })
    }

    /// Angular velocity of frame `k` in the root, from the explicit
    /// definitions (`W_A_B>`) where given, else from the SIMPROT rates.
    fn abs_omega(&mut self, k: &str, at: Span, depth: usize) -> R<Vector> {
        if Some(k) == self.root_name.as_deref() {
            return Ok(Vector::zero());
        }
        if let Some(w) = self.omega_cache.get(k) {
            return Ok(w.clone());
        }
        let w = self.abs_omega_uncached(k, at, depth)?;
        self.omega_cache.insert(k.to_string(), w.clone());
        Ok(w)
    }

    fn abs_omega_uncached(&mut self, k: &str, at: Span, depth: usize) -> R<Vector> {
        if depth > self.names.len() + 2 {
            return Err(self.err(
                ErrorKind::Semantic,
                "the angular velocity definitions form a cycle",
                at,
            ));
        }
        let fid = self.frame_id(k, at)?;
        if let Some((_, rel, w)) = self.w_explicit.iter().find(|(a, _, _)| a == k).cloned() {
            let base = self.abs_omega(&rel, at, depth + 1)?;
            let fr = frames!(self, at);
            return Ok(fr.add(&mut self.graph, &base, &w));
        }
        // from the rotation: the parent's plus the rate along the axis
        let parent = self.simprot_parent.get(k).cloned();
        let fr = frames!(self, at);
        let own = fr.omega(fid).clone();
        match (parent, fr.parent(fid)) {
            (Some(p), Some(pid)) => {
                let p_own = fr.omega(pid).clone();
                let rel = fr.sub(&mut self.graph, &own, &p_own);
                let base = self.abs_omega(&p, at, depth + 1)?;
                let fr = frames!(self, at);
                Ok(fr.add(&mut self.graph, &base, &rel))
            }
            _ => Ok(own),
        }
    }

    /// Sets every oriented frame's angular velocity to the definitions.
    pub(super) fn sync_omegas(&mut self, at: Span) -> R<Vec<(FrameId, Vector)>> {
        self.omega_cache.clear();
        // parents before children (frame ids grow down the tree)
        let mut keys: Vec<(String, FrameId)> = self
            .frame_ids
            .iter()
            .map(|(k, f)| (k.clone(), *f))
            .collect();
        keys.sort_by_key(|(_, f)| *f);
        let mut out = Vec::new();
        for (k, f) in &keys {
            let w = self.abs_omega(k, at, 0)?;
            out.push((*f, w));
        }
        if let Some(fr) = self.frames.as_mut() {
            // sorted by frame id, so parents come first
            let mut sorted = out.clone();
            sorted.sort_by_key(|(f, _)| *f);
            for (f, w) in sorted {
                fr.set_omega(f, w);
            }
        }
        Ok(out)
    }

    fn omega_in(&mut self, a: &str, b: &str, at: Span) -> R<Vector> {
        let wa = self.abs_omega(a, at, 0)?;
        let wb = self.abs_omega(b, at, 0)?;
        let fr = frames!(self, at);
        Ok(fr.sub(&mut self.graph, &wa, &wb))
    }

    /// Position of `to` from `from` through the declared positions.
    fn position(&mut self, from: &str, to: &str, at: Span) -> R<Vector> {
        if from == to {
            return Ok(Vector::zero());
        }
        if let Some(v) = self.position_cache.get(from).and_then(|m| m.get(to)) {
            return Ok(v.clone());
        }
        // breadth-first over the position edges (deterministic: edge order)
        let mut prev: BTreeMap<String, (String, usize, bool)> = BTreeMap::new();
        let mut queue = vec![from.to_string()];
        let mut seen = vec![from.to_string()];
        let mut head = 0;
        while head < queue.len() {
            let p = queue[head].clone();
            head += 1;
            for (i, (a, b, _)) in self.positions.iter().enumerate() {
                let (next, fwd) = if *a == p {
                    (b, true)
                } else if *b == p {
                    (a, false)
                } else {
                    continue;
                };
                if !seen.contains(next) {
                    seen.push(next.clone());
                    prev.insert(next.clone(), (p.clone(), i, fwd));
                    queue.push(next.clone());
                }
            }
        }
        if !prev.contains_key(to) {
            return Err(self.err(
                ErrorKind::Semantic,
                format!(
                    "no position of `{}` from `{}` is defined (P_{}_{}>)",
                    self.display.show(to),
                    self.display.show(from),
                    self.display.show(from),
                    self.display.show(to),
                ),
                at,
            ));
        }
        let mut parts = Vec::new();
        let mut cur = to.to_string();
        while cur != from {
            let Some((p, i, fwd)) = prev.get(&cur).cloned() else {
                break;
            };
            parts.push((i, fwd));
            cur = p;
        }
        let mut v = Vector::zero();
        for (i, fwd) in parts.into_iter().rev() {
            let e = self.positions[i].2.clone();
            let fr = frames!(self, at);
            v = if fwd {
                fr.add(&mut self.graph, &v, &e)
            } else {
                fr.sub(&mut self.graph, &v, &e)
            };
        }
        self.position_cache
            .entry(from.to_string())
            .or_default()
            .insert(to.to_string(), v.clone());
        Ok(v)
    }

    fn velocity(&self, p: &str, f: &str, at: Span) -> R<Vector> {
        self.velocities
            .iter()
            .find(|(a, b, _)| a == p && b == f)
            .map(|(_, _, v)| v.clone())
            .ok_or_else(|| {
                let (pd, fd) = (
                    self.display.show(p),
                    self.display.show(f),
                );
                self.err(
                    ErrorKind::Semantic,
                    format!("the velocity of `{pd}` in `{fd}` is not defined (V_{pd}_{fd}> = ..., V2PTS, or DT of a position)"),
                    at,
                )
            })
    }

    fn acceleration(&self, p: &str, f: &str, at: Span) -> R<Vector> {
        self.accelerations
            .iter()
            .find(|(a, b, _)| a == p && b == f)
            .map(|(_, _, v)| v.clone())
            .ok_or_else(|| {
                self.err(
                    ErrorKind::Semantic,
                    format!("the acceleration of `{p}` in `{f}` is not defined (A_{p}_{f}> = ..., A2PTS)"),
                    at,
                )
            })
    }

    fn set_in(list: &mut Vec<(String, String, Vector)>, a: String, b: String, v: Vector) {
        if let Some(e) = list.iter_mut().find(|(x, y, _)| *x == a && *y == b) {
            e.2 = v;
        } else {
            list.push((a, b, v));
        }
    }

    /// Splits `rest` (after a prefix such as `P_`) into two declared
    /// names at an underscore, the first satisfying `f1`, the second `f2`.
    fn split2(
        &self,
        rest: &str,
        f1: impl Fn(&Self, &str) -> bool,
        f2: impl Fn(&Self, &str) -> bool,
    ) -> Option<(String, String)> {
        self.split2_at(rest, f1, f2)
            .map(|i| (rest[..i].to_string(), rest[i + 1..].to_string()))
    }

    /// [`Session::split2`] without allocating: the underscore's offset.
    fn split2_at(
        &self,
        rest: &str,
        f1: impl Fn(&Self, &str) -> bool,
        f2: impl Fn(&Self, &str) -> bool,
    ) -> Option<usize> {
        for (i, c) in rest.char_indices() {
            if c == '_' {
                let (a, b) = (&rest[..i], &rest[i + 1..]);
                if f1(self, a) && f2(self, b) {
                    return Some(i);
                }
            }
        }
        None
    }

    /// The point a point, particle or body name stands for (a body's mass
    /// centre `BO`), borrowed unless it is a body; `k` itself otherwise
    /// (what `point_or_body(k).unwrap_or(k)` gives, without allocating).
    fn point_of<'k>(&self, k: &'k str) -> std::borrow::Cow<'k, str> {
        match self.names.get(k) {
            Some(Binding::Body) => std::borrow::Cow::Owned(format!("{k}O")),
            _ => std::borrow::Cow::Borrowed(k),
        }
    }

    /// Whether `k` names a point, a particle or a body (no allocation).
    fn is_point_or_body(&self, k: &str) -> bool {
        matches!(
            self.names.get(k),
            Some(Binding::Point | Binding::Particle | Binding::Body)
        )
    }

    fn point_or_body(&self, k: &str) -> Option<String> {
        match self.names.get(k) {
            Some(Binding::Point | Binding::Particle) => Some(k.to_string()),
            Some(Binding::Body) => Some(format!("{k}O")),
            _ => None,
        }
    }

    /// A vector name: unit vectors, positions, velocities, angular
    /// velocities and accelerations, loads, or a user vector.
    fn vector_name(&mut self, n: &Name) -> R<Vector> {
        let k = n.upper();
        // `K>` looked up in a reused buffer (no allocation per use)
        let mut vk = std::mem::take(&mut self.key_buf);
        vk.clear();
        vk.push_str(k);
        vk.push('>');
        let user = match self.names.get(vk.as_str()) {
            Some(Binding::Value(Value::Vector(v))) => Some(v.clone()),
            _ => None,
        };
        self.key_buf = vk;
        if let Some(v) = user {
            return Ok(v);
        }
        // a unit vector: frame name then 1, 2 or 3
        if let Some(d) = k.chars().last().and_then(|c| c.to_digit(10)) {
            let f = &k[..k.len() - 1];
            if (1..=3).contains(&d) && self.is_frame(f) {
                let fid = self.frame_id(f, n.span)?;
                let fr = frames!(self, n.span);
                return Ok(fr.unit(&mut self.graph, fid, d as usize));
            }
        }
        if let Some((prefix, rest)) = k.split_once('_') {
            let any = |s: &Self, x: &str| s.names.contains_key(x);
            match prefix {
                "P" => {
                    if let Some(i) = self.split2_at(
                        rest,
                        |s, x| s.is_point_or_body(x),
                        |s, x| s.is_point_or_body(x),
                    ) {
                        let (a, b) = (self.point_of(&rest[..i]), self.point_of(&rest[i + 1..]));
                        return self.position(&a, &b, n.span);
                    }
                }
                "V" | "A" => {
                    if let Some(i) =
                        self.split2_at(rest, |s, x| s.is_point_or_body(x), |s, x| s.is_frame(x))
                    {
                        let (a, b) = (self.point_of(&rest[..i]), &rest[i + 1..]);
                        return if prefix == "V" {
                            self.velocity(&a, b, n.span)
                        } else {
                            self.acceleration(&a, b, n.span)
                        };
                    }
                }
                "W" | "ALF" => {
                    if let Some((a, b)) =
                        self.split2(rest, |s, x| s.is_frame(x), |s, x| s.is_frame(x))
                    {
                        if prefix == "W" {
                            return self.omega_in(&a, &b, n.span);
                        }
                        if let Some((_, _, v)) =
                            self.alf.iter().find(|(x, y, _)| *x == a && *y == b)
                        {
                            return Ok(v.clone());
                        }
                        let w = self.omega_in(&a, &b, n.span)?;
                        return self.dt_vector(&w, &b, n.span);
                    }
                }
                "FORCE" | "TORQUE" => {
                    let list = if prefix == "FORCE" {
                        &self.forces
                    } else {
                        &self.torques
                    };
                    if let Some((_, v)) = list.iter().find(|(x, _)| x == rest) {
                        return Ok(v.clone());
                    }
                }
                _ => {}
            }
            if is_vector_prefix(prefix) && rest.split('_').count() == 2 {
                // a name that looks like a kinematic vector with a wrong part
                if let Some((a, b)) = rest.split_once('_')
                    && any(self, a) != any(self, b)
                {
                    let bad = if any(self, a) { b } else { a };
                    let off = n.text.to_ascii_uppercase().rfind(bad).unwrap_or(0);
                    let part = Name::new(
                        &n.text[off..off + bad.len()],
                        Span {
                            col: n.span.col + off,
                            start: n.span.start + off,
                            end: n.span.start + off + bad.len(),
                            ..n.span
                        },
                    );
                    return Err(self.unknown(&part));
                }
            }
        }
        Err(self.unknown(n))
    }

    fn dt_vector(&mut self, v: &Vector, f: &str, at: Span) -> R<Vector> {
        let fid = self.frame_id(f, at)?;
        self.sync_omegas(at)?;
        let fr = frames!(self, at);
        Ok(fr.dt(&mut self.graph, v, fid, &self.rates))
    }

    // ------------------------------------------------------------ statements

    fn assign(&mut self, t: &Target, op: &str, e: &Expr) -> R<()> {
        match t {
            Target::Name(n, primes) => self.assign_name(n, *primes, op, e),
            Target::Index(n, idx) => {
                let k = n.key();
                if let Some(Binding::Value(Value::Kane)) = self.names.get(&k) {
                    self.ignore("an extra row of the equations of motion: kanegen's model keeps Kane's equations as derived (a configuration constraint is its `configuration_residual` output)");
                    return Ok(());
                }
                if op != "=" {
                    return Err(self.err(
                        ErrorKind::Unsupported,
                        format!("`{op}` on a matrix entry"),
                        n.span,
                    ));
                }
                let mut ij = Vec::new();
                for a in idx {
                    ij.push(self.index_value(a)?);
                }
                let val = self.scalar(e)?;
                if k == "CONFIG" {
                    self.config.push((val, self.stmt));
                }
                let (mut rows, mut cols, mut data) = match self.names.get(&k) {
                    Some(Binding::Value(Value::Matrix { rows, cols, data })) => {
                        (*rows, *cols, data.clone())
                    }
                    None => (0, 1, Vec::new()),
                    Some(_) => {
                        return Err(self.err(
                            ErrorKind::Semantic,
                            format!("`{}` is not a matrix", n.text),
                            n.span,
                        ));
                    }
                };
                let (i, j) = match ij.as_slice() {
                    [i] if cols == 1 || rows == 1 => {
                        if rows == 1 && cols > 1 {
                            (1, *i)
                        } else {
                            (*i, 1)
                        }
                    }
                    [i, j] => (*i, *j),
                    _ => {
                        return Err(self.err(
                            ErrorKind::Arity,
                            "a matrix takes one or two indices",
                            n.span,
                        ));
                    }
                };
                let z = self.graph.num(0.0);
                if i > rows || j > cols {
                    let (nr, nc) = (rows.max(i), cols.max(j));
                    let mut nd = vec![z; nr * nc];
                    for r in 0..rows {
                        for c in 0..cols {
                            nd[r * nc + c] = data[r * cols + c];
                        }
                    }
                    rows = nr;
                    cols = nc;
                    data = nd;
                }
                data[(i - 1) * cols + (j - 1)] = val;
                if let Some(e) = self.names.get_mut(&k) {
                    *e = Binding::Value(Value::Matrix { rows, cols, data });
                } else {
                    self.declare(n, Binding::Value(Value::Matrix { rows, cols, data }))?;
                }
                Ok(())
            }
            Target::Vector(n, 2) => {
                let v = self.value(e)?;
                if !matches!(v, Value::Dyadic(_)) {
                    return Err(self.err(
                        ErrorKind::Semantic,
                        format!("`{}>>` is a dyadic; the value is {}", n.text, kind_name(&v)),
                        e.span,
                    ));
                }
                let dk = format!("{}>>", n.key());
                match self.names.get(&dk).cloned() {
                    Some(Binding::Value(old)) => {
                        let nv = self.combine(op, old, v, e.span)?;
                        self.record(&dk, &nv);
                        self.names.insert(dk, Binding::Value(nv));
                        Ok(())
                    }
                    _ => {
                        let dn = Name::new(format!("{}>>", n.text), n.span);
                        self.record(&dk, &v);
                        self.declare(&dn, Binding::Value(v))
                    }
                }
            }
            Target::Vector(n, _) => self.assign_vector(n, op, e),
        }
    }

    fn index_value(&mut self, a: &Expr) -> R<usize> {
        let v = self.scalar(a)?;
        match self.graph.as_num(v) {
            Some(x) if x >= 1.0 && x.fract() == 0.0 && x <= 1e6 => Ok(x as usize),
            _ => Err(self.err(
                ErrorKind::Semantic,
                "an index must be a whole number from 1",
                a.span,
            )),
        }
    }

    fn combine(&mut self, op: &str, old: Value, new: Value, at: Span) -> R<Value> {
        let b = match op {
            "=" | ":=" => return Ok(new),
            "+=" => BinOp::Add,
            "-=" => BinOp::Sub,
            "*=" => BinOp::Mul,
            "/=" => BinOp::Div,
            _ => BinOp::Pow,
        };
        self.binop(b, old, new, at)
    }

    fn assign_name(&mut self, n: &Name, primes: usize, op: &str, e: &Expr) -> R<()> {
        let k = n.upper();
        // the equations of motion
        if let ExprKind::Chain(v) = &e.kind
            && let [(_, a), (BinOp::Add, b)] = v.as_slice()
        {
            let is = |x: &Expr, f: &str| matches!(&x.kind, ExprKind::Call(c, args) if c.key() == f && args.is_empty());
            if (is(a, "FR") && is(b, "FRSTAR")) || (is(a, "FRSTAR") && is(b, "FR")) {
                self.take_snapshot()?;
                self.names.insert(n.upper_rc(), Binding::Value(Value::Kane));
                if !self.display.contains_key(k) {
                    let k = n.upper_rc();
                    self.display.insert(k.clone(), n.text.clone());
                    self.order.push(k);
                }
                return Ok(());
            }
        }
        if !self.names.contains_key(k)
            && self
                .split2(k, |s, x| s.is_frame(x), |s, x| s.is_frame(x))
                .is_some()
        {
            let (a, b) = self
                .split2(k, |s, x| s.is_frame(x), |s, x| s.is_frame(x))
                .expect("checked");
            if op != "=" || primes != 0 {
                return Err(self.err(
                    ErrorKind::Syntax,
                    "a direction cosine matrix is assigned with `=`",
                    n.span,
                ));
            }
            let (pn, cn) = (self.name_at(&a, n.span), self.name_at(&b, n.span));
            return self.orient_by_dcm(&pn, &cn, e, n.span);
        }
        match self.names.get(k).cloned() {
            Some(Binding::Var {
                kind: VarKind::Motion,
                levels,
                ..
            }) => {
                if op != "=" {
                    return Err(self.err(
                        ErrorKind::Syntax,
                        "a kinematic equation takes `=`",
                        n.span,
                    ));
                }
                if primes == 1 {
                    let rate = self.scalar(e)?;
                    return self.add_kinematics(k, rate, n.span);
                }
                if primes == 0 {
                    // U = expression in one coordinate's derivative: solve for it
                    let rhs = self.scalar(e)?;
                    let u = self.graph.sym(levels[0]);
                    let free = self.graph.free_symbols(&[rhs]);
                    let mut found = None;
                    for ok in &self.order {
                        if let Some(Binding::Var {
                            kind: VarKind::Motion,
                            levels: l2,
                            ..
                        }) = self.names.get(ok)
                            && free.contains(&l2[1])
                        {
                            if found.is_some() {
                                return Err(self.err(ErrorKind::Unsupported, "a kinematic equation with more than one coordinate derivative (write Q' = ... instead)", e.span));
                            }
                            found = Some((ok.clone(), l2[1]));
                        }
                    }
                    let Some((qk, qd)) = found else {
                        return Err(self.err(
                            ErrorKind::Semantic,
                            format!("`{}` is a motion variable: it can only be given by a kinematic equation in a coordinate's derivative", n.text),
                            n.span,
                        ));
                    };
                    let c = self.graph.diff(rhs, qd);
                    let cc = self.graph.diff(c, qd);
                    if !self.graph.is_num(cc, 0.0) || self.graph.is_num(c, 0.0) {
                        return Err(self.err(
                            ErrorKind::Semantic,
                            "the kinematic equation is not linear in the derivative",
                            e.span,
                        ));
                    }
                    let z = self.graph.num(0.0);
                    let r = self.graph.substitute(&[rhs], &[(qd, z)])[0];
                    let num = self.graph.sub(u, r);
                    let rate = self.graph.div(num, c);
                    return self.add_kinematics(&qk, rate, n.span);
                }
                Err(self.err(
                    ErrorKind::Unsupported,
                    "only first-order kinematic equations (Q' = ...)",
                    n.span,
                ))
            }
            Some(Binding::Var { .. })
            | Some(Binding::Constant { .. })
            | Some(Binding::Known(_))
                if primes == 0 =>
            {
                let v = self.value(e)?;
                self.record(k, &v);
                self.names.insert(n.upper_rc(), Binding::Value(v));
                Ok(())
            }
            Some(Binding::Value(old)) if primes == 0 => {
                let v = self.value(e)?;
                let v = self.combine(op, old, v, e.span)?;
                self.record(k, &v);
                self.names.insert(n.upper_rc(), Binding::Value(v));
                Ok(())
            }
            None if primes == 0 => {
                if op != "=" && op != ":=" {
                    return Err(self.unknown(n));
                }
                let v = self.value(e)?;
                self.record(k, &v);
                self.declare(n, Binding::Value(v))
            }
            None => Err(self.unknown(n)),
            Some(_) => Err(self.err(
                ErrorKind::Semantic,
                format!("cannot assign to `{}`{}", n.text, "'".repeat(primes)),
                n.span,
            )),
        }
    }

    pub(super) fn add_kinematics(&mut self, q: &str, rate: Id, at: Span) -> R<()> {
        if self.kin.iter().any(|(k, _, _)| k == q) {
            return Err(self.err(
                ErrorKind::Semantic,
                "a second kinematic equation for this coordinate",
                at,
            ));
        }
        self.kin.push((q.to_string(), rate, at));
        Ok(())
    }

    fn assign_vector(&mut self, n: &Name, op: &str, e: &Expr) -> R<()> {
        let k = n.key();
        let v = self.vector(e)?;
        let accumulate = |s: &mut Self, list_force: bool, key: String, v: Vector| -> R<()> {
            let fr = frames!(s, n.span);
            let list = if list_force {
                &mut s.forces
            } else {
                &mut s.torques
            };
            if let Some(x) = list.iter_mut().find(|(a, _)| *a == key) {
                x.1 = fr.add(&mut s.graph, &x.1, &v);
            } else {
                list.push((key, v));
            }
            Ok(())
        };
        if let Some((prefix, _)) = k.split_once('_')
            && matches!(prefix, "V" | "W" | "FORCE" | "TORQUE")
        {
            self.mechanics_change(&format!("`{}>`", n.text), n.span)?;
        }
        if let Some((prefix, rest)) = k.split_once('_') {
            match prefix {
                "P" => {
                    if let Some((a, b)) = self.split2(
                        rest,
                        |s, x| s.is_point_or_body(x),
                        |s, x| s.is_point_or_body(x),
                    ) {
                        let (a, b) = (
                            self.point_or_body(&a).unwrap_or(a),
                            self.point_or_body(&b).unwrap_or(b),
                        );
                        self.positions
                            .retain(|(x, y, _)| !((*x == a && *y == b) || (*x == b && *y == a)));
                        self.positions.push((a, b, v));
                        self.position_cache.clear();
                        return Ok(());
                    }
                }
                "V" | "A" => {
                    if let Some((a, b)) =
                        self.split2(rest, |s, x| s.is_point_or_body(x), |s, x| s.is_frame(x))
                    {
                        let a = self.point_or_body(&a).unwrap_or(a);
                        let list = if prefix == "V" {
                            &mut self.velocities
                        } else {
                            &mut self.accelerations
                        };
                        Self::set_in(list, a, b, v);
                        return Ok(());
                    }
                }
                "W" | "ALF" => {
                    if let Some((a, b)) =
                        self.split2(rest, |s, x| s.is_frame(x), |s, x| s.is_frame(x))
                    {
                        if prefix == "W" {
                            if Some(a.as_str()) == self.root_name.as_deref() {
                                return Err(self.err(
                                    ErrorKind::Semantic,
                                    "the Newtonian frame's angular velocity is zero",
                                    n.span,
                                ));
                            }
                            self.w_explicit.retain(|(x, _, _)| *x != a);
                            self.w_explicit.push((a, b, v));
                            self.sync_omegas(n.span)?;
                        } else {
                            Self::set_in(&mut self.alf, a, b, v);
                        }
                        return Ok(());
                    }
                }
                "FORCE" => {
                    if let Some(p) = self.point_or_body(rest) {
                        return accumulate(self, true, p, v);
                    }
                    if let Some((a, b)) = self.split2(
                        rest,
                        |s, x| s.is_point_or_body(x),
                        |s, x| s.is_point_or_body(x),
                    ) {
                        // on b from a: +F on b, -F on a
                        let (a, b) = (
                            self.point_or_body(&a).unwrap_or(a),
                            self.point_or_body(&b).unwrap_or(b),
                        );
                        let m1 = self.graph.num(-1.0);
                        let fr = frames!(self, n.span);
                        let neg = fr.scale(&mut self.graph, &v, m1);
                        accumulate(self, true, b, v)?;
                        return accumulate(self, true, a, neg);
                    }
                }
                "TORQUE" => {
                    if self.is_frame(rest) {
                        return accumulate(self, false, rest.to_string(), v);
                    }
                    if let Some((a, b)) =
                        self.split2(rest, |s, x| s.is_frame(x), |s, x| s.is_frame(x))
                    {
                        let m1 = self.graph.num(-1.0);
                        let fr = frames!(self, n.span);
                        let neg = fr.scale(&mut self.graph, &v, m1);
                        accumulate(self, false, b, v)?;
                        return accumulate(self, false, a, neg);
                    }
                }
                _ => {}
            }
            if is_vector_prefix(prefix)
                && rest.split('_').count() <= 2
                && (prefix != "A" && prefix != "P" || rest.contains('_'))
            {
                // the parts are not the declared points and frames
                let bad = rest.split('_').find(|x| !self.names.contains_key(x));
                if let Some(bad) = bad
                    && rest.split('_').any(|x| self.names.contains_key(x))
                {
                    let off = k.rfind(bad).unwrap_or(0);
                    let part = Name::new(
                        &n.text[off..off + bad.len()],
                        Span {
                            col: n.span.col + off,
                            start: n.span.start + off,
                            end: n.span.start + off + bad.len(),
                            ..n.span
                        },
                    );
                    return Err(self.unknown(&part));
                }
            }
        }
        // a user vector (vectors are named apart from scalars and frames:
        // `A>` and `A` are two names)
        let vk = format!("{k}>");
        match self.names.get(&vk).cloned() {
            Some(Binding::Value(old)) => {
                let nv = self.combine(op, old, Value::Vector(v), e.span)?;
                self.record(&vk, &nv);
                self.names.insert(vk, Binding::Value(nv));
                Ok(())
            }
            None => {
                let vn = Name::new(format!("{}>", n.text), n.span);
                let v = Value::Vector(v);
                self.record(&vk, &v);
                self.declare(&vn, Binding::Value(v))
            }
            Some(_) => Err(self.err(
                ErrorKind::Semantic,
                format!("cannot assign a vector to `{}`", n.text),
                n.span,
            )),
        }
    }

    fn command(&mut self, e: &Expr) -> R<()> {
        let ExprKind::Call(f, args) = &e.kind else {
            return Err(self.err(ErrorKind::Syntax, "expected a command", e.span));
        };
        let arity = |s: &Self, n: usize| -> R<()> {
            if args.len() != n {
                Err(s.err(
                    ErrorKind::Arity,
                    format!(
                        "{} takes {n} argument{}, got {}",
                        f.text.to_ascii_uppercase(),
                        if n == 1 { "" } else { "s" },
                        args.len()
                    ),
                    f.span,
                ))
            } else {
                Ok(())
            }
        };
        let name_arg = |s: &Self, i: usize| -> R<Name> {
            match &args[i].kind {
                ExprKind::Name(n, 0) => Ok(n.clone()),
                _ => Err(s.err(ErrorKind::Semantic, "expected a name", args[i].span)),
            }
        };
        match f.key().as_str() {
            "EULERPARAMETERS" => self.euler_parameters(f, args),
            "SIMPROT" => {
                self.mechanics_change("SIMPROT", f.span)?;
                arity(self, 4)?;
                let (pa, ch) = (name_arg(self, 0)?, name_arg(self, 1)?);
                let (pk, ck) = (self.frame_key(&pa)?, self.frame_key(&ch)?);
                let pid = self.frame_id(&pk, pa.span)?;
                if self.frame_ids.len() >= MAX_FRAMES {
                    return Err(self.err(
                        ErrorKind::Limit,
                        format!("more than {MAX_FRAMES} frames (the Newtonian frame included)"),
                        f.span,
                    ));
                }
                if self.frame_ids.contains_key(&ck) {
                    return Err(self.err(
                        ErrorKind::Unsupported,
                        format!(
                            "`{}` is already oriented (a frame is oriented once, from its parent)",
                            ch.text
                        ),
                        ch.span,
                    ));
                }
                let ax = self.scalar(&args[2])?;
                let axis = match self.graph.as_num(ax) {
                    Some(a) if [1.0, 2.0, 3.0, -1.0, -2.0, -3.0].contains(&a) => a,
                    _ => {
                        return Err(self.err(
                            ErrorKind::Semantic,
                            "the SIMPROT axis must be 1, 2 or 3 (or -1, -2, -3)",
                            args[2].span,
                        ));
                    }
                };
                let mut angle = self.scalar(&args[3])?;
                if axis < 0.0 {
                    angle = self.graph.neg(angle);
                }
                let rate = self.graph.time_derivative(angle, &self.rates);
                let fr_name = ck.to_ascii_lowercase();
                // an angle atan(z): cos = 1/√(1+z²), sin = z/√(1+z²), exact
                let atan_of = match self.graph.node(angle) {
                    crate::expr::Node::Call(crate::expr::Func::Atan, z) => Some(*z),
                    _ => None,
                };
                let (c, s) = match atan_of {
                    Some(z) => {
                        let z2 = self.graph.pow(z, 2.0);
                        let one_z2 = self.graph.add_terms(1.0, &[(z2, 1.0)]);
                        let c = self.graph.pow(one_z2, -0.5);
                        (c, self.graph.mul(z, c))
                    }
                    None => (self.graph.cos(angle), self.graph.sin(angle)),
                };
                let Some(fr) = self.frames.as_mut() else {
                    return Err(self.err(ErrorKind::Semantic, "no Newtonian frame", f.span));
                };
                let fid = fr.rotate_cos_sin(
                    &mut self.graph,
                    &fr_name,
                    pid,
                    axis.abs() as usize,
                    c,
                    s,
                    rate,
                );
                self.frame_ids.insert(ck.clone(), fid);
                self.simprot_parent.insert(ck, pk);
                self.sync_omegas(f.span)?;
                Ok(())
            }
            "V2PTS" | "A2PTS" | "V1PT" => {
                self.mechanics_change("V2PTS", f.span)?;
                arity(self, 4)?;
                let (nn, an, on, pn) = (
                    name_arg(self, 0)?,
                    name_arg(self, 1)?,
                    name_arg(self, 2)?,
                    name_arg(self, 3)?,
                );
                let (nk, ak) = (self.frame_key(&nn)?, self.frame_key(&an)?);
                let (ok, pk) = (self.point_key(&on)?, self.point_key(&pn)?);
                let r = self.position(&ok, &pk, e.span)?;
                let w = self.omega_in(&ak, &nk, e.span)?;
                let nid = self.frame_id(&nk, nn.span)?;
                match f.key().as_str() {
                    "V2PTS" => {
                        let vo = self.velocity(&ok, &nk, on.span)?;
                        let fr = frames!(self, e.span);
                        let v = fr.two_point(&mut self.graph, &vo, &w, &r, nid);
                        Self::set_in(&mut self.velocities, pk, nk, v);
                    }
                    "V1PT" => {
                        let vo = self.velocity(&ok, &nk, on.span)?;
                        let vpa = self.velocity(&pk, &ak, pn.span)?;
                        let fr = frames!(self, e.span);
                        let v = fr.two_point(&mut self.graph, &vo, &w, &r, nid);
                        let v = fr.add(&mut self.graph, &v, &vpa);
                        Self::set_in(&mut self.velocities, pk, nk, v);
                    }
                    _ => {
                        let ao = self.acceleration(&ok, &nk, on.span)?;
                        let alf = self.dt_vector(&w, &nk, e.span)?;
                        let fr = frames!(self, e.span);
                        let a1 = fr.cross_in(&mut self.graph, &alf, &r, nid);
                        let wr = fr.cross_in(&mut self.graph, &w, &r, nid);
                        let a2 = fr.cross_in(&mut self.graph, &w, &wr, nid);
                        let a = fr.add(&mut self.graph, &ao, &a1);
                        let a = fr.add(&mut self.graph, &a, &a2);
                        Self::set_in(&mut self.accelerations, pk, nk, a);
                    }
                }
                Ok(())
            }
            "FORCE" | "TORQUE" => {
                // the command forms FORCE(O/P, F>), FORCE(P, F>),
                // TORQUE(A/B, T>) and TORQUE(B, T>): the same as
                // FORCE_O_P> += F> (on P from O, its reaction on O) and so on
                arity(self, 2)?;
                let bad = |s: &Self| {
                    s.err(
                        ErrorKind::Syntax,
                        format!(
                            "{} takes a place (B, or A/B for the one on B from A) and a vector",
                            f.text.to_ascii_uppercase()
                        ),
                        args[0].span,
                    )
                };
                let name = |e: &Expr| match &e.kind {
                    ExprKind::Name(n, 0) => Some(n.text.clone()),
                    _ => None,
                };
                let places = match &args[0].kind {
                    ExprKind::Name(n, 0) => vec![n.text.clone()],
                    ExprKind::Chain(v) if v.len() == 2 && v[1].0 == BinOp::Div => {
                        match (name(&v[0].1), name(&v[1].1)) {
                            (Some(a), Some(b)) => vec![a, b],
                            _ => return Err(bad(self)),
                        }
                    }
                    _ => return Err(bad(self)),
                };
                let target = Name::new(format!("{}_{}", f.text, places.join("_")), args[0].span);
                self.assign_vector(&target, "+=", &args[1])
            }
            "GRAVITY" => {
                self.mechanics_change("GRAVITY", f.span)?;
                arity(self, 1)?;
                let g = self.vector(&args[0])?;
                self.gravity = Some(g);
                Ok(())
            }
            "KANE" => {
                if self.snapshot.is_none() {
                    self.take_snapshot()?;
                }
                if !args.is_empty() {
                    self.ignore("KANE's arguments (the speeds to solve for): the model's equations are M u' = f for the independent speeds");
                }
                Ok(())
            }
            "CONSTRAIN" => {
                self.mechanics_change("CONSTRAIN", f.span)?;
                arity(self, 1)?;
                let ExprKind::Index(m, speeds) = &args[0].kind else {
                    return Err(self.err(ErrorKind::Syntax, "CONSTRAIN takes a list of constraints and the dependent speeds: CONSTRAIN(DEPENDENT[U1, U2'])", args[0].span));
                };
                let vals = match self.names.get(&m.key()) {
                    Some(Binding::Value(Value::Matrix { data, .. })) => data.clone(),
                    Some(Binding::Value(Value::Scalar(x))) => vec![*x],
                    Some(_) => {
                        return Err(self.err(
                            ErrorKind::Semantic,
                            format!("`{}` is not a list of constraints", m.text),
                            m.span,
                        ));
                    }
                    None => return Err(self.unknown(m)),
                };
                let mut deps = Vec::new();
                for s in speeds {
                    match &s.kind {
                        ExprKind::Name(n, p) => {
                            if !matches!(self.names.get(&n.key()), Some(Binding::Var { kind: VarKind::Motion, .. })) {
                                return Err(self.err(ErrorKind::Semantic, format!("`{}` is not a motion variable", n.text), n.span));
                            }
                            deps.push((n.key(), *p, n.span));
                        }
                        _ => return Err(self.err(ErrorKind::Semantic, "a dependent speed is a motion variable (U1) or a coordinate's derivative (Q1')", s.span)),
                    }
                }
                if self.constrain.is_some() {
                    return Err(self.err(ErrorKind::Unsupported, "a second CONSTRAIN", f.span));
                }
                self.constrain = Some((vals, deps));
                Ok(())
            }
            "SOLVE" => {
                if args.len() < 2 {
                    return Err(self.err(
                        ErrorKind::Arity,
                        "SOLVE takes the equations and at least one unknown",
                        f.span,
                    ));
                }
                if let ExprKind::Name(z, 0) = &args[0].kind
                    && let Some(Binding::Value(Value::Kane)) = self.names.get(&z.key())
                {
                    self.ignore("SOLVE of Kane's equations: the model is M u' = f, solved numerically at every evaluation");
                    return Ok(());
                }
                let eqs = match self.value(&args[0])? {
                    Value::Scalar(x) => vec![x],
                    Value::Matrix { data, .. } => data,
                    _ => {
                        return Err(self.err(
                            ErrorKind::Semantic,
                            "SOLVE needs scalar equations",
                            args[0].span,
                        ));
                    }
                };
                let mut unknowns = Vec::new();
                for a in &args[1..] {
                    let ExprKind::Name(n, p) = &a.kind else {
                        return Err(self.err(
                            ErrorKind::Semantic,
                            "an unknown of SOLVE is a name",
                            a.span,
                        ));
                    };
                    let s = self.symbol_of(n, *p)?;
                    unknowns.push((n.key(), *p, s));
                }
                if eqs.len() != unknowns.len() {
                    return Err(self.err(
                        ErrorKind::Arity,
                        format!(
                            "SOLVE: {} equations for {} unknowns",
                            eqs.len(),
                            unknowns.len()
                        ),
                        f.span,
                    ));
                }
                let z = self.graph.num(0.0);
                let zero_map: Vec<(SymId, Id)> = unknowns.iter().map(|u| (u.2, z)).collect();
                let mut a = Vec::new();
                let mut b = Vec::new();
                for &eq in &eqs {
                    let mut row = Vec::new();
                    for u in &unknowns {
                        let c = self.graph.diff(eq, u.2);
                        for w in &unknowns {
                            let cc = self.graph.diff(c, w.2);
                            if !self.graph.is_num(cc, 0.0) {
                                return Err(self.err(
                                    ErrorKind::Semantic,
                                    "SOLVE: the equations are not linear in the unknowns",
                                    args[0].span,
                                ));
                            }
                        }
                        row.push(c);
                    }
                    a.push(row);
                    let r = self.graph.substitute(&[eq], &zero_map)[0];
                    b.push(self.graph.neg(r));
                }
                let x = kane::solve_linear(&mut self.graph, &a, &b)
                    .map_err(|e| self.err(ErrorKind::Semantic, format!("SOLVE: {e}"), f.span))?;
                for (u, xi) in unknowns.iter().zip(x) {
                    self.solutions.insert((u.0.clone(), u.1), xi);
                }
                Ok(())
            }
            _ => {
                let k = f.key();
                if FUNCTIONS.contains(&k.as_str())
                    || matches!(k.as_str(), "FR" | "FRSTAR" | "INERTIA")
                {
                    Err(self.err(
                        ErrorKind::Unsupported,
                        format!(
                            "`{}` is a function, not a command (assign its value)",
                            f.text
                        ),
                        f.span,
                    ))
                } else {
                    Err(self.err(
                        ErrorKind::Unsupported,
                        format!("unsupported command `{}`", f.text),
                        f.span,
                    ))
                }
            }
        }
    }

    /// The symbol a name (with primes) stands for.
    fn symbol_of(&self, n: &Name, primes: usize) -> R<SymId> {
        match self.names.get(&n.key()) {
            Some(Binding::Constant { sym, .. }) if primes == 0 => Ok(*sym),
            Some(Binding::Var { levels, .. }) if primes < levels.len() => Ok(levels[primes]),
            Some(_) => Err(self.err(
                ErrorKind::Semantic,
                format!("`{}` is not a symbol", n.text),
                n.span,
            )),
            None => Err(self.unknown(n)),
        }
    }

    fn input(&mut self, items: &[(Name, usize, Expr, Option<Unit>)]) -> R<()> {
        for (n, primes, e, unit) in items {
            let v = self.scalar(e)?;
            let Some(mut x) = self.graph.as_num(v) else {
                return Err(self.err(
                    ErrorKind::Semantic,
                    "an INPUT value must be a number",
                    e.span,
                ));
            };
            if let Some(u) = unit {
                x *= self.unit_factor(u)?;
            }
            let k = n.key();
            match k.as_str() {
                "TFINAL" => self.run.tfinal = Some(x),
                "INTEGSTP" => self.run.integstp = Some(x),
                "ABSERR" => self.run.abserr = Some(x),
                "RELERR" => self.run.relerr = Some(x),
                "TINITIAL" => self.run.tinitial = Some(x),
                "PRINTINT" => self.run.printint = Some(x),
                _ => {
                    match self.names.get(&k) {
                        Some(Binding::Constant { sym, .. }) if *primes == 0 => {
                            let name = self.graph.symbol_name(*sym).to_string();
                            self.run.values.insert(name, x);
                        }
                        Some(Binding::Var { levels, .. }) if *primes < levels.len() => {
                            let name = self.graph.symbol_name(levels[*primes]).to_string();
                            self.run.values.insert(name, x);
                        }
                        Some(_) => {
                            return Err(self.err(ErrorKind::Semantic, format!("INPUT takes a constant, a variable or a setting; `{}` is neither", n.text), n.span));
                        }
                        None => return Err(self.unknown(n)),
                    }
                }
            }
        }
        Ok(())
    }

    /// The SI value of one of `u`: `DEG` is π/180, `DEG/SEC` too, `CM` 0.01.
    fn unit_factor(&self, u: &Unit) -> R<f64> {
        let mut f = 1.0f64;
        for (n, e) in &u.parts {
            let base = match n.key().as_str() {
                "DEG" | "DEGREE" | "DEGREES" => std::f64::consts::PI / 180.0,
                "RAD" | "RADIAN" | "RADIANS" | "M" | "METER" | "METERS" | "KG" | "S" | "SEC"
                | "SECOND" | "SECONDS" | "N" | "NEWTON" | "NEWTONS" | "J" | "JOULE" | "JOULES"
                | "W" | "WATT" | "WATTS" | "UNITLESS" => 1.0,
                "CM" => 0.01,
                "MM" => 0.001,
                "KM" => 1000.0,
                "G" | "GRAM" | "GRAMS" => 0.001,
                "REV" | "REVS" => 2.0 * std::f64::consts::PI,
                "RPM" => 2.0 * std::f64::consts::PI / 60.0,
                "MIN" => 60.0,
                "HR" | "HOUR" | "HOURS" => 3600.0,
                _ => {
                    return Err(self.err(
                        ErrorKind::Unsupported,
                        format!("unknown unit `{}`", n.text),
                        n.span,
                    ));
                }
            };
            f *= base.powi(*e);
        }
        Ok(f)
    }

    fn output(&mut self, items: &[(Expr, Option<Unit>)]) -> R<()> {
        for (e, unit) in items {
            let name = match &e.kind {
                ExprKind::Name(n, p) => {
                    format!("{}{}", n.text.to_ascii_lowercase(), "_d".repeat(*p))
                }
                ExprKind::Vector(n) => n.text.to_ascii_lowercase(),
                _ => {
                    return Err(self.err(
                        ErrorKind::Unsupported,
                        "an OUTPUT is a name (assign an expression to a name first)",
                        e.span,
                    ));
                }
            };
            let mut vals = match self.value(e)? {
                Value::Scalar(x) => vec![x],
                Value::Matrix { data, .. } => data,
                Value::Vector(v) => {
                    let fr = frames!(self, e.span);
                    fr.express(&mut self.graph, &v, fr.root()).to_vec()
                }
                Value::Dyadic(d) => {
                    let root = frames!(self, e.span).root();
                    let d = self.dy_express(&d, root, e.span)?;
                    d.m.iter().flatten().copied().collect()
                }
                Value::Kane => {
                    return Err(self.err(
                        ErrorKind::Unsupported,
                        "OUTPUT of the equations of motion",
                        e.span,
                    ));
                }
            };
            if let Some(u) = unit {
                // SI values shown in the unit
                let f = 1.0 / self.unit_factor(u)?;
                if f != 1.0 {
                    vals = vals.into_iter().map(|v| self.graph.scale(f, v)).collect();
                }
            }
            if self.outputs.iter().any(|(n, _, _)| *n == name) {
                return Err(self.err(
                    ErrorKind::Semantic,
                    format!("a second output named `{name}`"),
                    e.span,
                ));
            }
            self.outputs.push((name, vals, e.span));
        }
        Ok(())
    }

    // ----------------------------------------------------------- the system

    fn all_bodies(&mut self, at: Span) -> R<Vec<Body>> {
        let root = self
            .root_name
            .clone()
            .ok_or_else(|| self.err(ErrorKind::Semantic, "no Newtonian frame", at))?;
        let mut out = Vec::new();
        let keys: Vec<(String, Binding)> = self
            .order
            .iter()
            .filter_map(|k| self.names.get(k).map(|b| (k.to_string(), b.clone())))
            .collect();
        for (k, b) in keys {
            let (point, body) = match b {
                Binding::Body => (format!("{k}O"), true),
                Binding::Particle => (k.clone(), false),
                _ => continue,
            };
            let disp = self.display.show(&k).to_string();
            let mass = *self.masses.get(&k).ok_or_else(|| {
                self.err(
                    ErrorKind::Semantic,
                    format!("`{disp}` has no mass (MASS {disp} = ...)"),
                    at,
                )
            })?;
            let velocity = self.velocity(&point, &root, at)?;
            let (angular_velocity, inertia) = if body {
                let w = self.abs_omega(&k, at, 0)?;
                let m = *self.inertias.get(&k).ok_or_else(|| {
                    self.err(
                        ErrorKind::Semantic,
                        format!("body `{disp}` has no INERTIA"),
                        at,
                    )
                })?;
                let fid = self.frame_id(&k, at)?;
                (w, Some(Dyadic { frame: fid, m }))
            } else {
                (Vector::zero(), None)
            };
            out.push(Body {
                name: disp.to_ascii_lowercase(),
                mass,
                velocity,
                angular_velocity,
                inertia,
            });
        }
        Ok(out)
    }

    fn take_snapshot(&mut self) -> R<()> {
        let at = self.stmt;
        if self.snapshot.is_some() {
            return Err(self.err(
                ErrorKind::Unsupported,
                "the equations of motion are formed once (a second FR() + FRSTAR() or KANE())",
                at,
            ));
        }
        let omegas = self.sync_omegas(at)?;
        let root = self
            .root_name
            .clone()
            .ok_or_else(|| self.err(ErrorKind::Semantic, "no Newtonian frame", at))?;
        let bodies = self.all_bodies(at)?;
        let mut loads = Vec::new();
        if let Some(gv) = self.gravity.clone() {
            for b in &bodies {
                let fr = frames!(self, at);
                let f = fr.scale(&mut self.graph, &gv, b.mass);
                loads.push(Load::Force {
                    velocity: b.velocity.clone(),
                    force: f,
                });
            }
        }
        for (p, f) in self.forces.clone() {
            let velocity = self.velocity(&p, &root, at)?;
            loads.push(Load::Force { velocity, force: f });
        }
        for (a, t) in self.torques.clone() {
            let angular_velocity = self.abs_omega(&a, at, 0)?;
            loads.push(Load::Torque {
                angular_velocity,
                torque: t,
            });
        }
        let (constraints, dependent) = self.constrain.clone().unwrap_or_default();
        self.snapshot = Some(Snapshot {
            bodies,
            loads,
            omegas,
            constraints,
            dependent,
            span: at,
        });
        Ok(())
    }

    /// Kinetic energy of every body and particle as they stand.
    fn kinetic_energy(&mut self, at: Span) -> R<Id> {
        self.sync_omegas(at)?;
        let bodies = self.all_bodies(at)?;
        let mut terms = Vec::new();
        for b in &bodies {
            let fr = frames!(self, at);
            let v2 = fr.dot(&mut self.graph, &b.velocity, &b.velocity);
            let t = self.graph.mul(b.mass, v2);
            terms.push((t, 0.5));
            if let Some(d) = &b.inertia {
                let iw = fr.dyadic_dot(&mut self.graph, d, &b.angular_velocity);
                let r = fr.dot_in(&mut self.graph, &b.angular_velocity, &iw, d.frame);
                terms.push((r, 0.5));
            }
        }
        Ok(self.graph.add_terms(0.0, &terms))
    }

    // ------------------------------------------------------------ expressions

    fn scalar(&mut self, e: &Expr) -> R<Id> {
        match self.value(e)? {
            Value::Scalar(x) => Ok(x),
            Value::Matrix {
                rows: 1,
                cols: 1,
                data,
            } => Ok(data[0]),
            v => Err(self.err(
                ErrorKind::Semantic,
                format!("expected a scalar, found {}", kind_name(&v)),
                e.span,
            )),
        }
    }

    fn vector(&mut self, e: &Expr) -> R<Vector> {
        match self.value(e)? {
            Value::Vector(v) => Ok(v),
            v => Err(self.err(
                ErrorKind::Semantic,
                format!("expected a vector, found {}", kind_name(&v)),
                e.span,
            )),
        }
    }

    fn name_value(&mut self, n: &Name, primes: usize) -> R<Value> {
        let k = n.upper();
        // a variable's level without cloning its binding (the common case)
        if let Some(Binding::Var { levels, .. }) = self.names.get(k)
            && primes + 1 < levels.len()
        {
            let s = levels[primes];
            return Ok(Value::Scalar(self.graph.sym(s)));
        }
        if let Some(b) = self.names.get(k).cloned() {
            return match b {
                Binding::Constant { sym, .. } => {
                    if primes > 0 {
                        Ok(Value::Scalar(self.graph.num(0.0)))
                    } else {
                        Ok(Value::Scalar(self.graph.sym(sym)))
                    }
                }
                Binding::Known(x) => Ok(Value::Scalar(if primes > 0 {
                    self.graph.num(0.0)
                } else {
                    x
                })),
                Binding::Var { levels, .. } => {
                    if primes + 1 >= levels.len() {
                        return Err(self.err(
                            ErrorKind::Semantic,
                            format!(
                                "`{}` has derivatives declared to order {}",
                                n.text,
                                levels.len() - 1 - EXTRA_LEVELS
                            ),
                            n.span,
                        ));
                    }
                    Ok(Value::Scalar(self.graph.sym(levels[primes])))
                }
                Binding::Value(v) => {
                    let mut v = v;
                    for _ in 0..primes {
                        v = match v {
                            Value::Scalar(x) => {
                                Value::Scalar(self.graph.time_derivative(x, &self.rates))
                            }
                            Value::Matrix { rows, cols, data } => {
                                let d = data
                                    .iter()
                                    .map(|&x| self.graph.time_derivative(x, &self.rates))
                                    .collect();
                                Value::Matrix {
                                    rows,
                                    cols,
                                    data: d,
                                }
                            }
                            _ => {
                                return Err(self.err(
                                    ErrorKind::Semantic,
                                    "a vector's derivative needs a frame: DT(V>, N)",
                                    n.span,
                                ));
                            }
                        };
                    }
                    Ok(v)
                }
                _ => Err(self.err(
                    ErrorKind::Semantic,
                    format!(
                        "`{}` is a frame, body, particle or point, not a value",
                        n.text
                    ),
                    n.span,
                )),
            };
        }
        if primes == 0
            && let Some((a, b)) = self.split2(k, |s, x| s.is_frame(x), |s, x| s.is_frame(x))
        {
            // a direction cosine matrix: entry (i, j) = a_i . b_j
            let (fa, fb) = (self.frame_id(&a, n.span)?, self.frame_id(&b, n.span)?);
            let fr = frames!(self, n.span);
            let mut data = Vec::with_capacity(9);
            for i in 1..=3 {
                let ai = fr.unit(&mut self.graph, fa, i);
                for j in 1..=3 {
                    let bj = fr.unit(&mut self.graph, fb, j);
                    data.push(fr.dot_in(&mut self.graph, &ai, &bj, fa));
                }
            }
            return Ok(Value::Matrix {
                rows: 3,
                cols: 3,
                data,
            });
        }
        match k {
            "T" if primes == 0 => {
                let s = match self.time {
                    Some(s) => s,
                    None => {
                        let s = self.new_symbol("t", n.span)?;
                        self.time = Some(s);
                        // dt/dt = 1 in every time derivative
                        let one = self.graph.num(1.0);
                        self.rates.push((s, one));
                        s
                    }
                };
                Ok(Value::Scalar(self.graph.sym(s)))
            }
            "PI" if primes == 0 => Ok(Value::Scalar(self.graph.num(std::f64::consts::PI))),
            _ => Err(self.unknown(n)),
        }
    }

    /// Evaluates an expression.
    pub(crate) fn value(&mut self, e: &Expr) -> R<Value> {
        match &e.kind {
            ExprKind::Num(v) => Ok(Value::Scalar(self.graph.num(*v))),
            ExprKind::Name(n, p) => self.name_value(n, *p),
            ExprKind::Vector(n) => Ok(Value::Vector(self.vector_name(n)?)),
            ExprKind::UnitDyadic => {
                let root = frames!(self, e.span).root();
                let (z, one) = (self.graph.num(0.0), self.graph.num(1.0));
                let mut m = [[z; 3]; 3];
                for (i, row) in m.iter_mut().enumerate() {
                    row[i] = one;
                }
                Ok(Value::Dyadic(Dyadic { frame: root, m }))
            }
            ExprKind::Dyadic(n) => self.dyadic_name(n),
            ExprKind::ZeroVec => Ok(Value::Vector(Vector::zero())),
            ExprKind::Neg(a) => {
                let v = self.value(a)?;
                let m1 = Value::Scalar(self.graph.num(-1.0));
                self.binop(BinOp::Mul, m1, v, e.span)
            }
            ExprKind::Chain(v) if matches!(v.get(1), Some((BinOp::Add | BinOp::Sub, _))) => {
                let (first, rest) = (&v[0].1, &v[1..]);
                // a sum of scalars is gathered and made once (`add_terms`
                // sums like terms left to right, as the pairwise sums would,
                // without storing each partial sum as a node of the graph);
                // a term `x*c` with a number `c` is the term (x, c), without
                // the node c·x (the sum flattens c·x to the same terms)
                let mut acc = self.sum_operand(first)?;
                // (a reused buffer: a sum inside an operand takes its own)
                let mut terms = std::mem::take(&mut self.terms_buf);
                terms.clear();
                for (op, x) in rest {
                    let y = self.sum_operand(x)?;
                    match (acc.term(), y.term(), op) {
                        (Some(a), Some((b, c)), BinOp::Add | BinOp::Sub) => {
                            if terms.is_empty() {
                                terms.push(a);
                            }
                            terms.push((b, if *op == BinOp::Add { c } else { -c }));
                        }
                        _ => {
                            let mut a = if terms.is_empty() {
                                acc.value(&mut self.graph)
                            } else {
                                Value::Scalar(self.graph.add_terms(0.0, &terms))
                            };
                            terms.clear();
                            let b = y.value(&mut self.graph);
                            a = self.binop(*op, a, b, e.span)?;
                            acc = Operand::Value(a);
                        }
                    }
                }
                if !terms.is_empty() {
                    acc = Operand::Value(Value::Scalar(self.graph.add_terms(0.0, &terms)));
                }
                self.terms_buf = terms;
                Ok(acc.value(&mut self.graph))
            }
            ExprKind::Chain(v) => {
                let (first, rest) = (&v[0].1, &v[1..]);
                let mut acc = self.value(first)?;
                for (op, x) in rest {
                    let y = self.value(x)?;
                    acc = self.binop(*op, acc, y, e.span)?;
                }
                Ok(acc)
            }
            ExprKind::Bin(op, a, b) => {
                if *op == BinOp::Pow {
                    let base = self.value(a)?;
                    let ex = self.scalar(b)?;
                    let Some(x) = self.graph.as_num(ex) else {
                        return Err(self.err(
                            ErrorKind::Unsupported,
                            "an exponent must be a number",
                            b.span,
                        ));
                    };
                    return match base {
                        Value::Scalar(s) => Ok(Value::Scalar(self.graph.pow(s, x))),
                        v => Err(self.err(
                            ErrorKind::Semantic,
                            format!("cannot raise {} to a power", kind_name(&v)),
                            a.span,
                        )),
                    };
                }
                let x = self.value(a)?;
                let y = self.value(b)?;
                self.binop(*op, x, y, e.span)
            }
            ExprKind::Matrix(rows) => {
                let cols = rows[0].len();
                if rows.iter().any(|r| r.len() != cols) {
                    return Err(self.err(
                        ErrorKind::Semantic,
                        "the rows of a matrix differ in length",
                        e.span,
                    ));
                }
                let mut data = Vec::new();
                for r in rows {
                    for x in r {
                        data.push(self.scalar(x)?);
                    }
                }
                Ok(Value::Matrix {
                    rows: rows.len(),
                    cols,
                    data,
                })
            }
            ExprKind::Index(n, args) => {
                let v = self.name_value(n, 0)?;
                let mut ij = Vec::new();
                for a in args {
                    ij.push(self.index_value(a)?);
                }
                let Value::Matrix { rows, cols, data } = v else {
                    return Err(self.err(
                        ErrorKind::Semantic,
                        format!("`{}` is not a matrix", n.text),
                        n.span,
                    ));
                };
                let (i, j) = match ij.as_slice() {
                    [i] if cols == 1 => (*i, 1),
                    [j] if rows == 1 => (1, *j),
                    [i, j] => (*i, *j),
                    _ => {
                        return Err(self.err(
                            ErrorKind::Arity,
                            "a matrix takes one index (a row or column) or two",
                            n.span,
                        ));
                    }
                };
                if i > rows || j > cols {
                    return Err(self.err(
                        ErrorKind::Semantic,
                        format!(
                            "index ({i}, {j}) outside the {rows}×{cols} matrix `{}`",
                            n.text
                        ),
                        e.span,
                    ));
                }
                Ok(Value::Scalar(data[(i - 1) * cols + (j - 1)]))
            }
            ExprKind::Call(f, args) => self.call(f, args, e.span),
        }
    }

    /// An operand of a sum: `x*c` or `c*x` with `c` written as a number
    /// and `x` a scalar that is not one is kept as the term (x, c) (the
    /// product's node, c·x, is made only if something else needs it);
    /// anything else is its value.
    fn sum_operand(&mut self, e: &Expr) -> R<Operand> {
        if let ExprKind::Chain(v) = &e.kind
            && let [(_, a), (BinOp::Mul, b)] = v.as_slice()
            && (matches!(a.kind, ExprKind::Num(_)) || matches!(b.kind, ExprKind::Num(_)))
        {
            let (va, vb) = (self.value(a)?, self.value(b)?);
            if let (Value::Scalar(ia), Value::Scalar(ib)) = (&va, &vb) {
                let (x, k) = if matches!(b.kind, ExprKind::Num(_)) {
                    (*ia, *ib)
                } else {
                    (*ib, *ia)
                };
                if let (None, Some(c)) = (self.graph.as_num(x), self.graph.as_num(k)) {
                    return Ok(Operand::Scaled {
                        a: *ia,
                        b: *ib,
                        x,
                        c,
                    });
                }
            }
            return Ok(Operand::Value(self.binop(BinOp::Mul, va, vb, e.span)?));
        }
        Ok(Operand::Value(self.value(e)?))
    }

    #[allow(clippy::needless_range_loop)]
    fn binop(&mut self, op: BinOp, x: Value, y: Value, at: Span) -> R<Value> {
        use Value::*;
        let g = &mut self.graph;
        Ok(match (op, x, y) {
            (BinOp::Add, Scalar(a), Scalar(b)) => Scalar(g.add(a, b)),
            (BinOp::Sub, Scalar(a), Scalar(b)) => Scalar(g.sub(a, b)),
            (BinOp::Mul, Scalar(a), Scalar(b)) => Scalar(g.mul(a, b)),
            (BinOp::Div, Scalar(a), Scalar(b)) => Scalar(g.div(a, b)),
            (BinOp::Add | BinOp::Sub, Vector(a), Vector(b)) => {
                if a.terms.is_empty() && b.terms.is_empty() {
                    Vector(a)
                } else {
                    let fr = frames!(self, at);
                    Vector(if op == BinOp::Add {
                        fr.add(&mut self.graph, &a, &b)
                    } else {
                        fr.sub(&mut self.graph, &a, &b)
                    })
                }
            }
            (BinOp::Mul, Scalar(k), Vector(v)) | (BinOp::Mul, Vector(v), Scalar(k)) => {
                if v.terms.is_empty() {
                    Vector(v)
                } else {
                    let fr = frames!(self, at);
                    Vector(fr.scale(&mut self.graph, &v, k))
                }
            }
            (BinOp::Div, Vector(v), Scalar(k)) => {
                if v.terms.is_empty() {
                    Vector(v)
                } else {
                    let inv = g.pow(k, -1.0);
                    let fr = frames!(self, at);
                    Vector(fr.scale(&mut self.graph, &v, inv))
                }
            }
            (
                BinOp::Add | BinOp::Sub,
                Matrix {
                    rows,
                    cols,
                    data: a,
                },
                Matrix {
                    rows: r2,
                    cols: c2,
                    data: b,
                },
            ) => {
                if rows != r2 || cols != c2 {
                    return Err(self.err(
                        ErrorKind::Semantic,
                        format!("cannot add a {rows}×{cols} and a {r2}×{c2} matrix"),
                        at,
                    ));
                }
                let data = a
                    .iter()
                    .zip(&b)
                    .map(|(&x, &y)| {
                        if op == BinOp::Add {
                            g.add(x, y)
                        } else {
                            g.sub(x, y)
                        }
                    })
                    .collect();
                Matrix { rows, cols, data }
            }
            (BinOp::Mul, Scalar(k), Matrix { rows, cols, data })
            | (BinOp::Mul, Matrix { rows, cols, data }, Scalar(k)) => {
                let data = data.iter().map(|&x| g.mul(k, x)).collect();
                Matrix { rows, cols, data }
            }
            (BinOp::Div, Matrix { rows, cols, data }, Scalar(k)) => {
                let data = data.iter().map(|&x| g.div(x, k)).collect();
                Matrix { rows, cols, data }
            }
            (
                BinOp::Mul,
                Matrix {
                    rows,
                    cols,
                    data: a,
                },
                Matrix {
                    rows: r2,
                    cols: c2,
                    data: b,
                },
            ) => {
                if cols != r2 {
                    return Err(self.err(
                        ErrorKind::Semantic,
                        format!("cannot multiply a {rows}×{cols} by a {r2}×{c2} matrix"),
                        at,
                    ));
                }
                let mut data = Vec::with_capacity(rows * c2);
                for i in 0..rows {
                    for j in 0..c2 {
                        let p: Vec<Id> = (0..cols)
                            .map(|k| g.mul(a[i * cols + k], b[k * c2 + j]))
                            .collect();
                        data.push(g.sum(&p));
                    }
                }
                Matrix {
                    rows,
                    cols: c2,
                    data,
                }
            }
            (BinOp::Add | BinOp::Sub, Dyadic(a), Dyadic(b)) => {
                let b = self.dy_express(&b, a.frame, at)?;
                let mut m = a.m;
                for i in 0..3 {
                    for j in 0..3 {
                        m[i][j] = if op == BinOp::Add {
                            self.graph.add(a.m[i][j], b.m[i][j])
                        } else {
                            self.graph.sub(a.m[i][j], b.m[i][j])
                        };
                    }
                }
                Dyadic(crate::frame::Dyadic { frame: a.frame, m })
            }
            (BinOp::Mul, Scalar(k), Dyadic(d)) | (BinOp::Mul, Dyadic(d), Scalar(k)) => {
                let m = d.m.map(|row| row.map(|x| self.graph.mul(k, x)));
                Dyadic(crate::frame::Dyadic { frame: d.frame, m })
            }
            (BinOp::Div, Dyadic(d), Scalar(k)) => {
                let m = d.m.map(|row| row.map(|x| self.graph.div(x, k)));
                Dyadic(crate::frame::Dyadic { frame: d.frame, m })
            }
            (BinOp::Mul, Vector(a), Vector(b)) => Dyadic(self.outer(&a, &b, at)?),
            (_, a, b) => {
                let opn = match op {
                    BinOp::Add => "add",
                    BinOp::Sub => "subtract",
                    BinOp::Mul => "multiply",
                    BinOp::Div => "divide",
                    BinOp::Pow => "raise",
                };
                return Err(self.err(
                    ErrorKind::Semantic,
                    format!("cannot {opn} {} and {}", kind_name(&a), kind_name(&b)),
                    at,
                ));
            }
        })
    }

    fn call(&mut self, f: &Name, args: &[Expr], at: Span) -> R<Value> {
        let k = f.upper();
        let arity = |s: &Self, lo: usize, hi: usize| -> R<()> {
            if args.len() < lo || args.len() > hi {
                let want = if lo == hi {
                    format!("{lo}")
                } else {
                    format!("{lo} to {hi}")
                };
                Err(s.err(
                    ErrorKind::Arity,
                    format!(
                        "{} takes {want} argument{}, got {}",
                        k,
                        if hi == 1 { "" } else { "s" },
                        args.len()
                    ),
                    f.span,
                ))
            } else {
                Ok(())
            }
        };
        let func = match k {
            "SIN" => Some(crate::expr::Func::Sin),
            "COS" => Some(crate::expr::Func::Cos),
            "TAN" => Some(crate::expr::Func::Tan),
            "EXP" => Some(crate::expr::Func::Exp),
            "LOG" | "LN" => Some(crate::expr::Func::Ln),
            "ABS" => Some(crate::expr::Func::Abs),
            _ => None,
        };
        if let Some(func) = func {
            arity(self, 1, 1)?;
            let a = self.scalar(&args[0])?;
            return Ok(Value::Scalar(self.graph.call(func, a)));
        }
        match k {
            "SQRT" => {
                arity(self, 1, 1)?;
                let a = self.scalar(&args[0])?;
                Ok(Value::Scalar(self.graph.sqrt(a)))
            }
            "ATAN" => {
                arity(self, 1, 1)?;
                let z = self.scalar(&args[0])?;
                Ok(Value::Scalar(self.graph.atan(z)))
            }
            "ATAN2" => {
                // atan2(y, x) = 2 atan(y / (√(x² + y²) + x)): the angle in
                // (−π, π), through the one-argument atan (not defined on the
                // negative x axis, where the angle jumps)
                arity(self, 2, 2)?;
                let y = self.scalar(&args[0])?;
                let x = self.scalar(&args[1])?;
                let (x2, y2) = (self.graph.pow(x, 2.0), self.graph.pow(y, 2.0));
                let r2 = self.graph.add(x2, y2);
                let r = self.graph.sqrt(r2);
                let den = self.graph.add(r, x);
                let q = self.graph.div(y, den);
                let half = self.graph.atan(q);
                Ok(Value::Scalar(self.graph.scale(2.0, half)))
            }
            "ASIN" | "ACOS" => {
                // asin(x) = atan(x / √(1 − x²)), acos(x) = π/2 − asin(x)
                arity(self, 1, 1)?;
                let x = self.scalar(&args[0])?;
                let x2 = self.graph.pow(x, 2.0);
                let c2 = self.graph.add_terms(1.0, &[(x2, -1.0)]);
                let c = self.graph.sqrt(c2);
                let q = self.graph.div(x, c);
                let asin = self.graph.atan(q);
                Ok(Value::Scalar(if k == "ASIN" {
                    asin
                } else {
                    self.graph
                        .add_terms(std::f64::consts::FRAC_PI_2, &[(asin, -1.0)])
                }))
            }
            "DOT" => {
                arity(self, 2, 2)?;
                let (va, vb) = (self.value(&args[0])?, self.value(&args[1])?);
                let (a, b) = match (va, vb) {
                    (Value::Vector(a), Value::Vector(b)) => (a, b),
                    (Value::Dyadic(d), Value::Vector(v)) => {
                        // D . v, on D's basis
                        let fr = frames!(self, at);
                        return Ok(Value::Vector(fr.dyadic_dot(&mut self.graph, &d, &v)));
                    }
                    (Value::Vector(v), Value::Dyadic(d)) => {
                        // v . D = D^T . v
                        let t = Dyadic {
                            frame: d.frame,
                            m: [0, 1, 2].map(|i| [0, 1, 2].map(|j| d.m[j][i])),
                        };
                        let fr = frames!(self, at);
                        return Ok(Value::Vector(fr.dyadic_dot(&mut self.graph, &t, &v)));
                    }
                    (x, y) => {
                        return Err(self.err(
                            ErrorKind::Semantic,
                            format!("DOT of {} and {}", kind_name(&x), kind_name(&y)),
                            at,
                        ));
                    }
                };
                if a.terms.is_empty() || b.terms.is_empty() {
                    return Ok(Value::Scalar(self.graph.num(0.0)));
                }
                // the same two vectors give the same node (the graph and the
                // frames' orientations only grow): dotted once
                let mut key = std::mem::take(&mut self.dot_key);
                key.clear();
                for v in [&a, &b] {
                    for (f, c) in &v.terms {
                        key.extend([f.0 as u32, c[0].0, c[1].0, c[2].0]);
                    }
                    key.push(u32::MAX);
                }
                if let Some(&d) = self.dots.get(key.as_slice()) {
                    self.dot_key = key;
                    return Ok(Value::Scalar(d));
                }
                let fr = frames!(self, at);
                let d = fr.dot_by_terms(&mut self.graph, &a, &b);
                self.dots.insert(key.clone(), d);
                self.dot_key = key;
                Ok(Value::Scalar(d))
            }
            "CROSS" => {
                arity(self, 2, 2)?;
                let (a, b) = (self.vector(&args[0])?, self.vector(&args[1])?);
                if a.terms.is_empty() || b.terms.is_empty() {
                    return Ok(Value::Vector(Vector::zero()));
                }
                let fr = frames!(self, at);
                Ok(Value::Vector(fr.cross(&mut self.graph, &a, &b)))
            }
            "MAG" | "UNITVEC" => {
                arity(self, 1, 1)?;
                let a = self.vector(&args[0])?;
                if a.terms.is_empty() {
                    return if k == "MAG" {
                        Ok(Value::Scalar(self.graph.num(0.0)))
                    } else {
                        Err(self.err(
                            ErrorKind::Semantic,
                            "UNITVEC of the zero vector",
                            args[0].span,
                        ))
                    };
                }
                let fr = frames!(self, at);
                let d = fr.dot_by_terms(&mut self.graph, &a, &a);
                let m = self.graph.sqrt(d);
                if k == "MAG" {
                    Ok(Value::Scalar(m))
                } else {
                    let inv = self.graph.pow(m, -1.0);
                    Ok(Value::Vector(fr.scale(&mut self.graph, &a, inv)))
                }
            }
            "EXPRESS" => {
                arity(self, 2, 2)?;
                let v = self.value(&args[0])?;
                let ExprKind::Name(fnm, 0) = &args[1].kind else {
                    return Err(self.err(
                        ErrorKind::Semantic,
                        "EXPRESS's second argument is a frame",
                        args[1].span,
                    ));
                };
                let fk = self.frame_key(fnm)?;
                let fid = self.frame_id(&fk, fnm.span)?;
                match v {
                    Value::Vector(v) if v.terms.is_empty() => Ok(Value::Vector(v)),
                    Value::Vector(v) => {
                        let fr = frames!(self, at);
                        let c = fr.express(&mut self.graph, &v, fid);
                        Ok(Value::Vector(
                            fr.simplify(&mut self.graph, &Vector::new(fid, c)),
                        ))
                    }
                    Value::Dyadic(d) => Ok(Value::Dyadic(self.dy_express(&d, fid, at)?)),
                    other => Ok(other),
                }
            }
            "DT" => {
                arity(self, 1, 2)?;
                let v = self.value(&args[0])?;
                match (v, args.len()) {
                    (Value::Scalar(x), 1) => {
                        Ok(Value::Scalar(self.graph.time_derivative(x, &self.rates)))
                    }
                    (Value::Matrix { rows, cols, data }, 1) => {
                        let d = data
                            .iter()
                            .map(|&x| self.graph.time_derivative(x, &self.rates))
                            .collect();
                        Ok(Value::Matrix {
                            rows,
                            cols,
                            data: d,
                        })
                    }
                    (Value::Vector(v), 2) => {
                        let ExprKind::Name(fnm, 0) = &args[1].kind else {
                            return Err(self.err(
                                ErrorKind::Semantic,
                                "DT's second argument is a frame",
                                args[1].span,
                            ));
                        };
                        let fk = self.frame_key(fnm)?;
                        Ok(Value::Vector(self.dt_vector(&v, &fk, at)?))
                    }
                    (Value::Vector(_), _) => Err(self.err(
                        ErrorKind::Arity,
                        "DT of a vector takes the frame: DT(V>, N)",
                        f.span,
                    )),
                    (v, _) => Err(self.err(
                        ErrorKind::Arity,
                        format!("DT of {} takes one argument", kind_name(&v)),
                        f.span,
                    )),
                }
            }
            "D" => {
                arity(self, 2, 2)?;
                let v = self.value(&args[0])?;
                let ExprKind::Name(n, p) = &args[1].kind else {
                    return Err(self.err(
                        ErrorKind::Semantic,
                        "D's second argument is a name",
                        args[1].span,
                    ));
                };
                let s = self.symbol_of(n, *p)?;
                match v {
                    Value::Scalar(x) => Ok(Value::Scalar(self.graph.diff(x, s))),
                    Value::Matrix { rows, cols, data } => {
                        let d = data.iter().map(|&x| self.graph.diff(x, s)).collect();
                        Ok(Value::Matrix {
                            rows,
                            cols,
                            data: d,
                        })
                    }
                    Value::Vector(v) => {
                        if v.terms.is_empty() {
                            return Ok(Value::Vector(v));
                        }
                        let fr = frames!(self, at);
                        Ok(Value::Vector(fr.partial(&mut self.graph, &v, s)))
                    }
                    Value::Dyadic(d) => {
                        let mut m = d.m;
                        for row in &mut m {
                            for x in row.iter_mut() {
                                *x = self.graph.diff(*x, s);
                            }
                        }
                        Ok(Value::Dyadic(Dyadic { frame: d.frame, m }))
                    }
                    Value::Kane => Err(self.err(
                        ErrorKind::Unsupported,
                        "D of the equations of motion",
                        args[0].span,
                    )),
                }
            }
            "EXPLICIT" => {
                arity(self, 1, 1)?;
                // the coordinates' derivatives are replaced by the kinematic
                // equations in the whole model at the end
                self.value(&args[0])
            }
            "TRANSPOSE" => {
                arity(self, 1, 1)?;
                match self.value(&args[0])? {
                    Value::Matrix { rows, cols, data } => {
                        let mut d = Vec::with_capacity(data.len());
                        for j in 0..cols {
                            for i in 0..rows {
                                d.push(data[i * cols + j]);
                            }
                        }
                        Ok(Value::Matrix {
                            rows: cols,
                            cols: rows,
                            data: d,
                        })
                    }
                    Value::Scalar(x) => Ok(Value::Scalar(x)),
                    v => Err(self.err(
                        ErrorKind::Semantic,
                        format!("TRANSPOSE of {}", kind_name(&v)),
                        args[0].span,
                    )),
                }
            }
            "RHS" => {
                arity(self, 1, 1)?;
                let ExprKind::Name(n, p) = &args[0].kind else {
                    return Err(self.err(
                        ErrorKind::Semantic,
                        "RHS takes a name that SOLVE solved for",
                        args[0].span,
                    ));
                };
                self.solutions
                    .get(&(n.key(), *p))
                    .map(|&x| Value::Scalar(x))
                    .ok_or_else(|| {
                        self.err(
                            ErrorKind::Semantic,
                            format!(
                                "`{}{}` has not been solved for (SOLVE)",
                                n.text,
                                "'".repeat(*p)
                            ),
                            n.span,
                        )
                    })
            }
            "KE" => {
                arity(self, 0, 0)?;
                Ok(Value::Scalar(self.kinetic_energy(at)?))
            }
            "MASS" => {
                let mut terms = Vec::new();
                if args.is_empty() {
                    terms = self.masses.values().copied().collect();
                } else {
                    for a in args {
                        let ExprKind::Name(n, 0) = &a.kind else {
                            return Err(self.err(
                                ErrorKind::Semantic,
                                "MASS takes bodies and particles",
                                a.span,
                            ));
                        };
                        let m = self.masses.get(&n.key()).copied().ok_or_else(|| {
                            self.err(
                                ErrorKind::Semantic,
                                format!("`{}` has no mass", n.text),
                                n.span,
                            )
                        })?;
                        terms.push(m);
                    }
                }
                Ok(Value::Scalar(self.graph.sum(&terms)))
            }
            "CM" => {
                // the position of the mass centre of the named bodies and
                // particles (all of them when none is named) from a point
                if args.is_empty() {
                    return Err(self.err(
                        ErrorKind::Arity,
                        "CM takes a point, then optionally bodies and particles",
                        f.span,
                    ));
                }
                let names: Vec<Name> = args
                    .iter()
                    .map(|a| match &a.kind {
                        ExprKind::Name(n, 0) => Ok(n.clone()),
                        _ => Err(self.err(
                            ErrorKind::Semantic,
                            "CM takes names of points, bodies and particles",
                            a.span,
                        )),
                    })
                    .collect::<R<_>>()?;
                let from = self.point_key(&names[0])?;
                let members = self.members(&names[1..])?;
                let mut total = Vec::new();
                let mut sum = Vector::zero();
                for k in &members {
                    let m = *self.masses.get(k).ok_or_else(|| {
                        self.err(
                            ErrorKind::Semantic,
                            format!("`{}` has no mass", self.display.show(k)),
                            at,
                        )
                    })?;
                    let point = self.point_or_body(k).unwrap_or(k.clone());
                    let r = self.position(&from, &point, at)?;
                    let fr = frames!(self, at);
                    let mr = fr.scale(&mut self.graph, &r, m);
                    sum = fr.add(&mut self.graph, &sum, &mr);
                    total.push(m);
                }
                if total.is_empty() {
                    return Err(self.err(
                        ErrorKind::Semantic,
                        "CM of no bodies or particles",
                        f.span,
                    ));
                }
                let mt = self.graph.sum(&total);
                let inv = self.graph.pow(mt, -1.0);
                let fr = frames!(self, at);
                Ok(Value::Vector(fr.scale(&mut self.graph, &sum, inv)))
            }
            "PARTIALS" => {
                arity(self, 2, 2)?;
                let v = self.vector(&args[0])?;
                let ExprKind::Name(n, p) = &args[1].kind else {
                    return Err(self.err(
                        ErrorKind::Semantic,
                        "PARTIALS takes a vector and a speed",
                        args[1].span,
                    ));
                };
                let s = self.symbol_of(n, *p)?;
                if v.terms.is_empty() {
                    return Ok(Value::Vector(v));
                }
                let fr = frames!(self, at);
                Ok(Value::Vector(fr.partial(&mut self.graph, &v, s)))
            }
            "INERTIA" => {
                // the inertia dyadic about a point of the named bodies and
                // particles (all of them when none is named)
                if args.is_empty() {
                    return Err(self.err(
                        ErrorKind::Arity,
                        "INERTIA takes a point, then optionally bodies and particles",
                        f.span,
                    ));
                }
                let mut names = Vec::new();
                for a in args {
                    match &a.kind {
                        ExprKind::Name(n, 0) => names.push(n.clone()),
                        _ => {
                            return Err(self.err(
                                ErrorKind::Semantic,
                                "INERTIA takes names of points, bodies and particles",
                                a.span,
                            ));
                        }
                    }
                }
                let about = self.point_key(&names[0])?;
                let members = self.members(&names[1..])?;
                let mut acc: Option<Dyadic> = None;
                for k in &members {
                    let d = self.inertia_about(k, &about, at)?;
                    acc = Some(match acc {
                        None => d,
                        Some(a) => {
                            match self.binop(BinOp::Add, Value::Dyadic(a), Value::Dyadic(d), at)? {
                                Value::Dyadic(x) => x,
                                _ => unreachable!("a sum of dyadics is a dyadic"),
                            }
                        }
                    });
                }
                acc.map(Value::Dyadic).ok_or_else(|| {
                    self.err(
                        ErrorKind::Semantic,
                        "INERTIA of no bodies or particles",
                        f.span,
                    )
                })
            }
            "ANGVEL" => {
                arity(self, 2, 2)?;
                let (ExprKind::Name(a, 0), ExprKind::Name(b, 0)) = (&args[0].kind, &args[1].kind)
                else {
                    return Err(self.err(ErrorKind::Semantic, "ANGVEL takes two frames", at));
                };
                let (ak, bk) = (self.frame_key(a)?, self.frame_key(b)?);
                Ok(Value::Vector(self.omega_in(&ak, &bk, at)?))
            }
            "FR" | "FRSTAR" => Err(self.err(
                ErrorKind::Unsupported,
                "FR() and FRSTAR() are supported only as `ZERO = FR() + FRSTAR()`",
                f.span,
            )),
            _ => {
                let sug = nearest(k, FUNCTIONS.iter().copied());
                Err(self.err(
                    ErrorKind::Unsupported,
                    match sug {
                        Some(s) => {
                            format!("unsupported function `{}`; did you mean `{s}`?", f.text)
                        }
                        None => format!("unsupported function `{}`", f.text),
                    },
                    f.span,
                ))
            }
        }
    }

    // ----------------------------------------------------------- the model

    /// Derives the equations and builds the model.
    pub(crate) fn finish(mut self, name: &str) -> R<(Model, Vec<f64>, Vec<Ignored>, RunInputs)> {
        // the last line with something on it, for errors about the whole file
        let end = {
            let (mut start, mut line, mut offset) = (0, 1, 0);
            for (k, l) in self.src.split('\n').enumerate() {
                if !l.trim().is_empty() {
                    line = k + 1;
                    start = offset;
                }
                offset += l.len() + 1;
            }
            Span {
                line,
                col: 1,
                start,
                end: start,
            }
        };
        let Some(snap) = self.snapshot.clone() else {
            self.stmt = end;
            return Err(self.err(
                ErrorKind::Semantic,
                "no equations of motion: the file has no `ZERO = FR() + FRSTAR()` or `KANE()`",
                end,
            ));
        };
        self.stmt = snap.span;
        let at = snap.span;
        // classify the motion variables
        let motion: Vec<(String, Vec<SymId>, usize)> = self
            .order
            .iter()
            .filter_map(|k| match self.names.get(k) {
                Some(Binding::Var {
                    kind: VarKind::Motion,
                    levels,
                    declared,
                }) => Some((k.to_string(), levels.clone(), *declared)),
                _ => None,
            })
            .collect();
        let rate_syms: Vec<SymId> = {
            let r: Vec<Id> = self.kin.iter().map(|(_, r, _)| *r).collect();
            self.graph.free_symbols(&r)
        };
        let mut coords = Vec::new();
        let mut speeds = Vec::new();
        let mut kinematics = Vec::new();
        let mut subst: Vec<(SymId, Id)> = Vec::new();
        for (k, levels, declared) in &motion {
            if let Some((_, r, _)) = self.kin.iter().find(|(q, _, _)| q == k) {
                coords.push(levels[0]);
                kinematics.push((levels[0], *r));
                subst.push((levels[1], *r));
            } else if *declared >= 2 {
                // declared with its second derivative: a coordinate
                coords.push(levels[0]);
                let u = self.graph.sym(levels[1]);
                kinematics.push((levels[0], u));
                speeds.push(levels[1]);
            } else if rate_syms.contains(&levels[0]) {
                speeds.push(levels[0]);
            } else {
                let d = self.display.show(k).to_string();
                return Err(self.err(ErrorKind::Semantic, format!("motion variable `{d}` is neither a coordinate (no kinematic equation {d}' = ...) nor a speed in one (declare it {d}'' to make its derivative the speed)"), at));
            }
        }
        // no derivative of a motion variable may remain in a rate
        for (q, r, sp) in &self.kin {
            let free = self.graph.free_symbols(&[*r]);
            if motion
                .iter()
                .any(|(_, l, _)| l[1..].iter().any(|s| free.contains(s)))
            {
                self.stmt = *sp;
                return Err(self.err(
                    ErrorKind::Semantic,
                    format!(
                        "the kinematic equation of `{q}` has a derivative on its right-hand side"
                    ),
                    *sp,
                ));
            }
        }
        // dependent speeds
        let mut dependent = Vec::new();
        for (k, p, sp) in &snap.dependent {
            let Some((_, levels, _)) = motion.iter().find(|(m, _, _)| m == k) else {
                return Err(self.err(ErrorKind::Semantic, "not a motion variable", *sp));
            };
            let mut s = levels.get(*p).copied().unwrap_or(levels[0]);
            // Q1' of a coordinate whose kinematic equation is Q1' = U1: U1
            if *p == 1
                && let Some((_, r)) = kinematics.iter().find(|(q, _)| *q == levels[0])
                && let crate::expr::Node::Sym(u) = self.graph.node(*r)
            {
                s = *u;
            }
            let Some(i) = speeds.iter().position(|&x| x == s) else {
                return Err(self.err(
                    ErrorKind::Semantic,
                    "a dependent speed must be one of the generalized speeds",
                    *sp,
                ));
            };
            dependent.push(speeds.remove(i));
        }
        // q' replaced by the kinematic equations everywhere
        let mut fr = self
            .frames
            .clone()
            .ok_or_else(|| self.err(ErrorKind::Semantic, "no Newtonian frame", at))?;
        let g = &mut self.graph;
        let sub_v = |g: &mut Graph, fr: &Frames, v: &Vector| fr.substitute(g, v, &subst);
        for (f, w) in &snap.omegas {
            let w = sub_v(g, &fr, w);
            fr.set_omega(*f, w);
        }
        let mut bodies = snap.bodies.clone();
        for b in &mut bodies {
            b.velocity = sub_v(g, &fr, &b.velocity);
            b.angular_velocity = sub_v(g, &fr, &b.angular_velocity);
        }
        let mut loads = snap.loads.clone();
        for l in &mut loads {
            match l {
                Load::Force { velocity, force } => {
                    *velocity = sub_v(g, &fr, velocity);
                    *force = sub_v(g, &fr, force);
                }
                Load::Torque {
                    angular_velocity,
                    torque,
                } => {
                    *angular_velocity = sub_v(g, &fr, angular_velocity);
                    *torque = sub_v(g, &fr, torque);
                }
            }
        }
        let constraints = g.substitute(&snap.constraints, &subst);
        let config: Vec<Id> = {
            let c: Vec<Id> = self.config.iter().map(|(c, _)| *c).collect();
            g.substitute(&c, &subst)
        };
        let sys = System {
            coordinates: coords.clone(),
            speeds: speeds.clone(),
            dependent: dependent.clone(),
            kinematics,
            constraints,
            bodies,
            loads,
            unit_quaternions: self.quaternions.clone(),
            ..Default::default()
        };
        // Kane's method differentiates the velocities through the
        // kinematic equations only: a velocity, mass or inertia that moves
        // with a specified quantity or with time would lose those terms
        {
            let mut roots: Vec<Id> = Vec::new();
            let push_v = |v: &Vector, roots: &mut Vec<Id>| {
                for (_, c) in &v.terms {
                    roots.extend(c);
                }
            };
            for b in &sys.bodies {
                push_v(&b.velocity, &mut roots);
                push_v(&b.angular_velocity, &mut roots);
                roots.push(b.mass);
                if let Some(d) = &b.inertia {
                    roots.extend(d.m.iter().flatten());
                }
            }
            for l in &sys.loads {
                match l {
                    Load::Force { velocity, .. } => push_v(velocity, &mut roots),
                    Load::Torque {
                        angular_velocity, ..
                    } => push_v(angular_velocity, &mut roots),
                }
            }
            for (_, w) in &snap.omegas {
                push_v(w, &mut roots);
            }
            roots.extend(&sys.constraints);
            let free = g.free_symbols(&roots);
            let moving = self.order.iter().find_map(|k| match self.names.get(k) {
                Some(Binding::Var {
                    kind: VarKind::Plain | VarKind::Specified,
                    levels,
                    ..
                }) if levels.iter().any(|s| free.contains(s)) => {
                    Some(self.display.show(k).to_string())
                }
                _ => None,
            });
            let moving = moving.or_else(|| {
                self.time
                    .filter(|t| free.contains(t))
                    .map(|_| "T".to_string())
            });
            if let Some(v) = moving {
                return Err(AutolevError::new(
                    ErrorKind::Unsupported,
                    format!(
                        "a velocity, mass or inertia depends on `{v}`, which varies in time but is not a motion variable: prescribed motion is not supported (make it a motion variable, or use it only in forces)"
                    ),
                    self.src,
                    at,
                    at,
                ));
            }
        }
        let eq = kane::derive(g, &fr, &sys).map_err(|e| {
            AutolevError::new(
                ErrorKind::Model,
                format!("Kane's method: {e}"),
                self.src,
                at,
                at,
            )
        })?;
        // outputs, with q' and the dependent speeds replaced
        let mut outputs = Vec::new();
        for (n, vals, sp) in &self.outputs {
            let v = g.substitute(vals, &subst);
            let v = g.substitute(&v, &eq.dependent);
            outputs.push((n.clone(), v, *sp));
        }
        // configuration constraints: one dependent coordinate each, in
        // order, the first coordinate whose derivative is a dependent speed,
        // that the constraint depends on and that no earlier one took
        let mut dep_coords = Vec::new();
        if !config.is_empty() {
            let candidates: Vec<SymId> = sys
                .kinematics
                .iter()
                .filter(|(_, r)| dependent.iter().any(|d| g.sym(*d) == *r))
                .map(|(q, _)| *q)
                .collect();
            for (k, &h) in config.iter().enumerate() {
                let free = g.free_symbols(&[h]);
                let Some(q) = candidates
                    .iter()
                    .find(|q| free.contains(q) && !dep_coords.contains(*q))
                else {
                    let sp = self.config[k].1;
                    return Err(AutolevError::new(
                        ErrorKind::Semantic,
                        "CONFIG: each configuration constraint needs a coordinate it depends on whose derivative is a dependent speed (CONSTRAIN(...[Q1']))",
                        self.src,
                        sp,
                        sp,
                    ));
                };
                dep_coords.push(*q);
            }
        }
        // the model's symbols: state, parameters, inputs
        let mut roots: Vec<Id> = eq.kinematics.iter().map(|(_, r)| *r).collect();
        for row in &eq.mass {
            roots.extend(row);
        }
        roots.extend(&eq.forcing);
        roots.extend(&config);
        for (_, v, _) in &outputs {
            roots.extend(v);
        }
        let used = g.free_symbols(&roots);
        let mut state = coords.clone();
        state.extend(&eq.speeds);
        let mut b =
            Model::builder(name, self.graph.clone(), &sys, &eq).doc("read from an Autolev file");
        let mut params = Vec::new();
        let mut inputs = Vec::new();
        for k in &self.order {
            match self.names.get(k) {
                Some(Binding::Constant { sym, sign }) if used.contains(sym) => {
                    params.push((*sym, *sign))
                }
                Some(Binding::Var {
                    kind: VarKind::Plain | VarKind::Specified,
                    levels,
                    ..
                }) if used.contains(&levels[0]) => inputs.push(levels[0]),
                _ => {}
            }
        }
        if let Some(t) = self.time
            && used.contains(&t)
        {
            inputs.push(t);
        }
        for s in &used {
            if !state.contains(s) && !params.iter().any(|(p, _)| p == s) && !inputs.contains(s) {
                let nm = self.graph.symbol_name(*s).to_string();
                let why = if dependent.contains(s) {
                    " (a dependent speed)"
                } else {
                    " (a derivative that no kinematic equation gives, or a variable with no value)"
                };
                return Err(AutolevError::new(
                    ErrorKind::Model,
                    format!("the model uses `{nm}`, which is not a state, constant or input{why}"),
                    self.src,
                    at,
                    at,
                ));
            }
        }
        for (s, sign) in &params {
            let nm = self.graph.symbol_name(*s).to_string();
            let dom = match sign {
                Some('+') => Domain::Positive,
                Some('-') => Domain::Negative,
                _ => Domain::Any,
            };
            let def = self.run.values.get(&nm).copied().unwrap_or(1.0);
            let doc = if self.run.values.contains_key(&nm) {
                "constant from the Autolev file (default from its INPUT)"
            } else {
                "constant from the Autolev file (no INPUT value: default 1)"
            };
            b = b.param_in(&nm, def, "", doc, dom);
        }
        for s in &inputs {
            let nm = self.graph.symbol_name(*s).to_string();
            let def = self.run.values.get(&nm).copied().unwrap_or(0.0);
            let doc = if Some(*s) == self.time {
                "time (Autolev's T), supplied by the caller"
            } else {
                "specified quantity from the Autolev file"
            };
            b = b.input(&nm, def, "", doc);
        }
        for (n, v, _) in &outputs {
            b = b.output(n, "output from the Autolev file", v);
        }
        if !config.is_empty() {
            b = b.output(
                crate::model::CONFIGURATION_RESIDUAL,
                "the configuration constraints h(q) (CONFIG), zero on a consistent state",
                &config,
            );
        }
        let mut model = b.build().map_err(|e| {
            // at the declaration of the name the builder refuses, if any
            let name = match &e {
                BuildError::Duplicate(n)
                | BuildError::NonFiniteDefault(n)
                | BuildError::UnknownSymbol(n) => Some(n.clone()),
                BuildError::BadName { name, .. }
                | BuildError::DefaultOutsideDomain { name, .. } => Some(name.clone()),
                _ => None,
            };
            let place = name.and_then(|n| {
                self.outputs
                    .iter()
                    .find(|(o, _, _)| *o == n)
                    .map(|(_, _, sp)| (*sp, *sp))
                    .or_else(|| self.symbol_spans.get(&n).copied())
            });
            let (p, st) = place.unwrap_or((at, at));
            AutolevError::new(ErrorKind::Model, format!("the model: {e}"), self.src, p, st)
        })?;
        if !config.is_empty() {
            model.dependent_coordinates = dep_coords
                .iter()
                .filter_map(|q| model.state.iter().position(|s| s == q))
                .collect();
            model.configuration = config;
        }
        // the initial state from INPUT (Q1' = ... gives U1 when Q1' = U1)
        let mut given = self.run.values.clone();
        for (q, r) in &sys.kinematics {
            if let crate::expr::Node::Sym(u) = self.graph.node(*r) {
                let qd = format!("{}_d", self.graph.symbol_name(*q));
                let un = self.graph.symbol_name(*u).to_string();
                if let Some(v) = given.get(&qd).copied()
                    && qd != un
                    && !given.contains_key(&un)
                {
                    given.insert(un, v);
                    given.remove(&qd);
                }
            }
        }
        let x0: Vec<f64> = model
            .state
            .iter()
            .map(|&s| {
                given
                    .get(model.graph.symbol_name(s))
                    .copied()
                    .unwrap_or(0.0)
            })
            .collect();
        // INPUT values the model does not use are listed, not dropped silently
        for name in given.keys() {
            let used = model
                .state
                .iter()
                .any(|&s| model.graph.symbol_name(s) == name)
                || model.params.iter().any(|p| p.name == *name)
                || model.inputs.iter().any(|p| p.name == *name)
                || dependent.iter().any(|d| self.graph.symbol_name(*d) == name);
            if !used {
                self.ignored.push(Ignored {
                    line: at.line,
                    statement: format!("INPUT {name} = ..."),
                    reason: "not a state, parameter or input of the model (the equations and outputs do not use it)".into(),
                });
            }
        }
        for d in &dependent {
            let nm = self.graph.symbol_name(*d).to_string();
            if self.run.values.contains_key(&nm) {
                self.ignored.push(Ignored {
                    line: at.line,
                    statement: format!("INPUT {nm} = ..."),
                    reason:
                        "the initial value of a dependent speed: it follows from the constraints"
                            .into(),
                });
            }
        }
        Ok((model, x0, self.ignored, self.run))
    }
}

fn kind_name(v: &Value) -> &'static str {
    match v {
        Value::Scalar(_) => "a scalar",
        Value::Vector(_) => "a vector",
        Value::Matrix { .. } => "a matrix",
        Value::Dyadic(_) => "a dyadic",
        Value::Kane => "the equations of motion",
    }
}

impl Session<'_> {
    /// The named values and frames, for [`super::Workspace`].
    pub(crate) fn into_parts(self) -> super::WorkspaceParts {
        // in the names' sorted order (the map is hashed); the session is
        // consumed, so the values are moved, not copied
        let mut named: Vec<(Rc<str>, Binding)> = self.names.0.into_iter().collect();
        named.sort_unstable_by(|a, b| a.0.cmp(&b.0));
        let mut values = Vec::with_capacity(named.len());
        for (k, b) in named {
            let v = match b {
                Binding::Known(x) => super::Item::Scalar(x),
                Binding::Value(v) => match item(v) {
                    Some(v) => v,
                    None => continue,
                },
                _ => continue,
            };
            values.push((k.to_ascii_lowercase(), v));
        }
        let frame_ids = self
            .frame_ids
            .iter()
            .map(|(k, f)| (k.to_ascii_lowercase(), *f))
            .collect();
        let history = self
            .history
            .into_iter()
            .filter_map(|(l, n, v)| Some((l, n, item(v)?)))
            .collect();
        super::WorkspaceParts {
            history,
            graph: self.graph,
            frames: self.frames,
            values,
            frame_ids,
            ignored: self.ignored,
        }
    }
}

/// A value as a [`super::Item`] (None for the equations of motion).
fn item(v: Value) -> Option<super::Item> {
    Some(match v {
        Value::Scalar(x) => super::Item::Scalar(x),
        Value::Vector(v) => super::Item::Vector(v),
        Value::Matrix { rows, cols, data } => super::Item::Matrix { rows, cols, data },
        Value::Dyadic(d) => super::Item::Dyadic(d),
        Value::Kane => return None,
    })
}

/// `d` on the basis of `f`: `C M Cᵀ`, with `C` the components on `f` of
/// `d`'s basis vectors.
#[allow(clippy::needless_range_loop)]
pub(crate) fn express_dyadic(fr: &Frames, g: &mut Graph, d: &Dyadic, f: FrameId) -> Dyadic {
    if d.frame == f {
        return d.clone();
    }
    let (z, one) = (g.num(0.0), g.num(1.0));
    let mut c = [[z; 3]; 3];
    for i in 0..3 {
        let mut e = [z; 3];
        e[i] = one;
        let col = fr.convert(g, d.frame, f, e);
        for a in 0..3 {
            c[a][i] = col[a];
        }
    }
    let mut t = [[z; 3]; 3];
    for a in 0..3 {
        for j in 0..3 {
            let p: Vec<Id> = (0..3).map(|i| g.mul(c[a][i], d.m[i][j])).collect();
            t[a][j] = g.sum(&p);
        }
    }
    let mut m = [[z; 3]; 3];
    for a in 0..3 {
        for b in 0..3 {
            let p: Vec<Id> = (0..3).map(|j| g.mul(t[a][j], c[b][j])).collect();
            m[a][b] = g.sum(&p);
        }
    }
    Dyadic { frame: f, m }
}

impl Session<'_> {
    fn record(&mut self, key: &str, v: &Value) {
        self.history
            .push((self.stmt.line, key.to_ascii_lowercase(), v.clone()));
    }

    fn dy_express(&mut self, d: &Dyadic, f: FrameId, at: Span) -> R<Dyadic> {
        let fr = frames!(self, at);
        Ok(express_dyadic(fr, &mut self.graph, d, f))
    }

    /// The outer product `a b`, on the basis of `a`'s first frame.
    fn outer(&mut self, a: &Vector, b: &Vector, at: Span) -> R<Dyadic> {
        let fr = frames!(self, at);
        let f = a
            .terms
            .first()
            .or(b.terms.first())
            .map_or(fr.root(), |t| t.0);
        let x = fr.express(&mut self.graph, a, f);
        let y = fr.express(&mut self.graph, b, f);
        let m = x.map(|xi| y.map(|yj| self.graph.mul(xi, yj)));
        Ok(Dyadic { frame: f, m })
    }

    /// `m (r·r 1 − r r)`: the inertia of a point mass at `r` about the origin.
    fn point_inertia(&mut self, mass: Id, r: &Vector, at: Span) -> R<Dyadic> {
        let fr = frames!(self, at);
        let f = r.terms.first().map_or(fr.root(), |t| t.0);
        let x = fr.express(&mut self.graph, r, f);
        let sq: Vec<Id> = x.iter().map(|&xi| self.graph.mul(xi, xi)).collect();
        let r2 = self.graph.sum(&sq);
        let mut m = [[r2; 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                let xx = self.graph.mul(x[i], x[j]);
                let e = if i == j {
                    self.graph.sub(r2, xx)
                } else {
                    self.graph.neg(xx)
                };
                m[i][j] = self.graph.mul(mass, e);
            }
        }
        Ok(Dyadic { frame: f, m })
    }

    /// The inertia dyadic of body or particle `k` about point `about`.
    fn inertia_about(&mut self, k: &str, about: &str, at: Span) -> R<Dyadic> {
        let disp = self.display.show(k).to_string();
        let mass = *self
            .masses
            .get(k)
            .ok_or_else(|| self.err(ErrorKind::Semantic, format!("`{disp}` has no mass"), at))?;
        let (centre, central) = match self.names.get(k) {
            Some(Binding::Body) => {
                let m = *self.inertias.get(k).ok_or_else(|| {
                    self.err(
                        ErrorKind::Semantic,
                        format!("body `{disp}` has no INERTIA"),
                        at,
                    )
                })?;
                let fid = self.frame_id(k, at)?;
                (format!("{k}O"), Some(Dyadic { frame: fid, m }))
            }
            _ => (k.to_string(), None),
        };
        let r = self.position(about, &centre, at)?;
        let pm = self.point_inertia(mass, &r, at)?;
        match central {
            None => Ok(pm),
            Some(c) => match self.binop(BinOp::Add, Value::Dyadic(pm), Value::Dyadic(c), at)? {
                Value::Dyadic(d) => Ok(d),
                _ => unreachable!("a sum of dyadics is a dyadic"),
            },
        }
    }

    /// A dyadic name: a user dyadic, or `I_B_O>>` (the inertia of B about O;
    /// `I_B_BO>>` the central inertia).
    fn dyadic_name(&mut self, n: &Name) -> R<Value> {
        let k = n.key();
        if let Some(Binding::Value(v @ Value::Dyadic(_))) = self.names.get(&format!("{k}>>")) {
            return Ok(v.clone());
        }
        if let Some(rest) = k.strip_prefix("I_")
            && let Some((b, p)) = self.split2(
                rest,
                |s, x| matches!(s.names.get(x), Some(Binding::Body | Binding::Particle)),
                |s, x| s.is_point_or_body(x),
            )
        {
            let p = self.point_or_body(&p).unwrap_or(p);
            return Ok(Value::Dyadic(self.inertia_about(&b, &p, n.span)?));
        }
        Err(self.unknown(n))
    }
}
