//! The top with Coulomb friction at the tip: rolling while the friction
//! rolling needs is within μs Fn, sliding with friction −μk Fn v_P/|v_P|
//! otherwise, and the exact switches between them, as modes of the one
//! driver ([`crate::driver`]).
//!
//! Two generated models run it: the rolling top (a [`TopModel`], 8 states:
//! q1..q5, u3, u4, u5; u1, u2 follow from the rolling constraints) and the
//! sliding top (a [`System`] of 10 states, q1..q5, u1..u5, from
//! `kanegen_codegen::sliding`, whose friction force is an input and whose
//! normal force comes from the row of an auxiliary speed along the
//! normal). The state the driver integrates carries both forms:
//! `q1..q5, u1..u5, W_drive, W_friction` (12 numbers). While rolling, the
//! slots of u1, u2 are not integrated (their rate is 0; every row reports
//! the rolling constraint's values), and at a switch to sliding they are
//! set from the constraint, so nothing is lost; at a switch back the slip
//! speed is zero to the event tolerance and the rolling form drops u1, u2
//! (a `Stick` located with more slip than the integration's error level is
//! v_P passing beside zero, not a stop: the slide goes on; see
//! `CoulombProblem::stopped`). With μk = 0 no slip direction is searched
//! and no 30° turns are watched: frictionless friction has no direction.
//! `W_drive` integrates the power τ (ω·d3) of the motor torque with its
//! drag, `W_friction` the power μk Fn |v_P| that sliding friction
//! dissipates, so that at any time `E = E0 + W_drive − W_friction`.
//!
//! # The normal force while sliding
//! ẋ is affine in the friction input F; with `F = Fn k`
//! (`k = −μk v_P/|v_P|`) the normal force solves the scalar equation
//! `Fn = R(Fn)`, R affine: two evaluations of the sliding model (F = 0 and
//! F = k) give `Fn = R₀ / (1 − (R₁ − R₀))` and `u̇ = u̇₀ + Fn (u̇₁ − u̇₀)`
//! exactly, with no iteration.
//!
//! # Transitions
//! - **Rolling → sliding** where the friction rolling demands, Ff, reaches
//!   μs Fn (event on `Ff − μs Fn`, rising). At that instant v_P = 0, so its
//!   direction does not say where friction points. For a rigid body the
//!   slip does not start opposite to the friction rolling demanded: the
//!   slip direction ŝ must be the one in which the slip *accelerates* under
//!   the kinetic friction −μk Fn ŝ it produces. [`slip_onset`] finds it: for
//!   every unit tangent ŝ (angle θ in the tangent plane) the sliding model
//!   with F = −μk Fn ŝ gives the slip's rate a(θ) (`slip_rate`), and the
//!   consistent ŝ is a root of `a(θ)·(n × ŝ) = 0` with `a·ŝ > 0` (scanned on
//!   360 angles, bisected to round-off; where several qualify the fastest
//!   is taken, and the count is checked in tests).
//! - **Sliding → rolling** where the slip speed reaches zero. |v_P| does not
//!   change sign, so the event is `v_P·ŝ_ref` (falling), ŝ_ref the slip
//!   direction at the segment's start; a segment also ends (and restarts
//!   with the current direction) if v_P turns more than [`TURN_DEG`] from
//!   ŝ_ref, so in a segment `v_P·ŝ_ref = 0` only where v_P = 0. For the step that
//!   crosses the stop, the friction direction is continued analytically
//!   (`−v_P/(|v_P| sgn(v_P·ŝ_ref))`, smooth through v_P = 0 along its
//!   line), so the integrator sees no kink and locates the zero on its
//!   dense output. There the rolling demand is checked: within μs Fn
//!   (strictly), rolling; beyond it, sliding goes on in the direction
//!   [`slip_onset`] gives. No regularization (no tanh, no stiction band).
//! - A slip that starts from rest takes its friction direction from the
//!   onset condition, solved again at every evaluation near the previous
//!   direction ([`slip_onset_near`]), until its speed passes the
//!   integration's own error level in v_P (100 times what the tolerances
//!   allow, about 2e-7 cm/s for Case 3 at 1e-10; the `Resolve` event, which
//!   restarts the segment with v_P's direction): below that level v_P's
//!   direction is noise. With v_P's direction there, a slip that starts
//!   with almost no rate (rolling needing just over μs Fn with μk = μs)
//!   made the friction jitter with the integration error and the step
//!   size collapse; with the onset direction held fixed instead, the slip
//!   grew in another direction (under the change of the rolling demand,
//!   not the vanishing first-order rate) and the friction, turned to it at
//!   the level, stopped it again at once, over and over. The onset
//!   condition is the consistent direction at every instant of that
//!   start; the friction's magnitude is μk Fn always. Likewise a
//!   slip that dies away asymptotically instead of crossing zero (where
//!   rolling needs exactly μk Fn, friction saturated: v_P decays like an
//!   exponential) is taken to have stopped where its speed falls to that
//!   level (the `Settle` event, treated as a stop); a slip that stops at a
//!   finite rate crosses that level 2e-9 s or so before zero, and either
//!   way the rolling demand decides what follows.
//! - Loss of contact (Fn < 0) and falling end the run in either mode;
//!   the torque band switches as in [`crate::simulate`].
//!
//! A run that re-sticks and slips repeatedly records every switch; 50
//! contact switches within 1e-9 s of each other end the run with an error
//! (a chatter the model cannot resolve) instead of stalling.

use std::cell::{Cell, RefCell};

use kanegen_codegen::sliding::outputs as out;

use crate::contact::{ContactForce, contact_force};
use crate::driver::{
    DriveConfig, DriveEnd, DriveError, Emit, EventDef, Problem, Transition, drive,
};
use crate::events::Direction;
use crate::ode::{IntegrateError, Stats};
use crate::models::{TopModel, diagnose};
use crate::simulate::{
    End, Event, EventKind, ModelKind, SimConfig, SimError, band_edges, check_run, radius,
    starts_inside, tilt,
};
use crate::system::System;

/// Length of the integrated state: q1..q5, u1..u5, W_drive, W_friction.
pub const CARRIER: usize = 12;

/// Relative hysteresis of the static limit: rolling turns to sliding where
/// the friction it needs passes μs (1 + δ) Fn, and a stopped slip rolls
/// again if rolling needs less than that. Without it, with μk = μs a slip
/// that dies away leaves rolling needing exactly μs Fn, which rounding puts
/// either side of the limit: the contact switched 50 times in 1e-9 s
/// (powered Case 1 with μs = μk = 0.15). Like the torque band's 1e-9 cm, far
/// below anything a friction coefficient means.
pub const FRICTION_HYSTERESIS: f64 = 1e-6;

/// A sliding segment ends (and the next starts from the current slip
/// direction) where v_P has turned this far from the segment's reference
/// direction, degrees.
pub const TURN_DEG: f64 = 30.0;

/// Coulomb's friction coefficients.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Friction {
    /// Static coefficient μs: rolling holds while Ff ≤ μs Fn.
    pub mu_s: f64,
    /// Kinetic coefficient μk: sliding friction is μk Fn.
    pub mu_k: f64,
}

/// The static coefficient's domain: positive.
pub const MU_S_DOMAIN: crate::Domain = crate::Domain::Positive;

/// The kinetic coefficient's domain for the static coefficient `mu_s`:
/// from 0 to `mu_s` (kinetic friction above static lets no slip start
/// consistently).
pub fn mu_k_domain(mu_s: f64) -> crate::Domain {
    crate::Domain::Closed(0.0, mu_s)
}

/// Checks `mu_s` alone (a run that never slides takes no `mu_k`).
pub fn check_mu_s(mu_s: f64) -> Result<(), crate::ParamError> {
    crate::system::check_value("mu_s", MU_S_DOMAIN, mu_s)
}

impl Friction {
    /// Checks the coefficients: `mu_s` positive, `mu_k` from 0 to `mu_s`;
    /// the first one outside, by name (`mu_s = -1 is outside its domain
    /// (positive)`).
    pub fn check(&self) -> Result<(), crate::ParamError> {
        check_mu_s(self.mu_s)?;
        crate::system::check_value("mu_k", mu_k_domain(self.mu_s), self.mu_k)
    }
}

/// The contact's state during a segment.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Contact {
    /// Rolling without slipping.
    Rolling,
    /// Sliding; `slip_dir` is the unit slip direction at the segment's
    /// start (on C's basis).
    Sliding {
        /// ŝ_ref.
        slip_dir: [f64; 3],
        /// The slip started from rest and its speed is still below the
        /// integration's error level: friction keeps `slip_dir` (see the
        /// module documentation) until the `Resolve` event.
        from_rest: bool,
    },
}

/// A segment's mode: the contact and the torque band.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mode {
    /// Inside the torque band.
    pub inside: bool,
    /// Rolling or sliding.
    pub contact: Contact,
}

/// One output row of a Coulomb run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CoulombRow {
    /// Time, s.
    pub t: f64,
    /// q1..q5, u1..u5 (while rolling, u1 and u2 from the constraint).
    pub x: [f64; 10],
    /// Sliding (true) or rolling.
    pub sliding: bool,
    /// |v_P|, cm/s (0 while rolling).
    pub slip_speed: f64,
    /// Normal force, dyne.
    pub fn_: f64,
    /// Friction force magnitude, dyne.
    pub ff: f64,
    /// Total energy, erg.
    pub energy: f64,
    /// Work of the motor torque and its drag since the start, erg.
    pub work_drive: f64,
    /// Work dissipated by sliding friction since the start, erg (≥ 0).
    pub work_friction: f64,
}

/// The result of a Coulomb run.
#[derive(Clone, Debug)]
pub struct CoulombTrajectory {
    /// Rows.
    pub rows: Vec<CoulombRow>,
    /// Events in time order (band, slide, stick, fall, loss of contact).
    pub events: Vec<Event>,
    /// How it ended.
    pub end: End,
    /// Final time.
    pub t_end: f64,
    /// Final integrated state (q1..q5, u1..u5, W_drive, W_friction).
    pub x_end: [f64; CARRIER],
    /// Work, summed over segments.
    pub stats: Stats,
    /// Segments.
    pub segments: usize,
    /// Total time spent sliding, s.
    pub time_sliding: f64,
    /// The (start, end) of each sliding interval.
    pub sliding_intervals: Vec<(f64, f64)>,
    /// The initial energy, erg.
    pub energy0: f64,
    /// The largest slip speed left at a re-stick (the event tolerance's
    /// trace), cm/s.
    pub max_stick_residual: f64,
    /// Searches for a slip direction ([`slip_onset`] at a switch,
    /// [`slip_onset_near`] per evaluation while a slip starts from rest):
    /// the work the sliding mode adds beyond its two model evaluations.
    pub onset_searches: usize,
}

/// The events of a Coulomb run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Ev {
    Fell,
    LostContact,
    Slip,
    Stick,
    Turn,
    Resolve,
    Settle,
    BandR3,
    BandR4,
}

/// What the sliding model gives at a state for a friction direction.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Slide {
    /// u̇1..u̇5.
    ud: [f64; 5],
    /// Normal force.
    fn_: f64,
    /// Friction per unit normal force.
    k: [f64; 3],
    /// v_P.
    vp: [f64; 3],
    /// ω·d3.
    spin: f64,
}

fn dot(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn norm(a: &[f64; 3]) -> f64 {
    dot(a, a).sqrt()
}

fn cross(a: &[f64; 3], b: &[f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// The sliding top's u̇1..u̇5 and Fn at `x10` with the friction force
/// `Fn k` at the contact (k on C's basis; see the module documentation),
/// and ω·d3: `(u̇, Fn, ω·d3)`.
pub fn solve_sliding<S: System<10> + ?Sized>(
    s: &S,
    x10: &[f64; 10],
    p: &[f64],
    tau: f64,
    k: [f64; 3],
) -> ([f64; 5], f64, f64) {
    let inp0 = [tau, 0.0, 0.0, 0.0];
    let r =
        |row: &[f64; 6], xd: &[f64; 10]| (0..5).map(|i| row[i] * xd[5 + i]).sum::<f64>() - row[5];
    let xd0 = s.xdot(x10, p, &inp0);
    let mut row0 = [0.0; 6];
    s.output(out::NORMAL_FORCE_ROW, x10, p, &inp0, &mut row0);
    let r0 = r(&row0, &xd0);
    let (fnorm, ud) = if k == [0.0; 3] {
        // frictionless: the second evaluation would repeat the first
        (r0, std::array::from_fn(|i| xd0[5 + i]))
    } else {
        let inp1 = [tau, k[0], k[1], k[2]];
        let xd1 = s.xdot(x10, p, &inp1);
        let mut row1 = [0.0; 6];
        s.output(out::NORMAL_FORCE_ROW, x10, p, &inp1, &mut row1);
        let r1 = r(&row1, &xd1);
        let fnorm = r0 / (1.0 - (r1 - r0));
        let ud = std::array::from_fn(|i| xd0[5 + i] + fnorm * (xd1[5 + i] - xd0[5 + i]));
        (fnorm, ud)
    };
    let mut spin = [0.0];
    s.output(out::SPIN, x10, p, &inp0, &mut spin);
    (ud, fnorm, spin[0])
}

/// The rate of the slip velocity v_P at `x10` for u̇ = `ud`, on C's basis.
pub fn slip_rate<S: System<10> + ?Sized>(
    s: &S,
    x10: &[f64; 10],
    p: &[f64],
    ud: &[f64; 5],
) -> [f64; 3] {
    let mut sr = [0.0; 18];
    s.output(out::SLIP_RATE, x10, p, &[0.0; 4], &mut sr);
    std::array::from_fn(|c| sr[c] + (0..5).map(|r| sr[3 + 3 * r + c] * ud[r]).sum::<f64>())
}

/// The direction in which slip starts at a state `x10` with v_P = 0 (see
/// the module documentation): the unit tangent ŝ whose kinetic friction
/// −μk Fn ŝ makes the slip accelerate along +ŝ. Returns ŝ on C's basis
/// and the number of consistent directions found, or `None` when there is
/// none (or the state cannot be evaluated).
///
/// With the slip's rate affine in the friction force F, `a = W (F − F_d)`
/// (W = J M⁻¹ Jᵀ positive definite, F_d the friction rolling demands),
/// `a = λ ŝ` with `F = −μk Fn ŝ` means `ŝ = −(μk Fn I + λ W⁻¹)⁻¹ F_d`, whose
/// length falls monotonically in λ from |F_d|/(μk Fn) at λ = 0: there is
/// one consistent direction when rolling needs more than μk Fn, none when
/// it needs less (the contact then sticks), which the tests check. (The
/// normal force's own dependence on F perturbs this picture only through
/// the slope; the scan does not assume it.)
pub fn slip_onset<S: System<10> + ?Sized>(
    s: &S,
    x10: &[f64; 10],
    p: &[f64],
    tau: f64,
    mu_k: f64,
) -> Option<([f64; 3], usize)> {
    onset_search(s, x10, p, tau, mu_k, None)
}

/// [`slip_onset`] near a known direction: the consistent direction within
/// 20° of `near` (16 samples, then bisection), or `None`. A slip that has
/// just started is tracked with it (see the module documentation).
pub fn slip_onset_near<S: System<10> + ?Sized>(
    s: &S,
    x10: &[f64; 10],
    p: &[f64],
    tau: f64,
    mu_k: f64,
    near: [f64; 3],
) -> Option<[f64; 3]> {
    onset_search(s, x10, p, tau, mu_k, Some(near)).map(|(d, _)| d)
}

fn onset_search<S: System<10> + ?Sized>(
    s: &S,
    x10: &[f64; 10],
    p: &[f64],
    tau: f64,
    mu_k: f64,
    near: Option<[f64; 3]>,
) -> Option<([f64; 3], usize)> {
    let mut n = [0.0; 3];
    s.output(out::NORMAL, x10, p, &[0.0; 4], &mut n);
    // a tangent basis t1, t2 = n × t1
    let helper = if n[0].abs() < 0.9 {
        [1.0, 0.0, 0.0]
    } else {
        [0.0, 1.0, 0.0]
    };
    let t1 = {
        let c = cross(&n, &helper);
        let l = norm(&c);
        [c[0] / l, c[1] / l, c[2] / l]
    };
    let t2 = cross(&n, &t1);
    let dir = |th: f64| -> [f64; 3] {
        let (sn, cs) = th.sin_cos();
        std::array::from_fn(|i| cs * t1[i] + sn * t2[i])
    };
    // g(θ) = a·(n × ŝ): zero where the slip rate is along ±ŝ; along: a·ŝ;
    // and |a|
    let eval = |th: f64| -> Option<(f64, f64, f64)> {
        let sh = dir(th);
        let k = sh.map(|v| -mu_k * v);
        let (ud, fnorm, _) = solve_sliding(s, x10, p, tau, k);
        let a = slip_rate(s, x10, p, &ud);
        let perp = cross(&n, &sh);
        let (g, along) = (dot(&a, &perp), dot(&a, &sh));
        (g.is_finite() && along.is_finite() && fnorm.is_finite()).then_some((g, along, norm(&a)))
    };
    // the whole circle in 360 samples, or 40° about `near` in 16
    let (start, span, samples) = match near {
        None => (0.0, std::f64::consts::TAU, 360),
        Some(c) => {
            let w = 20f64.to_radians();
            (dot(&c, &t2).atan2(dot(&c, &t1)) - w, 2.0 * w, 16)
        }
    };
    let step = span / samples as f64;
    let mut roots: Vec<(f64, f64)> = Vec::new();
    let mut prev = eval(start)?;
    let mut amax = prev.2;
    for i in 1..=samples {
        let th = start + i as f64 * step;
        let cur = eval(th)?;
        amax = amax.max(cur.2);
        if (prev.0 <= 0.0) != (cur.0 <= 0.0) {
            // bisect the sign change of g
            let (mut lo, mut hi, mut glo) = (th - step, th, prev.0);
            for _ in 0..60 {
                let mid = 0.5 * (lo + hi);
                let gm = eval(mid)?.0;
                if (gm <= 0.0) == (glo <= 0.0) {
                    lo = mid;
                    glo = gm;
                } else {
                    hi = mid;
                }
            }
            let root = 0.5 * (lo + hi);
            roots.push((root, eval(root)?.1));
        }
        prev = cur;
    }
    // along > 0 strictly where rolling needs more than μk Fn; where it needs
    // exactly μk Fn (μk = μs at the onset) the slip starts with zero rate
    // along the friction rolling needed, which rounding puts either side
    // of zero
    let floor = -1e-9 * amax;
    let ok: Vec<(f64, f64)> = roots.into_iter().filter(|r| r.1 > floor).collect();
    let best = ok
        .iter()
        .copied()
        .fold(None, |b: Option<(f64, f64)>, r| match b {
            Some(b) if b.1 >= r.1 => Some(b),
            _ => Some(r),
        });
    best.map(|(th, _)| (dir(th), ok.len()))
}

/// A cached sliding evaluation: state, slip reference, from rest, result.
type SlideKey = ([f64; CARRIER], [f64; 3], bool, Slide);

/// A transition that could not be made: time, q1..q5 u1..u5, cause.
type Fault = (f64, [f64; 10], String);

/// The Coulomb top as a [`Problem`] of the driver.
struct CoulombProblem<'a, M: TopModel + ?Sized, S: System<10> + ?Sized> {
    rolling: &'a M,
    sliding: &'a S,
    cfg: &'a SimConfig,
    friction: Friction,
    p: [f64; 6],
    cos_fall: f64,
    band_torque: Cell<f64>,
    /// The last rolling contact force (state, force).
    roll_cache: Cell<Option<([f64; CARRIER], Option<ContactForce>)>>,
    /// The last sliding evaluation.
    slide_cache: Cell<Option<SlideKey>>,
    /// Why a transition could not be made, and where: (t, q1..q5 u1..u5,
    /// cause).
    fault: RefCell<Option<Fault>>,
    /// (time, sliding) at the start and at every contact switch.
    switches: RefCell<Vec<(f64, bool)>>,
    /// The largest slip speed at a re-stick.
    stick_residual: Cell<f64>,
    /// Onset searches made.
    onset_searches: Cell<usize>,
}

fn x8_of(x: &[f64; CARRIER]) -> [f64; 8] {
    [x[0], x[1], x[2], x[3], x[4], x[7], x[8], x[9]]
}

fn x10_of(x: &[f64; CARRIER]) -> [f64; 10] {
    std::array::from_fn(|i| x[i])
}

impl<M: TopModel + ?Sized, S: System<10> + ?Sized> CoulombProblem<'_, M, S> {
    fn tau(&self, x: &[f64; CARRIER]) -> f64 {
        let nu = self.cfg.powered.map_or(0.0, |w| w.nu);
        self.band_torque.get() - nu * self.cfg.params.i3 * x[9]
    }

    /// The carrier with u1, u2 from the rolling constraint.
    fn with_rolling_speeds(&self, x: &[f64; CARRIER]) -> [f64; CARRIER] {
        let d = self.rolling.dependent_speeds(&x8_of(x), &self.cfg.params);
        let mut y = *x;
        y[5] = d[0];
        y[6] = d[1];
        y
    }

    fn rolling_contact(&self, x: &[f64; CARRIER]) -> Option<ContactForce> {
        if let Some((cx, c)) = self.roll_cache.get()
            && cx == *x
        {
            return c;
        }
        let x8 = x8_of(x);
        let p = &self.cfg.params;
        let xd = self.rolling.xdot(&x8, p, self.tau(x));
        let s = self.rolling.surface(x8[0], x8[1]);
        let c = (xd.iter().all(|v| v.is_finite()) && s.in_range())
            .then(|| contact_force(self.rolling, &x8, p, [xd[5], xd[6], xd[7]]));
        self.roll_cache.set(Some((*x, c)));
        c
    }

    /// The sliding model at `x` with the friction direction continued
    /// through v_P = 0 along `slip_dir`.
    fn slide(&self, x: &[f64; CARRIER], slip_dir: [f64; 3], from_rest: bool) -> Slide {
        if let Some((cx, d, fr, s)) = self.slide_cache.get()
            && cx == *x
            && d == slip_dir
            && fr == from_rest
        {
            return s;
        }
        let x10 = x10_of(x);
        let mut vp = [0.0; 3];
        self.sliding
            .output(out::SLIP_VELOCITY, &x10, &self.p, &[0.0; 4], &mut vp);
        let speed = norm(&vp);
        let mu = self.friction.mu_k;
        let k = if mu == 0.0 {
            // frictionless: no direction to find (the onset search per
            // evaluation cost 140x the rolling run with mu_k = 0)
            [0.0; 3]
        } else if from_rest {
            // the consistent direction of a slip starting at this state,
            // tracked from the onset's
            self.onset_searches.set(self.onset_searches.get() + 1);
            let d = slip_onset_near(self.sliding, &x10, &self.p, self.tau(x), mu, slip_dir)
                .unwrap_or(slip_dir);
            d.map(|v| -mu * v)
        } else if speed > 0.0 {
            let sg = if dot(&vp, &slip_dir) < 0.0 { -1.0 } else { 1.0 };
            vp.map(|v| -mu * v / (speed * sg))
        } else {
            slip_dir.map(|v| -mu * v)
        };
        let (ud, fn_, spin) = solve_sliding(self.sliding, &x10, &self.p, self.tau(x), k);
        let s = Slide {
            ud,
            fn_,
            k,
            vp,
            spin,
        };
        self.slide_cache.set(Some((*x, slip_dir, from_rest, s)));
        s
    }

    /// The slip speed below which v_P's direction is the integration's
    /// error, not the motion's: 100 times the error the tolerances allow in
    /// v_P = v_R + ω × (−r1 n) (atol and rtol on u1, u2 and, through r1,
    /// on u3..u5). A slip that starts from rest keeps its onset direction
    /// until its speed passes this (the `Resolve` event).
    fn slip_floor(&self, x: &[f64; CARRIER]) -> f64 {
        let r1 = self.cfg.params.r1;
        let scale = x[5].abs() + x[6].abs() + r1 * (x[7].abs() + x[8].abs() + x[9].abs());
        100.0 * (self.cfg.atol * (2.0 + 3.0 * r1) + self.cfg.rtol * scale)
    }

    /// Whether the slip has stopped at a `Stick` located at `x`: its speed
    /// is at most the integration's error level ([`Self::slip_floor`]).
    /// A `Stick` with more slip left is v_P passing *beside* zero within one
    /// step (v_P nearly reversed, so |cos| of its turn came back above
    /// cos 30° and the `Turn` event saw no crossing): not a stop, and
    /// snapping it to rolling would discard its kinetic energy (0.307 erg
    /// at 0.0286 cm/s in powered Case 3 with μk = 0). The slide goes on
    /// with v_P's direction, as after a turn. A slip that started from rest
    /// is below that level by construction (`Resolve` ends it there).
    fn stopped(&self, x: &[f64; CARRIER], slip_dir: [f64; 3], from_rest: bool) -> bool {
        from_rest || norm(&self.slide(x, slip_dir, from_rest).vp) <= self.slip_floor(x)
    }

    /// μs with its hysteresis, as the switches use it.
    fn mu_s_limit(&self) -> f64 {
        self.friction.mu_s * (1.0 + FRICTION_HYSTERESIS)
    }

    fn spin(&self, x: &[f64; CARRIER]) -> f64 {
        let mut spin = [0.0];
        self.sliding
            .output(out::SPIN, &x10_of(x), &self.p, &[0.0; 4], &mut spin);
        spin[0]
    }

    /// The contact after a stop of the slip (or at the start with v_P = 0):
    /// rolling if its demand is strictly within μs Fn, otherwise sliding
    /// in the onset direction. Err: no consistent slip direction.
    fn contact_at_rest(&self, x: &[f64; CARRIER]) -> Result<Contact, String> {
        let xr = self.with_rolling_speeds(x);
        match self.rolling_contact(&xr) {
            // the rolling model cannot be evaluated (the bowl's centre, where
            // the surface is not differentiable; a state outside its range):
            // its own cause, not a missing slip direction
            None => Err(diagnose(self.rolling, &x8_of(&xr), &self.cfg.params).to_string()),
            Some(c) if c.friction < self.mu_s_limit() * c.normal => Ok(Contact::Rolling),
            Some(_) => self.onset(x),
        }
    }

    fn onset(&self, x: &[f64; CARRIER]) -> Result<Contact, String> {
        let x10 = x10_of(&self.with_rolling_speeds(x));
        self.onset_searches.set(self.onset_searches.get() + 1);
        match slip_onset(self.sliding, &x10, &self.p, self.tau(x), self.friction.mu_k) {
            Some((slip_dir, _)) => Ok(Contact::Sliding {
                slip_dir,
                from_rest: true,
            }),
            None => Err(format!(
                "no slip direction is consistent with kinetic friction at q = ({:.6}, {:.6}, {:.6}, {:.6}, {:.6})",
                x[0], x[1], x[2], x[3], x[4]
            )),
        }
    }

    fn record_switch(&self, t: f64, sliding: bool) -> bool {
        let mut s = self.switches.borrow_mut();
        s.push((t, sliding));
        const CHATTER: usize = 50;
        let n = s.len();
        n > CHATTER && s[n - 1].0 - s[n - 1 - CHATTER].0 < 1e-9
    }
}

impl<M: TopModel + ?Sized, S: System<10> + ?Sized> Problem<CARRIER> for CoulombProblem<'_, M, S> {
    type Mode = Mode;
    type Event = Ev;

    fn initial_mode(&self, t: f64, x: &[f64; CARRIER]) -> Mode {
        let mut vp = [0.0; 3];
        self.sliding
            .output(out::SLIP_VELOCITY, &x10_of(x), &self.p, &[0.0; 4], &mut vp);
        let speed = norm(&vp);
        let scale =
            x[5].abs() + x[6].abs() + self.cfg.params.r1 * (x[7].abs() + x[8].abs() + x[9].abs());
        let slipping = (speed > 1e-12 * scale).then(|| Contact::Sliding {
            slip_dir: vp.map(|v| v / speed),
            from_rest: false,
        });
        // the band first (dr/dt from the rates of the contact as it starts,
        // rolling unless already slipping), then, at rest, the contact with
        // the band's torque in force
        let inside = self.cfg.powered.is_some() && {
            let m = Mode {
                inside: false,
                contact: slipping.unwrap_or(Contact::Rolling),
            };
            let rate = self
                .rhs(m, t, x)
                .map_or(0.0, |xd| x[0] * xd[0] + x[1] * xd[1]);
            starts_inside(self.cfg.powered, radius(&x8_of(x)), rate)
        };
        self.begin_segment(Mode {
            inside,
            contact: Contact::Rolling,
        });
        let contact = slipping.unwrap_or_else(|| {
            self.contact_at_rest(x).unwrap_or_else(|e| {
                *self.fault.borrow_mut() = Some((t, x10_of(x), e));
                Contact::Rolling
            })
        });
        self.switches
            .borrow_mut()
            .push((t, matches!(contact, Contact::Sliding { .. })));
        Mode { inside, contact }
    }

    fn begin_segment(&self, mode: Mode) {
        self.band_torque.set(match self.cfg.powered {
            Some(pw) if mode.inside => pw.torque,
            _ => 0.0,
        });
        self.roll_cache.set(None);
        self.slide_cache.set(None);
    }

    fn rhs(&self, mode: Mode, _t: f64, x: &[f64; CARRIER]) -> Result<[f64; CARRIER], String> {
        // a start whose contact could not be decided runs no further
        if let Some((_, _, cause)) = self.fault.borrow().as_ref() {
            return Err(cause.clone());
        }
        let tau = self.tau(x);
        let mut d = [0.0; CARRIER];
        match mode.contact {
            Contact::Rolling => {
                let xd = self.rolling.xdot(&x8_of(x), &self.cfg.params, tau);
                d[..5].copy_from_slice(&xd[..5]);
                d[7..10].copy_from_slice(&xd[5..8]);
                d[10] = tau * self.spin(x);
            }
            Contact::Sliding {
                slip_dir,
                from_rest,
            } => {
                let s = self.slide(x, slip_dir, from_rest);
                d[..5].copy_from_slice(&x[5..10]);
                d[5..10].copy_from_slice(&s.ud);
                d[10] = tau * s.spin;
                d[11] = -s.fn_ * dot(&s.k, &s.vp);
            }
        }
        if d.iter().all(|v| v.is_finite()) {
            Ok(d)
        } else {
            Err(diagnose(self.rolling, &x8_of(x), &self.cfg.params).to_string())
        }
    }

    fn events(&self, mode: Mode) -> Vec<EventDef<Ev>> {
        let ev = |id, direction| EventDef {
            id,
            direction,
            terminal: true,
        };
        let mut v = vec![
            ev(Ev::Fell, Direction::Rising),
            ev(Ev::LostContact, Direction::Falling),
        ];
        match mode.contact {
            Contact::Rolling => v.push(ev(Ev::Slip, Direction::Rising)),
            Contact::Sliding { from_rest, .. } => {
                v.push(ev(Ev::Stick, Direction::Falling));
                if from_rest {
                    v.push(ev(Ev::Resolve, Direction::Rising));
                } else {
                    // without friction its direction is of no account: no
                    // restart every 30° of turn (a reversal still ends at
                    // `Stick`, which goes on sliding unless v_P stopped)
                    if self.friction.mu_k > 0.0 {
                        v.push(ev(Ev::Turn, Direction::Falling));
                    }
                    v.push(ev(Ev::Settle, Direction::Falling));
                }
            }
        }
        if self.cfg.powered.is_some() {
            let (_, d3, _, d4) = band_edges(self.cfg.powered, mode.inside);
            v.push(ev(Ev::BandR3, d3));
            v.push(ev(Ev::BandR4, d4));
        }
        v
    }

    fn event_value(&self, mode: Mode, id: Ev, _t: f64, x: &[f64; CARRIER]) -> f64 {
        match (id, mode.contact) {
            (Ev::Fell, _) => self.cos_fall - crate::math::cos(x[2]) * crate::math::cos(x[3]),
            (Ev::LostContact, Contact::Rolling) => {
                self.rolling_contact(x).map_or(f64::NAN, |c| c.normal)
            }
            (
                Ev::LostContact,
                Contact::Sliding {
                    slip_dir,
                    from_rest,
                },
            ) => self.slide(x, slip_dir, from_rest).fn_,
            (Ev::Slip, _) => self
                .rolling_contact(x)
                .map_or(f64::NAN, |c| c.friction - self.mu_s_limit() * c.normal),
            (
                Ev::Stick,
                Contact::Sliding {
                    slip_dir,
                    from_rest,
                },
            ) => {
                // a slip that starts from rest is stopped only by a reversal
                // beyond the noise in v_P (1% of the level below which v_P's
                // direction is noise), not by rounding at its very start
                let margin = if from_rest {
                    0.01 * self.slip_floor(x)
                } else {
                    0.0
                };
                dot(&self.slide(x, slip_dir, from_rest).vp, &slip_dir) + margin
            }
            (
                Ev::Turn,
                Contact::Sliding {
                    slip_dir,
                    from_rest,
                },
            ) => {
                let vp = self.slide(x, slip_dir, from_rest).vp;
                let speed = norm(&vp);
                // where v_P is at the error level its direction is noise:
                // no turn is seen there
                if speed > self.slip_floor(x) {
                    dot(&vp, &slip_dir).abs() / speed - TURN_DEG.to_radians().cos()
                } else {
                    1.0 - TURN_DEG.to_radians().cos()
                }
            }
            (
                Ev::Resolve,
                Contact::Sliding {
                    slip_dir,
                    from_rest,
                },
            ) => norm(&self.slide(x, slip_dir, from_rest).vp) - self.slip_floor(x),
            (
                Ev::Settle,
                Contact::Sliding {
                    slip_dir,
                    from_rest,
                },
            ) => norm(&self.slide(x, slip_dir, from_rest).vp) - self.slip_floor(x),
            (Ev::Stick | Ev::Turn | Ev::Resolve | Ev::Settle, Contact::Rolling) => f64::NAN,
            (Ev::BandR3, _) => radius(&x8_of(x)) - band_edges(self.cfg.powered, mode.inside).0,
            (Ev::BandR4, _) => radius(&x8_of(x)) - band_edges(self.cfg.powered, mode.inside).2,
        }
    }

    fn transition(&self, mode: Mode, id: Ev, t: f64, x: &[f64; CARRIER]) -> Transition<Mode> {
        // a stop of the slip (not v_P passing beside zero; see `stopped`)
        let stop = match (id, mode.contact) {
            (Ev::Settle, _) => true,
            (
                Ev::Stick,
                Contact::Sliding {
                    slip_dir,
                    from_rest,
                },
            ) => self.stopped(x, slip_dir, from_rest),
            _ => false,
        };
        let next = match (id, mode.contact) {
            (Ev::Fell | Ev::LostContact, _) => return Transition::Stop,
            (Ev::BandR3 | Ev::BandR4, contact) => {
                return Transition::Switch(Mode {
                    inside: !mode.inside,
                    contact,
                });
            }
            (Ev::Slip, _) => self.onset(x),
            (
                Ev::Stick,
                Contact::Sliding {
                    slip_dir,
                    from_rest,
                },
            ) if !self.stopped(x, slip_dir, from_rest) => {
                let vp = self.slide(x, slip_dir, from_rest).vp;
                let speed = norm(&vp);
                Ok(Contact::Sliding {
                    slip_dir: vp.map(|v| v / speed),
                    from_rest: false,
                })
            }
            (
                Ev::Stick | Ev::Settle,
                Contact::Sliding {
                    slip_dir,
                    from_rest,
                },
            ) => {
                let vp = self.slide(x, slip_dir, from_rest).vp;
                self.stick_residual
                    .set(self.stick_residual.get().max(norm(&vp)));
                self.contact_at_rest(x)
            }
            (
                Ev::Turn | Ev::Resolve,
                Contact::Sliding {
                    slip_dir,
                    from_rest,
                },
            ) => {
                let vp = self.slide(x, slip_dir, from_rest).vp;
                let speed = norm(&vp);
                Ok(Contact::Sliding {
                    slip_dir: vp.map(|v| v / speed),
                    from_rest: false,
                })
            }
            (Ev::Stick | Ev::Turn | Ev::Resolve | Ev::Settle, Contact::Rolling) => {
                Err("internal: a slip event while rolling".into())
            }
        };
        match next {
            Ok(contact) => {
                let was = matches!(mode.contact, Contact::Sliding { .. });
                let now = matches!(contact, Contact::Sliding { .. });
                if (was != now || stop) && self.record_switch(t, now) {
                    *self.fault.borrow_mut() = Some((
                        t,
                        x10_of(x),
                        format!(
                            "the contact switches between rolling and sliding more than 50 times within 1e-9 s at t = {t}"
                        ),
                    ));
                    return Transition::Stop;
                }
                Transition::Switch(Mode {
                    inside: mode.inside,
                    contact,
                })
            }
            Err(e) => {
                *self.fault.borrow_mut() = Some((t, x10_of(x), e));
                Transition::Stop
            }
        }
    }

    fn remap(&self, from: Mode, to: Mode, _t: f64, x: &mut [f64; CARRIER]) {
        if from.contact == Contact::Rolling && to.contact != Contact::Rolling {
            *x = self.with_rolling_speeds(x);
        }
    }
}

/// Runs the top with Coulomb friction from `x0` (q1..q5, u1..u5: with
/// u1, u2 consistent with rolling, or not, in which case it starts
/// sliding) over `[0, duration]`. `cfg.model` must be the full model;
/// `cfg.mu_s` is ignored in favour of `friction`.
pub fn simulate_coulomb<M: TopModel + ?Sized, S: System<10> + ?Sized>(
    rolling: &M,
    sliding: &S,
    x0: [f64; 10],
    duration: f64,
    cfg: &SimConfig,
    friction: Friction,
    sink: &mut dyn FnMut(CoulombRow),
) -> Result<CoulombTrajectory, SimError> {
    check_run(&x0, duration, cfg)?;
    if cfg.model != ModelKind::Full {
        return Err(SimError::Invalid(
            "Coulomb friction runs the full model only".into(),
        ));
    }
    // mu_s positive, mu_k from 0 to mu_s: kinetic friction above static
    // means that where rolling needs just over μs Fn, sliding friction
    // μk Fn would exceed what rolling needs, and no slip direction is
    // consistent (slip_onset finds none): no motion satisfies both laws
    friction
        .check()
        .map_err(|e| SimError::Invalid(e.to_string()))?;
    let problem = CoulombProblem {
        rolling,
        sliding,
        cfg,
        friction,
        p: cfg.params.as_array(),
        cos_fall: cfg.fall_limit_deg.to_radians().cos(),
        band_torque: Cell::new(0.0),
        roll_cache: Cell::new(None),
        slide_cache: Cell::new(None),
        fault: RefCell::new(None),
        switches: RefCell::new(Vec::new()),
        stick_residual: Cell::new(0.0),
        onset_searches: Cell::new(0),
    };
    let mut xc = [0.0; CARRIER];
    xc[..10].copy_from_slice(&x0);
    let energy_of = |x: &[f64; 10]| {
        let mut e = [0.0];
        sliding.output(out::ENERGY, x, &problem.p, &[0.0; 4], &mut e);
        e[0]
    };
    let energy0 = energy_of(&x0);
    let dcfg = DriveConfig {
        method: cfg.method,
        rtol: cfg.rtol,
        atol: cfg.atol,
        max_steps: cfg.max_steps,
        output: cfg.output.clone(),
    };
    let mut events = Vec::new();
    let res = drive(&problem, xc, duration, &dcfg, &mut |mode, e| match e {
        Emit::Row { t, x } => {
            let (xr, sliding_now, speed, fnorm, ff) = match mode.contact {
                Contact::Rolling => {
                    let xr = problem.with_rolling_speeds(x);
                    let c = problem.rolling_contact(x);
                    (
                        xr,
                        false,
                        0.0,
                        c.map_or(f64::NAN, |c| c.normal),
                        c.map_or(f64::NAN, |c| c.friction),
                    )
                }
                Contact::Sliding {
                    slip_dir,
                    from_rest,
                } => {
                    let s = problem.slide(x, slip_dir, from_rest);
                    (*x, true, norm(&s.vp), s.fn_, s.fn_ * norm(&s.k))
                }
            };
            let x10 = x10_of(&xr);
            sink(CoulombRow {
                t,
                x: x10,
                sliding: sliding_now,
                slip_speed: speed,
                fn_: fnorm,
                ff,
                energy: if cfg.energy {
                    energy_of(&x10)
                } else {
                    f64::NAN
                },
                work_drive: x[10],
                work_friction: x[11],
            });
        }
        Emit::Event { id, t, x } => {
            let (kind, detail) = match id {
                Ev::Fell => (
                    EventKind::Fell,
                    format!(
                        "tilt {:.2} deg > {:.2} deg",
                        tilt(&x8_of(x)).to_degrees(),
                        cfg.fall_limit_deg
                    ),
                ),
                Ev::LostContact => (
                    EventKind::LostContact,
                    "normal force fell below zero".to_string(),
                ),
                Ev::Slip => {
                    let c = problem.rolling_contact(x);
                    (
                        EventKind::SlideStart,
                        format!(
                            "rolling needs Ff/Fn = {:.6} > mu_s = {}",
                            c.map_or(f64::NAN, |c| c.ratio()),
                            friction.mu_s
                        ),
                    )
                }
                Ev::Stick | Ev::Settle => {
                    let (slip_dir, from_rest) = match mode.contact {
                        Contact::Sliding {
                            slip_dir,
                            from_rest,
                        } => (slip_dir, from_rest),
                        Contact::Rolling => return,
                    };
                    // v_P passing beside zero: the slide goes on (a turn)
                    if id == Ev::Stick && !problem.stopped(x, slip_dir, from_rest) {
                        return;
                    }
                    let speed = norm(&problem.slide(x, slip_dir, from_rest).vp);
                    let c = problem.rolling_contact(&problem.with_rolling_speeds(x));
                    let r = c.map_or(f64::NAN, |c| c.ratio());
                    // the speed left, as the event's row shows it
                    let how = if id == Ev::Settle {
                        format!(
                            "slip speed {speed:.3e} cm/s, down to the integration's error level"
                        )
                    } else {
                        format!("slip speed {speed:.3e} cm/s (stopped)")
                    };
                    let detail = if r < friction.mu_s {
                        format!("{how}; rolling needs Ff/Fn = {r:.4} <= mu_s: rolls")
                    } else {
                        format!("{how}; rolling would need Ff/Fn = {r:.4} >= mu_s: slides on")
                    };
                    (EventKind::Stick, detail)
                }
                Ev::Turn | Ev::Resolve => return,
                Ev::BandR3 | Ev::BandR4 => (
                    if mode.inside {
                        EventKind::BandExit
                    } else {
                        EventKind::BandEnter
                    },
                    format!("r = {:.6} cm", radius(&x8_of(x))),
                ),
            };
            events.push(Event { t, kind, detail });
        }
    });
    // where the transition failed (at the start: the initial state), not
    // where the driver stopped (it never ran, when the start failed)
    if let Some((t, x, cause)) = problem.fault.take() {
        return Err(SimError::Integrate(IntegrateError::Model {
            t,
            x: x.to_vec(),
            cause,
        }));
    }
    let out = res.map_err(|e| match e {
        DriveError::Invalid(s) => SimError::Invalid(s),
        DriveError::Integrate(e) => SimError::Integrate(e),
    })?;
    let end = match out.end {
        DriveEnd::Finished => End::Finished,
        DriveEnd::Stopped(Ev::Fell) => End::Stopped(EventKind::Fell),
        DriveEnd::Stopped(_) => End::Stopped(EventKind::LostContact),
    };
    // sliding intervals from the switch log
    let sw = problem.switches.borrow();
    let mut intervals = Vec::new();
    let mut start: Option<f64> = None;
    for &(t, sl) in sw.iter() {
        match (sl, start) {
            (true, None) => start = Some(t),
            (false, Some(s0)) => {
                intervals.push((s0, t));
                start = None;
            }
            _ => {}
        }
    }
    if let Some(s0) = start {
        intervals.push((s0, out.t));
    }
    Ok(CoulombTrajectory {
        rows: Vec::new(),
        events,
        end,
        t_end: out.t,
        x_end: out.x,
        stats: out.stats,
        segments: out.segments,
        // + 0.0: an empty sum is -0.0
        time_sliding: intervals.iter().map(|(a, b)| b - a).sum::<f64>() + 0.0,
        sliding_intervals: intervals,
        energy0,
        max_stick_residual: problem.stick_residual.get(),
        onset_searches: problem.onset_searches.get(),
    })
}

/// [`simulate_coulomb`] collecting the rows.
pub fn simulate_coulomb_rows<M: TopModel + ?Sized, S: System<10> + ?Sized>(
    rolling: &M,
    sliding: &S,
    x0: [f64; 10],
    duration: f64,
    cfg: &SimConfig,
    friction: Friction,
) -> Result<CoulombTrajectory, SimError> {
    let mut rows = Vec::new();
    let mut tr = simulate_coulomb(rolling, sliding, x0, duration, cfg, friction, &mut |r| {
        rows.push(r)
    })?;
    tr.rows = rows;
    Ok(tr)
}

/// The 10-number state of a rolling 8-number state `x8` (u1, u2 from the
/// rolling constraint).
pub fn rolling_to_sliding_state<M: TopModel + ?Sized>(
    model: &M,
    x8: &[f64; 8],
    p: &crate::models::TopParams,
) -> [f64; 10] {
    let d = model.dependent_speeds(x8, p);
    [
        x8[0], x8[1], x8[2], x8[3], x8[4], d[0], d[1], x8[5], x8[6], x8[7],
    ]
}
