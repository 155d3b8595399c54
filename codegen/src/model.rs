//! A model: the ODE of any mechanical system, as one value.
//!
//! Kane's method ([`crate::kane`]) gives `M(q, u) u̇ = f(q, u)` and the
//! kinematic differential equations `q̇ = k(q, u)`; a [`Model`] adds what a
//! user runs it with: the state layout (coordinates, then independent speeds,
//! each named), named parameters with defaults, units and docs, named inputs
//! (specified forces or torques whose values the runtime supplies at every
//! evaluation, so they may be functions of time and state), and named
//! outputs (energy, constraint or contact forces, any expression of the
//! state, parameters and inputs). Everything downstream, the emitted Rust
//! ([`crate::emit`]) and the tape ([`ModelTapes`]), reads the layout from
//! here, so the order of values is written down once.
//!
//! Every function of a model takes three arrays: the state `x` (length
//! [`Model::n_state`]), the parameters `p` and the inputs `inp`, in the
//! order they were declared; tape inputs are `x`, then `p`, then `inp`.
//!
//! Configuration (holonomic) constraints `h(q) = 0` come from
//! [`crate::kane::System::configuration_constraints`]: the model keeps the
//! expressions and which coordinates they determine
//! ([`Model::dependent_coordinates`]); every coordinate stays in the state
//! (the dependent ones are integrated with the others, their rates
//! following from the velocity form of the constraints), `h` is the output
//! `configuration_residual`, and [`crate::constraint`] solves it for a
//! consistent state.
//!
//! ```
//! use kanegen_codegen::expr::Graph;
//! use kanegen_codegen::frame::{Frames, Vector};
//! use kanegen_codegen::kane::{self, Body, Load, System};
//! use kanegen_codegen::model::Model;
//! // a mass on a spring: x'' = -k/m x + F/m
//! let mut g = Graph::new();
//! let (q, u) = (g.symbol("x"), g.symbol("v"));
//! let (m, k, force) = (g.var("m"), g.var("k"), g.var("F"));
//! let (qe, ue, zero) = (g.sym(q), g.sym(u), g.num(0.0));
//! let fr = Frames::new("N");
//! let n = fr.root();
//! let vel = Vector::new(n, [ue, zero, zero]);
//! let kx = g.mul(k, qe);
//! let spring = g.sub(force, kx);
//! let sys = System {
//!     coordinates: vec![q],
//!     speeds: vec![u],
//!     kinematics: vec![(q, ue)],
//!     bodies: vec![Body { name: "mass".into(), mass: m, velocity: vel.clone(),
//!                         angular_velocity: Vector::zero(), inertia: None }],
//!     loads: vec![Load::Force { velocity: vel, force: Vector::new(n, [spring, zero, zero]) }],
//!     ..Default::default()
//! };
//! let eq = kane::derive(&mut g, &fr, &sys).unwrap();
//! let model = Model::builder("spring", g, &sys, &eq)
//!     .param("m", 2.0, "kg", "mass")
//!     .param("k", 8.0, "N/m", "stiffness")
//!     .input("F", 0.0, "N", "applied force")
//!     .build()
//!     .unwrap();
//! assert_eq!(model.state_names(), ["x", "v"]);
//! let tapes = model.tapes().unwrap();
//! let xdot = tapes.xdot(&[0.5, 0.0], &model.defaults(), &[0.0]).unwrap();
//! assert_eq!(xdot[0], 0.0); // ẋ = v
//! assert!((xdot[1] + 2.0).abs() < 1e-12); // v̇ = -k x / m
//! ```

use crate::expr::{Graph, Id, SymId};
use crate::kane::{Equations, System};
use crate::tape::{Tape, TapeError};

/// The values a parameter may take, declared with the parameter
/// ([`ModelBuilder::param_in`]) and checked by every path that runs the
/// model (the runtime's `SystemInfo::check_params`): a mass or a length
/// is [`Domain::Positive`], gravity [`Domain::Any`]. Every domain holds
/// finite numbers only.
///
/// ```
/// use kanegen_codegen::model::Domain;
/// assert!(Domain::Positive.contains(1e-9) && !Domain::Positive.contains(0.0));
/// assert!(Domain::NonNegative.contains(0.0) && !Domain::NonNegative.contains(-1e-9));
/// assert!(Domain::Open(-1.0, 1.0).contains(0.5) && !Domain::Open(-1.0, 1.0).contains(1.0));
/// assert_eq!(Domain::NonNegative.to_string(), "zero or positive");
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum Domain {
    /// Any finite number (the default of [`ModelBuilder::param`]).
    #[default]
    Any,
    /// Greater than zero.
    Positive,
    /// Zero or greater.
    NonNegative,
    /// Less than zero (an Autolev sign declaration `A-`; a height below a
    /// downward axis).
    Negative,
    /// Strictly between two finite bounds, `lo < hi`.
    Open(f64, f64),
    /// From `lo` to `hi`, both included (finite, `lo <= hi`).
    Closed(f64, f64),
}

impl Domain {
    /// True when `v` is in the domain (never for NaN or an infinity).
    pub fn contains(&self, v: f64) -> bool {
        v.is_finite()
            && match *self {
                Domain::Any => true,
                Domain::Positive => v > 0.0,
                Domain::NonNegative => v >= 0.0,
                Domain::Negative => v < 0.0,
                Domain::Open(lo, hi) => lo < v && v < hi,
                Domain::Closed(lo, hi) => lo <= v && v <= hi,
            }
    }

    /// True when every number of the half-open range `[lo, hi)` is in the
    /// domain (`lo < hi`): what a uniformly sampled range needs. The
    /// domains are intervals, so the ends decide; `hi` itself is not
    /// sampled and may be an open upper bound.
    pub fn contains_sampled(&self, lo: f64, hi: f64) -> bool {
        self.contains(lo)
            && hi.is_finite()
            && match *self {
                Domain::Open(_, top) | Domain::Closed(_, top) => lo < hi && hi <= top,
                // an open upper bound at zero
                Domain::Negative => lo < hi && hi <= 0.0,
                // unbounded above
                _ => lo < hi,
            }
    }

    /// True when the declaration is usable: an interval needs finite
    /// bounds with `lo < hi` (open) or `lo <= hi` (closed).
    pub fn is_valid(&self) -> bool {
        match *self {
            Domain::Open(lo, hi) => lo.is_finite() && hi.is_finite() && lo < hi,
            Domain::Closed(lo, hi) => lo.is_finite() && hi.is_finite() && lo <= hi,
            _ => true,
        }
    }
}

impl std::fmt::Display for Domain {
    /// `any finite number`, `positive`, `zero or positive`, `negative`,
    /// `within (lo, hi)`, `within [lo, hi]` (bounds as shortest
    /// round-trip numbers).
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match *self {
            Domain::Any => f.write_str("any finite number"),
            Domain::Positive => f.write_str("positive"),
            Domain::NonNegative => f.write_str("zero or positive"),
            Domain::Negative => f.write_str("negative"),
            Domain::Open(lo, hi) => write!(f, "within ({lo}, {hi})"),
            Domain::Closed(lo, hi) => write!(f, "within [{lo}, {hi}]"),
        }
    }
}

/// A named parameter or input: a symbol of the model's graph with a default.
#[derive(Clone, Debug, PartialEq)]
pub struct Quantity {
    /// Name (the symbol's name).
    pub name: String,
    /// The symbol.
    pub sym: SymId,
    /// Default value.
    pub default: f64,
    /// Unit, for documentation (`"kg"`, `"m"`, `"N m"`, `"1"`).
    pub unit: String,
    /// One line of documentation.
    pub doc: String,
    /// The values it may take ([`Domain::Any`] for inputs).
    pub domain: Domain,
}

/// A named output: one or more expressions evaluated together.
#[derive(Clone, Debug, PartialEq)]
pub struct Output {
    /// Name: a snake-case Rust identifier (the emitted function's name).
    pub name: String,
    /// One line of documentation.
    pub doc: String,
    /// The values, in order.
    pub values: Vec<Id>,
}

/// The ODE of a mechanical system; see the module documentation.
#[derive(Clone, Debug)]
pub struct Model {
    /// Name (a Rust identifier; the emitted struct is its CamelCase).
    pub name: String,
    /// One line of documentation.
    pub doc: String,
    /// The expression arena every id below lives in.
    pub graph: Graph,
    /// State symbols: coordinates, then independent speeds.
    pub state: Vec<SymId>,
    /// Number of coordinates (the first `n_coordinates` of `state`).
    pub n_coordinates: usize,
    /// Parameters, in order.
    pub params: Vec<Quantity>,
    /// Inputs, in order.
    pub inputs: Vec<Quantity>,
    /// q̇ for each coordinate (dependent speeds eliminated).
    pub kinematics: Vec<Id>,
    /// Mass matrix, row-major, symmetric.
    pub mass: Vec<Vec<Id>>,
    /// Forcing vector.
    pub forcing: Vec<Id>,
    /// Outputs, in order.
    pub outputs: Vec<Output>,
    /// State indices of the dependent coordinates (empty without
    /// configuration constraints).
    pub dependent_coordinates: Vec<usize>,
    /// Configuration constraints `h(q) = 0`, one per dependent coordinate.
    pub configuration: Vec<Id>,
}

/// Name of the output a model with configuration constraints reports them
/// under.
pub const CONFIGURATION_RESIDUAL: &str = "configuration_residual";

/// Why a model could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BuildError {
    /// A parameter or input names a symbol the graph does not have.
    #[error("`{0}` is not a symbol of the model")]
    UnknownSymbol(String),
    /// Two declarations share a name.
    #[error("`{0}` is declared twice")]
    Duplicate(String),
    /// A name cannot be used (outputs and the model itself need Rust identifiers).
    #[error("`{name}` cannot name {what}: {why}")]
    BadName {
        /// The name.
        name: String,
        /// What it names.
        what: &'static str,
        /// Why not.
        why: &'static str,
    },
    /// A default value is not finite.
    #[error("the default of `{0}` is not a finite number")]
    NonFiniteDefault(String),
    /// A default value is outside the parameter's declared domain.
    #[error("the default of `{name}`, {default}, is outside its domain ({domain})")]
    DefaultOutsideDomain {
        /// The parameter.
        name: String,
        /// Its default.
        default: f64,
        /// Its domain.
        domain: Domain,
    },
    /// A domain that holds no number (an interval with `lo > hi`, an open
    /// one with `lo = hi`) or has a bound that is not finite.
    #[error(
        "the domain of `{name}` ({domain}) is empty or unbounded: an interval needs finite bounds, lo < hi (open) or lo <= hi (closed)"
    )]
    BadDomain {
        /// The parameter.
        name: String,
        /// The domain.
        domain: Domain,
    },
    /// An expression uses a symbol that is neither state, parameter nor input.
    #[error(
        "{place} uses `{symbol}`, which is not a state, parameter or input (declare it with .param or .input)"
    )]
    Unbound {
        /// Where (e.g. "the forcing vector", "output `energy`").
        place: String,
        /// The symbol.
        symbol: String,
    },
    /// The system is inconsistent (kinematics missing, sizes).
    #[error("{0}")]
    Shape(String),
}

/// Builds a [`Model`] from the result of Kane's method; see [`Model::builder`].
#[derive(Debug)]
pub struct ModelBuilder {
    model: Model,
    error: Option<BuildError>,
}

/// Names used by the emitted code itself.
const RESERVED: [&str; 13] = [
    "xdot",
    "mass_matrix",
    "forcing",
    "jacobian",
    "info",
    "output",
    "x",
    "p",
    "inp",
    "N",
    "NQ",
    "NU",
    "NP",
];

/// The items of an emitted module besides its functions: a model's unit
/// struct ([`crate::emit::camel_case`] of its name) must differ from these,
/// and the emitter binds no state, parameter or input to these names.
pub const MODULE_CONSTS: [&str; 12] = [
    "NAME", "DOC", "N", "NQ", "NU", "NP", "NI", "NO", "STATE", "PARAMS", "INPUTS", "OUTPUTS",
];

/// Whether the model name's struct (CamelCase) is a usable, distinct item.
fn struct_name_usable(name: &str) -> Result<(), &'static str> {
    let s = crate::emit::camel_case(name);
    if s.is_empty() || !s.starts_with(|c: char| c.is_ascii_alphabetic()) {
        return Err("its CamelCase struct name would not start with a letter");
    }
    if syn::parse_str::<syn::Ident>(&s).is_err() {
        return Err("its CamelCase struct name is a Rust keyword");
    }
    if MODULE_CONSTS.contains(&s.as_str()) {
        return Err("its CamelCase struct name is one of the emitted module's consts");
    }
    Ok(())
}

/// `name` as a lower-case Rust identifier: ASCII letters and digits kept
/// (lower-cased), anything else `_`, and `prefix` put in front unless it
/// starts with a letter (a URDF joint `1-elbow` -> `j1_elbow` with prefix
/// `j`; a file stem `2link` -> `model_2link` with prefix `model_`).
pub fn snake_identifier(name: &str, prefix: &str) -> String {
    let mut s: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() {
                c.to_ascii_lowercase()
            } else {
                '_'
            }
        })
        .collect();
    if !s.starts_with(|c: char| c.is_ascii_lowercase()) {
        s.insert_str(0, prefix);
    }
    s
}

fn is_identifier(s: &str) -> bool {
    let mut c = s.chars();
    matches!(c.next(), Some(ch) if ch.is_ascii_alphabetic() || ch == '_')
        && c.all(|ch| ch.is_ascii_alphanumeric() || ch == '_')
        && syn::parse_str::<syn::Ident>(s).is_ok()
}

impl Model {
    /// Starts a model named `name` from the equations `eq` that
    /// [`crate::kane::derive`] gave for `sys`, in `graph`. The state is
    /// `sys.coordinates` then `eq.speeds`, named by their symbols.
    pub fn builder(name: &str, graph: Graph, sys: &System, eq: &Equations) -> ModelBuilder {
        let mut error = None;
        let mut kinematics = Vec::new();
        for &q in &sys.coordinates {
            match eq.kinematics.iter().find(|(k, _)| *k == q) {
                Some((_, rate)) => kinematics.push(*rate),
                None => {
                    error.get_or_insert(BuildError::Shape(format!(
                        "coordinate `{}` has no kinematic differential equation",
                        graph.symbol_name(q)
                    )));
                }
            }
        }
        let mut state = sys.coordinates.clone();
        state.extend(&eq.speeds);
        let mut b = ModelBuilder::from_parts(
            name,
            graph,
            state,
            sys.coordinates.len(),
            kinematics,
            eq.mass.clone(),
            eq.forcing.clone(),
        );
        if b.error.is_none() {
            b.error = error;
        }
        if !eq.configuration_constraints.is_empty() || !eq.unit_quaternions.is_empty() {
            let m = &mut b.model;
            let mut dependent = eq.dependent_coordinates.clone();
            let mut h = eq.configuration_constraints.clone();
            for e in &eq.unit_quaternions {
                // e·e − 1 = 0, e0 its dependent coordinate (see
                // kane::System::unit_quaternions)
                let sq: Vec<(Id, f64)> = e
                    .iter()
                    .map(|&s| {
                        let x = m.graph.sym(s);
                        (m.graph.mul(x, x), 1.0)
                    })
                    .collect();
                h.push(m.graph.add_terms(-1.0, &sq));
                dependent.push(e[0]);
            }
            m.dependent_coordinates = dependent
                .iter()
                .filter_map(|q| sys.coordinates.iter().position(|c| c == q))
                .collect();
            m.configuration = h;
            if m.dependent_coordinates.len() != m.configuration.len() {
                b.error.get_or_insert(BuildError::Shape(
                    "the dependent coordinates are not all coordinates".into(),
                ));
            }
            let h = b.model.configuration.clone();
            let doc = if eq.unit_quaternions.is_empty() {
                "the configuration constraints h(q), zero on a consistent state"
            } else {
                "the configuration constraints h(q), then e·e − 1 of each unit quaternion: zero on a consistent state"
            };
            b = b.output(CONFIGURATION_RESIDUAL, doc, &h);
        }
        b
    }

    /// State indices of the independent coordinates, then of the speeds: the
    /// state a linearization is written in.
    pub fn independent_state(&self) -> Vec<usize> {
        (0..self.n_state())
            .filter(|i| !self.dependent_coordinates.contains(i))
            .collect()
    }

    /// Length of the state.
    pub fn n_state(&self) -> usize {
        self.state.len()
    }
    /// Number of independent speeds (the size of the mass matrix).
    pub fn n_speeds(&self) -> usize {
        self.state.len() - self.n_coordinates
    }
    /// State names, in order.
    pub fn state_names(&self) -> Vec<String> {
        self.state
            .iter()
            .map(|&s| self.graph.symbol_name(s).to_string())
            .collect()
    }
    /// The parameters' defaults, in order.
    pub fn defaults(&self) -> Vec<f64> {
        self.params.iter().map(|p| p.default).collect()
    }
    /// The inputs' defaults, in order.
    pub fn input_defaults(&self) -> Vec<f64> {
        self.inputs.iter().map(|p| p.default).collect()
    }
    /// Tape input symbols: state, parameters, inputs.
    pub fn tape_inputs(&self) -> Vec<SymId> {
        let mut v = self.state.clone();
        v.extend(self.params.iter().map(|p| p.sym));
        v.extend(self.inputs.iter().map(|p| p.sym));
        v
    }
    /// The mass matrix's upper triangle, row by row (`m00, m01, …, m11, …`).
    pub fn mass_upper(&self) -> Vec<Id> {
        let n = self.n_speeds();
        (0..n)
            .flat_map(|r| (r..n).map(move |c| (r, c)))
            .map(|(r, c)| self.mass[r][c])
            .collect()
    }
    /// The dynamics in emission order: q̇ (one per coordinate), the mass
    /// matrix's upper triangle, the forcing vector.
    pub fn dynamics(&self) -> Vec<Id> {
        let mut v = self.kinematics.clone();
        v.extend(self.mass_upper());
        v.extend(&self.forcing);
        v
    }
    /// The output named `name`.
    pub fn output(&self, name: &str) -> Option<&Output> {
        self.outputs.iter().find(|o| o.name == name)
    }
    /// Lowers every function of the model to tapes (CSE included).
    pub fn tapes(&self) -> Result<ModelTapes, TapeError> {
        let inputs = self.tape_inputs();
        let dynamics = Tape::build(&self.graph, &inputs, &self.dynamics())?;
        let outputs = self
            .outputs
            .iter()
            .map(|o| Tape::build(&self.graph, &inputs, &o.values))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(ModelTapes {
            n_state: self.n_state(),
            n_coordinates: self.n_coordinates,
            n_params: self.params.len(),
            n_inputs: self.inputs.len(),
            dynamics,
            outputs,
            jacobian: None,
        })
    }

    /// [`Model::tapes`] with the state Jacobian ∂ẋ/∂x too
    /// ([`crate::jacobian::JacobianTape::state`]), as emission uses them.
    pub fn tapes_with_jacobian(&self) -> Result<ModelTapes, TapeError> {
        let mut t = self.tapes()?;
        t.jacobian = Some(crate::jacobian::JacobianTape::state(self)?);
        Ok(t)
    }
}

impl ModelBuilder {
    /// Starts a model from its parts: the state symbols (coordinates first),
    /// the number of coordinates, q̇ per coordinate, the mass matrix
    /// (row-major) and the forcing vector, all in `graph`.
    pub fn from_parts(
        name: &str,
        graph: Graph,
        state: Vec<SymId>,
        n_coordinates: usize,
        kinematics: Vec<Id>,
        mass: Vec<Vec<Id>>,
        forcing: Vec<Id>,
    ) -> ModelBuilder {
        let error = if !is_identifier(name) || name.chars().any(|c| c.is_ascii_uppercase()) {
            Some(BuildError::BadName {
                name: name.into(),
                what: "a model",
                why: "expected a snake-case Rust identifier",
            })
        } else if let Err(why) = struct_name_usable(name) {
            Some(BuildError::BadName {
                name: name.into(),
                what: "a model",
                why,
            })
        } else if n_coordinates > state.len() || kinematics.len() != n_coordinates {
            Some(BuildError::Shape(format!(
                "{} kinematic equations for {n_coordinates} coordinates",
                kinematics.len()
            )))
        } else {
            None
        };
        ModelBuilder {
            model: Model {
                name: name.to_string(),
                doc: String::new(),
                graph,
                state,
                n_coordinates,
                params: Vec::new(),
                inputs: Vec::new(),
                kinematics,
                mass,
                forcing,
                outputs: Vec::new(),
                dependent_coordinates: Vec::new(),
                configuration: Vec::new(),
            },
            error,
        }
    }

    fn declare(&mut self, name: &str, default: f64, unit: &str, doc: &str) -> Option<Quantity> {
        if self.error.is_some() {
            return None;
        }
        let m = &self.model;
        let taken = m.params.iter().chain(&m.inputs).any(|q| q.name == name);
        let Some(sym) = m.graph.find_symbol(name) else {
            self.error = Some(BuildError::UnknownSymbol(name.into()));
            return None;
        };
        if taken || m.state.contains(&sym) {
            self.error = Some(BuildError::Duplicate(name.into()));
            return None;
        }
        if !default.is_finite() {
            self.error = Some(BuildError::NonFiniteDefault(name.into()));
            return None;
        }
        Some(Quantity {
            name: name.into(),
            sym,
            default,
            unit: unit.into(),
            doc: doc.into(),
            domain: Domain::Any,
        })
    }

    /// Declares the symbol `name` a parameter (a constant of the run) that
    /// may take any finite value ([`Domain::Any`]; see [`Self::param_in`]).
    pub fn param(self, name: &str, default: f64, unit: &str, doc: &str) -> Self {
        self.param_in(name, default, unit, doc, Domain::Any)
    }

    /// Declares the symbol `name` a parameter whose values must lie in
    /// `domain` (every path that runs the model refuses others); the
    /// default must lie in it too ([`BuildError::DefaultOutsideDomain`]).
    pub fn param_in(
        mut self,
        name: &str,
        default: f64,
        unit: &str,
        doc: &str,
        domain: Domain,
    ) -> Self {
        if let Some(mut q) = self.declare(name, default, unit, doc) {
            if !domain.is_valid() {
                self.error = Some(BuildError::BadDomain {
                    name: name.into(),
                    domain,
                });
            } else if !domain.contains(default) {
                self.error = Some(BuildError::DefaultOutsideDomain {
                    name: name.into(),
                    default,
                    domain,
                });
            } else {
                q.domain = domain;
                self.model.params.push(q);
            }
        }
        self
    }

    /// Declares the symbol `name` an input (a value the runtime supplies at
    /// every evaluation: a specified force or torque, possibly a function of
    /// time and state).
    pub fn input(mut self, name: &str, default: f64, unit: &str, doc: &str) -> Self {
        if let Some(q) = self.declare(name, default, unit, doc) {
            self.model.inputs.push(q);
        }
        self
    }

    /// Adds an output `name` (a snake-case identifier) with `values`.
    pub fn output(mut self, name: &str, doc: &str, values: &[Id]) -> Self {
        if self.error.is_some() {
            return self;
        }
        if !is_identifier(name) || name.chars().any(|c| c.is_ascii_uppercase()) {
            self.error = Some(BuildError::BadName {
                name: name.into(),
                what: "an output",
                why: "expected a snake-case Rust identifier",
            });
        } else if RESERVED.contains(&name) {
            self.error = Some(BuildError::BadName {
                name: name.into(),
                what: "an output",
                why: "the emitted module uses it",
            });
        } else if self.model.outputs.iter().any(|o| o.name == name) {
            self.error = Some(BuildError::Duplicate(name.into()));
        } else if values.is_empty() {
            self.error = Some(BuildError::Shape(format!("output `{name}` has no values")));
        } else {
            self.model.outputs.push(Output {
                name: name.into(),
                doc: doc.into(),
                values: values.to_vec(),
            });
        }
        self
    }

    /// Sets the model's documentation line.
    pub fn doc(mut self, doc: &str) -> Self {
        self.model.doc = doc.into();
        self
    }

    /// The graph, to build output expressions after declaring.
    pub fn graph(&mut self) -> &mut Graph {
        &mut self.model.graph
    }

    /// Checks the model: every expression uses only the state, parameters
    /// and inputs; the mass matrix is square and matches the speeds.
    pub fn build(self) -> Result<Model, BuildError> {
        if let Some(e) = self.error {
            return Err(e);
        }
        let m = self.model;
        let n = m.n_speeds();
        if m.mass.len() != n || m.mass.iter().any(|r| r.len() != n) || m.forcing.len() != n {
            return Err(BuildError::Shape(format!(
                "the mass matrix and forcing vector must be {n}x{n} and {n} for {n} speeds"
            )));
        }
        let allowed = m.tape_inputs();
        let check = |place: &str, ids: &[Id]| -> Result<(), BuildError> {
            match m
                .graph
                .free_symbols(ids)
                .into_iter()
                .find(|s| !allowed.contains(s))
            {
                Some(s) => Err(BuildError::Unbound {
                    place: place.to_string(),
                    symbol: m.graph.symbol_name(s).to_string(),
                }),
                None => Ok(()),
            }
        };
        check("the kinematic equations", &m.kinematics)?;
        check("the mass matrix", &m.mass_upper())?;
        check("the forcing vector", &m.forcing)?;
        for o in &m.outputs {
            check(&format!("output `{}`", o.name), &o.values)?;
        }
        check("the configuration constraints", &m.configuration)?;
        Ok(m)
    }
}

/// A model lowered to tapes: evaluates it at run time without compiling.
#[derive(Clone, Debug)]
pub struct ModelTapes {
    /// State length.
    pub n_state: usize,
    /// Number of coordinates.
    pub n_coordinates: usize,
    /// Number of parameters.
    pub n_params: usize,
    /// Number of inputs.
    pub n_inputs: usize,
    /// q̇ (n_coordinates), the mass matrix's upper triangle, the forcing.
    pub dynamics: Tape,
    /// One tape per output, in order.
    pub outputs: Vec<Tape>,
    /// The state Jacobian ∂ẋ/∂x, when built ([`Model::tapes_with_jacobian`]).
    pub jacobian: Option<crate::jacobian::JacobianTape>,
}

/// Why a model could not be evaluated.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EvalError {
    /// An argument has the wrong length.
    #[error("{what} has {got} values, the model takes {expected}")]
    Length {
        /// Which argument.
        what: &'static str,
        /// Its length.
        got: usize,
        /// The model's.
        expected: usize,
    },
    /// The mass matrix is not positive definite (or not finite).
    #[error("the mass matrix is not positive definite")]
    MassMatrix,
}

/// A model tape's inputs: the state, then the parameters, then the inputs,
/// each checked against its expected length (`[state, params, inputs]`).
pub fn pack_inputs(
    lens: [usize; 3],
    x: &[f64],
    p: &[f64],
    inp: &[f64],
) -> Result<Vec<f64>, EvalError> {
    for (what, got, expected) in [
        ("the state", x.len(), lens[0]),
        ("the parameter list", p.len(), lens[1]),
        ("the input list", inp.len(), lens[2]),
    ] {
        if got != expected {
            return Err(EvalError::Length {
                what,
                got,
                expected,
            });
        }
    }
    let mut v = Vec::with_capacity(x.len() + p.len() + inp.len());
    v.extend_from_slice(x);
    v.extend_from_slice(p);
    v.extend_from_slice(inp);
    Ok(v)
}

impl ModelTapes {
    /// Number of independent speeds.
    pub fn n_speeds(&self) -> usize {
        self.n_state - self.n_coordinates
    }

    /// The tape inputs for `(x, p, inp)`, checking lengths.
    pub fn pack(&self, x: &[f64], p: &[f64], inp: &[f64]) -> Result<Vec<f64>, EvalError> {
        pack_inputs([self.n_state, self.n_params, self.n_inputs], x, p, inp)
    }

    /// ẋ from the evaluated dynamics outputs `d` (q̇, the mass matrix's
    /// upper triangle, f), solving `M u̇ = f` by Cholesky into `out`.
    pub fn assemble(&self, d: &[f64], out: &mut [f64]) -> Result<(), EvalError> {
        let (nq, nu) = (self.n_coordinates, self.n_speeds());
        out[..nq].copy_from_slice(&d[..nq]);
        let upper = &d[nq..nq + nu * (nu + 1) / 2];
        let f = &d[nq + nu * (nu + 1) / 2..];
        if !crate::linalg::solve_spd_upper(nu, upper, f, &mut out[nq..]) {
            return Err(EvalError::MassMatrix);
        }
        Ok(())
    }

    /// ẋ at `(x, p, inp)`.
    pub fn xdot(&self, x: &[f64], p: &[f64], inp: &[f64]) -> Result<Vec<f64>, EvalError> {
        let d = self.dynamics.eval(&self.pack(x, p, inp)?);
        let mut out = vec![0.0; self.n_state];
        self.assemble(&d, &mut out)?;
        Ok(out)
    }

    /// The generalized forces the model leaves out at accelerations `a`
    /// (one per speed): `M(x) a − f(x, p, inp)`, zero when `a` is the
    /// model's own u̇. For a robot from URDF with its efforts `inp` zero,
    /// this is inverse dynamics: the joint efforts τ that give `a`
    /// (Pinocchio's `rnea(q, v, a)` when the damping is zero).
    pub fn inverse_dynamics(
        &self,
        x: &[f64],
        p: &[f64],
        inp: &[f64],
        a: &[f64],
    ) -> Result<Vec<f64>, EvalError> {
        let (nq, nu) = (self.n_coordinates, self.n_speeds());
        if a.len() != nu {
            return Err(EvalError::Length {
                what: "the acceleration list",
                got: a.len(),
                expected: nu,
            });
        }
        let d = self.dynamics.eval(&self.pack(x, p, inp)?);
        let upper = &d[nq..nq + nu * (nu + 1) / 2];
        let f = &d[nq + nu * (nu + 1) / 2..];
        Ok(crate::linalg::symmetric_upper_times(nu, upper, a)
            .iter()
            .zip(f)
            .map(|(ma, f)| ma - f)
            .collect())
    }
}

#[cfg(test)]
mod domain_tests {
    use super::*;
    use crate::frame::{Frames, Vector};
    use crate::kane::{self, Body, Load};

    #[test]
    fn domains_hold_what_they_say_and_print_it() {
        let cases: [(Domain, &[f64], &[f64], &str); 5] = [
            (
                Domain::Any,
                &[-1e300, 0.0, 5.0],
                &[f64::NAN, f64::INFINITY],
                "any finite number",
            ),
            (
                Domain::Positive,
                &[1e-300, 1.0],
                &[0.0, -0.0, -1.0, f64::INFINITY, f64::NAN],
                "positive",
            ),
            (
                Domain::NonNegative,
                &[0.0, -0.0, 2.0],
                &[-1e-300, f64::NAN],
                "zero or positive",
            ),
            (
                Domain::Negative,
                &[-1e-300, -2.0],
                &[0.0, -0.0, 1.0, f64::NEG_INFINITY, f64::NAN],
                "negative",
            ),
            (
                Domain::Open(-1.5, 2.0),
                &[-1.4999, 0.0, 1.9999],
                &[-1.5, 2.0, 3.0, f64::NAN],
                "within (-1.5, 2)",
            ),
        ];
        for (d, inside, outside, text) in cases {
            for &v in inside {
                assert!(d.contains(v), "{d} should contain {v}");
            }
            for &v in outside {
                assert!(!d.contains(v), "{d} should not contain {v}");
            }
            assert_eq!(d.to_string(), text);
        }
        // sampled ranges [lo, hi): the open upper bound itself is never drawn
        assert!(Domain::Open(-1.0, 1.0).contains_sampled(-0.5, 1.0));
        assert!(!Domain::Open(-1.0, 1.0).contains_sampled(-1.0, 0.5));
        assert!(!Domain::Open(-1.0, 1.0).contains_sampled(0.0, 1.5));
        assert!(Domain::Negative.contains_sampled(-2.0, 0.0));
        assert!(!Domain::Negative.contains_sampled(-2.0, 0.5));
        assert!(Domain::Positive.contains_sampled(0.1, 5.0));
        assert!(!Domain::Positive.contains_sampled(0.0, 5.0));
        assert!(!Domain::Positive.contains_sampled(1.0, f64::INFINITY));
        assert!(Domain::Open(0.0, 1.0).is_valid());
        assert!(!Domain::Open(1.0, 1.0).is_valid());
        assert!(!Domain::Open(0.0, f64::INFINITY).is_valid());
        assert!(!Domain::Open(f64::NAN, 1.0).is_valid());
        assert!(Domain::Closed(0.0, 0.3).contains(0.3) && Domain::Closed(0.0, 0.3).contains(0.0));
        assert!(!Domain::Closed(0.0, 0.3).contains(0.30001));
        assert_eq!(Domain::Closed(0.0, 0.3).to_string(), "within [0, 0.3]");
        assert!(Domain::Closed(1.0, 1.0).is_valid() && !Domain::Closed(1.0, 0.0).is_valid());
    }

    /// A mass on a spring, with `m` declared in `dm` at `m0`.
    fn spring(dm: Domain, m0: f64) -> Result<Model, BuildError> {
        let mut g = Graph::new();
        let (q, u) = (g.symbol("x"), g.symbol("v"));
        let (m, k) = (g.var("m"), g.var("k"));
        let (qe, ue, zero) = (g.sym(q), g.sym(u), g.num(0.0));
        let fr = Frames::new("N");
        let n = fr.root();
        let vel = Vector::new(n, [ue, zero, zero]);
        let kx = g.mul(k, qe);
        let spring = g.neg(kx);
        let sys = System {
            coordinates: vec![q],
            speeds: vec![u],
            kinematics: vec![(q, ue)],
            bodies: vec![Body {
                name: "mass".into(),
                mass: m,
                velocity: vel.clone(),
                angular_velocity: Vector::zero(),
                inertia: None,
            }],
            loads: vec![Load::Force {
                velocity: vel,
                force: Vector::new(n, [spring, zero, zero]),
            }],
            ..Default::default()
        };
        let eq = kane::derive(&mut g, &fr, &sys).expect("derives");
        Model::builder("spring", g, &sys, &eq)
            .param_in("m", m0, "kg", "mass", dm)
            .param("k", -8.0, "N/m", "stiffness (any sign)")
            .build()
    }

    #[test]
    fn the_builder_keeps_domains_and_refuses_a_default_outside_its_own() {
        let m = spring(Domain::Positive, 2.0).expect("builds");
        assert_eq!(m.params[0].domain, Domain::Positive);
        assert_eq!(m.params[1].domain, Domain::Any);
        let e = spring(Domain::Positive, 0.0).unwrap_err();
        assert_eq!(
            e,
            BuildError::DefaultOutsideDomain {
                name: "m".into(),
                default: 0.0,
                domain: Domain::Positive
            }
        );
        assert_eq!(
            e.to_string(),
            "the default of `m`, 0, is outside its domain (positive)"
        );
        assert!(matches!(
            spring(Domain::Open(3.0, 1.0), 2.0),
            Err(BuildError::BadDomain { .. })
        ));
        assert!(matches!(
            spring(Domain::Open(1.0, 3.0), 3.0),
            Err(BuildError::DefaultOutsideDomain { .. })
        ));
    }
}
