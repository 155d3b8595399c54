//! The top as a system: its parameters, the view of a top-shaped
//! [`System<8>`] its scenario reads ([`TopModel`] over [`TopSystem`]), and
//! [`Top`], a top on the tape or any system checked to be one.

use std::cell::RefCell;

use kanegen_codegen::top::ModelError;

use crate::system::{QuantityInfo, System, SystemInfo, TapeSystem};

/// The top's physical parameters (Table 1 of the paper by default; g, cm, s).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TopParams {
    /// Mass m, g.
    pub m: f64,
    /// Gravitational acceleration g, cm/s².
    pub g: f64,
    /// Tip radius r1, cm.
    pub r1: f64,
    /// Distance r2 from the tip centre R to the mass centre M, cm.
    pub r2: f64,
    /// Transverse central moment of inertia I1, g cm².
    pub i1: f64,
    /// Axial moment of inertia I3, g cm².
    pub i3: f64,
}

impl TopParams {
    /// Table 1: m = 2.81 g, g = 981 cm/s², r1 = 0.064 cm, r2 = 0.71234 cm,
    /// I1 = 0.583271 g cm², I3 = 0.856495 g cm².
    pub fn paper() -> TopParams {
        let [m, g, r1, r2, i1, i3] = kanegen_codegen::top::PAPER_PARAMS;
        TopParams {
            m,
            g,
            r1,
            r2,
            i1,
            i3,
        }
    }
    /// As the array `[m, g, r1, r2, I1, I3]` the generated code takes.
    pub fn as_array(&self) -> [f64; 6] {
        [self.m, self.g, self.r1, self.r2, self.i1, self.i3]
    }

    /// Checks the values against the rolling top's declared domains
    /// (`kanegen_codegen::top::PARAM_DOMAINS`: m, r1, I1, I3 positive, g
    /// any, r2 zero or positive); the first one outside, by name.
    pub fn check(&self) -> Result<(), crate::ParamError> {
        self.check_in(&kanegen_codegen::top::PARAM_DOMAINS)
    }

    /// Checks the values against `domains` (in `[m, g, r1, r2, I1, I3]`
    /// order: another model of the top, e.g. the sliding one, declares
    /// its own).
    pub fn check_in(&self, domains: &[crate::Domain; 6]) -> Result<(), crate::ParamError> {
        let names = kanegen_codegen::top::PARAM_NAMES;
        names
            .iter()
            .zip(domains)
            .zip(self.as_array())
            .try_for_each(|((n, d), v)| crate::system::check_value(n, *d, v))
    }
}

impl Default for TopParams {
    fn default() -> Self {
        TopParams::paper()
    }
}

/// The surface and its derivatives at a point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfacePoint {
    /// h
    pub h: f64,
    /// ∂h/∂x
    pub hx: f64,
    /// ∂h/∂y
    pub hy: f64,
    /// ∂²h/∂x²
    pub hxx: f64,
    /// ∂²h/∂x∂y
    pub hxy: f64,
    /// ∂²h/∂y²
    pub hyy: f64,
}

/// The largest slope or curvature (in the model's units, 1 and 1/cm) at
/// which the contact geometry is evaluated. The equations hold powers of the
/// derivatives (1 + hx² + hy² and its powers, products with the curvatures),
/// which overflow or lose every digit long before f64's range ends: with
/// `--surface 1e155*x` the slope squared is infinite, the normal force
/// comes out exactly 0 and the top "rolls" frozen in place with finite
/// numbers. 1e30 keeps the tenth power finite; a slope of 1e30 is a wall.
pub const MAX_SURFACE_DERIVATIVE: f64 = 1e30;

impl SurfacePoint {
    /// From `[h, hx, hy, hxx, hxy, hyy]`.
    pub fn from_array(a: [f64; 6]) -> SurfacePoint {
        SurfacePoint {
            h: a[0],
            hx: a[1],
            hy: a[2],
            hxx: a[3],
            hxy: a[4],
            hyy: a[5],
        }
    }
    /// True when every derivative is within [`MAX_SURFACE_DERIVATIVE`]
    /// (and finite).
    pub fn in_range(&self) -> bool {
        [self.hx, self.hy, self.hxx, self.hxy, self.hyy]
            .iter()
            .all(|v| v.abs() <= MAX_SURFACE_DERIVATIVE)
    }
    /// True when h and every derivative are finite.
    pub fn is_finite(&self) -> bool {
        [self.h, self.hx, self.hy, self.hxx, self.hxy, self.hyy]
            .iter()
            .all(|v| v.is_finite())
    }
}

/// Contact kinematics: what the contact force needs besides u̇.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactKinematics {
    /// Acceleration of M with every u̇ = 0, on C's basis.
    pub accel0: [f64; 3],
    /// Partial velocities of M for u3, u4, u5, on C's basis.
    pub partial_velocity: [[f64; 3]; 3],
    /// Unit surface normal on C's basis.
    pub normal: [f64; 3],
}

impl ContactKinematics {
    /// From the 15 values of the generated `contact` function.
    pub fn from_array(a: [f64; 15]) -> ContactKinematics {
        ContactKinematics {
            accel0: [a[0], a[1], a[2]],
            partial_velocity: [[a[3], a[4], a[5]], [a[6], a[7], a[8]], [a[9], a[10], a[11]]],
            normal: [a[12], a[13], a[14]],
        }
    }
}

/// The paper's top as seen by its scenario (the contact force, the Coulomb
/// switch, eq. (40), the view): ẋ with a torque, the mass matrix, the
/// rolling constraints' speeds, the surface, the contact kinematics and
/// the energy, with the parameters as [`TopParams`]. State order
/// everywhere: x = (q1, q2, q3, q4, q5, u3, u4, u5).
///
/// Nothing implements it but the blanket impl over [`TopSystem`]: every top
/// is an ordinary [`System<8>`] (compiled by `#[derive(TopModel)]` or on
/// the tape as [`Top`]), and these methods read its equations and outputs.
pub trait TopModel: Sync {
    /// The surface's source text (or built-in name).
    fn surface_source(&self) -> &str;
    /// ẋ with applied torque `tau` about the symmetry axis (NaN if the mass
    /// matrix is not positive definite).
    fn xdot(&self, x: &[f64; 8], p: &TopParams, tau: f64) -> [f64; 8];
    /// Mass matrix for (u̇3, u̇4, u̇5).
    fn mass_matrix(&self, x: &[f64; 8], p: &TopParams) -> [[f64; 3]; 3];
    /// Forcing vector.
    fn forcing(&self, x: &[f64; 8], p: &TopParams, tau: f64) -> [f64; 3];
    /// u1 = q̇1, u2 = q̇2.
    fn dependent_speeds(&self, x: &[f64; 8], p: &TopParams) -> [f64; 2];
    /// h and its derivatives at (x, y).
    fn surface(&self, x: f64, y: f64) -> SurfacePoint;
    /// Contact kinematics at a state.
    fn contact(&self, x: &[f64; 8], p: &TopParams) -> ContactKinematics;
    /// Total energy (kinetic + potential).
    fn energy(&self, x: &[f64; 8], p: &TopParams) -> f64;
}

/// A [`System<8>`] that is the paper's top: the model of
/// `kanegen_codegen::top::model_on` (states q1..q5, u3, u4, u5; parameters
/// m, g, r1, r2, I1, I3; the input τ; the outputs
/// `kanegen_codegen::top::OUTPUT_NAMES` in that order) on some surface.
/// `#[derive(TopModel)]` implements it for the compiled surface; [`Top`]
/// for a top on the tape or any other system checked to have that shape.
pub trait TopSystem: System<8> {
    /// The surface's source text (or built-in name).
    fn surface_source(&self) -> &str;
}

/// Output indices of the top's model (`kanegen_codegen::top::OUTPUT_NAMES`).
const DEPENDENT_SPEEDS: usize = 0;
const CONTACT: usize = 1;
const ENERGY: usize = 2;
const SURFACE: usize = 3;

impl<T: TopSystem + ?Sized> TopModel for T {
    fn surface_source(&self) -> &str {
        TopSystem::surface_source(self)
    }
    #[inline]
    fn xdot(&self, x: &[f64; 8], p: &TopParams, tau: f64) -> [f64; 8] {
        System::xdot(self, x, &p.as_array(), &[tau])
    }
    fn mass_matrix(&self, x: &[f64; 8], p: &TopParams) -> [[f64; 3]; 3] {
        let mut m = [f64::NAN; 9];
        System::mass_matrix(self, x, &p.as_array(), &[0.0], &mut m);
        [[m[0], m[1], m[2]], [m[3], m[4], m[5]], [m[6], m[7], m[8]]]
    }
    fn forcing(&self, x: &[f64; 8], p: &TopParams, tau: f64) -> [f64; 3] {
        let mut f = [f64::NAN; 3];
        System::forcing(self, x, &p.as_array(), &[tau], &mut f);
        f
    }
    #[inline]
    fn dependent_speeds(&self, x: &[f64; 8], p: &TopParams) -> [f64; 2] {
        let mut o = [f64::NAN; 2];
        self.output(DEPENDENT_SPEEDS, x, &p.as_array(), &[0.0], &mut o);
        o
    }
    #[inline]
    fn surface(&self, x: f64, y: f64) -> SurfacePoint {
        // the surface depends on q1, q2 only
        let at = [x, y, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        let mut o = [f64::NAN; 6];
        self.output(SURFACE, &at, &TopParams::paper().as_array(), &[0.0], &mut o);
        SurfacePoint::from_array(o)
    }
    #[inline]
    fn contact(&self, x: &[f64; 8], p: &TopParams) -> ContactKinematics {
        let mut o = [f64::NAN; 15];
        self.output(CONTACT, x, &p.as_array(), &[0.0], &mut o);
        ContactKinematics::from_array(o)
    }
    #[inline]
    fn energy(&self, x: &[f64; 8], p: &TopParams) -> f64 {
        let mut o = [f64::NAN; 1];
        self.output(ENERGY, x, &p.as_array(), &[0.0], &mut o);
        o[0]
    }
}

/// A top as a [`System<8>`] with the surface it stands on: the top derived
/// now and run on the tape ([`Top::on_tape`]), or any system of eight
/// states checked to be the top's model ([`Top::new`]).
#[derive(Debug)]
pub struct Top<S = TapeSystem<8>> {
    source: String,
    system: S,
}

/// Why a system is not a top ([`Top::new`]) or a surface not a model
/// ([`Top::on_tape`]).
#[derive(Debug, thiserror::Error)]
pub enum TopError {
    /// Derivation or lowering failed.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// Lowering failed.
    #[error(transparent)]
    Tape(#[from] crate::system::TapeSystemError),
    /// The system's states, parameters, inputs or outputs are not the top's.
    #[error("`{system}` is not the top's model: {why}")]
    Shape {
        /// The system's name.
        system: String,
        /// What differs.
        why: String,
    },
}

impl Top<TapeSystem<8>> {
    /// Derives the top on `surface` (expression text or built-in name) and
    /// lowers it to tapes.
    pub fn on_tape(surface: &str) -> Result<Top<TapeSystem<8>>, TopError> {
        let model = kanegen_codegen::top::model_on(surface)?;
        Top::new(surface, TapeSystem::<8>::new(&model)?)
    }
}

impl<S: System<8>> Top<S> {
    /// `system` as the top on `surface`, after checking that its states,
    /// parameters, input and outputs are the top model's, in order.
    pub fn new(surface: &str, system: S) -> Result<Top<S>, TopError> {
        use kanegen_codegen::top::{
            INPUT_NAMES, OUTPUT_NAMES, OUTPUT_SIZES, PARAM_NAMES, STATE_NAMES,
        };
        let info = system.info();
        let shape = |why: String| TopError::Shape {
            system: info.name.clone(),
            why,
        };
        let names = |v: &[QuantityInfo]| v.iter().map(|q| q.name.clone()).collect::<Vec<_>>();
        let check = |what: &str, got: Vec<String>, want: &[&str]| {
            if got.iter().map(String::as_str).eq(want.iter().copied()) {
                Ok(())
            } else {
                Err(shape(format!("its {what} are {got:?}, the top's {want:?}")))
            }
        };
        check("states", info.state.clone(), &STATE_NAMES)?;
        check("parameters", names(&info.params), &PARAM_NAMES)?;
        check("inputs", names(&info.inputs), &INPUT_NAMES)?;
        let outs: Vec<(String, usize)> = info
            .outputs
            .iter()
            .map(|o| (o.name.clone(), o.len))
            .collect();
        let want: Vec<(String, usize)> = OUTPUT_NAMES
            .iter()
            .zip(OUTPUT_SIZES)
            .map(|(n, k)| (n.to_string(), k))
            .collect();
        if outs.len() < want.len() || outs[..want.len()] != want[..] {
            return Err(shape(format!(
                "its outputs are {outs:?}, the top's begin {want:?}"
            )));
        }
        Ok(Top {
            source: surface.to_string(),
            system,
        })
    }

    /// The system.
    pub fn system(&self) -> &S {
        &self.system
    }
}

impl<S: System<8>> System<8> for Top<S> {
    fn info(&self) -> SystemInfo {
        self.system.info()
    }
    #[inline]
    fn xdot(&self, x: &[f64; 8], p: &[f64], inp: &[f64]) -> [f64; 8] {
        self.system.xdot(x, p, inp)
    }
    fn mass_matrix(&self, x: &[f64; 8], p: &[f64], inp: &[f64], out: &mut [f64]) {
        self.system.mass_matrix(x, p, inp, out)
    }
    fn forcing(&self, x: &[f64; 8], p: &[f64], inp: &[f64], out: &mut [f64]) {
        self.system.forcing(x, p, inp, out)
    }
    #[inline]
    fn output(&self, k: usize, x: &[f64; 8], p: &[f64], inp: &[f64], out: &mut [f64]) {
        self.system.output(k, x, p, inp, out)
    }
    fn jacobian(&self, x: &[f64; 8], p: &[f64], inp: &[f64], out: &mut [f64]) -> bool {
        self.system.jacobian(x, p, inp, out)
    }
}

impl<S: System<8>> TopSystem for Top<S> {
    fn surface_source(&self) -> &str {
        &self.source
    }
}

/// A scratch register file and its key (model uid, tape kind).
type ScratchEntry = ((u64, usize), Vec<f64>);

thread_local! {
    /// Scratch register files, reused across calls (one per tape kind), so
    /// that evaluation does not allocate after the first call on a thread.
    /// Keyed by (model uid, tape kind).
    static SCRATCH: RefCell<Vec<ScratchEntry>> = const { RefCell::new(Vec::new()) };
}

/// A fresh key for [`eval_tape`]'s thread-local scratch.
pub fn next_tape_uid() -> u64 {
    static NEXT: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed)
}

/// Evaluates `tape` with a scratch register file kept per thread under
/// `key` (see [`next_tape_uid`]), so repeated calls do not allocate.
pub fn eval_tape<const N: usize>(
    tape: &kanegen_codegen::tape::Tape,
    key: (u64, usize),
    inputs: &[f64],
) -> [f64; N] {
    let mut out = [0.0; N];
    SCRATCH.with(|s| {
        let mut s = s.borrow_mut();
        let k = match s.iter().position(|(a, _)| *a == key) {
            Some(k) => k,
            None => {
                s.push((key, tape.scratch()));
                s.len() - 1
            }
        };
        tape.eval_with(inputs, &mut s[k].1, &mut out);
    });
    out
}

/// Why ẋ could not be evaluated at a state.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EvalError {
    /// The state itself holds NaN or an infinity.
    #[error("the state is not finite")]
    NonFiniteState,
    /// The surface or one of its derivatives is not finite where the top is.
    #[error(
        "the surface is not differentiable at (q1, q2) = ({x}, {y}): h or its derivatives are not finite there"
    )]
    Surface {
        /// q1
        x: f64,
        /// q2
        y: f64,
    },
    /// A slope or curvature of the surface is beyond
    /// [`MAX_SURFACE_DERIVATIVE`] where the top is.
    #[error(
        "the surface is too steep or too sharply curved at (q1, q2) = ({x}, {y}) to evaluate the contact ({what} = {value:e}; the limit is 1e30)"
    )]
    SurfaceRange {
        /// q1
        x: f64,
        /// q2
        y: f64,
        /// Which derivative.
        what: &'static str,
        /// Its value.
        value: f64,
    },
    /// The mass matrix is not positive definite.
    #[error("the mass matrix is not positive definite")]
    MassMatrix,
    /// Anything else non-finite in ẋ.
    #[error("the state derivative is not finite")]
    NonFiniteDerivative,
}

/// The derivative of `s` that is out of range, as an error.
pub fn range_error(s: &SurfacePoint, x: &[f64; 8]) -> Option<EvalError> {
    range_error_at(s, x[0], x[1])
}

/// [`range_error`] at (q1, q2) = (`x`, `y`).
fn range_error_at(s: &SurfacePoint, x: f64, y: f64) -> Option<EvalError> {
    if s.in_range() {
        return None;
    }
    let all = [
        ("hx", s.hx),
        ("hy", s.hy),
        ("hxx", s.hxx),
        ("hxy", s.hxy),
        ("hyy", s.hyy),
    ];
    let (what, value) = all
        .into_iter()
        .find(|(_, v)| v.is_nan() || v.abs() > MAX_SURFACE_DERIVATIVE)?;
    Some(EvalError::SurfaceRange { x, y, what, value })
}

/// ẋ with a diagnosis when it is not finite or the surface is out of range
/// ([`MAX_SURFACE_DERIVATIVE`]): the state, the surface at (q1, q2), the
/// mass matrix, in that order.
pub fn checked_xdot<M: TopModel + ?Sized>(
    model: &M,
    x: &[f64; 8],
    p: &TopParams,
    tau: f64,
) -> Result<[f64; 8], EvalError> {
    let xd = model.xdot(x, p, tau);
    if xd.iter().all(|v| v.is_finite())
        && x.iter().all(|v| v.is_finite())
        && model.surface(x[0], x[1]).in_range()
    {
        return Ok(xd);
    }
    Err(diagnose(model, x, p))
}

/// The cause of a non-finite ẋ at `x`.
pub fn diagnose<M: TopModel + ?Sized>(model: &M, x: &[f64; 8], p: &TopParams) -> EvalError {
    diagnose_with(x, || model.surface(x[0], x[1]), || model.mass_matrix(x, p))
}

/// The cause of a non-finite ẋ at the state `x` of a top in any
/// orientation (q1, q2 first: the paper's angles or quaternion
/// coordinates), from the surface at (q1, q2) and the mass matrix of the
/// three independent speeds, each evaluated only where the check before
/// it passed: the state, the surface, the mass matrix, in that order.
pub fn diagnose_with(
    x: &[f64],
    surface: impl FnOnce() -> SurfacePoint,
    mass: impl FnOnce() -> [[f64; 3]; 3],
) -> EvalError {
    if !x.iter().all(|v| v.is_finite()) {
        return EvalError::NonFiniteState;
    }
    let s = surface();
    if !s.is_finite() {
        return EvalError::Surface { x: x[0], y: x[1] };
    }
    if let Some(e) = range_error_at(&s, x[0], x[1]) {
        return e;
    }
    let m = mass();
    let upper = [m[0][0], m[0][1], m[0][2], m[1][1], m[1][2], m[2][2]];
    if kanegen_codegen::top::solve_spd3(&upper, &[0.0; 3]).is_none() {
        return EvalError::MassMatrix;
    }
    EvalError::NonFiniteDerivative
}
