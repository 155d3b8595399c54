//! The Coulomb top as a [`Problem`] of the driver ([`CoulombProblem`]):
//! the carrier state, the right-hand side of either contact, the events
//! of each mode and the transitions between rolling and sliding.

use std::cell::{Cell, RefCell};

use kanegen_codegen::sliding::outputs as out;
use nalgebra::Vector3;

use super::law::{FRICTION_HYSTERESIS, Friction, solve_sliding_xdot};
use super::onset::{slip_onset, slip_onset_near};
use super::rolling::RollingTop;
use super::{Contact, Mode};
use crate::contact::ContactForce;
use crate::driver::{EventDef, Problem, Transition};
use crate::events::Direction;
use crate::simulate::{SimConfig, band_edges, starts_inside};
use crate::system::System;

/// A sliding segment ends (and the next starts from the current slip
/// direction) where v_P has turned this far from the segment's reference
/// direction, degrees.
pub const TURN_DEG: f64 = 30.0;

/// The level a slide from rest begun at a stop at the slip floor (see
/// [`Contact::Sliding`]'s `from_floor`) is resolved at, in units of the
/// floor: a hysteresis, so that it does not restart at the level it
/// stopped at.
pub const RESOLVE_FROM_FLOOR: f64 = 2.0;

/// The events of a Coulomb run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Ev {
    /// The tilt passed the fall limit.
    Fell,
    /// The normal force fell below zero.
    LostContact,
    /// Rolling needs more friction than μs Fn: sliding starts.
    Slip,
    /// The slip speed reached zero.
    Stick,
    /// v_P turned [`TURN_DEG`] from the segment's direction.
    Turn,
    /// A slip from rest passed the integration's error level.
    Resolve,
    /// A slip died away to the integration's error level.
    Settle,
    /// The inner edge of the torque band.
    BandR3,
    /// The outer edge of the torque band.
    BandR4,
}

/// What the sliding model gives at a state for a friction direction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Slide<const NS: usize> {
    /// ẋ of the sliding model: the coordinates' rates, then u̇1..u̇5.
    xd: [f64; NS],
    /// Normal force.
    pub(super) fn_: f64,
    /// Friction per unit normal force.
    pub(super) k: Vector3<f64>,
    /// v_P.
    pub(super) vp: Vector3<f64>,
    /// ω·d3.
    spin: f64,
}

/// A cached sliding evaluation: state, slip reference, from rest, result.
type SlideKey<const NS: usize, const NC: usize> = ([f64; NC], [f64; 3], bool, Slide<NS>);

/// A transition that could not be made: time, the sliding model's state
/// (coordinates, u1..u5), cause.
type Fault<const NS: usize> = (f64, [f64; NS], String);

/// The Coulomb top as a [`Problem`] of the driver, in either orientation:
/// the rolling model has `NR` states (8 in the paper's angles, 9 in
/// quaternion coordinates), the sliding model `NS = NR + 2` (10, 11), the
/// carrier `NC = NS + 2` (12, 13): the sliding model's state, then
/// W_drive, W_friction. The coordinates are the first `NS − 5` numbers of
/// each; u1, u2 follow them in the sliding model's state and the carrier,
/// the three independent speeds come last.
pub(super) struct CoulombProblem<
    'a,
    const NR: usize,
    const NS: usize,
    const NC: usize,
    R: RollingTop<NR>,
    S: System<NS> + ?Sized,
> {
    /// The rolling model.
    pub(super) rolling: R,
    /// The sliding model.
    pub(super) sliding: &'a S,
    /// The run's settings.
    pub(super) cfg: &'a SimConfig,
    /// The friction coefficients.
    pub(super) friction: Friction,
    /// The parameters as the sliding model takes them
    /// ([`RollingTop::sliding_params`]).
    pub(super) p: Vec<f64>,
    /// cos of the fall limit.
    pub(super) cos_fall: f64,
    /// The torque of the band in the current segment.
    pub(super) band_torque: Cell<f64>,
    /// The last rolling contact force (state, force).
    pub(super) roll_cache: Cell<Option<([f64; NC], Option<ContactForce>)>>,
    /// The last sliding evaluation.
    pub(super) slide_cache: Cell<Option<SlideKey<NS, NC>>>,
    /// Why a transition could not be made, and where: (t, the sliding
    /// model's state, cause).
    pub(super) fault: RefCell<Option<Fault<NS>>>,
    /// (time, sliding) at the start and at every contact switch.
    pub(super) switches: RefCell<Vec<(f64, bool)>>,
    /// The largest slip speed at a re-stick.
    pub(super) stick_residual: Cell<f64>,
    /// Onset searches made.
    pub(super) onset_searches: Cell<usize>,
    /// The run's duration, s (the livelock guard's scale, [`switch_fault`]).
    pub(super) duration: f64,
    /// The level a slide from rest begun at the slip floor is resolved at,
    /// in units of the floor: [`RESOLVE_FROM_FLOOR`] (1 in a test: the
    /// livelock that level prevents, and the guard that catches it).
    pub(super) resolve_from_floor: f64,
}

/// Switches of the contact (starts and stops of sliding, a stop that
/// slides on included) counted by the guards of [`switch_fault`].
pub const SWITCH_GUARD_COUNT: usize = 50;

/// The fraction of the run's duration within which
/// [`SWITCH_GUARD_COUNT`] switches are a livelock ([`switch_fault`]).
pub const LIVELOCK_FRACTION: f64 = 1e-6;

/// Why a run whose switch log (time, sliding) is `s` must stop, if it
/// must: more than [`SWITCH_GUARD_COUNT`] switches within 1e-9 s (a
/// chatter the model cannot resolve), or within [`LIVELOCK_FRACTION`] of
/// the run's `duration` (a livelock: at that pace the run would need more
/// than 5e7 switches to reach its end, each one costing an onset search,
/// so it would not finish; the stick-slip cycle at μk = μs of
/// docs/tops.md made one switch every 5e-10 to 2e-11 s, too slow for the
/// chatter guard, and ran for minutes).
pub(super) fn switch_fault(s: &[(f64, bool)], duration: f64) -> Option<String> {
    let n = s.len();
    if n <= SWITCH_GUARD_COUNT {
        return None;
    }
    let (t0, t) = (s[n - 1 - SWITCH_GUARD_COUNT].0, s[n - 1].0);
    let span = t - t0;
    if span < 1e-9 {
        Some(format!(
            "the contact switches between rolling and sliding more than {SWITCH_GUARD_COUNT} times within 1e-9 s at t = {t}"
        ))
    } else if span < LIVELOCK_FRACTION * duration {
        Some(format!(
            "the contact switched {SWITCH_GUARD_COUNT} times in {span:.3e} s up to t = {t}, less than {LIVELOCK_FRACTION:e} of the run's {duration} s: no progress (a stick-slip livelock; at this pace the run would need more than {:e} switches)",
            SWITCH_GUARD_COUNT as f64 / LIVELOCK_FRACTION
        ))
    } else {
        None
    }
}

/// The rolling model's state of the carrier (or of the sliding model's
/// state): the coordinates and the three independent speeds (q1..q5,
/// u3..u5 in the paper's angles).
pub(super) fn rolling_of<const N: usize, const NR: usize>(x: &[f64; N]) -> [f64; NR] {
    let nq = NR - 3;
    std::array::from_fn(|i| if i < nq { x[i] } else { x[i + 2] })
}

/// The sliding model's state of the carrier: the coordinates and u1..u5.
pub(super) fn sliding_of<const NC: usize, const NS: usize>(x: &[f64; NC]) -> [f64; NS] {
    std::array::from_fn(|i| x[i])
}

/// The radius r = √(q1² + q2²) of a state.
pub(super) fn radius(x: &[f64]) -> f64 {
    x[0].hypot(x[1])
}

impl<const NR: usize, const NS: usize, const NC: usize, R: RollingTop<NR>, S: System<NS> + ?Sized>
    CoulombProblem<'_, NR, NS, NC, R, S>
{
    /// The number of coordinates (5 in the paper's angles, 6 in quaternion
    /// coordinates); `NR = NQ + 3`, `NS = NQ + 5`, `NC = NQ + 7` (checked
    /// when the run is made).
    pub(super) const NQ: usize = NS - 5;

    /// The torque about the symmetry axis: the band's, less the drag on
    /// the last speed (u5 in the paper's angles as in eq. (48); w3 = ω·d3
    /// in quaternion coordinates).
    fn tau(&self, x: &[f64; NC]) -> f64 {
        let nu = self.cfg.powered.map_or(0.0, |w| w.nu);
        self.band_torque.get() - nu * self.cfg.params.i3 * x[NS - 1]
    }

    /// The carrier with u1, u2 from the rolling constraint.
    pub(super) fn with_rolling_speeds(&self, x: &[f64; NC]) -> [f64; NC] {
        let d = self
            .rolling
            .dependent_speeds(&rolling_of(x), &self.cfg.params);
        let mut y = *x;
        y[Self::NQ] = d[0];
        y[Self::NQ + 1] = d[1];
        y
    }

    /// The rolling contact force at `x` (cached), or `None` where the
    /// rolling model cannot be evaluated.
    pub(super) fn rolling_contact(&self, x: &[f64; NC]) -> Option<ContactForce> {
        if let Some((cx, c)) = self.roll_cache.get()
            && cx == *x
        {
            return c;
        }
        let xr: [f64; NR] = rolling_of(x);
        let p = &self.cfg.params;
        let xd = self.rolling.xdot(&xr, p, self.tau(x));
        let nq = Self::NQ;
        let c = (xd.iter().all(|v| v.is_finite()) && self.rolling.surface_in_range(xr[0], xr[1]))
            .then(|| {
                self.rolling
                    .contact_force(&xr, p, [xd[nq], xd[nq + 1], xd[nq + 2]])
            });
        self.roll_cache.set(Some((*x, c)));
        c
    }

    /// The sliding model at `x` with the friction direction continued
    /// through v_P = 0 along `slip_dir`.
    pub(super) fn slide(&self, x: &[f64; NC], slip_dir: [f64; 3], from_rest: bool) -> Slide<NS> {
        if let Some((cx, d, fr, s)) = self.slide_cache.get()
            && cx == *x
            && d == slip_dir
            && fr == from_rest
        {
            return s;
        }
        let x10: [f64; NS] = sliding_of(x);
        let mut vp = [0.0; 3];
        self.sliding
            .output(out::SLIP_VELOCITY, &x10, &self.p, &[0.0; 4], &mut vp);
        let vp = Vector3::from(vp);
        let speed = vp.norm();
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
            let sg = if vp.dot(&Vector3::from(slip_dir)) < 0.0 {
                -1.0
            } else {
                1.0
            };
            vp.map(|v| -mu * v / (speed * sg)).into()
        } else {
            slip_dir.map(|v| -mu * v)
        };
        let (xd, fn_, spin) = solve_sliding_xdot(self.sliding, &x10, &self.p, self.tau(x), k);
        let s = Slide {
            xd,
            fn_,
            k: Vector3::from(k),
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
    fn slip_floor(&self, x: &[f64; NC]) -> f64 {
        let r1 = self.rolling.lever(&self.cfg.params);
        let scale = speed_scale(x, Self::NQ, r1);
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
    pub(super) fn stopped(&self, x: &[f64; NC], slip_dir: [f64; 3], from_rest: bool) -> bool {
        from_rest || self.slide(x, slip_dir, from_rest).vp.norm() <= self.slip_floor(x)
    }

    /// μs with its hysteresis, as the switches use it.
    fn mu_s_limit(&self) -> f64 {
        self.friction.mu_s * (1.0 + FRICTION_HYSTERESIS)
    }

    /// ω·d3 at `x`.
    fn spin(&self, x: &[f64; NC]) -> f64 {
        let mut spin = [0.0];
        self.sliding
            .output(out::SPIN, &sliding_of(x), &self.p, &[0.0; 4], &mut spin);
        spin[0]
    }

    /// The contact after a stop of the slip (or at the start with v_P = 0):
    /// rolling if its demand is strictly within μs Fn, otherwise sliding
    /// in the onset direction. Err: no consistent slip direction.
    fn contact_at_rest(&self, x: &[f64; NC]) -> Result<Contact, String> {
        let xr = self.with_rolling_speeds(x);
        match self.rolling_contact(&xr) {
            // the rolling model cannot be evaluated (the bowl's centre, where
            // the surface is not differentiable; a state outside its range):
            // its own cause, not a missing slip direction
            None => Err(self.rolling.diagnose(&rolling_of(&xr), &self.cfg.params)),
            Some(c) if c.friction < self.mu_s_limit() * c.normal => Ok(Contact::Rolling),
            Some(_) => self.onset(x),
        }
    }

    /// Sliding from rest in the onset direction ([`slip_onset`]); Err: none
    /// is consistent.
    fn onset(&self, x: &[f64; NC]) -> Result<Contact, String> {
        let x10: [f64; NS] = sliding_of(&self.with_rolling_speeds(x));
        self.onset_searches.set(self.onset_searches.get() + 1);
        match slip_onset(self.sliding, &x10, &self.p, self.tau(x), self.friction.mu_k) {
            Some((slip_dir, _)) => Ok(Contact::Sliding {
                slip_dir,
                from_rest: true,
                from_floor: false,
            }),
            None => Err(format!(
                "no slip direction is consistent with kinetic friction at q = ({})",
                x[..Self::NQ]
                    .iter()
                    .map(|v| format!("{v:.6}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            )),
        }
    }

    /// Logs a switch at `t`; the error when the contact chatters or
    /// livelocks ([`switch_fault`]).
    fn record_switch(&self, t: f64, sliding: bool) -> Option<String> {
        let mut s = self.switches.borrow_mut();
        s.push((t, sliding));
        switch_fault(&s, self.duration)
    }
}

impl<const NR: usize, const NS: usize, const NC: usize, R: RollingTop<NR>, S: System<NS> + ?Sized>
    Problem<NC> for CoulombProblem<'_, NR, NS, NC, R, S>
{
    type Mode = Mode;
    type Event = Ev;

    fn initial_mode(&self, t: f64, x: &[f64; NC]) -> Mode {
        let mut vp = [0.0; 3];
        self.sliding.output(
            out::SLIP_VELOCITY,
            &sliding_of(x),
            &self.p,
            &[0.0; 4],
            &mut vp,
        );
        let speed = Vector3::from(vp).norm();
        let scale = speed_scale(x, Self::NQ, self.rolling.lever(&self.cfg.params));
        let slipping = (speed > 1e-12 * scale).then(|| Contact::Sliding {
            slip_dir: vp.map(|v| v / speed),
            from_rest: false,
            from_floor: false,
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
            starts_inside(self.cfg.powered, radius(x), rate)
        };
        self.begin_segment(Mode {
            inside,
            contact: Contact::Rolling,
        });
        let contact = slipping.unwrap_or_else(|| {
            self.contact_at_rest(x).unwrap_or_else(|e| {
                *self.fault.borrow_mut() = Some((t, sliding_of(x), e));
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

    fn rhs(&self, mode: Mode, _t: f64, x: &[f64; NC]) -> Result<[f64; NC], String> {
        // a start whose contact could not be decided runs no further
        if let Some((_, _, cause)) = self.fault.borrow().as_ref() {
            return Err(cause.clone());
        }
        let tau = self.tau(x);
        let nq = Self::NQ;
        let mut d = [0.0; NC];
        match mode.contact {
            Contact::Rolling => {
                let xd = self.rolling.xdot(&rolling_of(x), &self.cfg.params, tau);
                d[..nq].copy_from_slice(&xd[..nq]);
                d[nq + 2..NS].copy_from_slice(&xd[nq..]);
                d[NS] = tau * self.spin(x);
            }
            Contact::Sliding {
                slip_dir,
                from_rest,
                ..
            } => {
                let s = self.slide(x, slip_dir, from_rest);
                d[..NS].copy_from_slice(&s.xd);
                d[NS] = tau * s.spin;
                d[NS + 1] = -s.fn_ * s.k.dot(&s.vp);
            }
        }
        if d.iter().all(|v| v.is_finite()) {
            Ok(d)
        } else {
            Err(self.rolling.diagnose(&rolling_of(x), &self.cfg.params))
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

    fn event_value(&self, mode: Mode, id: Ev, _t: f64, x: &[f64; NC]) -> f64 {
        match (id, mode.contact) {
            (Ev::Fell, _) => self.cos_fall - self.rolling.cos_tilt(&rolling_of(x)),
            (Ev::LostContact, Contact::Rolling) => {
                self.rolling_contact(x).map_or(f64::NAN, |c| c.normal)
            }
            (
                Ev::LostContact,
                Contact::Sliding {
                    slip_dir,
                    from_rest,
                    ..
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
                    ..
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
                self.slide(x, slip_dir, from_rest)
                    .vp
                    .dot(&Vector3::from(slip_dir))
                    + margin
            }
            (
                Ev::Turn,
                Contact::Sliding {
                    slip_dir,
                    from_rest,
                    ..
                },
            ) => {
                let vp = self.slide(x, slip_dir, from_rest).vp;
                let speed = vp.norm();
                // where v_P is at the error level its direction is noise:
                // no turn is seen there
                if speed > self.slip_floor(x) {
                    vp.dot(&Vector3::from(slip_dir)).abs() / speed - TURN_DEG.to_radians().cos()
                } else {
                    1.0 - TURN_DEG.to_radians().cos()
                }
            }
            (
                Ev::Resolve,
                Contact::Sliding {
                    slip_dir,
                    from_rest,
                    from_floor,
                },
            ) => {
                let level = if from_floor {
                    self.resolve_from_floor * self.slip_floor(x)
                } else {
                    self.slip_floor(x)
                };
                self.slide(x, slip_dir, from_rest).vp.norm() - level
            }
            (
                Ev::Settle,
                Contact::Sliding {
                    slip_dir,
                    from_rest,
                    ..
                },
            ) => self.slide(x, slip_dir, from_rest).vp.norm() - self.slip_floor(x),
            (Ev::Stick | Ev::Turn | Ev::Resolve | Ev::Settle, Contact::Rolling) => f64::NAN,
            (Ev::BandR3, _) => radius(x) - band_edges(self.cfg.powered, mode.inside).0,
            (Ev::BandR4, _) => radius(x) - band_edges(self.cfg.powered, mode.inside).2,
        }
    }

    fn transition(&self, mode: Mode, id: Ev, t: f64, x: &[f64; NC]) -> Transition<Mode> {
        // a stop of the slip (not v_P passing beside zero; see `stopped`)
        let stop = match (id, mode.contact) {
            (Ev::Settle, _) => true,
            (
                Ev::Stick,
                Contact::Sliding {
                    slip_dir,
                    from_rest,
                    ..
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
                    ..
                },
            ) if !self.stopped(x, slip_dir, from_rest) => {
                let vp = self.slide(x, slip_dir, from_rest).vp;
                let speed = vp.norm();
                Ok(Contact::Sliding {
                    slip_dir: vp.map(|v| v / speed).into(),
                    from_rest: false,
                    from_floor: false,
                })
            }
            (
                Ev::Stick | Ev::Settle,
                Contact::Sliding {
                    slip_dir,
                    from_rest,
                    ..
                },
            ) => {
                let speed = self.slide(x, slip_dir, from_rest).vp.norm();
                self.stick_residual
                    .set(self.stick_residual.get().max(speed));
                // a slip that stopped at the error level and slides on from
                // rest starts there: its `Resolve` waits for twice the level
                let from_floor = speed >= 0.5 * self.slip_floor(x);
                self.contact_at_rest(x).map(|c| match c {
                    Contact::Sliding {
                        slip_dir,
                        from_rest: true,
                        ..
                    } => Contact::Sliding {
                        slip_dir,
                        from_rest: true,
                        from_floor,
                    },
                    c => c,
                })
            }
            (
                Ev::Turn | Ev::Resolve,
                Contact::Sliding {
                    slip_dir,
                    from_rest,
                    ..
                },
            ) => {
                let vp = self.slide(x, slip_dir, from_rest).vp;
                let speed = vp.norm();
                Ok(Contact::Sliding {
                    slip_dir: vp.map(|v| v / speed).into(),
                    from_rest: false,
                    from_floor: false,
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
                if (was != now || stop)
                    && let Some(e) = self.record_switch(t, now)
                {
                    *self.fault.borrow_mut() = Some((t, sliding_of(x), e));
                    return Transition::Stop;
                }
                Transition::Switch(Mode {
                    inside: mode.inside,
                    contact,
                })
            }
            Err(e) => {
                *self.fault.borrow_mut() = Some((t, sliding_of(x), e));
                Transition::Stop
            }
        }
    }

    fn remap(&self, from: Mode, to: Mode, _t: f64, x: &mut [f64; NC]) {
        if from.contact == Contact::Rolling && to.contact != Contact::Rolling {
            *x = self.with_rolling_speeds(x);
        }
    }
}

/// The scale of the speeds in `x` (the coordinates first, `nq` of them):
/// |u1| + |u2| + r1 (|u3| + |u4| + |u5|), the speeds' share of v_P.
fn speed_scale(x: &[f64], nq: usize, r1: f64) -> f64 {
    x[nq].abs() + x[nq + 1].abs() + r1 * (x[nq + 2].abs() + x[nq + 3].abs() + x[nq + 4].abs())
}

#[cfg(test)]
mod tests {
    use super::{LIVELOCK_FRACTION, SWITCH_GUARD_COUNT, switch_fault};

    /// A log of `n` switches `dt` apart from `t0`, alternating.
    fn log(t0: f64, dt: f64, n: usize) -> Vec<(f64, bool)> {
        (0..n).map(|i| (t0 + i as f64 * dt, i % 2 == 0)).collect()
    }

    #[test]
    fn the_switch_guards_catch_chatter_and_livelock_and_nothing_else() {
        let n = SWITCH_GUARD_COUNT + 1;
        // too few switches: never a fault, however close
        assert_eq!(switch_fault(&log(0.3, 1e-15, n - 1), 0.35), None);
        // chatter: 50 switches within 1e-9 s
        let e = switch_fault(&log(0.3, 1e-12, n), 0.35).unwrap();
        assert!(e.contains("within 1e-9 s"), "{e}");
        // livelock: 50 switches within a millionth of the run (the cycle
        // of docs/tops.md, one switch every 5e-10 s), too slow for the
        // chatter guard
        let e = switch_fault(&log(0.3017, 5e-10, n), 0.35).unwrap();
        assert!(e.contains("no progress") && e.contains("livelock"), "{e}");
        assert!(!e.contains('\n'));
        // the same pace in a run a thousandth as long is progress
        assert_eq!(switch_fault(&log(0.0, 5e-10, n), 0.35e-3), None);
        // just outside the livelock's window: not a fault
        let dt = 1.01 * LIVELOCK_FRACTION * 0.35 / SWITCH_GUARD_COUNT as f64;
        assert_eq!(switch_fault(&log(0.1, dt, n), 0.35), None);
        let dt = 0.99 * LIVELOCK_FRACTION * 0.35 / SWITCH_GUARD_COUNT as f64;
        assert!(switch_fault(&log(0.1, dt, n), 0.35).is_some());
        // only the last 50 count: a burst long past is not a fault now
        let mut s = log(0.0, 1e-12, n);
        s.push((0.2, true));
        assert_eq!(switch_fault(&s, 0.35), None);
    }
}
