//! Top models: the trait the generated code implements, the parameters, and
//! a tape-backed model for surfaces given at run time.

use std::cell::RefCell;

use kanegen_codegen::top::{ModelError, TopTape, assemble_xdot, tape_inputs};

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

/// A top on a surface with generated equations of motion. State order
/// everywhere: x = (q1, q2, q3, q4, q5, u3, u4, u5).
///
/// Implemented by `#[derive(kanegen_derive::TopModel)]` with compiled code,
/// and by [`TapeTop`] for surfaces given at run time.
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

impl<T: TopModel + ?Sized> TopModel for &T {
    fn surface_source(&self) -> &str {
        (**self).surface_source()
    }
    fn xdot(&self, x: &[f64; 8], p: &TopParams, tau: f64) -> [f64; 8] {
        (**self).xdot(x, p, tau)
    }
    fn mass_matrix(&self, x: &[f64; 8], p: &TopParams) -> [[f64; 3]; 3] {
        (**self).mass_matrix(x, p)
    }
    fn forcing(&self, x: &[f64; 8], p: &TopParams, tau: f64) -> [f64; 3] {
        (**self).forcing(x, p, tau)
    }
    fn dependent_speeds(&self, x: &[f64; 8], p: &TopParams) -> [f64; 2] {
        (**self).dependent_speeds(x, p)
    }
    fn surface(&self, x: f64, y: f64) -> SurfacePoint {
        (**self).surface(x, y)
    }
    fn contact(&self, x: &[f64; 8], p: &TopParams) -> ContactKinematics {
        (**self).contact(x, p)
    }
    fn energy(&self, x: &[f64; 8], p: &TopParams) -> f64 {
        (**self).energy(x, p)
    }
}

/// A top whose equations are derived at run time and evaluated on tapes.
#[derive(Debug)]
pub struct TapeTop {
    /// Unique per instance: keys the thread-local scratch.
    uid: u64,
    source: String,
    tapes: TopTape,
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

impl TapeTop {
    /// Derives the top on `surface` (expression text or built-in name).
    pub fn new(surface: &str) -> Result<TapeTop, ModelError> {
        Ok(TapeTop {
            uid: next_tape_uid(),
            source: surface.to_string(),
            tapes: TopTape::new(surface)?,
        })
    }

    /// The tapes.
    pub fn tapes(&self) -> &TopTape {
        &self.tapes
    }

    fn run<const N: usize>(&self, which: usize, inputs: &[f64]) -> [f64; N] {
        let tape = match which {
            0 => &self.tapes.dynamics,
            1 => &self.tapes.surface,
            2 => &self.tapes.contact,
            _ => &self.tapes.energy,
        };
        eval_tape(tape, (self.uid, which), inputs)
    }

    fn dynamics(&self, x: &[f64; 8], p: &TopParams, tau: f64) -> [f64; 11] {
        self.run(0, &tape_inputs(x, &p.as_array(), tau))
    }
}

impl TopModel for TapeTop {
    fn surface_source(&self) -> &str {
        &self.source
    }
    fn xdot(&self, x: &[f64; 8], p: &TopParams, tau: f64) -> [f64; 8] {
        let d = self.dynamics(x, p, tau);
        assemble_xdot(x, &d).unwrap_or([f64::NAN; 8])
    }
    fn mass_matrix(&self, x: &[f64; 8], p: &TopParams) -> [[f64; 3]; 3] {
        let d = self.dynamics(x, p, 0.0);
        [[d[2], d[3], d[4]], [d[3], d[5], d[6]], [d[4], d[6], d[7]]]
    }
    fn forcing(&self, x: &[f64; 8], p: &TopParams, tau: f64) -> [f64; 3] {
        let d = self.dynamics(x, p, tau);
        [d[8], d[9], d[10]]
    }
    fn dependent_speeds(&self, x: &[f64; 8], p: &TopParams) -> [f64; 2] {
        let d = self.dynamics(x, p, 0.0);
        [d[0], d[1]]
    }
    fn surface(&self, x: f64, y: f64) -> SurfacePoint {
        SurfacePoint::from_array(self.run(1, &[x, y]))
    }
    fn contact(&self, x: &[f64; 8], p: &TopParams) -> ContactKinematics {
        ContactKinematics::from_array(self.run(2, &tape_inputs(x, &p.as_array(), 0.0)))
    }
    fn energy(&self, x: &[f64; 8], p: &TopParams) -> f64 {
        self.run::<1>(3, &tape_inputs(x, &p.as_array(), 0.0))[0]
    }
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
    Some(EvalError::SurfaceRange {
        x: x[0],
        y: x[1],
        what,
        value,
    })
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
    if !x.iter().all(|v| v.is_finite()) {
        return EvalError::NonFiniteState;
    }
    let s = model.surface(x[0], x[1]);
    if !s.is_finite() {
        return EvalError::Surface { x: x[0], y: x[1] };
    }
    if let Some(e) = range_error(&s, x) {
        return e;
    }
    let m = model.mass_matrix(x, p);
    let upper = [m[0][0], m[0][1], m[0][2], m[1][1], m[1][2], m[2][2]];
    if kanegen_codegen::top::solve_spd3(&upper, &[0.0; 3]).is_none() {
        return EvalError::MassMatrix;
    }
    EvalError::NonFiniteDerivative
}
