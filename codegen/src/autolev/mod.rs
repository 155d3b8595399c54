//! A reader of Autolev model files (issue 24): the same
//! [`crate::kane::System`] and [`Model`] the Rust API builds, from the
//! text of a `.al` file, so that everything downstream (emission, tapes,
//! the runtime's `TapeSystem`) runs it unchanged.
//!
//! ```
//! use kanegen_codegen::autolev;
//! let src = "\
//! NEWTONIAN N
//! FRAMES A
//! MOTIONVARIABLES' Q', U'
//! CONSTANTS L, M, G
//! SIMPROT(N, A, 3, Q)
//! W_A_N> = U*N3>
//! POINT O
//! PARTICLES P
//! P_O_P> = L*A1>
//! V_O_N> = 0>
//! V2PTS(N, A, O, P)
//! MASS P = M
//! Q' = U
//! GRAVITY(G*N1>)
//! ZERO = FR() + FRSTAR()
//! KANE()
//! INPUT M = 1, L = 2, G = 9.81, Q = 30 DEG
//! ";
//! let read = autolev::read(src).unwrap();
//! let model = &read.model;
//! assert_eq!(model.state_names(), ["q", "u"]);
//! let xdot = model.tapes().unwrap().xdot(&read.initial_state, &model.defaults(), &[]).unwrap();
//! // a pendulum: u' = -g/l sin q
//! assert!((xdot[1] + 9.81 / 2.0 * (30f64).to_radians().sin()).abs() < 1e-12);
//! ```
//!
//! The language supported, the commands accepted but ignored, and the
//! differences from SymPy's translation are in `docs/autolev.md`.

mod error;
mod eval;
pub mod generated;
mod lexer;
mod orient;
mod parser;

pub use error::{AutolevError, ErrorData, ErrorKind, Span};
pub use eval::{Ignored, MAX_FRAMES};
pub use parser::MAX_DEPTH;

use crate::expr::{Graph, Id};
use crate::frame::{FrameId, Frames, Vector};
use crate::model::Model;

/// Largest input accepted, in bytes.
pub const MAX_INPUT: usize = 4 << 20;

/// A model read from an Autolev file, with the run settings of its
/// `INPUT` statements.
#[derive(Clone, Debug)]
pub struct AutolevModel {
    /// The model (parameter defaults from `INPUT`, else 1; input
    /// defaults from `INPUT`, else 0).
    pub model: Model,
    /// The initial state from `INPUT` (0 where not given), in the order of
    /// [`Model::state`].
    pub initial_state: Vec<f64>,
    /// `TFINAL`, the end time.
    pub tfinal: Option<f64>,
    /// `INTEGSTP`, the integration (output) step.
    pub integstp: Option<f64>,
    /// `ABSERR`, the absolute error tolerance.
    pub abserr: Option<f64>,
    /// `RELERR`, the relative error tolerance.
    pub relerr: Option<f64>,
    /// `TINITIAL`, the start time.
    pub tinitial: Option<f64>,
    /// `PRINTINT`, Autolev's print interval (in integration steps).
    pub printint: Option<f64>,
    /// Every `INPUT` value by symbol name (SI units, angles in radians).
    pub inputs: Vec<(String, f64)>,
    /// Statements accepted without effect on the model, with the reason.
    pub ignored: Vec<Ignored>,
}

fn check_size(text: &str) -> Result<(), AutolevError> {
    if text.len() > MAX_INPUT {
        let at = Span {
            line: 1,
            col: 1,
            start: 0,
            end: 0,
        };
        return Err(AutolevError::new(
            ErrorKind::Limit,
            format!("the input is larger than {MAX_INPUT} bytes"),
            "",
            at,
            at,
        ));
    }
    Ok(())
}

/// Reads an Autolev file into a model named `autolev`; see [`read_named`].
pub fn read(text: &str) -> Result<AutolevModel, AutolevError> {
    read_named("autolev", text)
}

/// Reads an Autolev file into a model named `name` (a Rust identifier).
pub fn read_named(name: &str, text: &str) -> Result<AutolevModel, AutolevError> {
    check_size(text)?;
    let toks = lexer::lex(text)?;
    let stmts = parser::parse(text, &toks)?;
    let mut s = eval::Session::new(text, &stmts);
    s.run(&stmts)?;
    let (model, initial_state, ignored, run) = s.finish(name)?;
    Ok(AutolevModel {
        model,
        initial_state,
        tfinal: run.tfinal,
        integstp: run.integstp,
        abserr: run.abserr,
        relerr: run.relerr,
        tinitial: run.tinitial,
        printint: run.printint,
        inputs: run.values.into_iter().collect(),
        ignored,
    })
}

/// Checks that `text` lexes and parses (no evaluation): for tools and the
/// fuzz tests. Returns the number of statements.
pub fn parse_only(text: &str) -> Result<usize, AutolevError> {
    check_size(text)?;
    let toks = lexer::lex(text)?;
    Ok(parser::parse(text, &toks)?.len())
}

/// A named value of an Autolev session ([`evaluate`]).
#[derive(Clone, Debug)]
pub enum Item {
    /// A scalar expression.
    Scalar(Id),
    /// A vector.
    Vector(Vector),
    /// A dyadic, by its matrix on one frame's basis.
    Dyadic(crate::frame::Dyadic),
    /// A matrix, row-major.
    Matrix {
        /// Rows.
        rows: usize,
        /// Columns.
        cols: usize,
        /// Entries, row-major.
        data: Vec<Id>,
    },
}

pub(crate) struct WorkspaceParts {
    pub graph: Graph,
    pub frames: Option<Frames>,
    pub values: Vec<(String, Item)>,
    pub frame_ids: Vec<(String, FrameId)>,
    pub ignored: Vec<Ignored>,
    pub history: Vec<(usize, String, Item)>,
}

/// The values an Autolev file computes (its assignments), without forming
/// the equations of motion: what [`evaluate`] returns, for checking a
/// file's kinematics or expressions. Names are lower-case; a vector's name
/// ends in `>` (`v>`), as vectors are named apart from scalars.
#[derive(Clone, Debug)]
pub struct Workspace {
    /// The expressions.
    pub graph: Graph,
    /// The frames (None without any frame).
    pub frames: Option<Frames>,
    values: Vec<(String, Item)>,
    frame_ids: Vec<(String, FrameId)>,
    history: Vec<(usize, String, Item)>,
    /// Statements accepted without effect, with the reason.
    pub ignored: Vec<Ignored>,
}

impl Workspace {
    /// The names assigned, sorted.
    pub fn names(&self) -> Vec<&str> {
        self.values.iter().map(|(n, _)| n.as_str()).collect()
    }

    /// The value named `name` (case-insensitive; `v>` for a vector).
    pub fn get(&self, name: &str) -> Option<&Item> {
        let k = name.to_ascii_lowercase();
        self.values.iter().find(|(n, _)| *n == k).map(|(_, v)| v)
    }

    /// Every value assigned, in order: (line, lower-case name, value); a
    /// vector's name ends in `>`, a dyadic's in `>>`.
    pub fn history(&self) -> &[(usize, String, Item)] {
        &self.history
    }

    /// The frame named `name`, if it is oriented.
    pub fn frame(&self, name: &str) -> Option<FrameId> {
        let k = name.to_ascii_lowercase();
        self.frame_ids
            .iter()
            .find(|(n, _)| *n == k)
            .map(|(_, f)| *f)
    }

    /// The value named `name` as a list of scalars: a scalar, a vector's
    /// components on the basis of `frame`, or a matrix's entries
    /// (row-major).
    pub fn components(&mut self, name: &str, frame: &str) -> Option<Vec<Id>> {
        let item = self.get(name)?.clone();
        self.item_components(&item, frame)
    }

    /// Like [`Workspace::components`], for any item (a dyadic gives its
    /// matrix on `frame`, row-major).
    pub fn item_components(&mut self, item: &Item, frame: &str) -> Option<Vec<Id>> {
        match item.clone() {
            Item::Dyadic(d) => {
                let f = self.frame(frame)?;
                let fr = self.frames.as_ref()?;
                let d = eval::express_dyadic(fr, &mut self.graph, &d, f);
                Some(d.m.iter().flatten().copied().collect())
            }
            Item::Scalar(x) => Some(vec![x]),
            Item::Matrix { data, .. } => Some(data),
            Item::Vector(v) => {
                let f = self.frame(frame)?;
                if v.terms.is_empty() {
                    let z = self.graph.num(0.0);
                    return Some(vec![z; 3]);
                }
                let fr = self.frames.as_ref()?;
                Some(fr.express(&mut self.graph, &v, f).to_vec())
            }
        }
    }

    /// Evaluates `ids` with symbols given by name (`q1`, `q1_d` for Q1',
    /// `t` for time); a symbol they use that is not given is an error
    /// naming it.
    pub fn eval(&self, ids: &[Id], values: &[(&str, f64)]) -> Result<Vec<f64>, String> {
        let mut env = vec![f64::NAN; self.graph.symbol_count()];
        for (n, v) in values {
            if let Some(s) = self.graph.find_symbol(n) {
                env[s.0 as usize] = *v;
            }
        }
        for s in self.graph.free_symbols(ids) {
            if env[s.0 as usize].is_nan() {
                return Err(format!("no value for `{}`", self.graph.symbol_name(s)));
            }
        }
        Ok(self.graph.eval(ids, &env))
    }
}

/// Runs an Autolev file's statements and returns what they computed,
/// without forming equations of motion (a file need not have any).
pub fn evaluate(text: &str) -> Result<Workspace, AutolevError> {
    check_size(text)?;
    let toks = lexer::lex(text)?;
    let stmts = parser::parse(text, &toks)?;
    let mut s = eval::Session::new(text, &stmts);
    s.run(&stmts)?;
    let p = s.into_parts();
    Ok(Workspace {
        graph: p.graph,
        frames: p.frames,
        values: p.values,
        frame_ids: p.frame_ids,
        history: p.history,
        ignored: p.ignored,
    })
}

impl Model {
    /// Reads an Autolev file into a model; see [`crate::autolev`].
    pub fn from_autolev(text: &str) -> Result<Model, AutolevError> {
        read(text).map(|r| r.model)
    }
}
