//! The top with Coulomb friction at the tip: rolling while the friction
//! rolling needs is within μs Fn, sliding with friction −μk Fn v_P/|v_P|
//! otherwise, and the exact switches between them, as modes of the one
//! driver ([`crate::driver`]).
//!
//! Two generated models run it: the rolling top (a [`TopModel`](crate::models::TopModel), 8 states:
//! q1..q5, u3, u4, u5; u1, u2 follow from the rolling constraints) and the
//! sliding top (a [`System`](crate::system::System) of 10 states, q1..q5, u1..u5, from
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
//! - A slip that stops at that level (a `Settle`, or a stop with at least
//!   half that speed left) where rolling still needs more than μs Fn
//!   slides on from rest *at* the level. Its `Resolve` then waits for
//!   twice the level ([`RESOLVE_FROM_FLOOR`], kept in that segment's mode
//!   only: `Contact::Sliding`'s `from_floor`): with the same level for
//!   both, at μk = μs, the slip from rest grew past it at once in a
//!   direction across the onset's, friction along v_P's direction stopped
//!   it 5e-13 s later, and the run cycled Resolve/Settle with no progress
//!   (docs/tops.md, "The chatter at μk = μs"). Every other slide (from
//!   rolling, or after a stop at zero slip) resolves at the level, as
//!   before.
//! - Loss of contact (Fn < 0) and falling end the run in either mode;
//!   the torque band switches as in [`crate::simulate`].
//!
//! A run that re-sticks and slips repeatedly records every switch (a stop
//! that slides on included); [`SWITCH_GUARD_COUNT`] = 50 switches within
//! 1e-9 s end the run with an error (a chatter the model cannot resolve),
//! and so do 50 within [`LIVELOCK_FRACTION`] = 1e-6 of the run's duration
//! (a livelock: at that pace the run would need more than 5e7 switches),
//! instead of stalling.
//!
//! # Orientation
//! The same problem runs in the paper's 1-2-3 angles ([`simulate_coulomb`]:
//! the rolling top of 8 states, the sliding top of 10, the carrier of
//! [`CARRIER`] = 12) and in quaternion coordinates
//! ([`simulate_coulomb_quaternion`]: q1, q2, e0..e3 in place of q1..q5,
//! ω on E's basis w1, w2, w3 in place of u3, u4, u5; 9, 11 and
//! [`CARRIER_QUATERNION`] = 13 numbers), which has no singular
//! orientation. Nothing else differs: the coordinates come first, u1, u2
//! next, the three independent speeds last, in every state, so the switch
//! maps the state between the two models the same way in both. The Euler
//! parameters are carried through every switch untouched (their norm is
//! never read: the direction cosines are those of e/|e|), so `e·e − 1`
//! stays at the integration's error however often the contact switches;
//! the fall event reads the tilt from e. A powered run's drag acts on the
//! last speed: u5 in the paper's angles (eq. (48)), w3 = ω·d3 in
//! quaternion coordinates.
//!
//! # The rattleback
//! Kane and Levinson's rattleback is a third client
//! ([`simulate_coulomb_rattleback`]): its rolling model (9 states e0..e3,
//! x, y, w1, w2, w3) and its sliding model (11: e0..e3, x, y, vx, vy, w1,
//! w2, w3, G's horizontal velocity in the slots of u1, u2) have the
//! quaternion top's layout, and what the problem reads of the top goes
//! through the `RollingTop` trait: the sliding model's
//! parameters, the lever of the rates of turn in the slip speed (r1; the
//! rattleback's longest semi-axis), the unit of the events' slip speed,
//! the tilt, the contact force rolling needs (for the rattleback, from the
//! sliding model at zero slip). No torque, no fall limit, SI units.
//!
//! The parts: `law` (the coefficients and the sliding model under
//! kinetic friction), `onset` (the direction a slip starts in),
//! `problem` (the driver's modes, events and transitions), `rolling` (the
//! rolling top as the problem reads it, in either orientation),
//! `rattleback` (the rattleback as the problem reads it), `run` (the
//! run into rows). Dot and cross products and norms of 3-vectors are
//! nalgebra's `Vector3`, which forms them exactly as the hand-written
//! versions it replaced (the test below checks the bits).

mod law;
mod onset;
mod problem;
mod rattleback;
mod rolling;
mod run;

pub use law::{
    FRICTION_HYSTERESIS, Friction, MU_S_DOMAIN, check_mu_s, mu_k_domain, solve_sliding,
    solve_sliding_xdot,
};
pub use onset::{slip_onset, slip_onset_near, slip_rate};
pub use problem::{LIVELOCK_FRACTION, RESOLVE_FROM_FLOOR, SWITCH_GUARD_COUNT, TURN_DEG};
pub use rattleback::{
    ROLLING_RATTLEBACK_STATE, SLIDING_RATTLEBACK_STATE, SlidingRattleback,
    rattleback_spin_and_residual, rolling_to_sliding_state_rattleback, simulate_coulomb_rattleback,
    simulate_coulomb_rattleback_rows, sliding_to_rolling_state_rattleback,
};
pub use rolling::{ROLLING_QUATERNION_STATE, SLIDING_QUATERNION_STATE, check_quaternion_models};
pub use run::{
    rolling_to_sliding_state, rolling_to_sliding_state_quaternion, simulate_coulomb,
    simulate_coulomb_quaternion, simulate_coulomb_quaternion_rows, simulate_coulomb_rows,
};

use crate::ode::Stats;
use crate::simulate::{End, Event};

/// Length of the integrated state: q1..q5, u1..u5, W_drive, W_friction.
pub const CARRIER: usize = 12;

/// Length of the integrated state in quaternion coordinates: q1, q2,
/// e0..e3, u1, u2, w1, w2, w3, W_drive, W_friction.
pub const CARRIER_QUATERNION: usize = 13;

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
        /// A slide from rest begun at a stop of the slip whose speed was
        /// already at the integration's error level (at least half of it:
        /// a `Settle`): its `Resolve` waits for twice that level, a
        /// hysteresis against restarting at the same level it stopped at
        /// (see the module documentation). False for every other slide.
        from_floor: bool,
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

/// One output row of a Coulomb run: `N` = 10 in the paper's angles, 11
/// in quaternion coordinates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CoulombRow<const N: usize = 10> {
    /// Time, s.
    pub t: f64,
    /// The sliding model's state: q1..q5, u1..u5 (q1, q2, e0..e3, u1, u2,
    /// w1, w2, w3 in quaternion coordinates); while rolling, u1 and u2
    /// from the constraint.
    pub x: [f64; N],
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

impl<const N: usize> CoulombRow<N> {
    /// The names of [`CoulombRow::outputs`], in order (the columns after
    /// the state in `kanegen simulate --contact coulomb`'s CSV and in
    /// Python's run).
    pub const OUTPUT_NAMES: [&'static str; 7] = [
        "sliding",
        "slip_speed",
        "fn",
        "ff",
        "energy",
        "work_drive",
        "work_friction",
    ];

    /// The row's values after the state: sliding (1 or 0), slip speed,
    /// normal and friction forces, energy, the drive's and friction's work.
    pub fn outputs(&self) -> [f64; 7] {
        [
            if self.sliding { 1.0 } else { 0.0 },
            self.slip_speed,
            self.fn_,
            self.ff,
            self.energy,
            self.work_drive,
            self.work_friction,
        ]
    }
}

/// The result of a Coulomb run: `N` = 10 and `C` = [`CARRIER`] in the
/// paper's angles, 11 and [`CARRIER_QUATERNION`] in quaternion
/// coordinates.
#[derive(Clone, Debug)]
pub struct CoulombTrajectory<const N: usize = 10, const C: usize = { CARRIER }> {
    /// Rows.
    pub rows: Vec<CoulombRow<N>>,
    /// Events in time order (band, slide, stick, fall, loss of contact).
    pub events: Vec<Event>,
    /// How it ended.
    pub end: End,
    /// Final time.
    pub t_end: f64,
    /// Final integrated state (q1..q5, u1..u5, W_drive, W_friction; in
    /// quaternion coordinates q1, q2, e0..e3, u1, u2, w1, w2, w3, W_drive,
    /// W_friction).
    pub x_end: [f64; C],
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

impl<const N: usize, const C: usize> CoulombTrajectory<N, C> {
    /// The work of the motor torque and its drag over the run, erg.
    pub fn work_drive(&self) -> f64 {
        self.x_end[C - 2]
    }
    /// The work sliding friction dissipated over the run, erg (≥ 0).
    pub fn work_friction(&self) -> f64 {
        self.x_end[C - 1]
    }
}

#[cfg(test)]
mod tests {
    use nalgebra::Vector3;

    /// The vector algebra here is nalgebra's `Vector3` in place of the
    /// hand-written `dot`, `norm` and `cross` that stood beside it: the
    /// same products summed in the same order (nalgebra special-cases
    /// three components as `a0 b0 + a1 b1 + a2 b2`; its norm is the square
    /// root of `0 + dot(a, a)`), so every result is bit-identical, which
    /// this checks over values of every magnitude and sign.
    #[test]
    fn nalgebra_vector3_is_the_hand_formulas_to_the_bit() {
        let dot = |a: &[f64; 3], b: &[f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
        let cross = |a: &[f64; 3], b: &[f64; 3]| {
            [
                a[1] * b[2] - a[2] * b[1],
                a[2] * b[0] - a[0] * b[2],
                a[0] * b[1] - a[1] * b[0],
            ]
        };
        // a deterministic spread: xorshift bits mapped to mixed magnitudes
        let mut state = 0x9e37_79b9_7f4a_7c15_u64;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            let m = (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
            let e = i32::try_from(state % 61).unwrap() - 30;
            m * 2f64.powi(e)
        };
        let mut cases: Vec<([f64; 3], [f64; 3])> = (0..100_000)
            .map(|_| ([next(), next(), next()], [next(), next(), next()]))
            .collect();
        cases.push(([0.0, -0.0, 0.0], [-0.0, 0.0, -0.0]));
        cases.push(([1e-310, -3e-320, 0.0], [1e300, 1e-300, -1.0]));
        for (a, b) in cases {
            let (va, vb) = (Vector3::from(a), Vector3::from(b));
            assert_eq!(va.dot(&vb).to_bits(), dot(&a, &b).to_bits(), "{a:?}·{b:?}");
            assert_eq!(va.norm().to_bits(), dot(&a, &a).sqrt().to_bits(), "|{a:?}|");
            let (c, c0): ([f64; 3], _) = (va.cross(&vb).into(), cross(&a, &b));
            assert_eq!(c.map(f64::to_bits), c0.map(f64::to_bits), "{a:?}×{b:?}");
        }
    }
}
