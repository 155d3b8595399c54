//! The driver loop: [`integrate`] checks the problem, emits the first rows,
//! then steps until `t_end` or a terminal event. Each pass of the loop
//! plans a step ([`plan_step`]), tries it ([`attempt`]), lets the
//! controller accept or reject it, and for an accepted step finds the
//! derivative at its end ([`end_derivative`]), evaluates the events
//! ([`EventState::check_step`]), builds the dense output only if a
//! crossing or a requested time needs it, locates the crossings on it
//! ([`EventState::locate`]) and hands the rows to the observer ([`Rows`]).

use super::controller::{Controller, hinit};
use super::dense::{Dense, build_dense};
use super::error::{IntegrateError, event_not_finite, first_non_finite};
use super::outcome::{Outcome, Stats, Stop};
use super::output::{Output, Rows};
use super::problem::{Config, Method, OdeSystem, Problem, validate};
use super::step::{Trial, attempt, eval_rhs};
use super::tableau::rk4::rk4_unstable;
use super::tableau::{MAX_STAGES, Scheme};
use crate::events::{EventFn, EventHit, locate_root, time_tolerance};

/// Integrate `x' = f(t, x)` from `(t0, x0)` to `t_end` (or to the first
/// terminal event).
///
/// `observer` receives the rows selected by `cfg.output` (see [`Output`]);
/// it is never given a non-finite value. Under [`Output::Steps`] and
/// [`Output::Grid`] the first row is `(t0, x0)`; under [`Output::At`] only
/// requested times are emitted (`t0` if requested).
///
/// After each accepted step every event is evaluated at the step end; a sign
/// change in the event's direction relative to the value at the step start
/// (a start value of exactly 0 does not count) is located on the dense
/// output to `|dt| <= max(1e-12, 4 ulp(t))`. If several events cross in one
/// step they are taken in time order: non-terminal ones are recorded in
/// [`Outcome::events`], and the earliest terminal one stops the integration
/// (under [`Output::Steps`] with a last row at the event time). The returned
/// event time lies on the far side of the crossing, so restarting from
/// `(outcome.t, outcome.x)` does not see the same crossing again.
///
/// With `t_end == t0` nothing is integrated: the observer gets `(t0, x0)`
/// per the output rules and `Stop::Finished` is returned.
///
/// # Errors
/// [`IntegrateError::InvalidConfig`] for bad input (`t_end < t0`, non-finite
/// `x0`, tolerances not finite and > 0, a non-positive RK4 step, `h0`, `h_max`
/// or grid step, `max_steps == 0`, output times outside `[t0, t_end]` or
/// decreasing); [`IntegrateError::Model`] when the model fails;
/// [`IntegrateError::NonFinite`] when a derivative, an accepted or
/// interpolated state or an event value is not finite;
/// [`IntegrateError::StepUnderflow`] and [`IntegrateError::TooManySteps`].
pub fn integrate<const N: usize, S: OdeSystem<N>>(
    sys: &mut S,
    t0: f64,
    x0: [f64; N],
    t_end: f64,
    cfg: &Config<N>,
    events: &[&dyn EventFn<N>],
    observer: &mut dyn FnMut(f64, &[f64; N]),
) -> Result<Outcome<N>, IntegrateError> {
    let (scheme, fixed) = match cfg.method {
        Method::Rk4 { step } => (Scheme::Rk4, Some(step)),
        Method::Dopri5 => (Scheme::Dopri5, None),
        Method::Dop853 => (Scheme::Dop853, None),
    };
    run(
        sys,
        Problem { t0, x0, t_end },
        cfg,
        scheme,
        fixed,
        events,
        observer,
    )
}

// ---------------------------------------------------------------------------

/// The integration loop. `fixed = Some(h)` forces fixed steps of size `h`
/// (always for RK4; for the embedded methods it is a testing mode in which
/// every step is accepted regardless of the error estimate).
pub(crate) fn run<const N: usize, S: OdeSystem<N>>(
    sys: &mut S,
    p: Problem<N>,
    cfg: &Config<N>,
    scheme: Scheme,
    fixed: Option<f64>,
    events: &[&dyn EventFn<N>],
    observer: &mut dyn FnMut(f64, &[f64; N]),
) -> Result<Outcome<N>, IntegrateError> {
    validate(&p, cfg, fixed)?;
    let Problem { t0, x0, t_end } = p;
    let mut stats = Stats::default();
    let steps_output = matches!(cfg.output, Output::Steps);
    let mut rows = Rows::new(&cfg.output, t0, t_end, observer);

    rows.start(t0, &x0)?;
    if t_end == t0 {
        return Ok(Outcome {
            stop: Stop::Finished,
            t: t0,
            x: x0,
            stats,
            events: Vec::new(),
        });
    }

    let mut ev = EventState::new(events, t0, &x0)?;
    let need_dense = !events.is_empty() || !steps_output;

    let mut k = [[0.0; N]; MAX_STAGES];
    let mut t = t0;
    let mut x = x0;
    let mut f = eval_rhs(sys, t, &x, &mut stats)?;
    let h_max = cfg.h_max.min(t_end - t0);
    let mut h = first_step(sys, scheme, fixed, cfg, t, &x, &f, h_max, &mut stats)?;
    let mut ctrl = Controller::new(scheme);
    let mut fixed_steps_done: usize = 0;

    loop {
        check_progress(&stats, cfg.max_steps, t, h)?;
        let (h_step, t_new, last) = plan_step(fixed, t0, fixed_steps_done, t, &mut h, t_end);

        let trial = attempt(scheme, sys, t, &x, &f, h_step, &cfg.tol, &mut k, &mut stats)?;
        let (x_new, err) = trial_state(trial, fixed.is_some(), h_step)?;
        let mut h_next = h;
        if fixed.is_none() {
            let (accepted, h_new) = ctrl.decide(err, h_step, h_max);
            if !accepted {
                stats.rejected += 1;
                h = h_new;
                continue;
            }
            h_next = h_new;
        }

        // ---- accepted step ----
        stats.accepted += 1;
        check_accepted(t_new, &x_new)?;
        let f_new = end_derivative(scheme, sys, h_step, &x, t_new, &x_new, &mut k, &mut stats)?;
        // The dense output costs extra stages (three for DOP853): build it
        // only when this step needs it, for an event crossing to locate or a
        // requested output time strictly inside the step.
        let crossed = ev.check_step(t_new, &x_new)?;
        let inside = rows.inside(t_new);
        let dense = if need_dense && (crossed || inside) {
            Some(build_dense(
                scheme, sys, t, &x, h_step, &x_new, &mut k, &mut stats,
            )?)
        } else {
            None
        };

        // ---- events ----
        let terminal = match dense.as_ref().filter(|_| crossed) {
            Some(d) => ev.locate(d, t, t_new, &x_new)?,
            None => None,
        };
        ev.advance();

        if let Some((te, index, xe)) = terminal {
            rows.until_event(te, &xe, t_new, &x_new, dense.as_ref())?;
            return Ok(Outcome {
                stop: Stop::Event {
                    index,
                    t: te,
                    x: xe,
                },
                t: te,
                x: xe,
                stats,
                events: ev.hits,
            });
        }

        rows.step(t_new, &x_new, dense.as_ref())?;
        t = t_new;
        x = x_new;
        f = f_new;
        fixed_steps_done += 1;
        if last {
            return Ok(Outcome {
                stop: Stop::Finished,
                t,
                x,
                stats,
                events: ev.hits,
            });
        }
        h = h_next;
    }
}

/// The first step: the fixed step, `h0` (at most `h_max`), or Hairer's
/// `hinit` for the method's order.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn first_step<const N: usize, S: OdeSystem<N>>(
    sys: &mut S,
    scheme: Scheme,
    fixed: Option<f64>,
    cfg: &Config<N>,
    t: f64,
    x: &[f64; N],
    f: &[f64; N],
    h_max: f64,
    stats: &mut Stats,
) -> Result<f64, IntegrateError> {
    // the embedded methods' orders, 5 and 8 (RK4 always has a fixed step)
    let iord = scheme.tableau().order;
    Ok(match (fixed, cfg.h0) {
        (Some(hf), _) => hf,
        (None, Some(h0)) => h0.min(h_max),
        (None, None) => hinit(sys, t, x, f, iord, h_max, &cfg.tol, stats)?,
    })
}

/// Fails when `max_steps` steps have been attempted or the step `h` is
/// below `16 eps |t|`.
#[inline(always)]
fn check_progress(stats: &Stats, max_steps: usize, t: f64, h: f64) -> Result<(), IntegrateError> {
    let attempts = stats.accepted + stats.rejected;
    if attempts >= max_steps {
        return Err(IntegrateError::TooManySteps { t, steps: attempts });
    }
    if !(h > 0.0 && h >= 16.0 * f64::EPSILON * t.abs()) {
        return Err(IntegrateError::StepUnderflow { t, h });
    }
    Ok(())
}

/// The next step from `t`: `(h_step, t_new, last)`. A fixed step `hf`
/// ends at `t0 + n hf` (no accumulated round-off), the last one on
/// `t_end`; an adaptive step `h` is stretched by up to 1% to land on
/// `t_end` (Hairer), which sets `h` itself to the last step.
#[inline(always)]
fn plan_step(
    fixed: Option<f64>,
    t0: f64,
    fixed_steps_done: usize,
    t: f64,
    h: &mut f64,
    t_end: f64,
) -> (f64, f64, bool) {
    let mut last = false;
    let (h_step, t_new) = if let Some(hf) = fixed {
        let mut tn = t0 + (fixed_steps_done + 1) as f64 * hf;
        if tn >= t_end - 1e-9 * hf {
            tn = t_end;
            last = true;
        }
        (tn - t, tn)
    } else {
        // Hairer: stretch the last step by up to 1% to land on t_end
        if t + 1.01 * *h >= t_end {
            *h = t_end - t;
            last = true;
        }
        (*h, if last { t_end } else { t + *h })
    };
    (h_step, t_new, last)
}

/// The trial's new state and error norm. An overflowed trial is an error
/// with a fixed step, and a rejection (infinite error) otherwise.
#[inline(always)]
fn trial_state<const N: usize>(
    trial: Trial<N>,
    fixed: bool,
    h_step: f64,
) -> Result<([f64; N], f64), IntegrateError> {
    match trial {
        Trial::Done { x_new, err } => Ok((x_new, err)),
        Trial::Overflow {
            t: ts,
            x: xs,
            component,
        } => {
            if fixed {
                return Err(IntegrateError::NonFinite {
                    t: ts,
                    x: xs.to_vec(),
                    what: format!(
                        "stage state component {component} is {} (step {h_step} too large?)",
                        xs[component]
                    ),
                });
            }
            Ok((xs, f64::INFINITY))
        }
    }
}

/// An accepted state must be finite.
#[inline(always)]
fn check_accepted<const N: usize>(t_new: f64, x_new: &[f64; N]) -> Result<(), IntegrateError> {
    if let Some(i) = first_non_finite(x_new) {
        return Err(IntegrateError::NonFinite {
            t: t_new,
            x: x_new.to_vec(),
            what: format!("accepted state component {i} is {}", x_new[i]),
        });
    }
    Ok(())
}

/// `f(t_new, x_new)` of an accepted step `(t, x) -> (t_new, x_new)` of
/// size `h_step`: DOPRI5's FSAL stage, or evaluated into `k[f_end]` (RK4,
/// DOP853), the next step's first stage. An RK4 step is checked for
/// instability here ([`IntegrateError::Unstable`]).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn end_derivative<const N: usize, S: OdeSystem<N>>(
    scheme: Scheme,
    sys: &mut S,
    h_step: f64,
    x: &[f64; N],
    t_new: f64,
    x_new: &[f64; N],
    k: &mut [[f64; N]; MAX_STAGES],
    stats: &mut Stats,
) -> Result<[f64; N], IntegrateError> {
    Ok(match scheme {
        Scheme::Dopri5 => k[6],
        Scheme::Rk4 => {
            k[4] = eval_rhs(sys, t_new, x_new, stats)?;
            if let Some((i, ratio)) = rk4_unstable(h_step, x, x_new, k) {
                return Err(IntegrateError::Unstable {
                    t: t_new,
                    h: h_step,
                    component: i,
                    ratio,
                });
            }
            k[4]
        }
        Scheme::Dop853 => {
            k[12] = eval_rhs(sys, t_new, x_new, stats)?;
            k[12]
        }
    })
}

/// A crossing located in a step: (time, event index, state).
type Crossing<const N: usize> = (f64, usize, [f64; N]);

/// The events of a run: their values at the start and the end of the
/// current step, the crossings of the step, and every hit so far. The
/// buffers are allocated once per call, never per step.
struct EventState<'e, const N: usize> {
    /// The events.
    events: &'e [&'e dyn EventFn<N>],
    /// Every located crossing, in time order.
    hits: Vec<EventHit<N>>,
    /// Values at the step's start.
    g_prev: Vec<f64>,
    /// Values at the step's end.
    g_new: Vec<f64>,
    /// The crossings of the current step.
    crossings: Vec<Crossing<N>>,
}

impl<'e, const N: usize> EventState<'e, N> {
    /// The events' values at `(t0, x0)`, which must be finite.
    fn new(
        events: &'e [&'e dyn EventFn<N>],
        t0: f64,
        x0: &[f64; N],
    ) -> Result<Self, IntegrateError> {
        let hits: Vec<EventHit<N>> = Vec::new();
        let mut g_prev = Vec::with_capacity(events.len());
        for (i, ev) in events.iter().enumerate() {
            let g = ev.value(t0, x0);
            if !g.is_finite() {
                return Err(event_not_finite(i, *ev, t0, x0, g));
            }
            g_prev.push(g);
        }
        let g_new = vec![0.0; events.len()];
        let crossings = Vec::with_capacity(events.len());
        Ok(Self {
            events,
            hits,
            g_prev,
            g_new,
            crossings,
        })
    }

    /// The values at the end `(t_new, x_new)` of an accepted step, and
    /// whether any event crossed in its direction.
    #[inline(always)]
    fn check_step(&mut self, t_new: f64, x_new: &[f64; N]) -> Result<bool, IntegrateError> {
        let mut crossed = false;
        for (i, ev) in self.events.iter().enumerate() {
            let g1 = ev.value(t_new, x_new);
            if !g1.is_finite() {
                return Err(event_not_finite(i, *ev, t_new, x_new, g1));
            }
            self.g_new[i] = g1;
            crossed |= ev.direction().crosses(self.g_prev[i], g1);
        }
        Ok(crossed)
    }

    /// Locates the crossings of the step `t -> t_new` on its dense output
    /// `d`, records them in time order (ties by event index) up to the
    /// first terminal one, and returns that one.
    fn locate(
        &mut self,
        d: &Dense<N>,
        t: f64,
        t_new: f64,
        x_new: &[f64; N],
    ) -> Result<Option<Crossing<N>>, IntegrateError> {
        let events = self.events;
        self.crossings.clear();
        for (i, ev) in events.iter().enumerate() {
            let g1 = self.g_new[i];
            if ev.direction().crosses(self.g_prev[i], g1) {
                let root = locate_root(
                    |s| ev.value(s, &d.eval(s)),
                    t,
                    self.g_prev[i],
                    t_new,
                    g1,
                    time_tolerance(t_new),
                )
                .map_err(|e| event_not_finite(i, *ev, e.t, &d.eval(e.t), e.value))?;
                let te = root.t;
                let xe = if te == t_new { *x_new } else { d.eval(te) };
                if let Some(c) = first_non_finite(&xe) {
                    return Err(IntegrateError::NonFinite {
                        t: te,
                        x: xe.to_vec(),
                        what: format!("interpolated state component {c} is {}", xe[c]),
                    });
                }
                self.crossings.push((te, i, xe));
            }
        }
        // in place, no allocation; ties broken by event index
        self.crossings
            .sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        for &(te, i, xe) in &self.crossings {
            self.hits.push(EventHit {
                index: i,
                name: events[i].name().to_string(),
                t: te,
                x: xe,
            });
            if events[i].terminal() {
                return Ok(Some((te, i, xe)));
            }
        }
        Ok(None)
    }

    /// The step's end values become the next step's start values.
    #[inline(always)]
    fn advance(&mut self) {
        std::mem::swap(&mut self.g_prev, &mut self.g_new);
    }
}
