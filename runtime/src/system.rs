//! The one runtime trait for any mechanical system, and the tape-backed
//! implementation for models derived at run time.
//!
//! A [`System`] with state size `N` (a const generic parameter, so the
//! integrators keep the state on the stack) evaluates `ẋ(x, p, inp)` for
//! parameters `p` and inputs `inp` in the order its [`SystemInfo`] lists
//! them, plus the mass matrix, the forcing vector and each named output.
//! Code emitted by `kanegen_codegen::emit` implements it with straight-line
//! f64 arithmetic; [`TapeSystem`] implements it for any
//! `kanegen_codegen::model::Model` without compiling anything.

use std::cell::RefCell;
use std::sync::OnceLock;

use kanegen_codegen::jacobian::JacobianTape;
use kanegen_codegen::model::{Domain, Model, ModelTapes};

/// A parameter or input: name, default, unit, one line of documentation,
/// and the values it may take.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct QuantityInfo {
    /// Name.
    pub name: String,
    /// Default value.
    pub default: f64,
    /// Unit.
    pub unit: String,
    /// Documentation.
    pub doc: String,
    /// The values it may take (JSON: the domain as text, `"positive"`;
    /// inputs are `"any finite number"`).
    #[serde(serialize_with = "domain_text")]
    pub domain: Domain,
}

fn domain_text<S: serde::Serializer>(d: &Domain, s: S) -> Result<S::Ok, S::Error> {
    s.collect_str(d)
}

/// Largest magnitude a parameter may have, whatever its domain: beyond it
/// a square overflows (`--param r2=1e154` gave energies of 8e278 and 3e157
/// in one run, exit 0).
pub const MAX_MAGNITUDE: f64 = 1e150;

/// A value outside the domain its parameter declares: names the
/// parameter, the value and the domain
/// (`m = 0 is outside its domain (positive)`), or says it is beyond
/// [`MAX_MAGNITUDE`].
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{name} = {value} is {}", why(.value, .domain))]
pub struct ParamError {
    /// The parameter (or run option, `mu_s`).
    pub name: String,
    /// The value.
    pub value: f64,
    /// Its domain.
    pub domain: Domain,
}

fn why(value: &f64, domain: &Domain) -> String {
    if value.is_finite() && value.abs() > MAX_MAGNITUDE {
        format!("beyond {MAX_MAGNITUDE:e} in magnitude, where its square overflows")
    } else {
        format!("outside its domain ({domain})")
    }
}

/// Checks one value against its domain: the one check every path uses
/// ([`SystemInfo::check_params`], [`crate::TopParams::check`], the sweeps'
/// ranges, the friction coefficients).
pub fn check_value(name: &str, domain: Domain, value: f64) -> Result<(), ParamError> {
    if domain.contains(value) && value.abs() <= MAX_MAGNITUDE {
        Ok(())
    } else {
        Err(ParamError {
            name: name.into(),
            value,
            domain,
        })
    }
}

/// Checks the values a sweep takes for `name`: a grid from `start` to
/// `stop` (both ends, and so every value between: the domains are
/// intervals) or, `sampled`, the uniform range `[start, stop)`. Reports
/// the first end that is outside.
pub fn check_range(
    name: &str,
    domain: Domain,
    start: f64,
    stop: f64,
    sampled: bool,
) -> Result<(), ParamError> {
    check_value(name, domain, start)?;
    if sampled {
        if domain.contains_sampled(start, stop) && stop.abs() <= MAX_MAGNITUDE {
            Ok(())
        } else {
            Err(ParamError {
                name: name.into(),
                value: stop,
                domain,
            })
        }
    } else {
        check_value(name, domain, stop)
    }
}

/// A named output and its length.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct OutputInfo {
    /// Name.
    pub name: String,
    /// Number of values.
    pub len: usize,
    /// Documentation.
    pub doc: String,
}

/// What a system is: names and sizes, for the driver, the command line and
/// error messages.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct SystemInfo {
    /// Name.
    pub name: String,
    /// Documentation.
    pub doc: String,
    /// State names: coordinates, then independent speeds.
    pub state: Vec<String>,
    /// Number of coordinates.
    pub n_coordinates: usize,
    /// Parameters, in order.
    pub params: Vec<QuantityInfo>,
    /// Inputs, in order.
    pub inputs: Vec<QuantityInfo>,
    /// Outputs, in order.
    pub outputs: Vec<OutputInfo>,
}

type QuantityConst<'a> = (&'a str, f64, &'a str, &'a str);

impl SystemInfo {
    /// From the consts of an emitted module (every domain [`Domain::Any`];
    /// see [`Self::with_param_domains`]).
    pub fn from_consts(
        name: &str,
        doc: &str,
        state: &[&str],
        n_coordinates: usize,
        params: &[QuantityConst<'_>],
        inputs: &[QuantityConst<'_>],
        outputs: &[(&str, usize, &str)],
    ) -> SystemInfo {
        let q = |v: &[QuantityConst<'_>]| {
            v.iter()
                .map(|&(name, default, unit, doc)| QuantityInfo {
                    name: name.into(),
                    default,
                    unit: unit.into(),
                    doc: doc.into(),
                    domain: Domain::Any,
                })
                .collect()
        };
        SystemInfo {
            name: name.into(),
            doc: doc.into(),
            state: state.iter().map(|s| s.to_string()).collect(),
            n_coordinates,
            params: q(params),
            inputs: q(inputs),
            outputs: outputs
                .iter()
                .map(|&(name, len, doc)| OutputInfo {
                    name: name.into(),
                    len,
                    doc: doc.into(),
                })
                .collect(),
        }
    }

    /// From a model.
    pub fn of_model(m: &Model) -> SystemInfo {
        let q = |v: &[kanegen_codegen::model::Quantity]| {
            v.iter()
                .map(|q| QuantityInfo {
                    name: q.name.clone(),
                    default: q.default,
                    unit: q.unit.clone(),
                    doc: q.doc.clone(),
                    domain: q.domain,
                })
                .collect()
        };
        SystemInfo {
            name: m.name.clone(),
            doc: m.doc.clone(),
            state: m.state_names(),
            n_coordinates: m.n_coordinates,
            params: q(&m.params),
            inputs: q(&m.inputs),
            outputs: m
                .outputs
                .iter()
                .map(|o| OutputInfo {
                    name: o.name.clone(),
                    len: o.values.len(),
                    doc: o.doc.clone(),
                })
                .collect(),
        }
    }

    /// With the parameters' domains, in order (the emitted `System` impl
    /// gives them, from the model's declaration); extra domains are
    /// ignored, missing ones stay [`Domain::Any`].
    pub fn with_param_domains(mut self, domains: &[Domain]) -> SystemInfo {
        for (q, d) in self.params.iter_mut().zip(domains) {
            q.domain = *d;
        }
        self
    }

    /// Checks parameter values (in the order of [`Self::params`]) against
    /// their declared domains: the first one outside, by name.
    pub fn check_params(&self, p: &[f64]) -> Result<(), ParamError> {
        self.params
            .iter()
            .zip(p)
            .try_for_each(|(q, &v)| check_value(&q.name, q.domain, v))
    }

    /// The declared domain of the parameter `name`.
    pub fn param_domain(&self, name: &str) -> Option<Domain> {
        self.params
            .iter()
            .find(|q| q.name == name)
            .map(|q| q.domain)
    }

    /// Number of independent speeds.
    pub fn n_speeds(&self) -> usize {
        self.state.len() - self.n_coordinates
    }
    /// The parameters' defaults.
    pub fn defaults(&self) -> Vec<f64> {
        self.params.iter().map(|p| p.default).collect()
    }
    /// The inputs' defaults.
    pub fn input_defaults(&self) -> Vec<f64> {
        self.inputs.iter().map(|p| p.default).collect()
    }
    /// Index of the state component `name` (see [`find_name`]).
    pub fn state_index(&self, name: &str) -> Option<usize> {
        find_name(self.state.iter().map(String::as_str), name)
    }
    /// Index of the parameter `name` (see [`find_name`]).
    pub fn param_index(&self, name: &str) -> Option<usize> {
        find_name(self.params.iter().map(|q| q.name.as_str()), name)
    }
    /// Index of the input `name` (see [`find_name`]).
    pub fn input_index(&self, name: &str) -> Option<usize> {
        find_name(self.inputs.iter().map(|q| q.name.as_str()), name)
    }
    /// Index of the output `name`.
    pub fn output_index(&self, name: &str) -> Option<usize> {
        self.outputs.iter().position(|s| s.name == name)
    }
    /// Where the output `name`'s first value is in a row's outputs (the
    /// outputs' values laid end to end, as `output_columns` names them).
    pub fn output_offset(&self, name: &str) -> Option<usize> {
        let k = self.output_index(name)?;
        Some(self.outputs[..k].iter().map(|o| o.len).sum())
    }
    /// Column names of the outputs: `name` for a scalar, `name[k]` otherwise;
    /// an output named like a state component (a model file's `OUTPUT Q1`)
    /// is `output:name`, so that no two columns of a row share a name.
    pub fn output_columns(&self) -> Vec<String> {
        self.outputs
            .iter()
            .flat_map(|o| {
                let name = if self.state.contains(&o.name) {
                    format!("output:{}", o.name)
                } else {
                    o.name.clone()
                };
                (0..o.len).map(move |k| {
                    if o.len == 1 {
                        name.clone()
                    } else {
                        format!("{name}[{k}]")
                    }
                })
            })
            .collect()
    }
}

/// The index of `name` among `names`: the exact name, else the one name
/// equal to it ignoring ASCII case (a model file's names are lower case,
/// as Autolev's are case-insensitive: `--param T=2` sets its `t`); None
/// when there is neither or the case-insensitive match is not unique.
pub fn find_name<'a>(names: impl Iterator<Item = &'a str> + Clone, name: &str) -> Option<usize> {
    if let Some(k) = names.clone().position(|n| n == name) {
        return Some(k);
    }
    let mut matches = names
        .enumerate()
        .filter(|(_, n)| n.eq_ignore_ascii_case(name))
        .map(|(k, _)| k);
    match (matches.next(), matches.next()) {
        (Some(k), None) => Some(k),
        _ => None,
    }
}

/// Copies `src` into the start of `dst` (as much as fits).
#[inline]
pub fn copy_into(dst: &mut [f64], src: &[f64]) {
    for (d, s) in dst.iter_mut().zip(src) {
        *d = *s;
    }
}

/// Whether `s`'s mass matrix at `(x, p, inp)` is positive definite (all
/// Cholesky pivots positive and finite, the test the tape's solve and the
/// emitted LDLᵀ's guard apply): to name the cause when `xdot` came out NaN.
/// Allocates; not for a hot path.
pub fn mass_matrix_positive_definite<const N: usize, S: System<N> + ?Sized>(
    s: &S,
    x: &[f64; N],
    p: &[f64],
    inp: &[f64],
) -> bool {
    let nu = s.info().n_speeds();
    let mut m = vec![f64::NAN; nu * nu];
    s.mass_matrix(x, p, inp, &mut m);
    let m = &m;
    let mut packed: Vec<f64> = (0..nu)
        .flat_map(|r| (r..nu).map(move |c| m[r * nu + c]))
        .collect();
    let mut b = vec![0.0; nu];
    kanegen_codegen::linalg::cholesky_solve_in_place(nu, &mut packed, &mut b)
}

/// Any mechanical system with `N` states. See the module documentation.
///
/// `p` and `inp` must have the lengths [`SystemInfo`] gives; the driver
/// checks them once, and an implementation returns NaN rather than
/// panicking when they do not.
pub trait System<const N: usize>: Sync {
    /// Names, sizes and defaults.
    fn info(&self) -> SystemInfo;
    /// ẋ = (q̇, u̇); NaN when the mass matrix is not positive definite.
    fn xdot(&self, x: &[f64; N], p: &[f64], inp: &[f64]) -> [f64; N];
    /// The mass matrix, row-major, into `out` (NU × NU values).
    fn mass_matrix(&self, x: &[f64; N], p: &[f64], inp: &[f64], out: &mut [f64]);
    /// The forcing vector into `out` (NU values).
    fn forcing(&self, x: &[f64; N], p: &[f64], inp: &[f64], out: &mut [f64]);
    /// Output `k` (in [`SystemInfo::outputs`] order) into `out`.
    fn output(&self, k: usize, x: &[f64; N], p: &[f64], inp: &[f64], out: &mut [f64]);
    /// The Jacobian ∂ẋ/∂x, row-major (N × N values: row i is ẋᵢ), into
    /// `out`; NaN entries when the mass matrix is not positive definite.
    /// False when the system has no Jacobian (the default) or `p` or `inp`
    /// have the wrong length. Emitted systems and [`TapeSystem`] compute it
    /// exactly from the symbolic derivatives
    /// (`kanegen_codegen::jacobian`).
    fn jacobian(&self, x: &[f64; N], p: &[f64], inp: &[f64], out: &mut [f64]) -> bool {
        let _ = (x, p, inp, out);
        false
    }
    /// The generalized forces the model leaves out at accelerations `a`
    /// (NU values), `M(x) a − f(x, p, inp)`, into `out` (NU values): zero
    /// when `a` is the system's own u̇; for a robot from URDF with its
    /// efforts `inp` zero, the joint efforts τ that give `a` (inverse
    /// dynamics). From [`System::mass_matrix`] and [`System::forcing`].
    fn inverse_dynamics(&self, x: &[f64; N], p: &[f64], inp: &[f64], a: &[f64], out: &mut [f64]) {
        let nu = a.len();
        let mut m = vec![0.0; nu * nu];
        self.mass_matrix(x, p, inp, &mut m);
        self.forcing(x, p, inp, out);
        for (r, o) in out.iter_mut().enumerate().take(nu) {
            let ma: f64 = m[r * nu..(r + 1) * nu]
                .iter()
                .zip(a)
                .map(|(m, a)| m * a)
                .sum();
            *o = ma - *o;
        }
    }
}

impl<const N: usize, S: System<N> + ?Sized> System<N> for &S {
    fn info(&self) -> SystemInfo {
        (**self).info()
    }
    fn xdot(&self, x: &[f64; N], p: &[f64], inp: &[f64]) -> [f64; N] {
        (**self).xdot(x, p, inp)
    }
    fn mass_matrix(&self, x: &[f64; N], p: &[f64], inp: &[f64], out: &mut [f64]) {
        (**self).mass_matrix(x, p, inp, out)
    }
    fn forcing(&self, x: &[f64; N], p: &[f64], inp: &[f64], out: &mut [f64]) {
        (**self).forcing(x, p, inp, out)
    }
    fn output(&self, k: usize, x: &[f64; N], p: &[f64], inp: &[f64], out: &mut [f64]) {
        (**self).output(k, x, p, inp, out)
    }
    fn jacobian(&self, x: &[f64; N], p: &[f64], inp: &[f64], out: &mut [f64]) -> bool {
        (**self).jacobian(x, p, inp, out)
    }
    fn inverse_dynamics(&self, x: &[f64; N], p: &[f64], inp: &[f64], a: &[f64], out: &mut [f64]) {
        (**self).inverse_dynamics(x, p, inp, a, out)
    }
}

/// Per-thread buffers of one tape system: registers, packed inputs, the
/// dynamics outputs (reused by the solve).
#[derive(Default)]
struct Buffers {
    regs: Vec<f64>,
    inputs: Vec<f64>,
    outs: Vec<f64>,
    work: Vec<f64>,
}

thread_local! {
    /// Buffers keyed by (system uid, tape index), reused across calls so that
    /// evaluation does not allocate after the first call on a thread.
    static BUFFERS: RefCell<Vec<((u64, usize), Buffers)>> = const { RefCell::new(Vec::new()) };
}

/// A model derived at run time and evaluated on its tapes.
#[derive(Debug)]
pub struct TapeSystem<const N: usize> {
    uid: u64,
    info: SystemInfo,
    tapes: ModelTapes,
    /// The model, for the Jacobian tape (built on first use).
    model: Model,
    jacobian: OnceLock<Option<JacobianTape>>,
}

/// Why a tape system could not be made.
#[derive(Debug, PartialEq, thiserror::Error)]
pub enum TapeSystemError {
    /// The model's state length is not `N`.
    #[error("the model has {got} states, this system type takes {expected}")]
    StateSize {
        /// The model's.
        got: usize,
        /// N.
        expected: usize,
    },
    /// Lowering failed.
    #[error(transparent)]
    Tape(#[from] kanegen_codegen::tape::TapeError),
}

impl<const N: usize> TapeSystem<N> {
    /// Lowers `model` to tapes.
    pub fn new(model: &Model) -> Result<TapeSystem<N>, TapeSystemError> {
        if model.n_state() != N {
            return Err(TapeSystemError::StateSize {
                got: model.n_state(),
                expected: N,
            });
        }
        Ok(TapeSystem {
            uid: crate::models::next_tape_uid(),
            info: SystemInfo::of_model(model),
            tapes: model.tapes()?,
            model: model.clone(),
            jacobian: OnceLock::new(),
        })
    }

    /// The Jacobian tape, lowered on first use (None if lowering failed).
    pub fn jacobian_tape(&self) -> Option<&JacobianTape> {
        self.jacobian
            .get_or_init(|| JacobianTape::state(&self.model).ok())
            .as_ref()
    }

    /// The tapes.
    pub fn tapes(&self) -> &ModelTapes {
        &self.tapes
    }

    /// Evaluates tape `which` (0: dynamics, 1 + k: output k) at (x, p, inp)
    /// and hands its outputs to `f`; None when p or inp have the wrong length.
    fn with_eval<R>(
        &self,
        which: usize,
        x: &[f64; N],
        p: &[f64],
        inp: &[f64],
        f: impl FnOnce(&[f64], &mut Vec<f64>) -> R,
    ) -> Option<R> {
        let t = &self.tapes;
        if p.len() != t.n_params || inp.len() != t.n_inputs {
            return None;
        }
        let tape = if which == 0 {
            &t.dynamics
        } else {
            t.outputs.get(which - 1)?
        };
        BUFFERS.with(|b| {
            let mut b = b.borrow_mut();
            let key = (self.uid, which);
            let k = match b.iter().position(|(k, _)| *k == key) {
                Some(k) => k,
                None => {
                    b.push((
                        key,
                        Buffers {
                            regs: tape.scratch(),
                            inputs: vec![0.0; N + p.len() + inp.len()],
                            outs: vec![0.0; tape.outputs.len()],
                            work: Vec::new(),
                        },
                    ));
                    b.len() - 1
                }
            };
            let buf = &mut b[k].1;
            buf.inputs[..N].copy_from_slice(x);
            buf.inputs[N..N + p.len()].copy_from_slice(p);
            buf.inputs[N + p.len()..].copy_from_slice(inp);
            tape.eval_with(&buf.inputs, &mut buf.regs, &mut buf.outs);
            Some(f(&buf.outs, &mut buf.work))
        })
    }
}

impl<const N: usize> System<N> for TapeSystem<N> {
    fn info(&self) -> SystemInfo {
        self.info.clone()
    }
    fn xdot(&self, x: &[f64; N], p: &[f64], inp: &[f64]) -> [f64; N] {
        let mut out = [f64::NAN; N];
        let ok = self.with_eval(0, x, p, inp, |d, work| {
            // the solve factors a copy of the packed matrix in the
            // thread's work buffer
            let nq = self.tapes.n_coordinates;
            let nu = N - nq;
            let nm = nu * (nu + 1) / 2;
            out[..nq].copy_from_slice(&d[..nq]);
            out[nq..].copy_from_slice(&d[nq + nm..nq + nm + nu]);
            work.clear();
            work.extend_from_slice(&d[nq..nq + nm]);
            kanegen_codegen::linalg::cholesky_solve_in_place(nu, work, &mut out[nq..])
        });
        if ok != Some(true) {
            return [f64::NAN; N];
        }
        out
    }
    fn mass_matrix(&self, x: &[f64; N], p: &[f64], inp: &[f64], out: &mut [f64]) {
        let nq = self.tapes.n_coordinates;
        let nu = N - nq;
        self.with_eval(0, x, p, inp, |d, _| {
            for r in 0..nu {
                for c in 0..nu {
                    let (a, b) = (r.min(c), r.max(c));
                    if let Some(o) = out.get_mut(r * nu + c) {
                        *o = d[nq + kanegen_codegen::linalg::upper_index(nu, a, b)];
                    }
                }
            }
        });
    }
    fn forcing(&self, x: &[f64; N], p: &[f64], inp: &[f64], out: &mut [f64]) {
        let nq = self.tapes.n_coordinates;
        let nu = N - nq;
        let nm = nu * (nu + 1) / 2;
        self.with_eval(0, x, p, inp, |d, _| copy_into(out, &d[nq + nm..]));
    }
    fn output(&self, k: usize, x: &[f64; N], p: &[f64], inp: &[f64], out: &mut [f64]) {
        self.with_eval(1 + k, x, p, inp, |d, _| copy_into(out, d));
    }
    fn jacobian(&self, x: &[f64; N], p: &[f64], inp: &[f64], out: &mut [f64]) -> bool {
        let Some(jt) = self.jacobian_tape() else {
            return false;
        };
        match jt.eval(x, p, inp) {
            Ok((_, j)) => copy_into(out, &j),
            Err(kanegen_codegen::model::EvalError::MassMatrix) => {
                out.iter_mut().take(N * N).for_each(|v| *v = f64::NAN)
            }
            Err(_) => return false,
        }
        true
    }
}
