//! A Coulomb run: [`simulate_coulomb`] drives the [`CoulombProblem`]
//! through its segments into rows and events, [`simulate_coulomb_rows`]
//! collects the rows, [`rolling_to_sliding_state`] gives the 10-number
//! state of a rolling one.

use std::cell::{Cell, RefCell};

use kanegen_codegen::sliding::outputs as out;

use super::law::Friction;
use super::problem::{CoulombProblem, Ev, RESOLVE_FROM_FLOOR, radius, rolling_of, sliding_of};
use super::rolling::{Angles, Quaternion, RollingTop, check_quaternion_models};
use super::{CARRIER, CARRIER_QUATERNION, Contact, CoulombRow, CoulombTrajectory};
use crate::driver::{DriveEnd, DriveError, Emit, drive};
use crate::models::TopModel;
use crate::ode::IntegrateError;
use crate::simulate::{End, Event, EventKind, ModelKind, SimConfig, SimError, check_run};
use crate::system::System;

/// Runs the top with Coulomb friction from `x0` (q1..q5, u1..u5: with
/// u1, u2 consistent with rolling, or not, in which case it starts
/// sliding) over `[0, duration]`. `cfg.model` must be the full model;
/// `cfg.mu_s` is ignored in favour of `friction`. The paper's angles;
/// [`simulate_coulomb_quaternion`] is the same run in quaternion
/// coordinates.
pub fn simulate_coulomb<M: TopModel + ?Sized, S: System<10> + ?Sized>(
    rolling: &M,
    sliding: &S,
    x0: [f64; 10],
    duration: f64,
    cfg: &SimConfig,
    friction: Friction,
    sink: &mut dyn FnMut(CoulombRow),
) -> Result<CoulombTrajectory, SimError> {
    run::<8, 10, CARRIER, _, _>(
        Angles(rolling),
        sliding,
        x0,
        duration,
        cfg,
        friction,
        RESOLVE_FROM_FLOOR,
        sink,
    )
}

/// [`simulate_coulomb`] in quaternion coordinates: `rolling` the rolling
/// top (`kanegen_codegen::top::model_on_with(_, Orientation::Quaternion)`,
/// 9 states q1, q2, e0..e3, w1, w2, w3), `sliding` the sliding top
/// (`kanegen_codegen::sliding::model_on_with(_, Orientation::Quaternion)`,
/// 11 states q1, q2, e0..e3, u1, u2, w1, w2, w3), both checked to have
/// that shape ([`check_quaternion_models`]); `x0` in the sliding top's
/// state (e nonzero; its norm is carried, not used: the direction cosines
/// are those of e/|e|). The same switches, events and rows as in the
/// paper's angles, with no singular orientation; the drag of a powered
/// run acts on w3 = ω·d3 (in the paper's angles, on u5 as eq. (48) has it).
/// The state is handed between the two models as in the paper's angles:
/// e and w are the same numbers in both, u1, u2 come from the rolling
/// constraint at a switch to sliding and are dropped at a switch back, so
/// e's norm is never touched and its drift (`e·e − 1`) is the
/// integration's across any number of switches.
pub fn simulate_coulomb_quaternion<R: System<9> + ?Sized, S: System<11> + ?Sized>(
    rolling: &R,
    sliding: &S,
    x0: [f64; 11],
    duration: f64,
    cfg: &SimConfig,
    friction: Friction,
    sink: &mut dyn FnMut(CoulombRow<11>),
) -> Result<CoulombTrajectory<11, CARRIER_QUATERNION>, SimError> {
    check_quaternion_models(rolling, sliding)?;
    if x0[2..6].iter().all(|v| *v == 0.0) {
        return Err(SimError::Invalid(
            "the Euler parameters e0..e3 of the initial state are all zero (no orientation)".into(),
        ));
    }
    run::<9, 11, CARRIER_QUATERNION, _, _>(
        Quaternion(rolling),
        sliding,
        x0,
        duration,
        cfg,
        friction,
        RESOLVE_FROM_FLOOR,
        sink,
    )
}

/// The Coulomb run in either orientation (see [`CoulombProblem`] for the
/// state sizes), a slide from rest begun at the slip floor resolved at
/// `resolve_from_floor` times the floor ([`RESOLVE_FROM_FLOOR`]).
#[allow(clippy::too_many_arguments)]
pub(super) fn run<
    const NR: usize,
    const NS: usize,
    const NC: usize,
    R: RollingTop<NR>,
    S: System<NS> + ?Sized,
>(
    rolling: R,
    sliding: &S,
    x0: [f64; NS],
    duration: f64,
    cfg: &SimConfig,
    friction: Friction,
    resolve_from_floor: f64,
    sink: &mut dyn FnMut(CoulombRow<NS>),
) -> Result<CoulombTrajectory<NS, NC>, SimError> {
    const { assert!(NR + 2 == NS && NS + 2 == NC && NS >= 10) };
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
    let unit = rolling.speed_unit();
    let problem = CoulombProblem {
        p: rolling.sliding_params(&cfg.params),
        rolling,
        sliding,
        cfg,
        friction,
        cos_fall: crate::simulate::cos_fall_limit(cfg.fall_limit_deg),
        band_torque: Cell::new(0.0),
        roll_cache: Cell::new(None),
        slide_cache: Cell::new(None),
        fault: RefCell::new(None),
        switches: RefCell::new(Vec::new()),
        stick_residual: Cell::new(0.0),
        onset_searches: Cell::new(0),
        duration,
        resolve_from_floor,
    };
    let mut xc = [0.0; NC];
    xc[..NS].copy_from_slice(&x0);
    let energy_of = |x: &[f64; NS]| {
        let mut e = [0.0];
        sliding.output(out::ENERGY, x, &problem.p, &[0.0; 4], &mut e);
        e[0]
    };
    let energy0 = energy_of(&x0);
    let dcfg = cfg.drive_config();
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
                    ..
                } => {
                    let s = problem.slide(x, slip_dir, from_rest);
                    (*x, true, s.vp.norm(), s.fn_, s.fn_ * s.k.norm())
                }
            };
            let x10: [f64; NS] = sliding_of(&xr);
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
                work_drive: x[NS],
                work_friction: x[NS + 1],
            });
        }
        Emit::Event { id, t, x } => {
            let (kind, detail) = match id {
                Ev::Fell => (
                    EventKind::Fell,
                    format!(
                        "tilt {:.2} deg > {:.2} deg",
                        problem.rolling.tilt(&rolling_of(x)).to_degrees(),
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
                            ..
                        } => (slip_dir, from_rest),
                        Contact::Rolling => return,
                    };
                    // v_P passing beside zero: the slide goes on (a turn)
                    if id == Ev::Stick && !problem.stopped(x, slip_dir, from_rest) {
                        return;
                    }
                    let speed = problem.slide(x, slip_dir, from_rest).vp.norm();
                    let c = problem.rolling_contact(&problem.with_rolling_speeds(x));
                    let r = c.map_or(f64::NAN, |c| c.ratio());
                    // the speed left, as the event's row shows it
                    let how = if id == Ev::Settle {
                        format!(
                            "slip speed {speed:.3e} {unit}, down to the integration's error level"
                        )
                    } else {
                        format!("slip speed {speed:.3e} {unit} (stopped)")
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
                    format!("r = {:.6} cm", radius(x)),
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

/// [`simulate_coulomb_quaternion`] collecting the rows.
pub fn simulate_coulomb_quaternion_rows<R: System<9> + ?Sized, S: System<11> + ?Sized>(
    rolling: &R,
    sliding: &S,
    x0: [f64; 11],
    duration: f64,
    cfg: &SimConfig,
    friction: Friction,
) -> Result<CoulombTrajectory<11, CARRIER_QUATERNION>, SimError> {
    let mut rows = Vec::new();
    let mut tr =
        simulate_coulomb_quaternion(rolling, sliding, x0, duration, cfg, friction, &mut |r| {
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

/// [`rolling_to_sliding_state`] in quaternion coordinates: the 11-number
/// state (q1, q2, e0..e3, u1, u2, w1, w2, w3) of the rolling top's
/// 9-number state `x9` (q1, q2, e0..e3, w1, w2, w3), u1, u2 from the
/// rolling constraint of `model` (the rolling top in quaternion
/// coordinates).
pub fn rolling_to_sliding_state_quaternion<R: System<9> + ?Sized>(
    model: &R,
    x9: &[f64; 9],
    p: &crate::models::TopParams,
) -> [f64; 11] {
    let d = Quaternion(model).dependent_speeds(x9, p);
    [
        x9[0], x9[1], x9[2], x9[3], x9[4], x9[5], d[0], d[1], x9[6], x9[7], x9[8],
    ]
}

#[cfg(test)]
mod tests {
    use kanegen_codegen::top::Orientation;

    use super::{Quaternion, run};
    use crate::TapeSystem;
    use crate::coulomb::{CARRIER_QUATERNION, Friction, RESOLVE_FROM_FLOOR};
    use crate::ode::IntegrateError;
    use crate::simulate::{End, SimConfig, SimError};

    /// The stick-slip livelock of docs/tops.md ("The chatter at μk = μs"):
    /// Table 2's Case 1 on the flat surface, μs = μk = 0.15, quaternion
    /// coordinates, at the default tolerances. Without the hysteresis
    /// (`resolve_from_floor` = 1) a slip that stops at the slip floor
    /// starts again from rest at the same level and the run cycles
    /// Resolve/Settle near t = 0.30170 s; the livelock guard ends it with
    /// its error (instead of the run creeping on for minutes, or hours).
    /// With the hysteresis ([`RESOLVE_FROM_FLOOR`]) the same run finishes.
    #[test]
    fn the_livelock_without_the_hysteresis_is_an_error_not_a_hang() {
        let roll = TapeSystem::<9>::new(
            &kanegen_codegen::top::model_on_with("flat", Orientation::Quaternion).unwrap(),
        )
        .unwrap();
        let slide = TapeSystem::<11>::new(
            &kanegen_codegen::sliding::model_on_with("flat", Orientation::Quaternion).unwrap(),
        )
        .unwrap();
        let cfg = SimConfig::default();
        let x8 = crate::cases::case(1).unwrap().x0;
        let x9 = crate::orientation::rolling_to_quaternion(&x8);
        let x0 = super::rolling_to_sliding_state_quaternion(&roll, &x9, &cfg.params);
        let fr = Friction {
            mu_s: 0.15,
            mu_k: 0.15,
        };
        let go = |level: f64| {
            run::<9, 11, CARRIER_QUATERNION, _, _>(
                Quaternion(&roll),
                &slide,
                x0,
                0.35,
                &cfg,
                fr,
                level,
                &mut |_| {},
            )
        };
        match go(1.0) {
            Err(SimError::Integrate(IntegrateError::Model { t, cause, .. })) => {
                println!("without the hysteresis: {cause}");
                assert!(cause.contains("no progress"), "{cause}");
                assert!((0.3017..0.3018).contains(&t), "{t}");
            }
            other => panic!("expected the livelock's error, got {other:?}"),
        }
        let tr = go(RESOLVE_FROM_FLOOR).unwrap();
        assert_eq!(tr.end, End::Finished);
    }
}
